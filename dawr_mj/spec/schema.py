"""The scenario schema: an immutable `Scenario` of pydantic models with `extra="forbid"`, frozen
and strict, its sections here, the reference and disturbances in `spec.signals`, the
compensators' entries in `spec.laws` and the `expect:` bounds in `spec.bounds`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, Field, ValidationInfo, field_validator, model_validator

from dawr_mj.control.saturation import SaturationPolicy
from dawr_mj.spec.bounds import Expectations
from dawr_mj.spec.fields import (
    Finite,
    NonNegative,
    PerJoint,
    PerJointNonNegative,
    PerJointPositive,
    Positive,
    RunName,
    SampleCount,
    Strict,
    Vector3,
)
from dawr_mj.spec.laws import SPEC_ADAPTER, CompensatorSpec
from dawr_mj.spec.signals import AnyDisturbance, AnyReference, MinimumJerkSpec


class PayloadSpec(Strict):
    """A mass carried at the end effector: a solid sphere fixed to a link."""

    mass: Positive
    """[kg]"""
    body: str | None = None
    """The link carrying it; default: the registered robot's end effector."""
    point: Vector3 = [0.0, 0.0, 0.0]
    """Centre in the link's frame [m]."""
    radius: Positive = 0.05
    """[m]"""
    known: bool = True
    """Whether the controller's model carries it too; if not, it is a disturbance (eq. 1's d)."""


class RobotSpec(Strict):
    """Which arm: a URDF path (relative to the scenario file) or a registered robot name."""

    urdf: str | None = None
    name: str | None = None
    effort_limit: PerJointPositive | None = None
    """Actuator limit per joint [N or N m]; default: the URDF's effort limits."""
    effort_scale: Positive = 1.0
    """Factor on the effort limits (a lighter actuator than the URDF's)."""
    initial_q: PerJoint | None = None
    """Initial joint positions [m or rad]; default zero."""
    locked: dict[str, Finite] | None = None
    """Joints held fixed, name -> position [m or rad], removed from plant and model alike;
    default: the registered robot's (the Panda's fingers); `{}` locks nothing."""
    payload: PayloadSpec | None = None
    mesh_dirs: list[str] = []
    """Folders (relative to the scenario file) searched first for the URDF's meshes: a
    `package://PKG/rest` URI as DIR/PKG/rest or DIR/rest, a relative one as DIR/URI
    (`dawr_mj.robot.meshes.resolve_uri` lists the rest of the search). Meshes only feed the recording."""
    balance_inertia: bool = False
    """MuJoCo's compiler option `balanceinertia`: a link whose principal moments break the triangle
    inequality (A + B < C), which MuJoCo refuses, gets their mean on all three axes in the plant.
    The controller's model (Pinocchio) keeps the URDF's, and the load-time parity check measures
    the difference against `model.parity_tolerance`."""

    @model_validator(mode="after")
    def _one_source(self) -> RobotSpec:
        if (self.urdf is None) == (self.name is None):
            raise ValueError("give exactly one of 'urdf' (a path) or 'name' (a registered robot)")
        return self


class FrictionSpec(Strict):
    """Joint friction of the plant, one law for all joints, parameters per joint.

    `eq4`: f_c sgn(qd) + sigma_2 qd applied exactly (eq. 4). `mujoco`: MuJoCo's own joint
    `frictionloss` = f_c (dry friction solved as a constraint) and `damping` = sigma_2 (integrated
    implicitly by MuJoCo's Euler). `lugre`: eqs. (2)-(3) with a bristle state per joint.
    `none`: no friction.
    """

    law: Literal["eq4", "none", "mujoco", "lugre"] = "eq4"
    coulomb: PerJointNonNegative = 0.0
    """f_c [N or N m]."""
    viscous: PerJointNonNegative = 0.0
    """sigma_2 [N s/m or N m s/rad]."""
    stiction: PerJointNonNegative | None = None
    """LuGre f_s [N or N m], the breakaway level; default: f_c (no Stribeck dip)."""
    stribeck_velocity: PerJointPositive = 0.01
    """LuGre qd_s [m/s or rad/s] of eq. (3)."""
    bristle_stiffness: PerJointPositive = 1.0e3
    """LuGre sigma_0 [N/m or N m/rad]; the step must resolve sqrt(sigma_0 / M_jj) (checked)."""
    bristle_damping: PerJointNonNegative = 1.0
    """LuGre sigma_1 [N s/m or N m s/rad]; h sigma_1 / M_jj must stay below 1 (checked)."""


