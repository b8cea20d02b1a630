//! Spatial inverse dynamics (docs/model.md §11, "Joint torques in 3-D"): the
//! torques of all twelve joints of the 6-DoF legs, by Newton–Euler from each
//! foot up to its hip over the spatial chain.
//!
//! Every link is a 3-D rigid body: mass, centre of mass with its exact
//! acceleration, and `L̇ = I^w ω̇ + ω × I^w ω` from the link's frame
//! ([`Frame::momentum_rate`], inertia `diag(I_roll, I_pitch, I_yaw)` in the
//! link's axes). The whole robot's ground reaction follows from the motion
//! alone: force `F = Σ m_i (a_i − g)` at the ZMP, where its horizontal moment
//! vanishes, plus a free moment `τ_z` about the vertical. It is split between
//! the feet by the sagittal rule of [`crate::motion::dynamics`] (the same
//! shares and `x` points), extended to `y`: each share acts on its own foot's
//! centre line `y = ±W/2`, both lines shifted by the one offset that keeps the
//! shares' moment the whole reaction's at the ZMP (so a foot that takes
//! everything takes it at the ZMP), and `τ_z` is shared in the same
//! proportions.
//!
//! Joint torques are the moments the parent link exerts on the child along
//! each joint's axis, signed like the joint angles of docs/model.md §11 so
//! that the power delivered is `τ·q̇`: hip yaw about the trunk's `z`, hip roll
//! about the trunk's `x` turned by the yaw, hip pitch about `−k`, knee about
//! `k`, ankle pitch about `−k`, ankle roll about the foot's forward axis.
//! With each ankle under its hip and no sway the pitch torques are the
//! sagittal model's.

use crate::model::error::{Error, Leg, Result};
use crate::model::jet::Jet;
use crate::model::lateral::Lateral;
use crate::model::terrain::Ground;
use crate::model::Model;
use crate::motion::contact::contact_region_on;
use crate::motion::dynamics::{split_reaction, Actuators};
use crate::motion::foot::FootState;
use crate::motion::spatial::spatial_leg_facing;
use crate::motion::spatial::{
    spatial_joints, spatial_leg, Frame, SpatialJoints, SpatialLeg, Sums3, Vec3,
};
use crate::motion::zmp::Region;
use std::f64::consts::FRAC_PI_2;

type V = [f64; 3];

/// The vertical, the free moment's axis on level ground.
const UP: V = [0.0, 0.0, 1.0];

#[inline]
fn cross(a: V, b: V) -> V {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline]
fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline]
fn add(a: V, b: V) -> V {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline]
fn scale(a: V, k: f64) -> V {
    [a[0] * k, a[1] * k, a[2] * k]
}

/// One rigid link at an instant: mass, centre of mass and `L̇` about it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Link3 {
    pub mass: f64,
    pub com: Vec3,
    /// `L̇` about the centre of mass, world axes (N·m).
    pub momentum_rate: V,
}

impl Link3 {
    /// `m (a − g)`: the force the link needs (N).
    fn inertial_force(&self, g: f64) -> V {
        let a = self.com.acceleration();
        [self.mass * a[0], self.mass * a[1], self.mass * (a[2] + g)]
    }
}

/// The whole robot at one instant in 3-D (docs/model.md §11): the trunk and
/// both spatial legs as jets, built from the hip `(x_h, y_h)` and the feet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialBody {
    pub time: f64,
    /// The hip point `(x_h, y_h, z_h)`, midway between the hip joints.
    pub hip: Vec3,
    pub trunk_com: Vec3,
    /// The trunk's frame: pitched by `θ_h − π/2`, no roll, no yaw.
    pub trunk: Frame,
    /// Left, right.
    pub legs: [SpatialLeg; 2],
    /// Left, right (their sagittal states; the left foot is on `y = +W/2`).
    pub feet: [FootState; 2],
    /// `±W/2`.
    pub foot_y: [f64; 2],
    /// Where the feet stand on the terrain (level ground: the default).
    pub footing: Footing,
    /// A footstep walk's turning trunk and feet (docs/model.md §12).
    pub turn: Option<BodyTurn>,
}

