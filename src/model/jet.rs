//! Second-order forward-mode jets: a value with its first and second time
//! derivatives, propagated exactly through the chain rule.
//!
//! Every kinematic quantity of docs/model.md §6 is a smooth function of the spline
//! outputs (each already a jet), so carrying `(f, ḟ, f̈)` through the
//! arithmetic gives exact velocities and accelerations without finite
//! differences. The jet's entries are any [`Real`]: plain `f64`, or a
//! [`Dual3`] that also carries exact derivatives with respect to the hip's
//! `(x_h, ẋ_h, ẍ_h)`, which the optimiser needs for its ZMP Jacobian, or
//! [`Lanes`] of several evaluation instants at once, which the search's hot
//! path needs.

use std::fmt::Debug;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// The arithmetic a jet's entries need (the leg chain uses only these).
pub trait Real:
    Copy
    + Debug
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Mul<f64, Output = Self>
{
    fn cst(v: f64) -> Self;
    fn sqrt(self) -> Self;
}

/// A [`Real`] with one plain value (not a bundle of lanes).
pub trait Scalar: Real {
    /// The plain value.
    fn value(self) -> f64;
}

impl Real for f64 {
    #[inline]
    fn cst(v: f64) -> Self {
        v
    }
    #[inline]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
}

impl Scalar for f64 {
    #[inline]
    fn value(self) -> f64 {
        self
    }
}

/// How many evaluation instants [`Lanes`] carries side by side.
pub const LANES: usize = 4;

/// [`LANES`] plain values computed side by side: each lane sees exactly the
/// operations an `f64` would, so results are bit-identical to the scalar
/// path, while the compiler turns every operation into vector instructions.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Lanes(pub [f64; LANES]);

impl Lanes {
    #[inline(always)]
    fn zip(self, o: Lanes, f: impl Fn(f64, f64) -> f64) -> Lanes {
        let (a, b) = (self.0, o.0);
        Lanes([f(a[0], b[0]), f(a[1], b[1]), f(a[2], b[2]), f(a[3], b[3])])
    }
}

impl Add for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn add(self, o: Lanes) -> Lanes {
        self.zip(o, |a, b| a + b)
    }
}

impl Sub for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn sub(self, o: Lanes) -> Lanes {
        self.zip(o, |a, b| a - b)
    }
}

impl Mul for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn mul(self, o: Lanes) -> Lanes {
        self.zip(o, |a, b| a * b)
    }
}

impl Div for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn div(self, o: Lanes) -> Lanes {
        self.zip(o, |a, b| a / b)
    }
}

impl Neg for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn neg(self) -> Lanes {
        Lanes(self.0.map(|a| -a))
    }
}

impl Mul<f64> for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn mul(self, k: f64) -> Lanes {
        Lanes(self.0.map(|a| a * k))
    }
}

impl Real for Lanes {
    #[inline(always)]
    fn cst(v: f64) -> Self {
        Lanes([v; LANES])
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Lanes(self.0.map(f64::sqrt))
    }
}

/// A [`Real`] whose tests are taken lane by lane: one lane for plain values
/// and duals, [`LANES`] for [`Lanes`]. The spatial leg branches through it,
/// so that one chain serves a single instant and a block of them.
pub trait Lanewise: Real {
    /// One flag per lane.
    type Mask: Copy;
    /// Whether `f` holds for every lane's value.
    fn all(self, f: impl Fn(f64) -> bool) -> bool;
    /// The lanes whose value is negative.
    fn negative(self) -> Self::Mask;
    /// `−self` in the lanes of `m`, `self` in the others (the same bits as
    /// negating a single value).
    fn neg_where(self, m: Self::Mask) -> Self;
    /// The first lane's value, for error messages.
    fn first(self) -> f64;
}

impl Lanewise for f64 {
    type Mask = bool;
    #[inline(always)]
    fn all(self, f: impl Fn(f64) -> bool) -> bool {
        f(self)
    }
    #[inline(always)]
    fn negative(self) -> bool {
        self < 0.0
    }
    #[inline(always)]
    fn neg_where(self, m: bool) -> f64 {
        if m {
            -self
        } else {
            self
        }
    }
    #[inline(always)]
    fn first(self) -> f64 {
        self
    }
}

impl Lanewise for Lanes {
    type Mask = [bool; LANES];
    #[inline(always)]
    fn all(self, f: impl Fn(f64) -> bool) -> bool {
        self.0.iter().all(|&v| f(v))
    }
    #[inline(always)]
    fn negative(self) -> [bool; LANES] {
        self.0.map(|v| v < 0.0)
    }
    #[inline(always)]
    fn neg_where(self, m: [bool; LANES]) -> Lanes {
        Lanes(std::array::from_fn(|k| self.0[k].neg_where(m[k])))
    }
    #[inline(always)]
    fn first(self) -> f64 {
        self.0[0]
    }
}

/// A value with its gradient with respect to `N` parameters (forward mode).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dual<const N: usize> {
    pub v: f64,
    pub g: [f64; N],
}

