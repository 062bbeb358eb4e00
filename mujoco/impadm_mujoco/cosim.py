"""impadm's controllers at 1 kHz against MuJoCo's physics (issue 16 item 2).

The controller is `impadm.Controller` (the same Rust object `impadm simulate` and the deployment
loop call); everything else is on this side: MuJoCo integrates the robot and the wall at a finer
step (default T/20 = 50 µs), the drive law between samples is the controller's `drive` (the held
effort, or the inner servo with its first-order hold and the model compensation, evaluated at
every physics step), and the force sensor is re-implemented here: the wall's true force is
recorded after every physics step, read `T_d` late with linear interpolation (zero before
`t = 0`), plus `σ` times a standard normal from NumPy's generator (`numpy.random.default_rng`):
not impadm's ChaCha8 stream, so MuJoCo and impadm see different noise realisations of the same
law. The cost is MODEL §11's trapezoid `J = ½ ∫ (x − x_r)² dt` against impadm's own ideal
reference `x_r` (MODEL §10, from `impadm.simulate`) — the reference is the ideal response of
the desired impedance, not a plant, so it does not depend on the physics engine.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import models


@dataclass
class CoSimResult:
    """One run in MuJoCo."""

    name: str
    cost: float | None  # J (m² s), None when the run diverged or a law failed
    status: str  # "finished", "diverged" or "failed: <reason>"
    t: np.ndarray = field(repr=False)
    position: np.ndarray = field(repr=False)  # x (mass) or the normal displacement n̂·(p − p_c) (arm)
    reference: np.ndarray = field(repr=False)  # x_r
    force: np.ndarray = field(repr=False)  # measured force along the normal (N)
    duty: np.ndarray = field(repr=False)
    phase: np.ndarray = field(repr=False)  # 0 impedance, 1 admittance


class DelayLine:
    """The force sensor's delay: samples pushed at known times, read `delay` late, linearly."""

    def __init__(self, delay: float, dim: int, capacity: int):
        self.delay = delay
        self.times = np.full(capacity, -np.inf)
        self.values = np.zeros((capacity, dim))
        self.head = -1
        self.capacity = capacity

    def push(self, t: float, value) -> None:
        self.head = (self.head + 1) % self.capacity
        self.times[self.head] = t
        self.values[self.head] = value

    def read(self, t: float) -> np.ndarray:
        want = t - self.delay
        if want < 0.0:
            return np.zeros(self.values.shape[1])
        # Walk back from the newest sample to the pair around `want`.
        i = self.head
        for _ in range(self.capacity - 1):
            j = (i - 1) % self.capacity
            if self.times[j] <= want + 1e-12:
                t0, t1 = self.times[j], self.times[i]
                if want >= t1 - 1e-12:
                    return self.values[i].copy()
                w = (want - t0) / (t1 - t0)
                return (1.0 - w) * self.values[j] + w * self.values[i]
            i = j
        raise ValueError(f"sensor.delay = {self.delay} s is longer than the delay line holds")


def run(scenario, run=None, *, physics_substeps: int = 20, noise_seed: int = 1, impadm=None, ideal=None) -> CoSimResult:
    """Runs one run of `scenario` (path, TOML text or dict, as `impadm` takes it) in MuJoCo.

    `ideal` is impadm's own `simulate` result of the same run, if the caller has it already
    (its reference x_r is the cost's); otherwise it is computed here."""
    import mujoco

    if impadm is None:
        import impadm
    resolved = impadm.resolve(scenario)
    index = _index(resolved, run)
    spec = resolved[index]
    ctl = impadm.Controller(scenario, run=index)
    if ideal is None:
        ideal = impadm.simulate(scenario, run=index)
    T = float(spec["timing"]["sample_period"])
    N = int(round(float(spec["duration"]) / T))
    dt = T / physics_substeps
    plant = spec["plant"]
    xml = models.mass_xml(spec, dt, models.INTEGRATOR) if plant == "mass" else models.arm_xml(spec, dt, models.INTEGRATOR)
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    if plant == "arm":
        geo = models.arm_geometry(spec)
        data.qpos[:] = geo["q0"]
        pc, normal = geo["contact_point"], geo["normal"]
    mujoco.mj_forward(model, data)
    sensor = spec["sensor"]
    delay, sigma = float(sensor["delay"]), float(sensor["noise"])
    dim = 1 if plant == "mass" else 2
    line = DelayLine(delay, dim, int(np.ceil(delay / dt)) + 4)
    probe = models.WallProbe(model)
    line.push(0.0, probe.force(data)[:dim])
    rng = np.random.default_rng(noise_seed)
    bound = float(spec["divergence_bound"])
    xs = np.full(N + 1, np.nan)
    fs = np.zeros(N + 1)
    duty = np.zeros(N + 1)
    phase = np.zeros(N + 1, np.int8)
    status = "finished"
    for k in range(N + 1):
        tk = k * T
        if plant == "mass":
            pos, vel = float(data.qpos[0]), float(data.qvel[0])
            x = pos
        else:
            pos, vel = data.qpos.copy(), data.qvel.copy()
            x = float(normal @ (data.site("tool").xpos[:2] - pc))
        if not (np.isfinite(x) and abs(x) <= bound and np.all(np.isfinite(data.qvel))):
            status = "diverged"
            break
        xs[k] = x
        if k == N:
            break
        measured = line.read(tk) + sigma * rng.standard_normal(dim)
        f = float(measured[0]) if plant == "mass" else measured
        fs[k] = f if plant == "mass" else float(normal @ measured)
        try:
            cmd = ctl.update(tk, pos, vel, f)
        except Exception as e:  # a law that cannot compute a command (IK out of reach)
            status = f"failed: {e}"
            break
        duty[k] = ctl.duty
        phase[k] = 1 if ctl.phase == "admittance" else 0
        held = cmd.effort if cmd.kind == "effort" else None
        for s in range(physics_substeps):
            t = tk + s * dt
            if held is None:
                if plant == "mass":
                    effort = ctl.drive(cmd, t, tk, float(data.qpos[0]), float(data.qvel[0]))
                else:
                    effort = ctl.drive(cmd, t, tk, data.qpos.copy(), data.qvel.copy())
            else:
                effort = held
            data.ctrl[:] = effort
            mujoco.mj_step(model, data)
            line.push(t + dt, probe.force(data)[:dim])
    t_axis = np.arange(N + 1) * T
    xr = np.asarray(ideal.reference, dtype=float)
    cost = None
    if status == "finished":
        e2 = (xs - xr) ** 2
        cost = float(0.5 * T * (e2.sum() - 0.5 * (e2[0] + e2[-1])))
    return CoSimResult(
        name=spec.get("name", str(index)),
        cost=cost,
        status=status,
        t=t_axis,
        position=xs,
        reference=xr,
        force=fs,
        duty=duty,
        phase=phase,
    )


def _index(resolved: list, run) -> int:
    if run is None:
        if len(resolved) != 1:
            names = ", ".join(repr(r.get("name")) for r in resolved)
            raise ValueError(f"the scenario has {len(resolved)} runs ({names}): name one with run=")
        return 0
    if isinstance(run, int):
        if not 0 <= run < len(resolved):
            raise ValueError(f"run = {run}: the scenario has {len(resolved)} runs")
        return run
    for i, r in enumerate(resolved):
        if r.get("name") == run:
            return i
    names = ", ".join(repr(r.get("name")) for r in resolved)
    raise ValueError(f"run = {run!r}: no run of that name (the runs are {names})")
