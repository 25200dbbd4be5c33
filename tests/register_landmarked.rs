//! The hyperbolic registration with landmarks and boundary (issue 12, `registration::landmarked`)
//! on the generated landmarked pairs of `registration::synthetic` (face.off bent and stretched,
//! 3 slit landmarks; the vertex index is the true correspondence), with the Euclidean baseline
//! beside it, and the typed refusals.
mod support_register;
use support_register::truth_error;
use conformal::registration::synthetic::{landmarked_pair, LandmarkedPair, PairParams};
use conformal::registration::{register, Method, RegisterError, RegisterParams, Registration};
use conformal::report::CheckPolicy;
use conformal::Mesh;

fn read(name: &str) -> Mesh {
    conformal::mesh::io::read(std::path::Path::new(&format!("../shared/meshes/{name}"))).unwrap()
}

fn params(pair: &LandmarkedPair, method: Method) -> RegisterParams {
    RegisterParams { method, landmarks_src: pair.landmarks_src.clone(), landmarks_tgt: pair.landmarks_tgt.clone(), ..Default::default() }
}

fn summary(r: &Registration) -> String {
    let failed: Vec<String> = r.report.checks.iter().filter(|c| !c.pass).map(|c| format!("{}={:.3e} ({})", c.name, c.value, c.detail)).collect();
    format!("flips {} ratio {:.3e} bijective {} mismatch {:.3e} sweeps {} energy {:?} failed {:?}", r.flipped_faces, r.flipped_area_ratio, r.bijective, r.landmark_mismatch, r.sweeps, r.energy, failed)
}

fn measure(r: &Registration, name: &str) -> f64 {
    r.report.measurements.iter().find(|m| m.name == name).unwrap_or_else(|| panic!("no measurement {name}")).value
}


fn run_both(pp: &PairParams) -> (LandmarkedPair, Registration, Registration) {
    run_both_on(&read("face.off"), pp)
}

fn run_both_on(base: &Mesh, pp: &PairParams) -> (LandmarkedPair, Registration, Registration) {
    let pair = landmarked_pair(base, pp).unwrap();
    let lenient = RegisterParams { policy: CheckPolicy::Lenient, ..params(&pair, Method::Hyperbolic) };
    let h = register(&pair.source, &pair.target, &lenient).unwrap();
    eprintln!("hyperbolic: {}", summary(&h));
    for m in ["initial_axis_gap", "ear_vertices", "boundary_class_trace_gap", "correspondence_face_relation", "log_area_ratio_p05", "log_area_ratio_median", "log_area_ratio_p95", "angle_distortion_mean"] {
        eprintln!("  {m} = {:.4e}", measure(&h, m));
    }
    eprintln!("  timings {:?}", h.report.timings);
    let e = register(&pair.source, &pair.target, &RegisterParams { policy: CheckPolicy::Lenient, ..params(&pair, Method::Euclidean) }).unwrap();
    eprintln!("euclidean: flips {} ratio {:.3e}", e.flipped_faces, e.flipped_area_ratio);
    eprintln!("median truth error: hyperbolic {:.4e}, euclidean {:.4e}", truth_error(&pair, &h).0, truth_error(&pair, &e).0);
    (pair, h, e)
}

fn assert_certified(pair: &LandmarkedPair, h: &Registration, e: &Registration) {
    assert!(h.report.checks.iter().all(|c| c.pass), "{}", summary(h));
    assert_eq!(h.flipped_faces, 0, "{}", summary(h));
    assert!(h.bijective, "{}", summary(h));
    assert!(h.landmark_mismatch <= 1e-9, "{}", summary(h));
    assert!(h.energy.windows(2).all(|w| w[1] <= w[0]), "{:?}", h.energy);
    assert!(h.sweeps >= 1 && h.sweeps <= 50, "{}", h.sweeps);
    assert_eq!(h.map.target_face.len(), pair.source.n_vertices());
    // the Euclidean baseline's figures beside it, the same as its own run
    assert_eq!(measure(h, "euclidean_flipped_faces") as usize, e.flipped_faces);
    assert_eq!(measure(h, "euclidean_flipped_area_ratio"), e.flipped_area_ratio);
    // the gate accepts it
    let g = register(&pair.source, &pair.target, &params(pair, Method::Hyperbolic)).unwrap();
    assert_eq!(g.map, h.map, "gated and lenient runs differ");
}

