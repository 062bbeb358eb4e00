//! Traces: one row per controller sample, named columns, built by an observer.

use impadm::control::Phase;
use impadm::mass::MassPlant;
use impadm::sim::{Observer, Sample};

/// A run's samples as a table of named `f64` columns.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    /// Column names (CSV header).
    pub names: Vec<&'static str>,
    /// Rows, each `names.len()` long.
    pub rows: Vec<Vec<f64>>,
}

impl Trace {
    /// The values of column `name` (empty if there is none).
    pub fn column(&self, name: &str) -> Vec<f64> {
        match self.names.iter().position(|n| *n == name) {
            Some(i) => self.rows.iter().map(|r| r[i]).collect(),
            None => Vec::new(),
        }
    }
}

/// Columns of a 1-DOF trace.
pub const MASS_COLUMNS: [&str; 11] = [
    "t",
    "x",
    "x_ref",
    "error",
    "x_cmd",
    "v",
    "command",
    "force",
    "force_measured",
    "duty",
    "phase",
];

/// Records a 1-DOF run.
pub struct MassRecorder(pub Trace);

impl MassRecorder {
    pub fn new(samples: usize) -> Self {
        Self(Trace {
            names: MASS_COLUMNS.to_vec(),
            rows: Vec::with_capacity(samples + 1),
        })
    }
}

/// `0` for impedance, `1` for admittance.
pub fn phase_code(p: Phase) -> f64 {
    match p {
        Phase::Impedance => 0.0,
        Phase::Admittance => 1.0,
    }
}

impl Observer<MassPlant> for MassRecorder {
    fn sample(&mut self, s: &Sample<'_, MassPlant>) {
        self.0.rows.push(vec![
            s.t,
            s.position,
            s.reference,
            s.position - s.reference,
            s.command_position,
            s.state[1],
            s.effort,
            s.force,
            s.measured,
            s.duty,
            phase_code(s.phase),
        ]);
    }
}

/// Columns of an arm trace: the normal displacement `x` and its reference, the tangential error
/// `t̂·(p − p_0)`, joints (rad, rad/s), end effector (m), torques (N m), forces (N, base frame).
pub const ARM_COLUMNS: [&str; 20] = [
    "t",
    "x",
    "x_ref",
    "error",
    "x_cmd",
    "tangential_error",
    "q1",
    "q2",
    "q1_dot",
    "q2_dot",
    "px",
    "py",
    "tau1",
    "tau2",
    "force_x",
    "force_y",
    "force_measured_x",
    "force_measured_y",
    "duty",
    "phase",
];

/// Records an arm run.
pub struct ArmRecorder {
    pub trace: Trace,
    plant: impadm::arm::ArmPlant,
}

impl ArmRecorder {
    pub fn new(setup: &impadm::arm::ArmSetup) -> Self {
        let trace = Trace {
            names: ARM_COLUMNS.to_vec(),
            rows: Vec::with_capacity(setup.sim.samples + 1),
        };
        Self {
            trace,
            plant: setup.plant(),
        }
    }
}

impl Observer<impadm::arm::ArmPlant> for ArmRecorder {
    fn sample(&mut self, s: &Sample<'_, impadm::arm::ArmPlant>) {
        let x = s.state;
        let p = self.plant.position(x);
        self.trace.rows.push(vec![
            s.t,
            s.position,
            s.reference,
            s.position - s.reference,
            s.command_position,
            self.plant.tangential_position(x),
            x[0],
            x[1],
            x[2],
            x[3],
            p[0],
            p[1],
            s.effort[0],
            s.effort[1],
            s.force[0],
            s.force[1],
            s.measured[0],
            s.measured[1],
            s.duty,
            phase_code(s.phase),
        ]);
    }
}
