"""Type stubs of the native module impadm._impadm (see docs/PYTHON.md)."""

import os
from typing import Any, Callable, Literal, Mapping, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

#: A scenario: a path to a .toml file, TOML text, or a dict with the same keys (docs/SCENARIO.md).
Scenario = Union[str, os.PathLike[str], Mapping[str, Any]]
#: `progress(done, total)`, called between chunks of work.
Progress = Callable[[int, int], Any]
FloatArray = npt.NDArray[np.float64]
Vector2 = Union[Sequence[float], FloatArray]

class ScenarioError(ValueError):
    """A scenario or override that does not load; the message names the key and the value."""

class ControlError(RuntimeError):
    """A control law could not compute a command (an IK target out of reach, a singularity)."""

def resolve(scenario: Scenario, set: Optional[Sequence[str]] = None) -> list[dict[str, Any]]:
    """The runs with every value they use (the CLI's scenario.resolved.toml), each with its name."""

class Result:
    """One simulated run: its cost, label and trace (one entry per controller sample)."""

    name: str
    controller: str
    plant: Literal["mass", "arm"]
    cost: Optional[float]
    label: Literal["converged", "oscillating", "diverging", "diverged", "failed"]
    status: Literal["finished", "diverged", "failed"]
    failure: Optional[str]
    max_abs_error: float
    final_error: float
    t: FloatArray
    position: FloatArray
    reference: FloatArray
    command: FloatArray
    force: FloatArray
    true_force: FloatArray
    effort: FloatArray
    duty: FloatArray
    phase: npt.NDArray[np.int8]
    state: FloatArray

@overload
def simulate(
    scenario: Scenario,
    run: None = None,
    *,
    set: Optional[Sequence[str]] = None,
    progress: Optional[Progress] = None,
) -> list[Result]: ...
@overload
def simulate(
    scenario: Scenario,
    run: Union[str, int],
    *,
    set: Optional[Sequence[str]] = None,
    progress: Optional[Progress] = None,
) -> Result: ...
def sweep(
    scenario: Scenario,
    grid: Union[Mapping[str, Union[str, Sequence[Any], FloatArray]], Sequence[str]],
    *,
    set: Optional[Sequence[str]] = None,
    threads: Optional[int] = None,
    progress: Optional[Progress] = None,
) -> dict[str, Any]:
    """The scenario over a grid of key values (impadm sweep): points, cost map, optimal n."""

def evaluate(
    policy: Union[str, os.PathLike[str], None] = None,
    *,
    duty: Optional[float] = None,
    sweep: bool = False,
    config: Optional[Scenario] = None,
    stiffness: Optional[Sequence[float]] = None,
    plant: Optional[Literal["mass", "arm"]] = None,
    threads: Optional[int] = None,
    progress: Optional[Progress] = None,
) -> dict[str, Any]:
    """A policy on a training set (impadm evaluate): F, R_fwd, R_bwd and every run's J."""

def stability(
    config: Scenario,
    *,
    threads: Optional[int] = None,
    progress: Optional[Progress] = None,
) -> dict[str, Any]:
    """rho of the period map over a stability config's grid (impadm stability)."""

def train(
    config: Scenario,
    *,
    seed: Optional[int] = None,
    stop_after: Optional[int] = None,
    progress: Optional[Progress] = None,
) -> dict[str, Any]:
    """Trains the neural duty policy (impadm train): parameters, F, log, weights_json."""

#: A point's row of a split sweep: per run (cost or None, stable, label).
PointRow = list[Tuple[Optional[float], bool, str]]
Grid = Union[Mapping[str, Any], Sequence[str]]

def sweep_size(
    scenario: Scenario, grid: Grid, *, set: Optional[Sequence[str]] = None, threads: Optional[int] = None
) -> int:
    """The grid's number of points, after every check sweep makes before running."""

def sweep_part(
    scenario: Scenario,
    grid: Grid,
    start: int,
    stop: int,
    *,
    set: Optional[Sequence[str]] = None,
    threads: Optional[int] = None,
) -> list[PointRow]:
    """Runs grid points start..stop-1 of sweep(scenario, grid, set=set): one row per point."""

def sweep_gather(
    scenario: Scenario,
    grid: Grid,
    rows: Sequence[PointRow],
    *,
    set: Optional[Sequence[str]] = None,
    out: Union[str, os.PathLike[str], None] = None,
    threads: int = 1,
    simulation_time_s: float = 0.0,
    wall_time_s: float = 0.0,
) -> dict[str, Any]:
    """Every point's row into sweep's dict and, with out, impadm sweep's points.csv,
    optimal.csv and summary.json (the same writer); `files` lists what was written."""

