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
use crate::jet::{Dual3, Jet, Jet2, Scalar};
use crate::kinematics::{joint_angles, leg_ik, LegPose};
use crate::model::{Foot, HipKnots, Model};
use crate::report::{
    AccelerationJumps, InstantKind, MarginReport, Report, Sample, Series, Warning,
};
use crate::zmp::{Region, ZmpSums};

/// Bracketing grid for contact switches and swing minima [s] (MODEL.md §7).
const ROOT_GRID: f64 = 1e-4;
/// Magnitude below which a bracketing value counts as zero (no sign).
const SIGN_FLOOR: f64 = 1e-12;
/// Width to which those roots are refined [s].
const ROOT_TOLERANCE: f64 = 1e-9;

/// A heel or a toe.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Point {
    Heel,
    Toe,
}

impl Point {
    /// Signed distance along the sole from below the ankle.
    fn along(self, f: &crate::model::Foot) -> f64 {
        match self {
            Point::Heel => -f.heel_length,
            Point::Toe => f.toe_length,
        }
    }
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
    pivot_slip: f64,
    liftoff_velocity: [f64; 2],
    touchdown_velocity: [f64; 2],
    swing_clearance: Option<f64>,
    jumps: AccelerationJumps,
    /// Trunk centre of mass relative to the hip in x, and its height [m].
    trunk_com: (f64, f64),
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
            pivot_slip: 0.0,
            liftoff_velocity: [0.0; 2],
            touchdown_velocity: [0.0; 2],
            swing_clearance: None,
            trunk_com: {
                let (s, c) = g.trunk_angle.sin_cos();
                let reach = model.robot.trunk.com_ratio * model.robot.trunk.length;
                (reach * c, g.hip_height + reach * s)
            },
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
        (stage.pivot_error, stage.pivot_slip) = stage.measure_pivot();
        (stage.liftoff_velocity, stage.touchdown_velocity) = stage.measure_contact_velocities();
        stage.swing_clearance = stride_clearance(&stage.feet, &model.robot.foot);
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
        let f = self.model.robot.foot;
        let eps = self.model.sampling.contact_tolerance;
        let tc = self.model.gait.step_period;
        let (heel, toe) = stride_switches(&self.feet, &f, eps);
        // The rear (left) foot is at stride time t, the front one at t + T_c.
        let mut found: Vec<(f64, usize, Point)> = heel
            .into_iter()
            .map(|t| (t, 0, Point::Heel))
            .chain(toe.into_iter().map(|t| (t - tc, 1, Point::Toe)))
            .collect();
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

    /// Largest |height| and |horizontal slip| of the pivot (toe in
    /// toe-off, heel in heel strike) over the samples.
    fn measure_pivot(&self) -> (f64, f64) {
        let f = &self.model.robot.foot;
        let (toe_x, heel_x) = self.feet.pivots();
        // Step-local x of each foot's pivots (the right foot is one step on).
        let shift = [0.0, self.model.gait.step_length];
        let (mut height, mut slip) = (0.0f64, 0.0f64);
        for i in self.instants.iter().filter(|i| i.sample.is_some()) {
            for (k, s) in i.feet.iter().enumerate() {
                let (p, rest_x) = match s.phase {
                    FootPhase::ToeOff => (s.toe(f), toe_x),
                    FootPhase::HeelStrike => (s.heel(f), heel_x),
                    _ => continue,
                };
                height = height.max(p.z.v.abs());
                slip = slip.max((p.x.v - (rest_x - shift[k])).abs());
            }
        }
        (height, slip)
    }

    /// Velocity `(ẋ, ż)` of the swing foot's toe as it leaves the ground
    /// (`T_d⁺`) and of its heel as it lands (`T_c⁻`) [m/s].
    fn measure_contact_velocities(&self) -> ([f64; 2], [f64; 2]) {
        let f = &self.model.robot.foot;
        let g = &self.model.gait;
        let lift = self
            .feet
            .spline_state(g.double_support, FootPhase::Swing)
            .toe(f);
        let land = self
            .feet
            .spline_state(g.step_period, FootPhase::Swing)
            .heel(f);
        ([lift.x.d, lift.z.d], [land.x.d, land.z.d])
    }

