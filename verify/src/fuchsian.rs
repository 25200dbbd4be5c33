//! Checks of Fuchsian-group data: surface-group relation, hyperbolicity of generators, and
//! consistency of a layout with its deck transformations.
//!
//! A Möbius matrix is plain data `[[f64;2];4]` = `[a, b, c, d]` (row-major
//! `[[a, b], [c, d]]`), each entry `[re, im]`, acting by `z ↦ (a z + b)/(c z + d)`. Matrices are
//! taken up to a non-zero scalar (PSL(2,C)): every check first normalises `M ↦ M/√det M`.
//!
//! * [`relation_residual`]: for generators `[α_1, β_1, …, α_g, β_g]`, the residual
//!   `min(‖P − I‖_F, ‖P + I‖_F)` of `P = Π_k [α_k, β_k]`, `[a, b] = a b a⁻¹ b⁻¹` (Frobenius
//!   norm, dimensionless; a commutator does not depend on the sign of the normalisation);
//! * [`generators_hyperbolic`]: each generator satisfies `|tr M|² > 4 |det M|` (i.e. `|tr| > 2`
//!   after normalisation), decided exactly on the f64 entries by comparing
//!   `(Re² tr + Im² tr)²` with `16 (Re² det + Im² det)` in exact arithmetic. For matrices of
//!   SU(1,1) or SL(2,R) (real trace) this is hyperbolicity; for general complex matrices it is
//!   a sufficient condition for being loxodromic;
//! * [`layout_consistency`]: every pair of copies of a cut-graph vertex satisfies
//!   `g(source) = image` for its generator `g`; the mismatch is the hyperbolic distance
//!   `2·atanh|(z − w)/(1 − z̄ w)|` (curvature −1) in the Poincaré disk, the Euclidean distance
//!   in the plane.
use crate::check::Check;
use crate::exact::{common_scale, unit_circle_side, Sign};
use crate::{failed, finite_or_unbounded};
use num_bigint::BigInt;
use serde::{Deserialize, Serialize};
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A 2×2 complex matrix `[a, b, c, d]`, each entry `[re, im]`.
pub type Mobius = [[f64; 2]; 4];

/// A minimal complex number.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Complex {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl Complex {
    /// `re + i·im`.
    pub const fn new(re: f64, im: f64) -> Complex {
        Complex { re, im }
    }
    /// From `[re, im]`.
    pub const fn from_pair(p: [f64; 2]) -> Complex {
        Complex { re: p[0], im: p[1] }
    }
    /// `[re, im]`.
    pub const fn pair(self) -> [f64; 2] {
        [self.re, self.im]
    }
    /// Conjugate.
    pub fn conj(self) -> Complex {
        Complex::new(self.re, -self.im)
    }
    /// Modulus.
    pub fn abs(self) -> f64 {
        self.re.hypot(self.im)
    }
    /// Principal square root.
    pub fn sqrt(self) -> Complex {
        let r = self.abs();
        if r == 0.0 {
            return Complex::new(0.0, 0.0);
        }
        let t = ((r + self.re.abs()) * 0.5).sqrt();
        if self.re >= 0.0 {
            Complex::new(t, self.im / (2.0 * t))
        } else {
            Complex::new(self.im.abs() / (2.0 * t), t.copysign(self.im))
        }
    }
    /// Whether both parts are finite.
    pub fn is_finite(self) -> bool {
        self.re.is_finite() && self.im.is_finite()
    }
}

impl Add for Complex {
    type Output = Complex;
    fn add(self, o: Complex) -> Complex {
        Complex::new(self.re + o.re, self.im + o.im)
    }
}

impl Sub for Complex {
    type Output = Complex;
    fn sub(self, o: Complex) -> Complex {
        Complex::new(self.re - o.re, self.im - o.im)
    }
}

impl Mul for Complex {
    type Output = Complex;
    fn mul(self, o: Complex) -> Complex {
        Complex::new(self.re * o.re - self.im * o.im, self.re * o.im + self.im * o.re)
    }
}

impl Div for Complex {
    type Output = Complex;
    /// Smith's algorithm (no spurious overflow).
    fn div(self, o: Complex) -> Complex {
        if o.re.abs() >= o.im.abs() {
            let r = o.im / o.re;
            let d = o.re + o.im * r;
            Complex::new((self.re + self.im * r) / d, (self.im - self.re * r) / d)
        } else {
            let r = o.re / o.im;
            let d = o.re * r + o.im;
            Complex::new((self.re * r + self.im) / d, (self.im * r - self.re) / d)
        }
    }
}

