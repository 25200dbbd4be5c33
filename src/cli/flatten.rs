//! `conformal flatten IN --method disk|rect|annulus|slit|torus|sphere -o OUT.obj
//! [--report R.json] [--png P.png] [--weights W] [--no-fallback] [--corners a,b,c,d]
//! [--outer N] [--color distortion|checker] [--size PX] [--repair] [--allow-flips]
//! [--metric M.tsv] [--lenient]`.
//!
//! `--metric M.tsv`: flatten with these per-edge lengths (one `edge v0 v1 length` line per
//! edge, the format `conformal hdd --metric-out` writes) instead of the positions' lengths.
//!
//! `rect`/`annulus`/`slit` on a surface of genus > 0 with two boundary loops (a colon with
//! handles; with `--metric` or the Euclidean lengths): Alg. 9 with the boundary basis only,
//! the handles not cut ([`conformal::diffusion::handle_layout`]): the handle regions are
//! detected from the curvature of the flattened form, their complement is sliced along one
//! path between the boundaries and laid out single-valued (`slit` with two boundaries is the
//! annulus). `OUT.obj` holds that sliced complement (face `f` is input face `f`), and every handle-region face
//! has three vertices of its own (its own image, anchored at a corner already laid out; those
//! images do not close up around the handle). The report adds `genus`, `handles` (each with
//! `faces`, `centroid`, `vertices`, `size`, `curvature`, `genus`), `flipped_faces_in_handles`,
//! `width`/`height` (rect); `flipped_faces` and the quality numbers are those of the faces
//! outside the regions (the gating `flips_outside_handles` check). `--png` shades the layout
//! from the 3D normals (`render::colon::relief_colors`) with the handle regions in red
//! (`--color checker` keeps the checkerboard).
//!
//! Reads a mesh, validates it strictly (the first problem, naming its element, is an error;
//! `--repair` applies the explicit default repairs first and lists them in the report), maps
//! it and writes:
//!
//! * `OUT.obj`: the mesh with one `vt` per vertex (planar methods; the sliced mesh for `torus`
//!   and `rect` on a cylinder) or with the vertices moved onto the unit sphere (`sphere`);
//! * `R.json` (`--report`): `method`, `vertices`, `faces`, `flipped_faces`, `zero_area_faces`,
//!   `max_beltrami`, `mean_beltrami`, `max_angle_distortion`, `mean_angle_distortion`,
//!   `harmonic_energy`, and where they apply `module` (quadrilateral: height/width;
//!   cylinder/annulus: `ln(R/r)/2π`), `module_swapped`, `reciprocal_product`, `tau`
//!   (`[re, im]`, reduced), `corners`, `outer`, `mass_center`, plus `weights`, `fell_back`,
//!   `attempts`, `repairs`, `checks` (every check of the algorithm, each with its tolerance
//!   and the reason for it), `measurements` (informational numbers: angle distortion, `|μ|`
//!   distribution, energy, module reciprocity), `notes`, `all_checks_passed`, `lenient`;
//! * `P.png` (`--png`): the layout (or the sphere) coloured by distortion `|μ|` or a
//!   checkerboard.
//!
//! Methods: `disk` (harmonic map onto the unit disk, Eq. 4.8), `rect` (a disk with four
//! corners → rectangle; a surface with two boundaries → rectangle of the cylinder), `annulus`
//! (two boundaries → `r ≤ |w| ≤ 1`), `slit` (≥ 2 boundaries → circular slit domain), `torus`
//! (genus 1 → flat torus, modulus τ), `sphere` (closed genus 0 → unit sphere, §3.3).
//!
//! Exit status (the verdict of [`super::verdict::finish`]): 0 every check passed; 3 a check
//! failed (a folded map, a map that is not conformal enough, a boundary condition, a residual):
//! the outputs are still written for inspection and each failed check is printed on stderr as
//! `check NAME: value V > tolerance T (detail)`; with `--lenient` the same lines are printed,
//! the report says `"lenient": true` and the exit status is 0. 1 unreadable/invalid input or
//! wrong topology (nothing written); 2 bad command line. Zero-area "ears" of `rect` (faces
//! with all corners on one side, which no straight-sided map avoids) are reported in
//! `side_ears` and allowed by its `flips` check. Vertices with duplicate positions (slits)
//! are allowed.
//!
//! `--allow-flips` (disk, rect on a disk, sphere): the map with the `--weights` given
//! (default cotangent) and no fallback to positive weights; a folded result is written, its
//! flips are reported (`flipped_faces`, the `flips` check) and the exit status is 3 unless
//! `--lenient`. This reproduces, e.g., the flipped cotangent map of `bunny.obj` (133 flipped
//! faces). `--no-fallback` is the same (kept for compatibility).
use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use serde::Serialize;

