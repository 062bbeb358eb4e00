//! The arm's joint-space dynamics (eq 3.1–3.4): `M(q) q̈ + C(q, q̇) q̇ + G(q) = τ + τ_ext`.
//!
//! Every entry is a constant coefficient times `1`, `cos q2`, `sin q2`, `cos q1` or `cos(q1+q2)`,
//! so [`ArmDynamics`] keeps the coefficients (computed once from [`ArmParams`]) and each
//! evaluation takes the configuration's sines and cosines, [`Trig`], computed once per state.

use super::ArmParams;
use nalgebra::{Matrix2, Vector2};

/// Sines and cosines of one configuration: `s1 = sin q1`, `c1 = cos q1`, `s2`, `c2`,
/// `s12 = sin(q1 + q2)`, `c12 = cos(q1 + q2)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trig {
    /// `sin q1`.
    pub s1: f64,
    /// `cos q1`.
    pub c1: f64,
    /// `sin q2`.
    pub s2: f64,
    /// `cos q2`.
    pub c2: f64,
    /// `sin(q1 + q2)`.
    pub s12: f64,
    /// `cos(q1 + q2)`.
    pub c12: f64,
}

impl Trig {
    /// The sines and cosines of `q` (two `sin_cos`, then the angle-sum identities).
    #[inline(always)]
    pub fn new(q: &Vector2<f64>) -> Self {
        let (s1, c1) = q[0].sin_cos();
        let (s2, c2) = q[1].sin_cos();
        Self {
            s1,
            c1,
            s2,
            c2,
            s12: s1 * c2 + c1 * s2,
            c12: c1 * c2 - s1 * s2,
        }
    }
}

/// The coefficients of `M`, `C`, `G` for one parameter set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmDynamics {
    /// `(M1 + M2 + m1/3 + m2) l1² + (M2 + m2/3) l2² + J1`, the `q2`-independent part of `M11`.
    m11: f64,
    /// `(M2 + m2/3) l2²`, the `q2`-independent part of `M12`.
    m12: f64,
    /// `M22 = (M2 + m2/3) l2² + J2`.
    m22: f64,
    /// `(M2 + m2/2) l1 l2`, the coupling coefficient of `cos q2` and `sin q2`.
    coupling: f64,
    /// `g (M1 + M2 + m1/2 + m2) l1`.
    g1: f64,
    /// `g (M2 + m2/2) l2`.
    g2: f64,
}

impl ArmDynamics {
    /// The coefficients of eq 3.2–3.4 for `p`.
    pub fn new(p: &ArmParams) -> Self {
        let (l1, l2) = (p.link_length_1, p.link_length_2);
        let outer = p.point_mass_2 + p.link_mass_2 / 3.0;
        let half = p.point_mass_2 + p.link_mass_2 / 2.0;
        Self {
            m11: (p.point_mass_1 + p.point_mass_2 + p.link_mass_1 / 3.0 + p.link_mass_2) * l1 * l1
                + outer * l2 * l2
                + p.motor_inertia_1,
            m12: outer * l2 * l2,
            m22: outer * l2 * l2 + p.motor_inertia_2,
            coupling: half * l1 * l2,
            g1: p.gravity
                * (p.point_mass_1 + p.point_mass_2 + p.link_mass_1 / 2.0 + p.link_mass_2)
                * l1,
            g2: p.gravity * half * l2,
        }
    }

    /// `M(q)` (eq 3.2).
    #[inline(always)]
    pub fn inertia_at(&self, tr: &Trig) -> Matrix2<f64> {
        let m12 = self.m12 + self.coupling * tr.c2;
        Matrix2::new(self.m11 + 2.0 * self.coupling * tr.c2, m12, m12, self.m22)
    }

    /// `C(q, q̇)` (eq 3.3).
    #[inline(always)]
    pub fn coriolis_at(&self, tr: &Trig, q_dot: &Vector2<f64>) -> Matrix2<f64> {
        let h = self.coupling * tr.s2;
        Matrix2::new(-h * q_dot[1], -h * (q_dot[0] + q_dot[1]), h * q_dot[0], 0.0)
    }

    /// `C(q, q̇) q̇ = h (−q̇2 (2 q̇1 + q̇2), q̇1²)`, `h = (M2 + m2/2) l1 l2 sin q2`.
    #[inline(always)]
    pub fn coriolis_torque_at(&self, tr: &Trig, q_dot: &Vector2<f64>) -> Vector2<f64> {
        let h = self.coupling * tr.s2;
        Vector2::new(
            -h * q_dot[1] * (2.0 * q_dot[0] + q_dot[1]),
            h * q_dot[0] * q_dot[0],
        )
    }

    /// `G(q)` (eq 3.4).
    #[inline(always)]
    pub fn gravity_at(&self, tr: &Trig) -> Vector2<f64> {
        Vector2::new(self.g1 * tr.c1 + self.g2 * tr.c12, self.g2 * tr.c12)
    }

    /// `M(q)⁻¹ b`, in closed form with one division by `det M`.
    #[inline(always)]
    pub fn solve_at(&self, tr: &Trig, b: &Vector2<f64>) -> Vector2<f64> {
        let a = self.m11 + 2.0 * self.coupling * tr.c2;
        let c = self.m12 + self.coupling * tr.c2;
        let d = self.m22;
        let inv = 1.0 / (a * d - c * c);
        Vector2::new((d * b[0] - c * b[1]) * inv, (a * b[1] - c * b[0]) * inv)
    }

    /// `M(q) v`.
    #[inline(always)]
    pub fn inertia_times_at(&self, tr: &Trig, v: &Vector2<f64>) -> Vector2<f64> {
        let a = self.m11 + 2.0 * self.coupling * tr.c2;
        let c = self.m12 + self.coupling * tr.c2;
        Vector2::new(a * v[0] + c * v[1], c * v[0] + self.m22 * v[1])
    }

    /// `M(q)`.
    pub fn inertia(&self, q: &Vector2<f64>) -> Matrix2<f64> {
        self.inertia_at(&Trig::new(q))
    }

    /// `C(q, q̇)`.
    pub fn coriolis(&self, q: &Vector2<f64>, q_dot: &Vector2<f64>) -> Matrix2<f64> {
        self.coriolis_at(&Trig::new(q), q_dot)
    }

    /// `C(q, q̇) q̇`.
    pub fn coriolis_torque(&self, q: &Vector2<f64>, q_dot: &Vector2<f64>) -> Vector2<f64> {
        self.coriolis_torque_at(&Trig::new(q), q_dot)
    }

    /// `G(q)`.
    pub fn gravity(&self, q: &Vector2<f64>) -> Vector2<f64> {
        self.gravity_at(&Trig::new(q))
    }

    /// `M(q)⁻¹ b`.
    pub fn solve(&self, q: &Vector2<f64>, b: &Vector2<f64>) -> Vector2<f64> {
        self.solve_at(&Trig::new(q), b)
    }

    /// Kinetic energy `T = ½ q̇ᵀ M(q) q̇` (J).
    pub fn kinetic_energy(&self, q: &Vector2<f64>, q_dot: &Vector2<f64>) -> f64 {
        0.5 * q_dot.dot(&(self.inertia(q) * q_dot))
    }

    /// Potential energy `V(q)` with `G = ∂V/∂q`, zero when both links lie along `x` (J).
    pub fn potential_energy(&self, q: &Vector2<f64>) -> f64 {
        let tr = Trig::new(q);
        self.g1 * tr.s1 + self.g2 * tr.s12
    }
}
