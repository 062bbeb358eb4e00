//! The batched 1-DOF kernel: `W` runs of one training run's environment, each with its own duty
//! policy, stepped together in structure-of-arrays lanes.
//!
//! It computes, lane by lane, what [`crate::sim::simulate`] computes for
//! [`crate::control::Hybrid`] on [`crate::mass::MassPlant`] (MODEL §2–§11): the same RK4 stages
//! with the friction sign of each stage, the same delay line, the same noise draws, the same
//! transfer and the same cost sum. Only the grouping of the acceleration's terms differs (they are
//! collected per sample into `ẍ = c(τ) + c_x x + c_v v − φ sign(v)`, with fused multiply-adds
//! where the build targets FMA), so the results agree with the scalar simulator to rounding
//! (tests: 1e-12 m on the states, ~1e-12 relative on the costs). What makes it fast:
//!
//! * what does not depend on the policy is computed once per training run: the reference
//!   trajectory `x_r(t_k)`, the command `x_0(t_k)` and the noise `σ z_k`;
//! * the lanes of a block share the run, so the stiffness, the reference, the command, the noise
//!   and the switching slot are scalars broadcast to every lane; only the state, the phase and
//!   the policy differ;
//! * the phase is folded into the per-sample coefficients of `ẍ`, and the friction sign is a
//!   branch-free select, so one instruction stream serves impedance and admittance lanes with
//!   about 60 operations per RK4 step instead of the scalar code's 100;
//! * the policy (the only transcendental work) is evaluated once per switching period.

// Lane loops index several arrays in step: the index form is what vectorises, and reads best.
#![allow(clippy::needless_range_loop)]

use super::{LaneDuty, LaneResult, reference_ok};
use crate::contact::Contact;
use crate::integrate::Zoh2;
use crate::mass::MassSetup;
use crate::policy::quantize;
use crate::profile::Ref1;
use crate::reference::Reference;
use crate::setup::differs_only_in_environment;
use crate::train::lanes::{Lanes, Mask, and, any, not};
use crate::train::simd::{Job, SimdPath, dispatch};
use rand::RngExt;
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;

/// Lanes per full block on the AVX-512 path: four 512-bit registers per value, so the
/// out-of-order core has independent chains to overlap (measured best in BENCHMARKS.md).
pub const WIDTH_AVX512: usize = 32;
/// Lanes per full block on the portable path (eight SSE2 registers per value).
pub const WIDTH_PORTABLE: usize = 16;

/// The narrow block width for the last few candidates of a population.
pub const NARROW: usize = 8;

/// The constants every run of a 1-DOF training set shares, as the scalar code computes them.
#[derive(Debug, Clone, Copy)]
struct Consts {
    samples: usize,
    dt: f64,
    h: f64,
    half: f64,
    h6: f64,
    substeps: u32,
    period: u32,
    kp: f64,
    kv: f64,
    inv_m: f64,
    neg_cv: f64,
    phi: f64,
    model_mass: f64,
    ratio: f64,
    ratio_m1: f64,
    dd: f64,
    kd: f64,
    inv_dt: f64,
    kv_over_model: f64,
    zoh: Zoh2,
    delay_whole: usize,
    delay_frac: f64,
    noisy: bool,
    bound: f64,
}

/// What one training run contributes that does not depend on the policy.
#[derive(Debug, Clone)]
struct Run {
    neg_ke: f64,
    /// `x_r(t_k)`, `k = 0 … N`.
    xr: Vec<f64>,
    /// `x_0(t_k)` with derivatives, `k = 0 … N−1`.
    cmd: Vec<Ref1>,
    /// `σ z_k`, `k = 0 … N` (empty without noise).
    noise: Vec<f64>,
    /// The first sample at which the reference is non-finite or beyond the divergence bound
    /// (the scalar loop's [`crate::error::Fault::Reference`]): every lane stops there.
    ref_fault: Option<usize>,
}

