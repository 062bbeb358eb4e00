//! The batched arm kernel: `W` runs of one training run's wall, each with its own duty policy,
//! stepped together in structure-of-arrays lanes.
//!
//! It transcribes, lane by lane, what [`crate::sim::simulate`] computes for
//! [`crate::control::Hybrid`] with [`crate::arm::ArmLaws`] on [`crate::arm::ArmPlant`] (MODEL §5,
//! §7–§9): the dynamics of eq 3.1–3.4 with joint friction and the wall, the computed-torque
//! impedance law (eq 3.12), the Cartesian admittance model with inverse kinematics and the joint
//! servo (eq 3.13–3.16), the joint-space transfer, the delayed noisy force sensor and the cost. The
//! differences are rounding only: sines, cosines and `atan2` come from the vectorised
//! [`super::vmath`] (within 2 ulp of libm), within a plant step they rotate from the step's
//! first stage, and the configuration's sines and cosines at the end of a plant step are reused
//! by the next step's first stage (the scalar code computes them twice). The tests compare costs
//! and states with the scalar simulator.

// Lane loops index several arrays in step: the index form is what vectorises, and reads best.
#![allow(clippy::needless_range_loop)]

use super::vmath::{ROTATE_LIMIT, atan2, rotate, sin_cos};
use super::{LaneDuty, LaneResult, reference_ok};
use crate::arm::{ArmDynamics, ArmSetup, SINGULAR_DET, Trig};
use crate::contact::Contact;
use crate::integrate::Zoh2;
use crate::policy::quantize;
use crate::reference::Reference;
use crate::setup::differs_only_in_environment;
use crate::train::lanes::{Lanes, Mask, and, any, not};
use crate::train::simd::{Job, SimdPath, dispatch};
use nalgebra::Vector2;
use rand::RngExt;
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;
use std::f64::consts::{PI, TAU};

/// Lanes per block.
pub const WIDTH: usize = 8;

type L = Lanes<WIDTH>;
type M = Mask<WIDTH>;

/// The coefficients of `M`, `C`, `G` (read through [`ArmDynamics`]' public evaluations).
#[derive(Debug, Clone, Copy)]
struct Dyn {
    m11: f64,
    m12: f64,
    m22: f64,
    coupling: f64,
    g1: f64,
    g2: f64,
}

impl Dyn {
    fn of(d: &ArmDynamics) -> Self {
        let tr = |s1, c1, s2, c2, s12, c12| Trig {
            s1,
            c1,
            s2,
            c2,
            s12,
            c12,
        };
        let m = d.inertia_at(&tr(0.0, 1.0, 0.0, 0.0, 0.0, 0.0));
        Self {
            m11: m[(0, 0)],
            m12: m[(0, 1)],
            m22: m[(1, 1)],
            coupling: d
                .coriolis_torque_at(&tr(0.0, 1.0, 1.0, 0.0, 0.0, 0.0), &Vector2::new(1.0, 0.0))[1],
            g1: d.gravity_at(&tr(0.0, 1.0, 0.0, 0.0, 0.0, 0.0))[0],
            g2: d.gravity_at(&tr(0.0, 0.0, 0.0, 0.0, 0.0, 1.0))[1],
        }
    }
}

/// Sines and cosines of a configuration, per lane.
#[derive(Clone, Copy)]
struct TrigL {
    s1: L,
    c1: L,
    s2: L,
    c2: L,
    s12: L,
    c12: L,
}

#[inline(always)]
fn trig(q1: L, q2: L) -> TrigL {
    let (s1, c1) = sin_cos(q1);
    let (s2, c2) = sin_cos(q2);
    TrigL {
        s1,
        c1,
        s2,
        c2,
        s12: s1 * c2 + c1 * s2,
        c12: c1 * c2 - s1 * s2,
    }
}

