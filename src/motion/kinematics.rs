//! Leg inverse kinematics with exact time derivatives, link centres of mass
//! and joint angles (docs/model.md §6).
//!
//! Inputs are jets (value, velocity, acceleration) of the hip and ankle, so
//! every output carries its exact first and second time derivative.

use crate::model::error::{Error, Leg};
use crate::model::jet::{Jet, Jet2, Lanes, Real, Scalar};
use crate::model::Robot;
use serde::Serialize;
use std::f64::consts::{FRAC_PI_2, PI};

/// A unit direction `(cos φ, sin φ)` carried as jets, so that angular
/// velocity and acceleration follow without trigonometry:
/// `φ̇ = c ṡ − s ċ`, `φ̈ = c s̈ − s c̈`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Direction<S = f64> {
    pub cos: Jet<S>,
    pub sin: Jet<S>,
}

impl<S: Real> Direction<S> {
    /// `φ̇` (rad/s)
    #[inline]
    pub fn rate(&self) -> S {
        self.cos.v * self.sin.d - self.sin.v * self.cos.d
    }

    /// `φ̈` (rad/s²)
    #[inline(always)]
    pub fn acceleration(&self) -> S {
        self.cos.v * self.sin.dd - self.sin.v * self.cos.dd
    }
}

impl Direction<f64> {
    /// The angle `φ` (CCW from +x) with its exact derivatives.
    #[inline]
    pub fn angle(&self) -> Jet {
        Jet::new(
            self.sin.v.atan2(self.cos.v),
            self.rate(),
            self.acceleration(),
        )
    }
}

impl Direction<Lanes> {
    /// The direction of lane `k`.
    #[inline(always)]
    pub fn lane(&self, k: usize) -> Direction {
        Direction {
            cos: self.cos.lane(k),
            sin: self.sin.lane(k),
        }
    }
}

/// One leg solved: link directions (CCW from +x) and centres of mass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegPose<S = f64> {
    /// direction of `φ_th`, hip → knee
    pub thigh: Direction<S>,
    /// direction of `φ_sh`, knee → ankle
    pub shin: Direction<S>,
    pub knee: Jet2<S>,
    pub thigh_com: Jet2<S>,
    pub shin_com: Jet2<S>,
}

impl LegPose<Lanes> {
    /// The pose of lane `k`, bit for bit what [`leg_ik`] gives there.
    #[inline(always)]
    pub fn lane(&self, k: usize) -> LegPose {
        LegPose {
            thigh: self.thigh.lane(k),
            shin: self.shin.lane(k),
            knee: self.knee.lane(k),
            thigh_com: self.thigh_com.lane(k),
            shin_com: self.shin_com.lane(k),
        }
    }
}

/// Hip, knee and ankle joint angles (0 upright, knee flexion ≥ 0).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointAngles {
    pub hip: Jet,
    pub knee: Jet,
    pub ankle: Jet,
}

/// Places the knee forward of the hip–ankle line (docs/model.md §6).
///
/// `φ_th = atan2(A−H) + acos((l_th² + ℓ² − l_sh²)/(2 l_th ℓ))` is computed
/// as a rotation of the unit vector `(A−H)/ℓ` by that angle, so only two
/// square roots and one division are needed (this is the planner's hot path).
/// Fails with [`Error::Unreachable`] unless `|l_th − l_sh| < ℓ < l_th + l_sh`
/// strictly; `time` and `leg` only label the error.
#[inline]
pub fn leg_ik<S: Scalar>(
    robot: &Robot,
    hip: Jet2<S>,
    ankle: Jet2<S>,
    leg: Leg,
    time: f64,
) -> Result<LegPose<S>, Error> {
    let span = Span::between(hip, ankle);
    let (min, max) = robot.reach();
    // Compared squared: no square root on the hot path.
    let l2v = span.l2.v.value();
    if !within_reach(l2v, min, max) {
        return Err(Error::Unreachable {
            leg,
            time,
            distance: l2v.sqrt(),
            min,
            max,
            lower_hip: None,
        });
    }
    Ok(leg_pose(robot, hip, ankle, &span))
}

/// The hip–ankle vector and its squared length, as jets.
#[derive(Debug, Clone, Copy)]
pub struct Span<S> {
    pub d: Jet2<S>,
    pub l2: Jet<S>,
}

