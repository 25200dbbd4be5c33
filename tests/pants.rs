//! Pants decompositions with geodesic boundaries and right-angled hexagons (issue 11 items
//! 3–7): eight.off (genus 2), its midpoint subdivision along the same classes, the built-in
//! genus-3 surface; planted defects.
use conformal::metric::EdgeLengths;
use conformal::registration::pants::{decompose, polyline_segments, vertex_loop_holonomies, PantsDecomposition, PantsParams};
use conformal::registration::PantsError;
use conformal::ricci::uniformize::{uniformize, Uniformization, UniformizeParams};
use conformal::HalfEdgeMesh;
use std::f64::consts::PI;
use std::sync::OnceLock;

const EIGHT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/meshes/eight.off");

fn uniformized(m: &conformal::Mesh) -> Uniformization {
    let he = HalfEdgeMesh::new(m).expect("connectivity");
    let l0 = EdgeLengths::from_positions(&he, m.positions()).expect("lengths");
    uniformize(&he, &l0, &UniformizeParams::default()).expect("hyperbolic uniformization")
}

struct Case {
    mesh: conformal::Mesh,
    u: Uniformization,
    d: PantsDecomposition,
}

fn eight() -> &'static Case {
    static C: OnceLock<Case> = OnceLock::new();
    C.get_or_init(|| {
        let mesh = conformal::mesh::io::read(std::path::Path::new(EIGHT)).expect("eight.off");
        let u = uniformized(&mesh);
        let d = match decompose(&u, Some(mesh.positions()), &PantsParams::default()) {
            Ok(d) => d,
            Err(PantsError::CheckFailed(f)) => {
                for c in f.failed() {
                    eprintln!("FAILED {}", conformal::report::failed_check_line(c));
                }
                panic!("checks failed");
            }
            Err(e) => panic!("{e}"),
        };
        Case { mesh, u, d }
    })
}

#[test]
fn eight_two_pants_three_geodesics_four_hexagons() {
    let c = eight();
    let d = &c.d;
    for ch in d.report.all_checks() {
        eprintln!("{} {:.3e} <= {:.1e} {}", ch.name, ch.value, ch.tolerance, ch.pass);
    }
    for n in &d.report.notes {
        eprintln!("note: {n}");
    }
    assert!(d.report.all_passed());
    assert_eq!(d.pants.len(), 2);
    assert_eq!(d.curves.len(), 3);
    let hexes: Vec<_> = d.pants.iter().flat_map(|p| p.hexagons.hexagons.iter()).collect();
    assert_eq!(hexes.len(), 4);
    for h in &hexes {
        for a in h.angles {
            assert!((a - PI / 2.0).abs() < 1e-8, "angle {a}");
        }
    }
    for p in &d.pants {
        for r in &p.hexagons.reports {
            assert!(r.max_law_residual <= 1e-8, "law {}", r.max_law_residual);
        }
    }
    let total: f64 = d.pants.iter().map(|p| p.area).sum();
    assert!((total - 4.0 * PI).abs() < 1e-8, "total area {total}");
    // the README's figures for eight.off, asserted at most 2x above them
    let worst = |suffix: &str| d.report.all_checks().iter().filter(|c| c.name.ends_with(suffix)).map(|c| c.value).fold(0.0, f64::max);
    // (lifts conjugated with 256-bit products of the pairings and the walk's own loop
    // holonomy: relation 1.5e-14 and congruence 7.5e-13, down from 7.4e-11 and 6.7e-9 with
    // f64 deck charts and the word's holonomy, which fail these bounds)
    assert!(worst("_angles") < 1.2e-13, "angles {}", worst("_angles"));
    assert!(worst("_law") < 5e-14, "law {}", worst("_law"));
    assert!(worst("_relation") < 3e-14, "relation {}", worst("_relation"));
    assert!(worst("_congruence") < 1.5e-12, "congruence {}", worst("_congruence"));
    assert!(worst("total_area") < 7.2e-15, "total area {}", worst("total_area"));
    assert!(worst("_length") < 4e-13, "traced lengths {}", worst("_length"));
    for cv in &d.curves {
        eprintln!("curve {:?} length {:.12} segments {}", cv.word, cv.length, cv.geodesic.segments.len());
    }
    let _ = &c.u;
    let _ = &c.mesh;
}

fn expect_ok(r: Result<PantsDecomposition, PantsError>) -> PantsDecomposition {
    match r {
        Ok(d) => d,
        Err(PantsError::CheckFailed(f)) => {
            for c in f.failed() {
                eprintln!("FAILED {}", conformal::report::failed_check_line(c));
            }
            panic!("checks failed");
        }
        Err(e) => panic!("{e}"),
    }
}

/// The generator loops of eight.off as vertex cycles (based at its root).
fn eight_generator_vertex_loops(u: &Uniformization) -> Vec<Vec<u32>> {
    let lay = u.layout.as_ref().expect("layout");
    lay.generators.genus_loops.iter().map(|lp| lp.iter().map(|&h| lay.mesh.tail(h).0).collect()).collect()
}

#[test]
fn vertex_loop_holonomies_reproduce_the_deck_generators() {
    let c = eight();
    let loops = eight_generator_vertex_loops(&c.u);
    let g = vertex_loop_holonomies(&c.u, &loops).expect("holonomies");
    let charts = conformal::registration::geodesics::Charts::new(c.u.layout.as_ref().unwrap(), c.u.group.as_ref().unwrap()).unwrap();
    for (k, m) in g.iter().enumerate() {
        let d = conformal::registration::geodesics::matrix_distance(m, &charts.generators[k]);
        assert!(d < 1e-9, "generator {k}: {d}");
    }
}

