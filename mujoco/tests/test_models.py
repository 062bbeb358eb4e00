"""The MJCF models' physics against docs/MODEL.md §4-§5 (no impadm needed)."""

import math

import numpy as np
import pytest

import mujoco  # noqa: E402  (installed by ../test.sh: crates/py/requirements-test.txt)

from impadm_mujoco import models  # noqa: E402

ARM = dict(
    point_mass_1=1.0,
    point_mass_2=1.0,
    link_mass_1=0.8,
    link_mass_2=0.8,
    link_length_1=0.7,
    link_length_2=0.5,
    motor_inertia_1=0.001,
    motor_inertia_2=0.001,
    gravity=9.81,
    viscous=4.0,
    coulomb=1.0,
    initial_angle_1_deg=90.0,
    initial_angle_2_deg=-120.0,
)


def arm_run(ke=0.0, **changes):
    return {"arm": {**ARM, **changes}, "environment": {"stiffness": ke, "angle_deg": 45.0}}


def model_dynamics(a):
    """M(q), C(q, q̇)q̇, G(q) of MODEL §5 (eq 3.1-3.4)."""
    M1, M2, m1, m2 = a["point_mass_1"], a["point_mass_2"], a["link_mass_1"], a["link_mass_2"]
    l1, l2, J1, J2, g = a["link_length_1"], a["link_length_2"], a["motor_inertia_1"], a["motor_inertia_2"], a["gravity"]
    a1 = (M1 + M2 + m1 / 3 + m2) * l1**2 + (M2 + m2 / 3) * l2**2 + J1
    a2 = (M2 + m2 / 3) * l2**2
    b = (M2 + m2 / 2) * l1 * l2
    g1 = g * (M1 + M2 + m1 / 2 + m2) * l1
    g2 = g * (M2 + m2 / 2) * l2

    def parts(q, qd):
        c2, s2 = math.cos(q[1]), math.sin(q[1])
        M = np.array([[a1 + 2 * b * c2, a2 + b * c2], [a2 + b * c2, a2 + J2]])
        C = b * s2 * np.array([-qd[1] * (2 * qd[0] + qd[1]), qd[0] ** 2])
        G = np.array([g1 * math.cos(q[0]) + g2 * math.cos(q[0] + q[1]), g2 * math.cos(q[0] + q[1])])
        return M, C, G

    return parts


def test_mass_wall_force_is_stiffness_times_penetration_at_rest():
    ke, push = 1300.0, 13.0
    run = {"mass": {"mass": 1.0, "viscous": 40.0, "coulomb": 0.0}, "environment": {"stiffness": ke}}
    m = mujoco.MjModel.from_xml_string(models.mass_xml(run, 1e-4))
    d = mujoco.MjData(m)
    for _ in range(30000):  # 3 s, well damped
        d.ctrl[0] = push
        mujoco.mj_step(m, d)
    assert abs(d.qvel[0]) < 1e-9
    f = models.wall_force(m, d)
    assert d.qpos[0] == pytest.approx(push / ke, rel=1e-6)
    assert f[0] == pytest.approx(-ke * d.qpos[0], rel=1e-9)
    assert abs(f[1]) < 1e-12


def test_mass_wall_is_bilateral():
    ke = 500.0
    run = {"mass": {"mass": 1.0, "viscous": 40.0, "coulomb": 0.0}, "environment": {"stiffness": ke}}
    m = mujoco.MjModel.from_xml_string(models.mass_xml(run, 1e-4))
    d = mujoco.MjData(m)
    for _ in range(30000):
        d.ctrl[0] = -5.0  # pull out of the wall: the spring pulls back
        mujoco.mj_step(m, d)
    assert d.qpos[0] == pytest.approx(-5.0 / ke, rel=1e-6)
    assert models.wall_force(m, d)[0] == pytest.approx(5.0, rel=1e-6)


def test_mass_coulomb_friction_holds_below_its_level():
    run = {"mass": {"mass": 1.0, "viscous": 1.0, "coulomb": 3.0}, "environment": {"stiffness": 0.0}}
    m = mujoco.MjModel.from_xml_string(models.mass_xml(run, 5e-5))  # the co-simulation's step
    d = mujoco.MjData(m)
    for _ in range(20000):
        d.ctrl[0] = 2.5  # below F_c = 3 N: (almost) no motion
        mujoco.mj_step(m, d)
    stuck = d.qpos[0]
    d2 = mujoco.MjData(m)
    for _ in range(20000):
        d2.ctrl[0] = 5.0  # above: accelerates at (5 − 3)/m minus viscous
        mujoco.mj_step(m, d2)
    assert abs(stuck) < 1e-4  # MuJoCo's soft dry friction creeps (models.FRICTION_TIMECONST_STEPS)
    # 1 s at (F − F_c − c_v v)/m from rest: v(1) = 2 (1 − e^{−1}).
    assert d2.qvel[0] == pytest.approx(2.0 * (1 - math.exp(-1.0)), rel=0.02)


