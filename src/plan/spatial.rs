//! One steady period in 3-D (docs/model.md §11): the spatial legs, the ZMP
//! `(x, y)`, the support polygon and its signed-distance margin.
//!
//! [`SpatialStage`] reuses the sagittal [`Stage`]'s evaluation instants and
//! feet (the lateral plane changes neither) and adds what the lateral plane
//! needs that does not depend on the hip: each instant's support polygon and
//! the feet's share of the ZMP sums. The sagittal evaluation is untouched;
//! this one is used only when a request carries `lateral`.

use crate::model::error::{Error, Leg, Result};
use crate::model::jet::{Dual6, Jet, Lanes, Lanewise, Real, Scalar, LANES};
use crate::model::lateral::{Lateral, LateralKnots};
use crate::model::{HipKnots, Model};
use crate::motion::contact::{contact_points_on, Point};
use crate::motion::dynamics::{ActuatorSeries, Actuators};
use crate::motion::foot::FootState;
use crate::motion::hip::HipTrajectory;
use crate::motion::kinematics::JointAngles;
use crate::motion::polygon::{Polygon, PolygonLanes};
use crate::motion::spatial::{
    forward, spatial_joints, spatial_leg_along, spatial_leg_facing, Frame, SpatialJoints,
    SpatialLeg, Sums3, Vec3,
};
use crate::motion::spatial_dynamics::{self, Footing, PlacedFoot, SpatialBody, SpatialSample};
use crate::motion::sway::Sway;
use crate::motion::zmp::Region;
use crate::plan::evaluate::{MarginSummary, Report, Stage};
use crate::plan::report::{InstantKind, MarginReport, Sample, Series};
use crate::plan::search::{Grid, MarginMap, Stop};
use crate::plan::walk::{InstantScore, Phase, Walk, WalkReport, WalkSway};
use rayon::prelude::*;
use serde::Serialize;
use std::f64::consts::FRAC_PI_2;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The lateral plane of a call and its lateral hip knots.
pub type LateralHip = (Lateral, LateralKnots);

/// One evaluation instant with its hip-independent 3-D state.
#[derive(Debug, Clone)]
pub(crate) struct SpatialInstant {
    pub(crate) t: f64,
    kind: InstantKind,
    sample: Option<usize>,
    feet: [FootState; 2],
    /// The ankles (world) and the feet's forward axes.
    ankles: [Vec3; 2],
    forward: [Vec3; 2],
    /// The feet's share of the ZMP sums.
    feet_sums: Sums3,
    polygon: Polygon,
    /// `[[x_min, x_max], [y_min, y_max]]` of the polygon (along the
    /// trunk's heading and across it when the walk turns).
    extent: [[f64; 2]; 2],
    /// The polygon's half-planes `n·z ≥ c`, for the optimiser.
    planes: Vec<([f64; 2], f64)>,
    /// The feet's footholds and the height of the plane the ZMP is taken
    /// on; that plane is reported (`zmp_z`) on stairs and in footstep walks.
    footing: Footing,
    reports_plane: bool,
    /// With the feet touching two heights (stairs, raised patches): each
    /// foot's touching corners and its height above the ZMP's plane,
    /// projected along the ground force (docs/model.md §11, §12).
    stepped: Option<[(Vec<[f64; 2]>, f64); 2]>,
    /// What turns at a footstep walk's instant; `None`: nothing yaws.
    turn: Option<Box<Turn>>,
}

/// A footstep walk's turning trunk and feet at one instant (docs/model.md
/// §12), none of it depending on the hip's position.
#[derive(Debug, Clone)]
pub(crate) struct Turn {
    /// The trunk's centre of mass and the two hip joints from the hip.
    trunk_offset: Vec3,
    hip_offsets: [Vec3; 2],
    /// The trunk's `L̇` (it yaws).
    trunk_l_dot: [f64; 3],
    trunk: Frame,
    feet: [Frame; 2],
    /// Each foot's left, `(−sin ψ, cos ψ)`.
    left: [[f64; 2]; 2],
    /// `(cos ψ_t, sin ψ_t)`: the extents' axes.
    heading: [f64; 2],
    /// How far the hip stands above `z_h` (docs/model.md §12, *Raised
    /// patches*).
    lift: Jet,
}

impl Turn {
    fn along(&self, p: [f64; 2]) -> [f64; 2] {
        let [c, s] = self.heading;
        [c * p[0] + s * p[1], -s * p[0] + c * p[1]]
    }
}

impl SpatialInstant {
    /// The instant at `t` with the feet `feet` (left at `y = +W/2`, right at
    /// `−W/2`): their share of the ZMP sums and the support polygon of their
    /// contact points' sole corners; `leaving` does not count.
    pub(crate) fn new(
        model: &Model,
        lateral: &Lateral,
        t: f64,
        kind: InstantKind,
        sample: Option<usize>,
        (feet, footing): (&[FootState; 2], Footing),
        leaving: Option<(usize, Point)>,
    ) -> SpatialInstant {
        let r = &model.robot;
        let f = &r.foot;
        let side_y = [0.5 * lateral.step_width, -0.5 * lateral.step_width];
        let mut feet_sums = Sums3::default();
        for (k, s) in feet.iter().enumerate() {
            let c = s.com(f);
            let com = Vec3::new(c.x, Jet::constant(side_y[k]), c.z);
            // Pitch about the foot's own principal y axis: `ω = −θ̇ ŷ`,
            // so `L̇ = −I_pitch θ̈ ŷ` exactly (no gyroscopic part).
            let l_dot = [0.0, -lateral.inertias.foot.pitch * s.angle.dd, 0.0];
            feet_sums.add_on(&model.ground, f.mass, &com, l_dot, r.gravity);
        }
        let touching = touching_corners(model, lateral, feet, leaving, footing.holds);
        let polygon = Polygon::hull(&touching.concat());
        let stairs = model.ground.is_stairs();
        let rise = footing.holds.map(|h| h.1 - footing.reference);
        let two_heights = (0..2).any(|k| rise[k] != 0.0 && !touching[k].is_empty());
        let [a, b] = touching;
        SpatialInstant {
            t,
            kind,
            sample,
            feet: *feet,
            ankles: [ankle(&feet[0], side_y[0]), ankle(&feet[1], side_y[1])],
            forward: [forward(feet[0].angle), forward(feet[1].angle)],
            feet_sums,
            extent: polygon.extent(),
            planes: polygon.half_planes(),
            polygon,
            footing,
            reports_plane: stairs,
            stepped: (stairs && two_heights).then(|| [(a, rise[0]), (b, rise[1])]),
            turn: None,
        }
    }

    /// With the feet on two heights, the support polygon on the ZMP's plane
    /// for the ground force `(F_x, F_y)/F_z = r` (the corners `c − r·rise`)
    /// and its extents (along and across a footstep walk's heading).
    fn projected(&self, r: [f64; 2]) -> Option<(Polygon, [[f64; 2]; 2])> {
        let feet = self.stepped.as_ref()?;
        let polygon = projected_hull(feet.iter().map(|(c, h)| (c.as_slice(), *h)), r);
        let extent = match self.turn.as_deref() {
            Some(turn) => {
                let turned: Vec<[f64; 2]> =
                    polygon.vertices.iter().map(|&v| turn.along(v)).collect();
                Polygon::hull(&turned).extent()
            }
            None => polygon.extent(),
        };
        Some((polygon, extent))
    }

