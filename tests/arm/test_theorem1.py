"""Theorem 1 on arms: with d = 0 and the model equal to the plant, the saturated
loop with DAW keeps the unsaturated twin's controller state exactly, although M(q) varies; with a
disturbance, friction the controller does not cancel exactly, or an unknown payload, J is bounded
and small but no longer zero (Remark 1)."""

import numpy as np
import pytest

from dawr_mj.runners.run import run_scenario
from dawr_mj.spec.loading import validate_scenario
from tests.conftest import shipped_document, shipped_outcome


def _ratio(outcome):
    return outcome.metrics["daw"]["J"] / outcome.metrics["none"]["J"]


def test_theorem_1_holds_to_round_off_on_a_saturating_7_dof_panda():
    outcome = shipped_outcome("panda_step")
    assert outcome.experiment.model.nv == 7
    none = outcome.metrics["none"]
    assert np.sum(none["saturated_fraction"] > 0.004) >= 4 and none["saturated_fraction"].max() > 0.1
    assert np.all(none["J"] > 1e-7)
    assert np.all(_ratio(outcome) < 1e-12), _ratio(outcome)
    twin, trace = outcome.result.twin, outcome.result.traces["daw"]
    assert np.abs(trace.x_c - twin.x_c).max() < 1e-12
    # x_aw is psi_bar - psi (eqs. 28, 29): the position part is the twin's q minus the saturated q
    np.testing.assert_allclose(trace.x_aw[:, 0], twin.q - trace.q, atol=1e-12)


def test_theorem_1_holds_with_a_known_payload_on_a_ur5():
    outcome = shipped_outcome("ur5_payload")
    assert outcome.metrics["none"]["saturated_fraction"][1] > 0.05  # the shoulder
    assert np.all(_ratio(outcome) < 1e-12), _ratio(outcome)


@pytest.mark.parametrize(
    ("robot", "effort_scale"),
    [
        ("panda", 0.3),
        ("ur5", 0.3),
        ("ur10", 0.3),
        ("kinova", 0.3),
        ("z1", 0.3),
        ("xarm7", 0.3),
        ("so100", 0.01),
        ("so101", 0.01),
    ],
)
def test_theorem_1_holds_on_every_registered_arm(robot, effort_scale):
    """Weak actuators, a fast step from a bent pose: continuous joints (kinova), locked joints
    (panda, z1, so100/101), files listing joints out of tree order (so101) change nothing."""
    doc = {
        "name": robot,
        "duration": 0.6,
        "robot": {"name": robot, "initial_q": 0.3, "effort_scale": effort_scale},
        "plant": {"timestep": 0.001, "friction": {"law": "eq4", "coulomb": 0.1, "viscous": 0.05}},
        "controller": {"gains": {"level": "frequency", "wn": 15.0}},
        "reference": {"kind": "prefiltered_step", "step": 0.4, "prefilter": {"a1": 40.0, "a0": 400.0}},
    }
    outcome = run_scenario(validate_scenario(doc))
    saturated = outcome.metrics["none"]["saturated_fraction"]
    assert saturated.max() > 0.05
    assert np.all(outcome.metrics["none"]["J"] > 0)
    assert np.all(_ratio(outcome) < 1e-12), _ratio(outcome)


def _variant(name, duration, **changes):
    doc = shipped_document(name)
    doc["duration"] = duration
    for path, value in changes.items():
        node = doc
        *parents, last = path.split(".")
        for part in parents:
            node = node.setdefault(part, {})
        node[last] = value
    return run_scenario(validate_scenario(doc))


def test_theorem_1_does_not_depend_on_the_reference_a_saturating_sinusoid():
    """The uncompensated row is sensitive here (`dawr_mj.analysis.sensitivity`: an initial state 1e-9 of
    each joint's range away moves its J by up to 2.6 %), so the bounds are physical, not a ratio
    to it: J of DAW is round-off (at most 3.7e-32 rad^2 s^3 per joint), none's at least 0.077."""
    sinusoid = {"kind": "sinusoid", "amplitude": [0.5, 0.4, 0.0, 0.5, 0.0, 0.4, 0.0], "frequency": 1.5}
    outcome = _variant("panda_step", 1.5, reference=sinusoid)
    assert outcome.metrics["none"]["saturated_fraction"].max() > 0.05
    daw, none = outcome.metrics["daw"]["J"], outcome.metrics["none"]["J"]
    assert np.all(daw < 1e-20), daw  # [rad^2 s^3]
    assert np.all(none > 0.01), none


@pytest.mark.parametrize(
    "friction",
    [
        {"law": "mujoco", "coulomb": 0.5, "viscous": 0.2},
        {
            "law": "lugre",
            "coulomb": 0.5,
            "viscous": 0.2,
            "stiction": 0.8,
            "bristle_stiffness": 300.0,
            "bristle_damping": 1.0,
        },
    ],
    ids=["mujoco", "lugre"],
)
def test_friction_the_controller_cancels_only_approximately_breaks_the_identity_but_not_the_benefit(friction):
    """Both rows are sensitive with these friction laws (`dawr_mj.analysis.sensitivity`: an initial state
    1e-9 of each joint's range away moves a joint's J by up to 6.5 % for none, 36 % for DAW), so
    the bounds are physical, each clearing both runs by 1.5x, not a ratio of one to the other.
    Measured (mujoco, lugre): J of DAW over the joints 3.5e-4, 5.3e-4 rad^2 s^3 (its largest joint
    2.2e-4, 4.6e-4); none's 0.25, 0.24."""
    outcome = _variant("panda_push", 5.0, **{"plant.friction": friction})
    for trace in [*outcome.result.traces.values(), outcome.result.twin]:
        assert trace.status == "ok" and not trace.mujoco_warnings
    daw, none = outcome.metrics["daw"]["J"], outcome.metrics["none"]["J"]
    assert daw.max() > 1e-6  # no longer exact (round-off is 1e-30) ...
    assert daw.sum() < 1e-3 and none.sum() > 0.1, (daw, none)  # ... but 100 x below the uncompensated


def test_an_unknown_payload_is_a_disturbance_that_leaves_j_bounded():
    outcome = _variant("ur5_payload", 3.0, **{"robot.payload.known": False})
    daw, none = outcome.metrics["daw"]["J"], outcome.metrics["none"]["J"]
    assert np.all(daw > 1e-12)  # the identity is gone (Remark 1) ...
    assert daw.sum() / none.sum() < 1e-2  # ... J is bounded and small
