//! The two laws in task space and the transfer between them, for `N` joints (MODEL §18.2–§18.4).

use super::{JointSetpoint, NdofConfig, NdofIo, RobotState, TaskReference};
use crate::control::{ControlError, SwitchedLaws};
use crate::error::{FaultReason, ParamError};
use crate::integrate::Zoh2;
use crate::plant::IoInput;
use nalgebra::{Cholesky, Matrix6, SMatrix, SVector, Vector3, Vector6};

/// The admittance phase's state: the desired task trajectory `(y_d, ẏ_d)` in task coordinates
/// and the posture model's joint trajectory `(q_n, q̇_n)`, whose null-space part the set-point
/// follows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NdofAdmittance<const N: usize> {
    /// `y_d` (task coordinates; free axes unused).
    pub y: Vector6<f64>,
    /// `ẏ_d`.
    pub y_dot: Vector6<f64>,
    /// `q_n` (rad).
    pub q_null: SVector<f64, N>,
    /// `q̇_n` (rad/s).
    pub q_null_dot: SVector<f64, N>,
}

/// Impedance law, admittance model, inverse kinematics and transfer of the task-space
/// controller for an `N`-joint arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NdofLaws<const N: usize> {
    cfg: NdofConfig<N>,
    /// 1 on the controlled task axes, 0 on the free ones.
    mask: Vector6<f64>,
    /// `diag(1 − mask)`: keeps the task matrices invertible with the free rows zeroed.
    free: Matrix6<f64>,
    /// The admittance model per controlled axis, discretised for `T`.
    zoh: [Option<Zoh2>; 6],
    /// The posture model `q̈_n + D_n q̇_n + K_n (q_n − q_rest) = 0`, per joint.
    posture_zoh: Zoh2,
}

#[inline(always)]
fn six(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a[0], a[1], a[2], b[0], b[1], b[2])
}

