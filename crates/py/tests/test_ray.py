"""impadm.ray on a local Ray cluster of two nodes (a head and a second `ray start`, one CPU
each, on this machine): a sweep gives the CLI's files byte for byte, training gives
impadm.train's result bit for bit (and resumes), a worker killed mid-sweep changes nothing, and
the Ray Tune example runs. About a minute in all on 2 cores (docs/RAY.md, "Tests")."""

import json
import os
import pathlib
import secrets
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import impadm

if os.environ.get("IMPADM_SKIP_RAY") == "1":
    pytest.skip("IMPADM_SKIP_RAY=1 (the fixture's `ray stop --force` stops every Ray process "
                "of the machine)", allow_module_level=True)
ray = pytest.importorskip("ray", reason="the Ray tests need ray (crates/py/requirements-test.txt)")
import impadm.ray as iray  # noqa: E402

from test_train import CONFIG  # noqa: E402
from test_train_session import same_training  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[3]
RAY = str(pathlib.Path(sys.executable).with_name("ray"))
TIMEOUT = 120  # seconds for one `ray start` / `ray stop`
# Ray 2.61 authenticates its nodes and drivers with a token by default: one for this cluster,
# given to the nodes, this process's driver and the drivers it starts (never written to disk).
ENV = dict(os.environ, RAY_USAGE_STATS_ENABLED="0", RAY_AUTH_TOKEN=secrets.token_hex(32))

SCENARIO = "scenarios/sweep_mass_steps.toml"
GRID = ["environment.stiffness=100:3100:1500", "controller.duty=0:1:0.25"]
SET = ["duration=0.5"]
TIMING = ("threads", "simulation_time_s", "wall_time_s", "runs_per_second")


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _ray(*args):
    # In the repository's root: the workers start there and read the scenario paths from it.
    return subprocess.run([RAY, *args], env=ENV, capture_output=True, text=True, timeout=TIMEOUT,
                          cwd=ROOT)


@pytest.fixture(scope="module")
def cluster():
    """A head and one more node, 1 CPU each, on this machine; always stopped. The tests run
    in the repository's root (the scenario paths are relative to it, as for the CLI)."""
    port = _free_port()
    cwd = os.getcwd()
    saved = {k: os.environ.get(k) for k in ("RAY_USAGE_STATS_ENABLED", "RAY_AUTH_TOKEN")}
    os.environ.update({k: ENV[k] for k in saved})
    # The driver connects through 127.0.0.1; Ray 2.61's processes still listen on every
    # interface (the token guards them).
    common = ["--num-cpus=1", "--object-store-memory=100000000", "--disable-usage-stats"]
    try:
        head = _ray("start", "--head", f"--port={port}", "--include-dashboard=false", *common)
        assert head.returncode == 0, head.stdout + head.stderr
        node = _ray("start", f"--address=127.0.0.1:{port}", *common)
        assert node.returncode == 0, node.stdout + node.stderr
        os.chdir(ROOT)
        ray.init(address=f"127.0.0.1:{port}", log_to_driver=False)
        deadline = time.time() + TIMEOUT
        while len([n for n in ray.nodes() if n["Alive"]]) < 2:
            assert time.time() < deadline, "the second node did not join"
            time.sleep(0.5)
        yield f"127.0.0.1:{port}"
    finally:
        if ray.is_initialized():
            ray.shutdown()
        _ray("stop", "--force")
        os.chdir(cwd)
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


