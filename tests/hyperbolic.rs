//! Tests of the hyperbolic toolkit and the MPFR adaptive-precision framework.
//!
//! Properties are checked with both proptest (seeded) and quickcheck (seeded); decisions are
//! compared with an MPFR oracle at ≥ 512 bits.
mod support_seed;
use conformal::exact::mpfr::{certified_sign, mpfr_sign, ErrF64, MpInterval, PRECISIONS};
use conformal::exact::{Sign, Stage};
use conformal::hyperbolic::cross_ratio::{cross_ratio_ball, cross_ratio_c64, point_from_cross_ratio};
use conformal::hyperbolic::poincare::{checked_distance, exp0, log0, one_minus_norm_sqr};
use conformal::hyperbolic::*;
use proptest::prelude::*;
use quickcheck::{Arbitrary, Gen, QuickCheck, TestResult};
use rug::float::Round;
use rug::{Complex, Float};
use std::f64::consts::PI;

// ------------------------------------------------------------------------------------------
// helpers
// ------------------------------------------------------------------------------------------

fn cfg(cases: u32, seed: u64) -> ProptestConfig {
    support_seed::proptest_cfg(cases, seed)
}

fn qc(tests: u64, seed: u64) -> QuickCheck {
    support_seed::quickcheck(tests, tests * 20, seed)
}

fn c(re: f64, im: f64) -> C64 {
    C64::new(re, im)
}

fn fin(z: C64) -> Point {
    Point::Finite(z)
}

fn disk_pt(rmax: f64) -> impl Strategy<Value = C64> {
    (0.0..rmax, -PI..PI).prop_map(|(r, t)| C64::from_polar(r, t))
}

fn box_pt(h: f64) -> impl Strategy<Value = C64> {
    (-h..h, -h..h).prop_map(|(x, y)| c(x, y))
}

/// A general PSL(2,C) element with moderate entries and `|det| ≥ 0.2` before normalisation.
fn any_mobius() -> impl Strategy<Value = Mobius> {
    prop::array::uniform8(-2.0..2.0f64).prop_filter_map("near-singular", |e| {
        let (a, b, cc, d) = (c(e[0], e[1]), c(e[2], e[3]), c(e[4], e[5]), c(e[6], e[7]));
        if (a * d - b * cc).abs() < 0.2 {
            return None;
        }
        Mobius::new(a, b, cc, d).ok()
    })
}

fn disk_auto(rmax: f64) -> impl Strategy<Value = Mobius> {
    (-PI..PI, disk_pt(rmax)).prop_map(|(t, z)| Mobius::disk_automorphism(t, z).unwrap())
}

fn chordal(a: Point, b: Point) -> f64 {
    a.chordal_distance(b)
}

fn img(m: &Mobius, z: C64) -> C64 {
    m.apply(fin(z)).finite().unwrap()
}

/// Same projective map: entries equal up to a global sign.
fn same_map(m1: &Mobius, m2: &Mobius, tol: f64) -> bool {
    let e1 = m1.entries();
    let e2 = m2.entries();
    let plus = e1.iter().zip(&e2).all(|(x, y)| (*x - *y).abs() <= tol);
    let minus = e1.iter().zip(&e2).all(|(x, y)| (*x + *y).abs() <= tol);
    plus || minus
}

fn pairwise_separated(z: &[C64], sep: f64) -> bool {
    for i in 0..z.len() {
        for j in i + 1..z.len() {
            if (z[i] - z[j]).abs() < sep {
                return false;
            }
        }
    }
    true
}

/// Klein-model distance from the chord endpoints (Hilbert metric, curvature −1):
/// `½ ln(|k1 − b||k2 − a| / (|k1 − a||k2 − b|))` with a, b the chord's ends.
fn klein_chord_distance(k1: C64, k2: C64) -> f64 {
    let v = k2 - k1;
    let (qa, qb, qc) = (v.norm_sqr(), 2.0 * k1.dot(v), k1.norm_sqr() - 1.0);
    let disc = (qb * qb - 4.0 * qa * qc).sqrt();
    let sa = (-qb - disc) / (2.0 * qa);
    let sb = (-qb + disc) / (2.0 * qa);
    let a = k1 + v.scale(sa);
    let b = k1 + v.scale(sb);
    0.5 * (((k1 - b).abs() * (k2 - a).abs()) / ((k1 - a).abs() * (k2 - b).abs())).ln()
}

/// Euclidean circle through three points: `Some((centre, radius))`, `None` if collinear.
fn circle_through(p: C64, q: C64, r: C64) -> Option<(C64, f64)> {
    let d = 2.0 * (p.re * (q.im - r.im) + q.re * (r.im - p.im) + r.re * (p.im - q.im));
    if d.abs() < 1e-12 {
        return None;
    }
    let (pp, qq, rr) = (p.norm_sqr(), q.norm_sqr(), r.norm_sqr());
    let ux = (pp * (q.im - r.im) + qq * (r.im - p.im) + rr * (p.im - q.im)) / d;
    let uy = (pp * (r.re - q.re) + qq * (p.re - r.re) + rr * (q.re - p.re)) / d;
    let center = c(ux, uy);
    Some((center, (p - center).abs()))
}

/// Points along the geodesic through z1, z2 (images of the diameter `t·u` under the
/// automorphism taking 0 to z1).
fn geodesic_points(z1: C64, z2: C64, n: usize) -> Vec<C64> {
    let t = Mobius::disk_automorphism(0.0, z1).unwrap();
    let u = img(&t, z2).unit();
    let ti = t.inverse();
    (0..n)
        .map(|k| {
            let s = -0.95 + 1.9 * (k as f64 + 0.5) / n as f64;
            img(&ti, u.scale(s))
        })
        .collect()
}

// ---------------------------- MPFR oracles -------------------------------------------------

const ORACLE_BITS: u32 = 1024;

fn fl(x: f64) -> Float {
    Float::with_val(ORACLE_BITS, x)
}

/// Oracle classification of the stored matrix: signs of Im(t²δ̄), Re(t²δ̄), Re(t²δ̄) − 4|δ|²
/// evaluated at 1024 bits (exact for these degree-4 polynomials of f64 entries).
fn oracle_kind(m: &Mobius) -> MobiusKind {
    let [a, b, cc, d] = m.entries();
    if b.is_zero() && cc.is_zero() && a == d {
        return MobiusKind::Identity;
    }
    let (ar, ai, br, bi, cr, ci, dr, di) =
        (fl(a.re), fl(a.im), fl(b.re), fl(b.im), fl(cc.re), fl(cc.im), fl(d.re), fl(d.im));
    let p = ORACLE_BITS;
    let tr = Float::with_val(p, &ar + &dr);
    let ti = Float::with_val(p, &ai + &di);
    let t2r = Float::with_val(p, &tr * &tr) - Float::with_val(p, &ti * &ti);
    let t2i = Float::with_val(p, &tr * &ti) * 2u32;
    let er = Float::with_val(p, &ar * &dr) - Float::with_val(p, &ai * &di) - Float::with_val(p, &br * &cr)
        + Float::with_val(p, &bi * &ci);
    let ei = Float::with_val(p, &ar * &di) + Float::with_val(p, &ai * &dr) - Float::with_val(p, &br * &ci)
        - Float::with_val(p, &bi * &cr);
    let re_p = Float::with_val(p, &t2r * &er) + Float::with_val(p, &t2i * &ei);
    let im_p = Float::with_val(p, &t2i * &er) - Float::with_val(p, &t2r * &ei);
    let q = Float::with_val(p, &er * &er) + Float::with_val(p, &ei * &ei);
    let dd = Float::with_val(p, &re_p - Float::with_val(p, &q * 4u32));
    if !im_p.is_zero() || re_p < 0 {
        MobiusKind::Loxodromic
    } else if dd < 0 {
        MobiusKind::Elliptic
    } else if dd.is_zero() {
        MobiusKind::Parabolic
    } else {
        MobiusKind::Hyperbolic
    }
}

fn oracle_cross_ratio(z: [C64; 4]) -> Complex {
    let p = ORACLE_BITS;
    let w: Vec<Complex> = z.iter().map(|v| Complex::with_val(p, (v.re, v.im))).collect();
    let n = Complex::with_val(p, &w[0] - &w[2]) * Complex::with_val(p, &w[1] - &w[3]);
    let d = Complex::with_val(p, &w[0] - &w[3]) * Complex::with_val(p, &w[1] - &w[2]);
    n / d
}

fn complex_dist(a: &Complex, z: C64) -> f64 {
    let p = ORACLE_BITS;
    let d = Complex::with_val(p, a - Complex::with_val(p, (z.re, z.im)));
    let r = Float::with_val(p, d.abs_ref());
    r.to_f64()
}

