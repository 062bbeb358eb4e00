"""impadm on a Ray cluster: sweeps and training split over Ray tasks and actors.

Python only splits, ships and gathers; every number comes from impadm's Rust core, through the
same functions as the local calls:

* ``sweep``: the grid of ``impadm.sweep`` cut into contiguous ranges of points, each a Ray task
  running ``impadm._impadm.sweep_part`` (the Rust core on the task's CPUs), gathered by
  ``impadm._impadm.sweep_gather`` into the dict ``impadm.sweep`` returns and, with ``out``, the
  ``points.csv``, ``optimal.csv`` and ``summary.json`` of ``impadm sweep`` (same writer, same
  bytes; ``summary.json``'s timing fields say where and how long it ran).
* ``evaluate`` and ``stability``: the same for the runs of ``impadm.evaluate`` (a policy, or
  every fixed duty, on a training set: many stiffnesses, steps and noise seeds) and the grid
  units of ``impadm.stability`` (``_impadm.evaluate_part``/``evaluate_gather``,
  ``stability_part``/``stability_gather``).
* ``train``: the optimiser of ``impadm.train`` in this process (``impadm.TrainSession``), each
  generation's points evaluated by Ray actors that keep the training set loaded
  (``impadm.FitnessEvaluator``): one round trip per generation, the same parameters and log as
  ``impadm.train`` for the same seed, checkpoints and resume.

A worker that dies mid-task is replaced and the task run again (``max_retries``); the tasks are
pure functions of their arguments, so the result is unchanged.

Ray is imported only when a function here runs (``pip install "ray[default]==2.61.0"``); see
docs/RAY.md for a laptop, a ``ray start`` cluster and KubeRay.
"""

from __future__ import annotations

import os
import time
from typing import Any, Callable, Mapping, Optional, Sequence, Union

import numpy as np

from . import _impadm

__all__ = ["init", "sweep", "evaluate", "stability", "train", "split"]

#: Ray's version the tests and docs use.
RAY_VERSION = "2.61.0"


def _ray():
    try:
        import ray
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            f"impadm.ray needs Ray: pip install 'ray=={RAY_VERSION}' (see docs/RAY.md)"
        ) from e
    return ray


def init(address: Optional[str] = None, **kwargs: Any):
    """Connects to Ray unless already connected, and returns the ``ray`` module.

    ``address`` is a cluster's address (``"HOST:6379"``, ``"ray://HOST:10001"`` or ``"auto"``);
    None starts Ray on this machine (or joins the cluster ``RAY_ADDRESS`` names). ``kwargs`` go
    to ``ray.init`` (e.g. ``runtime_env={"working_dir": "."}`` to ship the scenario files to
    the workers).
    """
    ray = _ray()
    if not ray.is_initialized():
        ray.init(address=address, **kwargs)
    return ray


def split(total: int, chunks: int) -> list[tuple[int, int]]:
    """``total`` items as ``chunks`` contiguous ranges ``(start, stop)`` of sizes differing by
    at most one, in order (fewer if ``total < chunks``)."""
    if not isinstance(total, int) or total < 1:
        raise ValueError(f"total = {total!r}: must be a positive integer")
    if not isinstance(chunks, int) or chunks < 1:
        raise ValueError(f"chunks = {chunks!r}: must be a positive integer")
    chunks = min(chunks, total)
    q, r = divmod(total, chunks)
    out, start = [], 0
    for i in range(chunks):
        stop = start + q + (1 if i < r else 0)
        out.append((start, stop))
        start = stop
    return out


def _portable(scenario: Any) -> Any:
    """A scenario argument a worker can take: a path as str (the workers read it: a shared
    filesystem or ``runtime_env={"working_dir": …}``), TOML text or a dict as is."""
    if isinstance(scenario, os.PathLike):
        return os.fspath(scenario)
    return scenario


def _cluster_cpus(ray) -> int:
    return max(1, int(ray.cluster_resources().get("CPU", 1)))


def _check_positive(name: str, value: Any) -> None:
    if not isinstance(value, (int, float)) or isinstance(value, bool) or value <= 0:
        raise ValueError(f"{name} = {value!r}: must be a positive number")


def _sweep_part(scenario, grid, set, start, stop, threads):
    return _impadm.sweep_part(scenario, grid, start, stop, set=set, threads=threads)


