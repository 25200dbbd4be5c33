//! Floating-point expansion arithmetic (Priest; Shewchuk 1997, "Adaptive Precision
//! Floating-Point Arithmetic and Fast Robust Geometric Predicates", §2).
//!
//! An *expansion* is a sum `x = e_0 + e_1 + … + e_{m-1}` of f64 components that is carried
//! unevaluated. All expansions here are stored in a slice in order of **increasing**
//! magnitude, are *nonoverlapping* (Shewchuk's Definition), and have their zero components
//! eliminated; the empty slice is the value 0. The sign of a nonzero expansion is the sign of
//! its last (largest) component ([`sign`]).
//!
//! Every operation in this file is exact — the returned expansion equals the mathematical
//! result — **provided no overflow and no underflow occurs**. Round-to-nearest-even (the
//! IEEE 754 default that Rust uses) is assumed, as in Shewchuk's theorems 13 and 19.
//! [`normalize_exponents`] brings the inputs of a polynomial predicate into a range where that
//! proviso is provably met (see its documentation); inputs that cannot be brought there are
//! handled by the big-integer stage in [`super`].

/// `2^27 + 1`, Dekker's splitting constant for 53-bit significands.
pub const SPLITTER: f64 = 134_217_729.0;

/// `(x, y)` with `x = fl(a + b)` and `x + y = a + b` exactly (Knuth's branch-free TwoSum).
/// Exact whenever `a + b` does not overflow (also for subnormal values).
#[inline(always)]
pub fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let x = a + b;
    let bv = x - a;
    let av = x - bv;
    let br = b - bv;
    let ar = a - av;
    (x, ar + br)
}

/// `(x, y)` with `x = fl(a + b)`, `x + y = a + b`; requires `|a| >= |b|` (or `a == 0`).
#[inline(always)]
pub fn fast_two_sum(a: f64, b: f64) -> (f64, f64) {
    let x = a + b;
    let bv = x - a;
    (x, b - bv)
}

/// `(x, y)` with `x = fl(a - b)` and `x + y = a - b` exactly.
#[inline(always)]
pub fn two_diff(a: f64, b: f64) -> (f64, f64) {
    let x = a - b;
    let bv = a - x;
    let av = x + bv;
    let br = bv - b;
    let ar = a - av;
    (x, ar + br)
}

/// Dekker's split: `a = hi + lo` with `hi`, `lo` having at most 26 significant bits each.
/// Requires `|a| < 2^996` (no overflow in `SPLITTER * a`).
#[inline(always)]
pub fn split(a: f64) -> (f64, f64) {
    let c = SPLITTER * a;
    let big = c - a;
    let hi = c - big;
    (hi, a - hi)
}

/// `(x, y)` with `x = fl(a·b)` and `x + y = a·b` exactly (no overflow, no underflow).
/// Uses a fused multiply-add where the target has one, Dekker's algorithm otherwise.
#[inline(always)]
pub fn two_product(a: f64, b: f64) -> (f64, f64) {
    let x = a * b;
    #[cfg(target_feature = "fma")]
    {
        (x, a.mul_add(b, -x))
    }
    #[cfg(not(target_feature = "fma"))]
    {
        let (ahi, alo) = split(a);
        let (bhi, blo) = split(b);
        two_product_presplit(a, b, x, ahi, alo, bhi, blo)
    }
}

#[cfg(not(target_feature = "fma"))]
#[inline(always)]
fn two_product_presplit(_a: f64, _b: f64, x: f64, ahi: f64, alo: f64, bhi: f64, blo: f64) -> (f64, f64) {
    let err1 = x - ahi * bhi;
    let err2 = err1 - alo * bhi;
    let err3 = err2 - ahi * blo;
    (x, alo * blo - err3)
}

/// The exact pair `x + y` (`x` the rounded value, `y` its error) as an expansion of at most
/// two components, zeros dropped, written to `h`; returns the length.
#[inline(always)]
fn store_pair(x: f64, y: f64, h: &mut [f64; 2]) -> usize {
    if y != 0.0 {
        h[0] = y;
        h[1] = x;
        2
    } else if x != 0.0 {
        h[0] = x;
        1
    } else {
        0
    }
}

