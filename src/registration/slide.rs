//! The constraints of the Riemannian Newton diffusion ([`super::newton`]) on surfaces with
//! boundary and landmarks ([`super::landmarked`], step 4): per vertex a [`Slide`] — free,
//! fixed, sliding on the lifted axis of its target boundary class, or one of the two cut copies
//! of a landmark vertex sliding together along the target landmark ([`LandmarkLine`], issue
//! 12: "boundary vertices slide along their boundary geodesic (landmarks stay matched
//! exactly)") — and the exact reduction of the Newton system to the allowed motions
//! ([`constrain_system`], [`project_step`]), the line search's trial images of the tied copies
//! ([`tie_trial`]).
use super::newton::{from_origin, to_origin, Edge};
use crate::hyperbolic::poincare::exp0;
use crate::hyperbolic::C64;

/// How a vertex's image may move in the diffusion (surfaces with boundary,
/// [`super::landmarked`]): freely (2 degrees of freedom), not at all (Dirichlet data: a landmark
/// point), along a geodesic of the disk given by its two ideal end points (a boundary vertex
/// sliding on the lifted axis of its target boundary class, 1 degree of freedom), or as one of
/// the two cut copies of a source landmark vertex sliding *together* along the target landmark
/// ([`LandmarkLine`]: one degree of freedom for both copies).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Slide {
    /// Two degrees of freedom.
    Free,
    /// Fixed image.
    Fixed,
    /// On the geodesic with these ideal end points (the image must lie on it).
    Axis([C64; 2]),
    /// Copy `side` (0 left, 1 right) of vertex `at` of landmark line `line`: on the geodesic
    /// with ideal end points `axis` (the lifted axis of its target landmark boundary), at the
    /// hyperbolic arclength `a_side(σ)` of the line's parameter `σ` ([`LandmarkLine`]);
    /// `sign` is `+1` when increasing `σ` moves the image towards `axis[0]`.
    Landmark { line: usize, at: usize, side: usize, axis: [C64; 2], sign: f64 },
}

/// One slit landmark whose interior vertices slide along the target landmark (issue 12:
/// "boundary vertices slide along their boundary geodesic (landmarks stay matched exactly)").
/// A target landmark point is `σ = j + λ` — target landmark edge `j`, fraction `λ` (the MAP's
/// weights `(1 − λ, λ)` of that edge) — and its left and right copies lie at the hyperbolic
/// arclengths `a_L(σ)`, `a_R(σ)` along their sides, piecewise linear with slopes `len[j]`
/// (the hyperbolic lengths of edge `j`'s two copies in the cut target): so the two copies of a
/// source landmark vertex are functions of its one `σ`, and always land on the same target
/// point. The tips (`σ = 0`, `σ = m`) are fixed.
#[derive(Clone, Debug)]
pub(super) struct LandmarkLine {
    /// Per target landmark edge `j`, the hyperbolic lengths `[ℓ_L, ℓ_R]` of its two copies.
    pub(super) len: Vec<[f64; 2]>,
    /// Per source landmark vertex (tips included, in order), its `σ ∈ [0, m]`, increasing.
    pub(super) sigma: Vec<f64>,
    /// Per source landmark vertex its `[left, right]` cut copies (equal at the tips).
    pub(super) copies: Vec<[usize; 2]>,
    /// Per source landmark vertex the target edge whose slopes this sweep's Newton system
    /// uses (`None`: the tips, and a vertex at a target vertex (a kink of `a_L`, `a_R`) where
    /// neither one-sided derivative descends, i.e. stationary there: kept this sweep).
    pub(super) seg: Vec<Option<usize>>,
}

impl LandmarkLine {
    /// The target edge `σ` lies on (`σ = m` on the last).
    pub(super) fn edge_of(&self, sigma: f64) -> usize {
        let m = self.len.len();
        (sigma.floor().max(0.0) as usize).min(m.saturating_sub(1))
    }

    /// The interior target vertex `k` (a kink of the piecewise-linear arclengths) that `σ`
    /// sits exactly on, if any.
    pub(super) fn kink_at(&self, sigma: f64) -> Option<usize> {
        let k = sigma.round();
        (sigma == k && k >= 1.0 && (k as usize) < self.len.len()).then_some(k as usize)
    }
}

/// Unit tangent at `z` of the geodesic with ideal end points `e` (`z` on it), in the chart
/// `T_z` centring `z`: the recentred end points are antipodal, the direction of the first.
pub(super) fn axis_tangent(z: C64, e: [C64; 2]) -> C64 {
    let a = to_origin(z, e[0]);
    let b = to_origin(z, e[1]);
    // antipodal up to rounding: average the two estimates of the direction
    let d = a - b;
    let r = d.abs();
    if r > 0.0 && r.is_finite() {
        d.scale(1.0 / r)
    } else {
        C64::ONE
    }
}

