//! The 256-bit ([`HP_BITS`]) side of the deck groups (module doc of [`super`], "Precision"):
//! 2×2 complex matrices in MPFR ([`HpMatrix`]), the two-point disk automorphism built from
//! f64 points without rounding them ([`disk_two_point_hp`]), products, inverses, SU(1,1)
//! normalisation and rounding (to f64 or double-double), distances, frames and axes.
use super::{su11_projection, Mobius, C64};

/// [`disk_two_point`] evaluated in 256-bit arithmetic (rug/MPFR) from the f64 points (not
/// rounded). Side pairings of a domain that reaches close to the unit circle
/// (`1 − |p| ≈ 10⁻⁷` for a genus-3 domain) need it: in f64, `1 − p̄q` cancels to the size
/// of `1 − |p|`, and the error of the composed matrix grows like `ε/(1 − |p|)`, which the
/// relation product over `4g` generators then amplifies to O(1).
/// `M = [[1, p₂], [p̄₂, 1]] · diag(s, s̄) · [[1, −p], [−p̄, 1]] / √((1 − |p|²)(1 − |p₂|²))` with
/// `s² = e^{iφ}` the rotation taking the direction of `T_p(q)` onto that of `T_{p₂}(q₂)`.
pub fn disk_two_point_hp(p: C64, q: C64, p2: C64, q2: C64) -> Option<HpMatrix> {
    use rug::{Complex, Float};
    let prec = HP_BITS;
    let c = |z: C64| Complex::with_val(prec, (z.re, z.im));
    let (pm, qm, p2m, q2m) = (c(p), c(q), c(p2), c(q2));
    let one = Complex::with_val(prec, 1);
    let t = |a: &Complex, z: &Complex| -> Complex {
        let num = Complex::with_val(prec, z - a);
        let ac = Complex::with_val(prec, a.conj_ref());
        let den = Complex::with_val(prec, &one - Complex::with_val(prec, &ac * z));
        Complex::with_val(prec, &num / &den)
    };
    let (u1, u2) = (t(&pm, &qm), t(&p2m, &q2m));
    let n1 = Float::with_val(prec, u1.abs_ref());
    let n2 = Float::with_val(prec, u2.abs_ref());
    if n1.is_zero() || n2.is_zero() || !n1.is_finite() || !n2.is_finite() {
        return None;
    }
    // e^{iφ} = (u2/|u2|)·conj(u1/|u1|)
    let u1c = Complex::with_val(prec, u1.conj_ref());
    let e = Complex::with_val(prec, &u2 * &u1c) / Float::with_val(prec, &n1 * &n2);
    let sq = e.sqrt();
    let sc = Complex::with_val(prec, sq.conj_ref());
    let r1 = Float::with_val(prec, 1 - Float::with_val(prec, pm.norm_ref()));
    let r2 = Float::with_val(prec, 1 - Float::with_val(prec, p2m.norm_ref()));
    if !r1.is_sign_positive() || r1.is_zero() || !r2.is_sign_positive() || r2.is_zero() {
        return None;
    }
    let k = Float::with_val(prec, &r1 * &r2).sqrt().recip();
    // A = [[1, p2], [p̄2, 1]]·diag(s, s̄) = [[s, p2 s̄], [p̄2 s, s̄]]
    let a11 = sq.clone();
    let a12 = Complex::with_val(prec, &p2m * &sc);
    let p2c = Complex::with_val(prec, p2m.conj_ref());
    let a21 = Complex::with_val(prec, &p2c * &sq);
    let a22 = sc.clone();
    let mp = Complex::with_val(prec, -&pm);
    let mpc = -Complex::with_val(prec, pm.conj_ref());
    // A·[[1, −p], [−p̄, 1]]
    let m11 = Complex::with_val(prec, &a11 + Complex::with_val(prec, &a12 * &mpc));
    let m12 = Complex::with_val(prec, Complex::with_val(prec, &a11 * &mp) + &a12);
    let m21 = Complex::with_val(prec, &a21 + Complex::with_val(prec, &a22 * &mpc));
    let m22 = Complex::with_val(prec, Complex::with_val(prec, &a21 * &mp) + &a22);
    let f = |z: Complex| -> Complex { z * &k };
    Some([f(m11), f(m12), f(m21), f(m22)])
}

