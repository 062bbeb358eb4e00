//! The arm's period map, linearised about its periodic steady state (MODEL §5, §14).
//!
//! The arm's closed loop is nonlinear (`M(q)`, `C(q, q̇)`, `G(q)`, the Jacobian, the inverse
//! kinematics), so its period map `F` is not linear. With Coulomb friction and noise off, a
//! constant stiffness and the command held at the contact point (`x_0 ≡ 0`), `F` is smooth and
//! time-invariant, and the loop's stability about its steady state is decided by the spectral
//! radius of the Jacobian `Φ = ∂F/∂z` at the fixed point `z* = F(z*)`.
//!
//! **Decision — the linearisation point.** The initial configuration at rest is not an
//! equilibrium of the nominal loop: the controllers compensate gravity with the model's `Ĝ`
//! (`M̂ = 0.8 M`, `m̂ = 0.9 m`), so the arm sags until the impedance spring (tangentially) and
//! the wall (normally) hold the difference `G − Ĝ`; in the hybrid the impedance and admittance
//! phases hold it with different offsets, so the steady state is a `δ`-periodic orbit, not a
//! point. The analysis linearises about that orbit: `z*` is found by Newton's method on
//! `F(z) − z` from the initial configuration at rest ([`fixed_point`]), which converges whether
//! the orbit is stable or not, and [`ArmPeriodMap::offset`] reports how far it is from the
//! contact point (at the nominal parameters 1.8 cm along the wall, and into it 8 mm at 10 N/m,
//! 0.1 mm at 8000 N/m; zero with an exact model or `g = 0`, where the initial configuration is
//! the equilibrium). Keeping the model
//! error rather than setting `model = plant` keeps what the model error does to the loop (the
//! force feedback through `M̂ J⁻¹ M_d⁻¹ − Jᵀ`, as `m̂` does for the mass).
//!
//! `Φ` is the central-difference Jacobian of [`run_period`] — the simulator's own
//! [`Simulation::step`](crate::sim::Simulation::step) — at `z*`, with per-component steps
//! `η s_j` ([`ArmCoordinates::scales`], [`LinearisationOptions`]). The state is the mass's, with vectors:
//! `(q1, q2, q̇1, q̇2)`, the delay line of Cartesian force samples (`⌊T_d/h⌋ + 2` of them, two
//! components each), and for `n = 1` only the admittance model's `(ε, ε̇)` (four components);
//! the map works in the subspace where each force sample is along the wall's normal, which
//! holds its whole image ([`ArmCoordinates`]).

use super::grid::{Duties, for_each_point, setup_at};
use super::linearise::{FixedPoint, LinearisationOptions, central_jacobian, fixed_point};
use super::period::{PeriodMap, boundary_layout, linear_setup, run_period};
use super::state::{StateLayout, VectorState, labels, read_state};
use crate::arm::{ArmAdmittance, ArmSetup};
use crate::control::Hybrid;
use crate::error::ParamError;
use crate::policy::{FixedDuty, quantize};
use crate::sim::Simulation;
use nalgebra::Vector2;

impl VectorState for ArmAdmittance {
    const DIM: usize = 4;
    const LABELS: &'static [&'static str] = &["p_d_x", "p_d_y", "pdot_d_x", "pdot_d_y"];
    fn zero() -> Self {
        Self::default()
    }
    fn get(&self, i: usize) -> f64 {
        [self.p[0], self.p[1], self.p_dot[0], self.p_dot[1]][i]
    }
    fn set(&mut self, i: usize, v: f64) {
        match i {
            0 => self.p[0] = v,
            1 => self.p[1] = v,
            2 => self.p_dot[0] = v,
            _ => self.p_dot[1] = v,
        }
    }
}

/// The coordinates of the arm's period map: the simulator's state vector ([`StateLayout`]),
/// with each force sample of the delay line replaced by its normal component `n̂ · F` when the
/// whole line is rewritten within one period.
///
/// The wall pushes along its normal only (`F_ext = −k_e n̂ n̂ᵀ (p − p_c)`), so every force
/// sample the simulator records is a multiple of `n̂`. If the line holds no more plant steps
/// than a period has, every sample at a period boundary was recorded during the period: the
/// period map's image lies in the subspace `V` of states whose force samples are along `n̂`,
/// and in a basis `(V, V^⊥)` its Jacobian is `[[A, B], [0, 0]]`. Its eigenvalues are those of
/// `A` — the map restricted to `V` — and zeros, so the analysis works in `V`: about half the
/// dimension (26 instead of 48 at `T_d = 2 ms`), half the runs. A longer delay line keeps all
/// components (`reduced = false`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmCoordinates {
    /// The simulator's state layout.
    pub layout: StateLayout,
    /// `n̂`.
    pub normal: Vector2<f64>,
    /// Whether the force samples are reduced to their normal components.
    pub reduced: bool,
}

