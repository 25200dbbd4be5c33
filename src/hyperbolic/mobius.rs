//! Möbius transformations `z ↦ (az + b)/(cz + d)` as elements of PSL(2, C), and
//! anti-Möbius maps `z ↦ M(z̄)` (reflections).
//!
//! A [`Mobius`] stores its matrix normalised to `det = 1` (up to rounding: the stored f64
//! matrix has `det ≈ 1`; the classification below is that of the stored matrix as a
//! projective element, so it does not depend on the normalisation). The disk automorphisms
//! of §4.3.3, `z ↦ e^{iθ}(z − z0)/(1 − z̄0 z)`, are built by [`Mobius::disk_automorphism`].
//!
//! **Classification** ([`Mobius::classify`]) is a certified decision. For the stored matrix
//! with trace `t` and determinant `δ`, the projective invariant is `κ = t²/δ` (`= tr²` when
//! `det = 1`). The map is the identity when `b = c = 0`, `a = d`; otherwise elliptic when `κ`
//! is real in `[0, 4)`, parabolic when `κ = 4`, hyperbolic when `κ` is real `> 4`, and
//! loxodromic otherwise (`κ` not real, or real `< 0`). The three signs `Im(t² δ̄)`,
//! `Re(t² δ̄)` and `Re(t² δ̄) − 4|δ|²` are polynomials of degree 4 in the eight f64 parts of
//! the entries: each is decided by an f64 evaluation with an a-priori error bound
//! (`|fl(p) − p| ≤ γ₆·p̂`, `p̂` the same polynomial on absolute values), and, when that does
//! not separate it from 0, exactly in rational arithmetic (GMP). Two structured cases skip
//! the degree-4 polynomials: the disk-automorphism storage `[[a, b], [b̄, ā]]` (every
//! [`Mobius::disk_automorphism`], reflection product and their compositions), where the
//! decision reduces to the signs of `|a|² − |b|²` and `|b|² − (Im a)²`, and exactly real
//! traces, where it reduces to degree-2 signs; both are decided by an f64 filter and, if
//! needed, exactly by two-product expansions (no rational arithmetic).
// Negated comparisons (`!(x > 0.0)`) are deliberate: they also reject NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
use super::complex::{CBall, Point, C64};
use super::poincare::{inside_disk, one_minus_norm_sqr, Geodesic, PoincareError};
use crate::exact::{Sign, Stage};
use rug::Rational;
use thiserror::Error;

/// Errors building or using a Möbius transformation.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MobiusError {
    /// An entry is NaN or infinite.
    #[error("matrix entry {entry} = {value} is not finite")]
    NonFinite {
        /// Which entry (`"a"`, `"b"`, `"c"`, `"d"`).
        entry: &'static str,
        /// Its value.
        value: C64,
    },
    /// `ad − bc` is not certified non-zero in f64.
    #[error("matrix is singular: det = {det} is not certified non-zero")]
    Singular {
        /// The computed determinant (before normalisation).
        det: C64,
    },
    /// Two of the three points given to [`Mobius::from_three_points`] coincide.
    #[error("the {side} points {i} and {j} coincide")]
    CoincidentPoints {
        /// `"source"` or `"target"`.
        side: &'static str,
        /// Index of the first point.
        i: usize,
        /// Index of the second point.
        j: usize,
    },
    /// The centre `z0` of a disk automorphism is not strictly inside the unit disk.
    #[error("z0 = {z0} is not strictly inside the unit disk")]
    NotInsideDisk {
        /// The offending point.
        z0: C64,
    },
    /// The operation needs a hyperbolic element.
    #[error("the transformation is {kind:?}, not hyperbolic")]
    NotHyperbolic {
        /// Its certified kind.
        kind: MobiusKind,
    },
    /// The operation needs a disk automorphism (matrix `±[[α, β], [β̄, ᾱ]]`).
    #[error("the transformation does not preserve the unit disk")]
    NotDiskAutomorphism,
    /// A geodesic operation failed.
    #[error(transparent)]
    Geodesic(#[from] PoincareError),
}

/// The conjugacy type of a Möbius transformation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum MobiusKind {
    /// The identity map.
    Identity,
    /// `tr² ∈ [0, 4)`: a rotation about a fixed point.
    Elliptic,
    /// `tr² = 4`, not the identity: one fixed point.
    Parabolic,
    /// `tr² ∈ (4, ∞)`: a translation along its axis.
    Hyperbolic,
    /// `tr² ∉ [0, ∞)`: a screw motion (never a disk automorphism).
    Loxodromic,
}

