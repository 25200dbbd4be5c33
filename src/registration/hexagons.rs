//! The two right-angled hexagons of a pants (dissertation §4.4.4), from lifted boundary axes.
//!
//! **Lifts.** In one lift of the pants `P` (faces reached from a base face by a breadth-first
//! walk inside `P`, charts composed with the side pairings crossed), each boundary `γ_i` has
//! the lift adjacent to the first face of `P` along it; its deck element is
//! `A_i = T_f · A_F · T_f⁻¹` (`A_F` the holonomy in the domain coordinates of that face, see
//! [`super::geodesics::TracedGeodesic::local_holonomy`]), oriented with `P` on its left. On a
//! closed surface all three factors are 256-bit products of the side pairings: `T_f` the
//! pairings crossed on the tree path to `f` (`tree_chart_hp`), `A_F` the walk's own loop
//! ([`super::geodesics::TracedGeodesic::local_loop_holonomy_hp`]) rather than the word's
//! holonomy, whose product of generators differs from the pairings' by their roundings
//! amplified along the word (with f64 charts and the word's holonomy `genus_surface(3, 16)`
//! read relations of 1.1e-9, and 4.0e-8 on a metric changed by 1e-12). Tree
//! paths from the base face do not cross, so the three lollipops satisfy `A_a A_b A_c = ±I`
//! for one of the two cyclic orders — the order is the one with the smaller residual, and the
//! residual is a gating check (`pants{p}_relation`).
//!
//! A boundary of the surface itself (surfaces with boundary) is lifted from a pants face `f`
//! along it: `A = T_f · B_f · T_f⁻¹`, `B_f` the holonomy of that boundary loop read from `f`
//! ([`crate::ricci::fuchsian::loop_deck_transformation_from_hp`]), the pants on its left.
//!
//! **Hexagons.** With `A_a A_b A_c = I`, `A_a = ρ_ca ρ_ab`, `A_b = ρ_ab ρ_bc`, `A_c = ρ_bc ρ_ca`
//! for the reflections `ρ` in the three seams, so the axes `L_a, L_b, L_c` carry the alternate
//! sides of one hexagon `H₁` whose other sides are the common perpendiculars (the seams,
//! [`crate::hyperbolic::poincare::common_perpendicular`]); the other hexagon is its mirror
//! `ρ_ab(H₁)`, whose third line `ρ_ab(L_c)` is the axis of `A_b A_a`, built the same way from
//! `L_a, L_b` and that axis. Both are moved by one disk automorphism so that `H₁`'s Klein
//! centroid is at the origin, listed counter-clockwise, and converted to the Klein model
//! (Eq. 4.6, `k = 2z/(1+|z|²)`), where they are convex polygons.
//!
//! **Seams on the mesh.** [`super::seams`] then traces the three seams (`H₁`'s sides 1, 3, 5)
//! across the pants mesh, cuts it along them into the two hexagon meshes
//! ([`PantsHexagons::seams`]) and lays each out isometrically; the hexagon frame it works in is
//! the one of [`Hexagon::poincare`] (charts of the lift, then the two normalising
//! automorphisms), `H₂`'s mesh is laid out from a piece across the seam joining the lines of
//! `A_a` and `A_b` (the mirror). Their checks ([`PantsHexagons::seam_checks`]) gate with the
//! others.
use super::geodesics::{Charts, TracedGeodesic};
use super::seams::{trace_and_cut, PantsMeshRef, PantsSeams};
use super::pants::{identity_residual, Cut, PantsBoundary, PantsParams, Side};
use crate::hyperbolic::poincare::to_klein;
use crate::hyperbolic::{Mobius, C64};
use crate::report::Check;
use crate::ricci::fuchsian::{axis, hp_from, hp_inverse, hp_mul, hp_round, HpMatrix};
use crate::HalfedgeId;
use std::collections::VecDeque;

/// One right-angled hexagon.
#[derive(Debug, Clone, PartialEq)]
pub struct Hexagon {
    /// Vertices in the Poincaré disk, counter-clockwise; side `k` runs from vertex `k` to `k+1`.
    pub poincare: [[f64; 2]; 6],
    /// The same vertices in the Klein model.
    pub klein: [[f64; 2]; 6],
    /// The pants boundary (index into [`super::pants::Pants::boundaries`]) carrying sides
    /// 0, 2, 4; sides 1, 3, 5 are seams.
    pub boundary: [usize; 3],
    /// Interior angles (verify).
    pub angles: [f64; 6],
    /// Side lengths (verify).
    pub sides: [f64; 6],
}

