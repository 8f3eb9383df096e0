"""`dawr-mj bench` reports the contract's keys; its timing alternates the floor and the loop.

The numbers themselves are not judged here: the machine is shared and noisy.
"""

import dataclasses
import json
import math

import pytest

from dawr_mj.builders.experiment import build
from dawr_mj.runners.bench import common
from dawr_mj.runners.bench import report as bench_report
from dawr_mj.runners.bench.common import DEFAULT_SCENARIO, WORKLOADS, Sizes, interleaved_medians
from dawr_mj.runners.bench.floor import Floor
from dawr_mj.runners.bench.scaling import panda_with
from dawr_mj.runners.bench.stages import StageClock
from dawr_mj.spec.loading import load_scenario
from tests.conftest import run_cli

TINY = Sizes(
    steps=20,
    repeats=1,
    batch=3,
    scaling_dofs=(1,),
    scaling_batches=(1, 2),
    scaling_steps=20,
    mujoco_rows=(2, 3),
    mujoco_steps=20,
    end_to_end_repeats=1,
    overrides=("duration=0.02", "disturbances=[]"),
    sweep_workers=(1,),
    sweep_rounds=1,
    sweep_limit=2,
    sweep_set=("duration=4.5",),
)
WORKLOAD_KEYS = {
    "scenario", "overrides", "robot_dof", "timestep", "steps", "simulated_s", "repeats", "batch", "floor",
    "saturated_fraction", "floor_us", "single_us_per_step", "single_us_per_plant_step", "single_ratio",
    "single_step_ratio", "batch_us_per_run_step", "batch_ratio", "targets",
}  # fmt: skip
POSITIVE = ("floor_us", "single_us_per_step", "single_us_per_plant_step", "single_ratio",
            "single_step_ratio", "batch_us_per_run_step", "batch_ratio")  # fmt: skip


def _numbers(doc) -> list[float]:
    """Every number in a JSON document, booleans aside."""
    if isinstance(doc, dict):
        return [x for v in doc.values() for x in _numbers(v)]
    if isinstance(doc, list):
        return [x for v in doc for x in _numbers(v)]
    if isinstance(doc, bool) or not isinstance(doc, int | float):
        return []
    return [float(doc)]


SINGLE_RATIO_TARGETS = {"joint": 2.5, "wall_force": 4.0, "task_force": 6.0}
"""The performance issue's table: each workload's most single_ratio (batch_ratio: 1.5 for all)."""


def _check_workload(entry: dict, *, steps: int, batch: int, name: str = "joint") -> None:
    assert set(entry) == WORKLOAD_KEYS
    assert entry["steps"] == steps and entry["batch"] == batch
    for key in POSITIVE:
        assert entry[key] > 0 and math.isfinite(entry[key]), key
    assert 0.0 <= entry["saturated_fraction"] <= 1.0
    single = SINGLE_RATIO_TARGETS[name]
    assert entry["targets"] == {
        "single_ratio": {"max": single, "met": entry["single_ratio"] <= single},
        "batch_ratio": {"max": 1.5, "met": entry["batch_ratio"] <= 1.5},
    }


def test_interleaved_medians_alternate_the_floor_and_the_loops():
    calls = []

    def fake(name):
        return lambda: calls.append(name)

    floor, single, batch = fake("floor"), fake("single"), fake("batch")
    schedule = [("floor", floor), ("single", single), ("floor", floor), ("batch", batch)]
    medians = interleaved_medians(schedule, 3)
    warmup = ["floor", "single", "batch"]
    assert calls == warmup + ["floor", "single", "floor", "batch"] * 3
    assert set(medians) == {"floor", "single", "batch"}
    assert all(m >= 0 and math.isfinite(m) for m in medians.values())

    calls.clear()
    interleaved_medians([("a", fake("a")), ("b", fake("b"))], 2, warmup=False)
    assert calls == ["a", "b", "a", "b"]


def test_interleaved_medians_pool_a_repeated_name(monkeypatch):
    # a clock read before and after each slot: the floor's slots take 1 s and 3 s, the loop's 10 s
    ticks = iter([0, 1, 1, 11, 11, 14, 14, 24])
    monkeypatch.setattr(common.time, "perf_counter", lambda: next(ticks))
    idle = lambda: None  # noqa: E731
    schedule = [("floor", idle), ("loop", idle), ("floor", idle), ("loop", idle)]
    assert interleaved_medians(schedule, 1, warmup=False) == {"floor": 2, "loop": 10}


