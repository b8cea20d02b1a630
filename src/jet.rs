//! Second-order forward-mode jets: a value with its first and second time
//! derivatives, propagated exactly through the chain rule.
//!
//! Every kinematic quantity of MODEL.md §6 is a smooth function of the spline
//! outputs (each already a jet), so carrying `(f, ḟ, f̈)` through the
//! arithmetic gives exact velocities and accelerations without finite
//! differences.

use std::ops::{Add, Mul, Neg, Sub};

/// `f(t)` with `ḟ(t)` and `f̈(t)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Jet {
    pub v: f64,
    pub d: f64,
    pub dd: f64,
}

impl Jet {
    pub const fn new(v: f64, d: f64, dd: f64) -> Self {
        Jet { v, d, dd }
    }

    /// A quantity that does not change with time.
    pub const fn constant(v: f64) -> Self {
        Jet { v, d: 0.0, dd: 0.0 }
    }

    /// Applies a scalar function with value `f0`, slope `f1` and curvature
    /// `f2` at `self.v`: `(f∘x)' = f1·ẋ`, `(f∘x)'' = f2·ẋ² + f1·ẍ`.
    #[inline]
    fn chain(self, f0: f64, f1: f64, f2: f64) -> Jet {
        Jet {
            v: f0,
            d: f1 * self.d,
            dd: f2 * self.d * self.d + f1 * self.dd,
        }
    }

    #[inline]
    pub fn scale(self, k: f64) -> Jet {
        Jet::new(self.v * k, self.d * k, self.dd * k)
    }

    #[inline]
    pub fn sin(self) -> Jet {
        let (s, c) = self.v.sin_cos();
        self.chain(s, c, -s)
    }

    #[inline]
    pub fn cos(self) -> Jet {
        let (s, c) = self.v.sin_cos();
        self.chain(c, -s, -c)
    }

    /// `(sin x, cos x)` sharing one `sin_cos`.
    #[inline]
    pub fn sin_cos(self) -> (Jet, Jet) {
        let (s, c) = self.v.sin_cos();
        (self.chain(s, c, -s), self.chain(c, -s, -c))
    }

    #[inline]
    pub fn sqrt(self) -> Jet {
        let r = self.v.sqrt();
        self.chain(r, 0.5 / r, -0.25 / (r * self.v))
    }

    /// `acos x`, defined for `|x| < 1` (callers check reachability first).
    #[inline]
    pub fn acos(self) -> Jet {
        let w = 1.0 - self.v * self.v;
        let s = w.sqrt();
        self.chain(self.v.acos(), -1.0 / s, -self.v / (w * s))
    }

    #[inline]
    pub fn recip(self) -> Jet {
        let r = 1.0 / self.v;
        self.chain(r, -r * r, 2.0 * r * r * r)
    }

    /// `atan2(y, x)` of two jets (the angle of the vector `(x, y)`).
    #[inline]
    pub fn atan2(y: Jet, x: Jet) -> Jet {
        let r2 = x.v * x.v + y.v * y.v;
        // dθ = (x dy − y dx)/r²
        let num = x.v * y.d - y.v * x.d;
        let d = num / r2;
        // d(num) = x ÿ − y ẍ (the ẋẏ terms cancel); d(r²) = 2(x ẋ + y ẏ)
        let dnum = x.v * y.dd - y.v * x.dd;
        let dr2 = 2.0 * (x.v * x.d + y.v * y.d);
        let dd = (dnum * r2 - num * dr2) / (r2 * r2);
        Jet::new(y.v.atan2(x.v), d, dd)
    }
}

impl Add for Jet {
    type Output = Jet;
    #[inline]
    fn add(self, o: Jet) -> Jet {
        Jet::new(self.v + o.v, self.d + o.d, self.dd + o.dd)
    }
}

impl Sub for Jet {
    type Output = Jet;
    #[inline]
    fn sub(self, o: Jet) -> Jet {
        Jet::new(self.v - o.v, self.d - o.d, self.dd - o.dd)
    }
}

impl Neg for Jet {
    type Output = Jet;
    #[inline]
    fn neg(self) -> Jet {
        Jet::new(-self.v, -self.d, -self.dd)
    }
}

impl Mul for Jet {
    type Output = Jet;
    #[inline]
    fn mul(self, o: Jet) -> Jet {
        Jet::new(
            self.v * o.v,
            self.d * o.v + self.v * o.d,
            self.dd * o.v + 2.0 * self.d * o.d + self.v * o.dd,
        )
    }
}

impl Mul<f64> for Jet {
    type Output = Jet;
    #[inline]
    fn mul(self, k: f64) -> Jet {
        self.scale(k)
    }
}

/// A planar point whose coordinates are jets.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Jet2 {
    pub x: Jet,
    pub z: Jet,
}

impl Jet2 {
    pub const fn new(x: Jet, z: Jet) -> Self {
        Jet2 { x, z }
    }

    /// `self + r·(cos φ, sin φ)`.
    #[inline]
    pub fn along(self, r: f64, cos: Jet, sin: Jet) -> Jet2 {
        Jet2::new(self.x + cos * r, self.z + sin * r)
    }
}

impl Sub for Jet2 {
    type Output = Jet2;
    #[inline]
    fn sub(self, o: Jet2) -> Jet2 {
        Jet2::new(self.x - o.x, self.z - o.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Jets of `t ↦ g(t)` at `t0`, and central differences of the value.
    fn check(f: impl Fn(Jet) -> Jet, t0: f64) {
        let t = Jet::new(t0, 1.0, 0.0);
        let j = f(t);
        let h = 1e-4;
        let v = |s: f64| f(Jet::constant(s)).v;
        let d = (v(t0 + h) - v(t0 - h)) / (2.0 * h);
        let dd = (v(t0 + h) - 2.0 * v(t0) + v(t0 - h)) / (h * h);
        assert!(
            (j.d - d).abs() < 1e-6 * (1.0 + d.abs()),
            "d {} vs {}",
            j.d,
            d
        );
        assert!(
            (j.dd - dd).abs() < 1e-4 * (1.0 + dd.abs()),
            "dd {} vs {}",
            j.dd,
            dd
        );
    }

    #[test]
    fn elementary_functions_match_finite_differences() {
        let curve = |t: Jet| t * t * 0.3 + t.sin();
        check(|t| curve(t).sin(), 0.7);
        check(|t| curve(t).cos(), 0.7);
        check(|t| (curve(t) + Jet::constant(2.0)).sqrt(), 0.7);
        check(|t| (curve(t) * 0.5).acos(), 0.2);
        check(|t| (curve(t) + Jet::constant(1.0)).recip(), 0.4);
        check(|t| Jet::atan2(curve(t), t.cos() - Jet::constant(2.0)), 0.9);
        check(|t| curve(t) * t.cos() - t, 1.1);
    }
}
