"""Scenario files: the YAML schema, safe loading, `--set` overrides and error reporting.

A scenario is validated into an immutable `Scenario` (pydantic models with `extra="forbid"`, frozen).
Every problem becomes a `Problem` naming the file, the dotted field path, the value and what is
allowed; all problems of a document are reported together in one `ScenarioError`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Hashable
from pathlib import Path
from typing import Annotated, Any, Literal, TypeVar, get_args, get_origin

import yaml
from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    TypeAdapter,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from dawr_mj.control.saturation import SaturationPolicy
from dawr_mj.conventions import METRICS, TWIN
from dawr_mj.errors import Problem, ScenarioError, _show, did_you_mean, did_you_mean_file

M = TypeVar("M", bound=BaseModel)

MAX_FILE_BYTES = 1_000_000
MAX_ALIASES = 64
MAX_NODES = 100_000
"""Nodes (scalars, lists, mappings) a YAML document may expand to, each alias counted as a copy of
what it names: a scenario has a few hundred; the bound keeps validation and messages quick."""
MAX_DEPTH = 64
"""Nesting levels a YAML document may have (a scenario needs about 6)."""

Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Finite = Annotated[float, Field(allow_inf_nan=False)]
PerJoint = Finite | list[Finite]
PerJointPositive = Positive | list[Positive]
PerJointNonNegative = NonNegative | list[NonNegative]
Vector3 = Annotated[list[Finite], Field(min_length=3, max_length=3)]


class _Strict(BaseModel):
    """Unknown keys are refused, and every value must have its field's type: numbers are numbers
    (an integer where a float is asked is one), booleans are booleans, strings are strings;
    nothing is converted (pydantic's lax mode reads `true` as 1 and "100" as 100)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class PayloadSpec(_Strict):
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


class RobotSpec(_Strict):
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


class FrictionSpec(_Strict):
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


class FrictionEstimate(_Strict):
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


class EndEffectorSpec(_Strict):
    """The contact sphere on the robot: the only robot geometry that can touch the wall."""

    body: str
    point: Vector3 = [0.0, 0.0, 0.0]
    """Sphere centre in the body's frame [m]."""
    radius: Positive = 0.01
    """[m]"""


class WallSpec(_Strict):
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


def is_folder_name(name: str) -> bool:
    """Whether `name` is one plain folder name: letters, digits, _, - and ., not starting with a
    dot (so not `.`, `..` or hidden), no separators."""
    return _FOLDER_NAME.fullmatch(name) is not None


def _folder_name(name: str) -> str:
    if not is_folder_name(name):
        raise ValueError("letters, digits, _, - and . (not first): the name of the run's folder, so never "
                         "'.', '..', a hidden name or a path")
    return name


_FOLDER_NAME = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9_.-]*")
RunName = Annotated[str, AfterValidator(_folder_name)]
"""A scenario's or sweep's name: the default output folder is runs/NAME, so it must stay one
folder inside runs/ (no separators, not `.` or `..`, not hidden)."""

SampleCount = Annotated[int, Field(ge=0, le=10_000, strict=True)]
"""A whole number of control samples."""


class VelocitySensingSpec(_Strict):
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


class ForceSensingSpec(_Strict):
    """The wall-force sensor (`plant.wall` needed)."""

    noise: NonNegative = 0.0
    """Standard deviation [N]."""
    delay: SampleCount = 0
    """Control samples."""


class SensingSpec(_Strict):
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


class SaturationSpec(_Strict):
    """How the actuators' limits cut back a torque vector beyond them (dawr_mj.control.saturation)."""

    policy: SaturationPolicy = "clip"
    """`clip`: each joint clamped to its own limit (eq. 1, what MuJoCo's actuators do). `scale`:
    the whole vector u shrunk by the smallest factor s in (0, 1] that brings every joint within
    its limit, sat(u) = s u, s = min(1, min_i limit_i / |u_i|): the direction of u is kept. The
    loop scales u itself before it reaches MuJoCo (or the drives of `actuation:`), so MuJoCo's
    clamp changes nothing; the twin is not saturated either way."""


class PlantSpec(_Strict):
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


class ActuationSpec(_Strict):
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


class GainsSpec(_Strict):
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


class PostureSpec(_Strict):
    """The null-space posture task of a task-space output: qdd_0 = -kp (q - q) - kd qd."""

    kp: PerJointPositive = 25.0
    """[1/s^2] per joint."""
    kd: PerJointPositive = 10.0
    """[1/s] per joint."""
    q: PerJoint | None = None
    """The posture [rad or m] per joint; default: robot.initial_q."""


class TaskSpec(_Strict):
    """Where a task-space output (`task_pose`, `task_force`) sits on the robot (dawr_mj.control.task_space)."""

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


class ControllerSpec(_Strict):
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


class PrefilterSpec(_Strict):
    """Eq. (37): a0 / (s^2 + a1 s + a0), unit DC gain."""

    a1: Positive = 11.4
    a0: Positive = 130.0


class ReferenceSpec(_Strict):
    """The paper's step through the prefilter of eq. (37)."""

    kind: Literal["prefiltered_step"] = "prefiltered_step"
    step: PerJoint
    """r: the step's size per output, from the output's initial value [m, rad or N]."""
    prefilter: PrefilterSpec = PrefilterSpec()


class MoveSpec(_Strict):
    """One rest-to-rest minimum-jerk move over [start, start + duration]."""

    to: PerJoint
    """Target per output, as an offset from the initial value [m, rad or N]."""
    start: NonNegative
    duration: Positive