/// The hexagons of one pants and what was measured on them.
#[derive(Debug, Clone)]
pub struct PantsHexagons {
    /// `H₁` and its mirror `H₂`.
    pub hexagons: [Hexagon; 2],
    /// `min ‖A_a A_b A_c ∓ I‖_F / (‖A_a‖_F ‖A_b‖_F ‖A_c‖_F)` of the lifted boundaries (the
    /// relative backward error of the product).
    pub relation_residual: f64,
    /// The cyclic order `(a, b, c)` of the boundaries found.
    pub order: [usize; 3],
    /// verify's measurements.
    pub reports: [verify::pants::HexagonReport; 2],
    /// Boundary lengths (pants order).
    pub boundary_lengths: [f64; 3],
    /// The seams traced on the pants mesh and the two hexagon meshes
    /// ([`super::seams`]), or why they could not be built (a failing check).
    pub seams: Result<PantsSeams, String>,
    /// Whether the seams were asked for ([`PantsParams::hexagon_meshes`]); when not, `seams`
    /// is `Err` saying so and no seam check is made.
    pub seams_requested: bool,
    /// Seconds spent tracing the seams and cutting the hexagon meshes (their layout and
    /// verify's measurements included).
    pub seams_seconds: f64,
}

impl PantsHexagons {
    /// The sides in the labelling `(b0/2, seam01, b1/2, seam12, b2/2, seam20)` by pants
    /// boundary index.
    pub fn canonical_sides(h: &Hexagon) -> [f64; 6] {
        let mut half = [0.0; 3];
        let mut seam = [[0.0; 3]; 3];
        for j in 0..3 {
            half[h.boundary[j]] = h.sides[2 * j];
            let (x, y) = (h.boundary[j], h.boundary[(j + 1) % 3]);
            seam[x][y] = h.sides[2 * j + 1];
            seam[y][x] = h.sides[2 * j + 1];
        }
        [half[0], seam[0][1], half[1], seam[1][2], half[2], seam[2][0]]
    }

    /// The gating checks of pants `p`.
    pub fn checks(&self, p: usize, params: &PantsParams) -> Vec<Check> {
        let mut out = vec![Check::at_most(
            &format!("pants{p}_relation"),
            self.relation_residual,
            1e-8,
            format!("min |A_a A_b A_c -+ I|_F / (|A_a| |A_b| |A_c|) of the lifted boundaries, order {:?}", self.order),
        )
        .because("the three boundary lollipops of a pants multiply to the identity; relative rounding of the products of side pairings along the walks (1e-10 on the corpus)")];
        for (h, r) in self.reports.iter().enumerate() {
            out.extend(r.checks(&format!("pants{p}_hexagon{h}_"), params.angle_tolerance, params.length_tolerance, params.law_tolerance));
        }
        out.push(verify::pants::congruence(
            &format!("pants{p}_hexagon_congruence"),
            &Self::canonical_sides(&self.hexagons[0]),
            &Self::canonical_sides(&self.hexagons[1]),
            params.length_tolerance,
        ));
        out.extend(self.seam_checks(p, params));
        out
    }

