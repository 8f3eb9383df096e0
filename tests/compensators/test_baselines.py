"""The baseline anti-windup laws: each formula on hand-made steps, their scenario parameters, and
what each does on the paper's position experiment."""

import math
from typing import get_args

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from dawr_mj.builders.experiment import build
from dawr_mj.builders.laws import loop_facts, make_compensator
from dawr_mj.compensators import (
    COMPENSATORS,
    BackCalculation,
    ConditionalIntegration,
    IntegratorClamp,
    LoopFacts,
    StepSignals,
)
from dawr_mj.compensators.clamp import default_limit
from dawr_mj.compensators.none import NoCompensator
from dawr_mj.control.gains import PidGains
from dawr_mj.errors import ScenarioError
from dawr_mj.spec.laws import CompensatorName
from dawr_mj.spec.loading import validate_scenario
from tests.conftest import paper_document, paper_outcome

# kd kp > ki (Assumption 2); powers of two keep every expected number exact
GAINS = PidGains(kp=[1.0, 1.0], kd=[8.0, 8.0], ki=[2.0, 2.0])


def _signals(*, e, x_c, excess_accel, h=0.25):
    e, x_c, a = (np.array([v], dtype=float) for v in (e, x_c, excess_accel))
    zeros = np.zeros_like(e)
    return StepSignals(e=e, de=zeros, x_c=x_c, excess_accel=a, u=zeros, sat_u=zeros, h=h)


def test_registry_matches_the_scenario_schema():
    assert list(COMPENSATORS) == list(get_args(CompensatorName))
    assert list(COMPENSATORS)[:7] == ["none", "daw", "conditional", "backcalc", "clamp", "mraw", "hanus"]
    assert all(COMPENSATORS[name].name == name for name in COMPENSATORS)


finite = st.floats(-1e3, 1e3, allow_nan=False)


@given(e=st.lists(finite, min_size=2, max_size=2), x_c=st.lists(st.floats(-0.5, 0.5), min_size=2, max_size=2),
       h=st.floats(1e-5, 1e-2))
def test_without_saturation_every_baseline_is_the_plain_integrator(e, x_c, h):
    """a = 0 (u = sat(u)) and x_c inside the clamp's box after the step: the laws coincide."""
    s = _signals(e=e, x_c=x_c, excess_accel=[0.0, 0.0], h=h)
    plain = NoCompensator(GAINS, 1).advance(s)
    box = float(np.max(np.abs(plain))) + 1.0
    laws = (ConditionalIntegration(GAINS, 1), BackCalculation(GAINS, 1), IntegratorClamp(GAINS, 1, limit=box))
    for law in laws:
        np.testing.assert_array_equal(law.advance(s), plain, err_msg=law.name)


@given(e=finite, x_c=st.floats(-2.0, 2.0), limit=st.floats(1e-3, 2.0))
def test_clamp_never_leaves_its_box(e, x_c, limit):
    law = IntegratorClamp(PidGains([1.0], [8.0], [2.0]), 1, limit=limit)
    x = law.advance(_signals(e=[e], x_c=[x_c], excess_accel=[0.0], h=1e-2))
    assert -limit <= x[0, 0] <= limit


def test_loop_facts_refuse_a_coupling_of_the_wrong_shape():
    with pytest.raises(ValueError, match=r"must be \(outputs, actuators\) = \(2, 1\), got \(1, 1\)"):
        LoopFacts(GAINS, effort_limit=[1.0], accel_to_force=[[1.0]], timestep=1e-3)


# ---- conditional integration: hold while a_j e_j < 0


def test_conditional_integrates_when_unsaturated_and_holds_when_the_error_deepens_saturation():
    law = ConditionalIntegration(GAINS, 1)
    # output 0: unsaturated (a = 0), integrates: 1 + 0.25 * (-0.5) = 0.875
    # output 1: a = +3 (command above the upper limit), e = -0.5: integrating makes -ki e > 0, the
    # command larger still, so it holds at 1
    x = law.advance(_signals(e=[-0.5, -0.5], x_c=[1.0, 1.0], excess_accel=[0.0, 3.0]))
    np.testing.assert_array_equal(x, [[0.875, 1.0]])


