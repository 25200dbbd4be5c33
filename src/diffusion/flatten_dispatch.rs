//! The one dispatch of `conformal flatten --method disk|rect|annulus|slit|torus|sphere`
//! (CLI `src/cli/flatten.rs`) and `conformal.flatten` (Python `python/src/flat.rs`) on a
//! validated mesh with a given metric: which library map each method runs, with which
//! options, and how its result and report are gathered, so both front ends give the same bits.
//!
//! `rect`/`annulus`/`slit` on a connected surface of genus > 0 with two boundary loops (a
//! colon with handles) go to [`super::handle_layout::flatten_with_handles`] (Alg. 9 with the
//! boundary basis, the handles not cut; the written mesh is the complement of the handle
//! regions sliced between the boundaries plus each region face with its own three vertices);
//! everything else to the `maps` algorithms (genus 0 unchanged).
use serde::Serialize;

use crate::maps::harmonic::{disk_harmonic_map, planar_quality, DiskMapOptions, PlanarQuality};
use crate::maps::quadrilateral::{quadrilateral_map, quarter_corners, QuadOptions};
use crate::maps::spherical::{spherical_conformal_map, SphereOptions};
use crate::maps::weights::WeightKind;
use crate::maps::MapError;
use crate::maps::{holomorphic, slit};
use crate::mesh::repair::{repair, RepairAction, RepairOptions};
use crate::mesh::validate::{validate, validated_allowing, ProblemKind};
use crate::mesh::Mesh;
use crate::metric::EdgeLengths;
use crate::report::{Check, CheckPolicy, Measurement, Report};
use crate::{HalfEdgeMesh, VertexId};

/// Why a flattening could not be computed (a failed check is not one of these: it is in the
/// report).
#[derive(Debug)]
pub enum FlattenError {
    /// Bad arguments (method, weights, corners, ...): `conformal.InputError`.
    Input(String),
    /// A library error: its module's exception class.
    Lib(crate::Error),
}

impl<E: Into<crate::Error>> From<E> for FlattenError {
    fn from(e: E) -> Self {
        FlattenError::Lib(e.into())
    }
}

/// The options of `conformal flatten` that concern the map (no file, picture or colour).
#[derive(Debug, Clone)]
pub struct FlattenOptions {
    pub method: String,
    pub weights: String,
    pub allow_flips: bool,
    pub max_abs_mu: f64,
    pub lenient: bool,
    pub corners: Option<[u32; 4]>,
    pub outer: Option<usize>,
    pub repair: bool,
}

impl Default for FlattenOptions {
    fn default() -> Self {
        FlattenOptions {
            method: "disk".into(),
            weights: "cotangent".into(),
            allow_flips: false,
            max_abs_mu: 0.9,
            lenient: false,
            corners: None,
            outer: None,
            repair: false,
        }
    }
}

/// The report of `conformal flatten --report` (the same fields, less the file names).
#[derive(Serialize, Default)]
pub struct FlattenReport {
    pub method: String,
    pub vertices: usize,
    pub faces: usize,
    pub output_vertices: usize,
    pub output_faces: usize,
    pub algorithm: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub weights: Option<WeightKind>,
    pub fell_back: bool,
    pub flipped_faces: usize,
    pub zero_area_faces: usize,
    pub max_beltrami: f64,
    pub mean_beltrami: f64,
    pub area_weighted_beltrami: f64,
    pub max_angle_distortion: f64,
    pub mean_angle_distortion: f64,
    pub harmonic_energy: f64,
    pub image_area: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub module: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub module_swapped: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reciprocal_product: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tau: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tau_unreduced: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub corners: Option<[u32; 4]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub side_ears: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub outer: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mass_center: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub attempts: Option<serde_json::Value>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub repairs: Option<Vec<RepairAction>>,
    /// Genus > 0 layouts (a colon with handles): the input genus.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub genus: Option<usize>,
    /// Genus > 0 layouts: the handle regions (`faces`, `centroid`, `vertices`, `size`,
    /// `curvature`, `genus`, ...), placed per face in the output.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub handles: Option<Vec<super::handles::HandleRegion>>,
    /// Genus > 0 layouts: flipped or degenerate faces among the per-face images of the handle
    /// regions (a measurement; `flipped_faces` counts the faces outside them).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub flipped_faces_in_handles: Option<usize>,
    /// Genus > 0 rectangle: width (the period 2π).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub width: Option<f64>,
    /// Genus > 0 rectangle: height (2π·module).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub height: Option<f64>,
    pub checks: Vec<Check>,
    pub measurements: Vec<Measurement>,
    pub notes: Vec<String>,
}

