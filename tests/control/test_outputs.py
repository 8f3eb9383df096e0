"""The wall-force output's batch forms (what the loop calls) against its one-row forms (what the
oracle loop calls): the same numbers bit for bit, signed zeros included."""

import numpy as np

from dawr_mj.builders.experiment import build
from dawr_mj.control.outputs import WallForce
from dawr_mj.spec.loading import validate_scenario
from tests.conftest import paper_document


def _same(a, b) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def test_the_wall_force_batch_forms_equal_the_one_row_forms_bit_for_bit():
    exp = build(validate_scenario(paper_document("paper_force"), file="test.yaml"))
    out = exp.output
    assert isinstance(out, WallForce)
    rng = np.random.default_rng(7)
    rows = 5
    q, qd = rng.normal(size=(rows, 1)) * 0.01, rng.normal(size=(rows, 1))
    qd[1] = -0.0  # signed zeros stay signed
    f, a_y, qdd = rng.uniform(0.0, 80.0, rows), rng.normal(size=(rows, 1)) * 1e3, rng.normal(size=(rows, 1))
    f[2], a_y[3], qdd[4] = -0.0, -0.0, -0.0
    y, dy = out.measure_rows(q, qd, f)
    qdd_cmd = out.command_accel_rows(q, qd, a_y)
    ff = out.feedforward_rows(q, y)
    ex = out.output_accel_rows(q[:3], qdd[:3])
    assert y.shape == dy.shape == qdd_cmd.shape == ff.shape == (rows, 1) and ex.shape == (3, 1)
    for r in range(rows):
        y_r, dy_r = out.measure(q[r], qd[r], float(f[r]))
        assert _same(y[r], y_r) and _same(dy[r], dy_r), r
        assert _same(qdd_cmd[r], out.command_accel(q[r], qd[r], a_y[r])), r
        assert _same(ff[r], out.feedforward(q[r], y_r)), r
        if r < 3:
            assert _same(ex[r], out.output_accel(q[r], qdd[r])), r
    f[0] = 1.0  # y is the loop's own copy, not a view of the readings it was given
    assert y[0, 0] != 1.0
