"""`dawr-mj --help` and each command's: fast (nothing heavy imported), complete, with examples."""

import argparse
import glob
import os
import shlex
import subprocess
import sys

from dawr_mj.runners.cli import _parser
from tests.conftest import ROOT, run_cli

HEAVY = ("mujoco", "pinocchio", "numba", "rerun", "matplotlib", "numpy", "pydantic", "yaml")
"""Kept out of the parse and help path. The first five cost about a second together; numpy,
pydantic and yaml (the scenario schema) are not needed to print help either."""


def _commands() -> dict[str, argparse.ArgumentParser]:
    (sub,) = [a for a in _parser()._actions if isinstance(a, argparse._SubParsersAction)]
    return dict(sub.choices)


def test_help_imports_nothing_heavy():
    commands = ["--help"] + [f"{c} --help" for c in _commands()]
    code = (
        "import sys\n"
        "from dawr_mj.runners.cli import main\n"
        f"for args in {commands!r}:\n"
        "    try:\n"
        "        main(args.split())\n"
        "    except SystemExit as exc:\n"
        "        assert exc.code == 0, (args, exc.code)\n"
        f"print(sorted(m for m in {HEAVY!r} if m in sys.modules))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1] == "[]"


def test_every_argument_has_a_help_text():
    parsers = {"dawr-mj": _parser(), **{f"dawr-mj {name}": p for name, p in _commands().items()}}
    missing = [
        f"{prog} {action.dest}"
        for prog, parser in parsers.items()
        for action in parser._actions
        if not isinstance(action, argparse._HelpAction) and not (action.help or "").strip()
    ]
    assert missing == []
    assert all(parser.description for parser in parsers.values())


def test_the_top_level_help_gives_examples_exit_codes_and_where_the_scenarios_are():
    proc = run_cli("--help")
    assert proc.returncode == 0 and proc.stderr == ""
    out = proc.stdout
    for command in _commands():
        assert f"\n    {command} " in out, command  # listed with its one-line summary
    assert "scenarios/ of a source checkout" in out
    for example in ("dawr-mj run scenarios/paper_position.yaml", "dawr-mj compare ", "dawr-mj check",
                    "dawr-mj sweep scenarios/sweeps/uncertainty_position.yaml", "dawr-mj study "):
        assert f"\n  {example}" in out, example
    codes = out[out.index("\nexit codes:\n"):]
    for line in ("0    success", "1    a check failed", "2    bad input", "3    a law failed mid-run",
                 "130  interrupted"):
        assert f"\n  {line}" in codes, line


def test_every_command_help_exits_0_and_shows_examples():
    for command in _commands():
        proc = run_cli(command, "--help")
        assert proc.returncode == 0 and proc.stderr == "", command
        assert proc.stdout.startswith(f"usage: dawr-mj {command} "), command
        if command != "models":  # it takes no arguments
            assert "\nexamples:\n  dawr-mj " in proc.stdout, command


def _examples() -> list[str]:
    texts = [_parser().epilog] + [p.epilog or "" for p in _commands().values()]
    return [line.split("#")[0].strip() for text in texts for line in text.splitlines()
            if line.startswith("  dawr-mj ")]


def test_every_example_parses_and_names_files_that_exist():
    examples = _examples()
    assert len(examples) >= 15
    for example in examples:
        args = shlex.split(example)[1:]
        args = args[: args.index(">")] if ">" in args else args  # a shell redirection
        _parser().parse_args(args)  # exits (2) on an argument the parser does not take
        for arg in args:
            if arg.startswith("scenarios/"):
                assert glob.glob(str(ROOT / arg)), f"{example}: {arg} does not exist"
