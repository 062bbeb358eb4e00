//! Linearising a nonlinear map `z ↦ F(z)` about its fixed point, by differences.
//!
//! For a nonlinear closed loop (the arm) the period map is not linear; its stability about a
//! periodic steady state is decided by the Jacobian `∂F/∂z` at the map's fixed point
//! `z* = F(z*)`. Both come from evaluations of `F` alone (the simulator's own step), so the
//! analysis and the simulation cannot disagree:
//!
//! * [`fixed_point`] — Newton's method on `F(z) − z` with a forward-difference Jacobian, kept
//!   while it contracts (a chord method) and refreshed when it stops doing so. It converges to
//!   the fixed point whether that is stable or not (it needs only `1 ∉ spec(∂F/∂z)`), which a
//!   long simulation "until it settles" could not.
//! * [`central_jacobian`] — `(F(z + ε_j e_j) − F(z − ε_j e_j)) / 2ε_j` column by column.
//!
//! Every component `j` has a scale `s_j` (the size of a typical deviation in its unit) and the
//! difference step is `ε_j = η s_j`. Central differences have truncation error `O(η²)` (the map's
//! third derivative) and rounding error `O(u/η)` relative (`u` the rounding error of one
//! evaluation relative to the state's absolute size), so the total is smallest near
//! `η ≈ u^{1/3}`; see [`LinearisationOptions::DEFAULT`] for the value used and why.

use nalgebra::DMatrix;

/// How a map is linearised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearisationOptions {
    /// `η`, the relative difference step: component `j` is perturbed by `η s_j`.
    pub rel_step: f64,
    /// The fixed-point iteration stops when the scaled residual `max_j |F(z)_j − z_j| / s_j`
    /// falls below this.
    pub tolerance: f64,
    /// At most this many Newton steps (each one evaluation of `F`, plus `dim + 1` whenever the
    /// Jacobian is refreshed).
    pub max_iterations: u32,
}

impl LinearisationOptions {
    /// `η = 1e-5`, tolerance `1e-12`, at most 60 Newton steps.
    ///
    /// `η = 1e-5`: with the arm's scales ([`ArmCoordinates::scales`](super::ArmCoordinates::scales)) the
    /// central-difference Jacobian's spectral radius agrees with the linearisation built by
    /// hand to below 4e-10 relative (measured, `stability_arm_pure`, stiffness 10–8000 N/m,
    /// delays 0–3 ms). The error is `O(η²)` above (1e-8 at `η = 1e-4`, 1e-6 at 1e-3) and
    /// `O(1/η)` below (rounding: 4e-9 at 1e-7, 3e-8 at 1e-8); `η` from 1e-6 to 1e-5 is the
    /// flat bottom.
    pub const DEFAULT: LinearisationOptions = LinearisationOptions {
        rel_step: 1e-5,
        tolerance: 1e-12,
        max_iterations: 60,
    };
}

