//! Wire types of docs/api.md and their conversion into the validated model.
//!
//! Every field is optional; values resolve as defaults → `preset` →
//! explicit fields, with `apex_time` defaulting last to
//! `(step_period + double_support)/2`. Decoding errors name the offending
//! field by its request path. No planning happens here: a request becomes a
//! planner job (`crate::plan::job`), and the `*_json` helpers only chain the
//! two for tools and tests.

use crate::model::error::{Error, Result};
use crate::model::lateral::{InertiaOverrides, Lateral, LateralKnots, LateralSpec, LinkOverrides};
use crate::model::terrain::Terrain;
use crate::model::{
    Foot, FootModel, Gait, HipKnots, Link, Model, Preset, Robot, Sampling, StrideEnds,
};
use crate::plan::search::Grid;
use crate::plan::spatial::{LateralHip, LateralSearch};
use crate::plan::{EvaluateJob, Job, LateralPlanJob, OptimiseJob, Output, PlanCallJob, PlanJob};
use serde::{de::DeserializeOwned, Deserialize, Serialize};

pub mod call;
pub mod design;
pub(crate) mod failure;
pub mod proto;
pub mod replan;
mod strict_json;

#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LinkInput {
    pub length: Option<f64>,
    pub mass: Option<f64>,
    pub inertia: Option<f64>,
    pub com_ratio: Option<f64>,
    /// kg·m² about the link's own x axis (docs/api.md "The lateral plane")
    pub inertia_roll: Option<f64>,
    /// kg·m² about the link's own z axis
    pub inertia_yaw: Option<f64>,
}

#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FootInput {
    pub mass: Option<f64>,
    pub inertia: Option<f64>,
    pub ankle_height: Option<f64>,
    pub heel_length: Option<f64>,
    pub toe_length: Option<f64>,
    pub com_along: Option<f64>,
    pub com_below: Option<f64>,
    /// kg·m² about the foot's own x axis (docs/api.md "The lateral plane")
    pub inertia_roll: Option<f64>,
    /// kg·m² about the foot's own z axis
    pub inertia_yaw: Option<f64>,
}

#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RobotInput {
    pub trunk: Option<LinkInput>,
    pub thigh: Option<LinkInput>,
    pub shin: Option<LinkInput>,
    pub foot: Option<FootInput>,
    pub gravity: Option<f64>,
    /// The robot as URDF; the fields above override what it gives.
    pub urdf: Option<crate::model::urdf::UrdfInput>,
}

#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct GaitInput {
    pub step_length: Option<f64>,
    pub step_period: Option<f64>,
    pub double_support: Option<f64>,
    pub apex_time: Option<f64>,
    pub apex_x: Option<f64>,
    pub apex_lift: Option<f64>,
    pub toe_off_angle: Option<f64>,
    pub heel_strike_angle: Option<f64>,
    pub hip_height: Option<f64>,
    pub trunk_angle: Option<f64>,
    pub heel_off_delay: Option<f64>,
    pub foot_model: Option<FootModel>,
    pub stride_ends: Option<StrideEnds>,
}

#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SamplingInput {
    pub dt: Option<f64>,
    pub contact_tolerance: Option<f64>,
}

#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct HipInput {
    pub x_sd: Option<f64>,
    pub x_ed: Option<f64>,
    /// Lateral knots (m), only with `lateral` (docs/api.md "The lateral plane").
    pub y_s: Option<f64>,
    pub y_e: Option<f64>,
}

/// `lateral` (docs/api.md "The lateral plane"): its presence switches the
/// model to 3-D; every width is optional.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LateralInput {
    /// m between the hip joints, default 0.2
    pub hip_width: Option<f64>,
    /// m, sole width, default 0.1
    pub foot_width: Option<f64>,
    /// m between the ankles, default `hip_width`, at least `foot_width`
    pub step_width: Option<f64>,
}

/// The lateral plane of a request and its validation (docs/api.md "The
/// lateral plane"): the widths, the inertia overrides (checked even without
/// `lateral`), level ground only, and lateral knots only with `lateral`.
fn resolve_lateral(
    model: &Model,
    lateral: Option<&LateralInput>,
    robot: Option<&RobotInput>,
    hip: Option<&HipInput>,
) -> Result<Option<Lateral>> {
    resolve_lateral_at(model, lateral, robot, hip, "hip")
}

