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

use conformal::maps::harmonic::{disk_harmonic_map, planar_quality, DiskMapOptions, PlanarQuality};
use conformal::maps::quadrilateral::{quadrilateral_map, quarter_corners, QuadOptions};
use conformal::maps::spherical::{spherical_conformal_map, SphereOptions};
use conformal::maps::weights::WeightKind;
use conformal::maps::{holomorphic, slit};
use conformal::mesh::repair::{repair, RepairAction, RepairOptions};
use conformal::mesh::validate::{validate, validated_allowing, ProblemKind};
use conformal::mesh::{io, Mesh};
use conformal::metric::EdgeLengths;
use conformal::render::{self, png, Rgb};
use conformal::maps::MapError;
use conformal::report::{Check, CheckPolicy, Measurement, Report};
use conformal::{HalfEdgeMesh, VertexId};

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

/// The JSON report of `flatten`.
#[derive(Serialize, Default)]
struct FlattenReport {
    input: String,
    method: String,
    output: String,
    vertices: usize,
    faces: usize,
    /// Vertices and faces of the written mesh (differs for sliced layouts).
    output_vertices: usize,
    output_faces: usize,
    algorithm: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    weights: Option<WeightKind>,
    fell_back: bool,
    flipped_faces: usize,
    zero_area_faces: usize,
    max_beltrami: f64,
    mean_beltrami: f64,
    area_weighted_beltrami: f64,
    max_angle_distortion: f64,
    mean_angle_distortion: f64,
    harmonic_energy: f64,
    image_area: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    module: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    module_swapped: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    reciprocal_product: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    tau: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    tau_unreduced: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    corners: Option<[u32; 4]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    side_ears: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    outer: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    mass_center: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    attempts: Option<serde_json::Value>,
    #[serde(skip_serializing_if = "Option::is_none")]
    repairs: Option<Vec<RepairAction>>,
    /// Genus > 0 layouts (a colon with handles): the input genus.
    #[serde(skip_serializing_if = "Option::is_none")]
    genus: Option<usize>,
    /// Genus > 0 layouts: the handle regions (`faces`, `centroid`, `vertices`, `size`,
    /// `curvature`, `genus`, ...), placed per face in the output.
    #[serde(skip_serializing_if = "Option::is_none")]
    handles: Option<Vec<conformal::diffusion::handles::HandleRegion>>,
    /// Genus > 0 layouts: flipped or degenerate faces among the per-face images of the
    /// handle regions (a measurement; `flipped_faces` counts the faces outside them).
    #[serde(skip_serializing_if = "Option::is_none")]
    flipped_faces_in_handles: Option<usize>,
    /// Genus > 0 rectangle: width (the period 2π) and height (2π·module).
    #[serde(skip_serializing_if = "Option::is_none")]
    width: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    height: Option<f64>,
    all_checks_passed: bool,
    lenient: bool,
    checks: Vec<Check>,
    measurements: Vec<Measurement>,
    notes: Vec<String>,
}

/// The result of an algorithm, also when its checks failed (then taken out of the
/// [`conformal::report::CheckFailure`], so that it is written for inspection).
fn take<T: Clone + 'static>(r: Result<(T, Report), MapError>) -> Result<(T, Report), String> {
    match r {
        Ok(x) => Ok(x),
        Err(MapError::CheckFailed(f)) => match f.result::<T>() {
            Some(t) => Ok((t.clone(), f.report.clone())),
            None => Err(one_line(f.to_string())),
        },
        Err(e) => Err(one_line(e.to_string())),
    }
}

fn one_line(s: String) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// What a method produced: the mesh to write, its UVs (planar) and the picture data.
struct Output {
    mesh: Mesh,
    uv: Option<Vec<[f64; 2]>>,
    /// per-face |μ| for the distortion colouring
    mu: Vec<f64>,
    /// per-face colours that replace the `--color` ones (genus > 0: relief with the handle
    /// regions marked)
    colors: Option<Vec<Rgb>>,
}