class MinimumJerkSpec(_Strict):
    """Minimum-jerk moves, one after the other; the output holds still between them."""

    kind: Literal["minimum_jerk"]
    moves: Annotated[list[MoveSpec], Field(min_length=1)]

    @field_validator("moves")
    @classmethod
    def _sequential(cls, moves: list[MoveSpec]) -> list[MoveSpec]:
        for i in range(1, len(moves)):
            before, move = moves[i - 1], moves[i]
            if move.start < before.start + before.duration - 1e-12:
                raise ValueError(
                    f"move {i} starts at {move.start} s, before move {i - 1} ends at "
                    f"{before.start + before.duration} s"
                )
        return moves


class SinusoidSpec(_Strict):
    """y_d = y0 + offset + amplitude sin(2 pi frequency t + phase), per output."""

    kind: Literal["sinusoid"]
    amplitude: PerJoint
    """[m, rad or N]"""
    frequency: PerJointPositive
    """[Hz]"""
    phase: PerJoint = 0.0
    """[rad]"""
    offset: PerJoint = 0.0
    """[m, rad or N]"""


def _kind(default: str):
    def kind(value: Any) -> str | None:
        if isinstance(value, dict):
            return value.get("kind", default)
        return getattr(value, "kind", default)

    return kind


AnyReference = Annotated[
    Annotated[ReferenceSpec, Tag("prefiltered_step")]
    | Annotated[MinimumJerkSpec, Tag("minimum_jerk")]
    | Annotated[SinusoidSpec, Tag("sinusoid")],
    Discriminator(_kind("prefiltered_step")),
]


class _Window(_Strict):
    """A time window [start, end) [s]."""

    start: NonNegative
    end: Positive

    @field_validator("end")
    @classmethod
    def _ordered(cls, end: float, info: ValidationInfo) -> float:
        # a field validator (not a model one) so that the error names `end`
        start = info.data.get("start")
        if start is not None and end <= start:
            raise ValueError(f"end ({end}) must be after start ({start})")
        return end


class DisturbanceSpec(_Window):
    """A generalised force d of eq. (1) on one joint over [start, end).

    Eq. (1) puts d on the left, `M qdd + ... + d = sat(u) - F`: a positive value pushes the joint
    towards negative q (against the paper's positive step).
    """

    kind: Literal["joint_force"] = "joint_force"
    joint: str
    value: Finite
    """[N or N m]"""


class EndEffectorWrenchSpec(_Window):
    """A push on the arm: a wrench in the world frame at a point of a link, over [start, end).

    Unlike `joint_force` (which gives d itself), this is the force the person exerts on the robot;
    MuJoCo applies J(q)^T [force; torque] at the point, so eq. (1)'s d = -J^T [force; torque].
    """

    kind: Literal["ee_wrench"]
    body: str | None = None
    """The link pushed; default: the registered robot's end effector."""
    point: Vector3 = [0.0, 0.0, 0.0]
    """Where the force acts, in the link's frame [m]."""
    force: Vector3
    """[N], world frame."""
    torque: Vector3 = [0.0, 0.0, 0.0]
    """[N m], world frame."""


AnyDisturbance = Annotated[
    Annotated[DisturbanceSpec, Tag("joint_force")] | Annotated[EndEffectorWrenchSpec, Tag("ee_wrench")],
    Discriminator(_kind("joint_force")),
]

_KIND_MODELS = {
    "prefiltered_step": ReferenceSpec,
    "minimum_jerk": MinimumJerkSpec,
    "sinusoid": SinusoidSpec,
    "joint_force": DisturbanceSpec,
    "ee_wrench": EndEffectorWrenchSpec,
}


class ModelSpec(_Strict):
    """The controller's model: Pinocchio from the plant's URDF, deliberately perturbed if asked."""

    mass_scale: Positive = 1.0
    """Factor on every link's mass and rotational inertia in the model (not the plant)."""
    friction_scale: NonNegative = 1.0
    """Factor on the controller's friction estimate (eq. 4's f_c and sigma_2)."""
    parity_tolerance: Positive = 1e-8
    """Largest |difference| of M, C qd, G between the unperturbed model and MuJoCo [N m] allowed."""


class MetricsSpec(_Strict):
    settling_band: Positive | None = None
    """Half-width of the settling band in output units; default 2 % of the largest |step|."""
    release_time: NonNegative | None = None
    """t_r for the overshoot; default: the end of the last disturbance."""


CompensatorName = Literal["none", "daw", "conditional", "backcalc", "clamp", "mraw"]


def _named(value: Any) -> Any:
    """A bare name in the `compensators` list stands for a mapping with no parameters."""
    if isinstance(value, str):
        return {"name": value}
    if isinstance(value, dict):
        return value
    raise ValueError(
        "a compensator name or a mapping such as {name: backcalc, tracking_time: 0.1}"
    )


class NoneSpec(_Strict):
    """No anti-windup: the integrator runs on."""

    name: Literal["none"]


class DawSpec(_Strict):
    """The paper's compensator, eq. (18)."""

    name: Literal["daw"]


class ConditionalSpec(_Strict):
    """Conditional integration: hold x_c while integrating e would deepen the saturation."""

    name: Literal["conditional"]


