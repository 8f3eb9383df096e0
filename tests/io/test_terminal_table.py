"""The terminal's tables: the headline (the default, within 100 columns) and the wide table
(`--wide`: units in the headers, `in band` for a time of 0), exact text."""

import numpy as np
import pytest

from dawr_mj.analysis.headline import headline
from dawr_mj.io.terminal_table import (
    BEST_NOTE,
    DEFINITIONS_NOTE,
    IN_BAND_NOTE,
    RAN_AWAY_NOTE,
    WIDTH,
    headline_table,
    metrics_table,
)
from dawr_mj.runners.run import run_scenario
from tests.conftest import shipped_outcome
from tests.runaway_case import runaway_outcome

NOTE = ("in band: a time of 0, within the settling band from t_r to the end (settle: |e|; unwind: "
        "|x_c - the twin's x_c|)")


def _metrics(outputs: int = 1, **values) -> dict[str, np.ndarray]:
    """Every metric the table reads, the same (powers of two: exact) for each output."""
    row = dict(overshoot=0.25, peak_error_after_release=0.5, peak_abs_xc=0.125, iae=0.375, settling_time=1.5,
               unwinding_time=0.75, saturated_fraction=0.25, J=0.0625, tracking_deviation=0.5,
               time_at_joint_limit=0.0)
    row.update(values)
    return {key: np.broadcast_to(np.asarray(value, dtype=float), (outputs,)) for key, value in row.items()}


def test_one_unit_goes_into_the_headers_and_a_zero_time_reads_in_band():
    table = metrics_table({"none": _metrics(), "daw": _metrics(unwinding_time=0.0, J=0.0)}, ["slider"], ["m"])
    assert table.splitlines() == [
        "compensator  overshoot [m]  peak |e| after t_r [m]  peak |x_c| [m s]  IAE [m s]  settle [s]  "
        "unwind [s]  sat. frac  J (eq. 12) [m^2 s^3]  ||y - y_twin|| [m s^0.5]",
        "-----------  -------------  ----------------------  ----------------  ---------  ----------  "
        "----------  ---------  --------------------  ------------------------",
        "none                  0.25                     0.5             0.125      0.375         1.5  "
        "      0.75       0.25                0.0625                       0.5",
        "daw                   0.25                     0.5             0.125      0.375         1.5  "
        "   in band       0.25                     0                       0.5",
        NOTE,
    ]
    assert IN_BAND_NOTE == NOTE


def test_no_note_without_a_zero_time_and_never_for_a_run_that_does_not_settle():
    table = metrics_table({"none": _metrics(settling_time=float("nan"))}, ["f_e"], ["N"]).splitlines()
    assert table[0].startswith("compensator  overshoot [N]  peak |e| after t_r [N]  peak |x_c| [N s]")
    assert table[0].endswith("J (eq. 12) [N^2 s^3]  ||y - y_twin|| [N s^0.5]")
    assert len(table) == 3 and table[2].split()[5] == "never"


def test_outputs_in_different_units_get_a_unit_column_and_the_headers_say_unit():
    daw = _metrics(2, settling_time=[0.0, 2.0], time_at_joint_limit=[0.0, 0.5])
    table = metrics_table({"none": _metrics(2), "daw": daw}, ["f_e", "rx"], ["N", "rad"])
    assert table.splitlines() == [
        "compensator  output  unit  overshoot [unit]  peak |e| after t_r [unit]  peak |x_c| [unit s]  "
        "IAE [unit s]  settle [s]  unwind [s]  sat. frac  J (eq. 12) [unit^2 s^3]  "
        "||y - y_twin|| [unit s^0.5]  outside range [s]",
        "-----------  ------  ----  ----------------  -------------------------  -------------------  "
        "------------  ----------  ----------  ---------  -----------------------  "
        "---------------------------  -----------------",
        "none         f_e     N                 0.25                        0.5                0.125  "
        "       0.375         1.5        0.75       0.25                   0.0625  "
        "                        0.5                  0",
        "             rx      rad               0.25                        0.5                0.125  "
        "       0.375         1.5        0.75       0.25                   0.0625  "
        "                        0.5                  0",
        "-----------  ------  ----  ----------------  -------------------------  -------------------  "
        "------------  ----------  ----------  ---------  -----------------------  "
        "---------------------------  -----------------",
        "daw          f_e     N                 0.25                        0.5                0.125  "
        "       0.375     in band        0.75       0.25                   0.0625  "
        "                        0.5                  0",
        "             rx      rad               0.25                        0.5                0.125  "
        "       0.375           2        0.75       0.25                   0.0625  "
        "                        0.5                0.5",
        NOTE,
    ]


# ---- the headline: the default table of `run` and `compare`


