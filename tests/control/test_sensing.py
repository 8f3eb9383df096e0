"""The controller's sensors (dawr_mj.control.sensing), each effect checked against its definition on a
recorded trace; the loop's use of them is compared with the oracle in tests/sim/test_loop.py."""

import functools

import numpy as np
import pytest

from dawr_mj.builders.experiment import build
from dawr_mj.builders.rows import simulate
from dawr_mj.control.sensing import JointSensors, PerfectSensing
from dawr_mj.errors import ScenarioError
from dawr_mj.sim.trace import trace_bytes
from dawr_mj.spec.loading import load_scenario
from tests.conftest import SCENARIOS


def _run(name: str, *overrides: str):
    return simulate(build(load_scenario(SCENARIOS / f"{name}.yaml", list(overrides))))


def _rows(result):
    return [*result.traces.values(), result.twin]


def test_the_default_section_is_the_exact_state():
    for overrides in ([], ["sensing={}"], ["sensing={seed: 7}"]):
        short = ["duration=0.1", "disturbances=[]", *overrides]
        exp = build(load_scenario(SCENARIOS / "paper_position.yaml", short))
        assert isinstance(exp.sensing, PerfectSensing)
    exact = _run("paper_position", "duration=4.5")
    assert all(trace.measured is None for trace in _rows(exact))


def test_an_encoder_reports_whole_counts_of_the_nearest_position():
    # the slider's linear encoder: 1e4 counts per metre, a count of 0.1 mm
    result = _run("paper_position", "duration=4.5", "sensing.encoder_counts=10000")
    for trace in _rows(result):
        q_measured = trace.measured[0][:, 0]
        counts = q_measured / 1e-4
        assert np.max(np.abs(counts - np.round(counts))) < 1e-9
        assert np.max(np.abs(q_measured - trace.q[:, 0])) <= 0.5e-4 + 1e-12
        assert np.unique(np.round(counts)).size > 100  # the carriage moved over many counts


def test_a_revolute_joints_count_is_a_turn_over_the_counts():
    result = _run("panda_push", "duration=0.6", "disturbances.0.start=0.1", "disturbances.0.end=0.5",
                  "sensing.encoder_counts=4096")
    step = 2.0 * np.pi / 4096
    trace = result.traces["none"]
    counts = trace.measured[0] / step
    assert np.max(np.abs(counts - np.round(counts))) < 1e-6
    assert np.max(np.abs(trace.measured[0] - trace.q)) <= step / 2 + 1e-12


def test_position_and_velocity_noise_have_their_standard_deviations_and_no_bias():
    result = _run("paper_position", "sensing={position_noise: 2.0e-4, velocity: {noise: 3.0e-3}, seed: 11}")
    trace = result.traces["daw"]
    cases = ((trace.measured[0], trace.q, 2.0e-4), (trace.measured[1], trace.qd, 3.0e-3))
    for measured, true, sigma in cases:
        noise = (measured - true)[:, 0]
        n = noise.size  # 10,000 samples: the sample std is within 5 % with overwhelming odds
        assert abs(noise.mean()) < 5 * sigma / np.sqrt(n)
        assert abs(noise.std() / sigma - 1.0) < 0.05
        assert abs(np.corrcoef(noise[1:], noise[:-1])[0, 1]) < 0.05  # white: new draw per sample


def test_every_row_sees_the_same_realisation_and_the_seed_fixes_it():
    overrides = ("duration=4.5", "sensing={position_noise: 1.0e-4, seed: 3}")
    first, again = _run("paper_position", *overrides), _run("paper_position", *overrides)
    noises = [trace.measured[0] - trace.q for trace in _rows(first)]
    for noise in noises[1:]:
        np.testing.assert_allclose(noise, noises[0], rtol=0, atol=1e-15)
    for a, b in zip(_rows(first), _rows(again), strict=True):
        assert np.array_equal(a.u, b.u) and np.array_equal(a.measured[0], b.measured[0])
    other = _run("paper_position", "duration=4.5", "sensing={position_noise: 1.0e-4, seed: 4}")
    assert not np.array_equal(other.traces["daw"].measured[0], first.traces["daw"].measured[0])


def test_switching_on_one_noise_leaves_the_others_realisation():
    alone = _run("paper_position", "duration=4.5", "sensing={position_noise: 1.0e-4}")
    both = _run("paper_position", "duration=4.5",
                "sensing={position_noise: 1.0e-4, velocity: {noise: 1.0e-3}}")
    np.testing.assert_allclose(
        alone.twin.measured[0] - alone.twin.q, both.twin.measured[0] - both.twin.q, rtol=0, atol=1e-15
    )


