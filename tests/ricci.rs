//! Discrete Ricci flow (issue 5): hyperbolic uniformization of genus ≥ 2 meshes, flat metrics
//! on genus-1 meshes, quadratic convergence of Newton's method, uniqueness of the tangential
//! packing, exact reproduction of the input by the inversive-distance packing, typed errors
//! for non-admissible targets, genus-0 meshes to the sphere.
use conformal::hyperbolic::cosine_law::Geometry;
use conformal::mesh::generate;
use conformal::metric::EdgeLengths;
use conformal::ricci::circle_packing::{initial_packing, PackingScheme};
use conformal::ricci::flow::*;
use conformal::report::CheckPolicy;
use conformal::ricci::uniformize::{uniformize, UniformizeError, UniformizeParams};
use conformal::{HalfEdgeMesh, Mesh, VertexId};
use rand::{Rng, SeedableRng};
use std::f64::consts::PI;

fn load(name: &str) -> (Mesh, HalfEdgeMesh, EdgeLengths) {
    let p = format!(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/meshes/{}"), name);
    let m = conformal::mesh::io::read(std::path::Path::new(&p)).unwrap_or_else(|e| panic!("{name}: {e}"));
    let h = HalfEdgeMesh::new(&m).unwrap();
    let l = EdgeLengths::from_positions(&h, m.positions()).unwrap();
    (m, h, l)
}

fn built(m: Mesh) -> (Mesh, HalfEdgeMesh, EdgeLengths) {
    let h = HalfEdgeMesh::new(&m).unwrap();
    let l = EdgeLengths::from_positions(&h, m.positions()).unwrap();
    (m, h, l)
}

/// Lenient runs: the flow returns its result whatever its checks say, so the tests' own
/// `report.all_passed()` assertions can fail (with the default `Gate` a failed check would
/// already be an error). `flow_checks_fail_on_a_planted_defect` shows they do.
fn lenient() -> RicciParams {
    RicciParams { policy: CheckPolicy::Lenient, ..Default::default() }
}

fn hyperbolic() -> RicciParams {
    RicciParams { geometry: Geometry::Hyperbolic, ..lenient() }
}

fn lenient_uniformize() -> UniformizeParams {
    UniformizeParams { policy: CheckPolicy::Lenient, ..Default::default() }
}

fn closed_zero(h: &HalfEdgeMesh) -> Targets {
    Targets::uniform(h, 0.0, BoundaryTarget::GeodesicCurvature(0.0))
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |a, x| a.max(x.abs()))
}

/// Independent recomputation of the curvature of a hyperbolic or Euclidean metric with the
/// verify crate's formulas.
fn verify_curvature(h: &HalfEdgeMesh, r: &RicciResult) -> Vec<f64> {
    let fl: Vec<[f64; 3]> =
        (0..h.n_faces()).map(|f| r.lengths.face_lengths(h, conformal::FaceId::from_idx(f))).collect();
    let rep = verify::gauss_bonnet::gauss_bonnet(h.triangles(), &fl, r.geometry.curvature(), 1e-9);
    assert!(rep.invalid_faces.is_empty());
    rep.curvature
}

/// Quadratic convergence: every step that starts in the asymptotic regime (r_k < 1e-2) and
/// ends above the rounding floor satisfies r_{k+1} ≤ C r_k²; at least two such steps.
fn assert_quadratic(res: &[f64], c: f64) {
    let mut n = 0;
    for w in res.windows(2) {
        if w[0] < 1e-2 && w[1] > 1e-13 {
            assert!(w[1] <= c * w[0] * w[0], "not quadratic: {:e} -> {:e} (residuals {res:?})", w[0], w[1]);
            n += 1;
        }
    }
    assert!(n >= 2, "too few asymptotic steps to judge: {res:?}");
    // and the contraction ratios collapse
    let ratios: Vec<f64> = res.windows(2).map(|w| w[1] / w[0]).collect();
    let last = ratios.len() - 1;
    assert!(ratios[last] < 1e-3 && ratios[last - 1] < 0.1, "ratios {ratios:?}");
}

