//! Double-word ("double-double") evaluation of the chart transitions between two
//! representative copies and of the chart-to-root map, each value carried with a rigorous
//! bound on its distance to the exact real number, and rounded to f64 only when the bound
//! proves the rounding is the correctly rounded value (then it is the rounding of the
//! [`crate::ricci::fuchsian::HP_BITS`]-bit evaluation too: that one is within `2⁻²⁴⁰` of the
//! exact value relative to the entries it sums, a margin added to every bound). `None`
//! everywhere means "not certified here": the caller evaluates in 256-bit instead.
//!
//! **Arithmetic.** The double words are the algorithms of Joldes, Muller & Popescu, *Tight
//! and rigorous error bounds for basic building blocks of double-word arithmetic* (ACM TOMS
//! 44, 2017), without FMA: `DWPlusFP` (Alg. 4, relative error ≤ 2u²), `AccurateDWPlusDW`
//! (Alg. 6, ≤ 3u² + 13u³), `DWTimesDW1` (Alg. 10, ≤ 7u²), with `u = 2⁻⁵³` and the exact
//! [`two_sum`] / [`two_product`] (Dekker) of [`crate::exact::expansion`]. Every operation
//! below is charged [`REL`] `= 16u²` (more than twice each proven constant) relative to its
//! result, plus the propagated input bounds (`|xy − XY| ≤ |x|e_Y + |y|e_X + e_X e_Y`), and
//! every f64 evaluation of a bound is inflated by [`SLACK`] for its own roundings. The
//! inverse square root and the reciprocal are one Newton step from the f64 value with the
//! residual formed in double words; their bounds add the step's truncation (`≤ t²/2`
//! resp. `≤ 1.01 t²` relative, for a residual `|t| ≤ 10⁻⁶`).
//!
//! **Exactness conditions.** [`two_product`] is exact only without underflow: a nonzero input
//! coordinate below `2⁻⁴⁸⁰` in magnitude is refused (`None`). A result component that is zero
//! is refused too (the sign of a zero then depends on the 256-bit evaluation order), as is a
//! bound that does not separate the value from the f64 rounding boundaries.
use crate::exact::expansion::{fast_two_sum, two_diff, two_product, two_sum};
use crate::hyperbolic::C64;

/// `u = 2⁻⁵³`, the unit roundoff.
const U: f64 = f64::EPSILON / 2.0;
/// Relative error charged to each double-word operation (module doc).
pub(super) const REL: f64 = 16.0 * U * U;
/// Inflation of every bound evaluated in f64 (its own roundings: a handful of operations,
/// each `≤ u` relative).
const SLACK: f64 = 1.0 + 16.0 * U;
/// `2⁻²⁴⁰`: the 256-bit evaluation's distance to the exact value, relative to the magnitude
/// of the terms it sums (a few roundings of `2⁻²⁵⁶` each; module doc).
const HP_MARGIN: f64 = 5.663216564269485e-73;
/// Smallest nonzero input magnitude whose products cannot underflow (`2⁻⁴⁸⁰`).
const TINY: f64 = 3.206_090_154_042_805e-145;

/// A double word `hi + lo` (`|lo| ≤ ulp(hi)/2`) with a bound `err` on its distance to the
/// exact quantity it stands for.
#[derive(Clone, Copy, Debug)]
pub(super) struct Bounded {
    pub hi: f64,
    pub lo: f64,
    pub err: f64,
}

impl Bounded {
    fn exact(x: f64) -> Bounded {
        Bounded { hi: x, lo: 0.0, err: 0.0 }
    }

    fn mag(self) -> f64 {
        self.hi.abs() + self.lo.abs()
    }

    fn neg(self) -> Bounded {
        Bounded { hi: -self.hi, lo: -self.lo, err: self.err }
    }
}

/// `a·b`, exact.
fn prod(a: f64, b: f64) -> Bounded {
    let (hi, lo) = two_product(a, b);
    Bounded { hi, lo, err: 0.0 }
}

