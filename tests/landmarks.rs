//! Landmark curves (§4.4.1): the file format and its typed errors, cutting along landmarks,
//! and the hyperbolic metric with geodesic boundary of the cut surface.
use std::collections::HashSet;
use std::f64::consts::PI;

use conformal::mesh::generate;
use conformal::metric::EdgeLengths;
use conformal::report::{Check, CheckPolicy};
use conformal::topology::landmark_cut::{
    cut_along_landmarks, cut_checks, trim_boundary_ears, verify_cut, verify_hyperbolic_metric, hyperbolic_checks, hyperbolic_metric, hyperbolic_metric_of_piece,
    HyperbolicMetricParams, LandmarkCutError, Side,
};
use conformal::topology::landmarks::{
    arc_length_correspondence, format_landmarks, pair_landmarks, parse_landmark_bytes, parse_landmarks, read_landmarks,
    write_landmarks, Landmark, LandmarkError, LandmarkKind,
};
use conformal::{HalfEdgeMesh, Mesh, VertexId};

fn load(path: &str) -> (Mesh, HalfEdgeMesh) {
    let m = conformal::mesh::io::read(std::path::Path::new(path)).unwrap();
    let he = HalfEdgeMesh::new(&m).unwrap();
    (m, he)
}

/// face.off with its boundary ears (boundary vertices in one face) trimmed: the disk the
/// hyperbolic metric with geodesic boundary exists on.
fn face_trimmed() -> (Mesh, HalfEdgeMesh) {
    let (m, he) = load("../shared/meshes/face.off");
    let t = trim_boundary_ears(&m).unwrap();
    assert!(!t.removed_faces.is_empty(), "face.off has ears");
    let the = HalfEdgeMesh::new(&t.mesh).unwrap();
    assert_eq!((the.euler_characteristic(), the.boundary_loops().len()), (he.euler_characteristic(), 1));
    assert!((0..the.n_vertices()).all(|v| {
        let v = VertexId::from_idx(v);
        !the.is_boundary_vertex(v) || the.outgoing(v).count() > 1
    }));
    for (f, tri) in t.mesh.triangles().iter().enumerate() {
        let orig = m.triangles()[t.faces[f].idx()];
        assert_eq!(tri.map(|v| t.to_original[v as usize].0), orig);
    }
    (t.mesh, the)
}

