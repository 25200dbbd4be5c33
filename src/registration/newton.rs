//! The Riemannian Newton diffusion of the hyperbolic registration (dissertation Alg. 8,
//! Eq. 4.10–4.11, accelerated; see [`super::harmonic`] for the method): the energy
//! `E(f) = ½ Σ k_vw ρ²(f(v), K_vw f(w))`, its exact Hessian in per-vertex charts, the sliding
//! and fixed boundary constraints ([`Slide`]) of the landmarked case ([`super::landmarked`]),
//! the monotone line search, and the per-sweep record ([`Diffusion`]) with its checks.
//!
//! **Arithmetic of the line search** (issue 12, conte69): the holonomies are applied
//! compensated ([`apply_compensated`]; the plain formula's rounding, ε·|entry|/δ, was a 1.2e-7
//! hyperbolic noise floor on the cut cortex, whose entries reach 2.2e4); a step is accepted by
//! the sign of its energy change summed edge by edge ([`energy_change`]), the record being
//! `E_prev + ΔE`; a full Newton step whose model change `−g·δ` is below the rounding bound of
//! that sum ([`energy_change_resolution`]) is taken untested (counted); when no step of a
//! direction decreases E, the diffusion has converged only if every vertex's step is below
//! the tolerance or the f64 resolution `1e3·ε/δ` of its image ([`STEP_RESOLUTION`]).
//! Shared by the closed ([`super::harmonic::register_hyperbolic`]) and the landmarked pipelines.
use super::correspondence::{halfedge_transfer, TransferredEdges};
use super::register::RegisterError;
use crate::exact::{orient2d, Sign};
use crate::hyperbolic::cosine_law::{angles_from_lengths, triangle_area, Geometry};
use crate::hyperbolic::poincare::{exp0, to_klein};
use crate::hyperbolic::{Mobius, C64};
use crate::linalg::SparseCholesky;
use crate::metric::EdgeLengths;
use crate::report::{Check, Report};
use crate::{FaceId, HalfEdgeMesh};
// the constraints (boundary and landmark sliding) live in [`super::slide`]
pub(super) use super::slide::{axis_tangent, constrain_rhs, constrain_system, masters, project_step, project_to_axis, tie_trial, LandmarkLine, Slide};
use super::slide::{landmark_tangent, sigma_derivative};
use std::time::Instant;

mod pcg;
mod system;
pub(super) use system::{analyze_newton_pattern, newton_analysis_with_pattern, newton_matrix, Incidence, NewtonPattern};
use system::{assemble_rhs, assemble_system, edge_term};

/// `(z − a)/(1 − ā z)`.
#[inline]
pub(super) fn to_origin(a: C64, z: C64) -> C64 {
    (z - a) / (C64::ONE - a.conj() * z)
}

/// `(z + a)/(1 + ā z)`.
#[inline]
pub(super) fn from_origin(a: C64, z: C64) -> C64 {
    (z + a) / (C64::ONE + a.conj() * z)
}

#[inline]
pub(super) fn dist(a: C64, b: C64) -> f64 {
    crate::hyperbolic::poincare::distance(a, b)
}

/// `m(z) = (a z + b)/(c z + d)` with the numerator and denominator formed as compensated dot
/// products (Ogita–Rump–Oishi `Dot2`: error-free products by FMA and sums, as if in twice the
/// working precision), then one rounded division. The plain f64 formula loses `ε·max|entry|`
/// relative in `c z + d` when the entries are large and the sum is not (a deck element or
/// transferred holonomy carrying a point near the circle to another near it: conte69's cut
/// cortex has entries ~1e5), i.e. a hyperbolic error `ε·max|entry|/δ` (`δ = 1 − |m(z)|`)
/// that is not a smooth function of `z`; here the image carries only the rounding of the
/// stored entries and of one division.
#[inline]
pub(super) fn apply_compensated(m: &Mobius, z: C64) -> C64 {
    #[inline]
    fn two_sum(a: f64, b: f64) -> (f64, f64) {
        let s = a + b;
        let bb = s - a;
        (s, (a - (s - bb)) + (b - bb))
    }
    // Σ x_i y_i + c, compensated
    #[inline]
    fn dot2(terms: [(f64, f64); 2], c: f64) -> f64 {
        let (mut s, mut err) = (c, 0.0f64);
        for (x, y) in terms {
            let p = x * y;
            let e = x.mul_add(y, -p);
            let (s2, q) = two_sum(s, p);
            s = s2;
            err += q + e;
        }
        s + err
    }
    let [a, b, c, d] = m.entries();
    let cplx = |u: C64, w: C64| C64::new(dot2([(u.re, z.re), (-u.im, z.im)], w.re), dot2([(u.re, z.im), (u.im, z.re)], w.im));
    cplx(a, b) / cplx(c, d)
}

/// One source edge of the energy: endpoints, weight, target holonomy.
#[derive(Clone, Copy)]
pub(super) struct Edge {
    pub(super) v: usize,
    pub(super) w: usize,
    pub(super) k: f64,
    pub(super) m: Mobius,
    pub(super) minv: Mobius,
}

#[cfg(test)]
pub(super) fn energy(edges: &[Edge], f: &[C64]) -> f64 {
    use rayon::prelude::*;
    // fixed chunks summed in order: deterministic
    edges
        .par_chunks(4096)
        .map(|c| {
            c.iter()
                .map(|e| {
                    let d = dist(f[e.v], apply_compensated(&e.m, f[e.w]));
                    0.5 * e.k * d * d
                })
                .sum::<f64>()
        })
        .collect::<Vec<f64>>()
        .iter()
        .sum::<f64>()
}

/// [`energy`] from the lengths `rho` ([`edge_distances`]): the same chunks and sums, so the
/// same bits as `energy(edges, f)` for `rho = edge_distances(edges, f)`.
pub(super) fn energy_of_distances(edges: &[Edge], rho: &[f64]) -> f64 {
    use rayon::prelude::*;
    edges
        .par_chunks(4096)
        .zip(rho.par_chunks(4096))
        .map(|(c, r)| c.iter().zip(r).map(|(e, &d)| 0.5 * e.k * d * d).sum::<f64>())
        .collect::<Vec<f64>>()
        .iter()
        .sum::<f64>()
}

/// Per edge the hyperbolic length `ρ(f(v), K f(w))` of its image (the energy's terms).
pub(super) fn edge_distances(edges: &[Edge], f: &[C64]) -> Vec<f64> {
    use rayon::prelude::*;
    edges.par_iter().with_min_len(4096).map(|e| dist(f[e.v], apply_compensated(&e.m, f[e.w]))).collect()
}

