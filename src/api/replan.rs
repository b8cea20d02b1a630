//! Wire types of docs/api.md `replan`: a walk request (the `optimise`
//! fields, with `footsteps` or `steps` and `lateral`) plus `from`, the
//! measured state; the protobuf message nests the walk as `walk`.

use super::call::Call;
use super::proto::pb;
use super::{
    FootstepInput, GaitInput, HipInput, LateralInput, OptimiseRequest, OutputInput, RobotInput,
    SamplingInput, TerrainInput,
};
use crate::model::error::{Error, Result};
use crate::model::footsteps::Footsteps;
use crate::plan::job::ReplanJob;
use crate::plan::replan::{ContinuationHip, Measured, Replanned};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RateInput {
    pub x: Option<f64>,
    pub y: Option<f64>,
    pub yaw: Option<f64>,
}

#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct AccelerationInput {
    pub x: Option<f64>,
    pub y: Option<f64>,
}

/// The hip measured in the walk's world frame (m, rad, m/s, rad/s, m/s²).
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct MeasuredHipInput {
    pub x: Option<f64>,
    pub y: Option<f64>,
    pub z: Option<f64>,
    pub yaw: Option<f64>,
    pub velocity: Option<RateInput>,
    pub acceleration: Option<AccelerationInput>,
}

/// A previous answer's `hip`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct WarmStartInput {
    pub t: Option<Vec<f64>>,
    pub x: Option<Vec<f64>>,
    pub y: Option<Vec<f64>>,
    pub dx: Option<Vec<f64>>,
    pub dy: Option<Vec<f64>>,
    /// The previous answer's `hip.active`; optional.
    pub active: Option<Vec<u64>>,
}

#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FromInput {
    /// s, in the walk
    pub t: Option<f64>,
    pub hip: Option<MeasuredHipInput>,
    /// The footsteps the walk was planned with, when `footsteps` changes
    /// them.
    pub planned_footsteps: Option<Vec<FootstepInput>>,
    pub warm_start: Option<WarmStartInput>,
}

/// `POST /v1/replan`: `optimise`'s fields and `from`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ReplanRequest {
    pub preset: Option<String>,
    pub robot: Option<RobotInput>,
    pub gait: Option<GaitInput>,
    pub sampling: Option<SamplingInput>,
    pub terrain: Option<TerrainInput>,
    pub start: Option<HipInput>,
    pub knots_per_phase: Option<u64>,
    pub smoothness_weight: Option<f64>,
    pub max_iterations: Option<u64>,
    pub tolerance: Option<f64>,
    pub output: Option<OutputInput>,
    pub steps: Option<i64>,
    pub lateral: Option<LateralInput>,
    pub footsteps: Option<Vec<FootstepInput>>,
    pub from: Option<FromInput>,
}

fn need(v: Option<f64>, field: &str) -> Result<f64> {
    match v {
        None => Err(Error::field(field, "is required")),
        Some(x) if !x.is_finite() => Err(Error::field(
            field,
            format!("must be a finite number, got {x}"),
        )),
        Some(x) => Ok(x),
    }
}

impl ReplanRequest {
    /// The walk as `optimise` takes it.
    pub fn walk(&self) -> OptimiseRequest {
        OptimiseRequest {
            preset: self.preset.clone(),
            robot: self.robot.clone(),
            gait: self.gait.clone(),
            sampling: self.sampling.clone(),
            terrain: self.terrain.clone(),
            start: self.start.clone(),
            knots_per_phase: self.knots_per_phase,
            smoothness_weight: self.smoothness_weight,
            max_iterations: self.max_iterations,
            tolerance: self.tolerance,
            output: self.output.clone(),
            steps: self.steps,
            lateral: self.lateral.clone(),
            footsteps: self.footsteps.clone(),
        }
    }