/// Where a 3-D body's feet stand on the model's terrain (docs/model.md §11,
/// *On slopes and stairs*): each foot's foothold `(x, z)`, its sole point
/// `P_j`, and the height of the plane the ZMP is taken on (on stairs the
/// rear foothold's tread, else 0).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Footing {
    pub holds: [(f64, f64); 2],
    pub reference: f64,
}

impl Footing {
    /// The footing of feet on `holds` in a step whose rear foothold is at
    /// height `z_ref`: the ZMP's plane is that tread's on stairs, `z = 0`
    /// (or the slope's plane through the origin) elsewhere.
    pub fn on(ground: &Ground, holds: [(f64, f64); 2], z_ref: f64) -> Footing {
        Footing {
            holds,
            reference: if ground.is_stairs() { z_ref } else { 0.0 },
        }
    }
}

/// A foot of a footstep walk at one instant: its stride-local sagittal
/// state (phase, pitch, heights) and where it is in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlacedFoot {
    /// The stride's sagittal state, heights from `patch`.
    pub state: FootState,
    pub ankle: Vec3,
    pub frame: Frame,
    /// The height of the patch the foot stands on or rolls about (m).
    pub patch: f64,
}

/// A trunk turned by `yaw` (docs/model.md §12): its frame
/// `R_z(ψ_t) R_y(θ_h − π/2)`, its centre of mass from the hip and the two
/// hip joints from the hip, `±(w_h/2)(−sin ψ_t, cos ψ_t, 0)`, as jets.
pub fn turned_trunk(model: &Model, lateral: &Lateral, yaw: Jet) -> (Frame, Vec3, [Vec3; 2]) {
    let r = &model.robot;
    let g = &model.gait;
    let frame = Frame::yawed(yaw, Jet::constant(g.trunk_angle - FRAC_PI_2));
    let (sy, cy) = yaw.sin_cos();
    let (sa, ca) = g.trunk_angle.sin_cos();
    let reach = r.trunk.com_ratio * r.trunk.length;
    let com = Vec3::new(
        cy * (reach * ca),
        sy * (reach * ca),
        Jet::constant(reach * sa),
    );
    let w = 0.5 * lateral.hip_width;
    let zero = Jet::constant(0.0);
    let hips = [w, -w].map(|w| Vec3::new(-(sy * w), cy * w, zero));
    (frame, com, hips)
}

impl PlacedFoot {
    /// The foot's centre of mass: docs/model.md §2's along the yawed sole.
    pub fn com(&self, f: &crate::model::Foot) -> Vec3 {
        let below = f.com_below * f.ankle_height;
        let along = -f.heel_length + f.com_along * (f.heel_length + f.toe_length);
        self.ankle + self.frame.x.scale(along) - self.frame.z.scale(below)
    }

    /// The sole corners on the ground `(x, y)` that count as touching
    /// (docs/model.md §7's rules on the stride's heights, which the yaw does
    /// not change); `leaving` does not count.
    pub fn touching_corners(
        &self,
        f: &crate::model::Foot,
        eps: f64,
        width: f64,
        leaving: Option<crate::motion::contact::Point>,
    ) -> Vec<[f64; 2]> {
        let half = 0.5 * width;
        let y = self.frame.y.value();
        crate::motion::contact::contact_points(f, eps, &self.state, leaving)
            .into_iter()
            .flat_map(|q| {
                let c = (self.ankle + self.frame.x.scale(q.along(f))
                    - self.frame.z.scale(f.ankle_height))
                .value();
                [-half, half].map(|w| [c[0] + w * y[0], c[1] + w * y[1]])
            })
            .collect()
    }
}

