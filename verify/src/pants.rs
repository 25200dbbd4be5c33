//! Checks of hyperbolic pants decompositions and right-angled hexagons (dissertation §4.4.3,
//! §4.4.4, Alg. 4), on plain data: triangle lists, per-face hyperbolic side lengths,
//! polylines given as points on face sides, hexagon vertices in the Poincaré disk.
//!
//! Everything is re-derived here (its own hyperbolic trigonometry, its own Poincaré-disk
//! distances and angles, its own exact orientation test for the Klein-model convexity), so a
//! bug in the library's construction cannot hide behind the same bug in its checker.
//!
//! Conventions: curvature −1; per-face lengths `l[k]` opposite corner `k`; a right-angled
//! hexagon is given by its six vertices counter-clockwise in the Poincaré disk, side `k`
//! running from vertex `k` to vertex `k + 1`, and its *alternate sides* are sides 0, 2, 4.
use crate::check::Check;
use crate::exact::{orient2d, orient2d_exact, Sign};
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI};

// ---------------------------------------------------------------------------------------
// small complex arithmetic on [re, im]

type Z = [f64; 2];

fn add(a: Z, b: Z) -> Z {
    [a[0] + b[0], a[1] + b[1]]
}
fn sub(a: Z, b: Z) -> Z {
    [a[0] - b[0], a[1] - b[1]]
}
fn mul(a: Z, b: Z) -> Z {
    [a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0]]
}
fn conj(a: Z) -> Z {
    [a[0], -a[1]]
}
fn norm2(a: Z) -> f64 {
    a[0] * a[0] + a[1] * a[1]
}
fn div(a: Z, b: Z) -> Z {
    let d = norm2(b);
    let n = mul(a, conj(b));
    [n[0] / d, n[1] / d]
}
fn scale(a: Z, s: f64) -> Z {
    [a[0] * s, a[1] * s]
}

/// `(w − z)/(1 − z̄ w)`: the disk automorphism moving `z` to the origin, applied to `w`.
fn to_origin(z: Z, w: Z) -> Z {
    div(sub(w, z), sub([1.0, 0.0], mul(conj(z), w)))
}
/// Inverse of [`to_origin`]: `(u + z)/(1 + z̄ u)`.
fn from_origin(z: Z, u: Z) -> Z {
    div(add(u, z), add([1.0, 0.0], mul(conj(z), u)))
}

/// Poincaré-disk distance `2·atanh|(w − z)/(1 − z̄ w)|` (curvature −1).
pub fn disk_distance(z: Z, w: Z) -> f64 {
    let r = norm2(to_origin(z, w)).sqrt();
    if r >= 1.0 {
        return f64::INFINITY;
    }
    2.0 * r.atanh()
}

/// Direction (argument) at `z` of the geodesic from `z` to `w`.
fn direction(z: Z, w: Z) -> f64 {
    let u = to_origin(z, w);
    u[1].atan2(u[0])
}

/// The point at hyperbolic fraction `s` of the geodesic segment from `z` to `w`.
fn point_at(z: Z, w: Z, s: f64) -> Z {
    let u = to_origin(z, w);
    let r = norm2(u).sqrt();
    if r == 0.0 {
        return z;
    }
    let d = 2.0 * r.atanh();
    let t = (0.5 * s * d).tanh();
    from_origin(z, scale(u, t / r))
}

/// Angle in `[0, π]` between two directions.
fn angle_between(a: f64, b: f64) -> f64 {
    let mut d = (a - b).rem_euclid(2.0 * PI);
    if d > PI {
        d = 2.0 * PI - d;
    }
    d
}

/// The angle at the corner of side `a` from lengths (opposite side `a`, adjacent `b`, `c`),
/// by the hyperbolic half-angle formula `tan²(α/2) = sinh(s−b) sinh(s−c) / (sinh s sinh(s−a))`
/// (stable for small angles, unlike the cosine law).
fn corner_angle(a: f64, b: f64, c: f64) -> f64 {
    let s = 0.5 * (a + b + c);
    let num = (s - b).sinh() * (s - c).sinh();
    let den = s.sinh() * (s - a).sinh();
    if !(num >= 0.0 && den > 0.0) {
        return f64::NAN;
    }
    2.0 * (num / den).sqrt().atan()
}

/// The three corners of a hyperbolic triangle with per-face lengths `l` (opposite corner k),
/// laid out in the Poincaré disk: corner 0 at the origin, corner 1 on the positive real axis,
/// counter-clockwise. `None` when the lengths violate the triangle inequality.
pub fn layout_face(l: [f64; 3]) -> Option<[Z; 3]> {
    let alpha = corner_angle(l[0], l[1], l[2]);
    if !alpha.is_finite() {
        return None;
    }
    let r1 = (0.5 * l[2]).tanh();
    let r2 = (0.5 * l[1]).tanh();
    Some([[0.0, 0.0], [r1, 0.0], [r2 * alpha.cos(), r2 * alpha.sin()]])
}

/// Hyperbolic area of a triangle from its side lengths by the hyperbolic l'Huilier formula
/// `tan(A/4) = √(tanh(s/2) tanh((s−a)/2) tanh((s−b)/2) tanh((s−c)/2))` (well conditioned for
/// tiny and sliver triangles, unlike `π − Σ angles`); a triangle inequality violated by at
/// most 1e-12 (absolute: the rounding of side lengths of order 1 where a cut passes within
/// 1e-12 of a vertex and leaves a sliver) counts as a degenerate triangle (area 0), a larger
/// violation gives NaN.
pub fn triangle_area(l: [f64; 3]) -> f64 {
    let s = 0.5 * (l[0] + l[1] + l[2]);
    let d = [s - l[0], s - l[1], s - l[2]];
    if d.iter().any(|&x| !(x >= -1e-12)) || !(s > 0.0) {
        return f64::NAN;
    }
    let p = (0.5 * s).tanh() * d.iter().map(|&x| (0.5 * x.max(0.0)).tanh()).product::<f64>();
    4.0 * p.max(0.0).sqrt().atan()
}