/// [`resolve_lateral`] with the lateral knots in the object `at` (`hip`,
/// or `start` for `optimise`).
fn resolve_lateral_at(
    model: &Model,
    lateral: Option<&LateralInput>,
    robot: Option<&RobotInput>,
    hip: Option<&HipInput>,
    at: &str,
) -> Result<Option<Lateral>> {
    let overrides = inertia_overrides(robot);
    crate::model::lateral::resolve_inertias(&model.robot, overrides)?;
    let Some(l) = lateral else {
        if let Some(h) = hip {
            for (v, name) in [(h.y_s, "y_s"), (h.y_e, "y_e")] {
                if v.is_some() {
                    return Err(Error::field(
                        format!("{at}.{name}"),
                        "lateral hip knots need the lateral plane: add \"lateral\": {}",
                    ));
                }
            }
        }
        return Ok(None);
    };
    let spec = LateralSpec {
        hip_width: l.hip_width,
        foot_width: l.foot_width,
        step_width: l.step_width,
    };
    Lateral::new(&model.robot, spec, overrides).map(Some)
}

/// The lateral knots of `hip`, each defaulting as docs/model.md §11 says.
fn lateral_knots(lateral: &Lateral, hip: Option<&HipInput>) -> Result<LateralKnots> {
    lateral_knots_at(lateral, hip, "hip")
}

/// [`lateral_knots`] of the object `at`.
fn lateral_knots_at(lateral: &Lateral, hip: Option<&HipInput>, at: &str) -> Result<LateralKnots> {
    let d = lateral.default_knots();
    let knots = LateralKnots {
        y_s: hip.and_then(|h| h.y_s).unwrap_or(d.y_s),
        y_e: hip.and_then(|h| h.y_e).unwrap_or(d.y_e),
    };
    knots.validate([&format!("{at}.y_s"), &format!("{at}.y_e")])?;
    Ok(knots)
}

fn inertia_overrides(robot: Option<&RobotInput>) -> LinkOverrides {
    let link = |l: Option<&LinkInput>| InertiaOverrides {
        roll: l.and_then(|l| l.inertia_roll),
        yaw: l.and_then(|l| l.inertia_yaw),
    };
    let r = robot.cloned().unwrap_or_default();
    LinkOverrides {
        trunk: link(r.trunk.as_ref()),
        thigh: link(r.thigh.as_ref()),
        shin: link(r.shin.as_ref()),
        foot: InertiaOverrides {
            roll: r.foot.as_ref().and_then(|f| f.inertia_roll),
            yaw: r.foot.as_ref().and_then(|f| f.inertia_yaw),
        },
    }
}

/// `terrain` (docs/api.md "Terrain"): `kind` is `"level"` (the default),
/// `"slope"` with `angle`, or `"stairs"` with `rise` and an optional
/// `riser_offset`; a field of another kind is refused by name.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TerrainInput {
    pub kind: Option<String>,
    /// rad, `|angle| ≤ 0.35`, positive uphill (slope)
    pub angle: Option<f64>,
    /// m per step, `|rise| ≤ 0.3`, positive up (stairs)
    pub rise: Option<f64>,
    /// m from a foothold to the next riser (stairs)
    pub riser_offset: Option<f64>,
}

