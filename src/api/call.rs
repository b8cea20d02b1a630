//! The calls the service offers, described once for both transports.
//!
//! A [`Call`] is a request DTO that can be decoded from JSON or protobuf
//! into a planner job, whose answer encodes back in either form. HTTP, NDJSON and gRPC
//! handlers are generic over it, so a new call (`optimise`, docs/api.md) is one
//! protobuf message pair, one `impl Call` and one handler per transport.

use super::proto::pb;
use super::{EvaluateRequest, OptimiseRequest, PlanRequest};
use crate::model::error::Result;
use crate::plan::evaluate::Report;
use crate::plan::optimise::Optimised;
use crate::plan::{EvaluateJob, Job, OptimiseJob, PlanAnswer, PlanCallJob};
use serde::{de::DeserializeOwned, Serialize};

pub trait Call: DeserializeOwned + Send + 'static {
    /// The call's name in docs/api.md, `/v1/batch?op=` and the metrics.
    const OP: &'static str;
    type Proto: prost::Message + Default + Send + 'static;
    type Output: Serialize + Send + 'static;
    type ProtoOutput: prost::Message + Default + Send + 'static + for<'a> From<&'a Self::Output>;
    /// The planner job the request decodes into.
    type Job: Job<Output = Self::Output>;

    /// The DTO of a protobuf request: the same fields, validated alike.
    fn from_proto(msg: Self::Proto) -> Result<Self>;
    /// The validated planner job (run it on a blocking thread: CPU-bound).
    fn job(&self) -> Result<Self::Job>;
    /// The job, when building it is cheap enough for an async worker and
    /// the job may be quick ([`Job::run_quick`]); `None` otherwise, and
    /// for a request that fails validation (the blocking path reports it).
    fn quick_job(&self) -> Option<Self::Job> {
        None
    }
}

impl Call for EvaluateRequest {
    const OP: &'static str = "evaluate";
    type Proto = pb::EvaluateRequest;
    type Output = Report;
    type ProtoOutput = pb::EvaluateResponse;
    type Job = EvaluateJob;

    fn from_proto(msg: pb::EvaluateRequest) -> Result<Self> {
        msg.try_into()
    }

    fn job(&self) -> Result<EvaluateJob> {
        EvaluateRequest::job(self)
    }

    /// A URDF robot is parsed on the blocking pool: it may be long.
    fn quick_job(&self) -> Option<EvaluateJob> {
        let urdf = self.robot.as_ref().is_some_and(|r| r.urdf.is_some());
        let simple = self.steps.is_none() && self.lateral.is_none() && !self.series();
        (simple && !urdf).then(|| self.job().ok()).flatten()
    }
}

impl Call for PlanRequest {
    const OP: &'static str = "plan";
    type Proto = pb::PlanRequest;
    type Output = PlanAnswer;
    type ProtoOutput = pb::PlanResponse;
    type Job = PlanCallJob;

    fn from_proto(msg: pb::PlanRequest) -> Result<Self> {
        msg.try_into()
    }

    fn job(&self) -> Result<PlanCallJob> {
        PlanRequest::call_job(self)
    }
}

impl Call for OptimiseRequest {
    const OP: &'static str = "optimise";
    type Proto = pb::OptimiseRequest;
    type Output = Optimised;
    type ProtoOutput = pb::OptimiseResponse;
    type Job = OptimiseJob;

    fn from_proto(msg: pb::OptimiseRequest) -> Result<Self> {
        msg.try_into()
    }

    fn job(&self) -> Result<OptimiseJob> {
        OptimiseRequest::call_job(self)
    }
}