#[test]
fn eight_and_its_midpoint_subdivision_agree_along_the_same_classes() {
    let c = eight();
    let sub = conformal::mesh::generate::midpoint_subdivide(&c.mesh).expect("subdivide");
    assert_eq!(sub.n_faces(), 4 * c.mesh.n_faces());
    let us = uniformized(&sub);
    // the same loops on the subdivided mesh: every edge a-b becomes a-m-b (m its midpoint,
    // the common neighbour of a and b numbered after the original vertices)
    let he = HalfEdgeMesh::new(&sub).expect("connectivity");
    let n0 = c.mesh.n_vertices() as u32;
    let mid = |a: u32, b: u32| -> u32 {
        let na: Vec<u32> = he.outgoing(conformal::VertexId(a)).map(|h| he.head(h).0).filter(|&v| v >= n0).collect();
        let m: Vec<u32> = he.outgoing(conformal::VertexId(b)).map(|h| he.head(h).0).filter(|v| na.contains(v)).collect();
        assert_eq!(m.len(), 1, "midpoint of {a}-{b}");
        m[0]
    };
    let loops: Vec<Vec<u32>> = eight_generator_vertex_loops(&c.u)
        .iter()
        .map(|lp| {
            let mut out = Vec::new();
            for i in 0..lp.len() {
                let (a, b) = (lp[i], lp[(i + 1) % lp.len()]);
                out.push(a);
                out.push(mid(a, b));
            }
            out
        })
        .collect();
    let gens = vertex_loop_holonomies(&us, &loops).expect("holonomies");
    let words: Vec<Vec<i32>> = c.d.curves.iter().map(|cv| cv.word.clone()).collect();
    let p = PantsParams { words, generators: Some(gens), ..Default::default() };
    let ds = expect_ok(decompose(&us, Some(sub.positions()), &p));
    assert_eq!(ds.pants.len(), 2);
    assert_eq!(ds.curves.len(), 3);
    for (a, b) in c.d.curves.iter().zip(&ds.curves) {
        let rel = (a.length - b.length).abs() / a.length;
        eprintln!("word {:?}: {:.9} vs subdivided {:.9} (relative {:.2e})", a.word, a.length, b.length, rel);
        assert!(rel < 0.01, "lengths differ by {rel}");
        assert!(rel < 4.6e-4, "the README says 2.3e-4 at most: {rel}");
    }
    let total: f64 = ds.pants.iter().map(|p| p.area).sum();
    assert!((total - 4.0 * PI).abs() < 1e-8, "total area {total}");
}

/// genus_surface(3, 16) (1980 vertices): 4 pants, 6 curves, 8 hexagons and their 8 hexagon
/// meshes, every check passing (gated run): the walks and the hexagons work in each face's own
/// frame with side pairings built from face frames (`Charts::face_frame_hp`), so the charts far
/// from the root no longer lose `ε/(1 − |z|)`; on this exactly symmetric mesh the seams pass
/// through mesh vertices up to rounding, and their crossings there are snapped to the vertices
/// (`registration::seams::SEAM_SNAP_TOLERANCE`; 8 crossings, within 8.5e-9 of their
/// vertices relative to the face size).
#[test]
fn genus3_four_pants_six_curves_eight_hexagons() {
    let m = conformal::mesh::generate::genus_surface(3, 16).expect("genus 3");
    let u = uniformized(&m);
    let d = expect_ok(decompose(&u, Some(m.positions()), &PantsParams::default()));
    for c in d.report.all_checks() {
        eprintln!("{} {:.3e} <= {:.1e} {}", c.name, c.value, c.tolerance, c.pass);
    }
    assert!(d.report.all_passed());
    assert_eq!(d.pants.len(), 4);
    assert_eq!(d.curves.len(), 6);
    assert_eq!(d.pants.iter().map(|p| p.hexagons.hexagons.len()).sum::<usize>(), 8);
    let meshes: usize = d.pants.iter().map(|p| p.hexagons.seams.as_ref().expect("seams traced and cut").meshes.len()).sum();
    assert_eq!(meshes, 8);
    let all = d.report.all_checks();
    assert_eq!(all.iter().filter(|c| c.name.contains("_hexmesh") && c.name.ends_with("_layout")).count(), 8);
    let snapped: usize = d.pants.iter().map(|p| p.hexagons.seams.as_ref().unwrap().snapped).sum();
    eprintln!("snapped crossings: {snapped}");
    for m in d.report.measurements.iter().filter(|m| m.name.contains("seams_")) {
        eprintln!("{} {:e}", m.name, m.value);
    }
    assert!(snapped > 0, "the symmetric mesh's seams pass through vertices: some crossings are snapped");
    for p in &d.pants {
        for (h, r) in p.hexagons.hexagons.iter().zip(&p.hexagons.reports) {
            assert!(h.angles.iter().all(|a| (a - PI / 2.0).abs() < 1e-8), "{:?}", h.angles);
            assert!(r.max_law_residual <= 1e-8, "law {}", r.max_law_residual);
        }
    }
    let total: f64 = d.pants.iter().map(|p| p.area).sum();
    assert!((total - 8.0 * PI).abs() < 1e-8, "total area {total} vs 8 pi");
    // the README's figures, at most 2x above them (with f64 deck charts and the word's
    // holonomy in the lifts: relation 1.1e-9, congruence 1.1e-7)
    let worst = |suffix: &str| all.iter().filter(|c| c.name.ends_with(suffix)).map(|c| c.value).fold(0.0, f64::max);
    assert!(worst("_relation") < 9.3e-13, "relation {}", worst("_relation"));
    assert!(worst("_hexagon_congruence") < 2.1e-9, "congruence {}", worst("_hexagon_congruence"));
    for n in &d.report.notes {
        eprintln!("note: {n}");
    }
}

