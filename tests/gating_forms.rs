//! Planted defects for holomorphic 1-forms, the torus map, the global parameterization and
//! the period matrix (issue 9): for each algorithm an input whose check fails gives
//! `MapError::CheckFailed` with the report and the result inspectable
//! (`failure.result::<T>()`), and the lenient policy gives `Ok` with `report.lenient`; for
//! each `verify::periods` checker the algorithm's own output passes and a perturbed copy fails.
use conformal::maps::holomorphic::*;
use conformal::maps::period_matrix::{period_matrix, PeriodMatrix, PeriodMatrixParams};
use conformal::maps::periods::{edge_list, face_lengths, loop_vertices};
use conformal::maps::MapError;
use conformal::mesh::{generate, io};
use conformal::metric::EdgeLengths;
use conformal::report::{CheckFailure, CheckPolicy};
use conformal::{HalfEdgeMesh, Mesh, Report};
use std::path::Path;

fn setup(m: &Mesh) -> (HalfEdgeMesh, EdgeLengths) {
    let he = HalfEdgeMesh::new(m).unwrap();
    let l = EdgeLengths::from_positions(&he, m.positions()).unwrap();
    (he, l)
}

fn real_mesh(name: &str) -> Mesh {
    io::read(Path::new(&format!("{}/../shared/meshes/{name}", env!("CARGO_MANIFEST_DIR")))).unwrap()
}

fn small_torus() -> (HalfEdgeMesh, EdgeLengths) {
    setup(&generate::torus(2.0, 0.7, 60, 24).unwrap())
}

/// The failure of a gated call, which must name `check` among its failed checks.
fn failure<T: std::fmt::Debug>(r: Result<T, MapError>, check: &str) -> Box<CheckFailure> {
    match r {
        Err(MapError::CheckFailed(f)) => {
            let names: Vec<&str> = f.failed().iter().map(|c| c.name.as_str()).collect();
            assert!(names.contains(&check), "failed checks {names:?} do not include {check}");
            assert!(!f.report.all_passed() && !f.report.lenient);
            // the error message is one failed-check line
            assert!(f.to_string().contains("check "), "{f}");
            f
        }
        other => panic!("expected CheckFailed({check}), got {other:?}"),
    }
}

fn lenient_ok(rep: &Report, check: &str) {
    assert!(rep.lenient, "lenient run not marked");
    let c = rep.check(check).unwrap_or_else(|| panic!("no {check}"));
    assert!(!c.pass, "{c:?}");
    assert!(!c.reason.is_empty(), "{check} has no reason");
}

#[test]
fn holomorphic_basis_gates_the_conjugation_check() {
    let (he, l) = small_torus();
    let (b, rep) = holomorphic_basis(&he, &l, &HolomorphicParams::default()).unwrap();
    assert!(!rep.lenient && rep.checks.iter().all(|c| c.pass && !c.reason.is_empty() && c.tolerance.is_finite()));
    // a promise the discretization cannot keep: |C² + I| is 2.5e-3 here, demand 1e-6
    let strict = HolomorphicParams { conjugacy_tolerance: 1e-6, ..Default::default() };
    let f = failure(holomorphic_basis(&he, &l, &strict), "conjugation_squared_plus_identity");
    let got = f.result::<HolomorphicBasis>().expect("the basis travels with the failure");
    assert_eq!(got.genus, 1);
    assert_eq!(got.periods, b.periods);
    let (_, rep) = holomorphic_basis(&he, &l, &HolomorphicParams { policy: CheckPolicy::Lenient, ..strict }).unwrap();
    lenient_ok(&rep, "conjugation_squared_plus_identity");
}

#[test]
fn torus_map_gates_the_conformality_check() {
    let (he, l) = small_torus();
    // mean |μ| / h is 0.74 on this torus: a promise of 0.1 h fails
    let strict = HolomorphicParams { conformality_constant: Some(0.1), ..Default::default() };
    let f = failure(torus_map(&he, &l, &strict), "torus_layout_mean_abs_mu");
    let map = f.result::<TorusMap>().expect("the torus map travels with the failure");
    assert!(map.tau[1] > 1.0 && map.uv.len() == map.sliced.to_original.len());
    let (_, rep) = torus_map(&he, &l, &HolomorphicParams { policy: CheckPolicy::Lenient, ..strict }).unwrap();
    lenient_ok(&rep, "torus_layout_mean_abs_mu");
}

