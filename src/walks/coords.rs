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
//! ran: the boundary goes to the unit circle, the interior by the harmonic extension with the
//! network's own weights (`L_II f_I = W_IB f_B`, one factorization shared with the harmonic
//! measure) — for cotangent weights the discrete harmonic map of `maps::harmonic` (Eq. 4.8),
//! for uniform weights Tutte's embedding (an embedding for positive weights and a convex
//! boundary: no folds) — then ALG1 runs in the disk and the estimate is mapped back:
//!
//! * TM: the boundary loop by arc length; back by point location in the image mesh and
//!   barycentric interpolation of the surface positions;
//! * UDG (no faces, a band of boundary sensors): the sensors by their angle about the band's
//!   centroid in its best-fit plane ([`band_angles`]); back by an affine least-squares fit of
//!   the positions over the [`LOCAL_FIT_NODES`] nodes nearest to the estimate in the disk.
//!
//! One boundary loop / one band (disk topology) only; with holes use the planar coordinates
//! (harmonic for Brownian motion, every boundary monitored).
use super::harmonic_measure::HarmonicMeasure;
use super::multi::FaceLocator;
use super::{Network, WalksError};
use crate::exact::{orient2d, Sign};

/// Nodes in the local affine fit that maps a disk point back to a UDG's coordinates
/// ([`MapBack::LocalAffine`]). Terrain UDG (1000 nodes, 100 messages, 100 sources;
/// `tests/walks_coords.rs`): k = 6 / 8 / 12 / 20 / 40 give ALG1 Error_ave 0.118 / 0.110 /
/// 0.106 / 0.095 / 0.093 and map-back bias (the exact exit mean mapped back, mean distance to
/// the source) 0.012 / 0.016 / 0.019 / 0.024 / 0.034: a larger fit averages the node-level
/// noise of the harmonic coordinates, a smaller one bends with the surface; 20 (twice the
/// mean degree) is taken.
pub const LOCAL_FIT_NODES: usize = 20;

/// How a disk point is mapped back to the network's coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MapBack {
    /// TM: point location in the image mesh, barycentric interpolation of the corners.
    Faces,
    /// UDG (no faces): affine least squares `p ≈ p₀ + A (uv − w)` over the
    /// [`LOCAL_FIT_NODES`] nodes nearest to `w` in disk coordinates; the estimate is `p₀`.
    LocalAffine,
}

#[derive(Debug, Clone)]
enum Back {
    Faces(FaceLocator),
    LocalAffine { k: usize },
}

/// Harmonic disk coordinates of a network (one boundary loop or one boundary band).
#[derive(Debug, Clone)]
pub struct DiskCoordinates {
    /// Image of every node in the unit disk (`z = 0`).
    pub uv: Vec<[f64; 3]>,
    back: Back,
}

impl DiskCoordinates {
    /// The boundary onto the unit circle, the interior by the harmonic extension of the walk.
    ///
    /// * TM: the boundary loop by 3D arc length (counter-clockwise from the lowest boundary
    ///   id); map back through the image mesh ([`MapBack::Faces`]).
    /// * UDG (no faces): the boundary sensors by their angle about the band's centroid in the
    ///   band's best-fit plane ([`band_angles`]); map back by the local affine fit
    ///   ([`MapBack::LocalAffine`]).
    ///
    /// Errors for a TM whose boundary is not one loop and for a UDG whose sensors do not form
    /// one band around their centroid (holes).
    pub fn new(hm: &HarmonicMeasure) -> Result<DiskCoordinates, WalksError> {
        let net = hm.network();
        if net.faces.is_empty() {
            let angles = band_angles(net)?;
            return DiskCoordinates::from_boundary_angles(hm, &angles);
        }
        let lp = boundary_loop(net)?;
        let mut cum = vec![0.0; lp.len() + 1];
        for i in 0..lp.len() {
            let (a, b) = (net.positions[lp[i]], net.positions[lp[(i + 1) % lp.len()]]);
            cum[i + 1] = cum[i] + ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
        }
        let total = cum[lp.len()];
        let mut angles = vec![0.0; net.boundary.len()];
        for (i, &b) in lp.iter().enumerate() {
            angles[net.local[b]] = 2.0 * std::f64::consts::PI * cum[i] / total;
        }
        DiskCoordinates::from_boundary_angles(hm, &angles)
    }

