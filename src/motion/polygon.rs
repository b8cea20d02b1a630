//! The support polygon of docs/model.md §11: the convex hull of the sole
//! corners in contact, and the signed distance of the ZMP to its boundary.
//!
//! The hull can be degenerate: one heel or toe edge alone is a segment, and
//! the signed distance of a segment or a point is minus the distance to it
//! (nothing is strictly inside a figure without area).

use crate::model::jet::{Lanes, LANES};
use serde::Serialize;

/// A convex polygon: vertices counter-clockwise, starting from the smallest
/// `(x, y)` (lexicographic), no collinear vertices. One vertex is a point,
/// two a segment, none the empty region.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Polygon {
    pub vertices: Vec<[f64; 2]>,
}

#[inline]
fn turn(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// Squared distance from `p` to the segment `ab`.
#[inline]
fn to_segment2(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let s = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (ex, ey) = (p[0] - a[0] - s * dx, p[1] - a[1] - s * dy);
    ex * ex + ey * ey
}

impl Polygon {
    /// The convex hull of `points` (Andrew's monotone chain; collinear and
    /// repeated points dropped).
    pub fn hull(points: &[[f64; 2]]) -> Polygon {
        let mut p = points.to_vec();
        p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
        p.dedup();
        if p.len() <= 2 {
            return Polygon { vertices: p };
        }
        let mut chain: Vec<[f64; 2]> = Vec::with_capacity(2 * p.len());
        // Lower hull left to right, then upper hull right to left: the
        // result runs counter-clockwise from the smallest point.
        for pass in [&p[..], &p.iter().rev().copied().collect::<Vec<_>>()[..]] {
            let base = chain.len();
            for &q in pass {
                while chain.len() >= base + 2
                    && turn(chain[chain.len() - 2], chain[chain.len() - 1], q) <= 0.0
                {
                    chain.pop();
                }
                chain.push(q);
            }
            chain.pop();
        }
        Polygon { vertices: chain }
    }

    /// Signed distance of `p` to the boundary: the distance to the nearest
    /// edge inside, minus the distance to the polygon outside.
    pub fn signed_distance(&self, p: [f64; 2]) -> f64 {
        let v = &self.vertices;
        match v.len() {
            0 => f64::NEG_INFINITY,
            1 => -to_segment2(p, v[0], v[0]).sqrt(),
            2 => -to_segment2(p, v[0], v[1]).sqrt(),
            n => {
                let mut inside = true;
                let mut edge = f64::INFINITY;
                for i in 0..n {
                    let (a, b) = (v[i], v[(i + 1) % n]);
                    if turn(a, b, p) < 0.0 {
                        inside = false;
                    }
                    edge = edge.min(to_segment2(p, a, b));
                }
                if inside {
                    edge.sqrt()
                } else {
                    -edge.sqrt()
                }
            }
        }
    }

    /// The half-planes `n·p ≥ c` (unit inward `n`) whose smallest gap
    /// `n·p − c` is the signed distance inside the polygon, and a bound on
    /// it from above outside: for the optimiser's linear margin model. A
    /// segment gives its line from both sides, a point the four axis
    /// directions (so the smallest gap is minus the larger coordinate
    /// distance).
    pub fn half_planes(&self) -> Vec<([f64; 2], f64)> {
        let v = &self.vertices;
        let plane = |a: [f64; 2], b: [f64; 2]| {
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len = dx.hypot(dy);
            let n = [-dy / len, dx / len];
            (n, n[0] * a[0] + n[1] * a[1])
        };
        match v.len() {
            0 => Vec::new(),
            1 => {
                let [x, y] = v[0];
                vec![
                    ([1.0, 0.0], x),
                    ([-1.0, 0.0], -x),
                    ([0.0, 1.0], y),
                    ([0.0, -1.0], -y),
                ]
            }
            n => (0..n)
                .filter(|&i| n > 2 || i == 0)
                .flat_map(|i| {
                    let (a, b) = (v[i], v[(i + 1) % n]);
                    let first = plane(a, b);
                    let back = (n == 2).then(|| plane(b, a));
                    std::iter::once(first).chain(back)
                })
                .collect(),
        }
    }

    /// `[x_min, x_max]` and `[y_min, y_max]` of the vertices.
    pub fn extent(&self) -> [[f64; 2]; 2] {
        let mut e = [[f64::INFINITY, f64::NEG_INFINITY]; 2];
        for q in &self.vertices {
            for k in 0..2 {
                e[k][0] = e[k][0].min(q[k]);
                e[k][1] = e[k][1].max(q[k]);
            }
        }
        e
    }
}

/// One edge of [`LANES`] polygons side by side: its start `a`, its
/// direction `b − a` and `|b − a|²`, as [`to_segment2`] and [`turn`] form
/// them.
#[derive(Debug, Clone, Copy)]
struct EdgeLanes {
    a: [Lanes; 2],
    d: [Lanes; 2],
    len2: Lanes,
}

/// The polygons of [`LANES`] instants as their edges side by side, so that
/// one pass gives the four signed distances with the very operations of
/// [`Polygon::signed_distance`], lane by lane (the same bits). A lane with
/// fewer edges repeats its last one, which changes no minimum and no sign.
#[derive(Debug, Clone)]
pub struct PolygonLanes {
    edges: Vec<EdgeLanes>,
    /// Lanes whose polygon has an area (three vertices or more): only there
    /// is a point ever inside.
    area: [bool; LANES],
    /// Lanes without a polygon (distance −∞).
    empty: [bool; LANES],
}

impl PolygonLanes {
    pub fn of(polygons: [&Polygon; LANES]) -> PolygonLanes {
        // The edges `signed_distance` measures: a point is its own edge, a
        // segment one edge, a polygon its closed boundary.
        let edges = |v: &[[f64; 2]]| -> Vec<([f64; 2], [f64; 2])> {
            match v.len() {
                0 => vec![([0.0; 2], [0.0; 2])],
                1 => vec![(v[0], v[0])],
                2 => vec![(v[0], v[1])],
                n => (0..n).map(|i| (v[i], v[(i + 1) % n])).collect(),
            }
        };
        let lists = polygons.map(|p| edges(&p.vertices));
        let count = lists.iter().map(Vec::len).max().unwrap_or(1);
        let zero = Lanes([0.0; LANES]);
        let mut out = vec![
            EdgeLanes {
                a: [zero; 2],
                d: [zero; 2],
                len2: zero,
            };
            count
        ];
        for (k, list) in lists.iter().enumerate() {
            for (i, e) in out.iter_mut().enumerate() {
                let (a, b) = list[i.min(list.len() - 1)];
                let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                (e.a[0].0[k], e.a[1].0[k]) = (a[0], a[1]);
                (e.d[0].0[k], e.d[1].0[k]) = (dx, dy);
                e.len2.0[k] = dx * dx + dy * dy;
            }
        }
        PolygonLanes {
            edges: out,
            area: polygons.map(|p| p.vertices.len() >= 3),
            empty: polygons.map(|p| p.vertices.is_empty()),
        }
    }

    /// [`Polygon::signed_distance`] of `p`'s lanes to their polygons.
    #[inline(always)]
    pub fn signed_distance(&self, p: [Lanes; 2]) -> Lanes {
        let mut outside = [false; LANES];
        let mut nearest = [f64::INFINITY; LANES];
        for e in &self.edges {
            let (px, py) = (p[0] - e.a[0], p[1] - e.a[1]);
            let turn = e.d[0] * py - e.d[1] * px;
            let along = (px * e.d[0] + py * e.d[1]) / e.len2;
            let s = Lanes(std::array::from_fn(|k| {
                if e.len2.0[k] > 0.0 {
                    along.0[k].clamp(0.0, 1.0)
                } else {
                    0.0
                }
            }));
            let (ex, ey) = (px - s * e.d[0], py - s * e.d[1]);
            let d2 = ex * ex + ey * ey;
            for k in 0..LANES {
                outside[k] |= turn.0[k] < 0.0;
                nearest[k] = nearest[k].min(d2.0[k]);
            }
        }
        Lanes(std::array::from_fn(|k| {
            let r = nearest[k].sqrt();
            if self.empty[k] {
                f64::NEG_INFINITY
            } else if self.area[k] && !outside[k] {
                r
            } else {
                -r
            }
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The smallest half-plane gap is the signed distance inside, and at
    /// least it outside; a segment and a point bound it by their lines.
    #[test]
    fn half_planes_give_the_signed_distance_inside() {
        let gap = |poly: &Polygon, p: [f64; 2]| {
            poly.half_planes()
                .iter()
                .map(|(n, c)| n[0] * p[0] + n[1] * p[1] - c)
                .fold(f64::INFINITY, f64::min)
        };
        let square = Polygon::hull(&[[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]);
        for p in [[0.5, 0.5], [1.9, 0.2], [1.0, 0.99]] {
            assert!((gap(&square, p) - square.signed_distance(p)).abs() < 1e-15);
        }
        for p in [[3.0, 0.5], [-1.0, -1.0], [1.0, 1.5]] {
            assert!(gap(&square, p) >= square.signed_distance(p) - 1e-15);
            assert!(gap(&square, p) < 0.0);
        }
        let segment = Polygon::hull(&[[0.0, 0.0], [1.0, 0.0]]);
        assert_eq!(segment.half_planes().len(), 2);
        assert!((gap(&segment, [0.5, 0.25]) + 0.25).abs() < 1e-15);
        assert!(gap(&segment, [0.5, 0.0]).abs() < 1e-15);
        let point = Polygon::hull(&[[1.0, 2.0]]);
        assert!((gap(&point, [1.5, 1.0]) + 1.0).abs() < 1e-15);
        assert!(Polygon::default().half_planes().is_empty());
    }

    #[test]
    fn hull_is_ccw_from_the_smallest_point_without_collinear_vertices() {
        let pts = [
            [1.0, 1.0],
            [0.0, 0.0],
            [1.0, 0.0],
            [0.5, 0.0],
            [0.0, 1.0],
            [0.5, 0.5],
            [0.0, 0.5],
            [1.0, 1.0],
        ];
        let h = Polygon::hull(&pts);
        assert_eq!(
            h.vertices,
            vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
        );
        let line = Polygon::hull(&[[0.0, 0.0], [2.0, 0.0], [1.0, 0.0]]);
        assert_eq!(line.vertices, vec![[0.0, 0.0], [2.0, 0.0]]);
        let dot = Polygon::hull(&[[0.3, 0.2], [0.3, 0.2]]);
        assert_eq!(dot.vertices, vec![[0.3, 0.2]]);
    }

    #[test]
    fn lanes_give_the_scalar_distances_bit_for_bit() {
        // Hulls of 3 to 12 pseudo-random points, a segment, a point and the
        // empty region, against pseudo-random points inside and outside.
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut polygons = vec![
            Polygon::default(),
            Polygon::hull(&[[0.1, 0.2]]),
            Polygon::hull(&[[0.1, 0.2], [0.3, -0.1]]),
        ];
        for n in 3..=12 {
            let pts: Vec<[f64; 2]> = (0..n).map(|_| [next(), next()]).collect();
            polygons.push(Polygon::hull(&pts));
        }
        for round in 0..200 {
            let pick: [&Polygon; LANES] =
                std::array::from_fn(|k| &polygons[(round * 7 + k * 5) % polygons.len()]);
            let lanes = PolygonLanes::of(pick);
            let p = [
                Lanes(std::array::from_fn(|_| next())),
                Lanes(std::array::from_fn(|_| next())),
            ];
            let d = lanes.signed_distance(p);
            for (k, polygon) in pick.iter().enumerate() {
                let want = polygon.signed_distance([p[0].0[k], p[1].0[k]]);
                assert_eq!(d.0[k].to_bits(), want.to_bits(), "round {round}, lane {k}");
            }
        }
    }
}
