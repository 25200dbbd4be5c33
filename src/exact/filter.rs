//! Stage 1 of every predicate: plain f64 evaluation with a *semi-static* error bound.
//!
//! Each filter evaluates the determinant in f64 in a fixed order, computes a bound `B` on the
//! absolute error of that evaluation from magnitudes already at hand (the "permanent": the
//! same polynomial with every term replaced by its absolute value), and returns the sign only
//! if `|det| > B`. Otherwise it returns `None` and the caller runs the exact stage. The bound is
//! *semi-static*: its constant is fixed at compile time, its scale comes from the input, so it
//! is valid for every input (no a-priori coordinate bound, unlike a purely static filter).
//!
//! Error model (IEEE 754 binary64, round to nearest, `u = 2^-53`, `μ = 2^-1074`): for a
//! product `fl(x·y) = x·y(1+δ) + η` with `|δ| <= u`, `|η| <= μ/2` (η only when the result is
//! subnormal); sums and differences have `η = 0`. The relative constants are Shewchuk's
//! (1997, §4.3: `(3+16u)u`, `(7+56u)u`, `(10+96u)u` for orient2d, orient3d, incircle), each
//! multiplied by `(1 + 8u)` to absorb the one extra rounding of adding the underflow term
//! below. The absolute *underflow* term is our addition (Shewchuk's predicates ignore
//! underflow): an η of a product inside a minor is multiplied by the remaining factor, so the
//! term is `c·μ·(Σ |remaining factors| + 2)`, derived in each function's doc, and implemented
//! with normal numbers ([`TINY`] `= 2^-1020`, [`MINOR_UNIT`] `= 2^-1000`) instead of `cμ`.
//!
//! Overflow needs no term: every intermediate's magnitude is dominated by the permanent, so an
//! overflow makes the bound `inf` or `NaN` and the filter declines. Non-finite inputs likewise
//! always make the filter decline (any `inf` reaches the permanent as `inf` or `NaN`).
use super::Sign;

/// Unit roundoff `u = 2^-53`.
pub const U: f64 = 1.1102230246251565e-16;
/// Smallest positive subnormal `μ = 2^-1074`.
pub const MU: f64 = 5e-324;
/// `2^-1020`, a *normal* number used for the constant part of the underflow terms instead of
/// the required few `μ` (a larger term keeps the bound valid). Arithmetic with subnormal
/// operands or results costs ~100 cycles on common x86 cores, so no subnormal constant appears
/// on the fast path; the price is that a filter also declines when `|det| <= 2^-1020`, i.e.
/// only for inputs whose coordinate differences are around `1e-100` or smaller, where the
/// exact stage is cheap after its power-of-two rescaling.
pub const TINY: f64 = 8.900295434028806e-308;

/// `2^-1000`, added to each minor's absolute sum in the orient3d and incircle permanents
/// (`P' = Σ (|p_i| + |q_i| + 2^-1000)·w_i`, `w_i` = `|·dz|` resp. the lift). Then the relative
/// term `A·P'` contains `A·2^-1000·Σw_i >= 2^-1051·Σw_i` (after roundings), far above the at most
/// `2μ·Σw_i` that underflow inside the minors (and lifts) can cost; the constant part of the
/// underflow error (at most `3.5μ`) is covered by adding [`TINY`]. Costs four additions, no
/// multiplication, on the fast path.
pub const MINOR_UNIT: f64 = 9.332636185032189e-302;

/// Relative error constant of the orient2d filter: `(3 + 16u)u · (1 + 8u)`.
pub const ORIENT2D_A: f64 = (3.0 + 16.0 * U) * U * (1.0 + 8.0 * U);
/// Relative error constant of the orient3d filter: `(7 + 56u)u · (1 + 8u)`.
pub const ORIENT3D_A: f64 = (7.0 + 56.0 * U) * U * (1.0 + 8.0 * U);
/// Relative error constant of the incircle filter: `(10 + 96u)u · (1 + 8u)`.
pub const INCIRCLE_A: f64 = (10.0 + 96.0 * U) * U * (1.0 + 8.0 * U);