DEFAULT_SMOOTHING_VELOCITY = 0.01
"""v_s [m/s or rad/s] of `shape: tanh` when `smoothing_velocity` is left out."""


class FrictionEstimate(Strict):
    """The controller's own eq. (4) parameters; a parameter left out is the plant's.

    `shape: sign` is eq. (4) itself, f_c sgn(qd) + sigma_2 qd. `shape: tanh` smooths the Coulomb
    term, f_c tanh(qd / v_s) + sigma_2 qd: while the actuator saturates and the joint is stuck, qd
    jitters about zero and the exact sgn flips the command by 2 f_c every step; tanh does not. The
    plant keeps its own law (`plant.friction`), so the friction no longer cancels exactly (J of
    eq. 12 is no longer zero). The smoothing is issue 14's (not the paper's); either shape is
    evaluated at the sampled qd_k and held over the control period, as eq. (9)'s other terms.
    """

    coulomb: PerJointNonNegative | None = None
    """f_c [N or N m]; default: plant.friction.coulomb."""
    viscous: PerJointNonNegative | None = None
    """sigma_2 [N s/m or N m s/rad]; default: plant.friction.viscous."""
    shape: Literal["sign", "tanh"] = "sign"
    """The Coulomb term's shape: `sign` (eq. 4, exact) or `tanh` (smoothed over `smoothing_velocity`)."""
    smoothing_velocity: PerJointPositive | None = None
    """v_s [m/s or rad/s] per joint, `shape: tanh` only; default: DEFAULT_SMOOTHING_VELOCITY."""

    @field_validator("smoothing_velocity")
    @classmethod
    def _tanh_only(cls, v: float | list[float] | None, info: ValidationInfo) -> float | list[float] | None:
        # a field validator (not a model one) so that the error names `smoothing_velocity`
        if v is not None and info.data.get("shape") == "sign":
            raise ValueError("smoothing_velocity smooths the tanh estimate: it needs shape 'tanh'")
        return v


class EndEffectorSpec(Strict):
    """The contact sphere on the robot: the only robot geometry that can touch the wall."""

    body: str
    point: Vector3 = [0.0, 0.0, 0.0]
    """Sphere centre in the body's frame [m]."""
    radius: Positive = 0.01
    """[m]"""


class WallSpec(Strict):
    """A compliant wall: a plane through `point` whose `normal` points towards the robot."""

    point: Vector3
    normal: Vector3
    stiffness: Positive
    """k_e [N/m]: static contact force = stiffness x penetration."""
    damping: NonNegative = 0.0
    """[N s/m]"""
    end_effector: EndEffectorSpec

    @field_validator("normal")
    @classmethod
    def _nonzero(cls, v: list[float]) -> list[float]:
        if math.hypot(*v) < 1e-9:
            raise ValueError("the wall normal must be a nonzero vector")
        return v




class VelocitySensingSpec(Strict):
    """How the controller gets qd (dawr_mj.control.sensing)."""

    source: Literal["measured", "filtered_difference"] = "measured"
    """`measured`: the plant's qd plus `noise` (a velocity sensor). `filtered_difference`: the
    backward difference of the measured q over the control period, through a first-order
    low-pass filter of cut-off `cutoff_hz` (what most arms do)."""
    noise: PerJointNonNegative = 0.0
    """Standard deviation of the noise on a measured qd [rad/s or m/s]; `measured` only."""
    cutoff_hz: PerJointPositive | None = None
    """The filter's cut-off [Hz]; `filtered_difference` only; default: the raw difference."""

    @model_validator(mode="after")
    def _one_source(self) -> VelocitySensingSpec:
        if self.source == "filtered_difference" and self.noise != 0.0:
            raise ValueError("a filtered difference has no noise of its own: it differentiates the "
                             "measured q (set sensing.position_noise)")
        if self.source == "measured" and self.cutoff_hz is not None:
            raise ValueError("cutoff_hz filters a difference: it needs source 'filtered_difference'")
        return self


