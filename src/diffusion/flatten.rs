//! Conformal flattening with a given metric (dissertation Alg. 9, §6.4.2, §6.5.1): the
//! colon (a cylinder) onto a rectangle (Eq. 6.16–6.17 without exp), multiply connected
//! surfaces onto an annulus or a circular slit domain, with any edge lengths (the Euclidean
//! metric or the heat-diffusion metric of [`super::hdd_metric`]).
//!
//! Genus 0: [`crate::maps::slit`] does the work (its rectangle, annulus and slit maps, with
//! every check). **Genus > 0 with two boundaries** (a colon with handles, which
//! `maps::slit` refuses): the *boundary basis only*, as the chapter does — the handles are
//! not cut. `f` harmonic with `f = 0` on `γ_0`, `1` on `γ_1` (Eq. 6.12), `ω = df`; the harmonic
//! Neumann field `h` of a dual path from `γ_1` to `γ_0` (the same construction as
//! `maps::slit`); the conjugate `⋆ω ≈ C h` with `C = ∫ω∧⋆ω / ∫ω∧h` (Eq. 3.14–3.15 restricted
//! to the boundary basis: the harmonic fields of the handles are left out); `η = λ(ω + i C h)`
//! with `λ = −2π/C` (Eq. 6.16). `η` is closed, so each face has a planar image (its edge
//! vectors `(Re η, Im η)`), but it is not holomorphic near the handles: the flattened faces do
//! not close up there, and the angle sums of the planar images show curvature exactly at the
//! handles ([`super::handles`]). This function returns that form ([`Flattening::planar`] is
//! `None`); the single-valued layout is [`super::handle_layout::flatten_with_handles`], which
//! detects the handle regions and integrates the form on their complement, sliced between the
//! boundaries (what `conformal flatten --method rect|annulus|slit` writes for such a surface).
//!
//! The conformal module of a doubly connected surface is `1/C = 1/(fᵀ L f)` (the inverse
//! capacity, `= height/width` of the rectangle) in both cases.
use super::HddError;
use crate::dec::laplace::{cotan_weights, laplacian_from_weights};
use crate::dec::operators::apply_d0;
use crate::dec::wedge::{star_wedge_integral, wedge_integral};
use crate::linalg::DirichletSolver;
use crate::maps::periods::{edge_list, face_lengths, CheckTolerances};
use crate::maps::slit::{self, PlanarMap, SlitParams};
use crate::metric::EdgeLengths;
use crate::report::{Check, CheckPolicy, Report};
use crate::HalfEdgeMesh;
use std::f64::consts::PI;

/// The target of [`flatten_with_metric`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlattenMethod {
    /// Cylinder → rectangle (Eq. 6.17 without exp); the colon.
    Rectangle,
    /// Two boundaries → annulus `r ≤ |w| ≤ 1` (Eq. 6.17).
    Annulus,
    /// `≥ 2` boundaries → circular slit domain (Fig. 49).
    Slit,
}

impl FlattenMethod {
    /// `"rect"`, `"annulus"`, `"slit"`.
    pub fn name(self) -> &'static str {
        match self {
            FlattenMethod::Rectangle => "rect",
            FlattenMethod::Annulus => "annulus",
            FlattenMethod::Slit => "slit",
        }
    }
}

/// Parameters of [`flatten_with_metric`].
#[derive(Debug, Clone, PartialEq)]
pub struct FlattenParams {
    /// Target domain.
    pub method: FlattenMethod,
    /// Boundary loop mapped to `v = 0` / the unit circle (default: the longest in the metric).
    pub outer: Option<usize>,
    /// Tolerances of the form and layout checks.
    pub tolerances: CheckTolerances,
    /// Verdict policy: `Gate` (default) turns a failed check into [`HddError::CheckFailed`].
    pub policy: CheckPolicy,
}

impl Default for FlattenParams {
    fn default() -> Self {
        FlattenParams {
            method: FlattenMethod::Rectangle,
            outer: None,
            tolerances: CheckTolerances::default(),
            policy: CheckPolicy::Gate,
        }
    }
}