/// Stage-B constants (used by the exact stages): if `d̃` are the rounded coordinate
/// differences, `|det(exact differences) − det(d̃)| <= k·u(1 + O(u))·P̃` for a predicate of
/// degree `k`, `P̃` the permanent of the `d̃`. With margin for the computed permanent and the
/// rounding of the product: `(k + 64u)u(1 + 8u)`.
pub const ORIENT2D_B: f64 = (2.0 + 64.0 * U) * U * (1.0 + 8.0 * U);
/// See [`ORIENT2D_B`], degree 3.
pub const ORIENT3D_B: f64 = (3.0 + 64.0 * U) * U * (1.0 + 8.0 * U);
/// See [`ORIENT2D_B`], degree 4.
pub const INCIRCLE_B: f64 = (4.0 + 64.0 * U) * U * (1.0 + 8.0 * U);

/// Stage-C constants (used by the exact stages), multiplying `u²·P̃`: the determinant of
/// the exact differences `h + t` (heads `h`, tails `|t| <= u|h|`) equals `B + F + R` with `B` the
/// exact determinant of the heads, `F` the first-order tail terms and `|R| <= C(k,2)u²(1+u)^k P̃`;
/// evaluating `F` in f64 through at most `r` roundings errs by at most `r·u·k·u·P̃`. Orient2d
/// (`k = 2`, `r = 3`): `7u²`, orient3d (`k = 3`, `r = 7`): `24u²`, incircle (`k = 4`, `r = 10`):
/// `47u²`; rounded up with margin for the computed permanent and the final rounding.
pub const ORIENT2D_C: f64 = 12.0 * U * U;
/// See [`ORIENT2D_C`].
pub const ORIENT3D_C: f64 = 36.0 * U * U;
/// See [`ORIENT2D_C`].
pub const INCIRCLE_C: f64 = 64.0 * U * U;

/// Stage C test shared by the exact stages: with `b` the exact expansion of the
/// determinant of the heads, `f` the f64 first-order tail sum and `c_perm = C·P̃` from the
/// constants above, returns the sign of the exact determinant if
/// `|fl(est(b) + f)| > (1+2u)(2(n+1)u Σ|b_i| + c_perm) + TINY`, else `None`.
#[inline]
pub fn stage_c(b: &[f64], f: f64, c_perm: f64) -> Option<Sign> {
    let mut est = 0.0;
    let mut babs = 0.0;
    for &x in b {
        est += x;
        babs += x.abs();
    }
    let n = b.len() as f64;
    let bound = (1.0 + 2.0 * U) * (2.0 * (n + 1.0) * U * babs + c_perm) + TINY;
    decide(est + f, bound)
}

/// `Some(sign(det))` if `|det| > bound`, else `None`; one predictable branch (taken for
/// either sign), the sign itself computed without branching.
#[inline(always)]
fn decide(det: f64, bound: f64) -> Option<Sign> {
    if det.abs() > bound {
        Some(if det > 0.0 { Sign::Positive } else { Sign::Negative })
    } else {
        None
    }
}

