//! Wire types of docs/api.md `design` and their conversion into a
//! validated [`Problem`]; the protobuf messages convert into the same DTO,
//! so both encodings share one validation path.

use super::call::Call;
use super::proto::pb;
use super::{GaitInput, Inputs, LateralInput, RobotInput, SamplingInput, TerrainInput};
use crate::model::error::{Error, Result};
use crate::plan::design::{self, Design, HipSearch, JointLimit, Objective, Problem};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LimitInput {
    /// N·m, ≥ 0
    pub torque: Option<f64>,
    /// rad/s, ≥ 0
    pub velocity: Option<f64>,
}

#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct HipSearchInput {
    /// Grid resolution (m) (docs/model.md §8).
    pub resolution: Option<f64>,
    /// Optimise each candidate's hip with this many extra knots per phase
    /// (docs/model.md §9).
    pub knots_per_phase: Option<u64>,
}

/// `POST /v1/design`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DesignRequest {
    pub preset: Option<String>,
    pub robot: Option<RobotInput>,
    pub gait: Option<GaitInput>,
    pub sampling: Option<SamplingInput>,
    /// `[from, to, step]` by gait field name.
    pub ranges: Option<BTreeMap<String, [f64; 3]>>,
    /// By joint: `hip`, `knee`, `ankle`, with `lateral` also `hip_yaw`,
    /// `hip_roll`, `ankle_roll` (both legs).
    pub limits: Option<BTreeMap<String, LimitInput>>,
    /// m
    pub min_margin: Option<f64>,
    /// m, least swing-foot dip height
    pub min_clearance: Option<f64>,
    pub objectives: Option<Vec<String>>,
    pub hip_search: Option<HipSearchInput>,
    /// The ground every candidate walks on (docs/api.md "Terrain").
    pub terrain: Option<TerrainInput>,
    /// The lateral plane: every candidate planned and scored in 3-D
    /// (docs/api.md "The lateral plane").
    pub lateral: Option<LateralInput>,
}

fn finite(v: Option<f64>, field: &str) -> Result<Option<f64>> {
    match v {
        Some(x) if !x.is_finite() => Err(Error::field(
            field,
            format!("must be a finite number, got {x}"),
        )),
        v => Ok(v),
    }
}

