//! `conformal._native`: the PyO3 extension behind the `conformal` Python package.
//!
//! Every function takes NumPy arrays (`V (n, 3) float64`, `F (m, 3) int64`; the Python
//! wrappers in `conformal/__init__.py` convert other dtypes and layouts first), releases the
//! GIL while the library computes (`Python::detach`), and returns NumPy arrays plus the report
//! as a dict. The verdict is the CLI's ([`cli::verdict`]): `report["all_checks_passed"]`; a
//! failed check raises `conformal.CheckFailed` (with `.report` and `.result`) unless
//! `lenient=True`. Library errors raise the `conformal.Error` subclass of their module.
use std::collections::BTreeMap;

use numpy::PyReadonlyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde::Serialize;
use serde_json::{json, Value};

use conformal::hyperbolic::cosine_law::Geometry;
use conformal::mesh::repair::{repair as lib_repair, RepairOptions};
use conformal::mesh::validate::inspect;
use conformal::mesh::io;
use conformal::metric::EdgeLengths;
use conformal::report::CheckPolicy;
use conformal::ricci::circle_packing::PackingScheme;
use conformal::ricci::uniformize::{uniformize as lib_uniformize, UniformizeParams};
use conformal::HalfEdgeMesh;

mod cli;
mod convert;
mod diffusion;
mod flat;
mod pants;

use convert::*;

type F64s<'py> = PyReadonlyArray2<'py, f64>;
type I64s<'py> = PyReadonlyArray2<'py, i64>;

/// `read(path) -> (V, F)`: a mesh file (.obj, .off, .ply) as `V (n, 3) float64`,
/// `F (m, 3) int64` (polygons fan-triangulated as the library reads them).
#[pyfunction]
fn read<'py>(py: Python<'py>, path: std::path::PathBuf) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let mesh = py.detach(|| io::read(&path)).map_err(|e| lib_error(py, e))?;
    Ok((array_f64(py, mesh.positions()), array_i64(py, mesh.triangles())))
}

/// `write(path, V, F, uv=None)`: write a mesh (OBJ with `vt` when `uv` is given).
#[pyfunction]
#[pyo3(signature = (path, v, f, uv=None))]
fn write(py: Python<'_>, path: std::path::PathBuf, v: F64s<'_>, f: I64s<'_>, uv: Option<F64s<'_>>) -> PyResult<()> {
    let mesh = mesh_from_arrays(py, &v, &f)?;
    let uv = match uv {
        Some(a) => Some(points2(py, &a, "uv")?),
        None => None,
    };
    py.detach(|| io::write(&path, &mesh, uv.as_deref())).map_err(|e| lib_error(py, e))
}

fn json_of<T: Serialize>(py: Python<'_>, x: &T) -> PyResult<Value> {
    serde_json::to_value(x).map_err(|e| py_error(py, "Error", format!("cannot encode the report: {e}"), None, None))
}

/// `info(V, F) -> dict`: counts, topology and problems, the fields of `conformal info --json`
/// (less `file` and `format`): `vertices`, `faces`, `edges`, `components`, `boundary_loops`,
/// `euler_characteristic`, `genus` (None unless a connected orientable manifold), `valid`,
/// `problem_counts`, `problems`, ...
#[pyfunction]
fn info<'py>(py: Python<'py>, v: F64s<'py>, f: I64s<'py>) -> PyResult<Bound<'py, PyAny>> {
    let mesh = mesh_from_arrays(py, &v, &f)?;
    let r = py.detach(|| {
        let (a, problems) = inspect(&mesh);
        cli::info::MeshReport::new(a.topology, problems)
    });
    to_py(py, &json_of(py, &r)?)
}

/// `validate(V, F) -> list[dict]`: every problem (`kind`, `element`, `detail`); empty = valid.
#[pyfunction]
fn validate<'py>(py: Python<'py>, v: F64s<'py>, f: I64s<'py>) -> PyResult<Bound<'py, PyAny>> {
    let mesh = mesh_from_arrays(py, &v, &f)?;
    let problems = py.detach(|| conformal::mesh::validate::validate(&mesh));
    to_py(py, &json_of(py, &problems)?)
}

