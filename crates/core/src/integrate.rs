//! Integrators: classic RK4 for the plant and the reference, and the exact zero-order-hold
//! discretisation of a linear second-order model (the admittance model).

use crate::lin::Lin;
use nalgebra::{Matrix2, Matrix4, Vector2};

/// One classic fourth-order Runge–Kutta step of `ẋ = f(t, x)` from `t` to `t + h`.
#[inline(always)]
pub fn rk4<S: Lin>(f: impl Fn(f64, &S) -> S, t: f64, x: &S, h: f64) -> S {
    let half = 0.5 * h;
    let k1 = f(t, x);
    let k2 = f(t + half, &(*x + k1 * half));
    let k3 = f(t + half, &(*x + k2 * half));
    let k4 = f(t + h, &(*x + k3 * h));
    *x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
}

/// Exact discretisation of `M ë + D ė + K e = u(t)` over a step `T` for an input that is affine
/// in time over the step, `u(t) = u_0 + u_1 (t − t_k)`:
/// `[e, ė]_{k+1} = Φ [e, ė]_k + Γ_0 u_0 + Γ_1 u_1` with `Φ = e^{A T}`, `Γ_0 = ∫_0^T e^{A s} ds B`,
/// `Γ_1 = ∫_0^T e^{A (T − s)} B s ds`, `A = [[0, 1], [−K/M, −D/M]]`, `B = [0, 1/M]`.
/// With `u_1 = 0` it is the zero-order-hold discretisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Zoh2 {
    /// `Φ = e^{A T}`.
    pub phi: Matrix2<f64>,
    /// `Γ_0`, the response to a held input.
    pub gamma: Vector2<f64>,
    /// `Γ_1`, the response to a unit-slope input ramp.
    pub gamma_ramp: Vector2<f64>,
}

impl Zoh2 {
    /// Discretises `M ë + D ė + K e = u` over `step` seconds: the matrix exponential of the
    /// augmented system `[[A, B, 0], [0, 0, 1], [0, 0, 0]]`, computed once.
    pub fn new(m: f64, d: f64, k: f64, step: f64) -> Self {
        let aug = Matrix4::new(
            0.0,
            1.0,
            0.0,
            0.0, //
            -k / m,
            -d / m,
            1.0 / m,
            0.0, //
            0.0,
            0.0,
            0.0,
            1.0, //
            0.0,
            0.0,
            0.0,
            0.0,
        ) * step;
        let e = aug.exp();
        Self {
            phi: Matrix2::new(e[(0, 0)], e[(0, 1)], e[(1, 0)], e[(1, 1)]),
            gamma: Vector2::new(e[(0, 2)], e[(1, 2)]),
            gamma_ramp: Vector2::new(e[(0, 3)], e[(1, 3)]),
        }
    }

    /// Advances `(e, ė)` by one step with input `u` held.
    #[inline(always)]
    pub fn step(&self, e: f64, ed: f64, u: f64) -> (f64, f64) {
        self.step_ramp(e, ed, u, 0.0)
    }

    /// Advances `(e, ė)` by one step with input `u_0 + u_1 (t − t_k)`.
    #[inline(always)]
    pub fn step_ramp(&self, e: f64, ed: f64, u0: f64, u1: f64) -> (f64, f64) {
        let (p, g, r) = (&self.phi, &self.gamma, &self.gamma_ramp);
        (
            p[(0, 0)] * e + p[(0, 1)] * ed + g[0] * u0 + r[0] * u1,
            p[(1, 0)] * e + p[(1, 1)] * ed + g[1] * u0 + r[1] * u1,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_error_falls_sixteenfold_when_h_halves() {
        // ẍ = −ω² x, exact x = cos ωt.
        let w = 7.0;
        let f = |_t: f64, s: &Vector2<f64>| Vector2::new(s[1], -w * w * s[0]);
        let run = |n: usize| {
            let h = 1.0 / n as f64;
            let mut s = Vector2::new(1.0, 0.0);
            for i in 0..n {
                s = rk4(f, i as f64 * h, &s, h);
            }
            (s[0] - w.cos()).abs()
        };
        let (e1, e2) = (run(200), run(400));
        let ratio = e1 / e2;
        assert!(
            (14.0..18.0).contains(&ratio),
            "error ratio {ratio} (e1 = {e1:e}, e2 = {e2:e})"
        );
    }

    #[test]
    fn zoh_matches_fine_rk4_of_the_same_model() {
        let (m, d, k, step) = (0.8, 2.0 * 0.7 * (100.0f64 * 0.8).sqrt(), 100.0, 1e-3);
        let z = Zoh2::new(m, d, k, step);
        let u = 3.7;
        let f = |_t: f64, s: &Vector2<f64>| Vector2::new(s[1], (u - d * s[1] - k * s[0]) / m);
        let mut s = Vector2::new(0.01, -0.2);
        let n = 1000;
        for i in 0..n {
            s = rk4(f, i as f64 * step / n as f64, &s, step / n as f64);
        }
        let (e, ed) = z.step(0.01, -0.2, u);
        assert!(
            (e - s[0]).abs() < 1e-13 && (ed - s[1]).abs() < 1e-12,
            "zoh ({e}, {ed}) vs rk4 {s:?}"
        );
    }

    #[test]
    fn ramp_input_matches_fine_rk4() {
        let (m, d, k, step) = (0.8, 12.5, 100.0, 1e-3);
        let z = Zoh2::new(m, d, k, step);
        let (u0, u1) = (3.7, -250.0);
        let f =
            |t: f64, s: &Vector2<f64>| Vector2::new(s[1], (u0 + u1 * t - d * s[1] - k * s[0]) / m);
        let mut s = Vector2::new(0.01, -0.2);
        let n = 1000;
        for i in 0..n {
            s = rk4(f, i as f64 * step / n as f64, &s, step / n as f64);
        }
        let (e, ed) = z.step_ramp(0.01, -0.2, u0, u1);
        assert!(
            (e - s[0]).abs() < 1e-13 && (ed - s[1]).abs() < 1e-12,
            "({e}, {ed}) vs rk4 {s:?}"
        );
    }
}
