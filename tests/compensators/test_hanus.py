"""Hanus's conditioning technique (`compensators/hanus.py`): a built-in declared in its own module
alone, the realisable error by hand, the law as back-calculation at T_t = T_i on a real run, and
its refusals through the real CLI."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dawr_mj.builders.experiment import build
from dawr_mj.compensators import COMPENSATORS, BackCalculation, StepSignals
from dawr_mj.compensators.declaration import builtin_laws
from dawr_mj.compensators.hanus import CLASS_PATH, LAW, ConditioningTechnique
from dawr_mj.compensators.registry import known_names
from dawr_mj.control.gains import PidGains
from dawr_mj.io.figures.palette import EXTRA, FIXED
from dawr_mj.runners.run import run_experiment
from dawr_mj.spec.loading import load_scenario
from tests.conftest import SCENARIOS, run_cli

HANUS = {"name": "hanus", "class": CLASS_PATH}
"""The law named by its class, as scenarios did before it was built in."""


def test_it_is_a_built_in_from_its_own_module_alone():
    assert builtin_laws()["hanus"] is LAW and COMPENSATORS["hanus"] is ConditioningTechnique
    assert list(COMPENSATORS)[-1] == "hanus" and "hanus" in known_names()  # ranked after mraw
    assert LAW.parameters == [] and FIXED["hanus"] == LAW.colour
    others = [colour for name, colour in FIXED.items() if name != "hanus"]
    assert LAW.colour not in [*others, *EXTRA]


def test_its_class_path_names_the_built_in():
    doc = {"compensators": [HANUS]}
    scenario = load_scenario(SCENARIOS / "paper_position.yaml", [f"compensators={doc['compensators']}"])
    assert scenario.compensator_names == ["hanus"]
    assert build(scenario).scenario.compensator_spec("hanus").law_class == CLASS_PATH


def _signals(e, x_c, excess, h):
    one = np.ones((1, 1))
    return StepSignals(e=e * one, de=0 * one, x_c=x_c * one, excess_accel=excess * one, u=0 * one,
                       sat_u=0 * one, h=h)


def test_one_step_by_hand():
    """kp = 4, ki = 2: T_i = 2 s. e = 0.25, excess_accel = 3, x_c = 1, h = 0.25.
    realisable error e^r = e + excess / kp = 0.25 + 0.75 = 1; x_c+ = 1 + 0.25 * 1 = 1.25."""
    law = ConditioningTechnique(PidGains(kp=[4.0], kd=[1.0], ki=[2.0]), 1)
    assert law.tracking_time.tolist() == [2.0]
    assert law.advance(_signals(0.25, 1.0, 3.0, 0.25)).tolist() == [[1.25]]


@settings(max_examples=50, deadline=None)
@given(kp=st.floats(0.5, 1e3), ki=st.floats(0.5, 1e3), kd=st.floats(0.1, 100.0),
       e=st.floats(-1.0, 1.0), x_c=st.floats(-1.0, 1.0), excess=st.floats(-50.0, 50.0))
def test_the_realisable_error_would_have_commanded_what_the_arm_received(kp, ki, kd, e, x_c, excess):
    """Hanus's defining property: the error the integrator is fed, e^r = (x_c+ - x_c) / h, is
    the one whose proportional term commands the acceleration that reached the arm,
    a_y(e^r) = a_y(e) - excess_accel (the rest of a_y held)."""
    h = 1e-3
    law = ConditioningTechnique(PidGains(kp=[kp], kd=[kd], ki=[ki]), 1)
    realisable = (law.advance(_signals(e, x_c, excess, h))[0, 0] - x_c) / h
    np.testing.assert_allclose(-kp * realisable, -kp * e - excess, rtol=1e-6, atol=1e-6 * (1 + abs(excess)))


def test_on_the_paper_s_5_1_it_is_back_calculation_at_the_integral_time_bit_for_bit():
    """The real loop (MuJoCo, Pinocchio): hanus and backcalc with T_t = kp / ki = 0.25 s give the
    same trace to the bit; the conditioning does unwind the integrator (overshoot far below none's)."""
    t_i = 1000.0 / 4000.0
    entries = ["none", "hanus", {"name": "backcalc", "tracking_time": t_i}]
    scenario = load_scenario(SCENARIOS / "paper_position.yaml", ["duration=6.0", f"compensators={entries}"])
    outcome = run_experiment(build(scenario))
    hanus, backcalc = outcome.result.traces["hanus"], outcome.result.traces["backcalc"]
    for field in ("y", "x_c", "u", "sat_u"):
        np.testing.assert_array_equal(getattr(hanus, field), getattr(backcalc, field), err_msg=field)
    overshoot = outcome.metrics["hanus"]["overshoot"][0]
    assert overshoot < 0.5 * outcome.metrics["none"]["overshoot"][0]


@pytest.mark.parametrize(("entry", "field", "said"), [
    ({"name": "hanus"}, "compensators.1.tracking_time", "unknown field; allowed: name"),
    (HANUS, "compensators.1", "hanus has no parameters (T_t is kp / ki), got tracking_time"),
])
def test_a_parameter_is_refused_in_one_line_naming_the_entry(write_scenario, tmp_path, entry, field, said):
    from tests.conftest import paper_document

    doc = paper_document()
    doc["compensators"] = ["none", {**entry, "tracking_time": 0.1}]
    path = write_scenario(doc, "hanus.yaml")
    result = run_cli("run", str(path), "--out", str(tmp_path / "out"))
    assert result.returncode == 2 and "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and f"field '{field}'" in lines[0] and said in lines[0], lines
    assert not (tmp_path / "out").exists()


def test_an_integral_time_below_half_the_step_is_refused():
    from dawr_mj.compensators import LoopFacts

    gains = PidGains(kp=[1.0], kd=[1.0], ki=[4000.0])  # T_i = 0.25 ms
    facts = LoopFacts(gains, effort_limit=[1.0], accel_to_force=[[1.0]], timestep=1e-3)
    with pytest.raises(ValueError, match=r"tracking_time \[0.00025\] \[s\] must exceed h / 2 = 0.0005 s"):
        ConditioningTechnique.from_params(facts, 1)
    assert isinstance(ConditioningTechnique.from_params(
        LoopFacts(PidGains(kp=[4.0], kd=[1.0], ki=[2.0]), [1.0], [[1.0]], 1e-3), 1), BackCalculation)
