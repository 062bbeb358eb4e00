//! The closed loop's complete state between two outer samples, as one real vector.
//!
//! Between samples the simulator of a hybrid run remembers exactly: the plant state, the force
//! sensor's delay line (at the plant-step resolution), the admittance model's state, and the last
//! impedance command (for the transfer's backward difference). The hybrid's slot and phase are
//! discrete and fixed by the periodic schedule; the reference and the cost only observe. This
//! module lays those parts out in a vector and reads or writes them in a live
//! [`Simulation`], so an analysis can probe the simulator's own step code.

use crate::control::{Controller, FullDuty, Hybrid, Mixing, SwitchedLaws};
use crate::lin::Lin;
use crate::mass::MassAdmittance;
use crate::plant::{Interface, Plant};
use crate::policy::DutyPolicy;
use crate::safety::{GuardSignals, Guarded, Retarget};
use crate::sim::Simulation;

/// A hybrid controller whose state between samples an analysis can read and write: the
/// [`Hybrid`] itself, or the hybrid inside the safety layer, whose force filter adds states.
pub trait Probe<I: Interface>: Controller<I> {
    /// The laws the hybrid runs.
    type Laws: SwitchedLaws<I>;
    /// The admittance state, while in the admittance phase.
    fn admittance_state(&self) -> Option<<Self::Laws as SwitchedLaws<I>>::Admittance>;
    /// See [`Hybrid::set_admittance_state`].
    fn set_admittance_state(&mut self, s: <Self::Laws as SwitchedLaws<I>>::Admittance);
    /// See [`Hybrid::last_effort`].
    fn last_effort(&self) -> I::Effort;
    /// See [`Hybrid::set_last_effort`].
    fn set_last_effort(&mut self, e: I::Effort);
    /// See [`Hybrid::full_duty`].
    fn full_duty(&self) -> FullDuty;
    /// See [`Hybrid::mixing`].
    fn mixing(&self) -> Mixing;
    /// See [`Hybrid::slot`].
    fn slot(&self) -> u32;
    /// Further states outside the hybrid (the safety layer's force filter: one per force
    /// component), `0` by default.
    fn extra_dim(&self) -> usize {
        0
    }
    /// Reads the further states into `out` (length [`Probe::extra_dim`]).
    fn read_extra(&self, _out: &mut [f64]) {}
    /// Writes the further states.
    fn write_extra(&mut self, _v: &[f64]) {}
}

impl<I: Interface, L: SwitchedLaws<I>, D: DutyPolicy> Probe<I> for Hybrid<L, I, D> {
    type Laws = L;
    fn admittance_state(&self) -> Option<L::Admittance> {
        Hybrid::admittance_state(self).copied()
    }
    fn set_admittance_state(&mut self, s: L::Admittance) {
        Hybrid::set_admittance_state(self, s);
    }
    fn last_effort(&self) -> I::Effort {
        Hybrid::last_effort(self)
    }
    fn set_last_effort(&mut self, e: I::Effort) {
        Hybrid::set_last_effort(self, e);
    }
    fn full_duty(&self) -> FullDuty {
        Hybrid::full_duty(self)
    }
    fn mixing(&self) -> Mixing {
        Hybrid::mixing(self)
    }
    fn slot(&self) -> u32 {
        Hybrid::slot(self)
    }
}

impl<I, L, D> Probe<I> for Guarded<L, I, Hybrid<L, I, D>>
where
    I: GuardSignals,
    L: SwitchedLaws<I> + Retarget,
    D: DutyPolicy,
{
    type Laws = L;
    fn admittance_state(&self) -> Option<L::Admittance> {
        self.inner().admittance_state().copied()
    }
    fn set_admittance_state(&mut self, s: L::Admittance) {
        self.inner_mut().set_admittance_state(s);
    }
    fn last_effort(&self) -> I::Effort {
        self.inner().last_effort()
    }
    fn set_last_effort(&mut self, e: I::Effort) {
        self.inner_mut().set_last_effort(e);
    }
    fn full_duty(&self) -> FullDuty {
        self.inner().full_duty()
    }
    fn mixing(&self) -> Mixing {
        self.inner().mixing()
    }
    fn slot(&self) -> u32 {
        self.inner().slot()
    }
    fn extra_dim(&self) -> usize {
        if self.filter().is_some() {
            <I::Force as Lin>::DIM
        } else {
            0
        }
    }
    fn read_extra(&self, out: &mut [f64]) {
        if let Some(f) = self.filter() {
            let y = f.state().unwrap_or_else(I::Force::zero);
            for (i, o) in out.iter_mut().enumerate() {
                *o = y.component(i);
            }
        }
    }
    fn write_extra(&mut self, v: &[f64]) {
        if let Some(f) = self.filter_mut() {
            let mut y = I::Force::zero();
            for (i, &vi) in v.iter().enumerate() {
                y.set_component(i, vi);
            }
            f.set_state(y);
        }
    }
}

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
/// `[plant | delay line, oldest first | admittance model | last impedance command | filter]`.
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
    /// Components of the safety layer's force filter (0 without one).
    pub filter: usize,
}

