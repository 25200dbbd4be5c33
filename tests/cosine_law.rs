//! Cosine laws of E², H², S² and the circle-packing metrics of the discrete Ricci flow:
//! round trips, analytic values, angle sums and areas, MPFR oracles (512+ bits) for the
//! certified triangle inequality and for needle / cap angles, Jacobians against central
//! differences.
mod support_seed;
use conformal::hyperbolic::cosine_law::{
    angle_length_derivatives, angles_from_lengths, check_lengths, lengths_from_angles, triangle_area,
    triangle_inequality, CosineLawError, Geometry,
};
use conformal::ricci::circle_packing::{
    angle_jacobian, edge_length, eta_from_lengths, initial_packing, radius_from_u, scheme_eta, tangent_radii,
    triangle_angles_and_jacobian, u_from_radius, CirclePackingError, PackingScheme,
};
use conformal::HalfEdgeMesh;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rug::float::Constant;
use rug::Float;
use std::f64::consts::PI;

const GEOMS: [Geometry; 3] = [Geometry::Euclidean, Geometry::Hyperbolic, Geometry::Spherical];
const SCHEMES: [PackingScheme; 3] = [PackingScheme::Tangential, PackingScheme::Thurston, PackingScheme::InversiveDistance];
const PREC: u32 = 512;

// ------------------------------------------------------------------------------------------
// helpers and MPFR oracles

fn next_up(x: f64) -> f64 {
    if x.is_nan() || x == f64::INFINITY {
        return x;
    }
    if x == 0.0 {
        return f64::from_bits(1);
    }
    let b = x.to_bits();
    f64::from_bits(if x > 0.0 { b + 1 } else { b - 1 })
}

fn next_down(x: f64) -> f64 {
    -next_up(-x)
}