/// `repair(V, F, weld=False, split_pinches=False, keep_largest=False) -> (V2, F2, report)`:
/// the explicit default repairs of `conformal info --repair` (split zero-area slivers, drop
/// degenerate and duplicate faces, orient, drop unreferenced vertices) plus the optional ones.
/// `report`: `repairs` (`[{name, count, detail}]`), `original_vertex` (for each new vertex
/// its input vertex), `repaired` (the `info` fields of the result).
#[pyfunction]
#[pyo3(signature = (v, f, weld=false, split_pinches=false, keep_largest=false))]
fn repair<'py>(py: Python<'py>, v: F64s<'py>, f: I64s<'py>, weld: bool, split_pinches: bool, keep_largest: bool) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let mesh = mesh_from_arrays(py, &v, &f)?;
    let opts = RepairOptions { merge_duplicate_vertices: weld, split_pinch_vertices: split_pinches, keep_largest_component: keep_largest, ..RepairOptions::default() };
    let (fixed, actions, map, rep) = py.detach(|| {
        let (fixed, actions, map) = lib_repair(&mesh, &opts);
        let (a, problems) = inspect(&fixed);
        let rep = cli::info::MeshReport::new(a.topology, problems);
        (fixed, actions, map, rep)
    });
    let report = json!({ "repairs": json_of(py, &actions)?, "original_vertex": map.original, "repaired": json_of(py, &rep)? });
    Ok((array_f64(py, fixed.positions()), array_i64(py, fixed.triangles()), to_py(py, &report)?))
}

fn flatten_error(py: Python<'_>, e: flat::FlattenError) -> PyErr {
    match e {
        flat::FlattenError::Input(m) => input_error(py, m),
        flat::FlattenError::Lib(e) => lib_error(py, e),
    }
}

#[allow(clippy::too_many_arguments)]
fn flatten_options(method: String, weights: String, allow_flips: bool, max_abs_mu: f64, corners: Option<[u32; 4]>, outer: Option<usize>, repair: bool, lenient: bool) -> flat::FlattenOptions {
    flat::FlattenOptions { method, weights, allow_flips, max_abs_mu, lenient, corners, outer, repair }
}

/// `flatten(V, F, method="disk", weights="cotangent", allow_flips=False, max_abs_mu=0.9,
/// corners=None, outer=None, repair=False, lenient=False) -> (uv, report)`: the map of
/// `conformal flatten --method M` (disk: harmonic map onto the unit disk, Eq. 4.8; rect;
/// annulus; slit; torus; sphere, §3.3). `uv`: `(n, 2)` for planar methods, `(n, 3)` points on
/// the unit sphere for `sphere`. For the sliced layouts (torus, rect on a cylinder) `uv` is
/// per vertex of the sliced surface, given in `report["sliced"]` (`V`, `F`, `to_original`).
/// The report has the fields of `conformal flatten --report`, `all_checks_passed` and
/// `lenient`; a failed check raises `CheckFailed` (`.result` = `(uv, report)`).
#[pyfunction(name = "flatten")]
#[pyo3(signature = (v, f, method="disk".to_string(), weights="cotangent".to_string(), allow_flips=false, max_abs_mu=0.9, corners=None, outer=None, repair=false, lenient=false))]
#[allow(clippy::too_many_arguments)]
fn py_flatten<'py>(
    py: Python<'py>,
    v: F64s<'py>,
    f: I64s<'py>,
    method: String,
    weights: String,
    allow_flips: bool,
    max_abs_mu: f64,
    corners: Option<[u32; 4]>,
    outer: Option<usize>,
    repair: bool,
    lenient: bool,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let o = flatten_options(method, weights, allow_flips, max_abs_mu, corners, outer, repair, lenient);
    flatten_impl(py, &v, &f, &o, &mut |_, _| {})
}