/// The 1-DOF kernel for a list of setups (one per training run; they must share everything but
/// the stiffness, command, seed and stream).
#[derive(Debug, Clone)]
pub struct MassKernel {
    c: Consts,
    runs: Vec<Run>,
    simd: SimdPath,
}

impl MassKernel {
    /// Precomputes the reference, command and noise of each setup; blocks run on `simd` where
    /// this CPU supports it, else on the portable path.
    ///
    /// # Panics
    /// If a setup's stiffness is not constant (the training set's are), or the setups differ in
    /// anything but stiffness, command, seed and stream.
    pub fn new(setups: &[MassSetup], simd: SimdPath) -> Self {
        let first = &setups[0];
        let sim = first.sim;
        let t = sim.timing;
        let h = t.plant_step();
        let laws = first.laws();
        let g = first.target;
        let steps = sim.sensor.delay / h;
        let rounded = steps.round();
        let (whole, frac) = if (steps - rounded).abs() < 1e-9 {
            (rounded as usize, 0.0)
        } else {
            (steps.floor() as usize, steps - steps.floor())
        };
        let ratio = first.model_mass / g.inertia;
        let c = Consts {
            samples: sim.samples,
            dt: t.sample_period,
            h,
            half: 0.5 * h,
            h6: h / 6.0,
            substeps: t.substeps,
            period: t.period_samples,
            kp: first.servo.kp,
            kv: first.servo.kv,
            inv_m: 1.0 / first.plant.mass,
            neg_cv: -first.plant.viscous,
            phi: first.plant.coulomb / first.plant.mass,
            model_mass: first.model_mass,
            ratio,
            ratio_m1: ratio - 1.0,
            dd: g.damping,
            kd: g.stiffness,
            inv_dt: 1.0 / t.sample_period,
            kv_over_model: first.servo.kv / first.model_mass,
            zoh: Zoh2::new(g.inertia, g.damping, g.stiffness, t.sample_period),
            delay_whole: whole,
            delay_frac: frac,
            noisy: sim.sensor.noise > 0.0,
            bound: sim.divergence_bound,
        };
        debug_assert_eq!(laws.target, g);
        // Each run's reference, command and noise, in parallel (a sweep has hundreds).
        let runs = setups
            .par_iter()
            .map(|s| {
                assert!(
                    differs_only_in_environment(s, first),
                    "the runs of a batch share all but stiffness, command and noise stream"
                );
                Run::new(s)
            })
            .collect();
        Self {
            c,
            runs,
            simd: simd.supported(),
        }
    }

    /// Number of runs.
    pub fn runs(&self) -> usize {
        self.runs.len()
    }

    /// The path the blocks run on.
    pub fn simd(&self) -> SimdPath {
        self.simd
    }

    /// The full block width of the path: [`WIDTH_AVX512`] or [`WIDTH_PORTABLE`].
    pub fn width(&self) -> usize {
        match self.simd {
            SimdPath::Avx512 => WIDTH_AVX512,
            SimdPath::Portable => WIDTH_PORTABLE,
        }
    }

    /// Simulates run `run` for up to `W` policies (`duties`), calling
    /// `observe(k, x, v, e, alive)` at every sample that is measured, `e = x − x_r` the error
    /// the cost sums. `W` is [`Self::width`] for full blocks and [`NARROW`]
    /// for a population's remainder; any width and either path compute the same numbers.
    pub fn block<const W: usize, O: FnMut(usize, &Lanes<W>, &Lanes<W>, &Lanes<W>, &Mask<W>)>(
        &self,
        run: usize,
        duties: &[LaneDuty],
        observe: O,
    ) -> [LaneResult; W] {
        dispatch(
            self.simd,
            MassBlock {
                kernel: self,
                run,
                duties,
                observe,
            },
        )
    }

