//! `conformal.pants` (the library calls of `conformal pants`, src/cli/pants.rs) and
//! `conformal.register` (the dispatcher `conformal::registration::register`).
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde_json::{json, Value};

use conformal::registration::pants::{decompose, PantsDecomposition, PantsParams};
use conformal::registration::register::{register as lib_register, Method, RegisterError, RegisterParams, Registration};
use conformal::registration::PantsError;
use conformal::report::CheckPolicy;
use conformal::ricci::uniformize::{uniformize, UniformizeParams};
use conformal::topology::landmarks::{pair_landmarks, parse_landmarks, Landmark};
use conformal::HalfEdgeMesh;

use crate::convert::*;
use crate::{json_of, F64s, I64s, PyErrLater};

/// `pants(V, F, lenient=False) -> (result, report)`: the pants decomposition of a closed
/// surface of genus ≥ 2 along `3g − 3` simple closed geodesics of its hyperbolic metric, each
/// pants cut into two right-angled hexagons (§4.4, `conformal pants`). `result`: `V`, `F` (the
/// mesh refined along the geodesics, as `pants -o` writes it), `face_pants` (pants id per
/// refined face), `curves` (one `(p, 3)` polyline per cutting geodesic, on the surface).
/// The report: the CLI's (`pants`, `cutting_curves`, `hexagons`, `checks`, `measurements`,
/// `notes`, `uniformize`, `timings`).
#[pyfunction]
#[pyo3(signature = (v, f, lenient=false))]
pub fn pants<'py>(py: Python<'py>, v: F64s<'py>, f: I64s<'py>, lenient: bool) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let mesh = mesh_from_arrays(py, &v, &f)?;
    let out = py.detach(|| -> Result<_, PyErrLater> {
        let he = HalfEdgeMesh::new(&mesh).map_err(PyErrLater::lib)?;
        let lengths = conformal::metric::EdgeLengths::from_positions(&he, mesh.positions()).map_err(PyErrLater::lib)?;
        let t = std::time::Instant::now();
        let up = UniformizeParams { policy: CheckPolicy::Lenient, ..Default::default() };
        let uni = uniformize(&he, &lengths, &up).map_err(PyErrLater::lib)?;
        let t_uni = t.elapsed().as_secs_f64();
        let t = std::time::Instant::now();
        let pp = PantsParams { policy: CheckPolicy::Lenient, ..Default::default() };
        let d = match decompose(&uni, Some(mesh.positions()), &pp) {
            Ok(d) => d,
            Err(PantsError::CheckFailed(f)) => match f.into_result::<PantsDecomposition>() {
                Some(d) => d,
                None => return Err(PyErrLater::Input("pants: check failure without a result".into())),
            },
            Err(e) => return Err(PyErrLater::lib(e)),
        };
        let t_pants = t.elapsed().as_secs_f64();
        let curves: Vec<Vec<[f64; 3]>> = d.curves.iter().map(|c| c.geodesic.polyline_3d(&he, mesh.positions())).collect();
        let mut report = crate::cli::pants_report::report_json(std::path::Path::new("V"), &he, &d);
        report["uniformize"] = serde_json::to_value(&uni.report).map_err(|e| PyErrLater::Input(e.to_string()))?;
        report["timings"] = json!({"uniformize": t_uni, "pants": t_pants});
        Ok((d, curves, report))
    });
    let (d, curves, report) = out.map_err(|e| e.into_py(py))?;
    let res = PyDict::new(py);
    res.set_item("V", array_f64(py, &d.refined.positions))?;
    res.set_item("F", array_i64(py, &d.refined.triangles))?;
    res.set_item("face_pants", d.refined.face_pants.iter().map(|&p| p as i64).collect::<Vec<i64>>().into_pyarray(py))?;
    let cl = PyList::empty(py);
    for c in &curves {
        cl.append(array_f64(py, c))?;
    }
    res.set_item("curves", cl)?;
    finish(py, "pants", report, lenient, res.into_any())
}

/// Landmarks given as landmark-file text (`slit v0 v1 ...` / `loop v0 v1 ...`, optional
/// `name=...`) parsed onto `mesh` by the library's reader (errors name the line); a bad
/// landmark is a `RegisterError::Landmark`.
fn landmarks_of(text: &str, he: &HalfEdgeMesh) -> Result<Vec<Landmark>, RegisterError> {
    Ok(parse_landmarks(text, he)?)
}