class ForceSensingSpec(Strict):
    """The wall-force sensor (`plant.wall` needed)."""

    noise: NonNegative = 0.0
    """Standard deviation [N]."""
    delay: SampleCount = 0
    """Control samples."""


class SensingSpec(Strict):
    """What the controller measures (dawr_mj.control.sensing); the default is the exact state."""

    seed: Annotated[int, Field(ge=0, strict=True)] = 0
    """Seeds every noise: the same seed gives the same realisation, for every row alike."""
    encoder_counts: PerJointPositive | None = None
    """Encoder resolution: counts per revolution of a revolute joint, per metre of a prismatic one;
    default: exact positions."""
    position_noise: PerJointNonNegative = 0.0
    """Standard deviation of the noise on q [rad or m], added before the encoder rounds."""
    velocity: VelocitySensingSpec = VelocitySensingSpec()
    delay: SampleCount = 0
    """Control samples between the joints' measurement and the controller's use of it."""
    wall_force: ForceSensingSpec = ForceSensingSpec()

    @property
    def is_exact(self) -> bool:
        """Whether the controller measures the plant's state exactly (the paper's assumption)."""
        return self.model_copy(update={"seed": 0}) == SensingSpec()


class SaturationSpec(Strict):
    """How the actuators' limits cut back a torque vector beyond them (dawr_mj.control.saturation)."""

    policy: SaturationPolicy = "clip"
    """`clip`: each joint clamped to its own limit (eq. 1, what MuJoCo's actuators do). `scale`:
    the whole vector u shrunk by the smallest factor s in (0, 1] that brings every joint within
    its limit, sat(u) = s u, s = min(1, min_i limit_i / |u_i|): the direction of u is kept. The
    loop scales u itself before it reaches MuJoCo (or the drives of `actuation:`), so MuJoCo's
    clamp changes nothing; the twin is not saturated either way."""


class PlantSpec(Strict):
    timestep: Positive
    """Physics step h [s]."""
    integrator: Literal["euler", "implicitfast", "rk4"] = "euler"
    """`euler` is MuJoCo's semi-implicit Euler: the one for which Theorem 1 is exact."""
    friction: FrictionSpec = FrictionSpec()
    wall: WallSpec | None = None
    joint_limits: bool = False
    """Let MuJoCo enforce the URDF's joint ranges as hard stops (forces the controller's model does
    not know); the metric `time_at_joint_limit` reports the time past them either way."""
    saturation: SaturationSpec = SaturationSpec()


class ActuationSpec(Strict):
    """The drives between u and the joint (dawr_mj.control.actuation): every plant step h the saturated
    rows' reference is saturated (clipped or scaled to the effort limits, `plant.saturation`),
    then lagged and rate-limited, tau_k = tau_k-1 + clip(alpha (target_k - tau_k-1), -R h, R h),
    alpha = 1 - exp(-2 pi f_b h) (the lag's exact zero-order-hold step). Neither `rate_limit` nor
    `bandwidth_hz`: the applied force is sat(u) and both `compensator_input`s are the same (eq. 1)."""

    rate_limit: PerJointPositive | None = None
    """R [N/s or N m/s] per joint, the fastest the applied force may change (the Franka Panda's
    drives allow 1000 N m/s); default: no limit."""
    bandwidth_hz: PerJointPositive | None = None
    """f_b [Hz] per joint: the first-order lag tau' = 2 pi f_b (target - tau) of the drive's
    current (torque) loop; default: no lag."""
    compensator_input: Literal["clamp", "applied"] = "clamp"
    """The u - sat(u) the anti-windup laws are fed (eq. 18's input). `clamp`: u - sat(u) by the
    policy of `plant.saturation` (clip(u, -limit, limit) by default), the controller's own model
    of the actuator, which knows the limits and not the dynamics: zero while the command is
    within the limits, so a loop that never saturates is left alone (x_c equals the twin's until
    the first clamp), but while saturated it assumes the excess acted at once. `applied`: u - the
    force the drive delivered, as a drive with torque feedback reports it: it includes the lag's
    and the rate limit's shortfall, so the laws also react to u != applied when nothing saturates
    (the twin's drive lags too, and its x_c does not see it)."""

    @property
    def has_dynamics(self) -> bool:
        """Whether the drives do more than clamp: a rate limit or a lag is set."""
        return self.rate_limit is not None or self.bandwidth_hz is not None


