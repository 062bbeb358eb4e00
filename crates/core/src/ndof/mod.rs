//! Any manipulator: the hybrid impedance/admittance controller in task space for an arm of `N`
//! joints, fed at every sample with the model the robot itself provides (MODEL §18).
//!
//! A real arm's interface hands its controller, each sample, the joint state, the end
//! effector's pose and Jacobian, the joint-space mass matrix and the Coriolis and gravity
//! torques (libfranka's `Model`, or a URDF-based library under ros2_control), and a measured
//! wrench. [`RobotState`] is that list; impadm owns no rigid-body library, so these are
//! *inputs*, whatever computes them (MuJoCo, Pinocchio, the vendor's model, or impadm's own
//! planar arm through [`PlanarArmModel`]).
//!
//! * [`TaskFrame`] — the task frame: three orthonormal axes (the first is the interaction
//!   direction, a surface normal), the contact point `p_c` and the contact orientation `R_c`.
//!   Task coordinates are `y = (Wᵀ(p − p_c), Wᵀ φ)`, `φ` the rotation vector of `R R_cᵀ`.
//! * [`NdofConfig`] — per task axis a desired impedance or *free*; the drive's joint servo;
//!   the null-space posture task; the inverse kinematics' damping and rate limit.
//! * [`NdofLaws`] — impedance by task-space inverse dynamics, admittance by the per-axis
//!   desired-trajectory model and a joint servo through damped-least-squares inverse
//!   kinematics, and the transfer between them. It implements
//!   [`SwitchedLaws`](crate::control::SwitchedLaws), so impadm's [`Hybrid`](crate::control::Hybrid),
//!   its duty policies and its other controllers run on any arm unchanged.
//!
//! Sizes are fixed at compile time (`N` joints, a 6-dimensional task): no update allocates.

mod frame;
mod laws;
mod planar;

pub use frame::{TaskFrame, rotation_vector};
pub use laws::{NdofAdmittance, NdofLaws};
pub use planar::{OnPlanarArm, PlanarArmModel, planar_config};

use crate::error::{ParamError, non_negative, positive};
use crate::plant::Interface;
use crate::target::TargetImpedance;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3, Vector6};

/// The signals between an `N`-joint arm and its task-space controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NdofIo<const N: usize>;

impl<const N: usize> Interface for NdofIo<N> {
    type Kinematics = RobotState<N>;
    /// The measured wrench on the tool at the tool point, in the base frame: force (N) then
    /// torque (N m). A wrench measured in a sensor frame is brought there by [`wrench_to_base`].
    type Force = Vector6<f64>;
    type Reference = TaskReference;
    /// Joint torques (N m).
    type Effort = SVector<f64, N>;
    type Setpoint = JointSetpoint<N>;
}

/// What the robot provides at a sample, in the base frame: joint state, tool pose, Jacobian,
/// bias acceleration and the joint-space dynamics `M(q) q̈ + c(q, q̇) + g(q) = τ + Jᵀ w`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotState<const N: usize> {
    /// `q` (rad).
    pub q: SVector<f64, N>,
    /// `q̇` (rad/s).
    pub q_dot: SVector<f64, N>,
    /// The tool point `p` (m).
    pub position: Vector3<f64>,
    /// The tool's orientation `R` (its columns are the tool axes in the base frame).
    pub rotation: Matrix3<f64>,
    /// The tool point's Jacobian `J` (6 × N): rows 0–2 the linear velocity, rows 3–5 the
    /// angular velocity, so that `(ṗ, ω) = J q̇`.
    pub jacobian: SMatrix<f64, 6, N>,
    /// The bias acceleration `J̇ q̇` (linear then angular). Zero if the robot does not provide it
    /// (then the impedance law's task acceleration is in error by `J̇ q̇`, which is small at the
    /// slow speeds of contact tasks).
    pub jdot_qdot: Vector6<f64>,
    /// The joint-space mass matrix `M(q)` (symmetric positive definite, rotor inertias
    /// included).
    pub mass: SMatrix<f64, N, N>,
    /// The Coriolis and centrifugal torque `c(q, q̇) = C(q, q̇) q̇` (N m).
    pub coriolis: SVector<f64, N>,
    /// The gravity torque `g(q)` (N m).
    pub gravity: SVector<f64, N>,
}

impl<const N: usize> RobotState<N> {
    /// Whether every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.q.iter().all(|v| v.is_finite())
            && self.q_dot.iter().all(|v| v.is_finite())
            && self.position.iter().all(|v| v.is_finite())
            && self.rotation.iter().all(|v| v.is_finite())
            && self.jacobian.iter().all(|v| v.is_finite())
            && self.jdot_qdot.iter().all(|v| v.is_finite())
            && self.mass.iter().all(|v| v.is_finite())
            && self.coriolis.iter().all(|v| v.is_finite())
            && self.gravity.iter().all(|v| v.is_finite())
    }
}

