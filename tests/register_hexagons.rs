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

mod support_register;
use support_register::{moved, read};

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

fn diag(m: &Mesh) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in m.positions() {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt()
}

/// The glued hexagon map of eight.off onto its moved subdivision: every piece and the glued
/// map free of flips (exact counts), every seam vertex imaged alike by both hexagons of its
/// pants; the Newton diffusion from it is certified.
#[test]
fn eight_to_subdivision_hexagon_start_is_flip_free_and_glues_on_every_seam() {
    let p = subdivided();
    let h = hex_stage(&p.hexagons.report);
    dump(h, 0);
    for name in ["hexagon_pieces_flips", "hexagon_start_flips"] {
        let c = h.check(name).unwrap_or_else(|| panic!("{name}"));
        assert!(c.pass && c.value == 0.0, "{c:?}");
    }
    let g = h.check("hexagon_seam_gluing").expect("gluing check");
    assert!(g.pass && g.value <= 1e-8, "{g:?}");
    // the seams were really compared (both hexagons of both pants share three seams each)
    assert!(g.detail.contains("shared vertices") && !g.detail.contains("over 0 shared"), "{}", g.detail);
    assert_eq!(p.hexagons.flipped_faces, 0);
    assert!(p.hexagons.bijective && p.hexagons.report.all_passed());
    assert!(p.hexagons.report.notes.iter().any(|n| n == "initial map: hexagons"));
    assert!(p.nearest.report.notes.iter().any(|n| n == "initial map: nearest"));
}

/// Newton from the hexagon start reaches the map from the default start: every source
/// vertex's image (3D point of the target through its face and barycentric weights) within
/// 1e-6 of the bounding-box diagonal, the same final energy, in no more sweeps.
#[test]
fn newton_from_the_hexagon_start_reaches_the_default_map() {
    let p = subdivided();
    let (a, b) = (&p.nearest, &p.hexagons);
    let ia = a.map.image_positions(p.target.positions(), p.target.triangles());
    let ib = b.map.image_positions(p.target.positions(), p.target.triangles());
    let d = diag(&p.target);
    let worst = ia.iter().zip(&ib).map(|(x, y)| ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2)).sqrt() / d).fold(0.0f64, f64::max);
    let (ea, eb) = (*a.energy.last().unwrap(), *b.energy.last().unwrap());
    eprintln!("worst image difference / diagonal {worst:.3e}; energies {ea} {eb}; sweeps nearest {} hexagons {}", a.sweeps, b.sweeps);
    assert!(worst <= 1e-6, "{worst}");
    assert!((ea - eb).abs() <= 1e-9 * ea, "{ea} vs {eb}");
    eprintln!("first energies: nearest {} hexagons {}", a.energy[0], b.energy[0]);
    assert!(b.sweeps <= a.sweeps, "{} vs {}", b.sweeps, a.sweeps);
}

/// Planted defect: one seam parameterised by t² on one side only: the gluing check fails.
#[test]
fn a_seam_parameterised_differently_on_its_two_sides_fails_the_gluing_check() {
    let src = read(EIGHT);
    let tgt = moved(&midpoint_subdivide(&src).expect("subdivide"));
    match run(&src, &tgt, Initial::HexagonsPlanted(PlantedDefect::SeamReparameterised), CheckPolicy::Gate) {
        Err(RegisterError::CheckFailed(f)) => {
            let failed: Vec<&str> = f.failed().iter().map(|c| c.name.as_str()).collect();
            eprintln!("failed: {failed:?}");
            assert!(failed.contains(&"hexagon_seam_gluing"), "{failed:?}");
            assert!(f.report.check("hexagon_seam_gluing").is_some_and(|c| c.value > 1e-4));
        }
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("a reparameterised seam passed"),
    }
}

/// Planted defect: one piece's target polygon in reversed (clockwise) order: the pieces'
/// flip check fails (the pipeline stops there, before the glued map's transfer).
#[test]
fn a_reversed_piece_fails_the_flip_check() {
    let src = read(EIGHT);
    let tgt = moved(&midpoint_subdivide(&src).expect("subdivide"));
    match run(&src, &tgt, Initial::HexagonsPlanted(PlantedDefect::ReversedPiece), CheckPolicy::Gate) {
        Err(RegisterError::CheckFailed(f)) => {
            let failed: Vec<&str> = f.failed().iter().map(|c| c.name.as_str()).collect();
            eprintln!("failed: {failed:?}");
            assert!(failed.contains(&"hexagon_pieces_flips"), "{failed:?}");
        }
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("a reversed piece passed"),
    }
}