impl TerrainInput {
    /// The terrain this input names, before the checks that need the robot
    /// and gait (docs/model.md §10); `riser_offset` defaults on `foot` and
    /// `step_length`.
    pub fn resolve(&self, foot: &Foot, step_length: f64) -> Result<Terrain> {
        let kind = self.kind.as_deref().unwrap_or("level");
        let refuse = |given: bool, name: &str| {
            if given {
                Err(Error::field(
                    format!("terrain.{name}"),
                    format!("does not belong to a terrain of kind {kind:?}"),
                ))
            } else {
                Ok(())
            }
        };
        let need = |v: Option<f64>, name: &str| {
            v.ok_or_else(|| {
                Error::field(
                    format!("terrain.{name}"),
                    format!("is required for a terrain of kind {kind:?}"),
                )
            })
        };
        match kind {
            "level" => {
                refuse(self.angle.is_some(), "angle")?;
                refuse(self.rise.is_some(), "rise")?;
                refuse(self.riser_offset.is_some(), "riser_offset")?;
                Ok(Terrain::Level)
            }
            "slope" => {
                refuse(self.rise.is_some(), "rise")?;
                refuse(self.riser_offset.is_some(), "riser_offset")?;
                Ok(Terrain::Slope {
                    angle: need(self.angle, "angle")?,
                })
            }
            "stairs" => {
                refuse(self.angle.is_some(), "angle")?;
                Ok(Terrain::Stairs {
                    rise: need(self.rise, "rise")?,
                    riser_offset: self
                        .riser_offset
                        .unwrap_or_else(|| Terrain::default_riser_offset(foot, step_length)),
                })
            }
            other => Err(Error::field(
                "terrain.kind",
                format!("unknown terrain {other:?}; use \"level\", \"slope\" or \"stairs\""),
            )),
        }
    }
}

#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct OutputInput {
    pub series: Option<bool>,
}

/// One footstep of a footstep walk (docs/api.md `footsteps`).
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FootstepInput {
    /// `"left"` or `"right"`.
    pub side: Option<String>,
    pub x: Option<f64>,
    pub y: Option<f64>,
    pub z: Option<f64>,
    pub yaw: Option<f64>,
    pub gait: Option<FootstepGaitInput>,
}

/// The gait fields of the step that lands on a footstep.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FootstepGaitInput {
    /// Refused: the footsteps give the stride.
    pub step_length: Option<f64>,
    pub step_period: Option<f64>,
    pub double_support: Option<f64>,
    pub apex_time: Option<f64>,
    pub apex_x: Option<f64>,
    pub apex_lift: Option<f64>,
    pub toe_off_angle: Option<f64>,
    pub heel_strike_angle: Option<f64>,
    pub heel_off_delay: Option<f64>,
}

/// The checked footstep plan of a request with `footsteps`, which must
/// carry `lateral` and no `steps` (docs/api.md `footsteps`).
fn resolve_footsteps(
    model: &Model,
    footsteps: Option<&[FootstepInput]>,
    steps: Option<i64>,
    lateral: Option<&Lateral>,
) -> Result<Option<crate::model::footsteps::Footsteps>> {
    use crate::model::error::Leg;
    use crate::model::footsteps::{FootstepSpec, Footsteps, StepGait, MAX_FOOTSTEPS};
    let Some(list) = footsteps else {
        return Ok(None);
    };
    if steps.is_some() {
        return Err(Error::field(
            "footsteps",
            "give steps or footsteps, not both (steps: N is a straight footstep list)",
        ));
    }
    let Some(lateral) = lateral else {
        return Err(Error::field(
            "footsteps",
            "is a 3-D walk: give lateral too (\"lateral\": {} for the defaults)",
        ));
    };
    if list.len() > MAX_FOOTSTEPS {
        return Err(Error::field(
            "footsteps",
            format!(
                "must hold at most {MAX_FOOTSTEPS} footsteps, got {}",
                list.len()
            ),
        ));
    }
    let specs = list
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let need = |v: Option<f64>, name: &str| {
                v.ok_or_else(|| Error::field(format!("footsteps[{i}].{name}"), "is required"))
            };
            let side = match f.side.as_deref() {
                Some("left") => Leg::Left,
                Some("right") => Leg::Right,
                other => {
                    return Err(Error::field(
                        format!("footsteps[{i}].side"),
                        format!("must be \"left\" or \"right\", got {other:?}"),
                    ))
                }
            };
            let g = f.gait.clone().unwrap_or_default();
            if g.step_length.is_some() {
                return Err(Error::field(
                    format!("footsteps[{i}].gait.step_length"),
                    "is not a footstep's: the footsteps give each stride's length",
                ));
            }
            Ok(FootstepSpec {
                side,
                x: need(f.x, "x")?,
                y: need(f.y, "y")?,
                z: f.z.unwrap_or(0.0),
                yaw: f.yaw.unwrap_or(0.0),
                gait: StepGait {
                    step_period: g.step_period,
                    double_support: g.double_support,
                    apex_time: g.apex_time,
                    apex_x: g.apex_x,
                    apex_lift: g.apex_lift,
                    toe_off_angle: g.toe_off_angle,
                    heel_strike_angle: g.heel_strike_angle,
                    heel_off_delay: g.heel_off_delay,
                },
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let plan = Footsteps::new(model, &specs)?;
    // The geometry (overlapping soles, swings, turns) before any planning.
    crate::plan::footsteps::FootstepWalk::feet(model, lateral, plan.clone())?;
    Ok(Some(plan))
}

/// The inputs every call shares (docs/api.md *Inputs*).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Inputs<'a> {
    pub preset: Option<&'a str>,
    pub robot: Option<&'a RobotInput>,
    pub gait: Option<&'a GaitInput>,
    pub sampling: Option<&'a SamplingInput>,
    pub terrain: Option<&'a TerrainInput>,
}

/// The shared inputs and the `output.series` switch of a request type.
macro_rules! shared_inputs {
    ($($request:ty),*) => {$(
        impl $request {
            pub fn inputs(&self) -> Inputs<'_> {
                Inputs {
                    preset: self.preset.as_deref(),
                    robot: self.robot.as_ref(),
                    gait: self.gait.as_ref(),
                    sampling: self.sampling.as_ref(),
                    terrain: self.terrain.as_ref(),
                }
            }

            pub fn series(&self) -> bool {
                self.output.as_ref().and_then(|o| o.series).unwrap_or(false)
            }
        }
    )*};
}

