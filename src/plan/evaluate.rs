//! One steady period evaluated exactly as docs/model.md §7 defines it.
//!
//! [`Stage`] holds everything that does not depend on the hip: the
//! evaluation instants (samples, contact-switch instants, one-sided phase
//! limits), the feet at each, their share of the ZMP sums and the stable
//! region. A search builds it once and calls [`Stage::margin`] per hip; the
//! foot trajectories never change with the hip knots.

use crate::model::error::{Error, Leg, Result};
use crate::model::jet::{Dual3, Jet, Jet2, Lanes, Real, Scalar, LANES};
use crate::model::{HipKnots, Model};
use crate::motion::contact::{
    contact_region_on, stride_clearance, stride_switches, terrain_clearance, Point,
    COLLISION_TOLERANCE,
};
use crate::motion::dynamics::{
    foot_regions, joint_rates, joint_torques, leg_chain, links, reaction_force, split_on,
    steady_footholds, zmp_sums, ActuatorSeries, Actuators, Body, Contact,
};
use crate::motion::foot::{FootPhase, FootState, FootTrajectory, Side, KNOT_TOLERANCE};
use crate::motion::hip::HipTrajectory;
use crate::motion::kinematics::{joint_angles, leg_ik, leg_pose, within_reach, LegPose, Span};
use crate::motion::zmp::{Region, ZmpSums};
use crate::plan::report::{AccelerationJumps, InstantKind, MarginReport, Sample, Series, Warning};
use serde::Serialize;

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
    /// The feet's centres of mass and, at a sample, the contact spans the
    /// actuators' Newton–Euler pass splits the reaction over, with the
    /// footholds of the steady step they stand on.
    foot_com: [Jet2; 2],
    foot_regions: [Region; 2],
    foot_holds: [(f64, f64); 2],
    region: Region,
    /// Each foot's own contact span and the height `z_j` of its foothold:
    /// on stairs the region is projected along the ground force from these
    /// (docs/model.md §10).
    contacts: [Region; 2],
    treads: [f64; 2],
    /// The heel or toe crossing `ε` at a contact switch (it does not count).
    leaving: Option<(usize, Point)>,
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
    /// Smallest swing-sole gap to the terrain (docs/model.md §10).
    terrain_clearance: Option<f64>,
    /// Largest pivot height above the ground and its sample time, when
    /// above `ε`.
    pivot_lift: Option<(f64, f64)>,
    jumps: AccelerationJumps,
    /// Trunk centre of mass relative to the hip in x, and its height (m).
    trunk_com: (f64, f64),
    /// The instants in order, [`LANES`] at a time (the last block padded
    /// with copies of the last instant).
    blocks: Vec<Block>,
}

/// [`LANES`] consecutive instants' hip-independent inputs, lane by lane.
#[derive(Debug, Clone)]
struct Block {
    t: [f64; LANES],
    ankles: [Jet2<Lanes>; 2],
    feet_zmp: ZmpSums<Lanes>,
    /// The feet's centres of mass and angles, for the actuators.
    foot_com: [Jet2<Lanes>; 2],
    foot_angle: [Jet<Lanes>; 2],
}

impl Block {
    fn of(instants: &[Instant]) -> Block {
        let mut b = Block {
            t: [0.0; LANES],
            ankles: [Jet2::default(); 2],
            feet_zmp: ZmpSums::default(),
            foot_com: [Jet2::default(); 2],
            foot_angle: [Jet::default(); 2],
        };
        let put = |l: &mut Jet<Lanes>, a: Jet, k: usize| {
            (l.v.0[k], l.d.0[k], l.dd.0[k]) = (a.v, a.d, a.dd);
        };
        for k in 0..LANES {
            let i = &instants[k.min(instants.len() - 1)];
            b.t[k] = i.t;
            for j in 0..2 {
                let (ankle, com) = (i.feet[j].ankle, i.foot_com[j]);
                put(&mut b.ankles[j].x, ankle.x, k);
                put(&mut b.ankles[j].z, ankle.z, k);
                put(&mut b.foot_com[j].x, com.x, k);
                put(&mut b.foot_com[j].z, com.z, k);
                put(&mut b.foot_angle[j], i.feet[j].angle, k);
            }
            let (s, f) = (&mut b.feet_zmp, &i.feet_zmp);
            (s.num.0[k], s.den.0[k], s.tan.0[k]) = (f.num, f.den, f.tan);
        }
        b
    }
}

/// The margin of one hip and where it is attained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarginSummary {
    pub min: f64,
    pub min_time: f64,
    pub min_kind: InstantKind,
    pub mean: f64,
    /// Largest `|F_t|/F_n` over the instants (docs/model.md §10).
    pub friction_required: f64,
}

