//! The training set (thesis §5.2.1–5.2.3, §5.4; MODEL §13): a plant template, the stiffnesses and
//! the command steps, each pair one run with its own fixed noise stream.
//!
//! Run `j = r·K·S + i·S + d` is noise draw `r` (of `D` draws) of stiffness `i` (of `K`) with
//! step `d` (of `S` steps); its force noise is `ChaCha8Rng::seed_from_u64(noise_seed)` on stream
//! `j`, so the fitness is a deterministic function of the policy, the same on every thread count
//! and in every optimiser. With the thesis's single draw (`D = 1`) run `j = i·S + d`.
//!
//! Several draws make the fitness an average over independent noise realisations of every
//! (stiffness, step) pair, so a policy cannot be fitted to one fixed noise sequence; the held-out
//! evaluation ([`super::heldout`]) then uses noise seeds no training run used.

use crate::arm::ArmSetup;
use crate::error::{ParamError, finite, positive};
use crate::mass::MassSetup;
use crate::policy::NeuralPolicy;
use crate::profile::{CommandProfile, Stiffness};
use crate::sim::SimConfig;

/// The plant every run of the set simulates; each run replaces its stiffness, command and noise
/// stream.
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::large_enum_variant)] // built once per training
pub enum PlantTemplate {
    /// The 1-DOF mass (thesis ch. 2).
    Mass(MassSetup),
    /// The 2-link arm (thesis ch. 3).
    Arm(ArmSetup),
}

impl PlantTemplate {
    /// The network's inputs for this plant: 3 (mass) or 6 (arm).
    pub fn inputs(&self) -> usize {
        match self {
            PlantTemplate::Mass(_) => 3,
            PlantTemplate::Arm(_) => 6,
        }
    }

    /// The network's parameter count: 19 (mass) or 31 (arm).
    pub fn parameter_count(&self) -> usize {
        NeuralPolicy::parameter_count(self.inputs())
    }

    /// The clocks, sensor and divergence bound of every run.
    pub fn sim(&self) -> &SimConfig {
        match self {
            PlantTemplate::Mass(s) => &s.sim,
            PlantTemplate::Arm(s) => &s.sim,
        }
    }

    /// `"mass"` or `"arm"`.
    pub fn name(&self) -> &'static str {
        match self {
            PlantTemplate::Mass(_) => "mass",
            PlantTemplate::Arm(_) => "arm",
        }
    }
}

/// One run of the set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSpec {
    /// Index of the run, `i·S + d`.
    pub index: usize,
    /// Index of the stiffness.
    pub stiffness_index: usize,
    /// Index of the step.
    pub step_index: usize,
    /// Index of the noise draw.
    pub draw: usize,
    /// `k_e` (N/m).
    pub stiffness: f64,
    /// The step's height (m).
    pub step: f64,
}

/// A second step in every run's command (thesis fig 5.4's double step): at `at` the command
/// moves from the run's step height to `to`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SecondStep {
    /// When the command takes its second step (s), inside the run.
    pub at: f64,
    /// The level it steps to (m).
    pub to: f64,
}

/// The stiffnesses × steps over which the fitness is summed.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainingSet {
    /// The plant; its stiffness, command, seed and stream are replaced per run.
    pub plant: PlantTemplate,
    /// `k_e` values (N/m), constant over each run.
    pub stiffness: Vec<f64>,
    /// Step heights (m) from the contact point at `t = 0`: one reward per step (eq 5.6–5.7).
    pub steps: Vec<f64>,
    /// A second step in every run (`None`, the thesis's choice: one step per run). With
    /// `Some`, run `(i, d)` commands `steps[d]` from `t = 0` and `to` from `at` on, one
    /// trajectory (the double step the thesis tried first, §5.2.1).
    pub second_step: Option<SecondStep>,
    /// Seed of every run's noise generator.
    pub noise_seed: u64,
    /// Independent noise draws of every (stiffness, step) pair (`>= 1`; the thesis: 1). Each
    /// reward `R_d` is the mean over the draws of the summed costs.
    pub draws: usize,
    /// A factor on the cost of every (stiffness, step) pair, indexed `i·S + d`; empty: 1 (the
    /// thesis). [`Self::normalised`] sets it to the reciprocal of the best fixed duty's cost,
    /// so every stiffness weighs the same in `F`.
    pub cost_scale: Vec<f64>,
    /// The cost given to a run that diverged or failed (m² s): finite, so the fitness never is
    /// NaN or infinite.
    pub penalty: f64,
}

impl TrainingSet {
    /// The default penalty of a diverged run (m² s). A run that finishes inside the default
    /// divergence bound of 10 m costs at most `½ (10 + 0.5)² · 1 s ≈ 55`, so a diverged run
    /// always costs more than any finished one.
    pub const PENALTY: f64 = 100.0;

    /// The thesis's default noise seed of the training runs.
    pub const NOISE_SEED: u64 = 1;

