//! The arm's linearised `n = 0` and `n = 1` period maps against closed loops linearised by hand
//! (MODEL §5, §14).
//!
//! Where the initial configuration at rest is an exact equilibrium — gravity off with the
//! thesis's model error (`M̂ = 0.8 M`, `m̂ = 0.9 m`, `Ĵ = 0.8 J`), or gravity on with an exact
//! model — the closed loop's linearisation about it is derived here from the thesis's
//! equations (3.2, 3.4, 3.7, 3.12, 3.16, 3.20), not from the crate's dynamics code:
//!
//! * plant: `M_0 δq̈ = δτ − k_e J_0ᵀ n̂ n̂ᵀ J_0 δq − c_v δq̇ − G_q δq` (Coriolis is quadratic in
//!   `q̇` and `J̇ q̇` too, so both vanish to first order at rest);
//! * impedance (computed torque with the model, `M_d, D_d, K_d` isotropic):
//!   `δτ = M̂_0 (−(K_d/M_d) δq − (D_d/M_d) δq̇ + J_0⁻¹ δF̃ / M_d) + Ĝ_q δq − J_0ᵀ δF̃`;
//! * admittance: set-point `δq_d = J_0⁻¹ δε`, `δq̇_d = J_0⁻¹ δε̇` (the inverse kinematics'
//!   derivative), servo `δτ = k_p (δq_d(t) − δq) − k_v δq̇ + Ĝ_q δq` with the first-order hold,
//!   the model `M_d ε̈ + D_d ε̇ + K_d ε = F̃` by its exact zero-order-hold discretisation (a matrix
//!   exponential);
//! * the sensor: `δF = −k_e n̂ n̂ᵀ J_0 δq` delayed by a shift register of plant steps.
//!
//! The sample map is RK4 of that linear system, `R(hA)`, which is exactly the Jacobian of the
//! simulator's RK4 step about a rest point, so `ρ(Φ) = ρ(S)^P` up to the finite-difference error
//! of the linearisation: checked to 1e-9 relative, and the dominant eigenvalue as a complex
//! number (measured: at most 3.4e-10 impedance, 1e-10 admittance). A second test shows that the
//! result does not depend on the difference step over three decades (`η` from 1e-7 to 1e-4:
//! below 2e-8; the step's justification), a third that the fixed point is the initial
//! configuration in these cases.

use impadm::arm::{ArmParams, ArmSetup, JointFriction};
use impadm::stability::{
    LinearisationOptions, arm_period_map, arm_period_map_with, eigenvalues, setup_at,
    spectral_radius,
};
use nalgebra::{Complex, DMatrix, Matrix2, Vector2};

/// The thesis's arm at `k_e`, friction `c_v`, noise off, `δ`, `T_d`; `exact_model` with gravity
/// on, else the nominal model error with gravity off.
fn setup(ke: f64, period: f64, delay: f64, cv: f64, exact_model: bool) -> ArmSetup {
    let mut s = ArmSetup::nominal(ke);
    s.friction = JointFriction {
        viscous: cv,
        coulomb: 0.0,
    };
    s.sim.sensor.noise = 0.0;
    if exact_model {
        s.model = s.arm;
    } else {
        s.arm.gravity = 0.0;
        s.model = s.arm.scaled(0.8, 0.9, 0.8);
    }
    setup_at(&s, period, delay, ke).unwrap()
}

/// `M(q)` of eq 3.2.
fn inertia(p: &ArmParams, q: &Vector2<f64>) -> Matrix2<f64> {
    let (l1, l2) = (p.link_length_1, p.link_length_2);
    let c2 = q[1].cos();
    let m22 = (p.point_mass_2 + p.link_mass_2 / 3.0) * l2 * l2 + p.motor_inertia_2;
    let m12 = (p.point_mass_2 + p.link_mass_2 / 3.0) * l2 * l2
        + (p.point_mass_2 + p.link_mass_2 / 2.0) * l1 * l2 * c2;
    let m11 = (p.point_mass_1 + p.point_mass_2 + p.link_mass_1 / 3.0 + p.link_mass_2) * l1 * l1
        + (p.point_mass_2 + p.link_mass_2 / 3.0) * l2 * l2
        + (2.0 * p.point_mass_2 + p.link_mass_2) * l1 * l2 * c2
        + p.motor_inertia_1;
    Matrix2::new(m11, m12, m12, m22)
}

/// `∂G/∂q` of eq 3.4.
fn gravity_gradient(p: &ArmParams, q: &Vector2<f64>) -> Matrix2<f64> {
    let (l1, l2, g) = (p.link_length_1, p.link_length_2, p.gravity);
    let a = g * (p.point_mass_1 + p.point_mass_2 + p.link_mass_1 / 2.0 + p.link_mass_2) * l1;
    let b = g * (p.point_mass_2 + p.link_mass_2 / 2.0) * l2;
    let (s1, s12) = (q[0].sin(), (q[0] + q[1]).sin());
    Matrix2::new(-a * s1 - b * s12, -b * s12, -b * s12, -b * s12)
}

