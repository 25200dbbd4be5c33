//! `conformal.spectrum`, `hdd`, `handles`, `colon`: the library calls of `conformal spectrum`,
//! `hdd`, `handles` and `colon` (src/cli/{spectrum,hdd,handles,colon}.rs) with the same
//! parameters and policies, on in-memory arrays (no files). The report dicts have the fields
//! of the CLI's JSON (less the file names); the results are NumPy arrays. The same input gives
//! the same bits as the CLI (python/tests/test_cli_identity.py).
use numpy::ndarray::Array2;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde_json::{json, Value};

use conformal::diffusion::colon::{synthetic_colon, ColonParams};
use conformal::diffusion::handles::{colon_pipeline, detect_handles_with_metric, ColonPipeline, HandleDetection, HandleParams, HandleRegion};
use conformal::diffusion::hdd_metric::{hdd_metric, HddConvention, HddMetric, HddParams};
use conformal::diffusion::{lbo_spectrum, HddError, MassMatrix, Spectrum, SpectrumError, SpectrumParams};
use conformal::metric::EdgeLengths;
use conformal::report::{Check, CheckPolicy, Report};
use conformal::{EdgeId, HalfEdgeMesh, Mesh};

use crate::convert::*;
use crate::{json_of, F64s, I64s, PyErrLater};

/// Result and report of a gated diffusion call, also when a check failed (the CLI's
/// `cli::hdd::take_hdd`): the verdict is taken afterwards over the whole report.
fn take_hdd<T: Clone + 'static>(r: Result<(T, Report), HddError>) -> Result<(T, Report), PyErrLater> {
    match r {
        Ok(x) => Ok(x),
        Err(e) => match e.check_failure() {
            Some(f) => match f.result::<T>() {
                Some(t) => Ok((t.clone(), f.report.clone())),
                None => Err(PyErrLater::lib(e)),
            },
            None => Err(PyErrLater::lib(e)),
        },
    }
}

fn stage(report: &Report, name: &str) -> f64 {
    report.timings.iter().filter(|x| x.stage == name).map(|x| x.seconds).sum::<f64>()
}

/// `(n, k)` float64 from `k` columns of length `n`.
fn columns<'py>(py: Python<'py>, cols: &[Vec<f64>], n: usize) -> Bound<'py, PyAny> {
    let k = cols.len();
    let mut flat = vec![0.0; n * k];
    for (j, c) in cols.iter().enumerate() {
        for (i, &x) in c.iter().enumerate().take(n) {
            flat[i * k + j] = x;
        }
    }
    Array2::from_shape_vec((n, k), flat).expect("shape matches length").into_pyarray(py).into_any()
}

/// The edge list `(E, 2)` int64 of the library's edge order (`v0 < v1` not implied: the
/// half-edge structure's endpoints, as `conformal hdd --metric-out` writes them).
pub fn edge_list<'py>(py: Python<'py>, he: &HalfEdgeMesh) -> Bound<'py, PyAny> {
    let mut flat = Vec::with_capacity(2 * he.n_edges());
    for e in 0..he.n_edges() {
        let [a, b] = he.edge_vertices(EdgeId::from_idx(e));
        flat.push(a.0 as i64);
        flat.push(b.0 as i64);
    }
    Array2::from_shape_vec((he.n_edges(), 2), flat).expect("shape matches length").into_pyarray(py).into_any()
}

fn u32_array<'py>(py: Python<'py>, v: &[u32]) -> Bound<'py, PyAny> {
    v.iter().map(|&x| x as i64).collect::<Vec<i64>>().into_pyarray(py).into_any()
}

