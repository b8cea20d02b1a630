//! Work nobody waits for stops: a plan whose client hangs up (HTTP) or
//! drops its call (gRPC) gives up before its next grid point, frees its
//! slot and is counted in `gaitplan_planner_cancelled_total`.

use crate::common::*;
use gaitplan::api::proto::pb;
use std::time::Duration;

/// Grid points of [`slow_plan`] (Fig. 7's box at its resolution).
fn slow_plan_points() -> f64 {
    let plan = gaitplan::api::decode_json::<gaitplan::api::PlanRequest>(slow_plan().as_bytes());
    let (_, grid) = plan.unwrap().resolve().unwrap();
    let (a, b) = grid.axes().unwrap();
    (a.len() * b.len()) as f64
}

/// Waits (at most 10 s) until an evaluate is admitted: the slot is free.
async fn admitted(s: &Running, c: &reqwest::Client) {
    for _ in 0..200 {
        let r = s.post_evaluate(c).await;
        match r.status().as_u16() {
            200 => return,
            429 => tokio::time::sleep(Duration::from_millis(50)).await,
            other => panic!("evaluate answered {other}"),
        }
    }
    panic!("the slot never freed");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_abandoned_plan_stops_and_frees_its_slot_on_both_transports() {
    let mut config = gaitplan::service::server::Config::ephemeral();
    config.concurrency = std::num::NonZeroUsize::new(1);
    let s = start(config).await;
    let c = http_client();
    let cancelled = r#"gaitplan_planner_cancelled_total{op="plan"}"#;
    let evaluations = r#"gaitplan_planner_evaluations_total{op="plan"}"#;
    let full = slow_plan_points();

    // HTTP: the client gives up after 300 ms and closes its connection.
    let quick = reqwest::Client::builder()
        .timeout(Duration::from_millis(300))
        .build()
        .unwrap();
    let gone = quick.post(s.url("/v1/plan")).body(slow_plan()).send().await;
    assert!(gone.is_err(), "the client gave up first");
    drop(quick);
    s.wait_metric(&c, cancelled, 1.0).await;
    let done = s.metric(&c, evaluations).await;
    assert!(
        done > 0.0 && done < full,
        "{done} of {full} points evaluated"
    );
    admitted(&s, &c).await;

    // gRPC: the caller drops its call.
    let mut planner = s.planner().await;
    let request: pb::PlanRequest = to_typed(&slow_plan(), "gaitplan.v1.PlanRequest");
    let call = tokio::time::timeout(Duration::from_millis(300), planner.plan(request)).await;
    assert!(call.is_err(), "the caller gave up first");
    s.wait_metric(&c, cancelled, 2.0).await;
    assert!(s.metric(&c, evaluations).await < done + full);
    admitted(&s, &c).await;
    s.stop().await.unwrap();
}
