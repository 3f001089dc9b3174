"""The equations of motion: action order, closed forms and invariants (docs/design.md)."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from acquire_pymunk.dynamics import TWO_PI, DynamicsParams, RobotState, step, wrap_heading
from acquire_pymunk.errors import ConfigError

P = DynamicsParams()
FREE = lambda x, y: False  # noqa: E731 - no walls anywhere


def run(state, actions, overlaps=FREE):
    for a in actions:
        state, _ = step(state, a, P, overlaps)
    return state


def test_action_order_is_the_spec_order():
    table = P.action_table
    assert len(table) == 13
    assert table[0] == (0.0, 0.0)
    assert [a for a, _ in table[1:7]] == [-0.15, -0.10, -0.05, 0.05, 0.10, 0.15]
    assert all(alpha == 0.0 for _, alpha in table[1:7])
    assert [alpha for _, alpha in table[7:]] == [-0.15, -0.10, -0.05, 0.05, 0.10, 0.15]
    assert all(a == 0.0 for a, _ in table[7:])


@pytest.mark.parametrize("action,a", [(4, 0.05), (5, 0.10), (6, 0.15)])
def test_speed_from_rest_follows_closed_form_until_the_cap(action, a):
    state = RobotState(0.0, 0.0, 0.3, 0.0, 0.0)
    for n in range(1, 80):
        state, hit = step(state, action, P, FREE)
        assert not hit
        want = a * (1 - 0.9**n) / 0.1
        assert state.v == pytest.approx(min(want, P.max_speed), abs=1e-12)


def test_coasting_distance_is_the_geometric_sum():
    v0, theta = 0.5, 0.7
    state = RobotState(1.0, 2.0, theta, v0, 0.0)
    n = 60
    state = run(state, [0] * n)
    dist = sum(v0 * 0.9**i for i in range(n))
    assert state.x == pytest.approx(1.0 + dist * math.cos(theta), abs=1e-12)
    assert state.y == pytest.approx(2.0 + dist * math.sin(theta), abs=1e-12)
    assert state.v == pytest.approx(v0 * 0.9**n, abs=1e-15)


@pytest.mark.parametrize("action,alpha", [(7, -0.15), (9, -0.05), (10, 0.05), (12, 0.15)])
def test_turning_in_place(action, alpha):
    theta0 = 1.0
    state = RobotState(3.0, 3.0, theta0, 0.0, 0.0)
    heading = theta0
    omega = 0.0
    for n in range(1, 40):
        state, _ = step(state, action, P, FREE)
        heading = (heading + omega) % TWO_PI
        omega = max(-P.max_angular_speed, min(P.max_angular_speed, 0.9 * omega + alpha))
        want = alpha * (1 - 0.9**n) / 0.1
        assert state.omega == pytest.approx(max(-math.pi / 8, min(math.pi / 8, want)), abs=1e-12)
        assert state.x == 3.0 and state.y == 3.0
        assert state.theta == pytest.approx(heading, abs=1e-12)


def test_negative_acceleration_never_makes_speed_negative():
    state = run(RobotState(0.0, 0.0, 0.0, 0.2, 0.0), [1] * 5)
    assert state.v == 0.0


def test_collision_reverts_position_and_stops():
    state = RobotState(5.0, 5.0, 0.0, 0.4, 0.2)
    new, hit = step(state, 6, P, lambda x, y: True)
    assert hit
    assert (new.x, new.y, new.v, new.omega) == (5.0, 5.0, 0.0, 0.0)
    assert new.theta == 0.2  # the heading still turns: step 2 comes before the test


@given(
    st.floats(0, TWO_PI, exclude_max=True),
    st.lists(st.integers(0, 12), max_size=200),
)
def test_heading_stays_in_range_and_speeds_within_caps(theta, actions):
    state = RobotState(0.0, 0.0, theta, 0.0, 0.0)
    for a in actions:
        state, _ = step(state, a, P, FREE)
        assert 0.0 <= state.theta < TWO_PI
        assert 0.0 <= state.v <= P.max_speed
        assert abs(state.omega) <= P.max_angular_speed


@given(st.floats(-1e3, 1e3, allow_nan=False))
def test_wrap_heading_range(theta):
    w = wrap_heading(theta)
    assert 0.0 <= w < TWO_PI
    assert math.isclose(math.cos(w), math.cos(theta), abs_tol=1e-9)


@pytest.mark.parametrize(
    "kwargs,field",
    [
        ({"friction": 1.5}, "friction"),
        ({"max_speed": 0.0}, "max_speed"),
        ({"max_angular_speed": -1.0}, "max_angular_speed"),
        ({"linear_accelerations": (0.1, 0.0)}, "linear_accelerations[1]"),
        ({"angular_accelerations": (0.1, 0.1)}, "angular_accelerations"),
        ({"friction": "low"}, "friction"),
    ],
)
def test_bad_dynamics_params_name_the_field(kwargs, field):
    with pytest.raises(ConfigError) as err:
        DynamicsParams(**kwargs)
    assert err.value.field == field
