//! The paper's search (eq. 17, MODEL.md §8): the two hip knots on a grid,
//! keeping the point with the largest stability margin.
//!
//! The hip-independent [`Stage`] is built once and shared by every grid
//! point; rows of the grid run in parallel on rayon's pool.

use crate::error::{Error, Result};
use crate::evaluate::Stage;
use crate::hip::HipTrajectory;
use crate::model::{HipKnots, Model};
use rayon::prelude::*;
use serde::Serialize;

/// Most grid points one search may evaluate (API.md `plan`).
pub const MAX_GRID_POINTS: usize = 1_000_000;

/// A grid search request over `x_sd × x_ed` [m].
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
                format!("must be a finite number > 0, got {r}"),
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
        let (a, b) = (axis(self.x_sd, r), axis(self.x_ed, r));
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
/// more than 1e-12 (MODEL.md §8).
pub fn axis([lo, hi]: [f64; 2], r: f64) -> Vec<f64> {
    let mut v = Vec::new();
    let mut i = 0usize;
    loop {
        let x = lo + i as f64 * r;
        if x > hi + 1e-12 {
            break;
        }
        v.push(x);
        i += 1;
    }
    if v.last().is_none_or(|&l| (hi - l).abs() > 1e-12) {
        v.push(hi);
    }
    v
}

/// The margin at every grid point (`None` where unreachable or airborne).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MarginMap {
    pub x_sd: Vec<f64>,
    pub x_ed: Vec<f64>,
    /// `margin[i][j]` for `x_sd[i]`, `x_ed[j]` [m]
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

/// Grid search of eq. 17 on a prepared stage. Ties go to the first point in
/// `(x_sd, x_ed)` order.
pub fn grid_search(stage: &Stage, grid: &Grid) -> Result<SearchResult> {
    let (xs, xe) = grid.axes()?;
    let gait = stage.model().gait;
    let margin: Vec<Vec<Option<f64>>> = xs
        .par_iter()
        .map(|&x_sd| {
            xe.iter()
                .map(|&x_ed| {
                    let hip = HipTrajectory::two_knot(&gait, HipKnots { x_sd, x_ed });
                    stage.margin(&hip).ok().map(|m| m.min)
                })
                .collect()
        })
        .collect();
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_include_both_ends() {
        assert_eq!(axis([0.0, 0.25], 0.05).len(), 6);
        let a = axis([0.0, 0.25], 0.1);
        assert_eq!(a.len(), 4);
        assert_eq!(*a.last().unwrap(), 0.25);
        assert_eq!(axis([0.3, 0.3], 0.1), vec![0.3]);
    }
}

/// The `plan` response (API.md): the best point, its full report and the
/// search's counts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Plan {
    pub hip: HipKnots,
    pub margin: crate::report::MarginReport,
    pub search: SearchSummary,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub series: Option<crate::report::Series>,
    /// Peak joint torques and velocities over the best point's period.
    pub actuators: crate::dynamics::Actuators,
    /// The whole walk at the best point, when `steps` was asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub walk: Option<crate::walk::WalkReport>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SearchSummary {
    pub evaluated: usize,
    pub infeasible: usize,
    pub resolution: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub map: Option<MarginMap>,
}

/// Searches `grid`, then reports the best point as `evaluate` would.
pub fn plan(model: &Model, grid: &Grid, with_map: bool, with_series: bool) -> Result<Plan> {
    let stage = Stage::new(model);
    let found = grid_search(&stage, grid)?;
    let hip = HipTrajectory::two_knot(&model.gait, found.best);
    let report = stage.evaluate(&hip, with_series)?;
    let actuators = crate::dynamics::steady_actuators(model, &hip, with_series)?;
    Ok(Plan {
        hip: found.best,
        margin: report.margin,
        search: SearchSummary {
            evaluated: found.evaluated,
            infeasible: found.infeasible,
            resolution: grid.resolution,
            map: with_map.then_some(found.map),
        },
        series: report.series,
        actuators,
        walk: None,
    })
}