/// `a − b`, exact.
fn diff(a: f64, b: f64) -> Bounded {
    let (hi, lo) = two_diff(a, b);
    Bounded { hi, lo, err: 0.0 }
}

/// `x + y` (`AccurateDWPlusDW`; `DWPlusFP` when `y` is a plain double, same bound).
fn add(x: Bounded, y: Bounded) -> Bounded {
    let (hi, lo) = if y.lo == 0.0 {
        let (sh, sl) = two_sum(x.hi, y.hi);
        let v = x.lo + sl;
        fast_two_sum(sh, v)
    } else {
        let (sh, sl) = two_sum(x.hi, y.hi);
        let (th, tl) = two_sum(x.lo, y.lo);
        let c = sl + th;
        let (vh, vl) = fast_two_sum(sh, c);
        let w = tl + vl;
        fast_two_sum(vh, w)
    };
    let r = Bounded { hi, lo, err: 0.0 };
    Bounded { err: (x.err + y.err + REL * r.mag()) * SLACK, ..r }
}

/// `x·y` (`DWTimesDW1`).
fn mul(x: Bounded, y: Bounded) -> Bounded {
    let (ch, cl1) = two_product(x.hi, y.hi);
    let tl1 = x.hi * y.lo;
    let tl2 = x.lo * y.hi;
    let cl2 = tl1 + tl2;
    let cl3 = cl1 + cl2;
    let (hi, lo) = fast_two_sum(ch, cl3);
    let r = Bounded { hi, lo, err: 0.0 };
    Bounded { err: (x.mag() * y.err + y.mag() * x.err + x.err * y.err + REL * r.mag()) * SLACK, ..r }
}

/// `X^{-1/2}` for the quantity `X` bounded by `x`: `y₀ = fl(1/√x_hi)`, the residual
/// `t = 1 − X y₀²` in double words, `y₁ = y₀ + y₀·t/2`; the exact `X^{-1/2} = y₀(1 − t)^{-1/2}`
/// differs from `y₀(1 + t/2)` by at most `y₀ t²/2` (`|t| ≤ 10⁻⁶`).
fn rsqrt(x: Bounded) -> Option<Bounded> {
    if !(x.hi > 0.0 && x.hi.is_finite() && x.err <= 1e-6 * x.hi) {
        return None;
    }
    let y0 = 1.0 / x.hi.sqrt();
    let p = mul(x, prod(y0, y0));
    let t = add(p.neg(), Bounded::exact(1.0));
    let ta = (t.mag() + t.err) * SLACK;
    if !(ta <= 1e-6) {
        return None;
    }
    let c = 0.5 * (y0 * t.hi);
    let (hi, lo) = fast_two_sum(y0, c);
    let err = (0.5 * y0 * (U * t.hi.abs() + t.lo.abs() + t.err) + 0.5 * y0 * ta * ta) * SLACK;
    Some(Bounded { hi, lo, err })
}

/// `1/X` for the quantity `X` bounded by `x`: `z₀ = fl(1/x_hi)`, `t = 1 − X z₀` in double
/// words, `z₁ = z₀ + z₀ t`; the exact `1/X = z₀/(1 − t)` differs from `z₀(1 + t)` by at most
/// `1.01 |z₀| t²` (`|t| ≤ 10⁻⁶`).
fn recip(x: Bounded) -> Option<Bounded> {
    if !(x.hi != 0.0 && x.hi.is_finite() && x.err <= 1e-6 * x.hi.abs()) {
        return None;
    }
    let z0 = 1.0 / x.hi;
    if !z0.is_finite() || z0 == 0.0 {
        return None;
    }
    let p = mul(x, Bounded::exact(z0));
    let t = add(p.neg(), Bounded::exact(1.0));
    let ta = (t.mag() + t.err) * SLACK;
    if !(ta <= 1e-6) {
        return None;
    }
    let c = z0 * t.hi;
    let (hi, lo) = fast_two_sum(z0, c);
    let err = (z0.abs() * (U * t.hi.abs() + t.lo.abs() + t.err) + 1.01 * z0.abs() * ta * ta) * SLACK;
    Some(Bounded { hi, lo, err })
}