fn ulps(a: f64, b: f64) -> u64 {
    assert!(a.is_finite() && b.is_finite() && a >= 0.0 && b >= 0.0, "{a} {b}");
    (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
}

/// Exact truth of the existence conditions, in MPFR: sums of doubles exactly (2300 bits),
/// π at 1024 bits.
fn oracle_triangle(g: Geometry, l: [f64; 3]) -> bool {
    if !l.iter().all(|x| x.is_finite() && *x > 0.0) {
        return false;
    }
    let p = 2300;
    for i in 0..3 {
        let s = Float::with_val(p, l[(i + 1) % 3]) + l[(i + 2) % 3] - l[i];
        if s <= 0 {
            return false;
        }
    }
    if g == Geometry::Spherical {
        let pi = Float::with_val(1024, Constant::Pi);
        if l.iter().any(|&x| Float::with_val(p, x) >= pi) {
            return false;
        }
        let per = Float::with_val(p, l[0]) + l[1] + l[2];
        let two_pi = Float::with_val(1024, &pi * 2u32);
        if per >= two_pi {
            return false;
        }
    }
    true
}

/// Angles by `acos` of the cosine law at 512 bits, rounded to f64.
fn mp_angles(g: Geometry, l: [f64; 3]) -> [f64; 3] {
    let f = |x: f64| Float::with_val(PREC, x);
    let mut out = [0.0; 3];
    for i in 0..3 {
        let (a, b, c) = (f(l[i]), f(l[(i + 1) % 3]), f(l[(i + 2) % 3]));
        let cos = match g {
            Geometry::Euclidean => {
                let num = Float::with_val(PREC, &b * &b) + Float::with_val(PREC, &c * &c) - Float::with_val(PREC, &a * &a);
                num / (Float::with_val(PREC, &b * &c) * 2u32)
            }
            Geometry::Hyperbolic => {
                let num = Float::with_val(PREC, b.clone().cosh() * c.clone().cosh()) - a.clone().cosh();
                num / Float::with_val(PREC, b.clone().sinh() * c.clone().sinh())
            }
            Geometry::Spherical => {
                let num = Float::with_val(PREC, a.clone().cos()) - Float::with_val(PREC, b.clone().cos() * c.clone().cos());
                num / Float::with_val(PREC, b.clone().sin() * c.clone().sin())
            }
        };
        out[i] = cos.acos().to_f64();
    }
    out
}

/// π − Σθ (H²) or Σθ − π (S²) or Heron (E²) at 512 bits.
fn mp_area(g: Geometry, l: [f64; 3]) -> f64 {
    let f = |x: f64| Float::with_val(PREC, x);
    let mut sum = Float::with_val(PREC, 0);
    for i in 0..3 {
        let (a, b, c) = (f(l[i]), f(l[(i + 1) % 3]), f(l[(i + 2) % 3]));
        let cos = match g {
            Geometry::Euclidean => return mp_heron(l),
            Geometry::Hyperbolic => {
                (Float::with_val(PREC, b.clone().cosh() * c.clone().cosh()) - a.clone().cosh())
                    / Float::with_val(PREC, b.clone().sinh() * c.clone().sinh())
            }
            Geometry::Spherical => {
                (Float::with_val(PREC, a.clone().cos()) - Float::with_val(PREC, b.clone().cos() * c.clone().cos()))
                    / Float::with_val(PREC, b.clone().sin() * c.clone().sin())
            }
        };
        sum += cos.acos();
    }
    let pi = Float::with_val(PREC, Constant::Pi);
    match g {
        Geometry::Hyperbolic => (pi - sum).to_f64(),
        _ => (sum - pi).to_f64(),
    }
}

fn mp_heron(l: [f64; 3]) -> f64 {
    let f = |x: f64| Float::with_val(PREC, x);
    let s = (f(l[0]) + l[1] + l[2]) / 2u32;
    let prod = Float::with_val(PREC, &s - l[0]) * Float::with_val(PREC, &s - l[1]) * Float::with_val(PREC, &s - l[2]) * &s;
    prod.sqrt().to_f64()
}

/// A well-shaped valid triangle from tangent radii (x, y, z) scaled by `scale`.
fn from_tangent(x: f64, y: f64, z: f64, scale: f64) -> [f64; 3] {
    [(y + z) * scale, (z + x) * scale, (x + y) * scale]
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

// ------------------------------------------------------------------------------------------
// analytic values

#[test]
fn equilateral_analytic_angles() {
    for &l in &[1e-3, 0.3, 1.0, 2.0, 2.09] {
        let e = angles_from_lengths(Geometry::Euclidean, [l; 3]).unwrap();
        for t in e {
            assert!(ulps(t, PI / 3.0) <= 2, "E² equilateral {t}");
        }
        let h = angles_from_lengths(Geometry::Hyperbolic, [l; 3]).unwrap();
        let want_h = (l.cosh() / (1.0 + l.cosh())).acos();
        let s = angles_from_lengths(Geometry::Spherical, [l; 3]).unwrap();
        let want_s = (l.cos() / (1.0 + l.cos())).acos();
        for i in 0..3 {
            assert!((h[i] - want_h).abs() <= 1e-8 * want_h, "H² equilateral l={l}: {} vs {want_h}", h[i]);
            assert!((s[i] - want_s).abs() <= 1e-8 * want_s, "S² equilateral l={l}: {} vs {want_s}", s[i]);
            // And against the 512-bit oracle, ulp-tight.
            let mh = mp_angles(Geometry::Hyperbolic, [l; 3])[i];
            let ms = mp_angles(Geometry::Spherical, [l; 3])[i];
            assert!(ulps(h[i], mh) <= 4, "H² l={l}: {} vs {mh}", h[i]);
            assert!(ulps(s[i], ms) <= 4, "S² l={l}: {} vs {ms}", s[i]);
        }
        assert!(h[0] < PI / 3.0 && s[0] > PI / 3.0);
    }
    // Large hyperbolic equilateral: 2 sin²(θ/2) = 1 − cos θ = 1/(1 + cosh l).
    let h = angles_from_lengths(Geometry::Hyperbolic, [60.0; 3]).unwrap();
    let want = 2.0 * (0.5f64 / (1.0 + 60f64.cosh())).sqrt().asin();
    assert!(rel(h[0], want) < 1e-13, "{} vs {want}", h[0]);
    // Tiny triangles: the area comes from L'Huilier, not from the cancelling π − Σθ.
    for g in GEOMS {
        for l in [[1e-6, 1e-6, 1e-6], [3e-5, 4e-5, 5e-5], [1e-4, 1e-4, 1.5e-4]] {
            let a = triangle_area(g, l).unwrap();
            let want = mp_area(g, l);
            assert!(rel(a, want) < 1e-14, "{g:?} {l:?}: area {a} vs {want}");
        }
    }
    // Spherical equilateral of side π/2: octant, all angles π/2, area π/2.
    let s = angles_from_lengths(Geometry::Spherical, [PI / 2.0; 3]).unwrap();
    for t in s {
        assert!(ulps(t, PI / 2.0) <= 2);
    }
    assert!(rel(triangle_area(Geometry::Spherical, [PI / 2.0; 3]).unwrap(), PI / 2.0) < 1e-15);
}

#[test]
fn right_triangles_and_lengths_from_angles_analytic() {
    // E² 3-4-5.
    let t = angles_from_lengths(Geometry::Euclidean, [3.0, 4.0, 5.0]).unwrap();
    assert!(ulps(t[2], PI / 2.0) <= 2);
    assert!(rel(t[0], (0.6f64).asin()) < 1e-15);
    assert!(rel(triangle_area(Geometry::Euclidean, [3.0, 4.0, 5.0]).unwrap(), 6.0) < 1e-15);
    // E² lengths normalized to unit circumdiameter: 30-60-90 → (1/2, √3/2, 1).
    let l = lengths_from_angles(Geometry::Euclidean, [PI / 6.0, PI / 3.0, PI / 2.0]).unwrap();
    assert!(rel(l[0], 0.5) < 1e-15 && rel(l[1], 3f64.sqrt() / 2.0) < 1e-15 && rel(l[2], 1.0) < 1e-15);
    // H²: angles (π/2, π/4, π/4)... angle sum = π: rejected; (π/3, π/4, π/5) is valid.
    // Ideal limit: equilateral angles θ → the length from cos θ = cosh l/(1+cosh l).
    for &theta in &[0.1, 0.5, 1.0, 1.04] {
        let l = lengths_from_angles(Geometry::Hyperbolic, [theta; 3]).unwrap();
        let want = (theta.cos() / (1.0 - theta.cos())).acosh();
        assert!(rel(l[0], want) < 1e-12, "H² θ={theta}: {} vs {want}", l[0]);
    }
    for &theta in &[1.05, 1.5, PI / 2.0, 2.0, 2.5] {
        let l = lengths_from_angles(Geometry::Spherical, [theta; 3]).unwrap();
        // cos θ = cos l/(1 + cos l) → cos l = cos θ/(1 − cos θ).
        let want = (theta.cos() / (1.0 - theta.cos())).acos();
        assert!(rel(l[0], want) < 1e-12, "S² θ={theta}: {} vs {want}", l[0]);
    }
    // Octant.
    let l = lengths_from_angles(Geometry::Spherical, [PI / 2.0; 3]).unwrap();
    for x in l {
        assert!(ulps(x, PI / 2.0) <= 4, "{x}");
    }
}

// ------------------------------------------------------------------------------------------
// needles and caps vs MPFR

#[test]
fn needles_and_caps_few_ulps() {
    let cases: [[f64; 3]; 4] = [[1.0, 1.0, 1e-12], [1.0, 1.0, 2.0 - 1e-12], [1e-12, 1.0, 1.0], [1.0, 2.0 - 1e-12, 1.0]];
    for g in GEOMS {
        for l in cases {
            let got = angles_from_lengths(g, l).unwrap();
            let want = mp_angles(g, l);
            for i in 0..3 {
                assert!(ulps(got[i], want[i]) <= 4, "{g:?} {l:?} corner {i}: {} vs {} ({} ulps)", got[i], want[i], ulps(got[i], want[i]));
            }
        }
    }
    // Large hyperbolic triangles (sinh/cosh overflow-free) and nearly antipodal spherical ones
    // (perimeter 2π − 1e-6, reflected against 2π).
    let more: [(Geometry, [f64; 3]); 6] = [
        (Geometry::Hyperbolic, [30.0, 30.0, 1.0]),
        (Geometry::Hyperbolic, [100.0, 100.0, 150.0]),
        (Geometry::Hyperbolic, [1.0, 20.0, 20.5]),
        (Geometry::Spherical, [PI - 1e-6, PI - 1e-6, 1e-6]),
        (Geometry::Spherical, [3.0, 3.0, 0.2831853]),
        (Geometry::Spherical, [2.0, 2.0, 2.0 * PI - 4.0 - 1e-9]),
    ];
    for (g, l) in more {
        let got = angles_from_lengths(g, l).unwrap();
        let want = mp_angles(g, l);
        for i in 0..3 {
            assert!(ulps(got[i], want[i]) <= 4, "{g:?} {l:?} corner {i}: {} vs {} ({} ulps)", got[i], want[i], ulps(got[i], want[i]));
        }
    }
    // Extreme needle and cap in E²: relative accuracy of the tiny angle / of π − θ.
    let l = [1.0, 1.0, 1e-300];
    let t = angles_from_lengths(Geometry::Euclidean, l).unwrap();
    assert!(rel(t[2], 1e-300) < 1e-15, "{}", t[2]);
    let t = angles_from_lengths(Geometry::Hyperbolic, l).unwrap();
    // θ ≈ c / sinh(1) for a hyperbolic needle with unit sides.
    assert!(rel(t[2], 1e-300 / 1f64.sinh()) < 1e-14, "{}", t[2]);
}

proptest! {
    #![proptest_config(support_seed::proptest_cfg(128, 0xc05_0001))]

    #[test]
    fn random_needles_and_caps_vs_mpfr(
        gi in 0usize..3, a in 0.3f64..1.2, k in 3i32..14, w in -0.9f64..0.9, cap in any::<bool>(), perm in 0usize..3
    ) {
        needle_or_cap_vs_mpfr(gi, a, k, w, cap, perm)?;
    }
}

/// A needle (`cap = false`: one side `a·10⁻ᵏ`) or a cap (`cap = true`: one side `10⁻ᵏ` short of
/// the sum of the others), its angles within 6 ulps of the MPFR oracle's.
fn needle_or_cap_vs_mpfr(gi: usize, a: f64, k: i32, w: f64, cap: bool, perm: usize) -> Result<(), TestCaseError> {
    let g = GEOMS[gi];
    let eps = 10f64.powi(-k);
    let l0 = if cap {
        let b = a * (1.0 + w.abs());
        [a, b, (a + b) * (1.0 - eps)]
    } else {
        let c = a * eps;
        [a, a + c * w, c]
    };
    let l = [l0[perm], l0[(perm + 1) % 3], l0[(perm + 2) % 3]];
    prop_assume!(oracle_triangle(g, l));
    let got = angles_from_lengths(g, l).unwrap();
    let want = mp_angles(g, l);
    for i in 0..3 {
        prop_assert!(ulps(got[i], want[i]) <= 6, "{:?} {:?} corner {}: {} vs {} ({} ulps)", g, l, i, got[i], want[i], ulps(got[i], want[i]));
    }
    Ok(())
}

/// A case proptest once shrank to (kept when its failure file was replaced by fixed seeds).
#[test]
fn hyperbolic_needle_regression() {
    needle_or_cap_vs_mpfr(1, 1.1540446944940734, 10, 0.5416228999146052, false, 0).unwrap();
}

// ------------------------------------------------------------------------------------------
// certified triangle inequality, one ulp from the boundary

fn check_predicate(g: Geometry, l: [f64; 3], wrong: &mut Vec<String>) {
    let truth = oracle_triangle(g, l);
    if triangle_inequality(g, l) != truth {
        wrong.push(format!("{g:?} {l:?}: predicate {} oracle {truth}", !truth));
    }
    match angles_from_lengths(g, l) {
        Ok(t) => {
            if !truth || !t.iter().all(|x| x.is_finite() && *x >= 0.0 && *x <= PI) {
                wrong.push(format!("{g:?} {l:?}: angles {t:?} but oracle {truth}"));
            }
        }
        Err(_) if truth => wrong.push(format!("{g:?} {l:?}: refused a valid triangle")),
        Err(_) => {}
    }
}

fn boundary_candidates(c0: f64) -> [f64; 5] {
    [next_down(next_down(c0)), next_down(c0), c0, next_up(c0), next_up(next_up(c0))]
}

#[test]
fn certified_predicate_at_the_boundary_seeded() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_c051);
    let mut wrong = Vec::new();
    let mut n_true = 0usize;
    let mut n_false = 0usize;
    for g in GEOMS {
        for _ in 0..400 {
            // l_k = l_i + l_j (rounded) and its neighbours.
            let (a, b) = if g == Geometry::Spherical {
                (rng.random_range(1e-6..1.5), rng.random_range(1e-6..1.5))
            } else {
                (2f64.powf(rng.random_range(-30.0..8.0)), 2f64.powf(rng.random_range(-30.0..8.0)))
            };
            for c in boundary_candidates(a + b) {
                for l in [[a, b, c], [c, a, b], [b, c, a]] {
                    if oracle_triangle(g, l) { n_true += 1 } else { n_false += 1 }
                    check_predicate(g, l, &mut wrong);
                }
            }
        }
        if g == Geometry::Spherical {
            for _ in 0..400 {
                // Perimeter within an ulp of 2π.
                let a = rng.random_range(2.0..3.1);
                let b = rng.random_range(2.0..3.1);
                let c0 = 2.0 * PI - a - b;
                for c in boundary_candidates(c0) {
                    let l = [a, b, c];
                    if oracle_triangle(g, l) { n_true += 1 } else { n_false += 1 }
                    check_predicate(g, l, &mut wrong);
                }
                // Sides within an ulp of π are rejected / accepted exactly.
                for c in boundary_candidates(PI) {
                    check_predicate(g, [c, 2.0, 2.0], &mut wrong);
                }
            }
        }
    }
    // Perimeters within ~1e-32 of 2π, beyond the double-double filter: (PI, PI, 2·PI_LO) and
    // its neighbours, where PI + PI_LO is the double-double π.
    let pi_lo = 1.2246467991473532e-16;
    for c in boundary_candidates(2.0 * pi_lo) {
        for l in [[PI, PI, c], [PI, c, PI], [next_down(PI), PI, c]] {
            if oracle_triangle(Geometry::Spherical, l) { n_true += 1 } else { n_false += 1 }
            check_predicate(Geometry::Spherical, l, &mut wrong);
        }
    }
    assert!(wrong.is_empty(), "{} wrong answers, e.g. {:?}", wrong.len(), &wrong[..wrong.len().min(5)]);
    assert!(n_true > 500 && n_false > 500, "both outcomes exercised: {n_true} true, {n_false} false");
}