fn parse_corners(s: &str, n: usize) -> Result<[VertexId; 4], String> {
    let parts: Vec<&str> = s.split(',').map(|p| p.trim()).collect();
    if parts.len() != 4 {
        return Err(format!("--corners needs 4 comma-separated vertex ids, got {:?}", s));
    }
    let mut out = [VertexId(0); 4];
    for (k, p) in parts.iter().enumerate() {
        let v: u32 = p.parse().map_err(|_| format!("--corners: {p:?} is not a vertex id"))?;
        if v as usize >= n {
            return Err(format!("--corners: vertex {v} does not exist (the mesh has {n} vertices)"));
        }
        out[k] = VertexId(v);
    }
    Ok(out)
}

fn fill_quality(r: &mut FlattenReport, q: &PlanarQuality) {
    r.flipped_faces = q.flipped_faces;
    r.zero_area_faces = q.zero_area_faces;
    r.max_beltrami = q.max_beltrami;
    r.mean_beltrami = q.mean_beltrami;
    r.area_weighted_beltrami = q.area_weighted_beltrami;
    r.max_angle_distortion = q.max_angle_distortion;
    r.mean_angle_distortion = q.mean_angle_distortion;
    r.harmonic_energy = q.harmonic_energy;
    r.image_area = q.image_area;
}

fn face_mu(triangles: &[[u32; 3]], fl: &[[f64; 3]], uv: &[[f64; 2]]) -> Vec<f64> {
    verify::cauchy_riemann::beltrami_lengths(triangles, fl, uv)
        .faces
        .iter()
        .map(|b| b.map_or(1.0, |b| b.abs_mu.min(1.0)))
        .collect()
}

/// A sliced layout (torus, cylinder rectangle): the mesh of the sliced surface, its metric,
/// and its quality.
fn sliced_output(
    mesh: &Mesh,
    lengths: &EdgeLengths,
    sliced: &conformal::topology::cut::Sliced,
    uv: Vec<[f64; 2]>,
    r: &mut FlattenReport,
    checks: &mut Vec<Check>,
) -> Result<Output, String> {
    let pos: Vec<[f64; 3]> = sliced.to_original.iter().map(|v| mesh.positions()[v.idx()]).collect();
    let sl: Vec<f64> = sliced.edge_to_original.iter().map(|e| lengths.get(*e)).collect();
    let sl = EdgeLengths::new_unchecked(&sliced.mesh, sl).map_err(|e| e.to_string())?;
    let (q, c) = planar_quality(&sliced.mesh, &sl, &uv).map_err(|e| e.to_string())?;
    fill_quality(r, &q);
    checks.extend(c.into_iter().map(|mut c| {
        c.name = format!("written_layout_{}", c.name);
        c
    }));
    let fl = conformal::maps::harmonic::face_lengths(&sliced.mesh, &sl);
    let mu = face_mu(&sliced.triangles, &fl, &uv);
    let out_mesh = Mesh::new(pos, sliced.triangles.clone()).map_err(|e| e.to_string())?;
    Ok(Output { mesh: out_mesh, uv: Some(uv), mu, colors: None })
}

fn merge_report(r: &mut FlattenReport, rep: Report, checks: Vec<Check>) {
    r.checks.extend(rep.all_checks().into_iter().cloned());
    r.checks.extend(checks);
    r.algorithm = rep.algorithm;
    r.notes.extend(rep.notes);
    r.measurements.extend(rep.measurements);
}

fn slit_params(args: &FlattenArgs, policy: CheckPolicy) -> slit::SlitParams {
    let tolerances = conformal::maps::periods::CheckTolerances { mu: args.max_abs_mu, ..Default::default() };
    slit::SlitParams { outer: args.outer, policy, tolerances, ..Default::default() }
}

