//! `conformal uniformize IN -o OUT.obj [--model tangential|thurston|inversive] [--report R.json]
//! [--png P.png] [--metric M.tsv] [--tolerance T] [--lenient]`.
//!
//! Uniformizes the surface in `IN` with the discrete Ricci flow
//! ([`conformal::ricci::uniformize`]): genus 0 → the unit sphere, genus 1 → a flat metric,
//! genus ≥ 2 → a hyperbolic metric (curvature −1); surfaces with boundary → flat or hyperbolic
//! with geodesic boundaries (disks: flat with a free boundary).
//!
//! Outputs:
//! * `OUT.obj`: the layout. Genus 0: the vertices on the unit sphere (circle centres), `vt` the
//!   conformal plane coordinates before the stereographic projection. Otherwise: the
//!   fundamental domain (the mesh cut open along its cut graph, positions of the input) with
//!   `vt` = its isometric layout (E² plane or Poincaré disk).
//! * `OUT.lengths.tsv` (beside `OUT`): the final metric, one line per edge
//!   (`edge  v0  v1  length`, input vertex numbering).
//! * `--metric M.tsv`: the final conformal factor `u_i` per vertex, input vertex order, one per
//!   line after a header.
//! * `--png P.png`: the Poincaré disk with the fundamental domain and its translates (genus ≥
//!   2), the flat-torus tiling (genus 1), the flat layout (other flat surfaces), the sphere
//!   (genus 0).
//! * `--report R.json`: `all_checks_passed` (every check anywhere in the report: flow,
//!   layout, deck group), `lenient`, `geometry`, `model`, `iterations`, `residuals`,
//!   `max_curvature_error`, `total_area`, `gauss_bonnet_residual`, the flow's `checks`, the
//!   notes; other than genus 0 also `layout_checks`, `layout_measurements`,
//!   `layout_max_length_mismatch` (absolute), `layout_max_relative_length_mismatch`,
//!   `deck_group_checks`, `layout_consistency`; for genus 1 `tau`; for genus ≥ 2 `generators`
//!   (`trace`, `translation_length`), `relation_word` and `relation_residual`; and `timings`:
//!   seconds per stage `read`, `flow`, `layout`, `deck_group`, `root_search` (the extra
//!   layouts and deck groups of the base-point search, 0 unless the relation was
//!   ill-conditioned, see `ricci::uniformize::ROOT_SEARCH_CONDITION`), `cover` (the tiles and
//!   the picture, 0 without `--png`), `write` (every output but the report) and `total`.
//! * `--tolerance T`: the flow's curvature tolerance (radians, default 1e-11). A loose
//!   tolerance leaves a metric that is not flat enough to lay out isometrically: the layout and
//!   deck-group checks then fail (exit 3), which the tests use as a planted defect.
//!
//! Exit status 0 when every check passed (or with `--lenient`, which the report records);
//! 3 when a check failed — one line `check NAME: value V > tolerance T (detail)` per failed
//! check on stderr, every output still written for inspection; 1 with one line `error: ...`
//! on stderr otherwise (unreadable input, a mesh that is not a connected manifold, a flow that
//! fails — the error names the element); 2 on a bad command line.
use clap::{Args, ValueEnum};
use conformal::hyperbolic::cosine_law::Geometry;
use conformal::mesh::{io, Mesh};
use conformal::report::Check;
use conformal::ricci::circle_packing::PackingScheme;
use conformal::render::cover::cover_pictures;
use conformal::report::CheckPolicy;
use conformal::ricci::cover::{universal_cover, CoverParams};
use conformal::ricci::fuchsian::DeckGroup;
use conformal::ricci::layout::Layout;
use conformal::ricci::uniformize::{uniformize, Uniformization, UniformizeParams};
use conformal::{EdgeId, HalfEdgeMesh};
use super::verdict;
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The circle-packing model on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Model {
    /// All circles tangent (η = 1), equal initial radii: purely combinatorial.
    Tangential,
    /// Thurston's packing: η = cos Φ from the input, clamped into [0, 1].
    Thurston,
    /// Inversive distance: the initial metric reproduces the input lengths exactly.
    Inversive,
}

/// Arguments of `conformal uniformize`.
#[derive(Args, Debug)]
pub struct UniformizeArgs {
    /// Input mesh (.obj, .off, .ply).
    pub input: PathBuf,
    /// Output layout (.obj, or .ply); the metric goes to `<OUT stem>.lengths.tsv` beside it.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Circle-packing model.
    #[arg(long, value_enum, default_value_t = Model::Inversive)]
    pub model: Model,
    /// Write the JSON report here.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Write a picture here.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Write the final conformal factor per vertex (TSV) here.
    #[arg(long)]
    pub metric: Option<PathBuf>,
    /// Curvature tolerance of the flow (radians).
    #[arg(long, default_value_t = 1e-11)]
    pub tolerance: f64,
    /// Exit 0 even when a check fails (the failed checks are still printed and the report
    /// says `"lenient": true`).
    #[arg(long)]
    pub lenient: bool,
}

