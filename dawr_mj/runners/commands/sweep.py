"""`dawr-mj sweep` and `dawr-mj study`: sweep specs run into their folders, stopped cleanly on Ctrl-C or
SIGTERM."""

from __future__ import annotations

import sys
from pathlib import Path

from dawr_mj.runners.commands.exits import EXIT_OK, stopped, terminate_as_interrupt


def sweep(args) -> int:
    from dawr_mj.runners.sweep.runner import plan_sweep, run_sweep
    from dawr_mj.runners.sweep.spec import load_sweep
    from dawr_mj.sim.progress import shows_progress

    spec = load_sweep(args.spec)
    if args.dry_run:
        print(plan_sweep(spec, overrides=args.overrides, limit=args.limit, workers=args.workers).summary())
        return EXIT_OK
    out = args.out or Path("runs") / spec.label
    try:
        with terminate_as_interrupt():
            report = run_sweep(
                spec,
                out=out,
                executor=args.executor,
                workers=args.workers,
                address=args.address,
                resume=args.resume,
                progress=shows_progress(args.quiet),
                overrides=args.overrides,
                limit=args.limit,
                batch=args.batch,
            )
    except KeyboardInterrupt as stop:
        what, code = stopped(stop)
        print(f"{what}: the finished runs are kept in {out}; continue with --resume", file=sys.stderr)
        return code
    print(report.summary())
    return EXIT_OK


def study(args) -> int:
    from dawr_mj.runners.sweep.runner import run_study
    from dawr_mj.runners.sweep.spec import load_sweep
    from dawr_mj.sim.progress import shows_progress

    specs = [load_sweep(path) for path in args.specs]
    try:
        with terminate_as_interrupt():
            reports = run_study(specs, root=args.root, figure=args.figure, workers=args.workers,
                                title=args.title, progress=shows_progress(args.quiet))
    except KeyboardInterrupt as stop:
        what, code = stopped(stop)
        print(f"{what}: the finished runs are kept under {args.root}; run the same command again",
              file=sys.stderr)
        return code
    for report in reports:
        print(report.summary())
    print(f"wrote {args.figure}")
    return EXIT_OK