/// The commanded virtual pose `x_0` with its derivatives, in the base frame. The orientation's
/// derivatives are the angular velocity and acceleration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskReference {
    /// `p_0` (m).
    pub position: Vector3<f64>,
    /// `ṗ_0` (m/s).
    pub velocity: Vector3<f64>,
    /// `p̈_0` (m/s²).
    pub acceleration: Vector3<f64>,
    /// `R_0`.
    pub rotation: Matrix3<f64>,
    /// `ω_0` (rad/s).
    pub angular_velocity: Vector3<f64>,
    /// `ω̇_0` (rad/s²).
    pub angular_acceleration: Vector3<f64>,
}

impl TaskReference {
    /// At rest at pose `(position, rotation)`.
    pub fn at_rest(position: Vector3<f64>, rotation: Matrix3<f64>) -> Self {
        Self {
            position,
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
            rotation,
            angular_velocity: Vector3::zeros(),
            angular_acceleration: Vector3::zeros(),
        }
    }

    /// The contact pose of `frame` displaced by `(x, ẋ, ẍ)` along its first (interaction) axis:
    /// how a 1-D command along the normal becomes a task reference.
    pub fn along_normal(frame: &TaskFrame, x: f64, x_dot: f64, x_ddot: f64) -> Self {
        let n = frame.axis(0);
        Self {
            position: frame.contact() + n * x,
            velocity: n * x_dot,
            acceleration: n * x_ddot,
            ..Self::at_rest(frame.contact(), frame.contact_rotation())
        }
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        [
            &self.position,
            &self.velocity,
            &self.acceleration,
            &self.angular_velocity,
            &self.angular_acceleration,
        ]
        .iter()
        .all(|v| v.iter().all(|x| x.is_finite()))
            && self.rotation.iter().all(|x| x.is_finite())
    }
}

/// A joint set-point for the drive's servo, `q_d(t) = q_d + q̇_d (t − t_k)` over the sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointSetpoint<const N: usize> {
    /// `q_d(t_k)` (rad).
    pub q: SVector<f64, N>,
    /// `q̇_d` (rad/s).
    pub q_dot: SVector<f64, N>,
}

/// The drive's joint servo (the `N`-joint form of eq 3.16), diagonal:
/// `τ = K_p (q_d(t) − q) − K_v q̇ + c + g`, with the robot's own `c + g` as compensation. The
/// transfer inverts exactly this law, so the drive must run it (or tell the controller its
/// gains).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointServo<const N: usize> {
    /// `K_p` per joint (N m/rad).
    pub kp: SVector<f64, N>,
    /// `K_v` per joint (N m s/rad).
    pub kv: SVector<f64, N>,
}

impl<const N: usize> JointServo<N> {
    /// The servo's torque at `elapsed = t − t_k` seconds into the sample, for the measured
    /// `q, q̇` and the robot's `c + g` (`bias`).
    #[inline]
    pub fn torque(
        &self,
        setpoint: &JointSetpoint<N>,
        q: &SVector<f64, N>,
        q_dot: &SVector<f64, N>,
        bias: &SVector<f64, N>,
        elapsed: f64,
    ) -> SVector<f64, N> {
        let target = setpoint.q + setpoint.q_dot * elapsed;
        self.kp.component_mul(&(target - q)) - self.kv.component_mul(q_dot) + bias
    }

    fn validate(&self) -> Result<(), ParamError> {
        for j in 0..N {
            positive(&format!("servo.kp[{j}]"), self.kp[j])?;
            positive(&format!("servo.kv[{j}]"), self.kv[j])?;
        }
        Ok(())
    }
}

/// The null-space posture task: the joint acceleration `q̈_0 = K_n (q_rest − q) − D_n q̇`,
/// projected on the null space of the controlled task axes (the same `K_n, D_n` drive the
/// admittance phase's posture model). Bounds the self-motion of a redundant arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Posture<const N: usize> {
    /// `q_rest` (rad).
    pub rest: SVector<f64, N>,
    /// `K_n` (1/s²).
    pub stiffness: f64,
    /// `D_n` (1/s).
    pub damping: f64,
}