/// The body of `flatten`, calling `lap(phase, seconds)` after each phase (for
/// `_flatten_phases`; a no-op closure otherwise).
fn flatten_impl<'py>(py: Python<'py>, v: &F64s<'py>, f: &I64s<'py>, o: &flat::FlattenOptions, lap: &mut dyn FnMut(&'static str, f64)) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let mut t = std::time::Instant::now();
    let mut tick = |name: &'static str, lap: &mut dyn FnMut(&'static str, f64)| {
        lap(name, t.elapsed().as_secs_f64());
        t = std::time::Instant::now();
    };
    let mesh = mesh_from_arrays(py, v, f)?;
    tick("convert_inputs", lap);
    let lenient = o.lenient;
    let mut out = py.detach(|| flat::flatten(mesh, o)).map_err(|e| flatten_error(py, e))?;
    tick("compute", lap);
    let mut report = json_of(py, &out.report)?;
    let failed = verdict(&mut report, lenient);
    let dict = to_py(py, &report)?;
    tick("report_dict", lap);
    let result = match out.uv.take() {
        Some(uv) => array_f64_owned(py, uv),
        None => array_f64(py, out.mesh.positions()),
    };
    if let Some(t) = out.to_original.take() {
        let d = PyDict::new(py);
        d.set_item("V", array_f64(py, out.mesh.positions()))?;
        d.set_item("F", array_i64(py, out.mesh.triangles()))?;
        d.set_item("to_original", t)?;
        dict.set_item("sliced", d)?;
    }
    tick("result_arrays", lap);
    drop(out);
    drop(report);
    tick("free", lap);
    if !failed.is_empty() && !o.lenient {
        let msg = format!("flatten --method {}: {} check(s) failed: {}", o.method, failed.len(), failed.join("; "));
        let res = (result, dict.clone()).into_pyobject(py)?.into_any();
        return Err(py_error(py, "CheckFailed", msg, Some(dict), Some(res)));
    }
    Ok((result, dict))
}

/// `_flatten_phases(V, F, method="disk") -> ((uv, report), {phase: seconds})`: `flatten`'s
/// binding path timed phase by phase in Rust (`convert_inputs`: the NumPy arrays checked and
/// copied into a mesh; `compute`: the library call, GIL released; `report_dict`: the report
/// as JSON, its verdict and the Python dict; `result_arrays`: the NumPy result; `free`: the
/// library's result dropped). For the overhead breakdown of `python/bench/bench.py`.
#[pyfunction]
#[pyo3(signature = (v, f, method="disk".to_string()))]
fn _flatten_phases<'py>(py: Python<'py>, v: F64s<'py>, f: I64s<'py>, method: String) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let o = flat::FlattenOptions { method, ..Default::default() };
    let mut laps: Vec<(&'static str, f64)> = Vec::new();
    let r = flatten_impl(py, &v, &f, &o, &mut |n, s| laps.push((n, s)))?;
    let d = PyDict::new(py);
    for (n, s) in laps {
        d.set_item(n, s)?;
    }
    Ok((r.into_pyobject(py)?.into_any(), d.into_any()))
}

/// CPU seconds of the calling thread (the library computes on it; `RAYON_NUM_THREADS=1`).
fn thread_cpu_seconds() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes into the timespec we own; it has no other effect.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc == 0 {
        ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
    } else {
        f64::NAN
    }
}

/// `_flatten_rust_seconds(V, F, method="disk", repeats=1) -> list[(wall, cpu)]`: the Rust side
/// of `flatten` alone (validation, metric, map, report; no NumPy conversion, no dict), timed in
/// Rust once per repeat: wall seconds and CPU seconds of the thread. For the Python-overhead
/// measurement of `python/bench/bench.py`.
#[pyfunction]
#[pyo3(signature = (v, f, method="disk".to_string(), repeats=1))]
fn _flatten_rust_seconds(py: Python<'_>, v: F64s<'_>, f: I64s<'_>, method: String, repeats: usize) -> PyResult<Vec<(f64, f64)>> {
    let mesh = mesh_from_arrays(py, &v, &f)?;
    let o = flat::FlattenOptions { method, ..Default::default() };
    py.detach(|| {
        let mut out = Vec::with_capacity(repeats);
        for _ in 0..repeats {
            let m = mesh.clone();
            let (t, c) = (std::time::Instant::now(), thread_cpu_seconds());
            let r = flat::flatten(m, &o).map(|x| serde_json::to_value(&x.report).map(|_| x));
            out.push((t.elapsed().as_secs_f64(), thread_cpu_seconds() - c));
            let _ = r?;
        }
        Ok(out)
    })
    .map_err(|e| flatten_error(py, e))
}

