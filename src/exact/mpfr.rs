//! Adaptive precision for decisions that involve transcendental functions (`cosh`, `acos`, …),
//! where no exact arithmetic exists.
//!
//! Two stages, used through [`certified_sign`]:
//!
//! 1. **f64 filter.** The caller evaluates the quantity in f64 together with a rigorous bound
//!    on its absolute error (most conveniently with [`ErrF64`], a running-error-bound number).
//!    When `|value| > bound`, the sign is certified ([`Stage::Filter`]).
//! 2. **MPFR intervals.** Otherwise the caller's `mp_eval(prec)` evaluates the quantity in
//!    interval arithmetic at `prec` bits ([`MpInterval`]: endpoints are MPFR floats, every
//!    operation rounds the lower endpoint toward −∞ and the upper one toward +∞, and the
//!    non-monotone functions use a mean-value enclosure), for `prec` in [`PRECISIONS`]
//!    (64, 128, …, 2048). The first enclosure `[lo, hi]` that excludes 0 certifies the sign
//!    ([`Stage::Mpfr`]`(prec)`); an enclosure `[0, 0]` certifies an exact zero.
//!
//! When even the largest precision gives an enclosure that contains 0 but is not `[0, 0]`, the
//! quantity is, in all likelihood, exactly zero (for example `cosh(a+b) − (cosh a cosh b +
//! sinh a sinh b)`), which interval arithmetic cannot prove: the outcome is the typed error
//! [`Undecided`], never a guess and never a panic. Callers that know their quantity can vanish
//! identically must treat `Undecided` as "zero up to 2^-2048 relative", or decide zero by an
//! algebraic argument.
//!
//! **Assumption of the f64 stage.** The error bounds of [`ErrF64`]'s transcendental functions
//! assume the platform `libm` returns `exp`, `ln`, `cosh`, `sinh`, `tanh`, `acosh`, `atanh`,
//! `cos`, `sin`, `acos` within [`LIBM_ULPS`] units in the last place of the exact result
//! (glibc documents at most 1–3 ulp for these on x86-64 and aarch64). Arithmetic (`+ − × ÷ √`)
//! is IEEE round-to-nearest and needs no assumption. The MPFR stage needs no assumption (MPFR
//! functions are correctly rounded in the requested direction).
//!
//! Reuse (e.g. for a hyperbolic cosine law): write the expression twice, once over
//! [`ErrF64`] and once over [`MpInterval`]:
//! ```
//! use conformal::exact::mpfr::{certified_sign, ErrF64, MpInterval};
//! use conformal::exact::Sign;
//! // sign of cosh(a)·cosh(b) − c
//! let (a, b, c) = (0.3_f64, 0.4_f64, 1.14_f64);
//! let r = certified_sign(
//!     || {
//!         let v = ErrF64::exact(a).cosh() * ErrF64::exact(b).cosh() - ErrF64::exact(c);
//!         v.into()
//!     },
//!     |p| {
//!         let x = MpInterval::from_f64(p, a).cosh() * MpInterval::from_f64(p, b).cosh();
//!         Some(x - MpInterval::from_f64(p, c))
//!     },
//! )
//! .unwrap();
//! assert_eq!(r.sign, Sign::Negative);
//! ```
// Negated comparisons (`!(x > 0.0)`) are deliberate: they also reject NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
use crate::exact::{Sign, Stage};
use rug::float::{Constant, Round};
use rug::ops::AssignRound;
use rug::Float;
use std::cmp::Ordering;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// The precisions (bits) tried by [`certified_sign`], in order.
pub const PRECISIONS: [u32; 6] = [64, 128, 256, 512, 1024, 2048];

/// Assumed maximal error of the platform `libm` transcendental functions, in ulps of the
/// result (see the module documentation).
pub const LIBM_ULPS: f64 = 8.0;

const U: f64 = f64::EPSILON / 2.0;
/// Relative error bound of one libm call: `LIBM_ULPS` ulps, and one ulp is at most `2u·|x|`.
const LIBM_REL: f64 = LIBM_ULPS * f64::EPSILON;

/// The outcome of a certified sign decision: the sign and the stage that decided it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Certified {
    /// The certified sign.
    pub sign: Sign,
    /// Which stage decided: [`Stage::Filter`] (f64) or [`Stage::Mpfr`]`(bits)`.
    pub stage: Stage,
}

/// No precision up to the largest one separated the quantity from zero: the last enclosure
/// `[lo, hi]` (rounded outward to f64) still contains 0. This is what an exact zero looks
/// like to interval arithmetic.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error, serde::Serialize, serde::Deserialize)]
#[error("sign undecided at {max_bits} bits: enclosure [{lo:e}, {hi:e}] contains 0 (likely an exact zero)")]
pub struct Undecided {
    /// The largest precision tried (bits).
    pub max_bits: u32,
    /// Lower end of the last enclosure (rounded down to f64; −∞ when none was produced).
    pub lo: f64,
    /// Upper end of the last enclosure (rounded up to f64; +∞ when none was produced).
    pub hi: f64,
}