/// The energy change `E(g) − E(f) = Σ_e ½ k_e (ρ_e(g) − ρ_e(f))(ρ_e(g) + ρ_e(f))` of a step,
/// given `rho_old[e] = ρ_e(f)` ([`edge_distances`]): each edge's difference is formed on its
/// own and the differences are summed with Neumaier's compensation (fixed chunks, combined in
/// order: deterministic). Comparing two totals `E(g) ≤ E(f)` cannot see a change below the
/// rounding of a sum of ~1e5 terms of size `E/n` (≈ ε·E, 7e-15 on the face.off pair) — a
/// Newton step of 1e-9 near the fixed point changes `E` by ~1e-16 — while here each term's
/// rounding is relative to its own (small) difference plus the rounding of its two lengths.
#[cfg(test)]
pub(super) fn energy_change(edges: &[Edge], rho_old: &[f64], g: &[C64]) -> f64 {
    energy_change_and_distances(edges, rho_old, g).0
}

/// [`energy_change`] and the new lengths `ρ_e(g)` it computed (the bits of
/// [`edge_distances`]`(edges, g)`: the same expression per edge), which serve as the next
/// sweep's `rho_old` when `g` is accepted.
pub(super) fn energy_change_and_distances(edges: &[Edge], rho_old: &[f64], g: &[C64]) -> (f64, Vec<f64>) {
    use rayon::prelude::*;
    fn neumaier(acc: (f64, f64), x: f64) -> (f64, f64) {
        let (s, c) = acc;
        let t = s + x;
        let c = if s.abs() >= x.abs() { c + ((s - t) + x) } else { c + ((x - t) + s) };
        (t, c)
    }
    let mut rho_new = vec![0.0f64; edges.len()];
    let parts: Vec<(f64, f64)> = edges
        .par_chunks(4096)
        .zip(rho_old.par_chunks(4096))
        .zip(rho_new.par_chunks_mut(4096))
        .map(|((es, ro), rn)| {
            es.iter().zip(ro).zip(rn.iter_mut()).fold((0.0, 0.0), |acc, ((e, &r0), r1_out)| {
                let r1 = dist(g[e.v], apply_compensated(&e.m, g[e.w]));
                *r1_out = r1;
                neumaier(acc, 0.5 * e.k * (r1 - r0) * (r1 + r0))
            })
        })
        .collect();
    let (s, c) = parts.iter().fold((0.0, 0.0), |acc, &(s, c)| neumaier(neumaier(acc, s), c));
    (s + c, rho_new)
}

/// A bound on the rounding of [`energy_change`]: each length carries a relative error of a few
/// ulps (`RHO_ULPS`, the distance formula and the compensated holonomy), so each edge's term
/// `½ k (ρ₁ − ρ₀)(ρ₁ + ρ₀)` is off by at most `½|k|(ρ₀ + ρ₁)·2·RHO_ULPS·ε·ρ`, i.e. in total
/// `≈ 4·RHO_ULPS·ε·Σ ½|k|ρ²`.
pub(super) fn energy_change_resolution(edges: &[Edge], rho: &[f64]) -> f64 {
    const RHO_ULPS: f64 = 8.0;
    4.0 * RHO_ULPS * f64::EPSILON * edges.iter().zip(rho).map(|(e, &r)| 0.5 * e.k.abs() * r * r).sum::<f64>()
}

/// Orientation sign of the image of face `t` (corners' lifts `p0, p1, p2`), decided exactly
/// in the Klein model of the chart centred at `p0`.
pub(super) fn image_orientation(p: [C64; 3]) -> Sign {
    let a = to_klein(to_origin(p[0], p[1]));
    let b = to_klein(to_origin(p[0], p[2]));
    orient2d([0.0, 0.0], [a.re, a.im], [b.re, b.im])
}

/// The lift of face `f`'s image with corner `k` at its own image (module doc).
pub(super) fn face_lift(src: &HalfEdgeMesh, tr: &TransferredEdges, f: &[C64], face: usize, k: usize) -> [C64; 3] {
    let fid = FaceId(face as u32);
    let vs = src.face_vertices(fid);
    let k1 = halfedge_transfer(src, tr, src.face_halfedge(fid, k));
    let k2 = halfedge_transfer(src, tr, src.face_halfedge(fid, (k + 2) % 3)).inverse();
    [f[vs[k].idx()], apply_compensated(&k1, f[vs[(k + 1) % 3].idx()]), apply_compensated(&k2, f[vs[(k + 2) % 3].idx()])]
}

pub(super) fn count_flips(src: &HalfEdgeMesh, tr: &TransferredEdges, f: &[C64]) -> usize {
    use rayon::prelude::*;
    (0..src.n_faces()).into_par_iter().filter(|&t| image_orientation(face_lift(src, tr, f, t, 0)) != Sign::Positive).count()
}

pub(super) fn topology(m: &HalfEdgeMesh) -> (usize, usize, Option<usize>) {
    (m.n_components(), m.boundary_loops().len(), m.genus())
}

/// Per face the hyperbolic corner angles and area of a metric (`l[k]` opposite corner `k`).
/// The area is the angle defect `π − Σθ` evaluated by the hyperbolic L'Huilier formula
/// ([`triangle_area`]): written as `π − Σθ` it cancels to 0 or below for faces with sides
/// near 1e-8 (true area ~1e-16), which the Ricci flow produces beside slit tips on 259k-vertex
/// cut surfaces.
pub(super) fn hyperbolic_faces(mesh: &HalfEdgeMesh, lengths: &EdgeLengths) -> Result<(Vec<[f64; 3]>, Vec<f64>), String> {
    let mut angles = Vec::with_capacity(mesh.n_faces());
    let mut areas = Vec::with_capacity(mesh.n_faces());
    for f in 0..mesh.n_faces() {
        let e = mesh.face_edges(FaceId(f as u32));
        let l = [lengths.get(e[1]), lengths.get(e[2]), lengths.get(e[0])];
        let a = angles_from_lengths(Geometry::Hyperbolic, l).map_err(|err| format!("face {f}: {err}"))?;
        areas.push(triangle_area(Geometry::Hyperbolic, l).map_err(|err| format!("face {f}: {err}"))?);
        angles.push(a);
    }
    Ok((angles, areas))
}

/// The cotangent weights `k_e = cot θ + cot θ'` of the corner angles `angles` (per face,
/// corner `k` opposite its side `k+1 → k+2`), one per edge (a boundary edge has one term).
pub(super) fn cot_weights(hs: &HalfEdgeMesh, angles: &[[f64; 3]]) -> Vec<f64> {
    let mut kw = vec![0.0; hs.n_edges()];
    for (f, a) in angles.iter().enumerate() {
        let e = hs.face_edges(FaceId(f as u32));
        for k in 0..3 {
            // edge e[k] runs from corner k to k+1: opposite corner k+2
            kw[e[k].idx()] += 1.0 / a[(k + 2) % 3].tan();
        }
    }
    kw
}