fn qc_boundary(gi: u8, a: f64, b: f64, k: i8) -> bool {
    let g = GEOMS[(gi % 3) as usize];
    let (a, b) = (a.abs() % 1.5, b.abs() % 1.5);
    if !(a > 0.0 && b > 0.0) {
        return true;
    }
    let mut c = a + b;
    for _ in 0..(k.rem_euclid(5)) {
        c = next_up(c);
    }
    if k < 0 {
        for _ in 0..4 {
            c = next_down(c);
        }
    }
    let l = [a, c, b];
    triangle_inequality(g, l) == oracle_triangle(g, l)
}

#[test]
fn quickcheck_predicate_matches_oracle() {
    support_seed::quickcheck(300, 10_000, 0xc05_0004).quickcheck(qc_boundary as fn(u8, f64, f64, i8) -> bool);
}

#[test]
fn typed_errors_name_the_failing_inequality() {
    let e = angles_from_lengths(Geometry::Euclidean, [1.0, 1.0, 2.0]).unwrap_err();
    assert_eq!(e, CosineLawError::TriangleInequality { index: 2, lengths: [1.0, 1.0, 2.0] });
    assert!(e.to_string().contains("l[2]"), "{e}");
    let e = angles_from_lengths(Geometry::Hyperbolic, [5.0, 1.0, 2.0]).unwrap_err();
    assert!(matches!(e, CosineLawError::TriangleInequality { index: 0, .. }));
    let e = angles_from_lengths(Geometry::Spherical, [3.0, 3.0, 3.0]).unwrap_err();
    assert!(matches!(e, CosineLawError::SphericalPerimeter { .. }), "{e:?}");
    let e = angles_from_lengths(Geometry::Spherical, [1.0, 3.2, 3.0]).unwrap_err();
    assert!(matches!(e, CosineLawError::SphericalLengthTooLong { index: 1, .. }), "{e:?}");
    let e = angles_from_lengths(Geometry::Euclidean, [1.0, f64::NAN, 1.0]).unwrap_err();
    assert!(matches!(e, CosineLawError::InvalidLength { index: 1, .. }));
    assert!(matches!(check_lengths(Geometry::Euclidean, [1.0, 1.0, -0.0]), Err(CosineLawError::InvalidLength { index: 2, .. })));
    // 1 + 1 + (PI − 2) = PI < π exactly: a valid (tiny) hyperbolic triangle.
    let tiny = lengths_from_angles(Geometry::Hyperbolic, [1.0, 1.0, PI - 2.0]).unwrap();
    assert!(tiny.iter().all(|&x| x > 0.0 && x < 1e-7), "{tiny:?}");
    let e = lengths_from_angles(Geometry::Hyperbolic, [1.0, 1.0, 1.2]).unwrap_err();
    assert!(matches!(e, CosineLawError::AngleSum { geometry: Geometry::Hyperbolic, .. }), "{e:?}");
    let e = lengths_from_angles(Geometry::Spherical, [1.0, 1.0, 1.0]).unwrap_err();
    assert!(matches!(e, CosineLawError::AngleSum { geometry: Geometry::Spherical, .. }), "{e:?}");
    let e = lengths_from_angles(Geometry::Spherical, [3.0, 3.0, 1.0]).unwrap_err();
    assert!(matches!(e, CosineLawError::PolarTriangleInequality { index: 2, .. }), "{e:?}");
    let e = lengths_from_angles(Geometry::Euclidean, [1.0, 1.0, 1.0]).unwrap_err();
    assert!(matches!(e, CosineLawError::AngleSum { geometry: Geometry::Euclidean, .. }), "{e:?}");
    let e = lengths_from_angles(Geometry::Euclidean, [0.0, 1.0, PI - 1.0]).unwrap_err();
    assert!(matches!(e, CosineLawError::InvalidAngle { index: 0, .. }), "{e:?}");
    // Serde names.
    assert_eq!(serde_json::to_string(&Geometry::Hyperbolic).unwrap(), "\"hyperbolic\"");
    assert_eq!(serde_json::to_string(&PackingScheme::InversiveDistance).unwrap(), "\"inversive_distance\"");
    assert_eq!(serde_json::from_str::<Geometry>("\"spherical\"").unwrap(), Geometry::Spherical);
}

