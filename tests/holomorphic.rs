//! Holomorphic 1-forms, the flat torus and its modulus τ, modular reduction, global
//! parameterization (dissertation §3.4, Alg. 1).
use conformal::maps::holomorphic::*;
use conformal::maps::MapError;
use conformal::mesh::{generate, io};
use conformal::metric::EdgeLengths;
use conformal::{FaceId, HalfEdgeMesh, Mesh, Report};
use rand::{Rng, SeedableRng};
use std::f64::consts::PI;
use std::path::Path;

fn setup(m: &Mesh) -> (HalfEdgeMesh, EdgeLengths) {
    let he = HalfEdgeMesh::new(m).unwrap();
    let l = EdgeLengths::from_positions(&he, m.positions()).unwrap();
    (he, l)
}

fn check<'a>(rep: &'a Report, name: &str) -> &'a conformal::report::Check {
    rep.checks.iter().find(|c| c.name == name).unwrap_or_else(|| panic!("no check {name} in {:?}", rep.checks))
}

fn cdiv(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    let d = b[0] * b[0] + b[1] * b[1];
    [(a[0] * b[0] + a[1] * b[1]) / d, (a[1] * b[0] - a[0] * b[1]) / d]
}

fn wrap(a: f64) -> f64 {
    let mut x = a % (2.0 * PI);
    if x > PI {
        x -= 2.0 * PI;
    }
    if x < -PI {
        x += 2.0 * PI;
    }
    x
}

/// Windings `(p, q)` of a loop on the torus of revolution around the axis (`u`) and around
/// the tube (`v`), from the vertex positions.
fn windings(he: &HalfEdgeMesh, pos: &[[f64; 3]], big_r: f64, lp: &[conformal::HalfedgeId]) -> (i64, i64) {
    let uv = |p: [f64; 3]| {
        let rho = p[0].hypot(p[1]);
        (p[1].atan2(p[0]), p[2].atan2(rho - big_r))
    };
    let (mut du, mut dv) = (0.0, 0.0);
    for &h in lp {
        let (a, b) = (uv(pos[he.tail(h).idx()]), uv(pos[he.head(h).idx()]));
        du += wrap(b.0 - a.0);
        dv += wrap(b.1 - a.1);
    }
    ((du / (2.0 * PI)).round() as i64, (dv / (2.0 * PI)).round() as i64)
}

/// The analytic modulus of the torus of revolution for the generator loops of `map`.
///
/// Derivation: with `X(u, v) = ((R + r cos v) cos u, (R + r cos v) sin u, r sin v)`,
/// `ds² = (R + r cos v)² du² + r² dv² = (R + r cos v)² (du² + dφ²)` with
/// `dφ = r dv / (R + r cos v)`, so `ζ = u + iφ` is a conformal coordinate ((u, v) is
/// positively oriented for the outward normal). `u` has period `2π` around the axis and `φ`
/// has period `∫_0^{2π} r dv/(R + r cos v) = 2πr/√(R² − r²)` around the tube, so a loop
/// winding `(p, q)` times has period `P = 2πp + i·q·2πr/√(R² − r²)`. For `α` = a longitude
/// (1, 0) and `β` = a meridian (0, 1): `τ = P_β/P_α = i·r/√(R² − r²)`; its reduction is
/// `i·√(R² − r²)/r` when `R² ≥ 2r²` (then `|τ| ≤ 1`).
fn analytic_tau(he: &HalfEdgeMesh, pos: &[[f64; 3]], big_r: f64, r: f64, map: &TorusMap) -> [f64; 2] {
    let phi = 2.0 * PI * r / (big_r * big_r - r * r).sqrt();
    let loops = &map.basis.generators.genus_loops;
    let per = |lp| {
        let (p, q) = windings(he, pos, big_r, lp);
        [2.0 * PI * p as f64, phi * q as f64]
    };
    let t = cdiv(per(&loops[1]), per(&loops[0]));
    if t[1] < 0.0 {
        [-t[0], -t[1]]
    } else {
        t
    }
}