use conformal::diffusion::flatten_dispatch::{flatten_by_method, FlattenError, FlattenOptions, FlattenReport, Flattened};
use conformal::maps::weights::WeightKind;
use conformal::mesh::io;
use conformal::mesh::repair::{repair, RepairOptions};
use conformal::mesh::validate::{validate, validated_allowing, ProblemKind};
use conformal::metric::EdgeLengths;
use conformal::render::{self, png, Rgb};
use conformal::HalfEdgeMesh;

/// The target domain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Method {
    /// Topological disk → unit disk (harmonic map, Eq. 4.8).
    Disk,
    /// Disk with 4 corners → rectangle (quadrilateral); cylinder → rectangle.
    Rect,
    /// Two boundaries → planar annulus.
    Annulus,
    /// Genus 0 with ≥ 2 boundaries → circular slit domain.
    Slit,
    /// Genus 1 → flat torus.
    Torus,
    /// Closed genus 0 → unit sphere.
    Sphere,
}

impl Method {
    fn name(self) -> &'static str {
        match self {
            Method::Disk => "disk",
            Method::Rect => "rect",
            Method::Annulus => "annulus",
            Method::Slit => "slit",
            Method::Torus => "torus",
            Method::Sphere => "sphere",
        }
    }
}

/// Colouring of the picture.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Coloring {
    /// Per-face conformal distortion |μ| (dark = conformal).
    Distortion,
    /// A checkerboard in the target coordinates.
    Checker,
}

/// Arguments of `conformal flatten`.
#[derive(Args, Debug)]
pub struct FlattenArgs {
    /// Input mesh (.obj, .off, .ply).
    pub input: PathBuf,
    /// Target domain.
    #[arg(long, value_enum, default_value = "disk")]
    pub method: Method,
    /// Output OBJ (UVs as `vt`, or sphere positions for `sphere`).
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    /// Write the JSON report here.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Write a PNG picture here.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Edge weights for disk/rect/sphere: cotangent, tutte, mean-value, intrinsic-delaunay.
    #[arg(long, default_value = "cotangent")]
    pub weights: String,
    /// Do not fall back to positive weights when the map folds (same as `--allow-flips`).
    #[arg(long)]
    pub no_fallback: bool,
    /// Keep the map of `--weights` even if it folds (no fallback): written, flips reported,
    /// exit 3 unless `--lenient`.
    #[arg(long)]
    pub allow_flips: bool,
    /// Largest accepted `|μ|` of a face in the `annulus`, `slit` and cylinder `rect` layouts
    /// (their fold test with margin; default 0.9, i.e. dilatation ≤ 19).
    #[arg(long, default_value_t = 0.9)]
    pub max_abs_mu: f64,
    /// Exit 0 even when a check fails (the failed checks are still printed and the report
    /// says `"lenient": true`).
    #[arg(long)]
    pub lenient: bool,
    /// Four boundary vertex ids `a,b,c,d` (counter-clockwise) for `rect` on a disk
    /// (default: boundary vertices at quarter arc lengths).
    #[arg(long)]
    pub corners: Option<String>,
    /// Boundary loop index of the outer boundary for `annulus`, `slit` and `rect` on a
    /// cylinder (default: the longest).
    #[arg(long)]
    pub outer: Option<usize>,
    /// Picture colouring.
    #[arg(long, value_enum, default_value = "distortion")]
    pub color: Coloring,
    /// Picture size in pixels.
    #[arg(long, default_value_t = 800)]
    pub size: usize,
    /// Per-edge lengths to flatten with instead of the Euclidean lengths of the positions
    /// (`edge v0 v1 length` lines, as `conformal hdd --metric-out` and `conformal uniformize`
    /// write; e.g. the heat-diffusion metric, Alg. 9). Every method takes it.
    #[arg(long)]
    pub metric: Option<PathBuf>,
    /// Apply the explicit default repairs (split zero-area slivers, drop degenerate and
    /// duplicate faces, orient, drop unreferenced vertices) and list them in the report.
    #[arg(long)]
    pub repair: bool,
}