/// Filter for `det = (ax−cx)(by−cy) − (ay−cy)(bx−cx)`.
///
/// With `l = fl((ax−cx)(by−cy))`, `r = fl((ay−cy)(bx−cx))`: decides if
/// `|fl(l − r)| > ORIENT2D_A·|fl(l + r)| + TINY`. Using `|l + r|` instead of `|l| + |r|` (Ozaki et
/// al. 2016) is valid: if `l` and `r` are nonzero with opposite signs, the exact products have
/// those same signs (rounding a difference or a product preserves its sign unless it
/// underflows to 0), so `sign(l − r)` is already exact; otherwise `|l + r| = |l| + |r|` and
/// Shewchuk's bound applies. Underflow: two products, `|η| <= μ/2` each, total `<= μ`;
/// `TINY = 2^-1020` covers it together with the rounding of the bound itself.
#[inline(always)]
pub fn orient2d(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> Option<Sign> {
    let l = (a[0] - c[0]) * (b[1] - c[1]);
    let r = (a[1] - c[1]) * (b[0] - c[0]);
    let det = l - r;
    let bound = ORIENT2D_A * (l + r).abs() + TINY;
    decide(det, bound)
}

/// Filter for the orient3d determinant (see [`fn@super::orient3d`]), evaluated as
/// `adz(bdx·cdy − cdx·bdy) + bdz(cdx·ady − adx·cdy) + cdz(adx·bdy − bdx·ady)` with
/// `adx = ax − dx` etc.
///
/// Bound: `ORIENT3D_A·P' + TINY` with the enlarged permanent
/// `P' = (|bdx·cdy| + |cdx·bdy| + E)|adz| + (|cdx·ady| + |adx·cdy| + E)|bdz| + (|adx·bdy| + |bdx·ady| + E)|cdz|`,
/// `E =` [`MINOR_UNIT`] `= 2^-1000`. Underflow: each minor carries `<= μ` absolute error,
/// multiplied by `|adz|` etc., plus `μ/2` per outer product: at most `(1+4u)(μ Σ|·dz| + 1.5μ)`,
/// covered by `ORIENT3D_A·E·Σ|·dz|` and `TINY`.
#[inline(always)]
pub fn orient3d(a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3]) -> Option<Sign> {
    let adx = a[0] - d[0];
    let bdx = b[0] - d[0];
    let cdx = c[0] - d[0];
    let ady = a[1] - d[1];
    let bdy = b[1] - d[1];
    let cdy = c[1] - d[1];
    let adz = a[2] - d[2];
    let bdz = b[2] - d[2];
    let cdz = c[2] - d[2];

    let bdxcdy = bdx * cdy;
    let cdxbdy = cdx * bdy;
    let cdxady = cdx * ady;
    let adxcdy = adx * cdy;
    let adxbdy = adx * bdy;
    let bdxady = bdx * ady;

    let det = adz * (bdxcdy - cdxbdy) + bdz * (cdxady - adxcdy) + cdz * (adxbdy - bdxady);
    let (az, bz, cz) = (adz.abs(), bdz.abs(), cdz.abs());
    let perm = (bdxcdy.abs() + cdxbdy.abs() + MINOR_UNIT) * az
        + (cdxady.abs() + adxcdy.abs() + MINOR_UNIT) * bz
        + (adxbdy.abs() + bdxady.abs() + MINOR_UNIT) * cz;
    let bound = ORIENT3D_A * perm + TINY;
    decide(det, bound)
}

