"""Turn a validated `Scenario` into the objects of one run: plant, model, controller, reference."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dawr_mj.controller import NormalFormController
from dawr_mj.disturbance import EndEffectorWrench, JointForce
from dawr_mj.errors import ModelParityError, Problem, ScenarioError
from dawr_mj.friction import CoulombViscous, FrictionLaw, LuGre, MujocoJointFriction, NoFriction
from dawr_mj.gains import PidGains, check_assumptions
from dawr_mj.meshes import missing_meshes
from dawr_mj.model import ParityReport, RobotModel, parity, require_parity
from dawr_mj.outputs import JointPositions, WallForce
from dawr_mj.payload import Payload
from dawr_mj.plant import PlantDescription, WallContact, compile_plant
from dawr_mj.reference import MinimumJerk, PrefilteredStep, Sinusoid
from dawr_mj.robots import RobotEntry, known_robots, resolve_urdf
from dawr_mj.scenario import (
    EndEffectorWrenchSpec,
    MinimumJerkSpec,
    Scenario,
    SinusoidSpec,
    TaskSpec,
    consistency_problems,
    control_steps,
)
from dawr_mj.sizes import per_joint
from dawr_mj.task_space import TaskSpacePose, TaskSpaceWallForce, task_axes
from dawr_mj.trace import GIB, memory_budget, trace_bytes
from dawr_mj.urdf import RobotDescription, UrdfError, load_description

PARITY_TOLERANCE = 1e-8


@dataclass
class Experiment:
    """Everything a run needs, built once from a scenario."""

    scenario: Scenario
    model: RobotModel
    plant: PlantDescription
    output: JointPositions | WallForce | TaskSpacePose
    controller: NormalFormController
    gains: PidGains
    plant_friction: FrictionLaw
    reference: PrefilteredStep | MinimumJerk | Sinusoid
    disturbances: list[JointForce]
    q0: np.ndarray
    steps: int
    release_time: float | None
    wrenches: list[EndEffectorWrench] = field(default_factory=list)
    """End-effector pushes; each row's MuJoCo applies them (their d depends on the row's q)."""
    parity: ParityReport | None = None
    """Pinocchio (unperturbed) vs MuJoCo at load time."""
    robot: RobotDescription | None = None
    control_every: int = 1
    """Plant steps per control step: the controller runs every `control_every` steps and holds u."""

    @property
    def timestep(self) -> float:
        return self.plant.timestep

    @property
    def control_period(self) -> float:
        """[s] between control steps: `control_every` x the plant's step."""
        return self.control_every * self.plant.timestep


@dataclass(frozen=True)
class LoadCheck:
    """Whether a robot loads: its DOF, the URDF's effort limits, the parity of Pinocchio with MuJoCo."""

    ok: bool
    dof: int = 0
    effort: tuple[float, ...] = ()
    parity: float = float("nan")
    """Largest |difference| of M, C qd, G at random states [N m] (`model.parity`)."""
    error: str = ""


def load_check(entry: RobotEntry) -> LoadCheck:
    """Load `entry` as a scenario would (locked joints, MuJoCo plant, Pinocchio model) and compare."""
    try:
        robot = load_description(entry.urdf, locked=entry.locked)
        model = RobotModel(robot)
        plant = PlantDescription(
            urdf=entry.urdf,
            timestep=1e-3,
            integrator="euler",
            effort_limit=np.ones(model.nv),
            joint_limits=False,
            wall=None,
            robot=robot,
        )
        report = parity(model, compile_plant(plant, saturated=True))
    except Exception as exc:  # noqa: BLE001 - the listing reports any failure to load
        return LoadCheck(False, error=f"{type(exc).__name__}: {exc}")
    return LoadCheck(True, model.nv, robot.effort, report.worst)