    /// The support polygon and its extents: `projected` (of
    /// [`Self::projected`]) where the feet stand on two heights, else the
    /// instant's own.
    fn support<'a>(
        &'a self,
        projected: &'a Option<(Polygon, [[f64; 2]; 2])>,
    ) -> (&'a Polygon, [[f64; 2]; 2]) {
        match projected {
            Some((p, e)) => (p, *e),
            None => (&self.polygon, self.extent),
        }
    }

    /// The feet's sagittal states (stride-local in a footstep walk).
    pub(crate) fn feet(&self) -> &[FootState; 2] {
        &self.feet
    }

    /// A footstep walk's instant (docs/model.md §12): the placed feet, the
    /// trunk turned by `yaw`, the hull of the yawed soles' touching corners.
    pub(crate) fn placed(
        model: &Model,
        lateral: &Lateral,
        (t, kind): (f64, InstantKind),
        feet: &[PlacedFoot; 2],
        leaving: Option<(usize, Point)>,
        yaw: Jet,
        (lift, reference): (Jet, f64),
    ) -> SpatialInstant {
        let r = &model.robot;
        let f = &r.foot;
        let mut feet_sums = Sums3::default();
        for p in feet {
            let l_dot = p.frame.momentum_rate(&lateral.inertias.foot);
            feet_sums.add(f.mass, &p.com(f), l_dot, r.gravity);
        }
        let eps = model.sampling.contact_tolerance;
        let touching = [0, 1].map(|k| {
            let own = leaving.filter(|&(j, _)| j == k).map(|(_, q)| q);
            feet[k].touching_corners(f, eps, lateral.foot_width, own)
        });
        let polygon = Polygon::hull(&touching.concat());
        let rise = feet.map(|p| p.patch - reference);
        let two_heights = (0..2).any(|k| rise[k] != 0.0 && !touching[k].is_empty());
        let (trunk, trunk_offset, hip_offsets) =
            spatial_dynamics::turned_trunk(model, lateral, yaw);
        let [a, b] = touching;
        let turn = Turn {
            trunk_offset,
            hip_offsets,
            trunk_l_dot: trunk.momentum_rate(&lateral.inertias.trunk),
            trunk,
            feet: [feet[0].frame, feet[1].frame],
            left: [0, 1].map(|k| {
                let y = feet[k].frame.y.value();
                [y[0], y[1]]
            }),
            heading: {
                let (s, c) = yaw.v.sin_cos();
                [c, s]
            },
            lift,
        };
        let turned: Vec<[f64; 2]> = polygon.vertices.iter().map(|&v| turn.along(v)).collect();
        SpatialInstant {
            t,
            kind,
            sample: None,
            feet: [feet[0].state, feet[1].state],
            ankles: [feet[0].ankle, feet[1].ankle],
            forward: [feet[0].frame.x, feet[1].frame.x],
            feet_sums,
            extent: Polygon::hull(&turned).extent(),
            planes: polygon.half_planes(),
            polygon,
            footing: Footing {
                holds: feet.map(|p| (0.0, p.patch)),
                reference,
            },
            reports_plane: true,
            stepped: two_heights.then(|| [(a, rise[0]), (b, rise[1])]),
            turn: Some(Box::new(turn)),
        }
    }
}

/// The support polygon of the feet `feet` (left at `y = +W/2`, right at
/// `−W/2`) standing on `holds`: the convex hull of the sole corners at their
/// contact points; `leaving` does not count. Every evaluation instant's, and
/// the ROS 2 recording's at each sample.
pub fn support_polygon(
    model: &Model,
    lateral: &Lateral,
    feet: &[FootState; 2],
    leaving: Option<(usize, Point)>,
    holds: [(f64, f64); 2],
) -> Polygon {
    Polygon::hull(&touching_corners(model, lateral, feet, leaving, holds).concat())
}

/// Each foot's counting sole corners `(x, y)`: §7's contact points widened
/// across the sole (docs/model.md §11); on a terrain by §10's rule (heights
/// along the ground normal from the foot's foothold in `holds`), each at its
/// sole point's distance along the ground.
fn touching_corners(
    model: &Model,
    lateral: &Lateral,
    feet: &[FootState; 2],
    leaving: Option<(usize, Point)>,
    holds: [(f64, f64); 2],
) -> [Vec<[f64; 2]>; 2] {
    let f = &model.robot.foot;
    let eps = model.sampling.contact_tolerance;
    let ground = &model.ground;
    let side_y = [0.5 * lateral.step_width, -0.5 * lateral.step_width];
    let half = 0.5 * lateral.foot_width;
    [0, 1].map(|k| {
        let s = &feet[k];
        let own = leaving.filter(|&(j, _)| j == k).map(|(_, p)| p);
        contact_points_on(f, eps, s, own, ground, holds[k])
            .into_iter()
            .flat_map(|p| {
                let q = s.sole_point(f, p.along(f));
                let x = if ground.is_level() {
                    q.x.v
                } else {
                    ground.along((q.x.v, q.z.v))
                };
                [[x, side_y[k] - half], [x, side_y[k] + half]]
            })
            .collect()
    })
}

/// The support polygon of a footstep walk's sample (docs/model.md §12): the
/// hull of the yawed soles' touching corners, on raised patches projected
/// along the ground force onto the plane the ZMP is taken on. The ROS 2
/// recording's.
pub fn placed_support_polygon(model: &Model, lateral: &Lateral, s: &SpatialSample) -> Polygon {
    let f = &model.robot.foot;
    let eps = model.sampling.contact_tolerance;
    let (force, _) = s.body.ground_wrench(model, lateral);
    let r = [force[0] / force[2], force[1] / force[2]];
    let Some(turn) = &s.body.turn else {
        let footing = s.body.footing;
        let touching = touching_corners(model, lateral, &s.body.feet, None, footing.holds);
        if !model.ground.is_stairs() {
            return Polygon::hull(&touching.concat());
        }
        let rise = footing.holds.map(|h| h.1 - footing.reference);
        return projected_hull(touching.iter().map(Vec::as_slice).zip(rise), r);
    };
    let touching = turn
        .feet
        .map(|p| p.touching_corners(f, eps, lateral.foot_width, None));
    projected_hull(touching.iter().map(Vec::as_slice).zip(turn.rise), r)
}

/// The hull of each foot's touching corners moved by `−r·rise` (its patch's
/// height above the ZMP's plane, docs/model.md §12): the support polygon on
/// that plane for the ground force `(F_x, F_y)/F_z = r`.
fn projected_hull<'a>(feet: impl Iterator<Item = (&'a [[f64; 2]], f64)>, r: [f64; 2]) -> Polygon {
    let corners: Vec<[f64; 2]> = feet
        .flat_map(|(c, h)| {
            c.iter().map(move |p| {
                if h != 0.0 {
                    [p[0] - r[0] * h, p[1] - r[1] * h]
                } else {
                    *p
                }
            })
        })
        .collect();
    Polygon::hull(&corners)
}

/// [`LANES`] consecutive instants' hip-independent 3-D inputs, lane by lane.
#[derive(Debug, Clone)]
struct Block {
    t: [f64; LANES],
    ankles: [Vec3<Lanes>; 2],
    forward: [Vec3<Lanes>; 2],
    feet_sums: Sums3<Lanes>,
    polygons: PolygonLanes,
}

impl Block {
    /// The block of `instants` (the last block padded with copies of the
    /// last instant); the ankles at `y = ±W/2`.
    fn of(instants: &[SpatialInstant], side_y: [f64; 2]) -> Block {
        let mut b = Block {
            t: [0.0; LANES],
            ankles: [Vec3::default(); 2],
            forward: [Vec3::default(); 2],
            feet_sums: Sums3::default(),
            polygons: PolygonLanes::of(std::array::from_fn(|k| {
                &instants[k.min(instants.len() - 1)].polygon
            })),
        };
        let put = |lanes: &mut Vec3<Lanes>, v: Vec3, k: usize| {
            for (l, j) in [
                (&mut lanes.x, v.x),
                (&mut lanes.y, v.y),
                (&mut lanes.z, v.z),
            ] {
                (l.v.0[k], l.d.0[k], l.dd.0[k]) = (j.v, j.d, j.dd);
            }
        };
        for k in 0..LANES {
            let i = &instants[k.min(instants.len() - 1)];
            b.t[k] = i.t;
            for (f, foot) in i.feet.iter().enumerate() {
                put(&mut b.ankles[f], ankle(foot, side_y[f]), k);
                put(&mut b.forward[f], forward(foot.angle), k);
            }
            let (s, f) = (&mut b.feet_sums, &i.feet_sums);
            (s.num_x.0[k], s.num_y.0[k], s.den.0[k]) = (f.num_x, f.num_y, f.den);
            (s.fx.0[k], s.fy.0[k]) = (f.fx, f.fy);
        }
        b
    }
}