/// Working precision (bits) of the side-pairing and generator products in H².
pub const HP_BITS: u32 = 256;

/// A 2×2 complex matrix `[a, b, c, d]` in [`HP_BITS`]-bit arithmetic.
pub type HpMatrix = [rug::Complex; 4];

/// The identity in [`HpMatrix`] form.
pub fn hp_identity() -> HpMatrix {
    let c = |x: i32| rug::Complex::with_val(HP_BITS, x);
    [c(1), c(0), c(0), c(1)]
}

/// An f64 Möbius matrix in [`HpMatrix`] form (exact).
pub fn hp_from(m: &Mobius) -> HpMatrix {
    let c = |z: C64| rug::Complex::with_val(HP_BITS, (z.re, z.im));
    let e = m.entries();
    [c(e[0]), c(e[1]), c(e[2]), c(e[3])]
}

/// The matrix product `x·y`.
pub fn hp_mul(x: &HpMatrix, y: &HpMatrix) -> HpMatrix {
    let p = |a: &rug::Complex, b: &rug::Complex, c: &rug::Complex, d: &rug::Complex| {
        rug::Complex::with_val(HP_BITS, a * b) + rug::Complex::with_val(HP_BITS, c * d)
    };
    [
        p(&x[0], &y[0], &x[1], &y[2]),
        p(&x[0], &y[1], &x[1], &y[3]),
        p(&x[2], &y[0], &x[3], &y[2]),
        p(&x[2], &y[1], &x[3], &y[3]),
    ]
}

/// The inverse of a det-1 matrix: `[d, −b, −c, a]`.
pub fn hp_inverse(x: &HpMatrix) -> HpMatrix {
    [x[3].clone(), -x[1].clone(), -x[2].clone(), x[0].clone()]
}

/// Round to f64 (a [`Mobius`], normalised to det 1); `None` when singular or not finite.
pub fn hp_round(x: &HpMatrix) -> Option<Mobius> {
    let f = |z: &rug::Complex| C64::new(z.real().to_f64(), z.imag().to_f64());
    Mobius::new(f(&x[0]), f(&x[1]), f(&x[2]), f(&x[3])).ok()
}

/// The SU(1,1) form `[[α, β], [β̄, ᾱ]]/√(|α|² − |β|²)` of an approximate disk automorphism
/// (as [`su11_projection`], sign fixed first), formed and normalised in [`HP_BITS`]-bit
/// arithmetic: returns the normalised 256-bit matrix and its f64 rounding (α and β correctly
/// rounded, stored in exact SU(1,1) form). [`su11_projection`] of the f64-rounded matrix would
/// instead cancel `ε·E²` in `|α|² − |β|²` for entries `E` (2.6e-3 at `E` = 4.9e6, a boundary
/// class of length 25.5 read 25.5076 for 25.5114), and fails once `E` passes ~1e8. `None`
/// unless `|α| > |β|` in 256-bit.
pub fn hp_su11(x: &HpMatrix) -> Option<(HpMatrix, Mobius)> {
    let c = |z: &rug::Complex| rug::Complex::with_val(HP_BITS, z);
    let conj = |z: &rug::Complex| rug::Complex::with_val(HP_BITS, z.conj_ref());
    let (mut a, mut b, mut cc, mut d) = (c(&x[0]), c(&x[1]), c(&x[2]), c(&x[3]));
    let plus = rug::Complex::with_val(HP_BITS, &d + &conj(&a));
    let minus = rug::Complex::with_val(HP_BITS, &d - &conj(&a));
    if rug::Float::with_val(HP_BITS, plus.abs_ref()) < rug::Float::with_val(HP_BITS, minus.abs_ref()) {
        a = -a;
        b = -b;
        cc = -cc;
        d = -d;
    }
    let al = rug::Complex::with_val(HP_BITS, &a + &conj(&d)) / 2u32;
    let be = rug::Complex::with_val(HP_BITS, &b + &conj(&cc)) / 2u32;
    // `norm` is |z|², so q = |α|² − |β|²
    let q = rug::Float::with_val(HP_BITS, al.norm_ref()) - rug::Float::with_val(HP_BITS, be.norm_ref());
    if !(q.is_finite() && q > 0) {
        return None;
    }
    let k = q.sqrt().recip();
    let al = rug::Complex::with_val(HP_BITS, &al * &k);
    let be = rug::Complex::with_val(HP_BITS, &be * &k);
    let f = |z: &rug::Complex| C64::new(z.real().to_f64(), z.imag().to_f64());
    let (fa, fb) = (f(&al), f(&be));
    if !(fa.re.is_finite() && fa.im.is_finite() && fb.re.is_finite() && fb.im.is_finite()) {
        return None;
    }
    let hm = [c(&al), c(&be), conj(&be), conj(&al)];
    Some((hm, Mobius::from_normalized_unchecked(fa, fb, fb.conj(), fa.conj())))
}

