//! The heat-diffusion metric (Eq. 6.10): the formula against the matrix exponential, the
//! exact triangle-inequality check and its repair, quality, the TSV round trip, and the
//! module comparison of Fig. 50–51 (HDD < 2 % change when the handle is cut, Euclidean more).
use conformal::diffusion::colon::{synthetic_colon, ColonParams};
use conformal::diffusion::flatten::conformal_module_between;
use conformal::diffusion::handles::cut_along_loop;
use conformal::diffusion::hdd_metric::*;
use conformal::mesh::generate::open_cylinder;
use conformal::metric::EdgeLengths;
use conformal::report::CheckPolicy;
use conformal::{EdgeId, HalfEdgeMesh};
use nalgebra::DMatrix;

fn dense_laplacian(he: &HalfEdgeMesh, l: &EdgeLengths) -> DMatrix<f64> {
    let w = conformal::dec::laplace::cotan_weights(he, l).unwrap();
    let n = he.n_vertices();
    let mut m = DMatrix::<f64>::zeros(n, n);
    for (e, &we) in w.iter().enumerate() {
        let [a, b] = he.edge_vertices(EdgeId::from_idx(e));
        let (a, b) = (a.idx(), b.idx());
        m[(a, a)] += we;
        m[(b, b)] += we;
        m[(a, b)] -= we;
        m[(b, a)] -= we;
    }
    m
}

fn dense_eigen(m: &DMatrix<f64>) -> (Vec<f64>, Vec<Vec<f64>>) {
    let se = m.clone().symmetric_eigen();
    let mut idx: Vec<usize> = (0..m.nrows()).collect();
    idx.sort_by(|&i, &j| se.eigenvalues[i].total_cmp(&se.eigenvalues[j]));
    (idx.iter().map(|&i| se.eigenvalues[i]).collect(), idx.iter().map(|&i| se.eigenvectors.column(i).iter().copied().collect()).collect())
}

/// exp(A) by scaling and squaring with a Taylor series (independent of the eigen solve).
fn expm(a: &DMatrix<f64>) -> DMatrix<f64> {
    let norm = a.iter().fold(0.0f64, |m, x| m.max(x.abs())) * a.nrows() as f64;
    let s = (norm / 0.25).log2().ceil().max(0.0) as i32;
    let b = a / 2f64.powi(s);
    let n = a.nrows();
    let mut term = DMatrix::<f64>::identity(n, n);
    let mut sum = term.clone();
    for k in 1..30 {
        term = &term * &b / k as f64;
        sum += &term;
    }
    for _ in 0..s {
        sum = &sum * &sum;
    }
    sum
}

#[test]
fn formula_matches_the_heat_kernel_by_matrix_exponential() {
    let m = open_cylinder(1.0, 1.5, 10, 5).unwrap();
    let he = HalfEdgeMesh::new(&m).unwrap();
    let l = EdgeLengths::from_positions(&he, m.positions()).unwrap();
    let lap = dense_laplacian(&he, &l);
    let (ev, vecs) = dense_eigen(&lap);
    let t = 0.7;
    let d = hdd_edge_lengths(&he, &ev, &vecs, t).unwrap();
    // d² = K(p,p) + K(q,q) − 2K(p,q), K = exp(−2tL) (the constant mode cancels)
    let k = expm(&(-2.0 * t * &lap));
    let mut worst = 0.0f64;
    for (e, de) in d.iter().enumerate() {
        let [p, q] = he.edge_vertices(EdgeId::from_idx(e));
        let (p, q) = (p.idx(), q.idx());
        let d2 = k[(p, p)] + k[(q, q)] - 2.0 * k[(p, q)];
        worst = worst.max((de * de - d2).abs() / d2);
    }
    assert!(worst < 1e-9, "relative error {worst:e}");
    // planted defect: the wrong time (t instead of 2t in the exponent) is caught
    let wrong = hdd_edge_lengths(&he, &ev, &vecs, t / 2.0).unwrap();
    let [p, q] = he.edge_vertices(EdgeId(0));
    let d2 = k[(p.idx(), p.idx())] + k[(q.idx(), q.idx())] - 2.0 * k[(p.idx(), q.idx())];
    assert!((wrong[0] * wrong[0] - d2).abs() / d2 > 1e-3);
}

#[test]
fn quality_is_one_for_equilateral_and_small_for_slivers() {
    assert!((triangle_quality([1.0, 1.0, 1.0]) - 1.0).abs() < 1e-15);
    assert!((triangle_quality([3.0, 4.0, 5.0]) - 0.8).abs() < 1e-12); // 2r/R = 2·1/2.5
    assert_eq!(triangle_quality([1.0, 1.0, 2.0]), 0.0);
    assert!(triangle_quality([1.0, 1.0, 1.99]) < 0.1);
}