/// A foot's ankle at the lateral offset `y`.
fn ankle(foot: &FootState, y: f64) -> Vec3 {
    Vec3::new(foot.ankle.x, Jet::constant(y), foot.ankle.z)
}

/// The gaps of the ZMP `(x, y)` (along the heading on a footstep walk)
/// to the support polygon's extents `[[x_min, x_max], [y_min, y_max]]`.
fn extent_gaps([x, y]: [f64; 2], [ex, ey]: [[f64; 2]; 2]) -> [f64; 2] {
    [(x - ex[0]).min(ex[1] - x), (y - ey[0]).min(ey[1] - y)]
}

/// One instant of one hip in 3-D: the solved legs and ZMP, the signed
/// distance `d` and the gaps to the polygon's x and y extents.
pub(crate) struct Measured {
    sums: Sums3,
    solved: Solved,
    pub(crate) d: f64,
    pub(crate) gaps: [f64; 2],
}

/// The margins of one hip in 3-D.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialSummary {
    /// `margin.min` is the 3-D signed distance's minimum.
    pub margin: MarginSummary,
    pub sagittal_min: f64,
    pub lateral_min: f64,
}

/// One instant of the 3-D optimiser's margin model (docs/model.md §11).
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialLinearisation {
    /// Step-local time (s).
    pub t: f64,
    /// Per half-plane `n·z ≥ c` of the support polygon: the gap `n·z − c`
    /// of the ZMP `z` (m) and its exact gradient with respect to
    /// `(x_h, ẋ_h, ẍ_h, y_h, ẏ_h, ÿ_h)`. Inside the polygon the smallest gap
    /// is the signed distance.
    pub gaps: Vec<(f64, [f64; 6])>,
    /// The ZMP's signed distance to the polygon (m), the same bits as an
    /// instant's score: the optimiser scores a point from its
    /// linearisation.
    pub d: f64,
    /// The ZMP's gaps to the polygon's x and y extents (m), the same bits
    /// as the score's: with `d`, what a report takes from an instant.
    pub extent_gaps: [f64; 2],
    /// Per leg: the hip–ankle distance `ℓ` (m) and `∂ℓ/∂(x_h, y_h)`.
    pub legs: [(f64, [f64; 2]); 2],
}

/// Everything one instant's hip gives, for the series.
struct Solved {
    hip: [f64; 3],
    zmp: [f64; 2],
    legs: [SpatialLeg; 2],
    /// On two patches: the support polygon for this hip, and its extents.
    projected: Option<(Polygon, [[f64; 2]; 2])>,
}

/// The hip-independent part of a 3-D evaluation: build once per model.
#[derive(Debug, Clone)]
pub struct SpatialStage {
    stage: Stage,
    lateral: Lateral,
    instants: Vec<SpatialInstant>,
    /// The instants in order, [`LANES`] at a time.
    blocks: Vec<Block>,
    /// Trunk centre of mass relative to the hip in x, and its height (m).
    trunk_com: (f64, f64),
    trunk_frame: Frame,
    /// On stairs the polygon moves with the hip (its corners are projected
    /// along the ground force), so the lanes' fixed polygons do not apply.
    projects: bool,
}

impl SpatialStage {
    /// The stage of `model` on its terrain (docs/model.md §11, *On slopes
    /// and stairs*).
    pub fn new(model: &Model, lateral: &Lateral) -> Result<SpatialStage> {
        let stage = Stage::new(model);
        let instants: Vec<SpatialInstant> = stage
            .instants()
            .map(|i| {
                let footing = Footing {
                    holds: i.holds,
                    reference: 0.0,
                };
                SpatialInstant::new(
                    model,
                    lateral,
                    i.t,
                    i.kind,
                    i.sample,
                    (i.feet, footing),
                    i.leaving,
                )
            })
            .collect();
        let side_y = [0.5 * lateral.step_width, -0.5 * lateral.step_width];
        let blocks = instants
            .chunks(LANES)
            .map(|c| Block::of(c, side_y))
            .collect();
        let g = &model.gait;
        let (s, c) = g.trunk_angle.sin_cos();
        let trunk = &model.robot.trunk;
        let reach = trunk.com_ratio * trunk.length;
        Ok(SpatialStage {
            stage,
            lateral: *lateral,
            instants,
            blocks,
            trunk_com: (reach * c, g.hip_height + reach * s),
            trunk_frame: Frame::pitched(Jet::constant(g.trunk_angle - FRAC_PI_2)),
            projects: model.ground.is_stairs(),
        })
    }

    pub fn model(&self) -> &Model {
        self.stage.model()
    }

    pub fn lateral(&self) -> &Lateral {
        &self.lateral
    }

    /// The legs, the ZMP and its margins at one instant.
    fn measure(&self, inst: &SpatialInstant, x_h: Jet, y_h: Jet) -> Result<Measured> {
        let (sums, legs) = self.legs_and_sums(inst, x_h, y_h)?;
        let turn = inst.turn.as_deref();
        let z_h = self.hip_z(turn, x_h).v;
        let zmp = sums.zmp_on(inst.footing.reference);
        let along = turn.map_or(zmp, |t| t.along(zmp));
        let projected = inst.projected([sums.fx / sums.den, sums.fy / sums.den]);
        let (polygon, extent) = inst.support(&projected);
        Ok(Measured {
            sums,
            d: polygon.signed_distance(zmp),
            gaps: extent_gaps(along, extent),
            solved: Solved {
                hip: [x_h.v, y_h.v, z_h],
                zmp,
                legs,
                projected,
            },
        })
    }

    /// The hip's height at an instant: `z_h`, raised on a footstep walk's
    /// patches; on a terrain `z_h + (Δz/D_s)·x_h` (docs/model.md §10).
    #[inline(always)]
    fn hip_z<S: Real>(&self, turn: Option<&Turn>, x_h: Jet<S>) -> Jet<S> {
        let model = self.stage.model();
        let z_h = model.gait.hip_height;
        match turn {
            Some(t) => (Jet::constant(z_h) + t.lift).lift(),
            None => model.ground.hip_z(z_h, x_h),
        }
    }

    /// Both legs and the ZMP sums for the hip `(x_h, y_h)`; the jets'
    /// entries are plain values or carry derivatives with respect to the hip.
    #[inline(always)]
    fn legs_and_sums<S: Scalar + Lanewise + Default>(
        &self,
        inst: &SpatialInstant,
        x_h: Jet<S>,
        y_h: Jet<S>,
    ) -> Result<(Sums3<S>, [SpatialLeg<S>; 2])> {
        let mut legs = [SpatialLeg::default(); 2];
        let sums = self.body(
            &inst.feet_sums.lift(),
            &inst.ankles.map(|a| a.lift()),
            &inst.forward.map(|a| a.lift()),
            x_h,
            y_h,
            inst.t,
            inst.turn.as_deref(),
            |k, leg| legs[k] = leg,
        )?;
        if sums.den.value() <= 0.0 {
            return Err(Error::Airborne {
                time: inst.t,
                vertical_force: sums.den.value(),
            });
        }
        Ok((sums, legs))
    }

