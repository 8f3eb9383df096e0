"""The controller's friction estimate F_hat of eq. (9): `controller.friction_estimate.shape`.

`sign` is eq. (4), f_c sgn(qd) + sigma_2 qd, the plant's own law (Theorem 1's exact cancellation);
`tanh` is f_c tanh(qd / v_s) + sigma_2 qd, which stops the command from flipping by 2 f_c every
step while the slider of sec. 5.1 is stuck under the push.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dawr_mj.builders.experiment import build
from dawr_mj.plant.friction import CoulombViscous
from dawr_mj.runners.run import run_scenario
from dawr_mj.spec.loading import validate_scenario
from dawr_mj.spec.schema import DEFAULT_SMOOTHING_VELOCITY
from tests.conftest import SCENARIOS, paper_document, run_cli

CHEAP = settings(max_examples=60, deadline=None, derandomize=True, database=None)
speeds = st.floats(-5.0, 5.0, allow_nan=False)
coefficients = st.floats(0.0, 100.0, allow_nan=False)
smoothing = st.floats(1e-4, 1.0, allow_nan=False)


def _estimate(**fields) -> dict:
    """paper_position.yaml's document with `controller.friction_estimate: fields`."""
    doc = paper_document()
    doc["controller"]["friction_estimate"] = fields
    return doc


# ---------------------------------------------------------------------------------------------
# The law's numbers


def test_tanh_estimate_has_the_hand_computed_values():
    law = CoulombViscous(np.array([25.0, 2.0]), np.array([48.54, 0.5]), np.array([0.01, 0.1]))
    # 25 tanh(1) + 48.54 0.01 and 2 tanh(-0.5) - 0.5 0.05, tanh from its definition
    tanh_1, tanh_half = (math.e**2 - 1) / (math.e**2 + 1), (math.e - 1) / (math.e + 1)
    expected = [25.0 * tanh_1 + 0.4854, -2.0 * tanh_half - 0.025]
    np.testing.assert_allclose(law.force(np.array([0.01, -0.05])), expected, rtol=1e-14)
    np.testing.assert_allclose(expected, [19.525253898894122, -0.9492343145200195], rtol=1e-14)
    assert law.force(np.zeros(2)).tolist() == [0.0, 0.0]  # tanh(0) = sgn(0) = 0
    # far above v_s the Coulomb term is f_c to the bit: the estimate meets eq. (4)
    assert law.force(np.array([1.0, -10.0])).tolist() == [25.0 + 48.54, -2.0 - 5.0]


def test_a_scaled_tanh_estimate_scales_f_c_and_sigma_2_and_keeps_v_s():
    law = CoulombViscous(np.array([25.0]), np.array([48.54]), np.array([0.02])).scaled(0.5)
    assert law.smoothing_velocity.tolist() == [0.02]
    assert law.force(np.array([0.02]))[0] == pytest.approx(12.5 * math.tanh(1.0) + 24.27 * 0.02, rel=1e-15)


@CHEAP
@given(qd=st.lists(speeds, min_size=1, max_size=6), f_c=coefficients, sigma_2=coefficients, v_s=smoothing)
def test_the_batched_passes_give_the_single_rows_numbers(qd, f_c, sigma_2, v_s):
    """The batched loop (`add_force`, `applied_force`) and the oracle (`force`) agree to the bit."""
    law = CoulombViscous(np.array([f_c]), np.array([sigma_2]), np.array([v_s]))
    rows = np.array(qd).reshape(-1, 1)
    single = np.array([law.force(row)[0] for row in rows]).reshape(-1, 1)
    out = np.full_like(rows, 3.0)
    law.add_force(rows, out)
    assert np.array_equal(out, single + 3.0)
    d = np.full_like(rows, 7.0)
    law.applied_force(rows, law.initial_state(1), 1e-3, d, out)
    assert np.array_equal(out, -single - 7.0)


@CHEAP
@given(a=speeds, b=speeds, f_c=coefficients, sigma_2=coefficients, v_s=smoothing)
def test_tanh_is_odd_below_the_sign_estimate_and_bounds_its_step(a, b, f_c, sigma_2, v_s):
    """|F_tanh| <= |F_sign| with the same sign, F_tanh(-qd) = -F_tanh(qd), and a step of qd moves
    F_tanh by at most (f_c / v_s + sigma_2) |qd_b - qd_a|: the bound on the command's chatter that
    sgn, which jumps by 2 f_c across zero, lacks."""
    sign = CoulombViscous(np.array([f_c]), np.array([sigma_2]))
    smooth = CoulombViscous(np.array([f_c]), np.array([sigma_2]), np.array([v_s]))
    fa, fb = smooth.force(np.array([a]))[0], smooth.force(np.array([b]))[0]
    exact = sign.force(np.array([a]))[0]
    assert abs(fa) <= abs(exact) + 1e-12 and fa * exact >= 0.0
    assert smooth.force(np.array([-a]))[0] == -fa
    assert abs(fb - fa) <= (f_c / v_s + sigma_2) * abs(b - a) * (1 + 1e-12) + 1e-12


