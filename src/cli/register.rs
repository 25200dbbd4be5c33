//! `conformal register SRC TGT [--landmarks-src A.txt --landmarks-tgt B.txt] [--loops-src L
//! --loops-tgt M] -o MAP.tsv [--report R.json] [--png P.png] [--hist H.png]
//! [--compare C.png] [--method hyperbolic|euclidean] [--initial nearest|hexagons]
//! [--landmarks-fixed] [--lenient]`. `--landmarks-fixed` keeps every landmark vertex at its
//! arc-length partner (default: interior landmark vertices slide along the target landmark, both
//! cut copies together); the report gains `landmark_mode` (`"sliding"` / `"fixed"`).
//! `--initial hexagons` starts the closed pipeline's Newton diffusion from Alg. 6's glued
//! hexagon map (`registration::initial_hexagons`) instead of the nearest-point map; the report
//! gains `initial`.
//!
//! Registers the source surface onto the target ([`conformal::registration::register`]:
//! the hyperbolic harmonic map, or the Euclidean baseline of §4.4.6 with `--method
//! euclidean`), with paired landmark curves (by name, else by order) and optional paired
//! cutting loops.
//!
//! Outputs (the contract for scripts):
//! * `-o MAP.tsv`: a header line, then per source vertex `source_vertex target_face b0 b1 b2`
//!   (barycentric weights of the target face's vertices in the target file's order; `cr_re
//!   cr_im` follow when the method gives cross ratios).
//! * `--report R.json`: `method`, `flipped_faces`, `flipped_area_ratio`, `landmark_mismatch`,
//!   `bijective`, `energy` (per sweep; the Euclidean method: the Dirichlet energies of its two
//!   solves), `sweeps`, `timings` (`read`, `register`, `write`, `total`, and the method's own
//!   stages under `register_stages`), `histograms` (`area_log_ratio`: `bin_edges`, `counts`,
//!   quantiles; `angle_distortion`), the method's `report` (checks, measurements, notes,
//!   stages) and `all_checks_passed` / `lenient` ([`super::verdict::finish`]).
//! * `--png P.png`: the source with a checkerboard of its own disk coordinates (a 3D
//!   checkerboard of its positions when it is not a disk) beside the target textured through
//!   the map (each source face's checker drawn at its image), flipped faces red and drawn over
//!   the others; the method and its flip count written on the picture (1000 × 500 pixels).
//!   Which faces are red: [`super::register_picture`].
//! * `--compare C.png`: runs the *other* method too (same landmarks) and draws both, one row
//!   each (hyperbolic on top, euclidean below; 1000 × 1000 pixels), each row labelled with its
//!   method's flip count and flipped area (or its error, when that method gives no map: e.g.
//!   the Euclidean baseline on a closed surface). The report gains `compare`: per method
//!   `flipped_faces`, `flipped_area_ratio`, `marked_faces` (faces drawn red),
//!   `marked_outside_certificate`, `error`, `histograms` (`area_log_ratio`,
//!   `angle_distortion`), and `other_method_seconds`; `--hist` then draws both methods'
//!   histograms on one axis. The exit status and every other report field are those of
//!   `--method`'s run.
//! * `--hist H.png`: the area-distortion histogram of the method run (of both with
//!   `--compare`, when the other method gives a map).
//!
//! Every output is written even when a check fails. Exit status 0 when every check passed
//! (or `--lenient`), 3 when a check failed (one stderr line per failed check), 1 on an error
//! (a bad mesh or landmark file: a typed error naming the file and line, nothing written),
//! 2 on a bad command line.
use clap::{Args, ValueEnum};
use super::register_picture::{picture, run_method, source_checker, Row};
use conformal::registration::euclidean::map_distortion;
use conformal::registration::{Initial, LandmarkMode, Method, RegisterParams};
use conformal::render::registration::distortion_histograms;
use conformal::report::CheckPolicy;
use conformal::topology::landmarks::read_landmarks;
use serde_json::json;
use std::path::{Path, PathBuf};

/// `--method`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// The hyperbolic harmonic map (Alg. 3, 6-8): certified free of flips.
    Hyperbolic,
    /// The Euclidean baseline (§4.4.6): disk harmonic maps with the landmarks as hard
    /// constraints; flips counted, not prevented.
    Euclidean,
}