    /// The trunk and both legs added to the feet's sums `feet_sums`, for one
    /// instant or a block of them (docs/model.md §11); `keep` sees each leg
    /// solved (the lanes keep none, which spares copying them).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn body<S: Lanewise>(
        &self,
        feet_sums: &Sums3<S>,
        ankles: &[Vec3<S>; 2],
        forward: &[Vec3<S>; 2],
        x_h: Jet<S>,
        y_h: Jet<S>,
        t: f64,
        turn: Option<&Turn>,
        mut keep: impl FnMut(usize, SpatialLeg<S>),
    ) -> Result<Sums3<S>> {
        let model = self.stage.model();
        let r = &model.robot;
        let lat = &self.lateral;
        let g = r.gravity;
        let ground = &model.ground;
        let z_h = self.hip_z(turn, x_h);
        let hip_y = [0.5 * lat.hip_width, -0.5 * lat.hip_width];
        let mut sums = *feet_sums;
        let inertia = &lat.inertias;
        let hip = Vec3::new(x_h, y_h, z_h);
        // The trunk: turned with a footstep walk's feet, else upright and
        // still (no angular momentum change).
        match turn {
            Some(turn) => {
                let l_dot = turn.trunk_l_dot;
                let l_dot = [S::cst(l_dot[0]), S::cst(l_dot[1]), S::cst(l_dot[2])];
                sums.add(r.trunk.mass, &(hip + turn.trunk_offset.lift()), l_dot, g);
            }
            None => {
                let trunk = Vec3::new(
                    x_h + Jet::constant(self.trunk_com.0),
                    y_h,
                    ground.hip_z(self.trunk_com.1, x_h),
                );
                sums.add_on(ground, r.trunk.mass, &trunk, [S::cst(0.0); 3], g);
            }
        }
        for (k, side) in [(0, Leg::Left), (1, Leg::Right)] {
            let l = match turn {
                Some(turn) => {
                    let at = hip + turn.hip_offsets[k].lift();
                    spatial_leg_facing(r, at, ankles[k], forward[k], turn.left[k], side, t)?
                }
                None => {
                    let at = Vec3::new(x_h, y_h + Jet::constant(hip_y[k]), z_h);
                    spatial_leg_along(r, at, ankles[k], forward[k], side, t)?
                }
            };
            sums.add_on(
                ground,
                r.thigh.mass,
                &l.thigh_com,
                l.thigh.momentum_rate(&inertia.thigh),
                g,
            );
            sums.add_on(
                ground,
                r.shin.mass,
                &l.shin_com,
                l.shin.momentum_rate(&inertia.shin),
                g,
            );
            keep(k, l);
        }
        Ok(sums)
    }

    /// The per-instant loop; `visit` sees each sample.
    fn run(
        &self,
        hip: &HipTrajectory,
        sway: &Sway,
        mut visit: impl FnMut(&SpatialInstant, &Solved, f64),
    ) -> Result<SpatialSummary> {
        let mut best: Option<(f64, f64, InstantKind)> = None;
        let (mut sagittal, mut lateral) = (f64::INFINITY, f64::INFINITY);
        let (mut sum, mut count, mut friction) = (0.0, 0usize, 0.0f64);
        for inst in &self.instants {
            let Measured {
                sums,
                solved,
                d,
                gaps,
            } = self.measure(inst, hip.eval(inst.t), sway.eval(inst.t))?;
            sagittal = sagittal.min(gaps[0]);
            lateral = lateral.min(gaps[1]);
            friction = friction.max(sums.friction());
            if best.is_none_or(|(b, _, _)| d < b) {
                best = Some((d, inst.t, inst.kind));
            }
            if inst.sample.is_some() {
                sum += d;
                count += 1;
                visit(inst, &solved, d);
            }
        }
        let (min, min_time, min_kind) = best.expect("a period has at least two samples");
        Ok(SpatialSummary {
            margin: MarginSummary {
                min,
                min_time,
                min_kind,
                mean: sum / count as f64,
                friction_required: friction,
            },
            sagittal_min: sagittal,
            lateral_min: lateral,
        })
    }

    /// The evaluation instants' step-local times.
    pub fn instant_times(&self) -> impl Iterator<Item = f64> + '_ {
        self.instants.iter().map(|i| i.t)
    }

    /// The 3-D margin model at the hip `(x_h, y_h)`: every half-plane's gap
    /// with its exact gradient (forward-mode duals through the spatial legs)
    /// and both leg lengths with theirs.
    pub fn linearise(&self, hip: &HipTrajectory, sway: &Sway) -> Result<Vec<SpatialLinearisation>> {
        self.instants
            .iter()
            .map(|inst| self.linearise_at(inst, hip.eval(inst.t), sway.eval(inst.t)))
            .collect()
    }

    /// [`Self::linearise`] at one instant for the hip `(x_h, y_h)`.
    ///
    /// Where the processor has AVX the duals' arithmetic is compiled a
    /// second time for it (a six-entry gradient in two vector instructions
    /// per operation instead of three); no instruction that rounds
    /// differently (FMA) is enabled, so both give the same bits.
    pub(crate) fn linearise_at(
        &self,
        inst: &SpatialInstant,
        x: Jet,
        y: Jet,
    ) -> Result<SpatialLinearisation> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the processor was just found to support AVX.
            return unsafe { self.linearise_at_avx(inst, x, y) };
        }
        self.linearise_at_body(inst, x, y)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn linearise_at_avx(
        &self,
        inst: &SpatialInstant,
        x: Jet,
        y: Jet,
    ) -> Result<SpatialLinearisation> {
        self.linearise_at_body(inst, x, y)
    }

    /// [`Self::linearise_at`] in the portable build (no AVX).
    #[inline(always)]
    pub(crate) fn linearise_at_body(
        &self,
        inst: &SpatialInstant,
        x: Jet,
        y: Jet,
    ) -> Result<SpatialLinearisation> {
        let lat = &self.lateral;
        let turn = inst.turn.as_deref();
        let z_h = self.hip_z(turn, x).v;
        // On a terrain the hip's height follows x_h (docs/model.md §10).
        let grade = if turn.is_some() {
            0.0
        } else {
            self.stage.model().ground.grade
        };
        let side_y = [0.5 * lat.step_width, -0.5 * lat.step_width];
        let hip_y = [0.5 * lat.hip_width, -0.5 * lat.hip_width];
        let seed = |j: Jet, k: usize| {
            Jet::new(
                Dual6::seed(j.v, k),
                Dual6::seed(j.d, k + 1),
                Dual6::seed(j.dd, k + 2),
            )
        };
        let (sums, _) = self.legs_and_sums(inst, seed(x, 0), seed(y, 3))?;
        let [zx, zy] = sums.zmp_on(inst.footing.reference);
        // On two heights the polygon moves with the hip; it is held at
        // this hip's (docs/model.md §11, §12).
        let r = [sums.fx.v / sums.den.v, sums.fy.v / sums.den.v];
        let projected = inst.projected(r);
        let zmp = [zx.v, zy.v];
        let (polygon, extent) = inst.support(&projected);
        let d = polygon.signed_distance(zmp);
        let along = turn.map_or(zmp, |t| t.along(zmp));
        let planes = projected.as_ref().map(|p| p.0.half_planes());
        let gaps = planes
            .as_ref()
            .unwrap_or(&inst.planes)
            .iter()
            .map(|&(n, c)| {
                let gap = zx * n[0] + zy * n[1];
                (gap.v - c, gap.g)
            })
            .collect();
        let leg = |k: usize| {
            let a = inst.ankles[k].value();
            let d = match turn {
                None => [x.v - a[0], y.v + hip_y[k] - side_y[k], z_h - a[2]],
                Some(turn) => {
                    let o = turn.hip_offsets[k].value();
                    [x.v + o[0] - a[0], y.v + o[1] - a[1], z_h - a[2]]
                }
            };
            let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if grade != 0.0 {
                return (l, [(d[0] + grade * d[2]) / l, d[1] / l]);
            }
            (l, [d[0] / l, d[1] / l])
        };
        Ok(SpatialLinearisation {
            t: inst.t,
            gaps,
            d,
            extent_gaps: extent_gaps(along, extent),
            legs: [leg(0), leg(1)],
        })
    }

    /// The walk's evaluation instants of `phase` with their hip-independent
    /// 3-D state, as [`Self::evaluate_walk`] builds them.
    pub(crate) fn walk_instants(&self, walk: &Walk, phase: Phase) -> Vec<SpatialInstant> {
        let model = self.stage.model();
        walk.instants_of(phase)
            .into_iter()
            .map(|(i, (feet, holds, z_ref))| {
                let footing = Footing::on(&model.ground, holds, z_ref);
                SpatialInstant::new(
                    model,
                    &self.lateral,
                    i.t,
                    i.kind,
                    None,
                    (&feet, footing),
                    i.leaving,
                )
            })
            .collect()
    }

    /// One instant at the hip `(x_h, y_h)`: the signed distance and the
    /// gaps to the polygon's extents, and what its series sample needs
    /// ([`Self::record`]); instants are scored on both cores and recorded
    /// in order.
    pub(crate) fn score(&self, inst: &SpatialInstant, x_h: Jet, y_h: Jet) -> Result<Measured> {
        self.measure(inst, x_h, y_h)
    }

    /// Pushes a scored instant's sample onto `series`.
    pub(crate) fn record(&self, series: &mut Series, inst: &SpatialInstant, m: &Measured) {
        push_sample(series, inst, &m.solved, &self.trunk_frame, m.d);
    }

    /// The 3-D margins of one hip: no series, for searches. [`LANES`]
    /// instants are solved side by side; when one of them fails, the
    /// instant-by-instant loop runs to name the first failure.
    pub fn margin(&self, hip: &HipTrajectory, sway: &Sway) -> Result<SpatialSummary> {
        match self.margin_lanes(hip, sway) {
            Some(m) => Ok(m),
            None => self.run(hip, sway, |_, _, _| {}),
        }
    }

    /// The 3-D margins of a feasible hip, `None` for an unreachable or
    /// airborne one: for grids, whose maps keep no error, so that an
    /// infeasible point costs no instant-by-instant rerun. The lanes fail
    /// exactly where the loop does (a block fails when one of its instants
    /// does, and the padding repeats a real instant).
    pub fn feasible_margin(&self, hip: &HipTrajectory, sway: &Sway) -> Option<SpatialSummary> {
        self.margin_lanes(hip, sway)
    }

    /// [`Self::margin`] on lanes, compiled a second time for AVX where the
    /// processor has it (no FMA: both builds give the scalar loop's bits).
    fn margin_lanes(&self, hip: &HipTrajectory, sway: &Sway) -> Option<SpatialSummary> {
        if self.projects {
            return self.run(hip, sway, |_, _, _| {}).ok();
        }
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the processor was just found to support AVX.
            return unsafe { self.margin_lanes_avx(hip, sway) };
        }
        self.lanes(hip, sway)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn margin_lanes_avx(&self, hip: &HipTrajectory, sway: &Sway) -> Option<SpatialSummary> {
        self.lanes(hip, sway)
    }

    /// The lanes' loop: the same summary as [`Self::run`], bit for bit, or
    /// `None` when an instant fails.
    #[inline(always)]
    fn lanes(&self, hip: &HipTrajectory, sway: &Sway) -> Option<SpatialSummary> {
        let mut best: Option<(f64, usize)> = None;
        let (mut sagittal, mut lateral) = (f64::INFINITY, f64::INFINITY);
        let (mut sum, mut count, mut friction) = (0.0, 0usize, 0.0f64);
        for (b, block) in self.blocks.iter().enumerate() {
            let (x_h, y_h) = (hip.eval_lanes(block.t), sway.eval_lanes(block.t));
            let t = block.t[0];
            let sums = self
                .body(
                    &block.feet_sums,
                    &block.ankles,
                    &block.forward,
                    x_h,
                    y_h,
                    t,
                    None,
                    |_, _| {},
                )
                .ok()?;
            if !sums.den.all(|d| d > 0.0) {
                return None;
            }
            let [zx, zy] = sums.zmp();
            let needed = sums.friction();
            let distance = block.polygons.signed_distance([zx, zy]);
            let first = b * LANES;
            for k in 0..(self.instants.len() - first).min(LANES) {
                let inst = &self.instants[first + k];
                let (x, y) = (zx.0[k], zy.0[k]);
                let [ex, ey] = inst.extent;
                sagittal = sagittal.min((x - ex[0]).min(ex[1] - x));
                lateral = lateral.min((y - ey[0]).min(ey[1] - y));
                friction = friction.max(needed.0[k]);
                let d = distance.0[k];
                if best.is_none_or(|(m, _)| d < m) {
                    best = Some((d, first + k));
                }
                if inst.sample.is_some() {
                    sum += d;
                    count += 1;
                }
            }
        }
        let (min, at) = best.expect("a period has at least two samples");
        Some(SpatialSummary {
            margin: MarginSummary {
                min,
                min_time: self.instants[at].t,
                min_kind: self.instants[at].kind,
                mean: sum / count as f64,
                friction_required: friction,
            },
            sagittal_min: sagittal,
            lateral_min: lateral,
        })
    }

    /// The 3-D evaluation of a whole walk with its lateral hip `sway`
    /// ([`Walk::sway`], or shaped; docs/model.md §11, docs/walk.md §7):
    /// every instant of the walk with the hip `(x_h, y_h)` of
    /// [`Walk::hip`] and [`Walk::hip_y`], its feet's polygon and the signed
    /// distance, the phases' margins with `sagittal_min` and `lateral_min`,
    /// the twelve joints' peaks at the walk's samples (as the steady 3-D
    /// report's), and the 3-D series on request.
    pub fn evaluate_walk(
        &self,
        walk: &Walk,
        sway: &WalkSway,
        with_series: bool,
    ) -> Result<WalkReport> {
        let model = self.stage.model();
        walk.evaluate_by(with_series, |at| {
            let i = at.instant;
            let footing = Footing::on(&model.ground, at.holds, at.z_ref);
            let inst = SpatialInstant::new(
                model,
                &self.lateral,
                i.t,
                i.kind,
                None,
                (&at.feet, footing),
                i.leaving,
            );
            let m = self.measure(&inst, walk.hip(i.t), walk.hip_y(sway, i.t))?;
            if let Some(a) = at.actuators {
                let s = self.walk_sample(walk, sway, i.t, (at.feet, footing))?;
                a.record_spatial(i.t, &s.joints, &s.torques);
            }
            if let Some(s) = at.series {
                push_sample(s, &inst, &m.solved, &self.trunk_frame, m.d);
            }
            Ok(InstantScore {
                d: m.d,
                gaps: Some(m.gaps),
            })
        })
    }

    /// The 3-D inverse dynamics of a walk at `t` with the feet `feet`
    /// (absolute, [`Walk::feet_on`], with where they stand) and the hip
    /// `(x_h, y_h)` of [`Walk::hip`] and [`Walk::hip_y`]: what the walk's
    /// actuators and its export see.
    pub fn walk_sample(
        &self,
        walk: &Walk,
        sway: &WalkSway,
        t: f64,
        feet: ([FootState; 2], Footing),
    ) -> Result<SpatialSample> {
        let model = self.stage.model();
        let body = SpatialBody::new(
            model,
            &self.lateral,
            walk.hip(t),
            walk.hip_y(sway, t),
            feet,
            t,
        )?;
        spatial_dynamics::solve(model, &self.lateral, body)
    }

    /// The full report, with the series on request.
    pub fn evaluate(&self, hip: &HipTrajectory, sway: &Sway, with_series: bool) -> Result<Report> {
        let mut series = with_series.then(Series::default);
        let summary = self.run(hip, sway, |inst, solved, d| {
            if let Some(s) = series.as_mut() {
                push_sample(s, inst, solved, &self.trunk_frame, d);
            }
        })?;
        let mut report = self.stage.report(summary.margin, series);
        report.margin.sagittal_min = Some(summary.sagittal_min);
        report.margin.lateral_min = Some(summary.lateral_min);
        report.actuators = Some(self.actuators(hip, sway, with_series)?);
        Ok(report)
    }

    /// The 3-D inverse dynamics at the `N + 1` samples of the period
    /// (docs/model.md §11, "Joint torques in 3-D").
    pub fn samples(&self, hip: &HipTrajectory, sway: &Sway) -> Result<Vec<SpatialSample>> {
        let model = self.stage.model();
        self.instants
            .iter()
            .filter(|i| i.sample.is_some())
            .map(|i| {
                let body = SpatialBody::new(
                    model,
                    &self.lateral,
                    hip.eval(i.t),
                    sway.eval(i.t),
                    (i.feet, i.footing),
                    i.t,
                )?;
                spatial_dynamics::solve(model, &self.lateral, body)
            })
            .collect()
    }

    /// Peak torques and velocities of all twelve joints over the samples
    /// (and their series on request).
    pub fn actuators(
        &self,
        hip: &HipTrajectory,
        sway: &Sway,
        with_series: bool,
    ) -> Result<Actuators> {
        let mut out = Actuators {
            series: with_series.then(ActuatorSeries::default),
            ..Actuators::default()
        };
        for s in self.samples(hip, sway)? {
            out.record_spatial(s.body.time, &s.joints, &s.torques);
        }
        Ok(out)
    }
}

