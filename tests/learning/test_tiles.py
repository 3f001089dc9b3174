"""The tile coder: active-feature count, stability, generalisation, clipping, hashing."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from acquire_pymunk import ConfigError, ForagingEnv, load_scenario
from acquire_pymunk.learning import (
    FeatureSpec,
    TileCoder,
    TilingSpec,
    main_features,
    paper_features,
)

TWO = load_scenario("two_rooms")
NAMES = ForagingEnv(TWO).observation_names


@pytest.fixture(scope="module")
def paper() -> TileCoder:
    return TileCoder(NAMES, paper_features(TWO.sensors, TWO.n_rooms))


@pytest.fixture(scope="module")
def observations() -> np.ndarray:
    """Real observations from a roaming rollout (the distribution the coder sees)."""
    env = ForagingEnv(TWO, backend="analytic")
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(0)
    probs = np.array([1] * 4 + [3] * 3 + [1] * 6) / 19
    out = [obs]
    for a in rng.choice(13, size=4000, p=probs):
        out.append(env.step(a)[0])
    return np.array(out)


def test_paper_table_2_sizes(paper):
    spec = paper.spec
    assert [t.memory for t in spec.tilings] == [172_800, 180_000] + [81_000] * 8
    assert paper.n_active == 10
    assert paper.size == 172_800 + 180_000 + 8 * 81_000
    assert set(spec.tilings[0].variables) == {
        "room", "door_distance", "door_bearing", "sonar_0", "sonar_30", "sonar_-30", "speed",
        "angular_velocity", "food_eaten_in_room",
    }  # fmt: skip
    assert set(spec.tilings[1].variables) == {
        *TWO.sensors.sonar_names, "room", "speed", "angular_velocity", "food_eaten_in_room",
    }  # fmt: skip
    for k, t in enumerate(spec.tilings[2:]):
        assert set(t.variables) == {
            f"food_slice_{k}",
            "speed",
            "angular_velocity",
            *TWO.sensors.sonar_names,
        }


def test_the_main_feature_sets():
    assert main_features("paper", TWO.sensors, TWO.n_rooms) == paper_features(
        TWO.sensors, TWO.n_rooms
    )
    doorless = main_features("doorless", TWO.sensors, TWO.n_rooms)
    paper = paper_features(TWO.sensors, TWO.n_rooms)
    first = doorless.tilings[0]
    assert first.name == "room" and first.memory == 172_800
    assert set(first.variables) == set(paper.tilings[0].variables) - {
        "door_distance",
        "door_bearing",
    }
    assert doorless.tilings[1:] == paper.tilings[1:]
    with pytest.raises(ConfigError, match="main_features"):
        main_features("blind", TWO.sensors, TWO.n_rooms)


def test_exactly_one_active_feature_per_tiling(paper, observations):
    bases = np.cumsum([0] + [t.memory for t in paper.spec.tilings])
    for obs in observations[::10]:
        idx = paper.indices(obs)
        assert idx.shape == (10,)
        assert np.all((idx >= bases[:-1]) & (idx < bases[1:]))  # each inside its own memory


def test_equal_inputs_give_equal_features(paper, observations):
    for obs in observations[::50]:
        np.testing.assert_array_equal(paper.indices(obs), paper.indices(obs.copy()))


def test_features_are_the_same_in_another_process(paper, observations):
    obs = observations[123]
    code = (
        "import numpy as np, acquire_pymunk as ap\n"
        "from acquire_pymunk.learning import TileCoder, paper_features\n"
        "s = ap.load_scenario('two_rooms')\n"
        "c = TileCoder(ap.ForagingEnv(s).observation_names,"
        " paper_features(s.sensors, s.n_rooms))\n"
        f"print(c.indices(np.array({obs.tolist()})).tolist())\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == str(paper.indices(obs).tolist())


def test_near_inputs_share_most_tiles_and_far_ones_few(paper, observations):
    env = ForagingEnv(TWO)
    span = env.observation_space.high - env.observation_space.low
    discrete = [NAMES.index("room"), NAMES.index("food_eaten_in_room")]
    rng = np.random.default_rng(1)
    near, far = [], []
    for a in observations[::5]:
        b = a + rng.uniform(-0.01, 0.01, size=a.shape) * span  # 1% of every range
        b[discrete] = a[discrete]
        c = observations[rng.integers(len(observations))]
        near.append(np.sum(paper.indices(a) == paper.indices(b)))
        far.append(np.sum(paper.indices(a) == paper.indices(c)))
    assert np.mean(near) >= 8.5  # measured 9.2
    assert np.mean(far) <= 2.0  # measured 0.8


def test_ranges_clip():
    spec = FeatureSpec((TilingSpec("t", ("a",), (4,), memory=100),), ranges={"a": (0.0, 1.0)})
    coder = TileCoder(("a",), spec)
    assert coder.indices(np.array([5.0]))[0] == coder.indices(np.array([1.0]))[0]
    assert coder.indices(np.array([-3.0]))[0] == coder.indices(np.array([0.0]))[0]
    inside = {int(coder.indices(np.array([x]))[0]) for x in np.linspace(0, 1, 101)}
    assert len(inside) == 5  # 4 tiles displaced by an offset: 5 coordinates


def test_discrete_variables_get_one_tile_per_value():
    spec = FeatureSpec((TilingSpec("t", ("room",), (1,), memory=10),), discrete={"room": 4})
    coder = TileCoder(("room",), spec)
    assert [int(coder.indices(np.array([float(r)]))[0]) for r in range(4)] == [0, 1, 2, 3]


def _coordinates(coder: TileCoder, obs: np.ndarray) -> tuple[int, ...]:
    """The first tiling's integer tile coordinates, by the module docstring's rule."""
    x = np.append(obs, 0.0)[coder._gather[0]]
    q = np.floor((x - coder._low[0]) * coder._scale[0] + coder._offset[0])
    return tuple(np.clip(q, 0.0, coder._top[0]).astype(np.int64).tolist())


def test_exact_tilings_have_no_collisions():
    spec = FeatureSpec(
        (TilingSpec("t", ("a", "b"), (9, 9), memory=100),), ranges={"a": (0, 1), "b": (0, 1)}
    )
    coder = TileCoder(("a", "b"), spec)
    seen = {}
    for a in np.linspace(0, 1, 60):
        for b in np.linspace(0, 1, 60):
            coords = _coordinates(coder, np.array([a, b]))
            idx = int(coder.indices(np.array([a, b]))[0])
            assert seen.setdefault(idx, coords) == coords


def test_hashing_spreads_over_the_memory():
    spec = FeatureSpec(
        (TilingSpec("t", ("a", "b", "c"), (30, 30, 30), memory=997),),
        ranges={k: (0.0, 1.0) for k in "abc"},
    )
    coder = TileCoder(("a", "b", "c"), spec)
    rng = np.random.default_rng(0)
    codes: dict[tuple, int] = {}
    for x in rng.random((60_000, 3)):
        codes[_coordinates(coder, x)] = int(coder.indices(x)[0])
    counts = np.bincount(list(codes.values()), minlength=997)
    # ~25 distinct codes per bucket: as even as a random assignment (chi-square within 5 sigma)
    expected = counts.mean()
    chi2 = np.sum((counts - expected) ** 2 / expected)
    assert counts.min() > 0
    assert chi2 < 996 + 5 * np.sqrt(2 * 996)


@pytest.mark.parametrize(
    "make,field",
    [
        (lambda: TilingSpec("t", ("a",), (2, 2), 10), "tilings.t.resolutions"),
        (lambda: TilingSpec("t", ("a",), (0,), 10), "tilings.t.resolutions"),
        (lambda: TilingSpec("t", ("a",), (2,), 0), "tilings.t.memory"),
        (lambda: FeatureSpec((TilingSpec("t", ("a",), (2,), 10),)), "tilings.t.variables"),
        (
            lambda: FeatureSpec((TilingSpec("t", ("a",), (2,), 10),), ranges={"a": (1.0, 0.0)}),
            "ranges.a",
        ),
        (
            lambda: TileCoder(
                ("b",), FeatureSpec((TilingSpec("t", ("a",), (2,), 10),), ranges={"a": (0, 1)})
            ),
            "tilings.t.variables",
        ),
    ],
)
def test_bad_specs_name_the_field(make, field):
    with pytest.raises(ConfigError) as err:
        make()
    assert err.value.field == field


def test_joint_macro_features_are_one_tiling_with_the_sonar_ahead():
    from acquire_pymunk import LearningConfig
    from acquire_pymunk.learning.features import macro_features
    from acquire_pymunk.learning.tiles import TileCoder
    from acquire_pymunk.scenario import SensorSpec

    two = load_scenario("two_rooms")
    joint = macro_features(two.sensors, 2, kind="joint")
    assert [t.name for t in joint.tilings] == ["door"]
    assert joint.tilings[0].variables == (
        "room", "door_distance", "door_bearing", "speed", "angular_velocity", "sonar_0",
    )  # fmt: skip
    assert joint.tilings[0].resolutions == (1, 5, 8, 2, 3, 3)
    # the split default's door tiling is the joint one without the sonar
    split = macro_features(two.sensors, 2)
    assert split.tilings[0].variables == joint.tilings[0].variables[:-1]
    # no sonar within 45° of the heading: the joint tiling leaves it out
    rear = macro_features(SensorSpec(sonar_bearings_deg=(135.0, -135.0)), 2, kind="joint")
    assert rear.tilings[0].variables[-1] == "angular_velocity"
    env = ForagingEnv()
    obs, _ = env.reset(seed=0)
    assert TileCoder(env.observation_names, joint).indices(obs).shape == (1,)
    with pytest.raises(ConfigError, match="macro_features"):
        macro_features(two.sensors, 2, kind="door")
    with pytest.raises(ConfigError, match="macro_features"):
        LearningConfig(macro_features="both")


def test_the_shared_macro_tiling_left_and_is_refused_by_name():
    """``shared`` (the joint tiling without the room) measured no gain and left the package."""
    from acquire_pymunk.learning import LearningConfig

    with pytest.raises(ConfigError, match="macro_features"):
        LearningConfig(macro_features="shared")


def test_side_macro_features_are_the_joint_tiling_of_each_sides_doorway():
    from acquire_pymunk.learning.features import macro_features
    from acquire_pymunk.learning.tiles import TileCoder
    from acquire_pymunk.scenario import SensorSpec, n_room_scenario

    plain = n_room_scenario(9, layout="grid")
    with pytest.raises(ConfigError, match="door_sides"):
        macro_features(plain.sensors, 9, kind="sides")
    s = plain.replace(sensors=SensorSpec(door_sides=True))
    sides = macro_features(s.sensors, 9, kind="sides")
    joint = macro_features(s.sensors, 9, kind="joint").tilings[0]
    assert [t.name for t in sides.tilings] == [
        "door", "door_east", "door_north", "door_west", "door_south",
    ]  # fmt: skip
    assert sides.tilings[0] == joint and sides.by_entry and not plain_joint_by_entry(plain)
    for t, side in zip(sides.tilings[1:], ("east", "north", "west", "south"), strict=True):
        assert t.variables == tuple(
            v.replace("door_", f"door_{side}_") if v.startswith("door_") else v
            for v in joint.variables
        )
        assert t.resolutions == joint.resolutions
    env = ForagingEnv(s)
    obs, _ = env.reset(seed=0)
    assert TileCoder(env.observation_names, sides).indices(obs).shape == (5,)


def test_shared_side_macro_features_are_the_side_tilings_without_the_room():
    from acquire_pymunk.learning.features import macro_features
    from acquire_pymunk.scenario import SensorSpec, n_room_scenario

    plain = n_room_scenario(9, layout="grid")
    with pytest.raises(ConfigError, match="door_sides"):
        macro_features(plain.sensors, 9, kind="sides_shared")
    s = plain.replace(sensors=SensorSpec(door_sides=True))
    sides = macro_features(s.sensors, 9, kind="sides")
    shared = macro_features(s.sensors, 9, kind="sides_shared")
    assert shared.by_entry and [t.name for t in shared.tilings] == [t.name for t in sides.tilings]
    for a, b in zip(sides.tilings, shared.tilings, strict=True):
        assert a.variables[0] == "room" and b.variables == a.variables[1:]
        assert b.resolutions == a.resolutions[1:] and b.memory == a.memory


def plain_joint_by_entry(scenario):
    from acquire_pymunk.learning.features import macro_features

    return any(macro_features(scenario.sensors, 9, kind=k).by_entry for k in ("joint", "split"))


def test_the_codings_that_made_no_difference_are_gone():
    """A compass tiling (main or macro) and a memory tiling of the way in measured no gain in
    the learners that used them: they left (discovery.md, "tried, no gain")."""
    from acquire_pymunk.learning.features import macro_features, main_features
    from acquire_pymunk.scenario import SensorSpec

    sensors = SensorSpec(compass=True, came_from=True)
    for kind in ("compass", "memory"):
        with pytest.raises(ConfigError, match="main_features"):
            main_features(kind, sensors, 2)
    with pytest.raises(ConfigError, match="macro_features"):
        macro_features(sensors, 2, kind="compass")