fn check_hyperbolic_closed(name: &str, h: &HalfEdgeMesh, l: &EdgeLengths, genus: usize) -> RicciResult {
    assert_eq!(h.genus(), Some(genus));
    let r = ricci_flow(h, l, &closed_zero(h), &hyperbolic()).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert!(r.report.all_passed(), "{name}: {:?}", r.report.checks);
    let kv = verify_curvature(h, &r);
    assert!(max_abs(&kv) < 1e-10, "{name}: max |K| = {:e}", max_abs(&kv));
    assert!(max_abs(&r.curvature) < 1e-10);
    let want = 4.0 * PI * (genus as f64 - 1.0);
    assert!((r.total_area - want).abs() < 1e-8, "{name}: area {} vs {want}", r.total_area);
    assert_eq!(r.report.residuals.len(), r.report.iterations + 1);
    assert!(r.report.iterations <= 12, "{name}: {} Newton steps", r.report.iterations);
    r
}

#[test]
fn eight_converges_to_hyperbolic_metric_quadratically() {
    let (_, h, l) = load("eight.off");
    let r = check_hyperbolic_closed("eight.off", &h, &l, 2);
    assert_quadratic(&r.report.residuals, 50.0);
    // the circle radii are hyperbolic (u < 0) and every final length is positive
    assert!(r.u.iter().all(|&u| u < 0.0));
    assert!(r.lengths.as_slice().iter().all(|&x| x > 0.0 && x.is_finite()));
    // the report times the parts of the Newton iterations, each once, finite and ≥ 0
    for part in ["newton_hessian", "newton_factor", "newton_solve", "line_search", "checks"] {
        let t: Vec<f64> = r.report.timings.iter().filter(|t| t.stage == part).map(|t| t.seconds).collect();
        assert!(t.len() == 1 && t[0].is_finite() && t[0] >= 0.0, "{part}: {t:?}");
    }
}

#[test]
fn eight_nf7k_converges_to_hyperbolic_metric() {
    let (_, h, l) = load("eight.nf7k.off");
    let r = check_hyperbolic_closed("eight.nf7k.off", &h, &l, 2);
    assert_quadratic(&r.report.residuals, 200.0);
}

#[test]
fn builtin_genus_3_converges_to_hyperbolic_metric() {
    let (_, h, l) = built(generate::genus_surface(3, 16).unwrap());
    let r = check_hyperbolic_closed("genus_surface(3, 16)", &h, &l, 3);
    assert_quadratic(&r.report.residuals, 200.0);
}

#[test]
fn hyperbolic_area_scaling_starts_closer_and_gives_the_same_curvature() {
    let (_, h, l) = load("eight.off");
    let p = RicciParams { initial_scale: InitialScale::MatchTargetArea, ..hyperbolic() };
    let r = ricci_flow(&h, &l, &closed_zero(&h), &p).unwrap();
    // the input was scaled so that its Euclidean area is 4π
    let areas = conformal::metric::angles::face_areas(&h, &l).unwrap();
    let a: f64 = areas.iter().sum();
    assert!((a * r.input_scale * r.input_scale - 4.0 * PI).abs() < 1e-9);
    assert!(max_abs(&r.curvature) < 1e-10 && (r.total_area - 4.0 * PI).abs() < 1e-8);
}

#[test]
fn genus_one_meshes_become_flat() {
    for name in ["torus.off", "knot.obj", "kitten.nf20k.off", "rocker-arm.obj"] {
        let (_, h, l) = load(name);
        assert_eq!(h.genus(), Some(1), "{name}");
        let r = ricci_flow(&h, &l, &closed_zero(&h), &lenient()).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(r.report.all_passed(), "{name}: {:?}", r.report.checks);
        let kv = verify_curvature(&h, &r);
        assert!(max_abs(&kv) < 1e-10, "{name}: max |K| = {:e}", max_abs(&kv));
        // Euclidean gauge: Σu keeps its initial value
        let p = initial_packing(Geometry::Euclidean, PackingScheme::InversiveDistance, &h, l.as_slice()).unwrap();
        let (s0, s1): (f64, f64) = (p.u.iter().sum(), r.u.iter().sum());
        assert!((s0 - s1).abs() <= 1e-9 * s0.abs().max(1.0), "{name}: sum u {s0} -> {s1}");
        assert!(r.report.iterations <= 12, "{name}: {} iterations", r.report.iterations);
    }
}

