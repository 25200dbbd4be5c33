//! Property tests of the adaptive predicates in `conformal::exact` against two independent
//! exact oracles: `num-rational` `BigRational` (proptest properties) and GMP `rug::Rational`
//! (quickcheck properties), both built from the exact f64 input values and evaluating the
//! textbook determinant. Inputs: random at many scales, and adversarial near-degenerate
//! configurations (collinear / coplanar / cocircular points rounded to f64 and then moved by a
//! few ulps, points on lines with huge or tiny coordinates, mixed magnitudes). Every property
//! asserts zero wrong signs.
mod support_seed;
use conformal::exact::{
    self, det2_sign, incircle, incircle_checked, incircle_staged, orient2d, orient2d_checked,
    orient2d_staged, orient3d, orient3d_checked, orient3d_staged, sign_norm2_minus_one,
    sum_of_products_sign, sum_sign, triangle3d_is_degenerate, triangle3d_is_degenerate_checked,
    Sign, Stage,
};
use num_rational::BigRational;
use num_traits::{Signed, Zero};
use proptest::prelude::*;
use quickcheck::{Arbitrary, Gen};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

type P2 = [f64; 2];
type P3 = [f64; 3];

const CASES: u32 = 3000;

// ---------------------------------------------------------------------------------------
// Oracle 1: BigRational.
// ---------------------------------------------------------------------------------------

fn q(x: f64) -> BigRational {
    BigRational::from_float(x).expect("finite")
}

fn qsign(v: &BigRational) -> Sign {
    if v.is_zero() {
        Sign::Zero
    } else if v.is_positive() {
        Sign::Positive
    } else {
        Sign::Negative
    }
}

fn orient2d_q(a: P2, b: P2, c: P2) -> Sign {
    let (ax, ay, bx, by, cx, cy) = (q(a[0]), q(a[1]), q(b[0]), q(b[1]), q(c[0]), q(c[1]));
    qsign(&((&ax - &cx) * (&by - &cy) - (&ay - &cy) * (&bx - &cx)))
}

fn det3_q(m: [[BigRational; 3]; 3]) -> BigRational {
    &m[0][0] * (&m[1][1] * &m[2][2] - &m[1][2] * &m[2][1])
        - &m[0][1] * (&m[1][0] * &m[2][2] - &m[1][2] * &m[2][0])
        + &m[0][2] * (&m[1][0] * &m[2][1] - &m[1][1] * &m[2][0])
}

fn orient3d_q(a: P3, b: P3, c: P3, d: P3) -> Sign {
    let row = |p: P3| [q(p[0]) - q(d[0]), q(p[1]) - q(d[1]), q(p[2]) - q(d[2])];
    qsign(&det3_q([row(a), row(b), row(c)]))
}

fn incircle_q(a: P2, b: P2, c: P2, d: P2) -> Sign {
    let row = |p: P2| {
        let x = q(p[0]) - q(d[0]);
        let y = q(p[1]) - q(d[1]);
        let l = &x * &x + &y * &y;
        [x, y, l]
    };
    qsign(&det3_q([row(a), row(b), row(c)]))
}

fn degenerate_q(a: P3, b: P3, c: P3) -> bool {
    let u: Vec<BigRational> = (0..3).map(|k| q(b[k]) - q(a[k])).collect();
    let v: Vec<BigRational> = (0..3).map(|k| q(c[k]) - q(a[k])).collect();
    (0..3).all(|k| {
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        (&u[i] * &v[j] - &u[j] * &v[i]).is_zero()
    })
}

// ---------------------------------------------------------------------------------------
// Oracle 2: rug (GMP) rationals.
// ---------------------------------------------------------------------------------------

mod gmp {
    use super::{P2, P3};
    use conformal::exact::Sign;
    use rug::Rational;

