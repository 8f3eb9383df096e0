"""The plant: MuJoCo built from a URDF with torque-limited actuators and, optionally, a wall.

Two compiled models share one description: the saturated plant, whose actuators clamp `ctrl` to
their `ctrlrange` (sat of eq. 1), and the unsaturated twin, identical but for the clamp. Each
batch row has its own state: an `MjData`, or a row of one `mujoco.batch.Batch` from
`BATCH_STEP_ROWS` rows on; the wall's force is read from a contact sensor. MuJoCo adds nothing
the controller's model does not know of: no armature, no joint damping, no joint limits unless
asked, and no collisions except end effector vs wall.

What MuJoCo's URDF import would otherwise add, and what is done about it:
- `<dynamics damping friction>` become joint `damping` / `frictionloss`: zeroed (a friction law
  may set them on purpose, `MujocoJointFriction`); `armature`, `stiffness`, `gravcomp`: zeroed;
- `<limit lower upper>` become joint ranges that MuJoCo enforces: off unless asked, and never for
  joints that were `continuous`;
- `<mimic>` becomes an equality constraint: `RobotDescription` refuses unlocked mimic joints and
  the equalities of locked ones are deleted;
- `fusestatic` (default on for URDF) merges links held by fixed joints into their parents. The
  merged inertia is the same, but the links' names vanish, and the end effector or a payload may
  be attached to one of them: off. Geometry is dropped before import (`dawr_mj.robot.urdf`), so no
  inertia is ever taken from geoms (`inertiafromgeom` has nothing to use);
- `balanceinertia`: off unless asked (`balance_inertia`), so MuJoCo refuses a link whose principal
  moments break A + B >= C instead of silently giving it other ones than the model's.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import mujoco.batch
import numpy as np

from dawr_mj.plant.data_exchange import DataAddresses, put_inputs, take_outputs
from dawr_mj.robot.native_stderr import native_call
from dawr_mj.robot.payload import Payload
from dawr_mj.robot.urdf import RobotDescription, load_description

INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
}

# Constraint impedance of the wall contact. With d this small MuJoCo's soft contact force is
# (k pen + b pen') / A to within d of the other forces: a pure spring-damper (see `WallContact`).
WALL_IMPEDANCE = 1e-4

WALL_SENSOR = "wall_force"
"""The plant's contact sensor on the end effector and the wall: (normal, tangential, tangential)
force [N] in the contact frame, the normal one first; zero without contact."""

_NO_READING = np.zeros(0)  # `take_outputs`' sensor_out when no sensor is read

BATCH_STEP_ROWS = 16
"""From this many rows on, the plant steps them with `mujoco.batch.Batch` on one thread, which
costs 2-3 us less per row-step than a Python loop of `mj_step` (measured in `dawr-mj bench`)."""


@dataclass(frozen=True)
class WallContact:
    """A plane through `point` with unit `normal` towards the robot, and the robot's contact sphere.

    MuJoCo's contact with `solref = (-k_s, -b_s)` and impedance d gives the normal force
    f = (k_s pen + b_s pen') / A + O(d), where A is the contact's `efc_diagA` (the inverse of its
    effective mass, from the body's `invweight0`). So `k_s = stiffness * A` turns a stiffness in
    N/m into MuJoCo's parameters; likewise the damping. MuJoCo computes A from `body_invweight0`
    (an average over configurations at qpos0), and so does the calibration: the two cancel
    whatever the arm's actual effective mass at the contact, so on an arm too the static force is
    stiffness x penetration (measured on the Panda: within 0.2 %, tests/arm/test_plant.py).
    """

    point: np.ndarray
    normal: np.ndarray
    stiffness: float
    damping: float
    body: str
    sphere_center: np.ndarray
    sphere_radius: float


@dataclass(frozen=True)
class PlantDescription:
    """Everything needed to compile the plant. Shapes: per joint arrays are (nv,)."""

    urdf: Path
    timestep: float
    integrator: str
    effort_limit: np.ndarray
    joint_limits: bool
    wall: WallContact | None
    robot: RobotDescription | None = None
    """The sanitised URDF with its locked joints; default: `urdf` read with nothing locked."""
    joint_damping: np.ndarray | None = None
    """(nv,) MuJoCo joint `damping` [N m s/rad]: a friction law MuJoCo applies itself."""
    joint_frictionloss: np.ndarray | None = None
    """(nv,) MuJoCo joint `frictionloss` [N m]: dry friction as a constraint of MuJoCo's solver."""
    payload: Payload | None = None
    balance_inertia: bool = False
    """MuJoCo's `balanceinertia`: principal moments that break A + B >= C become their mean."""

    def robot_description(self) -> RobotDescription:
        """`robot`, or else `urdf` read with nothing locked."""
        return self.robot or load_description(self.urdf)


class Plant:
    """MuJoCo models (saturated and twin) and the state of every batch row.

    Rows are stepped one `MjData` each, or, from `BATCH_STEP_ROWS` rows on, by one
    `mujoco.batch.Batch` on one thread, which gives the same numbers to the bit. A batch keeps no
    `MjData` per row: `stepping="rows"` asks for them, for the forces that need a row's own
    `MjData` (end-effector pushes, `mj_applyFT`).
    """

    def __init__(
        self,
        description: PlantDescription,
        *,
        saturated_rows: int,
        twin_rows: int,
        compiled: tuple[mujoco.MjModel, mujoco.MjModel] | None = None,
        stepping: str = "auto",
        row_models: list[mujoco.MjModel] | None = None,
    ):
        """`compiled`: the (saturated, twin) models of `description`, if already compiled (an
        `MjModel` is only read while stepping, so runs of one experiment can share them).
        `stepping`: "rows", "batch", or "auto" (a batch from `BATCH_STEP_ROWS` rows on).
        `row_models`: a model per row instead, each compiled from a variant of `description` (a
        plant parameter that differs between rows: masses, friction, limits), with the same
        joints, actuators and wall."""
        self.description = description
        if compiled is None:
            compiled = compile_plant(description, saturated=True), compile_plant(description, saturated=False)
        self.model, self.twin_model = compiled
        self.nv = self.model.nv
        self.joint_names = [self.model.joint(i).name for i in range(self.model.njnt)]
        self.models = [self.model] * saturated_rows + [self.twin_model] * twin_rows
        if row_models is not None:
            if len(row_models) != len(self.models):
                raise ValueError(f"row_models: one model per row ({len(self.models)}), got {len(row_models)}")
            self.models = list(row_models)
        if stepping not in ("auto", "rows", "batch"):
            raise ValueError(f"stepping must be 'auto', 'rows' or 'batch', got {stepping!r}")
        self.batched = stepping == "batch" or (stepping == "auto" and len(self.models) >= BATCH_STEP_ROWS)
        self._sensor = (
            int(self.model.sensor_adr[self.model.sensor(WALL_SENSOR).id]) if description.wall else None
        )
        if self.batched:
            self.datas = None
            self._batch = mujoco.batch.Batch(self.model, len(self.models), 1)
            self._batch.set_models(self.models)
            bind = self._batch.bind
            self._bound = {
                name: bind(name)
                for name in ("ctrl", "qfrc_applied", "qpos", "qvel", "actuator_force", "time", "sensordata")
            }
        else:
            self.datas = [mujoco.MjData(m) for m in self.models]
            # fetching a view from MjData costs more than copying a few numbers: the sensors' are
            # fetched once, and a step's copies go by address
            self._sensordata = [d.sensordata for d in self.datas]
            self._addresses = DataAddresses(self.datas)
            self._stepped: tuple[tuple[int, ...], np.ndarray] = ((), np.zeros(0, dtype=np.intp))

    @property
    def rows(self) -> int:
        return len(self.models)

    def reset(self, q0: np.ndarray) -> None:
        """Every row at rest at its q0, with its forward dynamics computed (contacts, sensors).
        q0: (nv,) one pose for every row, or (rows, nv) a pose per row [rad or m]."""
        q0 = np.asarray(q0, dtype=float)
        if q0.shape not in ((self.nv,), (self.rows, self.nv)):
            raise ValueError(f"q0 must be ({self.nv},) or ({self.rows}, {self.nv}), got shape {q0.shape}")
        if self.batched:
            self._batch.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)
            self._bound["qpos"][:] = q0
            self._batch.forward()
            return
        poses = np.broadcast_to(q0, (self.rows, self.nv))
        for m, d, pose in zip(self.models, self.datas, poses, strict=True):
            mujoco.mj_resetData(m, d)
            d.qpos[:] = pose
            mujoco.mj_forward(m, d)

    def wall_force(self, row: int) -> float:
        """Normal force [N] the wall exerted on the robot during the last step (0 without contact)."""
        if self.batched:
            return float(self._bound["sensordata"][row, self._sensor])
        return float(self._sensordata[row][self._sensor])

    def wall_forces(self, rows, out: np.ndarray) -> None:
        """`wall_force` of each row in `rows` into out[row] (out: (rows,))."""
        if self.batched:
            out[rows] = self._bound["sensordata"][rows, self._sensor]
            return
        adr, sensordata = self._sensor, self._sensordata
        for r in rows:
            out[r] = sensordata[r][adr]

    def warnings(self, row: int) -> dict[str, int]:
        """MuJoCo's warnings raised so far in `row`, by name, with how often each was raised."""
        if not self.batched:
            return warning_counts(self.datas[row])
        counts = self._batch.warning[row, :, 1]
        return {mujoco.mjtWarning(i).name: int(c) for i, c in enumerate(counts) if c}

    def step_rows(
        self,
        rows: list[int],
        ctrl: np.ndarray,
        applied: np.ndarray,
        q_out: np.ndarray,
        qd_out: np.ndarray,
        force_out: np.ndarray,
        k: int,
        h: float,
        wall_out: np.ndarray | None = None,
    ) -> list[tuple[int, str]]:
        """One `mj_step` of each row in `rows`: ctrl (rows, nu) to the actuators, `applied`
        (rows, nv) as `qfrc_applied`; the new qpos, qvel and the applied actuator forces sat(u)
        are copied into q_out, qd_out, force_out [row], and with `wall_out` (rows,) the wall's
        force of the step (`wall_force`) into wall_out[row] (a row that went bad keeps its last
        one). k: the step's index, h: the step [s].

        Returns the rows whose state went bad in this step, with the reason. MuJoCo resets such a
        row's state, which sets its clock back: a clock short of (k + 1) h after the step is the
        sign, except in the very first step, where the reset leaves the clock where it should be
        and the warning counts tell instead.
        """
        late = (k + 0.5) * h
        if self.batched:
            failed = self._step_batch(rows, ctrl, applied, q_out, qd_out, force_out, k, late)
            if wall_out is not None:
                bad = {r for r, _ in failed}
                self.wall_forces([r for r in rows if r not in bad] if bad else rows, wall_out)
            return failed
        ids = self._row_ids(rows)
        addresses = self._addresses
        put_inputs(ids, ctrl, applied, addresses.inputs)
        failed = []
        models, datas = self.models, self.datas
        for r in rows:
            data = datas[r]
            mujoco.mj_step(models[r], data)
            if data.time < late or (k == 0 and warning_counts(data)):
                failed.append((r, "MuJoCo warning: " + ", ".join(warning_counts(data))))
        if wall_out is None or failed:  # a row that went bad keeps its last reading
            take_outputs(ids, addresses.outputs, force_out, q_out, qd_out, -1, _NO_READING)
            if wall_out is not None:
                bad = {r for r, _ in failed}
                self.wall_forces([r for r in rows if r not in bad], wall_out)
        else:
            take_outputs(ids, addresses.outputs, force_out, q_out, qd_out, self._sensor, wall_out)
        return failed

    def _row_ids(self, rows: list[int]) -> np.ndarray:
        """`rows` as an index array for the compiled copies; the loop steps the same rows for
        many steps in a row, so the last one is kept."""
        key = tuple(rows)
        if key != self._stepped[0]:
            self._stepped = key, np.array(key, dtype=np.intp)
        return self._stepped[1]

    def _step_batch(self, rows, ctrl, applied, q_out, qd_out, force_out, k, late):
        bound = self._bound
        every = len(rows) == self.rows
        ids = None if every else rows
        bound["ctrl"][:] = ctrl
        bound["qfrc_applied"][:] = applied
        self._batch.step(ids)
        if every:
            force_out[:] = bound["actuator_force"]
            q_out[:] = bound["qpos"]
            qd_out[:] = bound["qvel"]
        else:
            force_out[rows] = bound["actuator_force"][rows]
            q_out[rows] = bound["qpos"][rows]
            qd_out[rows] = bound["qvel"][rows]
        time = bound["time"]
        bad = [r for r in rows if time[r] < late or (k == 0 and self.warnings(r))]
        return [(r, "MuJoCo warning: " + ", ".join(self.warnings(r))) for r in bad]

    def wall_penetration(self, row: int) -> float:
        """Depth [m] of the contact sphere behind the wall plane (negative: clear of it); rows
        with their own `MjData` only."""
        wall = self.description.wall
        d = self.datas[row]
        body = self.models[row].body(wall.body).id
        center = d.xpos[body] + d.xmat[body].reshape(3, 3) @ wall.sphere_center
        return float(wall.sphere_radius - (center - wall.point) @ wall.normal)


def compile_plant(description: PlantDescription, *, saturated: bool) -> mujoco.MjModel:
    """Compile the plant; `saturated=False` gives the twin, whose actuators do not clamp."""
    robot = description.robot_description()
    spec = native_call(f"{robot.path}: MuJoCo", mujoco.MjSpec.from_string, robot.xml)
    spec.compiler.fusestatic = False
    spec.compiler.balanceinertia = description.balance_inertia
    spec.option.timestep = description.timestep
    spec.option.integrator = INTEGRATORS[description.integrator]
    for equality in list(spec.equalities):
        spec.delete(equality)  # only mimic joints make these, and those are locked
    for joint in list(spec.joints):
        if joint.name in robot.locked:
            _lock(spec, joint, robot.locked[joint.name])
    for body in spec.bodies:
        body.gravcomp = 0.0
    for geom in spec.geoms:
        geom.contype = 0
        geom.conaffinity = 0
    names = [joint.name for joint in spec.joints]
    if tuple(names) != robot.joints:
        raise ValueError(
            f"{robot.path}: MuJoCo's joint order {names} differs from the URDF's {list(robot.joints)}"
        )
    for j, joint in enumerate(spec.joints):
        joint.armature = 0.0
        joint.stiffness = np.zeros_like(np.asarray(joint.stiffness, dtype=float))
        joint.damping = np.zeros_like(np.asarray(joint.damping, dtype=float))
        joint.frictionloss = 0.0
        joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
        if not description.joint_limits or joint.name in robot.continuous:
            joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE
        if description.joint_damping is not None:
            damping = np.zeros_like(np.asarray(joint.damping, dtype=float))
            damping[0] = description.joint_damping[j]
            joint.damping = damping
        if description.joint_frictionloss is not None:
            joint.frictionloss = float(description.joint_frictionloss[j])
    if description.payload is not None:
        _add_payload(spec, description.payload)
    for j, joint in enumerate(spec.joints):
        actuator = spec.add_actuator(name=f"{joint.name}_motor", target=joint.name)
        actuator.trntype = mujoco.mjtTrn.mjTRN_JOINT
        actuator.set_to_motor()
        limit = float(description.effort_limit[j])
        actuator.ctrlrange = [-limit, limit]
        actuator.ctrllimited = (
            mujoco.mjtLimited.mjLIMITED_TRUE if saturated else mujoco.mjtLimited.mjLIMITED_FALSE
        )
    if description.wall is not None:
        _add_wall(spec, description.wall)
    model = native_call(f"{robot.path}: MuJoCo", spec.compile)
    if description.wall is not None:
        _calibrate_wall(model, description.wall)
    return model


def _lock(spec: mujoco.MjSpec, joint, value: float) -> None:
    """Delete `joint` and put its body where the joint at `value` would hold it.

    A hinge at `pos` with unit `axis` (body frame) turns the body about that line; a slide moves it
    along `axis`. The body's pose in its parent is composed with that motion.
    """
    body = joint.parent
    axis = np.asarray(joint.axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    pos, quat = np.asarray(body.pos, dtype=float), np.asarray(body.quat, dtype=float)
    quat = quat / np.linalg.norm(quat)
    if joint.type == mujoco.mjtJoint.mjJNT_SLIDE:
        shift = np.zeros(3)
        mujoco.mju_rotVecQuat(shift, axis * value, quat)
        body.pos = pos + shift
    elif joint.type == mujoco.mjtJoint.mjJNT_HINGE:
        turn = np.zeros(4)
        mujoco.mju_axisAngle2Quat(turn, axis, value)
        anchor = np.asarray(joint.pos, dtype=float)
        moved = np.zeros(3)
        mujoco.mju_rotVecQuat(moved, -anchor, turn)
        offset = np.zeros(3)
        mujoco.mju_rotVecQuat(offset, anchor + moved, quat)
        new_quat = np.zeros(4)
        mujoco.mju_mulQuat(new_quat, quat, turn)
        body.pos, body.quat = pos + offset, new_quat
    else:
        raise ValueError(f"cannot lock joint '{joint.name}' of type {joint.type}")
    spec.delete(joint)


def _add_payload(spec: mujoco.MjSpec, payload: Payload) -> None:
    """A jointless child body carrying the payload's mass and inertia (no geometry)."""
    child = spec.body(payload.body).add_body(name="payload", pos=list(payload.point))
    child.explicitinertial = True
    child.mass = payload.mass
    child.ipos = [0.0, 0.0, 0.0]
    child.inertia = [payload.rotational_inertia] * 3


def _add_wall(spec: mujoco.MjSpec, wall: WallContact) -> None:
    body = spec.body(wall.body)
    tip = body.add_geom(
        name="ee_contact",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[wall.sphere_radius, 0, 0],
        pos=list(wall.sphere_center),
        contype=0,
        conaffinity=0,
        rgba=[0.9, 0.3, 0.2, 1],
    )
    plane = spec.worldbody.add_geom(
        name="wall",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0.5, 0.5, 0.01],
        pos=list(wall.point),
        quat=list(quat_z_to(wall.normal)),
        contype=0,
        conaffinity=0,
        rgba=[0.6, 0.6, 0.7, 0.5],
    )
    pair = spec.add_pair()
    pair.geomname1 = tip.name
    pair.geomname2 = plane.name
    pair.condim = 1
    pair.margin = 0.0
    pair.gap = 0.0
    pair.solimp = [WALL_IMPEDANCE, WALL_IMPEDANCE, 0.001, 0.5, 2.0]
    # The contact's force as a sensor: MuJoCo computes it with mj_contactForce's own numbers, and
    # a sensor can be read from a batch of simulations, which keeps no contact list per row.
    sensor = spec.add_sensor(name=WALL_SENSOR)
    sensor.type = mujoco.mjtSensor.mjSENS_CONTACT
    sensor.objtype, sensor.objname = mujoco.mjtObj.mjOBJ_GEOM, tip.name
    sensor.reftype, sensor.refname = mujoco.mjtObj.mjOBJ_GEOM, plane.name
    sensor.intprm[0] = 1 << int(mujoco.mjtConDataField.mjCONDATA_FORCE)  # the force alone
    sensor.intprm[1] = 0  # no reduction: the one contact of the pair
    sensor.intprm[2] = 1  # one contact


def _calibrate_wall(model: mujoco.MjModel, wall: WallContact) -> None:
    """Set the pair's solref so that the force is stiffness x penetration (+ damping x rate)."""
    body = model.body(wall.body).id
    inv_mass = model.body_invweight0[body, 0]  # the world side adds nothing
    model.pair_solref[0] = [-wall.stiffness * inv_mass, -wall.damping * inv_mass]


def quat_z_to(normal: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) turning +z onto `normal`."""
    n = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, n)
    s, c = np.linalg.norm(axis), float(z @ n)
    if s < 1e-12:
        return np.array([1.0, 0, 0, 0]) if c > 0 else np.array([0.0, 1.0, 0, 0])
    angle = np.arctan2(s, c)
    axis /= s
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])


def warning_counts(data: mujoco.MjData) -> dict[str, int]:
    """MuJoCo's warnings raised so far in `data`, by name, with how often each was raised."""
    return {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(data.warning) if w.number}