fn geometry_name(g: Geometry) -> &'static str {
    match g {
        Geometry::Euclidean => "euclidean",
        Geometry::Hyperbolic => "hyperbolic",
        Geometry::Spherical => "spherical",
    }
}

/// `uniformize(V, F, model="inversive", tolerance=1e-11, lenient=False) -> (result, report)`:
/// the discrete Ricci flow of `conformal uniformize` (§3.5, Alg. 2): genus 0 → unit sphere,
/// genus 1 → flat, genus ≥ 2 → hyperbolic (curvature −1), with the layout and deck group.
/// `result`: `u` (conformal factor per vertex), `lengths` (final metric per edge, library
/// edge order), and either `sphere` `(n, 3)` + `plane` `(n, 2)` (genus 0) or the fundamental
/// domain `V`, `F`, `uv` (its isometric layout, E² or Poincaré disk) and `to_original`.
/// `report`: the run's report (stages flow, layout, deck_group), `genus`, `geometry`,
/// `tau` / `generators` where they apply, `all_checks_passed`, `lenient`.
#[pyfunction]
#[pyo3(signature = (v, f, model="inversive".to_string(), tolerance=1e-11, lenient=false))]
fn uniformize<'py>(py: Python<'py>, v: F64s<'py>, f: I64s<'py>, model: String, tolerance: f64, lenient: bool) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let mesh = mesh_from_arrays(py, &v, &f)?;
    let scheme = match model.as_str() {
        "tangential" => PackingScheme::Tangential,
        "thurston" => PackingScheme::Thurston,
        "inversive" => PackingScheme::InversiveDistance,
        m => return Err(input_error(py, format!("unknown model {m:?} (tangential, thurston, inversive)"))),
    };
    if !(tolerance.is_finite() && tolerance > 0.0) {
        return Err(input_error(py, format!("tolerance {tolerance}: must be finite and > 0")));
    }
    // lenient inside, as the CLI: the verdict below covers every check of the report
    let params = UniformizeParams { model: scheme, tol: tolerance, policy: CheckPolicy::Lenient, ..Default::default() };
    let run = py.detach(|| -> Result<_, conformal::Error> {
        let he = HalfEdgeMesh::new(&mesh)?;
        let lengths = EdgeLengths::from_positions(&he, mesh.positions())?;
        let uni = lib_uniformize(&he, &lengths, &params)?;
        let domain = match &uni.layout {
            Some(lay) => Some(lay.sliced.to_mesh(mesh.positions())?),
            None => None,
        };
        Ok((he, uni, domain))
    });
    let (he, uni, domain) = run.map_err(|e| lib_error(py, e))?;
    let mut report = json_of(py, &uni.report)?;
    if let Value::Object(m) = &mut report {
        m.insert("vertices".into(), json!(he.n_vertices()));
        m.insert("faces".into(), json!(he.n_faces()));
        m.insert("genus".into(), json!(uni.genus));
        m.insert("boundary_loops".into(), json!(uni.boundary_loops));
        m.insert("geometry".into(), json!(geometry_name(uni.geometry)));
        m.insert("model".into(), json!(model));
        m.insert("total_area".into(), json!(uni.ricci.total_area));
        if let Some(g) = &uni.group {
            m.insert("layout_consistency".into(), json!(g.layout_consistency));
            if let Some(t) = g.tau {
                m.insert("tau".into(), json!(t));
            }
            if !g.generators.is_empty() {
                let gens: Vec<Value> = g.generators.iter().map(|x| json!({"loop": x.loop_index, "trace": x.trace, "translation_length": x.translation_length})).collect();
                m.insert("generators".into(), json!(gens));
                m.insert("relation_residual".into(), json!(g.relation_residual));
            }
        }
    }
    let res = PyDict::new(py);
    res.set_item("u", uni.ricci.u.clone())?;
    res.set_item("lengths", vec_f64(py, uni.ricci.lengths.as_slice().to_vec()))?;
    if let Some(s) = &uni.sphere {
        res.set_item("sphere", array_f64(py, &s.positions))?;
        res.set_item("plane", array_f64(py, &s.plane))?;
    }
    if let (Some(lay), Some(d)) = (&uni.layout, &domain) {
        res.set_item("V", array_f64(py, d.positions()))?;
        res.set_item("F", array_i64(py, d.triangles()))?;
        res.set_item("uv", array_f64(py, &lay.coords))?;
        res.set_item("to_original", lay.sliced.to_original.iter().map(|v| v.0).collect::<Vec<u32>>())?;
    }
    finish(py, "uniformize", report, lenient, res.into_any())
}