/// The energy's edge terms: per source edge its endpoints, weight and transferred holonomy.
pub(super) fn energy_edges(hs: &HalfEdgeMesh, tr: &TransferredEdges, kw: &[f64]) -> Vec<Edge> {
    (0..hs.n_edges())
        .map(|e| {
            let [v, w] = hs.edge_vertices(crate::EdgeId(e as u32));
            let m = tr.holonomy[e];
            Edge { v: v.idx(), w: w.idx(), k: kw[e], m, minv: m.inverse() }
        })
        .collect()
}

/// The diffusion's gating checks (energy monotone, converged) and its `sweeps` measurement.
pub(super) fn diffusion_checks(report: &mut Report, d: &Diffusion, tolerance: f64) {
    let increase = d.energy.windows(2).map(|w| w[1] - w[0]).fold(0.0f64, f64::max);
    report.push_check(
        Check::at_most(
            "registration_energy_monotone",
            increase,
            0.0,
            format!("largest increase of E over {} sweeps (E: {:.6e} → {:.6e})", d.sweeps, d.energy[0], d.energy.last().copied().unwrap_or(0.0)),
        )
        .because("every sweep is accepted only if E does not increase (backtracking on E), so any increase is a bug"),
    );
    let last_disp = d.displacement.last().copied().unwrap_or(f64::INFINITY);
    report.push_check(
        Check::at_most(
            "registration_converged",
            if d.converged { 0.0 } else { 1.0 },
            0.0,
            format!("{} sweeps, last max displacement {last_disp:.3e} (tolerance {tolerance:.1e}){}", d.sweeps, d.stop.as_deref().map(|s| format!("; {s}")).unwrap_or_default()),
        )
        .because("the diffusion must reach the displacement tolerance within max_sweeps (a last Newton step that no line-search step can decrease E with converges only if every vertex's step is below the tolerance or the f64 resolution 1e3 ε/δ of its image)"),
    );
    if !d.stale_factor_iterations.is_empty() {
        report.measure(
            "diffusion_stale_factor_iterations",
            d.stale_factor_iterations.iter().copied().max().unwrap_or(0) as f64,
            format!(
                "largest number of conjugate-gradient iterations of a Newton solve preconditioned with the last factorization (real, or complex-linear in a closed diffusion) instead of a new one (per such sweep {:?}; at most {STALE_FACTOR_MAX_ITERATIONS} / {STALE_COMPLEX_MAX_ITERATIONS}, else factored)",
                d.stale_factor_iterations
            ),
        );
    }
    if !d.pcg_iterations.is_empty() {
        report.measure(
            "diffusion_pcg_iterations",
            d.pcg_iterations.iter().copied().max().unwrap_or(0) as f64,
            format!(
                "largest number of conjugate-gradient iterations of a Newton solve preconditioned with the complex-linear factor (per solve {:?}; to relative residual {:e} or an estimated step error below {:e} × max(tolerance, C·d²), else the real factorization)",
                d.pcg_iterations,
                pcg::PCG_TOLERANCE,
                pcg::PCG_ERROR_SHARE
            ),
        );
    }
    report.measure(
        "sweeps",
        d.sweeps as f64,
        format!(
            "per sweep: displacement {:?}, step {:?}, flips {:?}; {} numeric factorization(s), {} with a Levenberg shift; {} full step(s) taken untested (model change below the rounding of the edge-by-edge energy change); conjugate-gradient iterations per preconditioned solve {:?}, per solve preconditioned with the last factorization {:?}",
            d.displacement, d.step, d.flips, d.factorizations, d.shifts, d.unresolved_steps, d.pcg_iterations, d.stale_factor_iterations
        ),
    );
}

/// The resolution of an image near the unit circle, in units of `ε/δ` (`δ = 1 − |z|`): the
/// disk coordinates resolve a hyperbolic distance of only `~2ε/δ` there, and the gradient
/// built from them carries that noise, so a Newton step below `STEP_RESOLUTION·ε/δ` is not
/// resolved. The same `1e3` as the boundary-on-axis and locate checks.
pub(super) const STEP_RESOLUTION: f64 = 1e3;

/// `max_v |δ_v| / max(tol, STEP_RESOLUTION·ε/δ_v)` and the vertex attaining it: below 1, every
/// vertex's Newton step is within the tolerance or below the f64 resolution of its image.
fn step_resolution_ratio(f: &[C64], delta: &[C64], tol: f64) -> (f64, usize) {
    let mut worst = (0.0f64, 0usize);
    for (v, (z, d)) in f.iter().zip(delta).enumerate() {
        let res = tol.max(STEP_RESOLUTION * f64::EPSILON / (1.0 - z.abs()).max(f64::MIN_POSITIVE));
        let r = d.abs() / res;
        if !(r <= worst.0) {
            worst = (r, v);
        }
    }
    worst
}

/// A symbolic analysis prepared for a diffusion ([`diffuse_tied`] uses it only if it was built
/// for its pattern): of the real `2n × 2n` Newton matrix, or of its complex-linear part
/// ([`pcg`], a diffusion without constraints).
pub(in crate::registration) enum NewtonAnalysis {
    Real(SparseCholesky),
    Complex(pcg::ComplexNewton),
}

/// Outcome of the Gauss–Newton diffusion.
pub(super) struct Diffusion {
    pub(super) f: Vec<C64>,
    pub(super) energy: Vec<f64>,
    pub(super) displacement: Vec<f64>,
    pub(super) flips: Vec<usize>,
    pub(super) step: Vec<f64>,
    pub(super) sweeps: usize,
    pub(super) converged: bool,
    /// Sweeps whose Newton matrix needed a Levenberg shift.
    pub(super) shifts: usize,
    /// Seconds in assembly, numeric factorization + solve, and line search.
    pub(super) secs: [f64; 3],
    /// Seconds in the setup (pattern; symbolic analysis beside the first energy, flip count
    /// and assembly, which `secs[0]` then does not include), the numeric factorizations, the
    /// solves, and the flip counts after each sweep.
    pub(super) detail_secs: [f64; 4],
    /// Numeric factorizations (sweeps near the fixed point reuse the last one).
    pub(super) factorizations: usize,
    /// Full Newton steps taken untested because their model change was below the rounding of
    /// the edge-by-edge energy change ([`energy_change_resolution`]).
    pub(super) unresolved_steps: usize,
    /// How the last sweep ended when no step decreased E (the resolution test), if so.
    pub(super) stop: Option<String>,
    /// Whether a given symbolic analysis served (its pattern was this diffusion's).
    pub(super) prepared_analysis: bool,
    /// Per solve by preconditioned conjugate gradients ([`pcg`]), its iterations.
    pub(super) pcg_iterations: Vec<usize>,
    /// Per sweep that solved its new Newton matrix by conjugate gradients preconditioned with
    /// the last factorization instead of factoring it (real: [`STALE_FACTOR_BELOW`];
    /// complex-linear: [`STALE_COMPLEX_BELOW`]), its iterations.
    pub(super) stale_factor_iterations: Vec<usize>,
}

