"""impadm.sweep and impadm.evaluate against the CLI's files for the same inputs."""

import csv
import json
import math

import numpy as np
import pytest

import impadm


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: [r[k] for r in rows] for k in rows[0]}


def floats(col):
    return np.array([math.inf if v == "inf" else float(v) for v in col])


def test_sweep_gives_the_clis_points_and_optimal_map(cli, root, tmp_path):
    scenario = "scenarios/sweep_mass_steps.toml"
    out = tmp_path / "sweep"
    cli("sweep", scenario, "--grid", "environment.stiffness=100:3100:1500",
        "--grid", "controller.duty=0:1:0.25", "--set", "duration=0.5", "--out", out, "--quiet")
    points = read_csv(out / "points.csv")
    optimal = read_csv(out / "optimal.csv")
    calls = []
    ours = impadm.sweep(root / scenario,
                        {"environment.stiffness": "100:3100:1500", "controller.duty": [0, 0.25, 0.5, 0.75, 1]},
                        set=["duration=0.5"], threads=2, progress=lambda d, t: calls.append((d, t)))
    assert calls[-1] == (15, 15)
    assert ours["keys"] == ["environment.stiffness", "controller.duty"]
    assert ours["runs"] == ["up", "down"]
    p = ours["points"]
    np.testing.assert_array_equal(p["environment.stiffness"], floats(points["environment.stiffness"]))
    np.testing.assert_array_equal(p["controller.duty"], floats(points["controller.duty"]))
    np.testing.assert_array_equal(p["cost"], floats(points["cost"]))
    np.testing.assert_array_equal(p["cost_up"], floats(points["cost_up"]))
    np.testing.assert_array_equal(p["stable"], [v == "true" for v in points["stable"]])
    assert p["label"] == points["label"] and p["label_down"] == points["label_down"]
    o = ours["optimal"]
    np.testing.assert_array_equal(o["stiffness"], floats(optimal["stiffness"]))
    np.testing.assert_array_equal(o["duty"], floats(optimal["duty"]))
    np.testing.assert_array_equal(o["cost"], floats(optimal["cost"]))
    m = ours["cost_map"]
    assert m["cost"].shape == (5, 3)
    assert m["cost"].min() == o["cost"].min()
    # A list of --grid strings, on one thread, gives the same numbers.
    again = impadm.sweep(str(root / scenario),
                         ["environment.stiffness=100:3100:1500", "controller.duty=0:1:0.25"],
                         set=["duration=0.5"], threads=1)
    np.testing.assert_array_equal(again["points"]["cost"], p["cost"])


def test_sweep_errors_name_the_grid_argument(root):
    with pytest.raises(impadm.ScenarioError, match="controller.duty=0:1:0"):
        impadm.sweep(root / "scenarios/sweep_mass_steps.toml", ["controller.duty=0:1:0"])
    with pytest.raises(impadm.ScenarioError, match=r"at grid point 1 of 2 \(environment.stiffness=-5\)"):
        impadm.sweep(root / "scenarios/sweep_mass_steps.toml", {"environment.stiffness": [-5, 10]})
    with pytest.raises(ValueError, match="threads = 0"):
        impadm.sweep(root / "scenarios/sweep_mass_steps.toml", {"seed": [1, 2]}, threads=0)
    with pytest.raises(ValueError, match="swept by grid"):
        impadm.sweep(root / "scenarios/sweep_mass_steps.toml", {"seed": [1, 2]}, set=["seed=3"])


@pytest.mark.parametrize(
    "args, kwargs",
    [
        (["--duty", "0.6"], {"duty": 0.6}),
        (["weights/mass/weights.json"], {"policy": "weights/mass/weights.json"}),
        (["maps/mass_optimal.csv"], {"policy": "maps/mass_optimal.csv"}),
        (["admittance"], {"policy": "admittance"}),
    ],
)
def test_evaluate_gives_the_clis_report(cli, root, tmp_path, monkeypatch, args, kwargs):
    monkeypatch.chdir(root)
    out = tmp_path / "e.json"
    cli("evaluate", *args, "--stiffness", "10,1300,3200", "--out", out, "--quiet")
    report = json.loads(out.read_text())
    ours = impadm.evaluate(**kwargs, stiffness=[10, 1300, 3200], threads=2)
    for k in ("F", "R", "R_fwd", "R_bwd", "failed_runs", "policy"):
        assert ours[k] == report[k], k
    runs = ours["runs"]
    assert list(runs["stiffness"]) == [r["stiffness"] for r in report["runs"]]
    assert list(runs["step"]) == [r["step"] for r in report["runs"]]
    assert [None if not f else c for c, f in zip(runs["cost"], runs["finished"])] == [
        r["cost"] for r in report["runs"]]
    assert runs["label"] == [r["label"] for r in report["runs"]]


