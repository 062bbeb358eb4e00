//! The arm's control laws and their state transfer, with the model parameters.

use super::{
    ArmDynamics, ArmIo, ArmParams, ArmReference, ArmServo, ArmSetpoint, ArmTarget, Linkage, Trig,
    Wall,
};
use crate::control::{ControlError, SwitchedLaws};
use crate::integrate::Zoh2;
use crate::plant::IoInput;
use nalgebra::Vector2;

/// The admittance model's state, the desired Cartesian trajectory `(p_d, ṗ_d)` in the base frame.
///
/// The model `M_d(p̈_d − p̈_0) + D_d(ṗ_d − ṗ_0) + K_d(p_d − p_0) = F̃` is stepped per environment
/// axis with the measured force held and the command entering as an input affine over the sample
/// (exact for piecewise-linear commands); `p_d` and `ṗ_d` stay continuous when the command steps
/// or bends (no Dirac impulses, MODEL §6).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ArmAdmittance {
    /// `p_d` (m).
    pub p: Vector2<f64>,
    /// `ṗ_d` (m/s).
    pub p_dot: Vector2<f64>,
}

/// Impedance law, Cartesian admittance model and transfer of the arm controller, with the
/// model parameters `M̂, m̂, Ĵ` (and the model's link lengths for the kinematics).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmLaws {
    model: ArmParams,
    dynamics: ArmDynamics,
    links: Linkage,
    target: ArmTarget,
    servo: ArmServo,
    wall: Wall,
    sample_period: f64,
    /// `1/M_d` along `n̂` and `t̂`.
    inv_inertia: (f64, f64),
    zoh_normal: Zoh2,
    zoh_tangent: Zoh2,
}

impl ArmLaws {
    /// The laws for model `model`, desired impedance `target` (in the frame of `wall`), the
    /// drive's servo `servo` (the transfer inverts it) and sample period `sample_period` (the
    /// admittance model is discretised for it).
    pub fn new(
        model: ArmParams,
        target: ArmTarget,
        servo: ArmServo,
        wall: Wall,
        sample_period: f64,
    ) -> Self {
        let zoh = |t: &crate::target::TargetImpedance| {
            Zoh2::new(t.inertia, t.damping, t.stiffness, sample_period)
        };
        Self {
            model,
            dynamics: ArmDynamics::new(&model),
            links: model.linkage(),
            target,
            servo,
            wall,
            sample_period,
            inv_inertia: (1.0 / target.normal.inertia, 1.0 / target.tangential.inertia),
            zoh_normal: zoh(&target.normal),
            zoh_tangent: zoh(&target.tangential),
        }
    }

    /// The model parameters.
    pub fn model(&self) -> &ArmParams {
        &self.model
    }

    /// The model dynamics `M̂, Ĉ, Ĝ`.
    pub fn dynamics(&self) -> &ArmDynamics {
        &self.dynamics
    }

    /// The model's link lengths.
    pub fn linkage(&self) -> &Linkage {
        &self.links
    }

    /// The desired impedance.
    pub fn target(&self) -> &ArmTarget {
        &self.target
    }

    /// The servo gains.
    pub fn servo(&self) -> &ArmServo {
        &self.servo
    }

    /// The wall's frame and contact point.
    pub fn wall(&self) -> &Wall {
        &self.wall
    }

