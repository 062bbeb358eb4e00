"""The 2-link arm's wall experiments redone on the 7-DOF arm in MuJoCo (issue 19 items 3-4).

Each function returns plain data (rows, claims) for `run_panda.py`:

* `fixed_duty` — J against the fixed duty n = 0, 0.1, …, 1 at a soft, an intermediate and a
  stiff surface (the 2-link arm's figs 3.2-3.4 and report section 1): the interpolation;
* `optimal_map` — the best fixed n at each of nine stiffnesses 10 … 3200 N/m (thesis §4.3),
  noise seed 1, and the 2-link arm's map beside it;
* `adaptive` — the 2-link network transferred unchanged (`weights/arm`), the same network
  fine-tuned on the 7-DOF arm's MuJoCo runs (`mujoco/weights/panda`, `panda_train.py`), the estimated-map
  policy with the 7-DOF arm's own map (from `optimal_map`, seed 1), the best fixed n of that
  map, impedance and admittance, on noise seeds 1001 … no run of the map or of any training
  used, at stiffnesses off the network's training grid (10, 210, …, 3210 N/m on the 2-link
  model) and one beyond it (5000 N/m); median and range over seeds, counts;
* `time_varying` — the surface softening from 4500 to 300 N/m (figs 6.14-6.15's profile);
* `checks` — the transfer's torque continuity at the switches on the 7-DOF arm, and the posture
  (null space) in a 10 s run.

The command is a step of `STEP` = 0.2 m along n̂ (the 2-link experiments' 0.5 m would take the
Panda's tool out of its workspace at 10 N/m); everything else is `panda_cosim`'s.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from . import panda_cosim as pc

ROOT = Path(__file__).resolve().parents[2]
STEP = 0.2
DUTIES = [round(0.1 * i, 1) for i in range(11)]
FIXED_STIFFNESSES = [10.0, 1500.0, 3200.0]
MAP_STIFFNESSES = [10.0, 100.0, 300.0, 700.0, 1000.0, 1500.0, 2100.0, 2600.0, 3200.0]
ADAPTIVE_STIFFNESSES = [10.0, 300.0, 700.0, 1500.0, 2500.0, 3200.0, 5000.0]
FRESH_SEEDS = list(range(1001, 1006))


def duty_controller(n: float) -> dict:
    if n == 0.0:
        return {"kind": "impedance"}
    if n == 1.0:
        return {"kind": "admittance"}
    return {"kind": "hybrid", "duty": n}


def network_controller() -> dict:
    return {"kind": "hybrid", "policy": "neural", "weights": str(ROOT / "weights" / "arm" / "weights.json")}


def tuned_controller() -> dict:
    """The network fine-tuned on the 7-DOF arm's MuJoCo runs (`panda_train.py`, mujoco/weights/panda)."""
    return {"kind": "hybrid", "policy": "neural", "weights": str(ROOT / "mujoco" / "weights" / "panda" / "weights.json")}


def estimated_controller(map_path: str) -> dict:
    return {"kind": "hybrid", "policy": "estimated", "map": map_path, "estimator": {}}


def _job(args):
    """One 7-DOF run: (J, status, mean n, the switch jumps)."""
    sc, seed, extra = args
    sc = dict(sc, seed=seed)
    stiffness = pc.profile(sc["environment"]["stiffness"]) if isinstance(sc["environment"]["stiffness"], dict) else None
    r = pc.run(sc, 0, noise_seed=seed, stiffness=stiffness, **extra)
    return {
        "cost": r.cost,
        "status": r.status,
        "duty": float(np.mean(r.duty[:-1])),
        "jumps": pc.switch_jumps(r),
        "q_range": float(np.nanmax(np.abs(r.q - r.q[0]))),
    }


def run_all(cases, workers: int | None = None, progress=None):
    """Runs `(scenario, seed, controller overrides)` cases on `workers` processes, in order."""
    workers = workers or os.cpu_count() or 1
    out = []
    with ProcessPoolExecutor(max_workers=workers) as pool:
        for i, r in enumerate(pool.map(_job, cases, chunksize=1)):
            out.append(r)
            if progress:
                progress(i + 1, len(cases))
    return out


