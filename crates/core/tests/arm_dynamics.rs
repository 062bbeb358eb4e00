#![allow(clippy::float_cmp)] // M is checked symmetric bit for bit
//! Claims about the arm's dynamics (eq 3.1–3.4), checked without trusting the hand derivation:
//!
//! * `M(q)` is symmetric positive definite for every `q` (it is the Hessian of a kinetic energy
//!   with positive motor inertias);
//! * `Ṁ − 2C` is skew-symmetric (the Christoffel form of `C`), with `Ṁ` by finite differences;
//! * the unforced, frictionless arm conserves `T + V` up to the RK4 truncation error;
//! * `M`, `C q̇` and `G` agree with a Lagrangian evaluated numerically from the bodies (point
//!   masses, rods by Gauss quadrature, rotors) and differentiated by finite differences.

use impadm::arm::{ArmDynamics, ArmParams, ArmPlant, ArmServo, JointFriction, Wall};
use impadm::integrate::rk4;
use impadm::plant::{Command, Plant};
use impadm::profile::Stiffness;
use nalgebra::{Matrix2, Vector2, Vector4};
use proptest::prelude::*;

fn params_sets() -> [ArmParams; 3] {
    [
        ArmParams::NOMINAL,
        ArmParams::nominal_model(),
        ArmParams {
            point_mass_1: 0.3,
            point_mass_2: 2.1,
            link_mass_1: 1.7,
            link_mass_2: 0.2,
            link_length_1: 0.4,
            link_length_2: 0.9,
            motor_inertia_1: 0.02,
            motor_inertia_2: 0.005,
            gravity: 9.81,
        },
    ]
}

fn angle() -> impl Strategy<Value = f64> {
    -7.0..7.0f64
}

fn rate() -> impl Strategy<Value = f64> {
    -4.0..4.0f64
}

proptest! {
    #[test]
    fn inertia_is_symmetric_positive_definite(q1 in angle(), q2 in angle()) {
        let q = Vector2::new(q1, q2);
        for p in params_sets() {
            let m = ArmDynamics::new(&p).inertia(&q);
            prop_assert!(m[(0, 1)] == m[(1, 0)], "M not symmetric at {q:?}: {m}");
            let det = m.determinant();
            prop_assert!(m[(0, 0)] > 0.0 && det > 0.0, "M not PD at {q:?}: {m}, det {det}");
            // The motor inertias alone bound the smallest eigenvalue from below.
            let lmin = m.symmetric_eigenvalues().min();
            let bound = p.motor_inertia_1.min(p.motor_inertia_2);
            prop_assert!(lmin >= bound * (1.0 - 1e-9), "λ_min {lmin} < min J {bound}");
        }
    }

    #[test]
    fn mdot_minus_two_c_is_skew_symmetric(
        q1 in angle(), q2 in angle(), w1 in rate(), w2 in rate()
    ) {
        let (q, w) = (Vector2::new(q1, q2), Vector2::new(w1, w2));
        for p in params_sets() {
            let d = ArmDynamics::new(&p);
            // Ṁ = d/dt M(q + t q̇) at t = 0, central difference (truncation ~ε² |q̇|³, rounding
            // ~1e-16 |M| / ε).
            let eps = 1e-6;
            let mdot = (d.inertia(&(q + w * eps)) - d.inertia(&(q - w * eps))) / (2.0 * eps);
            let n = mdot - 2.0 * d.coriolis(&q, &w);
            let sym = n + n.transpose();
            prop_assert!(sym.abs().max() < 1e-8, "N + Nᵀ = {sym} at q {q:?}, q̇ {w:?}");
            // The closed-form C q̇ is the product of the matrix.
            let cq = d.coriolis_torque(&q, &w);
            prop_assert!((cq - d.coriolis(&q, &w) * w).abs().max() < 1e-12);
        }
    }
}