/// Total hyperbolic area of faces with per-face lengths.
pub fn total_area(face_lengths: &[[f64; 3]]) -> f64 {
    face_lengths.iter().map(|&l| triangle_area(l)).sum()
}

// ---------------------------------------------------------------------------------------
// topology of a pants

/// Counts of a triangle list seen as a surface: `(χ, boundary loops, components)` over the
/// referenced vertices (plain re-derivation: edges by unordered vertex pair, boundary edges
/// in one face, loops by following boundary edges head to tail, components by union–find).
pub fn surface_counts(triangles: &[[u32; 3]]) -> (i64, usize, usize) {
    // (sorted vectors instead of hash maps: this runs on every pants and hexagon mesh, 100k+
    // faces on the benchmark surface)
    let mut verts: Vec<u32> = triangles.iter().flatten().copied().collect();
    verts.sort_unstable();
    verts.dedup();
    let index = |v: u32| verts.binary_search(&v).unwrap_or(0);
    let mut parent: Vec<usize> = (0..verts.len()).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    let key = |a: u32, b: u32| ((a.min(b) as u64) << 32) | a.max(b) as u64;
    let mut keys: Vec<u64> = Vec::with_capacity(3 * triangles.len());
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            keys.push(key(a, b));
            let (ra, rb) = (find(&mut parent, index(a)), find(&mut parent, index(b)));
            parent[ra] = rb;
        }
    }
    keys.sort_unstable();
    // edges by unordered pair; those in one face only are boundary edges
    let mut n_edges = 0usize;
    let mut single: Vec<u64> = Vec::new();
    let mut i = 0;
    while i < keys.len() {
        let mut j = i + 1;
        while j < keys.len() && keys[j] == keys[i] {
            j += 1;
        }
        n_edges += 1;
        if j - i == 1 {
            single.push(keys[i]);
        }
        i = j;
    }
    // boundary half-edges of the faces; the boundary runs the other way round: (b -> a)
    let mut directed: Vec<(u32, u32)> = Vec::with_capacity(single.len());
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if single.binary_search(&key(a, b)).is_ok() {
                directed.push((b, a));
            }
        }
    }
    directed.sort_unstable();
    let chi = verts.len() as i64 - n_edges as i64 + triangles.len() as i64;
    let mut comps: Vec<usize> = (0..verts.len()).map(|i| find(&mut parent, i)).collect();
    comps.sort_unstable();
    comps.dedup();
    // loops: follow successor pointers (a manifold boundary has one successor per vertex)
    let mut used = vec![false; directed.len()];
    let mut loops = 0;
    for s0 in 0..directed.len() {
        if used[s0] {
            continue;
        }
        loops += 1;
        let mut e = s0;
        loop {
            used[e] = true;
            let b = directed[e].1;
            let from = directed.partition_point(|x| x.0 < b);
            match (from..directed.len()).take_while(|&x| directed[x].0 == b).find(|&x| !used[x]) {
                Some(x) => e = x,
                None => break,
            }
        }
    }
    (chi, loops, comps.len())
}

/// A pair of pants is a connected genus-0 surface with three boundary loops: χ = −1,
/// 3 loops, 1 component. Value: `|χ + 1| + |loops − 3| + |components − 1|`, tolerance 0.
pub fn pants_topology(name: &str, triangles: &[[u32; 3]]) -> Check {
    let (chi, loops, comps) = surface_counts(triangles);
    let value = (chi + 1).unsigned_abs() as f64 + (loops as f64 - 3.0).abs() + (comps as f64 - 1.0).abs();
    Check::at_most(name, value, 0.0, format!("chi {chi}, {loops} boundary loops, {comps} components (pants: -1, 3, 1)"))
        .because("a pair of pants is a connected sphere with three holes: an integer count, no tolerance")
}

// ---------------------------------------------------------------------------------------
// geodesic polylines on a mesh

/// A point on a side of a face: the point at hyperbolic fraction `s` from corner `from` to
/// corner `to` (local corner indices 0..3 of the face).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SidePoint {
    /// Corner the fraction is measured from.
    pub from: usize,
    /// The other end of the side.
    pub to: usize,
    /// Hyperbolic arc-length fraction in `[0, 1]`.
    pub s: f64,
}

/// One straight piece of a polyline inside a face.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PolylineSegment {
    /// Global vertex ids of the face's corners (identify the shared side of consecutive
    /// segments).
    pub corners: [u32; 3],
    /// Per-face hyperbolic lengths, `l[k]` opposite corner `k`.
    pub lengths: [f64; 3],
    /// Where the polyline enters the face.
    pub entry: SidePoint,
    /// Where it leaves (the entry of the next segment, on the same side seen from the next face).
    pub exit: SidePoint,
}

/// Segment length (hyperbolic) from which a turning angle counts as well resolved in
/// [`PolylineReport::max_turning_conditioned`]: positions are known to ~1e-12, so directions
/// of segments this long to ~1e-8.
pub const WELL_CONDITIONED_SEGMENT: f64 = 1e-4;