fn err(path: &Path, e: impl std::fmt::Display) -> String {
    format!("{}: {e}", path.display())
}

/// Run `uniformize`; returns the exit code (0, or 3 when a check failed) or a one-line error.
pub fn run(args: UniformizeArgs) -> Result<i32, String> {
    let t_total = std::time::Instant::now();
    let t = std::time::Instant::now();
    let (mesh, he, lengths) = super::read_mesh_metric(&args.input)?;
    let t_read = t.elapsed().as_secs_f64();
    let model = match args.model {
        Model::Tangential => PackingScheme::Tangential,
        Model::Thurston => PackingScheme::Thurston,
        Model::Inversive => PackingScheme::InversiveDistance,
    };
    if !(args.tolerance.is_finite() && args.tolerance > 0.0) {
        return Err(format!("--tolerance {}: must be finite and > 0", args.tolerance));
    }
    // lenient inside: the verdict below covers every check written to the report
    let params = UniformizeParams { model, tol: args.tolerance, policy: CheckPolicy::Lenient, ..Default::default() };
    let uni = uniformize(&he, &lengths, &params).map_err(|e| err(&args.input, e))?;
    let mut report = base_report(&args.input, &he, &uni);
    let picture_size = 800;
    let mut t_cover = 0.0;
    let t = std::time::Instant::now();
    match (&uni.sphere, &uni.layout, &uni.group) {
        (Some(s), _, _) => {
            // genus 0: the sphere
            let out = Mesh::new(s.positions.clone(), mesh.triangles().to_vec()).map_err(|e| err(&args.output, e))?;
            io::write(&args.output, &out, Some(&s.plane)).map_err(|e| err(&args.output, e))?;
            if let Some(p) = &args.png {
                let tc = std::time::Instant::now();
                let colors = curvature_colors(&he, &uni.ricci.curvature);
                let cv = conformal::render::tiling::sphere_png(he.triangles(), &s.positions, &colors, picture_size);
                t_cover = tc.elapsed().as_secs_f64();
                cv.write_png(p).map_err(|e| err(p, e))?;
            }
            report["removed_face"] = json!(s.removed_face);
            report["sphere_layout_consistency"] = json!(s.layout_consistency);
        }
        (None, Some(lay), Some(group)) => {
            let domain = lay.sliced.to_mesh(mesh.positions()).map_err(|e| err(&args.output, e))?;
            io::write(&args.output, &domain, Some(&lay.coords)).map_err(|e| err(&args.output, e))?;
            if let Some(p) = &args.png {
                let tc = std::time::Instant::now();
                let tiles = universal_cover(lay, group, &CoverParams::default());
                let pics = cover_pictures(lay, group, &tiles, picture_size);
                t_cover = tc.elapsed().as_secs_f64();
                pics.png.write_png(p).map_err(|e| err(p, e))?;
            }
            add_group(&mut report, &uni, lay, group);
        }
        _ => return Err(err(&args.input, "uniformize returned neither a sphere nor a layout")),
    }
    write_lengths(&args.output, &he, uni.ricci.lengths.as_slice())?;
    if let Some(p) = &args.metric {
        let mut s = String::from("# conformal factor u per vertex (input vertex order)\nu\n");
        for u in &uni.ricci.u {
            let _ = writeln!(s, "{u:.17e}");
        }
        std::fs::write(p, s).map_err(|e| err(p, e))?;
    }
    let t_write = t.elapsed().as_secs_f64() - t_cover;
    // (+ 0.0: an empty f64 sum is -0.0)
    let stage = |name: &str| uni.report.timings.iter().filter(|x| x.stage == name).map(|x| x.seconds).sum::<f64>() + 0.0;
    report["timings"] = json!({
        "read": t_read,
        "flow": stage("flow"),
        "layout": stage("layout"),
        "deck_group": stage("deck_group"),
        "root_search": stage("root_search"),
        "cover": t_cover,
        "write": t_write,
        "total": t_total.elapsed().as_secs_f64(),
    });
    let code = verdict::finish(&mut report, args.lenient);
    if let Some(p) = &args.report {
        let text = serde_json::to_string_pretty(&report).map_err(|e| err(p, e))?;
        std::fs::write(p, text + "\n").map_err(|e| err(p, e))?;
    }
    println!(
        "{}: {} metric after {} Newton iterations, max curvature error {:.3e}, total area {:.12}; wrote {}{}",
        args.input.display(),
        geometry_name(uni.geometry),
        uni.ricci.report.iterations,
        report["max_curvature_error"].as_f64().unwrap_or(f64::NAN),
        uni.ricci.total_area,
        args.output.display(),
        if code == 0 { "" } else { " (checks failed)" }
    );
    Ok(code)
}

