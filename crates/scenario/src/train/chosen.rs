//! The network a finished training returns (`impadm train` and `impadm.train` in Python): the
//! best point found or, with a `[validation]` set, the finalist of least validation `F`.

use super::TrainConfig;
use impadm::train::BatchFitness;
use impadm::train::optim::Trainer;

/// What the validation set chose.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidationChoice {
    /// Networks scored.
    pub finalists: usize,
    /// The rank (by training `F`) of the chosen one.
    pub chosen_rank: usize,
    /// Its training `F`.
    pub chosen_training_fitness: f64,
    /// Its validation `F`.
    pub chosen_validation_fitness: f64,
    /// The validation `F` of the best training candidate.
    pub best_training_candidate_validation_fitness: f64,
}

/// The returned parameters, and the validation choice if there was one.
#[derive(Debug, Clone, PartialEq)]
pub struct Chosen {
    /// The network's parameters.
    pub parameters: Vec<f64>,
    /// The validation's choice.
    pub validation: Option<ValidationChoice>,
}

/// The network a finished `trainer` returns under `config`.
pub fn choose(config: &TrainConfig, trainer: &Trainer) -> Result<Chosen, String> {
    let (best, _) = trainer
        .best()
        .ok_or_else(|| "the training has no best point".to_string())?;
    let Some(v) = &config.validation else {
        return Ok(Chosen {
            parameters: best,
            validation: None,
        });
    };
    let finalists = trainer.finalists(v.finalists);
    let vfit = BatchFitness::new(v.set.clone()).map_err(|e| format!("validation set: {e}"))?;
    let points: Vec<Vec<f64>> = finalists.iter().map(|f| f.0.clone()).collect();
    let scores = vfit.fitness(&points);
    let chosen = (0..scores.len())
        .min_by(|a, b| scores[*a].total_cmp(&scores[*b]).then(a.cmp(b)))
        .ok_or_else(|| "no finalist to validate".to_string())?;
    Ok(Chosen {
        parameters: points[chosen].clone(),
        validation: Some(ValidationChoice {
            finalists: points.len(),
            chosen_rank: chosen,
            chosen_training_fitness: finalists[chosen].1,
            chosen_validation_fitness: scores[chosen],
            best_training_candidate_validation_fitness: scores[0],
        }),
    })
}
