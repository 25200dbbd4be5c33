//! ALG1 through harmonic coordinates of the network's own walk (§5.4.2, §5.5 "Non-planar
//! domain").
//!
//! ALG1 estimates `f(z)` by `Σ_b f(b) ω'(b)` for any `f` whose value at `z` is the expected
//! value of `f` at the exit, i.e. any `f` *discrete-harmonic for the walk that ran*
//! (`f(v) = Σ_b ω_v(b) f(b)`). The chapter takes `f` = the planar coordinates (harmonic for
//! Brownian motion, and for the cotangent walk on a planar Delaunay mesh, Thm 5.12) or, on a
//! surface, the conformal map to the disk (Brownian motion is conformally invariant).
//! For the *uniform* walk neither is harmonic: the plain estimator is biased (measured 0.063
//! at |z| = 0.61 on the 1027-node disk). [`DiskCoordinates`] makes ALG1 exact for whatever walk
//! ran: the boundary loop goes to the unit circle by arc length, the interior by the harmonic
//! extension with the network's own weights (`L_II f_I = W_IB f_B`, one factorization shared
//! with the harmonic measure) — for cotangent weights the discrete harmonic map of
//! `maps::harmonic` (Eq. 4.8), for uniform weights Tutte's embedding (an embedding for
//! positive weights and a convex boundary: no folds) — then ALG1 runs in the disk and the
//! estimate is mapped back by point location in the image mesh and barycentric
//! interpolation of the surface positions. Single boundary loop (disk topology) only; with
//! holes use the planar coordinates (harmonic for Brownian motion, every boundary monitored).
use super::harmonic_measure::HarmonicMeasure;
use super::multi::FaceLocator;
use super::{Network, WalksError};

/// Harmonic disk coordinates of a TM network (one boundary loop).
#[derive(Debug, Clone)]
pub struct DiskCoordinates {
    /// Image of every node in the unit disk (`z = 0`).
    pub uv: Vec<[f64; 3]>,
    loc: FaceLocator,
}

impl DiskCoordinates {
    /// Boundary loop by 3D arc length onto the unit circle (counter-clockwise from the lowest
    /// boundary id), interior by the harmonic extension of the walk. Errors for a network
    /// without faces or whose boundary is not one loop.
    pub fn new(hm: &HarmonicMeasure) -> Result<DiskCoordinates, WalksError> {
        let net = hm.network();
        if net.faces.is_empty() {
            return Err(WalksError::BadParameter { name: "network".into(), value: 0.0, why: "disk coordinates need a TM network (faces)".into() });
        }
        let lp = boundary_loop(net)?;
        let mut cum = vec![0.0; lp.len() + 1];
        for i in 0..lp.len() {
            let (a, b) = (net.positions[lp[i]], net.positions[lp[(i + 1) % lp.len()]]);
            cum[i + 1] = cum[i] + ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
        }
        let total = cum[lp.len()];
        let mut gu = vec![0.0; net.boundary.len()];
        let mut gv = vec![0.0; net.boundary.len()];
        for (i, &b) in lp.iter().enumerate() {
            let t = 2.0 * std::f64::consts::PI * cum[i] / total;
            gu[net.local[b]] = t.cos();
            gv[net.local[b]] = t.sin();
        }
        let fu = hm.harmonic_extension(&gu)?;
        let fv = hm.harmonic_extension(&gv)?;
        let mut uv = vec![[0.0; 3]; net.n_nodes()];
        for (k, &b) in net.boundary.iter().enumerate() {
            uv[b] = [gu[k], gv[k], 0.0];
        }
        for (k, &v) in net.interior.iter().enumerate() {
            uv[v] = [fu[k], fv[k], 0.0];
        }
        let loc = FaceLocator::from_parts(&uv, &net.faces)?;
        Ok(DiskCoordinates { uv, loc })
    }

    /// ALG1 in the disk: `w = Σ_b f(b) c_b / Σ c_b`, mapped back to the surface. Returns
    /// `(surface point, disk point)`.
    pub fn integrate(&self, net: &Network, counts: &[u64]) -> Result<([f64; 3], [f64; 2]), WalksError> {
        if counts.len() != net.boundary.len() {
            return Err(WalksError::BadHits(format!("{} counts for {} boundary nodes", counts.len(), net.boundary.len())));
        }
        let n: u64 = counts.iter().sum();
        if n == 0 {
            return Err(WalksError::BadHits("no message was received".into()));
        }
        let mut w = [0.0; 2];
        for (k, &c) in counts.iter().enumerate() {
            let p = self.uv[net.boundary[k]];
            w[0] += c as f64 * p[0];
            w[1] += c as f64 * p[1];
        }
        let w = [w[0] / n as f64, w[1] / n as f64];
        Ok((self.to_surface(net, w).ok_or_else(|| WalksError::BadHits(format!("disk estimate {w:?} outside the image mesh")))?, w))
    }

    /// The surface point whose disk image is `w` (barycentric interpolation in the image face).
    pub fn to_surface(&self, net: &Network, w: [f64; 2]) -> Option<[f64; 3]> {
        let (f, bary) = self.loc.locate_in(&self.uv, &net.faces, w[0], w[1])?;
        let t = net.faces[f];
        let mut p = [0.0; 3];
        for i in 0..3 {
            for d in 0..3 {
                p[d] += bary[i] * net.positions[t[i] as usize][d];
            }
        }
        Some(p)
    }
}