/// What turns in a footstep walk's body (docs/model.md §12): the trunk's
/// yaw and `L̇`, each foot's frame, centre of mass and `L̇`, and the
/// contact split's axes (the trunk's heading).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyTurn {
    pub yaw: Jet,
    pub trunk_l_dot: V,
    pub feet: [PlacedFoot; 2],
    pub foot_coms: [Vec3; 2],
    pub foot_l_dots: [V; 2],
    /// Each foot's touching corners' span along the heading.
    pub regions: [Region; 2],
    /// Each foot's centre line across the heading.
    pub across: [f64; 2],
    /// The height of the plane the ZMP is taken on (docs/model.md §12,
    /// *Raised patches*) and each foot's patch above it (m).
    pub reference: f64,
    pub rise: [f64; 2],
}

impl BodyTurn {
    /// `(cos ψ_t, sin ψ_t)`.
    fn heading(&self) -> [f64; 2] {
        let (s, c) = self.yaw.v.sin_cos();
        [c, s]
    }
}

impl SpatialBody {
    /// Solves both legs; fails with `unreachable` like the margin does.
    pub fn new(
        model: &Model,
        lateral: &Lateral,
        x_h: Jet,
        y_h: Jet,
        (feet, footing): ([FootState; 2], Footing),
        time: f64,
    ) -> Result<SpatialBody> {
        let r = &model.robot;
        let g = &model.gait;
        // docs/model.md §10: the hip keeps its height above the footholds'
        // line, so on a terrain it rises with x_h.
        let z_h = model.ground.hip_z(g.hip_height, x_h);
        let foot_y = [0.5 * lateral.step_width, -0.5 * lateral.step_width];
        let hip_y = [0.5 * lateral.hip_width, -0.5 * lateral.hip_width];
        let leg = |k: usize, side: Leg| {
            let hip = Vec3::new(x_h, y_h + Jet::constant(hip_y[k]), z_h);
            let f = &feet[k];
            let ankle = Vec3::new(f.ankle.x, Jet::constant(foot_y[k]), f.ankle.z);
            spatial_leg(r, hip, ankle, f.angle, side, time)
        };
        let legs = [leg(0, Leg::Left)?, leg(1, Leg::Right)?];
        let (s, c) = g.trunk_angle.sin_cos();
        let reach = r.trunk.com_ratio * r.trunk.length;
        Ok(SpatialBody {
            time,
            hip: Vec3::new(x_h, y_h, z_h),
            trunk_com: Vec3::new(
                x_h + Jet::constant(reach * c),
                y_h,
                model.ground.hip_z(g.hip_height + reach * s, x_h),
            ),
            trunk: Frame::pitched(Jet::constant(g.trunk_angle - FRAC_PI_2)),
            legs,
            feet,
            foot_y,
            footing,
            turn: None,
        })
    }

