//! CMA-ES (Hansen, "The CMA Evolution Strategy: A Tutorial", 2016) with bounds by mirroring and
//! IPOP restarts (Auger & Hansen 2005: each restart doubles the population).
//!
//! The search runs in coordinates scaled by each variable's range (its bounds, or the initial
//! range for an unbounded one), so the 1500-wide position weights and the 10-wide force weights
//! start with the same relative step `sigma0`. A sample outside a bound is evaluated at its
//! mirror image inside (the distribution itself stays unbounded, so the update is the standard
//! one); the reported solutions are the mirrored points, always feasible.
//!
//! A restart begins when the population's fitness has flattened (`tol_fun`, relative), the step
//! has collapsed (`tol_x`), or the covariance is ill-conditioned (condition number > 1e14).

use super::{
    Bounds, GenerationStats, Objective, StopReason, generation_stream, mean_median, ranking,
    stream_rng,
};
use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rand::RngExt;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// CMA-ES's settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CmaesSettings {
    /// λ of the first run; `None`: `4 + floor(3 ln n)`.
    pub population: Option<usize>,
    /// Initial step, in units of each variable's range.
    pub sigma0: f64,
    /// Restarts after the first run.
    pub max_restarts: u32,
    /// λ grows by this factor at each restart (IPOP).
    pub population_growth: f64,
    /// A restart begins when the best fitness of the last `10 + ⌈30 n/λ⌉` generations and the
    /// current population span less than `tol_fun · |best|`.
    pub tol_fun: f64,
    /// A restart begins when `σ · max(|p_c|, √diag C)` falls below this (range units).
    pub tol_x: f64,
    /// Evaluation budget; `None`: none.
    pub max_evaluations: Option<u64>,
    /// Generation limit over all restarts; `None`: none.
    pub max_generations: Option<u64>,
    /// Stop at a fitness at or below this; `None`: none.
    pub fitness_limit: Option<f64>,
}

impl Default for CmaesSettings {
    fn default() -> Self {
        Self {
            population: None,
            sigma0: 0.3,
            max_restarts: 9,
            population_growth: 2.0,
            tol_fun: 1e-12,
            tol_x: 1e-12,
            max_evaluations: None,
            max_generations: None,
            fitness_limit: None,
        }
    }
}

impl CmaesSettings {
    /// λ of restart `r` for `n` variables.
    pub fn lambda(&self, n: usize, r: u32) -> usize {
        let base = self
            .population
            .unwrap_or(4 + (3.0 * (n as f64).ln()).floor() as usize);
        (base as f64 * self.population_growth.powi(r as i32)).round() as usize
    }

    /// Checks the settings; the message names the setting.
    pub fn validate(&self) -> Result<(), String> {
        if self.population.is_some_and(|p| p < 4) {
            return Err(format!(
                "population = {} must be at least 4",
                self.population.unwrap_or(0)
            ));
        }
        if !(self.sigma0.is_finite() && self.sigma0 > 0.0) {
            return Err(format!("sigma0 = {} must be > 0", self.sigma0));
        }
        if !(self.population_growth.is_finite() && self.population_growth >= 1.0) {
            return Err(format!(
                "population_growth = {} must be >= 1",
                self.population_growth
            ));
        }
        for (k, v) in [("tol_fun", self.tol_fun), ("tol_x", self.tol_x)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{k} = {v} must be >= 0"));
            }
        }
        Ok(())
    }
}

/// CMA-ES's state after a generation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cmaes {
    /// The settings.
    pub settings: CmaesSettings,
    /// The bounds.
    pub bounds: Bounds,
    /// The master seed.
    pub seed: u64,
    /// The stage this run is (part of its random streams).
    pub stage: u32,
    /// The first run's mean (a point in variable space); `None`: drawn uniformly.
    pub initial_mean: Option<Vec<f64>>,
    /// Restarts begun so far.
    pub restart: u32,
    /// Whether the current restart has its distribution.
    pub started: bool,
    /// Generations over all restarts (numbers the random streams).
    pub generation: u64,
    /// Generations of the current restart.
    pub restart_generation: u64,
    /// The mean (scaled coordinates).
    pub mean: Vec<f64>,
    /// The step σ.
    pub sigma: f64,
    /// The covariance `C`, row-major `n × n`.
    pub cov: Vec<f64>,
    /// The evolution path `p_c`.
    pub pc: Vec<f64>,
    /// The conjugate evolution path `p_σ`.
    pub ps: Vec<f64>,
    /// The best fitness of each generation of the current restart.
    pub history: Vec<f64>,
    /// Fitness evaluations spent.
    pub evaluations: u64,
    /// The best point found (feasible) and its fitness.
    pub best: Option<(Vec<f64>, f64)>,
    /// Why it stopped, once it has.
    pub stop: Option<StopReason>,
}

