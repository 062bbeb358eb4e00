//! What a run did at the wall (MODEL §6a): peak force, bounces, settling, energy.
//!
//! A pure function of a sampled trace: the wall's push `w_k = −F_ext(t_k)` (the true contact
//! force, N; ≥ 0 for a unilateral wall) and the normal position `x_k` (m) at `t_k = k T`.
//! Sampling at `T` sees a contact or a separation only if it spans a sample.

/// The settling band's share of the final force: ±5 %.
pub const SETTLE_BAND_FRACTION: f64 = 0.05;
/// The settling band's floor (N): the band is `max(5 % |F_final|, 0.5 N)`.
pub const SETTLE_BAND_FLOOR: f64 = 0.5;

/// The contact metrics of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactMetrics {
    /// `t` of the first sample with `w_k > 0` (s); `None` if the robot never touched the wall.
    pub first_contact: Option<f64>,
    /// `max_k w_k` (N), 0 without contact.
    pub peak_force: f64,
    /// Contact losses after the first contact: samples `k` with `w_{k−1} > 0` and `w_k ≤ 0`.
    pub bounces: usize,
    /// `F_final`, the mean of `w_k` over the last 10 % of the samples (at least one) (N).
    pub final_force: f64,
    /// Time from the first contact to the first sample from which `w` stays within
    /// `F_final ± max(5 % |F_final|, 0.5 N)` to the end (s); `None` without contact, or if the
    /// last sample is outside the band.
    pub settling_time: Option<f64>,
    /// The work the robot did on the wall, `W = ∫ w dx` by the trapezoid rule over the samples
    /// (J): the energy stored in the wall at the end plus the energy its damping dissipated
    /// (minus what the wall gave back in rebounds).
    pub energy: f64,
}

impl ContactMetrics {
    /// The metrics of the trace `(w_k, x_k)` sampled every `dt` seconds. Empty or mismatched
    /// traces use the shorter length; an empty trace has no contact.
    pub fn of(dt: f64, wall_force: &[f64], position: &[f64]) -> Self {
        let n = wall_force.len().min(position.len());
        let (w, x) = (&wall_force[..n], &position[..n]);
        let first = w.iter().position(|&f| f > 0.0);
        let peak_force = w.iter().copied().fold(0.0, f64::max);
        let bounces = first.map_or(0, |k0| {
            w[k0..]
                .windows(2)
                .filter(|p| p[0] > 0.0 && p[1] <= 0.0)
                .count()
        });
        let tail = (n / 10).max(1).min(n);
        let final_force = if n == 0 {
            0.0
        } else {
            w[n - tail..].iter().sum::<f64>() / tail as f64
        };
        let band = (SETTLE_BAND_FRACTION * final_force.abs()).max(SETTLE_BAND_FLOOR);
        let settling_time = first.and_then(|k0| {
            let outside = |f: f64| (f - final_force).abs() > band;
            if outside(w[n - 1]) {
                return None;
            }
            // The last sample outside the band; settled from the next one on.
            let ks = w[k0..]
                .iter()
                .rposition(|&f| outside(f))
                .map_or(k0, |j| k0 + j + 1);
            Some((ks - k0) as f64 * dt)
        });
        let energy = w
            .windows(2)
            .zip(x.windows(2))
            .map(|(f, p)| 0.5 * (f[0] + f[1]) * (p[1] - p[0]))
            .sum();
        Self {
            first_contact: first.map(|k| k as f64 * dt),
            peak_force,
            bounces,
            final_force,
            settling_time,
            energy,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_contact_means_no_force_no_bounce_no_settling() {
        let m = ContactMetrics::of(1e-3, &[0.0; 50], &[-0.1; 50]);
        assert_eq!(m.first_contact, None);
        assert_eq!((m.peak_force, m.bounces, m.energy), (0.0, 0, 0.0));
        assert_eq!(m.settling_time, None);
        let e = ContactMetrics::of(1e-3, &[], &[]);
        assert_eq!(e.first_contact, None);
    }

    #[test]
    fn bounces_peak_and_settling_are_counted_from_the_first_contact() {
        // Free flight, an impact, two losses of contact, then a steady 40 N.
        let mut w = vec![0.0; 10];
        w.extend([30.0, 80.0, 0.0, 0.0, 60.0, 0.0, 45.0, 42.0]);
        w.extend(vec![40.0; 100]);
        let x = vec![0.0; w.len()];
        let m = ContactMetrics::of(0.01, &w, &x);
        assert_eq!(m.first_contact, Some(0.1));
        assert_eq!(m.peak_force, 80.0);
        assert_eq!(m.bounces, 2);
        assert_eq!(m.final_force, 40.0);
        // The band is ±2 N: 42 N is inside, 45 N (sample 16) is the last outside.
        assert!((m.settling_time.unwrap() - 0.07).abs() < 1e-12);
    }

    #[test]
    fn a_run_still_outside_the_band_at_its_end_has_not_settled() {
        let mut w = vec![10.0; 100];
        w[99] = 30.0;
        assert_eq!(
            ContactMetrics::of(1e-3, &w, &[0.0; 100]).settling_time,
            None
        );
    }

    #[test]
    fn the_energy_of_a_slow_spring_compression_is_half_k_delta_squared() {
        // w = k (x − gap) for x > gap: W = ½ k δ² at the end.
        let (k, gap) = (1000.0, 0.02);
        let x: Vec<f64> = (0..=1000).map(|i| f64::from(i) * 1e-4).collect();
        let w: Vec<f64> = x.iter().map(|&x| (k * (x - gap)).max(0.0)).collect();
        let m = ContactMetrics::of(1e-3, &w, &x);
        let d = 0.1 - gap;
        assert!((m.energy - 0.5 * k * d * d).abs() < 1e-3, "{}", m.energy);
    }
}
