//! The Ricci flow's line search after an inadmissible trial with `ricci::flow::LineSearch::
//! step_from_faces` (off by default, on in the landmarked registration's cut surfaces): the
//! next trial is 0.9 × the largest step at which the faces that failed the certified triangle
//! inequality are admissible (a bisection by the same test), not half the step. Cut surfaces
//! with slits gain from it: their first Newton steps are cut by a few faces near the slit
//! ends, often well above one half.
mod support_register;
use conformal::report::Report;
use conformal::ricci::flow::LineSearch;
use conformal::ricci::uniformize::{uniformize, UniformizeParams};

/// The Ricci flow reports among `r` and its stages.
fn flow_reports(r: &Report) -> Vec<&Report> {
    let mut out: Vec<&Report> = if r.algorithm.starts_with("ricci_flow") { vec![r] } else { vec![] };
    out.extend(r.stages.iter().flat_map(flow_reports));
    out
}

/// The step lengths of the flows' notes "iteration i: step length s after k rejected trial(s)".
fn cut_steps(r: &Report) -> Vec<f64> {
    flow_reports(r)
        .iter()
        .flat_map(|f| &f.notes)
        .filter_map(|n| n.split("step length ").nth(1).and_then(|s| s.split(' ').next()).and_then(|s| s.parse().ok()))
        .collect()
}

fn iterations(r: &Report) -> usize {
    flow_reports(r).iter().map(|f| f.iterations).sum()
}

/// The generated face.off pair's source cut along its 3 slits, uniformized with geodesic
/// boundary (the landmarked registration's source metric), once with the step from the
/// failing faces and once halving. Both pass every check and reach the same metric (the
/// flow's minimiser is unique). Halving cuts two steps to ½ and takes 7 Newton iterations;
/// the faces' limit cuts one, to a length no halving gives and longer than ½, and takes 5.
#[test]
fn a_step_cut_by_a_few_faces_goes_to_their_admissible_limit() {
    let (cut, l) = face_cut(0);
    let halving = UniformizeParams { with_layout: false, ..Default::default() };
    assert!(!halving.line_search.step_from_faces, "the default halves");
    let faces = UniformizeParams { line_search: LineSearch { step_from_faces: true, ..halving.line_search }, ..halving };
    let a = uniformize(&cut.mesh, &l, &faces).unwrap();
    let b = uniformize(&cut.mesh, &l, &halving).unwrap();
    assert!(a.report.all_passed() && b.report.all_passed());
    let (sa, sb) = (cut_steps(&a.report), cut_steps(&b.report));
    let (ia, ib) = (iterations(&a.report), iterations(&b.report));
    eprintln!("face.off cut: cut steps with the faces' limit {sa:?} ({ia} iterations), halving {sb:?} ({ib} iterations)");
    assert!(!sb.is_empty(), "the premise: the cut surface's first steps are cut");
    assert!(sb.iter().all(|s| s.log2().fract() == 0.0), "halving gives powers of 1/2: {sb:?}");
    assert!(!sa.is_empty() && sa.iter().all(|s| s.log2().fract() != 0.0), "a cut step is not at the faces' limit: {sa:?}");
    assert!(sa[0] > sb[0], "the first cut step {} is not longer than halving's {}", sa[0], sb[0]);
    assert!(ia < ib, "{ia} iterations with the faces' limit, {ib} halving");
    let worst = a.ricci.lengths.as_slice().iter().zip(b.ricci.lengths.as_slice()).map(|(x, y)| (x - y).abs() / y).fold(0.0f64, f64::max);
    assert!(worst < 1e-9, "the two runs' hyperbolic lengths differ by {worst:e} relative");
}

/// The generated face.off pair's source (`registration::synthetic::landmarked_pair`, 3 slits),
/// ears trimmed and cut along its landmarks, with its Euclidean lengths.
fn face_cut(subdivisions: usize) -> (conformal::topology::landmark_cut::LandmarkCut, conformal::metric::EdgeLengths) {
    use conformal::topology::landmark_cut::{cut_along_landmarks, trim_boundary_ears};
    let base = (0..subdivisions).fold(support_register::read("../shared/meshes/face.off"), |m, _| conformal::mesh::generate::midpoint_subdivide(&m).unwrap());
    let pair = conformal::registration::synthetic::landmarked_pair(&base, &Default::default()).unwrap();
    let trim = trim_boundary_ears(&pair.source).unwrap();
    let lm = trim.landmarks_to_trimmed(&pair.landmarks_src).unwrap();
    let h = conformal::HalfEdgeMesh::new(&trim.mesh).unwrap();
    let cut = cut_along_landmarks(&h, &lm).unwrap();
    let l0 = conformal::metric::EdgeLengths::from_positions(&h, trim.mesh.positions()).unwrap();
    let l = cut.lengths(&l0).unwrap();
    (cut, l)
}