/// A certified classification and the stage that decided it ([`Stage::Filter`] or
/// [`Stage::Exact`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Classification {
    /// The kind.
    pub kind: MobiusKind,
    /// The deciding stage (the most expensive one used).
    pub stage: Stage,
}

/// The fixed points of a Möbius transformation.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum FixedPoints {
    /// The identity fixes every point.
    All,
    /// A parabolic element has one fixed point.
    One(Point),
    /// Two fixed points. For hyperbolic and loxodromic elements, `(attracting, repelling)`:
    /// `φⁿ(z) →` the first and `φ⁻ⁿ(z) →` the second. For elliptic ones, no particular order.
    Two(Point, Point),
}

/// A Möbius transformation `z ↦ (az + b)/(cz + d)`, an element of PSL(2, C), stored with
/// `det ≈ 1`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Mobius {
    a: C64,
    b: C64,
    c: C64,
    d: C64,
}

const U: f64 = f64::EPSILON / 2.0;

impl Default for Mobius {
    fn default() -> Mobius {
        Mobius::IDENTITY
    }
}

impl Mobius {
    /// The identity.
    pub const IDENTITY: Mobius = Mobius { a: C64::ONE, b: C64::ZERO, c: C64::ZERO, d: C64::ONE };

    /// The map `(az + b)/(cz + d)`, normalised to `det = 1` (entries are first scaled by a
    /// power of two, then divided by `√det`; a matrix with `det` exactly 1 is stored as
    /// given). Errors for non-finite entries or a determinant not certified non-zero.
    pub fn new(a: C64, b: C64, c: C64, d: C64) -> Result<Mobius, MobiusError> {
        for (entry, value) in [("a", a), ("b", b), ("c", c), ("d", d)] {
            if !value.is_finite() {
                return Err(MobiusError::NonFinite { entry, value });
            }
        }
        let m = Mobius { a, b, c, d };
        let det0 = m.det();
        if det0 == C64::ONE {
            return Ok(m);
        }
        // power-of-two scaling (exact) so that the largest part is about 1
        let big = a.linf().max(b.linf()).max(c.linf()).max(d.linf());
        if big == 0.0 {
            return Err(MobiusError::Singular { det: det0 });
        }
        let s = pow2_near_inverse(big);
        let (a, b, c, d) = (a.scale(s), b.scale(s), c.scale(s), d.scale(s));
        let det = a * d - b * c;
        let bound = 4.0 * U * (a.l1() * d.l1() + b.l1() * c.l1()) + f64::MIN_POSITIVE;
        if !(det.linf() > bound) || !det.is_finite() {
            return Err(MobiusError::Singular { det: det0 });
        }
        let r = det.sqrt();
        let m = Mobius { a: a / r, b: b / r, c: c / r, d: d / r };
        for (entry, value) in [("a", m.a), ("b", m.b), ("c", m.c), ("d", m.d)] {
            if !value.is_finite() {
                return Err(MobiusError::NonFinite { entry, value });
            }
        }
        Ok(m)
    }

    /// Store an already normalised matrix (crate-internal constructions with `det = 1` by
    /// formula).
    pub(crate) fn from_normalized_unchecked(a: C64, b: C64, c: C64, d: C64) -> Mobius {
        Mobius { a, b, c, d }
    }

    /// The disk automorphism `z ↦ e^{iθ}(z − z0)/(1 − z̄0 z)` (§4.3.3) for `|z0| < 1`
    /// (certified), as the matrix `[[e^{iθ/2}, −e^{iθ/2}z0], [−e^{−iθ/2}z̄0, e^{−iθ/2}]]/√(1−|z0|²)`.
    pub fn disk_automorphism(theta: f64, z0: C64) -> Result<Mobius, MobiusError> {
        if !theta.is_finite() {
            return Err(MobiusError::NonFinite { entry: "theta", value: C64::real(theta) });
        }
        if inside_disk(z0) != Sign::Positive {
            return Err(MobiusError::NotInsideDisk { z0 });
        }
        let k = 1.0 / one_minus_norm_sqr(z0).sqrt();
        let e = C64::cis(0.5 * theta);
        let ec = e.conj();
        Ok(Mobius { a: e.scale(k), b: -(e * z0).scale(k), c: -(ec * z0.conj()).scale(k), d: ec.scale(k) })
    }