/// What [`closed_polyline`] measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolylineReport {
    /// Hyperbolic length: sum of the segment lengths.
    pub length: f64,
    /// Largest turning angle `|θ_in + θ_out − π|` at a crossing (radians): the discrete
    /// geodesic curvature.
    pub max_turning: f64,
    /// Sum of the turning angles.
    pub total_turning: f64,
    /// Largest turning angle at a crossing whose two adjacent segments are both at least
    /// [`WELL_CONDITIONED_SEGMENT`] long (there the angle is resolved to ~1e-12/length).
    pub max_turning_conditioned: f64,
    /// Largest `turning × min(adjacent segment lengths)` (length units): the lateral offset a
    /// bend produces, well-conditioned even next to a vertex the curve passes very close to
    /// (where segments shrink to ~1e-9 and their directions are resolved only to ~1e-12/length).
    pub max_offset: f64,
    /// Largest mismatch of a crossing point seen from its two faces (fraction units).
    pub max_point_mismatch: f64,
    /// Number of segments.
    pub segments: usize,
    /// First malformed element, if any.
    pub problem: Option<String>,
}

/// Measure a closed polyline: its hyperbolic length and the turning angle at every crossing
/// (segment `i` exits where segment `i + 1` enters, cyclically). Each face is laid out
/// independently from its own lengths; at a crossing the angle between the incoming segment
/// and the shared side (towards its smaller vertex id) in the first face and between the
/// outgoing segment and that side in the second face sum to π exactly when the polyline is
/// straight there.
pub fn closed_polyline(segments: &[PolylineSegment]) -> PolylineReport {
    polyline(segments, true)
}

/// [`closed_polyline`] for an open (`closed = false`: no crossing between the last and the
/// first segment) or closed polyline.
pub fn polyline(segments: &[PolylineSegment], closed: bool) -> PolylineReport {
    let mut rep = PolylineReport {
        length: 0.0,
        max_turning: 0.0,
        total_turning: 0.0,
        max_turning_conditioned: 0.0,
        max_offset: 0.0,
        max_point_mismatch: 0.0,
        segments: segments.len(),
        problem: None,
    };
    if segments.is_empty() {
        rep.problem = Some("empty polyline".into());
        return rep;
    }
    let mut laid: Vec<([Z; 3], Z, Z)> = Vec::with_capacity(segments.len());
    let mut seg_len: Vec<f64> = Vec::with_capacity(segments.len());
    for (i, sg) in segments.iter().enumerate() {
        let bad = |p: &SidePoint| p.from > 2 || p.to > 2 || p.from == p.to || !(p.s >= 0.0 && p.s <= 1.0);
        if bad(&sg.entry) || bad(&sg.exit) {
            rep.problem = Some(format!("segment {i}: malformed side point"));
            return rep;
        }
        let Some(z) = layout_face(sg.lengths) else {
            rep.problem = Some(format!("segment {i}: face lengths {:?} violate the triangle inequality", sg.lengths));
            return rep;
        };
        let p = point_at(z[sg.entry.from], z[sg.entry.to], sg.entry.s);
        let q = point_at(z[sg.exit.from], z[sg.exit.to], sg.exit.s);
        rep.length += disk_distance(p, q);
        seg_len.push(disk_distance(p, q));
        laid.push((z, p, q));
    }
    let n = segments.len();
    let crossings = if closed { n } else { n - 1 };
    for i in 0..crossings {
        let j = (i + 1) % n;
        let (a, b) = (&segments[i], &segments[j]);
        let (za, _pa, qa) = laid[i];
        let (zb, _pb, qb) = laid[j];
        // the shared side, by global vertex ids
        let ea = [a.corners[a.exit.from], a.corners[a.exit.to]];
        let eb = [b.corners[b.entry.from], b.corners[b.entry.to]];
        if !(ea[0] == eb[1] && ea[1] == eb[0] || ea == eb) {
            rep.problem = Some(format!("segments {i} and {j} do not meet on a common side ({ea:?} vs {eb:?})"));
            return rep;
        }
        let r = ea[0].min(ea[1]);
        // fraction from r in both faces
        let sa = if ea[0] == r { a.exit.s } else { 1.0 - a.exit.s };
        let sb = if eb[0] == r { b.entry.s } else { 1.0 - b.entry.s };
        rep.max_point_mismatch = rep.max_point_mismatch.max((sa - sb).abs());
        let ra = if ea[0] == r { a.exit.from } else { a.exit.to };
        let rb = if eb[0] == r { b.entry.from } else { b.entry.to };
        let x_a = qa;
        let x_b = laid[j].1;
        let th_a = angle_between(direction(x_a, laid[i].1), direction(x_a, za[ra]));
        let th_b = angle_between(direction(x_b, qb), direction(x_b, zb[rb]));
        let turn = (th_a + th_b - PI).abs();
        if crate::worse(turn, rep.max_turning) {
            rep.max_turning = turn;
        }
        rep.total_turning += turn;
        let short = seg_len[i].min(seg_len[j]);
        if short >= WELL_CONDITIONED_SEGMENT && crate::worse(turn, rep.max_turning_conditioned) {
            rep.max_turning_conditioned = turn;
        }
        let off = turn * short;
        if crate::worse(off, rep.max_offset) {
            rep.max_offset = off;
        }
    }
    rep
}

// ---------------------------------------------------------------------------------------
// right-angled hexagons

/// What [`hexagon`] measured on one right-angled hexagon.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HexagonReport {
    /// Interior angles at the six vertices (radians).
    pub angles: [f64; 6],
    /// Side lengths, side `k` from vertex `k` to `k + 1`.
    pub sides: [f64; 6],
    /// `max |angle − π/2|`.
    pub max_angle_error: f64,
    /// `max_k |side_{2k} − boundary_k / 2|`.
    pub max_half_length_error: f64,
    /// Largest residual of the right-angled hexagon law over the three seams:
    /// `|cosh c − (cosh α cosh β + cosh γ)/(sinh α sinh β)| / cosh c`.
    pub max_law_residual: f64,
    /// Klein-model turns that are not strictly left (exact orientation): 0 for a strictly
    /// convex counter-clockwise hexagon.
    pub non_convex_turns: usize,
    /// Area by Gauss–Bonnet from the measured angles, `4π − Σ angles` (π for a right-angled
    /// hexagon).
    pub area: f64,
    /// First malformed element, if any.
    pub problem: Option<String>,
}

