//! Self-intersections of the boundary of a planar map, decided with this crate's EXACT
//! [`crate::exact::orient2d`] and exact coordinate comparisons.
//!
//! **Segment test** ([`segment_intersection`]). Two closed segments `pq` and `rs` meet when
//! * they cross properly: `orient2d(p, q, r)` and `orient2d(p, q, s)` are non-zero of opposite
//!   signs, and so are `orient2d(r, s, p)` and `orient2d(r, s, q)`; or
//! * an endpoint of one lies on the other: its orientation with respect to the other is
//!   exactly 0 and it lies in the other's bounding box (exact f64 comparisons) — touching,
//!   and collinear overlap when two endpoints do.
//!
//! **Boundary** ([`boundary_edges`]): the sides of the triangles with exactly one incident
//! face, directed as in their face. Two boundary edges that share a vertex *id* are adjacent
//! (they meet at that vertex by the mesh's topology): they count as intersecting only when
//! they overlap collinearly beyond the shared vertex ([`adjacent_overlap`]). Every other pair
//! that meets (crossing, touching, overlapping, or sharing a point at two different vertex
//! ids) counts once. A boundary edge with a non-finite endpoint is *invalid*, counted apart.
//!
//! **Cost** ([`segment_self_intersections`]): segments are bucketed in a sparse uniform grid
//! whose cell width is the median segment extent (at least 2⁻²⁰ of the coordinates'
//! magnitude); a short segment covers the cells of its bounding box, a long one the cells
//! along it (see `cover_all`), so two segments that meet always share a cell; only pairs
//! sharing a cell are tested, each once. For a boundary curve of `n` edges of comparable
//! lengths this is `O(n log n)` (the sort of the cell incidences) plus `O(n + k)` exact tests
//! (`k` reported pairs). When the incidences would exceed `64·n + 4096` (many long segments)
//! the cells are doubled until they do not; the decision never depends on the grid, only the
//! cost does. `benches/intersections.rs` measures it against the all-pairs test.
use crate::check::Check;
use crate::exact::{orient2d, Sign};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// How two closed segments meet.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum SegmentMeeting {
    /// No common point.
    Disjoint,
    /// The interiors cross at one point (every orientation non-zero).
    Cross,
    /// They share exactly one point that is an endpoint of at least one of them.
    Touch,
    /// They are collinear and share more than one point.
    Overlap,
}

/// Is `x` in the closed interval spanned by `a` and `b` (exact comparisons)?
fn between(x: f64, a: f64, b: f64) -> bool {
    (a <= x && x <= b) || (b <= x && x <= a)
}

/// For a point `x` collinear with segment `ab` (exactly), is it on the closed segment?
fn on_collinear_segment(x: [f64; 2], a: [f64; 2], b: [f64; 2]) -> bool {
    between(x[0], a[0], b[0]) && between(x[1], a[1], b[1])
}

