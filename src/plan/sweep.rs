//! How far the paper's patterns carry over terrain (docs/terrain.md): the
//! best grid margin of a preset against the slope angle and the stair rise.
//!
//! Each terrain is planned as a client would plan it: at the preset's hip
//! height, lowered in 25 mm steps only where no point of the grid is
//! reachable. Where the paper's apex, placed for level ground, makes the
//! swing hit a stair, the sweep also finds the smallest `apex_lift` (1 cm
//! steps, the paper's `apex_x`) whose swing clears every stair, and plans
//! with it.

use crate::model::error::{Error, Result};
use crate::model::terrain::Terrain;
use crate::model::{Gait, Model, Preset, Robot, Sampling};
use crate::motion::contact::COLLISION_TOLERANCE;
use crate::plan::evaluate::Stage;
use crate::plan::search::{plan, Grid};
use serde::Serialize;

/// Slope angles swept (rad).
pub const ANGLES: [f64; 9] = [-0.2, -0.15, -0.1, -0.05, 0.0, 0.05, 0.1, 0.15, 0.2];
/// Stair rises swept (m).
pub const RISES: [f64; 7] = [-0.15, -0.1, -0.05, 0.0, 0.05, 0.1, 0.15];
/// Hip lowering step where a terrain leaves no grid point reachable (m).
const HIP_STEP: f64 = 0.025;
/// Highest apex lift tried going down stairs (m).
const MAX_LIFT: f64 = 0.4;

/// The best point of one terrain.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Best {
    /// Margin at the best grid point (m).
    pub margin: f64,
    pub x_sd: f64,
    pub x_ed: f64,
    /// `friction_required` there.
    pub friction: f64,
    /// `terrain_clearance` of the swing (m), null when it has no minimum.
    pub clearance: Option<f64>,
    /// The swing hits the ground or a stair (`terrain_collision`).
    pub collides: bool,
    /// Grid points the hip cannot reach.
    pub infeasible: usize,
}

/// One terrain of the sweep for one preset.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Row {
    /// `"slope"` or `"stairs"` (0 is level ground in both).
    pub kind: &'static str,
    /// The angle (rad) or the rise (m).
    pub value: f64,
    /// Hip height planned with (m).
    pub hip_height: f64,
    /// How much below the preset's hip height that is (m); 0 when the
    /// preset's reaches.
    pub hip_lowered: f64,
    pub best: Best,
    /// Where the best point's swing hits a stair: the smallest apex lift
    /// that clears every stair, and the best point with it.
    pub clearing_lift: Option<f64>,
    pub cleared: Option<Best>,
}

/// The sweep of one preset.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PresetSweep {
    pub preset: &'static str,
    /// The preset's own apex lift (m).
    pub apex_lift: f64,
    pub rows: Vec<Row>,
}

/// Both presets over [`ANGLES`] and [`RISES`], on the grid of `resolution`.
pub fn terrain_sweep(resolution: f64) -> Result<Vec<PresetSweep>> {
    [Preset::PaperFig7, Preset::PaperFig8]
        .into_iter()
        .map(|preset| preset_sweep(preset, resolution))
        .collect()
}

fn preset_sweep(preset: Preset, resolution: f64) -> Result<PresetSweep> {
    let robot = Robot::default();
    let gait = preset.gait();
    let offset = Terrain::default_riser_offset(&robot.foot, gait.step_length);
    let terrains = ANGLES
        .iter()
        .map(|&angle| ("slope", angle, Terrain::Slope { angle }))
        .chain(RISES.iter().map(|&rise| {
            (
                "stairs",
                rise,
                Terrain::Stairs {
                    rise,
                    riser_offset: offset,
                },
            )
        }));
    let mut rows = Vec::new();
    for (kind, value, terrain) in terrains {
        let (hip_height, best) = reachable_best(robot, gait, terrain, resolution)?;
        let at = |g: Gait| Model::on(robot, g, Sampling::default(), terrain);
        let mut row = Row {
            kind,
            value,
            hip_height,
            hip_lowered: gait.hip_height - hip_height,
            best,
            clearing_lift: None,
            cleared: None,
        };
        if row.best.collides {
            let lowered = Gait { hip_height, ..gait };
            // Whole centimetres from the preset's lift up.
            let first = (gait.apex_lift * 100.0).round() as i64;
            let lift = (first..=(MAX_LIFT * 100.0).round() as i64)
                .map(|cm| cm as f64 / 100.0)
                .find_map(|apex_lift| {
                    let m = at(Gait {
                        apex_lift,
                        ..lowered
                    })
                    .ok()?;
                    let c = Stage::new(&m).terrain_clearance();
                    c.is_some_and(|c| c >= -COLLISION_TOLERANCE)
                        .then_some(apex_lift)
                });
            if let Some(apex_lift) = lift {
                let m = at(Gait {
                    apex_lift,
                    ..lowered
                })?;
                row.clearing_lift = Some(apex_lift);
                row.cleared = Some(best_of(&m, resolution)?);
            }
        }
        rows.push(row);
    }
    Ok(PresetSweep {
        preset: match preset {
            Preset::PaperFig7 => "paper-fig7",
            Preset::PaperFig8 => "paper-fig8",
        },
        apex_lift: gait.apex_lift,
        rows,
    })
}

/// The best point at the preset's hip height, or at the first hip height
/// 25 mm lower that reaches a grid point.
fn reachable_best(
    robot: Robot,
    gait: Gait,
    terrain: Terrain,
    resolution: f64,
) -> Result<(f64, Best)> {
    let mut hip_height = gait.hip_height;
    loop {
        let m = Model::on(
            robot,
            Gait { hip_height, ..gait },
            Sampling::default(),
            terrain,
        )?;
        match best_of(&m, resolution) {
            Err(Error::NoFeasiblePoint { .. }) if hip_height > 0.3 => hip_height -= HIP_STEP,
            other => return other.map(|b| (hip_height, b)),
        }
    }
}

fn best_of(model: &Model, resolution: f64) -> Result<Best> {
    let p = plan(model, &Grid::paper(model, resolution), false, false)?;
    let m = &p.margin;
    Ok(Best {
        margin: m.min,
        x_sd: p.hip.x_sd,
        x_ed: p.hip.x_ed,
        friction: m.friction_required,
        clearance: m.terrain_clearance,
        collides: m.warnings.iter().any(|w| w.code == "terrain_collision"),
        infeasible: p.search.infeasible,
    })
}
