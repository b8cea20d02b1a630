//! The properties the fuzz targets check, as plain functions that panic
//! when one is violated.
//!
//! The cargo-fuzz targets in `fuzz/fuzz_targets/` call them, and the root
//! crate's `tests/fuzz_corpus.rs` includes this very file with `#[path]` to
//! replay the committed corpus through them under `cargo test`. So this
//! file names no `crate::` items and uses only what both crates depend on:
//! gaitplan, prost, serde, serde_json and arbitrary.
//!
//! What is checked, for any input:
//! - decoding (JSON or protobuf) and `resolve` answer `Ok` or a typed
//!   [`Error`]: `invalid_json`, or `invalid_field` naming a path that is in
//!   the input (decoding) or is a field of the request (validation); the
//!   path is empty only when the body's root is not a JSON object;
//! - a protobuf request and its JSON rendering resolve alike;
//! - a resolved request that is cheap to run (few samples, a tiny grid, a
//!   short walk) answers a report whose every float is finite, or one of
//!   the planner's typed errors with sensible fields;
//! - the same for models built directly from drawn robot, gait and
//!   sampling parameters (`planner`).

use arbitrary::Unstructured;
use gaitplan::api::call::Call;
use gaitplan::api::{
    decode_json, EvaluateRequest, FootInput, GaitInput, HipInput, LateralInput, LinkInput,
    OptimiseRequest, OutputInput, PlanRequest, RobotInput, SamplingInput, SearchInput,
    TerrainInput,
};
use gaitplan::model::error::Error;
use gaitplan::model::urdf::{JointMap, UrdfInput};
use gaitplan::model::{
    Foot, FootModel, Gait, HipKnots, Link, Model, Robot, Sampling, StrideEnds, MAX_GRAVITY,
    MAX_INERTIA, MAX_LENGTH, MAX_MASS, MAX_SAMPLES, MAX_STEP_PERIOD,
};
use gaitplan::motion::hip::HipTrajectory;
use gaitplan::plan::evaluate::Report;
use gaitplan::plan::search::{Grid, Plan};
use gaitplan::plan::{Job, PlanAnswer};
use serde::Serialize;
use std::collections::BTreeSet;
use std::f64::consts::{FRAC_PI_2, PI};
use std::sync::OnceLock;

// ------------------------------------------------------------ the targets

/// `json_request`: the bytes as the body of each of the three calls.
pub fn json_request(data: &[u8]) {
    json_as::<EvaluateRequest>(data);
    json_as::<PlanRequest>(data);
    json_as::<OptimiseRequest>(data);
}

/// `proto_request`: the bytes as each of the three protobuf requests.
pub fn proto_request(data: &[u8]) {
    proto_as::<EvaluateRequest>(data);
    proto_as::<PlanRequest>(data);
    proto_as::<OptimiseRequest>(data);
}

/// `planner`: a robot, gait, sampling and hip drawn from the bytes within
/// wide but physical ranges (edges included), straight into the core.
pub fn planner(data: &[u8]) {
    let mut u = Unstructured::new(data);
    let Ok(case) = Case::draw(&mut u) else {
        return;
    };
    case.check();
}

/// The planner case that `data` draws, for reading a failing input.
pub fn describe_planner(data: &[u8]) -> String {
    format!("{:#?}", Case::draw(&mut Unstructured::new(data)))
}

// ---------------------------------------------------- requests, both wires

/// What the checks need of a request type beyond [`Call`].
trait Request: Call + Serialize + PartialEq + std::fmt::Debug {
    type Resolved: PartialEq + std::fmt::Debug;
    /// The request's field paths (`robot.thigh.mass`, `hip`, …).
    fn schema() -> &'static BTreeSet<String>;
    /// `resolve()` and any further validation done before planning.
    fn validate(&self) -> Result<Self::Resolved, Error>;
    /// Runs the call when that is cheap, and checks what it answers.
    fn run_if_cheap(&self, resolved: &Self::Resolved);
}

