"""impadm.train against `impadm train` for the same configuration."""

import csv
import json

import numpy as np
import pytest

import impadm

CONFIG = """
title = "tiny"
plant = "mass"
seed = 3
[training_set]
stiffness = [10, 3200]
steps = [0.5, -0.5]
duration = 0.2
noise_seed = 1
[bounds]
hidden_lower = [-1500, -100, -10]
hidden_upper = [1500, 100, 10]
[optimizer]
kind = "ga"
population = 12
max_generations = 4
"""


def test_train_gives_the_clis_weights_and_log(cli, tmp_path):
    cfg = tmp_path / "tiny.toml"
    cfg.write_text(CONFIG)
    cli("train", cfg, "--out", tmp_path / "out", "--quiet")
    weights = json.loads((tmp_path / "out" / "weights.json").read_text())
    evaluation = json.loads((tmp_path / "out" / "evaluation.json").read_text())
    with open(tmp_path / "out" / "log.csv", newline="") as f:
        log = list(csv.DictReader(f))
    calls = []
    ours = impadm.train(cfg, progress=lambda g, limit: calls.append((g, limit)))
    assert ours["finished"] and ours["plant"] == "mass"
    assert ours["parameters"].tolist() == weights["parameters"]
    assert ours["F"] == evaluation["F"] and ours["R"] == evaluation["R"]
    assert ours["evaluations"] == weights["provenance"]["evaluations"]
    np.testing.assert_array_equal(ours["log"]["best"], [float(r["best"]) for r in log])
    np.testing.assert_array_equal(ours["log"]["mean"], [float(r["mean"]) for r in log])
    assert len(calls) == len(log) and calls[-1][1] == 4
    # The weights it returns load as a policy and evaluate to the same F.
    w = tmp_path / "w.json"
    w.write_text(ours["weights_json"])
    e = impadm.evaluate(w, config=CONFIG)
    assert e["F"] == ours["F"]
    # Another seed, a stop after two generations.
    short = impadm.train(CONFIG, seed=4, stop_after=2)
    assert not short["finished"] and len(short["log"]["best"]) == 2


def test_train_errors_name_the_key():
    with pytest.raises(impadm.ScenarioError, match="optimizer.population"):
        impadm.train(CONFIG.replace("population = 12", "population = -1"))
    def stop(g, limit):
        raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        impadm.train(CONFIG, progress=stop)