/// The forward-error bound of evaluating `(a z + b)/(c z + d)` in f64, `~1e3·u` times its
/// condition `((|a||z| + |b|) + |w|(|c||z| + |d|))/|c z + d| + |w|` (`w` the value).
fn tight_bound(m: &Mobius, z: C64, w: C64) -> f64 {
    let [a, b, cc, d] = m.entries();
    let den = (cc * z + d).abs();
    1e-13 * (((a.abs() * z.abs() + b.abs()) + w.abs() * (cc.abs() * z.abs() + d.abs())) / den + w.abs())
}

/// A certified ball is *useful*: where the denominator is well away from zero (relative to
/// its terms) its radius is within the forward-error bound (a certified but absurdly
/// pessimistic ball fails this; see `certified_ball_assertions_fail_on_planted_defects`).
fn ball_is_tight(m: &Mobius, z: C64, ball: &CBall) -> bool {
    let [_, _, cc, d] = m.entries();
    let den = (cc * z + d).abs();
    if den <= 1e-6 * (cc.abs() * z.abs() + d.abs()) {
        return true; // near the pole the certified radius may be as large as it must be
    }
    ball.rad <= tight_bound(m, z, ball.mid)
}

#[test]
fn certified_ball_assertions_fail_on_planted_defects() {
    let m = Mobius::new(c(1.3, -0.2), c(0.4, 0.9), c(-0.3, 0.5), c(2.0, 0.1)).unwrap();
    let z = c(0.7, -1.1);
    let ball = m.apply_certified(z).expect("ball");
    let p = ORACLE_BITS;
    let [a, b, cc, d] = m.entries();
    let cx = |v: C64| Complex::with_val(p, (v.re, v.im));
    let oracle = Complex::with_val(p, Complex::with_val(p, &cx(a) * &cx(z)) + cx(b))
        / Complex::with_val(p, Complex::with_val(p, &cx(cc) * &cx(z)) + cx(d));
    // the real ball encloses the 1024-bit value and is tight
    assert!(complex_dist(&oracle, ball.mid) <= ball.rad && ball_is_tight(&m, z, &ball));
    // planted: a pessimistic ball (radius × 1e6) still encloses but is not tight
    let fat = CBall::new(ball.mid, ball.rad * 1e6);
    assert!(complex_dist(&oracle, fat.mid) <= fat.rad && !ball_is_tight(&m, z, &fat));
    // planted: the centre moved by 10 radii no longer encloses the oracle
    let moved = CBall::new(ball.mid + C64::new(10.0 * ball.rad, 0.0), ball.rad);
    assert!(complex_dist(&oracle, moved.mid) > moved.rad);
}

fn next_up(x: f64) -> f64 {
    if x >= 0.0 { f64::from_bits(x.to_bits() + 1) } else { f64::from_bits(x.to_bits() - 1) }
}
fn next_down(x: f64) -> f64 {
    -next_up(-x)
}