/// Certified sign of a quantity given by an f64 evaluation with error bound and an MPFR
/// interval evaluation, trying the precisions of [`PRECISIONS`].
///
/// * `f64_eval()` returns `(value, bound)` with `|value − exact| ≤ bound` (rigorous; use
///   [`ErrF64`]). A non-finite value or bound means "no information".
/// * `mp_eval(prec)` returns an enclosure of the exact value computed at `prec` bits (use
///   [`MpInterval`]), or `None` when it cannot produce one at that precision.
///
/// Returns the sign and the deciding stage, or [`Undecided`] when even 2048 bits cannot
/// separate the value from zero (see the module documentation).
pub fn certified_sign<F, M>(f64_eval: F, mp_eval: M) -> Result<Certified, Undecided>
where
    F: FnOnce() -> (f64, f64),
    M: FnMut(u32) -> Option<MpInterval>,
{
    certified_sign_with(&PRECISIONS, f64_eval, mp_eval)
}

/// [`certified_sign`] with a caller-chosen increasing list of precisions (bits, each ≥ 2).
pub fn certified_sign_with<F, M>(precisions: &[u32], f64_eval: F, mp_eval: M) -> Result<Certified, Undecided>
where
    F: FnOnce() -> (f64, f64),
    M: FnMut(u32) -> Option<MpInterval>,
{
    let (v, e) = f64_eval();
    if let Some(sign) = filter_sign(v, e) {
        return Ok(Certified { sign, stage: Stage::Filter });
    }
    mpfr_sign(precisions, mp_eval)
}

/// The MPFR stage alone: the sign of the first enclosure (over `precisions`) that excludes
/// zero or is exactly `[0, 0]`.
pub fn mpfr_sign<M>(precisions: &[u32], mut mp_eval: M) -> Result<Certified, Undecided>
where
    M: FnMut(u32) -> Option<MpInterval>,
{
    let mut last = Undecided { max_bits: 0, lo: f64::NEG_INFINITY, hi: f64::INFINITY };
    for &p in precisions {
        let p = clamp_prec(p);
        last.max_bits = p;
        if let Some(iv) = mp_eval(p) {
            if let Some(sign) = iv.sign() {
                return Ok(Certified { sign, stage: Stage::Mpfr(p) });
            }
            let (lo, hi) = iv.to_f64_bounds();
            last.lo = lo;
            last.hi = hi;
        }
    }
    Err(last)
}

/// The sign certified by an f64 value and a rigorous absolute error bound, if any
/// (`|v| > e`, or `v = e = 0`).
#[inline]
pub fn filter_sign(v: f64, e: f64) -> Option<Sign> {
    if !(v.is_finite() && e.is_finite()) {
        return None;
    }
    if v.abs() > e {
        Some(Sign::of(v))
    } else if v == 0.0 && e == 0.0 {
        Some(Sign::Zero)
    } else {
        None
    }
}

#[inline]
fn clamp_prec(p: u32) -> u32 {
    p.clamp(2, 1 << 20)
}

/// Round a non-negative bound upward to absorb the rounding of a few f64 operations and
/// underflow.
#[inline]
fn up(x: f64) -> f64 {
    x * (1.0 + 8.0 * U) + f64::MIN_POSITIVE
}
/// Round a non-negative quantity downward by a few ulps.
#[inline]
fn down(x: f64) -> f64 {
    x * (1.0 - 8.0 * U)
}
/// An upper bound of the exact `a + b`.
#[inline]
fn add_up(a: f64, b: f64) -> f64 {
    let r = a + b;
    r + r.abs() * (2.0 * U) + f64::MIN_POSITIVE
}
/// A lower bound of the exact `a − b`.
#[inline]
fn sub_dn(a: f64, b: f64) -> f64 {
    let r = a - b;
    r - r.abs() * (2.0 * U) - f64::MIN_POSITIVE
}

// ---------------------------------------------------------------------------------------------
// f64 with a running error bound
// ---------------------------------------------------------------------------------------------

/// An f64 value `v` with a rigorous bound `e` on its distance to the exact value it stands
/// for: `|v − exact| ≤ e`.
///
/// Arithmetic propagates the operands' errors and adds the rounding error of the operation
/// (and of the bound computation). Partial functions (`sqrt`, `ln`, `acosh`, `atanh`, `acos`)
/// assume the exact argument lies in their domain and give `v = NaN, e = ∞` (no information)
/// when the f64 argument does not. A non-finite `v` or `e` never certifies anything.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrF64 {
    /// The f64 value.
    pub v: f64,
    /// Bound on `|v − exact|`.
    pub e: f64,
}