def test_conditional_integrates_when_the_error_pulls_out_of_saturation():
    law = ConditionalIntegration(GAINS, 1)
    # a = +3 with e = +0.5: integrating lowers the command, back towards the limit
    # a = -3 with e = +0.5: below the lower limit, integrating lowers it further: hold
    x = law.advance(_signals(e=[0.5, 0.5], x_c=[1.0, 1.0], excess_accel=[3.0, -3.0]))
    np.testing.assert_array_equal(x, [[1.125, 1.0]])


def test_conditional_sign_rule_in_force_units_for_one_joint():
    """u contains -K_I x_c: with u above the limit and e < 0, integrating raises u further."""
    m_kg, ki = 6.67, 599.7
    u, sat_u, e = 250.0, 100.0, -0.01
    integral_change = -m_kg * ki * e  # d u / d x_c * e: the force the integrator would add per second
    assert integral_change > 0 and (u - sat_u) > 0  # same side: deeper into saturation
    law = ConditionalIntegration(PidGains([149.9], [74.96], [ki]), 1)
    x = law.advance(_signals(e=[e], x_c=[0.0], excess_accel=[(u - sat_u) / m_kg], h=1e-3))
    assert x[0, 0] == 0.0


# ---- back-calculation: x_c' = e + a_j / (ki_j T_t)


def test_backcalc_formula_on_hand_numbers():
    law = BackCalculation(GAINS, 1, tracking_time=[0.5, 4.0])
    x = law.advance(_signals(e=[0.5, 0.5], x_c=[1.0, 1.0], excess_accel=[3.0, 0.0]))
    # output 0: 1 + 0.25 (0.5 + 3 / (2 * 0.5)) = 1.875; output 1 is unsaturated: 1 + 0.25 * 0.5
    np.testing.assert_array_equal(x, [[1.875, 1.125]])


def test_backcalc_default_tracking_time_is_sqrt_kd_over_ki():
    law = BackCalculation(GAINS, 1)
    np.testing.assert_array_equal(law.tracking_time, [2.0, 2.0])  # sqrt(8 / 2)
    paper = BackCalculation(PidGains.from_force_level([1000.0], [500.0], [4000.0], [6.67]), 1)
    assert paper.tracking_time[0] == pytest.approx(math.sqrt(500.0 / 4000.0), rel=1e-15)  # sqrt(K_D / K_I)


def test_backcalc_is_the_force_level_tracking_law_for_one_joint():
    """K_I x_c' = K_I e + (u - sat(u)) / T_t with K_I = M ki and excess_accel = (u - sat u) / M."""
    m_kg, ki, t_t, h = 6.67, 599.7, 0.3, 1e-3
    u, sat_u, e, x_c = 180.0, 100.0, -0.02, 0.01
    law = BackCalculation(PidGains([149.93], [74.96], [ki]), 1, tracking_time=t_t)
    x = law.advance(_signals(e=[e], x_c=[x_c], excess_accel=[(u - sat_u) / m_kg], h=h))
    K_I = m_kg * ki
    expected = x_c + h * (K_I * e + (u - sat_u) / t_t) / K_I
    assert x[0, 0] == pytest.approx(expected, rel=1e-14)


def test_backcalc_rejects_a_tracking_time_the_discrete_loop_cannot_follow():
    facts = LoopFacts(GAINS, effort_limit=[1.0, 1.0], accel_to_force=np.eye(2), timestep=0.25)
    with pytest.raises(ValueError, match=r"must exceed h / 2 = 0.125 s"):
        BackCalculation.from_params(facts, 1, tracking_time=np.array([0.1, 1.0]))
    with pytest.raises(ValueError, match="positive and finite"):
        BackCalculation(GAINS, 1, tracking_time=[0.0, 1.0])


# ---- clamp: x_c+ = clip(x_c + h e, -L, L)


