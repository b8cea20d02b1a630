//! A planned motion taken out of gaitplan: the robot as MJCF or URDF, the
//! trajectory as a ROS 2 `JointTrajectory` or a CSV (docs/simulation.md), or
//! the whole walk as a ROS 2 recording in MCAP (docs/ros.md).
//!
//! Every sample is the planner's own [`Body`]: joint angles, rates and
//! accelerations are the exact jets of `docs/model.md §6`, the torques the
//! inverse dynamics of [`crate::motion::dynamics`], so a simulator replaying the
//! export sees the very motion whose margin was reported. With the lateral
//! plane (`docs/model.md §11`) a sample is a [`SpatialSample`]: the twelve
//! joints of the 6-DoF legs with the torques of
//! [`crate::motion::spatial_dynamics`].

mod cdr;
pub mod csv;
pub mod mjcf;
pub mod recording;
pub mod ros;
pub mod trajectory;
pub mod urdf;

use crate::api::{EvaluateRequest, OptimiseRequest, PlanRequest};
use crate::model::error::{Error, Result};
use crate::model::footsteps::Footstep;
use crate::model::jet::Jet;
use crate::model::lateral::Lateral;
use crate::model::Model;
use crate::motion::dynamics::{joint_torques, joint_torques_on, Body, LegTorques};
use crate::motion::hip::HipTrajectory;
use crate::motion::spatial_dynamics::{Footing, SpatialSample};
use crate::motion::sway::Sway;
use crate::plan::footsteps::FootstepWalk;
use crate::plan::optimise::Options;
use crate::plan::search::Stop;
use crate::plan::spatial::SpatialStage;
use crate::plan::walk::Walk;
use crate::plan::{Job, LateralPlanJob, OptimiseJob, Output, PlanCallJob, PlanJob};
use base64::engine::general_purpose::STANDARD as BASE64;
use base64::Engine;
use serde::Serialize;
use std::f64::consts::FRAC_PI_2;

/// The six actuated joints, in the order of every export (docs/api.md joint
/// names).
pub const JOINTS: [&str; 6] = [
    "left_hip",
    "left_knee",
    "left_ankle",
    "right_hip",
    "right_knee",
    "right_ankle",
];

/// The twelve joints of the lateral plane's 6-DoF legs (`docs/model.md
/// §11`), in the order of every 3-D export: each leg from the hip down.
pub const JOINTS_3D: [&str; 12] = [
    "left_hip_yaw",
    "left_hip_roll",
    "left_hip",
    "left_knee",
    "left_ankle",
    "left_ankle_roll",
    "right_hip_yaw",
    "right_hip_roll",
    "right_hip",
    "right_knee",
    "right_ankle",
    "right_ankle_roll",
];

/// What `format` asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Mjcf,
    Urdf,
    JointTrajectory,
    Csv,
    Mcap,
}

impl Format {
    /// Parses `format` (named `field` in errors).
    pub fn parse(name: &str, field: &str) -> Result<Format> {
        match name {
            "mjcf" => Ok(Format::Mjcf),
            "urdf" => Ok(Format::Urdf),
            "joint-trajectory" => Ok(Format::JointTrajectory),
            "csv" => Ok(Format::Csv),
            "mcap" => Ok(Format::Mcap),
            other => Err(Error::field(
                field,
                format!(
                    "unknown format {other:?}; use \"mjcf\", \"urdf\", \"joint-trajectory\", \"csv\" \
                     or \"mcap\""
                ),
            )),
        }
    }
}

/// Which call's request an export starts from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Op {
    #[default]
    Evaluate,
    Plan,
    Optimise,
    /// A footstep walk's continuation from `from` (docs/api.md `replan`).
    Replan,
}

impl Op {
    pub fn parse(name: &str, field: &str) -> Result<Op> {
        match name {
            "evaluate" => Ok(Op::Evaluate),
            "plan" => Ok(Op::Plan),
            "optimise" => Ok(Op::Optimise),
            "replan" => Ok(Op::Replan),
            other => Err(Error::field(
                field,
                format!(
                    "unknown op {other:?}; use \"evaluate\", \"plan\", \"optimise\" or \"replan\""
                ),
            )),
        }
    }
}

/// One exported file.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct File {
    pub name: String,
    pub media_type: String,
    /// The file's text, or for a binary file its bytes in `encoding`.
    pub content: String,
    /// `"base64"` for a binary file (the MCAP recording); absent for text,
    /// so that the text exports read as they always have.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub encoding: Option<String>,
}