fn push_sample(s: &mut Series, inst: &SpatialInstant, solved: &Solved, trunk: &Frame, d: f64) {
    let (polygon, [ex, _]) = match &solved.projected {
        Some((p, e)) => (p, *e),
        None => (&inst.polygon, inst.extent),
    };
    let joints = [0, 1].map(|k| match inst.turn.as_deref() {
        None => spatial_joints(trunk, &solved.legs[k], &Frame::pitched(inst.feet[k].angle)),
        Some(turn) => spatial_joints(&turn.trunk, &solved.legs[k], &turn.feet[k]),
    });
    let pitch = |j: &SpatialJoints| JointAngles {
        hip: j.hip,
        knee: j.knee,
        ankle: j.ankle,
    };
    s.push(Sample {
        t: inst.t,
        hip_x: solved.hip[0],
        hip_z: solved.hip[2],
        zmp: solved.zmp[0],
        region: Region {
            min: ex[0],
            max: ex[1],
        },
        margin: d,
        feet: &inst.feet,
        joints: joints.each_ref().map(pitch),
    });
    if let Some(turn) = inst.turn.as_deref() {
        // The stride-local x above is the distance along the stride.
        for (k, out) in [&mut s.left, &mut s.right].into_iter().enumerate() {
            let a = inst.ankles[k].value();
            let y = turn.feet[k].y.value();
            *out.x.last_mut().expect("pushed above") = a[0];
            *out.z.last_mut().expect("pushed above") = a[2];
            out.y.push(a[1]);
            out.yaw.push((-y[0]).atan2(y[1]));
        }
        s.hip_yaw.push(turn.heading[1].atan2(turn.heading[0]));
    }
    if inst.reports_plane {
        s.zmp_z.push(inst.footing.reference);
    }
    s.zmp_y.push(solved.zmp[1]);
    s.hip_y.push(solved.hip[1]);
    s.region.push(polygon.vertices.clone());
    let [l, r] = &joints;
    for (series, pick) in [
        (&mut s.joints, (|j: Jet| j.v) as fn(Jet) -> f64),
        (&mut s.joint_velocities, |j: Jet| j.d),
        (&mut s.joint_accelerations, |j: Jet| j.dd),
    ] {
        series.left_hip_yaw.push(pick(l.hip_yaw));
        series.left_hip_roll.push(pick(l.hip_roll));
        series.left_ankle_roll.push(pick(l.ankle_roll));
        series.right_hip_yaw.push(pick(r.hip_yaw));
        series.right_hip_roll.push(pick(r.hip_roll));
        series.right_ankle_roll.push(pick(r.ankle_roll));
    }
}