/// `a − b` as an expansion of at most two components, written to `h`; returns the length.
#[inline(always)]
pub fn diff_expansion(a: f64, b: f64, h: &mut [f64; 2]) -> usize {
    let (x, y) = two_diff(a, b);
    store_pair(x, y, h)
}

/// Append `v` to `h[..n]` unless it is zero. Branch-free: `h[*n]` is always written, which is
/// in bounds because every caller writes at most one value per input component consumed and
/// sizes `h` for the worst case.
#[inline(always)]
fn push(h: &mut [f64], n: &mut usize, v: f64) {
    h[*n] = v;
    *n += (v != 0.0) as usize;
}

/// `h = e + b` (Shewchuk's GROW-EXPANSION with zero elimination). `h.len() >= e.len() + 1`.
/// Returns the length of `h`.
pub fn grow_expansion(e: &[f64], b: f64, h: &mut [f64]) -> usize {
    let h = &mut h[..e.len() + 1];
    let mut q = b;
    let mut n = 0;
    for &ei in e {
        let (s, t) = two_sum(q, ei);
        q = s;
        push(h, &mut n, t);
    }
    push(h, &mut n, q);
    n
}

/// `h = e + f` (Shewchuk's FAST-EXPANSION-SUM, Theorem 13, with zero elimination): merge the
/// components by magnitude, then one TwoSum chain. `h.len() >= e.len() + f.len()`.
/// Returns the length of `h`, a nonoverlapping expansion in increasing magnitude.
pub fn expansion_sum(e: &[f64], f: &[f64], h: &mut [f64]) -> usize {
    let (m, k) = (e.len(), f.len());
    let h = &mut h[..m + k];
    let mut n = 0;
    if m == 0 || k == 0 {
        for &v in if m == 0 { f } else { e } {
            push(h, &mut n, v);
        }
        return n;
    }
    let (mut i, mut j) = (0usize, 0usize);
    // The smallest component starts the chain.
    let mut q = if e[0].abs() <= f[0].abs() {
        i = 1;
        e[0]
    } else {
        j = 1;
        f[0]
    };
    while i < m && j < k {
        let (x, y) = (e[i], f[j]);
        let take_e = x.abs() <= y.abs();
        let g = if take_e { x } else { y };
        i += take_e as usize;
        j += (!take_e) as usize;
        let (s, t) = two_sum(q, g);
        q = s;
        push(h, &mut n, t);
    }
    for &g in e[i..].iter().chain(f[j..].iter()) {
        let (s, t) = two_sum(q, g);
        q = s;
        push(h, &mut n, t);
    }
    push(h, &mut n, q);
    n
}

/// `h = −e` in place.
pub fn negate(e: &mut [f64]) {
    for v in e {
        *v = -*v;
    }
}

/// `h = b · e` (Shewchuk's SCALE-EXPANSION, Theorem 19, with zero elimination).
/// `h.len() >= 2 e.len()`. Returns the length of `h`.
pub fn scale_expansion(e: &[f64], b: f64, h: &mut [f64]) -> usize {
    if e.is_empty() || b == 0.0 {
        return 0;
    }
    let h = &mut h[..2 * e.len()];
    #[cfg(not(target_feature = "fma"))]
    let (bhi, blo) = split(b);
    #[cfg(not(target_feature = "fma"))]
    let prod = |a: f64| {
        let (ahi, alo) = split(a);
        two_product_presplit(a, b, a * b, ahi, alo, bhi, blo)
    };
    #[cfg(target_feature = "fma")]
    let prod = |a: f64| two_product(a, b);

    let mut n = 0;
    let (mut q, lo) = prod(e[0]);
    push(h, &mut n, lo);
    for &ei in &e[1..] {
        let (p1, p0) = prod(ei);
        let (s, t) = two_sum(q, p0);
        push(h, &mut n, t);
        let (s2, t2) = fast_two_sum(p1, s);
        push(h, &mut n, t2);
        q = s2;
    }
    push(h, &mut n, q);
    n
}

