//! One gRPC `Evaluate` and one health check against a running
//! `gaitplan serve`, compared with the library's own answer; exits non-zero
//! on any difference. deploy/container-check.sh runs it against the
//! container image.
//!
//! ```sh
//! cargo run --release --example grpc_probe -- http://127.0.0.1:50051
//! ```

use gaitplan::api::proto::pb;
use gaitplan::api::{EvaluateRequest, HipInput};
use gaitplan::plan::Job;
use std::process::ExitCode;
use std::time::Duration;
use tonic::transport::Endpoint;
use tonic_health::pb::{
    health_check_response::ServingStatus, health_client::HealthClient, HealthCheckRequest,
};

const X_SD: f64 = 0.12;
const X_ED: f64 = 0.33;

async fn probe(target: String) -> Result<String, String> {
    let channel = Endpoint::from_shared(target.clone())
        .map_err(|e| format!("{target}: {e}"))?
        .connect_timeout(Duration::from_secs(5))
        .timeout(Duration::from_secs(30))
        .connect()
        .await
        .map_err(|e| format!("cannot connect to {target}: {e}"))?;

    let health = HealthClient::new(channel.clone())
        .check(HealthCheckRequest {
            service: "gaitplan.v1.Planner".into(),
        })
        .await
        .map_err(|s| format!("grpc.health.v1.Health/Check: {s}"))?
        .into_inner();
    if health.status != ServingStatus::Serving as i32 {
        return Err(format!("health status {} is not SERVING", health.status));
    }

    let response = pb::planner_client::PlannerClient::new(channel)
        .evaluate(pb::EvaluateRequest {
            hip: Some(pb::HipInput {
                x_sd: Some(X_SD),
                x_ed: Some(X_ED),
                ..Default::default()
            }),
            ..Default::default()
        })
        .await
        .map_err(|s| format!("gaitplan.v1.Planner/Evaluate: {s}"))?
        .into_inner();
    let got = response
        .margin
        .and_then(|m| m.min)
        .ok_or("the response has no margin.min")?;

    let expected = EvaluateRequest {
        hip: Some(HipInput {
            x_sd: Some(X_SD),
            x_ed: Some(X_ED),
            ..Default::default()
        }),
        ..Default::default()
    }
    .job()
    .and_then(|job| job.run())
    .map_err(|e| format!("the library refuses the request: {e}"))?
    .margin
    .min;
    if got.to_bits() != expected.to_bits() {
        return Err(format!(
            "margin.min {got} over gRPC, {expected} from the library"
        ));
    }
    Ok(format!(
        "health SERVING; Evaluate margin.min = {got} (as the library)"
    ))
}

fn main() -> ExitCode {
    let target = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "http://127.0.0.1:50051".into());
    let runtime = tokio::runtime::Runtime::new().expect("a tokio runtime");
    match runtime.block_on(probe(target)) {
        Ok(msg) => {
            println!("grpc_probe: {msg}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("grpc_probe: {e}");
            ExitCode::FAILURE
        }
    }
}