    /// [`Self::block`]'s body, inlined into the dispatching function of each path.
    #[inline(always)]
    fn block_body<const W: usize, O: FnMut(usize, &Lanes<W>, &Lanes<W>, &Lanes<W>, &Mask<W>)>(
        &self,
        run: usize,
        duties: &[LaneDuty],
        mut observe: O,
    ) -> [LaneResult; W] {
        assert!(!duties.is_empty() && duties.len() <= W);
        let c = &self.c;
        let r = &self.runs[run];
        let lane = |i: usize| &duties[i.min(duties.len() - 1)];
        let nk = r.neg_ke;
        let n = c.samples;
        let p = c.period;
        // Lane state.
        let mut x = Lanes::<W>::splat(0.0);
        let mut v = Lanes::<W>::splat(0.0);
        let mut ae = Lanes::<W>::splat(0.0);
        let mut aed = Lanes::<W>::splat(0.0);
        let mut last_effort = Lanes::<W>::splat(0.0);
        let mut last_adm: Mask<W> = [false; W];
        let mut last_imp: Mask<W> = [false; W];
        let mut start = [0u32; W];
        let mut alive: Mask<W> = [true; W];
        let mut samples = [0usize; W];
        let (mut sum, mut first, mut last) = (
            Lanes::<W>::splat(0.0),
            Lanes::<W>::splat(0.0),
            Lanes::<W>::splat(0.0),
        );
        // The force delay line at the plant step (as `ForceSensor`), shared index, lane values.
        let len = c.delay_whole + 2;
        let mut ring = vec![Lanes::<W>::splat(0.0); len];
        ring[0] = nk * x;
        let (mut head, mut filled) = (0usize, 1usize);
        let back = |ring: &[Lanes<W>], head: usize, filled: usize, b: usize| {
            if b >= filled {
                Lanes::<W>::splat(0.0)
            } else {
                ring[(head + len - b) % len]
            }
        };
        let mut slot = 0u32;
        let (cx_imp, cx_adm) = (nk * c.inv_m, (nk - c.kp) * c.inv_m);
        let (cv_imp, cv_adm) = (c.neg_cv * c.inv_m, (c.neg_cv - c.kv) * c.inv_m);
        for k in 0..=n {
            // Divergence: a lane that leaves the bound or turns non-finite stops counting.
            // The reference leaving the bound ends every lane (as the scalar loop, after the
            // plant's check).
            let ref_bad = r.ref_fault == Some(k);
            let mut bad: Mask<W> = [false; W];
            for i in 0..W {
                bad[i] = !(x.0[i].abs() <= c.bound && v.0[i].is_finite()) || ref_bad;
            }
            if any(&bad) {
                for i in 0..W {
                    if bad[i] && alive[i] {
                        alive[i] = false;
                        x.0[i] = 0.0;
                        v.0[i] = 0.0;
                        ae.0[i] = 0.0;
                        aed.0[i] = 0.0;
                        last_effort.0[i] = 0.0;
                    }
                }
            }
            for i in 0..W {
                samples[i] += usize::from(alive[i]);
            }
            if !any(&alive) {
                break;
            }
            // Cost (eq 4.1, trapezoid): the sum of e², with the first and last terms kept.
            let err = x - r.xr[k];
            observe(k, &x, &v, &err, &alive);
            let e2 = err * err;
            if k == 0 {
                first = e2;
            }
            last = e2;
            sum = sum + e2;
            // Sensor: delayed true force plus this sample's noise.
            let a = back(&ring, head, filled, c.delay_whole);
            let mut meas = if c.delay_frac == 0.0 {
                a
            } else {
                a * (1.0 - c.delay_frac)
                    + back(&ring, head, filled, c.delay_whole + 1) * c.delay_frac
            };
            if c.noisy {
                meas = meas + r.noise[k];
            }
            if k == n {
                break;
            }
            let cmd = r.cmd[k];
            // The duty is chosen at the period's first sample and held (eq 2.9).
            if slot == 0 {
                for (i, st) in start.iter_mut().enumerate() {
                    let na = match lane(i) {
                        LaneDuty::Fixed(na) => *na,
                        LaneDuty::Neural(net) => {
                            quantize(net.eval(&[x.0[i], v.0[i], meas.0[i]]), p)
                        }
                    };
                    *st = p - na;
                }
            }
            let mut adm: Mask<W> = [false; W];
            for i in 0..W {
                adm[i] = slot >= start[i];
            }
            slot += 1;
            if slot == p {
                slot = 0;
            }
            // Impedance law (eq 2.5 with the model mass).
            let f = (c.ratio_m1 * meas + c.model_mass * cmd.acc)
                - c.ratio * (c.dd * (v - cmd.vel) + c.kd * (x - cmd.pos));
            // The admittance state: kept, transferred from impedance (eq 2.12–2.13), or, at a
            // run's first sample, the plant's.
            let (e, ed) = if k == 0 {
                (x - cmd.pos, v - cmd.vel)
            } else {
                let transfer = and(&adm, &last_imp);
                if any(&transfer) {
                    let rate = (f - last_effort) * c.inv_dt;
                    let xd = x + (f + c.kv * v) / c.kp;
                    let vd = v + (rate + c.kv_over_model * (f + meas)) / c.kp;
                    (
                        Lanes::<W>::select(&last_adm, ae, xd - cmd.pos),
                        Lanes::<W>::select(&last_adm, aed, vd - cmd.vel),
                    )
                } else {
                    (ae, aed)
                }
            };
            let spx = cmd.pos + e;
            let spv = cmd.vel + ed;
            let z = &c.zoh;
            ae = (z.phi[(0, 0)] * e + z.phi[(0, 1)] * ed) + z.gamma[0] * meas;
            aed = (z.phi[(1, 0)] * e + z.phi[(1, 1)] * ed) + z.gamma[1] * meas;
            last_effort = Lanes::<W>::select(&adm, last_effort, f);
            last_adm = adm;
            last_imp = not(&adm);
            // Plant: substeps RK4 steps with the command held, the force recorded after each.
            let aff = Affine {
                c0: Lanes::<W>::select(&adm, (c.kp * spx) * c.inv_m, f * c.inv_m),
                c1: Lanes::<W>::select(&adm, (c.kp * spv) * c.inv_m, Lanes::<W>::splat(0.0)),
                cx: Lanes::<W>::select(&adm, Lanes::<W>::splat(cx_adm), Lanes::<W>::splat(cx_imp)),
                cv: Lanes::<W>::select(&adm, Lanes::<W>::splat(cv_adm), Lanes::<W>::splat(cv_imp)),
            };
            let t = k as f64 * c.dt;
            for s in 0..c.substeps {
                let ts = t + f64::from(s) * c.h;
                let tau = [ts - t, (ts + c.half) - t, (ts + c.h) - t];
                (x, v) = rk4(c, &aff, x, v, tau);
                head += 1;
                if head == len {
                    head = 0;
                }
                ring[head] = nk * x;
                if filled < len {
                    filled += 1;
                }
            }
        }
        let mut out = [LaneResult::default(); W];
        for i in 0..W {
            let finished = alive[i];
            out[i] = LaneResult {
                cost: finished.then(|| {
                    if samples[i] < 2 {
                        0.0
                    } else {
                        0.5 * c.dt * (sum.0[i] - 0.5 * (first.0[i] + last.0[i]))
                    }
                }),
                samples: samples[i],
                failed: false,
            };
        }
        out
    }
}

