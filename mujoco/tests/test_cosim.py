"""impadm's controllers against MuJoCo: the co-simulation agrees with impadm's own simulator
where the physics is the same, and its sensor does what MODEL §3 says."""

import numpy as np
import pytest

import impadm
from impadm_mujoco import cosim
from impadm_mujoco import experiments as ex


@pytest.mark.parametrize(
    "plant, ke, n",
    [("mass", 1300.0, 0.6), ("mass", 3200.0, 1.0), ("mass", 10.0, 0.0), ("arm", 1400.0, 0.6), ("arm", 10.0, 1.0), ("arm", 3200.0, 0.0)],
)
def test_noise_free_cost_agrees_with_impadm(plant, ke, n):
    """Without noise the two simulators see the same inputs; what differs is the integrator
    (MuJoCo's RK4 at 50 µs against impadm's at 100 µs) and MuJoCo's soft dry friction."""
    sc = ex.scenario(plant, ke, ex.duty_controller(n))
    sc["sensor"] = {"noise": 0.0}
    mj = cosim.run(sc, 0)
    own = impadm.simulate(sc, run=0)
    assert mj.status == "finished"
    assert mj.cost == pytest.approx(own.cost, rel=0.02)
    # The trajectories, not only their costs: the normal position to within 0.2 mm.
    np.testing.assert_allclose(mj.position, own.position, atol=2e-4)


def test_noise_is_drawn_here_and_changes_the_run():
    sc = ex.scenario("mass", 1300.0, ex.duty_controller(0.6))
    a = cosim.run(sc, 0, noise_seed=1001)
    b = cosim.run(sc, 0, noise_seed=1002)
    c = cosim.run(sc, 0, noise_seed=1001)
    assert a.cost == c.cost  # deterministic for a seed
    assert a.cost != b.cost
    # 1 N of noise on the measured force: its sample spread over the run is about σ.
    quiet = dict(sc, sensor={"noise": 0.0})
    q = cosim.run(quiet, 0)
    assert np.std(a.force[:-1] - q.force[:-1]) == pytest.approx(1.0, rel=0.25)


def test_sensor_delay_line_reads_late_and_interpolates():
    line = cosim.DelayLine(0.002, 1, 64)
    for i in range(41):
        line.push(i * 1e-4, [float(i)])  # the value is the time in units of 0.1 ms
    assert line.read(0.001)[0] == 0.0  # before t = 0: zero
    assert line.read(0.003)[0] == pytest.approx(10.0)
    assert line.read(0.00305)[0] == pytest.approx(10.5)
    with pytest.raises(ValueError, match="sensor.delay"):
        _fill_and_read(cosim.DelayLine(0.01, 1, 8))  # 10 ms of delay in an 8-slot line


def _fill_and_read(line):
    for i in range(200):
        line.push(i * 1e-4, [0.0])
    return line.read(200e-4)


def test_hybrid_duty_and_phase_are_recorded():
    sc = ex.scenario("mass", 1300.0, ex.duty_controller(0.6))
    r = cosim.run(sc, 0)
    assert set(np.unique(r.phase[:-1])) == {0, 1}
    # 12 of every 20 samples admittance.
    assert r.phase[:1000].mean() == pytest.approx(0.6, abs=1e-9)
    assert np.all(r.duty[:1000] == pytest.approx(0.6))


def test_bad_input_names_the_field():
    sc = ex.scenario("mass", 1300.0, ex.duty_controller(0.6))
    sc["environment"]["stiffness"] = {"kind": "ramp", "from": 10, "to": 3000, "start": 0.2, "end": 0.8}
    with pytest.raises(ValueError, match="environment.stiffness"):
        cosim.run(sc, 0)
    with pytest.raises(ValueError, match="run = 3"):
        cosim.run(ex.scenario("mass", 10.0, ex.duty_controller(0.0)), 3)
