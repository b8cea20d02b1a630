//! `optimise` with the lateral plane (docs/model.md §11): the SQP of §9 over
//! the x knots and the y knots together, on the 3-D margin.
//!
//! Each instant's support polygon is a set of half-planes `n·z ≥ c`; inside
//! it the smallest gap `n·z − c` of the ZMP `z` is the signed distance, so
//! each QP in `(δ_x, δ_y, s)` maximises `s − (ρ/2)‖δ‖² − w·(E_x + E_y)`
//! subject to `gap + ∇gap·δ ≥ s` for every half-plane of every instant (the
//! gradients exact: duals through the spatial legs, times both families'
//! bases), the trust region, both search boxes on `(x_sd, x_ed)` and
//! `(y_s, y_e)`, and every 3-D hip–ankle distance linearised below
//! `(l_th + l_sh)(1 − κ)`. Steps are accepted on the true signed distance.

use super::{
    nearest_feasible, row_key, trust_region, HipFamily, Iteration, Knot, Options, Point, Problem,
    Status, StepQp, HALF_PLANE, REACH, REACH_MARGIN, START_RESOLUTION,
};
use crate::model::error::{Error, Result};
use crate::model::lateral::{Lateral, LateralKnots};
use crate::model::{HipKnots, Model};
use crate::motion::hip::HipTrajectory;
use crate::plan::report::{MarginReport, Series, Warning};
use crate::plan::search::{Grid, MarginMap, Stop};
use crate::plan::spatial::{plan_lateral, LateralSearch, SpatialStage};
use serde::Serialize;

/// One lateral knot of the result: `y_h` at a step-local time of the even
/// step (the right foot is the stance foot), so the first is `−y_s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct LateralKnot {
    /// Step-local time (s).
    pub t: f64,
    /// `y_h` (m).
    pub y: f64,
}

/// The lateral half of a 3-D `optimise` answer (docs/api.md "The lateral
/// plane").
#[derive(Debug, Clone, PartialEq)]
pub struct LateralResult {
    pub y_s: f64,
    pub y_e: f64,
    pub y_knots: Vec<LateralKnot>,
    /// `√(∫ÿ_h² dt / T_c)` (m/s²).
    pub rms_acceleration: f64,
}

/// What the 3-D run returns to `optimise`'s envelope.
pub(super) struct Outcome {
    pub x_knots: Vec<Knot>,
    pub x_sd: f64,
    pub x_ed: f64,
    pub lateral: LateralResult,
    pub margin: MarginReport,
    pub start_margin: f64,
    pub iterations: Vec<Iteration>,
    pub status: Status,
    pub hip_rms_acceleration: f64,
    pub actuators: Option<crate::motion::dynamics::Actuators>,
    pub series: Option<Series>,
}

struct Sqp3<'a> {
    stage: &'a SpatialStage,
    x: HipFamily,
    y: HipFamily,
    options: Options,
    /// `x_sd`, `x_ed`, `y_s`, `y_e`.
    boxes: [[f64; 2]; 4],
    reach_limit: f64,
    /// The last QP's active rows.
    warm: std::cell::RefCell<Vec<u64>>,
}

impl Sqp3<'_> {
    fn split<'p>(&self, p: &'p [f64]) -> (&'p [f64], &'p [f64]) {
        p.split_at(self.x.len())
    }

    fn energy(&self, p: &[f64]) -> f64 {
        let (px, py) = self.split(p);
        self.x.acceleration_energy(px) + self.y.acceleration_energy(py)
    }
}