// ------------------------------------------------------------------------------------------
// round trips, angle sums and areas

fn scale_for(g: Geometry, x: f64, y: f64, z: f64, s: f64) -> f64 {
    match g {
        Geometry::Euclidean => s * 10.0,
        Geometry::Hyperbolic => s * 4.0,
        // perimeter 2(x+y+z)·scale < 0.95·2π
        Geometry::Spherical => s * 0.95 * PI / (x + y + z),
    }
}

proptest! {
    #![proptest_config(support_seed::proptest_cfg(256, 0xc05_0002))]

    #[test]
    fn lengths_angles_lengths_round_trip(gi in 0usize..3, x in 0.2f64..1.0, y in 0.2f64..1.0, z in 0.2f64..1.0, s in 0.01f64..1.0) {
        let g = GEOMS[gi];
        let l = from_tangent(x, y, z, scale_for(g, x, y, z, s));
        let t = angles_from_lengths(g, l).unwrap();
        let back = lengths_from_angles(g, t).unwrap();
        if g == Geometry::Euclidean {
            // Unit circumdiameter: compare shapes.
            for i in 0..3 {
                prop_assert!(rel(back[i] / back[0], l[i] / l[0]) < 1e-12, "{:?} -> {:?}", l, back);
            }
            // Law of sines: l_i = 2R sin θ_i with 2R = 1.
            let two_r = l[0] / t[0].sin();
            prop_assert!(rel(back[0] * two_r, l[0]) < 1e-12);
        } else {
            for i in 0..3 {
                prop_assert!(rel(back[i], l[i]) < 1e-9, "{:?}: {:?} -> {:?}", g, l, back);
            }
        }
    }

    #[test]
    fn angles_lengths_angles_round_trip(gi in 0usize..3, a in 0.05f64..1.0, b in 0.05f64..1.0, c in 0.05f64..1.0, f in 0.05f64..0.95) {
        let g = GEOMS[gi];
        let w = a + b + c;
        let total = match g {
            Geometry::Euclidean => PI,
            Geometry::Hyperbolic => PI * f,
            Geometry::Spherical => PI * (1.0 + f),
        };
        let t = [total * a / w, total * b / w, total * c / w];
        let r = lengths_from_angles(g, t);
        if g == Geometry::Spherical {
            // The polar triangle inequalities may fail; then the error must say so.
            let polar_ok = (0..3).all(|i| t[(i + 1) % 3] + t[(i + 2) % 3] - t[i] < PI - 1e-9);
            if !polar_ok {
                prop_assume!(false);
            }
        }
        let l = r.unwrap();
        let back = angles_from_lengths(g, l).unwrap();
        for i in 0..3 {
            prop_assert!((back[i] - t[i]).abs() < 1e-10, "{:?}: {:?} -> {:?} -> {:?}", g, t, l, back);
        }
    }

    #[test]
    fn angle_sums_and_areas(gi in 0usize..3, x in 0.05f64..1.0, y in 0.05f64..1.0, z in 0.05f64..1.0, s in 0.001f64..1.0) {
        let g = GEOMS[gi];
        let l = from_tangent(x, y, z, scale_for(g, x, y, z, s));
        let t = angles_from_lengths(g, l).unwrap();
        let sum = t[0] + t[1] + t[2];
        let area = triangle_area(g, l).unwrap();
        let want = mp_area(g, l);
        prop_assert!(rel(area, want) < 1e-12, "{:?} {:?}: area {} vs {}", g, l, area, want);
        match g {
            Geometry::Euclidean => prop_assert!((sum - PI).abs() <= 8.0 * f64::EPSILON),
            Geometry::Hyperbolic => {
                prop_assert!(sum < PI);
                prop_assert!((area - (PI - sum)).abs() < 1e-14, "{} vs {}", area, PI - sum);
            }
            Geometry::Spherical => {
                prop_assert!(sum > PI);
                prop_assert!((area - (sum - PI)).abs() < 1e-14, "{} vs {}", area, sum - PI);
            }
        }
    }

    /// Nothing returns NaN or panics on arbitrary input.
    #[test]
    fn no_nan_on_arbitrary_input(gi in 0usize..3, a in any::<f64>(), b in any::<f64>(), c in any::<f64>(), e in any::<f64>()) {
        let g = GEOMS[gi];
        let ok = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if let Ok(t) = angles_from_lengths(g, [a, b, c]) { prop_assert!(ok(&t)); }
        if let Ok(t) = lengths_from_angles(g, [a, b, c]) { prop_assert!(ok(&t)); }
        if let Ok(t) = triangle_area(g, [a, b, c]) { prop_assert!(t.is_finite()); }
        if let Ok(d) = angle_length_derivatives(g, [a, b, c]) { prop_assert!(ok(&d.concat())); }
        if let Ok(l) = edge_length(g, a, b, e) { prop_assert!(l.is_finite()); }
        if let Ok(x) = eta_from_lengths(g, a, b, c) { prop_assert!(x.is_finite()); }
        if let Ok(r) = radius_from_u(g, a) { prop_assert!(r.is_finite() && r > 0.0); }
        if let Ok(u) = u_from_radius(g, a) { prop_assert!(u.is_finite()); }
        if let Ok(p) = triangle_angles_and_jacobian(g, [a, b, c], [e, e, e]) {
            prop_assert!(ok(&p.angles) && ok(&p.lengths) && ok(&p.jacobian.concat()));
        }
        // Small positive values too (exponent-mangled), which reach the formulas.
        let m = |x: f64| if x.is_finite() { (x.abs() % 7.0).max(1e-300) } else { 1.0 };
        if let Ok(p) = triangle_angles_and_jacobian(g, [m(a), m(b), m(c)], [m(e) - 1.0; 3]) {
            prop_assert!(ok(&p.angles) && ok(&p.lengths) && ok(&p.jacobian.concat()));
        }
        if let Ok(t) = angles_from_lengths(g, [m(a), m(b), m(c)]) { prop_assert!(ok(&t)); }
    }
}