impl Cmaes {
    /// A CMA-ES run that has not sampled yet.
    pub fn new(settings: CmaesSettings, bounds: Bounds, seed: u64, stage: u32) -> Self {
        Self {
            settings,
            bounds,
            seed,
            stage,
            initial_mean: None,
            restart: 0,
            started: false,
            generation: 0,
            restart_generation: 0,
            mean: Vec::new(),
            sigma: 0.0,
            cov: Vec::new(),
            pc: Vec::new(),
            ps: Vec::new(),
            history: Vec::new(),
            evaluations: 0,
            best: None,
            stop: None,
        }
    }

    /// The number of variables.
    pub fn dim(&self) -> usize {
        self.bounds.dim()
    }

    /// λ of the current restart.
    pub fn lambda(&self) -> usize {
        self.settings.lambda(self.dim(), self.restart)
    }

    /// Scaled coordinate → variable, mirrored into the bounds.
    fn to_x(&self, y: &[f64]) -> Vec<f64> {
        y.iter()
            .enumerate()
            .map(|(i, &v)| {
                let (lo, _) = self.bounds.sample_range(i);
                let s = self.bounds.scale(i);
                let x = lo + s * v;
                mirror(x, self.bounds.lower[i], self.bounds.upper[i])
            })
            .collect()
    }

    /// Variable → scaled coordinate.
    fn to_y(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .enumerate()
            .map(|(i, &v)| {
                let (lo, _) = self.bounds.sample_range(i);
                (v - lo) / self.bounds.scale(i)
            })
            .collect()
    }

    /// Runs one generation.
    ///
    /// # Panics
    /// If called after the run stopped, or if the objective's dimension is not the bounds'.
    pub fn step(&mut self, objective: &dyn Objective) -> GenerationStats {
        assert!(self.stop.is_none(), "CMA-ES has stopped");
        assert_eq!(
            objective.dim(),
            self.dim(),
            "objective and bounds dimensions"
        );
        let n = self.dim();
        let mut rng = stream_rng(self.seed, generation_stream(self.stage, self.generation));
        if !self.started {
            self.mean = match (&self.initial_mean, self.restart) {
                (Some(m), 0) => self.to_y(m),
                _ => (0..n).map(|_| rng.random::<f64>()).collect(),
            };
            self.sigma = self.settings.sigma0;
            self.cov = DMatrix::<f64>::identity(n, n).as_slice().to_vec();
            self.pc = vec![0.0; n];
            self.ps = vec![0.0; n];
            self.history.clear();
            self.restart_generation = 0;
            self.started = true;
        }
        let lambda = self.lambda();
        let mu = lambda / 2;
        let w: Vec<f64> = {
            let raw: Vec<f64> = (0..mu)
                .map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - ((i + 1) as f64).ln())
                .collect();
            let s: f64 = raw.iter().sum();
            raw.iter().map(|v| v / s).collect()
        };
        let mu_eff = 1.0 / w.iter().map(|v| v * v).sum::<f64>();
        let nf = n as f64;
        let cs = (mu_eff + 2.0) / (nf + mu_eff + 5.0);
        let ds = 1.0 + 2.0 * (((mu_eff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + cs;
        let cc = (4.0 + mu_eff / nf) / (nf + 4.0 + 2.0 * mu_eff / nf);
        let c1 = 2.0 / ((nf + 1.3).powi(2) + mu_eff);
        let cmu =
            (1.0 - c1).min(2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((nf + 2.0).powi(2) + mu_eff));
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        // C = B D² Bᵀ.
        let c = DMatrix::from_row_slice(n, n, &self.cov);
        let eig = SymmetricEigen::new(c.clone());
        let d: DVector<f64> = eig.eigenvalues.map(|e| e.max(0.0).sqrt());
        let b = eig.eigenvectors;
        let m = DVector::from_vec(self.mean.clone());
        // Sample λ points.
        let mut ys: Vec<DVector<f64>> = Vec::with_capacity(lambda);
        let mut xs: Vec<Vec<f64>> = Vec::with_capacity(lambda);
        for _ in 0..lambda {
            let z = DVector::from_iterator(n, (0..n).map(|_| rng.sample::<f64, _>(StandardNormal)));
            let y = &b * d.component_mul(&z);
            let point = &m + &y * self.sigma;
            xs.push(self.to_x(point.as_slice()));
            ys.push(y);
        }
        let f = objective.evaluate(&xs);
        self.evaluations += lambda as u64;
        let order = ranking(&f);
        let best_now = f[order[0]];
        if self.best.as_ref().is_none_or(|(_, bf)| best_now < *bf) {
            self.best = Some((xs[order[0]].clone(), best_now));
        }
        // Recombination, paths, covariance, step.
        let mut yw = DVector::zeros(n);
        for (wi, &k) in w.iter().zip(&order) {
            yw += &ys[k] * *wi;
        }
        let m_new = &m + &yw * self.sigma;
        let inv_sqrt_c = &b
            * DMatrix::from_diagonal(&d.map(|v| if v > 0.0 { 1.0 / v } else { 0.0 }))
            * b.transpose();
        let ps = DVector::from_vec(self.ps.clone()) * (1.0 - cs)
            + (&inv_sqrt_c * &yw) * (cs * (2.0 - cs) * mu_eff).sqrt();
        let g1 = (self.restart_generation + 1) as f64;
        let hsig =
            ps.norm() / (1.0 - (1.0 - cs).powf(2.0 * g1)).sqrt() < (1.4 + 2.0 / (nf + 1.0)) * chi_n;
        let hs = if hsig { 1.0 } else { 0.0 };
        let pc = DVector::from_vec(self.pc.clone()) * (1.0 - cc)
            + &yw * (hs * (cc * (2.0 - cc) * mu_eff).sqrt());
        let mut c_new =
            &c * (1.0 - c1 - cmu + (1.0 - hs) * c1 * cc * (2.0 - cc)) + (&pc * pc.transpose()) * c1;
        for (wi, &k) in w.iter().zip(&order) {
            c_new += (&ys[k] * ys[k].transpose()) * (cmu * wi);
        }
        let c_new = (&c_new + c_new.transpose()) * 0.5;
        self.sigma *= ((cs / ds) * (ps.norm() / chi_n - 1.0)).exp();
        self.mean = m_new.as_slice().to_vec();
        self.cov = c_new.transpose().as_slice().to_vec();
        self.pc = pc.as_slice().to_vec();
        self.ps = ps.as_slice().to_vec();
        self.history.push(best_now);
        self.generation += 1;
        self.restart_generation += 1;
        let (mean, median) = mean_median(&f);
        let stats = GenerationStats {
            stage: self.stage,
            generation: self.generation,
            evaluations: self.evaluations,
            best: best_now,
            mean,
            median,
            best_so_far: self.best.as_ref().map_or(best_now, |b| b.1),
            step: self.sigma,
            restart: self.restart,
        };
        self.check_restart(&f, &c_new);
        self.check_stop();
        stats
    }

    fn check_restart(&mut self, f: &[f64], c: &DMatrix<f64>) {
        let n = self.dim();
        let s = &self.settings;
        let window = 10 + (30.0 * n as f64 / self.lambda() as f64).ceil() as usize;
        let best = self.best.as_ref().map_or(0.0, |b| b.1);
        let flat = self.history.len() >= window && {
            let recent = self.history[self.history.len() - window..]
                .iter()
                .chain(f)
                .copied();
            let (lo, hi) = recent.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
            hi - lo <= s.tol_fun * best.abs().max(f64::MIN_POSITIVE)
        };
        let spread = self
            .pc
            .iter()
            .map(|v| v.abs())
            .chain((0..n).map(|i| c[(i, i)].max(0.0).sqrt()))
            .fold(0.0f64, f64::max);
        let collapsed = self.sigma * spread < s.tol_x;
        let eig = SymmetricEigen::new(c.clone()).eigenvalues;
        let (lo, hi) = eig
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(*v), b.max(*v)));
        let ill = lo.is_nan() || lo <= 0.0 || hi / lo > 1e14 || !self.sigma.is_finite();
        if flat || collapsed || ill {
            self.restart += 1;
            self.started = false;
        }
    }

