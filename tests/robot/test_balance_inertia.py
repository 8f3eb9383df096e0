"""`robot.balance_inertia`: a URDF whose inertia breaks A + B >= C, which MuJoCo refuses, runs once
MuJoCo may balance it, and the parity check says how far the plant then is from Pinocchio's model."""

import json
import re

import numpy as np
import pytest
import yaml

from dawr_mj.builders.experiment import build
from dawr_mj.errors import ModelParityError, ScenarioError, _show
from dawr_mj.spec.loading import validate_scenario
from tests.conftest import pendulum_urdf, run_cli

# A pendulum about y whose rod has the principal moments 1, 1, 5 kg m^2: 1 + 1 < 5.
PENDULUM = pendulum_urdf(moments=(1.0, 1.0, 5.0))
# MuJoCo gives all three axes the mean, 7/3; Pinocchio keeps iyy = 1. Both add m d^2 = 0.04 about
# the hinge, so M differs by 7/3 - 1 = 4/3 at every q, and G and C qd not at all.
MEAN = 7.0 / 3.0


def _scenario(tmp_path, **robot):
    (tmp_path / "pendulum.urdf").write_text(PENDULUM)
    doc = {
        "name": "pendulum", "duration": 0.2,
        "robot": {"urdf": "pendulum.urdf", **robot},
        "plant": {"timestep": 0.001, "friction": {"law": "none"}},
        "controller": {"gains": {"level": "frequency", "wn": 10.0}},
        "reference": {"step": 0.1},
    }
    path = tmp_path / "pendulum.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path, doc


@pytest.mark.slow
def test_mujoco_refuses_the_inertia_and_the_message_points_to_balance_inertia(tmp_path):
    path, _ = _scenario(tmp_path)
    proc = run_cli("run", str(path), "--out", str(tmp_path / "out"), "--no-rerun")
    assert proc.returncode == 2 and proc.stdout == "" and not (tmp_path / "out").exists()
    urdf = _show(str(tmp_path / "pendulum.urdf"))  # cut at 80 characters, as the error line cuts it
    assert proc.stderr == (
        f"error: {path}: field 'robot.urdf': got {urdf}; link 'rod' (principal "
        "moments 1, 1, 5 kg m^2) breaks the triangle inequality of inertia (A + B >= C), which MuJoCo "
        "refuses; set robot.balance_inertia: true to let MuJoCo adjust it (the parity check will then "
        "report the difference from Pinocchio's model, which keeps the URDF's inertia)\n"
    )


@pytest.mark.slow
def test_balanced_the_parity_check_names_the_difference_and_the_tolerance_that_would_pass(tmp_path):
    path, _ = _scenario(tmp_path, balance_inertia=True)
    proc = run_cli("run", str(path), "--out", str(tmp_path / "out"), "--no-rerun")
    assert proc.returncode == 2 and proc.stdout == ""
    # G and C qd agree to round-off (the masses and centres of mass are the URDF's on both sides)
    assert re.fullmatch(
        re.escape(f"error: {tmp_path / 'pendulum.urdf'}: Pinocchio and MuJoCo disagree: max |dM| = 1.33, ")
        + r"max \|d\(C qd\)\| = [0-9.e-]+, max \|dG\| = [0-9.e-]+ "
        + re.escape(
            "(tolerance 1e-08); robot.balance_inertia made MuJoCo replace the principal moments of link "
            "'rod' (1, 1, 5 -> 2.33 kg m^2) by their mean, while Pinocchio keeps the URDF's; to run with "
            "plant and model differing that much set model.parity_tolerance: 1.5 (or more), or correct "
            "the URDF's inertias\n"
        ),
        proc.stderr,
    ), proc.stderr


@pytest.mark.slow
def test_balanced_with_that_tolerance_it_runs_and_reports_the_difference(tmp_path):
    path, _ = _scenario(tmp_path, balance_inertia=True)
    out = tmp_path / "out"
    proc = run_cli("run", str(path), "--out", str(out), "--no-rerun", "--set", "model.parity_tolerance=1.5")
    assert proc.returncode == 0, proc.stderr
    assert "max |dM| = 1.3e+00, max |d(C qd)| = " in proc.stdout
    assert set(json.loads((out / "metrics.json").read_text())["compensators"]) == {"none", "daw"}


def test_the_plant_is_balanced_and_the_model_keeps_the_urdf(tmp_path):
    _, doc = _scenario(tmp_path, balance_inertia=True)
    doc["model"] = {"parity_tolerance": 1.5}
    exp = build(validate_scenario(doc, file=str(tmp_path / "pendulum.yaml")))
    plant, _ = exp.compiled_plant
    np.testing.assert_allclose(plant.body_inertia[plant.body("rod").id], [MEAN] * 3, rtol=1e-15)
    assert plant.body_mass[plant.body("rod").id] == 1.0
    for q in (-1.0, 0.0, 0.7):
        assert exp.model.inertia(np.array([q]))[0, 0] == pytest.approx(1.0 + 0.04, rel=1e-14)
    assert exp.parity.inertia == pytest.approx(MEAN - 1.0, rel=1e-12)
    assert exp.parity.gravity < 1e-12 and exp.parity.coriolis < 1e-12
    with pytest.raises(ModelParityError, match=r"max \|dM\| = 1.33, .* model.parity_tolerance: 1.5 "):
        build(validate_scenario({**doc, "model": {"parity_tolerance": 1.3}}, file=str(tmp_path / "p.yaml")))


def test_balance_inertia_changes_nothing_on_a_urdf_that_needs_none(tmp_path):
    """The shipped arms satisfy A + B >= C: balancing leaves MuJoCo's model and the parity as they were."""
    doc = {
        "name": "ur5", "duration": 0.01,
        "robot": {"name": "ur5"},
        "plant": {"timestep": 0.001, "friction": {"law": "none"}},
        "controller": {"gains": {"level": "frequency", "wn": 10.0}},
        "reference": {"step": 0.1},
    }
    plain = build(validate_scenario(doc, file="ur5.yaml"))
    doc["robot"]["balance_inertia"] = True
    balanced = build(validate_scenario(doc, file="ur5.yaml"))
    inertias = [exp.compiled_plant[0].body_inertia for exp in (plain, balanced)]
    np.testing.assert_array_equal(inertias[1], inertias[0])
    assert balanced.parity == plain.parity


def test_balance_inertia_must_be_a_boolean(tmp_path):
    _, doc = _scenario(tmp_path, balance_inertia="sometimes")
    with pytest.raises(ScenarioError) as info:
        validate_scenario(doc, file="p.yaml")
    (problem,) = info.value.problems
    assert problem.field == "robot.balance_inertia" and problem.value == "sometimes"