/// The Jacobian of eq 3.7.
fn jacobian(p: &ArmParams, q: &Vector2<f64>) -> Matrix2<f64> {
    let (l1, l2) = (p.link_length_1, p.link_length_2);
    let (s1, c1, s12, c12) = (
        q[0].sin(),
        q[0].cos(),
        (q[0] + q[1]).sin(),
        (q[0] + q[1]).cos(),
    );
    Matrix2::new(-l1 * s1 - l2 * s12, -l2 * s12, l1 * c1 + l2 * c12, l2 * c12)
}

/// The pieces of the linearisation at `q(0)`.
struct Lin {
    m0_inv: Matrix2<f64>,
    m0_model: Matrix2<f64>,
    j0: Matrix2<f64>,
    j0_inv: Matrix2<f64>,
    /// `∂F/∂q = −k_e n̂ n̂ᵀ J_0`.
    force_gain: Matrix2<f64>,
    /// `G_q` (plant) and `Ĝ_q` (model).
    g_plant: Matrix2<f64>,
    g_model: Matrix2<f64>,
}

fn lin(s: &ArmSetup) -> Lin {
    let q0 = s.initial;
    let ke = s.stiffness.at(0.0);
    let a = s.wall_angle;
    let n = Vector2::new(a.cos(), -a.sin());
    let j0 = jacobian(&s.arm, &q0);
    Lin {
        m0_inv: inertia(&s.arm, &q0).try_inverse().unwrap(),
        m0_model: inertia(&s.model, &q0),
        j0,
        j0_inv: j0.try_inverse().unwrap(),
        force_gain: -ke * n * n.transpose() * j0,
        g_plant: gravity_gradient(&s.arm, &q0),
        g_model: gravity_gradient(&s.model, &q0),
    }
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

fn put(m: &mut DMatrix<f64>, r: usize, c: usize, b: &Matrix2<f64>) {
    m.view_mut((r, c), (2, 2)).copy_from(b);
}

/// The substep map on `[δq, δq̇ (4) | f_1..f_d (2 each) | held inputs (nu)]`: plant and inputs
/// by RK4 of `a` on `[plant | inputs]`, the register shifted with `f_1 ← ∂F/∂q δq`.
fn substep(a: &DMatrix<f64>, d: usize, gain: &Matrix2<f64>, h: f64) -> DMatrix<f64> {
    let nu = a.nrows() - 4;
    let r = rk4_matrix(a, h);
    let dim = 4 + 2 * d + nu;
    let mut e = DMatrix::zeros(dim, dim);
    let idx = |i: usize| if i < 4 { i } else { i + 2 * d };
    for i in 0..4 + nu {
        for j in 0..4 + nu {
            e[(idx(i), idx(j))] = r[(i, j)];
        }
    }
    if d > 0 {
        put(&mut e, 4, 0, gain);
        for j in 1..d {
            put(&mut e, 4 + 2 * j, 4 + 2 * (j - 1), &Matrix2::identity());
        }
    }
    e
}

/// The measured force as a 2-row block on `[δq, δq̇ | f_1..f_d]`: `f_d`, or `∂F/∂q δq`.
fn measurement(d: usize, gain: &Matrix2<f64>) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(2, 4 + 2 * d);
    if d == 0 {
        put(&mut m, 0, 0, gain);
    } else {
        put(&mut m, 0, 4 + 2 * (d - 1), &Matrix2::identity());
    }
    m
}

fn delay_steps(s: &ArmSetup) -> usize {
    (s.sim.sensor.delay / s.sim.timing.plant_step()).round() as usize
}

/// The plant's linear part: `[δq̇; M_0⁻¹(−(k_e J_0ᵀ n̂ n̂ᵀ J_0 + G_q) δq − c_v δq̇)]` plus the
/// joint torque `extra_q δq + extra_v δq̇` of the drive that does not come from the inputs.
fn plant_rows(
    l: &Lin,
    cv: f64,
    extra_q: &Matrix2<f64>,
    extra_v: &Matrix2<f64>,
) -> (Matrix2<f64>, Matrix2<f64>) {
    let stiff = l.j0.transpose() * l.force_gain - l.g_plant + extra_q;
    let damp = -cv * Matrix2::identity() + extra_v;
    (l.m0_inv * stiff, l.m0_inv * damp)
}

