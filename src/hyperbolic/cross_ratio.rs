//! The complex cross ratio (Def. 4.7), plain and certified.
//!
//! **Convention** (Def. 4.7): `(z1, z2, z3, z4) := (z1 − z3)/(z1 − z4) : (z2 − z3)/(z2 − z4)
//! = (z1 − z3)(z2 − z4) / ((z1 − z4)(z2 − z3))`. Equivalently it is `T(z1)` for the Möbius
//! map `T` with `T(z2) = 1`, `T(z3) = 0`, `T(z4) = ∞`; it is invariant under every Möbius
//! map. Points of the extended plane are handled in homogeneous coordinates
//! (`z ↦ [z : 1]`, `∞ ↦ [1 : 0]`, and `z_i − z_j` becomes `[z_i, z_j] = x_i y_j − x_j y_i`),
//! which gives the usual limits (e.g. `(∞, z2, z3, z4) = (z2 − z4)/(z2 − z3)`). The value is
//! `∞` when a denominator factor vanishes (`z1 = z4` or `z2 = z3`), and undefined (`0/0`)
//! when a numerator and a denominator factor both vanish (three equal points).
// Negated comparisons (`!(x > 0.0)`) are deliberate: they also reject NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
use super::complex::{CBall, Point, C64};
use super::mobius::{Mobius, MobiusError};
use crate::exact::mpfr::{MpComplex, PRECISIONS};
use crate::exact::Stage;
use thiserror::Error;

/// Errors of the cross ratio.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CrossRatioError {
    /// `0/0`: a numerator and a denominator factor both vanish (three points coincide).
    #[error("cross ratio undefined: points {i} and {j} coincide and so do points {k} and {l}")]
    Undefined {
        /// Indices of the coinciding numerator pair.
        i: usize,
        /// Second index of the numerator pair.
        j: usize,
        /// Indices of the coinciding denominator pair.
        k: usize,
        /// Second index of the denominator pair.
        l: usize,
    },
    /// A finite input point has a NaN or infinite part.
    #[error("point {index} = {z} is not finite")]
    NonFinite {
        /// Index of the point (0-based).
        index: usize,
        /// The point.
        z: C64,
    },
    /// The requested relative accuracy was not reached at the largest precision (the value
    /// overflows or underflows f64).
    #[error("cross ratio not resolved to relative accuracy {rel_tol:e} at {bits} bits")]
    NotResolved {
        /// Requested relative accuracy.
        rel_tol: f64,
        /// Largest precision tried.
        bits: u32,
    },
    /// Building the inverse map failed.
    #[error(transparent)]
    Mobius(#[from] MobiusError),
}

/// A certified cross ratio: `|value − exact| ≤ bound` (with `bound = 0` for the exactly known
/// values 0, 1 and ∞ that come from coinciding points), and the stage that produced it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CertifiedCrossRatio {
    /// The value (`∞` only when exactly infinite).
    pub value: Point,
    /// Rigorous absolute error bound of `value` (0 for `∞`).
    pub bound: f64,
    /// [`Stage::Filter`] (f64 ball arithmetic), [`Stage::Mpfr`]`(bits)`, or [`Stage::Exact`]
    /// (value fixed by coinciding points).
    pub stage: Stage,
}

/// Factor pairs: numerator `[z1,z3]·[z2,z4]`, denominator `[z1,z4]·[z2,z3]` (0-based).
const NUM: [(usize, usize); 2] = [(0, 2), (1, 3)];
const DEN: [(usize, usize); 2] = [(0, 3), (1, 2)];

fn validate(z: &[Point; 4]) -> Result<(), CrossRatioError> {
    for (index, p) in z.iter().enumerate() {
        if let Point::Finite(w) = p {
            if !w.is_finite() {
                return Err(CrossRatioError::NonFinite { index, z: *w });
            }
        }
    }
    // exact zero factors: [z_i, z_j] = 0 iff z_i == z_j (exactly, in f64)
    let num_zero = NUM.iter().find(|(i, j)| z[*i] == z[*j]);
    let den_zero = DEN.iter().find(|(i, j)| z[*i] == z[*j]);
    if let (Some(&(i, j)), Some(&(k, l))) = (num_zero, den_zero) {
        return Err(CrossRatioError::Undefined { i, j, k, l });
    }
    Ok(())
}

/// `[z_i, z_j]` in f64: `z_i − z_j`, `±1` with ∞, `0` for ∞, ∞.
#[inline]
fn bracket(p: Point, q: Point) -> C64 {
    match (p, q) {
        (Point::Finite(a), Point::Finite(b)) => a - b,
        (Point::Infinity, Point::Finite(_)) => C64::ONE,
        (Point::Finite(_), Point::Infinity) => -C64::ONE,
        (Point::Infinity, Point::Infinity) => C64::ZERO,
    }
}

