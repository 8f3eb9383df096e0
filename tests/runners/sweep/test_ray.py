"""Sweeps on Ray: a real local Ray (2 CPUs, no dashboard), started and stopped here."""

import json
import os
import subprocess
import sys

import pytest

from dawr_mj.runners.sweep.runner import run_sweep
from dawr_mj.runners.sweep.spec import load_sweep
from tests.conftest import ROOT, run_cli
from tests.runners.sweep.test_runner import write_spec

os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")  # before Ray's import: loopback only


def _ray():
    """Ray, imported by the first test that needs it (not at collection: it takes most of a second)."""
    import ray

    return ray


@pytest.fixture(scope="module")
def local_ray():
    # Ray 2.60 swaps a loopback node address for the machine's own unless told (at import) that
    # this is no cluster: then every Ray process listens on 127.0.0.1 only
    context = _ray().init(num_cpus=2, include_dashboard=False, logging_level="WARNING")
    assert context.address_info["node_ip_address"] == "127.0.0.1"
    yield context
    _ray().shutdown()


@pytest.fixture(scope="module")
def spec_and_local_table(tmp_path_factory):
    """4 points, one of them invalid (kd 10 breaks Assumption 2), on the local executor."""
    folder = tmp_path_factory.mktemp("ray")
    spec = load_sweep(write_spec(folder, {"grid": {"controller.gains.kd": [500.0, 10.0, 400.0, 300.0]},
                                          "compensators": ["none", "daw"]}))
    local = run_sweep(spec, out=folder / "local", workers=2, progress=False)
    return spec, (local.out / "results.parquet").read_bytes(), folder


@pytest.mark.slow
def test_ray_and_local_executors_give_the_same_table(local_ray, spec_and_local_table):
    spec, local_bytes, folder = spec_and_local_table
    report = run_sweep(spec, out=folder / "ray", executor="ray", workers=2, progress=False)
    assert report.ran == 4 and report.statuses == {"ok": 9, "error": 3}
    assert (report.out / "results.parquet").read_bytes() == local_bytes
    assert _ray().is_initialized()  # a Ray the sweep did not start is left running


@pytest.mark.slow
def test_batched_chunks_give_the_same_table_on_ray_locally_and_point_by_point(local_ray, tmp_path):
    """24 points that batch (friction x the push's value): 2 workers take chunks of 6, each one
    simulation of 6 points as rows, on Ray as on local processes; `--batch 1` runs every point on
    its own. The three tables have the same bytes."""
    spec = load_sweep(write_spec(tmp_path, {
        "grid": {"plant.friction.coulomb": {"start": 10.0, "stop": 40.0, "num": 12},
                 "disturbances.0.value": [80.0, 98.0]},
        "compensators": ["none", "daw"]}))
    on_ray = run_sweep(spec, out=tmp_path / "ray", executor="ray", workers=2, progress=False)
    local = run_sweep(spec, out=tmp_path / "local", workers=2, progress=False)
    alone = run_sweep(spec, out=tmp_path / "alone", workers=2, progress=False, batch=1)
    assert on_ray.statuses == {"ok": 24 * 3}
    table = (local.out / "results.parquet").read_bytes()
    assert (on_ray.out / "results.parquet").read_bytes() == table
    assert (alone.out / "results.parquet").read_bytes() == table
    timing = json.loads((on_ray.out / "timing.json").read_text())
    assert timing["peak_rss_bytes"]["worker"] > 50e6 and timing["peak_rss_bytes"]["driver"] > 50e6


@pytest.mark.slow
def test_cli_joins_a_running_cluster_by_address(local_ray, spec_and_local_table):
    spec, local_bytes, folder = spec_and_local_table
    address = local_ray.address_info["gcs_address"]
    proc = run_cli("sweep", spec.source, "--executor", "ray", "--address", address,
                   "--out", str(folder / "cli"), "--workers", "2")
    assert proc.returncode == 0, proc.stderr
    assert (folder / "cli" / "results.parquet").read_bytes() == local_bytes
    assert _ray().is_initialized() and _ray().cluster_resources().get("CPU") == 2  # the CLI only disconnected


def test_without_ray_the_ray_executor_is_bad_input_naming_the_extra(tmp_path):
    spec = write_spec(tmp_path, {"grid": {"controller.gains.kd": [500.0]}})
    # None in sys.modules makes `import ray` raise ImportError, exactly as when it is not installed
    argv = ["sweep", str(spec), "--executor", "ray", "--out", str(tmp_path / "out")]
    code = (f"import sys; sys.modules['ray'] = None; from dawr_mj.runners.cli import main; "
            f"sys.exit(main({argv!r}))")
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                          timeout=300, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 2, proc.stderr
    assert "pip install 'dawr_mj[ray]'" in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_an_address_nothing_listens_on_is_bad_input_at_once(tmp_path):
    spec = write_spec(tmp_path, {"grid": {"controller.gains.kd": [500.0]}})
    proc = run_cli("sweep", str(spec), "--executor", "ray", "--address", "127.0.0.1:1",
                   "--out", str(tmp_path / "o"), timeout=60)
    assert proc.returncode == 2 and "no Ray cluster answers at 127.0.0.1:1" in proc.stderr
    assert "Traceback" not in proc.stderr and not (tmp_path / "o").exists()
    proc = run_cli("sweep", str(spec), "--address", "127.0.0.1:1", "--out", str(tmp_path / "o"), timeout=60)
    assert proc.returncode == 2 and "--address is for --executor ray" in proc.stderr