#[test]
fn inversive_distance_initial_metric_reproduces_input_lengths() {
    for (name, g) in [
        ("eight.off", Geometry::Hyperbolic),
        ("torus.off", Geometry::Euclidean),
        ("sphere.off", Geometry::Spherical),
        ("face.off", Geometry::Euclidean),
    ] {
        let (_, h, l) = load(name);
        let p = initial_packing(g, PackingScheme::InversiveDistance, &h, l.as_slice()).unwrap();
        // recompute the lengths of (u, η) through the flow's own evaluator
        let m = evaluate_packing(&h, g, &p.eta, &p.u).unwrap();
        let worst = m
            .lengths
            .as_slice()
            .iter()
            .zip(l.as_slice())
            .map(|(a, b)| ((a - b) / b).abs())
            .fold(0.0f64, f64::max);
        assert!(worst <= 1e-12, "{name} {g:?}: relative length error {worst:e}");
    }
    // and the flow reports the same, for the residual of its first iterate
    let (_, h, l) = load("eight.off");
    let r = ricci_flow(&h, &l, &closed_zero(&h), &hyperbolic()).unwrap();
    assert!(r.initial_length_error <= 1e-12);
}

#[test]
fn thurston_model_clamps_weights_and_still_uniformizes() {
    let (_, h, l) = load("eight.off");
    let p = RicciParams { model: PackingScheme::Thurston, ..hyperbolic() };
    let r = ricci_flow(&h, &l, &closed_zero(&h), &p).unwrap();
    assert!(r.eta.iter().all(|&e| (0.0..=1.0).contains(&e)));
    assert!(max_abs(&r.curvature) < 1e-10 && (r.total_area - 4.0 * PI).abs() < 1e-8);
    assert_eq!(r.model, PackingScheme::Thurston);
}

/// Tangential packings are purely combinatorial and the hyperbolic solution is unique: two
/// different starting radii, and even a different embedding of the same triangulation, end at
/// the same metric.
#[test]
fn tangential_packing_is_unique() {
    let (m, h, l) = load("eight.off");
    let p = RicciParams { model: PackingScheme::Tangential, ..hyperbolic() };
    let a = ricci_flow(&h, &l, &closed_zero(&h), &p).unwrap();
    assert!(a.eta.iter().all(|&e| e == 1.0));
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let u0: Vec<f64> = a.u.iter().map(|&u| u + rng.random_range(-0.3..0.3)).map(|u: f64| u.min(-1e-3)).collect();
    let b = ricci_flow_packing(&h, &a.eta, &u0, &closed_zero(&h), &p).unwrap();
    // a different geometry of the same combinatorics
    let pos: Vec<[f64; 3]> = m.positions().iter().map(|q| [q[0] * 1.7 + 0.1 * q[1], q[1] * 0.6, q[2] * 2.3]).collect();
    let l2 = EdgeLengths::from_positions(&h, &pos).unwrap();
    let c = ricci_flow(&h, &l2, &closed_zero(&h), &p).unwrap();
    for other in [&b, &c] {
        let worst = a
            .lengths
            .as_slice()
            .iter()
            .zip(other.lengths.as_slice())
            .map(|(x, y)| ((x - y) / x).abs())
            .fold(0.0f64, f64::max);
        assert!(worst < 1e-9, "tangential packings differ by {worst:e}");
    }
    // and the starting point really was different
    assert!(u0.iter().zip(&a.u).any(|(x, y)| (x - y).abs() > 0.1));
}

#[test]
fn tangential_flat_torus_is_unique_up_to_scale() {
    let (_, h, l) = load("torus.off");
    let p = RicciParams { model: PackingScheme::Tangential, ..Default::default() };
    let a = ricci_flow(&h, &l, &closed_zero(&h), &p).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let u0: Vec<f64> = a.u.iter().map(|&u| u + rng.random_range(-0.5..0.5)).collect();
    let b = ricci_flow_packing(&h, &a.eta, &u0, &closed_zero(&h), &p).unwrap();
    let mean = |u: &[f64]| u.iter().sum::<f64>() / u.len() as f64;
    let (ma, mb) = (mean(&a.u), mean(&b.u));
    let worst = a.u.iter().zip(&b.u).map(|(x, y)| ((x - ma) - (y - mb)).abs()).fold(0.0f64, f64::max);
    assert!(worst < 1e-9, "normalized conformal factors differ by {worst:e}");
}