/// What a method produced.
pub struct Flattened {
    /// The written mesh (the input, the sliced surface for torus / cylinder rect, or the
    /// sphere positions for `sphere`).
    pub mesh: Mesh,
    /// Planar methods: one point per vertex of `mesh`.
    pub uv: Option<Vec<[f64; 2]>>,
    /// Sliced layouts: the input vertex of each vertex of `mesh`.
    pub to_original: Option<Vec<u32>>,
    /// Per face of `mesh`: `|μ|` (planar methods) or the angle distortion (sphere), in
    /// `[0, 1]`, for the distortion picture.
    pub mu: Vec<f64>,
    /// Genus > 0 layouts: per face, whether it is a handle-region face (placed per face).
    pub handle_faces: Option<Vec<bool>>,
    /// The report before the verdict.
    pub report: FlattenReport,
}

fn take<T: Clone + 'static>(r: Result<(T, Report), MapError>) -> Result<(T, Report), FlattenError> {
    match r {
        Ok(x) => Ok(x),
        Err(MapError::CheckFailed(f)) => match f.result::<T>() {
            Some(t) => Ok((t.clone(), f.report.clone())),
            None => Err(FlattenError::Lib(MapError::CheckFailed(f).into())),
        },
        Err(e) => Err(e.into()),
    }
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

fn merge_report(r: &mut FlattenReport, rep: Report, checks: Vec<Check>) {
    r.checks.extend(rep.all_checks().into_iter().cloned());
    r.checks.extend(checks);
    r.algorithm = rep.algorithm;
    r.notes.extend(rep.notes);
    r.measurements.extend(rep.measurements);
}

fn sliced_output(
    mesh: &Mesh,
    lengths: &EdgeLengths,
    sliced: &crate::topology::cut::Sliced,
    uv: Vec<[f64; 2]>,
    r: &mut FlattenReport,
    checks: &mut Vec<Check>,
) -> Result<MethodOut, FlattenError> {
    let pos: Vec<[f64; 3]> = sliced.to_original.iter().map(|v| mesh.positions()[v.idx()]).collect();
    let sl: Vec<f64> = sliced.edge_to_original.iter().map(|e| lengths.get(*e)).collect();
    let sl = EdgeLengths::new_unchecked(&sliced.mesh, sl)?;
    let (q, c) = planar_quality(&sliced.mesh, &sl, &uv)?;
    fill_quality(r, &q);
    checks.extend(c.into_iter().map(|mut c| {
        c.name = format!("written_layout_{}", c.name);
        c
    }));
    let fl = crate::maps::harmonic::face_lengths(&sliced.mesh, &sl);
    let mu = face_mu(&sliced.triangles, &fl, &uv);
    let out_mesh = Mesh::new(pos, sliced.triangles.clone())?;
    Ok(MethodOut { mesh: out_mesh, uv: Some(uv), to_original: Some(sliced.to_original.iter().map(|v| v.0).collect()), mu, handle_faces: None })
}

fn slit_params(o: &FlattenOptions, policy: CheckPolicy) -> slit::SlitParams {
    let tolerances = crate::maps::periods::CheckTolerances { mu: o.max_abs_mu, ..Default::default() };
    slit::SlitParams { outer: o.outer, policy, tolerances, ..Default::default() }
}

fn face_mu(triangles: &[[u32; 3]], fl: &[[f64; 3]], uv: &[[f64; 2]]) -> Vec<f64> {
    verify::cauchy_riemann::beltrami_lengths(triangles, fl, uv)
        .faces
        .iter()
        .map(|b| b.map_or(1.0, |b| b.abs_mu.min(1.0)))
        .collect()
}

/// Flatten `mesh` as `conformal flatten --method M` does (strict validation, duplicate
/// positions allowed, optional default repairs, the Euclidean metric of the positions),
/// returning the written mesh, the map and the report before the verdict.
pub fn flatten(mesh: Mesh, o: &FlattenOptions) -> Result<Flattened, FlattenError> {
    check_options(o)?;
    let mut r = FlattenReport { method: o.method.clone(), ..Default::default() };
    let mesh = if o.repair {
        let (fixed, actions, _map) = repair(&mesh, &RepairOptions::default());
        r.repairs = Some(actions);
        fixed
    } else {
        mesh
    };
    let dups = validate(&mesh).iter().filter(|p| p.kind == ProblemKind::DuplicateVertex).count();
    let (mesh, he) = validated_allowing(mesh, &[ProblemKind::DuplicateVertex])?;
    if dups > 0 {
        r.notes.push(format!("{dups} vertices share their position with an earlier vertex (kept apart)"));
    }
    let lengths = EdgeLengths::from_positions(&he, mesh.positions())?;
    flatten_by_method(&mesh, &he, &lengths, o, r)
}

