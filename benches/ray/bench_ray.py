"""impadm.ray's overhead and scaling on this machine (BENCHMARKS.md, "Ray").

Starts a local Ray cluster of one node with one CPU, then adds a second node with one CPU (the
tests' cluster), and times against the same work run locally on one thread:

* a sweep (the mass's two steps, 1 s each, over a stiffness × duty grid) locally
  (``impadm.sweep``, threads=1), on Ray in one chunk, and on Ray in one chunk per point: the
  overhead per task is (Ray − local) / tasks;
* training (the GA, population 200, 5 generations, on the thesis's 17 stiffnesses × 2 steps of 1 s) locally
  (``impadm.train`` with RAYON_NUM_THREADS=1) and on Ray with one actor: the overhead per
  generation is (Ray − local) / generations;
* the same sweep and training on two one-CPU nodes: the scaling from 1 to 2 workers.

Every Ray result is checked equal to the local one. Prints a table and, last, the numbers as
JSON. Run from the repository's root, in the test environment (./test.sh makes .venv):

    RAYON_NUM_THREADS=1 .venv/bin/python benches/ray/bench_ray.py [--repeat 3]

It stops every Ray process of this machine when it ends (``ray stop --force``).
"""

import argparse
import json
import os
import pathlib
import secrets
import socket
import statistics
import subprocess
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
RAY = str(pathlib.Path(sys.executable).with_name("ray"))
SCENARIO = "scenarios/sweep_mass_steps.toml"
GRID = ["environment.stiffness=10:3210:50", "controller.duty=0:1:0.05"]  # 65 × 21 = 1365 points
CONFIG = """
title = "bench"
plant = "mass"
seed = 3
[training_set]
stiffness = [10, 210, 410, 610, 810, 1010, 1210, 1410, 1610, 1810, 2010, 2210, 2410, 2610, 2810, 3010, 3210]
steps = [0.5, -0.5]
duration = 1.0
noise_seed = 1
[bounds]
hidden_lower = [-1500, -100, -10]
hidden_upper = [1500, 100, 10]
[optimizer]
kind = "ga"
population = 200
max_generations = 4
"""


def ray_cmd(env, *args):
    r = subprocess.run([RAY, *args], env=env, capture_output=True, text=True, timeout=180)
    if r.returncode != 0:
        raise SystemExit(f"ray {' '.join(args)} failed:\n{r.stdout}\n{r.stderr}")


def timed(f, repeat):
    """The median time of `repeat` calls of f, and that call's result."""
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        runs.append((time.perf_counter() - t0, out))
    runs.sort(key=lambda r: r[0])
    return runs[len(runs) // 2]


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeat", type=int, default=3, help="repetitions per measurement (median)")
    a = p.parse_args()
    os.chdir(ROOT)
    if os.environ.get("RAYON_NUM_THREADS") != "1":
        raise SystemExit("run with RAYON_NUM_THREADS=1 (the local baselines use one thread)")
    env = dict(os.environ, RAY_USAGE_STATS_ENABLED="0", RAY_AUTH_TOKEN=secrets.token_hex(32))
    os.environ.update({k: env[k] for k in ("RAY_USAGE_STATS_ENABLED", "RAY_AUTH_TOKEN")})

    import impadm
    import ray

    import impadm.ray as iray

    load = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    res = {"uptime_start": load, "points": None, "generations": None}

    # Local baselines, one thread.
    t_sweep_local, local = timed(lambda: impadm.sweep(SCENARIO, GRID, threads=1), a.repeat)
    points = len(local["points"]["cost"])
    t_train_local, tl = timed(lambda: impadm.train(CONFIG), a.repeat)
    gens = len(tl["log"]["best"])
    res.update(points=points, generations=gens, sweep_local_s=t_sweep_local,
               train_local_s=t_train_local)
    # A generation locally: ask, F on one thread in this process, tell (what a Ray generation
    # does but for the round trip).
    local_gen = []
    for _ in range(a.repeat):
        session, ev = impadm.TrainSession(CONFIG), impadm.FitnessEvaluator(CONFIG, threads=1)
        while not session.finished:
            t0 = time.perf_counter()
            session.tell(ev.evaluate(session.ask()))
            local_gen.append(time.perf_counter() - t0)
    res["train_local_generation_median_s"] = statistics.median(local_gen)

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    common = ["--num-cpus=1", "--object-store-memory=100000000", "--disable-usage-stats"]
    try:
        ray_cmd(env, "start", "--head", f"--port={port}", "--include-dashboard=false", *common)
        ray.init(address=f"127.0.0.1:{port}", log_to_driver=False)

        def check_sweep(d):
            for k, v in local["points"].items():
                np.testing.assert_array_equal(d["points"][k], v)
            return d

        def check_train(d):
            assert d["parameters"].tolist() == tl["parameters"].tolist()
            np.testing.assert_array_equal(d["log"]["best"], tl["log"]["best"])
            return d

        iray.sweep(SCENARIO, GRID, chunks=2)  # warm the worker up (imports)
        for workers in (1, 2):
            if workers == 2:
                ray_cmd(env, "start", f"--address=127.0.0.1:{port}", *common)
                deadline = time.time() + 120
                while ray.cluster_resources().get("CPU", 0) < 2:
                    if time.time() > deadline:
                        raise SystemExit("the second node did not join")
                    time.sleep(0.5)
                iray.sweep(SCENARIO, GRID, chunks=4)  # warm the second node's worker up
            w = f"{workers}w"
            t, _ = timed(lambda: check_sweep(iray.sweep(SCENARIO, GRID, chunks=workers)), a.repeat)
            res[f"sweep_ray_{w}_{workers}chunks_s"] = t
            t, _ = timed(lambda: check_sweep(iray.sweep(SCENARIO, GRID, chunks=points)), a.repeat)
            res[f"sweep_ray_{w}_{points}chunks_s"] = t
            t, d = timed(lambda: check_train(iray.train(CONFIG, actors=workers)), a.repeat)
            res[f"train_ray_{w}_s"] = t
            res[f"train_ray_{w}_generation_median_s"] = statistics.median(d["ray"]["generation_s"])
            # The first generation waits for the actors to start and load the training set.
            res[f"train_ray_{w}_first_generation_s"] = d["ray"]["generation_s"][0]
    finally:
        if ray.is_initialized():
            ray.shutdown()
        subprocess.run([RAY, "stop", "--force"], env=env, capture_output=True, timeout=180)
    res["uptime_end"] = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()

    res["overhead_per_task_s"] = (res[f"sweep_ray_1w_{points}chunks_s"] - t_sweep_local) / points
    res["overhead_per_generation_s"] = (
        res["train_ray_1w_generation_median_s"] - res["train_local_generation_median_s"])
    res["sweep_speedup_1_to_2_workers"] = (
        res[f"sweep_ray_1w_1chunks_s"] / res[f"sweep_ray_2w_2chunks_s"])
    res["train_speedup_1_to_2_workers"] = res["train_ray_1w_s"] / res["train_ray_2w_s"]

    print(f"{res['uptime_start']}")
    print(f"sweep: {points} points; training: {gens} generations of population 200")
    for k, v in res.items():
        if isinstance(v, float):
            print(f"  {k:40s} {v:10.4f}")
    print(json.dumps(res))


if __name__ == "__main__":
    main()
