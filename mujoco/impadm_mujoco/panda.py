"""A Franka-Panda-like 7-DOF arm in MuJoCo against a compliant inclined surface (issue 19), and
the state a real robot (libfranka) hands its controller, read from MuJoCo.

Written from published parameters, not from any robot description file:

* **kinematics** (published, Franka Emika's robot documentation): the modified (Craig) DH table
  `DH` below: d1 = 0.333, d3 = 0.316, a4 = 0.0825, a5 = −0.0825, d5 = 0.384, a7 = 0.088 m, the
  flange d = 0.107 m along link 7's z. Body i's frame is DH frame i: in its parent it sits at
  `RotX(α_{i−1}) (a_{i−1}, 0, d_i)`, rotated by `RotX(α_{i−1})`, and its hinge is its own z axis,
  so θ_i = q_i with no offset (the Panda's q = 0 is the arm straight up, the flange at
  (0.088, 0, 0.926) m pointing down). Joint ranges (published, Franka's datasheet) are
  `Q_MIN` / `Q_MAX`, enforced as MuJoCo joint limits (soft constraints, active only near them).
  `DQ_MAX` and `TAU_MAX` (published datasheet values) are recorded here but not enforced: the
  motors are unlimited, so a controller's saturation is its own business.
* **link inertias** (published): masses, centres of mass and inertia tensors of links 1-7 from
  Gaz, Cognetti, Oliva, Robuffo Giordano, De Luca, "Dynamic Identification of the Franka Emika
  Panda Robot With Retrieval of Feasible Parameters Using Penalty-Based Optimization", IEEE RA-L
  4(4), 2019, the feasible parameters of its supplementary material (tables VIII-IX, as the
  authors' own repository marcocognetti/FrankaEmikaPandaDynModel transcribes them, which is where
  the numbers here were checked). Each centre of mass is in its link's DH frame; each inertia is
  about the centre of mass, axes parallel to the link frame. Link 1's tabulated centre of mass has
  z = 0 and inertias Ixx ≈ Iyy ≈ 0.70 kg m²: link 1 turns about the fixed vertical axis, so only
  its inertia about that axis reaches the dynamics and the rest is not identifiable; they are kept
  as tabulated (MuJoCo accepts them: they satisfy the triangle inequality). We have not checked
  whether the identified link 7 includes anything mounted on the flange.
* **rotor inertias** (approximation, a guess of magnitude): we know of no published values; the
  joints' `armature` is `ARMATURE` = 0.1 kg m² on the four large drives and 0.05 kg m² on the
  three small ones, the order of a 1e-5 kg m² rotor behind a 100:1 gear (1e-5 × 100²).
  `mass_matrix` includes them (they are part of a geared arm's M(q)); whether libfranka's
  `mass()` includes the real arm's we have not checked.
* **joint friction** (Coulomb level derived from the published model, viscous approximated): Gaz
  et al. fit a sigmoid `φ1/(1 + e^{−φ2 (q̇ + φ3)}) − φ1/(1 + e^{−φ2 φ3})` per joint (φ1 published,
  `FRICTION_PHI1`); its levels for large |q̇| are φ1 (1 − s) and −φ1 s, s = 1/(1 + e^{−φ2 φ3}) =
  0.39-0.56 by joint: an asymmetric dry friction. MuJoCo's `frictionloss` (a soft dry-friction
  constraint, with the time constant of models.py) is symmetric, so `COULOMB` is the mean of the
  two magnitudes, φ1/2 = 0.15-0.64 N m (each level within 0.074 N m of it, joint 3's the
  farthest); the asymmetry and the sigmoid's smooth zero crossing are dropped. The sigmoid's slope at q̇ = 0 (0.7-2 N m s/rad) is
  that smoothed step, not viscous friction, and the paper fits no viscous term; the viscous
  friction (`damping`) is a moderate approximation, `VISCOUS` = 0.5 N m s/rad on the large
  drives and 0.2 on the small ones. `friction=False` removes both.
* **the tool** (invented): a rigid rod of `tool_length` (default 0.1 m) along the flange's z
  axis, `TOOL_MASS` = 0.1 kg (an aluminium rod of 2 cm diameter weighs 0.085 kg), a uniform rod's
  inertia; the site `tool` at its tip has the flange's orientation (its z axis is the tool axis).
  No gripper.
* **gravity**: 9.81 m/s² along −z (libfranka's default). The base is at the world origin, so the
  base frame is the world frame.
* **motors**: one per joint, gear 1, no control range: `data.ctrl` is the joint torque the caller
  sets at every physics step.
* **the surface**: a plane through the contact point `p_c` (default (0.5, 0, 0.5) m: half a metre
  in front of the base and half a metre up, where the tool Jacobian at the initial contact is as
  well conditioned as at the ready pose: σ_max/σ_min of the 6×7 J (metres and radians) is 8.3
  there against 8.2 at the ready pose, and 9.4, 12, 17 at heights 0.45, 0.40, 0.35 m; every
  joint is at least 0.58 rad (joint 4) from its limits; see `nominal_configuration`) whose
  outward normal (out of the surface, towards the robot) is `n = (−cos α, 0, sin α)`, α = 45° by default: the 2-link arm's wall of MODEL §5, with its plane's
  vertical y mapped to z, and its normal n̂ (which points *into* that wall) reversed. The tangents
  are `t1 = (sin α, 0, cos α)` (in the x-z plane, up the slope) and `t2 = n × t1 = (0, 1, 0)`.
  Like models.py's wall it is a spatial tendon from the tool tip to an anchor `ANCHOR_DISTANCE`
  (1000 m) behind the surface along −n, stiffness k_e, rest length at the contact: bilateral (it
  pushes the tip out when it penetrates and pulls it back when it leaves), along the normal to
  within (tangential displacement)/1000 m rad, no tangential stiffness, no friction. Its
  stiffness is `model.tendon_stiffness[tendon]`, read at every step, so an experiment may change
  it at run time (time-varying stiffness). A thin box shows the surface (contype and conaffinity
  0: the tendon is the only contact model; every geom here is visual and massless).

The state a controller gets each sample is `robot_state`: what libfranka's `RobotState` and
`Model` give (q, q̇, the end-effector pose, the zero Jacobian, M, C q̇, G), plus J̇ q̇ and the true
contact wrench, all in the base frame, with

    M(q) q̈ + C(q, q̇) q̇ + G(q) = τ + Jᵀ(q) w + τ_f,

w the surface's force (and zero torque) on the tool at its tip, τ_f the joint friction. A real
robot has no true wrench: libfranka's nearest value is its estimate `O_F_ext_hat_K`, whose sign
convention (force on the robot or by it) and reference point must be checked against libfranka's
documentation before one stands in for the other; we have not checked it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import models

# Modified (Craig) DH of Franka Emika's documentation: (a_{i−1}, d_i, α_{i−1}) per joint, θ_i = q_i.
DH = (
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -math.pi / 2),
    (0.0, 0.316, math.pi / 2),
    (0.0825, 0.0, math.pi / 2),
    (-0.0825, 0.384, -math.pi / 2),
    (0.0, 0.0, math.pi / 2),
    (0.088, 0.0, math.pi / 2),
)
FLANGE_D = 0.107  # m: the flange along link 7's z (a = 0, α = 0, θ = 0)

# Franka's datasheet (rad, rad/s, N m).
Q_MIN = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
Q_MAX = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
DQ_MAX = np.array([2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100])
TAU_MAX = np.array([87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])
Q_READY = np.array([0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4])

# Gaz et al. 2019, feasible parameters: mass (kg), centre of mass in the link frame (m), inertia
# about the centre of mass (kg m²) as (Ixx, Ixy, Ixz, Iyy, Iyz, Izz).
LINK_MASS = (4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 0.735522)
LINK_COM = (
    (3.875e-03, 2.081e-03, 0.0),
    (-3.141e-03, -2.872e-02, 3.495e-03),
    (2.7518e-02, 3.9252e-02, -6.6502e-02),
    (-5.317e-02, 1.04419e-01, 2.7454e-02),
    (-1.1953e-02, 4.1065e-02, -3.8437e-02),
    (6.0149e-02, -1.4117e-02, -1.0517e-02),
    (1.0517e-02, -4.252e-03, 6.1597e-02),
)
LINK_INERTIA = (
    (7.0337e-01, -1.3900e-04, 6.7720e-03, 7.0661e-01, 1.9169e-02, 9.1170e-03),
    (7.9620e-03, -3.9250e-03, 1.0254e-02, 2.8110e-02, 7.0400e-04, 2.5995e-02),
    (3.7242e-02, -4.7610e-03, -1.1396e-02, 3.6155e-02, -1.2805e-02, 1.0830e-02),
    (2.5853e-02, 7.7960e-03, -1.3320e-03, 1.9552e-02, 8.6410e-03, 2.8323e-02),
    (3.5549e-02, -2.1170e-03, -4.0370e-03, 2.9474e-02, 2.2900e-04, 8.6270e-03),
    (1.9640e-03, 1.0900e-04, -1.1580e-03, 4.3540e-03, 3.4100e-04, 5.4330e-03),
    (1.2516e-02, -4.2800e-04, -1.1960e-03, 1.0027e-02, -7.4100e-04, 4.8150e-03),
)
# Gaz et al.'s friction sigmoid amplitude φ1 (N m); the Coulomb level is φ1/2.
FRICTION_PHI1 = (0.54615, 0.87224, 0.64068, 1.2794, 0.83904, 0.30301, 0.56489)
COULOMB = tuple(p / 2 for p in FRICTION_PHI1)
VISCOUS = (0.5, 0.5, 0.5, 0.5, 0.2, 0.2, 0.2)  # N m s/rad: approximation (see the docstring)
ARMATURE = (0.1, 0.1, 0.1, 0.1, 0.05, 0.05, 0.05)  # kg m²: approximation (see the docstring)

GRAVITY = 9.81
TOOL_LENGTH = 0.1  # m
TOOL_MASS = 0.1  # kg
TOOL_RADIUS = 0.01  # m (its inertia and its picture)
JOINTS = tuple(f"joint{i}" for i in range(1, 8))


@dataclass(frozen=True)
class Surface:
    """The inclined surface: a plane through `point` (m, base frame) whose outward normal is
    (−cos α, 0, sin α), α = `angle_deg` (0: a vertical wall facing the robot, 90: a table)."""

    point: tuple = (0.5, 0.0, 0.5)
    angle_deg: float = 45.0

    def frame(self) -> np.ndarray:
        """The task frame: columns n (outward normal), t1 (in the x-z plane), t2 = n × t1."""
        a = math.radians(self.angle_deg)
        n = np.array([-math.cos(a), 0.0, math.sin(a)])
        t1 = np.array([math.sin(a), 0.0, math.cos(a)])
        return np.column_stack([n, t1, np.cross(n, t1)])


SURFACE = Surface()


def _vec(v) -> str:
    return " ".join(models._num(x) for x in v)


def _quat_x(alpha: float) -> str:
    return _vec([math.cos(alpha / 2), math.sin(alpha / 2), 0.0, 0.0])


def _joint_attrs(i: int, friction, timestep: float) -> str:
    if friction is True:
        viscous, coulomb = VISCOUS[i], COULOMB[i]
    elif friction is False or friction is None:
        viscous, coulomb = 0.0, 0.0
    else:
        viscous, coulomb = float(friction[0][i]), float(friction[1][i])
    return (
        f'name="{JOINTS[i]}" type="hinge" axis="0 0 1" range="{models._num(Q_MIN[i])} {models._num(Q_MAX[i])}" '
        f'limited="true" armature="{models._num(ARMATURE[i])}" {models._friction(viscous, coulomb, timestep)}'
    )


def panda_xml(
    ke: float,
    *,
    timestep: float,
    surface: Surface = SURFACE,
    tool_length: float = TOOL_LENGTH,
    friction=True,
    tool_mass: float = TOOL_MASS,
    integrator: str = models.INTEGRATOR,
) -> str:
    """The MJCF of the arm, its tool and the surface of stiffness `ke` (N/m).

    `friction`: True (the documented `VISCOUS` and `COULOMB`), False (none), or a pair
    (viscous[7], coulomb[7]). The surface's spring is at rest when the tool tip is at
    `surface.point`, i.e. at `nominal_configuration(surface, tool_length)['q0']`."""
    frame = surface.frame()
    n = frame[:, 0]
    pc = np.asarray(surface.point, dtype=float)
    anchor = pc - models.ANCHOR_DISTANCE * n  # behind the surface: compressing it pushes out
    vis = 'contype="0" conaffinity="0" group="1" mass="0"'
    chain = ""
    close = ""
    for i, (a, d, alpha) in enumerate(DH):
        pos = (a, -d * math.sin(alpha), d * math.cos(alpha))
        # The link's picture: a capsule from its parent's origin to its own (in the parent frame).
        parent_geom = (
            f'<geom type="capsule" fromto="0 0 0 {_vec(pos)}" size="0.04" rgba="0.9 0.9 0.9 1" {vis}/>'
            if math.hypot(*pos) > 1e-9
            else ""
        )
        com = LINK_COM[i]
        ixx, ixy, ixz, iyy, iyz, izz = LINK_INERTIA[i]
        indent = "    " + "  " * i
        chain += (
            f"{indent}{parent_geom}\n"
            f'{indent}<body name="link{i + 1}" pos="{_vec(pos)}" quat="{_quat_x(alpha)}">\n'
            f"{indent}  <joint {_joint_attrs(i, friction, timestep)}/>\n"
            f'{indent}  <inertial pos="{_vec(com)}" mass="{models._num(LINK_MASS[i])}" '
            f'fullinertia="{_vec([ixx, iyy, izz, ixy, ixz, iyz])}"/>\n'
        )
        close = f"{indent}</body>\n" + close
    # The tool: welded to link 7 at the flange, the rod along z, its tip site `tool`.
    L = float(tool_length)
    r = TOOL_RADIUS
    i_t = tool_mass * L**2 / 12 + tool_mass * r**2 / 4
    i_a = tool_mass * r**2 / 2
    indent = "    " + "  " * 7
    chain += (
        f'{indent}<geom type="capsule" fromto="0 0 0 0 0 {models._num(FLANGE_D)}" size="0.035" rgba="0.9 0.9 0.9 1" {vis}/>\n'
        f'{indent}<body name="flange" pos="0 0 {models._num(FLANGE_D)}">\n'
        f'{indent}  <site name="flange" pos="0 0 0"/>\n'
        f'{indent}  <inertial pos="0 0 {models._num(L / 2)}" mass="{models._num(tool_mass)}" '
        f'diaginertia="{_vec([i_t, i_t, i_a])}"/>\n'
        f'{indent}  <geom type="cylinder" fromto="0 0 0 0 0 {models._num(L)}" size="{models._num(r)}" rgba="0.2 0.3 0.8 1" {vis}/>\n'
        f'{indent}  <site name="tool" pos="0 0 {models._num(L)}" size="0.008"/>\n'
        f"{indent}</body>\n"
    )
    t1, t2 = frame[:, 1], frame[:, 2]
    plate = pc - 0.002 * n  # a 4 mm plate whose outer face is the surface
    motors = "".join(f'    <motor name="motor{i + 1}" joint="{j}" gear="1"/>\n' for i, j in enumerate(JOINTS))
    return f"""<mujoco model="impadm_panda">
  <compiler angle="radian"/>
  <option timestep="{models._num(timestep)}" gravity="0 0 {models._num(-GRAVITY)}" integrator="{integrator}"/>
  <worldbody>
    <light pos="0 -1.5 2.5" dir="0 0.5 -1"/>
    <geom name="floor" type="plane" size="1.5 1.5 0.01" rgba="0.6 0.6 0.6 1" {vis}/>
    <geom name="surface" type="box" pos="{_vec(plate)}" xyaxes="{_vec(t1)} {_vec(t2)}" size="0.2 0.2 0.002" rgba="0.8 0.5 0.2 0.6" {vis}/>
    <site name="contact" pos="{_vec(pc)}" size="0.006"/>
    <site name="anchor" pos="{_vec(anchor)}"/>
{chain}{close}  </worldbody>
{models._wall_tendon(ke)}  <actuator>
{motors}  </actuator>
</mujoco>
"""


def panda_model(ke: float, **kw):
    """`mujoco.MjModel` of `panda_xml(ke, **kw)`."""
    import mujoco

    return mujoco.MjModel.from_xml_string(panda_xml(ke, **kw))


def nominal_configuration(surface: Surface = SURFACE, *, tool_length: float = TOOL_LENGTH, q_start=Q_READY) -> dict:
    """The initial contact at rest: the joint configuration `q0` nearest `q_start` (Franka's ready
    pose) with the tool tip at `surface.point` and the tool axis (the tool site's z) along −n,
    pressing into the surface. The rotation about the tool axis is left to the redundancy too.

    Solved with MuJoCo's own kinematics (the harness may own kinematics; the controller must
    not): Gauss-Newton on the 5 constraints (tip position, tool-axis direction) with the step
    toward `q_start` projected on their null space, until the constraints hold to 1e-12 and the
    projected pull vanishes (a stationary point of |q − q_start|² on the constraint set).

    Returns `q0` (7), `contact_point` (3), `normal` (3, outward), `tangents` (3×2: t1 in the x-z
    plane, t2 = n × t1), `frame` (3×3, columns n, t1, t2: environment frame → base frame),
    `condition` (σ_max/σ_min of the 6×7 tool Jacobian at q0) and `iterations`."""
    import mujoco

    model = panda_model(0.0, timestep=1e-3, surface=surface, tool_length=tool_length, friction=False)
    data = mujoco.MjData(model)
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tool")
    frame = surface.frame()
    n = frame[:, 0]
    pc = np.asarray(surface.point, dtype=float)
    axis = -n
    q_start = np.asarray(q_start, dtype=float)
    q = q_start.copy()
    jp, jr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    for it in range(1, 501):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        p = data.site_xpos[site].copy()
        z = data.site_xmat[site].reshape(3, 3)[:, 2].copy()
        mujoco.mj_jacSite(model, data, jp, jr, site)
        # d z/dt = ω × z; the axis error z × a is a rotation vector whose component along z is nil,
        # so only ω's part across z matters: (I − z zᵀ) J_r.
        e = np.concatenate([pc - p, np.cross(z, axis)])
        A = np.vstack([jp, (np.eye(3) - np.outer(z, z)) @ jr])
        U, s, Vt = np.linalg.svd(A, full_matrices=False)
        keep = s > 1e-9 * s[0]
        pinv = (Vt[keep].T / s[keep]) @ U[:, keep].T
        null = np.eye(model.nv) - pinv @ A
        pull = null @ (q_start - q)
        step = pinv @ e + 0.5 * pull
        q = q + step
        if np.max(np.abs(e)) < 1e-12 and np.max(np.abs(pull)) < 1e-10:
            break
    else:
        raise RuntimeError(f"nominal_configuration: no convergence (constraint error {np.max(np.abs(e)):.3g})")
    if np.any(q <= Q_MIN) or np.any(q >= Q_MAX):
        raise ValueError(f"nominal_configuration: q0 = {q} leaves the joint ranges")
    data.qpos[:] = q
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    mujoco.mj_jacSite(model, data, jp, jr, site)
    s = np.linalg.svd(np.vstack([jp, jr]), compute_uv=False)
    return {
        "q0": q,
        "contact_point": pc.copy(),
        "normal": n.copy(),
        "tangents": frame[:, 1:].copy(),
        "frame": frame,
        "condition": float(s[0] / s[-1]),
        "iterations": it,
    }


class SurfaceProbe:
    """The surface's true force on the tool (N, base frame, 3) from the tendon's state. Unlike
    models.WallProbe it reads the stiffness at every call, so a change of
    `model.tendon_stiffness` (a time-varying stiffness) shows at once."""

    def __init__(self, model):
        import mujoco

        self.model = model
        self.tendon = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, "wall")
        self.tool = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tool")
        self.anchor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "anchor")

    def force(self, data) -> np.ndarray:
        # Tension k (L − L0) pulls the tip towards the anchor; negative (compressed) pushes it out.
        m = self.model
        tension = m.tendon_stiffness[self.tendon] * (data.ten_length[self.tendon] - m.tendon_lengthspring[self.tendon, 0])
        r = data.site_xpos[self.anchor] - data.site_xpos[self.tool]
        return (tension / math.sqrt(r @ r)) * r


class StateReader:
    """Reads `robot_state` from a model's live MjData without touching it: every quantity is
    computed on scratch copies (a forward pass at the live q, q̇, and one at q̇ = 0 for G), so
    the caller's simulation (its warm starts included) is unaffected, and the values belong to
    the data's current q, q̇ — not to the state the last `mj_step` started from (or, with RK4,
    its last stage), which is what the live data's kinematic fields hold after a step."""

    def __init__(self, model):
        import mujoco

        self.model = model
        self.site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tool")
        self.body = int(model.site_bodyid[self.site])
        self.probe = SurfaceProbe(model)
        self.moving = mujoco.MjData(model)
        self.still = mujoco.MjData(model)

    def __call__(self, data) -> dict:
        import mujoco

        m, d, g = self.model, self.moving, self.still
        nv = m.nv
        d.qpos[:] = data.qpos
        d.qvel[:] = data.qvel
        d.ctrl[:] = 0.0
        d.time = data.time
        mujoco.mj_forward(m, d)
        g.qpos[:] = data.qpos
        g.qvel[:] = 0.0
        mujoco.mj_forward(m, g)
        jp, jr = np.zeros((3, nv)), np.zeros((3, nv))
        mujoco.mj_jacSite(m, d, jp, jr, self.site)
        djp, djr = np.zeros((3, nv)), np.zeros((3, nv))
        mujoco.mj_jacDot(m, d, djp, djr, d.site_xpos[self.site], self.body)
        M = np.zeros((nv, nv))
        mujoco.mj_fullM(m, d, M)
        gravity = g.qfrc_bias.copy()
        dq = d.qvel.copy()
        return {
            "q": d.qpos.copy(),
            "dq": dq,
            "position": d.site_xpos[self.site].copy(),
            "rotation": d.site_xmat[self.site].reshape(3, 3).copy(),
            "jacobian": np.vstack([jp, jr]),
            "jdot_qdot": np.concatenate([djp @ dq, djr @ dq]),
            "mass_matrix": M,
            "coriolis": d.qfrc_bias - gravity,
            "gravity": gravity,
            "wrench": np.concatenate([self.probe.force(d), np.zeros(3)]),
        }


def robot_state(model, data) -> dict:
    """What the controller is fed each sample, all in the base (world) frame, at data's q, q̇:

    q (7), dq (7); position (3, the tool tip), rotation (3×3, the tool frame: columns its x, y, z
    axes, z the tool axis); jacobian (6×7: rows 0-2 the tip's linear velocity, rows 3-5 the
    angular velocity, [v; ω] = J q̇); jdot_qdot (6, J̇ q̇: [a; α] = J q̈ + J̇ q̇); mass_matrix (7×7,
    with the rotor inertias); coriolis (7, C(q, q̇) q̇); gravity (7, G(q)); wrench (6: the
    surface's force on the tool at the tip, then the torque about the tip, which is zero).
    M q̈ + C q̇ + G = τ + Jᵀ wrench + joint friction."""
    return StateReader(model)(data)


def wall_force(model, data) -> np.ndarray:
    """The sensor side: the surface's true force on the tool (N, base frame, 3) from the
    tendon's state in `data` (as the last `mj_forward` or `mj_step` left it)."""
    return SurfaceProbe(model).force(data)
