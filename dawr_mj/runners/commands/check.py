"""`dawr-mj check`: the scenarios' expect: blocks, a row per bound; exit 1 if one fails."""

from __future__ import annotations

from dawr_mj.runners.commands.exits import EXIT_FAILED, EXIT_OK


def check(args) -> int:
    from dawr_mj.analysis.expectations import (
        checks_table,
        evaluate,
        prepare,
        scenario_files,
        unchecked_scenarios,
    )
    from dawr_mj.analysis.margins import margins
    from dawr_mj.runners.run import run_experiment
    from dawr_mj.runners.setup_warnings import warn
    from dawr_mj.sim.progress import terminal_progress

    experiments = prepare(scenario_files(args.paths))
    for name, path in unchecked_scenarios(args.paths):
        print(f"{name} ({path}): no expect: block, not checked")
    total = failed = refused = 0
    for k, experiment in enumerate(experiments, 1):
        scenario = experiment.scenario
        heading = f"{k} of {len(experiments)}: {scenario.name}"
        warn(scenario.name, experiment, margins(experiment))  # before its progress: see setup_warnings
        shown = terminal_progress(scenario.name, scenario.duration, quiet=args.quiet, heading=heading)
        with shown as progress:
            # always measured here: a gate on a number that a hair's change moves is refused
            outcome = run_experiment(experiment, progress=progress, sensitivity=True)
        checks = evaluate(outcome)
        bad = sum(not c.passed for c in checks)
        refused += sum(bool(c.refused) for c in checks)
        print(f"{scenario.name} ({scenario.source}): {len(checks) - bad} of {len(checks)} hold")
        print(checks_table(checks))
        print()
        total, failed = total + len(checks), failed + bad
    refusals = f" ({refused} refused: they read a sensitive metric)" if refused else ""
    failures = f"; {failed} FAILED{refusals}" if failed else ""
    print(f"{total - failed} of {total} expectations hold" + failures)
    return EXIT_FAILED if failed else EXIT_OK
