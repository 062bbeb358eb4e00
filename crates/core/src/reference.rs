//! The ideal reference trajectory (eq 2.19 / 5.5): the response the desired impedance would have
//! against the same environment, `M_d(ẍ_r − ẍ_0) + D_d(ẋ_r − ẋ_0) + K_d(x_r − x_0) = −k_e(t) x_r`,
//! from rest at the contact point, integrated by RK4 at the plant step. Against a unilateral wall
//! (MODEL §6a) `−k_e x_r` is the same contact law, [`Contact::force`], from rest at the same gap.

use crate::contact::Contact;
use crate::integrate::rk4;
use crate::profile::{CommandProfile, Stiffness};
use crate::target::TargetImpedance;
use nalgebra::Vector2;

/// The reference model's state `(x_r, ẋ_r)` and its right-hand side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    target: TargetImpedance,
    state: Vector2<f64>,
}

impl Reference {
    /// At rest at the contact point.
    pub fn new(target: TargetImpedance) -> Self {
        Self {
            target,
            state: Vector2::zeros(),
        }
    }

    /// `x_r` (m).
    #[inline]
    pub fn position(&self) -> f64 {
        self.state[0]
    }

    /// `ẋ_r` (m/s).
    #[inline]
    pub fn velocity(&self) -> f64 {
        self.state[1]
    }

    /// Advances by one RK4 step of `h` from time `t`.
    #[inline]
    pub fn step(
        &mut self,
        t: f64,
        h: f64,
        stiffness: &Stiffness,
        contact: &Contact,
        command: &CommandProfile,
    ) {
        let g = self.target;
        let f = |t: f64, s: &Vector2<f64>| {
            let r = command.eval(t);
            let force = contact.force(stiffness.at(t), s[0], s[1]);
            let acc = r.acc
                + (force - g.damping * (s[1] - r.vel) - g.stiffness * (s[0] - r.pos))
                    * (1.0 / g.inertia);
            Vector2::new(s[1], acc)
        };
        self.state = rk4(f, t, &self.state, h);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_response_settles_at_the_spring_equilibrium() {
        // Static balance: K_d (x − x0) = −k_e x  ⇒  x = K_d x0 / (K_d + k_e).
        let g = TargetImpedance::nominal_mass();
        for ke in [10.0, 1300.0, 3200.0] {
            let mut r = Reference::new(g);
            let (k, c) = (Stiffness::Constant(ke), CommandProfile::step(0.5));
            for i in 0..50_000 {
                r.step(f64::from(i) * 1e-4, 1e-4, &k, &Contact::BILATERAL, &c);
            }
            let want = 100.0 * 0.5 / (100.0 + ke);
            assert!(
                (r.position() - want).abs() < 1e-9,
                "k_e {ke}: {} vs {want}",
                r.position()
            );
        }
    }
}
