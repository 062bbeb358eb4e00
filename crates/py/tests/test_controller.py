"""impadm.Controller in a Python loop against the Rust simulator (impadm.simulate)."""

import math

import numpy as np
import pytest

import impadm

# The nominal 1-DOF plant (MODEL §4) with the force sensor exact: no delay, no noise.
M, CV, FC = 1.0, 1.0, 3.0


def exact_mass(controller, ke=1300.0, duration=1.0):
    return {
        "plant": "mass",
        "duration": duration,
        "controller": controller,
        "environment": {"stiffness": ke},
        "sensor": {"delay": 0.0, "noise": 0.0},
    }


def python_loop(ctl, ke, samples, substeps=10):
    """The plant m ẍ = F − k_e x − c_v ẋ − F_c sign(ẋ) by RK4 in Python, F from ctl.drive at every
    stage; the controller sees x, ẋ and the exact contact force −k_e x at each sample."""
    T = ctl.sample_period
    h = T / substeps
    x, v = 0.0, 0.0
    xs = [x]
    ctl.reset()

    def f(t, x, v, cmd, tk):
        force = ctl.drive(cmd, t, tk, x, v)
        sign = (v > 0) - (v < 0)
        return v, (force - ke * x - CV * v - FC * sign) / M

    for k in range(samples):
        tk = k * T
        cmd = ctl.update(tk, x, v, -ke * x)
        for s in range(substeps):
            t = tk + s * h
            k1 = f(t, x, v, cmd, tk)
            k2 = f(t + h / 2, x + h / 2 * k1[0], v + h / 2 * k1[1], cmd, tk)
            k3 = f(t + h / 2, x + h / 2 * k2[0], v + h / 2 * k2[1], cmd, tk)
            k4 = f(t + h, x + h * k3[0], v + h * k3[1], cmd, tk)
            x += h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
            v += h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        xs.append(x)
    return np.array(xs)


def cost(x, x_ref, T):
    """J = ½ T [Σ e² − ½ (e_0² + e_N²)] (MODEL §11)."""
    e2 = (x - x_ref) ** 2
    return 0.5 * T * (e2.sum() - 0.5 * (e2[0] + e2[-1]))


@pytest.mark.parametrize(
    "controller",
    [
        {"kind": "impedance"},
        {"kind": "admittance"},
        {"kind": "hybrid", "duty": 0.6},
        {"kind": "hybrid", "duty": 0.35, "supervisor": {}},
        {"kind": "hybrid", "policy": "map", "map": "maps/mass_optimal.csv"},
        {"kind": "averaged", "duty": 0.6},
    ],
)
def test_a_python_rk4_loop_with_the_controller_gives_the_simulators_cost(root, monkeypatch, controller):
    monkeypatch.chdir(root)  # the map path is relative to the current folder for a dict
    ke = 1300.0
    scenario = exact_mass(controller, ke)
    sim = impadm.simulate(scenario, run=0)
    assert sim.status == "finished"
    ctl = impadm.Controller(scenario)
    assert ctl.plant == "mass" and ctl.sample_period == 0.001
    x = python_loop(ctl, ke, len(sim.t) - 1)
    np.testing.assert_allclose(x, sim.position, rtol=0, atol=1e-9)
    j = cost(x, sim.reference, ctl.sample_period)
    assert j == pytest.approx(sim.cost, rel=1e-6)


@pytest.mark.parametrize(
    "scenario, run",
    [
        ("scenarios/fig2_11_mass_ke1300.toml", "hybrid n=0.6"),
        ("scenarios/estimate_mass.toml", None),
        ("scenarios/fig3_3_arm_ke1400.toml", 2),
        ("scenarios/fig6_7_arm_neural_ke2100.toml", 0),
        ("scenarios/estimate_arm.toml", None),
    ],
)
def test_the_controller_fed_the_simulators_measurements_repeats_its_commands(root, scenario, run):
    """With delay and noise on: the Controller, given each sample's measured state and force from
    the simulator's trace, issues the command whose drive effort at t_k is the trace's, and the
    same duty and phase, for every run of the scenario (or the one named)."""
    path = root / scenario
    runs = [run] if run is not None else [r["name"] for r in impadm.resolve(path)]
    estimates = 0
    for name in runs:
        sim = impadm.simulate(path, run=name, set=["duration=0.4"])
        ctl = impadm.Controller(path, run=name, set=["duration=0.4"])
        mass = ctl.plant == "mass"
        for k in range(len(sim.t) - 1):
            t = sim.t[k]
            if mass:
                pos, vel = sim.state[k, 0], sim.state[k, 1]
            else:
                pos, vel = sim.state[k, :2], sim.state[k, 2:]
            cmd = ctl.update(t, pos, vel, sim.force[k])
            assert ctl.duty == sim.duty[k], (name, k)
            assert ctl.phase == ("impedance", "admittance")[sim.phase[k]], (name, k)
            effort = ctl.drive(cmd, t, t, pos, vel)
            np.testing.assert_array_equal(effort, sim.effort[k], err_msg=f"{name} k={k}")
        e = ctl.estimate
        if e is not None:
            estimates += 1
            assert set(e) == {"stiffness", "stiffness_std", "rest_position", "samples"}
            assert e["samples"] == len(sim.t) - 1
    if "estimate_" in scenario:
        assert estimates > 0