fn torus_error(nu: usize, nv: usize) -> (f64, f64) {
    let (big_r, r) = (3.0, 1.0);
    let m = generate::torus(big_r, r, nu, nv).unwrap();
    let (he, l) = setup(&m);
    // Ok only when every check passed (the verdict policy gates torus_map)
    let (map, _rep) = torus_map(&he, &l, &HolomorphicParams::default()).unwrap();
    // reduced: i·√(R² − r²)/r = i·√8 (R² ≥ 2r²)
    let want = (big_r * big_r - r * r).sqrt() / r;
    let err_red = map.tau[0].hypot(map.tau[1] - want) / want;
    // unreduced: the analytic ratio of periods for the homology classes of the loops used
    let t = analytic_tau(&he, m.positions(), big_r, r, &map);
    let err_unred = (map.tau_unreduced[0] - t[0]).hypot(map.tau_unreduced[1] - t[1]) / t[0].hypot(t[1]);
    (err_red, err_unred)
}

/// The order `ln(e0/e1) / ln(h0/h1)` of an error between two resolutions.
fn order(e0: f64, e1: f64, h0: f64, h1: f64) -> f64 {
    (e0 / e1).ln() / (h0 / h1).ln()
}

#[test]
fn torus_of_revolution_modulus_matches_analytic_value_and_converges() {
    // 174 × 58 = 10092 vertices, then 246 × 82 = 20172 vertices (h ratio 246/174)
    let (coarse, coarse_u) = torus_error(174, 58);
    let (fine, fine_u) = torus_error(246, 82);
    eprintln!("tau errors: reduced {coarse:.3e} -> {fine:.3e}, unreduced {coarse_u:.3e} -> {fine_u:.3e}");
    // README: "about 10k vertices: τ is within 3.6e-4" (measured 3.56e-4): at most 2× that
    assert!(coarse <= 7.2e-4, "relative error of reduced tau {coarse:e} at 10k vertices");
    assert!(coarse_u <= 7.2e-4, "relative error of unreduced tau {coarse_u:e} at 10k vertices");
    // README: "each error falls as O(h²)": the measured order between the two resolutions
    let (p, pu) = (order(coarse, fine, 246.0, 174.0), order(coarse_u, fine_u, 246.0, 174.0));
    assert!(p >= 1.8, "order of the reduced tau error {p:.3} < 1.8 ({coarse:e} -> {fine:e})");
    assert!(pu >= 1.8, "order of the unreduced tau error {pu:.3} < 1.8 ({coarse_u:e} -> {fine_u:e})");
}

#[test]
fn order_assertion_fails_on_a_first_order_error() {
    // planted defect for the order check above: an error that only halves when h halves
    // (first order) is refused, a second-order one is accepted
    assert!(order(1e-3, 0.5e-3, 2.0, 1.0) < 1.8);
    assert!(order(1e-3, 0.25e-3, 2.0, 1.0) >= 1.8);
}

#[test]
fn torus_with_longitude_as_first_generator_gives_i_r_over_sqrt() {
    // A thick torus R = 1.3, r = 1: the tube (meridian, length 2π) is longer than the inner
    // equator (2π·0.3), so α is a longitude and τ_unreduced ≈ i·r/√(R² − r²) = i/√0.69.
    let (big_r, r) = (1.3, 1.0);
    let m = generate::torus(big_r, r, 80, 110).unwrap();
    let (he, l) = setup(&m);
    let (map, _) = torus_map(&he, &l, &HolomorphicParams::default()).unwrap();
    let t = analytic_tau(&he, m.positions(), big_r, r, &map);
    let err = (map.tau_unreduced[0] - t[0]).hypot(map.tau_unreduced[1] - t[1]) / t[0].hypot(t[1]);
    assert!(err < 2e-3, "unreduced {:?} vs analytic {t:?}", map.tau_unreduced);
    // reduced: R² < 2r², so |i r/√(R²−r²)| > 1 is already reduced
    let want = r / (big_r * big_r - r * r).sqrt();
    assert!(map.tau[0].abs() < 1e-6 && (map.tau[1] - want).abs() / want < 2e-3, "{:?} vs i·{want}", map.tau);
}

