"""Training the duty network on the 7-DOF arm's MuJoCo runs through the Python package (issue 19
item 3: "trained on the 7-DOF runs through the Python package", for when the 2-link network does
not transfer).

The optimiser is impadm's own (`impadm.TrainSession`, ask/tell: CMA-ES here); the fitness of
each candidate is computed here, from MuJoCo runs of the 7-DOF arm under
`impadm.TaskController`, with the thesis's definition (eq 5.4-5.8, docs/MODEL.md §13): with one
command step, `F = Σ_i J_i` over the training stiffnesses, a run that does not finish costed at
the penalty. The search starts from the 2-link network (`weights/arm`): the bounds are the
thesis's second-stage narrowing around it, `x ± (0.15 |x| + 2)` per parameter (docs/TRAINING.md
`[refine]`), so CMA-ES's initial mean — drawn inside them — is near it. Fine-tuning rather than
training from scratch: a from-scratch run needs thousands of generations (the 2-link training's
3100), a MuJoCo run costs about 0.3 s.

The training set's noise is seed 1 (NumPy's generator, stream per run); every evaluation in
`panda_experiments` uses seeds 1001 and up and stiffnesses off this set.
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from . import panda_cosim as pc

ROOT = Path(__file__).resolve().parents[2]
STIFFNESSES = (10.0, 700.0, 1600.0, 3200.0)
STEP = 0.2
DURATION = 0.5
NOISE_SEED = 1
PENALTY = 100.0


def _base_weights() -> dict:
    return json.loads((ROOT / "weights" / "arm" / "weights.json").read_text())


def weights_file(parameters, path: Path, provenance: dict | None = None) -> Path:
    """A weights file (impadm-weights, the 2-link arm's structure) with these parameters."""
    w = _base_weights()
    w["parameters"] = [float(x) for x in parameters]
    w.pop("bounds", None)
    w["provenance"] = provenance or {"source": "mujoco/impadm_mujoco/panda_train.py (candidate)"}
    path.write_text(json.dumps(w, indent=2) + "\n")
    return path


def provenance(summary: dict) -> dict:
    """`summary` in the weights file's provenance fields (docs/TRAINING.md)."""
    return {
        "source": summary["source"],
        "optimizer": {"kind": "cmaes", "via": summary["optimizer"], "population": summary["population"], "generations": summary["generations"], "start": summary["start"]},
        "seed": summary["seed"],
        "training_set": summary["training_set"],
        "fitness": summary["F"],
        "evaluations": summary["evaluations"],
        "wall_time_s": round(summary["seconds"], 1),
        "date": time.strftime("%Y-%m-%d", time.gmtime()),
        "notes": (
            f"costs per stiffness {summary['costs']}; found at generation {summary['found_at_generation']}; "
            f"the start (weights/arm) had F = {summary['F_of_start']:.6e}, costs {summary['costs_of_start']}"
        ),
    }


def _fitness_job(args):
    parameters, stiffnesses, step, duration, noise_seed = args
    with tempfile.TemporaryDirectory() as d:
        path = weights_file(parameters, Path(d) / "w.json")
        costs = []
        for i, ke in enumerate(stiffnesses):
            sc = pc.scenario(ke, {"kind": "hybrid", "policy": "neural", "weights": str(path)}, step=step, duration=duration, seed=noise_seed)
            try:
                r = pc.run(sc, 0, noise_seed=noise_seed * 1000 + i)
                costs.append(r.cost if r.cost is not None else PENALTY)
            except Exception:  # a candidate the controller refuses: every run failed
                costs.append(PENALTY)
    return float(sum(costs)), costs


def config(generations: int, population: int, seed: int) -> dict:
    """The TrainSession configuration: the arm's network, CMA-ES, bounds around weights/arm."""
    x0 = np.asarray(_base_weights()["parameters"], float)
    width = 0.15 * np.abs(x0) + 2.0
    return {
        "plant": "arm",
        "seed": seed,
        "bounds": {"lower": list(x0 - width), "upper": list(x0 + width)},
        "optimizer": {"kind": "cmaes", "population": population, "max_generations": generations, "max_restarts": 0},
    }


def train(out: Path, *, generations: int = 20, population: int = 12, seed: int = 1, workers: int | None = None, progress=None) -> dict:
    """Trains, writes `out/weights.json` (the best candidate seen) and `out/log.csv`, returns a
    summary. The 2-link network's own F on this set is measured first, as the baseline."""
    import impadm

    out.mkdir(parents=True, exist_ok=True)
    session = impadm.TrainSession(config(generations, population, seed))
    workers = workers or os.cpu_count() or 1
    x0 = np.asarray(_base_weights()["parameters"], float)
    job = (STIFFNESSES, STEP, DURATION, NOISE_SEED)
    start = time.perf_counter()
    log = ["generation,evaluations,best_F,mean_F,seconds"]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        base_f, base_costs = _fitness_job((x0, *job))
        best = (base_f, x0, base_costs, 0)
        g = 0
        evaluations = 1
        while not session.finished:
            xs = session.ask()
            res = list(pool.map(_fitness_job, [(x, *job) for x in xs]))
            fs = np.array([r[0] for r in res])
            session.tell(fs)
            g += 1
            evaluations += len(xs)
            i = int(np.argmin(fs))
            if fs[i] < best[0]:
                best = (float(fs[i]), np.array(xs[i]), res[i][1], g)
            log.append(f"{g},{evaluations},{fs.min():.6e},{fs.mean():.6e},{time.perf_counter() - start:.1f}")
            if progress:
                progress(g, generations, float(fs.min()), best[0])
    summary = {
        "source": "mujoco/impadm_mujoco/panda_train.py",
        "optimizer": "impadm.TrainSession, CMA-ES",
        "population": population,
        "generations": g,
        "evaluations": evaluations,
        "seed": seed,
        "training_set": {"stiffness": list(STIFFNESSES), "step": STEP, "duration": DURATION, "noise_seed": NOISE_SEED, "plant": "7-DOF arm in MuJoCo (mujoco/impadm_mujoco/panda.py), model error M̂ = 0.8 M, ĝ = 0.9 g"},
        "start": "weights/arm (the 2-link network), bounds x ± (0.15 |x| + 2)",
        "F": best[0],
        "costs": best[2],
        "found_at_generation": best[3],
        "F_of_start": base_f,
        "costs_of_start": base_costs,
        "seconds": time.perf_counter() - start,
    }
    weights_file(best[1], out / "weights.json", provenance(summary))
    (out / "log.csv").write_text("\n".join(log) + "\n")
    return summary