/// The f64 nearest to every real within `x.err + margin` of `x.hi + x.lo`, if that is one
/// number (then it is the correctly rounded value of the exact quantity); `None` for a zero or
/// non-finite value or a bound reaching a rounding boundary (half-way point).
fn round_certified(x: Bounded, margin: f64) -> Option<f64> {
    let e = (x.err + margin) * SLACK;
    if !(x.hi != 0.0 && x.hi.is_finite() && x.lo.is_finite() && e.is_finite()) {
        return None;
    }
    let (h, l) = if x.hi > 0.0 { (x.hi, x.lo) } else { (-x.hi, -x.lo) };
    let bits = h.to_bits();
    // half the gaps to the neighbouring doubles (exact: Sterbenz), shrunk by 4u for the
    // rounding of l ± e
    let up = (f64::from_bits(bits + 1) - h) * 0.5 * (1.0 - 4.0 * U);
    let down = (h - f64::from_bits(bits - 1)) * 0.5 * (1.0 - 4.0 * U);
    (l + e < up && l - e > -down).then_some(x.hi)
}

fn usable(z: C64) -> bool {
    let ok = |x: f64| x.is_finite() && (x == 0.0 || x.abs() >= TINY) && x.abs() < 1.0;
    ok(z.re) && ok(z.im)
}

/// `k_u = (1 − |p_u|²)^{-1/2}` for a chart centre `p_u` (its frame `T_u` is `k_u [[1, −p_u],
/// [−p̄_u, 1]]`), bounded; `None` when not certified (then the 256-bit frame is used).
pub(super) fn frame_scale(p: C64) -> Option<Bounded> {
    if !usable(p) {
        return None;
    }
    let r = add(add(prod(p.re, p.re), prod(p.im, p.im)).neg(), Bounded::exact(1.0));
    rsqrt(r)
}

/// The worst certified bound of an evaluation, relative to `Re a ≥ 1` (at least relative to
/// the largest entry `|a|`).
pub(super) type RelBound = f64;

/// The correctly rounded entries of `H′ = T_u T_w⁻¹` for two representative copies (no deck
/// element between them) at `p_u`, `p_w` with scales `k_u`, `k_w` ([`frame_scale`]):
/// `H′ = k_u k_w [[1 − p_u p̄_w, p_w − p_u], [p̄_w − p̄_u, 1 − p̄_u p_w]]`, as `[a, b, c, d]`, and
/// the largest bound relative to `Re a`.
pub(super) fn rep_transition(pu: C64, ku: Bounded, pw: C64, kw: Bounded) -> Option<([C64; 4], RelBound)> {
    if !usable(pu) || !usable(pw) {
        return None;
    }
    let (a, b, c, d) = (pu.re, pu.im, pw.re, pw.im);
    let s = mul(ku, kw);
    // 1 − p_u p̄_w = (1 − ac − bd) + i(ad − bc);  p_w − p_u = (c − a) + i(d − b)
    let re00 = add(add(prod(a, c), prod(b, d)).neg(), Bounded::exact(1.0));
    let im00 = add(prod(a, d), prod(b, c).neg());
    let (re01, im01) = (diff(c, a), diff(d, b));
    // the 256-bit evaluation sums terms of size ≤ k_u k_w (1 + |p_u||p_w|) ≤ 2 s
    let margin = HP_MARGIN * 2.0 * s.mag();
    let mut worst: f64 = 0.0;
    let mut round = |n: Bounded| -> Option<f64> {
        let m = mul(n, s);
        worst = worst.max(m.err + margin);
        round_certified(m, margin)
    };
    let (x00, y00, x01, y01) = (round(re00)?, round(im00)?, round(re01)?, round(im01)?);
    // relative to Re a = k_u k_w (1 − Re p_u p̄_w) ≥ 1 (≤ |a|, the largest entry: |a|² = 1 + |b|²)
    let rel = worst / x00.abs();
    Some(([C64::new(x00, y00), C64::new(x01, y01), C64::new(x01, -y01), C64::new(x00, -y00)], rel))
}