/// The pure impedance loop's sample map on `[δq, δq̇ | f_1..f_d]`.
fn impedance_sample_map(s: &ArmSetup) -> DMatrix<f64> {
    let l = lin(s);
    let d = delay_steps(s);
    let g = s.target.normal;
    let (aq, av) = plant_rows(&l, s.friction.viscous, &Matrix2::zeros(), &Matrix2::zeros());
    // [δq, δq̇, τ]: τ held.
    let mut a = DMatrix::zeros(6, 6);
    put(&mut a, 0, 2, &Matrix2::identity());
    put(&mut a, 2, 0, &aq);
    put(&mut a, 2, 2, &av);
    put(&mut a, 2, 4, &l.m0_inv);
    let e = substep(&a, d, &l.force_gain, s.sim.timing.plant_step());
    // τ = K_q δq + K_v δq̇ + K_f F̃.
    let kq = l.m0_model * (-g.stiffness / g.inertia) + l.g_model;
    let kv = l.m0_model * (-g.damping / g.inertia);
    let kf = l.m0_model * l.j0_inv / g.inertia - l.j0.transpose();
    let n = 4 + 2 * d;
    let mut law = kf_times(&kf, &measurement(d, &l.force_gain));
    for r in 0..2 {
        for c in 0..2 {
            law[(r, c)] += kq[(r, c)];
            law[(r, 2 + c)] += kv[(r, c)];
        }
    }
    let mut lift = DMatrix::<f64>::zeros(n + 2, n);
    lift.view_mut((0, 0), (n, n)).fill_with_identity();
    lift.view_mut((n, 0), (2, n)).copy_from(&law);
    let mut drop = DMatrix::<f64>::zeros(n, n + 2);
    drop.view_mut((0, 0), (n, n)).fill_with_identity();
    drop * e.pow(s.sim.timing.substeps) * lift
}

fn kf_times(k: &Matrix2<f64>, m: &DMatrix<f64>) -> DMatrix<f64> {
    DMatrix::from_column_slice(2, 2, k.as_slice()) * m
}

/// The pure admittance loop's sample map on `[δq, δq̇ | f_1..f_d | ε, ε̇]` (base frame).
fn admittance_sample_map(s: &ArmSetup) -> DMatrix<f64> {
    let l = lin(s);
    let d = delay_steps(s);
    let g = s.target.normal;
    let (kp, kvs) = (s.servo.kp[0], s.servo.kv[0]);
    let servo_q = Matrix2::identity() * -kp + l.g_model;
    let servo_v = Matrix2::identity() * -kvs;
    let (aq, av) = plant_rows(&l, s.friction.viscous, &servo_q, &servo_v);
    // [δq, δq̇, y, w]: the set-point y with ẏ = w, ẇ = 0 (first-order hold), torque k_p y.
    let mut a = DMatrix::zeros(8, 8);
    put(&mut a, 0, 2, &Matrix2::identity());
    put(&mut a, 2, 0, &aq);
    put(&mut a, 2, 2, &av);
    put(&mut a, 2, 4, &(l.m0_inv * kp));
    put(&mut a, 4, 6, &Matrix2::identity());
    let e = substep(&a, d, &l.force_gain, s.sim.timing.plant_step()).pow(s.sim.timing.substeps);
    let n = 4 + 2 * d;
    // Lift: y = J_0⁻¹ ε, w = J_0⁻¹ ε̇.
    let mut lift = DMatrix::<f64>::zeros(n + 4, n + 4);
    lift.view_mut((0, 0), (n, n)).fill_with_identity();
    put(&mut lift, n, n, &l.j0_inv);
    put(&mut lift, n + 2, n + 2, &l.j0_inv);
    let moved = &e * lift;
    let mut map = DMatrix::<f64>::zeros(n + 4, n + 4);
    map.view_mut((0, 0), (n, n + 4))
        .copy_from(&moved.view((0, 0), (n, n + 4)));
    // Model: M_d ε̈ + D_d ε̇ + K_d ε = F̃ per axis, exact ZOH over T, F̃ measured at t_k.
    let t = s.sim.timing.sample_period;
    #[rustfmt::skip]
    let aug = DMatrix::from_row_slice(3, 3, &[
        0.0, 1.0, 0.0,
        -g.stiffness / g.inertia, -g.damping / g.inertia, 1.0 / g.inertia,
        0.0, 0.0, 0.0,
    ]) * t;
    let ex = aug.exp();
    let meas = measurement(d, &l.force_gain);
    for axis in 0..2 {
        for (row, slot) in [(0, n + axis), (1, n + 2 + axis)] {
            map[(slot, n + axis)] = ex[(row, 0)];
            map[(slot, n + 2 + axis)] = ex[(row, 1)];
            for j in 0..n {
                map[(slot, j)] += ex[(row, 2)] * meas[(axis, j)];
            }
        }
    }
    map
}