/// A block's arguments, for [`dispatch`].
struct MassBlock<'a, const W: usize, O> {
    kernel: &'a MassKernel,
    run: usize,
    duties: &'a [LaneDuty],
    observe: O,
}

impl<const W: usize, O: FnMut(usize, &Lanes<W>, &Lanes<W>, &Lanes<W>, &Mask<W>)> Job
    for MassBlock<'_, W, O>
{
    type Out = [LaneResult; W];
    #[inline(always)]
    fn run(self) -> Self::Out {
        self.kernel
            .block_body::<W, O>(self.run, self.duties, self.observe)
    }
}

impl Run {
    fn new(s: &MassSetup) -> Self {
        let sim = &s.sim;
        let t = sim.timing;
        let h = t.plant_step();
        let ke = s
            .stiffness
            .constant()
            .expect("a training run has a constant stiffness");
        let task = s.task();
        let n = sim.samples;
        // The reference, integrated exactly as the simulator integrates it.
        let mut reference = Reference::new(task.target);
        let mut xr = Vec::with_capacity(n + 1);
        let mut cmd = Vec::with_capacity(n);
        let mut ref_fault = None;
        for k in 0..=n {
            xr.push(reference.position());
            if ref_fault.is_none() && !reference_ok(&reference, sim.divergence_bound) {
                ref_fault = Some(k);
            }
            if k == n {
                break;
            }
            let tk = k as f64 * t.sample_period;
            cmd.push(task.command.eval(tk));
            for st in 0..t.substeps {
                reference.step(
                    tk + f64::from(st) * h,
                    h,
                    &s.stiffness,
                    &Contact::BILATERAL,
                    &task.command,
                );
            }
        }
        // The sensor's draws: one standard normal per sample, scaled by σ.
        let noise = if sim.sensor.noise > 0.0 {
            let mut rng = ChaCha8Rng::seed_from_u64(sim.seed);
            rng.set_stream(sim.stream);
            (0..=n)
                .map(|_| {
                    let z: f64 = rng.sample(StandardNormal);
                    sim.sensor.noise * z
                })
                .collect()
        } else {
            Vec::new()
        };
        Self {
            neg_ke: -ke,
            xr,
            cmd,
            noise,
            ref_fault,
        }
    }
}