impl ArmCoordinates {
    /// The coordinates for `layout` with wall normal `normal`, reduced if the delay line of
    /// `history_steps ≤ period_steps` plant steps is rewritten within a period.
    pub fn new(layout: StateLayout, normal: Vector2<f64>, period_steps: usize) -> Self {
        Self {
            layout,
            normal,
            reduced: layout.force == 2 && layout.history <= period_steps,
        }
    }

    /// Components per force sample in these coordinates.
    fn per_force(&self) -> usize {
        if self.reduced { 1 } else { self.layout.force }
    }

    /// The dimension.
    pub fn dim(&self) -> usize {
        let l = &self.layout;
        l.plant + self.per_force() * l.history + l.admittance + l.effort + l.filter
    }

    /// The simulator's state vector `z` (length `layout.dim()`) of coordinates `w`.
    pub fn embed(&self, w: &[f64], z: &mut [f64]) {
        let l = &self.layout;
        if !self.reduced {
            z.copy_from_slice(w);
            return;
        }
        let (p, h) = (l.plant, l.history);
        z[..p].copy_from_slice(&w[..p]);
        for j in 0..h {
            z[p + 2 * j] = self.normal[0] * w[p + j];
            z[p + 2 * j + 1] = self.normal[1] * w[p + j];
        }
        z[p + 2 * h..].copy_from_slice(&w[p + h..]);
    }

    /// The coordinates `w` of the simulator's state vector `z` (the normal components of its
    /// force samples).
    pub fn project(&self, z: &[f64], w: &mut [f64]) {
        let l = &self.layout;
        if !self.reduced {
            w.copy_from_slice(z);
            return;
        }
        let (p, h) = (l.plant, l.history);
        w[..p].copy_from_slice(&z[..p]);
        for j in 0..h {
            w[p + j] = self.normal[0] * z[p + 2 * j] + self.normal[1] * z[p + 2 * j + 1];
        }
        w[p + h..].copy_from_slice(&z[p + 2 * h..]);
    }

    /// The scale `s_j` of each coordinate, in its unit: a joint angle of 1 rad; a joint rate
    /// of 0.1 rad per sample period `T` (100 rad/s at 1 ms); a force sample (or its normal
    /// component) of `(1 kg)(1 m)/T²` (the force that moves 1 kg by 1 m in one sample squared,
    /// so a force step moves the arm about as much as an angle step, well above the rounding
    /// of the absolute angles); an admittance offset of 1 m and a rate of 1 m per `T`. They set
    /// the difference steps (`η s_j`) and the fixed point's tolerance.
    ///
    /// The rate's scale is smaller than `1/T` because Coriolis and `J̇ q̇` are quadratic in
    /// `q̇`: with `1/T` the central differences' `O(ε²)` error in the impedance loop was 1.3e-9
    /// relative in `ρ` at `η = 1e-5`, with `0.1/T` it is below 1e-10 (measured in
    /// `stability_arm_pure`).
    pub fn scales(&self, sample_period: f64) -> Vec<f64> {
        let t = sample_period;
        let l = &self.layout;
        let mut s = Vec::with_capacity(self.dim());
        s.extend([1.0, 1.0, 0.1 / t, 0.1 / t]);
        s.extend(std::iter::repeat_n(
            1.0 / (t * t),
            self.per_force() * l.history,
        ));
        if l.admittance > 0 {
            s.extend([1.0, 1.0, 1.0 / t, 1.0 / t]);
        }
        s.extend(std::iter::repeat_n(1.0 / (t * t), l.effort));
        // The safety layer's filtered force, a force like the delay line's samples.
        s.extend(std::iter::repeat_n(1.0 / (t * t), l.filter));
        s
    }

    /// The coordinates' names: `q1, q2, q1dot, q2dot`, `force[-jh].n` (normal) or
    /// `force[-jh].c`, the admittance state's.
    pub fn labels(&self) -> Vec<String> {
        let mut l = labels::<ArmAdmittance>(&self.layout);
        for (a, name) in l.iter_mut().zip(["q1", "q2", "q1dot", "q2dot"]) {
            *a = name.into();
        }
        if self.reduced {
            let p = self.layout.plant;
            let h = self.layout.history;
            let forces: Vec<String> = (0..h)
                .map(|j| format!("force[-{}h].n", h - 1 - j))
                .collect();
            l.splice(p..p + 2 * h, forces);
        }
        l
    }
}