/// The sagittal optimiser's parameters: the hip's `(x_h, ẋ_h, ẍ_h)`.
pub type Dual3 = Dual<3>;
/// The 3-D optimiser's parameters: `(x_h, ẋ_h, ẍ_h, y_h, ẏ_h, ÿ_h)`.
pub type Dual6 = Dual<6>;

impl<const N: usize> Default for Dual<N> {
    fn default() -> Self {
        Dual::cst(0.0)
    }
}

impl<const N: usize> Dual<N> {
    /// The `k`-th parameter itself, with value `v`.
    pub fn seed(v: f64, k: usize) -> Dual<N> {
        let mut g = [0.0; N];
        g[k] = 1.0;
        Dual { v, g }
    }

    #[inline]
    fn map(self, v: f64, slope: f64) -> Dual<N> {
        Dual {
            v,
            g: self.g.map(|x| x * slope),
        }
    }

    #[inline]
    fn zip(self, o: Dual<N>, v: f64, f: impl Fn(f64, f64) -> f64) -> Dual<N> {
        Dual {
            v,
            g: std::array::from_fn(|k| f(self.g[k], o.g[k])),
        }
    }
}

impl<const N: usize> Add for Dual<N> {
    type Output = Dual<N>;
    #[inline]
    fn add(self, o: Dual<N>) -> Dual<N> {
        self.zip(o, self.v + o.v, |a, b| a + b)
    }
}

impl<const N: usize> Sub for Dual<N> {
    type Output = Dual<N>;
    #[inline]
    fn sub(self, o: Dual<N>) -> Dual<N> {
        self.zip(o, self.v - o.v, |a, b| a - b)
    }
}

impl<const N: usize> Neg for Dual<N> {
    type Output = Dual<N>;
    #[inline]
    fn neg(self) -> Dual<N> {
        self.map(-self.v, -1.0)
    }
}

// Product and quotient rules are what these impls are for.
#[allow(clippy::suspicious_arithmetic_impl)]
impl<const N: usize> Mul for Dual<N> {
    type Output = Dual<N>;
    #[inline]
    fn mul(self, o: Dual<N>) -> Dual<N> {
        let (a, b) = (self.v, o.v);
        self.zip(o, a * b, |x, y| x * b + a * y)
    }
}

impl<const N: usize> Mul<f64> for Dual<N> {
    type Output = Dual<N>;
    #[inline]
    fn mul(self, k: f64) -> Dual<N> {
        self.map(self.v * k, k)
    }
}

#[allow(clippy::suspicious_arithmetic_impl)]
impl<const N: usize> Div for Dual<N> {
    type Output = Dual<N>;
    #[inline]
    fn div(self, o: Dual<N>) -> Dual<N> {
        let q = self.v / o.v;
        let d = o.v;
        self.zip(o, q, |x, y| (x - q * y) / d)
    }
}

impl<const N: usize> Real for Dual<N> {
    #[inline]
    fn cst(v: f64) -> Self {
        Dual { v, g: [0.0; N] }
    }
    #[inline]
    fn sqrt(self) -> Self {
        let r = self.v.sqrt();
        self.map(r, 0.5 / r)
    }
}

impl<const N: usize> Lanewise for Dual<N> {
    type Mask = bool;
    #[inline]
    fn all(self, f: impl Fn(f64) -> bool) -> bool {
        f(self.v)
    }
    #[inline]
    fn negative(self) -> bool {
        self.v < 0.0
    }
    #[inline]
    fn neg_where(self, m: bool) -> Self {
        if m {
            -self
        } else {
            self
        }
    }
    #[inline]
    fn first(self) -> f64 {
        self.v
    }
}

impl<const N: usize> Scalar for Dual<N> {
    #[inline]
    fn value(self) -> f64 {
        self.v
    }
}

/// `f(t)` with `ḟ(t)` and `f̈(t)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Jet<S = f64> {
    pub v: S,
    pub d: S,
    pub dd: S,
}

impl<S: Real> Jet<S> {
    pub const fn new(v: S, d: S, dd: S) -> Self {
        Jet { v, d, dd }
    }

    /// A quantity that does not change with time.
    #[inline(always)]
    pub fn constant(v: f64) -> Self {
        Jet::new(S::cst(v), S::cst(0.0), S::cst(0.0))
    }

    /// Applies a scalar function with value `f0`, slope `f1` and curvature
    /// `f2` at `self.v`: `(f∘x)' = f1·ẋ`, `(f∘x)'' = f2·ẋ² + f1·ẍ`.
    #[inline(always)]
    fn chain(self, f0: S, f1: S, f2: S) -> Jet<S> {
        Jet {
            v: f0,
            d: f1 * self.d,
            dd: f2 * self.d * self.d + f1 * self.dd,
        }
    }

    #[inline(always)]
    pub fn scale(self, k: f64) -> Jet<S> {
        Jet::new(self.v * k, self.d * k, self.dd * k)
    }

    #[inline(always)]
    pub fn sqrt(self) -> Jet<S> {
        // One square root and one division: 1/u = (1/√u)².
        let r = self.v.sqrt();
        let inv = S::cst(1.0) / r;
        self.chain(r, inv * 0.5, inv * inv * inv * -0.25)
    }