def build(scenario: Scenario) -> Experiment:
    """Validate what the schema cannot (joint and link names, per-joint sizes, parity) and build."""
    file = scenario.source
    problems = consistency_problems(scenario)  # validate_scenario ran them; a Scenario made otherwise may not
    if problems:
        raise ScenarioError(problems)
    urdf = resolve_urdf(
        name=scenario.robot.name, urdf=scenario.robot.urdf, base_dir=scenario.base_dir, file=file
    )
    entry = known_robots().get(scenario.robot.name) if scenario.robot.name else None
    end_effector = entry.end_effector if entry else None
    locked = scenario.robot.locked
    if locked is None:
        locked = dict(entry.locked) if entry else {}
    source = "robot.urdf" if scenario.robot.urdf else "robot.name"
    try:
        robot = load_description(urdf, locked=locked)
    except UrdfError as exc:
        if exc.field == "locked":
            raise ScenarioError([Problem(file, "robot.locked", locked, str(exc))]) from None
        raise ScenarioError([Problem(file, source, str(urdf), str(exc))]) from None
    missing = missing_meshes(urdf)
    if missing:
        raise ScenarioError(
            [
                Problem(file, source, uri, f"an existing mesh file for link '{link}' (looked for {place})")
                for link, uri, place in missing
            ]
        )
    nv = len(robot.joints)
    names = list(robot.joints)

    def pj(value, field):
        return per_joint(value, nv, file=file, field=field)

    def link(body, field):
        body = body or end_effector
        if body is None:
            allowed = "name a link: this robot has no default end effector"
            raise ScenarioError([Problem(file, field, None, allowed)])
        if body not in robot.links:
            allowed = f"one of the robot's links: {', '.join(robot.links)}"
            raise ScenarioError([Problem(file, field, body, allowed)])
        return body

    if scenario.robot.effort_limit is not None:
        limit = pj(scenario.robot.effort_limit, "robot.effort_limit")
    else:
        limit = np.asarray(robot.effort, dtype=float).copy()
        if np.any(limit <= 0) or not np.all(np.isfinite(limit)):
            allowed = "the URDF has no usable effort limits (> 0 for every joint); give them here"
            raise ScenarioError([Problem(file, "robot.effort_limit", list(robot.effort), allowed)])
    limit = limit * scenario.robot.effort_scale
    q0 = (
        pj(scenario.robot.initial_q, "robot.initial_q")
        if scenario.robot.initial_q is not None
        else np.zeros(nv)
    )

    payload = None
    if scenario.robot.payload is not None:
        spec = scenario.robot.payload
        body = link(spec.body, "robot.payload.body")
        try:
            payload = Payload(
                body=body, mass=spec.mass, point=np.asarray(spec.point), radius=spec.radius, known=spec.known
            )
        except ValueError as exc:
            raise ScenarioError([Problem(file, "robot.payload", spec.model_dump(), str(exc))]) from None

    plant_spec = scenario.plant
    wall = None
    if plant_spec.wall is not None:
        w = plant_spec.wall
        normal = np.asarray(w.normal, dtype=float)
        normal = normal / np.abs(normal).max()  # first: the norm of (1e300, 1e300, 0) overflows
        wall = WallContact(
            point=np.asarray(w.point, dtype=float),
            normal=normal / np.linalg.norm(normal),
            stiffness=w.stiffness,
            damping=w.damping,
            body=link(w.end_effector.body, "plant.wall.end_effector.body"),
            sphere_center=np.asarray(w.end_effector.point, dtype=float),
            sphere_radius=w.end_effector.radius,
        )

    friction = plant_spec.friction
    coulomb = pj(friction.coulomb, "plant.friction.coulomb")
    viscous = pj(friction.viscous, "plant.friction.viscous")
    plant_friction = _plant_friction(friction, coulomb, viscous, pj, file)
    mujoco_friction = isinstance(plant_friction, MujocoJointFriction)

    description = PlantDescription(
        urdf=urdf,
        timestep=plant_spec.timestep,
        integrator=plant_spec.integrator,
        effort_limit=limit,
        joint_limits=plant_spec.joint_limits,
        wall=wall,
        robot=robot,
        joint_damping=viscous if mujoco_friction else None,
        joint_frictionloss=coulomb if mujoco_friction else None,
        payload=payload,
    )
    # Parity of the *unperturbed* model (payload included) with the plant; the scenario's
    # deliberate perturbations are applied afterwards to the controller's copy.
    try:
        nominal = RobotModel(robot, payload=payload)
        mj_model = compile_plant(description, saturated=True)
    except ValueError as exc:  # Pinocchio's or MuJoCo's own refusal of the description
        allowed = f"a URDF Pinocchio and MuJoCo both load ({exc})"
        raise ScenarioError([Problem(file, source, str(urdf), allowed)]) from None
    mj_names = [mj_model.joint(i).name for i in range(mj_model.njnt)]
    if nominal.joint_names != names or mj_names != names:
        raise ModelParityError(
            f"{urdf}: joint order differs: URDF {names}, Pinocchio {nominal.joint_names}, MuJoCo {mj_names}"
        )
    if isinstance(plant_friction, LuGre):
        _check_lugre_step(plant_friction, np.diag(nominal.inertia(q0)), plant_spec.timestep, file)
    report = parity(nominal, mj_model)
    require_parity(report, scenario.model.parity_tolerance, what=str(urdf))
    perturbed = scenario.model.mass_scale != 1.0 or (payload is not None and not payload.known)
    known_payload = payload if payload is not None and payload.known else None
    scale = scenario.model.mass_scale
    model = RobotModel(robot, mass_scale=scale, payload=known_payload) if perturbed else nominal

    controller_friction = _controller_friction(scenario, coulomb, viscous, pj)

    if scenario.controller.output == "force":
        w = plant_spec.wall
        try:
            output = WallForce(
                model,
                body=w.end_effector.body,
                point=np.asarray(w.end_effector.point),
                normal=np.asarray(w.normal),
                stiffness=w.stiffness,
            )
        except ValueError as exc:
            raise ScenarioError([Problem(file, "controller.output", "force", str(exc))]) from None
        y0 = np.zeros(1)
    elif scenario.controller.output.startswith("task_"):
        output = _task_output(scenario, model, q0, link, pj)
        y0 = output.initial(q0)
    else:
        output = JointPositions(names)
        y0 = q0.copy()
    m = len(output.names)

    g = scenario.controller.gains

    def po(value, field):
        return per_joint(value, m, file=file, field=field)

    if g.level == "frequency":
        gains = PidGains.from_poles(
            po(g.wn, "controller.gains.wn"),
            po(g.zeta, "controller.gains.zeta"),
            po(g.integral_pole, "controller.gains.integral_pole"),
        )
    else:
        kp, kd, ki = (
            po(g.kp, "controller.gains.kp"),
            po(g.kd, "controller.gains.kd"),
            po(g.ki, "controller.gains.ki"),
        )
        if g.level == "force":
            gains = PidGains.from_force_level(kp, kd, ki, output.inertia(model, q0))
        else:
            gains = PidGains(kp, kd, ki)
    acceleration_gains = np.concatenate([gains.kp, gains.kd, gains.ki])
    if not np.all(np.isfinite(acceleration_gains)):  # e.g. wn = 1e300: wn^3 overflows
        raise ScenarioError(
            [
                Problem(
                    file,
                    "controller.gains",
                    g.model_dump(exclude_none=True),
                    "gains whose acceleration-level kp, kd, ki are finite numbers; these overflow",
                )
            ]
        )
    violations = check_assumptions(gains)
    if violations:
        raise ScenarioError(
            [Problem(file, "controller.gains", g.model_dump(), v.describe(output.names)) for v in violations]
        )

    reference = _reference(scenario, y0, po)
    # finite parameters can still overflow (a move of 1e-300 s: 1 / duration^2); a spot check
    # here, so that such a run is refused rather than reported as an unstable loop
    probe = np.linspace(0.0, scenario.duration, 257)
    if isinstance(scenario.reference, MinimumJerkSpec):
        probe = np.concatenate(
            [
                probe,
                [mv.start + f * mv.duration for mv in scenario.reference.moves for f in (0.25, 0.5, 0.75)],
            ]
        )
    with np.errstate(all="ignore"):
        samples = reference.sample(probe)
    if not all(np.all(np.isfinite(s)) for s in samples):
        raise ScenarioError(
            [
                Problem(
                    file,
                    "reference",
                    scenario.reference.model_dump(),
                    "a reference whose y_d, y_d' and y_d'' are finite: these parameters overflow",
                )
            ]
        )

    disturbances, wrenches = [], []
    for i, dist in enumerate(scenario.disturbances):
        if isinstance(dist, EndEffectorWrenchSpec):
            wrenches.append(
                EndEffectorWrench(
                    link(dist.body, f"disturbances.{i}.body"),
                    np.asarray(dist.point),
                    np.asarray(dist.force),
                    np.asarray(dist.torque),
                    dist.start,
                    dist.end,
                )
            )
            continue
        if dist.joint not in names:
            raise ScenarioError(
                [
                    Problem(
                        file,
                        f"disturbances.{i}.joint",
                        dist.joint,
                        f"one of the robot's joints: {', '.join(names)}",
                    )
                ]
            )
        disturbances.append(JointForce(names.index(dist.joint), dist.value, dist.start, dist.end))

    steps_exact = scenario.duration / plant_spec.timestep
    # before int(): a duration of 1e300 steps is refused here, not by an OverflowError or by numpy
    require_memory(scenario, steps_exact, rows=len(scenario.compensators) + 1, nv=nv, m=m)
    steps = int(round(steps_exact))
    every = control_steps(scenario.control_period, plant_spec.timestep)
    controller = NormalFormController(model, output, gains, controller_friction)
    return Experiment(
        scenario=scenario,
        model=model,
        plant=description,
        output=output,
        controller=controller,
        gains=gains,
        plant_friction=plant_friction,
        reference=reference,
        disturbances=disturbances,
        q0=q0,
        steps=steps,
        release_time=scenario.release_time,
        wrenches=wrenches,
        parity=report,
        robot=robot,
        control_every=every,
    )