/// How the closed segments `pq` and `rs` meet, decided exactly; `None` if a coordinate is not
/// finite. Degenerate segments (`p == q`) are points and are handled by the same rules.
pub fn segment_intersection(p: [f64; 2], q: [f64; 2], r: [f64; 2], s: [f64; 2]) -> Option<SegmentMeeting> {
    let o1 = orient2d(p, q, r)?;
    let o2 = orient2d(p, q, s)?;
    let o3 = orient2d(r, s, p)?;
    let o4 = orient2d(r, s, q)?;
    let nz = |a: Sign, b: Sign| a != Sign::Zero && b != Sign::Zero && a != b;
    if nz(o1, o2) && nz(o3, o4) {
        return Some(SegmentMeeting::Cross);
    }
    // Same strict side: disjoint.
    if (o1 == o2 && o1 != Sign::Zero) || (o3 == o4 && o3 != Sign::Zero) {
        return Some(SegmentMeeting::Disjoint);
    }
    if o1 == Sign::Zero && o2 == Sign::Zero {
        // Collinear (or degenerate): 1-D overlap of the projections, counted in points.
        let mut on = 0usize;
        let mut pts: Vec<[f64; 2]> = Vec::new();
        for (x, a, b) in [(r, p, q), (s, p, q), (p, r, s), (q, r, s)] {
            if on_collinear_segment(x, a, b) {
                on += 1;
                if !pts.contains(&x) {
                    pts.push(x);
                }
            }
        }
        // When pq is a single point, o1 = o2 = 0 for any r, s: test collinearity of the
        // point with rs explicitly (o3 decides it).
        if p == q && o3 != Sign::Zero {
            return Some(SegmentMeeting::Disjoint);
        }
        if r == s && orient2d(r, p, q)? != Sign::Zero {
            return Some(SegmentMeeting::Disjoint);
        }
        return Some(match (on, pts.len()) {
            (0, _) => SegmentMeeting::Disjoint,
            (_, 1) => SegmentMeeting::Touch,
            _ => SegmentMeeting::Overlap,
        });
    }
    // Not collinear, not crossing, not strictly separated: an endpoint lies on the other
    // segment's line; it meets iff that endpoint lies on the segment.
    let touch = (o1 == Sign::Zero && on_collinear_segment(r, p, q))
        || (o2 == Sign::Zero && on_collinear_segment(s, p, q))
        || (o3 == Sign::Zero && on_collinear_segment(p, r, s))
        || (o4 == Sign::Zero && on_collinear_segment(q, r, s));
    Some(if touch { SegmentMeeting::Touch } else { SegmentMeeting::Disjoint })
}

/// Do two segments that share the endpoint `v` (from `v` to `a` and from `v` to `b`) overlap
/// beyond `v`? Exactly when `a` and `b` are collinear with `v` and on the same side of it:
/// collinear vectors `a − v` and `b − v` point the same way iff their coordinates have equal
/// signs (decided by exact comparisons) and neither is zero. `None` if not finite.
pub fn adjacent_overlap(v: [f64; 2], a: [f64; 2], b: [f64; 2]) -> Option<bool> {
    if orient2d(v, a, b)? != Sign::Zero {
        return Some(false);
    }
    let sx = |x: f64, o: f64| if x > o { 1 } else if x < o { -1 } else { 0 };
    let da = (sx(a[0], v[0]), sx(a[1], v[1]));
    let db = (sx(b[0], v[0]), sx(b[1], v[1]));
    Some(da != (0, 0) && db != (0, 0) && da == db)
}

/// The boundary edges of a triangle list: sides with exactly one incident face, directed as
/// in that face, in the order of `(face, corner)`. Sides of faces with a repeated vertex that
/// join a vertex to itself are skipped.
pub fn boundary_edges(triangles: &[[u32; 3]]) -> Vec<[u32; 2]> {
    let mut count: BTreeMap<(u32, u32), usize> = BTreeMap::new();
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if a != b {
                *count.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
    }
    let mut out = Vec::new();
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if a != b && count.get(&(a.min(b), a.max(b))) == Some(&1) {
                out.push([a, b]);
            }
        }
    }
    out
}

/// The self-intersections of a set of segments.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IntersectionReport {
    /// Segments examined (endpoint vertex ids).
    pub segments: Vec<[u32; 2]>,
    /// Intersecting pairs `(i, j)`, `i < j`, indices into `segments`, sorted.
    pub pairs: Vec<[usize; 2]>,
    /// Segments with an endpoint out of range or not finite.
    pub invalid: Vec<usize>,
    /// (cell, segment) incidences of the bucketing (informational: the cost).
    pub grid: usize,
    /// Segment pairs tested exactly (informational: the cost).
    pub tests: usize,
}

impl IntersectionReport {
    /// `boundary_self_intersections`: value = intersecting pairs + invalid segments,
    /// tolerance 0 (exact count).
    pub fn check(&self) -> Check {
        let mut detail = format!(
            "{} intersecting pairs among {} boundary edges, {} invalid",
            self.pairs.len(),
            self.segments.len(),
            self.invalid.len()
        );
        if let Some([i, j]) = self.pairs.first() {
            let (a, b) = (self.segments[*i], self.segments[*j]);
            detail.push_str(&format!("; first: edge {}-{} meets edge {}-{}", a[0], a[1], b[0], b[1]));
        }
        if let Some(i) = self.invalid.first() {
            let a = self.segments[*i];
            detail.push_str(&format!("; first invalid edge {}-{}", a[0], a[1]));
        }
        Check::at_most("boundary_self_intersections", (self.pairs.len() + self.invalid.len()) as f64, 0.0, detail)
            .because("exact count: a planar map of a surface with boundary embeds the boundary, so no two boundary edges meet except adjacent ones at their common vertex")
    }
}

