//! Discrete 1-forms on edges: closedness, harmonicity, periods.
//!
//! A 1-form is one value per edge of an edge list `&[[u32;2]]`, `ω[e]` the integral from
//! `edges[e][0]` (tail) to `edges[e][1]` (head); along the opposite direction it is `−ω[e]`.
//!
//! * closedness (dissertation §3.3, Def. of closed forms): for a face `[a, b, c]`,
//!   `dω(f) = ω(a→b) + ω(b→c) + ω(c→a)`; [`closedness`] reports `max_f |dω(f)|`
//!   (units of ω);
//! * harmonicity: with this crate's cotangent weights `w_ij = ½(cot α_ij + cot β_ij)` (from
//!   side lengths), `δω_i = Σ_j w_ij ω(i→j)`; a harmonic 1-form (closed and co-closed, Eq. 3.6
//!   up to the sign convention) has `δω_i = 0` at every vertex of a closed surface, and at the
//!   interior vertices of one with boundary. [`harmonicity`] reports `max_i |δω_i|` over the
//!   selected vertices (units of ω; the weights are dimensionless);
//! * periods: `∫_γ ω = Σ_k ω(v_k → v_{k+1})` along a closed vertex loop ([`period`]).
//!
//! The free functions build their indices (edge lookup, face sides, cotangent weights) per
//! call; [`FormChecker`] builds them once per mesh and runs any number of checks on forms
//! over it, with the same arithmetic (bit-identical results).
use crate::check::Check;
use crate::error::InputError;
use crate::laplacian::cotangent_laplacian;
use crate::lengths::{boundary_vertices, face_lengths_from_positions, undirected_edges, vertex_extent, EdgeIndex};
use crate::{failed, finite_or_unbounded, neumaier_sum};

/// The indices of a mesh and its edge list, built once, for checking many 1-forms on it:
/// the edge lookup, each face side's `(edge, sign)`, the undirected edges with their
/// cotangent weights (when face lengths are given) and the default vertex mask of
/// [`harmonicity`]. Errors that concern only some checks (a face side missing from the edge
/// list, a degenerate face) are kept and reported by those checks, as the free functions do.
#[derive(Debug, Clone)]
pub struct FormChecker {
    index: EdgeIndex,
    n_edges: usize,
    /// `(edge, sign)` of the sides `t[k] → t[k+1]` of every face, or the first missing side.
    sides: Result<Vec<[(usize, f64); 3]>, InputError>,
    /// `(a, b, edge, sign, w_ab)` per undirected mesh edge in `(min, max)` order, or why not.
    star: Result<Vec<(u32, u32, usize, f64, f64)>, InputError>,
    /// Referenced vertices not on a boundary edge.
    interior: Vec<bool>,
}