    /// The gating checks of the seams and hexagon meshes of pants `p` ([`super::seams`]).
    pub fn seam_checks(&self, p: usize, params: &PantsParams) -> Vec<Check> {
        if !self.seams_requested {
            return Vec::new();
        }
        let s = match &self.seams {
            Ok(s) => s,
            Err(e) => {
                return vec![Check::at_most(&format!("pants{p}_seams"), verify::UNBOUNDED, 0.0, format!("the seams could not be traced and cut: {e}"))
                    .because("each pants is cut along its three seams into two hexagon meshes; a failure to do so fails the decomposition")]
            }
        };
        let mut out = Vec::new();
        let n_faces: usize = s.meshes.iter().map(|m| m.triangles.len()).sum();
        let area_tol = SEAM_AREA_TOLERANCE + 1e-11 * n_faces as f64;
        for (h, m) in s.meshes.iter().enumerate() {
            out.extend(m.report.checks(&format!("pants{p}_hexmesh{h}_"), SEAM_ANGLE_TOLERANCE, area_tol, params.length_tolerance.max(SEAM_LAYOUT_TOLERANCE)));
        }
        let h1 = &self.hexagons[0];
        if let Some(m0) = s.meshes.first() {
            for (j, seam) in s.seams.iter().enumerate() {
                let measured = m0.report.arcs[2 * j + 1];
                out.push(
                    Check::at_most(
                        &format!("pants{p}_seam{j}_side"),
                        verify::pants::finite_or_max((measured - h1.sides[2 * j + 1]).abs()),
                        params.length_tolerance,
                        format!(
                            "seam between boundaries {:?}: {} crossings, length on the hexagon mesh {measured:.12} (verify; traced {:.12}) vs the hexagon's seam side {:.12}",
                            seam.boundaries,
                            seam.crossings.len(),
                            seam.length,
                            h1.sides[2 * j + 1]
                        ),
                    )
                    .because("the traced seam is the common perpendicular of the two lifted boundary axes, the hexagon's seam side; rounding of the layouts and the feet"),
                );
            }
            if let Some(m1) = s.meshes.get(1) {
                out.push(verify::pants::congruence(&format!("pants{p}_hexmesh_sides"), &m0.report.arcs, &m1.report.arcs, params.length_tolerance));
                let alt: f64 = (0..3)
                    .map(|j| (m0.report.arcs[2 * j] + m1.report.arcs[2 * j] - self.boundary_lengths[h1.boundary[j]]).abs())
                    .fold(0.0, f64::max);
                out.push(
                    Check::at_most(&format!("pants{p}_hexmesh_boundaries"), verify::pants::finite_or_max(alt), params.length_tolerance, "max over the three boundaries of |(its arc in hexagon 0) + (its arc in hexagon 1) - its length|")
                        .because("the two feet of the seams on a boundary cut it into the alternate sides of the two hexagons; rounding of the feet"),
                );
            }
        }
        out
    }
}

/// Tolerance (radians) of the corner angles of a hexagon mesh (sum of its face angles at a
/// seam foot).
pub const SEAM_ANGLE_TOLERANCE: f64 = 1e-7;
/// Smallest tolerance (length units) of the isometric layout of a hexagon mesh against the
/// analytic hexagon (the check uses `max(PantsParams::length_tolerance, this)`: the analytic
/// hexagon itself is only as accurate as its sides, 1.0e-7 on the 6k-face subdivision of
/// eight.off).
pub const SEAM_LAYOUT_TOLERANCE: f64 = 1e-7;
/// Base tolerance of the area of a hexagon mesh (plus 1e-11 per face).
pub const SEAM_AREA_TOLERANCE: f64 = 1e-9;

/// The ideal end points (repelling, attracting) of the axis of a hyperbolic map.
type Line = (C64, C64);

fn geodesic_of(m: &Mobius) -> Result<Line, String> {
    let ax = axis(m).ok_or("a lifted boundary is not hyperbolic")?;
    Ok((C64::new(ax.repelling[0], ax.repelling[1]), C64::new(ax.attracting[0], ax.attracting[1])))
}

/// Feet `(on l1, on l2)` of the common perpendicular of two ultraparallel lines given by their
/// ideal end points. In the upper half-plane `S(z) = λ (z − a₁)/(z − a₂)` sending `l1` to the
/// imaginary axis, `l2` becomes the half-circle over `[x₁, x₂]` (`x₁ x₂ > 0`, ultraparallel),
/// the perpendicular is the half-circle `|w| = √(x₁ x₂)` (its power w.r.t. the circle over
/// `[x₁, x₂]` is `x₁ x₂`), with feet `i√(x₁x₂)` and `2x₁x₂/(x₁+x₂) + i y` on the circle.
/// (A closed form in the half-plane: the disk construction of
/// `hyperbolic::poincare::common_perpendicular` rejects some far-apart pairs of long
/// boundaries as degenerate.)
fn perpendicular_feet(l1: Line, l2: Line) -> Result<(C64, C64), String> {
    let (a1, a2) = l1;
    let s0 = |z: C64| (z - a1) / (z - a2);
    let mid = a1 + a2;
    let e = if mid.abs() > 1e-3 { mid.scale(1.0 / mid.abs()) } else { C64::new(-a1.im, a1.re) };
    let d = s0(e);
    if !(d.abs() > 0.0 && d.abs().is_finite()) {
        return Err("degenerate line".into());
    }
    let mut lam = d.conj().scale(1.0 / d.abs());
    if (lam * s0(C64::ZERO)).im < 0.0 {
        lam = -lam;
    }
    let s = |z: C64| lam * s0(z);
    let (x1, x2) = (s(l2.0).re, s(l2.1).re);
    if !(x1 * x2 > 0.0) || !x1.is_finite() || !x2.is_finite() {
        return Err(format!("the lines are not ultraparallel (half-plane end points {x1:e}, {x2:e})"));
    }
    let r2 = x1 * x2;
    let r = r2.sqrt();
    let x = 2.0 * r2 / (x1 + x2);
    let y = (r2 - x * x).max(0.0).sqrt();
    let back = |w: C64| {
        let w = w / lam;
        (w * a2 - a1) / (w - C64::ONE)
    };
    Ok((back(C64::new(0.0, r)), back(C64::new(x, y))))
}

