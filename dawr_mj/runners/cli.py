"""The `dawr-mj` command line: the parser, a function per command that adds its arguments and its
implementation (`dawr_mj.runners.commands`), and `main`, which runs the command. Exit codes: 0
success, 1 a failed check, 2 bad input, 3 a law failed mid-run (run, compare), 130 interrupted, 143
terminated (SIGTERM: sweep, study, replay).

Parsing and `--help` import nothing heavy: each command imports what it needs when it runs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import NoReturn

from dawr_mj.errors import DawrError
from dawr_mj.runners.commands.bench import bench as _bench
from dawr_mj.runners.commands.check import check as _check
from dawr_mj.runners.commands.exits import EXIT_BAD_INPUT, EXIT_INTERRUPTED
from dawr_mj.runners.commands.metrics import metrics as _metrics
from dawr_mj.runners.commands.models import models as _models
from dawr_mj.runners.commands.numbers import numbers as _numbers
from dawr_mj.runners.commands.replay import replay as _replay
from dawr_mj.runners.commands.run import run as _run
from dawr_mj.runners.commands.suite import suite as _suite
from dawr_mj.runners.commands.sweep import study as _study
from dawr_mj.runners.commands.sweep import sweep as _sweep
from dawr_mj.runners.lifetime import exit_skipping_teardown, prepare_process

DESCRIPTION = """\
Anti-windup experiments on robot arms: MuJoCo simulates the arm, Pinocchio is
the controller's model, and the paper's compensator (daw) runs beside the usual
fixes (conditional integration, back-calculation, clamping); every run is
measured against its unsaturated twin.

An experiment is a YAML scenario: robot, plant, controller, reference,
disturbances, compensators and expect: bounds. The shipped scenarios are in
scenarios/ of a source checkout, the sweep specs in scenarios/sweeps/;
`dawr-mj models` lists the robots a scenario may name."""

EPILOG = """\
examples:
  dawr-mj run scenarios/paper_position.yaml    # the paper's sec. 5.1
  dawr-mj compare scenarios/panda_push.yaml    # every built-in compensator
  dawr-mj check                                # every expect: block (as CI)
  dawr-mj metrics                              # what each metric and column means
  dawr-mj sweep scenarios/sweeps/uncertainty_position.yaml
  dawr-mj study scenarios/sweeps/robustness_position_*.yaml --figure study.png
  dawr-mj numbers README.md --check            # README's numbers against the code