/// The acceleration `ẍ = c(τ) + c_x x + c_v v − φ sign(v)` over one sample in every lane, its
/// coefficients fixed by the lane's phase: impedance `c(τ) = F/m`, `c_x = −k_e/m`,
/// `c_v = −c_v/m`; admittance `c(τ) = k_p (x_d + ẋ_d τ)/m`, `c_x = −(k_p + k_e)/m`,
/// `c_v = −(k_v + c_v)/m` (eq 2.17 with eq 2.6); `φ = F_c/m`.
#[derive(Clone, Copy)]
struct Affine<const W: usize> {
    c0: Lanes<W>,
    c1: Lanes<W>,
    cx: Lanes<W>,
    cv: Lanes<W>,
}

/// `ẍ` at a stage, with `ct = c(τ)` of the stage's time.
#[inline(always)]
fn acc<const W: usize>(
    c: &Consts,
    a: &Affine<W>,
    ct: Lanes<W>,
    x: Lanes<W>,
    v: Lanes<W>,
) -> Lanes<W> {
    a.cv.mul_add(v, a.cx.mul_add(x, ct)) - v.sign_times(c.phi)
}

/// One classic RK4 step of the plant in every lane (as [`crate::integrate::rk4`]).
#[inline(always)]
fn rk4<const W: usize>(
    c: &Consts,
    a: &Affine<W>,
    x: Lanes<W>,
    v: Lanes<W>,
    tau: [f64; 3],
) -> (Lanes<W>, Lanes<W>) {
    let (half, h, h6) = (Lanes::splat(c.half), Lanes::splat(c.h), Lanes::splat(c.h6));
    let ct0 = a.c1.mul_add(Lanes::splat(tau[0]), a.c0);
    let ct1 = a.c1.mul_add(Lanes::splat(tau[1]), a.c0);
    let ct2 = a.c1.mul_add(Lanes::splat(tau[2]), a.c0);
    let k1 = acc(c, a, ct0, x, v);
    let (x2, v2) = (v.mul_add(half, x), k1.mul_add(half, v));
    let k2 = acc(c, a, ct1, x2, v2);
    let (x3, v3) = (v2.mul_add(half, x), k2.mul_add(half, v));
    let k3 = acc(c, a, ct1, x3, v3);
    let (x4, v4) = (v3.mul_add(h, x), k3.mul_add(h, v));
    let k4 = acc(c, a, ct2, x4, v4);
    let two = Lanes::splat(2.0);
    (
        ((v2 + v3).mul_add(two, v) + v4).mul_add(h6, x),
        ((k2 + k3).mul_add(two, k1) + k4).mul_add(h6, v),
    )
}