def evaluate_size(
    policy: Union[str, os.PathLike[str], None] = None,
    *,
    duty: Optional[float] = None,
    sweep: bool = False,
    config: Optional[Scenario] = None,
    stiffness: Optional[Sequence[float]] = None,
    plant: Optional[Literal["mass", "arm"]] = None,
) -> int:
    """The number of runs evaluate(...) with these arguments simulates, after its checks."""

def evaluate_part(
    start: int,
    stop: int,
    policy: Union[str, os.PathLike[str], None] = None,
    *,
    duty: Optional[float] = None,
    sweep: bool = False,
    config: Optional[Scenario] = None,
    stiffness: Optional[Sequence[float]] = None,
    plant: Optional[Literal["mass", "arm"]] = None,
    threads: Optional[int] = None,
) -> list[Tuple[Optional[float], str]]:
    """Runs start..stop-1 of evaluate(...)'s runs: per run (cost or None, label)."""

def evaluate_gather(
    runs: Sequence[Tuple[Optional[float], str]],
    policy: Union[str, os.PathLike[str], None] = None,
    *,
    duty: Optional[float] = None,
    sweep: bool = False,
    config: Optional[Scenario] = None,
    stiffness: Optional[Sequence[float]] = None,
    plant: Optional[Literal["mass", "arm"]] = None,
) -> dict[str, Any]:
    """Every run's (cost, label), in order, into evaluate(...)'s dict."""

#: A row of a split stability map: period, delay, stiffness, duty, rho, extra columns, converged.
StabilityRow = Tuple[float, float, float, float, float, list[float], bool]

def stability_size(config: Scenario) -> int:
    """Units (one period, delay and stiffness each) of stability(config), in its order."""

def stability_part(
    config: Scenario, start: int, stop: int, *, threads: Optional[int] = None
) -> list[StabilityRow]:
    """The rows of units start..stop-1 of stability(config)."""

def stability_gather(config: Scenario, rows: Sequence[StabilityRow]) -> dict[str, Any]:
    """Every unit's rows, in order, into stability(config)'s dict."""

class TrainSession:
    """impadm.train one generation at a time, the fitness computed by the caller (ask/tell)."""

    def __init__(self, config: Scenario, *, seed: Optional[int] = None) -> None: ...
    @staticmethod
    def resume(checkpoint: str) -> "TrainSession":
        """The session whose checkpoint() text this is."""
    def checkpoint(self) -> str:
        """The session's state as JSON text (configuration, log, optimiser)."""
    @property
    def finished(self) -> bool: ...
    @property
    def dim(self) -> int: ...
    @property
    def generations(self) -> int: ...
    @property
    def evaluations(self) -> int: ...
    @property
    def config(self) -> str:
        """The resolved configuration (TOML), for FitnessEvaluator."""
    def ask(self) -> npt.NDArray[np.float64]:
        """The next generation's points, shape (n, dim)."""
    def tell(self, fitness: FloatArray) -> dict[str, Any]:
        """Their F, in order; runs the generation and returns its log row."""
    def result(self) -> dict[str, Any]:
        """The dict impadm.train returns, for the training so far."""

class FitnessEvaluator:
    """A training configuration's training set, loaded once, evaluating F of points."""

    def __init__(self, config: Scenario, *, threads: Optional[int] = None) -> None: ...
    @property
    def dim(self) -> int: ...
    def evaluate(self, xs: npt.NDArray[np.float64]) -> FloatArray:
        """F of each row of xs (shape (n, dim))."""

class Command:
    """What the controller asks of the drive for one sample."""

    @property
    def kind(self) -> Literal["effort", "setpoint", "blend"]: ...
    @property
    def weight(self) -> float:
        """The admittance share: 0 (effort), 1 (set-point), n (blend: averaged control)."""
    @property
    def effort(self) -> Union[float, FloatArray, None]: ...
    @property
    def position(self) -> Union[float, FloatArray, None]: ...
    @property
    def velocity(self) -> Union[float, FloatArray, None]: ...

