//! NumPy ⇄ library conversions, the error classes raised in Python, and serde_json → Python.
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use pyo3::IntoPyObjectExt;
use serde_json::Value;

use conformal::Mesh;

/// Build the Python exception `conformal._errors.<class>(msg)`, with `.report` (a dict) and
/// `.result` attached when given. Falls back to a `RuntimeError` naming the class if the
/// Python side is missing (the native module imported on its own).
pub fn py_error(py: Python<'_>, class: &str, msg: String, report: Option<Bound<'_, PyAny>>, result: Option<Bound<'_, PyAny>>) -> PyErr {
    let made = (|| -> PyResult<PyErr> {
        let m = py.import("conformal._errors")?;
        let cls = m.getattr(class)?;
        let exc = cls.call1((msg.clone(),))?;
        if let Some(r) = report {
            exc.setattr("report", r)?;
        }
        if let Some(r) = result {
            exc.setattr("result", r)?;
        }
        Ok(PyErr::from_value(exc))
    })();
    made.unwrap_or_else(|_| pyo3::exceptions::PyRuntimeError::new_err(format!("{class}: {msg}")))
}

/// Bad input arrays or arguments (`conformal.InputError`, a `ValueError`).
pub fn input_error(py: Python<'_>, msg: impl Into<String>) -> PyErr {
    py_error(py, "InputError", msg.into(), None, None)
}

/// The Python exception class of a library error (`conformal.Error` subclasses, one per
/// module error of [`conformal::Error`]).
pub fn class_of(e: &conformal::Error) -> &'static str {
    use conformal::Error as E;
    match e {
        E::Io(_) => "IoError",
        E::Mesh(_) | E::Generate(_) => "MeshError",
        E::Linalg(_) => "LinalgError",
        E::Topology(_) => "TopologyError",
        E::Metric(_) | E::Dec(_) | E::CosineLaw(_) | E::CirclePacking(_) => "MetricError",
        E::Map(_) => "MapError",
        E::Ricci(_) => "RicciError",
        E::Uniformize(_) | E::Layout(_) | E::Fuchsian(_) | E::GeodesicLoop(_) => "UniformizeError",
        E::Mobius(_) | E::Poincare(_) | E::CrossRatio(_) | E::MassCenter(_) => "HyperbolicError",
        E::Walks(_) => "WalksError",
        E::Landmark(_) | E::LandmarkCut(_) => "TopologyError",
        E::Pants(_) => "RegistrationError",
        E::Register(_) => "RegistrationError",
        E::Spectrum(_) | E::Hdd(_) => "DiffusionError",
    }
}

/// A library error as its Python exception (never a failed check: those are handled by the
/// callers, which build the report first).
pub fn lib_error(py: Python<'_>, e: impl Into<conformal::Error>) -> PyErr {
    let e: conformal::Error = e.into();
    py_error(py, class_of(&e), one_line(e.to_string()), None, None)
}

pub fn one_line(s: String) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Read `V (n, 3) float64` and `F (m, 3) int64` (any strides) into a [`Mesh`]. Refuses, naming
/// the element: a wrong shape, a non-finite coordinate, a negative or out-of-range index.
pub fn mesh_from_arrays(py: Python<'_>, v: &PyReadonlyArray2<'_, f64>, f: &PyReadonlyArray2<'_, i64>) -> PyResult<Mesh> {
    let va = v.as_array();
    let fa = f.as_array();
    if va.ncols() != 3 {
        return Err(input_error(py, format!("V must have shape (n, 3), got {:?}", va.shape())));
    }
    if fa.ncols() != 3 {
        return Err(input_error(py, format!("F must have shape (m, 3) (triangles), got {:?}", fa.shape())));
    }
    let n = va.nrows();
    if n >= u32::MAX as usize {
        return Err(input_error(py, format!("V has {n} vertices, more than a u32 id addresses")));
    }
    // C-contiguous arrays (what the Python wrappers pass): one pass over each buffer, no
    // per-row views; any other layout row by row.
    let pos: Vec<[f64; 3]> = match va.as_slice() {
        Some(s) => {
            if let Some(k) = s.iter().position(|x| !x.is_finite()) {
                let i = k / 3;
                let p = [s[3 * i], s[3 * i + 1], s[3 * i + 2]];
                return Err(input_error(py, format!("V[{i}] = {p:?}: coordinate {} of vertex {i} is not finite", k % 3)));
            }
            s.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
        }
        None => {
            let mut pos = Vec::with_capacity(n);
            for (i, row) in va.outer_iter().enumerate() {
                let p = [row[0], row[1], row[2]];
                if let Some(k) = p.iter().position(|x| !x.is_finite()) {
                    return Err(input_error(py, format!("V[{i}] = {p:?}: coordinate {k} of vertex {i} is not finite")));
                }
                pos.push(p);
            }
            pos
        }
    };
    let bad_face = |j: usize, r: [i64; 3], x: i64| input_error(py, format!("F[{j}] = [{}, {}, {}]: face {j} refers to vertex {x}, but V has {n} vertices (0-based ids)", r[0], r[1], r[2]));
    let tris: Vec<[u32; 3]> = match fa.as_slice() {
        Some(s) => {
            // one pass: convert and note whether any index is out of range (a negative one
            // wraps above n as u64); the first bad face is looked up only on failure
            let mut all_in = true;
            let tris: Vec<[u32; 3]> = s
                .chunks_exact(3)
                .map(|c| {
                    all_in &= ((c[0] as u64) < n as u64) & ((c[1] as u64) < n as u64) & ((c[2] as u64) < n as u64);
                    [c[0] as u32, c[1] as u32, c[2] as u32]
                })
                .collect();
            if !all_in {
                if let Some(k) = s.iter().position(|&x| x as u64 >= n as u64) {
                    let j = k / 3;
                    return Err(bad_face(j, [s[3 * j], s[3 * j + 1], s[3 * j + 2]], s[k]));
                }
            }
            tris
        }
        None => {
            let mut tris = Vec::with_capacity(fa.nrows());
            for (j, row) in fa.outer_iter().enumerate() {
                let r = [row[0], row[1], row[2]];
                if let Some(&x) = r.iter().find(|&&x| x < 0 || x as u64 >= n as u64) {
                    return Err(bad_face(j, r, x));
                }
                tris.push([r[0] as u32, r[1] as u32, r[2] as u32]);
            }
            tris
        }
    };
    Mesh::new(pos, tris).map_err(|e| lib_error(py, e))
}

