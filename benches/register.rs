//! The hyperbolic registration pipeline (`registration::register`, method hyperbolic: two
//! uniformizations, correspondence, Newton diffusion, locate, verify) timed against one Ricci
//! flow of the source mesh (`ricci::uniformize` without layout) in the same process (issue 12:
//! whole pipeline ≤ 2 s at 36k vertices; the dissertation: 8 s Ricci + 10 s diffusion per pair).
//!
//! Pairs: source `eight.off` midpoint-subdivided `k` times, target `eight.nf7k.off`
//! subdivided `k − 1` times, rotated, translated and scaled (a similar genus-2 shape in another
//! pose, about 1.14× the source's vertices). Prints per `k`: both vertex counts, Ricci-flow
//! seconds, pipeline seconds and its stages, sweeps, ratio pipeline / flow, checks, load;
//! then `#` lines: a hash of the map's bits (equal for any `RAYON_NUM_THREADS`), the sweeps
//! detail (displacements, steps, factorizations), the stage timings and the nested stages'
//! (the two uniformizations: flow, layout, deck group).
//!
//! Run: `cargo bench --bench register` (default `k = 2 3`: 12k and 49k source vertices;
//! `cargo bench --bench register -- 1 2 3 4` adds 3k and 196k). An argument `gR` instead pairs
//! `genus_surface(2, R)` with a moved `genus_surface(2, R + 6)` (the same shape, another
//! triangulation): `-- g42 g84 g168` gives 9k / 36k / 144k source vertices, the 36k at
//! ×¼, ×1 and ×4. An argument `fK` runs the landmarked pair instead
//! (`registration::synthetic::landmarked_pair` of `face.off` midpoint-subdivided `K` times, 3
//! slits; `registration::landmarked`: ears trimmed, both surfaces cut along the landmarks, their
//! hyperbolic metrics with geodesic boundary, the Euclidean baseline as initial
//! correspondence, Newton diffusion with fixed landmarks and a sliding boundary), timed against
//! one Ricci flow of the source disk: `-- f0 f1 f2` gives 1.2k / 4.7k / 18.6k source vertices.
//! An argument `c69` runs the real cortical pair of `scripts/conte69_pair.py` (conte69 32k left
//! hemisphere without the medial wall, 29k vertices, to the x-mirrored right one; the vertex
//! index is the fs_LR reference correspondence) with 5, 10 and 20 landmark curves, both
//! methods: flips, bijectivity, landmark mismatch, median / 95th-percentile distance (mesh
//! units, mm) of each image from its reference point, the pipeline's seconds and its stages,
//! its ratio to one Ricci flow of the source (`uniformize` of lh.off without layout, in the same
//! run), and a `c69stages` row per landmark count with the hyperbolic pipeline's stage seconds
//! (the Euclidean baseline, each surface's trim/cut/metric and the target's chart atlas run side
//! by side on two threads, so those stages overlap).
//! It reads the directory in `CONFORMAL_CONTE69` (the script's OUTDIR) and is skipped with a
//! message when that is not set.
//!
//! `REGISTER_INITIAL=hexagons` runs the closed rows from Alg. 6's glued hexagon map
//! (`registration::initial_hexagons`) instead of the nearest-point start, `REGISTER_INITIAL=both`
//! runs each closed row with both starts (the hexagon row labelled `k/hexagons`; its
//! `correspondence_s` column does not include the hexagon start, which is the `initial_hexagons`
//! stage of the `#   stages` line).
use conformal::mesh::generate::midpoint_subdivide;
use conformal::metric::EdgeLengths;
use conformal::registration::{register, Initial, RegisterParams};
use conformal::report::CheckPolicy;
use conformal::ricci::uniformize::{uniformize, UniformizeParams};
use conformal::{HalfEdgeMesh, Mesh};
use std::time::Instant;

fn read(name: &str) -> Mesh {
    let p = format!("{}/../shared/meshes/{name}", env!("CARGO_MANIFEST_DIR"));
    conformal::mesh::io::read(std::path::Path::new(&p)).expect("mesh")
}