fn json_as<T: Request>(data: &[u8]) {
    match decode_json::<T>(data) {
        Ok(req) => {
            let resolved = validated::<T>(&req);
            if let Ok(resolved) = &resolved {
                req.run_if_cheap(resolved);
            }
        }
        Err(e) => {
            check_error_body(&e);
            match &e {
                Error::InvalidJson { message } => assert!(!message.is_empty()),
                Error::InvalidField { field, reason } => {
                    assert!(!reason.is_empty(), "{e:?}");
                    let value: serde_json::Value =
                        serde_json::from_slice(data).expect("invalid_field only for valid JSON");
                    // The root's path is ""; an empty key is named `""`
                    // (`{"": 1}` is refused as the unknown field `""`).
                    assert!(
                        input_paths(&value).contains(field),
                        "decoding names {field:?}, which the body does not hold: {e:?}"
                    );
                    assert!(
                        !(field.is_empty() && value.is_object()),
                        "no field named for an object: {e:?}"
                    );
                }
                other => panic!("decoding gave a planner error: {other:?}"),
            }
        }
    }
}

fn proto_as<T: Request>(data: &[u8]) {
    let Ok(msg) = <T::Proto as prost::Message>::decode(data) else {
        return;
    };
    let req = match T::from_proto(msg) {
        Ok(req) => req,
        Err(e) => {
            check_error_body(&e);
            match &e {
                Error::InvalidField { field, .. } => assert!(
                    T::schema().contains(field),
                    "from_proto names {field:?}, no field of the request: {e:?}"
                ),
                other => panic!("from_proto gave {other:?}"),
            }
            return;
        }
    };
    let resolved = validated::<T>(&req);
    // JSON carries the same request: it must decode to the same DTO and
    // resolve alike. NaN and infinities have no JSON spelling (they become
    // null), so requests holding them differ after the round trip.
    let json = serde_json::to_vec(&req).expect("a DTO serialises");
    if let Ok(back) = decode_json::<T>(&json) {
        if back == req {
            assert_eq!(
                validated::<T>(&back),
                resolved,
                "JSON and protobuf resolve apart"
            );
        }
    }
    if let Ok(resolved) = &resolved {
        req.run_if_cheap(resolved);
    }
}

/// `validate()`, whose only error is `invalid_field` naming a field of the
/// request.
fn validated<T: Request>(req: &T) -> Result<T::Resolved, Error> {
    let out = req.validate();
    if let Err(e) = &out {
        check_error_body(e);
        match e {
            Error::InvalidField { field, reason } => {
                assert!(!reason.is_empty(), "{e:?}");
                assert!(
                    T::schema().contains(field),
                    "validation names {field:?}, no field of the request: {e:?}"
                );
            }
            other => panic!("validation gave {other:?}"),
        }
    }
    out
}

/// docs/api.md's error body agrees with the error.
fn check_error_body(e: &Error) {
    let body = gaitplan::api::ErrorBody::from(e);
    assert_eq!(body.error.code, e.code());
    assert!(!body.error.message.is_empty());
    assert_eq!(
        body.error.field.as_deref(),
        e.field_name().filter(|f| !f.is_empty())
    );
}

