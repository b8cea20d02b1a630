//! The calls the service offers, described once for both transports.
//!
//! A [`Call`] is a request DTO that can be decoded from JSON or protobuf,
//! run on the planner and encoded back in either form. HTTP, NDJSON and gRPC
//! handlers are generic over it, so a new call (`optimise`, docs/api.md) is one
//! protobuf message pair, one `impl Call` and one handler per transport.

use super::proto::pb;
use super::{EvaluateRequest, OptimiseRequest, PlanRequest};
use crate::model::error::{Error, Result};
use crate::plan::evaluate::Report;
use crate::plan::optimise::Optimised;
use crate::plan::search::{Plan, Stop};
use serde::{de::DeserializeOwned, Serialize};

pub trait Call: DeserializeOwned + Send + 'static {
    /// The call's name in docs/api.md, `/v1/batch?op=` and the metrics.
    const OP: &'static str;
    type Proto: prost::Message + Default + Send + 'static;
    type Output: Serialize + Send + 'static;
    type ProtoOutput: prost::Message + Default + Send + 'static + for<'a> From<&'a Self::Output>;

    /// The DTO of a protobuf request: the same fields, validated alike.
    fn from_proto(msg: Self::Proto) -> Result<Self>;
    /// Runs the planner (CPU-bound: call it on a blocking thread).
    fn run(&self) -> Result<Self::Output>;
    /// [`Call::run`] for calls long enough to be worth stopping: `stop`
    /// says nobody waits for the answer any more.
    fn run_until(&self, stop: Stop) -> Result<Self::Output> {
        let _ = stop;
        self.run()
    }
    /// How many hip trajectories the call evaluated, for `/metrics`.
    fn evaluations(result: &Result<Self::Output>) -> u64;
}

impl Call for EvaluateRequest {
    const OP: &'static str = "evaluate";
    type Proto = pb::EvaluateRequest;
    type Output = Report;
    type ProtoOutput = pb::EvaluateResponse;

    fn from_proto(msg: pb::EvaluateRequest) -> Result<Self> {
        msg.try_into()
    }

    fn run(&self) -> Result<Report> {
        EvaluateRequest::run(self)
    }

    fn evaluations(result: &Result<Report>) -> u64 {
        match result {
            Ok(_) | Err(Error::Unreachable { .. } | Error::Airborne { .. }) => 1,
            Err(
                Error::InvalidJson { .. }
                | Error::InvalidField { .. }
                | Error::NoFeasiblePoint { .. }
                | Error::Cancelled { .. },
            ) => 0,
        }
    }
}

impl Call for PlanRequest {
    const OP: &'static str = "plan";
    type Proto = pb::PlanRequest;
    type Output = Plan;
    type ProtoOutput = pb::PlanResponse;

    fn from_proto(msg: pb::PlanRequest) -> Result<Self> {
        msg.try_into()
    }

    fn run(&self) -> Result<Plan> {
        PlanRequest::run(self)
    }

    fn run_until(&self, stop: Stop) -> Result<Plan> {
        PlanRequest::run_until(self, stop)
    }

    /// Every grid point, plus the best point's full report.
    fn evaluations(result: &Result<Plan>) -> u64 {
        match result {
            Ok(plan) => plan.search.evaluated as u64 + 1,
            Err(Error::NoFeasiblePoint { evaluated, .. } | Error::Cancelled { evaluated }) => {
                *evaluated as u64
            }
            Err(
                Error::InvalidJson { .. }
                | Error::InvalidField { .. }
                | Error::Unreachable { .. }
                | Error::Airborne { .. },
            ) => 0,
        }
    }
}

impl Call for OptimiseRequest {
    const OP: &'static str = "optimise";
    type Proto = pb::OptimiseRequest;
    type Output = Optimised;
    type ProtoOutput = pb::OptimiseResponse;

    fn from_proto(msg: pb::OptimiseRequest) -> Result<Self> {
        msg.try_into()
    }

    fn run(&self) -> Result<Optimised> {
        OptimiseRequest::run(self)
    }

    fn run_until(&self, stop: Stop) -> Result<Optimised> {
        OptimiseRequest::run_until(self, stop)
    }

    /// Every iterate tried and the report of the result (the start grid's
    /// points are not counted).
    fn evaluations(result: &Result<Optimised>) -> u64 {
        match result {
            Ok(o) => o.iterations.len() as u64 + 2,
            Err(
                Error::InvalidJson { .. }
                | Error::InvalidField { .. }
                | Error::Unreachable { .. }
                | Error::Airborne { .. }
                | Error::NoFeasiblePoint { .. }
                | Error::Cancelled { .. },
            ) => 0,
        }
    }
}