impl From<ErrF64> for (f64, f64) {
    fn from(x: ErrF64) -> (f64, f64) {
        (x.v, x.e)
    }
}

impl ErrF64 {
    /// An exactly known f64 (error 0).
    #[inline]
    pub fn exact(v: f64) -> ErrF64 {
        ErrF64 { v, e: 0.0 }
    }
    /// A value with a given error bound.
    #[inline]
    pub fn new(v: f64, e: f64) -> ErrF64 {
        ErrF64 { v, e }
    }
    const NONE: ErrF64 = ErrF64 { v: f64::NAN, e: f64::INFINITY };

    /// The certified sign, if the bound allows it (see [`filter_sign`]).
    #[inline]
    pub fn sign(self) -> Option<Sign> {
        filter_sign(self.v, self.e)
    }
    /// True when `v` and `e` are finite.
    #[inline]
    pub fn is_finite(self) -> bool {
        self.v.is_finite() && self.e.is_finite()
    }
    /// `|x|`.
    #[inline]
    pub fn abs(self) -> ErrF64 {
        ErrF64 { v: self.v.abs(), e: self.e }
    }
    /// `x²`.
    #[inline]
    pub fn sqr(self) -> ErrF64 {
        let v = self.v * self.v;
        let a = self.v.abs();
        ErrF64 { v, e: up(2.0 * a * self.e + self.e * self.e + U * v) }
    }
    /// `√x`, assuming the exact argument is `≥ 0`.
    pub fn sqrt(self) -> ErrF64 {
        if !(self.v + self.e >= 0.0) || !self.is_finite() {
            return ErrF64::NONE;
        }
        let x = self.v.max(0.0);
        let e = add_up(self.e, x - self.v); // x − v is 0 or |v| (exact)
        let v = x.sqrt();
        // |√t − √x| ≤ min(√|t−x|, |t−x|/√x)
        let holder = up(e).sqrt();
        let lip = if v > 0.0 { e / down(v) } else { f64::INFINITY };
        ErrF64 { v, e: up(holder.min(lip) + U * v) }
    }
    /// Apply a libm function `f` with derivative bound `m = sup |f'|` on the argument's
    /// error interval: `e_out = m·e + LIBM_REL·|f(v)|`.
    #[inline]
    fn lib(v: f64, m: f64, e_in: f64) -> ErrF64 {
        if !v.is_finite() || !m.is_finite() && e_in > 0.0 {
            return ErrF64::NONE;
        }
        let prop = if e_in == 0.0 { 0.0 } else { m * (1.0 + 2.0 * LIBM_REL) * e_in };
        ErrF64 { v, e: up(prop + LIBM_REL * v.abs() * (1.0 + 2.0 * LIBM_REL)) }
    }
    /// `eˣ`.
    pub fn exp(self) -> ErrF64 {
        if !self.is_finite() {
            return ErrF64::NONE;
        }
        ErrF64::lib(self.v.exp(), add_up(self.v, self.e).exp(), self.e)
    }
    /// Natural logarithm, assuming the exact argument is `> 0`.
    pub fn ln(self) -> ErrF64 {
        if !self.is_finite() || !(self.v > 0.0) {
            return ErrF64::NONE;
        }
        let lo = sub_dn(self.v, self.e);
        let m = if lo > 0.0 { 1.0 / lo } else { f64::INFINITY };
        ErrF64::lib(self.v.ln(), m, self.e)
    }
    /// `cosh x`.
    pub fn cosh(self) -> ErrF64 {
        if !self.is_finite() {
            return ErrF64::NONE;
        }
        ErrF64::lib(self.v.cosh(), add_up(self.v.abs(), self.e).sinh(), self.e)
    }
    /// `sinh x`.
    pub fn sinh(self) -> ErrF64 {
        if !self.is_finite() {
            return ErrF64::NONE;
        }
        ErrF64::lib(self.v.sinh(), add_up(self.v.abs(), self.e).cosh(), self.e)
    }
    /// `tanh x`.
    pub fn tanh(self) -> ErrF64 {
        if !self.is_finite() {
            return ErrF64::NONE;
        }
        ErrF64::lib(self.v.tanh(), 1.0, self.e)
    }
    /// `cos x`.
    pub fn cos(self) -> ErrF64 {
        if !self.is_finite() {
            return ErrF64::NONE;
        }
        ErrF64::lib(self.v.cos(), 1.0, self.e)
    }
    /// `sin x`.
    pub fn sin(self) -> ErrF64 {
        if !self.is_finite() {
            return ErrF64::NONE;
        }
        ErrF64::lib(self.v.sin(), 1.0, self.e)
    }
    /// `acosh x`, assuming the exact argument is `≥ 1`.
    pub fn acosh(self) -> ErrF64 {
        if !self.is_finite() || !(self.v >= 1.0) {
            return ErrF64::NONE;
        }
        let v = self.v.acosh();
        if self.e == 0.0 {
            return ErrF64::lib(v, 0.0, 0.0);
        }
        // Lipschitz: 1/√(t²−1) at the lower end; Hölder: |acosh s − acosh t| ≤ √(2|s−t|).
        let lo = sub_dn(self.v, self.e);
        let lip = if lo > 1.0 {
            let q = down((lo - 1.0) * (lo + 1.0));
            if q > 0.0 { self.e / down(q.sqrt()) } else { f64::INFINITY }
        } else {
            f64::INFINITY
        };
        let holder = up(2.0 * self.e).sqrt();
        ErrF64 { v, e: up(lip.min(holder) * (1.0 + 4.0 * U) + LIBM_REL * v * (1.0 + 2.0 * LIBM_REL)) }
    }
    /// `atanh x`, assuming the exact argument is in `(−1, 1)`.
    pub fn atanh(self) -> ErrF64 {
        if !self.is_finite() || !(self.v.abs() < 1.0) {
            return ErrF64::NONE;
        }
        let hi = add_up(self.v.abs(), self.e);
        let m = if hi < 1.0 { 1.0 / down((1.0 - hi) * (1.0 + hi)) } else { f64::INFINITY };
        ErrF64::lib(self.v.atanh(), m, self.e)
    }
    /// `acos x`, assuming the exact argument is in `[−1, 1]`.
    pub fn acos(self) -> ErrF64 {
        if !self.is_finite() || !(self.v.abs() <= 1.0) {
            return ErrF64::NONE;
        }
        let v = self.v.acos();
        if self.e == 0.0 {
            return ErrF64::lib(v, 0.0, 0.0);
        }
        // Lipschitz 1/√(1−t²) at the end nearest ±1; Hölder: |acos s − acos t| ≤ (π/√2)·√|s−t|.
        let hi = add_up(self.v.abs(), self.e);
        let lip = if hi < 1.0 {
            let q = down((1.0 - hi) * (1.0 + hi));
            if q > 0.0 { self.e / down(q.sqrt()) } else { f64::INFINITY }
        } else {
            f64::INFINITY
        };
        let holder = 2.2215 * up(self.e).sqrt();
        ErrF64 { v, e: up(lip.min(holder) * (1.0 + 4.0 * U) + LIBM_REL * v * (1.0 + 2.0 * LIBM_REL)) }
    }
}

