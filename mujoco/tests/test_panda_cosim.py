"""impadm.TaskController on the 7-DOF arm in MuJoCo (issue 19): short runs that check the claims
`run_panda.py` measures at length — the interpolation's ends, the transfer's torque continuity,
the posture — and the stiffness profiles the runs apply."""

import math

import numpy as np
import pytest

from impadm_mujoco import panda_cosim as pc
from impadm_mujoco import panda_experiments as px


def short(ke, controller, duration=0.3, noise=None):
    sc = pc.scenario(ke, controller, step=px.STEP, duration=duration)
    if noise is not None:
        sc["sensor"] = {"noise": noise}
    return sc


def test_the_task_frame_presses_into_the_surface_at_the_initial_contact():
    g = pc.geometry()
    n = g["frame"][:, 0]
    assert np.allclose(g["frame"].T @ g["frame"], np.eye(3), atol=1e-12)
    assert np.linalg.det(g["frame"]) == pytest.approx(1.0)
    # n̂ points into the surface: down and forward at 45°.
    assert n == pytest.approx([math.sqrt(0.5), 0.0, -math.sqrt(0.5)])
    # A step along n̂ compresses the surface: the measured force along n̂ is negative (it pushes back).
    r = pc.run(short(3200.0, {"kind": "impedance"}, duration=0.2, noise=0.0), 0)
    assert r.status == "finished"
    assert r.position[-1] > 0.005 and r.force[-2] < -10.0


def test_soft_contact_favours_admittance_and_stiff_contact_impedance():
    j = {}
    for ke in (10.0, 3200.0):
        for kind in ("impedance", "admittance"):
            r = pc.run(short(ke, {"kind": kind}, duration=0.5), 0, noise_seed=1001)
            assert r.status == "finished", r.status
            j[ke, kind] = r.cost
    assert j[10.0, "admittance"] < j[10.0, "impedance"] / 5
    assert j[3200.0, "impedance"] < j[3200.0, "admittance"] / 3


def test_the_transfer_is_torque_continuous_on_the_7dof_arm():
    r = pc.run(short(1500.0, {"kind": "hybrid", "duty": 0.6}, duration=0.3, noise=0.0), 0)
    jumps = pc.switch_jumps(r)
    assert jumps["to_admittance"]["count"] == 15
    # At impedance → admittance switches the torque changes as little as between impedance samples;
    # at admittance → impedance (no transfer) it jumps an order of magnitude more.
    assert jumps["to_admittance"]["median"] <= 1.25 * jumps["within_impedance"]["median"]
    assert jumps["to_impedance"]["median"] > 5 * jumps["to_admittance"]["median"]


def test_the_posture_stays_bounded():
    c = px.checks(duration=2.0)
    assert c["status"] == "finished"
    w = c["posture_windows"]
    assert len(w) == 1 and w[0] < 0.2
    assert max(c["orientation_windows"]) < 0.01  # the tool's orientation held within 10 mrad


def test_the_network_and_the_estimated_map_run_on_the_7dof_arm(tmp_path):
    m = tmp_path / "map.csv"
    m.write_text("stiffness,duty,cost\n10,1.0,0\n1500,0.4,0\n3200,0.1,0\n")
    for c in (px.network_controller(), px.estimated_controller(str(m))):
        r = pc.run(short(1500.0, c, duration=0.2), 0)
        assert r.status == "finished" and r.cost is not None
        assert 0.0 < np.mean(r.duty[:-1]) < 1.0


def test_stiffness_profiles_match_the_scenario_definitions():
    exp = pc.profile({"kind": "exponential", "from": 4500.0, "to": 300.0, "start": 0.5, "tau": 0.3})
    assert exp(0.2) == 4500.0 and exp(0.8) == pytest.approx(300 + 4200 * math.exp(-1.0))
    rel = pc.profile({"kind": "exponentials", "initial": 4500.0, "times": [0.5, 1.0], "values": [300.0, 2000.0], "tau": 0.3})
    at1 = 300 + 4200 * math.exp(-0.5 / 0.3)
    assert rel(0.4) == 4500.0 and rel(1.0) == pytest.approx(at1)
    assert rel(1.0 - 1e-9) == pytest.approx(at1, rel=1e-6)  # continuous at a breakpoint
    assert rel(1.3) == pytest.approx(2000 + (at1 - 2000) * math.exp(-1.0))
    assert pc.profile({"kind": "piecewise", "times": [0.0, 0.5], "values": [10.0, 3000.0]})(0.7) == 3000.0
    assert pc.profile(1200)(3.0) == 1200.0
    with pytest.raises(ValueError, match="environment.stiffness.kind"):
        pc.profile({"kind": "sine"})
