//! One steady period evaluated exactly as MODEL.md §7 defines it.
//!
//! [`Stage`] holds everything that does not depend on the hip: the
//! evaluation instants (samples, contact-switch instants, one-sided phase
//! limits), the feet at each, their share of the ZMP sums and the stable
//! region. A search builds it once and calls [`Stage::margin`] per hip; the
//! foot trajectories never change with the hip knots.

use crate::error::{Error, Leg, Result};
use crate::foot::{FootPhase, FootState, FootTrajectory, Side, KNOT_TOLERANCE};
use crate::hip::HipTrajectory;
use crate::jet::{Jet, Jet2};
use crate::kinematics::{joint_angles, leg_ik, JointAngles, LegPose};
use crate::model::{Foot, HipKnots, Model};
use crate::report::{AccelerationJumps, InstantKind, MarginReport, Report, Series, Warning};
use crate::zmp::{Region, ZmpSums};

/// Bracketing grid for contact switches and swing minima [s] (MODEL.md §7).
const ROOT_GRID: f64 = 1e-4;
/// Width to which those roots are refined [s].
const ROOT_TOLERANCE: f64 = 1e-9;

/// A heel or a toe.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Point {
    Heel,
    Toe,
}

/// One evaluation instant with its hip-independent state.
#[derive(Debug, Clone, Copy)]
struct Instant {
    t: f64,
    kind: InstantKind,
    /// Index into the samples, for the mean and the series.
    sample: Option<usize>,
    /// Left (rear, then swinging) and right (front) foot, step-local x.
    feet: [FootState; 2],
    /// The feet's share of the ZMP sums.
    feet_zmp: ZmpSums,
    region: Region,
}

/// The hip-independent part of an evaluation: build once per model.
#[derive(Debug, Clone)]
pub struct Stage {
    model: Model,
    feet: FootTrajectory,
    /// Sorted by time; ties: left limit, contact switch, then the rest.
    instants: Vec<Instant>,
    events: Vec<f64>,
    pivot_error: f64,
    swing_clearance: Option<f64>,
    jumps: AccelerationJumps,
}

/// The margin of one hip and where it is attained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarginSummary {
    pub min: f64,
    pub min_time: f64,
    pub min_kind: InstantKind,
    pub mean: f64,
}

impl Stage {
    pub fn new(model: &Model) -> Stage {
        let feet = FootTrajectory::new(&model.robot, &model.gait);
        let g = &model.gait;
        let (th, td, tc) = (g.heel_off_delay, g.double_support, g.step_period);
        let n = model.samples;
        let mut stage = Stage {
            model: *model,
            jumps: {
                let [start, end] = feet.acceleration_jumps();
                AccelerationJumps { start, end }
            },
            feet,
            instants: Vec::with_capacity(n + 12),
            events: Vec::new(),
            pivot_error: 0.0,
            swing_clearance: None,
        };
        let boundaries = [0.0, th, td, tc];
        for i in 0..=n {
            let mut t = tc * i as f64 / n as f64;
            let side = if i == n { Side::Left } else { Side::Right };
            let mut kind = InstantKind::Sample;
            if let Some(&b) = boundaries
                .iter()
                .find(|&&b| (t - b).abs() <= KNOT_TOLERANCE)
            {
                t = b;
                kind = match side {
                    Side::Left => InstantKind::PhaseBoundaryLeft,
                    Side::Right => InstantKind::PhaseBoundaryRight,
                };
            }
            stage.push(t, side, kind, Some(i), None);
        }
        let mut limits = vec![(0.0, Side::Right)];
        if th > 0.0 {
            limits.extend([(th, Side::Left), (th, Side::Right)]);
        }
        limits.extend([(td, Side::Left), (td, Side::Right), (tc, Side::Left)]);
        for (t, side) in limits {
            let kind = match side {
                Side::Left => InstantKind::PhaseBoundaryLeft,
                Side::Right => InstantKind::PhaseBoundaryRight,
            };
            if !stage.instants.iter().any(|i| i.t == t && i.kind == kind) {
                stage.push(t, side, kind, None, None);
            }
        }
        stage.add_contact_switches();
        stage.pivot_error = stage.measure_pivot_error();
        stage.swing_clearance = stage.measure_swing_clearance();
        stage.instants.sort_by(|a, b| {
            let rank = |k: InstantKind| match k {
                InstantKind::PhaseBoundaryLeft => 0,
                InstantKind::ContactSwitch => 1,
                _ => 2,
            };
            a.t.total_cmp(&b.t).then(rank(a.kind).cmp(&rank(b.kind)))
        });
        stage
    }

    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Both feet at step-local `t` (left: rear then swinging; right: front).
    fn feet_at(&self, t: f64, side: Side) -> [FootState; 2] {
        let d = self.model.gait.step_length;
        let left = self.feet.state(t, side);
        let mut right = self.feet.state(t + self.model.gait.step_period, side);
        right.ankle.x = right.ankle.x - Jet::constant(d);
        [left, right]
    }

