//! Run labels from the error envelope: did the error `e = x − x_r` settle, keep oscillating, or
//! grow?
//!
//! A run that stays inside the divergence bound is not necessarily settled: an admittance run at
//! 5000 N/m can grow from millimetres to 0.4 m within its 1 s and still finish. The label looks
//! at the *envelope* of the error over the second half of the run. That half is cut into
//! [`WINDOWS`] equal windows; each window's amplitude is half its peak-to-peak,
//! `a_i = (max e − min e) / 2`. Half the peak-to-peak, not the peak of `|e|`, so that a slow
//! one-signed offset (the reference and the plant both still creeping towards a soft
//! environment's equilibrium, a few millimetres at 10 N/m) counts as settling, not as an
//! oscillation; a monotone exponential drift still shows up, as a growing range. The growth rate
//! `λ` (1/s) is the least-squares slope of `ln a_i` over the windows' centre times, and the level
//! is the last window's amplitude:
//!
//! - `a_last < FLOOR` → [`RunLabel::Converged`] (the noise floor: with the nominal 1 N force
//!   noise, friction and delay, settled runs keep `a` at 1e-5…7e-4 m);
//! - else `λ ≥ RATE` → [`RunLabel::Diverging`] (the envelope grows by `e` in at most 2 s);
//! - else `λ ≤ −RATE` → [`RunLabel::Converged`] (it decays by `e` in at most 2 s);
//! - else [`RunLabel::Oscillating`] (a sustained oscillation: neither decays nor grows by `e`
//!   within 2 s).
//!
//! The thresholds come from the thesis's runs (docs/SCENARIO.md lists the evidence): mass
//! admittance at 3200 N/m, ρ = 0.9975 per 20 ms in the exact period map, keeps `a ≈ 1.4e-2 m`
//! with `λ ≈ 0.1/s` (oscillating); at 5000 N/m `λ ≈ +3.7/s` (diverging); the arm's admittance at
//! 3200 N/m decays with `λ ≈ −1.1/s` (converged; it reaches the noise floor after 2 s).
//!
//! The tracker holds fixed arrays (no allocation in the loop).

use std::fmt;

/// Number of windows the second half of a run is cut into.
pub const WINDOWS: usize = 8;
/// Envelope amplitude (m) below which a run counts as settled whatever its trend.
pub const FLOOR: f64 = 1e-3;
/// Growth rate (1/s) beyond which the envelope counts as growing (or, negated, decaying).
pub const RATE: f64 = 0.5;

/// How a run behaved, ordered from best to worst (so a set of runs' label is the `max`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum RunLabel {
    /// The error's envelope decayed or stayed below the noise floor.
    Converged,
    /// The envelope neither decayed nor grew: a sustained oscillation.
    Oscillating,
    /// The envelope grew, but the run stayed inside the divergence bound.
    Diverging,
    /// The plant or the reference left the divergence bound or turned non-finite.
    Diverged,
    /// A controller could not compute its command.
    Failed,
}

impl RunLabel {
    /// Every label, best first.
    pub const ALL: [RunLabel; 5] = [
        RunLabel::Converged,
        RunLabel::Oscillating,
        RunLabel::Diverging,
        RunLabel::Diverged,
        RunLabel::Failed,
    ];

    /// The lower-case name used in tables, CSV and JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            RunLabel::Converged => "converged",
            RunLabel::Oscillating => "oscillating",
            RunLabel::Diverging => "diverging",
            RunLabel::Diverged => "diverged",
            RunLabel::Failed => "failed",
        }
    }
}

impl fmt::Display for RunLabel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The error envelope over the second half of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Envelope {
    /// Half the peak-to-peak of `e` in the last window (m).
    pub amplitude: f64,
    /// Fitted growth rate of the windows' amplitudes (1/s); 0 with fewer than two windows.
    pub growth_rate: f64,
}

impl Envelope {
    /// The label of a run that finished without a fault (see the module docs).
    pub fn label(&self) -> RunLabel {
        if self.amplitude.is_nan() || self.growth_rate.is_nan() {
            RunLabel::Diverging
        } else if self.amplitude < FLOOR {
            RunLabel::Converged
        } else if self.growth_rate >= RATE {
            RunLabel::Diverging
        } else if self.growth_rate <= -RATE {
            RunLabel::Converged
        } else {
            RunLabel::Oscillating
        }
    }
}

/// Streams the per-window extremes of `e` over the second half of a run of `total` samples.
#[derive(Debug, Clone, Copy)]
pub struct EnvelopeTracker {
    start: usize,
    len: usize,
    windows: usize,
    filled: usize,
    max: [f64; WINDOWS],
    min: [f64; WINDOWS],
}

impl EnvelopeTracker {
    /// For a run of `total` samples (indices `0 … total − 1`): the last `windows · len` samples,
    /// about half, in `windows ≤ WINDOWS` windows of `len ≥ 2` samples each.
    pub fn new(total: usize) -> Self {
        let half = total / 2;
        let windows = (half / 2).clamp(1, WINDOWS);
        let len = (half / windows).max(2);
        let start = total.saturating_sub(windows * len);
        Self {
            start,
            len,
            windows,
            filled: 0,
            max: [f64::NEG_INFINITY; WINDOWS],
            min: [f64::INFINITY; WINDOWS],
        }
    }