/// Every path in a JSON value as `serde_path_to_error` spells it
/// (`robot.thigh.mass`, `search.x_sd[1]`); the root is `""`.
fn input_paths(v: &serde_json::Value) -> BTreeSet<String> {
    fn walk(prefix: &str, v: &serde_json::Value, out: &mut BTreeSet<String>) {
        out.insert(prefix.to_string());
        match v {
            serde_json::Value::Object(m) => {
                for (k, v) in m {
                    let k = if k.is_empty() { "\"\"" } else { k.as_str() };
                    let p = if prefix.is_empty() {
                        k.to_string()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(&p, v, out);
                }
            }
            serde_json::Value::Array(a) => {
                for (i, v) in a.iter().enumerate() {
                    walk(&format!("{prefix}[{i}]"), v, out);
                }
            }
            _ => {}
        }
    }
    let mut out = BTreeSet::new();
    walk("", v, &mut out);
    out
}

/// The field paths of a request type, read off the serialised defaults of
/// its input types (every DTO field serialises, `None` as null).
fn schema_of<T: Default + Serialize>() -> BTreeSet<String> {
    fn keys<T: Default + Serialize>() -> Vec<String> {
        match serde_json::to_value(T::default()) {
            Ok(serde_json::Value::Object(m)) => m.keys().cloned().collect(),
            other => panic!("an input type serialises as an object, got {other:?}"),
        }
    }
    /// The fields under the one at `path`, when it is an object.
    fn nested(path: &str) -> Option<Vec<String>> {
        let key = path.rsplit('.').next().unwrap_or(path);
        Some(match key {
            "robot" => keys::<RobotInput>(),
            "urdf" => keys::<UrdfInput>(),
            "joints" if path == "robot.urdf.joints" => keys::<JointMap>(),
            "trunk" | "thigh" | "shin" => keys::<LinkInput>(),
            "foot" => keys::<FootInput>(),
            "gait" => keys::<GaitInput>(),
            "sampling" => keys::<SamplingInput>(),
            "hip" | "start" => keys::<HipInput>(),
            "output" => keys::<OutputInput>(),
            "search" => keys::<SearchInput>(),
            "terrain" => keys::<TerrainInput>(),
            "lateral" => keys::<LateralInput>(),
            _ => return None,
        })
    }
    fn add(prefix: &str, keys: Vec<String>, out: &mut BTreeSet<String>) {
        for k in keys {
            let p = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            if let Some(sub) = nested(&p) {
                add(&p, sub, out);
            }
            out.insert(p);
        }
    }
    let mut out = BTreeSet::new();
    add("", keys::<T>(), &mut out);
    out
}

/// Most samples per period for a request to count as cheap to run.
const CHEAP_SAMPLES: usize = 2_000;
/// Most steady steps of a walk for a request to count as cheap to run.
const CHEAP_STEPS: i64 = 2;
/// Most grid points (times heel-off delays) of a cheap plan.
const CHEAP_GRID: usize = 16;

/// `steps` is cheap when absent, small, or out of range (refused before
/// any planning).
fn cheap_steps(steps: Option<i64>) -> bool {
    steps.is_none_or(|n| n <= CHEAP_STEPS || n > gaitplan::plan::walk::MAX_STEPS as i64)
}

impl Request for EvaluateRequest {
    type Resolved = (Model, HipKnots);

    fn schema() -> &'static BTreeSet<String> {
        static S: OnceLock<BTreeSet<String>> = OnceLock::new();
        S.get_or_init(schema_of::<Self>)
    }

    fn validate(&self) -> Result<Self::Resolved, Error> {
        self.resolve()
    }

    fn run_if_cheap(&self, (model, _): &Self::Resolved) {
        if model.samples > CHEAP_SAMPLES || !cheap_steps(self.steps) {
            return;
        }
        // Making the job checks `steps`, `output` and `footsteps` (a 422
        // naming its field); a run's refusals are planner errors.
        match self.job() {
            Err(e) => check_job_error(&e),
            Ok(job) => match job.run() {
                Ok(report) => check_report(model, &report, self.series()),
                Err(e) => check_run_error(&e, &["steps"]),
            },
        }
    }
}

impl Request for PlanRequest {
    type Resolved = (Model, Grid, Option<Vec<f64>>);

    fn schema() -> &'static BTreeSet<String> {
        static S: OnceLock<BTreeSet<String>> = OnceLock::new();
        S.get_or_init(schema_of::<Self>)
    }

    fn validate(&self) -> Result<Self::Resolved, Error> {
        let (model, grid) = self.resolve()?;
        let delays = self.delays(&model)?;
        Ok((model, grid, delays))
    }

    fn run_if_cheap(&self, (model, grid, delays): &Self::Resolved) {
        let (xs, xe) = grid.axes().expect("a resolved grid has axes");
        let tries = delays.as_ref().map_or(1, Vec::len);
        // A 3-D plan over delays runs two grids per delay, the lateral one
        // not bounded above: too slow to be cheap; each delay's search is
        // the single-delay run fuzzed here.
        let lateral_delays = self.lateral.is_some() && delays.is_some();
        if model.samples > CHEAP_SAMPLES / 4
            || xs.len() * xe.len() * tries > CHEAP_GRID
            || !cheap_steps(self.steps)
            || lateral_delays
        {
            return;
        }
        let job = match self.call_job() {
            Err(e) => return check_job_error(&e),
            Ok(job) => job,
        };
        match job.run() {
            Ok(PlanAnswer::Sagittal(plan)) => check_plan(model, &plan, xs.len() * xe.len() * tries),
            Ok(PlanAnswer::Lateral(plan)) => {
                assert_finite(&plan);
                assert_eq!(plan.search.evaluated, xs.len() * xe.len());
                assert!(plan.margin.lateral_min.is_some());
                assert!(plan.actuators.peak_torque.right_ankle_roll.is_some());
            }
            Err(e) => check_run_error(&e, &["steps"]),
        }
    }
}