#[test]
fn torus_layout_is_a_lattice_fundamental_domain() {
    let m = generate::torus(2.0, 0.7, 60, 24).unwrap();
    let (he, l) = setup(&m);
    let (map, rep) = torus_map(&he, &l, &HolomorphicParams::default()).unwrap();
    // the verify check ran (and passed: torus_map is gated), far below its tolerance
    let lc = check(&rep, "torus_lattice_consistency");
    assert!(lc.value <= 1e-12, "{lc:?}");
    // the two copies of every cut edge differ by an element m + nτ of the lattice, and both
    // generators occur (the domain is not degenerate)
    let t = map.tau_unreduced;
    let (mut saw_m, mut saw_n) = (false, false);
    for &[h, tw] in &map.sliced.cut_sides {
        let (p, q) = (map.sliced.mesh.tail(h), map.sliced.mesh.head(tw));
        let d = [map.uv[p.idx()][0] - map.uv[q.idx()][0], map.uv[p.idx()][1] - map.uv[q.idx()][1]];
        let n = d[1] / t[1];
        let mm = d[0] - n * t[0];
        assert!((n - n.round()).abs() < 1e-8 && (mm - mm.round()).abs() < 1e-8, "{d:?} not in the lattice");
        saw_m |= mm.round() != 0.0;
        saw_n |= n.round() != 0.0;
    }
    assert!(saw_m && saw_n);
    // the layout covers one fundamental parallelogram: area = Im τ (first period 1)
    let area: f64 = map
        .sliced
        .triangles
        .iter()
        .map(|tr| {
            let [a, b, c] = tr.map(|v| map.uv[v as usize]);
            0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]))
        })
        .sum();
    assert!((area - t[1]).abs() < 1e-9 * t[1], "area {area} vs Im tau {}", t[1]);
}

/// Per face, the constant covector of a closed 1-form in an isometric frame of the face.
fn covector(l: [f64; 3], u: [f64; 3]) -> [f64; 2] {
    // q0 = 0, q1 = (l2, 0), q2 = l1 (cos θ0, sin θ0); d0 = q1 - q0, d1 = q2 - q1
    let c0 = (l[1] * l[1] + l[2] * l[2] - l[0] * l[0]) / (2.0 * l[1] * l[2]);
    let s0 = (1.0 - c0 * c0).max(0.0).sqrt();
    let q2 = [l[1] * c0, l[1] * s0];
    let d0 = [l[2], 0.0];
    let d1 = [q2[0] - l[2], q2[1]];
    // g·d0 = u0, g·d1 = u1
    let gx = u[0] / d0[0];
    let gy = (u[1] - gx * d1[0]) / d1[1];
    [gx, gy]
}

/// Relative L² distance between ⋆ω (the computed conjugate) and the pointwise rotation of ω
/// by +90°: an independent test of conjugacy (Eq. 3.3, ⋆ω = n × ω).
fn conjugacy_error(he: &HalfEdgeMesh, l: &EdgeLengths, w: &[f64], sw: &[f64]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for f in 0..he.n_faces() {
        let fid = FaceId::from_idx(f);
        let fl = l.face_lengths(he, fid);
        let a = conformal::dec::operators::face_form_values(he, w, fid).unwrap();
        let b = conformal::dec::operators::face_form_values(he, sw, fid).unwrap();
        let (g, h) = (covector(fl, a), covector(fl, b));
        let rot = [-g[1], g[0]];
        let area = conformal::metric::angles::triangle_area(fl);
        num += area * ((h[0] - rot[0]).powi(2) + (h[1] - rot[1]).powi(2));
        den += area * (g[0] * g[0] + g[1] * g[1]);
    }
    (num / den).sqrt()
}

#[test]
fn conjugate_forms_are_pointwise_rotations_and_converge() {
    let mut errs = Vec::new();
    for &(nu, nv) in &[(60usize, 24usize), (120, 48)] {
        let m = generate::torus(2.0, 0.7, nu, nv).unwrap();
        let (he, l) = setup(&m);
        let (b, _) = holomorphic_basis(&he, &l, &HolomorphicParams::default()).unwrap();
        let e = (0..2).map(|k| conjugacy_error(&he, &l, &b.harmonic[k], &b.conjugate[k])).fold(0.0, f64::max);
        errs.push(e);
    }
    // per-face gradients of piecewise-linear data are first-order accurate: the L² error is
    // O(h) and must about halve when h halves
    assert!(errs[0] < 0.1, "{errs:?}");
    assert!(errs[1] < 0.6 * errs[0], "conjugacy error does not decrease at first order: {errs:?}");
}