/// Below this last displacement (after a full step) the real path solves the new Newton
/// matrix by conjugate gradients preconditioned with the last real factorization instead of
/// factoring it: the Hessian has moved by about that much, so each iteration divides the
/// error by ~1/that (conte69 at 10 curves: the third matrix, 1.8e-2 after the second, in 3
/// iterations against a numeric factorization of about 7 triangular solves' time). From
/// [`REUSE_BELOW`] down the step reuses the factorization itself.
pub(super) const STALE_FACTOR_BELOW: f64 = 3e-2;

/// At most this many iterations preconditioned with a stale factorization (each costs one
/// pair of triangular solves and a product; a numeric factorization about 7 on conte69): more
/// would cost as much as factoring, which then follows.
pub(super) const STALE_FACTOR_MAX_ITERATIONS: usize = 4;

/// [`STALE_FACTOR_BELOW`] for the complex-linear preconditioner of the closed diffusion (36k
/// closed pair: its second matrix, 3.3e-2 after the first, in 7 iterations instead of a
/// factorization and 3 iterations; 144k: 6).
pub(super) const STALE_COMPLEX_BELOW: f64 = 5e-2;

/// [`STALE_FACTOR_MAX_ITERATIONS`] for the complex-linear preconditioner (a numeric
/// factorization of `C` costs about 6 iterations, and the fresh factor's solve 3 more).
pub(super) const STALE_COMPLEX_MAX_ITERATIONS: usize = 8;

/// Below this last displacement (after a full step) a sweep reuses the last factorization
/// (a modified Newton step) and assembles only the residual.
pub(super) const REUSE_BELOW: f64 = 1e-4;

/// The quadratic convergence constant `C` of the diffusion so far (`d_k ≈ C d_{k−1}²` over
/// its last pair of full steps, at most 1), else [`pcg::QUADRATIC_CONSTANT_DEFAULT`].
fn quadratic_constant(out: &Diffusion) -> f64 {
    let (d, t) = (&out.displacement, &out.step);
    let k = d.len();
    if k >= 2 && t[k - 1] == 1.0 && t[k - 2] == 1.0 && d[k - 2] > 0.0 {
        (d[k - 1] / (d[k - 2] * d[k - 2])).min(1.0)
    } else {
        pcg::QUADRATIC_CONSTANT_DEFAULT
    }
}

impl Diffusion {
    /// The diffusion's part timings in `report` (`diffusion_assembly`, `_factor_solve`,
    /// `_line_search`, and within them `_setup`, `_factor`, `_solve`, `_flips`).
    pub(super) fn push_timings(&self, report: &mut Report) {
        let names = ["diffusion_assembly", "diffusion_factor_solve", "diffusion_line_search"];
        let detail = ["diffusion_setup", "diffusion_factor", "diffusion_solve", "diffusion_flips"];
        for (name, secs) in names.into_iter().zip(self.secs).chain(detail.into_iter().zip(self.detail_secs)) {
            report.time(name, secs);
        }
    }
}

/// Per sliding landmark vertex (lines in order, interior vertices in order) its stationarity
/// along the landmark at the images `f`: `(forward, backward)` = the one-sided derivatives
/// `dE/dσ` on the target edges after and (at a target vertex) before `σ`, each divided by
/// `ℓ_L² Σk_L + ℓ_R² Σk_R` (the flat part of the second derivative in `σ`: a `σ`-step) and
/// multiplied by `(ℓ_L + ℓ_R)/2` (a hyperbolic length, the analogue of the mean-value
/// residual `|r_v|/Σk`): the figure `verify::registration::landmark_slide_check` bounds.
pub(super) fn landmark_stationarity(edges: &[Edge], f: &[C64], constraints: &[Slide], lines: &[LandmarkLine]) -> Result<Vec<(f64, Option<f64>)>, RegisterError> {
    let n = f.len();
    let mut want = vec![false; n];
    for ln in lines {
        for c in &ln.copies {
            want[c[0]] = true;
            want[c[1]] = true;
        }
    }
    let mut res = vec![C64::ZERO; n];
    let mut ksum = vec![0.0f64; n];
    for e in edges {
        if !(want[e.v] || want[e.w]) {
            continue;
        }
        let term = edge_term(e, f)?;
        res[e.v] += term.rv;
        res[e.w] += term.rw;
        ksum[e.v] += e.k;
        ksum[e.w] += e.k;
    }
    let mut out = Vec::new();
    for ln in lines {
        for i in 1..ln.sigma.len().saturating_sub(1) {
            let [l, r] = ln.copies[i];
            let u = [landmark_tangent(constraints, f, l), landmark_tangent(constraints, f, r)];
            let rr = [res[l], res[r]];
            let norm = |j: usize| {
                let [a, b] = ln.len[j];
                let h = a * a * ksum[l] + b * b * ksum[r];
                let h = if h > 0.0 { h } else { a * a * ksum[l].abs() + b * b * ksum[r].abs() };
                // dE/dσ / (ℓ² Σk) is a σ-step; × the mean side length, a hyperbolic length
                sigma_derivative(ln.len[j], u, rr) / h.max(f64::MIN_POSITIVE) * 0.5 * (a + b)
            };
            let s = ln.sigma[i];
            match ln.kink_at(s) {
                Some(k) => out.push((norm(k), Some(norm(k - 1)))),
                None => out.push((norm(ln.edge_of(s)), None)),
            }
        }
    }
    Ok(out)
}

/// The Riemannian Newton diffusion (module doc) with per-vertex constraints
/// (`constraints` empty: every vertex free; else one [`Slide`] per vertex), with the Newton
/// matrix's symbolic analysis (`None`: analysed at the first factorization) and its pattern
/// prepared beforehand ([`newton_analysis_with_pattern`]; used only if it was built for these
/// edges, else the first matrix is assembled from its triplets). The same iterates either way.
#[allow(clippy::too_many_arguments)]
pub(super) fn diffuse_prepared(
    src: &HalfEdgeMesh,
    tr: &TransferredEdges,
    edges: &[Edge],
    f0: Vec<C64>,
    tol: f64,
    max_sweeps: usize,
    constraints: &[Slide],
    analysis: Option<NewtonAnalysis>,
    prepared: Option<NewtonPattern>,
) -> Result<Diffusion, RegisterError> {
    diffuse_tied(src, tr, edges, f0, tol, max_sweeps, constraints, &mut [], analysis, prepared)
}