    /// Disk coordinates from given boundary angles (one per boundary node, in
    /// [`Network::boundary`] order): `f(b) = e^{iθ_b}`, `L_II f_I = W_IB f_B` (two solves with
    /// the factorization of `hm`). Map back by faces for a TM, by the local affine fit for a
    /// UDG. Errors naming the node of a non-finite angle.
    pub fn from_boundary_angles(hm: &HarmonicMeasure, angles: &[f64]) -> Result<DiskCoordinates, WalksError> {
        let net = hm.network();
        if angles.len() != net.boundary.len() {
            return Err(WalksError::BadParameter { name: "boundary angles".into(), value: angles.len() as f64, why: format!("need one per boundary node ({})", net.boundary.len()) });
        }
        if let Some(k) = angles.iter().position(|t| !t.is_finite()) {
            return Err(WalksError::BadNode { node: net.boundary[k], why: "boundary angle is not finite".into() });
        }
        let gu: Vec<f64> = angles.iter().map(|t| t.cos()).collect();
        let gv: Vec<f64> = angles.iter().map(|t| t.sin()).collect();
        let fu = hm.harmonic_extension(&gu)?;
        let fv = hm.harmonic_extension(&gv)?;
        let mut uv = vec![[0.0; 3]; net.n_nodes()];
        for (k, &b) in net.boundary.iter().enumerate() {
            uv[b] = [gu[k], gv[k], 0.0];
        }
        for (k, &v) in net.interior.iter().enumerate() {
            uv[v] = [fu[k], fv[k], 0.0];
        }
        let back = if net.faces.is_empty() {
            if net.n_nodes() < 3 {
                return Err(WalksError::Degenerate("the local affine map back needs at least 3 nodes".into()));
            }
            Back::LocalAffine { k: LOCAL_FIT_NODES.min(net.n_nodes()) }
        } else {
            Back::Faces(FaceLocator::from_parts(&uv, &net.faces)?)
        };
        Ok(DiskCoordinates { uv, back })
    }

    /// The same coordinates with `k` nodes (at least 3) in the local affine map back (UDG;
    /// no effect on a TM).
    pub fn with_fit_nodes(mut self, k: usize) -> DiskCoordinates {
        if let Back::LocalAffine { k: kk } = &mut self.back {
            *kk = k.clamp(3, self.uv.len());
        }
        self
    }

