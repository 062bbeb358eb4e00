//! Time profiles: the commanded virtual position `x_0(t)` and the environment stiffness `k_e(t)`.
//!
//! Both are evaluated inside RK4 stages, so evaluation is allocation-free and cheap. Commands have
//! analytic derivatives and no Dirac impulses: a step has `ẋ_0 = ẍ_0 = 0` for `t > 0` (MODEL §6).

use crate::error::{ParamError, finite, non_negative, positive};

/// A 1-D command sample: position, velocity, acceleration (m, m/s, m/s²).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Ref1 {
    /// `x_0`.
    pub pos: f64,
    /// `ẋ_0`.
    pub vel: f64,
    /// `ẍ_0`.
    pub acc: f64,
}

/// The commanded virtual position `x_0(t)` along the controlled direction, relative to the initial
/// contact point. Before `start` every profile is at 0.
#[derive(Debug, Clone, PartialEq)]
pub enum CommandProfile {
    /// `x_0 = amplitude` for `t >= start`.
    Step {
        /// Step height (m).
        amplitude: f64,
        /// Step time (s).
        start: f64,
    },
    /// Linear rise from 0 to `amplitude` over `rise` seconds, then hold.
    Ramp {
        /// Final value (m).
        amplitude: f64,
        /// Start time (s).
        start: f64,
        /// Rise duration (s).
        rise: f64,
    },
    /// Linear rise to `amplitude` over `rise`, linear return to 0 over `fall`.
    Triangle {
        /// Peak value (m).
        amplitude: f64,
        /// Start time (s).
        start: f64,
        /// Rise duration (s).
        rise: f64,
        /// Fall duration (s).
        fall: f64,
    },
    /// Rise over `rise`, hold `amplitude` for `hold`, return to 0 over `fall`.
    Trapezoid {
        /// Plateau value (m).
        amplitude: f64,
        /// Start time (s).
        start: f64,
        /// Rise duration (s).
        rise: f64,
        /// Plateau duration (s).
        hold: f64,
        /// Fall duration (s).
        fall: f64,
    },
    /// A sequence of steps: `x_0 = values[i]` for `times[i] <= t < times[i+1]`; 0 before `times[0]`.
    Steps {
        /// Step times (s), strictly increasing.
        times: Vec<f64>,
        /// Levels (m), one per time.
        values: Vec<f64>,
    },
}

impl CommandProfile {
    /// A step of `amplitude` at `t = 0`, the thesis's training command.
    pub fn step(amplitude: f64) -> Self {
        CommandProfile::Step {
            amplitude,
            start: 0.0,
        }
    }

    /// Checks every parameter (finite, durations > 0, times increasing).
    pub fn validate(&self) -> Result<(), ParamError> {
        match self {
            CommandProfile::Step { amplitude, start } => {
                finite("amplitude", *amplitude)?;
                non_negative("start", *start)?;
            }
            CommandProfile::Ramp {
                amplitude,
                start,
                rise,
            } => {
                finite("amplitude", *amplitude)?;
                non_negative("start", *start)?;
                positive("rise", *rise)?;
            }
            CommandProfile::Triangle {
                amplitude,
                start,
                rise,
                fall,
            } => {
                finite("amplitude", *amplitude)?;
                non_negative("start", *start)?;
                positive("rise", *rise)?;
                positive("fall", *fall)?;
            }
            CommandProfile::Trapezoid {
                amplitude,
                start,
                rise,
                hold,
                fall,
            } => {
                finite("amplitude", *amplitude)?;
                non_negative("start", *start)?;
                positive("rise", *rise)?;
                non_negative("hold", *hold)?;
                positive("fall", *fall)?;
            }
            CommandProfile::Steps { times, values } => {
                check_breakpoints(times, values.len())?;
                for (i, v) in values.iter().enumerate() {
                    finite(&format!("values[{i}]"), *v)?;
                }
            }
        }
        Ok(())
    }