    /// A footstep walk's body (docs/model.md §12): the hip `(x_h, y_h, z_h)`,
    /// the trunk turned by `yaw`, the placed feet, the ZMP taken on the
    /// plane `z = reference`; fails as [`Self::new`].
    pub fn placed(
        model: &Model,
        lateral: &Lateral,
        [x_h, y_h, z_h]: [Jet; 3],
        feet: &[PlacedFoot; 2],
        (yaw, reference): (Jet, f64),
        time: f64,
    ) -> Result<SpatialBody> {
        let r = &model.robot;
        let f = &r.foot;
        let (trunk, trunk_offset, hip_offsets) = turned_trunk(model, lateral, yaw);
        let hip = Vec3::new(x_h, y_h, z_h);
        let legs = [(0, Leg::Left), (1, Leg::Right)].map(|(k, side)| {
            let y = feet[k].frame.y.value();
            let (ankle, forward) = (feet[k].ankle, feet[k].frame.x);
            spatial_leg_facing(
                r,
                hip + hip_offsets[k],
                ankle,
                forward,
                [y[0], y[1]],
                side,
                time,
            )
        });
        let [l, rr] = legs;
        let legs = [l?, rr?];
        let eps = model.sampling.contact_tolerance;
        let (s, c) = yaw.v.sin_cos();
        let turn = BodyTurn {
            yaw,
            trunk_l_dot: trunk.momentum_rate(&lateral.inertias.trunk),
            feet: *feet,
            foot_coms: feet.map(|p| p.com(f)),
            foot_l_dots: feet.map(|p| p.frame.momentum_rate(&lateral.inertias.foot)),
            regions: feet.map(|p| {
                let mut region = Region::EMPTY;
                for q in p.touching_corners(f, eps, lateral.foot_width, None) {
                    region.include(c * q[0] + s * q[1]);
                }
                region
            }),
            across: feet.map(|p| {
                let a = p.ankle.value();
                -s * a[0] + c * a[1]
            }),
            reference,
            rise: feet.map(|p| p.patch - reference),
        };
        Ok(SpatialBody {
            time,
            hip,
            trunk_com: hip + trunk_offset,
            trunk,
            legs,
            feet: feet.map(|p| p.state),
            foot_y: [0.0; 2],
            footing: Footing::default(),
            turn: Some(turn),
        })
    }

    /// Foot `k`'s frame: pitched by `θ_a`, level across.
    pub fn foot_frame(&self, k: usize) -> Frame {
        match &self.turn {
            Some(t) => t.feet[k].frame,
            None => Frame::pitched(self.feet[k].angle),
        }
    }

    /// The six joint angles of each leg with their rates (left, right).
    pub fn joints(&self) -> [SpatialJoints; 2] {
        [0, 1].map(|k| spatial_joints(&self.trunk, &self.legs[k], &self.foot_frame(k)))
    }

    /// Every link: trunk, then thigh, shin, foot of the left leg, then of
    /// the right.
    pub fn links(&self, model: &Model, lateral: &Lateral) -> [Link3; 7] {
        let r = &model.robot;
        let i = &lateral.inertias;
        let trunk = Link3 {
            mass: r.trunk.mass,
            com: self.trunk_com,
            // The trunk rotates only when a footstep walk turns it.
            momentum_rate: self.turn.as_ref().map_or([0.0; 3], |t| t.trunk_l_dot),
        };
        let leg = |k: usize| {
            let l = &self.legs[k];
            let f = &self.feet[k];
            let c = f.com(&r.foot);
            [
                Link3 {
                    mass: r.thigh.mass,
                    com: l.thigh_com,
                    momentum_rate: l.thigh.momentum_rate(&i.thigh),
                },
                Link3 {
                    mass: r.shin.mass,
                    com: l.shin_com,
                    momentum_rate: l.shin.momentum_rate(&i.shin),
                },
                // The foot pitches about its own principal y axis:
                // `L̇ = −I_pitch θ̈ ŷ` exactly; a footstep walk's also yaws.
                match &self.turn {
                    Some(t) => Link3 {
                        mass: r.foot.mass,
                        com: t.foot_coms[k],
                        momentum_rate: t.foot_l_dots[k],
                    },
                    None => Link3 {
                        mass: r.foot.mass,
                        com: Vec3::new(c.x, Jet::constant(self.foot_y[k]), c.z),
                        momentum_rate: [0.0, -i.foot.pitch * f.angle.dd, 0.0],
                    },
                },
            ]
        };
        let [a, b, c] = leg(0);
        let [d, e, f] = leg(1);
        [trunk, a, b, c, d, e, f]
    }

    /// docs/model.md §11's ZMP sums over all seven links (on a slope in
    /// slope coordinates).
    pub fn sums(&self, model: &Model, lateral: &Lateral) -> Sums3 {
        let mut s = Sums3::default();
        for l in self.links(model, lateral) {
            s.add_on(
                &model.ground,
                l.mass,
                &l.com,
                l.momentum_rate,
                model.robot.gravity,
            );
        }
        s
    }

