//! Zero moment point of the 7-link model and the stable region (docs/model.md §7,
//! the paper's eq. 1 with its sign and misprint corrected).

use crate::model::jet::{Jet2, Real, Scalar};

/// Running sums of eq. 1: numerator `Σ m(z̈+g)x − Σ m ẍ z + Σ I φ̈` and
/// denominator `Σ m(z̈+g)` (the vertical ground reaction).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ZmpSums<S = f64> {
    pub num: S,
    pub den: S,
    /// `Σ m (ẍ + g sin α)`: the ground force along the ground (docs/model.md
    /// §10), for the friction it needs.
    pub tan: S,
}

impl ZmpSums<f64> {
    /// Lifts plain sums into sums whose entries carry (zero) gradients.
    #[inline]
    pub fn lift<S: Real>(self) -> ZmpSums<S> {
        ZmpSums {
            num: S::cst(self.num),
            den: S::cst(self.den),
            tan: S::cst(self.tan),
        }
    }
}

impl<S: Real> ZmpSums<S> {
    /// Adds one body: mass `m`, inertia `i` about its centre of mass, centre
    /// of mass `com` (jets) and angular acceleration `phi_dd` (CCW).
    #[inline]
    pub fn add(&mut self, m: f64, i: f64, com: &Jet2<S>, phi_dd: S, g: f64) {
        let w = (com.z.dd + S::cst(g)) * m;
        self.num = self.num + w * com.x.v - com.x.dd * com.z.v * m + phi_dd * i;
        self.den = self.den + w;
        self.tan = self.tan + com.x.dd * m;
    }

    /// [`Self::add`] in slope coordinates (docs/model.md §10): `com` is
    /// `(s, ν)` and `gravity` is `(g sin α, g cos α)`, so that
    /// `num += m(ν̈ + g cos α)s − m(s̈ + g sin α)ν + Iφ̈`. With `α = 0` this is
    /// [`Self::add`] operation for operation.
    #[inline(always)]
    pub fn add_tilted(&mut self, m: f64, i: f64, com: &Jet2<S>, phi_dd: S, gravity: (f64, f64)) {
        let w = (com.z.dd + S::cst(gravity.1)) * m;
        let along = com.x.dd + S::cst(gravity.0);
        self.num = self.num + w * com.x.v - along * com.z.v * m + phi_dd * i;
        self.den = self.den + w;
        self.tan = self.tan + along * m;
    }

    /// `x_zmp` (m); meaningful only when `den > 0`.
    #[inline]
    pub fn x(&self) -> S {
        self.num / self.den
    }
}

impl<S: Scalar> ZmpSums<S> {
    /// `|F_t| / F_n`: the friction coefficient the ground force needs.
    #[inline]
    pub fn friction(&self) -> f64 {
        let t = self.tan.value();
        t.abs() / self.den.value()
    }
}

/// The stable region `[x_min, x_max]` spanned by contact points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Region {
    pub min: f64,
    pub max: f64,
}

impl Region {
    pub const EMPTY: Region = Region {
        min: f64::INFINITY,
        max: f64::NEG_INFINITY,
    };

    #[inline]
    pub fn include(&mut self, x: f64) {
        self.min = self.min.min(x);
        self.max = self.max.max(x);
    }

    /// The smallest interval holding both (the union of contact sets).
    #[inline]
    pub fn merge(&mut self, o: Region) {
        self.min = self.min.min(o.min);
        self.max = self.max.max(o.max);
    }

    /// Signed distance of `x` to the nearer bound: negative outside.
    #[inline]
    pub fn margin(&self, x: f64) -> f64 {
        (x - self.min).min(self.max - x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::jet::Jet;

    #[test]
    fn spinning_body_moves_the_zmp_by_i_phi_dd_over_mg() {
        let (m, i, g, phi_dd) = (2.0, 0.3, 9.81, 4.0);
        let com = Jet2::new(Jet::constant(0.0), Jet::constant(0.5));
        let mut s = ZmpSums::default();
        s.add(m, i, &com, phi_dd, g);
        assert!((s.x() - i * phi_dd / (m * g)).abs() < 1e-15);
    }

    #[test]
    fn horizontal_acceleration_moves_the_zmp_back() {
        // Cart-table: x_zmp = x − z ẍ / g.
        let com = Jet2::new(Jet::new(0.1, 0.0, 2.0), Jet::constant(0.8));
        let mut s = ZmpSums::default();
        s.add(5.0, 0.0, &com, 0.0, 9.81);
        assert!((s.x() - (0.1 - 0.8 * 2.0 / 9.81)).abs() < 1e-15);
    }
}