impl Default for LinearisationOptions {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The result of [`fixed_point`].
#[derive(Debug, Clone, PartialEq)]
pub struct FixedPoint {
    /// `z*`.
    pub z: Vec<f64>,
    /// `max_j |F(z*)_j − z*_j| / s_j` at the returned point.
    pub residual: f64,
    /// Newton steps taken.
    pub iterations: u32,
    /// Jacobians built (forward differences).
    pub jacobians: u32,
    /// Whether the scaled residual fell below the tolerance.
    pub converged: bool,
}

/// `max_j |v_j| / s_j`.
fn scaled_max(v: &[f64], scales: &[f64]) -> f64 {
    v.iter()
        .zip(scales)
        .map(|(a, s)| (a / s).abs())
        .fold(0.0, f64::max)
}

/// `∂F/∂z` at `z` by forward differences, given `fz = F(z)`.
pub fn forward_jacobian<F>(f: &mut F, z: &[f64], fz: &[f64], steps: &[f64]) -> DMatrix<f64>
where
    F: FnMut(&[f64], &mut [f64]),
{
    let n = z.len();
    let mut jac = DMatrix::zeros(n, n);
    let mut zp = z.to_vec();
    let mut out = vec![0.0; n];
    for j in 0..n {
        zp[j] = z[j] + steps[j];
        f(&zp, &mut out);
        let h = zp[j] - z[j];
        for i in 0..n {
            jac[(i, j)] = (out[i] - fz[i]) / h;
        }
        zp[j] = z[j];
    }
    jac
}

/// `∂F/∂z` at `z` by central differences with step `steps[j]` in component `j` (each divided
/// by the step actually represented, `(z_j + ε_j) − (z_j − ε_j)`).
pub fn central_jacobian<F>(f: &mut F, z: &[f64], steps: &[f64]) -> DMatrix<f64>
where
    F: FnMut(&[f64], &mut [f64]),
{
    let n = z.len();
    let mut jac = DMatrix::zeros(n, n);
    let mut zp = z.to_vec();
    let (mut up, mut down) = (vec![0.0; n], vec![0.0; n]);
    for j in 0..n {
        let (a, b) = (z[j] + steps[j], z[j] - steps[j]);
        zp[j] = a;
        f(&zp, &mut up);
        zp[j] = b;
        f(&zp, &mut down);
        zp[j] = z[j];
        let h = a - b;
        for i in 0..n {
            jac[(i, j)] = (up[i] - down[i]) / h;
        }
    }
    jac
}

/// The fixed point of `F` near `z0`: Newton's method on `F(z) − z`, with a forward-difference
/// Jacobian (steps `η s_j`) reused while each step is at most half the previous one and
/// rebuilt otherwise. Stops when the scaled residual `max_j |F(z)_j − z_j| / s_j` is below the
/// tolerance (`converged`), after `max_iterations` steps, or when `F` turns non-finite.
pub fn fixed_point<F>(
    f: &mut F,
    z0: &[f64],
    scales: &[f64],
    opts: &LinearisationOptions,
) -> FixedPoint
where
    F: FnMut(&[f64], &mut [f64]),
{
    let n = z0.len();
    let steps: Vec<f64> = scales.iter().map(|s| s * opts.rel_step).collect();
    let mut z = z0.to_vec();
    let mut fz = vec![0.0; n];
    f(&z, &mut fz);
    let mut lu = None;
    let (mut iterations, mut jacobians) = (0, 0);
    let mut last_step = f64::INFINITY;
    let mut converged = false;
    while fz.iter().all(|v| v.is_finite()) {
        let r: Vec<f64> = fz.iter().zip(&z).map(|(a, b)| a - b).collect();
        if scaled_max(&r, scales) < opts.tolerance {
            converged = true;
            break;
        }
        if iterations >= opts.max_iterations {
            break;
        }
        let fresh = lu.is_none();
        if fresh {
            let mut a = forward_jacobian(f, &z, &fz, &steps);
            for i in 0..n {
                a[(i, i)] -= 1.0;
            }
            lu = Some(a.lu());
            jacobians += 1;
        }
        let rhs = -nalgebra::DVector::from_vec(r);
        let Some(dz) = lu.as_ref().and_then(|l| l.solve(&rhs)) else {
            break;
        };
        let step = scaled_max(dz.as_slice(), scales);
        if !fresh && step > 0.5 * last_step {
            // Not contracting: rebuild the Jacobian here and retry from the same point.
            lu = None;
            continue;
        }
        for (zi, d) in z.iter_mut().zip(dz.iter()) {
            *zi += d;
        }
        iterations += 1;
        last_step = step;
        f(&z, &mut fz);
    }
    let diff: Vec<f64> = fz.iter().zip(&z).map(|(a, b)| a - b).collect();
    FixedPoint {
        residual: scaled_max(&diff, scales),
        z,
        iterations,
        jacobians,
        converged,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn newton_finds_an_unstable_fixed_point_and_the_jacobian_is_second_order() {
        // F(z) = (2 z0 + 0.1 sin z1 − 1, 0.5 z1 + 0.2 z0² ): an unstable direction (gain 2).
        let mut f = |z: &[f64], out: &mut [f64]| {
            out[0] = 2.0 * z[0] + 0.1 * z[1].sin() - 1.0;
            out[1] = 0.5 * z[1] + 0.2 * z[0] * z[0];
        };
        let opts = LinearisationOptions {
            tolerance: 1e-14,
            ..LinearisationOptions::DEFAULT
        };
        let p = fixed_point(&mut f, &[0.0, 0.0], &[1.0, 1.0], &opts);
        assert!(p.converged, "{p:?}");
        let mut out = [0.0; 2];
        f(&p.z, &mut out);
        let r = (out[0] - p.z[0]).abs().max((out[1] - p.z[1]).abs());
        assert!(r < 1e-14, "residual {r:e}, {p:?}");
        let j = central_jacobian(&mut f, &p.z, &[1e-5, 1e-5]);
        let exact = [2.0, 0.1 * p.z[1].cos(), 0.4 * p.z[0], 0.5];
        for (k, e) in exact.iter().enumerate() {
            let got = j[(k / 2, k % 2)];
            assert!((got - e).abs() < 1e-9, "entry {k}: {got} vs {e}");
        }
    }
}