/// The correctly rounded `T_u⁻¹(g) = (g + p_u)/(1 + p̄_u g)`: chart `u`'s point `g` in the
/// root frame.
pub(super) fn from_chart(p: C64, g: C64) -> Option<C64> {
    if !usable(p) || !usable(g) {
        return None;
    }
    let (nr, ni) = (add(Bounded::exact(g.re), Bounded::exact(p.re)), add(Bounded::exact(g.im), Bounded::exact(p.im)));
    // 1 + p̄ g = (1 + p_r g_r + p_i g_i) + i(p_r g_i − p_i g_r)
    let dr = add(add(prod(p.re, g.re), prod(p.im, g.im)), Bounded::exact(1.0));
    let di = add(prod(p.re, g.im), prod(p.im, g.re).neg());
    let q = recip(add(mul(dr, dr), mul(di, di)))?;
    let wr = mul(add(mul(nr, dr), mul(ni, di)), q);
    let wi = mul(add(mul(ni, dr), mul(nr, di).neg()), q);
    // the 256-bit evaluation: k(g + p) / k(1 + p̄ g), terms ≤ 2k each
    let dm = (dr.mag() + di.mag()).max(f64::MIN_POSITIVE);
    let margin = HP_MARGIN * 4.0 * (1.0 + wr.mag() + wi.mag()) / dm;
    Some(C64::new(round_certified(wr, margin)?, round_certified(wi, margin)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hp(x: f64) -> rug::Float {
        rug::Float::with_val(512, x)
    }

    /// The bounds hold against 512-bit evaluations of the same expressions on points close to
    /// the circle (where the entries cancel), and a value that the bound does not certify is
    /// refused.
    #[test]
    fn bounds_hold_and_certified_roundings_are_correct() {
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut uni = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut certified, mut total) = (0usize, 0usize);
        for i in 0..4000 {
            // radii up to 1 − 1e-12, neighbours at hyperbolic distance ~0.1
            let rad = 1.0 - 10f64.powf(-12.0 * uni());
            let th = 6.283 * uni();
            let pu = C64::new(rad * th.cos(), rad * th.sin());
            let d = (1.0 - rad) * (0.05 + 0.2 * uni());
            let pw = C64::new(pu.re + d * (uni() - 0.5), pu.im + d * (uni() - 0.5));
            if pw.abs() >= 1.0 {
                continue;
            }
            let (ku, kw) = (frame_scale(pu).unwrap(), frame_scale(pw).unwrap());
            // scale against 512 bits
            for (p, k) in [(pu, ku), (pw, kw)] {
                let r = rug::Float::with_val(512, 1 - rug::Float::with_val(512, hp(p.re).square() + hp(p.im).square()));
                let exact = r.sqrt().recip();
                let got = hp(k.hi) + hp(k.lo);
                let e = rug::Float::with_val(512, &got - &exact).abs().to_f64();
                assert!(e <= k.err, "scale: {e:e} > bound {:e} at {p:?}", k.err);
                // derived: r = 1 − |p|² carries ≤ 2·REL (two operations on terms ≤ 1), k = r^{-1/2}
                // half its relative error plus the Newton step's ≤ 64u²
                let r0 = 1.0 - p.abs() * p.abs();
                assert!(k.err <= k.hi * (2.0 * REL / r0 + 64.0 * U * U), "scale bound {:e} for {} (1 − |p|² = {r0:e})", k.err, k.hi);
            }
            total += 1;
            let Some((m, rel)) = rep_transition(pu, ku, pw, kw) else { continue };
            certified += 1;
            // derived: the numerators carry ≤ 3·REL on terms ≤ 1 (scaled by k_u k_w), the scales
            // their relative bounds (≈ REL k²) on entries ≤ |a|
            assert!(rel <= 16.0 * REL * (ku.hi * ku.hi + kw.hi * kw.hi), "{rel:e} at step {i}");
            // reference entries in 512 bits, correctly rounded
            let k = |p: C64| rug::Float::with_val(512, 1 - rug::Float::with_val(512, hp(p.re).square() + hp(p.im).square())).sqrt().recip();
            let s = rug::Float::with_val(512, k(pu) * k(pw));
            let (a, b, c, dd) = (hp(pu.re), hp(pu.im), hp(pw.re), hp(pw.im));
            let re00 = rug::Float::with_val(512, 1 - rug::Float::with_val(512, &a * &c) - rug::Float::with_val(512, &b * &dd));
            let im00 = rug::Float::with_val(512, rug::Float::with_val(512, &a * &dd) - rug::Float::with_val(512, &b * &c));
            let re01 = rug::Float::with_val(512, &c - &a);
            let im01 = rug::Float::with_val(512, &dd - &b);
            let r = |x: rug::Float| rug::Float::with_val(512, x * &s).to_f64();
            assert_eq!([m[0].re, m[0].im, m[1].re, m[1].im], [r(re00), r(im00), r(re01), r(im01)], "step {i}");
            // from_chart of a point near the chart origin against 512 bits
            let g = C64::new(0.3 * (uni() - 0.5), 0.3 * (uni() - 0.5));
            if let Some(w) = from_chart(pu, g) {
                let (gr, gi) = (hp(g.re), hp(g.im));
                let nr = rug::Float::with_val(512, &gr + &a);
                let ni = rug::Float::with_val(512, &gi + &b);
                let dr = rug::Float::with_val(512, 1 + rug::Float::with_val(512, &a * &gr) + rug::Float::with_val(512, &b * &gi));
                let di = rug::Float::with_val(512, rug::Float::with_val(512, &a * &gi) - rug::Float::with_val(512, &b * &gr));
                let den = rug::Float::with_val(512, dr.clone().square() + di.clone().square());
                let wr = rug::Float::with_val(512, rug::Float::with_val(512, &nr * &dr) + rug::Float::with_val(512, &ni * &di)) / &den;
                let wi = rug::Float::with_val(512, rug::Float::with_val(512, &ni * &dr) - rug::Float::with_val(512, &nr * &di)) / &den;
                assert_eq!([w.re, w.im], [wr.to_f64(), wi.to_f64()], "from_chart step {i}");
            }
        }
        eprintln!("certified {certified} of {total}");
        assert!(certified * 100 >= total * 99, "{certified} of {total}");
        // planted: a bound too small to separate a value from its rounding boundary is refused
        let tie = Bounded { hi: 1.0, lo: U * 0.999, err: U * 0.01 };
        assert_eq!(round_certified(tie, 0.0), None);
        assert_eq!(round_certified(Bounded { err: 0.0, ..tie }, 0.0), Some(1.0));
        // planted: a dropped low word (plain f64 where the double word is needed) is seen by
        // the 512-bit reference — the entry of a short edge near the circle
        let pu = C64::new(0.999_999, 1e-4);
        let pw = C64::new(0.999_999 - 3e-7, 1.2e-4);
        let (ku, kw) = (frame_scale(pu).unwrap(), frame_scale(pw).unwrap());
        let (m, _) = rep_transition(pu, ku, pw, kw).unwrap();
        let plain = (1.0 - pu.re * pw.re - pu.im * pw.im) * ku.hi * kw.hi;
        assert!(((plain - m[0].re) / m[0].re).abs() > 1e-12, "{plain} vs {}", m[0].re);
    }
}