def sweep(
    scenario: Any,
    grid: Union[Mapping[str, Any], Sequence[str]],
    *,
    set: Optional[Sequence[str]] = None,
    out: Union[str, os.PathLike, None] = None,
    address: Optional[str] = None,
    chunks: Optional[int] = None,
    num_cpus: float = 1,
    max_retries: int = 3,
    progress: Optional[Callable[[int, int], Any]] = None,
) -> dict:
    """``impadm.sweep(scenario, grid, set=set)`` on a Ray cluster; with ``out``, also the files
    of ``impadm sweep --out OUT`` (points.csv, optimal.csv, summary.json; not the plots).

    The grid's points are cut into ``chunks`` contiguous ranges (default: 4 per CPU of the
    cluster, at most one per point), each a Ray task asking for ``num_cpus`` CPUs and running
    the Rust core on that many threads. A task whose worker dies is run again, up to
    ``max_retries`` times. ``progress(done, total)`` counts points as chunks finish.

    Returns the dict ``impadm.sweep`` returns, equal to it for the same grid, plus ``files``
    (the paths written) and ``ray`` (``chunks``, ``cpus``: the cluster's CPUs, ``task_s``: each
    task's time in the Rust core, ``wall_s``).
    """
    ray = init(address)
    started = time.perf_counter()
    scenario = _portable(scenario)
    total = _impadm.sweep_size(scenario, grid, set=set)  # checks everything before any task
    cpus = _cluster_cpus(ray)
    parts, task_s, ranges = _scatter(ray, _sweep_part, [scenario, grid, set], total, chunks,
                                     num_cpus, max_retries, progress)
    rows = [row for p in parts for row in p]
    wall = time.perf_counter() - started
    d = _impadm.sweep_gather(
        scenario,
        grid,
        rows,
        set=set,
        out=None if out is None else os.fspath(out),
        threads=cpus,
        simulation_time_s=wall,
        wall_time_s=time.perf_counter() - started,
    )
    d["ray"] = {"chunks": len(ranges), "cpus": cpus, "task_s": task_s, "wall_s": wall}
    return d


def _scatter(ray, fn, args, total, chunks, num_cpus, max_retries, progress):
    """Runs ``fn(*args, start, stop, threads)`` over ``chunks`` ranges of ``total`` as Ray
    tasks; the results in order, each task's seconds, the ranges."""
    _check_positive("num_cpus", num_cpus)
    if not isinstance(max_retries, int) or isinstance(max_retries, bool) or max_retries < 0:
        raise ValueError(f"max_retries = {max_retries!r}: must be an integer >= 0")
    if chunks is None:
        chunks = max(1, int(4 * _cluster_cpus(ray) / num_cpus))
    ranges = split(total, chunks)
    threads = max(1, int(num_cpus))
    task = ray.remote(num_cpus=num_cpus, max_retries=max_retries)(_impadm_task)
    refs = [ray.put(a) for a in args]
    futures = [task.remote(fn, refs, a, b, threads) for a, b in ranges]
    index = {f: i for i, f in enumerate(futures)}
    results: list = [None] * len(futures)
    pending, done = list(futures), 0
    while pending:
        ready, pending = ray.wait(pending, num_returns=1)
        for f in ready:
            i = index[f]
            results[i] = ray.get(f)
            done += ranges[i][1] - ranges[i][0]
        if progress is not None:
            progress(done, total)
    return [r for r, _ in results], [t for _, t in results], ranges


def _impadm_task(fn, args, start, stop, threads):
    import ray

    args = [ray.get(a) if isinstance(a, ray.ObjectRef) else a for a in args]
    t0 = time.perf_counter()
    out = fn(*args, start, stop, threads)
    return out, time.perf_counter() - t0


def _evaluate_part(kwargs, start, stop, threads):
    return _impadm.evaluate_part(start, stop, threads=threads, **kwargs)


def evaluate(
    policy: Any = None,
    *,
    duty: Optional[float] = None,
    sweep: bool = False,
    config: Any = None,
    stiffness: Optional[Sequence[float]] = None,
    plant: Optional[str] = None,
    address: Optional[str] = None,
    chunks: Optional[int] = None,
    num_cpus: float = 1,
    max_retries: int = 3,
    progress: Optional[Callable[[int, int], Any]] = None,
) -> dict:
    """``impadm.evaluate(policy, duty=…, sweep=…, config=…, stiffness=…, plant=…)`` with its runs
    split into ``chunks`` Ray tasks (default 4 per CPU of the cluster), each running
    ``_impadm.evaluate_part`` on ``num_cpus`` threads, gathered by ``_impadm.evaluate_gather``:
    the same dict, plus ``ray`` (``chunks``, ``task_s``). A policy or config given as a path is
    read by the workers (docs/RAY.md, "Files"). ``progress(done, total)`` counts runs."""
    ray = init(address)
    kwargs = dict(policy=_portable(policy), duty=duty, sweep=sweep, config=_portable(config),
                  stiffness=None if stiffness is None else list(stiffness), plant=plant)
    total = _impadm.evaluate_size(**kwargs)
    parts, task_s, ranges = _scatter(ray, _evaluate_part, [kwargs], total, chunks, num_cpus,
                                     max_retries, progress)
    runs = [r for p in parts for r in p]
    d = _impadm.evaluate_gather(runs, **kwargs)
    d["ray"] = {"chunks": len(ranges), "task_s": task_s}
    return d


def _stability_part(config, start, stop, threads):
    return _impadm.stability_part(config, start, stop, threads=threads)