#[test]
fn gradient_flow_and_newton_reach_the_same_metric() {
    let (_, h, l) = built(generate::genus_surface(2, 8).unwrap());
    let newton = ricci_flow(&h, &l, &closed_zero(&h), &hyperbolic()).unwrap();
    let p = RicciParams { method: Method::Gradient { step: 0.5 }, tol: 1e-9, max_iterations: 20000, ..hyperbolic() };
    let grad = ricci_flow(&h, &l, &closed_zero(&h), &p).unwrap();
    assert!(grad.report.iterations > 5 * newton.report.iterations, "gradient flow should be slow (linear)");
    assert_eq!(grad.report.algorithm, "ricci_flow_gradient_hyperbolic");
    let worst = newton.u.iter().zip(&grad.u).map(|(a, b)| (a - b).abs()).fold(0.0f64, f64::max);
    assert!(worst < 1e-6, "gradient and Newton differ by {worst:e}");
    // linear convergence: the mean contraction over the last 20 steps stays bounded away
    // from 0 (Newton's collapses)
    let res = &grad.report.residuals;
    let k = res.len() - 1;
    let rate = (res[k] / res[k - 20]).powf(1.0 / 20.0);
    assert!(rate > 0.5, "gradient flow contraction {rate} over the last 20 steps, {} iterations", grad.report.iterations);
}

#[test]
fn hyperbolic_geodesic_boundary() {
    let (_, h, l) = load("eight.hole.off");
    let chi = h.euler_characteristic() as f64;
    let r = ricci_flow(&h, &l, &closed_zero(&h), &hyperbolic()).unwrap();
    assert!(r.report.all_passed());
    // interior Gaussian and boundary geodesic curvature both vanish; area = −2πχ
    let kv = verify_curvature(&h, &r);
    assert!(max_abs(&kv) < 1e-10);
    assert!((r.total_area + 2.0 * PI * chi).abs() < 1e-8, "area {}", r.total_area);
    let bl = h.boundary_loop_vertices(0);
    assert!(bl.iter().all(|v| r.curvature[v.idx()].abs() < 1e-10));
}

#[test]
fn euclidean_free_boundary_keeps_boundary_factors() {
    let (_, h, l) = load("face.off");
    let t = Targets::uniform(&h, 0.0, BoundaryTarget::Free);
    let r = ricci_flow(&h, &l, &t, &RicciParams::default()).unwrap();
    let p = initial_packing(Geometry::Euclidean, PackingScheme::InversiveDistance, &h, l.as_slice()).unwrap();
    for v in 0..h.n_vertices() {
        if h.is_boundary_vertex(VertexId::from_idx(v)) {
            assert_eq!(r.u[v], p.u[v], "boundary vertex {v} moved");
        } else {
            assert!(r.curvature[v].abs() < 1e-10);
        }
    }
    // the boundary edges keep their input lengths (both end points fixed, same η)
    for e in 0..h.n_edges() {
        if h.is_boundary_edge(conformal::EdgeId::from_idx(e)) {
            let (a, b) = (r.lengths.as_slice()[e], l.as_slice()[e]);
            assert!(((a - b) / b).abs() < 1e-12);
        }
    }
}

#[test]
fn euclidean_disk_with_prescribed_boundary_curvature() {
    // geodesic curvature 2π/n at each of the n boundary vertices: Σ = 2π = 2πχ(disk)
    let (_, h, l) = built(generate::disk(6).unwrap());
    let lp = h.boundary_loop_vertices(0);
    let mut t = Targets::uniform(&h, 0.0, BoundaryTarget::GeodesicCurvature(0.0));
    for v in &lp {
        t.curvature[v.idx()] = 2.0 * PI / lp.len() as f64;
    }
    let r = ricci_flow(&h, &l, &t, &lenient()).unwrap();
    assert!(r.report.all_passed());
    for v in &lp {
        assert!((r.curvature[v.idx()] - 2.0 * PI / lp.len() as f64).abs() < 1e-10);
    }
}

