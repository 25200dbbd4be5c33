//! The target as a hyperbolic atlas of one-ring charts with Möbius transitions (issue 12
//! item 3, dissertation §4.4.5), the gauge in which the landmarked registration transfers the
//! source edges and diffuses. Entry: [`TargetAtlas::new`].
//!
//! **Why.** [`super::correspondence::TargetCover`] places every source vertex's lift at the
//! root-frame position of its image vertex's representative copy, and the transferred edge
//! classes `K_vw = H(h_1)⋯H(h_k)` are products of `H(h) = D_a⁻¹ D_b`, the copies' deck
//! elements. A cut surface with `k` landmark slits has hyperbolic area `2π(k − 1)` (+ the
//! original boundary's share), so its fundamental domain reaches far towards the circle in
//! the root frame: deck elements with entries `E ≫ 1`, whose f64 products cancel to `ε E²`
//! (conte69 with 10 curves: a face relation `|K_01 K_12 K_20 − I|` of 1.1e6 in f64).
//!
//! **The atlas.** Chart `u` (one per target vertex) is the root frame moved by
//! `T_u(z) = (z − p_u)/(1 − p̄_u z)`, `p_u` the representative copy's position, so vertex `u`
//! is at the chart's origin. The transition of the target half-edge `h = u → u′` is
//! `H′(h) = T_u H(h) T_{u′}⁻¹`: an isometry moving the origin by about the length of the edge
//! (entries ≈ `cosh(ℓ/2)`, moderate). The copies' deck elements `D_s` are the breadth-first
//! products of the deck group's 256-bit side pairings ([`crate::ricci::fuchsian::DeckGroup::pairings_hp`],
//! through [`crate::registration::geodesics::Charts::cross_hp`]), and `H′(h)` is evaluated
//! in [`HP_BITS`]-bit arithmetic and rounded once: the cancellation of the large entries
//! happens before rounding. A source vertex `v`'s lift then sits near the origin of chart
//! `φ(v)` (the gauge `g(v) = T_{φ(v)}(f(v))`), its edge term is `d(g(v), K′_vw g(w))` with
//! `K′_vw = T_{φ(v)} K_vw T_{φ(w)}⁻¹ = H′(h_1)⋯H′(h_k)` — the same equivariant energy
//! (conjugation by the `T`s is an isometry) with moderate matrices. Face relations, boundary
//! classes (traces) and the evaluation are conjugation invariant; the root-frame point of an
//! image is `T_{φ(v)}⁻¹(g(v))` ([`TargetAtlas::from_chart`]).
use super::correspondence::{face_relations, transfer_edges_with, TargetCover, TransferredEdges};
use super::harmonic::FACE_RELATION_TOLERANCE;
use super::register::RegisterError;
use crate::hyperbolic::{Mobius, C64};
use crate::report::Report;
use crate::ricci::fuchsian::{hp_frame, hp_identity, hp_inverse, hp_mul, hp_round, su11_projection, HpMatrix, HP_BITS};
use crate::{FaceId, HalfEdgeMesh, HalfedgeId, VertexId};
use std::collections::VecDeque;

/// The target's one-ring chart atlas (module doc).
pub struct TargetAtlas {
    /// Per target vertex `u`: the centre `p_u` of its chart (root frame).
    pub centre: Vec<C64>,
    /// Per target half-edge `h = u → u′`: the transition `H′(h) = T_u H(h) T_{u′}⁻¹` (det 1).
    pub transition: Vec<Mobius>,
    /// Largest `|entry|` of a transition (moderate: about `cosh(ℓ/2)` of the longest edge).
    pub transition_entry_max: f64,
    /// Largest `|entry|` of a copy's root-frame deck element `D_s` (what the root-frame gauge
    /// would have to cancel in f64).
    pub deck_entry_max: f64,
    /// Per target vertex `(T_u, T_u⁻¹)`.
    frames: Vec<(HpMatrix, HpMatrix)>,
    /// Per sliced copy: `D_s` (root frame, high precision).
    copy_deck: Vec<HpMatrix>,
}

fn hp_apply(m: &HpMatrix, z: C64) -> C64 {
    let z = rug::Complex::with_val(HP_BITS, (z.re, z.im));
    let num = rug::Complex::with_val(HP_BITS, &m[0] * &z) + &m[1];
    let den = rug::Complex::with_val(HP_BITS, &m[2] * &z) + &m[3];
    let w = rug::Complex::with_val(HP_BITS, &num / &den);
    C64::new(w.real().to_f64(), w.imag().to_f64())
}