    /// `x_0(t)` and its analytic derivatives (zero at the corners' right side, no impulses).
    #[inline]
    pub fn eval(&self, t: f64) -> Ref1 {
        match *self {
            CommandProfile::Step { amplitude, start } => Ref1 {
                pos: if t >= start { amplitude } else { 0.0 },
                vel: 0.0,
                acc: 0.0,
            },
            CommandProfile::Ramp {
                amplitude,
                start,
                rise,
            } => segments(t - start, amplitude, &[(rise, 1.0)]),
            CommandProfile::Triangle {
                amplitude,
                start,
                rise,
                fall,
            } => segments(t - start, amplitude, &[(rise, 1.0), (fall, -1.0)]),
            CommandProfile::Trapezoid {
                amplitude,
                start,
                rise,
                hold,
                fall,
            } => segments(
                t - start,
                amplitude,
                &[(rise, 1.0), (hold, 0.0), (fall, -1.0)],
            ),
            CommandProfile::Steps {
                ref times,
                ref values,
            } => {
                let pos = match last_at_or_before(times, t) {
                    Some(i) => values[i],
                    None => 0.0,
                };
                Ref1 {
                    pos,
                    vel: 0.0,
                    acc: 0.0,
                }
            }
        }
    }

    /// The largest `|x_0|` the profile reaches (m).
    pub fn peak(&self) -> f64 {
        match self {
            CommandProfile::Step { amplitude, .. }
            | CommandProfile::Ramp { amplitude, .. }
            | CommandProfile::Triangle { amplitude, .. }
            | CommandProfile::Trapezoid { amplitude, .. } => amplitude.abs(),
            CommandProfile::Steps { values, .. } => values.iter().fold(0.0, |m, v| m.max(v.abs())),
        }
    }
}

/// Piecewise-linear profile from 0 made of `(duration, slope sign)` segments, scaled so that a
/// `+1` segment rises by `amplitude`; after the last segment the value holds.
#[inline]
fn segments(tau: f64, amplitude: f64, segs: &[(f64, f64)]) -> Ref1 {
    if tau < 0.0 {
        return Ref1::default();
    }
    let mut pos = 0.0;
    let mut t0 = 0.0;
    for &(dur, sign) in segs {
        if tau < t0 + dur {
            let rate = sign * amplitude / dur;
            return Ref1 {
                pos: pos + rate * (tau - t0),
                vel: rate,
                acc: 0.0,
            };
        }
        pos += sign * amplitude;
        t0 += dur;
    }
    Ref1 {
        pos,
        vel: 0.0,
        acc: 0.0,
    }
}

/// The index of the last of the strictly increasing `times` that is `<= t` (`None` if there is
/// none, or if `t` is NaN): a binary search, so a table of a million breakpoints costs about 20
/// comparisons per lookup (it is read in every RK4 stage).
#[inline]
fn last_at_or_before(times: &[f64], t: f64) -> Option<usize> {
    times.partition_point(|&ti| ti <= t).checked_sub(1)
}

fn check_breakpoints(times: &[f64], n_values: usize) -> Result<(), ParamError> {
    if times.is_empty() {
        return Err(ParamError {
            field: "times".into(),
            value: "[]".into(),
            requirement: "must hold at least one time".into(),
        });
    }
    if times.len() != n_values {
        return Err(ParamError {
            field: "values".into(),
            value: format!("{n_values} values"),
            requirement: format!("must hold one value per time ({} times)", times.len()),
        });
    }
    for (i, t) in times.iter().enumerate() {
        non_negative(&format!("times[{i}]"), *t)?;
        if i > 0 && *t <= times[i - 1] {
            return Err(ParamError::new(
                format!("times[{i}]"),
                *t,
                "times must be strictly increasing",
            ));
        }
    }
    Ok(())
}

/// The profile of [`Stiffness::Exponentials`]: `initial` before `times[0]`; from `times[i]` on,
/// `k_e` relaxes exponentially with time constant `tau` towards `values[i]`, continuously.
///
/// The stiffness reached at every breakpoint is computed once, when the profile is made, with
/// the same arithmetic a relaxation through every earlier segment does; a lookup is then a
/// binary search for the segment and one exponential (O(log n) per lookup, read in every RK4
/// stage), and gives the same bits as that relaxation.
#[derive(Debug, Clone)]
pub struct Exponentials {
    initial: f64,
    times: Vec<f64>,
    values: Vec<f64>,
    tau: f64,
    /// `levels[i]`: `k_e` at `times[i]`, for the `min(times.len(), values.len())` segments.
    levels: Vec<f64>,
}

