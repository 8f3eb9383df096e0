"""`dawr-mj metrics`: a real subprocess lists every metric, the headline's columns and the flags,
each from the data that defines it, within 100 columns."""

from dawr_mj.analysis.headline import HEADLINE_COLUMNS
from dawr_mj.analysis.metrics import DEFINITIONS
from dawr_mj.analysis.runaway import DEFINITION as RUNAWAY
from dawr_mj.conventions import METRICS
from tests.conftest import run_cli


def _flat(text: str) -> str:
    return " ".join(text.split())


def test_metrics_lists_every_metric_with_its_unit_and_its_definition():
    proc = run_cli("metrics")
    assert proc.returncode == 0 and proc.stderr == ""
    lines = proc.stdout.splitlines()
    assert max(map(len, lines)) <= 100
    heads = [line.split(" [")[0] for line in lines if not line.startswith(" ")]
    names = [head for head in heads if head in METRICS]
    assert names == list(METRICS)  # each once, in metrics.json's order
    assert "J [y^2 s^3]" in lines and "saturated_fraction" in lines and "peak_torque_rate [f/s]" in lines
    flat = _flat(proc.stdout)
    for definition in DEFINITIONS.values():
        assert _flat(definition.text) in flat
    for column in HEADLINE_COLUMNS:  # the table's columns, the same labels the table shows
        assert f"  {column.label} [" in proc.stdout and _flat(column.text) in flat
    assert _flat(RUNAWAY) in flat

