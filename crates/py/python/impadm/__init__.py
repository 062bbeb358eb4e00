"""impadm for Python: the adaptive hybrid impedance/admittance controller.

Scenarios (a path to a .toml file, TOML text, or a dict with the same keys; see
docs/SCENARIO.md) run through impadm's Rust core, with NumPy arrays out:

>>> import impadm
>>> r = impadm.simulate({"controller": {"kind": "hybrid", "duty": 0.6},
...                      "environment": {"stiffness": 1300}, "seed": 1}, run=0)
>>> r.cost, r.label                                   # doctest: +SKIP
(1.18...e-06, 'converged')

The controller of a scenario for your own loop:

>>> ctl = impadm.Controller("scenarios/fig2_11_ke1300.toml")   # doctest: +SKIP
>>> cmd = ctl.update(0.0, 0.0, 0.0, 0.0)                        # doctest: +SKIP
>>> force = ctl.drive(cmd, 0.0, 0.0, 0.0, 0.0)                  # doctest: +SKIP

Functions: resolve, simulate, sweep, evaluate, stability, train. Classes: Controller, Command, Result,
TaskController and TaskCommand (the task-space controller for an arm of up to 7 joints fed with
the robot's own model, docs/MODEL.md §18), TrainSession and FitnessEvaluator (training with the
fitness computed elsewhere).
Exceptions: ScenarioError (a ValueError), ControlError (a RuntimeError). See docs/PYTHON.md.

On a Ray cluster: ``import impadm.ray`` (sweeps and training; docs/RAY.md).
"""

from ._impadm import (
    Command,
    ControlError,
    Controller,
    FitnessEvaluator,
    Result,
    ScenarioError,
    TaskCommand,
    TaskController,
    TrainSession,
    __version__,
    evaluate,
    resolve,
    simulate,
    stability,
    sweep,
    train,
)

__all__ = [
    "Command",
    "ControlError",
    "Controller",
    "FitnessEvaluator",
    "Result",
    "ScenarioError",
    "TaskCommand",
    "TaskController",
    "TrainSession",
    "__version__",
    "evaluate",
    "resolve",
    "simulate",
    "stability",
    "sweep",
    "train",
]
