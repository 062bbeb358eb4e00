"""impadm.TaskController: the task-space controller fed with a robot's own model (MODEL §18).

The robot here is impadm's planar 2-link arm, its model written out from MODEL §5 in NumPy, so
the task-space controller must agree with the arm's own controller (impadm.Controller) sample
by sample; and a random redundant 7-joint state checks the transfer through `drive`."""

import math

import numpy as np
import pytest

import impadm

ARM = {"plant": "arm", "environment": {"stiffness": 700.0}, "sensor": {"delay": 0.0, "noise": 0.0}}


def arm_scenario(controller):
    return dict(ARM, controller=controller)


# MODEL §5 with the controllers' model M̂ = 0.8 M, m̂ = 0.9 m, Ĵ = 0.8 J of the nominal arm.
P1, P2 = 0.8 * 1.0, 0.8 * 1.0
R1, R2 = 0.9 * 0.8, 0.9 * 0.8
L1, L2 = 0.7, 0.5
J1, J2 = 0.8 * 0.001, 0.8 * 0.001
G = 9.81


def planar_state(q, dq):
    """What a robot would hand the controller: pose, 6×2 Jacobian, J̇q̇, M, c, g (MODEL §5)."""
    s1, c1 = math.sin(q[0]), math.cos(q[0])
    s12, c12 = math.sin(q[0] + q[1]), math.cos(q[0] + q[1])
    s2, c2 = math.sin(q[1]), math.cos(q[1])
    outer, half = P2 + R2 / 3, P2 + R2 / 2
    m11 = (P1 + P2 + R1 / 3 + R2) * L1**2 + outer * L2**2 + J1
    m12, m22, k = outer * L2**2, outer * L2**2 + J2, half * L1 * L2
    mass = np.array([[m11 + 2 * k * c2, m12 + k * c2], [m12 + k * c2, m22]])
    h = k * s2
    coriolis = np.array([-h * dq[1] * (2 * dq[0] + dq[1]), h * dq[0] ** 2])
    g1, g2 = G * (P1 + P2 + R1 / 2 + R2) * L1, G * half * L2
    gravity = np.array([g1 * c1 + g2 * c12, g2 * c12])
    jac = np.zeros((6, 2))
    jac[0] = [-L1 * s1 - L2 * s12, -L2 * s12]
    jac[1] = [L1 * c1 + L2 * c12, L2 * c12]
    jac[5] = [1.0, 1.0]
    w1, w12 = dq[0], dq[0] + dq[1]
    jdq = np.zeros(6)
    jdq[0] = -L1 * c1 * w1**2 - L2 * c12 * w12**2
    jdq[1] = -L1 * s1 * w1**2 - L2 * s12 * w12**2
    rot = np.array([[c12, -s12, 0.0], [s12, c12, 0.0], [0.0, 0.0, 1.0]])
    pos = np.array([L1 * c1 + L2 * c12, L1 * s1 + L2 * s12, 0.0])
    return {"q": np.asarray(q, float), "dq": np.asarray(dq, float), "position": pos, "rotation": rot, "jacobian": jac, "jdot_qdot": jdq, "mass_matrix": mass, "coriolis": coriolis, "gravity": gravity}


def planar_controller(controller, **kw):
    """The task-space controller that is the arm's: task axes (n̂, t̂, z), the wall's."""
    native = impadm.Controller(arm_scenario(controller))
    n, t = native.normal, np.array([math.sin(math.radians(45)), math.cos(math.radians(45))])
    q0 = np.radians([90.0, -120.0])
    pc = native.contact_point
    frame = np.array([[n[0], t[0], 0.0], [n[1], t[1], 0.0], [0.0, 0.0, 1.0]])
    task = impadm.TaskController(
        arm_scenario(controller),
        2,
        frame=frame,
        contact=[pc[0], pc[1], 0.0],
        posture_rest=q0,
        ik_damping=kw.pop("ik_damping", 0.0),
        **kw,
    )
    return native, task


def random_inputs(rng, count):
    q0 = np.radians([90.0, -120.0])
    for k in range(count):
        q = q0 + rng.uniform(-0.2, 0.2, 2)
        dq = rng.uniform(-1.0, 1.0, 2)
        f = rng.uniform(-30.0, 30.0, 2)
        yield k * 1e-3, q, dq, f