    fn r(x: f64) -> Rational {
        Rational::from_f64(x).expect("finite")
    }
    fn sign(v: &Rational) -> Sign {
        match v.cmp0() {
            std::cmp::Ordering::Less => Sign::Negative,
            std::cmp::Ordering::Equal => Sign::Zero,
            std::cmp::Ordering::Greater => Sign::Positive,
        }
    }
    fn det3(m: &[[Rational; 3]; 3]) -> Rational {
        let minor = |i: usize, j: usize, k: usize, l: usize| {
            Rational::from(&m[1][i] * &m[2][j]) - Rational::from(&m[1][k] * &m[2][l])
        };
        Rational::from(&m[0][0] * &minor(1, 2, 2, 1)) - Rational::from(&m[0][1] * &minor(0, 2, 2, 0))
            + Rational::from(&m[0][2] * &minor(0, 1, 1, 0))
    }
    pub fn orient2d(a: P2, b: P2, c: P2) -> Sign {
        let acx = r(a[0]) - r(c[0]);
        let acy = r(a[1]) - r(c[1]);
        let bcx = r(b[0]) - r(c[0]);
        let bcy = r(b[1]) - r(c[1]);
        sign(&(Rational::from(&acx * &bcy) - Rational::from(&acy * &bcx)))
    }
    pub fn orient3d(a: P3, b: P3, c: P3, d: P3) -> Sign {
        let row = |p: P3| [r(p[0]) - r(d[0]), r(p[1]) - r(d[1]), r(p[2]) - r(d[2])];
        sign(&det3(&[row(a), row(b), row(c)]))
    }
    pub fn incircle(a: P2, b: P2, c: P2, d: P2) -> Sign {
        let row = |p: P2| {
            let x = r(p[0]) - r(d[0]);
            let y = r(p[1]) - r(d[1]);
            let l = Rational::from(&x * &x) + Rational::from(&y * &y);
            [x, y, l]
        };
        sign(&det3(&[row(a), row(b), row(c)]))
    }
    pub fn sum_of_products(pairs: &[(f64, f64)]) -> Sign {
        let mut acc = Rational::new();
        for &(a, b) in pairs {
            acc += r(a) * r(b);
        }
        sign(&acc)
    }
}

// ---------------------------------------------------------------------------------------
// Adversarial input builders (shared by proptest and quickcheck).
// ---------------------------------------------------------------------------------------

/// `x` moved by `k` ulps (bit manipulation; `next_up`/`next_down` repeated).
fn ulps(x: f64, k: i32) -> f64 {
    let mut y = x;
    for _ in 0..k.unsigned_abs() {
        y = if k > 0 { next_up(y) } else { next_down(y) };
    }
    y
}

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

/// A power of ten scale from a small index: covers tiny, unit, huge.
const SCALES: [f64; 9] = [1e-300, 1e-150, 1e-40, 1e-8, 1.0, 1e8, 1e40, 1e150, 1e300];

fn uni(rng: &mut ChaCha8Rng, r: f64) -> f64 {
    (rng.random::<f64>() * 2.0 - 1.0) * r
}

fn pt2(rng: &mut ChaCha8Rng, r: f64) -> P2 {
    [uni(rng, r), uni(rng, r)]
}

fn pt3(rng: &mut ChaCha8Rng, r: f64) -> P3 {
    [uni(rng, r), uni(rng, r), uni(rng, r)]
}

fn jitter(rng: &mut ChaCha8Rng, x: f64) -> f64 {
    ulps(x, rng.random_range(-3..=3))
}

/// A tiny offset `±m·2^-e` (odd `m`, `e` in 40..70) that rounding partly absorbs when added to
/// integers of moderate size.
fn tiny_offset(rng: &mut ChaCha8Rng) -> f64 {
    let m = (rng.random_range(0i64..1000) * 2 + 1) as f64;
    let sgn = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    sgn * m * 2f64.powi(-rng.random_range(40..70))
}

