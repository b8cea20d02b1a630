//! The paper's search (eq. 17, docs/model.md §8): the two hip knots on a grid,
//! keeping the point with the largest stability margin.
//!
//! The hip-independent [`Stage`] is built once and shared by every grid
//! point; points run in parallel on rayon's pool, each first checking that
//! someone still waits for the answer.

use crate::model::error::{Error, Result, Shown};
use crate::model::{HipKnots, Model};
use crate::motion::hip::HipTrajectory;
use crate::plan::evaluate::Stage;
use rayon::prelude::*;
use serde::Serialize;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Most grid points one search may evaluate (docs/api.md `plan`).
pub const MAX_GRID_POINTS: usize = 1_000_000;

/// A grid search request over `x_sd × x_ed` (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    pub resolution: f64,
    pub x_sd: [f64; 2],
    pub x_ed: [f64; 2],
}

impl Grid {
    /// The paper's box (eq. 16) at `resolution`.
    pub fn paper(model: &Model, resolution: f64) -> Grid {
        let (x_sd, x_ed) = model.search_box();
        Grid {
            resolution,
            x_sd,
            x_ed,
        }
    }

    /// Checks the resolution and ranges and returns both axes.
    pub fn axes(&self) -> Result<(Vec<f64>, Vec<f64>)> {
        let r = self.resolution;
        if !(r.is_finite() && r > 0.0) {
            return Err(Error::field(
                "search.resolution",
                format!("must be a finite number > 0, got {}", Shown(r)),
            ));
        }
        for (name, [lo, hi]) in [("search.x_sd", self.x_sd), ("search.x_ed", self.x_ed)] {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(Error::field(
                    name,
                    format!("must be two finite numbers with lo <= hi, got [{lo}, {hi}]"),
                ));
            }
        }
        let count = |[lo, hi]: [f64; 2]| ((hi - lo) / r).floor() + 2.0;
        if count(self.x_sd) * count(self.x_ed) > MAX_GRID_POINTS as f64 {
            return Err(Error::field(
                "search.resolution",
                format!(
                    "gives about {:.0} grid points; at most {MAX_GRID_POINTS} are allowed",
                    count(self.x_sd) * count(self.x_ed)
                ),
            ));
        }
        // The estimate above is no bound for a resolution far below the
        // axis' 1e-12 tolerance: bound the axes themselves.
        let too_many = || {
            Error::field(
                "search.resolution",
                format!("gives more than {MAX_GRID_POINTS} grid points"),
            )
        };
        let a = axis(self.x_sd, r, MAX_GRID_POINTS).ok_or_else(too_many)?;
        let b = axis(self.x_ed, r, MAX_GRID_POINTS).ok_or_else(too_many)?;
        if a.len() * b.len() > MAX_GRID_POINTS {
            return Err(Error::field(
                "search.resolution",
                format!(
                    "gives {} grid points; at most {MAX_GRID_POINTS} are allowed",
                    a.len() * b.len()
                ),
            ));
        }
        Ok((a, b))
    }
}

/// `lo + i·r` while `≤ hi + 1e-12`, then `hi` if the last value misses it by
/// more than 1e-12 (docs/model.md §8); `None` if that is more than `max` values.
/// `(hi − lo)/r` bounds the count only for steps well above 1e-12: a step
/// of 1e-47 goes on for 1e35 values past `hi` within the tolerance, and one
/// below the spacing of doubles near `lo` never moves at all.
pub fn axis([lo, hi]: [f64; 2], r: f64, max: usize) -> Option<Vec<f64>> {
    let mut v = Vec::new();
    let mut i = 0usize;
    loop {
        let x = lo + i as f64 * r;
        if x > hi + 1e-12 {
            break;
        }
        if v.len() == max {
            return None;
        }
        v.push(x);
        i += 1;
    }
    if v.last().is_none_or(|&l| (hi - l).abs() > 1e-12) {
        if v.len() == max {
            return None;
        }
        v.push(hi);
    }
    Some(v)
}