/// The closest point to `p` of the geodesic with ideal end points `e`: in the chart centring
/// `p` the geodesic is the circle orthogonal to the unit circle through the recentred end
/// points `a, b` (half-angle `θ/2` between them, `sin(θ/2) = |a − b|/2`,
/// `cos(θ/2) = |a + b|/2`); its point nearest the origin lies in the direction of `a + b` at
/// Euclidean radius `(1 − sin(θ/2))/cos(θ/2) = |a + b|/(2 + |a − b|)`, i.e. at
/// `(a + b)/(2 + |a − b|)` — free of cancellation (an `acos` of the cosine resolves only
/// `√ε` near `θ = π`, which measured 2e-8).
pub(super) fn project_to_axis(p: C64, e: [C64; 2]) -> C64 {
    let a = to_origin(p, e[0]);
    let b = to_origin(p, e[1]);
    let (a, b) = (a.scale(1.0 / a.abs()), b.scale(1.0 / b.abs()));
    let q = (a + b).scale(1.0 / (2.0 + (a - b).abs()));
    if !(q.re.is_finite() && q.im.is_finite()) {
        return p;
    }
    from_origin(p, q)
}

/// Per vertex its master (the vertex whose variables carry its motion: itself, or for the
/// right copy of a sliding landmark vertex its left copy): the Newton matrix couples the edges
/// of a right copy to the left copy instead, so the pattern is fixed once ([`diffuse_tied`]).
pub(super) fn masters(constraints: &[Slide], lines: &[LandmarkLine]) -> Vec<usize> {
    constraints
        .iter()
        .enumerate()
        .map(|(v, c)| match *c {
            Slide::Landmark { line, at, side: 1, .. } => lines[line].copies[at][0],
            _ => v,
        })
        .collect()
}

/// The tangent and `±1` of a landmark copy at image `z` (unit axis tangent `u`, oriented by
/// `sign` so that `u` is the direction of increasing `σ`).
pub(super) fn oriented_tangent(z: C64, axis: [C64; 2], sign: f64) -> C64 {
    axis_tangent(z, axis).scale(sign)
}

/// [`oriented_tangent`] of vertex `c` at its image `f[c]` when it is a sliding landmark copy,
/// else zero.
pub(super) fn landmark_tangent(constraints: &[Slide], f: &[C64], c: usize) -> C64 {
    match constraints[c] {
        Slide::Landmark { axis, sign, .. } => oriented_tangent(f[c], axis, sign),
        _ => C64::ZERO,
    }
}

/// The one-sided derivatives `dE/dσ` of a sliding landmark vertex on target edge `j`, given
/// the residuals `r = −∇E` at its two copies (frames at their images) and the copies' oriented
/// tangents: `−(ℓ_L u_L·r_L + ℓ_R u_R·r_R)`.
pub(super) fn sigma_derivative(len: [f64; 2], u: [C64; 2], r: [C64; 2]) -> f64 {
    -(len[0] * (u[0].re * r[0].re + u[0].im * r[0].im) + len[1] * (u[1].re * r[1].re + u[1].im * r[1].im))
}

/// Choose per sliding landmark vertex the target edge of this sweep's Newton system
/// ([`LandmarkLine::seg`]) from the residuals `rhs` (`−∇E`): inside an edge that edge; at a
/// target vertex `k` (a kink) the forward edge `k` when `dE/dσ⁺ < 0`, else the backward edge
/// `k − 1` when `dE/dσ⁻ > 0`, else none (stationary at the kink: kept this sweep).
fn choose_segments(constraints: &[Slide], lines: &mut [LandmarkLine], f: &[C64], rhs: &[f64]) {
    for line in lines.iter_mut() {
        let n = line.sigma.len();
        for i in 0..n {
            if i == 0 || i + 1 == n {
                line.seg[i] = None;
                continue;
            }
            let [l, r] = line.copies[i];
            let u = [landmark_tangent(constraints, f, l), landmark_tangent(constraints, f, r)];
            let res = [C64::new(rhs[2 * l], rhs[2 * l + 1]), C64::new(rhs[2 * r], rhs[2 * r + 1])];
            let s = line.sigma[i];
            line.seg[i] = match line.kink_at(s) {
                None => Some(line.edge_of(s)),
                Some(k) if sigma_derivative(line.len[k], u, res) < 0.0 => Some(k),
                Some(k) if sigma_derivative(line.len[k - 1], u, res) > 0.0 => Some(k - 1),
                Some(_) => None,
            };
        }
    }
}

