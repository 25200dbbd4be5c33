//! Cross-checks between independent routes (issue 5 "must show"):
//! * genus 1: the flat metric of the Ricci flow, laid out, gives a deck lattice whose τ agrees
//!   within 1e-3 with the τ of the holomorphic 1-form (§3.4, quadratic elements) of the same mesh;
//! * genus ≥ 2: the hyperbolic metric's Fuchsian generators are all certified hyperbolic and
//!   satisfy the surface relation to 1e-8, on eight.off, eight.nf7k.off and a built-in genus-3
//!   surface, with the layout rooted at `tree_cotree::central_root` (as `conformal uniformize`
//!   does) so that the tree–cotree loops, and hence the generators, stay short.
use conformal::maps::holomorphic::{torus_map, HolomorphicParams};
use conformal::maps::period_matrix::{period_matrix, ElementOrder, PeriodMatrixParams};
use conformal::mesh::halfedge::HalfEdgeMesh;
use conformal::mesh::{generate, io, Mesh};
use conformal::metric::lengths::EdgeLengths;
use conformal::ricci::fuchsian::{deck_group, FuchsianParams};
use conformal::ricci::layout::{layout, LayoutParams};
use conformal::ricci::uniformize::{uniformize, UniformizeParams};
use std::path::PathBuf;

