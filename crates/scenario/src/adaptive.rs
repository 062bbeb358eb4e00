//! `[controller.estimator]` and `[controller.supervisor]`: the estimated-map policy and the
//! oscillation supervisor (MODEL §12a), with their defaults and resolved documents.

use crate::doc::{EstimatorDoc, SupervisorDoc};
use impadm::ParamError;
use impadm::estimate::{Axis, EstimatorParams, StiffnessEstimator};
use impadm::policy::{
    DutyMap, EstimatedMapParams, EstimatedMapPolicy, Policy, Supervised, Supervisor,
    SupervisorParams,
};
use impadm::sensor::SensorParams;

/// What the estimator and the supervisor take from the rest of the run.
pub(crate) struct Context {
    /// Position and force along the controlled direction in the policy's features.
    pub axis: Axis,
    /// The sensor (delay and noise).
    pub sensor: SensorParams,
    /// `T` (s).
    pub sample_period: f64,
}

fn within(e: ParamError, table: &str) -> ParamError {
    e.within(table)
}

/// The estimated-map policy over `map`, and the document with every value used.
pub(crate) fn estimated(
    doc: &EstimatorDoc,
    map: DutyMap,
    ctx: &Context,
) -> Result<(Policy, EstimatorDoc), ParamError> {
    let e = EstimatorParams::NOMINAL;
    let g = EstimatedMapParams::DEFAULT;
    let params = EstimatorParams {
        forgetting: doc.forgetting.unwrap_or(e.forgetting),
        prior_stiffness: doc.prior_stiffness.unwrap_or(e.prior_stiffness),
        prior_stiffness_std: doc.prior_stiffness_std.unwrap_or(e.prior_stiffness_std),
        prior_offset_std: doc.prior_offset_std.unwrap_or(e.prior_offset_std),
        noise: ctx.sensor.noise,
        delay_samples: ctx.sensor.delay / ctx.sample_period,
        contact_threshold: doc.contact_threshold.unwrap_or(e.contact_threshold),
        ..e
    };
    let gate = EstimatedMapParams {
        default_duty: doc.default_duty.unwrap_or(g.default_duty),
        confidence: doc.confidence.unwrap_or(g.confidence),
        hysteresis: doc.hysteresis.unwrap_or(g.hysteresis),
        max_change: doc.max_change.unwrap_or(g.max_change),
    };
    let estimator = StiffnessEstimator::new(params).map_err(|err| {
        if err.field == "delay_samples" {
            ParamError::new(
                "sensor.delay",
                ctx.sensor.delay,
                format!(
                    "{}: {}",
                    err.requirement, "with controller.policy = \"estimated\""
                ),
            )
        } else {
            within(err, "controller.estimator")
        }
    })?;
    let policy = EstimatedMapPolicy::new(map, estimator, ctx.axis, gate)
        .map_err(|err| within(err, "controller.estimator"))?;
    let resolved = EstimatorDoc {
        forgetting: Some(params.forgetting),
        prior_stiffness: Some(params.prior_stiffness),
        prior_stiffness_std: Some(params.prior_stiffness_std),
        prior_offset_std: Some(params.prior_offset_std),
        default_duty: Some(gate.default_duty),
        confidence: Some(gate.confidence),
        hysteresis: Some(gate.hysteresis),
        max_change: Some(gate.max_change),
        // Written only when given, so the resolved files of bilateral scenarios keep their keys.
        contact_threshold: doc.contact_threshold,
    };
    Ok((Policy::Estimated(policy), resolved))
}

/// `inner` under the supervisor, and the document with every value used.
pub(crate) fn supervised(
    doc: &SupervisorDoc,
    inner: Policy,
    ctx: &Context,
) -> Result<(Policy, SupervisorDoc), ParamError> {
    let d = SupervisorParams::DEFAULT;
    let params = SupervisorParams {
        noise: ctx.sensor.noise,
        threshold: doc.threshold.unwrap_or(d.threshold),
        floor: doc.floor.unwrap_or(d.floor),
        trip_periods: doc.trip_periods.unwrap_or(d.trip_periods),
        severe: doc.severe.unwrap_or(d.severe),
        sustain: doc.sustain.unwrap_or(d.sustain),
        sustain_periods: doc.sustain_periods.unwrap_or(d.sustain_periods),
        step_down: doc.step_down.unwrap_or(d.step_down),
        release_periods: doc.release_periods.unwrap_or(d.release_periods),
        step_up: doc.step_up.unwrap_or(d.step_up),
    };
    let supervisor =
        Supervisor::new(params, ctx.axis).map_err(|e| within(e, "controller.supervisor"))?;
    let resolved = SupervisorDoc {
        threshold: Some(params.threshold),
        floor: Some(params.floor),
        trip_periods: Some(params.trip_periods),
        severe: Some(params.severe),
        sustain: Some(params.sustain),
        sustain_periods: Some(params.sustain_periods),
        step_down: Some(params.step_down),
        release_periods: Some(params.release_periods),
        step_up: Some(params.step_up),
    };
    Ok((
        Policy::Supervised(Box::new(Supervised { inner, supervisor })),
        resolved,
    ))
}