class GainsSpec(Strict):
    """PID gains of section 5.

    `level: force`: K_P, K_D, K_I as the paper writes them, divided by the output's inertia
    (M for position, M / k_e for force; eqs. 35, 42). `level: acceleration`: kp, kd, ki directly
    [1/s^2, 1/s, 1/s^3]. `level: frequency`: the closed-loop poles of the linearised loop
    (matrix 17), s^3 + kd s^2 + kp s + ki = (s^2 + 2 zeta wn s + wn^2)(s + integral_pole wn):
    a pair with natural frequency `wn` [rad/s] and damping ratio `zeta`, and a real pole at
    `integral_pole` x wn (see `PidGains.from_poles`).
    """

    level: Literal["force", "acceleration", "frequency"]
    kp: PerJointPositive | None = None
    kd: PerJointPositive | None = None
    ki: PerJointPositive | None = None
    wn: PerJointPositive | None = None
    zeta: PerJointPositive = 1.0
    integral_pole: PerJointPositive = 1.0

    @model_validator(mode="after")
    def _complete(self) -> GainsSpec:
        pid = {"kp": self.kp, "kd": self.kd, "ki": self.ki}
        if self.level == "frequency":
            if self.wn is None:
                raise ValueError("level 'frequency' needs wn (and optionally zeta, integral_pole)")
            given = [k for k, v in pid.items() if v is not None]
            if given:
                raise ValueError(f"level 'frequency' takes wn, zeta, integral_pole, not {', '.join(given)}")
        else:
            missing = [k for k, v in pid.items() if v is None]
            if missing:
                raise ValueError(f"level '{self.level}' needs kp, kd and ki; missing: {', '.join(missing)}")
            if self.wn is not None:
                raise ValueError(f"wn belongs to level 'frequency', not '{self.level}'")
        return self


class PostureSpec(Strict):
    """The null-space posture task of a task-space output: qdd_0 = -kp (q - q) - kd qd."""

    kp: PerJointPositive = 25.0
    """[1/s^2] per joint."""
    kd: PerJointPositive = 10.0
    """[1/s] per joint."""
    q: PerJoint | None = None
    """The posture [rad or m] per joint; default: robot.initial_q."""


class TaskSpec(Strict):
    """Where a task-space output (`task_pose`, `task_force`) sits on the robot (dawr_mj.control.task_space)."""  # noqa: E501

    body: str | None = None
    """The link; default: plant.wall.end_effector.body, else the registered robot's end effector."""
    point: Vector3 | None = None
    """The controlled point in the link's frame [m]; default: the wall's contact-sphere centre
    (plant.wall.end_effector.point) if the link carries it, else the link's origin."""
    posture: PostureSpec = PostureSpec()
    discrete: bool = False
    """`task_pose` only: the exact discrete normal form (y' as a backward difference, qdd_cmd by
    a Newton solve, the compensator's input as a secant), for which Theorem 1 holds to round-off
    under semi-implicit Euler; default: the continuous form of eq. (9), exact only to O(h)."""