/// orient2d inputs of family `kind`.
fn case2(kind: u8, rng: &mut ChaCha8Rng) -> (P2, P2, P2) {
    let s = SCALES[rng.random_range(0..SCALES.len())];
    match kind % 8 {
        0 => (pt2(rng, s), pt2(rng, s), pt2(rng, s)),
        7 => {
            // Exactly collinear on y = x with coordinates of mixed size: inexact differences.
            let mut x = || rng.random_range(-100i64..100) as f64 + tiny_offset(rng);
            let (a, b) = ([x(), 0.0], [x(), 0.0]);
            let t = tiny_offset(rng);
            let (a, b, mut c) = ([a[0], a[0]], [b[0], b[0]], [t, t]);
            if rng.random_bool(0.5) {
                c[0] = jitter(rng, c[0]);
            }
            (a, b, c)
        }
        6 => {
            // Exactly collinear integer points translated by a tiny offset that rounding
            // partly absorbs: differences become inexact (nonzero tails), the configuration
            // stays collinear to second order; then maybe one ulp off.
            let v = [rng.random_range(-9i64..9) as f64, rng.random_range(-9i64..9) as f64];
            let base = [rng.random_range(-100i64..100) as f64, rng.random_range(-100i64..100) as f64];
            let off = [tiny_offset(rng), tiny_offset(rng)];
            let p = |t: f64| [base[0] + t * v[0] + off[0], base[1] + t * v[1] + off[1]];
            let (a, b, mut c) = (p(rng.random_range(-5i64..5) as f64), p(rng.random_range(-5i64..5) as f64), [off[0] * 0.5, off[1] * 0.25]);
            if rng.random_bool(0.5) {
                c = p(rng.random_range(-5i64..5) as f64);
            }
            c[1] = jitter(rng, c[1]);
            (a, b, c)
        }
        1 | 2 => {
            // Near-collinear: c = a + t(b − a) rounded, then a few ulps off.
            let (a, b) = (pt2(rng, s), pt2(rng, s));
            let t = rng.random_range(-2.0..3.0);
            let c = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            (a, b, [jitter(rng, c[0]), jitter(rng, c[1])])
        }
        3 => {
            // Points on y = m x + k with huge offset (large coordinates), one ulp moves.
            let big = 1e15 * s.max(1.0).min(1e280);
            let m = rng.random_range(-3.0..3.0);
            let xs = [big + uni(rng, big * 1e-3), big + uni(rng, big * 1e-3), big + uni(rng, big * 1e-3)];
            let p = |x: f64| [x, m * x + big];
            let (a, b, mut c) = (p(xs[0]), p(xs[1]), p(xs[2]));
            c[1] = jitter(rng, c[1]);
            (a, b, c)
        }
        4 => {
            // Mixed magnitudes: one tiny point, one huge, third on their line.
            let a = pt2(rng, 1e-200);
            let b = pt2(rng, 1e200);
            let t = rng.random_range(-1.0..1.0);
            let c = [jitter(rng, a[0] + t * b[0]), jitter(rng, a[1] + t * b[1])];
            (a, b, c)
        }
        _ => {
            // Exactly collinear integer grid points, scaled by a power of two, maybe jittered.
            let base = [rng.random_range(-1000i64..1000) as f64, rng.random_range(-1000i64..1000) as f64];
            let v = [rng.random_range(-50i64..50) as f64, rng.random_range(-50i64..50) as f64];
            let (i, j) = (rng.random_range(-20i64..20) as f64, rng.random_range(-20i64..20) as f64);
            let sc = 2f64.powi(rng.random_range(-600..600));
            let p = |t: f64| [(base[0] + t * v[0]) * sc, (base[1] + t * v[1]) * sc];
            let mut c = p(j);
            if rng.random_bool(0.5) {
                c[0] = jitter(rng, c[0]);
            }
            (p(0.0), p(i), c)
        }
    }
}

/// orient3d inputs of family `kind`.
fn case3(kind: u8, rng: &mut ChaCha8Rng) -> (P3, P3, P3, P3) {
    let s = SCALES[rng.random_range(0..SCALES.len())];
    match kind % 7 {
        0 => (pt3(rng, s), pt3(rng, s), pt3(rng, s), pt3(rng, s)),
        6 => {
            // Exactly coplanar on z = x with coordinates of mixed size: inexact differences.
            let mut p = |big: bool| {
                let x = if big { rng.random_range(-100i64..100) as f64 } else { 0.0 } + tiny_offset(rng);
                let y = if big { rng.random_range(-100i64..100) as f64 } else { 0.0 } + tiny_offset(rng);
                [x, y, x]
            };
            let (a, b, c, mut d) = (p(true), p(true), p(true), p(false));
            if rng.random_bool(0.5) {
                d[2] = jitter(rng, d[2]);
            }
            (a, b, c, d)
        }
        5 => {
            // Integer points on the plane z = x + y, translated by tiny offsets (inexact
            // differences), the last maybe one ulp off.
            let off = [tiny_offset(rng), tiny_offset(rng), tiny_offset(rng)];
            let mut p = || {
                let (x, y) = (rng.random_range(-50i64..50) as f64, rng.random_range(-50i64..50) as f64);
                [x + off[0], y + off[1], x + y + off[2]]
            };
            let (a, b, c, mut d) = (p(), p(), p(), p());
            if rng.random_bool(0.3) {
                d = off;
            }
            d[2] = jitter(rng, d[2]);
            (a, b, c, d)
        }
        1 | 2 => {
            // Near-coplanar: d = a + u(b − a) + v(c − a) rounded, then a few ulps off.
            let (a, b, c) = (pt3(rng, s), pt3(rng, s), pt3(rng, s));
            let (u, v) = (rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0));
            let mut d = [0.0; 3];
            for k in 0..3 {
                d[k] = jitter(rng, a[k] + u * (b[k] - a[k]) + v * (c[k] - a[k]));
            }
            (a, b, c, d)
        }
        3 => {
            // Mixed magnitudes around a plane through the origin.
            let a = pt3(rng, 1e-150);
            let b = pt3(rng, 1e150);
            let c = pt3(rng, 1.0);
            let (u, v) = (rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            let mut d = [0.0; 3];
            for k in 0..3 {
                d[k] = jitter(rng, a[k] + u * b[k] + v * c[k]);
            }
            (a, b, c, d)
        }
        _ => {
            // Integer points on the plane x + 2y − 3z = k, scaled by a power of two.
            let sc = 2f64.powi(rng.random_range(-400..400));
            let k = rng.random_range(-100i64..100) as f64;
            let mut p = || {
                let x = rng.random_range(-1000i64..1000) as f64;
                let z = rng.random_range(-1000i64..1000) as f64;
                // y = (k − x + 3z)/2 must be an integer: adjust x parity.
                let x = if (k - x + 3.0 * z).rem_euclid(2.0) != 0.0 { x + 1.0 } else { x };
                [x * sc, (k - x + 3.0 * z) / 2.0 * sc, z * sc]
            };
            let (a, b, c, mut d) = (p(), p(), p(), p());
            if rng.random_bool(0.5) {
                d[2] = jitter(rng, d[2]);
            }
            (a, b, c, d)
        }
    }
}