    /// The unique Möbius map sending `from[k]` to `to[k]` (k = 0, 1, 2), points of the
    /// extended plane (∞ allowed). It is `T_to^{-1} ∘ T_from`, where `T_p` sends
    /// `(p0, p1, p2)` to `(0, 1, ∞)`: in homogeneous coordinates `[z, w] = z_x w_y − w_x z_y`,
    /// `T_p(z) = [z, p0]·[p1, p2] / ([z, p2]·[p1, p0])`.
    pub fn from_three_points(from: [Point; 3], to: [Point; 3]) -> Result<Mobius, MobiusError> {
        let tf = Mobius::to_zero_one_infinity(from, "source")?;
        let tt = Mobius::to_zero_one_infinity(to, "target")?;
        Ok(tt.inverse().compose(&tf))
    }

    /// The map sending `(p0, p1, p2)` to `(0, 1, ∞)`.
    pub fn to_zero_one_infinity(p: [Point; 3], side: &'static str) -> Result<Mobius, MobiusError> {
        for (i, j) in [(0usize, 1usize), (0, 2), (1, 2)] {
            if p[i] == p[j] {
                return Err(MobiusError::CoincidentPoints { side, i, j });
            }
        }
        for (k, q) in p.iter().enumerate() {
            if let Point::Finite(z) = q {
                if !z.is_finite() {
                    return Err(MobiusError::NonFinite { entry: ["p0", "p1", "p2"][k], value: *z });
                }
            }
        }
        let h: Vec<(C64, C64)> = p.iter().map(|q| q.homogeneous()).collect();
        let br = |u: (C64, C64), v: (C64, C64)| u.0 * v.1 - v.0 * u.1;
        let k1 = br(h[1], h[2]);
        let k2 = br(h[1], h[0]);
        // [z, p0] = z·p0y − p0x ; [z, p2] = z·p2y − p2x
        let a = h[0].1 * k1;
        let b = -(h[0].0 * k1);
        let c = h[2].1 * k2;
        let d = -(h[2].0 * k2);
        Mobius::new(a, b, c, d)
    }

    /// Entry `a`.
    pub fn a(&self) -> C64 {
        self.a
    }
    /// Entry `b`.
    pub fn b(&self) -> C64 {
        self.b
    }
    /// Entry `c`.
    pub fn c(&self) -> C64 {
        self.c
    }
    /// Entry `d`.
    pub fn d(&self) -> C64 {
        self.d
    }
    /// `[a, b, c, d]`.
    pub fn entries(&self) -> [C64; 4] {
        [self.a, self.b, self.c, self.d]
    }
    /// Trace `a + d`.
    pub fn trace(&self) -> C64 {
        self.a + self.d
    }
    /// Determinant `ad − bc` of the stored matrix (≈ 1).
    pub fn det(&self) -> C64 {
        self.a * self.d - self.b * self.c
    }

    /// Composition `self ∘ other` (matrix product), renormalised when rounding has moved the
    /// determinant more than `64ε` from 1.
    pub fn compose(&self, o: &Mobius) -> Mobius {
        let m = Mobius {
            a: self.a * o.a + self.b * o.c,
            b: self.a * o.b + self.b * o.d,
            c: self.c * o.a + self.d * o.c,
            d: self.c * o.b + self.d * o.d,
        };
        let det = m.det();
        if (det - C64::ONE).l1() > 64.0 * f64::EPSILON && det.is_finite() && !det.is_zero() {
            let r = det.sqrt();
            Mobius { a: m.a / r, b: m.b / r, c: m.c / r, d: m.d / r }
        } else {
            m
        }
    }

    /// The inverse `[[d, −b], [−c, a]]` (exact: same determinant).
    pub fn inverse(&self) -> Mobius {
        Mobius { a: self.d, b: -self.b, c: -self.c, d: self.a }
    }

    /// Entrywise complex conjugate: the map `z ↦ conj(φ(z̄))`.
    pub fn conj(&self) -> Mobius {
        Mobius { a: self.a.conj(), b: self.b.conj(), c: self.c.conj(), d: self.d.conj() }
    }

