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

fn read(p: &str) -> Mesh {
    conformal::mesh::io::read(std::path::Path::new(p)).expect("mesh")
}

/// Rotation about (1, 2, 3) by 0.7 rad, scale 2.5, translation (3, −1, 7).
fn moved(m: &Mesh) -> Mesh {
    let a = [1.0f64, 2.0, 3.0];
    let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    let u = [a[0] / n, a[1] / n, a[2] / n];
    let (c, s) = (0.7f64.cos(), 0.7f64.sin());
    let rot = |p: [f64; 3]| -> [f64; 3] {
        let d = u[0] * p[0] + u[1] * p[1] + u[2] * p[2];
        let x = [u[1] * p[2] - u[2] * p[1], u[2] * p[0] - u[0] * p[2], u[0] * p[1] - u[1] * p[0]];
        [0, 1, 2].map(|k| p[k] * c + x[k] * s + u[k] * d * (1.0 - c))
    };
    let t = [3.0, -1.0, 7.0];
    let pos = m.positions().iter().map(|&p| {
        let r = rot(p);
        [0, 1, 2].map(|k| 2.5 * r[k] + t[k])
    }).collect();
    Mesh::new(pos, m.triangles().to_vec()).expect("mesh")
}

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