impl Stage {
    pub fn new(model: &Model) -> Stage {
        let feet = FootTrajectory::on(&model.robot, &model.gait, &model.ground);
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
            terrain_clearance: None,
            pivot_lift: None,
            trunk_com: {
                let (s, c) = g.trunk_angle.sin_cos();
                let reach = model.robot.trunk.com_ratio * model.robot.trunk.length;
                (reach * c, g.hip_height + reach * s)
            },
            blocks: Vec::new(),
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
        (stage.pivot_error, stage.pivot_slip, stage.pivot_lift) = stage.measure_pivot();
        (stage.liftoff_velocity, stage.touchdown_velocity) = stage.measure_contact_velocities();
        // docs/model.md §10: the swing clearance is level ground's.
        if model.ground.is_level() {
            stage.swing_clearance = stride_clearance(&stage.feet, &model.robot.foot);
        }
        stage.terrain_clearance = terrain_clearance(&stage.feet, &model.robot.foot);
        stage.instants.sort_by(|a, b| {
            let rank = |k: InstantKind| match k {
                InstantKind::PhaseBoundaryLeft => 0,
                InstantKind::ContactSwitch => 1,
                _ => 2,
            };
            a.t.total_cmp(&b.t).then(rank(a.kind).cmp(&rank(b.kind)))
        });
        stage.blocks = stage.instants.chunks(LANES).map(Block::of).collect();
        stage
    }

    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The swing sole's smallest gap to the terrain (docs/model.md §10);
    /// it does not depend on the hip.
    pub fn terrain_clearance(&self) -> Option<f64> {
        self.terrain_clearance
    }

    /// Both feet at step-local `t` (left: rear then swinging; right: front).
    fn feet_at(&self, t: f64, side: Side) -> [FootState; 2] {
        let d = self.model.gait.step_length;
        let left = self.feet.state(t, side);
        let mut right = self.feet.state(t + self.model.gait.step_period, side);
        right.ankle.x = right.ankle.x - Jet::constant(d);
        // docs/model.md §10: the right foot is the left one moved by (D_s, Δz).
        let rise = self.model.ground.rise;
        if rise != 0.0 {
            right.ankle.z = right.ankle.z - Jet::constant(rise);
        }
        [left, right]
    }

    /// The foothold each foot of [`Self::feet_at`] stands on (step-local).
    fn footholds(&self, feet: &[FootState; 2]) -> [(f64, f64); 2] {
        let (d, rise) = (self.model.ground.step, self.model.ground.rise);
        let left = self.feet.foothold(feet[0].phase);
        let right = self.feet.foothold(feet[1].phase);
        [left, (right.0 - d, right.1 - rise)]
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
        let ground = &self.model.ground;
        let gravity = ground.gravity(r.gravity);
        let foot_com = [feet[0].com(&r.foot), feet[1].com(&r.foot)];
        let mut feet_zmp = ZmpSums::default();
        for (f, com) in feet.iter().zip(&foot_com) {
            let com = ground.to_slope(com);
            feet_zmp.add_tilted(r.foot.mass, r.foot.inertia, &com, f.angle.dd, gravity);
        }
        let holds = self.footholds(&feet);
        let contacts = self.contacts(&feet, &holds, leaving);
        let mut region = Region::EMPTY;
        for c in contacts {
            region.merge(c);
        }
        // On level ground a sample's spans are the stage's own (no point is
        // leaving at a sample); elsewhere those on the steady footholds.
        let foot_holds = steady_footholds(&self.model, &feet);
        let foot_regions = match sample {
            None => [Region::EMPTY; 2],
            Some(_) if ground.is_level() => contacts,
            Some(_) => foot_regions(&self.model, &feet, foot_holds),
        };
        self.instants.push(Instant {
            t,
            kind,
            sample,
            feet,
            feet_zmp,
            foot_com,
            foot_regions,
            foot_holds,
            region,
            contacts,
            treads: [holds[0].1, holds[1].1],
            leaving,
        });
    }

    /// Each foot's part of the stable region of docs/model.md §7 (along the
    /// ground, docs/model.md §10); `leaving` is a point that is crossing `ε`
    /// at this instant and so does not count.
    fn contacts(
        &self,
        feet: &[FootState; 2],
        holds: &[(f64, f64); 2],
        leaving: Option<(usize, Point)>,
    ) -> [Region; 2] {
        let f = &self.model.robot.foot;
        let eps = self.model.sampling.contact_tolerance;
        let ground = &self.model.ground;
        [0, 1].map(|k| {
            let own = leaving.filter(|&(i, _)| i == k).map(|(_, p)| p);
            contact_region_on(f, eps, &feet[k], own, ground, holds[k])
        })
    }

