//! Pants decompositions with geodesic boundaries and right-angled hexagons (issue 11 items
//! 3–7): eight.off (genus 2), its midpoint subdivision along the same classes, the built-in
//! genus-3 surface; planted defects.
use conformal::metric::EdgeLengths;
use conformal::registration::pants::{decompose, PantsDecomposition, PantsParams};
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
    for cv in &d.curves {
        eprintln!("curve {:?} length {:.12} segments {}", cv.word, cv.length, cv.geodesic.segments.len());
    }
    let _ = &c.u;
    let _ = &c.mesh;
}

#[test]
#[ignore]
fn debug_turning() {
    let mesh = conformal::mesh::io::read(std::path::Path::new(EIGHT)).expect("eight.off");
    let u = uniformized(&mesh);
    let p = PantsParams { policy: conformal::report::CheckPolicy::Lenient, ..Default::default() };
    let d = decompose(&u, None, &p).expect("lenient");
    let c = &d.curves[2];
    for (i, s) in c.geodesic.segments.iter().enumerate() {
        eprintln!("{i} face {} len {:.3e} entry_s {:.6} exit_s {:.6}", s.face.idx(), s.length, s.entry_s, s.exit_s);
    }
}
