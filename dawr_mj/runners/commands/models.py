"""`dawr-mj models`: the robots a scenario may name, and the compensators it may run."""

from __future__ import annotations

from dawr_mj.runners.commands.exits import EXIT_OK


def models(args) -> int:
    from dawr_mj.builders.experiment import load_check
    from dawr_mj.compensators.declaration import builtin_laws
    from dawr_mj.compensators.registry import ENTRY_POINT_GROUP, loadable_installed_laws
    from dawr_mj.robot.registry import known_robots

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
    laws = builtin_laws()
    print(f"\ncompensators: {', '.join(laws)}")
    width = max(map(len, laws))
    for name, law in laws.items():
        print(f"  {name.ljust(width)}  {law.description}")
    installed = loadable_installed_laws()  # one that does not load: a warning line, not listed
    for name, path in installed.items():
        print(f"  {name} = {path}  (entry point group {ENTRY_POINT_GROUP})")
    if not installed:
        print(f"  (no laws installed in the entry point group {ENTRY_POINT_GROUP})")
    return EXIT_OK
