//! `n = 0` and `n = 1` against independently built closed loops (MODEL §14).
//!
//! At `n = 0` the hybrid is pure impedance and at `n = 1` pure admittance (MODEL §9; the thesis's
//! reset at `n = 1` is not modelled, MODEL §16), so the period map is the sample map to the power
//! `P`. Here the sample map is built by hand, not from `Simulation::step`: RK4 applied to a linear
//! system `ż = A z` is `z ← R(hA) z` with `R(Z) = I + Z + Z²/2 + Z³/6 + Z⁴/24` (the servo's
//! first-order-hold set-point is made a state, `ẏ = w`, `ẇ = 0`, which RK4 integrates exactly);
//! the force delay is a shift register of plant-step samples; the admittance model is its
//! zero-order-hold discretisation from a matrix exponential. That equals the simulator's
//! arithmetic up to rounding, so `ρ(Φ) = ρ(M)^P` is checked to 1e-11 relative (measured: at most
//! 3e-13), and the dominant eigenvalue `λ(Φ) = μ^P` as a complex number.
//!
//! Without delay, the pure loops are also compared with the continuous-time closed loop, mapped
//! by `e^{λδ}`: that differs by the sampling (the 1 kHz zero-order hold of the impedance force,
//! the held force into the admittance model), so the tolerance there is the measured
//! discretisation error with a margin, stated at each check.

use impadm::mass::MassSetup;
use impadm::stability::{eigenvalues, period_map, setup_at, spectral_radius};
use nalgebra::{Complex, DMatrix};

fn setup(ke: f64, period: f64, delay: f64, model_mass: f64, cv: f64) -> MassSetup {
    let mut s = MassSetup::nominal(ke);
    s.plant.viscous = cv;
    s.plant.coulomb = 0.0;
    s.sim.sensor.noise = 0.0;
    s.model_mass = model_mass;
    setup_at(&s, period, delay, ke).unwrap()
}

/// `R(hA)`: one classic RK4 step of `ż = A z`.
fn rk4_matrix(a: &DMatrix<f64>, h: f64) -> DMatrix<f64> {
    let n = a.nrows();
    let z = a * h;
    let z2 = &z * &z;
    let z3 = &z2 * &z;
    let z4 = &z3 * &z;
    DMatrix::identity(n, n) + &z + z2 / 2.0 + z3 / 6.0 + z4 / 24.0
}

/// The substep map on `[plant (np) | force history f_1..f_d | held inputs]`: plant and inputs
/// by RK4 of the square continuous system `a` on `[plant | inputs]`, the history shifted with
/// `f_1 ← −k_e x`.
fn substep(a: &DMatrix<f64>, np: usize, d: usize, ke: f64, h: f64) -> DMatrix<f64> {
    let nu = a.nrows() - np;
    let r = rk4_matrix(a, h);
    let mut e = DMatrix::zeros(np + d + nu, np + d + nu);
    let idx = |i: usize| if i < np { i } else { i + d }; // plant/input index → full index
    for i in 0..np + nu {
        for j in 0..np + nu {
            e[(idx(i), idx(j))] = r[(i, j)];
        }
    }
    if d > 0 {
        e[(np, 0)] = -ke;
        for j in 1..d {
            e[(np + j, np + j - 1)] = 1.0;
        }
    }
    e
}

/// The measured force at a sample, as a row on `[plant | f_1..f_d]`: `f_d`, or `−k_e x`.
fn measurement(np: usize, d: usize, ke: f64) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(1, np + d);
    if d == 0 {
        m[(0, 0)] = -ke;
    } else {
        m[(0, np + d - 1)] = 1.0;
    }
    m
}

/// Whole plant steps of delay.
fn delay_steps(s: &MassSetup) -> usize {
    (s.sim.sensor.delay / s.sim.timing.plant_step()).round() as usize
}