/// Planted defect: eigen data with one mode linear in x collapses every face onto a line
/// (a = b + c exactly for the vertex-id mode): the exact check fails without the repair (error carrying the
/// report); the repair fixes every face, counted in the report.
#[test]
fn planted_defect_collapsed_metric_fails_triangle_inequality_and_repair_fixes_it() {
    let m = open_cylinder(1.0, 1.5, 10, 5).unwrap();
    let he = HalfEdgeMesh::new(&m).unwrap();
    let n = he.n_vertices();
    let ev = vec![0.0, 0.0];
    // one mode = the vertex id: every face (i, j, k) gets lengths |i−j|, |j−k|, |i−k| with the
    // largest the exact sum of the others (integers: the sums are exact)
    let xs: Vec<f64> = (0..n).map(|v| v as f64).collect();
    let vecs = vec![vec![1.0; n], xs];
    let e = hdd_metric_from_eigen(&he, &ev, &vecs, &HddParams { repair: false, ..Default::default() }).unwrap_err();
    let f = e.check_failure().expect("check failure");
    assert!(f.failed().iter().any(|c| c.name == "triangle_inequality"));
    let (hm, rep) = hdd_metric_from_eigen(&he, &ev, &vecs, &HddParams::default()).expect("repaired metric passes");
    assert!(!hm.repaired_faces.is_empty());
    assert!(rep.all_passed());
    assert_eq!(rep.measurements.iter().find(|x| x.name == "repaired_faces").unwrap().value, hm.repaired_faces.len() as f64);
    for ff in 0..he.n_faces() {
        let l = hm.lengths.face_lengths(&he, conformal::FaceId::from_idx(ff));
        assert!(conformal::exact::euclidean_triangle_inequality(l[0], l[1], l[2]));
    }
}