class ControllerSpec(Strict):
    output: Literal["position", "force", "task_pose", "task_force"] = "position"
    """`position`: y = q (eq. 6). `force`: y = f_e, the wall's contact force (section 5.2).
    `task_pose`: the end effector's position (3, in the wall's frame n, t1, t2 if there is a
    wall, else world x, y, z) and rotation error (rx, ry, rz). `task_force`: f_e, t1, t2, rx, ry,
    rz: section 5.2 in task space, the rest of the joint space held by `task.posture`."""
    gains: GainsSpec
    friction_estimate: FrictionEstimate | None = None
    period: Positive | None = None
    """Control period [s], a whole multiple of plant.timestep: the controller and its compensator
    run every period / timestep plant steps and hold u in between (zero-order hold); default:
    plant.timestep (every step)."""
    task: TaskSpec | None = None
    """The task-space output's link, point and posture; default `TaskSpec()`. Task outputs only."""



class ModelSpec(Strict):
    """The controller's model: Pinocchio from the plant's URDF, deliberately perturbed if asked."""

    mass_scale: Positive = 1.0
    """Factor on every link's mass and rotational inertia in the model (not the plant)."""
    friction_scale: NonNegative = 1.0
    """Factor on the controller's friction estimate (eq. 4's f_c and sigma_2)."""
    parity_tolerance: Positive = 1e-8
    """Largest |difference| of M, C qd, G between the unperturbed model and MuJoCo [N m] allowed."""


class MetricsSpec(Strict):
    settling_band: Positive | None = None
    """Half-width of the settling band in output units; default 2 % of the largest |step|."""
    release_time: NonNegative | None = None
    """t_r for the overshoot; default: the end of the last disturbance."""



class Scenario(Strict):
    """One experiment: a robot, a plant, a controller, a reference, disturbances, compensators."""

    name: RunName
    description: str = ""
    duration: Positive
    """[s]"""
    robot: RobotSpec
    plant: PlantSpec
    actuation: ActuationSpec = ActuationSpec()
    controller: ControllerSpec
    sensing: SensingSpec = SensingSpec()
    reference: AnyReference
    disturbances: list[AnyDisturbance] = []
    compensators: Annotated[list[CompensatorSpec], Field(min_length=1, validate_default=True)] = [
        "none",
        "daw",
    ]
    """Names, or mappings {name: NAME, PARAMETER: VALUE} for laws with parameters."""
    metrics: MetricsSpec = MetricsSpec()
    model: ModelSpec = ModelSpec()
    expect: Expectations = {}
    """Bounds on the metrics that `dawr-mj check` evaluates (expectations module)."""

    source: str = ""
    """The file this scenario was read from (set by the loader, not by the file)."""

    @field_validator("compensators")
    @classmethod
    def _unique(cls, v: list) -> list:
        names = [spec.name for spec in v]
        if len(set(names)) != len(names):
            raise ValueError("each compensator may be listed once")
        return v

    @property
    def compensator_names(self) -> list[str]:
        return [spec.name for spec in self.compensators]

    def compensator_spec(self, name: str) -> BaseModel:
        """The listed entry for `name`, or that law with default parameters if not listed."""
        for spec in self.compensators:
            if spec.name == name:
                return spec
        return SPEC_ADAPTER.validate_python(name)

    @property
    def control_period(self) -> float:
        """The controller's period [s]: `controller.period`, or the plant's step."""
        period = self.controller.period
        return self.plant.timestep if period is None else period

    @property
    def release_time(self) -> float | None:
        """t_r [s] for the overshoot: `metrics.release_time`, else the end of the last disturbance,
        else the end of the last move of a minimum-jerk reference (an out-and-back move is judged
        after it comes back), else None (no release: the classical step overshoot)."""
        release = self.metrics.release_time
        if release is None and self.disturbances:
            release = max(d.end for d in self.disturbances)
        if release is None and isinstance(self.reference, MinimumJerkSpec):
            release = max(move.start + move.duration for move in self.reference.moves)
        return release

    @property
    def base_dir(self) -> Path:
        return Path(self.source).parent if self.source else Path.cwd()
