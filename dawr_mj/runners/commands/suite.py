"""`dawr-mj suite`: the benchmark suite's league table, heatmap and files, and README's part of them.

stdout: the league at a glance (`league.league_summary`: each law's mean rank per metric), then
the files written, the scenarios' NAME.metrics.json in one line. stderr: which scenario runs, on a
terminal only (`sim.progress.shows_progress`, as every command).
"""

from __future__ import annotations

import sys
from pathlib import Path

from dawr_mj.runners.commands.exits import EXIT_OK


def suite(args) -> int:
    from dawr_mj.runners.suite.league import league_summary
    from dawr_mj.runners.suite.runner import run_suite
    from dawr_mj.runners.suite.table import METRICS_SUFFIX
    from dawr_mj.sim.progress import shows_progress

    def say(stage: str) -> None:
        print(stage, file=sys.stderr, flush=True)

    result, written = run_suite(args.out, laws=args.laws, scenarios=args.scenarios, short=args.short,
                                progress=say if shows_progress(args.quiet) else None, readme=args.readme)
    print(league_summary(result))
    print()
    per_scenario = [path for path in written if path.name.endswith(METRICS_SUFFIX)]
    for path in written:
        if path not in per_scenario:
            print(f"wrote {path}")
        elif path == per_scenario[0]:  # the suite's own files first, then these in one line
            print(f"wrote {len(per_scenario)} NAME{METRICS_SUFFIX} in {Path(args.out)} "
                  "(each scenario's runs)")
    return EXIT_OK