impl Neg for Complex {
    type Output = Complex;
    fn neg(self) -> Complex {
        Complex::new(-self.re, -self.im)
    }
}

type M2 = [Complex; 4];

fn to_m2(m: &Mobius) -> M2 {
    [Complex::from_pair(m[0]), Complex::from_pair(m[1]), Complex::from_pair(m[2]), Complex::from_pair(m[3])]
}

fn mat_mul(x: &M2, y: &M2) -> M2 {
    [
        x[0].mul(y[0]).add(x[1].mul(y[2])),
        x[0].mul(y[1]).add(x[1].mul(y[3])),
        x[2].mul(y[0]).add(x[3].mul(y[2])),
        x[2].mul(y[1]).add(x[3].mul(y[3])),
    ]
}

fn det(m: &M2) -> Complex {
    m[0].mul(m[3]).sub(m[1].mul(m[2]))
}

/// `M/√det M` (in SL(2,C)); `None` if singular or not finite.
fn normalize(m: &Mobius) -> Option<M2> {
    let x = to_m2(m);
    if !x.iter().all(|c| c.is_finite()) {
        return None;
    }
    let d = det(&x);
    if d.abs() == 0.0 || !d.is_finite() {
        return None;
    }
    let s = d.sqrt();
    let y = [x[0].div(s), x[1].div(s), x[2].div(s), x[3].div(s)];
    y.iter().all(|c| c.is_finite()).then_some(y)
}

/// Inverse of a matrix in SL(2,C): `[[d, −b], [−c, a]]`.
fn sl_inverse(m: &M2) -> M2 {
    [m[3], m[1].neg(), m[2].neg(), m[0]]
}

fn frobenius_to_pm_identity(p: &M2) -> f64 {
    let fro = |s: f64| {
        let e = [p[0].sub(Complex::new(s, 0.0)), p[1], p[2], p[3].sub(Complex::new(s, 0.0))];
        e.iter().map(|c| c.re * c.re + c.im * c.im).sum::<f64>().sqrt()
    };
    fro(1.0).min(fro(-1.0))
}

/// Apply the Möbius map `z ↦ (a z + b)/(c z + d)`.
///
/// The numerator `az + b` and denominator `cz + d` are compensated dot products (Dot2 with
/// FMA error-free products, Ogita–Rump–Oishi): a map with entries `E` carrying a point near
/// the circle to near the circle cancels `ε E |z|` in `cz + d`, which the plain formula keeps
/// (conte69 cut with 10 slits: a side pairing applied in plain f64 missed its copy by 9.3e-9
/// hyperbolic where 256-bit arithmetic on the same f64 inputs gives 1.1e-10); compensated,
/// each is as accurate as if computed in twice the working precision, then rounded.
pub fn apply(m: &Mobius, z: [f64; 2]) -> [f64; 2] {
    // the zero `lo` parts add exact zeros to every Dot2 sum: the same bits as the f64 formula
    apply_dd(&[*m, [[0.0; 2]; 4]], z)
}

/// `Σ x_i y_i` by Dot2 (error-free products by FMA, error-free sums, compensation added
/// once): the result is as accurate as the sum evaluated in twice the precision, then rounded.
pub(crate) fn dot2(terms: &[(f64, f64)]) -> f64 {
    let (mut s, mut c) = (0.0f64, 0.0f64);
    for &(a, b) in terms {
        let p = a * b;
        let ep = a.mul_add(b, -p);
        let t = s + p;
        let bb = t - s;
        let es = (s - (t - bb)) + (p - bb);
        s = t;
        c += ep + es;
    }
    s + c
}

/// Hyperbolic distance in the Poincaré disk of curvature −1: `2·atanh|(z − w)/(1 − z̄ w)|`
/// (`None` unless both points lie strictly inside the disk in f64).
pub fn poincare_distance(z: [f64; 2], w: [f64; 2]) -> Option<f64> {
    let (z, w) = (Complex::from_pair(z), Complex::from_pair(w));
    if !(z.abs() < 1.0 && w.abs() < 1.0) {
        return None;
    }
    let r = z.sub(w).abs() / Complex::new(1.0, 0.0).sub(z.conj().mul(w)).abs();
    let d = 2.0 * r.atanh();
    (r < 1.0 && d.is_finite()).then_some(d)
}