class BackcalcSpec(_Strict):
    """Back-calculation (tracking) anti-windup."""

    name: Literal["backcalc"]
    tracking_time: PerJointPositive | None = None
    """T_t [s] per output; default sqrt(kd / ki) (= sqrt(T_i T_d))."""


class ClampSpec(_Strict):
    """The integrator state clamped to [-limit, limit] per output."""

    name: Literal["clamp"]
    limit: PerJointPositive | None = None
    """[output units x s]; default: the x_c whose integral term alone demands the actuator limit."""


class MrawSpec(_Strict):
    """Model-recovery anti-windup: a copy of the arm driven by the withheld force, with a PD
    stabiliser of its own (compensators.mraw)."""

    name: Literal["mraw"]
    natural_frequency: PerJointPositive | None = None
    """The stabiliser's omega [rad/s] per output; default sqrt(kp) (the controller's own)."""
    damping: PerJointPositive | None = None
    """The stabiliser's zeta per output; default 1 (critically damped)."""


class PluginSpec(BaseModel):
    """A law from outside the package (compensators.registry): a registered or installed name, or
    `class: MODULE:ATTRIBUTE`; every other key is one of the law's parameters, a number or one per
    output, which its `from_params` checks when the run is built (as the built-ins' are).

    Validating the entry imports the class (a `class:` module runs its code) and registers it.
    """

    model_config = ConfigDict(extra="allow", frozen=True, populate_by_name=True, strict=True)
    __pydantic_extra__: dict[str, PerJoint] = Field(init=False)

    name: Annotated[str, Field(pattern=r"^[A-Za-z][A-Za-z0-9_]*$")]
    law_class: Annotated[str | None, Field(alias="class")] = None
    """`MODULE:ATTRIBUTE` of a `Compensator` subclass; None: the name is registered or installed."""

    @field_validator("law_class")
    @classmethod
    def _importable(cls, path: str | None, info: ValidationInfo) -> str | None:
        name = info.data.get("name")
        if path is not None and name is not None:
            from dawr_mj.compensators.registry import resolve_law

            resolve_law(name, path)
        return path

    @model_validator(mode="after")
    def _installed(self) -> PluginSpec:
        if self.law_class is None:
            from dawr_mj.compensators.registry import resolve_law

            resolve_law(self.name)
        return self


_BUILTIN_NAMES = get_args(CompensatorName)
_PLUGIN = "plugin"
"""The tag of `PluginSpec` among the compensators' specs."""


def _law_tag(value: Any) -> str | None:
    """Which spec an entry is: a built-in's by name; `PluginSpec` for a `class:` entry or a
    registered or installed name; any other name is returned as is (an unknown tag, reported as
    such)."""
    if isinstance(value, PluginSpec) or (isinstance(value, dict) and "class" in value):
        return _PLUGIN
    name = value.get("name") if isinstance(value, dict) else getattr(value, "name", None)
    if name is None or name in _BUILTIN_NAMES:
        return name
    if not isinstance(name, str):
        return _show(name)
    return _PLUGIN if name in _law_names() else name


def _law_names() -> list[str]:
    """Built-in, registered and installed names; compensators.registry is imported only when a
    scenario names a law that is not built in."""
    from dawr_mj.compensators.registry import known_names

    return known_names()


CompensatorSpec = Annotated[
    Annotated[
        Annotated[NoneSpec, Tag("none")]
        | Annotated[DawSpec, Tag("daw")]
        | Annotated[ConditionalSpec, Tag("conditional")]
        | Annotated[BackcalcSpec, Tag("backcalc")]
        | Annotated[ClampSpec, Tag("clamp")]
        | Annotated[MrawSpec, Tag("mraw")]
        | Annotated[PluginSpec, Tag(_PLUGIN)],
        Discriminator(_law_tag),
    ],
    BeforeValidator(_named),
]
_SPEC_ADAPTER: TypeAdapter = TypeAdapter(CompensatorSpec)
_SPEC_MODELS = {
    cls.model_fields["name"].annotation.__args__[0]: cls
    for cls in (NoneSpec, DawSpec, ConditionalSpec, BackcalcSpec, ClampSpec, MrawSpec)
}
_SPEC_TAGS = tuple(_SPEC_MODELS)
_TAGGED_MODELS = {**_KIND_MODELS, **_SPEC_MODELS, _PLUGIN: PluginSpec}
"""Every tag a discriminated union may put in an error location, and the model it names."""

MetricName = Literal[*METRICS]
"""The metrics an `expect:` block may bound (the metrics module's METRICS)."""


class JointBound(_Strict):
    """Bounds on one metric of one compensator; see `Bound`."""

    max: Finite | None = None
    min: Finite | None = None
    relative_to: str | None = None
    """Another compensator of the scenario, or `unsaturated` (the twin)."""
    max_ratio: NonNegative | None = None
    min_ratio: NonNegative | None = None

    @model_validator(mode="after")
    def _consistent(self) -> JointBound:
        ratios = self.max_ratio is not None or self.min_ratio is not None
        if ratios != (self.relative_to is not None):
            raise ValueError("'relative_to' and 'max_ratio'/'min_ratio' go together")
        for low, high in (("min", "max"), ("min_ratio", "max_ratio")):
            lo, hi = getattr(self, low), getattr(self, high)
            if lo is not None and hi is not None and lo > hi:
                raise ValueError(f"{low} ({lo}) must not exceed {high} ({hi})")
        if not self._has_bounds():
            raise ValueError(self._empty_message())
        return self

    def _has_bounds(self) -> bool:
        return any(getattr(self, k) is not None for k in ("max", "min", "max_ratio", "min_ratio"))

    def _empty_message(self) -> str:
        return "give at least one of max, min, max_ratio, min_ratio (with relative_to)"