/// Each pants' mesh, checks and hexagons are built in parallel (one pants per thread): on one
/// thread and on the default pool the decomposition is the same, bit for bit, in the same
/// report order.
#[test]
fn eight_pants_are_the_same_on_one_thread() {
    let c = eight();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("one-thread pool");
    let d1 = pool.install(|| expect_ok(decompose(&c.u, Some(c.mesh.positions()), &PantsParams::default())));
    let names = |d: &PantsDecomposition| d.report.checks.iter().map(|k| (k.name.clone(), k.value.to_bits())).collect::<Vec<_>>();
    assert_eq!(names(&d1), names(&c.d), "checks (names, values) differ between one thread and the pool");
    assert_eq!(d1.pants.len(), c.d.pants.len());
    for (a, b) in d1.pants.iter().zip(&c.d.pants) {
        assert_eq!(format!("{:?}", a.hexagons.hexagons), format!("{:?}", b.hexagons.hexagons));
        let (sa, sb) = (a.hexagons.seams.as_ref().expect("seams"), b.hexagons.seams.as_ref().expect("seams"));
        assert_eq!(sa.meshes.len(), 2);
        for (ma, mb) in sa.meshes.iter().zip(&sb.meshes) {
            assert_eq!(ma.triangles, mb.triangles);
            let bits = |m: &conformal::registration::seams::HexagonMesh| m.klein.iter().flat_map(|p| p.map(f64::to_bits)).collect::<Vec<u64>>();
            assert_eq!(bits(ma), bits(mb), "hexagon mesh Klein positions differ");
        }
    }
}

/// The pants of `genus_surface(3, 16)` do not depend on the metric's digits below the flow's
/// tolerance: the metric of the flow with stale-factor solves
/// (`RicciParams::stale_factor_solves`: the same Newton iterations, conformal factors within
/// ~1e-12) passes every check too (gated), and the 48 hexagon sides of the two decompositions
/// agree to 1e-9 (sorted: the tied curves may come in another order). With the lifts built
/// from f64 deck charts and the word's holonomy (before the 256-bit pairing products and the
/// walk's loop holonomy, `registration::hexagons`) that metric failed 21 checks, from
/// `pants2_relation` 4.0e-8 (against 6.7e-12 on the default metric) to hexagon half-lengths
/// 1.3e-4 off, and the sides differed by 1.8e-4.
#[test]
fn genus3_pants_do_not_depend_on_the_metric_below_the_flow_tolerance() {
    let m = conformal::mesh::generate::genus_surface(3, 16).expect("genus 3");
    let he = HalfEdgeMesh::new(&m).expect("connectivity");
    let l0 = EdgeLengths::from_positions(&he, m.positions()).expect("lengths");
    let sides = |stale_factor_solves: bool| {
        let u = uniformize(&he, &l0, &UniformizeParams { stale_factor_solves, ..Default::default() }).expect("hyperbolic uniformization");
        let d = expect_ok(decompose(&u, Some(m.positions()), &PantsParams::default()));
        assert!(d.report.all_passed());
        assert_eq!((d.pants.len(), d.curves.len()), (4, 6));
        let mut s: Vec<f64> = d.pants.iter().flat_map(|p| p.hexagons.hexagons.iter().flat_map(|h| h.sides)).collect();
        s.sort_by(f64::total_cmp);
        s
    };
    let (a, b) = (sides(false), sides(true));
    assert_eq!(a.len(), 48);
    let gap = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    eprintln!("hexagon sides on the two metrics: max difference {gap:.3e}");
    assert!(gap < 1e-9, "hexagon sides differ by {gap}");
}

/// The crossing fractions of `gd` recomputed the way the walk decided them before the face
/// frames: the axis of the f64 holonomy read in each face's *domain* coordinates (root
/// frame) against the face's domain corners in the Klein model.
fn root_frame_fractions(charts: &conformal::registration::geodesics::Charts, gd: &conformal::registration::geodesics::TracedGeodesic) -> conformal::registration::geodesics::TracedGeodesic {
    use conformal::hyperbolic::poincare::distance;
    use conformal::hyperbolic::C64;
    let mut g = gd.clone();
    let n = g.segments.len();
    let orient = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    for i in 0..n {
        let s = gd.segments[i];
        let ax = conformal::ricci::fuchsian::axis(&gd.local_holonomy(i)).expect("axis");
        let (u, v) = (ax.repelling, ax.attracting);
        let f = s.face.idx();
        let kx = s.exit.idx() - 3 * f;
        let (ka, kb) = (charts.klein(f, kx), charts.klein(f, (kx + 1) % 3));
        let (oa, ob) = (orient(u, v, ka), orient(u, v, kb));
        let t = (oa / (oa - ob)).clamp(0.0, 1.0);
        let x = C64::new(ka[0] + t * (kb[0] - ka[0]), ka[1] + t * (kb[1] - ka[1]));
        let z = x.scale(1.0 / (1.0 + (1.0 - x.norm_sqr()).max(0.0).sqrt()));
        let (pa, pb) = (charts.poincare(f, kx), charts.poincare(f, (kx + 1) % 3));
        let frac = (distance(pa, z) / distance(pa, pb)).clamp(0.0, 1.0);
        g.segments[i].exit_s = frac;
        g.segments[(i + 1) % n].entry_s = 1.0 - frac;
    }
    g
}

