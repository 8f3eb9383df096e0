"""`dawr-mj suite`: the benchmark suite's league table, heatmap and files, and README's part of them."""

from __future__ import annotations

import sys

from dawr_mj.runners.commands.exits import EXIT_OK


def suite(args) -> int:
    from dawr_mj.runners.suite.runner import run_suite

    def say(stage: str) -> None:
        if not args.quiet:
            print(stage, file=sys.stderr, flush=True)

    written = run_suite(args.out, laws=args.laws, scenarios=args.scenarios, short=args.short, progress=say,
                        readme=args.readme)
    for path in written:
        print(f"wrote {path}")
    return EXIT_OK