/// Do segments `i` and `j` (vertex ids `a`, `b`) count as intersecting (see the module doc)?
fn pair_intersects(a: [u32; 2], b: [u32; 2], uv: &[[f64; 2]]) -> bool {
    let p = |v: u32| uv[v as usize];
    let shared: Vec<(usize, usize)> =
        (0..2).flat_map(|x| (0..2).map(move |y| (x, y))).filter(|&(x, y)| a[x] == b[y]).collect();
    match shared.len() {
        0 => segment_intersection(p(a[0]), p(a[1]), p(b[0]), p(b[1])).is_some_and(|m| m != SegmentMeeting::Disjoint),
        1 => {
            let (x, y) = shared[0];
            adjacent_overlap(p(a[x]), p(a[1 - x]), p(b[1 - y])) == Some(true)
        }
        // The same edge twice (both ids shared): it overlaps itself unless it is a point.
        _ => p(a[0]) != p(a[1]),
    }
}

/// All intersecting pairs among `segments` (vertex ids into `uv`), see the module doc.
pub fn segment_self_intersections(segments: &[[u32; 2]], uv: &[[f64; 2]]) -> IntersectionReport {
    let mut invalid = Vec::new();
    let mut valid = Vec::new();
    for (i, s) in segments.iter().enumerate() {
        let ok = s.iter().all(|&v| uv.get(v as usize).is_some_and(|q| q[0].is_finite() && q[1].is_finite()));
        if ok {
            valid.push(i);
        } else {
            invalid.push(i);
        }
    }
    let mut report = IntersectionReport { segments: segments.to_vec(), pairs: Vec::new(), invalid, grid: 0, tests: 0 };
    if valid.is_empty() {
        return report;
    }
    let ends = |i: usize| (uv[segments[i][0] as usize], uv[segments[i][1] as usize]);
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for &i in &valid {
        let (p, q) = ends(i);
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]).min(q[k]);
            hi[k] = hi[k].max(p[k]).max(q[k]);
        }
    }
    let n = valid.len();
    let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    let magnitude = lo[0].abs().max(lo[1].abs()).max(hi[0].abs()).max(hi[1].abs()).max(extent);
    // Cell width: the median segment extent, but never below 2^-20 of the coordinates'
    // magnitude (so the f64 rounding of the cell walk below, a few ulps, is far below a cell).
    let mut spans: Vec<f64> = valid
        .iter()
        .map(|&i| {
            let (p, q) = ends(i);
            (p[0] - q[0]).abs().max((p[1] - q[1]).abs())
        })
        .collect();
    spans.sort_by(|a, b| a.total_cmp(b));
    let floor = magnitude * 2f64.powi(-20);
    let mut w = spans[n / 2].max(floor);
    if !(w > 0.0 && w.is_finite()) {
        w = if magnitude > 0.0 && magnitude.is_finite() {
            magnitude
        } else if magnitude.is_infinite() {
            f64::MAX // coordinates near ±f64::MAX: a few cells
        } else {
            1.0
        };
    }
    let budget = 64 * n + 4096;
    loop {
        let covered = cover_all(&valid, &ends, lo, w, budget);
        if let Some(cells) = covered.filter(|c| c.len() <= budget) {
            report.grid = cells.len();
            // Candidate pairs: segments sharing a cell, each tested once.
            let mut by_cell: Vec<((i64, i64), u32)> = cells;
            by_cell.sort_unstable();
            let mut cand: Vec<(u32, u32)> = Vec::new();
            let mut a = 0;
            while a < by_cell.len() {
                let mut b = a;
                while b < by_cell.len() && by_cell[b].0 == by_cell[a].0 {
                    b += 1;
                }
                for x in a..b {
                    for y in x + 1..b {
                        let (s, t) = (by_cell[x].1, by_cell[y].1);
                        if s != t {
                            cand.push((s.min(t), s.max(t)));
                        }
                    }
                }
                a = b;
            }
            cand.sort_unstable();
            cand.dedup();
            let mut pairs = Vec::new();
            for (s, t) in cand {
                report.tests += 1;
                let (i, j) = (valid[s as usize], valid[t as usize]);
                if pair_intersects(segments[i], segments[j], uv) {
                    pairs.push([i.min(j), i.max(j)]);
                }
            }
            pairs.sort_unstable();
            report.pairs = pairs;
            return report;
        }
        w *= 2.0;
    }
}