    /// The thesis's stiffnesses: 10 to 3210 N/m in steps of 200 (17 values, §5.2.2).
    pub fn thesis_stiffnesses() -> Vec<f64> {
        (0..17).map(|i| 10.0 + 200.0 * f64::from(i)).collect()
    }

    /// The thesis's set for `plant`: 17 stiffnesses, steps of +0.5 m and −0.5 m (§5.2.1).
    pub fn thesis(plant: PlantTemplate) -> Self {
        Self {
            plant,
            stiffness: Self::thesis_stiffnesses(),
            steps: vec![0.5, -0.5],
            second_step: None,
            noise_seed: Self::NOISE_SEED,
            draws: 1,
            cost_scale: Vec::new(),
            penalty: Self::PENALTY,
        }
    }

    /// The thesis's 1-DOF set with the nominal mass (MODEL §4).
    pub fn thesis_mass() -> Self {
        Self::thesis(PlantTemplate::Mass(MassSetup::nominal(10.0)))
    }

    /// The thesis's 2-DOF set with the nominal arm (MODEL §5).
    pub fn thesis_arm() -> Self {
        Self::thesis(PlantTemplate::Arm(ArmSetup::nominal(10.0)))
    }

    /// Number of runs, draws × stiffnesses × steps.
    pub fn runs(&self) -> usize {
        self.stiffness.len() * self.steps.len() * self.draws
    }

    /// Run `index` (`r·K·S + i·S + d`).
    ///
    /// # Panics
    /// If `index >= self.runs()`.
    pub fn run(&self, index: usize) -> RunSpec {
        let s = self.steps.len();
        let per_draw = self.stiffness.len() * s;
        assert!(index < self.runs(), "run {index} of {}", self.runs());
        let within = index % per_draw;
        RunSpec {
            index,
            stiffness_index: within / s,
            step_index: within % s,
            draw: index / per_draw,
            stiffness: self.stiffness[within / s],
            step: self.steps[within % s],
        }
    }

    /// The cost factor of run `index` (1 without [`Self::cost_scale`]).
    #[inline]
    pub fn scale(&self, index: usize) -> f64 {
        if self.cost_scale.is_empty() {
            1.0
        } else {
            self.cost_scale[index % self.cost_scale.len()]
        }
    }