    /// The height of the plane the ZMP is taken on.
    pub fn reference(&self) -> f64 {
        self.turn
            .as_ref()
            .map_or(self.footing.reference, |t| t.reference)
    }

    /// `(x_zmp, y_zmp)`, or `airborne` when the vertical reaction is not
    /// positive.
    pub fn zmp(&self, model: &Model, lateral: &Lateral) -> Result<[f64; 2]> {
        let s = self.sums(model, lateral);
        if s.den > 0.0 {
            Ok(s.zmp_on(self.reference()))
        } else {
            Err(Error::Airborne {
                time: self.time,
                vertical_force: s.den,
            })
        }
    }

    /// The whole ground reaction the motion needs: force `Σ m_i (a_i − g)`
    /// and its moment about the world origin `Σ c_i × m_i (a_i − g) + L̇_i`.
    pub fn ground_wrench(&self, model: &Model, lateral: &Lateral) -> (V, V) {
        let g = model.robot.gravity;
        let (mut f, mut m) = ([0.0; 3], [0.0; 3]);
        for l in self.links(model, lateral) {
            let fi = l.inertial_force(g);
            f = add(f, fi);
            m = add(m, add(cross(l.com.value(), fi), l.momentum_rate));
        }
        (f, m)
    }
}

/// The ground's action on one foot: a force at a point on the ground and a
/// free moment about the ground's normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact3 {
    /// N
    pub force: V,
    /// m
    pub at: V,
    /// N·m about `axis`.
    pub yaw_moment: f64,
    /// The ground's normal: `+z`, on a slope `(−sin α, 0, cos α)`.
    pub axis: V,
}

/// The feet's shares of the whole reaction at `zmp` (module docs): the
/// sagittal split of [`split_reaction`] for the shares and their `x`, each
/// share on its foot's centre line shifted by the common offset in `y`, the
/// free moment shared in proportion.
pub fn contacts(
    model: &Model,
    lateral: &Lateral,
    body: &SpatialBody,
    zmp: [f64; 2],
) -> [Contact3; 2] {
    let (f, m) = body.ground_wrench(model, lateral);
    if let Some(turn) = &body.turn {
        return projected_contacts(
            turn.heading(),
            (turn.regions, turn.across),
            (turn.reference, turn.rise),
            (f, m),
            zmp,
        );
    }
    let foot = &model.robot.foot;
    let eps = model.sampling.contact_tolerance;
    let ground = &model.ground;
    let holds = body.footing.holds;
    let regions =
        [0, 1].map(|k| contact_region_on(foot, eps, &body.feet[k], None, ground, holds[k]));
    if ground.is_stairs() {
        // docs/model.md §11 on stairs: §12's projected split, no yaw.
        let reference = body.footing.reference;
        return projected_contacts(
            [1.0, 0.0],
            (regions, body.foot_y),
            (reference, holds.map(|h| h.1 - reference)),
            (f, m),
            zmp,
        );
    }
    if !ground.is_tilted() {
        return level_contacts(regions, body.foot_y, (f, m), zmp);
    }
    // On a slope the level split in slope coordinates `(s, y, ν)`, each
    // share's force, point and free moment (about the normal) turned back.
    let (sin, cos) = (ground.sin, ground.cos);
    let to = |v: V| [v[0] * cos + v[2] * sin, v[1], v[2] * cos - v[0] * sin];
    let back = |v: V| [v[0] * cos - v[2] * sin, v[1], v[0] * sin + v[2] * cos];
    level_contacts(regions, body.foot_y, (to(f), to(m)), zmp).map(|c| Contact3 {
        force: back(c.force),
        at: back(c.at),
        yaw_moment: c.yaw_moment,
        axis: back(c.axis),
    })
}