/// The sines and cosines at `(q1, q2)` by rotation from those at `(r1, r2)`, or in full where a
/// step exceeds the rotation's range. On every path: the rotation measured faster than the full
/// evaluation on the portable (by about 30 %) and on the AVX-512 path (by a third, BENCHMARKS.md),
/// and one choice for all keeps the paths' results bit-identical.
#[inline(always)]
fn trig_near(q1: L, q2: L, r1: L, r2: L, rt: &TrigL) -> TrigL {
    let (d1, d2) = (q1 - r1, q2 - r2);
    if any(&d1.abs().gt(ROTATE_LIMIT)) || any(&d2.abs().gt(ROTATE_LIMIT)) {
        return trig(q1, q2);
    }
    let (s1, c1) = rotate(rt.s1, rt.c1, d1);
    let (s2, c2) = rotate(rt.s2, rt.c2, d2);
    TrigL {
        s1,
        c1,
        s2,
        c2,
        s12: s1 * c2 + c1 * s2,
        c12: c1 * c2 - s1 * s2,
    }
}

/// Link lengths.
#[derive(Debug, Clone, Copy)]
struct Links {
    l1: f64,
    l2: f64,
}

impl Links {
    #[inline(always)]
    fn position(&self, t: &TrigL) -> (L, L) {
        (
            self.l1 * t.c1 + self.l2 * t.c12,
            self.l1 * t.s1 + self.l2 * t.s12,
        )
    }
    #[inline(always)]
    fn velocity(&self, t: &TrigL, w: (L, L)) -> (L, L) {
        let (w1, w12) = (w.0, w.0 + w.1);
        (
            -self.l1 * t.s1 * w1 - self.l2 * t.s12 * w12,
            self.l1 * t.c1 * w1 + self.l2 * t.c12 * w12,
        )
    }
    #[inline(always)]
    fn jdot_qdot(&self, t: &TrigL, w: (L, L)) -> (L, L) {
        let s = w.0 + w.1;
        let (w1, w12) = (w.0 * w.0, s * s);
        (
            -self.l1 * t.c1 * w1 - self.l2 * t.c12 * w12,
            -self.l1 * t.s1 * w1 - self.l2 * t.s12 * w12,
        )
    }
    /// `J⁻¹ v`.
    #[inline(always)]
    fn solve(&self, t: &TrigL, v: (L, L)) -> (L, L) {
        let (a, b) = (self.l2 * t.s12, self.l2 * t.c12);
        let (j11, j12, j21, j22) = (-self.l1 * t.s1 - a, -a, self.l1 * t.c1 + b, b);
        let inv = 1.0 / ((self.l1 * self.l2) * t.s2);
        ((j22 * v.0 - j12 * v.1) * inv, (j11 * v.1 - j21 * v.0) * inv)
    }
    /// `Jᵀ f`.
    #[inline(always)]
    fn transpose_times(&self, t: &TrigL, f: (L, L)) -> (L, L) {
        let (a, b) = (self.l2 * t.s12, self.l2 * t.c12);
        (
            (-self.l1 * t.s1 - a) * f.0 + (self.l1 * t.c1 + b) * f.1,
            -a * f.0 + b * f.1,
        )
    }
}

impl Dyn {
    #[inline(always)]
    fn coriolis(&self, t: &TrigL, w: (L, L)) -> (L, L) {
        let h = self.coupling * t.s2;
        (-h * w.1 * (2.0 * w.0 + w.1), h * w.0 * w.0)
    }
    #[inline(always)]
    fn gravity(&self, t: &TrigL) -> (L, L) {
        (self.g1 * t.c1 + self.g2 * t.c12, self.g2 * t.c12)
    }
    /// `M⁻¹ b`.
    #[inline(always)]
    fn solve(&self, t: &TrigL, b: (L, L)) -> (L, L) {
        let a = self.m11 + 2.0 * self.coupling * t.c2;
        let c = self.m12 + self.coupling * t.c2;
        let d = self.m22;
        let inv = 1.0 / (a * d - c * c);
        ((d * b.0 - c * b.1) * inv, (a * b.1 - c * b.0) * inv)
    }
    /// `M v`.
    #[inline(always)]
    fn times(&self, t: &TrigL, v: (L, L)) -> (L, L) {
        let a = self.m11 + 2.0 * self.coupling * t.c2;
        let c = self.m12 + self.coupling * t.c2;
        (a * v.0 + c * v.1, c * v.0 + self.m22 * v.1)
    }
}