/// `[z_i, z_j]` as a ball (the f64 difference with its rounding error).
#[inline]
fn bracket_ball(p: Point, q: Point) -> CBall {
    match (p, q) {
        (Point::Finite(a), Point::Finite(b)) => CBall::exact(a) - CBall::exact(b),
        _ => CBall::exact(bracket(p, q)),
    }
}

/// The cross ratio `(z1, z2, z3, z4)` of Def. 4.7 in plain f64 (see the module
/// documentation for the convention and the cases with ∞).
pub fn cross_ratio(z: [Point; 4]) -> Result<Point, CrossRatioError> {
    validate(&z)?;
    let n = bracket(z[0], z[2]) * bracket(z[1], z[3]);
    let d = bracket(z[0], z[3]) * bracket(z[1], z[2]);
    Ok(Point::from_homogeneous(n, d))
}

/// The cross ratio of four finite points in plain f64 (no checks; non-finite when
/// `z1 = z4` or `z2 = z3`).
#[inline]
pub fn cross_ratio_c64(z1: C64, z2: C64, z3: C64, z4: C64) -> C64 {
    ((z1 - z3) * (z2 - z4)) / ((z1 - z4) * (z2 - z3))
}

/// The cross ratio as an f64 ball (rigorous enclosure of the exact cross ratio of the f64
/// inputs), or `None` when the value is exactly `∞` or the denominator ball meets 0.
pub fn cross_ratio_ball(z: [Point; 4]) -> Result<Option<CBall>, CrossRatioError> {
    validate(&z)?;
    if DEN.iter().any(|(i, j)| z[*i] == z[*j]) {
        return Ok(None);
    }
    Ok(ball_unchecked(&z))
}

#[inline]
fn ball_unchecked(z: &[Point; 4]) -> Option<CBall> {
    let n = bracket_ball(z[0], z[2]) * bracket_ball(z[1], z[3]);
    let d = bracket_ball(z[0], z[3]) * bracket_ball(z[1], z[2]);
    let q = n / d;
    if q.is_finite() { Some(q) } else { None }
}

fn mp_bracket(prec: u32, p: Point, q: Point) -> MpComplex {
    match (p, q) {
        (Point::Finite(a), Point::Finite(b)) => {
            MpComplex::from_f64(prec, a.re, a.im).sub(&MpComplex::from_f64(prec, b.re, b.im))
        }
        _ => {
            let v = bracket(p, q);
            MpComplex::from_f64(prec, v.re, v.im)
        }
    }
}

/// The cross ratio with a rigorous error bound and relative accuracy `rel_tol`.
///
/// Evaluates in f64 ball arithmetic first; when the radius exceeds `rel_tol·|value|`,
/// re-evaluates in MPFR rectangle arithmetic at 64, 128, …, 2048 bits until it does.
/// `rel_tol` is clamped to at least `4ε` (the result is an f64). Coinciding points give the
/// exact values `0` or `∞` ([`Stage::Exact`]).
///
/// Each factor is a single difference of input points (exact when they are close, by
/// Sterbenz's lemma), so the f64 ball is already within a few ulps relative for finite,
/// moderately sized input, and `rel_tol ≥ 1e-13` is met by the filter. The MPFR stage is
/// reached when `rel_tol` is tighter than that (down to `4ε`: the correctly rounded value up
/// to the final rounding), or when the f64 products overflow or underflow (coordinates
/// beyond about `1e±75`).
#[inline]
pub fn cross_ratio_certified(z: [Point; 4], rel_tol: f64) -> Result<CertifiedCrossRatio, CrossRatioError> {
    let rel_tol = if rel_tol.is_finite() { rel_tol.max(4.0 * f64::EPSILON) } else { 4.0 * f64::EPSILON };
    if let [Point::Finite(z1), Point::Finite(z2), Point::Finite(z3), Point::Finite(z4)] = z {
        if let Some(r) = fast_relative(z1, z2, z3, z4, rel_tol) {
            return Ok(r);
        }
    }
    certified_slow(z, rel_tol)
}