/// The level split of the reaction `(f, m)` (its moment about the origin)
/// at `zmp` on the plane `z = 0`: the sagittal shares over the feet's
/// `regions` along `x`, each on its centre line `y = foot_y` shifted by the
/// common offset, the free moment about `z` in proportion.
fn level_contacts(
    regions: [Region; 2],
    foot_y: [f64; 2],
    (f, m): (V, V),
    zmp: [f64; 2],
) -> [Contact3; 2] {
    let planar = split_reaction((f[0], f[2]), zmp[0], regions);
    let share = planar.map(|c| if f[2] != 0.0 { c.force.1 / f[2] } else { 0.0 });
    // The free moment: the reaction's moment about the ZMP has no
    // horizontal part, its vertical part is `τ_z`.
    let p = [zmp[0], zmp[1], 0.0];
    let tau_z = sub(m, cross(p, f))[2];
    let offset = zmp[1] - (share[0] * foot_y[0] + share[1] * foot_y[1]);
    [0, 1].map(|k| {
        if share[k] == 0.0 {
            return Contact3 {
                force: [0.0; 3],
                at: p,
                yaw_moment: 0.0,
                axis: UP,
            };
        }
        let c = planar[k];
        Contact3 {
            force: [c.force.0, f[1] * share[k], c.force.1],
            at: [c.x, foot_y[k] + offset, 0.0],
            yaw_moment: tau_z * share[k],
            axis: UP,
        }
    })
}

/// [`contacts`] of a footstep walk's body or on stairs: the same rule in
/// the `heading` frame, along it as the sagittal split over the feet's
/// spans `regions`, across it on each foot's centre line `across` shifted by
/// the common offset, on the plane `z = reference` with each foot's corners
/// projected along F from `rise` above it (docs/model.md §12).
fn projected_contacts(
    [c, s]: [f64; 2],
    (regions, across_at): ([Region; 2], [f64; 2]),
    (reference, rise): (f64, [f64; 2]),
    (f, m): (V, V),
    zmp: [f64; 2],
) -> [Contact3; 2] {
    let along = |v: [f64; 2]| c * v[0] + s * v[1];
    let across = |v: [f64; 2]| -s * v[0] + c * v[1];
    // On raised patches the split is made on the reference plane, each
    // foot's corners projected along F (docs/model.md §12).
    let r = [f[0] / f[2], f[1] / f[2]];
    let (r_along, r_across) = (along(r), across(r));
    let regions = [0, 1].map(|k| {
        let mut region = regions[k];
        if rise[k] != 0.0 && region.min <= region.max {
            region.min -= r_along * rise[k];
            region.max -= r_along * rise[k];
        }
        region
    });
    let shift = |v: f64, k: usize| {
        if rise[k] != 0.0 {
            v * rise[k]
        } else {
            0.0
        }
    };
    let centre = [0, 1].map(|k| across_at[k] - shift(r_across, k));
    let planar = split_reaction((along([f[0], f[1]]), f[2]), along(zmp), regions);
    let share = planar.map(|p| if f[2] != 0.0 { p.force.1 / f[2] } else { 0.0 });
    let p = [zmp[0], zmp[1], reference];
    let tau_z = sub(m, cross(p, f))[2];
    let f_across = across([f[0], f[1]]);
    let offset = across(zmp) - (share[0] * centre[0] + share[1] * centre[1]);
    [0, 1].map(|k| {
        if share[k] == 0.0 {
            return Contact3 {
                force: [0.0; 3],
                at: p,
                yaw_moment: 0.0,
                axis: UP,
            };
        }
        let (fa, fc) = (planar[k].force.0, f_across * share[k]);
        let (a, b) = (planar[k].x, centre[k] + offset);
        // Back along F onto the foot's own patch: the same moment.
        Contact3 {
            force: [c * fa - s * fc, s * fa + c * fc, planar[k].force.1],
            at: [
                c * a - s * b + shift(r[0], k),
                s * a + c * b + shift(r[1], k),
                reference + rise[k],
            ],
            yaw_moment: tau_z * share[k],
            axis: UP,
        }
    })
}