fn moved(m: &Mesh) -> Mesh {
    let (c, s) = (0.7f64.cos(), 0.7f64.sin());
    let pos = m.positions().iter().map(|p| [1.7 * (c * p[0] - s * p[1]) + 3.0, 1.7 * (s * p[0] + c * p[1]) - 1.0, 1.7 * p[2] + 7.0]).collect();
    Mesh::new(pos, m.triangles().to_vec()).expect("mesh")
}

fn sub(m: &Mesh, k: usize) -> Mesh {
    (0..k).fold(m.clone(), |a, _| midpoint_subdivide(&a).expect("subdivide"))
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with('-')).collect();
    let ks: Vec<String> = if args.is_empty() { vec!["2".into(), "3".into()] } else { args };
    let (eight, nf7k) = (read("eight.off"), read("eight.nf7k.off"));
    println!("k\tsrc_vertices\ttgt_vertices\tflow_s\tpipeline_s\tuniformize_s\tcorrespondence_s\tdiffusion_s\tlocate_s\tverify_s\tsweeps\tratio_pipeline_over_flow\tall_checks_passed\tloadavg");
    for k in ks {
        if k == "c69" {
            conte69();
            continue;
        }
        let mut landmarks = (Vec::new(), Vec::new());
        let (src, tgt) = if let Some(r) = k.strip_prefix('f').and_then(|r| r.parse::<usize>().ok()) {
            let base = sub(&read("face.off"), r);
            let pair = conformal::registration::synthetic::landmarked_pair(&base, &Default::default()).expect("landmarked pair");
            landmarks = (pair.landmarks_src.clone(), pair.landmarks_tgt.clone());
            (pair.source, pair.target)
        } else if let Some(r) = k.strip_prefix('g').and_then(|r| r.parse::<usize>().ok()) {
            let g = |r: usize| conformal::mesh::generate::genus_surface(2, r).expect("genus_surface");
            (g(r), moved(&g(r + 6)))
        } else {
            let Ok(k) = k.parse::<usize>() else {
                eprintln!("skipping argument {k:?} (a subdivision count or gR)");
                continue;
            };
            (sub(&eight, k), moved(&sub(&nf7k, k.saturating_sub(1))))
        };
        let he = HalfEdgeMesh::new(&src).expect("connectivity");
        let l = EdgeLengths::from_positions(&he, src.positions()).expect("lengths");
        let t = Instant::now();
        let _u = uniformize(&he, &l, &UniformizeParams { with_layout: false, policy: CheckPolicy::Lenient, ..Default::default() }).expect("flow");
        let flow = t.elapsed().as_secs_f64();
        // the closed rows with each start named in REGISTER_INITIAL (module doc); the
        // landmarked rows ignore it
        let starts: Vec<Initial> = match std::env::var("REGISTER_INITIAL").as_deref() {
            Ok("hexagons") if landmarks.0.is_empty() => vec![Initial::Hexagons],
            Ok("both") if landmarks.0.is_empty() => vec![Initial::NearestPoint, Initial::Hexagons],
            _ => vec![Initial::NearestPoint],
        };
        for initial in starts {
            let k = if initial == Initial::NearestPoint { k.clone() } else { format!("{k}/{}", initial.name()) };
            let t = Instant::now();
            let r = register(&src, &tgt, &RegisterParams { policy: CheckPolicy::Lenient, landmarks_src: landmarks.0.clone(), landmarks_tgt: landmarks.1.clone(), initial, ..Default::default() });
            let secs = t.elapsed().as_secs_f64();
            let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default().split_whitespace().take(3).collect::<Vec<_>>().join(" ");
            match r {
                Ok(r) => {
                    let st = |n: &str| r.report.timings.iter().filter(|x| x.stage == n).map(|x| x.seconds).sum::<f64>();
                    println!(
                        "{k}\t{}\t{}\t{flow:.3}\t{secs:.3}\t{:.3}\t{:.3}\t{:.3}\t{:.3}\t{:.3}\t{}\t{:.2}\t{}\t{load}",
                        src.n_vertices(),
                        tgt.n_vertices(),
                        st("uniformize_source") + st("uniformize_target"),
                        st("correspondence"),
                        st("diffusion"),
                        st("locate"),
                        st("verify"),
                        r.sweeps,
                        secs / flow,
                        r.report.all_passed(),
                    );
                    // a hash of the map's bits (faces, weights, cross ratios, energies): equal
                    // across thread counts and across refactorings that keep the arithmetic
                    let mut hash = 0xcbf2_9ce4_8422_2325u64;
                    let mut eat = |x: u64| hash = (hash ^ x).wrapping_mul(0x0100_0000_01b3);
                    r.map.target_face.iter().for_each(|&f| eat(f as u64));
                    r.map.barycentric.iter().flatten().for_each(|b| eat(b.to_bits()));
                    r.map.cross_ratio.iter().flatten().for_each(|z| {
                        eat(z.re.to_bits());
                        eat(z.im.to_bits())
                    });
                    r.energy.iter().for_each(|e| eat(e.to_bits()));
                    println!("#   map_hash {hash:016x}, energy {:?}, threads {}", r.energy, rayon::current_num_threads());
                    if let Some(m) = r.report.measurements.iter().find(|m| m.name == "sweeps") {
                        println!("#   sweeps: {}", m.detail);
                    }
                    println!("#   stages: {}", r.report.timings.iter().map(|t| format!("{} {:.3}", t.stage, t.seconds)).collect::<Vec<_>>().join(", "));
                    // the nested stages (the two uniformizations: flow, layout, deck group, ...)
                    fn nested(r: &conformal::report::Report, depth: usize) {
                        for s in &r.stages {
                            println!("#   {}{}: {}", "  ".repeat(depth), s.algorithm, s.timings.iter().map(|t| format!("{} {:.3}", t.stage, t.seconds)).collect::<Vec<_>>().join(", "));
                            if s.iterations > 0 {
                                println!("#   {}  iterations {}, residuals {}", "  ".repeat(depth), s.iterations, s.residuals.iter().map(|r| format!("{r:.1e}")).collect::<Vec<_>>().join(" "));
                            }
                            if std::env::var("REGISTER_NOTES").is_ok() {
                                s.notes.iter().for_each(|n| println!("#   {}  note: {n}", "  ".repeat(depth)));
                            }
                            nested(s, depth + 1);
                        }
                    }
                    nested(&r.report, 0);
                    for c in r.report.failed_checks() {
                        println!("#   {}", conformal::report::failed_check_line(c));
                    }
                }
                Err(e) => println!("{k}\t{}\t{}\t{flow:.3}\t{secs:.3}\terror: {e}\t{load}", src.n_vertices(), tgt.n_vertices()),
            }
        }
    }
}