/// The six vertices of the right-angled hexagon with alternate sides on `l[0], l[1], l[2]`.
fn hexagon_from_lines(l: [&Line; 3]) -> Result<[C64; 6], String> {
    let p01 = perpendicular_feet(*l[0], *l[1]).map_err(|e| format!("perpendicular 0-1: {e}"))?;
    let p12 = perpendicular_feet(*l[1], *l[2]).map_err(|e| format!("perpendicular 1-2: {e}"))?;
    let p20 = perpendicular_feet(*l[2], *l[0]).map_err(|e| format!("perpendicular 2-0: {e}"))?;
    Ok([p20.1, p01.0, p01.1, p12.0, p12.1, p20.0])
}

fn signed_area_klein(v: &[C64; 6]) -> f64 {
    let k: Vec<C64> = v.iter().map(|&z| to_klein(z)).collect();
    (0..6).map(|i| k[i].cross(k[(i + 1) % 6])).sum::<f64>() * 0.5
}

/// A counter-clockwise hexagon from three lines labelled by pants boundary indices.
fn ccw_hexagon(lines: [&Line; 3], labels: [usize; 3]) -> Result<([C64; 6], [usize; 3]), String> {
    let v = hexagon_from_lines(lines)?;
    if signed_area_klein(&v) > 0.0 {
        return Ok((v, labels));
    }
    let v = hexagon_from_lines([lines[0], lines[2], lines[1]])?;
    Ok((v, [labels[0], labels[2], labels[1]]))
}

/// The high-precision deck chart of face `f` of a pants lift: the pairings crossed on the
/// breadth-first tree path from `f0` (`parent`: each face's parent and the half-edge crossed)
/// multiplied unrounded, in the order the f64 charts were.
fn tree_chart_hp(charts: &Charts, parent: &std::collections::HashMap<usize, (usize, Option<HalfedgeId>)>, f0: usize, f: usize) -> Result<HpMatrix, String> {
    let mut crossed = Vec::new();
    let mut g = f;
    while g != f0 {
        let &(up, h) = parent.get(&g).ok_or("a pants face outside the breadth-first tree")?;
        if let Some(h) = h.filter(|&h| charts.pairing(h).is_some()) {
            crossed.push(h);
        }
        g = up;
    }
    Ok(crossed.iter().rev().fold(crate::ricci::fuchsian::hp_identity(), |t, &h| charts.cross_hp(&t, h)))
}

/// `t · m · t⁻¹` in high precision, not rounded.
fn conjugate_hp_exact(t: &HpMatrix, m: &HpMatrix) -> HpMatrix {
    hp_mul(&hp_mul(t, m), &hp_inverse(t))
}

/// `t · m · t⁻¹` in high precision, rounded once (SU(1,1) form).
fn conjugate_hp(t: &HpMatrix, m: &HpMatrix) -> Result<Mobius, String> {
    let c = hp_mul(&hp_mul(t, m), &hp_inverse(t));
    hp_round(&c).and_then(|x| crate::ricci::fuchsian::su11_projection(&x)).ok_or_else(|| "a lifted boundary is singular".to_string())
}