def test_evaluate_sweep_gives_the_clis_report_and_map(cli, tmp_path):
    out = tmp_path / "s.json"
    cli("evaluate", "--sweep", "--stiffness", "10,3200", "--out", out, "--quiet")
    report = json.loads(out.read_text())
    optimal = read_csv(tmp_path / "s.optimal.csv")
    ours = impadm.evaluate(sweep=True, stiffness=[10, 3200])
    assert list(ours["fixed"]["duty"]) == [f["duty"] for f in report["fixed"]]
    assert list(ours["fixed"]["F"]) == [f["F"] for f in report["fixed"]]
    assert ours["fixed"]["R"].tolist() == [f["R"] for f in report["fixed"]]
    assert ours["best_fixed"] == report["best_fixed"]
    assert ours["per_stiffness_optimal"]["F"] == report["per_stiffness_optimal"]["F"]
    m = ours["per_stiffness_optimal"]["map"]
    np.testing.assert_array_equal(m["stiffness"], floats(optimal["stiffness"]))
    np.testing.assert_array_equal(m["duty"], floats(optimal["duty"]))
    np.testing.assert_array_equal(m["cost"], floats(optimal["cost"]))


def test_evaluate_errors(root):
    with pytest.raises(ValueError, match="name one policy"):
        impadm.evaluate()
    with pytest.raises(ValueError, match="duty = 1.5: must lie in"):
        impadm.evaluate(duty=1.5)
    with pytest.raises(ValueError, match='plant = "crane"'):
        impadm.evaluate(duty=0.5, plant="crane")
    with pytest.raises(ValueError, match="training set: .*stiffness"):
        impadm.evaluate(duty=0.5, stiffness=[-1.0])
    with pytest.raises(ValueError, match="policy: cannot read nothing.json"):
        impadm.evaluate("nothing.json")
    with pytest.raises(ValueError, match="the policy is for the arm but the configuration's plant is the mass"):
        impadm.evaluate(root / "weights/arm_table_5_4/weights.json", config=root / "configs/mass.toml")


STABILITY = """
title = "small"
[setup]
plant = "{plant}"
{setup}
[grid]
stiffness = [10, 1300, 3200]
duty = "grid"
periods = [0.01, 0.02]
delays = [0.0, 0.002]
"""


@pytest.mark.parametrize("plant, setup", [("mass", "mass = { viscous = 0.0, coulomb = 0.0 }"), ("arm", "")])
def test_stability_gives_the_clis_rho_csv(cli, tmp_path, plant, setup):
    cfg = tmp_path / f"stab_{plant}.toml"
    text = STABILITY.format(plant=plant, setup=setup)
    if plant == "arm":
        text = text.replace("periods = [0.01, 0.02]", "periods = [0.01]").replace("delays = [0.0, 0.002]", "delays = [0.002]")
    cfg.write_text(text)
    cli("stability", cfg, "--out", tmp_path / "out", "--quiet")
    rho = read_csv(tmp_path / "out" / "rho.csv")
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    calls = []
    ours = impadm.stability(cfg, threads=2, progress=lambda d, t: calls.append((d, t)))
    assert calls[-1][0] == calls[-1][1] == len(rho["rho"])
    assert ours["plant"] == plant
    for k, v in rho.items():
        if k == "converged":
            np.testing.assert_array_equal(ours["columns"][k], [x == "1" for x in v])
        else:
            np.testing.assert_array_equal(ours["columns"][k], floats(v), err_msg=k)
    # The same from the TOML text.
    again = impadm.stability(text, threads=1)
    np.testing.assert_array_equal(again["columns"]["rho"], ours["columns"]["rho"])
    assert len(ours["maps"]) == len(summary["maps"])
    for m, s in zip(ours["maps"], summary["maps"]):
        assert m["period"] == s["period"] and m["delay"] == s["delay"]
        assert [None if math.isnan(x) else x for x in m["max_stable_duty"]] == [
            d["duty"] for d in s["max_stable_duty"]]


def test_stability_errors_name_the_key_and_value(tmp_path):
    with pytest.raises(impadm.ScenarioError, match=r"grid.stiffness\[0\]"):
        impadm.stability(STABILITY.format(plant="mass", setup="").replace("[10, 1300", "[-10, 1300"))