/// Per vertex the linear map `T_v` (row-major 2×2) from its master's variables to its step
/// `δ_v` ([`constrain_system`]), or `None` for a free vertex (`T_v = I`, its own master).
fn tangent_maps(constraints: &[Slide], lines: &[LandmarkLine], f: &[C64]) -> Vec<Option<[f64; 4]>> {
    let outer = |a: C64, b: C64, c: f64| [c * a.re * b.re, c * a.re * b.im, c * a.im * b.re, c * a.im * b.im];
    constraints
        .iter()
        .zip(f)
        .map(|(c, &z)| match *c {
            Slide::Free => None,
            Slide::Fixed => Some([0.0; 4]),
            Slide::Axis(e) => {
                let u = axis_tangent(z, e);
                Some(outer(u, u, 1.0))
            }
            Slide::Landmark { line, at, side, axis, sign } => {
                let ln = &lines[line];
                let Some(j) = ln.seg[at] else { return Some([0.0; 4]) };
                let u = oriented_tangent(z, axis, sign);
                if side == 0 {
                    // the left copy carries the vertex's variable τ = u_L·y (left arclength)
                    Some(outer(u, u, 1.0))
                } else {
                    // δ_R = (ℓ_R/ℓ_L) τ u_R with τ = u_L·y_L
                    let ul = landmark_tangent(constraints, f, ln.copies[at][0]);
                    Some(outer(u, ul, ln.len[j][1] / ln.len[j][0]))
                }
            }
        })
        .collect()
}

/// Apply the constraints to the assembled Newton system (frame of each vertex at its image):
/// with `T_v` the linear map from the variables `y` of its master `m(v)` ([`masters`]) to its
/// step `δ_v` — identity (free), zero (fixed), `u uᵀ` for the axis tangent `u` (sliding), and
/// for a sliding landmark vertex `u_L u_Lᵀ` on its left copy and `(ℓ_R/ℓ_L) u_R u_Lᵀ` on its
/// right copy ([`LandmarkLine`]) — the reduced system is `Tᵀ H T y = Tᵀ r` (exact: the
/// Newton step restricted to the allowed motions): blocks become `T_vᵀ B T_w` at
/// `(m(v), m(w))` (the caller's pattern maps the edges through [`masters`]), the diagonal
/// `Σ_{m(v) = a} T_vᵀ D_v T_v + (I − P_a)` (`P_a` the projector on `a`'s own allowed
/// directions; a right landmark copy's own variables are all unused: `I`) and the residual
/// `Σ_{m(v) = a} T_vᵀ r_v`: the solution has no component out of the allowed directions.
pub(super) fn constrain_system(constraints: &[Slide], lines: &mut [LandmarkLine], f: &[C64], edges: &[Edge], vals: &mut [[f64; 4]], diag: &mut [[f64; 3]], rhs: &mut [f64]) {
    constrain(constraints, lines, f, edges, Some((vals, diag)), rhs);
}

/// The residual part of [`constrain_system`] only (the same segment choice and the same `rhs`
/// bits): for a sweep that reuses the last factorization.
pub(super) fn constrain_rhs(constraints: &[Slide], lines: &mut [LandmarkLine], f: &[C64], rhs: &mut [f64]) {
    constrain(constraints, lines, f, &[], None, rhs);
}