/// The impedance loop's sample map on `[x, ẋ | f_1..f_d]` (eq 2.5 with `m̂`, `x_0 = 0`).
fn impedance_sample_map(s: &MassSetup) -> DMatrix<f64> {
    let ke = s.stiffness.at(0.0);
    let (m, cv) = (s.plant.mass, s.plant.viscous);
    let g = s.target;
    let r = s.model_mass / g.inertia;
    let d = delay_steps(s);
    let h = s.sim.timing.plant_step();
    // Plant [x, v] with the held force F as a constant state: v̇ = (F − k_e x − c_v v)/m.
    #[rustfmt::skip]
    let a = DMatrix::from_row_slice(3, 3, &[
        0.0, 1.0, 0.0,
        -ke / m, -cv / m, 1.0 / m,
        0.0, 0.0, 0.0,
    ]);
    let e = substep(&a, 2, d, ke, h);
    let mut lift = DMatrix::<f64>::zeros(3 + d, 2 + d);
    lift.view_mut((0, 0), (2 + d, 2 + d)).fill_with_identity();
    // F = (r − 1) F̃ − r (D_d ẋ + K_d x).
    let mut law = measurement(2, d, ke) * (r - 1.0);
    law[(0, 0)] -= r * g.stiffness;
    law[(0, 1)] -= r * g.damping;
    lift.view_mut((2 + d, 0), (1, 2 + d)).copy_from(&law);
    let mut drop = DMatrix::<f64>::zeros(2 + d, 3 + d);
    drop.view_mut((0, 0), (2 + d, 2 + d)).fill_with_identity();
    drop * e.pow(s.sim.timing.substeps) * lift
}

/// The admittance loop's sample map on `[x, ẋ | f_1..f_d | e, ė]`, `e = x_d − x_0`, `x_0 = 0`:
/// the substeps carry the set-point in the `e, ė` slots, whose rows the model update replaces.
fn admittance_sample_map(s: &MassSetup) -> DMatrix<f64> {
    let ke = s.stiffness.at(0.0);
    let (m, cv) = (s.plant.mass, s.plant.viscous);
    let (kp, kv) = (s.servo.kp, s.servo.kv);
    let g = s.target;
    let d = delay_steps(s);
    let t = s.sim.timing.sample_period;
    // Plant [x, v] and the first-order-hold set-point [y, w] (ẏ = w, ẇ = 0), which starts each
    // sample at [e, ė]: the state's own e, ė slots, so no lift is needed.
    #[rustfmt::skip]
    let a = DMatrix::from_row_slice(4, 4, &[
        0.0, 1.0, 0.0, 0.0,
        -(kp + ke) / m, -(kv + cv) / m, kp / m, 0.0,
        0.0, 0.0, 0.0, 1.0,
        0.0, 0.0, 0.0, 0.0,
    ]);
    let mut map = substep(&a, 2, d, ke, s.sim.timing.plant_step()).pow(s.sim.timing.substeps);
    // Model: M_d ë + D_d ė + K_d e = F̃, exact ZOH over T.
    #[rustfmt::skip]
    let aug = DMatrix::from_row_slice(3, 3, &[
        0.0, 1.0, 0.0,
        -g.stiffness / g.inertia, -g.damping / g.inertia, 1.0 / g.inertia,
        0.0, 0.0, 0.0,
    ]) * t;
    let ex = aug.exp();
    let meas = measurement(2, d, ke);
    for row in 0..2 {
        let r = 2 + d + row;
        map.row_mut(r).fill(0.0);
        map[(r, 2 + d)] = ex[(row, 0)];
        map[(r, 3 + d)] = ex[(row, 1)];
        for j in 0..2 + d {
            map[(r, j)] += ex[(row, 2)] * meas[(0, j)];
        }
    }
    map
}

/// The eigenvalue of largest modulus, taken in the upper half plane.
fn dominant(ev: &[Complex<f64>]) -> Complex<f64> {
    let l = ev
        .iter()
        .copied()
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))
        .unwrap();
    if l.im < 0.0 { l.conj() } else { l }
}

fn check_against_sample_map(s: &MassSetup, duty: f64, m: &DMatrix<f64>, what: &str) {
    let p = s.sim.timing.period_samples;
    let map = period_map(s, duty).unwrap();
    let rho = map.spectral_radius();
    let rho_hand = spectral_radius(m).powi(p as i32);
    let lam = dominant(&map.eigenvalues());
    let mu = dominant(&eigenvalues(m)).powu(p);
    let mu = if mu.im < 0.0 { mu.conj() } else { mu };
    let ke = s.stiffness.at(0.0);
    let ctx = format!(
        "{what}: k_e {ke}, δ {}, T_d {}, m̂ {}, c_v {}",
        s.sim.timing.switching_period(),
        s.sim.sensor.delay,
        s.model_mass,
        s.plant.viscous
    );
    assert!(
        (rho / rho_hand - 1.0).abs() < 1e-11,
        "{ctx}: ρ(Φ) = {rho}, ρ(M)^P = {rho_hand}"
    );
    assert!(
        (lam - mu).norm() < 1e-11 * rho,
        "{ctx}: λ(Φ) = {lam}, μ^P = {mu}"
    );
}

