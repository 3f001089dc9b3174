"""The README's code runs as written: every Python block executes, every command line parses."""

from __future__ import annotations

import re
import shlex
import textwrap
from pathlib import Path

import pytest

from acquire_pymunk.cli import build_parser

README = Path(__file__).resolve().parent.parent / "README.md"
BLOCK = re.compile(r"^( *)```(\w*)\n(.*?)^\1```", re.M | re.S)


def _blocks(lang: str) -> list[str]:
    """The bodies of the README's ``lang`` code blocks (those inside lists dedented)."""
    return [
        textwrap.dedent(body) for _, kind, body in BLOCK.findall(README.read_text()) if kind == lang
    ]


def _commands() -> list[str]:
    commands = []
    for body in _blocks("sh"):
        joined = body.replace("\\\n", " ")
        for line in joined.splitlines():
            line = line.split("  #")[0].split(" # ")[0].strip()
            if line.startswith("acquire-pymunk "):
                commands.append(line)
    return commands


@pytest.fixture
def registries():
    """The agent and filter registries as they were (a README block may register into them)."""
    from acquire_pymunk.discovery.filters import FILTERS
    from acquire_pymunk.experiments.registry import AGENT_KINDS

    saved = dict(AGENT_KINDS), dict(FILTERS)
    yield
    for live, old in zip((AGENT_KINDS, FILTERS), saved, strict=True):
        live.clear()
        live.update(old)


@pytest.mark.parametrize("index", range(len(_blocks("python"))), ids=lambda i: f"python-{i}")
def test_python_block_runs(index, tmp_path, monkeypatch, capsys, registries):
    monkeypatch.chdir(tmp_path)
    exec(compile(_blocks("python")[index], f"README.md python block {index}", "exec"), {})


@pytest.mark.parametrize("command", _commands(), ids=lambda c: " ".join(c.split()[1:3]))
def test_command_line_parses(command):
    try:
        args = build_parser().parse_args(shlex.split(command)[1:])
    except SystemExit as done:
        pytest.fail(f"{command!r} does not parse (exit {done.code})")
    assert callable(args.func)


def test_the_readme_has_code_to_check():
    assert len(_blocks("python")) >= 4 and len(_commands()) >= 10
