"""impadm.Controller inside the safety layer ([safety], docs/MODEL.md §17): faults instead of
exceptions, the fallback, staleness, recovery, counters, and the bumpless retarget."""

import math

import pytest

import impadm

BASE = {
    "plant": "mass",
    "seed": 1,
    "controller": {"kind": "hybrid", "duty": 0.6},
    "environment": {"stiffness": 1300},
}


def with_safety(**guards):
    return {**BASE, "safety": guards}


def test_without_guards_a_nan_is_an_error_and_with_one_a_fault():
    plain = impadm.Controller(BASE)
    assert not plain.guarded
    with pytest.raises(ValueError, match="force = NaN is not finite"):
        plain.update(0.0, 0.0, 0.0, math.nan)
    c = impadm.Controller(with_safety(recover_after=0.005))
    assert c.guarded
    ok = c.update(0.0, 0.001, 0.0, -1.3)
    cmd = c.update(0.001, 0.001, 0.0, math.nan)
    # The fallback: the impedance law on the last good force, an effort.
    assert cmd.kind == "effort" and math.isfinite(cmd.effort)
    assert ok.kind == "effort"
    assert c.fault == {"kind": "force", "time": 0.001, "age": 0.0}
    assert c.phase == "impedance" and c.duty == 0.0
    # Five good samples later (recover_after = 5 ms) it clears by itself and the hybrid resumes.
    for k in range(2, 9):
        c.update(k * 1e-3, 0.001, 0.0, -1.3)
    assert c.fault is None
    a = c.activity
    assert (a["faults"], a["recoveries"]) == (1, 1)
    assert 5 <= a["fallback"] <= 7, a


def test_a_stale_force_is_a_fault_with_its_age_and_clear_fault_returns_it():
    c = impadm.Controller(with_safety(stale_after=0.003))
    c.update(0.0, 0.0, 0.0, 0.0, force_time=0.0)
    c.update(0.004, 0.0, 0.0, 0.0, force_time=0.0)
    f = c.fault
    assert f["kind"] == "stale" and f["time"] == 0.004
    assert abs(f["age"] - 0.004) < 1e-15
    assert c.clear_fault() == f
    assert c.fault is None and c.clear_fault() is None


def test_effort_saturation_through_python():
    c = impadm.Controller({**with_safety(effort_limit=5.0), "controller": {"kind": "impedance"}})
    cmd = c.update(0.0, 0.0, 0.0, 0.0)  # the 0.5 m step: 50 N unsaturated
    assert cmd.effort == 5.0
    assert c.activity["saturated"] == 1


def test_retarget_ramps_with_or_without_guards_and_refuses_bad_values():
    def biggest_jump(scenario, ramp):
        c = impadm.Controller(
            {**scenario, "controller": {"kind": "impedance"}, "safety": {**scenario.get("safety", {}), "retarget_time": ramp}}
        )
        efforts = []
        for k in range(300):
            if k == 100:
                c.retarget(0.8, 2 * 0.7 * math.sqrt(400 * 0.8), 400.0)
            efforts.append(c.update(k * 1e-3, 0.03, 0.0, -1300 * 0.03).effort)
        return max(abs(b - a) for a, b in zip(efforts[95:], efforts[96:]))

    for scenario in (BASE, with_safety(effort_limit=1e9)):
        instant, ramped = biggest_jump(scenario, 0.0), biggest_jump(scenario, 0.1)
        assert instant > 10 * ramped, (instant, ramped)
    c = impadm.Controller(BASE)
    with pytest.raises(ValueError, match="target.stiffness"):
        c.retarget(0.8, 10.0, -1.0)
    with pytest.raises(ValueError, match="tangential"):
        c.retarget(0.8, 10.0, 100.0, tangential=(1.0, 10.0, 100.0))


def test_a_bad_guard_names_its_field():
    with pytest.raises(impadm.ScenarioError, match="safety.effort_limit"):
        impadm.Controller(with_safety(effort_limit=-1.0))


def test_the_arm_takes_nan_measurements_with_a_guard():
    c = impadm.Controller(
        {"plant": "arm", "controller": {"kind": "admittance"}, "environment": {"stiffness": 700}, "safety": {"stale_after": 0.01}}
    )
    q = [0.6, 1.2]
    cmd = c.update(0.0, q, [0.0, 0.0], [math.nan, 0.0])
    assert cmd.kind == "effort"
    assert all(math.isfinite(e) for e in cmd.effort)
    assert c.fault["kind"] == "force"