// ------------------------------------------------------------------------------------------
// derivatives

/// The fourth-order central difference (f(−2h) − 8f(−h) + 8f(h) − f(2h)) / 12h of a
/// vector function at 0. Truncation O(h⁴): the second-order quotient at h = 1e-5 missed a
/// spherical inversive-distance Jacobian entry of 46.88 by 1.4e-4 (its third derivative is
/// large near angles of 3 rad), while this one is within 1e-8 there.
fn central_difference(h: f64, f: impl Fn(f64) -> [f64; 3]) -> [f64; 3] {
    let (m2, m1, p1, p2) = (f(-2.0 * h), f(-h), f(h), f(2.0 * h));
    std::array::from_fn(|i| (m2[i] - 8.0 * m1[i] + 8.0 * p1[i] - p2[i]) / (12.0 * h))
}

proptest! {
    #![proptest_config(support_seed::proptest_cfg(128, 0xc05_0003))]

    #[test]
    fn angle_length_derivatives_match_central_differences(gi in 0usize..3, x in 0.1f64..1.0, y in 0.1f64..1.0, z in 0.1f64..1.0, s in 0.05f64..0.9) {
        let g = GEOMS[gi];
        let l = from_tangent(x, y, z, scale_for(g, x, y, z, s));
        let d = angle_length_derivatives(g, l).unwrap();
        for j in 0..3 {
            let h = 1e-5 * l[j];
            let fd = central_difference(h, |t| {
                let mut lt = l;
                lt[j] += t;
                angles_from_lengths(g, lt).unwrap()
            });
            for i in 0..3 {
                prop_assert!((fd[i] - d[i][j]).abs() <= 1e-6 * (1.0 + d[i][j].abs()), "{:?} {:?} d{}/dl{}: {} vs fd {}", g, l, i, j, d[i][j], fd[i]);
            }
        }
    }

    #[test]
    fn angle_jacobian_matches_central_differences(
        gi in 0usize..3, si in 0usize..3,
        r0 in 0.1f64..1.0, r1 in 0.1f64..1.0, r2 in 0.1f64..1.0,
        e0 in 0.0f64..1.0, e1 in 0.0f64..1.0, e2 in 0.0f64..1.0,
    ) {
        let scheme = SCHEMES[si];
        // Tangential: η = 1; Thurston: η = cos Φ ∈ [0, 1]; inversive distance: η ∈ [−0.5, 2.5].
        let eta = match scheme {
            PackingScheme::Tangential => [1.0; 3],
            PackingScheme::Thurston => [e0, e1, e2],
            PackingScheme::InversiveDistance => [3.0 * e0 - 0.5, 3.0 * e1 - 0.5, 3.0 * e2 - 0.5],
        };
        jacobian_vs_differences(GEOMS[gi], scheme, [r0, r1, r2], eta)?;
    }
}