/// `--initial`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum InitialArg {
    /// Nearest point after normalisation (the default).
    Nearest,
    /// Alg. 6: corresponding pants decompositions, per hexagon pair a mean-value-weight map, glued
    /// (closed pairs; the landmarked pipeline ignores it).
    Hexagons,
}

/// Arguments of `conformal register`.
#[derive(Args, Debug)]
pub struct RegisterArgs {
    /// Source mesh (.obj, .off, .ply).
    pub source: PathBuf,
    /// Target mesh (same topology).
    pub target: PathBuf,
    /// Landmark curves on the source (`[name=N] slit|loop v0 v1 ...` per line).
    #[arg(long, requires = "landmarks_tgt")]
    pub landmarks_src: Option<PathBuf>,
    /// Landmark curves on the target, paired with the source's by name, else by order.
    #[arg(long, requires = "landmarks_src")]
    pub landmarks_tgt: Option<PathBuf>,
    /// Paired cutting loops on the source (landmark format, `loop` entries).
    #[arg(long, requires = "loops_tgt")]
    pub loops_src: Option<PathBuf>,
    /// Paired cutting loops on the target.
    #[arg(long, requires = "loops_src")]
    pub loops_tgt: Option<PathBuf>,
    /// Write the map here (MAP.tsv).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Write the JSON report here.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Write the checkerboard picture here.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Run both methods and write their pictures here, one row each (hyperbolic, euclidean).
    #[arg(long)]
    pub compare: Option<PathBuf>,
    /// Write the area-distortion histogram here.
    #[arg(long)]
    pub hist: Option<PathBuf>,
    /// The method.
    #[arg(long, value_enum, default_value = "hyperbolic")]
    pub method: MethodArg,
    /// The Newton start of the closed hyperbolic pipeline.
    #[arg(long, value_enum, default_value = "nearest")]
    pub initial: InitialArg,
    /// Keep every landmark vertex fixed at its arc-length partner on the target landmark
    /// (default: interior landmark vertices slide along the target landmark, both cut copies
    /// together; `registration::LandmarkMode`). The report gains `landmark_mode` ("sliding"/"fixed").
    #[arg(long)]
    pub landmarks_fixed: bool,
    /// Exit 0 even when a check fails (the report says `"lenient": true`).
    #[arg(long)]
    pub lenient: bool,
}

fn err(path: &Path, e: impl std::fmt::Display) -> String {
    format!("{}: {e}", path.display())
}