#[inline(always)]
fn add(a: (L, L), b: (L, L)) -> (L, L) {
    (a.0 + b.0, a.1 + b.1)
}
#[inline(always)]
fn sub(a: (L, L), b: (L, L)) -> (L, L) {
    (a.0 - b.0, a.1 - b.1)
}
#[inline(always)]
fn sel(m: &M, a: (L, L), b: (L, L)) -> (L, L) {
    (L::select(m, a.0, b.0), L::select(m, a.1, b.1))
}

/// The constants of the training set's arm runs.
#[derive(Debug, Clone, Copy)]
struct Consts {
    samples: usize,
    dt: f64,
    h: f64,
    half: f64,
    h6: f64,
    substeps: u32,
    period: u32,
    truth: Dyn,
    links: Links,
    viscous: f64,
    coulomb: f64,
    kp: [f64; 2],
    kv: [f64; 2],
    servo_model: Dyn,
    model: Dyn,
    model_links: Links,
    normal: [f64; 2],
    tangent: [f64; 2],
    contact: [f64; 2],
    dn: f64,
    kn: f64,
    inv_mn: f64,
    dt_: f64,
    kt: f64,
    inv_mt: f64,
    zoh_n: Zoh2,
    zoh_t: Zoh2,
    inv_dt: f64,
    delay_whole: usize,
    delay_frac: f64,
    noisy: bool,
    bound: f64,
    q0: [f64; 2],
}

impl Consts {
    /// `(n̂·v, t̂·v)`.
    #[inline(always)]
    fn env_of(&self, v: (L, L)) -> (L, L) {
        (
            self.normal[0] * v.0 + self.normal[1] * v.1,
            self.tangent[0] * v.0 + self.tangent[1] * v.1,
        )
    }
    /// `n̂ a + t̂ b`.
    #[inline(always)]
    fn base_of(&self, a: L, b: L) -> (L, L) {
        (
            self.normal[0] * a + self.tangent[0] * b,
            self.normal[1] * a + self.tangent[1] * b,
        )
    }
    /// The wall's force `−k_e n̂ n̂ᵀ (p − p_c)` at position `p`.
    #[inline(always)]
    fn wall_force(&self, nk: f64, p: (L, L)) -> (L, L) {
        let d = self.normal[0] * (p.0 - self.contact[0]) + self.normal[1] * (p.1 - self.contact[1]);
        let m = nk * d;
        (self.normal[0] * m, self.normal[1] * m)
    }
}

/// What one training run contributes that does not depend on the policy.
#[derive(Debug, Clone)]
struct Run {
    neg_ke: f64,
    xr: Vec<f64>,
    /// `p_0, ṗ_0, p̈_0` (base frame) at each sample.
    cmd: Vec<[f64; 6]>,
    /// `σ z` per sample and component.
    noise: Vec<[f64; 2]>,
    /// The first sample at which the reference is non-finite or beyond the divergence bound
    /// (the scalar loop's [`crate::error::Fault::Reference`]): every lane stops there.
    ref_fault: Option<usize>,
}

/// The arm kernel for the setups of a training set.
#[derive(Debug, Clone)]
pub struct ArmKernel {
    c: Consts,
    runs: Vec<Run>,
    simd: SimdPath,
}