    /// `1/√x` with one square root and one division.
    #[inline(always)]
    pub fn inv_sqrt(self) -> Jet<S> {
        let r = S::cst(1.0) / self.v.sqrt();
        let r3 = r * r * r;
        self.chain(r, r3 * -0.5, r3 * r * r * 0.75)
    }

    #[inline(always)]
    pub fn recip(self) -> Jet<S> {
        let r = S::cst(1.0) / self.v;
        self.chain(r, -(r * r), r * r * r * 2.0)
    }
}

impl Jet<f64> {
    /// Lifts a plain jet into one whose entries carry (zero) gradients.
    #[inline]
    pub fn lift<S: Real>(self) -> Jet<S> {
        Jet::new(S::cst(self.v), S::cst(self.d), S::cst(self.dd))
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

    /// `acos x`, defined for `|x| < 1`.
    #[inline]
    pub fn acos(self) -> Jet {
        let w = 1.0 - self.v * self.v;
        let s = w.sqrt();
        self.chain(self.v.acos(), -1.0 / s, -self.v / (w * s))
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

impl<S: Real> Add for Jet<S> {
    type Output = Jet<S>;
    #[inline(always)]
    fn add(self, o: Jet<S>) -> Jet<S> {
        Jet::new(self.v + o.v, self.d + o.d, self.dd + o.dd)
    }
}

impl<S: Real> Sub for Jet<S> {
    type Output = Jet<S>;
    #[inline(always)]
    fn sub(self, o: Jet<S>) -> Jet<S> {
        Jet::new(self.v - o.v, self.d - o.d, self.dd - o.dd)
    }
}

impl<S: Real> Neg for Jet<S> {
    type Output = Jet<S>;
    #[inline(always)]
    fn neg(self) -> Jet<S> {
        Jet::new(-self.v, -self.d, -self.dd)
    }
}

impl<S: Real> Mul for Jet<S> {
    type Output = Jet<S>;
    #[inline(always)]
    fn mul(self, o: Jet<S>) -> Jet<S> {
        Jet::new(
            self.v * o.v,
            self.d * o.v + self.v * o.d,
            self.dd * o.v + self.d * o.d * 2.0 + self.v * o.dd,
        )
    }
}

impl<S: Real> Mul<f64> for Jet<S> {
    type Output = Jet<S>;
    #[inline(always)]
    fn mul(self, k: f64) -> Jet<S> {
        self.scale(k)
    }
}

/// A planar point whose coordinates are jets.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Jet2<S = f64> {
    pub x: Jet<S>,
    pub z: Jet<S>,
}

impl<S: Real> Jet2<S> {
    pub const fn new(x: Jet<S>, z: Jet<S>) -> Self {
        Jet2 { x, z }
    }

    /// `self + r·(cos φ, sin φ)`.
    #[inline(always)]
    pub fn along(self, r: f64, cos: Jet<S>, sin: Jet<S>) -> Jet2<S> {
        Jet2::new(self.x + cos * r, self.z + sin * r)
    }
}

impl Jet2<f64> {
    #[inline(always)]
    pub fn lift<S: Real>(self) -> Jet2<S> {
        Jet2::new(self.x.lift(), self.z.lift())
    }
}

impl Jet<Lanes> {
    /// The jet of lane `k`.
    #[inline(always)]
    pub fn lane(&self, k: usize) -> Jet {
        Jet::new(self.v.0[k], self.d.0[k], self.dd.0[k])
    }
}

impl Jet2<Lanes> {
    /// The point of lane `k`.
    #[inline(always)]
    pub fn lane(&self, k: usize) -> Jet2 {
        Jet2::new(self.x.lane(k), self.z.lane(k))
    }
}

impl<S: Real> Sub for Jet2<S> {
    type Output = Jet2<S>;
    #[inline(always)]
    fn sub(self, o: Jet2<S>) -> Jet2<S> {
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
        check(|t| (curve(t) + Jet::constant(1.0)).inv_sqrt(), 0.4);
        check(|t| Jet::atan2(curve(t), t.cos() - Jet::constant(2.0)), 0.9);
        check(|t| curve(t) * t.cos() - t, 1.1);
    }

    #[test]
    fn dual_gradients_match_finite_differences() {
        // f(a, b, c) = sqrt(a² + b)·c / (1 + a)
        let f = |x: [Dual3; 3]| (x[0] * x[0] + x[1]).sqrt() * x[2] / (Dual3::cst(1.0) + x[0]);
        let p = [0.7, 0.4, -1.3];
        let y = f([0, 1, 2].map(|k| Dual3::seed(p[k], k)));
        for k in 0..3 {
            let h = 1e-6;
            let mut lo = p.map(Dual3::cst);
            let mut hi = lo;
            lo[k].v -= h;
            hi[k].v += h;
            let fd = (f(hi).v - f(lo).v) / (2.0 * h);
            assert!((y.g[k] - fd).abs() < 1e-8, "{k}: {} vs {fd}", y.g[k]);
        }
    }
}
