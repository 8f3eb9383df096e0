"""What a run says about its setup before it simulates, from its margins (`dawr_mj.analysis.margins`).

Two levels, because condition (11) is no fault: the paper's experiments run under it on purpose,
the actuator saturating while the disturbance lasts being what anti-windup is for. So:

- a note in the run's header names the joints where (11) holds, saturation expected
  (`over_range_note`);
- a warning on stderr, one line per joint, names a joint that no pose of its range can hold
  against the disturbance, even with all of its effort, its friction and the most that gravity
  helps (`Margins.unholdable`): it saturates for the whole window and is driven through its range,
  a run whose numbers say little about any compensator (`hold_warnings`).
"""

from __future__ import annotations

import sys
from typing import IO

from dawr_mj.analysis.margins import Margins
from dawr_mj.conventions import effort_unit
from dawr_mj.sim.experiment import Experiment


def hold_warnings(name: str, experiment: Experiment, found: Margins) -> list[str]:
    """One line per joint that cannot be held (`Margins.unholdable`), naming the joint, d, what
    resists it at best (effort limit + friction + gravity's help) and the shortfall."""
    against_positive, against_negative = found.hold_limits
    fate = "be driven to its stop" if experiment.plant.joint_limits else "may run away"
    lines = []
    for j in map(int, found.unholdable.nonzero()[0]):
        unit = effort_unit(experiment.model.joint_units[j])
        positive = found.d_max[j] > against_positive[j]
        d = found.d_max[j] if positive else found.d_min[j]
        resisted = against_positive[j] if positive else against_negative[j]
        help_ = -found.gravity_min[j] if positive else found.gravity_max[j]  # gravity's most help
        terms = (f"{found.effort_limit[j]:.4g} + {found.coulomb[j]:.4g} {'+' if help_ >= 0 else '-'} "
                 f"{abs(help_):.4g}")
        lines.append(
            f"{name}: warning: {experiment.model.joint_names[j]} cannot be held: d = {d:.4g} {unit} exceeds "
            f"its effort limit, friction and gravity's most help anywhere in its range ({terms} = "
            f"{resisted:.4g} {unit}) by {abs(d) - resisted:.4g} {unit}; it will saturate for "
            f"the whole window and {fate}"
        )
    return lines


def over_range_note(experiment: Experiment, found: Margins) -> str:
    """The header's line: the joints where condition (11) holds, each with d_M and the margin it
    exceeds, or that it holds on none."""
    joints = []
    for j in map(int, found.over_range.nonzero()[0]):
        margin = min(found.upper[j], found.lower[j])
        # a negative margin: gravity and friction outweigh the limit at some pose, pushed or not
        alone = ": gravity and friction alone exceed the limit in part of the range" if margin < 0 else ""
        joints.append(f"{experiment.model.joint_names[j]} (d_M {found.disturbance[j]:.4g} > margin "
                      f"{margin:.4g} {effort_unit(experiment.model.joint_units[j])}{alone})")
    if not joints:
        return "condition (11) holds on no joint: every margin of eq. (10) exceeds the disturbance"
    return f"condition (11) holds on {', '.join(joints)}: saturation expected, the case anti-windup is for"


def warn(name: str, experiment: Experiment, found: Margins, file: IO[str] | None = None) -> None:
    """`hold_warnings` on `file` (default stderr), flushed: before the progress bar and the table."""
    file = file if file is not None else sys.stderr
    for line in hold_warnings(name, experiment, found):
        print(line, file=file)
    file.flush()