impl PartialEq for Exponentials {
    /// Equal parameters (the levels follow from them).
    fn eq(&self, other: &Self) -> bool {
        self.initial == other.initial
            && self.times == other.times
            && self.values == other.values
            && self.tau == other.tau
    }
}

impl Exponentials {
    /// The profile from `initial` (N/m, before `times[0]`), the times the target changes (s,
    /// strictly increasing), the targets (N/m) and the time constant (s). Checked by
    /// [`Stiffness::validate`].
    pub fn new(initial: f64, times: Vec<f64>, values: Vec<f64>, tau: f64) -> Self {
        let n = times.len().min(values.len());
        let mut levels = Vec::with_capacity(n);
        let mut k = initial;
        for i in 0..n {
            levels.push(k);
            if i + 1 < n {
                k = values[i] + (k - values[i]) * (-(times[i + 1] - times[i]) / tau).exp();
            }
        }
        Self {
            initial,
            times,
            values,
            tau,
            levels,
        }
    }

    /// Stiffness before `times[0]` (N/m).
    pub fn initial(&self) -> f64 {
        self.initial
    }

    /// Times the target changes (s).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Targets (N/m).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Time constant (s).
    pub fn tau(&self) -> f64 {
        self.tau
    }

    /// `k_e(t)` (N/m). A NaN `t` reads as past the last change (as the relaxation through
    /// every segment did).
    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        let n = self.levels.len();
        let segment = if t.is_nan() {
            n.checked_sub(1)
        } else {
            last_at_or_before(&self.times[..n], t)
        };
        match segment {
            None => self.initial,
            Some(i) => {
                let (ti, vi) = (self.times[i], self.values[i]);
                let end = self
                    .times
                    .get(i + 1)
                    .copied()
                    .unwrap_or(f64::INFINITY)
                    .min(t);
                vi + (self.levels[i] - vi) * (-(end - ti) / self.tau).exp()
            }
        }
    }
}

/// The environment stiffness `k_e(t)` (N/m), bilateral spring at rest at the contact point.
#[derive(Debug, Clone, PartialEq)]
pub enum Stiffness {
    /// A constant stiffness.
    Constant(f64),
    /// `k_e = values[i]` for `times[i] <= t < times[i+1]`; `values[0]` before `times[0]`.
    Piecewise {
        /// Switching times (s), strictly increasing.
        times: Vec<f64>,
        /// Stiffness levels (N/m).
        values: Vec<f64>,
    },
    /// `k_e = from` before `start`, then `to + (from − to)·exp(−(t − start)/tau)`.
    Exponential {
        /// Initial stiffness (N/m).
        from: f64,
        /// Asymptotic stiffness (N/m).
        to: f64,
        /// Time the change begins (s).
        start: f64,
        /// Time constant (s).
        tau: f64,
    },
    /// `initial` before `times[0]`; from `times[i]` on, `k_e` relaxes exponentially with time
    /// constant `tau` towards `values[i]`, continuously (a first-order lag of a piecewise target).
    Exponentials(Exponentials),
    /// Linear change from `from` at `start` to `to` at `end`, constant outside.
    Ramp {
        /// Stiffness before `start` (N/m).
        from: f64,
        /// Stiffness after `end` (N/m).
        to: f64,
        /// Start of the change (s).
        start: f64,
        /// End of the change (s).
        end: f64,
    },
}