/// Evaluates the two-knot hip `(x_sd, x_ed)` with the lateral knots
/// `(y_s, y_e)` on a validated model (docs/model.md §11).
pub fn evaluate_lateral(
    model: &Model,
    lateral: &Lateral,
    hip: HipKnots,
    sway: LateralKnots,
    with_series: bool,
) -> Result<Report> {
    crate::plan::evaluate::validate_hip(hip)?;
    sway.validate(["hip.y_s", "hip.y_e"])?;
    let stage = SpatialStage::new(model, lateral)?;
    stage.evaluate(
        &HipTrajectory::two_knot(&model.gait, hip),
        &Sway::two_knot(&model.gait, sway),
        with_series,
    )
}

/// The lateral search box and the fixed knots of the decoupled plan
/// (docs/model.md §11).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LateralSearch {
    pub lateral: Lateral,
    /// Stage 1's fixed lateral knots.
    pub knots: LateralKnots,
    /// Stage 2's ranges (m), on the sagittal grid's resolution.
    pub y_s: [f64; 2],
    pub y_e: [f64; 2],
}

impl LateralSearch {
    /// Both lateral axes of `resolution`, checked as the sagittal ones are.
    pub fn axes(&self, resolution: f64) -> Result<(Vec<f64>, Vec<f64>)> {
        Grid {
            resolution,
            x_sd: self.y_s,
            x_ed: self.y_e,
        }
        .axes()
        .map_err(|e| match e {
            Error::InvalidField { field, reason } => Error::InvalidField {
                field: field.replace("x_sd", "y_s").replace("x_ed", "y_e"),
                reason,
            },
            other => other,
        })
    }
}

/// The lateral stage's map: `margin[i][j]` (its `lateral_min`) for `y_s[i]`,
/// `y_e[j]`, `None` where unreachable or airborne.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct LateralMap {
    pub y_s: Vec<f64>,
    pub y_e: Vec<f64>,
    pub margin: Vec<Vec<Option<f64>>>,
}

/// Stage 2's counts and map (`search.lateral`).
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct LateralSummary {
    pub evaluated: usize,
    pub infeasible: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub map: Option<LateralMap>,
}

/// Stage 1's counts and map, with stage 2's.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct LateralSearchSummary {
    pub evaluated: usize,
    pub infeasible: usize,
    pub resolution: f64,
    /// Stage 1's map of `sagittal_min`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub map: Option<MarginMap>,
    pub lateral: LateralSummary,
}

/// The best point of both stages.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct LateralPlanHip {
    pub x_sd: f64,
    pub x_ed: f64,
    pub y_s: f64,
    pub y_e: f64,
    /// The best heel-off delay `T_h` (s), when `search.heel_off_delay` was
    /// searched.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub heel_off_delay: Option<f64>,
}

/// The `plan` response with the lateral plane (docs/api.md "The lateral
/// plane"): both pairs of knots, the 3-D report and both stages' counts.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct LateralPlan {
    pub hip: LateralPlanHip,
    pub margin: MarginReport,
    pub search: LateralSearchSummary,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub series: Option<Series>,
    /// Peak torques and velocities of all twelve joints (docs/model.md §11).
    pub actuators: Actuators,
    /// The whole walk in 3-D, when `steps` was asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub walk: Option<WalkReport>,
}

/// One grid of two knots scored in parallel: `score` gives the objective
/// and a tie-breaker (larger wins) or `None` for an infeasible point. Ties
/// of both go to the first point in order. Returns the map of objectives,
/// the best indices and the infeasible count.
type Scored = (Vec<Vec<Option<f64>>>, Option<(usize, usize)>, usize);