impl Request for OptimiseRequest {
    type Resolved = (Model, gaitplan::plan::optimise::Options);

    fn schema() -> &'static BTreeSet<String> {
        static S: OnceLock<BTreeSet<String>> = OnceLock::new();
        S.get_or_init(schema_of::<Self>)
    }

    fn validate(&self) -> Result<Self::Resolved, Error> {
        self.resolve()
    }

    /// The SQP runs QPs and, without a start, a 10 mm grid search: too slow
    /// for every input, so only validation is checked here (`planner` runs
    /// short optimisations).
    fn run_if_cheap(&self, _: &Self::Resolved) {}
}

// ------------------------------------------------------- what runs answer

/// A request refused as its job is made: a 422 naming the field.
fn check_job_error(e: &Error) {
    check_error_body(e);
    assert!(
        matches!(e, Error::InvalidField { field, .. } if !field.is_empty()),
        "making the job gave {e:?}"
    );
}

/// A planner error of a run: typed, with finite labels.
fn check_run_error(e: &Error, fields: &[&str]) {
    check_error_body(e);
    match *e {
        Error::Unreachable {
            time,
            distance,
            min,
            max,
            ..
        } => {
            assert!(time.is_finite(), "{e:?}");
            assert!(min.is_finite() && max.is_finite() && min <= max, "{e:?}");
            // A hip far away gives an infinite (or, for knots of opposite
            // huge signs, undefined) distance; a finite one is out of reach.
            assert!(
                !(distance.is_finite() && distance > min && distance < max),
                "{e:?}"
            );
        }
        Error::Airborne {
            time,
            vertical_force,
        } => {
            assert!(time.is_finite(), "{e:?}");
            assert!(vertical_force <= 0.0, "{e:?}");
        }
        Error::NoFeasiblePoint {
            evaluated,
            infeasible,
            ..
        } => assert!(evaluated > 0 && infeasible == evaluated, "{e:?}"),
        Error::InvalidField { ref field, .. } => {
            assert!(fields.contains(&field.as_str()), "a run refused {e:?}")
        }
        // Nothing here asks a run to stop.
        Error::InvalidJson { .. } | Error::Cancelled { .. } => panic!("a run gave {e:?}"),
    }
}

/// Every float of a report is finite, and the steady margin is consistent.
fn check_report(model: &Model, r: &Report, series: bool) {
    assert_finite(r);
    let m = &r.margin;
    let tol = 1e-9 * (1.0 + m.min.abs() + m.mean.abs());
    assert!(m.min <= m.mean + tol, "min {} > mean {}", m.min, m.mean);
    let tc = model.gait.step_period;
    assert!((0.0..=tc).contains(&m.min_time), "min_time {}", m.min_time);
    assert!(
        m.events.iter().all(|t| (0.0..=tc).contains(t)),
        "{:?}",
        m.events
    );
    // Every report has its actuators; the lateral plane's joints only in 3-D.
    let a = r
        .actuators
        .as_ref()
        .expect("a report carries its actuators");
    assert_eq!(
        a.peak_torque.left_hip_roll.is_some(),
        m.lateral_min.is_some()
    );
    assert_eq!(r.series.is_some(), series);
    if let Some(s) = &r.series {
        assert_eq!(s.t.len(), model.samples + 1);
        assert_eq!(s.margin.len(), s.t.len());
        assert!(
            s.t.windows(2).all(|w| w[0] <= w[1]),
            "series times out of order"
        );
    }
}

fn check_plan(model: &Model, p: &Plan, points: usize) {
    assert_finite(p);
    assert_eq!(p.search.evaluated, points);
    assert!(p.search.infeasible < points);
    let tol = 1e-9 * (1.0 + p.margin.min.abs() + p.margin.mean.abs());
    assert!(p.margin.min <= p.margin.mean + tol);
    assert!((0.0..=model.gait.step_period).contains(&p.margin.min_time));
}

