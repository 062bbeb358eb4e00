"""The thesis's claims under independent physics (issue 16 item 3): the same cases in impadm's
simulator and in MuJoCo, J in both, and whether each claim still holds.

Three experiments, each a function returning plain data (rows, claims) for `run.py`:

* `fixed_duty`: figs 2.9-2.11 and 3.2-3.4 — impedance, n = 0.2 … 0.8, admittance at a soft, an
  intermediate and a stiff wall, both plants (report section 1's claims);
* `optimal_map`: a coarse optimal-n map, J summed over steps of ±0.5 m per (k_e, n), the best n per
  stiffness in each simulator (thesis §4.3; report section 2);
* `trained`: the shipped networks (`weights/mass`, `weights/arm`) against impedance, admittance
  and the best fixed n of the map, on noise seeds no training used (1001 …), median over seeds
  of J summed over both steps (report section 3).
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from . import cosim

ROOT = Path(__file__).resolve().parents[2]


def scenario(plant: str, ke: float, controller: dict, *, step: float = 0.5, seed: int = 1) -> dict:
    """A one-run scenario as a dict (the nominal plant, a step command)."""
    return {
        "plant": plant,
        "duration": 1.0,
        "seed": seed,
        "environment": {"stiffness": float(ke)},
        "command": {"kind": "step", "amplitude": step},
        "controller": controller,
    }


def duty_controller(n: float) -> dict:
    if n == 0.0:
        return {"kind": "impedance"}
    if n == 1.0:
        return {"kind": "admittance"}
    return {"kind": "hybrid", "duty": n}


def network_controller(plant: str) -> dict:
    return {"kind": "hybrid", "policy": "neural", "weights": str(ROOT / "weights" / plant / "weights.json")}


def _job(args):
    """One case in both simulators: (J impadm, J MuJoCo, MuJoCo's status)."""
    import impadm

    sc, seed = args
    sc = dict(sc, seed=seed)
    own = impadm.simulate(sc, run=0)
    mj = cosim.run(sc, 0, noise_seed=seed, ideal=own)
    return own.cost, mj.cost, mj.status


def run_all(cases, workers: int | None = None, progress=None):
    """Runs `(scenario, seed)` cases on `workers` processes; results in order."""
    workers = workers or os.cpu_count() or 1
    out = []
    with ProcessPoolExecutor(max_workers=workers) as pool:
        for i, r in enumerate(pool.map(_job, cases, chunksize=2)):
            out.append(r)
            if progress:
                progress(i + 1, len(cases))
    return out


def _lt(a, b):
    """a < b where None (diverged) is worse than any number."""
    a = math.inf if a is None else a
    b = math.inf if b is None else b
    return a < b


def _min(values):
    finite = [v for v in values if v is not None]
    return min(finite) if finite else None


FIXED_DUTIES = [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
FIXED_CASES = [("mass", 10.0), ("mass", 1300.0), ("mass", 3200.0), ("arm", 10.0), ("arm", 1400.0), ("arm", 3200.0)]


def fixed_duty(seed: int = 1, progress=None, cases=FIXED_CASES) -> dict:
    """Fixed n at soft, intermediate and stiff walls, J in impadm and in MuJoCo."""
    jobs = [(scenario(p, ke, duty_controller(n)), seed) for p, ke in cases for n in FIXED_DUTIES]
    res = run_all(jobs, progress=progress)
    rows = []
    table = {}
    for (p, ke), chunk in zip(cases, [res[i : i + len(FIXED_DUTIES)] for i in range(0, len(res), len(FIXED_DUTIES))]):
        table[(p, ke)] = chunk
        for n, (ji, jm, st) in zip(FIXED_DUTIES, chunk):
            rows.append({"plant": p, "stiffness": ke, "duty": n, "J_impadm": ji, "J_mujoco": jm, "mujoco_status": st})

    claims = []

    def claim(text, pick):
        """`pick(get)` judges a claim from `get(case) -> [J per duty]`, once per simulator."""
        own = pick(lambda key: [c[0] for c in table[key]])
        mj = pick(lambda key: [c[1] for c in table[key]])
        claims.append({"claim": text, "impadm": own, "mujoco": mj})

    def soft_adm_beats_imp(get):
        j = get(("mass", 10.0))
        return _lt(j[-1], j[0])

    def improves_to_one(get):
        j = get(("mass", 10.0))[1:5]
        return all(_lt(b, a) for a, b in zip(j, j[1:]))

    def stiff_imp_beats_adm(get):
        j = get(("mass", 3200.0))
        return _lt(j[0], j[-1])

    def interior_best(key):
        def f(get):
            j = get(key)
            return _lt(_min(j[1:5]), _min([j[0], j[-1]]))

        return f

    def best_n_decreases(get):
        best = [FIXED_DUTIES[int(np.argmin([math.inf if v is None else v for v in get(("mass", ke))]))] for ke in (10.0, 1300.0, 3200.0)]
        return best[0] > best[1] > best[2]

    def arm_soft(get):
        j = get(("arm", 10.0))
        return _lt(j[-1], j[0])

    def arm_stiff(get):
        j = get(("arm", 3200.0))
        return _lt(j[0], j[-1])

    if all(c in table for c in FIXED_CASES):
        claim("1-DOF, 10 N/m: admittance beats impedance (§2.7)", soft_adm_beats_imp)
        claim("1-DOF, 10 N/m: the hybrid improves as n → 1 (n = 0.2 … 0.8) (§2.7)", improves_to_one)
        claim("1-DOF, 3200 N/m: impedance beats admittance (§2.7)", stiff_imp_beats_adm)
        claim("1-DOF, 1300 N/m: some n in (0, 1) beats both pure controllers (fig 2.11)", interior_best(("mass", 1300.0)))
        claim("1-DOF: the best fixed n decreases as the stiffness rises (§2.7)", best_n_decreases)
        claim("arm, 10 N/m: n = 1 beats n = 0 (§3.3)", arm_soft)
        claim("arm, 3200 N/m: n = 0 beats n = 1 (§3.3)", arm_stiff)
        claim("arm, 1400 N/m: some n in (0, 1) beats both pure controllers (§3.3)", interior_best(("arm", 1400.0)))
    return {"rows": rows, "claims": claims}


MAP_STIFFNESSES = [10.0, 400.0, 800.0, 1300.0, 2000.0, 2600.0, 3200.0]
MAP_DUTIES = [round(0.1 * i, 1) for i in range(11)]


def optimal_map(plants=("mass", "arm"), stiffnesses=MAP_STIFFNESSES, duties=MAP_DUTIES, seed: int = 1, progress=None) -> dict:
    """J summed over steps ±0.5 m on a (k_e, n) grid; the best n per stiffness in each simulator."""
    keys = [(p, ke, n, s) for p in plants for ke in stiffnesses for n in duties for s in (0.5, -0.5)]
    res = run_all([(scenario(p, ke, duty_controller(n), step=s), seed) for p, ke, n, s in keys], progress=progress)
    summed = {}
    for (p, ke, n, _), (ji, jm, _) in zip(keys, res):
        a = summed.setdefault((p, ke, n), [0.0, 0.0])
        a[0] = None if a[0] is None or ji is None else a[0] + ji
        a[1] = None if a[1] is None or jm is None else a[1] + jm
    rows = []
    best = {}
    for p in plants:
        for ke in stiffnesses:
            own = [summed[(p, ke, n)][0] for n in duties]
            mj = [summed[(p, ke, n)][1] for n in duties]
            bo = duties[int(np.argmin([math.inf if v is None else v for v in own]))]
            bm = duties[int(np.argmin([math.inf if v is None else v for v in mj]))]
            best[(p, ke)] = (bo, bm)
            rows.append(
                {
                    "plant": p,
                    "stiffness": ke,
                    "best_n_impadm": bo,
                    "best_n_mujoco": bm,
                    "J_best_impadm": _min(own),
                    "J_best_mujoco": _min(mj),
                    "J_mujoco_at_impadm_best": mj[duties.index(bo)],
                    "J_impadm": own,
                    "J_mujoco": mj,
                }
            )
    claims = []
    for p in plants:
        seq_own = [best[(p, ke)][0] for ke in stiffnesses]
        seq_mj = [best[(p, ke)][1] for ke in stiffnesses]

        def non_increasing(seq):
            return all(b <= a for a, b in zip(seq, seq[1:])) and seq[0] > seq[-1]

        claims.append(
            {
                "claim": f"{p}: the optimal fixed n falls as the stiffness rises (thesis §4.3, figs 4.7-4.10)",
                "impadm": non_increasing(seq_own),
                "mujoco": non_increasing(seq_mj),
                "measured": f"best n impadm {seq_own}, MuJoCo {seq_mj} at k_e = {list(stiffnesses)}",
            }
        )
    return {"rows": rows, "claims": claims, "best": {f"{p}:{ke}": v for (p, ke), v in best.items()}}


TRAINED_STIFFNESSES = [10.0, 800.0, 2000.0, 3200.0]


def trained(best_n: dict, plants=("mass", "arm"), stiffnesses=TRAINED_STIFFNESSES, seeds=range(1001, 1006), progress=None) -> dict:
    """The shipped network against impedance, admittance and the best fixed n of each simulator's
    own map (`best_n[(plant, k_e)] = (n_impadm, n_mujoco)`), median over seeds of J(+0.5) + J(−0.5)."""
    names = ["impedance", "admittance", "best fixed n", "network"]
    keys = []
    for p in plants:
        for ke in stiffnesses:
            n_own, n_mj = best_n[(p, ke)]
            ctls = {
                "impedance": (duty_controller(0.0), duty_controller(0.0)),
                "admittance": (duty_controller(1.0), duty_controller(1.0)),
                "best fixed n": (duty_controller(n_own), duty_controller(n_mj)),
                "network": (network_controller(p), network_controller(p)),
            }
            for name in names:
                for sd in seeds:
                    for s in (0.5, -0.5):
                        keys.append((p, ke, name, sd, s, ctls[name]))
    # Each key needs impadm's J under impadm's own best n and MuJoCo's J under MuJoCo's; where the
    # two controllers are the same (all but "best fixed n" when the maps disagree) one job serves.
    jobs, slot = [], {}

    def job(sc, sd):
        k = repr((sc, sd))
        if k not in slot:
            slot[k] = len(jobs)
            jobs.append((sc, sd))
        return slot[k]

    pairs = [(job(scenario(p, ke, c_own, step=s), sd), job(scenario(p, ke, c_mj, step=s), sd)) for p, ke, _, sd, s, (c_own, c_mj) in keys]
    res = run_all(jobs, progress=progress)
    per = {}
    for (p, ke, name, sd, s, _), (a_own, a_mj) in zip(keys, pairs):
        ji = res[a_own][0]
        jm = res[a_mj][1]
        a = per.setdefault((p, ke, name, sd), [0.0, 0.0])
        a[0] = None if a[0] is None or ji is None else a[0] + ji
        a[1] = None if a[1] is None or jm is None else a[1] + jm
    rows = []
    claims = []
    for p in plants:
        for ke in stiffnesses:
            med = {}
            for name in names:
                own = [per[(p, ke, name, sd)][0] for sd in seeds]
                mj = [per[(p, ke, name, sd)][1] for sd in seeds]
                med[name] = (_median(own), _median(mj))
                rows.append({"plant": p, "stiffness": ke, "controller": name, "median_J_impadm": med[name][0], "median_J_mujoco": med[name][1]})
            beats = [
                _lt(med["network"][i], med["impedance"][i]) and _lt(med["network"][i], med["admittance"][i]) for i in (0, 1)
            ]
            claims.append(
                {
                    "claim": f"{p}, {ke:g} N/m: the network beats both pure controllers (median over seeds {seeds[0]}…{seeds[-1]})",
                    "impadm": beats[0],
                    "mujoco": beats[1],
                }
            )
    return {"rows": rows, "claims": claims}


def _median(values):
    v = [math.inf if x is None else x for x in values]
    m = float(np.median(v))
    return None if math.isinf(m) else m