    /// Impedance law (eq 3.12, computed torque with the model):
    /// `ẍ* = p̈_0 + M_d⁻¹(−D_d(ṗ − ṗ_0) − K_d(p − p_0) + F̃)`, `q̈* = J⁻¹(ẍ* − J̇ q̇)`,
    /// `τ = M̂ q̈* + Ĉ q̇ + Ĝ − Jᵀ F̃`, with `M_d, D_d, K_d = R diag(·) Rᵀ`.
    ///
    /// At a singular configuration (`det J = 0`) the torque is not finite; the simulator then
    /// reports the run as diverged.
    #[inline(always)]
    pub fn impedance_torque(
        &self,
        q: &Vector2<f64>,
        q_dot: &Vector2<f64>,
        force: &Vector2<f64>,
        r: &ArmReference,
    ) -> Vector2<f64> {
        let tr = Trig::new(q);
        let e = self.links.position_at(&tr) - r.pos;
        let e_dot = self.links.velocity_at(&tr, q_dot) - r.vel;
        // The desired impedance acts per environment axis.
        let w = &self.wall;
        let (en, et) = w.to_env(&e);
        let (vn, vt) = w.to_env(&e_dot);
        let (fnorm, ftan) = w.to_env(force);
        let (n, t) = (&self.target.normal, &self.target.tangential);
        let an = (fnorm - n.damping * vn - n.stiffness * en) * self.inv_inertia.0;
        let at = (ftan - t.damping * vt - t.stiffness * et) * self.inv_inertia.1;
        let xdd = r.acc + w.from_env(an, at);
        let qdd = self
            .links
            .solve_at(&tr, &(xdd - self.links.jdot_qdot_at(&tr, q_dot)));
        self.dynamics.inertia_times_at(&tr, &qdd)
            + self.dynamics.coriolis_torque_at(&tr, q_dot)
            + self.dynamics.gravity_at(&tr)
            - self.links.transpose_times_at(&tr, force)
    }

    /// The Cartesian desired trajectory `(p_d, ṗ_d)` of an admittance state.
    #[inline(always)]
    fn desired(&self, s: &ArmAdmittance, _r: &ArmReference) -> (Vector2<f64>, Vector2<f64>) {
        (s.p, s.p_dot)
    }
}

/// State transfer impedance → admittance in joint space (MODEL §9, the arm's analogue of
/// eq 2.12–2.13): the set-point with which the servo (eq 3.16) produces the impedance torque
/// `tau` at this instant and, to first order, its rate `tau_rate`:
/// `q̈ = M̂⁻¹(τ_i + Jᵀ F̃ − Ĉ q̇ − Ĝ)`, `q_d = q + k_p⁻¹(τ_i − Ĉ q̇ − Ĝ + k_v q̇)`,
/// `q̇_d = q̇ + k_p⁻¹(τ̇_i + k_v q̈)`.
///
/// `model` and `links` are the controller's model, `force` the measured Cartesian force.
#[allow(clippy::too_many_arguments)] // one argument per symbol of the transfer
#[inline]
pub fn joint_transfer(
    model: &ArmDynamics,
    links: &Linkage,
    servo: &ArmServo,
    q: &Vector2<f64>,
    q_dot: &Vector2<f64>,
    force: &Vector2<f64>,
    tau: &Vector2<f64>,
    tau_rate: &Vector2<f64>,
) -> ArmSetpoint {
    let tr = Trig::new(q);
    let bias = model.coriolis_torque_at(&tr, q_dot) + model.gravity_at(&tr);
    let qdd = model.solve_at(&tr, &(tau + links.transpose_times_at(&tr, force) - bias));
    ArmSetpoint {
        q: q + (tau - bias + servo.kv.component_mul(q_dot)).component_div(&servo.kp),
        q_dot: q_dot + (tau_rate + servo.kv.component_mul(&qdd)).component_div(&servo.kp),
    }
}

impl SwitchedLaws<ArmIo> for ArmLaws {
    type Admittance = ArmAdmittance;
    type Features = [f64; 6];

    fn sample_period(&self) -> f64 {
        self.sample_period
    }

    #[inline(always)]
    fn impedance(&self, i: &IoInput<ArmIo>) -> Vector2<f64> {
        self.impedance_torque(&i.kin.q, &i.kin.q_dot, &i.force, &i.reference)
    }

