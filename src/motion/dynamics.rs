//! Planar inverse dynamics: the joint torques that the planned motion needs
//! (the paper's Fig. 9), by Newton–Euler from each foot up to the hip.
//!
//! The whole robot's ground reaction follows from its motion alone: force
//! `F = Σ m_i (a_i − g)` acting at the ZMP with no moment about it (docs/model.md
//! §7; that is what eq. 1 means). In single support the stance foot carries
//! all of it, so the torques are exactly determined. In double support the
//! split is a modelling choice; the rule used here (see [`split_reaction`])
//! sends the reaction to the foot the ZMP stands on, and shares it linearly
//! while the ZMP crosses the gap between the two contact regions, each share
//! acting at its foot's edge facing the other foot, so that the two shares
//! still add up to the whole reaction at the ZMP. Where the ZMP leaves the
//! stable region (negative margin) the torques are those the motion would
//! need if the ground could hold the reaction there.
//!
//! Torque signs follow the joint angles of docs/model.md §6, so that the power
//! delivered is `τ·q̇`: hip and ankle positive CCW on the distal link, knee
//! positive in flexion.

use crate::model::error::{Error, Leg, Result};
use crate::model::jet::{Jet, Jet2, Real};
use crate::model::Model;
use crate::motion::contact::contact_region_on;
use crate::motion::foot::{FootPhase, FootState, FootTrajectory, Side};
use crate::motion::hip::HipTrajectory;
use crate::motion::kinematics::JointSeries;
use crate::motion::kinematics::{joint_angles, leg_ik, JointAngles, LegPose};
use crate::motion::zmp::{Region, ZmpSums};
use serde::Serialize;

/// 2-D cross product `r × f` (the y moment, CCW positive).
#[inline(always)]
fn cross<S: Real>(r: (S, S), f: (S, S)) -> S {
    r.0 * f.1 - r.1 * f.0
}

/// `a − b` of two points' values.
#[inline(always)]
fn rel<S: Real>(a: &Jet2<S>, b: &Jet2<S>) -> (S, S) {
    (a.x.v - b.x.v, a.z.v - b.z.v)
}

/// The whole robot at one instant: every link's centre of mass and angle as
/// jets (docs/model.md §6), built from the hip and the two feet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    pub time: f64,
    /// Hip joint.
    pub hip: Jet2,
    pub trunk_com: Jet2,
    /// Left, right.
    pub legs: [LegPose; 2],
    /// Left, right.
    pub feet: [FootState; 2],
    /// The feet's centres of mass, which the ZMP, the contact split and
    /// Newton–Euler each need: one `sin_cos` per foot instead of three.
    foot_com: [Jet2; 2],
    trunk_angle: f64,
}

impl Body {
    /// Solves both legs; fails with `unreachable` like the margin does.
    pub fn new(model: &Model, hip_x: Jet, feet: [FootState; 2], time: f64) -> Result<Body> {
        let r = &model.robot;
        let g = &model.gait;
        // docs/model.md §10: the hip keeps its height above the footholds' line.
        let hip = Jet2::new(hip_x, model.ground.hip_z(g.hip_height, hip_x));
        let legs = [
            leg_ik(r, hip, feet[0].ankle, Leg::Left, time)?,
            leg_ik(r, hip, feet[1].ankle, Leg::Right, time)?,
        ];
        let (st, ct) = g.trunk_angle.sin_cos();
        let up = r.trunk.com_ratio * r.trunk.length;
        let trunk_com = Jet2::new(
            hip_x + Jet::constant(up * ct),
            model.ground.hip_z(g.hip_height + up * st, hip_x),
        );
        Ok(Body {
            time,
            hip,
            trunk_com,
            legs,
            feet,
            foot_com: [feet[0].com(&r.foot), feet[1].com(&r.foot)],
            trunk_angle: g.trunk_angle,
        })
    }

    /// Joint angles with their rates, left and right (docs/model.md §6).
    pub fn joints(&self) -> [JointAngles; 2] {
        [0, 1].map(|k| joint_angles(&self.legs[k], self.trunk_angle, self.feet[k].angle))
    }

