//! What the guards need to know of an interface and of the laws.

use crate::arm::{ArmIo, ArmLaws, ArmTarget};
use crate::control::{AdmittanceControl, AnyController, Hybrid, ImpedanceControl, SwitchedLaws};
use crate::lin::Lin;
use crate::mass::{MassIo, MassLaws, MassSetpoint};
use crate::plant::Interface;
use crate::target::TargetImpedance;
use nalgebra::Vector2;

/// An interface's signals as the guards check and limit them.
pub trait GuardSignals: Interface {
    /// A set-point's coordinates (the mass's position, the arm's joint angles).
    type Coord: Lin;
    /// Whether every measured position and velocity is finite.
    fn kinematics_finite(k: &Self::Kinematics) -> bool;
    /// Whether every component of the reference is finite.
    fn reference_finite(r: &Self::Reference) -> bool;
    /// A set-point as (position, rate).
    fn split(s: &Self::Setpoint) -> (Self::Coord, Self::Coord);
    /// The set-point of (position, rate).
    fn join(position: Self::Coord, rate: Self::Coord) -> Self::Setpoint;
}

impl GuardSignals for MassIo {
    type Coord = f64;
    #[inline]
    fn kinematics_finite(k: &Self::Kinematics) -> bool {
        k.x.is_finite() && k.v.is_finite()
    }
    #[inline]
    fn reference_finite(r: &Self::Reference) -> bool {
        r.pos.is_finite() && r.vel.is_finite() && r.acc.is_finite()
    }
    #[inline]
    fn split(s: &MassSetpoint) -> (f64, f64) {
        (s.x, s.v)
    }
    #[inline]
    fn join(x: f64, v: f64) -> MassSetpoint {
        MassSetpoint { x, v }
    }
}

impl GuardSignals for ArmIo {
    type Coord = Vector2<f64>;
    #[inline]
    fn kinematics_finite(k: &Self::Kinematics) -> bool {
        k.q.all_finite() && k.q_dot.all_finite()
    }
    #[inline]
    fn reference_finite(r: &Self::Reference) -> bool {
        r.pos.all_finite() && r.vel.all_finite() && r.acc.all_finite()
    }
    #[inline]
    fn split(s: &Self::Setpoint) -> (Vector2<f64>, Vector2<f64>) {
        (s.q, s.q_dot)
    }
    #[inline]
    fn join(q: Vector2<f64>, q_dot: Vector2<f64>) -> Self::Setpoint {
        crate::arm::ArmSetpoint { q, q_dot }
    }
}

/// Laws whose desired impedance can change while running.
pub trait Retarget {
    /// The desired impedance (the mass's [`TargetImpedance`], the arm's [`ArmTarget`]).
    type Target: Copy + PartialEq + std::fmt::Debug;
    /// The desired impedance in use.
    fn target(&self) -> Self::Target;
    /// Uses `target` from the next sample on (the admittance model is discretised anew; its
    /// state carries over). Does not allocate.
    fn set_target(&mut self, target: Self::Target);
    /// `a + s (b − a)` parameter by parameter, `s ∈ [0, 1]`.
    fn blend(a: &Self::Target, b: &Self::Target, s: f64) -> Self::Target;
    /// Checks a target (positive parameters); field names `target.*`.
    fn check(target: &Self::Target) -> Result<(), crate::ParamError>;
}

fn lerp(a: &TargetImpedance, b: &TargetImpedance, s: f64) -> TargetImpedance {
    TargetImpedance {
        inertia: a.inertia + s * (b.inertia - a.inertia),
        damping: a.damping + s * (b.damping - a.damping),
        stiffness: a.stiffness + s * (b.stiffness - a.stiffness),
    }
}

impl Retarget for MassLaws {
    type Target = TargetImpedance;
    fn target(&self) -> TargetImpedance {
        self.target
    }
    fn set_target(&mut self, target: TargetImpedance) {
        let dt = <Self as SwitchedLaws<MassIo>>::sample_period(self);
        *self = MassLaws::new(self.model_mass, target, self.servo, dt);
    }
    fn blend(a: &TargetImpedance, b: &TargetImpedance, s: f64) -> TargetImpedance {
        lerp(a, b, s)
    }
    fn check(t: &TargetImpedance) -> Result<(), crate::ParamError> {
        t.validate().map_err(|e| e.within("target"))
    }
}

impl Retarget for ArmLaws {
    type Target = ArmTarget;
    fn target(&self) -> ArmTarget {
        *ArmLaws::target(self)
    }
    fn set_target(&mut self, target: ArmTarget) {
        *self = ArmLaws::new(
            *self.model(),
            target,
            *self.servo(),
            *self.wall(),
            <Self as SwitchedLaws<ArmIo>>::sample_period(self),
        );
    }
    fn blend(a: &ArmTarget, b: &ArmTarget, s: f64) -> ArmTarget {
        ArmTarget {
            normal: lerp(&a.normal, &b.normal, s),
            tangential: lerp(&a.tangential, &b.tangential, s),
        }
    }
    fn check(t: &ArmTarget) -> Result<(), crate::ParamError> {
        t.validate().map_err(|e| e.within("target"))
    }
}

/// A controller whose laws can be reached (to change their parameters while running).
pub trait LawsMut<L> {
    /// The laws.
    fn laws_mut(&mut self) -> &mut L;
}

impl<L> LawsMut<L> for ImpedanceControl<L> {
    fn laws_mut(&mut self) -> &mut L {
        &mut self.laws
    }
}

impl<I: Interface, L: SwitchedLaws<I>> LawsMut<L> for AdmittanceControl<L, I> {
    fn laws_mut(&mut self) -> &mut L {
        &mut self.laws
    }
}

impl<I: Interface, L: SwitchedLaws<I>, D> LawsMut<L> for Hybrid<L, I, D> {
    fn laws_mut(&mut self) -> &mut L {
        &mut self.laws
    }
}

impl<I: Interface, L: SwitchedLaws<I>> LawsMut<L> for AnyController<L, I> {
    fn laws_mut(&mut self) -> &mut L {
        match self {
            AnyController::Impedance(c) => c.laws_mut(),
            AnyController::Admittance(c) => c.laws_mut(),
            AnyController::Hybrid(c) => c.laws_mut(),
        }
    }
}