/// Forces (N) and moments (N·m) the parent link exerts on the child at each
/// joint of one leg, world axes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LegWrenches3 {
    /// Shin on foot at the ankle.
    pub ankle: (V, V),
    /// Thigh on shin at the knee.
    pub knee: (V, V),
    /// Trunk on thigh at the hip joint.
    pub hip: (V, V),
}

/// The six joint torques of one leg (N·m), signed like its joint angles.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SpatialTorques {
    pub hip_yaw: f64,
    pub hip_roll: f64,
    pub hip: f64,
    pub knee: f64,
    pub ankle: f64,
    pub ankle_roll: f64,
}

impl SpatialTorques {
    /// `[hip_yaw, hip_roll, hip, knee, ankle, ankle_roll]`.
    pub fn array(&self) -> [f64; 6] {
        [
            self.hip_yaw,
            self.hip_roll,
            self.hip,
            self.knee,
            self.ankle,
            self.ankle_roll,
        ]
    }
}

/// What acts on a link besides gravity and its parent.
enum Load<'a> {
    /// The ground, on a foot.
    Ground(&'a Contact3),
    /// The child link's reaction: the parent-on-child force and moment
    /// `(f_c, M_c)` at the point `at`, which the child returns negated.
    Child { at: V, force: V, moment: V },
}

/// Newton–Euler for one link: the force and moment the parent must exert
/// at `joint`, given the link's motion and its `load`.
fn link_wrench(link: &Link3, g: f64, joint: V, load: Load<'_>) -> (V, V) {
    let c = link.com.value();
    let mut f = link.inertial_force(g);
    let mut m = link.momentum_rate;
    match load {
        // f_J = m(a − g) − F, M_J = L̇ − (P − c) × F − τ n − (J − c) × f_J
        Load::Ground(ground) => {
            f = sub(f, ground.force);
            m = sub(m, cross(sub(ground.at, c), ground.force));
            m = sub(m, scale(ground.axis, ground.yaw_moment));
        }
        // f_J = m(a − g) + f_c, M_J = L̇ + M_c + (P_c − c) × f_c − (J − c) × f_J
        Load::Child { at, force, moment } => {
            f = add(f, force);
            m = add(add(m, moment), cross(sub(at, c), force));
        }
    }
    let m = sub(m, cross(sub(joint, c), f));
    (f, m)
}

/// Newton–Euler up leg `k`: foot (with its ground contact), shin, thigh.
pub fn leg_wrenches(
    model: &Model,
    lateral: &Lateral,
    body: &SpatialBody,
    k: usize,
    contact: &Contact3,
) -> LegWrenches3 {
    let g = model.robot.gravity;
    let links = body.links(model, lateral);
    let (thigh, shin, foot) = (&links[1 + 3 * k], &links[2 + 3 * k], &links[3 + 3 * k]);
    let leg = &body.legs[k];
    let (ankle, knee, hip) = (leg.ankle.value(), leg.knee.value(), leg.hip.value());
    let a = link_wrench(foot, g, ankle, Load::Ground(contact));
    let child = |at: V, (force, moment): (V, V)| Load::Child { at, force, moment };
    let kw = link_wrench(shin, g, knee, child(ankle, a));
    let h = link_wrench(thigh, g, hip, child(knee, kw));
    LegWrenches3 {
        ankle: a,
        knee: kw,
        hip: h,
    }
}

/// The axes of one leg's six joints in world coordinates, in
/// [`SpatialTorques::array`] order: a positive rate of joint `j` turns the
/// distal link about axis `j`.
pub fn joint_axes(body: &SpatialBody, k: usize, joints: &SpatialJoints) -> [V; 6] {
    let t = &body.trunk;
    let (sy, cy) = joints.hip_yaw.v.sin_cos();
    let roll = add(scale(t.x.value(), cy), scale(t.y.value(), sy));
    let knee = body.legs[k].axis.value();
    let minus_knee = scale(knee, -1.0);
    let forward = body.foot_frame(k).x.value();
    [t.z.value(), roll, minus_knee, knee, minus_knee, forward]
}