/// incircle inputs of family `kind`.
fn case_ic(kind: u8, rng: &mut ChaCha8Rng) -> (P2, P2, P2, P2) {
    let s = SCALES[rng.random_range(1..SCALES.len() - 1)];
    match kind % 7 {
        0 => (pt2(rng, s), pt2(rng, s), pt2(rng, s), pt2(rng, s)),
        6 => {
            // Corners of an axis-parallel rectangle are exactly cocircular for any f64
            // coordinates; mixed sizes make the differences inexact. Maybe one ulp off.
            let mut x = |big: bool| if big { rng.random_range(-100i64..100) as f64 } else { 0.0 } + tiny_offset(rng);
            let (x1, x2, y1, y2) = (x(true), x(false), x(false), x(true));
            let mut d = [x2, y2];
            if rng.random_bool(0.5) {
                d[1] = jitter(rng, d[1]);
            }
            ([x1, y1], [x2, y1], [x1, y2], d)
        }
        5 => {
            // Pythagorean (cocircular) integer points translated by a tiny offset: inexact
            // differences, cocircular to second order; the last maybe one ulp off.
            let pts: [[f64; 2]; 8] =
                [[5.0, 0.0], [3.0, 4.0], [0.0, 5.0], [-4.0, 3.0], [-5.0, 0.0], [-3.0, -4.0], [4.0, -3.0], [0.0, -5.0]];
            let off = [tiny_offset(rng), tiny_offset(rng)];
            let mut p = || {
                let q = pts[rng.random_range(0..8)];
                [q[0] + off[0], q[1] + off[1]]
            };
            let (a, b, c, mut d) = (p(), p(), p(), p());
            d[0] = jitter(rng, d[0]);
            (a, b, c, d)
        }
        1 | 2 => {
            // Near-cocircular: four rounded points on a circle, the last a few ulps off.
            let o = pt2(rng, s);
            let r = s * rng.random_range(0.01..1.0);
            let mut p = |jit: bool| {
                let th: f64 = rng.random_range(0.0..std::f64::consts::TAU);
                let mut x = [o[0] + r * th.cos(), o[1] + r * th.sin()];
                if jit {
                    x = [jitter(rng, x[0]), jitter(rng, x[1])];
                }
                x
            };
            (p(false), p(false), p(false), p(true))
        }
        3 => {
            // Mixed magnitudes: a tiny triangle near the origin and a far point, and vice versa.
            let a = pt2(rng, 1e-100);
            let b = pt2(rng, 1e-100);
            let c = pt2(rng, 1e-100);
            let d = pt2(rng, 1e100);
            if rng.random_bool(0.5) {
                (a, b, c, d)
            } else {
                (d, a, b, c)
            }
        }
        _ => {
            // Exactly cocircular integer points (radius 5 and 25 Pythagorean points),
            // translated by integers and scaled by a power of two; sometimes one ulp off.
            let pts: [[f64; 2]; 12] = [
                [5.0, 0.0], [3.0, 4.0], [0.0, 5.0], [-4.0, 3.0], [-5.0, 0.0], [-3.0, -4.0],
                [4.0, -3.0], [0.0, -5.0], [25.0, 0.0], [7.0, 24.0], [-24.0, 7.0], [15.0, -20.0],
            ];
            let big = rng.random_bool(0.5);
            let pick = |i: usize| if big { pts[8 + i % 4] } else { pts[i % 8] };
            let t = [rng.random_range(-1000i64..1000) as f64, rng.random_range(-1000i64..1000) as f64];
            let sc = 2f64.powi(rng.random_range(-200..200));
            let mut idx = [0usize; 4];
            for v in idx.iter_mut() {
                *v = rng.random_range(0..8);
            }
            let mut p = idx.map(|i| {
                let u = pick(i);
                [(u[0] + t[0]) * sc, (u[1] + t[1]) * sc]
            });
            if rng.random_bool(0.5) {
                p[3][1] = jitter(rng, p[3][1]);
            }
            (p[0], p[1], p[2], p[3])
        }
    }
}

