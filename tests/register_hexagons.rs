//! Alg. 6, the hexagon initial map, as the Newton start of the closed pipeline (issue 12
//! Deliver 1 + 2, `registration::initial_hexagons`): eight.off → its midpoint subdivision
//! rotated, translated and scaled; eight.off → eight.nf7k.off; planted defects.
use conformal::mesh::generate::midpoint_subdivide;
use conformal::registration::initial_hexagons::PlantedDefect;
use conformal::registration::{register, Initial, RegisterError, RegisterParams, Registration};
use conformal::report::{CheckPolicy, Report};
use conformal::Mesh;
use std::sync::OnceLock;

const EIGHT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/meshes/eight.off");
const NF7K: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/meshes/eight.nf7k.off");

fn read(p: &str) -> Mesh {
    conformal::mesh::io::read(std::path::Path::new(p)).expect("mesh")
}

/// Rotation about (1, 2, 3) by 0.7 rad, scale 2.5, translation (3, −1, 7) (as
/// tests/register_hyperbolic.rs builds it).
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
    });
    Mesh::new(pos.collect(), m.triangles().to_vec()).expect("mesh")
}

fn dump(r: &Report, depth: usize) {
    for c in &r.checks {
        eprintln!("{}check {} {:.3e} <= {:.1e} {}", "  ".repeat(depth), c.name, c.value, c.tolerance, c.pass);
    }
    for m in &r.measurements {
        eprintln!("{}measure {} {:.6e} {}", "  ".repeat(depth), m.name, m.value, m.detail);
    }
    for t in &r.timings {
        eprintln!("{}time {} {:.3}", "  ".repeat(depth), t.stage, t.seconds);
    }
}

fn hex_stage(r: &Report) -> &Report {
    r.stages.iter().find(|s| s.algorithm == "hexagon_start").expect("the hexagon_start stage")
}

fn run(src: &Mesh, tgt: &Mesh, initial: Initial, policy: CheckPolicy) -> Result<Registration, RegisterError> {
    register(src, tgt, &RegisterParams { initial, policy, ..RegisterParams::default() })
}

struct Pair {
    target: Mesh,
    nearest: Registration,
    hexagons: Registration,
}

fn subdivided() -> &'static Pair {
    static C: OnceLock<Pair> = OnceLock::new();
    C.get_or_init(|| {
        let src = read(EIGHT);
        let target = moved(&midpoint_subdivide(&src).expect("subdivide"));
        let nearest = run(&src, &target, Initial::NearestPoint, CheckPolicy::Gate).unwrap_or_else(|e| panic!("nearest start: {e}"));
        let hexagons = match run(&src, &target, Initial::Hexagons, CheckPolicy::Gate) {
            Ok(r) => r,
            Err(RegisterError::CheckFailed(f)) => {
                dump(&f.report, 0);
                for s in &f.report.stages {
                    eprintln!("stage {}", s.algorithm);
                    dump(s, 1);
                }
                panic!("hexagon start: checks failed");
            }
            Err(e) => panic!("hexagon start: {e}"),
        };
        Pair { target, nearest, hexagons }
    })
}

#[test]
fn explore() {
    let p = subdivided();
    dump(hex_stage(&p.hexagons.report), 0);
    eprintln!("sweeps nearest {} hexagons {}", p.nearest.sweeps, p.hexagons.sweeps);
    eprintln!("energy nearest {:?}\nenergy hexagons {:?}", p.nearest.energy, p.hexagons.energy);
    let _ = &p.target;
}