class Bound(JointBound):
    """What a metric must satisfy (expectations module).

    `max`/`min` bound the value; `relative_to: OTHER` with `max_ratio`/`min_ratio` bound
    value / OTHER's value. With several outputs the bounds hold for every output (the worst one
    is reported); `joints: {NAME: {...}}` adds bounds for single outputs.
    """

    joints: dict[str, JointBound] = {}

    def _has_bounds(self) -> bool:
        return bool(self.joints) or super()._has_bounds()

    def _empty_message(self) -> str:
        return super()._empty_message()[:-1] + ", or joints: {NAME: {...}})"


Expectations = dict[str, dict[MetricName, Bound]]
"""`expect:` compensator -> metric -> bound."""


class Scenario(_Strict):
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
        return _SPEC_ADAPTER.validate_python(name)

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


# --------------------------------------------------------------------------------------------
# Loading


class _LimitedLoader(yaml.SafeLoader):
    """SafeLoader that refuses what no scenario needs and what could exhaust the machine: many
    aliases, documents that expand past MAX_NODES nodes (an alias is a full copy of what it names,
    so a few nested ones make an expansion bomb), recursive anchors, deep nesting (PyYAML composes
    recursively), duplicate keys (PyYAML keeps the last silently, so a file would not mean what it
    reads as) and merge keys (`<<`, whose merged keys override silently).

    Plain scalars are read by YAML 1.2's core schema (`_CORE_SCHEMA`), not PyYAML's YAML 1.1: only
    true/false are booleans (`off` is the string 'off'), `1e-3` is a number, `1:30` is a string.
    """

    yaml_implicit_resolvers: dict = {}  # none of PyYAML's YAML 1.1 ones: the core schema's are added below

    def __init__(self, stream: Any):
        super().__init__(stream)
        self._aliases = 0
        self._depth = 0
        self._sizes: dict[yaml.Node, int] = {}
        """Each composed node's expanded size: itself and everything below it, aliases expanded."""

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            alias = self.peek_event()
            self._aliases += 1
            if self._aliases > MAX_ALIASES:
                raise _marked(f"more than {MAX_ALIASES} aliases: refused", alias.start_mark)
            target = self.anchors.get(alias.anchor)
            if target is not None and target not in self._sizes:  # still being composed
                raise _marked(f"the alias *{alias.anchor} is inside its own anchor (a recursive "
                              "document): refused", alias.start_mark)
            return super().compose_node(parent, index)  # the target, already counted
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise _marked(f"nesting deeper than {MAX_DEPTH} levels: refused",
                              self.peek_event().start_mark)
            node = super().compose_node(parent, index)
        finally:
            self._depth -= 1
        self._sizes[node] = size = 1 + sum(self._sizes[child] for child in _children(node))
        if size > MAX_NODES:
            raise _marked(f"this value expands to more than {MAX_NODES} nodes, each alias counted as a "
                          "copy of what it names: refused", node.start_mark)
        return node

    def construct_mapping(self, node: Any, deep: bool = False) -> dict:
        seen = set()
        for key_node, _ in node.value:
            if key_node.tag == _MERGE_TAG:
                raise _marked("merge keys (<<) are not supported: write the keys out", key_node.start_mark)
            key = self.construct_object(key_node, deep=True)
            if isinstance(key, Hashable) and key in seen:
                raise _marked(f"duplicate key {key!r}", key_node.start_mark)
            if isinstance(key, Hashable):
                seen.add(key)
        return super().construct_mapping(node, deep=deep)

    def construct_core_scalar(self, node: Any) -> Any:
        """A bool, int or null scalar (plain, or tagged explicitly) as YAML 1.2's core schema reads it."""
        text = self.construct_scalar(node)
        kind = node.tag.rsplit(":", 1)[-1]
        if not _CORE_SCHEMA[kind].fullmatch(text):
            raise yaml.constructor.ConstructorError(
                None, None, f"{text!r} is not a YAML 1.2 {_CORE_NAMES[kind]}", node.start_mark)
        if kind == "bool":
            return text.lower() == "true"
        if kind == "null":
            return None
        base = {"0o": 8, "0x": 16}.get(text[:2], 10)
        try:
            return int(text[2:] if base != 10 else text, base)
        except ValueError:  # more digits than Python converts (sys.get_int_max_str_digits)
            raise yaml.constructor.ConstructorError(
                None, None, f"an integer of {len(text)} digits is too long", node.start_mark) from None


_MERGE_TAG = "tag:yaml.org,2002:merge"
_CORE_SCHEMA = {
    "null": re.compile(r"null|Null|NULL|~|"),
    "bool": re.compile(r"true|True|TRUE|false|False|FALSE"),
    "int": re.compile(r"[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+"),
    "float": re.compile(r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?"
                        r"|[-+]?\.(inf|Inf|INF)|\.(nan|NaN|NAN)"),
}
"""The plain scalars YAML 1.2's core schema resolves (its section 10.3.2); anything else is a string."""
_CORE_NAMES = {"null": "null", "bool": "boolean (true or false)", "int": "integer"}

_FIRST_CHARACTERS = {"null": [*"~nN", ""], "bool": [*"tTfF"], "int": [*"-+0123456789"],
                     "float": [*"-+.0123456789"]}