/// The simulator of a hybrid run on plant `P` with laws `L` and duty policy `D`.
pub type HybridSim<'a, P, L, D> = Simulation<'a, P, Hybrid<L, <P as Plant>::Io, D>>;

impl StateLayout {
    /// The layout for `sim`'s plant and sensor, with or without the admittance state and the
    /// last impedance command.
    pub fn of<P, C>(sim: &Simulation<'_, P, C>, admittance: bool, effort: bool) -> Self
    where
        P: Plant,
        C: Probe<P::Io>,
        <C::Laws as SwitchedLaws<P::Io>>::Admittance: VectorState,
    {
        Self {
            plant: <P::State as Lin>::DIM,
            force: <<P::Io as Interface>::Force as Lin>::DIM,
            history: sim.sensor().history_len(),
            admittance: if admittance {
                <<C::Laws as SwitchedLaws<P::Io>>::Admittance as VectorState>::DIM
            } else {
                0
            },
            effort: if effort {
                <<P::Io as Interface>::Effort as Lin>::DIM
            } else {
                0
            },
            filter: sim.controller().extra_dim(),
        }
    }

    /// Length of the vector.
    pub fn dim(&self) -> usize {
        self.plant + self.force * self.history + self.admittance + self.effort + self.filter
    }

    /// Offsets of the delay line, the admittance state, the effort and the filter.
    fn offsets(&self) -> (usize, usize, usize, usize) {
        let h = self.plant;
        let a = h + self.force * self.history;
        let e = a + self.admittance;
        (h, a, e, e + self.effort)
    }
}

/// Reads `sim`'s state into `out` (length `layout.dim()`). An admittance state the controller
/// does not hold (impedance phase) reads as zero.
pub fn read_state<P, C>(sim: &Simulation<'_, P, C>, layout: &StateLayout, out: &mut [f64])
where
    P: Plant,
    C: Probe<P::Io>,
    <C::Laws as SwitchedLaws<P::Io>>::Admittance: VectorState,
{
    assert_eq!(out.len(), layout.dim(), "state vector length");
    let (oh, oa, oe, of) = layout.offsets();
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
        let s = c.admittance_state();
        let s = s.unwrap_or_else(<<C::Laws as SwitchedLaws<P::Io>>::Admittance>::zero);
        for (i, o) in out[oa..oe].iter_mut().enumerate() {
            *o = s.get(i);
        }
    }
    let e = c.last_effort();
    for (i, o) in out[oe..of].iter_mut().enumerate() {
        *o = e.component(i);
    }
    if layout.filter > 0 {
        c.read_extra(&mut out[of..]);
    }
}

/// Writes `v` (length `layout.dim()`) into `sim`'s plant, sensor and controller. Writing the
/// admittance state makes the controller resume as if the previous sample was admittance
/// ([`Hybrid::set_admittance_state`]); parts the layout leaves out are not touched.
pub fn write_state<P, C>(sim: &mut Simulation<'_, P, C>, layout: &StateLayout, v: &[f64])
where
    P: Plant,
    C: Probe<P::Io>,
    <C::Laws as SwitchedLaws<P::Io>>::Admittance: VectorState,
{
    assert_eq!(v.len(), layout.dim(), "state vector length");
    let (oh, oa, oe, of) = layout.offsets();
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
        let mut s = <<C::Laws as SwitchedLaws<P::Io>>::Admittance>::zero();
        for (i, &vi) in v[oa..oe].iter().enumerate() {
            s.set(i, vi);
        }
        c.set_admittance_state(s);
    }
    if layout.effort > 0 {
        let mut e = c.last_effort();
        for (i, &vi) in v[oe..of].iter().enumerate() {
            e.set_component(i, vi);
        }
        c.set_last_effort(e);
    }
    if layout.filter > 0 {
        c.write_extra(&v[of..]);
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
    l.extend((0..layout.filter).map(|i| format!("filter[{i}]")));
    l
}