/// The arm's linearised period map and the point it was linearised about.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmPeriodMap {
    /// `Φ = ∂F/∂w` at `w*`, in the coordinates [`coordinates`](Self::coordinates), with its
    /// labels; `map.layout` is the simulator's state layout.
    pub map: PeriodMap,
    /// The coordinates of `Φ`.
    pub coordinates: ArmCoordinates,
    /// `w*` and how it was found (in the coordinates of `Φ`).
    pub fixed_point: FixedPoint,
    /// `z*`, the simulator's state vector at the fixed point (layout `map.layout`).
    pub steady_state: Vec<f64>,
    /// The end effector at `z*` relative to the contact point, in the wall's frame:
    /// `(n̂ · (p* − p_c), t̂ · (p* − p_c))` (m).
    pub offset: (f64, f64),
}

impl ArmPeriodMap {
    /// `ρ(Φ)`: the steady state is asymptotically stable iff `ρ < 1`.
    pub fn spectral_radius(&self) -> f64 {
        self.map.spectral_radius()
    }
}

/// The arm's period map at fixed duty `duty ∈ [0, 1]`, linearised about its periodic steady
/// state with the default options (see the [module docs](self)).
pub fn arm_period_map(setup: &ArmSetup, duty: f64) -> Result<ArmPeriodMap, ParamError> {
    arm_period_map_with(setup, duty, &LinearisationOptions::DEFAULT)
}

/// [`arm_period_map`] with the given difference step and fixed-point tolerance.
pub fn arm_period_map_with(
    setup: &ArmSetup,
    duty: f64,
    opts: &LinearisationOptions,
) -> Result<ArmPeriodMap, ParamError> {
    if !(0.0..=1.0).contains(&duty) {
        return Err(ParamError::new(
            "controller.duty",
            duty,
            "must lie in [0, 1]",
        ));
    }
    let lin = linear_setup(setup)?;
    let c = Hybrid::for_timing(lin.laws(), FixedDuty(duty), &lin.sim.timing);
    // The safety layer's force filter is linear and carries state (two components: the map
    // keeps both, the tangential one decays on its own); the other guards are left out.
    let safety = lin.safety.linear_part();
    if safety.is_off() {
        let mut c = c;
        arm_map_of(&lin, &mut c, duty, opts)
    } else {
        let mut c = crate::safety::Guarded::new(lin.laws(), c, safety);
        arm_map_of(&lin, &mut c, duty, opts)
    }
}

/// The arm's period map of `c` (a hybrid at `duty`, perhaps in the safety layer) on the
/// linear setup `lin`.
fn arm_map_of<C>(
    lin: &ArmSetup,
    c: &mut C,
    duty: f64,
    opts: &LinearisationOptions,
) -> Result<ArmPeriodMap, ParamError>
where
    C: super::state::Probe<crate::arm::ArmIo, Laws = crate::arm::ArmLaws>,
{
    let timing = lin.sim.timing;
    let period = timing.period_samples;
    let adm = quantize(duty, period);
    let plant = lin.plant();
    let task = lin.task();
    // Averaged control carries its admittance model across every boundary unless n = 0.
    let carried = adm == period || (timing.mixing == crate::control::Mixing::Average && adm > 0);
    let layout = boundary_layout(&plant, &mut *c, &task, &lin.sim, carried);
    let steps_per_period = period as usize * timing.substeps as usize;
    let coords = ArmCoordinates::new(layout, plant.wall().normal(), steps_per_period);
    // The initial configuration at rest, as the simulator holds it at t = 0.
    let mut z = vec![0.0; layout.dim()];
    read_state(
        &Simulation::new(&plant, &mut *c, &task, &lin.sim),
        &layout,
        &mut z,
    );
    if layout.admittance > 0 {
        // A fresh hybrid holds no admittance state; start the model where it would start, at the
        // plant state (the desired trajectory is absolute, so zero is not a neutral value).
        use crate::plant::Plant as _;
        let x0 = plant.initial_state();
        let input = crate::plant::Input {
            t: 0.0,
            kin: plant.kinematics(&x0),
            force: Vector2::zeros(),
            reference: plant.reference(task.command.eval(0.0)),
        };
        let s = <crate::arm::ArmLaws as crate::control::SwitchedLaws<crate::arm::ArmIo>>::admittance_from_plant(
            &lin.laws(),
            &input,
        );
        let at = layout.plant + layout.force * layout.history;
        for i in 0..ArmAdmittance::DIM {
            z[at + i] = s.get(i);
        }
    }
    let mut w0 = vec![0.0; coords.dim()];
    coords.project(&z, &mut w0);
    let scales = coords.scales(timing.sample_period);
    let mut z_out = vec![0.0; layout.dim()];
    let mut f = |w: &[f64], out: &mut [f64]| {
        coords.embed(w, &mut z);
        run_period(&plant, &mut *c, &task, &lin.sim, &layout, &z, &mut z_out);
        coords.project(&z_out, out);
    };
    let fp = fixed_point(&mut f, &w0, &scales, opts);
    let steps: Vec<f64> = scales.iter().map(|s| s * opts.rel_step).collect();
    let matrix = central_jacobian(&mut f, &fp.z, &steps);
    let mut steady_state = vec![0.0; layout.dim()];
    coords.embed(&fp.z, &mut steady_state);
    let x = nalgebra::Vector4::new(fp.z[0], fp.z[1], fp.z[2], fp.z[3]);
    let wall = plant.wall();
    let offset = wall.to_env(&(plant.position(&x) - wall.contact()));
    Ok(ArmPeriodMap {
        map: PeriodMap {
            matrix,
            labels: coords.labels(),
            layout,
            duty: f64::from(adm) / f64::from(period),
            period_samples: period,
            admittance_samples: adm,
        },
        coordinates: coords,
        fixed_point: fp,
        steady_state,
        offset,
    })
}