// ------------------------------------------------------------------------------------------
// proptest properties
// ------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(cfg(96, 0x5eed_0001))]

    #[test]
    fn cross_ratio_invariant_under_mobius(m in any_mobius(), z in prop::array::uniform4(box_pt(3.0))) {
        prop_assume!(pairwise_separated(&z, 0.1));
        let before = cross_ratio([fin(z[0]), fin(z[1]), fin(z[2]), fin(z[3])]).unwrap();
        let w: Vec<Point> = z.iter().map(|&p| m.apply(fin(p))).collect();
        let after = cross_ratio([w[0], w[1], w[2], w[3]]).unwrap();
        prop_assert!(chordal(before, after) < 1e-9, "{before:?} vs {after:?}");
        // ∞ as a fourth point: (z1,z2,z3,∞) = (z1−z3)/(z2−z3), invariant as well
        let before = cross_ratio([fin(z[0]), fin(z[1]), fin(z[2]), Point::Infinity]).unwrap();
        let expect = (z[0] - z[2]) / (z[1] - z[2]);
        prop_assert!(chordal(before, fin(expect)) < 1e-12);
        let wi = m.apply(Point::Infinity);
        let after = cross_ratio([w[0], w[1], w[2], wi]).unwrap();
        prop_assert!(chordal(before, after) < 1e-9);
    }

    #[test]
    fn composition_is_associative(m1 in any_mobius(), m2 in any_mobius(), m3 in any_mobius(), z in box_pt(2.0)) {
        let l = m1.compose(&m2).compose(&m3);
        let r = m1.compose(&m2.compose(&m3));
        prop_assert!(same_map(&l, &r, 1e-9 * (1.0 + l.entries().iter().map(|e| e.abs()).fold(0.0, f64::max))));
        let seq = m1.apply(m2.apply(m3.apply(fin(z))));
        prop_assert!(chordal(l.apply(fin(z)), seq) < 1e-9);
    }

    #[test]
    fn inverse_undoes_the_map(m in any_mobius(), z in box_pt(3.0)) {
        let back = m.inverse().apply(m.apply(fin(z)));
        prop_assert!(chordal(back, fin(z)) < 1e-10);
        let id = m.compose(&m.inverse());
        prop_assert!(same_map(&id, &Mobius::IDENTITY, 1e-9 * (1.0 + m.entries().iter().map(|e| e.norm_sqr()).sum::<f64>())));
        // ∞ round trip
        prop_assert!(chordal(m.inverse().apply(m.apply(Point::Infinity)), Point::Infinity) < 1e-10);
    }

    #[test]
    fn three_point_map_hits_targets(
        from in prop::array::uniform3(box_pt(3.0)),
        to in prop::array::uniform3(box_pt(3.0)),
        inf_from in 0usize..4,
        inf_to in 0usize..4,
    ) {
        prop_assume!(pairwise_separated(&from, 0.1) && pairwise_separated(&to, 0.1));
        let mut f = [fin(from[0]), fin(from[1]), fin(from[2])];
        let mut t = [fin(to[0]), fin(to[1]), fin(to[2])];
        if inf_from < 3 { f[inf_from] = Point::Infinity; }
        if inf_to < 3 { t[inf_to] = Point::Infinity; }
        let m = Mobius::from_three_points(f, t).unwrap();
        for k in 0..3 {
            prop_assert!(chordal(m.apply(f[k]), t[k]) < 1e-9, "k={k}: {:?} vs {:?}", m.apply(f[k]), t[k]);
        }
    }

    #[test]
    fn poincare_klein_round_trip(z in disk_pt(0.999)) {
        let k = to_klein(z);
        prop_assert_eq!(inside_disk(k), Sign::Positive);
        let back = from_klein(k).unwrap();
        prop_assert!((back - z).abs() <= 1e-13 * (1.0 + z.abs()), "{z} -> {k} -> {back}");
        let k2 = to_klein(from_klein(z).unwrap());
        prop_assert!((k2 - z).abs() <= 1e-13);
    }

    #[test]
    fn exp_log_round_trips(z in disk_pt(0.9), w in disk_pt(0.95), v in box_pt(5.0)) {
        let l = log_at(z, w).unwrap();
        let back = exp_at(z, l).unwrap();
        prop_assert!(distance(back, w) < 1e-9, "exp(log w) = {back} vs {w}");
        let e = exp_at(z, v).unwrap();
        let lv = log_at(z, e).unwrap();
        prop_assert!((lv - v).abs() < 1e-8 * (1.0 + v.abs()), "log(exp v) = {lv} vs {v}");
        // |log_z w| is the distance
        prop_assert!((l.abs() - distance(z, w)).abs() < 1e-12 * (1.0 + l.abs()));
        // exp along a vector of length L reaches distance L
        prop_assert!((distance(z, e) - v.abs()).abs() < 1e-8 * (1.0 + v.abs()));
        // at the origin: exp_0(v) = tanh(|v|/2) v/|v|
        let e0 = exp0(v);
        prop_assert!((e0.abs() - (0.5 * v.abs()).tanh()).abs() < 1e-15);
        prop_assert!((log0(e0).unwrap() - v).abs() < 1e-8 * (1.0 + v.abs()));
    }

    #[test]
    fn distance_invariant_and_consistent(m in disk_auto(0.9), z1 in disk_pt(0.95), z2 in disk_pt(0.95)) {
        let d = distance(z1, z2);
        let dm = distance(img(&m, z1), img(&m, z2));
        prop_assert!((d - dm).abs() < 1e-9 * (1.0 + d), "{d} vs {dm}");
        // the atanh form of the library convention
        let at = 2.0 * ((z1 - z2) / (C64::ONE - z1.conj() * z2)).abs().atanh();
        prop_assert!((d - at).abs() < 1e-9 * (1.0 + d));
        // independent Klein (Hilbert-metric) distance
        if (z1 - z2).abs() > 1e-3 {
            let dk = klein_chord_distance(to_klein(z1), to_klein(z2));
            prop_assert!((d - dk).abs() < 1e-8 * (1.0 + d), "{d} vs Klein {dk}");
        }
        prop_assert!((checked_distance(z1, z2).unwrap() - d).abs() == 0.0);
    }

    #[test]
    fn mass_center_of_symmetric_sets(k in 2usize..7, r in 0.05..0.9f64, phase in -PI..PI, p in disk_pt(0.8), w in 0.1..3.0f64) {
        // regular k-gon about 0 with equal weights, moved so that its centre of symmetry is p
        let move_to_p = Mobius::disk_automorphism(0.3, p).unwrap().inverse();
        let pts: Vec<C64> = (0..k).map(|j| img(&move_to_p, C64::from_polar(r, phase + 2.0 * PI * j as f64 / k as f64))).collect();
        let centre_of_symmetry = img(&move_to_p, C64::ZERO);
        prop_assert!((centre_of_symmetry - p).abs() < 1e-12);
        let res = mass_center(&pts, &vec![w; k], &MassCenterParams::default()).unwrap();
        prop_assert!(res.converged, "{:?}", res.report);
        prop_assert!(res.report.all_passed(), "{:?}", res.report);
        prop_assert!(distance(res.center, p) < 1e-9, "centre {} vs {p}", res.center);
    }

    #[test]
    fn mass_center_is_mobius_equivariant(
        pts in prop::collection::vec(disk_pt(0.8), 3..9),
        ws in prop::collection::vec(0.0..2.0f64, 9),
        m in disk_auto(0.8),
    ) {
        let w: Vec<f64> = ws[..pts.len()].iter().map(|x| x + 0.05).collect();
        let params = MassCenterParams::default();
        let a = mass_center(&pts, &w, &params).unwrap();
        prop_assert!(a.converged && a.report.all_passed(), "{:?}", a.report);
        let moved: Vec<C64> = pts.iter().map(|&z| img(&m, z)).collect();
        let b = mass_center(&moved, &w, &params).unwrap();
        prop_assert!(b.converged);
        prop_assert!(distance(img(&m, a.center), b.center) < 1e-9);
        // literal Alg. 7 (moving the point set, three-point map back in step 7) agrees
        let lit = literal_alg7(&pts, &w, 1e-13, 500);
        prop_assert!(distance(lit, a.center) < 1e-8, "literal {lit} vs {}", a.center);
        // it minimises the energy: perturbations increase Σ λ ρ²
        let energy = |q: C64| pts.iter().zip(&w).map(|(&z, &l)| l * distance(q, z).powi(2)).sum::<f64>();
        let e0 = energy(a.center);
        prop_assert!((e0 - a.energy).abs() < 1e-9 * (1.0 + e0));
        for k in 0..8 {
            let q = exp_at(a.center, C64::from_polar(1e-3, k as f64 * PI / 4.0)).unwrap();
            prop_assert!(energy(q) > e0);
        }
    }

    #[test]
    fn mobius_images_of_geodesics_are_geodesics(m in disk_auto(0.85), z1 in disk_pt(0.9), z2 in disk_pt(0.9)) {
        prop_assume!((z1 - z2).abs() > 0.05);
        let g = Geodesic::through(z1, z2).unwrap();
        let pts = geodesic_points(z1, z2, 7);
        for &p in &pts {
            prop_assert!(g.euclidean_distance(p) < 1e-9, "sample point off γ: {}", g.euclidean_distance(p));
        }
        let im: Vec<C64> = pts.iter().map(|&p| img(&m, p)).collect();
        let gm = m.map_geodesic(&g).unwrap();
        match circle_through(im[0], im[3], im[6]) {
            Some((cen, rad)) => {
                // orthogonal to the unit circle: |c|² = 1 + r²
                prop_assert!((cen.norm_sqr() - 1.0 - rad * rad).abs() < 1e-6 * (1.0 + cen.norm_sqr()));
                for &q in &im {
                    prop_assert!(((q - cen).abs() - rad).abs() < 1e-7 * (1.0 + rad));
                }
            }
            None => {
                // a diameter: the images are collinear with 0
                for &q in &im {
                    prop_assert!(im[0].unit().cross(q).abs() < 1e-9);
                }
            }
        }
        for &q in &im {
            prop_assert!(gm.euclidean_distance(q) < 1e-7, "image point off φ(γ): {}", gm.euclidean_distance(q));
        }
    }

    #[test]
    fn reflection_is_an_involution_fixing_the_geodesic(z1 in disk_pt(0.9), z2 in disk_pt(0.9), w in disk_pt(0.95), v in disk_pt(0.95)) {
        prop_assume!((z1 - z2).abs() > 0.05);
        let g = Geodesic::through(z1, z2).unwrap();
        let rw = g.reflect(fin(w));
        prop_assert!(chordal(g.reflect(rw), fin(w)) < 1e-10);
        for p in geodesic_points(z1, z2, 5) {
            prop_assert!(chordal(g.reflect(fin(p)), fin(p)) < 1e-9);
        }
        // it is an isometry of the disk, and agrees with its anti-Möbius matrix
        let rv = g.reflect(fin(v));
        let d = distance(rw.finite().unwrap(), rv.finite().unwrap());
        prop_assert!((d - distance(w, v)).abs() < 1e-8 * (1.0 + d));
        prop_assert!(chordal(g.reflection().apply(fin(w)), rw) < 1e-10);
        // two reflections compose to a Möbius map; σ∘σ is the identity map
        let id = g.reflection().compose(&g.reflection());
        prop_assert!(chordal(id.apply(fin(w)), fin(w)) < 1e-10);
    }

    #[test]
    fn common_perpendicular_meets_both_at_right_angles(a in disk_pt(0.9), b in disk_pt(0.9), cc in disk_pt(0.9), d in disk_pt(0.9)) {
        prop_assume!((a - b).abs() > 0.05 && (cc - d).abs() > 0.05);
        let g1 = Geodesic::through(a, b).unwrap();
        let g2 = Geodesic::through(cc, d).unwrap();
        let rel = g1.relation(&g2);
        if rel != GeodesicRelation::Ultraparallel {
            prop_assert!(common_perpendicular(&g1, &g2).is_err());
            // crossing geodesics: the intersection lies on both
            if rel == GeodesicRelation::Intersecting {
                let x = g1.intersection(&g2).unwrap();
                prop_assert!(g1.euclidean_distance(x) < 1e-8 && g2.euclidean_distance(x) < 1e-8);
            }
            return Ok(());
        }
        let cp = common_perpendicular(&g1, &g2).unwrap();
        let tau = cp.geodesic;
        for (k, g) in [g1, g2].iter().enumerate() {
            let f = cp.feet[k];
            prop_assert_eq!(inside_disk(f), Sign::Positive);
            prop_assert!(g.euclidean_distance(f) < 1e-8 * (1.0 + f.abs()));
            prop_assert!(tau.euclidean_distance(f) < 1e-8);
            let cosang = g.tangent_at(f).dot(tau.tangent_at(f));
            prop_assert!(cosang.abs() < 1e-7, "angle cosine {cosang}");
        }
        // the dissertation's construction: τ is the axis of σ2∘σ1, of translation length 2·dist
        let m = g2.reflection().compose(&g1.reflection());
        prop_assert_eq!(m.classify().kind, MobiusKind::Hyperbolic);
        let l = m.translation_length().unwrap();
        prop_assert!((l - 2.0 * cp.distance).abs() < 1e-6 * (1.0 + l), "{l} vs 2·{}", cp.distance);
        if l > 1e-3 {
            let ax = m.axis().unwrap();
            let (p, q) = ax.endpoints();
            let (p2, q2) = tau.endpoints();
            let same = ((p - p2).abs() < 1e-6 && (q - q2).abs() < 1e-6) || ((p - q2).abs() < 1e-6 && (q - p2).abs() < 1e-6);
            prop_assert!(same, "axis {:?} vs perpendicular {:?}", ax, tau);
        }
        // it is the shortest connection
        for s in geodesic_points(a, b, 4) {
            for t in geodesic_points(cc, d, 4) {
                prop_assert!(distance(s, t) >= cp.distance - 1e-9);
            }
        }
    }

    #[test]
    fn certified_application_encloses_the_oracle(m in any_mobius(), z in box_pt(3.0), r in 0.0..1e-6f64) {
        let p = ORACLE_BITS;
        let [a, b, cc, d] = m.entries();
        let cx = |v: C64| Complex::with_val(p, (v.re, v.im));
        let oracle_at = |w: C64| {
            let num = Complex::with_val(p, &cx(a) * &cx(w)) + cx(b);
            let den = Complex::with_val(p, &cx(cc) * &cx(w)) + cx(d);
            Complex::with_val(p, num / den)
        };
        if let Some(ball) = m.apply_certified(z) {
            prop_assert!(complex_dist(&oracle_at(z), ball.mid) <= ball.rad);
            prop_assert!(ball_is_tight(&m, z, &ball), "radius {:e} vs condition bound {:e}", ball.rad, tight_bound(&m, z, ball.mid));
        }
        // a ball of input points: every point of it maps into the output ball
        if let Some(ball) = m.apply_ball(CBall::new(z, r)) {
            for k in 0..8 {
                let w = z + C64::from_polar(r, k as f64 * PI / 4.0);
                prop_assert!(complex_dist(&oracle_at(w), ball.mid) <= ball.rad * (1.0 + 1e-12) + 1e-300);
            }
        }
    }

    #[test]
    fn disk_automorphism_basics(theta in -PI..PI, z0 in disk_pt(0.95), w in disk_pt(0.99)) {
        let m = Mobius::disk_automorphism(theta, z0).unwrap();
        prop_assert!(m.is_disk_automorphism(1e-12));
        prop_assert!(img(&m, z0).abs() < 1e-12);
        let direct = C64::cis(theta) * (w - z0) / (C64::ONE - z0.conj() * w);
        prop_assert!((img(&m, w) - direct).abs() < 1e-12 * (1.0 + direct.abs()) / (1.0 - 0.99));
        prop_assert!((m.det() - C64::ONE).abs() < 1e-12);
        // a pure translation (θ = 0) is hyperbolic with translation length ρ(0, z0) along
        // the diameter through z0
        if z0.abs() > 1e-3 {
            let t = Mobius::disk_automorphism(0.0, z0).unwrap();
            prop_assert_eq!(t.classify().kind, MobiusKind::Hyperbolic);
            let l = t.translation_length().unwrap();
            prop_assert!((l - distance(C64::ZERO, z0)).abs() < 1e-9 * (1.0 + l));
            let ax = t.axis().unwrap();
            prop_assert!(ax.euclidean_distance(z0) < 1e-9 && ax.euclidean_distance(C64::ZERO) < 1e-9);
            // fixed points: attracting = lim φⁿ(z)
            if let FixedPoints::Two(Point::Finite(att), Point::Finite(rep)) = t.fixed_points() {
                let mut x = w;
                for _ in 0..200 { x = img(&t, x); }
                prop_assert!((x - att).abs() < 1e-6 || l < 0.2, "{x} vs attracting {att}");
                prop_assert!((img(&t, att) - att).abs() < 1e-9 && (img(&t, rep) - rep).abs() < 1e-9);
            } else {
                prop_assert!(false, "expected two finite fixed points");
            }
        }
    }

    #[test]
    fn certified_cross_ratio_encloses_the_oracle(z in prop::array::uniform4(box_pt(2.0)), tiny in 1e-15..1e-9f64) {
        prop_assume!(pairwise_separated(&z, 1e-3));
        let pts = [fin(z[0]), fin(z[1]), fin(z[2]), fin(z[3])];
        let r = cross_ratio_certified(pts, 1e-12).unwrap();
        let or = oracle_cross_ratio(z);
        prop_assert!(complex_dist(&or, r.value.finite().unwrap()) <= r.bound);
        prop_assert!(r.bound <= 1e-12 * r.value.finite().unwrap().abs() * 1.5);
        if pairwise_separated(&z, 0.2) {
            prop_assert_eq!(r.stage, Stage::Filter);
        }
        // nearly coincident points at a large offset: the differences are exact (Sterbenz),
        // so the f64 ball stays tight and the filter still certifies 1e-12
        let big = c(1e6, -3e5);
        let w = [big + z[0], big + z[0] + c(tiny, 0.3 * tiny), big + z[2], big + z[2] + c(-0.7 * tiny, tiny)];
        prop_assume!(w[0] != w[1] && w[2] != w[3]);
        let pts = [fin(w[0]), fin(w[2]), fin(w[1]), fin(w[3])];
        let r = cross_ratio_certified(pts, 1e-12).unwrap();
        let or = oracle_cross_ratio([w[0], w[2], w[1], w[3]]);
        let v = r.value.finite().unwrap();
        prop_assert!(complex_dist(&or, v) <= r.bound, "oracle outside the bound");
        prop_assert!(r.bound <= 1e-12 * v.abs() * 1.5);
        // full f64 accuracy (rel_tol clamped to 4ε) is beyond the f64 ball: MPFR refines
        let r = cross_ratio_certified(pts, 0.0).unwrap();
        let v = r.value.finite().unwrap();
        prop_assert!(matches!(r.stage, Stage::Mpfr(_)), "{:?}", r.stage);
        prop_assert!(complex_dist(&or, v) <= r.bound, "oracle outside the refined bound");
        prop_assert!(r.bound <= 4.0 * f64::EPSILON * v.linf());
        let b = cross_ratio_ball(pts).unwrap().unwrap();
        prop_assert!(complex_dist(&or, b.mid) <= b.rad);
        let r2 = cross_ratio_certified_c64(w[0], w[2], w[1], w[3], 0.0).unwrap();
        prop_assert_eq!(r2, r);
        // huge coordinates: the f64 products overflow, MPFR still gives the value
        let s = 1e170;
        let h = [z[0].scale(s), z[1].scale(s), z[2].scale(s), z[3].scale(s)];
        let r = cross_ratio_certified([fin(h[0]), fin(h[1]), fin(h[2]), fin(h[3])], 1e-12).unwrap();
        prop_assert!(matches!(r.stage, Stage::Mpfr(_)), "{:?}", r.stage);
        let or = oracle_cross_ratio(h);
        prop_assert!(complex_dist(&or, r.value.finite().unwrap()) <= r.bound);
        prop_assert!(r.bound <= 1.5e-12 * r.value.finite().unwrap().abs());
    }
}