/// `spectrum(V, F, k=50, mass="lumped", tol=1e-10, seed=None, lenient=False)
/// -> ((eigenvalues (k,), eigenvectors (n, k)), report)`: the `k` smallest Laplace–Beltrami
/// eigenpairs `L φ = λ M φ` (Def. 6.2), as `conformal spectrum` (column `j` of `eigenvectors`
/// is the pair of `eigenvalues[j]`, `M`-orthonormal). The report: `n_vertices`, `k`, `mass`,
/// `eigenvalues`, `residuals`, `iterations`, `timings`, `report` (every check).
#[pyfunction]
#[pyo3(signature = (v, f, k=50, mass="lumped".to_string(), tol=1e-10, seed=None, lenient=false))]
#[allow(clippy::too_many_arguments)]
pub fn spectrum<'py>(py: Python<'py>, v: F64s<'py>, f: I64s<'py>, k: usize, mass: String, tol: f64, seed: Option<u64>, lenient: bool) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let mesh = mesh_from_arrays(py, &v, &f)?;
    let mass_m = match mass.as_str() {
        "lumped" => MassMatrix::Lumped,
        "consistent" => MassMatrix::Consistent,
        "none" => MassMatrix::None,
        m => return Err(input_error(py, format!("unknown mass {m:?} (lumped, consistent, none)"))),
    };
    if k == 0 {
        return Err(input_error(py, "k must be at least 1"));
    }
    let seed = seed.unwrap_or(SpectrumParams::default().seed);
    // lenient inside, as the CLI: the verdict below covers every check written to the report
    let params = SpectrumParams { k, mass: mass_m, tol, seed, policy: CheckPolicy::Lenient, ..Default::default() };
    let t_total = std::time::Instant::now();
    let out = py.detach(|| -> Result<(usize, Spectrum), PyErrLater> {
        let he = HalfEdgeMesh::new(&mesh).map_err(PyErrLater::lib)?;
        let lengths = EdgeLengths::from_positions(&he, mesh.positions()).map_err(PyErrLater::lib)?;
        let sp = match lbo_spectrum(&he, &lengths, &params) {
            Ok(s) => s,
            Err(SpectrumError::CheckFailed(f)) => match f.result::<Spectrum>().cloned() {
                Some(s) => s,
                None => return Err(PyErrLater::lib(SpectrumError::CheckFailed(f))),
            },
            Err(e) => return Err(PyErrLater::lib(e)),
        };
        Ok((he.n_vertices(), sp))
    });
    let (n, mut sp) = out.map_err(|e| e.into_py(py))?;
    sp.report.lenient = lenient;
    let report = json!({
        "n_vertices": n,
        "k": sp.eigenvalues.len(),
        "mass": mass_m,
        "eigenvalues": sp.eigenvalues,
        "residuals": sp.report.residuals,
        "iterations": sp.report.iterations,
        "timings": {
            "assemble": stage(&sp.report, "assemble"),
            "factor": stage(&sp.report, "factor"),
            "lanczos": stage(&sp.report, "lanczos"),
            "inertia": stage(&sp.report, "inertia"),
            "checks": stage(&sp.report, "checks"),
            "total": t_total.elapsed().as_secs_f64(),
        },
        "report": json_of(py, &sp.report)?,
    });
    let result = (vec_f64(py, sp.eigenvalues.clone()), columns(py, &sp.eigenvectors, n)).into_pyobject(py)?.into_any();
    finish(py, "spectrum", report, lenient, result)
}

fn hdd_convention(py: Python<'_>, mass: &str) -> PyResult<HddConvention> {
    match mass {
        "none" => Ok(HddConvention::Plain),
        "lumped" => Ok(HddConvention::MassNormalized),
        m => Err(input_error(py, format!("unknown mass {m:?} (none or lumped)"))),
    }
}

/// `hdd(V, F, t=8.0, k=50, mass="none", repair=True, lenient=False) -> ((lengths (E,),
/// edges (E, 2)), report)`: the heat-diffusion metric (Eq. 6.10) of `conformal hdd`, one
/// length per edge of `edges` (the order of `--metric-out`). `mass="none"` is the chapter's
/// convention (cotangent Laplacian without mass, `t` in edge units). The report: the CLI's
/// (`t`, `k`, `mass`, `eigenvalues`, `repaired_faces`, `quality_histogram`, `good_fraction`,
/// `checks`, `measurements`, `timings`, `stages`, ...).
#[pyfunction]
#[pyo3(signature = (v, f, t=8.0, k=50, mass="none".to_string(), repair=true, lenient=false))]
#[allow(clippy::too_many_arguments)]
pub fn hdd<'py>(py: Python<'py>, v: F64s<'py>, f: I64s<'py>, t: f64, k: usize, mass: String, repair: bool, lenient: bool) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let mesh = mesh_from_arrays(py, &v, &f)?;
    let convention = hdd_convention(py, &mass)?;
    let p = HddParams { t, k, convention, repair, policy: CheckPolicy::lenient_if(lenient) };
    let out = py.detach(|| -> Result<_, PyErrLater> {
        let he = HalfEdgeMesh::new(&mesh).map_err(PyErrLater::lib)?;
        let eu = EdgeLengths::from_positions(&he, mesh.positions()).map_err(PyErrLater::lib)?;
        let (m, report): (HddMetric, Report) = take_hdd(hdd_metric(&he, &eu, &p))?;
        Ok((he, m, report))
    });
    let (he, m, report) = out.map_err(|e| e.into_py(py))?;
    let mut r = json_of(py, &report)?;
    r["vertices"] = json!(mesh.n_vertices());
    r["faces"] = json!(mesh.n_faces());
    r["t"] = json!(t);
    r["k"] = json!(m.k);
    r["mass"] = json!(mass);
    r["repaired_faces"] = json!(m.repaired_faces.len());
    r["quality_histogram"] = json!(m.quality_histogram);
    r["good_fraction"] = json!(m.good_fraction);
    r["eigenvalues"] = json!(m.eigenvalues);
    let result = (vec_f64(py, m.lengths.as_slice().to_vec()), edge_list(py, &he)).into_pyobject(py)?.into_any();
    finish(py, "hdd", r, lenient, result)
}

