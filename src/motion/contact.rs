//! Contact geometry of the feet (docs/model.md §7): which heel and toe touch
//! the ground, the x span they support, when a roll switches contact, and
//! how high a swinging foot clears the ground.

use crate::model::terrain::Ground;
use crate::model::Foot;
use crate::motion::foot::{FootPhase, FootState, FootTrajectory, KNOT_TOLERANCE};
use crate::motion::zmp::Region;

/// Bracketing grid for contact switches and swing minima (s) (docs/model.md §7).
const ROOT_GRID: f64 = 1e-4;
/// Magnitude below which a bracketing value counts as zero (no sign).
const SIGN_FLOOR: f64 = 1e-12;
/// Width to which those roots are refined (s).
const ROOT_TOLERANCE: f64 = 1e-9;

/// A heel or a toe.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Point {
    Heel,
    Toe,
}

impl Point {
    /// Signed distance along the sole from below the ankle.
    pub(crate) fn along(self, f: &crate::model::Foot) -> f64 {
        match self {
            Point::Heel => -f.heel_length,
            Point::Toe => f.toe_length,
        }
    }
}

/// Contact switches of one stride in stride time (docs/model.md §7): where the
/// heel crosses `ε` during toe-off and where the toe crosses it during heel
/// strike, bracketed on the fixed grid of each roll.
pub fn stride_switches(traj: &FootTrajectory, f: &Foot, eps: f64) -> (Vec<f64>, Vec<f64>) {
    let [th, td, tc, end] = traj.bounds();
    let roll = |point: Point, phase: FootPhase, a: f64, b: f64| {
        let along = point.along(f);
        let height = |t: f64| traj.sole_height(&traj.spline_state(t, phase), along) - eps;
        let (lip, _) = traj.height_bounds(along, a, b, phase);
        sign_changes(&height, a, b, false, lip)
    };
    (
        roll(Point::Heel, FootPhase::ToeOff, th, td),
        roll(Point::Toe, FootPhase::HeelStrike, tc, end),
    )
}

/// Smallest heel or toe height of a stride's swing foot at an interior local
/// minimum on `(T_d, T_c)` (docs/model.md §7); `None` when there is none.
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

