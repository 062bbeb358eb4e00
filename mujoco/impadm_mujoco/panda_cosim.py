"""impadm's task-space controller (`impadm.TaskController`, docs/MODEL.md §18) on the 7-DOF arm
in MuJoCo (`panda.py`), pressing on the compliant inclined surface (issue 19 items 3-4).

Each sample T the controller is fed `panda.StateReader`'s robot state (what libfranka hands a
controller: q, q̇, the tool pose and Jacobian, J̇ q̇, M, C q̇, G) and the measured wrench; MuJoCo
integrates the arm at T/20 (RK4). Between samples the drive is `TaskController.drive`: the held
torque of an impedance sample, or the joint servo `K_p (q_d + q̇_d (t − t_k) − q) − K_v q̇ + c + g`
of an admittance sample, evaluated at every physics step with the measured q, q̇ of that step and
the robot's `c + g` of the sample (held over the sample, as a 1 kHz drive computes its model
compensation). The force sensor is cosim.py's: the surface's true force, `T_d` late, linearly
interpolated, plus `σ` N of NumPy noise per component (the torque part of the wrench is zero).

The task frame is the 2-link arm's (MODEL §5) in the x-z plane: its first axis `n̂` points INTO
the surface (the opposite of `panda.Surface.normal`), so that a positive command along it
presses, the second is the tangent up the slope, the third the horizontal tangent; the tool's
orientation is held by a rotational impedance about all three axes (`ROTATION`). The duty
policy's features are taken along the base x and z axes (`FEATURE_AXES`), which are the planar
arm's x and y here (same wall angle, gravity along the second axis): a policy trained on the
2-link model sees the same kind of signals.

The cost is the one of MODEL §11 along `n̂`: `J = ½ ∫ (n̂·(p − p_c) − x_r)² dt`, against impadm's
ideal reference `x_r` of the same desired impedance, stiffness and command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import models, panda
from .cosim import DelayLine

# The drive's joint servo: the 2-link experiments' stiff inner position loop, k_p = 1e6 N m/rad
# on every joint, with k_v = 2 ζ sqrt(k_p M_jj(q0)), ζ = 0.7, per joint from the diagonal of the
# true mass matrix at the initial contact (0.69, 1.53, 1.00, 0.92, 0.078, 0.086, 0.055 kg m²):
# its fastest mode, sqrt(k_p/M_77) ≈ 4300 rad/s, is 0.21 rad per 50 µs physics step (RK4).
# Measured: at k_p = 1e5 the transfer's τ̇/k_p term turns the force noise into a velocity kick at
# every switch large enough that the hybrid at n = 0.6 is 30-40x worse than both pure laws at
# 10 N/m (8.96e-6 against 2.8e-7 and 2.3e-7, exact model).
SERVO_KP = 1e6
SERVO_ZETA = 0.7
# The tool's orientation: a rotational impedance about each task axis (M_d kg m², K_d N m/rad,
# damping ratio 0.9).
ROTATION = {"inertia": 0.05, "stiffness": 50.0, "damping_ratio": 0.9}
# The null-space posture task (redundancy: 7 joints, 6 task axes): q̈_0 = K_n (q_rest − q) − D_n q̇.
POSTURE_STIFFNESS = 25.0
POSTURE_DAMPING = 10.0
IK_DAMPING = 0.01  # λ (m, rad) of the damped-least-squares IK
JOINT_RATE_LIMIT = float(panda.DQ_MAX.min())  # rad/s: the slowest joint's datasheet rate
FEATURE_AXES = ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0))
# The controller's model of the arm, as the 2-link experiments' (M̂ = 0.8 M, m̂ = 0.9 m, MODEL §5):
# the robot hands over M̂ = 0.8 M and ĉ = 0.8 c, ĝ = 0.9 g; the drive's servo compensates with the
# same ĉ + ĝ. With the exact model (1, 1) computed-torque impedance has nothing to get wrong but the
# joint friction and is the best controller everywhere (measured: the note of issue 19).
MODEL_INERTIA_SCALE = 0.8
MODEL_GRAVITY_SCALE = 0.9


@dataclass
class PandaRun:
    """One run of the 7-DOF arm in MuJoCo."""

    name: str
    cost: float | None  # J (m² s), None when the run diverged or failed
    status: str  # "finished", "diverged" or "failed: <reason>"
    t: np.ndarray = field(repr=False)
    position: np.ndarray = field(repr=False)  # n̂·(p − p_c) (m)
    reference: np.ndarray = field(repr=False)  # x_r (m)
    force: np.ndarray = field(repr=False)  # measured force along n̂ (N)
    duty: np.ndarray = field(repr=False)
    phase: np.ndarray = field(repr=False)  # 0 impedance, 1 admittance
    torque: np.ndarray = field(repr=False)  # the drive's torque at t_k (N m, 7 per sample)
    torque_before: np.ndarray = field(repr=False)  # ... just before t_k (the previous sample's, at its end)
    q: np.ndarray = field(repr=False)  # joint angles per sample (rad)
    tangential: np.ndarray = field(repr=False)  # t̂·(p − p_c) (m)
    orientation: np.ndarray = field(repr=False)  # |rotation vector of R R_c^T| (rad)


def geometry(surface: panda.Surface = panda.SURFACE) -> dict:
    """The initial contact and the task frame: `q0`, `p_c`, `frame` (columns n̂ into the surface,
    the slope tangent, the horizontal tangent), `R_c` (the tool's orientation at q0)."""
    nominal = panda.nominal_configuration(surface)
    out = -np.asarray(nominal["normal"], float)
    t1 = np.asarray(nominal["tangents"], float)[:, 0]
    t2 = np.cross(out, t1)
    frame = np.column_stack([out, t1, t2])
    import mujoco

    model = panda.panda_model(1000.0, timestep=1e-3)
    data = mujoco.MjData(model)
    data.qpos[:] = nominal["q0"]
    mujoco.mj_forward(model, data)
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tool")
    inertia = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, inertia)
    return {
        "q0": np.asarray(nominal["q0"], float),
        "kv": 2.0 * SERVO_ZETA * np.sqrt(SERVO_KP * np.diag(inertia)),
        "contact": np.asarray(nominal["contact_point"], float),
        "frame": frame,
        "contact_rotation": data.site_xmat[site].reshape(3, 3).copy(),
    }