    /// Records `e` at sample `k`.
    #[inline]
    pub fn push(&mut self, k: usize, e: f64) {
        if k < self.start {
            return;
        }
        let i = (k - self.start) / self.len;
        if i >= self.windows {
            return;
        }
        // NaN errors never reach here (the loop faults first); keep the comparison NaN-proof.
        if e > self.max[i] || self.max[i] == f64::NEG_INFINITY {
            self.max[i] = e;
        }
        if e < self.min[i] || self.min[i] == f64::INFINITY {
            self.min[i] = e;
        }
        self.filled = self.filled.max(i + 1);
    }

    /// The envelope so far, with samples `dt` apart.
    pub fn envelope(&self, dt: f64) -> Envelope {
        let n = self.filled;
        if n == 0 {
            return Envelope {
                amplitude: 0.0,
                growth_rate: 0.0,
            };
        }
        let amp = |i: usize| 0.5 * (self.max[i] - self.min[i]);
        let amplitude = amp(n - 1);
        if n < 2 {
            return Envelope {
                amplitude,
                growth_rate: 0.0,
            };
        }
        // Least squares of ln a_i on the window centres t_i (amplitudes clamped away from 0).
        let t = |i: usize| dt * (self.start as f64 + (i as f64 + 0.5) * self.len as f64);
        let y = |i: usize| amp(i).max(1e-300).ln();
        let nf = n as f64;
        let (mut st, mut sy) = (0.0, 0.0);
        for i in 0..n {
            st += t(i);
            sy += y(i);
        }
        let (mt, my) = (st / nf, sy / nf);
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..n {
            num += (t(i) - mt) * (y(i) - my);
            den += (t(i) - mt) * (t(i) - mt);
        }
        Envelope {
            amplitude,
            growth_rate: if den > 0.0 { num / den } else { 0.0 },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 1e-3;

    /// The envelope of `e(t_k)` over a 1 s run (1001 samples, as the simulator records).
    fn envelope_of(e: impl Fn(f64) -> f64) -> Envelope {
        let total = 1001;
        let mut tr = EnvelopeTracker::new(total);
        for k in 0..total {
            tr.push(k, e(k as f64 * DT));
        }
        tr.envelope(DT)
    }

    fn sine(t: f64) -> f64 {
        (2.0 * std::f64::consts::PI * 12.0 * t).sin()
    }

    #[test]
    fn windows_cover_the_second_half() {
        let tr = EnvelopeTracker::new(1001);
        assert_eq!((tr.windows, tr.len, tr.start), (8, 62, 505));
        // Short runs still get at least one window of two samples.
        let tr = EnvelopeTracker::new(5);
        assert_eq!((tr.windows, tr.len, tr.start), (1, 2, 3));
    }

    #[test]
    fn a_decaying_oscillation_converges() {
        let env = envelope_of(|t| 0.05 * (-3.0 * t).exp() * sine(t));
        assert!((env.growth_rate + 3.0).abs() < 0.3, "{env:?}");
        assert!(env.amplitude > FLOOR, "{env:?}");
        assert_eq!(env.label(), RunLabel::Converged);
    }

    #[test]
    fn a_constant_amplitude_sine_oscillates() {
        let env = envelope_of(|t| 0.014 * sine(t));
        assert!(env.growth_rate.abs() < 0.2, "{env:?}");
        assert!((env.amplitude - 0.014).abs() < 0.001, "{env:?}");
        assert_eq!(env.label(), RunLabel::Oscillating);
    }

    #[test]
    fn a_growing_sine_diverges() {
        let env = envelope_of(|t| 0.008 * (3.5 * t).exp() * sine(t));
        assert!((env.growth_rate - 3.5).abs() < 0.4, "{env:?}");
        assert_eq!(env.label(), RunLabel::Diverging);
    }

    #[test]
    fn a_growing_monotone_drift_diverges() {
        // No oscillation at all: an unstable real pole still widens each window's range.
        let env = envelope_of(|t| 0.002 * (4.0 * t).exp());
        assert!((env.growth_rate - 4.0).abs() < 0.2, "{env:?}");
        assert_eq!(env.label(), RunLabel::Diverging);
    }

    #[test]
    fn growth_below_the_noise_floor_counts_as_converged() {
        // Pseudo-random noise of amplitude 3e-4 m that doubles over the analysed half: the fit
        // sees growth, the floor overrides it.
        let mut s = 0x2545_f491_4f6c_dd1d_u64;
        let mut noise = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let total = 1001;
        let mut tr = EnvelopeTracker::new(total);
        for k in 0..total {
            let t = k as f64 * DT;
            tr.push(k, 6e-4 * (1.4 * t).exp() / 4.0 * noise());
        }
        let env = tr.envelope(DT);
        assert!(env.growth_rate > RATE, "{env:?}");
        assert!(env.amplitude < FLOOR, "{env:?}");
        assert_eq!(env.label(), RunLabel::Converged);
    }

    #[test]
    fn a_slow_one_signed_offset_is_not_an_oscillation() {
        // 10 N/m: e creeps from 1 cm towards 0 over seconds; the peak of |e| barely falls, the
        // windows' ranges are small.
        let env = envelope_of(|t| 0.01 * (-0.5 * t).exp());
        assert!(env.amplitude < FLOOR, "{env:?}");
        assert_eq!(env.label(), RunLabel::Converged);
    }

    #[test]
    fn the_same_growth_above_the_floor_is_diverging() {
        let env = envelope_of(|t| 0.01 * (1.4 * t).exp() * sine(t));
        assert_eq!(env.label(), RunLabel::Diverging, "{env:?}");
    }
}
