//! Deterministic built-in meshes.
//!
//! Every generator returns a valid, edge- and vertex-manifold [`Mesh`] whose triangles are
//! counter-clockwise seen from outside (closed surfaces) or from `+z` (planar domains), with
//! no unreferenced vertex, so [`crate::HalfEdgeMesh::new`] always accepts it. The output
//! depends only on the arguments (no randomness, no hash-map iteration order). Each
//! generator documents its exact vertex and face counts; bad parameters (too small, not
//! finite, a face count above [`MAX_FACES`]) are reported as a [`GenerateError`] naming the
//! parameter.
//!
//! | generator | χ | genus | boundaries |
//! |---|---|---|---|
//! | [`icosphere`] | 2 | 0 | 0 |
//! | [`torus`] | 0 | 1 | 0 |
//! | [`genus_surface`] | 2 − 2g | g | 0 |
//! | [`disk`] | 1 | 0 | 1 |
//! | [`annulus`] | 0 | 0 | 2 |
//! | [`disk_with_holes`] | 1 − k | 0 | k + 1 |
//! | [`open_cylinder`] | 0 | 0 | 2 |
use super::{Mesh, MeshError};
use std::collections::HashMap;
use std::f64::consts::PI;
use thiserror::Error;

/// The largest face count a generator will build (about 1.6 GB of connectivity).
pub const MAX_FACES: u64 = 20_000_000;

/// Errors of the built-in mesh generators.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum GenerateError {
    /// A parameter is out of its documented range.
    #[error("parameter {name} = {value}: {reason}")]
    BadParameter {
        /// The parameter's name as in the function signature.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What is required of it.
        reason: &'static str,
    },
    /// The requested mesh would have more than [`MAX_FACES`] faces.
    #[error("requested mesh has {faces} faces, more than the limit {limit}")]
    TooLarge {
        /// Face count the parameters ask for.
        faces: u64,
        /// [`MAX_FACES`].
        limit: u64,
    },
    /// Building the mesh failed (never expected; reported instead of panicking).
    #[error(transparent)]
    Mesh(#[from] MeshError),
}

fn bad(name: &'static str, value: f64, reason: &'static str) -> GenerateError {
    GenerateError::BadParameter { name, value, reason }
}

/// Saturating product of counts (a parameter overflow must not wrap around).
fn prod(xs: &[u64]) -> u64 {
    xs.iter().fold(1u64, |a, &x| a.saturating_mul(x))
}

fn check_faces(faces: u64) -> Result<(), GenerateError> {
    if faces > MAX_FACES {
        Err(GenerateError::TooLarge { faces, limit: MAX_FACES })
    } else {
        Ok(())
    }
}

fn positive_finite(name: &'static str, x: f64) -> Result<(), GenerateError> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(bad(name, x, "must be finite and > 0"))
    }
}

fn normalize(p: [f64; 3]) -> [f64; 3] {
    let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    [p[0] / n, p[1] / n, p[2] / n]
}

/// Geodesic icosphere on the unit sphere: the icosahedron, each triangle split `subdivisions`
/// times into four (edge midpoints pushed to the sphere after each level).
///
/// Counts: `V = 10·4^s + 2`, `F = 20·4^s` (s = 0: 12 / 20; s = 3: 642 / 1280;
/// s = 5: 10242 / 20480; s = 7: 163842 / 327680). Closed, genus 0. Requires `s ≤ 9`.
pub fn icosphere(subdivisions: u32) -> Result<Mesh, GenerateError> {
    if subdivisions > 9 {
        return Err(bad("subdivisions", subdivisions as f64, "must be at most 9"));
    }
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut pos: Vec<[f64; 3]> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|&p| normalize(p))
    .collect();
    let mut tris: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        // Midpoint ids are assigned in face order, so the result is deterministic; the
        // map is only used for look-ups.
        let mut mid: HashMap<(u32, u32), u32> = HashMap::with_capacity(tris.len() * 3 / 2);
        let mut next = Vec::with_capacity(tris.len() * 4);
        for t in &tris {
            let mut m = [0u32; 3];
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let key = (a.min(b), a.max(b));
                m[k] = *mid.entry(key).or_insert_with(|| {
                    let (pa, pb) = (pos[a as usize], pos[b as usize]);
                    pos.push(normalize([
                        0.5 * (pa[0] + pb[0]),
                        0.5 * (pa[1] + pb[1]),
                        0.5 * (pa[2] + pb[2]),
                    ]));
                    (pos.len() - 1) as u32
                });
            }
            // m[0] on (t0,t1), m[1] on (t1,t2), m[2] on (t2,t0)
            next.push([t[0], m[0], m[2]]);
            next.push([t[1], m[1], m[0]]);
            next.push([t[2], m[2], m[1]]);
            next.push([m[0], m[1], m[2]]);
        }
        tris = next;
    }
    Ok(Mesh::new(pos, tris)?)
}