fn ico(k: u32) -> (Mesh, HalfEdgeMesh) {
    let m = generate::icosphere(k).unwrap();
    let he = HalfEdgeMesh::new(&m).unwrap();
    (m, he)
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Vertices at graph distance ≥ 2 from the boundary and from `blocked`.
fn deep(he: &HalfEdgeMesh, v: usize, blocked: &HashSet<usize>) -> bool {
    let vid = VertexId::from_idx(v);
    !he.is_boundary_vertex(vid)
        && !blocked.contains(&v)
        && he.neighbors(vid).iter().all(|n| !he.is_boundary_vertex(*n) && !blocked.contains(&n.idx()))
}

/// `count` slits of `steps` edges each ([`conformal::topology::landmarks::spread_slits`]) as
/// landmark-file text.
fn spread_slits(m: &Mesh, he: &HalfEdgeMesh, count: usize, steps: usize) -> String {
    let lms = conformal::topology::landmarks::spread_slits(he, m.positions(), count, steps).expect("room for the slits");
    format!("# generated slits\n{}", conformal::topology::landmarks::format_landmarks(&lms).expect("writable names"))
}

/// The neighbours of `v` in order: a closed loop around its fan (separating).
fn link_loop(he: &HalfEdgeMesh, v: usize) -> Vec<usize> {
    he.neighbors(VertexId::from_idx(v)).iter().map(|n| n.idx()).collect()
}

fn join(vs: &[usize]) -> String {
    vs.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(" ")
}

// ---------------------------------------------------------------------------------------------
// format

#[test]
fn round_trip_through_text_and_file() {
    let (_, he) = ico(2);
    let ring = link_loop(&he, 0);
    let far = link_loop(&he, 100);
    let text = format!(
        "# landmarks\n\nname=ring loop {} {}   # closing vertex repeated\n  slit {}\nloop {}\n",
        join(&ring),
        ring[0],
        join(&link_loop(&he, 50)[..4]),
        join(&far)
    );
    let a = parse_landmarks(&text, &he).unwrap();
    assert_eq!(a.len(), 3);
    assert_eq!(a[0].name.as_deref(), Some("ring"));
    assert_eq!(a[0].kind, LandmarkKind::Loop);
    assert_eq!(a[0].vertices.len(), ring.len(), "the repeated closing vertex is dropped");
    assert_eq!((a[0].line, a[1].line, a[2].line), (3, 4, 5));
    assert_eq!(a[1].kind, LandmarkKind::Slit);
    let out = format_landmarks(&a).unwrap();
    let b = parse_landmarks(&out, &he).unwrap();
    let strip = |v: &[Landmark]| v.iter().map(|l| (l.name.clone(), l.kind, l.vertices.clone())).collect::<Vec<_>>();
    assert_eq!(strip(&a), strip(&b));
    assert_eq!(format_landmarks(&b).unwrap(), out, "writing is a fixed point");
    let dir = std::env::temp_dir().join(format!("landmarks-rt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("l.txt");
    write_landmarks(&p, &a).unwrap();
    assert_eq!(strip(&read_landmarks(&p, &he).unwrap()), strip(&a));
    // a name the format cannot carry is refused by the writer, naming its output line
    let mut bad = a.clone();
    bad[1].name = Some("two words".into());
    assert!(matches!(format_landmarks(&bad), Err(LandmarkError::Syntax { line: 2, .. })));
}

/// Every error variant from a bad file, each naming the line of the offending curve (the
/// bad curve is on line 3, after a comment and a good curve).
#[test]
fn every_error_variant_names_its_line() {
    let (_, he) = ico(2);
    let good = format!("slit {}", join(&link_loop(&he, 0)[..3]));
    let other = link_loop(&he, 100);
    let (a, b) = (other[0], other[1]);
    let nonadj = {
        // two vertices of `other` that are not joined by an edge
        let (c, d) = (other[2], other[3]);
        let nb: Vec<usize> = link_loop(&he, d);
        let far = other.iter().copied().find(|&x| x != c && x != d && !nb.contains(&x)).unwrap();
        (c, d, far)
    };
    let cases: Vec<(String, fn(&LandmarkError) -> bool)> = vec![
        ("sling 1 2 3".into(), |e| matches!(e, LandmarkError::Syntax { .. })),
        (format!("slit {a} x {b}"), |e| matches!(e, LandmarkError::Syntax { .. })),
        (format!("slit {a} name=n {b}"), |e| matches!(e, LandmarkError::Syntax { .. })),
        (format!("slit name=n {a} {b}"), |e| matches!(e, LandmarkError::Syntax { .. })),
        ("name= slit 1 2 3".into(), |e| matches!(e, LandmarkError::Syntax { .. })),
        ("name=alone".into(), |e| matches!(e, LandmarkError::Syntax { .. })),
        (format!("slit {a} -1 {b}"), |e| matches!(e, LandmarkError::Syntax { .. })),
        (format!("slit {a} {b} 162"), |e| matches!(e, LandmarkError::VertexOutOfRange { vertex: 162, n_vertices: 162, .. })),
        (format!("slit {a} {b} 99999999999999999999999"), |e| matches!(e, LandmarkError::Syntax { .. })),
        (format!("slit {} {} {}", nonadj.0, nonadj.1, nonadj.2), |e| matches!(e, LandmarkError::NotAnEdge { position: 1, .. })),
        (format!("slit {a} {b} {a}"), |e| matches!(e, LandmarkError::TooShort { got: 2, .. })),
        (format!("slit {}", join(&[other[0], other[1], other[2], other[1]])), |e| matches!(e, LandmarkError::SelfCrossing { first: 1, second: 3, .. })),
        (format!("slit {a} {b}"), |e| matches!(e, LandmarkError::TooShort { got: 2, need: 3, kind: LandmarkKind::Slit, .. })),
        (format!("loop {a} {b} {a}"), |e| matches!(e, LandmarkError::TooShort { got: 2, kind: LandmarkKind::Loop, .. })),
        // shares a vertex with the good curve of line 2
        (format!("slit {}", join(&link_loop(&he, 0)[2..5])), |e| matches!(e, LandmarkError::Crossing { other_line: 2, .. })),
    ];
    for (bad, want) in cases {
        let text = format!("# header\n{good}\n{bad}\n");
        let err = parse_landmarks(&text, &he).expect_err(&bad);
        assert!(want(&err), "{bad}: got {err:?}");
        assert!(err.to_string().starts_with("line 3:"), "{bad}: {err}");
    }
    // duplicate names: the second use names both lines
    let text = format!("name=x {good}\nname=x slit {}\n", join(&other[..3]));
    assert!(matches!(parse_landmarks(&text, &he), Err(LandmarkError::DuplicateName { line: 2, first_line: 1, .. })));
    // a curve on the existing boundary of a disk
    let (_, face) = load("../shared/meshes/face.off");
    let bl = face.boundary_loop_vertices(0);
    let text = format!("\nslit {} {} {}\n", bl[0], bl[1], bl[2]);
    let e = parse_landmarks(&text, &face).unwrap_err();
    assert!(matches!(e, LandmarkError::OnBoundary { line: 2, .. }), "{e:?}");
    // not UTF-8 on line 2; a missing file
    let e = parse_landmark_bytes(b"# ok\nslit 1 \xff 2\n", &he).unwrap_err();
    assert!(matches!(e, LandmarkError::Syntax { line: 2, .. }), "{e:?}");
    assert!(matches!(read_landmarks(std::path::Path::new("/nonexistent/l.txt"), &he), Err(LandmarkError::Io { .. })));
}

/// Planted defects for the reader: each rejected file differs from an accepted one only in
/// the property its check tests, so a reader that skipped that check would accept it; and
/// landmarks built in code (bypassing the reader) are validated again by the cut.
#[test]
fn reader_checks_are_what_rejects() {
    let (_, he) = ico(2);
    let ring = link_loop(&he, 7);
    // edge check: the ring in order is a loop; swapping two vertices breaks one adjacency
    let ok = format!("loop {}", join(&ring));
    assert!(parse_landmarks(&ok, &he).is_ok());
    let mut swapped = ring.clone();
    swapped.swap(1, 3);
    let e = parse_landmarks(&format!("loop {}", join(&swapped)), &he).unwrap_err();
    assert!(matches!(e, LandmarkError::NotAnEdge { line: 1, .. }), "{e:?}");
    // crossing check: the same two curves are accepted one vertex apart
    let other = link_loop(&he, 90);
    assert!(parse_landmarks(&format!("{ok}\nslit {}", join(&other[..3])), &he).is_ok());
    let shared = [other[0], other[1], ring[0]];
    assert!(matches!(parse_landmarks(&format!("{ok}\nslit {}", join(&shared)), &he), Err(LandmarkError::NotAnEdge { .. }) | Err(LandmarkError::Crossing { .. })));
    // code-built landmarks skip the reader: the cut re-validates
    let lm = Landmark { name: None, kind: LandmarkKind::Loop, vertices: swapped.iter().map(|&v| VertexId::from_idx(v)).collect(), line: 0 };
    assert!(matches!(cut_along_landmarks(&he, &[lm]), Err(LandmarkCutError::Landmark(LandmarkError::NotAnEdge { .. }))));
}

// ---------------------------------------------------------------------------------------------
// cut

fn check_passes(cs: &[Check], name: &str) -> bool {
    cs.iter().find(|c| c.name == name).unwrap_or_else(|| panic!("no check {name}")).pass
}

/// The sides of every landmark glue back: left[i] and right[i] are the two sides of the
/// same original edge, tail to head, and each side's vertex copies map to the curve.
fn assert_gluing(cut: &conformal::topology::landmark_cut::LandmarkCut, he: &HalfEdgeMesh, lms: &[Landmark]) {
    let m = &cut.mesh;
    for (s, lm) in cut.landmarks.iter().zip(lms) {
        assert_eq!(s.left.len(), lm.n_edges());
        for i in 0..s.left.len() {
            let (l, r) = (s.left[i], s.right[i]);
            assert!(m.is_boundary_halfedge(m.twin(l)) && m.is_boundary_halfedge(m.twin(r)));
            assert_eq!(cut.edge_to_original[m.edge(l).idx()], cut.edge_to_original[m.edge(r).idx()]);
            assert_eq!(cut.to_original[m.tail(l).idx()], cut.to_original[m.head(r).idx()]);
            assert_eq!(cut.to_original[m.head(l).idx()], cut.to_original[m.tail(r).idx()]);
            assert_eq!(cut.to_original[m.tail(l).idx()], lm.vertices[i]);
            assert_eq!(he.tail(l), lm.vertices[i], "left[i] is the original half-edge v_i -> v_i+1");
        }
        for b in &s.boundaries {
            assert_eq!(m.boundary_loops()[b.loop_index].len(), b.halfedges.len());
            for (k, &h) in b.halfedges.iter().enumerate() {
                let next = b.halfedges[(k + 1) % b.halfedges.len()];
                assert_eq!(m.head(h), m.tail(next), "boundary chain is closed head to tail");
                let want = if b.sides[k] == Side::Left { s.left[b.segments[k]] } else { s.right[b.segments[k]] };
                assert_eq!(h, want);
            }
        }
    }
}

/// face.off (a disk) with 4 slits: 5 boundaries, χ = −3, and its hyperbolic metric with
/// geodesic boundary passes every check (area −2πχ = 6π).
#[test]
fn face_with_four_slits_is_hyperbolic() {
    // tests/data/face.4slits.landmarks (face.off's vertex ids) is what spread_slits picks
    let (m0, he0) = load("../shared/meshes/face.off");
    let generated = parse_landmarks(&spread_slits(&m0, &he0, 4, 4), &he0).unwrap();
    let lms0 = read_landmarks(std::path::Path::new("tests/data/face.4slits.landmarks"), &he0).unwrap();
    let strip = |v: &[Landmark]| v.iter().map(|l| (l.name.clone(), l.kind, l.vertices.clone())).collect::<Vec<_>>();
    assert_eq!(strip(&lms0), strip(&generated));
    // untrimmed: the ears make a geodesic boundary impossible, a typed error says so
    let cut0 = cut_along_landmarks(&he0, &lms0).unwrap();
    let l0 = EdgeLengths::from_positions(&he0, m0.positions()).unwrap();
    assert!(matches!(hyperbolic_metric(&cut0, &l0, &HyperbolicMetricParams::default()), Err(LandmarkCutError::BoundaryEar { .. })));
    let (m, he) = face_trimmed();
    let trim = trim_boundary_ears(&m0).unwrap();
    let lms = trim.landmarks_to_trimmed(&lms0).unwrap();
    for (a, b) in lms.iter().zip(&lms0) {
        assert!(a.vertices.iter().zip(&b.vertices).all(|(x, y)| m.positions()[x.idx()] == m0.positions()[y.idx()]));
    }
    let cut = cut_along_landmarks(&he, &lms).unwrap();
    assert!(cut.report.all_passed());
    assert_eq!(cut.mesh.boundary_loops().len(), 5);
    assert_eq!(cut.euler_characteristic, -3);
    assert_eq!(cut.components, 1);
    assert_eq!(cut.mesh.genus(), Some(0));
    assert_eq!(cut.original_boundaries.len(), 1);
    assert_eq!(cut.mesh.n_vertices(), he.n_vertices() + 4 * 3, "a slit of 4 edges adds 3 vertices");
    assert_gluing(&cut, &he, &lms);
    let l = EdgeLengths::from_positions(&he, m.positions()).unwrap();
    let (u, rep) = hyperbolic_metric(&cut, &l, &HyperbolicMetricParams::default()).unwrap();
    assert!(rep.all_passed(), "{:?}", rep.failed_checks());
    for name in ["hyperbolic_interior_curvature", "hyperbolic_boundary_geodesic_curvature", "hyperbolic_area", "curvature_error"] {
        let c = rep.check(name).unwrap();
        assert!(c.pass && c.tolerance <= 2e-8, "{c:?}");
    }
    let area = rep.measurements.iter().find(|x| x.name == "area").unwrap().value;
    // the README states 6π within 1e-12
    assert!((area - 6.0 * PI).abs() < 1e-12, "area {area}");
    assert_eq!(u.ricci.lengths.len(), cut.mesh.n_edges());
}

/// A closed genus-0 surface with 3 slits: a pair of pants topologically (genus 0, 3
/// boundaries, χ = −1), hyperbolic with area 2π.
#[test]
fn sphere_with_three_slits_is_a_pair_of_pants() {
    let (m, he) = ico(3);
    let lms = parse_landmarks(&spread_slits(&m, &he, 3, 3), &he).unwrap();
    let cut = cut_along_landmarks(&he, &lms).unwrap();
    assert_eq!(cut.mesh.boundary_loops().len(), 3);
    assert_eq!(cut.euler_characteristic, -1);
    assert_eq!(cut.mesh.genus(), Some(0));
    assert!(cut.original_boundaries.is_empty());
    assert_gluing(&cut, &he, &lms);
    // each slit's loop runs left along the slit and right back: 2 x 3 half-edges
    for s in &cut.landmarks {
        assert_eq!(s.boundaries.len(), 1);
        let b = &s.boundaries[0];
        assert_eq!(b.sides, [vec![Side::Left; 3], vec![Side::Right; 3]].concat());
        assert_eq!(b.segments, vec![0, 1, 2, 2, 1, 0]);
        assert_eq!(s.left_vertices[0], s.right_vertices[0]);
        assert_ne!(s.left_vertices[1], s.right_vertices[1]);
    }
    let l = EdgeLengths::from_positions(&he, m.positions()).unwrap();
    let (_, rep) = hyperbolic_metric(&cut, &l, &HyperbolicMetricParams::default()).unwrap();
    let area = rep.measurements.iter().find(|x| x.name == "area").unwrap().value;
    assert!((area - 2.0 * PI).abs() < 1e-8, "area {area}");
    assert!(rep.all_passed());
    // with the layout of the fundamental domain and the deck group, all gated
    let mut p = HyperbolicMetricParams::default();
    p.uniformize.with_layout = true;
    let (u, rep) = hyperbolic_metric(&cut, &l, &p).unwrap();
    assert!(u.layout.is_some() && u.group.is_some());
    assert!(rep.all_passed() && rep.check("layout_edge_length_mismatch").is_some_and(|c| c.pass));
}

/// A meridian loop on a torus does not separate: 2 boundaries (left and right), χ = 0, one
/// component (an annulus).
#[test]
fn torus_meridian_gives_an_annulus() {
    let m = generate::torus(1.0, 0.4, 12, 8).unwrap();
    let he = HalfEdgeMesh::new(&m).unwrap();
    let meridian: Vec<usize> = (0..8).map(|j| 3 * 8 + j).collect();
    let lms = parse_landmarks(&format!("name=m loop {}", join(&meridian)), &he).unwrap();
    let cut = cut_along_landmarks(&he, &lms).unwrap();
    assert_eq!(cut.mesh.boundary_loops().len(), 2);
    assert_eq!(cut.euler_characteristic, 0);
    assert_eq!(cut.components, 1);
    assert_eq!(cut.mesh.n_vertices(), he.n_vertices() + 8);
    let s = &cut.landmarks[0];
    assert!(!s.separating);
    assert_eq!(s.boundaries.len(), 2);
    assert!(s.boundaries[0].sides.iter().all(|&x| x == Side::Left));
    assert!(s.boundaries[1].sides.iter().all(|&x| x == Side::Right));
    assert_ne!(s.boundaries[0].loop_index, s.boundaries[1].loop_index);
    assert_gluing(&cut, &he, &lms);
    // not hyperbolic: a typed error, not a metric
    let l = EdgeLengths::from_positions(&he, m.positions()).unwrap();
    assert!(matches!(hyperbolic_metric(&cut, &l, &HyperbolicMetricParams::default()), Err(LandmarkCutError::NotHyperbolic { chi: 0, boundaries: 2 })));
}

/// A separating loop (documented behaviour): the cut comes back whole with 2 components and
/// the loop flagged; the metric of the whole refuses with a typed error naming the loop's
/// line; each piece is a mesh of its own with consistent maps, and a hyperbolic piece gets
/// its metric.
#[test]
fn separating_loop_is_reported_and_split() {
    let (m, he) = face_trimmed();
    // a loop around the fan of a deep vertex, plus two slits elsewhere
    let slits = spread_slits(&m, &he, 3, 3);
    let lms0 = parse_landmarks(&slits, &he).unwrap();
    let used: HashSet<usize> = lms0.iter().flat_map(|l| l.vertices.iter().map(|v| v.idx())).collect();
    let centre = (0..he.n_vertices())
        .find(|&v| {
            let ring = link_loop(&he, v);
            deep(&he, v, &HashSet::new())
                && ring.iter().all(|&r| deep(&he, r, &HashSet::new()) && !used.contains(&r) && link_loop(&he, r).iter().all(|x| !used.contains(x)))
        })
        .unwrap();
    let ring = link_loop(&he, centre);
    let text = format!("{slits}name=ring loop {}\n", join(&ring));
    let lms = parse_landmarks(&text, &he).unwrap();
    let cut = cut_along_landmarks(&he, &lms).unwrap();
    assert!(cut.report.all_passed());
    assert_eq!(cut.components, 2);
    let ring_side = cut.landmarks.iter().find(|s| s.name.as_deref() == Some("ring")).unwrap();
    assert!(ring_side.separating);
    assert!(cut.landmarks.iter().filter(|s| s.name.as_deref() != Some("ring")).all(|s| !s.separating));
    assert!(cut.report.notes.iter().any(|n| n.contains("separating")));
    let l = EdgeLengths::from_positions(&he, m.positions()).unwrap();
    match hyperbolic_metric(&cut, &l, &HyperbolicMetricParams::default()) {
        Err(LandmarkCutError::Disconnected { components: 2, separating_lines }) => assert_eq!(separating_lines, vec![ring_side.line]),
        other => panic!("expected Disconnected, got {other:?}"),
    }
    let pieces = cut.pieces().unwrap();
    assert_eq!(pieces.len(), 2);
    assert_eq!(pieces.iter().map(|p| p.faces.len()).sum::<usize>(), he.n_faces());
    let mut chis: Vec<i64> = pieces.iter().map(|p| p.mesh.euler_characteristic()).collect();
    chis.sort();
    // the fan inside the ring is a disk; outside: the face with 3 slits and the ring hole
    assert_eq!(chis, vec![-3, 1]);
    for p in &pieces {
        for (i, t) in p.triangles.iter().enumerate() {
            let ot = he.triangles()[p.faces[i].idx()];
            for k in 0..3 {
                assert_eq!(p.to_original[t[k] as usize].0, ot[k]);
                assert_eq!(p.to_cut[t[k] as usize].0, cut.triangles[p.faces[i].idx()][k]);
            }
        }
    }
    let hyp = pieces.iter().find(|p| p.mesh.euler_characteristic() == -3).unwrap();
    assert_eq!(hyp.mesh.boundary_loops().len(), 5);
    let (_, rep) = hyperbolic_metric_of_piece(hyp, &l, &HyperbolicMetricParams::default()).unwrap();
    assert!(rep.all_passed());
}

/// A slit that turns around a single face (`v0 v1 v2` a triangle) leaves a copy of `v1` in
/// that one face: the cut says so and the metric refuses with a typed error naming it.
#[test]
fn sharp_turn_leaves_an_ear_that_the_metric_refuses() {
    let (m, he) = ico(3);
    let ring = link_loop(&he, 200);
    let (a, b) = (ring[0], ring[1]);
    let lms = parse_landmarks(&format!("slit {a} 200 {b}\n{}", spread_slits(&m, &he, 3, 3).lines().skip(2).collect::<Vec<_>>().join("\n")), &he);
    let lms = lms.unwrap();
    let cut = cut_along_landmarks(&he, &lms).unwrap();
    assert!(cut.report.notes.iter().any(|n| n.contains("single face")), "{:?}", cut.report.notes);
    let l = EdgeLengths::from_positions(&he, m.positions()).unwrap();
    match hyperbolic_metric(&cut, &l, &HyperbolicMetricParams::default()) {
        Err(LandmarkCutError::BoundaryEar { vertex, count: 1 }) => {
            assert_eq!(cut.to_original[vertex].idx(), 200);
            assert_eq!(cut.mesh.outgoing(VertexId::from_idx(vertex)).count(), 1);
        }
        other => panic!("expected BoundaryEar, got {:?}", other.map(|_| ())),
    }
}

/// Planted defects in a correct cut: each topology check fails on the corruption it is
/// about and passes on the untouched cut.
#[test]
fn cut_checks_catch_planted_defects() {
    let (m, he) = ico(3);
    let lms = parse_landmarks(&spread_slits(&m, &he, 3, 3), &he).unwrap();
    let cut = cut_along_landmarks(&he, &lms).unwrap();
    let all = cut_checks(&he, &lms, &cut);
    assert!(all.iter().all(|c| c.pass && !c.reason.is_empty()), "{all:?}");
    // a vertex copy mapped to the wrong original
    let mut bad = cut.clone();
    let v = bad.landmarks[0].right_vertices[1].idx();
    bad.to_original[v] = VertexId::from_idx((bad.to_original[v].idx() + 1) % he.n_vertices());
    assert!(!check_passes(&cut_checks(&he, &lms, &bad), "landmark_cut_vertex_map"));
    // gluing data pointing at the wrong half-edge
    let mut bad = cut.clone();
    bad.landmarks[1].boundaries[0].halfedges.swap(0, 1);
    assert!(!check_passes(&cut_checks(&he, &lms, &bad), "landmark_cut_sides_are_loops"));
    // a landmark that was not cut: chi, boundary edges and loops disagree
    let mut more = lms.clone();
    more.pop();
    let fewer = cut_along_landmarks(&he, &more).unwrap();
    let cs = cut_checks(&he, &lms, &fewer);
    for name in ["landmark_cut_euler_characteristic", "landmark_cut_boundary_edges", "landmark_cut_boundary_loops"] {
        assert!(!check_passes(&cs, name), "{name}");
    }
    // the verdict: a corrupted cut comes back as CheckFailed carrying it; lenient returns it
    assert!(verify_cut(&he, &lms, cut.clone(), CheckPolicy::Gate).is_ok());
    match verify_cut(&he, &lms, fewer.clone(), CheckPolicy::Gate) {
        Err(LandmarkCutError::CheckFailed(f)) => {
            assert!(f.report.failed_checks().iter().any(|c| c.name == "landmark_cut_boundary_loops"));
            assert_eq!(f.result::<conformal::topology::landmark_cut::LandmarkCut>().unwrap().landmarks.len(), 2);
        }
        other => panic!("expected CheckFailed, got {:?}", other.map(|_| ())),
    }
    let lenient = verify_cut(&he, &lms, fewer, CheckPolicy::Lenient).unwrap();
    assert!(lenient.report.lenient && !lenient.report.all_passed());
}

/// Planted defects in a correct hyperbolic metric: one edge 1e-6 longer bends the vertices
/// around it; all lengths scaled bends every vertex and changes the area.
#[test]
fn hyperbolic_checks_catch_planted_defects() {
    let (m, he) = ico(3);
    let lms = parse_landmarks(&spread_slits(&m, &he, 3, 3), &he).unwrap();
    let cut = cut_along_landmarks(&he, &lms).unwrap();
    let l = EdgeLengths::from_positions(&he, m.positions()).unwrap();
    let (u, _) = hyperbolic_metric(&cut, &l, &HyperbolicMetricParams::default()).unwrap();
    let tol = HyperbolicMetricParams::default().uniformize.tol;
    let (good, area) = hyperbolic_checks(&cut.mesh, &u.ricci.lengths, tol);
    assert!(good.iter().all(|c| c.pass), "{good:?}");
    assert!((area - 2.0 * PI).abs() < 1e-8);
    // one interior edge (both ends interior)
    let e = (0..cut.mesh.n_edges())
        .find(|&e| cut.mesh.edge_vertices(conformal::EdgeId::from_idx(e)).iter().all(|&v| !cut.mesh.is_boundary_vertex(v)))
        .unwrap();
    let mut v = u.ricci.lengths.as_slice().to_vec();
    v[e] *= 1.0 + 1e-6;
    let (cs, _) = hyperbolic_checks(&cut.mesh, &EdgeLengths::new_unchecked(&cut.mesh, v).unwrap(), tol);
    assert!(!check_passes(&cs, "hyperbolic_interior_curvature"));
    // a boundary edge
    let eb = (0..cut.mesh.n_edges()).find(|&e| cut.mesh.is_boundary_edge(conformal::EdgeId::from_idx(e))).unwrap();
    let mut v = u.ricci.lengths.as_slice().to_vec();
    v[eb] *= 1.0 + 1e-6;
    let (cs, _) = hyperbolic_checks(&cut.mesh, &EdgeLengths::new_unchecked(&cut.mesh, v).unwrap(), tol);
    assert!(!check_passes(&cs, "hyperbolic_boundary_geodesic_curvature"));
    let scaled: Vec<f64> = u.ricci.lengths.as_slice().iter().map(|x| x * 1.01).collect();
    let scaled = EdgeLengths::new_unchecked(&cut.mesh, scaled).unwrap();
    let (cs, _) = hyperbolic_checks(&cut.mesh, &scaled, tol);
    assert!(!check_passes(&cs, "hyperbolic_area"));
    // the verdict: the perturbed metric comes back as CheckFailed carrying (metric, report)
    let mut bad = u.clone();
    bad.ricci.lengths = scaled;
    match verify_hyperbolic_metric(&cut.mesh, bad, tol, CheckPolicy::Gate) {
        Err(LandmarkCutError::CheckFailed(f)) => {
            assert!(f.report.failed_checks().iter().any(|c| c.name == "hyperbolic_area"));
            assert!(f.result::<(conformal::ricci::uniformize::Uniformization, conformal::Report)>().is_some());
        }
        other => panic!("expected CheckFailed, got {:?}", other.map(|_| ())),
    }
    assert!(verify_hyperbolic_metric(&cut.mesh, u, tol, CheckPolicy::Gate).is_ok());
}

/// `verify_hyperbolic_metric` reuses the flow's own `verify` Gauss–Bonnet pass when the metric
/// is bit for bit the flow's: its checks equal those recomputed from scratch by
/// `hyperbolic_checks` (same values, bits); a metric changed after the flow in one length by
/// 1e-6 is evaluated afresh and fails (planted defect: a stale reuse would pass it).
#[test]
fn verify_hyperbolic_metric_reuses_the_flow_evaluation_only_for_the_same_metric() {
    let (m, he) = ico(3);
    let lms = parse_landmarks(&spread_slits(&m, &he, 3, 3), &he).unwrap();
    let cut = cut_along_landmarks(&he, &lms).unwrap();
    let l = EdgeLengths::from_positions(&he, m.positions()).unwrap();
    let (u, rep) = hyperbolic_metric(&cut, &l, &HyperbolicMetricParams::default()).unwrap();
    let tol = HyperbolicMetricParams::default().uniformize.tol;
    let (fresh, area) = hyperbolic_checks(&cut.mesh, &u.ricci.lengths, tol);
    for c in &fresh {
        let r = rep.checks.iter().find(|x| x.name == c.name).unwrap_or_else(|| panic!("{}", c.name));
        assert_eq!(r.value.to_bits(), c.value.to_bits(), "{}: {} vs {}", c.name, r.value, c.value);
        assert_eq!(r.detail, c.detail);
    }
    let m_area = rep.measurements.iter().find(|x| x.name == "area").unwrap().value;
    assert_eq!(m_area.to_bits(), area.to_bits());
    let e = (0..cut.mesh.n_edges())
        .find(|&e| cut.mesh.edge_vertices(conformal::EdgeId::from_idx(e)).iter().all(|&v| !cut.mesh.is_boundary_vertex(v)))
        .unwrap();
    let mut v = u.ricci.lengths.as_slice().to_vec();
    v[e] *= 1.0 + 1e-6;
    let mut bad = u.clone();
    bad.ricci.lengths = EdgeLengths::new_unchecked(&cut.mesh, v).unwrap();
    match verify_hyperbolic_metric(&cut.mesh, bad, tol, CheckPolicy::Gate) {
        Err(LandmarkCutError::CheckFailed(f)) => {
            assert!(f.report.failed_checks().iter().any(|c| c.name == "hyperbolic_interior_curvature"), "{:?}", f.report.failed_checks());
        }
        other => panic!("expected CheckFailed, got {:?}", other.map(|_| ())),
    }
}

// ---------------------------------------------------------------------------------------------
// correspondence

/// Paired landmarks on two different meshes: an icosphere and its midpoint subdivision
/// (other vertex ids and edges, the same surface). A curve `a b c` of the coarse mesh is the
/// path `a ab b bc c` of the fine one; by normalised arc length every coarse vertex lands on
/// the fine curve at the point with the same position (Euclidean metric, halves exactly).
#[test]
fn arc_length_correspondence_across_meshes() {
    let (m, he) = ico(2);
    let fine_m = generate::midpoint_subdivide(&m).unwrap();
    let fine = HalfEdgeMesh::new(&fine_m).unwrap();
    let ring = link_loop(&he, 10);
    let slit = link_loop(&he, 60)[..4].to_vec();
    let coarse_text = format!("name=r loop {}\nname=s slit {}\n", join(&ring), join(&slit));
    // the same curves through the edge midpoints of the fine mesh
    let mid = |a: usize, b: usize| -> usize {
        let pa = m.positions()[a];
        let pb = m.positions()[b];
        let want = [(pa[0] + pb[0]) / 2.0, (pa[1] + pb[1]) / 2.0, (pa[2] + pb[2]) / 2.0];
        (0..fine.n_vertices()).find(|&v| fine_m.positions()[v] == want).unwrap()
    };
    let refine = |vs: &[usize], closed: bool| -> Vec<usize> {
        let mut out = Vec::new();
        let n = vs.len();
        for i in 0..n {
            out.push(vs[i]);
            if i + 1 < n || closed {
                out.push(mid(vs[i], vs[(i + 1) % n]));
            }
        }
        out
    };
    // the fine file lists them in the other order: pairing is by name
    let fine_text = format!("name=s slit {}\nname=r loop {}\n", join(&refine(&slit, false)), join(&refine(&ring, true)));
    let a = parse_landmarks(&coarse_text, &he).unwrap();
    let b = parse_landmarks(&fine_text, &fine).unwrap();
    let pairs = pair_landmarks(&a, &b).unwrap();
    assert_eq!(pairs, vec![(0, 1), (1, 0)]);
    let la = EdgeLengths::from_positions(&he, m.positions()).unwrap();
    let lb = EdgeLengths::from_positions(&fine, fine_m.positions()).unwrap();
    for (i, j) in pairs {
        let pts = arc_length_correspondence(&a[i], &he, &la, &b[j], &fine, &lb).unwrap();
        assert_eq!(pts.len(), a[i].vertices.len());
        for (k, p) in pts.iter().enumerate() {
            let (t, h) = (fine.tail(p.halfedge), fine.head(p.halfedge));
            assert_eq!(fine.edge(p.halfedge), p.edge);
            assert_eq!(b[j].vertices[p.segment], t);
            let (pt, ph) = (fine_m.positions()[t.idx()], fine_m.positions()[h.idx()]);
            let q: [f64; 3] = std::array::from_fn(|c| pt[c] + p.t * (ph[c] - pt[c]));
            let want = m.positions()[a[i].vertices[k].idx()];
            assert!(dist(q, want) < 1e-12, "{} vertex {k}: {q:?} vs {want:?}", a[i].label());
            if k > 0 {
                assert!(p.s > pts[k - 1].s, "monotone");
            }
        }
        assert_eq!(pts[0].segment, 0);
        assert_eq!(pts[0].t, 0.0);
    }
    // unnamed landmarks pair by order; kinds must agree; every landmark needs a partner
    let un = |t: &str, he: &HalfEdgeMesh| parse_landmarks(t, he).unwrap();
    let ua = un(&format!("loop {}\nslit {}\n", join(&ring), join(&slit)), &he);
    let ub = un(&format!("slit {}\nloop {}\n", join(&refine(&slit, false)), join(&refine(&ring, true))), &fine);
    assert!(matches!(pair_landmarks(&ua, &ub), Err(LandmarkError::KindMismatch { line: 1, other_line: 1, .. })));
    assert!(matches!(arc_length_correspondence(&ua[0], &he, &la, &ub[0], &fine, &lb), Err(LandmarkError::KindMismatch { .. })));
    assert!(matches!(pair_landmarks(&ua[..1], &ub), Err(LandmarkError::Unpaired { line: 1, side: "first", .. }) | Err(LandmarkError::KindMismatch { .. })));
    assert!(matches!(pair_landmarks(&a, &b[..1]), Err(LandmarkError::Unpaired { line: 1, side: "second", .. })));
}

// ---------------------------------------------------------------------------------------------
// fuzz seeds

#[path = "../fuzz/landmarks_check.rs"]
mod landmarks_check;

/// Writes the seed corpus of the `landmarks` fuzz target (`fuzz/corpus/landmarks/seed_*`):
/// `cargo test --test landmarks write_fuzz_seeds -- --ignored`. Each seed is one byte choosing
/// the base mesh (`landmarks_check::base_mesh`) and a landmark file, valid or broken in one
/// of the ways the reader must name.
#[test]
#[ignore]
fn write_fuzz_seeds() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus/landmarks");
    std::fs::create_dir_all(&dir).unwrap();
    let mut n = 0;
    let mut put = |k: u8, text: &str| {
        let mut b = vec![k];
        b.extend_from_slice(text.as_bytes());
        std::fs::write(dir.join(format!("seed_{n:02}")), b).unwrap();
        n += 1;
    };
    for k in 0..5u8 {
        let m = landmarks_check::base_mesh(k).unwrap();
        let he = HalfEdgeMesh::new(&m).unwrap();
        let deep_v: Vec<usize> = (0..he.n_vertices()).filter(|&v| deep(&he, v, &HashSet::new())).collect();
        let slits = |c: usize, s: usize| std::panic::catch_unwind(|| spread_slits(&m, &he, c, s)).ok();
        if let Some(t) = slits(1, 2) {
            put(k, &t);
        }
        if let Some(t) = slits(3, 2) {
            put(k, &t);
        }
        if let Some(&v) = deep_v.first() {
            let ring = link_loop(&he, v);
            put(k, &format!("# a ring\nname=r loop {} {}\n", join(&ring), ring[0]));
            put(k, &format!("loop {}\nslit {}\n", join(&ring), join(&ring[..3])));
            let mut sw = ring.clone();
            sw.swap(0, 2);
            put(k, &format!("loop {}\n", join(&sw)));
        }
        put(k, "\n\n# nothing\n");
        put(k, "slit 0 1\n");
        put(k, &format!("slit 0 1 {}\n", he.n_vertices()));
        put(k, "name=a name=b slit 1 2 3\n");
        put(k, "loop x y z\n");
    }
    // torus meridian (non-separating) and a genus-2 loop around a tube
    put(1, &format!("name=m loop {}\n", join(&(0..6).map(|j| 2 * 6 + j).collect::<Vec<_>>())));
    put(1, &format!("loop {}\nloop {}\n", join(&(0..6).map(|j| 2 * 6 + j).collect::<Vec<_>>()), join(&(0..6).map(|j| 5 * 6 + j).collect::<Vec<_>>())));
    let mut b = vec![0u8];
    b.extend_from_slice(b"slit 1 \xff 2\n");
    std::fs::write(dir.join("seed_utf8"), b).unwrap();
}

/// Random landmark sets (self-avoiding walks as slits, vertex links as loops, some breaking a
/// rule) on every base mesh of the fuzz target, run through the target's checks: a valid set
/// always cuts with passing checks and consistent counts and maps, an invalid one is a typed
/// error naming an existing line. Deterministic (seeded).
#[test]
fn random_landmark_sets_through_the_fuzz_checks() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let (mut accepted, mut rejected) = (0, 0);
    for k in 0..5u8 {
        let m = landmarks_check::base_mesh(k).unwrap();
        let he = HalfEdgeMesh::new(&m).unwrap();
        let nv = he.n_vertices();
        for _ in 0..40 {
            let mut text = String::new();
            for _ in 0..rng.random_range(1..=4) {
                let start = rng.random_range(0..nv);
                if rng.random_bool(0.3) {
                    text.push_str(&format!("loop {}\n", join(&link_loop(&he, start))));
                } else {
                    let mut path = vec![start];
                    for _ in 0..rng.random_range(1..8) {
                        let nb = link_loop(&he, *path.last().unwrap());
                        let next = nb[rng.random_range(0..nb.len())];
                        if path.contains(&next) && rng.random_bool(0.8) {
                            break;
                        }
                        path.push(next);
                    }
                    text.push_str(&format!("slit {}\n", join(&path)));
                }
            }
            let mut bytes = vec![k];
            bytes.extend_from_slice(text.as_bytes());
            landmarks_check::check_landmarks(&bytes);
            if parse_landmarks(&text, &he).is_ok() {
                accepted += 1;
            } else {
                rejected += 1;
            }
        }
    }
    eprintln!("{accepted} accepted, {rejected} rejected");
    assert!(accepted >= 20 && rejected >= 20, "{accepted} accepted, {rejected} rejected");
}