#[test]
fn landmarked_pair_is_certified_with_the_euclidean_baseline_beside() {
    let (pair, h, e) = run_both(&PairParams::default());
    assert_certified(&pair, &h, &e);
    // the tied diffusion's symbolic analysis was built from the source cut beside the flows
    // and served (its tie map was the diffusion's); with fixed landmarks there are no ties and
    // none is built
    assert_eq!(measure(&h, "diffusion_prepared_analysis"), 1.0);
    let fixed = RegisterParams { policy: CheckPolicy::Lenient, landmark_mode: conformal::registration::LandmarkMode::Fixed, ..params(&pair, Method::Hyperbolic) };
    let hf = register(&pair.source, &pair.target, &fixed).unwrap();
    assert_eq!(measure(&hf, "diffusion_prepared_analysis"), 0.0);
}

#[test]
fn displaced_landmarks_certified_where_the_euclidean_map_folds() {
    let (pair, h, e) = run_both(&PairParams { displacement: 0.5, ..Default::default() });
    assert!(e.flipped_faces > 0, "the baseline should fold with displaced landmarks");
    assert_certified(&pair, &h, &e);
}

#[test]
fn crosswise_paired_landmarks_are_refused_naming_the_boundary() {
    let mut pair = landmarked_pair(&read("face.off"), &PairParams::default()).unwrap();
    // pair curve 0 of the source with curve 1 of the target and vice versa (by order)
    for l in pair.landmarks_src.iter_mut().chain(pair.landmarks_tgt.iter_mut()) {
        l.name = None;
    }
    pair.landmarks_tgt.swap(0, 1);
    let r = register(&pair.source, &pair.target, &params(&pair, Method::Hyperbolic));
    match r {
        Err(RegisterError::Correspondence(d)) => assert!(d.contains("boundary") || d.contains("face"), "{d}"),
        Err(e) => panic!("expected a Correspondence error, got {e}"),
        Ok(r) => panic!("crosswise landmarks accepted: {}", summary(&r)),
    }
}

#[test]
fn unpaired_landmarks_and_different_topology_are_typed_errors() {
    let pair = landmarked_pair(&read("face.off"), &PairParams::default()).unwrap();
    let mut p = params(&pair, Method::Hyperbolic);
    p.landmarks_tgt.pop();
    match register(&pair.source, &pair.target, &p) {
        Err(RegisterError::Landmark(_)) => {}
        other => panic!("expected a Landmark error, got {:?}", other.map(|r| summary(&r))),
    }
    let eight = read("eight.off");
    let p = RegisterParams { landmarks_tgt: Vec::new(), landmarks_src: Vec::new(), ..params(&pair, Method::Hyperbolic) };
    match register(&pair.source, &eight, &p) {
        Err(RegisterError::TopologyMismatch(d)) => assert!(d.contains("genus"), "{d}"),
        other => panic!("expected TopologyMismatch, got {:?}", other.map(|r| summary(&r))),
    }
}

/// The cut source surface of the 4.4k-vertex pair (face.off midpoint-subdivided once, 3 slits):
/// ears trimmed, cut along the landmarks, with its Euclidean lengths.
fn cut_4k() -> (conformal::topology::landmark_cut::LandmarkCut, conformal::metric::EdgeLengths) {
    use conformal::topology::landmark_cut::{cut_along_landmarks, trim_boundary_ears};
    let base = conformal::mesh::generate::midpoint_subdivide(&read("face.off")).unwrap();
    let pair = landmarked_pair(&base, &PairParams::default()).unwrap();
    let trim = trim_boundary_ears(&pair.source).unwrap();
    let lm = trim.landmarks_to_trimmed(&pair.landmarks_src).unwrap();
    let h0 = conformal::HalfEdgeMesh::new(&trim.mesh).unwrap();
    let cut = cut_along_landmarks(&h0, &lm).unwrap();
    let l0 = conformal::metric::EdgeLengths::from_positions(&h0, trim.mesh.positions()).unwrap();
    (cut, l0)
}

