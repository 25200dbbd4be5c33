//! A small `Copy` complex type ([`C64`]), the extended complex plane ([`Point`]) and complex
//! ball arithmetic in f64 with rigorous rounding-error bounds ([`CBall`]).
//!
//! `CBall` is the f64 stage of the certified evaluations of this module (Möbius application,
//! cross ratio): every operation returns a midpoint and a radius such that the exact result of
//! the operation on any points of the operand balls lies within `radius` of the midpoint. The
//! radius accounts for the rounding of the midpoint (unit roundoff `u = 2^-53`, round to
//! nearest) and of the radius computation itself (inflated by `1 + 8u` plus the smallest normal
//! number, which also covers underflow).
// Negated comparisons (`!(x > 0.0)`) are deliberate: they also reject NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
use serde::{Deserialize, Serialize};
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// Unit roundoff of f64 (round to nearest): `2^-53`.
pub(crate) const U: f64 = f64::EPSILON / 2.0;

/// A complex number `re + i·im` in f64.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct C64 {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl C64 {
    /// `0`.
    pub const ZERO: C64 = C64 { re: 0.0, im: 0.0 };
    /// `1`.
    pub const ONE: C64 = C64 { re: 1.0, im: 0.0 };
    /// The imaginary unit `i`.
    pub const I: C64 = C64 { re: 0.0, im: 1.0 };

    /// `re + i·im`.
    #[inline]
    pub const fn new(re: f64, im: f64) -> C64 {
        C64 { re, im }
    }
    /// The real number `x`.
    #[inline]
    pub const fn real(x: f64) -> C64 {
        C64 { re: x, im: 0.0 }
    }
    /// `r·e^{iθ}`.
    #[inline]
    pub fn from_polar(r: f64, theta: f64) -> C64 {
        let (s, c) = theta.sin_cos();
        C64 { re: r * c, im: r * s }
    }
    /// `e^{iθ}`.
    #[inline]
    pub fn cis(theta: f64) -> C64 {
        C64::from_polar(1.0, theta)
    }
    /// Complex conjugate.
    #[inline]
    pub fn conj(self) -> C64 {
        C64 { re: self.re, im: -self.im }
    }
    /// `|z|²` (plain f64 evaluation).
    #[inline]
    pub fn norm_sqr(self) -> f64 {
        self.re * self.re + self.im * self.im
    }
    /// `|z|` (via `hypot`, no overflow for large parts).
    #[inline]
    pub fn abs(self) -> f64 {
        self.re.hypot(self.im)
    }
    /// `|re| + |im|`, an upper bound of `|z|` within a factor `√2`.
    #[inline]
    pub fn l1(self) -> f64 {
        self.re.abs() + self.im.abs()
    }
    /// `max(|re|, |im|)`, a lower bound of `|z|` within a factor `√2`.
    #[inline]
    pub fn linf(self) -> f64 {
        self.re.abs().max(self.im.abs())
    }
    /// The argument in `(-π, π]`.
    #[inline]
    pub fn arg(self) -> f64 {
        self.im.atan2(self.re)
    }
    /// `s·z` for real `s`.
    #[inline]
    pub fn scale(self, s: f64) -> C64 {
        C64 { re: self.re * s, im: self.im * s }
    }
    /// `Re(conj(self)·other)`, the Euclidean dot product of the two vectors.
    #[inline]
    pub fn dot(self, other: C64) -> f64 {
        self.re * other.re + self.im * other.im
    }
    /// `Im(conj(self)·other)`, the Euclidean cross product of the two vectors.
    #[inline]
    pub fn cross(self, other: C64) -> f64 {
        self.re * other.im - self.im * other.re
    }
    /// True when both parts are finite.
    #[inline]
    pub fn is_finite(self) -> bool {
        self.re.is_finite() && self.im.is_finite()
    }
    /// True when `z == 0` (both parts zero; `-0.0` counts as zero).
    #[inline]
    pub fn is_zero(self) -> bool {
        self.re == 0.0 && self.im == 0.0
    }
    /// `1/z` (see [`Div`]).
    #[inline]
    pub fn inv(self) -> C64 {
        C64::ONE / self
    }
    /// `z/|z|`, or `0` for `z = 0`.
    #[inline]
    pub fn unit(self) -> C64 {
        let r = self.abs();
        if r > 0.0 {
            C64 { re: self.re / r, im: self.im / r }
        } else {
            C64::ZERO
        }
    }
    /// Principal square root (branch cut on the negative real axis, `Re √z ≥ 0`).
    pub fn sqrt(self) -> C64 {
        if self.is_zero() {
            return C64::ZERO;
        }
        let t = ((self.abs() + self.re.abs()) * 0.5).sqrt();
        if self.re >= 0.0 {
            C64 { re: t, im: self.im / (2.0 * t) }
        } else {
            C64 { re: self.im.abs() / (2.0 * t), im: t.copysign(self.im) }
        }
    }
}