/// [`diffuse_prepared`] with sliding landmark lines ([`Slide::Landmark`], [`LandmarkLine`]:
/// their `σ` are updated in place). With lines, the Newton matrix couples each right copy's
/// edges to its left copy ([`masters`]), a different pattern than [`newton_analysis_with_pattern`]'s: a
/// given analysis or prepared pattern is then not used (the first factorization analyses the
/// tied pattern once).
#[allow(clippy::too_many_arguments)]
pub(super) fn diffuse_tied(
    src: &HalfEdgeMesh,
    tr: &TransferredEdges,
    edges: &[Edge],
    f0: Vec<C64>,
    tol: f64,
    max_sweeps: usize,
    constraints: &[Slide],
    lines: &mut [LandmarkLine],
    analysis: Option<NewtonAnalysis>,
    prepared: Option<NewtonPattern>,
) -> Result<Diffusion, RegisterError> {
    let n = f0.len();
    let mut f = f0;
    let master: Vec<usize> = if lines.is_empty() { Vec::new() } else { masters(constraints, lines) };
    let ends = |i: usize| if master.is_empty() { (edges[i].v, edges[i].w) } else { (master[edges[i].v], master[edges[i].w]) };
    // the pattern: prepared (closed pipeline), else built from the (master-mapped) end points
    // directly; every Newton matrix is filled into it (the triplet assembly's bits,
    // `pattern_fill_matches_the_triplet_assembly`) and factored by value
    // ([`SparseCholesky::factor_values`]: symmetric by construction). Without a pattern (an
    // index beyond u32) the matrices go through the triplets.
    let t_an = Instant::now();
    // a prepared pattern serves only these (master-mapped) ends; the analysis only its pattern
    let pattern: Option<NewtonPattern> = match prepared.filter(|p| p.serves(n, ends, edges.len())) {
        Some(p) => Some(p),
        None => NewtonPattern::from_ends(n, ends, edges.len()),
    };
    let inc = Incidence::new(n, edges);
    // without constraints (the closed pipeline) the systems are solved by conjugate gradients
    // preconditioned with their complex-linear part ([`pcg`]); the real factorization serves
    // only a sweep where that fails (analysed then)
    let complex = constraints.is_empty() && lines.is_empty();
    // a given analysis serves only its own pattern (the complex one: a closed diffusion's)
    let (analysis, cx_given) = match analysis {
        Some(NewtonAnalysis::Real(c)) => (Some(c).filter(|c| pattern.as_ref().is_none_or(|p| c.has_pattern(&p.col_ptr, &p.row_idx))), None),
        Some(NewtonAnalysis::Complex(c)) => (None, Some(c).filter(|c| complex && pattern.as_ref().is_some_and(|p| c.serves(p)))),
        None => (None, None),
    };
    let prepared_analysis = analysis.is_some() || cx_given.is_some();
    // the symbolic analysis (connectivity only) beside the first energy, flip count and
    // assembly (the first sweep never reuses a factorization)
    let mut diag = vec![[0.0; 3]; n];
    let mut vals = vec![[0.0; 4]; edges.len()];
    let mut rhs = vec![0.0; 2 * n];
    let (solvers, ((e0, rho0), flips0, first)) = rayon::join(
        || -> Result<(Option<SparseCholesky>, Option<pcg::ComplexNewton>), RegisterError> {
            if let Some(c) = cx_given {
                return Ok((analysis, Some(c)));
            }
            if complex {
                if let Some(Ok(c)) = pattern.as_ref().and_then(pcg::ComplexNewton::new) {
                    return Ok((analysis, Some(c)));
                }
            }
            match analysis {
                Some(c) => Ok((Some(c), None)),
                None => analyze_newton_pattern(pattern.as_ref(), n, ends, edges.len()).map(|c| (Some(c), None)),
            }
        },
        || {
            let first = if max_sweeps > 0 {
                assemble_system(edges, &inc, &f, &mut vals, &mut diag, &mut rhs).map(|()| constrain_system(constraints, lines, &f, edges, &mut vals, &mut diag, &mut rhs))
            } else {
                Ok(())
            };
            let rho0 = edge_distances(edges, &f);
            ((energy_of_distances(edges, &rho0), rho0), count_flips(src, tr, &f), first)
        },
    );
    // the assembly's error first (as when it ran before the analysis)
    first?;
    let (mut chol_slot, mut cx) = solvers?;
    // which factorization is current: the complex preconditioner's (`true`) or the real one's
    let mut complex_current = false;
    // factor the Newton matrix of `blocks`, `diag`: Ok(Err(_)) when it is not positive definite
    let factor = |c: &mut SparseCholesky, blocks: &[[f64; 4]], diag: &[[f64; 3]]| -> Result<Result<(), crate::linalg::LinalgError>, RegisterError> {
        match pattern.as_ref().and_then(|p| p.fill_values(blocks, diag)) {
            Some(val) => Ok(c.factor_values(val)),
            // no pattern, or a non-finite value (whose error the triplets name)
            None => Ok(c.factor(&newton_matrix(n, ends, blocks, diag)?)),
        }
    };
    let mut e_cur = e0;
    let mut out = Diffusion {
        f: vec![],
        energy: vec![e_cur],
        displacement: vec![],
        flips: vec![flips0],
        step: vec![],
        sweeps: 0,
        converged: false,
        shifts: 0,
        secs: [0.0; 3],
        detail_secs: [t_an.elapsed().as_secs_f64(), 0.0, 0.0, 0.0],
        factorizations: 0,
        stop: None,
        unresolved_steps: 0,
        prepared_analysis,
        pcg_iterations: Vec::new(),
        stale_factor_iterations: Vec::new(),
    };
    // the lengths at the current images when known (the first sweep's from the first energy)
    let mut rho_next: Option<Vec<f64>> = Some(rho0);
    // the flip count of the accepted images, counted beside the next numeric factorization
    let mut flips_pending = false;
    for sweep in 0..max_sweeps {
        let ta = Instant::now();
        // near the fixed point (last step full, displacement < 1e-4) the Hessian barely
        // changes: reuse the last factorization (a modified Newton step, still a descent
        // direction for the line search) and assemble the residual only; otherwise assemble
        // and factor
        // (a chord step from below 3e-2 was tried: conte69 10 curves 2 factorizations and 6
        // sweeps instead of 3 and 5, but at 20 curves the chord steps stalled — 6.5e-3, then
        // 4.5e-2 — and took 9 sweeps with 4 factorizations; so it stays at 1e-4). Between
        // 1e-4 and 3e-2 the real path instead solves the *new* matrix by conjugate gradients
        // preconditioned with the last factorization (the exact Newton step to the accuracy
        // the iteration needs, not a chord step), factoring only when they are slow
        let factored = if complex_current { cx.as_ref().is_some_and(|c| c.is_factored()) } else { chol_slot.as_ref().is_some_and(|c| c.is_factored()) };
        let last_full = out.step.last().is_some_and(|&t| t == 1.0);
        let reuse = factored && last_full && out.displacement.last().is_some_and(|&d| d < REUSE_BELOW);
        // near the fixed point: the new matrix by conjugate gradients preconditioned with the
        // current (last) factorization, complex-linear or real
        let stale_below = if complex_current { STALE_COMPLEX_BELOW } else { STALE_FACTOR_BELOW };
        let stale = factored && !reuse && last_full && out.displacement.last().is_some_and(|&d| d < stale_below);
        let stop = pcg::PcgStop { tolerance: tol, quadratic: quadratic_constant(&out), give_up_when_slow: false };
        let stale_stop = pcg::PcgStop { give_up_when_slow: true, ..stop };
        if sweep == 0 {
            // assembled beside the analysis
        } else if reuse {
            assemble_rhs(edges, &inc, &f, &mut rhs)?;
            constrain_rhs(constraints, lines, &f, &mut rhs);
        } else {
            assemble_system(edges, &inc, &f, &mut vals, &mut diag, &mut rhs)?;
            constrain_system(constraints, lines, &f, edges, &mut vals, &mut diag, &mut rhs);
        }
        out.secs[0] += ta.elapsed().as_secs_f64();
        let tf = Instant::now();
        // the real factorization of the current (vals, diag), analysed on first use
        let real_factor = |slot: &mut Option<SparseCholesky>, flips_pending: &mut bool, out: &mut Diffusion| -> Result<(), RegisterError> {
            let c = match slot {
                Some(c) => c,
                None => slot.insert(analyze_newton_pattern(pattern.as_ref(), n, ends, edges.len())?),
            };
            let (first_try, flips) = rayon::join(|| factor(c, &vals, &diag), || flips_pending.then(|| count_flips(src, tr, &f)));
            if let Some(k) = flips {
                out.flips.push(k);
                *flips_pending = false;
            }
            if first_try?.is_err() {
                // not positive definite (negative weights far from the minimum): Levenberg shift
                // μ·I, μ from 1e-6 to 1e2 × the mean diagonal, until it factors
                let mean_d = diag.iter().map(|d| d[0] + d[2]).sum::<f64>() / (2 * n).max(1) as f64;
                let mut mu = 1e-6 * mean_d;
                let mut ok = false;
                while mu <= 1e2 * mean_d {
                    let shifted: Vec<[f64; 3]> = diag.iter().map(|d| [d[0] + mu, d[1], d[2] + mu]).collect();
                    if factor(c, &vals, &shifted)?.is_ok() {
                        ok = true;
                        out.shifts += 1;
                        break;
                    }
                    mu *= 10.0;
                }
                if !ok {
                    return Err(RegisterError::stage(
                        "diffusion: Cholesky",
                        crate::linalg::LinalgError::Solver("the Newton matrix does not factor even with a shift of 100 × its mean diagonal".into()),
                    ));
                }
            }
            Ok(())
        };
        let mut x = None;
        let t_stale = Instant::now();
        if let (true, Some((p, val))) = (stale, pattern.as_ref().and_then(|p| p.fill_values(&vals, &diag).map(|v| (p, v)))) {
            // the new matrix `val`, preconditioned with the last factorization: the complex-
            // linear one (closed diffusion) or the real one
            let solve = || match (complex_current, cx.as_ref(), chol_slot.as_ref()) {
                (true, Some(c), _) => c.solve_other(&val, &rhs, STALE_COMPLEX_MAX_ITERATIONS, &stale_stop),
                (false, _, Some(c)) => pcg::conjugate_gradients(
                    |x, y| pcg::apply_symmetric(&p.col_ptr, &p.row_idx, &val, x, y),
                    |r, z| {
                        z.copy_from_slice(r);
                        c.solve_block_in_place(z, 1)
                    },
                    &rhs,
                    STALE_FACTOR_MAX_ITERATIONS,
                    &stale_stop,
                ),
                _ => Ok(None),
            };
            let (solved, flips) = rayon::join(solve, || flips_pending.then(|| count_flips(src, tr, &f)));
            if let Some(k) = flips {
                out.flips.push(k);
                flips_pending = false;
            }
            if let Some(s) = solved.map_err(|e| RegisterError::stage("diffusion: solve preconditioned with the last factorization", e))? {
                out.stale_factor_iterations.push(s.iterations);
                x = Some(s.x);
            }
        }
        let stale_secs = t_stale.elapsed().as_secs_f64();
        out.detail_secs[2] += stale_secs;
        if !reuse && x.is_none() {
            out.factorizations += 1;
            complex_current = false;
            if let Some(c) = cx.as_mut() {
                if let Some(val) = pattern.as_ref().and_then(|p| p.fill_values(&vals, &diag)) {
                    let (done, flips) = rayon::join(|| c.factor(val), || flips_pending.then(|| count_flips(src, tr, &f)));
                    if let Some(k) = flips {
                        out.flips.push(k);
                        flips_pending = false;
                    }
                    complex_current = done.is_ok();
                }
            }
            if !complex_current {
                real_factor(&mut chol_slot, &mut flips_pending, &mut out)?;
            }
        }
        out.detail_secs[1] += tf.elapsed().as_secs_f64() - stale_secs;
        if flips_pending {
            let tc = Instant::now();
            out.flips.push(count_flips(src, tr, &f));
            flips_pending = false;
            out.detail_secs[3] += tc.elapsed().as_secs_f64();
        }
        let ts = Instant::now();
        if complex_current && x.is_none() {
            if let Some(c) = cx.as_ref() {
                match c.solve(&rhs, &stop).map_err(|e| RegisterError::stage("diffusion: preconditioned solve", e))? {
                    Some(s) => {
                        out.pcg_iterations.push(s.iterations);
                        x = Some(s.x);
                    }
                    None => {
                        // not positive definite or too slow: the real factorization of the
                        // same matrix (the last factored (vals, diag): a reused sweep did not
                        // reassemble them)
                        complex_current = false;
                        out.factorizations += 1;
                        real_factor(&mut chol_slot, &mut flips_pending, &mut out)?;
                    }
                }
            }
        }
        let x = match x {
            Some(x) => x,
            None => {
                let c = chol_slot.as_ref().ok_or_else(|| RegisterError::stage("diffusion: solve", crate::linalg::LinalgError::Solver("no factorization".into())))?;
                c.solve(&rhs).map_err(|e| RegisterError::stage("diffusion: solve", e))?.x
            }
        };
        let mut delta: Vec<C64> = (0..n).map(|v| C64::new(x[2 * v], x[2 * v + 1])).collect();
        // a reused factorization was projected with the tangents of an earlier sweep: project
        // the step on the current allowed directions (a fixed image stays, a sliding one moves
        // along its axis exactly)
        project_step(constraints, lines, &f, &mut delta);
        let dmax = delta.iter().map(|d| d.abs()).fold(0.0f64, f64::max);
        out.secs[1] += tf.elapsed().as_secs_f64();
        out.detail_secs[2] += ts.elapsed().as_secs_f64();
        let tl = Instant::now();
        // backtracking on E, a step accepted by the sign of its energy change summed edge by
        // edge ([`energy_change`]; the record E stays monotone: E_prev + ΔE with ΔE ≤ 0)
        let mut t = 1.0;
        let mut accepted = None;
        // the lengths at f: kept from the energy change that accepted f, else computed
        let rho_old = rho_next.take().unwrap_or_else(|| edge_distances(edges, &f));
        // the model's first-order change −g·δ = −rhs·δ against the rounding bound of the
        // edge-by-edge change: below it no evaluation of E can tell the sign of a decrease
        // (at a 1e-9 Newton step near the fixed point the decrease is ~1e-18), and the full
        // Newton step of the (positive definite) model is taken untested (module doc)
        let lin: f64 = (0..n).map(|v| rhs[2 * v] * delta[v].re + rhs[2 * v + 1] * delta[v].im).sum();
        // (sliding landmark copies: their exact images on the landmark and the trial σ)
        let mut trial_sigma = None;
        if lin > 0.0 && lin < energy_change_resolution(edges, &rho_old) {
            let mut g: Vec<C64> = {
                use rayon::prelude::*;
                (0..n).into_par_iter().map(|v| from_origin(f[v], exp0(delta[v]))).collect()
            };
            trial_sigma = tie_trial(constraints, lines, &f, &delta, 1.0, &mut g);
            if trial_sigma.is_some() && g.iter().all(|z| z.norm_sqr() < 1.0) {
                out.unresolved_steps += 1;
                accepted = Some((g, e_cur));
            }
        }
        for _ in 0..40 {
            if accepted.is_some() {
                break;
            }
            let mut g: Vec<C64> = {
                use rayon::prelude::*;
                (0..n).into_par_iter().map(|v| from_origin(f[v], exp0(delta[v].scale(t)))).collect()
            };
            trial_sigma = tie_trial(constraints, lines, &f, &delta, t, &mut g);
            if trial_sigma.is_some() && g.iter().all(|z| z.norm_sqr() < 1.0) {
                let (de, rho_g) = energy_change_and_distances(edges, &rho_old, &g);
                if de <= 0.0 {
                    accepted = Some((g, e_cur + de));
                    rho_next = Some(rho_g);
                    break;
                }
            }
            if t * dmax < tol {
                // a step below the tolerance that does not decrease E: E's change is its
                // rounding (the fixed point is reached); halving further (up to 40 energy
                // evaluations) would only move the images by less than the tolerance
                break;
            }
            t *= 0.5;
        }
        out.sweeps += 1;
        out.secs[2] += tl.elapsed().as_secs_f64();
        match accepted {
            Some((g, e_new)) => {
                f = g;
                for (ln, sig) in lines.iter_mut().zip(trial_sigma.unwrap_or_default()) {
                    ln.sigma = sig;
                }
                e_cur = e_new;
                out.energy.push(e_cur);
                out.displacement.push(t * dmax);
                out.step.push(t);
                log::info!("diffusion ({n} vertices): sweep {}, max displacement {:.2e}, energy {e_cur:.6e}", out.sweeps, t * dmax);
                flips_pending = true;
                if t * dmax < tol {
                    out.converged = true;
                    break;
                }
            }
            None => {
                // no step decreases E visibly (at the rounding floor of the energy): the images
                // stay; converged when the full Newton step itself is below the tolerance (the
                // fixed point is within it). The record's last displacement is that step's, so
                // the check names it (it used to read 0 and accept any step below 1e-7).
                out.energy.push(e_cur);
                out.displacement.push(dmax);
                log::info!("diffusion ({n} vertices): sweep {}, no step decreases E (Newton step {dmax:.2e})", out.sweeps);
                out.step.push(0.0);
                out.flips.push(*out.flips.last().unwrap_or(&0));
                let (ratio, at) = step_resolution_ratio(&f, &delta, tol);
                out.converged = ratio < 1.0;
                out.stop = Some(format!(
                    "no step of the last Newton direction decreases E (edge by edge); its largest step / max(tolerance, {STEP_RESOLUTION:e} ε/δ_v) = {ratio:.3e} at vertex {at} (δ_v = {:.3e})",
                    1.0 - f.get(at).map(|z| z.abs()).unwrap_or(0.0)
                ));
                break;
            }
        }
    }
    if flips_pending {
        let tc = Instant::now();
        out.flips.push(count_flips(src, tr, &f));
        out.detail_secs[3] += tc.elapsed().as_secs_f64();
    }
    out.f = f;
    Ok(out)
}