impl DesignRequest {
    pub fn inputs(&self) -> Inputs<'_> {
        Inputs {
            preset: self.preset.as_deref(),
            robot: self.robot.as_ref(),
            gait: self.gait.as_ref(),
            sampling: self.sampling.as_ref(),
            terrain: self.terrain.as_ref(),
        }
    }

    /// The planner job of this request: the validated design problem.
    pub fn job(&self) -> Result<Problem> {
        self.resolve()
    }

    /// The validated problem, its size bound checked.
    pub fn resolve(&self) -> Result<Problem> {
        let base = self.inputs().resolve()?;
        let lateral =
            super::resolve_lateral(&base, self.lateral.as_ref(), self.robot.as_ref(), None)?;
        let ranges = self.ranges.clone().unwrap_or_default();
        let mut axes = ranges
            .iter()
            .map(|(name, r)| design::parameter_axis(name, *r))
            .collect::<Result<Vec<_>>>()?;
        axes.sort_by_key(|(p, _)| design::PARAMETERS.iter().position(|q| q == p));
        let apex_follows = !ranges.contains_key("apex_time")
            && self.gait.as_ref().is_none_or(|g| g.apex_time.is_none());
        let mut limits = BTreeMap::new();
        for (joint, l) in self.limits.iter().flatten() {
            check_joint(joint, lateral.is_some())?;
            for (what, v) in [("torque", l.torque), ("velocity", l.velocity)] {
                if let Some(v) = v.filter(|v| !(v.is_finite() && *v >= 0.0)) {
                    return Err(Error::field(
                        format!("limits.{joint}.{what}"),
                        format!("must be a finite number >= 0, got {v}"),
                    ));
                }
            }
            limits.insert(
                joint.clone(),
                JointLimit {
                    torque: l.torque,
                    velocity: l.velocity,
                },
            );
        }
        let objectives = match &self.objectives {
            None => design::default_objectives(&limits, lateral.is_some()),
            Some(names) => {
                if names.is_empty() {
                    return Err(Error::field(
                        "objectives",
                        "must name at least one objective",
                    ));
                }
                let mut out: Vec<Objective> = Vec::new();
                for (i, name) in names.iter().enumerate() {
                    let field = format!("objectives[{i}]");
                    let o = Objective::parse(name, &field, lateral.is_some())?;
                    if out.contains(&o) {
                        return Err(Error::field(field, format!("{name:?} is named twice")));
                    }
                    out.push(o);
                }
                out
            }
        };
        let h = self.hip_search.clone().unwrap_or_default();
        let hip_search = match (h.resolution, h.knots_per_phase) {
            (Some(_), Some(_)) => {
                return Err(Error::field(
                    "hip_search",
                    "give either resolution (grid) or knots_per_phase (optimise), not both",
                ))
            }
            (None, Some(m)) => {
                let max = crate::plan::optimise::MAX_KNOTS_PER_PHASE;
                let m = usize::try_from(m)
                    .ok()
                    .filter(|&m| m <= max)
                    .ok_or_else(|| {
                        Error::field(
                            "hip_search.knots_per_phase",
                            format!("must be at most {max}, got {m}"),
                        )
                    })?;
                HipSearch::Optimise { knots_per_phase: m }
            }
            (r, None) => {
                let r = r.unwrap_or(design::DEFAULT_RESOLUTION);
                if !(r.is_finite() && r > 0.0) {
                    return Err(Error::field(
                        "hip_search.resolution",
                        format!("must be a finite number > 0, got {r}"),
                    ));
                }
                HipSearch::Grid { resolution: r }
            }
        };
        let problem = Problem {
            base,
            apex_follows,
            axes,
            hip_search,
            limits,
            min_margin: finite(self.min_margin, "min_margin")?,
            min_clearance: finite(self.min_clearance, "min_clearance")?,
            objectives,
            lateral,
        };
        problem.check_size()?;
        Ok(problem)
    }
}

/// A limit's joint: one of [`design::JOINTS`], or with the lateral plane
/// one of [`design::LATERAL_JOINTS`]; a side-prefixed name (as the 3-D
/// report's actuators are keyed) is pointed to the joint of both legs.
fn check_joint(joint: &str, lateral: bool) -> Result<()> {
    let field = format!("limits.{joint}");
    if design::JOINTS.contains(&joint) || (lateral && design::LATERAL_JOINTS.contains(&joint)) {
        return Ok(());
    }
    if design::LATERAL_JOINTS.contains(&joint) {
        return Err(Error::field(
            field,
            format!("{joint:?} is a joint of the lateral plane: add \"lateral\": {{}}"),
        ));
    }
    let side = ["left_", "right_"]
        .iter()
        .find_map(|p| joint.strip_prefix(p))
        .filter(|j| design::JOINTS.contains(j) || design::LATERAL_JOINTS.contains(j));
    let reason = match side {
        Some(j) => format!(
            "a limit holds for both legs (a steady period's legs swap roles each step): \
             name the joint {j:?}"
        ),
        None if lateral => format!(
            "unknown joint {joint:?}; use \"hip\", \"knee\", \"ankle\", \"hip_yaw\", \
             \"hip_roll\" or \"ankle_roll\""
        ),
        None => format!("unknown joint {joint:?}; use \"hip\", \"knee\" or \"ankle\""),
    };
    Err(Error::field(field, reason))
}

impl Call for DesignRequest {
    const OP: &'static str = "design";
    type Proto = pb::DesignRequest;
    type Output = Design;
    type ProtoOutput = pb::DesignResponse;
    type Job = Problem;