/// Triangles in space: exactly collinear grid points, `(0.1,0.2,0.3)·t`-style rounded
/// collinear points (not exactly collinear in binary), near-collinear, random.
fn case_tri(kind: u8, rng: &mut ChaCha8Rng) -> (P3, P3, P3) {
    match kind % 4 {
        0 => {
            let sc = 2f64.powi(rng.random_range(-300..300));
            let b = [0, 1, 2].map(|_| rng.random_range(-1000i64..1000) as f64);
            let v = [0, 1, 2].map(|_| rng.random_range(-100i64..100) as f64);
            let (i, j) = (rng.random_range(-30i64..30) as f64, rng.random_range(-30i64..30) as f64);
            let p = |t: f64| [0, 1, 2].map(|k| (b[k] + t * v[k]) * sc);
            (p(0.0), p(i), p(j))
        }
        1 => {
            let dir = [0.1, 0.2, 0.3];
            let (t1, t2, t3) = (
                rng.random_range(-20i64..20) as f64 * 0.1,
                rng.random_range(-20i64..20) as f64,
                rng.random_range(0.0..7.0),
            );
            let p = |t: f64| dir.map(|x| x * t);
            (p(t1), p(t2), p(t3))
        }
        2 => {
            let a = pt3(rng, 1.0);
            let b = pt3(rng, 1.0);
            let t = rng.random_range(-2.0..2.0);
            let c = [0, 1, 2].map(|k| jitter(rng, a[k] + t * (b[k] - a[k])));
            (a, b, c)
        }
        _ => (pt3(rng, 1e3), pt3(rng, 1e3), pt3(rng, 1e3)),
    }
}

// ---------------------------------------------------------------------------------------
// proptest properties (BigRational oracle).
// ---------------------------------------------------------------------------------------

fn cfg() -> ProptestConfig {
    support_seed::proptest_cfg(CASES, 0x9ed_0001)
}

proptest! {
    #![proptest_config(cfg())]

    #[test]
    fn pt_orient2d_random(a in prop::array::uniform2(-1e6f64..1e6), b in prop::array::uniform2(-1e6f64..1e6),
                          c in prop::array::uniform2(-1e6f64..1e6)) {
        prop_assert_eq!(orient2d(a, b, c), orient2d_q(a, b, c));
    }

    #[test]
    fn pt_orient2d_near_collinear(a in prop::array::uniform2(-1e3f64..1e3), b in prop::array::uniform2(-1e3f64..1e3),
                                  t in -3.0f64..4.0, kx in -2i32..=2, ky in -2i32..=2, e in -250i32..250) {
        let sc = 2f64.powi(e);
        let (a, b) = ([a[0] * sc, a[1] * sc], [b[0] * sc, b[1] * sc]);
        let c = [ulps(a[0] + t * (b[0] - a[0]), kx), ulps(a[1] + t * (b[1] - a[1]), ky)];
        let want = orient2d_q(a, b, c);
        prop_assert_eq!(orient2d(a, b, c), want);
        prop_assert_eq!(orient2d(b, c, a), want);
        prop_assert_eq!(orient2d(b, a, c), want.neg());
    }

    #[test]
    fn pt_orient2d_families(kind in 0u8..8, seed in any::<u64>()) {
        let (a, b, c) = case2(kind, &mut ChaCha8Rng::seed_from_u64(seed));
        prop_assert_eq!(orient2d(a, b, c), orient2d_q(a, b, c), "kind {} {:?}", kind, (a, b, c));
    }

    #[test]
    fn pt_orient3d_near_coplanar(a in prop::array::uniform3(-1e3f64..1e3), b in prop::array::uniform3(-1e3f64..1e3),
                                 c in prop::array::uniform3(-1e3f64..1e3), u in -2.0f64..2.0, v in -2.0f64..2.0,
                                 k in prop::array::uniform3(-2i32..=2)) {
        let mut d = [0.0; 3];
        for i in 0..3 {
            d[i] = ulps(a[i] + u * (b[i] - a[i]) + v * (c[i] - a[i]), k[i]);
        }
        let want = orient3d_q(a, b, c, d);
        prop_assert_eq!(orient3d(a, b, c, d), want);
        prop_assert_eq!(orient3d(b, a, c, d), want.neg());
    }

    #[test]
    fn pt_orient3d_families(kind in 0u8..7, seed in any::<u64>()) {
        let (a, b, c, d) = case3(kind, &mut ChaCha8Rng::seed_from_u64(seed));
        prop_assert_eq!(orient3d(a, b, c, d), orient3d_q(a, b, c, d), "kind {} {:?}", kind, (a, b, c, d));
    }

    #[test]
    fn pt_incircle_near_cocircular(o in prop::array::uniform2(-1e3f64..1e3), r in 1e-3f64..1e3,
                                   th in prop::array::uniform4(0.0f64..6.3), kx in -2i32..=2, ky in -2i32..=2) {
        let p = |t: f64| [o[0] + r * t.cos(), o[1] + r * t.sin()];
        let (a, b, c) = (p(th[0]), p(th[1]), p(th[2]));
        let d0 = p(th[3]);
        let d = [ulps(d0[0], kx), ulps(d0[1], ky)];
        let want = incircle_q(a, b, c, d);
        prop_assert_eq!(incircle(a, b, c, d), want);
        prop_assert_eq!(incircle(b, c, a, d), want);
        prop_assert_eq!(incircle(b, a, c, d), want.neg());
    }

    #[test]
    fn pt_incircle_families(kind in 0u8..7, seed in any::<u64>()) {
        let (a, b, c, d) = case_ic(kind, &mut ChaCha8Rng::seed_from_u64(seed));
        prop_assert_eq!(incircle(a, b, c, d), incircle_q(a, b, c, d), "kind {} {:?}", kind, (a, b, c, d));
    }

    #[test]
    fn pt_triangle_degenerate(kind in 0u8..4, seed in any::<u64>()) {
        let (a, b, c) = case_tri(kind, &mut ChaCha8Rng::seed_from_u64(seed));
        prop_assert_eq!(triangle3d_is_degenerate(a, b, c), degenerate_q(a, b, c), "kind {} {:?}", kind, (a, b, c));
    }

    #[test]
    fn pt_det2_and_norm(x in -2.0f64..2.0, y in -2.0f64..2.0, k in -3i32..=3, th in 0.0f64..6.3) {
        // x·y vs (x·y rounded)·1 differs exactly by the rounding error of the product.
        let p = x * y;
        let want = qsign(&(q(x) * q(y) - q(ulps(p, k))));
        prop_assert_eq!(det2_sign(x, y, ulps(p, k), 1.0), want);
        // Points rounded onto the unit circle, then a few ulps off.
        let (cx, cy) = (ulps(th.cos(), k), th.sin());
        let want = qsign(&(q(cx) * q(cx) + q(cy) * q(cy) - q(1.0)));
        prop_assert_eq!(sign_norm2_minus_one(cx, cy), want);
        let s = [x, y, -(x + y), ulps(x + y, k) - x];
        let want = qsign(&s.iter().map(|&t| q(t)).fold(BigRational::zero(), |a, b| a + b));
        prop_assert_eq!(sum_sign(&s), want);
    }
}