    /// Image of a point of the extended plane (`φ(∞) = a/c`, `φ(−d/c) = ∞`); computed in
    /// homogeneous coordinates `[az + b : cz + d]`, `∞` when the denominator is 0 or the
    /// quotient overflows.
    pub fn apply(&self, p: Point) -> Point {
        match p {
            Point::Finite(z) => Point::from_homogeneous(self.a * z + self.b, self.c * z + self.d),
            Point::Infinity => Point::from_homogeneous(self.a, self.c),
        }
    }

    /// Plain f64 image of a finite point, `(az + b)/(cz + d)` (non-finite at the pole).
    #[inline]
    pub fn apply_c64(&self, z: C64) -> C64 {
        (self.a * z + self.b) / (self.c * z + self.d)
    }

    /// Certified image of a ball of points under the stored matrix: a ball containing
    /// `φ(z)` for every `z` in `z` (exact arithmetic on the stored entries), or `None` when
    /// the denominator `cz + d` is not certified non-zero on the ball (the image may contain ∞).
    #[inline]
    pub fn apply_ball(&self, z: CBall) -> Option<CBall> {
        let num = CBall::exact(self.a) * z + CBall::exact(self.b);
        let den = CBall::exact(self.c) * z + CBall::exact(self.d);
        if !den.excludes_zero() {
            return None;
        }
        let q = num / den;
        if q.is_finite() { Some(q) } else { None }
    }

    /// Certified image of an exact finite point under the stored matrix: a ball containing
    /// the exact `(az + b)/(cz + d)`, or `None` when `cz + d` is not certified non-zero.
    /// (A specialised, cheaper form of [`Mobius::apply_ball`] for an exact point.)
    #[inline]
    pub fn apply_certified(&self, z: C64) -> Option<CBall> {
        let n = self.a * z + self.b;
        let dd = self.c * z + self.d;
        let d2 = dd.norm_sqr();
        let inv = 1.0 / d2;
        let mid = (n * dd.conj()).scale(inv);
        // Rounding of numerator and denominator: |fl(xz + y) − (xz + y)| ≤ γ₂·l1(x)l1(z) + u·l1.
        let nz = z.l1();
        let ld = dd.l1();
        let rn = 2.5 * U * self.a.l1() * nz + U * n.l1();
        let rd = 2.5 * U * self.c.l1() * nz + U * ld;
        // Propagation with one reciprocal: L = l1(dd) ≥ |dd|, e = r_d·L, t = e/|dd|² < 1/4:
        // (r_n + q r_d)/(|dd| − r_d) ≤ (r_n + q r_d)·L/(|dd|² − e) ≤ (r_n + q r_d)·L·inv·(1 + 2.5t);
        // the midpoint's own rounding is ≤ 8u·|q| ≤ 16u·l1(mid). The final factor 1 + 64u covers
        // the rounding of this bound computation and q = l1(mid) vs |n/dd| (≤ 32u).
        let ldi = ld * inv;
        let t = rd * ldi;
        let q = mid.l1();
        // `t < 2⁻¹⁰` is required below, so `1 + 2.5t ≤ 1 + 2.5·2⁻¹⁰` is folded into a constant
        const K1: f64 = (1.0 + 2.5 / 1024.0) * (1.0 + 64.0 * U);
        const K2: f64 = 16.0 * U * (1.0 + 64.0 * U);
        let rad = (rn + q * rd) * ldi * K1 + q * K2 + 4.0 * f64::MIN_POSITIVE;
        if d2 > 1e-280 && d2 < 1e280 && t < 1.0 / 1024.0 && rad.is_finite() && mid.is_finite() {
            return Some(CBall::new(mid, rad));
        }
        // extreme magnitudes or a denominator near 0: the general ball division
        let rn = super::complex::up(2.5 * U * self.a.l1() * nz + U * n.l1());
        let rd = super::complex::up(2.5 * U * self.c.l1() * nz + U * ld);
        CBall::new(n, rn).checked_div(CBall::new(dd, rd))
    }