/// `verify(V, F, uv, lenient=False) -> report`: the independent checks of `conformal verify
/// MESH MAP` (the CLI's own code, src/cli/verify.rs, `run_checks_in_memory`) on any program's
/// map, without files: `uv (n, 2)` a planar map (as an OBJ with per-vertex `vt`), `(n, 3)` a
/// map to the unit sphere or planar with z = 0 (as `--positions`). A failed check raises
/// `CheckFailed` unless lenient.
#[pyfunction(name = "verify")]
#[pyo3(signature = (v, f, uv, lenient=false))]
fn py_verify<'py>(py: Python<'py>, v: F64s<'py>, f: I64s<'py>, uv: F64s<'py>, lenient: bool) -> PyResult<Bound<'py, PyAny>> {
    use cli::verify_cmd::{run_checks_in_memory, InMemoryMap};
    let mesh = mesh_from_arrays(py, &v, &f)?;
    let n = mesh.n_vertices();
    let ua = uv.as_array();
    if ua.nrows() != n || !(ua.ncols() == 2 || ua.ncols() == 3) {
        return Err(input_error(py, format!("uv must have shape ({n}, 2) or ({n}, 3) (one point per vertex of V), got {:?}", ua.shape())));
    }
    let map = if ua.ncols() == 2 {
        InMemoryMap::Uv(points2(py, &uv, "uv")?)
    } else {
        InMemoryMap::Positions(mesh_from_arrays(py, &uv, &f)?.positions().to_vec())
    };
    let report = py.detach(|| run_checks_in_memory(&mesh, map, "V", "uv")).map_err(|e| py_error(py, "VerifyError", one_line(e.to_string()), None, None))?;
    let (_, dict) = finish(py, "verify", report, lenient, py.None().into_bound(py))?;
    Ok(dict)
}