    /// The stable region for a ground force with `F_x/F_z = r`: on stairs
    /// each contact projected onto the rear tread's plane along the force,
    /// `x' = x − r(z_j − z_k)` (docs/model.md §10); the staged region
    /// elsewhere. Returns `(min, max)`.
    #[inline]
    fn region_for<S: Scalar>(&self, inst: &Instant, r: S) -> (S, S) {
        if !self.model.ground.is_stairs() {
            return (S::cst(inst.region.min), S::cst(inst.region.max));
        }
        let mut out: Option<(S, S)> = None;
        for (c, &z) in inst.contacts.iter().zip(&inst.treads) {
            if c.min > c.max {
                continue;
            }
            let shift = r * z;
            let (a, b) = (S::cst(c.min) - shift, S::cst(c.max) - shift);
            out = Some(match out {
                None => (a, b),
                Some((lo, hi)) => (
                    if a.value() < lo.value() { a } else { lo },
                    if b.value() > hi.value() { b } else { hi },
                ),
            });
        }
        out.unwrap_or((S::cst(inst.region.min), S::cst(inst.region.max)))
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

    /// Largest |height| and |slip| of the pivot (toe in toe-off, heel in
    /// heel strike) over the samples, heights along the ground normal and
    /// slip along the ground (docs/model.md §10); and the largest height
    /// above `ε` with its time, if any (`pivot_lift`).
    fn measure_pivot(&self) -> (f64, f64, Option<(f64, f64)>) {
        let f = &self.model.robot.foot;
        let ground = &self.model.ground;
        let eps = self.model.sampling.contact_tolerance;
        let (toe_x, heel_x) = self.feet.pivots();
        let [toe_p, heel_p] = self.feet.pivot_points();
        // Step-local x of each foot's pivots (the right foot is one step on).
        let shift = [0.0, self.model.gait.step_length];
        let lift = [0.0, ground.rise];
        let (mut height, mut slip) = (0.0f64, 0.0f64);
        let mut above: Option<(f64, f64)> = None;
        for i in self.instants.iter().filter(|i| i.sample.is_some()) {
            for (k, s) in i.feet.iter().enumerate() {
                let (p, rest_x, rest) = match s.phase {
                    FootPhase::ToeOff => (s.toe(f), toe_x, toe_p),
                    FootPhase::HeelStrike => (s.heel(f), heel_x, heel_p),
                    _ => continue,
                };
                let (h, sl) = if ground.is_level() {
                    (p.z.v, p.x.v - (rest_x - shift[k]))
                } else {
                    let (dx, dz) = (p.x.v - (rest.0 - shift[k]), p.z.v - (rest.1 - lift[k]));
                    (
                        dz * ground.cos - dx * ground.sin,
                        dx * ground.cos + dz * ground.sin,
                    )
                };
                height = height.max(h.abs());
                slip = slip.max(sl.abs());
                if h > eps && above.is_none_or(|(m, _)| h > m) {
                    above = Some((h, i.t));
                }
            }
        }
        (height, slip, above)
    }

    /// Velocity `(ẋ, ż)` of the swing foot's toe as it leaves the ground
    /// (`T_d⁺`) and of its heel as it lands (`T_c⁻`) (m/s).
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
        match self.margin_lanes(hip) {
            Some(m) => Ok(m),
            None => self.margin_scalar(hip),
        }
    }

    /// [`Self::margin`] one instant at a time (the reference the lanes
    /// reproduce bit for bit, and the path that names a failing instant).
    pub fn margin_scalar(&self, hip: &HipTrajectory) -> Result<MarginSummary> {
        self.run(hip, |_, _, _, _, _, _| {})
    }

    /// The full report of `hip`, with the series on request.
    pub fn evaluate(&self, hip: &HipTrajectory, with_series: bool) -> Result<Report> {
        let mut series = with_series.then(|| {
            let mut s = Series::default();
            s.t.reserve(self.model.samples + 1);
            s
        });
        let trunk = self.model.gait.trunk_angle;
        let (ground, z_h) = (self.model.ground, self.model.gait.hip_height);
        let summary = match series.as_mut() {
            None => self.margin(hip)?,
            Some(s) => self.run(hip, |inst, hip_x, zmp, region, legs, d| {
                let hip_z = ground.hip_z(z_h, Jet::constant(hip_x)).v;
                push_sample(s, inst, (hip_x, hip_z), zmp, region, legs, trunk, d);
            })?,
        };
        Ok(self.report(summary, series))
    }