/// The packing Jacobian ∂θ/∂u of one face against fourth-order central differences in u, its
/// symmetry, the Euclidean zero row sums, the M-matrix sign pattern and the hyperbolic
/// diagonal dominance.
fn jacobian_vs_differences(g: Geometry, scheme: PackingScheme, r: [f64; 3], eta: [f64; 3]) -> Result<(), TestCaseError> {
    let res = triangle_angles_and_jacobian(g, r, eta);
    prop_assume!(res.is_ok());
    let p = res.unwrap();
    // Skip nearly degenerate packings (their derivatives are huge and FD meaningless).
    prop_assume!(p.angles.iter().all(|&t| t > 0.05 && t < PI - 0.05));
    let u: Vec<f64> = r.iter().map(|&x| u_from_radius(g, x).unwrap()).collect();
    let h = 1e-5;
    let mut fd = [[0.0; 3]; 3];
    for j in 0..3 {
        let col = central_difference(h, |t| {
            let mut ut = [u[0], u[1], u[2]];
            ut[j] += t;
            triangle_angles_and_jacobian(g, ut.map(|v| radius_from_u(g, v).unwrap()), eta).unwrap().angles
        });
        for i in 0..3 {
            fd[i][j] = col[i];
        }
    }
    let jac = p.jacobian;
    prop_assert_eq!(jac, angle_jacobian(g, r, eta).unwrap());
    for i in 0..3 {
        for j in 0..3 {
            let tol = 1e-6 * (1.0 + jac[i][j].abs());
            prop_assert!((fd[i][j] - jac[i][j]).abs() <= tol, "{:?} {:?} r={:?} η={:?} J[{}][{}] = {} vs fd {}", g, scheme, r, eta, i, j, jac[i][j], fd[i][j]);
            // The finite-difference matrix itself is symmetric: the u-convention is right.
            prop_assert!((fd[i][j] - fd[j][i]).abs() <= tol, "{:?} fd not symmetric: {:?}", g, fd);
        }
        if g == Geometry::Euclidean {
            let row: f64 = fd[i].iter().sum();
            prop_assert!(row.abs() <= 1e-6, "E² FD row {} sums to {}", i, row);
            prop_assert!(jac[i].iter().sum::<f64>().abs() <= 1e-12 * (1.0 + jac[i][i].abs()));
        }
        // Off-diagonals are ≥ 0 for η ∈ [0, 1] in E² and H² (M-matrix Hessian).
        if g != Geometry::Spherical && scheme != PackingScheme::InversiveDistance {
            for j in 0..3 {
                if i != j {
                    prop_assert!(jac[i][j] >= -1e-12, "{:?} {:?} J[{}][{}] = {}", g, scheme, i, j, jac[i][j]);
                }
            }
        }
    }
    // Hyperbolic: rows of J sum to −∂Area/∂u_i < 0 (Σθ = π − Area, J symmetric), so the
    // face's Newton block −J is strictly diagonally dominant, i.e. positive definite.
    if g == Geometry::Hyperbolic && scheme != PackingScheme::InversiveDistance {
        for i in 0..3 {
            let row: f64 = jac[i].iter().sum();
            let fd_row: f64 = fd[i].iter().sum();
            prop_assert!(row < 0.0 && fd_row < 0.0, "H² row {} sums to {} (fd {})", i, row, fd_row);
        }
    }
    Ok(())
}