#[test]
fn global_parameterization_gates_the_conformality_check() {
    let (he, l) = setup(&real_mesh("eight.off"));
    // mean |μ| / h is 1.65 on eight.off: a promise of 0.5 h fails
    let strict = HolomorphicParams { conformality_constant: Some(0.5), ..Default::default() };
    let f = failure(global_parameterization(&he, &l, &strict), "layout_mean_abs_mu");
    let gp = f.result::<GlobalParameterization>().expect("the parameterization travels with the failure");
    assert_eq!(gp.zeros.iter().map(|z| z.order).sum::<usize>(), 2);
    let (_, rep) = global_parameterization(&he, &l, &HolomorphicParams { policy: CheckPolicy::Lenient, ..strict }).unwrap();
    lenient_ok(&rep, "layout_mean_abs_mu");
}

#[test]
fn period_matrix_gates_the_solve_residual() {
    let (he, l) = small_torus();
    let (_, rep) = period_matrix(&he, &l, &PeriodMatrixParams::default()).unwrap();
    assert!(rep.checks.iter().all(|c| !c.reason.is_empty()));
    // the Cholesky residual is ~1e-14: a bound of 1e-17 fails
    let strict = PeriodMatrixParams { solve_tolerance: 1e-17, ..Default::default() };
    let f = failure(period_matrix(&he, &l, &strict), "solve_residual");
    let pm = f.result::<PeriodMatrix>().expect("the period matrix travels with the failure");
    assert!(pm.tau.is_some());
    let (_, rep) = period_matrix(&he, &l, &PeriodMatrixParams { policy: CheckPolicy::Lenient, ..strict }).unwrap();
    lenient_ok(&rep, "solve_residual");
}

#[test]
fn conjugation_checker_refuses_a_wrong_conjugate() {
    let (he, l) = small_torus();
    let (b, _) = holomorphic_basis(&he, &l, &HolomorphicParams::default()).unwrap();
    let (tris, edges, fl) = (he.triangles().to_vec(), edge_list(&he), face_lengths(&he, &l));
    let good = verify::periods::conjugation(&tris, &edges, &fl, &b.harmonic, &b.conjugate);
    assert!(good.defining_check(1e-9).pass && good.square_check(0.05).pass, "{good:?}");
    // C recovered by verify equals the library's C
    for (r, s) in good.coefficients.iter().zip(&b.conjugate_coefficients) {
        for (x, y) in r.iter().zip(s) {
            assert!((x - y).abs() < 1e-9, "{:?} vs {:?}", good.coefficients, b.conjugate_coefficients);
        }
    }
    // planted: ⋆ω_0 scaled by 1.05 (Eq. 3.14 broken by 5 %), and ⋆ω_0 replaced by ω_0
    let mut bad = b.conjugate.clone();
    bad[0].iter_mut().for_each(|x| *x *= 1.05);
    let r = verify::periods::conjugation(&tris, &edges, &fl, &b.harmonic, &bad);
    assert!(!r.defining_check(1e-9).pass && r.defining_residual > 1e-3, "{r:?}");
    let mut bad = b.conjugate.clone();
    bad[0] = b.harmonic[0].clone();
    let r = verify::periods::conjugation(&tris, &edges, &fl, &b.harmonic, &bad);
    assert!(!r.square_check(0.05).pass, "{r:?}");
}

#[test]
fn period_checkers_refuse_wrong_periods() {
    let (he, l) = small_torus();
    let (b, _) = holomorphic_basis(&he, &l, &HolomorphicParams::default()).unwrap();
    let edges = edge_list(&he);
    let loops: Vec<Vec<u32>> = b.generators.genus_loops.iter().map(|lp| loop_vertices(&he, lp)).collect();
    let ok = verify::periods::cohomology_periods_check(&loops, &edges, &b.cohomology, &b.harmonic, 1e-8);
    assert!(ok.pass, "{ok:?}");
    // planted: ω_0 + 0.01 ω_1 changes the class (periods off by 0.01)
    let mut bad = b.harmonic.clone();
    bad[0] = b.harmonic[0].iter().zip(&b.harmonic[1]).map(|(a, c)| a + 0.01 * c).collect();
    let c = verify::periods::cohomology_periods_check(&loops, &edges, &b.cohomology, &bad, 1e-8);
    assert!(!c.pass && c.value > 5e-3, "{c:?}");
    // stored periods: correct ones pass, a perturbed entry fails
    assert!(verify::periods::stored_periods_check(&loops, &edges, &b.harmonic, &b.conjugate, &b.periods, 1e-9).pass);
    let mut p = b.periods.clone();
    p[1][0][1] += 1e-6;
    assert!(!verify::periods::stored_periods_check(&loops, &edges, &b.harmonic, &b.conjugate, &p, 1e-9).pass);
}