shared_inputs!(EvaluateRequest, PlanRequest, OptimiseRequest);

/// `POST /v1/evaluate`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct EvaluateRequest {
    pub preset: Option<String>,
    pub robot: Option<RobotInput>,
    pub gait: Option<GaitInput>,
    pub sampling: Option<SamplingInput>,
    /// The ground walked on (docs/api.md "Terrain"); level by default.
    pub terrain: Option<TerrainInput>,
    pub hip: Option<HipInput>,
    pub output: Option<OutputInput>,
    /// Also plan a whole walk of this many steady steps (docs/api.md `steps`).
    pub steps: Option<i64>,
    /// The lateral plane (docs/api.md "The lateral plane"): 3-D when given.
    pub lateral: Option<LateralInput>,
    /// A footstep walk instead of `steps` (docs/api.md `footsteps`).
    pub footsteps: Option<Vec<FootstepInput>>,
}

impl EvaluateRequest {
    /// The validated model and hip knots of this request (the lateral plane
    /// checked too).
    pub fn resolve(&self) -> Result<(Model, HipKnots)> {
        self.resolve_spatial().map(|(model, hip, _)| (model, hip))
    }

    /// The validated model, hip knots, and the lateral plane with its knots
    /// when `lateral` is given.
    pub fn resolve_spatial(&self) -> Result<(Model, HipKnots, Option<LateralHip>)> {
        let model = self.inputs().resolve()?;
        let hip = self
            .hip
            .as_ref()
            .ok_or_else(|| Error::field("hip", "is required: {\"x_sd\": .., \"x_ed\": ..}"))?;
        let need = |v: Option<f64>, name: &str| v.ok_or_else(|| Error::field(name, "is required"));
        let knots = HipKnots {
            x_sd: need(hip.x_sd, "hip.x_sd")?,
            x_ed: need(hip.x_ed, "hip.x_ed")?,
        };
        crate::plan::evaluate::validate_hip(knots)?;
        let lateral = resolve_lateral(
            &model,
            self.lateral.as_ref(),
            self.robot.as_ref(),
            self.hip.as_ref(),
        )?
        .map(|l| lateral_knots(&l, self.hip.as_ref()).map(|k| (l, k)))
        .transpose()?;
        Ok((model, knots, lateral))
    }

    /// The planner job of this request.
    pub fn job(&self) -> Result<EvaluateJob> {
        let (model, hip, lateral) = self.resolve_spatial()?;
        Ok(EvaluateJob {
            model,
            hip,
            output: output(self.series(), self.steps)?,
            footsteps: resolve_footsteps(
                &model,
                self.footsteps.as_deref(),
                self.steps,
                lateral.as_ref().map(|l| &l.0),
            )?,
            lateral,
        })
    }
}

