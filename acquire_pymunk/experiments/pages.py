"""A study's tables and the pages they feed: ``DIR/tables.md``, ``DIR/tables/NAME.csv``, and a
results page's tables between ``<!-- table:NAME -->`` and ``<!-- /table:NAME -->`` markers
(``study FILE --update PAGE.md``; the rest of the page is left as it is)."""

from __future__ import annotations

import csv
import io
import re
from pathlib import Path
from typing import TYPE_CHECKING, Any

from acquire_pymunk.errors import ConfigError

if TYPE_CHECKING:
    from acquire_pymunk.experiments.study import Study, TableSpec

__all__ = ["evaluation_table", "study_tables", "summary_lines", "tuning_lines", "update_page"]


def study_tables(
    study: Study, out_dir: str | Path, names: list[str] | None = None
) -> dict[str, list[str]]:
    """Write ``DIR/tables.md`` and ``DIR/tables/NAME.csv`` from the finished folders (``names``:
    only those tables' CSV files, from the part of the study that ``needed_by`` keeps;
    ``tables.md`` stays the whole study's)."""
    from dataclasses import astuple

    from acquire_pymunk.experiments.results import write_text_atomic
    from acquire_pymunk.experiments.tables import COLUMNS, markdown

    out = Path(out_dir)
    (out / "tables").mkdir(parents=True, exist_ok=True)
    tables, doc = {}, [f"# {study.name}: tables", ""]
    by_name = {t.name: t for t in study.tables}
    for t in study.tables:
        if names is not None and t.name not in names:
            continue  # a table that a named one summarises: its folders are read there
        if t.tunes:
            tables[t.name] = tuning_lines(study, out, t.tunes)
            doc += [f"## {t.name}", "", *tables[t.name], ""]
            continue
        if t.of:
            groups = [(n, _rows(out, by_name[n].folders, t)) for n in t.of]
            tables[t.name] = summary_lines(groups, list(t.pairs), list(t.at))
            rows = [r for _, rs in groups for r in rs]
        else:
            rows = _rows(out, t.folders, t)
            tables[t.name] = markdown(rows)
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(COLUMNS)
        w.writerows(astuple(r) for r in rows)
        write_text_atomic(out / "tables" / f"{t.name}.csv", buf.getvalue())
        doc += [f"## {t.name}", "", *tables[t.name], ""]
    if study.evaluations and (names is None or "evaluation" in names):
        tables["evaluation"] = evaluation_table(study, out)
        doc += ["## evaluation", "", *tables["evaluation"], ""]
    if study.tunes and (names is None or "tuning" in names):
        tables["tuning"] = tuning_lines(study, out)
        doc += ["## tuning", "", *tables["tuning"], ""]
    if names is None:
        write_text_atomic(out / "tables.md", "\n".join(doc))
    return tables


def _rows(out: Path, folders: tuple[str, ...], t: TableSpec) -> list:
    """The paired rows of ``t``'s pairs over ``folders`` (merged, by root seed)."""
    from acquire_pymunk.experiments.folder import open_folder
    from acquire_pymunk.experiments.runner import load_results
    from acquire_pymunk.experiments.tables import paired_rows

    results = []
    for name in folders:
        path = out / "folders" / name
        seed = open_folder(path).config.seed
        results += [(seed, r) for r in load_results(path)]
    return paired_rows(results, list(t.pairs), list(t.at), t.seed, t.pool, list(t.windows))


def summary_lines(groups: list[tuple[str, list]], pairs: list, at: list[int]) -> list[str]:
    """One row per pair, a column per (group, checkpoint): the ratio of means and the paired
    difference with its 95 % CI, in bold where the CI is above zero."""
    cols = [(g, n) for g, _ in groups for n in at]
    head = "| B against A | " + " | ".join(f"{g} at {_steps(n)}" for g, n in cols) + " |"
    lines = [head, "|---|" + "---|" * len(cols)]
    cells = {(g, r.b, r.a, r.steps): r for g, rows in groups for r in rows}
    for b, a in pairs:
        row = []
        for g, n in cols:
            r = cells[(g, b, a, n)]
            text = f"{r.ratio:.2f}×, {r.difference:+,.0f} [{r.ci_low:+,.0f}, {r.ci_high:+,.0f}]"
            row.append(f"**{text}**" if r.ci_low > 0 else text)
        lines.append(f"| `{b}` against `{a}` | " + " | ".join(row) + " |")
    return lines


def _steps(n: int) -> str:
    return f"{n // 1_000_000}M" if n % 1_000_000 == 0 else f"{n // 1000}k"


