//! Independent runs on the lane kernels: any list of (setup, duty) pairs, not one training set's
//! candidates. Runs whose setups share everything but the stiffness, the command and the noise
//! stream ([`differs_only_in_environment`]) share a kernel; runs whose setups are equal share
//! a block, one lane each, so a stiffness × duty sweep puts the duties of one stiffness and one
//! step side by side. Blocks are spread over rayon's current pool.
//!
//! [`lane_duty_of`] says which runs the kernels reproduce exactly as
//! [`MassSetup::run_spec`](crate::mass::MassSetup::run_spec) and
//! [`ArmSetup::run_spec`](crate::arm::ArmSetup::run_spec) run them (costs equal to rounding, the
//! same faults, the same labels); the others are the caller's to run on the scalar simulator.

use super::{
    ARM_WIDTH, ArmKernel, LaneDuty, LaneResult, MASS_NARROW, MASS_WIDTH_AVX512,
    MASS_WIDTH_PORTABLE, MassKernel, lane_blocks,
};
use crate::control::{ControllerSpec, FullDuty, Mixing};
use crate::label::{Envelope, EnvelopeTracker, RunLabel};
use crate::policy::{Policy, quantize};
use crate::setup::{Setup, differs_only_in_environment};
use crate::train::set::PlantTemplate;
use crate::train::simd::SimdPath;
use rayon::prelude::*;
use std::collections::HashMap;

/// What the kernels give of a run: the parts of [`crate::sim::Outcome`] a sweep or a summary
/// reads (the fault's details are not kept).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaneOutcome {
    /// `J` (m² s), `None` if the run did not finish.
    pub cost: Option<f64>,
    /// Outer samples simulated (including `t_0`).
    pub samples: usize,
    /// Largest `|x − x_r|` over the samples simulated (m).
    pub max_abs_error: f64,
    /// `x − x_r` at the last sample simulated (m).
    pub final_error: f64,
    /// The error envelope over the second half of the samples simulated.
    pub envelope: Envelope,
    /// How the run behaved, as [`crate::sim::Outcome::label`].
    pub label: RunLabel,
}

impl LaneOutcome {
    /// Whether the run finished without a fault (as [`crate::sim::Outcome::stable`]).
    pub fn stable(&self) -> bool {
        self.cost.is_some()
    }
}

/// The lane duty that makes the kernels compute what `run_spec(spec)` computes on `setup`, or
/// `None` where they do not: a setup that fails validation (the scalar path reports the error),
/// any safety guard, an injected sensor glitch, a contact law other than the bilateral spring, a
/// stiffness that varies in time, the averaged hybrid or the thesis's reset at `n = 1`, and a
/// duty policy other than a fixed duty or a network (maps, estimators and supervisors read the
/// run as it goes). Pure impedance is the duty 0 and pure admittance the duty 1, bit for bit in
/// the scalar code.
pub fn lane_duty_of(setup: &PlantTemplate, spec: &ControllerSpec) -> Option<LaneDuty> {
    fn common<S: Setup>(s: &S, safety_off: bool) -> bool {
        let sim = s.sim();
        safety_off
            && sim.glitch.is_none()
            && s.contact().is_bilateral()
            && s.stiffness().constant().is_some()
            && sim.timing.full_duty == FullDuty::Admittance
            && sim.timing.mixing == Mixing::Switch
            && s.validate().is_ok()
    }
    let ok = match setup {
        PlantTemplate::Mass(s) => common(s, s.safety.is_off()),
        PlantTemplate::Arm(s) => common(s, s.safety.is_off()),
    };
    if !ok {
        return None;
    }
    let period = setup.sim().timing.period_samples;
    match spec {
        ControllerSpec::Impedance => Some(LaneDuty::Fixed(0)),
        ControllerSpec::Admittance => Some(LaneDuty::Fixed(period)),
        ControllerSpec::Hybrid(Policy::Fixed(d)) if (0.0..=1.0).contains(&d.0) => {
            Some(LaneDuty::Fixed(quantize(d.0, period)))
        }
        ControllerSpec::Hybrid(Policy::Neural(n)) if n.inputs() == setup.inputs() => {
            Some(LaneDuty::Neural(*n))
        }
        _ => None,
    }
}