/// The JSON report of `flatten`: the file names, the library dispatch's report
/// ([`conformal::diffusion::flatten_dispatch::FlattenReport`], the same struct Python's
/// `conformal.flatten` returns) and the verdict.
#[derive(Serialize, Default)]
struct CliReport {
    input: String,
    output: String,
    #[serde(flatten)]
    r: FlattenReport,
    all_checks_passed: bool,
    lenient: bool,
}

fn one_line(s: String) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn parse_corners(s: &str, n: usize) -> Result<[u32; 4], String> {
    let parts: Vec<&str> = s.split(',').map(|p| p.trim()).collect();
    if parts.len() != 4 {
        return Err(format!("--corners needs 4 comma-separated vertex ids, got {:?}", s));
    }
    let mut out = [0u32; 4];
    for (k, p) in parts.iter().enumerate() {
        let v: u32 = p.parse().map_err(|_| format!("--corners: {p:?} is not a vertex id"))?;
        if v as usize >= n {
            return Err(format!("--corners: vertex {v} does not exist (the mesh has {n} vertices)"));
        }
        out[k] = v;
    }
    Ok(out)
}

/// The options of the library dispatch from the command line (the CLI's own messages for
/// bad `--weights`, `--max-abs-mu`, `--corners` first).
fn options(args: &FlattenArgs, he: &HalfEdgeMesh) -> Result<FlattenOptions, String> {
    WeightKind::parse(&args.weights)
        .ok_or_else(|| format!("unknown --weights {:?} (cotangent, tutte, mean-value, intrinsic-delaunay)", args.weights))?;
    if !(args.max_abs_mu.is_finite() && args.max_abs_mu >= 0.0) {
        return Err(format!("--max-abs-mu must be a finite number >= 0, got {}", args.max_abs_mu));
    }
    let corners = match (&args.corners, args.method) {
        (Some(s), Method::Rect) if he.boundary_loops().len() == 1 => Some(parse_corners(s, he.n_vertices())?),
        _ => None,
    };
    Ok(FlattenOptions {
        method: args.method.name().into(),
        weights: args.weights.clone(),
        allow_flips: args.no_fallback || args.allow_flips,
        max_abs_mu: args.max_abs_mu,
        lenient: args.lenient,
        corners,
        outer: args.outer,
        repair: false,
    })
}