/// Poincaré → Klein, `k = 2z / (1 + |z|²)` (Eq. 4.6).
pub fn poincare_to_klein(z: Z) -> Z {
    scale(z, 2.0 / (1.0 + norm2(z)))
}

/// Measure a hexagon given by six Poincaré-disk vertices (counter-clockwise) against the
/// boundary lengths of its pants (`boundary[k]` is the full length of the boundary geodesic
/// carrying side `2k`).
pub fn hexagon(vertices: &[[f64; 2]; 6], boundary: [f64; 3]) -> HexagonReport {
    let mut rep = HexagonReport {
        angles: [f64::NAN; 6],
        sides: [f64::NAN; 6],
        max_angle_error: f64::MAX,
        max_half_length_error: f64::MAX,
        max_law_residual: f64::MAX,
        non_convex_turns: 6,
        area: f64::NAN,
        problem: None,
    };
    if vertices.iter().any(|z| !(z[0].is_finite() && z[1].is_finite() && norm2(*z) < 1.0)) {
        rep.problem = Some("a vertex is not a finite point of the open unit disk".into());
        return rep;
    }
    for k in 0..6 {
        let (p, x, n) = (vertices[(k + 5) % 6], vertices[k], vertices[(k + 1) % 6]);
        rep.angles[k] = angle_between(direction(x, n), direction(x, p));
        rep.sides[k] = disk_distance(x, n);
    }
    rep.max_angle_error = rep.angles.iter().map(|a| (a - FRAC_PI_2).abs()).fold(0.0, |m: f64, x| if crate::worse(x, m) { x } else { m });
    rep.max_half_length_error = (0..3)
        .map(|k| (rep.sides[2 * k] - 0.5 * boundary[k]).abs())
        .fold(0.0, |m: f64, x| if crate::worse(x, m) { x } else { m });
    // seam between alternate sides α = side 2k and β = side 2k+2 is side 2k+1; γ = side 2k+4
    let mut law = 0.0f64;
    for k in 0..3 {
        let (al, c, be, ga) = (rep.sides[2 * k], rep.sides[2 * k + 1], rep.sides[(2 * k + 2) % 6], rep.sides[(2 * k + 4) % 6]);
        let rhs = (al.cosh() * be.cosh() + ga.cosh()) / (al.sinh() * be.sinh());
        let r = (c.cosh() - rhs).abs() / c.cosh();
        if crate::worse(r, law) {
            law = r;
        }
    }
    rep.max_law_residual = law;
    let k: Vec<Z> = vertices.iter().map(|&z| poincare_to_klein(z)).collect();
    rep.non_convex_turns = (0..6).filter(|&i| orient2d_exact(k[i], k[(i + 1) % 6], k[(i + 2) % 6]) != Sign::Positive).count();
    rep.area = 4.0 * PI - rep.angles.iter().sum::<f64>();
    rep
}

impl HexagonReport {
    /// The gating checks of one hexagon, names prefixed by `prefix` (e.g. `pants0_hexagon1_`).
    pub fn checks(&self, prefix: &str, angle_tol: f64, length_tol: f64, law_tol: f64) -> Vec<Check> {
        let p = self.problem.clone().unwrap_or_default();
        vec![
            Check::at_most(&format!("{prefix}angles"), crate::finite_or_unbounded(self.max_angle_error), angle_tol, format!("max |angle - pi/2| over the six vertices; angles {:?} {p}", self.angles))
                .because("the vertices are feet of common perpendiculars: right angles up to the rounding of the perpendicular construction"),
            Check::at_most(&format!("{prefix}half_lengths"), crate::finite_or_unbounded(self.max_half_length_error), length_tol, format!("max |side_2k - L_k/2|; sides {:?} {p}", self.sides))
                .because("the alternate sides of the two hexagons of a pants each cover half of a boundary geodesic; rounding of the feet and of the holonomy traces"),
            Check::at_most(&format!("{prefix}law"), crate::finite_or_unbounded(self.max_law_residual), law_tol, "relative residual of cosh c = (cosh a cosh b + cosh g)/(sinh a sinh b) over the three seams")
                .because("hyperbolic trigonometry of the right-angled hexagon (exact identity); rounding of the six side lengths"),
            Check::at_most(&format!("{prefix}klein_convex"), self.non_convex_turns as f64, 0.0, "Klein-model turns that are not strictly counter-clockwise (exact orientation)")
                .because("a right-angled hexagon is a strictly convex polygon in the Klein model: a count, no tolerance"),
        ]
    }
}

/// Largest difference of corresponding sides of two hexagons, both given in the labelling
/// (α, seam, β, seam, γ, seam).
pub fn congruence(name: &str, a: &[f64; 6], b: &[f64; 6], tol: f64) -> Check {
    let d = (0..6).map(|k| (a[k] - b[k]).abs()).fold(0.0, |m: f64, x| if crate::worse(x, m) { x } else { m });
    Check::at_most(name, crate::finite_or_unbounded(d), tol, format!("sides {a:?} vs {b:?}"))
        .because("the two hexagons of a pants are mirror images (reflection in the seams): equal sides up to rounding")
}