@CHEAP
@given(qd=speeds, f_c=coefficients, sigma_2=coefficients)
def test_sign_is_eq4_to_the_bit(qd, f_c, sigma_2):
    """The default (no smoothing velocity) is eq. (4) written out, the numbers it always had."""
    sgn = 1.0 if qd > 0 else (-1.0 if qd < 0 else 0.0)
    law = CoulombViscous(np.array([f_c]), np.array([sigma_2]))
    assert law.smoothing_velocity.tolist() == [0.0]
    assert law.force(np.array([qd]))[0] == f_c * sgn + sigma_2 * qd


# ---------------------------------------------------------------------------------------------
# The scenario's field


def test_the_built_controller_smooths_the_plants_coefficients():
    friction = build(validate_scenario(_estimate(shape="tanh"), file="s.yaml")).controller.friction
    assert friction.smoothing_velocity.tolist() == [DEFAULT_SMOOTHING_VELOCITY] == [0.01]
    expected = 25.0 * math.tanh(0.5) + 48.54 * 0.005
    assert friction.force(np.array([0.005]))[0] == pytest.approx(expected, rel=1e-15)
    doc = _estimate(shape="tanh", smoothing_velocity=0.05, coulomb=20.0)
    doc["model"] = {"friction_scale": 0.5}
    friction = build(validate_scenario(doc, file="s.yaml")).controller.friction
    expected = 10.0 * math.tanh(1.0) + 24.27 * 0.05  # f_c and sigma_2 halved, v_s kept
    assert friction.force(np.array([0.05]))[0] == pytest.approx(expected, rel=1e-15)
    # the plant keeps eq. (4)
    plant = build(validate_scenario(doc, file="s.yaml")).plant_friction
    assert plant.smoothing_velocity.tolist() == [0.0]


def _short(doc: dict) -> dict:
    """Sec. 5.1 cut to 2.5 s, the push on [1, 2.4) s: the slider is stuck from about 1.2 s."""
    doc["duration"], doc["disturbances"][0]["end"] = 2.5, 2.4
    return doc


def test_shape_sign_is_the_default_trace_for_trace():
    """`shape: sign` written out runs exactly the scenario without it (today's traces)."""
    plain = run_scenario(validate_scenario(_short(paper_document()), file="a.yaml"))
    sign = run_scenario(validate_scenario(_short(_estimate(shape="sign")), file="b.yaml"))
    for label in ("none", "daw"):
        a, b = plain.result.traces[label], sign.result.traces[label]
        assert np.array_equal(a.u, b.u) and np.array_equal(a.y, b.y) and np.array_equal(a.x_c, b.x_c)


def _stuck_chatter(outcome, label: str) -> float:
    """max |u_k+1 - u_k| [N] while the slider is stuck under the push (1.5 s <= t < 2.4 s)."""
    trace = outcome.result.traces[label]
    stuck = (trace.t[:-1] >= 1.5) & (trace.t[1:] < 2.4)
    return float(np.abs(np.diff(trace.u[:, 0]))[stuck].max())


def test_tanh_takes_the_stuck_sliders_command_chatter_from_2_f_c_to_a_fifth():
    """Measured on the full 5.1 run: 49.6 N (sign) against 8.4 N (tanh, v_s = 0.01 m/s)."""
    laws = ["daw", "conditional"]
    sign, smooth = (
        run_scenario(validate_scenario(_short(doc), file="s.yaml"), compensators=laws)
        for doc in (paper_document(), _estimate(shape="tanh"))
    )
    for label in laws:
        before, after = _stuck_chatter(sign, label), _stuck_chatter(smooth, label)
        assert before > 45.0, (label, before)  # sgn flips: 2 f_c = 50 N less the PID's share
        assert after < before / 5, (label, before, after)
        # still pinned at the limit: the estimate changed the command, not the saturation
        assert smooth.metrics[label]["saturated_fraction"][0] > 0.3


# ---------------------------------------------------------------------------------------------
# Refused before anything runs


@pytest.mark.slow
@pytest.mark.parametrize(
    "setting, value, allowed",
    [
        ("controller.friction_estimate.shape=foo", "'foo'", "input should be 'sign' or 'tanh'"),
        ("controller.friction_estimate.smoothing_velocity=0", "0", "greater than 0"),
        ("controller.friction_estimate.smoothing_velocity=-0.5", "-0.5", "greater than 0"),
        ("controller.friction_estimate={shape: sign, smoothing_velocity: 0.02}", "0.02",
         "needs shape 'tanh'"),
        ("controller.friction_estimate.smoothing_velocity=[0.01, 0.02]", "[0.01, 0.02]", "a list of 1"),
    ],
)
def test_a_bad_estimate_is_one_error_line_and_nothing_is_written(tmp_path, setting, value, allowed):
    out = tmp_path / "out"
    proc = run_cli("run", str(SCENARIOS / "paper_position_smooth.yaml"), "--set", setting, "--out", str(out))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    field = "smoothing_velocity" if "smoothing" in setting else "shape"
    assert lines[0].startswith("error: ") and "paper_position_smooth.yaml" in lines[0]
    assert f"field 'controller.friction_estimate.{field}': got {value};" in lines[0], lines[0]
    assert allowed in lines[0], lines[0]
    assert not out.exists() and proc.stdout == ""