#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// The source face of the landmarked face.off pair at 259k vertices (face 42047, sides near
    /// 2e-8 beside a slit tip): its hyperbolic area is ~2e-16, where `π − Σθ` reads exactly 0
    /// (planted below). The L'Huilier area must be positive and agree with Heron's Euclidean
    /// area of the same sides (hyperbolic and Euclidean areas differ by O(area · l²) at this
    /// size), and on a unit-size face it must agree with the angle defect.
    #[test]
    fn hyperbolic_face_areas_of_tiny_faces_are_positive() {
        let mesh = HalfEdgeMesh::from_triangles(3, &[[0, 1, 2]]).unwrap();
        let edge_of = |a: u32, b: u32| {
            (0..mesh.n_edges()).find(|&e| {
                let [v, w] = mesh.edge_vertices(crate::EdgeId(e as u32));
                (v.idx() as u32, w.idx() as u32) == (a, b) || (w.idx() as u32, v.idx() as u32) == (a, b)
            })
        };
        let faces = |l: [f64; 3]| {
            // l[k] is opposite corner k: corner 0 faces edge 1-2, and so on
            let mut lens = vec![0.0; 3];
            lens[edge_of(1, 2).unwrap()] = l[0];
            lens[edge_of(2, 0).unwrap()] = l[1];
            lens[edge_of(0, 1).unwrap()] = l[2];
            hyperbolic_faces(&mesh, &EdgeLengths::new(&mesh, lens).unwrap()).unwrap()
        };
        let tiny = [1.8757655573129833e-8, 3.0921672702444064e-8, 2.3943575677878356e-8];
        let (angles, areas) = faces(tiny);
        let defect = PI - angles[0][0] - angles[0][1] - angles[0][2];
        assert!(!(defect > 0.0), "planted: the angle defect of this face cancels to {defect:e}");
        let heron = crate::hyperbolic::cosine_law::triangle_area(Geometry::Euclidean, tiny).unwrap();
        assert!(areas[0] > 0.0 && ((areas[0] - heron) / heron).abs() < 1e-9, "area {:e} against Heron {heron:e}", areas[0]);
        let (angles, areas) = faces([0.9, 1.1, 1.3]);
        let defect = PI - angles[0][0] - angles[0][1] - angles[0][2];
        assert!((areas[0] - defect).abs() < 1e-14, "area {} against the defect {defect}", areas[0]);
    }

    /// A deterministic xorshift64 stream of uniforms in [0, 1) (53-bit) from `seed`.
    pub(super) fn uniform(mut state: u64) -> impl FnMut() -> f64 {
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        }
    }


    /// Random edges between `n` points (some with a holonomy, a quarter with negative weights)
    /// for the assembly tests.
    pub(super) fn random_system(seed: u64, n: usize, m: usize) -> (Vec<C64>, Vec<Edge>) {
        let mut rnd = uniform(seed);
        let f: Vec<C64> = (0..n)
            .map(|_| {
                let (r, a) = (0.9 * rnd().sqrt(), 2.0 * PI * rnd());
                C64::new(r * a.cos(), r * a.sin())
            })
            .collect();
        let edges = (0..m)
            .map(|i| {
                let v = (rnd() * n as f64) as usize % n;
                let w = (v + 1 + (rnd() * (n - 1) as f64) as usize) % n;
                let k = if i % 4 == 0 { -0.3 * rnd() } else { rnd() };
                let m = if i % 3 == 0 { Mobius::disk_automorphism(rnd(), C64::new(0.3 * rnd(), 0.2 * rnd())).unwrap() } else { Mobius::IDENTITY };
                Edge { v, w, k, m, minv: m.inverse() }
            })
            .collect();
        (f, edges)
    }

    /// A hyperbolic translation of length `L` (entries `cosh(L/2)`, `sinh(L/2)` ≈ 2.2e4, as
    /// conte69's largest transferred holonomy) and a point `z` at `δ = 1 − |z|` from the circle
    /// where `|K'| = 1` (`cos θ = −tanh(L/2)`), so `K(z)` is as near the circle and `s z + c`
    /// is ≈ 1 from entries ≈ 2.2e4: the cancellation of the diffusion's edge terms. The stored
    /// inverse `[c, −s; −s, c]` is the exact inverse map of the stored entries, so a round trip
    /// must return `z` up to the rounding of the two applications only.
    fn round_trip(apply: fn(&Mobius, C64) -> C64, delta: f64) -> f64 {
        let half = (2.2e4f64).ln() + std::f64::consts::LN_2;
        let (c, s) = (half.cosh(), half.sinh());
        let k = Mobius::new(C64::new(c, 0.0), C64::new(s, 0.0), C64::new(s, 0.0), C64::new(c, 0.0)).unwrap();
        let kinv = Mobius::new(C64::new(c, 0.0), C64::new(-s, 0.0), C64::new(-s, 0.0), C64::new(c, 0.0)).unwrap();
        let theta = (-(s / c)).acos();
        let mut worst = 0.0f64;
        for j in 0..64 {
            // a few points around the |K'| = 1 direction, all at distance δ from the circle
            let th = theta + (j as f64 - 32.0) * 1e-6;
            let z = C64::new(th.cos(), th.sin()).scale(1.0 - delta);
            let w = apply(&k, z);
            assert!((1.0 - w.abs()) > 0.1 * delta && (1.0 - w.abs()) < 10.0 * delta, "K(z) is not near the circle: {}", 1.0 - w.abs());
            worst = worst.max(dist(z, apply(&kinv, w)));
        }
        worst
    }

    #[test]
    fn compensated_application_reaches_the_coordinate_resolution() {
        let delta = 1e-4;
        // two applications, each rounded once in the division and once per coordinate:
        // a few ε relative in the disk coordinates, i.e. a hyperbolic ε/δ each; 64 ε/δ is
        // that with a wide margin and still 1e-10, far below the diffusion's tolerance 1e-9
        let bound = 64.0 * f64::EPSILON / delta;
        let good = round_trip(apply_compensated, delta);
        assert!(good <= bound, "compensated round trip {good:.3e} > {bound:.3e}");
        // planted defect: the plain f64 formula (the diffusion's edge terms before) loses
        // ε·|entry| in s z + c, a hyperbolic ε·|entry|/δ ≈ 5e-8: it fails the same bound
        let plain = round_trip(|m, z| m.apply_c64(z), delta);
        assert!(plain > bound, "plain round trip {plain:.3e} unexpectedly within {bound:.3e}");
        eprintln!("round trip at δ = {delta:e}: compensated {good:.3e}, plain {plain:.3e}, bound {bound:.3e}");
    }

    /// Lead (a) of issue 12: a step whose energy change is below the rounding of the total.
    /// 2000 edges (a quarter with negative weights, some with a holonomy) between 300 points
    /// spread over the disk give `E` ≈ 1e3, whose ulp is 1.1e-13; moving one vertex by 1e-13
    /// along its negative gradient changes `E` by ≈ −1e-13·|∇_v E| (first order; the second
    /// order is ~1e-26). [`energy_change`] must match that prediction to 1 %, while the
    /// difference of the two totals (the former acceptance test, the planted defect) is off by
    /// more than that: it can only take multiples of the total's rounding.
    #[test]
    fn per_edge_energy_change_resolves_what_the_totals_cannot() {
        let n = 300;
        let (f, edges) = random_system(0x2545_f491_4f6c_dd1du64, n, 2000);
        let e0 = energy(&edges, &f);
        assert!(e0 > 500.0, "E = {e0}");
        // the diffusion's first energy, from the lengths: the same bits
        assert_eq!(energy_of_distances(&edges, &edge_distances(&edges, &f)).to_bits(), e0.to_bits());
        // gradient at the most connected vertex: −Σ k log (the edge term's residuals)
        let v0 = (0..n).max_by_key(|&v| edges.iter().filter(|e| e.v == v || e.w == v).count()).unwrap();
        let mut r = C64::ZERO;
        for e in &edges {
            let t = edge_term(e, &f).unwrap();
            if e.v == v0 {
                r = r + t.rv;
            }
            if e.w == v0 {
                r = r + t.rw;
            }
        }
        // the step along r (= −∇E in the chart at f(v0)), length h
        let h = 1e-13;
        let step = r.scale(h / r.abs());
        let mut g = f.clone();
        g[v0] = from_origin(f[v0], exp0(step));
        let predicted = -h * r.abs();
        let de = energy_change(&edges, &edge_distances(&edges, &f), &g);
        // the lengths it returns are the next sweep's `rho_old`: the bits of edge_distances
        let (de2, rho_g) = energy_change_and_distances(&edges, &edge_distances(&edges, &f), &g);
        assert_eq!(de2.to_bits(), de.to_bits());
        assert!(rho_g.iter().map(|x| x.to_bits()).eq(edge_distances(&edges, &g).iter().map(|x| x.to_bits())));
        let totals = energy(&edges, &g) - e0;
        eprintln!("E {e0:.6e}: predicted {predicted:.6e}, per edge {de:.6e}, totals {totals:.6e}");
        assert!((de - predicted).abs() <= 0.01 * predicted.abs(), "per-edge change {de:e} vs first order {predicted:e}");
        assert!((totals - predicted).abs() > 0.01 * predicted.abs(), "the totals resolved it: {totals:e} vs {predicted:e}");
    }

}