fn geometry_name(g: Geometry) -> &'static str {
    match g {
        Geometry::Euclidean => "euclidean",
        Geometry::Hyperbolic => "hyperbolic",
        Geometry::Spherical => "spherical",
    }
}

fn model_name(m: PackingScheme) -> &'static str {
    match m {
        PackingScheme::Tangential => "tangential",
        PackingScheme::Thurston => "thurston",
        PackingScheme::InversiveDistance => "inversive",
    }
}

fn check_value(checks: &[Check], name: &str) -> Option<f64> {
    checks.iter().find(|c| c.name == name).map(|c| c.value)
}

fn base_report(input: &Path, he: &HalfEdgeMesh, uni: &Uniformization) -> Value {
    let r = &uni.ricci;
    json!({
        "input": input.display().to_string(),
        "vertices": he.n_vertices(),
        "faces": he.n_faces(),
        "euler_characteristic": he.euler_characteristic(),
        "genus": uni.genus,
        "boundary_loops": uni.boundary_loops,
        "geometry": geometry_name(uni.geometry),
        "model": model_name(r.model),
        "algorithm": r.report.algorithm,
        "iterations": r.report.iterations,
        "residuals": r.report.residuals,
        "max_curvature_error": check_value(&r.report.checks, "curvature_error"),
        "total_area": r.total_area,
        "gauss_bonnet_residual": check_value(&r.report.checks, "gauss_bonnet_residual"),
        "initial_length_error": r.initial_length_error,
        "input_scale": r.input_scale,
        "all_checks_passed": uni.report.all_passed(),
        "checks": r.report.checks,
        "notes": r.report.notes,
    })
}

fn add_group(report: &mut Value, uni: &Uniformization, lay: &Layout, group: &DeckGroup) {
    let stage = |name: &str| uni.report.stages.iter().find(|s| s.algorithm == name);
    let (lrep, grep) = (stage("layout"), stage("deck_group"));
    report["layout_max_length_mismatch"] = json!(lay.max_length_mismatch);
    report["layout_max_relative_length_mismatch"] = json!(lay.max_relative_length_mismatch);
    report["layout_checks"] = json!(lrep.map(|r| &r.checks));
    report["layout_measurements"] = json!(lrep.map(|r| &r.measurements));
    report["layout_notes"] = json!(lrep.map(|r| &r.notes));
    report["deck_group_checks"] = json!(grep.map(|r| &r.checks));
    report["deck_group_notes"] = json!(grep.map(|r| &r.notes));
    report["layout_consistency"] = json!(group.layout_consistency);
    if let Some(t) = group.tau {
        report["tau"] = json!(t);
    }
    if group.genus >= 1 && !group.generators.is_empty() {
        let gens: Vec<Value> = group
            .generators
            .iter()
            .map(|g| {
                json!({
                    "loop": g.loop_index,
                    "trace": g.trace,
                    "translation_length": g.translation_length,
                    "kind": format!("{:?}", g.kind).to_lowercase(),
                })
            })
            .collect();
        report["generators"] = json!(gens);
        report["relation_word"] = json!(group.relation_word);
        report["relation_residual"] = json!(group.relation_residual);
    }
}

fn curvature_colors(he: &HalfEdgeMesh, k: &[f64]) -> Vec<conformal::render::Rgb> {
    let face_k: Vec<f64> = he
        .triangles()
        .iter()
        .map(|t| t.iter().map(|&v| k.get(v as usize).copied().unwrap_or(0.0)).sum::<f64>() / 3.0)
        .collect();
    let lim = face_k.iter().fold(1e-12f64, |a, &b| a.max(b.abs()));
    // a uniform colour when the metric is flat to rounding; curvature shows as contrast
    conformal::render::face_colors(&face_k, Some((-lim.max(1e-6), lim.max(1e-6))))
}

fn write_lengths(output: &Path, he: &HalfEdgeMesh, l: &[f64]) -> Result<(), String> {
    let stem = output.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "out".into());
    let path = output.with_file_name(format!("{stem}.lengths.tsv"));
    let mut s = String::from("# final metric: one edge per line (input vertex numbering)\nedge\tv0\tv1\tlength\n");
    for (e, x) in l.iter().enumerate() {
        let [a, b] = he.edge_vertices(EdgeId::from_idx(e));
        let _ = writeln!(s, "{e}\t{}\t{}\t{x:.17e}", a.idx(), b.idx());
    }
    std::fs::write(&path, s).map_err(|e| err(&path, e))
}
