//! Work nobody waits for stops: a plan whose client hangs up (HTTP) or
//! drops its call (gRPC) gives up before its next grid point, frees its
//! slot and is counted in `gaitplan_planner_cancelled_total`. The plan is
//! held after exactly 100 grid points (`hold=102`: its start, then one
//! check per point), so the client always
//! leaves first and the count of points done is exact.

use crate::common::*;
use gaitplan::api::proto::pb;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_abandoned_plan_stops_and_frees_its_slot_on_both_transports() {
    let mut config = gaitplan::service::server::Config::ephemeral();
    config.concurrency = std::num::NonZeroUsize::new(1);
    let s = start(config).await;
    let c = http_client();
    let cancelled = r#"gaitplan_planner_cancelled_total{op="plan"}"#;
    let evaluations = r#"gaitplan_planner_evaluations_total{op="plan"}"#;
    let full = library_plan(PLAN)["search"]["evaluated"].as_f64().unwrap();
    assert!(full > 200.0, "{full} grid points");

    // HTTP: the client hangs up while the plan is held, and its
    // connection closes.
    let gone = s.spawn_post("/v1/plan", &hold(102), PLAN);
    s.wait_held(&c, 1).await;
    gone.abort();
    assert!(gone.await.unwrap_err().is_cancelled());
    s.wait_metric(&c, cancelled, 1.0).await;
    assert_eq!(s.metric(&c, evaluations).await, 100.0);
    s.wait_admitted(&c).await;

    // gRPC: the caller drops its call.
    let mut planner = s.planner().await;
    let mut request =
        tonic::Request::new(to_typed::<pb::PlanRequest>(PLAN, "gaitplan.v1.PlanRequest"));
    request
        .metadata_mut()
        .insert(FAULT, hold(102).parse().unwrap());
    let call = tokio::spawn(async move { planner.plan(request).await });
    s.wait_held(&c, 1).await;
    call.abort();
    assert!(call.await.unwrap_err().is_cancelled());
    s.wait_metric(&c, cancelled, 2.0).await;
    assert_eq!(s.metric(&c, evaluations).await, 200.0);
    s.wait_admitted(&c).await;
    s.stop().await.unwrap();
}