impl File {
    fn text(name: &str, media_type: &str, content: String) -> File {
        File {
            name: name.into(),
            media_type: media_type.into(),
            content,
            encoding: None,
        }
    }

    fn binary(name: &str, media_type: &str, bytes: &[u8]) -> File {
        File {
            name: name.into(),
            media_type: media_type.into(),
            content: BASE64.encode(bytes),
            encoding: Some("base64".into()),
        }
    }

    /// The file's bytes, as written to disk.
    pub fn bytes(&self) -> Vec<u8> {
        match self.encoding.as_deref() {
            Some(_) => BASE64
                .decode(&self.content)
                .expect("binary files are written in base64"),
            None => self.content.clone().into_bytes(),
        }
    }
}

/// The `export` response: the files of the format asked for.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Export {
    pub files: Vec<File>,
}

/// One instant of the motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub body: Body,
    /// Left, right.
    pub torques: [LegTorques; 2],
    /// `x_zmp` of eq. 1 (m) (`docs/model.md §7`).
    pub zmp: f64,
}

impl Sample {
    /// `[hip, knee, ankle]` of the left leg then the right: angle, rate,
    /// acceleration [rad, rad/s, rad/s²] (`docs/model.md §6`).
    pub fn joints(&self) -> [[f64; 3]; 6] {
        let [l, r] = self.body.joints();
        [l.hip, l.knee, l.ankle, r.hip, r.knee, r.ankle].map(|j| [j.v, j.d, j.dd])
    }

    /// Joint torques (N·m), in [`JOINTS`] order.
    pub fn efforts(&self) -> [f64; 6] {
        let [l, r] = self.torques;
        [l.hip, l.knee, l.ankle, r.hip, r.knee, r.ankle]
    }

    /// The generalised coordinates of the MJCF model ([`mjcf`]): root x, root
    /// z, root pitch, then the six joints; with their rates and
    /// accelerations.
    pub fn generalised(&self, model: &Model) -> [[f64; 9]; 3] {
        let hip = self.body.hip;
        let mut out = [[0.0; 9]; 3];
        out[0][..3].copy_from_slice(&[hip.x.v, hip.z.v, model.gait.trunk_angle - FRAC_PI_2]);
        out[1][..3].copy_from_slice(&[hip.x.d, hip.z.d, 0.0]);
        out[2][..3].copy_from_slice(&[hip.x.dd, hip.z.dd, 0.0]);
        for (k, j) in self.joints().iter().enumerate() {
            for (d, v) in j.iter().enumerate() {
                out[d][3 + k] = *v;
            }
        }
        out
    }
}

/// The 3-D motion of one steady period (`docs/model.md §11`).
#[derive(Debug, Clone)]
pub struct SpatialMotion {
    pub lateral: Lateral,
    /// The steady sway the motion was planned with.
    pub sway: Sway,
    pub samples: Vec<SpatialSample>,
    /// A footstep walk's raised patches (docs/model.md §12): the footsteps
    /// with `z > 0`, each once.
    pub patches: Vec<Footstep>,
}

/// The generalised coordinates of the 3-D MJCF model: the floating root
/// (hip x, y, z; trunk yaw, roll, pitch), then each leg's six joints.
pub fn generalised_3d(model: &Model, s: &SpatialSample) -> [Vec<f64>; 3] {
    let h = &s.body.hip;
    let pitch = model.gait.trunk_angle - FRAC_PI_2;
    // A footstep walk's trunk yaws (docs/model.md §12).
    let yaw = s.body.turn.as_ref().map_or(Jet::constant(0.0), |t| t.yaw);
    let mut out = [
        vec![h.x.v, h.y.v, h.z.v, yaw.v, 0.0, pitch],
        vec![h.x.d, h.y.d, h.z.d, yaw.d, 0.0, 0.0],
        vec![h.x.dd, h.y.dd, h.z.dd, yaw.dd, 0.0, 0.0],
    ];
    for j in joints_3d(s) {
        for (d, v) in j.iter().enumerate() {
            out[d].push(*v);
        }
    }
    out
}

/// The twelve joints of a 3-D sample in [`JOINTS_3D`] order: angle, rate,
/// acceleration.
pub fn joints_3d(s: &SpatialSample) -> [[f64; 3]; 12] {
    let [l, r] = &s.joints;
    [
        l.hip_yaw,
        l.hip_roll,
        l.hip,
        l.knee,
        l.ankle,
        l.ankle_roll,
        r.hip_yaw,
        r.hip_roll,
        r.hip,
        r.knee,
        r.ankle,
        r.ankle_roll,
    ]
    .map(|j| [j.v, j.d, j.dd])
}