impl ArmKernel {
    /// Precomputes the reference, command and noise of each setup; blocks run on `simd` where
    /// this CPU supports it, else on the portable path.
    ///
    /// # Panics
    /// If a setup's stiffness is not constant, or the setups differ in anything but stiffness,
    /// command, seed and stream.
    pub fn new(setups: &[ArmSetup], simd: SimdPath) -> Self {
        let first = &setups[0];
        let sim = first.sim;
        let t = sim.timing;
        let h = t.plant_step();
        let plant = first.plant();
        let laws = first.laws();
        let steps = sim.sensor.delay / h;
        let rounded = steps.round();
        let (whole, frac) = if (steps - rounded).abs() < 1e-9 {
            (rounded as usize, 0.0)
        } else {
            (steps.floor() as usize, steps - steps.floor())
        };
        let wall = plant.wall();
        let tg = laws.target();
        let c = Consts {
            samples: sim.samples,
            dt: t.sample_period,
            h,
            half: 0.5 * h,
            h6: h / 6.0,
            substeps: t.substeps,
            period: t.period_samples,
            truth: Dyn::of(plant.dynamics()),
            links: Links {
                l1: plant.linkage().l1,
                l2: plant.linkage().l2,
            },
            viscous: first.friction.viscous,
            coulomb: first.friction.coulomb,
            kp: [first.servo.kp[0], first.servo.kp[1]],
            kv: [first.servo.kv[0], first.servo.kv[1]],
            servo_model: Dyn::of(&ArmDynamics::new(&first.model)),
            model: Dyn::of(laws.dynamics()),
            model_links: Links {
                l1: laws.linkage().l1,
                l2: laws.linkage().l2,
            },
            normal: [wall.normal()[0], wall.normal()[1]],
            tangent: [wall.tangent()[0], wall.tangent()[1]],
            contact: [wall.contact()[0], wall.contact()[1]],
            dn: tg.normal.damping,
            kn: tg.normal.stiffness,
            inv_mn: 1.0 / tg.normal.inertia,
            dt_: tg.tangential.damping,
            kt: tg.tangential.stiffness,
            inv_mt: 1.0 / tg.tangential.inertia,
            zoh_n: Zoh2::new(
                tg.normal.inertia,
                tg.normal.damping,
                tg.normal.stiffness,
                t.sample_period,
            ),
            zoh_t: Zoh2::new(
                tg.tangential.inertia,
                tg.tangential.damping,
                tg.tangential.stiffness,
                t.sample_period,
            ),
            inv_dt: 1.0 / t.sample_period,
            delay_whole: whole,
            delay_frac: frac,
            noisy: sim.sensor.noise > 0.0,
            bound: sim.divergence_bound,
            q0: [first.initial[0], first.initial[1]],
        };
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

    /// Simulates run `run` for up to `WIDTH` policies, calling `observe(k, state, e, alive)`
    /// with `[q1, q2, q̇1, q̇2]` and the normal error `e = x − x_r` the cost sums at every
    /// sample that is measured.
    ///
    /// Both paths ([`SimdPath`]) run the same lane operations: the results are bit-identical.
    pub fn block<O: FnMut(usize, &[L; 4], &L, &M)>(
        &self,
        run: usize,
        duties: &[LaneDuty],
        observe: O,
    ) -> [LaneResult; WIDTH] {
        dispatch(
            self.simd,
            ArmBlock {
                kernel: self,
                run,
                duties,
                observe,
            },
        )
    }

    /// [`Self::block`]'s body, inlined into the dispatching function of each path.
    #[inline(always)]
    fn block_body<O: FnMut(usize, &[L; 4], &L, &M)>(
        &self,
        run: usize,
        duties: &[LaneDuty],
        mut observe: O,
    ) -> [LaneResult; WIDTH] {
        assert!(!duties.is_empty() && duties.len() <= WIDTH);
        let c = &self.c;
        let r = &self.runs[run];
        let lane = |i: usize| &duties[i.min(duties.len() - 1)];
        let nk = r.neg_ke;
        let n = c.samples;
        let p = c.period;
        let mut q1 = L::splat(c.q0[0]);
        let mut q2 = L::splat(c.q0[1]);
        let mut w1 = L::splat(0.0);
        let mut w2 = L::splat(0.0);
        let mut ae = (L::splat(0.0), L::splat(0.0));
        let mut aed = (L::splat(0.0), L::splat(0.0));
        let mut last_effort = (L::splat(0.0), L::splat(0.0));
        let mut last_adm: M = [false; WIDTH];
        let mut last_imp: M = [false; WIDTH];
        let mut start = [0u32; WIDTH];
        let mut alive: M = [true; WIDTH];
        let mut failed: M = [false; WIDTH];
        let mut samples = [0usize; WIDTH];
        let (mut sum, mut first, mut last) = (L::splat(0.0), L::splat(0.0), L::splat(0.0));
        let mut tr = trig(q1, q2);
        // The force delay line at the plant step, as `ForceSensor`.
        let len = c.delay_whole + 2;
        let mut ring = vec![(L::splat(0.0), L::splat(0.0)); len];
        ring[0] = c.wall_force(nk, c.links.position(&tr));
        let (mut head, mut filled) = (0usize, 1usize);
        let back = |ring: &[(L, L)], head: usize, filled: usize, b: usize| {
            if b >= filled {
                (L::splat(0.0), L::splat(0.0))
            } else {
                ring[(head + len - b) % len]
            }
        };
        let mut slot = 0u32;
        let ml = &c.model_links;
        for k in 0..=n {
            // Divergence: a non-finite state or a normal displacement beyond the bound.
            let pos = c.links.position(&tr);
            let xe = c.normal[0] * (pos.0 - c.contact[0]) + c.normal[1] * (pos.1 - c.contact[1]);
            // The reference leaving the bound ends every lane (as the scalar loop).
            let ref_bad = r.ref_fault == Some(k);
            let mut bad: M = [false; WIDTH];
            for i in 0..WIDTH {
                let finite = q1.0[i].is_finite()
                    && q2.0[i].is_finite()
                    && w1.0[i].is_finite()
                    && w2.0[i].is_finite();
                bad[i] = !(finite && xe.0[i].abs() <= c.bound) || ref_bad;
            }
            if any(&bad) {
                for i in 0..WIDTH {
                    if bad[i] && alive[i] {
                        alive[i] = false;
                    }
                }
            }
            // Dead lanes rest at the initial configuration, so they stay finite.
            for i in 0..WIDTH {
                if !alive[i] {
                    (q1.0[i], q2.0[i], w1.0[i], w2.0[i]) = (c.q0[0], c.q0[1], 0.0, 0.0);
                    ae = zero_lane(ae, i);
                    aed = zero_lane(aed, i);
                    last_effort = zero_lane(last_effort, i);
                }
            }
            if any(&bad) {
                tr = trig(q1, q2);
            }
            for i in 0..WIDTH {
                samples[i] += usize::from(alive[i]);
            }
            if !any(&alive) {
                break;
            }
            let err = xe - r.xr[k];
            observe(k, &[q1, q2, w1, w2], &err, &alive);
            let e2 = err * err;
            if k == 0 {
                first = e2;
            }
            last = e2;
            sum = sum + e2;
            // Sensor: delayed true force plus this sample's noise, per component.
            let a = back(&ring, head, filled, c.delay_whole);
            let mut f = if c.delay_frac == 0.0 {
                a
            } else {
                let b = back(&ring, head, filled, c.delay_whole + 1);
                (
                    a.0 * (1.0 - c.delay_frac) + b.0 * c.delay_frac,
                    a.1 * (1.0 - c.delay_frac) + b.1 * c.delay_frac,
                )
            };
            if c.noisy {
                f = (f.0 + r.noise[k][0], f.1 + r.noise[k][1]);
            }
            if k == n {
                break;
            }
            let cm = r.cmd[k];
            let (p0, v0, a0) = ((cm[0], cm[1]), (cm[2], cm[3]), (cm[4], cm[5]));
            let w = (w1, w2);
            // The model's kinematics at the measured configuration.
            let mp = ml.position(&tr);
            let mv = ml.velocity(&tr, w);
            // The duty at the period's first sample, from (x, ẋ, F_x, y, ẏ, F_y).
            if slot == 0 {
                for (i, st) in start.iter_mut().enumerate() {
                    let na = match lane(i) {
                        LaneDuty::Fixed(na) => *na,
                        LaneDuty::Neural(net) => quantize(
                            net.eval(&[
                                mp.0.0[i] - c.contact[0],
                                mv.0.0[i],
                                f.0.0[i],
                                mp.1.0[i] - c.contact[1],
                                mv.1.0[i],
                                f.1.0[i],
                            ]),
                            p,
                        ),
                    };
                    *st = p - na;
                }
            }
            let mut adm: M = [false; WIDTH];
            for i in 0..WIDTH {
                adm[i] = slot >= start[i];
            }
            slot += 1;
            if slot == p {
                slot = 0;
            }
            // Impedance law (eq 3.12, computed torque with the model).
            let e = (mp.0 - p0.0, mp.1 - p0.1);
            let ed = (mv.0 - v0.0, mv.1 - v0.1);
            let (en, et) = c.env_of(e);
            let (vn, vt) = c.env_of(ed);
            let (fnn, ftt) = c.env_of(f);
            let an = ((fnn - c.dn * vn) - c.kn * en) * c.inv_mn;
            let at = ((ftt - c.dt_ * vt) - c.kt * et) * c.inv_mt;
            let env = c.base_of(an, at);
            let xdd = (a0.0 + env.0, a0.1 + env.1);
            let qdd = ml.solve(&tr, sub(xdd, ml.jdot_qdot(&tr, w)));
            let tau = sub(
                add(
                    add(c.model.times(&tr, qdd), c.model.coriolis(&tr, w)),
                    c.model.gravity(&tr),
                ),
                ml.transpose_times(&tr, f),
            );
            // The admittance state: kept, transferred, or at the first sample the plant's.
            let (se, sed) = if k == 0 {
                (e, ed)
            } else {
                let transfer = and(&adm, &last_imp);
                if any(&transfer) {
                    let rate = (
                        (tau.0 - last_effort.0) * c.inv_dt,
                        (tau.1 - last_effort.1) * c.inv_dt,
                    );
                    let (te, ted) = self.transfer(&tr, w, f, tau, rate, (q1, q2), p0, v0);
                    (sel(&last_adm, ae, te), sel(&last_adm, aed, ted))
                } else {
                    (ae, aed)
                }
            };
            // The set-point: inverse kinematics near the measured configuration.
            let mut spq = (q1, q2);
            let mut spw = (L::splat(0.0), L::splat(0.0));
            if any(&adm) {
                let pd = (p0.0 + se.0, p0.1 + se.1);
                let vd = (v0.0 + sed.0, v0.1 + sed.1);
                let (qd, ok) = inverse_near(ml, pd, (q1, q2));
                for i in 0..WIDTH {
                    if adm[i] && !ok[i] && alive[i] {
                        // A control fault ends the run at this sample (counted, not costed).
                        alive[i] = false;
                        failed[i] = true;
                    }
                }
                let trd = trig(qd.0, qd.1);
                spw = ml.solve(&trd, vd);
                spq = qd;
            }
            // Advance the admittance model (exact ZOH per environment axis).
            let (en, et) = c.env_of(se);
            let (vn, vt) = c.env_of(sed);
            let (en2, vn2) = zoh(&c.zoh_n, en, vn, fnn);
            let (et2, vt2) = zoh(&c.zoh_t, et, vt, ftt);
            ae = c.base_of(en2, et2);
            aed = c.base_of(vn2, vt2);
            last_effort = sel(&adm, last_effort, tau);
            last_adm = adm;
            last_imp = not(&adm);
            if !any(&alive) {
                break;
            }
            // Plant: substeps RK4 steps with the command held; the force recorded after each.
            let held = Held {
                adm: &adm,
                tau,
                spq,
                spw,
            };
            // Within a plant step, sines and cosines rotate from the step's first stage; each
            // sample's are computed in full, so rounding accumulates over at most one sample.
            let t = k as f64 * c.dt;
            for s in 0..c.substeps {
                let ts = t + f64::from(s) * c.h;
                let taus = [ts - t, (ts + c.half) - t, (ts + c.h) - t];
                let x = [q1, q2, w1, w2];
                let (r1, r2, rt) = (q1, q2, tr);
                let k1 = deriv(c, nk, &held, taus[0], &x, &tr);
                let x2 = axpy(&x, &k1, c.half);
                let k2 = deriv(
                    c,
                    nk,
                    &held,
                    taus[1],
                    &x2,
                    &trig_near(x2[0], x2[1], r1, r2, &rt),
                );
                let x3 = axpy(&x, &k2, c.half);
                let k3 = deriv(
                    c,
                    nk,
                    &held,
                    taus[1],
                    &x3,
                    &trig_near(x3[0], x3[1], r1, r2, &rt),
                );
                let x4 = axpy(&x, &k3, c.h);
                let k4 = deriv(
                    c,
                    nk,
                    &held,
                    taus[2],
                    &x4,
                    &trig_near(x4[0], x4[1], r1, r2, &rt),
                );
                let mut xn = [L::splat(0.0); 4];
                for j in 0..4 {
                    xn[j] = x[j] + ((k1[j] + (k2[j] + k3[j]) * 2.0) + k4[j]) * c.h6;
                }
                [q1, q2, w1, w2] = xn;
                tr = if s + 1 == c.substeps {
                    trig(q1, q2)
                } else {
                    trig_near(q1, q2, r1, r2, &rt)
                };
                head += 1;
                if head == len {
                    head = 0;
                }
                ring[head] = c.wall_force(nk, c.links.position(&tr));
                if filled < len {
                    filled += 1;
                }
            }
        }
        let mut out = [LaneResult::default(); WIDTH];
        for i in 0..WIDTH {
            out[i] = LaneResult {
                cost: alive[i].then(|| {
                    if samples[i] < 2 {
                        0.0
                    } else {
                        0.5 * c.dt * (sum.0[i] - 0.5 * (first.0[i] + last.0[i]))
                    }
                }),
                samples: samples[i],
                failed: failed[i],
            };
        }
        out
    }

    /// The joint-space transfer (MODEL §9) and the admittance state it gives, relative to the
    /// command: `e = FK(q_d) − p_0`, `ė = J(q_d) q̇_d − ṗ_0`.
    #[allow(clippy::too_many_arguments)] // one argument per symbol of the transfer
    #[inline(always)]
    fn transfer(
        &self,
        tr: &TrigL,
        w: (L, L),
        f: (L, L),
        tau: (L, L),
        rate: (L, L),
        q: (L, L),
        p0: (f64, f64),
        v0: (f64, f64),
    ) -> ((L, L), (L, L)) {
        let c = &self.c;
        let ml = &c.model_links;
        let bias = add(c.model.coriolis(tr, w), c.model.gravity(tr));
        let qdd = c
            .model
            .solve(tr, sub(add(tau, ml.transpose_times(tr, f)), bias));
        let sq = (
            q.0 + (((tau.0 - bias.0) + c.kv[0] * w.0) / c.kp[0]),
            q.1 + (((tau.1 - bias.1) + c.kv[1] * w.1) / c.kp[1]),
        );
        let sw = (
            w.0 + ((rate.0 + c.kv[0] * qdd.0) / c.kp[0]),
            w.1 + ((rate.1 + c.kv[1] * qdd.1) / c.kp[1]),
        );
        let t2 = trig(sq.0, sq.1);
        let pd = ml.position(&t2);
        let vd = ml.velocity(&t2, sw);
        ((pd.0 - p0.0, pd.1 - p0.1), (vd.0 - v0.0, vd.1 - v0.1))
    }
}

/// A block's arguments, for [`dispatch`].
struct ArmBlock<'a, O> {
    kernel: &'a ArmKernel,
    run: usize,
    duties: &'a [LaneDuty],
    observe: O,
}

