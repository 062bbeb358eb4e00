//! Effort saturation and set-point rate limits.

use crate::lin::Lin;

/// Clamps every component of `e` to `±limit`; returns whether any was clamped.
#[inline]
pub fn saturate<E: Lin>(e: &mut E, limit: f64) -> bool {
    let mut hit = false;
    for i in 0..E::DIM {
        let v = e.component(i);
        let c = v.clamp(-limit, limit);
        if c.to_bits() != v.to_bits() {
            e.set_component(i, c);
            hit = true;
        }
    }
    hit
}

/// Bounds a servo set-point's velocity and acceleration, per component.
///
/// From the previous output `(p₋, v₋)` the position moves by `T v` towards the wanted `p`, with
/// `|v| ≤ v_max`, `|v − v₋| ≤ a T`, and `|v|` no more than the speed from which it can still
/// stop at `p` with deceleration `a` (so a jump becomes a trapezoidal ramp without overshoot);
/// the set-point's own rate is bounded by `v_max` and `v₋ ± a T`. With no previous output (the first admittance sample after an effort) the
/// set-point passes and becomes the start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SetpointLimiter<Q> {
    velocity: f64,
    acceleration: f64,
    sample_period: f64,
    last: Option<(Q, Q)>,
}

impl<Q: Lin> SetpointLimiter<Q> {
    /// Limits `velocity` and `acceleration` (infinite: no bound) at sample period
    /// `sample_period`.
    pub fn new(velocity: f64, acceleration: f64, sample_period: f64) -> Self {
        Self {
            velocity,
            acceleration,
            sample_period,
            last: None,
        }
    }

    /// The set-point `(p, v)` within the limits; returns it and whether it was changed.
    #[inline]
    pub fn limit(&mut self, p: Q, v: Q) -> (Q, Q, bool) {
        let Some((p0, v0)) = self.last else {
            self.last = Some((p, v));
            return (p, v, false);
        };
        let dt = self.sample_period;
        let dv = self.acceleration * dt;
        let (mut po, mut vo) = (p, v);
        let mut hit = false;
        for i in 0..Q::DIM {
            let (pi, vi, p0i, v0i) = (
                p.component(i),
                v.component(i),
                p0.component(i),
                v0.component(i),
            );
            let d = pi - p0i;
            // The fastest speed from which the motion can still stop within |d| at the bounded
            // deceleration, in whole samples: the largest v with v T + (v − aT) T + … ≤ |d|.
            let brake = if dv > 0.0 && dv.is_finite() {
                dv * ((2.0 * d.abs() / (dv * dt) + 0.25).sqrt() - 0.5)
            } else {
                f64::INFINITY
            };
            let need = d / dt;
            let cap = brake.min(self.velocity);
            let (np, moved) = if need.abs() <= cap && (need - v0i).abs() <= dv {
                (pi, false)
            } else {
                let step = (need.abs().min(cap) * d.signum()).clamp(v0i - dv, v0i + dv);
                (p0i + step * dt, true)
            };
            let nv = vi
                .clamp(v0i - dv, v0i + dv)
                .clamp(-self.velocity, self.velocity);
            let rate_changed = nv.to_bits() != vi.to_bits();
            if moved || rate_changed {
                hit = true;
                po.set_component(i, np);
                vo.set_component(i, nv);
            }
        }
        // The next sample's acceleration is measured from the motion actually commanded.
        let speed = (po - p0) * (1.0 / dt);
        let mut vref = speed;
        for i in 0..Q::DIM {
            vref.set_component(i, speed.component(i).clamp(-self.velocity, self.velocity));
        }
        self.last = Some((po, vref));
        (po, vo, hit)
    }

    /// Forgets the previous set-point (after an effort sample).
    #[inline]
    pub fn release(&mut self) {
        self.last = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saturation_clamps_each_component() {
        let mut e = nalgebra::Vector2::new(3.0, -0.5);
        assert!(saturate(&mut e, 1.0));
        assert_eq!(e, nalgebra::Vector2::new(1.0, -0.5));
        let mut s = 0.9_f64;
        assert!(!saturate(&mut s, 1.0));
        assert_eq!(s, 0.9);
    }

    #[test]
    fn a_jump_becomes_a_ramp_with_bounded_speed_and_acceleration() {
        let (vmax, amax, dt) = (0.2, 5.0, 1e-3);
        let mut l = SetpointLimiter::<f64>::new(vmax, amax, dt);
        l.limit(0.0, 0.0);
        let (mut p_prev, mut v_prev) = (0.0, 0.0);
        let mut p = 0.0;
        for _ in 0..2000 {
            let (po, _, _) = l.limit(0.1, 0.0);
            let v = (po - p_prev) / dt;
            assert!(v.abs() <= vmax + 1e-12, "speed {v}");
            assert!((v - v_prev).abs() <= amax * dt + 1e-9, "acceleration");
            p_prev = po;
            v_prev = v;
            p = po;
        }
        assert!((p - 0.1).abs() < 1e-9, "reaches the target: {p}");
    }
}