/// The entries of `x` rounded to double-double (`[hi, lo]`, `hi + lo` per real and imaginary
/// part; `None` if one is not finite), for verify's double-double consistency check.
pub fn hp_round_dd(x: &HpMatrix) -> Option<[[[f64; 2]; 4]; 2]> {
    let split = |v: &rug::Float| -> [f64; 2] {
        let hi = v.to_f64();
        let lo = rug::Float::with_val(HP_BITS, v - hi).to_f64();
        [hi, lo]
    };
    let mut hi = [[0.0f64; 2]; 4];
    let mut lo = [[0.0f64; 2]; 4];
    for (k, z) in x.iter().enumerate() {
        let (re, im) = (split(z.real()), split(z.imag()));
        hi[k] = [re[0], im[0]];
        lo[k] = [re[1], im[1]];
    }
    hi.iter().chain(&lo).flatten().all(|v| v.is_finite()).then_some([hi, lo])
}

/// `min(‖M − I‖_F, ‖M + I‖_F)` evaluated in [`HP_BITS`]-bit arithmetic, rounded to f64.
pub fn hp_distance_to_identity(x: &HpMatrix) -> f64 {
    let fro = |s: i32| {
        let mut acc = rug::Float::with_val(HP_BITS, 0);
        for (i, z) in x.iter().enumerate() {
            let mut y = z.clone();
            if i == 0 || i == 3 {
                y -= s;
            }
            acc += rug::Float::with_val(HP_BITS, y.norm_ref());
        }
        acc.sqrt().to_f64()
    };
    fro(1).min(fro(-1))
}

/// `T(z) = e^{iφ}(z − p)/(1 − p̄z)` and `T⁻¹` in [`HpMatrix`] form (det 1):
/// `T = [[s, −s p], [−s̄ p̄, s̄]]/√(1 − |p|²)`, `s² = e^{iφ}` (`rot`, |rot| = 1).
/// `None` unless `|p| < 1`.
pub fn hp_frame(p: C64, rot: C64) -> Option<(HpMatrix, HpMatrix)> {
    use rug::{Complex, Float};
    let prec = HP_BITS;
    let pm = Complex::with_val(prec, (p.re, p.im));
    let pc = Complex::with_val(prec, pm.conj_ref());
    let s = Complex::with_val(prec, (rot.re, rot.im)).sqrt();
    let sc = Complex::with_val(prec, s.conj_ref());
    let r = Float::with_val(prec, 1 - Float::with_val(prec, pm.norm_ref()));
    if !r.is_sign_positive() || r.is_zero() {
        return None;
    }
    let k = r.sqrt().recip();
    let t = [
        Complex::with_val(prec, &s * &k),
        -Complex::with_val(prec, &s * &pm) * &k,
        -Complex::with_val(prec, &sc * &pc) * &k,
        Complex::with_val(prec, &sc * &k),
    ];
    let ti = hp_inverse(&t);
    Some((t, ti))
}