impl Problem for Sqp3<'_> {
    fn point(&self, p: Vec<f64>) -> Result<Point> {
        let (px, py) = self.split(&p);
        let margin = self
            .stage
            .margin(&self.x.trajectory(px), &self.y.sway(py))?
            .margin
            .min;
        let objective = margin - self.options.smoothness_weight * self.energy(&p);
        Ok(Point {
            p,
            margin,
            objective,
        })
    }

    fn step(&self, x: &Point, radius: f64) -> Result<(Vec<f64>, f64, String, bool)> {
        let (nx, ny) = (self.x.len(), self.y.len());
        let (px, py) = self.split(&x.p);
        let lin = self
            .stage
            .linearise(&self.x.trajectory(px), &self.y.sway(py))?;
        // ‖∂gap/∂p‖₁ with ∂gap/∂p = Σ_order ∂gap/∂(x, ẋ, ẍ)·B_x and the
        // same in y: a half-plane whose gap stays above the best reachable
        // `s` over the whole trust region never binds, and is left out.
        let l1 = |i: usize, g: &[f64; 6]| {
            let part = |fam: &HipFamily, g: &[f64]| {
                (0..fam.len())
                    .map(|k| {
                        (0..3)
                            .map(|o| g[o] * fam.basis[o][(i, k)])
                            .sum::<f64>()
                            .abs()
                    })
                    .sum::<f64>()
            };
            (part(&self.x, &g[..3]) + part(&self.y, &g[3..])) * radius
        };
        let reach: Vec<Vec<f64>> = lin
            .iter()
            .enumerate()
            .map(|(i, l)| l.gaps.iter().map(|(_, g)| l1(i, g)).collect())
            .collect();
        let upper_bound = lin
            .iter()
            .zip(&reach)
            .map(|(l, r)| {
                l.gaps
                    .iter()
                    .zip(r)
                    .map(|((gap, _), b)| gap + b)
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(f64::INFINITY, f64::min);
        let w = self.options.smoothness_weight;
        let y_at = 2 * nx;
        let mut qp = StepQp::new(
            &[(&self.x, px), (&self.y, py)],
            w,
            radius,
            self.options.solver,
        );
        let both = |i: usize, g: &[f64; 6], sign: f64| {
            let mut a = StepQp::local(0, &self.x, i, &g[..3], sign);
            a.extend(StepQp::local(y_at, &self.y, i, &g[3..], sign));
            a
        };
        for (i, (l, r)) in lin.iter().zip(&reach).enumerate() {
            // gap + ∇gap·δ ≥ s.
            for (j, ((gap, g), b)) in l.gaps.iter().zip(r).enumerate() {
                if gap - b <= upper_bound {
                    qp.row(row_key(HALF_PLANE, i, j), &both(i, g, -1.0), 1.0, *gap);
                }
            }
            // ℓ + ∇ℓ·(δx_h, δy_h) ≤ (l_th + l_sh)(1 − κ) where within reach.
            let b0 = |fam: &HipFamily| {
                (0..fam.len())
                    .map(|k| fam.basis[0][(i, k)].abs())
                    .sum::<f64>()
            };
            let (bx, by) = (b0(&self.x), b0(&self.y));
            for (j, &(len, [dx, dy])) in l.legs.iter().enumerate() {
                if len + (dx.abs() * bx + dy.abs() * by) * radius >= self.reach_limit {
                    let g = [dx, 0.0, 0.0, dy, 0.0, 0.0];
                    qp.row(
                        row_key(REACH, i, j),
                        &both(i, &g, 1.0),
                        0.0,
                        self.reach_limit - len,
                    );
                }
            }
        }
        let boxed = [0, self.x.ed_index, nx, nx + self.y.ed_index];
        let vars = [0, self.x.ed_index, y_at, y_at + self.y.ed_index];
        for ((k, var), b) in boxed.into_iter().zip(vars).zip(self.boxes) {
            qp.bound(var, b, x.p[k]);
        }
        let Some((delta, s, status)) = qp.solve(&[(0, nx), (y_at, ny)], &self.warm) else {
            return Ok((vec![0.0; nx + ny], 0.0, qp.status, false));
        };
        let trial: Vec<f64> = x.p.iter().zip(&delta).map(|(a, b)| a + b).collect();
        let predicted = (s - w * self.energy(&trial)) - x.objective;
        Ok((delta, predicted, status, true))
    }
}

/// The SQP in 3-D from `options.start` with the lateral knots `sway` (or
/// from the decoupled plan on the 10 mm grid).
pub(super) fn optimise_lateral(
    model: &Model,
    lateral: &Lateral,
    sway: LateralKnots,
    options: &Options,
    with_series: bool,
    stop: Stop,
) -> Result<Outcome> {
    let stage = SpatialStage::new(model, lateral)?;
    let gait = &model.gait;
    let boxes = model.search_box();
    let side = lateral.search_box();
    let search = LateralSearch {
        lateral: *lateral,
        knots: sway,
        y_s: side,
        y_e: side,
    };
    let decoupled = || -> Result<(HipKnots, LateralKnots)> {
        let plan = plan_lateral(
            model,
            &Grid::paper(model, START_RESOLUTION),
            &search,
            false,
            false,
            stop,
        )?;
        let h = plan.hip;
        Ok((
            HipKnots {
                x_sd: h.x_sd,
                x_ed: h.x_ed,
            },
            LateralKnots {
                y_s: h.y_s,
                y_e: h.y_e,
            },
        ))
    };
    let mut restored = None;
    let (start_x, start_y) = match options.start {
        Some(s) => {
            // The boxes are constraints: a start outside them is moved onto them.
            let s = HipKnots {
                x_sd: s.x_sd.clamp(boxes.0[0], boxes.0[1]),
                x_ed: s.x_ed.clamp(boxes.1[0], boxes.1[1]),
            };
            let y = LateralKnots {
                y_s: sway.y_s.clamp(side[0], side[1]),
                y_e: sway.y_e.clamp(side[0], side[1]),
            };
            let hip = HipTrajectory::two_knot(gait, s);
            match stage.margin(&hip, &crate::motion::sway::Sway::two_knot(gait, y)) {
                Ok(_) => (s, y),
                Err(e) => {
                    // The nearest feasible point of the 10 mm sagittal
                    // stage, with the given lateral knots.
                    let plan = plan_lateral(
                        model,
                        &Grid::paper(model, START_RESOLUTION),
                        &search,
                        true,
                        false,
                        stop,
                    )?;
                    let map = plan.search.map.as_ref().expect("the map was asked for");
                    let near =
                        nearest_feasible(map as &MarginMap, s).ok_or(Error::NoFeasiblePoint {
                            evaluated: plan.search.evaluated,
                            infeasible: plan.search.infeasible,
                            lower_hip: None,
                        })?;
                    restored = Some((s, near, e));
                    (near, y)
                }
            }
        }
        None => decoupled()?,
    };
    let times: Vec<f64> = stage.instant_times().collect();
    let m = options.knots_per_phase;
    let (lt, ls) = (model.robot.thigh.length, model.robot.shin.length);
    let sqp = Sqp3 {
        stage: &stage,
        x: HipFamily::new(gait, m, &times),
        y: HipFamily::lateral(gait, m, &times),
        options: *options,
        boxes: [boxes.0, boxes.1, side, side],
        reach_limit: (lt + ls) * (1.0 - REACH_MARGIN),
        warm: Default::default(),
    };
    let mut p = sqp.x.from_two_knot(start_x);
    p.extend(sqp.y.from_two_knot_sway(start_y));
    let x = sqp.point(p)?;
    let start_margin = x.margin;
    let (x, iterations, mut status) = trust_region(&sqp, x, options, stop)?;
    let (px, py) = sqp.split(&x.p);
    let (hip, sway) = (sqp.x.trajectory(px), sqp.y.sway(py));
    let report = stage.evaluate(&hip, &sway, with_series)?;
    let mut margin = report.margin;
    let actuators = report.actuators;
    if let Some((given, near, why)) = restored {
        if status != Status::Cancelled {
            status = Status::InfeasibleStart;
        }
        margin.warnings.push(Warning {
            code: "infeasible_start",
            message: format!(
                "start ({}, {}) is infeasible ({why}); restarted from the nearest feasible \
                 10 mm grid point ({}, {})",
                given.x_sd, given.x_ed, near.x_sd, near.x_ed
            ),
            time: None,
            height: None,
        });
    }
    Ok(Outcome {
        x_knots: sqp
            .x
            .times
            .iter()
            .zip(px)
            .map(|(&t, &x)| Knot { t, x })
            .collect(),
        x_sd: px[0],
        x_ed: px[sqp.x.ed_index],
        lateral: LateralResult {
            y_s: py[0],
            y_e: py[sqp.y.ed_index],
            // The even step's sway is minus the knot values.
            y_knots: sqp
                .y
                .times
                .iter()
                .zip(py)
                .map(|(&t, &v)| LateralKnot { t, y: -v })
                .collect(),
            rms_acceleration: sqp.y.rms_acceleration(py),
        },
        margin,
        start_margin,
        iterations,
        status,
        hip_rms_acceleration: sqp.x.rms_acceleration(px),
        actuators,
        series: report.series,
    })
}