fn check_options(o: &FlattenOptions) -> Result<WeightKind, FlattenError> {
    let method = o.method.as_str();
    if !["disk", "rect", "annulus", "slit", "torus", "sphere"].contains(&method) {
        return Err(FlattenError::Input(format!("unknown method {method:?} (disk, rect, annulus, slit, torus, sphere)")));
    }
    let weights = WeightKind::parse(&o.weights)
        .ok_or_else(|| FlattenError::Input(format!("unknown weights {:?} (cotangent, tutte, mean-value, intrinsic-delaunay)", o.weights)))?;
    if !(o.max_abs_mu.is_finite() && o.max_abs_mu >= 0.0) {
        return Err(FlattenError::Input(format!("max_abs_mu must be a finite number >= 0, got {}", o.max_abs_mu)));
    }
    Ok(weights)
}

/// The method dispatch itself, on a validated mesh `mesh` (`he` its connectivity) with the
/// metric `lengths`; `r` carries what the caller already reported (repairs, notes) and gets
/// `vertices`, `faces`, `output_vertices`, `output_faces` and the method's fields. A surface
/// of genus > 0 with two boundary loops and `rect`/`annulus`/`slit` goes to
/// [`super::handle_layout::flatten_with_handles`] (module docs). A failed check is not an
/// error: the result is taken out of the failure and the report says which check failed.
pub fn flatten_by_method(mesh: &Mesh, he: &HalfEdgeMesh, lengths: &EdgeLengths, o: &FlattenOptions, mut r: FlattenReport) -> Result<Flattened, FlattenError> {
    let weights = check_options(o)?;
    r.method = o.method.clone();
    r.vertices = mesh.n_vertices();
    r.faces = mesh.n_faces();
    let with_handles = matches!(o.method.as_str(), "rect" | "annulus" | "slit")
        && he.boundary_loops().len() == 2
        && he.n_components() == 1
        && he.genus().is_some_and(|g| g > 0);
    let out = if with_handles { run_handles(o, mesh, he, lengths, &mut r)? } else { run_method(o, o.method.as_str(), weights, mesh, he, lengths, &mut r)? };
    r.output_vertices = out.mesh.n_vertices();
    r.output_faces = out.mesh.n_faces();
    Ok(Flattened { mesh: out.mesh, uv: out.uv, to_original: out.to_original, mu: out.mu, handle_faces: out.handle_faces, report: r })
}

struct MethodOut {
    mesh: Mesh,
    uv: Option<Vec<[f64; 2]>>,
    to_original: Option<Vec<u32>>,
    mu: Vec<f64>,
    handle_faces: Option<Vec<bool>>,
}

/// `rect`/`annulus`/`slit` on a surface of genus > 0 with two boundary loops: the layout
/// outside the handle regions; the quality numbers and `written_layout_*` checks are those of
/// the faces outside the regions.
fn run_handles(o: &FlattenOptions, mesh: &Mesh, he: &HalfEdgeMesh, lengths: &EdgeLengths, r: &mut FlattenReport) -> Result<MethodOut, FlattenError> {
    use super::flatten::{FlattenMethod, FlattenParams};
    use super::handle_layout::{complement_mesh, flatten_with_handles, HandleLayout};
    let policy = CheckPolicy::lenient_if(o.lenient);
    let method = match o.method.as_str() {
        "rect" => FlattenMethod::Rectangle,
        "annulus" => FlattenMethod::Annulus,
        _ => FlattenMethod::Slit,
    };
    let tolerances = crate::maps::periods::CheckTolerances { mu: o.max_abs_mu, ..Default::default() };
    let fp = FlattenParams { method, outer: o.outer, tolerances, policy };
    let hp = super::handles::HandleParams { policy, ..Default::default() };
    let (lay, rep): (HandleLayout, Report) = match flatten_with_handles(he, mesh.positions(), lengths, &fp, &hp) {
        Ok(x) => x,
        Err(e) => match e.check_failure().and_then(|f| f.result::<HandleLayout>().map(|t| (t.clone(), f.report.clone()))) {
            Some(x) => x,
            None => return Err(e.into()),
        },
    };
    let (sub, sl, suv, _faces) = complement_mesh(he, lengths, &lay)?;
    let (q, c) = planar_quality(&sub, &sl, &suv)?;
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
    let fl = crate::maps::harmonic::face_lengths(he, lengths);
    let mu = face_mu(&lay.triangles, &fl, &lay.uv);
    let pos: Vec<[f64; 3]> = lay.to_original.iter().map(|&v| mesh.positions()[v as usize]).collect();
    let out_mesh = Mesh::new(pos, lay.triangles.clone())?;
    let handle_faces = lay.region_of_face.iter().map(|x| x.is_some()).collect();
    Ok(MethodOut { mesh: out_mesh, uv: Some(lay.uv), to_original: Some(lay.to_original), mu, handle_faces: Some(handle_faces) })
}