/// `output.series` and `steps`, checked (docs/api.md: 1 to 1000 steps).
fn output(series: bool, steps: Option<i64>) -> Result<Output> {
    Ok(Output {
        series,
        steps: steps.map(crate::plan::walk::validate_steps).transpose()?,
    })
}

#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SearchInput {
    pub resolution: Option<f64>,
    pub x_sd: Option<[f64; 2]>,
    pub x_ed: Option<[f64; 2]>,
    pub map: Option<bool>,
    /// `[from, to, step]` (s): search `gait.heel_off_delay` too.
    pub heel_off_delay: Option<[f64; 3]>,
    /// Lateral ranges (m) of the decoupled plan's stage 2, default
    /// `[−W/2, W/2]` each (docs/api.md "The lateral plane").
    pub y_s: Option<[f64; 2]>,
    pub y_e: Option<[f64; 2]>,
}

/// `POST /v1/plan`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PlanRequest {
    pub preset: Option<String>,
    pub robot: Option<RobotInput>,
    pub gait: Option<GaitInput>,
    pub sampling: Option<SamplingInput>,
    /// The ground walked on (docs/api.md "Terrain"); level by default.
    pub terrain: Option<TerrainInput>,
    pub search: Option<SearchInput>,
    pub output: Option<OutputInput>,
    /// Also plan a whole walk at the best point (docs/api.md `steps`).
    pub steps: Option<i64>,
    /// The lateral plane: plan in 3-D (docs/api.md "The lateral plane").
    pub lateral: Option<LateralInput>,
    /// Stage 1's fixed lateral knots `y_s`, `y_e` (only with `lateral`).
    pub hip: Option<HipInput>,
}

/// Default grid resolution of `plan` (m) (docs/model.md §8).
pub const DEFAULT_RESOLUTION: f64 = 0.005;

impl PlanRequest {
    pub fn map(&self) -> bool {
        self.search.as_ref().and_then(|s| s.map).unwrap_or(false)
    }

    /// The heel-off delays to search, if asked for.
    pub fn delays(&self, model: &Model) -> Result<Option<Vec<f64>>> {
        self.search
            .as_ref()
            .and_then(|s| s.heel_off_delay)
            .map(|r| crate::plan::search::delay_axis(r, model))
            .transpose()
    }

    /// The validated model and grid (ranges default to the paper's box).
    pub fn resolve(&self) -> Result<(Model, Grid)> {
        let model = self.inputs().resolve()?;
        let s = self.search.clone().unwrap_or_default();
        let mut grid = Grid::paper(&model, s.resolution.unwrap_or(DEFAULT_RESOLUTION));
        if let Some(r) = s.x_sd {
            grid.x_sd = r;
        }
        if let Some(r) = s.x_ed {
            grid.x_ed = r;
        }
        grid.axes()?;
        self.lateral_search(&model)?;
        Ok((model, grid))
    }

    /// The sagittal planner job of this request (the sagittal figures use
    /// it); with `lateral` see [`Self::call_job`], which every transport,
    /// the exports and the 3-D figures run.
    pub fn job(&self) -> Result<PlanJob> {
        match self.call_job()? {
            PlanCallJob::Sagittal(job) => Ok(job),
            PlanCallJob::Lateral(_) => Err(Error::field(
                "lateral",
                "this answer is the sagittal plan; omit lateral, or ask for the 3-D plan",
            )),
        }
    }

    /// The planner job of this request: sagittal, or the decoupled 3-D
    /// plan with `lateral`.
    pub fn call_job(&self) -> Result<PlanCallJob> {
        let (model, grid) = self.resolve()?;
        let delays = self.delays(&model)?;
        let output = output(self.series(), self.steps)?;
        Ok(match self.lateral_search(&model)? {
            Some(search) => PlanCallJob::Lateral(LateralPlanJob {
                model,
                grid,
                search,
                delays,
                map: self.map(),
                output,
            }),
            None => PlanCallJob::Sagittal(PlanJob {
                model,
                grid,
                delays,
                map: self.map(),
                output,
            }),
        })
    }