/// One grid point of the arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmGridRow {
    /// `δ` (s), as given.
    pub period: f64,
    /// `T_d` (s).
    pub delay: f64,
    /// `k_e` (N/m).
    pub stiffness: f64,
    /// `n`, quantised to `1/P`.
    pub duty: f64,
    /// `ρ` of the linearised period map.
    pub rho: f64,
    /// Normal offset of the linearisation point from the contact point (m).
    pub normal_offset: f64,
    /// Tangential offset of the linearisation point from the contact point (m).
    pub tangential_offset: f64,
    /// The fixed point's scaled residual `max_j |F(z*)_j − z*_j| / s_j`.
    pub residual: f64,
    /// Whether the fixed-point iteration converged.
    pub converged: bool,
}

impl ArmGridRow {
    /// Whether the linearisation is asymptotically stable (`ρ < 1`).
    pub fn stable(&self) -> bool {
        self.rho < 1.0
    }
}

/// `ρ` of the arm's linearised period map at every point of periods × delays × stiffnesses ×
/// duties (rows period-major, then delay, stiffness, duty), in parallel; `on_row` sees each row
/// as it is done (in any order; for progress reports). The rows do not depend on the thread
/// count.
#[allow(clippy::too_many_arguments)] // the grid's four axes, the options and the observer
pub fn arm_rho_grid_observed(
    setup: &ArmSetup,
    stiffnesses: &[f64],
    duties: Duties<'_>,
    periods: &[f64],
    delays: &[f64],
    opts: &LinearisationOptions,
    on_row: &(dyn Fn(&ArmGridRow) + Sync),
) -> Result<Vec<ArmGridRow>, ParamError> {
    for_each_point(
        stiffnesses,
        duties,
        periods,
        delays,
        |period, delay, ke| {
            let s = setup_at(setup, period, delay, ke)?;
            let p = s.sim.timing.period_samples;
            Ok((s, p))
        },
        |s: &ArmSetup, n, period| {
            let m = arm_period_map_with(s, n, opts)?;
            let row = ArmGridRow {
                period,
                delay: s.sim.sensor.delay,
                stiffness: s.stiffness.at(0.0),
                duty: m.map.duty,
                rho: m.spectral_radius(),
                normal_offset: m.offset.0,
                tangential_offset: m.offset.1,
                residual: m.fixed_point.residual,
                converged: m.fixed_point.converged,
            };
            on_row(&row);
            Ok(row)
        },
    )
}

/// [`arm_rho_grid_observed`] with the default options and no observer.
pub fn arm_rho_grid(
    setup: &ArmSetup,
    stiffnesses: &[f64],
    duties: Duties<'_>,
    periods: &[f64],
    delays: &[f64],
) -> Result<Vec<ArmGridRow>, ParamError> {
    arm_rho_grid_observed(
        setup,
        stiffnesses,
        duties,
        periods,
        delays,
        &LinearisationOptions::DEFAULT,
        &|_| {},
    )
}

/// For each stiffness, the largest duty on `setup`'s `1/P` grid such that every duty from `0`
/// to it is stable, or `None` if `n = 0` is unstable (as [`max_stable_duty`] for the mass).
///
/// [`max_stable_duty`]: super::max_stable_duty
pub fn arm_max_stable_duty(
    setup: &ArmSetup,
    stiffnesses: &[f64],
) -> Result<Vec<Option<f64>>, ParamError> {
    let period = setup.sim.timing.switching_period();
    let delay = setup.sim.sensor.delay;
    let rows = arm_rho_grid(setup, stiffnesses, Duties::Grid, &[period], &[delay])?;
    let per_ke = setup.sim.timing.period_samples as usize + 1;
    Ok(rows
        .chunks(per_ke)
        .map(|c| super::grid::max_stable_in(c.iter().map(|r| (r.duty, r.rho))))
        .collect())
}