def evaluation_table(study: Study, out: Path) -> list[str]:
    """Food per 10k steps, mean [95 % CI] over the saved agents: an agent a row (the scripted
    forager's ceiling first), an evaluation a column."""
    import numpy as np

    from acquire_pymunk.experiments.evaluate import SCRIPTED, read_evaluation
    from acquire_pymunk.experiments.folder import open_folder
    from acquire_pymunk.experiments.stats import mean_ci

    columns = []
    for e in study.evaluations:
        rows = read_evaluation(out / "folders" / e.folder, e.file)
        if rows is None:
            raise ConfigError("evaluations", e.name, "has not run (run the study first)")
        columns.append((e, rows))
    seen = {r.agent for _, rows in columns for r in rows}
    folders = dict.fromkeys(e.folder for e in study.evaluations)
    order = [n for f in folders for n in open_folder(out / "folders" / f).config.names]
    agents = list(dict.fromkeys([SCRIPTED, *order, *sorted(seen)]))
    agents = [a for a in agents if a in seen]  # the folders' order, the ceiling first
    head = [f"ε = {e.epsilon:g}{', learning on' if e.learning else ''} ({e.name})"
            for e, _ in columns]  # fmt: skip
    lines = ["| agent | " + " | ".join(head) + " |", "|---|" + "---|" * len(columns)]
    for agent in agents:
        cells = []
        for i, (_, rows) in enumerate(columns):
            x = np.array([r.food_per_10k for r in rows if r.agent == agent])
            if not len(x):
                cells.append("–")
                continue
            lo, hi = mean_ci(x, np.random.SeedSequence(i))
            cells.append(f"{x.mean():.1f} [{lo:.1f}, {hi:.1f}]")
        lines.append(f"| `{agent}` | " + " | ".join(cells) + " |")
    return lines


def tuning_lines(study: Study, out: Path, names: tuple[str, ...] = ()) -> list[str]:
    """A table of every tuning (or of those ``names``): the values it chose, and their pilot
    score against the worst point's and the default's (the point whose values are the kind's
    own, if the grid has it)."""
    from acquire_pymunk.experiments.tune import TRIALS_FILE

    lines = ["| tuning | agent | world | chosen | pilot score (CI) | worst point | the kind's own |",
             "|---|---|---|---|---|---|---|"]  # fmt: skip
    for name, spec in study.tunes:
        if names and name not in names:
            continue
        with (out / "tune" / name / TRIALS_FILE).open(encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
        keys = spec.keys()
        best = max(rows, key=lambda r: (float(r["score"]), -int(r["point"])))
        worst = min(rows, key=lambda r: float(r["score"]))
        own = [r for r in rows if all(_same_value(spec.kind, k, r[k]) for k in keys)]
        chosen = ", ".join(f"{k} = {best[k]}" for k in keys)
        score = f"{float(best['score']):,.0f} [{float(best['ci_low']):,.0f}, {float(best['ci_high']):,.0f}]"
        mine = f"{float(own[0]['score']):,.0f}" if own else "–"
        lines.append(f"| {name} | {spec.kind.name} | {Path(spec.scenario).stem} | {chosen} | "
                     f"{score} | {float(worst['score']):,.0f} | {mine} |")  # fmt: skip
    return lines


def _same_value(kind: Any, key: str, text: str) -> bool:
    """Whether ``kind``'s own value of ``key`` is ``text`` (a point of its tuning's grid)."""
    for part in (kind.learning, kind.discovery):
        if part is not None and hasattr(part, key):
            value = getattr(part, key)
            try:
                return type(value)(text) == value if value is not None else text == "none"
            except (TypeError, ValueError):
                return False
    return False


def update_page(page: str | Path, tables: dict[str, list[str]]) -> list[str]:
    """Rewrite each table of ``tables`` between its markers in ``page`` (a page holds the
    tables it shows: a README only the summary); the names rewritten.

    Raises:
        ConfigError: for a page that holds none of them.
    """
    from acquire_pymunk.experiments.results import write_text_atomic

    path = Path(page)
    text = path.read_text(encoding="utf-8")
    done = []
    for name, lines in tables.items():
        begin, end = f"<!-- table:{name} -->", f"<!-- /table:{name} -->"
        pattern = re.compile(re.escape(begin) + r".*?" + re.escape(end), re.S)
        if not pattern.search(text):
            continue
        block = "\n".join([begin, *lines, end])
        text = pattern.sub(lambda _, block=block: block, text, count=1)
        done.append(name)
    if not done:
        raise ConfigError("--update", str(path), f"holds no table's markers (<!-- table:NAME --> "
                          f"… <!-- /table:NAME -->; NAME one of {sorted(tables)})")  # fmt: skip
    write_text_atomic(path, text)
    return done