#[test]
fn planted_defects_fail_the_checks() {
    let c = eight();
    let d = &c.d;
    let lay = c.u.layout.as_ref().expect("layout");
    // a bent geodesic: move one crossing point along its side
    let mut segs = polyline_segments(&lay.mesh, &lay.lengths, &d.curves[0].geodesic);
    let ok = verify::pants::closed_polyline(&segs);
    assert!(ok.max_offset < 1e-10 && ok.max_turning_conditioned < 1e-8);
    let j = segs.iter().position(|s| s.exit.s > 0.2 && s.exit.s < 0.8).expect("a mid-side crossing");
    segs[j].exit.s += 0.01;
    let n = segs.len();
    let nx = (j + 1) % n;
    segs[nx].entry.s -= 0.01;
    let bent = verify::pants::closed_polyline(&segs);
    assert!(bent.max_offset > 1e-6 && bent.max_turning_conditioned > 1e-4, "{bent:?}");
    // a hexagon with one vertex moved
    let hx = &d.pants[0].hexagons;
    let mut v = hx.hexagons[0].poincare;
    v[3][0] += 1e-6;
    let r = verify::pants::hexagon(&v, [hx.boundary_lengths[hx.hexagons[0].boundary[0]], hx.boundary_lengths[hx.hexagons[0].boundary[1]], hx.boundary_lengths[hx.hexagons[0].boundary[2]]]);
    let failed: Vec<String> = r.checks("h_", 1e-8, 1e-8, 1e-8).into_iter().filter(|c| !c.pass).map(|c| c.name).collect();
    assert!(failed.contains(&"h_angles".to_string()) && failed.contains(&"h_law".to_string()), "{failed:?}");
    // a pants with a face removed is not a pants; a stretched face changes the area
    let p0 = &d.pants[0];
    assert!(verify::pants::pants_topology("t", &p0.triangles).pass);
    assert!(!verify::pants::pants_topology("t", &p0.triangles[1..]).pass);
    let mut fl = p0.face_lengths.clone();
    let big = (0..fl.len()).max_by(|&a, &b| fl[a][0].total_cmp(&fl[b][0])).expect("face");
    fl[big] = fl[big].map(|x| x * 1.01);
    assert!((verify::pants::total_area(&fl) - 2.0 * PI).abs() > 1e-6);
    // two copies of one curve are not a pants system: a typed error
    let w = d.curves[0].word.clone();
    let p = PantsParams { words: vec![w.clone(), w.clone(), w], ..Default::default() };
    match decompose(&c.u, None, &p) {
        Err(PantsError::NotEnoughCurves { found: 1, needed: 3, .. }) => {}
        other => panic!("expected NotEnoughCurves, got {:?}", other.map(|d| d.curves.len())),
    }
}

fn cli(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_conformal")).arg("pants").args(args).output().expect("run conformal")
}