/// `boundary_holonomy_length`: for each boundary class of a hyperbolic surface with geodesic
/// boundary, given as a disk automorphism `[[a, b], [c, d]]` (pairs `[re, im]`, any
/// determinant), the relative difference `|2 acosh(|tr|/√det / 2) − L| / L` between its
/// translation length and the boundary's length `L` (largest over the classes). A class that is
/// not hyperbolic (`|tr| ≤ 2`), a non-finite entry or length, or a count mismatch gives
/// [`crate::UNBOUNDED`].
pub fn boundary_holonomy_lengths(maps: &[[[f64; 2]; 4]], lengths: &[f64], tol: f64) -> Check {
    let dd: Vec<[[[f64; 2]; 4]; 2]> = maps.iter().map(|m| [*m, [[0.0; 2]; 4]]).collect();
    boundary_holonomy_lengths_dd(&dd, lengths, tol)
}

/// [`boundary_holonomy_lengths`] for classes with **double-double** entries `[hi, lo]` (each
/// entry `hi + lo`; f64 classes are those with zero `lo`, the same bits): trace and
/// determinant are Dot2 sums over both parts, so a class with entries `E` (a long boundary:
/// `E ≥ cosh(L/2)`) keeps its translation length to ~ε where the f64 rounding of its entries
/// moves the determinant by ε·E² (1.5e-4 of relative length at `E` ≈ 5e6).
pub fn boundary_holonomy_lengths_dd(maps: &[[[[f64; 2]; 4]; 2]], lengths: &[f64], tol: f64) -> Check {
    let mut worst = 0.0f64;
    let mut which = String::new();
    if maps.len() != lengths.len() {
        worst = crate::UNBOUNDED;
        which = format!("{} classes for {} boundary lengths", maps.len(), lengths.len());
    }
    for (j, (m, &l)) in maps.iter().zip(lengths).enumerate() {
        let ([a, b, c, d], [al, bl, cl, dl]) = (m[0], m[1]);
        // ad − bc by Dot2 over the hi and lo parts (lo·lo below ε² of the products is left out)
        let prod = |x: [f64; 2], xl: [f64; 2], y: [f64; 2], yl: [f64; 2], s: f64| -> [[(f64, f64); 6]; 2] {
            [
                [(s * x[0], y[0]), (-s * x[1], y[1]), (s * xl[0], y[0]), (-s * xl[1], y[1]), (s * x[0], yl[0]), (-s * x[1], yl[1])],
                [(s * x[0], y[1]), (s * x[1], y[0]), (s * xl[0], y[1]), (s * xl[1], y[0]), (s * x[0], yl[1]), (s * x[1], yl[0])],
            ]
        };
        let (p, q) = (prod(a, al, d, dl, 1.0), prod(b, bl, c, cl, -1.0));
        let det = [
            crate::fuchsian::dot2(&[p[0], q[0]].concat()),
            crate::fuchsian::dot2(&[p[1], q[1]].concat()),
        ];
        let tr = [(a[0] + d[0]) + (al[0] + dl[0]), (a[1] + d[1]) + (al[1] + dl[1])];
        // |tr| / sqrt|det|, the trace of the det-1 representative up to sign
        let t = norm2(tr).sqrt() / norm2(det).sqrt().sqrt();
        let r = if !(t.is_finite() && l.is_finite() && l > 0.0) || t <= 2.0 {
            crate::UNBOUNDED
        } else {
            let tl = 2.0 * (0.5 * t).acosh();
            (tl - l).abs() / l
        };
        if crate::worse(r, worst) {
            worst = r;
            which = format!("boundary {j}: |tr| {t:.15}, length {l:.15}");
        }
    }
    Check::at_most(
        "boundary_holonomy_length",
        worst,
        tol,
        format!("max |2 acosh(|tr|/2) - L| / L over {} boundary classes; worst {which}", maps.len()),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boundary_holonomy_translation_length() {
        // translation by L along the real diameter: [[cosh L/2, sinh L/2], [sinh L/2, cosh L/2]]
        let l: f64 = 1.7;
        let m = [[(0.5 * l).cosh(), 0.0], [(0.5 * l).sinh(), 0.0], [(0.5 * l).sinh(), 0.0], [(0.5 * l).cosh(), 0.0]];
        let c = boundary_holonomy_lengths(&[m], &[l], 1e-10);
        assert!(c.pass && c.value < 1e-14, "{c:?}");
        // planted: the wrong length, an elliptic class, a missing class
        assert!(!boundary_holonomy_lengths(&[m], &[l * (1.0 + 1e-6)], 1e-8).pass);
        let rot = [[0.6, 0.8], [0.0, 0.0], [0.0, 0.0], [0.6, -0.8]];
        assert!(!boundary_holonomy_lengths(&[rot], &[l], 1e-8).pass);
        assert!(!boundary_holonomy_lengths(&[m], &[l, l], 1e-8).pass);
    }

    /// A right-angled hexagon with alternate sides a, b, c built from the law.
    fn synthetic(a: f64, b: f64, c: f64) -> [[f64; 2]; 6] {
        // seams from the law: s_ab opposite c, etc.
        let seam = |x: f64, y: f64, z: f64| ((x.cosh() * y.cosh() + z.cosh()) / (x.sinh() * y.sinh())).acosh();
        let sides = [a, seam(a, b, c), b, seam(b, c, a), c, seam(c, a, b)];
        // walk: start at 0 heading along +x, turn left by pi/2 at each vertex
        let mut z = [0.0, 0.0];
        let mut dir = 0.0f64;
        let mut out = [[0.0; 2]; 6];
        for k in 0..6 {
            out[k] = z;
            // move distance sides[k] from z in direction dir
            let u = [(0.5 * sides[k]).tanh() * dir.cos(), (0.5 * sides[k]).tanh() * dir.sin()];
            let w = from_origin(z, u);
            // direction at w back to z, then turn left by pi/2 from the forward direction
            let back = direction(w, z);
            dir = back + PI + FRAC_PI_2;
            z = w;
        }
        out
    }

    #[test]
    fn synthetic_hexagon_passes_and_planted_defects_fail() {
        let h = synthetic(0.8, 1.1, 1.5);
        let r = hexagon(&h, [1.6, 2.2, 3.0]);
        assert!(r.max_angle_error < 1e-10, "{r:?}");
        assert!(r.max_law_residual < 1e-10, "{r:?}");
        assert!(r.max_half_length_error < 1e-10, "{r:?}");
        assert_eq!(r.non_convex_turns, 0);
        assert!((r.area - PI).abs() < 1e-9);
        assert!(r.checks("h_", 1e-8, 1e-8, 1e-8).iter().all(|c| c.pass));
        // planted: move one vertex
        let mut bad = h;
        bad[2][0] += 1e-4;
        let r2 = hexagon(&bad, [1.6, 2.2, 3.0]);
        assert!(r2.checks("h_", 1e-8, 1e-8, 1e-8).iter().any(|c| !c.pass && c.name == "h_angles"));
        // planted: wrong boundary length
        let r3 = hexagon(&h, [1.6, 2.3, 3.0]);
        assert!(r3.checks("h_", 1e-8, 1e-8, 1e-8).iter().any(|c| !c.pass && c.name == "h_half_lengths"));
        // planted: clockwise order is not convex counter-clockwise
        let mut rev = h;
        rev.reverse();
        assert_eq!(hexagon(&rev, [1.6, 3.0, 2.2]).non_convex_turns, 6);
    }

    #[test]
    fn polyline_straight_and_bent() {
        // faces A = (0, 1, 2) and B = (1, 0, 3), congruent equilateral: the half-turn about
        // the midpoint M of side 0-1 maps A onto B, so the straight continuation of a
        // segment from side 1-2 (fraction s from 1) through M leaves B on side 0-3 at
        // fraction s from 0
        let la = [0.7; 3];
        let s = 0.3;
        let a = PolylineSegment { corners: [0, 1, 2], lengths: la, entry: SidePoint { from: 1, to: 2, s }, exit: SidePoint { from: 0, to: 1, s: 0.5 } };
        let b = PolylineSegment { corners: [1, 0, 3], lengths: la, entry: SidePoint { from: 0, to: 1, s: 0.5 }, exit: SidePoint { from: 1, to: 2, s } };
        let r = polyline(&[a, b], false);
        assert!(r.problem.is_none(), "{r:?}");
        assert!(r.max_turning < 1e-12, "{r:?}");
        let z = layout_face(la).unwrap();
        let half = disk_distance(point_at(z[1], z[2], s), point_at(z[0], z[1], 0.5));
        assert!((r.length - 2.0 * half).abs() < 1e-12);
        // planted defect: leave B elsewhere, the polyline bends at M
        let bent = PolylineSegment { exit: SidePoint { from: 1, to: 2, s: s + 0.05 }, ..b };
        assert!(polyline(&[a, bent], false).max_turning > 1e-3);
        // planted defect: segments that do not share a side
        let off = PolylineSegment { corners: [1, 5, 3], ..b };
        assert!(polyline(&[a, off], false).problem.is_some());
    }

    #[test]
    fn pants_counts() {
        // a sphere with three holes: an annulus strip would be 0; build a tiny pants from
        // a hexagonal annulus with one extra hole is long; use the known counts of a disk
        let disk = [[0u32, 1, 2], [0, 2, 3]];
        assert_eq!(surface_counts(&disk), (1, 1, 1));
        assert!(!pants_topology("p", &disk).pass);
    }
}

// ---------------------------------------------------------------------------------------
// hexagon meshes (a pants cut along its seams)

/// What [`hexagon_mesh`] measured on one hexagon mesh: a triangle list with per-face
/// hyperbolic lengths, its six corner vertices, its layout in the Poincaré disk, against the
/// analytic hexagon (six Poincaré vertices, counter-clockwise).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HexagonMeshReport {
    /// Euler characteristic, boundary loops, components (a disk: 1, 1, 1).
    pub chi: i64,
    /// Boundary loops.
    pub loops: usize,
    /// Connected components.
    pub components: usize,
    /// Sum of the hyperbolic face angles (from the lengths) at each of the six corners, in the
    /// order given.
    pub corner_angles: [f64; 6],
    /// `max |corner angle − π/2|`.
    pub max_corner_angle_error: f64,
    /// Hyperbolic area (sum over faces, l'Huilier).
    pub area: f64,
    /// Boundary length between corner `i` and corner `i + 1` (the order given), along the
    /// boundary arc joining them that holds no other corner.
    pub arcs: [f64; 6],
    /// Largest hyperbolic distance of a laid-out boundary vertex to the line of the analytic
    /// side its boundary arc corresponds to (corners matched to the nearest analytic vertex).
    pub max_line_distance: f64,
    /// Largest hyperbolic distance of a laid-out corner to its analytic vertex.
    pub max_corner_distance: f64,
    /// Corners where the Klein image of the boundary polygon does not turn strictly left
    /// (exact orientation of previous boundary vertex, corner, next boundary vertex).
    pub non_convex_corners: usize,
    /// Faces whose Klein image is not strictly counter-clockwise (exact orientation).
    pub non_positive_faces: usize,
    /// First malformed element, if any.
    pub problem: Option<String>,
}