/// A setup's group, stiffness (its bits), seed and stream: setups equal in all of them are
/// compared in full.
type SetupKey = (usize, u64, u64, u64);

/// The kernel of one group of runs.
#[allow(clippy::large_enum_variant)] // one per group
enum GroupKernel {
    Mass(MassKernel),
    Arm(ArmKernel),
}

/// Simulates run `i` as `runs[i].1` on `runs[i].0`, every run on the kernels (the caller has
/// checked them with [`lane_duty_of`]), blocks in parallel on rayon's current pool; `done(n)`
/// is called as each block's `n` runs finish. The results do not depend on the thread count or
/// on how the runs are ordered or grouped.
///
/// # Panics
/// If a setup's stiffness is not constant.
pub fn simulate_lanes(
    runs: &[(PlantTemplate, LaneDuty)],
    simd: SimdPath,
    done: &(dyn Fn(usize) + Sync),
) -> Vec<LaneOutcome> {
    // Groups of runs one kernel serves, and in each the distinct setups (the kernel's runs)
    // with the runs that are their lanes.
    let mut firsts: Vec<usize> = Vec::new();
    let mut members: Vec<Vec<Vec<usize>>> = Vec::new();
    let mut distinct: HashMap<SetupKey, Vec<(usize, usize)>> = HashMap::new();
    for (i, (s, _)) in runs.iter().enumerate() {
        let shares = |f: &usize| match (&runs[*f].0, s) {
            (PlantTemplate::Mass(a), PlantTemplate::Mass(b)) => differs_only_in_environment(b, a),
            (PlantTemplate::Arm(a), PlantTemplate::Arm(b)) => differs_only_in_environment(b, a),
            _ => false,
        };
        let g = firsts.iter().position(shares).unwrap_or_else(|| {
            firsts.push(i);
            members.push(Vec::new());
            firsts.len() - 1
        });
        let sim = s.sim();
        let (ke, seed, stream) = match s {
            PlantTemplate::Mass(m) => (m.stiffness.constant(), sim.seed, sim.stream),
            PlantTemplate::Arm(a) => (a.stiffness.constant(), sim.seed, sim.stream),
        };
        let ke = ke.expect("a lane run has a constant stiffness");
        let key = (g, ke.to_bits(), seed, stream);
        let same = distinct.entry(key).or_default();
        match same.iter().find(|(first, _)| runs[*first].0 == *s) {
            Some(&(_, d)) => members[g][d].push(i),
            None => {
                same.push((i, members[g].len()));
                members[g].push(vec![i]);
            }
        }
    }
    let kernels: Vec<GroupKernel> = members
        .par_iter()
        .map(|m| match &runs[m[0][0]].0 {
            PlantTemplate::Mass(_) => {
                let setups: Vec<_> = m
                    .iter()
                    .map(|l| match &runs[l[0]].0 {
                        PlantTemplate::Mass(s) => s.clone(),
                        PlantTemplate::Arm(_) => unreachable!("one plant per group"),
                    })
                    .collect();
                GroupKernel::Mass(MassKernel::new(&setups, simd))
            }
            PlantTemplate::Arm(_) => {
                let setups: Vec<_> = m
                    .iter()
                    .map(|l| match &runs[l[0]].0 {
                        PlantTemplate::Arm(s) => s.clone(),
                        PlantTemplate::Mass(_) => unreachable!("one plant per group"),
                    })
                    .collect();
                GroupKernel::Arm(ArmKernel::new(&setups, simd))
            }
        })
        .collect();
    // Jobs: (group, kernel run, first lane, width).
    let mut jobs = Vec::new();
    for (g, m) in members.iter().enumerate() {
        let (wide, narrow) = match &kernels[g] {
            GroupKernel::Mass(k) => (k.width(), MASS_NARROW),
            GroupKernel::Arm(_) => (ARM_WIDTH, ARM_WIDTH),
        };
        for (d, lanes) in m.iter().enumerate() {
            for (start, w) in lane_blocks(lanes.len(), wide, narrow) {
                jobs.push((g, d, start, w));
            }
        }
    }
    let results: Vec<Vec<LaneOutcome>> = jobs
        .par_iter()
        .map(|&(g, d, start, w)| {
            let lanes = &members[g][d][start..(start + w).min(members[g][d].len())];
            let duties: Vec<LaneDuty> = lanes.iter().map(|&i| runs[i].1).collect();
            let sim = runs[lanes[0]].0.sim();
            let (total, dt) = (sim.samples + 1, sim.timing.sample_period);
            let out = match (&kernels[g], w) {
                (GroupKernel::Mass(k), MASS_WIDTH_AVX512) => {
                    mass_block::<MASS_WIDTH_AVX512>(k, d, &duties, total, dt)
                }
                (GroupKernel::Mass(k), MASS_WIDTH_PORTABLE) => {
                    mass_block::<MASS_WIDTH_PORTABLE>(k, d, &duties, total, dt)
                }
                (GroupKernel::Mass(k), _) => mass_block::<MASS_NARROW>(k, d, &duties, total, dt),
                (GroupKernel::Arm(k), _) => {
                    let mut tr = vec![Track::new(total); duties.len()];
                    let res = k.block(d, &duties, |kk, _, e, alive| {
                        for (i, t) in tr.iter_mut().enumerate() {
                            if alive[i] {
                                t.push(kk, e.0[i]);
                            }
                        }
                    });
                    finish(&res, &tr, dt)
                }
            };
            done(out.len());
            out
        })
        .collect();
    let mut out = vec![None; runs.len()];
    for (&(g, d, start, _), res) in jobs.iter().zip(results) {
        for (&i, o) in members[g][d][start..].iter().zip(res) {
            out[i] = Some(o);
        }
    }
    out.into_iter()
        .map(|o| o.expect("every run in one block"))
        .collect()
}