/// Cell index of a coordinate: `floor(x/w − lo/w)`, monotone in `x` (and free of the
/// overflow of `x − lo` near ±f64::MAX).
fn cell_of(x: f64, lo: f64, w: f64) -> i64 {
    let c = (x / w - lo / w).floor();
    if c.is_nan() {
        0
    } else {
        c.clamp(-(1i64 << 52) as f64, (1i64 << 52) as f64) as i64
    }
}

/// The `(cell, segment)` incidences of all valid segments, or `None` as soon as they exceed
/// `cap` (so a segment spanning 2⁵² cells costs no more than `cap` steps).
/// A segment covers the cells of its bounding box when that box spans at most 4 cells per
/// side; a longer one covers, column by column (or row by row, along its longer extent), the
/// cells between the rounded ordinates of its ends in the column, widened by one cell on each
/// side (the rounding is a few ulps, far below a cell) and kept within its bounding box.
/// Either way every cell that contains a point of the segment is covered, so two segments
/// that meet share a cell.
fn cover_all(
    valid: &[usize],
    ends: &dyn Fn(usize) -> ([f64; 2], [f64; 2]),
    lo: [f64; 2],
    w: f64,
    cap: usize,
) -> Option<Vec<((i64, i64), u32)>> {
    let mut out: Vec<((i64, i64), u32)> = Vec::new();
    for (s, &i) in valid.iter().enumerate() {
        let (p, q) = ends(i);
        let (x0, x1) = (cell_of(p[0].min(q[0]), lo[0], w), cell_of(p[0].max(q[0]), lo[0], w));
        let (y0, y1) = (cell_of(p[1].min(q[1]), lo[1], w), cell_of(p[1].max(q[1]), lo[1], w));
        if x1 - x0 <= 4 && y1 - y0 <= 4 {
            for x in x0..=x1 {
                for y in y0..=y1 {
                    out.push(((x, y), s as u32));
                }
            }
            if out.len() > cap {
                return None;
            }
        } else {
            // Walk along the longer axis `a`; the other axis is `b`.
            let (a, b) = if x1 - x0 >= y1 - y0 { (0, 1) } else { (1, 0) };
            let (c0, c1, d0, d1) = if a == 0 { (x0, x1, y0, y1) } else { (y0, y1, x0, x1) };
            let (pa, pb, qa, qb) = (p[a], p[b], q[a], q[b]);
            let at = |t: f64| -> f64 {
                // ordinate on axis b of the segment's point with abscissa t on axis a
                if qa == pa {
                    pb
                } else {
                    pb + (t - pa) * ((qb - pb) / (qa - pa))
                }
            };
            let (amin, amax) = (pa.min(qa), pa.max(qa));
            for c in c0..=c1 {
                let left = ((lo[a] / w + c as f64) * w).max(amin);
                let right = ((lo[a] / w + (c + 1) as f64) * w).min(amax);
                let (yl, yr) = (at(left), at(right));
                let lo_b = (cell_of(yl.min(yr), lo[b], w) - 1).max(d0);
                let hi_b = (cell_of(yl.max(yr), lo[b], w) + 1).min(d1);
                for d in lo_b..=hi_b {
                    out.push((if a == 0 { (c, d) } else { (d, c) }, s as u32));
                }
                if out.len() > cap {
                    return None;
                }
            }
        }
        if out.len() > cap {
            return None;
        }
    }
    Some(out)
}

