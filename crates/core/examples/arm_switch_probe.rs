//! Why one impedance sample per switching period costs the arm in soft contact: experiments.
//!
//! Runs the nominal arm step (0.5 m along the wall normal, 1 s) with the hybrid at a fixed duty,
//! once per variant of the physics or of the impedance → admittance transfer, and prints `J`.
//! A variant that keeps the admittance model running through the impedance samples also prints
//! how far the thesis transfer moves the model's state away from where the model would have been.
//!
//! Run: `cargo run --release -p impadm --example arm_switch_probe [-- ke]`

use impadm::arm::{ArmAdmittance, ArmIo, ArmLaws, ArmPlant, ArmSetup, JointFriction};
use impadm::control::{ControlError, Controller, ControllerKind, Phase, SwitchedLaws};
use impadm::lin::Lin;
use impadm::mass::{MassAdmittance, MassIo, MassLaws, MassPlant, MassSetup};
use impadm::plant::{Command, IoCommand, IoInput};
use impadm::policy::quantize;
use impadm::sim::{FnObserver, Sample};
use impadm::target::TargetImpedance;

/// How the admittance state is set at an impedance → admittance switch.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Transfer {
    /// The thesis transfer (eq 2.12–2.13 in joint space), as `Hybrid` does.
    Thesis,
    /// `p_d = p`, `ṗ_d = ṗ`: the plant state, no servo offset.
    Plant,
    /// The thesis's `p_d`, but `ṗ_d = ṗ` (no `τ̇_i`, `q̈` terms).
    PositionOnly,
    /// The thesis's `ṗ_d`, but `p_d = p`.
    VelocityOnly,
    /// The model keeps integrating through the impedance samples; no transfer at all (the
    /// torque jumps at the switch).
    Memory,
    /// The model keeps integrating; the set-point is the model plus the offset that makes the
    /// switch bumpless (thesis transfer − model), the offset decaying with time constant `tau`.
    Bumpless(f64),
}

/// What the probe needs of a robot's laws beyond [`SwitchedLaws`].
trait ProbeLaws<I: impadm::plant::Interface>: SwitchedLaws<I> {
    /// The state with `a`'s position and `b`'s velocity.
    fn mix(&self, a: &Self::Admittance, b: &Self::Admittance) -> Self::Admittance;
    /// `a − b`.
    fn diff(&self, a: &Self::Admittance, b: &Self::Admittance) -> Self::Admittance;
    /// `s + o` with the offset's position decaying at `1/tau`: `(p + o_p, ṗ + o_v − o_p/tau)`.
    fn bump(&self, s: &Self::Admittance, o: &Self::Admittance, tau: f64) -> Self::Admittance;
    /// `o · c`.
    fn scale(&self, o: &Self::Admittance, c: f64) -> Self::Admittance;
    /// A difference in (normal, tangential) components: `[p_n, p_t, v_n, v_t]`.
    fn components(&self, d: &Self::Admittance) -> [f64; 4];
    /// The Cartesian acceleration (normal, tangential) by which the impedance effort `effort`
    /// falls short of the servo's effort at `t_k` under the set-point of model state `s`
    /// (through the model's inertia).
    fn deficit(&self, i: &IoInput<I>, s: &Self::Admittance, effort: &I::Effort) -> [f64; 2];
}