fn run_method(
    o: &FlattenOptions,
    method: &str,
    weights: WeightKind,
    mesh: &Mesh,
    he: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    r: &mut FlattenReport,
) -> Result<MethodOut, FlattenError> {
    let policy = CheckPolicy::lenient_if(o.lenient);
    let no_fallback = o.allow_flips;
    let fl = crate::maps::harmonic::face_lengths(he, lengths);
    let planar = |uv: Vec<[f64; 2]>| {
        let mu = face_mu(he.triangles(), &fl, &uv);
        MethodOut { mesh: mesh.clone(), uv: Some(uv), to_original: None, mu, handle_faces: None }
    };
    let mut extra = Vec::new();
    Ok(match method {
        "disk" => {
            let mut opts = DiskMapOptions { weights, policy, ..Default::default() };
            if no_fallback {
                opts.fallback.clear();
            }
            let (d, rep) = take(disk_harmonic_map(he, lengths, &opts))?;
            fill_quality(r, &d.quality);
            r.weights = Some(d.weights);
            r.fell_back = d.fell_back;
            r.attempts = serde_json::to_value(&d.attempts).ok();
            merge_report(r, rep, vec![]);
            planar(d.uv)
        }
        "rect" if he.boundary_loops().len() == 1 => {
            let corners = match o.corners {
                Some(c) => {
                    if let Some(&v) = c.iter().find(|&&v| v as usize >= he.n_vertices()) {
                        return Err(FlattenError::Input(format!("corners: vertex {v} does not exist (the mesh has {} vertices)", he.n_vertices())));
                    }
                    c.map(VertexId)
                }
                None => quarter_corners(he, lengths)?,
            };
            let mut opts = QuadOptions { weights, policy, ..Default::default() };
            if no_fallback {
                opts.fallback.clear();
            }
            let (qm, rep) = take(quadrilateral_map(he, lengths, corners, &opts))?;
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
            planar(qm.uv)
        }
        "rect" => {
            let p = slit_params(o, policy);
            let (pm, rep) = take(slit::rectangle_map_with(he, lengths, &p))?;
            r.module = pm.module;
            r.outer = Some(pm.outer);
            let out = match &pm.sliced {
                Some(s) => sliced_output(mesh, lengths, s, pm.uv.clone(), r, &mut extra)?,
                None => return Err(FlattenError::Input("rectangle map returned no sliced surface".into())),
            };
            merge_report(r, rep, extra);
            out
        }
        "annulus" | "slit" => {
            let p = slit_params(o, policy);
            let (pm, rep) = take(if method == "annulus" { slit::annulus_map_with(he, lengths, &p) } else { slit::slit_map_with(he, lengths, &p) })?;
            r.module = pm.module;
            r.outer = Some(pm.outer);
            // the numbers only: the map's own report checks flips (slit tips apart) and |mu|
            let (q, _) = planar_quality(he, lengths, &pm.uv)?;
            fill_quality(r, &q);
            merge_report(r, rep, vec![]);
            planar(pm.uv)
        }
        "torus" => {
            let (tm, rep) = take(holomorphic::torus_map(he, lengths, &holomorphic::HolomorphicParams { policy, ..Default::default() }))?;
            r.tau = Some(tm.tau);
            r.tau_unreduced = Some(tm.tau_unreduced);
            let out = sliced_output(mesh, lengths, &tm.sliced, tm.uv.clone(), r, &mut extra)?;
            merge_report(r, rep, extra);
            out
        }
        _ => {
            let opts = SphereOptions { weights, fallback: !no_fallback, policy, ..Default::default() };
            let (sm, rep) = take(spherical_conformal_map(he, lengths, &opts))?;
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
            MethodOut { mesh: Mesh::new(sm.points.clone(), mesh.triangles().to_vec())?, uv: None, to_original: None, mu, handle_faces: None }
        }
    })
}