/// One mass block of width `W` with the error tracked per lane.
fn mass_block<const W: usize>(
    k: &MassKernel,
    run: usize,
    duties: &[LaneDuty],
    total: usize,
    dt: f64,
) -> Vec<LaneOutcome> {
    let mut tr = vec![Track::new(total); duties.len()];
    let res = k.block::<W, _>(run, duties, |kk, _, _, e, alive| {
        for (i, t) in tr.iter_mut().enumerate() {
            if alive[i] {
                t.push(kk, e.0[i]);
            }
        }
    });
    finish(&res, &tr, dt)
}

/// What the scalar loop keeps of the error, per lane.
#[derive(Debug, Clone, Copy)]
struct Track {
    envelope: EnvelopeTracker,
    max_abs: f64,
    last: f64,
}

impl Track {
    fn new(total: usize) -> Self {
        Self {
            envelope: EnvelopeTracker::new(total),
            max_abs: 0.0,
            last: 0.0,
        }
    }

    #[inline]
    fn push(&mut self, k: usize, e: f64) {
        self.max_abs = self.max_abs.max(e.abs());
        self.last = e;
        self.envelope.push(k, e);
    }
}

/// The lanes' outcomes, labelled as the scalar loop labels them.
fn finish(res: &[LaneResult], tr: &[Track], dt: f64) -> Vec<LaneOutcome> {
    res.iter()
        .zip(tr)
        .map(|(r, t)| {
            let envelope = t.envelope.envelope(dt);
            let label = if r.failed {
                RunLabel::Failed
            } else if r.cost.is_none() {
                RunLabel::Diverged
            } else {
                envelope.label()
            };
            LaneOutcome {
                cost: r.cost,
                samples: r.samples,
                max_abs_error: t.max_abs,
                final_error: t.last,
                envelope,
                label,
            }
        })
        .collect()
}