/// Panics naming the first NaN or infinity in `v`'s serialised form.
fn assert_finite<T: Serialize>(v: &T) {
    if let Some((path, x)) = finite::first_non_finite(v) {
        panic!("non-finite {x} at {path}");
    }
}

// ------------------------------------------------------- drawn models

/// One drawn planner case.
#[derive(Debug)]
struct Case {
    robot: Robot,
    gait: Gait,
    sampling: Sampling,
    hip: HipKnots,
    series: bool,
    /// Steady steps of a walk to plan too.
    walk: Option<usize>,
    /// A tiny grid search around the hip.
    plan: Option<Grid>,
    /// A short SQP from the hip: knots per phase, iterations.
    optimise: Option<(usize, usize)>,
}

// Every draw's zero byte picks the typical value (or "no"), so that an
// all-zero input is the paper's default robot and Fig. 7 gait, evaluated at
// its best hip: a seed the fuzzer mutates away from.

/// A float in `[lo, hi]`: mostly spread over the range, sometimes exactly an
/// end or the typical value.
fn float(u: &mut Unstructured, lo: f64, hi: f64, typical: f64) -> arbitrary::Result<f64> {
    Ok(match u.int_in_range(0u8..=15)? {
        0 => typical,
        1 => lo,
        2 => hi,
        3 => lo + (hi - lo) * 1e-9,
        _ => lo + (hi - lo) * unit(u)?,
    })
}

/// A float in `(0, max]` spread over `decades` decades below `max`.
fn magnitude(u: &mut Unstructured, decades: f64, max: f64, typical: f64) -> arbitrary::Result<f64> {
    Ok(match u.int_in_range(0u8..=7)? {
        0 => typical,
        1 => max,
        2 => max * 10f64.powf(-decades),
        _ => max * 10f64.powf(-decades * unit(u)?),
    })
}

/// A fraction in `[0, 1]`.
fn unit(u: &mut Unstructured) -> arbitrary::Result<f64> {
    Ok(f64::from(u.arbitrary::<u32>()?) / f64::from(u32::MAX))
}

/// True once in `n` draws; a zero byte is false.
fn rarely(u: &mut Unstructured, n: u8) -> arbitrary::Result<bool> {
    Ok(u.int_in_range(0..=n - 1)? == n - 1)
}

fn link(u: &mut Unstructured, typical: &Link, zero_length: bool) -> arbitrary::Result<Link> {
    Ok(Link {
        length: if zero_length && rarely(u, 8)? {
            0.0
        } else {
            magnitude(u, 6.0, MAX_LENGTH, typical.length)?
        },
        mass: magnitude(u, 9.0, MAX_MASS, typical.mass)?,
        inertia: if rarely(u, 8)? {
            0.0
        } else {
            magnitude(u, 12.0, MAX_INERTIA, typical.inertia)?
        },
        com_ratio: float(u, 0.0, 1.0, typical.com_ratio)?,
    })
}

