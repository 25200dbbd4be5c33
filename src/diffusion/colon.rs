//! Synthetic colons (dissertation §6.5, Fig. 52–55): a bent tube with haustral folds, polyps
//! and `k` tiny handles (topological noise), deterministic by seed (`rand_chacha`).
//!
//! Construction: a `n_around × n_along` quad grid on a tube of radius `r(x, θ)` around the
//! planar centreline `c(x) = (x, bend·sin(2πx/L), 0)`, `x ∈ [0, L]`, each quad split into two
//! triangles (outward orientation). The radius is modulated by `n_folds` haustral folds
//! (narrow Gaussian constrictions of relative depth `fold_depth`) and by polyps (Gaussian
//! bumps of height `polyp_height` and radius `polyp_radius`). A handle removes two grid quads
//! `span + 1` cells apart along the tube and joins the two square holes by a tube of
//! `span + 1` rings of 4 vertices (a bridge arching outside, or a tunnel inside), matched with
//! reversed orientation so the result stays an oriented 2-manifold: each handle lowers χ by 2.
//! Handle and polyp sites are drawn at random with a minimum grid separation, away from the
//! two open ends. The result has genus `k` and two boundary loops (checked by the caller's
//! half-edge construction in [`synthetic_colon`]).
use super::HddError;
use crate::mesh::Mesh;
use crate::HalfEdgeMesh;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::f64::consts::PI;

/// Parameters of [`synthetic_colon`].
#[derive(Debug, Clone, PartialEq)]
pub struct ColonParams {
    /// Tube length `L` (along the x axis before bending).
    pub length: f64,
    /// Base radius.
    pub radius: f64,
    /// Vertices around the tube.
    pub n_around: usize,
    /// Quad rows along the tube (`n_along + 1` vertex rings).
    pub n_along: usize,
    /// Amplitude of the centreline's bend `bend·sin(2πx/L)`.
    pub bend: f64,
    /// Number of haustral folds.
    pub n_folds: usize,
    /// Relative depth of a fold (0 = none).
    pub fold_depth: f64,
    /// Number of polyps.
    pub n_polyps: usize,
    /// Polyp radius (surface distance of the Gaussian's σ).
    pub polyp_radius: f64,
    /// Polyp height (radial displacement at the top).
    pub polyp_height: f64,
    /// Number of tiny handles.
    pub handles: usize,
    /// Grid cells between the two feet of a handle (the handle is `span + 1` rings long).
    pub span: usize,
    /// Minimum grid (Chebyshev) distance between two handles' cells, and handle–polyp.
    pub min_separation: usize,
    /// Random seed.
    pub seed: u64,
}

impl Default for ColonParams {
    fn default() -> Self {
        ColonParams {
            length: 20.0,
            radius: 1.0,
            n_around: 48,
            n_along: 150,
            bend: 2.0,
            n_folds: 8,
            fold_depth: 0.15,
            n_polyps: 3,
            polyp_radius: 0.25,
            polyp_height: 0.25,
            handles: 0,
            span: 2,
            min_separation: 10,
            seed: 1,
        }
    }
}

impl ColonParams {
    /// Defaults sized for `faces` triangles (aspect of the default grid kept: `n_along ≈
    /// 3·n_around`), with `handles` handles and `seed`.
    pub fn with_faces(faces: usize, handles: usize, seed: u64) -> ColonParams {
        let n_around = (((faces as f64) / 6.0).sqrt().round() as usize).max(12);
        let n_along = (faces / (2 * n_around)).max(12);
        ColonParams { n_around, n_along, handles, seed, ..Default::default() }
    }
}

/// One inserted handle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HandleSite {
    /// Centroid of the handle's own vertices (the tube and its two feet).
    pub centroid: [f64; 3],
    /// `true` for a bridge (outside), `false` for a tunnel (inside).
    pub bridge: bool,
    /// Grid cells `[i, j]` of the two feet (around, along).
    pub feet: [[usize; 2]; 2],
    /// The vertices created for the handle's tube (not on the grid).
    pub tube_vertices: Vec<u32>,
    /// The 8 grid vertices of the two feet.
    pub foot_vertices: Vec<u32>,
}