    /// Joint angular velocities `[hip, knee, ankle]`, left and right
    /// (rad/s), from the link rates alone (no angle needs computing).
    pub fn joint_rates(&self) -> [[f64; 3]; 2] {
        [0, 1].map(|k| joint_rates(&self.legs[k], self.feet[k].angle.d))
    }

    /// Every link as (mass, inertia, centre of mass, angular acceleration
    /// (rad/s²)): trunk, then thigh, shin, foot of the left leg, then of the
    /// right.
    pub fn links(&self, model: &Model) -> [(f64, f64, Jet2, f64); 7] {
        let foot_dd = [self.feet[0].angle.dd, self.feet[1].angle.dd];
        links(model, &self.trunk_com, &self.legs, &self.foot_com, foot_dd)
    }

    /// Eq. 1's sums over all seven links (along the ground on a slope,
    /// docs/model.md §10).
    pub fn zmp_sums(&self, model: &Model) -> ZmpSums {
        zmp_sums(model, &self.links(model))
    }

    /// The ZMP, or `airborne` when the vertical reaction is not positive.
    pub fn zmp(&self, model: &Model) -> Result<f64> {
        let s = self.zmp_sums(model);
        if s.den > 0.0 {
            Ok(s.x())
        } else {
            Err(Error::Airborne {
                time: self.time,
                vertical_force: s.den,
            })
        }
    }

    /// Total ground reaction force `Σ m_i (a_i − g)` (N).
    pub fn reaction_force(&self, model: &Model) -> (f64, f64) {
        reaction_force(model, &self.links(model))
    }
}

/// One leg's `[hip, knee, ankle]` rates from its pose and its foot's `φ̇`,
/// on any [`Real`].
#[inline(always)]
pub(crate) fn joint_rates<S: Real>(leg: &LegPose<S>, foot_rate: S) -> [S; 3] {
    let (th, sh) = (leg.thigh.rate(), leg.shin.rate());
    [th, th - sh, foot_rate - sh]
}

/// [`Body::links`] of the parts of a body, on any [`Real`] (one instant or
/// several side by side).
#[inline(always)]
pub(crate) fn links<S: Real>(
    model: &Model,
    trunk_com: &Jet2<S>,
    legs: &[LegPose<S>; 2],
    foot_com: &[Jet2<S>; 2],
    foot_dd: [S; 2],
) -> [(f64, f64, Jet2<S>, S); 7] {
    let r = &model.robot;
    let trunk = (r.trunk.mass, r.trunk.inertia, *trunk_com, S::cst(0.0));
    let leg = |k: usize| {
        let l = &legs[k];
        [
            (
                r.thigh.mass,
                r.thigh.inertia,
                l.thigh_com,
                l.thigh.acceleration(),
            ),
            (
                r.shin.mass,
                r.shin.inertia,
                l.shin_com,
                l.shin.acceleration(),
            ),
            (r.foot.mass, r.foot.inertia, foot_com[k], foot_dd[k]),
        ]
    };
    let [a, b, c] = leg(0);
    let [d, e, f] = leg(1);
    [trunk, a, b, c, d, e, f]
}

/// [`Body::zmp_sums`] of the [`links`].
#[inline(always)]
pub(crate) fn zmp_sums<S: Real>(model: &Model, links: &[(f64, f64, Jet2<S>, S); 7]) -> ZmpSums<S> {
    let ground = &model.ground;
    let g = ground.gravity(model.robot.gravity);
    let mut s = ZmpSums {
        num: S::cst(0.0),
        den: S::cst(0.0),
        tan: S::cst(0.0),
    };
    for (m, i, com, phi_dd) in links {
        s.add_tilted(*m, *i, &ground.to_slope(com), *phi_dd, g);
    }
    s
}

