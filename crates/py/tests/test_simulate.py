"""impadm.simulate and impadm.resolve against the CLI's files for the same scenario."""

import csv
import json
import tomllib

import numpy as np
import pytest

import impadm


def read_trace(path):
    """trace.csv as {run: {column: array}}."""
    runs = {}
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        for row in reader:
            cols = runs.setdefault(row[0], {h: [] for h in header[1:]})
            for h, v in zip(header[1:], row[1:]):
                cols[h].append(float(v))
    return {r: {h: np.array(v) for h, v in c.items()} for r, c in runs.items()}


@pytest.mark.parametrize(
    "scenario, sets",
    [
        ("scenarios/fig2_11_mass_ke1300.toml", []),
        ("scenarios/fig3_3_arm_ke1400.toml", []),
        ("scenarios/estimate_mass.toml", ["duration=0.3"]),
        ("scenarios/fig6_10_mass_piecewise.toml", []),
        # The safety layer: a NaN force burst, unguarded and guarded (NaN traces compare equal).
        ("scenarios/safety_mass_glitch.toml", []),
        ("scenarios/safety_arm_glitch.toml", []),
    ],
)
def test_simulate_gives_the_cli_numbers_bit_for_bit(cli, root, tmp_path, scenario, sets):
    out = tmp_path / "out"
    args = ["simulate", scenario, "--out", out, "--quiet"]
    for s in sets:
        args += ["--set", s]
    cli(*args)
    trace = read_trace(out / "trace.csv")
    summary = {r["name"]: r for r in json.loads((out / "summary.json").read_text())["runs"]}
    results = impadm.simulate(root / scenario, set=sets)
    assert [r.name for r in results] == list(summary)
    for r in results:
        s, c = summary[r.name], trace[r.name]
        assert r.cost == s["cost"]
        assert r.label == s["label"]
        assert r.failure == s["failure"]
        assert (r.status == "finished") == s["stable"]
        assert len(r.t) == s["samples"]
        np.testing.assert_array_equal(r.t, c["t"])
        np.testing.assert_array_equal(r.position, c["x"])
        np.testing.assert_array_equal(r.reference, c["x_ref"])
        np.testing.assert_array_equal(r.command, c["x_cmd"])
        np.testing.assert_array_equal(r.duty, c["duty"])
        np.testing.assert_array_equal(r.phase, c["phase"].astype(np.int8))
        assert r.phase.dtype == np.int8 and r.t.dtype == np.float64
        if r.plant == "mass":
            np.testing.assert_array_equal(r.force, c["force_measured"])
            np.testing.assert_array_equal(r.true_force, c["force"])
            np.testing.assert_array_equal(r.effort, c["command"])
            np.testing.assert_array_equal(r.state[:, 1], c["v"])
        else:
            np.testing.assert_array_equal(r.force[:, 0], c["force_measured_x"])
            np.testing.assert_array_equal(r.force[:, 1], c["force_measured_y"])
            np.testing.assert_array_equal(r.effort[:, 0], c["tau1"])
            np.testing.assert_array_equal(r.effort[:, 1], c["tau2"])
            np.testing.assert_array_equal(r.state[:, 0], c["q1"])
            np.testing.assert_array_equal(r.state[:, 3], c["q2_dot"])


def test_resolve_equals_the_cli_resolved_toml(cli, root, tmp_path):
    scenario = "scenarios/fig4_9_arm_ke1500.toml"
    cli("simulate", scenario, "--out", tmp_path / "o", "--quiet", "--set", "seed=7")
    resolved = tomllib.loads((tmp_path / "o" / "scenario.resolved.toml").read_text())
    ours = impadm.resolve(str(root / scenario), set=["seed=7"])
    assert ours == resolved["runs"]
    assert all("name" in r for r in ours)


def test_a_scenario_as_path_text_or_dict_gives_the_same_runs(root):
    path = root / "scenarios/fig2_11_mass_ke1300.toml"
    as_path = impadm.simulate(path, run="hybrid n=0.6")
    as_str_path = impadm.simulate(str(path), run=3)
    text = "seed = 1\n[controller]\nkind = 'hybrid'\nduty = 0.6\n[environment]\nstiffness = 1300\n"
    as_text = impadm.simulate(text, run=0)
    as_dict = impadm.simulate(
        {"seed": 1, "controller": {"kind": "hybrid", "duty": 0.6}, "environment": {"stiffness": 1300}},
        run=-1,
    )
    assert as_path.name == as_str_path.name == "hybrid n=0.6"
    # The file's run and the one-run text describe the same experiment (README: J = 1.1840e-6).
    assert as_path.cost == as_str_path.cost == as_text.cost == as_dict.cost
    assert f"{as_dict.cost:.4e}" == "1.1840e-06"
    np.testing.assert_array_equal(as_text.position, as_dict.position)


def test_dict_values_may_be_numpy_and_lists(root):
    d = {
        "environment": {"stiffness": {"kind": "piecewise", "times": np.array([0.0, 0.5]),
                                      "values": [np.float64(100.0), 2000]}},
        "controller": {"kind": "impedance"},
        "duration": np.float64(0.2),
    }
    (r,) = impadm.simulate(d)
    assert r.status == "finished" and len(r.t) == 201


def test_progress_reports_every_sample_and_its_exception_propagates():
    calls = []
    impadm.simulate({"environment": {"stiffness": 100}, "controller": {"kind": "admittance"},
                     "duration": 5.0}, progress=lambda done, total: calls.append((done, total)))
    assert calls[-1] == (5001, 5001)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)

    def stop(done, total):
        raise RuntimeError(f"stop at {done}")

    with pytest.raises(RuntimeError, match="stop at"):
        impadm.simulate({"environment": {"stiffness": 100}, "duration": 5.0,
                         "controller": {"kind": "impedance"}}, progress=stop)
