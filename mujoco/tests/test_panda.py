"""The 7-DOF arm of impadm_mujoco/panda.py against its published kinematics, MuJoCo's own physics
and the sign conventions `robot_state` promises (no impadm needed).

The references here are computed independently of the module where they can be: the forward
kinematics from the DH table, the Jacobian and J̇ q̇ by finite differences of MuJoCo's positions,
the gravity torque from the potential energy, C(q, q̇) q̇ from the power balance, and the
acceleration from MuJoCo's integrator."""

import math

import numpy as np
import pytest

import mujoco  # noqa: E402  (installed by ../test.sh: crates/py/requirements-test.txt)

from impadm_mujoco import models, panda  # noqa: E402

RNG = np.random.default_rng(19)
NOMINAL = panda.nominal_configuration()


def model(ke=0.0, **kw):
    kw.setdefault("timestep", 1e-4)
    return panda.panda_model(ke, **kw)


def at(m, q, dq=None):
    d = mujoco.MjData(m)
    d.qpos[:] = q
    if dq is not None:
        d.qvel[:] = dq
    mujoco.mj_forward(m, d)
    return d


def random_q(n):
    """Configurations well inside the joint ranges."""
    mid, half = (panda.Q_MIN + panda.Q_MAX) / 2, (panda.Q_MAX - panda.Q_MIN) / 2
    return [mid + 0.8 * half * RNG.uniform(-1, 1, 7) for _ in range(n)]


def dh_forward(q, flange=panda.FLANGE_D):
    """Franka's modified DH: T_i = RotX(α_{i−1}) TransX(a_{i−1}) RotZ(θ_i) TransZ(d_i), written
    here from the published table, not from the module's constants."""
    table = [(0, 0.333, 0), (0, 0, -math.pi / 2), (0, 0.316, math.pi / 2), (0.0825, 0, math.pi / 2),
             (-0.0825, 0.384, -math.pi / 2), (0, 0, math.pi / 2), (0.088, 0, math.pi / 2), (0, flange, 0)]
    T = np.eye(4)
    for (a, d, alpha), theta in zip(table, list(q) + [0.0]):
        ca, sa, ct, st = math.cos(alpha), math.sin(alpha), math.cos(theta), math.sin(theta)
        T = T @ np.array([
            [ct, -st, 0, a],
            [st * ca, ct * ca, -sa, -sa * d],
            [st * sa, ct * sa, ca, ca * d],
            [0, 0, 0, 1],
        ])
    return T


def tool_pose(m, q):
    d = at(m, q)
    return d.site("tool").xpos.copy(), d.site("tool").xmat.reshape(3, 3).copy()