/// [`Body::reaction_force`] of the [`links`].
#[inline(always)]
pub(crate) fn reaction_force<S: Real>(
    model: &Model,
    links: &[(f64, f64, Jet2<S>, S); 7],
) -> (S, S) {
    let g = S::cst(model.robot.gravity);
    links
        .iter()
        .fold((S::cst(0.0), S::cst(0.0)), |(fx, fz), (m, _, c, _)| {
            (fx + c.x.dd * *m, fz + (c.z.dd + g) * *m)
        })
}

/// The ground's force on one foot (N), acting at `(x, z)` with no moment
/// (`z = 0` on level ground).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Contact<S = f64> {
    pub force: (S, S),
    pub x: S,
    pub z: S,
}

/// Shares the whole reaction `force` at the ZMP `zmp` between the feet,
/// given each foot's contact region (`Region::EMPTY` for a foot in the air).
///
/// - One foot on the ground: it takes everything, at the ZMP.
/// - Two: with `[a₀, b₀]` the rear and `[a₁, b₁]` the front region, the
///   front share is `w = (x_zmp − b₀)/(a₁ − b₀)` clamped to [0, 1] while
///   the regions are apart (`b₀ < a₁`); the rear share `1 − w` acts at `b₀`
///   and the front share at `a₁`, except that a foot taking everything takes
///   it at the ZMP. When the regions overlap (feet side by side), `w` ramps
///   over the overlap, `w = (x_zmp − a₁)/(b₀ − a₁)`, and both act at the ZMP.
///
/// Either way `Σ w_k x_k = x_zmp`: the shares never change the total
/// reaction or its moment, only how it is carried. No foot on the ground
/// (impossible in this gait) gives two zero contacts.
pub fn split_reaction(force: (f64, f64), zmp: f64, regions: [Region; 2]) -> [Contact; 2] {
    let on = |r: &Region| r.min <= r.max;
    let all = |x: f64| Contact { force, x, z: 0.0 };
    let none = Contact {
        force: (0.0, 0.0),
        x: zmp,
        z: 0.0,
    };
    match (on(&regions[0]), on(&regions[1])) {
        (false, false) => [none, none],
        (true, false) => [all(zmp), none],
        (false, true) => [none, all(zmp)],
        (true, true) => {
            let (rear, front) =
                if regions[0].min + regions[0].max <= regions[1].min + regions[1].max {
                    (0, 1)
                } else {
                    (1, 0)
                };
            let (b0, a1) = (regions[rear].max, regions[front].min);
            let share = |w: f64| (force.0 * w, force.1 * w);
            let mut out = [none; 2];
            if b0 < a1 {
                let w = ((zmp - b0) / (a1 - b0)).clamp(0.0, 1.0);
                if w <= 0.0 {
                    out[rear] = all(zmp);
                } else if w >= 1.0 {
                    out[front] = all(zmp);
                } else {
                    out[rear] = Contact {
                        force: share(1.0 - w),
                        x: b0,
                        z: 0.0,
                    };
                    out[front] = Contact {
                        force: share(w),
                        x: a1,
                        z: 0.0,
                    };
                }
            } else {
                let w = if b0 > a1 {
                    ((zmp - a1) / (b0 - a1)).clamp(0.0, 1.0)
                } else {
                    0.5
                };
                out[rear] = Contact {
                    force: share(1.0 - w),
                    x: zmp,
                    z: 0.0,
                };
                out[front] = Contact {
                    force: share(w),
                    x: zmp,
                    z: 0.0,
                };
            }
            out
        }
    }
}

/// Joint torques of one leg (N·m), signed like the joint angles.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LegTorques<S = f64> {
    pub hip: S,
    pub knee: S,
    pub ankle: S,
}

/// Joint forces and torques of one leg as the parent link exerts them on the
/// child (CCW torques), from foot to hip.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LegWrenches<S = f64> {
    /// Shin on foot at the ankle.
    pub ankle: ((S, S), S),
    /// Thigh on shin at the knee.
    pub knee: ((S, S), S),
    /// Trunk on thigh at the hip.
    pub hip: ((S, S), S),
}

