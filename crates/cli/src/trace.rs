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