impl ProbeLaws<ArmIo> for ArmLaws {
    fn mix(&self, a: &ArmAdmittance, b: &ArmAdmittance) -> ArmAdmittance {
        ArmAdmittance {
            p: a.p,
            p_dot: b.p_dot,
        }
    }
    fn diff(&self, a: &ArmAdmittance, b: &ArmAdmittance) -> ArmAdmittance {
        ArmAdmittance {
            p: a.p - b.p,
            p_dot: a.p_dot - b.p_dot,
        }
    }
    fn bump(&self, s: &ArmAdmittance, o: &ArmAdmittance, tau: f64) -> ArmAdmittance {
        ArmAdmittance {
            p: s.p + o.p,
            p_dot: s.p_dot + o.p_dot - o.p / tau,
        }
    }
    fn scale(&self, o: &ArmAdmittance, c: f64) -> ArmAdmittance {
        ArmAdmittance {
            p: o.p * c,
            p_dot: o.p_dot * c,
        }
    }
    fn components(&self, d: &ArmAdmittance) -> [f64; 4] {
        let (pn, pt) = self.wall().to_env(&d.p);
        let (vn, vt) = self.wall().to_env(&d.p_dot);
        [pn, pt, vn, vt]
    }
    fn deficit(
        &self,
        i: &IoInput<ArmIo>,
        s: &ArmAdmittance,
        effort: &nalgebra::Vector2<f64>,
    ) -> [f64; 2] {
        let Ok(sp) = self.setpoint(s, i) else {
            return [f64::NAN; 2];
        };
        let (q, qd) = (i.kin.q, i.kin.q_dot);
        let tr = impadm::arm::Trig::new(&q);
        let d = self.dynamics();
        let sv = self.servo();
        let servo = sv.kp.component_mul(&(sp.q - q)) - sv.kv.component_mul(&qd)
            + d.coriolis_torque_at(&tr, &qd)
            + d.gravity_at(&tr);
        let a = self.linkage().jacobian_at(&tr) * d.solve_at(&tr, &(servo - effort));
        let (an, at) = self.wall().to_env(&a);
        [an, at]
    }
}

impl ProbeLaws<MassIo> for MassLaws {
    fn mix(&self, a: &MassAdmittance, b: &MassAdmittance) -> MassAdmittance {
        MassAdmittance { x: a.x, v: b.v }
    }
    fn diff(&self, a: &MassAdmittance, b: &MassAdmittance) -> MassAdmittance {
        MassAdmittance {
            x: a.x - b.x,
            v: a.v - b.v,
        }
    }
    fn bump(&self, s: &MassAdmittance, o: &MassAdmittance, tau: f64) -> MassAdmittance {
        MassAdmittance {
            x: s.x + o.x,
            v: s.v + o.v - o.x / tau,
        }
    }
    fn scale(&self, o: &MassAdmittance, c: f64) -> MassAdmittance {
        MassAdmittance {
            x: o.x * c,
            v: o.v * c,
        }
    }
    fn components(&self, d: &MassAdmittance) -> [f64; 4] {
        [d.x, 0.0, d.v, 0.0]
    }
    fn deficit(&self, i: &IoInput<MassIo>, s: &MassAdmittance, effort: &f64) -> [f64; 2] {
        let g = self.servo;
        let servo = g.kp * (s.x - i.kin.x) - g.kv * i.kin.v;
        [(servo - effort) / self.model_mass, 0.0]
    }
}

struct Probe<L: SwitchedLaws<I>, I: impadm::plant::Interface> {
    laws: L,
    transfer: Transfer,
    period: u32,
    adm: u32,
    slot: u32,
    last: Option<Phase>,
    /// The admittance model; in the impedance phase a running copy advanced with the same
    /// input (for the comparisons and the memory variants).
    model: Option<L::Admittance>,
    offset: Option<L::Admittance>,
    last_effort: I::Effort,
    /// Per switch: (normal, tangential) jump of p_d and ṗ_d from the running model to the
    /// thesis transfer.
    jumps: Vec<[f64; 4]>,
    /// Per impedance sample after an admittance sample: [`ProbeLaws::deficit`].
    deficits: Vec<[f64; 2]>,
    /// The times of `deficits`.
    deficit_times: Vec<f64>,
    /// Largest [`ProbeLaws::deficit`] of the thesis transfer's own set-point at a switch: the
    /// torque discontinuity, as an acceleration (m/s²).
    continuity: f64,
}

impl<I: impadm::plant::Interface, L: ProbeLaws<I>> Probe<L, I> {
    fn new(laws: L, transfer: Transfer, duty: f64, period: u32) -> Self {
        Self {
            laws,
            transfer,
            period,
            adm: quantize(duty, period),
            slot: 0,
            last: None,
            model: None,
            offset: None,
            last_effort: I::Effort::zero(),
            jumps: Vec::new(),
            deficits: Vec::new(),
            deficit_times: Vec::new(),
            continuity: 0.0,
        }
    }
}