_GEOMETRY: dict | None = None


def _geometry() -> dict:
    global _GEOMETRY
    if _GEOMETRY is None:
        _GEOMETRY = geometry()
    return _GEOMETRY


def controller(scenario, run=0, *, impadm=None, **overrides):
    """The `impadm.TaskController` of one run of an arm scenario for the 7-DOF arm."""
    if impadm is None:
        import impadm
    g = _geometry()
    resolved = impadm.resolve(scenario)[run if isinstance(run, int) else 0]
    target = resolved["target"]
    tangential = {"inertia": target["inertia"], "damping": target["damping"], "stiffness": target["stiffness"]}
    kw = dict(
        frame=g["frame"],
        contact=g["contact"],
        contact_rotation=g["contact_rotation"],
        posture_rest=g["q0"],
        axes=[None, tangential, tangential, ROTATION, ROTATION, ROTATION],
        kp=SERVO_KP,
        kv=g["kv"],
        posture_stiffness=POSTURE_STIFFNESS,
        posture_damping=POSTURE_DAMPING,
        ik_damping=IK_DAMPING,
        joint_rate_limit=JOINT_RATE_LIMIT,
        feature_axes=FEATURE_AXES,
    )
    # The interaction axis carries the scenario's own (normal) desired impedance.
    kw["axes"][0] = {"inertia": target["inertia"], "damping": target["damping"], "stiffness": target["stiffness"]}
    kw.update(overrides)
    return impadm.TaskController(scenario, 7, run=run, **kw)


def model_state(state: dict, inertia_scale: float = MODEL_INERTIA_SCALE, gravity_scale: float = MODEL_GRAVITY_SCALE) -> dict:
    """The robot state with the controller's (wrong) model: M̂, ĉ scaled by `inertia_scale`, ĝ
    by `gravity_scale`; kinematics, Jacobians and the wrench as measured."""
    out = dict(state)
    out["mass_matrix"] = state["mass_matrix"] * inertia_scale
    out["coriolis"] = state["coriolis"] * inertia_scale
    out["gravity"] = state["gravity"] * gravity_scale
    return out