/// Points of the arm with their masses: point masses at the elbow and the tip, each rod as two
/// Gauss–Legendre points (exact for the rod's `|v|²`, quadratic along it, and for its height,
/// linear along it).
fn mass_points(p: &ArmParams, q: &Vector2<f64>) -> [(f64, Vector2<f64>); 6] {
    let (l1, l2) = (p.link_length_1, p.link_length_2);
    let u1 = Vector2::new(q[0].cos(), q[0].sin());
    let u2 = Vector2::new((q[0] + q[1]).cos(), (q[0] + q[1]).sin());
    let elbow = u1 * l1;
    let g = 0.5 / 3f64.sqrt();
    let (a, b) = (0.5 - g, 0.5 + g);
    [
        (p.point_mass_1, elbow),
        (p.point_mass_2, elbow + u2 * l2),
        (p.link_mass_1 / 2.0, u1 * (a * l1)),
        (p.link_mass_1 / 2.0, u1 * (b * l1)),
        (p.link_mass_2 / 2.0, elbow + u2 * (a * l2)),
        (p.link_mass_2 / 2.0, elbow + u2 * (b * l2)),
    ]
}

/// The five-point central difference `f'(0) ≈ (f(−2h) − 8 f(−h) + 8 f(h) − f(2h)) / 12h`
/// (truncation ~h⁴, rounding ~1e-16/h), for any vector-space value.
fn d5<V>(f: impl Fn(f64) -> V, h: f64) -> V
where
    V: std::ops::Sub<Output = V> + std::ops::Mul<f64, Output = V> + std::ops::Add<Output = V>,
{
    (f(-2.0 * h) - f(2.0 * h) + (f(h) - f(-h)) * 8.0) * (1.0 / (12.0 * h))
}

/// Step of the finite differences: with the five-point stencil, truncation ~h⁴ ≈ 1e-12 and
/// rounding ~1e-16/h ≈ 1e-13 relative per derivative (the nested ones for `C q̇` add up).
const FD: f64 = 1e-3;

/// `T(q, q̇)`: point velocities `d/dt r(q + t q̇)` by finite differences of the point positions,
/// rotor energies `½ J_i q̇_i²`.
fn kinetic(p: &ArmParams, q: &Vector2<f64>, w: &Vector2<f64>) -> f64 {
    let mut t = 0.5 * (p.motor_inertia_1 * w[0] * w[0] + p.motor_inertia_2 * w[1] * w[1]);
    for i in 0..6 {
        let v = d5(|s| mass_points(p, &(q + w * s))[i].1, FD);
        t += 0.5 * mass_points(p, q)[i].0 * v.norm_squared();
    }
    t
}

fn potential(p: &ArmParams, q: &Vector2<f64>) -> f64 {
    mass_points(p, q)
        .iter()
        .map(|(m, r)| m * p.gravity * r[1])
        .sum()
}

/// `M` from `T` by polarisation (exact for a quadratic form).
fn numeric_inertia(p: &ArmParams, q: &Vector2<f64>) -> Matrix2<f64> {
    let (e1, e2) = (Vector2::new(1.0, 0.0), Vector2::new(0.0, 1.0));
    let (t1, t2) = (kinetic(p, q, &e1), kinetic(p, q, &e2));
    let m12 = kinetic(p, q, &(e1 + e2)) - t1 - t2;
    Matrix2::new(2.0 * t1, m12, m12, 2.0 * t2)
}

