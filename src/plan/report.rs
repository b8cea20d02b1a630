//! What an evaluation returns (docs/api.md `evaluate` response). Times are
//! step-local (relative to `kT_c`), x positions relative to the rear ankle
//! `kD_s`, SI units throughout.

use crate::model::jet::Jet;
use crate::model::{FootModel, StrideEnds};
use crate::motion::foot::FootState;
use crate::motion::kinematics::JointAngles;
pub use crate::motion::kinematics::JointSeries;
use crate::motion::zmp::Region;
use serde::Serialize;

/// The kind of evaluation instant (docs/model.md §7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum InstantKind {
    Sample,
    ContactSwitch,
    PhaseBoundaryLeft,
    PhaseBoundaryRight,
}

#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Warning {
    pub code: &'static str,
    pub message: String,
    /// s, step-local, when the warning is about one instant
    pub time: Option<f64>,
    /// m, for `pivot_lift`: the pivot's largest height over the samples
    #[serde(skip_serializing_if = "Option::is_none")]
    pub height: Option<f64>,
}

/// The stability report of one steady period.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct MarginReport {
    /// Stability margin (m): the smallest `d(t)` over all evaluation instants.
    pub min: f64,
    /// Where `min` is attained first (s).
    pub min_time: f64,
    pub min_kind: InstantKind,
    /// Mean of `d` over the `N + 1` samples (m).
    pub mean: f64,
    /// Largest |height| of the pivot (toe in toe-off, heel in heel strike)
    /// over the samples (m).
    pub pivot_error: f64,
    /// Largest horizontal slide of the pivot over the samples (m).
    pub pivot_slip: f64,
    /// `(ẋ, ż)` of the swing toe as it leaves the ground (`T_d⁺`) (m/s).
    pub liftoff_velocity: [f64; 2],
    /// `(ẋ, ż)` of the swing heel as it lands (`T_c⁻`) (m/s).
    pub touchdown_velocity: [f64; 2],
    pub foot_model: FootModel,
    pub stride_ends: StrideEnds,
    /// Smallest height of the swing foot's heel or toe at an interior local
    /// minimum (m); `None` when there is none.
    pub swing_clearance: Option<f64>,
    /// Largest `|F_t|/F_n` of the ground force over the evaluation instants:
    /// the friction coefficient the gait needs (docs/model.md §10).
    pub friction_required: f64,
    /// Smallest vertical gap between the swinging sole and the terrain at
    /// its local minima (m); `None` when there is none (docs/model.md §10).
    pub terrain_clearance: Option<f64>,
    /// Contact-switch instants (s).
    pub events: Vec<f64>,
    pub warnings: Vec<Warning>,
    /// `T_h` used (s).
    pub heel_off_delay: f64,
    /// Jumps of the swing foot's `(ẍ_a, z̈_a, θ̈_a)` at the stride's start
    /// and end [m/s², m/s², rad/s²]: the clamped splines start and stop with
    /// non-zero acceleration.
    pub acceleration_jumps: AccelerationJumps,
    /// With the lateral plane (docs/model.md §11): the smallest
    /// `min(x_zmp − x_min, x_max − x_zmp)` over the support polygon's x
    /// extent (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sagittal_min: Option<f64>,
    /// The same over the polygon's y extent (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lateral_min: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct AccelerationJumps {
    pub start: [f64; 3],
    pub end: [f64; 3],
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, utoipa::ToSchema)]
pub struct FootSeries {
    pub x: Vec<f64>,
    pub z: Vec<f64>,
    pub angle: Vec<f64>,
    /// In a footstep walk (docs/model.md §12): the ankle's `y` (m).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub y: Vec<f64>,
    /// In a footstep walk: the foot's heading (rad).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub yaw: Vec<f64>,
}

/// Time series over the `N + 1` samples (docs/api.md `series`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Series {
    pub t: Vec<f64>,
    pub zmp_x: Vec<f64>,
    pub region_min: Vec<f64>,
    pub region_max: Vec<f64>,
    pub margin: Vec<f64>,
    pub hip_x: Vec<f64>,
    /// Hip height above the rear foothold `z_k` (m) (docs/model.md §10).
    pub hip_z: Vec<f64>,
    pub left: FootSeries,
    pub right: FootSeries,
    /// Joint angles (rad) (docs/model.md §6).
    pub joints: JointSeries,
    /// Joint angular velocities (rad/s).
    pub joint_velocities: JointSeries,
    /// Joint angular accelerations (rad/s²).
    pub joint_accelerations: JointSeries,
    /// With the lateral plane (docs/model.md §11): `y_zmp` (m).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub zmp_y: Vec<f64>,
    /// Lateral hip position `y_h` (m).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub hip_y: Vec<f64>,
    /// The support polygon per sample: `[x, y]` vertices counter-clockwise
    /// from the smallest `(x, y)`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub region: Vec<Vec<[f64; 2]>>,
    /// In a footstep walk (docs/model.md §12): the trunk's heading (rad).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub hip_yaw: Vec<f64>,
    /// In a footstep walk: the height of the plane `zmp_x`, `zmp_y` and
    /// `region` are on (m), the patch landed last.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub zmp_z: Vec<f64>,
}

/// One sample of a series, as the steady evaluation and the walk see it.
pub struct Sample<'a> {
    pub t: f64,
    pub hip_x: f64,
    pub hip_z: f64,
    pub zmp: f64,
    pub region: Region,
    pub margin: f64,
    pub feet: &'a [FootState; 2],
    /// Left, right.
    pub joints: [JointAngles; 2],
}

impl Series {
    /// Appends one sample to every array.
    pub fn push(&mut self, p: Sample<'_>) {
        self.t.push(p.t);
        self.zmp_x.push(p.zmp);
        self.region_min.push(p.region.min);
        self.region_max.push(p.region.max);
        self.margin.push(p.margin);
        self.hip_x.push(p.hip_x);
        self.hip_z.push(p.hip_z);
        for (fs, out) in p.feet.iter().zip([&mut self.left, &mut self.right]) {
            out.x.push(fs.ankle.x.v);
            out.z.push(fs.ankle.z.v);
            out.angle.push(fs.angle.v);
        }
        let [l, r] = p.joints;
        for (series, pick) in [
            (&mut self.joints, (|j: Jet| j.v) as fn(Jet) -> f64),
            (&mut self.joint_velocities, |j: Jet| j.d),
            (&mut self.joint_accelerations, |j: Jet| j.dd),
        ] {
            series.left_hip.push(pick(l.hip));
            series.left_knee.push(pick(l.knee));
            series.left_ankle.push(pick(l.ankle));
            series.right_hip.push(pick(r.hip));
            series.right_knee.push(pick(r.knee));
            series.right_ankle.push(pick(r.ankle));
        }
    }
}
