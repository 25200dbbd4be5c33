//! The hyperbolic registration (issue 12, first must-show row and the bad-input rows):
//! eight.off → its midpoint subdivision rotated, translated and uniformly scaled (the
//! harmonic map between isometric hyperbolic surfaces in the identity class is the isometry:
//! vertex i ↦ vertex i); eight.off → eight.nf7k.off; typed errors for a topology mismatch and
//! unsupported inputs; the gate on a planted failing check.
use conformal::mesh::generate::midpoint_subdivide;
use conformal::registration::{register, Method, RegisterError, RegisterParams, Registration};
use conformal::Mesh;
use std::sync::OnceLock;

const EIGHT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/meshes/eight.off");
const NF7K: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/meshes/eight.nf7k.off");
const TORUS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/meshes/torus.off");

mod support_register;
use support_register::{moved, read};

fn dump(r: &Registration) {
    for c in r.report.all_checks() {
        eprintln!("check {} {:.3e} <= {:.1e} {}", c.name, c.value, c.tolerance, c.pass);
    }
    for m in &r.report.measurements {
        eprintln!("measure {} {:.6e} {}", m.name, m.value, m.detail);
    }
    for t in &r.report.timings {
        eprintln!("time {} {:.3}", t.stage, t.seconds);
    }
    eprintln!("energy {:?}", r.energy);
}

struct Case {
    target: Mesh,
    reg: Registration,
}

fn subdivided_case() -> &'static Case {
    static C: OnceLock<Case> = OnceLock::new();
    C.get_or_init(|| {
        let src = read(EIGHT);
        let target = moved(&midpoint_subdivide(&src).expect("subdivide"));
        let reg = match register(&src, &target, &RegisterParams::default()) {
            Ok(r) => r,
            Err(e) => {
                if let RegisterError::CheckFailed(f) = &e {
                    for c in f.report.all_checks() {
                        eprintln!("check {} {:.3e} <= {:.1e} {}", c.name, c.value, c.tolerance, c.pass);
                    }
                    for m in &f.report.measurements {
                        eprintln!("measure {} {:.6e} {}", m.name, m.value, m.detail);
                    }
                }
                panic!("registration failed: {e}");
            }
        };
        Case { target, reg }
    })
}

