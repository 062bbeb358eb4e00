"""Errors name the key (or argument) and the value; long calls stop on Ctrl-C."""

import _thread
import signal
import threading
import time

import numpy as np
import pytest

import impadm

BASE = {"environment": {"stiffness": 1300}, "controller": {"kind": "hybrid", "duty": 0.6}}


def test_scenario_errors_are_the_clis_messages(cli, root):
    path = "scenarios/fig2_11_mass_ke1300.toml"
    for bad in ["controller.duty=2", "environment.stiffness=-3", "sensor.delay=-1", "timing.substeps=0"]:
        p = cli("simulate", path, "--set", bad, "--out", "/nonexistent/never", "--quiet", check=False)
        assert p.returncode != 0
        expected = p.stderr.strip().splitlines()[0].removeprefix("error: ")
        with pytest.raises(impadm.ScenarioError) as e:
            impadm.simulate(path, set=[bad])
        assert str(e.value) == expected
        assert isinstance(e.value, ValueError)


@pytest.mark.parametrize(
    "patch, words",
    [
        ({"controller": {"kind": "hybrid", "duty": 1.5}}, ["controller.duty", "1.5"]),
        ({"environment": {"stiffnes": 10}}, ["stiffnes"]),
        ({"plant": "crane"}, ["plant", "crane"]),
        ({"sensor": {"noise": -1.0}}, ["sensor.noise", "-1"]),
        ({"controller": {"kind": "hybrid", "duty": None}}, ["controller.duty", "None"]),
        ({"timing": {"sample_period": "fast"}}, ["timing.sample_period", "fast"]),
    ],
)
def test_bad_dict_values_raise_scenario_error_naming_key_and_value(patch, words):
    d = {**BASE, **patch}
    for f in (impadm.resolve, impadm.simulate, impadm.Controller):
        with pytest.raises(impadm.ScenarioError) as e:
            f(d)
        for w in words:
            assert w in str(e.value), (w, str(e.value))


def test_bad_scenarios_and_runs():
    with pytest.raises(impadm.ScenarioError, match="invalid TOML"):
        impadm.resolve("[controller\nkind=1")
    with pytest.raises(impadm.ScenarioError, match="no such file"):
        impadm.resolve("missing.toml")
    with pytest.raises(TypeError, match="scenario"):
        impadm.resolve(42)
    with pytest.raises(impadm.ScenarioError, match="--set controller.duty"):
        impadm.resolve(BASE, set=["controller.duty"])
    with pytest.raises(ValueError, match='run: no run is named "x"'):
        impadm.simulate(BASE, run="x")
    with pytest.raises(ValueError, match="run: index 3 is out of range"):
        impadm.Controller(BASE, run=3)


def test_bad_update_and_drive_arguments_name_the_argument_and_value(root):
    mass = impadm.Controller(BASE)
    with pytest.raises(TypeError, match=r"update: position must be a float for the mass plant, got list \[1, 2\]"):
        mass.update(0.0, [1, 2], 0.0, 0.0)
    with pytest.raises(TypeError, match="update: force must be a float"):
        mass.update(0.0, 0.0, 0.0, "1 N")
    with pytest.raises(ValueError, match="update: velocity = NaN is not finite"):
        mass.update(0.0, 0.0, float("nan"), 0.0)
    with pytest.raises(TypeError, match="update: reference must be None or a tuple"):
        mass.update(0.0, 0.0, 0.0, 0.0, reference=(1.0, 2.0))
    with pytest.raises(TypeError, match="drive: cmd must be an impadm.Command"):
        mass.drive(3.0, 0.0, 0.0, 0.0, 0.0)

    arm = impadm.Controller(root / "scenarios/fig3_3_arm_ke1400.toml")
    q = np.radians([90.0, -120.0])
    with pytest.raises(ValueError, match=r"update: position must be q .* got an array of shape \(3,\)"):
        arm.update(0.0, np.zeros(3), [0, 0], [0, 0])
    with pytest.raises(ValueError, match=r"update: force must be .* got ndarray of shape \(2, 2\)"):
        arm.update(0.0, q, [0, 0], np.zeros((2, 2)))
    with pytest.raises(ValueError, match="update: velocity must be"):
        arm.update(0.0, q, 0.0, [0, 0])
    with pytest.raises(ValueError, match=r"update: position\[1\] = inf is not finite"):
        arm.update(0.0, [0.0, float("inf")], [0, 0], [0, 0])
    with pytest.raises(ValueError, match="drive: cmd is a command of another plant"):
        arm.drive(mass.update(0.0, 0.0, 0.0, 0.0), 0.0, 0.0, q, [0, 0])


def test_an_unreachable_setpoint_raises_control_error(root):
    arm = impadm.Controller(root / "scenarios/fig3_3_arm_ke1400.toml", run="admittance")
    q = np.radians([90.0, -120.0])
    arm.update(0.0, q, [0, 0], [0, 0])
    with pytest.raises(impadm.ControlError, match="outside the arm's reachable workspace"):
        # A huge measured force pushes the admittance model's set-point out of reach.
        for k in range(1, 200):
            arm.update(k * 1e-3, q, [0, 0], [-1e6, 1e6])


def test_ctrl_c_interrupts_a_long_simulation_and_the_gil_is_released():
    # 1.2e7 plant steps: over a second of work, against the other thread's ~25 ms of ticks.
    long = {**BASE, "duration": 1200.0}
    ticks = []
    done = threading.Event()

    def other_thread():
        # Python code runs beside the simulation (the GIL is released) ...
        while not done.is_set() and len(ticks) < 10:
            ticks.append(time.perf_counter())
            time.sleep(0.002)
        # ... and Ctrl-C reaches it.
        _thread.interrupt_main()

    t = threading.Thread(target=other_thread)
    # A process started in the background by a non-interactive shell inherits SIGINT ignored,
    # and Python then leaves it so: interrupt_main() would do nothing. Ctrl-C's handler, as an
    # interactive Python has it, for the test's duration.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    start = time.perf_counter()
    t.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            impadm.simulate(long)
    finally:
        signal.signal(signal.SIGINT, previous)
    elapsed = time.perf_counter() - start
    done.set()
    t.join()
    assert len(ticks) == 10
    assert elapsed < 5.0, elapsed


def test_values_no_run_uses_warn_as_the_cli_does():
    d = {"environment": {"stiffness": 100}, "controller": {"kind": "impedance", "duty": 0.6}}
    with pytest.warns(UserWarning, match=r'controller.duty = 0.6 is ignored: controller.kind = "impedance"'):
        impadm.resolve(d)
