//! The hybrid switch (eq 2.9, MODEL §9): schedule, quantised and held duty, state transfer and
//! command continuity at impedance → admittance switches, and the limits n = 0 and n = 1.
#![allow(clippy::float_cmp)] // bit-for-bit comparisons are the claim

mod common;

use common::{Row, record};
use impadm::control::{ControllerKind, Phase};
use impadm::mass::{MassLaws, MassPlant, MassSetup, s_matrix};
use impadm::plant::Command;
use impadm::policy::{DutyPolicy, quantize};
use impadm::sim::{FnObserver, Sample};
use nalgebra::Vector2;
use proptest::prelude::*;

/// n = 0 is pure impedance and n = 1 pure admittance, bit for bit (noise, delay, friction on).
#[test]
fn limits_n0_is_impedance_and_n1_is_admittance_bit_for_bit() {
    for ke in [10.0, 1300.0, 3200.0] {
        let s = MassSetup::nominal(ke);
        let (o_imp, r_imp) = record(&s, ControllerKind::Impedance);
        let (o_h0, r_h0) = record(&s, ControllerKind::Hybrid { duty: 0.0 });
        assert_eq!(r_imp, r_h0, "k_e = {ke}: n = 0 differs from impedance");
        assert_eq!(o_imp, o_h0);
        let (o_adm, r_adm) = record(&s, ControllerKind::Admittance);
        let (o_h1, r_h1) = record(&s, ControllerKind::Hybrid { duty: 1.0 });
        assert_eq!(r_adm, r_h1, "k_e = {ke}: n = 1 differs from admittance");
        assert_eq!(o_adm, o_h1);
        assert_ne!(r_imp, r_adm);
    }
}

/// The first P − nP samples of every period are impedance, the last nP admittance.
#[test]
fn schedule_puts_admittance_at_the_end_of_each_period() {
    let s = MassSetup::nominal(1300.0);
    for (duty, adm) in [(0.6, 12usize), (0.23, 5), (0.05, 1), (0.975, 20)] {
        let (_, rows) = record(&s, ControllerKind::Hybrid { duty });
        for (k, r) in rows[..1000].iter().enumerate() {
            let want = if k % 20 >= 20 - adm {
                Phase::Admittance
            } else {
                Phase::Impedance
            };
            assert_eq!(r.phase, want, "n = {duty}: sample {k} is {:?}", r.phase);
            assert_eq!(r.duty, adm as f64 / 20.0);
        }
    }
}

/// Pure admittance starts its model at the plant state: the first set-point is the plant's
/// position and velocity.
#[test]
fn admittance_starts_at_the_plant_state() {
    let (_, rows) = record(&MassSetup::nominal(10.0), ControllerKind::Admittance);
    match rows[0].command {
        Some(Command::Setpoint(sp)) => assert_eq!((sp.x, sp.v), (0.0, 0.0)),
        other => panic!("first command {other:?}"),
    }
}

/// The switches of a run: indices `k` where sample `k` is admittance and `k − 1` impedance.
fn switches(rows: &[Row]) -> Vec<usize> {
    (1..rows.len() - 1)
        .filter(|&k| rows[k].phase == Phase::Admittance && rows[k - 1].phase == Phase::Impedance)
        .collect()
}

/// At every impedance → admittance switch the servo's force at `t_k` equals the impedance command
/// computed at that sample (eq 2.12). Tolerance: the transfer divides by k_p, the admittance state
/// is kept relative to the command x_0, and the servo multiplies back by k_p, so rounding is a few
/// ulp of k_p·(|x| + |x_d| + |x_0|) + k_v·|ẋ| + |F| (≈ 1e-10 N at x_0 = 0.5 m).
#[test]
fn command_is_continuous_across_every_switch() {
    let s = MassSetup::nominal(1300.0);
    let laws = s.laws();
    for duty in [0.2, 0.5, 0.8] {
        let (_, rows) = record(&s, ControllerKind::Hybrid { duty });
        let sw = switches(&rows);
        assert_eq!(
            sw.len(),
            50,
            "n = {duty}: {} switches in 1 s, expected 50",
            sw.len()
        );
        for &k in &sw {
            let r = &rows[k];
            let f_i = laws.impedance_force(r.x, r.v, r.measured, r.x_cmd, 0.0, 0.0);
            let Some(Command::Setpoint(sp)) = r.command else {
                panic!("sample {k}: no set-point")
            };
            let tol = 8.0
                * f64::EPSILON
                * (s.servo.kp * (r.x.abs() + sp.x.abs() + r.x_cmd.abs())
                    + s.servo.kv * r.v.abs()
                    + f_i.abs());
            assert!(
                (r.effort - f_i).abs() <= tol,
                "n = {duty}, t = {:.3}: servo force {} vs impedance {f_i} (jump {:e} > {tol:e})",
                r.t,
                r.effort,
                r.effort - f_i
            );
        }
    }
}