/// Issue 12 at a real size: the landmarked pair at 4.4k source vertices (face.off subdivided
/// once; last round it failed the cut surfaces' `layout_edge_length_mismatch`, 2.5e-8 relative
/// on a hyperbolic side of 9e-7) passes every gated check, with the map certified.
#[test]
fn landmarked_pair_at_4k_vertices_is_certified() {
    let base = conformal::mesh::generate::midpoint_subdivide(&read("face.off")).unwrap();
    let (pair, h, e) = run_both_on(&base, &PairParams::default());
    assert!(pair.source.n_vertices() >= 4000, "{}", pair.source.n_vertices());
    assert_certified(&pair, &h, &e);
}

/// The cause of last round's slowness: on the cut 4.4k surface the inversive-distance flow
/// crawled (3.1 -> 1.1 rad in 121 damped iterations, 12 s) before failing and falling back to
/// Thurston's model (6 iterations). The probe abandons it at its first step shorter than
/// `PROBE_CRAWL_STEP` after the first iteration (here the third iteration's, 0.063–0.083),
/// before `PROBE_ITERATIONS`; the flow's whole iteration count (probe + fallback) is bounded
/// accordingly, and the layout check
/// passes on the resolved figure while the raw relative figure is far above 1e-9 (the short
/// sides are real: the metric shrinks a boundary peninsula by 1e-5).
#[test]
fn cut_4k_surface_abandons_the_crawling_flow_and_resolves_its_short_sides() {
    use conformal::report::Report;
    use conformal::ricci::uniformize::{UniformizeParams, PROBE_CRAWL_STEP, PROBE_ITERATIONS};
    use conformal::topology::landmark_cut::{hyperbolic_metric, HyperbolicMetricParams};
    let (cut, l0) = cut_4k();
    let hp = HyperbolicMetricParams { uniformize: UniformizeParams { policy: CheckPolicy::Lenient, ..Default::default() }, policy: CheckPolicy::Lenient };
    let (u, rep) = hyperbolic_metric(&cut, &l0, &hp).unwrap();
    assert!(rep.all_passed(), "{:?}", rep.failed_checks());
    fn find<'a>(r: &'a Report, name: &str) -> Option<&'a Report> {
        if r.algorithm.starts_with(name) {
            return Some(r);
        }
        r.stages.iter().find_map(|s| find(s, name))
    }
    let flow = &u.ricci.report;
    let probe_note = flow.notes.iter().find(|n| n.contains("recomputed with the Thurston model")).unwrap_or_else(|| panic!("{:?}", flow.notes));
    // abandoned at its crawl, before the iteration cap
    assert!(probe_note.contains("probe abandoned at iteration") && probe_note.contains(&format!("below {PROBE_CRAWL_STEP:e}")), "{probe_note}");
    let done: usize = probe_note.split("probe: not converged after ").nth(1).and_then(|r| r.split(' ').next()).and_then(|k| k.parse().ok()).unwrap_or(usize::MAX);
    assert!(done < PROBE_ITERATIONS, "the probe ran {done} iterations: {probe_note}");
    assert!(flow.iterations <= PROBE_ITERATIONS + 20, "flow iterations {} (probe + fallback)", flow.iterations);
    let lay_rep = find(&rep, "layout").expect("layout stage");
    let m = |n: &str| lay_rep.measurements.iter().find(|x| x.name == n).unwrap_or_else(|| panic!("{n}")).value;
    // the default cut (the comb of `tree_cotree::boundary_comb` around a central root) keeps
    // this domain compact (placement frame |z| ≤ 0.870), so its short sides are resolved to
    // below 1e-9 even raw (8.6e-10); with the cut through the root (the construction before)
    // the domain reaches |z| = 0.989 and the raw figure is 2.5e-8: only the resolved one meets 1e-9
    eprintln!(
        "comb: raw {:.3e} resolved {:.3e} max |z| {:.4}",
        m("layout_placement_frame_rel_length_mismatch"),
        m("layout_resolved_rel_length_mismatch"),
        m("layout_placement_max_abs_z")
    );
    assert!(m("layout_resolved_rel_length_mismatch") <= 1e-9);
    {
        use conformal::ricci::layout::{layout, DomainCut, LayoutParams};
        let lp = LayoutParams {
            root: Some(conformal::topology::tree_cotree::central_root(&cut.mesh)),
            cut: DomainCut::TreePaths,
            policy: CheckPolicy::Lenient,
            ..Default::default()
        };
        let (_, old) = layout(&cut.mesh, u.ricci.lengths.as_slice(), conformal::hyperbolic::cosine_law::Geometry::Hyperbolic, &lp).unwrap();
        let mo = |n: &str| old.measurements.iter().find(|x| x.name == n).unwrap_or_else(|| panic!("{n}")).value;
        eprintln!(
            "tree paths: raw {:.3e} resolved {:.3e} max |z| {:.4}",
            mo("layout_placement_frame_rel_length_mismatch"),
            mo("layout_resolved_rel_length_mismatch"),
            mo("layout_placement_max_abs_z")
        );
        assert!(mo("layout_placement_frame_rel_length_mismatch") > 1e-9, "the raw figure should exceed 1e-9 with the tree-path cut");
        assert!(mo("layout_resolved_rel_length_mismatch") <= 1e-9);
    }
    // planted defect: the shortest side's end point moved by 10 allowances (still far below
    // the side's own length) fails the resolved check
    let lay = u.layout.as_ref().unwrap();
    let tris = lay.triangles();
    let fl: Vec<[f64; 3]> = (0..tris.len())
        .map(|f| {
            let e = |k: usize| lay.mesh.edge(conformal::HalfedgeId((3 * f + k) as u32)).idx();
            [lay.lengths[e(1)], lay.lengths[e(2)], lay.lengths[e(0)]]
        })
        .collect();
    let (mut fw, mut kw) = (0, 0);
    for f in 0..tris.len() {
        for k in 0..3 {
            if fl[f][k] < fl[fw][kw] {
                (fw, kw) = (f, k);
            }
        }
    }
    let pc = &lay.placed_coords;
    // the allowance the layout uses, at the largest depth for every vertex (an upper bound)
    let depth = m("layout_max_depth");
    let allowance = conformal::ricci::layout::LAYOUT_RESOLUTION_ULPS + conformal::ricci::layout::LAYOUT_FRAME_ULPS_PER_STEP * depth;
    let ulps = vec![allowance; pc.len()];
    let ok = verify::layout::edge_length_mismatch_resolved(verify::layout::Placement::Disk(pc), tris, &fl, &ulps);
    assert!(ok.check(1e-9).pass, "{ok:?}");
    // (along the side, away from its other end point: it lengthens by 10 × allowance × ε sinh r)
    let (v, w) = (tris[fw][(kw + 1) % 3] as usize, tris[fw][(kw + 2) % 3] as usize);
    let mut moved = pc.clone();
    let (z, y) = (moved[v], moved[w]);
    let (dx, dy) = (z[0] - y[0], z[1] - y[1]);
    let dl = dx.hypot(dy);
    let step = 10.0 * allowance * f64::EPSILON * z[0].hypot(z[1]);
    assert!(2.0 * step / (1.0 - z[0].hypot(z[1]).powi(2)) < 1e-2 * fl[fw][kw], "the planted move should be small against the side");
    moved[v] = [z[0] + step * dx / dl, z[1] + step * dy / dl];
    let bad = verify::layout::edge_length_mismatch_resolved(verify::layout::Placement::Disk(&moved), tris, &fl, &ulps);
    assert!(!bad.check(1e-9).pass, "side {} of face {fw} (length {:.3e}): {bad:?}", kw, fl[fw][kw]);
}