def test_clamp_formula_on_hand_numbers():
    law = IntegratorClamp(GAINS, 1, limit=[0.5, 2.0])
    x = law.advance(_signals(e=[1.0, -1.0], x_c=[0.375, -1.0], excess_accel=[0.0, 0.0]))
    np.testing.assert_array_equal(x, [[0.5, -1.25]])  # 0.625 clipped to 0.5; -1.25 inside
    x = law.advance(_signals(e=[-4.0, -8.0], x_c=[0.5, -1.25], excess_accel=[0.0, 0.0]))
    np.testing.assert_array_equal(x, [[-0.5, -2.0]])


def test_clamp_default_limit_is_the_state_whose_integral_term_alone_demands_the_limit():
    # output 0 moves actuators 0 and 1 by 2 and -4 per unit acceleration: actuator 1 binds first,
    # at 10 / (2 * 4) = 1.25; output 1 moves actuator 0 only: 10 / (2 * 1)
    facts = LoopFacts(GAINS, effort_limit=[10.0, 10.0], accel_to_force=[[2.0, -4.0], [1.0, 0.0]],
                      timestep=0.25)
    np.testing.assert_array_equal(default_limit(facts), [1.25, 5.0])
    law = IntegratorClamp.from_params(facts, 1)
    np.testing.assert_array_equal(law.limit, [1.25, 5.0])
    with pytest.raises(ValueError, match="moves no actuator"):
        default_limit(LoopFacts(GAINS, [10.0, 10.0], [[1.0, 0.0], [0.0, 0.0]], 0.25))


@pytest.mark.parametrize(("name", "force_per_accel", "limit"), [
    ("paper_position", 6.67, 100.0 / 4000.0),  # M; effort / K_I
    ("paper_force", 6.67 / 1000.0, 100.0 / 10.0),  # M / k_e; effort / K_I
])
def test_clamp_default_on_the_paper_slider_is_effort_over_force_level_ki(name, force_per_accel, limit):
    experiment = build(validate_scenario(paper_document(name)))
    facts = loop_facts(experiment)
    assert facts.accel_to_force == pytest.approx(np.array([[force_per_accel]]), rel=1e-9)
    law = make_compensator(experiment, "clamp", 1)
    assert law.limit[0] == pytest.approx(limit, rel=1e-9)


# ---- parameters from the scenario


def test_list_items_may_be_names_or_mappings_with_parameters():
    doc = paper_document()
    doc["compensators"] = [
        "none", {"name": "backcalc", "tracking_time": 0.125}, {"name": "clamp", "limit": 0.01},
    ]
    scenario = validate_scenario(doc)
    assert scenario.compensator_names == ["none", "backcalc", "clamp"]
    experiment = build(scenario)
    assert make_compensator(experiment, "backcalc", 1).tracking_time.tolist() == [0.125]
    assert make_compensator(experiment, "clamp", 1).limit.tolist() == [0.01]
    # a law the scenario does not list gets its defaults
    assert make_compensator(experiment, "conditional", 1).name == "conditional"


@pytest.mark.parametrize(("entry", "message"), [
    ("pid", f"field 'compensators.1': got 'pid'; a compensator name, one of: {', '.join(COMPENSATORS)}, "
            "or a mapping {name: NAME, class: MODULE:ATTRIBUTE} for a law of your own"),
    ({"name": "backcalc", "tracking_tim": 0.1},
     "field 'compensators.1.tracking_tim': got 0.1; unknown field (did you mean 'tracking_time'?); "
     "allowed: name, tracking_time"),
    ({"name": "daw", "limit": 0.1}, "field 'compensators.1.limit': got 0.1; unknown field; allowed: name"),
    ({"name": "clamp", "limit": -1.0},
     "field 'compensators.1.limit': got -1.0; input should be greater than 0"),
    (7, "field 'compensators.1': got 7; a compensator name or a mapping such as {name: backcalc, "
        "tracking_time: 0.1}"),
])
def test_bad_compensator_entries_name_the_field(entry, message):
    doc = paper_document()
    doc["compensators"] = ["none", entry]
    with pytest.raises(ScenarioError) as info:
        validate_scenario(doc, file="s.yaml")
    assert f"s.yaml: {message}" in str(info.value).splitlines()