#[test]
fn metric_tsv_round_trip_and_errors() {
    let m = open_cylinder(1.0, 1.0, 8, 3).unwrap();
    let he = HalfEdgeMesh::new(&m).unwrap();
    let l = EdgeLengths::from_positions(&he, m.positions()).unwrap();
    let dir = std::env::temp_dir().join(format!("hdd_tsv_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("m.tsv");
    write_metric_tsv(&p, &he, l.as_slice(), "test").unwrap();
    let r = read_metric_tsv(&p, &he).unwrap();
    assert_eq!(r.as_slice(), l.as_slice());
    let text = std::fs::read_to_string(&p).unwrap();
    let bad = text.replacen("\t0\t1\t", "\t0\t5\t", 1);
    std::fs::write(&p, bad).unwrap();
    assert!(read_metric_tsv(&p, &he).is_err());
    let lines: Vec<&str> = text.lines().collect();
    std::fs::write(&p, lines[..lines.len() - 1].join("\n")).unwrap();
    let e = read_metric_tsv(&p, &he).unwrap_err();
    assert!(e.to_string().contains("no length"), "{e}");
}

#[test]
fn spectrum_metric_on_a_colon_is_valid_and_conventions_differ() {
    let c = synthetic_colon(&ColonParams { n_around: 24, n_along: 80, handles: 1, ..Default::default() }).unwrap();
    let he = HalfEdgeMesh::new(&c.mesh).unwrap();
    let eu = EdgeLengths::from_positions(&he, c.mesh.positions()).unwrap();
    let (a, ra) = hdd_metric(&he, &eu, &HddParams::default()).unwrap();
    assert!(ra.all_passed());
    assert!(a.good_fraction > 0.5, "good fraction {}", a.good_fraction);
    let (b, _) = hdd_metric(&he, &eu, &HddParams { convention: HddConvention::MassNormalized, t: 0.05, ..Default::default() }).unwrap();
    assert_eq!(b.lengths.len(), a.lengths.len());
}

/// Fig. 50–51: the conformal module of a colon with one handle, before and after cutting the
/// handle open along a ring of its tube (the metric of every edge kept): with the heat
/// diffusion metric the handle conducts nothing (change < 2 %), with the Euclidean metric it
/// does (larger change).
#[test]
fn module_change_when_the_handle_is_cut_hdd_below_two_percent_euclidean_more() {
    let p = ColonParams { n_around: 24, n_along: 90, handles: 1, span: 3, seed: 2, ..Default::default() };
    let c = synthetic_colon(&p).unwrap();
    let he = HalfEdgeMesh::new(&c.mesh).unwrap();
    let eu = EdgeLengths::from_positions(&he, c.mesh.positions()).unwrap();
    let (hm, _) = hdd_metric(&he, &eu, &HddParams::default()).unwrap();
    let tube = &c.handles[0].tube_vertices;
    let mid = tube.len() / 8; // ring index in the middle of the tube
    let ring = &tube[4 * mid..4 * mid + 4];
    let cut = cut_along_loop(&c.mesh, ring).unwrap();
    let hc = HalfEdgeMesh::new(&cut.mesh).unwrap();
    assert_eq!(hc.genus(), Some(0));
    assert_eq!(hc.boundary_loops().len(), 4);
    let ends = |h: &HalfEdgeMesh| {
        let find = |v: u32| (0..h.boundary_loops().len()).find(|&i| h.boundary_loop_vertices(i).iter().any(|x| x.0 == v)).unwrap();
        (find(0), find((p.n_along * p.n_around) as u32))
    };
    let (a0, a1) = ends(&he);
    let (b0, b1) = ends(&hc);
    let carry = |l: &EdgeLengths| EdgeLengths::new_unchecked(&hc, cut.edge_source.iter().map(|&e| l.as_slice()[e as usize]).collect()).unwrap();
    let m_eu = (conformal_module_between(&he, &eu, a0, a1).unwrap(), conformal_module_between(&hc, &carry(&eu), b0, b1).unwrap());
    let m_hd = (conformal_module_between(&he, &hm.lengths, a0, a1).unwrap(), conformal_module_between(&hc, &carry(&hm.lengths), b0, b1).unwrap());
    let ch_eu = (m_eu.1 / m_eu.0 - 1.0).abs();
    let ch_hd = (m_hd.1 / m_hd.0 - 1.0).abs();
    println!("module euclidean {:.6} -> {:.6} ({:.3} %), hdd {:.6} -> {:.6} ({:.3} %)", m_eu.0, m_eu.1, 100.0 * ch_eu, m_hd.0, m_hd.1, 100.0 * ch_hd);
    assert!(ch_hd < 0.02, "HDD change {ch_hd}");
    assert!(ch_eu > ch_hd, "Euclidean {ch_eu} vs HDD {ch_hd}");
    let _ = CheckPolicy::Gate;
}

/// Fig. 52 vs ours: the Ricci flow of a colon with handles goes hyperbolic (χ < 0: no flat
/// rectangle exists), while after our detection and removal the same colon is a cylinder
/// that uniformizes flat (χ = 0).
#[test]
fn ricci_flow_of_a_noisy_colon_goes_hyperbolic_ours_is_flat_after_removal() {
    use conformal::diffusion::handles::{colon_pipeline, HandleParams};
    use conformal::hyperbolic::cosine_law::Geometry;
    use conformal::ricci::uniformize::{uniformize, UniformizeParams};
    let c = synthetic_colon(&ColonParams { n_around: 16, n_along: 60, handles: 2, n_polyps: 1, min_separation: 6, ..Default::default() }).unwrap();
    let he = HalfEdgeMesh::new(&c.mesh).unwrap();
    let eu = EdgeLengths::from_positions(&he, c.mesh.positions()).unwrap();
    let up = UniformizeParams { policy: CheckPolicy::Lenient, with_layout: false, ..Default::default() };
    let u = uniformize(&he, &eu, &up).expect("ricci flow runs");
    assert_eq!(u.geometry, Geometry::Hyperbolic, "χ = {}", he.euler_characteristic());
    let (pl, rep) = colon_pipeline(&c.mesh, Some(&HddParams::default()), &HandleParams::default()).expect("pipeline passes");
    assert!(rep.all_passed());
    assert_eq!(pl.removal.genus_after, 0);
    let he2 = HalfEdgeMesh::new(&pl.removal.mesh).unwrap();
    let l2 = EdgeLengths::from_positions(&he2, pl.removal.mesh.positions()).unwrap();
    let u2 = uniformize(&he2, &l2, &up).expect("ricci flow runs");
    assert_eq!(u2.geometry, Geometry::Euclidean);
    assert!(pl.rectangle.module.is_some_and(|m| m > 0.0));
}

/// `read_metric_tsv` (flatten --metric, handles) and `conformal verify --metric` share one
/// lexical rule (`parse_metric_rows`): comments, an optional header, 3 or 4 columns, finite
/// lengths, the per-vertex-factor hint; only positivity and mesh membership are the readers'.
#[test]
fn metric_files_follow_one_lexical_rule() {
    use conformal::diffusion::hdd_metric::parse_metric_rows;
    let rows = parse_metric_rows("# c\nedge v0 v1 length\n0 0 1 1.5\n2 3 0.5 # x\n").unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!((rows[1].line, rows[1].v0, rows[1].v1, rows[1].length), (4, 2, 3, 0.5));
    assert!(parse_metric_rows("u\n0.1\n").unwrap_err().1.contains("per-vertex conformal factor"));
    assert_eq!(parse_metric_rows("edge v0 v1 length\n0 0 1 nan\n").unwrap_err().0, 2);
    assert_eq!(parse_metric_rows("0 1 2 3 4\n").unwrap_err().0, 1);
    assert!(parse_metric_rows("0 -1 2\n").unwrap_err().1.contains("non-negative integer"));
    assert!(parse_metric_rows("# only a comment\n").is_err());
    // a negative length is lexically valid: verify reports it through its exact triangle check
    assert_eq!(parse_metric_rows("0 1 -1\n").unwrap()[0].length, -1.0);
}