impl<O: FnMut(usize, &[L; 4], &L, &M)> Job for ArmBlock<'_, O> {
    type Out = [LaneResult; WIDTH];
    #[inline(always)]
    fn run(self) -> Self::Out {
        self.kernel
            .block_body::<O>(self.run, self.duties, self.observe)
    }
}

/// The drive's command held over a sample.
struct Held<'a> {
    adm: &'a M,
    tau: (L, L),
    spq: (L, L),
    spw: (L, L),
}

#[inline(always)]
fn axpy(x: &[L; 4], k: &[L; 4], h: f64) -> [L; 4] {
    [
        x[0] + k[0] * h,
        x[1] + k[1] * h,
        x[2] + k[2] * h,
        x[3] + k[3] * h,
    ]
}

#[inline(always)]
fn zero_lane(v: (L, L), i: usize) -> (L, L) {
    let (mut a, mut b) = v;
    a.0[i] = 0.0;
    b.0[i] = 0.0;
    (a, b)
}

#[inline(always)]
fn zoh(z: &Zoh2, e: L, ed: L, u: L) -> (L, L) {
    (
        (z.phi[(0, 0)] * e + z.phi[(0, 1)] * ed) + z.gamma[0] * u,
        (z.phi[(1, 0)] * e + z.phi[(1, 1)] * ed) + z.gamma[1] * u,
    )
}