impl Add for ErrF64 {
    type Output = ErrF64;
    #[inline]
    fn add(self, o: ErrF64) -> ErrF64 {
        let v = self.v + o.v;
        ErrF64 { v, e: up(self.e + o.e + U * v.abs()) }
    }
}
impl Sub for ErrF64 {
    type Output = ErrF64;
    #[inline]
    fn sub(self, o: ErrF64) -> ErrF64 {
        let v = self.v - o.v;
        ErrF64 { v, e: up(self.e + o.e + U * v.abs()) }
    }
}
impl Neg for ErrF64 {
    type Output = ErrF64;
    #[inline]
    fn neg(self) -> ErrF64 {
        ErrF64 { v: -self.v, e: self.e }
    }
}
impl Mul for ErrF64 {
    type Output = ErrF64;
    #[inline]
    fn mul(self, o: ErrF64) -> ErrF64 {
        let v = self.v * o.v;
        let e = self.v.abs() * o.e + o.v.abs() * self.e + self.e * o.e + U * v.abs();
        ErrF64 { v, e: up(e) }
    }
}
impl Div for ErrF64 {
    type Output = ErrF64;
    /// `a/b`; infinite bound unless `|b| > e_b`.
    #[inline]
    fn div(self, o: ErrF64) -> ErrF64 {
        let v = self.v / o.v;
        let den = down(o.v.abs() - o.e);
        if !(den > 0.0) {
            return ErrF64::NONE;
        }
        let prop = (self.e + v.abs() * (1.0 + 2.0 * U) * o.e) / den;
        ErrF64 { v, e: up(prop + U * v.abs()) }
    }
}
impl Mul<f64> for ErrF64 {
    type Output = ErrF64;
    /// Multiplication by an exactly known f64.
    #[inline]
    fn mul(self, s: f64) -> ErrF64 {
        self * ErrF64::exact(s)
    }
}
impl Add<f64> for ErrF64 {
    type Output = ErrF64;
    /// Addition of an exactly known f64.
    #[inline]
    fn add(self, s: f64) -> ErrF64 {
        self + ErrF64::exact(s)
    }
}
impl Sub<f64> for ErrF64 {
    type Output = ErrF64;
    /// Subtraction of an exactly known f64.
    #[inline]
    fn sub(self, s: f64) -> ErrF64 {
        self - ErrF64::exact(s)
    }
}

