//! Claims about the arm's kinematics (MODEL §5, eq 3.7, 3.13–3.15):
//!
//! * the Jacobian is the derivative of the forward kinematics, and `J̇ q̇` the time derivative of
//!   `J q̇` along a motion with `q̈ = 0` (central differences: truncation ~ε², rounding ~1e-16/ε);
//! * the closed-form products and the closed-form inverse agree with the matrix;
//! * inverse kinematics inverts forward kinematics on the elbow branch `q2 ∈ (−π, 0)`;
//! * targets outside the annulus, non-finite targets and singular targets are reported, never NaN.

use impadm::arm::{ArmParams, Linkage, SINGULAR_DET, Trig};
use impadm::error::FaultReason;
use nalgebra::Vector2;
use proptest::prelude::*;
use std::f64::consts::{PI, TAU};

fn links() -> [Linkage; 3] {
    [
        ArmParams::NOMINAL.linkage(),
        Linkage::new(0.3, 0.8),
        Linkage::new(0.6, 0.6),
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
    fn jacobian_is_the_derivative_of_forward_kinematics(q1 in angle(), q2 in angle()) {
        let q = Vector2::new(q1, q2);
        for l in links() {
            let eps = 1e-6;
            let col = |k: usize| {
                let mut e = Vector2::zeros();
                e[k] = eps;
                (l.position(&(q + e)) - l.position(&(q - e))) / (2.0 * eps)
            };
            let (c0, c1) = (col(0), col(1));
            let j = l.jacobian(&q);
            let err = (j.column(0) - c0).abs().max().max((j.column(1) - c1).abs().max());
            prop_assert!(err < 1e-9, "J {j} vs finite differences [{c0} {c1}]: {err:e}");
        }
    }

    #[test]
    fn jdot_qdot_is_the_rate_of_j_qdot(q1 in angle(), q2 in angle(), w1 in rate(), w2 in rate()) {
        let (q, w) = (Vector2::new(q1, q2), Vector2::new(w1, w2));
        for l in links() {
            // Along q(t) = q + t q̇ (q̈ = 0): d/dt (J(q(t)) q̇) = J̇ q̇.
            let eps = 1e-6;
            let fd = (l.jacobian(&(q + w * eps)) * w - l.jacobian(&(q - w * eps)) * w) / (2.0 * eps);
            let jd = l.jdot_qdot(&q, &w);
            prop_assert!((jd - fd).abs().max() < 1e-7, "J̇q̇ {jd} vs finite difference {fd}");
        }
    }

    #[test]
    fn closed_forms_agree_with_the_matrix(
        q1 in angle(), q2 in angle(), w1 in rate(), w2 in rate()
    ) {
        let (q, v) = (Vector2::new(q1, q2), Vector2::new(w1, w2));
        for l in links() {
            let tr = Trig::new(&q);
            let j = l.jacobian(&q);
            prop_assert!((l.velocity_at(&tr, &v) - j * v).abs().max() < 1e-14);
            prop_assert!((l.transpose_times_at(&tr, &v) - j.transpose() * v).abs().max() < 1e-14);
            let det = l.det_at(&tr);
            prop_assert!((det - j.determinant()).abs() < 1e-14, "det {det} vs {}", j.determinant());
            if det.abs() > 1e-3 {
                let x = l.solve_at(&tr, &v);
                prop_assert!((j * x - v).abs().max() < 1e-9 * (1.0 + x.abs().max()),
                    "J (J⁻¹ v) = {} vs v = {v}", j * x);
            }
            // The angle-sum identities match direct evaluation to rounding.
            prop_assert!((tr.s12 - (q1 + q2).sin()).abs() < 1e-14);
            prop_assert!((tr.c12 - (q1 + q2).cos()).abs() < 1e-14);
        }
    }

    #[test]
    fn inverse_kinematics_inverts_forward_on_the_elbow_branch(
        q1 in -PI..PI, q2 in (-PI + 1e-3)..-1e-3
    ) {
        let q = Vector2::new(q1, q2);
        for l in links() {
            let p = l.position(&q);
            let back = l.inverse(&p).unwrap();
            // q1 compared modulo 2π.
            let d1 = (back[0] - q1 + PI).rem_euclid(TAU) - PI;
            // Conditioning: near a straight or folded elbow acos loses digits (1/|sin q2|).
            let tol = 1e-12 / q2.sin().abs();
            prop_assert!(d1.abs() < tol && (back[1] - q2).abs() < tol,
                "IK(FK({q:?})) = {back:?} (tolerance {tol:e})");
            prop_assert!((-PI..=PI).contains(&back[0]) && back[1] < 0.0 && back[1] > -PI);
            prop_assert!((l.position(&back) - p).abs().max() < 1e-12);
            // Shifting the reference by whole turns shifts the answer with it.
            let near = q + Vector2::new(TAU, -2.0 * TAU);
            let shifted = l.inverse_near(&p, &near).unwrap();
            prop_assert!((shifted - near).abs().max() < tol, "{shifted:?} vs {near:?}");
        }
    }
}

#[test]
fn inverse_kinematics_reports_unreachable_and_singular_targets() {
    let l = ArmParams::NOMINAL.linkage();
    let unreachable = [
        Vector2::new(1.2 + 1e-9, 0.0),
        Vector2::new(0.0, -3.0),
        Vector2::new(0.1, 0.05),
        Vector2::new(0.0, 0.0),
        Vector2::new(f64::NAN, 0.3),
        Vector2::new(f64::INFINITY, 0.3),
    ];
    for p in unreachable {
        let e = l.inverse(&p).unwrap_err();
        assert_eq!(e.reason, FaultReason::Unreachable, "{p:?}: {e:?}");
        assert!(
            e.position[0].to_bits() == p[0].to_bits() && e.position[1].to_bits() == p[1].to_bits(),
            "{e:?}"
        );
    }
    // Straight and folded elbows, and a hair inside the straight one (|sin q2| < 2.9e-6).
    let singular = [
        Vector2::new(1.2, 0.0),
        Vector2::new(0.0, 0.2),
        l.position(&Vector2::new(0.3, -1e-6)),
    ];
    for p in singular {
        let e = l.inverse(&p).unwrap_err();
        assert_eq!(e.reason, FaultReason::Singular, "{p:?}: {e:?}");
    }
    // Just outside the bound is fine, with a finite answer.
    let q = l
        .inverse(&l.position(&Vector2::new(0.3, -1e-4)))
        .expect("|det J| = 3.5e-5 m² > bound");
    assert!(q.iter().all(|v| v.is_finite()), "{q:?}");
    assert!(l.l1 * l.l2 * 1e-4 > SINGULAR_DET);
}
