"""A Ray Tune study of the GA's settings: each trial is one impadm.train run.

The study varies the GA's population and its mutation operator on a small training set (two
stiffnesses, two steps of 0.2 s) and reports each trial's F (lower is better); the last line
printed is the study as JSON. Each trial runs impadm.train in a Ray worker (1 CPU, the Rust core
on one thread), so trials run in parallel across the cluster.

    python crates/py/examples/ray_tune_train.py                      # Ray on this machine
    python crates/py/examples/ray_tune_train.py --address HOST:6379  # a cluster
    python crates/py/examples/ray_tune_train.py --trials 2 --generations 2   # what the tests run

Needs ray[tune] (pip install "ray[tune]==2.61.0"). A real study would use the thesis's set
(configs/) and more generations; the trial function is the same.
"""

import argparse
import json
import tempfile

#: The settings studied, in the order trials are taken.
STUDY = [
    {"population": 12, "mutation": "gaussian"},
    {"population": 12, "mutation": "adaptive_feasible"},
    {"population": 24, "mutation": "gaussian"},
    {"population": 24, "mutation": "adaptive_feasible"},
]


def config_text(population: int, mutation: str, generations: int) -> str:
    """The training configuration of one trial (TOML, docs/TRAINING.md)."""
    return f"""
title = "tune trial"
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
population = {population}
mutation = "{mutation}"
max_generations = {generations}
"""


def trial(config):
    """One trial: a training run; reports its F, evaluations and generations."""
    import impadm
    from ray import tune

    s = config["settings"]
    r = impadm.train(config_text(s["population"], s["mutation"], config["generations"]))
    tune.report({"F": r["F"], "evaluations": r["evaluations"],
                 "generations": len(r["log"]["best"])})


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--address", default=None, help="a Ray cluster's address (default: local)")
    p.add_argument("--trials", type=int, default=len(STUDY), help="settings to try (1-4)")
    p.add_argument("--generations", type=int, default=20, help="GA generations per trial")
    p.add_argument("--storage", default=None, help="Tune's results folder (default: a temporary one)")
    a = p.parse_args()
    if not 1 <= a.trials <= len(STUDY):
        p.error(f"--trials {a.trials}: must lie in 1..={len(STUDY)}")
    if a.generations < 1:
        p.error(f"--generations {a.generations}: must be at least 1")

    import ray
    from ray import tune

    ray.init(address=a.address, log_to_driver=False)
    storage = a.storage or tempfile.mkdtemp(prefix="impadm-tune-")
    tuner = tune.Tuner(
        trial,
        param_space={"settings": tune.grid_search(STUDY[: a.trials]), "generations": a.generations},
        tune_config=tune.TuneConfig(metric="F", mode="min"),
        run_config=tune.RunConfig(storage_path=storage, name="impadm_ga_settings", verbose=0),
    )
    results = tuner.fit()
    trials = []
    for r in results:
        if r.error:
            raise SystemExit(f"a trial failed: {r.error}")
        trials.append({"config": r.config["settings"], "F": r.metrics["F"],
                       "evaluations": r.metrics["evaluations"]})
    best = results.get_best_result()
    for t in sorted(trials, key=lambda t: t["F"]):
        print(f"F = {t['F']:.6g}  population {t['config']['population']:3d}  "
              f"mutation {t['config']['mutation']}")
    print(json.dumps({"best": best.config["settings"], "trials": trials}))


if __name__ == "__main__":
    main()