impl<S: Real> LegWrenches<S> {
    /// As joint torques: the knee angle grows when the shin turns CW
    /// relative to the thigh, so its torque is the negated CCW one.
    #[inline(always)]
    pub fn torques(&self) -> LegTorques<S> {
        LegTorques {
            hip: self.hip.1,
            knee: -self.knee.1,
            ankle: self.ankle.1,
        }
    }
}

/// A point load on a link: force (N) and where it acts.
type Load<S> = ((S, S), (S, S));

/// One link's inertia and motion.
struct Link<'a, S> {
    mass: f64,
    inertia: f64,
    com: &'a Jet2<S>,
    /// `φ̈` (rad/s²)
    angular_acceleration: S,
}

impl<S: Real> Link<'_, S> {
    /// Newton–Euler: the force and CCW torque the parent must exert at
    /// `joint`, given the link's motion, the point `load` and the pure
    /// `torque` that act on it from elsewhere.
    #[inline(always)]
    fn wrench(&self, g: f64, joint: &Jet2<S>, (load, at): Load<S>, torque: S) -> ((S, S), S) {
        let (m, c) = (self.mass, self.com);
        let mut f = (c.x.dd * m, (c.z.dd + S::cst(g)) * m);
        let mut moment = self.angular_acceleration * self.inertia - torque;
        f = (f.0 - load.0, f.1 - load.1);
        moment = moment - cross((at.0 - c.x.v, at.1 - c.z.v), load);
        moment = moment - cross(rel(joint, c), f);
        (f, moment)
    }
}

/// Newton–Euler up one leg: foot (with its ground contact), shin, thigh.
pub fn leg_wrenches(model: &Model, body: &Body, k: usize, contact: Contact) -> LegWrenches {
    let foot = &body.feet[k];
    let parts = (&body.foot_com[k], foot.angle.dd);
    leg_chain(
        model,
        &body.hip,
        &body.legs[k],
        &foot.ankle,
        parts,
        &contact,
    )
}

/// [`leg_wrenches`] from the leg's parts, on any [`Real`]: the hip, the
/// leg's pose, its ankle, its foot's centre of mass and `φ̈`, and the
/// ground contact.
#[inline(always)]
pub(crate) fn leg_chain<S: Real>(
    model: &Model,
    hip: &Jet2<S>,
    leg: &LegPose<S>,
    ankle: &Jet2<S>,
    (foot_com, foot_dd): (&Jet2<S>, S),
    contact: &Contact<S>,
) -> LegWrenches<S> {
    let r = &model.robot;
    let g = r.gravity;
    let (fa, ta) = Link {
        mass: r.foot.mass,
        inertia: r.foot.inertia,
        com: foot_com,
        angular_acceleration: foot_dd,
    }
    .wrench(
        g,
        ankle,
        (contact.force, (contact.x, contact.z)),
        S::cst(0.0),
    );
    let at = |p: &Jet2<S>| (p.x.v, p.z.v);
    // The foot pushes back on the shin with −f_A, −τ_A at the ankle.
    let (fk, tk) = Link {
        mass: r.shin.mass,
        inertia: r.shin.inertia,
        com: &leg.shin_com,
        angular_acceleration: leg.shin.acceleration(),
    }
    .wrench(g, &leg.knee, ((-fa.0, -fa.1), at(ankle)), -ta);
    let (fh, th) = Link {
        mass: r.thigh.mass,
        inertia: r.thigh.inertia,
        com: &leg.thigh_com,
        angular_acceleration: leg.thigh.acceleration(),
    }
    .wrench(g, hip, ((-fk.0, -fk.1), at(&leg.knee)), -tk);
    LegWrenches {
        ankle: (fa, ta),
        knee: (fk, tk),
        hip: (fh, th),
    }
}

/// The ground contacts of both feet at this instant (docs/model.md §7 contact
/// sets at a sample, split by [`split_reaction`]), the feet standing on the
/// footholds of the steady step.
pub fn contacts(model: &Model, body: &Body) -> Result<[Contact; 2]> {
    contacts_on(model, body, steady_footholds(model, &body.feet))
}