fn topology_of(he: &HalfEdgeMesh) -> (i64, usize) {
    (he.n_vertices() as i64 - he.n_edges() as i64 + he.n_faces() as i64, he.boundary_loops().len())
}

/// `register(...)`: see `conformal.register` (python/conformal/__init__.py). The landmark
/// arguments arrive as landmark-file text.
#[pyfunction]
#[pyo3(signature = (v_src, f_src, v_tgt, f_tgt, landmarks_src, landmarks_tgt, loops_src, loops_tgt, method, tolerance, max_sweeps, lenient))]
#[allow(clippy::too_many_arguments)]
pub fn register<'py>(
    py: Python<'py>,
    v_src: F64s<'py>,
    f_src: I64s<'py>,
    v_tgt: F64s<'py>,
    f_tgt: I64s<'py>,
    landmarks_src: String,
    landmarks_tgt: String,
    loops_src: String,
    loops_tgt: String,
    method: String,
    tolerance: f64,
    max_sweeps: usize,
    lenient: bool,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let src = mesh_from_arrays(py, &v_src, &f_src)?;
    let tgt = mesh_from_arrays(py, &v_tgt, &f_tgt)?;
    let method = match method.as_str() {
        "hyperbolic" => Method::Hyperbolic,
        "euclidean" => Method::Euclidean,
        m => return Err(input_error(py, format!("unknown method {m:?} (hyperbolic, euclidean)"))),
    };
    if !(tolerance.is_finite() && tolerance > 0.0) {
        return Err(input_error(py, format!("tolerance {tolerance}: must be finite and > 0")));
    }
    let out = py.detach(|| -> Result<Registration, PyErrLater> {
        let lib = |e: RegisterError| PyErrLater::lib(e);
        let he_s = HalfEdgeMesh::new(&src).map_err(|e| lib(RegisterError::stage("source mesh", e)))?;
        let he_t = HalfEdgeMesh::new(&tgt).map_err(|e| lib(RegisterError::stage("target mesh", e)))?;
        let (ts, tt) = (topology_of(&he_s), topology_of(&he_t));
        if ts != tt {
            return Err(lib(RegisterError::TopologyMismatch(format!(
                "source: Euler characteristic {}, {} boundary loops; target: Euler characteristic {}, {} boundary loops",
                ts.0, ts.1, tt.0, tt.1
            ))));
        }
        let params = RegisterParams {
            method,
            landmarks_src: landmarks_of(&landmarks_src, &he_s).map_err(lib)?,
            landmarks_tgt: landmarks_of(&landmarks_tgt, &he_t).map_err(lib)?,
            loops_src: landmarks_of(&loops_src, &he_s).map_err(lib)?,
            loops_tgt: landmarks_of(&loops_tgt, &he_t).map_err(lib)?,
            tolerance,
            max_sweeps,
            policy: CheckPolicy::Lenient,
            initial: Default::default(),
            landmark_mode: Default::default(),
        };
        pair_landmarks(&params.landmarks_src, &params.landmarks_tgt).map_err(|e| lib(e.into()))?;
        pair_landmarks(&params.loops_src, &params.loops_tgt).map_err(|e| lib(e.into()))?;
        lib_register(&src, &tgt, &params).map_err(lib)
    });
    let reg = out.map_err(|e| e.into_py(py))?;
    let mut report = json_of(py, &reg.report)?;
    if let Value::Object(m) = &mut report {
        m.insert("method".into(), json!(reg.method.name()));
        m.insert("energy".into(), json!(reg.energy));
        m.insert("sweeps".into(), json!(reg.sweeps));
        m.insert("flipped_faces".into(), json!(reg.flipped_faces));
        m.insert("flipped_area_ratio".into(), json!(reg.flipped_area_ratio));
        m.insert("landmark_mismatch".into(), json!(reg.landmark_mismatch));
        m.insert("bijective".into(), json!(reg.bijective));
    }
    let res = PyDict::new(py);
    res.set_item("target_face", reg.map.target_face.iter().map(|&x| x as i64).collect::<Vec<i64>>().into_pyarray(py))?;
    res.set_item("barycentric", array_f64(py, &reg.map.barycentric))?;
    if let Some(cr) = &reg.map.cross_ratio {
        let rows: Vec<[f64; 2]> = cr.iter().map(|z| [z.re, z.im]).collect();
        res.set_item("cross_ratio", array_f64(py, &rows))?;
    }
    finish(py, "register", report, lenient, res.into_any())
}