#[test]
fn spherical_newton_on_a_cap_with_fixed_boundary() {
    // A small spherical disk: fixed boundary, interior targets 0 (a geodesic-triangle
    // patch of S² with flat cone angles) — Newton with the indefinite spherical Hessian (LU).
    let (m, h, _) = built(generate::disk(5).unwrap());
    let pos: Vec<[f64; 3]> = m.positions().iter().map(|p| [0.3 * p[0], 0.3 * p[1], 0.3 * p[2]]).collect();
    let l = EdgeLengths::from_positions(&h, &pos).unwrap();
    let t = Targets::uniform(&h, 0.0, BoundaryTarget::Free);
    let p = RicciParams { geometry: Geometry::Spherical, ..lenient() };
    let r = ricci_flow(&h, &l, &t, &p).unwrap();
    assert!(r.report.all_passed(), "{:?}", r.report.checks);
    assert_eq!(r.report.algorithm, "ricci_flow_newton_spherical");
    let interior: Vec<usize> = (0..h.n_vertices()).filter(|&v| !h.is_boundary_vertex(VertexId::from_idx(v))).collect();
    assert!(interior.iter().all(|&v| r.curvature[v].abs() < 1e-10));
    // S² Gauss–Bonnet with the free boundary: Σ K + Area = 2π
    let total: f64 = r.curvature.iter().sum::<f64>() + r.total_area;
    assert!((total - 2.0 * PI).abs() < 1e-9);
}

#[test]
fn non_admissible_targets_are_typed_errors() {
    let (_, h, l) = load("torus.off");
    // E²: Σ K̄ ≠ 2πχ = 0
    let mut t = closed_zero(&h);
    t.curvature[17] = 0.1;
    match ricci_flow(&h, &l, &t, &RicciParams::default()) {
        Err(RicciError::NotAdmissible { geometry: Geometry::Euclidean, chi: 0, .. }) => {}
        other => panic!("expected NotAdmissible, got {other:?}"),
    }
    // S² on a torus: the area 2πχ − ΣK̄ would be 0
    let p = RicciParams { geometry: Geometry::Spherical, ..Default::default() };
    assert!(matches!(ricci_flow(&h, &l, &closed_zero(&h), &p), Err(RicciError::NotAdmissible { .. })));
    // H² on a torus: area ΣK̄ − 2πχ = 0
    assert!(matches!(ricci_flow(&h, &l, &closed_zero(&h), &hyperbolic()), Err(RicciError::NotAdmissible { .. })));
    // H² genus 2 with K̄ = −1 everywhere: negative area
    let (_, h8, l8) = load("eight.off");
    let t = Targets::prescribed(vec![-1.0; h8.n_vertices()]);
    let e = ricci_flow(&h8, &l8, &t, &hyperbolic()).unwrap_err();
    assert!(matches!(e, RicciError::NotAdmissible { .. }), "{e}");
    assert!(e.to_string().contains("area"), "{e}");
    // a cone angle ≤ 0 is impossible
    let mut t = closed_zero(&h8);
    t.curvature[3] = 2.0 * PI;
    match ricci_flow(&h8, &l8, &t, &hyperbolic()) {
        Err(RicciError::TargetOutOfRange { vertex: 3, boundary: false, .. }) => {}
        other => panic!("expected TargetOutOfRange, got {other:?}"),
    }
    // NaN target
    let mut t = closed_zero(&h8);
    t.curvature[5] = f64::NAN;
    assert!(matches!(ricci_flow(&h8, &l8, &t, &hyperbolic()), Err(RicciError::NonFiniteTarget { vertex: 5, .. })));
    // wrong counts
    let t = Targets::prescribed(vec![0.0; 3]);
    assert!(matches!(ricci_flow(&h8, &l8, &t, &hyperbolic()), Err(RicciError::Count { .. })));
}

/// A target that satisfies Gauss–Bonnet but needs an angle sum of 2π + 40 at a vertex of
/// valence 6 (each corner angle is below π) has no metric: the energy is unbounded below and
/// the flow must end in a typed error with its report — never a "converged" answer.
#[test]
fn unreachable_target_is_an_error_not_a_wrong_answer() {
    let (_, h, l) = load("torus.off");
    let n = h.n_vertices();
    let mut t = closed_zero(&h);
    t.curvature[0] = -40.0;
    for v in 1..n {
        t.curvature[v] = 40.0 / (n - 1) as f64;
    }
    let p = RicciParams { max_iterations: 60, ..Default::default() };
    match ricci_flow(&h, &l, &t, &p) {
        Ok(r) => panic!("converged to an impossible target: residuals {:?}", r.report.residuals),
        Err(RicciError::NotConverged { report, residual, .. }) | Err(RicciError::LineSearch { report, residual, .. }) => {
            assert!(residual.is_finite() && residual > 1.0);
            assert!(report.residuals.iter().all(|r| r.is_finite()));
        }
        Err(RicciError::Degenerate { faces, vertices, report, .. }) => {
            assert!(!faces.is_empty() || !vertices.is_empty());
            assert!(report.residuals.iter().all(|r| r.is_finite()));
        }
        Err(e) => panic!("unexpected error {e}"),
    }
}