    /// How [`Self::to_surface`] maps a disk point back.
    pub fn map_back(&self) -> MapBack {
        match self.back {
            Back::Faces(_) => MapBack::Faces,
            Back::LocalAffine { .. } => MapBack::LocalAffine,
        }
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

    /// The point of the network's coordinates whose disk image is `w`: barycentric
    /// interpolation in the image face (TM), or the local affine fit (UDG). `None` outside
    /// the image mesh, for a non-finite `w`, or when the nearest nodes are collinear in the
    /// disk (decided by `orient2d`).
    pub fn to_surface(&self, net: &Network, w: [f64; 2]) -> Option<[f64; 3]> {
        match &self.back {
            Back::Faces(loc) => {
                let (f, bary) = loc.locate_in(&self.uv, &net.faces, w[0], w[1])?;
                let t = net.faces[f];
                let mut p = [0.0; 3];
                for i in 0..3 {
                    for d in 0..3 {
                        p[d] += bary[i] * net.positions[t[i] as usize][d];
                    }
                }
                Some(p)
            }
            Back::LocalAffine { k } => local_affine(&self.uv, &net.positions, w, *k),
        }
    }
}

/// Affine least squares `p_i ≈ p₀ + A (uv_i − w)` over the `k` nodes nearest to `w` in disk
/// coordinates (squared distance, ties by node id: deterministic); returns `p₀`. `None` when
/// `w` is not finite or the `k` nodes are collinear in the disk (no triple with
/// `orient2d ≠ 0`: the normal equations are singular).
fn local_affine(uv: &[[f64; 3]], pos: &[[f64; 3]], w: [f64; 2], k: usize) -> Option<[f64; 3]> {
    if !(w[0].is_finite() && w[1].is_finite()) || uv.len() < 3 {
        return None;
    }
    let d2 = |i: usize| (uv[i][0] - w[0]).powi(2) + (uv[i][1] - w[1]).powi(2);
    let mut idx: Vec<usize> = (0..uv.len()).collect();
    let k = k.clamp(3, uv.len());
    let cmp = |a: &usize, b: &usize| d2(*a).total_cmp(&d2(*b)).then(a.cmp(b));
    if k < idx.len() {
        idx.select_nth_unstable_by(k - 1, cmp);
        idx.truncate(k);
    }
    idx.sort_by(cmp);
    // non-degeneracy, exactly: some triple (first node, a distinct node, a third) not collinear
    let a = [uv[idx[0]][0], uv[idx[0]][1]];
    let b = idx.iter().map(|&i| [uv[i][0], uv[i][1]]).find(|q| *q != a)?;
    idx.iter().find(|&&i| orient2d(a, b, [uv[i][0], uv[i][1]]) != Sign::Zero)?;
    let mut m = nalgebra::Matrix3::<f64>::zeros();
    let mut rhs = nalgebra::Matrix3::<f64>::zeros();
    for &i in &idx {
        let x = nalgebra::Vector3::new(1.0, uv[i][0] - w[0], uv[i][1] - w[1]);
        m += x * x.transpose();
        rhs += x * nalgebra::RowVector3::new(pos[i][0], pos[i][1], pos[i][2]);
    }
    let sol = m.lu().solve(&rhs)?;
    let p = [sol[(0, 0)], sol[(0, 1)], sol[(0, 2)]];
    p.iter().all(|c| c.is_finite()).then_some(p)
}

/// Angles of a UDG's boundary sensors (in [`Network::boundary`] order) about the centroid of
/// the sensors, in their best-fit plane (principal axes of the sensors' covariance: the two
/// largest span the plane). The band must be star-shaped about its centroid: with the sensors
/// in angular order, the distance from the centroid may change by at most `3 r` between
/// neighbours (`r` = the longest edge of the network, the UDG radius at most); a larger jump
/// means several bands (holes) or a rim that folds back, and is an error naming the sensor.
/// Needs at least 3 sensors spanning a plane.
pub fn band_angles(net: &Network) -> Result<Vec<f64>, WalksError> {
    let bs = &net.boundary;
    if bs.len() < 3 {
        return Err(WalksError::Degenerate(format!("{} boundary sensors: a band around the domain needs at least 3", bs.len())));
    }
    let mut c = [0.0; 3];
    for &b in bs {
        for d in 0..3 {
            c[d] += net.positions[b][d] / bs.len() as f64;
        }
    }
    let mut cov = nalgebra::Matrix3::<f64>::zeros();
    for &b in bs {
        let p = net.positions[b];
        let v = nalgebra::Vector3::new(p[0] - c[0], p[1] - c[1], p[2] - c[2]);
        cov += v * v.transpose();
    }
    let eig = nalgebra::SymmetricEigen::new(cov);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]).then(i.cmp(&j)));
    let (e1, e2) = (eig.eigenvectors.column(order[0]).into_owned(), eig.eigenvectors.column(order[1]).into_owned());
    let xy: Vec<[f64; 2]> = bs
        .iter()
        .map(|&b| {
            let p = net.positions[b];
            let v = nalgebra::Vector3::new(p[0] - c[0], p[1] - c[1], p[2] - c[2]);
            [v.dot(&e1), v.dot(&e2)]
        })
        .collect();
    // the sensors must span the plane (exactly: a triple with orient2d ≠ 0)
    let o = xy[0];
    let q = xy.iter().copied().find(|q| *q != o).ok_or_else(|| WalksError::Degenerate("every boundary sensor at one point".into()))?;
    if xy.iter().all(|&p| orient2d(o, q, p) == Sign::Zero) {
        return Err(WalksError::Degenerate("the boundary sensors are collinear: no band around the domain".into()));
    }
    let angles: Vec<f64> = xy.iter().map(|p| p[1].atan2(p[0])).collect();
    let r = longest_edge(net);
    // angular order about the centroid, decided exactly on the projected coordinates: the
    // half-plane (y > 0, or y = 0 < x: angle in [0, π)) first, then orient2d(0, p, q)
    let half = |p: [f64; 2]| match (Sign::of(p[1]), Sign::of(p[0])) {
        (Sign::Positive, _) | (Sign::Zero, Sign::Positive) => 0u8,
        (Sign::Zero, Sign::Zero) => 2,
        _ => 1,
    };
    let mut ord: Vec<usize> = (0..bs.len()).collect();
    ord.sort_by(|&i, &j| {
        let (p, q) = (xy[i], xy[j]);
        half(p).cmp(&half(q)).then_with(|| match orient2d([0.0, 0.0], p, q) {
            Sign::Positive => std::cmp::Ordering::Less,
            Sign::Negative => std::cmp::Ordering::Greater,
            Sign::Zero => i.cmp(&j),
        })
    });
    let rho = |i: usize| xy[i][0].hypot(xy[i][1]);
    for t in 0..ord.len() {
        let (i, j) = (ord[t], ord[(t + 1) % ord.len()]);
        if (rho(i) - rho(j)).abs() > 3.0 * r {
            return Err(WalksError::BadNode {
                node: bs[j],
                why: format!(
                    "boundary sensors {} and {} are neighbours in angle about the band's centroid but {:.3} and {:.3} from it (more than 3 r = {:.3} apart): the sensors do not form one band around the domain (holes, or a rim that is not star-shaped about its centroid)",
                    bs[i],
                    bs[j],
                    rho(i),
                    rho(j),
                    3.0 * r
                ),
            });
        }
    }
    Ok(angles)
}