/// Split `x` into a power of two `2^k` with `x·2^-k` in `[1, 2)`-ish range (for scaling).
#[inline]
fn pow2_scale_for(x: f64) -> f64 {
    // x > 0 finite. Returns 2^-k with x·2^-k ∈ [0.5, 2).
    let bits = x.to_bits();
    let exp = ((bits >> 52) & 0x7ff) as i64;
    let k = if exp == 0 { -1022 } else { exp - 1023 };
    let k = k.clamp(-1000, 1000);
    f64::from_bits(((1023 - k) as u64) << 52)
}

impl Add for C64 {
    type Output = C64;
    #[inline]
    fn add(self, o: C64) -> C64 {
        C64 { re: self.re + o.re, im: self.im + o.im }
    }
}
impl Sub for C64 {
    type Output = C64;
    #[inline]
    fn sub(self, o: C64) -> C64 {
        C64 { re: self.re - o.re, im: self.im - o.im }
    }
}
impl Mul for C64 {
    type Output = C64;
    #[inline]
    fn mul(self, o: C64) -> C64 {
        C64 { re: self.re * o.re - self.im * o.im, im: self.re * o.im + self.im * o.re }
    }
}
impl Mul<f64> for C64 {
    type Output = C64;
    #[inline]
    fn mul(self, s: f64) -> C64 {
        self.scale(s)
    }
}
impl Div for C64 {
    type Output = C64;
    /// `self·conj(o)·(1/|o|²)`; rescales `o` by a power of two when `|o|²` would under- or
    /// overflow. Division by zero gives non-finite parts. Normwise relative rounding error at
    /// most `8u` (without under/overflow).
    #[inline]
    fn div(self, o: C64) -> C64 {
        let d = o.norm_sqr();
        if d < 1e300 && d > 1e-300 {
            let n = self * o.conj();
            let r = 1.0 / d;
            return C64 { re: n.re * r, im: n.im * r };
        }
        let m = o.linf();
        if !(m > 0.0) || !m.is_finite() {
            let n = self * o.conj();
            return C64 { re: n.re / d, im: n.im / d };
        }
        let s = pow2_scale_for(m);
        let os = o.scale(s);
        let n = self * os.conj();
        let d = os.norm_sqr();
        C64 { re: n.re / d * s, im: n.im / d * s }
    }
}
impl Div<f64> for C64 {
    type Output = C64;
    #[inline]
    fn div(self, s: f64) -> C64 {
        C64 { re: self.re / s, im: self.im / s }
    }
}
impl Neg for C64 {
    type Output = C64;
    #[inline]
    fn neg(self) -> C64 {
        C64 { re: -self.re, im: -self.im }
    }
}
impl AddAssign for C64 {
    #[inline]
    fn add_assign(&mut self, o: C64) {
        *self = *self + o;
    }
}
impl SubAssign for C64 {
    #[inline]
    fn sub_assign(&mut self, o: C64) {
        *self = *self - o;
    }
}
impl MulAssign for C64 {
    #[inline]
    fn mul_assign(&mut self, o: C64) {
        *self = *self * o;
    }
}
impl From<f64> for C64 {
    fn from(x: f64) -> C64 {
        C64::real(x)
    }
}
impl std::fmt::Display for C64 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.im >= 0.0 {
            write!(f, "{}+{}i", self.re, self.im)
        } else {
            write!(f, "{}{}i", self.re, self.im)
        }
    }
}