// ---------------------------------------------------------------------------------------------
// MPFR interval arithmetic
// ---------------------------------------------------------------------------------------------

#[inline]
fn rd<T>(prec: u32, v: T) -> Float
where
    Float: AssignRound<T, Round = Round, Ordering = Ordering>,
{
    Float::with_val_round(prec, v, Round::Down).0
}
#[inline]
fn ru<T>(prec: u32, v: T) -> Float
where
    Float: AssignRound<T, Round = Round, Ordering = Ordering>,
{
    Float::with_val_round(prec, v, Round::Up).0
}

/// A closed interval `[lo, hi]` of MPFR floats that encloses an exact real value.
///
/// All operations are rigorous: the result encloses `f(x)` for every `x` in the operand
/// intervals (lower ends rounded toward −∞, upper ends toward +∞; `cos`/`sin` use the
/// mean-value form `f(m) ± |x − m|`). Operations work at the larger of the operands'
/// precisions. An interval may be unbounded (`[−∞, +∞]` after a division by an interval
/// containing 0). Partial functions restrict the argument to their domain (valid when the
/// exact argument is known to lie in it) and return `None` when the argument interval lies
/// entirely outside.
#[derive(Debug, Clone, PartialEq)]
pub struct MpInterval {
    /// Lower end.
    pub lo: Float,
    /// Upper end.
    pub hi: Float,
}