impl LegWrenches3 {
    /// The joint torques: each joint's axis on the moment across it.
    pub fn torques(&self, axes: &[V; 6]) -> SpatialTorques {
        let (mh, mk, ma) = (self.hip.1, self.knee.1, self.ankle.1);
        SpatialTorques {
            hip_yaw: dot(axes[0], mh),
            hip_roll: dot(axes[1], mh),
            hip: dot(axes[2], mh),
            knee: dot(axes[3], mk),
            ankle: dot(axes[4], ma),
            ankle_roll: dot(axes[5], ma),
        }
    }
}

/// One instant's 3-D inverse dynamics: the ZMP, the contacts and both legs'
/// joint angles and torques.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialSample {
    pub body: SpatialBody,
    /// `(x_zmp, y_zmp)` (m).
    pub zmp: [f64; 2],
    /// Left, right.
    pub contacts: [Contact3; 2],
    pub joints: [SpatialJoints; 2],
    pub torques: [SpatialTorques; 2],
}

/// The ZMP, contacts and torques of `body`.
pub fn solve(model: &Model, lateral: &Lateral, body: SpatialBody) -> Result<SpatialSample> {
    let zmp = body.zmp(model, lateral)?;
    let contacts = contacts(model, lateral, &body, zmp);
    let joints = body.joints();
    let torques = [0, 1].map(|k| {
        leg_wrenches(model, lateral, &body, k, &contacts[k])
            .torques(&joint_axes(&body, k, &joints[k]))
    });
    Ok(SpatialSample {
        body,
        zmp,
        contacts,
        joints,
        torques,
    })
}

impl Actuators {
    /// Adds one sample of the lateral plane's twelve joints at time `t`
    /// (docs/model.md §11): the torques of [`solve`], the rates of the
    /// joint angles' jets.
    pub fn record_spatial(
        &mut self,
        t: f64,
        joints: &[SpatialJoints; 2],
        torques: &[SpatialTorques; 2],
    ) {
        let [l, r] = torques;
        let [jl, jr] = joints;
        let tau = [l.hip, l.knee, l.ankle, r.hip, r.knee, r.ankle];
        let vel = [
            jl.hip.d, jl.knee.d, jl.ankle.d, jr.hip.d, jr.knee.d, jr.ankle.d,
        ];
        let tau_lateral = [
            l.hip_yaw,
            l.hip_roll,
            l.ankle_roll,
            r.hip_yaw,
            r.hip_roll,
            r.ankle_roll,
        ];
        let vel_lateral = [
            jl.hip_yaw.d,
            jl.hip_roll.d,
            jl.ankle_roll.d,
            jr.hip_yaw.d,
            jr.hip_roll.d,
            jr.ankle_roll.d,
        ];
        self.peak_torque.raise(tau);
        self.peak_velocity.raise(vel);
        self.peak_torque.raise_lateral(tau_lateral);
        self.peak_velocity.raise_lateral(vel_lateral);
        if let Some(s) = self.series.as_mut() {
            s.t.push(t);
            for (js, v, w) in [
                (&mut s.torque, tau, tau_lateral),
                (&mut s.velocity, vel, vel_lateral),
            ] {
                js.left_hip.push(v[0]);
                js.left_knee.push(v[1]);
                js.left_ankle.push(v[2]);
                js.right_hip.push(v[3]);
                js.right_knee.push(v[4]);
                js.right_ankle.push(v[5]);
                js.left_hip_yaw.push(w[0]);
                js.left_hip_roll.push(w[1]);
                js.left_ankle_roll.push(w[2]);
                js.right_hip_yaw.push(w[3]);
                js.right_hip_roll.push(w[4]);
                js.right_ankle_roll.push(w[5]);
            }
        }
    }
}
