//! The grid helpers: pure, in a fixed row order, bit-identical on any thread count, and
//! `max_stable_duty` means what it says.

#![allow(clippy::float_cmp)] // bit-for-bit comparisons are the point

use impadm::mass::MassSetup;
use impadm::profile::Stiffness;
use impadm::stability::{
    Duties, continuous_model_radius, max_stable_duty, period_map, rho_grid, setup_at,
};

fn base() -> MassSetup {
    let mut s = MassSetup::nominal(1000.0);
    s.plant.viscous = 0.0;
    s.plant.coulomb = 0.0;
    s.sim.sensor.noise = 0.0;
    s
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn grid_is_bit_identical_on_one_and_two_threads_and_row_ordered() {
    let kes = [10.0, 3200.0, 8000.0];
    let periods = [0.01, 0.02];
    let delays = [0.0, 2.5e-3];
    let run = || rho_grid(&base(), &kes, Duties::Grid, &periods, &delays).unwrap();
    let one = in_pool(1, run);
    let two = in_pool(2, run);
    assert_eq!(one, two);
    // Period-major, then delay, stiffness, duty 0, 1/P, …, 1.
    let mut i = 0;
    for period in periods {
        let p = (period / 1e-3_f64).round() as u32;
        for delay in delays {
            for ke in kes {
                for a in 0..=p {
                    let r = one[i];
                    assert_eq!(
                        (r.period, r.delay, r.stiffness, r.duty),
                        (period, delay, ke, f64::from(a) / f64::from(p)),
                        "row {i}"
                    );
                    i += 1;
                }
            }
        }
    }
    assert_eq!(i, one.len());
    // Each row is the single-point computation.
    let r = one[one.len() - 3];
    let s = setup_at(&base(), r.period, r.delay, r.stiffness).unwrap();
    assert_eq!(
        r.rho_exact,
        period_map(&s, r.duty).unwrap().spectral_radius()
    );
    assert_eq!(r.rho_eq46, continuous_model_radius(&s, r.duty).unwrap());
}

#[test]
fn listed_duties_are_quantised_to_the_period_grid() {
    let rows = rho_grid(
        &base(),
        &[1300.0],
        Duties::List(&[0.61, 0.33, 1.0]),
        &[0.02, 0.005],
        &[2e-3],
    )
    .unwrap();
    let duties: Vec<f64> = rows.iter().map(|r| r.duty).collect();
    assert_eq!(duties, [0.6, 0.35, 1.0, 0.6, 0.4, 1.0]);
}

#[test]
fn max_stable_duty_is_the_top_of_the_stable_run_from_impedance() {
    let s = setup_at(&base(), 0.02, 2e-3, 1000.0).unwrap();
    let kes = [10.0, 3200.0, 5000.0, 12000.0];
    let limits = max_stable_duty(&s, &kes).unwrap();
    let rows = rho_grid(&s, &kes, Duties::Grid, &[0.02], &[2e-3]).unwrap();
    for (c, lim) in rows.chunks(21).zip(&limits) {
        let expect = c
            .iter()
            .take_while(|r| r.rho_exact < 1.0)
            .last()
            .map(|r| r.duty);
        assert_eq!(*lim, expect, "k_e {}", c[0].stiffness);
    }
    // Measured, δ = 20 ms, T_d = 2 ms: all duties up to 3200 N/m; 0.6 at 5000, 0.25 at 12000.
    assert_eq!(limits, [Some(1.0), Some(1.0), Some(0.6), Some(0.25)]);
}

#[test]
fn invalid_inputs_are_parameter_errors() {
    let s = base();
    let e = period_map(&s, 1.5).unwrap_err();
    assert_eq!(e.field, "controller.duty");
    let mut varying = s.clone();
    varying.stiffness = Stiffness::Ramp {
        from: 10.0,
        to: 1000.0,
        start: 0.1,
        end: 0.5,
    };
    let e = period_map(&varying, 0.5).unwrap_err();
    assert_eq!(e.field, "environment.stiffness", "{e}");
    let e = continuous_model_radius(&varying, 0.5).unwrap_err();
    assert_eq!(e.field, "environment.stiffness", "{e}");
    let e = rho_grid(&s, &[100.0], Duties::Grid, &[0.0125], &[0.0]).unwrap_err();
    assert_eq!(e.field, "switching_period", "{e}");
    let e = rho_grid(&s, &[-1.0], Duties::Grid, &[0.02], &[0.0]).unwrap_err();
    assert!(e.field.ends_with("stiffness"), "{e}");
}