    /// Certified classification of the stored matrix (see the module documentation).
    pub fn classify(&self) -> Classification {
        let (a, b, c, d) = (self.a, self.b, self.c, self.d);
        if b.is_zero() && c.is_zero() && a == d {
            return Classification { kind: MobiusKind::Identity, stage: Stage::Filter };
        }
        if d == a.conj() && c == b.conj() {
            if let Some(cl) = classify_su11(a, b, false) {
                return cl;
            }
        } else if d == -a.conj() && c == -b.conj() {
            if let Some(cl) = classify_su11(a, b, true) {
                return cl;
            }
        }
        if a.im == -d.im {
            if let Some(cl) = classify_real_trace(a, b, c, d) {
                return cl;
            }
        }
        let f = filter_invariants(a, b, c, d);
        let mut stage = Stage::Filter;
        let mut exact: Option<[Sign; 3]> = None;
        let mut get = |k: usize| -> Sign {
            if let Some(s) = f[k] {
                return s;
            }
            stage = Stage::Exact;
            let e = exact.get_or_insert_with(|| exact_invariants(a, b, c, d));
            e[k]
        };
        let kind = if get(0) != Sign::Zero || get(1) == Sign::Negative {
            MobiusKind::Loxodromic
        } else {
            match get(2) {
                Sign::Negative => MobiusKind::Elliptic,
                Sign::Zero => MobiusKind::Parabolic,
                Sign::Positive => MobiusKind::Hyperbolic,
            }
        };
        Classification { kind, stage }
    }

    /// The eigenvalues `λ1, λ2` of the stored matrix with `|λ1| ≥ |λ2|` (stable formula:
    /// `λ1 = (t ± √(t² − 4δ))/2` with the sign avoiding cancellation, `λ2 = δ/λ1`).
    pub fn eigenvalues(&self) -> (C64, C64) {
        let t = self.trace();
        let det = self.det();
        let disc = t * t - det.scale(4.0);
        let mut s = disc.sqrt();
        if t.dot(s) < 0.0 {
            s = -s;
        }
        let l1 = (t + s).scale(0.5);
        let l2 = if l1.is_zero() { C64::ZERO } else { det / l1 };
        (l1, l2)
    }

    /// Eigenvector (as a point of the extended plane) for the eigenvalue `lambda`: the better
    /// conditioned of `[λ − d : c]` and `[b : λ − a]`.
    fn eigenpoint(&self, lambda: C64) -> Point {
        let v = (lambda - self.d, self.c);
        let w = (self.b, lambda - self.a);
        let nv = v.0.linf().max(v.1.linf());
        let nw = w.0.linf().max(w.1.linf());
        if nv >= nw { Point::from_homogeneous(v.0, v.1) } else { Point::from_homogeneous(w.0, w.1) }
    }

    /// The fixed points (the eigenvectors of the matrix). The count follows the certified
    /// classification (one for parabolic elements); the points themselves are f64
    /// constructions.
    pub fn fixed_points(&self) -> FixedPoints {
        let kind = self.classify().kind;
        if kind == MobiusKind::Identity {
            return FixedPoints::All;
        }
        let (l1, l2) = self.eigenvalues();
        if kind == MobiusKind::Parabolic {
            let l = (self.trace()).scale(0.5);
            return FixedPoints::One(self.eigenpoint(l));
        }
        FixedPoints::Two(self.eigenpoint(l1), self.eigenpoint(l2))
    }

    /// True when the matrix is `±[[α, β], [β̄, ᾱ]]` up to `rel_tol·(|a|+|b|)`, i.e. the map
    /// preserves the unit disk (and has `|α| > |β|`).
    pub fn is_disk_automorphism(&self, rel_tol: f64) -> bool {
        let scale = self.a.l1() + self.b.l1();
        let tol = rel_tol * scale;
        let plus = (self.d - self.a.conj()).l1() <= tol && (self.c - self.b.conj()).l1() <= tol;
        let minus = (self.d + self.a.conj()).l1() <= tol && (self.c + self.b.conj()).l1() <= tol;
        (plus || minus) && self.a.abs() > self.b.abs()
    }

    /// The axis of a hyperbolic disk automorphism (§4.3.3): the geodesic through its two
    /// fixed points on the unit circle, which it translates along by
    /// [`Mobius::translation_length`]. Errors when the map is not (certified) hyperbolic or
    /// not a disk automorphism (tolerance `1e-9`).
    pub fn axis(&self) -> Result<Geodesic, MobiusError> {
        let kind = self.classify().kind;
        if kind != MobiusKind::Hyperbolic {
            return Err(MobiusError::NotHyperbolic { kind });
        }
        if !self.is_disk_automorphism(1e-9) {
            return Err(MobiusError::NotDiskAutomorphism);
        }
        match self.fixed_points() {
            FixedPoints::Two(Point::Finite(p), Point::Finite(q)) => Ok(Geodesic::from_endpoints(p, q)?),
            _ => Err(MobiusError::NotDiskAutomorphism),
        }
    }