def run(scenario, run=0, *, physics_substeps: int = 20, noise_seed: int = 1, stiffness=None, impadm=None, ideal=None, model_scale=(MODEL_INERTIA_SCALE, MODEL_GRAVITY_SCALE), **overrides) -> PandaRun:
    """One run of `scenario` (an arm scenario: its controller, timing, sensor, command and
    stiffness k_e) on the 7-DOF arm in MuJoCo. `stiffness`, if given, is a function t -> k_e(t)
    applied to the surface at every sample (a time-varying surface); otherwise the scenario's
    constant `environment.stiffness`. `model_scale` = (inertia, gravity) scales of the model the
    controller is handed (`model_state`). `overrides` go to `controller` (e.g. `kp`)."""
    import mujoco

    if impadm is None:
        import impadm
    resolved = impadm.resolve(scenario)
    spec = resolved[run]
    ctl = controller(scenario, run, impadm=impadm, **overrides)
    if ideal is None:
        ideal = impadm.simulate(scenario, run=run)
    T = float(spec["timing"]["sample_period"])
    N = int(round(float(spec["duration"]) / T))
    dt = T / physics_substeps
    ke = spec["environment"]["stiffness"]
    ke0 = float(stiffness(0.0)) if stiffness is not None else float(ke)
    model = panda.panda_model(ke0, timestep=dt)
    data = mujoco.MjData(model)
    g = _geometry()
    data.qpos[:] = g["q0"]
    mujoco.mj_forward(model, data)
    reader = panda.StateReader(model)
    probe = panda.SurfaceProbe(model)
    tendon = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, "wall")
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tool")
    n, t1 = g["frame"][:, 0], g["frame"][:, 1]
    pc, rc = g["contact"], g["contact_rotation"]
    delay, sigma = float(spec["sensor"]["delay"]), float(spec["sensor"]["noise"])
    line = DelayLine(delay, 3, int(np.ceil(delay / dt)) + 4)
    line.push(0.0, probe.force(data))
    rng = np.random.default_rng(noise_seed)
    bound = float(spec["divergence_bound"])
    xs = np.full(N + 1, np.nan)
    ts = np.full(N + 1, np.nan)
    rot = np.full(N + 1, np.nan)
    fs = np.zeros(N + 1)
    duty = np.zeros(N + 1)
    phase = np.zeros(N + 1, np.int8)
    qs = np.full((N + 1, 7), np.nan)
    tau_at = np.full((N + 1, 7), np.nan)
    tau_before = np.full((N + 1, 7), np.nan)
    status = "finished"
    last = np.zeros(7)
    for k in range(N + 1):
        tk = k * T
        if stiffness is not None:
            model.tendon_stiffness[tendon] = float(stiffness(tk))
        state = model_state(reader(data), *model_scale)
        p = state["position"]
        x = float(n @ (p - pc))
        if not (np.isfinite(x) and abs(x) <= bound and np.all(np.isfinite(data.qvel))):
            status = "diverged"
            break
        xs[k] = x
        ts[k] = float(t1 @ (p - pc))
        rot[k] = float(np.linalg.norm(_rotation_vector(state["rotation"] @ rc.T)))
        qs[k] = state["q"]
        if k == N:
            break
        measured = np.concatenate([line.read(tk) + sigma * rng.standard_normal(3), np.zeros(3)])
        fs[k] = float(n @ measured[:3])
        try:
            cmd = ctl.update(tk, state, measured)
        except Exception as e:  # a singular inverse kinematics
            status = f"failed: {e}"
            break
        duty[k] = ctl.duty
        phase[k] = 1 if ctl.phase == "admittance" else 0
        held = cmd.effort if cmd.kind == "effort" else None
        # The servo's compensation c + g of this sample, held; q, q̇ per physics step.
        live = {"q": state["q"], "dq": state["dq"], "coriolis": state["coriolis"], "gravity": state["gravity"]}
        tau_before[k] = last
        for s in range(physics_substeps):
            t = tk + s * dt
            if held is None:
                live["q"], live["dq"] = data.qpos, data.qvel
                tau = ctl.drive(cmd, t, tk, live)
            else:
                tau = held
            if s == 0:
                tau_at[k] = tau
            data.ctrl[:] = tau
            mujoco.mj_step(model, data)
            line.push(t + dt, probe.force(data))
        last = np.asarray(tau, float)
    xr = np.asarray(ideal.reference, dtype=float)
    cost = None
    if status == "finished":
        e2 = (xs - xr) ** 2
        cost = float(0.5 * T * (e2.sum() - 0.5 * (e2[0] + e2[-1])))
    return PandaRun(
        name=spec.get("name", str(run)),
        cost=cost,
        status=status,
        t=np.arange(N + 1) * T,
        position=xs,
        reference=xr,
        force=fs,
        duty=duty,
        phase=phase,
        torque=tau_at,
        torque_before=tau_before,
        q=qs,
        tangential=ts,
        orientation=rot,
    )