/// Filter for the incircle determinant (see [`fn@super::incircle`]), evaluated as
/// `alift(bdx·cdy − cdx·bdy) + blift(cdx·ady − adx·cdy) + clift(adx·bdy − bdx·ady)` with
/// `adx = ax − dx`, `alift = adx² + ady²` etc.
///
/// Bound: `INCIRCLE_A·P' + TINY` with the enlarged permanent
/// `P' = (|bdx·cdy| + |cdx·bdy| + E)alift + (|cdx·ady| + |adx·cdy| + E)blift + (|adx·bdy| + |bdx·ady| + E)clift`,
/// `E =` [`MINOR_UNIT`] `= 2^-1000`. Underflow: a minor's `<= μ` error is multiplied by a lift,
/// a lift's `<= μ` error by a minor `|m1| <= |bdx·cdy| + |cdx·bdy| <= (blift + clift)/2`
/// (AM–GM), so the total is at most about `2μ Σ lift + 1.5μ`, covered by `INCIRCLE_A·E·Σ lift`
/// and `TINY`.
#[inline(always)]
pub fn incircle(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> Option<Sign> {
    let (det, bound) = incircle_det_bound(a, b, c, d);
    decide(det, bound)
}

/// The f64 incircle determinant and its error bound (the two numbers [`fn@incircle`] compares),
/// for callers that branch on them directly.
#[inline(always)]
pub fn incircle_det_bound(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> (f64, f64) {
    let adx = a[0] - d[0];
    let bdx = b[0] - d[0];
    let cdx = c[0] - d[0];
    let ady = a[1] - d[1];
    let bdy = b[1] - d[1];
    let cdy = c[1] - d[1];

    let bdxcdy = bdx * cdy;
    let cdxbdy = cdx * bdy;
    let alift = adx * adx + ady * ady;
    let cdxady = cdx * ady;
    let adxcdy = adx * cdy;
    let blift = bdx * bdx + bdy * bdy;
    let adxbdy = adx * bdy;
    let bdxady = bdx * ady;
    let clift = cdx * cdx + cdy * cdy;

    let det = alift * (bdxcdy - cdxbdy) + blift * (cdxady - adxcdy) + clift * (adxbdy - bdxady);
    let perm = (bdxcdy.abs() + cdxbdy.abs() + MINOR_UNIT) * alift
        + (cdxady.abs() + adxcdy.abs() + MINOR_UNIT) * blift
        + (adxbdy.abs() + bdxady.abs() + MINOR_UNIT) * clift;
    (det, INCIRCLE_A * perm + TINY)
}

/// Filter for `Σ a_i·b_i` evaluated as `fl(…fl(fl(a_0 b_0) + fl(a_1 b_1)) + …)`.
///
/// Bound: `2(n+2)u·M + (n+1)·TINY` with `M = fl(Σ |fl(a_i b_i)|)`: products contribute `u|a_i b_i| + μ/2`
/// each, recursive summation `γ_{n−1} Σ|p_i|`; valid for `n <= 2^40`.
#[inline]
pub fn sum_of_products(pairs: &[(f64, f64)]) -> Option<Sign> {
    let n = pairs.len();
    if n > (1usize << 40) {
        return None;
    }
    let mut s = 0.0f64;
    let mut m = 0.0f64;
    for &(a, b) in pairs {
        let p = a * b;
        s += p;
        m += p.abs();
    }
    let nf = n as f64;
    let bound = 2.0 * (nf + 2.0) * U * m + (nf + 1.0) * TINY;
    decide(s, bound)
}

/// Filter for `a·b − c·d`: decides if `|fl(fl(ab) − fl(cd))| > 2u(|fl(ab)| + |fl(cd)|) + TINY`
/// (the exact error is at most `u(|ab| + |cd|) + μ`).
#[inline(always)]
pub fn det2(a: f64, b: f64, c: f64, d: f64) -> Option<Sign> {
    let p = a * b;
    let q = c * d;
    let det = p - q;
    let bound = 2.0 * U * (p.abs() + q.abs()) + TINY;
    decide(det, bound)
}

/// Filter for `x² + y² − 1`: with `t = fl(fl(x²) + fl(y²))`, decides if
/// `|fl(t − 1)| > 4u·t + TINY` (exact error of `t` is at most `2u(x² + y²) + μ`, and the final
/// subtraction preserves the sign).
#[inline(always)]
pub fn norm2_minus_one(x: f64, y: f64) -> Option<Sign> {
    let t = x * x + y * y;
    let s = t - 1.0;
    let bound = 4.0 * U * t + TINY;
    decide(s, bound)
}

/// Filter for `Σ t_i` (recursive summation): decides if `|s| > 2nu·fl(Σ|t_i|)`, valid for
/// `n <= 2^40` (the exact error is at most `γ_{n−1} Σ|t_i|`; sums never underflow).
#[inline]
pub fn sum(terms: &[f64]) -> Option<Sign> {
    let n = terms.len();
    if n > (1usize << 40) {
        return None;
    }
    let mut s = 0.0f64;
    let mut m = 0.0f64;
    for &t in terms {
        s += t;
        m += t.abs();
    }
    let bound = 2.0 * (n as f64 + 1.0) * U * m;
    decide(s, bound)
}
