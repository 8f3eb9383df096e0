"""README's blocks about the metrics: their definitions, from the data that defines them
(`metrics.DEFINITIONS`, `headline.HEADLINE_COLUMNS`), and the headline table as `run` prints it."""

from __future__ import annotations

from collections.abc import Callable


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def _unit(template: str) -> str:
    return template.format(y="y", f="f", d="d") or "-"


def definitions_table() -> str:
    """One row per metric of metrics.json in its order (unit: y the output's, f the actuators'
    force, d the disturbance's), then the headline table's columns."""
    from dawr_mj.analysis.headline import HEADLINE_COLUMNS
    from dawr_mj.analysis.metrics import DEFINITIONS

    lines = ["| metric | unit | what it measures |", "|---|---|---|"]
    lines += [f"| `{name}` | {_cell(_unit(d.unit))} | {_cell(d.text)} |" for name, d in DEFINITIONS.items()]
    lines += ["", "| headline column | unit | what it shows |", "|---|---|---|"]
    lines += [f"| {_cell(c.label)} | {_cell(_unit(c.unit))} | {_cell(c.text)} |" for c in HEADLINE_COLUMNS]
    return "\n".join(lines)


def headline_example(outcome: Callable, name: str = "panda_push") -> str:
    """The headline table of the shipped scenario `name` (its own laws), as `dawr-mj run` prints it."""
    from dawr_mj.io.terminal_table import headline_table

    return "```text\n" + headline_table(outcome(name)) + "\n```"