/// The hexagons of pants `p` of the cut (see the module doc).
pub(crate) fn pants_hexagons(
    charts: &Charts,
    geos: &[&TracedGeodesic],
    cut: &Cut,
    p: usize,
    boundaries: &[PantsBoundary],
    hexagon_meshes: bool,
    seam_opts: super::seams::SeamOptions,
) -> Result<PantsHexagons, String> {
    if boundaries.len() != 3 {
        return Err(format!("{} boundaries (a pants has 3)", boundaries.len()));
    }
    let faces = &cut.pants_faces[p];
    let sm = &cut.sliced_mesh;
    // breadth-first charts inside the pants
    // (charts multiplied in high precision, rounded per face)
    let mut chart_hp: std::collections::HashMap<usize, crate::ricci::fuchsian::HpMatrix> = std::collections::HashMap::new();
    let mut chart: std::collections::HashMap<usize, Mobius> = std::collections::HashMap::new();
    let f0 = faces[0];
    chart.insert(f0, Mobius::IDENTITY);
    chart_hp.insert(f0, crate::ricci::fuchsian::hp_identity());
    let mut order = vec![f0];
    let mut q = VecDeque::from([f0]);
    // high-precision charts per face only where they are used (Charts::has_hp): a 256-bit
    // matrix per face is most of this function's time on a 100k-vertex closed surface. A
    // closed surface's lifts take the high-precision chart of their three faces from the
    // breadth-first tree instead (`tree_chart_hp`): the pairings crossed on the way
    // multiplied unrounded, as the walks' deck charts are (`geodesics`)
    let hp = charts.has_hp();
    let mut parent: std::collections::HashMap<usize, (usize, Option<HalfedgeId>)> = std::collections::HashMap::new();
    while let Some(f) = q.pop_front() {
        let t = if hp { chart_hp.get(&f).cloned() } else { None };
        for k in 0..3 {
            let x = HalfedgeId::from_idx(3 * f + k);
            let Some(g) = sm.face(sm.twin(x)) else { continue };
            if chart.contains_key(&g.idx()) {
                continue;
            }
            let (tg, tr) = match (cut.face_sides[f][k], &t) {
                (Some(h), Some(t)) if charts.pairing(h).is_some() => {
                    let tg = charts.cross_hp(t, h);
                    let tr = hp_round(&tg).and_then(|m| crate::ricci::fuchsian::su11_projection(&m)).ok_or("a pants chart is singular")?;
                    (Some(tg), tr)
                }
                // f64 charts (closed surfaces; see Charts::has_hp)
                (Some(h), _) => (t.clone(), charts.cross(&chart[&f], h)),
                (None, _) => (t.clone(), chart[&f]),
            };
            chart.insert(g.idx(), tr);
            if !hp {
                parent.insert(g.idx(), (f, cut.face_sides[f][k]));
            }
            if let Some(tg) = tg {
                chart_hp.insert(g.idx(), tg);
            }
            order.push(g.idx());
            q.push_back(g.idx());
        }
    }
    // lifted boundaries
    // kept unrounded until they are moved near the origin (below): a lift far from the base
    // frame has entries ~e^d, and rounding it there would cost ε·e^{2d} once centred
    let mut lifts_hp: Vec<HpMatrix> = Vec::with_capacity(3);
    for b in boundaries {
        if b.surface_boundary {
            // a face of the pants along the surface's boundary loop b.curve
            let mut found = None;
            'faces: for &f in &order {
                for h in cut.face_sides[f].iter().flatten() {
                    if cut.boundary_loop_of.get(h) == Some(&b.curve) {
                        found = Some((f, *h));
                        break 'faces;
                    }
                }
            }
            let (f, h) = found.ok_or_else(|| format!("no face along surface boundary {}", b.curve))?;
            let bl = charts.mesh().boundary_loops().get(b.curve).cloned().ok_or("boundary loop out of range")?;
            let i = bl.iter().position(|&x| x == h).ok_or("boundary half-edge not on its loop")?;
            let lp: Vec<HalfedgeId> = bl[i..].iter().chain(&bl[..i]).copied().collect();
            let local = match crate::ricci::fuchsian::loop_deck_transformation_hp(charts.layout, &charts.group, h, &lp) {
                Some(m) => Some(m),
                None => crate::ricci::fuchsian::loop_deck_transformation_from_hp(charts.layout, &charts.group, h, &lp).map(|m| hp_from(&m)),
            }
            .ok_or_else(|| format!("surface boundary {}: no holonomy from face {f}", b.curve))?;
            // the loop runs with the surface (the pants) on its left
            lifts_hp.push(conjugate_hp_exact(chart_hp.get(&f).ok_or("no high-precision pants chart")?, &local));
            continue;
        }
        let mut found = None;
        for &f in &order {
            if let Some((gi, si)) = cut.face_chords[f][1] {
                if gi != b.curve {
                    continue;
                }
                let left = cut.entry_vertex(gi, si) == Some(cut.refined_triangles[f][1]);
                let side = if left { Side::Left } else { Side::Right };
                if side == b.side {
                    found = Some((f, si));
                    break;
                }
            }
        }
        let (f, si) = found.ok_or_else(|| format!("no face along boundary curve {} ({:?} side)", b.curve, b.side))?;
        let a = if charts.has_hp() {
            conjugate_hp_exact(chart_hp.get(&f).ok_or("no high-precision pants chart")?, &geos[b.curve].local_holonomy_hp(si))
        } else {
            conjugate_hp_exact(&tree_chart_hp(charts, &parent, f0, f)?, &geos[b.curve].local_loop_holonomy_hp(si))
        };
        lifts_hp.push(if b.side == Side::Left { a } else { hp_inverse(&a) });
    }
    let mut lifts: Vec<Mobius> = lifts_hp.iter().map(|m| conjugate_hp(&crate::ricci::fuchsian::hp_identity(), m)).collect::<Result<_, _>>()?;
    // conjugate the lifts so that the Klein centroid of their six fixed points is at the
    // origin: the perpendiculars are then constructed near the centre, where f64 resolves
    // the disk best (a pants lift far from the base frame loses ε/(1 − |z|))
    let mut cen = C64::ZERO;
    for a in &lifts {
        let ax = axis(a).ok_or("a lifted boundary is not hyperbolic")?;
        cen += C64::new(ax.repelling[0], ax.repelling[1]) + C64::new(ax.attracting[0], ax.attracting[1]);
    }
    let cen = cen.scale(1.0 / 6.0);
    let mut nconj = Mobius::IDENTITY;
    if cen.norm_sqr() < 1.0 {
        let mz = cen.scale(1.0 / (1.0 + (1.0 - cen.norm_sqr()).sqrt()));
        if let Ok(n) = Mobius::new(C64::ONE, -mz, -mz.conj(), C64::ONE) {
            nconj = n;
            // conjugated in high precision, rounded once near the origin
            let nh = hp_from(&n);
            for (a, m) in lifts.iter_mut().zip(&lifts_hp) {
                *a = conjugate_hp(&nh, m)?;
            }
        }
    }
    // the cyclic order with A_a A_b A_c = ±I
    let fro = |m: &Mobius| m.entries().iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
    let scale = fro(&lifts[0]) * fro(&lifts[1]) * fro(&lifts[2]);
    let r012 = identity_residual(&lifts[0].compose(&lifts[1]).compose(&lifts[2])) / scale;
    let r021 = identity_residual(&lifts[0].compose(&lifts[2]).compose(&lifts[1])) / scale;
    let ord = if r012 <= r021 { [0, 1, 2] } else { [0, 2, 1] };
    let relation_residual = r012.min(r021);
    let (aa, ab, ac) = (lifts[ord[0]], lifts[ord[1]], lifts[ord[2]]);
    let la = geodesic_of(&aa)?;
    let lb = geodesic_of(&ab)?;
    let lc = geodesic_of(&ac)?;
    let lc2 = geodesic_of(&ab.compose(&aa))?;
    let (v1, lab1) = ccw_hexagon([&la, &lb, &lc], ord)?;
    let (v2, lab2) = ccw_hexagon([&la, &lb, &lc2], ord)?;
    // normalise: H1's Klein centroid to the origin
    let mut m = C64::ZERO;
    for z in &v1 {
        m += to_klein(*z);
    }
    let m = m.scale(1.0 / 6.0);
    let mz = m.scale(1.0 / (1.0 + (1.0 - m.norm_sqr()).max(0.0).sqrt()));
    let phi = |z: C64| (z - mz) / (C64::ONE - mz.conj() * z);
    let lengths = [boundaries[0].length, boundaries[1].length, boundaries[2].length];
    let make = |v: [C64; 6], lab: [usize; 3]| -> (Hexagon, verify::pants::HexagonReport) {
        let pz: [[f64; 2]; 6] = v.map(|z| {
            let w = phi(z);
            [w.re, w.im]
        });
        let kz = pz.map(verify::pants::poincare_to_klein);
        let rep = verify::pants::hexagon(&pz, [lengths[lab[0]], lengths[lab[1]], lengths[lab[2]]]);
        (Hexagon { poincare: pz, klein: kz, boundary: lab, angles: rep.angles, sides: rep.sides }, rep)
    };
    let (h1, r1) = make(v1, lab1);
    let (h2, r2) = make(v2, lab2);
    // the seams on the pants mesh, in the hexagon frame z -> phi(n(chart(z)))
    let frame = |z: C64| phi(nconj.apply_c64(z));
    // H2 is H1 reflected in the seam joining the lines of A_a and A_b
    let mirror = (0..3).find(|&j| {
        let (x, y) = (h1.boundary[j], h1.boundary[(j + 1) % 3]);
        (x == ord[0] && y == ord[1]) || (x == ord[1] && y == ord[0])
    });
    let t_seams = std::time::Instant::now();
    let seams = match mirror {
        _ if !hexagon_meshes => Err("not requested (PantsParams::hexagon_meshes = false)".to_string()),
        Some(m) => pants_seams(charts, cut, p, boundaries, &chart, &order, &frame, &h1, &h2, m, seam_opts),
        None => Err("no seam of H1 joins the first two lifted boundaries".to_string()),
    };
    Ok(PantsHexagons { hexagons: [h1, h2], relation_residual, order: ord, reports: [r1, r2], boundary_lengths: lengths, seams, seams_requested: hexagon_meshes, seams_seconds: t_seams.elapsed().as_secs_f64() })
}