impl<S: Real> Span<S> {
    #[inline(always)]
    pub fn between(hip: Jet2<S>, ankle: Jet2<S>) -> Span<S> {
        let d = ankle - hip;
        Span {
            d,
            l2: d.x * d.x + d.z * d.z,
        }
    }
}

/// `min < ℓ < max` for the squared distance `l2` (strict: a straight leg is
/// out of reach).
#[inline(always)]
pub fn within_reach(l2: f64, min: f64, max: f64) -> bool {
    l2 > min * min && l2 < max * max
}

/// [`leg_ik`] once `span` is known to be within reach: on any [`Real`], so
/// that several instants can be solved side by side with the same
/// operations.
#[inline(always)]
pub fn leg_pose<S: Real>(
    robot: &Robot,
    hip: Jet2<S>,
    ankle: Jet2<S>,
    span: &Span<S>,
) -> LegPose<S> {
    let (lt, ls) = (robot.thigh.length, robot.shin.length);
    let (d, l2) = (span.d, span.l2);
    let inv_l = l2.inv_sqrt();
    let (ex, ez) = (d.x * inv_l, d.z * inv_l);
    // Law of cosines for the angle α between thigh and hip–ankle line.
    let cos_a = (l2 + Jet::constant(lt * lt - ls * ls)) * inv_l * (0.5 / lt);
    let sin_a = (Jet::constant(1.0) - cos_a * cos_a).sqrt();
    let thigh = Direction {
        cos: ex * cos_a - ez * sin_a,
        sin: ex * sin_a + ez * cos_a,
    };
    let knee = hip.along(lt, thigh.cos, thigh.sin);
    let dk = ankle - knee;
    let shin = Direction {
        cos: dk.x * (1.0 / ls),
        sin: dk.z * (1.0 / ls),
    };
    LegPose {
        thigh,
        shin,
        knee,
        thigh_com: hip.along(robot.thigh.com_ratio * lt, thigh.cos, thigh.sin),
        shin_com: knee.along(robot.shin.com_ratio * ls, shin.cos, shin.sin),
    }
}

/// Wraps an angle to (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let w = a - 2.0 * PI * ((a + PI) / (2.0 * PI)).floor();
    if w <= -PI {
        w + 2.0 * PI
    } else {
        w
    }
}

/// Joint angles of docs/model.md §6: hip `φ_th − θ_h + π`, knee `φ_th − φ_sh`,
/// ankle `θ_a − φ_sh − π/2`, values wrapped to (−π, π].
pub fn joint_angles(leg: &LegPose, trunk_angle: f64, foot_angle: Jet) -> JointAngles {
    let wrap = |j: Jet| Jet::new(wrap_angle(j.v), j.d, j.dd);
    let (thigh, shin) = (leg.thigh.angle(), leg.shin.angle());
    JointAngles {
        hip: wrap(thigh + Jet::constant(PI - trunk_angle)),
        knee: wrap(thigh - shin),
        ankle: wrap(foot_angle - shin - Jet::constant(FRAC_PI_2)),
    }
}