/// Run `register`; returns the exit code (0, or 3 when a check failed) or a one-line error.
pub fn run(args: RegisterArgs) -> Result<i32, String> {
    let t_total = std::time::Instant::now();
    let t = std::time::Instant::now();
    let (src, he_s, _) = super::read_mesh_metric(&args.source)?;
    let (tgt, he_t, _) = super::read_mesh_metric(&args.target)?;
    let read_pair = |a: &Option<PathBuf>, b: &Option<PathBuf>| -> Result<(Vec<_>, Vec<_>), String> {
        match (a, b) {
            (Some(a), Some(b)) => Ok((read_landmarks(a, &he_s).map_err(|e| err(a, e))?, read_landmarks(b, &he_t).map_err(|e| err(b, e))?)),
            _ => Ok((Vec::new(), Vec::new())),
        }
    };
    let (landmarks_src, landmarks_tgt) = read_pair(&args.landmarks_src, &args.landmarks_tgt)?;
    let (loops_src, loops_tgt) = read_pair(&args.loops_src, &args.loops_tgt)?;
    let t_read = t.elapsed().as_secs_f64();
    let method = match args.method {
        MethodArg::Hyperbolic => Method::Hyperbolic,
        MethodArg::Euclidean => Method::Euclidean,
    };
    let params = RegisterParams {
        method,
        landmarks_src,
        landmarks_tgt,
        loops_src,
        loops_tgt,
        policy: CheckPolicy::Lenient,
        initial: match args.initial {
            InitialArg::Nearest => Initial::NearestPoint,
            InitialArg::Hexagons => Initial::Hexagons,
        },
        landmark_mode: if args.landmarks_fixed { LandmarkMode::Fixed } else { LandmarkMode::Sliding },
        ..Default::default()
    };
    let t = std::time::Instant::now();
    // the Euclidean method also hands back its disk images (the flipped faces to mark)
    let outcome = run_method(&src, &tgt, &params, method);
    let (reg, disks) = match outcome {
        Ok(r) => r,
        Err(e) => return Err(format!("{} -> {}: {e}", args.source.display(), args.target.display())),
    };
    let t_reg = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    let (area, angle) = map_distortion(&src, &tgt, &reg.map, 20).map_err(|e| e.to_string())?;
    std::fs::write(&args.output, reg.map.to_tsv()).map_err(|e| err(&args.output, e))?;
    let mut pictures = serde_json::Map::new();
    // the other method's distortion (with --compare): drawn beside in --hist
    let mut other_area = None;
    if args.png.is_some() || args.compare.is_some() {
        let (colors, checker) = source_checker(&src);
        pictures.insert("checker".into(), json!(checker));
        let row = Row::of(&src, &tgt, &reg, disks.as_ref());
        if let Some(p) = &args.png {
            picture(&src, &colors, std::slice::from_ref(&row), 500).write_png(p).map_err(|e| err(p, e))?;
            pictures.insert("png".into(), row.json());
        }
        if let Some(p) = &args.compare {
            let other = match method {
                Method::Hyperbolic => Method::Euclidean,
                Method::Euclidean => Method::Hyperbolic,
            };
            let t_other = std::time::Instant::now();
            let outcome = run_method(&src, &tgt, &params, other);
            let t_other = t_other.elapsed().as_secs_f64();
            let other_row = Row::new(&src, &tgt, other, &outcome);
            let mut c = serde_json::Map::new();
            c.insert(row.method.into(), json!({"histograms": {"area_log_ratio": area, "angle_distortion": angle}}));
            if let Ok((r, _)) = &outcome {
                if let Ok((a, g)) = map_distortion(&src, &tgt, &r.map, 20) {
                    c.insert(other.name().into(), json!({"histograms": {"area_log_ratio": a, "angle_distortion": g}}));
                    other_area = Some((other, a));
                }
            }
            let rows = match method {
                Method::Hyperbolic => vec![row, other_row],
                Method::Euclidean => vec![other_row, row],
            };
            picture(&src, &colors, &rows, 500).write_png(p).map_err(|e| err(p, e))?;
            for r in &rows {
                let mut j = r.json();
                if let Some(h) = c.get(r.method).and_then(|x| x.get("histograms")) {
                    j["histograms"] = h.clone();
                }
                c.insert(r.method.into(), j);
            }
            c.insert("other_method_seconds".into(), json!(t_other));
            pictures.insert("compare".into(), serde_json::Value::Object(c));
        }
    }
    if let Some(p) = &args.hist {
        let mut series = vec![(method.name(), &area)];
        if let Some((m, a)) = &other_area {
            series.push((m.name(), a));
        }
        distortion_histograms(&series, 600, 300).write_png(p).map_err(|e| err(p, e))?;
    }
    let mut report = json!({
        "source": args.source.display().to_string(),
        "target": args.target.display().to_string(),
        "source_vertices": src.n_vertices(),
        "target_faces": tgt.n_faces(),
        "method": reg.method.name(),
        "initial": params.initial.name(),
        "landmark_mode": if params.landmark_mode == LandmarkMode::Fixed { "fixed" } else { "sliding" },
        "flipped_faces": reg.flipped_faces,
        "flipped_area_ratio": reg.flipped_area_ratio,
        "landmark_mismatch": reg.landmark_mismatch,
        "bijective": reg.bijective,
        "energy": reg.energy,
        "sweeps": reg.sweeps,
        "landmarks": params.landmarks_src.len(),
        "histograms": {
            "area_log_ratio": area,
            "angle_distortion": angle,
        },
        "report": reg.report,
    });
    if let Some(c) = pictures.remove("compare") {
        report["compare"] = c;
    }
    if !pictures.is_empty() {
        report["picture"] = serde_json::Value::Object(pictures);
    }
    report["timings"] = json!({
        "read": t_read,
        "register": t_reg,
        "register_stages": reg.report.timings,
        "write": t.elapsed().as_secs_f64(),
        "total": t_total.elapsed().as_secs_f64(),
    });
    let code = super::finish_and_write(&mut report, args.lenient, args.report.as_deref(), false)?;
    println!(
        "{} -> {}: {} map, {} flipped faces (area ratio {:.3e}), landmark mismatch {:.3e}, bijective {}{}",
        args.source.display(),
        args.target.display(),
        reg.method.name(),
        reg.flipped_faces,
        reg.flipped_area_ratio,
        reg.landmark_mismatch,
        reg.bijective,
        if code == 0 { "" } else { " (checks failed)" }
    );
    Ok(code)
}