/// Hyperbolic distance from `z` to the geodesic line through `p` and `q` (Poincaré disk):
/// with `p` moved to the origin and `q` rotated onto the positive real axis,
/// `sinh d = 2 |Im w| / (1 − |w|²)`.
pub fn distance_to_line(z: Z, p: Z, q: Z) -> f64 {
    let qq = to_origin(p, q);
    let r = norm2(qq).sqrt();
    if !(r > 0.0) {
        return f64::NAN;
    }
    let w = mul(to_origin(p, z), scale(conj(qq), 1.0 / r));
    let den = 1.0 - norm2(w);
    if !(den > 0.0) {
        return f64::INFINITY;
    }
    (2.0 * w[1].abs() / den).asinh()
}

/// Measure a hexagon mesh (see [`HexagonMeshReport`]).
pub fn hexagon_mesh(triangles: &[[u32; 3]], face_lengths: &[[f64; 3]], corners: &[u32; 6], poincare: &[[f64; 2]], hexagon: &[[f64; 2]; 6]) -> HexagonMeshReport {
    let (chi, loops, components) = surface_counts(triangles);
    let mut rep = HexagonMeshReport {
        chi,
        loops,
        components,
        corner_angles: [f64::NAN; 6],
        max_corner_angle_error: f64::MAX,
        area: total_area(face_lengths),
        arcs: [f64::NAN; 6],
        max_line_distance: f64::MAX,
        max_corner_distance: f64::MAX,
        non_convex_corners: 6,
        non_positive_faces: triangles.len(),
        problem: None,
    };
    if face_lengths.len() != triangles.len() {
        rep.problem = Some(format!("{} face lengths for {} faces", face_lengths.len(), triangles.len()));
        return rep;
    }
    let nv = poincare.len();
    if let Some(f) = triangles.iter().position(|t| t.iter().any(|&v| v as usize >= nv)) {
        rep.problem = Some(format!("face {f} names a vertex without a layout position"));
        return rep;
    }
    if let Some(v) = corners.iter().find(|&&v| v as usize >= nv) {
        rep.problem = Some(format!("corner {v} has no layout position"));
        return rep;
    }
    if let Some(v) = poincare.iter().position(|z| !(z[0].is_finite() && z[1].is_finite() && norm2(*z) < 1.0)) {
        rep.problem = Some(format!("vertex {v} is not laid out in the open unit disk"));
        return rep;
    }
    // corner angles
    let mut angle_sum = vec![0.0f64; nv];
    for (t, l) in triangles.iter().zip(face_lengths) {
        for k in 0..3 {
            angle_sum[t[k] as usize] += corner_angle(l[k], l[(k + 1) % 3], l[(k + 2) % 3]);
        }
    }
    for i in 0..6 {
        rep.corner_angles[i] = angle_sum[corners[i] as usize];
    }
    rep.max_corner_angle_error = rep.corner_angles.iter().map(|a| (a - FRAC_PI_2).abs()).fold(0.0, |m: f64, x| if crate::worse(x, m) { x } else { m });
    // faces in the Klein model (filtered exact orientation; the points are finite)
    let k: Vec<Z> = poincare.iter().map(|&z| poincare_to_klein(z)).collect();
    rep.non_positive_faces = triangles.iter().filter(|t| orient2d(k[t[0] as usize], k[t[1] as usize], k[t[2] as usize]) != Some(Sign::Positive)).count();
    // the boundary loop, counter-clockwise (face sides in one face, in their face's direction)
    let key = |a: u32, b: u32| ((a.min(b) as u64) << 32) | a.max(b) as u64;
    let mut keys: Vec<u64> = triangles.iter().flat_map(|t| (0..3).map(move |j| key(t[j], t[(j + 1) % 3]))).collect();
    keys.sort_unstable();
    let once = |x: u64| {
        let i = keys.partition_point(|&y| y < x);
        i < keys.len() && keys[i] == x && (i + 1 == keys.len() || keys[i + 1] != x)
    };
    let mut succ: Vec<Option<(u32, f64)>> = vec![None; nv];
    let mut n_succ = 0usize;
    for (t, l) in triangles.iter().zip(face_lengths) {
        for j in 0..3 {
            let (a, b) = (t[j], t[(j + 1) % 3]);
            if once(key(a, b)) {
                if succ[a as usize].is_some() {
                    rep.problem = Some(format!("vertex {a} starts two boundary sides (not a disk)"));
                    return rep;
                }
                succ[a as usize] = Some((b, l[(j + 2) % 3]));
                n_succ += 1;
            }
        }
    }
    let mut lp: Vec<u32> = vec![corners[0]];
    let mut cum: Vec<f64> = vec![0.0];
    loop {
        let v = lp[lp.len() - 1];
        let Some((w, l)) = succ[v as usize] else {
            rep.problem = Some(format!("corner {} is not on a closed boundary loop (vertex {v})", corners[0]));
            return rep;
        };
        let c = cum[cum.len() - 1] + l;
        if w == corners[0] {
            cum.push(c);
            break;
        }
        if lp.len() > n_succ {
            rep.problem = Some("the boundary loop does not close".into());
            return rep;
        }
        lp.push(w);
        cum.push(c);
    }
    let total = cum[cum.len() - 1];
    let n = lp.len();
    let mut at: Vec<usize> = vec![usize::MAX; nv];
    for (i, &v) in lp.iter().enumerate() {
        at[v as usize] = i;
    }
    let mut idx = [0usize; 6];
    for i in 0..6 {
        match at[corners[i] as usize] {
            usize::MAX => {
                rep.problem = Some(format!("corner {i} (vertex {}) is not on the boundary loop of corner 0", corners[i]));
                return rep;
            }
            x => idx[i] = x,
        }
    }
    let mut sorted = idx;
    sorted.sort_unstable();
    let next_corner = |x: usize| -> usize { sorted.iter().copied().find(|&y| y > x).unwrap_or(sorted[0]) };
    let arc = |x: usize, y: usize| -> f64 { if y > x { cum[y] - cum[x] } else { total - cum[x] + cum[y] } };
    for i in 0..6 {
        let (x, y) = (idx[i], idx[(i + 1) % 6]);
        rep.arcs[i] = if next_corner(x) == y {
            arc(x, y)
        } else if next_corner(y) == x {
            arc(y, x)
        } else {
            rep.problem = Some(format!("corners {i} and {} are not adjacent along the boundary", (i + 1) % 6));
            f64::NAN
        };
    }
    // corners in loop order, matched to the nearest analytic vertices
    let nearest = |z: Z| -> (usize, f64) {
        (0..6).map(|m| (m, disk_distance(z, hexagon[m]))).fold((0, f64::INFINITY), |b, x| if x.1 < b.1 { x } else { b })
    };
    let mut worst_corner = 0.0f64;
    let mut worst_line = 0.0f64;
    let mut convex_bad = 0;
    for (ci, &x) in sorted.iter().enumerate() {
        let (m, d) = nearest(poincare[lp[x] as usize]);
        if crate::worse(d, worst_corner) {
            worst_corner = d;
        }
        let y = sorted[(ci + 1) % 6];
        let (m2, _) = nearest(poincare[lp[y] as usize]);
        if m2 != (m + 1) % 6 {
            rep.problem = Some(format!("the corners along the boundary do not follow the analytic vertices counter-clockwise (vertex {m} then {m2})"));
        }
        let (p, q) = (hexagon[m], hexagon[(m + 1) % 6]);
        let mut i = x;
        loop {
            let d = distance_to_line(poincare[lp[i] as usize], p, q);
            if crate::worse(d, worst_line) {
                worst_line = d;
            }
            if i == y {
                break;
            }
            i = (i + 1) % n;
        }
        let (a, c) = (k[lp[(x + n - 1) % n] as usize], k[lp[(x + 1) % n] as usize]);
        if orient2d_exact(a, k[lp[x] as usize], c) != Sign::Positive {
            convex_bad += 1;
        }
    }
    rep.max_corner_distance = worst_corner;
    rep.max_line_distance = worst_line;
    rep.non_convex_corners = convex_bad;
    rep
}