/// Alg. 7 as written: move the point set by φ_n each iteration, then map the final centre
/// back with the three-point Möbius map of step 7.
fn literal_alg7(z: &[C64], w: &[f64], eps: f64, max_iter: usize) -> C64 {
    let total: f64 = w.iter().sum();
    let mut q: Vec<C64> = z.to_vec();
    let mut cn = C64::ZERO;
    for _ in 0..max_iter {
        let phi = Mobius::disk_automorphism(0.0, cn).unwrap();
        for p in q.iter_mut() {
            *p = img(&phi, *p);
        }
        let mut sum = C64::ZERO;
        for (p, l) in q.iter().zip(w) {
            sum += log0(*p).unwrap().scale(*l);
        }
        let cc = exp0(sum.scale(1.0 / total));
        let step = distance(C64::ZERO, cc);
        cn = cc;
        if step < eps {
            break;
        }
    }
    let back = Mobius::from_three_points([fin(q[0]), fin(q[1]), fin(q[2])], [fin(z[0]), fin(z[1]), fin(z[2])]).unwrap();
    img(&back, cn)
}

// ------------------------------------------------------------------------------------------
// quickcheck properties
// ------------------------------------------------------------------------------------------

#[derive(Clone, Copy, Debug)]
struct DiskPt(C64);
impl Arbitrary for DiskPt {
    fn arbitrary(g: &mut Gen) -> Self {
        let r = (u32::arbitrary(g) as f64 / u32::MAX as f64) * 0.97;
        let t = (u32::arbitrary(g) as f64 / u32::MAX as f64) * 2.0 * PI;
        DiskPt(C64::from_polar(r, t))
    }
}
#[derive(Clone, Copy, Debug)]
struct Unit(f64);
impl Arbitrary for Unit {
    fn arbitrary(g: &mut Gen) -> Self {
        Unit(u32::arbitrary(g) as f64 / u32::MAX as f64)
    }
}

#[test]
fn qc_automorphism_inverse_and_distance() {
    fn prop(t: Unit, z0: DiskPt, w: DiskPt, v: DiskPt) -> TestResult {
        let m = Mobius::disk_automorphism(2.0 * PI * t.0, z0.0).unwrap();
        let back = img(&m.inverse(), img(&m, w.0));
        if distance(back, w.0) > 1e-9 {
            return TestResult::failed();
        }
        let d = distance(w.0, v.0);
        TestResult::from_bool((distance(img(&m, w.0), img(&m, v.0)) - d).abs() < 1e-9 * (1.0 + d))
    }
    qc(200, 11).quickcheck(prop as fn(Unit, DiskPt, DiskPt, DiskPt) -> TestResult);
}

#[test]
fn qc_klein_round_trip_and_reflection() {
    fn prop(z: DiskPt, a: DiskPt, b: DiskPt) -> TestResult {
        let back = from_klein(to_klein(z.0)).unwrap();
        if (back - z.0).abs() > 1e-13 {
            return TestResult::failed();
        }
        if (a.0 - b.0).abs() < 0.05 {
            return TestResult::discard();
        }
        let g = Geodesic::through(a.0, b.0).unwrap();
        let r = g.reflect(g.reflect(fin(z.0)));
        TestResult::from_bool(chordal(r, fin(z.0)) < 1e-10 && g.euclidean_distance(a.0) < 1e-9)
    }
    qc(200, 12).quickcheck(prop as fn(DiskPt, DiskPt, DiskPt) -> TestResult);
}