    /// The report of a margin found on this stage: the hip-independent
    /// measures and warnings with `summary` and the series.
    pub(crate) fn report(&self, summary: MarginSummary, series: Option<Series>) -> Report {
        let mut warnings = Vec::new();
        if let Some(c) = self.swing_clearance.filter(|&c| c < -COLLISION_TOLERANCE) {
            warnings.push(Warning {
                code: "swing_collision",
                message: format!("the swing foot goes {:.4} m below the ground", -c),
                time: None,
                height: None,
            });
        }
        if let Some(c) = self.terrain_clearance.filter(|&c| c < -COLLISION_TOLERANCE) {
            warnings.push(Warning {
                code: "terrain_collision",
                message: format!(
                    "the swing foot goes {:.4} m into the {} (a higher apex_lift or another \
                     apex_x clears it)",
                    -c,
                    if self.model.ground.is_stairs() {
                        "ground or a stair's nosing"
                    } else {
                        "ground"
                    }
                ),
                time: None,
                height: None,
            });
        }
        if let Some((h, t)) = self.pivot_lift {
            warnings.push(Warning {
                code: "pivot_lift",
                message: format!(
                    "a rolling foot's pivot rises {h:.4} m above its ground, more than the \
                     contact tolerance, yet counts as a contact"
                ),
                time: Some(t),
                height: Some(h),
            });
        }
        Report {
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
                friction_required: summary.friction_required,
                terrain_clearance: self.terrain_clearance,
                events: self.events.clone(),
                warnings,
                heel_off_delay: self.model.gait.heel_off_delay,
                acceleration_jumps: self.jumps,
                sagittal_min: None,
                lateral_min: None,
            },
            series,
            actuators: None,
            walk: None,
        }
    }

    /// The ZMP at one instant for the hip jet `x_h` (any scalar: plain, or
    /// carrying gradients for the optimiser), with both legs solved.
    ///
    /// On a slope every centre of mass is taken in slope coordinates with
    /// gravity tilted (docs/model.md §10); the returned sums give the ZMP
    /// along the ground and the ground force.
    #[inline]
    fn zmp_at<S: Scalar>(
        &self,
        inst: &Instant,
        x_h: Jet<S>,
    ) -> Result<(ZmpSums<S>, [LegPose<S>; 2])> {
        let r = &self.model.robot;
        let h = self.hip_point(x_h);
        let left = leg_ik(r, h, inst.feet[0].ankle.lift(), Leg::Left, inst.t)?;
        let right = leg_ik(r, h, inst.feet[1].ankle.lift(), Leg::Right, inst.t)?;
        let legs = [left, right];
        let s = self.body_sums(inst.feet_zmp.lift::<S>(), x_h, &legs);
        // `den` is never NaN here: every input is finite and every pose reachable.
        if s.den.value() <= 0.0 {
            return Err(Error::Airborne {
                time: inst.t,
                vertical_force: s.den.value(),
            });
        }
        Ok((s, legs))
    }

    /// The hip joint `(x_h, z_h)` for the hip jet `x_h`.
    #[inline(always)]
    fn hip_point<S: Real>(&self, x_h: Jet<S>) -> Jet2<S> {
        Jet2::new(
            x_h,
            self.model.ground.hip_z(self.model.gait.hip_height, x_h),
        )
    }

    /// The trunk's centre of mass for the hip jet `x_h`.
    #[inline(always)]
    fn trunk_point<S: Real>(&self, x_h: Jet<S>) -> Jet2<S> {
        Jet2::new(
            x_h + Jet::constant(self.trunk_com.0),
            self.model.ground.hip_z(self.trunk_com.1, x_h),
        )
    }

    /// The ZMP sums of every body: the feet's `feet`, the trunk's at hip
    /// `x_h` and both legs' (on any [`Real`]: one instant or several).
    #[inline(always)]
    fn body_sums<S: Real>(
        &self,
        feet: ZmpSums<S>,
        x_h: Jet<S>,
        legs: &[LegPose<S>; 2],
    ) -> ZmpSums<S> {
        let r = &self.model.robot;
        let ground = &self.model.ground;
        let grav = ground.gravity(r.gravity);
        let mut s = feet;
        let trunk = self.trunk_point(x_h);
        s.add_tilted(
            r.trunk.mass,
            r.trunk.inertia,
            &ground.to_slope(&trunk),
            S::cst(0.0),
            grav,
        );
        for leg in legs {
            let (th, sh) = (&r.thigh, &r.shin);
            s.add_tilted(
                th.mass,
                th.inertia,
                &ground.to_slope(&leg.thigh_com),
                leg.thigh.acceleration(),
                grav,
            );
            s.add_tilted(
                sh.mass,
                sh.inertia,
                &ground.to_slope(&leg.shin_com),
                leg.shin.acceleration(),
                grav,
            );
        }
        s
    }

    /// [`Self::margin`] with [`LANES`] instants solved side by side; `None`
    /// when some instant fails, so that the scalar loop names the first.
    ///
    /// Where the processor has AVX the same code is compiled a second time
    /// for it (one vector instruction per lane operation instead of two);
    /// no instruction that rounds differently (FMA) is enabled, so both
    /// builds give the same bits.
    fn margin_lanes(&self, hip: &HipTrajectory) -> Option<MarginSummary> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the processor was just found to support AVX.
            return unsafe { self.margin_lanes_avx(hip) };
        }
        self.margin_lanes_body(hip)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn margin_lanes_avx(&self, hip: &HipTrajectory) -> Option<MarginSummary> {
        self.margin_lanes_body(hip)
    }

    #[inline(always)]
    fn margin_lanes_body(&self, hip: &HipTrajectory) -> Option<MarginSummary> {
        self.lanes_above(hip, f64::NEG_INFINITY)
    }

    /// The minimum margin of `hip` when it is feasible and above `floor`;
    /// `None` otherwise, giving up at the first block that brings the
    /// minimum down to `floor` (a search keeping its best point needs no
    /// more). The minimum is [`Self::margin`]'s, bit for bit.
    pub fn margin_above(&self, hip: &HipTrajectory, floor: f64) -> Option<f64> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the processor was just found to support AVX.
            return unsafe { self.margin_above_avx(hip, floor) };
        }
        self.lanes_above(hip, floor).map(|m| m.min)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn margin_above_avx(&self, hip: &HipTrajectory, floor: f64) -> Option<f64> {
        self.lanes_above(hip, floor).map(|m| m.min)
    }

    /// The lanes' loop: `None` when an instant fails or the minimum falls to
    /// `floor` (`−∞`: never).
    #[inline(always)]
    fn lanes_above(&self, hip: &HipTrajectory, floor: f64) -> Option<MarginSummary> {
        let r = &self.model.robot;
        let (min, max) = r.reach();
        let stairs = self.model.ground.is_stairs();
        let mut best: Option<(f64, usize)> = None;
        let mut sum = 0.0;
        let mut count = 0usize;
        let mut friction = 0.0f64;
        for (b, block) in self.blocks.iter().enumerate() {
            let x_h = hip.eval_lanes(block.t);
            let h = self.hip_point(x_h);
            let [left, right] = &block.ankles;
            let (sl, sr) = (Span::between(h, *left), Span::between(h, *right));
            let reachable = |s: &Span<Lanes>| s.l2.v.0.iter().all(|&l2| within_reach(l2, min, max));
            if !(reachable(&sl) && reachable(&sr)) {
                return None;
            }
            let legs = [leg_pose(r, h, *left, &sl), leg_pose(r, h, *right, &sr)];
            let sums = self.body_sums(block.feet_zmp, x_h, &legs);
            if sums.den.0.iter().any(|&d| d <= 0.0) {
                return None;
            }
            let zmp = sums.x();
            let ratio = sums.tan / sums.den;
            let first = b * LANES;
            let lanes = (self.instants.len() - first).min(LANES);
            for k in 0..lanes {
                let inst = &self.instants[first + k];
                friction = friction.max(sums.tan.0[k].abs() / sums.den.0[k]);
                let region = if stairs {
                    let (min, max) = self.region_for(inst, ratio.0[k]);
                    Region { min, max }
                } else {
                    inst.region
                };
                let d = region.margin(zmp.0[k]);
                if best.is_none_or(|(m, _)| d < m) {
                    best = Some((d, first + k));
                }
                if inst.sample.is_some() {
                    sum += d;
                    count += 1;
                }
            }
            if best.is_some_and(|(m, _)| m <= floor) {
                return None;
            }
        }
        let (min, at) = best.expect("a period has at least two samples");
        Some(MarginSummary {
            min,
            min_time: self.instants[at].t,
            min_kind: self.instants[at].kind,
            mean: sum / count as f64,
            friction_required: friction,
        })
    }

    /// Torques and velocities at the samples (docs/model.md §7's sides),
    /// bit for bit what
    /// [`sampled_actuators`](crate::motion::dynamics::sampled_actuators)
    /// gives over [`Self::samples`]: Newton–Euler on [`LANES`] instants at
    /// a time, the feet's centres of mass and contact spans from the stage,
    /// only the split of the reaction between the feet one sample at a
    /// time. A block with a failing sample is redone one sample at a time,
    /// so that the error names the first as the scalar pass does.
    pub fn actuators(&self, hip: &HipTrajectory, with_series: bool) -> Result<Actuators> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the processor was just found to support AVX.
            return unsafe { self.actuators_avx(hip, with_series) };
        }
        self.actuators_body(hip, with_series)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn actuators_avx(&self, hip: &HipTrajectory, with_series: bool) -> Result<Actuators> {
        self.actuators_body(hip, with_series)
    }

    #[inline(always)]
    fn actuators_body(&self, hip: &HipTrajectory, with_series: bool) -> Result<Actuators> {
        let model = &self.model;
        let r = &model.robot;
        let (min, max) = r.reach();
        let mut out = Actuators {
            series: with_series.then(|| {
                let mut s = ActuatorSeries::default();
                s.t.reserve(model.samples + 1);
                s
            }),
            ..Actuators::default()
        };
        for (b, block) in self.blocks.iter().enumerate() {
            let first = b * LANES;
            let instants = &self.instants[first..(first + LANES).min(self.instants.len())];
            let samples = || {
                instants
                    .iter()
                    .enumerate()
                    .filter(|(_, i)| i.sample.is_some())
            };
            if samples().next().is_none() {
                continue;
            }
            let x_h = hip.eval_lanes(block.t);
            let h = self.hip_point(x_h);
            let [left, right] = &block.ankles;
            let (sl, sr) = (Span::between(h, *left), Span::between(h, *right));
            let reachable = |s: &Span<Lanes>| s.l2.v.0.iter().all(|&l2| within_reach(l2, min, max));
            if reachable(&sl) && reachable(&sr) {
                let legs = [leg_pose(r, h, *left, &sl), leg_pose(r, h, *right, &sr)];
                let trunk = self.trunk_point(x_h);
                let foot_dd = [block.foot_angle[0].dd, block.foot_angle[1].dd];
                let links = links(model, &trunk, &legs, &block.foot_com, foot_dd);
                let sums = zmp_sums(model, &links);
                if samples().all(|(k, _)| sums.den.0[k] > 0.0) {
                    let force = reaction_force(model, &links);
                    let zmp = sums.x();
                    let zero = Lanes::cst(0.0);
                    let mut contacts = [Contact {
                        force: (zero, zero),
                        x: zero,
                        z: zero,
                    }; 2];
                    for (k, inst) in samples() {
                        let f = (force.0 .0[k], force.1 .0[k]);
                        let c = split_on(model, f, zmp.0[k], inst.foot_regions, inst.foot_holds);
                        for (lanes, c) in contacts.iter_mut().zip(c) {
                            (lanes.force.0 .0[k], lanes.force.1 .0[k]) = c.force;
                            (lanes.x.0[k], lanes.z.0[k]) = (c.x, c.z);
                        }
                    }
                    // Written out, not a closure: a closure would not be
                    // compiled for AVX with the function around it.
                    let foot = (&block.foot_com[0], foot_dd[0]);
                    let tl = leg_chain(model, &h, &legs[0], left, foot, &contacts[0]).torques();
                    let foot = (&block.foot_com[1], foot_dd[1]);
                    let tr = leg_chain(model, &h, &legs[1], right, foot, &contacts[1]).torques();
                    let vl = joint_rates(&legs[0], block.foot_angle[0].d);
                    let vr = joint_rates(&legs[1], block.foot_angle[1].d);
                    for (k, inst) in samples() {
                        let tau = [
                            tl.hip.0[k],
                            tl.knee.0[k],
                            tl.ankle.0[k],
                            tr.hip.0[k],
                            tr.knee.0[k],
                            tr.ankle.0[k],
                        ];
                        let vel = [
                            vl[0].0[k], vl[1].0[k], vl[2].0[k], vr[0].0[k], vr[1].0[k], vr[2].0[k],
                        ];
                        out.record_values(inst.t, tau, vel);
                    }
                    continue;
                }
            }
            // Some sample fails: one at a time, to fail where the scalar pass does.
            for (_, inst) in samples() {
                let body = Body::new(model, hip.eval(inst.t), inst.feet, inst.t)?;
                out.record(inst.t, &body, &joint_torques(model, &body)?);
            }
        }
        Ok(out)
    }

    /// The per-instant loop; `visit` sees each sample's state.
    fn run(
        &self,
        hip: &HipTrajectory,
        mut visit: impl FnMut(&Instant, f64, f64, Region, &[LegPose; 2], f64),
    ) -> Result<MarginSummary> {
        let mut best: Option<(f64, f64, InstantKind)> = None;
        let mut sum = 0.0;
        let mut count = 0usize;
        let mut friction = 0.0f64;
        for inst in &self.instants {
            let x_h = hip.eval(inst.t);
            let (sums, legs) = self.zmp_at(inst, x_h)?;
            let zmp = sums.x();
            friction = friction.max(sums.friction());
            let region = if self.model.ground.is_stairs() {
                let (min, max) = self.region_for(inst, sums.tan / sums.den);
                Region { min, max }
            } else {
                inst.region
            };
            let d = region.margin(zmp);
            if best.is_none_or(|(b, _, _)| d < b) {
                best = Some((d, inst.t, inst.kind));
            }
            if inst.sample.is_some() {
                sum += d;
                count += 1;
                visit(inst, x_h.v, zmp, region, &legs, d);
            }
        }
        let (min, min_time, min_kind) = best.expect("a period has at least two samples");
        Ok(MarginSummary {
            min,
            min_time,
            min_kind,
            mean: sum / count as f64,
            friction_required: friction,
        })
    }

    /// The `N + 1` samples in order: step-local time and both feet.
    pub fn samples(&self) -> impl Iterator<Item = (f64, [FootState; 2])> + '_ {
        self.instants
            .iter()
            .filter(|i| i.sample.is_some())
            .map(|i| (i.t, i.feet))
    }

    /// Every evaluation instant in order, as the lateral plane reads it.
    pub(crate) fn instants(&self) -> impl Iterator<Item = InstantView<'_>> + '_ {
        self.instants.iter().map(|i| InstantView {
            t: i.t,
            kind: i.kind,
            sample: i.sample,
            feet: &i.feet,
            holds: self.footholds(&i.feet),
            leaving: i.leaving,
        })
    }

    /// Step-local times of every evaluation instant, in order.
    pub fn instant_times(&self) -> impl Iterator<Item = f64> + '_ {
        self.instants.iter().map(|i| i.t)
    }

    /// The margin model of docs/model.md §9 at `hip`: per evaluation instant, the
    /// gaps to the region's bounds and the exact gradient of `x_zmp` and of
    /// both hip–ankle distances with respect to the hip's `(x_h, ẋ_h, ẍ_h)`
    /// there (forward-mode duals through the leg chain).
    pub fn linearise(&self, hip: &HipTrajectory) -> Result<Vec<Linearisation>> {
        let ground = self.model.ground;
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
                let (sums, _) = self.zmp_at(inst, seeded)?;
                let zmp = sums.x();
                // On stairs the region moves with the ground force too.
                let (min, max) = self.region_for(inst, sums.tan / sums.den);
                let (lower, upper) = (zmp - min, max - zmp);
                let hip_z = ground.hip_z(z_h, x).v;
                let leg = |k: usize| {
                    let a = &inst.feet[k].ankle;
                    let (dx, dz) = (x.v - a.x.v, hip_z - a.z.v);
                    let l = dx.hypot(dz);
                    // ∂z_h/∂x_h is the grade of the footholds' line.
                    (l, (dx + dz * ground.grade) / l)
                };
                Ok(Linearisation {
                    t: inst.t,
                    lower: lower.v,
                    upper: upper.v,
                    zmp_gradient: zmp.g,
                    lower_gradient: lower.g,
                    upper_gradient: upper.g.map(|v| -v),
                    legs: [leg(0), leg(1)],
                })
            })
            .collect()
    }
}