fn region_dict<'py>(py: Python<'py>, r: &HandleRegion) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("vertices", u32_array(py, &r.vertices))?;
    d.set_item("faces", u32_array(py, &r.faces))?;
    d.set_item("centroid", r.centroid.to_vec())?;
    d.set_item("size", r.size)?;
    d.set_item("genus", r.genus)?;
    d.set_item("curvature", r.curvature)?;
    d.set_item("singular_vertices", u32_array(py, &r.singular_vertices))?;
    d.set_item("rings", r.rings)?;
    Ok(d)
}

fn fill(v: &mut Value, det: &HandleDetection) {
    v["handles"] = json!(det.regions);
    v["unresolved"] = json!(det.unresolved);
    v["singular_vertices"] = json!(det.curvature.singular.len());
}

/// `handles(V, F, metric="hdd", t=8.0, k=50, remove=False, lenient=False) -> (result, report)`:
/// handle detection (§6.5.3) of `conformal handles` on a surface with two boundary loops.
/// `result`: `regions` (one dict per handle: `vertices`, `faces` — int64 index arrays —,
/// `centroid`, `size`, `genus`, `curvature`, `singular_vertices`, `rings`), `unresolved`
/// (vertex arrays of the clusters that grew into no handle); with `remove=True` also the
/// cleaned cylinder as `conformal handles --remove -o` writes it: `V`, `F` (the sliced surface
/// of its rectangle map), `uv`, and `filled_faces` (per face of the cleaned, unsliced mesh:
/// True where a hole was filled). The report: the CLI's JSON.
#[pyfunction]
#[pyo3(signature = (v, f, metric="hdd".to_string(), t=8.0, k=50, remove=false, lenient=false))]
#[allow(clippy::too_many_arguments)]
pub fn handles<'py>(py: Python<'py>, v: F64s<'py>, f: I64s<'py>, metric: String, t: f64, k: usize, remove: bool, lenient: bool) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let mesh = mesh_from_arrays(py, &v, &f)?;
    let policy = CheckPolicy::lenient_if(lenient);
    let hp = match metric.as_str() {
        "hdd" => Some(HddParams { t, k, policy, ..Default::default() }),
        "euclidean" => None,
        m => return Err(input_error(py, format!("unknown metric {m:?} (hdd or euclidean)"))),
    };
    let params = HandleParams { policy, ..Default::default() };
    enum Out {
        Removed(Box<ColonPipeline>, Report, Mesh),
        Detected(Box<HandleDetection>, Report),
    }
    let out = py.detach(|| -> Result<Out, PyErrLater> {
        if remove {
            let (pl, report): (ColonPipeline, Report) = take_hdd(colon_pipeline(&mesh, hp.as_ref(), &params))?;
            let sliced = pl.rectangle.sliced.as_ref().ok_or_else(|| PyErrLater::Input("rectangle map without sliced surface".into()))?;
            let pos: Vec<[f64; 3]> = sliced.to_original.iter().map(|o| pl.removal.mesh.positions()[o.idx()]).collect();
            let m2 = Mesh::new(pos, pl.rectangle.triangles.clone()).map_err(PyErrLater::lib)?;
            Ok(Out::Removed(Box::new(pl), report, m2))
        } else {
            let he = HalfEdgeMesh::new(&mesh).map_err(PyErrLater::lib)?;
            let (det, report): (HandleDetection, Report) = take_hdd(detect_handles_with_metric(&he, mesh.positions(), hp.as_ref(), &params))?;
            Ok(Out::Detected(Box::new(det), report))
        }
    });
    let out = out.map_err(|e| e.into_py(py))?;
    let res = PyDict::new(py);
    let det_of = |d: &HandleDetection| -> PyResult<()> {
        let regions = PyList::empty(py);
        for r in &d.regions {
            regions.append(region_dict(py, r)?)?;
        }
        res.set_item("regions", regions)?;
        let un = PyList::empty(py);
        for c in &d.unresolved {
            un.append(u32_array(py, c))?;
        }
        res.set_item("unresolved", un)?;
        Ok(())
    };
    let mut rv;
    match &out {
        Out::Removed(pl, report, m2) => {
            rv = json_of(py, report)?;
            fill(&mut rv, &pl.detection);
            rv["genus_before"] = json!(pl.removal.genus_before);
            rv["genus_after"] = json!(pl.removal.genus_after);
            rv["boundaries_after"] = json!(pl.removal.boundaries_after);
            rv["module"] = json!(pl.rectangle.module);
            det_of(&pl.detection)?;
            res.set_item("V", array_f64(py, m2.positions()))?;
            res.set_item("F", array_i64(py, m2.triangles()))?;
            res.set_item("uv", array_f64(py, &pl.rectangle.uv))?;
            res.set_item("filled_faces", pl.filled_faces.clone().into_pyarray(py))?;
        }
        Out::Detected(det, report) => {
            rv = json_of(py, report)?;
            fill(&mut rv, det);
            rv["genus_before"] = json!(det.genus);
            rv["genus_after"] = json!(det.genus);
            det_of(det)?;
        }
    }
    rv["metric"] = json!(metric);
    finish(py, "handles", rv, lenient, res.into_any())
}