fn load(name: &str) -> Mesh {
    let p = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/meshes")).join(name);
    io::read(&p).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn group_of(name: &str, mesh: &Mesh) -> (conformal::ricci::fuchsian::DeckGroup, HalfEdgeMesh, EdgeLengths) {
    let he = HalfEdgeMesh::new(mesh).unwrap_or_else(|e| panic!("{name}: {e}"));
    let l = EdgeLengths::from_positions(&he, mesh.positions()).unwrap();
    let uni = uniformize(&he, &l, &UniformizeParams::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
    let (lay, _) = layout(&he, uni.ricci.lengths.as_slice(), uni.geometry, &LayoutParams { root: Some(conformal::topology::tree_cotree::central_root(&he)), ..Default::default() })
        .unwrap_or_else(|e| panic!("{name}: layout {e}"));
    let (grp, _) = deck_group(&lay, &FuchsianParams::default()).unwrap_or_else(|e| panic!("{name}: group {e}"));
    (grp, he, l)
}

/// `|τ₁ − τ₂| / |τ₂|`.
fn tau_gap(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt() / (b[0].powi(2) + b[1].powi(2)).sqrt()
}

/// Issue 5: the flat metric of the Ricci flow (inversive distance, laid out, deck lattice) has
/// the τ of the holomorphic 1-form of the same mesh within 1e-3 (relative). The holomorphic
/// form is computed with quadratic elements (`maps::period_matrix`, the Eq. 3.14–3.15
/// construction with a P2 exact part); the linear-element τ (the cotangent one of
/// `holomorphic::torus_map`, reproduced by `period_matrix` with `ElementOrder::Linear`) carries a
/// larger discretization error (gaps 1.1e-3..5.3e-3 here; see
/// `quadratic_tau_is_closer_to_the_refinement_limit`).
#[test]
fn flat_tau_agrees_with_holomorphic_tau() {
    // README (known limitations): the P2 τ is within 3.8e-4, 8.0e-4, 2.5e-4, 2.3e-5 of the
    // Ricci-flow τ, the P1 (torus_map) τ within 1.1e-3, 5.3e-3, 1.6e-3, 7.9e-4; each gap is
    // asserted at most 2× its published figure. Measure all four first, then assert.
    let cases = [
        ("torus.off", 3.8e-4, 1.1e-3),
        ("knot.obj", 8.0e-4, 5.3e-3),
        ("kitten.nf20k.off", 2.5e-4, 1.6e-3),
        ("rocker-arm.obj", 2.3e-5, 7.9e-4),
    ];
    let mut rows = Vec::new();
    for (name, p2_gap, p1_gap) in cases {
        let mesh = load(name);
        let (grp, he, l) = group_of(name, &mesh);
        let tau = grp.tau.expect("genus 1 has τ");
        // gated: Ok only when solve residual, intersection form, Gram and reduction checks passed
        let (p2, _) = period_matrix(&he, &l, &PeriodMatrixParams::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
        let (p1, _) = period_matrix(&he, &l, &PeriodMatrixParams { order: ElementOrder::Linear, ..Default::default() }).unwrap();
        let (tm, _) = torus_map(&he, &l, &HolomorphicParams::default()).unwrap();
        let (t2, t1) = (p2.tau.expect("genus 1"), p1.tau.expect("genus 1"));
        // the linear-element period matrix is the cotangent construction of torus_map
        assert!(tau_gap(t1, tm.tau) < 1e-9, "{name}: P1 period matrix τ {t1:?} vs torus_map τ {:?}", tm.tau);
        let (rel, rel1) = (tau_gap(tau, t2), tau_gap(tau, t1));
        eprintln!("{name}: ricci τ {tau:?} holomorphic τ (P2) {t2:?} rel {rel:.2e}; (P1) {t1:?} rel {rel1:.2e}");
        rows.push((name, tau, t2, rel, p2_gap, rel1, p1_gap));
    }
    for (name, tau, th, rel, p2_gap, rel1, p1_gap) in rows {
        assert!(rel < 1e-3, "{name}: Ricci τ {tau:?} vs holomorphic τ {th:?} (relative {rel:e})");
        assert!(rel <= 2.0 * p2_gap, "{name}: Ricci vs P2 gap {rel:.2e} > 2 × README figure {p2_gap:e}");
        assert!(rel1 <= 2.0 * p1_gap, "{name}: Ricci vs P1 gap {rel1:.2e} > 2 × README figure {p1_gap:e}");
        // planted defect: the P1 τ in place of the P2 one fails the P2 bound
        assert!(rel1 > 2.0 * p2_gap, "{name}: the P2 bound {p2_gap:e} cannot tell P1 ({rel1:e}) from P2");
    }
}

/// The refinement limit of the *same* polyhedral surface (midpoint subdivision changes no
/// triangle's shape) is what both discretizations approximate: on torus.off and knot.obj the
/// quadratic-element τ of the input mesh is several times closer to the P2 τ of the twice
/// subdivided mesh than the linear-element τ is, and the Ricci-flow τ is closer than P1 too.
#[test]
fn quadratic_tau_is_closer_to_the_refinement_limit() {
    // README: P2 τ lies 3.9e-6 (torus.off) and 4.2e-5 (knot.obj) from the refinement limit,
    // P1 1.45e-3 and 5.8e-3: each asserted at most 2× the published figure
    for (name, p2_fig, p1_fig) in [("torus.off", 3.9e-6, 1.45e-3), ("knot.obj", 4.2e-5, 5.8e-3)] {
        let mesh = load(name);
        let tau_of = |m: &Mesh, order: ElementOrder| {
            let he = HalfEdgeMesh::new(m).unwrap();
            let l = EdgeLengths::from_positions(&he, m.positions()).unwrap();
            period_matrix(&he, &l, &PeriodMatrixParams { order, ..Default::default() }).unwrap().0.tau.unwrap()
        };
        let fine = midpoint_subdivide(&midpoint_subdivide(&mesh));
        let limit = tau_of(&fine, ElementOrder::Quadratic);
        let (e1, e2) = (tau_gap(tau_of(&mesh, ElementOrder::Linear), limit), tau_gap(tau_of(&mesh, ElementOrder::Quadratic), limit));
        let er = tau_gap(group_of(name, &mesh).0.tau.unwrap(), limit);
        eprintln!("{name}: distance to the refined P2 τ {limit:?}: P1 {e1:.2e}, P2 {e2:.2e}, Ricci {er:.2e}");
        assert!(e2 <= 2.0 * p2_fig, "{name}: P2 distance {e2:.2e} > 2 × README figure {p2_fig:e}");
        assert!(e1 <= 2.0 * p1_fig, "{name}: P1 distance {e1:.2e} > 2 × README figure {p1_fig:e}");
        // planted defect: the P1 τ in place of the P2 one fails the P2 bound
        assert!(e1 > 2.0 * p2_fig, "{name}: the P2 bound {p2_fig:e} cannot tell P1 ({e1:e}) from P2");
        assert!(e2 < e1 / 4.0, "{name}: P2 error {e2:e} not well below P1 error {e1:e}");
        assert!(er < e1, "{name}: Ricci error {er:e} vs P1 error {e1:e}");
    }
}

fn midpoint_subdivide(mesh: &Mesh) -> Mesh {
    generate::midpoint_subdivide(mesh).unwrap()
}

#[test]
fn fuchsian_relation_and_hyperbolic_generators() {
    let cases: Vec<(&str, Mesh, usize)> = vec![
        ("eight.off", load("eight.off"), 2),
        ("eight.nf7k.off", load("eight.nf7k.off"), 2),
        ("genus_surface(2, 8)", generate::genus_surface(2, 8).unwrap(), 2),
        ("genus_surface(3, 8)", generate::genus_surface(3, 8).unwrap(), 3),
        ("genus_surface(3, 16)", generate::genus_surface(3, 16).unwrap(), 3),
    ];
    for (name, mesh, g) in cases {
        let (grp, uni_area, uni_err) = {
            let he = HalfEdgeMesh::new(&mesh).unwrap();
            let l = EdgeLengths::from_positions(&he, mesh.positions()).unwrap();
            let uni = uniformize(&he, &l, &UniformizeParams::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
            let err = uni.ricci.report.residuals.last().copied().unwrap_or(f64::INFINITY);
            (group_of(name, &mesh).0, uni.ricci.total_area, err)
        };
        let want = 4.0 * std::f64::consts::PI * (g as f64 - 1.0);
        assert!((uni_area - want).abs() < 1e-8, "{name}: area {uni_area} vs 4π(g−1) = {want}");
        assert!(uni_err < 1e-10, "{name}: max curvature error {uni_err:e}");
        assert_eq!(grp.generators.len(), 2 * g, "{name}");
        for gen in &grp.generators {
            assert_eq!(gen.kind, conformal::hyperbolic::MobiusKind::Hyperbolic, "{name}: {:?}", gen.trace);
            assert!(gen.trace.abs() > 2.0);
        }
        let backward = grp.relation_residual / grp.relation_condition;
        eprintln!(
            "{name}: relation residual {:.2e} (condition {:.2e}, relative backward error {backward:.2e}), layout consistency {:.2e}, traces {:?}",
            grp.relation_residual,
            grp.relation_condition,
            grp.layout_consistency,
            grp.generators.iter().map(|g| g.trace).collect::<Vec<_>>()
        );
        // the relation holds to a few ulps of the generators (a wrong word or generator gives
        // O(1) / condition; the pre-fix genus-3 group had 4.8e-9)
        assert!(backward < 1e-13, "{name}: relative backward error {backward:e}");
        assert!(grp.relation_residual < 1e-8, "{name}: relation residual {:e}", grp.relation_residual);
    }
}

/// Convergence study behind `flat_tau_agrees_with_holomorphic_tau`: on the torus of
/// revolution `R = 1, r = 0.25` (continuum modulus `τ = i√15`) both discrete routes — the
/// inversive-distance Ricci flow's flat metric laid out (deck lattice) and the holomorphic
/// 1-form of the cotangent Laplacian — approach `i√15` under refinement, and so does their gap:
/// the gap at a given mesh is discretization error of two different discrete conformal
/// structures, not a disagreement in the limit.
#[test]
fn torus_tau_gap_shrinks_under_refinement() {
    let exact = 15f64.sqrt();
    let mut rows = Vec::new();
    for m in [8usize, 16, 32] {
        let mesh = generate::torus(1.0, 0.25, 4 * m, m).unwrap();
        let name = format!("torus(1, 0.25, {}, {m})", 4 * m);
        let (grp, he, l) = group_of(&name, &mesh);
        let tau = grp.tau.expect("genus 1 has τ");
        let (tm, _) = torus_map(&he, &l, &HolomorphicParams::default()).unwrap();
        let (er, eh) = (tau_gap(tau, [0.0, exact]), tau_gap(tm.tau, [0.0, exact]));
        let gap = tau_gap(tau, tm.tau);
        eprintln!("{name}: ricci τ {tau:?} (err {er:.3e}) holomorphic τ {:?} (err {eh:.3e}) gap {gap:.3e}", tm.tau);
        rows.push((er, eh, gap));
    }
    for w in rows.windows(2) {
        let ((er0, eh0, g0), (er1, eh1, g1)) = (w[0], w[1]);
        // O(h²): h halves between rows, so the measured order log2(e0/e1) must be >= 1.8
        for (what, e0, e1) in [("Ricci-flow τ error", er0, er1), ("holomorphic τ error", eh0, eh1), ("τ gap", g0, g1)] {
            let p = (e0 / e1).log2();
            assert!(p >= 1.8, "{what}: order {p:.3} < 1.8 ({e0:e} -> {e1:e})");
        }
    }
}
