//! `conformal verify MESH MAP [--json] [--lenient] [--positions]` and
//! `conformal verify MESH --metric M.tsv [--geometry G] [--json] [--lenient]`: the invariant
//! checks of the independent `verify` crate run on the output of ANY program.
//!
//! **MESH** is the source surface (OBJ/OFF/PLY, read by [`conformal::mesh::io`]; only its
//! positions and faces are used). **MAP** is a mesh file with MESH's faces whose vertex data
//! is the map, read as follows:
//!
//! 1. an OBJ whose every face corner has a `vt` index (or a PLY with `u`, `v` vertex
//!    properties): the map is the texture coordinates. When every vertex uses one `vt` value at
//!    all its corners the map is per vertex (kind `uv`); when the corners of one vertex use
//!    different `vt` values the OBJ is a *seamed* parameterization and everything is verified on
//!    the `vt`-indexed connectivity (kind `uv_seamed`: its boundary is the charts' boundary,
//!    seams included);
//! 2. otherwise (or with `--positions`) the positions: all referenced `z` exactly 0 → a planar map `(u, v, 0)` (kind
//!    `planar`, how libigl users write a flattening); otherwise, when every referenced point is
//!    within 1e-3 of the unit sphere (`| |p| − 1 | ≤ 1e-3`), a map to the sphere (kind
//!    `sphere`), gated by the check `on_unit_sphere` at 1e-9; otherwise an error.
//!
//! Same connectivity means: the same number of faces and face `f` of MAP has the vertex ids
//! of face `f` of MESH, in the same order; otherwise the command fails naming the first
//! differing face. One exception, for `vt` maps only: when MAP's faces differ but every corner
//! of every face of MAP has exactly (bitwise) the position of the same corner of MESH, MAP is
//! MESH cut open (as `conformal flatten --method torus|rect` and `conformal uniformize` write
//! their fundamental domains) and is verified on its own connectivity (kind `uv_cut`).
//!
//! **Checks** (gating; the exit status is 3 when one fails): `flipped_faces` and
//! `zero_area_faces` (exact orientation, [`verify::flips`], tolerance 0; the expected
//! orientation is that of the map's total signed area — signed volume on the sphere — decided
//! exactly), `boundary_self_intersections` (exact segment tests,
//! [`verify::intersections`], tolerance 0), the fold test `beltrami_max_abs_mu < 1` for
//! planar maps ([`verify::cauchy_riemann`]), `sphere_inward_faces` and `on_unit_sphere` for
//! sphere maps. **Measurements** (informational): the |μ| distribution (max, area-weighted
//! mean, 95th percentile, mesh size h), angle distortion `|ln(θ'/θ)|` (histogram) and area
//! distortion `ln(normalised image area / normalised source area)` (quantiles, histogram).
//!
//! **`--metric M.tsv`** (instead of MAP): per-edge lengths in the format `conformal uniformize`
//! writes beside its output (`OUT.lengths.tsv`: `#` comments, a header `edge v0 v1 length`,
//! then one line `e<TAB>v0<TAB>v1<TAB>length` per edge, MESH's vertex ids; three columns
//! `v0 v1 length` are accepted too). Checks: `triangle_inequality` (exact,
//! [`verify::triangle_inequality`]) and `gauss_bonnet_residual` (Thm 3.8,
//! [`verify::gauss_bonnet`]); measurements: the curvature totals. The background geometry is
//! `--geometry` (default `auto`: hyperbolic when χ < 0, spherical for a closed surface with
//! χ = 2, Euclidean otherwise — the choice of `conformal uniformize`).
//!
//! Output: with `--json` the report as JSON on stdout (`flipped_faces`, `flipped`,
//! `zero_area_faces`, `zero_area`, `boundary_self_intersections`, `checks`, `measurements`,
//! `histograms`, `notes`, `all_checks_passed`, `lenient`), otherwise a short summary. Failed
//! checks: one line each on stderr. Exit status: 0 every check passed (or `--lenient`), 3 a
//! check failed, 1 unreadable or inconsistent input (one `error:` line naming the element;
//! never a panic), 2 bad command line.
use std::collections::BTreeSet;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use serde_json::{json, Value};

use conformal::mesh::io::{self, Format};
use conformal::mesh::Mesh;
use conformal::report::Measurement;
use verify::exact::Sign;
use verify::flips::ExpectedOrientation;
use verify::triangle_inequality::Geometry;
use verify::Check;

/// Background geometry of a `--metric`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MetricGeometry {
    /// Hyperbolic when χ < 0, spherical for a closed surface with χ = 2, else Euclidean.
    Auto,
    /// Flat (curvature 0).
    Euclidean,
    /// Curvature −1.
    Hyperbolic,
    /// Curvature +1 (lengths are arcs of the unit sphere).
    Spherical,
}