#[test]
fn lattice_checker_refuses_a_moved_copy() {
    let (he, l) = small_torus();
    let (map, _) = torus_map(&he, &l, &HolomorphicParams::default()).unwrap();
    let copies: Vec<u32> = map.sliced.to_original.iter().map(|v| v.0).collect();
    let lat = [[1.0, 0.0], map.tau_unreduced];
    let ok = verify::periods::lattice_check(&copies, &map.uv, lat, 1e-6);
    assert!(ok.pass && ok.detail.contains("both periods used by the copies: yes"), "{ok:?}");
    // planted: move one copy of a cut vertex by 1e-3
    let dup = (0..copies.len()).find(|&p| copies.iter().filter(|&&o| o == copies[p]).count() > 1).unwrap();
    let mut uv = map.uv.clone();
    uv[dup][1] += 1e-3;
    assert!(!verify::periods::lattice_check(&copies, &uv, lat, 1e-6).pass);
    // planted: the wrong modulus (τ + 0.01)
    let wrong = [[1.0, 0.0], [map.tau_unreduced[0] + 0.01, map.tau_unreduced[1]]];
    assert!(!verify::periods::lattice_check(&copies, &map.uv, wrong, 1e-6).pass);
    // the fundamental domain is a disk, the closed torus is not
    assert!(verify::periods::disk_check(&map.sliced.triangles, 0.0).pass);
    assert!(!verify::periods::disk_check(he.triangles(), 0.0).pass);
}

#[test]
fn matrix_checkers_refuse_planted_defects() {
    let (he, l) = small_torus();
    let (b, _) = holomorphic_basis(&he, &l, &HolomorphicParams::default()).unwrap();
    let (tris, edges) = (he.triangles().to_vec(), edge_list(&he));
    // intersection form: the cochains' own wedge is ±1 off the diagonal
    assert!(verify::periods::intersection_form_check(&tris, &edges, &b.cohomology, &b.wedge, 1e-8).pass);
    let mut w = b.wedge.clone();
    w[0][1] += 1e-6;
    w[1][0] -= 1e-6;
    assert!(!verify::periods::intersection_form_check(&tris, &edges, &b.cohomology, &w, 1e-8).pass);
    // twice the cochains: an integer but not unimodular pairing
    let twice: Vec<Vec<f64>> = b.cohomology.iter().map(|c| c.iter().map(|x| 2.0 * x).collect()).collect();
    let w4: Vec<Vec<f64>> = b.wedge.iter().map(|r| r.iter().map(|x| 4.0 * x).collect()).collect();
    let c = verify::periods::intersection_form_check(&tris, &edges, &twice, &w4, 1e-8);
    assert!(!c.pass && c.detail.contains("Some(16)"), "{c:?}");
    // Gram matrix: positive definite; with a sign flipped off the diagonal by more than the
    // diagonal allows, not
    assert!(verify::periods::positive_definite_check(&b.inner_products, 1e8).pass);
    let g = &b.inner_products;
    let big = 2.0 * (g[0][0] * g[1][1]).sqrt();
    let bad = vec![vec![g[0][0], big], vec![big, g[1][1]]];
    assert!(!verify::periods::positive_definite_check(&bad, 1e8).pass);
    // solve residual: identity with x = b passes, a perturbed x fails
    let (cp, ri, va) = (vec![0usize, 1, 2], vec![0usize, 1], vec![1.0, 1.0]);
    let rhs = [1.0, 2.0];
    assert!(verify::periods::linear_residual_check(2, &cp, &ri, &va, &[(&rhs, &rhs)], 1e-12).pass);
    assert!(!verify::periods::linear_residual_check(2, &cp, &ri, &va, &[(&[1.0, 2.001], &rhs)], 1e-12).pass);
    // modular reduction: i/2 -> 2i by S = [[0, -1], [1, 0]]; the identity matrix is wrong
    let red = reduce_modular_detailed([0.0, 0.5]);
    assert!(verify::periods::modular_reduction_check([0.0, 0.5], red.tau, red.matrix, 1e-9).pass);
    assert!(!verify::periods::modular_reduction_check([0.0, 0.5], red.tau, [[1, 0], [0, 1]], 1e-9).pass);
    assert!(!verify::periods::modular_reduction_check([0.0, 0.5], [0.0, 0.5], [[1, 0], [0, 1]], 1e-9).pass);
}