/// `colon(handles=0, seed=1, faces=None, polyps=3, span=2, lenient=False) -> ((V, F), report)`:
/// the synthetic colon of `conformal colon` (a bent tube with haustral folds, polyps and
/// `handles` tiny handles; deterministic by seed). The report: `vertices`, `faces`, `genus`,
/// `boundaries`, `seed`, `handles` (sites: `centroid`, `bridge`, `feet`, `tube_vertices`,
/// `foot_vertices`), `polyps`, `checks` (`colon_genus`, `colon_boundaries`, exact, from the
/// independent `verify::mesh` counts).
#[pyfunction]
#[pyo3(signature = (handles=0, seed=1, faces=None, polyps=3, span=2, lenient=false))]
pub fn colon<'py>(py: Python<'py>, handles: usize, seed: u64, faces: Option<usize>, polyps: usize, span: usize, lenient: bool) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let mut p = match faces {
        Some(f) => ColonParams::with_faces(f, handles, seed),
        None => ColonParams { handles, seed, ..Default::default() },
    };
    p.n_polyps = polyps;
    p.span = span;
    // many handles need room: keep the default separation only when the grid has space (the CLI's rule)
    let cells = p.n_around * p.n_along;
    if handles > 0 && cells / handles < 4 * p.min_separation * p.min_separation {
        p.min_separation = ((cells / handles / 4) as f64).sqrt().floor().max(p.span as f64 + 3.0) as usize;
    }
    let out = py.detach(|| -> Result<_, PyErrLater> {
        let c = synthetic_colon(&p).map_err(PyErrLater::lib)?;
        let s = verify::mesh::mesh_summary(c.mesh.positions(), c.mesh.triangles());
        let loops = verify::lengths::boundary_components(c.mesh.triangles(), c.mesh.n_vertices());
        Ok((c, s, loops))
    });
    let (c, s, loops) = out.map_err(|e| e.into_py(py))?;
    let b = s.n_boundary_edges;
    let genus2 = 2 - s.euler_characteristic - 2; // χ = 2 − 2g − b with b = 2
    let checks = vec![
        Check::at_most("colon_genus", (genus2 as f64 / 2.0 - handles as f64).abs(), 0.0, format!("chi = {}, genus {} with 2 boundaries, {} handles asked", s.euler_characteristic, genus2 as f64 / 2.0, handles))
            .because("each handle lowers the Euler characteristic by 2 (independent verify::mesh counts): exact"),
        Check::at_most("colon_boundaries", (loops as f64 - 2.0).abs(), 0.0, format!("{loops} boundary loops ({b} boundary edges)"))
            .because("a tube has two open ends: exact count"),
    ];
    let report = json!({
        "vertices": c.mesh.n_vertices(),
        "faces": c.mesh.n_faces(),
        "genus": genus2 / 2,
        "boundaries": loops,
        "seed": seed,
        "handles": c.handles,
        "polyps": c.polyps,
        "checks": checks,
    });
    let result = (array_f64(py, c.mesh.positions()), array_i64(py, c.mesh.triangles())).into_pyobject(py)?.into_any();
    finish(py, "colon", report, lenient, result)
}