/// Torus of revolution about the z axis: the tube circle of radius `minor_r` centred at
/// distance `major_r` from the axis, sampled at `n_major` angles around the axis and
/// `n_minor` around the tube, each grid quad split into two triangles.
///
/// Vertex `(i, j)` (index `i·n_minor + j`) is at `((R + r cos v) cos u, (R + r cos v) sin u,
/// r sin v)` with `u = 2πi/n_major`, `v = 2πj/n_minor`. Counts: `V = n_major·n_minor`,
/// `F = 2·n_major·n_minor`. Closed, genus 1. Requires `0 < minor_r < major_r` and
/// `n_major, n_minor ≥ 3`.
pub fn torus(major_r: f64, minor_r: f64, n_major: usize, n_minor: usize) -> Result<Mesh, GenerateError> {
    positive_finite("major_r", major_r)?;
    positive_finite("minor_r", minor_r)?;
    if minor_r >= major_r {
        return Err(bad("minor_r", minor_r, "must be smaller than major_r (embedded torus)"));
    }
    if n_major < 3 {
        return Err(bad("n_major", n_major as f64, "must be at least 3"));
    }
    if n_minor < 3 {
        return Err(bad("n_minor", n_minor as f64, "must be at least 3"));
    }
    check_faces(prod(&[2, n_major as u64, n_minor as u64]))?;
    let (pos, tris) = torus_grid(major_r, minor_r, n_major, n_minor, 0.0);
    Ok(Mesh::new(pos, tris)?)
}