/// Hyperbolic distance (curvature −1) between `m(za)` and `zb`, with `m(za)` and the
/// pseudo-distance `|(u − v)/(1 − ū v)|` evaluated in [`HP_BITS`]-bit arithmetic.
pub fn hp_disk_mismatch(m: &HpMatrix, za: C64, zb: C64) -> f64 {
    use rug::{Complex, Float};
    let prec = HP_BITS;
    let z = Complex::with_val(prec, (za.re, za.im));
    let v = Complex::with_val(prec, (zb.re, zb.im));
    let num = Complex::with_val(prec, &m[0] * &z) + &m[1];
    let den = Complex::with_val(prec, &m[2] * &z) + &m[3];
    let u = Complex::with_val(prec, &num / &den);
    let uc = Complex::with_val(prec, u.conj_ref());
    let den2 = Complex::with_val(prec, 1 - Complex::with_val(prec, &uc * &v));
    let r = Complex::with_val(prec, Complex::with_val(prec, &u - &v) / &den2);
    let x = Float::with_val(prec, r.abs_ref()).to_f64();
    if x < 1.0 {
        2.0 * x.atanh()
    } else {
        f64::INFINITY
    }
}

/// [`disk_two_point`] evaluated in [`HP_BITS`]-bit arithmetic and rounded once to f64 (exact
/// SU(1,1) form); see [`disk_two_point_hp`].
pub fn disk_two_point_precise(p: C64, q: C64, p2: C64, q2: C64) -> Option<Mobius> {
    su11_projection(&hp_round(&disk_two_point_hp(p, q, p2, q2)?)?)
}

/// The fixed points `(repelling, attracting)` of a hyperbolic [`HpMatrix`] acting on the
/// disk, normalised onto the unit circle, in [`HP_BITS`]-bit arithmetic: the roots of
/// `c z² + (d − a) z − b = 0`, the attracting one with `|c z + d| > 1` (`m'(z) = (c z + d)⁻²`). `None` unless
/// `c ≠ 0` and the discriminant is nonzero.
pub fn hp_axis(m: &HpMatrix) -> Option<(rug::Complex, rug::Complex)> {
    use rug::{Complex, Float};
    let prec = HP_BITS;
    let [a, b, c, d] = m;
    if c.real().is_zero() && c.imag().is_zero() {
        return None;
    }
    let amd = Complex::with_val(prec, a - d);
    let disc = Complex::with_val(prec, &amd * &amd) + Complex::with_val(prec, Complex::with_val(prec, b * c) * 4);
    let s = disc.sqrt();
    if s.real().is_zero() && s.imag().is_zero() {
        return None;
    }
    let two_c = Complex::with_val(prec, c * 2);
    let r1 = Complex::with_val(prec, Complex::with_val(prec, &amd + &s) / &two_c);
    let r2 = Complex::with_val(prec, Complex::with_val(prec, &amd - &s) / &two_c);
    let unit = |z: Complex| -> Option<Complex> {
        let n = Float::with_val(prec, z.abs_ref());
        if n.is_zero() || !n.is_finite() {
            return None;
        }
        Some(z / n)
    };
    let (r1, r2) = (unit(r1)?, unit(r2)?);
    let gain = |z: &Complex| Float::with_val(prec, Complex::with_val(prec, Complex::with_val(prec, c * z) + d).abs_ref());
    // m'(z) = 1/(c z + d)² (det 1): attracting where |c z + d| > 1
    if gain(&r1) > gain(&r2) {
        Some((r2, r1))
    } else {
        Some((r1, r2))
    }
}

/// `m(z)` in [`HP_BITS`]-bit arithmetic.
pub fn hp_apply(m: &HpMatrix, z: &rug::Complex) -> rug::Complex {
    let prec = HP_BITS;
    let num = rug::Complex::with_val(prec, &m[0] * z) + &m[1];
    let den = rug::Complex::with_val(prec, &m[2] * z) + &m[3];
    num / den
}

/// Round a high-precision complex number to f64.
pub fn hp_to_c64(z: &rug::Complex) -> C64 {
    C64::new(z.real().to_f64(), z.imag().to_f64())
}