/// Self-intersections of the boundary of the planar map `uv` on `triangles`
/// ([`boundary_edges`] then [`segment_self_intersections`]).
pub fn boundary_self_intersections(triangles: &[[u32; 3]], uv: &[[f64; 2]]) -> IntersectionReport {
    segment_self_intersections(&boundary_edges(triangles), uv)
}

/// The O(n²) reference: every pair tested (for tests and audits of the bucketing).
pub fn segment_self_intersections_brute_force(segments: &[[u32; 2]], uv: &[[f64; 2]]) -> Vec<[usize; 2]> {
    let ok = |s: &[u32; 2]| s.iter().all(|&v| uv.get(v as usize).is_some_and(|q| q[0].is_finite() && q[1].is_finite()));
    let mut out = Vec::new();
    for i in 0..segments.len() {
        for j in i + 1..segments.len() {
            if ok(&segments[i]) && ok(&segments[j]) && pair_intersects(segments[i], segments[j], uv) {
                out.push([i, j]);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use SegmentMeeting::*;

    fn up(x: f64) -> f64 {
        f64::from_bits(x.to_bits() + 1)
    }
    fn down(x: f64) -> f64 {
        f64::from_bits(x.to_bits() - 1)
    }

    #[test]
    fn crossing_touching_collinear() {
        let o = [0.0, 0.0];
        assert_eq!(segment_intersection(o, [2.0, 2.0], [0.0, 2.0], [2.0, 0.0]), Some(Cross));
        assert_eq!(segment_intersection(o, [2.0, 2.0], [3.0, 0.0], [5.0, 0.0]), Some(Disjoint));
        // T-junction: an endpoint in the interior of the other.
        assert_eq!(segment_intersection(o, [2.0, 0.0], [1.0, 0.0], [1.0, 5.0]), Some(Touch));
        // Shared endpoint, not collinear.
        assert_eq!(segment_intersection(o, [2.0, 0.0], [2.0, 0.0], [3.0, 4.0]), Some(Touch));
        // Collinear: overlapping, touching end to end, disjoint.
        assert_eq!(segment_intersection(o, [2.0, 0.0], [1.0, 0.0], [3.0, 0.0]), Some(Overlap));
        assert_eq!(segment_intersection(o, [2.0, 0.0], [2.0, 0.0], [3.0, 0.0]), Some(Touch));
        assert_eq!(segment_intersection(o, [2.0, 0.0], [2.5, 0.0], [3.0, 0.0]), Some(Disjoint));
        assert_eq!(segment_intersection(o, [1.0, 1.0], [2.0, 2.0], [3.0, 3.0]), Some(Disjoint));
        // Identical segments overlap; a point on a segment touches it; a point off it does not.
        assert_eq!(segment_intersection(o, [1.0, 1.0], o, [1.0, 1.0]), Some(Overlap));
        assert_eq!(segment_intersection([0.5, 0.5], [0.5, 0.5], o, [1.0, 1.0]), Some(Touch));
        assert_eq!(segment_intersection([0.5, 0.6], [0.5, 0.6], o, [1.0, 1.0]), Some(Disjoint));
        assert_eq!(segment_intersection([2.0, 2.0], [2.0, 2.0], o, [1.0, 1.0]), Some(Disjoint));
        assert_eq!(segment_intersection(o, [f64::NAN, 1.0], o, [1.0, 1.0]), None);
    }

    #[test]
    fn one_ulp_cases_are_exact() {
        // The segment from (0,0) to (1,1e-300·0 + ...) : endpoint r one ulp above/below/on the
        // line through p = (0, 0) and q = (3, 1)·(0.1): decided exactly.
        let p = [0.1, 0.1];
        let q = [0.7, 0.7];
        // r on the diagonal exactly? 0.3 as f64 on the line y = x: orient is exactly 0.
        let r = [0.3, 0.3];
        assert_eq!(segment_intersection(p, q, r, [0.3, 5.0]), Some(Touch));
        // One ulp off the line: the vertical segment from just above the line upwards misses;
        // from just below it crosses.
        assert_eq!(segment_intersection(p, q, [0.3, up(0.3)], [0.3, 5.0]), Some(Disjoint));
        assert_eq!(segment_intersection(p, q, [0.3, down(0.3)], [0.3, 5.0]), Some(Cross));
        // A near-collinear configuration where f64 rounding of the determinant is wrong:
        // a = (0.5, 0.5), b = (12, 12), c = (24, 24) are collinear; perturb c by one ulp.
        let a = [0.5, 0.5];
        let b = [12.0, 12.0];
        assert_eq!(segment_intersection(a, b, [12.0, 12.0], [24.0, 24.0]), Some(Touch));
        assert_eq!(segment_intersection(a, b, [12.0, up(12.0)], [24.0, 24.0]), Some(Disjoint));
        assert_eq!(segment_intersection(a, [24.0, 24.0], [12.0, up(12.0)], [12.0, 13.0]), Some(Disjoint));
        assert_eq!(segment_intersection(a, [24.0, 24.0], [12.0, down(12.0)], [12.0, 13.0]), Some(Cross));
        // Collinear overlap by one ulp versus touching at one point versus a one-ulp gap.
        let z = [0.0, 0.0];
        assert_eq!(segment_intersection(z, [1.0, 0.0], [1.0, 0.0], [2.0, 0.0]), Some(Touch));
        assert_eq!(segment_intersection(z, [1.0, 0.0], [down(1.0), 0.0], [2.0, 0.0]), Some(Overlap));
        assert_eq!(segment_intersection(z, [1.0, 0.0], [up(1.0), 0.0], [2.0, 0.0]), Some(Disjoint));
        // A point one ulp from a segment with irrational-looking coordinates, checked against
        // the exact stage of orient2d.
        let (s0, s1) = ([0.1, 0.2], [0.4, 0.8]);
        for x in [0.3f64, up(0.3), down(0.3)] {
            let pt = [0.15, x];
            let side = crate::exact::orient2d_exact(s0, s1, pt);
            let m = segment_intersection(s0, s1, pt, pt).unwrap();
            assert_eq!(m == Touch, side == Sign::Zero, "{x:e}");
        }
    }

    #[test]
    fn adjacent_edges_overlap_only_when_collinear_same_side() {
        let v = [0.0, 0.0];
        assert_eq!(adjacent_overlap(v, [1.0, 0.0], [0.0, 1.0]), Some(false));
        assert_eq!(adjacent_overlap(v, [1.0, 0.0], [-1.0, 0.0]), Some(false));
        assert_eq!(adjacent_overlap(v, [1.0, 0.0], [2.0, 0.0]), Some(true));
        assert_eq!(adjacent_overlap(v, [1.0, 1.0], [0.5, 0.5]), Some(true));
        assert_eq!(adjacent_overlap(v, [1.0, 1.0], [0.5, up(0.5)]), Some(false));
        assert_eq!(adjacent_overlap(v, v, [1.0, 0.0]), Some(false));
    }

    fn polygon(n: usize) -> (Vec<[f64; 2]>, Vec<[u32; 3]>) {
        // A fan-triangulated regular n-gon with a centre vertex n.
        let mut uv: Vec<[f64; 2]> = (0..n)
            .map(|i| {
                let t = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
                [t.cos(), t.sin()]
            })
            .collect();
        uv.push([0.0, 0.0]);
        let tris = (0..n as u32).map(|i| [n as u32, i, (i + 1) % n as u32]).collect();
        (uv, tris)
    }

    #[test]
    fn clean_polygon_has_none_and_a_planted_crossing_is_counted() {
        let (mut uv, tris) = polygon(12);
        let r = boundary_self_intersections(&tris, &uv);
        assert_eq!(r.segments.len(), 12);
        assert!(r.pairs.is_empty(), "{:?}", r.pairs);
        assert!(r.check().pass);
        // Move vertex 0 across the polygon to (-2, 0): its edges 11-0 and 0-1 now cross the
        // far side; count by the brute-force reference and by hand.
        uv[0] = [-2.0, 0.0];
        let r = boundary_self_intersections(&tris, &uv);
        let brute = segment_self_intersections_brute_force(&r.segments, &uv);
        assert_eq!(r.pairs, brute);
        // Edge 11-0 runs from angle 330° to (-2, 0); it crosses edges 4-5, 5-6 (and 6-7 ends
        // at (-1, 0)... vertex 6 is at (-1, 0)): tally exactly by the brute force and check it
        // is non-zero and symmetric in the two moved edges.
        assert!(!r.pairs.is_empty());
        let seg = |p: [usize; 2]| (r.segments[p[0]], r.segments[p[1]]);
        let with_e0 = r.pairs.iter().filter(|p| { let (a, b) = seg(**p); a == [0, 1] || b == [0, 1] }).count();
        let with_e11 = r.pairs.iter().filter(|p| { let (a, b) = seg(**p); a == [11, 0] || b == [11, 0] }).count();
        assert_eq!(with_e0, with_e11);
        assert_eq!(r.pairs.len(), with_e0 + with_e11);
        assert!(!r.check().pass);
        assert_eq!(r.check().value, r.pairs.len() as f64);
    }

    #[test]
    fn grid_matches_brute_force_on_random_segments() {
        // Deterministic pseudo-random segments, short and long.
        let mut s = 0x9e3779b97f4a7c15u64;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut uv = Vec::new();
        let mut segs = Vec::new();
        for i in 0..400u32 {
            let p = [rnd(), rnd()];
            let len = if i % 40 == 0 { 0.8 } else { 0.03 };
            uv.push(p);
            uv.push([p[0] + len * (rnd() - 0.5), p[1] + len * (rnd() - 0.5)]);
            segs.push([2 * i, 2 * i + 1]);
        }
        // Some shared vertices and exact collinear overlaps.
        segs.push([0, 3]);
        uv.push([uv[0][0], uv[0][1]]);
        segs.push([uv.len() as u32 - 1, 1]);
        let r = segment_self_intersections(&segs, &uv);
        assert_eq!(r.pairs, segment_self_intersections_brute_force(&segs, &uv));
        assert!(r.tests < segs.len() * segs.len() / 8, "{} tests", r.tests);
    }

    #[test]
    fn grid_matches_brute_force_far_from_the_origin_with_long_spokes() {
        // Tiny segments at 1e6 (cells near the 2^-20 floor) plus spokes across everything,
        // in both axis directions, and exact touching at shared points.
        let mut s = 0x2545f4914f6cdd1du64;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut uv, mut segs) = (Vec::new(), Vec::new());
        for i in 0..300u32 {
            let p = [1e6 + 1e-3 * rnd(), -1e6 + 1e-3 * rnd()];
            let len = if i % 30 == 0 { 1e-3 } else { 2e-5 };
            uv.push(p);
            uv.push([p[0] + len * (rnd() - 0.5), p[1] + len * (rnd() - 0.5) * if i % 2 == 0 { 0.1 } else { 3.0 }]);
            segs.push([2 * i, 2 * i + 1]);
        }
        let r = segment_self_intersections(&segs, &uv);
        let brute = segment_self_intersections_brute_force(&segs, &uv);
        assert!(!brute.is_empty());
        assert_eq!(r.pairs, brute);
    }

    #[test]
    fn extreme_coordinates_terminate_and_agree_with_brute_force() {
        let m = f64::MAX;
        let t = 5e-324;
        let uv = vec![[-m, -m], [m, m], [-m, m], [m, -m], [0.0, 0.0], [t, t], [m, 0.0], [1.0, 1e300]];
        let segs = vec![[0, 1], [2, 3], [4, 5], [5, 6], [6, 7], [7, 0]];
        let r = segment_self_intersections(&segs, &uv);
        assert_eq!(r.pairs, segment_self_intersections_brute_force(&segs, &uv));
        assert!(!r.pairs.is_empty());
    }

    #[test]
    fn invalid_and_duplicate_edges() {
        let uv = vec![[0.0, 0.0], [1.0, 0.0], [f64::NAN, 0.0]];
        let r = segment_self_intersections(&[[0, 1], [1, 2], [0, 1], [5, 0]], &uv);
        assert_eq!(r.invalid, vec![1, 3]);
        assert_eq!(r.pairs, vec![[0, 2]]);
        assert_eq!(r.check().value, 3.0);
    }
}