/// The twelve joint torques of a 3-D sample (N·m), in [`JOINTS_3D`] order.
pub fn efforts_3d(s: &SpatialSample) -> [f64; 12] {
    let [l, r] = s.torques.map(|t| t.array());
    [
        l[0], l[1], l[2], l[3], l[4], l[5], r[0], r[1], r[2], r[3], r[4], r[5],
    ]
}

/// One exported sample, whichever the model: time, every joint's angle,
/// rate and acceleration, and its torque, in [`Motion::joint_names`] order.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub time: f64,
    pub joints: Vec<[f64; 3]>,
    pub efforts: Vec<f64>,
}

/// The motion at the samples: one steady period or a whole walk.
#[derive(Debug, Clone)]
pub struct Motion {
    pub model: Model,
    /// The sagittal samples (empty with the lateral plane).
    pub samples: Vec<Sample>,
    /// Steady steps of the walk, `None` for one steady period.
    pub steps: Option<usize>,
    /// The steady hip the motion was planned with (the walk's too).
    pub hip: HipTrajectory,
    /// With the lateral plane: the 3-D samples.
    pub spatial: Option<SpatialMotion>,
}

fn sample(model: &Model, body: Body) -> Result<Sample> {
    Ok(Sample {
        torques: joint_torques(model, &body)?,
        zmp: body.zmp(model)?,
        body,
    })
}

impl Motion {
    /// The `N + 1` samples of the steady period (`docs/model.md §7`).
    pub fn steady(model: &Model, hip: &HipTrajectory) -> Result<Motion> {
        let stage = crate::plan::evaluate::Stage::new(model);
        let samples = stage
            .samples()
            .map(|(t, feet)| sample(model, Body::new(model, hip.eval(t), feet, t)?))
            .collect::<Result<_>>()?;
        Ok(Motion {
            model: *model,
            samples,
            steps: None,
            hip: hip.clone(),
            spatial: None,
        })
    }

    /// The `N + 1` samples of the steady period in 3-D (`docs/model.md §11`).
    pub fn spatial(
        model: &Model,
        lateral: &Lateral,
        hip: &HipTrajectory,
        sway: &Sway,
    ) -> Result<Motion> {
        let samples = SpatialStage::new(model, lateral)?.samples(hip, sway)?;
        Ok(Motion {
            model: *model,
            samples: Vec::new(),
            steps: None,
            hip: hip.clone(),
            spatial: Some(SpatialMotion {
                lateral: *lateral,
                sway: sway.clone(),
                samples,
                patches: Vec::new(),
            }),
        })
    }