// ---------------------------------------------------------------------------------------
// quickcheck properties (rug / GMP oracle).
// ---------------------------------------------------------------------------------------

#[derive(Clone, Debug)]
struct Seeded {
    kind: u8,
    seed: u64,
}

impl Arbitrary for Seeded {
    fn arbitrary(g: &mut Gen) -> Self {
        Seeded { kind: u8::arbitrary(g), seed: u64::arbitrary(g) }
    }
}

fn qc(f: fn(Seeded) -> bool) {
    support_seed::quickcheck(CASES as u64, CASES as u64 * 2, 0x9ed_0002).quickcheck(f);
}

#[test]
fn qc_orient2d() {
    fn prop(s: Seeded) -> bool {
        let (a, b, c) = case2(s.kind, &mut ChaCha8Rng::seed_from_u64(s.seed));
        orient2d(a, b, c) == gmp::orient2d(a, b, c)
    }
    qc(prop);
}

#[test]
fn qc_orient3d() {
    fn prop(s: Seeded) -> bool {
        let (a, b, c, d) = case3(s.kind, &mut ChaCha8Rng::seed_from_u64(s.seed));
        orient3d(a, b, c, d) == gmp::orient3d(a, b, c, d)
    }
    qc(prop);
}

#[test]
fn qc_incircle() {
    fn prop(s: Seeded) -> bool {
        let (a, b, c, d) = case_ic(s.kind, &mut ChaCha8Rng::seed_from_u64(s.seed));
        incircle(a, b, c, d) == gmp::incircle(a, b, c, d)
    }
    qc(prop);
}

#[test]
fn qc_sum_of_products() {
    fn prop(s: Seeded) -> bool {
        let rng = &mut ChaCha8Rng::seed_from_u64(s.seed);
        let n = 1 + (s.kind % 6) as usize;
        let sc = SCALES[rng.random_range(0..SCALES.len())];
        let mut pairs: Vec<(f64, f64)> = (0..n).map(|_| (uni(rng, sc), uni(rng, 1.0))).collect();
        // Make the sum nearly cancel: last pair = −(rounded sum of the others), jittered.
        let s0: f64 = pairs.iter().map(|p| p.0 * p.1).sum();
        pairs.push((jitter(rng, -s0), 1.0));
        sum_of_products_sign(&pairs) == gmp::sum_of_products(&pairs)
    }
    qc(prop);
}

// ---------------------------------------------------------------------------------------
// Deterministic cases.
// ---------------------------------------------------------------------------------------