#[test]
fn qc_cross_ratio_identities() {
    // (z1,z2,z3,z4)·(z1,z2,z4,z3) = 1 and (z1,z2,z3,z4) + (z1,z3,z2,z4) = 1
    fn prop(a: DiskPt, b: DiskPt, cc: DiskPt, d: DiskPt) -> TestResult {
        let z = [a.0, b.0, cc.0, d.0];
        if !pairwise_separated(&z, 0.05) {
            return TestResult::discard();
        }
        let x = cross_ratio_c64(z[0], z[1], z[2], z[3]);
        let y = cross_ratio_c64(z[0], z[1], z[3], z[2]);
        let s = cross_ratio_c64(z[0], z[2], z[1], z[3]);
        let eta = fin(x);
        let z1 = point_from_cross_ratio(eta, fin(z[1]), fin(z[2]), fin(z[3])).unwrap();
        TestResult::from_bool(
            (x * y - C64::ONE).abs() < 1e-9
                && (x + s - C64::ONE).abs() < 1e-9 * (1.0 + x.abs())
                && chordal(z1, fin(z[0])) < 1e-9,
        )
    }
    qc(200, 13).quickcheck(prop as fn(DiskPt, DiskPt, DiskPt, DiskPt) -> TestResult);
}

#[test]
fn qc_certified_sign_matches_oracle() {
    // sign of cosh(a)·cosh(b) − sinh(a)·sinh(b)·cos(θ) − cosh(c) (a hyperbolic cosine law
    // residual), with c chosen at or next to the exact solution so that the filter often fails
    fn prop(a: Unit, b: Unit, t: Unit, k: u8) -> TestResult {
        let (a, b, th) = (0.1 + 3.0 * a.0, 0.1 + 3.0 * b.0, 0.1 + 3.0 * t.0);
        let p = 4096;
        let hi = |x: f64| Float::with_val(p, x);
        let rhs = Float::with_val(p, hi(a).cosh() * hi(b).cosh()) - Float::with_val(p, hi(a).sinh() * hi(b).sinh()) * hi(th).cos();
        let l = rhs.clone().acosh();
        let mut cc = l.to_f64();
        for _ in 0..(k % 3) {
            cc = next_up(cc);
        }
        let exact = Float::with_val(p, &rhs - hi(cc).cosh());
        let want = if exact.is_zero() { Sign::Zero } else if exact > 0 { Sign::Positive } else { Sign::Negative };
        let r = certified_sign(
            || {
                let (ea, eb) = (ErrF64::exact(a), ErrF64::exact(b));
                (ea.cosh() * eb.cosh() - ea.sinh() * eb.sinh() * ErrF64::exact(th).cos() - ErrF64::exact(cc).cosh()).into()
            },
            |p| {
                let (ia, ib) = (MpInterval::from_f64(p, a), MpInterval::from_f64(p, b));
                Some(ia.cosh() * ib.cosh() - ia.sinh() * ib.sinh() * MpInterval::from_f64(p, th).cos() - MpInterval::from_f64(p, cc).cosh())
            },
        );
        match r {
            Ok(s) => TestResult::from_bool(s.sign == want),
            Err(_) => TestResult::from_bool(want == Sign::Zero),
        }
    }
    qc(150, 14).quickcheck(prop as fn(Unit, Unit, Unit, u8) -> TestResult);
}

// ------------------------------------------------------------------------------------------
// adversarial classification
// ------------------------------------------------------------------------------------------

/// `[[t − 1, t − 2], [1, 1]]`: trace `t`, determinant exactly 1 when `t − 1`, `t − 2` are exact
/// (Sterbenz: `Re t ∈ [1, 2]`).
fn with_trace(t: C64) -> Mobius {
    let a = t - C64::ONE;
    let b = t - c(2.0, 0.0);
    assert_eq!(a + C64::ONE, t);
    Mobius::new(a, b, C64::ONE, C64::ONE).unwrap()
}

#[test]
fn classification_at_trace_two_plus_minus_one_ulp() {
    let two = 2.0f64;
    let cases = [
        (c(two, 0.0), MobiusKind::Parabolic),
        (c(next_up(two), 0.0), MobiusKind::Hyperbolic),
        (c(next_down(two), 0.0), MobiusKind::Elliptic),
        (c(next_down(next_down(two)), 0.0), MobiusKind::Elliptic),
        (c(two, f64::MIN_POSITIVE), MobiusKind::Loxodromic),
        (c(two, 2f64.powi(-60)), MobiusKind::Loxodromic),
        (c(next_down(two), 2f64.powi(-30)), MobiusKind::Loxodromic),
        (c(1.0, 0.0), MobiusKind::Elliptic),
    ];
    for (t, want) in cases {
        let m = with_trace(t);
        assert_eq!(m.det(), C64::ONE, "det must be exactly 1 for {t}");
        assert_eq!(m.trace(), t);
        let got = m.classify();
        assert_eq!(got.kind, want, "trace {t:?}");
        assert_eq!(oracle_kind(&m), want, "oracle disagrees for {t:?}");
    }
    // the ±1-ulp cases cannot be decided by the filter
    assert_eq!(with_trace(c(next_up(two), 0.0)).classify().stage, Stage::Exact);
    assert_eq!(with_trace(c(next_down(two), 0.0)).classify().stage, Stage::Exact);
    assert_eq!(with_trace(c(two, 0.0)).classify().stage, Stage::Exact);
    // negative traces: −2 is parabolic (PSL: ±M), −2 − ulp hyperbolic
    let m = Mobius::new(c(-1.0, 0.0), c(1.0, 0.0), C64::ZERO, c(-1.0, 0.0)).unwrap();
    assert_eq!(m.classify().kind, MobiusKind::Parabolic);
    let m = Mobius::new(c(-1.0 - f64::EPSILON, 0.0), c(f64::EPSILON, 0.0), c(1.0, 0.0), c(-1.0, 0.0)).unwrap();
    assert_eq!(m.det(), C64::ONE);
    assert_eq!(m.classify().kind, MobiusKind::Hyperbolic);
    assert_eq!(oracle_kind(&m), MobiusKind::Hyperbolic);
    // the "i·SU(1,1)" storage [[a, b], [−b̄, −ā]] with det exactly 1
    for (a, b, want) in [
        (c(0.0, 0.75), c(1.25, 0.0), MobiusKind::Loxodromic),
        (C64::ZERO, C64::ONE, MobiusKind::Elliptic),
        (c(0.0, 0.0), c(0.6, 0.8), MobiusKind::Elliptic),
    ] {
        let m = Mobius::new(a, b, -b.conj(), -a.conj()).unwrap();
        assert_eq!(m.entries(), [a, b, -b.conj(), -a.conj()]);
        assert_eq!(m.classify().kind, want, "{a} {b}");
        assert_eq!(oracle_kind(&m), want);
    }
    // purely imaginary trace 2i: tr² = −4, loxodromic; identity and a rotation
    let m = with_trace(c(1.0, 2.0));
    assert_eq!(m.classify().kind, MobiusKind::Loxodromic);
    assert_eq!(Mobius::IDENTITY.classify().kind, MobiusKind::Identity);
    assert_eq!(Mobius::disk_automorphism(0.5, C64::ZERO).unwrap().classify().kind, MobiusKind::Elliptic);
}