/// In the ideal case (m̂ = m, no friction, delay or noise) the transfer also makes the command's
/// rate continuous: the servo force's slope just after the switch,
/// `k_p (ẋ_d − ẋ) − k_v ẍ` with `ẍ = (F + F_ext)/m`, equals the impedance command's backward
/// difference `(F_k − F_{k−1})/T` (eq 2.13).
#[test]
fn command_rate_is_continuous_in_the_ideal_case() {
    let s = MassSetup::ideal(1300.0);
    let laws = s.laws();
    let (_, rows) = record(&s, ControllerKind::Hybrid { duty: 0.5 });
    let sw = switches(&rows);
    assert_eq!(sw.len(), 50);
    for &k in &sw {
        let r = &rows[k];
        let f_i = laws.impedance_force(r.x, r.v, r.measured, r.x_cmd, 0.0, 0.0);
        let rate = (f_i - rows[k - 1].effort) / s.sim.timing.sample_period;
        let Some(Command::Setpoint(sp)) = r.command else {
            panic!("sample {k}: no set-point")
        };
        let acc = (f_i - 1300.0 * r.x) / s.plant.mass;
        let slope = s.servo.kp * (sp.v - r.v) - s.servo.kv * acc;
        let tol =
            16.0 * f64::EPSILON * (s.servo.kp * (sp.v.abs() + r.v.abs()) + s.servo.kv * acc.abs())
                + 1e-9 * rate.abs();
        assert!(
            (slope - rate).abs() <= tol,
            "t = {:.3}: servo slope {slope} vs command rate {rate} (tol {tol:e})",
            r.t
        );
    }
}

proptest! {
    /// With the measured force equal to the model force −k_e x (no delay), x_0 = 0, m̂ = m and
    /// the impedance dynamics' exact Ḟ, the transfer is the thesis's S matrix (eq 2.14–2.15).
    #[test]
    fn transfer_equals_the_s_matrix(x in -1.0..1.0f64, v in -5.0..5.0f64, ke in 0.0..6000.0f64, m in 0.3..3.0f64) {
        let base = MassSetup::nominal(ke);
        let laws = MassLaws::new(m, base.target, base.servo, 1e-3);
        let g = base.target;
        let r = m / g.inertia;
        let f_ext = -ke * x;
        let f = laws.impedance_force(x, v, f_ext, 0.0, 0.0, 0.0);
        let acc = (f + f_ext) / m;
        let f_dot = (r - 1.0) * (-ke * v) - r * (g.damping * acc + g.stiffness * v);
        let (xd, vd) = laws.transfer_state(x, v, f_ext, f, f_dot);
        let want = s_matrix(m, &g, &base.servo, ke) * Vector2::new(x, v);
        let scale = x.abs() + v.abs() + 1e-3;
        prop_assert!((xd - want[0]).abs() <= 1e-12 * scale, "x_d {} vs S {}", xd, want[0]);
        prop_assert!((vd - want[1]).abs() <= 1e-12 * scale * (1.0 + ke / 1e3), "ẋ_d {} vs S {}", vd, want[1]);
    }
}

/// A policy whose answer changes at every call.
struct Wobble;

impl DutyPolicy for Wobble {
    fn duty(&mut self, t: f64, _features: &[f64]) -> f64 {
        (37.0 * t).sin().powi(2)
    }
}

/// The duty is asked once per period, at its first sample, quantised and held (MODEL §9).
#[test]
fn duty_is_quantised_and_held_over_each_period() {
    let s = MassSetup::nominal(700.0);
    let mut duties = Vec::new();
    let mut obs = FnObserver(|smp: &Sample<'_, MassPlant>| duties.push((smp.t, smp.duty)));
    let o = s.run_hybrid(Wobble, &mut obs);
    assert!(o.stable());
    let mut distinct = std::collections::BTreeSet::new();
    for (k, (t, d)) in duties[..1000].iter().enumerate() {
        let t0 = (k / 20) as f64 * 20.0 * 1e-3;
        let want = f64::from(quantize((37.0 * t0).sin().powi(2), 20)) / 20.0;
        assert_eq!(*d, want, "t = {t}: duty {d}, held value {want}");
        distinct.insert((d * 20.0).round() as i64);
    }
    assert!(
        distinct.len() > 5,
        "the policy's duty should vary: {distinct:?}"
    );
}