/// `locate(V, F, hits, method="mle", sources=1, weights="uniform", lenient=False)
/// -> (sources, report)`: the source(s) of random-walk messages from their first boundary hits
/// (§5.4, `conformal locate`). `hits`: `{vertex: count}` over boundary vertices. `sources`:
/// `(k, 3)`. `report`: `method`, `weights`, `n_messages`, `log_likelihood`, `crb_rms`,
/// `report` (the harmonic-measure checks), `all_checks_passed`, `lenient`.
#[pyfunction]
#[pyo3(signature = (v, f, hits, method="mle".to_string(), sources=1, weights="uniform".to_string(), lenient=false))]
#[allow(clippy::too_many_arguments)]
fn locate<'py>(py: Python<'py>, v: F64s<'py>, f: I64s<'py>, hits: BTreeMap<u64, u64>, method: String, sources: usize, weights: String, lenient: bool) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    use cli::locate::{locate_report, LocateError, Method};
    use conformal::walks::WeightKind;
    let mesh = mesh_from_arrays(py, &v, &f)?;
    let kind = match weights.as_str() {
        "uniform" => WeightKind::Uniform,
        "cotangent" => WeightKind::Cotangent,
        w => return Err(input_error(py, format!("unknown weights {w:?} (uniform, cotangent)"))),
    };
    let m = match method.as_str() {
        "mle" => Method::Mle,
        "integrate" => Method::Integrate,
        _ => return Err(input_error(py, format!("unknown method {method:?} (mle, integrate)"))),
    };
    if sources == 0 {
        return Err(input_error(py, "sources must be at least 1"));
    }
    if m == Method::Integrate && sources != 1 {
        return Err(input_error(py, "method='integrate' locates one source; use method='mle' for sources > 1"));
    }
    // the hits in the CLI's text format, through the CLI's own computation (same bits, same
    // errors): src/cli/locate.rs, locate_report
    let text: String = hits.iter().map(|(v, c)| format!("{v}\t{c}\n")).collect();
    let out = py.detach(|| {
        locate_report(&mesh, &text, m, sources, kind, lenient).map_err(|e| match e {
            LocateError::Input(s) => PyErrLater::Input(s),
            LocateError::Lib(e) => PyErrLater::Lib(e),
        })
    });
    let report = out.map_err(|e| e.into_py(py))?;
    let srcs: Vec<[f64; 3]> = serde_json::from_value(report["sources"].clone()).unwrap_or_default();
    finish(py, "locate", report, lenient, array_f64(py, &srcs))
}

/// `harmonic_measure(V, F, vertex, weights="uniform", lenient=False) -> (omega, report)`: the
/// exit distribution on the boundary of a walk started at `vertex` (Def. 5.6–5.7), one value
/// per boundary vertex in `report["boundary"]` order; checked to be a probability vector.
#[pyfunction]
#[pyo3(signature = (v, f, vertex, weights="uniform".to_string(), lenient=false))]
fn harmonic_measure<'py>(py: Python<'py>, v: F64s<'py>, f: I64s<'py>, vertex: usize, weights: String, lenient: bool) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    use conformal::walks::harmonic_measure::HarmonicMeasureParams;
    use conformal::walks::{HarmonicMeasure, Network, WeightKind};
    let mesh = mesh_from_arrays(py, &v, &f)?;
    let kind = match weights.as_str() {
        "uniform" => WeightKind::Uniform,
        "cotangent" => WeightKind::Cotangent,
        w => return Err(input_error(py, format!("unknown weights {w:?} (uniform, cotangent)"))),
    };
    if vertex >= mesh.n_vertices() {
        return Err(input_error(py, format!("vertex {vertex} does not exist (V has {} vertices)", mesh.n_vertices())));
    }
    let out = py.detach(|| -> Result<_, PyErrLater> {
        let net = Network::from_mesh(&mesh, kind).map_err(PyErrLater::lib)?;
        if net.is_boundary[vertex] {
            return Err(PyErrLater::Input(format!("vertex {vertex} is a boundary vertex (the walk must start inside)")));
        }
        let hm = HarmonicMeasure::new(&net).map_err(PyErrLater::lib)?;
        let params = HarmonicMeasureParams { policy: CheckPolicy::Lenient, ..Default::default() };
        let (omega, r) = hm.source(vertex, &params).map_err(PyErrLater::lib)?;
        Ok((omega, r, net.boundary.clone()))
    });
    let (omega, r, boundary) = out.map_err(|e| e.into_py(py))?;
    let mut report = json_of(py, &r)?;
    report["boundary"] = json!(boundary);
    finish(py, "harmonic_measure", report, lenient, vec_f64(py, omega))
}