def test_the_planar_impedance_law_is_the_arms():
    native, task = planar_controller({"kind": "impedance"})
    rng = np.random.default_rng(3)
    for t, q, dq, f in random_inputs(rng, 100):
        a = native.update(t, q, dq, f).effort
        b = task.update(t, planar_state(q, dq), [f[0], f[1], 0, 0, 0, 0]).effort
        assert np.allclose(a, b, rtol=1e-9, atol=1e-9), (a, b)


def test_the_hybrid_switches_as_the_arms_and_the_transfer_is_torque_continuous():
    _, task = planar_controller({"kind": "hybrid", "duty": 0.6})
    _, imp = planar_controller({"kind": "impedance"})
    rng = np.random.default_rng(5)
    phases = []
    switches = 0
    for t, q, dq, f in random_inputs(rng, 200):
        state = planar_state(q, dq)
        w = [f[0], f[1], 0, 0, 0, 0]
        cmd = task.update(t, state, w)
        tau_imp = imp.update(t, state, w).effort
        phases.append(task.phase)
        if len(phases) > 1 and phases[-2] == "impedance" and phases[-1] == "admittance":
            switches += 1
            # The servo at t_k with the transferred set-point gives this instant's impedance torque.
            servo = task.drive(cmd, t, t, state)
            assert np.allclose(servo, tau_imp, rtol=1e-7, atol=1e-7), (servo, tau_imp)
    assert phases[:20] == ["impedance"] * 8 + ["admittance"] * 12
    assert switches == 10
    assert task.duty == pytest.approx(0.6)


def redundant_state(rng):
    a = rng.uniform(-0.5, 0.5, (7, 7))
    return {
        "q": rng.uniform(-1, 1, 7),
        "dq": rng.uniform(-0.5, 0.5, 7),
        "position": np.array([0.5, 0.0, 0.5]),
        "rotation": np.diag([1.0, -1.0, -1.0]),
        "jacobian": rng.uniform(-0.6, 0.6, (6, 7)),
        "jdot_qdot": np.zeros(6),
        "mass_matrix": a @ a.T + 0.3 * np.eye(7),
        "coriolis": rng.uniform(-2, 2, 7),
        "gravity": rng.uniform(-20, 20, 7),
    }


def seven(controller, **kw):
    c = math.sqrt(0.5)
    # Columns: n̂ into a 45° surface in the x-z plane, the slope tangent, n̂ × t̂.
    frame = np.array([[c, c, 0.0], [0.0, 0.0, -1.0], [-c, c, 0.0]])
    rot = {"inertia": 0.05, "stiffness": 50.0, "damping_ratio": 0.9}
    args = dict(
        frame=frame,
        contact=[0.5, 0.0, 0.5],
        contact_rotation=np.diag([1.0, -1.0, -1.0]),
        posture_rest=np.zeros(7),
        axes=[(1.0, 14.0, 100.0), (1.0, 14.0, 100.0), None, rot, rot, rot],
        kp=2e4,
        kv=60.0,
        ik_damping=0.05,
        feature_axes=[[1, 0, 0], [0, 0, 1]],
    )
    args.update(kw)
    return impadm.TaskController(arm_scenario(controller), 7, **args)


def test_the_transfer_is_torque_continuous_on_a_redundant_arm():
    task = seven({"kind": "hybrid", "duty": 0.5})
    imp = seven({"kind": "impedance"})
    rng = np.random.default_rng(8)
    checked = 0
    last = None
    for k in range(100):
        state = redundant_state(rng)
        w = rng.uniform(-10, 10, 6)
        cmd = task.update(k * 1e-3, state, w)
        tau = imp.update(k * 1e-3, state, w).effort
        if last == "impedance" and task.phase == "admittance":
            assert np.allclose(task.drive(cmd, k * 1e-3, k * 1e-3, state), tau, rtol=1e-7, atol=1e-6)
            checked += 1
        last = task.phase
    assert checked == 5
    assert cmd.position.shape == (7,) and cmd.kind in ("effort", "setpoint")


def test_the_features_are_along_the_feature_axes():
    task = seven({"kind": "impedance"})
    state = redundant_state(np.random.default_rng(1))
    state["position"] = np.array([0.6, 0.1, 0.3])
    f = task.features(state, [1.0, 2.0, 3.0, 0, 0, 0])
    v = state["jacobian"][:3] @ state["dq"]
    assert f == pytest.approx([0.1, v[0], 1.0, -0.2, v[2], 3.0])