    fn push(
        &mut self,
        t: f64,
        side: Side,
        kind: InstantKind,
        sample: Option<usize>,
        leaving: Option<(usize, Point)>,
    ) {
        let feet = self.feet_at(t, side);
        let r = &self.model.robot;
        let mut feet_zmp = ZmpSums::default();
        for f in &feet {
            let com = f.com(&r.foot);
            feet_zmp.add(r.foot.mass, r.foot.inertia, &com, f.angle.dd, r.gravity);
        }
        let region = self.region(&feet, leaving);
        self.instants.push(Instant {
            t,
            kind,
            sample,
            feet,
            feet_zmp,
            region,
        });
    }

    /// The stable region of MODEL.md §7; `leaving` is a point that is
    /// crossing `ε` at this instant and so does not count.
    fn region(&self, feet: &[FootState; 2], leaving: Option<(usize, Point)>) -> Region {
        let f = &self.model.robot.foot;
        let eps = self.model.sampling.contact_tolerance;
        let mut region = Region::EMPTY;
        for (k, s) in feet.iter().enumerate() {
            let own = leaving.filter(|&(i, _)| i == k).map(|(_, p)| p);
            region.merge(contact_region(f, eps, s, own));
        }
        region
    }

    /// Sign changes of `h − ε` of the rear heel over the toe-off roll and of
    /// the front toe over the heel-strike roll.
    fn add_contact_switches(&mut self) {
        let g = self.model.gait;
        let f = self.model.robot.foot;
        let eps = self.model.sampling.contact_tolerance;
        let rolls = [
            (0usize, Point::Heel, g.heel_off_delay, g.double_support),
            (1usize, Point::Toe, 0.0, g.double_support),
        ];
        let mut found = Vec::new();
        for (foot, point, a, b) in rolls {
            let height = |t: f64| {
                let s = self.feet_at(t, Side::Right);
                let s = s[foot];
                let p = match point {
                    Point::Heel => s.heel(&f),
                    Point::Toe => s.toe(&f),
                };
                p.z.v - eps
            };
            for t in sign_changes(&height, a, b, false) {
                found.push((t, foot, point));
            }
        }
        found.sort_by(|x, y| x.0.total_cmp(&y.0));
        for (t, foot, point) in found {
            self.events.push(t);
            self.push(
                t,
                Side::Right,
                InstantKind::ContactSwitch,
                None,
                Some((foot, point)),
            );
        }
    }

    fn measure_pivot_error(&self) -> f64 {
        let f = &self.model.robot.foot;
        let mut worst: f64 = 0.0;
        for i in self.instants.iter().filter(|i| i.sample.is_some()) {
            for s in &i.feet {
                match s.phase {
                    FootPhase::ToeOff => worst = worst.max(s.toe(f).z.v.abs()),
                    FootPhase::HeelStrike => worst = worst.max(s.heel(f).z.v.abs()),
                    _ => {}
                }
            }
        }
        worst
    }

    /// Smallest heel or toe height of the swing foot at an interior local
    /// minimum on `(T_d, T_c)`.
    fn measure_swing_clearance(&self) -> Option<f64> {
        let g = &self.model.gait;
        let f = &self.model.robot.foot;
        let mut best: Option<f64> = None;
        for point in [Point::Heel, Point::Toe] {
            let jet = |t: f64| {
                let s = self.feet.spline_state(t, FootPhase::Swing);
                match point {
                    Point::Heel => s.heel(f).z,
                    Point::Toe => s.toe(f).z,
                }
            };
            let slope = |t: f64| jet(t).d;
            for t in sign_changes(&slope, g.double_support, g.step_period, true) {
                let h = jet(t).v;
                best = Some(best.map_or(h, |b: f64| b.min(h)));
            }
        }
        best
    }