/// The result of [`flatten_with_metric`].
#[derive(Debug, Clone)]
pub struct Flattening {
    /// The method used.
    pub method: FlattenMethod,
    /// Genus of the surface.
    pub genus: usize,
    /// Conformal module `height/width = ln(R/r)/(2π) = 1/C` (two boundaries), else `None`.
    pub module: Option<f64>,
    /// `Re η` per edge (along `edge_halfedge(e)`).
    pub form_re: Vec<f64>,
    /// `Im η` per edge.
    pub form_im: Vec<f64>,
    /// `Re z = Σ λ_k f_k` per vertex (the `−v` coordinate of the rectangle).
    pub height: Vec<f64>,
    /// Boundary loop index of `γ_0`.
    pub outer: usize,
    /// The planar map (genus 0); `None` on a surface with handles (the layout is
    /// [`super::handle_layout::flatten_with_handles`]'s).
    pub planar: Option<PlanarMap>,
}

fn topology(mesh: &HalfEdgeMesh) -> String {
    format!(
        "genus {}, {} boundary loops, {} components",
        mesh.genus().map_or("undefined".into(), |g| g.to_string()),
        mesh.boundary_loops().len(),
        mesh.n_components()
    )
}

const PERIOD_REASON: &str = "periods are sums of O(n) form values, exact by construction (Stokes, Eq. 6.16) up to \
     rounding and the solve residual (~1e-12); 1e-8 flags a wrong cochain or a lost solve";

/// Flatten `mesh` with the metric `lengths` (Alg. 9): see the module docs. Genus 0 goes
/// through [`crate::maps::slit`]; genus > 0 needs exactly two boundaries (the boundary-basis
/// form; only `Rectangle` and `Annulus`, which then share the form and the module).
///
/// Report (genus > 0): solve residuals, closedness/harmonicity of `ω` and `h`
/// (`verify::forms`), `∮_{γ_1} h = 1` (the Stokes identity `∫ω∧h = ∮_{γ_1} h`), the
/// imaginary periods `±2π` and real periods `0` of `η` on both boundaries; the module as a
/// measurement. Errors: [`HddError::WrongTopology`], metric/solver errors,
/// [`HddError::CheckFailed`] (the [`Flattening`] inside) under `Gate`.
pub fn flatten_with_metric(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    params: &FlattenParams,
) -> Result<(Flattening, Report), HddError> {
    lengths.check_mesh(mesh)?;
    let genus = mesh.genus().ok_or_else(|| HddError::WrongTopology {
        expected: "a connected surface with boundary".into(),
        found: topology(mesh),
    })?;
    let nb = mesh.boundary_loops().len();
    if mesh.n_components() != 1 || nb < 2 {
        return Err(HddError::WrongTopology {
            expected: "a connected surface with at least 2 boundary loops".into(),
            found: topology(mesh),
        });
    }
    if genus == 0 {
        let sp = SlitParams { outer: params.outer, inner_circle: None, tolerances: params.tolerances, policy: params.policy };
        let r = match params.method {
            FlattenMethod::Rectangle => slit::rectangle_map_with(mesh, lengths, &sp),
            FlattenMethod::Annulus => slit::annulus_map_with(mesh, lengths, &sp),
            FlattenMethod::Slit => slit::slit_map_with(mesh, lengths, &sp),
        };
        let (pm, mut report) = match r {
            Ok(x) => x,
            Err(crate::maps::MapError::CheckFailed(f)) => return Err(HddError::CheckFailed(f)),
            Err(e) => return Err(e.into()),
        };
        report.algorithm = format!("flatten_{}", params.method.name());
        let height: Vec<f64> = pm.z.iter().map(|z| z[0]).collect();
        let f = Flattening {
            method: params.method,
            genus,
            module: pm.module,
            form_re: pm.form_re.clone(),
            form_im: pm.form_im.clone(),
            height,
            outer: pm.outer,
            planar: Some(pm),
        };
        return Ok((f, report));
    }
    if nb != 2 || params.method == FlattenMethod::Slit {
        return Err(HddError::WrongTopology {
            expected: "genus 0, or genus > 0 with exactly 2 boundary loops for rect/annulus (the boundary-basis form)"
                .into(),
            found: topology(mesh),
        });
    }
    boundary_basis_flattening(mesh, lengths, params, genus)
}

