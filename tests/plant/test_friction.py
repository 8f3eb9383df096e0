import mujoco
import numpy as np
import pytest

from dawr_mj.plant.friction import CoulombViscous, LuGre, MujocoJointFriction, NoFriction
from dawr_mj.plant.mujoco_plant import PlantDescription, compile_plant
from dawr_mj.robot.registry import known_robots


def _lugre(n=1, **kw):
    p = dict(coulomb=1.0, stiction=1.5, stribeck_velocity=0.01, stiffness=1e4, damping=10.0, viscous=0.5)
    p.update(kw)
    return LuGre(
        *(
            np.full(n, float(p[k]))
            for k in ("coulomb", "stiction", "stribeck_velocity", "stiffness", "damping", "viscous")
        )
    )


def test_eq4_has_sgn_zero_equal_zero_and_scales():
    law = CoulombViscous(np.array([2.0, 1.0]), np.array([0.5, 0.0]))
    np.testing.assert_array_equal(law.force(np.array([0.0, -3.0])), [0.0, -1.0])
    np.testing.assert_array_equal(law.scaled(0.5).force(np.array([1.0, 1.0])), [1.25, 0.5])
    F, z = law.plant_force(np.array([1.0, 1.0]), law.initial_state(2), 1e-3)
    assert z.size == 0 and F.tolist() == [2.5, 1.0]
    assert NoFriction().force(np.ones(3)).tolist() == [0.0] * 3


@pytest.mark.parametrize("qd", [-0.3, -0.004, 0.002, 0.05, 2.0])
def test_lugre_at_constant_velocity_reaches_the_stribeck_curve(qd):
    """The semi-implicit update's fixed point is eq. (2)'s steady state z = sgn(qd) g(qd) / sigma_0."""
    law = _lugre()
    v, z = np.array([qd]), law.initial_state(1)
    for _ in range(3000):  # the slowest case decays at alpha |qd| = 13 1/s
        F, z = law.plant_force(v, z, 1e-3)
    g = 1.0 + 0.5 * np.exp(-((qd / 0.01) ** 2))
    assert F[0] == pytest.approx(np.sign(qd) * g + 0.5 * qd, rel=1e-9)
    assert law.steady_state(v)[0] == pytest.approx(F[0], rel=1e-9)


def test_lugre_presliding_is_a_bristle_spring():
    law = _lugre(stiffness=2e4, damping=0.0, viscous=0.0)
    z = law.initial_state(1)
    h, v = 1e-4, np.array([1e-6])
    for _ in range(100):  # 1e-8 m of travel: far below the breakaway deflection f_s / sigma_0
        F, z = law.plant_force(v, z, h)
    assert F[0] == pytest.approx(2e4 * 1e-8, rel=1e-3)


def test_lugre_step_converges_to_the_ode_solution():
    """Against RK4 of eq. (2) at a fine step, for qd(t) = 0.05 sin(2 pi t): the error shrinks with h."""
    law = _lugre()

    def z_dot(z, v):
        return v - law.alpha(np.array([v]))[0] * abs(v) * z

    def reference(t_end, h=1e-6):
        z, t = 0.0, 0.0
        for _ in range(int(round(t_end / h))):
            v = lambda s: 0.05 * np.sin(2 * np.pi * s)  # noqa: E731
            k1 = z_dot(z, v(t))
            k2 = z_dot(z + h / 2 * k1, v(t + h / 2))
            k3 = z_dot(z + h / 2 * k2, v(t + h / 2))
            k4 = z_dot(z + h * k3, v(t + h))
            z, t = z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), t + h
        return z

    exact = reference(0.02)
    errors = []
    for h in (1e-4, 1e-5):
        z = law.initial_state(1)
        for k in range(int(round(0.02 / h))):
            _, z = law.plant_force(np.array([0.05 * np.sin(2 * np.pi * k * h)]), z, h)
        errors.append(abs(z[0] - exact))
    assert errors[1] < errors[0] / 5 and errors[1] < 1e-3 * abs(exact)


def test_lugre_refuses_parameters_that_make_alpha_infinite():
    with pytest.raises(ValueError, match="LuGre needs f_c > 0 or f_s > 0"):
        _lugre(coulomb=0.0, stiction=0.0)
    with pytest.raises(ValueError, match=r"stiffness must be a 1-D \(or rows x joints\) array of finite"):
        _lugre(stiffness=0.0)
    with pytest.raises(TypeError, match="bristle state"):
        _lugre().force(np.zeros(1))


def test_mujoco_friction_is_set_on_the_joints_and_holds_a_joint_below_f_c():
    entry = known_robots()["slider"]
    law = MujocoJointFriction(np.array([25.0]), np.array([48.54]))
    description = PlantDescription(
        urdf=entry.urdf,
        timestep=1e-3,
        integrator="euler",
        effort_limit=np.array([100.0]),
        joint_limits=False,
        wall=None,
        joint_damping=law.viscous,
        joint_frictionloss=law.coulomb,
    )
    m = compile_plant(description, saturated=True)
    assert m.dof_frictionloss[0] == 25.0 and m.dof_damping[0] == 48.54
    assert law.force(np.array([3.0]))[0] == 0.0  # MuJoCo applies it, the loop adds nothing
    d = mujoco.MjData(m)
    travel = {}
    for push in (20.0, 40.0):
        mujoco.mj_resetData(m, d)
        for _ in range(500):
            d.ctrl[0] = push
            mujoco.mj_step(m, d)
        travel[push] = d.qpos[0]
    # below f_c only the soft constraint's creep; above it the carriage slides as
    # M x'' = 40 - 25 - sigma_2 x': x(t) = v (t - tau (1 - exp(-t / tau))),
    # v = 15 / sigma_2, tau = M / sigma_2
    assert 0 < travel[20.0] < 0.02 * travel[40.0]
    v, tau = 15.0 / 48.54, 6.67 / 48.54
    assert travel[40.0] == pytest.approx(v * (0.5 - tau * (1 - np.exp(-0.5 / tau))), rel=0.02)
