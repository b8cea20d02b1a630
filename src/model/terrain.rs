//! Uniform terrains: level ground, slopes and stairs (docs/model.md §10).
//!
//! The paper's eq. 7 carries the ground slopes `q_s`, `q_e` at the contact
//! points; this module makes uniform slopes and stairs exact. The gait is
//! kept relative to the ground: footholds `P_j = (jD_s, jΔz)`, foot angles
//! measured from the ground angle `σ`, contact heights along the ground
//! normal `n(σ)`, the hip at a constant height above the line through the
//! footholds. Level ground is `Δz = 0`, `σ = 0`, and so is a slope of angle
//! 0 or stairs of rise 0: every formula below then reduces to docs/model.md
//! §1–9 exactly (multiplications by 1, additions of 0), so no level number
//! changes by a bit.

use crate::model::jet::{Jet, Jet2, Real};
use serde::Serialize;

/// Steepest slope accepted (rad) (docs/model.md §10).
pub const MAX_SLOPE: f64 = 0.35;
/// Highest stair rise accepted (m) (docs/model.md §10).
pub const MAX_RISE: f64 = 0.3;

/// The ground the robot walks on (docs/api.md "Terrain").
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Terrain {
    /// `z = 0`.
    #[default]
    Level,
    /// `z = x·tan α`, `α > 0` uphill in `+x` (rad).
    Slope { angle: f64 },
    /// Treads `z = jH` with the riser from tread `j` to `j + 1` at
    /// `x = jD_s + d_r` (m); `H > 0` climbs.
    Stairs { rise: f64, riser_offset: f64 },
}

impl Terrain {
    /// The terrain as the model computes with it, for steps of `step_length`.
    pub fn ground(&self, step_length: f64) -> Ground {
        let level = Ground {
            angle: 0.0,
            sin: 0.0,
            cos: 1.0,
            rise: 0.0,
            grade: 0.0,
            step: step_length,
            risers: None,
        };
        match *self {
            Terrain::Level => level,
            Terrain::Slope { angle: 0.0 } => level,
            Terrain::Slope { angle } => {
                let (sin, cos) = angle.sin_cos();
                let grade = angle.tan();
                Ground {
                    angle,
                    sin,
                    cos,
                    rise: step_length * grade,
                    grade,
                    ..level
                }
            }
            Terrain::Stairs { rise: 0.0, .. } => level,
            Terrain::Stairs { rise, riser_offset } => Ground {
                rise,
                grade: rise / step_length,
                risers: Some(riser_offset),
                ..level
            },
        }
    }

    /// Short name of the kind, for messages.
    pub fn kind(&self) -> &'static str {
        match self {
            Terrain::Level => "level",
            Terrain::Slope { .. } => "slope",
            Terrain::Stairs { .. } => "stairs",
        }
    }
}

/// The geometry of a terrain for one step length (docs/model.md §10).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Ground {
    /// `σ`: the ground angle at every foothold (rad) (`α` on a slope).
    pub angle: f64,
    pub sin: f64,
    pub cos: f64,
    /// `Δz`: how much the ground rises per step (m).
    pub rise: f64,
    /// `Δz/D_s`: the slope of the line through the footholds.
    pub grade: f64,
    /// `D_s` (m).
    pub step: f64,
    /// The riser offset `d_r` of stairs with a non-zero rise (m).
    pub risers: Option<f64>,
}

impl Ground {
    /// Level ground (docs/model.md §1).
    pub fn level(step_length: f64) -> Ground {
        Terrain::Level.ground(step_length)
    }

    /// No slope and no steps: docs/model.md §1–9 as they stand.
    #[inline]
    pub fn is_level(&self) -> bool {
        self.rise == 0.0 && self.angle == 0.0
    }

    /// The ground is inclined: the ZMP and region are taken along it.
    #[inline]
    pub fn is_tilted(&self) -> bool {
        self.angle != 0.0
    }

    /// Stairs with risers: the region is projected along the ground force.
    #[inline]
    pub fn is_stairs(&self) -> bool {
        self.risers.is_some()
    }

    /// Sole point `P_j = (jD_s, jΔz)` of foothold `j`.
    #[inline]
    pub fn foothold(&self, j: f64) -> (f64, f64) {
        (j * self.step, j * self.rise)
    }

    /// Height of `p` above the ground line of `foothold`, along `n(σ)`:
    /// `(p − P_j)·n(σ)`.
    #[inline]
    pub fn height(&self, p: (f64, f64), foothold: (f64, f64)) -> f64 {
        (p.1 - foothold.1) * self.cos - (p.0 - foothold.0) * self.sin
    }