    /// The decoupled plan's lateral plane, fixed knots and ranges; `hip`
    /// holds only the lateral knots here.
    fn lateral_search(&self, model: &Model) -> Result<Option<LateralSearch>> {
        if let Some(h) = &self.hip {
            for (v, name) in [(h.x_sd, "hip.x_sd"), (h.x_ed, "hip.x_ed")] {
                if v.is_some() {
                    return Err(Error::field(
                        name,
                        "plan searches x_sd and x_ed (search.x_sd, search.x_ed); its hip \
                         holds the fixed lateral knots y_s, y_e only",
                    ));
                }
            }
        }
        let search = self.search.clone().unwrap_or_default();
        let Some(lateral) = resolve_lateral(
            model,
            self.lateral.as_ref(),
            self.robot.as_ref(),
            self.hip.as_ref(),
        )?
        else {
            for (v, name) in [(search.y_s, "search.y_s"), (search.y_e, "search.y_e")] {
                if v.is_some() {
                    return Err(Error::field(name, "lateral ranges need \"lateral\""));
                }
            }
            return Ok(None);
        };
        let knots = lateral_knots(&lateral, self.hip.as_ref())?;
        let b = lateral.search_box();
        let out = LateralSearch {
            lateral,
            knots,
            y_s: search.y_s.unwrap_or(b),
            y_e: search.y_e.unwrap_or(b),
        };
        out.axes(
            self.search
                .as_ref()
                .and_then(|s| s.resolution)
                .unwrap_or(DEFAULT_RESOLUTION),
        )?;
        Ok(Some(out))
    }
}

/// Decodes a JSON `plan` request and runs its sagittal job.
pub fn plan_json(body: &[u8]) -> Result<crate::plan::search::Plan> {
    decode_json::<PlanRequest>(body)?.job()?.run()
}

/// Decodes a JSON `plan` request and runs its job, sagittal or 3-D.
pub fn plan_answer_json(body: &[u8]) -> Result<crate::plan::PlanAnswer> {
    decode_json::<PlanRequest>(body)?.call_job()?.run()
}

/// `POST /v1/optimise`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct OptimiseRequest {
    pub preset: Option<String>,
    pub robot: Option<RobotInput>,
    pub gait: Option<GaitInput>,
    pub sampling: Option<SamplingInput>,
    /// The ground walked on (docs/api.md "Terrain"); level by default.
    pub terrain: Option<TerrainInput>,
    pub start: Option<HipInput>,
    pub knots_per_phase: Option<u64>,
    pub smoothness_weight: Option<f64>,
    pub max_iterations: Option<u64>,
    pub tolerance: Option<f64>,
    pub output: Option<OutputInput>,
    /// Also plan a whole walk around the optimised hip (docs/api.md `steps`).
    pub steps: Option<i64>,
    /// The lateral plane: optimise the x and y knots together on the 3-D
    /// margin (docs/api.md "The lateral plane"); `start` may then carry
    /// `y_s`, `y_e`.
    pub lateral: Option<LateralInput>,
    /// A footstep walk instead of `steps`, its hip optimised on the whole
    /// walk's 3-D margin (docs/api.md `footsteps`).
    pub footsteps: Option<Vec<FootstepInput>>,
}

impl OptimiseRequest {
    /// The validated model and optimiser options.
    pub fn resolve(&self) -> Result<(Model, crate::plan::optimise::Options)> {
        self.resolve_spatial()
            .map(|(model, options, _)| (model, options))
    }