def test_parameter_the_law_refuses_is_a_scenario_error_at_build():
    doc = paper_document()
    doc["compensators"] = ["none", {"name": "backcalc", "tracking_time": 0.0004}]  # h = 1 ms
    experiment = build(validate_scenario(doc, file="s.yaml"))
    with pytest.raises(ScenarioError, match=r"s.yaml: field 'compensators.1': got .*exceed h / 2 = 0.0005 s"):
        make_compensator(experiment, "backcalc", 1)
    doc["compensators"] = ["none", {"name": "clamp", "limit": [0.1, 0.2]}]
    experiment = build(validate_scenario(doc, file="s.yaml"))
    wanted = r"'compensators.1.limit': got \[0.1, 0.2\]; one value, or a list of 1"
    with pytest.raises(ScenarioError, match=wanted):
        make_compensator(experiment, "clamp", 1)


# ---- on the paper's position experiment (sec. 5.1)

ALL = ("none", "daw", "conditional", "backcalc", "clamp")


@pytest.mark.slow
def test_every_baseline_cuts_the_overshoot_and_only_daw_matches_the_twin():
    outcome = paper_outcome("paper_position", ALL)
    overshoot = {c: outcome.metrics[c]["overshoot"][0] for c in ALL}
    J = {c: outcome.metrics[c]["J"][0] for c in ALL}
    for comp in ("conditional", "backcalc", "clamp"):
        assert overshoot[comp] < 0.3 * overshoot["none"], (comp, overshoot)
        assert 1e-6 * J["none"] < J[comp] < 0.05 * J["none"], (comp, J)
    assert J["daw"] < 1e-12 * J["none"]
    assert overshoot["daw"] == min(overshoot.values())


def test_conditional_holds_x_c_exactly_while_the_error_deepens_saturation():
    trace = paper_outcome("paper_position", ALL).result.traces["conditional"]
    step = np.diff(trace.x_c[:, 0])
    excess = (trace.u - trace.sat_u)[:-1, 0]
    hold = excess * trace.e[:-1, 0] < 0
    assert hold.sum() > 1000  # most of the 3 s window
    np.testing.assert_array_equal(step[hold], 0.0)
    np.testing.assert_allclose(step[~hold], 1e-3 * trace.e[:-1, 0][~hold], rtol=0, atol=1e-17)


def test_clamp_keeps_x_c_in_its_box_and_reaches_the_wall():
    trace = paper_outcome("paper_position", ALL).result.traces["clamp"]
    limit = 100.0 / 4000.0
    assert np.max(np.abs(trace.x_c)) <= limit * (1 + 1e-12)
    assert np.max(np.abs(trace.x_c)) == pytest.approx(limit, rel=1e-9)


@given(e=st.lists(finite, min_size=2, max_size=2), x_c=st.lists(st.floats(-2.0, 2.0), min_size=2, max_size=2),
       a=st.lists(finite, min_size=2, max_size=2), h=st.floats(1e-5, 1e-2))
def test_advancing_in_place_gives_the_same_numbers_and_state(e, x_c, a, h):
    """The loop advances each law in place on its own x_c buffer: the same x_c and x_aw as
    `advance`, for every law."""
    for name, cls in COMPENSATORS.items():
        params = {"limit": 1.0} if name == "clamp" else {}
        returned, in_place = cls(GAINS, 1, **params), cls(GAINS, 1, **params)
        s = _signals(e=e, x_c=x_c, excess_accel=a, h=h)
        t = _signals(e=e, x_c=x_c, excess_accel=a, h=h)
        for _ in range(3):  # a state that evolves (DAW's x_aw) stays equal too
            expected = returned.advance(s)
            s.x_c[:] = expected
            in_place.advance_in_place(t)
            np.testing.assert_array_equal(t.x_c, expected, err_msg=name)
            np.testing.assert_array_equal(in_place.x_aw, returned.x_aw, err_msg=name)