impl HexagonMeshReport {
    /// The gating checks of one hexagon mesh, names prefixed by `prefix` (e.g.
    /// `pants0_hexmesh1_`).
    pub fn checks(&self, prefix: &str, angle_tol: f64, area_tol: f64, layout_tol: f64) -> Vec<Check> {
        let p = self.problem.clone().unwrap_or_default();
        let bad = self.problem.is_some();
        let v = |x: f64| if bad { crate::UNBOUNDED } else { crate::finite_or_unbounded(x) };
        let topo = (self.chi - 1).unsigned_abs() as f64 + (self.loops as f64 - 1.0).abs() + (self.components as f64 - 1.0).abs();
        vec![
            Check::at_most(&format!("{prefix}disk"), topo, 0.0, format!("chi {}, {} boundary loops, {} components (a disk: 1, 1, 1)", self.chi, self.loops, self.components))
                .because("a pants cut along its three seams falls into two topological disks: an integer count"),
            Check::at_most(&format!("{prefix}right_corners"), v(self.max_corner_angle_error), angle_tol, format!("max |sum of face angles at a corner - pi/2|; {:?} {p}", self.corner_angles))
                .because("a seam meets the boundary geodesics at right angles; the face angles at its foot come from lengths rounded to 1e-15 relative, and the foot from the seam's f64 line"),
            Check::at_most(&format!("{prefix}area"), v((self.area - PI).abs()), area_tol, format!("area {:.15} vs pi {p}", self.area))
                .because("Gauss-Bonnet: a right-angled hexagon has area 4 pi - 6 pi/2 = pi; the flow's curvature residual per vertex"),
            Check::at_most(&format!("{prefix}layout"), v(self.max_line_distance.max(self.max_corner_distance)), layout_tol, format!(
                "isometric layout from the face lengths: boundary vertices within {:.3e} of the analytic side lines, corners within {:.3e} of the analytic vertices {p}",
                self.max_line_distance, self.max_corner_distance
            ))
            .because("the hexagon mesh and the hexagon from the lifted axes are the same hexagon; rounding of the charts, the perpendicular feet and the breadth-first layout"),
            Check::at_most(&format!("{prefix}klein_corners"), if bad { crate::UNBOUNDED } else { self.non_convex_corners as f64 }, 0.0, format!("corners where the Klein boundary polygon does not turn strictly left (exact) {p}"))
                .because("the Klein image of a right-angled hexagon is strictly convex at its corners: a count"),
            Check::at_most(&format!("{prefix}klein_faces"), if bad { crate::UNBOUNDED } else { self.non_positive_faces as f64 }, 0.0, format!("faces not strictly counter-clockwise in the Klein layout (exact) {p}"))
                .because("an isometric layout of a disk of positively oriented hyperbolic triangles is an embedding: every face keeps its orientation, a count"),
        ]
    }
}

/// `x` when finite, else [`crate::UNBOUNDED`] (a check value).
pub fn finite_or_max(x: f64) -> f64 {
    crate::finite_or_unbounded(x)
}

/// Triangles whose image points are not strictly counter-clockwise (exact orientation); a
/// triangle naming a point out of range or not finite counts too.
pub fn non_positive_triangles(triangles: &[[u32; 3]], points: &[[f64; 2]]) -> usize {
    triangles
        .iter()
        .filter(|t| {
            let p: Vec<Option<&[f64; 2]>> = t.iter().map(|&v| points.get(v as usize)).collect();
            match (p[0], p[1], p[2]) {
                (Some(a), Some(b), Some(c)) if [a, b, c].iter().all(|z| z[0].is_finite() && z[1].is_finite()) => orient2d_exact(*a, *b, *c) != Sign::Positive,
                _ => true,
            }
        })
        .count()
}