#[test]
fn conventions() {
    // orient2d: counter-clockwise is positive.
    assert_eq!(orient2d([0.0, 0.0], [1.0, 0.0], [0.0, 1.0]), Sign::Positive);
    // orient3d (Shewchuk): positive when d is below the plane of a, b, c, which are
    // counter-clockwise seen from above.
    let (o, x, y) = ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
    assert_eq!(orient3d(o, x, y, [0.3, 0.3, -1e-300]), Sign::Positive);
    assert_eq!(orient3d(o, x, y, [0.3, 0.3, 1e-300]), Sign::Negative);
    // incircle: positive inside the circle through counter-clockwise a, b, c.
    let (a, b, c) = ([1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]);
    assert_eq!(incircle(a, b, c, [0.0, 0.0]), Sign::Positive);
    assert_eq!(incircle(a, b, c, [0.0, -1.0]), Sign::Zero);
    assert_eq!(incircle(a, b, c, [0.0, -1.0 - f64::EPSILON]), Sign::Negative);
    assert_eq!(incircle(a, b, c, [0.0, next_up(-1.0)]), Sign::Positive);
}

#[test]
fn one_ulp_off_a_line_is_seen() {
    // Points on y = x exactly, then the last moved by one ulp either way.
    for &s in &[1e-300, 1e-20, 1.0, 3.0, 1e20, 1e300] {
        let (a, b, c) = ([s, s], [2.0 * s, 2.0 * s], [3.0 * s, 3.0 * s]);
        assert_eq!(orient2d(a, b, c), Sign::Zero, "s = {s}");
        assert_eq!(orient2d(a, b, [c[0], next_up(c[1])]), Sign::Positive, "s = {s}");
        assert_eq!(orient2d(a, b, [c[0], next_down(c[1])]), Sign::Negative, "s = {s}");
    }
    // Naive f64 gets this classical one wrong; we must agree with the oracle.
    let (a, b, c) = ([0.5, 0.5], [12.0, 12.0], [24.0, 24.0]);
    for i in 0..64 {
        let p = [ulps(0.5, i % 8), ulps(0.5, i / 8)];
        assert_eq!(orient2d(p, b, c), orient2d_q(p, b, c));
        assert_eq!(orient2d(a, p, c), orient2d_q(a, p, c));
    }
}

#[test]
fn degenerate_triangles_exact() {
    // Integer-grid collinear points: exactly zero area.
    assert!(triangle3d_is_degenerate([1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]));
    assert!(triangle3d_is_degenerate([0.0; 3], [0.0; 3], [5.0, -1.0, 2.0]));
    // Scaling by two is exact in binary: (0,0,0), p, 2p are exactly collinear.
    let p = [0.1, 0.2, 0.3];
    assert!(triangle3d_is_degenerate([0.0; 3], p, [0.2, 0.4, 0.6]));
    // 3·(0.1, 0.2, 0.3) rounded is not on the line through 0 and p: non-degenerate in binary.
    let p3 = [0.1 * 3.0, 0.2 * 3.0, 0.3 * 3.0];
    assert_eq!(triangle3d_is_degenerate([0.0; 3], p, p3), degenerate_q([0.0; 3], p, p3));
    assert!(!triangle3d_is_degenerate([0.0; 3], p, p3), "0.1·3 is rounded: expected non-degenerate");
    // The example of the README's predicates section (decimal literals are rounded independently).
    assert!(!triangle3d_is_degenerate([0.0; 3], [0.1, 0.2, 0.3], [0.3, 0.6, 0.9]));
    assert!(!degenerate_q([0.0; 3], [0.1, 0.2, 0.3], [0.3, 0.6, 0.9]));
    // Count over t = 1..50: some are, some are not exactly collinear; all must match the oracle.
    let (mut yes, mut no) = (0, 0);
    for t in 1..50 {
        let pt = p.map(|x| x * t as f64);
        let got = triangle3d_is_degenerate([0.0; 3], p, pt);
        assert_eq!(got, degenerate_q([0.0; 3], p, pt), "t = {t}");
        if got {
            yes += 1
        } else {
            no += 1
        }
    }
    assert!(yes > 0 && no > 0, "yes {yes} no {no}");
    // Huge and tiny coordinates.
    let s = 1e300;
    assert!(triangle3d_is_degenerate([s, -s, 0.0], [0.0, 0.0, 0.0], [-s, s, 0.0]));
    assert!(!triangle3d_is_degenerate([s, -s, 0.0], [0.0, 0.0, 0.0], [-s, s, 1e-300]));
    let t = 1e-310; // subnormal
    assert!(triangle3d_is_degenerate([t, 2.0 * t, 3.0 * t], [0.0; 3], [2.0 * t, 4.0 * t, 6.0 * t]));
    assert!(!triangle3d_is_degenerate([t, 2.0 * t, 3.0 * t], [0.0; 3], [2.0 * t, 4.0 * t, next_up(6.0 * t)]));
}