impl Case {
    fn draw(u: &mut Unstructured) -> arbitrary::Result<Case> {
        // Log-uniform magnitudes from plausible to the validation bounds.
        let base = Robot::default();
        let f = &base.foot;
        let robot = Robot {
            trunk: link(u, &base.trunk, true)?,
            thigh: link(u, &base.thigh, false)?,
            shin: link(u, &base.shin, false)?,
            foot: Foot {
                mass: magnitude(u, 9.0, MAX_MASS, f.mass)?,
                inertia: magnitude(u, 12.0, MAX_INERTIA, f.inertia)?,
                ankle_height: magnitude(u, 6.0, MAX_LENGTH, f.ankle_height)?,
                heel_length: magnitude(u, 6.0, MAX_LENGTH, f.heel_length)?,
                toe_length: magnitude(u, 6.0, MAX_LENGTH, f.toe_length)?,
                com_along: float(u, 0.0, 1.0, f.com_along)?,
                com_below: float(u, 0.0, 1.0, f.com_below)?,
            },
            gravity: magnitude(u, 4.0, MAX_GRAVITY, base.gravity)?,
        };
        // Gait lengths as shares of the legs' reach and of the step, times
        // as shares of the period.
        let g = Gait::default();
        let reach = robot.thigh.length + robot.shin.length;
        let base_reach = base.thigh.length + base.shin.length;
        let step_period = magnitude(u, 4.8, MAX_STEP_PERIOD, g.step_period)?;
        let double_support = step_period * float(u, 1e-3, 0.999, g.double_support / g.step_period)?;
        let swing = step_period - double_support;
        let typical_apex = (g.apex_time - g.double_support) / (g.step_period - g.double_support);
        let step_length = magnitude(u, 6.0, MAX_LENGTH, g.step_length)?;
        let gait = Gait {
            step_length,
            step_period,
            double_support,
            apex_time: double_support + swing * float(u, 1e-3, 0.999, typical_apex)?,
            apex_x: step_length * float(u, -1.0, 5.0, g.apex_x / g.step_length)?,
            apex_lift: reach * float(u, 0.0, 1.0, g.apex_lift / base_reach)?,
            toe_off_angle: float(u, -FRAC_PI_2 * 0.999, 0.0, g.toe_off_angle)?,
            heel_strike_angle: float(u, 0.0, FRAC_PI_2 * 0.999, g.heel_strike_angle)?,
            // Above the standing ankle.
            hip_height: robot.foot.ankle_height
                + reach * float(u, -0.1, 1.05, (g.hip_height - f.ankle_height) / base_reach)?,
            trunk_angle: float(u, 1e-3, PI - 1e-3, g.trunk_angle)?,
            heel_off_delay: if rarely(u, 2)? {
                double_support * float(u, 0.0, 0.999, 0.3)?
            } else {
                0.0
            },
            foot_model: if u.arbitrary()? {
                FootModel::Rolling
            } else {
                FootModel::Spline
            },
            stride_ends: if u.arbitrary()? {
                StrideEnds::Rest
            } else {
                StrideEnds::Clamped
            },
        };
        let samples = match u.int_in_range(0u16..=399)? {
            0 => (g.step_period / Sampling::default().dt).round(),
            k => f64::from(k + 1),
        };
        let sampling = Sampling {
            dt: step_period / samples,
            contact_tolerance: magnitude(u, 5.0, 0.05, Sampling::default().contact_tolerance)?,
        };
        // The paper's best Fig. 7 hip, (0.17, 0.30) m, as shares of the step.
        let d = gait.step_length;
        let hip = HipKnots {
            x_sd: d * float(u, -1.0, 1.5, 0.34)?,
            x_ed: d * float(u, -0.5, 2.0, 0.6)?,
        };
        let series = u.arbitrary()?;
        let walk = if rarely(u, 8)? {
            Some(u.int_in_range(1usize..=2)?)
        } else {
            None
        };
        let plan = if rarely(u, 8)? {
            let span = d * float(u, 0.0, 0.2, 0.05)?;
            Some(Grid {
                resolution: span.max(1e-6) * f64::from(u.int_in_range(1u8..=3)?) / 2.0,
                x_sd: [hip.x_sd, hip.x_sd + span],
                x_ed: [hip.x_ed, hip.x_ed + span],
            })
        } else {
            None
        };
        let optimise = if rarely(u, 16)? {
            Some((u.int_in_range(0usize..=3)?, u.int_in_range(1usize..=3)?))
        } else {
            None
        };
        Ok(Case {
            robot,
            gait,
            sampling,
            hip,
            series,
            walk,
            plan,
            optimise,
        })
    }

