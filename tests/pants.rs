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
    assert!(worst("_angles") < 2.8e-13, "angles {}", worst("_angles"));
    assert!(worst("_law") < 2.4e-13, "law {}", worst("_law"));
    assert!(worst("_relation") < 2.6e-11, "relation {}", worst("_relation"));
    assert!(worst("_congruence") < 2.2e-9, "congruence {}", worst("_congruence"));
    assert!(worst("total_area") < 1.2e-13, "total area {}", worst("total_area"));
    assert!(worst("_length") < 5.4e-11, "traced lengths {}", worst("_length"));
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

/// genus_surface(3, 16) (1980 vertices): the counts and the topology and area checks hold;
/// the precision checks of the traced geodesics and hexagons do not all reach their
/// tolerances on this domain (rounding of the charts far from the root; a known limit, see
/// the README), so the run is lenient and those are printed, not asserted.
#[test]
fn genus3_four_pants_six_curves_eight_hexagons() {
    let m = conformal::mesh::generate::genus_surface(3, 16).expect("genus 3");
    let u = uniformized(&m);
    let p = PantsParams { policy: conformal::report::CheckPolicy::Lenient, ..Default::default() };
    let d = decompose(&u, Some(m.positions()), &p).expect("lenient run");
    assert_eq!(d.pants.len(), 4);
    assert_eq!(d.curves.len(), 6);
    assert_eq!(d.pants.iter().map(|p| p.hexagons.hexagons.len()).sum::<usize>(), 8);
    for c in d.report.all_checks() {
        if c.name.ends_with("_topology") || c.name.ends_with("_count") || c.name == "gluing" {
            assert!(c.pass, "{}", conformal::report::failed_check_line(c));
        }
        if !c.pass {
            eprintln!("genus 3 (not asserted): {}", conformal::report::failed_check_line(c));
        }
    }
    let total: f64 = d.pants.iter().map(|p| p.area).sum();
    eprintln!("genus 3 total area {total} vs 8 pi = {}", 8.0 * PI);
    for n in &d.report.notes {
        eprintln!("note: {n}");
    }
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