#[test]
fn non_finite_inputs_do_not_panic() {
    let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
    let g2 = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]];
    let g3 = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for &x in &bad {
        for i in 0..4 {
            for k in 0..3 {
                let mut p = g2;
                p[i][k % 2] = x;
                if i < 3 {
                    assert_eq!(orient2d(p[0], p[1], p[2]), Sign::Zero);
                    assert_eq!(orient2d_checked(p[0], p[1], p[2]), None);
                    assert_eq!(orient2d_staged(p[0], p[1], p[2]), (Sign::Zero, Stage::Exact));
                }
                assert_eq!(incircle(p[0], p[1], p[2], p[3]), Sign::Zero);
                assert_eq!(incircle_checked(p[0], p[1], p[2], p[3]), None);
                let mut r = g3;
                r[i][k] = x;
                assert_eq!(orient3d(r[0], r[1], r[2], r[3]), Sign::Zero);
                assert_eq!(orient3d_checked(r[0], r[1], r[2], r[3]), None);
                if i < 3 {
                    assert!(triangle3d_is_degenerate(r[0], r[1], r[2]));
                    assert_eq!(triangle3d_is_degenerate_checked(r[0], r[1], r[2]), None);
                }
            }
        }
        assert_eq!(det2_sign(x, 1.0, 0.0, 0.0), Sign::Zero);
        assert_eq!(sign_norm2_minus_one(0.0, x), Sign::Zero);
        assert_eq!(exact::sum_sign_checked(&[1.0, x]), None);
    }
    // Finite input whose f64 evaluation overflows is still decided exactly.
    let m = f64::MAX;
    assert_eq!(orient2d([-m, -m], [m, -m], [0.0, m]), Sign::Positive);
    assert_eq!(orient2d_staged([-m, -m], [m, -m], [0.0, m]).1, Stage::Exact);
    assert_eq!(orient3d([-m, -m, 0.0], [m, -m, 0.0], [0.0, m, 0.0], [0.0, 0.0, -m]), Sign::Positive);
    assert_eq!(incircle([m, 0.0], [0.0, m], [-m, 0.0], [0.0, 0.0]), Sign::Positive);
    assert_eq!(incircle([m, 0.0], [0.0, m], [-m, 0.0], [0.0, -m]), Sign::Zero);
}

#[test]
fn filter_decides_random_inputs_and_exact_stage_degenerate_ones() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut filt = [0usize; 3];
    let n = 2000;
    for _ in 0..n {
        let (a, b, c, d) = (pt3(&mut rng, 1.0), pt3(&mut rng, 1.0), pt3(&mut rng, 1.0), pt3(&mut rng, 1.0));
        let p = |x: P3| [x[0], x[1]];
        filt[0] += (orient2d_staged(p(a), p(b), p(c)).1 == Stage::Filter) as usize;
        filt[1] += (orient3d_staged(a, b, c, d).1 == Stage::Filter) as usize;
        filt[2] += (incircle_staged(p(a), p(b), p(c), p(d)).1 == Stage::Filter) as usize;
    }
    for f in filt {
        assert!(f >= n * 99 / 100, "filter decided only {f} of {n}");
    }
    assert_eq!(orient2d_staged([0.0, 0.0], [1.0, 1.0], [3.0, 3.0]), (Sign::Zero, Stage::Exact));
    let o = [0.0; 3];
    assert_eq!(orient3d_staged(o, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [2.0, 3.0, 0.0]), (Sign::Zero, Stage::Exact));
}

#[test]
fn underflow_cannot_fool_the_filter() {
    // A minor whose products underflow to 0 is multiplied by a huge factor, while a small
    // competing term of opposite sign is computed accurately: plain f64 with a purely
    // relative bound decides the wrong sign here; the underflow term of our bound declines.
    let p = |e: i32| 2f64.powi(e);
    let (a, b, c, d) = ([0.0, p(-100), p(1000)], [p(-540), 0.0, 0.0], [0.0, p(-540), 1.0], [0.0; 3]);
    assert_eq!(orient3d_q(a, b, c, d), Sign::Positive);
    assert_eq!(orient3d(a, b, c, d), Sign::Positive);
    assert_eq!(orient3d_staged(a, b, c, d).1, Stage::Exact);
    let (a, b, c, d) = ([p(500), p(200)], [p(-540), 0.0], [p(-200), p(-540)], [0.0, 0.0]);
    assert_eq!(incircle_q(a, b, c, d), Sign::Positive);
    assert_eq!(incircle(a, b, c, d), Sign::Positive);
    assert_eq!(incircle_staged(a, b, c, d).1, Stage::Exact);
}