/// [`contacts`] with the feet on the footholds `holds` (absolute sole
/// points, as a whole walk places them).
pub fn contacts_on(model: &Model, body: &Body, holds: [(f64, f64); 2]) -> Result<[Contact; 2]> {
    let regions = foot_regions(model, &body.feet, holds);
    let force = body.reaction_force(model);
    Ok(split_on(model, force, body.zmp(model)?, regions, holds))
}

/// Each foot's own contact span on its foothold, along the ground (docs/model.md
/// §7, §10): it does not depend on the hip, so a stage keeps it.
pub fn foot_regions(model: &Model, feet: &[FootState; 2], holds: [(f64, f64); 2]) -> [Region; 2] {
    let f = &model.robot.foot;
    let eps = model.sampling.contact_tolerance;
    [0, 1].map(|k| contact_region_on(f, eps, &feet[k], None, &model.ground, holds[k]))
}

/// The reaction `force` at the ZMP `zmp` shared over the feet's
/// [`foot_regions`] on their footholds `holds`.
pub(crate) fn split_on(
    model: &Model,
    force: (f64, f64),
    zmp: f64,
    regions: [Region; 2],
    holds: [(f64, f64); 2],
) -> [Contact; 2] {
    let ground = &model.ground;
    if ground.is_level() {
        return split_reaction(force, zmp, regions);
    }
    // docs/model.md §10: the regions along the slope, or on stairs projected
    // onto the rear tread's plane along the ground force. A share acting at
    // a projected point has the same line of action as at its contact.
    let r = force.0 / force.1;
    let regions = [0, 1].map(|k| {
        let mut c = regions[k];
        if ground.is_stairs() && c.min <= c.max {
            c.min -= r * holds[k].1;
            c.max -= r * holds[k].1;
        }
        c
    });
    let mut out = split_reaction(force, zmp, regions);
    if ground.is_tilted() {
        for c in &mut out {
            (c.x, c.z) = (c.x * ground.cos, c.x * ground.sin);
        }
    }
    out
}

/// The footholds the feet of the steady step `k = 0` stand on: the left
/// (rear) foot on `P_0` before its swing, the right (front) one on `P_1`.
pub fn steady_footholds(model: &Model, feet: &[FootState; 2]) -> [(f64, f64); 2] {
    let before = |s: &FootState| matches!(s.phase, FootPhase::RestBefore | FootPhase::ToeOff);
    let hold = |s: &FootState, shift: f64| {
        let j = if before(s) { 0.0 } else { 2.0 };
        model.ground.foothold(j - shift)
    };
    [hold(&feet[0], 0.0), hold(&feet[1], 1.0)]
}

/// Joint torques of both legs (N·m) (left, right).
pub fn joint_torques(model: &Model, body: &Body) -> Result<[LegTorques; 2]> {
    joint_torques_on(model, body, steady_footholds(model, &body.feet))
}

/// [`joint_torques`] with the feet on the footholds `holds` (a whole walk's).
pub fn joint_torques_on(
    model: &Model,
    body: &Body,
    holds: [(f64, f64); 2],
) -> Result<[LegTorques; 2]> {
    let c = contacts_on(model, body, holds)?;
    Ok([
        leg_wrenches(model, body, 0, c[0]).torques(),
        leg_wrenches(model, body, 1, c[1]).torques(),
    ])
}

/// One value per joint (docs/api.md joint names).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, utoipa::ToSchema)]
pub struct JointPeaks {
    pub left_hip: f64,
    pub left_knee: f64,
    pub left_ankle: f64,
    pub right_hip: f64,
    pub right_knee: f64,
    pub right_ankle: f64,
    /// The lateral plane's joints (docs/model.md §11); absent in the
    /// sagittal model.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub left_hip_yaw: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub left_hip_roll: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub left_ankle_roll: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub right_hip_yaw: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub right_hip_roll: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub right_ankle_roll: Option<f64>,
}

