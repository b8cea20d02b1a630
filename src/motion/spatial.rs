//! The spatial leg and the 3-D ZMP of docs/model.md §11.
//!
//! Points and link axes are 3-vectors of jets, so every position, frame,
//! angular velocity and angular acceleration carries its exact time
//! derivatives: with the frame's unit axes `e_i`, `ω = ½ Σ e_i × ė_i` and
//! `ω̇ = ½ Σ e_i × ë_i` (because `ė_i = ω × e_i`), the same `[ω]× = ṘRᵀ`
//! without finite differences. In the planar case (no lateral motion) the
//! chain is docs/model.md §6's.

use crate::model::error::{Error, Leg};
use crate::model::jet::{Jet, Lanewise, Real};
use crate::model::lateral::Inertia3;
use crate::model::terrain::Ground;
use crate::model::Robot;
use std::ops::{Add, Neg, Sub};

/// A point or direction in space whose coordinates are jets. The jets'
/// entries are plain values, or [`Real`]s that also carry derivatives with
/// respect to the hip (the 3-D optimiser's gradients).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Vec3<S = f64> {
    pub x: Jet<S>,
    pub y: Jet<S>,
    pub z: Jet<S>,
}

type V<S = f64> = [S; 3];

#[inline(always)]
fn cross<S: Real>(a: V<S>, b: V<S>) -> V<S> {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline(always)]
fn dot<S: Real>(a: V<S>, b: V<S>) -> S {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl<S: Real> Vec3<S> {
    pub const fn new(x: Jet<S>, y: Jet<S>, z: Jet<S>) -> Vec3<S> {
        Vec3 { x, y, z }
    }

    /// A fixed point.
    pub fn constant(p: [f64; 3]) -> Vec3<S> {
        Vec3::new(
            Jet::constant(p[0]),
            Jet::constant(p[1]),
            Jet::constant(p[2]),
        )
    }

    #[inline(always)]
    pub fn scale(self, k: f64) -> Vec3<S> {
        Vec3::new(self.x * k, self.y * k, self.z * k)
    }

    /// Times a scalar jet.
    #[inline(always)]
    pub fn times(self, k: Jet<S>) -> Vec3<S> {
        Vec3::new(self.x * k, self.y * k, self.z * k)
    }

    #[inline(always)]
    pub fn dot(self, o: Vec3<S>) -> Jet<S> {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    #[inline(always)]
    pub fn cross(self, o: Vec3<S>) -> Vec3<S> {
        Vec3::new(
            self.y * o.z - self.z * o.y,
            self.z * o.x - self.x * o.z,
            self.x * o.y - self.y * o.x,
        )
    }

    /// The values, the velocities and the accelerations as plain vectors.
    #[inline(always)]
    pub fn value(&self) -> V<S> {
        [self.x.v, self.y.v, self.z.v]
    }
    #[inline(always)]
    pub fn rate(&self) -> V<S> {
        [self.x.d, self.y.d, self.z.d]
    }
    #[inline(always)]
    pub fn acceleration(&self) -> V<S> {
        [self.x.dd, self.y.dd, self.z.dd]
    }
}

impl<S: Lanewise> Vec3<S> {
    /// `−self` in the lanes of `m`.
    #[inline(always)]
    pub fn neg_where(self, m: S::Mask) -> Vec3<S> {
        let n = |j: Jet<S>| Jet::new(j.v.neg_where(m), j.d.neg_where(m), j.dd.neg_where(m));
        Vec3::new(n(self.x), n(self.y), n(self.z))
    }
}

impl Vec3<f64> {
    /// The same vector with entries that carry (zero) hip derivatives.
    #[inline(always)]
    pub fn lift<S: Real>(self) -> Vec3<S> {
        Vec3::new(self.x.lift(), self.y.lift(), self.z.lift())
    }
}

impl<S: Real> Add for Vec3<S> {
    type Output = Vec3<S>;
    #[inline(always)]
    fn add(self, o: Vec3<S>) -> Vec3<S> {
        Vec3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}

impl<S: Real> Sub for Vec3<S> {
    type Output = Vec3<S>;
    #[inline(always)]
    fn sub(self, o: Vec3<S>) -> Vec3<S> {
        Vec3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

impl<S: Real> Neg for Vec3<S> {
    type Output = Vec3<S>;
    #[inline(always)]
    fn neg(self) -> Vec3<S> {
        Vec3::new(-self.x, -self.y, -self.z)
    }
}

/// A link's orientation: its unit axes in world coordinates (the columns of
/// `R`), as jets.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Frame<S = f64> {
    pub x: Vec3<S>,
    pub y: Vec3<S>,
    pub z: Vec3<S>,
}

impl Frame<f64> {
    /// A frame rotated by `−φ` about the world's `y` (a planar link at CCW
    /// angle `φ` in docs/model.md §1's sense maps `x` to `(cos φ, 0, sin φ)`).
    pub fn pitched(phi: Jet) -> Frame {
        let (s, c) = phi.sin_cos();
        let zero = Jet::constant(0.0);
        Frame {
            x: Vec3::new(c, zero, s),
            y: Vec3::new(zero, Jet::constant(1.0), zero),
            z: Vec3::new(-s, zero, c),
        }
    }

    /// `R_z(ψ) R_y(−φ)`: [`Self::pitched`] by `φ`, then turned by `ψ` about
    /// the vertical (a footstep walk's feet and trunk, docs/model.md §12).
    pub fn yawed(yaw: Jet, phi: Jet) -> Frame {
        let (sy, cy) = yaw.sin_cos();
        let (sp, cp) = phi.sin_cos();
        Frame {
            x: Vec3::new(cy * cp, sy * cp, sp),
            y: Vec3::new(-sy, cy, Jet::constant(0.0)),
            z: Vec3::new(-(cy * sp), -(sy * sp), cp),
        }
    }

    /// `R` as rows of plain values.
    pub fn matrix(&self) -> [V; 3] {
        let (x, y, z) = (self.x.value(), self.y.value(), self.z.value());
        [[x[0], y[0], z[0]], [x[1], y[1], z[1]], [x[2], y[2], z[2]]]
    }

    /// `Aᵀ B` as jets: the orientation of `other` seen from `self`.
    pub fn relative(&self, other: &Frame) -> [[Jet; 3]; 3] {
        let a = [self.x, self.y, self.z];
        let b = [other.x, other.y, other.z];
        [0, 1, 2].map(|i| [0, 1, 2].map(|j| a[i].dot(b[j])))
    }
}

impl<S: Real> Frame<S> {
    /// Angular velocity `ω` in world axes (rad/s).
    #[inline(always)]
    pub fn omega(&self) -> V<S> {
        self.half_sum(|e| cross(e.value(), e.rate()))
    }

    /// Angular acceleration `ω̇` in world axes (rad/s²).
    #[inline(always)]
    pub fn omega_dot(&self) -> V<S> {
        self.half_sum(|e| cross(e.value(), e.acceleration()))
    }

    #[inline(always)]
    fn half_sum(&self, f: impl Fn(&Vec3<S>) -> V<S>) -> V<S> {
        let (a, b, c) = (f(&self.x), f(&self.y), f(&self.z));
        // Written out: `array::map` is not inlined into the AVX build.
        [
            (a[0] + b[0] + c[0]) * 0.5,
            (a[1] + b[1] + c[1]) * 0.5,
            (a[2] + b[2] + c[2]) * 0.5,
        ]
    }

    /// `R v`: link to world axes.
    #[inline(always)]
    fn in_world_axes(&self, v: V<S>) -> V<S> {
        let (x, y, z) = (self.x.value(), self.y.value(), self.z.value());
        [
            x[0] * v[0] + y[0] * v[1] + z[0] * v[2],
            x[1] * v[0] + y[1] * v[1] + z[1] * v[2],
            x[2] * v[0] + y[2] * v[1] + z[2] * v[2],
        ]
    }

    /// `L̇ = I^w ω̇ + ω × I^w ω` about the centre of mass, in world axes, for
    /// the link inertia `diag(I_roll, I_pitch, I_yaw)` (computed in link
    /// axes, where the inertia is diagonal, and rotated back).
    ///
    /// `ω` and `ω̇` are taken in link axes straight from the axes' rates:
    /// `ė_i = ω × e_i` gives `ω·e_x = ė_y·e_z`, `ω·e_y = ė_z·e_x`,
    /// `ω·e_z = −ė_y·e_x`, and differentiating (`ω·ė_i = 0`, and
    /// `ė_i·ė_j = −ω_i ω_j` for `i ≠ j`) `ω̇·e_x = ë_y·e_z − ω_y ω_z`,
    /// `ω̇·e_y = ë_z·e_x − ω_z ω_x`, `ω̇·e_z = ω_x ω_y − ë_y·e_x`: the same
    /// vectors as [`Self::omega`] and [`Self::omega_dot`] seen in link
    /// axes, with `e_x` needed as a value only.
    #[inline(always)]
    pub fn momentum_rate(&self, inertia: &Inertia3) -> V<S> {
        let i = inertia.diagonal();
        let (x, y, z) = (self.x.value(), &self.y, &self.z);
        let w = [
            dot(y.rate(), z.value()),
            dot(z.rate(), x),
            -dot(y.rate(), x),
        ];
        let wd = [
            dot(y.acceleration(), z.value()) - w[1] * w[2],
            dot(z.acceleration(), x) - w[2] * w[0],
            w[0] * w[1] - dot(y.acceleration(), x),
        ];
        let iw = [w[0] * i[0], w[1] * i[1], w[2] * i[2]];
        let gyro = cross(w, iw);
        self.in_world_axes([
            wd[0] * i[0] + gyro[0],
            wd[1] * i[1] + gyro[1],
            wd[2] * i[2] + gyro[2],
        ])
    }
}

/// One spatial leg solved (docs/model.md §11).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SpatialLeg<S = f64> {
    pub hip: Vec3<S>,
    pub knee: Vec3<S>,
    pub ankle: Vec3<S>,
    /// Knee axis `k`: perpendicular to the foot's forward axis and to the
    /// hip–ankle line, `k_y > 0`.
    pub axis: Vec3<S>,
    pub thigh: Frame<S>,
    pub shin: Frame<S>,
    pub thigh_com: Vec3<S>,
    pub shin_com: Vec3<S>,
}

/// Solves the 6-DoF leg from the hip joint, the ankle and the foot's pitch
/// `θ_a` (the foot is level across). Fails with [`Error::Unreachable`]
/// unless `|l_th − l_sh| < ℓ < l_th + l_sh` strictly, or when the hip–ankle
/// line lies along the foot (no knee axis).
pub fn spatial_leg<S: Lanewise>(
    robot: &Robot,
    hip: Vec3<S>,
    ankle: Vec3<S>,
    foot_angle: Jet,
    leg: Leg,
    time: f64,
) -> Result<SpatialLeg<S>, Error> {
    spatial_leg_along(robot, hip, ankle, forward(foot_angle).lift(), leg, time)
}

/// The foot's forward axis `(cos θ_a, 0, sin θ_a)`.
pub fn forward(foot_angle: Jet) -> Vec3 {
    let (s, c) = foot_angle.sin_cos();
    Vec3::new(c, Jet::constant(0.0), s)
}

/// [`spatial_leg`] with the foot's forward axis given. On
/// [`Lanes`](crate::model::jet::Lanes) of instants it fails when any lane
/// does (the error then names the first lane's distance), so that a caller
/// falls back to one instant at a time.
#[inline(always)]
pub fn spatial_leg_along<S: Lanewise>(
    robot: &Robot,
    hip: Vec3<S>,
    ankle: Vec3<S>,
    forward: Vec3<S>,
    leg: Leg,
    time: f64,
) -> Result<SpatialLeg<S>, Error> {
    solve_leg(robot, hip, ankle, forward, None, leg, time)
}

/// [`spatial_leg_along`] for a foot facing anywhere (docs/model.md §12):
/// the knee axis points to the foot's `left` `(−sin ψ, cos ψ)` instead of
/// `+y`.
#[inline(always)]
pub fn spatial_leg_facing<S: Lanewise>(
    robot: &Robot,
    hip: Vec3<S>,
    ankle: Vec3<S>,
    forward: Vec3<S>,
    left: [f64; 2],
    leg: Leg,
    time: f64,
) -> Result<SpatialLeg<S>, Error> {
    solve_leg(robot, hip, ankle, forward, Some(left), leg, time)
}

#[inline(always)]
fn solve_leg<S: Lanewise>(
    robot: &Robot,
    hip: Vec3<S>,
    ankle: Vec3<S>,
    forward: Vec3<S>,
    left: Option<[f64; 2]>,
    leg: Leg,
    time: f64,
) -> Result<SpatialLeg<S>, Error> {
    let (lt, ls) = (robot.thigh.length, robot.shin.length);
    let v = hip - ankle;
    let l2 = v.dot(v);
    let (min, max) = robot.reach();
    let unreachable = || Error::Unreachable {
        leg,
        time,
        distance: l2.v.first().sqrt(),
        min,
        max,
        lower_hip: None,
    };
    if !l2.v.all(|l2| l2 > min * min && l2 < max * max) {
        return Err(unreachable());
    }
    let inv_l = l2.inv_sqrt();
    let d = v.times(inv_l);
    let normal = d.cross(forward);
    let toward_left = match left {
        None => normal.y.v,
        Some([a, b]) => normal.x.v * a + normal.y.v * b,
    };
    let normal = normal.neg_where(toward_left.negative());
    let n2 = normal.dot(normal);
    if !n2.v.all(|n2| n2 > 1e-24) {
        return Err(unreachable());
    }
    let axis = normal.times(n2.inv_sqrt());
    let p = axis.cross(d);
    // Law of cosines at the ankle, between the hip–ankle line and the shin.
    let cos_b = (l2 + Jet::constant(ls * ls - lt * lt)) * inv_l * (0.5 / ls);
    let sin_b = (Jet::constant(1.0) - cos_b * cos_b).sqrt();
    let shin_z = d.times(cos_b) + p.times(sin_b);
    let knee = ankle + shin_z.scale(ls);
    let thigh_z = (hip - knee).scale(1.0 / lt);
    let frame = |z: Vec3<S>| Frame {
        x: axis.cross(z),
        y: axis,
        z,
    };
    Ok(SpatialLeg {
        hip,
        knee,
        ankle,
        axis,
        thigh: frame(thigh_z),
        shin: frame(shin_z),
        thigh_com: hip + (knee - hip).scale(robot.thigh.com_ratio),
        shin_com: knee + (ankle - knee).scale(robot.shin.com_ratio),
    })
}

/// The six joint angles of one leg (docs/model.md §11), with derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialJoints {
    pub hip_yaw: Jet,
    pub hip_roll: Jet,
    pub hip: Jet,
    pub knee: Jet,
    pub ankle: Jet,
    pub ankle_roll: Jet,
}

/// Decomposes `R_trunkᵀ R_thigh = R_z(yaw) R_x(roll) R_y(−hip)`,
/// `R_thighᵀ R_shin = R_y(knee)` and `R_shinᵀ R_foot = R_y(−ankle)
/// R_x(ankle_roll)`; `hip_roll` lies in [−π/2, π/2], the others are wrapped
/// to (−π, π].
pub fn spatial_joints(trunk: &Frame, leg: &SpatialLeg, foot: &Frame) -> SpatialJoints {
    let wrap = |j: Jet| Jet::new(crate::motion::kinematics::wrap_angle(j.v), j.d, j.dd);
    let h = trunk.relative(&leg.thigh);
    // Third row (−cos r sin c, sin r, cos r cos c), second column
    // (−sin y cos r, cos y cos r, sin r), with c = −hip.
    let across = (h[2][0] * h[2][0] + h[2][2] * h[2][2]).sqrt();
    let roll = Jet::atan2(h[2][1], across);
    let yaw = Jet::atan2(-h[0][1], h[1][1]);
    let pitch = Jet::atan2(-h[2][0], h[2][2]);
    let k = leg.thigh.relative(&leg.shin);
    let knee = Jet::atan2(k[0][2], k[0][0]);
    // R_y(c) R_x(b): first row (cos c, sin c sin b, sin c cos b), second row
    // (0, cos b, −sin b), third row (−sin c, cos c sin b, cos c cos b).
    let a = leg.shin.relative(foot);
    let ankle_roll = Jet::atan2(-a[1][2], a[1][1]);
    let ankle_pitch = Jet::atan2(-a[2][0], a[0][0]);
    SpatialJoints {
        hip_yaw: wrap(yaw),
        hip_roll: roll,
        hip: wrap(-pitch),
        knee: wrap(knee),
        ankle: wrap(-ankle_pitch),
        ankle_roll: wrap(ankle_roll),
    }
}

/// Running sums of docs/model.md §11's ZMP: numerators of `x_zmp` and
/// `y_zmp`, the vertical force `Σ m(z̈ + g)` and the horizontal force.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sums3<S = f64> {
    pub num_x: S,
    pub num_y: S,
    pub den: S,
    pub fx: S,
    pub fy: S,
}

impl<S: Real> Sums3<S> {
    /// Adds one body of mass `m` with centre of mass `com` and rate of
    /// angular momentum `l_dot` about it (world axes).
    #[inline(always)]
    pub fn add(&mut self, m: f64, com: &Vec3<S>, l_dot: V<S>, g: f64) {
        let w = (com.z.dd + S::cst(g)) * m;
        self.num_x = self.num_x + (w * com.x.v - com.x.dd * com.z.v * m - l_dot[1]);
        self.num_y = self.num_y + (w * com.y.v - com.y.dd * com.z.v * m + l_dot[0]);
        self.den = self.den + w;
        self.fx = self.fx + com.x.dd * m;
        self.fy = self.fy + com.y.dd * m;
    }

    /// [`Self::add`] on `ground` (docs/model.md §11, *On slopes and
    /// stairs*): on a slope the body is written in slope coordinates
    /// `(s, y, ν)` with gravity `(−g sin α, 0, −g cos α)`, so the sums give
    /// the ZMP on the slope's plane and `fx` is the force along it;
    /// elsewhere exactly [`Self::add`].
    #[inline(always)]
    pub fn add_on(&mut self, ground: &Ground, m: f64, com: &Vec3<S>, l_dot: V<S>, g: f64) {
        if !ground.is_tilted() {
            return self.add(m, com, l_dot, g);
        }
        let (sin, cos) = (ground.sin, ground.cos);
        let s = com.x.scale(cos) + com.z.scale(sin);
        let n = com.z.scale(cos) - com.x.scale(sin);
        let l_s = l_dot[0] * S::cst(cos) + l_dot[2] * S::cst(sin);
        let w = (n.dd + S::cst(g * cos)) * m;
        let f_s = (s.dd + S::cst(g * sin)) * m;
        self.num_x = self.num_x + (w * s.v - f_s * n.v - l_dot[1]);
        self.num_y = self.num_y + (w * com.y.v - com.y.dd * n.v * m + l_s);
        self.den = self.den + w;
        self.fx = self.fx + f_s;
        self.fy = self.fy + com.y.dd * m;
    }

    #[inline(always)]
    pub fn merged(mut self, o: &Sums3<S>) -> Sums3<S> {
        self.num_x = self.num_x + o.num_x;
        self.num_y = self.num_y + o.num_y;
        self.den = self.den + o.den;
        self.fx = self.fx + o.fx;
        self.fy = self.fy + o.fy;
        self
    }

    /// `(x_zmp, y_zmp)`; meaningful only when `den > 0`.
    #[inline(always)]
    pub fn zmp(&self) -> [S; 2] {
        [self.num_x / self.den, self.num_y / self.den]
    }

    /// The ZMP on the plane `z = h` (docs/model.md §12, *Raised patches*):
    /// [`Self::zmp`] moved by `h·(F_x, F_y)/F_z`.
    #[inline(always)]
    pub fn zmp_on(&self, h: f64) -> [S; 2] {
        if h == 0.0 {
            return self.zmp();
        }
        [
            (self.num_x + self.fx * h) / self.den,
            (self.num_y + self.fy * h) / self.den,
        ]
    }

    /// `√(F_x² + F_y²)/F_z`: the friction the ground force needs.
    #[inline(always)]
    pub fn friction(&self) -> S {
        (self.fx * self.fx + self.fy * self.fy).sqrt() / self.den
    }
}

impl Sums3<f64> {
    /// The same sums with entries that carry (zero) hip derivatives.
    #[inline(always)]
    pub fn lift<S: Real>(&self) -> Sums3<S> {
        Sums3 {
            num_x: S::cst(self.num_x),
            num_y: S::cst(self.num_y),
            den: S::cst(self.den),
            fx: S::cst(self.fx),
            fy: S::cst(self.fy),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path(t: f64) -> (Vec3, Vec3, Jet) {
        let tj = Jet::new(t, 1.0, 0.0);
        let hip = Vec3::new(
            tj * 0.5 + (tj * 3.0).sin() * 0.02,
            (tj * 2.0).sin() * 0.04 + Jet::constant(0.1),
            Jet::constant(0.75) + (tj * 4.0).cos() * 0.01,
        );
        let ankle = Vec3::new(
            (tj * 2.0).cos() * 0.2 + tj * 0.5,
            Jet::constant(0.1),
            (tj * 5.0).sin() * 0.05 + Jet::constant(0.15),
        );
        (hip, ankle, (tj * 1.7).sin() * 0.3)
    }

    #[test]
    fn frame_rates_match_central_differences() {
        let r = Robot::default();
        let leg = |t: f64| {
            let (h, a, q) = path(t);
            spatial_leg(&r, h, a, q, Leg::Left, t).unwrap()
        };
        let h = 1e-5;
        for &t in &[0.1, 0.37, 0.8] {
            let (lo, mid, hi) = (leg(t - h), leg(t), leg(t + h));
            // ω from the differences of R: [ω]× ≈ (R(t+h) − R(t−h))/2h · Rᵀ.
            let (a, m, b) = (lo.shin.matrix(), mid.shin.matrix(), hi.shin.matrix());
            let rd = |i: usize, j: usize| (b[i][j] - a[i][j]) / (2.0 * h);
            let w = |i: usize, j: usize| (0..3).map(|k| rd(i, k) * m[j][k]).sum::<f64>();
            let fd = [w(2, 1), w(0, 2), w(1, 0)];
            let om = mid.shin.omega();
            for k in 0..3 {
                assert!((om[k] - fd[k]).abs() < 1e-6, "{k}: {} vs {}", om[k], fd[k]);
            }
            let (wl, wh) = (lo.thigh.omega(), hi.thigh.omega());
            let wd = mid.thigh.omega_dot();
            for k in 0..3 {
                let fd = (wh[k] - wl[k]) / (2.0 * h);
                assert!((wd[k] - fd).abs() < 1e-5 * (1.0 + fd.abs()), "{k}");
            }
        }
    }

    #[test]
    fn momentum_rate_equals_the_world_axes_formula() {
        // L̇ = R(I Rᵀω̇ + Rᵀω × I Rᵀω) from ω and ω̇ in world axes.
        let r = Robot::default();
        let inertia = Inertia3 {
            roll: 0.31,
            pitch: 0.17,
            yaw: 0.05,
        };
        let i = inertia.diagonal();
        for &t in &[0.1, 0.37, 0.8] {
            let (h, a, q) = path(t);
            let l = spatial_leg(&r, h, a, q, Leg::Left, t).unwrap();
            for f in [l.thigh, l.shin] {
                let m = f.matrix();
                let link = |v: V| [0, 1, 2].map(|a| (0..3).map(|b| m[b][a] * v[b]).sum::<f64>());
                let (w, wd) = (link(f.omega()), link(f.omega_dot()));
                let iw = [w[0] * i[0], w[1] * i[1], w[2] * i[2]];
                let g = cross(w, iw);
                let body = [0, 1, 2].map(|k| wd[k] * i[k] + g[k]);
                let world = [0, 1, 2].map(|a| (0..3).map(|b| m[a][b] * body[b]).sum::<f64>());
                let got = f.momentum_rate(&inertia);
                for k in 0..3 {
                    assert!(
                        (got[k] - world[k]).abs() < 1e-12,
                        "{t} {k}: {got:?} vs {world:?}"
                    );
                }
            }
        }
    }
}