    /// Translation length `2·acosh(|tr|/2)` (curvature −1; trace of the matrix normalised
    /// by `√|det|`) of a (certified) hyperbolic element; `None` otherwise.
    pub fn translation_length(&self) -> Option<f64> {
        if self.classify().kind != MobiusKind::Hyperbolic {
            return None;
        }
        let t = self.trace().abs() / self.det().abs().sqrt();
        Some(2.0 * (0.5 * t).max(1.0).acosh())
    }

    /// Image of a geodesic under a disk automorphism (the geodesic through the images of its
    /// ideal endpoints).
    pub fn map_geodesic(&self, g: &Geodesic) -> Result<Geodesic, MobiusError> {
        let (p, q) = g.endpoints();
        match (self.apply(Point::Finite(p)), self.apply(Point::Finite(q))) {
            (Point::Finite(p), Point::Finite(q)) => Ok(Geodesic::from_endpoints(p, q)?),
            _ => Err(MobiusError::NotDiskAutomorphism),
        }
    }
}

impl std::ops::Mul for Mobius {
    type Output = Mobius;
    /// `self ∘ o`.
    fn mul(self, o: Mobius) -> Mobius {
        self.compose(&o)
    }
}

/// An anti-Möbius map `z ↦ m(z̄)` (orientation reversing; e.g. a reflection in a geodesic).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct AntiMobius {
    /// The Möbius part: the map is `z ↦ m(z̄)`.
    pub m: Mobius,
}

impl AntiMobius {
    /// Image of a point (`∞ ↦ m(∞)`).
    pub fn apply(&self, p: Point) -> Point {
        match p {
            Point::Finite(z) => self.m.apply(Point::Finite(z.conj())),
            Point::Infinity => self.m.apply(Point::Infinity),
        }
    }
    /// The composition `self ∘ other` of two anti-Möbius maps, a Möbius map:
    /// `z ↦ m1(conj(m2(z̄))) = (m1 · conj(m2))(z)`.
    pub fn compose(&self, other: &AntiMobius) -> Mobius {
        self.m.compose(&other.m.conj())
    }
    /// The composition `self ∘ φ` with a Möbius map φ: `z ↦ m(conj(φ(z))) = (m·conj φ)(z̄)`.
    pub fn compose_mobius(&self, phi: &Mobius) -> AntiMobius {
        AntiMobius { m: self.m.compose(&phi.conj()) }
    }
}

/// Power of two `2^-k` with `x·2^-k ∈ [0.5, 2)` (x > 0 finite).
fn pow2_near_inverse(x: f64) -> f64 {
    let exp = ((x.to_bits() >> 52) & 0x7ff) as i64;
    let k = if exp == 0 { -1022 } else { exp - 1023 };
    let k = k.clamp(-1000, 1000);
    f64::from_bits(((1023 - k) as u64) << 52)
}

/// f64 filter for the signs of `Im(t²δ̄)`, `Re(t²δ̄)`, `Re(t²δ̄) − 4|δ|²`: each value with its
/// absolute-value shadow `p̂`; certified when `|p| > 16u·p̂` (≥ γ₆/(1−γ₆)·p̂, the rounding
/// error of a depth-6 evaluation) and `p̂` is in the normal range.
#[inline]
fn filter_invariants(a: C64, b: C64, c: C64, d: C64) -> [Option<Sign>; 3] {
    let (ar, ai, br, bi, cr, ci, dr, di) = (a.re, a.im, b.re, b.im, c.re, c.im, d.re, d.im);
    let tr = ar + dr;
    let ti = ai + di;
    let mtr = ar.abs() + dr.abs();
    let mti = ai.abs() + di.abs();
    let t2r = tr * tr - ti * ti;
    let t2i = 2.0 * tr * ti;
    let mt2r = mtr * mtr + mti * mti;
    let mt2i = 2.0 * mtr * mti;
    let er = (ar * dr - ai * di) - (br * cr - bi * ci);
    let ei = (ar * di + ai * dr) - (br * ci + bi * cr);
    let mer = ar.abs() * dr.abs() + ai.abs() * di.abs() + br.abs() * cr.abs() + bi.abs() * ci.abs();
    let mei = ar.abs() * di.abs() + ai.abs() * dr.abs() + br.abs() * ci.abs() + bi.abs() * cr.abs();
    let re_p = t2r * er + t2i * ei;
    let mre_p = mt2r * mer + mt2i * mei;
    let im_p = t2i * er - t2r * ei;
    let mim_p = mt2i * mer + mt2r * mei;
    let q = er * er + ei * ei;
    let mq = mer * mer + mei * mei;
    let dd = re_p - 4.0 * q;
    let mdd = mre_p + 4.0 * mq;
    let decide = |v: f64, m: f64| -> Option<Sign> {
        if !(m < 1e300) || !(m > 1e-280) || !v.is_finite() {
            return None;
        }
        if v.abs() > 16.0 * U * m {
            Some(Sign::of(v))
        } else {
            None
        }
    };
    [decide(im_p, mim_p), decide(re_p, mre_p), decide(dd, mdd)]
}