def require_memory(scenario: Scenario, steps: float, *, rows: int, nv: int, m: int) -> None:
    """Refuse a run whose traces (`trace.trace_bytes`) would exceed `trace.memory_budget()`,
    before anything is allocated: a ScenarioError naming `duration`, the estimate and the remedies."""
    need, budget = trace_bytes(steps, rows, nv, m), memory_budget()
    if need <= budget:
        return
    timestep = scenario.plant.timestep
    longest = budget / trace_bytes(1, rows, nv, m) * timestep
    raise ScenarioError(
        [
            Problem(
                scenario.source,
                "duration",
                scenario.duration,
                f"the traces would need about {need / GIB:.3g} GiB "
                f"({steps:.3g} steps x {rows} rows x {nv} joints), "
                f"above the memory budget of {budget / GIB:.3g} GiB (min(8 GiB, 60 % of physical memory)); "
                f"shorten the duration (at most {longest:.4g} s at plant.timestep {timestep:g} s), "
                "lengthen plant.timestep or run fewer compensators",
            )
        ]
    )


def _plant_friction(friction, coulomb: np.ndarray, viscous: np.ndarray, pj, file: str) -> FrictionLaw:
    """The plant's friction law from `plant.friction` (f_c, sigma_2 already per joint)."""
    if friction.law == "eq4":
        return CoulombViscous(coulomb, viscous)
    if friction.law == "mujoco":
        return MujocoJointFriction(coulomb, viscous)
    if friction.law == "lugre":
        stiction = coulomb if friction.stiction is None else pj(friction.stiction, "plant.friction.stiction")
        if np.any(coulomb + stiction <= 0):
            allowed = "LuGre needs coulomb > 0 or stiction > 0 on every joint (eq. 3)"
            raise ScenarioError([Problem(file, "plant.friction.coulomb", friction.coulomb, allowed)])
        return LuGre(
            coulomb,
            stiction,
            pj(friction.stribeck_velocity, "plant.friction.stribeck_velocity"),
            pj(friction.bristle_stiffness, "plant.friction.bristle_stiffness"),
            pj(friction.bristle_damping, "plant.friction.bristle_damping"),
            viscous,
        )
    return NoFriction()