/// Arguments of `conformal verify`.
#[derive(Args, Debug)]
pub struct VerifyArgs {
    /// The source mesh (.obj, .off, .ply).
    pub mesh: PathBuf,
    /// The map: a mesh file with MESH's faces (UV as `vt`, `(u, v, 0)` positions, or points on
    /// the unit sphere).
    pub map: Option<PathBuf>,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Per-edge lengths (`edge v0 v1 length` lines, as `conformal uniformize` writes) instead
    /// of MAP.
    #[arg(long)]
    pub metric: Option<PathBuf>,
    /// Background geometry of `--metric`.
    #[arg(long, value_enum, default_value = "auto")]
    pub geometry: MetricGeometry,
    /// Report failed checks but exit 0 (the report says `"lenient": true`).
    #[arg(long)]
    pub lenient: bool,
    /// Ignore MAP's texture coordinates (`vt`, PLY `u, v`) and take the map from its vertex
    /// positions (e.g. the sphere of `conformal uniformize`'s genus-0 output, whose `vt` are
    /// the stereographic plane coordinates).
    #[arg(long)]
    pub positions: bool,
}

/// Why the input cannot be verified (exit 1). Every variant names the element.
#[derive(Debug, thiserror::Error)]
pub enum VerifyError {
    /// A file could not be read or parsed.
    #[error("{0}")]
    Read(String),
    /// The command line names no map, or both a map and a metric.
    #[error("{0}")]
    Usage(String),
    /// A mesh without faces.
    #[error("{file}: the mesh has no faces")]
    Empty { file: String },
    /// A referenced vertex (or texture coordinate) with a NaN or infinite coordinate.
    #[error("{file}: {what} {index} has a non-finite coordinate {value}")]
    NonFinite { file: String, what: &'static str, index: usize, value: String },
    /// Different numbers of faces.
    #[error("MAP has {map} faces but MESH has {mesh}: face {face} exists in only one of them")]
    FaceCount { map: usize, mesh: usize, face: usize },
    /// Face `face` has other vertices in MAP than in MESH.
    #[error("MAP is not MESH's connectivity: face {face} is {map:?} in MAP but {mesh:?} in MESH (0-based vertex ids)")]
    Connectivity { face: usize, mesh: [u32; 3], map: [u32; 3] },
    /// Different numbers of vertices in a position map.
    #[error("MAP has {map} vertices but MESH has {mesh}")]
    VertexCount { map: usize, mesh: usize },
    /// Positions that are neither planar nor on the unit sphere.
    #[error("MAP vertex {vertex} at {position:?} is neither in the plane z = 0 (all z must be exactly 0) nor on the unit sphere (| |p| - 1 | = {deviation:e} > 1e-3)")]
    NotAMap { vertex: usize, position: [f64; 3], deviation: f64 },
    /// A malformed or inconsistent metric file.
    #[error("{file}: {msg}")]
    Metric { file: String, msg: String },
}

fn one_line(s: impl std::fmt::Display) -> String {
    s.to_string().split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The largest f64 below 1: the fold test passes when `max |μ| < 1`.
const FOLD_TOLERANCE: f64 = 1.0 - f64::EPSILON / 2.0;
/// Classification bound for a map to the sphere (points farther from it are refused).
const SPHERE_CLASSIFY: f64 = 1e-3;
/// The `on_unit_sphere` check's tolerance.
const SPHERE_TOLERANCE: f64 = 1e-9;
/// Histogram bins.
const BINS: usize = 20;
/// At most this many ids are listed per JSON list of faces / pairs.
const LIST_MAX: usize = 100_000;

/// The map read from MAP.
enum MapData {
    /// Planar map on `triangles` (MESH's, the cut-open or the vt connectivity).
    Planar { kind: &'static str, triangles: Vec<[u32; 3]>, uv: Vec<[f64; 2]>, source: &'static str },
    /// Map to the unit sphere on MESH's triangles.
    Sphere { points: Vec<[f64; 3]> },
}

fn read_file(path: &Path) -> Result<(Format, Vec<u8>), VerifyError> {
    let format = Format::from_path(path).map_err(|e| VerifyError::Read(one_line(format!("{}: {e}", path.display()))))?;
    let bytes = std::fs::read(path).map_err(|e| VerifyError::Read(one_line(format!("{}: {e}", path.display()))))?;
    Ok((format, bytes))
}

fn parse_err(path: &Path, e: impl std::fmt::Display) -> VerifyError {
    VerifyError::Read(one_line(format!("{}: {e}", path.display())))
}

fn referenced(triangles: &[[u32; 3]], n: usize) -> Vec<bool> {
    let mut r = vec![false; n];
    for t in triangles {
        for &v in t {
            if let Some(x) = r.get_mut(v as usize) {
                *x = true;
            }
        }
    }
    r
}

/// First referenced point with a non-finite coordinate.
fn check_finite<const N: usize>(file: &Path, what: &'static str, pts: &[[f64; N]], used: &[bool]) -> Result<(), VerifyError> {
    for (i, p) in pts.iter().enumerate() {
        if used.get(i).copied().unwrap_or(false) && !p.iter().all(|x| x.is_finite()) {
            return Err(VerifyError::NonFinite { file: file.display().to_string(), what, index: i, value: format!("{p:?}") });
        }
    }
    Ok(())
}

/// Read MESH: at least one face, every referenced position finite.
fn read_mesh(path: &Path) -> Result<Mesh, VerifyError> {
    let mesh = io::read(path).map_err(|e| VerifyError::Read(one_line(e)))?;
    if mesh.n_faces() == 0 {
        return Err(VerifyError::Empty { file: path.display().to_string() });
    }
    check_finite(path, "vertex", mesh.positions(), &referenced(mesh.triangles(), mesh.n_vertices()))?;
    Ok(mesh)
}

/// MAP's connectivity against MESH's: `Ok(false)` identical, `Ok(true)` a cut-open copy
/// (allowed only when `cut_allowed`), otherwise the error naming the first differing face.
fn compare_faces(mesh: &Mesh, map: &Mesh, cut_allowed: bool) -> Result<bool, VerifyError> {
    let (a, b) = (mesh.triangles(), map.triangles());
    if a.len() != b.len() {
        return Err(VerifyError::FaceCount { map: b.len(), mesh: a.len(), face: a.len().min(b.len()) });
    }
    let Some(first) = (0..a.len()).find(|&f| a[f] != b[f]) else { return Ok(false) };
    if cut_allowed {
        let (pa, pb) = (mesh.positions(), map.positions());
        let same_corners = a.iter().zip(b).all(|(ta, tb)| (0..3).all(|k| pa[ta[k] as usize] == pb[tb[k] as usize]));
        if same_corners {
            return Ok(true);
        }
    }
    Err(VerifyError::Connectivity { face: first, mesh: a[first], map: b[first] })
}

/// Per-vertex UVs from per-corner texture indices, or `Err(first face)` when a vertex has two
/// different values (a seamed parameterization).
fn per_vertex_uv(triangles: &[[u32; 3]], tex: &[[u32; 3]], texcoords: &[[f64; 2]], n: usize) -> Result<Vec<[f64; 2]>, usize> {
    let mut uv: Vec<Option<[f64; 2]>> = vec![None; n];
    for (f, (t, c)) in triangles.iter().zip(tex).enumerate() {
        for k in 0..3 {
            let value = texcoords[c[k] as usize];
            match &uv[t[k] as usize] {
                None => uv[t[k] as usize] = Some(value),
                Some(old) if old[0].to_bits() == value[0].to_bits() && old[1].to_bits() == value[1].to_bits() => {}
                Some(_) => return Err(f),
            }
        }
    }
    Ok(uv.into_iter().map(|x| x.unwrap_or([0.0, 0.0])).collect())
}

/// Texture coordinates and, for an OBJ, the per-corner texture indices.
type TexData = (Vec<[f64; 2]>, Option<Vec<[u32; 3]>>);

fn read_map(path: &Path, mesh: &Mesh, positions_only: bool, notes: &mut Vec<String>) -> Result<MapData, VerifyError> {
    let (format, bytes) = read_file(path)?;
    let (map_mesh, tex): (Mesh, Option<TexData>) = match format {
        Format::Obj => {
            let d = io::obj::parse_obj(&bytes).map_err(|e| parse_err(path, e))?;
            let tex = match d.triangle_texcoords {
                Some(tc) if !d.texcoords.is_empty() => Some((d.texcoords, Some(tc))),
                _ => None,
            };
            (d.mesh, tex)
        }
        Format::Ply => {
            let d = io::ply::parse_ply(&bytes).map_err(|e| parse_err(path, e))?;
            (d.mesh, d.uv.map(|uv| (uv, None)))
        }
        Format::Off => (io::off::read_off(&bytes).map_err(|e| parse_err(path, e))?, None),
    };
    if map_mesh.n_faces() == 0 {
        return Err(VerifyError::Empty { file: path.display().to_string() });
    }
    let tex = if positions_only {
        if tex.is_some() {
            notes.push("--positions: MAP's texture coordinates ignored, the map is its vertex positions".into());
        }
        None
    } else {
        tex
    };
    let cut = compare_faces(mesh, &map_mesh, tex.is_some())?;
    let triangles = map_mesh.triangles().to_vec();
    let n = map_mesh.n_vertices();
    if let Some((texcoords, corner_tex)) = tex {
        let (kind, tris, uv, source) = match corner_tex {
            // OBJ: per-corner vt indices
            Some(ct) => match per_vertex_uv(&triangles, &ct, &texcoords, n) {
                Ok(uv) => (if cut { "uv_cut" } else { "uv" }, triangles, uv, "vt"),
                Err(f) => {
                    notes.push(format!(
                        "face {f}: the corners of one vertex use different vt values (a seamed parameterization): verified on the vt-indexed connectivity, whose boundary includes the seams"
                    ));
                    (if cut { "uv_cut_seamed" } else { "uv_seamed" }, ct, texcoords, "vt")
                }
            },
            // PLY: per-vertex u, v
            None => (if cut { "uv_cut" } else { "uv" }, triangles, texcoords, "ply_uv"),
        };
        if cut {
            notes.push(
                "MAP's faces are MESH's faces cut open (every corner has MESH's position): verified on MAP's connectivity".into(),
            );
        }
        let used = referenced(&tris, uv.len());
        check_finite(path, "texture coordinate", &uv, &used)?;
        return Ok(MapData::Planar { kind, triangles: tris, uv, source });
    }
    positions_map(path, mesh, triangles, map_mesh.positions())
}

/// A map given by vertex positions on `triangles` (MESH's): planar when every referenced `z`
/// is exactly 0, else on the unit sphere (within [`SPHERE_CLASSIFY`]), else an error.
fn positions_map(path: &Path, mesh: &Mesh, triangles: Vec<[u32; 3]>, pos: &[[f64; 3]]) -> Result<MapData, VerifyError> {
    let n = pos.len();
    if n != mesh.n_vertices() {
        return Err(VerifyError::VertexCount { map: n, mesh: mesh.n_vertices() });
    }
    let used = referenced(&triangles, n);
    check_finite(path, "vertex", pos, &used)?;
    if (0..n).all(|i| !used[i] || pos[i][2] == 0.0) {
        let uv = pos.iter().map(|p| [p[0], p[1]]).collect();
        return Ok(MapData::Planar { kind: "planar", triangles, uv, source: "positions (u, v, 0)" });
    }
    for (i, p) in pos.iter().enumerate() {
        let d = ((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() - 1.0).abs();
        // NaN excluded above; a deviation above the bound is not a sphere map
        if used[i] && d > SPHERE_CLASSIFY {
            return Err(VerifyError::NotAMap { vertex: i, position: *p, deviation: d });
        }
    }
    Ok(MapData::Sphere { points: pos.to_vec() })
}

fn measure(out: &mut Vec<Measurement>, name: &str, value: f64, detail: &str) {
    out.push(Measurement::new(name, value, detail));
}

fn listed(ids: &[usize]) -> Value {
    json!(ids.iter().take(LIST_MAX).collect::<Vec<_>>())
}

fn histogram_json(edges: &[f64], counts: &[usize]) -> Value {
    json!({ "bin_edges": edges, "counts": counts })
}

/// Per-face side lengths of the faces `triangles` over `positions` (indices checked before).
fn lengths_of<const N: usize>(triangles: &[[u32; 3]], positions: &[[f64; N]]) -> Result<Vec<[f64; 3]>, VerifyError> {
    verify::lengths::face_lengths_from_positions(positions, triangles).map_err(|e| VerifyError::Read(one_line(e)))
}

fn distortion_measurements(
    src: &[[f64; 3]],
    img: &[[f64; 3]],
    m: &mut Vec<Measurement>,
    hist: &mut serde_json::Map<String, Value>,
) -> Result<(), VerifyError> {
    let ang = verify::distortion::angle_distortion_histogram_lengths(src, img, BINS).map_err(|e| VerifyError::Read(one_line(e)))?;
    measure(m, "angle_distortion_max", ang.max, "max over corners of |ln(mapped angle / source angle)|");
    measure(m, "angle_distortion_mean", ang.mean, "mean over corners of |ln(mapped angle / source angle)|");
    measure(m, "angle_distortion_skipped_corners", ang.n_skipped as f64, "corners of degenerate source or image triangles");
    hist.insert("angle_distortion".into(), histogram_json(&ang.bin_edges, &ang.counts));
    let area = verify::distortion::area_distortion(src, img, BINS).map_err(|e| VerifyError::Read(one_line(e)))?;
    let d = "ln((image area / total image area) / (source area / total source area)), source-area weighted";
    for (name, v) in [
        ("area_distortion_min", area.min),
        ("area_distortion_p05", area.p05),
        ("area_distortion_p25", area.p25),
        ("area_distortion_median", area.median),
        ("area_distortion_p75", area.p75),
        ("area_distortion_p95", area.p95),
        ("area_distortion_max", area.max),
        ("area_distortion_mean_abs", area.mean_abs_log),
    ] {
        measure(m, name, v, d);
    }
    measure(m, "area_distortion_skipped_faces", area.skipped.len() as f64, "faces with a degenerate source or image triangle");
    hist.insert("area_distortion".into(), histogram_json(&area.bin_edges, &area.counts));
    Ok(())
}

fn verify_map(args: &VerifyArgs, mesh: &Mesh, map_path: &Path) -> Result<Value, VerifyError> {
    let mut notes = Vec::new();
    let data = read_map(map_path, mesh, args.positions, &mut notes)?;
    verify_map_data(mesh, data, notes, &args.mesh.display().to_string(), &map_path.display().to_string())
}

/// The checks of `conformal verify MESH MAP` on a map held in memory (the Python binding's
/// `conformal.verify`, without files): `Uv` one point per vertex of `mesh` (what an OBJ with
/// per-vertex `vt` gives, kind `uv`), `Positions` one point per vertex (what `--positions`
/// reads: planar with every `z` exactly 0, or on the unit sphere). `mesh_name` and `map_name`
/// fill the report's `mesh` and `map` fields. The report before the verdict.
#[allow(dead_code)] // the Python crate's `conformal.verify` (python/src/cli.rs includes this file)
pub fn run_checks_in_memory(mesh: &Mesh, map: InMemoryMap, mesh_name: &str, map_name: &str) -> Result<Value, VerifyError> {
    if mesh.n_faces() == 0 {
        return Err(VerifyError::Empty { file: mesh_name.to_string() });
    }
    let label = Path::new(map_name);
    check_finite(Path::new(mesh_name), "vertex", mesh.positions(), &referenced(mesh.triangles(), mesh.n_vertices()))?;
    let data = match map {
        InMemoryMap::Uv(uv) => {
            if uv.len() != mesh.n_vertices() {
                return Err(VerifyError::VertexCount { map: uv.len(), mesh: mesh.n_vertices() });
            }
            check_finite(label, "texture coordinate", &uv, &referenced(mesh.triangles(), uv.len()))?;
            MapData::Planar { kind: "uv", triangles: mesh.triangles().to_vec(), uv, source: "vt" }
        }
        InMemoryMap::Positions(p) => positions_map(label, mesh, mesh.triangles().to_vec(), &p)?,
    };
    verify_map_data(mesh, data, Vec::new(), mesh_name, map_name)
}

/// A map for [`run_checks_in_memory`].
#[allow(dead_code)] // see run_checks_in_memory
pub enum InMemoryMap {
    /// One planar point per vertex.
    Uv(Vec<[f64; 2]>),
    /// One point per vertex: planar (`z` = 0) or on the unit sphere.
    Positions(Vec<[f64; 3]>),
}

/// The checks on a map already read ([`MapData`]), with the reader's notes.
fn verify_map_data(mesh: &Mesh, data: MapData, mut notes: Vec<String>, mesh_name: &str, map_name: &str) -> Result<Value, VerifyError> {
    // The source metric, face by face: face f of any MAP connectivity is MESH's face f.
    let src = lengths_of(mesh.triangles(), mesh.positions())?;
    let mut checks: Vec<Check> = Vec::new();
    let mut m: Vec<Measurement> = Vec::new();
    let mut hist = serde_json::Map::new();
    let mut r = json!({
        "mesh": mesh_name,
        "map": map_name,
        "vertices": mesh.n_vertices(),
        "faces": mesh.n_faces(),
    });
    match data {
        MapData::Planar { kind, triangles, uv, source } => {
            let flips = verify::flips::flip_report(&triangles, &uv, ExpectedOrientation::SignedArea);
            let ccw = flips.reference != Sign::Negative;
            let orient = if ccw { "counter-clockwise" } else { "clockwise" };
            checks.push(
                Check::at_most("flipped_faces", flips.flipped as f64, 0.0, format!("{} of {} faces against the {orient} orientation of the total signed area{}", flips.flipped, flips.n_faces, flips.flipped_faces.first().map(|f| format!("; first face {f}")).unwrap_or_default()))
                    .because("exact count (orient2d): an orientation-preserving map keeps every face's orientation"),
            );
            checks.push(
                Check::at_most("zero_area_faces", (flips.zero_area + flips.invalid) as f64, 0.0, format!("{} faces of exactly zero signed area{}", flips.zero_area + flips.invalid, flips.zero_area_faces.first().map(|f| format!("; first face {f}")).unwrap_or_default()))
                    .because("exact count (orient2d): a map that is locally injective has no degenerate image face"),
            );
            let bsi = verify::intersections::boundary_self_intersections(&triangles, &uv);
            checks.push(bsi.check());
            // The Beltrami coefficient is relative to the source's orientation: a clockwise
            // map is measured as its mirror image.
            let uv_b: Vec<[f64; 2]> = if ccw { uv.clone() } else { uv.iter().map(|p| [-p[0], p[1]]).collect() };
            let b = verify::cauchy_riemann::beltrami_lengths(&triangles, &src, &uv_b);
            let mut fold = b.check(FOLD_TOLERANCE);
            fold.detail = format!(
                "max |mu| {:.3e} (face {}), {} faces with |mu| > 1, {} with undefined mu{}",
                b.max_abs_mu,
                b.worst_face.map_or("none".to_string(), |f| f.to_string()),
                b.orientation_reversing,
                b.undefined_faces.len(),
                b.undefined_faces.first().map(|f| format!(" (first {f})")).unwrap_or_default()
            );
            if let Some(e) = &b.input_error {
                fold.detail = e.clone();
            }
            checks.push(fold.because(
                "fold test: |mu| < 1 exactly when a face keeps its orientation (det J = |f_z|^2 (1 - |mu|^2) > 0); tolerance = the largest f64 below 1; faces with undefined mu fail",
            ));
            measure(&mut m, "beltrami_max_abs_mu", b.max_abs_mu, &format!("max |mu| over faces (face {:?})", b.worst_face));
            measure(&mut m, "beltrami_mean_abs_mu", b.area_weighted_mean_abs_mu, "source-area-weighted mean |mu|");
            measure(&mut m, "beltrami_p95_abs_mu", b.p95_abs_mu, "source-area-weighted 95th percentile of |mu|");
            measure(&mut m, "beltrami_unweighted_mean_abs_mu", b.mean_abs_mu, "mean |mu| over faces");
            measure(&mut m, "mesh_size", b.mesh_size, "h = mean side / sqrt(total source area); |mu| = O(h) for a discrete conformal map");
            let img = lengths_of(&triangles, &uv)?;
            distortion_measurements(&src, &img, &mut m, &mut hist)?;
            let pairs: Vec<Value> = bsi.pairs.iter().take(LIST_MAX).map(|p| json!([bsi.segments[p[0]], bsi.segments[p[1]]])).collect();
            r["kind"] = json!(kind);
            r["map_source"] = json!(source);
            r["map_vertices"] = json!(uv.len());
            r["map_faces"] = json!(triangles.len());
            r["orientation"] = json!(orient);
            r["flipped_faces"] = json!(flips.flipped);
            r["flipped"] = listed(&flips.flipped_faces);
            r["zero_area_faces"] = json!(flips.zero_area + flips.invalid);
            r["zero_area"] = listed(&flips.zero_area_faces);
            r["boundary_edges"] = json!(bsi.segments.len());
            r["boundary_self_intersections"] = json!(bsi.pairs.len() + bsi.invalid.len());
            r["boundary_intersecting_pairs"] = json!(pairs);
        }
        MapData::Sphere { points } => {
            let tris = mesh.triangles();
            let flips = verify::flips::sphere_flips(tris, &points, ExpectedOrientation::SignedArea);
            let outward = flips.reference != Sign::Negative;
            let orient = if outward { "outward" } else { "inward" };
            checks.push(
                Check::at_most("sphere_inward_faces", flips.flipped as f64, 0.0, format!("{} of {} faces whose normal is against the {orient} orientation of the total signed volume{}", flips.flipped, flips.n_faces, flips.flipped_faces.first().map(|f| format!("; first face {f}")).unwrap_or_default()))
                    .because("exact count (orient3d with the centre): an orientation-preserving map to the sphere keeps every face's normal on one side"),
            );
            checks.push(
                Check::at_most("zero_area_faces", (flips.zero_area + flips.invalid) as f64, 0.0, format!("{} faces degenerate or coplanar with the centre{}", flips.zero_area + flips.invalid, flips.zero_area_faces.first().map(|f| format!("; first face {f}")).unwrap_or_default()))
                    .because("exact count (orient3d): a face of a locally injective map to the sphere is neither degenerate nor through the centre"),
            );
            let used = referenced(tris, points.len());
            let pts: Vec<[f64; 3]> = points.iter().zip(&used).filter(|(_, u)| **u).map(|(p, _)| *p).collect();
            checks.push(verify::flips::on_unit_sphere(&pts, SPHERE_TOLERANCE).because(
                "a map to the sphere puts its points on the unit sphere; 1e-9 allows any writer that normalises in f64 and prints at least 10 significant digits (points within 1e-3 are taken as meant for the sphere and gated here, farther ones are refused)",
            ));
            let boundary = verify::intersections::boundary_edges(tris).len();
            if boundary > 0 {
                notes.push(format!("the mesh has {boundary} boundary edges; boundary self-intersections are not tested on the sphere"));
            }
            let img = lengths_of(tris, &points)?;
            distortion_measurements(&src, &img, &mut m, &mut hist)?;
            notes.push("sphere map: angles and areas of the image are those of the flat (chord) triangles; the Beltrami fold test applies to planar maps only".into());
            r["kind"] = json!("sphere");
            r["map_source"] = json!("positions on the unit sphere");
            r["map_vertices"] = json!(points.len());
            r["map_faces"] = json!(tris.len());
            r["orientation"] = json!(orient);
            r["flipped_faces"] = json!(flips.flipped);
            r["flipped"] = listed(&flips.flipped_faces);
            r["zero_area_faces"] = json!(flips.zero_area + flips.invalid);
            r["zero_area"] = listed(&flips.zero_area_faces);
            r["boundary_edges"] = json!(boundary);
            r["boundary_self_intersections"] = if boundary == 0 { json!(0) } else { Value::Null };
        }
    }
    r["checks"] = json!(checks);
    r["measurements"] = json!(m);
    r["histograms"] = Value::Object(hist);
    r["notes"] = json!(notes);
    Ok(r)
}

/// Parse a per-edge length file: `(line, v0, v1, length)` per edge line, by the library's
/// one lexical rule ([`conformal::diffusion::hdd_metric::parse_metric_rows`], which
/// `flatten --metric` also reads through). Unlike the library reader, a zero or negative
/// length is let through: the exact triangle-inequality check below reports it.
fn parse_metric(path: &Path) -> Result<Vec<(usize, u32, u32, f64)>, VerifyError> {
    let file = path.display().to_string();
    let text = std::fs::read(path).map_err(|e| VerifyError::Read(one_line(format!("{file}: {e}"))))?;
    let text = String::from_utf8_lossy(&text);
    let rows = conformal::diffusion::hdd_metric::parse_metric_rows(&text).map_err(|(_, msg)| VerifyError::Metric { file, msg })?;
    Ok(rows.into_iter().map(|r| (r.line, r.v0, r.v1, r.length)).collect())
}

fn verify_metric(args: &VerifyArgs, mesh: &Mesh, path: &Path) -> Result<Value, VerifyError> {
    let file = path.display().to_string();
    let rows = parse_metric(path)?;
    let tris = mesh.triangles();
    let mesh_edges: BTreeSet<(u32, u32)> =
        verify::lengths::undirected_edges(tris).into_iter().map(|(a, b, _)| (a, b)).collect();
    let mut seen = BTreeSet::new();
    for &(ln, a, b, _) in &rows {
        let key = (a.min(b), a.max(b));
        if !mesh_edges.contains(&key) {
            return Err(VerifyError::Metric { file, msg: format!("line {ln}: {a}-{b} is not an edge of MESH") });
        }
        if !seen.insert(key) {
            return Err(VerifyError::Metric { file, msg: format!("line {ln}: edge {a}-{b} is listed twice") });
        }
    }
    let edges: Vec<[u32; 2]> = rows.iter().map(|r| [r.1, r.2]).collect();
    let lengths: Vec<f64> = rows.iter().map(|r| r.3).collect();
    let fl = verify::lengths::face_lengths_from_edges(tris, &edges, &lengths)
        .map_err(|e| VerifyError::Metric { file: file.clone(), msg: one_line(e) })?;
    let counts = verify::lengths::euler_counts(tris);
    let chi = counts.euler_characteristic;
    let geometry = match args.geometry {
        MetricGeometry::Auto if chi < 0 => Geometry::Hyperbolic,
        MetricGeometry::Auto if chi == 2 && counts.boundary_edges == 0 => Geometry::Spherical,
        MetricGeometry::Auto | MetricGeometry::Euclidean => Geometry::Euclidean,
        MetricGeometry::Hyperbolic => Geometry::Hyperbolic,
        MetricGeometry::Spherical => Geometry::Spherical,
    };
    let lambda = match geometry {
        Geometry::Euclidean => 0.0,
        Geometry::Hyperbolic => -1.0,
        Geometry::Spherical => 1.0,
    };
    let mut checks = Vec::new();
    let ti = verify::triangle_inequality::triangle_inequality(&fl, geometry);
    checks.push(ti.check().because(
        "exact (sums of the f64 lengths decided exactly; perimeter against 2pi by a rational enclosure of pi): a metric's faces must be non-degenerate triangles",
    ));
    // Each corner angle is 2·atan2 of square roots of products of the Kahan factors: a few
    // ulps of pi; 3F angles and V deficits enter compensated sums. 16 eps pi per corner and per
    // vertex bounds the rounding with a wide margin.
    let n_vertices = counts.vertices as f64;
    let tol = 16.0 * f64::EPSILON * PI * (3.0 * tris.len() as f64 + n_vertices + 1.0);
    let gb = verify::gauss_bonnet::gauss_bonnet(tris, &fl, lambda, tol);
    checks.push(gb.check().because(format!(
        "Thm 3.8 holds exactly for any valid metric; tolerance 16 eps pi (3F + V + 1) = {tol:.3e} rad bounds the f64 rounding of the 3F = {} corner angles (a few ulps of pi each) and of the V = {} deficits",
        3 * tris.len(),
        counts.vertices
    )));
    let mut m = Vec::new();
    let (mut kmax_in, mut kmax_bd, mut at_in, mut at_bd) = (0.0f64, 0.0f64, None, None);
    let used = referenced(tris, gb.curvature.len());
    for (i, k) in gb.curvature.iter().enumerate() {
        if !used[i] {
            continue;
        }
        if gb.is_boundary.get(i).copied().unwrap_or(false) {
            if k.abs() > kmax_bd || at_bd.is_none() {
                kmax_bd = k.abs();
                at_bd = Some(i);
            }
        } else if k.abs() > kmax_in || at_in.is_none() {
            kmax_in = k.abs();
            at_in = Some(i);
        }
    }
    measure(&mut m, "total_curvature", gb.total_curvature, "sum of angle-deficit curvatures K_i (radians)");
    measure(&mut m, "lambda_area", gb.lambda_area, "background curvature times total area");
    measure(&mut m, "total_area", gb.area.unwrap_or(0.0), "total area in the background geometry");
    measure(&mut m, "two_pi_chi", 2.0 * PI * chi as f64, "2 pi chi, chi = V - E + F of MESH");
    measure(&mut m, "max_abs_curvature_interior", kmax_in, &format!("max |K_i| over interior vertices (vertex {at_in:?}); 0 for a flat or hyperbolic uniformization"));
    measure(&mut m, "max_abs_curvature_boundary", kmax_bd, &format!("max |pi - angle sum| over boundary vertices (vertex {at_bd:?})"));
    measure(&mut m, "triangle_min_relative_margin", ti.min_relative_margin, "min (l_i + l_j - l_k)/perimeter over valid faces");
    let name = |g: Geometry| match g {
        Geometry::Euclidean => "euclidean",
        Geometry::Hyperbolic => "hyperbolic",
        Geometry::Spherical => "spherical",
    };
    Ok(json!({
        "mesh": args.mesh.display().to_string(),
        "metric": file,
        "kind": "metric",
        "geometry": name(geometry),
        "vertices": mesh.n_vertices(),
        "faces": tris.len(),
        "edges": rows.len(),
        "euler_characteristic": chi,
        "violating_faces": ti.violating.iter().take(LIST_MAX).collect::<Vec<_>>(),
        "checks": checks,
        "measurements": m,
        "notes": Vec::<String>::new(),
    }))
}

fn num(r: &Value, k: &str) -> String {
    match &r[k] {
        Value::Number(n) => n.to_string(),
        Value::Null => "n/a".into(),
        v => v.to_string(),
    }
}

fn measurement(r: &Value, name: &str) -> f64 {
    r["measurements"]
        .as_array()
        .and_then(|a| a.iter().find(|x| x["name"] == name))
        .and_then(|x| x["value"].as_f64())
        .unwrap_or(f64::NAN)
}

fn summary(r: &Value) -> String {
    let mut s = String::new();
    let checks = r["checks"].as_array().cloned().unwrap_or_default();
    let passed = checks.iter().filter(|c| c["pass"] == json!(true)).count();
    if r["kind"] == "metric" {
        s += &format!(
            "{} + {}: {} metric on {} faces, chi {}\n",
            r["mesh"].as_str().unwrap_or(""),
            r["metric"].as_str().unwrap_or(""),
            r["geometry"].as_str().unwrap_or(""),
            num(r, "faces"),
            num(r, "euler_characteristic")
        );
        s += &format!(
            "triangle inequality violations: {}\ntotal curvature {:.12}, lambda*area {:.12}, 2 pi chi {:.12}; max |K| interior {:.3e}\n",
            r["violating_faces"].as_array().map_or(0, |a| a.len()),
            measurement(r, "total_curvature"),
            measurement(r, "lambda_area"),
            measurement(r, "two_pi_chi"),
            measurement(r, "max_abs_curvature_interior")
        );
    } else {
        s += &format!(
            "{} -> {}: {} map ({}), {} faces, {} orientation\n",
            r["mesh"].as_str().unwrap_or(""),
            r["map"].as_str().unwrap_or(""),
            r["kind"].as_str().unwrap_or(""),
            r["map_source"].as_str().unwrap_or(""),
            num(r, "map_faces"),
            r["orientation"].as_str().unwrap_or("")
        );
        let first: Vec<String> = r["flipped"].as_array().map(|a| a.iter().take(10).map(|x| x.to_string()).collect()).unwrap_or_default();
        s += &format!("flipped faces: {}{}\n", num(r, "flipped_faces"), if first.is_empty() { String::new() } else { format!(" (first: {})", first.join(", ")) });
        s += &format!("zero-area faces: {}\n", num(r, "zero_area_faces"));
        s += &format!("boundary self-intersections: {} (of {} boundary edges)\n", num(r, "boundary_self_intersections"), num(r, "boundary_edges"));
        if r["kind"] != "sphere" {
            s += &format!(
                "|mu|: max {:.3e}, area-weighted mean {:.3e}, 95th percentile {:.3e} (mesh size h {:.3e})\n",
                measurement(r, "beltrami_max_abs_mu"),
                measurement(r, "beltrami_mean_abs_mu"),
                measurement(r, "beltrami_p95_abs_mu"),
                measurement(r, "mesh_size")
            );
        }
        s += &format!(
            "angle distortion |ln(angle ratio)|: max {:.3e}, mean {:.3e}\narea distortion ln(area ratio): 5% {:.3e}, median {:.3e}, 95% {:.3e}\n",
            measurement(r, "angle_distortion_max"),
            measurement(r, "angle_distortion_mean"),
            measurement(r, "area_distortion_p05"),
            measurement(r, "area_distortion_median"),
            measurement(r, "area_distortion_p95")
        );
    }
    let failed: Vec<&str> = checks.iter().filter(|c| c["pass"] != json!(true)).filter_map(|c| c["name"].as_str()).collect();
    s += &format!(
        "checks: {passed} of {} passed{}",
        checks.len(),
        if failed.is_empty() { String::new() } else { format!("; failed: {}", failed.join(", ")) }
    );
    s
}

/// Run `verify`; returns the exit code or a one-line error (exit 1).
pub fn run(args: VerifyArgs) -> Result<i32, String> {
    let mut report = run_checks(&args).map_err(one_line)?;
    let code = super::verdict::finish(&mut report, args.lenient);
    if args.json {
        let s = serde_json::to_string_pretty(&report).map_err(|e| one_line(format!("cannot encode JSON: {e}")))?;
        println!("{s}");
    } else {
        println!("{}", summary(&report));
    }
    Ok(code)
}

/// Read the inputs and run every check; the report before the verdict.
pub fn run_checks(args: &VerifyArgs) -> Result<Value, VerifyError> {
    let mesh = read_mesh(&args.mesh)?;
    match (&args.map, &args.metric) {
        (Some(map), None) => verify_map(args, &mesh, map),
        (None, Some(metric)) => verify_metric(args, &mesh, metric),
        (Some(_), Some(_)) => Err(VerifyError::Usage("give either MAP or --metric M.tsv, not both".into())),
        (None, None) => Err(VerifyError::Usage("give MAP (a mesh file with MESH's faces) or --metric M.tsv".into())),
    }
}
