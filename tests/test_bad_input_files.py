"""The bad-input corpus, continued: files someone sends (agent files are data, never code), what
a folder reads back, links inside a folder, limits checked before any run, rewards of any type,
and a cluster that goes away. Every case: one line, a non-zero exit, no traceback, nothing
written (or, for what is read back, set aside with a warning and rebuilt)."""

from __future__ import annotations

import json
import os
import resource
import shutil
import signal
import socket
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import acquire_pymunk as ap
from acquire_pymunk import ConfigError
from acquire_pymunk.learning.kernels import records as R
from tests.test_bad_input import _free_port, exit_code, files_under

EVIL = (
    "acquire_pymunk.experiments.executors:multiprocessing.heap.tempfile._TemporaryFileCloser",
    "acquire_pymunk.experiments.executors:threading.Thread",
    "acquire_pymunk.saving:io.FileIO",
    "acquire_pymunk.experiments.executors:os.system",
)
TINY = ["--runs", "1", "--steps", "3000", "--curve-stride", "500", "--workers", "1", "--no-plot"]
TRAINED = ["run", "--agent", "acquire", "primitive", "scripted", "--runs", "1", "--steps", "40000",
           "--curve-stride", "500", "--workers", "1", "--no-plot", "--save-agents"]  # fmt: skip
"""The trained folder's command (run again into a copy, it resumes it)."""


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> Path:
    """A folder of one run each of acquire (with macros), primitive and scripted, and their
    agents."""
    out = tmp_path_factory.mktemp("trained") / "sa"
    assert exit_code([*TRAINED, "--out", str(out)]) == 0
    assert ap.load_agent(out / "agents" / "acquire-0.npz").macros  # something to carry
    return out


def _one_line(capsys, code: int, needle: str = "") -> str:
    err = capsys.readouterr().err
    assert code != 0 and err.count("\n") == 1 and err.startswith("error: "), err
    assert "Traceback" not in err and needle in err, err
    return err


def _rewrite(src: Path, dst: Path, header_edit=None, arrays_edit=None) -> Path:
    with np.load(src) as z:
        arrays = {k: z[k] for k in z.files}
    header = json.loads(bytes(arrays["__header__"]).decode())
    text = (header_edit(header) if header_edit else None) or json.dumps(header)
    if arrays_edit:
        arrays_edit(arrays)
    arrays["__header__"] = np.frombuffer(text.encode(), dtype=np.uint8)
    np.savez(dst, **arrays)
    return dst


def _evil(cls: str, victim: Path):
    def edit(header: dict) -> None:
        header["root"]["v"]["config"] = {
            "id": 10**6, "@": "object", "cls": cls,
            "v": {"name": str(victim), "delete": True, "file": None, "close_called": False},
        }  # fmt: skip

    return edit


# ---- agent files: data, never code --------------------------------------------------------------


@pytest.mark.parametrize("cls", EVIL, ids=lambda c: c.rsplit(".", 1)[-1])
def test_a_crafted_agent_file_builds_nothing_and_deletes_nothing(cls, trained, tmp_path, capsys):
    victim = tmp_path / "victim"
    victim.write_text("mine")
    evil = _rewrite(trained / "agents" / "primitive-0.npz", tmp_path / "evil.npz",
                    _evil(cls, victim))  # fmt: skip
    with pytest.raises(ConfigError, match="is not one it may hold") as err:
        ap.load_agent(evil)
    assert "\n" not in str(err.value)
    code = exit_code(["watch", str(evil), "--steps", "50", "-o", str(tmp_path / "w.png")])
    _one_line(capsys, code, "damaged")
    code = exit_code(["run", "--agent", "acquire", *TINY, "--init-from", str(evil),
                      "--out", str(tmp_path / "init")])  # fmt: skip
    _one_line(capsys, code, "damaged")
    folder = tmp_path / "folder"
    shutil.copytree(trained, folder)
    shutil.copy(evil, folder / "agents" / "primitive-0.npz")
    code = exit_code(["evaluate", str(folder), "--steps", "100", "--workers", "1"])
    _one_line(capsys, code, "damaged")
    assert victim.read_text() == "mine"
    assert not (tmp_path / "w.png").exists() and not (tmp_path / "init").exists()