    /// The validated model, optimiser options, and the lateral plane with
    /// the start's lateral knots when `lateral` is given.
    pub fn resolve_spatial(
        &self,
    ) -> Result<(Model, crate::plan::optimise::Options, Option<LateralHip>)> {
        let model = self.inputs().resolve()?;
        let mut o = crate::plan::optimise::Options::default();
        let small = |v: u64, name: &str, max: usize| {
            usize::try_from(v)
                .ok()
                .filter(|&v| v <= max)
                .ok_or_else(|| Error::field(name, format!("must be at most {max}, got {v}")))
        };
        if let Some(m) = self.knots_per_phase {
            o.knots_per_phase = small(
                m,
                "knots_per_phase",
                crate::plan::optimise::MAX_KNOTS_PER_PHASE,
            )?;
        }
        if let Some(m) = self.max_iterations {
            o.max_iterations = small(m, "max_iterations", crate::plan::optimise::MAX_ITERATIONS)?;
        }
        set(&mut o.smoothness_weight, self.smoothness_weight);
        set(&mut o.tolerance, self.tolerance);
        if let Some(s) = &self.start {
            let need =
                |v: Option<f64>, name: &str| v.ok_or_else(|| Error::field(name, "is required"));
            o.start = Some(HipKnots {
                x_sd: need(s.x_sd, "start.x_sd")?,
                x_ed: need(s.x_ed, "start.x_ed")?,
            });
        }
        o.validate()?;
        let lateral = resolve_lateral_at(
            &model,
            self.lateral.as_ref(),
            self.robot.as_ref(),
            self.start.as_ref(),
            "start",
        )?
        .map(|l| lateral_knots_at(&l, self.start.as_ref(), "start").map(|k| (l, k)))
        .transpose()?;
        Ok((model, o, lateral))
    }

    /// The planner job of this request: sagittal, or the joint x and y
    /// optimisation with `lateral`.
    pub fn call_job(&self) -> Result<OptimiseJob> {
        let (model, options, lateral) = self.resolve_spatial()?;
        Ok(OptimiseJob {
            model,
            options,
            output: output(self.series(), self.steps)?,
            footsteps: resolve_footsteps(
                &model,
                self.footsteps.as_deref(),
                self.steps,
                lateral.as_ref().map(|l| &l.0),
            )?
            .map(optimised_footsteps)
            .transpose()?,
            lateral,
        })
    }
}

/// A footstep plan `optimise` (and `replan`) can take: at most
/// [`MAX_OPTIMISED_FOOTSTEPS`](crate::model::footsteps::MAX_OPTIMISED_FOOTSTEPS).
pub(crate) fn optimised_footsteps(
    plan: crate::model::footsteps::Footsteps,
) -> Result<crate::model::footsteps::Footsteps> {
    use crate::model::footsteps::MAX_OPTIMISED_FOOTSTEPS;
    let n = plan.last() + 1;
    if n > MAX_OPTIMISED_FOOTSTEPS {
        return Err(Error::field(
            "footsteps",
            format!(
                "optimise and replan take at most {MAX_OPTIMISED_FOOTSTEPS} footsteps (the whole \
                 walk's SQP grows faster than the walk; evaluate takes up to 1000), got {n}: \
                 plan the walk in pieces of at most {MAX_OPTIMISED_FOOTSTEPS}"
            ),
        ));
    }
    Ok(plan)
}

/// Decodes a JSON `optimise` request and runs its job.
pub fn optimise_json(body: &[u8]) -> Result<crate::plan::optimise::Optimised> {
    decode_json::<OptimiseRequest>(body)?.call_job()?.run()
}

fn set(slot: &mut f64, v: Option<f64>) {
    if let Some(v) = v {
        *slot = v;
    }
}

fn apply_link(l: &mut Link, i: Option<&LinkInput>) {
    if let Some(i) = i {
        set(&mut l.length, i.length);
        set(&mut l.mass, i.mass);
        set(&mut l.inertia, i.inertia);
        set(&mut l.com_ratio, i.com_ratio);
    }
}

fn apply_foot(f: &mut Foot, i: Option<&FootInput>) {
    if let Some(i) = i {
        set(&mut f.mass, i.mass);
        set(&mut f.inertia, i.inertia);
        set(&mut f.ankle_height, i.ankle_height);
        set(&mut f.heel_length, i.heel_length);
        set(&mut f.toe_length, i.toe_length);
        set(&mut f.com_along, i.com_along);
        set(&mut f.com_below, i.com_below);
    }
}