impl MpInterval {
    /// The f64 `x` at `prec` bits (exact for `prec ≥ 53`; rounded outward otherwise).
    pub fn from_f64(prec: u32, x: f64) -> MpInterval {
        let p = clamp_prec(prec);
        MpInterval { lo: rd(p, x), hi: ru(p, x) }
    }
    /// `[lo, hi]` from two f64 (ordered, at `prec` bits, rounded outward).
    pub fn from_f64_pair(prec: u32, lo: f64, hi: f64) -> MpInterval {
        let p = clamp_prec(prec);
        let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        MpInterval { lo: rd(p, lo), hi: ru(p, hi) }
    }
    /// An enclosure of an f64 value with an absolute error bound (`[v − e, v + e]`).
    pub fn from_err(prec: u32, x: ErrF64) -> MpInterval {
        let p = clamp_prec(prec);
        let e = ru(p, x.e);
        let lo = rd(p, x.v);
        let hi = ru(p, x.v);
        MpInterval { lo: rd(p, &lo - &e), hi: ru(p, &hi + &e) }.fix()
    }
    /// The point interval of an MPFR float (at its own precision).
    pub fn point(x: Float) -> MpInterval {
        MpInterval { lo: x.clone(), hi: x }
    }
    /// `[lo, hi]` (the ends are swapped if given in the wrong order).
    pub fn new(lo: Float, hi: Float) -> MpInterval {
        if lo <= hi { MpInterval { lo, hi } } else { MpInterval { lo: hi, hi: lo } }
    }
    /// An enclosure of π.
    pub fn pi(prec: u32) -> MpInterval {
        let p = clamp_prec(prec);
        MpInterval { lo: rd(p, Constant::Pi), hi: ru(p, Constant::Pi) }
    }
    /// `[−∞, +∞]`.
    pub fn whole(prec: u32) -> MpInterval {
        let p = clamp_prec(prec);
        MpInterval {
            lo: Float::with_val(p, rug::float::Special::NegInfinity),
            hi: Float::with_val(p, rug::float::Special::Infinity),
        }
    }
    /// Working precision (of the lower end).
    pub fn prec(&self) -> u32 {
        self.lo.prec().max(self.hi.prec())
    }
    fn prec2(&self, o: &MpInterval) -> u32 {
        self.prec().max(o.prec())
    }
    /// Replace NaN ends (from `∞ − ∞`, `0·∞`) by the whole line.
    fn fix(self) -> MpInterval {
        if self.lo.is_nan() || self.hi.is_nan() {
            MpInterval::whole(self.prec())
        } else {
            self
        }
    }
    /// The certified sign: `Positive` if `lo > 0`, `Negative` if `hi < 0`, `Zero` if
    /// `lo = hi = 0`, otherwise `None`.
    pub fn sign(&self) -> Option<Sign> {
        if self.lo.is_nan() || self.hi.is_nan() {
            None
        } else if self.lo > 0 {
            Some(Sign::Positive)
        } else if self.hi < 0 {
            Some(Sign::Negative)
        } else if self.lo.is_zero() && self.hi.is_zero() {
            Some(Sign::Zero)
        } else {
            None
        }
    }
    /// True when `lo ≤ 0 ≤ hi`.
    pub fn contains_zero(&self) -> bool {
        !(self.lo > 0 || self.hi < 0)
    }
    /// True when `lo ≤ x ≤ hi` for the f64 `x`.
    pub fn contains_f64(&self, x: f64) -> bool {
        self.lo <= x && self.hi >= x
    }
    /// The ends rounded outward to f64.
    pub fn to_f64_bounds(&self) -> (f64, f64) {
        (self.lo.to_f64_round(Round::Down), self.hi.to_f64_round(Round::Up))
    }
    /// The midpoint rounded to the nearest f64.
    pub fn mid_f64(&self) -> f64 {
        let p = self.prec() + 2;
        let m = Float::with_val(p, &self.lo + &self.hi) / 2u32;
        m.to_f64()
    }
    /// Width `hi − lo`, rounded up to f64.
    pub fn width_f64(&self) -> f64 {
        let p = self.prec();
        ru(p, &self.hi - &self.lo).to_f64_round(Round::Up)
    }
    /// Smallest interval containing both.
    pub fn hull(&self, o: &MpInterval) -> MpInterval {
        let lo = if self.lo <= o.lo { self.lo.clone() } else { o.lo.clone() };
        let hi = if self.hi >= o.hi { self.hi.clone() } else { o.hi.clone() };
        MpInterval { lo, hi }.fix()
    }
    /// `|x|`.
    pub fn abs(&self) -> MpInterval {
        if self.lo >= 0 {
            self.clone()
        } else if self.hi <= 0 {
            -self
        } else {
            let p = self.prec();
            let m = if -self.lo.clone() >= self.hi { -self.lo.clone() } else { self.hi.clone() };
            MpInterval { lo: Float::with_val(p, 0), hi: m }
        }
    }
    /// `x²` (tight: `[0, …]` when the interval contains 0).
    pub fn sqr(&self) -> MpInterval {
        let p = self.prec();
        let a = self.abs();
        MpInterval { lo: rd(p, a.lo.square_ref()), hi: ru(p, a.hi.square_ref()) }.fix()
    }
    /// `√x` on `x ∩ [0, ∞)`.
    pub fn sqrt(&self) -> Option<MpInterval> {
        let p = self.prec();
        if self.hi < 0 {
            return None;
        }
        let lo = if self.lo < 0 { Float::with_val(p, 0) } else { rd(p, self.lo.sqrt_ref()) };
        Some(MpInterval { lo, hi: ru(p, self.hi.sqrt_ref()) })
    }
    /// `eˣ`.
    pub fn exp(&self) -> MpInterval {
        let p = self.prec();
        MpInterval { lo: rd(p, self.lo.exp_ref()), hi: ru(p, self.hi.exp_ref()) }
    }
    /// `ln x` on `x ∩ (0, ∞)`.
    pub fn ln(&self) -> Option<MpInterval> {
        let p = self.prec();
        if self.hi <= 0 {
            return None;
        }
        let lo = if self.lo <= 0 {
            Float::with_val(p, rug::float::Special::NegInfinity)
        } else {
            rd(p, self.lo.ln_ref())
        };
        Some(MpInterval { lo, hi: ru(p, self.hi.ln_ref()) })
    }
    /// `sinh x`.
    pub fn sinh(&self) -> MpInterval {
        let p = self.prec();
        MpInterval { lo: rd(p, self.lo.sinh_ref()), hi: ru(p, self.hi.sinh_ref()) }
    }
    /// `cosh x` (even; minimum 1 at 0).
    pub fn cosh(&self) -> MpInterval {
        let p = self.prec();
        let a = self.abs();
        let lo = if a.lo.is_zero() { Float::with_val(p, 1) } else { rd(p, a.lo.cosh_ref()) };
        MpInterval { lo, hi: ru(p, a.hi.cosh_ref()) }
    }
    /// `tanh x`.
    pub fn tanh(&self) -> MpInterval {
        let p = self.prec();
        MpInterval { lo: rd(p, self.lo.tanh_ref()), hi: ru(p, self.hi.tanh_ref()) }
    }
    /// `asinh x`.
    pub fn asinh(&self) -> MpInterval {
        let p = self.prec();
        MpInterval { lo: rd(p, self.lo.asinh_ref()), hi: ru(p, self.hi.asinh_ref()) }
    }
    /// `acosh x` on `x ∩ [1, ∞)`.
    pub fn acosh(&self) -> Option<MpInterval> {
        let p = self.prec();
        if self.hi < 1 {
            return None;
        }
        let lo = if self.lo <= 1 { Float::with_val(p, 0) } else { rd(p, self.lo.acosh_ref()) };
        Some(MpInterval { lo, hi: ru(p, self.hi.acosh_ref()) })
    }
    /// `atanh x` on `x ∩ (−1, 1)`.
    pub fn atanh(&self) -> Option<MpInterval> {
        let p = self.prec();
        if self.hi <= -1 || self.lo >= 1 {
            return None;
        }
        let lo = if self.lo <= -1 {
            Float::with_val(p, rug::float::Special::NegInfinity)
        } else {
            rd(p, self.lo.atanh_ref())
        };
        let hi = if self.hi >= 1 {
            Float::with_val(p, rug::float::Special::Infinity)
        } else {
            ru(p, self.hi.atanh_ref())
        };
        Some(MpInterval { lo, hi })
    }
    /// `acos x` on `x ∩ [−1, 1]` (decreasing).
    pub fn acos(&self) -> Option<MpInterval> {
        let p = self.prec();
        if self.hi < -1 || self.lo > 1 {
            return None;
        }
        let one = Float::with_val(p, 1);
        let mone = Float::with_val(p, -1);
        let a = if self.lo < -1 { mone } else { self.lo.clone() };
        let b = if self.hi > 1 { one } else { self.hi.clone() };
        Some(MpInterval { lo: rd(p, b.acos_ref()), hi: ru(p, a.acos_ref()) })
    }
    /// Mean-value enclosure `f(m) ± r` (Lipschitz constant 1), clipped to `[−1, 1]`.
    fn trig(&self, cos: bool) -> MpInterval {
        let p = self.prec();
        if !self.lo.is_finite() || !self.hi.is_finite() {
            return MpInterval::from_f64_pair(p, -1.0, 1.0);
        }
        let m = rd(p, &self.lo + &self.hi) / 2u32; // division by 2 is exact
        let m = if m < self.lo { self.lo.clone() } else if m > self.hi { self.hi.clone() } else { m };
        let r1 = ru(p, &self.hi - &m);
        let r2 = ru(p, &m - &self.lo);
        let r = if r1 >= r2 { r1 } else { r2 };
        let (flo, fhi) = if cos {
            (rd(p, m.cos_ref()), ru(p, m.cos_ref()))
        } else {
            (rd(p, m.sin_ref()), ru(p, m.sin_ref()))
        };
        let mut lo = rd(p, &flo - &r);
        let mut hi = ru(p, &fhi + &r);
        if lo < -1 {
            lo = Float::with_val(p, -1);
        }
        if hi > 1 {
            hi = Float::with_val(p, 1);
        }
        MpInterval { lo, hi }
    }
    /// `cos x`.
    pub fn cos(&self) -> MpInterval {
        self.trig(true)
    }
    /// `sin x`.
    pub fn sin(&self) -> MpInterval {
        self.trig(false)
    }
}

