//! OpenAPI schemas of the responses. The response types themselves live in
//! the planner core (`report.rs`, `search.rs`), which carries no OpenAPI
//! dependency, so these types describe their JSON for `/openapi.json` only;
//! `tests/service_openapi.rs` checks every key of real responses against
//! them, so a field added to a report without a line here fails the tests.

use utoipa::ToSchema;

/// Where `margin.min` is attained (MODEL.md §7).
#[derive(ToSchema)]
#[schema(rename_all = "snake_case")]
pub enum InstantKind {
    Sample,
    ContactSwitch,
    PhaseBoundaryLeft,
    PhaseBoundaryRight,
}

#[derive(ToSchema)]
pub struct Warning {
    /// e.g. `swing_collision`
    pub code: String,
    pub message: String,
    /// s, step-local; null when the warning is not about one instant
    #[schema(required = true)]
    pub time: Option<f64>,
}

/// Jumps of the swing foot's (ẍ_a, z̈_a, θ̈_a) at the stride's start and end.
#[derive(ToSchema)]
pub struct AccelerationJumps {
    /// m/s², m/s², rad/s²
    pub start: [f64; 3],
    pub end: [f64; 3],
}

/// The stability report of one steady period; times step-local [s], x
/// relative to the rear ankle [m].
#[derive(ToSchema)]
pub struct MarginReport {
    /// Stability margin [m]: the smallest distance of the ZMP inside the support region
    pub min: f64,
    pub min_time: f64,
    pub min_kind: InstantKind,
    pub mean: f64,
    pub pivot_error: f64,
    #[schema(required = true)]
    pub swing_clearance: Option<f64>,
    /// contact-switch instants [s]
    pub events: Vec<f64>,
    pub warnings: Vec<Warning>,
    /// `T_h` used [s]
    pub heel_off_delay: f64,
    pub acceleration_jumps: AccelerationJumps,
}

#[derive(ToSchema)]
pub struct FootSeries {
    pub x: Vec<f64>,
    pub z: Vec<f64>,
    pub angle: Vec<f64>,
}

#[derive(ToSchema)]
pub struct JointSeries {
    pub left_hip: Vec<f64>,
    pub left_knee: Vec<f64>,
    pub left_ankle: Vec<f64>,
    pub right_hip: Vec<f64>,
    pub right_knee: Vec<f64>,
    pub right_ankle: Vec<f64>,
}

/// Time series over the N + 1 samples, every array aligned with `t`.
#[derive(ToSchema)]
pub struct Series {
    pub t: Vec<f64>,
    pub zmp_x: Vec<f64>,
    pub region_min: Vec<f64>,
    pub region_max: Vec<f64>,
    pub margin: Vec<f64>,
    pub hip_x: Vec<f64>,
    pub left: FootSeries,
    pub right: FootSeries,
    /// rad
    pub joints: JointSeries,
    /// rad/s
    pub joint_velocities: JointSeries,
    /// rad/s²
    pub joint_accelerations: JointSeries,
}

/// `POST /v1/evaluate`'s answer.
#[derive(ToSchema)]
pub struct EvaluateResponse {
    pub margin: MarginReport,
    /// present only when asked for (`output.series`)
    #[schema(nullable = false)]
    pub series: Option<Series>,
}

/// The hip knots [m], forward of the rear ankle.
#[derive(ToSchema)]
pub struct Hip {
    pub x_sd: f64,
    pub x_ed: f64,
}

/// `margin[i][j]` for `x_sd[i]`, `x_ed[j]` [m]; null where infeasible.
#[derive(ToSchema)]
pub struct MarginMap {
    pub x_sd: Vec<f64>,
    pub x_ed: Vec<f64>,
    pub margin: Vec<Vec<Option<f64>>>,
}

#[derive(ToSchema)]
pub struct SearchSummary {
    /// every grid point
    pub evaluated: u64,
    /// grid points unreachable or airborne
    pub infeasible: u64,
    pub resolution: f64,
    /// present only when asked for (`search.map`)
    #[schema(nullable = false)]
    pub map: Option<MarginMap>,
}

/// `POST /v1/plan`'s answer.
#[derive(ToSchema)]
pub struct PlanResponse {
    /// the best grid point
    pub hip: Hip,
    pub margin: MarginReport,
    pub search: SearchSummary,
    #[schema(nullable = false)]
    pub series: Option<Series>,
}