/// `h = e · f`: one [`scale_expansion`] per component of `f`, accumulated with
/// [`expansion_sum`]. Buffers: `h.len() >= 2 e.len() f.len()`, `scaled.len() >= 2 e.len()`,
/// `acc.len() >= 2 e.len() f.len()`. Returns the length of `h`.
pub fn mul_expansions(e: &[f64], f: &[f64], h: &mut [f64], scaled: &mut [f64], acc: &mut [f64]) -> usize {
    // Ping-pong between `h` and `acc`; `in_h` says where the running sum is.
    let mut n = 0;
    let mut in_h = true;
    for &fj in f {
        let ns = scale_expansion(e, fj, scaled);
        n = if in_h {
            expansion_sum(&h[..n], &scaled[..ns], acc)
        } else {
            expansion_sum(&acc[..n], &scaled[..ns], h)
        };
        in_h = !in_h;
    }
    if !in_h {
        h[..n].copy_from_slice(&acc[..n]);
    }
    n
}

/// Sign of an expansion produced by the functions above (largest component last).
#[inline]
pub fn sign(e: &[f64]) -> super::Sign {
    match e.last() {
        Some(&v) => super::Sign::of(v),
        None => super::Sign::Zero,
    }
}

/// `a·b` as an expansion of at most two components, written to `h`; returns the length.
#[inline(always)]
pub fn product_expansion(a: f64, b: f64, h: &mut [f64; 2]) -> usize {
    let (x, y) = two_product(a, b);
    store_pair(x, y, h)
}

/// `a·b ± c·d` (sign `+` if `plus`) as an expansion of at most four components.
#[inline]
pub fn two_products(a: f64, b: f64, c: f64, d: f64, plus: bool, h: &mut [f64; 4]) -> usize {
    let (mut p, mut q) = ([0.0; 2], [0.0; 2]);
    let np = product_expansion(a, b, &mut p);
    let nq = product_expansion(c, d, &mut q);
    if !plus {
        negate(&mut q[..nq]);
    }
    expansion_sum(&p[..np], &q[..nq], h)
}

/// `(a1 + a0) − (b1 + b0)` for two-component nonoverlapping expansions (low part first in
/// the arguments' names: `a0` is the low part) as four nonoverlapping components in increasing
/// order, zeros allowed — Shewchuk's EXPANSION-SUM (Theorem 12): grow `[a0, a1]` by `−b0`,
/// then grow its upper part by `−b1`. Branch-free.
#[inline(always)]
pub fn two_two_diff(a1: f64, a0: f64, b1: f64, b0: f64) -> [f64; 4] {
    let (q, h0) = two_sum(-b0, a0);
    let (q, h1) = two_sum(q, a1);
    let (r, x1) = two_sum(-b1, h1);
    let (x3, x2) = two_sum(r, q);
    [h0, x1, x2, x3]
}

/// Sign of a nonoverlapping expansion in increasing order that may contain zero components,
/// and a lower bound `0 <= m <= |e|` (see [`abs_lower_bound`]).
#[inline]
pub fn sign_and_lower_bound(e: &[f64]) -> (super::Sign, f64) {
    match e.iter().rposition(|&v| v != 0.0) {
        None => (super::Sign::Zero, 0.0),
        Some(k) => (super::Sign::of(e[k]), abs_lower_bound(&e[..=k])),
    }
}

/// A number `m` with `0 <= m <= |e|` for a nonoverlapping expansion `e` in increasing order
/// (no underflow): `(|top| − 2 Σ|rest|)(1 − 4u)`, clamped at 0. Tight when the lower
/// components are small, as they are for expansions produced here.
pub fn abs_lower_bound(e: &[f64]) -> f64 {
    let Some((&top, rest)) = e.split_last() else { return 0.0 };
    let r: f64 = rest.iter().map(|x| x.abs()).sum();
    ((top.abs() - 2.0 * r) * (1.0 - 4.0 * super::filter::U)).max(0.0)
}

/// Approximate value of an expansion (sum of its components, smallest first).
pub fn estimate(e: &[f64]) -> f64 {
    e.iter().sum()
}