proptest! {
    #[test]
    fn dynamics_agree_with_a_numeric_lagrangian(
        q1 in angle(), q2 in angle(), w1 in rate(), w2 in rate()
    ) {
        let (q, w) = (Vector2::new(q1, q2), Vector2::new(w1, w2));
        for p in params_sets() {
            let d = ArmDynamics::new(&p);
            let m_num = numeric_inertia(&p, &q);
            let m = d.inertia(&q);
            prop_assert!((m - m_num).abs().max() < 1e-10, "M {m} vs Lagrangian {m_num}");

            // G = ∂V/∂q.
            let unit = |k: usize| if k == 0 { Vector2::new(1.0, 0.0) } else { Vector2::new(0.0, 1.0) };
            let dv = |k: usize| d5(|s| potential(&p, &(q + unit(k) * s)), FD);
            let g_num = Vector2::new(dv(0), dv(1));
            let g = d.gravity(&q);
            prop_assert!((g - g_num).abs().max() < 1e-8, "G {g} vs ∂V/∂q {g_num}");

            // Euler–Lagrange: d/dt(∂T/∂q̇) − ∂T/∂q = M q̈ + (Ṁ q̇ − ∂T/∂q), so C q̇ = Ṁ q̇ − ∂T/∂q,
            // with Ṁ = d/dt M(q + t q̇) from the numeric M.
            let mdot = d5(|s| numeric_inertia(&p, &(q + w * s)), FD);
            let dt = |k: usize| d5(|s| kinetic(&p, &(q + unit(k) * s), &w), FD);
            let cq_num = mdot * w - Vector2::new(dt(0), dt(1));
            let cq = d.coriolis_torque(&q, &w);
            // Tolerance: the numeric M's rounding (~1e-11) times ~|q̇|/h (measured ≤ 5.4e-8).
            prop_assert!((cq - cq_num).abs().max() < 3e-7, "C q̇ {cq} vs Euler–Lagrange {cq_num}");

            // The potential the code uses for energy checks has the same gradient.
            let vd = |k: usize| d5(|s| d.potential_energy(&(q + unit(k) * s)), FD);
            prop_assert!((Vector2::new(vd(0), vd(1)) - g).abs().max() < 1e-8);
        }
    }
}

/// A plant with no wall and no friction, driven by zero torque.
fn free_arm(p: ArmParams) -> ArmPlant {
    let q0 = Vector2::new(90f64.to_radians(), -120f64.to_radians());
    ArmPlant::new(
        p,
        JointFriction::NONE,
        q0,
        ArmServo::nominal(),
        &p,
        Wall::new(0.0, Vector2::zeros()),
        Stiffness::Constant(0.0),
    )
}

/// Largest `|E(t) − E(0)|` over 1 s of unforced motion from `x0`, RK4 at step `h`.
fn energy_drift(plant: &ArmPlant, x0: Vector4<f64>, h: f64) -> f64 {
    let d = plant.dynamics();
    let energy = |x: &Vector4<f64>| {
        let (q, w) = (Vector2::new(x[0], x[1]), Vector2::new(x[2], x[3]));
        d.kinetic_energy(&q, &w) + d.potential_energy(&q)
    };
    let u = Command::Effort(Vector2::zeros());
    let e0 = energy(&x0);
    let mut x = x0;
    let mut drift: f64 = 0.0;
    let n = (1.0 / h).round() as usize;
    for i in 0..n {
        x = rk4(|t, s| plant.deriv(t, s, &u, 0.0), i as f64 * h, &x, h);
        drift = drift.max((energy(&x) - e0).abs());
    }
    drift
}

#[test]
fn unforced_frictionless_arm_conserves_energy() {
    // Bound: RK4's error over a fixed time is O(h⁴), so the energy drift is too. The falling arm
    // trades ~20 J of potential energy; at h = 1e-4 s we assert a drift below 1e-9 J (relative
    // 5e-11; measured ~1e-11 J), and that doubling h multiplies the drift by ~16 (2⁴; asserted
    // 8…32 since rounding, ~1e-13 J here, floors the smaller drift), so what remains is the
    // integrator's truncation error and not a force that does work (a wrong C or G would
    // show up as a drift independent of h).
    let mut zero_g = ArmParams::NOMINAL;
    zero_g.gravity = 0.0;
    let cases = [
        (
            "gravity, from rest at q(0)",
            free_arm(ArmParams::NOMINAL),
            0.0,
            0.0,
        ),
        ("g = 0, spinning", free_arm(zero_g), 3.0, -5.0),
    ];
    for (what, plant, w1, w2) in cases {
        let mut x0 = plant.initial_state();
        x0[2] = w1;
        x0[3] = w2;
        let d1 = energy_drift(&plant, x0, 1e-4);
        let d2 = energy_drift(&plant, x0, 2e-4);
        let ratio = d2 / d1;
        assert!(
            d1 < 1e-9,
            "{what}: energy drift {d1:e} J over 1 s at h = 1e-4"
        );
        assert!(
            (8.0..32.0).contains(&ratio),
            "{what}: drift at 2h / drift at h = {ratio} (d(h) = {d1:e}, d(2h) = {d2:e})"
        );
    }
}