fn hp_entry_max(m: &HpMatrix) -> f64 {
    m.iter().map(|z| rug::Float::with_val(HP_BITS, z.abs_ref()).to_f64()).fold(0.0, f64::max)
}

impl TargetAtlas {
    /// The atlas of the cover's target (module doc); `Err` names a copy the side pairings do
    /// not reach or a chart centre not inside the disk.
    pub fn new(cover: &TargetCover) -> Result<TargetAtlas, String> {
        let charts = cover.charts;
        let layout = charts.layout;
        let mesh = &layout.mesh;
        let sl = &layout.sliced;
        let ns = sl.to_original.len();
        // the side pairings in high precision, and per copy (neighbour, pairing, inverted):
        // D_self = m · D_neighbour with m = P or P⁻¹ (as in TargetCover::new)
        let mut pairings: Vec<HpMatrix> = Vec::new();
        let mut adj: Vec<Vec<(u32, u32, bool)>> = vec![Vec::new(); ns];
        for f in 0..mesh.n_faces() {
            for k in 0..3 {
                let h = mesh.face_halfedge(FaceId(f as u32), k);
                if charts.pairing(h).is_none() {
                    continue;
                }
                let t = mesh.twin(h);
                let Some(g) = mesh.face(t) else { continue };
                let kt = (0..3).find(|&j| mesh.face_halfedge(g, j) == t).ok_or_else(|| format!("half-edge {} not in its face", t.idx()))?;
                let idx = pairings.len() as u32;
                pairings.push(charts.cross_hp(&hp_identity(), h));
                let (tf, tg) = (sl.triangles[f], sl.triangles[g.idx()]);
                for (a, a2) in [(tf[k], tg[(kt + 1) % 3]), (tf[(k + 1) % 3], tg[kt])] {
                    adj[a as usize].push((a2, idx, false));
                    adj[a2 as usize].push((a, idx, true));
                }
            }
        }
        let mut deck: Vec<Option<HpMatrix>> = vec![None; ns];
        let mut q = VecDeque::new();
        for &r in &cover.rep {
            deck[r as usize] = Some(hp_identity());
            q.push_back(r);
        }
        while let Some(s) = q.pop_front() {
            let ds = deck[s as usize].clone().unwrap_or_else(hp_identity);
            for &(t, i, inv) in &adj[s as usize] {
                if deck[t as usize].is_none() {
                    // D_s = m · D_t  ⇒  D_t = m⁻¹ · D_s
                    let p = &pairings[i as usize];
                    let minv = if inv { p.clone() } else { hp_inverse(p) };
                    deck[t as usize] = Some(hp_mul(&minv, &ds));
                    q.push_back(t);
                }
            }
        }
        let mut copy_deck = Vec::with_capacity(ns);
        for (s, d) in deck.into_iter().enumerate() {
            copy_deck.push(d.ok_or_else(|| format!("copy {s} of target vertex {} is not reached through the side pairings", sl.to_original[s].idx()))?);
        }
        let deck_entry_max = copy_deck.iter().map(hp_entry_max).fold(0.0, f64::max);
        let n = mesh.n_vertices();
        let centre: Vec<C64> = (0..n as u32).map(|u| cover.rep_position(u)).collect();
        use rayon::prelude::*;
        let frames: Vec<Option<(HpMatrix, HpMatrix)>> = centre.par_iter().map(|&p| hp_frame(p, C64::ONE)).collect();
        let mut fr = Vec::with_capacity(n);
        for (u, x) in frames.into_iter().enumerate() {
            fr.push(x.ok_or_else(|| format!("target vertex {u}: its representative copy {:?} is not inside the unit disk", centre[u]))?);
        }
        let frames = fr;
        let is_rep = |s: u32| cover.rep[sl.to_original[s as usize].idx()] == s;
        // per face, its three half-edges' transitions (per face independent: deterministic)
        let per_face: Vec<Result<[Mobius; 3], String>> = (0..mesh.n_faces())
            .into_par_iter()
            .map(|f| {
                let tri = sl.triangles[f];
                let mut out = [Mobius::IDENTITY; 3];
                for (k, o) in out.iter_mut().enumerate() {
                    let (a, b) = (tri[k], tri[(k + 1) % 3]);
                    let (u, w) = (sl.to_original[a as usize].idx(), sl.to_original[b as usize].idx());
                    let mut m = frames[u].0.clone();
                    if !is_rep(a) {
                        m = hp_mul(&m, &hp_inverse(&copy_deck[a as usize]));
                    }
                    if !is_rep(b) {
                        m = hp_mul(&m, &copy_deck[b as usize]);
                    }
                    let m = hp_mul(&m, &frames[w].1);
                    let r = hp_round(&m).ok_or_else(|| format!("face {f} corner {k}: the transition is not finite"))?;
                    *o = su11_projection(&r).unwrap_or(r);
                }
                Ok(out)
            })
            .collect();
        let mut transition = vec![Mobius::IDENTITY; mesh.n_halfedges()];
        let mut have = vec![false; mesh.n_halfedges()];
        for (f, r) in per_face.into_iter().enumerate() {
            let r = r?;
            for (k, m) in r.into_iter().enumerate() {
                let h = mesh.face_halfedge(FaceId(f as u32), k);
                transition[h.idx()] = m;
                have[h.idx()] = true;
            }
        }
        for i in 0..mesh.n_halfedges() {
            if !have[i] {
                let t = mesh.twin(HalfedgeId::from_idx(i));
                if have[t.idx()] {
                    transition[i] = transition[t.idx()].inverse();
                }
            }
        }
        let transition_entry_max = transition
            .iter()
            .map(|m| {
                let s = m.det().abs().sqrt().max(f64::MIN_POSITIVE);
                m.entries().iter().map(|x| x.abs() / s).fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        Ok(TargetAtlas { centre, transition, transition_entry_max, deck_entry_max, frames, copy_deck })
    }

    /// `T_u(z)`: a root-frame point in chart `u` (high precision, rounded once).
    pub fn to_chart(&self, u: u32, z: C64) -> C64 {
        hp_apply(&self.frames[u as usize].0, z)
    }

    /// `T_u⁻¹(g)`: a point of chart `u` in the root frame.
    pub fn from_chart(&self, u: u32, g: C64) -> C64 {
        hp_apply(&self.frames[u as usize].1, g)
    }

    /// `T_u D_s⁻¹(q)`: a point `q` given in the domain coordinates around copy `s` (e.g. a
    /// point of a face containing `s`) moved to the representative's lift and into chart `u`.
    pub fn copy_point_to_chart(&self, u: u32, s: u32, q: C64) -> C64 {
        let m = hp_mul(&self.frames[u as usize].0, &hp_inverse(&self.copy_deck[s as usize]));
        hp_apply(&m, q)
    }

    /// The transition of target half-edge `h` ([`TargetAtlas::transition`]).
    pub fn halfedge_transition(&self, h: HalfedgeId) -> Mobius {
        self.transition[h.idx()]
    }

    /// A target face containing the point `g` of chart `u`, with its corners in chart `u`
    /// (Poincaré): a visibility walk from a face at `u` whose faces are placed in chart `u` by
    /// the transitions (a face's corner charts are the products of the transitions from `u`
    /// along the walk, so no root-frame coordinate enters), exits decided by exact orientation
    /// ([`crate::exact::orient2d`]) of the Klein images; an interior side first, and the walk
    /// stops at a boundary side (as [`super::harmonic`]'s walk: beyond a boundary side only
    /// by rounding). `None` when it does not end within `max_steps` faces.
    pub fn locate_in_chart(&self, mesh: &HalfEdgeMesh, u: u32, g: C64, max_steps: usize) -> Option<(usize, [C64; 3])> {
        use crate::exact::{orient2d, Sign};
        use crate::hyperbolic::poincare::to_klein;
        let tr = |h: HalfedgeId| self.transition[h.idx()];
        // chart of corner `j` of face `f` → chart of its corner 0: H′ along j → j+1 → … → 0
        let to_corner0 = |f: usize, j: usize| -> Mobius {
            let mut m = Mobius::IDENTITY;
            for i in j..3 {
                if j == 0 {
                    break;
                }
                m = m.compose(&tr(mesh.face_halfedge(FaceId(f as u32), i)));
            }
            m
        };
        let h0 = mesh.outgoing(VertexId(u)).find(|&h| mesh.face(h).is_some())?;
        let mut f = mesh.face(h0)?.idx();
        // A: chart of face f's corner 0 → chart u
        let mut a = to_corner0(f, h0.idx() % 3);
        let kq = {
            let q = to_klein(g);
            [q.re, q.im]
        };
        for _ in 0..max_steps {
            let c1 = a.compose(&tr(mesh.face_halfedge(FaceId(f as u32), 0)));
            let c2 = c1.compose(&tr(mesh.face_halfedge(FaceId(f as u32), 1)));
            let cs = [a, c1, c2];
            let z = cs.map(|m| m.apply_c64(C64::ZERO));
            let k = z.map(|w| {
                let q = to_klein(w);
                [q.re, q.im]
            });
            let outside = |j: usize| orient2d(k[j], k[(j + 1) % 3], kq) == Sign::Negative;
            let interior = |j: usize| mesh.face(mesh.twin(mesh.face_halfedge(FaceId(f as u32), j))).is_some();
            match (0..3).find(|&j| outside(j) && interior(j)) {
                None => return Some((f, z)),
                Some(j) => {
                    let t = mesh.twin(mesh.face_halfedge(FaceId(f as u32), j));
                    let gf = mesh.face(t)?.idx();
                    // tail(t) is corner j+1 of f, corner t%3 of the next face
                    let m = cs[(j + 1) % 3].compose(&to_corner0(gf, t.idx() % 3));
                    a = su11_projection(&m).unwrap_or(m);
                    f = gf;
                }
            }
        }
        None
    }
}

/// Transfer every source edge in the atlas gauge ([`transfer_edges_with`] with the atlas
/// transitions) and check every source face's relation `K′_01 K′_12 K′_20 = I` within
/// [`FACE_RELATION_TOLERANCE`] (the check of [`super::harmonic`]'s transfer, in the chart of
/// the face's corner 0, where a non-trivial deck element moves the origin by at least the
/// injectivity radius there). `Err` names the worst face with its corners, their images and
/// whether those are on the target's boundary (a topological mismatch shows as images on
/// two sides of a cut), and how many faces fail.
pub fn checked_transfer_atlas(hs: &HalfEdgeMesh, phi: &[u32], atlas: &TargetAtlas, tmesh: &HalfEdgeMesh, report: &mut Report) -> Result<TransferredEdges, RegisterError> {
    let tr = transfer_edges_with(hs, phi, tmesh, &atlas.transition, 20_000).map_err(RegisterError::Correspondence)?;
    let rel = face_relations(hs, &tr);
    let (mut worst, mut worst_f, mut failing) = (0.0f64, 0usize, 0usize);
    for (f, &r) in rel.iter().enumerate() {
        if !(r <= FACE_RELATION_TOLERANCE) {
            failing += 1;
        }
        if !(r <= worst) {
            worst = r;
            worst_f = f;
        }
    }
    report.measure("correspondence_face_relation", worst, format!("max over source faces of |K′_01 K′_12 K′_20 − I| in the atlas gauge (face {worst_f})"));
    report.measure("atlas_transition_entry_max", atlas.transition_entry_max, "largest |entry| of a target one-ring chart transition (det 1)");
    report.measure("atlas_root_deck_entry_max", atlas.deck_entry_max, "largest |entry| of a target copy's root-frame deck element (cancelled in 256-bit before rounding)");
    if !(worst <= FACE_RELATION_TOLERANCE) {
        let corners: Vec<String> = (0..3)
            .map(|k| {
                let v = hs.tail(hs.face_halfedge(crate::FaceId(worst_f as u32), k));
                let u = phi[v.idx()];
                format!(
                    "{}{} ↦ {}{}",
                    v.idx(),
                    if hs.is_boundary_vertex(v) { " (boundary)" } else { "" },
                    u,
                    if tmesh.is_boundary_vertex(VertexId(u)) { " (boundary)" } else { "" }
                )
            })
            .collect();
        return Err(RegisterError::Correspondence(format!(
            "source face {worst_f}: the transferred edge classes do not close up (|K′_01 K′_12 K′_20 − I| = {worst:.3e} > {FACE_RELATION_TOLERANCE:.0e} in the atlas gauge; {failing} faces fail; corners (cut source ↦ cut target) {}); the initial correspondence does not induce a homomorphism of the surface groups",
            corners.join(", ")
        )));
    }
    Ok(tr)
}
