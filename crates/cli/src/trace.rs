//! Traces: one row per controller sample, named columns, built by an observer. A recorder
//! streams every row to `trace.csv` as the run goes and keeps at most
//! [`PLOT_ROWS`](crate::budget::PLOT_ROWS) of them in memory for the plots (every sample of a
//! shorter run; an even decimation of a longer one), so a long run's memory stays bounded.

use crate::budget::PLOT_ROWS;
use anyhow::{Context, Result};
use impadm::control::Phase;
use impadm::mass::MassPlant;
use impadm::sim::{Observer, Sample};
use indicatif::ProgressBar;
use std::fmt::Write as _;
use std::fs::File;

/// A run's samples as a table of named `f64` columns.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    /// Column names (CSV header).
    pub names: Vec<&'static str>,
    /// Rows, each `names.len()` long: every sample, or every `stride`-th of a run longer than
    /// [`PLOT_ROWS`] (and its last).
    pub rows: Vec<Vec<f64>>,
    /// Samples between two kept rows (1: every sample is kept).
    pub stride: usize,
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

/// `trace.csv` being written: one row per run and sample, `run` first.
pub struct TraceCsv {
    writer: csv::Writer<File>,
    path: std::path::PathBuf,
    header: bool,
}

impl TraceCsv {
    /// Creates the file at `path`.
    pub fn create(path: &std::path::Path) -> Result<Self> {
        let writer = csv::Writer::from_path(path)
            .with_context(|| format!("cannot write {}", path.display()))?;
        Ok(Self {
            writer,
            path: path.to_path_buf(),
            header: false,
        })
    }

    /// Flushes the file.
    pub fn finish(mut self) -> Result<()> {
        self.writer
            .flush()
            .with_context(|| format!("cannot write {}", self.path.display()))
    }
}

/// Where a run's rows go: the CSV (if any), the plot copy and the progress bar.
pub struct Sink<'a> {
    /// The plot copy.
    pub trace: Trace,
    csv: Option<&'a mut TraceCsv>,
    run: &'a str,
    /// Index of the last sample (`N`).
    last: usize,
    k: usize,
    /// Samples already counted on the progress bar.
    reported: usize,
    field: String,
    error: Option<csv::Error>,
    bar: &'a ProgressBar,
}

/// Samples between two progress-bar updates.
const TICK: usize = 1024;

