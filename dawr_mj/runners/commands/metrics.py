"""`dawr-mj metrics`: every metric with its unit and definition, the headline's columns, the flags.

All of it read from the data that defines them (`metrics.DEFINITIONS`, `headline.HEADLINE_COLUMNS`,
`runaway.DEFINITION`): nothing here says what a metric means.
"""

from __future__ import annotations

import textwrap

from dawr_mj.runners.commands.exits import EXIT_OK

WIDTH = 100
UNITS_LEGEND = ("Units: y is the output's unit (rad or m for a joint, m or rad for a task-space pose, "
                "N for a force), f the actuators' force unit (N or N m), d the disturbance's; e = y - y_d, "
                "t_r the release time, h the time step, x_c the controller's integrator state.")


def _unit(template: str) -> str:
    unit = template.format(y="y", f="f", d="d")
    return f" [{unit}]" if unit else ""


def _entry(name: str, text: str) -> list[str]:
    return [name, *textwrap.wrap(text, WIDTH, initial_indent="    ", subsequent_indent="    ")]


def metrics(args) -> int:
    from dawr_mj.analysis.headline import HEADLINE_COLUMNS
    from dawr_mj.analysis.metrics import DEFINITIONS
    from dawr_mj.analysis.runaway import DEFINITION as RUNAWAY

    lines = ["Every metric of metrics.json, per output, for every row (the laws and the unsaturated twin):"]
    lines += textwrap.wrap(UNITS_LEGEND, WIDTH)
    for name, definition in DEFINITIONS.items():
        lines += ["", *_entry(f"{name}{_unit(definition.unit)}", definition.text)]
    lines += ["", "The headline table of `dawr-mj run` and `compare` (per output kind, one line per law; "
              "* the best):"]
    for column in HEADLINE_COLUMNS:
        lines += _entry(f"  {column.label}{_unit(column.unit)}", column.text)
    lines += _entry("  status", "ok, diverged (the run stopped early), failed (the law raised or gave back "
                    "what is not x_c), ran away (below); ~ after it: sensitive, its numbers chaotic")
    lines += ["", *_entry("ran away", RUNAWAY)]
    print("\n".join(lines))
    return EXIT_OK