impl<I: impadm::plant::Interface, L: ProbeLaws<I>> Controller<I> for Probe<L, I> {
    fn update(&mut self, i: &IoInput<I>) -> Result<IoCommand<I>, ControlError> {
        let l = &self.laws;
        let admittance = self.slot >= self.period - self.adm;
        self.slot = (self.slot + 1) % self.period;
        let f = l.impedance(i);
        if !admittance {
            if let (Some(Phase::Admittance), Some(m)) = (self.last, self.model) {
                self.deficits.push(l.deficit(i, &m, &f));
                self.deficit_times.push(i.t);
            }
            let mut s = self.model.unwrap_or_else(|| l.admittance_from_plant(i));
            l.advance(&mut s, i);
            self.model = Some(s);
            self.last_effort = f;
            self.last = Some(Phase::Impedance);
            return Ok(Command::Effort(f));
        }
        let t = l.sample_period();
        let mut s = match self.model {
            Some(s) => s,
            None => l.admittance_from_plant(i),
        };
        if self.last == Some(Phase::Impedance) {
            let rate = (f - self.last_effort) * (1.0 / t);
            let th = l.transfer(i, f, rate);
            self.jumps.push(l.components(&l.diff(&th, &s)));
            let c = l.deficit(i, &th, &f);
            self.continuity = self.continuity.max(c[0].abs()).max(c[1].abs());
            let pl = l.admittance_from_plant(i);
            match self.transfer {
                Transfer::Thesis => s = th,
                Transfer::Plant => s = pl,
                Transfer::PositionOnly => s = l.mix(&th, &pl),
                Transfer::VelocityOnly => s = l.mix(&pl, &th),
                Transfer::Memory => {}
                Transfer::Bumpless(_) => self.offset = Some(l.diff(&th, &s)),
            }
        }
        let mut sp_state = s;
        if let (Transfer::Bumpless(tau), Some(o)) = (self.transfer, self.offset) {
            sp_state = l.bump(&s, &o, tau);
            self.offset = Some(l.scale(&o, (-t / tau).exp()));
        }
        let sp = l.setpoint(&sp_state, i)?;
        l.advance(&mut s, i);
        self.model = Some(s);
        self.last = Some(Phase::Admittance);
        Ok(Command::Setpoint(sp))
    }
    fn phase(&self) -> Phase {
        self.last.unwrap_or(Phase::Impedance)
    }
    fn duty(&self) -> f64 {
        f64::from(self.adm) / f64::from(self.period)
    }
    fn reset(&mut self) {
        self.slot = 0;
        self.last = None;
        self.model = None;
        self.offset = None;
        self.last_effort = I::Effort::zero();
        self.jumps.clear();
        self.deficits.clear();
        self.deficit_times.clear();
        self.continuity = 0.0;
    }
}

fn arm_setup(ke: f64) -> ArmSetup {
    let mut s = ArmSetup::nominal(ke);
    s.sim.seed = 1;
    s
}

fn mass_setup(ke: f64) -> MassSetup {
    let mut s = MassSetup::nominal(ke);
    s.sim.seed = 1;
    s
}

/// `J` over [0, 50 ms], [50, 200 ms], [200, 500 ms], [0.5, 1 s] (trapezoid, as the simulator).
#[derive(Default)]
struct Windows {
    last: Option<(f64, f64)>,
    j: [f64; 4],
}

impl Windows {
    fn add(&mut self, t: f64, e: f64) {
        if let Some((t0, e0)) = self.last {
            let w = match t0 {
                x if x < 0.05 - 1e-9 => 0,
                x if x < 0.2 - 1e-9 => 1,
                x if x < 0.5 - 1e-9 => 2,
                _ => 3,
            };
            self.j[w] += 0.25 * (e0 * e0 + e * e) * (t - t0);
        }
        self.last = Some((t, e));
    }
    fn show(&self) -> String {
        let j = self.j;
        format!(
            "total {:.3e} = {:.2e} + {:.2e} + {:.2e} + {:.2e}",
            j.iter().sum::<f64>(),
            j[0],
            j[1],
            j[2],
            j[3]
        )
    }
}