fn run_method(
    args: &FlattenArgs,
    mesh: &Mesh,
    he: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    r: &mut FlattenReport,
) -> Result<Output, String> {
    let weights = WeightKind::parse(&args.weights)
        .ok_or_else(|| format!("unknown --weights {:?} (cotangent, tutte, mean-value, intrinsic-delaunay)", args.weights))?;
    let map_err = |e: conformal::maps::MapError| one_line(e.to_string());
    if !(args.max_abs_mu.is_finite() && args.max_abs_mu >= 0.0) {
        return Err(format!("--max-abs-mu must be a finite number >= 0, got {}", args.max_abs_mu));
    }
    let policy = CheckPolicy::lenient_if(args.lenient);
    let no_fallback = args.no_fallback || args.allow_flips;
    let fl = conformal::maps::harmonic::face_lengths(he, lengths);
    let mut extra = Vec::new();
    let out = match args.method {
        Method::Disk => {
            let mut o = DiskMapOptions { weights, policy, ..Default::default() };
            if no_fallback {
                o.fallback.clear();
            }
            let (d, rep) = take(disk_harmonic_map(he, lengths, &o))?;
            fill_quality(r, &d.quality);
            r.weights = Some(d.weights);
            r.fell_back = d.fell_back;
            r.attempts = serde_json::to_value(&d.attempts).ok();
            merge_report(r, rep, vec![]);
            let mu = face_mu(he.triangles(), &fl, &d.uv);
            Output { mesh: mesh.clone(), uv: Some(d.uv), mu, colors: None }
        }
        Method::Rect if he.boundary_loops().len() == 1 => {
            let corners = match &args.corners {
                Some(s) => parse_corners(s, he.n_vertices())?,
                None => quarter_corners(he, lengths).map_err(map_err)?,
            };
            let mut o = QuadOptions { weights, policy, ..Default::default() };
            if no_fallback {
                o.fallback.clear();
            }
            let (qm, rep) = take(quadrilateral_map(he, lengths, corners, &o))?;
            fill_quality(r, &qm.quality);
            r.weights = Some(qm.weights);
            r.fell_back = qm.fell_back;
            r.module = Some(qm.module);
            r.module_swapped = Some(qm.module_swapped);
            r.reciprocal_product = Some(qm.reciprocal_product);
            r.corners = Some(corners.map(|v| v.0));
            r.side_ears = Some(qm.side_ears.len());
            r.attempts = serde_json::to_value(&qm.attempts).ok();
            merge_report(r, rep, vec![]);
            let mu = face_mu(he.triangles(), &fl, &qm.uv);
            Output { mesh: mesh.clone(), uv: Some(qm.uv), mu, colors: None }
        }
        Method::Rect => {
            let p = slit_params(args, policy);
            let (pm, rep) = take(slit::rectangle_map_with(he, lengths, &p))?;
            r.module = pm.module;
            r.outer = Some(pm.outer);
            let out = match &pm.sliced {
                Some(s) => sliced_output(mesh, lengths, s, pm.uv.clone(), r, &mut extra)?,
                None => return Err("rectangle map returned no sliced surface".into()),
            };
            merge_report(r, rep, extra);
            out
        }
        Method::Annulus | Method::Slit => {
            let p = slit_params(args, policy);
            let (pm, rep) = take(if args.method == Method::Annulus {
                slit::annulus_map_with(he, lengths, &p)
            } else {
                slit::slit_map_with(he, lengths, &p)
            })?;
            r.module = pm.module;
            r.outer = Some(pm.outer);
            // the numbers only: the map's own report checks flips (slit tips apart) and |mu|
            let (q, _) = planar_quality(he, lengths, &pm.uv).map_err(map_err)?;
            fill_quality(r, &q);
            merge_report(r, rep, vec![]);
            let mu = face_mu(he.triangles(), &fl, &pm.uv);
            Output { mesh: mesh.clone(), uv: Some(pm.uv), mu, colors: None }
        }
        Method::Torus => {
            let (tm, rep) = take(holomorphic::torus_map(he, lengths, &holomorphic::HolomorphicParams { policy, ..Default::default() }))?;
            r.tau = Some(tm.tau);
            r.tau_unreduced = Some(tm.tau_unreduced);
            let out = sliced_output(mesh, lengths, &tm.sliced, tm.uv.clone(), r, &mut extra)?;
            merge_report(r, rep, extra);
            out
        }
        Method::Sphere => {
            let o = SphereOptions { weights, fallback: !no_fallback, policy, ..Default::default() };
            let (sm, rep) = take(spherical_conformal_map(he, lengths, &o))?;
            let q = &sm.quality;
            r.flipped_faces = q.flipped_faces;
            r.zero_area_faces = q.zero_area_faces;
            r.max_beltrami = q.max_beltrami;
            r.mean_beltrami = q.mean_beltrami;
            r.max_angle_distortion = q.max_angle_distortion;
            r.mean_angle_distortion = q.mean_angle_distortion;
            r.harmonic_energy = q.harmonic_energy;
            r.image_area = q.image_area;
            r.mass_center = Some(q.mass_center);
            r.area_weighted_beltrami = q.area_weighted_beltrami;
            r.weights = Some(sm.weights);
            r.fell_back = sm.fell_back;
            r.attempts = serde_json::to_value(&sm.attempts).ok();
            merge_report(r, rep, vec![]);
            // per-face angle distortion for the colouring
            let mu: Vec<f64> = he
                .triangles()
                .iter()
                .zip(&fl)
                .map(|(t, l)| {
                    let p = t.map(|i| sm.points[i as usize]);
                    let d = |a: [f64; 3], b: [f64; 3]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
                    let m = [d(p[1], p[2]), d(p[2], p[0]), d(p[0], p[1])];
                    match (verify::gauss_bonnet::euclidean_angles(*l), verify::gauss_bonnet::euclidean_angles(m)) {
                        (Some(a), Some(b)) => (0..3).map(|k| (b[k] / a[k]).ln().abs()).fold(0.0, f64::max).min(1.0),
                        _ => 1.0,
                    }
                })
                .collect();
            let out_mesh = Mesh::new(sm.points.clone(), mesh.triangles().to_vec()).map_err(|e| e.to_string())?;
            Output { mesh: out_mesh, uv: None, mu, colors: None }
        }
    };
    Ok(out)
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

fn write_png(args: &FlattenArgs, out: &Output, path: &Path) -> Result<(), String> {
    let tris = out.mesh.triangles();
    let size = args.size.clamp(16, 8192);
    let colors: Vec<Rgb> = match (&out.colors, args.color) {
        (Some(c), Coloring::Distortion) => c.clone(),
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

/// `rect`/`annulus`/`slit` on a surface of genus > 0 with two boundary loops (a colon with
/// handles): the boundary-basis form laid out outside the handle regions
/// ([`conformal::diffusion::handle_layout`]). The written mesh is the complement sliced along
/// one path between the boundaries plus every handle-region face with its own three
/// vertices (its own image, anchored at a corner already laid out); the quality numbers and
/// `written_layout_*` checks are those of the faces outside the regions.
fn run_handles(args: &FlattenArgs, mesh: &Mesh, he: &HalfEdgeMesh, lengths: &EdgeLengths, r: &mut FlattenReport) -> Result<Output, String> {
    use conformal::diffusion::flatten::{FlattenMethod, FlattenParams};
    use conformal::diffusion::handle_layout::{complement_mesh, flatten_with_handles, HandleLayout};
    if !(args.max_abs_mu.is_finite() && args.max_abs_mu >= 0.0) {
        return Err(format!("--max-abs-mu must be a finite number >= 0, got {}", args.max_abs_mu));
    }
    let policy = CheckPolicy::lenient_if(args.lenient);
    let method = match args.method {
        Method::Rect => FlattenMethod::Rectangle,
        Method::Annulus => FlattenMethod::Annulus,
        _ => FlattenMethod::Slit,
    };
    let tolerances = conformal::maps::periods::CheckTolerances { mu: args.max_abs_mu, ..Default::default() };
    let fp = FlattenParams { method, outer: args.outer, tolerances, policy };
    let hp = conformal::diffusion::handles::HandleParams { policy, ..Default::default() };
    let (lay, rep): (HandleLayout, Report) = super::hdd::take_hdd(flatten_with_handles(he, mesh.positions(), lengths, &fp, &hp))?;
    let (sub, sl, suv, _faces) = complement_mesh(he, lengths, &lay).map_err(|e| one_line(e.to_string()))?;
    let (q, c) = planar_quality(&sub, &sl, &suv).map_err(|e| one_line(e.to_string()))?;
    fill_quality(r, &q);
    let extra: Vec<Check> = c
        .into_iter()
        .map(|mut c| {
            c.name = format!("written_layout_{}", c.name);
            c.detail = format!("faces outside the handle regions: {}", c.detail);
            c
        })
        .collect();
    r.module = Some(lay.module);
    r.outer = Some(lay.flattening.outer);
    r.genus = Some(lay.genus);
    r.flipped_faces_in_handles = Some(lay.flips_inside.len());
    if method == FlattenMethod::Rectangle {
        r.width = Some(lay.width);
        r.height = Some(lay.height);
    }
    r.handles = Some(lay.regions.clone());
    merge_report(r, rep, extra);
    let marked: Vec<bool> = lay.region_of_face.iter().map(|x| x.is_some()).collect();
    let colors = conformal::render::colon::relief_colors(mesh.positions(), mesh.triangles(), &marked, 3);
    let fl = conformal::maps::harmonic::face_lengths(he, lengths);
    let mu = face_mu(&lay.triangles, &fl, &lay.uv);
    let pos: Vec<[f64; 3]> = lay.to_original.iter().map(|&v| mesh.positions()[v as usize]).collect();
    let out_mesh = Mesh::new(pos, lay.triangles.clone()).map_err(|e| one_line(e.to_string()))?;
    Ok(Output { mesh: out_mesh, uv: Some(lay.uv), mu, colors: Some(colors) })
}

/// Run `flatten`; returns the exit code or a one-line error.
pub fn run(args: FlattenArgs) -> Result<i32, String> {
    let shown = args.input.display().to_string();
    let mesh = io::read(&args.input).map_err(|e| one_line(e.to_string()))?;
    let mut report = FlattenReport { input: shown.clone(), method: args.method.name().into(), ..Default::default() };
    let mesh = if args.repair {
        let (fixed, actions, _map) = repair(&mesh, &RepairOptions::default());
        report.repairs = Some(actions);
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
        report.notes.push(format!("{dups} vertices share their position with an earlier vertex (kept apart)"));
    }
    let lengths = match &args.metric {
        Some(m) => {
            report.notes.push(format!("metric: the edge lengths of {}", m.display()));
            conformal::diffusion::hdd_metric::read_metric_tsv(m, &he).map_err(|e| one_line(e.to_string()))?
        }
        None => EdgeLengths::from_positions(&he, mesh.positions()).map_err(|e| one_line(format!("{shown}: {e}")))?,
    };
    report.vertices = mesh.n_vertices();
    report.faces = mesh.n_faces();
    let with_handles = matches!(args.method, Method::Rect | Method::Annulus | Method::Slit)
        && he.boundary_loops().len() == 2
        && he.n_components() == 1
        && he.genus().is_some_and(|g| g > 0);
    let out = if with_handles { run_handles(&args, &mesh, &he, &lengths, &mut report) } else { run_method(&args, &mesh, &he, &lengths, &mut report) }
        .map_err(|e| one_line(format!("{shown}: {e}")))?;
    report.output = args.output.display().to_string();
    report.output_vertices = out.mesh.n_vertices();
    report.output_faces = out.mesh.n_faces();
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
            report.method, report.flipped_faces, report.zero_area_faces
        );
    }
    Ok(code)
}