/// [`cross_ratio_certified`] for four finite points.
#[inline]
pub fn cross_ratio_certified_c64(z1: C64, z2: C64, z3: C64, z4: C64, rel_tol: f64) -> Result<CertifiedCrossRatio, CrossRatioError> {
    let rel_tol = if rel_tol.is_finite() { rel_tol.max(4.0 * f64::EPSILON) } else { 4.0 * f64::EPSILON };
    if let Some(r) = fast_relative(z1, z2, z3, z4, rel_tol) {
        return Ok(r);
    }
    certified_slow([Point::Finite(z1), Point::Finite(z2), Point::Finite(z3), Point::Finite(z4)], rel_tol)
}

#[cold]
fn certified_slow(z: [Point; 4], rel_tol: f64) -> Result<CertifiedCrossRatio, CrossRatioError> {
    validate(&z)?;
    if DEN.iter().any(|(i, j)| z[*i] == z[*j]) {
        return Ok(CertifiedCrossRatio { value: Point::Infinity, bound: 0.0, stage: Stage::Exact });
    }
    if NUM.iter().any(|(i, j)| z[*i] == z[*j]) {
        return Ok(CertifiedCrossRatio { value: Point::Finite(C64::ZERO), bound: 0.0, stage: Stage::Exact });
    }
    if let Some(b) = ball_unchecked(&z) {
        if b.relative_radius_at_most(rel_tol) {
            return Ok(CertifiedCrossRatio { value: Point::Finite(b.mid), bound: b.rad, stage: Stage::Filter });
        }
    }
    for &p in PRECISIONS.iter() {
        let n = mp_bracket(p, z[0], z[2]).mul(&mp_bracket(p, z[1], z[3]));
        let d = mp_bracket(p, z[0], z[3]).mul(&mp_bracket(p, z[1], z[2]));
        let b = CBall::from_mp(&n.div(&d));
        if b.relative_radius_at_most(rel_tol) {
            return Ok(CertifiedCrossRatio { value: Point::Finite(b.mid), bound: b.rad, stage: Stage::Mpfr(p) });
        }
    }
    Err(CrossRatioError::NotResolved { rel_tol, bits: PRECISIONS[PRECISIONS.len() - 1] })
}

/// Fast f64 path for four finite points whose numerator `n = (z1−z3)(z2−z4)` and denominator
/// `m = (z1−z4)(z2−z3)` have `|n|², |m|² ∈ [2^-900, 2^900]` (so nothing under- or overflows
/// beyond absolute errors of `2^-1074`, negligible against `|n|, |m| ≥ 2^-450`). Each
/// difference is correctly rounded (relative error ≤ u; exact when subnormal), each complex
/// product adds ≤ 2γ₂ and the quotient `n·m̄·(1/|m|²)` ≤ 8u relative, so
/// `|q̃ − Q| ≤ 21u·|q̃|`; the radius is `24u·l1(q̃)`.
#[inline]
fn fast_relative(z1: C64, z2: C64, z3: C64, z4: C64, rel_tol: f64) -> Option<CertifiedCrossRatio> {
    const LO: f64 = 1.0 / (1u128 << 100) as f64 / (1u128 << 100) as f64 / (1u128 << 100) as f64
        / (1u128 << 100) as f64 / (1u128 << 100) as f64 / (1u128 << 100) as f64
        / (1u128 << 100) as f64 / (1u128 << 100) as f64 / (1u128 << 100) as f64;
    const HI: f64 = 1.0 / LO;
    const U: f64 = f64::EPSILON / 2.0;
    let n = (z1 - z3) * (z2 - z4);
    let m = (z1 - z4) * (z2 - z3);
    let nn = n.norm_sqr();
    let mm = m.norm_sqr();
    if !((LO..=HI).contains(&nn) && (LO..=HI).contains(&mm)) {
        return None;
    }
    let q = (n * m.conj()).scale(1.0 / mm);
    let l1 = q.l1();
    let rad = 24.0 * U * l1;
    // rad ≤ rel_tol·linf(q) holds automatically when rel_tol ≥ 48u (l1 ≤ 2·linf)
    if rel_tol >= 48.0 * U || rad <= rel_tol * q.linf() {
        Some(CertifiedCrossRatio { value: Point::Finite(q), bound: rad, stage: Stage::Filter })
    } else {
        None
    }
}

/// The point `z1` with `(z1, z2, z3, z4) = eta`: `z1 = T^{-1}(η)` for the Möbius map `T`
/// sending `(z3, z2, z4)` to `(0, 1, ∞)`. This recovers a point from its cross-ratio
/// representation `[t(v), η(v)]` (§4.4, map representation).
pub fn point_from_cross_ratio(eta: Point, z2: Point, z3: Point, z4: Point) -> Result<Point, CrossRatioError> {
    let t = Mobius::to_zero_one_infinity([z3, z2, z4], "reference")?;
    Ok(t.inverse().apply(eta))
}
