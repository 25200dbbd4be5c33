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
use super::geodesics::Charts;
use super::harmonic::FACE_RELATION_TOLERANCE;
use super::register::RegisterError;
use crate::hyperbolic::{Mobius, C64};
use crate::report::Report;
use crate::exact::Sign;
use crate::hyperbolic::poincare::inside_disk;
use crate::ricci::fuchsian::{hp_frame, hp_identity, hp_inverse, hp_mul, hp_round, su11_projection, HpMatrix, HP_BITS};
use crate::{FaceId, HalfEdgeMesh, HalfedgeId, VertexId};
use std::collections::VecDeque;

mod dd;

/// The relative error charged to each double-word operation of the fast transitions (`16u²`,
/// `u = 2⁻⁵³`; the module `dd`'s doc): their certified bounds are multiples of it.
pub const DOUBLE_WORD_REL: f64 = dd::REL;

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
    /// How the transitions were evaluated ([`AtlasStats`]).
    pub stats: AtlasStats,
    /// Per target vertex: index into `frames` of its 256-bit `(T_u, T_u⁻¹)`, `u32::MAX` where
    /// no transition needed it (then built on demand).
    frame_of: Vec<u32>,
    frames: Vec<(HpMatrix, HpMatrix)>,
    /// Per sliced copy: index into `decks` of its `D_s` (root frame, high precision),
    /// `u32::MAX` for a representative (`D_s = I`).
    deck_of: Vec<u32>,
    decks: Vec<HpMatrix>,
}

/// How [`TargetAtlas::new`] evaluated the transitions, with its stage timings (seconds).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AtlasStats {
    /// Face half-edges between two representative copies whose transition `T_u T_w⁻¹` was
    /// evaluated in double words and certified correctly rounded ([`dd::rep_transition`]), or
    /// is the exact inverse of such a twin's.
    pub fast: usize,
    /// Face half-edges between two representative copies left to the 256-bit evaluation (a
    /// bound that did not certify the rounding, a zero entry, an underflowing coordinate).
    pub fast_refused: usize,
    /// Face half-edges with a non-representative end copy (a deck element between the
    /// charts): 256-bit products rounded once.
    pub hp: usize,
    /// Largest certified bound of a fast transition entry, relative to its `|a| ≥ 1`.
    pub fast_bound_max: f64,
    /// Largest frame scale `k_u = (1 − |p_u|²)^{-1/2}` (the bounds grow like `k²`).
    pub frame_scale_max: f64,
    /// Target vertices given a 256-bit frame.
    pub hp_frames: usize,
    /// Seconds: side pairings and the copies' deck elements (breadth first, 256-bit).
    pub t_deck: f64,
    /// Seconds: the chart centres' scales and the 256-bit frames where needed.
    pub t_frames: f64,
    /// Seconds: the transitions.
    pub t_transitions: f64,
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

/// The 256-bit transition `T_u [D_a⁻¹] [D_b] T_w⁻¹` of a face half-edge from copy `a` of `u` to
/// copy `b` of `w` (a deck factor only for a non-representative copy), rounded once.
fn hp_transition(fu: &HpMatrix, da: Option<&HpMatrix>, db: Option<&HpMatrix>, fw_inv: &HpMatrix) -> Option<Mobius> {
    let mut m = fu.clone();
    if let Some(d) = da {
        m = hp_mul(&m, &hp_inverse(d));
    }
    if let Some(d) = db {
        m = hp_mul(&m, d);
    }
    let m = hp_mul(&m, fw_inv);
    let r = hp_round(&m)?;
    Some(su11_projection(&r).unwrap_or(r))
}

impl TargetAtlas {
    /// The atlas of the cover's target (module doc); `Err` names a copy the side pairings do
    /// not reach or a chart centre not inside the disk.
    ///
    /// A half-edge between two representative copies (no deck element: the vast majority)
    /// has `H′ = T_u T_w⁻¹ = k_u k_w [[1 − p_u p̄_w, p_w − p_u], [p̄_w − p̄_u, 1 − p̄_u p_w]]`,
    /// evaluated in double words with a rigorous error bound and kept only when the bound
    /// proves each entry correctly rounded ([`dd`]): the same f64 matrix as the 256-bit
    /// evaluation's rounding ([`TargetAtlas::new_reference`]), bit for bit. The other
    /// half-edges (a deck element between the charts) and the refused ones are evaluated in
    /// 256 bits as before, with 256-bit frames only at their end vertices.
    pub fn new(cover: &TargetCover) -> Result<TargetAtlas, String> {
        TargetAtlas::build(cover.charts, &cover.rep, true)
    }