fn run_probe(s: &ArmSetup, laws: ArmLaws, transfer: Transfer, duty: f64) -> (f64, Vec<[f64; 4]>) {
    let mut c = Probe::new(laws, transfer, duty, s.sim.timing.period_samples);
    let o = s.run_with(&mut c, &mut ());
    (o.cost.unwrap_or(f64::INFINITY), c.jumps)
}

fn run_probe_windows(s: &ArmSetup, transfer: Transfer, duty: f64) -> Windows {
    let mut c = Probe::new(s.laws(), transfer, duty, s.sim.timing.period_samples);
    let mut w = Windows::default();
    let mut obs = FnObserver(|x: &Sample<'_, ArmPlant>| w.add(x.t, x.position - x.reference));
    s.run_with(&mut c, &mut obs);
    w
}

fn run_mass_probe(s: &MassSetup, transfer: Transfer, duty: f64) -> (f64, Vec<[f64; 4]>) {
    let mut c = Probe::new(s.laws(), transfer, duty, s.sim.timing.period_samples);
    let o = s.run_with(&mut c, &mut ());
    (o.cost.unwrap_or(f64::INFINITY), c.jumps)
}

fn run_mass_windows(s: &MassSetup, transfer: Transfer, duty: f64) -> Windows {
    let mut c = Probe::new(s.laws(), transfer, duty, s.sim.timing.period_samples);
    let mut w = Windows::default();
    let mut obs = FnObserver(|x: &Sample<'_, MassPlant>| w.add(x.t, x.position - x.reference));
    s.run_with(&mut c, &mut obs);
    w
}

fn kind(duty: f64) -> ControllerKind {
    match duty {
        d if d >= 1.0 => ControllerKind::Admittance,
        d if d <= 0.0 => ControllerKind::Impedance,
        d => ControllerKind::Hybrid { duty: d },
    }
}

fn hybrid(s: &ArmSetup, duty: f64) -> f64 {
    s.run(kind(duty)).unwrap().cost.unwrap_or(f64::INFINITY)
}

fn mass_hybrid(s: &MassSetup, duty: f64) -> f64 {
    s.run(kind(duty)).unwrap().cost.unwrap_or(f64::INFINITY)
}

fn rms(v: &[[f64; 4]], c: usize) -> f64 {
    (v.iter().map(|j| j[c] * j[c]).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

fn mean(v: &[[f64; 4]], c: usize) -> f64 {
    v.iter().map(|j| j[c]).sum::<f64>() / v.len().max(1) as f64
}

fn jump_line(name: &str, jumps: &[[f64; 4]]) {
    println!(
        "{name:44} Δp_n rms {:.2e} | Δp_t rms {:.2e} | Δṗ_n rms {:.2e} mean {:+.2e} | Δṗ_t rms {:.2e} mean {:+.2e}",
        rms(jumps, 0),
        rms(jumps, 1),
        rms(jumps, 2),
        mean(jumps, 2),
        rms(jumps, 3),
        mean(jumps, 3)
    );
}

fn deficit_line(name: &str, d: &[[f64; 2]]) {
    let r = |c: usize| (d.iter().map(|x| x[c] * x[c]).sum::<f64>() / d.len().max(1) as f64).sqrt();
    let m = |c: usize| d.iter().map(|x| x[c]).sum::<f64>() / d.len().max(1) as f64;
    println!(
        "{name:44} a_def,n rms {:.2e} mean {:+.2e} | a_def,t rms {:.2e} mean {:+.2e} (m/s²)",
        r(0),
        m(0),
        r(1),
        m(1)
    );
}

fn row(name: &str, j: impl Iterator<Item = f64>) {
    let j: Vec<String> = j.map(|x| format!("{x:.3e}")).collect();
    println!("{name:44} {}", j.join("  "));
}

type ArmEdit = Box<dyn Fn(&mut ArmSetup)>;
type MassEdit = Box<dyn Fn(&mut MassSetup)>;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("table") {
        return table();
    }
    let ke: f64 = args
        .get(1)
        .map(|a| a.parse().expect("stiffness"))
        .unwrap_or(10.0);
    let duties = [0.5, 0.9, 0.95, 1.0];
    println!("k_e = {ke} N/m, seed 1; J (m² s) for n = {duties:?}");

    let physics: Vec<(&str, ArmEdit)> = vec![
        ("nominal", Box::new(|_| {})),
        (
            "ideal sensor (no noise, no delay)",
            Box::new(|s| s.sim.sensor = impadm::sensor::SensorParams::IDEAL),
        ),
        ("no noise", Box::new(|s| s.sim.sensor.noise = 0.0)),
        (
            "no friction",
            Box::new(|s| s.friction = JointFriction::NONE),
        ),
        ("exact model", Box::new(|s| s.model = s.arm)),
        (
            "exact model, no friction",
            Box::new(|s| {
                s.model = s.arm;
                s.friction = JointFriction::NONE;
            }),
        ),
        (
            "ideal (exact model, no friction, no sensor)",
            Box::new(|s| {
                s.model = s.arm;
                s.friction = JointFriction::NONE;
                s.sim.sensor = impadm::sensor::SensorParams::IDEAL;
            }),
        ),
        (
            "no gravity",
            Box::new(|s| {
                s.arm.gravity = 0.0;
                s.model.gravity = 0.0;
            }),
        ),
        (
            "servo kp/10, kv/sqrt(10)",
            Box::new(|s| {
                s.servo.kp /= 10.0;
                s.servo.kv /= 10f64.sqrt();
            }),
        ),
        (
            "servo kv x 2.8 (kv/kp of the mass)",
            Box::new(|s| s.servo.kv *= 2.8),
        ),
        (
            "stiff tangential target (K_d,t = 1e4)",
            Box::new(|s| s.target.tangential = TargetImpedance::with_damping_ratio(1.0, 1e4, 0.7)),
        ),
    ];
    println!("\n-- arm, physics variants (the library's Hybrid, thesis transfer)");
    for (name, f) in &physics {
        let mut s = arm_setup(ke);
        f(&mut s);
        row(name, duties.iter().map(|&d| hybrid(&s, d)));
    }

    println!("\n-- arm, impedance law built on the true arm (drive keeps the nominal model)");
    {
        let s = arm_setup(ke);
        let mut t = s.clone();
        t.model = s.arm;
        let laws = t.laws();
        row(
            "thesis transfer, true-model laws",
            duties
                .iter()
                .map(|&d| run_probe(&s, laws, Transfer::Thesis, d).0),
        );
    }

    let variants = [
        ("thesis (probe; equals the library)", Transfer::Thesis),
        ("plant state p, ṗ", Transfer::Plant),
        ("thesis p_d, plant ṗ", Transfer::PositionOnly),
        ("plant p, thesis ṗ_d", Transfer::VelocityOnly),
        ("model memory, no transfer (torque jumps)", Transfer::Memory),
        (
            "memory + bumpless offset, tau 2 ms",
            Transfer::Bumpless(2e-3),
        ),
        (
            "memory + bumpless offset, tau 5 ms",
            Transfer::Bumpless(5e-3),
        ),
        (
            "memory + bumpless offset, tau 20 ms",
            Transfer::Bumpless(20e-3),
        ),
    ];
    println!("\n-- arm, transfer variants (nominal physics)");
    let s = arm_setup(ke);
    for (name, v) in variants {
        row(
            name,
            duties.iter().map(|&d| run_probe(&s, s.laws(), v, d).0),
        );
    }

    println!(
        "\n-- per switch (n = 0.95): thesis transfer − model run through the impedance sample; impedance shortfall"
    );
    for (name, f) in &physics[..6] {
        let mut s = arm_setup(ke);
        f(&mut s);
        let mut c = Probe::new(s.laws(), Transfer::Thesis, 0.95, 20);
        s.run_with(&mut c, &mut ());
        jump_line(&format!("arm, {name}"), &c.jumps);
        println!(
            "{:44} torque jump at the switch, as acceleration: max {:.1e} m/s²",
            "", c.continuity
        );
        deficit_line(&format!("arm, {name}"), &c.deficits);
        let late: Vec<[f64; 2]> = c
            .deficits
            .iter()
            .zip(&c.deficit_times)
            .filter(|(_, t)| **t > 0.2)
            .map(|(d, _)| *d)
            .collect();
        deficit_line(&format!("arm, {name}, t > 0.2 s"), &late);
    }
    let mass: Vec<(&str, MassEdit)> = vec![
        ("nominal", Box::new(|_| {})),
        (
            "no friction",
            Box::new(|s| {
                s.plant.viscous = 0.0;
                s.plant.coulomb = 0.0;
            }),
        ),
        ("exact model", Box::new(|s| s.model_mass = s.plant.mass)),
        (
            "exact model, no friction",
            Box::new(|s| {
                s.model_mass = s.plant.mass;
                s.plant.viscous = 0.0;
                s.plant.coulomb = 0.0;
            }),
        ),
        (
            "servo kv / 2.8 (kv/kp of the arm)",
            Box::new(|s| s.servo.kv /= 2.8),
        ),
    ];
    for (name, f) in &mass {
        let mut s = mass_setup(ke);
        f(&mut s);
        let mut c = Probe::new(s.laws(), Transfer::Thesis, 0.95, 20);
        s.run_with(&mut c, &mut ());
        jump_line(&format!("mass, {name}"), &c.jumps);
        deficit_line(&format!("mass, {name}"), &c.deficits);
        let late: Vec<[f64; 2]> = c
            .deficits
            .iter()
            .zip(&c.deficit_times)
            .filter(|(_, t)| **t > 0.2)
            .map(|(d, _)| *d)
            .collect();
        deficit_line(&format!("mass, {name}, t > 0.2 s"), &late);
    }

    println!("\n-- J by time window [0,50ms] [50,200ms] [0.2,0.5s] [0.5,1s]");
    let s = arm_setup(ke);
    for d in [0.95, 1.0] {
        let w = run_probe_windows(&s, Transfer::Thesis, d);
        println!("arm  n = {d:4}  {}", w.show());
    }
    let m = mass_setup(ke);
    for d in [0.95, 1.0] {
        let w = run_mass_windows(&m, Transfer::Thesis, d);
        println!("mass n = {d:4}  {}", w.show());
    }
    let w = run_mass_windows(&m, Transfer::Bumpless(2e-3), 0.95);
    println!("mass n = 0.95, memory + bumpless 2 ms  {}", w.show());

    println!("\n-- the mass (library Hybrid)");
    for (name, f) in &mass {
        let mut s = mass_setup(ke);
        f(&mut s);
        row(name, duties.iter().map(|&d| mass_hybrid(&s, d)));
    }
    let s = mass_setup(ke);
    row(
        "memory + bumpless offset, tau 2 ms",
        duties
            .iter()
            .map(|&d| run_mass_probe(&s, Transfer::Bumpless(2e-3), d).0),
    );
}

/// J at the brief's stiffnesses and duties: thesis transfer vs the memory + bumpless variant.
fn table() {
    let duties = [0.0, 0.5, 0.9, 0.95, 1.0];
    for plant in ["arm", "mass"] {
        for (name, v) in [
            ("thesis transfer", Transfer::Thesis),
            ("memory + bumpless 2 ms", Transfer::Bumpless(2e-3)),
        ] {
            println!("\n{plant}, {name}; n = {duties:?}, seed 1");
            for ke in [10.0, 700.0, 1500.0, 2100.0, 3200.0] {
                let j = duties.iter().map(|&d| {
                    if plant == "arm" {
                        let s = arm_setup(ke);
                        run_probe(&s, s.laws(), v, d).0
                    } else {
                        run_mass_probe(&mass_setup(ke), v, d).0
                    }
                });
                row(&format!("k_e = {ke}"), j);
            }
        }
    }
}
