//! The closed loop's complete state between two outer samples, as one real vector.
//!
//! Between samples the simulator of a hybrid run remembers exactly: the plant state, the force
//! sensor's delay line (at the plant-step resolution), the admittance model's state, and the last
//! impedance command (for the transfer's backward difference). The hybrid's slot and phase are
//! discrete and fixed by the periodic schedule; the reference and the cost only observe. This
//! module lays those parts out in a vector and reads or writes them in a live
//! [`Simulation`], so an analysis can probe the simulator's own step code.

use crate::control::{Hybrid, SwitchedLaws};
use crate::lin::Lin;
use crate::mass::MassAdmittance;
use crate::plant::{Interface, Plant};
use crate::policy::DutyPolicy;
use crate::sim::Simulation;

/// A controller state made of a fixed number of reals (the admittance model's state).
pub trait VectorState: Copy {
    /// Number of components.
    const DIM: usize;
    /// Component names, for labels.
    const LABELS: &'static [&'static str];
    /// The zero state.
    fn zero() -> Self;
    /// Component `i` (`i < DIM`).
    fn get(&self, i: usize) -> f64;
    /// Sets component `i` (`i < DIM`).
    fn set(&mut self, i: usize, v: f64);
}

impl VectorState for MassAdmittance {
    const DIM: usize = 2;
    const LABELS: &'static [&'static str] = &["x_d", "xdot_d"];
    fn zero() -> Self {
        Self::default()
    }
    fn get(&self, i: usize) -> f64 {
        [self.x, self.v][i]
    }
    fn set(&mut self, i: usize, v: f64) {
        match i {
            0 => self.x = v,
            _ => self.v = v,
        }
    }
}

/// Which parts of the simulator's state a vector holds, and how long each is:
/// `[plant | delay line, oldest first | admittance model | last impedance command]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StateLayout {
    /// Components of the plant state.
    pub plant: usize,
    /// Components of one force sample.
    pub force: usize,
    /// Samples in the delay line.
    pub history: usize,
    /// Components of the admittance state (0 if the vector leaves it out).
    pub admittance: usize,
    /// Components of the impedance command (0 if the vector leaves it out).
    pub effort: usize,
}

/// The simulator of a hybrid run on plant `P` with laws `L` and duty policy `D`.
pub type HybridSim<'a, P, L, D> = Simulation<'a, P, Hybrid<L, <P as Plant>::Io, D>>;

impl StateLayout {
    /// The layout for `sim`'s plant and sensor, with or without the admittance state and the
    /// last impedance command.
    pub fn of<P, L, D>(sim: &HybridSim<'_, P, L, D>, admittance: bool, effort: bool) -> Self
    where
        P: Plant,
        L: SwitchedLaws<P::Io>,
        L::Admittance: VectorState,
        D: DutyPolicy,
    {
        Self {
            plant: <P::State as Lin>::DIM,
            force: <<P::Io as Interface>::Force as Lin>::DIM,
            history: sim.sensor().history_len(),
            admittance: if admittance { L::Admittance::DIM } else { 0 },
            effort: if effort {
                <<P::Io as Interface>::Effort as Lin>::DIM
            } else {
                0
            },
        }
    }

    /// Length of the vector.
    pub fn dim(&self) -> usize {
        self.plant + self.force * self.history + self.admittance + self.effort
    }

    /// Offsets of the delay line, the admittance state and the effort.
    fn offsets(&self) -> (usize, usize, usize) {
        let h = self.plant;
        let a = h + self.force * self.history;
        (h, a, a + self.admittance)
    }
}

/// Reads `sim`'s state into `out` (length `layout.dim()`). An admittance state the controller
/// does not hold (impedance phase) reads as zero.
pub fn read_state<P, L, D>(sim: &HybridSim<'_, P, L, D>, layout: &StateLayout, out: &mut [f64])
where
    P: Plant,
    L: SwitchedLaws<P::Io>,
    L::Admittance: VectorState,
    D: DutyPolicy,
{
    assert_eq!(out.len(), layout.dim(), "state vector length");
    let (oh, oa, oe) = layout.offsets();
    let x = sim.plant_state();
    for (i, o) in out[..oh].iter_mut().enumerate() {
        *o = x.component(i);
    }
    let mut hist = vec![<<P::Io as Interface>::Force as Lin>::zero(); layout.history];
    sim.sensor().history_into(&mut hist);
    for (j, f) in hist.iter().enumerate() {
        for c in 0..layout.force {
            out[oh + j * layout.force + c] = f.component(c);
        }
    }
    let c = sim.controller();
    if layout.admittance > 0 {
        let s = c.admittance_state().copied();
        let s = s.unwrap_or_else(L::Admittance::zero);
        for (i, o) in out[oa..oe].iter_mut().enumerate() {
            *o = s.get(i);
        }
    }
    let e = c.last_effort();
    for (i, o) in out[oe..].iter_mut().enumerate() {
        *o = e.component(i);
    }
}

/// Writes `v` (length `layout.dim()`) into `sim`'s plant, sensor and controller. Writing the
/// admittance state makes the controller resume as if the previous sample was admittance
/// ([`Hybrid::set_admittance_state`]); parts the layout leaves out are not touched.
pub fn write_state<P, L, D>(sim: &mut HybridSim<'_, P, L, D>, layout: &StateLayout, v: &[f64])
where
    P: Plant,
    L: SwitchedLaws<P::Io>,
    L::Admittance: VectorState,
    D: DutyPolicy,
{
    assert_eq!(v.len(), layout.dim(), "state vector length");
    let (oh, oa, oe) = layout.offsets();
    let mut x = *sim.plant_state();
    for (i, &vi) in v[..oh].iter().enumerate() {
        x.set_component(i, vi);
    }
    sim.set_plant_state(x);
    let mut hist = vec![<<P::Io as Interface>::Force as Lin>::zero(); layout.history];
    for (j, f) in hist.iter_mut().enumerate() {
        for c in 0..layout.force {
            f.set_component(c, v[oh + j * layout.force + c]);
        }
    }
    sim.sensor_mut().set_history(&hist);
    let c = sim.controller_mut();
    if layout.admittance > 0 {
        let mut s = L::Admittance::zero();
        for (i, &vi) in v[oa..oe].iter().enumerate() {
            s.set(i, vi);
        }
        c.set_admittance_state(s);
    }
    if layout.effort > 0 {
        let mut e = c.last_effort();
        for (i, &vi) in v[oe..].iter().enumerate() {
            e.set_component(i, vi);
        }
        c.set_last_effort(e);
    }
}

/// Labels of the components: `plant[i]`, `force[-j]` (the sample `j` plant steps before the
/// newest, with `.c` per component if the force is a vector), the admittance state's own names,
/// `effort[i]`.
pub fn labels<S: VectorState>(layout: &StateLayout) -> Vec<String> {
    let mut l: Vec<String> = (0..layout.plant).map(|i| format!("plant[{i}]")).collect();
    for j in 0..layout.history {
        let back = layout.history - 1 - j;
        for c in 0..layout.force {
            l.push(if layout.force == 1 {
                format!("force[-{back}h]")
            } else {
                format!("force[-{back}h].{c}")
            });
        }
    }
    l.extend(
        S::LABELS
            .iter()
            .take(layout.admittance)
            .map(|s| s.to_string()),
    );
    l.extend((0..layout.effort).map(|i| format!("effort[{i}]")));
    l
}