fn boundary_basis_flattening(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    params: &FlattenParams,
    genus: usize,
) -> Result<(Flattening, Report), HddError> {
    let mut report = Report::new(&format!("flatten_{}_boundary_basis", params.method.name()));
    let outer = match params.outer {
        Some(o) if o < 2 => o,
        Some(o) => return Err(HddError::InvalidParameter(format!("outer boundary {o} does not exist (2 boundary loops)"))),
        None => slit::longest_boundary(mesh, lengths).unwrap_or(0),
    };
    let inner = 1 - outer;
    let nv = mesh.n_vertices();
    let mut loop_of = vec![usize::MAX; nv];
    for i in 0..2 {
        for v in mesh.boundary_loop_vertices(i) {
            loop_of[v.idx()] = i;
        }
    }
    let fixed: Vec<usize> = (0..nv).filter(|&v| loop_of[v] != usize::MAX).collect();
    let t0 = std::time::Instant::now();
    let weights = cotan_weights(mesh, lengths)?;
    let lap = laplacian_from_weights(mesh, &weights)?;
    let solver = DirichletSolver::new(&lap, &fixed)?;
    let vals: Vec<f64> = fixed.iter().map(|&v| if loop_of[v] == inner { 1.0 } else { 0.0 }).collect();
    let sol = solver.solve(&vals, None)?;
    report.time("dirichlet", t0.elapsed().as_secs_f64());
    report.residuals.push(sol.residual);
    let f = sol.x;
    let omega = apply_d0(mesh, &f)?;
    let t0 = std::time::Instant::now();
    let tau = slit::dual_path_cochain(mesh, inner, outer)?;
    let (mut hs, res) = crate::maps::holomorphic::harmonic_projection(mesh, &weights, &[tau])?;
    report.time("neumann", t0.elapsed().as_secs_f64());
    report.residuals.extend(res);
    let h = hs.pop().ok_or_else(|| HddError::InvalidParameter("no harmonic field".into()))?;
    let w = wedge_integral(mesh, &omega, &h)?;
    let b = star_wedge_integral(mesh, lengths, &omega, &omega)?;
    if !(w.is_finite() && b.is_finite()) || w == 0.0 || b <= 0.0 {
        return Err(HddError::InvalidParameter(format!(
            "degenerate boundary basis: ∫ω∧h = {w}, ∫ω∧⋆ω = {b} (the metric has no capacity between the boundaries)"
        )));
    }
    let c = b / w;
    let lambda = -2.0 * PI / c;
    let re: Vec<f64> = omega.iter().map(|x| lambda * x).collect();
    let im: Vec<f64> = h.iter().map(|x| lambda * c * x).collect();
    let height: Vec<f64> = f.iter().map(|x| lambda * x).collect();
    let module = 1.0 / c;
    report.note(format!(
        "genus {genus}: boundary basis only (the handles are not cut; chapter 6 §6.5.3): C = {c:.12}, module {module:.12}"
    ));
    let t_checks = std::time::Instant::now();
    let edges = edge_list(mesh);
    let tris = mesh.triangles().to_vec();
    let fl = face_lengths(mesh, lengths);
    let reason = "dω = 0 holds exactly for d of a function and to rounding for the projected field; δω = 0 holds to the \
                  solve residual (~1e-12 relative): 1e-8 relative flags a lost solve";
    // one `verify::forms::FormChecker` (edge index, face sides, cotangent weights built once
    // for the mesh); the independent checks then run in parallel over it
    let checker = verify::forms::FormChecker::new(&tris, &edges, Some(&fl));
    let form = |name: &str, w: &[f64], all: bool| -> Vec<Check> {
        let checks = match &checker {
            Ok(fc) => crate::maps::periods::form_checks_with(fc, &tris, &edges, &weights, w, name, all, params.tolerances.form),
            Err(e) => vec![Check::at_most(&format!("{name}_forms_index"), f64::INFINITY, 0.0, format!("verify could not index the mesh: {e}"))
                .because("the form checks need verify's own edge index of the mesh")],
        };
        checks.into_iter().map(|c| if c.reason.is_empty() { c.because(reason) } else { c }).collect()
    };
    let periods = |i: usize| -> Vec<Check> {
        let lp: Vec<u32> = mesh.boundary_loop_vertices(i).iter().map(|v| v.0).collect();
        let expect = if i == outer { 2.0 * PI } else { -2.0 * PI };
        let period = |w: &[f64], expected: f64| match &checker {
            Ok(fc) => fc.period_check(&lp, w, expected, 1e-8),
            Err(_) => verify::forms::period_check(&lp, &edges, w, expected, 1e-8),
        };
        let mut ci = period(&im, expect).because(PERIOD_REASON);
        ci.name = format!("boundary_{i}_imaginary_period");
        ci.detail = format!("Im ∮ η (Eq. 6.16): {}", ci.detail);
        let mut cr = period(&re, 0.0).because(PERIOD_REASON);
        cr.name = format!("boundary_{i}_real_period");
        cr.detail = format!("Re ∮ η = ∮ d(λf): {}", cr.detail);
        vec![ci, cr]
    };
    let ((c_omega, c_h), (p0, p1)) =
        rayon::join(|| rayon::join(|| form("omega", &omega, false), || form("h", &h, true)), || rayon::join(|| periods(0), || periods(1)));
    for c in c_omega.into_iter().chain(c_h) {
        report.push_check(c);
    }
    report.push_check(
        Check::at_most("wedge_stokes_error", (w - 1.0).abs(), 1e-8, format!("∫ ω∧h = ∮_γ1 h = {w:.15} (1 expected)"))
            .because(PERIOD_REASON),
    );
    for c in p0.into_iter().chain(p1) {
        report.push_check(c);
    }
    report.time("checks", t_checks.elapsed().as_secs_f64());
    report.measure("module", module, "1/C = 1/(f^T L f): height/width of the rectangle (inverse capacity)");
    report.measure("genus", genus as f64, "handles are not cut: the flattened faces carry curvature at the handles");
    report.lenient = params.policy == CheckPolicy::Lenient;
    let result = Flattening {
        method: params.method,
        genus,
        module: Some(module),
        form_re: re,
        form_im: im,
        height,
        outer,
        planar: None,
    };
    let result = report.gate(result, params.policy).map_err(HddError::CheckFailed)?;
    Ok((result, report))
}

