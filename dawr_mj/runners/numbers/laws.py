"""README's table of the built-in laws, made from their declarations (`dawr_mj.compensators.declaration`)."""

from __future__ import annotations

from dawr_mj.compensators.declaration import BuiltIn, builtin_laws

COLUMNS = ("law", "what it does", "parameters", "colour", "line", "marker")


def _row(law: BuiltIn) -> list[str]:
    parameters = ", ".join(f"`{name}`" for name in law.parameters) or "none"
    colour = "`#{:02x}{:02x}{:02x}`".format(*law.colour)
    return [f"`{law.name}`", law.description.replace("|", "\\|"), parameters, colour, f"`{law.line_style}`",
            f"`{law.marker}`"]


def laws_table() -> str:
    """One row per built-in law in rank order: its name, description, parameters (each defaults
    to the law's own choice) and how figures draw it (colour, line style, sweep-plot marker)."""
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    return "\n".join(lines + ["| " + " | ".join(_row(law)) + " |" for law in builtin_laws().values()])
