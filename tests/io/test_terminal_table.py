"""The terminal's metrics table: units in the headers, `in band` for a time of 0, exact text."""

import numpy as np

from dawr_mj.io.terminal_table import IN_BAND_NOTE, metrics_table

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
        "||y - y_twin|| [unit s^0.5]  at limit [s]",
        "-----------  ------  ----  ----------------  -------------------------  -------------------  "
        "------------  ----------  ----------  ---------  -----------------------  "
        "---------------------------  ------------",
        "none         f_e     N                 0.25                        0.5                0.125  "
        "       0.375         1.5        0.75       0.25                   0.0625  "
        "                        0.5             0",
        "             rx      rad               0.25                        0.5                0.125  "
        "       0.375         1.5        0.75       0.25                   0.0625  "
        "                        0.5             0",
        "-----------  ------  ----  ----------------  -------------------------  -------------------  "
        "------------  ----------  ----------  ---------  -----------------------  "
        "---------------------------  ------------",
        "daw          f_e     N                 0.25                        0.5                0.125  "
        "       0.375     in band        0.75       0.25                   0.0625  "
        "                        0.5             0",
        "             rx      rad               0.25                        0.5                0.125  "
        "       0.375           2        0.75       0.25                   0.0625  "
        "                        0.5           0.5",
        NOTE,
    ]
