//! Helpers shared by the 1-DOF claim tests.
#![allow(dead_code)]

use impadm::control::{ControllerKind, Phase};
use impadm::mass::{MassPlant, MassSetup};
use impadm::plant::Command;
use impadm::sim::{FnObserver, Outcome, Sample};

/// One recorded sample of a 1-DOF run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    pub t: f64,
    pub x: f64,
    pub v: f64,
    pub x_ref: f64,
    pub x_cmd: f64,
    pub effort: f64,
    pub measured: f64,
    pub command: Option<Command<f64, impadm::mass::MassSetpoint>>,
    pub phase: Phase,
    pub duty: f64,
}

impl Row {
    pub fn error(&self) -> f64 {
        self.x - self.x_ref
    }
}

/// Runs `kind` on `setup` and records every sample.
pub fn record(setup: &MassSetup, kind: ControllerKind) -> (Outcome, Vec<Row>) {
    let mut rows = Vec::new();
    let mut obs = FnObserver(|s: &Sample<'_, MassPlant>| {
        rows.push(Row {
            t: s.t,
            x: s.state[0],
            v: s.state[1],
            x_ref: s.reference,
            x_cmd: s.command_position,
            effort: s.effort,
            measured: s.measured,
            command: s.command.copied(),
            phase: s.phase,
            duty: s.duty,
        })
    });
    let o = setup.run_observed(kind, &mut obs).unwrap();
    (o, rows)
}

/// `J` of a run that must finish.
pub fn cost(setup: &MassSetup, kind: ControllerKind) -> f64 {
    let o = setup.run(kind).unwrap();
    o.cost
        .unwrap_or_else(|| panic!("{kind:?} did not finish: {:?}", o.fault))
}

/// The best duty on the 0.05 grid and its cost (unstable runs count as +∞).
pub fn best_duty(setup: &MassSetup) -> (f64, f64) {
    (0..=20)
        .map(|i| {
            let n = f64::from(i) * 0.05;
            (
                n,
                setup
                    .run(ControllerKind::Hybrid { duty: n })
                    .unwrap()
                    .cost
                    .unwrap_or(f64::INFINITY),
            )
        })
        .fold((f64::NAN, f64::INFINITY), |best, (n, c)| {
            if c < best.1 { (n, c) } else { best }
        })
}