#[test]
fn cli_report_follows_the_contract() {
    let dir = std::env::temp_dir().join(format!("conformal_pants_cli_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (r, png, obj) = (dir.join("r.json"), dir.join("p.png"), dir.join("o.obj"));
    let out = cli(&[EIGHT, "--report", r.to_str().unwrap(), "--png", png.to_str().unwrap(), "-o", obj.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&r).unwrap()).unwrap();
    assert_eq!(v["all_checks_passed"], serde_json::Value::Bool(true));
    let pants = v["pants"].as_array().unwrap();
    assert_eq!(pants.len(), 2);
    for p in pants {
        assert_eq!(p["boundaries"].as_array().unwrap().len(), 3);
        assert!(p["boundaries"][0]["length"].as_f64().unwrap() > 0.0);
        assert!((p["area"].as_f64().unwrap() - 2.0 * PI).abs() < 1e-8);
    }
    let curves = v["cutting_curves"].as_array().unwrap();
    assert_eq!(curves.len(), 3);
    assert!(curves.iter().all(|c| c["length"].as_f64().unwrap() > 0.0 && c["word"].is_string()));
    let hex = v["hexagons"].as_array().unwrap();
    assert_eq!(hex.len(), 4);
    for h in hex {
        let a = h["angles"].as_array().unwrap();
        assert_eq!(a.len(), 6);
        assert!(a.iter().all(|x| (x.as_f64().unwrap() - PI / 2.0).abs() < 1e-8));
        assert_eq!(h["sides"].as_array().unwrap().len(), 6);
    }
    let text = std::fs::read_to_string(&obj).unwrap();
    assert!(text.contains("g pants0") && text.contains("g pants1"));
    assert!(std::fs::metadata(&png).unwrap().len() > 1000);
    // a bad landmark file: a typed error naming the line, nothing written
    let bad = dir.join("bad.txt");
    std::fs::write(&bad, "# comment\nslit 0 999999\n").unwrap();
    let r2 = dir.join("r2.json");
    let out = cli(&[EIGHT, "--landmarks", bad.to_str().unwrap(), "--report", r2.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let msg = String::from_utf8_lossy(&out.stderr);
    assert!(msg.contains("line 2"), "{msg}");
    assert!(!r2.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn eight_nf7k_two_pants_three_geodesics_four_hexagons() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/meshes/eight.nf7k.off");
    let mesh = conformal::mesh::io::read(std::path::Path::new(path)).expect("eight.nf7k.off");
    let u = uniformized(&mesh);
    let d = expect_ok(decompose(&u, Some(mesh.positions()), &PantsParams::default()));
    assert_eq!((d.pants.len(), d.curves.len()), (2, 3));
    for p in &d.pants {
        for (h, r) in p.hexagons.hexagons.iter().zip(&p.hexagons.reports) {
            assert!(h.angles.iter().all(|a| (a - PI / 2.0).abs() < 1e-8), "{:?}", h.angles);
            assert!(r.max_law_residual <= 1e-8);
            // the README's figures (6.2e-13, 1.5e-12), at most 2x above
            assert!(r.max_angle_error < 1.3e-12 && r.max_law_residual < 3e-12, "{} {}", r.max_angle_error, r.max_law_residual);
        }
    }
    let total: f64 = d.pants.iter().map(|p| p.area).sum();
    assert!((total - 4.0 * PI).abs() < 1e-8, "total area {total}");
}

#[test]
fn a_failed_check_gates_and_carries_the_result() {
    let c = eight();
    // an angle tolerance of 0 cannot be met by f64 perpendiculars: the hexagon angle checks
    // fail, decompose returns CheckFailed with the report and the decomposition
    let p = PantsParams { angle_tolerance: 0.0, ..Default::default() };
    match decompose(&c.u, None, &p) {
        Err(PantsError::CheckFailed(f)) => {
            assert!(f.failed().iter().any(|ch| ch.name.ends_with("_angles")));
            let d = f.result::<PantsDecomposition>().expect("the result travels with the failure");
            assert_eq!(d.pants.len(), 2);
        }
        Err(e) => panic!("expected CheckFailed, got {e}"),
        Ok(_) => panic!("an impossible tolerance passed"),
    }
    // leniently the same run returns Ok with the failed checks in its report
    let p = PantsParams { angle_tolerance: 0.0, policy: conformal::report::CheckPolicy::Lenient, ..Default::default() };
    let d = decompose(&c.u, None, &p).expect("lenient");
    assert!(!d.report.all_passed());
}

// ---------------------------------------------------------------------------------------------
// surfaces with boundary (landmark cuts)

mod with_boundary {
    use super::*;
    use conformal::mesh::generate;
    use conformal::topology::landmark_cut::{cut_along_landmarks, hyperbolic_metric, trim_boundary_ears, HyperbolicMetricParams};
    use conformal::topology::landmarks::{parse_landmarks, read_landmarks};
    use conformal::Mesh;

    pub(super) struct BCase {
        #[allow(dead_code)] // kept for inspection in failing runs
        pub positions: Vec<[f64; 3]>,
        pub u: Uniformization,
        pub d: PantsDecomposition,
    }

    /// The slits of tests/landmarks.rs (`topology::landmarks::spread_slits`) as file text.
    pub(super) fn spread_slits(m: &Mesh, he: &HalfEdgeMesh, count: usize, steps: usize) -> String {
        let lms = conformal::topology::landmarks::spread_slits(he, m.positions(), count, steps).expect("room for the slits");
        format!("# generated slits\n{}", conformal::topology::landmarks::format_landmarks(&lms).expect("writable names"))
    }

    /// Cut `m` along `text`, hyperbolic metric with layout and deck group, decompose.
    pub(super) fn cut_and_decompose(m: &Mesh, lms: &[conformal::topology::landmarks::Landmark], params: &PantsParams) -> (BCase, Result<PantsDecomposition, PantsError>) {
        cut_and_decompose_with(m, lms, params, false)
    }

    /// [`cut_and_decompose`], the Ricci flow's line search stepping to the failing faces'
    /// admissible limit when `step_from_faces` (`ricci::flow::LineSearch::step_from_faces`).
    pub(super) fn cut_and_decompose_with(m: &Mesh, lms: &[conformal::topology::landmarks::Landmark], params: &PantsParams, step_from_faces: bool) -> (BCase, Result<PantsDecomposition, PantsError>) {
        let he = HalfEdgeMesh::new(m).unwrap();
        let cut = cut_along_landmarks(&he, lms).unwrap();
        let l = EdgeLengths::from_positions(&he, m.positions()).unwrap();
        let mut hp = HyperbolicMetricParams::default();
        hp.uniformize.with_layout = true;
        hp.uniformize.line_search.step_from_faces = step_from_faces;
        let (u, rep) = hyperbolic_metric(&cut, &l, &hp).unwrap();
        assert!(rep.all_passed(), "{:?}", rep.failed_checks());
        if std::env::var("PANTS_DEBUG").is_ok() {
            for ch in rep.all_checks() {
                eprintln!("metric: {} {:.3e} <= {:.1e}", ch.name, ch.value, ch.tolerance);
            }
            for m in &rep.measurements {
                eprintln!("metric measure: {} {:.3e}", m.name, m.value);
            }
        }
        let positions = cut.pull_back(m.positions()).unwrap();
        let r = decompose(&u, Some(&positions), params);
        let d = match &r {
            Ok(d) => d.clone(),
            Err(PantsError::CheckFailed(f)) => {
                for c in f.failed() {
                    eprintln!("FAILED {}", conformal::report::failed_check_line(c));
                }
                f.result::<PantsDecomposition>().cloned().expect("result")
            }
            Err(e) => panic!("{e}"),
        };
        (BCase { positions, u, d }, r)
    }

    pub(super) fn sphere3() -> &'static BCase {
        static C: OnceLock<BCase> = OnceLock::new();
        C.get_or_init(|| {
            let m = generate::icosphere(3).unwrap();
            let he = HalfEdgeMesh::new(&m).unwrap();
            let lms = parse_landmarks(&spread_slits(&m, &he, 3, 3), &he).unwrap();
            let (c, r) = cut_and_decompose(&m, &lms, &PantsParams::default());
            assert!(r.is_ok());
            c
        })
    }

    pub(super) fn face4() -> &'static BCase {
        static C: OnceLock<BCase> = OnceLock::new();
        C.get_or_init(|| {
            let (c, r) = face4_with(false, &PantsParams::default());
            assert!(r.is_ok(), "face.off with 4 slits: a check failed (printed above)");
            c
        })
    }

    /// face.off with 4 slits decomposed (`params`) on the metric of the flow that halves a
    /// rejected step (`step_from_faces` false, the default) or steps to the failing faces'
    /// admissible limit.
    pub(super) fn face4_with(step_from_faces: bool, params: &PantsParams) -> (BCase, Result<PantsDecomposition, PantsError>) {
        let m0 = conformal::mesh::io::read(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/meshes/face.off"))).unwrap();
        let he0 = HalfEdgeMesh::new(&m0).unwrap();
        let lms0 = read_landmarks(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/face.4slits.landmarks")), &he0).unwrap();
        let trim = trim_boundary_ears(&m0).unwrap();
        let lms = trim.landmarks_to_trimmed(&lms0).unwrap();
        cut_and_decompose_with(&trim.mesh, &lms, params, step_from_faces)
    }

    pub(super) fn assert_all_pants_checks(c: &BCase, pants: usize, curves: usize, chi: i64) {
        let d = &c.d;
        for ch in d.report.all_checks() {
            eprintln!("{} {:.3e} <= {:.1e} {}", ch.name, ch.value, ch.tolerance, ch.pass);
        }
        for n in &d.report.notes {
            eprintln!("note: {n}");
        }
        assert!(d.report.all_passed());
        assert_eq!(d.pants.len(), pants);
        assert_eq!(d.curves.len(), curves);
        for p in &d.pants {
            assert_eq!(p.boundaries.len(), 3);
            assert!((p.area - 2.0 * PI).abs() < 1e-8, "pants area {}", p.area);
            for (h, r) in p.hexagons.hexagons.iter().zip(&p.hexagons.reports) {
                assert!(h.angles.iter().all(|a| (a - PI / 2.0).abs() < 1e-8), "{:?}", h.angles);
                assert!(r.max_law_residual <= 1e-8, "law {}", r.max_law_residual);
                // alternate sides on a surface boundary are half its length
                for j in 0..3 {
                    let b = &p.boundaries[h.boundary[j]];
                    assert!((h.sides[2 * j] - 0.5 * b.length).abs() < 1e-6, "side {} vs {}", h.sides[2 * j], b.length);
                }
            }
        }
        let total: f64 = d.pants.iter().map(|p| p.area).sum();
        assert!((total + 2.0 * PI * chi as f64).abs() < 1e-8, "total area {total}");
        // the deck group's boundary classes: translation length = boundary length
        let g = c.u.group.as_ref().unwrap();
        assert_eq!(g.boundary_generators.len(), c.u.boundary_loops);
        for (x, l) in g.boundary_generators.iter().zip(&g.boundary_lengths) {
            assert!((x.translation_length - l).abs() < 1e-8 * l, "{} vs {l}", x.translation_length);
        }
        assert!(c.u.report.check("boundary_holonomy_length").is_some_and(|c| c.pass));
    }

    #[test]
    fn sphere_with_three_slits_is_one_pants_two_hexagons() {
        let c = sphere3();
        assert_all_pants_checks(c, 1, 0, -1);
        assert_eq!(c.d.pants[0].hexagons.hexagons.len(), 2);
        assert!(c.d.pants[0].boundaries.iter().all(|b| b.surface_boundary));
        // planted defect: a boundary class stretched (its translation length no longer the
        // boundary's length) fails verify's boundary_holonomy_length
        let g = c.u.group.as_ref().unwrap();
        let maps: Vec<[[f64; 2]; 4]> = g.boundary_generators.iter().map(|x| conformal::ricci::fuchsian::to_pairs(&x.map)).collect();
        assert!(verify::pants::boundary_holonomy_lengths(&maps, &g.boundary_lengths, 1e-8).pass);
        let mut stretched = g.boundary_lengths.clone();
        stretched[1] *= 1.0 + 1e-6;
        let bad = verify::pants::boundary_holonomy_lengths(&maps, &stretched, 1e-8);
        assert!(!bad.pass && bad.detail.contains("boundary 1"), "{bad:?}");
    }

    /// face.off with the 4 slits of tests/data/face.4slits.landmarks: 3 pants along 2
    /// curves (lengths 8.8 and 10.4, boundaries up to 15.5, a domain reaching within 1e-7 of
    /// the circle), every check passing (gated): angles π/2 within 1e-8, hexagon law within
    /// 1e-8, total area 6π within 1e-8.
    #[test]
    fn face_with_four_slits_is_three_pants() {
        let c = face4();
        let d = &c.d;
        assert_eq!((d.pants.len(), d.curves.len()), (3, 2));
        assert_all_pants_checks(c, 3, 2, -3);
        assert!(c.u.report.check("boundary_holonomy_length").is_some_and(|c| c.pass && c.value < 1e-9));
        let total: f64 = d.pants.iter().map(|p| p.area).sum();
        assert!((total - 6.0 * PI).abs() < 1e-8, "total area {total}");
        // every surface boundary appears on exactly one pants, every curve on two
        let mut seen = vec![0; 5];
        for p in &c.d.pants {
            for b in p.boundaries.iter().filter(|b| b.surface_boundary) {
                seen[b.curve] += 1;
            }
        }
        assert_eq!(seen, vec![1; 5]);
    }

    /// A peripheral class is recognised by its 256-bit length. On face.off with 4 slits the
    /// 4-letter class `g1 g4 g2 g3` is the boundary of length 4.1056: as an f64 word product its
    /// length is ≥ 1e-5 relative off (6e-5 here), beyond `PERIPHERAL_TOLERANCE` (planted: the
    /// f64 test lets it through), as a 256-bit product it agrees to 1e-12, and the
    /// decomposition drops it as peripheral (10 peripheral candidates) instead of tracing it.
    /// On the metric of the flow that steps to the failing faces' limit (another path to the
    /// same minimiser) the f64 length is off by 1.2e-4 and the trace along the boundary does not
    /// touch it, so the f64 test kept it as a cutting curve and left a pants with 4 boundaries;
    /// now the decomposition is the same as on the default metric: 3 pants, the same 2 curves.
    /// (Its three hexagon-precision checks read 1.016e-6 there against 1e-6: the face.off
    /// margin of Known limitations, reported, not asserted.)
    #[test]
    fn a_peripheral_class_is_dropped_by_its_256_bit_length() {
        use conformal::registration::geodesics::{hp_translation_length, word_holonomy_of, Charts};
        let a = face4();
        let charts = Charts::new(a.u.layout.as_ref().unwrap(), a.u.group.as_ref().unwrap()).unwrap();
        let bl: Vec<f64> = a.u.group.as_ref().unwrap().boundary_generators.iter().map(|g| g.translation_length).collect();
        let w = [1, 4, 2, 3];
        let f64_len = word_holonomy_of(&charts.generators, &w).unwrap().translation_length().unwrap();
        let hp_len = hp_translation_length(&charts.word_holonomy_hp(&w).unwrap().unwrap()).unwrap();
        let gap = |l: f64| bl.iter().map(|&b| ((l - b) / b).abs()).fold(f64::INFINITY, f64::min);
        eprintln!("g1 g4 g2 g3: f64 length {f64_len} (gap {:.2e}), 256-bit {hp_len} (gap {:.2e}), boundaries {bl:?}", gap(f64_len), gap(hp_len));
        assert!(gap(f64_len) > 1e-5 && gap(f64_len) > conformal::registration::pants::PERIPHERAL_TOLERANCE, "planted: the f64 length passes the peripheral test");
        assert!(gap(hp_len) < 1e-12);
        let peripheral = |d: &PantsDecomposition| d.report.measurements.iter().find(|m| m.name == "peripheral_candidates").map(|m| m.value);
        assert_eq!(peripheral(&a.d), Some(10.0));
        assert!(!a.d.report.notes.iter().any(|n| n.contains("g1 g4 g2 g3")), "{:?}", a.d.report.notes);
        let lenient = PantsParams { policy: conformal::report::CheckPolicy::Lenient, ..Default::default() };
        let (b, r) = face4_with(true, &lenient);
        let failed: Vec<String> = b.d.report.all_checks().iter().filter(|c| !c.pass).map(|c| format!("{} {:.3e}", c.name, c.value)).collect();
        eprintln!("on the faces-step metric: {} pants, {} curves, failing {failed:?}", b.d.pants.len(), b.d.curves.len());
        assert!(matches!(r, Ok(_) | Err(PantsError::CheckFailed(_))), "a structural error on the faces-step metric");
        assert_eq!((b.d.pants.len(), b.d.curves.len()), (3, 2));
        let lengths = |c: &BCase| {
            let mut l: Vec<f64> = c.d.curves.iter().map(|x| x.length).collect();
            l.sort_by(f64::total_cmp);
            l
        };
        let (la, lb) = (lengths(a), lengths(&b));
        assert!(la.iter().zip(&lb).all(|(x, y)| (x - y).abs() <= 1e-8 * x), "{la:?} vs {lb:?}");
        assert_eq!(peripheral(&b.d), Some(10.0));
    }

    /// Planted precision loss: the crossings of face.off's longest cutting curve decided in
    /// root-frame domain coordinates (the walk before the face frames) bend the geodesic
    /// beyond the 1e-8 rad gate, where the own-frame crossings of the library pass it.
    #[test]
    fn root_frame_crossings_fail_the_geodesic_gate_where_own_frames_pass() {
        let c = face4();
        let lay = c.u.layout.as_ref().unwrap();
        let charts = conformal::registration::geodesics::Charts::new(lay, c.u.group.as_ref().unwrap()).unwrap();
        let gd = &c.d.curves.iter().max_by(|a, b| a.length.total_cmp(&b.length)).unwrap().geodesic;
        let own = verify::pants::closed_polyline(&polyline_segments(&lay.mesh, &lay.lengths, gd));
        let old = verify::pants::closed_polyline(&polyline_segments(&lay.mesh, &lay.lengths, &super::root_frame_fractions(&charts, gd)));
        eprintln!("length {:.3}: own frames turning {:.3e} offset {:.3e}; root frame turning {:.3e} offset {:.3e}", gd.length, own.max_turning_conditioned, own.max_offset, old.max_turning_conditioned, old.max_offset);
        assert!(own.max_turning_conditioned <= 1e-8 && own.max_offset <= 1e-10, "{own:?}");
        assert!(old.max_turning_conditioned > 1e-8 || old.max_offset > 1e-10, "{old:?}");
    }
}


/// `conformal pants --landmarks`: an icosphere with 3 slits is one pants whose boundaries are
/// the surface's (the contract's fields, all checks passed); a closed loop that separates the
/// surface is a typed error naming its line (exit 1, nothing written).
#[test]
fn cli_landmarks_sphere_with_three_slits_and_a_separating_loop() {
    use conformal::topology::landmarks::parse_landmarks;
    let dir = std::env::temp_dir().join(format!("conformal_pants_cli_lm_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let m = conformal::mesh::generate::icosphere(3).unwrap();
    let he = HalfEdgeMesh::new(&m).unwrap();
    let off = dir.join("ico3.obj");
    conformal::mesh::io::write(&off, &m, None).unwrap();
    let text = with_boundary::spread_slits(&m, &he, 3, 3);
    let lms = parse_landmarks(&text, &he).unwrap();
    let lf = dir.join("slits.txt");
    std::fs::write(&lf, &text).unwrap();
    let (r, obj) = (dir.join("r.json"), dir.join("o.obj"));
    let out = cli(&[off.to_str().unwrap(), "--landmarks", lf.to_str().unwrap(), "--report", r.to_str().unwrap(), "-o", obj.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&r).unwrap()).unwrap();
    assert_eq!(v["all_checks_passed"], serde_json::Value::Bool(true));
    let pants = v["pants"].as_array().unwrap();
    assert_eq!(pants.len(), 1);
    assert_eq!(v["cutting_curves"].as_array().unwrap().len(), 0);
    assert_eq!(v["surface_boundaries"].as_array().unwrap().len(), 3);
    let b = pants[0]["boundaries"].as_array().unwrap();
    assert_eq!(b.len(), 3);
    assert!(b.iter().all(|x| x["surface_boundary"] == serde_json::Value::Bool(true) && x["length"].as_f64().unwrap() > 0.0));
    assert!((pants[0]["area"].as_f64().unwrap() - 2.0 * PI).abs() < 1e-8);
    let hex = v["hexagons"].as_array().unwrap();
    assert_eq!(hex.len(), 2);
    assert!(hex.iter().all(|h| h["angles"].as_array().unwrap().iter().all(|a| (a.as_f64().unwrap() - PI / 2.0).abs() < 1e-8)));
    assert!(v["hyperbolic_metric"].is_object());
    assert!(std::fs::read_to_string(&obj).unwrap().contains("g pants0"));
    // a separating loop: the fan of a vertex away from the slits
    let used: std::collections::HashSet<usize> = lms.iter().flat_map(|l| l.vertices.iter().map(|v| v.idx())).collect();
    let centre = (0..he.n_vertices())
        .find(|&v| {
            let ring: Vec<usize> = he.neighbors(conformal::VertexId::from_idx(v)).iter().map(|n| n.idx()).collect();
            !used.contains(&v) && ring.iter().all(|r| !used.contains(r) && he.neighbors(conformal::VertexId::from_idx(*r)).iter().all(|x| !used.contains(&x.idx())))
        })
        .unwrap();
    let ring: Vec<String> = he.neighbors(conformal::VertexId::from_idx(centre)).iter().map(|n| n.idx().to_string()).collect();
    let sep = dir.join("sep.txt");
    std::fs::write(&sep, format!("{text}name=ring loop {}\n", ring.join(" "))).unwrap();
    let r2 = dir.join("r2.json");
    let out = cli(&[off.to_str().unwrap(), "--landmarks", sep.to_str().unwrap(), "--report", r2.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let msg = String::from_utf8_lossy(&out.stderr);
    // the ring is the 5th line of the file (after the comment and 3 slits)
    assert!(msg.contains("2 components") && msg.contains("lines [5]"), "{msg}");
    assert!(!r2.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// genus_surface(2, 40) (exactly symmetric, 3.2k vertices) and its uniformization.
fn genus2_r40() -> &'static (conformal::Mesh, Uniformization) {
    static C: OnceLock<(conformal::Mesh, Uniformization)> = OnceLock::new();
    C.get_or_init(|| {
        let m = conformal::mesh::generate::genus_surface(2, 40).expect("genus 2");
        let u = uniformized(&m);
        (m, u)
    })
}

/// genus_surface(2, 40): 2 pants, 3 curves, 4 hexagons and their 4 hexagon meshes, every
/// check passing (gated run). Its seams pass a few 1e-9 from mesh vertices (relative 6e-7 of
/// the face size, above the snap tolerance), cutting off corners whose crossings are 4.5e-9
/// apart; the crossings are re-solved in one face chart (`seam_local_crossings`), so the
/// right corners at the seam feet hold to 1e-7.
#[test]
fn genus2_r40_symmetric_all_checks_pass_with_hexagon_meshes() {
    let (m, u) = genus2_r40();
    let d = expect_ok(decompose(u, Some(m.positions()), &PantsParams::default()));
    for c in d.report.all_checks().iter().filter(|c| c.name.contains("right_corners") || c.name.contains("klein_faces")) {
        eprintln!("{} {:.3e} <= {:.1e} {}", c.name, c.value, c.tolerance, c.pass);
    }
    for x in d.report.measurements.iter().filter(|x| x.name.contains("seams_")) {
        eprintln!("{} {:e} {}", x.name, x.value, x.detail);
    }
    assert!(d.report.all_passed());
    assert_eq!((d.pants.len(), d.curves.len()), (2, 3));
    let meshes: usize = d.pants.iter().map(|p| p.hexagons.seams.as_ref().expect("seams traced and cut").meshes.len()).sum();
    assert_eq!(meshes, 4);
    let resolved: usize = d.pants.iter().map(|p| p.hexagons.seams.as_ref().unwrap().resolved).sum();
    assert!(resolved > 0);
    let total: f64 = d.pants.iter().map(|p| p.area).sum();
    assert!((total - 4.0 * PI).abs() < 1e-8, "total area {total} vs 4 pi");
}

/// Planted defect: the same surface with the walk's crossing fractions kept
/// (`seam_local_crossings: false`) fails a hexagon mesh's right-corner check.
#[test]
fn genus2_r40_without_local_crossings_fails_the_right_corners() {
    let (m, u) = genus2_r40();
    let params = PantsParams { seam_local_crossings: false, policy: conformal::report::CheckPolicy::Lenient, ..Default::default() };
    let d = match decompose(u, Some(m.positions()), &params) {
        Ok(d) => d,
        Err(PantsError::CheckFailed(f)) => f.into_result::<PantsDecomposition>().expect("result"),
        Err(e) => panic!("{e}"),
    };
    let failed: Vec<String> = d.report.all_checks().iter().filter(|c| !c.pass).map(|c| format!("{} {:.3e}", c.name, c.value)).collect();
    eprintln!("failed without local crossings: {failed:?}");
    assert!(failed.iter().any(|n| n.contains("_right_corners")), "{failed:?}");
}