    fn from_proto(msg: pb::DesignRequest) -> Result<Self> {
        msg.try_into()
    }

    fn job(&self) -> Result<Problem> {
        DesignRequest::job(self)
    }
}

impl TryFrom<pb::DesignRequest> for DesignRequest {
    type Error = Error;

    fn try_from(m: pb::DesignRequest) -> Result<Self> {
        let mut ranges = BTreeMap::new();
        for (name, r) in m.ranges {
            let r = match r.bounds[..] {
                [from, to, step] => [from, to, step],
                _ => {
                    return Err(Error::field(
                        format!("ranges.{name}"),
                        format!(
                            "must be three numbers [from, to, step], got {}",
                            r.bounds.len()
                        ),
                    ))
                }
            };
            ranges.insert(name, r);
        }
        let limits: BTreeMap<String, LimitInput> = m
            .limits
            .into_iter()
            .map(|(joint, l)| {
                (
                    joint,
                    LimitInput {
                        torque: l.torque,
                        velocity: l.velocity,
                    },
                )
            })
            .collect();
        Ok(DesignRequest {
            preset: m.preset,
            robot: m.robot.map(Into::into),
            gait: m.gait.map(TryInto::try_into).transpose()?,
            sampling: m.sampling.map(Into::into),
            ranges: (!ranges.is_empty()).then_some(ranges),
            limits: (!limits.is_empty()).then_some(limits),
            min_margin: m.min_margin,
            min_clearance: m.min_clearance,
            objectives: (!m.objectives.is_empty()).then_some(m.objectives),
            hip_search: m.hip_search.map(|h| HipSearchInput {
                resolution: h.resolution,
                knots_per_phase: h.knots_per_phase,
            }),
            terrain: m.terrain.map(Into::into),
            lateral: m.lateral.map(Into::into),
        })
    }
}

impl From<&design::Candidate> for pb::DesignCandidate {
    fn from(c: &design::Candidate) -> Self {
        pb::DesignCandidate {
            index: Some(c.index as u64),
            gait: c.gait.clone().into_iter().collect(),
            hip: Some(pb::DesignHip {
                x_sd: Some(c.hip.x_sd),
                x_ed: Some(c.hip.x_ed),
                knots: c
                    .hip
                    .knots
                    .iter()
                    .flatten()
                    .map(|&[t, x]| pb::Knot {
                        t: Some(t),
                        x: Some(x),
                    })
                    .collect(),
                y_s: c.hip.y_s,
                y_e: c.hip.y_e,
                y_knots: c
                    .hip
                    .y_knots
                    .iter()
                    .flatten()
                    .map(|&[t, y]| pb::LateralKnot {
                        t: Some(t),
                        y: Some(y),
                    })
                    .collect(),
            }),
            margin: Some(c.margin),
            sagittal_min: c.sagittal_min,
            lateral_min: c.lateral_min,
            peaks: c.peaks.clone().into_iter().collect(),
            swing_clearance: c.swing_clearance,
            terrain_clearance: c.terrain_clearance,
            friction_required: Some(c.friction_required),
        }
    }
}

impl From<&Design> for pb::DesignResponse {
    fn from(d: &Design) -> Self {
        let n = |v: usize| Some(v as u64);
        pb::DesignResponse {
            objectives: d.objectives.clone(),
            front: d.front.iter().map(Into::into).collect(),
            recommended: d.recommended.as_ref().map(Into::into),
            counts: Some(pb::DesignCounts {
                candidates: n(d.counts.candidates),
                infeasible: n(d.counts.infeasible),
                invalid: n(d.counts.invalid),
                rejected: d
                    .counts
                    .rejected
                    .iter()
                    .map(|(k, &v)| (k.clone(), v as u64))
                    .collect(),
                evaluated: n(d.counts.evaluated),
            }),
        }
    }
}