    /// Every run, in index order.
    pub fn run_specs(&self) -> impl Iterator<Item = RunSpec> + '_ {
        (0..self.runs()).map(|i| self.run(i))
    }

    /// The command of run `r`: its step from `t = 0`, then the [`SecondStep`] if there is one.
    pub fn command(&self, r: &RunSpec) -> CommandProfile {
        match self.second_step {
            None => CommandProfile::step(r.step),
            Some(s) => CommandProfile::Steps {
                times: vec![0.0, s.at],
                values: vec![r.step, s.to],
            },
        }
    }

    /// The simulation settings of run `r`: the template's with this run's seed and stream.
    pub fn sim_config(&self, r: &RunSpec) -> SimConfig {
        let mut sim = *self.plant.sim();
        sim.seed = self.noise_seed;
        sim.stream = r.index as u64;
        sim
    }

    /// The 1-DOF setup of run `r`, if the plant is the mass.
    pub fn mass_setup(&self, r: &RunSpec) -> Option<MassSetup> {
        let PlantTemplate::Mass(t) = &self.plant else {
            return None;
        };
        let mut s = t.clone();
        s.stiffness = Stiffness::Constant(r.stiffness);
        s.command = self.command(r);
        s.sim = self.sim_config(r);
        Some(s)
    }

    /// The arm setup of run `r`, if the plant is the arm.
    pub fn arm_setup(&self, r: &RunSpec) -> Option<ArmSetup> {
        let PlantTemplate::Arm(t) = &self.plant else {
            return None;
        };
        let mut s = t.clone();
        s.stiffness = Stiffness::Constant(r.stiffness);
        s.command = self.command(r);
        s.sim = self.sim_config(r);
        Some(s)
    }

    /// Checks the set: at least one stiffness and one step, stiffnesses `>= 0`, steps finite, a
    /// penalty `> 0`, and every run's setup valid.
    pub fn validate(&self) -> Result<(), ParamError> {
        let bilateral = match &self.plant {
            PlantTemplate::Mass(s) => s.contact.is_bilateral(),
            PlantTemplate::Arm(s) => s.contact.is_bilateral(),
        };
        if !bilateral {
            return Err(ParamError {
                field: "environment.contact".into(),
                value: "unilateral".into(),
                requirement: "must be \"bilateral\" for training (the batched kernels model \
                              the thesis's bilateral spring only)"
                    .into(),
            });
        }
        if self.stiffness.is_empty() {
            return Err(ParamError::new(
                "stiffness",
                0.0,
                "needs at least one value",
            ));
        }
        if self.steps.is_empty() {
            return Err(ParamError::new("steps", 0.0, "needs at least one value"));
        }
        if self.draws == 0 {
            return Err(ParamError::new("draws", 0.0, "needs at least one draw"));
        }
        if self.plant.sim().timing.full_duty != crate::control::FullDuty::Admittance {
            return Err(ParamError {
                field: "controller.full_duty".into(),
                value: format!("\"{}\"", self.plant.sim().timing.full_duty.name()),
                requirement: "the training kernels implement n = 1 as pure admittance only \
                              (full_duty = \"admittance\")"
                    .into(),
            });
        }
        if self.plant.sim().timing.mixing != crate::control::Mixing::Switch {
            return Err(ParamError {
                field: "controller.kind".into(),
                value: "\"averaged\"".into(),
                requirement: "the training kernels implement the hybrid's switch only \
                              (kind = \"hybrid\")"
                    .into(),
            });
        }
        if self.draws > 1000 {
            return Err(ParamError::new(
                "draws",
                self.draws as f64,
                "at most 1000 draws per pair",
            ));
        }
        let pairs = self.stiffness.len() * self.steps.len();
        if !self.cost_scale.is_empty() && self.cost_scale.len() != pairs {
            return Err(ParamError::new(
                "cost_scale",
                self.cost_scale.len() as f64,
                format!("needs one factor per (stiffness, step) pair: {pairs}"),
            ));
        }
        for (i, c) in self.cost_scale.iter().enumerate() {
            positive(&format!("cost_scale[{i}]"), *c)?;
        }
        for (i, k) in self.stiffness.iter().enumerate() {
            crate::error::non_negative(&format!("stiffness[{i}]"), *k)?;
        }
        for (i, a) in self.steps.iter().enumerate() {
            finite(&format!("steps[{i}]"), *a)?;
        }
        positive("penalty", self.penalty)?;
        if let Some(s) = self.second_step {
            let sim = self.plant.sim();
            let end = sim.samples as f64 * sim.timing.sample_period;
            finite("second_step.to", s.to)?;
            if !(s.at > 0.0 && s.at < end) {
                return Err(ParamError::new(
                    "second_step.at",
                    s.at,
                    format!("must lie inside the run, in (0, {end}) s"),
                ));
            }
        }
        for r in self.run_specs() {
            match &self.plant {
                PlantTemplate::Mass(_) => self.mass_setup(&r).map(|s| s.validate()),
                PlantTemplate::Arm(_) => self.arm_setup(&r).map(|s| s.validate()),
            }
            .unwrap_or(Ok(()))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_set_has_34_runs_with_distinct_streams() {
        let set = TrainingSet::thesis_mass();
        assert_eq!(set.runs(), 34);
        assert_eq!(set.stiffness.last(), Some(&3210.0));
        let r = set.run(5);
        assert_eq!(
            (r.stiffness_index, r.step_index, r.stiffness, r.step),
            (2, 1, 410.0, -0.5)
        );
        let s = set.mass_setup(&r).unwrap();
        assert_eq!((s.sim.seed, s.sim.stream), (TrainingSet::NOISE_SEED, 5));
        assert!(set.arm_setup(&r).is_none());
        set.validate().unwrap();
        assert_eq!(TrainingSet::thesis_arm().plant.parameter_count(), 31);
    }

    #[test]
    fn a_second_step_makes_each_run_one_double_step_trajectory() {
        let mut set = TrainingSet::thesis_mass();
        set.steps = vec![0.5];
        set.second_step = Some(SecondStep { at: 1.0, to: 0.0 });
        // A 1 s run cannot hold a step at 1 s; a 2 s run can.
        assert_eq!(set.validate().unwrap_err().field, "second_step.at");
        if let PlantTemplate::Mass(m) = &mut set.plant {
            m.sim.samples = m.sim.timing.samples_in(2.0).unwrap();
        }
        set.validate().unwrap();
        assert_eq!(set.runs(), 17);
        let c = set.mass_setup(&set.run(3)).unwrap().command;
        assert_eq!((c.eval(0.0).pos, c.eval(0.999).pos), (0.5, 0.5));
        assert_eq!((c.eval(1.0).pos, c.eval(1.999).pos), (0.0, 0.0));
    }

    #[test]
    fn draws_repeat_every_pair_on_fresh_streams() {
        let mut set = TrainingSet::thesis_mass();
        set.draws = 3;
        assert_eq!(set.runs(), 102);
        // Draw 0 is the single-draw set, run for run.
        let one = TrainingSet::thesis_mass();
        for j in 0..34 {
            assert_eq!(set.run(j), one.run(j));
        }
        let r = set.run(34 * 2 + 5);
        assert_eq!(
            (r.draw, r.stiffness_index, r.step_index, r.stiffness, r.step),
            (2, 2, 1, 410.0, -0.5)
        );
        assert_eq!(set.mass_setup(&r).unwrap().sim.stream, 73);
        set.draws = 0;
        assert_eq!(set.validate().unwrap_err().field, "draws");
    }
}
