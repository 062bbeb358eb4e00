//! The 2-DOF planar arm of thesis ch. 3 (MODEL §5): two revolute joints, two links, an inclined
//! frictionless wall.
//!
//! * [`ArmDynamics`] — `M(q) q̈ + C(q, q̇) q̇ + G(q) = τ + τ_ext + τ_f` (eq 3.1–3.4, 3.18).
//! * [`Linkage`] — forward kinematics, the Jacobian (eq 3.7), `J̇ q̇`, inverse kinematics on the
//!   elbow branch `q2 < 0` (eq 3.13–3.15).
//! * [`ArmPlant`] — the arm, its drive (servo eq 3.16 in the admittance phase), joint friction
//!   (eq 3.19) and the wall (eq 3.20). State `(q1, q2, q̇1, q̇2)`.
//! * [`ArmLaws`] — computed-torque impedance (eq 3.12), the Cartesian admittance model with
//!   inverse kinematics, and the impedance → admittance transfer, with the model parameters.
//! * [`ArmSetup`] — every parameter of an arm run in one value, with the thesis's defaults.
//!
//! Joint angles are measured counter-clockwise from the base `x` axis (`q1`) and from link 1
//! (`q2`), so that `p = (l1 c1 + l2 c12, l1 s1 + l2 s12)`; gravity acts along `−y`.
//!
//! ```
//! use impadm::arm::{ArmSetup, ControllerKind};
//! let setup = ArmSetup::nominal(3200.0); // thesis §3.3 parameters, k_e = 3200 N/m
//! let imp = setup.run(ControllerKind::Impedance).unwrap();
//! let adm = setup.run(ControllerKind::Admittance).unwrap();
//! assert!(imp.cost.unwrap() < adm.cost.unwrap()); // impedance is better in stiff contact
//! ```

mod dynamics;
mod kinematics;
mod laws;
mod plant;
mod setup;

pub use crate::control::ControllerKind;
pub use dynamics::{ArmDynamics, Trig};
pub use kinematics::{Linkage, SINGULAR_DET};
pub use laws::{ArmAdmittance, ArmLaws, joint_transfer};
pub use plant::ArmPlant;
pub use setup::ArmSetup;

use crate::error::{ParamError, non_negative, positive};
use crate::plant::Interface;
use crate::target::TargetImpedance;
use nalgebra::Vector2;

/// Inertial and geometric parameters of the arm (true or model).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmParams {
    /// `M_1`, point mass at the elbow, the end of link 1 (kg).
    pub point_mass_1: f64,
    /// `M_2`, point mass at the end effector, the end of link 2 (kg).
    pub point_mass_2: f64,
    /// `m_1`, mass of link 1, a uniform rod (kg).
    pub link_mass_1: f64,
    /// `m_2`, mass of link 2, a uniform rod (kg).
    pub link_mass_2: f64,
    /// `l_1`, length of link 1 (m).
    pub link_length_1: f64,
    /// `l_2`, length of link 2 (m).
    pub link_length_2: f64,
    /// `J_1`, rotor inertia of motor 1, turning with `q̇1` (kg m²).
    pub motor_inertia_1: f64,
    /// `J_2`, rotor inertia of motor 2, turning with `q̇2` (kg m²).
    pub motor_inertia_2: f64,
    /// `g`, gravitational acceleration along `−y` (m/s²).
    pub gravity: f64,
}

impl ArmParams {
    /// The thesis's arm (§3.3): `M1 = M2 = 1 kg`, `m1 = m2 = 0.8 kg`, `l1 = 0.7 m`, `l2 = 0.5 m`,
    /// `J1 = J2 = 0.001 kg m²`, `g = 9.81 m/s²`.
    pub const NOMINAL: ArmParams = ArmParams {
        point_mass_1: 1.0,
        point_mass_2: 1.0,
        link_mass_1: 0.8,
        link_mass_2: 0.8,
        link_length_1: 0.7,
        link_length_2: 0.5,
        motor_inertia_1: 0.001,
        motor_inertia_2: 0.001,
        gravity: 9.81,
    };

