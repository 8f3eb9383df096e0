"""`dawr-mj suite` end to end: choose, plan, run, write the tables, publish into a README.

The parts live beside it: the suite's scenarios, plans and results (`definition`), its league as
people read it (`league`), its files and heatmap (`table`), its README section (`publish`); this
module runs them in order.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from pathlib import Path

from dawr_mj.analysis.margins import margins
from dawr_mj.artifacts import require_output_folder, write_error
from dawr_mj.io.run_folder import RunFolder
from dawr_mj.runners.setup_warnings import warn
from dawr_mj.runners.suite.definition import (
    SUITE_DIR,
    SuiteResult,
    choose,
    plan_scenario,
    run_plan,
    suite_laws,
    suite_scenarios,
)
from dawr_mj.runners.suite.publish import check_publishable, publish
from dawr_mj.runners.suite.table import planned_files, write_tables


def run_suite(out: Path, *, laws: Sequence[str] | None = None, scenarios: Sequence[str] | None = None,
              short: bool = False, folder: Path = SUITE_DIR, progress: Callable[[str], None] | None = None,
              readme: Path | None = None) -> tuple[SuiteResult, list[Path]]:
    """Run the suite (see the module doc) and write its files into `out`; returns the suite and
    the paths written. With `readme`, also publish it there (`publish`: the README, its markers and
    its folders are checked first).

    Every name is checked and every scenario built before anything runs; `out` is held from then
    on (`RunFolder`: a second suite into it is refused at once, and so is a file at one of the
    suite's names that dawr-mj did not write), and the files are written together at the end
    (staged, then renamed in), so an interrupted or failed suite leaves `out` as it was.
    """
    known = suite_scenarios(folder)
    chosen = choose(scenarios, list(known), "--scenarios")
    chosen_laws = choose(laws, suite_laws(), "--laws")
    if readme is not None:
        check_publishable(readme)
    require_output_folder(out)
    start = time.perf_counter()
    plans = [plan_scenario(known[name], chosen_laws, short=short) for name in chosen]  # all refusals first
    with RunFolder(out) as held:
        held.refuse_foreign(planned_files(chosen))
        results = []
        for k, plan in enumerate(plans, 1):
            warn(plan.entry.name, plan.experiment, margins(plan.experiment))  # as run and check do
            if progress is not None:
                progress(f"{k} of {len(plans)}: {plan.entry.name}")
            results.append(run_plan(plan))
        suite = SuiteResult(results, chosen_laws, short, time.perf_counter() - start)
        try:
            with held.staged() as stage:
                names = write_tables(suite, stage)
        except OSError as exc:
            raise write_error(out, exc) from None
    written = [Path(out) / name for name in names]
    if readme is None:
        return suite, written
    try:
        return suite, written + publish(suite, Path(out), readme)
    except OSError as exc:
        raise write_error(Path(readme).parent, exc) from None