/// The pants mesh of pants `p` (the compaction of [`super::pants::decompose`]: vertices
/// numbered in order of first appearance over its faces) and its seams.
#[allow(clippy::too_many_arguments)]
fn pants_seams(
    charts: &Charts,
    cut: &Cut,
    p: usize,
    boundaries: &[PantsBoundary],
    chart: &std::collections::HashMap<usize, Mobius>,
    order: &[usize],
    frame: &dyn Fn(C64) -> C64,
    h1: &Hexagon,
    h2: &Hexagon,
    mirror_seam: usize,
    seam_opts: super::seams::SeamOptions,
) -> Result<PantsSeams, String> {
    let faces = &cut.pants_faces[p];
    let (tris, pos, fl, n_pants_vertices) = cut.pants_mesh(p);
    let local_of: std::collections::HashMap<usize, usize> = faces.iter().enumerate().map(|(i, &f)| (f, i)).collect();
    // a face not split by the cutting curves: its corners are domain vertices
    let f0 = order
        .iter()
        .copied()
        .find(|&f| cut.face_chords[f].iter().all(|c| c.is_none()) && cut.face_sides[f].iter().all(|h| h.is_some()))
        .ok_or("every face of the pants is split by a cutting curve (no face to start the seams from)")?;
    let o = cut.face_origin[f0].idx();
    let t = chart.get(&f0).ok_or("the start face has no chart")?;
    let z0 = [0, 1, 2].map(|k| frame(t.apply_c64(charts.poincare(o, k))));
    let boundary_of = |i: usize, k: usize| -> Option<usize> {
        let f = faces[i];
        if let Some((gi, si)) = cut.face_chords[f][k] {
            let left = cut.entry_vertex(gi, si) == Some(cut.refined_triangles[f][1]);
            let side = if left { Side::Left } else { Side::Right };
            return boundaries.iter().position(|b| !b.surface_boundary && b.curve == gi && b.side == side);
        }
        let h = cut.face_sides[f][k]?;
        let j = *cut.boundary_loop_of.get(&h)?;
        boundaries.iter().position(|b| b.surface_boundary && b.curve == j)
    };
    let pm = PantsMeshRef { triangles: &tris, face_lengths: &fl, positions: &pos, n_vertices: n_pants_vertices };
    trace_and_cut(&pm, (local_of[&f0], z0), h1, h2, mirror_seam, &boundary_of, seam_opts)
}