#[test]
fn classification_adversarial_vs_oracle() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0xc1a55);
    let mut wrong = 0usize;
    let mut exact_stage = 0usize;
    let mut kinds = std::collections::BTreeMap::new();
    let mut total = 0usize;
    let mut check = |m: &Mobius| {
        let got = m.classify();
        let want = oracle_kind(m);
        if got.kind != want {
            wrong += 1;
        }
        if got.stage == Stage::Exact {
            exact_stage += 1;
        }
        *kinds.entry(format!("{want:?}")).or_insert(0usize) += 1;
        total += 1;
    };
    for _ in 0..400 {
        // trace exactly near 2: real part 2 ± k ulp, imaginary part 0 or tiny
        let k = rng.random_range(-3i64..=3);
        let mut x = 2.0f64;
        for _ in 0..k.unsigned_abs() {
            x = if k > 0 { next_up(x) } else { next_down(x) };
        }
        let y = match rng.random_range(0..3) {
            0 => 0.0,
            1 => 2f64.powi(-rng.random_range(30..80)),
            _ => -2f64.powi(-rng.random_range(30..80)),
        };
        let m = with_trace(c(x, y));
        check(&m);
        // scaled by a power of two (det 4^j): same class, stored as given after normalisation
        let s = 2f64.powi(rng.random_range(-20..20));
        let [a, b, cc, d] = m.entries();
        if let Ok(ms) = Mobius::new(a.scale(s), b.scale(s), cc.scale(s), d.scale(s)) {
            check(&ms);
        }
        // conjugated by a random matrix (rounded): trace near 2 with every digit perturbed
        let p = Mobius::new(
            c(rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0)),
            c(rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0)),
            c(rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0)),
            c(rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0)),
        );
        if let Ok(p) = p {
            check(&p.compose(&m).compose(&p.inverse()));
        }
        // complex trace of modulus ≈ 2 (|t| = 2 rounded), real trace ±2 with rotation phase
        let th: f64 = rng.random_range(0.0..1.0);
        let t = C64::from_polar(2.0, th);
        if t.re >= 1.0 {
            check(&with_trace(t));
        }
        // random disk automorphisms and their compositions (exactly real traces: fast path)
        let da = Mobius::disk_automorphism(rng.random_range(-3.0..3.0), C64::from_polar(rng.random_range(0.0..0.9), th * 6.0)).unwrap();
        check(&da);
        let db = Mobius::disk_automorphism(rng.random_range(-3.0..3.0), C64::from_polar(rng.random_range(0.0..0.9), th * 2.0)).unwrap();
        check(&da.compose(&db).compose(&da.inverse()));
        // elliptic / hyperbolic disk maps with tiny rotation angle / translation length
        let e = 2f64.powi(-rng.random_range(20..60));
        if let Ok(m) = Mobius::disk_automorphism(e, C64::ZERO) {
            check(&m);
        }
        if let Ok(m) = Mobius::disk_automorphism(0.0, C64::from_polar(e, th * 6.0)) {
            check(&m);
        }
    }
    println!("adversarial classification: {total} matrices, {wrong} wrong, {exact_stage} decided by the exact stage, kinds {kinds:?}");
    assert_eq!(wrong, 0, "wrong classifications out of {total}: {wrong} (kinds {kinds:?})");
    assert!(exact_stage > 100, "the exact stage should be exercised, got {exact_stage}");
    for k in ["Elliptic", "Parabolic", "Hyperbolic", "Loxodromic"] {
        assert!(kinds.get(k).copied().unwrap_or(0) > 10, "kind {k} under-represented: {kinds:?}");
    }
}

#[test]
fn inside_disk_is_exact_at_one_ulp() {
    let below = next_down(1.0);
    assert_eq!(inside_disk(c(below, 0.0)), Sign::Positive);
    assert_eq!(inside_disk(c(0.0, -below)), Sign::Positive);
    assert_eq!(inside_disk(c(1.0, 0.0)), Sign::Zero);
    assert_eq!(inside_disk(c(next_up(1.0), 0.0)), Sign::Negative);
    assert_eq!(inside_disk(c(f64::NAN, 0.0)), Sign::Negative);
    assert_eq!(inside_disk(c(1e300, 0.0)), Sign::Negative);
    // 1 − |z|² is tiny but positive: 2^-53·(2 − 2^-53)
    assert!(one_minus_norm_sqr(c(below, 0.0)) > 0.0);
    assert_eq!(one_minus_norm_sqr(c(below, 0.0)), 2f64.powi(-52) - 2f64.powi(-106));
    // random points near the unit circle vs a 512-bit oracle
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(77);
    let mut wrong = 0;
    for _ in 0..3000 {
        let th: f64 = rng.random_range(-PI..PI);
        let mut z = C64::cis(th);
        match rng.random_range(0..3) {
            0 => z.re = next_down(z.re.abs()).copysign(z.re),
            1 => z.im = next_up(z.im.abs()).copysign(z.im),
            _ => {}
        }
        let p = 512;
        let s = Float::with_val(p, 1) - Float::with_val(p, Float::with_val(p, z.re).square()) - Float::with_val(p, Float::with_val(p, z.im).square());
        let want = if s.is_zero() { Sign::Zero } else if s > 0 { Sign::Positive } else { Sign::Negative };
        if inside_disk(z) != want {
            wrong += 1;
        }
    }
    assert_eq!(wrong, 0);
    // certified inside ⇒ a disk automorphism can be centred there
    assert!(Mobius::disk_automorphism(0.0, c(below, 0.0)).is_ok());
    assert!(matches!(Mobius::disk_automorphism(0.0, c(1.0, 0.0)), Err(MobiusError::NotInsideDisk { .. })));
}

// ------------------------------------------------------------------------------------------
// MPFR framework
// ------------------------------------------------------------------------------------------

#[test]
fn certified_sign_stages_and_true_zero() {
    // far from zero: the filter decides
    let r = certified_sign(
        || (ErrF64::exact(0.3).cosh() * ErrF64::exact(0.4).cosh() - ErrF64::exact(1.14)).into(),
        |p| Some(MpInterval::from_f64(p, 0.3).cosh() * MpInterval::from_f64(p, 0.4).cosh() - MpInterval::from_f64(p, 1.14)),
    )
    .unwrap();
    assert_eq!(r, conformal::exact::mpfr::Certified { sign: Sign::Negative, stage: Stage::Filter });
    // y = fl(cosh x): cosh(x) − y is below one ulp: MPFR decides, matching a 4096-bit oracle
    for &x in &[0.1f64, 0.7, 1.3, 5.0, 20.0] {
        let y = Float::with_val(4096, x).cosh().to_f64();
        let exact = Float::with_val(4096, x).cosh() - y;
        let r = certified_sign(
            || (ErrF64::exact(x).cosh() - ErrF64::exact(y)).into(),
            |p| Some(MpInterval::from_f64(p, x).cosh() - MpInterval::from_f64(p, y)),
        )
        .unwrap();
        let want = if exact > 0 { Sign::Positive } else { Sign::Negative };
        assert_eq!(r.sign, want, "x = {x}");
        assert!(matches!(r.stage, Stage::Mpfr(64) | Stage::Mpfr(128)), "{:?}", r.stage);
    }
    // a true zero: cosh(a + b) − cosh a cosh b − sinh a sinh b
    let (a, b) = (0.37f64, 1.91f64);
    let r = certified_sign(
        || {
            let (ea, eb) = (ErrF64::exact(a), ErrF64::exact(b));
            ((ea + eb).cosh() - ea.cosh() * eb.cosh() - ea.sinh() * eb.sinh()).into()
        },
        |p| {
            let (ia, ib) = (MpInterval::from_f64(p, a), MpInterval::from_f64(p, b));
            Some((&ia + &ib).cosh() - ia.cosh() * ib.cosh() - ia.sinh() * ib.sinh())
        },
    );
    let e = r.unwrap_err();
    assert_eq!(e.max_bits, *PRECISIONS.last().unwrap());
    assert!(e.lo <= 0.0 && e.hi >= 0.0 && e.hi - e.lo <= 1e-300, "{e:?}");
    // an exact zero interval is certified Zero
    let r = mpfr_sign(&PRECISIONS, |p| Some(MpInterval::from_f64(p, 0.3) - MpInterval::from_f64(p, 0.3))).unwrap();
    assert_eq!(r.sign, Sign::Zero);
    // an evaluation that cannot be enclosed (None) is Undecided, not a panic
    assert!(mpfr_sign(&PRECISIONS, |p| MpInterval::from_f64(p, -1.0).sqrt()).is_err());
}