    /// [`TargetAtlas::new`] from the charts alone (the representative of a vertex is its first
    /// copy, as in [`TargetCover::new`], whose f64 deck elements the atlas does not use).
    pub fn from_charts(charts: &Charts) -> Result<TargetAtlas, String> {
        TargetAtlas::build(charts, &super::correspondence::representative_copies(charts)?, true)
    }

    /// [`TargetAtlas::new`] with every transition and frame in 256-bit arithmetic (the
    /// reference the double-word path is checked against).
    pub fn new_reference(cover: &TargetCover) -> Result<TargetAtlas, String> {
        TargetAtlas::build(cover.charts, &cover.rep, false)
    }

    fn build(charts: &Charts, rep: &[u32], fast: bool) -> Result<TargetAtlas, String> {
        use rayon::prelude::*;
        use std::time::Instant;
        let t0 = Instant::now();
        let layout = charts.layout;
        let mesh = &layout.mesh;
        let sl = &layout.sliced;
        let ns = sl.to_original.len();
        let is_rep = |s: u32| rep[sl.to_original[s as usize].idx()] == s;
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
        // breadth first from the representatives (D = I, not stored)
        let identity = hp_identity();
        let mut deck_of = vec![u32::MAX; ns];
        let mut reached = vec![false; ns];
        let mut decks: Vec<HpMatrix> = Vec::new();
        let mut q = VecDeque::new();
        for &r in rep {
            reached[r as usize] = true;
            q.push_back(r);
        }
        while let Some(s) = q.pop_front() {
            for &(t, i, inv) in &adj[s as usize] {
                if !reached[t as usize] {
                    // D_s = m · D_t  ⇒  D_t = m⁻¹ · D_s
                    let ds = match deck_of[s as usize] {
                        u32::MAX => &identity,
                        j => &decks[j as usize],
                    };
                    let p = &pairings[i as usize];
                    let minv = if inv { p.clone() } else { hp_inverse(p) };
                    let dt = hp_mul(&minv, ds);
                    reached[t as usize] = true;
                    deck_of[t as usize] = decks.len() as u32;
                    decks.push(dt);
                    q.push_back(t);
                }
            }
        }
        if let Some(s) = reached.iter().position(|&r| !r) {
            return Err(format!("copy {s} of target vertex {} is not reached through the side pairings", sl.to_original[s].idx()));
        }
        let has_rep = deck_of.contains(&u32::MAX);
        let deck_entry_max = decks.iter().map(hp_entry_max).fold(if has_rep { 1.0 } else { 0.0 }, f64::max);
        let t_deck = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let n = mesh.n_vertices();
        let centre: Vec<C64> = rep
            .iter()
            .map(|&r| {
                let z = layout.coords[r as usize];
                C64::new(z[0], z[1])
            })
            .collect();
        // every centre strictly inside the disk (exact sign of 1 − |p|², the condition of
        // hp_frame's 256-bit 1 − |p|², which is exact for an f64 p)
        if let Some(u) = centre.iter().position(|&p| inside_disk(p) != Sign::Positive) {
            return Err(format!("target vertex {u}: its representative copy {:?} is not inside the unit disk", centre[u]));
        }
        // 256-bit frames where a transition with a deck element needs them (all of them for
        // the reference)
        let mut need = vec![!fast; n];
        if fast {
            for tri in &sl.triangles {
                if tri.iter().any(|&s| !is_rep(s)) {
                    for &s in tri {
                        need[sl.to_original[s as usize].idx()] = true;
                    }
                }
            }
        }
        let need_list: Vec<u32> = (0..n as u32).filter(|&u| need[u as usize]).collect();
        let built: Vec<Option<(HpMatrix, HpMatrix)>> = need_list.par_iter().map(|&u| hp_frame(centre[u as usize], C64::ONE)).collect();
        let mut frame_of = vec![u32::MAX; n];
        let mut frames = Vec::with_capacity(built.len());
        for (&u, x) in need_list.iter().zip(built) {
            frame_of[u as usize] = frames.len() as u32;
            frames.push(x.ok_or_else(|| format!("target vertex {u}: its representative copy {:?} is not inside the unit disk", centre[u as usize]))?);
        }
        let scale: Vec<Option<dd::Bounded>> = if fast { centre.par_iter().map(|&p| dd::frame_scale(p)).collect() } else { Vec::new() };
        let frame_scale_max = scale.iter().flatten().map(|k| k.hi).fold(0.0, f64::max);
        let t_frames = t1.elapsed().as_secs_f64();
        let t2 = Instant::now();
        let atlas_frame = |u: usize| -> std::borrow::Cow<'_, (HpMatrix, HpMatrix)> {
            match frame_of[u] {
                u32::MAX => std::borrow::Cow::Owned(hp_frame(centre[u], C64::ONE).unwrap_or_else(|| (hp_identity(), hp_identity()))),
                i => std::borrow::Cow::Borrowed(&frames[i as usize]),
            }
        };
        let deck = |s: u32| -> Option<&HpMatrix> {
            match deck_of[s as usize] {
                u32::MAX => None,
                j => Some(&decks[j as usize]),
            }
        };
        // per face, its three half-edges' transitions, written in place (half-edges 3f..3f+3
        // are face f's; per face independent: deterministic), with the counts (fast, refused,
        // 256-bit) and the worst fast bound. A fast half-edge whose twin (lower index) is a
        // fast one too is left to the second pass: its transition is the twin's inverse, bit
        // for bit (the exact inverse [[d, −b], [−c, a]] has the negated correct roundings, and
        // Mobius::new and su11_projection commute with that swap).
        let nf = mesh.n_faces();
        let rep_pair = |h: usize| -> bool {
            let (f, k) = (h / 3, h % 3);
            let tri = sl.triangles[f];
            is_rep(tri[k]) && is_rep(tri[(k + 1) % 3])
        };
        let mirrored = |h: usize| -> bool {
            let t = mesh.twin(HalfedgeId::from_idx(h)).idx();
            fast && t < h && t < 3 * nf && rep_pair(h) && rep_pair(t)
        };
        let fast_one = |h: usize| -> Option<(Mobius, f64)> {
            let (f, k) = (h / 3, h % 3);
            let tri = sl.triangles[f];
            let (u, w) = (sl.to_original[tri[k] as usize].idx(), sl.to_original[tri[(k + 1) % 3] as usize].idx());
            let (ku, kw) = (scale[u]?, scale[w]?);
            let (e, rel) = dd::rep_transition(centre[u], ku, centre[w], kw)?;
            let r = Mobius::new(e[0], e[1], e[2], e[3]).ok()?;
            Some((su11_projection(&r).unwrap_or(r), rel))
        };
        let hp_one = |h: usize| -> Option<Mobius> {
            let (f, k) = (h / 3, h % 3);
            let tri = sl.triangles[f];
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            let (u, w) = (sl.to_original[a as usize].idx(), sl.to_original[b as usize].idx());
            let (fu, fw) = (atlas_frame(u), atlas_frame(w));
            hp_transition(&fu.0, if is_rep(a) { None } else { deck(a) }, if is_rep(b) { None } else { deck(b) }, &fw.1)
        };
        let mut transition = vec![Mobius::IDENTITY; mesh.n_halfedges()];
        // per face half-edge: 0 fast, 1 refused, 2 256-bit, 3 left to the twin
        let per_face: Vec<Result<([u8; 3], f64), String>> = transition[..3 * nf]
            .par_chunks_mut(3)
            .enumerate()
            .map(|(f, out)| {
                let mut kind = [2u8; 3];
                let mut worst: f64 = 0.0;
                for (k, o) in out.iter_mut().enumerate() {
                    let h = 3 * f + k;
                    if mirrored(h) {
                        kind[k] = 3;
                        continue;
                    }
                    if fast && rep_pair(h) {
                        if let Some((m, rel)) = fast_one(h) {
                            *o = m;
                            kind[k] = 0;
                            worst = worst.max(rel);
                            continue;
                        }
                        kind[k] = 1;
                    }
                    *o = hp_one(h).ok_or_else(|| format!("face {f} corner {k}: the transition is not finite"))?;
                }
                Ok((kind, worst))
            })
            .collect();
        let mut stats = AtlasStats { frame_scale_max, hp_frames: frames.len(), t_deck, t_frames, ..AtlasStats::default() };
        let mut kinds = Vec::with_capacity(3 * nf);
        for r in per_face {
            let (kind, worst) = r?;
            stats.fast_bound_max = stats.fast_bound_max.max(worst);
            kinds.extend(kind);
        }
        // the second pass, in half-edge order: the twin's inverse where the twin was fast
        for h in 0..3 * nf {
            if kinds[h] == 3 {
                let t = mesh.twin(HalfedgeId::from_idx(h)).idx();
                if kinds[t] == 0 {
                    transition[h] = transition[t].inverse();
                    kinds[h] = 0;
                } else if let Some((m, rel)) = fast_one(h) {
                    transition[h] = m;
                    kinds[h] = 0;
                    stats.fast_bound_max = stats.fast_bound_max.max(rel);
                } else {
                    kinds[h] = 1;
                    transition[h] = hp_one(h).ok_or_else(|| format!("face {} corner {}: the transition is not finite", h / 3, h % 3))?;
                }
            }
            match kinds[h] {
                0 => stats.fast += 1,
                1 => stats.fast_refused += 1,
                _ => stats.hp += 1,
            }
        }
        // half-edges without a face: the inverse of their twin's
        for i in 3 * nf..mesh.n_halfedges() {
            let t = mesh.twin(HalfedgeId::from_idx(i));
            if t.idx() < 3 * nf {
                transition[i] = transition[t.idx()].inverse();
            }
        }
        // max over transitions of max |entry| / √|det|: the exact formula only where a cheap
        // bound (|entry|² and |det| rounded, each within a few ε) can reach the running maximum
        let value = |m: &Mobius| {
            let s = m.det().abs().sqrt().max(f64::MIN_POSITIVE);
            m.entries().iter().map(|x| x.abs() / s).fold(0.0, f64::max)
        };
        let mut transition_entry_max: f64 = 0.0;
        for m in &transition {
            let d = m.det();
            let e2 = m.entries().iter().map(|x| x.re * x.re + x.im * x.im).fold(0.0, f64::max);
            let d2 = d.re * d.re + d.im * d.im;
            // (max|x|/√|det|)² = e2/|det| up to ~8ε; compare with a margin of 1e-9
            let bound2 = transition_entry_max * transition_entry_max;
            if !(e2 * e2 <= bound2 * bound2 * d2 * (1.0 - 1e-9)) {
                transition_entry_max = transition_entry_max.max(value(m));
            }
        }
        stats.t_transitions = t2.elapsed().as_secs_f64();
        Ok(TargetAtlas { centre, transition, transition_entry_max, deck_entry_max, stats, frame_of, frames, deck_of, decks })
    }

    /// `(T_u, T_u⁻¹)` in 256 bits (stored where a transition needed it, else built: every
    /// centre passed the exact inside-disk test of [`TargetAtlas::new`], hp_frame's condition).
    fn frame(&self, u: u32) -> std::borrow::Cow<'_, (HpMatrix, HpMatrix)> {
        match self.frame_of[u as usize] {
            u32::MAX => std::borrow::Cow::Owned(hp_frame(self.centre[u as usize], C64::ONE).unwrap_or_else(|| (hp_identity(), hp_identity()))),
            i => std::borrow::Cow::Borrowed(&self.frames[i as usize]),
        }
    }

    /// `T_u(z)`: a root-frame point in chart `u` (high precision, rounded once).
    pub fn to_chart(&self, u: u32, z: C64) -> C64 {
        hp_apply(&self.frame(u).0, z)
    }

    /// `T_u⁻¹(g)`: a point of chart `u` in the root frame, correctly rounded: in double words
    /// where their bound certifies it ([`dd::from_chart`]), else in 256 bits (the same f64).
    pub fn from_chart(&self, u: u32, g: C64) -> C64 {
        match dd::from_chart(self.centre[u as usize], g) {
            Some(w) => w,
            None => self.from_chart_reference(u, g),
        }
    }

    /// [`TargetAtlas::from_chart`] in 256 bits.
    pub fn from_chart_reference(&self, u: u32, g: C64) -> C64 {
        hp_apply(&self.frame(u).1, g)
    }

    /// `T_u D_s⁻¹(q)`: a point `q` given in the domain coordinates around copy `s` (e.g. a
    /// point of a face containing `s`) moved to the representative's lift and into chart `u`.
    pub fn copy_point_to_chart(&self, u: u32, s: u32, q: C64) -> C64 {
        let d = match self.deck_of[s as usize] {
            u32::MAX => hp_identity(),
            j => self.decks[j as usize].clone(),
        };
        let m = hp_mul(&self.frame(u).0, &hp_inverse(&d));
        hp_apply(&m, q)
    }

    /// The transition of target half-edge `h` ([`TargetAtlas::transition`]).
    pub fn halfedge_transition(&self, h: HalfedgeId) -> Mobius {
        self.transition[h.idx()]
    }

    /// The corners of target face `f` in the chart of its corner `j` (Poincaré; corner `j`
    /// at the origin up to rounding): the transitions along the face's half-edges from `j`,
    /// as [`TargetAtlas::locate_in_chart`] places its first face.
    pub fn face_in_corner_chart(&self, mesh: &HalfEdgeMesh, f: usize, j: usize) -> [C64; 3] {
        self.corner_charts(mesh, f, self.corner0_chart(mesh, f, j)).map(|m| m.apply_c64(C64::ZERO))
    }

    /// Face `f`'s corner-0 chart into the chart of its corner `j`: the transitions along its
    /// half-edges `j → j+1 → … → 0` (the identity for `j = 0`).
    fn corner0_chart(&self, mesh: &HalfEdgeMesh, f: usize, j: usize) -> Mobius {
        let mut m = Mobius::IDENTITY;
        if j > 0 {
            for i in j..3 {
                m = m.compose(&self.transition[mesh.face_halfedge(FaceId(f as u32), i).idx()]);
            }
        }
        m
    }

    /// The charts of face `f`'s three corners moved by `a` (the chart of its corner 0 into the
    /// chart at hand): `[a, a H′(h_0), a H′(h_0) H′(h_1)]`, each corner at its chart's origin.
    fn corner_charts(&self, mesh: &HalfEdgeMesh, f: usize, a: Mobius) -> [Mobius; 3] {
        let tr = |i: usize| self.transition[mesh.face_halfedge(FaceId(f as u32), i).idx()];
        let c1 = a.compose(&tr(0));
        let c2 = c1.compose(&tr(1));
        [a, c1, c2]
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
        let h0 = mesh.outgoing(VertexId(u)).find(|&h| mesh.face(h).is_some())?;
        let mut f = mesh.face(h0)?.idx();
        // A: chart of face f's corner 0 → chart u
        let mut a = self.corner0_chart(mesh, f, h0.idx() % 3);
        let kq = {
            let q = to_klein(g);
            [q.re, q.im]
        };
        for _ in 0..max_steps {
            let cs = self.corner_charts(mesh, f, a);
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
                    let m = cs[(j + 1) % 3].compose(&self.corner0_chart(mesh, gf, t.idx() % 3));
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
    let st = &atlas.stats;
    report.measure("atlas_fast_transitions", st.fast as f64, "target face half-edges between two representative copies whose transition T_u T_w⁻¹ was evaluated in double words, certified correctly rounded (the 256-bit value's rounding)");
    report.measure("atlas_fast_refused", st.fast_refused as f64, "of those, half-edges the double-word bound did not certify (evaluated in 256-bit)");
    report.measure("atlas_hp_transitions", st.hp as f64, "target face half-edges with a deck element between the charts (256-bit products rounded once)");
    report.measure("atlas_fast_bound_max", st.fast_bound_max, "largest certified double-word error bound of a fast transition entry, relative to Re a ≥ 1");
    report.measure("atlas_hp_frames", st.hp_frames as f64, "target vertices given a 256-bit chart frame (ends of half-edges with a deck element)");
    report.time("correspondence_atlas_deck", st.t_deck);
    report.time("correspondence_atlas_frames", st.t_frames);
    report.time("correspondence_atlas_transitions", st.t_transitions);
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