    /// `p_d = p(q)`, `ṗ_d = J(q) q̇`.
    #[inline(always)]
    fn admittance_from_plant(&self, i: &IoInput<ArmIo>) -> ArmAdmittance {
        let tr = Trig::new(&i.kin.q);
        ArmAdmittance {
            p: self.links.position_at(&tr),
            p_dot: self.links.velocity_at(&tr, &i.kin.q_dot),
        }
    }

    /// [`joint_transfer`], then `p_d = p(q_d)`, `ṗ_d = J(q_d) q̇_d`.
    #[inline(always)]
    fn transfer(
        &self,
        i: &IoInput<ArmIo>,
        effort: Vector2<f64>,
        effort_rate: Vector2<f64>,
    ) -> ArmAdmittance {
        let sp = joint_transfer(
            &self.dynamics,
            &self.links,
            &self.servo,
            &i.kin.q,
            &i.kin.q_dot,
            &i.force,
            &effort,
            &effort_rate,
        );
        let tr = Trig::new(&sp.q);
        ArmAdmittance {
            p: self.links.position_at(&tr),
            p_dot: self.links.velocity_at(&tr, &sp.q_dot),
        }
    }

    /// `q_d = IK(p_d)` on the elbow branch, within a half turn of the measured `q`;
    /// `q̇_d = J(q_d)⁻¹ ṗ_d`.
    #[inline(always)]
    fn setpoint(&self, s: &ArmAdmittance, i: &IoInput<ArmIo>) -> Result<ArmSetpoint, ControlError> {
        let (pd, vd) = self.desired(s, &i.reference);
        // The inverse kinematics refuses targets where |det J(q_d)| is below the bound.
        let q = self.links.inverse_near(&pd, &i.kin.q)?;
        let q_dot = self.links.solve_at(&Trig::new(&q), &vd);
        Ok(ArmSetpoint { q, q_dot })
    }

    /// One exact step of the model per environment axis (force held, command affine), in
    /// coordinates relative to the contact point.
    #[inline(always)]
    fn advance(&self, s: &mut ArmAdmittance, i: &IoInput<ArmIo>) {
        let w = &self.wall;
        let r = &i.reference;
        let (pn, pt) = w.to_env(&(s.p - w.contact()));
        let (vn, vt) = w.to_env(&s.p_dot);
        let (fn_, ft) = w.to_env(&i.force);
        let (cn, ct) = w.to_env(&(r.pos - w.contact()));
        let (cvn, cvt) = w.to_env(&r.vel);
        let (can, cat) = w.to_env(&r.acc);
        // u(t) = F̃ + M_d p̈_0 + D_d ṗ_0 + K_d p_0 per axis, affine over the sample.
        let input = |g: &crate::target::TargetImpedance, f: f64, c: f64, cv: f64, ca: f64| {
            (
                f + g.inertia * ca + g.damping * cv + g.stiffness * c,
                g.damping * ca + g.stiffness * cv,
            )
        };
        let (un0, un1) = input(&self.target.normal, fn_, cn, cvn, can);
        let (ut0, ut1) = input(&self.target.tangential, ft, ct, cvt, cat);
        let (pn, vn) = self.zoh_normal.step_ramp(pn, vn, un0, un1);
        let (pt, vt) = self.zoh_tangent.step_ramp(pt, vt, ut0, ut1);
        *s = ArmAdmittance {
            p: w.contact() + w.from_env(pn, pt),
            p_dot: w.from_env(vn, vt),
        };
    }

    /// `(x, ẋ, F̃_x, y, ẏ, F̃_y)` in the base frame, positions relative to `p_c` (MODEL §12).
    #[inline(always)]
    fn features(&self, i: &IoInput<ArmIo>) -> [f64; 6] {
        let tr = Trig::new(&i.kin.q);
        let p = self.links.position_at(&tr) - self.wall.contact();
        let v = self.links.velocity_at(&tr, &i.kin.q_dot);
        [p[0], v[0], i.force[0], p[1], v[1], i.force[1]]
    }
}
