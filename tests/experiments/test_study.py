"""The fair protocol as a feature: ``tune`` (every point of a space on pilot seeds, resumable,
reproducible) and study files (tunings, folders and tables, the page rewritten from them)."""

from __future__ import annotations

import csv
import shutil

import pytest

from acquire_pymunk import ConfigError
from acquire_pymunk.cli import main
from acquire_pymunk.experiments import read_agent_file
from acquire_pymunk.experiments.evaluate import read_evaluation
from acquire_pymunk.experiments.executors import LocalExecutor
from acquire_pymunk.experiments.study import needed_by, plan, read_study, run_study, update_page
from acquire_pymunk.experiments.tune import TuneSpec, parse_space, tune

SPACE = parse_space(["initial_value=0.3,1.0", "gamma=0.99,0.995"])
SPEC = TuneSpec("primitive", SPACE, runs=2, steps=8_000, seed=3, at=(4_000,))


@pytest.fixture(scope="module")
def tuned(tmp_path_factory):
    out = tmp_path_factory.mktemp("tune") / "t"
    return out, tune(SPEC, out, LocalExecutor(1))


def test_every_point_is_a_trial_scored_on_the_pilot_seed(tuned):
    out, trials = tuned
    assert [t.values for t in trials] == SPEC.points() and len(trials) == 4
    with (out / "trials.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [r["initial_value"] for r in rows] == ["0.3", "0.3", "1.0", "1.0"]
    assert set(rows[0]) >= {"score", "ci_low", "ci_high", "food_at_4000", "food_at_8000"}
    best = max(trials, key=lambda t: (t.score, -t.point))
    kind = read_agent_file(out / "tuned.toml")
    assert kind.name == "primitive-tuned" and "tuned in two_rooms" in kind.description
    assert kind.learning.initial_value == float(best.values[0])
    assert kind.learning.gamma == float(best.values[1])
    for t in trials:  # a trial's score is its folder's food at the checkpoint, run by run
        assert t.ci[0] <= t.score <= t.ci[1]


def test_a_tuning_resumes_and_gives_the_same_tuned_agent(tuned, tmp_path):
    out, trials = tuned
    copy = tmp_path / "t"
    shutil.copytree(out, copy)
    shutil.rmtree(copy / "trials" / "p002")  # a trial's folder gone: it is run again
    again = tune(SPEC, copy, LocalExecutor(1))
    assert again == trials
    assert (copy / "tuned.toml").read_text() == (out / "tuned.toml").read_text()
    with pytest.raises(ConfigError, match="holds another tuning"):
        tune(TuneSpec("primitive", SPACE, runs=3, steps=8_000, seed=3), copy, LocalExecutor(1))


@pytest.mark.parametrize(
    ("space", "needle"),
    [
        (["alhpa=0.1,0.2"], "unknown parameter"),
        (["alpha=0.1,nope"], "--space alpha"),
        (["alpha=0.1,0.1"], "twice"),
        (["alpha"], "KEY=V1,V2"),
        (["max_macros=2,3"], "no agent here has discovery"),
    ],
)
def test_a_bad_space_is_one_line_before_anything_runs(space, needle, tmp_path, capsys):
    code = main(["tune", "primitive", "--space", *space, "-o", str(tmp_path / "t")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and needle in err, err
    assert not (tmp_path / "t").exists()


STUDY = """
[study]
name = "tiny"
page = "page.md"

[[tune]]
name = "prim"
agent = "primitive"
space = {{ initial_value = [0.3, 1.0] }}
runs = 2
steps = 4000
seed = 5

[[folders]]
name = "two"
agents = ["tuned:prim", "primitive", "{agent}"]
runs = 2
steps = 6000
seed = 11
curve_stride = 1000
save_agents = true

[[evaluations]]
name = "greedy"
folder = "two"
steps = 2000

[[evaluations]]
name = "learning"
folder = "two"
steps = 2000
epsilon = 0.1
learning = true

[[tables]]
name = "two"
folders = ["two"]
pairs = [["primitive-tuned", "primitive"], ["eager", "primitive"]]
at = [3000, 6000]
windows = [[3000, 5000]]

[[tables]]
name = "summary"
of = ["two"]
pairs = [["eager", "primitive"]]
at = [6000]
"""


def test_a_small_study_runs_end_to_end_and_rewrites_its_page(tmp_path, capsys):
    (tmp_path / "eager.toml").write_text(
        'extends = "primitive"\ndescription = "a greedier one"\n[learning]\nepsilon = 0.3\n'
    )
    (tmp_path / "study.toml").write_text(STUDY.format(agent="eager.toml"))
    (tmp_path / "page.md").write_text(
        "# A page\n\n<!-- table:two -->\nold\n<!-- /table:two -->\n\nend\n"
    )
    study = read_study(tmp_path / "study.toml")
    assert "tune prim: primitive in two_rooms, 2 trials" in "\n".join(plan(study))
    assert main(["study", str(tmp_path / "study.toml"), "--dry-run"]) == 0
    assert not (tmp_path / "out").exists()
    tables = run_study(study, tmp_path / "out", LocalExecutor(1))
    assert len(tables["two"]) == 2 + 6  # header, rule, two pairs at two checkpoints, a window
    assert "| primitive-tuned | primitive | 3,000 |" in tables["two"][2]
    assert "| primitive-tuned | primitive | 3,000–5,000 |" in tables["two"][4]
    assert (tmp_path / "out" / "tables" / "two.csv").read_text().count("\n") == 7
    assert update_page(tmp_path / "page.md", tables) == ["two"]
    page = (tmp_path / "page.md").read_text()
    assert "old" not in page and page.startswith("# A page") and page.endswith("end\n")
    assert "| eager | primitive | 6,000 |" in page
    assert tables["summary"][0] == "| B against A | two at 6k |"
    assert tables["summary"][2].startswith("| `eager` against `primitive` | ")
    assert "table:tuning" not in page  # a page holds the tables it shows
    evaluation = tables["evaluation"]  # an agent a row, an evaluation a column
    assert evaluation[0] == "| agent | ε = 0 (greedy) | ε = 0.1, learning on (learning) |"
    assert [r.split(" | ")[0] for r in evaluation[2:]] == [
        "| `scripted (ceiling)`", "| `primitive-tuned`", "| `primitive`", "| `eager`"]  # fmt: skip
    csv_file = tmp_path / "out" / "folders" / "two" / "evaluation-learning.csv"
    assert all(r.learning and r.epsilon == 0.1 for r in read_evaluation(csv_file.parent, csv_file.name)
               if not r.agent.startswith("scripted"))  # fmt: skip
    evaluated = csv_file.stat().st_mtime_ns
    (tmp_path / "other.md").write_text("no markers\n")
    with pytest.raises(ConfigError, match="holds no table's markers"):
        update_page(tmp_path / "other.md", tables)
    before = (tmp_path / "out" / "folders" / "two" / "runs" / "primitive-0.npz").stat().st_mtime_ns
    assert main(["study", str(tmp_path / "study.toml"), "-o", str(tmp_path / "out"),
                 "--workers", "1"]) == 0  # fmt: skip
    after = (tmp_path / "out" / "folders" / "two" / "runs" / "primitive-0.npz").stat().st_mtime_ns
    assert before == after  # resumed: nothing run again
    assert csv_file.stat().st_mtime_ns == evaluated  # nor evaluated again


@pytest.mark.parametrize(
    ("edit", "needle"),
    [
        (lambda s: s.replace('"tuned:prim"', '"tuned:nope"'), "is no tuning of the study"),
        (lambda s: s.replace('folders = ["two"]', 'folders = ["three"]'), "not folders of"),
        (
            lambda s: s.replace("runs = 2\nsteps = 6000", "runs = 2\nsteps = 6000\nwho = 1"),
            "unknown key",
        ),
        (lambda s: s.replace('"{agent}"', '"nosuch.toml"'), "nosuch.toml"),
        (lambda s: s.replace("[[3000, 5000]]", "[[5000, 5000]]"), "0 <= start < end"),
        (
            lambda s: s.replace("curve_stride = 1000", 'curve_stride = 1000\ninit_from = "two"'),
            "need each other",
        ),
        (lambda s: s.replace("save_agents = true", ""), "saves its agents"),
        (lambda s: s.replace("epsilon = 0.1", "epsilon = 2.0"), "evaluations[1].epsilon"),
        (lambda s: s + '\n[study]\nname = "again"\n', "not valid TOML"),
        (lambda s: s + '[[tables]]\nname = "t"\ntunes = ["nope"]\n', "not tunings of the"),
        (lambda s: s + '[[tables]]\nname = "t"\ntunes = ["prim"]\nat = [1]\n', "nothing else"),
    ],
)
def test_a_bad_study_file_is_one_line_naming_it(edit, needle, tmp_path, capsys):
    (tmp_path / "study.toml").write_text(edit(STUDY).format(agent="doorway"))
    code = main(["study", str(tmp_path / "study.toml"), "--dry-run"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and needle in err and "study.toml" in err, err


ALONE = """
[[folders]]
name = "alone"
agents = ["primitive"]
runs = 1
steps = 3000
seed = 12
curve_stride = 1000

[[tables]]
name = "alone"
folders = ["alone"]
pairs = [["primitive", "primitive"]]
at = [3000]

[[tables]]
name = "chosen"
tunes = ["prim"]
"""


def test_only_a_table_s_part_of_a_study_is_kept_with_what_it_runs_after(tmp_path):
    (tmp_path / "study.toml").write_text(STUDY.format(agent="doorway") + ALONE)
    study = read_study(tmp_path / "study.toml")
    two = needed_by(study, ["two"])
    assert [f.name for f in two.folders] == ["two"] and two.tune_names == ["prim"]
    assert [t.name for t in two.tables] == ["two"] and two.evaluations == ()
    summary = needed_by(study, ["summary"])  # a summary keeps the tables it reads
    assert [t.name for t in summary.tables] == ["two", "summary"]
    tuning = needed_by(study, ["tuning"])
    assert tuning.tune_names == ["prim"] and tuning.folders == () and tuning.tables == ()
    alone = needed_by(study, ["alone"])
    assert [f.name for f in alone.folders] == ["alone"] and alone.tunes == ()
    chosen = needed_by(study, ["chosen"])  # a table of tunings runs them, and no folder
    assert chosen.tune_names == ["prim"] and chosen.folders == ()
    with pytest.raises(ConfigError, match="not tables of the study") as err:
        needed_by(study, ["alone", "nope"])
    assert err.value.field == "--only" and err.value.value == ["nope"]


def test_only_runs_and_rewrites_the_tables_named_and_nothing_else(tmp_path, capsys):
    (tmp_path / "study.toml").write_text(STUDY.format(agent="doorway") + ALONE)
    page = "<!-- table:alone -->\nold\n<!-- /table:alone -->\n<!-- table:tuning -->\nkept\n" \
           "<!-- /table:tuning -->\n"  # fmt: skip
    (tmp_path / "page.md").write_text(page)
    args = ["study", str(tmp_path / "study.toml"), "-o", str(tmp_path / "out"), "--only", "alone"]
    assert main([*args, "--dry-run"]) == 0
    listed = capsys.readouterr().out
    assert "0 tunings, 1 folder, 1 table\n" in listed and "folder alone" in listed
    assert not (tmp_path / "out").exists()
    assert main([*args, "--workers", "1"]) == 0
    assert sorted(p.name for p in (tmp_path / "out" / "folders").iterdir()) == ["alone"]
    assert not (tmp_path / "out" / "tune").exists()  # the other table's tuning never ran
    assert not (tmp_path / "out" / "tables.md").exists()  # the whole study's, not a part's
    assert (tmp_path / "out" / "tables" / "alone.csv").exists()
    tables = run_study(read_study(tmp_path / "study.toml"), tmp_path / "out", LocalExecutor(1),
                       ["chosen"])  # fmt: skip
    assert list(tables) == ["chosen"] and len(tables["chosen"]) == 3  # header, rule, its row
    assert tables["chosen"][2].startswith("| prim | primitive | two_rooms | initial_value = ")
    assert not (tmp_path / "out" / "folders" / "two").exists()
    assert main([*args, "--update", str(tmp_path / "page.md")]) == 0
    text = (tmp_path / "page.md").read_text()
    assert "old" not in text and "| primitive | primitive | 3,000 |" in text and "kept" in text
    code = main(["study", str(tmp_path / "study.toml"), "-o", str(tmp_path / "out"), "--update",
                 str(tmp_path / "page.md")])  # fmt: skip
    err = capsys.readouterr().err  # the whole study's tables need the folders that never ran
    assert code == 2 and err.count("\n") == 1, err


def test_a_tuning_written_before_a_switch_left_or_came_is_the_same_tuning():
    """A kind's repr held the retired keys at their only values, and not the added ones; it
    still names this tuning, and at another value it does not."""
    from acquire_pymunk.experiments import tune as T

    new = T._describe(SPEC)
    assert ", trace_decay=0.0" in new
    old = (
        new.replace(", epsilon=", ", macro_off_policy=True, epsilon=", 1)
        .replace(", doorway_macros=", ", doorway_initiation=\\'room\\', doorway_macros=", 1)
        .replace(", trace_decay=0.0", "")
    )
    same = T._comparable
    assert old != new and same(old) == same(new)
    assert same(old.replace("policy=True", "policy=False")) != same(new)
    assert same(new.replace("trace_decay=0.0", "trace_decay=0.5")) != same(old)


def test_a_tuning_whose_kind_held_a_retired_table_is_the_same_tuning():
    """An acQuire kind's repr held the ``auto`` filter's thresholds (a dataclass) and an unset
    ``macro_initial_value``; at those values it is this tuning, at others it is not."""
    from acquire_pymunk.experiments import tune as T

    new = T._describe(TuneSpec("acquire", SPACE, runs=2, steps=8_000, seed=3))
    auto = ("AutoFilterConfig(min_excess_support=0.3, prune_every=1000, prune_min_executions=20, "
            "prune_min_success=0.25, prune_age=50000, prune_min_greedy=0.002)")  # fmt: skip
    old = new.replace(", macro_alpha=", ", macro_initial_value=None, macro_alpha=", 1).replace(
        ", subgoal_source=", f", auto={auto}, subgoal_source=", 1
    )
    same = T._comparable
    assert old != new and same(old) == same(new)
    assert same(old.replace("prune_age=50000", "prune_age=9")) != same(new)
    assert same(old.replace("initial_value=None", "initial_value=0.5")) != same(new)


def test_every_results_page_is_fed_by_a_published_study_file():
    """Each page under docs/results holds generated tables, and one study file there has every
    table the page shows (so ``study FILE --update PAGE`` rewrites them all)."""
    import re
    import tomllib
    from pathlib import Path

    results = Path(__file__).resolve().parents[2] / "docs" / "results"
    tables = {}
    for path in sorted(results.glob("*.toml")):
        if "study" in tomllib.loads(path.read_text()):
            study = read_study(path)  # reads and checks every agent and scenario it names
            assert (results / study.page).is_file(), path
            names = {t.name for t in study.tables}
            names |= {"tuning"} if study.tunes else set()
            names |= {"evaluation"} if study.evaluations else set()
            tables[path.name] = names
    for page in sorted(results.glob("*.md")):
        shown = set(re.findall(r"<!-- table:([\w.-]+) -->", page.read_text()))
        assert shown, f"{page.name} holds no generated table"
        assert any(shown <= names for names in tables.values()), (page.name, shown)


def test_a_plan_names_the_one_scenario_file_its_tunings_and_folders_run():
    from pathlib import Path

    results = Path(__file__).resolve().parents[2] / "docs" / "results"
    lines = [line for line in plan(read_study(results / "fair.toml")) if "nine_rooms:" in line]
    assert {line.split(":")[0].split()[0] for line in lines} == {"tune", "folder"}
    assert all(f" in {results / 'scenarios' / 'nine_rooms.toml'}, " in line for line in lines)