@pytest.mark.parametrize("period, every", [(None, 1), (0.002, 2)])
def test_a_delay_is_exactly_that_many_control_samples(period, every):
    overrides = ["duration=4.5", "sensing.delay=3"]
    overrides += [] if period is None else [f"controller.period={period}"]
    result = _run("paper_position", *overrides)
    lag = 3 * every
    for trace in _rows(result):
        q_measured, qd_measured = trace.measured[0], trace.measured[1]
        samples = (np.arange(trace.t.size) // every) * every  # the held control sample of each step
        delayed = np.maximum(samples - lag, 0)
        assert np.array_equal(q_measured, trace.q[delayed])
        assert np.array_equal(qd_measured, trace.qd[delayed])
    assert np.any(result.traces["none"].q[lag:] != result.traces["none"].q[:-lag])  # it moves


def test_a_filtered_difference_follows_its_recursion_and_time_constant():
    result = _run("paper_position", "duration=4.5",
                  "sensing={encoder_counts: 1.0e5, velocity: {source: filtered_difference, cutoff_hz: 30.0}}")
    period, alpha = 1e-3, 1.0 - np.exp(-2.0 * np.pi * 30.0 * 1e-3)
    q_measured, v = result.traces["none"].measured[0][:, 0], result.traces["none"].measured[1][:, 0]
    expected, before = np.zeros_like(v), q_measured[0]
    for j in range(1, v.size):  # v_j = v_j-1 + alpha ((q_j - q_j-1) / T - v_j-1), v_0 = 0
        expected[j] = expected[j - 1] + alpha * ((q_measured[j] - before) / period - expected[j - 1])
        before = q_measured[j]
    np.testing.assert_allclose(v, expected, rtol=1e-12, atol=1e-12)
    # the filter's own response: a ramp q = c t gives v = c (1 - exp(-t / tau)), tau = 1 / (2 pi f_c)
    cutoff, T, c = 5.0, 1e-3, 0.2
    sensors = JointSensors(quantum=[np.inf], position_noise=[0.0], velocity="filtered_difference",
                           velocity_noise=[0.0], cutoff_hz=[cutoff], delay=0, force_noise=0.0, force_delay=0,
                           period=T, seed=0)
    sensors.reset(1, 1)
    tau = 1.0 / (2.0 * np.pi * cutoff)
    response = [float(sensors.measure(j, np.array([[c * j * T]]), np.zeros((1, 1)), np.zeros(1))[1][0, 0])
                for j in range(400)]
    t = np.arange(400) * T
    np.testing.assert_allclose(response, c * (1.0 - np.exp(-t / tau)), rtol=1e-9, atol=1e-12)


@functools.cache
def _noisy_wall_force():
    """Sec. 5.2 (a 1 s push) read by a wall-force sensor with noise 0.8 N and a delay of 2 steps:
    25,000 samples, run once for the two tests below."""
    return _run("paper_force", "duration=2.5", "disturbances.0.end=2.0",
                "sensing.wall_force={noise: 0.8, delay: 2}")


@pytest.mark.slow
def test_the_wall_force_sensor_adds_its_noise_and_delay():
    result = _noisy_wall_force()
    trace = result.traces["daw"]
    # the force the controller reads at step k is the contact force MuJoCo left after step k - 1
    true_at_start = np.concatenate([[0.0], trace.f_wall[:-1]])
    measured = trace.measured[2]
    noise = measured[2:] - true_at_start[:-2]
    assert abs(noise.std() / 0.8 - 1.0) < 0.06 and abs(noise.mean()) < 5 * 0.8 / np.sqrt(noise.size)
    assert np.array_equal(trace.measured[0], trace.q)  # the joints' sensors stay exact


@pytest.mark.slow
def test_the_recorded_output_is_the_true_one():
    # the force output's y is what the wall applied, not the noisy reading the controller used
    trace = _noisy_wall_force().traces["none"]
    true_at_start = np.concatenate([[0.0], trace.f_wall[:-1]])
    np.testing.assert_allclose(trace.y[:, 0], true_at_start, rtol=0, atol=1e-9)
    assert np.max(np.abs(trace.measured[2] - true_at_start)) > 1.0


@pytest.mark.parametrize("overrides, field, words", [
    (["sensing.velocity={source: filtered_difference, noise: 0.1}"], "sensing.velocity",
     "no noise of its own"),
    (["sensing.velocity={cutoff_hz: 10.0}"], "sensing.velocity", "needs source 'filtered_difference'"),
    (["sensing.wall_force.noise=1.0"], "sensing.wall_force", "needs a plant.wall"),
    (["sensing.delay=1.5"], "sensing.delay", "integer"),
    (["sensing.delay=-1"], "sensing.delay", "greater than or equal to 0"),
    (["sensing.delay=true"], "sensing.delay", "integer"),
    (["sensing.seed=1.0"], "sensing.seed", "integer"),
    (["sensing.encoder_counts=0"], "sensing.encoder_counts", "greater than 0"),
])
def test_bad_sensing_fields_are_refused_by_name(overrides, field, words):
    with pytest.raises(ScenarioError) as info:
        load_scenario(SCENARIOS / "paper_position.yaml", overrides)
    problems = info.value.problems
    assert any(p.field == field and words in p.allowed for p in problems), [str(p) for p in problems]


def test_a_per_joint_list_of_the_wrong_length_names_the_field():
    scenario = load_scenario(SCENARIOS / "panda_push.yaml", ["sensing.position_noise=[0.1, 0.2]"])
    with pytest.raises(ScenarioError) as info:
        build(scenario)
    assert info.value.problems[0].field == "sensing.position_noise"


def test_the_memory_estimate_counts_the_measurements():
    assert trace_bytes(1, 1, 7, 7, measured=True) - trace_bytes(1, 1, 7, 7) == 2 * (2 * 7 + 1) * 8
