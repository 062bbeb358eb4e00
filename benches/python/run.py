"""One 1-DOF training generation timed in impadm, numba and NumPy, in the same run (issue 15).

    python3 -m venv /tmp/bench-venv && /tmp/bench-venv/bin/pip install -r benches/python/requirements.txt
    /tmp/bench-venv/bin/python benches/python/run.py [--reps 7] [--numpy]

Builds and runs `crates/core/examples/fitness_baseline.rs` (impadm's kernel on all cores, with the
population, the noise and impadm's per-run costs written to a JSON file), then computes the same
generation with the numba kernel (both cores, 64-lane blocks, fastmath: FMA contraction) and,
with `--numpy`, the vectorised NumPy version; checks every per-run cost against impadm's and
prints a Markdown table for BENCHMARKS.md. It fails (exit 1) when a cost differs by more than
1e-6 relative.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import fitness  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def impadm_generation(reps: int) -> dict:
    subprocess.run(
        ["cargo", "build", "--release", "-q", "-p", "impadm", "--example", "fitness_baseline"],
        cwd=ROOT,
        check=True,
    )
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "baseline.json"
        subprocess.run([str(target / "release/examples/fitness_baseline"), str(out), str(reps)], check=True)
        return json.loads(out.read_text())


def worst_relative(a: np.ndarray, b: np.ndarray) -> tuple[float, int]:
    """Largest |a − b| / |b| over finite pairs, and the count of finished/unfinished mismatches."""
    both = np.isfinite(a) & np.isfinite(b)
    rel = np.abs(a[both] - b[both]) / np.maximum(np.abs(b[both]), 1e-300)
    return float(rel.max(initial=0.0)), int((np.isfinite(a) != np.isfinite(b)).sum())


def best_time(f, reps: int) -> float:
    best = float("inf")
    for _ in range(reps):
        t0 = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--reps", type=int, default=7, help="repetitions; the best time counts")
    ap.add_argument("--numpy", action="store_true", help="also time the NumPy version (about 10 s a generation)")
    args = ap.parse_args()

    dump = impadm_generation(args.reps)
    params = np.array(dump["population"], dtype=float)
    noise = np.array(dump["noise"], dtype=float)
    ref = np.array([[np.nan if c is None else c for c in row] for row in dump["costs"]], dtype=float)
    ref_fit = np.array(dump["fitness"])
    rows = [("impadm (Rust, %s path)" % dump["kernel_path"], dump["generation_seconds"], 0.0, 0)]

    nf = fitness.NumbaFitness(noise)
    t0 = time.perf_counter()
    nf.costs(params)  # compilation (cached on disk after the first run)
    compile_s = time.perf_counter() - t0
    costs = nf.costs(params)
    rel, mism = worst_relative(costs, ref)
    t = best_time(lambda: nf.fitness(params), args.reps)
    fit_rel = float(np.max(np.abs(fitness.fitness_from_costs(costs) - ref_fit) / ref_fit))
    rows.append(("numba (%d threads, %d lanes, fastmath)" % (fitness.numba.get_num_threads(), fitness.LANES), t, rel, mism))

    if args.numpy:
        t0 = time.perf_counter()
        costs_np = fitness.costs_numpy(params, noise)
        t_np = time.perf_counter() - t0
        rel_np, mism_np = worst_relative(costs_np, ref)
        rows.append(("NumPy (vectorised over 6800 lanes)", t_np, rel_np, mism_np))

    load = open("/proc/loadavg").read().strip() if os.path.exists("/proc/loadavg") else "?"
    base = rows[1][1]
    print(f"\nOne 1-DOF generation: 200 networks x 34 runs of 1 s (6.8 M controller steps); load average {load}")
    print(f"numba compile (or cache load) {compile_s:.1f} s; numba fitness vs impadm's: {fit_rel:.2e} relative\n")
    print("| implementation | wall time per generation | speed vs numba | worst relative cost difference vs impadm | finished/diverged mismatches |")
    print("|---|---|---|---|---|")
    for name, secs, r, m in rows:
        print(f"| {name} | {secs * 1e3:.1f} ms | {base / secs:.2f}x | {r:.1e} | {m} |")
    bad = [name for name, _, r, m in rows[1:] if r > 1e-6 or m > 0]
    if bad:
        print(f"\nmismatch against impadm's costs: {', '.join(bad)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