fn constrain(constraints: &[Slide], lines: &mut [LandmarkLine], f: &[C64], edges: &[Edge], mut matrix: Option<(&mut [[f64; 4]], &mut [[f64; 3]])>, rhs: &mut [f64]) {
    if constraints.is_empty() {
        return;
    }
    choose_segments(constraints, lines, f, rhs);
    let maps = tangent_maps(constraints, lines, f);
    let master = masters(constraints, lines);
    let mul = |a: [f64; 4], b: [f64; 4]| [a[0] * b[0] + a[1] * b[2], a[0] * b[1] + a[1] * b[3], a[2] * b[0] + a[3] * b[2], a[2] * b[1] + a[3] * b[3]];
    let tr = |a: [f64; 4]| [a[0], a[2], a[1], a[3]];
    const I: [f64; 4] = [1.0, 0.0, 0.0, 1.0];
    if let Some((vals, _)) = matrix.as_mut() {
        for (e, b) in edges.iter().zip(vals.iter_mut()) {
            let (tv, tw) = (maps[e.v], maps[e.w]);
            if tv.is_none() && tw.is_none() {
                continue;
            }
            *b = mul(mul(tr(tv.unwrap_or(I)), *b), tw.unwrap_or(I));
        }
    }
    // constrained vertices: their diagonal and residual are rebuilt from the originals
    let old: Vec<([f64; 3], [f64; 2])> = maps
        .iter()
        .enumerate()
        .map(|(v, t)| match (t, matrix.as_ref()) {
            (Some(_), Some((_, diag))) => (diag[v], [rhs[2 * v], rhs[2 * v + 1]]),
            (Some(_), None) => ([0.0; 3], [rhs[2 * v], rhs[2 * v + 1]]),
            (None, _) => ([0.0; 3], [0.0; 2]),
        })
        .collect();
    for (v, t) in maps.iter().enumerate() {
        if t.is_some() {
            if let Some((_, diag)) = matrix.as_mut() {
                diag[v] = [0.0; 3];
            }
            rhs[2 * v] = 0.0;
            rhs[2 * v + 1] = 0.0;
        }
    }
    for (v, t) in maps.iter().enumerate() {
        let Some(t) = *t else { continue };
        let (d, r) = old[v];
        let a = master[v];
        rhs[2 * a] += t[0] * r[0] + t[2] * r[1];
        rhs[2 * a + 1] += t[1] * r[0] + t[3] * r[1];
        let Some((_, diag)) = matrix.as_mut() else { continue };
        let m = mul(mul(tr(t), [d[0], d[1], d[1], d[2]]), t);
        diag[a][0] += m[0];
        diag[a][1] += 0.5 * (m[1] + m[2]);
        diag[a][2] += m[3];
        // the unused directions of v's own variables get the identity
        let p = if a == v { t } else { [0.0; 4] };
        let p = if matches!(constraints[v], Slide::Landmark { side: 1, .. }) { [0.0; 4] } else { p };
        diag[v][0] += 1.0 - p[0];
        diag[v][1] -= 0.5 * (p[1] + p[2]);
        diag[v][2] += 1.0 - p[3];
    }
}

/// `δ_v ← T_v y_{m(v)}` for every constrained vertex (see [`constrain_system`]): a fixed image
/// stays, a sliding one moves along its axis, a right landmark copy with its left copy.
pub(super) fn project_step(constraints: &[Slide], lines: &[LandmarkLine], f: &[C64], delta: &mut [C64]) {
    if constraints.is_empty() {
        return;
    }
    let maps = tangent_maps(constraints, lines, f);
    let master = masters(constraints, lines);
    let y: Vec<C64> = delta.to_vec();
    for (v, t) in maps.iter().enumerate() {
        let Some(t) = *t else { continue };
        let x = y[master[v]];
        delta[v] = C64::new(t[0] * x.re + t[1] * x.im, t[2] * x.re + t[3] * x.im);
    }
}

/// The trial images of the sliding landmark copies at step `t` of the direction `delta`
/// (projected, [`project_step`]): per vertex `σ' = σ + t dσ`, `dσ = τ/ℓ_L` (`τ` the left
/// copy's step along its oriented tangent), kept on the Newton system's target edge `j`
/// (clamped to `[j, j + 1]`: the slopes change at a target vertex, so a step never crosses a
/// kink with the wrong slope); both copies move along their axes by exactly `ℓ_L (σ' − σ)`
/// and `ℓ_R (σ' − σ)` (exp along the tangent: the image stays on the geodesic). Writes the
/// images into `g`; returns the trial `σ` per line, or `None` when the order along a landmark
/// would not be strictly preserved (a copy reaching or passing its neighbour: not a feasible
/// step, the line search shortens it).
pub(super) fn tie_trial(constraints: &[Slide], lines: &[LandmarkLine], f: &[C64], delta: &[C64], t: f64, g: &mut [C64]) -> Option<Vec<Vec<f64>>> {
    let mut out = Vec::with_capacity(lines.len());
    for ln in lines {
        let mut sig = ln.sigma.clone();
        for (i, s) in sig.iter_mut().enumerate() {
            let Some(j) = ln.seg[i] else { continue };
            let [l, r] = ln.copies[i];
            let (Slide::Landmark { axis: al, sign: sl, .. }, Slide::Landmark { axis: ar, sign: sr, .. }) = (constraints[l], constraints[r]) else { continue };
            let (ul, ur) = (oriented_tangent(f[l], al, sl), oriented_tangent(f[r], ar, sr));
            let tau = delta[l].re * ul.re + delta[l].im * ul.im;
            let s0 = ln.sigma[i];
            let s1 = (s0 + t * tau / ln.len[j][0]).clamp(j as f64, (j + 1) as f64);
            let ds = s1 - s0;
            *s = s1;
            g[l] = from_origin(f[l], exp0(ul.scale(ln.len[j][0] * ds)));
            g[r] = from_origin(f[r], exp0(ur.scale(ln.len[j][1] * ds)));
        }
        if sig.windows(2).any(|w| !(w[1] > w[0])) {
            return None;
        }
        out.push(sig);
    }
    Some(out)
}

