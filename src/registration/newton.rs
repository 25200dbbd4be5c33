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
use crate::hyperbolic::cosine_law::{angles_from_lengths, Geometry};
use crate::hyperbolic::poincare::{exp0, log0, to_klein};
use crate::hyperbolic::{Mobius, C64};
use crate::linalg::{SparseCholesky, Triplets};
use crate::metric::EdgeLengths;
use crate::report::{Check, Report};
use crate::{FaceId, HalfEdgeMesh};
// the constraints (boundary and landmark sliding) live in [`super::slide`]
pub(super) use super::slide::{axis_tangent, constrain_rhs, constrain_system, masters, project_step, project_to_axis, tie_trial, LandmarkLine, Slide};
use super::slide::{landmark_tangent, sigma_derivative};
use std::f64::consts::PI;
use std::time::Instant;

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
pub(super) fn hyperbolic_faces(mesh: &HalfEdgeMesh, lengths: &EdgeLengths) -> Result<(Vec<[f64; 3]>, Vec<f64>), String> {
    let mut angles = Vec::with_capacity(mesh.n_faces());
    let mut areas = Vec::with_capacity(mesh.n_faces());
    for f in 0..mesh.n_faces() {
        let e = mesh.face_edges(FaceId(f as u32));
        let l = [lengths.get(e[1]), lengths.get(e[2]), lengths.get(e[0])];
        let a = angles_from_lengths(Geometry::Hyperbolic, l).map_err(|err| format!("face {f}: {err}"))?;
        areas.push(PI - a[0] - a[1] - a[2]);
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
    report.measure(
        "sweeps",
        d.sweeps as f64,
        format!(
            "per sweep: displacement {:?}, step {:?}, flips {:?}; {} numeric factorization(s), {} with a Levenberg shift; {} full step(s) taken untested (model change below the rounding of the edge-by-edge energy change)",
            d.displacement, d.step, d.flips, d.factorizations, d.shifts, d.unresolved_steps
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
        res[e.v] = res[e.v] + term.rv;
        res[e.w] = res[e.w] + term.rw;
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

/// Edge `e`'s image `q = K f(w)` and the logs `(l_v, l_w)` of each end's image towards the
/// other's, in the charts at `f(v)` and `f(w)` (the residual part of [`edge_term`]).
#[inline]
fn edge_logs(e: &Edge, f: &[C64]) -> Result<(C64, C64, C64), RegisterError> {
    let (fv, fw) = (f[e.v], f[e.w]);
    // compensated: the plain formula's rounding floor is far above the tolerance when the
    // holonomy is large ([`apply_compensated`])
    let q = apply_compensated(&e.m, fw);
    let qw = apply_compensated(&e.minv, fv);
    let lv = log0(to_origin(fv, q)).map_err(|err| RegisterError::Unsupported { method: "hyperbolic", detail: format!("edge {}–{}: image left the disk: {err}", e.v, e.w) })?;
    let lw = log0(to_origin(fw, qw)).map_err(|err| RegisterError::Unsupported { method: "hyperbolic", detail: format!("edge {}–{}: image left the disk: {err}", e.v, e.w) })?;
    Ok((q, lv, lw))
}

/// Only the two residuals `(k l_v, k l_w)` of [`edge_term`] (the same bits): what a sweep that
/// reuses the last factorization needs.
#[inline]
fn edge_residuals(e: &Edge, f: &[C64]) -> Result<(C64, C64), RegisterError> {
    let (_, lv, lw) = edge_logs(e, f)?;
    Ok((C64::new(e.k * lv.re, e.k * lv.im), C64::new(e.k * lw.re, e.k * lw.im)))
}

/// The Newton-system terms of edge `e` at the images `f` (see [`diffuse_tied`]).
fn edge_term(e: &Edge, f: &[C64]) -> Result<EdgeTerm, RegisterError> {
    let (fv, fw) = (f[e.v], f[e.w]);
    let (q, lv, lw) = edge_logs(e, f)?;
    // P_vw = arg of (T_v ∘ K ∘ T_w⁻¹)'(0) = det K / (c f_w + d)² / (1 − f̄_v q)²
    let [_, _, c, d] = e.m.entries();
    let den1 = c * fw + d;
    let den2 = C64::ONE - fv.conj() * q;
    let p = (e.m.det() / (den1 * den1 * den2 * den2)).unit();
    // Hessian of ½ k ρ²(x, y), x = δ_v, y = P δ_w (frame at f(v)): with u the unit
    // direction of the geodesic and n = i u, in curvature −1
    //   |x − y|² + (c1 − 1)((n·x)² + (n·y)²) − 2 (c2 − 1)(n·x)(n·y),
    //   c1 = ρ coth ρ, c2 = ρ / sinh ρ   (Jacobi fields; the flat limit is |x − y|²).
    let dd = lv.abs();
    let (c1m, c2m, nv) = if dd > 1e-300 {
        let u = lv.scale(1.0 / dd);
        let c1m = if dd < 1e-4 { dd * dd / 3.0 } else { dd / dd.tanh() - 1.0 };
        let c2m = if dd < 1e-4 { -dd * dd / 6.0 } else { dd / dd.sinh() - 1.0 };
        (c1m, c2m, C64::new(-u.im, u.re))
    } else {
        (0.0, 0.0, C64::ZERO)
    };
    let nw = p.conj() * nv;
    let k = e.k;
    // off-diagonal block: −k P (as a real 2×2) − k (c2 − 1) n n_wᵀ
    let block = [
        -k * p.re - k * c2m * nv.re * nw.re,
        k * p.im - k * c2m * nv.re * nw.im,
        -k * p.im - k * c2m * nv.im * nw.re,
        -k * p.re - k * c2m * nv.im * nw.im,
    ];
    Ok(EdgeTerm { block, nv, nw, c1k: k * c1m, rv: C64::new(e.k * lv.re, e.k * lv.im), rw: C64::new(e.k * lw.re, e.k * lw.im) })
}

/// The four (row, column) entries of vertex `v`'s 2×2 diagonal block of the Newton matrix.
fn diagonal_block(v: usize) -> [(usize, usize); 4] {
    [(2 * v, 2 * v), (2 * v, 2 * v + 1), (2 * v + 1, 2 * v), (2 * v + 1, 2 * v + 1)]
}

/// The eight (row, column) entries of the two off-diagonal 2×2 blocks of the edge `v–w`.
fn edge_blocks(v: usize, w: usize) -> [(usize, usize); 8] {
    [(2 * v, 2 * w), (2 * v, 2 * w + 1), (2 * v + 1, 2 * w), (2 * v + 1, 2 * w + 1), (2 * w, 2 * v), (2 * w, 2 * v + 1), (2 * w + 1, 2 * v), (2 * w + 1, 2 * v + 1)]
}

/// The Newton matrix of the diffusion (`2n × 2n`, real): per vertex its symmetric 2×2
/// diagonal block `diag[v] = [d00, d01, d11]`, per edge `i` with end points `ends(i) = (v, w)`
/// the row-major 2×2 block `blocks[i]` at `(v, w)` and its transpose at `(w, v)`. The pattern
/// depends only on `n` and the end points (so one symbolic analysis serves every sweep).
pub(super) fn newton_matrix(
    n: usize,
    ends: impl Fn(usize) -> (usize, usize),
    blocks: &[[f64; 4]],
    diag: &[[f64; 3]],
) -> Result<faer::sparse::SparseColMat<usize, f64>, RegisterError> {
    let mut t = Triplets::with_capacity(2 * n, 2 * n, 4 * n + 8 * blocks.len());
    for (v, d) in diag.iter().enumerate() {
        t.push(2 * v, 2 * v, d[0]);
        t.push(2 * v, 2 * v + 1, d[1]);
        t.push(2 * v + 1, 2 * v, d[1]);
        t.push(2 * v + 1, 2 * v + 1, d[2]);
    }
    for (i, b) in blocks.iter().enumerate() {
        // the real 2×2 block B of (v, w) (row-major b), and Bᵀ at (w, v)
        let (v, w) = ends(i);
        t.push(2 * v, 2 * w, b[0]);
        t.push(2 * v, 2 * w + 1, b[1]);
        t.push(2 * v + 1, 2 * w, b[2]);
        t.push(2 * v + 1, 2 * w + 1, b[3]);
        t.push(2 * w, 2 * v, b[0]);
        t.push(2 * w, 2 * v + 1, b[2]);
        t.push(2 * w + 1, 2 * v, b[1]);
        t.push(2 * w + 1, 2 * v + 1, b[3]);
    }
    t.to_csc().map_err(|e| RegisterError::stage("diffusion matrix", e))
}

/// The compressed pattern of [`newton_matrix`] with, per triplet in its push order (the
/// four diagonal-block entries of each vertex, then the eight entries of each edge's two
/// blocks), the position of its value: refilling the values gives the matrix `to_csc` would
/// build from the same triplets, bit for bit (the first triplet at a position is stored, later
/// ones added in push order), without sorting a million triplets at every factorization.
pub(super) struct NewtonPattern {
    n: usize,
    /// The end points of each edge block, in push order (the pattern serves only these).
    ends: Vec<(u32, u32)>,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// Value position of each triplet, in push order.
    pos: Vec<u32>,
    /// Whether the triplet is the first (in push order) at its position.
    first: Vec<bool>,
}

impl NewtonPattern {
    fn new(a: &faer::sparse::SparseColMat<usize, f64>, n: usize, ends: impl Fn(usize) -> (usize, usize), n_edges: usize) -> Option<NewtonPattern> {
        let (col_ptr, row_idx, _) = crate::linalg::sparse::compressed_parts(a);
        let nnz = row_idx.len();
        let mut pos = Vec::with_capacity(4 * n + 8 * n_edges);
        let mut find = |i: usize, j: usize| -> Option<()> {
            let s = row_idx.get(col_ptr[j]..col_ptr[j + 1])?;
            let k = s.binary_search(&i).ok()?;
            pos.push(u32::try_from(col_ptr[j] + k).ok()?);
            Some(())
        };
        for v in 0..n {
            for (i, j) in diagonal_block(v) {
                find(i, j)?;
            }
        }
        for e in 0..n_edges {
            let (v, w) = ends(e);
            for (i, j) in edge_blocks(v, w) {
                find(i, j)?;
            }
        }
        let mut seen = vec![false; nnz];
        let first = pos.iter().map(|&p| !std::mem::replace(&mut seen[p as usize], true)).collect();
        let ends = (0..n_edges).map(|e| ends(e)).map(|(v, w)| Some((u32::try_from(v).ok()?, u32::try_from(w).ok()?))).collect::<Option<Vec<_>>>()?;
        Some(NewtonPattern { n, ends, col_ptr, row_idx, pos, first })
    }

    /// The same pattern as [`NewtonPattern::new`] of [`newton_matrix`]`(n, ends, ..)`, built
    /// from the end points directly: per vertex `a` the sorted set of `a` and the other ends of
    /// its edges gives the rows `2b, 2b + 1` of the columns `2a, 2a + 1` (no sort of the
    /// triplets, no matrix). `None` if an index does not fit the stored `u32` positions.
    pub(super) fn from_ends(n: usize, ends: impl Fn(usize) -> (usize, usize), n_edges: usize) -> Option<NewtonPattern> {
        let ends: Vec<(u32, u32)> = (0..n_edges).map(|e| ends(e)).map(|(v, w)| Some((u32::try_from(v).ok()?, u32::try_from(w).ok()?))).collect::<Option<Vec<_>>>()?;
        // the vertex graph (both directions, the vertex itself), compressed per vertex
        let mut deg = vec![1usize; n + 1];
        for &(v, w) in &ends {
            if (v as usize) >= n || (w as usize) >= n {
                return None;
            }
            deg[v as usize] += 1;
            deg[w as usize] += 1;
        }
        let mut start = vec![0usize; n + 1];
        for a in 0..n {
            start[a + 1] = start[a] + deg[a];
        }
        let mut nb = vec![0u32; start[n]];
        let mut next = start.clone();
        for a in 0..n {
            nb[next[a]] = a as u32;
            next[a] += 1;
        }
        for &(v, w) in &ends {
            nb[next[v as usize]] = w;
            next[v as usize] += 1;
            nb[next[w as usize]] = v;
            next[w as usize] += 1;
        }
        let mut col_ptr = Vec::with_capacity(2 * n + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0usize);
        for a in 0..n {
            let s = &mut nb[start[a]..start[a + 1]];
            s.sort_unstable();
            let mut rows = Vec::with_capacity(2 * s.len());
            let mut last = u32::MAX;
            for &b in s.iter() {
                if b != last {
                    rows.push(2 * b as usize);
                    rows.push(2 * b as usize + 1);
                    last = b;
                }
            }
            for _ in 0..2 {
                row_idx.extend_from_slice(&rows);
                col_ptr.push(row_idx.len());
            }
        }
        u32::try_from(row_idx.len()).ok()?;
        let find = |i: usize, j: usize| -> Option<u32> {
            let s = row_idx.get(col_ptr[j]..col_ptr[j + 1])?;
            let k = s.binary_search(&i).ok()?;
            u32::try_from(col_ptr[j] + k).ok()
        };
        let mut pos = Vec::with_capacity(4 * n + 8 * n_edges);
        for v in 0..n {
            for (i, j) in diagonal_block(v) {
                pos.push(find(i, j)?);
            }
        }
        for &(v, w) in &ends {
            let (v, w) = (v as usize, w as usize);
            for (i, j) in edge_blocks(v, w) {
                pos.push(find(i, j)?);
            }
        }
        let mut seen = vec![false; row_idx.len()];
        let first = pos.iter().map(|&p| !std::mem::replace(&mut seen[p as usize], true)).collect();
        Some(NewtonPattern { n, ends, col_ptr, row_idx, pos, first })
    }

    /// The matrix of this pattern with the values `val` (in its storage order).
    fn matrix(&self, val: Vec<f64>) -> faer::sparse::SparseColMat<usize, f64> {
        crate::linalg::sparse::csc_from_parts(2 * self.n, 2 * self.n, self.col_ptr.clone(), self.row_idx.clone(), val)
    }

    /// Whether this pattern was built for `n` vertices and exactly these edges' end points.
    fn serves(&self, n: usize, edges: &[Edge]) -> bool {
        self.n == n && self.ends.len() == edges.len() && self.ends.iter().zip(edges).all(|(&(v, w), e)| (v as usize, w as usize) == (e.v, e.w))
    }

    /// The Newton matrix of `blocks`, `diag` (as [`newton_matrix`]); `None` when a value is
    /// not finite (the caller then builds it by [`newton_matrix`], whose error names the entry).
    #[cfg(test)]
    fn fill(&self, blocks: &[[f64; 4]], diag: &[[f64; 3]]) -> Option<faer::sparse::SparseColMat<usize, f64>> {
        self.fill_values(blocks, diag).map(|val| self.matrix(val))
    }

    /// The values of [`NewtonPattern::fill`]'s matrix in the pattern's storage order (symmetric
    /// by construction: each block and its transpose from the same numbers).
    fn fill_values(&self, blocks: &[[f64; 4]], diag: &[[f64; 3]]) -> Option<Vec<f64>> {
        let mut val = vec![0.0f64; self.row_idx.len()];
        let mut k = 0usize;
        let mut put = |x: f64| {
            let p = self.pos[k] as usize;
            if self.first[k] {
                val[p] = x;
            } else {
                val[p] += x;
            }
            k += 1;
        };
        for d in diag {
            put(d[0]);
            put(d[1]);
            put(d[1]);
            put(d[2]);
        }
        for b in blocks {
            put(b[0]);
            put(b[1]);
            put(b[2]);
            put(b[3]);
            put(b[0]);
            put(b[2]);
            put(b[1]);
            put(b[3]);
        }
        if k != self.pos.len() || !val.iter().all(|x| x.is_finite()) {
            return None;
        }
        Some(val)
    }
}

/// The symbolic analysis (ordering, elimination tree) of the diffusion's Newton matrix on the
/// edges of `hs` in [`energy_edges`]' order: it depends on the connectivity only, so the
/// closed pipeline runs it beside the target's uniformization. The values used are a
/// placeholder (identity diagonal, zero blocks); [`diffuse_tied`] factors the real ones.
///
/// Also returns the compressed pattern of the same matrix with its value positions (`None` if
/// it could not be indexed), so that [`diffuse_prepared`] fills even its first Newton matrix
/// into it instead of sorting the triplets (the same bits: the fill is the triplet
/// assembly's, `pattern_fill_matches_the_triplet_assembly`).
pub(super) fn newton_analysis_with_pattern(hs: &HalfEdgeMesh) -> Result<(SparseCholesky, Option<NewtonPattern>), RegisterError> {
    let n = hs.n_vertices();
    let ends: Vec<(usize, usize)> = (0..hs.n_edges())
        .map(|e| {
            let [v, w] = hs.edge_vertices(crate::EdgeId(e as u32));
            (v.idx(), w.idx())
        })
        .collect();
    let a = newton_matrix(n, |i| ends[i], &vec![[0.0; 4]; ends.len()], &vec![[1.0, 0.0, 1.0]; n])?;
    // AMD of the full 2n pattern. AMD of the vertex graph blown up to 2×2 blocks was tried:
    // slower at 144k in one alternating A/B command under load (diffusion 5.4–5.9 s vs
    // 4.5–4.8 s), faster in single quiet runs (5.0 vs 5.8 s), equal at 36k — no consistent
    // difference, so this one stays (and the custom-ordering API was removed again)
    let c = SparseCholesky::analyze(&a).map_err(|e| RegisterError::stage("diffusion: symbolic Cholesky", e))?;
    Ok((c, NewtonPattern::new(&a, n, |i| ends[i], ends.len())))
}

/// Per vertex its incident edges in edge order, with the side (`false`: the vertex is the
/// edge's `v`, `true`: its `w`): the gather order of [`assemble_system`].
pub(super) struct Incidence {
    start: Vec<usize>,
    /// `2·edge + side`.
    slot: Vec<u32>,
}

impl Incidence {
    pub(super) fn new(n: usize, edges: &[Edge]) -> Incidence {
        let mut start = vec![0usize; n + 1];
        for e in edges {
            start[e.v + 1] += 1;
            start[e.w + 1] += 1;
        }
        for a in 0..n {
            start[a + 1] += start[a];
        }
        let mut next = start.clone();
        let mut slot = vec![0u32; start[n]];
        // edges in order: each vertex's list is in edge order (a counting sort)
        for (i, e) in edges.iter().enumerate() {
            slot[next[e.v]] = 2 * i as u32;
            next[e.v] += 1;
            slot[next[e.w]] = 2 * i as u32 + 1;
            next[e.w] += 1;
        }
        Incidence { start, slot }
    }

    fn of(&self, v: usize) -> &[u32] {
        &self.slot[self.start[v]..self.start[v + 1]]
    }
}

/// The per-edge terms in parallel (each depends on its edge only: the same bits with any
/// number of threads); the first error in edge order.
fn edge_terms<T: Send>(edges: &[Edge], f: &[C64], term: impl Fn(&Edge, &[C64]) -> Result<T, RegisterError> + Sync) -> Result<Vec<T>, RegisterError> {
    use rayon::prelude::*;
    let terms: Vec<Result<T, RegisterError>> = edges.par_iter().with_min_len(1024).map(|e| term(e, f)).collect();
    terms.into_iter().collect()
}

/// The unconstrained Newton system at the images `f` (see [`diffuse_tied`]): per edge its
/// off-diagonal block into `vals`, the diagonal blocks `diag` and the residual `rhs` summed in
/// edge order (both reset first). Each vertex gathers its incident edges' terms in edge order
/// ([`Incidence`]; vertices in parallel): the sums of the serial edge-order accumulation, bit
/// for bit, with any number of threads (`gather_assembly_matches_the_edge_order_sums`).
fn assemble_system(edges: &[Edge], inc: &Incidence, f: &[C64], vals: &mut [[f64; 4]], diag: &mut [[f64; 3]], rhs: &mut [f64]) -> Result<(), RegisterError> {
    use rayon::prelude::*;
    let terms = edge_terms(edges, f, edge_term)?;
    vals.par_iter_mut().zip(terms.par_iter()).with_min_len(4096).for_each(|(b, t)| *b = t.block);
    diag.par_iter_mut().zip(rhs.par_chunks_mut(2)).enumerate().with_min_len(1024).for_each(|(v, (d, r))| {
        *d = [0.0; 3];
        r[0] = 0.0;
        r[1] = 0.0;
        for &s in inc.of(v) {
            let (i, side_w) = ((s >> 1) as usize, s & 1 == 1);
            let t = &terms[i];
            let k = edges[i].k;
            let (m, res) = if side_w { (t.nw, t.rw) } else { (t.nv, t.rv) };
            // the serial accumulation's sequence per vertex: + k, then the curvature part
            d[0] += k;
            d[2] += k;
            let c = t.c1k;
            d[0] += c * m.re * m.re;
            d[1] += c * m.re * m.im;
            d[2] += c * m.im * m.im;
            r[0] += res.re;
            r[1] += res.im;
        }
    });
    Ok(())
}

/// Only the residual `rhs` of [`assemble_system`] (the same bits): a sweep that reuses the last
/// factorization needs no new matrix.
fn assemble_rhs(edges: &[Edge], inc: &Incidence, f: &[C64], rhs: &mut [f64]) -> Result<(), RegisterError> {
    use rayon::prelude::*;
    let terms = edge_terms(edges, f, edge_residuals)?;
    rhs.par_chunks_mut(2).enumerate().with_min_len(1024).for_each(|(v, r)| {
        r[0] = 0.0;
        r[1] = 0.0;
        for &s in inc.of(v) {
            let (i, side_w) = ((s >> 1) as usize, s & 1 == 1);
            let res = if side_w { terms[i].1 } else { terms[i].0 };
            r[0] += res.re;
            r[1] += res.im;
        }
    });
    Ok(())
}

/// The serial edge-order accumulation [`assemble_system`] reproduces (test reference).
#[cfg(test)]
fn assemble_system_serial(edges: &[Edge], f: &[C64], vals: &mut [[f64; 4]], diag: &mut [[f64; 3]], rhs: &mut [f64]) -> Result<(), RegisterError> {
    diag.iter_mut().for_each(|d| *d = [0.0; 3]);
    rhs.iter_mut().for_each(|r| *r = 0.0);
    for (i, e) in edges.iter().enumerate() {
        let term = edge_term(e, f)?;
        vals[i] = term.block;
        let add = |d: &mut [f64; 3], m: C64, c: f64| {
            d[0] += c * m.re * m.re;
            d[1] += c * m.re * m.im;
            d[2] += c * m.im * m.im;
        };
        let k = e.k;
        diag[e.v][0] += k;
        diag[e.v][2] += k;
        diag[e.w][0] += k;
        diag[e.w][2] += k;
        add(&mut diag[e.v], term.nv, term.c1k);
        add(&mut diag[e.w], term.nw, term.c1k);
        rhs[2 * e.v] += term.rv.re;
        rhs[2 * e.v + 1] += term.rv.im;
        rhs[2 * e.w] += term.rw.re;
        rhs[2 * e.w + 1] += term.rw.im;
    }
    Ok(())
}

/// One edge's contribution to the Newton system (see [`diffuse_tied`]): the off-diagonal block,
/// the curvature parts of the two diagonal blocks (`n n^T` scaled), and the two residuals.
struct EdgeTerm {
    block: [f64; 4],
    nv: C64,
    nw: C64,
    c1k: f64,
    rv: C64,
    rw: C64,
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
    analysis: Option<SparseCholesky>,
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
    analysis: Option<SparseCholesky>,
    prepared: Option<NewtonPattern>,
) -> Result<Diffusion, RegisterError> {
    let n = f0.len();
    let mut f = f0;
    let master: Vec<usize> = if lines.is_empty() { Vec::new() } else { masters(constraints, lines) };
    let (analysis, prepared) = if lines.is_empty() { (analysis, prepared) } else { (None, None) };
    let ends = |i: usize| if master.is_empty() { (edges[i].v, edges[i].w) } else { (master[edges[i].v], master[edges[i].w]) };
    // the pattern: prepared (closed pipeline), else built from the (master-mapped) end points
    // directly; every Newton matrix is filled into it (the triplet assembly's bits,
    // `pattern_fill_matches_the_triplet_assembly`) and factored by value
    // ([`SparseCholesky::factor_values`]: symmetric by construction). Without a pattern (an
    // index beyond u32) the matrices go through the triplets.
    let t_an = Instant::now();
    let pattern: Option<NewtonPattern> = match prepared.filter(|p| p.serves(n, edges)) {
        Some(p) => Some(p),
        None => NewtonPattern::from_ends(n, ends, edges.len()),
    };
    let inc = Incidence::new(n, edges);
    // a given analysis serves only its own pattern
    let analysis = analysis.filter(|c| pattern.as_ref().is_none_or(|p| c.has_pattern(&p.col_ptr, &p.row_idx)));
    // the symbolic analysis (connectivity only) beside the first energy, flip count and
    // assembly (the first sweep never reuses a factorization)
    let mut diag = vec![[0.0; 3]; n];
    let mut vals = vec![[0.0; 4]; edges.len()];
    let mut rhs = vec![0.0; 2 * n];
    let (chol, ((e0, rho0), flips0, first)) = rayon::join(
        || -> Result<SparseCholesky, RegisterError> {
            if let Some(c) = analysis {
                return Ok(c);
            }
            let a = match pattern.as_ref() {
                Some(p) => p.matrix(vec![0.0; p.row_idx.len()]),
                None => newton_matrix(n, ends, &vec![[0.0; 4]; edges.len()], &vec![[1.0, 0.0, 1.0]; n])?,
            };
            SparseCholesky::analyze(&a).map_err(|e| RegisterError::stage("diffusion: symbolic Cholesky", e))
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
    let mut chol = chol?;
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
        // 4.5e-2 — and took 9 sweeps with 4 factorizations; so it stays at 1e-4)
        let reuse = chol.is_factored() && out.step.last().is_some_and(|&t| t == 1.0) && out.displacement.last().is_some_and(|&d| d < 1e-4);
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
        if !reuse {
            out.factorizations += 1;
            let c = &mut chol;
            let (first_try, flips) = rayon::join(|| factor(c, &vals, &diag), || flips_pending.then(|| count_flips(src, tr, &f)));
            if let Some(k) = flips {
                out.flips.push(k);
                flips_pending = false;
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
        }
        out.detail_secs[1] += tf.elapsed().as_secs_f64();
        if flips_pending {
            let tc = Instant::now();
            out.flips.push(count_flips(src, tr, &f));
            flips_pending = false;
            out.detail_secs[3] += tc.elapsed().as_secs_f64();
        }
        let ts = Instant::now();
        let sol = chol.solve(&rhs).map_err(|e| RegisterError::stage("diffusion: solve", e))?;
        let mut delta: Vec<C64> = (0..n).map(|v| C64::new(sol.x[2 * v], sol.x[2 * v + 1])).collect();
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

    /// A deterministic xorshift64 stream of uniforms in [0, 1) (53-bit) from `seed`.
    fn uniform(mut state: u64) -> impl FnMut() -> f64 {
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        }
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

    fn dense(a: &faer::sparse::SparseColMat<usize, f64>) -> Vec<Vec<f64>> {
        let (c, r, v) = crate::linalg::sparse::compressed_parts(a);
        let n = c.len() - 1;
        let mut m = vec![vec![0.0; n]; n];
        for j in 0..n {
            for k in c[j]..c[j + 1] {
                m[r[k]][j] += v[k];
            }
        }
        m
    }

    /// Dense Gaussian elimination with partial pivoting (test sizes only).
    fn dense_solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
        let n = b.len();
        for i in 0..n {
            let p = (i..n).max_by(|&x, &y| a[x][i].abs().total_cmp(&a[y][i].abs())).unwrap();
            a.swap(i, p);
            b.swap(i, p);
            for r in i + 1..n {
                let f = a[r][i] / a[i][i];
                for c in i..n {
                    a[r][c] -= f * a[i][c];
                }
                b[r] -= f * b[i];
            }
        }
        let mut x = vec![0.0; n];
        for i in (0..n).rev() {
            x[i] = (b[i] - (i + 1..n).map(|c| a[i][c] * x[c]).sum::<f64>()) / a[i][i];
        }
        x
    }

    /// The tied reduction is exact: on a small system with a free vertex, a fixed one, a
    /// boundary vertex on an axis and a landmark vertex's two copies tied (an edge between the
    /// copies, and edges from the right copy to vertices the left copy does not touch: new
    /// couplings), [`constrain_system`] + the master-mapped pattern + [`project_step`] give the
    /// step `T y` of the dense reference `(Tᵀ H T) y = Tᵀ r` with `T`'s columns the allowed
    /// motions (`[u_L; (ℓ_R/ℓ_L) u_R]` for the tie) to 1e-9. Planted: the reference with the
    /// slope ratio 1 (the copies moved by equal arclengths, untied lengths) differs.
    #[test]
    fn tied_reduction_matches_the_dense_restricted_newton_step() {
        let mut rnd = uniform(0x9e37_79b9_7f4a_7c15u64);
        let n = 8;
        let mut f: Vec<C64> = (0..n).map(|_| C64::new(0.6 * rnd() - 0.3, 0.6 * rnd() - 0.3)).collect();
        let ends = [(0usize, 1usize), (0, 2), (0, 4), (1, 5), (1, 6), (2, 3), (3, 4), (4, 5), (5, 6), (6, 7), (7, 2), (1, 7), (3, 6)];
        let edges: Vec<Edge> = ends
            .iter()
            .enumerate()
            .map(|(i, &(v, w))| {
                let m = if i % 3 == 0 { Mobius::disk_automorphism(rnd(), C64::new(0.2 * rnd(), 0.1 * rnd())).unwrap() } else { Mobius::IDENTITY };
                Edge { v, w, k: 0.5 + rnd(), m, minv: m.inverse() }
            })
            .collect();
        let unit = |a: f64| C64::new(a.cos(), a.sin());
        let (ax0, ax1, ax2) = ([unit(0.3), unit(2.9)], [unit(-1.0), unit(1.7)], [unit(4.0), unit(0.9)]);
        f[0] = project_to_axis(project_to_axis(f[0], ax0), ax0);
        f[1] = project_to_axis(project_to_axis(f[1], ax1), ax1);
        f[2] = project_to_axis(project_to_axis(f[2], ax2), ax2);
        let mut constraints = vec![Slide::Free; n];
        constraints[0] = Slide::Landmark { line: 0, at: 1, side: 0, axis: ax0, sign: 1.0 };
        constraints[1] = Slide::Landmark { line: 0, at: 1, side: 1, axis: ax1, sign: -1.0 };
        constraints[2] = Slide::Axis(ax2);
        constraints[3] = Slide::Fixed;
        let mut lines = vec![LandmarkLine { len: vec![[0.3, 0.5], [0.2, 0.7]], sigma: vec![0.0, 0.4, 2.0], copies: vec![[4, 4], [0, 1], [5, 5]], seg: vec![None; 3] }];
        // the unconstrained assembly (as in diffuse_tied)
        let mut diag = vec![[0.0; 3]; n];
        let mut vals = vec![[0.0; 4]; edges.len()];
        let mut rhs = vec![0.0; 2 * n];
        assemble_system(&edges, &Incidence::new(n, &edges), &f, &mut vals, &mut diag, &mut rhs).unwrap();
        let h = dense(&newton_matrix(n, |i| ends[i], &vals, &diag).unwrap());
        let g = rhs.clone();
        // the code's reduced step
        let (mut vals_c, mut diag_c, mut rhs_c) = (vals.clone(), diag.clone(), rhs.clone());
        let (mut lines_r, mut rhs_r) = (lines.clone(), rhs.clone());
        constrain_system(&constraints, &mut lines, &f, &edges, &mut vals_c, &mut diag_c, &mut rhs_c);
        assert_eq!(lines[0].seg[1], Some(0));
        // the residual-only reduction (a sweep reusing the factorization): the same residual
        // bits and segment choice
        constrain_rhs(&constraints, &mut lines_r, &f, &mut rhs_r);
        assert_eq!(rhs_r.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), rhs_c.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
        assert_eq!(lines_r[0].seg, lines[0].seg);
        let master = masters(&constraints, &lines);
        assert_eq!(master[1], 0);
        let a = dense(&newton_matrix(n, |i| (master[ends[i].0], master[ends[i].1]), &vals_c, &diag_c).unwrap());
        let y = dense_solve(a, rhs_c);
        let mut delta: Vec<C64> = (0..n).map(|v| C64::new(y[2 * v], y[2 * v + 1])).collect();
        project_step(&constraints, &lines, &f, &mut delta);
        // the dense reference: T's columns are the allowed motions
        let reference = |ratio: f64| -> Vec<C64> {
            let ul = axis_tangent(f[0], ax0);
            let ur = axis_tangent(f[1], ax1).scale(-1.0);
            let ub = axis_tangent(f[2], ax2);
            let mut cols: Vec<Vec<f64>> = Vec::new();
            let mut col = |pairs: &[(usize, C64)]| {
                let mut c = vec![0.0; 2 * n];
                for &(v, d) in pairs {
                    c[2 * v] = d.re;
                    c[2 * v + 1] = d.im;
                }
                cols.push(c);
            };
            col(&[(0, ul), (1, ur.scale(ratio))]);
            col(&[(2, ub)]);
            for v in 4..n {
                col(&[(v, C64::ONE)]);
                col(&[(v, C64::new(0.0, 1.0))]);
            }
            let k = cols.len();
            let hr: Vec<Vec<f64>> = (0..k).map(|i| (0..k).map(|j| (0..2 * n).map(|r| cols[i][r] * (0..2 * n).map(|c| h[r][c] * cols[j][c]).sum::<f64>()).sum()).collect()).collect();
            let gr: Vec<f64> = (0..k).map(|i| (0..2 * n).map(|r| cols[i][r] * g[r]).sum()).collect();
            let yr = dense_solve(hr, gr);
            (0..n).map(|v| C64::new((0..k).map(|i| cols[i][2 * v] * yr[i]).sum(), (0..k).map(|i| cols[i][2 * v + 1] * yr[i]).sum())).collect()
        };
        let want = reference(0.5 / 0.3);
        let scale = want.iter().map(|d| d.abs()).fold(0.0f64, f64::max);
        let err = delta.iter().zip(&want).map(|(a, b)| (*a - *b).abs()).fold(0.0f64, f64::max);
        eprintln!("tied step: |δ| {scale:.3e}, reduction vs dense reference {err:.3e}");
        assert!(scale > 1e-3 && err <= 1e-9 * scale, "reduced step off by {err:e} (|δ| {scale:e})");
        assert_eq!(delta[3], C64::ZERO);
        // planted: equal arclengths for the two copies (ratio 1) is a different step
        let planted = reference(1.0);
        let off = delta.iter().zip(&planted).map(|(a, b)| (*a - *b).abs()).fold(0.0f64, f64::max);
        assert!(off > 1e-6 * scale, "the ratio-1 reference should differ: {off:e}");
    }

    fn bits(a: &faer::sparse::SparseColMat<usize, f64>) -> (Vec<usize>, Vec<usize>, Vec<u64>) {
        let (c, r, v) = crate::linalg::sparse::compressed_parts(a);
        (c, r, v.iter().map(|x| x.to_bits()).collect())
    }

    /// The refilled pattern gives `newton_matrix`'s matrix bit for bit, on a graph with a
    /// repeated edge (two triplets summed at one position) and values including −0.0; a
    /// non-finite value is refused (the caller then reports it through `newton_matrix`).
    /// Planted: one block entry moved by one ulp changes the bits.
    #[test]
    fn pattern_fill_matches_the_triplet_assembly() {
        let n = 5;
        let ends = [(0usize, 1usize), (1, 2), (2, 3), (3, 4), (4, 0), (1, 3), (1, 2)];
        let e = |i: usize| ends[i];
        let blocks: Vec<[f64; 4]> = (0..ends.len()).map(|i| [0.1 * i as f64 - 0.3, -0.0, 1e-17 * i as f64, -(i as f64) / 7.0]).collect();
        let diag: Vec<[f64; 3]> = (0..n).map(|v| [3.0 + v as f64, 0.01 * v as f64 - 0.0, 2.5]).collect();
        let a0 = newton_matrix(n, e, &vec![[0.0; 4]; ends.len()], &vec![[1.0, 0.0, 1.0]; n]).expect("matrix");
        let pat = NewtonPattern::new(&a0, n, e, ends.len()).expect("pattern");
        let want = newton_matrix(n, e, &blocks, &diag).expect("matrix");
        let got = pat.fill(&blocks, &diag).expect("fill");
        assert_eq!(bits(&got), bits(&want));
        let mut planted = blocks.clone();
        planted[6][2] = f64::from_bits(planted[6][2].to_bits() + 1);
        assert_ne!(bits(&pat.fill(&planted, &diag).expect("fill")), bits(&want), "a one-ulp change must show");
        let mut bad = blocks.clone();
        bad[2][0] = f64::NAN;
        assert!(pat.fill(&bad, &diag).is_none());
        assert!(newton_matrix(n, e, &bad, &diag).is_err());
    }

    /// Random edges between `n` points (some with a holonomy, a quarter with negative weights)
    /// for the assembly tests.
    fn random_system(seed: u64, n: usize, m: usize) -> (Vec<C64>, Vec<Edge>) {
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

    /// The per-vertex gather of [`assemble_system`] (vertices in parallel) gives the serial
    /// edge-order sums bit for bit, with 1 and 3 threads, and [`assemble_rhs`] the same residual;
    /// each vertex has ~40 incident edges, so a different summation order shows in the bits.
    /// Planted: the gather in reversed edge order differs.
    #[test]
    fn gather_assembly_matches_the_edge_order_sums() {
        let (n, m) = (200, 4000);
        let (f, edges) = random_system(0x5851_f42d_4c95_7f2d, n, m);
        let bits = |d: &[[f64; 3]], r: &[f64], b: &[[f64; 4]]| -> Vec<u64> {
            d.iter().flatten().chain(r).chain(b.iter().flatten()).map(|x| x.to_bits()).collect()
        };
        let (mut d0, mut r0, mut b0) = (vec![[0.0; 3]; n], vec![0.0; 2 * n], vec![[0.0; 4]; m]);
        assemble_system_serial(&edges, &f, &mut b0, &mut d0, &mut r0).unwrap();
        let want = bits(&d0, &r0, &b0);
        let inc = Incidence::new(n, &edges);
        for threads in [1, 3] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let (mut d, mut r, mut b) = (vec![[9.0; 3]; n], vec![9.0; 2 * n], vec![[9.0; 4]; m]);
            pool.install(|| assemble_system(&edges, &inc, &f, &mut b, &mut d, &mut r)).unwrap();
            assert!(bits(&d, &r, &b) == want, "gather assembly differs from the serial sums ({threads} threads)");
            let mut r2 = vec![9.0; 2 * n];
            pool.install(|| assemble_rhs(&edges, &inc, &f, &mut r2)).unwrap();
            assert_eq!(r2.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), r0.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
        }
        // planted: each vertex's edges summed in reverse order
        let mut rev = Incidence::new(n, &edges);
        for v in 0..n {
            rev.slot[rev.start[v]..rev.start[v + 1]].reverse();
        }
        let (mut d, mut r, mut b) = (vec![[0.0; 3]; n], vec![0.0; 2 * n], vec![[0.0; 4]; m]);
        assemble_system(&edges, &rev, &f, &mut b, &mut d, &mut r).unwrap();
        assert!(bits(&d, &r, &b) != want, "a reversed summation order should change some bits");
    }

    /// [`NewtonPattern::from_ends`] is the pattern [`NewtonPattern::new`] reads off the
    /// triplet matrix (column pointers, rows, each triplet's position and first flag), on a
    /// graph with a repeated edge, an edge both of whose ends map to one master (a tied
    /// landmark's two copies) and an isolated vertex. Planted: the pattern of all but the last
    /// three edges differs.
    #[test]
    fn pattern_from_ends_matches_the_triplet_pattern() {
        let n = 7;
        let ends = [(0usize, 1usize), (1, 2), (2, 3), (3, 4), (4, 0), (1, 3), (1, 2), (5, 5), (0, 5)];
        let e = |i: usize| ends[i];
        let a = newton_matrix(n, e, &vec![[0.0; 4]; ends.len()], &vec![[1.0, 0.0, 1.0]; n]).unwrap();
        let want = NewtonPattern::new(&a, n, e, ends.len()).unwrap();
        let got = NewtonPattern::from_ends(n, e, ends.len()).unwrap();
        let key = |p: &NewtonPattern| (p.n, p.ends.clone(), p.col_ptr.clone(), p.row_idx.clone(), p.pos.clone(), p.first.clone());
        assert!(key(&got) == key(&want), "from_ends differs from the triplet pattern");
        let short = NewtonPattern::from_ends(n, e, ends.len() - 3).unwrap();
        let want_short = NewtonPattern::new(&newton_matrix(n, e, &vec![[0.0; 4]; ends.len() - 3], &vec![[1.0, 0.0, 1.0]; n]).unwrap(), n, e, ends.len() - 3).unwrap();
        assert!(key(&short) == key(&want_short));
        assert!(key(&short) != key(&want), "a pattern without the last edges must differ");
        // an end beyond n is refused
        assert!(NewtonPattern::from_ends(3, e, ends.len()).is_none());
    }
}