impl FormChecker {
    /// Index `triangles` and `edges`; `face_lengths` (`l[k]` opposite corner `k`) enable the
    /// harmonicity checks. Errors: a repeated or self-loop edge (the edge index), a length
    /// mismatch of `face_lengths`.
    pub fn new(triangles: &[[u32; 3]], edges: &[[u32; 2]], face_lengths: Option<&[[f64; 3]]>) -> Result<FormChecker, InputError> {
        let index = EdgeIndex::new(edges)?;
        let mut sides = Vec::with_capacity(triangles.len());
        let mut missing = None;
        'faces: for (f, t) in triangles.iter().enumerate() {
            let mut s = [(0usize, 0.0f64); 3];
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                match index.find(a, b) {
                    Some(es) => s[k] = es,
                    None => {
                        missing = Some(InputError::MissingEdge { face: Some(f), a, b });
                        break 'faces;
                    }
                }
            }
            sides.push(s);
        }
        let sides = match missing {
            Some(e) => Err(e),
            None => Ok(sides),
        };
        let n = vertex_extent(triangles);
        let star = match face_lengths {
            None => Err(InputError::Malformed { what: "face lengths", detail: "none given: the harmonicity checks need them".into() }),
            Some(fl) => cotangent_laplacian(triangles, fl, n).and_then(|c| {
                undirected_edges(triangles)
                    .into_iter()
                    .map(|(a, b, _)| {
                        let (e, s) = index.find(a, b).ok_or(InputError::MissingEdge { face: None, a, b })?;
                        Ok((a, b, e, s, -c.get(a as usize, b as usize)))
                    })
                    .collect()
            }),
        };
        let b = boundary_vertices(triangles, n);
        let mut interior = vec![false; n];
        for t in triangles {
            for &v in t {
                interior[v as usize] = true;
            }
        }
        for (i, x) in interior.iter_mut().enumerate() {
            *x = *x && !b[i];
        }
        Ok(FormChecker { index, n_edges: edges.len(), sides, star, interior })
    }

    fn len_ok(&self, omega: &[f64]) -> Result<(), InputError> {
        if self.n_edges != omega.len() {
            return Err(InputError::LengthMismatch { what: "omega vs edges", expected: self.n_edges, found: omega.len() });
        }
        Ok(())
    }

    /// `dω(f)` for every face (as [`face_circulation`]).
    pub fn circulation(&self, omega: &[f64]) -> Result<Vec<f64>, InputError> {
        self.len_ok(omega)?;
        let sides = self.sides.as_ref().map_err(Clone::clone)?;
        Ok(sides.iter().map(|s| neumaier_sum([s[0].1 * omega[s[0].0], s[1].1 * omega[s[1].0], s[2].1 * omega[s[2].0]])).collect())
    }

    /// `max_f |dω(f)|` (as [`closedness`]).
    pub fn closedness(&self, omega: &[f64], tolerance: f64) -> Check {
        closedness_check(self.circulation(omega), tolerance)
    }

    /// `δω_i` at every vertex (as [`codifferential`]).
    pub fn codifferential(&self, omega: &[f64]) -> Result<Vec<f64>, InputError> {
        self.len_ok(omega)?;
        let star = self.star.as_ref().map_err(Clone::clone)?;
        let mut terms: Vec<Vec<f64>> = vec![Vec::new(); self.interior.len()];
        for &(a, b, e, s, w) in star {
            let w_ab = s * omega[e];
            terms[a as usize].push(w * w_ab);
            terms[b as usize].push(-w * w_ab);
        }
        Ok(terms.into_iter().map(neumaier_sum).collect())
    }

    /// `max |δω_i|` over the masked vertices (as [`harmonicity`]).
    pub fn harmonicity(&self, omega: &[f64], vertex_mask: Option<&[bool]>, tolerance: f64) -> Check {
        match self.codifferential(omega) {
            Ok(d) => harmonicity_check(&d, vertex_mask, &self.interior, tolerance),
            Err(e) => failed("form_harmonicity", tolerance, e.to_string()),
        }
    }

    /// `∫_γ ω` along a closed loop (as [`period`]).
    pub fn period(&self, loop_vertices: &[u32], omega: &[f64]) -> Result<f64, InputError> {
        self.len_ok(omega)?;
        period_with(&self.index, loop_vertices, omega)
    }

    /// `|∫_γ ω − expected|` (as [`period_check`]).
    pub fn period_check(&self, loop_vertices: &[u32], omega: &[f64], expected: f64, tolerance: f64) -> Check {
        period_check_of(self.period(loop_vertices, omega), loop_vertices.len(), expected, tolerance)
    }
}

/// `dω(f)` for every face (see the module doc). Errors name a face side missing from the edge
/// list, a duplicate edge, or a length mismatch.
pub fn face_circulation(triangles: &[[u32; 3]], edges: &[[u32; 2]], omega: &[f64]) -> Result<Vec<f64>, InputError> {
    if edges.len() != omega.len() {
        return Err(InputError::LengthMismatch { what: "omega vs edges", expected: edges.len(), found: omega.len() });
    }
    FormChecker::new(triangles, edges, None)?.circulation(omega)
}

/// `max_f |dω(f)|` (closed forms give 0 up to rounding); tolerance in units of ω.
pub fn closedness(triangles: &[[u32; 3]], edges: &[[u32; 2]], omega: &[f64], tolerance: f64) -> Check {
    closedness_check(face_circulation(triangles, edges, omega), tolerance)
}

fn closedness_check(circulation: Result<Vec<f64>, InputError>, tolerance: f64) -> Check {
    let name = "form_closedness";
    match circulation {
        Err(e) => failed(name, tolerance, e.to_string()),
        Ok(d) => {
            let (mut worst, mut at) = (0.0f64, None);
            for (f, v) in d.iter().enumerate() {
                if crate::worse(v.abs(), worst) || at.is_none() {
                    worst = v.abs();
                    at = Some(f);
                }
            }
            let detail = match at {
                Some(f) => format!("worst face {f}: d(omega) = {:.3e}", d[f]),
                None => "no faces".into(),
            };
            Check::at_most(name, finite_or_unbounded(worst), tolerance, detail)
        }
    }
}