#[test]
fn zero_order_and_conformality_checkers_refuse_planted_defects() {
    let (he, l) = setup(&real_mesh("eight.off"));
    let (gp, rep) = global_parameterization(&he, &l, &HolomorphicParams::default()).unwrap();
    assert_eq!(rep.check("zero_order_sum").map(|c| c.value), Some(0.0));
    let (tris, edges, fl) = (he.triangles().to_vec(), edge_list(&he), face_lengths(&he, &l));
    // zero_order_sum is an identity of angle sums for a layout integrated from the form: it
    // fails when the layout does not come from the form. Planted: the conjugate form
    // re − i·im with the original layout.
    let im: Vec<f64> = gp.form_im.iter().map(|x| -x).collect();
    let c = verify::periods::zero_order_check(&tris, &edges, &gp.form_re, &im, &gp.sliced.triangles, &gp.uv, 0.0);
    assert!(!c.pass, "{c:?}");
    // the antiholomorphic form with its own (mirrored) layout satisfies the identity, but is
    // refused by the conformality check: every face reversed, |mu| > 1
    let uv: Vec<[f64; 2]> = gp.uv.iter().map(|p| [p[0], -p[1]]).collect();
    assert!(verify::periods::zero_order_check(&tris, &edges, &gp.form_re, &im, &gp.sliced.triangles, &uv, 0.0).pass);
    let mu = conformal::maps::periods::conformality_check(&gp.sliced.triangles, &fl, &uv, "mirrored", GLOBAL_CONFORMALITY_CONSTANT);
    assert!(!mu.pass && mu.value > 1.0, "{mu:?}");
    // the winding indices verify derives agree with the library's
    let idx = verify::periods::winding_indices(&tris, &edges, &gp.form_re, &gp.form_im).unwrap();
    for (v, (a, b)) in idx.iter().zip(&gp.vertex_index).enumerate() {
        assert_eq!(*a, Some(*b), "vertex {v}");
    }
}

#[test]
fn a_coarse_torus_fails_the_conjugation_check() {
    // a genuine input, not a tightened tolerance: 8 segments around the axis of the torus
    // R = 3, r = 1 are too coarse for the discrete conjugation to square to −1 within the
    // promised 0.05 (measured max |C² + I| = 7.8e-2); the map is still inspectable
    let (he, l) = setup(&generate::torus(3.0, 1.0, 8, 60).unwrap());
    let f = failure(torus_map(&he, &l, &HolomorphicParams::default()), "conjugation_squared_plus_identity");
    let c = f.report.check("conjugation_squared_plus_identity").unwrap();
    assert!(c.value > 0.05 && c.value < 0.2, "{c:?}");
    let map = f.result::<TorusMap>().expect("the torus map travels with the failure");
    assert!(map.tau[1] > 0.0);
    assert!(matches!(holomorphic_basis(&he, &l, &HolomorphicParams::default()), Err(MapError::CheckFailed(_))));
    let (map2, rep) = torus_map(&he, &l, &HolomorphicParams { policy: CheckPolicy::Lenient, ..Default::default() }).unwrap();
    lenient_ok(&rep, "conjugation_squared_plus_identity");
    assert_eq!(map2.tau, map.tau);
    // refined 4× around the axis it passes
    let (he, l) = setup(&generate::torus(3.0, 1.0, 32, 60).unwrap());
    assert!(torus_map(&he, &l, &HolomorphicParams::default()).is_ok());
}