def _key(j):
    return math.inf if j is None else j


def _median(values):
    v = [x for x in values if x is not None]
    if len(v) < len(values):
        return None  # a diverged seed: no median
    return float(np.median(v))


def optimal_map(stiffnesses=MAP_STIFFNESSES, duties=DUTIES, seed: int = 1, workers=None, progress=None) -> dict:
    """J over (k_e, n), the best n per stiffness, ties to the smaller n."""
    cases = [(pc.scenario(ke, duty_controller(n), step=STEP), seed, {}) for ke in stiffnesses for n in duties]
    res = run_all(cases, workers, progress)
    grid = {}
    i = 0
    for ke in stiffnesses:
        grid[ke] = {}
        for n in duties:
            grid[ke][n] = res[i]["cost"]
            i += 1
    best = {ke: min(duties, key=lambda n: (_key(grid[ke][n]), n)) for ke in stiffnesses}
    return {"stiffnesses": stiffnesses, "duties": duties, "cost": grid, "best": best, "seed": seed}


def two_link_map() -> dict:
    """The 2-link arm's shipped optimal-n map (maps/arm_optimal.csv): stiffness -> n."""
    rows = (ROOT / "maps" / "arm_optimal.csv").read_text().strip().splitlines()
    out = {}
    for line in rows[1:]:
        parts = line.split(",")
        out[float(parts[0])] = float(parts[1])
    return out


def map_csv(m: dict) -> str:
    """The 7-DOF arm's map as an optimal-n map file (stiffness,duty,cost)."""
    lines = ["stiffness,duty,cost"]
    for ke in m["stiffnesses"]:
        n = m["best"][ke]
        lines.append(f"{ke},{n},{m['cost'][ke][n]}")
    return "\n".join(lines) + "\n"


def fixed_duty_claims(m: dict) -> list[dict]:
    """The interpolation claims of the 2-link arm's report section 1 on the 7-DOF map."""
    c = m["cost"]
    soft, mid, stiff = FIXED_STIFFNESSES
    out = []

    def claim(text, ok, measured):
        out.append({"claim": text, "holds": bool(ok), "measured": measured})

    claim(
        f"soft ({soft:g} N/m): admittance beats impedance",
        _key(c[soft][1.0]) < _key(c[soft][0.0]),
        f"J {c[soft][1.0]:.3e} vs {c[soft][0.0]:.3e}",
    )
    seq = [c[soft][n] for n in DUTIES]
    falling = all(_key(seq[i + 1]) <= _key(seq[i]) * 1.05 for i in range(len(seq) - 1))
    claim(
        f"soft: J falls as n rises to 1 (each step within 5 %)",
        falling,
        "J(n) " + ", ".join(f"{x:.2e}" for x in seq),
    )
    claim(
        f"stiff ({stiff:g} N/m): impedance beats admittance",
        _key(c[stiff][0.0]) < _key(c[stiff][1.0]),
        f"J {c[stiff][0.0]:.3e} vs {c[stiff][1.0]:.3e}",
    )
    inner = min(DUTIES[1:-1], key=lambda n: _key(c[mid][n]))
    claim(
        f"intermediate ({mid:g} N/m): an interior n beats both pure controllers",
        _key(c[mid][inner]) < min(_key(c[mid][0.0]), _key(c[mid][1.0])),
        f"n = {inner}: J {c[mid][inner]:.3e} vs impedance {c[mid][0.0]:.3e}, admittance {c[mid][1.0]:.3e}",
    )
    best = [m["best"][ke] for ke in m["stiffnesses"]]
    claim(
        "the best fixed n does not rise with stiffness",
        all(best[i + 1] <= best[i] for i in range(len(best) - 1)),
        "best n " + ", ".join(f"{n:g}" for n in best),
    )
    return out


ADAPTIVE = ("network (2-link, transferred)", "network (tuned on the 7-DOF)", "estimated map (7-DOF map)")