/// Fast exact classification of the disk-automorphism form `[[a, b], [b̄, ā]]` (`minus =
/// false`) or `[[a, b], [−b̄, −ā]]` (`minus = true`, the same map times `i`), exactly as stored.
/// Plus: `δ = |a|² − |b|²`, `t = 2 Re a`, `κ = 4(Re a)²/δ`; minus: `δ = |b|² − |a|²`,
/// `t = 2i Im a`, `κ = 4(Im a)²/(|a|² − |b|²)`. With `g = |a|² − |b|² > 0` the map is
/// hyperbolic, parabolic or elliptic as `|b|² − (Im a)²` (plus) or `|b|² − (Re a)²` (minus)
/// is positive, zero or negative; with `g < 0`, `κ ≤ 0` (loxodromic, or elliptic when `κ = 0`).
fn classify_su11(a: C64, b: C64, minus: bool) -> Option<Classification> {
    use super::poincare::{in_exact_range, sign_of_products_staged};
    // f64 filter for a sum of ≤ 4 signed squares: |fl(p) − p| ≤ γ₃·Σ squares < 4u·Σ.
    let quick = |v: f64, m: f64| -> Option<Sign> {
        if v.abs() > 4.0 * U * m && m > 1e-290 && m < 1e290 {
            Some(Sign::of(v))
        } else {
            None
        }
    };
    let exact_ok = || [a.re, a.im, b.re, b.im].iter().all(|&x| in_exact_range(x));
    let (aa, ab, ba, bb) = (a.re * a.re, a.im * a.im, b.re * b.re, b.im * b.im);
    let (g, st1) = match quick((aa + ab) - (ba + bb), (aa + ab) + (ba + bb)) {
        Some(sg) => (sg, Stage::Filter),
        None => {
            if !exact_ok() {
                return None;
            }
            sign_of_products_staged(&[(1.0, a.re, a.re), (1.0, a.im, a.im), (-1.0, b.re, b.re), (-1.0, b.im, b.im)], 0.0)
        }
    };
    // the part of the trace that survives: Re a (plus) or Im a (minus)
    let (tpart, other) = if minus { (a.im, a.re) } else { (a.re, a.im) };
    let (kind, st2) = match g {
        Sign::Zero => (MobiusKind::Parabolic, Stage::Filter), // singular: all invariants vanish
        Sign::Negative => {
            if tpart == 0.0 {
                (MobiusKind::Elliptic, Stage::Filter)
            } else {
                (MobiusKind::Loxodromic, Stage::Filter)
            }
        }
        Sign::Positive => {
            let oo = other * other;
            let (s, st) = match quick((ba + bb) - oo, (ba + bb) + oo) {
                Some(sg) => (sg, Stage::Filter),
                None => {
                    if !exact_ok() {
                        return None;
                    }
                    sign_of_products_staged(&[(1.0, b.re, b.re), (1.0, b.im, b.im), (-1.0, other, other)], 0.0)
                }
            };
            let kind = match s {
                Sign::Positive => MobiusKind::Hyperbolic,
                Sign::Zero => MobiusKind::Parabolic,
                Sign::Negative => MobiusKind::Elliptic,
            };
            (kind, st)
        }
    };
    let stage = if st1 == Stage::Exact || st2 == Stage::Exact { Stage::Exact } else { Stage::Filter };
    Some(Classification { kind, stage })
}