    /// The measured state (fields `from.…`).
    fn measured(from: &FromInput) -> Result<Measured> {
        let t = need(from.t, "from.t")?;
        let hip = from
            .hip
            .as_ref()
            .ok_or_else(|| Error::field("from.hip", "is required"))?;
        let v = hip.velocity.clone().unwrap_or_default();
        let a = hip.acceleration.clone().unwrap_or_default();
        if hip.velocity.is_none() {
            return Err(Error::field("from.hip.velocity", "is required"));
        }
        if hip.acceleration.is_none() {
            return Err(Error::field("from.hip.acceleration", "is required"));
        }
        Ok(Measured {
            t,
            x: [
                need(hip.x, "from.hip.x")?,
                need(v.x, "from.hip.velocity.x")?,
                need(a.x, "from.hip.acceleration.x")?,
            ],
            y: [
                need(hip.y, "from.hip.y")?,
                need(v.y, "from.hip.velocity.y")?,
                need(a.y, "from.hip.acceleration.y")?,
            ],
            z: need(hip.z, "from.hip.z")?,
            yaw: [
                need(hip.yaw, "from.hip.yaw")?,
                need(v.yaw, "from.hip.velocity.yaw")?,
            ],
        })
    }

    /// The validated job.
    pub fn call_job(&self) -> Result<ReplanJob> {
        let from = self
            .from
            .as_ref()
            .ok_or_else(|| Error::field("from", "is required: the measured state"))?;
        let measured = Self::measured(from)?;
        let mut walk_request = self.walk();
        if self.lateral.is_none() {
            return Err(Error::field(
                "lateral",
                "is required: a walk replans in 3-D (\"lateral\": {} for the defaults)",
            ));
        }
        if walk_request.footsteps.is_none() && walk_request.steps.is_none() {
            return Err(Error::field(
                "footsteps",
                "is required (or steps): the walk to replan",
            ));
        }
        let steps = walk_request.steps.take();
        let mut walk = walk_request.call_job()?;
        if let Some(n) = steps {
            // `steps: N` replans as its footstep list (rolling feet).
            let n = usize::try_from(n)
                .ok()
                .filter(|&n| n >= 1)
                .ok_or_else(|| Error::field("steps", format!("must be at least 1, got {n}")))?;
            let (lateral, _) = walk.lateral.as_ref().expect("checked above");
            let specs = Footsteps::of_steps(n, walk.model.gait.step_length, lateral.step_width);
            walk.footsteps = Some(super::optimised_footsteps(Footsteps::new(
                &walk.model,
                &specs,
            )?)?);
        }
        let planned = match &from.planned_footsteps {
            Some(list) => {
                let again = OptimiseRequest {
                    footsteps: Some(list.clone()),
                    steps: None,
                    ..self.walk()
                };
                let job = again.call_job().map_err(|e| match e {
                    Error::InvalidField { field, reason } => Error::field(
                        field.replacen("footsteps", "from.planned_footsteps", 1),
                        reason,
                    ),
                    e => e,
                })?;
                job.footsteps
            }
            None => None,
        };
        let warm = from
            .warm_start
            .as_ref()
            .map(|w| {
                let need = |v: &Option<Vec<f64>>, name: &str| {
                    v.clone().ok_or_else(|| {
                        Error::field(format!("from.warm_start.{name}"), "is required")
                    })
                };
                let hip = ContinuationHip {
                    t: need(&w.t, "t")?,
                    x: need(&w.x, "x")?,
                    y: need(&w.y, "y")?,
                    dx: need(&w.dx, "dx")?,
                    dy: need(&w.dy, "dy")?,
                    active: w.active.clone().unwrap_or_default(),
                };
                hip.check()?;
                Ok::<_, Error>(hip)
            })
            .transpose()?;
        Ok(ReplanJob {
            walk,
            from: measured,
            planned,
            warm,
        })
    }
}

impl Call for ReplanRequest {
    const OP: &'static str = "replan";
    type Proto = pb::ReplanRequest;
    type Output = Replanned;
    type ProtoOutput = pb::ReplanResponse;
    type Job = ReplanJob;

    fn from_proto(msg: pb::ReplanRequest) -> Result<Self> {
        msg.try_into()
    }

    fn job(&self) -> Result<ReplanJob> {
        self.call_job()
    }
}