/// `δω_i = Σ_j w_ij ω(i→j)` at every vertex index `0..=max index` with this crate's cotangent
/// weights from per-face side lengths (`l[k]` opposite corner k). Errors: a mesh edge missing
/// from the edge list, a face that is not a triangle, length mismatches.
pub fn codifferential(
    triangles: &[[u32; 3]],
    edges: &[[u32; 2]],
    omega: &[f64],
    face_lengths: &[[f64; 3]],
) -> Result<Vec<f64>, InputError> {
    if edges.len() != omega.len() {
        return Err(InputError::LengthMismatch { what: "omega vs edges", expected: edges.len(), found: omega.len() });
    }
    FormChecker::new(triangles, edges, Some(face_lengths))?.codifferential(omega)
}

/// `max |δω_i|` over the vertices with `vertex_mask[i]` (default `None`: every referenced
/// vertex not on a boundary edge). Tolerance in units of ω.
pub fn harmonicity(
    triangles: &[[u32; 3]],
    edges: &[[u32; 2]],
    omega: &[f64],
    face_lengths: &[[f64; 3]],
    vertex_mask: Option<&[bool]>,
    tolerance: f64,
) -> Check {
    if edges.len() != omega.len() {
        let e = InputError::LengthMismatch { what: "omega vs edges", expected: edges.len(), found: omega.len() };
        return failed("form_harmonicity", tolerance, e.to_string());
    }
    match FormChecker::new(triangles, edges, Some(face_lengths)) {
        Ok(fc) => fc.harmonicity(omega, vertex_mask, tolerance),
        Err(e) => failed("form_harmonicity", tolerance, e.to_string()),
    }
}

fn harmonicity_check(delta: &[f64], vertex_mask: Option<&[bool]>, interior: &[bool], tolerance: f64) -> Check {
    let name = "form_harmonicity";
    let n = delta.len();
    let mask: &[bool] = match vertex_mask {
        Some(m) => {
            if m.len() < n {
                return failed(name, tolerance, format!("vertex_mask has {} entries, mesh needs {n}", m.len()));
            }
            &m[..n]
        }
        None => interior,
    };
    let (mut worst, mut at) = (0.0f64, None);
    for i in 0..n {
        if mask[i] && (crate::worse(delta[i].abs(), worst) || at.is_none()) {
            worst = delta[i].abs();
            at = Some(i);
        }
    }
    let detail = match at {
        Some(i) => format!("worst vertex {i}: delta(omega) = {:.3e}", delta[i]),
        None => "no vertex selected".into(),
    };
    Check::at_most(name, finite_or_unbounded(worst), tolerance, detail)
}
/// [`harmonicity`] with the metric induced by 3D `positions`.
pub fn harmonicity_positions(
    triangles: &[[u32; 3]],
    edges: &[[u32; 2]],
    omega: &[f64],
    positions: &[[f64; 3]],
    vertex_mask: Option<&[bool]>,
    tolerance: f64,
) -> Check {
    match face_lengths_from_positions(positions, triangles) {
        Ok(fl) => harmonicity(triangles, edges, omega, &fl, vertex_mask, tolerance),
        Err(e) => failed("form_harmonicity", tolerance, e.to_string()),
    }
}

/// `∫_γ ω` along the closed loop `loop_vertices = [v_0, …, v_{n−1}]`: the sum of
/// `ω(v_k → v_{k+1})` for consecutive vertices, closing with `v_{n−1} → v_0` unless the
/// list already ends where it starts. Errors name a step that is not an edge.
pub fn period(loop_vertices: &[u32], edges: &[[u32; 2]], omega: &[f64]) -> Result<f64, InputError> {
    if edges.len() != omega.len() {
        return Err(InputError::LengthMismatch { what: "omega vs edges", expected: edges.len(), found: omega.len() });
    }
    if loop_vertices.len() < 2 {
        return Err(InputError::Malformed { what: "loop", detail: format!("{} vertices is not a loop", loop_vertices.len()) });
    }
    let index = EdgeIndex::new(edges)?;
    period_with(&index, loop_vertices, omega)
}

fn period_with(index: &EdgeIndex, loop_vertices: &[u32], omega: &[f64]) -> Result<f64, InputError> {
    if loop_vertices.len() < 2 {
        return Err(InputError::Malformed { what: "loop", detail: format!("{} vertices is not a loop", loop_vertices.len()) });
    }
    let mut verts = loop_vertices.to_vec();
    if verts.first() != verts.last() {
        verts.push(verts[0]);
    }
    let mut terms = Vec::with_capacity(verts.len());
    for w in verts.windows(2) {
        let (e, s) = index.find(w[0], w[1]).ok_or(InputError::MissingEdge { face: None, a: w[0], b: w[1] })?;
        terms.push(s * omega[e]);
    }
    Ok(neumaier_sum(terms))
}