@pytest.mark.slow
def test_bench_report_has_every_key():
    report = json.loads(json.dumps(bench_report.report(TINY)))  # as `--json` prints it
    assert {"machine", "workloads", "scaling", "mujoco_batch", "recording", "sweeps", "end_to_end",
            "elapsed_s"} <= set(report)
    assert set(report["workloads"]) == {"joint", "wall_force", "task_force"}
    for name, entry in report["workloads"].items():
        _check_workload(entry, steps=TINY.steps, batch=TINY.batch, name=name)
    # the top level is the joint workload, as the contract has it
    _check_workload({k: report[k] for k in WORKLOAD_KEYS}, steps=TINY.steps, batch=TINY.batch)
    assert report["floor_us"] == report["workloads"]["joint"]["floor_us"]
    assert report["robot_dof"] == report["workloads"]["task_force"]["robot_dof"] == 7
    assert report["workloads"]["wall_force"]["robot_dof"] == 1
    assert report["workloads"]["wall_force"]["timestep"] == pytest.approx(1e-4)
    assert "reference_ratio" not in report

    assert [(row["dof"], row["batch"]) for row in report["scaling"]] == [(1, 1), (1, 2)]
    for row in report["scaling"]:
        assert row["floor_us"] > 0 and row["us_per_run_step"] > 0 and row["ratio"] > 0

    mb = report["mujoco_batch"]
    assert mb["threads"] >= 1 and set(mb["workloads"]) == {"joint", "wall_force"}
    for entry in mb["workloads"].values():
        assert [row["rows"] for row in entry["table"]] == list(TINY.mujoco_rows)
        for row in entry["table"]:
            for key in ("loop_us_per_row_step", "batch_us_per_row_step", "batch_1thread_us_per_row_step",
                        "batch_speedup", "batch_1thread_speedup", "batch_setup_us"):  # fmt: skip
                assert row[key] > 0, key
            assert row["identical"] is True  # Batch steps each row as mj_step does, to the bit

    e = report["end_to_end"]
    for key in ("total_s", "imports_s", "simulation_s", "with_recording_s", "compare_force_s",
                "compare_position_s", "compare_ratio"):  # fmt: skip
        assert e[key] > 0, key
    assert e["compare_ratio"] == pytest.approx(e["compare_force_s"] / e["compare_position_s"])
    assert e["targets"] == {"compare_ratio": {"max": 3.0, "met": e["compare_ratio"] <= 3.0}}
    r = report["recording"]
    assert r["run_s"] > 0 and r["file_bytes"] > 0 and r["record_first_s"] > 0
    assert r["targets"] == {
        "overhead": {"max": 0.15, "met": r["overhead"] <= 0.15},
        "file_bytes": {"max": 10e6, "met": r["file_bytes"] <= 10e6},
    }

    stages = report["stages"]
    assert stages["repeats"] == 1 and stages["overrides"] == list(TINY.overrides)
    assert set(stages["scenarios"]) == {"paper_position", "panda_push"}
    for entry in stages["scenarios"].values():
        # every stage a run goes through, in the order a terminal shows them
        assert [key for key in entry if key.endswith("_s")] == [
            "total_s", "imports_s", "read_s", "build_s", "simulation_s", "metrics_s", "metrics_json_s",
            "traces_parquet_s", "figures_s", "recording_rrd_s", "report_html_s", "interpreter_s"]
        assert all(entry[key] > 0 for key in entry if key.endswith("_s") and key != "interpreter_s")
        timed = [k for k in entry if k.endswith("_s") and k not in ("total_s", "interpreter_s")]
        in_process = sum(entry[k] for k in timed)  # one round: the stages of one process
        assert in_process <= entry["total_s"]
        assert entry["interpreter_s"] == pytest.approx(entry["total_s"] - in_process)
        work = entry["imports_s"] + entry["simulation_s"]
        assert entry["total_over_work"] == pytest.approx(entry["total_s"] / work)
        assert entry["targets"] == {"total_over_work": {"max": 2.0, "met": entry["total_over_work"] <= 2.0},
                                    "imports_s": {"max": 1.0, "met": entry["imports_s"] <= 1.0}}

    sweeps = report["sweeps"]["sweeps"]
    assert set(sweeps) == {"uncertainty_position", "uncertainty_lugre"}
    for name, entry in sweeps.items():
        assert entry["points"] == 2 and entry["identical"] is True  # the same table either way
        assert [(row["workers"], row["batch"]) for row in entry["table"]] == [
            (1, "one point per simulation"), (1, "points as rows")]
        assert all(row["points_per_s"] > 0 and row["cpu_s_per_point"] > 0 for row in entry["table"])
        target = {"uncertainty_position": 5.0, "uncertainty_lugre": 10.0}[name]
        assert entry["targets"] == {"speedup": {"min": target, "met": entry["speedup"] >= target}}

    assert all(math.isfinite(x) for x in _numbers(report))
    assert {"mujoco", "pinocchio", "numpy", "cpu", "load_average"} <= set(report["machine"])
    text = bench_report.format_report(report)
    for name in ("joint", "wall_force", "task_force", "MuJoCo stepping", "compare", "uncertainty_lugre",
                 "stages of `dawr-mj run`", "panda_push: total"):
        assert name in text