impl Stiffness {
    /// Checks every parameter (stiffnesses finite and `>= 0`, times ordered, `tau > 0`).
    pub fn validate(&self) -> Result<(), ParamError> {
        match self {
            Stiffness::Constant(k) => {
                non_negative("stiffness", *k)?;
            }
            Stiffness::Piecewise { times, values } => {
                check_breakpoints(times, values.len())?;
                for (i, v) in values.iter().enumerate() {
                    non_negative(&format!("values[{i}]"), *v)?;
                }
            }
            Stiffness::Exponential {
                from,
                to,
                start,
                tau,
            } => {
                non_negative("from", *from)?;
                non_negative("to", *to)?;
                non_negative("start", *start)?;
                positive("tau", *tau)?;
            }
            Stiffness::Exponentials(e) => {
                non_negative("initial", e.initial)?;
                check_breakpoints(&e.times, e.values.len())?;
                for (i, v) in e.values.iter().enumerate() {
                    non_negative(&format!("values[{i}]"), *v)?;
                }
                positive("tau", e.tau)?;
            }
            Stiffness::Ramp {
                from,
                to,
                start,
                end,
            } => {
                non_negative("from", *from)?;
                non_negative("to", *to)?;
                non_negative("start", *start)?;
                finite("end", *end)?;
                if *end <= *start {
                    return Err(ParamError::new(
                        "end",
                        *end,
                        format!("must be > start = {start}"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// `k_e(t)` (N/m).
    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        match *self {
            Stiffness::Constant(k) => k,
            Stiffness::Piecewise {
                ref times,
                ref values,
            } => match last_at_or_before(times, t) {
                Some(i) => values[i],
                None => values[0],
            },
            Stiffness::Exponential {
                from,
                to,
                start,
                tau,
            } => {
                if t < start {
                    from
                } else {
                    to + (from - to) * (-(t - start) / tau).exp()
                }
            }
            Stiffness::Exponentials(ref e) => e.at(t),
            Stiffness::Ramp {
                from,
                to,
                start,
                end,
            } => {
                if t <= start {
                    from
                } else if t >= end {
                    to
                } else {
                    from + (to - from) * (t - start) / (end - start)
                }
            }
        }
    }

    /// The constant value, if the profile is constant.
    pub fn constant(&self) -> Option<f64> {
        match self {
            Stiffness::Constant(k) => Some(*k),
            _ => None,
        }
    }

    /// The largest stiffness the profile reaches (N/m).
    pub fn max(&self) -> f64 {
        match self {
            Stiffness::Constant(k) => *k,
            Stiffness::Piecewise { values, .. } => values.iter().fold(0.0, |m, v| m.max(*v)),
            Stiffness::Exponential { from, to, .. } | Stiffness::Ramp { from, to, .. } => {
                from.max(*to)
            }
            Stiffness::Exponentials(e) => e.values.iter().fold(e.initial, |m, v| m.max(*v)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoid_reaches_plateau_and_returns() {
        let p = CommandProfile::Trapezoid {
            amplitude: 0.5,
            start: 0.1,
            rise: 0.2,
            hold: 0.3,
            fall: 0.1,
        };
        assert_eq!(p.eval(0.05), Ref1::default());
        let mid = p.eval(0.2);
        assert!(
            (mid.pos - 0.25).abs() < 1e-12 && (mid.vel - 2.5).abs() < 1e-12,
            "{mid:?}"
        );
        assert!((p.eval(0.4).pos - 0.5).abs() < 1e-12);
        assert!((p.eval(0.65).pos - 0.25).abs() < 1e-12 && (p.eval(0.65).vel + 5.0).abs() < 1e-12);
        assert!(p.eval(0.9).pos.abs() < 1e-12);
    }

    #[test]
    fn triangle_and_ramp_are_continuous() {
        let tri = CommandProfile::Triangle {
            amplitude: -1.0,
            start: 0.0,
            rise: 0.5,
            fall: 0.25,
        };
        let ramp = CommandProfile::Ramp {
            amplitude: 2.0,
            start: 0.0,
            rise: 0.4,
        };
        for i in 1..1000 {
            let t = f64::from(i) * 1e-3;
            for p in [&tri, &ramp] {
                let jump = (p.eval(t).pos - p.eval(t - 1e-6).pos).abs();
                assert!(jump < 1e-5, "{p:?} jumps by {jump} at {t}");
            }
        }
        assert!((tri.eval(0.5).pos + 1.0).abs() < 1e-12);
        assert!((ramp.eval(1.0).pos - 2.0).abs() < 1e-12);
    }

    #[test]
    fn steps_and_piecewise_hold_their_levels() {
        let s = CommandProfile::Steps {
            times: vec![0.0, 1.0, 2.0],
            values: vec![1.0, 0.0, -1.0],
        };
        assert_eq!(s.eval(0.5).pos, 1.0);
        assert_eq!(s.eval(1.0).pos, 0.0);
        assert_eq!(s.eval(3.0).pos, -1.0);
        let k = Stiffness::Piecewise {
            times: vec![0.0, 1.0],
            values: vec![10.0, 3000.0],
        };
        assert_eq!(k.at(0.99), 10.0);
        assert_eq!(k.at(1.0), 3000.0);
    }

    /// The lookup before the binary search: a linear scan from the end.
    fn linear_lookup(times: &[f64], t: f64) -> Option<usize> {
        times.iter().rposition(|&ti| t >= ti)
    }

    #[test]
    fn table_lookup_matches_the_linear_scan() {
        let times: Vec<f64> = (0..500).map(|i| 0.01 * f64::from(i) + 0.003).collect();
        let values: Vec<f64> = (0..500).map(|i| 1.0 + f64::from(i * 7 % 13)).collect();
        let k = Stiffness::Piecewise {
            times: times.clone(),
            values: values.clone(),
        };
        let c = CommandProfile::Steps {
            times: times.clone(),
            values: values.clone(),
        };
        let mut probes: Vec<f64> = (0..60_000).map(|j| 1e-4 * f64::from(j) - 0.5).collect();
        probes.extend(times.iter().copied()); // exactly at every breakpoint
        probes.extend(times.iter().map(|t| t - 1e-15));
        probes.extend([f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -0.0]);
        for &t in &probes {
            let old = linear_lookup(&times, t);
            assert_eq!(last_at_or_before(&times, t), old, "t = {t}");
            assert_eq!(k.at(t), old.map_or(values[0], |i| values[i]), "t = {t}");
            assert_eq!(c.eval(t).pos, old.map_or(0.0, |i| values[i]), "t = {t}");
        }
    }

    #[test]
    fn a_long_table_is_read_in_logarithmic_time() {
        // 400 000 breakpoints read 400 000 times: a linear scan does ~8e10 comparisons (minutes),
        // the binary search ~8e6 (milliseconds).
        let n = 400_000;
        let times: Vec<f64> = (0..n).map(|i| 1e-3 * i as f64).collect();
        let values: Vec<f64> = (0..n).map(|i| (i % 100) as f64).collect();
        let k = Stiffness::Piecewise { times, values };
        let started = std::time::Instant::now();
        let mut sum = 0.0;
        for j in 0..n {
            sum += k.at(1e-3 * j as f64 + 5e-4);
        }
        assert!(sum > 0.0);
        let seconds = started.elapsed().as_secs_f64();
        assert!(seconds < 5.0, "{n} lookups took {seconds} s");
    }

    #[test]
    fn exponential_and_ramp_stiffness() {
        let e = Stiffness::Exponential {
            from: 3000.0,
            to: 10.0,
            start: 0.5,
            tau: 0.1,
        };
        assert_eq!(e.at(0.2), 3000.0);
        let k = e.at(0.6);
        assert!((k - (10.0 + 2990.0 * (-1.0f64).exp())).abs() < 1e-9);
        let r = Stiffness::Ramp {
            from: 0.0,
            to: 100.0,
            start: 1.0,
            end: 2.0,
        };
        assert!((r.at(1.5) - 50.0).abs() < 1e-12);
    }

    /// The exponentials' lookup before the levels were stored: a relaxation through every
    /// segment up to `t` (linear in the number of breakpoints).
    fn relax_through_every_segment(
        initial: f64,
        times: &[f64],
        values: &[f64],
        tau: f64,
        t: f64,
    ) -> f64 {
        let mut k = initial;
        for (i, (&ti, &vi)) in times.iter().zip(values).enumerate() {
            if t < ti {
                break;
            }
            let end = times.get(i + 1).copied().unwrap_or(f64::INFINITY).min(t);
            k = vi + (k - vi) * (-(end - ti) / tau).exp();
        }
        k
    }

    #[test]
    fn exponentials_lookup_gives_the_bits_of_the_relaxation_through_every_segment() {
        // Uneven gaps (some far shorter than tau, some far longer) and targets up and down.
        let times: Vec<f64> = (0..300)
            .map(|i| 0.013 * f64::from(i) + 1e-3 * f64::from(i * i % 7) + 0.002)
            .collect();
        let values: Vec<f64> = (0..300)
            .map(|i| 10.0 + f64::from(i * 37 % 41) * 97.0)
            .collect();
        for tau in [1e-4, 0.03, 0.3, 10.0] {
            let k = Stiffness::Exponentials(Exponentials::new(
                2500.0,
                times.clone(),
                values.clone(),
                tau,
            ));
            let mut probes: Vec<f64> = (0..40_000).map(|j| 1e-4 * f64::from(j) - 0.01).collect();
            probes.extend(times.iter().copied()); // exactly at every breakpoint
            probes.extend(times.iter().map(|t| t - 1e-15));
            probes.extend(times.iter().map(|t| t + 1e-15));
            probes.extend([f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -0.0, 1e9]);
            for &t in &probes {
                let old = relax_through_every_segment(2500.0, &times, &values, tau, t);
                let new = k.at(t);
                assert!(
                    new.to_bits() == old.to_bits(),
                    "tau = {tau}, t = {t}: {new} != {old}"
                );
            }
        }
        // One breakpoint, and a table with fewer values than times (refused by validate, but
        // read as the relaxation did: over the shorter of the two).
        for (times, values) in [(vec![0.5], vec![300.0]), (vec![0.5, 1.0, 2.0], vec![300.0])] {
            let k = Exponentials::new(4500.0, times.clone(), values.clone(), 0.3);
            for j in 0..3000 {
                let t = 1e-3 * f64::from(j);
                let old = relax_through_every_segment(4500.0, &times, &values, 0.3, t);
                assert_eq!(k.at(t).to_bits(), old.to_bits(), "t = {t}");
            }
        }
    }

    #[test]
    fn a_long_exponentials_table_is_read_in_logarithmic_time() {
        // 200 000 breakpoints read 200 000 times: the relaxation through every earlier segment
        // does ~2e10 exponentials (hours in debug), the binary search ~4e6 comparisons.
        let n = 200_000;
        let times: Vec<f64> = (0..n).map(|i| 1e-3 * i as f64).collect();
        let values: Vec<f64> = (0..n).map(|i| (i % 100) as f64).collect();
        let k = Stiffness::Exponentials(Exponentials::new(50.0, times, values, 2e-3));
        let started = std::time::Instant::now();
        let mut sum = 0.0;
        for j in 0..n {
            sum += k.at(1e-3 * j as f64 + 5e-4);
        }
        assert!(sum > 0.0);
        let seconds = started.elapsed().as_secs_f64();
        assert!(seconds < 5.0, "{n} lookups took {seconds} s");
    }

    #[test]
    fn exponentials_relax_continuously_towards_each_target() {
        let k = Stiffness::Exponentials(Exponentials::new(
            3000.0,
            vec![1.0, 2.0],
            vec![10.0, 2000.0],
            0.1,
        ));
        assert_eq!(k.at(0.5), 3000.0);
        let at = |t: f64| k.at(t);
        assert!((at(1.1) - (10.0 + 2990.0 * (-1.0f64).exp())).abs() < 1e-9);
        let k2 = 10.0 + 2990.0 * (-10.0f64).exp();
        assert!(
            (at(2.0) - k2).abs() < 1e-9,
            "continuous at the second change"
        );
        assert!((at(2.1) - (2000.0 + (k2 - 2000.0) * (-1.0f64).exp())).abs() < 1e-9);
        assert!((at(1.0 - 1e-12) - at(1.0)).abs() < 1e-6);
        assert_eq!(k.max(), 3000.0);
    }

    #[test]
    fn bad_profiles_are_rejected_with_their_field() {
        let e = Stiffness::Constant(-1.0).validate().unwrap_err();
        assert_eq!(e.field, "stiffness");
        let e = Stiffness::Piecewise {
            times: vec![0.0, 0.0],
            values: vec![1.0, 2.0],
        }
        .validate()
        .unwrap_err();
        assert_eq!(e.field, "times[1]");
        let e = CommandProfile::Ramp {
            amplitude: 1.0,
            start: 0.0,
            rise: 0.0,
        }
        .validate()
        .unwrap_err();
        assert_eq!(e.field, "rise");
        let e = CommandProfile::Steps {
            times: vec![0.0],
            values: vec![],
        }
        .validate()
        .unwrap_err();
        assert_eq!(e.field, "values");
    }
}
