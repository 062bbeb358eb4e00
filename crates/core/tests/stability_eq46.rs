//! The thesis's period map (eq 4.6) as an independent model.
//!
//! Its pieces are checked against references that need no simulation: `S` (eq 2.15) is the
//! implemented transfer (eq 2.12–2.13 with `m̂`) with the force rate taken along the ideal
//! impedance dynamics; at `n = 0` the map is the flow of `A_i`, whose decay per period is
//! `e^{−D_d δ / 2M_d}` for any underdamped `k_e`. Against the exact map, without delay and without
//! model error (`m̂ = m`), only the digital implementation differs: at `n = 0` by the sampled
//! force feedback (≤ 1.2 % up to 8000 N/m, measured); with the nominal `m̂ = 0.8 kg ≠ m` the
//! exact map decays like `e^{−D_d δ / 2m}` instead, the model error that eq 4.6 does not see.

use impadm::mass::{MassSetup, s_matrix};
use impadm::stability::{continuous_model_map, continuous_model_radius, period_map, setup_at};
use nalgebra::Vector2;

fn base() -> MassSetup {
    let mut s = MassSetup::nominal(1000.0);
    s.plant.viscous = 0.0;
    s.plant.coulomb = 0.0;
    s.sim.sensor.noise = 0.0;
    s
}

#[test]
fn s_matrix_is_the_implemented_transfer_with_the_ideal_force_rate() {
    for mh in [0.8, 0.6, 1.0] {
        let mut s = base();
        s.model_mass = mh;
        let laws = s.laws();
        let g = s.target;
        let r = mh / g.inertia;
        for ke in [10.0, 1300.0, 5000.0] {
            for (x, v) in [(0.01, 0.0), (0.0, -0.3), (0.2, 1.5)] {
                let f_ext = -ke * x;
                let f = laws.impedance_force(x, v, f_ext, 0.0, 0.0, 0.0);
                // The acceleration the controller believes, (F + F_ext)/m̂, and Ḟ along it.
                let a = (f + f_ext) / mh;
                let f_dot = (r - 1.0) * (-ke * v) - r * (g.damping * a + g.stiffness * v);
                let (xd, vd) = laws.transfer_state(x, v, f_ext, f, f_dot);
                let want = s_matrix(mh, &g, &s.servo, ke) * Vector2::new(x, v);
                let err = (Vector2::new(xd, vd) - want).amax();
                assert!(
                    err <= 1e-12 * (1.0 + want.amax()),
                    "m̂ {mh}, k_e {ke}, (x, ẋ) = ({x}, {v}): transfer ({xd}, {vd}), S z = {want:?}"
                );
            }
        }
    }
}

#[test]
fn eq46_at_n0_decays_at_the_desired_damping() {
    let g = base().target;
    for period in [0.005, 0.02, 0.04] {
        let want = (-g.damping * period / (2.0 * g.inertia)).exp();
        for ke in [0.0, 10.0, 3200.0, 20000.0] {
            let s = setup_at(&base(), period, 0.0, ke).unwrap();
            let rho = continuous_model_radius(&s, 0.0).unwrap();
            assert!(
                (rho / want - 1.0).abs() < 1e-12,
                "δ {period}, k_e {ke}: ρ {rho}, e^(-D_d δ/2M_d) = {want}"
            );
            // Pure impedance: no transfer is involved, the map is e^{A_i δ} itself.
            let phi = continuous_model_map(&s, 0.0).unwrap();
            let det = phi.determinant();
            assert!((det / (want * want) - 1.0).abs() < 1e-12, "det {det}");
        }
    }
}

#[test]
fn without_delay_and_model_error_eq46_is_the_exact_pure_impedance_up_to_sampling() {
    for ke in [10.0, 1300.0, 3200.0, 5000.0, 8000.0] {
        let mut s = setup_at(&base(), 0.02, 0.0, ke).unwrap();
        s.model_mass = s.plant.mass;
        let exact = period_map(&s, 0.0).unwrap().spectral_radius();
        let model = continuous_model_radius(&s, 0.0).unwrap();
        // The sampled force feedback ((m̂/M_d − 1) F̃, held 1 ms): measured 5e-4 relative at
        // 10 N/m to 1.0 % at 8000 N/m.
        let d = (exact / model - 1.0).abs();
        assert!(d < 0.012, "k_e {ke}: exact {exact}, eq 4.6 {model}");
    }
    // With the nominal m̂ = 0.8 kg = M_d the impedance law has no force feedback, and the exact
    // map decays like the true mass: e^{−D_d δ / 2m} = 0.8821 per 20 ms, eq 4.6 0.8551.
    let s = setup_at(&base(), 0.02, 2e-3, 3200.0).unwrap();
    let want = (-s.target.damping * 0.02 / (2.0 * s.plant.mass)).exp();
    let exact = period_map(&s, 0.0).unwrap().spectral_radius();
    assert!((exact / want - 1.0).abs() < 1e-3, "exact {exact} vs {want}");
}