def _rotation_vector(r: np.ndarray) -> np.ndarray:
    c = max(-1.0, min(1.0, 0.5 * (np.trace(r) - 1.0)))
    angle = math.acos(c)
    w = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    if angle < 1e-9:
        return 0.5 * w
    return w * (angle / (2.0 * math.sin(angle)))


def switch_jumps(r: PandaRun) -> dict:
    """The drive's torque jump at the switches against its sample-to-sample change elsewhere:
    `|τ(t_k) − τ(t_k⁻)|` (max over joints) at impedance → admittance switches, at admittance →
    impedance switches, and within impedance phases (N m, medians and maxima)."""
    ok = np.isfinite(r.torque).all(axis=1) & np.isfinite(r.torque_before).all(axis=1)
    ph = r.phase
    idx = np.arange(1, len(ph) - 1)
    jump = np.abs(r.torque - r.torque_before).max(axis=1)
    to_adm = [k for k in idx if ok[k] and ph[k - 1] == 0 and ph[k] == 1]
    to_imp = [k for k in idx if ok[k] and ph[k - 1] == 1 and ph[k] == 0]
    within = [k for k in idx if ok[k] and ph[k - 1] == 0 and ph[k] == 0]

    def stats(ks):
        v = jump[ks] if ks else np.array([np.nan])
        return {"count": len(ks), "median": float(np.median(v)), "max": float(np.max(v))}

    return {"to_admittance": stats(to_adm), "to_impedance": stats(to_imp), "within_impedance": stats(within)}


def scenario(ke, controller: dict, *, step: float = 0.05, duration: float = 1.0, seed: int = 1) -> dict:
    """An arm scenario (controller, timing, sensor, command) for the 7-DOF runs: a step of
    `step` m along n̂ (the 2-link experiments' 0.5 m is half the Panda's reach), the surface at
    `ke` (a number or a stiffness profile table)."""
    return {
        "plant": "arm",
        "duration": duration,
        "seed": seed,
        "environment": {"stiffness": ke},
        "command": {"kind": "step", "amplitude": step},
        "controller": controller,
    }


def profile(table):
    """k_e(t) of a scenario's `environment.stiffness` (a number or a profile table, docs/SCENARIO.md:
    constant, piecewise, exponential, ramp, exponentials), as the function the surface is set from
    at every sample."""
    if not isinstance(table, dict):
        k = float(table)
        return lambda t: k
    kind = table["kind"]
    if kind == "constant":
        k = float(table["value"])
        return lambda t: k
    if kind == "piecewise":
        times, values = [float(x) for x in table["times"]], [float(x) for x in table["values"]]

        def piecewise(t):
            i = max((i for i, s in enumerate(times) if s <= t), default=0)
            return values[i]

        return piecewise
    if kind == "exponential":
        k0, k1 = float(table["from"]), float(table["to"])
        start, tau = float(table.get("start", 0.0)), float(table["tau"])
        return lambda t: k0 if t < start else k1 + (k0 - k1) * math.exp(-(t - start) / tau)
    if kind == "ramp":
        k0, k1 = float(table["from"]), float(table["to"])
        start, end = float(table.get("start", 0.0)), float(table["end"])
        return lambda t: k0 if t <= start else (k1 if t >= end else k0 + (k1 - k0) * (t - start) / (end - start))
    if kind == "exponentials":
        k, times, values, tau = float(table["initial"]), list(map(float, table["times"])), list(map(float, table["values"])), float(table["tau"])
        levels = []
        for i in range(min(len(times), len(values))):
            levels.append(k)
            if i + 1 < len(times):
                k = values[i] + (k - values[i]) * math.exp(-(times[i + 1] - times[i]) / tau)

        def relax(t):
            if not levels or t < times[0]:
                return float(table["initial"])
            i = max(i for i in range(len(levels)) if times[i] <= t)
            return values[i] + (levels[i] - values[i]) * math.exp(-(t - times[i]) / tau)

        return relax
    raise ValueError(f"environment.stiffness.kind = {kind!r}: not a stiffness profile the 7-DOF runs know")


__all__ = ["PandaRun", "controller", "geometry", "profile", "run", "scenario", "switch_jumps", "models"]