    /// The same arm with the point masses scaled by `point_masses`, the link masses by
    /// `link_masses` and the motor inertias by `motor_inertias` (lengths and `g` unchanged): a
    /// controller's model of the arm.
    #[must_use]
    pub fn scaled(&self, point_masses: f64, link_masses: f64, motor_inertias: f64) -> Self {
        Self {
            point_mass_1: self.point_mass_1 * point_masses,
            point_mass_2: self.point_mass_2 * point_masses,
            link_mass_1: self.link_mass_1 * link_masses,
            link_mass_2: self.link_mass_2 * link_masses,
            motor_inertia_1: self.motor_inertia_1 * motor_inertias,
            motor_inertia_2: self.motor_inertia_2 * motor_inertias,
            ..*self
        }
    }

    /// The thesis's model of the nominal arm: `M̂ = 0.8 M`, `m̂ = 0.9 m`, `Ĵ = 0.8 J`.
    pub fn nominal_model() -> Self {
        Self::NOMINAL.scaled(0.8, 0.9, 0.8)
    }

    /// The link lengths.
    pub fn linkage(&self) -> Linkage {
        Linkage::new(self.link_length_1, self.link_length_2)
    }

    /// Checks masses `>= 0`, lengths `> 0`, motor inertias `> 0` (which makes `M(q)` positive
    /// definite for every `q`), `g >= 0`.
    pub fn validate(&self) -> Result<(), ParamError> {
        non_negative("point_mass_1", self.point_mass_1)?;
        non_negative("point_mass_2", self.point_mass_2)?;
        non_negative("link_mass_1", self.link_mass_1)?;
        non_negative("link_mass_2", self.link_mass_2)?;
        positive("link_length_1", self.link_length_1)?;
        positive("link_length_2", self.link_length_2)?;
        positive("motor_inertia_1", self.motor_inertia_1)?;
        positive("motor_inertia_2", self.motor_inertia_2)?;
        non_negative("gravity", self.gravity)?;
        Ok(())
    }
}

/// Joint friction (eq 3.19), the same at both joints: `τ_f,i = −c_v q̇_i − τ_c sign(q̇_i)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointFriction {
    /// `c_v`, viscous coefficient (N m s/rad).
    pub viscous: f64,
    /// `τ_c`, Coulomb torque (N m).
    pub coulomb: f64,
}

impl JointFriction {
    /// The thesis's friction: `c_v = 4 N m s/rad`, `τ_c = 1 N m`.
    pub const NOMINAL: JointFriction = JointFriction {
        viscous: 4.0,
        coulomb: 1.0,
    };
    /// No friction.
    pub const NONE: JointFriction = JointFriction {
        viscous: 0.0,
        coulomb: 0.0,
    };

    /// Checks `c_v >= 0`, `τ_c >= 0`.
    pub fn validate(&self) -> Result<(), ParamError> {
        non_negative("viscous", self.viscous)?;
        non_negative("coulomb", self.coulomb)?;
        Ok(())
    }
}

/// Gains of the drive's joint PD loop (eq 3.16), diagonal: `τ_i = k_p,i (q_d,i − q_i) − k_v,i q̇_i
/// + (Ĉ q̇ + Ĝ)_i`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmServo {
    /// `k_p` per joint (N m/rad).
    pub kp: Vector2<f64>,
    /// `k_v` per joint (N m s/rad).
    pub kv: Vector2<f64>,
}

impl ArmServo {
    /// The thesis's servo: `k_p = 1e6 N m/rad`, `k_v = 500 N m s/rad` at both joints.
    pub fn nominal() -> Self {
        Self {
            kp: Vector2::new(1e6, 1e6),
            kv: Vector2::new(500.0, 500.0),
        }
    }

    /// Checks that every gain is finite and `> 0`.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("kp_1", self.kp[0])?;
        positive("kp_2", self.kp[1])?;
        positive("kv_1", self.kv[0])?;
        positive("kv_2", self.kv[1])?;
        Ok(())
    }
}