/// One polyp.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PolypSite {
    /// Position of the polyp's top.
    pub center: [f64; 3],
    /// Grid location `[i, j]`.
    pub cell: [usize; 2],
    /// Radius (σ of the bump).
    pub radius: f64,
    /// Height of the bump.
    pub height: f64,
}

/// A synthetic colon and where its handles and polyps are.
#[derive(Debug, Clone)]
pub struct Colon {
    /// The mesh (genus = number of handles, two boundary loops).
    pub mesh: Mesh,
    /// The inserted handles.
    pub handles: Vec<HandleSite>,
    /// The polyps.
    pub polyps: Vec<PolypSite>,
    /// `n_around` of the grid (grid vertex `(i, j)` is `j·n_around + i`).
    pub n_around: usize,
    /// `n_along` of the grid.
    pub n_along: usize,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}
fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = norm(a);
    if n > 0.0 {
        scale(a, 1.0 / n)
    } else {
        a
    }
}

/// Generate a synthetic colon (see the module docs). Errors: [`HddError::InvalidParameter`]
/// for a grid too small for the requested handles/polyps or non-finite sizes;
/// [`HddError::Mesh`] if the construction were not a manifold (a bug, caught by the
/// half-edge construction); the genus and boundary count are verified.
pub fn synthetic_colon(p: &ColonParams) -> Result<Colon, HddError> {
    let bad = |m: String| Err(HddError::InvalidParameter(m));
    if p.n_around < 8 || p.n_along < 8 {
        return bad(format!("grid {}x{} too small (at least 8x8)", p.n_around, p.n_along));
    }
    for (name, v) in [
        ("length", p.length),
        ("radius", p.radius),
        ("bend", p.bend),
        ("fold_depth", p.fold_depth),
        ("polyp_radius", p.polyp_radius),
        ("polyp_height", p.polyp_height),
    ] {
        if !v.is_finite() || v < 0.0 {
            return bad(format!("{name} = {v} must be finite and non-negative"));
        }
    }
    if p.length <= 0.0 || p.radius <= 0.0 || p.fold_depth >= 0.9 {
        return bad("length and radius must be positive, fold_depth < 0.9".into());
    }
    let (na, nl) = (p.n_around, p.n_along);
    let mut rng = ChaCha8Rng::seed_from_u64(p.seed);
    // sites: handles occupy cells (i, j) .. (i, j + span + 1); polyps one cell
    let margin = (p.min_separation / 2).max(3);
    let jmax = nl.saturating_sub(margin + p.span + 2);
    if jmax <= margin {
        return bad(format!("the tube has {nl} rows: too short for handles of span {} and margin {margin}", p.span));
    }
    let dist = |a: [usize; 2], b: [usize; 2]| -> usize {
        let di = a[0].abs_diff(b[0]);
        let di = di.min(na - di);
        di.max(a[1].abs_diff(b[1]))
    };
    let mut occupied: Vec<[usize; 2]> = Vec::new(); // representative cells (both ends for handles)
    let far = |c: [usize; 2], occ: &[[usize; 2]]| occ.iter().all(|&o| dist(c, o) >= p.min_separation);
    let mut handle_cells = Vec::with_capacity(p.handles);
    let mut tries = 0usize;
    while handle_cells.len() < p.handles {
        tries += 1;
        if tries > 200_000 {
            return bad(format!(
                "could not place {} handles {} cells apart on a {na}x{nl} grid (placed {})",
                p.handles,
                p.min_separation,
                handle_cells.len()
            ));
        }
        let i = rng.random_range(0..na);
        let j = rng.random_range(margin..jmax);
        let a = [i, j];
        let b = [i, j + p.span + 1];
        if far(a, &occupied) && far(b, &occupied) {
            occupied.push(a);
            occupied.push(b);
            handle_cells.push((a, rng.random_bool(0.5)));
        }
    }
    let mut polyp_cells = Vec::with_capacity(p.n_polyps);
    tries = 0;
    while polyp_cells.len() < p.n_polyps {
        tries += 1;
        if tries > 200_000 {
            return bad(format!("could not place {} polyps away from the handles", p.n_polyps));
        }
        let c = [rng.random_range(0..na), rng.random_range(margin..nl - margin)];
        if far(c, &occupied) {
            occupied.push(c);
            polyp_cells.push(c);
        }
    }
    // geometry
    let l = p.length;
    let centre = |x: f64| [x, p.bend * (2.0 * PI * x / l).sin(), 0.0];
    let tangent = |x: f64| unit([1.0, p.bend * 2.0 * PI / l * (2.0 * PI * x / l).cos(), 0.0]);
    let theta = |i: usize| 2.0 * PI * i as f64 / na as f64;
    let xpos = |j: usize| l * j as f64 / nl as f64;
    let cell_len = l / nl as f64;
    let polyp_xy: Vec<(f64, f64)> =
        polyp_cells.iter().map(|c| (theta(c[0]) + PI / na as f64, xpos(c[1]) + 0.5 * cell_len)).collect();
    let radius = |x: f64, th: f64| -> f64 {
        let fold_period = l / p.n_folds.max(1) as f64;
        let mut r = p.radius;
        if p.n_folds > 0 {
            let ph = (x / fold_period).fract() - 0.5;
            r *= 1.0 - p.fold_depth * (-(ph / 0.08).powi(2)).exp();
        }
        for &(pt, px) in &polyp_xy {
            let mut dt = (th - pt).rem_euclid(2.0 * PI);
            if dt > PI {
                dt -= 2.0 * PI;
            }
            let d2 = (p.radius * dt).powi(2) + (x - px).powi(2);
            r += p.polyp_height * (-d2 / (2.0 * p.polyp_radius * p.polyp_radius)).exp();
        }
        r
    };
    let point = |x: f64, th: f64| -> [f64; 3] {
        let t = tangent(x);
        let n = [-t[1], t[0], 0.0];
        let b = [0.0, 0.0, 1.0];
        let r = radius(x, th);
        add(centre(x), add(scale(n, r * th.cos()), scale(b, r * th.sin())))
    };
    let vid = |i: usize, j: usize| (j * na + (i % na)) as u32;
    let mut pos: Vec<[f64; 3]> = Vec::with_capacity(na * (nl + 1));
    for j in 0..=nl {
        for i in 0..na {
            pos.push(point(xpos(j), theta(i)));
        }
    }
    // quads, minus the handle feet
    let mut removed = vec![false; na * nl];
    for (a, _) in &handle_cells {
        removed[a[1] * na + a[0]] = true;
        removed[(a[1] + p.span + 1) * na + a[0]] = true;
    }
    let mut tris: Vec<[u32; 3]> = Vec::with_capacity(2 * na * nl + 8 * (p.span + 2) * p.handles);
    for j in 0..nl {
        for i in 0..na {
            if removed[j * na + i] {
                continue;
            }
            let (v00, v10, v11, v01) = (vid(i, j), vid(i + 1, j), vid(i + 1, j + 1), vid(i, j + 1));
            tris.push([v00, v10, v11]);
            tris.push([v00, v11, v01]);
        }
    }
    let mut handles = Vec::with_capacity(handle_cells.len());
    for &(a, bridge) in &handle_cells {
        let (i, ja) = (a[0], a[1]);
        let jb = ja + p.span + 1;
        // quad corners, counter-clockwise seen from outside
        let qa = [vid(i, ja), vid(i + 1, ja), vid(i + 1, ja + 1), vid(i, ja + 1)];
        let qb = [vid(i, jb), vid(i + 1, jb), vid(i + 1, jb + 1), vid(i, jb + 1)];
        let ctr = |q: &[u32; 4]| scale(q.iter().fold([0.0; 3], |s, &v| add(s, pos[v as usize])), 0.25);
        let (ca, cb) = (ctr(&qa), ctr(&qb));
        let u = unit(sub(pos[qa[1] as usize], pos[qa[0] as usize]));
        let along = unit(sub(cb, ca));
        let nrm = unit(cross(u, along));
        let side = if bridge { 1.0 } else { -1.0 };
        let half = 0.5 * norm(sub(pos[qa[1] as usize], pos[qa[0] as usize]));
        let gap = norm(sub(cb, ca));
        let height = side * (0.5 * gap).max(2.0 * half);
        // corner angles of qa in the (u, along) frame: a0 (-,-), a1 (+,-), a2 (+,+), a3 (-,+)
        let phi = [1.25 * PI, 1.75 * PI, 0.25 * PI, 0.75 * PI];
        let m = p.span + 1; // intermediate rings
        let mut rings: Vec<[u32; 4]> = vec![qa];
        let mut tube = Vec::new();
        for t in 1..=m {
            let s = t as f64 / (m + 1) as f64;
            let c = add(add(scale(ca, 1.0 - s), scale(cb, s)), scale(nrm, height * (PI * s).sin()));
            // cross-section plane: u and v(s) rotating from `along` to `-along` through the normal
            let v = add(scale(along, (PI * s).cos()), scale(nrm, side * (PI * s).sin()));
            let w = half * std::f64::consts::SQRT_2 * 0.8;
            let mut ring = [0u32; 4];
            for k in 0..4 {
                let q = add(c, add(scale(u, w * phi[k].cos()), scale(v, w * phi[k].sin())));
                ring[k] = pos.len() as u32;
                tube.push(ring[k]);
                pos.push(q);
            }
            rings.push(ring);
        }
        // the far foot, reversed: a_k ↔ b_{3-k}
        rings.push([qb[3], qb[2], qb[1], qb[0]]);
        for r in 0..rings.len() - 1 {
            let (p0, p1) = (rings[r], rings[r + 1]);
            for k in 0..4 {
                let k1 = (k + 1) % 4;
                // the far ring lists the far foot reversed, so its edges run b_j → b_{j+1}, the
                // twins of the surrounding faces' half-edges: the same pattern serves all segments
                tris.push([p0[k], p0[k1], p1[k1]]);
                tris.push([p0[k], p1[k1], p1[k]]);
            }
        }
        let mut own: Vec<u32> = tube.clone();
        own.extend(qa);
        own.extend(qb);
        let centroid = scale(own.iter().fold([0.0; 3], |s, &v| add(s, pos[v as usize])), 1.0 / own.len() as f64);
        let mut feet = qa.to_vec();
        feet.extend(qb);
        handles.push(HandleSite { centroid, bridge, feet: [[i, ja], [i, jb]], tube_vertices: tube, foot_vertices: feet });
    }
    let polyps = polyp_cells
        .iter()
        .zip(&polyp_xy)
        .map(|(c, &(th, x))| PolypSite { center: point(x, th), cell: *c, radius: p.polyp_radius, height: p.polyp_height })
        .collect();
    let mesh = Mesh::new(pos, tris)?;
    let he = HalfEdgeMesh::new(&mesh)?;
    let (g, b) = (he.genus(), he.boundary_loops().len());
    if g != Some(p.handles) || b != 2 || he.n_components() != 1 {
        return Err(HddError::InvalidParameter(format!(
            "internal: generated colon has genus {g:?}, {b} boundaries, {} components (expected genus {}, 2, 1)",
            he.n_components(),
            p.handles
        )));
    }
    Ok(Colon { mesh, handles, polyps, n_around: na, n_along: nl })
}