/// One evaluation instant's hip-independent state (docs/model.md §7).
#[derive(Debug, Clone, Copy)]
pub(crate) struct InstantView<'a> {
    pub t: f64,
    pub kind: InstantKind,
    pub sample: Option<usize>,
    /// Left (rear, then swinging) and right (front) foot, step-local x.
    pub feet: &'a [FootState; 2],
    /// The footholds they stand on (step-local; a swinging foot's is where
    /// it lands).
    pub holds: [(f64, f64); 2],
    /// The foot and point crossing `ε` here, which does not count.
    pub leaving: Option<(usize, Point)>,
}

/// One row of the optimiser's linear margin model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linearisation {
    /// step-local time (s)
    pub t: f64,
    /// `x_zmp − x_min` (m)
    pub lower: f64,
    /// `x_max − x_zmp` (m)
    pub upper: f64,
    /// `∂x_zmp/∂(x_h, ẋ_h, ẍ_h)` [1, s, s²]
    pub zmp_gradient: [f64; 3],
    /// `∂lower/∂(x_h, ẋ_h, ẍ_h)` and `−∂upper/∂(x_h, ẋ_h, ẍ_h)`: the
    /// ZMP's gradient, less the region's where it moves with the ground
    /// force (stairs, docs/model.md §10).
    pub lower_gradient: [f64; 3],
    pub upper_gradient: [f64; 3],
    /// Per leg: hip–ankle distance `ℓ` (m) and `∂ℓ/∂x_h`.
    pub legs: [(f64, f64); 2],
}