    /// The joint names of every export, in column order.
    pub fn joint_names(&self) -> &'static [&'static str] {
        if self.spatial.is_some() {
            &JOINTS_3D
        } else {
            &JOINTS
        }
    }

    /// Every sample's time, joints and torques.
    pub fn rows(&self) -> Vec<Row> {
        match &self.spatial {
            Some(m) => m
                .samples
                .iter()
                .map(|s| Row {
                    time: s.body.time,
                    joints: joints_3d(s).to_vec(),
                    efforts: efforts_3d(s).to_vec(),
                })
                .collect(),
            None => self
                .samples
                .iter()
                .map(|s| Row {
                    time: s.body.time,
                    joints: s.joints().to_vec(),
                    efforts: s.efforts().to_vec(),
                })
                .collect(),
        }
    }

    /// A whole walk from rest to rest around the steady hip (docs/walk.md),
    /// sampled every `dt`; the last sample is the walk's end.
    pub fn walk(model: &Model, hip: &HipTrajectory, steps: usize) -> Result<Motion> {
        let walk = Walk::new(model, hip, steps);
        let times = walk.sample_times();
        let mut samples = Vec::with_capacity(times.len());
        for (t, side) in times {
            // On a terrain the feet stand on the walk's footholds, and the
            // ZMP is the walk's (along the slope from P_0, or on the step's
            // rear tread on stairs).
            let (feet, holds, z_ref) = walk.feet_on(t, side);
            let body = Body::new(model, walk.hip(t), feet, t)?;
            samples.push(Sample {
                torques: joint_torques_on(model, &body, holds)?,
                zmp: walk.zmp_and_region(&body, &holds, z_ref, None)?.0,
                body,
            });
        }
        Ok(Motion {
            model: *model,
            samples,
            steps: Some(steps),
            hip: hip.clone(),
            spatial: None,
        })
    }

    /// The whole walk in 3-D (docs/walk.md §7) around the steady hip and
    /// sway, at the sagittal walk's sample times: the spatial inverse
    /// dynamics of docs/model.md §11 at `(x_h, y_h)` of the walk, its
    /// transitions shaped as `optimise` shapes them when `shaped` gives its
    /// options.
    pub fn spatial_walk(
        model: &Model,
        lateral: &Lateral,
        hip: &HipTrajectory,
        sway: &Sway,
        steps: usize,
        shaped: Option<&Options>,
    ) -> Result<Motion> {
        let (stage, walk, walk_sway) = crate::plan::job::spatial_walk(
            model,
            lateral,
            hip,
            sway,
            steps,
            shaped.map(|o| (o, &(|| false) as Stop)),
        )?;
        let samples = walk
            .sample_times()
            .into_iter()
            .map(|(t, side)| {
                let (feet, holds, z_ref) = walk.feet_on(t, side);
                let footing = Footing::on(&model.ground, holds, z_ref);
                stage.walk_sample(&walk, &walk_sway, t, (feet, footing))
            })
            .collect::<Result<_>>()?;
        Ok(Motion {
            model: *model,
            samples: Vec::new(),
            steps: Some(steps),
            hip: hip.clone(),
            spatial: Some(SpatialMotion {
                lateral: *lateral,
                sway: sway.clone(),
                samples,
                patches: Vec::new(),
            }),
        })
    }

    /// A footstep walk (docs/model.md §12) at its samples: the turned
    /// body's inverse dynamics; `hip` and `sway` are the steady ones it was
    /// planned from.
    pub fn footstep_walk(
        walk: &FootstepWalk,
        lateral: &Lateral,
        hip: &HipTrajectory,
        sway: &Sway,
    ) -> Result<Motion> {
        Motion::footstep_walk_from(walk, 0.0, lateral, hip, sway)
    }

    /// [`Self::footstep_walk`] from `t0`: a replanned continuation's
    /// samples (docs/api.md `replan`).
    pub fn footstep_walk_from(
        walk: &FootstepWalk,
        t0: f64,
        lateral: &Lateral,
        hip: &HipTrajectory,
        sway: &Sway,
    ) -> Result<Motion> {
        let samples = walk
            .sample_times_from(t0)
            .into_iter()
            .map(|(t, side)| walk.sample(t, side))
            .collect::<Result<_>>()?;
        let mut patches: Vec<Footstep> = Vec::new();
        for s in walk.plan().footsteps().iter().filter(|s| s.z > 0.0) {
            let same = |p: &Footstep| (p.x, p.y, p.z, p.yaw) == (s.x, s.y, s.z, s.yaw);
            if !patches.iter().any(same) {
                patches.push(*s);
            }
        }
        // Every stride of a footstep walk rolls (docs/model.md §12).
        let mut model = *walk.model();
        model.gait.foot_model = crate::model::FootModel::Rolling;
        Ok(Motion {
            model,
            samples: Vec::new(),
            steps: Some(walk.plan().last() - 1),
            hip: hip.clone(),
            spatial: Some(SpatialMotion {
                lateral: *lateral,
                sway: sway.clone(),
                samples,
                patches,
            }),
        })
    }

    /// The URDF document of the motion's robot (the `urdf` export).
    pub fn urdf(&self) -> String {
        match &self.spatial {
            Some(m) => urdf::document_3d(&self.model.robot, &m.lateral),
            None => urdf::document(&self.model.robot),
        }
    }

    /// The joints of [`Self::urdf`], in [`Self::joint_names`] order.
    pub fn urdf_joints(&self) -> Vec<urdf::Joint> {
        urdf::joints(&self.model.robot, self.spatial.as_ref().map(|m| &m.lateral))
    }

    /// The files of `format`.
    pub fn export(&self, format: Format) -> Result<Export> {
        // The footholds the motion stands on: 0 ..= 2 for a steady period,
        // 0 ..= N + 2 for a walk.
        let last = self.steps.map_or(2, |n| n as i64 + 2);
        let files = match format {
            Format::Mjcf => vec![
                File::text(
                    mjcf::MODEL_FILE,
                    "application/xml",
                    match &self.spatial {
                        Some(m) => mjcf::model_3d(&self.model, &m.lateral, &m.patches, last),
                        None => mjcf::model(&self.model, last),
                    },
                ),
                File::text(
                    mjcf::TRAJECTORY_FILE,
                    "text/csv",
                    match &self.spatial {
                        Some(_) => mjcf::trajectory_3d(self),
                        None => mjcf::trajectory(self),
                    },
                ),
            ],
            Format::Urdf => vec![File::text("gaitplan.urdf", "application/xml", self.urdf())],
            Format::JointTrajectory => vec![File::text(
                "joint_trajectory.json",
                "application/json",
                trajectory::json(self),
            )],
            Format::Csv => vec![File::text("joints.csv", "text/csv", csv::joints(self))],
            Format::Mcap => vec![File::binary(
                recording::FILE,
                "application/octet-stream",
                &recording::mcap(self)?,
            )],
        };
        Ok(Export { files })
    }
}