impl Inputs<'_> {
    /// Defaults, then the preset, then explicit fields; then validation.
    pub fn resolve(&self) -> Result<Model> {
        let mut gait = match self.preset {
            None => Gait::default(),
            Some(name) => Preset::parse(name)
                .ok_or_else(|| {
                    Error::field(
                        "preset",
                        format!("unknown preset {name:?}; use \"paper-fig7\" or \"paper-fig8\""),
                    )
                })?
                .gait(),
        };
        let mut robot = match self.robot.and_then(|r| r.urdf.as_ref()) {
            Some(u) => crate::model::urdf::robot(u)?,
            None => Robot::default(),
        };
        if let Some(r) = self.robot {
            apply_link(&mut robot.trunk, r.trunk.as_ref());
            apply_link(&mut robot.thigh, r.thigh.as_ref());
            apply_link(&mut robot.shin, r.shin.as_ref());
            apply_foot(&mut robot.foot, r.foot.as_ref());
            set(&mut robot.gravity, r.gravity);
        }
        let mut apex_time = None;
        if let Some(g) = self.gait {
            set(&mut gait.step_length, g.step_length);
            set(&mut gait.step_period, g.step_period);
            set(&mut gait.double_support, g.double_support);
            set(&mut gait.apex_x, g.apex_x);
            set(&mut gait.apex_lift, g.apex_lift);
            set(&mut gait.toe_off_angle, g.toe_off_angle);
            set(&mut gait.heel_strike_angle, g.heel_strike_angle);
            set(&mut gait.hip_height, g.hip_height);
            set(&mut gait.trunk_angle, g.trunk_angle);
            set(&mut gait.heel_off_delay, g.heel_off_delay);
            gait.foot_model = g.foot_model.unwrap_or(gait.foot_model);
            gait.stride_ends = g.stride_ends.unwrap_or(gait.stride_ends);
            apex_time = g.apex_time;
        }
        gait.apex_time = apex_time.unwrap_or(0.5 * (gait.step_period + gait.double_support));
        let mut sampling = Sampling::default();
        if let Some(s) = self.sampling {
            set(&mut sampling.dt, s.dt);
            set(&mut sampling.contact_tolerance, s.contact_tolerance);
        }
        let terrain = match self.terrain {
            None => Terrain::Level,
            Some(t) => t.resolve(&robot.foot, gait.step_length)?,
        };
        Model::on(robot, gait, sampling, terrain)
    }
}

/// Decodes a JSON request body: syntax errors (and numbers no double can
/// hold) are `invalid_json`; a wrong type, missing or unknown field is
/// `invalid_field` with its path. Parsing into a `Value` first keeps the two
/// apart: serde_json reports some type errors (an integer where an enum name
/// belongs) as syntax errors when deserialising directly.
pub fn decode_json<T: DeserializeOwned>(body: &[u8]) -> Result<T> {
    let value: serde_json::Value =
        serde_json::from_slice(body).map_err(|e| Error::InvalidJson {
            message: e.to_string(),
        })?;
    serde_path_to_error::deserialize::<_, T>(strict_json::Strict(value))
        .map_err(|e| Error::field(field_path(e.path()), e.into_inner().to_string()))
}

/// `robot.trunk.mass`, `search.x_sd[1]`; the root is empty and an empty
/// key is named `""`, so that every field at fault has a name.
fn field_path(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut out = String::new();
    for segment in path.iter() {
        match segment {
            Segment::Seq { index } => out.push_str(&format!("[{index}]")),
            Segment::Map { key } | Segment::Enum { variant: key } => {
                if !out.is_empty() {
                    out.push('.');
                }
                out.push_str(if key.is_empty() { "\"\"" } else { key });
            }
            Segment::Unknown => {
                if !out.is_empty() {
                    out.push('.');
                }
                out.push('?');
            }
        }
    }
    out
}

/// docs/api.md's error body: `{"error": {"code", "message", "field"}}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct ErrorBody {
    pub error: ErrorDetail,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct ErrorDetail {
    pub code: String,
    pub message: String,
    pub field: Option<String>,
}

impl From<&Error> for ErrorBody {
    fn from(e: &Error) -> Self {
        ErrorBody {
            error: ErrorDetail {
                code: e.code().to_string(),
                message: e.to_string(),
                field: e.field_name().filter(|f| !f.is_empty()).map(str::to_string),
            },
        }
    }
}

/// Decodes a JSON `evaluate` request and runs its job.
pub fn evaluate_json(body: &[u8]) -> Result<crate::plan::evaluate::Report> {
    decode_json::<EvaluateRequest>(body)?.job()?.run()
}