#[test]
fn eight_to_its_moved_subdivision_is_the_isometry() {
    let c = subdivided_case();
    let r = &c.reg;
    dump(r);
    assert_eq!(r.method, Method::Hyperbolic);
    assert_eq!(r.flipped_faces, 0);
    assert!(r.bijective);
    assert!(r.report.all_passed());
    // vertex i ↦ vertex i (the subdivision keeps the original vertices first)
    let img = r.map.image_positions(c.target.positions(), c.target.triangles());
    let tp = c.target.positions();
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in tp {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let diag = ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt();
    let worst = img
        .iter()
        .enumerate()
        .map(|(i, p)| ((p[0] - tp[i][0]).powi(2) + (p[1] - tp[i][1]).powi(2) + (p[2] - tp[i][2]).powi(2)).sqrt() / diag)
        .fold(0.0f64, f64::max);
    eprintln!("worst distance to the true corresponding point / bbox diagonal: {worst:.3e}");
    assert!(worst < 0.01, "{worst}");
}

#[test]
fn energy_is_monotone_and_the_map_has_the_mean_value_property() {
    let r = &subdivided_case().reg;
    assert!(r.energy.windows(2).all(|w| w[1] <= w[0]), "{:?}", r.energy);
    assert_eq!(r.energy.len(), r.sweeps + 1);
    let mv = r.report.check("registration_mean_value").expect("mean value check");
    assert!(mv.pass && mv.value <= 4.0 * RegisterParams::default().tolerance.max(1e-11), "{mv:?}");
    assert!(r.report.check("registration_energy_monotone").is_some_and(|c| c.pass));
}

#[test]
fn eight_to_eight_nf7k_is_certified_and_its_distortion_reported() {
    let src = read(EIGHT);
    let tgt = read(NF7K);
    let r = match register(&src, &tgt, &RegisterParams::default()) {
        Ok(r) => r,
        Err(RegisterError::CheckFailed(f)) => {
            for c in f.failed() {
                eprintln!("{}", conformal::report::failed_check_line(c));
            }
            panic!("checks failed");
        }
        Err(e) => panic!("{e}"),
    };
    dump(&r);
    assert_eq!(r.flipped_faces, 0);
    assert_eq!(r.flipped_area_ratio, 0.0);
    assert!(r.bijective);
    for name in ["log_area_ratio_p05", "log_area_ratio_median", "log_area_ratio_p95", "angle_distortion_mean", "angle_distortion_max"] {
        assert!(r.report.measurements.iter().any(|m| m.name == name && m.value.is_finite()), "{name}");
    }
    assert!(r.energy.windows(2).all(|w| w[1] <= w[0]));
    // every source vertex is mapped into a target face with weights summing to 1
    assert_eq!(r.map.len(), src.n_vertices());
    for (f, b) in r.map.target_face.iter().zip(&r.map.barycentric) {
        assert!((*f as usize) < tgt.n_faces());
        assert!((b[0] + b[1] + b[2] - 1.0).abs() < 1e-12 && b.iter().all(|x| (0.0..=1.0).contains(x)));
    }
}

#[test]
fn different_topology_is_a_typed_error() {
    let e = register(&read(EIGHT), &read(TORUS), &RegisterParams::default()).expect_err("genus 2 vs genus 1");
    assert!(matches!(e, RegisterError::TopologyMismatch(ref d) if d.contains("genus Some(2)") && d.contains("genus Some(1)")), "{e}");
    // the same topology but genus 1 (no hyperbolic metric): unsupported, named
    let t = read(TORUS);
    let e = register(&t, &t, &RegisterParams::default()).expect_err("torus");
    assert!(matches!(e, RegisterError::Unsupported { method: "hyperbolic", .. }), "{e}");
}

/// Landmarks on a closed surface go to `registration::landmarked`, whose initial
/// correspondence (the Euclidean baseline) needs disks: a named refusal.
#[test]
fn landmarks_on_closed_surfaces_are_refused_naming_the_initial_correspondence() {
    let m = read(EIGHT);
    let lm = conformal::topology::landmarks::Landmark {
        name: Some("a".into()),
        kind: conformal::topology::landmarks::LandmarkKind::Slit,
        vertices: vec![conformal::VertexId(0), conformal::VertexId(1)],
        line: 0,
    };
    let p = RegisterParams { landmarks_src: vec![lm.clone()], landmarks_tgt: vec![lm], ..RegisterParams::default() };
    let e = register(&m, &m, &p).expect_err("closed surface with landmarks");
    assert!(matches!(e, RegisterError::Unsupported { .. } | RegisterError::Landmark(_)), "{e}");
}

#[test]
fn an_unconverged_diffusion_fails_the_gate_and_lenient_returns_it() {
    let src = read(EIGHT);
    let tgt = moved(&midpoint_subdivide(&src).expect("subdivide"));
    // planted: one sweep cannot reach 1e-9
    let p = RegisterParams { max_sweeps: 1, ..RegisterParams::default() };
    let Err(RegisterError::CheckFailed(f)) = register(&src, &tgt, &p) else { panic!("expected a failed check") };
    let names: Vec<&str> = f.failed().iter().map(|c| c.name.as_str()).collect();
    assert!(names.contains(&"registration_converged"), "{names:?}");
    assert!(f.result::<Registration>().is_some_and(|r| r.sweeps == 1));
    let lenient = RegisterParams { policy: conformal::report::CheckPolicy::Lenient, ..p };
    let r = register(&src, &tgt, &lenient).expect("lenient returns the result");
    assert!(!r.report.all_passed() && r.sweeps == 1);
}

#[test]
fn a_wrong_edge_class_breaks_the_face_relation() {
    use conformal::registration::correspondence::{face_relations, initial_correspondence, transfer_edges, TargetCover};
    use conformal::registration::geodesics::Charts;
    let src = read(EIGHT);
    let tgt = moved(&midpoint_subdivide(&src).expect("subdivide"));
    let hs = conformal::HalfEdgeMesh::new(&src).expect("src");
    let ht = conformal::HalfEdgeMesh::new(&tgt).expect("tgt");
    let l0 = conformal::metric::EdgeLengths::from_positions(&ht, tgt.positions()).expect("lengths");
    let ut = conformal::ricci::uniformize::uniformize(&ht, &l0, &Default::default()).expect("uniformize");
    let (lt, gt) = (ut.layout.as_ref().expect("layout"), ut.group.as_ref().expect("group"));
    let charts = Charts::new(lt, gt).expect("charts");
    let cover = TargetCover::new(&charts).expect("cover");
    let init = initial_correspondence(src.positions(), tgt.positions()).expect("correspondence");
    // the subdivision keeps the original vertices first: the nearest point is the identity
    assert!(init.target_vertex.iter().enumerate().all(|(i, &u)| u as usize == i));
    let mut tr = transfer_edges(&hs, &init.target_vertex, &cover, 10_000).expect("transfer");
    let ok = face_relations(&hs, &tr);
    assert!(ok.iter().all(|&r| r < conformal::registration::harmonic::FACE_RELATION_TOLERANCE), "{:?}", ok.iter().cloned().fold(0.0, f64::max));
    // planted: edge 5's class composed with a deck generator
    tr.holonomy[5] = tr.holonomy[5].compose(&gt.generators[0].map);
    let bad = face_relations(&hs, &tr);
    let failing: Vec<usize> = (0..bad.len()).filter(|&f| bad[f] > 0.1).collect();
    let [a, b] = hs.edge_vertices(conformal::EdgeId(5));
    assert_eq!(failing.len(), 2, "the two faces of edge 5 ({} – {})", a.idx(), b.idx());
}

/// The sweep count does not grow with the mesh (issue 12 item 4): the Newton diffusion takes
/// the same number of sweeps for eight → moved subdivision at 766 and at 3070 source
/// vertices (the bench adds 12k and 49k: 4 sweeps each).
#[test]
fn sweeps_do_not_grow_under_subdivision() {
    let e0 = read(EIGHT);
    let e1 = midpoint_subdivide(&e0).expect("subdivide");
    let e2 = midpoint_subdivide(&e1).expect("subdivide");
    let a = register(&e0, &moved(&e1), &RegisterParams::default()).expect("766");
    let b = register(&e1, &moved(&e2), &RegisterParams::default()).expect("3070");
    eprintln!("sweeps: {} at {} vertices, {} at {} vertices", a.sweeps, e0.n_vertices(), b.sweeps, e1.n_vertices());
    assert!(b.sweeps <= a.sweeps + 1, "{} -> {}", a.sweeps, b.sweeps);
    assert!(b.bijective && b.flipped_faces == 0);
}

/// Paired loops check the transferred classes: the source's tree–cotree generator loops on
/// eight.off paired with the same loops on its subdivision (every edge a–b becomes a–m–b)
/// pass; the same loops paired crosswise (generator 0 with generator 2, translation lengths
/// 1.13 vs 3.26) are refused naming the loop.
#[test]
fn paired_loops_check_the_transferred_classes() {
    use conformal::topology::landmarks::{Landmark, LandmarkKind};
    use conformal::VertexId;
    let src = read(EIGHT);
    let sub = midpoint_subdivide(&src).expect("subdivide");
    let tgt = moved(&sub);
    let hs = conformal::HalfEdgeMesh::new(&src).expect("src");
    let l0 = conformal::metric::EdgeLengths::from_positions(&hs, src.positions()).expect("lengths");
    let us = conformal::ricci::uniformize::uniformize(&hs, &l0, &Default::default()).expect("uniformize");
    let lay = us.layout.as_ref().expect("layout");
    let loops: Vec<Vec<u32>> = lay.generators.genus_loops.iter().map(|lp| lp.iter().map(|&h| lay.mesh.tail(h).0).collect()).collect();
    let ht = conformal::HalfEdgeMesh::new(&sub).expect("sub");
    let n0 = src.n_vertices() as u32;
    let mid = |a: u32, b: u32| -> u32 {
        let na: Vec<u32> = ht.outgoing(VertexId(a)).map(|h| ht.head(h).0).filter(|&v| v >= n0).collect();
        ht.outgoing(VertexId(b)).map(|h| ht.head(h).0).find(|v| na.contains(v)).expect("midpoint")
    };
    let lm = |vs: Vec<u32>| Landmark { name: None, kind: LandmarkKind::Loop, vertices: vs.into_iter().map(VertexId).collect(), line: 0 };
    let on_sub = |lp: &[u32]| -> Vec<u32> { (0..lp.len()).flat_map(|j| [lp[j], mid(lp[j], lp[(j + 1) % lp.len()])]).collect() };
    let ls: Vec<Landmark> = loops.iter().map(|l| lm(l.clone())).collect();
    let lt: Vec<Landmark> = loops.iter().map(|l| lm(on_sub(l))).collect();
    let p = RegisterParams { loops_src: ls.clone(), loops_tgt: lt.clone(), ..RegisterParams::default() };
    let r = register(&src, &tgt, &p).expect("matching loops");
    let gap = r.report.measurements.iter().find(|m| m.name == "paired_loop_trace_gap").expect("measured").value;
    assert!(gap < 1e-9, "{gap}");
    // planted: crosswise pairing
    let mut lt2 = lt.clone();
    lt2.swap(0, 2);
    let e = register(&src, &tgt, &RegisterParams { loops_src: ls, loops_tgt: lt2, ..RegisterParams::default() }).expect_err("crossed loops");
    assert!(matches!(e, RegisterError::Correspondence(ref d) if d.contains("paired loop 0")), "{e}");
}

/// Bit patterns of a map (face, barycentric weights, cross ratios), for exact comparison.
fn map_bits(r: &Registration) -> Vec<u64> {
    let m = &r.map;
    let mut out: Vec<u64> = m.target_face.iter().map(|&f| f as u64).collect();
    out.extend(m.barycentric.iter().flat_map(|b| b.map(f64::to_bits)));
    if let Some(c) = &m.cross_ratio {
        out.extend(c.iter().flat_map(|z| [z.re.to_bits(), z.im.to_bits()]));
    }
    out.extend(r.energy.iter().map(|e| e.to_bits()));
    out
}

/// Determinism across thread counts: the two uniformizations (with the source-only work
/// beside them) run side by side and the diffusion's edge terms in parallel, yet one and two
/// rayon threads give the same map bits (faces, weights, cross ratios, energies) on
/// eight.off → eight.nf7k.off. Planted: one weight moved by one ulp is told apart by the
/// same comparison.
#[test]
fn one_and_two_threads_give_identical_map_bits() {
    let (src, tgt) = (read(EIGHT), moved(&read(NF7K)));
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
        pool.install(|| register(&src, &tgt, &RegisterParams::default())).expect("registration")
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.sweeps, b.sweeps);
    let (ba, bb) = (map_bits(&a), map_bits(&b));
    assert_eq!(ba.len(), bb.len());
    let differing = ba.iter().zip(&bb).filter(|(x, y)| x != y).count();
    assert_eq!(differing, 0, "{differing} words differ between 1 and 2 threads");
    // planted: one barycentric weight one ulp off
    let mut c = b.clone();
    c.map.barycentric[17][1] = f64::from_bits(c.map.barycentric[17][1].to_bits() + 1);
    assert_ne!(map_bits(&c), ba, "the bit comparison must see a one-ulp change");
}