def adaptive(best: dict, map_path: str, stiffnesses=ADAPTIVE_STIFFNESSES, seeds=FRESH_SEEDS, workers=None, progress=None) -> dict:
    """The transferred network and the estimated map against impedance, admittance and the best
    fixed n (the map's, at the nearest mapped stiffness), per stiffness on fresh seeds."""
    mapped = sorted(best)

    def best_n(ke):
        return best[min(mapped, key=lambda k: abs(math.log(k) - math.log(ke)))]

    controllers = {
        "impedance": lambda ke: duty_controller(0.0),
        "admittance": lambda ke: duty_controller(1.0),
        "best fixed n": lambda ke: duty_controller(best_n(ke)),
        "network (2-link, transferred)": lambda ke: network_controller(),
        "network (tuned on the 7-DOF)": lambda ke: tuned_controller(),
        "estimated map (7-DOF map)": lambda ke: estimated_controller(map_path),
    }
    cases = []
    keys = []
    for ke in stiffnesses:
        for name, make in controllers.items():
            for s in seeds:
                cases.append((pc.scenario(ke, make(ke), step=STEP), s, {}))
                keys.append((ke, name, s))
    res = run_all(cases, workers, progress)
    table = {}
    for (ke, name, s), r in zip(keys, res):
        table.setdefault(ke, {}).setdefault(name, []).append(r)
    rows = []
    for ke in stiffnesses:
        row = {"stiffness": ke, "best_n": best_n(ke), "controllers": {}}
        for name in controllers:
            rs = table[ke][name]
            costs = [r["cost"] for r in rs]
            finite = [c for c in costs if c is not None]
            row["controllers"][name] = {
                "median": _median(costs),
                "min": min(finite) if finite else None,
                "max": max(finite) if len(finite) == len(costs) else None,
                "mean_duty": float(np.mean([r["duty"] for r in rs])),
                "costs": costs,
            }
        for name in ADAPTIVE:
            a = row["controllers"][name]["costs"]
            imp = row["controllers"]["impedance"]["costs"]
            adm = row["controllers"]["admittance"]["costs"]
            fix = row["controllers"]["best fixed n"]["costs"]
            row["controllers"][name]["beats_both_pure"] = sum(_key(x) < min(_key(i), _key(d)) for x, i, d in zip(a, imp, adm))
            row["controllers"][name]["beats_best_fixed"] = sum(_key(x) < _key(f) for x, f in zip(a, fix))
        rows.append(row)
    return {"seeds": list(seeds), "rows": rows, "controllers": list(controllers)}


def adaptive_claims(a: dict) -> list[dict]:
    out = []
    n = len(a["seeds"])
    for name in ADAPTIVE:
        both = [r["controllers"][name]["beats_both_pure"] for r in a["rows"]]
        fixed = [r["controllers"][name]["beats_best_fixed"] for r in a["rows"]]
        total = n * len(a["rows"])
        out.append(
            {
                "claim": f"{name} beats both pure controllers (per seed and stiffness, a majority)",
                "holds": sum(both) * 2 > total,
                "measured": f"{sum(both)} of {total} (per stiffness: {', '.join(map(str, both))})",
            }
        )
        out.append(
            {
                "claim": f"{name} beats the best fixed n (a majority)",
                "holds": sum(fixed) * 2 > total,
                "measured": f"{sum(fixed)} of {total} (per stiffness: {', '.join(map(str, fixed))})",
            }
        )
    return out


TIME_VARYING = {"kind": "exponentials", "initial": 4500.0, "times": [0.5], "values": [300.0], "tau": 0.3}


def time_varying(map_path: str, seeds=FRESH_SEEDS[:3], workers=None, progress=None) -> dict:
    """The surface softening from 4500 to 300 N/m after 0.5 s (τ = 0.3 s), 3 s."""
    controllers = {
        "impedance": duty_controller(0.0),
        "admittance": duty_controller(1.0),
        "map (knows k_e, 7-DOF map)": {"kind": "hybrid", "policy": "map", "map": map_path},
        "network (2-link, transferred)": network_controller(),
        "network (tuned on the 7-DOF)": tuned_controller(),
        "estimated map (7-DOF map)": estimated_controller(map_path),
    }
    cases, keys = [], []
    for name, c in controllers.items():
        for s in seeds:
            sc = pc.scenario(TIME_VARYING, c, step=STEP, duration=3.0)
            cases.append((sc, s, {}))
            keys.append((name, s))
    res = run_all(cases, workers, progress)
    rows = {}
    for (name, s), r in zip(keys, res):
        rows.setdefault(name, []).append(r)
    table = {
        name: {
            "median": _median([r["cost"] for r in rs]),
            "costs": [r["cost"] for r in rs],
            "mean_duty": float(np.mean([r["duty"] for r in rs])),
        }
        for name, rs in rows.items()
    }
    return {"profile": TIME_VARYING, "seeds": list(seeds), "table": table}