/// The case CI's unseeded proptest drew on 2026-12-24: angles near 3 rad, where the
/// second-order difference quotient was 1.4e-4 off an exact Jacobian entry of 46.88.
#[test]
fn spherical_inversive_distance_jacobian_regression() {
    let r = [0.8216195866366214, 0.8540790047151836, 0.9162412280083406];
    let eta = [1.4999686706420747, 0.4546703836817787, 2.4939221550085096];
    jacobian_vs_differences(Geometry::Spherical, PackingScheme::InversiveDistance, r, eta).unwrap();
}

// ------------------------------------------------------------------------------------------
// circle-packing metric primitives

#[test]
fn edge_length_analytic_cases() {
    for &(a, b) in &[(0.3, 0.7), (1.0, 1.0), (0.01, 1.2), (1.3, 0.2)] {
        // Tangent circles: l = r_i + r_j in every geometry.
        for g in GEOMS {
            let l = edge_length(g, a, b, 1.0).unwrap();
            assert!(rel(l, a + b) < 4e-16, "{g:?} tangent {a},{b}: {l}");
        }
        // Orthogonal circles: Pythagoras.
        assert!(rel(edge_length(Geometry::Euclidean, a, b, 0.0).unwrap(), a.hypot(b)) < 4e-16);
        let lh = edge_length(Geometry::Hyperbolic, a, b, 0.0).unwrap();
        assert!(rel(lh.cosh(), a.cosh() * b.cosh()) < 1e-15);
        let ls = edge_length(Geometry::Spherical, a, b, 0.0).unwrap();
        assert!(rel(ls.cos(), a.cos() * b.cos()) < 1e-15);
        // η = −1: concentric-touching, l = |r_i − r_j|.
        for g in GEOMS {
            let l = edge_length(g, a, b, -1.0).unwrap();
            assert!((l - (a - b).abs()).abs() < 1e-15, "{g:?} {l}");
        }
    }
    assert!(matches!(edge_length(Geometry::Euclidean, 1.0, 1.0, -1.5), Err(CirclePackingError::InvalidEta { .. })));
    assert!(matches!(edge_length(Geometry::Spherical, 1.0, 3.2, 0.5), Err(CirclePackingError::InvalidRadius { .. })));
    assert!(matches!(edge_length(Geometry::Spherical, 1.5, 1.5, 50.0), Err(CirclePackingError::NoSphericalLength { .. })));
    assert!(matches!(radius_from_u(Geometry::Hyperbolic, 0.0), Err(CirclePackingError::InvalidConformalFactor { .. })));
}

#[test]
fn conformal_factor_conventions() {
    for &r in &[1e-9, 0.01, 0.5, 1.0, 1.5, 2.0, 3.0] {
        assert!(rel(u_from_radius(Geometry::Euclidean, r).unwrap(), r.ln()) < 1e-15 || r == 1.0);
        let uh = u_from_radius(Geometry::Hyperbolic, r).unwrap();
        assert!(rel(uh, (r / 2.0).tanh().ln()) < 1e-13, "H² r={r}");
        let us = u_from_radius(Geometry::Spherical, r).unwrap();
        assert!((us - (r / 2.0).tan().ln()).abs() < 1e-13 * (1.0 + us.abs()), "S² r={r}");
        for g in GEOMS {
            let back = radius_from_u(g, u_from_radius(g, r).unwrap()).unwrap();
            assert!(rel(back, r) < 1e-14, "{g:?} r={r}: {back}");
        }
    }
    // Hyperbolic radii where tanh(r/2) rounds to 1 still round-trip.
    for &r in &[20.0, 40.0, 300.0] {
        let u = u_from_radius(Geometry::Hyperbolic, r).unwrap();
        assert!(u < 0.0);
        assert!(rel(radius_from_u(Geometry::Hyperbolic, u).unwrap(), r) < 1e-13, "r={r}");
    }
    // Spherical radii near π.
    let r = PI - 1e-9;
    let u = u_from_radius(Geometry::Spherical, r).unwrap();
    assert!(rel(radius_from_u(Geometry::Spherical, u).unwrap(), r) < 1e-15);
}

fn qc_eta_round_trip(gi: u8, a: f64, b: f64, e: f64) -> bool {
    let g = GEOMS[(gi % 3) as usize];
    let fr = |x: f64| if x.is_finite() { 0.1 + (x.abs() % 0.9) } else { 0.5 };
    let (ri, rj) = (fr(a), fr(b));
    let eta = if e.is_finite() { -0.5 + (e.abs() % 3.0) } else { 0.3 };
    let l = match edge_length(g, ri, rj, eta) {
        Ok(l) => l,
        Err(CirclePackingError::NoSphericalLength { .. }) => return true,
        Err(_) => return false,
    };
    let eta2 = match eta_from_lengths(g, l, ri, rj) {
        Ok(x) => x,
        Err(_) => return false,
    };
    let l2 = edge_length(g, ri, rj, eta2).unwrap_or(f64::NAN);
    (eta2 - eta).abs() <= 1e-12 * (1.0 + eta.abs()) && rel(l2, l) <= 1e-13
}

#[test]
fn quickcheck_edge_length_eta_round_trip() {
    support_seed::quickcheck(500, 10_000, 0xc05_0005).quickcheck(qc_eta_round_trip as fn(u8, f64, f64, f64) -> bool);
}