def _rows_shape(header: dict) -> None:
    for node in _walk(header):
        if node.get("@") == "rows":
            node["shape"] = [10**12, 13]


def _rows_dtype(header: dict) -> None:
    for node in _walk(header):
        if node.get("@") == "rows":
            node["dtype"] = "O"


def _walk(node):
    if isinstance(node, dict):
        yield node
        for v in node.values():
            yield from _walk(v)
    elif isinstance(node, list):
        for v in node:
            yield from _walk(v)


HEADER_EDITS = {
    "rows-shape-1e12": (_rows_shape, "a table of shape"),
    "rows-dtype-object": (_rows_dtype, "dtype 'O'"),
    "class-not-the-roots": (
        lambda h: h.update({"class": "DoorwayMacroAgent"}),
        "not the one its root holds",
    ),
    "class-attribute-path": (
        lambda h: h.update({"class": "acquire_pymunk.saving:np.lib.format.BytesIO"}),
        "is not an agent's",
    ),
    "nested-2000-deep": (  # JSON text too deep for Python's json to read
        lambda h: json.dumps(h).replace(
            '"root": {', '"deep": ' + "[" * 2000 + "]" * 2000 + ', "root": {', 1
        ),
        "readable",
    ),
}


@pytest.mark.parametrize("case", sorted(HEADER_EDITS))
def test_a_header_edited_is_one_line_and_allocates_nothing(case, trained, tmp_path):
    edit, needle = HEADER_EDITS[case]
    bad = _rewrite(trained / "agents" / "primitive-0.npz", tmp_path / "bad.npz", edit)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    with pytest.raises(ConfigError) as err:
        ap.load_agent(bad)
    assert needle in str(err.value) and "\n" not in str(err.value)
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before < 500_000  # KiB


def test_an_out_of_range_state_is_refused_before_the_compiled_step(trained, tmp_path, capsys):
    """The primitive agent's integer state + 1000 segfaulted ``watch`` and ``evaluate``."""
    src = trained / "agents" / "primitive-0.npz"
    with np.load(src) as z:
        shape = (R.N_STATE_INT,)
        state = next(k for k in z.files if z[k].shape == shape and z[k].dtype == np.int64)

    def plus(arrays: dict) -> None:
        arrays[state] = arrays[state] + 1000

    bad = _rewrite(src, tmp_path / "bad.npz", arrays_edit=plus)
    code = exit_code(["watch", str(bad), "--steps", "50", "-o", str(tmp_path / "w.png")])
    _one_line(capsys, code, "_state.ints")


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs Linux's /proc")
def test_a_zip_bomb_of_a_run_file_is_set_aside_without_inflating_it(trained, tmp_path):
    """A run file whose array inflates to 400 MB (half a megabyte on disk) is damaged, read no
    further (a plot itself peaks near 300 MB)."""
    folder = tmp_path / "f"
    shutil.copytree(trained, folder)
    target = folder / "runs" / "primitive-0.npz"
    with np.load(target) as z:
        arrays = {k: z[k] for k in z.files}
    with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as zf:
        for k, a in arrays.items():
            if k != "macro_dropped":
                with zf.open(f"{k}.npy", "w") as f:
                    np.lib.format.write_array(f, a, allow_pickle=False)
        with zf.open("macro_dropped.npy", "w", force_zip64=True) as f:
            header = {"descr": "|b1", "fortran_order": False, "shape": (400 << 20,)}
            np.lib.format.write_array_header_1_0(f, header)
            zeros = bytes(1 << 20)
            for _ in range(400):
                f.write(zeros)
    assert target.stat().st_size < 2_000_000
    code = (  # the peak of the child's own memory (ru_maxrss would keep the parent's)
        "import re, sys; from acquire_pymunk.cli import main; main(['plot', sys.argv[1]]);"
        "print(re.search(r'VmHWM:\\s+(\\d+)', open('/proc/self/status').read()).group(1))"
    )
    done = subprocess.run([sys.executable, "-c", code, str(folder)], capture_output=True,
                          text=True, timeout=120)  # fmt: skip
    assert done.returncode == 0, done.stderr[-800:]
    assert int(done.stdout.split()[-1]) < 500_000  # KiB: a plot's own, not the 400 MB more
    assert "skipping damaged run file" in done.stderr and "macro_dropped" in done.stderr
    assert "Traceback" not in done.stderr