fn score_grid(
    a: &[f64],
    b: &[f64],
    stop: Stop,
    score: impl Fn(f64, f64) -> Option<(f64, f64)> + Sync,
) -> Result<Scored> {
    let done = AtomicUsize::new(0);
    let flat: std::result::Result<Vec<Option<(f64, f64)>>, ()> = (0..a.len() * b.len())
        .into_par_iter()
        .map(|k| {
            if stop() {
                return Err(());
            }
            done.fetch_add(1, Ordering::Relaxed);
            Ok(score(a[k / b.len()], b[k % b.len()]))
        })
        .collect();
    let flat = flat.map_err(|()| Error::Cancelled {
        evaluated: done.into_inner(),
    })?;
    let mut best: Option<((f64, f64), usize)> = None;
    let mut infeasible = 0;
    for (k, s) in flat.iter().enumerate() {
        match *s {
            None => infeasible += 1,
            Some(s) => {
                if best.is_none_or(|(b, _)| s.0 > b.0 || (s.0 == b.0 && s.1 > b.1)) {
                    best = Some((s, k));
                }
            }
        }
    }
    let map = flat
        .chunks(b.len())
        .map(|row| row.iter().map(|s| s.map(|s| s.0)).collect())
        .collect();
    Ok((
        map,
        best.map(|(_, k)| (k / b.len(), k % b.len())),
        infeasible,
    ))
}