exit codes:
  0    success
  1    a check failed: an expect: bound does not hold (dawr-mj check)
  2    bad input: one line per problem, naming the file, the field, the value
       and what is allowed
  3    a law failed mid-run (run, compare): it raised or gave back what is
       not x_c; its row ends there, every other row and file is written
  130  interrupted (Ctrl-C): files are written whole or not at all
  143  terminated (SIGTERM) during a sweep, study or replay: stopped as on Ctrl-C"""


NUMBERS_DESCRIPTION = (
    "Rewrite, in each FILE, the part between every <!-- numbers:NAME:begin --> and\n"
    "<!-- numbers:NAME:end --> line with block NAME, made from runs of the shipped scenarios;\n"
    "the rest of the file stays as it is. Study blocks (sweeps of up to 10,000 points) are\n"
    "made only with --with-studies, which runs or resumes their sweeps into RUNS/NAME;\n"
    "otherwise their stamp (the SHA-256 of their specs and scenarios, the MuJoCo version)\n"
    "is checked against today's files and uv.lock. With --check nothing is written: exit 1\n"
    "and a diff for each stale block."
)


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):  # the examples keep their lines: argparse would refill them
        kwargs.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str):  # argparse's own exit code 2 is ours too; keep its message short
        self.print_usage(sys.stderr)
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def _examples(*lines: str) -> str:
    return "examples:\n" + "\n".join(f"  {line}" for line in lines)


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="dawr-mj", description=DESCRIPTION, epilog=EPILOG)
    sub = parser.add_subparsers(
        dest="command", required=True, parser_class=_Parser, title="commands", metavar="COMMAND",
        help="`dawr-mj COMMAND --help` shows its arguments and examples",
    )
    for add_command in (_add_run, _add_compare, _add_check, _add_models, _add_metrics, _add_study, _add_bench,
                        _add_replay, _add_sweep, _add_suite, _add_numbers):
        add_command(sub)  # each sets its parser's `handler`, which `main` calls with the arguments
    return parser


def _add_run(sub) -> None:
    _add_scenario_command(
        sub, "run", help="run a scenario: table, metrics.json, recording, figures",
        description="Run the scenario's compensators and the unsaturated twin; print the metrics\n"
        "table; write metrics.json, recording.rrd (rerun) and the figures to --out.",
        examples=("dawr-mj run scenarios/paper_position.yaml",
                  "dawr-mj run scenarios/paper_position.yaml --set disturbances.0.value=80 --no-rerun"),
    )


def _add_compare(sub) -> None:
    _add_scenario_command(
        sub, "compare", help="run every compensator on a scenario: table, metrics.json, overlay figure",
        description="Run every built-in compensator (`dawr-mj models` lists them), the scenario's own\n"
        "laws (plugins it lists) and the twin on the scenario, with its parameters for the\n"
        "laws it lists; print and write what `run` does.",
        examples=("dawr-mj compare scenarios/paper_force.yaml",
                  "dawr-mj compare scenarios/panda_push.yaml --out runs/push --no-rerun",
                  "dawr-mj compare scenarios/panda_push.yaml --wide    # every metric of every joint"),
    )


def _add_scenario_command(sub, name: str, *, help: str, description: str, examples: tuple[str, ...]) -> None:
    """`run` or `compare`: they take the same arguments and differ only in the laws they run."""
    run = sub.add_parser(name, help=help, description=description, epilog=_examples(*examples))
    run.set_defaults(handler=_run)
    run.add_argument("scenario", type=Path, metavar="SCENARIO", help="the scenario file (YAML)")
    run.add_argument(
        "--out", type=_folder, default=None, metavar="DIR", help="output folder (default: runs/NAME)"
    )
    run.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY.PATH=VALUE",
        help="override a scenario field (value parsed as YAML); repeatable",
    )
    run.add_argument("--no-rerun", action="store_true", help="do not write recording.rrd")
    run.add_argument(
        "--no-sensitivity", action="store_true",
        help="do not run every row again from an initial state 1e-9 of each joint's range away "
        "(it marks the rows whose numbers are chaotic, ~ in the table, for 1.2-1.8 x the simulation "
        "time: a few %% of a whole run with its figures)",
    )
    run.add_argument(
        "--wide", action="store_true",
        help="print every metric of every output (one line per output, over 100 columns) instead "
        "of the headline: one line per law, the best marked",
    )
    _add_figure_arguments(run)
    _add_quiet(run)


def _add_check(sub) -> None:
    check = sub.add_parser(
        "check", help="run scenarios, evaluate their expect: blocks; exit 1 if any fails",
        description="Run scenarios and evaluate their expect: blocks, one row per bound (PASS or\n"
        "FAIL). Every row also runs from an initial state moved by 1e-9 of each joint's\n"
        "range; a bound on a metric that this moves by more than 1 % is REFUSED (it fails):\n"
        "such a number changes with a MuJoCo release. Exit 0 if every bound holds, 1 if one\n"
        "fails, 2 on bad input (then nothing runs).",
        epilog=_examples(
            "dawr-mj check", "dawr-mj check scenarios/paper_position.yaml scenarios/paper_force.yaml"
        ),
    )
    check.set_defaults(handler=_check)
    check.add_argument(
        "paths",
        type=Path,
        nargs="*",
        default=[Path("scenarios")],
        metavar="PATH",
        help="scenario files or folders (default: scenarios/); in a folder, every scenario with an "
        "expect: block",
    )
    _add_quiet(check)


def _add_models(sub) -> None:
    models = sub.add_parser(
        "models", help="list the robots that load, the built-in laws and the installed plugin laws",
        description="List the robots a scenario may name (robot.name): DOF, effort limits and\n"
        "the model parity (Pinocchio against MuJoCo), and under each its joints, each with its\n"
        "range and effort limit; then the compensators a scenario may\n"
        "name, each built-in with what it does, and the laws installed in the entry point\n"
        "group dawr_mj.compensators.",
    )
    models.set_defaults(handler=_models)


def _add_metrics(sub) -> None:
    metrics = sub.add_parser(
        "metrics", help="list every metric with its unit and definition, and the table's columns",
        description="List every metric of metrics.json with its unit and what it measures, the\n"
        "columns of the headline table that run and compare print, and the runaway flags.",
        epilog=_examples("dawr-mj metrics"),
    )
    metrics.set_defaults(handler=_metrics)


def _add_study(sub) -> None:
    study = sub.add_parser(
        "study", help="run one-axis sweep specs (resumed) and draw them side by side",
        description="Run one-axis sweep specs, each into ROOT/NAME and resumed there, and draw them\n"
        "side by side in one figure.",
        epilog=_examples("dawr-mj study scenarios/sweeps/robustness_position_*.yaml --figure robust.png"),
    )
    study.set_defaults(handler=_study)
    study.add_argument(
        "specs", type=Path, nargs="+", metavar="SPEC", help="sweep spec files (YAML), one axis each"
    )
    study.add_argument("--figure", type=Path, required=True, metavar="FILE",
                       help="the figure to write, in its suffix's format: .png, .pdf or .svg")
    study.add_argument(
        "--root", type=_folder, default=Path("runs"), help="each sweep's folder is ROOT/NAME (default: runs)"
    )
    study.add_argument(
        "--workers", type=_positive_int, default=None, metavar="N", help="worker processes (default: CPUs)"
    )
    study.add_argument("--title", default="", help="the figure's title")
    _add_quiet(study)


def _add_bench(sub) -> None:
    bench = sub.add_parser(
        "bench", help="time the closed loop against the compiled floor",
        description="Time the closed loop against the compiled floor (a bare mj_step loop plus one\n"
        "Pinocchio rnea, same process, same 7-DOF model). Needs a checkout's scenarios/.",
        epilog=_examples("dawr-mj bench --quick", "dawr-mj bench --json > bench.json"),
    )
    bench.set_defaults(handler=_bench)
    bench.add_argument("--json", action="store_true", help="print one JSON document instead of a report")
    bench.add_argument(
        "--steps", type=int, default=None, help="plant steps per timed run (default 2000; 500 with --quick)"
    )
    bench.add_argument(
        "--repeats", type=int, default=None, help="interleaved rounds, medians (default 5; 3 with --quick)"
    )
    bench.add_argument("--batch", type=int, default=16, help="rows of the batched run (default 16)")
    bench.add_argument(
        "--quick",
        action="store_true",
        help="fewer steps and repeats; only the workloads (no scaling, MuJoCo batch, recording, end to end)",
    )
    _add_quiet(bench)


def _add_replay(sub) -> None:
    replay = sub.add_parser(
        "replay", help="open a recording (run folder or .rrd file) in the rerun viewer",
        description="Open a recording in the rerun viewer (its server on 127.0.0.1); without a display,\n"
        "say so, name --web and --screenshot, and give the command to run where there is one.\n"
        "With --screenshot T --out FILE.png, render the viewer headless at sim time T instead\n"
        "(software Vulkan is enough). With --web, serve rerun's web viewer on 127.0.0.1 and print\n"
        "the URL to open; Ctrl-C stops it.",
        epilog=_examples("dawr-mj replay runs/paper_position",
                         "dawr-mj replay runs/paper_position --screenshot 4.0 --out release.png",
                         "dawr-mj replay runs/paper_position --web --port 9090"),
    )
    replay.set_defaults(handler=_replay)
    replay.add_argument("path", type=Path, metavar="PATH", help="a run folder or an .rrd file")
    replay.add_argument("--screenshot", type=float, default=None, metavar="T",
                        help="sim time [s] to render the viewer at, headless (needs --out)")
    replay.add_argument("--out", type=Path, default=None, metavar="FILE.png",
                        help="where --screenshot writes its PNG")
    replay.add_argument("--web", action="store_true",
                        help="serve the web viewer on 127.0.0.1 until Ctrl-C, print the URL to open")
    replay.add_argument("--port", type=_port, default=None, metavar="N",
                        help="with --web: the web viewer's HTTP port (default: a free one)")


def _add_sweep(sub) -> None:
    sweep = sub.add_parser(
        "sweep", help="run a sweep spec: DIR/results.parquet and DIR/summary.png",
        description="Run every point of a sweep spec (a base scenario and a grid or random samples)\n"
        "into DIR/results.parquet, a row per point and compensator; draw DIR/summary.png.",
        epilog=_examples(
            "dawr-mj sweep scenarios/sweeps/uncertainty_position.yaml",
            "dawr-mj sweep scenarios/sweeps/uncertainty_position.yaml --workers 4 --resume",
        ),
    )
    sweep.set_defaults(handler=_sweep)
    sweep.add_argument("spec", type=Path, metavar="SPEC", help="the sweep spec file (YAML)")
    sweep.add_argument(
        "--executor",
        choices=("local", "ray"),
        default="local",
        help="local: a process pool here (default); ray: Ray tasks",
    )
    sweep.add_argument(
        "--workers", type=_positive_int, default=None, metavar="N", help="worker processes (default: CPUs)"
    )
    sweep.add_argument("--address", default=None, help="with --executor ray: the cluster to join")
    sweep.add_argument(
        "--out", type=_folder, default=None, metavar="DIR", help="output folder (default: runs/NAME)"
    )
    sweep.add_argument("--resume", action="store_true", help="run only the points not yet in --out")
    sweep.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY.PATH=VALUE",
        help="override a field of the base scenario for every point, as run --set does (after the "
        "spec's set:, before the axes, which it may not name); repeatable",
    )
    sweep.add_argument(
        "--limit", type=_positive_int, default=None, metavar="N",
        help="run only the first N points (grid order); --resume later runs the rest",
    )
    sweep.add_argument(
        "--batch", type=_positive_int, default=None, metavar="N",
        help="at most N points per batched simulation (default: a chunk's; points that differ only in "
        "friction, limits, masses, gains or disturbance values run as rows of one); 1 runs every point "
        "on its own. The table is the same either way",
    )
    sweep.add_argument(
        "--dry-run", action="store_true", help="list the points and an estimated time; run and write nothing"
    )
    _add_quiet(sweep)


def _add_suite(sub) -> None:
    suite = sub.add_parser(
        "suite", help="the benchmark suite: every law on every suite scenario, a league table",
        description="Run every law (built-ins and plugins) on every scenario of scenarios/suite/,\n"
        "and each file's variants (NAME+VARIANT), the baselines also at their best setting per\n"
        "scenario; print each law's mean rank per metric, and write DIR/league.md (a table per\n"
        "metric), league.csv, suite_heatmap.png, suite.json, timing.json and each scenario's\n"
        "NAME.metrics.json.",
        epilog=_examples("dawr-mj suite --out runs/suite",
                         "dawr-mj suite --short --laws none,daw,backcalc "
                         "--scenarios paper_position,paper_position+tanh",
                         "dawr-mj suite --out /tmp/suite --readme README.md   # README's suite tables"),
    )
    suite.set_defaults(handler=_suite)
    suite.add_argument("--out", type=_folder, default=Path("runs") / "suite", metavar="DIR",
                       help="output folder (default: runs/suite)")
    suite.add_argument("--laws", type=_names_of("law names"), default=None, metavar="LAW[,LAW...]",
                       help="only these laws (default: every built-in and plugin law)")
    suite.add_argument("--scenarios", type=_names_of("scenario names"), default=None,
                       metavar="NAME[,NAME...]",
                       help="only these suite scenarios, FILE or FILE+VARIANT (default: all of them)")
    suite.add_argument("--short", action="store_true",
                       help="the short form for CI: each scenario's suite-short: overrides (shorter runs)")
    suite.add_argument("--readme", type=Path, default=None, metavar="FILE",
                       help="also publish the suite: docs/suite/league.md and docs/figures/suite_heatmap.png "
                       "beside FILE, and FILE's part between <!-- suite:begin --> and <!-- suite:end -->")
    _add_quiet(suite)


def _add_numbers(sub) -> None:
    numbers = sub.add_parser(
        "numbers", help="regenerate the numbers README and docs quote from runs (or --check them)",
        description=NUMBERS_DESCRIPTION,
        epilog=_examples("dawr-mj numbers README.md",
                         "dawr-mj numbers README.md --check",
                         "dawr-mj numbers README.md --with-studies --workers 2"),
    )
    numbers.set_defaults(handler=_numbers)
    numbers.add_argument("files", type=Path, nargs="*", default=[Path("README.md")], metavar="FILE",
                         help="Markdown files with numbers: markers (default: README.md)")
    numbers.add_argument("--check", action="store_true",
                         help="write nothing; exit 1 naming each stale block, with a diff")
    numbers.add_argument("--with-studies", action="store_true",
                         help="also make the study blocks, running or resuming their sweeps (minutes)")
    numbers.add_argument("--only", type=_names_of("block names"), default=None, metavar="NAME[,NAME...]",
                         help="make or check only these blocks (default: every block of FILE)")
    numbers.add_argument("--runs", type=_folder, default=Path("runs"), metavar="DIR",
                         help="with --with-studies: each sweep runs into DIR/NAME (default: runs)")
    numbers.add_argument("--workers", type=_positive_int, default=None, metavar="N",
                         help="with --with-studies: worker processes (default: CPUs)")


def _add_figure_arguments(parser: argparse.ArgumentParser) -> None:
    from dawr_mj.io.figures.options import ALL_JOINTS, DEFAULT_JOINT_CAP, FORMATS, PRESETS

    parser.add_argument(
        "--joints", type=_names, default=None, metavar=f"NAME[,NAME...]|{ALL_JOINTS}",
        help="the joints the figures show, in this order, or 'all' (default: those that reach "
        f"their effort limit, the longest at it first, at most {DEFAULT_JOINT_CAP}; every joint "
        "if none does)",
    )
    parser.add_argument("--figure-format", choices=FORMATS, default="png",
                        help="the figures' file format (default: png; pdf and svg are vector)")
    parser.add_argument(
        "--figure-preset", choices=tuple(PRESETS), default="screen",
        help="screen (default); paper-1col or paper-2col: an IEEE column's width (3.5 or 7.16 in), "
        "7-8 pt text, 300 dpi",
    )


def _names_of(what: str):
    """The argument type of a comma-separated list of `what` (e.g. "joint names"), none empty."""
    def names(text: str) -> tuple[str, ...]:
        found = tuple(name.strip() for name in text.split(","))
        if not all(found):
            raise argparse.ArgumentTypeError(f"got {text!r}; {what} separated by commas, none empty")
        return found

    return names


_names = _names_of("joint names")


def _add_quiet(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--quiet", "-q", action="store_true", help="no progress on stderr (shown only on a terminal)"
    )


def _folder(text: str) -> Path:
    """A folder argument: an empty one would be the working folder, which nobody means to fill."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"got {text!r}; a folder path (use . for the working folder)")
    return Path(text)


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"got {text!r}; a positive whole number")
    return value


def _port(text: str) -> int:
    """A TCP port to listen on: 1 to 65535."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if not 1 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"got {text!r}; a TCP port, 1 to 65535")
    return value


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    args.command_line = ["dawr-mj", *(sys.argv[1:] if argv is None else argv)]
    try:
        return args.handler(args)
    except DawrError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:  # a file the harness may not read or write: the system's reason, no traceback
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"error: {where}{exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:  # every file is written atomically: nothing is left half-written
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


def entry() -> NoReturn:
    """The `dawr-mj` console script and `python -m dawr_mj`: `prepare_process`, `main`, then an
    exit without the interpreter's teardown (`lifetime.exit_skipping_teardown`: up to 1.9 s of a
    run's wall time). `main` is for a caller in Python, whose process goes on."""
    prepare_process()
    exit_skipping_teardown(main())


if __name__ == "__main__":
    entry()
