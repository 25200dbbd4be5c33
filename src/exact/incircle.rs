//! The in-circle predicate.
use super::expansion::{self as ex, diff_expansion, minor2, mul_expansions};
use super::{big, filter, Sign, Stage};

// Exactness range of the expansion stage (see `expansion::normalize_exponents`), degree 4:
// 4(52 − LO) <= 1022 needs LO >= −203; intermediates < 2^(4HI+12) < 2^1023 needs HI <= 252.
const LO4: i32 = -200;
const HI4: i32 = 240;

/// Position of `d` relative to the circle through `a, b, c`: the sign of
///
/// ```text
/// | ax−dx  ay−dy  (ax−dx)²+(ay−dy)² |
/// | bx−dx  by−dy  (bx−dx)²+(by−dy)² |
/// | cx−dx  cy−dy  (cx−dx)²+(cy−dy)² |
/// ```
///
/// For `a, b, c` in counter-clockwise order: `Positive` iff `d` lies strictly inside the
/// circle, `Negative` iff strictly outside, `Zero` iff the four points are exactly cocircular.
/// For clockwise `a, b, c` the sign is reversed. If `a, b, c` are collinear the "circle" is
/// their line: `Zero` when `d` is on it (always, if two of `a, b, c` coincide). Exact for all
/// finite input.
///
/// Stage 1 ([`filter::incircle`]) accepts the f64 value when
/// `|det| > (10+96u)u(1+8u)·P' + 2^-1020`, `P'` the permanent with each minor's absolute sum
/// enlarged by `2^-1000` to cover underflow (`u = 2^-53`). Otherwise the exact stage decides:
/// the exact determinant of the rounded differences with a `(4+64u)u(1+8u)·P` bound (stage B),
/// a first-order tail correction with a `64u²·P` bound (stage C), then the full expansion
/// (stage D), or big integers for extreme exponent ranges. Non-finite input returns
/// `Sign::Zero` (see [`incircle_checked`]).
#[inline]
pub fn incircle(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> Sign {
    // Branch on `det` against `±bound` directly (not on `filter::incircle`'s `Option`): LLVM
    // keeps these as branches, and that form streams 10^6 inputs from memory about 1.6× faster
    // than the branch-free sign select it makes of the `Option` (measured, see the README's
    // predicates benchmark).
    let (det, bound) = filter::incircle_det_bound(a, b, c, d);
    if det > bound {
        Sign::Positive
    } else if -det > bound {
        Sign::Negative
    } else {
        incircle_fallback(a[0], a[1], b[0], b[1], c[0], c[1], d[0], d[1])
    }
}

/// Out-of-line exact stage of [`incircle`]. Scalar arguments travel in registers, so the
/// inlined filter never spills its inputs to the stack to prepare this rare call (measured:
/// the spill made streaming 10^6 inputs from memory up to 1.6× slower).
#[cold]
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn incircle_fallback(ax: f64, ay: f64, bx: f64, by: f64, cx: f64, cy: f64, dx: f64, dy: f64) -> Sign {
    incircle_exact([ax, ay], [bx, by], [cx, cy], [dx, dy]).unwrap_or(Sign::Zero)
}

/// [`incircle`] that also reports which stage decided. Non-finite input: `(Zero, Exact)`.
#[inline]
pub fn incircle_staged(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> (Sign, Stage) {
    match filter::incircle(a, b, c, d) {
        Some(s) => (s, Stage::Filter),
        None => (incircle_exact(a, b, c, d).unwrap_or(Sign::Zero), Stage::Exact),
    }
}

/// [`incircle`], or `None` if a coordinate is NaN or infinite.
#[inline]
pub fn incircle_checked(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> Option<Sign> {
    match filter::incircle(a, b, c, d) {
        Some(s) => Some(s),
        None => incircle_exact(a, b, c, d),
    }
}

/// Exact stage of incircle; `None` for non-finite input.
///
/// After the exact power-of-two rescaling: (B) the determinant of the *rounded* differences,
/// computed exactly as an expansion (at most 96 components), decides if every difference was
/// exact or if it exceeds [`filter::INCIRCLE_B`] times its permanent; otherwise (D) the full
/// expansion with two-component differences (at most 1536 components).
#[cold]
#[inline(never)]
pub(crate) fn incircle_exact(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> Option<Sign> {
    let mut v = [a[0], a[1], b[0], b[1], c[0], c[1], d[0], d[1]];
    if v.iter().any(|x| !x.is_finite()) {
        return None;
    }
    if !ex::normalize_exponents(&mut v, LO4, HI4) {
        return Some(incircle_big(&v));
    }
    let mut h = [[0.0f64; 2]; 3];
    let mut tl = [[0.0f64; 2]; 3];
    let mut exact_diffs = true;
    for p in 0..3 {
        for k in 0..2 {
            let (x, y) = ex::two_diff(v[2 * p + k], v[6 + k]);
            h[p][k] = x;
            tl[p][k] = y;
            exact_diffs &= y == 0.0;
        }
    }
    // det = alift(bdx cdy − cdx bdy) + blift(cdx ady − adx cdy) + clift(adx bdy − bdx ady)
    let terms = [(0usize, 1usize, 2usize), (1, 2, 0), (2, 0, 1)];
    // Stage B.
    let (mut acc_buf, mut tmp_buf) = ([0.0f64; 96], [0.0f64; 96]);
    let (mut acc, mut tmp) = (&mut acc_buf, &mut tmp_buf);
    let mut nacc = 0;
    let mut perm = 0.0;
    for &(i, j, k) in &terms {
        let mut lift = [0.0; 4];
        let nl = ex::two_products(h[i][0], h[i][0], h[i][1], h[i][1], true, &mut lift);
        let mut m = [0.0; 4];
        let nm = ex::two_products(h[j][0], h[k][1], h[k][0], h[j][1], false, &mut m);
        let (mut t, mut sc, mut t2) = ([0.0; 32], [0.0; 8], [0.0; 32]);
        let nt = mul_expansions(&lift[..nl], &m[..nm], &mut t, &mut sc, &mut t2);
        nacc = ex::expansion_sum(&acc[..nacc], &t[..nt], &mut tmp[..]);
        std::mem::swap(&mut acc, &mut tmp);
        let lift_f = h[i][0] * h[i][0] + h[i][1] * h[i][1];
        perm += ((h[j][0] * h[k][1]).abs() + (h[k][0] * h[j][1]).abs()) * lift_f;
    }
    if exact_diffs || ex::abs_lower_bound(&acc[..nacc]) > filter::INCIRCLE_B * perm {
        return Some(ex::sign(&acc[..nacc]));
    }
    // Stage C: first-order tail terms, Σ dl·m + l·dm (l = x² + y², m = x_j y_k − x_k y_j).
    let mut f = 0.0;
    for &(i, j, k) in &terms {
        let l = h[i][0] * h[i][0] + h[i][1] * h[i][1];
        let dl = 2.0 * (h[i][0] * tl[i][0] + h[i][1] * tl[i][1]);
        let m = h[j][0] * h[k][1] - h[k][0] * h[j][1];
        let dm = (tl[j][0] * h[k][1] + h[j][0] * tl[k][1]) - (tl[k][0] * h[j][1] + h[k][0] * tl[j][1]);
        f += dl * m + l * dm;
    }
    if let Some(sc) = filter::stage_c(&acc[..nacc], f, filter::INCIRCLE_C * perm) {
        return Some(sc);
    }
    // Stage D: differences as two-component expansions.
    let mut dd = [[[0.0f64; 2]; 2]; 3];
    let mut nd = [[0usize; 2]; 3];
    for p in 0..3 {
        for k in 0..2 {
            nd[p][k] = diff_expansion(v[2 * p + k], v[6 + k], &mut dd[p][k]);
        }
    }
    let x = |p: usize, k: usize| &dd[p][k][..nd[p][k]];
    let (mut acc_buf, mut tmp_buf) = ([0.0f64; 1536], [0.0f64; 1536]);
    let (mut acc, mut tmp) = (&mut acc_buf, &mut tmp_buf);
    let mut nacc = 0;
    for &(i, j, k) in &terms {
        // lift_i = dx_i² + dy_i²
        let mut lift = [0.0; 16];
        let (mut sx, mut sy, mut s, mut t) = ([0.0; 8], [0.0; 8], [0.0; 8], [0.0; 8]);
        let nx = mul_expansions(x(i, 0), x(i, 0), &mut sx, &mut s, &mut t);
        let ny = mul_expansions(x(i, 1), x(i, 1), &mut sy, &mut s, &mut t);
        let nl = ex::expansion_sum(&sx[..nx], &sy[..ny], &mut lift);
        let mut m = [0.0; 16];
        let nm = minor2(x(j, 0), x(k, 1), x(k, 0), x(j, 1), &mut m);
        let (mut prod, mut sc, mut t2) = ([0.0; 512], [0.0; 32], [0.0; 512]);
        let np = mul_expansions(&lift[..nl], &m[..nm], &mut prod, &mut sc, &mut t2);
        nacc = ex::expansion_sum(&acc[..nacc], &prod[..np], &mut tmp[..]);
        std::mem::swap(&mut acc, &mut tmp);
    }
    Some(ex::sign(&acc[..nacc]))
}

/// Big-integer incircle on (unnormalized) finite coordinates.
fn incircle_big(v: &[f64; 8]) -> Sign {
    let Some(z) = big::scaled(v) else { return Sign::Zero };
    let dlt = |p: usize, k: usize| &z[2 * p + k] - &z[6 + k];
    let (adx, ady) = (dlt(0, 0), dlt(0, 1));
    let (bdx, bdy) = (dlt(1, 0), dlt(1, 1));
    let (cdx, cdy) = (dlt(2, 0), dlt(2, 1));
    let alift = &adx * &adx + &ady * &ady;
    let blift = &bdx * &bdx + &bdy * &bdy;
    let clift = &cdx * &cdx + &cdy * &cdy;
    let det = alift * (&bdx * &cdy - &cdx * &bdy)
        + blift * (&cdx * &ady - &adx * &cdy)
        + clift * (&adx * &bdy - &bdx * &ady);
    big::sign(&det)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn convention_and_cocircular_integers() {
        let (a, b, c) = ([5.0, 0.0], [0.0, 5.0], [-5.0, 0.0]);
        assert_eq!(incircle(a, b, c, [0.0, 0.0]), Sign::Positive);
        assert_eq!(incircle(a, b, c, [6.0, 6.0]), Sign::Negative);
        assert_eq!(incircle_staged(a, b, c, [3.0, -4.0]), (Sign::Zero, Stage::Exact));
        assert_eq!(incircle(b, a, c, [0.0, 0.0]), Sign::Negative);
        assert_eq!(incircle_checked(a, b, c, [f64::NAN, 0.0]), None);
    }
}