fn checker_colors(triangles: &[[u32; 3]], pts2: &[[f64; 2]], cells: f64) -> Vec<Rgb> {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in pts2.iter().filter(|p| p[0].is_finite() && p[1].is_finite()) {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let cell = ((hi[0] - lo[0]).max(hi[1] - lo[1]) / cells).max(1e-300);
    triangles
        .iter()
        .map(|t| {
            let c = [
                (pts2[t[0] as usize][0] + pts2[t[1] as usize][0] + pts2[t[2] as usize][0]) / 3.0,
                (pts2[t[0] as usize][1] + pts2[t[1] as usize][1] + pts2[t[2] as usize][1]) / 3.0,
            ];
            let i = ((c[0] - lo[0]) / cell).floor() as i64 + ((c[1] - lo[1]) / cell).floor() as i64;
            if i.rem_euclid(2) == 0 {
                [235, 235, 235]
            } else {
                [60, 90, 160]
            }
        })
        .collect()
}

fn write_png(args: &FlattenArgs, out: &Flattened, path: &Path) -> Result<(), String> {
    let tris = out.mesh.triangles();
    let size = args.size.clamp(16, 8192);
    let colors: Vec<Rgb> = match (&out.handle_faces, args.color) {
        // a colon with handles: the relief from the 3D normals, the handle regions marked
        (Some(marked), Coloring::Distortion) => conformal::render::colon::relief_colors(out.mesh.positions(), tris, marked, 3),
        _ => match args.color {
        Coloring::Distortion => {
            // scale to the 99th percentile so one sliver does not darken the whole picture
            let mut v: Vec<f64> = out.mu.iter().copied().filter(|x| x.is_finite()).collect();
            v.sort_by(|a, b| a.total_cmp(b));
            let hi = v.get((v.len() * 99) / 100).copied().filter(|&x| x > 0.0).unwrap_or(1.0);
            render::face_colors(&out.mu, Some((0.0, hi)))
        }
        Coloring::Checker => match &out.uv {
            Some(uv) => checker_colors(tris, uv, 16.0),
            None => {
                // longitude/latitude checkerboard on the sphere
                let ll: Vec<[f64; 2]> = out
                    .mesh
                    .positions()
                    .iter()
                    .map(|p| [p[1].atan2(p[0]), p[2].clamp(-1.0, 1.0).asin()])
                    .collect();
                checker_colors(tris, &ll, 12.0)
            }
        },
        },
    };
    let edge = if tris.len() <= 5000 { Some([40, 40, 40]) } else { None };
    let canvas = match &out.uv {
        Some(uv) => png::draw_layout(tris, uv, &colors, edge, size).0,
        None => png::draw_surface(tris, out.mesh.positions(), &colors, 0.6, 0.4, size),
    };
    canvas.write_png(path).map_err(|e| one_line(format!("{}: {e}", path.display())))
}

/// Run `flatten`; returns the exit code or a one-line error.
pub fn run(args: FlattenArgs) -> Result<i32, String> {
    let shown = args.input.display().to_string();
    let mesh = io::read(&args.input).map_err(|e| one_line(e.to_string()))?;
    let mut report = CliReport { input: shown.clone(), ..Default::default() };
    report.r.method = args.method.name().into();
    let mesh = if args.repair {
        let (fixed, actions, _map) = repair(&mesh, &RepairOptions::default());
        report.r.repairs = Some(actions);
        fixed
    } else {
        mesh
    };
    // duplicate positions are harmless (the maps use connectivity and edge lengths) and are
    // how cut surfaces are stored (slits); every other problem is refused
    let dups = validate(&mesh).iter().filter(|p| p.kind == ProblemKind::DuplicateVertex).count();
    let (mesh, he) = validated_allowing(mesh, &[ProblemKind::DuplicateVertex])
        .map_err(|e| one_line(format!("{shown}: invalid mesh: {e}")))?;
    if dups > 0 {
        report.r.notes.push(format!("{dups} vertices share their position with an earlier vertex (kept apart)"));
    }
    let lengths = match &args.metric {
        Some(m) => {
            report.r.notes.push(format!("metric: the edge lengths of {}", m.display()));
            conformal::diffusion::hdd_metric::read_metric_tsv(m, &he).map_err(|e| one_line(e.to_string()))?
        }
        None => EdgeLengths::from_positions(&he, mesh.positions()).map_err(|e| one_line(format!("{shown}: {e}")))?,
    };
    let o = options(&args, &he).map_err(|e| one_line(format!("{shown}: {e}")))?;
    let r = std::mem::take(&mut report.r);
    let mut out = flatten_by_method(&mesh, &he, &lengths, &o, r).map_err(|e| match e {
        FlattenError::Input(m) => one_line(format!("{shown}: {m}")),
        FlattenError::Lib(e) => one_line(format!("{shown}: {e}")),
    })?;
    report.r = std::mem::take(&mut out.report);
    report.output = args.output.display().to_string();
    io::write(&args.output, &out.mesh, out.uv.as_deref()).map_err(|e| one_line(e.to_string()))?;
    if let Some(p) = &args.png {
        write_png(&args, &out, p)?;
    }
    let mut json = serde_json::to_value(&report).map_err(|e| one_line(format!("cannot encode JSON: {e}")))?;
    let code = super::verdict::finish(&mut json, args.lenient);
    if let Some(p) = &args.report {
        let s = serde_json::to_string_pretty(&json).map_err(|e| one_line(format!("cannot encode JSON: {e}")))?;
        std::fs::write(p, s + "\n").map_err(|e| one_line(format!("{}: {e}", p.display())))?;
    }
    if code != 0 {
        eprintln!(
            "the {} map failed a check ({} flipped, {} zero-area faces); its outputs were written for inspection",
            report.r.method, report.r.flipped_faces, report.r.zero_area_faces
        );
    }
    Ok(code)
}