/// Residual of the product of a word in the generators: letter `k + 1` is generator `k`,
/// `−(k + 1)` its inverse. `min(‖P − I‖_F, ‖P + I‖_F)` after normalising each generator to
/// SL(2,C); tolerance dimensionless.
pub fn word_residual(generators: &[Mobius], word: &[i32], tolerance: f64) -> Check {
    let name = "fuchsian_relation_residual";
    let mut norm = Vec::with_capacity(generators.len());
    for (i, g) in generators.iter().enumerate() {
        match normalize(g) {
            Some(n) => norm.push(n),
            None => return failed(name, tolerance, format!("generator {i} is singular or not finite")),
        }
    }
    let one = Complex::new(1.0, 0.0);
    let zero = Complex::new(0.0, 0.0);
    let mut p: M2 = [one, zero, zero, one];
    let mut scale = 1.0f64;
    for (pos, &letter) in word.iter().enumerate() {
        let k = letter.unsigned_abs() as usize;
        if letter == 0 || k > norm.len() {
            return failed(name, tolerance, format!("word letter {pos} = {letter} names no generator"));
        }
        let g = if letter > 0 { norm[k - 1] } else { sl_inverse(&norm[k - 1]) };
        scale = scale.max(g.iter().map(|c| c.abs()).fold(0.0, f64::max));
        p = mat_mul(&p, &g);
    }
    let r = frobenius_to_pm_identity(&p);
    Check::at_most(
        name,
        finite_or_unbounded(r),
        tolerance,
        format!("word of {} letters, largest normalised entry {scale:.3e}", word.len()),
    )
}

/// The surface-group relation `Π_k [α_k, β_k] = ±I` for generators `[α_1, β_1, …, α_g, β_g]`
/// (see the module doc).
pub fn relation_residual(generators: &[Mobius], tolerance: f64) -> Check {
    if generators.is_empty() || generators.len() % 2 == 1 {
        return failed(
            "fuchsian_relation_residual",
            tolerance,
            format!("{} generators: expected a non-empty even number [a1, b1, ...]", generators.len()),
        );
    }
    let mut word = Vec::with_capacity(2 * generators.len());
    for k in 0..generators.len() / 2 {
        let (a, b) = (2 * k as i32 + 1, 2 * k as i32 + 2);
        word.extend_from_slice(&[a, b, -a, -b]);
    }
    word_residual(generators, &word, tolerance)
}

/// Exact: is `|tr M|² > 4·|det M|` with `det M ≠ 0`? `None` if an entry is not finite.
pub fn is_hyperbolic(m: &Mobius) -> Option<bool> {
    let flat: Vec<f64> = m.iter().flat_map(|e| e.iter().copied()).collect();
    if flat.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let n = common_scale(&flat);
    let (ar, ai, br, bi, cr, ci, dr, di) = (&n[0], &n[1], &n[2], &n[3], &n[4], &n[5], &n[6], &n[7]);
    let tr_re = ar + dr;
    let tr_im = ai + di;
    let det_re: BigInt = ar * dr - ai * di - (br * cr - bi * ci);
    let det_im: BigInt = ar * di + ai * dr - (br * ci + bi * cr);
    let det2 = &det_re * &det_re + &det_im * &det_im;
    if Sign::of_bigint(&det2) == Sign::Zero {
        return Some(false);
    }
    let tr2 = &tr_re * &tr_re + &tr_im * &tr_im;
    let lhs = &tr2 * &tr2;
    let rhs = det2 * BigInt::from(16);
    Some(lhs > rhs)
}

/// Every generator hyperbolic (exact, see [`is_hyperbolic`]): value = number that are not
/// (non-finite or singular ones included), tolerance 0.
pub fn generators_hyperbolic(ms: &[Mobius]) -> Check {
    let bad: Vec<usize> = (0..ms.len()).filter(|&i| is_hyperbolic(&ms[i]) != Some(true)).collect();
    let detail = match bad.first() {
        Some(i) => {
            let tr = to_m2(&ms[*i])[0].add(to_m2(&ms[*i])[3]);
            format!("{} of {} generators not hyperbolic; first {i} (tr = {:.17} + {:.17}i)", bad.len(), ms.len(), tr.re, tr.im)
        }
        None => format!("all {} generators hyperbolic", ms.len()),
    };
    Check::at_most("fuchsian_generators_hyperbolic", bad.len() as f64, 0.0, detail)
}