/// Fast exact classification when the trace is exactly real (`a.im = −d.im`, as for every
/// disk automorphism `[[α, β], [β̄, ᾱ]]` built in f64): with `T = a.re + d.re` (exact real),
/// `Im(t²δ̄) = −T²·Im δ`, `Re(t²δ̄) = T²·Re δ` and, when `Im δ = 0`,
/// `Re(t²δ̄) − 4|δ|² = Re δ·(T² − 4 Re δ)`. All factors are degree-2 polynomials of the
/// entries, decided exactly by two-product expansions. `None` when an entry is outside the
/// exact range of the expansions.
fn classify_real_trace(a: C64, b: C64, c: C64, d: C64) -> Option<Classification> {
    use super::poincare::{in_exact_range, sign_of_products_staged};
    let parts = [a.re, a.im, b.re, b.im, c.re, c.im, d.re, d.im];
    if !parts.iter().all(|&x| in_exact_range(x)) {
        return None;
    }
    let (ar, ai, br, bi, cr, ci, dr, di) = (a.re, a.im, b.re, b.im, c.re, c.im, d.re, d.im);
    let mut stage = Stage::Filter;
    let mut worst = |st: Stage| {
        if st == Stage::Exact {
            stage = Stage::Exact;
        }
    };
    let kind = if ar == -dr {
        // t = 0: κ = 0
        MobiusKind::Elliptic
    } else {
        let (s_im, st) = sign_of_products_staged(&[(1.0, ar, di), (1.0, ai, dr), (-1.0, br, ci), (-1.0, bi, cr)], 0.0);
        worst(st);
        if s_im != Sign::Zero {
            MobiusKind::Loxodromic
        } else {
            let (s_re, st) =
                sign_of_products_staged(&[(1.0, ar, dr), (-1.0, ai, di), (-1.0, br, cr), (1.0, bi, ci)], 0.0);
            worst(st);
            match s_re {
                Sign::Negative => MobiusKind::Loxodromic,
                Sign::Zero => MobiusKind::Parabolic, // singular matrix: all invariants vanish
                Sign::Positive => {
                    // T² − 4 Re δ = ar² − 2 ar dr + dr² + 4 ai di + 4 br cr − 4 bi ci
                    let (s_d, st) = sign_of_products_staged(
                        &[(1.0, ar, ar), (-2.0, ar, dr), (1.0, dr, dr), (4.0, ai, di), (4.0, br, cr), (-4.0, bi, ci)],
                        0.0,
                    );
                    worst(st);
                    match s_d {
                        Sign::Negative => MobiusKind::Elliptic,
                        Sign::Zero => MobiusKind::Parabolic,
                        Sign::Positive => MobiusKind::Hyperbolic,
                    }
                }
            }
        }
    };
    Some(Classification { kind, stage })
}

/// Exact signs of the three invariants in rational arithmetic.
fn exact_invariants(a: C64, b: C64, c: C64, d: C64) -> [Sign; 3] {
    let q = |x: f64| Rational::from_f64(x).unwrap_or_default();
    let (ar, ai, br, bi, cr, ci, dr, di) =
        (q(a.re), q(a.im), q(b.re), q(b.im), q(c.re), q(c.im), q(d.re), q(d.im));
    let tr = Rational::from(&ar + &dr);
    let ti = Rational::from(&ai + &di);
    let t2r = Rational::from(&tr * &tr) - Rational::from(&ti * &ti);
    let t2i = Rational::from(&tr * &ti) * 2u32;
    let er = (Rational::from(&ar * &dr) - Rational::from(&ai * &di))
        - (Rational::from(&br * &cr) - Rational::from(&bi * &ci));
    let ei = (Rational::from(&ar * &di) + Rational::from(&ai * &dr))
        - (Rational::from(&br * &ci) + Rational::from(&bi * &cr));
    let re_p = Rational::from(&t2r * &er) + Rational::from(&t2i * &ei);
    let im_p = Rational::from(&t2i * &er) - Rational::from(&t2r * &ei);
    let qq = Rational::from(&er * &er) + Rational::from(&ei * &ei);
    let dd = re_p.clone() - Rational::from(&qq * 4u32);
    let sg = |x: &Rational| match x.cmp0() {
        std::cmp::Ordering::Less => Sign::Negative,
        std::cmp::Ordering::Equal => Sign::Zero,
        std::cmp::Ordering::Greater => Sign::Positive,
    };
    [sg(&im_p), sg(&re_p), sg(&dd)]
}