/// A request of any planning call, planned as that call's job plans it;
/// `steps` turns the steady period into the whole walk.
pub fn motion(op: Op, body: &[u8]) -> Result<Motion> {
    use crate::api::decode_json as decode;
    // The job answers its summary only; the walk is sampled here, densely.
    let quiet = Output::default();
    let (model, hip, steps) = match op {
        Op::Evaluate => {
            let job = decode::<EvaluateRequest>(body)?.job()?;
            let hip = job.steady_hip();
            if let Some((lateral, knots)) = &job.lateral {
                let sway = Sway::two_knot(&job.model.gait, *knots);
                if let Some(plan) = &job.footsteps {
                    let walk = FootstepWalk::new(&job.model, lateral, plan.clone(), &hip, &sway)?;
                    return Motion::footstep_walk(&walk, lateral, &hip, &sway);
                }
                return spatial_motion(&job.model, lateral, &hip, &sway, job.output.steps, None);
            }
            (job.model, hip, job.output.steps)
        }
        Op::Plan => {
            let job = match decode::<PlanRequest>(body)?.call_job()? {
                PlanCallJob::Sagittal(job) => job,
                PlanCallJob::Lateral(job) => {
                    let steps = job.output.steps;
                    let job = LateralPlanJob {
                        output: quiet,
                        ..job
                    };
                    let (model, hip, sway) = job.steady(&job.run()?)?;
                    let shaped = Options::default();
                    return spatial_motion(
                        &model,
                        &job.search.lateral,
                        &hip,
                        &sway,
                        steps,
                        Some(&shaped),
                    );
                }
            };
            let steps = job.output.steps;
            let job = PlanJob {
                output: quiet,
                ..job
            };
            let (model, hip) = job.steady_hip(&job.run()?)?;
            (model, hip, steps)
        }
        Op::Optimise => {
            let job = decode::<OptimiseRequest>(body)?.call_job()?;
            let steps = job.output.steps;
            // The steady optimum alone, then its footstep walk once.
            let steady = OptimiseJob {
                output: quiet,
                footsteps: None,
                ..job.clone()
            };
            let optimised = steady.run()?;
            let hip = job.steady_hip(&optimised);
            if let (Some((stage, walk)), Some(sway)) = (
                job.footstep_walk(&optimised, &|| false)?,
                job.steady_sway(&optimised),
            ) {
                return Motion::footstep_walk(&walk, stage.lateral(), &hip, &sway);
            }
            // With the lateral plane: the optimised hip and sway families.
            if let (Some((lateral, _)), Some(sway)) = (&job.lateral, job.steady_sway(&optimised)) {
                return spatial_motion(&job.model, lateral, &hip, &sway, steps, Some(&job.options));
            }
            (job.model, hip, steps)
        }
        Op::Replan => {
            let job = decode::<crate::api::replan::ReplanRequest>(body)?.call_job()?;
            let (_, reference, walk) = job.continuation(&|| false)?;
            let (hip, sway) = &reference.steady;
            let lateral = reference.stage.lateral();
            return Motion::footstep_walk_from(&walk, job.from.t, lateral, hip, sway);
        }
    };
    match steps {
        Some(n) => Motion::walk(&model, &hip, n),
        None => Motion::steady(&model, &hip),
    }
}

/// The 3-D steady period of `hip` and `sway`, or with `steps` the 3-D walk
/// around it (shaped with `optimise`'s options when given).
fn spatial_motion(
    model: &Model,
    lateral: &Lateral,
    hip: &HipTrajectory,
    sway: &Sway,
    steps: Option<usize>,
    shaped: Option<&Options>,
) -> Result<Motion> {
    match steps {
        Some(n) => Motion::spatial_walk(model, lateral, hip, sway, n, shaped),
        None => Motion::spatial(model, lateral, hip, sway),
    }
}

/// Runs an export end to end: decode, plan, write the files.
pub fn export_json(op: Op, format: Format, body: &[u8]) -> Result<Export> {
    motion(op, body)?.export(format)
}

/// Shortest text that parses back to the same `f64`.
pub(crate) fn num(v: f64) -> String {
    format!("{v:?}")
}
