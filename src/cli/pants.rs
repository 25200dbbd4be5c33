//! `conformal pants MESH [--landmarks L.txt] [--report R.json] [--png P.png] [-o OUT.obj]
//! [--lenient]`.
//!
//! Decomposes a hyperbolic surface (closed of genus ≥ 2, or cut along landmarks, χ < 0) into pairs of pants along simple closed geodesics
//! and each pants into two right-angled hexagons
//! ([`conformal::registration::pants::decompose`], after the hyperbolic uniformization).
//!
//! Outputs:
//! * `--report R.json`: `pants` (each with `boundaries`: `{curve, side, length}`, `area`,
//!   `faces`), `cutting_curves` (each with `length`, `word` — text, generators `g1 … g2g`
//!   of the uniformization's deck group —, `letters`, `segments`, `crossings`: `[edge,
//!   fraction]` per crossing, `glued`: `[[pants, boundary], [pants, boundary]]` on its left
//!   and right: the gluing graph), `hexagons` (each with `pants`, `angles`: 6 radians,
//!   `sides`: 6 lengths, `boundary`: the pants boundaries carrying sides 0, 2, 4, `poincare`
//!   and `klein`: the vertices), `surface_boundaries` (`{length}` per boundary loop of the
//!   surface), `checks`, `measurements`, `notes`, `timings` (`read`,
//!   `uniformize` — with landmarks: trimming, cut and hyperbolic metric —, `pants`, `write`, `total`), the uniformization's report under
//!   `uniformize`, and `all_checks_passed` / `lenient` ([`super::verdict::finish`]).
//! * `-o OUT.obj`: the mesh refined along the cutting geodesics (crossing points and piece
//!   centroids added), one OBJ group `pants<p>` per pants (as before), and beside it
//!   `OUT.hexagons.obj`, the per-face hexagon labels: the hexagon meshes
//!   ([`conformal::registration::seams`]; the refined mesh cut further along the seams), one
//!   group `g pants<p>_hex<h>` per hexagon mesh, vertices repeated along the cuts (each group a
//!   disk). When a pants could not be cut along its seams (the report's `pants[].seam_error`,
//!   a failed `pants<p>_seams` check) the hexagon file is not written and a comment in
//!   `OUT.obj` says so.
//! * the report adds `seams` (per seam: `pants`, `boundaries`, `length`, `hexagon_side`,
//!   `crossings`: `[edge, fraction]` on the pants mesh), `pants[].seams` (`{length, ...}`)
//!   and per hexagon `faces`, `vertices` and `mesh` (corner angles, area, sides measured on
//!   its hexagon mesh).
//! * `--png P.png`: the surface coloured by hexagon with the cutting geodesics (red) and the
//!   seams (blue), and the hexagon meshes laid out in the Poincaré disk and the Klein model
//!   ([`conformal::render::pants`]); when a pants could not be cut along its seams, the
//!   surface coloured by pants and the analytic hexagons instead.
//! * `--landmarks L.txt`: read and validated (a bad file is a typed error naming the line,
//!   exit 1, nothing written); boundary ears of the mesh are trimmed (noted), the surface is
//!   cut along the landmarks (each becomes boundary), given its hyperbolic metric with
//!   geodesic boundary (χ < 0; the report's `hyperbolic_metric` holds those checks) and
//!   decomposed: the surface's boundary loops are pants boundaries (`surface_boundary: true`
//!   in `pants[].boundaries`, `curve` then indexes `surface_boundaries`), `3g − 3 + b`
//!   cutting curves, `2g − 2 + b` pants. A closed landmark loop that separates the surface is
//!   a typed error naming the landmark's line (exit 1, nothing written): decompose each side
//!   on its own (`LandmarkCut::pieces`, `hyperbolic_metric_of_piece`).
//!
//! Exit status 0 when every check passed (or `--lenient`); 3 when a check failed (one line
//! per failed check on stderr, every output still written); 1 on an error; 2 on a bad
//! command line.
use super::verdict;
use clap::Args;
use conformal::registration::pants::{decompose, PantsDecomposition, PantsParams};
use conformal::registration::PantsError;
use conformal::render::hexagons::{pants_picture, HexagonPicture};
use conformal::render::pants::{hexagon_meshes_picture, HexagonMeshPicture};
use conformal::report::CheckPolicy;
use conformal::ricci::uniformize::{uniformize, UniformizeParams};
use conformal::HalfEdgeMesh;
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Arguments of `conformal pants`.
#[derive(Args, Debug)]
pub struct PantsArgs {
    /// Input mesh (.obj, .off, .ply): a closed surface of genus >= 2, or with --landmarks any
    /// surface whose cut has chi < 0.
    pub input: PathBuf,
    /// Landmark file (one curve per line: `slit v0 v1 ...` or `loop v0 v1 ...`, optional
    /// `name=...` first, `#` comments).
    #[arg(long)]
    pub landmarks: Option<PathBuf>,
    /// Write the JSON report here.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Write the picture here.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Write the refined mesh with per-face pants groups here (.obj).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Exit 0 even when a check fails (the report says `"lenient": true`).
    #[arg(long)]
    pub lenient: bool,
}