    fn check(&self) {
        let model = match Model::new(self.robot, self.gait, self.sampling) {
            Ok(m) => m,
            Err(e) => {
                check_error_body(&e);
                static S: OnceLock<BTreeSet<String>> = OnceLock::new();
                let schema = S.get_or_init(schema_of::<EvaluateRequest>);
                match &e {
                    Error::InvalidField { field, .. } => {
                        assert!(schema.contains(field), "Model::new names {field:?}: {e:?}")
                    }
                    other => panic!("Model::new gave {other:?}"),
                }
                return;
            }
        };
        assert!((2..=MAX_SAMPLES).contains(&model.samples));
        assert_eq!(
            Model::new(model.robot, model.gait, model.sampling),
            Ok(model)
        );
        match gaitplan::evaluate(&model, self.hip, self.series) {
            Ok(report) => check_report(&model, &report, self.series),
            Err(e) => check_run_error(&e, &[]),
        }
        if let Some(n) = self.walk {
            let hip = HipTrajectory::two_knot(&model.gait, self.hip);
            match gaitplan::plan::walk::Walk::new(&model, &hip, n).evaluate(self.series) {
                Ok(w) => {
                    assert_finite(&w);
                    assert_eq!(w.steps, n);
                }
                Err(e) => check_run_error(&e, &[]),
            }
        }
        if let Some(grid) = &self.plan {
            let points = match grid.axes() {
                Ok((a, b)) => a.len() * b.len(),
                Err(e) => return check_run_error(&e, &["search.resolution"]),
            };
            match gaitplan::plan::search::plan(&model, grid, true, self.series) {
                Ok(plan) => check_plan(&model, &plan, points),
                Err(e) => check_run_error(&e, &[]),
            }
        }
        if let Some((knots_per_phase, max_iterations)) = self.optimise {
            let options = gaitplan::plan::optimise::Options {
                knots_per_phase,
                max_iterations,
                start: Some(self.hip),
                ..Default::default()
            };
            // An infeasible start restarts from a 10 mm grid: keep it small.
            if model.gait.step_length > 0.6 || model.samples > 200 {
                return;
            }
            match gaitplan::plan::optimise::optimise(&model, &options, self.series) {
                Ok(o) => {
                    assert_finite(&o);
                    assert!(o.iterations.len() <= max_iterations);
                }
                Err(e) => check_run_error(&e, &[]),
            }
        }
    }
}

// ------------------------------------------- NaN and infinity in reports

/// A serde serializer that only looks at floats. serde_json writes NaN and
/// infinities as `null`, so a report's JSON cannot tell them from an absent
/// value; this walks the report itself.
mod finite {
    use serde::ser::{self, Serialize};
    use std::fmt;

    #[derive(Debug)]
    pub struct Found;