#[test]
fn errf64_bounds_are_rigorous_vs_oracle() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(99);
    let p = 1024;
    for _ in 0..500 {
        let x: f64 = rng.random_range(0.01..4.0);
        let y: f64 = rng.random_range(-3.0..3.0);
        let u: f64 = rng.random_range(-0.99..0.99);
        let (ex, ey, eu) = (ErrF64::exact(x), ErrF64::exact(y), ErrF64::exact(u));
        let (fx, fy, fu) = (Float::with_val(p, x), Float::with_val(p, y), Float::with_val(p, u));
        let exprs: Vec<(ErrF64, Float)> = vec![
            (ex.exp() * ey.sinh() - ex.ln() / ey.cosh(), Float::with_val(p, fx.clone().exp() * fy.clone().sinh()) - Float::with_val(p, fx.clone().ln() / fy.clone().cosh())),
            ((ex.cosh()).acosh() - ex, Float::with_val(p, fx.clone().cosh().acosh() - &fx)),
            (eu.atanh().tanh() * ey.cos() + eu.acos() * ey.sin(), Float::with_val(p, fu.clone().atanh().tanh() * fy.clone().cos()) + Float::with_val(p, fu.clone().acos() * fy.clone().sin())),
            ((ex * ex + ey * ey).sqrt() - (ex.sqr() + 1.0).sqrt(), Float::with_val(p, Float::with_val(p, &fx * &fx) + Float::with_val(p, &fy * &fy)).sqrt() - Float::with_val(p, Float::with_val(p, &fx * &fx) + 1u32).sqrt()),
            ((ex + 1.0).acosh() - (eu * 0.5).sin().sqr(), Float::with_val(p, &fx + 1u32).acosh() - Float::with_val(p, &fu / 2u32).sin().square()),
        ];
        for (k, (v, o)) in exprs.into_iter().enumerate() {
            if !v.is_finite() {
                continue;
            }
            let err = Float::with_val(p, &o - v.v).abs().to_f64_round(Round::Up);
            assert!(err <= v.e, "expression {k}: |{} − oracle| = {err:e} > bound {:e}", v.v, v.e);
        }
        // MpInterval at 64 bits encloses the 1024-bit oracle
        let iv = MpInterval::from_f64(64, x).exp() * MpInterval::from_f64(64, y).sinh() - MpInterval::from_f64(64, x).ln().unwrap() / MpInterval::from_f64(64, y).cosh();
        let o = Float::with_val(p, fx.clone().exp() * fy.clone().sinh()) - Float::with_val(p, fx.clone().ln() / fy.clone().cosh());
        assert!(iv.lo <= o && o <= iv.hi);
        let iv = MpInterval::from_f64(64, u).acos().unwrap() * MpInterval::from_f64(64, y).cos() + MpInterval::from_f64(64, y).sin();
        let o = Float::with_val(p, fu.clone().acos() * fy.clone().cos()) + fy.clone().sin();
        assert!(iv.lo <= o && o <= iv.hi);
    }
}

#[test]
fn mp_interval_functions_enclose_the_oracle() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let p = 1024;
    type F = fn(&MpInterval) -> Option<MpInterval>;
    type G = fn(Float) -> Float;
    let fns: Vec<(&str, F, G, f64, f64)> = vec![
        ("exp", |x| Some(x.exp()), |x| x.exp(), -5.0, 5.0),
        ("ln", |x| x.ln(), |x| x.ln(), 0.01, 9.0),
        ("sinh", |x| Some(x.sinh()), |x| x.sinh(), -4.0, 4.0),
        ("cosh", |x| Some(x.cosh()), |x| x.cosh(), -4.0, 4.0),
        ("tanh", |x| Some(x.tanh()), |x| x.tanh(), -4.0, 4.0),
        ("asinh", |x| Some(x.asinh()), |x| x.asinh(), -4.0, 4.0),
        ("acosh", |x| x.acosh(), |x| x.acosh(), 1.0, 9.0),
        ("atanh", |x| x.atanh(), |x| x.atanh(), -0.99, 0.99),
        ("cos", |x| Some(x.cos()), |x| x.cos(), -7.0, 7.0),
        ("sin", |x| Some(x.sin()), |x| x.sin(), -7.0, 7.0),
        ("acos", |x| x.acos(), |x| x.acos(), -1.0, 1.0),
        ("sqrt", |x| x.sqrt(), |x| x.sqrt(), 0.0, 9.0),
        ("sqr", |x| Some(x.sqr()), |x| x.square(), -3.0, 3.0),
        ("abs", |x| Some(x.abs()), |x| x.abs(), -3.0, 3.0),
        ("mul", |x| Some(x * &MpInterval::from_f64_pair(64, -0.7, 0.3)), |x| x * 0.3f64, -3.0, 3.0),
        ("div", |x| Some(x / &MpInterval::from_f64_pair(64, -2.0, -0.5)), |x| x / -0.5f64, -3.0, 3.0),
    ];
    for (name, f, g, lo, hi) in fns {
        for _ in 0..40 {
            let a: f64 = rng.random_range(lo..hi);
            let w: f64 = if rng.random_bool(0.3) { 0.0 } else { rng.random_range(0.0..0.5) };
            let b = (a + w).min(hi);
            let iv = f(&MpInterval::from_f64_pair(64, a, b)).unwrap();
            for k in 0..=4 {
                let x = a + (b - a) * k as f64 / 4.0;
                let y = g(Float::with_val(p, x));
                assert!(iv.lo <= y && y <= iv.hi, "{name} on [{a}, {b}] misses f({x})");
            }
        }
    }
    // domains: entirely outside → None; division by an interval containing 0 → unbounded
    assert!(MpInterval::from_f64_pair(64, -2.0, -1.0).sqrt().is_none());
    assert!(MpInterval::from_f64_pair(64, 1.5, 2.0).acos().is_none());
    let w = MpInterval::from_f64(64, 1.0) / MpInterval::from_f64_pair(64, -1.0, 1.0);
    assert!(w.sign().is_none() && w.lo.is_infinite() && w.hi.is_infinite());
}

// ------------------------------------------------------------------------------------------
// cross ratio: special values, errors
// ------------------------------------------------------------------------------------------

#[test]
fn cross_ratio_special_values_and_errors() {
    let (a, b, d) = (c(0.3, 0.1), c(-0.2, 0.5), c(0.9, -0.4));
    // z1 = z3 → 0; z1 = z4 → ∞; z3 = z4 → 1; three equal → undefined
    assert_eq!(cross_ratio([fin(a), fin(b), fin(a), fin(d)]).unwrap(), fin(C64::ZERO));
    assert_eq!(cross_ratio([fin(a), fin(b), fin(d), fin(a)]).unwrap(), Point::Infinity);
    assert!(chordal(cross_ratio([fin(a), fin(b), fin(d), fin(d)]).unwrap(), fin(C64::ONE)) < 1e-15);
    assert!(matches!(cross_ratio([fin(a), fin(a), fin(a), fin(d)]), Err(CrossRatioError::Undefined { .. })));
    assert!(matches!(cross_ratio([fin(c(f64::NAN, 0.0)), fin(a), fin(b), fin(d)]), Err(CrossRatioError::NonFinite { index: 0, .. })));
    // (z, 1, 0, ∞) = z
    let z = c(0.7, -1.3);
    assert!(chordal(cross_ratio([fin(z), fin(C64::ONE), fin(C64::ZERO), Point::Infinity]).unwrap(), fin(z)) < 1e-15);
    // ∞ in first position: (∞, z2, z3, z4) = (z2 − z4)/(z2 − z3)
    let v = cross_ratio([Point::Infinity, fin(a), fin(b), fin(d)]).unwrap();
    assert!(chordal(v, fin((a - d) / (a - b))) < 1e-15);
    let r = cross_ratio_certified([fin(a), fin(b), fin(d), fin(a)], 1e-12).unwrap();
    assert_eq!((r.value, r.bound, r.stage), (Point::Infinity, 0.0, Stage::Exact));
    let r = cross_ratio_certified([Point::Infinity, fin(a), fin(b), fin(d)], 1e-12).unwrap();
    assert!(chordal(r.value, fin((a - d) / (a - b))) < 1e-15);
}

// ------------------------------------------------------------------------------------------
// errors and reports
// ------------------------------------------------------------------------------------------

#[test]
fn typed_errors_on_bad_input() {
    assert!(matches!(Mobius::new(C64::ONE, C64::ONE, C64::ONE, C64::ONE), Err(MobiusError::Singular { .. })));
    assert!(matches!(
        Mobius::new(c(f64::INFINITY, 0.0), C64::ZERO, C64::ZERO, C64::ONE),
        Err(MobiusError::NonFinite { entry: "a", .. })
    ));
    let p = [fin(C64::ZERO), fin(C64::ONE), fin(C64::ZERO)];
    assert!(matches!(
        Mobius::from_three_points(p, p),
        Err(MobiusError::CoincidentPoints { side: "source", i: 0, j: 2 })
    ));
    assert!(matches!(Geodesic::through(c(0.1, 0.0), c(0.1, 0.0)), Err(PoincareError::CoincidentPoints { .. })));
    assert!(matches!(Geodesic::through(c(1.0, 0.0), c(0.1, 0.0)), Err(PoincareError::NotInside { which: "z1", .. })));
    assert!(from_klein(c(1.0, 0.0)).is_err());
    assert!(log_at(C64::ZERO, c(0.0, 1.0)).is_err());
    assert_eq!(distance(C64::ZERO, c(1.0, 0.0)), f64::INFINITY);
    // geodesics through 0 are diameters, decided exactly
    assert!(Geodesic::through(c(0.5, 0.25), c(-0.25, -0.125)).unwrap().is_diameter());
    assert!(matches!(Geodesic::through(c(0.5, 0.25), c(-0.25, 0.125)).unwrap().shape(), GeodesicShape::Arc { .. }));
    // common perpendicular of crossing geodesics is refused
    let g1 = Geodesic::diameter(C64::ONE).unwrap();
    let g2 = Geodesic::diameter(C64::I).unwrap();
    assert!(matches!(
        common_perpendicular(&g1, &g2),
        Err(PoincareError::NotUltraparallel { relation: GeodesicRelation::Intersecting })
    ));
    assert_eq!(g1.relation(&g1), GeodesicRelation::Equal);
    // asymptotic: shared ideal endpoint 1
    let g3 = Geodesic::from_endpoints(C64::ONE, C64::I).unwrap();
    assert_eq!(g1.relation(&g3), GeodesicRelation::Asymptotic);
    // axis of a non-hyperbolic map
    assert!(matches!(
        Mobius::disk_automorphism(1.0, C64::ZERO).unwrap().axis(),
        Err(MobiusError::NotHyperbolic { kind: MobiusKind::Elliptic })
    ));
    // mass center errors
    let params = MassCenterParams::default();
    assert_eq!(mass_center(&[], &[], &params).unwrap_err(), MassCenterError::Empty);
    assert!(matches!(mass_center(&[C64::ZERO], &[1.0, 2.0], &params), Err(MassCenterError::LengthMismatch { .. })));
    assert!(matches!(mass_center(&[C64::ZERO], &[-1.0], &params), Err(MassCenterError::BadWeight { index: 0, .. })));
    assert!(matches!(mass_center(&[C64::ZERO], &[0.0], &params), Err(MassCenterError::ZeroTotalWeight)));
    assert!(matches!(
        mass_center(&[C64::ZERO, c(0.0, 1.0)], &[1.0, 1.0], &params),
        Err(MassCenterError::NotInside { index: 1, .. })
    ));
}