/// Conformal module `1/(fᵀ L f)` of a surface with exactly two boundary loops under the
/// metric `lengths` (any genus; `f` harmonic, `0` on the longest boundary, `1` on the
/// other): the inverse capacity, `height/width` of the rectangle map (Fig. 50–51).
pub fn conformal_module(mesh: &HalfEdgeMesh, lengths: &EdgeLengths) -> Result<f64, HddError> {
    lengths.check_mesh(mesh)?;
    if mesh.boundary_loops().len() != 2 || mesh.n_components() != 1 {
        return Err(HddError::WrongTopology { expected: "a connected surface with 2 boundary loops".into(), found: topology(mesh) });
    }
    let outer = slit::longest_boundary(mesh, lengths).unwrap_or(0);
    conformal_module_between(mesh, lengths, outer, 1 - outer)
}

/// Conformal module `1/(fᵀ L f)` between boundary loops `b0` (`f = 0`) and `b1` (`f = 1`)
/// of a connected surface of any genus and any number of boundaries, the others free
/// (natural boundary condition): the inverse capacity of the condenser. With two boundary
/// loops this is [`conformal_module`]; on a surface whose handle was cut open it measures
/// how much the handle conducted (Fig. 50–51).
pub fn conformal_module_between(mesh: &HalfEdgeMesh, lengths: &EdgeLengths, b0: usize, b1: usize) -> Result<f64, HddError> {
    lengths.check_mesh(mesh)?;
    let nb = mesh.boundary_loops().len();
    if b0 >= nb || b1 >= nb || b0 == b1 || mesh.n_components() != 1 {
        return Err(HddError::InvalidParameter(format!(
            "boundaries {b0}, {b1} of a connected surface with {nb} boundary loops"
        )));
    }
    let nv = mesh.n_vertices();
    let mut val = vec![f64::NAN; nv];
    for (i, x) in [(b0, 0.0), (b1, 1.0)] {
        for v in mesh.boundary_loop_vertices(i) {
            val[v.idx()] = x;
        }
    }
    let fixed: Vec<usize> = (0..nv).filter(|&v| !val[v].is_nan()).collect();
    let weights = cotan_weights(mesh, lengths)?;
    let lap = laplacian_from_weights(mesh, &weights)?;
    let solver = DirichletSolver::new(&lap, &fixed)?;
    let vals: Vec<f64> = fixed.iter().map(|&v| val[v]).collect();
    let sol = solver.solve(&vals, None)?;
    let q = 2.0 * crate::dec::laplace::dirichlet_energy(mesh, &weights, &sol.x)?;
    if !(q.is_finite() && q > 0.0) {
        return Err(HddError::InvalidParameter(format!("capacity f^T L f = {q} is not positive")));
    }
    Ok(1.0 / q)
}