fn err(path: &Path, e: impl std::fmt::Display) -> String {
    format!("{}: {e}", path.display())
}

/// The picture of a decomposition (`render::hexagons::pants_picture`): the surface coloured by
/// pants with the cutting geodesics, and the hexagons in the Poincaré and Klein disks.
pub fn picture(he: &HalfEdgeMesh, positions: &[[f64; 3]], d: &PantsDecomposition, size: usize) -> conformal::render::png::Canvas {
    let curves: Vec<Vec<[f64; 3]>> = d.curves.iter().map(|c| c.geodesic.polyline_3d(he, positions)).collect();
    let hexes: Vec<HexagonPicture> = d
        .pants
        .iter()
        .enumerate()
        .flat_map(|(i, p)| p.hexagons.hexagons.iter().map(move |h| HexagonPicture { poincare: h.poincare, klein: h.klein, pants: i }))
        .collect();
    let cut: Vec<&conformal::registration::seams::PantsSeams> = d.pants.iter().filter_map(|p| p.hexagons.seams.as_ref().ok()).collect();
    if cut.len() == d.pants.len() && !cut.is_empty() {
        // the hexagon meshes: the surface coloured by hexagon with the cutting geodesics and
        // the seams, and the meshes laid out in the Poincaré and Klein disks
        let meshes: Vec<HexagonMeshPicture> = cut
            .iter()
            .flat_map(|s| s.meshes.iter().map(|m| HexagonMeshPicture { triangles: &m.triangles, positions: &m.positions, poincare: &m.poincare, klein: &m.klein }))
            .collect();
        let seams: Vec<Vec<[f64; 3]>> = cut.iter().flat_map(|s| s.seams.iter().map(|x| x.polyline_3d.clone())).collect();
        return hexagon_meshes_picture(&meshes, &curves, &seams, size);
    }
    pants_picture(&d.refined.triangles, &d.refined.positions, &d.refined.face_pants, d.pants.len(), &curves, &hexes, size)
}

/// Run `pants`; returns the exit code (0, or 3 when a check failed) or a one-line error.
pub fn run(args: PantsArgs) -> Result<i32, String> {
    let t_total = std::time::Instant::now();
    let t = std::time::Instant::now();
    let (mesh, he0, lengths0) = super::read_mesh_metric(&args.input)?;
    let t_read = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    let mut notes: Vec<String> = Vec::new();
    // with landmarks: the surface cut open along them (a surface with boundary), its
    // hyperbolic metric with geodesic boundary, then the decomposition of the cut surface
    let (he, positions, uni, metric_report) = if let Some(lp) = &args.landmarks {
        let marks = conformal::topology::landmarks::read_landmarks(lp, &he0).map_err(|e| err(lp, e))?;
        // boundary ears (a boundary vertex in one face) admit no geodesic boundary: trimmed
        let (base, marks) = if he0.boundary_loops().is_empty() {
            (None, marks)
        } else {
            let trim = conformal::topology::landmark_cut::trim_boundary_ears(&mesh).map_err(|e| err(&args.input, e))?;
            if trim.removed_faces.is_empty() {
                (None, marks)
            } else {
                notes.push(format!("{} boundary-ear faces trimmed before cutting (a vertex in one boundary face admits no geodesic boundary)", trim.removed_faces.len()));
                let m2 = trim.landmarks_to_trimmed(&marks).map_err(|e| err(lp, e))?;
                (Some(trim), m2)
            }
        };
        let (bmesh, bhe, blen) = match &base {
            Some(tr) => {
                let h = conformal::HalfEdgeMesh::new(&tr.mesh).map_err(|e| err(&args.input, e))?;
                let l = conformal::metric::EdgeLengths::from_positions(&h, tr.mesh.positions()).map_err(|e| err(&args.input, e))?;
                (tr.mesh.clone(), h, l)
            }
            None => (mesh.clone(), he0.clone(), lengths0.clone()),
        };
        let cut = conformal::topology::landmark_cut::cut_along_landmarks(&bhe, &marks).map_err(|e| err(lp, e))?;
        let mut hp = conformal::topology::landmark_cut::HyperbolicMetricParams { policy: CheckPolicy::Lenient, ..Default::default() };
        hp.uniformize.with_layout = true;
        // a separating loop (cut in several components) is a typed error naming its line
        let (u, rep) = conformal::topology::landmark_cut::hyperbolic_metric(&cut, &blen, &hp).map_err(|e| err(lp, e))?;
        let pos = cut.pull_back(bmesh.positions()).map_err(|e| err(lp, e))?;
        notes.push(format!("{} landmarks: the cut surface has {} boundary loops, chi {}", marks.len(), cut.mesh.boundary_loops().len(), cut.euler_characteristic));
        (cut.mesh.clone(), pos, u, Some(rep))
    } else {
        let up = UniformizeParams { policy: CheckPolicy::Lenient, ..Default::default() };
        let u = uniformize(&he0, &lengths0, &up).map_err(|e| err(&args.input, e))?;
        (he0.clone(), mesh.positions().to_vec(), u, None)
    };
    let t_uni = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    let pp = PantsParams { policy: CheckPolicy::Lenient, ..Default::default() };
    let d = match decompose(&uni, Some(&positions), &pp) {
        Ok(d) => d,
        Err(PantsError::CheckFailed(f)) => f.into_result::<PantsDecomposition>().ok_or("check failure without a result")?,
        Err(e) => return Err(err(&args.input, e)),
    };
    let t_pants = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    let mut report = super::pants_report::report_json(&args.input, &he, &d);
    if let Some(n) = report["notes"].as_array_mut() {
        n.extend(notes.iter().map(|x| Value::String(x.clone())));
    }
    report["uniformize"] = serde_json::to_value(&uni.report).map_err(|e| e.to_string())?;
    if let Some(r) = &metric_report {
        report["hyperbolic_metric"] = serde_json::to_value(r).map_err(|e| e.to_string())?;
    }
    if let Some(o) = &args.output {
        write_obj(o, &d)?;
    }
    if let Some(p) = &args.png {
        let cv = picture(&he, &positions, &d, 600);
        cv.write_png(p).map_err(|e| err(p, e))?;
    }
    report["timings"] = json!({
        "read": t_read,
        "uniformize": t_uni,
        "pants": t_pants,
        "write": t.elapsed().as_secs_f64(),
        "total": t_total.elapsed().as_secs_f64(),
    });
    let code = verdict::finish(&mut report, args.lenient);
    if let Some(p) = &args.report {
        let text = serde_json::to_string_pretty(&report).map_err(|e| err(p, e))?;
        std::fs::write(p, text + "\n").map_err(|e| err(p, e))?;
    }
    println!(
        "{}: genus {}, {} boundaries, {} pants, {} cutting geodesics (lengths {}), {} hexagons{}",
        args.input.display(),
        d.genus,
        d.boundary_lengths.len(),
        d.pants.len(),
        d.curves.len(),
        d.curves.iter().map(|c| format!("{:.6}", c.length)).collect::<Vec<_>>().join(", "),
        2 * d.pants.len(),
        if code == 0 { "" } else { " (checks failed)" }
    );
    Ok(code)
}

