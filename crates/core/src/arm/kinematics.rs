//! The arm's kinematics: forward kinematics, the Jacobian (eq 3.7), `J̇ q̇`, inverse kinematics
//! on the elbow branch `q2 < 0` (eq 3.13–3.15) and the singularity check.

use super::Trig;
use crate::control::ControlError;
use crate::error::FaultReason;
use nalgebra::{Matrix2, Vector2};
use std::f64::consts::{PI, TAU};

/// `|det J| = l1 l2 |sin q2|` below this bound (m²) is a singular configuration: inverse
/// kinematics and `J⁻¹` refuse it. For the thesis's links (`l1 l2 = 0.35 m²`) it is
/// `|sin q2| < 2.9e-6`, an elbow within 0.6 arc seconds of straight or folded, where a unit
/// Cartesian velocity needs more than 1e6 rad/s at a joint.
pub const SINGULAR_DET: f64 = 1e-6;

/// The two link lengths.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linkage {
    /// `l1` (m).
    pub l1: f64,
    /// `l2` (m).
    pub l2: f64,
}

impl Linkage {
    /// Links of lengths `l1`, `l2` (m).
    pub fn new(l1: f64, l2: f64) -> Self {
        Self { l1, l2 }
    }

    /// End-effector position `p = (l1 c1 + l2 c12, l1 s1 + l2 s12)` (m).
    #[inline(always)]
    pub fn position_at(&self, tr: &Trig) -> Vector2<f64> {
        Vector2::new(
            self.l1 * tr.c1 + self.l2 * tr.c12,
            self.l1 * tr.s1 + self.l2 * tr.s12,
        )
    }

    /// The Jacobian `J(q) = ∂p/∂q` (eq 3.7, read as `ṗ = J q̇`).
    #[inline(always)]
    pub fn jacobian_at(&self, tr: &Trig) -> Matrix2<f64> {
        let (a, b) = (self.l2 * tr.s12, self.l2 * tr.c12);
        Matrix2::new(-self.l1 * tr.s1 - a, -a, self.l1 * tr.c1 + b, b)
    }

    /// `ṗ = J(q) q̇` (m/s).
    #[inline(always)]
    pub fn velocity_at(&self, tr: &Trig, q_dot: &Vector2<f64>) -> Vector2<f64> {
        let (w1, w12) = (q_dot[0], q_dot[0] + q_dot[1]);
        Vector2::new(
            -self.l1 * tr.s1 * w1 - self.l2 * tr.s12 * w12,
            self.l1 * tr.c1 * w1 + self.l2 * tr.c12 * w12,
        )
    }

    /// `J̇(q, q̇) q̇ = −(l1 c1 q̇1² + l2 c12 (q̇1+q̇2)², l1 s1 q̇1² + l2 s12 (q̇1+q̇2)²)` (m/s²).
    #[inline(always)]
    pub fn jdot_qdot_at(&self, tr: &Trig, q_dot: &Vector2<f64>) -> Vector2<f64> {
        let (w1, w12) = (
            q_dot[0] * q_dot[0],
            (q_dot[0] + q_dot[1]) * (q_dot[0] + q_dot[1]),
        );
        Vector2::new(
            -self.l1 * tr.c1 * w1 - self.l2 * tr.c12 * w12,
            -self.l1 * tr.s1 * w1 - self.l2 * tr.s12 * w12,
        )
    }

    /// `det J = l1 l2 sin q2` (m²).
    #[inline(always)]
    pub fn det_at(&self, tr: &Trig) -> f64 {
        self.l1 * self.l2 * tr.s2
    }