def _controller_friction(scenario: Scenario, coulomb: np.ndarray, viscous: np.ndarray, pj):
    """F_hat of eq. (9): `controller.friction_estimate`, else eq. (4) with the plant's f_c and
    sigma_2 (exact for `eq4`; for LuGre its steady state without the Stribeck bump; the same
    numbers MuJoCo's frictionloss / damping use); times `model.friction_scale`."""
    estimate = scenario.controller.friction_estimate
    if estimate is not None:
        # a parameter the estimate leaves out is the plant's, not zero
        field = "controller.friction_estimate."
        law = CoulombViscous(
            coulomb if estimate.coulomb is None else pj(estimate.coulomb, field + "coulomb"),
            viscous if estimate.viscous is None else pj(estimate.viscous, field + "viscous"),
        )
    elif scenario.plant.friction.law == "none":
        return NoFriction()
    else:
        law = CoulombViscous(coulomb, viscous)
    return law.scaled(scenario.model.friction_scale) if scenario.model.friction_scale != 1.0 else law


def _check_lugre_step(law: LuGre, inertia: np.ndarray, h: float, file: str) -> None:
    """Refuse bristles too stiff or too damped for the step: the bristle spring against the joint's
    inertia M_jj(q0) rings at sqrt(sigma_0 / M_jj), and its damping is applied explicitly, so
    h sqrt(sigma_0 / M_jj) < 1 and h sigma_1 / M_jj < 1 (conservative bounds for stability)."""
    problems = []
    for name, value, bound in (
        ("bristle_stiffness", law.stiffness, inertia / h**2),
        ("bristle_damping", law.damping, inertia / h),
    ):
        if np.any(value >= bound):
            problems.append(
                Problem(
                    file,
                    f"plant.friction.{name}",
                    [float(v) for v in value],
                    f"below {[float(f'{b:.3g}') for b in bound]} per joint for the step h = {h} s "
                    "(or a smaller plant.timestep)",
                )
            )
    if problems:
        raise ScenarioError(problems)