#[test]
fn invalid_inputs_are_typed_errors() {
    let (_, h, l) = load("eight.off");
    // a mesh with two components
    let m2 = {
        let a = generate::icosphere(1).unwrap();
        let mut pos = a.positions().to_vec();
        let mut tris = a.triangles().to_vec();
        let off = pos.len() as u32;
        pos.extend(a.positions().iter().map(|p| [p[0] + 3.0, p[1], p[2]]));
        tris.extend(a.triangles().iter().map(|t| [t[0] + off, t[1] + off, t[2] + off]));
        Mesh::new(pos, tris).unwrap()
    };
    let (_, h2, l2) = built(m2);
    let t = closed_zero(&h2);
    assert!(matches!(
        ricci_flow(&h2, &l2, &t, &RicciParams { geometry: Geometry::Spherical, ..Default::default() }),
        Err(RicciError::Disconnected { components: 2 })
    ));
    // bad parameters
    let p = RicciParams { tol: 0.0, ..hyperbolic() };
    assert!(matches!(ricci_flow(&h, &l, &closed_zero(&h), &p), Err(RicciError::InvalidParameter { name: "tol", .. })));
    // an H² packing with u ≥ 0 (infinite radius) is refused naming the vertex
    let p0 = initial_packing(Geometry::Hyperbolic, PackingScheme::InversiveDistance, &h, l.as_slice()).unwrap();
    let mut u = p0.u.clone();
    u[9] = 0.5;
    match ricci_flow_packing(&h, &p0.eta, &u, &closed_zero(&h), &hyperbolic()) {
        Err(RicciError::InvalidInitialMetric { detail }) => assert!(detail.contains('9'), "{detail}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn genus_zero_meshes_uniformize_to_the_sphere() {
    for name in ["sphere.off", "spot.obj"] {
        let (_, h, l) = load(name);
        let u = uniformize(&h, &l, &lenient_uniformize()).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(u.geometry, Geometry::Spherical);
        assert!(u.report.all_passed(), "{name}: {:?}", u.report.failed_checks());
        let r = &u.ricci;
        assert!(r.report.all_passed(), "{name}: {:?}", r.report.checks);
        assert!((r.total_area - 4.0 * PI).abs() < 1e-9, "{name}: area {}", r.total_area);
        assert!(max_abs(&r.curvature) < 1e-9, "{name}: max |K| {:e}", max_abs(&r.curvature));
        let s = u.sphere.as_ref().unwrap();
        // every circle centre on the unit sphere, no face flipped (checked exactly), and the
        // geodesic distances of the centres are the spherical packing lengths
        assert!(s.positions.iter().all(|p| ((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() - 1.0).abs() < 1e-14));
        let flips = verify::flips::sphere_flips(h.triangles(), &s.positions, verify::flips::ExpectedOrientation::CounterClockwise);
        assert_eq!(flips.flipped + flips.zero_area, 0, "{name}");
        assert!(s.layout_consistency < 1e-8, "{name}: {:e}", s.layout_consistency);
        // the same circle-packing weights as the flat disk stage (a discrete conformal map);
        // a fallback from the inversive-distance model is recorded in the report
        assert_eq!(r.eta.len(), h.n_edges());
        if r.model != PackingScheme::InversiveDistance {
            assert!(r.report.notes.iter().any(|n| n.contains("recomputed with")), "{name}: {:?}", r.report.notes);
        }
        // the Möbius normalization puts about half the vertices in each hemisphere
        let north = s.positions.iter().filter(|p| p[2] > 0.0).count() as f64 / h.n_vertices() as f64;
        assert!((0.3..0.7).contains(&north), "{name}: {north}");
    }
}

#[test]
fn uniformize_picks_the_geometry_by_topology() {
    for (name, g) in [
        ("torus.off", Geometry::Euclidean),
        ("eight.off", Geometry::Hyperbolic),
        ("eight.hole.off", Geometry::Hyperbolic),
        ("eight.open.off", Geometry::Hyperbolic),
        ("face.off", Geometry::Euclidean),
    ] {
        let (_, h, l) = load(name);
        let u = uniformize(&h, &l, &lenient_uniformize()).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(u.geometry, g, "{name}");
        // the verdict covers the flow, the layout and the deck group (nested stages)
        assert!(u.report.all_passed(), "{name}: {:?}", u.report.failed_checks());
        let stages: Vec<&str> = u.report.stages.iter().map(|s| s.algorithm.as_str()).collect();
        assert_eq!(stages[1..], ["layout", "deck_group"], "{name}");
        assert!(u.layout.is_some() && u.group.is_some());
        if g == Geometry::Hyperbolic {
            let want = -2.0 * PI * h.euler_characteristic() as f64;
            assert!((u.ricci.total_area - want).abs() < 1e-8, "{name}: {} vs {want}", u.ricci.total_area);
        }
    }
    // an annulus becomes a flat cylinder with geodesic boundaries
    let (_, h, l) = built(generate::annulus(1.0, 2.0, 4, 24).unwrap());
    let u = uniformize(&h, &l, &UniformizeParams::default()).unwrap();
    assert_eq!(u.geometry, Geometry::Euclidean);
    assert!(max_abs(&u.ricci.curvature) < 1e-10);
}

/// The assertions above can fail: a planted defect (one edge of a converged hyperbolic metric
/// lengthened by 1e-6) fails the independent curvature check, and a flow stopped at a loose
/// tolerance (1e-3) leaves a metric whose layout and deck group fail their checks — a lenient
/// `uniformize` reports it (`all_passed` false), the default one returns the error carrying
/// the report and the result.
#[test]
fn flow_checks_fail_on_a_planted_defect() {
    let (_, h, l) = load("eight.off");
    let r = ricci_flow(&h, &l, &closed_zero(&h), &hyperbolic()).unwrap();
    assert!(r.report.all_passed());
    let mut bad = r.lengths.as_slice().to_vec();
    bad[17] *= 1.0 + 1e-6;
    let fl: Vec<[f64; 3]> = (0..h.n_faces())
        .map(|f| {
            let e = h.face_edges(conformal::FaceId::from_idx(f));
            [bad[e[1].idx()], bad[e[2].idx()], bad[e[0].idx()]]
        })
        .collect();
    let active = vec![true; h.n_vertices()];
    let checks = final_checks(&h, Geometry::Hyperbolic, &fl, &vec![0.0; h.n_vertices()], &active, 1e-11);
    let ce = checks.iter().find(|c| c.name == "curvature_error").unwrap();
    assert!(!ce.pass && ce.value > 1e-8, "{ce:?}");
    // a loose flow tolerance: the flow's own checks pass, the layout's do not
    let loose = UniformizeParams { tol: 1e-3, ..lenient_uniformize() };
    let u = uniformize(&h, &l, &loose).unwrap();
    assert!(u.ricci.report.all_passed());
    assert!(!u.report.all_passed());
    let failed: Vec<&str> = u.report.failed_checks().iter().map(|c| c.name.as_str()).collect();
    assert!(failed.contains(&"layout_edge_length_mismatch") && failed.contains(&"layout_consistency"), "{failed:?}");
    match uniformize(&h, &l, &UniformizeParams { tol: 1e-3, ..Default::default() }) {
        Err(UniformizeError::CheckFailed(f)) => {
            assert!(f.failed().iter().any(|c| c.name == "layout_edge_length_mismatch"));
            let res = f.result::<conformal::ricci::uniformize::Uniformization>().expect("the result travels with the error");
            assert!(res.layout.is_some());
        }
        other => panic!("expected CheckFailed, got {:?}", other.map(|_| ())),
    }
}

/// `ricci::uniformize`'s probed flow (one Newton solver in two stages,
/// `ricci::flow::ricci_flow_probed`) against what it did before: the probe by `ricci_flow`
/// (5 iterations to 0.1 rad, lenient), then `ricci_flow_packing` from the probe's conformal
/// factors and weights with the rest of the iteration budget. The same iterates bit for bit
/// (conformal factors, radii, lengths, curvature, area, residuals) and the same checks; the
/// continuation from a start one ulp away (planted) gives other bits, so the comparison
/// resolves one ulp.
/// With the stale-factor solves (`stale_factor_solves`) the same holds: they start afresh in
/// each stage, and factorizations plus stale solves are the iterations.
#[test]
fn probed_flow_is_the_probe_then_its_continuation_bit_for_bit() {
    probed_flow_case(false);
    probed_flow_case(true);
}

fn probed_flow_case(stale: bool) {
    let (_, he, l) = built(generate::genus_surface(2, 14).unwrap());
    let up = UniformizeParams { with_layout: false, stale_factor_solves: stale, ..Default::default() };
    let u = uniformize(&he, &l, &up).unwrap();
    let p = &u.ricci;
    let params = RicciParams {
        geometry: Geometry::Hyperbolic,
        model: up.model,
        method: Method::Newton,
        tol: up.tol,
        max_iterations: up.max_iterations,
        line_search: up.line_search,
        initial_scale: InitialScale::MatchTargetArea,
        policy: CheckPolicy::Gate,
        stale_factor_solves: up.stale_factor_solves,
    };
    let probe = RicciParams { tol: 0.1, max_iterations: 5, policy: CheckPolicy::Lenient, ..params };
    let targets = closed_zero(&he);
    let q = ricci_flow(&he, &l, &targets, &probe).unwrap();
    let done = q.report.iterations;
    let r = ricci_flow_packing(&he, &q.eta, &q.u, &targets, &RicciParams { max_iterations: params.max_iterations - done, ..params }).unwrap();
    assert!(done >= 1 && r.report.iterations >= 2, "both stages iterate: {done} + {}", r.report.iterations);
    let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&p.u), bits(&r.u));
    assert_eq!(bits(&p.radii), bits(&r.radii));
    assert_eq!(bits(p.lengths.as_slice()), bits(r.lengths.as_slice()));
    assert_eq!(bits(&p.curvature), bits(&r.curvature));
    assert_eq!(p.total_area.to_bits(), r.total_area.to_bits());
    assert_eq!((p.input_scale.to_bits(), p.initial_length_error.to_bits()), (q.input_scale.to_bits(), q.initial_length_error.to_bits()));
    let mut res = q.report.residuals.clone();
    res.extend(r.report.residuals.iter().skip(1));
    assert_eq!(bits(&p.report.residuals), bits(&res));
    assert_eq!(p.report.iterations, done + r.report.iterations);
    let vals = |rep: &conformal::report::Report| rep.checks.iter().map(|c| (c.name.clone(), c.value.to_bits(), c.pass)).collect::<Vec<_>>();
    assert_eq!(vals(&p.report), vals(&r.report));
    assert!(p.report.all_passed());
    assert!(p.report.notes.iter().any(|n| n.starts_with(&format!("probe: {done} Newton iteration(s)"))), "{:?}", p.report.notes);
    // one symbolic analysis served every factorization of both stages
    let chol: Vec<&String> = p.report.notes.iter().filter(|n| n.starts_with("sparse Cholesky")).collect();
    assert_eq!(chol.len(), 1, "{chol:?}");
    let count = |what: &str| -> usize {
        let before = chol[0].split(what).next().unwrap_or("");
        before.trim_end().rsplit([' ', ';', ',']).next().and_then(|w| w.parse().ok()).unwrap_or(usize::MAX)
    };
    let (factored, stale_solved) = (count(" numeric factorizations"), count(" Newton systems solved"));
    assert_eq!(factored + stale_solved, p.report.iterations, "{chol:?}");
    assert_eq!(stale_solved > 0, stale, "{chol:?}");
    let measured = p.report.measurements.iter().find(|m| m.name == "newton_stale_factor_solves").map(|m| m.value);
    assert_eq!(measured, stale.then_some(stale_solved as f64), "{:?}", p.report.measurements);
    // planted: the continuation from the probe's factors with one of them an ulp off
    let mut u1 = q.u.clone();
    u1[0] = f64::from_bits(u1[0].to_bits() + 1);
    let r1 = ricci_flow_packing(&he, &q.eta, &u1, &targets, &params).unwrap();
    assert_ne!(bits(&r1.u), bits(&p.u));
}