fn dominant(ev: &[Complex<f64>]) -> Complex<f64> {
    let l = ev
        .iter()
        .copied()
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))
        .unwrap();
    if l.im < 0.0 { l.conj() } else { l }
}

/// `(relative ρ difference, dominant-eigenvalue difference / ρ)` of the linearised map against
/// the hand-built sample map to the `P`.
fn compare(s: &ArmSetup, duty: f64, m: &DMatrix<f64>, opts: &LinearisationOptions) -> (f64, f64) {
    let p = s.sim.timing.period_samples;
    let map = arm_period_map_with(s, duty, opts).unwrap();
    let rho = map.spectral_radius();
    let rho_hand = spectral_radius(m).powi(p as i32);
    let lam = dominant(&map.map.eigenvalues());
    let mu = dominant(&eigenvalues(m)).powu(p);
    let mu = if mu.im < 0.0 { mu.conj() } else { mu };
    ((rho / rho_hand - 1.0).abs(), (lam - mu).norm() / rho)
}

const STIFFNESSES: [f64; 4] = [10.0, 1400.0, 3200.0, 8000.0];
const CASES: [(f64, f64, f64, bool); 5] = [
    // (δ, T_d, c_v, exact model)
    (0.02, 0.0, 0.0, false),
    (0.02, 2e-3, 0.0, false),
    (0.02, 2e-3, 4.0, false),
    (0.005, 3e-3, 0.0, false),
    (0.02, 2e-3, 4.0, true),
];

fn check_all(duty: f64, what: &str, hand: fn(&ArmSetup) -> DMatrix<f64>) {
    let mut worst = (0.0f64, 0.0f64);
    let mut lines = Vec::new();
    let mut ok = true;
    for ke in STIFFNESSES {
        for (period, delay, cv, exact) in CASES {
            let s = setup(ke, period, delay, cv, exact);
            let (dr, dl) = compare(&s, duty, &hand(&s), &LinearisationOptions::DEFAULT);
            worst = (worst.0.max(dr), worst.1.max(dl));
            ok &= dr < 1e-9 && dl < 1e-9;
            lines.push(format!(
                "{what}: k_e {ke}, δ {period}, T_d {delay}, c_v {cv}, exact model {exact}: \
                 relative ρ difference {dr:e}, eigenvalue difference {dl:e}"
            ));
        }
    }
    assert!(ok, "{}", lines.join("\n"));
    eprintln!(
        "{what}: worst relative ρ difference {:e}, eigenvalue {:e}",
        worst.0, worst.1
    );
}

#[test]
fn linearised_pure_impedance_is_the_hand_linearised_rk4_loop_to_the_p() {
    check_all(0.0, "impedance", impedance_sample_map);
}

#[test]
fn linearised_pure_admittance_is_the_hand_linearised_rk4_loop_to_the_p() {
    check_all(1.0, "admittance", admittance_sample_map);
}

#[test]
fn the_difference_step_does_not_matter_over_three_decades() {
    // Stiff contact with delay, where the force columns of Φ matter most.
    let mut table = Vec::new();
    let mut ok = true;
    for (duty, hand) in [
        (0.0, impedance_sample_map as fn(&ArmSetup) -> DMatrix<f64>),
        (1.0, admittance_sample_map),
    ] {
        let s = setup(8000.0, 0.02, 2e-3, 4.0, false);
        let m = hand(&s);
        for eta in [1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3] {
            let opts = LinearisationOptions {
                rel_step: eta,
                ..LinearisationOptions::DEFAULT
            };
            let (dr, _) = compare(&s, duty, &m, &opts);
            table.push(format!("n = {duty}, η = {eta:e}: {dr:e}"));
            // Insensitive over three decades; at the default step below 2e-10.
            if (1e-7..=1e-4).contains(&eta) {
                ok &= dr < 2e-8;
            }
            if (eta / LinearisationOptions::DEFAULT.rel_step - 1.0).abs() < 1e-9 {
                ok &= dr < 2e-10;
            }
        }
    }
    assert!(ok, "{}", table.join("\n"));
    eprintln!("{}", table.join("\n"));
}

#[test]
fn at_an_exact_equilibrium_the_fixed_point_is_the_initial_configuration() {
    for exact in [false, true] {
        for duty in [0.0, 0.5, 1.0] {
            let s = setup(3200.0, 0.02, 2e-3, 4.0, exact);
            let m = arm_period_map(&s, duty).unwrap();
            let z = &m.fixed_point.z;
            let dq = (z[0] - s.initial[0]).abs().max((z[1] - s.initial[1]).abs());
            assert!(
                m.fixed_point.converged && dq < 1e-12 && m.offset.0.abs() < 1e-12,
                "exact model {exact}, n {duty}: Δq {dq:e}, offset {:?}, {:?}",
                m.offset,
                m.fixed_point
            );
        }
    }
}