"""The characters a plain scalar of each kind may start with ("": the empty scalar), for PyYAML's lookup."""

for _kind, _pattern in _CORE_SCHEMA.items():
    _tag = f"tag:yaml.org,2002:{_kind}"
    _whole = re.compile(f"^(?:{_pattern.pattern})$")
    _LimitedLoader.add_implicit_resolver(_tag, _whole, _FIRST_CHARACTERS[_kind])
    if _kind != "float":  # PyYAML's float constructor reads 1.2's floats as they are
        _LimitedLoader.add_constructor(_tag, _LimitedLoader.construct_core_scalar)
_LimitedLoader.add_implicit_resolver(_MERGE_TAG, re.compile(r"^<<$"), ["<"])  # to refuse it by name


class _CoreDumper(yaml.SafeDumper):
    """SafeDumper that quotes every string `_LimitedLoader` would read as something else (`1e3`,
    `0o17`; PyYAML's own resolvers know only YAML 1.1's), so that what it writes reads back as it was."""

    yaml_implicit_resolvers = _LimitedLoader.yaml_implicit_resolvers


def dump_yaml(value: Any, **options: Any) -> str:
    """`value` as YAML that `read_yaml` and `--set` read back equal (`yaml.dump`'s options)."""
    return yaml.dump(value, Dumper=_CoreDumper, **options)


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.MappingNode):
        return [part for pair in node.value for part in pair]
    return node.value if isinstance(node, yaml.SequenceNode) else []


def _marked(problem: str, mark: Any) -> yaml.MarkedYAMLError:
    return yaml.MarkedYAMLError(problem=problem, problem_mark=mark)


def _parse_yaml(text: str) -> Any:
    return yaml.load(text, Loader=_LimitedLoader)  # noqa: S506 - a SafeLoader subclass


def read_yaml(path: str | Path, *, what: str = "scenario file") -> Any:
    """Read one YAML document safely; every failure is a `ScenarioError` naming the file.

    `what` names the document in the messages: "no such scenario file (did you mean ...?)".
    """
    path = Path(path)
    name = str(path)

    def refused(value: str, allowed: str) -> ScenarioError:
        return ScenarioError([Problem(name, "", value, allowed)])

    if path.is_dir():
        raise refused(name, f"a folder, not a {what}")
    if path.exists() and not path.is_file():  # a FIFO or a device could block or never end
        raise refused(name, "not a regular file (a pipe, socket or device)")
    if not path.is_file():
        raise refused(name, f"no such {what}{did_you_mean_file(path)}")
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise refused(f"{size} bytes", f"a scenario file must be under {MAX_FILE_BYTES} bytes")
        text = path.read_text(encoding="utf-8")
        if "\0" in text:
            raise refused("binary data", "a UTF-8 YAML text file (this one holds NUL bytes)")
        return _parse_yaml(text)
    except UnicodeDecodeError as exc:
        raise refused("binary data", f"a UTF-8 YAML file ({exc.reason})") from None
    except OSError as exc:
        raise refused(name, f"not readable ({exc.strerror or exc})") from None
    except yaml.YAMLError as exc:
        raise ScenarioError([_yaml_problem(name, "", exc)]) from None


def _yaml_problem(file: str, field: str, exc: yaml.YAMLError) -> Problem:
    mark = getattr(exc, "problem_mark", None)
    where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "document"
    reason = getattr(exc, "problem", None) or str(exc)
    if "tag:yaml.org,2002:python/" in reason:
        reason = "Python tags (!!python/...) are refused: a scenario is data, never code"
    return Problem(file, field, where, f"valid YAML ({reason})")


def apply_overrides(doc: Any, overrides: list[str], *, file: str = "") -> Any:
    """Apply `a.b.c=value` overrides (value parsed as YAML) to a plain document, in order."""
    for item in overrides:
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise ScenarioError([Problem(file, "--set", item, "use the form key.path=value")])
        try:
            value = _parse_yaml(raw)
        except yaml.YAMLError as exc:
            raise ScenarioError([_yaml_problem(file, key, exc)]) from None
        if not isinstance(doc, dict):
            raise ScenarioError([Problem(file, "", type(doc).__name__, "a mapping at the top level")])
        node: Any = doc
        parts = key.split(".")
        for depth, part in enumerate(parts[:-1]):
            node = _child(node, part, file, ".".join(parts[: depth + 1]), create=True)
        last = parts[-1]
        if isinstance(node, list):
            index = _index(node, last, file, key)
            node[index] = value
        elif isinstance(node, dict):
            node[last] = value
        else:
            parent = ".".join(parts[:-1])
            raise ScenarioError([Problem(file, parent, node, f"a mapping or list to set '{last}' in")])
    return doc


def _child(node: Any, part: str, file: str, path: str, *, create: bool) -> Any:
    if isinstance(node, list):
        return node[_index(node, part, file, path)]
    if isinstance(node, dict):
        if part not in node or node[part] is None:
            if not create:
                raise KeyError(part)
            node[part] = {}
        return node[part]
    raise ScenarioError([Problem(file, path, node, "a mapping or list to descend into")])


def _index(node: list, part: str, file: str, path: str) -> int:
    """`part` as a position in `node`: ASCII digits only (int() would also take -1, +1, 1_0, ' 1')."""
    if re.fullmatch(r"[0-9]+", part) and int(part) < len(node):
        return int(part)
    allowed = f"an index from 0 to {len(node) - 1}" if node else "no index: the list is empty"
    raise ScenarioError([Problem(file, path, part, allowed)])