# ---- what a folder reads back ---------------------------------------------------------------------


def _edit_run(path: Path, meta: dict | None = None, arrays: dict | None = None) -> None:
    with np.load(path) as z:
        data = {k: z[k] for k in z.files}
    m = {**json.loads(str(data.pop("meta"))), **(meta or {})}
    data.update(arrays or {})
    with open(path, "wb") as f:
        np.savez(f, **data, meta=np.array(json.dumps(m)))


def _macro(xy=(2.0, 3.0), ex=2, hist=1) -> dict:
    return {
        "macro_created_at": np.array([0]), "macro_executions": np.array([ex]),
        "macro_successes": np.array([1]), "macro_subgoal_xy": np.array([xy]),
        "macro_dropped": np.array([False]),
        "macro_histograms": np.full((1, 10, 20), hist, np.int32),
    }  # fmt: skip


RUN_EDITS = {
    "total-1e400": ({"total_reward": 10**400}, None),
    "seconds-1e400": ({"seconds": 10**400}, None),
    "subgoal-1e300": ({"macro_names": ["m"]}, _macro(xy=(1e300, 1.0))),
    "histogram-2^31": ({"macro_names": ["m"]}, _macro(hist=2**31 - 1)),
    "executions-2^62": ({"macro_names": ["m"]}, _macro(ex=2**62)),
    "name-with-a-bar": ({"macro_names": ["a|b"]}, _macro()),
    "name-with-a-newline": ({"macro_names": ["a\nb"]}, _macro()),
}


@pytest.mark.parametrize("case", sorted(RUN_EDITS))
def test_a_run_file_with_values_a_run_cannot_have_is_set_aside(case, trained, tmp_path, caplog):
    folder = tmp_path / "f"
    shutil.copytree(trained, folder)
    _edit_run(folder / "runs" / "primitive-0.npz", *RUN_EDITS[case])
    with caplog.at_level("WARNING", logger="acquire_pymunk"):
        assert exit_code(["plot", str(folder)]) == 0
    assert "skipping damaged run file" in caplog.text and "primitive-0" in caplog.text


def test_provenance_nested_too_deep_is_set_aside(trained, tmp_path, caplog):
    folder = tmp_path / "f"
    shutil.copytree(trained, folder)
    (folder / "provenance.json").write_text("[" * 2000 + "]" * 2000)
    with caplog.at_level("WARNING", logger="acquire_pymunk"):
        assert exit_code([*TRAINED, "--out", str(folder)]) == 0
    assert "provenance.json is unreadable" in caplog.text
    assert isinstance(json.loads((folder / "provenance.json").read_text()), dict)


@pytest.fixture(scope="module")
def evaluated(trained, tmp_path_factory) -> Path:
    """The trained folder, evaluated."""
    folder = tmp_path_factory.mktemp("evaluated") / "f"
    shutil.copytree(trained, folder)
    assert exit_code(["evaluate", str(folder), "--steps", "200", "--workers", "1"]) == 0
    return folder