/// The longest edge (3D) of a network.
fn longest_edge(net: &Network) -> f64 {
    let mut r = 0.0f64;
    for u in 0..net.n_nodes() {
        for (v, _) in net.row(u) {
            let (a, b) = (net.positions[u], net.positions[v]);
            r = r.max(((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt());
        }
    }
    r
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
        /// How `w` was mapped back (faces of a TM, the local affine fit on a UDG).
        map_back: MapBack,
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
///   ([`DiskCoordinates`]: located in the disk, mapped back to the surface through the image
///   mesh; §5.5);
/// * a non-planar UDG whose boundary sensors form one band around the domain
///   ([`band_angles`]): through its harmonic disk coordinates (sensors on the circle by their
///   angle in the band's best-fit plane), mapped back by the local affine fit
///   ([`MapBack::LocalAffine`]);
/// * otherwise [`WalksError::Alg1Unavailable`] saying why: a non-planar TM with holes and a
///   non-planar UDG whose sensors are not one band (holes): a circle-domain map of the walk
///   is not built — use the MLE, which needs no map.
pub fn alg1(hm: &HarmonicMeasure, counts: &[u64]) -> Result<Alg1, WalksError> {
    let net = hm.network();
    if is_planar(&net.positions) {
        return Ok(Alg1 { source: super::localize::integrate(net, counts)?, route: Alg1Route::Planar });
    }
    let disk = DiskCoordinates::new(hm).map_err(|e| {
        let what = if net.faces.is_empty() { "one band of boundary sensors around the domain" } else { "one boundary loop" };
        WalksError::Alg1Unavailable(format!("the network is not planar, and ALG1 through the disk coordinates of the walk needs {what} ({e}); a circle-domain map for surfaces with holes is not built. Use the maximum-likelihood method (mle)"))
    })?;
    alg1_in(&disk, net, counts)
}

/// ALG1 through given disk coordinates (built once, reused over many hit vectors).
pub fn alg1_in(disk: &DiskCoordinates, net: &Network, counts: &[u64]) -> Result<Alg1, WalksError> {
    let (source, w) = disk.integrate(net, counts)?;
    Ok(Alg1 { source, route: Alg1Route::Disk { w, map_back: disk.map_back() } })
}