/// A point of the extended complex plane `C ∪ {∞}` (the Riemann sphere).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Point {
    /// A finite point.
    Finite(C64),
    /// The point at infinity.
    Infinity,
}

impl Point {
    /// The finite point, or `None` for `∞`.
    pub fn finite(self) -> Option<C64> {
        match self {
            Point::Finite(z) => Some(z),
            Point::Infinity => None,
        }
    }
    /// True for `∞`.
    pub fn is_infinity(self) -> bool {
        matches!(self, Point::Infinity)
    }
    /// Homogeneous coordinates `[x : y]` (`z ↦ [z : 1]`, `∞ ↦ [1 : 0]`).
    pub fn homogeneous(self) -> (C64, C64) {
        match self {
            Point::Finite(z) => (z, C64::ONE),
            Point::Infinity => (C64::ONE, C64::ZERO),
        }
    }
    /// The point `x/y` of homogeneous coordinates (`∞` when `y = 0`, or when the quotient
    /// is not finite).
    pub fn from_homogeneous(x: C64, y: C64) -> Point {
        if y.is_zero() {
            return Point::Infinity;
        }
        let q = x / y;
        if q.is_finite() {
            Point::Finite(q)
        } else {
            Point::Infinity
        }
    }
    /// Chordal distance `|z−w|/√((1+|z|²)(1+|w|²))` (half the chordal distance on the unit
    /// Riemann sphere; `1/√(1+|z|²)` to `∞`): a bounded metric that treats `∞` like any other
    /// point, useful for comparing points of the extended plane.
    pub fn chordal_distance(self, other: Point) -> f64 {
        match (self, other) {
            (Point::Infinity, Point::Infinity) => 0.0,
            (Point::Finite(z), Point::Infinity) | (Point::Infinity, Point::Finite(z)) => {
                1.0 / (1.0 + z.norm_sqr()).sqrt()
            }
            (Point::Finite(z), Point::Finite(w)) => {
                (z - w).abs() / ((1.0 + z.norm_sqr()).sqrt() * (1.0 + w.norm_sqr()).sqrt())
            }
        }
    }
}

impl From<C64> for Point {
    fn from(z: C64) -> Point {
        Point::Finite(z)
    }
}

/// Round a non-negative error term upward to cover the rounding of the error computation
/// itself (a few operations, each off by at most `u`) and underflow.
#[inline]
pub(crate) fn up(x: f64) -> f64 {
    x * (1.0 + 8.0 * U) + f64::MIN_POSITIVE
}

/// A complex ball `{ z : |z − mid| ≤ rad }` with rigorous f64 arithmetic.
///
/// Each operation `f(A, B)` returns a ball containing `f(a, b)` for every `a ∈ A`, `b ∈ B`
/// (exact complex arithmetic). A non-finite midpoint or radius means "no information"; check
/// [`CBall::is_finite`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CBall {
    /// Centre of the ball (the f64 evaluation).
    pub mid: C64,
    /// Radius: a rigorous bound on the distance from `mid` to the exact value.
    pub rad: f64,
}

impl CBall {
    /// The f64 ball enclosing an MPFR complex rectangle
    /// ([`crate::exact::mpfr::MpComplex::enclosing_disk`]).
    pub fn from_mp(z: &crate::exact::mpfr::MpComplex) -> CBall {
        let (mid, rad) = z.enclosing_disk();
        CBall { mid: C64::new(mid[0], mid[1]), rad }
    }
}