    /// Minimum and mean margin of `hip`: no allocation, for searches.
    pub fn margin(&self, hip: &HipTrajectory) -> Result<MarginSummary> {
        self.run(hip, |_, _, _, _, _, _| {})
    }

    /// The full report of `hip`, with the series on request.
    pub fn evaluate(&self, hip: &HipTrajectory, with_series: bool) -> Result<Report> {
        let mut series = with_series.then(|| {
            let mut s = Series::default();
            s.t.reserve(self.model.samples + 1);
            s
        });
        let summary = self.run(hip, |inst, hip_x, zmp, legs, joints, d| {
            if let Some(s) = series.as_mut() {
                push_sample(s, inst, hip_x, zmp, legs, joints, d);
            }
        })?;
        let mut warnings = Vec::new();
        if let Some(c) = self.swing_clearance.filter(|&c| c < 0.0) {
            warnings.push(Warning {
                code: "swing_collision",
                message: format!("the swing foot goes {:.4} m below the ground", -c),
                time: None,
            });
        }
        Ok(Report {
            margin: MarginReport {
                min: summary.min,
                min_time: summary.min_time,
                min_kind: summary.min_kind,
                mean: summary.mean,
                pivot_error: self.pivot_error,
                swing_clearance: self.swing_clearance,
                events: self.events.clone(),
                warnings,
                heel_off_delay: self.model.gait.heel_off_delay,
                acceleration_jumps: self.jumps,
            },
            series,
            actuators: None,
            walk: None,
        })
    }

    /// The per-instant loop; `visit` sees each sample's state.
    fn run(
        &self,
        hip: &HipTrajectory,
        mut visit: impl FnMut(&Instant, f64, f64, &[LegPose; 2], &[JointAngles; 2], f64),
    ) -> Result<MarginSummary> {
        let r = &self.model.robot;
        let g = &self.model.gait;
        let grav = r.gravity;
        let (st, ct) = g.trunk_angle.sin_cos();
        let trunk_offset = (
            r.trunk.com_ratio * r.trunk.length * ct,
            r.trunk.com_ratio * r.trunk.length * st,
        );
        let z_h = Jet::constant(g.hip_height);
        let mut best: Option<(f64, f64, InstantKind)> = None;
        let mut sum = 0.0;
        let mut count = 0usize;
        for inst in &self.instants {
            let x_h = hip.eval(inst.t);
            let h = Jet2::new(x_h, z_h);
            let left = leg_ik(r, h, inst.feet[0].ankle, Leg::Left, inst.t)?;
            let right = leg_ik(r, h, inst.feet[1].ankle, Leg::Right, inst.t)?;
            let mut s = inst.feet_zmp;
            let trunk = Jet2::new(
                x_h + Jet::constant(trunk_offset.0),
                Jet::constant(g.hip_height + trunk_offset.1),
            );
            s.add(r.trunk.mass, r.trunk.inertia, &trunk, 0.0, grav);
            for leg in [&left, &right] {
                s.add(
                    r.thigh.mass,
                    r.thigh.inertia,
                    &leg.thigh_com,
                    leg.thigh_angle.dd,
                    grav,
                );
                s.add(
                    r.shin.mass,
                    r.shin.inertia,
                    &leg.shin_com,
                    leg.shin_angle.dd,
                    grav,
                );
            }
            if s.den.is_nan() || s.den <= 0.0 {
                return Err(Error::Airborne {
                    time: inst.t,
                    vertical_force: s.den,
                });
            }
            let zmp = s.x();
            let d = inst.region.margin(zmp);
            if best.is_none_or(|(b, _, _)| d < b) {
                best = Some((d, inst.t, inst.kind));
            }
            if inst.sample.is_some() {
                sum += d;
                count += 1;
                let legs = [left, right];
                let joints = [
                    joint_angles(&left, g.trunk_angle, inst.feet[0].angle),
                    joint_angles(&right, g.trunk_angle, inst.feet[1].angle),
                ];
                visit(inst, x_h.v, zmp, &legs, &joints, d);
            }
        }
        let (min, min_time, min_kind) = best.expect("a period has at least two samples");
        Ok(MarginSummary {
            min,
            min_time,
            min_kind,
            mean: sum / count as f64,
        })
    }
}