impl JointPeaks {
    pub(crate) fn raise(&mut self, v: [f64; 6]) {
        let s = [
            &mut self.left_hip,
            &mut self.left_knee,
            &mut self.left_ankle,
            &mut self.right_hip,
            &mut self.right_knee,
            &mut self.right_ankle,
        ];
        for (slot, x) in s.into_iter().zip(v) {
            *slot = slot.max(x.abs());
        }
    }

    /// The lateral joints `[hip_yaw, hip_roll, ankle_roll]` of the left leg
    /// then the right.
    pub(crate) fn raise_lateral(&mut self, v: [f64; 6]) {
        let s = [
            &mut self.left_hip_yaw,
            &mut self.left_hip_roll,
            &mut self.left_ankle_roll,
            &mut self.right_hip_yaw,
            &mut self.right_hip_roll,
            &mut self.right_ankle_roll,
        ];
        for (slot, x) in s.into_iter().zip(v) {
            *slot = Some(slot.unwrap_or(0.0).max(x.abs()));
        }
    }
}

/// Joint torques and angular velocities at the samples.
#[derive(Debug, Clone, Default, PartialEq, Serialize, utoipa::ToSchema)]
pub struct ActuatorSeries {
    pub t: Vec<f64>,
    /// N·m
    pub torque: JointSeries,
    /// rad/s
    pub velocity: JointSeries,
}

/// What the actuators must deliver (the paper's Fig. 9).
#[derive(Debug, Clone, Default, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Actuators {
    /// Largest |torque| per joint over the samples (N·m).
    pub peak_torque: JointPeaks,
    /// Largest |angular velocity| per joint over the samples (rad/s).
    pub peak_velocity: JointPeaks,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub series: Option<ActuatorSeries>,
}

impl Actuators {
    /// Adds one sample at time `t`.
    pub fn record(&mut self, t: f64, body: &Body, torques: &[LegTorques; 2]) {
        let [l, r] = torques;
        let tau = [l.hip, l.knee, l.ankle, r.hip, r.knee, r.ankle];
        let [jl, jr] = body.joint_rates();
        let vel = [jl[0], jl[1], jl[2], jr[0], jr[1], jr[2]];
        self.record_values(t, tau, vel);
    }

    /// Adds one sample at time `t` of the torques `tau` and velocities `vel`
    /// of [`JointPeaks::raise`]'s joints.
    pub(crate) fn record_values(&mut self, t: f64, tau: [f64; 6], vel: [f64; 6]) {
        self.peak_torque.raise(tau);
        self.peak_velocity.raise(vel);
        if let Some(s) = self.series.as_mut() {
            s.t.push(t);
            for (js, v) in [(&mut s.torque, tau), (&mut s.velocity, vel)] {
                js.left_hip.push(v[0]);
                js.left_knee.push(v[1]);
                js.left_ankle.push(v[2]);
                js.right_hip.push(v[3]);
                js.right_knee.push(v[4]);
                js.right_ankle.push(v[5]);
            }
        }
    }
}

/// Both feet of the steady step `k = 0` at step-local `t` (docs/model.md §3).
pub fn steady_feet(model: &Model, feet: &FootTrajectory, t: f64, side: Side) -> [FootState; 2] {
    let left = feet.state(t, side);
    let mut right = feet.state(t + model.gait.step_period, side);
    right.ankle.x = right.ankle.x - Jet::constant(model.gait.step_length);
    if model.ground.rise != 0.0 {
        right.ankle.z = right.ankle.z - Jet::constant(model.ground.rise);
    }
    [left, right]
}

/// Torques and velocities of the hip `hip` at the sampled times `t` with
/// both feet as given (docs/model.md §7's sides).
pub fn sampled_actuators(
    model: &Model,
    samples: impl IntoIterator<Item = (f64, [FootState; 2])>,
    hip: &HipTrajectory,
    with_series: bool,
) -> Result<Actuators> {
    let mut out = Actuators {
        series: with_series.then(ActuatorSeries::default),
        ..Actuators::default()
    };
    for (t, feet) in samples {
        let body = Body::new(model, hip.eval(t), feet, t)?;
        out.record(t, &body, &joint_torques(model, &body)?);
    }
    Ok(out)
}