def test_command_fields_and_the_arms_geometry(root):
    ctl = impadm.Controller(root / "scenarios/fig3_3_arm_ke1400.toml", run="impedance")
    assert ctl.plant == "arm"
    q0 = np.radians([90.0, -120.0])
    np.testing.assert_allclose(ctl.contact_point, [0.7 * math.cos(q0[0]) + 0.5 * math.cos(q0.sum()),
                                                   0.7 * math.sin(q0[0]) + 0.5 * math.sin(q0.sum())])
    np.testing.assert_allclose(ctl.normal, [math.cos(math.pi / 4), -math.sin(math.pi / 4)])
    cmd = ctl.update(0.0, q0, np.zeros(2), (0.0, 0.0))
    assert cmd.kind == "effort" and cmd.effort.shape == (2,) and cmd.position is None
    # An explicit reference at the contact point, at rest: only gravity compensation remains.
    held = ctl.update(0.0, q0, [0.0, 0.0], [0.0, 0.0], reference=(0.0, 0.0, 0.0))
    assert not np.allclose(held.effort, cmd.effort)

    adm = impadm.Controller(root / "scenarios/fig3_3_arm_ke1400.toml", run="admittance")
    sp = adm.update(0.0, q0, [0.0, 0.0], [0.0, 0.0])
    assert sp.kind == "setpoint" and sp.effort is None
    np.testing.assert_allclose(sp.position, q0)  # starts at the plant state (MODEL §8)
    assert sp.velocity.shape == (2,)
    # The servo at the set-point, at rest: the model's gravity compensation only.
    tau = adm.drive(sp, 0.0, 0.0, q0, [0.0, 0.0])
    assert tau.shape == (2,) and np.all(np.isfinite(tau))

    m = impadm.Controller({"environment": {"stiffness": 10}, "controller": {"kind": "admittance"}})
    assert m.contact_point == 0.0 and m.normal == 1.0 and m.estimate is None
    sp = m.update(0.0, 0.0, 0.0, 0.0)
    assert sp.kind == "setpoint" and isinstance(sp.position, float)
    # k_p (x_d + ẋ_d (t − t_k) − x) − k_v ẋ
    f = m.drive(sp, 0.0005, 0.0, 0.001, 0.2)
    assert f == pytest.approx(1e6 * (sp.position + sp.velocity * 0.0005 - 0.001) - 1400 * 0.2)


def test_averaged_control_sends_blends_with_both_laws():
    """kind = "averaged" (MODEL §9a): every command carries the effort and the set-point, and the
    drive's force is (1 − n) effort + n servo."""
    ctl = impadm.Controller(exact_mass({"kind": "averaged", "duty": 0.6}, 1300.0))
    cmd = ctl.update(0.0, 0.0, 0.0, 0.0)
    assert cmd.kind == "blend" and cmd.weight == pytest.approx(0.6)
    assert cmd.effort is not None and cmd.position is not None and cmd.velocity is not None
    x, v, t = 0.001, 0.02, 0.0004
    servo = impadm.Controller(exact_mass({"kind": "admittance"}, 1300.0))
    sp = servo.update(0.0, 0.0, 0.0, 0.0)
    assert (sp.position, sp.velocity) == (cmd.position, cmd.velocity)
    want = 0.4 * cmd.effort + 0.6 * servo.drive(sp, t, 0.0, x, v)
    assert ctl.drive(cmd, t, 0.0, x, v) == pytest.approx(want, rel=1e-12)
    assert "blend" in repr(cmd)