impl Neg for &MpInterval {
    type Output = MpInterval;
    fn neg(self) -> MpInterval {
        MpInterval { lo: -self.hi.clone(), hi: -self.lo.clone() }
    }
}
impl Neg for MpInterval {
    type Output = MpInterval;
    fn neg(self) -> MpInterval {
        MpInterval { lo: -self.hi, hi: -self.lo }
    }
}
impl Add for &MpInterval {
    type Output = MpInterval;
    fn add(self, o: &MpInterval) -> MpInterval {
        let p = self.prec2(o);
        MpInterval { lo: rd(p, &self.lo + &o.lo), hi: ru(p, &self.hi + &o.hi) }.fix()
    }
}
impl Sub for &MpInterval {
    type Output = MpInterval;
    fn sub(self, o: &MpInterval) -> MpInterval {
        let p = self.prec2(o);
        MpInterval { lo: rd(p, &self.lo - &o.hi), hi: ru(p, &self.hi - &o.lo) }.fix()
    }
}
/// The hull of `f(x, y, ·)` rounded down and up over the four endpoint pairs of `a` and `b`
/// (interval product and quotient: `f` is monotone in each argument on the intervals it is
/// used on); `[−∞, +∞]` if an endpoint value is NaN.
fn endpoint_hull(p: u32, a: &MpInterval, b: &MpInterval, f: impl Fn(&Float, &Float, Round) -> Float) -> MpInterval {
    let ends = [(&a.lo, &b.lo), (&a.lo, &b.hi), (&a.hi, &b.lo), (&a.hi, &b.hi)];
    let mut lo: Option<Float> = None;
    let mut hi: Option<Float> = None;
    for (x, y) in ends {
        let l = f(x, y, Round::Down);
        let h = f(x, y, Round::Up);
        if l.is_nan() || h.is_nan() {
            return MpInterval::whole(p);
        }
        lo = Some(match lo {
            Some(c) if c <= l => c,
            _ => l,
        });
        hi = Some(match hi {
            Some(c) if c >= h => c,
            _ => h,
        });
    }
    match (lo, hi) {
        (Some(lo), Some(hi)) => MpInterval { lo, hi },
        _ => MpInterval::whole(p),
    }
}