const STIFFNESSES: [f64; 5] = [10.0, 1300.0, 3200.0, 5000.0, 12000.0];

#[test]
fn pure_impedance_map_is_the_hand_built_rk4_loop_to_the_p() {
    for ke in STIFFNESSES {
        for (period, delay) in [(0.02, 0.0), (0.02, 2e-3), (0.005, 3e-3), (0.04, 2e-3)] {
            // m̂ = M_d has no force feedback; m̂ = 0.6 kg feeds the delayed force back.
            for (mh, cv) in [(0.8, 0.0), (0.6, 0.0), (0.6, 1.0)] {
                let s = setup(ke, period, delay, mh, cv);
                check_against_sample_map(&s, 0.0, &impedance_sample_map(&s), "impedance");
            }
        }
    }
}

#[test]
fn pure_admittance_map_is_the_hand_built_rk4_loop_to_the_p() {
    for ke in STIFFNESSES {
        for (period, delay) in [(0.02, 0.0), (0.02, 2e-3), (0.005, 3e-3), (0.04, 2e-3)] {
            for cv in [0.0, 1.0] {
                let s = setup(ke, period, delay, 0.8, cv);
                check_against_sample_map(&s, 1.0, &admittance_sample_map(&s), "admittance");
            }
        }
    }
}

/// `ρ(e^{A δ})` for a continuous-time closed-loop matrix `A`.
fn continuous_rho(a: &DMatrix<f64>, delta: f64) -> f64 {
    spectral_radius(&(a * delta).exp())
}

#[test]
fn without_delay_the_pure_loops_are_the_continuous_loops_up_to_sampling() {
    let mut worst = (0.0f64, 0.0f64);
    for ke in STIFFNESSES {
        let s = setup(ke, 0.02, 0.0, 0.8, 0.0);
        let (m, g) = (s.plant.mass, s.target);
        let r = s.model_mass / g.inertia;
        // Impedance: m ẍ + r D_d ẋ + r (K_d + k_e) x = 0 (eq 2.5 with m̂ on the mass m).
        let ai = DMatrix::from_row_slice(
            2,
            2,
            &[0.0, 1.0, -r * (g.stiffness + ke) / m, -r * g.damping / m],
        );
        // Admittance: the servo on the mass and the model driven by the contact force.
        let (kp, kv) = (s.servo.kp, s.servo.kv);
        #[rustfmt::skip]
        let aa = DMatrix::from_row_slice(4, 4, &[
            0.0, 1.0, 0.0, 0.0,
            -(kp + ke) / m, -kv / m, kp / m, 0.0,
            0.0, 0.0, 0.0, 1.0,
            -ke / g.inertia, 0.0, -g.stiffness / g.inertia, -g.damping / g.inertia,
        ]);
        let di = (period_map(&s, 0.0).unwrap().spectral_radius() / continuous_rho(&ai, 0.02) - 1.0)
            .abs();
        let da = (period_map(&s, 1.0).unwrap().spectral_radius() / continuous_rho(&aa, 0.02) - 1.0)
            .abs();
        worst = (worst.0.max(di), worst.1.max(da));
        // Impedance: with m̂ = M_d the law has no force feedback, and the held PD force
        // (K_d = 100 N/m) barely differs from the continuous law: measured ≤ 2.9e-4 relative.
        assert!(
            di < 1e-3,
            "impedance, k_e {ke}: relative ρ difference {di:e}"
        );
        // Admittance: the model integrates the force held over 1 ms and drives a set-point
        // through a first-order hold; the difference grows about linearly with k_e: measured
        // 6e-5 at 10 N/m, 0.8 % at 1300, 3.1 % at 5000, 7.4 % at 12000 N/m (≈ 6e-6 · k_e).
        let tol = 1e-3 + 1e-5 * ke;
        assert!(
            da < tol,
            "admittance, k_e {ke}: relative ρ difference {da:e} > {tol:e}"
        );
    }
    eprintln!(
        "worst relative ρ differences: impedance {:e}, admittance {:e}",
        worst.0, worst.1
    );
}