/// Issue 12 (ear folds): the source's boundary ears are trimmed before the hyperbolic metric;
/// their vertices used to keep the Euclidean baseline's image and ear faces folded in the
/// written MAP (63 on this pair in the CLI's picture). Now no ear face is marked flipped by the
/// pictures' rule (`render::registration::image_flips`: exact orientation of the
/// piecewise-linear image in the target face planes), and the report's ear check passes.
/// Planted: the ear vertices put back at the Euclidean baseline's image fold ear faces again.
/// (Faces of the trimmed surface are certified by the hyperbolic certificate — geodesic
/// triangles in the target's charts —, which the 3D piecewise-linear rule can differ from;
/// their count is printed, not asserted here.)
#[test]
fn ear_faces_of_the_map_do_not_fold() {
    use conformal::render::registration::image_flips;
    use conformal::topology::landmark_cut::trim_boundary_ears;
    let (pair, h, e) = run_both(&PairParams::default());
    let (src, tgt) = (&pair.source, &pair.target);
    let trim = trim_boundary_ears(src).unwrap();
    assert!(!trim.removed_faces.is_empty(), "face.off should have ears");
    let mut ear_face = vec![false; src.n_faces()];
    for f in &trim.removed_faces {
        ear_face[f.idx()] = true;
    }
    // (folds among ear faces, folds among the other faces)
    let folds = |m: &conformal::registration::SurfaceMap| {
        let img = m.image_positions(tgt.positions(), tgt.triangles());
        let marks = image_flips(src.triangles(), &m.target_face, &img, tgt.positions(), tgt.triangles());
        let ears = marks.iter().zip(&ear_face).filter(|(&b, &e)| b && e).count();
        (ears, marks.iter().filter(|&&b| b).count() - ears)
    };
    let ear_check = h.report.checks.iter().find(|c| c.name == "registration_ear_faces_oriented").expect("ear check");
    assert!(ear_check.pass, "{:?}", ear_check.detail);
    let (now, rest) = folds(&h.map);
    assert_eq!(now, 0, "{}", summary(&h));
    // planted: the old ear images (the Euclidean baseline's)
    let mut kept = vec![false; src.n_vertices()];
    for v in &trim.to_original {
        kept[v.idx()] = true;
    }
    let mut old = h.map.clone();
    for v in (0..src.n_vertices()).filter(|&v| !kept[v]) {
        old.target_face[v] = e.map.target_face[v];
        old.barycentric[v] = e.map.barycentric[v];
    }
    let (before, rest_before) = folds(&old);
    eprintln!("{} ear faces: folded {before} with the Euclidean ear images, {now} now; other faces marked by the 3D rule: {rest} ({rest_before} before)", trim.removed_faces.len());
    assert_eq!(rest, rest_before, "the ear placement must only move ear vertices");
    assert!(before > 0, "the Euclidean ear images should fold some ear faces");
}