impl Mul for &MpInterval {
    type Output = MpInterval;
    fn mul(self, o: &MpInterval) -> MpInterval {
        let p = self.prec2(o);
        endpoint_hull(p, self, o, |x, y, r| Float::with_val_round(p, x * y, r).0)
    }
}
impl Div for &MpInterval {
    type Output = MpInterval;
    /// `[−∞, +∞]` when the divisor contains 0.
    fn div(self, o: &MpInterval) -> MpInterval {
        let p = self.prec2(o);
        if o.contains_zero() {
            return MpInterval::whole(p);
        }
        endpoint_hull(p, self, o, |x, y, r| Float::with_val_round(p, x / y, r).0)
    }
}
macro_rules! by_value {
    ($tr:ident, $m:ident) => {
        impl $tr for MpInterval {
            type Output = MpInterval;
            fn $m(self, o: MpInterval) -> MpInterval {
                (&self).$m(&o)
            }
        }
        impl $tr<&MpInterval> for MpInterval {
            type Output = MpInterval;
            fn $m(self, o: &MpInterval) -> MpInterval {
                (&self).$m(o)
            }
        }
        impl $tr<MpInterval> for &MpInterval {
            type Output = MpInterval;
            fn $m(self, o: MpInterval) -> MpInterval {
                self.$m(&o)
            }
        }
    };
}
by_value!(Add, add);
by_value!(Sub, sub);
by_value!(Mul, mul);
by_value!(Div, div);

/// A complex rectangle `re × i·im` of MPFR intervals.
#[derive(Debug, Clone, PartialEq)]
pub struct MpComplex {
    /// Real part.
    pub re: MpInterval,
    /// Imaginary part.
    pub im: MpInterval,
}

impl MpComplex {
    /// The point `re + i·im` of two f64 at `prec` bits.
    pub fn from_f64(prec: u32, re: f64, im: f64) -> MpComplex {
        MpComplex { re: MpInterval::from_f64(prec, re), im: MpInterval::from_f64(prec, im) }
    }
    /// The real point `x`.
    pub fn real(prec: u32, x: f64) -> MpComplex {
        MpComplex::from_f64(prec, x, 0.0)
    }
    /// Complex conjugate.
    pub fn conj(&self) -> MpComplex {
        MpComplex { re: self.re.clone(), im: -&self.im }
    }
    /// `|z|²` (tight per part).
    pub fn norm_sqr(&self) -> MpInterval {
        self.re.sqr() + self.im.sqr()
    }
    /// `a + b`.
    pub fn add(&self, o: &MpComplex) -> MpComplex {
        MpComplex { re: &self.re + &o.re, im: &self.im + &o.im }
    }
    /// `a − b`.
    pub fn sub(&self, o: &MpComplex) -> MpComplex {
        MpComplex { re: &self.re - &o.re, im: &self.im - &o.im }
    }
    /// `a · b`.
    pub fn mul(&self, o: &MpComplex) -> MpComplex {
        MpComplex {
            re: &self.re * &o.re - &self.im * &o.im,
            im: &self.re * &o.im + &self.im * &o.re,
        }
    }
    /// `a / b` as `a·conj(b)/|b|²` (unbounded when the rectangle of `b` meets 0).
    pub fn div(&self, o: &MpComplex) -> MpComplex {
        let n = self.mul(&o.conj());
        let d = o.norm_sqr();
        MpComplex { re: &n.re / &d, im: &n.im / &d }
    }
    /// The nearest-f64 midpoint `[re, im]` and an f64 radius bounding the distance from it to
    /// every point of the rectangle (`+∞` when unbounded). Plain data, so that `exact` needs
    /// no complex type from the layers above it (`hyperbolic::CBall::from_mp` wraps it).
    pub fn enclosing_disk(&self) -> ([f64; 2], f64) {
        let mre = self.re.mid_f64();
        let mim = self.im.mid_f64();
        let p = self.re.prec().max(self.im.prec());
        let dist = |iv: &MpInterval, m: f64| -> f64 {
            if !iv.lo.is_finite() || !iv.hi.is_finite() || !m.is_finite() {
                return f64::INFINITY;
            }
            let a = ru(p, &iv.hi - m);
            let b = ru(p, m - &iv.lo);
            let r = if a >= b { a } else { b };
            r.to_f64_round(Round::Up).max(0.0)
        };
        let rre = dist(&self.re, mre);
        let rim = dist(&self.im, mim);
        let rad = (rre + rim) * (1.0 + 4.0 * U);
        ([mre, mim], rad)
    }
}
