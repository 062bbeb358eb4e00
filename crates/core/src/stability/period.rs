//! The exact period map of the simulated closed loop, built column by column from
//! [`Simulation::step`].

use super::eigen::{eigenvalues, spectral_radius};
use super::state::{Probe, StateLayout, VectorState, labels, read_state, write_state};
use crate::control::{FullDuty, Hybrid, Mixing, SwitchedLaws};
use crate::error::ParamError;
use crate::mass::{MassIo, MassLaws, MassSetup};
use crate::plant::Plant;
use crate::policy::{FixedDuty, quantize};
use crate::profile::CommandProfile;
use crate::safety::Guarded;
use crate::setup::Setup;
use crate::sim::{SimConfig, Simulation, Task};
use nalgebra::{Complex, DMatrix};

/// The map `z_{k+1} = Φ z_k` of the closed loop's state from one switching-period boundary to the
/// next, for a fixed duty cycle (see the [module docs](super)).
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodMap {
    /// `Φ`, `dim × dim`.
    pub matrix: DMatrix<f64>,
    /// The name of each state component (row and column of `Φ`).
    pub labels: Vec<String>,
    /// The layout of the state vector.
    pub layout: StateLayout,
    /// The duty cycle analysed, quantised: `n_a / P`.
    pub duty: f64,
    /// `P`, outer samples per period.
    pub period_samples: u32,
    /// `n_a`, admittance samples per period (the last `n_a` of the `P`).
    pub admittance_samples: u32,
}

impl PeriodMap {
    /// The eigenvalues of `Φ`.
    pub fn eigenvalues(&self) -> Vec<Complex<f64>> {
        eigenvalues(&self.matrix)
    }

    /// `ρ(Φ)`: the closed loop is asymptotically stable iff `ρ < 1`.
    pub fn spectral_radius(&self) -> f64 {
        spectral_radius(&self.matrix)
    }
}

/// The linear system the analysis sees in `setup`: the same plant, model, gains, clocks and
/// sensor delay, with the parts that are not linear and time-invariant removed — Coulomb
/// friction `F_c = 0`, force noise `σ = 0`, command `x_0 ≡ 0` (so the map is linear, not
/// affine) — and a run of exactly one period with no divergence bound. Viscous friction `c_v`
/// is kept: it is linear. Errors if `setup` is invalid or its stiffness is not constant.
pub fn linear_setup<S: Setup>(setup: &S) -> Result<S, ParamError> {
    setup.validate()?;
    if setup.stiffness().constant().is_none() {
        return Err(ParamError::new(
            "environment.stiffness",
            setup.stiffness().max(),
            "must be constant for the stability analysis",
        ));
    }
    if !setup.contact().is_bilateral() {
        return Err(ParamError {
            field: "environment.contact".into(),
            value: "unilateral".into(),
            requirement: "must be \"bilateral\" for the stability analysis (a unilateral wall \
                          is not linear)"
                .into(),
        });
    }
    let mut s = setup.clone();
    s.remove_coulomb_friction();
    *s.command_mut() = CommandProfile::step(0.0);
    let sim = s.sim_mut();
    sim.sensor.noise = 0.0;
    sim.samples = sim.timing.period_samples as usize;
    sim.divergence_bound = f64::MAX;
    Ok(s)
}

/// The exact period map of the 1-DOF hybrid of `setup` at fixed duty `duty ∈ [0, 1]`, built
/// from the simulator's own step on [`linear_setup`]`(setup)`.
pub fn period_map(setup: &MassSetup, duty: f64) -> Result<PeriodMap, ParamError> {
    if !(0.0..=1.0).contains(&duty) {
        return Err(ParamError::new(
            "controller.duty",
            duty,
            "must lie in [0, 1]",
        ));
    }
    let lin = linear_setup(setup)?;
    let adm = quantize(duty, lin.sim.timing.period_samples);
    let c = Hybrid::for_timing(lin.laws(), FixedDuty(duty), &lin.sim.timing);
    // The safety layer's force filter is linear and carries state: the map includes it. The
    // other guards are nonlinear and act only at large deviations: the analysis leaves them out.
    let safety = lin.safety.linear_part();
    if safety.is_off() {
        let mut c = c;
        Ok(map_of(&lin, &mut c, adm))
    } else {
        let mut c = Guarded::new(lin.laws(), c, safety);
        Ok(map_of(&lin, &mut c, adm))
    }
}