/// `|∫_γ ω − expected|` along a closed loop (see [`period`]); tolerance in units of ω.
pub fn period_check(loop_vertices: &[u32], edges: &[[u32; 2]], omega: &[f64], expected: f64, tolerance: f64) -> Check {
    period_check_of(period(loop_vertices, edges, omega), loop_vertices.len(), expected, tolerance)
}

fn period_check_of(p: Result<f64, InputError>, steps: usize, expected: f64, tolerance: f64) -> Check {
    let name = "form_period";
    match p {
        Ok(p) => Check::at_most(
            name,
            finite_or_unbounded((p - expected).abs()),
            tolerance,
            format!("period {p:.12} vs expected {expected:.12} over {steps} steps"),
        ),
        Err(e) => failed(name, tolerance, e.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 3×3 grid of unit squares split into triangles, its edges, face lengths, and the
    /// exact form `d(x + 2y)` (closed; not co-closed at every interior vertex).
    fn grid() -> (Vec<[u32; 3]>, Vec<[u32; 2]>, Vec<[f64; 3]>, Vec<f64>, Vec<[f64; 2]>) {
        let p: Vec<[f64; 2]> = (0..16).map(|i| [(i % 4) as f64, (i / 4) as f64 * 1.1]).collect();
        let mut tris = vec![];
        for y in 0..3u32 {
            for x in 0..3u32 {
                let v = y * 4 + x;
                tris.push([v, v + 1, v + 5]);
                tris.push([v, v + 5, v + 4]);
            }
        }
        let edges: Vec<[u32; 2]> = undirected_edges(&tris).into_iter().map(|(a, b, _)| [b, a]).collect();
        let d = |a: [f64; 2], b: [f64; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        let fl: Vec<[f64; 3]> =
            tris.iter().map(|t| [d(p[t[1] as usize], p[t[2] as usize]), d(p[t[2] as usize], p[t[0] as usize]), d(p[t[0] as usize], p[t[1] as usize])]).collect();
        let f = |v: u32| p[v as usize][0] + 2.0 * p[v as usize][1] + (p[v as usize][0] * p[v as usize][1]).powi(2);
        let omega: Vec<f64> = edges.iter().map(|e| f(e[1]) - f(e[0])).collect();
        (tris, edges, fl, omega, p)
    }

    #[test]
    fn checker_matches_the_free_functions_and_fails_on_a_planted_defect() {
        let (tris, edges, fl, omega, _) = grid();
        let fc = FormChecker::new(&tris, &edges, Some(&fl)).unwrap();
        assert_eq!(fc.circulation(&omega).unwrap(), face_circulation(&tris, &edges, &omega).unwrap());
        assert_eq!(fc.codifferential(&omega).unwrap(), codifferential(&tris, &edges, &omega, &fl).unwrap());
        let (a, b) = (fc.harmonicity(&omega, None, 1e-9), harmonicity(&tris, &edges, &omega, &fl, None, 1e-9));
        assert_eq!((a.value, a.pass, &a.detail), (b.value, b.pass, &b.detail));
        assert!(!a.pass, "d of a non-harmonic function is not co-closed");
        let c = fc.closedness(&omega, 1e-12);
        assert!(c.pass, "{c:?}");
        let lp = [0u32, 1, 5, 4];
        assert_eq!(fc.period(&lp, &omega).unwrap(), period(&lp, &edges, &omega).unwrap());
        assert!(fc.period_check(&lp, &omega, 0.0, 1e-12).pass);
        // planted defect: one edge value off by 1e-3 breaks closedness and the loop's period
        let mut bad = omega.clone();
        let (e, _) = EdgeIndex::new(&edges).unwrap().find(0, 1).unwrap();
        bad[e] += 1e-3;
        let c = fc.closedness(&bad, 1e-6);
        assert!(!c.pass && c.value > 9e-4, "{c:?}");
        assert_eq!(c.value, closedness(&tris, &edges, &bad, 1e-6).value);
        assert!(!fc.period_check(&lp, &bad, 0.0, 1e-6).pass);
        // errors are still reported by the checks that need the missing pieces
        assert!(!fc.closedness(&omega[1..], 1.0).pass);
        let short = FormChecker::new(&tris, &edges[1..], Some(&fl)).unwrap();
        let c = short.closedness(&omega[1..], 1.0);
        assert!(!c.pass && c.detail.contains("face"), "{c:?}");
        let nofl = FormChecker::new(&tris, &edges, None).unwrap();
        assert!(!nofl.harmonicity(&omega, None, 1.0).pass);
        assert!(nofl.closedness(&omega, 1e-12).pass);
    }
}