/// The boundary loop of a TM network (boundary edges = edges of one face, chained in face
/// orientation, starting at the lowest boundary id). Errors unless it is one loop through
/// every boundary node.
fn boundary_loop(net: &Network) -> Result<Vec<usize>, WalksError> {
    use std::collections::HashMap;
    let mut count: HashMap<(u32, u32), usize> = HashMap::new();
    for t in &net.faces {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *count.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let mut next: HashMap<usize, usize> = HashMap::new();
    for t in &net.faces {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if count[&(a.min(b), a.max(b))] == 1 && next.insert(a as usize, b as usize).is_some() {
                return Err(WalksError::BadNode { node: a as usize, why: "boundary vertex with two outgoing boundary edges (not a disk)".into() });
            }
        }
    }
    let start = net.boundary[0];
    let mut lp = vec![start];
    let mut u = start;
    while let Some(&v) = next.get(&u) {
        if v == start {
            break;
        }
        lp.push(v);
        u = v;
        if lp.len() > net.boundary.len() {
            break;
        }
    }
    if lp.len() != net.boundary.len() || next.len() != net.boundary.len() {
        return Err(WalksError::Degenerate(format!("the boundary is not one loop ({} of {} boundary nodes on the loop from node {start}): disk coordinates need disk topology", lp.len(), net.boundary.len())));
    }
    Ok(lp)
}

/// The coordinates ALG1 integrated in.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case", tag = "route")]
pub enum Alg1Route {
    /// The node positions themselves (every node in one plane).
    Planar,
    /// The harmonic disk coordinates of the walk ([`DiskCoordinates`]); `w` is the estimate
    /// in the disk before it was mapped back.
    Disk {
        /// Disk estimate `Σ_b f(b) c_b / Σ c_b`.
        w: [f64; 2],
    },
}

/// An ALG1 estimate in the network's coordinates and the route that produced it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Alg1 {
    /// The source estimate, in the coordinates of [`Network::positions`].
    pub source: [f64; 3],
    /// Planar positions or the disk.
    pub route: Alg1Route,
}

/// True when every node lies in one plane, decided exactly: `orient3d(a, b, c, p) = 0` for
/// every node `p` against three nodes `a, b, c` spanning the largest triangle found from the
/// first node (`a`), the node farthest from it (`b`) and the node farthest from the line
/// `ab` (`c`); collinear or coincident point sets count as planar.
pub fn is_planar(positions: &[[f64; 3]]) -> bool {
    use crate::exact::{orient3d, Sign};
    let Some(&a) = positions.first() else { return true };
    let d2 = |p: [f64; 3], q: [f64; 3]| (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2);
    let b = *positions.iter().max_by(|p, q| d2(**p, a).total_cmp(&d2(**q, a))).unwrap_or(&a);
    let cross = |p: [f64; 3]| {
        let (u, v) = ([b[0] - a[0], b[1] - a[1], b[2] - a[2]], [p[0] - a[0], p[1] - a[1], p[2] - a[2]]);
        (u[1] * v[2] - u[2] * v[1]).powi(2) + (u[2] * v[0] - u[0] * v[2]).powi(2) + (u[0] * v[1] - u[1] * v[0]).powi(2)
    };
    let c = *positions.iter().max_by(|p, q| cross(**p).total_cmp(&cross(**q))).unwrap_or(&a);
    if !(cross(c) > 0.0) {
        return true;
    }
    positions.iter().all(|&p| orient3d(a, b, c, p) == Sign::Zero)
}

/// ALG1 (§5.4.2) in the network's coordinates, by the documented route:
///
/// * every node in one plane ([`is_planar`], exact): `Σ_b z_b ω'(b)` with the positions
///   ([`super::localize::integrate`]; holes included, every boundary node monitored);
/// * a non-planar TM network with one boundary loop: through its harmonic disk coordinates
///   ([`DiskCoordinates`]: located in the disk, mapped back to the surface; §5.5);
/// * otherwise [`WalksError::Alg1Unavailable`] saying why: a non-planar TM with holes (a
///   circle-domain map of the walk is not built) and a non-planar UDG (the disk coordinates
///   of the UDG's walk exist, but there are no faces to map a disk estimate back through, and
///   its boundary sensors form a band, not a loop to parametrize by arc length) — use the MLE,
///   which needs neither.
pub fn alg1(hm: &HarmonicMeasure, counts: &[u64]) -> Result<Alg1, WalksError> {
    let net = hm.network();
    if is_planar(&net.positions) {
        return Ok(Alg1 { source: super::localize::integrate(net, counts)?, route: Alg1Route::Planar });
    }
    if net.faces.is_empty() {
        return Err(WalksError::Alg1Unavailable(
            "the unit disk graph is not planar and has no faces: a disk estimate cannot be mapped back to the nodes' coordinates, and its boundary sensors form a band, not a loop to map to the circle; the raw 3D average of the hit sensors is not an estimator of the source (biased toward the boundary's convex hull). Use the maximum-likelihood method (mle)".into(),
        ));
    }
    let disk = DiskCoordinates::new(hm).map_err(|e| {
        WalksError::Alg1Unavailable(format!("the surface is not planar, and ALG1 through the conformal disk needs one boundary loop ({e}); a circle-domain map for surfaces with holes is not built. Use the maximum-likelihood method (mle)"))
    })?;
    let (source, w) = disk.integrate(net, counts)?;
    Ok(Alg1 { source, route: Alg1Route::Disk { w } })
}
