"""The copies between the loop's row arrays and each row's `MjData`, compiled: one call puts every
stepped row's ctrl and qfrc_applied in, one takes every row's actuator_force, qpos, qvel (and the
wall sensor's reading) out.

A row's arrays live in its own `MjData`, at addresses fixed for the object's lifetime, so they
are named once by address (`DataAddresses`); per step that costs two compiled calls, where numpy
needs five small copies per row (some 0.5 us each at the loop's few joints). The copies move the
same doubles, so the numbers are MuJoCo's to the bit.
"""

from __future__ import annotations

import mujoco
import numba
import numpy as np
from numba import types
from numba.extending import intrinsic


@intrinsic
def _doubles_at(typingctx, address):
    """The doubles at an address (an integer), as a pointer `numba.carray` views."""
    signature = types.CPointer(types.float64)(types.intp)

    def codegen(context, builder, sig, args):
        return builder.inttoptr(args[0], context.get_value_type(sig.return_type))

    return signature, codegen


# the columns of `DataAddresses.inputs` and `.outputs`
CTRL, QFRC_APPLIED = 0, 1
ACTUATOR_FORCE, QPOS, QVEL, SENSORDATA = 0, 1, 2, 3


class DataAddresses:
    """Per row, the addresses of the `MjData` arrays a step writes (`inputs`: ctrl, qfrc_applied)
    and reads (`outputs`: actuator_force, qpos, qvel, sensordata), (rows, 2) and (rows, 4).
    The `MjData`s must outlive this object (the `Plant` holds both)."""

    def __init__(self, datas: list[mujoco.MjData]):
        def addresses(*arrays: np.ndarray) -> list[int]:
            return [array.ctypes.data for array in arrays]

        self.inputs = np.array([addresses(d.ctrl, d.qfrc_applied) for d in datas], dtype=np.intp)
        self.outputs = np.array(
            [addresses(d.actuator_force, d.qpos, d.qvel, d.sensordata) for d in datas], dtype=np.intp
        )


@numba.njit(cache=True)
def put_inputs(rows, ctrl, applied, inputs):
    """ctrl[r] (rows, nu) and applied[r] (rows, nv) into row r's MjData, each r in `rows`."""
    nu, nv = ctrl.shape[1], applied.shape[1]
    for r in rows:
        data_ctrl = numba.carray(_doubles_at(inputs[r, CTRL]), nu)
        data_qfrc = numba.carray(_doubles_at(inputs[r, QFRC_APPLIED]), nv)
        for i in range(nu):
            data_ctrl[i] = ctrl[r, i]
        for j in range(nv):
            data_qfrc[j] = applied[r, j]


@numba.njit(cache=True)
def take_outputs(rows, outputs, force_out, q_out, qd_out, sensor, sensor_out):
    """Row r's actuator_force, qpos, qvel into force_out[r], q_out[r], qd_out[r] (rows, nu or
    nv), each r in `rows`; with `sensor` >= 0, its sensordata[sensor] into sensor_out[r] too."""
    nu, nv = force_out.shape[1], q_out.shape[1]
    for r in rows:
        force = numba.carray(_doubles_at(outputs[r, ACTUATOR_FORCE]), nu)
        qpos = numba.carray(_doubles_at(outputs[r, QPOS]), nv)
        qvel = numba.carray(_doubles_at(outputs[r, QVEL]), nv)
        for i in range(nu):
            force_out[r, i] = force[i]
        for j in range(nv):
            q_out[r, j] = qpos[j]
            qd_out[r, j] = qvel[j]
        if sensor >= 0:
            sensor_out[r] = numba.carray(_doubles_at(outputs[r, SENSORDATA]), sensor + 1)[sensor]
