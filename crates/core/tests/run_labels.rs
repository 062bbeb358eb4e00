//! Run labels on real runs (the error envelope of `crate::label`), and the reference fault: a
//! run inside the divergence bound is not necessarily settled, and a reference that blows up is
//! not a stable run.

use impadm::control::{AdmittanceControl, ControllerKind, ImpedanceControl};
use impadm::mass::MassSetup;
use impadm::sim::Outcome;
use impadm::{Fault, RunLabel};

fn mass(ke: f64, kind: ControllerKind) -> Outcome {
    let mut s = MassSetup::nominal(ke);
    s.sim.seed = 1;
    s.run(kind).unwrap()
}

#[test]
fn mass_admittance_at_5000_stays_in_the_bound_but_is_not_converged() {
    // Fig 6.16: the error grows from millimetres to ~0.4 m within 1 s; the 10 m bound holds.
    let o = mass(5000.0, ControllerKind::Admittance);
    assert!(o.stable(), "{o:?}");
    assert!(o.max_abs_error > 0.1, "{o:?}");
    assert!(!o.settled(), "{o:?}");
    assert_eq!(o.label, RunLabel::Diverging, "{o:?}");
    assert!(o.envelope.growth_rate > 1.0, "{o:?}");
}

#[test]
fn mass_impedance_converges_at_1300_and_5000() {
    for ke in [1300.0, 5000.0] {
        let o = mass(ke, ControllerKind::Impedance);
        assert_eq!(o.label, RunLabel::Converged, "k_e {ke}: {o:?}");
        assert!(o.settled(), "k_e {ke}: {o:?}");
    }
}

#[test]
fn mass_admittance_at_3200_with_friction_and_noise_keeps_oscillating() {
    // ρ = 0.9975 per 20 ms (docs/stability.md): barely damped, a sustained oscillation of ~1.4 cm.
    let o = mass(3200.0, ControllerKind::Admittance);
    assert!(o.stable(), "{o:?}");
    assert!(
        matches!(o.label, RunLabel::Oscillating | RunLabel::Diverging),
        "{o:?}"
    );
    assert!(o.envelope.amplitude > 5e-3, "{o:?}");
}

#[test]
fn soft_contact_runs_converge_despite_slow_offsets() {
    // At 10 N/m the error is a slow one-signed offset of millimetres at t = 1 s.
    for kind in [
        ControllerKind::Impedance,
        ControllerKind::Hybrid { duty: 0.4 },
        ControllerKind::Admittance,
    ] {
        let o = mass(10.0, kind);
        assert_eq!(o.label, RunLabel::Converged, "{kind:?}: {o:?}");
    }
}

#[test]
fn arm_admittance_at_3200_decays_and_counts_as_converged() {
    let s = impadm::arm::ArmSetup::nominal(3200.0);
    let o = s.run(ControllerKind::Admittance).unwrap();
    assert_eq!(o.label, RunLabel::Converged, "{o:?}");
    assert!(o.envelope.growth_rate < -0.5, "{o:?}");
}

/// The bug report: `[target] damping = 3e4` on the mass at 1300 N/m.
fn overdamped_target() -> MassSetup {
    let mut s = MassSetup::nominal(1300.0);
    s.target.damping = 3e4;
    s
}

#[test]
fn a_target_the_reference_cannot_resolve_is_refused_naming_the_damping() {
    let e = overdamped_target().validate().unwrap_err();
    assert_eq!(e.field, "target.damping", "{e}");
    assert!(e.to_string().starts_with("target.damping = 30000: "), "{e}");
    assert!(overdamped_target().run(ControllerKind::Admittance).is_err());
    // The nominal target at the stiffest environment scanned anywhere passes.
    let mut ok = MassSetup::nominal(25_000.0);
    ok.validate().unwrap();
    // The limit is h · rate ≤ 2: with h = 1e-4 s and M_d = 0.8 kg, D_d = 15 999 passes, 16 001
    // does not.
    ok.stiffness = impadm::profile::Stiffness::Constant(1300.0);
    ok.target.damping = 15_999.0;
    ok.validate().unwrap();
    ok.target.damping = 16_001.0;
    assert_eq!(ok.validate().unwrap_err().field, "target.damping");
}

#[test]
fn a_tiny_arm_inertia_is_refused_naming_the_inertia() {
    let mut s = impadm::arm::ArmSetup::nominal(3200.0);
    let t = impadm::target::TargetImpedance::with_damping_ratio(8e-8, 100.0, 0.7);
    s.target = impadm::arm::ArmTarget::isotropic(t);
    let e = s.validate().unwrap_err();
    assert_eq!(e.field, "target.normal.inertia", "{e}");
}

#[test]
fn a_diverging_reference_ends_the_run_with_a_reference_fault_not_a_nan_cost() {
    // Bypassing validation: the reference blows up (1.2e4 m at 2 ms) while the plant stays put.
    let s = overdamped_target();
    for run in [
        |s: &MassSetup| s.run_with(&mut AdmittanceControl::new(s.laws()), &mut ()),
        |s: &MassSetup| s.run_with(&mut ImpedanceControl::new(s.laws()), &mut ()),
    ] {
        let o = run(&s);
        assert_eq!(o.cost, None, "{o:?}");
        assert!(!o.stable(), "{o:?}");
        assert_eq!(o.label, RunLabel::Diverged, "{o:?}");
        let Some(Fault::Reference { time, position }) = o.fault else {
            panic!("not a reference fault: {o:?}")
        };
        assert!(
            time < 0.01 && (position.is_nan() || position.abs() > 10.0),
            "{o:?}"
        );
        assert!(o.fault.unwrap().to_string().contains("reference"), "{o:?}");
        assert!(o.max_abs_error.is_finite(), "{o:?}");
    }
}