def checks(seed: int = FRESH_SEEDS[0], duration: float = 10.0, stiffness: float = 1500.0, duty: float = 0.6) -> dict:
    """Issue 19 item 4 on the 7-DOF arm: (a) the transfer's torque continuity — the jump of the
    drive's torque at the impedance → admittance switches against its sample-to-sample change
    inside impedance phases (which the force noise sets) and at the admittance → impedance
    switches (which no transfer smooths: the impedance law restarts from the measured state);
    (b) the posture: the joints' largest excursion from q0 in each 2 s window of a long hybrid
    run, which must not grow."""
    quiet = pc.scenario(stiffness, duty_controller(duty), step=STEP, duration=1.0)
    quiet["sensor"] = {"noise": 0.0}  # without noise the sample-to-sample change is the motion's
    jumps = pc.switch_jumps(pc.run(quiet, 0, noise_seed=seed))
    sc = pc.scenario(stiffness, duty_controller(duty), step=STEP, duration=duration)
    r = pc.run(sc, 0, noise_seed=seed)
    noisy_jumps = pc.switch_jumps(r)
    T = float(r.t[1] - r.t[0])
    per = int(round(2.0 / T))
    windows = [float(np.nanmax(np.abs(r.q[i : i + per] - r.q[0]))) for i in range(0, len(r.q) - 1, per)]
    tangential = [float(np.nanmax(np.abs(r.tangential[i : i + per]))) for i in range(0, len(r.q) - 1, per)]
    orientation = [float(np.nanmax(r.orientation[i : i + per])) for i in range(0, len(r.q) - 1, per)]
    return {
        "stiffness": stiffness,
        "duty": duty,
        "duration": duration,
        "seed": seed,
        "cost": r.cost,
        "status": r.status,
        "jumps": jumps,
        "noisy_jumps": noisy_jumps,
        "posture_windows": windows,
        "tangential_windows": tangential,
        "orientation_windows": orientation,
    }


def check_claims(c: dict) -> list[dict]:
    j = c["jumps"]
    w = c["posture_windows"]
    return [
        {
            "claim": "the transfer is torque-continuous: at impedance → admittance switches the drive's torque changes no more than between two impedance samples (medians, 1 s without noise)",
            "holds": j["to_admittance"]["median"] <= j["within_impedance"]["median"] * 1.25,
            "measured": f"median |Δτ| {j['to_admittance']['median']:.3f} N m at {j['to_admittance']['count']} switches vs {j['within_impedance']['median']:.3f} N m between impedance samples; {j['to_impedance']['median']:.3f} N m at the admittance → impedance switches, which no transfer smooths; with σ = 1 N noise {c['noisy_jumps']['to_admittance']['median']:.2f} vs {c['noisy_jumps']['within_impedance']['median']:.2f} N m",
        },
        {
            "claim": f"the posture stays bounded over {c['duration']:g} s: the joints' excursion from q0 does not grow from the first 2 s window to the last",
            "holds": c["status"] == "finished" and w[-1] <= 1.1 * w[0] + 0.01,
            "measured": "max |q − q0| per 2 s window " + ", ".join(f"{x:.3f}" for x in w) + " rad",
        },
    ]


__all__ = [
    "adaptive",
    "adaptive_claims",
    "check_claims",
    "checks",
    "fixed_duty_claims",
    "map_csv",
    "optimal_map",
    "time_varying",
    "two_link_map",
]


def profile_stiffness(t: float) -> float:
    """k_e(t) of the softening surface (`TIME_VARYING`)."""
    return pc.profile(TIME_VARYING)(t)