/// The desired impedance in the environment frame (eq 3.5), diagonal: one [`TargetImpedance`]
/// along the wall normal `n̂`, one along the tangent `t̂`. The reference and the cost use the
/// normal one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmTarget {
    /// `M_d, D_d, K_d` along `n̂`.
    pub normal: TargetImpedance,
    /// `M_d, D_d, K_d` along `t̂`.
    pub tangential: TargetImpedance,
}

impl ArmTarget {
    /// The same impedance along both axes.
    pub fn isotropic(t: TargetImpedance) -> Self {
        Self {
            normal: t,
            tangential: t,
        }
    }

    /// The thesis's 2-DOF target: `M_d = 1 kg`, `K_d = 100 N/m`, `D_d = 2·0.7·sqrt(K_d M_d)`
    /// along both axes.
    pub fn nominal() -> Self {
        Self::isotropic(TargetImpedance::with_damping_ratio(1.0, 100.0, 0.7))
    }

    /// Checks both impedances.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.normal.validate().map_err(|e| e.within("normal"))?;
        self.tangential
            .validate()
            .map_err(|e| e.within("tangential"))?;
        Ok(())
    }
}

/// The wall's geometry: normal `n̂ = (cos α, −sin α)`, tangent `t̂ = (sin α, cos α)`, through the
/// contact point `p_c` (MODEL §5). `R = [n̂ t̂]` maps the environment frame to the base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wall {
    angle: f64,
    contact: Vector2<f64>,
    normal: Vector2<f64>,
    tangent: Vector2<f64>,
}

impl Wall {
    /// The wall at inclination `angle` (α, rad) through `contact` (m, base frame).
    pub fn new(angle: f64, contact: Vector2<f64>) -> Self {
        let (s, c) = angle.sin_cos();
        Self {
            angle,
            contact,
            normal: Vector2::new(c, -s),
            tangent: Vector2::new(s, c),
        }
    }

    /// α (rad).
    pub fn angle(&self) -> f64 {
        self.angle
    }

    /// `p_c` (m).
    #[inline(always)]
    pub fn contact(&self) -> Vector2<f64> {
        self.contact
    }

    /// `n̂`; a positive displacement along it pushes into the wall.
    #[inline(always)]
    pub fn normal(&self) -> Vector2<f64> {
        self.normal
    }

    /// `t̂`.
    #[inline(always)]
    pub fn tangent(&self) -> Vector2<f64> {
        self.tangent
    }

    /// A base-frame vector in environment coordinates `(n̂·v, t̂·v)`.
    #[inline(always)]
    pub fn to_env(&self, v: &Vector2<f64>) -> (f64, f64) {
        (self.normal.dot(v), self.tangent.dot(v))
    }

    /// Environment coordinates back to the base frame: `n̂ a + t̂ b`.
    #[inline(always)]
    pub fn from_env(&self, a: f64, b: f64) -> Vector2<f64> {
        self.normal * a + self.tangent * b
    }
}

/// Measured joint kinematics.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ArmKinematics {
    /// `q` (rad).
    pub q: Vector2<f64>,
    /// `q̇` (rad/s).
    pub q_dot: Vector2<f64>,
}

/// The Cartesian command in the base frame: absolute position `p_0` and its derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ArmReference {
    /// `p_0` (m).
    pub pos: Vector2<f64>,
    /// `ṗ_0` (m/s).
    pub vel: Vector2<f64>,
    /// `p̈_0` (m/s²).
    pub acc: Vector2<f64>,
}

/// A joint set-point, `q_d(t) = q + q̇ (t − t_k)` over the sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ArmSetpoint {
    /// `q_d(t_k)` (rad).
    pub q: Vector2<f64>,
    /// `q̇_d(t_k)` (rad/s).
    pub q_dot: Vector2<f64>,
}

/// The features an arm duty policy sees, as error messages name them.
pub const POLICY_INPUTS: &str = "x, ẋ, F_x, y, ẏ, F_y";

/// The arm's interface: joint kinematics, a Cartesian contact force, a Cartesian command, joint
/// torques, joint set-points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ArmIo;

impl Interface for ArmIo {
    type Kinematics = ArmKinematics;
    type Force = Vector2<f64>;
    type Reference = ArmReference;
    type Effort = Vector2<f64>;
    type Setpoint = ArmSetpoint;
}