/// Joint values of both legs over the samples (docs/model.md §6).
#[derive(Debug, Clone, Default, PartialEq, Serialize, utoipa::ToSchema)]
pub struct JointSeries {
    pub left_hip: Vec<f64>,
    pub left_knee: Vec<f64>,
    pub left_ankle: Vec<f64>,
    pub right_hip: Vec<f64>,
    pub right_knee: Vec<f64>,
    pub right_ankle: Vec<f64>,
    /// The lateral plane's joints (docs/model.md §11); empty in the
    /// sagittal model.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub left_hip_yaw: Vec<f64>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub left_hip_roll: Vec<f64>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub left_ankle_roll: Vec<f64>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub right_hip_yaw: Vec<f64>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub right_hip_roll: Vec<f64>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub right_ankle_roll: Vec<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path(t: f64) -> (Jet2, Jet2) {
        // A hip moving forward and an ankle sweeping under it, as jets of t.
        let tj = Jet::new(t, 1.0, 0.0);
        let hip = Jet2::new(tj * 0.5 + (tj * 3.0).sin() * 0.02, Jet::constant(0.75));
        let ankle = Jet2::new(
            (tj * 2.0).cos() * 0.2 + tj * 0.5,
            (tj * 5.0).sin() * 0.05 + Jet::constant(0.15),
        );
        (hip, ankle)
    }

    #[test]
    fn ik_places_the_ankle_and_bends_the_knee_forward() {
        let r = Robot::default();
        for i in 0..20 {
            let (hip, ankle) = path(i as f64 * 0.05);
            let p = leg_ik(&r, hip, ankle, Leg::Left, 0.0).unwrap();
            let ax = p.knee.x.v + r.shin.length * p.shin.cos.v;
            let az = p.knee.z.v + r.shin.length * p.shin.sin.v;
            // The thigh and shin really have their lengths, and the angle
            // matches docs/model.md's atan2 + acos form.
            let (kx, kz) = (p.knee.x.v - hip.x.v, p.knee.z.v - hip.z.v);
            assert!(((kx * kx + kz * kz).sqrt() - r.thigh.length).abs() < 1e-12);
            let (dx, dz) = (ankle.x.v - hip.x.v, ankle.z.v - hip.z.v);
            let l = (dx * dx + dz * dz).sqrt();
            let (lt, ls) = (r.thigh.length, r.shin.length);
            let phi = dz.atan2(dx) + ((lt * lt + l * l - ls * ls) / (2.0 * lt * l)).acos();
            assert!((wrap_angle(p.thigh.angle().v - phi)).abs() < 1e-12);
            assert!((ax - ankle.x.v).abs() < 1e-12 && (az - ankle.z.v).abs() < 1e-12);
            // Knee forward: the knee lies left of the hip→ankle direction
            // seen from the robot's right, i.e. flexion is positive.
            let ja = joint_angles(&p, FRAC_PI_2, Jet::constant(0.0));
            assert!(ja.knee.v > 0.0);
        }
    }

    #[test]
    fn derivatives_match_central_differences() {
        let r = Robot::default();
        let h = 1e-5;
        let pose = |t: f64| {
            let (hip, ankle) = path(t);
            leg_ik(&r, hip, ankle, Leg::Right, t).unwrap()
        };
        for &t in &[0.1, 0.37, 0.8] {
            let p = pose(t);
            let (a, b) = (pose(t - h), pose(t + h));
            let pairs = [
                (p.thigh.angle(), a.thigh.angle().v, b.thigh.angle().v),
                (p.shin.angle(), a.shin.angle().v, b.shin.angle().v),
                (p.knee.x, a.knee.x.v, b.knee.x.v),
                (p.shin_com.z, a.shin_com.z.v, b.shin_com.z.v),
            ];
            for (j, lo, hi) in pairs {
                let fd = (hi - lo) / (2.0 * h);
                let fdd = (hi - 2.0 * j.v + lo) / (h * h);
                assert!(
                    (j.d - fd).abs() <= 1e-6 * (1.0 + fd.abs()),
                    "{} vs {fd}",
                    j.d
                );
                assert!(
                    (j.dd - fdd).abs() <= 1e-4 * (1.0 + fdd.abs()),
                    "{} vs {fdd}",
                    j.dd
                );
            }
            // Accelerations from differences of the analytic velocity.
            let fdd = (b.thigh.rate() - a.thigh.rate()) / (2.0 * h);
            assert!((p.thigh.acceleration() - fdd).abs() <= 1e-6 * (1.0 + fdd.abs()));
        }
    }

    #[test]
    fn unreachable_is_an_error_not_nan() {
        let r = Robot::default();
        let hip: Jet2 = Jet2::new(Jet::constant(0.0), Jet::constant(0.75));
        let far = Jet2::new(Jet::constant(0.9), Jet::constant(0.1));
        let e = leg_ik(&r, hip, far, Leg::Left, 0.3).unwrap_err();
        assert_eq!(e.code(), "unreachable");
        // Fully stretched is unreachable too (strict bound).
        let straight = Jet2::new(Jet::constant(0.0), Jet::constant(-0.05));
        assert!(leg_ik(&r, hip, straight, Leg::Left, 0.0).is_err());
    }

    #[test]
    fn wrap_is_half_open() {
        assert!((wrap_angle(PI) - PI).abs() < 1e-15);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-15);
        assert!((wrap_angle(3.0 * PI / 2.0) + FRAC_PI_2).abs() < 1e-15);
    }
}