#[test]
fn holomorphic_basis_invariants_genus_two() {
    let m = generate::genus_surface(2, 8).unwrap();
    let (he, l) = setup(&m);
    let (b, _) = holomorphic_basis(&he, &l, &HolomorphicParams::default()).unwrap();
    assert_eq!(b.genus, 2);
    assert_eq!(b.harmonic.len(), 4);
    let n = 4;
    for i in 0..n {
        for j in 0..n {
            // the wedge pairing of harmonic forms is the (integer) cup product of the classes
            assert!((b.wedge[i][j] - b.wedge[i][j].round()).abs() < 1e-9, "W = {:?}", b.wedge);
            assert!((b.wedge[i][j] + b.wedge[j][i]).abs() < 1e-12);
            // the periods of ω_k are those of τ_k (the cohomology class is kept)
            assert!((b.periods[i][j][0] - b.integer_periods[i][j] as f64).abs() < 1e-9);
        }
    }
    // the integer period matrix ∮_{γ_j} τ_k = γ_k·γ_j is unimodular
    let det = conformal::topology::loops::integer_determinant(&b.integer_periods);
    assert_eq!(det.magnitude(), &num_bigint::BigUint::from(1u32));
    // Gram matrix positive definite; ∫ η∧η̄ > 0 for every basis form: (i/2)∫η∧η̄ = ∫|ω|² + ∫|⋆ω|²
    // and the conjugate is an isometry: ∫⋆ω∧⋆⋆ω = ∫ω∧⋆ω
    for k in 0..n {
        let s = &b.conjugate[k];
        let e1 = conformal::dec::wedge::star_wedge_integral(&he, &l, &b.harmonic[k], &b.harmonic[k]).unwrap();
        let e2 = conformal::dec::wedge::star_wedge_integral(&he, &l, s, s).unwrap();
        assert!(e1 > 0.0 && ((e2 - e1) / e1).abs() < 0.05, "|omega|^2 {e1} vs |*omega|^2 {e2}");
        // ∫ ω∧⋆ω = ∫ ω ∧ (the conjugate) by construction (Eq. 3.14)
        let w = conformal::dec::wedge::wedge_integral(&he, &b.harmonic[k], s).unwrap();
        assert!(((w - e1) / e1).abs() < 1e-9, "{w} vs {e1}");
    }
    // combine(): η_1 + i η_2 has the combined periods
    let c = [[1.0, 0.0], [0.0, 1.0], [0.0, 0.0], [0.0, 0.0]];
    let (re, im) = b.combine(&c).unwrap();
    let p = b.combined_periods(&c);
    for (j, lp) in b.generators.genus_loops.iter().enumerate() {
        let pr = conformal::maps::periods::loop_period(&he, &re, lp).unwrap();
        let pi = conformal::maps::periods::loop_period(&he, &im, lp).unwrap();
        assert!((pr - p[j][0]).abs() < 1e-9 && (pi - p[j][1]).abs() < 1e-9);
    }
    assert!(b.combine(&c[..3]).is_err());
}

fn real_mesh(name: &str) -> Mesh {
    let p = format!("{}/../shared/meshes/{name}", env!("CARGO_MANIFEST_DIR"));
    io::read(Path::new(&p)).unwrap()
}

