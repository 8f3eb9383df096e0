"""`dawr-mj bench`: checks its sizes (within memory too) and that the scenarios it times are there, then
runs the bench."""

from __future__ import annotations

import sys

from dawr_mj.runners.commands.exits import EXIT_BAD_INPUT, EXIT_OK


def bench(args) -> int:
    import dataclasses
    import json

    from dawr_mj.runners.bench import common, workloads
    from dawr_mj.runners.bench.report import format_report, report
    from dawr_mj.sim.progress import terminal_progress

    steps, repeats = args.steps, args.repeats
    if (steps is not None and steps < 10) or (repeats is not None and repeats < 1) or args.batch < 2:
        print("error: bench needs --steps >= 10, --repeats >= 1 and --batch >= 2", file=sys.stderr)
        return EXIT_BAD_INPUT
    scenarios = [common.DEFAULT_SCENARIO, *common.WORKLOADS.values()]
    if not args.quick:
        scenarios += [common.SCENARIOS / f"{name}.yaml" for name in ("panda_push", "paper_position")]
    missing = [str(path) for path in dict.fromkeys(scenarios) if not path.is_file()]
    if missing:
        print(
            "error: bench times the scenarios of a source checkout (scenarios/ beside dawr_mj/); "
            f"not found: {', '.join(missing)}. Run it from a checkout of the repository.",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    sizes = common.QUICK if args.quick else common.FULL
    given = {"steps": args.steps, "repeats": args.repeats, "batch": args.batch}
    sizes = dataclasses.replace(sizes, **{key: value for key, value in given.items() if value is not None})
    problem = workloads.too_large(sizes)
    if problem:
        print(f"error: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    with terminal_progress("bench", quiet=args.quiet) as progress:
        document = report(sizes, quick=args.quick, progress=progress)
    if args.json:
        print(json.dumps(document, indent=2))
    else:
        print(format_report(document))
    return EXIT_OK
