"""`dawr-mj run` and `dawr-mj compare`: a scenario's runs, their table, metrics.json, recording, figures."""

from __future__ import annotations

import sys
from datetime import UTC, datetime
from pathlib import Path

from dawr_mj.runners.commands.exits import EXIT_OK, EXIT_ROW_FAILED


def run(args) -> int:
    from dawr_mj.artifacts import require_output_folder, write_error
    from dawr_mj.spec.loading import load_scenario

    started = datetime.now(UTC)  # run_info's start: before the scenario is read
    # the scenario and the folder first: a refusal comes before MuJoCo, Pinocchio and matplotlib load
    scenario = load_scenario(args.scenario, args.overrides)
    out = args.out or Path("runs") / scenario.name
    require_output_folder(out)  # before the run: a long simulation must not end in an unusable folder

    from dawr_mj.analysis.margins import margins
    from dawr_mj.builders.experiment import build
    from dawr_mj.compensators import COMPENSATORS
    from dawr_mj.io.figures.layout import check_page
    from dawr_mj.io.figures.options import FigureOptions, check_joints
    from dawr_mj.io.report import REPORT_FILE
    from dawr_mj.io.run_folder import RunFolder
    from dawr_mj.runners.run import planned_files, run_experiment, run_info, utc_now, write_outputs
    from dawr_mj.runners.setup_warnings import over_range_note, warn
    from dawr_mj.sim.progress import announce, terminal_progress

    # compare: every built-in law side by side, and the scenario's own laws, with the scenario's
    # parameters where it lists them (an installed law it does not list is not run)
    own = [name for name in scenario.compensator_names if name not in COMPENSATORS]
    compensators = [*COMPENSATORS, *own] if args.command == "compare" else None
    figures = FigureOptions(joints=args.joints, fmt=args.figure_format, preset=args.figure_preset)
    with RunFolder(out) as folder:  # held from here: a second run into `out` is refused at once
        folder.refuse_foreign(planned_files(compensators or scenario.compensator_names,
                                            recording=not args.no_rerun, figures=figures))
        with terminal_progress(scenario.name, quiet=args.quiet) as progress:
            announce(progress, "build")
            experiment = build(scenario)
            # the robot's joints are known once its URDF is read: refuse --joints before the simulation
            check_joints(args.joints, experiment.model.joint_names, file=str(args.scenario))
            laws = len(compensators or scenario.compensator_names)  # and --joints a page's worth
            check_page(args.joints, experiment.model.joint_names, experiment.output.names, laws,
                       figures.style, file=str(args.scenario))
            found = margins(experiment)
        warn(scenario.name, experiment, found)  # a joint no pose holds: said before the bar, not after
        with terminal_progress(scenario.name, scenario.duration, quiet=args.quiet) as progress:
            outcome = run_experiment(experiment, compensators=compensators, progress=progress,
                                     sensitivity=not args.no_sensitivity)
        print_outcome(scenario, outcome, over_range_note(experiment, found), wide=args.wide)
        info = run_info(scenario, command=args.command_line, started=utc_now(started),
                        overrides=args.overrides)
        try:
            with terminal_progress(scenario.name, quiet=args.quiet) as progress:
                written = write_outputs(outcome, folder, recording=not args.no_rerun, info=info,
                                        progress=progress, figures=figures, figure_workers=None)
        except OSError as exc:
            raise write_error(out, exc) from None
    for path in written:
        print(f"wrote {path}")
    print(f"report: {(out / REPORT_FILE).absolute()}")
    failed = outcome.failed()
    for reason in failed.values():  # last: one line per failed row, below the progress display
        print(f"error: {reason}; its row ended there, the other rows and the files are complete",
              file=sys.stderr)
    return EXIT_ROW_FAILED if failed else EXIT_OK


def print_outcome(scenario, outcome, over_range: str | None = None, *, wide: bool = False) -> None:
    """The run's heading, model parity, the joints under condition (11) (`over_range`, from
    `setup_warnings.over_range_note`), metrics table (the headline; `wide`: every metric of every
    output) and the rows that diverged, on stdout (a row whose law failed is marked in the table;
    `run` says why on stderr)."""
    import textwrap

    from dawr_mj.io.terminal_table import WIDTH, headline_table, outcome_table

    def say(line: str) -> None:  # within the table's width, as the table itself
        print("\n".join(textwrap.wrap(line, WIDTH, subsequent_indent="  ")))

    say(f"{scenario.name}: {scenario.description}")
    report = outcome.experiment.parity
    if report is not None:
        say(
            f"model parity (Pinocchio vs MuJoCo, {report.samples} random states): max |dM| = "
            f"{report.inertia:.1e}, max |d(C qd)| = {report.coriolis:.1e}, max |dG| = {report.gravity:.1e}"
        )
    if over_range is not None:
        say(over_range)
    print(outcome_table(outcome) if wide else headline_table(outcome))
    for label, why in outcome.diverged().items():
        print(f"{label}: {why}")