def python_values(value: Any, depth: int = 0) -> Any:
    """`value` with numpy scalars and arrays as the Python numbers, booleans and lists they hold,
    and tuples as lists: what a document built in Python may hold where YAML gives an int, a
    float, a bool or a list. The types stay what they are (an `np.bool_` is a boolean, refused
    where a number is asked); past MAX_DEPTH levels values are left for validation to refuse."""
    if depth > MAX_DEPTH:
        return value
    if isinstance(value, dict):
        return {key: python_values(item, depth + 1) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [python_values(item, depth + 1) for item in value]
    if type(value).__module__ == "numpy" and hasattr(value, "tolist"):  # np.float64(1), np.array([1, 2])
        return python_values(value.tolist(), depth + 1)
    return value


def validate_document(model: type[M], doc: Any, *, file: str, what: str, tidy=None) -> M:
    """Validate a plain document into `model` (which has a `source` field the loader fills in).

    `tidy` may rewrite each Problem (e.g. to name a field the way its document spells it).
    """
    if not isinstance(doc, dict):
        raise ScenarioError([Problem(file, "", type(doc).__name__, f"a mapping of {what} fields")])
    if "source" in doc:
        raise ScenarioError([Problem(file, "source", doc["source"], "no such field; the loader sets it")])
    doc = python_values(doc)
    try:
        return model.model_validate({**doc, "source": file})
    except ValidationError as exc:
        problems = problems_from_validation(exc, file, model)
        raise ScenarioError([tidy(p) for p in problems] if tidy else problems) from None


def load_scenario(path: str | Path, overrides: list[str] | None = None) -> Scenario:
    """Read, override and validate a scenario file.

    overrides: `key.path=value` lines as `dawr-mj run --set` takes them (value parsed as YAML,
    e.g. `"duration=5.0"`, `"disturbances.0.value=80"`), applied in order before validation.
    Raises `ScenarioError` listing every problem (file, field path, value, what is allowed).
    """
    doc = read_yaml(path)
    return validate_scenario(doc, file=str(path), overrides=overrides)


def validate_scenario(doc: Any, *, file: str = "", overrides: list[str] | None = None) -> Scenario:
    """Validate a plain document (after applying `overrides`) into a `Scenario`.

    doc: the scenario as nested dicts and lists, as the YAML file would hold it; `file` is the
    name problems are reported under and the folder a relative `robot.urdf` is read from.
    overrides: as `load_scenario`'s. Raises `ScenarioError` with one `Problem` per invalid field.
    """
    if overrides:
        doc = apply_overrides(doc, list(overrides), file=file)
    scenario = validate_document(Scenario, doc, file=file, what="scenario")
    problems = consistency_problems(scenario) + expectation_problems(scenario)
    if problems:
        raise ScenarioError(problems)
    return scenario


def control_steps(period: float, timestep: float) -> int | None:
    """period / timestep when it is a whole number >= 1 (to a relative 1e-9), else None."""
    ratio = period / timestep
    whole = round(ratio) if math.isfinite(ratio) else 0
    return int(whole) if whole >= 1 and abs(ratio - whole) <= 1e-9 * whole else None


def consistency_problems(scenario: Scenario) -> list[Problem]:
    """Checks that relate fields to each other; each Problem names the field to change.

    They run after the schema (which cannot locate an error of a whole-document validator more
    precisely than the document) and report together with `expectation_problems`.
    """
    file, problems = scenario.source, []
    for i, d in enumerate(scenario.disturbances):
        if d.end > scenario.duration + 1e-12:
            problems.append(Problem(
                file, f"disturbances.{i}.end", d.end,
                f"the window [{d.start}, {d.end}) must end within the run's duration {scenario.duration} s",
            ))
    if scenario.controller.output == "force" and scenario.plant.wall is None:
        problems.append(Problem(
            file, "controller.output", "force", "'force' needs a plant.wall to press on; or 'position'"
        ))
    if scenario.sensing.wall_force != ForceSensingSpec() and scenario.plant.wall is None:
        problems.append(Problem(
            file, "sensing.wall_force", scenario.sensing.wall_force.model_dump(),
            "a wall-force sensor needs a plant.wall; or leave sensing.wall_force out",
        ))
    problems += _task_problems(scenario)
    period, timestep = scenario.controller.period, scenario.plant.timestep
    steps = scenario.duration / timestep
    if steps < 2 and round(steps) < 2:  # compared before round(): the ratio may overflow to inf
        problems.append(Problem(
            file, "duration", scenario.duration,
            f"at least two plant steps: >= {2 * timestep:g} s at plant.timestep {timestep:g} s",
        ))
    if period is not None and control_steps(period, timestep) is None:
        # dm_control's rule and wording: the controller acts on whole physics steps
        problems.append(Problem(
            file, "controller.period", period,
            "Control period should be an integer multiple of the physics step: "
            f"got {period:g} and {timestep:g} (plant.timestep)",
        ))
    elif period is not None and period != timestep and getattr(scenario.controller.task, "discrete", False):
        # its Newton step and secant excess are exact for a command applied over one plant step
        problems.append(Problem(
            file, "controller.period", period,
            f"plant.timestep ({timestep:g}) with controller.task.discrete, whose exact discrete form "
            "acts on every plant step; or discrete: false",
        ))
    return problems


def _task_problems(scenario: Scenario) -> list[Problem]:
    """`controller.task` against `controller.output` and the wall (dawr_mj.control.task_space)."""
    file, kind, task = scenario.source, scenario.controller.output, scenario.controller.task
    if not kind.startswith("task_"):
        if task is None:
            return []
        return [Problem(
            file, "controller.task", task.model_dump(),
            "nothing here: controller.task belongs to the task-space outputs (task_pose, "
            f"task_force), and controller.output is '{kind}'",
        )]
    if kind != "task_force":
        return []
    task = task or TaskSpec()
    wall, problems = scenario.plant.wall, []
    if wall is None:
        problems.append(Problem(
            file, "plant.wall", None, "a wall to press on: controller.output 'task_force' needs one"
        ))
    else:
        sphere = wall.end_effector
        # the point defaults to the sphere's centre on the sphere's body; closeness as np.allclose's
        elsewhere = (task.body or sphere.body) != sphere.body
        moved = task.point is not None and not all(
            abs(a - b) <= 1e-8 + 1e-5 * abs(b) for a, b in zip(task.point, sphere.point, strict=True)
        )
        if elsewhere or moved:
            problems.append(Problem(
                file, "controller.task", task.model_dump(exclude={"posture"}),
                f"for 'task_force' the controlled point is the wall's contact sphere "
                f"({sphere.body} at {sphere.point}): leave body and point out",
            ))
    if task.discrete:
        problems.append(Problem(
            file, "controller.task.discrete", True,
            "false for 'task_force' (the exact discrete form needs an output computed from q, and "
            "the force is measured); it is for 'task_pose'",
        ))
    return problems


TWIN_NAME = TWIN
"""What `expect:` calls the unsaturated twin: the loop's row label."""


def expectation_problems(scenario: Scenario, runs: list[str] | None = None) -> list[Problem]:
    """Compensators that `expect:` names (as subject or `relative_to`) but that are not in `runs`.

    At load time `runs` is every known law, so only unknown names are errors (a `--set` that
    drops a compensator leaves `run` usable); `dawr-mj check` passes the scenario's own list.
    """
    known = runs is None
    names = [*_BUILTIN_NAMES, *(n for n in scenario.compensator_names if n not in _BUILTIN_NAMES)]
    if known and not set(scenario.expect) <= {*names, TWIN_NAME}:
        names += [n for n in _law_names() if n not in names]
    names = names if known else runs
    whose = "known" if known else "scenario's"
    allowed = f"one of the {whose} compensators ({', '.join(names)}) or '{TWIN_NAME}' (the twin)"
    other = "another" + allowed[3:]
    choices = [*names, TWIN_NAME]
    problems = []
    for comp, metrics in scenario.expect.items():
        if comp not in choices:
            hint = did_you_mean(comp, choices)
            problems.append(Problem(scenario.source, f"expect.{comp}", comp, allowed + hint))
            continue
        for metric, bound in metrics.items():
            for path, b in [(f"expect.{comp}.{metric}", bound)] + [
                (f"expect.{comp}.{metric}.joints.{j}", jb) for j, jb in bound.joints.items()
            ]:
                ref = b.relative_to
                if ref is not None and (ref == comp or ref not in choices):
                    hint = did_you_mean(ref, [c for c in choices if c != comp])
                    problems.append(Problem(scenario.source, f"{path}.relative_to", ref, other + hint))
    return problems


def problems_from_validation(exc: ValidationError, file: str, root: type[BaseModel]) -> list[Problem]:
    """Turn pydantic's errors into our Problems, one per error, with a suggestion for typos."""
    return [problem for problem, _ in classified_problems(exc, file, root)]


def classified_problems(exc: ValidationError, file: str, root: type[BaseModel]) -> list[tuple[Problem, str]]:
    """`problems_from_validation`'s Problems, each with pydantic's error type (`float_type`,
    `greater_than`, ...): `is_wrong_type` tells a value of the wrong type from a wrong value."""
    problems = []
    for err in exc.errors(include_url=False):
        raw = [str(p) for p in err["loc"] if str(p) != "[key]"]  # a bad mapping key: the key is the path
        kind = err["type"]
        # pydantic reports unions as one error per member: `_walk` drops the member tags; an
        # unknown key is the last part whatever it is named (a key may be called `str` too)
        last = raw[-1:] if kind == "extra_forbidden" else []
        parents = [p for p in raw[: len(raw) - len(last)] if not _is_type_tag(p)]
        loc = _walk(root, parents)[0] + last
        field = ".".join(loc)
        value = err.get("input")
        if kind == "extra_forbidden":
            allowed = _allowed_keys(root, parents)
            message = f"unknown field{did_you_mean(loc[-1], allowed)}; allowed: {', '.join(sorted(allowed))}"
        elif kind == "missing":
            value = "nothing"
            message = "this field is required"
        elif kind in ("union_tag_invalid", "union_tag_not_found"):
            ctx = err.get("ctx", {})
            value = ctx.get("tag", value)
            if loc and loc[0] == "compensators":
                names = _law_names()
                hint = did_you_mean(value, names)
                message = (f"a compensator name, one of: {', '.join(names)}{hint}, or a mapping "
                           "{name: NAME, class: MODULE:ATTRIBUTE} for a law of your own")
            else:
                message = f"unknown kind; allowed: {ctx.get('expected_tags', '').replace(chr(39), '')}"
                field = f"{field}.kind"
        elif kind == "literal_error":  # pydantic's "input should be 'a', 'b' or 'c'"
            expected = re.findall(r"'([^']*)'", err.get("ctx", {}).get("expected", ""))
            message = _message(err) + did_you_mean(value, expected)
        else:
            message = _message(err)
        problems.append((Problem(file, field, value, message), kind))
    return _dedupe(problems)


def is_wrong_type(kind: str) -> bool:
    """Whether pydantic's error type `kind` says the value is not of the field's type."""
    return kind in _EXPECTED_TYPES


def wrong_type_problems(doc: dict, *, file: str, under: str) -> list[Problem]:
    """The problems of `doc` as a scenario that are values of the wrong type at the dotted field
    `under` or inside it (a `true` for a number); wrong values of the right type are not among them."""
    try:
        Scenario.model_validate({**doc, "source": file})
    except ValidationError as exc:
        return [p for p, kind in classified_problems(exc, file, Scenario)
                if is_wrong_type(kind) and (p.field == under or p.field.startswith(under + "."))]
    return []


def _is_type_tag(part: str) -> bool:
    """pydantic's names for the members of a plain union (`float`, `list[float]`, ...)."""
    return part in {"float", "list[float]", "str", "int", "bool"} or part.startswith(
        ("list[", "function-", "constrained-", "tagged-union")
    )


def _message(err: dict) -> str:
    if err["type"] in _EXPECTED_TYPES:
        return _type_message(err["type"], err.get("input"))
    msg = err["msg"]
    msg = msg.replace("Value error, ", "")
    replacements = {
        "finite_number": "must be a finite number (not NaN or infinity)",
    }
    return replacements.get(err["type"], msg[:1].lower() + msg[1:])


_EXPECTED_TYPES = {
    "float_type": "a number",
    "int_type": "an integer",
    "bool_type": "a boolean: true or false",
    "string_type": "a string",
    "list_type": "a list",
    "dict_type": "a mapping",
    "model_type": "a mapping",
}
"""What a field of each kind takes, by pydantic's strict-mode error type."""


_YAML_11_BOOLEANS = ("yes", "no", "on", "off", "y", "n")
"""Words YAML 1.1 (PyYAML's SafeLoader) reads as booleans, strings to the loader."""


def _type_message(kind: str, value: Any) -> str:
    """What the field takes, and why the value is not that when YAML makes it look alike."""
    expected = _EXPECTED_TYPES[kind]
    if kind in ("float_type", "int_type"):
        if isinstance(value, bool):
            return f"{expected} (a boolean is not a number)"
        if isinstance(value, str):
            return f"{expected} (a string is not a number: write it without quotes)"
        if kind == "int_type" and isinstance(value, float) and value.is_integer():
            return f"{expected} (written without a decimal point)"
    if kind == "string_type" and isinstance(value, (bool, int, float)):
        read_as = "a boolean" if isinstance(value, bool) else "a number"
        return f"{expected} (unquoted, {_show(value)} is {read_as}: put it in quotes)"
    if kind == "bool_type" and isinstance(value, str) and value.lower() in _YAML_11_BOOLEANS:
        return f"{expected} (as in YAML 1.2, {value} is a string)"
    return expected


def _dedupe(problems: list[tuple[Problem, str]]) -> list[tuple[Problem, str]]:
    """One Problem per field. Several union members fail for one field: keep the first
    explanation; and where one member refused the value's type (`mismatched`: a list is not a
    number) while another looked inside it, keep only the inner, more precise, problems."""
    seen: dict[str, tuple[Problem, str]] = {}
    for problem, kind in problems:
        seen.setdefault(problem.field, (problem, kind))
    mismatched = {p.field for p, kind in problems if kind.endswith(("_type", "_parsing"))}
    inner = {f for f in seen for g in seen if g.startswith(f + ".")} if len(seen) > 1 else set()
    return [pair for f, pair in seen.items() if not (f in inner and f in mismatched)]


def _allowed_keys(root: type[BaseModel], loc: list[str]) -> list[str]:
    model = _walk(root, loc)[1]
    keys = list(model.model_fields) if model is not None else []
    return [k for k in keys if k != "source"]


def _walk(root: type[BaseModel], loc: list[str]) -> tuple[list[str], Any]:
    """Follow an error location through the schema: (the path without union-member tags, the
    model it ends in, or None). Mapping keys (e.g. `expect.daw`) and list indices are skipped."""
    models: list[Any] = [root]
    keys = 0
    clean = []
    for part in loc:
        if keys:
            keys -= 1
        elif part.isdigit():
            pass
        elif part in _TAGGED_MODELS and _TAGGED_MODELS[part] in models:
            # a discriminated union names the member its tag chose; the member is the model
            models = [_TAGGED_MODELS[part]]
            continue
        else:
            field = next((m.model_fields[part] for m in models if part in m.model_fields), None)
            models, keys = ([], 0) if field is None else field_models(field.annotation)
        clean.append(part)
    return clean, models[0] if len(models) == 1 else None


def field_models(annotation: Any) -> tuple[list[Any], int]:
    """The models a field's value may be, and how many mapping levels lie in between."""
    depth = 0
    while get_origin(annotation) is dict:
        annotation = get_args(annotation)[1]
        depth += 1
    return _models_in(annotation), depth


def _models_in(annotation: Any) -> list[Any]:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    return [m for arg in getattr(annotation, "__args__", ()) or () for m in _models_in(arg)]