/// The hexagon-mesh OBJ written beside `-o OUT.obj`: `OUT.hexagons.obj`.
pub fn hexagons_obj_path(path: &Path) -> PathBuf {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "out".into());
    path.with_file_name(format!("{stem}.hexagons.obj"))
}

fn write_obj(path: &Path, d: &PantsDecomposition) -> Result<(), String> {
    let r = &d.refined;
    let mut s = String::new();
    let all_cut = d.pants.iter().all(|p| p.hexagons.seams.as_ref().is_ok_and(|x| x.meshes.iter().all(|m| !m.positions.is_empty())));
    let hex_path = hexagons_obj_path(path);
    let _ = writeln!(s, "# conformal pants: the mesh refined along {} cutting geodesics, one group per pants", d.curves.len());
    if all_cut {
        let _ = writeln!(s, "# hexagon labels: {} (the pants cut along their seams, one group g pants<p>_hex<h> per hexagon mesh)", hex_path.display());
    } else {
        let _ = writeln!(s, "# hexagon labels: not written (a pants could not be cut along its seams; see the report's pants[].seam_error)");
    }
    for p in &r.positions {
        let _ = writeln!(s, "v {:.17e} {:.17e} {:.17e}", p[0], p[1], p[2]);
    }
    for p in 0..d.pants.len() {
        let _ = writeln!(s, "g pants{p}");
        for (f, t) in r.triangles.iter().enumerate() {
            if r.face_pants[f] == p {
                let _ = writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
            }
        }
    }
    if all_cut {
        // the hexagon meshes: the refined mesh cut along the cutting geodesics and the seams,
        // vertices repeated on both sides of every cut
        let mut h = String::new();
        let _ = writeln!(h, "# conformal pants: {} pants cut along {} cutting geodesics and their seams into {} hexagon meshes", d.pants.len(), d.curves.len(), 2 * d.pants.len());
        let _ = writeln!(h, "# hexagon labels: one group g pants<p>_hex<h> per hexagon mesh (vertices repeated along the cuts)");
        let mut base = 1usize;
        for (p, pa) in d.pants.iter().enumerate() {
            if let Ok(sm) = &pa.hexagons.seams {
                for (k, m) in sm.meshes.iter().enumerate() {
                    let _ = writeln!(h, "g pants{p}_hex{k}");
                    for q in &m.positions {
                        let _ = writeln!(h, "v {:.17e} {:.17e} {:.17e}", q[0], q[1], q[2]);
                    }
                    for t in &m.triangles {
                        let _ = writeln!(h, "f {} {} {}", t[0] as usize + base, t[1] as usize + base, t[2] as usize + base);
                    }
                    base += m.positions.len();
                }
            }
        }
        std::fs::write(&hex_path, h).map_err(|e| err(&hex_path, e))?;
    }
    std::fs::write(path, s).map_err(|e| err(path, e))
}