/// Every parameter of the task-space controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NdofConfig<const N: usize> {
    /// The task frame; its first axis is the interaction direction (the features, the cost and
    /// the thesis's one-dimensional reference are along it).
    pub frame: TaskFrame,
    /// Per task axis (linear along the frame's three axes, then angular about them) the desired
    /// impedance, or `None`: a free axis, left to the posture task and to the environment.
    pub axes: [Option<TargetImpedance>; 6],
    /// The drive's joint servo.
    pub servo: JointServo<N>,
    /// The null-space posture task.
    pub posture: Posture<N>,
    /// `λ` of the damped-least-squares inverse `J⁺ = Jᵀ (J Jᵀ + λ² I)⁻¹` in the admittance
    /// phase (m for linear axes, rad for angular ones): it bounds the joint step near a
    /// singularity at the price of a task error of relative size `λ²/σ²` (σ a singular value of
    /// `J`).
    pub ik_damping: f64,
    /// The largest joint rate the admittance phase's set-point may ask for (rad/s, every
    /// joint); `f64::INFINITY` for none.
    pub joint_rate_limit: f64,
    /// `μ` added to the task-space inverse inertia `J M⁻¹ Jᵀ` before it is inverted by the
    /// impedance law (1/kg): `0` is exact computed torque, `μ > 0` bounds the torque near a
    /// singularity.
    pub inertia_damping: f64,
    /// The two base-frame axes `a, b` the duty policy's features are taken along:
    /// `(a·(p − p_c), a·ṗ, a·F̃, b·(p − p_c), b·ṗ, b·F̃)`, the planar arm's `(x, ẋ, F̃_x, y, ẏ,
    /// F̃_y)` when `a, b` are its plane's axes.
    pub feature_axes: [Vector3<f64>; 2],
    /// The sample period `T` (s).
    pub sample_period: f64,
}

const AXIS_FIELDS: [&str; 6] = [
    "axes[0]", "axes[1]", "axes[2]", "axes[3]", "axes[4]", "axes[5]",
];

impl<const N: usize> NdofConfig<N> {
    /// Checks every parameter; the field names are those of [`NdofConfig`].
    pub fn validate(&self) -> Result<(), ParamError> {
        if N == 0 {
            return Err(ParamError::new("joints", 0.0, "must be at least 1"));
        }
        self.frame.validate()?;
        match &self.axes[0] {
            None => {
                return Err(ParamError::new(
                    "axes[0]",
                    f64::NAN,
                    "the interaction axis (the frame's first) must have a desired impedance",
                ));
            }
            Some(t) => t.validate().map_err(|e| e.within("axes[0]"))?,
        }
        for (k, t) in self.axes.iter().enumerate().skip(1) {
            if let Some(t) = t {
                t.validate().map_err(|e| e.within(AXIS_FIELDS[k]))?;
            }
        }
        self.servo.validate()?;
        for j in 0..N {
            if !self.posture.rest[j].is_finite() {
                return Err(ParamError::new(
                    "posture.rest",
                    self.posture.rest[j],
                    format!("joint {j}: must be finite"),
                ));
            }
        }
        positive("posture.stiffness", self.posture.stiffness)?;
        non_negative("posture.damping", self.posture.damping)?;
        non_negative("ik_damping", self.ik_damping)?;
        if self.joint_rate_limit.is_nan() || self.joint_rate_limit <= 0.0 {
            return Err(ParamError::new(
                "joint_rate_limit",
                self.joint_rate_limit,
                "must be > 0 (inf for none)",
            ));
        }
        non_negative("inertia_damping", self.inertia_damping)?;
        for (k, a) in self.feature_axes.iter().enumerate() {
            let norm = a.norm();
            if !norm.is_finite() || (norm - 1.0).abs() > 1e-6 {
                return Err(ParamError::new(
                    ["feature_axes[0]", "feature_axes[1]"][k],
                    norm,
                    "must be a unit vector (its norm is shown)",
                ));
            }
        }
        positive("sample_period", self.sample_period)?;
        Ok(())
    }
}

/// A wrench `(f_s, m_s)` measured in a sensor frame with orientation `rotation` (base ← sensor)
/// at sensor origin `origin`, moved to the tool point `tool` and expressed in the base frame:
/// `f = R f_s`, `m = R m_s + (origin − tool) × f`.
pub fn wrench_to_base(
    wrench: &Vector6<f64>,
    rotation: &Matrix3<f64>,
    origin: &Vector3<f64>,
    tool: &Vector3<f64>,
) -> Vector6<f64> {
    let f = rotation * wrench.fixed_rows::<3>(0);
    let m = rotation * wrench.fixed_rows::<3>(3) + (origin - tool).cross(&f);
    Vector6::new(f[0], f[1], f[2], m[0], m[1], m[2])
}