/// The period map of `c` (a hybrid at a fixed duty of `adm` admittance samples per period,
/// perhaps in the safety layer) on the linear setup `lin`.
fn map_of<C>(lin: &MassSetup, c: &mut C, adm: u32) -> PeriodMap
where
    C: Probe<MassIo, Laws = MassLaws>,
{
    let period = lin.sim.timing.period_samples;
    let plant = lin.plant();
    let task = lin.task();
    // Averaged control carries its admittance model across every boundary (it runs at every
    // sample) unless n = 0.
    let carried = adm == period || (lin.sim.timing.mixing == Mixing::Average && adm > 0);
    let layout = boundary_layout(&plant, c, &task, &lin.sim, carried);
    let matrix = period_matrix(&plant, c, &task, &lin.sim, &layout);
    let mut labels = labels::<<MassLaws as SwitchedLaws<_>>::Admittance>(&layout);
    labels[0] = "x".into();
    labels[1] = "xdot".into();
    PeriodMap {
        matrix,
        labels,
        layout,
        duty: f64::from(adm) / f64::from(period),
        period_samples: period,
        admittance_samples: adm,
    }
}

/// `ρ` of the exact period map (see [`period_map`]).
pub fn spectral_radius_of(setup: &MassSetup, duty: f64) -> Result<f64, ParamError> {
    Ok(period_map(setup, duty)?.spectral_radius())
}

/// The components live at a period boundary: plant and delay line always; the admittance state
/// only if the period starts in admittance (`n = 1`: it carries over) without the reset; the
/// last impedance command only for `n = 1` with the reset ([`FullDuty::Reset`]: the boundary's
/// transfer differences it), never otherwise for a fixed duty (it is read only at an impedance
/// → admittance switch, and every period that has one has written it earlier in the same
/// period).
pub fn boundary_layout<P, C>(
    plant: &P,
    controller: &mut C,
    task: &Task,
    cfg: &SimConfig,
    admittance_first: bool,
) -> StateLayout
where
    P: Plant,
    C: Probe<P::Io>,
    <C::Laws as SwitchedLaws<P::Io>>::Admittance: VectorState,
{
    // With the reset (FullDuty::Reset) an all-admittance period restarts the model from the
    // transfer at its boundary: the model is not carried over, the impedance command of the
    // boundary's previous sample (the backward difference's other end) is.
    let reset = admittance_first
        && controller.full_duty() == FullDuty::Reset
        && controller.mixing() == Mixing::Switch;
    let sim = Simulation::new(plant, controller, task, cfg);
    StateLayout::of(&sim, admittance_first && !reset, reset)
}

/// Runs one switching period of `P` samples from a period boundary with the state `z_in`, and
/// reads the state at the next boundary into `z_out`. A fresh simulation (and a reset
/// controller) per call, so calls are independent.
pub fn run_period<P, C>(
    plant: &P,
    controller: &mut C,
    task: &Task,
    cfg: &SimConfig,
    layout: &StateLayout,
    z_in: &[f64],
    z_out: &mut [f64],
) where
    P: Plant,
    C: Probe<P::Io>,
    <C::Laws as SwitchedLaws<P::Io>>::Admittance: VectorState,
{
    let mut sim = Simulation::new(plant, controller, task, cfg);
    write_state(&mut sim, layout, z_in);
    for _ in 0..cfg.timing.period_samples {
        sim.step(&mut ());
    }
    debug_assert_eq!(sim.controller().slot(), 0, "ended on a period boundary");
    read_state(&sim, layout, z_out);
}

/// `Φ` column by column: column `j` is [`run_period`] from the `j`-th unit vector. Exact for a
/// linear, time-invariant closed loop (zero command, no Coulomb friction, no noise, constant
/// stiffness; see [`linear_setup`]).
pub fn period_matrix<P, C>(
    plant: &P,
    controller: &mut C,
    task: &Task,
    cfg: &SimConfig,
    layout: &StateLayout,
) -> DMatrix<f64>
where
    P: Plant,
    C: Probe<P::Io>,
    <C::Laws as SwitchedLaws<P::Io>>::Admittance: VectorState,
{
    let n = layout.dim();
    let mut phi = DMatrix::zeros(n, n);
    let mut z = vec![0.0; n];
    let mut out = vec![0.0; n];
    for j in 0..n {
        z.fill(0.0);
        z[j] = 1.0;
        run_period(plant, controller, task, cfg, layout, &z, &mut out);
        phi.column_mut(j).copy_from_slice(&out);
    }
    phi
}