/// `deck_rotation`: the largest rotation angle (radians, in `[0, π]`) of Euclidean motions
/// `z ↦ (a z + b)/d` given as matrices `[[a, b], [0, d]]` (a flat torus's deck group consists of
/// translations: angle 0). A matrix with `c ≠ 0` or `d = 0` is not a Euclidean motion and
/// gives [`crate::UNBOUNDED`].
pub fn euclidean_rotation(ms: &[Mobius], tolerance: f64) -> Check {
    let mut worst = 0.0f64;
    let mut which = None;
    for (i, m) in ms.iter().enumerate() {
        let [a, _b, c, d] = *m;
        let r = if c != [0.0, 0.0] || d == [0.0, 0.0] || m.iter().flatten().any(|x| !x.is_finite()) {
            crate::UNBOUNDED
        } else {
            // arg(a / d) = arg(a · conj(d))
            let (re, im) = (a[0] * d[0] + a[1] * d[1], a[1] * d[0] - a[0] * d[1]);
            im.atan2(re).abs()
        };
        if crate::worse(r, worst) {
            worst = r;
            which = Some(i);
        }
    }
    Check::at_most(
        "deck_rotation",
        crate::finite_or_unbounded(worst),
        tolerance,
        format!("largest rotation angle (rad) of {} Euclidean motions (matrix {which:?}); 0 for translations", ms.len()),
    )
}

/// How far each matrix is from an automorphism of the unit disk: after normalising to
/// SL(2,C), `max(|d − ā|, |c − b̄|)` (0 exactly for SU(1,1) `[[a, b], [b̄, ā]]`); the maximum
/// over the matrices, dimensionless.
pub fn disk_automorphism_residual(ms: &[Mobius], tolerance: f64) -> Check {
    let name = "fuchsian_disk_automorphism";
    let mut worst = 0.0f64;
    let mut at = 0usize;
    for (i, m) in ms.iter().enumerate() {
        let Some(n) = normalize(m) else {
            return failed(name, tolerance, format!("matrix {i} is singular or not finite"));
        };
        let r = n[3].sub(n[0].conj()).abs().max(n[2].sub(n[1].conj()).abs());
        if crate::worse(r, worst) {
            worst = r;
            at = i;
        }
    }
    Check::at_most(name, finite_or_unbounded(worst), tolerance, format!("worst matrix {at}"))
}