/// The x span of one foot's contact points (docs/model.md §7), `Region::EMPTY`
/// for a swinging foot; `leaving` is a point crossing `ε` at this instant,
/// which does not count.
pub fn contact_region(f: &Foot, eps: f64, s: &FootState, leaving: Option<Point>) -> Region {
    let (heel, toe) = s.heel_and_toe(f);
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

/// The heel and toe of one foot that count as contact points under
/// docs/model.md §7's rules on level ground; `leaving` is a point crossing
/// `ε` at this instant, which does not count. The lateral plane widens each
/// into its two sole corners (docs/model.md §11).
pub fn contact_points(f: &Foot, eps: f64, s: &FootState, leaving: Option<Point>) -> Vec<Point> {
    let counts = |p: Point| leaving != Some(p) && s.sole_point(f, p.along(f)).z.v <= eps;
    match s.phase {
        FootPhase::RestBefore | FootPhase::RestAfter => vec![Point::Heel, Point::Toe],
        FootPhase::ToeOff => {
            let mut v = vec![Point::Toe];
            if counts(Point::Heel) {
                v.push(Point::Heel);
            }
            v
        }
        FootPhase::HeelStrike => {
            let mut v = vec![Point::Heel];
            if counts(Point::Toe) {
                v.push(Point::Toe);
            }
            v
        }
        FootPhase::Swing => Vec::new(),
    }
}

/// [`contact_points`] on a terrain (docs/model.md §10): a point counts when
/// its height along the ground normal above the foot's own `foothold` is at
/// most `ε`.
pub fn contact_points_on(
    f: &Foot,
    eps: f64,
    s: &FootState,
    leaving: Option<Point>,
    ground: &Ground,
    foothold: (f64, f64),
) -> Vec<Point> {
    if ground.is_level() {
        return contact_points(f, eps, s, leaving);
    }
    let counts = |p: Point| {
        let q = s.sole_point(f, p.along(f));
        leaving != Some(p) && ground.height((q.x.v, q.z.v), foothold) <= eps
    };
    let (pivot, other) = match s.phase {
        FootPhase::RestBefore | FootPhase::RestAfter => return vec![Point::Heel, Point::Toe],
        FootPhase::ToeOff => (Point::Toe, Point::Heel),
        FootPhase::HeelStrike => (Point::Heel, Point::Toe),
        FootPhase::Swing => return Vec::new(),
    };
    let mut v = vec![pivot];
    if counts(other) {
        v.push(other);
    }
    v
}

/// [`contact_region`] on a terrain (docs/model.md §10): heights along the
/// ground normal from the foot's own foothold, positions along the ground.
pub fn contact_region_on(
    f: &Foot,
    eps: f64,
    s: &FootState,
    leaving: Option<Point>,
    ground: &Ground,
    foothold: (f64, f64),
) -> Region {
    if ground.is_level() {
        return contact_region(f, eps, s, leaving);
    }
    let mut region = Region::EMPTY;
    for p in contact_points_on(f, eps, s, leaving, ground, foothold) {
        let q = s.sole_point(f, p.along(f));
        region.include(ground.along((q.x.v, q.z.v)));
    }
    region
}

/// Grid of the terrain clearance (s) (docs/model.md §10).
const CLEARANCE_GRID: f64 = 1e-4;
/// Below this a clearance is a collision (m) (docs/model.md §10).
pub const COLLISION_TOLERANCE: f64 = 1e-9;

/// The smallest vertical gap between the swinging sole and the terrain
/// (docs/model.md §10): the heel's and toe's heights above the ground under
/// them and the sole line's above every stair corner between them.
pub fn sole_gap(traj: &FootTrajectory, f: &Foot, s: &FootState) -> f64 {
    let ground = traj.ground();
    let (heel, toe) = s.heel_and_toe(f);
    let (hx, hz, tx, tz) = (heel.x.v, heel.z.v, toe.x.v, toe.z.v);
    let mut gap = (hz - ground.surface(hx)).min(tz - ground.surface(tx));
    for (cx, cz) in ground.corners(hx, tx) {
        let line = if tx > hx {
            hz + (tz - hz) * (cx - hx) / (tx - hx)
        } else {
            hz.min(tz)
        };
        gap = gap.min(line - cz);
    }
    gap
}

/// `terrain_clearance` (docs/model.md §10): the smallest [`sole_gap`] at
/// the strict-then-weak local minima over the swing's fixed grid
/// `T_d + i·10⁻⁴ s`, grid values; `None` when there is none.
///
/// Off stairs the gap is the smaller of the heel's and the toe's height
/// above the ground line, and a grid minimum of the smaller is a grid
/// minimum of the one attaining it. Each of the two is therefore walked with
/// its slope and a bound on its curvature: a stretch where it provably
/// rises or falls by more than rounding between grid points holds no
/// minimum of its own, and only the grid points left over are checked
/// against the gap itself. The result is exactly the dense grid's
/// ([`terrain_clearance_dense`], which stairs use: their gap jumps at a
/// nosing).
pub fn terrain_clearance(traj: &FootTrajectory, f: &Foot) -> Option<f64> {
    let ground = *traj.ground();
    if ground.is_stairs() {
        return terrain_clearance_dense(traj, f);
    }
    let [_, td, tc, _] = traj.bounds();
    let gap = |i: usize| clearance_gap(traj, f, td + i as f64 * CLEARANCE_GRID);
    // Interior grid points are 1..=last; `last + 1` is only a neighbour.
    let end = tc - KNOT_TOLERANCE;
    let inside = |i: usize| td + i as f64 * CLEARANCE_GRID < end;
    let mut last = ((end - td) / CLEARANCE_GRID).max(0.0) as usize;
    while last > 0 && !inside(last) {
        last -= 1;
    }
    while inside(last + 1) {
        last += 1;
    }
    if last == 0 {
        return None;
    }
    let mut open = vec![false; last + 1];
    for along in [-f.heel_length, f.toe_length] {
        let [(_, x2), (_, z2)] = traj.swing_point_bounds(along, td, tc);
        // |p̈| of p = z − grade·x, with room for rounding in the bounds.
        let curvature = (z2 + ground.grade.abs() * x2) * (1.0 + 1e-9) + f64::MIN_POSITIVE;
        let piece = |i: usize| {
            let s = traj.spline_state(td + i as f64 * CLEARANCE_GRID, FootPhase::Swing);
            let p = s.sole_point(f, along);
            p.z.d - p.x.d * ground.grade
        };
        let mut i = 0usize;
        while i <= last {
            let slope = piece(i);
            // Between grid points of the run the piece moves by at least
            // MONOTONE_SLOPE·grid, far above the rounding of a gap.
            let room = (slope.abs() - MONOTONE_SLOPE) / curvature;
            let steps = if room > 0.0 {
                ((room / CLEARANCE_GRID) * (1.0 - 1e-9)).floor() as usize
            } else {
                0
            };
            let j = (i + steps).min(last);
            if j == i {
                open[i] = true;
                i += 1;
                continue;
            }
            // Rising: every point after the run's first has a lower
            // predecessor, so none is a minimum; falling: every point before
            // the run's last has a lower successor.
            if slope > 0.0 {
                open[i] = true;
            } else {
                open[j] = true;
            }
            i = j;
            if i == last {
                break;
            }
        }
    }
    let mut best: Option<f64> = None;
    for i in (1..=last).filter(|&i| open[i]) {
        let here = gap(i);
        if here < gap(i - 1) && here <= gap(i + 1) {
            best = Some(best.map_or(here, |b: f64| b.min(here)));
        }
    }
    best
}

/// Slope (m/s) above which a piece of the gap is taken as monotone between
/// grid points: it then moves by 10⁻¹⁰ m per 10⁻⁴ s, while a gap is
/// computed to within 10⁻¹⁵ m.
const MONOTONE_SLOPE: f64 = 1e-6;

/// [`sole_gap`] at swing time `t` (heel strike past `T_c`).
fn clearance_gap(traj: &FootTrajectory, f: &Foot, t: f64) -> f64 {
    let tc = traj.bounds()[2];
    let phase = if t <= tc {
        FootPhase::Swing
    } else {
        FootPhase::HeelStrike
    };
    sole_gap(traj, f, &traj.spline_state(t, phase))
}

/// [`terrain_clearance`] by evaluating every grid point.
pub fn terrain_clearance_dense(traj: &FootTrajectory, f: &Foot) -> Option<f64> {
    let [_, td, tc, _] = traj.bounds();
    let gap = |t: f64| clearance_gap(traj, f, t);
    let end = tc - KNOT_TOLERANCE;
    let mut best: Option<f64> = None;
    let (mut before, mut here) = (gap(td), gap(td + CLEARANCE_GRID));
    let mut i = 1usize;
    loop {
        let t = td + i as f64 * CLEARANCE_GRID;
        if t >= end {
            break;
        }
        let after = gap(td + (i + 1) as f64 * CLEARANCE_GRID);
        if here < before && here <= after {
            best = Some(best.map_or(here, |b: f64| b.min(here)));
        }
        (before, here) = (here, after);
        i += 1;
    }
    best
}

/// Roots of `f` on `[a, b]` where it strictly changes sign between
/// consecutive points of the fixed [`ROOT_GRID`] (docs/model.md §7), refined by
/// bisection to [`ROOT_TOLERANCE`]. With `rising_only`, only − to + changes
/// count (local minima of a height when `f` is its slope).
///
/// `lipschitz` bounds `|f'|` on `[a, b]`: from a grid point with value `f_i`
/// no grid point closer than `|f_i|/lipschitz` can have the other sign, so
/// those are skipped. The roots found are exactly the dense grid's.
pub(crate) fn sign_changes(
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

    #[test]
    fn terrain_clearance_is_the_dense_grids() {
        use crate::model::terrain::Terrain;
        use crate::model::{FootModel, Preset, Robot, StrideEnds};
        let robot = Robot::default();
        let mut found = 0;
        for preset in [Preset::PaperFig7, Preset::PaperFig8] {
            for model in [FootModel::Spline, FootModel::Rolling] {
                for ends in [StrideEnds::Clamped, StrideEnds::Rest] {
                    for (apex_x, lift) in [(0.2, 0.1), (0.45, 0.0), (0.25, -0.01), (0.5, 0.003)] {
                        for angle in [0.0, 0.1, -0.15] {
                            let mut g = preset.gait();
                            g.foot_model = model;
                            g.stride_ends = ends;
                            g.apex_x = apex_x;
                            g.apex_lift = lift;
                            let ground = Terrain::Slope { angle }.ground(g.step_length);
                            let traj = FootTrajectory::on(&robot, &g, &ground);
                            let fast = terrain_clearance(&traj, &robot.foot);
                            let dense = terrain_clearance_dense(&traj, &robot.foot);
                            assert_eq!(
                                fast.map(f64::to_bits),
                                dense.map(f64::to_bits),
                                "{preset:?} {model:?} {ends:?} {apex_x} {lift} {angle}"
                            );
                            found += usize::from(dense.is_some());
                        }
                    }
                }
            }
        }
        // Both outcomes occur: some swings have an interior minimum.
        assert!(found > 5, "{found}");
    }
}