def test_model_compiles_with_the_published_parameters():
    m = model(1000.0)
    assert (m.nq, m.nv, m.nu, m.ntendon) == (7, 7, 7, 1)
    links = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"link{i}") for i in range(1, 8)]
    np.testing.assert_allclose(m.body_mass[links], [4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 0.735522])
    np.testing.assert_allclose(m.body_ipos[links[3]], [-5.317e-02, 1.04419e-01, 2.7454e-02])
    np.testing.assert_allclose(m.jnt_range[:, 1], [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
    np.testing.assert_allclose(m.jnt_range[:, 0], [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
    assert np.all(m.jnt_limited == 1)
    np.testing.assert_allclose(m.opt.gravity, [0, 0, -9.81])
    np.testing.assert_allclose(m.dof_armature, panda.ARMATURE)
    np.testing.assert_allclose(m.dof_damping, panda.VISCOUS)
    np.testing.assert_allclose(m.dof_frictionloss, np.array([0.54615, 0.87224, 0.64068, 1.2794, 0.83904, 0.30301, 0.56489]) / 2)
    np.testing.assert_allclose(m.actuator_gear[:, 0], 1.0)
    assert not np.any(m.actuator_ctrllimited)
    assert m.tendon_stiffness[0] == 1000.0
    off = model(friction=False)
    assert not np.any(off.dof_damping) and not np.any(off.dof_frictionloss)
    own = model(friction=(np.arange(7) * 0.1, np.arange(7) * 0.2))
    np.testing.assert_allclose(own.dof_damping, np.arange(7) * 0.1)
    np.testing.assert_allclose(own.dof_frictionloss, np.arange(7) * 0.2)
    # Dry friction's soft-constraint time constant is models.py's: ten physics steps.
    np.testing.assert_allclose(m.dof_solref[:, 0], models.FRICTION_TIMECONST_STEPS * 1e-4)
    # The rotated inertia: MuJoCo's principal inertia has the tensor's eigenvalues (link 4).
    ixx, ixy, ixz, iyy, iyz, izz = panda.LINK_INERTIA[3]
    tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    np.testing.assert_allclose(np.sort(m.body_inertia[links[3]]), np.linalg.eigvalsh(tensor), rtol=1e-9)
    # Every geom is a picture: the tendon is the only contact model.
    assert not np.any(m.geom_contype) and not np.any(m.geom_conaffinity)


def test_kinematics_are_the_published_dh_table():
    m = model()
    # q = 0: the arm straight up, the flange at (a7, 0, d1 + d3 + d5 − d_F) pointing down.
    d = at(m, np.zeros(7))
    np.testing.assert_allclose(d.site("flange").xpos, [0.088, 0, 0.333 + 0.316 + 0.384 - 0.107], atol=1e-12)
    np.testing.assert_allclose(d.site("flange").xmat.reshape(3, 3), np.diag([1, -1, -1]), atol=1e-12)
    for q in [np.zeros(7), panda.Q_READY] + random_q(5):
        d = at(m, q)
        T = dh_forward(q)
        np.testing.assert_allclose(d.site("flange").xpos, T[:3, 3], atol=1e-12)
        np.testing.assert_allclose(d.site("flange").xmat.reshape(3, 3), T[:3, :3], atol=1e-12)
        Tt = dh_forward(q, flange=panda.FLANGE_D + panda.TOOL_LENGTH)
        np.testing.assert_allclose(d.site("tool").xpos, Tt[:3, 3], atol=1e-12)
        np.testing.assert_allclose(d.site("tool").xmat.reshape(3, 3), Tt[:3, :3], atol=1e-12)
    # The tool length is the caller's.
    d = at(model(tool_length=0.25), panda.Q_READY)
    np.testing.assert_allclose(d.site("tool").xpos, dh_forward(panda.Q_READY, flange=0.107 + 0.25)[:3, 3], atol=1e-12)


def test_jacobian_is_the_derivative_of_the_tool_pose():
    m = model()
    eps = 1e-6
    for q in [NOMINAL["q0"]] + random_q(3):
        J = panda.robot_state(m, at(m, q))["jacobian"]
        assert J.shape == (6, 7)
        fd = np.zeros((6, 7))
        for i in range(7):
            e = np.zeros(7)
            e[i] = eps
            pp, Rp = tool_pose(m, q + e)
            pm, Rm = tool_pose(m, q - e)
            fd[:3, i] = (pp - pm) / (2 * eps)
            A = Rp @ Rm.T  # ≈ I + 2ε [ω_i]×, ω in the base frame
            fd[3:, i] = np.array([A[2, 1] - A[1, 2], A[0, 2] - A[2, 0], A[1, 0] - A[0, 1]]) / (4 * eps)
        np.testing.assert_allclose(J, fd, atol=1e-8)


def test_jdot_qdot_is_the_derivative_of_j_along_qdot():
    m = model()
    eps = 1e-6
    for q in [NOMINAL["q0"]] + random_q(3):
        dq = RNG.uniform(-1.5, 1.5, 7)
        s = panda.robot_state(m, at(m, q, dq))
        Jp = panda.robot_state(m, at(m, q + eps * dq))["jacobian"]
        Jm = panda.robot_state(m, at(m, q - eps * dq))["jacobian"]
        fd = (Jp - Jm) @ dq / (2 * eps)
        assert np.linalg.norm(fd) > 0.1  # not trivially zero
        np.testing.assert_allclose(s["jdot_qdot"], fd, atol=1e-7)


def test_tip_acceleration_is_j_qddot_plus_jdot_qdot():
    """MuJoCo's own acceleration of the tool site (mj_objectAcceleration, the point's classical
    acceleration) against J q̈ + J̇ q̇ from robot_state, with q̈ from MuJoCo's forward dynamics."""
    m = model(friction=False)
    for q in [NOMINAL["q0"]] + random_q(2):
        d = at(m, q, RNG.uniform(-1.5, 1.5, 7))
        s = panda.robot_state(m, d)
        mujoco.mj_rnePostConstraint(m, d)
        acc = np.zeros(6)  # [angular; linear], base frame
        mujoco.mj_objectAcceleration(m, d, mujoco.mjtObj.mjOBJ_SITE, m.site("tool").id, acc, 0)
        mine = s["jacobian"] @ d.qacc + s["jdot_qdot"]
        # MuJoCo's accelerations carry gravity as an upward acceleration of the base (what an
        # accelerometer reads): remove it.
        np.testing.assert_allclose(mine[:3], acc[3:] - [0.0, 0.0, 9.81], atol=1e-9)
        np.testing.assert_allclose(mine[3:], acc[:3], atol=1e-9)


def test_gravity_is_the_gradient_of_the_potential_energy():
    m = model()
    eps = 1e-6

    def potential(q):
        d = at(m, q)
        return 9.81 * float(m.body_mass @ d.xipos[:, 2])

    for q in [NOMINAL["q0"]] + random_q(3):
        G = panda.robot_state(m, at(m, q, RNG.uniform(-1, 1, 7)))["gravity"]  # independent of q̇
        fd = np.array([(potential(q + eps * e) - potential(q - eps * e)) / (2 * eps) for e in np.eye(7)])
        assert np.max(np.abs(G)) > 5.0
        np.testing.assert_allclose(G, fd, atol=1e-7)


def test_coriolis_is_quadratic_and_balances_the_power():
    """C(q, q̇) q̇ is quadratic in q̇, and q̇ᵀ C q̇ = ½ q̇ᵀ Ṁ q̇ (Ṁ − 2C skew-symmetric)."""
    m = model()
    eps = 1e-6
    for q in [NOMINAL["q0"]] + random_q(3):
        dq = RNG.uniform(-1.5, 1.5, 7)
        c = panda.robot_state(m, at(m, q, dq))["coriolis"]
        c2 = panda.robot_state(m, at(m, q, 2 * dq))["coriolis"]
        np.testing.assert_allclose(c2, 4 * c, rtol=1e-9, atol=1e-12)
        assert np.max(np.abs(panda.robot_state(m, at(m, q))["coriolis"])) == 0.0
        Mp = panda.robot_state(m, at(m, q + eps * dq))["mass_matrix"]
        Mm = panda.robot_state(m, at(m, q - eps * dq))["mass_matrix"]
        Mdot = (Mp - Mm) / (2 * eps)
        assert dq @ c == pytest.approx(0.5 * dq @ Mdot @ dq, rel=1e-6, abs=1e-9)


def test_mass_matrix_holds_the_rotor_inertias():
    q = NOMINAL["q0"]
    M = panda.robot_state(model(), at(model(), q))["mass_matrix"]
    np.testing.assert_allclose(M, M.T, atol=1e-15)
    assert np.all(np.linalg.eigvalsh(M) > 0)
    bare = mujoco.MjModel.from_xml_string(panda.panda_xml(0.0, timestep=1e-4).replace('armature="0.1"', 'armature="0"').replace('armature="0.05"', 'armature="0"'))
    Mb = panda.robot_state(bare, at(bare, q))["mass_matrix"]
    np.testing.assert_allclose(M - Mb, np.diag(panda.ARMATURE), atol=1e-14)


def test_equation_of_motion_with_the_wall_pushing():
    """One explicit-Euler step (no friction: no implicit damping): (q̇' − q̇)/h is MuJoCo's q̈;
    it equals M⁻¹(τ + Jᵀ w − C q̇ − G) with everything from robot_state, the wall compressed."""
    ke = 5000.0
    m = model(ke, friction=False, integrator="Euler", timestep=1e-4)
    for k in range(3):
        q = NOMINAL["q0"] + RNG.uniform(-0.05, 0.05, 7)
        dq = RNG.uniform(-1.0, 1.0, 7)
        tau = RNG.uniform(-20, 20, 7)
        d = at(m, q, dq)
        s = panda.robot_state(m, d)
        Jw = s["jacobian"].T @ s["wrench"]
        assert np.max(np.abs(Jw)) > 1.0  # the wall takes part
        d.ctrl[:] = tau
        mujoco.mj_step(m, d)
        qdd = (d.qvel - dq) / m.opt.timestep
        want = np.linalg.solve(s["mass_matrix"], tau + Jw - s["coriolis"] - s["gravity"])
        np.testing.assert_allclose(qdd, want, rtol=1e-7, atol=1e-7)
        # The wrong sign of the wall's force would not pass.
        wrong = np.linalg.solve(s["mass_matrix"], tau - Jw - s["coriolis"] - s["gravity"])
        assert np.max(np.abs(qdd - wrong)) > 1e-3


def test_gravity_torque_holds_the_arm_at_the_initial_contact():
    """τ = G(q0) holds the arm at the contact (the surface at rest); without it the arm sags; and
    the joints' Coulomb friction holds a 2 % gravity error that, without friction, slides the
    tip along the surface (the surface has no tangential stiffness)."""
    q0, pc = NOMINAL["q0"], NOMINAL["contact_point"]

    def drift(tau_scale, friction):
        m = model(2000.0, friction=friction)  # RK4 at 100 µs
        d = at(m, q0)
        tau = tau_scale * panda.robot_state(m, d)["gravity"]
        for _ in range(5000):  # 0.5 s
            d.ctrl[:] = tau
            mujoco.mj_step(m, d)
        mujoco.mj_forward(m, d)
        return np.linalg.norm(d.site("tool").xpos - pc)

    assert drift(1.0, True) < 1e-4  # measured: 3e-16 m
    assert drift(0.0, True) > 1e-2
    assert drift(0.98, True) < 1e-4  # measured: 2.9e-5 m (MuJoCo's soft dry friction creeps)
    assert drift(0.98, False) > 1e-3  # measured: 1.6e-2 m


def displaced(m, delta):
    """q0 moved by Newton steps so the tool tip is at p_c + delta (orientation free)."""
    q = NOMINAL["q0"].copy()
    target = NOMINAL["contact_point"] + delta
    for _ in range(20):
        s = panda.robot_state(m, at(m, q))
        q = q + np.linalg.pinv(s["jacobian"][:3]) @ (target - s["position"])
    d = at(m, q)
    np.testing.assert_allclose(d.site("tool").xpos, target, atol=1e-12)
    return d


def test_wall_force_is_stiffness_times_penetration():
    ke = 3000.0
    m = model(ke, friction=False)
    n, t1, t2 = NOMINAL["frame"].T
    assert np.max(np.abs(panda.wall_force(m, at(m, NOMINAL["q0"])))) < 1e-9  # at rest at the contact
    for e, s1, s2 in ((0.01, 0.0, 0.0), (0.01, 0.02, -0.01), (-0.005, 0.0, 0.02)):
        d = displaced(m, -e * n + s1 * t1 + s2 * t2)  # e > 0: into the surface
        f = panda.wall_force(m, d)
        # Along the tendon, which tilts by (tangential displacement)/ANCHOR_DISTANCE rad.
        tol = 2 * ke * abs(e) * math.hypot(s1, s2) / models.ANCHOR_DISTANCE + ke * (s1**2 + s2**2) / models.ANCHOR_DISTANCE
        np.testing.assert_allclose(f, ke * e * n, atol=tol + 1e-9)
        assert np.sign(f @ n) == np.sign(e)  # pushes out when pressed, pulls back when pulled (bilateral)
        # robot_state's wrench is that force at the tip, and Jᵀ w is MuJoCo's own spring torque.
        s = panda.robot_state(m, d)
        np.testing.assert_allclose(s["wrench"], np.concatenate([f, np.zeros(3)]), atol=1e-12)
        np.testing.assert_allclose(s["jacobian"].T @ s["wrench"], d.qfrc_passive, atol=1e-9)


def test_changing_tendon_stiffness_changes_the_force_at_run_time():
    m = model(1000.0, friction=False)
    n = NOMINAL["normal"]
    reader = panda.StateReader(m)  # made before the change: nothing may be cached
    d = displaced(m, -0.01 * n)
    np.testing.assert_allclose(reader(d)["wrench"][:3], 10.0 * n, atol=1e-6)
    m.tendon_stiffness[0] = 2500.0
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(panda.wall_force(m, d), 25.0 * n, atol=1e-6)
    np.testing.assert_allclose(reader(d)["wrench"][:3], 25.0 * n, atol=1e-6)
    np.testing.assert_allclose(reader(d)["jacobian"].T @ reader(d)["wrench"], d.qfrc_passive, atol=1e-9)
    # And the physics uses it: released there, the stiffer surface accelerates the tip outward more.
    accel = []
    for k in (1000.0, 2500.0):
        m.tendon_stiffness[0] = k
        d.qvel[:] = 0.0
        d.ctrl[:] = reader(d)["gravity"]
        mujoco.mj_forward(m, d)
        s = reader(d)
        accel.append(n @ (s["jacobian"][:3] @ d.qacc + s["jdot_qdot"][:3]))
    assert accel[0] > 0 and accel[1] > 2.0 * accel[0]


def test_nominal_configuration_is_the_initial_contact_near_the_ready_pose():
    g = NOMINAL
    m = model()
    s = panda.robot_state(m, at(m, g["q0"]))
    R = g["frame"]
    n = g["normal"]
    np.testing.assert_allclose(s["position"], g["contact_point"], atol=1e-12)
    np.testing.assert_allclose(s["rotation"][:, 2], -n, atol=1e-12)  # the tool axis presses in
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-15)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(R[:, 0], n)
    np.testing.assert_allclose(R[:, 1:], g["tangents"])
    assert R[1, 1] == 0.0  # t1 in the x-z plane
    assert n @ (np.array([0, 0, 0.333]) - g["contact_point"]) > 0  # out of the surface, towards the shoulder
    # The 2-link arm's wall (MODEL §5, α = 45°) with its vertical y mapped to z, normal reversed.
    nhat = models.arm_geometry({"arm": {"initial_angle_1_deg": 90, "initial_angle_2_deg": -120, "link_length_1": 0.7,
                                        "link_length_2": 0.5}, "environment": {"angle_deg": 45.0}})["normal"]
    np.testing.assert_allclose(n, -np.array([nhat[0], 0.0, nhat[1]]), atol=1e-15)
    np.testing.assert_allclose(g["contact_point"], [0.5, 0.0, 0.5])
    assert np.all(g["q0"] > panda.Q_MIN + 0.5) and np.all(g["q0"] < panda.Q_MAX - 0.5)
    assert g["condition"] < 9.0
    # By symmetry the default contact is in the arm's x-z plane: q1 = q3 = q5 = 0, q7 as ready.
    np.testing.assert_allclose(g["q0"][[0, 2, 4, 6]], panda.Q_READY[[0, 2, 4, 6]], atol=1e-12)
    # Off that plane the redundancy matters: the solution is the nearest to the ready pose to first
    # order (the pull towards it has no component left in the constraints' null space).
    surface = panda.Surface(point=(0.45, 0.15, 0.45), angle_deg=60.0)
    other = panda.nominal_configuration(surface)
    s = panda.robot_state(m, at(panda.panda_model(0.0, timestep=1e-4, surface=surface), other["q0"]))
    np.testing.assert_allclose(s["rotation"][:, 2], -other["normal"], atol=1e-12)
    np.testing.assert_allclose(s["position"], [0.45, 0.15, 0.45], atol=1e-12)
    jp, jr = s["jacobian"][:3], s["jacobian"][3:]
    z = s["rotation"][:, 2]
    A = np.vstack([jp, (np.eye(3) - np.outer(z, z)) @ jr])
    null = np.eye(7) - np.linalg.pinv(A, rcond=1e-9) @ A
    assert np.linalg.norm(panda.Q_READY - other["q0"]) > 0.3
    np.testing.assert_allclose(null @ (panda.Q_READY - other["q0"]), 0.0, atol=1e-9)


def test_robot_state_reads_the_current_state_and_leaves_data_alone():
    """After mj_step (Euler) the live data's kinematics still belong to the state the step started
    from; robot_state recomputes at the current q, q̇ and does not touch the data."""
    m = model(1000.0, integrator="Euler")
    d = at(m, NOMINAL["q0"], RNG.uniform(-0.5, 0.5, 7))
    d.ctrl[:] = 5.0
    for _ in range(50):
        mujoco.mj_step(m, d)
    before = {k: getattr(d, k).copy() for k in ("qpos", "qvel", "qacc", "qacc_warmstart", "site_xpos", "ctrl")}
    s = panda.robot_state(m, d)
    for k, v in before.items():
        np.testing.assert_array_equal(getattr(d, k), v)
    fresh = at(m, d.qpos, d.qvel)
    np.testing.assert_allclose(s["position"], fresh.site("tool").xpos, atol=1e-15)
    assert np.linalg.norm(s["position"] - d.site("tool").xpos) > 1e-7  # the stale one differs
    assert set(s) == {"q", "dq", "position", "rotation", "jacobian", "jdot_qdot", "mass_matrix", "coriolis", "gravity", "wrench"}
    shapes = {"q": (7,), "dq": (7,), "position": (3,), "rotation": (3, 3), "jacobian": (6, 7), "jdot_qdot": (6,),
              "mass_matrix": (7, 7), "coriolis": (7,), "gravity": (7,), "wrench": (6,)}
    assert {k: v.shape for k, v in s.items()} == shapes