impl CBall {
    /// The exact point `z` (radius 0).
    #[inline]
    pub fn exact(z: C64) -> CBall {
        CBall { mid: z, rad: 0.0 }
    }
    /// A ball with the given centre and radius.
    #[inline]
    pub fn new(mid: C64, rad: f64) -> CBall {
        CBall { mid, rad }
    }
    /// True when the centre and radius are finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.mid.is_finite() && self.rad.is_finite()
    }
    /// True when the ball certainly excludes 0 (finite, and `|mid| > rad`).
    #[inline]
    pub fn excludes_zero(&self) -> bool {
        self.is_finite() && self.mid.linf() > self.rad
    }
    /// True when the ball has a relative radius at most `rel` (`rad ≤ rel·|mid|`, finite).
    #[inline]
    pub fn relative_radius_at_most(&self, rel: f64) -> bool {
        self.is_finite() && self.rad <= rel * self.mid.linf()
    }
    /// Complex conjugate (exact).
    #[inline]
    pub fn conj(self) -> CBall {
        CBall { mid: self.mid.conj(), rad: self.rad }
    }
    /// True when the point `z` lies in the ball (decided in f64 with an outward margin;
    /// intended for tests).
    pub fn contains(&self, z: C64) -> bool {
        (z - self.mid).abs() <= up(self.rad) * (1.0 + 4.0 * U)
    }
}

impl CBall {
    /// `self / o` as a finite ball, or `None` when `o` is not certified non-zero or the
    /// quotient is not finite.
    #[inline]
    pub fn checked_div(self, o: CBall) -> Option<CBall> {
        let q = self / o;
        if q.is_finite() { Some(q) } else { None }
    }
}

impl Add for CBall {
    type Output = CBall;
    #[inline]
    fn add(self, o: CBall) -> CBall {
        let mid = self.mid + o.mid;
        CBall { mid, rad: up(self.rad + o.rad + U * mid.l1()) }
    }
}
impl Sub for CBall {
    type Output = CBall;
    #[inline]
    fn sub(self, o: CBall) -> CBall {
        let mid = self.mid - o.mid;
        CBall { mid, rad: up(self.rad + o.rad + U * mid.l1()) }
    }
}
impl Neg for CBall {
    type Output = CBall;
    #[inline]
    fn neg(self) -> CBall {
        CBall { mid: -self.mid, rad: self.rad }
    }
}
impl Mul for CBall {
    type Output = CBall;
    /// Naive complex product; its rounding error is at most `γ₂·(|a_re|+|a_im|)(|b_re|+|b_im|)`
    /// (Higham, Lemma 3.5), bounded here by `2.5u·l1(a)·l1(b)`.
    #[inline]
    fn mul(self, o: CBall) -> CBall {
        let mid = self.mid * o.mid;
        let na = self.mid.l1();
        let nb = o.mid.l1();
        let rad = na * o.rad + nb * self.rad + self.rad * o.rad + 2.5 * U * (na * nb);
        CBall { mid, rad: up(rad) }
    }
}
impl Div for CBall {
    type Output = CBall;
    /// `a/b` for a ball `b` that excludes 0 (otherwise the result has infinite radius).
    /// The midpoint is the [`C64`] quotient `a·conj(b)·(1/|b|²)` (after a power-of-two
    /// rescaling of `b` when needed), whose rounding error is at most `8u·|a/b|`
    /// (`2γ₂` for the product, `γ₂` for `|b|²`, `2u` for the reciprocal and product); with
    /// `q = l1(mid)·(1 + 32u) ≥ |a/b|`, the radius is
    /// `(r_a + q·r_b)/(linf(b) − r_b) + 16u·q`.
    #[inline]
    fn div(self, o: CBall) -> CBall {
        let mid = self.mid / o.mid;
        let denom = (o.mid.linf() - o.rad) * (1.0 - 4.0 * U);
        let q = mid.l1() * (1.0 + 32.0 * U);
        let rad = up((self.rad + q * o.rad) / denom + 16.0 * U * q);
        if denom > 0.0 && rad.is_finite() && mid.is_finite() {
            CBall { mid, rad }
        } else {
            CBall { mid, rad: f64::INFINITY }
        }
    }
}
