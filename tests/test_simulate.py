"""acquire-pymunk simulate: trajectories as PNG and animations."""

import numpy as np
import pytest
from PIL import Image

from acquire_pymunk import ConfigError, ForagingEnv
from acquire_pymunk.cli import main
from acquire_pymunk.simulate import rollout


def test_forward_policy_roams_both_rooms_and_eats():
    traj = rollout(ForagingEnv("two_rooms", backend="analytic"), "forward", 3000, seed=0)
    assert len(traj.x) == 3001
    assert traj.x.min() < 10.0 < traj.x.max()  # visited both rooms
    assert len(traj.eaten_at) >= 2


def test_rollout_is_reproducible():
    a = rollout(ForagingEnv("four_rooms"), "random", 500, seed=3)
    b = rollout(ForagingEnv("four_rooms"), "random", 500, seed=3)
    np.testing.assert_array_equal(a.x, b.x)
    c = rollout(ForagingEnv("four_rooms"), "random", 500, seed=4)
    assert not np.array_equal(a.x, c.x)


def test_simulate_png(tmp_path, capsys):
    out = tmp_path / "path.png"
    assert main(["simulate", "two_rooms", "--steps", "400", "--out", str(out)]) == 0
    assert Image.open(out).format == "PNG"
    assert "food eaten in 400 steps" in capsys.readouterr().out


def test_simulate_gif(tmp_path):
    out = tmp_path / "anim.gif"
    args = ["simulate", "four_rooms", "--backend", "analytic", "--policy", "random"]
    assert main([*args, "--steps", "60", "--frames", "6", "--out", str(out)]) == 0
    img = Image.open(out)
    assert img.format == "GIF" and img.n_frames == 6


def test_simulate_mp4_without_ffmpeg_is_a_clear_error(tmp_path, monkeypatch, capsys):
    from matplotlib.animation import FFMpegWriter

    monkeypatch.setattr(FFMpegWriter, "isAvailable", classmethod(lambda cls: False))
    assert main(["simulate", "two_rooms", "--steps", "10", "--out", str(tmp_path / "a.mp4")]) == 2
    assert "ffmpeg" in capsys.readouterr().err


def test_simulate_rejects_other_suffixes(tmp_path):
    assert main(["simulate", "two_rooms", "--out", str(tmp_path / "a.jpg")]) == 2


def test_unknown_policy_is_a_clear_error():
    with pytest.raises(ConfigError, match="policy"):
        rollout(ForagingEnv(), "greedy", 10, seed=0)