@pytest.mark.parametrize("edit", ["extra-column", "nan", "short-row", "not-utf8"])
def test_a_hand_edited_evaluation_table_is_left_out_with_a_warning(edit, evaluated, tmp_path,
                                                                   caplog):  # fmt: skip
    folder = tmp_path / "f"
    shutil.copytree(evaluated, folder)
    path = folder / "evaluation.csv"
    lines = path.read_text().splitlines()
    if edit == "extra-column":
        lines = [line + ",x" for line in lines]
    elif edit == "nan":
        lines[1] = lines[1].replace(lines[1].split(",")[7], "nan")
    elif edit == "short-row":
        lines[1] = ",".join(lines[1].split(",")[:3])
    path.write_text("\n".join(lines) + "\n")
    if edit == "not-utf8":
        path.write_bytes(b"\xff\xfe" + path.read_bytes())
    with caplog.at_level("WARNING", logger="acquire_pymunk"):
        assert exit_code(["plot", str(folder)]) == 0
    assert "evaluation.csv is unreadable" in caplog.text


@pytest.mark.parametrize("stray", ["foo.npz", "nosuch-0.npz", "acquire--1.npz", "acquire-7.npz"])
def test_evaluate_refuses_a_file_that_is_not_one_of_its_runs_agents(stray, trained, tmp_path,
                                                                    capsys):  # fmt: skip
    folder = tmp_path / "f"
    shutil.copytree(trained, folder)
    shutil.copy(folder / "agents" / "acquire-0.npz", folder / "agents" / stray)
    before = files_under(folder)
    code = exit_code(["evaluate", str(folder), "--steps", "100", "--workers", "1"])
    _one_line(capsys, code, stray)
    assert files_under(folder) == before


# ---- links inside a folder, --force, --init-from ---------------------------------------------------


@pytest.mark.parametrize("sub", ["agents", "init", "agents/corrupt"])
def test_no_folder_inside_an_experiment_may_be_a_link(sub, trained, tmp_path, capsys):
    folder, elsewhere = tmp_path / "f", tmp_path / "elsewhere"
    shutil.copytree(trained, folder)
    elsewhere.mkdir()
    (elsewhere / "mydata.npz").write_bytes(b"mine")
    target = folder / sub
    if target.exists():
        shutil.rmtree(target)
    target.symlink_to(elsewhere, target_is_directory=True)
    code = exit_code([*TRAINED, "--out", str(folder)])
    _one_line(capsys, code, "is a symbolic link")
    assert sorted(p.name for p in elsewhere.iterdir()) == ["mydata.npz"]


def test_force_discards_the_whole_experiment_agents_included(evaluated, tmp_path, capsys):
    folder = tmp_path / "f"
    shutil.copytree(evaluated, folder)
    args = ["run", "--agent", "doorway", "--runs", "1", "--steps", "2000", "--curve-stride",
            "500", "--workers", "1", "--no-plot", "--out", str(folder), "--force"]  # fmt: skip
    assert exit_code(args) == 0
    assert not (folder / "agents").exists() and not (folder / "evaluation.csv").exists()
    assert sorted(p.name for p in (folder / "runs").glob("*.npz")) == ["doorway-0.npz"]
    assert exit_code([*args, "--save-agents"]) == 0
    assert sorted(p.name for p in (folder / "agents").iterdir()) == ["doorway-0.npz"]


INIT_CASES = {
    "missing": ("{tmp}/nosuch.npz", "acquire", "no such file"),
    "not-an-agent": ("/etc/hostname", "acquire", "not a readable agent file"),
    "primitive-target": ("{trained}/agents/acquire-0.npz", "primitive", "takes no macros"),
    "scripted-target": ("{trained}/agents/acquire-0.npz", "scripted", "takes no macros"),
    "scripted-source": ("{trained}/agents/scripted-0.npz", "acquire", "holds no macros"),
    "primitive-source": ("{trained}/agents/primitive-0.npz", "acquire", "holds no macros"),
    "other-tilings": ("{trained}/agents/acquire-0.npz", "acquire-paper", "tilings differ"),
}


