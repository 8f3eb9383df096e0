"""The headline model: per output kind one row per law, the best marked by the module's rules."""

import dataclasses
import math

import numpy as np

from dawr_mj.analysis.headline import HEADLINE_COLUMNS, headline
from dawr_mj.analysis.metrics import clamped_steps
from tests.conftest import shipped_outcome
from tests.runaway_case import runaway_outcome


def _rows(block):
    return {row.label: row for row in block.rows}


def test_panda_push_headline_reads_the_metrics_worst_joint_sum_and_norm():
    outcome = shipped_outcome("panda_push")
    model = headline(outcome)
    (block,) = model.blocks  # seven joints, all in rad: one kind
    assert block.unit == "rad" and len(block.outputs) == 7
    assert [c.key for c in block.columns] == [c.key for c in HEADLINE_COLUMNS]
    rows = _rows(block)
    assert list(rows) == ["none", "daw", "unsaturated"] and rows["unsaturated"].twin
    none, m = rows["none"].cells, outcome.metrics["none"]
    assert none["peak_error"].value == m["peak_error_after_release"].max()
    assert none["peak_error"].output == "panda_joint6"
    assert none["J"].value == m["J"].sum()
    assert none["deviation"].value == np.sqrt(np.sum(m["tracking_deviation"] ** 2))
    assert none["settling"].value == np.nanmax(m["settling_time"])
    steps = clamped_steps(outcome.trace("none"), outcome.judging.effort_limit).sum(axis=0)
    assert none["saturated"].value == steps.max() * 1e-3 and none["saturated"].output == "panda_joint6"
    # DAW is best in every column (it saturates 80 ms less, too); the twin never competes
    assert [block.best(c.key) for c in block.columns] == [["daw"], ["daw"], ["daw"], ["daw"], ["daw"]]
    assert not any(cell.best for cell in rows["unsaturated"].cells.values())
    # joints 4 and 6 reach their effort limit; each gets a block of its own
    assert model.saturating == ("panda_joint4", "panda_joint6")
    assert [b.joint for b in model.joint_blocks] == ["panda_joint4", "panda_joint6"]
    assert _rows(model.joint_blocks[1])["none"].cells["peak_error"].value == m["peak_error_after_release"][5]
    # joint 6 ran past where its stop would be: flagged, though the run is ok
    assert rows["none"].status.state == "ok"
    assert [r.joint for r in rows["none"].status.runaways] == ["panda_joint6"]


def test_ties_and_never_follow_the_rules():
    outcome = shipped_outcome("panda_push")
    metrics = {label: dict(values) for label, values in outcome.metrics.items()}
    metrics["daw"]["J"] = metrics["none"]["J"]  # every competitor ties: nothing distinguishes them
    metrics["daw"]["settling_time"] = np.full(7, math.nan)  # never: loses to any time
    cells = _rows(headline(dataclasses.replace(outcome, metrics=metrics)).blocks[0])
    assert not cells["none"].cells["J"].best and not cells["daw"].cells["J"].best
    assert cells["none"].cells["settling"].best and cells["daw"].cells["settling"].never
    assert cells["daw"].cells["settling"].output == "panda_joint1"  # the first joint that never settles


def test_a_runaway_reads_as_its_two_sided_peak_error_and_its_flags():
    model = headline(runaway_outcome())
    rows = _rows(model.blocks[0])
    for label in ("none", "daw"):
        cell = rows[label].cells["peak_error"]
        assert cell.value > 100 and cell.output == "elbow_joint"
        assert "elbow_joint" in [r.joint for r in rows[label].status.runaways]
    assert rows["unsaturated"].status.runaways == ()
    assert "elbow_joint" in model.saturating