class Controller:
    """A scenario run's controller for your own loop: measurements in, command out."""

    name: str
    sample_period: float
    def __init__(
        self,
        scenario: Scenario,
        run: Union[str, int, None] = None,
        *,
        set: Optional[Sequence[str]] = None,
    ) -> None: ...
    @property
    def plant(self) -> Literal["mass", "arm"]: ...
    def reset(self) -> None: ...
    @overload
    def update(
        self,
        t: float,
        position: float,
        velocity: float,
        force: float,
        reference: Optional[Tuple[float, float, float]] = None,
        *,
        force_time: Optional[float] = None,
    ) -> Command: ...
    @overload
    def update(
        self,
        t: float,
        position: Vector2,
        velocity: Vector2,
        force: Vector2,
        reference: Optional[Tuple[float, float, float]] = None,
        *,
        force_time: Optional[float] = None,
    ) -> Command: ...
    @overload
    def drive(self, cmd: Command, t: float, t_k: float, position: float, velocity: float) -> float: ...
    @overload
    def drive(
        self, cmd: Command, t: float, t_k: float, position: Vector2, velocity: Vector2
    ) -> FloatArray: ...
    @property
    def duty(self) -> float: ...
    @property
    def phase(self) -> Literal["impedance", "admittance"]: ...
    @property
    def estimate(self) -> Optional[dict[str, float]]: ...
    @property
    def contact_point(self) -> Union[float, FloatArray]: ...
    @property
    def normal(self) -> Union[float, FloatArray]: ...
    @property
    def guarded(self) -> bool: ...
    @property
    def fault(self) -> Optional[dict[str, Union[str, float]]]: ...
    def clear_fault(self) -> Optional[dict[str, Union[str, float]]]: ...
    @property
    def activity(self) -> dict[str, int]: ...
    def retarget(
        self,
        inertia: float,
        damping: float,
        stiffness: float,
        *,
        tangential: Optional[Tuple[float, float, float]] = None,
    ) -> None: ...

#: A task axis: None (free), (M_d, D_d, K_d), or {inertia, stiffness, damping | damping_ratio}.
Axis = Union[None, Tuple[float, float, float], Mapping[str, float]]
#: What a robot provides each sample (docs/MODEL.md §18.0): q, dq, position, rotation, jacobian
#: (6×N, linear rows then angular), jdot_qdot (optional), mass_matrix, coriolis, gravity.
RobotState = Mapping[str, Union[Sequence[float], FloatArray]]

class TaskCommand:
    """What the task-space controller asks of the arm's drive for one sample."""

    @property
    def kind(self) -> Literal["effort", "setpoint", "blend"]: ...
    @property
    def weight(self) -> float: ...
    @property
    def effort(self) -> Optional[FloatArray]:
        """Joint torques (N m) of an effort or a blend."""
    @property
    def position(self) -> Optional[FloatArray]:
        """The joint set-point q_d (rad) of a set-point or a blend."""
    @property
    def velocity(self) -> Optional[FloatArray]:
        """The set-point rate q̇_d (rad/s)."""

class TaskController:
    """The hybrid controller in task space for an arm of 1 to 7 joints, fed each sample with the
    robot's own model (docs/MODEL.md §18); controller kind, policy, timing and command from an
    arm scenario's run."""

    name: str
    sample_period: float
    joints: int
    def __init__(
        self,
        scenario: Scenario,
        joints: int,
        *,
        frame: Union[Sequence[Sequence[float]], FloatArray],
        contact: Union[Sequence[float], FloatArray],
        posture_rest: Union[Sequence[float], FloatArray],
        run: Union[str, int, None] = None,
        set: Optional[Sequence[str]] = None,
        contact_rotation: Union[Sequence[Sequence[float]], FloatArray, None] = None,
        axes: Optional[Sequence[Axis]] = None,
        kp: Union[float, Sequence[float], FloatArray, None] = None,
        kv: Union[float, Sequence[float], FloatArray, None] = None,
        posture_stiffness: float = 25.0,
        posture_damping: float = 10.0,
        ik_damping: float = 0.01,
        joint_rate_limit: float = ...,
        inertia_damping: float = 0.0,
        feature_axes: Union[Sequence[Sequence[float]], FloatArray, None] = None,
    ) -> None: ...
    def update(
        self,
        t: float,
        state: RobotState,
        wrench: Union[Sequence[float], FloatArray],
        reference: Union[None, Tuple[float, float, float], Mapping[str, Any]] = None,
        *,
        force_time: Optional[float] = None,
    ) -> TaskCommand: ...
    @property
    def guarded(self) -> bool: ...
    @property
    def fault(self) -> Optional[dict[str, Union[str, float]]]: ...
    def clear_fault(self) -> None: ...
    def drive(self, cmd: TaskCommand, t: float, t_k: float, state: RobotState) -> FloatArray: ...
    def reset(self) -> None: ...
    @property
    def duty(self) -> float: ...
    @property
    def phase(self) -> Literal["impedance", "admittance"]: ...
    def features(
        self, state: RobotState, wrench: Union[Sequence[float], FloatArray]
    ) -> Tuple[float, float, float, float, float, float]: ...