/// `ẋ` of the arm (eq 3.18): `M q̈ + C q̇ + G = τ + Jᵀ F_ext + τ_f`, with the drive's torque
/// the held impedance command or the joint servo on the first-order-hold set-point (eq 3.16).
#[inline(always)]
fn deriv(c: &Consts, nk: f64, u: &Held<'_>, tau_t: f64, x: &[L; 4], tr: &TrigL) -> [L; 4] {
    let w = (x[2], x[3]);
    let target = (u.spq.0 + u.spw.0 * tau_t, u.spq.1 + u.spw.1 * tau_t);
    let servo = add(
        add(
            (
                c.kp[0] * (target.0 - x[0]) - c.kv[0] * w.0,
                c.kp[1] * (target.1 - x[1]) - c.kv[1] * w.1,
            ),
            c.servo_model.coriolis(tr, w),
        ),
        c.servo_model.gravity(tr),
    );
    let drive = sel(u.adm, servo, u.tau);
    let fext = c.wall_force(nk, c.links.position(tr));
    let tau_ext = c.links.transpose_times(tr, fext);
    let tau_f = (
        -c.viscous * w.0 - w.0.sign_times(c.coulomb),
        -c.viscous * w.1 - w.1.sign_times(c.coulomb),
    );
    let rhs = sub(
        sub(add(add(drive, tau_ext), tau_f), c.truth.coriolis(tr, w)),
        c.truth.gravity(tr),
    );
    let qdd = c.truth.solve(tr, rhs);
    [w.0, w.1, qdd.0, qdd.1]
}