    impl fmt::Display for Found {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("a non-finite float")
        }
    }

    impl std::error::Error for Found {}

    impl ser::Error for Found {
        fn custom<T: fmt::Display>(_: T) -> Self {
            Found
        }
    }

    #[derive(Default)]
    pub struct Scan {
        path: Vec<&'static str>,
        found: Option<(String, f64)>,
    }

    /// The path (`margin.min`, `series.zmp_x[]`) and value of the first
    /// NaN or infinity in `v`.
    pub fn first_non_finite<T: Serialize>(v: &T) -> Option<(String, f64)> {
        let mut s = Scan::default();
        let _ = v.serialize(&mut s);
        s.found
    }

    impl Scan {
        fn float(&mut self, v: f64) -> Result<(), Found> {
            if v.is_finite() {
                return Ok(());
            }
            let mut path = String::new();
            for p in &self.path {
                if !path.is_empty() && *p != "[]" {
                    path.push('.');
                }
                path.push_str(p);
            }
            self.found = Some((path, v));
            Err(Found)
        }

        fn nested<T: ?Sized + Serialize>(&mut self, key: &'static str, v: &T) -> Result<(), Found> {
            self.path.push(key);
            let r = v.serialize(&mut *self);
            self.path.pop();
            r
        }
    }

    macro_rules! ignore {
        ($($name:ident: $t:ty),*) => {$(
            fn $name(self, _: $t) -> Result<(), Found> {
                Ok(())
            }
        )*};
    }

    impl ser::Serializer for &mut Scan {
        type Ok = ();
        type Error = Found;
        type SerializeSeq = Self;
        type SerializeTuple = Self;
        type SerializeTupleStruct = Self;
        type SerializeTupleVariant = Self;
        type SerializeMap = Self;
        type SerializeStruct = Self;
        type SerializeStructVariant = Self;

        ignore!(serialize_bool: bool, serialize_i8: i8, serialize_i16: i16, serialize_i32: i32,
            serialize_i64: i64, serialize_u8: u8, serialize_u16: u16, serialize_u32: u32,
            serialize_u64: u64, serialize_char: char, serialize_str: &str,
            serialize_bytes: &[u8], serialize_unit_struct: &'static str);

        fn serialize_f32(self, v: f32) -> Result<(), Found> {
            self.float(f64::from(v))
        }
        fn serialize_f64(self, v: f64) -> Result<(), Found> {
            self.float(v)
        }
        fn serialize_none(self) -> Result<(), Found> {
            Ok(())
        }
        fn serialize_some<T: ?Sized + Serialize>(self, v: &T) -> Result<(), Found> {
            v.serialize(self)
        }
        fn serialize_unit(self) -> Result<(), Found> {
            Ok(())
        }
        fn serialize_unit_variant(
            self,
            _: &'static str,
            _: u32,
            _: &'static str,
        ) -> Result<(), Found> {
            Ok(())
        }
        fn serialize_newtype_struct<T: ?Sized + Serialize>(
            self,
            _: &'static str,
            v: &T,
        ) -> Result<(), Found> {
            v.serialize(self)
        }
        fn serialize_newtype_variant<T: ?Sized + Serialize>(
            self,
            _: &'static str,
            _: u32,
            variant: &'static str,
            v: &T,
        ) -> Result<(), Found> {
            self.nested(variant, v)
        }
        fn serialize_seq(self, _: Option<usize>) -> Result<Self, Found> {
            self.path.push("[]");
            Ok(self)
        }
        fn serialize_tuple(self, _: usize) -> Result<Self, Found> {
            self.path.push("[]");
            Ok(self)
        }
        fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Self, Found> {
            self.path.push("[]");
            Ok(self)
        }
        fn serialize_tuple_variant(
            self,
            _: &'static str,
            _: u32,
            variant: &'static str,
            _: usize,
        ) -> Result<Self, Found> {
            self.path.push(variant);
            Ok(self)
        }
        fn serialize_map(self, _: Option<usize>) -> Result<Self, Found> {
            self.path.push("{}");
            Ok(self)
        }
        fn serialize_struct(self, _: &'static str, _: usize) -> Result<Self, Found> {
            Ok(self)
        }
        fn serialize_struct_variant(
            self,
            _: &'static str,
            _: u32,
            variant: &'static str,
            _: usize,
        ) -> Result<Self, Found> {
            self.path.push(variant);
            Ok(self)
        }
    }

    /// Sequences, tuples and maps pushed one path segment when they began.
    macro_rules! elements {
        ($($trait:ident :: $method:ident),*) => {$(
            impl ser::$trait for &mut Scan {
                type Ok = ();
                type Error = Found;
                fn $method<T: ?Sized + Serialize>(&mut self, v: &T) -> Result<(), Found> {
                    v.serialize(&mut **self)
                }
                fn end(self) -> Result<(), Found> {
                    self.path.pop();
                    Ok(())
                }
            }
        )*};
    }

    elements!(
        SerializeSeq::serialize_element,
        SerializeTuple::serialize_element,
        SerializeTupleStruct::serialize_field,
        SerializeTupleVariant::serialize_field
    );

    impl ser::SerializeMap for &mut Scan {
        type Ok = ();
        type Error = Found;
        fn serialize_key<T: ?Sized + Serialize>(&mut self, k: &T) -> Result<(), Found> {
            k.serialize(&mut **self)
        }
        fn serialize_value<T: ?Sized + Serialize>(&mut self, v: &T) -> Result<(), Found> {
            v.serialize(&mut **self)
        }
        fn end(self) -> Result<(), Found> {
            self.path.pop();
            Ok(())
        }
    }

    impl ser::SerializeStruct for &mut Scan {
        type Ok = ();
        type Error = Found;
        fn serialize_field<T: ?Sized + Serialize>(
            &mut self,
            key: &'static str,
            v: &T,
        ) -> Result<(), Found> {
            self.nested(key, v)
        }
        fn end(self) -> Result<(), Found> {
            Ok(())
        }
    }

    impl ser::SerializeStructVariant for &mut Scan {
        type Ok = ();
        type Error = Found;
        fn serialize_field<T: ?Sized + Serialize>(
            &mut self,
            key: &'static str,
            v: &T,
        ) -> Result<(), Found> {
            self.nested(key, v)
        }
        fn end(self) -> Result<(), Found> {
            self.path.pop();
            Ok(())
        }
    }
}