/// The paper's decoupled method in 3-D (docs/model.md §11): stage 1 grids
/// `(x_sd, x_ed)` on `sagittal_min` with the lateral knots fixed, stage 2
/// grids `(y_s, y_e)` on `lateral_min` (ties: the larger 3-D margin) at
/// stage 1's best point; then the full 3-D report of the result.
pub fn plan_lateral(
    model: &Model,
    grid: &Grid,
    search: &LateralSearch,
    with_map: bool,
    with_series: bool,
    stop: Stop,
) -> Result<LateralPlan> {
    let (xs, xe) = grid.axes()?;
    let (ys, ye) = search.axes(grid.resolution)?;
    search.knots.validate(["hip.y_s", "hip.y_e"])?;
    let stage = SpatialStage::new(model, &search.lateral)?;
    let gait = &model.gait;
    let fixed = Sway::two_knot(gait, search.knots);
    let (map, best, infeasible) = score_grid(&xs, &xe, stop, |x_sd, x_ed| {
        let hip = HipTrajectory::two_knot(gait, HipKnots { x_sd, x_ed });
        stage
            .feasible_margin(&hip, &fixed)
            .map(|m| (m.sagittal_min, 0.0))
    })?;
    let evaluated = xs.len() * xe.len();
    let no_point = |evaluated, infeasible| Error::NoFeasiblePoint {
        evaluated,
        infeasible,
        lower_hip: None,
    };
    let (i, j) = best.ok_or(no_point(evaluated, infeasible))?;
    let knots = HipKnots {
        x_sd: xs[i],
        x_ed: xe[j],
    };
    let hip = HipTrajectory::two_knot(gait, knots);
    let (lateral_map, best, lateral_infeasible) = score_grid(&ys, &ye, stop, |y_s, y_e| {
        let sway = Sway::two_knot(gait, LateralKnots { y_s, y_e });
        stage
            .feasible_margin(&hip, &sway)
            .map(|m| (m.lateral_min, m.margin.min))
    })?;
    let (k, l) = best.ok_or(no_point(ys.len() * ye.len(), lateral_infeasible))?;
    let sway = LateralKnots {
        y_s: ys[k],
        y_e: ye[l],
    };
    let sway_trajectory = Sway::two_knot(gait, sway);
    let mut report = stage.evaluate(&hip, &sway_trajectory, with_series)?;
    let actuators = match report.actuators.take() {
        Some(a) => a,
        None => stage.actuators(&hip, &sway_trajectory, with_series)?,
    };
    Ok(LateralPlan {
        hip: LateralPlanHip {
            x_sd: knots.x_sd,
            x_ed: knots.x_ed,
            y_s: sway.y_s,
            y_e: sway.y_e,
            heel_off_delay: None,
        },
        margin: report.margin,
        search: LateralSearchSummary {
            evaluated,
            infeasible,
            resolution: grid.resolution,
            map: with_map.then(|| MarginMap {
                x_sd: xs.clone(),
                x_ed: xe.clone(),
                margin: map,
            }),
            lateral: LateralSummary {
                evaluated: ys.len() * ye.len(),
                infeasible: lateral_infeasible,
                map: with_map.then(|| LateralMap {
                    y_s: ys.clone(),
                    y_e: ye.clone(),
                    margin: lateral_map,
                }),
            },
        },
        series: report.series,
        actuators,
        walk: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::lateral::{LateralSpec, LinkOverrides};
    use crate::model::terrain::Terrain;
    use crate::model::{Preset, Robot, Sampling};

    /// The duals' gradient of every half-plane gap against central
    /// differences of the plain ZMP in each of `(x_h, ẋ_h, ẍ_h, y_h, ẏ_h,
    /// ÿ_h)`, with anisotropic inertias.
    fn fig8() -> Model {
        Model::new(
            Robot::default(),
            Preset::PaperFig8.gait(),
            Sampling::default(),
        )
        .unwrap()
    }

    /// fig8 at `z_h` 0.595 m (reachable on every terrain below) on `terrain`.
    fn fig8_on(terrain: Terrain) -> Model {
        let mut gait = Preset::PaperFig8.gait();
        gait.hip_height = 0.595;
        Model::on(Robot::default(), gait, Sampling::default(), terrain).unwrap()
    }

    /// The terrains the 3-D model composes with (docs/model.md §11, *On
    /// slopes and stairs*).
    fn terrains() -> [Terrain; 5] {
        [
            Terrain::Level,
            Terrain::Slope { angle: 0.1 },
            Terrain::Slope { angle: -0.2 },
            Terrain::Stairs {
                rise: 0.1,
                riser_offset: 0.265,
            },
            Terrain::Stairs {
                rise: -0.1,
                riser_offset: 0.265,
            },
        ]
    }

    #[test]
    fn gap_gradients_match_central_differences() {
        let models = std::iter::once(fig8()).chain(terrains().map(fig8_on));
        for model in models {
            let mut overrides = LinkOverrides::default();
            overrides.thigh.roll = Some(0.3);
            overrides.shin.yaw = Some(0.02);
            let lateral = Lateral::new(&model.robot, LateralSpec::default(), overrides).unwrap();
            let stage = SpatialStage::new(&model, &lateral).unwrap();
            gradients_match(&stage, &model);
        }
    }

    /// Every half-plane's gap and both leg lengths of the linearisation
    /// against central differences of the hip's six entries, the polygon
    /// held at the base hip's (on stairs it moves with the hip).
    fn gradients_match(stage: &SpatialStage, model: &Model) {
        let gait = &model.gait;
        let hip = HipTrajectory::two_knot(
            gait,
            HipKnots {
                x_sd: 0.17,
                x_ed: 0.325,
            },
        );
        let sway = Sway::two_knot(
            gait,
            LateralKnots {
                y_s: -0.02,
                y_e: 0.03,
            },
        );
        let lin = stage.linearise(&hip, &sway).unwrap();
        assert_eq!(lin.len(), stage.instants.len());
        let h = 1e-6;
        for (inst, l) in stage.instants.iter().zip(&lin).step_by(7) {
            let base = [hip.eval(inst.t), sway.eval(inst.t)];
            let moved = |k: usize, e: f64| {
                let mut j = base;
                let c = match k % 3 {
                    0 => &mut j[k / 3].v,
                    1 => &mut j[k / 3].d,
                    _ => &mut j[k / 3].dd,
                };
                *c += e;
                j
            };
            let zmp = |k: usize, e: f64| self::zmp_of(stage, inst, moved(k, e));
            let z = self::zmp_of(stage, inst, base);
            let measured = stage.measure(inst, base[0], base[1]).unwrap();
            let polygon = measured
                .solved
                .projected
                .map_or(inst.polygon.clone(), |p| p.0);
            let planes = polygon.half_planes();
            assert_eq!(planes.len(), l.gaps.len());
            for ((gap, g), (n, c)) in l.gaps.iter().zip(&planes) {
                assert!((gap - (n[0] * z[0] + n[1] * z[1] - c)).abs() < 1e-15);
                for (k, gk) in g.iter().enumerate() {
                    let (hi, lo) = (zmp(k, h), zmp(k, -h));
                    let fd = (n[0] * (hi[0] - lo[0]) + n[1] * (hi[1] - lo[1])) / (2.0 * h);
                    assert!(
                        (gk - fd).abs() < 1e-6 * (1.0 + fd.abs()),
                        "{k}: {gk} vs {fd}"
                    );
                }
            }
            for (leg, (length, grad)) in l.legs.iter().enumerate() {
                for (axis, k) in [(0, 0), (1, 3)] {
                    let [a, b] = [h, -h].map(|e| {
                        let j = moved(k, e);
                        stage.linearise_at(inst, j[0], j[1]).unwrap().legs[leg].0
                    });
                    let fd = (a - b) / (2.0 * h);
                    assert!(
                        (grad[axis] - fd).abs() < 1e-7,
                        "leg {leg}: {grad:?} vs {fd}"
                    );
                }
                assert!(*length > 0.0);
            }
            if polygon.signed_distance(z) > 0.0 {
                let least = l.gaps.iter().map(|g| g.0).fold(f64::INFINITY, f64::min);
                assert!((least - polygon.signed_distance(z)).abs() < 1e-12);
            }
        }
    }

    /// With each ankle under its hip and no sway every leg moves in its own
    /// vertical plane, so on every terrain the 3-D ZMP's `x` (along the
    /// slope, or on the rear tread) and the polygon's `x` extent are §10's
    /// (docs/model.md §11).
    #[test]
    fn planar_motion_is_the_sagittal_terrain_model() {
        for model in terrains().map(fig8_on) {
            let lateral = Lateral::new(
                &model.robot,
                LateralSpec::default(),
                LinkOverrides::default(),
            )
            .unwrap();
            let hip = HipKnots {
                x_sd: 0.17,
                x_ed: 0.325,
            };
            let flat = LateralKnots { y_s: 0.0, y_e: 0.0 };
            let spatial = evaluate_lateral(&model, &lateral, hip, flat, true).unwrap();
            let sagittal = crate::plan::evaluate::evaluate(&model, hip, true).unwrap();
            let (a, b) = (spatial.series.unwrap(), sagittal.series.unwrap());
            assert_eq!(a.zmp_x.len(), b.zmp_x.len());
            for k in 0..a.zmp_x.len() {
                assert!(
                    (a.zmp_x[k] - b.zmp_x[k]).abs() < 1e-12,
                    "{:?}",
                    model.terrain
                );
                assert!((a.region_min[k] - b.region_min[k]).abs() < 1e-12);
                assert!((a.region_max[k] - b.region_max[k]).abs() < 1e-12);
                assert!((a.hip_z[k] - b.hip_z[k]).abs() < 1e-15);
            }
            let m = spatial.margin;
            assert!((m.sagittal_min.unwrap() - sagittal.margin.min).abs() < 1e-12);
            assert_eq!(
                a.zmp_z.len(),
                if model.ground.is_stairs() {
                    a.t.len()
                } else {
                    0
                }
            );
        }
    }

    /// The lanes' summary (portable and dispatched builds) is the scalar
    /// loop's bit for bit, over hips near and far from the optimum, at a
    /// step whose instant count is not a multiple of the lanes; a hip out of
    /// reach fails the lanes and gets the scalar loop's error.
    #[test]
    fn lanes_match_the_scalar_loop_bit_for_bit() {
        let mut ragged = 0;
        for (preset, dt) in [
            (Preset::PaperFig7, 0.005),
            (Preset::PaperFig7, 0.003),
            (Preset::PaperFig8, 0.005),
            (Preset::PaperFig8, 0.003),
        ] {
            let sampling = Sampling {
                dt,
                ..Sampling::default()
            };
            let model = Model::new(Robot::default(), preset.gait(), sampling).unwrap();
            let mut overrides = LinkOverrides::default();
            overrides.thigh.roll = Some(0.3);
            overrides.shin.yaw = Some(0.02);
            let spec = LateralSpec {
                step_width: Some(0.24),
                ..LateralSpec::default()
            };
            let lateral = Lateral::new(&model.robot, spec, overrides).unwrap();
            let stage = SpatialStage::new(&model, &lateral).unwrap();
            ragged += usize::from(!stage.instants.len().is_multiple_of(LANES));
            let gait = &model.gait;
            let mut compared = 0;
            for (x_sd, x_ed, y_s, y_e) in [
                (0.17, 0.325, -0.025, 0.03),
                (0.1, 0.3, 0.0, 0.0),
                (0.2, 0.36, -0.06, 0.07),
                (0.05, 0.25, 0.04, -0.02),
            ] {
                let hip = HipTrajectory::two_knot(gait, HipKnots { x_sd, x_ed });
                let sway = Sway::two_knot(gait, LateralKnots { y_s, y_e });
                let scalar = stage.run(&hip, &sway, |_, _, _| {}).unwrap();
                assert_eq!(stage.lanes(&hip, &sway), Some(scalar));
                assert_eq!(stage.margin_lanes(&hip, &sway), Some(scalar));
                assert_eq!(stage.margin(&hip, &sway).unwrap(), scalar);
                compared += 1;
            }
            assert_eq!(compared, 4);
            let far = HipTrajectory::two_knot(
                gait,
                HipKnots {
                    x_sd: 0.6,
                    x_ed: 0.9,
                },
            );
            let sway = Sway::two_knot(gait, LateralKnots { y_s: 0.0, y_e: 0.0 });
            assert_eq!(stage.margin_lanes(&far, &sway), None);
            let scalar = stage.run(&far, &sway, |_, _, _| {}).unwrap_err();
            assert_eq!(stage.margin(&far, &sway).unwrap_err(), scalar);
            assert_eq!(stage.feasible_margin(&far, &sway), None);
        }
        assert!(ragged > 0, "a last block padded");
    }

    /// Over the paper's 10 mm box, the grids' margin fails exactly where the
    /// named-error one does, and agrees with it elsewhere.
    #[test]
    fn feasible_margin_fails_exactly_where_margin_does() {
        let model = fig8();
        let lateral = Lateral::new(
            &model.robot,
            LateralSpec::default(),
            LinkOverrides::default(),
        )
        .unwrap();
        let stage = SpatialStage::new(&model, &lateral).unwrap();
        let (xs, xe) = Grid::paper(&model, 0.01).axes().unwrap();
        let sway = Sway::two_knot(&model.gait, lateral.default_knots());
        let mut infeasible = 0;
        for &x_sd in &xs {
            for &x_ed in &xe {
                let hip = HipTrajectory::two_knot(&model.gait, HipKnots { x_sd, x_ed });
                let named = stage.margin(&hip, &sway);
                infeasible += usize::from(named.is_err());
                assert_eq!(stage.feasible_margin(&hip, &sway), named.ok());
            }
        }
        assert!(infeasible > 0 && infeasible < xs.len() * xe.len());
    }

    fn zmp_of(stage: &SpatialStage, inst: &SpatialInstant, j: [Jet; 2]) -> [f64; 2] {
        stage.legs_and_sums(inst, j[0], j[1]).unwrap().0.zmp()
    }
}
