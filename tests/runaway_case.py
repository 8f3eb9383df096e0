"""A real run in which a joint runs away: a UR5 holding a pose is pushed on the elbow with 200 N m,
more than its 150 N m limit, for 1.3 s: the elbow spins about 19 turns, with or without DAW."""

from __future__ import annotations

import functools

RUNAWAY_SCENARIO = {
    "name": "ur5_runaway",
    "description": "UR5 holding a pose, 200 N m on the elbow (limit 150 N m) from 0.2 s: the elbow spins",
    "duration": 1.5,
    "robot": {"name": "ur5", "initial_q": [0.0, -1.2, 0.3, -1.57, 0.0, 0.0]},
    "plant": {"timestep": 0.001, "integrator": "euler"},
    "controller": {"output": "position", "gains": {"level": "frequency", "wn": 15.0}},
    "reference": {"kind": "prefiltered_step", "step": 0.0},
    "disturbances": [
        {"kind": "joint_force", "joint": "elbow_joint", "value": 200.0, "start": 0.2, "end": 1.5},
    ],
    "compensators": ["none", "daw"],
}


@functools.cache
def runaway_outcome():
    """The run, once per test process (about 3 s), its sensitivity measured as `dawr-mj run` does."""
    from dawr_mj.runners.run import run_scenario
    from dawr_mj.spec.loading import validate_scenario

    return run_scenario(validate_scenario(RUNAWAY_SCENARIO, file="ur5_runaway"), sensitivity=True)