@pytest.fixture(scope="module")
def cli_sweep(cli, tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "sweep"
    args = [a for g in GRID for a in ("--grid", g)] + [a for s in SET for a in ("--set", s)]
    cli("sweep", SCENARIO, *args, "--out", out, "--quiet")
    return out


def _summary(path):
    s = json.loads(path.read_text())
    return {k: v for k, v in s.items() if k not in TIMING}


def test_two_nodes(cluster):
    alive = [n for n in ray.nodes() if n["Alive"]]
    assert len(alive) == 2 and ray.cluster_resources()["CPU"] == 2


def test_sweep_gives_the_clis_files_byte_for_byte(cluster, cli_sweep, tmp_path):
    calls = []
    d = iray.sweep(SCENARIO, GRID, set=SET, out=tmp_path, chunks=4,
                   progress=lambda done, total: calls.append((done, total)))
    assert d["ray"]["chunks"] == 4 and calls[-1] == (15, 15)
    for f in ("points.csv", "optimal.csv"):
        assert (tmp_path / f).read_bytes() == (cli_sweep / f).read_bytes(), f
    # summary.json: the same but for where and how long it ran.
    assert _summary(tmp_path / "summary.json") == _summary(cli_sweep / "summary.json")
    assert json.loads((tmp_path / "summary.json").read_text())["threads"] == 2
    # And the dict is impadm.sweep's.
    local = impadm.sweep(SCENARIO, GRID, set=SET)
    for k in ("keys", "runs"):
        assert d[k] == local[k]
    for k, v in local["points"].items():
        np.testing.assert_array_equal(d["points"][k], v, err_msg=k)
    for k, v in local["optimal"].items():
        np.testing.assert_array_equal(d["optimal"][k], v, err_msg=k)
    np.testing.assert_array_equal(d["cost_map"]["cost"], local["cost_map"]["cost"])


def _task_pids(name):
    """PIDs of the Ray worker processes running a task `name` (their title is ray::NAME)."""
    pids = []
    for p in pathlib.Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                cmd = (p / "cmdline").read_bytes()
            except OSError:
                continue
            if cmd.startswith(f"ray::{name}".encode()):
                pids.append(int(p.name))
    return pids


def _kill_one_task_worker(run):
    """Runs `run()` while SIGKILLing the first Ray worker seen running a chunk; the PIDs
    killed and run's result."""
    killed, stop = [], threading.Event()

    def killer():
        while not stop.is_set() and not killed:
            for pid in _task_pids("_impadm_task"):
                try:
                    os.kill(pid, 9)
                    killed.append(pid)
                    break
                except ProcessLookupError:
                    pass
            time.sleep(0.005)

    t = threading.Thread(target=killer)
    t.start()
    try:
        return killed, run()
    finally:
        stop.set()
        t.join()


# 15 one-point chunks of two 10 s runs (about 25 ms each): long enough to be caught running.
LONG = ["duration=10"]


def test_a_worker_killed_mid_sweep_changes_nothing(cluster, tmp_path):
    """One worker is SIGKILLed while it runs a chunk; Ray runs the chunk again elsewhere."""
    killed, d = _kill_one_task_worker(
        lambda: iray.sweep(SCENARIO, GRID, set=LONG, out=tmp_path, chunks=15, max_retries=3))
    assert killed, "no worker was seen running a chunk"
    local = impadm.sweep(SCENARIO, GRID, set=LONG)
    for k, v in local["points"].items():
        np.testing.assert_array_equal(d["points"][k], v, err_msg=k)
    # The files are those of an undisturbed Ray sweep of the same grid.
    again = tmp_path / "again"
    iray.sweep(SCENARIO, GRID, set=LONG, out=again, chunks=3)
    for f in ("points.csv", "optimal.csv"):
        assert (tmp_path / f).read_bytes() == (again / f).read_bytes(), f


def test_without_retries_the_same_kill_fails_the_sweep(cluster):
    """The control: the kill above does hit a running chunk, and the retry is what saves it.
    (A kill can land just after a chunk ended; then the sweep succeeds, and it is tried again,
    at most three times.)"""
    outcomes = []
    for _ in range(3):
        def run():
            try:
                iray.sweep(SCENARIO, GRID, set=LONG, chunks=15, max_retries=0)
                return "finished"
            except ray.exceptions.WorkerCrashedError:
                return "crashed"

        killed, outcome = _kill_one_task_worker(run)
        outcomes.append((bool(killed), outcome))
        if killed and outcome == "crashed":
            break
    assert outcomes[-1] == (True, "crashed"), outcomes


def test_training_equals_local_training_and_resumes(cluster, tmp_path):
    local = impadm.train(CONFIG, seed=9)
    d = iray.train(CONFIG, seed=9, actors=2)
    assert d["ray"]["actors"] == 2 and len(d["ray"]["generation_s"]) == len(local["log"]["best"])
    d.pop("ray")
    same_training(local, d)
    # Two generations with a checkpoint, then the rest from it: the same result.
    cp = tmp_path / "session.json"
    part = iray.train(CONFIG, seed=9, actors=2, stop_after=2, checkpoint=cp)
    assert not part["finished"] and len(part["log"]["best"]) == 2
    rest = iray.train(resume=cp, actors=1)
    rest.pop("ray")
    same_training(local, rest)


def _same_dict(a, b, path=""):
    """Equal nested dicts of numbers, arrays and lists (NaN equal to NaN)."""
    assert type(a) is type(b) or isinstance(a, (float, int)), path
    if isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for k in a:
            _same_dict(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            _same_dict(x, y, f"{path}[{i}]")
    elif isinstance(a, np.ndarray):
        np.testing.assert_array_equal(a, b, err_msg=path)
    elif isinstance(a, float) and np.isnan(a):
        assert np.isnan(b), path
    else:
        assert a == b, path


def test_evaluate_equals_local(cluster):
    for kwargs in ({"duty": 0.6}, {"sweep": True}):
        local = impadm.evaluate(config=CONFIG, **kwargs)
        d = iray.evaluate(config=CONFIG, chunks=3, **kwargs)
        assert d.pop("ray")["chunks"] == 3
        _same_dict(local, d)


def test_stability_equals_local(cluster):
    from test_sweep_evaluate import STABILITY

    text = STABILITY.format(plant="mass", setup="mass = { viscous = 0.0, coulomb = 0.0 }")
    local = impadm.stability(text)
    d = iray.stability(text, chunks=5)
    assert d.pop("ray")["chunks"] == 5
    _same_dict(local, d)


def test_errors_name_the_argument(cluster):
    with pytest.raises(ValueError, match="chunks = 0"):
        iray.sweep(SCENARIO, GRID, set=SET, chunks=0)
    with pytest.raises(impadm.ScenarioError, match="controller.duty=0:1:0"):
        iray.sweep(SCENARIO, ["controller.duty=0:1:0"])
    with pytest.raises(ValueError, match="resume: give either"):
        iray.train(CONFIG, resume="x.json")
    with pytest.raises(ValueError, match="actors = 0"):
        iray.train(CONFIG, actors=0)


def test_the_tune_example_runs_two_trials(cluster, root, tmp_path):
    pytest.importorskip("ray.tune", reason="the Tune example needs ray[tune]")
    script = root / "crates/py/examples/ray_tune_train.py"
    r = subprocess.run(
        [sys.executable, str(script), "--trials", "2", "--generations", "2",
         "--address", cluster, "--storage", str(tmp_path)],
        env=ENV, capture_output=True, text=True, timeout=300, cwd=root,
    )
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    result = json.loads(r.stdout.strip().splitlines()[-1])
    assert len(result["trials"]) == 2
    # Each trial's F is impadm.train's for its settings.
    for t in result["trials"]:
        cfg = CONFIG_FOR(t["config"]["population"], t["config"]["mutation"])
        local = impadm.train(cfg)
        assert t["F"] == local["F"], t


def CONFIG_FOR(population, mutation):
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "examples"))
    try:
        from ray_tune_train import config_text
    finally:
        sys.path.pop(0)
    return config_text(population, mutation, 2)
