//! The thesis's own period map (eq 4.6): continuous time, no delay, no sampling.
//!
//! `Φ_4.6 = S_ia e^{A_a nδ} S_ai e^{A_i (1−n)δ}` on `X_i = (x, ẋ)`, with `A_i`, `A_a` of eq 2.10,
//! `S_ai = [I; S]` (eq 2.14, `S` of eq 2.15) and `S_ia = [I O]` (eq 2.16); the input terms of
//! eq 4.6 vanish for `x_0 = 0`. An independent model next to the exact map of the simulator: it
//! shows what the force delay, the 1 kHz sampling with its holds, the model-mass error in the
//! impedance phase and the measured (backward-difference) transfer change — and, at `n = 1`,
//! the reset the thesis's model has and the simulator does not (MODEL §9, §16).

use super::eigen::spectral_radius;
use super::period::linear_setup;
use crate::error::ParamError;
use crate::mass::{MassSetup, s_matrix};
use crate::policy::quantize;
use nalgebra::{DMatrix, Matrix2, Matrix2x4, Matrix4, Matrix4x2};

/// `A_i` of eq 2.10, the ideal impedance dynamics
/// `M_d ẍ + D_d ẋ + (K_d + k_e) x = 0` (the impedance law with an exact model mass).
pub fn impedance_matrix(setup: &MassSetup, ke: f64) -> Matrix2<f64> {
    let g = &setup.target;
    Matrix2::new(
        0.0,
        1.0,
        -(g.stiffness + ke) / g.inertia,
        -g.damping / g.inertia,
    )
}

/// `A_a` of eq 2.10 on `X_a = (x, ẋ, x_d, ẋ_d)`: the mass `m` under the PD servo
/// `k_p (x_d − x) − k_v ẋ` against the spring, and the admittance model
/// `M_d ẍ_d + D_d ẋ_d + K_d x_d = −k_e x` driven by the (undelayed) contact force.
pub fn admittance_matrix(setup: &MassSetup, ke: f64) -> Matrix4<f64> {
    let m = setup.plant.mass;
    let (kp, kv) = (setup.servo.kp, setup.servo.kv);
    let g = &setup.target;
    let (md, dd, kd) = (g.inertia, g.damping, g.stiffness);
    #[rustfmt::skip]
    let a = Matrix4::new(
        0.0,          1.0,      0.0,      0.0,
        -(kp + ke) / m, -kv / m, kp / m,  0.0,
        0.0,          0.0,      0.0,      1.0,
        -ke / md,     0.0,      -kd / md, -dd / md,
    );
    a
}

/// `Φ_4.6` for `setup`'s stiffness and period at duty `duty` (quantised to the same `1/P` grid
/// as the exact map).
///
/// **Decision**: the thesis writes one mass `m`. Here each `m` is the mass its term describes:
/// the plant's true `m` in `A_a` (the mass under the servo), the controllers' `m̂` in `S` (the
/// transfer as the controller computes it, eq 2.12–2.13 with `m̂`, as [`MassLaws`] does). `A_i`
/// is the ideal impedance dynamics as printed, i.e. it assumes `m̂ = m`; for `m̂ ≠ m` that is
/// one of the differences to the exact map. Viscous friction and the delay do not enter.
///
/// [`MassLaws`]: crate::mass::MassLaws
pub fn continuous_model_map(setup: &MassSetup, duty: f64) -> Result<Matrix2<f64>, ParamError> {
    if !(0.0..=1.0).contains(&duty) {
        return Err(ParamError::new(
            "controller.duty",
            duty,
            "must lie in [0, 1]",
        ));
    }
    let lin = linear_setup(setup)?;
    let ke = lin.stiffness.at(0.0);
    let timing = lin.sim.timing;
    let p = timing.period_samples;
    let n = f64::from(quantize(duty, p)) / f64::from(p);
    let delta = timing.switching_period();
    let s = s_matrix(lin.model_mass, &lin.target, &lin.servo, ke);
    let mut s_ai = Matrix4x2::<f64>::zeros();
    s_ai.fixed_view_mut::<2, 2>(0, 0)
        .copy_from(&Matrix2::identity());
    s_ai.fixed_view_mut::<2, 2>(2, 0).copy_from(&s);
    let mut s_ia = Matrix2x4::<f64>::zeros();
    s_ia.fixed_view_mut::<2, 2>(0, 0)
        .copy_from(&Matrix2::identity());
    let e_i = (impedance_matrix(&lin, ke) * ((1.0 - n) * delta)).exp();
    let e_a = (admittance_matrix(&lin, ke) * (n * delta)).exp();
    Ok(s_ia * e_a * s_ai * e_i)
}

/// `ρ(Φ_4.6)` (see [`continuous_model_map`]).
pub fn continuous_model_radius(setup: &MassSetup, duty: f64) -> Result<f64, ParamError> {
    let phi = continuous_model_map(setup, duty)?;
    Ok(spectral_radius(&DMatrix::from_column_slice(
        2,
        2,
        phi.as_slice(),
    )))
}