def _law_lines(lines: list[str], outcome) -> dict[str, str]:
    """{label: its line} of the lines that start with a row's label."""
    return {line.split()[0]: line for line in lines if line.split() and line.split()[0] in outcome.metrics}

HEADLINE_CASES = ("paper_position", "panda_push", "panda_push_stops", "panda_force_wall", "panda_step",
                  "ur5_payload", "panda_wall")
"""Shipped scenarios of every output kind (a slider, a 7-joint arm, a force and a task-space pose,
a UR5), which other tests run too (`shipped_outcome` runs each once per process)."""


def test_the_panda_push_headline_reads_one_line_per_law_with_the_best_marked():
    lines = headline_table(shipped_outcome("panda_push")).splitlines()
    assert lines[:9] == [
        "7 joints [rad]",
        "                  peak |e|  worst                   J                               time",
        "law          after release  joint            (eq. 12)  ||y - y_twin||  settle  saturated  status",
        "                     [rad]                [rad^2 s^3]     [rad s^0.5]     [s]        [s]",
        "-----------  -------------  ------------  -----------  --------------  ------  ---------  --------",
        "none                1.943   panda_joint6      0.2422          0.8422   0.757      3.058   ran away",
        "daw                0.1711*  panda_joint6   4.291e-04*         0.2771*  0.405*     2.978*  ok",
        "-----------  -------------  ------------  -----------  --------------  ------  ---------  --------",
        "unsaturated        0.1152   panda_joint6           0               0   0.462          0   ok",
    ]
    # the saturating joints' block: joints 4 and 6, side by side
    at = lines.index("saturating joints (they reach their effort limit in some row), per law:")
    assert lines[at + 1].split() == ["panda_joint4", "panda_joint6"]
    assert lines[at + 6].split() == ["none", "0.3118", "0.614", "0.118", "1.943", "0.757", "3.058"]
    assert "ran away: none: panda_joint6 left its range by 0.191 rad" in lines
    assert lines[-1] == DEFINITIONS_NOTE
    assert DEFINITIONS_NOTE == "definitions: dawr-mj metrics; every metric of every output: --wide"
    assert "outside range" not in "\n".join(lines) and "at limit" not in "\n".join(lines)


@pytest.mark.slow
def test_every_kind_of_output_fits_100_columns_and_ends_with_the_definitions():
    outcomes = [shipped_outcome(name) for name in HEADLINE_CASES] + [runaway_outcome()]
    for outcome in outcomes:
        lines = headline_table(outcome).splitlines()
        name = outcome.experiment.scenario.name
        assert max(map(len, lines)) <= WIDTH, (name, max(lines, key=len))
        assert lines[-1] == DEFINITIONS_NOTE and any(line.startswith(BEST_NOTE[:30]) for line in lines), name
        block = headline(outcome).blocks[0]
        law_lines = [line for line in lines if line.split() and line.split()[0] in outcome.metrics]
        assert len(law_lines) >= len(block.rows), name
    # the force-controlled wall: a force block and two task-space blocks (m, rad), no per-joint block
    text = headline_table(shipped_outcome("panda_force_wall")).splitlines()
    assert [line for line in text if line.endswith("]") and not line.startswith(" ")][:3] == [
        "f_e [N]", "t1, t2 [m]", "rx, ry, rz [rad]"]


def test_a_runaway_is_its_status_and_its_flags_in_words():
    outcome = runaway_outcome()
    lines = headline_table(outcome).splitlines()
    rows = _law_lines(lines[:9], outcome)
    assert rows["none"].endswith("ran away") and rows["daw"].endswith("ran away")
    assert rows["unsaturated"].endswith("ok")
    assert "118.4*" in rows["none"]  # the two-sided peak error: never 0
    flags = " ".join(line.strip() for line in lines if line.startswith(("ran away: daw", "  ")))
    assert "elbow_joint travelled 19 turns, left its range by 116 rad" in flags
    assert RAN_AWAY_NOTE.split(" past")[0] in " ".join(lines)


def test_diverged_rows_are_no_competitors_and_their_twin_metrics_read_undefined():
    from tests.sim.test_faults import _unstable_arm

    outcome = run_scenario(_unstable_arm())  # 0.3 s: DAW and the twin diverge, none does not
    lines = headline_table(outcome).splitlines()
    rows = _law_lines(lines[:9], outcome)
    assert rows["daw"].endswith("diverged")
    assert rows["unsaturated"].endswith("diverged, ran away")  # its torque blew up: so did its joints
    assert rows["none"].split()[-1] == "ok" and "undefined" in rows["none"]  # against a diverged twin
    assert "*" not in rows["daw"] and "*" not in rows["none"]  # one law left that ran to the end
    assert any(line.startswith("(diverged): the run stopped early") or line.startswith("diverged: the run")
               for line in lines)
