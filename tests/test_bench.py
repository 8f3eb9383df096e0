"""`dawr-mj bench` reports the contract's keys (the numbers themselves are not judged here)."""

import json

from dawr_mj.bench import DEFAULT_SCENARIO, _panda_with
from tests.conftest import run_cli


def test_bench_json_has_the_contract_keys():
    proc = run_cli("bench", "--json", "--quick", "--steps", "50", "--repeats", "1", "--batch", "4")
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout)
    for key in ("floor_us", "single_ratio", "batch_ratio", "machine", "repeats", "steps"):
        assert key in report, key
    assert report["floor_us"] > 0 and report["single_ratio"] > 0 and report["batch_ratio"] > 0
    assert report["robot_dof"] == 7 and report["batch"] == 4
    assert {"mujoco", "pinocchio", "numpy", "cpu"} <= set(report["machine"])


def test_bench_refuses_bad_sizes():
    proc = run_cli("bench", "--steps", "1")
    assert proc.returncode == 2 and "--steps" in proc.stderr


def test_bench_without_a_checkout_says_which_scenario_is_missing(tmp_path, monkeypatch, capsys):
    from dawr_mj import bench, cli

    monkeypatch.setattr(bench, "DEFAULT_SCENARIO", tmp_path / "scenarios" / "bench_panda.yaml")
    assert cli.main(["bench", "--quick"]) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "source checkout" in err and str(tmp_path / "scenarios" / "bench_panda.yaml") in err


def test_scaling_arms_differ_only_in_joint_count():
    for dof in (1, 2, 6):
        exp = _panda_with(dof, DEFAULT_SCENARIO)
        assert exp.model.nv == dof
        assert exp.model.joint_names == [f"panda_joint{j + 1}" for j in range(dof)]