    /// [`Self::height`] of a moving point, with its derivatives.
    #[inline]
    pub fn height_jet(&self, p: &Jet2, foothold: (f64, f64)) -> Jet {
        (p.z - Jet::constant(foothold.1)).scale(self.cos)
            - (p.x - Jet::constant(foothold.0)).scale(self.sin)
    }

    /// Distance along the ground, `s = x cos α + z sin α` (`x` on level
    /// ground and on stairs).
    #[inline]
    pub fn along(&self, p: (f64, f64)) -> f64 {
        if self.is_tilted() {
            p.0 * self.cos + p.1 * self.sin
        } else {
            p.0
        }
    }

    /// A point in slope coordinates `(s, ν)`: along the ground and along its
    /// normal (docs/model.md §10). The identity when the ground is not
    /// inclined.
    #[inline(always)]
    pub fn to_slope<S: Real>(&self, p: &Jet2<S>) -> Jet2<S> {
        if self.is_tilted() {
            Jet2::new(
                p.x.scale(self.cos) + p.z.scale(self.sin),
                p.z.scale(self.cos) - p.x.scale(self.sin),
            )
        } else {
            *p
        }
    }

    /// Gravity's magnitudes `(g sin α, g cos α)` against `s` and `ν`.
    #[inline]
    pub fn gravity(&self, g: f64) -> (f64, f64) {
        if self.is_tilted() {
            (g * self.sin, g * self.cos)
        } else {
            (0.0, g)
        }
    }

    /// The hip's height `z_h + (Δz/D_s)·x_h` above `z_k` (docs/model.md §10).
    #[inline(always)]
    pub fn hip_z<S: Real>(&self, hip_height: f64, x_h: Jet<S>) -> Jet<S> {
        if self.grade == 0.0 {
            Jet::constant(hip_height)
        } else {
            Jet::constant(hip_height) + x_h.scale(self.grade)
        }
    }

    /// The ground's height `G(x)` (m), relative to `z_0`.
    pub fn surface(&self, x: f64) -> f64 {
        match self.risers {
            Some(d_r) => self.tread(x, d_r) * self.rise,
            None => x * self.grade,
        }
    }

    /// Index `j` of the tread under `x`: `x ∈ [x_r(j − 1), x_r(j))`.
    fn tread(&self, x: f64, d_r: f64) -> f64 {
        ((x - d_r) / self.step).floor() + 1.0
    }

    /// The terrain's corners `c` with `a ≤ c_x ≤ b`: the top edges of the
    /// risers `(x_r(j), max(jH, (j+1)H))`; none on level ground and slopes.
    pub fn corners(&self, a: f64, b: f64) -> impl Iterator<Item = (f64, f64)> + '_ {
        let (lo, hi) = match self.risers {
            Some(d_r) if a <= b => (
                ((a - d_r) / self.step).ceil(),
                ((b - d_r) / self.step).floor(),
            ),
            _ => (1.0, 0.0),
        };
        let d_r = self.risers.unwrap_or(0.0);
        (lo as i64..=hi as i64).filter_map(move |j| {
            let j = j as f64;
            let x = j * self.step + d_r;
            (a <= x && x <= b).then(|| (x, (j * self.rise).max((j + 1.0) * self.rise)))
        })
    }

    /// `z_apex`: the ground under the apex on a slope, the higher of the
    /// start and stance treads on stairs (docs/model.md §10), for the
    /// stride from `P_0`.
    pub fn apex_base(&self, apex_x: f64) -> f64 {
        match self.risers {
            Some(_) => self.rise.max(0.0),
            None => apex_x * self.grade,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stairs_surface_and_corners() {
        let g = Terrain::Stairs {
            rise: 0.1,
            riser_offset: 0.265,
        }
        .ground(0.5);
        assert_eq!(g.surface(0.0), 0.0);
        assert_eq!(g.surface(0.2649), 0.0);
        assert_eq!(g.surface(0.265), 0.1);
        assert_eq!(g.surface(0.8), 0.2);
        assert_eq!(g.surface(-0.3), -0.1);
        let c: Vec<_> = g.corners(0.2, 0.9).collect();
        assert_eq!(c, vec![(0.265, 0.1), (0.765, 0.2)]);
        let down = Terrain::Stairs {
            rise: -0.1,
            riser_offset: 0.265,
        }
        .ground(0.5);
        assert_eq!(
            down.corners(0.2, 0.3).collect::<Vec<_>>(),
            vec![(0.265, 0.0)]
        );
        assert_eq!(g.corners(0.3, 0.7).count(), 0);
    }

    #[test]
    fn zero_slope_and_rise_are_level() {
        for t in [
            Terrain::Level,
            Terrain::Slope { angle: 0.0 },
            Terrain::Stairs {
                rise: 0.0,
                riser_offset: 0.265,
            },
        ] {
            assert_eq!(t.ground(0.5), Ground::level(0.5));
        }
    }
}
