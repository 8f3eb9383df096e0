"""The rules that relate a scenario's fields to each other and need no URDF (the rest are checked
when the run is built), and the names an `expect:` block may use."""

from __future__ import annotations

import math

from dawr_mj.compensators.registry import known_names
from dawr_mj.conventions import TWIN
from dawr_mj.errors import Problem, did_you_mean
from dawr_mj.spec.laws import BUILTIN_NAMES
from dawr_mj.spec.schema import ForceSensingSpec, Scenario, TaskSpec


def control_steps(period: float, timestep: float) -> int | None:
    """period / timestep when it is a whole number >= 1 (to a relative 1e-9), else None."""
    ratio = period / timestep
    whole = round(ratio) if math.isfinite(ratio) else 0
    return int(whole) if whole >= 1 and abs(ratio - whole) <= 1e-9 * whole else None


def consistency_problems(scenario: Scenario) -> list[Problem]:
    """Checks that relate fields to each other; each Problem names the field to change.

    They run after the schema (which cannot locate an error of a whole-document validator more
    precisely than the document) and report together with `expectation_problems`.
    """
    file, problems = scenario.source, []
    for i, d in enumerate(scenario.disturbances):
        if d.end > scenario.duration + 1e-12:
            problems.append(Problem(
                file, f"disturbances.{i}.end", d.end,
                f"the window [{d.start}, {d.end}) must end within the run's duration {scenario.duration} s",
            ))
    if scenario.controller.output == "force" and scenario.plant.wall is None:
        problems.append(Problem(
            file, "controller.output", "force", "'force' needs a plant.wall to press on; or 'position'"
        ))
    if scenario.sensing.wall_force != ForceSensingSpec() and scenario.plant.wall is None:
        problems.append(Problem(
            file, "sensing.wall_force", scenario.sensing.wall_force.model_dump(),
            "a wall-force sensor needs a plant.wall; or leave sensing.wall_force out",
        ))
    problems += _task_problems(scenario)
    period, timestep = scenario.controller.period, scenario.plant.timestep
    steps = scenario.duration / timestep
    if steps < 2 and round(steps) < 2:  # compared before round(): the ratio may overflow to inf
        problems.append(Problem(
            file, "duration", scenario.duration,
            f"at least two plant steps: >= {2 * timestep:g} s at plant.timestep {timestep:g} s",
        ))
    every = None if period is None else control_steps(period, timestep)
    if every is not None and steps <= every + 1 and 2 <= round(steps) <= every:
        # all rows start alike: with one control step they differ by one held u's clamp alone
        problems.append(Problem(
            file, "controller.period", period,
            f"shorter than duration ({scenario.duration:g} s): with {period:g} s the controller acts "
            "once, at t = 0, and holds u to the end (every row's J would be 0); at most "
            f"{(round(steps) - 1) * timestep:g} s, or a duration of at least {period + timestep:g} s",
        ))
    if period is not None and every is None:
        # dm_control's rule and wording: the controller acts on whole physics steps
        problems.append(Problem(
            file, "controller.period", period,
            "Control period should be an integer multiple of the physics step: "
            f"got {period:g} and {timestep:g} (plant.timestep)",
        ))
    elif period is not None and period != timestep and getattr(scenario.controller.task, "discrete", False):
        # its Newton step and secant excess are exact for a command applied over one plant step
        problems.append(Problem(
            file, "controller.period", period,
            f"plant.timestep ({timestep:g}) with controller.task.discrete, whose exact discrete form "
            "acts on every plant step; or discrete: false",
        ))
    return problems


def _task_problems(scenario: Scenario) -> list[Problem]:
    """`controller.task` against `controller.output` and the wall (dawr_mj.control.task_space)."""
    file, kind, task = scenario.source, scenario.controller.output, scenario.controller.task
    if not kind.startswith("task_"):
        if task is None:
            return []
        return [Problem(
            file, "controller.task", task.model_dump(),
            "nothing here: controller.task belongs to the task-space outputs (task_pose, "
            f"task_force), and controller.output is '{kind}'",
        )]
    if kind != "task_force":
        return []
    task = task or TaskSpec()
    wall, problems = scenario.plant.wall, []
    if wall is None:
        problems.append(Problem(
            file, "plant.wall", None, "a wall to press on: controller.output 'task_force' needs one"
        ))
    else:
        sphere = wall.end_effector
        # the point defaults to the sphere's centre on the sphere's body; closeness as np.allclose's
        elsewhere = (task.body or sphere.body) != sphere.body
        moved = task.point is not None and not all(
            abs(a - b) <= 1e-8 + 1e-5 * abs(b) for a, b in zip(task.point, sphere.point, strict=True)
        )
        if elsewhere or moved:
            problems.append(Problem(
                file, "controller.task", task.model_dump(exclude={"posture"}),
                f"for 'task_force' the controlled point is the wall's contact sphere "
                f"({sphere.body} at {sphere.point}): leave body and point out",
            ))
    if task.discrete:
        problems.append(Problem(
            file, "controller.task.discrete", True,
            "false for 'task_force' (the exact discrete form needs an output computed from q, and "
            "the force is measured); it is for 'task_pose'",
        ))
    return problems


TWIN_NAME = TWIN
"""What `expect:` calls the unsaturated twin: the loop's row label."""


def expectation_problems(scenario: Scenario, runs: list[str] | None = None) -> list[Problem]:
    """Compensators that `expect:` names (as subject or `relative_to`) but that are not in `runs`.

    At load time `runs` is every known law, so only unknown names are errors (a `--set` that
    drops a compensator leaves `run` usable); `dawr-mj check` passes the scenario's own list.
    """
    known = runs is None
    names = [*BUILTIN_NAMES, *(n for n in scenario.compensator_names if n not in BUILTIN_NAMES)]
    if known and not set(scenario.expect) <= {*names, TWIN_NAME}:
        names += [n for n in known_names() if n not in names]
    names = names if known else runs
    whose = "known" if known else "scenario's"
    allowed = f"one of the {whose} compensators ({', '.join(names)}) or '{TWIN_NAME}' (the twin)"
    other = "another" + allowed[3:]
    choices = [*names, TWIN_NAME]
    problems = []
    for comp, metrics in scenario.expect.items():
        if comp not in choices:
            hint = did_you_mean(comp, choices)
            problems.append(Problem(scenario.source, f"expect.{comp}", comp, allowed + hint))
            continue
        for metric, bound in metrics.items():
            for path, b in [(f"expect.{comp}.{metric}", bound)] + [
                (f"expect.{comp}.{metric}.joints.{j}", jb) for j, jb in bound.joints.items()
            ]:
                ref = b.relative_to
                if ref is not None and (ref == comp or ref not in choices):
                    hint = did_you_mean(ref, [c for c in choices if c != comp])
                    problems.append(Problem(scenario.source, f"{path}.relative_to", ref, other + hint))
    return problems
