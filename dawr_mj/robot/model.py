"""The controller's model of the robot: Pinocchio built from the same URDF as the plant.

It supplies the terms of eq. (1) that eqs. (5)-(9) need: `M_R(q)`, `C_R(q, qd) qd`, `G_R(q)`, as
one inverse-dynamics call, and `M_R(q)^-1 tau` (the compensator's input, eq. 18) as one
forward-dynamics call on a gravity-free copy.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numba
import numpy as np
import pinocchio as pin

from dawr_mj.errors import ModelParityError
from dawr_mj.robot.native_stderr import native_call
from dawr_mj.robot.payload import Payload
from dawr_mj.robot.urdf import RobotDescription, load_description


@numba.njit(cache=True)
def _nonzero_rows(a, out):
    """Indices of the rows of a (rows, n) with a nonzero entry; the other rows of out are zeroed
    (M^-1 0 = 0). One pass, where numpy needs three calls."""
    found = np.empty(a.shape[0], dtype=np.int64)
    count = 0
    for r in range(a.shape[0]):
        nonzero = False
        for j in range(a.shape[1]):
            if a[r, j] != 0.0:
                nonzero = True
                break
        if nonzero:
            found[count] = r
            count += 1
        else:
            out[r, :] = 0.0
    return found[:count]


BATCH_SOLVE_ROWS = 4
"""From this many rows on, `inverse_inertia_times_rows` solves them in one batched call."""
ABA_CONVENTION = pin.Convention.WORLD
"""The ABA variant `abaInParallel` runs; every M^-1 tau here uses it, so that a row's numbers do
not depend on how many rows are solved with it (the local variant differs by about 1e-14)."""


class RobotModel:
    """Pinocchio model and data for one robot. Vectors are in the joint order of `joint_names`.

    `urdf`: a path or a `RobotDescription` (whose locked joints are removed with
    `buildReducedModel` at their locked positions). `mass_scale`: factor on every link's mass and
    rotational inertia (a deliberately wrong model). `payload`: a payload the model knows of.
    """

    def __init__(
        self, urdf: Path | RobotDescription, *, mass_scale: float = 1.0, payload: Payload | None = None
    ):
        description = urdf if isinstance(urdf, RobotDescription) else load_description(Path(urdf))
        self.description = description
        parser = f"{description.path}: Pinocchio's URDF parser"
        full = native_call(parser, pin.buildModelFromXML, description.xml)
        if description.locked:
            q_lock = pin.neutral(full)
            for name, value in description.locked.items():
                q_lock[full.idx_qs[full.getJointId(name)]] = value
            full = pin.buildReducedModel(full, [full.getJointId(n) for n in description.locked], q_lock)
        self.model = full
        if self.model.nq != self.model.nv:
            raise ValueError(
                f"{description.path}: only revolute and prismatic joints are supported (nq == nv)"
            )
        if mass_scale != 1.0:
            for i in range(1, self.model.njoints):
                inertia = self.model.inertias[i]
                self.model.inertias[i] = pin.Inertia(
                    inertia.mass * mass_scale, inertia.lever, inertia.inertia * mass_scale
                )
        if payload is not None:
            frame = self.model.frames[self.model.getFrameId(payload.body, pin.BODY)]
            sphere = pin.Inertia(payload.mass, np.zeros(3), np.eye(3) * payload.rotational_inertia)
            at = frame.placement * pin.SE3(np.eye(3), np.asarray(payload.point))
            self.model.inertias[frame.parentJoint] += at.act(sphere)
        self.data = self.model.createData()
        self.free_model = self.model.copy()
        self.free_model.gravity.linear[:] = 0.0  # M^-1 tau, with nothing else acting
        self.free_data = self.free_model.createData()
        self.nv = self.model.nv
        self.joint_names = [self.model.names[i] for i in range(1, self.model.njoints)]
        kinds = [self.model.joints[i].shortname() for i in range(1, self.model.njoints)]
        self.joint_units = ["m" if kind.startswith(("JointModelP", "JointModelPrismatic")) else "rad"
                            for kind in kinds]
        """Per joint, "m" for a prismatic joint and "rad" for a revolute one (Pinocchio's joint kind)."""
        self._zero = np.zeros(self.nv)
        self._pools: dict[str, pin.ModelPool] = {}
        self._zero_rows: dict[tuple[int, int], np.ndarray] = {}

    def _pool(self, which: str) -> pin.ModelPool:
        """A one-thread `ModelPool` of `model` or `free_model`, made on first use: the batch calls
        below run every column on it (Pinocchio's parallel algorithms, with one thread)."""
        if which not in self._pools:
            self._pools[which] = pin.ModelPool(self.model if which == "model" else self.free_model, 1)
        return self._pools[which]

    def inverse_dynamics_rows(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, out: np.ndarray) -> None:
        """M(q) qdd + C(q, qd) qd + G(q) for every row, into out: all (rows, nv), C-ordered.

        One `rneaInParallel` call (the rows are the columns of the transposed arrays); the same
        arithmetic as `inverse_dynamics` row by row.
        """
        pin.rneaInParallel(1, self._pool("model"), q.T, qd.T, qdd.T, out.T)

    def inverse_inertia_times_rows(self, q: np.ndarray, tau: np.ndarray, out: np.ndarray) -> None:
        """M(q)^-1 tau for every row, into out: all (rows, nv), C-ordered.

        Rows whose tau is zero get exactly zero (M^-1 0 = 0) without a solve. From
        `BATCH_SOLVE_ROWS` rows with a nonzero tau on, or when every row's is nonzero, one
        `abaInParallel` call solves them all, which costs less than a Python loop of `aba`; fewer
        are solved one by one. Both use
        Pinocchio's world-frame ABA (`ABA_CONVENTION`), so a row's numbers are the same to the bit
        whichever way it is solved and whatever other rows share its batch.
        """
        nonzero = _nonzero_rows(tau, out)
        # every row nonzero (a single run's one saturated row, often): one call with no Python
        # loop, which costs less even for one row (its arrays go in without conversions)
        if nonzero.size >= BATCH_SOLVE_ROWS or nonzero.size == len(tau) > 0:
            pin.abaInParallel(1, self._pool("free"), q.T, self._rest(q.shape).T, tau.T, out.T)
            return
        for r in nonzero:
            out[r] = pin.aba(self.free_model, self.free_data, q[r], self._zero, tau[r], ABA_CONVENTION)

    def _rest(self, shape: tuple[int, int]) -> np.ndarray:
        """Zero velocities of `shape` (rows, nv), made once per shape (M^-1 tau's qd = 0)."""
        if shape not in self._zero_rows:
            self._zero_rows[shape] = np.zeros(shape)
        return self._zero_rows[shape]

    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """M(q) qdd + C(q, qd) qd + G(q): (nv,) [N or N m]."""
        return pin.rnea(self.model, self.data, q, qd, qdd).copy()

    def inverse_inertia_times(self, q: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """M(q)^-1 tau: (nv,). Forward dynamics with zero velocity and no gravity."""
        return pin.aba(self.free_model, self.free_data, q, self._zero, tau, ABA_CONVENTION).copy()

    def inertia(self, q: np.ndarray) -> np.ndarray:
        """M(q): (nv, nv), symmetric."""
        M = pin.crba(self.model, self.data, q)
        return np.triu(M) + np.triu(M, 1).T

    def coriolis_times_qd(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """C(q, qd) qd: (nv,)."""
        return pin.nonLinearEffects(self.model, self.data, q, qd) - self.gravity(q)

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """G(q): (nv,)."""
        return pin.computeGeneralizedGravity(self.model, self.data, q).copy()


class RowModels:
    """The controller's model of every row of a batch whose rows' models differ (points of a sweep
    over the model's masses, or over a payload it knows of): the rows of each distinct model are
    solved together with that model's batched calls, so each row gets the numbers its model alone
    would give it. The same `*_rows` methods as `RobotModel`.

    models: the distinct models (same robot, same joints); row_model: (rows,) each row's index
    into `models`. The arrays a method is given may cover the first rows only (the loop solves
    M^-1 for the saturated rows, which come first).
    """

    def __init__(self, models: list[RobotModel], row_model: np.ndarray):
        first = models[0]
        self.models = list(models)
        self.nv, self.joint_names, self.joint_units = first.nv, first.joint_names, first.joint_units
        self.row_model = np.asarray(row_model)
        self._groups: dict[int, list[tuple[RobotModel, np.ndarray]]] = {}

    def groups(self, rows: int) -> list[tuple[RobotModel, np.ndarray]]:
        """(model, its rows) among the first `rows` rows, each model that has any."""
        if rows not in self._groups:
            head = self.row_model[:rows]
            pairs = [(model, np.flatnonzero(head == i)) for i, model in enumerate(self.models)]
            self._groups[rows] = [(model, idx) for model, idx in pairs if idx.size]
        return self._groups[rows]

    def inverse_dynamics_rows(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, out: np.ndarray) -> None:
        """`RobotModel.inverse_dynamics_rows`, each row with its own model."""
        for model, rows in self.groups(len(q)):
            part = np.empty((rows.size, self.nv))
            model.inverse_dynamics_rows(q[rows], qd[rows], qdd[rows], part)
            out[rows] = part

    def inverse_inertia_times_rows(self, q: np.ndarray, tau: np.ndarray, out: np.ndarray) -> None:
        """`RobotModel.inverse_inertia_times_rows`, each row with its own model."""
        for model, rows in self.groups(len(q)):
            part = np.empty((rows.size, self.nv))
            model.inverse_inertia_times_rows(q[rows], tau[rows], part)
            out[rows] = part


def inertial_signature(model: RobotModel) -> bytes:
    """Every link's mass, centre of mass and rotational inertia, and gravity, as bytes: two models of
    one robot with equal signatures give the same dynamics (batches solve such rows together)."""
    parts = [model.model.gravity.linear]
    for inertia in model.model.inertias:
        parts += [np.array([inertia.mass]), inertia.lever, inertia.inertia]
    return b"".join(np.ascontiguousarray(part, dtype=float).tobytes() for part in parts)


@dataclass(frozen=True)
class ParityReport:
    """Largest absolute differences between Pinocchio and MuJoCo over the sampled states."""

    inertia: float
    coriolis: float
    gravity: float
    samples: int

    @property
    def worst(self) -> float:
        """The largest difference; NaN if any is NaN (Python's max would hide one placed after a number)."""
        return float(np.max([self.inertia, self.coriolis, self.gravity]))


def parity(model: RobotModel, mj_model: mujoco.MjModel, *, samples: int = 8, seed: int = 0) -> ParityReport:
    """Compare M, C qd and G of Pinocchio and MuJoCo at random states (same joint order)."""
    rng = np.random.default_rng(seed)
    data = mujoco.MjData(mj_model)
    full = np.zeros((mj_model.nv, mj_model.nv))
    worst = np.zeros(3)
    for _ in range(samples):
        q = rng.uniform(-1.0, 1.0, model.nv)
        qd = rng.uniform(-1.0, 1.0, model.nv)
        data.qpos[:], data.qvel[:] = q, 0.0
        mujoco.mj_forward(mj_model, data)
        gravity_mj = data.qfrc_bias.copy()
        mujoco.mj_fullM(mj_model, data, full)
        data.qvel[:] = qd
        mujoco.mj_forward(mj_model, data)
        coriolis_mj = data.qfrc_bias - gravity_mj
        diffs = (
            np.abs(model.inertia(q) - full).max(),
            np.abs(model.coriolis_times_qd(q, qd) - coriolis_mj).max(),
            np.abs(model.gravity(q) - gravity_mj).max(),
        )
        worst = np.maximum(worst, diffs)
    return ParityReport(*map(float, worst), samples=samples)


def require_parity(report: ParityReport, tolerance: float, *, what: str, hint: str | None = None) -> None:
    """Refuse a plant/model pair that differ beyond `tolerance`; `hint` replaces the advice that
    ends the message (where the difference is known to come from)."""
    if not report.worst <= tolerance:  # a NaN difference (a model gone non-finite) is no agreement
        advice = hint or "check the URDF's inertias, or declare a perturbed model"
        raise ModelParityError(
            f"{what}: Pinocchio and MuJoCo disagree: max |dM| = {report.inertia:.3g}, "
            f"max |d(C qd)| = {report.coriolis:.3g}, max |dG| = {report.gravity:.3g} "
            f"(tolerance {tolerance:g}); {advice}"
        )