#[test]
fn mass_center_reports_non_convergence() {
    let pts = [c(0.5, 0.1), c(-0.3, 0.4), c(0.1, -0.6)];
    let params = MassCenterParams { max_iterations: 2, tolerance: 1e-14, ..Default::default() };
    // gated (default): non-convergence is an error carrying the report and the centre
    match mass_center(&pts, &[1.0, 2.0, 3.0], &params) {
        Err(MassCenterError::CheckFailed(f)) => {
            assert!(f.failed().iter().any(|c| c.name == "mass_center_step"));
            assert!(f.result::<conformal::hyperbolic::MassCenter>().is_some_and(|m| !m.converged));
        }
        other => panic!("expected CheckFailed, got {other:?}"),
    }
    let params = MassCenterParams { policy: conformal::report::CheckPolicy::Lenient, ..params };
    let r = mass_center(&pts, &[1.0, 2.0, 3.0], &params).unwrap();
    assert!(r.report.lenient);
    assert!(!r.converged);
    assert_eq!(r.report.iterations, 2);
    assert_eq!(r.report.residuals.len(), 2);
    assert!(!r.report.all_passed());
    assert!(r.report.notes.iter().any(|n| n.contains("did not converge")));
    // with the default parameters it converges; residuals decrease
    let r = mass_center(&pts, &[1.0, 2.0, 3.0], &MassCenterParams::default()).unwrap();
    assert!(r.converged && r.report.all_passed());
    assert!(r.report.residuals.windows(2).all(|w| w[1] <= w[0] * 1.0001 + 1e-15));
    // widely spread points (far from the centre of the disk): the safeguarded iteration
    // still converges to the minimiser
    let spread = [c(0.999, 0.0), c(-0.999, 0.0), c(0.0, 0.999), c(0.3, -0.95)];
    let r = mass_center(&spread, &[1.0, 1.0, 1.0, 1.0], &MassCenterParams::default()).unwrap();
    assert!(r.converged, "{:?}", r.report);
    let grad: C64 = spread.iter().fold(C64::ZERO, |s, &z| s + log_at(r.center, z).unwrap());
    assert!(grad.abs() < 1e-8, "gradient {}", grad.abs());
}

#[test]
fn common_perpendicular_analytic_cases() {
    // γ1 with endpoints e^{±ia} (centre 1/cos a on the real axis) crosses the real axis at
    // t = (1 − sin a)/cos a; its mirror image γ2 (endpoints −e^{±ia}) is ultraparallel to it,
    // the perpendicular is the real diameter and the distance is 2·ρ(0, t) = 4·atanh t.
    for &a in &[0.1f64, 0.5, 1.0, 1.4, 1.55] {
        let g1 = Geodesic::from_endpoints(C64::cis(-a), C64::cis(a)).unwrap();
        let g2 = Geodesic::from_endpoints(-C64::cis(-a), -C64::cis(a)).unwrap();
        assert_eq!(g1.relation(&g2), GeodesicRelation::Ultraparallel);
        let cp = common_perpendicular(&g1, &g2).unwrap();
        let t = (1.0 - a.sin()) / a.cos();
        assert!(cp.geodesic.is_diameter() || cp.geodesic.kappa() < 1e-15, "{:?}", cp.geodesic);
        assert!((cp.feet[0] - c(t, 0.0)).abs() < 1e-12, "{:?} vs {t}", cp.feet);
        assert!((cp.feet[1] - c(-t, 0.0)).abs() < 1e-12);
        let want = 4.0 * t.atanh();
        assert!((cp.distance - want).abs() < 1e-10 * (1.0 + want), "{} vs {want}", cp.distance);
        // against a diameter (the imaginary axis): a singular system, decided exactly
        let d = Geodesic::diameter(C64::I).unwrap();
        assert_eq!(d.relation(&g1), GeodesicRelation::Ultraparallel);
        let cp = common_perpendicular(&d, &g1).unwrap();
        assert!(cp.geodesic.is_diameter());
        assert!(cp.feet[0].abs() < 1e-15 && (cp.feet[1] - c(t, 0.0)).abs() < 1e-12);
        assert!((cp.distance - 2.0 * t.atanh()).abs() < 1e-10);
        // the axis of σ2∘σ1 is the same line and translates by twice the distance
        let m = g2.reflection().compose(&g1.reflection());
        assert_eq!(m.classify().kind, MobiusKind::Hyperbolic);
        assert!((m.translation_length().unwrap() - 2.0 * want).abs() < 1e-8 * (1.0 + want));
        let ax = m.axis().unwrap();
        assert!(ax.euclidean_distance(C64::ZERO) < 1e-12 && ax.euclidean_distance(c(0.5, 0.0)) < 1e-12);
    }
    // geodesics sharing the ideal endpoint 1 are asymptotic, crossing ones intersect
    let g = Geodesic::from_endpoints(C64::ONE, C64::cis(2.0)).unwrap();
    let h = Geodesic::from_endpoints(C64::ONE, C64::cis(-2.0)).unwrap();
    assert_eq!(g.relation(&h), GeodesicRelation::Asymptotic);
    let k = Geodesic::from_endpoints(C64::cis(1.0), C64::cis(-1.0)).unwrap();
    assert_eq!(g.relation(&k), GeodesicRelation::Intersecting);
    let x = g.intersection(&k).unwrap();
    assert!(g.euclidean_distance(x) < 1e-14 && k.euclidean_distance(x) < 1e-14);
    assert_eq!(Geodesic::from_endpoints(C64::cis(2.0), C64::ONE).unwrap().relation(&g), GeodesicRelation::Equal);
}

/// The mass-center check comes from `verify` (its own Möbius normalisation and log map): it
/// agrees with the iteration's own gradient at the returned centre, vanishes at the centre of
/// a symmetric configuration and is the (weighted mean) distance when the centre is planted off.
#[test]
fn mass_center_gradient_is_rederived_by_verify() {
    let pts = [c(0.5, 0.1), c(-0.3, 0.4), c(0.1, -0.6)];
    let w = [1.0, 2.0, 3.0];
    let r = mass_center(&pts, &w, &MassCenterParams::default()).unwrap();
    let lib = r.report.measurements.iter().find(|m| m.name == "mass_center_gradient_library").unwrap().value;
    let chk = r.report.checks.iter().find(|c| c.name == "mass_center_gradient").unwrap();
    assert!(chk.pass && (chk.value - lib).abs() < 1e-12, "verify {} vs library {lib}", chk.value);
    let sym = [[0.5, 0.0], [-0.5, 0.0]];
    assert!(verify::layout::mass_center_gradient(&sym, &[1.0, 1.0], [0.0, 0.0]) < 1e-15);
    // planted: the centre moved to 0.1 — both points pull it back by their distances
    let d = |a: f64, b: f64| 2.0 * ((a - b) / (1.0 - a * b)).abs().atanh();
    let g = verify::layout::mass_center_gradient(&sym, &[1.0, 1.0], [0.1, 0.0]);
    assert!((g - 0.5 * (d(-0.5, 0.1) - d(0.5, 0.1))).abs() < 1e-13, "{g}");
    assert!(verify::layout::mass_center_gradient(&sym, &[1.0, 1.0], [1.0, 0.0]).is_nan());
}