fn real_torus(name: &str) -> TorusMap {
    let m = real_mesh(name);
    let (he, l) = setup(&m);
    assert_eq!(he.genus(), Some(1));
    // Ok only when every check passed: closedness, harmonicity, conjugation, periods, lattice,
    // 0 flips (exact), |mu| < 1, mean |mu| <= 5 h, disk domain, modular reduction
    let (map, rep) = torus_map(&he, &l, &HolomorphicParams::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
    let t = map.tau;
    assert!(t[1] > 0.0 && t[0].abs() <= 0.5 + 1e-12 && t[0].hypot(t[1]) >= 1.0 - 1e-12, "{name}: tau {t:?}");
    for name in ["torus_layout_flips", "torus_layout_mean_abs_mu", "torus_lattice_consistency", "modular_reduction", "conjugate_defining_residual"] {
        assert!(rep.check(name).is_some(), "{name} missing from the report");
    }
    assert_eq!(map.uv.len(), map.sliced.to_original.len());
    assert!(map.uv.iter().flatten().all(|x| x.is_finite()));
    map
}

#[test]
fn real_torus_off_matches_its_torus_of_revolution() {
    // torus.off is a structured torus of revolution R = 1, r = 0.25 (MANIFEST.tsv):
    // reduced τ = i·√(R² − r²)/r = i·√15
    let map = real_torus("torus.off");
    let want = 15f64.sqrt();
    assert!(map.tau[0].abs() < 1e-6 && ((map.tau[1] - want) / want).abs() < 5e-3, "{:?}", map.tau);
}

#[test]
fn real_kitten_tau_in_fundamental_domain() {
    real_torus("kitten.nf20k.off");
}

#[test]
fn real_knot_tau_in_fundamental_domain() {
    real_torus("knot.obj");
}

#[test]
fn real_rocker_arm_tau_in_fundamental_domain() {
    real_torus("rocker-arm.obj");
}

#[test]
fn modular_reduction_properties() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    for _ in 0..2000 {
        let t = [rng.random_range(-50.0..50.0), rng.random_range(1e-3..5.0)];
        let r = reduce_modular_detailed(t);
        assert!(r.converged);
        let [re, im] = r.tau;
        assert!(im > 0.0 && re.abs() <= 0.5 && re.hypot(im) >= 1.0, "{t:?} -> {:?}", r.tau);
        let [[a, b], [c, d]] = r.matrix;
        assert_eq!(a * d - b * c, 1);
        let (a, b, c, d) = (a as f64, b as f64, c as f64, d as f64);
        let w = cdiv([a * t[0] + b, a * t[1]], [c * t[0] + d, c * t[1]]);
        assert!((w[0] - re).hypot(w[1] - im) <= 1e-9 * (1.0 + im), "{w:?} vs {:?}", r.tau);
        // idempotent
        assert_eq!(reduce_modular(r.tau), r.tau);
    }
    // known values
    let s = reduce_modular([0.0, 0.5]);
    assert!((s[0]).abs() < 1e-15 && (s[1] - 2.0).abs() < 1e-15);
    let s = reduce_modular([3.25, 2.0]);
    assert!((s[0] - 0.25).abs() < 1e-15 && (s[1] - 2.0).abs() < 1e-15);
    // same lattice for -τ; degenerate input returned as is
    assert_eq!(reduce_modular([0.1, -2.0]), reduce_modular([-0.1, 2.0]));
    assert_eq!(reduce_modular([1.0, 0.0]), [1.0, 0.0]);
    assert!(!reduce_modular_detailed([f64::NAN, 1.0]).converged);
    // absurd input: τ still reduced, the matrix flagged instead of overflowing
    let r = reduce_modular_detailed([1e300, 1.0]);
    assert!(r.converged && !r.matrix_valid && r.tau[0].abs() <= 0.5);
    let r = reduce_modular_detailed([4.0e18, 1e-12]);
    assert!(r.tau[1] > 0.0 && r.tau[0].abs() <= 0.5);
}

#[test]
fn global_parameterization_genus_two_zeros() {
    let m = real_mesh("eight.off");
    let (he, l) = setup(&m);
    // gated: zero_order_sum (verify re-derives the winding indices) and mean |mu| <= 6 h passed
    let (gp, rep) = global_parameterization(&he, &l, &HolomorphicParams::default()).unwrap();
    assert_eq!(gp.zeros.iter().map(|z| z.order).sum::<usize>(), 2);
    assert_eq!(gp.uv.len(), gp.sliced.to_original.len());
    // away from its zeros the map is conformal: mean |μ| 0.070 (h = 0.042), well below the
    // 6 h = 0.25 it promises
    let mu = check(&rep, "layout_mean_abs_mu");
    assert!(mu.value < 0.1, "{mu:?}");
    // a genus-3 surface: 4 = 2g - 2
    let m = generate::genus_surface(3, 6).unwrap();
    let (he, l) = setup(&m);
    let (gp, _) = global_parameterization(&he, &l, &HolomorphicParams::default()).unwrap();
    assert_eq!(gp.zeros.iter().map(|z| z.order).sum::<usize>(), 4);
}