def test_a_stage_clock_keeps_each_stage_and_the_simulation_from_its_first_report():
    ticks = iter([0.0, 1.0, 3.0, 3.5, 4.0, 10.0])
    clock = StageClock(clock=lambda: next(ticks))
    clock.stage("build")          # 0
    clock.simulated(0.1)          # 1: the build ends, the simulation begins
    clock.simulated(0.2)          # (no tick: the simulation goes on)
    clock.stage("metrics")        # 3
    clock.stage("figures (3 PNG)")  # 3.5
    clock.stage("traces.parquet")  # 4
    clock.close()                 # 10
    assert clock.times == {"build": 1.0, "simulation": 2.0, "metrics": 0.5, "figures": 0.5,
                           "traces_parquet": 6.0}


@pytest.mark.slow
def test_bench_json_quick_has_the_contract_keys():
    proc = run_cli("bench", "--json", "--quick", "--steps", "20", "--repeats", "1", "--batch", "4")
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout)
    for key in ("floor_us", "single_ratio", "batch_ratio", "machine", "repeats", "steps", "workloads"):
        assert key in report, key
    assert report["robot_dof"] == 7 and report["batch"] == 4 and report["steps"] == 20
    for name, entry in report["workloads"].items():
        _check_workload(entry, steps=20, batch=4, name=name)
    assert not {"scaling", "mujoco_batch", "recording", "sweeps", "end_to_end"} & set(report)


@pytest.mark.slow
def test_bench_refuses_bad_sizes():
    proc = run_cli("bench", "--steps", "1")
    assert proc.returncode == 2 and "--steps" in proc.stderr
    proc = run_cli("bench", "--repeats", "0")
    assert proc.returncode == 2 and "--repeats" in proc.stderr


@pytest.mark.slow
@pytest.mark.parametrize(("args", "flag"), [(("--batch", "10000000"), "--batch 10000000"),
                                            (("--steps", "10000000000"), "--steps 10000000000")])
def test_bench_refuses_a_batch_beyond_the_memory_budget_at_once(args, flag):
    """The runs' own memory estimate (`trace_bytes` against `memory_budget`), applied to the timed
    batch before any row is made: at once, one line, the limit in it; not a MemoryError later."""
    # the unbounded bench allocated for minutes: the timeout fails it (no time is measured here)
    proc = run_cli("bench", "--quick", "--quiet", *args, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    (line,) = proc.stderr.splitlines()
    assert line.startswith(f"error: {flag}: the joint workload's batch of "), line
    assert "GiB of traces, above the memory budget of " in line, line
    allowed = "--batch from 2 to " if flag.startswith("--batch") else "--steps at most "
    assert allowed in line and proc.stdout == "", line


def test_the_floor_of_a_wall_workload_presses_the_wall():
    exp = dataclasses.replace(build(load_scenario(WORKLOADS["wall_force"])), steps=50)
    floor = Floor(exp, 50)
    assert floor.model.npair == 1  # the experiment's own plant, its wall contact included
    floor()
    assert floor.data.ncon == 1 and floor.data.time == pytest.approx(50 * exp.timestep)
    joint = Floor(build(load_scenario(DEFAULT_SCENARIO)), 10)
    assert joint.model.npair == 0 and not joint.push.any()


def test_bench_without_a_checkout_says_which_scenario_is_missing(tmp_path, monkeypatch, capsys):
    from dawr_mj.runners import cli

    monkeypatch.setattr(common, "DEFAULT_SCENARIO", tmp_path / "scenarios" / "bench_panda.yaml")
    assert cli.main(["bench", "--quick"]) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "source checkout" in err and str(tmp_path / "scenarios" / "bench_panda.yaml") in err


def test_scaling_arms_differ_only_in_joint_count():
    for dof in (1, 2, 6):
        exp = panda_with(dof, DEFAULT_SCENARIO)
        assert exp.model.nv == dof
        assert exp.model.joint_names == [f"panda_joint{j + 1}" for j in range(dof)]
