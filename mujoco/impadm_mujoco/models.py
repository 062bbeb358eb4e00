"""MJCF models of impadm's two plants, written from docs/MODEL.md §4-§5 (not from impadm's code).

Both are built from a resolved run (`impadm.resolve(scenario)[i]`, or any dict with the same
`mass` / `arm` / `environment` tables), so a scenario's parameters reach MuJoCo unchanged:

* **mass**: one body of mass `m` on a slide joint along x, viscous friction as the joint's
  `damping`, Coulomb friction as its `frictionloss` (MuJoCo's dry-friction constraint, not the
  sign function impadm integrates), driven by a motor (gear 1) that the co-simulation sets at
  every physics step.
* **arm**: the 2-link arm in the vertical x-y plane (gravity along −y), hinge joints along z.
  Each link carries its uniform rod (mass `m_i`, length `l_i`) and the point mass at its far
  end (`M1` at the elbow, `M2` at the end effector) as one inertial; the motor inertias are the
  joints' `armature`; joint friction as `damping` and `frictionloss`.
* **friction** below the Coulomb level is MuJoCo's soft dry-friction constraint, with its time
  constant set to `FRICTION_TIMECONST_STEPS` physics steps: a slow creep instead of impadm's
  exact sign-function law (which sticks only where the velocity is exactly zero).
* **the wall**: a spatial tendon from the end effector to an anchor `ANCHOR_DISTANCE` metres
  away along the wall normal, with stiffness `k_e` and its rest length at the initial contact:
  MuJoCo's own passive spring, bilateral like the thesis's wall (it pulls when stretched and
  pushes when compressed). Its force is along the tendon, i.e. along the normal to within
  `tangential displacement / ANCHOR_DISTANCE` rad; no tangential stiffness, no friction.
"""

from __future__ import annotations

import math

import numpy as np

ANCHOR_DISTANCE = 1000.0  # m: the wall tendon's anchor, far along the normal
# MuJoCo's dry friction is a soft constraint: below its level the joint creeps at a speed
# proportional to the constraint's time constant (default 20 ms: 2.6 mm/s at 2.5 N against 3 N).
# Ten physics steps (0.5 ms at 50 µs) cut the creep to 66 µm/s (tests/test_models.py).
FRICTION_TIMECONST_STEPS = 10
INTEGRATOR = "RK4"  # MuJoCo's RK4: 0.1-0.9 % from impadm's J at 20 physics steps a sample without noise (semi-implicit Euler: 3-22 %)


def _num(x: float) -> str:
    return repr(float(x))


def _friction(viscous: float, coulomb: float, timestep: float) -> str:
    """A joint's viscous and dry friction attributes (MODEL §4 / eq 3.19)."""
    return (
        f'damping="{_num(viscous)}" frictionloss="{_num(coulomb)}" '
        f'solreffriction="{_num(FRICTION_TIMECONST_STEPS * timestep)} 1"'
    )


def _wall_tendon(ke: float) -> str:
    """The wall: a tendon spring from the tool to the far anchor, at rest at the contact."""
    return f"""  <tendon>
    <spatial name="wall" stiffness="{_num(ke)}" springlength="{_num(ANCHOR_DISTANCE)}">
      <site site="tool"/>
      <site site="anchor"/>
    </spatial>
  </tendon>
"""


def mass_xml(run: dict, timestep: float, integrator: str = INTEGRATOR) -> str:
    """The 1-DOF plant of MODEL §4 against a wall at x = 0 (pushing into it is +x)."""
    m = run["mass"]
    ke = _stiffness(run)
    return f"""<mujoco model="impadm_mass">
  <compiler angle="radian"/>
  <option timestep="{_num(timestep)}" gravity="0 0 0" integrator="{integrator}"/>
  <worldbody>
    <site name="anchor" pos="{_num(ANCHOR_DISTANCE)} 0 0"/>
    <body name="mass" pos="0 0 0">
      <joint name="x" type="slide" axis="1 0 0" {_friction(m['viscous'], m['coulomb'], timestep)}/>
      <inertial pos="0 0 0" mass="{_num(m['mass'])}" diaginertia="1e-3 1e-3 1e-3"/>
      <site name="tool" pos="0 0 0"/>
    </body>
  </worldbody>
{_wall_tendon(ke)}  <actuator>
    <motor name="drive" joint="x" gear="1"/>
  </actuator>
</mujoco>
"""