def stability(
    config: Any,
    *,
    address: Optional[str] = None,
    chunks: Optional[int] = None,
    num_cpus: float = 1,
    max_retries: int = 3,
    progress: Optional[Callable[[int, int], Any]] = None,
) -> dict:
    """``impadm.stability(config)`` with its grid split into ``chunks`` Ray tasks of whole
    units (one period, delay and stiffness, every duty; default 4 tasks per CPU of the cluster),
    each ``_impadm.stability_part`` on ``num_cpus`` threads, gathered by
    ``_impadm.stability_gather``: the same dict, plus ``ray`` (``chunks``, ``task_s``).
    ``progress(done, total)`` counts units."""
    ray = init(address)
    config = _portable(config)
    total = _impadm.stability_size(config)
    parts, task_s, ranges = _scatter(ray, _stability_part, [config], total, chunks, num_cpus,
                                     max_retries, progress)
    d = _impadm.stability_gather(config, [r for p in parts for r in p])
    d["ray"] = {"chunks": len(ranges), "task_s": task_s}
    return d


class _Evaluator:
    """A Ray actor holding a training set (``impadm.FitnessEvaluator``)."""

    def __init__(self, config: str, threads: int):
        self.fit = _impadm.FitnessEvaluator(config, threads=threads)

    def evaluate(self, xs):
        return self.fit.evaluate(xs)

    def pid(self) -> int:
        return os.getpid()


def _write_atomic(path: str, text: str) -> None:
    tmp = f"{path}.tmp"
    with open(tmp, "w") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def train(
    config: Any = None,
    *,
    seed: Optional[int] = None,
    resume: Union[str, os.PathLike, None] = None,
    checkpoint: Union[str, os.PathLike, None] = None,
    stop_after: Optional[int] = None,
    address: Optional[str] = None,
    actors: Optional[int] = None,
    num_cpus: float = 1,
    max_restarts: int = 3,
    progress: Optional[Callable[[int, int], Any]] = None,
) -> dict:
    """``impadm.train(config, seed=seed)`` with each generation's fitness computed on a Ray
    cluster: the same parameters, F, R, log and evaluations for the same seed.

    The optimiser runs here (``impadm.TrainSession``); ``actors`` Ray actors (default: one per
    ``num_cpus`` CPUs of the cluster) each load the training set once
    (``impadm.FitnessEvaluator``) and evaluate a contiguous block of every generation's points:
    one round trip per generation. An actor whose worker dies is restarted (up to
    ``max_restarts`` times) and its block evaluated again.

    ``checkpoint``: a file to which the session's state is written (atomically) after every
    generation; ``resume``: such a file (or its text) to continue from, in place of ``config``
    and ``seed`` — the result is that of an uninterrupted run. ``stop_after``: stop after that
    many generations of this call (``finished`` is then False). ``progress(generation, told)``
    is called after each generation with the session's generation count and this call's.

    Returns the dict ``impadm.train`` returns (its ``weights_json``'s provenance source is
    ``impadm.TrainSession (Python)``), plus ``ray`` (``actors``, ``generation_s``: the
    wall time of each generation's round trip).
    """
    ray = init(address)
    _check_positive("num_cpus", num_cpus)
    if stop_after is not None and (not isinstance(stop_after, int) or stop_after < 1):
        raise ValueError(f"stop_after = {stop_after!r}: must be a positive integer")
    if resume is not None:
        if config is not None or seed is not None:
            raise ValueError("resume: give either a checkpoint to resume or config (and seed)")
        text = os.fspath(resume)
        if os.path.isfile(text):
            with open(text) as f:
                text = f.read()
        session = _impadm.TrainSession.resume(text)
    elif config is None:
        raise ValueError("config: give a training configuration (or resume=CHECKPOINT)")
    else:
        session = _impadm.TrainSession(config, seed=seed)
    if actors is None:
        actors = max(1, int(_cluster_cpus(ray) / num_cpus))
    if not isinstance(actors, int) or actors < 1:
        raise ValueError(f"actors = {actors!r}: must be a positive integer")
    threads = max(1, int(num_cpus))
    cls = ray.remote(num_cpus=num_cpus, max_restarts=max_restarts, max_task_retries=max_restarts)(
        _Evaluator
    )
    pool = [cls.remote(session.config, threads) for _ in range(actors)]
    generation_s = []
    told = 0
    try:
        while not session.finished and (stop_after is None or told < stop_after):
            t0 = time.perf_counter()
            xs = session.ask()
            blocks = split(len(xs), len(pool))
            futures = [pool[i].evaluate.remote(xs[a:b]) for i, (a, b) in enumerate(blocks)]
            fitness = np.concatenate(ray.get(futures))
            session.tell(fitness)
            generation_s.append(time.perf_counter() - t0)
            told += 1
            if checkpoint is not None:
                _write_atomic(os.fspath(checkpoint), session.checkpoint())
            if progress is not None:
                progress(session.generations, told)
    finally:
        for a in pool:
            ray.kill(a)
    d = session.result()
    d["ray"] = {"actors": actors, "generation_s": generation_s}
    return d