impl<'a> Sink<'a> {
    /// A sink for run `run` of `samples` samples (`t_0 … t_N`, `N = samples`) with columns
    /// `names`. The plot copy's capacity is reserved fallibly.
    pub fn new(
        names: &[&'static str],
        samples: usize,
        run: &'a str,
        csv: Option<&'a mut TraceCsv>,
        bar: &'a ProgressBar,
    ) -> Result<Self> {
        let total = samples.saturating_add(1);
        let stride = total.div_ceil(PLOT_ROWS).max(1);
        let mut rows = Vec::new();
        rows.try_reserve_exact(total.div_ceil(stride) + 1)
            .with_context(|| format!("cannot allocate the plot copy of run \"{run}\""))?;
        let mut sink = Self {
            trace: Trace {
                names: names.to_vec(),
                rows,
                stride,
            },
            csv,
            run,
            last: samples,
            k: 0,
            reported: 0,
            field: String::new(),
            error: None,
            bar,
        };
        if let Some(c) = sink.csv.as_deref_mut()
            && !c.header
        {
            c.header = true;
            let mut header = vec!["run"];
            header.extend(names.iter().copied());
            if let Err(e) = c.writer.write_record(&header) {
                sink.error = Some(e);
            }
        }
        Ok(sink)
    }

    /// Records one row.
    fn push(&mut self, row: &[f64]) {
        let k = self.k;
        self.k += 1;
        if self.k - self.reported >= TICK {
            self.bar.inc((self.k - self.reported) as u64);
            self.reported = self.k;
        }
        let keep = k.is_multiple_of(self.trace.stride) || k == self.last;
        if keep && self.trace.rows.len() < self.trace.rows.capacity() {
            self.trace.rows.push(row.to_vec());
        }
        if self.error.is_some() {
            return;
        }
        if let Some(c) = self.csv.as_deref_mut() {
            let w = &mut c.writer;
            let mut result = w.write_field(self.run);
            for v in row {
                self.field.clear();
                write!(self.field, "{v:e}").expect("writing to a String");
                result = result.and_then(|()| w.write_field(&self.field));
            }
            result = result.and_then(|()| w.write_record(None::<&[u8]>));
            if let Err(e) = result {
                self.error = Some(e);
            }
        }
    }

    /// The plot copy, or the first error writing the CSV. Advances the progress bar to the
    /// run's end.
    pub fn finish(self) -> Result<Trace> {
        self.bar
            .inc((self.last + 1).saturating_sub(self.reported) as u64);
        if let Some(e) = self.error {
            let path = self.csv.map(|c| c.path.display().to_string());
            return Err(e).with_context(|| {
                format!(
                    "cannot write {}",
                    path.unwrap_or_else(|| "trace.csv".into())
                )
            });
        }
        Ok(self.trace)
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
pub struct MassRecorder<'a>(pub Sink<'a>);

/// `0` for impedance, `1` for admittance.
pub fn phase_code(p: Phase) -> f64 {
    match p {
        Phase::Impedance => 0.0,
        Phase::Admittance => 1.0,
    }
}

impl Observer<MassPlant> for MassRecorder<'_> {
    fn sample(&mut self, s: &Sample<'_, MassPlant>) {
        self.0.push(&[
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
pub struct ArmRecorder<'a> {
    pub sink: Sink<'a>,
    plant: impadm::arm::ArmPlant,
}

impl<'a> ArmRecorder<'a> {
    pub fn new(setup: &impadm::arm::ArmSetup, sink: Sink<'a>) -> Self {
        Self {
            sink,
            plant: setup.plant(),
        }
    }
}

impl Observer<impadm::arm::ArmPlant> for ArmRecorder<'_> {
    fn sample(&mut self, s: &Sample<'_, impadm::arm::ArmPlant>) {
        let x = s.state;
        let p = self.plant.position(x);
        self.sink.push(&[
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_run_streams_every_row_and_keeps_a_bounded_plot_copy() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("trace.csv");
        let mut csv = TraceCsv::create(&path).unwrap();
        let samples = 3 * PLOT_ROWS + 7;
        let bar = ProgressBar::hidden();
        let mut sink = Sink::new(&["t", "x"], samples, "a", Some(&mut csv), &bar).unwrap();
        for k in 0..=samples {
            sink.push(&[k as f64, 2.0 * k as f64]);
        }
        let trace = sink.finish().unwrap();
        csv.finish().unwrap();
        // The plot copy: an even decimation, at most PLOT_ROWS + 1 rows, with the last sample.
        assert_eq!(trace.stride, 4);
        assert!(trace.rows.len() <= PLOT_ROWS + 1, "{}", trace.rows.len());
        assert_eq!(trace.rows[1], vec![4.0, 8.0]);
        assert_eq!(
            trace.rows.last().unwrap(),
            &vec![samples as f64, 2.0 * samples as f64]
        );
        // The file: every sample.
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().count(), 1 + samples + 1);
        assert_eq!(text.lines().next().unwrap(), "run,t,x");
        assert_eq!(text.lines().nth(2).unwrap(), "a,1e0,2e0");
        // A short run keeps every sample.
        let mut sink = Sink::new(&["t"], 10, "b", None, &bar).unwrap();
        for k in 0..=10 {
            sink.push(&[k as f64]);
        }
        let trace = sink.finish().unwrap();
        assert_eq!((trace.stride, trace.rows.len()), (1, 11));
    }
}