    /// Minimum and mean margin of `hip`: no allocation, for searches.
    pub fn margin(&self, hip: &HipTrajectory) -> Result<MarginSummary> {
        self.run(hip, |_, _, _, _, _| {})
    }

    /// The full report of `hip`, with the series on request.
    pub fn evaluate(&self, hip: &HipTrajectory, with_series: bool) -> Result<Report> {
        let mut series = with_series.then(|| {
            let mut s = Series::default();
            s.t.reserve(self.model.samples + 1);
            s
        });
        let trunk = self.model.gait.trunk_angle;
        let summary = self.run(hip, |inst, hip_x, zmp, legs, d| {
            if let Some(s) = series.as_mut() {
                push_sample(s, inst, hip_x, zmp, legs, trunk, d);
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
                pivot_slip: self.pivot_slip,
                liftoff_velocity: self.liftoff_velocity,
                touchdown_velocity: self.touchdown_velocity,
                foot_model: self.model.gait.foot_model,
                stride_ends: self.model.gait.stride_ends,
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

    /// The ZMP at one instant for the hip jet `x_h` (any scalar: plain, or
    /// carrying gradients for the optimiser), with both legs solved.
    #[inline]
    fn zmp_at<S: Scalar>(&self, inst: &Instant, x_h: Jet<S>) -> Result<(S, [LegPose<S>; 2])> {
        let r = &self.model.robot;
        let g = &self.model.gait;
        let grav = r.gravity;
        let h = Jet2::new(x_h, Jet::constant(g.hip_height));
        let left = leg_ik(r, h, inst.feet[0].ankle.lift(), Leg::Left, inst.t)?;
        let right = leg_ik(r, h, inst.feet[1].ankle.lift(), Leg::Right, inst.t)?;
        let mut s = inst.feet_zmp.lift::<S>();
        let trunk = Jet2::new(
            x_h + Jet::constant(self.trunk_com.0),
            Jet::constant(self.trunk_com.1),
        );
        s.add(r.trunk.mass, r.trunk.inertia, &trunk, S::cst(0.0), grav);
        for leg in [&left, &right] {
            let (th, sh) = (&r.thigh, &r.shin);
            s.add(
                th.mass,
                th.inertia,
                &leg.thigh_com,
                leg.thigh.acceleration(),
                grav,
            );
            s.add(
                sh.mass,
                sh.inertia,
                &leg.shin_com,
                leg.shin.acceleration(),
                grav,
            );
        }
        // `den` is never NaN here: every input is finite and every pose reachable.
        if s.den.value() <= 0.0 {
            return Err(Error::Airborne {
                time: inst.t,
                vertical_force: s.den.value(),
            });
        }
        Ok((s.x(), [left, right]))
    }

    /// The per-instant loop; `visit` sees each sample's state.
    fn run(
        &self,
        hip: &HipTrajectory,
        mut visit: impl FnMut(&Instant, f64, f64, &[LegPose; 2], f64),
    ) -> Result<MarginSummary> {
        let mut best: Option<(f64, f64, InstantKind)> = None;
        let mut sum = 0.0;
        let mut count = 0usize;
        for inst in &self.instants {
            let x_h = hip.eval(inst.t);
            let (zmp, legs) = self.zmp_at(inst, x_h)?;
            let d = inst.region.margin(zmp);
            if best.is_none_or(|(b, _, _)| d < b) {
                best = Some((d, inst.t, inst.kind));
            }
            if inst.sample.is_some() {
                sum += d;
                count += 1;
                visit(inst, x_h.v, zmp, &legs, d);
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

    /// The `N + 1` samples in order: step-local time and both feet.
    pub fn samples(&self) -> impl Iterator<Item = (f64, [FootState; 2])> + '_ {
        self.instants
            .iter()
            .filter(|i| i.sample.is_some())
            .map(|i| (i.t, i.feet))
    }

    /// Step-local times of every evaluation instant, in order.
    pub fn instant_times(&self) -> impl Iterator<Item = f64> + '_ {
        self.instants.iter().map(|i| i.t)
    }

    /// The margin model of MODEL.md §9 at `hip`: per evaluation instant, the
    /// gaps to the region's bounds and the exact gradient of `x_zmp` and of
    /// both hip–ankle distances with respect to the hip's `(x_h, ẋ_h, ẍ_h)`
    /// there (forward-mode duals through the leg chain).
    pub fn linearise(&self, hip: &HipTrajectory) -> Result<Vec<Linearisation>> {
        let z_h = self.model.gait.hip_height;
        self.instants
            .iter()
            .map(|inst| {
                let x = hip.eval(inst.t);
                let seeded = Jet::new(
                    Dual3::seed(x.v, 0),
                    Dual3::seed(x.d, 1),
                    Dual3::seed(x.dd, 2),
                );
                let (zmp, _) = self.zmp_at(inst, seeded)?;
                let leg = |k: usize| {
                    let a = &inst.feet[k].ankle;
                    let (dx, dz) = (x.v - a.x.v, z_h - a.z.v);
                    let l = dx.hypot(dz);
                    (l, dx / l)
                };
                Ok(Linearisation {
                    t: inst.t,
                    lower: zmp.v - inst.region.min,
                    upper: inst.region.max - zmp.v,
                    zmp_gradient: zmp.g,
                    legs: [leg(0), leg(1)],
                })
            })
            .collect()
    }
}

/// One row of the optimiser's linear margin model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linearisation {
    /// step-local time [s]
    pub t: f64,
    /// `x_zmp − x_min` [m]
    pub lower: f64,
    /// `x_max − x_zmp` [m]
    pub upper: f64,
    /// `∂x_zmp/∂(x_h, ẋ_h, ẍ_h)` [1, s, s²]
    pub zmp_gradient: [f64; 3],
    /// Per leg: hip–ankle distance `ℓ` [m] and `∂ℓ/∂x_h`.
    pub legs: [(f64, f64); 2],
}

fn push_sample(
    s: &mut Series,
    inst: &Instant,
    hip_x: f64,
    zmp: f64,
    legs: &[LegPose; 2],
    trunk_angle: f64,
    d: f64,
) {
    s.push(Sample {
        t: inst.t,
        hip_x,
        zmp,
        region: inst.region,
        margin: d,
        feet: &inst.feet,
        joints: [0, 1].map(|k| joint_angles(&legs[k], trunk_angle, inst.feet[k].angle)),
    });
}

/// Contact switches of one stride in stride time (MODEL.md §7): where the
/// heel crosses `ε` during toe-off and where the toe crosses it during heel
/// strike, bracketed on the fixed grid of each roll.
pub fn stride_switches(traj: &FootTrajectory, f: &Foot, eps: f64) -> (Vec<f64>, Vec<f64>) {
    let [th, td, tc, end] = traj.bounds();
    let roll = |point: Point, phase: FootPhase, a: f64, b: f64| {
        let along = point.along(f);
        let height = |t: f64| traj.spline_state(t, phase).sole_point(f, along).z.v - eps;
        let (lip, _) = traj.height_bounds(along, a, b, phase);
        sign_changes(&height, a, b, false, lip)
    };
    (
        roll(Point::Heel, FootPhase::ToeOff, th, td),
        roll(Point::Toe, FootPhase::HeelStrike, tc, end),
    )
}

/// Smallest heel or toe height of a stride's swing foot at an interior local
/// minimum on `(T_d, T_c)` (MODEL.md §7); `None` when there is none.
pub fn stride_clearance(traj: &FootTrajectory, f: &Foot) -> Option<f64> {
    let [_, a, b, _] = traj.bounds();
    let mut best: Option<f64> = None;
    for point in [Point::Heel, Point::Toe] {
        let along = point.along(f);
        let height = |t: f64| {
            traj.spline_state(t, FootPhase::Swing)
                .sole_point(f, along)
                .z
        };
        let (_, lip) = traj.height_bounds(along, a, b, FootPhase::Swing);
        for t in sign_changes(&|t| height(t).d, a, b, true, lip) {
            let h = height(t).v;
            best = Some(best.map_or(h, |m: f64| m.min(h)));
        }
    }
    best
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

/// Roots of `f` on `[a, b]` where it strictly changes sign between
/// consecutive points of the fixed [`ROOT_GRID`] (MODEL.md §7), refined by
/// bisection to [`ROOT_TOLERANCE`]. With `rising_only`, only − to + changes
/// count (local minima of a height when `f` is its slope).
///
/// `lipschitz` bounds `|f'|` on `[a, b]`: from a grid point with value `f_i`
/// no grid point closer than `|f_i|/lipschitz` can have the other sign, so
/// those are skipped. The roots found are exactly the dense grid's.
fn sign_changes(
    f: &impl Fn(f64) -> f64,
    a: f64,
    b: f64,
    rising_only: bool,
    lipschitz: f64,
) -> Vec<f64> {
    let mut roots = Vec::new();
    let steps = ((b - a) / ROOT_GRID).ceil() as usize;
    let at = |i: usize| {
        if i >= steps {
            b
        } else {
            a + i as f64 * ROOT_GRID
        }
    };
    // Guard the bound against rounding; a zero bound means f is constant.
    let reach = lipschitz * (1.0 + 1e-9) * ROOT_GRID + f64::MIN_POSITIVE;
    let mut i = 0;
    let mut f0 = f(a);
    while i < steps {
        let skip = (f0.abs() / reach).floor();
        let j = if skip >= 2.0 {
            (i + skip as usize).min(steps)
        } else {
            i + 1
        };
        let f1 = f(at(j));
        // Values within rounding of zero have no sign: a height that starts
        // flat (a foot leaving rest) is not a crossing.
        let (neg, pos) = (
            f0 < -SIGN_FLOOR && f1 > SIGN_FLOOR,
            f0 > SIGN_FLOOR && f1 < -SIGN_FLOOR,
        );
        let crosses = neg || (!rising_only && pos);
        if crosses {
            // Every grid point before j has f0's sign: bracket [t_{j-1}, t_j].
            let (mut lo, mut hi) = (at(j - 1), at(j));
            while hi - lo > ROOT_TOLERANCE {
                let mid = 0.5 * (lo + hi);
                let fm = f(mid);
                if fm != 0.0 && (fm < 0.0) == (f0 < 0.0) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            roots.push(0.5 * (lo + hi));
        }
        i = j;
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
    report.actuators = Some(crate::dynamics::stage_actuators(&stage, &hip, with_series)?);
    Ok(report)
}

/// Hip knots must be finite; any finite value is allowed (API.md).
pub fn validate_hip(hip: HipKnots) -> Result<()> {
    for (name, v) in [("hip.x_sd", hip.x_sd), ("hip.x_ed", hip.x_ed)] {
        if !v.is_finite() {
            return Err(Error::field(
                name,
                format!("must be a finite number, got {}", crate::error::Shown(v)),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn skipping_finds_exactly_the_dense_grids_roots() {
        let f = |t: f64| (40.0 * t).sin() * (3.0 * t).cos() - 0.3;
        // |f'| ≤ 40 + 3
        for rising in [false, true] {
            let dense = sign_changes(&f, 0.013, 1.7, rising, f64::INFINITY);
            let fast = sign_changes(&f, 0.013, 1.7, rising, 43.0);
            assert!(dense.len() > 5, "{dense:?}");
            assert_eq!(dense, fast);
        }
    }
}
