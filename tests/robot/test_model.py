"""Pinocchio's M, C qd, G equal MuJoCo's for the same URDF."""

import numpy as np
import pytest

from dawr_mj.builders.experiment import build
from dawr_mj.errors import ModelParityError
from dawr_mj.plant.mujoco_plant import compile_plant
from dawr_mj.robot.model import ParityReport, RobotModel, parity, require_parity
from dawr_mj.robot.registry import MODELS_DIR
from dawr_mj.spec.loading import validate_scenario
from tests.conftest import paper_document


def test_slider_model_matches_mujoco():
    exp = build(validate_scenario(paper_document(), file="t.yaml"))
    report = parity(exp.model, compile_plant(exp.plant, saturated=True), samples=16)
    assert report.worst < 1e-12
    assert exp.model.inertia(np.zeros(1))[0, 0] == pytest.approx(6.67)


def test_inverse_inertia_is_the_inverse_of_inertia():
    model = RobotModel(MODELS_DIR / "slider" / "slider.urdf")
    q = np.array([0.3])
    tau = np.array([13.34])
    assert model.inverse_inertia_times(q, tau) == pytest.approx(np.linalg.solve(model.inertia(q), tau))


def test_parity_refuses_beyond_tolerance():
    with pytest.raises(ModelParityError, match=r"max \|dM\| = 0.5"):
        require_parity(ParityReport(0.5, 0.0, 0.0, 4), 1e-8, what="x.urdf")


@pytest.mark.parametrize("position", [0, 1, 2])
def test_a_nan_difference_is_no_agreement(position):
    """A model gone non-finite (a huge mass, say) gives NaN differences; NaN > tol is False, so
    a plain comparison would pass it wherever the NaN stands."""
    diffs = [0.0, 0.0, 0.0]
    diffs[position] = float("nan")
    with pytest.raises(ModelParityError, match="disagree"):
        require_parity(ParityReport(*diffs, 4), 1e-8, what="x.urdf")