fn push_sample(
    s: &mut Series,
    inst: &Instant,
    hip_x: f64,
    zmp: f64,
    _legs: &[LegPose; 2],
    joints: &[JointAngles; 2],
    d: f64,
) {
    s.t.push(inst.t);
    s.zmp_x.push(zmp);
    s.region_min.push(inst.region.min);
    s.region_max.push(inst.region.max);
    s.margin.push(d);
    s.hip_x.push(hip_x);
    for (fs, out) in inst.feet.iter().zip([&mut s.left, &mut s.right]) {
        out.x.push(fs.ankle.x.v);
        out.z.push(fs.ankle.z.v);
        out.angle.push(fs.angle.v);
    }
    let [l, r] = joints;
    for (series, pick) in [
        (&mut s.joints, (|j: Jet| j.v) as fn(Jet) -> f64),
        (&mut s.joint_velocities, |j: Jet| j.d),
        (&mut s.joint_accelerations, |j: Jet| j.dd),
    ] {
        series.left_hip.push(pick(l.hip));
        series.left_knee.push(pick(l.knee));
        series.left_ankle.push(pick(l.ankle));
        series.right_hip.push(pick(r.hip));
        series.right_knee.push(pick(r.knee));
        series.right_ankle.push(pick(r.ankle));
    }
}

/// The x span of one foot's contact points (MODEL.md §7), `Region::EMPTY`
/// for a swinging foot; `leaving` is a point crossing `ε` at this instant,
/// which does not count.
pub fn contact_region(f: &Foot, eps: f64, s: &FootState, leaving: Option<Point>) -> Region {
    let heel = s.heel(f);
    let toe = s.toe(f);
    let counts = |p: Point, z: f64| leaving != Some(p) && z <= eps;
    let mut region = Region::EMPTY;
    match s.phase {
        FootPhase::RestBefore | FootPhase::RestAfter => {
            region.include(heel.x.v);
            region.include(toe.x.v);
        }
        FootPhase::ToeOff => {
            region.include(toe.x.v);
            if counts(Point::Heel, heel.z.v) {
                region.include(heel.x.v);
            }
        }
        FootPhase::HeelStrike => {
            region.include(heel.x.v);
            if counts(Point::Toe, toe.z.v) {
                region.include(toe.x.v);
            }
        }
        FootPhase::Swing => {}
    }
    region
}

/// Roots of `f` on `[a, b]` where it strictly changes sign between points of
/// the fixed [`ROOT_GRID`], refined by bisection to [`ROOT_TOLERANCE`]. With
/// `rising_only`, only − to + changes count (local minima of a height when
/// `f` is its slope).
pub(crate) fn sign_changes(f: &impl Fn(f64) -> f64, a: f64, b: f64, rising_only: bool) -> Vec<f64> {
    let mut roots = Vec::new();
    let steps = ((b - a) / ROOT_GRID).ceil() as usize;
    let at = |i: usize| {
        if i >= steps {
            b
        } else {
            a + i as f64 * ROOT_GRID
        }
    };
    let mut t0 = a;
    let mut f0 = f(t0);
    for i in 1..=steps {
        let t1 = at(i);
        let f1 = f(t1);
        let crosses = (f0 < 0.0 && f1 > 0.0) || (!rising_only && f0 > 0.0 && f1 < 0.0);
        if crosses {
            let (mut lo, mut hi, flo) = (t0, t1, f0);
            while hi - lo > ROOT_TOLERANCE {
                let mid = 0.5 * (lo + hi);
                let fm = f(mid);
                if (fm < 0.0) == (flo < 0.0) && fm != 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            roots.push(0.5 * (lo + hi));
        }
        t0 = t1;
        f0 = f1;
    }
    roots
}

/// Evaluates the paper's two-knot hip `(x_sd, x_ed)` on a validated model.
pub fn evaluate(model: &Model, hip: HipKnots, with_series: bool) -> Result<Report> {
    validate_hip(hip)?;
    let stage = Stage::new(model);
    let hip = HipTrajectory::two_knot(&model.gait, hip);
    let mut report = stage.evaluate(&hip, with_series)?;
    report.actuators = Some(crate::dynamics::steady_actuators(model, &hip, with_series)?);
    Ok(report)
}

/// Hip knots must be finite; any finite value is allowed (API.md).
pub fn validate_hip(hip: HipKnots) -> Result<()> {
    for (name, v) in [("hip.x_sd", hip.x_sd), ("hip.x_ed", hip.x_ed)] {
        if !v.is_finite() {
            return Err(Error::field(
                name,
                format!("must be a finite number, got {v}"),
            ));
        }
    }
    Ok(())
}