proptest! {
    #[test]
    fn eta_from_lengths_reproduces_lengths(gi in 0usize..3, x in 0.2f64..1.0, y in 0.2f64..1.0, z in 0.2f64..1.0, s in 0.05f64..1.0, w in 0.2f64..1.5) {
        let g = GEOMS[gi];
        let l = from_tangent(x, y, z, scale_for(g, x, y, z, s));
        // Any radii below the tangent radii: η ≥ 1 (disjoint circles) reproduces l exactly.
        let t = tangent_radii(g, l).unwrap();
        for i in 0..3 {
            prop_assert!(rel(t[(i + 1) % 3] + t[(i + 2) % 3], l[i]) < 1e-15);
        }
        let r = t.map(|v| v * w);
        let mut eta = [0.0; 3];
        for k in 0..3 {
            let (a, b) = (r[(k + 1) % 3], r[(k + 2) % 3]);
            match eta_from_lengths(g, l[k], a, b) {
                Ok(e) => eta[k] = e,
                Err(CirclePackingError::InvalidEta { .. }) => { prop_assume!(false); }
                Err(e) => { prop_assert!(false, "{:?}", e); }
            }
            if w <= 1.0 { prop_assert!(eta[k] >= 1.0 - 1e-12); }
            let th = scheme_eta(g, PackingScheme::Thurston, l[k], a, b).unwrap();
            prop_assert!((0.0..=1.0).contains(&th));
        }
        let p = triangle_angles_and_jacobian(g, r, eta).unwrap();
        for k in 0..3 {
            prop_assert!(rel(p.lengths[k], l[k]) < 1e-13, "{:?}: {:?} vs {:?}", g, p.lengths, l);
        }
        let direct = angles_from_lengths(g, l).unwrap();
        for i in 0..3 {
            prop_assert!((p.angles[i] - direct[i]).abs() < 1e-12);
        }
    }
}

// ------------------------------------------------------------------------------------------
// mesh-level initialization on a real mesh

/// `../shared/meshes/NAME` beside the repository (CI, `/work/main`), or beside its parent
/// folder (a worktree one level deeper).
fn mesh_path(name: &str) -> String {
    let root = env!("CARGO_MANIFEST_DIR");
    let near = format!("{root}/../shared/meshes/{name}");
    if std::path::Path::new(&near).exists() {
        near
    } else {
        format!("{root}/../../shared/meshes/{name}")
    }
}

fn read_off(path: &str) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut toks = text.lines().filter(|l| !l.trim_start().starts_with('#')).flat_map(|l| l.split_whitespace());
    assert_eq!(toks.next(), Some("OFF"));
    let nv: usize = toks.next().unwrap().parse().unwrap();
    let nf: usize = toks.next().unwrap().parse().unwrap();
    let _ne = toks.next();
    let mut pos = Vec::new();
    for _ in 0..nv {
        let mut p = [0.0; 3];
        for c in &mut p {
            *c = toks.next().unwrap().parse().unwrap();
        }
        pos.push(p);
    }
    let mut tris = Vec::new();
    for _ in 0..nf {
        assert_eq!(toks.next(), Some("3"));
        let mut t = [0u32; 3];
        for c in &mut t {
            *c = toks.next().unwrap().parse().unwrap();
        }
        tris.push(t);
    }
    (pos, tris)
}

#[test]
fn initial_packing_on_real_meshes() {
    for (name, g, scale) in [("sphere.off", Geometry::Euclidean, 1.0), ("eight.off", Geometry::Hyperbolic, 1.0), ("sphere.off", Geometry::Spherical, 1.0)] {
        let path = mesh_path(name);
        let (pos, tris) = read_off(&path);
        let mesh = HalfEdgeMesh::from_triangles(pos.len(), &tris).unwrap();
        let lengths: Vec<f64> = (0..mesh.n_edges())
            .map(|e| {
                let [a, b] = mesh.edge_vertices(conformal::EdgeId::from_idx(e));
                let (p, q) = (pos[a.idx()], pos[b.idx()]);
                scale * ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
            })
            .collect();
        for scheme in SCHEMES {
            let pk = initial_packing(g, scheme, &mesh, &lengths).unwrap();
            assert_eq!(pk.radii.len(), mesh.n_vertices());
            assert_eq!(pk.eta.len(), mesh.n_edges());
            for (v, (&r, &u)) in pk.radii.iter().zip(&pk.u).enumerate() {
                assert!(rel(radius_from_u(g, u).unwrap(), r) < 1e-13, "vertex {v}");
            }
            match scheme {
                PackingScheme::Tangential => assert!(pk.eta.iter().all(|&e| e == 1.0)),
                PackingScheme::Thurston => assert!(pk.eta.iter().all(|&e| (0.0..=1.0).contains(&e))),
                PackingScheme::InversiveDistance => {
                    assert!(pk.eta.iter().all(|&e| e >= 1.0 - 1e-12), "inversive distances ≥ 1");
                    assert!(pk.max_relative_length_error < 1e-13, "{name} {g:?}: {}", pk.max_relative_length_error);
                }
            }
            // Every face of the initial packing is a valid triangle with finite Jacobian.
            for f in 0..mesh.n_faces() {
                let fid = conformal::FaceId::from_idx(f);
                let vs = mesh.face_vertices(fid);
                let es = mesh.face_edges(fid);
                let r = [pk.radii[vs[0].idx()], pk.radii[vs[1].idx()], pk.radii[vs[2].idx()]];
                let eta = [pk.eta[es[1].idx()], pk.eta[es[2].idx()], pk.eta[es[0].idx()]];
                let p = triangle_angles_and_jacobian(g, r, eta);
                if scheme == PackingScheme::InversiveDistance {
                    let p = p.unwrap();
                    let want = [lengths[es[1].idx()], lengths[es[2].idx()], lengths[es[0].idx()]];
                    for k in 0..3 {
                        assert!(rel(p.lengths[k], want[k]) < 1e-13);
                    }
                } else if let Ok(p) = p {
                    assert!(p.jacobian.concat().iter().all(|x| x.is_finite()));
                }
            }
        }
    }
    // Wrong number of lengths, bad face.
    let mesh = HalfEdgeMesh::from_triangles(3, &[[0, 1, 2]]).unwrap();
    assert!(matches!(
        initial_packing(Geometry::Euclidean, PackingScheme::Tangential, &mesh, &[1.0, 1.0]),
        Err(CirclePackingError::LengthCount { expected: 3, got: 2 })
    ));
    assert!(matches!(
        initial_packing(Geometry::Euclidean, PackingScheme::Tangential, &mesh, &[1.0, 1.0, 3.0]),
        Err(CirclePackingError::Face { face: 0, .. })
    ));
}