/// Inverse kinematics on the elbow branch `q2 < 0` (eq 3.13–3.15), each angle within half a
/// turn of `near`; `ok` is false where the target is unreachable or singular.
#[inline(always)]
fn inverse_near(links: &Links, p: (L, L), near: (L, L)) -> ((L, L), M) {
    let (l1, l2) = (links.l1, links.l2);
    let c2 = (((p.0 * p.0 + p.1 * p.1) - l1 * l1) - l2 * l2) / (2.0 * l1 * l2);
    let mut ok: M = [false; WIDTH];
    let mut cc = c2;
    for i in 0..WIDTH {
        let v = c2.0[i];
        ok[i] = !v.is_nan() && v.abs() <= 1.0;
        if !ok[i] {
            cc.0[i] = 0.0;
        }
    }
    let s2 = (1.0 - cc * cc).map(f64::sqrt) * -1.0;
    for i in 0..WIDTH {
        ok[i] &= (l1 * l2 * s2.0[i]).abs() >= SINGULAR_DET;
    }
    let q2 = atan2(s2, cc);
    let mut q1 = atan2(p.1, p.0) - atan2(l2 * s2, l1 + l2 * cc);
    for i in 0..WIDTH {
        let v = q1.0[i];
        q1.0[i] = if v > PI {
            v - TAU
        } else if v <= -PI {
            v + TAU
        } else {
            v
        };
    }
    let wrap = |a: L, b: L| {
        let mut o = a;
        for i in 0..WIDTH {
            o.0[i] = a.0[i] + TAU * ((b.0[i] - a.0[i]) / TAU).round();
        }
        o
    };
    ((wrap(q1, near.0), wrap(q2, near.1)), ok)
}

impl Run {
    fn new(s: &ArmSetup) -> Self {
        let sim = &s.sim;
        let t = sim.timing;
        let h = t.plant_step();
        let ke = s
            .stiffness
            .constant()
            .expect("a training run has a constant stiffness");
        let task = s.task();
        let wall = s.wall();
        let (nv, pc) = (wall.normal(), wall.contact());
        let n = sim.samples;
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
            let r = task.command.eval(tk);
            let pos = pc + nv * r.pos;
            let vel = nv * r.vel;
            let acc = nv * r.acc;
            cmd.push([pos[0], pos[1], vel[0], vel[1], acc[0], acc[1]]);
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
        let noise = if sim.sensor.noise > 0.0 {
            let mut rng = ChaCha8Rng::seed_from_u64(sim.seed);
            rng.set_stream(sim.stream);
            (0..=n)
                .map(|_| {
                    let a: f64 = rng.sample(StandardNormal);
                    let b: f64 = rng.sample(StandardNormal);
                    [sim.sensor.noise * a, sim.sensor.noise * b]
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