#[test]
fn wrong_topology_is_a_typed_error() {
    let m = generate::icosphere(2).unwrap();
    let (he, l) = setup(&m);
    assert!(matches!(holomorphic_basis(&he, &l, &HolomorphicParams::default()), Err(MapError::WrongTopology { .. })));
    let m = generate::genus_surface(2, 6).unwrap();
    let (he, l) = setup(&m);
    assert!(matches!(torus_map(&he, &l, &HolomorphicParams::default()), Err(MapError::WrongTopology { .. })));
    let m = generate::torus(2.0, 0.5, 12, 8).unwrap();
    let (he, l) = setup(&m);
    assert!(matches!(global_parameterization(&he, &l, &HolomorphicParams::default()), Err(MapError::WrongTopology { .. })));
    let m = generate::annulus(0.5, 1.0, 4, 24).unwrap();
    let (he, l) = setup(&m);
    assert!(matches!(holomorphic_basis(&he, &l, &HolomorphicParams::default()), Err(MapError::WrongTopology { .. })));
    // wrong number of edge lengths
    let m = generate::torus(2.0, 0.5, 12, 8).unwrap();
    let he = HalfEdgeMesh::new(&m).unwrap();
    let m2 = generate::torus(2.0, 0.5, 12, 9).unwrap();
    let he2 = HalfEdgeMesh::new(&m2).unwrap();
    let l2 = EdgeLengths::from_positions(&he2, m2.positions()).unwrap();
    assert!(matches!(torus_map(&he, &l2, &HolomorphicParams::default()), Err(MapError::Metric(_))));
}

/// The conformality check (`torus_layout_mean_abs_mu`: area-weighted mean |μ| ≤ 5 h) on
/// torus.off: the value halves under one midpoint refinement (|μ| = O(h)), while a smooth
/// non-conformal stretch of the correct map (`Im z ↦ 1.3 Im z`, |μ| = 0.13 everywhere) keeps
/// its value and fails the check on the refined mesh; the fold test (`max |μ| < 1`) lets the
/// stretch pass, which is why the conformality check is needed.
#[test]
fn conformality_check_shrinks_under_refinement_and_refuses_a_stretch() {
    let coarse = real_mesh("torus.off");
    let fine = generate::midpoint_subdivide(&coarse).unwrap();
    let mut values = Vec::new();
    for m in [&coarse, &fine] {
        let (he, l) = setup(m);
        let (map, rep) = torus_map(&he, &l, &HolomorphicParams::default()).unwrap();
        let c = check(&rep, "torus_layout_mean_abs_mu").clone();
        values.push((c.value, c.tolerance));
        let fl = conformal::maps::periods::face_lengths(&he, &l);
        let stretched: Vec<[f64; 2]> = map.uv.iter().map(|p| [p[0], 1.3 * p[1]]).collect();
        let st = conformal::maps::periods::conformality_check(&map.sliced.triangles, &fl, &stretched, "stretched", TORUS_CONFORMALITY_CONSTANT);
        let fold = verify::cauchy_riemann::beltrami_lengths(&map.sliced.triangles, &fl, &stretched).check(0.9);
        assert!(fold.pass, "the stretch folds nothing: {fold:?}");
        assert!((st.value - 0.13).abs() < 0.01, "{st:?}");
        values.push((st.value, st.tolerance));
        if m.positions().len() > coarse.positions().len() {
            assert!(!st.pass, "a 1.3 stretch passed the conformality check on the refined torus: {st:?}");
        }
    }
    eprintln!("(value, tolerance): coarse {:?}, coarse stretched {:?}, fine {:?}, fine stretched {:?}", values[0], values[1], values[2], values[3]);
    // O(h): the mean |μ| of the correct map halves (measured 2.10e-2 -> 1.07e-2)
    assert!(values[2].0 < 0.55 * values[0].0, "{values:?}");
    // the tolerance 5 h halves too, the stretch's |μ| does not
    assert!((values[2].1 / values[0].1 - 0.5).abs() < 0.01 && values[3].0 > 0.95 * values[1].0, "{values:?}");
}