#[allow(clippy::too_many_arguments)]
fn push_sample(
    s: &mut Series,
    inst: &Instant,
    (hip_x, hip_z): (f64, f64),
    zmp: f64,
    region: Region,
    legs: &[LegPose; 2],
    trunk_angle: f64,
    d: f64,
) {
    s.push(Sample {
        t: inst.t,
        hip_x,
        hip_z,
        zmp,
        region,
        margin: d,
        feet: &inst.feet,
        joints: [0, 1].map(|k| joint_angles(&legs[k], trunk_angle, inst.feet[k].angle)),
    });
}

/// Evaluates the paper's two-knot hip `(x_sd, x_ed)` on a validated model.
pub fn evaluate(model: &Model, hip: HipKnots, with_series: bool) -> Result<Report> {
    evaluate_on(&Stage::new(model), hip, with_series)
}

/// [`evaluate`] on a prepared stage.
pub fn evaluate_on(stage: &Stage, hip: HipKnots, with_series: bool) -> Result<Report> {
    validate_hip(hip)?;
    let hip = HipTrajectory::two_knot(&stage.model().gait, hip);
    let mut report = stage.evaluate(&hip, with_series)?;
    report.actuators = Some(stage_actuators(stage, &hip, with_series)?);
    Ok(report)
}