    fn check_stop(&mut self) {
        let s = &self.settings;
        let best = self.best.as_ref().map_or(f64::INFINITY, |b| b.1);
        if s.fitness_limit.is_some_and(|l| best <= l) {
            self.stop = Some(StopReason::FitnessLimit);
        } else if self.restart > s.max_restarts {
            self.stop = Some(StopReason::Restarts);
        } else if s.max_generations.is_some_and(|g| self.generation >= g) {
            self.stop = Some(StopReason::MaxGenerations);
        } else if s
            .max_evaluations
            .is_some_and(|m| self.evaluations + self.lambda() as u64 > m)
        {
            self.stop = Some(StopReason::MaxEvaluations);
        }
    }
}

/// `x` mirrored into `[lo, hi]` (reflection at each given bound).
fn mirror(x: f64, lo: Option<f64>, hi: Option<f64>) -> f64 {
    match (lo, hi) {
        (Some(l), Some(u)) if u > l => {
            let w = u - l;
            let t = (x - l).rem_euclid(2.0 * w);
            l + if t > w { 2.0 * w - t } else { t }
        }
        (Some(l), Some(_)) => l,
        (Some(l), None) if x < l => 2.0 * l - x,
        (None, Some(u)) if x > u => 2.0 * u - x,
        _ => x,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mirror_folds_into_the_bounds() {
        assert_eq!(mirror(1.2, Some(0.0), Some(1.0)), 0.8);
        assert!((mirror(-0.3, Some(0.0), Some(1.0)) - 0.3).abs() < 1e-15);
        assert!((mirror(2.3, Some(0.0), Some(1.0)) - 0.3).abs() < 1e-12);
        assert_eq!(mirror(-2.0, Some(1.0), None), 4.0);
        assert_eq!(mirror(5.0, None, None), 5.0);
    }

    #[test]
    fn default_population_for_19_and_31_variables() {
        let s = CmaesSettings::default();
        assert_eq!(s.lambda(19, 0), 12);
        assert_eq!(s.lambda(31, 0), 14);
        assert_eq!(s.lambda(19, 2), 48);
    }
}
