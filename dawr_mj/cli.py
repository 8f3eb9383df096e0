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
    return parser


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command == "run":
            return _run(args)
        if args.command == "models":
            return _models()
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
    report = outcome.experiment.parity
    if report is not None:
        print(
            f"model parity (Pinocchio vs MuJoCo, {report.samples} random states): max |dM| = "
            f"{report.inertia:.1e}, max |d(C qd)| = {report.coriolis:.1e}, max |dG| = {report.gravity:.1e}"
        )
    print(metrics_table(outcome.metrics, outcome.output_names))
    for label, trace in [*outcome.result.traces.items(), ("unsaturated", outcome.result.twin)]:
        if trace.status != "ok":
            print(f"{label}: diverged at t = {trace.diverged_at:.6g} s: {trace.reason}")
    written = write_outputs(outcome, out)
    for path in written:
        print(f"wrote {path}")
    return EXIT_OK


def _models() -> int:
    from dawr_mj.build import load_check
    from dawr_mj.robots import known_robots

    rows = [("name", "DOF", "effort limits [N or N m]", "parity", "description")]
    for name, entry in known_robots().items():
        check = load_check(entry)
        summary = entry.description.split(". ")[0].split(" (")[0]  # first clause: one line per robot
        if check.ok:
            limits = " ".join(f"{v:g}" for v in check.effort)
            rows.append((name, str(check.dof), limits, f"{check.parity:.1e}", summary))
        else:
            rows.append((name, "-", "-", "-", f"{summary}: does not load: {check.error}"))
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    for row in rows:
        print("  ".join(cell.ljust(w) for cell, w in zip(row[:4], widths, strict=True)) + "  " + row[4])
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
