//! Seams traced on the pants meshes and each pants cut into its two right-angled hexagon
//! meshes (issue 11 Deliver 5, 7): eight.off, eight.nf7k.off, a sphere with three slits;
//! face.off with four slits and genus_surface(3, 16) run leniently; planted defects of every
//! new check.
use conformal::metric::EdgeLengths;
use conformal::registration::pants::{decompose, PantsDecomposition, PantsParams};
use conformal::registration::PantsError;
use conformal::report::CheckPolicy;
use conformal::ricci::uniformize::{uniformize, UniformizeParams};
use conformal::HalfEdgeMesh;
use std::f64::consts::PI;
use std::sync::OnceLock;

fn mesh_path(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/meshes").join(name)
}

fn lenient(d: Result<PantsDecomposition, PantsError>) -> PantsDecomposition {
    match d {
        Ok(d) => d,
        Err(PantsError::CheckFailed(f)) => f.into_result::<PantsDecomposition>().expect("result"),
        Err(e) => panic!("{e}"),
    }
}

fn decompose_closed(m: &conformal::Mesh) -> PantsDecomposition {
    let he = HalfEdgeMesh::new(m).expect("connectivity");
    let l0 = EdgeLengths::from_positions(&he, m.positions()).expect("lengths");
    let u = uniformize(&he, &l0, &UniformizeParams::default()).expect("hyperbolic uniformization");
    lenient(decompose(&u, Some(m.positions()), &PantsParams { policy: CheckPolicy::Lenient, ..Default::default() }))
}

fn eight() -> &'static PantsDecomposition {
    static C: OnceLock<PantsDecomposition> = OnceLock::new();
    C.get_or_init(|| decompose_closed(&conformal::mesh::io::read(&mesh_path("eight.off")).expect("eight.off")))
}

fn print_seam_checks(d: &PantsDecomposition) {
    for ch in d.report.all_checks() {
        if ch.name.contains("seam") || ch.name.contains("hexmesh") || !ch.pass {
            eprintln!("{} {:.3e} <= {:.1e} {} {}", ch.name, ch.value, ch.tolerance, ch.pass, if ch.pass { "" } else { &ch.detail });
        }
    }
}

#[test]
fn eight_four_hexagon_meshes_all_checks_pass() {
    let d = eight();
    print_seam_checks(d);
    assert!(d.report.all_passed());
    let n: usize = d.pants.iter().map(|p| p.hexagons.seams.as_ref().expect("seams").meshes.len()).sum();
    assert_eq!(n, 4);
    let _ = PI;
}
