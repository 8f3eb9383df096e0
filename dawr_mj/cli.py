"""The `dawr-mj` command line. Exit codes: 0 success, 1 a failed check, 2 bad input."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from dawr_mj.errors import DawrError

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # argparse's own exit code 2 is ours too; keep its message short
        self.print_usage(sys.stderr)
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="dawr-mj", description="Anti-windup experiments on robot arms (MuJoCo + Pinocchio).")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    run = sub.add_parser("run", help="run a scenario: table, metrics.json, recording, figures")
    run.add_argument("scenario", type=Path)
    run.add_argument("--out", type=Path, default=None, help="output folder (default: runs/NAME)")
    run.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY.PATH=VALUE",
                     help="override a scenario field (value parsed as YAML); repeatable")
    run.add_argument("--no-rerun", action="store_true", help="do not write recording.rrd")

    sub.add_parser("models", help="list the robots that load")

    sweep = sub.add_parser("sweep", help="run a sweep spec: DIR/results.parquet and DIR/summary.png")
    sweep.add_argument("spec", type=Path)
    sweep.add_argument("--executor", choices=("local", "ray"), default="local",
                       help="local: a process pool here (default); ray: Ray tasks")
    sweep.add_argument("--workers", type=_positive_int, default=None,
                       help="worker processes (default: the CPU count)")
    sweep.add_argument("--address", default=None, help="with --executor ray: the cluster to join")
    sweep.add_argument("--out", type=Path, default=None, help="output folder (default: runs/NAME)")
    sweep.add_argument("--resume", action="store_true", help="run only the points not yet in --out")
    return parser


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"got {text!r}; a positive whole number")
    return value


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command == "run":
            return _run(args)
        if args.command == "models":
            return _models()
        if args.command == "sweep":
            return _sweep(args)
    except DawrError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    return EXIT_BAD_INPUT


def _run(args) -> int:
    from dawr_mj.run import run_scenario, write_outputs
    from dawr_mj.scenario import load_scenario
    from dawr_mj.table import metrics_table

    scenario = load_scenario(args.scenario, args.overrides)
    outcome = run_scenario(scenario)
    out = args.out or Path("runs") / scenario.name
    print(f"{scenario.name}: {scenario.description}")
    print(metrics_table(outcome.metrics, outcome.output_names))
    for label, trace in [*outcome.result.traces.items(), ("unsaturated", outcome.result.twin)]:
        if trace.status != "ok":
            print(f"{label}: diverged at t = {trace.diverged_at:.6g} s: {trace.reason}")
    written = write_outputs(outcome, out)
    for path in written:
        print(f"wrote {path}")
    return EXIT_OK


def _sweep(args) -> int:
    from dawr_mj.sweep import run_sweep
    from dawr_mj.sweep_spec import load_sweep

    spec = load_sweep(args.spec)
    out = args.out or Path("runs") / spec.label
    try:
        report = run_sweep(spec, out=out, executor=args.executor, workers=args.workers,
                           address=args.address, resume=args.resume)
    except KeyboardInterrupt:
        print(f"interrupted: the finished runs are kept in {out}; continue with --resume", file=sys.stderr)
        return 130
    print(report.summary())
    return EXIT_OK


def _models() -> int:
    from dawr_mj.robots import shipped_robots

    for name, entry in shipped_robots().items():
        print(f"{name:16s} {entry.urdf}")
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