/// The margin at every grid point (`None` where unreachable or airborne).
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct MarginMap {
    pub x_sd: Vec<f64>,
    pub x_ed: Vec<f64>,
    /// `margin[i][j]` for `x_sd[i]`, `x_ed[j]` (m)
    pub margin: Vec<Vec<Option<f64>>>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct SearchResult {
    pub best: HipKnots,
    pub best_margin: f64,
    /// Every grid point.
    pub evaluated: usize,
    /// Points unreachable or airborne at some instant.
    pub infeasible: usize,
    pub map: MarginMap,
}

/// Says that nobody waits for the answer any more; checked before every
/// grid point.
pub type Stop<'a> = &'a (dyn Fn() -> bool + Sync);

/// Grid search of eq. 17 on a prepared stage. Ties go to the first point in
/// `(x_sd, x_ed)` order.
pub fn grid_search(stage: &Stage, grid: &Grid) -> Result<SearchResult> {
    grid_search_until(stage, grid, &|| false)
}

/// [`grid_search`], giving up with [`Error::Cancelled`] once `stop` says so.
pub fn grid_search_until(stage: &Stage, grid: &Grid, stop: Stop) -> Result<SearchResult> {
    let (xs, xe) = grid.axes()?;
    let gait = stage.model().gait;
    let done = AtomicUsize::new(0);
    let flat: std::result::Result<Vec<Option<f64>>, ()> = (0..xs.len() * xe.len())
        .into_par_iter()
        .map(|k| {
            if stop() {
                return Err(());
            }
            let knots = HipKnots {
                x_sd: xs[k / xe.len()],
                x_ed: xe[k % xe.len()],
            };
            let hip = HipTrajectory::two_knot(&gait, knots);
            done.fetch_add(1, Ordering::Relaxed);
            Ok(stage.margin_above(&hip, f64::NEG_INFINITY))
        })
        .collect();
    let flat = flat.map_err(|()| Error::Cancelled {
        evaluated: done.into_inner(),
    })?;
    let margin: Vec<Vec<Option<f64>>> = flat.chunks(xe.len()).map(<[_]>::to_vec).collect();
    let mut best: Option<(f64, usize, usize)> = None;
    let mut infeasible = 0;
    for (i, row) in margin.iter().enumerate() {
        for (j, m) in row.iter().enumerate() {
            match *m {
                None => infeasible += 1,
                Some(m) => {
                    if best.is_none_or(|(b, _, _)| m > b) {
                        best = Some((m, i, j));
                    }
                }
            }
        }
    }
    let evaluated = xs.len() * xe.len();
    let (best_margin, i, j) = best.ok_or(Error::NoFeasiblePoint {
        evaluated,
        infeasible,
        lower_hip: None,
    })?;
    Ok(SearchResult {
        best: HipKnots {
            x_sd: xs[i],
            x_ed: xe[j],
        },
        best_margin,
        evaluated,
        infeasible,
        map: MarginMap {
            x_sd: xs,
            x_ed: xe,
            margin,
        },
    })
}

/// The best point of [`grid_search`] (same point, same tie rule) without
/// its map or counts: each half of the grid is scanned in order on its own
/// core, and a point is given up as soon as its margin falls to the best
/// one so far, which it then cannot beat. Without a feasible point this is
/// [`grid_search`]'s error.
pub fn grid_best(stage: &Stage, grid: &Grid) -> Result<(HipKnots, f64)> {
    let (xs, xe) = grid.axes()?;
    let gait = stage.model().gait;
    let scan = |range: std::ops::Range<usize>| {
        let mut best: Option<(f64, usize)> = None;
        for k in range {
            let knots = HipKnots {
                x_sd: xs[k / xe.len()],
                x_ed: xe[k % xe.len()],
            };
            let hip = HipTrajectory::two_knot(&gait, knots);
            let floor = best.map_or(f64::NEG_INFINITY, |(b, _)| b);
            if let Some(m) = stage.margin_above(&hip, floor) {
                best = Some((m, k));
            }
        }
        best
    };
    let n = xs.len() * xe.len();
    let (first, second) = rayon::join(|| scan(0..n / 2), || scan(n / 2..n));
    // Ties go to the earlier point: the first half's.
    let best = match (first, second) {
        (Some(a), Some(b)) => Some(if b.0 > a.0 { b } else { a }),
        (a, b) => a.or(b),
    };
    match best {
        Some((m, k)) => Ok((
            HipKnots {
                x_sd: xs[k / xe.len()],
                x_ed: xe[k % xe.len()],
            },
            m,
        )),
        None => grid_search(stage, grid).map(|r| (r.best, r.best_margin)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_include_both_ends() {
        assert_eq!(axis([0.0, 0.25], 0.05, 100).unwrap().len(), 6);
        let a = axis([0.0, 0.25], 0.1, 100).unwrap();
        assert_eq!(a.len(), 4);
        assert_eq!(*a.last().unwrap(), 0.25);
        assert_eq!(axis([0.3, 0.3], 0.1, 100), Some(vec![0.3]));
        assert_eq!(axis([0.0, 0.25], 0.05, 6).unwrap().len(), 6);
        assert_eq!(axis([0.0, 0.25], 0.05, 5), None);
        assert_eq!(axis([0.0, 0.25], 0.1, 3), None);
        assert_eq!(axis([0.1, 0.1], 1e-300, 1000), None);
    }
}

/// The `plan` response (docs/api.md): the best point, its full report and the
/// search's counts.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Plan {
    pub hip: PlanHip,
    pub margin: crate::plan::report::MarginReport,
    pub search: SearchSummary,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub series: Option<crate::plan::report::Series>,
    /// Peak joint torques and velocities over the best point's period.
    pub actuators: crate::motion::dynamics::Actuators,
    /// The whole walk at the best point, when `steps` was asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub walk: Option<crate::plan::walk::WalkReport>,
}

/// The best hip knots, and the best heel-off delay when that was searched.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct PlanHip {
    pub x_sd: f64,
    pub x_ed: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub heel_off_delay: Option<f64>,
}

impl PlanHip {
    pub fn knots(&self) -> HipKnots {
        HipKnots {
            x_sd: self.x_sd,
            x_ed: self.x_ed,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct SearchSummary {
    pub evaluated: usize,
    pub infeasible: usize,
    pub resolution: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub map: Option<MarginMap>,
}

/// Most heel-off delays one search may try.
pub const MAX_DELAYS: usize = 1000;

/// The heel-off delays `[from, to, step]` of `search.heel_off_delay`, both
/// ends included as for the grid axes.
pub fn delay_axis(range: [f64; 3], model: &Model) -> Result<Vec<f64>> {
    let [from, to, step] = range;
    let field = "search.heel_off_delay";
    if !(range.iter().all(|v| v.is_finite()) && step > 0.0 && from <= to) {
        return Err(Error::field(
            field,
            format!(
                "must be [from, to, step] with from <= to and step > 0, got [{}, {}, {}]",
                Shown(from),
                Shown(to),
                Shown(step)
            ),
        ));
    }
    if (to - from) / step > MAX_DELAYS as f64 {
        return Err(Error::field(
            field,
            format!("gives more than {MAX_DELAYS} delays"),
        ));
    }
    let td = model.gait.double_support;
    if from < 0.0 || to >= td {
        return Err(Error::field(
            field,
            format!("delays must lie in [0, gait.double_support = {td}) s, got [{from}, {to}]"),
        ));
    }
    // At most MAX_DELAYS steps and both ends (the count above is no bound
    // for a step far below the axis' 1e-12 tolerance).
    axis([from, to], step, MAX_DELAYS + 2)
        .ok_or_else(|| Error::field(field, format!("gives more than {MAX_DELAYS} delays")))
}

/// `model` once per heel-off delay of `delays` (just `model` without), in
/// order: the foot trajectories change with the delay, so each gets its
/// own stage.
pub fn delay_models(model: &Model, delays: Option<&[f64]>) -> Result<Vec<Model>> {
    match delays {
        None => Ok(vec![*model]),
        Some(ds) => ds
            .iter()
            .map(|&d| {
                let gait = crate::model::Gait {
                    heel_off_delay: d,
                    ..model.gait
                };
                model.with_gait(gait)
            })
            .collect(),
    }
}

/// Searches `grid`, then reports the best point as `evaluate` would.
pub fn plan(model: &Model, grid: &Grid, with_map: bool, with_series: bool) -> Result<Plan> {
    plan_with_delays(model, grid, None, with_map, with_series, &|| false)
}

/// [`plan`], searching the heel-off delay `T_h` over `delays` too (the
/// foot trajectories change with it, so each delay gets its own stage). Ties
/// go to the earliest delay; counts add up over all delays. Gives up with
/// [`Error::Cancelled`] once `stop` says so.
pub fn plan_with_delays(
    model: &Model,
    grid: &Grid,
    delays: Option<&[f64]>,
    with_map: bool,
    with_series: bool,
    stop: Stop,
) -> Result<Plan> {
    let (xs, xe) = grid.axes()?;
    let tries = delays.map_or(1, <[f64]>::len);
    if xs.len() * xe.len() * tries > MAX_GRID_POINTS {
        return Err(Error::field(
            "search.resolution",
            format!(
                "{} grid points for each of {tries} heel-off delays exceed {MAX_GRID_POINTS}",
                xs.len() * xe.len()
            ),
        ));
    }
    let models = delay_models(model, delays)?;
    let (mut evaluated, mut infeasible) = (0, 0);
    let mut best: Option<(SearchResult, Stage)> = None;
    for m in &models {
        let stage = Stage::new(m);
        match grid_search_until(&stage, grid, stop) {
            Ok(found) => {
                evaluated += found.evaluated;
                infeasible += found.infeasible;
                if best
                    .as_ref()
                    .is_none_or(|(b, _)| found.best_margin > b.best_margin)
                {
                    best = Some((found, stage));
                }
            }
            Err(Error::NoFeasiblePoint {
                evaluated: e,
                infeasible: i,
                ..
            }) => {
                evaluated += e;
                infeasible += i;
            }
            Err(Error::Cancelled { evaluated: e }) => {
                return Err(Error::Cancelled {
                    evaluated: evaluated + e,
                })
            }
            Err(e) => return Err(e),
        }
    }
    let (found, stage) = best.ok_or(Error::NoFeasiblePoint {
        evaluated,
        infeasible,
        lower_hip: None,
    })?;
    let gait = stage.model().gait;
    let hip = HipTrajectory::two_knot(&gait, found.best);
    let report = stage.evaluate(&hip, with_series)?;
    let actuators = crate::plan::evaluate::stage_actuators(&stage, &hip, with_series)?;
    Ok(Plan {
        hip: PlanHip {
            x_sd: found.best.x_sd,
            x_ed: found.best.x_ed,
            heel_off_delay: delays.map(|_| gait.heel_off_delay),
        },
        margin: report.margin,
        search: SearchSummary {
            evaluated,
            infeasible,
            resolution: grid.resolution,
            map: with_map.then_some(found.map),
        },
        series: report.series,
        actuators,
        walk: None,
    })
}