/// Scale every nonzero entry of `xs` by one common power of two `2^s` so that each lies in
/// `[2^lo, 2^hi)`; returns `false` (leaving `xs` unspecified) when that is impossible: a
/// non-finite or subnormal entry, or an exponent spread wider than `hi − lo`.
///
/// Why: for a homogeneous polynomial of degree `d` in the coordinates (all predicates here),
/// scaling by `2^s` multiplies the value by `2^{ds} > 0` and keeps its sign. If every nonzero
/// input lies in `[2^lo, 2^hi)`, every input is an integer multiple of `g = 2^{lo−52}`, so every
/// intermediate quantity of expansion arithmetic on a degree-`k` product is a multiple of
/// `g^k`; choosing `d(52 − lo) <= 1022` makes every nonzero intermediate at least `2^-1022` in
/// magnitude (no underflow), and choosing `hi` so that the largest intermediate times
/// [`SPLITTER`] stays below `2^1023` excludes overflow. Then the theorems of Shewchuk (1997)
/// apply verbatim and the expansion result is exact.
pub fn normalize_exponents(xs: &mut [f64], lo: i32, hi: i32) -> bool {
    let mut emin = i32::MAX;
    let mut emax = i32::MIN;
    for &x in xs.iter() {
        if x == 0.0 {
            continue;
        }
        let be = ((x.to_bits() >> 52) & 0x7ff) as i32;
        if be == 0 || be == 0x7ff {
            return false; // subnormal or non-finite
        }
        let e = be - 1023; // |x| in [2^e, 2^(e+1))
        emin = emin.min(e);
        emax = emax.max(e);
    }
    if emin == i32::MAX {
        return true; // all zero
    }
    if emin >= lo && emax < hi {
        return true;
    }
    if emax - emin >= hi - lo {
        return false;
    }
    let s = if emin < lo { lo - emin } else { (hi - 1) - emax };
    for x in xs.iter_mut() {
        if *x != 0.0 {
            let bits = x.to_bits();
            let be = ((bits >> 52) & 0x7ff) as i64 + s as i64;
            // be stays in [1, 2046] because lo >= -1022 and hi <= 1023 for all callers.
            *x = f64::from_bits((bits & !(0x7ffu64 << 52)) | ((be as u64) << 52));
        }
    }
    true
}

/// `h = e·f − g·k` for expansions of at most two components each (at most 16 components):
/// the 2×2 minor shared by the exact stages of orient3d and incircle.
pub(crate) fn minor2(e: &[f64], f: &[f64], g: &[f64], k: &[f64], h: &mut [f64; 16]) -> usize {
    let (mut l, mut r, mut s, mut t) = ([0.0; 8], [0.0; 8], [0.0; 8], [0.0; 8]);
    let nl = mul_expansions(e, f, &mut l, &mut s, &mut t);
    let nr = mul_expansions(g, k, &mut r, &mut s, &mut t);
    negate(&mut r[..nr]);
    expansion_sum(&l[..nl], &r[..nr], h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_sum_and_product_are_exact_on_simple_cases() {
        let (x, y) = two_sum(1.0, 1e-30);
        assert_eq!((x, y), (1.0, 1e-30));
        let a = 1.0 + f64::EPSILON;
        let (p, e) = two_product(a, a);
        // (1+ε)^2 = 1 + 2ε + ε², the ε² part is the error term.
        assert_eq!(p, 1.0 + 2.0 * f64::EPSILON);
        assert_eq!(e, f64::EPSILON * f64::EPSILON);
        let (d, t) = two_diff(1.0, 1e-30);
        assert_eq!((d, t), (1.0, -1e-30));
    }

    #[test]
    fn expansion_sum_cancels_exactly() {
        let mut h = [0.0; 8];
        let n = expansion_sum(&[1e-30, 1.0], &[-1e-30, -1.0], &mut h);
        assert_eq!(n, 0);
        let n = expansion_sum(&[1e-30, 1.0], &[-1.0], &mut h);
        assert_eq!(&h[..n], &[1e-30]);
    }

    #[test]
    fn normalize_shifts_tiny_inputs() {
        let mut v = [1e-300, 3e-300, 0.0];
        assert!(normalize_exponents(&mut v, -100, 100));
        assert!(v[0] >= 2f64.powi(-100) && v[1] < 2f64.powi(100) && v[2] == 0.0);
        assert!((v[1] / v[0] - 3.0).abs() < 1e-15);
        let mut w = [1e-300, 1e300];
        assert!(!normalize_exponents(&mut w, -100, 100));
    }
}