@pytest.mark.parametrize(
    "kw, message",
    [
        (dict(joints=8), "joints = 8"),
        (dict(frame=np.eye(2)), "frame must have shape (3, 3)"),
        (dict(frame=2 * np.eye(3)), "frame.axes"),
        (dict(axes=[None] * 5), "axes must have 6 entries"),
        (dict(axes=[None] * 6), "axes[0]"),
        (dict(kp=[1.0] * 3), "kp must have shape (7,)"),
        (dict(kv=-1.0), "servo.kv[0]"),
        (dict(posture_rest=[0.0, np.nan] + [0.0] * 5), "posture_rest[1] = NaN is not finite"),
        (dict(ik_damping=-1.0), "ik_damping"),
        (dict(feature_axes=[[2, 0, 0], [0, 0, 1]]), "feature_axes[0]"),
    ],
)
def test_bad_parameters_name_the_field_and_the_value(kw, message):
    joints = kw.pop("joints", 7)
    with pytest.raises((ValueError, TypeError)) as e:
        if joints == 7:
            seven({"kind": "impedance"}, **kw)
        else:
            impadm.TaskController(arm_scenario({"kind": "impedance"}), joints, frame=np.eye(3), contact=[0, 0, 0], posture_rest=np.zeros(joints))
    assert message in str(e.value)


def test_bad_inputs_name_the_key():
    task = seven({"kind": "hybrid", "duty": 0.5})
    state = redundant_state(np.random.default_rng(2))
    for key, value, message in [
        ("jacobian", np.zeros((6, 6)), 'state["jacobian"] must have shape (6, 7)'),
        ("mass_matrix", np.full((7, 7), np.inf), 'state["mass_matrix"][0, 0] = inf is not finite'),
    ]:
        bad = dict(state, **{key: value})
        with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("(", r"\(").replace(")", r"\)")):
            task.update(0.0, bad, np.zeros(6))
    missing = {k: v for k, v in state.items() if k != "gravity"}
    with pytest.raises(ValueError, match='state has no "gravity"'):
        task.update(0.0, missing, np.zeros(6))
    with pytest.raises(ValueError, match="wrench must have shape"):
        task.update(0.0, state, np.zeros(3))
    with pytest.raises(impadm.ScenarioError, match="mass scenario"):
        impadm.TaskController({"plant": "mass", "environment": {"stiffness": 10}, "controller": {"kind": "impedance"}}, 2, frame=np.eye(3), contact=[0, 0, 0], posture_rest=[0, 0])


def test_a_singular_undamped_inverse_kinematics_is_a_control_error():
    task = seven({"kind": "admittance"}, ik_damping=0.0)
    state = redundant_state(np.random.default_rng(4))
    # The linear rows all proportional: the two controlled linear task axes move together.
    state["jacobian"][1] = state["jacobian"][0] * 0.5
    state["jacobian"][2] = state["jacobian"][0] * -0.3
    frame_rows_dependent = state
    with pytest.raises(impadm.ControlError, match="singular"):
        for k in range(3):
            task.update(k * 1e-3, frame_rows_dependent, np.zeros(6))


def test_the_safety_layer_guards_the_task_controller():
    sc = arm_scenario({"kind": "hybrid", "duty": 0.5})
    sc["safety"] = {"effort_limit": 25.0, "stale_after": 0.003}
    frame = np.eye(3)
    rot = {"inertia": 0.05, "stiffness": 50.0, "damping_ratio": 0.9}
    task = impadm.TaskController(sc, 7, frame=frame, contact=[0.5, 0, 0.5], contact_rotation=np.diag([1.0, -1.0, -1.0]), posture_rest=np.zeros(7), axes=[(1.0, 14.0, 100.0), (1.0, 14.0, 100.0), None, rot, rot, rot], kp=2e4, kv=60.0)
    assert task.guarded
    rng = np.random.default_rng(6)
    state = redundant_state(rng)
    cmd = task.update(0.0, state, np.zeros(6))
    assert task.fault is None and np.abs(cmd.effort).max() <= 25.0
    bad = np.zeros(6)
    bad[2] = np.nan
    cmd = task.update(1e-3, state, bad)  # a fault, not an exception
    assert task.fault["kind"] == "force" and cmd.kind == "effort" and np.all(np.isfinite(cmd.effort))
    task.clear_fault()
    assert task.fault is None
    task.update(2e-3, state, np.zeros(6), force_time=-0.01)  # 12 ms old
    assert task.fault["kind"] == "stale"
    # Unguarded, the same NaN is a ValueError that names the component.
    with pytest.raises(ValueError, match=r"wrench\[2\] = NaN is not finite"):
        seven({"kind": "impedance"}).update(0.0, state, bad)
