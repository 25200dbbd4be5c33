//! `conformal.flatten`: the dispatch of `conformal flatten` (src/cli/flatten.rs) on an
//! in-memory mesh, without files or pictures. Same library calls with the same options as
//! the CLI, so the same input gives the same bits (tested from Python on `face.off`).
use serde::Serialize;

use conformal::maps::harmonic::{disk_harmonic_map, planar_quality, DiskMapOptions, PlanarQuality};
use conformal::maps::quadrilateral::{quadrilateral_map, quarter_corners, QuadOptions};
use conformal::maps::spherical::{spherical_conformal_map, SphereOptions};
use conformal::maps::weights::WeightKind;
use conformal::maps::MapError;
use conformal::maps::{holomorphic, slit};
use conformal::mesh::repair::{repair, RepairAction, RepairOptions};
use conformal::mesh::validate::{validate, validated_allowing, ProblemKind};
use conformal::mesh::Mesh;
use conformal::metric::EdgeLengths;
use conformal::report::{Check, CheckPolicy, Measurement, Report};
use conformal::{HalfEdgeMesh, VertexId};

/// Why a flattening could not be computed (a failed check is not one of these: it is in the
/// report).
#[derive(Debug)]
pub enum FlattenError {
    /// Bad arguments (method, weights, corners, ...): `conformal.InputError`.
    Input(String),
    /// A library error: its module's exception class.
    Lib(conformal::Error),
}

impl<E: Into<conformal::Error>> From<E> for FlattenError {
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
    sliced: &conformal::topology::cut::Sliced,
    uv: Vec<[f64; 2]>,
    r: &mut FlattenReport,
    checks: &mut Vec<Check>,
) -> Result<(Mesh, Vec<[f64; 2]>, Vec<u32>), FlattenError> {
    let pos: Vec<[f64; 3]> = sliced.to_original.iter().map(|v| mesh.positions()[v.idx()]).collect();
    let sl: Vec<f64> = sliced.edge_to_original.iter().map(|e| lengths.get(*e)).collect();
    let sl = EdgeLengths::new_unchecked(&sliced.mesh, sl)?;
    let (q, c) = planar_quality(&sliced.mesh, &sl, &uv)?;
    fill_quality(r, &q);
    checks.extend(c.into_iter().map(|mut c| {
        c.name = format!("written_layout_{}", c.name);
        c
    }));
    let out_mesh = Mesh::new(pos, sliced.triangles.clone())?;
    Ok((out_mesh, uv, sliced.to_original.iter().map(|v| v.0).collect()))
}

fn slit_params(o: &FlattenOptions, policy: CheckPolicy) -> slit::SlitParams {
    let tolerances = conformal::maps::periods::CheckTolerances { mu: o.max_abs_mu, ..Default::default() };
    slit::SlitParams { outer: o.outer, policy, tolerances, ..Default::default() }
}

/// Flatten `mesh` as `conformal flatten --method M` does (strict validation, duplicate
/// positions allowed, optional default repairs), returning the written mesh, the map and the
/// report before the verdict.
pub fn flatten(mesh: Mesh, o: &FlattenOptions) -> Result<Flattened, FlattenError> {
    let method = o.method.as_str();
    if !["disk", "rect", "annulus", "slit", "torus", "sphere"].contains(&method) {
        return Err(FlattenError::Input(format!("unknown method {method:?} (disk, rect, annulus, slit, torus, sphere)")));
    }
    let weights = WeightKind::parse(&o.weights)
        .ok_or_else(|| FlattenError::Input(format!("unknown weights {:?} (cotangent, tutte, mean-value, intrinsic-delaunay)", o.weights)))?;
    if !(o.max_abs_mu.is_finite() && o.max_abs_mu >= 0.0) {
        return Err(FlattenError::Input(format!("max_abs_mu must be a finite number >= 0, got {}", o.max_abs_mu)));
    }
    let mut r = FlattenReport { method: method.into(), ..Default::default() };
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
    r.vertices = mesh.n_vertices();
    r.faces = mesh.n_faces();
    let (out_mesh, uv, to_original) = run_method(o, method, weights, &mesh, &he, &lengths, &mut r)?;
    r.output_vertices = out_mesh.n_vertices();
    r.output_faces = out_mesh.n_faces();
    Ok(Flattened { mesh: out_mesh, uv, to_original, report: r })
}

type MethodOut = (Mesh, Option<Vec<[f64; 2]>>, Option<Vec<u32>>);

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
            (mesh.clone(), Some(d.uv), None)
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
            (mesh.clone(), Some(qm.uv), None)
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
            (out.0, Some(out.1), Some(out.2))
        }
        "annulus" | "slit" => {
            let p = slit_params(o, policy);
            let (pm, rep) = take(if method == "annulus" { slit::annulus_map_with(he, lengths, &p) } else { slit::slit_map_with(he, lengths, &p) })?;
            r.module = pm.module;
            r.outer = Some(pm.outer);
            let (q, _) = planar_quality(he, lengths, &pm.uv)?;
            fill_quality(r, &q);
            merge_report(r, rep, vec![]);
            (mesh.clone(), Some(pm.uv), None)
        }
        "torus" => {
            let (tm, rep) = take(holomorphic::torus_map(he, lengths, &holomorphic::HolomorphicParams { policy, ..Default::default() }))?;
            r.tau = Some(tm.tau);
            r.tau_unreduced = Some(tm.tau_unreduced);
            let out = sliced_output(mesh, lengths, &tm.sliced, tm.uv.clone(), r, &mut extra)?;
            merge_report(r, rep, extra);
            (out.0, Some(out.1), Some(out.2))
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
            (Mesh::new(sm.points.clone(), mesh.triangles().to_vec())?, None, None)
        }
    })
}