/// The deck transformations of a layout.
#[derive(Debug, Clone, Copy)]
pub enum Transformations<'a> {
    /// Möbius maps of the Poincaré disk (H², curvature −1); mismatch = hyperbolic distance.
    Disk(&'a [Mobius]),
    /// Möbius maps of the Poincaré disk with double-double entries ([`MobiusDd`]: 256-bit
    /// pairings of a large domain rounded twice); mismatch = hyperbolic distance.
    DiskDd(&'a [MobiusDd]),
    /// Möbius maps of the plane; mismatch = Euclidean distance.
    Plane(&'a [Mobius]),
    /// Translations `z ↦ z + t` of the plane (E², `t = [dx, dy]`); mismatch = Euclidean distance.
    Translations(&'a [[f64; 2]]),
}

/// Two embedded copies of one vertex on the two sides of a cut edge (each cut edge gives two
/// such pairs, one per endpoint): `generator` (or its inverse) must map `source` to `image`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CutCopy {
    /// The copy on the first side.
    pub source: [f64; 2],
    /// The copy on the other side.
    pub image: [f64; 2],
    /// Index of the deck transformation.
    pub generator: usize,
    /// Use the inverse of the transformation.
    pub inverse: bool,
}

/// `max` over `copies` of the distance between `g(source)` and `image` (see the module doc):
/// hyperbolic distance (curvature −1) for `Disk`, Euclidean distance for `Plane` and
/// `Translations`, in the layout's length units; tolerance in the same units. Points outside
/// the open unit disk (decided exactly) fail a `Disk` layout.
pub fn layout_consistency(copies: &[CutCopy], transforms: Transformations<'_>, tolerance: f64) -> Check {
    let name = "layout_consistency";
    let (mut worst, mut at) = (0.0f64, 0usize);
    for (i, cc) in copies.iter().enumerate() {
        let d = match transforms {
            Transformations::Translations(ts) => {
                let Some(t) = ts.get(cc.generator) else {
                    return failed(name, tolerance, format!("copy {i} names missing translation {}", cc.generator));
                };
                let s = if cc.inverse { -1.0 } else { 1.0 };
                let g = [cc.source[0] + s * t[0], cc.source[1] + s * t[1]];
                crate::lengths::distance(g, cc.image)
            }
            Transformations::Disk(_) | Transformations::DiskDd(_) | Transformations::Plane(_) => {
                // f64 maps as double-double ones with zero `lo` parts (the same bits)
                let m: Option<MobiusDd> = match transforms {
                    Transformations::Disk(ms) | Transformations::Plane(ms) => ms.get(cc.generator).map(|m| [*m, [[0.0; 2]; 4]]),
                    Transformations::DiskDd(ms) => ms.get(cc.generator).copied(),
                    Transformations::Translations(_) => None,
                };
                let Some(m) = m else {
                    return failed(name, tolerance, format!("copy {i} names missing generator {}", cc.generator));
                };
                if !m[1].iter().flatten().all(|x| x.is_finite()) || normalize(&m[0]).is_none() {
                    return failed(name, tolerance, format!("generator {} is singular or not finite", cc.generator));
                }
                // the action is scale invariant: the entries as given (normalising by √det would
                // round each entry again, an ε·|entry| perturbation the compensated `apply`
                // would then faithfully evaluate), the inverse as the adjugate (exact, also in
                // double-double)
                let m = if cc.inverse {
                    let adj = |x: &Mobius| -> Mobius {
                        let n = sl_inverse(&to_m2(x));
                        [n[0].pair(), n[1].pair(), n[2].pair(), n[3].pair()]
                    };
                    [adj(&m[0]), adj(&m[1])]
                } else {
                    m
                };
                let g = apply_dd(&m, cc.source);
                if let Transformations::Plane(_) = transforms {
                    crate::lengths::distance(g, cc.image)
                } else {
                    for (what, p) in [("source", cc.source), ("image", cc.image)] {
                        if unit_circle_side(p) != Some(Sign::Negative) {
                            return failed(name, tolerance, format!("copy {i}: {what} {p:?} is not inside the unit disk"));
                        }
                    }
                    match poincare_distance(g, cc.image) {
                        Some(d) => d,
                        None => return failed(name, tolerance, format!("copy {i}: g(source) = {g:?} left the disk")),
                    }
                }
            }
        };
        if crate::worse(d, worst) {
            worst = d;
            at = i;
        }
    }
    let pairings = if let Transformations::DiskDd(_) = transforms { " (double-double pairings)" } else { "" };
    Check::at_most(name, finite_or_unbounded(worst), tolerance, format!("{} copies, worst copy {at}{pairings}", copies.len()))
}

/// A disk automorphism with **double-double** entries: `[hi, lo]`, each entry `hi + lo` (the
/// 256-bit side pairings of a large domain rounded twice), so the map carries no rounding of
/// its own at the level of the f64 points it acts on.
pub type MobiusDd = [Mobius; 2];

/// `m(z)` for a double-double map: numerator and denominator are Dot2 sums over the `hi` and
/// `lo` parts (error-free products by FMA), then one f64 division — as accurate as if the
/// entries were exact and the affine parts evaluated in twice the working precision.
pub fn apply_dd(m: &MobiusDd, z: [f64; 2]) -> [f64; 2] {
    let (h, l) = (&m[0], &m[1]);
    let affine = |i: usize, j: usize| -> Complex {
        Complex::new(
            dot2(&[(h[i][0], z[0]), (l[i][0], z[0]), (-h[i][1], z[1]), (-l[i][1], z[1]), (h[j][0], 1.0), (l[j][0], 1.0)]),
            dot2(&[(h[i][0], z[1]), (l[i][0], z[1]), (h[i][1], z[0]), (l[i][1], z[0]), (h[j][1], 1.0), (l[j][1], 1.0)]),
        )
    };
    affine(0, 1).div(affine(2, 3)).pair()
}

#[cfg(test)]
mod double_double_tests {
    use super::*;

    /// A translation by 28 along an axis through `0.3 i` (entries ≈ 6e5): its f64 rounding
    /// moves a copy near the circle by far more than 1e-9, the double-double map (the exact
    /// product rounded twice, computed here in 512-bit) does not; a copy moved by 1e-8 fails
    /// both; the inverse flag uses the adjugate.
    #[test]
    fn double_double_pairings_remove_the_pairings_rounding_and_still_catch_a_moved_copy() {
        use rug::{Complex as C, Float};
        let prec = 512;
        // M = R T R⁻¹ with T the translation by 2t along the real axis, R the move 0 → 0.3 i
        let t = Float::with_val(prec, 14);
        let (ch, sh) = (Float::with_val(prec, t.cosh_ref()), Float::with_val(prec, t.sinh_ref()));
        let tr = [C::with_val(prec, &ch), C::with_val(prec, &sh), C::with_val(prec, &sh), C::with_val(prec, &ch)];
        let p = C::with_val(prec, (0.0, 0.3));
        let pc = C::with_val(prec, p.conj_ref());
        let r = [C::with_val(prec, 1), p.clone(), pc.clone(), C::with_val(prec, 1)];
        let ri = [C::with_val(prec, 1), C::with_val(prec, -&p), C::with_val(prec, -&pc), C::with_val(prec, 1)];
        let mul = |x: &[C; 4], y: &[C; 4]| -> [C; 4] {
            [
                C::with_val(prec, &x[0] * &y[0]) + C::with_val(prec, &x[1] * &y[2]),
                C::with_val(prec, &x[0] * &y[1]) + C::with_val(prec, &x[1] * &y[3]),
                C::with_val(prec, &x[2] * &y[0]) + C::with_val(prec, &x[3] * &y[2]),
                C::with_val(prec, &x[2] * &y[1]) + C::with_val(prec, &x[3] * &y[3]),
            ]
        };
        let m = mul(&mul(&r, &tr), &ri);
        let hi: Mobius = std::array::from_fn(|k| [m[k].real().to_f64(), m[k].imag().to_f64()]);
        let lo: Mobius = std::array::from_fn(|k| {
            [Float::with_val(prec, m[k].real() - hi[k][0]).to_f64(), Float::with_val(prec, m[k].imag() - hi[k][1]).to_f64()]
        });
        let big = hi.iter().flatten().fold(0.0f64, |a, &x| a.max(x.abs()));
        // a source near the circle on the repelling side (R of a point at distance 14 from
        // the origin, 1e-7 rad off the axis, ≈ 0.06 from it), rounded to f64, and its exact image (at distance
        // ≈ 14 on the other side: δ ≈ 1.7e-6)
        let x0 = C::with_val(prec, (-(7f64.tanh()) * 1e-7f64.cos(), 7f64.tanh() * 1e-7f64.sin()));
        let s0 = C::with_val(prec, C::with_val(prec, &r[0] * &x0) + &r[1]) / C::with_val(prec, C::with_val(prec, &r[2] * &x0) + &r[3]);
        let z = [s0.real().to_f64(), s0.imag().to_f64()];
        let zc = C::with_val(prec, (z[0], z[1]));
        let w = C::with_val(prec, C::with_val(prec, &m[0] * &zc) + &m[1]) / C::with_val(prec, C::with_val(prec, &m[2] * &zc) + &m[3]);
        let image = [w.real().to_f64(), w.imag().to_f64()];
        let copy = CutCopy { source: z, image, generator: 0, inverse: false };
        let f64_check = layout_consistency(&[copy], Transformations::Disk(&[hi]), 1e-9);
        let dd_check = layout_consistency(&[copy], Transformations::DiskDd(&[[hi, lo]]), 1e-9);
        eprintln!("entries {big:.3e}: f64 pairing {:.3e}, double-double {:.3e}", f64_check.value, dd_check.value);
        assert!(big > 1e5, "{big:e}");
        assert!(!f64_check.pass, "the f64 rounding of the pairing should show: {}", f64_check.value);
        assert!(dd_check.pass && dd_check.value < 1e-10, "{}", dd_check.value);
        // the inverse direction (adjugate) from the image back to the source
        let back = layout_consistency(&[CutCopy { source: image, image: z, generator: 0, inverse: true }], Transformations::DiskDd(&[[hi, lo]]), 1e-9);
        assert!(back.pass, "inverse: {}", back.value);
        // planted: the image moved by 1e-8 hyperbolic along its radius
        let rr = (image[0] * image[0] + image[1] * image[1]).sqrt();
        let s = (rr.atanh() - 0.5e-8).tanh() / rr;
        let moved = CutCopy { image: [image[0] * s, image[1] * s], ..copy };
        let bad = layout_consistency(&[moved], Transformations::DiskDd(&[[hi, lo]]), 1e-9);
        assert!(!bad.pass, "a copy moved by 1e-8 passed: {}", bad.value);
        // a missing generator is a failed check, not a panic
        assert!(!layout_consistency(&[CutCopy { generator: 3, ..copy }], Transformations::DiskDd(&[[hi, lo]]), 1e-9).pass);
    }
}

#[cfg(test)]
mod compensated_apply_tests {
    use super::*;

    /// `m(z)` in 512-bit arithmetic from the same f64 inputs, rounded once.
    fn reference(m: &Mobius, z: [f64; 2]) -> [f64; 2] {
        use rug::Complex as C;
        let c = |p: [f64; 2]| C::with_val(512, (p[0], p[1]));
        let zz = c(z);
        let num = C::with_val(512, &c(m[0]) * &zz) + c(m[1]);
        let den = C::with_val(512, &c(m[2]) * &zz) + c(m[3]);
        let w = C::with_val(512, num / den);
        [w.real().to_f64(), w.imag().to_f64()]
    }

    /// A translation along the real axis by 32 (entries cosh 16 ≈ 4.4e6) carries a point at
    /// δ = 1 − |z| ≈ 2.3e-7 on one side of the circle to the other: the compensated apply is
    /// within 8 ε/δ (hyperbolic; the image's own rounding is about ε/δ) of the 512-bit image of the same f64 inputs, the plain formula
    /// (planted) is not; and layout_consistency passes the true copy at 1e-9 and fails it moved
    /// by 1e-8 along the axis.
    #[test]
    fn compensated_apply_resolves_a_far_translation_and_the_check_catches_a_moved_copy() {
        let (ch, sh) = (16f64.cosh(), 16f64.sinh());
        let m: Mobius = [[ch, 0.0], [sh, 0.0], [sh, 0.0], [ch, 0.0]];
        // a point off the axis too, so the imaginary parts take part
        let z = [-(8f64.tanh()) * 1e-8f64.cos(), 8f64.tanh() * 1e-8f64.sin()];
        let r = reference(&m, z);
        let delta = 1.0 - (r[0] * r[0] + r[1] * r[1]).sqrt();
        let bound = 8.0 * f64::EPSILON / delta;
        let comp = poincare_distance(apply(&m, z), r).unwrap();
        let x = to_m2(&m);
        let zc = Complex::from_pair(z);
        let plain = poincare_distance(x[0].mul(zc).add(x[1]).div(x[2].mul(zc).add(x[3])).pair(), r).unwrap_or(f64::INFINITY);
        eprintln!("delta {delta:.3e}: compensated {comp:.3e}, plain {plain:.3e}, bound {bound:.3e}");
        assert!(delta < 1e-6, "{delta:e}");
        assert!(comp <= bound, "compensated {comp:e} > {bound:e}");
        assert!(plain > 10.0 * bound, "the plain formula should miss: {plain:e} vs {bound:e}");
        let ok = layout_consistency(&[CutCopy { source: z, image: r, generator: 0, inverse: false }], Transformations::Disk(&[m]), 1e-9);
        assert!(ok.pass, "{}", ok.value);
        // the image moved by 1e-8 hyperbolic towards the origin along its radius
        let rr = (r[0] * r[0] + r[1] * r[1]).sqrt();
        let t = (rr.atanh() - 0.5e-8).tanh() / rr;
        let moved = [r[0] * t, r[1] * t];
        let bad = layout_consistency(&[CutCopy { source: z, image: moved, generator: 0, inverse: false }], Transformations::Disk(&[m]), 1e-9);
        assert!(!bad.pass, "a copy moved by 1e-8 passed: {}", bad.value);
    }
}