/// `(n, 2)` float64 points, finite, with `n` rows expected.
pub fn points2(py: Python<'_>, a: &PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<Vec<[f64; 2]>> {
    let a = a.as_array();
    if a.ncols() != 2 {
        return Err(input_error(py, format!("{what} must have shape (n, 2), got {:?}", a.shape())));
    }
    let mut out = Vec::with_capacity(a.nrows());
    for (i, r) in a.outer_iter().enumerate() {
        let p = [r[0], r[1]];
        if p.iter().any(|x| !x.is_finite()) {
            return Err(input_error(py, format!("{what}[{i}] = {p:?} is not finite")));
        }
        out.push(p);
    }
    Ok(out)
}

pub fn array_f64<'py, const N: usize>(py: Python<'py>, rows: &[[f64; N]]) -> Bound<'py, PyAny> {
    let flat: Vec<f64> = rows.iter().flat_map(|r| r.iter().copied()).collect();
    Array2::from_shape_vec((rows.len(), N), flat).expect("shape matches length").into_pyarray(py).into_any()
}

/// An owned `Vec<[f64; N]>` as an `(len, N)` float64 array without copying: the buffer moves
/// into NumPy.
pub fn array_f64_owned<const N: usize>(py: Python<'_>, rows: Vec<[f64; N]>) -> Bound<'_, PyAny> {
    let len = rows.len();
    let mut rows = std::mem::ManuallyDrop::new(rows);
    // SAFETY: `[f64; N]` is N consecutive f64 with the alignment of f64, so the allocation of
    // `cap` rows is exactly the allocation of `cap * N` f64 (same size, same alignment, hence
    // the same layout for the deallocation); `len * N` of them are initialised. The original
    // Vec is not dropped (ManuallyDrop), so the buffer has one owner.
    let flat = unsafe { Vec::from_raw_parts(rows.as_mut_ptr() as *mut f64, len * N, rows.capacity() * N) };
    Array2::from_shape_vec((len, N), flat).expect("shape matches length").into_pyarray(py).into_any()
}

pub fn array_i64<'py>(py: Python<'py>, rows: &[[u32; 3]]) -> Bound<'py, PyAny> {
    let flat: Vec<i64> = rows.iter().flat_map(|r| r.iter().map(|&x| x as i64)).collect();
    Array2::from_shape_vec((rows.len(), 3), flat).expect("shape matches length").into_pyarray(py).into_any()
}

pub fn vec_f64<'py>(py: Python<'py>, v: Vec<f64>) -> Bound<'py, PyAny> {
    v.into_pyarray(py).into_any()
}

/// A JSON value as plain Python objects (dict, list, int, float, str, bool, None).
pub fn to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_bound_py_any(py)?,
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_bound_py_any(py)?
            } else if let Some(u) = n.as_u64() {
                u.into_bound_py_any(py)?
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_bound_py_any(py)?
            }
        }
        Value::String(s) => s.into_bound_py_any(py)?,
        Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(to_py(py, x)?)?;
            }
            l.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// The verdict of `conformal`'s CLI ([`crate::cli::verdict`]): every check object anywhere in
/// the report, `all_checks_passed` = their conjunction, `lenient` recorded. Returns the lines
/// of the failed checks (the CLI prints them on stderr; Python puts them in the exception).
pub fn verdict(report: &mut Value, lenient: bool) -> Vec<String> {
    let failed: Vec<String> = crate::cli::verdict::checks_in(report)
        .into_iter()
        .filter(|m| m.get("pass") == Some(&Value::Bool(false)))
        .map(crate::cli::verdict::failed_line)
        .collect();
    if let Value::Object(m) = report {
        m.insert("all_checks_passed".into(), Value::Bool(failed.is_empty()));
        m.insert("lenient".into(), Value::Bool(lenient));
    }
    failed
}

/// Finish an algorithm's call: the report dict, and `CheckFailed` (with `.report` and
/// `.result`) when a check failed and the call is not lenient.
pub fn finish<'py>(py: Python<'py>, what: &str, mut report: Value, lenient: bool, result: Bound<'py, PyAny>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let failed = verdict(&mut report, lenient);
    let dict = to_py(py, &report)?;
    if !failed.is_empty() && !lenient {
        let msg = format!("{what}: {} check(s) failed: {}", failed.len(), failed.join("; "));
        return Err(py_error(py, "CheckFailed", msg, Some(dict), Some(result)));
    }
    Ok((result, dict))
}