    /// `J⁻¹ v` in closed form with one division by `det J`; unchecked (infinite or NaN at a
    /// singularity: callers that may meet one check [`det_at`](Self::det_at) first).
    #[inline(always)]
    pub fn solve_at(&self, tr: &Trig, v: &Vector2<f64>) -> Vector2<f64> {
        let (a, b) = (self.l2 * tr.s12, self.l2 * tr.c12);
        let (j11, j12, j21, j22) = (-self.l1 * tr.s1 - a, -a, self.l1 * tr.c1 + b, b);
        let inv = 1.0 / self.det_at(tr);
        Vector2::new(
            (j22 * v[0] - j12 * v[1]) * inv,
            (j11 * v[1] - j21 * v[0]) * inv,
        )
    }

    /// `Jᵀ f`: the joint torques of a Cartesian force `f` at the end effector (eq 3.11).
    #[inline(always)]
    pub fn transpose_times_at(&self, tr: &Trig, f: &Vector2<f64>) -> Vector2<f64> {
        let (a, b) = (self.l2 * tr.s12, self.l2 * tr.c12);
        Vector2::new(
            (-self.l1 * tr.s1 - a) * f[0] + (self.l1 * tr.c1 + b) * f[1],
            -a * f[0] + b * f[1],
        )
    }

    /// End-effector position at `q`.
    pub fn position(&self, q: &Vector2<f64>) -> Vector2<f64> {
        self.position_at(&Trig::new(q))
    }

    /// `J(q)`.
    pub fn jacobian(&self, q: &Vector2<f64>) -> Matrix2<f64> {
        self.jacobian_at(&Trig::new(q))
    }

    /// `J̇(q, q̇) q̇`.
    pub fn jdot_qdot(&self, q: &Vector2<f64>, q_dot: &Vector2<f64>) -> Vector2<f64> {
        self.jdot_qdot_at(&Trig::new(q), q_dot)
    }

    /// Inverse kinematics on the elbow branch `q2 ∈ (−π, 0)` (eq 3.13–3.15), `q1 ∈ (−π, π]`:
    /// `c2 = (x² + y² − l1² − l2²)/(2 l1 l2)`, `q2 = atan2(−sqrt(1 − c2²), c2)`,
    /// `q1 = atan2(y, x) − atan2(l2 sin q2, l1 + l2 cos q2)`. (Eq 3.13 prints `sqrt(1 − c2)`;
    /// `sin q2` needs `sqrt(1 − c2²)`.)
    ///
    /// # Errors
    /// [`FaultReason::Unreachable`] if `p` is outside the annulus `|l1 − l2| <= |p| <= l1 + l2`
    /// (or not finite); [`FaultReason::Singular`] if `|det J(q)| < `[`SINGULAR_DET`] there.
    #[inline]
    pub fn inverse(&self, p: &Vector2<f64>) -> Result<Vector2<f64>, ControlError> {
        let (l1, l2) = (self.l1, self.l2);
        let c2 = (p[0] * p[0] + p[1] * p[1] - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        let error = |reason| ControlError {
            reason,
            position: [p[0], p[1]],
        };
        // A NaN target gives a NaN c2, which is not in range either.
        if c2.is_nan() || c2.abs() > 1.0 {
            return Err(error(FaultReason::Unreachable));
        }
        let s2 = -(1.0 - c2 * c2).sqrt();
        if (l1 * l2 * s2).abs() < SINGULAR_DET {
            return Err(error(FaultReason::Singular));
        }
        let q2 = s2.atan2(c2);
        let mut q1 = p[1].atan2(p[0]) - (l2 * s2).atan2(l1 + l2 * c2);
        if q1 > PI {
            q1 -= TAU;
        } else if q1 <= -PI {
            q1 += TAU;
        }
        Ok(Vector2::new(q1, q2))
    }

    /// [`inverse`](Self::inverse), each angle shifted by a whole turn to lie within `π` of
    /// `near` (the measured configuration), so a set-point never jumps by `2π`.
    #[inline]
    pub fn inverse_near(
        &self,
        p: &Vector2<f64>,
        near: &Vector2<f64>,
    ) -> Result<Vector2<f64>, ControlError> {
        let q = self.inverse(p)?;
        Ok(q.zip_map(near, |a, b| a + TAU * ((b - a) / TAU).round()))
    }
}