/// The map's bits: faces, weights, cross ratios (none here), energies, and every check value.
fn landmarked_bits(r: &Registration) -> Vec<u64> {
    let mut out: Vec<u64> = r.map.target_face.iter().map(|&f| f as u64).collect();
    out.extend(r.map.barycentric.iter().flat_map(|b| b.iter().map(|x| x.to_bits())));
    r.map.cross_ratio.iter().flatten().for_each(|z| out.extend([z.re.to_bits(), z.im.to_bits()]));
    out.extend(r.energy.iter().map(|e| e.to_bits()));
    out.extend(r.report.checks.iter().map(|c| c.value.to_bits()));
    out
}

/// Determinism across thread counts on a landmarked pair: the Euclidean baseline, both
/// surfaces' ears/cut/hyperbolic metric and the target's chart atlas run side by side
/// (`rayon::join`), the target disk map beside the source's free disk map; one and two rayon
/// threads give the same bits (map, energies, check values). Planted: one weight one ulp off
/// is told apart by the same comparison.
#[test]
fn one_and_two_threads_give_identical_bits_on_a_landmarked_pair() {
    let pair = landmarked_pair(&read("face.off"), &PairParams::default()).unwrap();
    let p = params(&pair, Method::Hyperbolic);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
        pool.install(|| register(&pair.source, &pair.target, &p)).expect("registration")
    };
    let (a, b) = (run(1), run(2));
    assert!(a.report.checks.iter().all(|c| c.pass), "{}", summary(&a));
    assert_eq!(a.sweeps, b.sweeps);
    let (ba, bb) = (landmarked_bits(&a), landmarked_bits(&b));
    assert_eq!(ba.len(), bb.len());
    let differing = ba.iter().zip(&bb).filter(|(x, y)| x != y).count();
    assert_eq!(differing, 0, "{differing} words differ between 1 and 2 threads");
    let mut c = b.clone();
    c.map.barycentric[17][1] = f64::from_bits(c.map.barycentric[17][1].to_bits() + 1);
    assert_ne!(landmarked_bits(&c), ba, "the bit comparison must see a one-ulp change");
}