def test_arm_mass_matrix_and_gravity_equal_the_model():
    run = arm_run()
    m = mujoco.MjModel.from_xml_string(models.arm_xml(run, 1e-4))
    d = mujoco.MjData(m)
    parts = model_dynamics(run["arm"])
    for q in ([math.pi / 2, -2 * math.pi / 3], [0.3, -1.1], [1.2, -0.4]):
        d.qpos[:] = q
        d.qvel[:] = [0.7, -1.3]
        mujoco.mj_forward(m, d)
        M = np.zeros((2, 2))
        mujoco.mj_fullM(m, d, M)
        Mm, C, G = parts(q, d.qvel)
        np.testing.assert_allclose(M, Mm, rtol=1e-12)
        # MuJoCo's bias force is C(q, q̇) q̇ + G(q); its passive force holds the joint damping.
        np.testing.assert_allclose(d.qfrc_bias, C + G, rtol=1e-10, atol=1e-12)


def test_arm_free_swing_matches_the_model_dynamics():
    """0.3 s of free swing from q(0) (gravity, viscous friction, no wall, no Coulomb friction)
    in MuJoCo against an RK4 integration of MODEL §5's equations."""
    run = arm_run(coulomb=0.0)
    h = 5e-5
    m = mujoco.MjModel.from_xml_string(models.arm_xml(run, h))
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    d = mujoco.MjData(m)
    q0 = models.arm_geometry(run)["q0"]
    d.qpos[:] = q0
    parts = model_dynamics(run["arm"])
    cv = run["arm"]["viscous"]

    def f(s):
        q, qd = s[:2], s[2:]
        M, C, G = parts(q, qd)
        return np.concatenate([qd, np.linalg.solve(M, -C - G - cv * qd)])

    s = np.concatenate([q0, [0.0, 0.0]])
    steps = 6000
    for _ in range(steps):
        k1 = f(s)
        k2 = f(s + h / 2 * k1)
        k3 = f(s + h / 2 * k2)
        k4 = f(s + h * k3)
        s = s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        mujoco.mj_step(m, d)
    assert np.max(np.abs(s[:2] - q0)) > 0.1  # it did swing
    np.testing.assert_allclose(d.qpos, s[:2], atol=1e-8)
    np.testing.assert_allclose(d.qvel, s[2:], atol=1e-7)


def test_arm_wall_pushes_along_its_normal_with_stiffness_ke():
    ke = 1400.0
    run = arm_run(ke=ke)
    m = mujoco.MjModel.from_xml_string(models.arm_xml(run, 1e-4))
    d = mujoco.MjData(m)
    geo = models.arm_geometry(run)
    n, pc = geo["normal"], geo["contact_point"]
    d.qpos[:] = geo["q0"]
    mujoco.mj_forward(m, d)
    assert np.max(np.abs(models.wall_force(m, d))) < 1e-9  # at the contact point: no force
    # Move the tool 1 cm into the wall and 2 cm along it: the force is −k_e x_e n̂.
    tangent = np.array([-n[1], n[0]])  # t̂ = (sin α, cos α)
    p = pc + 0.01 * n + 0.02 * tangent
    l1, l2 = run["arm"]["link_length_1"], run["arm"]["link_length_2"]
    c2 = (p @ p - l1**2 - l2**2) / (2 * l1 * l2)
    q2 = math.atan2(-math.sqrt(1 - c2**2), c2)
    q1 = math.atan2(p[1], p[0]) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
    d.qpos[:] = [q1, q2]
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(d.site("tool").xpos[:2], p, atol=1e-12)
    xe = n @ (p - pc)
    # The tendon's direction tilts by (tangential displacement) / ANCHOR_DISTANCE rad.
    tilt = 0.02 / models.ANCHOR_DISTANCE
    np.testing.assert_allclose(models.wall_force(m, d), -ke * xe * n, atol=2 * ke * xe * tilt)


def test_time_varying_stiffness_is_refused_by_name():
    run = {"mass": {"mass": 1.0, "viscous": 1.0, "coulomb": 3.0}, "environment": {"stiffness": {"kind": "ramp"}}}
    with pytest.raises(ValueError, match="environment.stiffness"):
        models.mass_xml(run, 1e-4)