/// Hip knots must be finite; any finite value is allowed (docs/api.md).
pub fn validate_hip(hip: HipKnots) -> Result<()> {
    finite_knots(hip, ["hip.x_sd", "hip.x_ed"])
}

/// Both knots finite, else an error naming the knot's field in `names`.
pub(crate) fn finite_knots(knots: HipKnots, names: [&str; 2]) -> Result<()> {
    for (name, v) in names.into_iter().zip([knots.x_sd, knots.x_ed]) {
        if !v.is_finite() {
            return Err(Error::field(
                name,
                format!(
                    "must be a finite number, got {}",
                    crate::model::error::Shown(v)
                ),
            ));
        }
    }
    Ok(())
}

/// The stability report of one hip trajectory (docs/api.md `evaluate` response).
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Report {
    pub margin: MarginReport,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub series: Option<Series>,
    /// Peak joint torques and velocities over the steady period.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub actuators: Option<crate::motion::dynamics::Actuators>,
    /// The whole walk, when `steps` was asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub walk: Option<crate::plan::walk::WalkReport>,
}

/// Torques and velocities over the `N + 1` samples of one steady period,
/// with docs/model.md §7's sides (the last sample is `T_c` from the left).
pub fn steady_actuators(
    model: &Model,
    hip: &HipTrajectory,
    with_series: bool,
) -> Result<Actuators> {
    stage_actuators(&Stage::new(model), hip, with_series)
}

/// [`steady_actuators`] on a prepared stage: [`Stage::actuators`].
pub fn stage_actuators(stage: &Stage, hip: &HipTrajectory, with_series: bool) -> Result<Actuators> {
    stage.actuators(hip, with_series)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Preset, Robot, Sampling};

    /// The portable build of the lanes (the one without AVX) gives the
    /// scalar loop's bits too; tests/lanes.rs covers the dispatched one.
    #[test]
    fn portable_lanes_match_the_scalar_loop() {
        for preset in [Preset::PaperFig7, Preset::PaperFig8] {
            let model = Model::new(Robot::default(), preset.gait(), Sampling::default()).unwrap();
            let stage = Stage::new(&model);
            for (x_sd, x_ed) in [(0.17, 0.30), (0.1, 0.25), (0.2, 0.35)] {
                let hip = HipTrajectory::two_knot(&model.gait, HipKnots { x_sd, x_ed });
                let fast = stage.margin_lanes_body(&hip).unwrap();
                let slow = stage.margin_scalar(&hip).unwrap();
                assert_eq!(fast, slow);
                assert_eq!(fast.mean.to_bits(), slow.mean.to_bits());
            }
        }
    }
}