/// `render(path, F, uv, values=None, size=800, edges=None)`: a PNG of a planar layout with the
/// library's renderer (what `conformal flatten --png` draws): faces coloured by `values` (one
/// per face, e.g. `report`-style distortion) through the library's colour map, or a uniform
/// colour; edges drawn for meshes up to 5000 faces unless `edges` says otherwise.
#[pyfunction]
#[pyo3(signature = (path, f, uv, values=None, size=800, edges=None))]
fn render(py: Python<'_>, path: std::path::PathBuf, f: I64s<'_>, uv: F64s<'_>, values: Option<Vec<f64>>, size: usize, edges: Option<bool>) -> PyResult<()> {
    let pts = points2(py, &uv, "uv")?;
    let n = pts.len();
    let fa = f.as_array();
    if fa.ncols() != 3 {
        return Err(input_error(py, format!("F must have shape (m, 3), got {:?}", fa.shape())));
    }
    let mut tris = Vec::with_capacity(fa.nrows());
    for (j, r) in fa.outer_iter().enumerate() {
        if r.iter().any(|&x| x < 0 || x as u64 >= n as u64) {
            return Err(input_error(py, format!("F[{j}] = [{}, {}, {}]: face {j} refers to a vertex outside uv ({n} points)", r[0], r[1], r[2])));
        }
        tris.push([r[0] as u32, r[1] as u32, r[2] as u32]);
    }
    let colors = match values {
        Some(v) if v.len() == tris.len() => conformal::render::face_colors(&v, None),
        Some(v) => return Err(input_error(py, format!("values has {} entries, F has {} faces", v.len(), tris.len()))),
        None => vec![[200, 215, 235]; tris.len()],
    };
    let edge = if edges.unwrap_or(tris.len() <= 5000) { Some([40, 40, 40]) } else { None };
    let size = size.clamp(16, 8192);
    py.detach(|| conformal::render::png::draw_layout(&tris, &pts, &colors, edge, size).0.write_png(&path))
        .map_err(|e| py_error(py, "IoError", format!("{}: {e}", path.display()), None, None))
}

/// An error made without the GIL, raised once it is held again.
enum PyErrLater {
    Input(String),
    /// Boxed: `conformal::Error` is large and this travels in every `Result`.
    Lib(Box<conformal::Error>),
}

impl PyErrLater {
    fn lib(e: impl Into<conformal::Error>) -> Self {
        PyErrLater::Lib(Box::new(e.into()))
    }
    fn into_py(self, py: Python<'_>) -> PyErr {
        match self {
            PyErrLater::Input(m) => input_error(py, m),
            PyErrLater::Lib(e) => lib_error(py, *e),
        }
    }
}

/// Capabilities not in the library yet: each gets a function here when it lands; until then
/// `conformal.<name>` raises `NotImplementedError` from the Python side (see
/// `conformal/__init__.py`). Empty: every capability of the library has its binding.
const PENDING: &[&str] = &[];

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(read, m)?)?;
    m.add_function(wrap_pyfunction!(write, m)?)?;
    m.add_function(wrap_pyfunction!(info, m)?)?;
    m.add_function(wrap_pyfunction!(validate, m)?)?;
    m.add_function(wrap_pyfunction!(repair, m)?)?;
    m.add_function(wrap_pyfunction!(py_flatten, m)?)?;
    m.add_function(wrap_pyfunction!(_flatten_rust_seconds, m)?)?;
    m.add_function(wrap_pyfunction!(_flatten_phases, m)?)?;
    m.add_function(wrap_pyfunction!(uniformize, m)?)?;
    m.add_function(wrap_pyfunction!(py_verify, m)?)?;
    m.add_function(wrap_pyfunction!(locate, m)?)?;
    m.add_function(wrap_pyfunction!(harmonic_measure, m)?)?;
    m.add_function(wrap_pyfunction!(render, m)?)?;
    m.add_function(wrap_pyfunction!(diffusion::spectrum, m)?)?;
    m.add_function(wrap_pyfunction!(diffusion::hdd, m)?)?;
    m.add_function(wrap_pyfunction!(diffusion::handles, m)?)?;
    m.add_function(wrap_pyfunction!(diffusion::colon, m)?)?;
    m.add_function(wrap_pyfunction!(pants::pants, m)?)?;
    m.add_function(wrap_pyfunction!(pants::register, m)?)?;
    m.add("PENDING", PENDING.to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