/// Torus grid centred at `(cx, 0, 0)`; vertex `(i, j)` has index `i·n_minor + j`.
fn torus_grid(big_r: f64, r: f64, nu: usize, nv: usize, cx: f64) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mut pos = Vec::with_capacity(nu * nv);
    for i in 0..nu {
        let u = 2.0 * PI * i as f64 / nu as f64;
        for j in 0..nv {
            let v = 2.0 * PI * j as f64 / nv as f64;
            let rho = big_r + r * v.cos();
            pos.push([cx + rho * u.cos(), rho * u.sin(), r * v.sin()]);
        }
    }
    let id = |i: usize, j: usize| ((i % nu) * nv + (j % nv)) as u32;
    let mut tris = Vec::with_capacity(2 * nu * nv);
    for i in 0..nu {
        for j in 0..nv {
            tris.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            tris.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    (pos, tris)
}

/// Triangulate the band between two closed rings of vertices by merging their angles.
///
/// `inner` and `outer` list `(vertex, angle)` with angles increasing in `[a0, a0 + 2π)`;
/// both rings should start near the same angle. Emits `inner.len() + outer.len()`
/// triangles, counter-clockwise when `outer` lies at the larger radius (in the plane with
/// normal `+z`).
fn zip_rings(inner: &[(u32, f64)], outer: &[(u32, f64)], tris: &mut Vec<[u32; 3]>) {
    let (ni, no) = (inner.len(), outer.len());
    let ang = |ring: &[(u32, f64)], k: usize| -> f64 {
        let n = ring.len();
        ring[k % n].1 + 2.0 * PI * (k / n) as f64
    };
    let (mut i, mut j) = (0usize, 0usize);
    while i < ni || j < no {
        let advance_outer = if i == ni {
            true
        } else if j == no {
            false
        } else {
            ang(outer, j + 1) <= ang(inner, i + 1)
        };
        if advance_outer {
            tris.push([inner[i % ni].0, outer[j % no].0, outer[(j + 1) % no].0]);
            j += 1;
        } else {
            tris.push([inner[i % ni].0, outer[j % no].0, inner[(i + 1) % ni].0]);
            i += 1;
        }
    }
}

/// The unit disk in the plane `z = 0`, triangulated by `rings` concentric rings: ring `k`
/// (1 ≤ k ≤ rings) has `6k` equally spaced vertices at radius `k/rings`, consecutive rings
/// are zipped by angle, and the centre vertex is fanned to ring 1. The vertex density is
/// uniform and the triangles are close to equilateral.
///
/// Counts: `V = 1 + 3·rings·(rings + 1)`, `F = 6·rings²` (rings = 4: 61 / 96; rings = 183:
/// 101017 / 200934; rings = 408: 500617 / 998784). One boundary loop (the `6·rings` vertices
/// of the last ring). Requires `rings ≥ 1`.
pub fn disk(rings: usize) -> Result<Mesh, GenerateError> {
    if rings < 1 {
        return Err(bad("rings", rings as f64, "must be at least 1"));
    }
    check_faces(prod(&[6, rings as u64, rings as u64]))?;
    let n = rings;
    let mut pos = vec![[0.0, 0.0, 0.0]];
    let mut tris = Vec::with_capacity(6 * n * n);
    let mut prev: Vec<(u32, f64)> = Vec::new();
    for k in 1..=n {
        let r = k as f64 / n as f64;
        let m = 6 * k;
        // odd rings are rotated by half a step so that rings do not line up radially
        let off = if k % 2 == 1 { 0.0 } else { 0.5 };
        let ring: Vec<(u32, f64)> = (0..m)
            .map(|j| {
                let a = 2.0 * PI * (j as f64 + off) / m as f64;
                pos.push([r * a.cos(), r * a.sin(), 0.0]);
                ((pos.len() - 1) as u32, a)
            })
            .collect();
        if k == 1 {
            for j in 0..m {
                tris.push([0, ring[j].0, ring[(j + 1) % m].0]);
            }
        } else {
            zip_rings(&prev, &ring, &mut tris);
        }
        prev = ring;
    }
    Ok(Mesh::new(pos, tris)?)
}

/// A planar annulus `r_inner ≤ |x| ≤ r_outer` in `z = 0`: `n_radial + 1` circles of
/// `n_angular` vertices each (radii equally spaced, odd circles rotated by half an angular
/// step), consecutive circles zipped by angle.
///
/// Counts: `V = n_angular·(n_radial + 1)`, `F = 2·n_angular·n_radial`. Two boundary loops.
/// For near-equilateral triangles (circles `√3/2` of the mean arc spacing apart) choose
/// `n_radial ≈ 2·n_angular·(r_outer − r_inner) / (√3·π·(r_outer + r_inner))`. Requires `0 < r_inner < r_outer`, `n_radial ≥ 1`,
/// `n_angular ≥ 3`.
pub fn annulus(r_inner: f64, r_outer: f64, n_radial: usize, n_angular: usize) -> Result<Mesh, GenerateError> {
    positive_finite("r_inner", r_inner)?;
    positive_finite("r_outer", r_outer)?;
    if r_inner >= r_outer {
        return Err(bad("r_inner", r_inner, "must be smaller than r_outer"));
    }
    if n_radial < 1 {
        return Err(bad("n_radial", n_radial as f64, "must be at least 1"));
    }
    if n_angular < 3 {
        return Err(bad("n_angular", n_angular as f64, "must be at least 3"));
    }
    check_faces(prod(&[2, n_angular as u64, n_radial as u64]))?;
    let mut pos = Vec::with_capacity(n_angular * (n_radial + 1));
    let mut tris = Vec::with_capacity(2 * n_angular * n_radial);
    let mut prev: Vec<(u32, f64)> = Vec::new();
    for j in 0..=n_radial {
        let r = r_inner + (r_outer - r_inner) * j as f64 / n_radial as f64;
        let off = if j % 2 == 1 { 0.5 } else { 0.0 };
        let ring: Vec<(u32, f64)> = (0..n_angular)
            .map(|i| {
                let a = 2.0 * PI * (i as f64 + off) / n_angular as f64;
                pos.push([r * a.cos(), r * a.sin(), 0.0]);
                ((pos.len() - 1) as u32, a)
            })
            .collect();
        if j > 0 {
            zip_rings(&prev, &ring, &mut tris);
        }
        prev = ring;
    }
    Ok(Mesh::new(pos, tris)?)
}

/// An open cylinder (a tube without caps) of the given radius about the z axis, from
/// `z = 0` to `z = height`: `n_up + 1` circles of `n_around` vertices (odd circles rotated by
/// half a step), zipped by angle, triangles facing outward (away from the axis).
///
/// Counts: `V = n_around·(n_up + 1)`, `F = 2·n_around·n_up`. Two boundary loops (the
/// circles at `z = 0` and `z = height`). For near-equilateral triangles choose
/// `n_up ≈ height·n_around / (√3·π·radius)` (rows `√3/2` of the arc spacing apart). Requires
/// `radius, height > 0`, `n_around ≥ 3`, `n_up ≥ 1`.
pub fn open_cylinder(radius: f64, height: f64, n_around: usize, n_up: usize) -> Result<Mesh, GenerateError> {
    positive_finite("radius", radius)?;
    positive_finite("height", height)?;
    if n_around < 3 {
        return Err(bad("n_around", n_around as f64, "must be at least 3"));
    }
    if n_up < 1 {
        return Err(bad("n_up", n_up as f64, "must be at least 1"));
    }
    check_faces(prod(&[2, n_around as u64, n_up as u64]))?;
    let mut pos = Vec::with_capacity(n_around * (n_up + 1));
    let mut rings: Vec<Vec<(u32, f64)>> = Vec::with_capacity(n_up + 1);
    for j in 0..=n_up {
        let z = height * j as f64 / n_up as f64;
        let off = if j % 2 == 1 { 0.5 } else { 0.0 };
        rings.push(
            (0..n_around)
                .map(|i| {
                    let a = 2.0 * PI * (i as f64 + off) / n_around as f64;
                    pos.push([radius * a.cos(), radius * a.sin(), z]);
                    ((pos.len() - 1) as u32, a)
                })
                .collect(),
        );
    }
    let mut tris = Vec::with_capacity(2 * n_around * n_up);
    for j in 0..n_up {
        // (angle, height) is negatively oriented for the outward normal, so the upper ring
        // plays the role of the inner ring of a planar band.
        zip_rings(&rings[j + 1], &rings[j], &mut tris);
    }
    Ok(Mesh::new(pos, tris)?)
}

/// Radius of the circular holes of [`disk_with_holes`] (each in a unit square cell).
pub const HOLE_RADIUS: f64 = 0.25;

/// Number of rings between a hole circle and its cell square in [`disk_with_holes`] for
/// `resolution` vertices per cell side: rings are spaced geometrically (ratio `2^{1/L}`) so
/// that the cells stay close to square.
pub fn disk_with_holes_layers(resolution: usize) -> usize {
    let m = resolution.max(1) as f64;
    let l = (2f64.ln() / (1.0 + PI / (2.0 * m)).ln()).round();
    (l as usize).max(1)
}

/// A planar genus-0 domain with `k + 1` boundaries: the rectangle `[0, k] × [0, 1]` in
/// `z = 0` with a circular hole of radius [`HOLE_RADIUS`] at the centre of each unit cell
/// `[i, i+1] × [0, 1]`. Each cell is an O-grid: `4·resolution` vertices on the hole circle
/// (equal angles) joined radially to `4·resolution` vertices equally spaced along the cell
/// square (`resolution` per side, corners included, shared with the neighbouring cell),
/// with `L =` [`disk_with_holes_layers`]`(resolution)` rings in between spaced
/// geometrically; each quad is split along its shorter diagonal.
///
/// Counts: `V = 4·k·resolution·L + 2·(k·resolution + 1) + (k + 1)·(resolution − 1)`,
/// `F = 8·k·resolution·L` (k = 2, resolution = 4: L = 2, 91 / 128; k = 3, resolution =
/// 100: L = 44, 53798 / 105600). `k = 0` returns [`disk`]`(resolution)`. Requires
/// `resolution ≥ 2`.
pub fn disk_with_holes(k: usize, resolution: usize) -> Result<Mesh, GenerateError> {
    if resolution < 2 {
        return Err(bad("resolution", resolution as f64, "must be at least 2"));
    }
    if k == 0 {
        return disk(resolution);
    }
    let m = resolution;
    let l = disk_with_holes_layers(m);
    check_faces(prod(&[8, k as u64, m as u64, l as u64]))?;
    let mut pos: Vec<[f64; 3]> = Vec::new();
    // Lattice points on the cell squares, keyed by integer coordinates (X, Y) in units of
    // 1/m: X in 0..=k·m, Y in 0..=m; created in a fixed order so ids are deterministic.
    let mut lattice: HashMap<(usize, usize), u32> = HashMap::new();
    for y in [0usize, m] {
        for x in 0..=k * m {
            lattice.insert((x, y), pos.len() as u32);
            pos.push([x as f64 / m as f64, y as f64 / m as f64, 0.0]);
        }
    }
    for c in 0..=k {
        for y in 1..m {
            lattice.insert((c * m, y), pos.len() as u32);
            pos.push([c as f64, y as f64 / m as f64, 0.0]);
        }
    }
    let n = 4 * m;
    let mut tris = Vec::with_capacity(8 * k * m * l);
    for c in 0..k {
        let (cx, cy) = (c as f64 + 0.5, 0.5);
        // square perimeter point a (counter-clockwise from the bottom-left corner)
        let square = |a: usize| -> (usize, usize) {
            let (s, q) = (a / m, a % m);
            match s {
                0 => (c * m + q, 0),
                1 => ((c + 1) * m, q),
                2 => ((c + 1) * m - q, m),
                _ => (c * m, m - q),
            }
        };
        // grid[j][a]: ring j (0 = hole circle, l = square), angular index a
        let mut grid: Vec<Vec<u32>> = Vec::with_capacity(l + 1);
        for j in 0..l {
            let t = 2f64.powf(j as f64 / l as f64) - 1.0;
            let ring = (0..n)
                .map(|a| {
                    let ang = -0.75 * PI + 2.0 * PI * a as f64 / n as f64;
                    let p0 = [cx + HOLE_RADIUS * ang.cos(), cy + HOLE_RADIUS * ang.sin()];
                    let (sx, sy) = square(a);
                    let p1 = [sx as f64 / m as f64, sy as f64 / m as f64];
                    pos.push([p0[0] + t * (p1[0] - p0[0]), p0[1] + t * (p1[1] - p0[1]), 0.0]);
                    (pos.len() - 1) as u32
                })
                .collect();
            grid.push(ring);
        }
        let mut outer = Vec::with_capacity(n);
        for a in 0..n {
            match lattice.get(&square(a)) {
                Some(&v) => outer.push(v),
                None => return Err(bad("resolution", m as f64, "internal lattice error")),
            }
        }
        grid.push(outer);
        for j in 0..l {
            for a in 0..n {
                let b = (a + 1) % n;
                let (p00, p10, p01, p11) = (grid[j][a], grid[j][b], grid[j + 1][a], grid[j + 1][b]);
                let d = |u: u32, v: u32| {
                    let (pu, pv) = (pos[u as usize], pos[v as usize]);
                    (pu[0] - pv[0]).powi(2) + (pu[1] - pv[1]).powi(2)
                };
                if d(p00, p11) <= d(p10, p01) {
                    tris.push([p00, p01, p11]);
                    tris.push([p00, p11, p10]);
                } else {
                    tris.push([p00, p01, p10]);
                    tris.push([p01, p11, p10]);
                }
            }
        }
    }
    Ok(Mesh::new(pos, tris)?)
}

/// Geometry of [`genus_surface`]: tori of major radius 1 and minor radius 0.4 with centres
/// `GENUS_SPACING` apart on the x axis.
pub const GENUS_SPACING: f64 = 3.2;

/// Parameters of [`genus_surface`] derived from its resolution (exposed for the documented
/// counts): `(n_major, n_minor, h_u, h_v, q)`.
pub fn genus_surface_params(resolution: usize) -> (usize, usize, usize, usize, usize) {
    let (big_r, r) = (1.0, 0.4);
    let nv = resolution.max(8);
    let nu = 2 * ((nv as f64 * big_r / (2.0 * r)).round() as usize).max(2);
    let hv = (nv / 8).max(1);
    let hu = ((hv as f64 * r * nu as f64 / ((big_r + r) * nv as f64)).round() as usize).max(1);
    let spacing = 2.0 * PI * r / nv as f64;
    let q = ((0.55 / spacing).round() as usize).max(1);
    (nu, nv, hu, hv, q)
}

/// A closed orientable surface of genus `g ≥ 1`, embedded in R³: `g` tori of revolution
/// (major radius 1, minor radius 0.4, axis z, centres at `x = i·`[`GENUS_SPACING`]) in a
/// row, each neighbouring pair joined by a straight tube: a small `2h_u × 2h_v` patch of
/// grid quads is removed around the outer equator of each torus facing its neighbour and
/// the two mirror-image patch boundaries (reflection in the plane half-way between the
/// tori) are joined by `q` rings of x-parallel segments. Each join is a connected sum, so
/// `χ = 2 − 2g`. `g = 1` is the plain torus.
///
/// With `(n_major, n_minor, h_u, h_v, q) =` [`genus_surface_params`]`(resolution)`
/// (`n_minor = max(resolution, 8)`, `n_major ≈ 2.5·n_minor` even, `h_v = n_minor/8`):
/// `V = g·n_major·n_minor − 2(g−1)(2h_u−1)(2h_v−1) + 4(g−1)(q−1)(h_u+h_v)`,
/// `F = 2g·n_major·n_minor − 16(g−1)·h_u·h_v + 8(g−1)·q·(h_u+h_v)`
/// (g = 2, resolution = 8: 326 / 656; g = 3, resolution = 16: 1980 / 3968; g = 2,
/// resolution = 200: 203966 / 407936).
/// The tubes meet the tori at a crease; elsewhere the triangles are those of the torus grid.
pub fn genus_surface(g: usize, resolution: usize) -> Result<Mesh, GenerateError> {
    if g < 1 {
        return Err(bad("g", g as f64, "must be at least 1 (use icosphere for genus 0)"));
    }
    if g > 64 {
        return Err(bad("g", g as f64, "must be at most 64"));
    }
    if resolution > 100_000 {
        return Err(bad("resolution", resolution as f64, "must be at most 100000"));
    }
    let (nu, nv, hu, hv, q) = genus_surface_params(resolution);
    let faces = prod(&[2, g as u64, nu as u64, nv as u64])
        .saturating_add(prod(&[8, g as u64 - 1, q as u64, (hu + hv) as u64]));
    check_faces(faces)?;
    let (big_r, r) = (1.0, 0.4);
    let per = nu * nv;
    let mut pos: Vec<[f64; 3]> = Vec::with_capacity(g * per);
    let mut faces_all: Vec<[u32; 3]> = Vec::with_capacity(g * 2 * per);
    // face index inside a torus grid: 2·(i·nv + j) + {0, 1}
    let wrap = |a: isize, n: usize| -> usize { a.rem_euclid(n as isize) as usize };
    for t in 0..g {
        let (p, tr) = torus_grid(big_r, r, nu, nv, t as f64 * GENUS_SPACING);
        let base = pos.len() as u32;
        pos.extend_from_slice(&p);
        // cells removed: around u = 0 (towards t+1) and around u = π (towards t−1)
        let mut removed = vec![false; per];
        let mut mark = |centre: isize| {
            for di in -(hu as isize)..(hu as isize) {
                for dj in -(hv as isize)..(hv as isize) {
                    removed[wrap(centre + di, nu) * nv + wrap(dj, nv)] = true;
                }
            }
        };
        if t + 1 < g {
            mark(0);
        }
        if t > 0 {
            mark((nu / 2) as isize);
        }
        for (fi, tri) in tr.iter().enumerate() {
            if !removed[fi / 2] {
                faces_all.push([tri[0] + base, tri[1] + base, tri[2] + base]);
            }
        }
    }
    // patch boundary loop of torus t around grid index `centre`, counter-clockwise in
    // (i, j) (= counter-clockwise seen from outside), as (i, j) pairs
    let patch_loop = |centre: isize| -> Vec<(usize, usize)> {
        let (hu, hv) = (hu as isize, hv as isize);
        let mut lp = Vec::with_capacity((4 * (hu + hv)) as usize);
        for di in -hu..hu {
            lp.push((centre + di, -hv));
        }
        for dj in -hv..hv {
            lp.push((centre + hu, dj));
        }
        for di in (-hu + 1..=hu).rev() {
            lp.push((centre + di, hv));
        }
        for dj in (-hv + 1..=hv).rev() {
            lp.push((centre - hu, dj));
        }
        lp.into_iter().map(|(i, j)| (wrap(i, nu), wrap(j, nv))).collect()
    };
    for t in 0..g.saturating_sub(1) {
        let lp = patch_loop(0);
        let n = lp.len();
        let a_ids: Vec<u32> = lp.iter().map(|&(i, j)| (t * per + i * nv + j) as u32).collect();
        // mirror of (i, j) on torus t+1: (nu/2 − i, j)
        let b_ids: Vec<u32> =
            lp.iter().map(|&(i, j)| ((t + 1) * per + wrap(nu as isize / 2 - i as isize, nu) * nv + j) as u32).collect();
        let mut rings: Vec<Vec<u32>> = vec![a_ids.clone()];
        for s in 1..q {
            let f = s as f64 / q as f64;
            let ring = (0..n)
                .map(|k| {
                    let (pa, pb) = (pos[a_ids[k] as usize], pos[b_ids[k] as usize]);
                    pos.push([pa[0] + f * (pb[0] - pa[0]), pa[1] + f * (pb[1] - pa[1]), pa[2] + f * (pb[2] - pa[2])]);
                    (pos.len() - 1) as u32
                })
                .collect();
            rings.push(ring);
        }
        rings.push(b_ids);
        for s in 0..q {
            for k in 0..n {
                let k1 = (k + 1) % n;
                let (r0, r1) = (&rings[s], &rings[s + 1]);
                faces_all.push([r0[k], r0[k1], r1[k1]]);
                faces_all.push([r0[k], r1[k1], r1[k]]);
            }
        }
    }
    // drop the vertices inside the removed patches and renumber in increasing order
    let mut used = vec![false; pos.len()];
    for f in &faces_all {
        for &v in f {
            used[v as usize] = true;
        }
    }
    let mut new_id = vec![u32::MAX; pos.len()];
    let mut new_pos = Vec::with_capacity(pos.len());
    for (v, &u) in used.iter().enumerate() {
        if u {
            new_id[v] = new_pos.len() as u32;
            new_pos.push(pos[v]);
        }
    }
    let tris = faces_all.iter().map(|f| [new_id[f[0] as usize], new_id[f[1] as usize], new_id[f[2] as usize]]).collect();
    Ok(Mesh::new(new_pos, tris)?)
}

/// One round of midpoint subdivision: every triangle `(a, b, c)` becomes `(a, ab, ca)`,
/// `(ab, b, bc)`, `(ca, bc, c)`, `(ab, bc, ca)` with new vertices at the edge midpoints
/// (numbered after the input vertices, in order of first use). The polyhedral surface is
/// unchanged (every new triangle is similar to its parent, halved); `V' = V + E`, `F' = 4F`.
/// Errors: [`GenerateError::TooLarge`] above [`MAX_FACES`].
pub fn midpoint_subdivide(mesh: &Mesh) -> Result<Mesh, GenerateError> {
    let faces = 4 * mesh.n_faces() as u64;
    if faces > MAX_FACES {
        return Err(GenerateError::TooLarge { faces, limit: MAX_FACES });
    }
    let mut pos = mesh.positions().to_vec();
    let mut mid: HashMap<(u32, u32), u32> = HashMap::with_capacity(3 * mesh.n_faces() / 2);
    let mut tris = Vec::with_capacity(4 * mesh.n_faces());
    let mut midpoint = |a: u32, b: u32, pos: &mut Vec<[f64; 3]>| -> u32 {
        *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
            let (p, q) = (pos[a as usize], pos[b as usize]);
            pos.push([0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1]), 0.5 * (p[2] + q[2])]);
            (pos.len() - 1) as u32
        })
    };
    for &[a, b, c] in mesh.triangles() {
        let (ab, bc, ca) = (midpoint(a, b, &mut pos), midpoint(b, c, &mut pos), midpoint(c, a, &mut pos));
        tris.extend_from_slice(&[[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
    }
    Ok(Mesh::new(pos, tris)?)
}