def _link_inertial(rod_mass: float, point_mass: float, length: float) -> tuple[float, float, float]:
    """(mass, centre of mass along the link, inertia about that centre, about z)."""
    mass = rod_mass + point_mass
    com = (rod_mass * length / 2 + point_mass * length) / mass
    izz = rod_mass * length**2 / 12 + rod_mass * (length / 2 - com) ** 2 + point_mass * (length - com) ** 2
    return mass, com, izz


def arm_geometry(run: dict) -> dict:
    """q(0), the contact point p_c and the normal n̂ of MODEL §5 for a resolved arm run."""
    a = run["arm"]
    q0 = np.radians([a["initial_angle_1_deg"], a["initial_angle_2_deg"]])
    l1, l2 = a["link_length_1"], a["link_length_2"]
    pc = np.array(
        [l1 * math.cos(q0[0]) + l2 * math.cos(q0.sum()), l1 * math.sin(q0[0]) + l2 * math.sin(q0.sum())]
    )
    alpha = math.radians(run["environment"].get("angle_deg", 45.0))
    normal = np.array([math.cos(alpha), -math.sin(alpha)])
    return {"q0": q0, "contact_point": pc, "normal": normal}


def arm_xml(run: dict, timestep: float, integrator: str = INTEGRATOR) -> str:
    """The 2-link arm of MODEL §5 against the inclined wall through its initial contact point."""
    a = run["arm"]
    g = arm_geometry(run)
    ke = _stiffness(run)
    l1, l2 = a["link_length_1"], a["link_length_2"]
    m1, c1, i1 = _link_inertial(a["link_mass_1"], a["point_mass_1"], l1)
    m2, c2, i2 = _link_inertial(a["link_mass_2"], a["point_mass_2"], l2)
    anchor = g["contact_point"] + ANCHOR_DISTANCE * g["normal"]
    joint = _friction(a["viscous"], a["coulomb"], timestep)
    return f"""<mujoco model="impadm_arm">
  <compiler angle="radian"/>
  <option timestep="{_num(timestep)}" gravity="0 {_num(-a['gravity'])} 0" integrator="{integrator}"/>
  <worldbody>
    <site name="anchor" pos="{_num(anchor[0])} {_num(anchor[1])} 0"/>
    <body name="link1" pos="0 0 0">
      <joint name="q1" type="hinge" axis="0 0 1" armature="{_num(a['motor_inertia_1'])}" {joint}/>
      <inertial pos="{_num(c1)} 0 0" mass="{_num(m1)}" diaginertia="1e-6 {_num(i1 + 1e-6)} {_num(i1)}"/>
      <body name="link2" pos="{_num(l1)} 0 0">
        <joint name="q2" type="hinge" axis="0 0 1" armature="{_num(a['motor_inertia_2'])}" {joint}/>
        <inertial pos="{_num(c2)} 0 0" mass="{_num(m2)}" diaginertia="1e-6 {_num(i2 + 1e-6)} {_num(i2)}"/>
        <site name="tool" pos="{_num(l2)} 0 0"/>
      </body>
    </body>
  </worldbody>
{_wall_tendon(ke)}  <actuator>
    <motor name="drive1" joint="q1" gear="1"/>
    <motor name="drive2" joint="q2" gear="1"/>
  </actuator>
</mujoco>
"""


def _stiffness(run: dict) -> float:
    ke = run["environment"]["stiffness"]
    if not isinstance(ke, (int, float)):
        raise ValueError(
            f"environment.stiffness = {ke!r}: the MuJoCo co-simulation takes a constant stiffness "
            "(a profile would have to be re-implemented on the Python side)"
        )
    return float(ke)


class WallProbe:
    """Reads the wall's true force on the tool (N, base frame x-y) from the tendon's state."""

    def __init__(self, model):
        import mujoco

        self.tendon = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, "wall")
        self.tool = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tool")
        self.anchor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "anchor")
        self.stiffness = model.tendon_stiffness[self.tendon]
        self.rest = model.tendon_lengthspring[self.tendon, 0]

    def force(self, data) -> np.ndarray:
        # Tension k (L − L0) pulls the tool towards the anchor; negative (compressed) pushes.
        tension = self.stiffness * (data.ten_length[self.tendon] - self.rest)
        d = data.site_xpos[self.anchor] - data.site_xpos[self.tool]
        return (tension / math.sqrt(d @ d)) * d[:2]


def wall_force(model, data) -> np.ndarray:
    """The wall's true force on the tool (N, base frame, x-y), from the tendon's state."""
    return WallProbe(model).force(data)