def _task_output(scenario: Scenario, model: RobotModel, q0: np.ndarray, link, pj) -> TaskSpacePose:
    """The `task_pose` / `task_force` output of `controller.task` (dawr_mj.task_space).

    `link(body, field)` resolves a link name (default: the robot's end effector), `pj(value,
    field)` a per-joint value. The force output's point is the wall's contact sphere.
    """
    file = scenario.source
    kind = scenario.controller.output
    task = scenario.controller.task or TaskSpec()
    wall = scenario.plant.wall
    if wall is not None:
        body = link(task.body or wall.end_effector.body, "controller.task.body")
        default_point = wall.end_effector.point if body == wall.end_effector.body else [0.0, 0.0, 0.0]
    else:
        body = link(task.body, "controller.task.body")
        default_point = [0.0, 0.0, 0.0]
    point = np.asarray(task.point if task.point is not None else default_point, dtype=float)
    posture = task.posture
    common = dict(
        timestep=scenario.plant.timestep if task.discrete else None,
        body=body,
        point=point,
        q0=q0,
        posture_kp=pj(posture.kp, "controller.task.posture.kp"),
        posture_kd=pj(posture.kd, "controller.task.posture.kd"),
        posture_q=pj(posture.q, "controller.task.posture.q") if posture.q is not None else q0.copy(),
    )
    try:
        if kind == "task_force":
            return TaskSpaceWallForce(
                model,
                stiffness=wall.stiffness,
                radius=wall.end_effector.radius,
                wall_point=np.asarray(wall.point, dtype=float),
                normal=np.asarray(wall.normal, dtype=float),
                names=["f_e", "t1", "t2", "rx", "ry", "rz"],
                **common,
            )
        if wall is not None:
            axes, origin = (
                task_axes(np.asarray(wall.normal, dtype=float)),
                np.asarray(wall.point, dtype=float),
            )
            names = ["n", "t1", "t2"]
        else:
            axes, origin, names = np.eye(3), np.zeros(3), ["x", "y", "z"]
        return TaskSpacePose(model, axes=axes, origin=origin, names=[*names, "rx", "ry", "rz"], **common)
    except ValueError as exc:
        raise ScenarioError([Problem(file, "controller.output", kind, str(exc))]) from None


def _reference(scenario: Scenario, y0: np.ndarray, po) -> PrefilteredStep | MinimumJerk | Sinusoid:
    """The scenario's reference for outputs starting at y0; `po` checks per-output sizes."""
    ref = scenario.reference
    if isinstance(ref, MinimumJerkSpec):
        offsets = np.array([po(move.to, f"reference.moves.{i}.to") for i, move in enumerate(ref.moves)])
        return MinimumJerk(
            initial=y0,
            offsets=offsets,
            starts=np.array([mv.start for mv in ref.moves]),
            durations=np.array([mv.duration for mv in ref.moves]),
        )
    if isinstance(ref, SinusoidSpec):
        return Sinusoid(
            initial=y0,
            amplitude=po(ref.amplitude, "reference.amplitude"),
            frequency=po(ref.frequency, "reference.frequency"),
            phase=po(ref.phase, "reference.phase"),
            offset=po(ref.offset, "reference.offset"),
        )
    step = po(ref.step, "reference.step")
    return PrefilteredStep(initial=y0, step=step, a1=ref.prefilter.a1, a0=ref.prefilter.a0)