/// The conte69 rows (module doc): both methods for 5, 10 and 20 curves.
fn conte69() {
    use conformal::registration::Method;
    let Ok(dir) = std::env::var("CONFORMAL_CONTE69") else {
        println!("# c69 skipped: set CONFORMAL_CONTE69 to the OUTDIR of scripts/conte69_pair.py");
        return;
    };
    let dir = std::path::Path::new(&dir);
    let (Ok(src), Ok(tgt)) = (conformal::mesh::io::read(&dir.join("lh.off")), conformal::mesh::io::read(&dir.join("rh_mirrored.off"))) else {
        println!("# c69 skipped: no lh.off / rh_mirrored.off in {}", dir.display());
        return;
    };
    let (hs, ht) = (HalfEdgeMesh::new(&src).expect("lh"), HalfEdgeMesh::new(&tgt).expect("rh"));
    let (tp, tt) = (tgt.positions(), tgt.triangles());
    // one Ricci flow of the source (as the closed and fK rows: `uniformize` without layout)
    let flow = {
        let l = EdgeLengths::from_positions(&hs, src.positions()).expect("lengths");
        let t = Instant::now();
        let _u = uniformize(&hs, &l, &UniformizeParams { with_layout: false, policy: CheckPolicy::Lenient, ..Default::default() }).expect("flow");
        t.elapsed().as_secs_f64()
    };
    println!("c69\tcurves\tmethod\tsrc_vertices\tpipeline_s\tflipped_faces\tbijective\tlandmark_mismatch\tmedian_mm\tp95_mm\tsweeps\tall_checks_passed\tloadavg\tflow_s\tratio_pipeline_over_flow");
    println!("c69stages\tcurves\tinitial_euclidean_s\ttrim_cut_s\tuniformize_source_s\tuniformize_target_s\tatlas_s\tcorrespondence_s\tinitial_s\tdiffusion_s\tlocate_s\tverify_s\ttotal_s\tthreads");
    for n in [5, 10, 20] {
        let path = dir.join(format!("landmarks_{n}.txt"));
        let (Ok(ls), Ok(lt)) = (conformal::topology::landmarks::read_landmarks(&path, &hs), conformal::topology::landmarks::read_landmarks(&path, &ht)) else {
            println!("# c69 {n}: cannot read {}", path.display());
            continue;
        };
        for method in [Method::Hyperbolic, Method::Euclidean] {
            let t = Instant::now();
            let r = register(&src, &tgt, &RegisterParams { method, policy: CheckPolicy::Lenient, landmarks_src: ls.clone(), landmarks_tgt: lt.clone(), ..Default::default() });
            let secs = t.elapsed().as_secs_f64();
            let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default().split_whitespace().take(3).collect::<Vec<_>>().join(" ");
            match r {
                Ok(r) => {
                    let mut d: Vec<f64> = (0..src.n_vertices())
                        .map(|v| {
                            let (f, b) = (tt[r.map.target_face[v] as usize], r.map.barycentric[v]);
                            let q: Vec<f64> = (0..3).map(|i| b[0] * tp[f[0] as usize][i] + b[1] * tp[f[1] as usize][i] + b[2] * tp[f[2] as usize][i]).collect();
                            ((q[0] - tp[v][0]).powi(2) + (q[1] - tp[v][1]).powi(2) + (q[2] - tp[v][2]).powi(2)).sqrt()
                        })
                        .collect();
                    d.sort_by(f64::total_cmp);
                    let pct = |p: f64| d[((d.len() - 1) as f64 * p).round() as usize];
                    println!(
                        "c69\t{n}\t{method:?}\t{}\t{secs:.3}\t{}\t{}\t{:.2e}\t{:.3}\t{:.3}\t{}\t{}\t{load}\t{flow:.3}\t{:.2}",
                        src.n_vertices(),
                        r.flipped_faces,
                        r.bijective,
                        r.landmark_mismatch,
                        pct(0.5),
                        pct(0.95),
                        r.sweeps,
                        r.report.all_passed(),
                        secs / flow
                    );
                    if method == Method::Hyperbolic {
                        // the per-stage row (stages of one branch of a rayon::join overlap the
                        // other branch's: the baseline | source trim/cut/metric | target
                        // trim/cut/metric and chart atlas)
                        let st = |n: &str| r.report.timings.iter().filter(|x| x.stage == n).map(|x| x.seconds).sum::<f64>();
                        let cols: Vec<String> = ["initial_euclidean", "trim_cut", "uniformize_source", "uniformize_target", "correspondence_atlas", "correspondence", "initial", "diffusion", "locate", "verify", "total"]
                            .iter()
                            .map(|n| format!("{:.3}", st(n)))
                            .collect();
                        println!("c69stages\t{n}\t{}\t{}", cols.join("\t"), rayon::current_num_threads());
                    }
                    println!("#   stages: {}", r.report.timings.iter().map(|t| format!("{} {:.3}", t.stage, t.seconds)).collect::<Vec<_>>().join(", "));
                    for c in r.report.failed_checks() {
                        println!("#   {}", conformal::report::failed_check_line(c));
                    }
                }
                Err(e) => println!("c69\t{n}\t{method:?}\t{}\t{secs:.3}\terror: {e}\t{load}", src.n_vertices()),
            }
        }
    }
}