@pytest.mark.parametrize("case", sorted(INIT_CASES))
def test_init_from_is_checked_before_anything_is_copied(case, trained, tmp_path, capsys):
    source, agent, needle = INIT_CASES[case]
    source = source.format(tmp=tmp_path, trained=trained)
    out = tmp_path / "out"
    code = exit_code(["run", "--agent", agent, *TINY, "--init-from", source, "--out", str(out)])
    _one_line(capsys, code, needle)
    assert not out.exists()


@pytest.mark.parametrize("agent", ["acquire", "acquire-paper"])
def test_init_from_an_agent_that_found_no_macros_yet_is_refused(agent, tmp_path, capsys):
    """It carried nothing and ran the fresh kind, saying only "0 carried" in the report."""
    from acquire_pymunk.experiments.registry import AGENT_KINDS

    source = ap.save_agent(AGENT_KINDS["acquire"].build(ap.ForagingEnv("two_rooms")),
                           tmp_path / "fresh.npz")  # fmt: skip
    out = tmp_path / "out"
    code = exit_code(
        ["run", "--agent", agent, *TINY, "--init-from", str(source), "--out", str(out)]
    )
    _one_line(capsys, code, "found none yet")
    assert not out.exists()


# ---- limits before any run -------------------------------------------------------------------------


def test_sixty_sonars_are_refused_before_the_folder_is_made(tmp_path, capsys):
    import re

    from acquire_pymunk.scenario import bundled_scenario_dir

    text = (bundled_scenario_dir() / "two_rooms.toml").read_text()
    bearings = ", ".join(f"{-175 + i * 5.9:.1f}" for i in range(60))
    text = re.sub(r"^sonar_bearings_deg = \[.*\]", f"sonar_bearings_deg = [{bearings}]", text,
                  flags=re.M)  # fmt: skip
    (tmp_path / "s60.toml").write_text(text)
    out = tmp_path / "out"
    code = exit_code(["run", "--scenario", str(tmp_path / "s60.toml"), "--agent", "primitive",
                      *TINY, "--out", str(out)])  # fmt: skip
    _one_line(capsys, code, "too fine")
    assert not out.exists()


@pytest.mark.parametrize(
    ("field", "value", "needle"),
    [
        ("colour", '"notacolour"', "is not a colour"),
        ("name", '"' + "a" * 300 + '"', "at most 100 characters"),
    ],
)
def test_an_agent_files_colour_and_name_are_checked_before_any_run(field, value, needle,
                                                                   tmp_path, capsys):  # fmt: skip
    from acquire_pymunk.experiments import agent_kind
    from acquire_pymunk.experiments.agent_file import agent_file_text as agent_to_toml

    text = agent_to_toml(agent_kind("primitive"))
    lines = [line for line in text.splitlines() if not line.startswith(f"{field} =")]
    path = tmp_path / "agent.toml"
    path.write_text("\n".join([f"{field} = {value}", *lines]) + "\n")
    out = tmp_path / "out"
    code = exit_code(["run", "--agent", str(path), *TINY, "--out", str(out)])
    _one_line(capsys, code, needle)
    assert not out.exists()


def test_a_config_of_another_format_names_it(trained, tmp_path, capsys):
    folder = tmp_path / "f"
    shutil.copytree(trained, folder)
    cfg = folder / "config.toml"
    cfg.write_text(cfg.read_text().replace("format = ", "format = 3\nold_format = ", 1))
    _one_line(capsys, exit_code(["plot", str(folder)]), "format = 3")


# ---- the environment and the agents' inputs ------------------------------------------------------


@pytest.mark.parametrize("backend", ["analytic", "pymunk"])
@pytest.mark.parametrize("action", [10**6, 13, -1])
def test_advance_refuses_an_action_outside_the_action_space(backend, action):
    env = ap.ForagingEnv("two_rooms", backend=backend)
    env.reset(seed=0)
    before = env.sim.state
    with pytest.raises(ConfigError, match=r"action = .*\[0, 13\)"):
        env.advance(action)
    assert env.sim.state == before