/// eight.off → eight.nf7k.off (another genus-2 shape and pose) with the hexagon start. The
/// target decomposes along the transferred classes, but one of its traced curves misses the
/// pants module's length check by a hair (`curve2_length` 1.3e-8 > 1e-8: the words are taken
/// in ρ of the generators, products of transferred holonomies): gated, that is the typed
/// stage error naming it; lenient, everything else passes, the glued start has no flip, and
/// Newton reaches the map of the default start.
#[test]
fn eight_to_nf7k_with_the_hexagon_start() {
    let (src, tgt) = (read(EIGHT), read(NF7K));
    match run(&src, &tgt, Initial::Hexagons, CheckPolicy::Gate) {
        Err(RegisterError::Stage { stage, source }) => {
            assert_eq!(stage, "target pants decomposition");
            assert!(source.to_string().contains("_length"), "{source}");
        }
        Err(e) => panic!("{e}"),
        Ok(r) => assert!(r.report.all_passed()),
    }
    let r = run(&src, &tgt, Initial::Hexagons, CheckPolicy::Lenient).unwrap_or_else(|e| panic!("{e}"));
    let failed: Vec<String> = r.report.failed_checks().iter().map(|c| c.name.clone()).collect();
    eprintln!("failed (lenient): {failed:?}");
    assert!(failed.iter().all(|n| n.starts_with("curve") && n.ends_with("_length")), "{failed:?}");
    let h = hex_stage(&r.report);
    dump(h, 0);
    assert!(h.checks.iter().all(|c| c.pass), "{:?}", h.checks);
    assert_eq!(h.check("hexagon_start_flips").map(|c| c.value), Some(0.0));
    assert_eq!(r.flipped_faces, 0);
    assert!(r.bijective);
    let n = run(&src, &tgt, Initial::NearestPoint, CheckPolicy::Gate).unwrap_or_else(|e| panic!("{e}"));
    let ia = n.map.image_positions(tgt.positions(), tgt.triangles());
    let ib = r.map.image_positions(tgt.positions(), tgt.triangles());
    let worst = ia.iter().zip(&ib).map(|(x, y)| ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2)).sqrt()).fold(0.0f64, f64::max) / diag(&tgt);
    let (ea, eb) = (*n.energy.last().unwrap(), *r.energy.last().unwrap());
    eprintln!("nf7k: sweeps nearest {} hexagons {}; energies {ea} {eb}; worst image difference / diagonal {worst:.3e}", n.sweeps, r.sweeps);
    assert!(worst <= 1e-6, "{worst}");
    assert!((ea - eb).abs() <= 1e-9 * ea, "{ea} vs {eb}");
}

/// `conformal register --initial hexagons`: exit 0, the report names the start, the hexagon
/// stage's checks are in it and pass; `--initial nearest` (the default) says so; a bad value
/// exits 2.
#[test]
fn cli_initial_flag() {
    let d = std::env::temp_dir().join(format!("conformal_register_hexagons_cli_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let tgt = d.join("target.off");
    conformal::mesh::io::write(&tgt, &moved(&midpoint_subdivide(&read(EIGHT)).unwrap()), None).unwrap();
    let run = |initial: &str| {
        let rep = d.join(format!("r_{initial}.json"));
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_conformal"))
            .args(["register", EIGHT, tgt.to_str().unwrap(), "-o", d.join("m.tsv").to_str().unwrap(), "--report", rep.to_str().unwrap(), "--initial", initial])
            .output()
            .unwrap();
        (out, rep)
    };
    let (out, rep) = run("hexagons");
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&rep).unwrap()).unwrap();
    assert_eq!(r["initial"], "hexagons");
    assert_eq!(r["flipped_faces"], 0);
    let text = r.to_string();
    for name in ["hexagon_start_flips", "hexagon_seam_gluing", "hexagon_pieces_flips"] {
        assert!(text.contains(name), "{name} not in the report");
    }
    let (out, rep) = run("nearest");
    assert_eq!(out.status.code(), Some(0));
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&rep).unwrap()).unwrap();
    assert_eq!(r["initial"], "nearest");
    assert!(!r.to_string().contains("hexagon_start_flips"));
    let (out, _) = run("tutte");
    assert_eq!(out.status.code(), Some(2));
}

/// The piece maps' mean-value weights have linear precision: each of eight.off's hexagon meshes
/// mapped onto its own Klein hexagon (its layout's corners) is its layout, to rounding; uniform
/// (Tutte) weights move the interior (the planted contrast: they are not the identity).
#[test]
fn mean_value_pieces_reproduce_their_own_layout() {
    use conformal::metric::EdgeLengths;
    use conformal::registration::hexagon_map::{hexagon_map, HexagonMapParams, HexagonWeights};
    use conformal::registration::{decompose, PantsParams};
    use conformal::ricci::uniformize::{uniformize, UniformizeParams};
    let mesh = read(EIGHT);
    let he = conformal::HalfEdgeMesh::new(&mesh).unwrap();
    let l = EdgeLengths::from_positions(&he, mesh.positions()).unwrap();
    let u = uniformize(&he, &l, &UniformizeParams::default()).unwrap();
    let d = decompose(&u, Some(mesh.positions()), &PantsParams::default()).unwrap();
    let mut pieces = 0;
    for pa in &d.pants {
        for m in &pa.hexagons.seams.as_ref().unwrap().meshes {
            let own = m.corners.map(|c| m.klein[c as usize]);
            let dev = |w: HexagonWeights| {
                let r = hexagon_map(m, &own, &HexagonMapParams { weights: w, ..Default::default() }).unwrap();
                r.image.iter().zip(&m.klein).map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1])).fold(0.0f64, f64::max)
            };
            let (mv, uni) = (dev(HexagonWeights::MeanValue), dev(HexagonWeights::Uniform));
            eprintln!("hexagon mesh of {} faces: mean-value {mv:.2e}, uniform {uni:.2e} from its own layout (Klein units)", m.triangles.len());
            // the layout itself carries ~1e-10 of rounding (seams check `hexmesh_layout`)
            assert!(mv <= 1e-8, "{mv}");
            assert!(uni > 1e-3, "{uni}");
            pieces += 1;
        }
    }
    assert_eq!(pieces, 4);
}