impl<const N: usize> NdofLaws<N> {
    /// The laws of `cfg`, after [`NdofConfig::validate`].
    pub fn new(cfg: NdofConfig<N>) -> Result<Self, ParamError> {
        cfg.validate()?;
        let mut mask = Vector6::zeros();
        let mut zoh = [None; 6];
        for (k, t) in cfg.axes.iter().enumerate() {
            if let Some(t) = t {
                mask[k] = 1.0;
                zoh[k] = Some(Zoh2::new(
                    t.inertia,
                    t.damping,
                    t.stiffness,
                    cfg.sample_period,
                ));
            }
        }
        let p = &cfg.posture;
        Ok(Self {
            mask,
            free: Matrix6::from_diagonal(&mask.map(|m| 1.0 - m)),
            zoh,
            posture_zoh: Zoh2::new(1.0, p.damping, p.stiffness, cfg.sample_period),
            cfg,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &NdofConfig<N> {
        &self.cfg
    }

    /// `J_t = diag(Wᵀ, Wᵀ) J` with the free axes' rows zeroed.
    #[inline]
    fn task_jacobian(&self, s: &RobotState<N>) -> SMatrix<f64, 6, N> {
        let mut jt = self.cfg.frame.jacobian_to_task(&s.jacobian);
        for k in 0..6 {
            if self.mask[k] == 0.0 {
                jt.row_mut(k).fill(0.0);
            }
        }
        jt
    }

    /// `(y, ẏ)` of the measured state.
    #[inline]
    fn task_state(&self, s: &RobotState<N>) -> (Vector6<f64>, Vector6<f64>) {
        let f = &self.cfg.frame;
        (
            f.coordinates(&s.position, &s.rotation),
            f.to_task(&(s.jacobian * s.q_dot)),
        )
    }

    /// `(y_0, ẏ_0, ÿ_0)` of the reference.
    #[inline]
    fn task_reference(&self, r: &TaskReference) -> (Vector6<f64>, Vector6<f64>, Vector6<f64>) {
        let f = &self.cfg.frame;
        (
            f.coordinates(&r.position, &r.rotation),
            f.to_task(&six(&r.velocity, &r.angular_velocity)),
            f.to_task(&six(&r.acceleration, &r.angular_acceleration)),
        )
    }

    /// The impedance law (the arm's eq 3.12 in task space): per controlled axis
    /// `ÿ* = ÿ_0 + M_d⁻¹ (w̃ − D_d (ẏ − ẏ_0) − K_d (y − y_0))`; with `Λ = (J_t M⁻¹ J_tᵀ + μ)⁻¹`
    /// and the posture acceleration `q̈_0 = K_n (q_rest − q) − D_n q̇`,
    /// `τ = J_tᵀ Λ (ÿ* − J̇_t q̇ − J_t q̈_0) + M q̈_0 + c + g − Jᵀ w̃`
    /// (the joint acceleration `J_t⁺ (ÿ* − J̇_t q̇) + (I − J_t⁺ J_t) q̈_0` with the dynamically
    /// consistent inverse `J_t⁺ = M⁻¹ J_tᵀ Λ`, through the robot's dynamics). The measured
    /// wrench `w̃` enters the desired impedance on the controlled axes and is compensated on
    /// every axis (`− Jᵀ w̃`, the arm's `− Jᵀ F̃`), so a force on a free axis does not disturb
    /// the controlled ones. Not finite where `M` or `J_t M⁻¹ J_tᵀ + μ` is not positive definite
    /// (a singular configuration with `μ = 0`).
    pub fn impedance_torque(
        &self,
        s: &RobotState<N>,
        wrench: &Vector6<f64>,
        r: &TaskReference,
    ) -> SVector<f64, N> {
        let (y, y_dot) = self.task_state(s);
        let (y0, v0, a0) = self.task_reference(r);
        let w = self.cfg.frame.to_task(wrench);
        let mut acc = Vector6::zeros();
        for (k, t) in self.cfg.axes.iter().enumerate() {
            if let Some(t) = t {
                acc[k] = a0[k]
                    + (w[k] - t.damping * (y_dot[k] - v0[k]) - t.stiffness * (y[k] - y0[k]))
                        / t.inertia;
            }
        }
        let jt = self.task_jacobian(s);
        let bias = self
            .cfg
            .frame
            .to_task(&s.jdot_qdot)
            .component_mul(&self.mask);
        let p = &self.cfg.posture;
        let qdd0 = (p.rest - s.q) * p.stiffness - s.q_dot * p.damping;
        let Some(mass) = Cholesky::new(s.mass) else {
            return SVector::repeat(f64::NAN);
        };
        let minv_jt = mass.solve(&jt.transpose());
        let inv_lambda = jt * minv_jt
            + self.free
            + Matrix6::from_diagonal(&(self.mask * self.cfg.inertia_damping));
        let Some(inv_lambda) = Cholesky::new(inv_lambda) else {
            return SVector::repeat(f64::NAN);
        };
        let task_force = inv_lambda.solve(&(acc - bias - jt * qdd0));
        jt.tr_mul(&task_force) - s.jacobian.tr_mul(wrench) + s.mass * qdd0 + s.coriolis + s.gravity
    }

    /// The damped-least-squares inverse kinematics of one sample: with
    /// `J⁺ = J_tᵀ (J_t J_tᵀ + λ²)⁻¹` and the projector `P = I − J⁺ J_t`,
    /// `q_d = q + J⁺ (y_d − y) + P (q_n − q)`, `q̇_d = J⁺ ẏ_d + P q̇_n`, each joint rate then
    /// clamped to the rate limit. One Gauss–Newton step from the measured `q` with the robot's
    /// Jacobian: the controller needs no kinematic model of its own.
    pub fn inverse_kinematics(
        &self,
        state: &NdofAdmittance<N>,
        s: &RobotState<N>,
    ) -> Result<JointSetpoint<N>, ControlError> {
        let jt = self.task_jacobian(s);
        let y = self.cfg.frame.coordinates(&s.position, &s.rotation);
        let lambda2 = self.cfg.ik_damping * self.cfg.ik_damping;
        let gram = jt * jt.transpose() + self.free + Matrix6::from_diagonal(&(self.mask * lambda2));
        let error = ControlError {
            reason: FaultReason::Singular,
            position: [s.position[0], s.position[1]],
        };
        let Some(gram) = Cholesky::new(gram) else {
            return Err(error);
        };
        let pinv = |v: &Vector6<f64>| jt.tr_mul(&gram.solve(&v.component_mul(&self.mask)));
        let project = |v: &SVector<f64, N>| v - pinv(&(jt * v));
        let q = s.q + pinv(&(state.y - y)) + project(&(state.q_null - s.q));
        let limit = self.cfg.joint_rate_limit;
        let q_dot =
            (pinv(&state.y_dot) + project(&state.q_null_dot)).map(|v| v.clamp(-limit, limit));
        if !(q.iter().chain(q_dot.iter()).all(|v| v.is_finite())) {
            return Err(error);
        }
        Ok(JointSetpoint { q, q_dot })
    }
}

impl<const N: usize> SwitchedLaws<NdofIo<N>> for NdofLaws<N> {
    type Admittance = NdofAdmittance<N>;
    type Features = [f64; 6];

    fn sample_period(&self) -> f64 {
        self.cfg.sample_period
    }

    #[inline]
    fn impedance(&self, i: &IoInput<NdofIo<N>>) -> SVector<f64, N> {
        self.impedance_torque(&i.kin, &i.force, &i.reference)
    }

    /// `y_d = y`, `ẏ_d = ẏ`, `q_n = q`, `q̇_n = q̇`.
    fn admittance_from_plant(&self, i: &IoInput<NdofIo<N>>) -> NdofAdmittance<N> {
        let (y, y_dot) = self.task_state(&i.kin);
        NdofAdmittance {
            y,
            y_dot,
            q_null: i.kin.q,
            q_null_dot: i.kin.q_dot,
        }
    }

    /// The joint set-point with which the servo produces `τ` now, and to first order its rate
    /// (the arm's transfer, MODEL §9): `q̈ = M⁻¹ (τ + Jᵀ w̃ − c − g)`,
    /// `q_d = q + K_p⁻¹ (τ − c − g + K_v q̇)`, `q̇_d = q̇ + K_p⁻¹ (τ̇ + K_v q̈)`; then
    /// `y_d = y + J_t (q_d − q)`, `ẏ_d = J_t q̇_d` and `(q_n, q̇_n) = (q_d, q̇_d)`, with which
    /// the inverse kinematics returns `(q_d, q̇_d)` exactly at this sample (MODEL §18.4).
    fn transfer(
        &self,
        i: &IoInput<NdofIo<N>>,
        effort: SVector<f64, N>,
        effort_rate: SVector<f64, N>,
    ) -> NdofAdmittance<N> {
        let s = &i.kin;
        let servo = &self.cfg.servo;
        let bias = s.coriolis + s.gravity;
        let qdd = match Cholesky::new(s.mass) {
            Some(m) => m.solve(&(effort + s.jacobian.tr_mul(&i.force) - bias)),
            None => SVector::repeat(f64::NAN),
        };
        let q_d = s.q + (effort - bias + servo.kv.component_mul(&s.q_dot)).component_div(&servo.kp);
        let q_d_dot =
            s.q_dot + (effort_rate + servo.kv.component_mul(&qdd)).component_div(&servo.kp);
        let jt = self.task_jacobian(s);
        let y = self.cfg.frame.coordinates(&s.position, &s.rotation);
        NdofAdmittance {
            y: y + jt * (q_d - s.q),
            y_dot: jt * q_d_dot,
            q_null: q_d,
            q_null_dot: q_d_dot,
        }
    }

    fn setpoint(
        &self,
        state: &NdofAdmittance<N>,
        i: &IoInput<NdofIo<N>>,
    ) -> Result<JointSetpoint<N>, ControlError> {
        self.inverse_kinematics(state, &i.kin)
    }

    /// One exact step per controlled axis of `M_d (ÿ_d − ÿ_0) + D_d (ẏ_d − ẏ_0) + K_d (y_d − y_0)
    /// = w̃` (wrench held, command affine over the sample), and of the posture model per joint.
    fn advance(&self, state: &mut NdofAdmittance<N>, i: &IoInput<NdofIo<N>>) {
        let (y0, v0, a0) = self.task_reference(&i.reference);
        let w = self.cfg.frame.to_task(&i.force);
        for (k, z) in self.zoh.iter().enumerate() {
            if let (Some(z), Some(t)) = (z, &self.cfg.axes[k]) {
                let u0 = w[k] + t.inertia * a0[k] + t.damping * v0[k] + t.stiffness * y0[k];
                let u1 = t.damping * a0[k] + t.stiffness * v0[k];
                (state.y[k], state.y_dot[k]) = z.step_ramp(state.y[k], state.y_dot[k], u0, u1);
            }
        }
        let p = &self.cfg.posture;
        for j in 0..N {
            (state.q_null[j], state.q_null_dot[j]) = self.posture_zoh.step_ramp(
                state.q_null[j],
                state.q_null_dot[j],
                p.stiffness * p.rest[j],
                0.0,
            );
        }
    }

    /// `(a·(p − p_c), a·ṗ, a·F̃, b·(p − p_c), b·ṗ, b·F̃)` along the feature axes.
    fn features(&self, i: &IoInput<NdofIo<N>>) -> [f64; 6] {
        let s = &i.kin;
        let p = s.position - self.cfg.frame.contact();
        let v = s.jacobian.fixed_rows::<3>(0) * s.q_dot;
        let f = i.force.fixed_rows::<3>(0).into_owned();
        let [a, b] = &self.cfg.feature_axes;
        [
            a.dot(&p),
            a.dot(&v),
            a.dot(&f),
            b.dot(&p),
            b.dot(&v),
            b.dot(&f),
        ]
    }
}

impl<const N: usize> crate::safety::GuardSignals for NdofIo<N> {
    type Coord = SVector<f64, N>;
    #[inline]
    fn kinematics_finite(k: &RobotState<N>) -> bool {
        k.is_finite()
    }
    #[inline]
    fn reference_finite(r: &TaskReference) -> bool {
        r.is_finite()
    }
    #[inline]
    fn split(s: &JointSetpoint<N>) -> (SVector<f64, N>, SVector<f64, N>) {
        (s.q, s.q_dot)
    }
    #[inline]
    fn join(q: SVector<f64, N>, q_dot: SVector<f64, N>) -> JointSetpoint<N> {
        JointSetpoint { q, q_dot }
    }
}

/// The desired impedance per task axis; a retarget keeps which axes are free.
impl<const N: usize> crate::safety::Retarget for NdofLaws<N> {
    type Target = [Option<crate::target::TargetImpedance>; 6];
    fn target(&self) -> Self::Target {
        self.cfg.axes
    }
    /// Rebuilds the per-axis models for `target` (no allocation). An axis `target` gives no
    /// impedance for stays as it was.
    fn set_target(&mut self, target: Self::Target) {
        for (k, t) in target.iter().enumerate() {
            if let (Some(t), Some(_)) = (t, self.cfg.axes[k]) {
                self.cfg.axes[k] = Some(*t);
                self.zoh[k] = Some(Zoh2::new(
                    t.inertia,
                    t.damping,
                    t.stiffness,
                    self.cfg.sample_period,
                ));
            }
        }
    }
    fn blend(a: &Self::Target, b: &Self::Target, s: f64) -> Self::Target {
        let mut out = *a;
        for k in 0..6 {
            if let (Some(x), Some(y)) = (a[k], b[k]) {
                out[k] = Some(crate::target::TargetImpedance {
                    inertia: x.inertia + s * (y.inertia - x.inertia),
                    damping: x.damping + s * (y.damping - x.damping),
                    stiffness: x.stiffness + s * (y.stiffness - x.stiffness),
                });
            }
        }
        out
    }
    fn check(target: &Self::Target) -> Result<(), ParamError> {
        for (k, t) in target.iter().enumerate() {
            if let Some(t) = t {
                t.validate()
                    .map_err(|e| e.within(&format!("target.axes[{k}]")))?;
            }
        }
        Ok(())
    }
}