@pytest.mark.parametrize(("scale", "shift"), [(0.5, 0.0), (1.0, -1.0), (3.0, 0.25)])
def test_a_wrappers_reward_is_recorded_as_it_is(scale, shift):
    def make():
        return ap.ForagingEnv("two_rooms", backend="analytic")

    food = ap.run_agent(make(), ap.experiments.agent_kind("scripted").build(make()), 3000, 1)
    wrapped = gym.wrappers.TransformReward(make(), lambda r: r * scale + shift)
    agent = ap.experiments.agent_kind("scripted").build(make())
    rec = ap.run_agent(wrapped, agent, 3000, 1)
    assert rec.rewards.dtype == np.float64
    np.testing.assert_allclose(rec.rewards, food.rewards * scale + shift)


@pytest.mark.parametrize("reward", ["x", None, np.array([1.0, 2.0]), 1j, 10**400, float("nan")])
@pytest.mark.parametrize("kind", ["primitive", "acquire", "scripted"])
def test_a_reward_that_is_not_a_finite_number_is_one_line(kind, reward):
    from acquire_pymunk.experiments.runner import make_agent

    env = ap.ForagingEnv("two_rooms", backend="analytic")
    agent = make_agent(kind, env)
    obs, _ = env.reset(seed=0)
    agent.start(obs)
    with pytest.raises(ConfigError, match="reward") as err:
        agent.step(reward, obs)
    assert "\n" not in str(err.value)
    wrapped = gym.wrappers.TransformReward(env, lambda r: reward)
    with pytest.raises(ConfigError, match="reward"):
        ap.run_agent(wrapped, make_agent(kind, env), 50, 0)


# ---- a cluster that goes away -----------------------------------------------------------------------


def _dask() -> str:
    pytest.importorskip("distributed", reason="the Dask extra is not installed")
    dask = shutil.which("dask", path=str(Path(sys.executable).parent)) or shutil.which("dask")
    if dask is None:
        pytest.skip("the dask command is not installed: pip install 'acquire_pymunk[dask]'")
    return dask


def _listening(port: int) -> None:
    for _ in range(100):
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.1)


def _joined(address: str) -> None:
    """Wait until a worker has joined the scheduler (on a busy machine a worker takes longer
    than a short connect timeout to start, which is not what the test is about)."""
    from distributed import Client

    with Client(address, timeout=60) as client:
        client.wait_for_workers(1, timeout=60)


@pytest.mark.parametrize("lose", ["worker", "scheduler"])
def test_losing_the_cluster_mid_run_is_one_line_within_the_timeout(lose, tmp_path):
    dask, port = _dask(), _free_port()
    address = f"tcp://127.0.0.1:{port}"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "start_new_session": True}
    scheduler = subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                                  "--no-dashboard"], **quiet)  # fmt: skip
    _listening(port)
    worker = subprocess.Popen([dask, "worker", address, "--nworkers", "1", "--nthreads", "1",
                               "--no-dashboard"], **quiet)  # fmt: skip
    run = None
    try:
        _joined(address)
        run = subprocess.Popen(
            [sys.executable, "-m", "acquire_pymunk.cli", "run", "--agent", "primitive",
             "--runs", "2", "--steps", "20000000", "--curve-stride", "1000", "--scheduler",
             address, "--connect-timeout", "8", "--no-plot", "--out", str(tmp_path / "x")],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        time.sleep(8)  # connected, and the runs started on the worker
        os.killpg((worker if lose == "worker" else scheduler).pid, signal.SIGKILL)
        t0 = time.monotonic()
        _, err = run.communicate(timeout=60)
        assert time.monotonic() - t0 < 20
    finally:
        for proc in (worker, scheduler, run):
            if proc is not None and proc.poll() is None:
                with_group = proc is not run
                os.killpg(proc.pid, signal.SIGKILL) if with_group else proc.kill()
                proc.wait(timeout=20)
    assert run.returncode == 1 and err.count("\n") == 1 and "Traceback" not in err, err
    why = "has had no worker for 8 s" if lose == "worker" else "lost its scheduler"
    assert why in err and "primitive-0" in err and "run the same command again" in err
