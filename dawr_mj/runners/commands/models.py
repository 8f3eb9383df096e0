"""`dawr-mj models`: the robots a scenario may name, each with its joints, and the compensators it may run."""

from __future__ import annotations

import textwrap

from dawr_mj.runners.commands.exits import EXIT_OK

WIDTH = 99
"""Columns the listing keeps within (a compensator's description wraps; a joint's line is short)."""


def models(args) -> int:
    from dawr_mj.builders.experiment import load_check
    from dawr_mj.compensators.declaration import builtin_laws
    from dawr_mj.compensators.registry import ENTRY_POINT_GROUP, loadable_installed_laws
    from dawr_mj.robot.registry import known_robots

    rows = [("name", "DOF", "effort limits", "parity", "description")]  # units: on the joint lines
    joints = {}  # robot -> its indented joint lines, under its row
    for name, entry in known_robots().items():
        check = load_check(entry)
        summary = entry.description.split(". ")[0].split(" (")[0]  # first clause: one line per robot
        if check.ok:
            limits = " ".join(f"{v:g}" for v in check.effort)
            rows.append((name, str(check.dof), limits, f"{check.parity:.1e}", summary))
            joints[name] = joint_lines(check.joints)
        else:
            rows.append((name, "-", "-", "-", f"{summary}: does not load: {check.error}"))
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    for row in rows:
        print("  ".join(cell.ljust(w) for cell, w in zip(row[:4], widths, strict=True)) + "  " + row[4])
        for line in joints.get(row[0], []):
            print(line)
    laws = builtin_laws()
    print(f"\ncompensators: {', '.join(laws)}")
    width = max(map(len, laws))
    for name, law in laws.items():
        lines = textwrap.wrap(law.description, WIDTH - width - 4) or [""]
        print(f"  {name.ljust(width)}  {lines[0]}")
        for more in lines[1:]:
            print(" " * (width + 4) + more)
    installed = loadable_installed_laws()  # one that does not load: a warning line, not listed
    for name, path in installed.items():
        print(f"  {name} = {path}  (entry point group {ENTRY_POINT_GROUP})")
    if not installed:
        print(f"  (no laws installed in the entry point group {ENTRY_POINT_GROUP})")
    return EXIT_OK


def joint_lines(joints) -> list[str]:
    """A robot's joints (`JointLimits`), one indented line each: name, range and effort limit."""
    from dawr_mj.conventions import effort_unit

    if not joints:
        return []
    name_width = max(len(j.name) for j in joints)
    ranges = [_range(j) for j in joints]
    range_width = max(map(len, ranges))
    return [f"    {j.name.ljust(name_width)}  {span.ljust(range_width)}  {j.effort:g} {effort_unit(j.unit)}"
            for j, span in zip(joints, ranges, strict=True)]


def _range(joint) -> str:
    if joint.continuous:
        return "continuous"
    if joint.lower == -float("inf") and joint.upper == float("inf"):
        return "no range"
    return f"{joint.lower:.4g} to {joint.upper:.4g} {joint.unit}"
