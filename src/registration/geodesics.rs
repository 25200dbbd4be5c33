//! Closed geodesics traced on the mesh (dissertation §4.4.3, Alg. 5 "geodesic loop": the
//! unique geodesic in a free homotopy class is the projection of the axis of its holonomy).
//!
//! **Charts.** The fundamental domain is laid out in the Poincaré disk
//! ([`crate::ricci::layout::Layout::coords`], root frame) and every face of the mesh has one
//! copy there. A *chart* `T` (a disk automorphism) places a lift of face `f` at `T(D_f)`,
//! `D_f` its domain copy. Walking from face `f` to `g = face(twin h)` keeps `T` unless `h`
//! lies on the cut graph, where it becomes `T·P(h)` with `P(h)` the side pairing crossed
//! (the same convention as [`crate::ricci::fuchsian::loop_deck_transformation`]).
//!
//! **Tracing.** The axis of a hyperbolic deck element `A` (repelling → attracting fixed
//! point, in the root frame) is a fixed line of the cover. The walk works in each face's
//! **own frame** ([`Charts::local_corners`]: the face laid out from its three lengths near the
//! origin), carrying the high-precision *cover chart* (own frame → cover) as the product of
//! the start face's frame ([`Charts::face_frame_hp`]) and the local transitions crossed; the
//! axis' end points (high precision) are pulled back by it once per face. In the Klein model
//! (Eq. 4.6) hyperbolic triangles are straight and the line is the chord between its ideal
//! end points (which the Klein map fixes), so where it leaves the face is decided by the
//! **exact orientation** of the face corners relative to the chord (`crate::exact::orient2d`;
//! a corner exactly on the chord counts as left, a consistent symbolic perturbation). The
//! next face is entered through the twin half-edge, whose two corner signs are carried over
//! (not recomputed), so the walk is combinatorially consistent on both sides of every edge;
//! only the new corner is classified in the new frame. Crossing points are stored as
//! hyperbolic arc-length fractions along the crossed side (chart independent). The walk
//! starts at the face containing the point of the axis closest to the origin (located by
//! walking the straight Klein chord from the first face), restarts from the best-conditioned
//! face of one period, and stops when it crosses its first side again after one translation
//! length; it is then walked once more along the axis of the holonomy of the loop of faces
//! just walked, read from the local transitions (see [`trace_holonomy_hp`]).
//!
//! **Precision** (issue 11): a domain vertex at hyperbolic distance `r` from the root lies
//! within `δ ≈ 2e^{−r}` of the unit circle, where its f64 coordinates fix it only to `ε/δ`
//! (and the Klein model to `ε/δ²`); deciding crossings there bent face.off's long curves by
//! up to 1.4e-4 rad (tests/pants.rs, the planted root-frame route). In own frames every face
//! is resolved to `ε`. Deck elements far from the root (entries `~e^d`) are kept unrounded
//! ([`TracedGeodesic::deck_hp`], [`TracedGeodesic::holonomy_hp`]) where the pants lifts are
//! built from them, and the word's holonomy (a product of side pairings, each exact at the
//! faces it was fitted to but felt at the walk amplified by `e^d`) is replaced for the second
//! walk by the loop's own holonomy from the local transitions.
use super::PantsError;
use crate::exact::{orient2d, Sign};
use crate::hyperbolic::cosine_law::Geometry;
use crate::hyperbolic::poincare::{distance, to_klein};
use crate::hyperbolic::{Mobius, MobiusKind, C64};
use crate::ricci::fuchsian::{hp_from, hp_mul, hp_round, DeckGroup, HpMatrix};
use crate::ricci::layout::Layout;
use crate::{EdgeId, FaceId, HalfEdgeMesh, HalfedgeId};

/// The charts of a laid-out hyperbolic surface: per original half-edge the side pairing
/// crossed (if on the cut graph), per domain vertex its Poincaré and Klein coordinates.
///
/// The charts work in the layout's *placement frame* ([`Layout::placed_coords`], the central
/// face at the origin) when it has one: far from the root the root-frame coordinates are
/// resolved only to `ε/(1 − |z|)`, which on a genus-3 domain breaks the walk. Each branch's
/// pairing is then the disk automorphism mapping two far-apart vertex copies on its side A
/// onto their copies on side B ([`crate::ricci::fuchsian::disk_two_point_precise`], evaluated
/// in high precision), and
/// root-frame holonomies are conjugated into this frame ([`Charts::from_root`]).
#[derive(Debug, Clone)]
pub struct Charts<'a> {
    /// The layout.
    pub layout: &'a Layout,
    pairing: Vec<Option<Mobius>>,
    /// The pairings in high precision (root frame only; empty in the placement frame).
    /// Per half-edge: index into `hp_maps` of its high-precision pairing (an index, not the
    /// matrix: 256-bit matrices per half-edge cost 160 MB on a 100k-vertex mesh).
    pairing_hp: Vec<Option<u32>>,
    hp_maps: Vec<HpMatrix>,
    coords: Vec<C64>,
    klein: Vec<[f64; 2]>,
    /// Maps chart-frame points to the root frame (identity without a placement frame).
    frame: Mobius,
    /// The deck group with its side pairings in the chart frame.
    pub group: DeckGroup,
    /// The deck generators in the chart frame, consistent with the pairings (the
    /// transformations of the tree–cotree loops, [`crate::ricci::fuchsian::loop_deck_transformation`]),
    /// followed on a surface with boundary by the boundary classes
    /// ([`DeckGroup::boundary_generators`]).
    pub generators: Vec<Mobius>,
    /// [`Charts::generators`] in high precision (root frame; empty in the placement frame).
    generators_hp: Vec<HpMatrix>,
    /// Per face: its corners in the face's own frame ([`Charts::local_corners`]).
    local: Vec<[C64; 3]>,
    /// What the face-frame pairings measured (root frame; default in the placement frame).
    pub diagnostics: FrameDiagnostics,
    /// Whether the deck charts (segment charts, pants lifts) are multiplied in high precision.
    hp_deck: bool,
}

/// Measurements of [`Charts`]' face-frame pairings (root frame): how far the inputs they
/// replace were off.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FrameDiagnostics {
    /// Largest hyperbolic distance between a corner of a cut face evaluated from its face
    /// frame and its f64 domain coordinates ([`Layout::coords`]): the rounding of the layout
    /// coordinates far from the root.
    pub coordinate_error: f64,
    /// Largest `‖Φ_f⁻¹ P_new⁻¹ P_old Φ_f ∓ I‖` over the side pairings: the deck group's
    /// pairing (fitted to the cut vertices' copies) against the face-frame pairing, felt at
    /// the face `f` it starts from.
    pub pairing_shift: f64,
    /// Smallest `1 − |z|` over the domain coordinates.
    pub min_circle_gap: f64,
}

impl<'a> Charts<'a> {
    /// Charts of `layout` with the side pairings of `group` (used only without a placement
    /// frame).
    pub fn new(layout: &'a Layout, group: &DeckGroup) -> Result<Charts<'a>, PantsError> {
        Charts::with_frame(layout, group, false)
    }

    /// [`Charts::new`] in the root frame (`placement_frame = false`, the default: the deck
    /// group's own high-precision pairings) or in the placement frame (pairings refitted from
    /// placed coordinates; kept for experiments: on eight.off it is *less* accurate — a curve's
    /// lateral offset 2.4e-10, failing its 1e-10 check, which the root frame passes — while on
    /// `genus_surface(3, 16)` the commutator's chart closure improves from 0.18 to 6e-3, still
    /// failing the curve checks there).
    pub fn with_frame(layout: &'a Layout, group: &DeckGroup, placement_frame: bool) -> Result<Charts<'a>, PantsError> {
        if layout.geometry != Geometry::Hyperbolic {
            return Err(PantsError::Unsupported(format!("the layout is {:?}; pants need a hyperbolic metric", layout.geometry)));
        }
        let mesh = &layout.mesh;
        let mut pairing = vec![None; mesh.n_halfedges()];
        let mut pairing_hp: Vec<Option<u32>> = Vec::new();
        let mut hp_maps: Vec<HpMatrix> = Vec::new();
        let placed = match layout.placed_frame {
            Some((p, rot)) if placement_frame && layout.placed_coords.len() == layout.coords.len() => Some((C64::new(p[0], p[1]), C64::new(rot[0], rot[1]))),
            _ => None,
        };
        let (coords, frame): (Vec<C64>, Mobius) = match placed {
            Some((p, rot)) => {
                // root = rot (z - p) / (1 - conj(p) z)
                let f = Mobius::new(rot, -(rot * p), -p.conj(), C64::ONE)
                    .map_err(|e| PantsError::Unsupported(format!("placement frame: {e}")))?;
                (layout.placed_coords.iter().map(|z| C64::new(z[0], z[1])).collect(), f)
            }
            None => (layout.coords.iter().map(|z| C64::new(z[0], z[1])).collect(), Mobius::IDENTITY),
        };
        let mut chart_group = group.clone();
        // high-precision charts on surfaces with boundary (long domains: face.off with 4 slits
        // reaches a chart closure of 2.7e-4 with f64 pairings, 5e-10 with these); closed
        // surfaces keep the f64 charts (on eight.off the high-precision walk raises one pants
        // relation residual from 1.3e-11 to 2.6e-10, not understood yet)
        let have_hp = group.pairings_hp.len() == group.pairings.len() && !group.pairings.is_empty() && !group.boundary_generators.is_empty();
        // placement frame with the deck group's high-precision pairings: conjugated exactly
        // (T⁻¹ P T, T the placement-to-root frame), not refitted from f64 copies
        let hp_frame = match placed {
            Some((p, rot)) if have_hp => crate::ricci::fuchsian::hp_frame(p, rot),
            _ => None,
        };
        if have_hp {
            pairing_hp = vec![None; mesh.n_halfedges()];
        }
        for (b, p) in group.pairings.iter().enumerate() {
            let hp_map: Option<HpMatrix> = match (&hp_frame, placed) {
                (Some((t, ti)), _) => Some(hp_mul(&hp_mul(ti, &group.pairings_hp[b]), t)),
                (None, None) if have_hp => Some(group.pairings_hp[b].clone()),
                _ => None,
            };
            let map = if let (Some(m), true) = (&hp_map, placed.is_some()) {
                hp_round(m)
                    .and_then(|x| crate::ricci::fuchsian::su11_projection(&x))
                    .ok_or_else(|| PantsError::Unsupported(format!("side pairing {b}: singular in the placement frame")))?
            } else if placed.is_some() {
                // the branch's map in the placement frame, from its two farthest copies
                let n = p.side_a.len();
                if n < 2 || p.side_b.len() != n {
                    return Err(PantsError::Unsupported(format!("side pairing {b}: {n} vertex copies")));
                }
                let z = |v: crate::VertexId| coords[v.idx()];
                let mut j = n - 1;
                if distance(z(p.side_a[0]), z(p.side_a[j])) < 1e-9 {
                    j = n / 2;
                }
                crate::ricci::fuchsian::disk_two_point_precise(z(p.side_a[0]), z(p.side_a[j]), z(p.side_b[0]), z(p.side_b[j]))
                    .ok_or_else(|| PantsError::Unsupported(format!("side pairing {b}: degenerate copies")))?
            } else {
                p.map
            };
            let inv = map.inverse();
            for &h in &p.path {
                pairing[h.idx()] = Some(inv);
                pairing[mesh.twin(h).idx()] = Some(map);
            }
            if let Some(m) = &hp_map {
                let mi = crate::ricci::fuchsian::hp_inverse(m);
                for &h in &p.path {
                    pairing_hp[h.idx()] = Some(hp_maps.len() as u32);
                    pairing_hp[mesh.twin(h).idx()] = Some(hp_maps.len() as u32 + 1);
                }
                hp_maps.push(mi);
                hp_maps.push(m.clone());
                chart_group.pairings_hp[b] = m.clone();
            }
            chart_group.pairings[b].map = map;
        }
        if placed.is_some() && hp_frame.is_none() {
            // refitted f64 pairings: no high-precision ones to go with them
            chart_group.pairings_hp.clear();
            pairing_hp.clear();
            hp_maps.clear();
        }
        let generators: Vec<Mobius> = if let Some((t, ti)) = &hp_frame {
            group
                .all_generators()
                .iter()
                .enumerate()
                .map(|(k, g)| {
                    hp_round(&hp_mul(&hp_mul(ti, &hp_from(g)), t))
                        .and_then(|x| crate::ricci::fuchsian::su11_projection(&x))
                        .ok_or_else(|| PantsError::Unsupported(format!("generator {k} is singular in the placement frame")))
                })
                .collect::<Result<_, _>>()?
        } else if placed.is_some() {
            layout
                .generators
                .genus_loops
                .iter()
                .chain(&group.boundary_lassos)
                .enumerate()
                .map(|(k, lp)| {
                    crate::ricci::fuchsian::loop_deck_transformation(layout, &chart_group, lp)
                        .ok_or_else(|| PantsError::Unsupported(format!("generator loop {k} is not closed at the root")))
                })
                .collect::<Result<_, _>>()?
        } else {
            group.all_generators()
        };
        let klein = coords.iter().map(|&z| klein_of(z)).collect();
        let local = (0..mesh.n_faces()).map(|f| local_corners(layout, f)).collect::<Result<Vec<_>, _>>()?;
        let mut charts = Charts { layout, pairing, pairing_hp, hp_maps, coords, klein, frame, group: chart_group, generators, generators_hp: Vec::new(), local, diagnostics: FrameDiagnostics::default(), hp_deck: true };
        if placed.is_none() {
            charts.frame_pairings()?;
        }
        Ok(charts)
    }

    /// Root frame: the generators as high-precision products of the deck group's
    /// high-precision side pairings along the generator loops ([`Charts::word_holonomy_hp`]),
    /// and the side pairings also built from *face frames* ([`Charts::face_frame_hp`]:
    /// `P = Φ_g M_h⁻¹ Φ_f⁻¹` crossing `h` from `f` to `g`, `M_h` the local transition) to
    /// measure the deck group's ([`FrameDiagnostics`]); those are used only when the deck
    /// group has no high-precision pairings. (Measured: the two agree to `pairing_shift`
    /// 1e-12 on face.off with 4 slits, so the pairings were not where its precision was lost;
    /// the fitted ones keep the cycle relations along a whole branch better — eight.off
    /// pants relation 7.4e-11 against 4.6e-10 with the face-frame ones, exact at one edge.)
    fn frame_pairings(&mut self) -> Result<(), PantsError> {
        let layout = self.layout;
        let mesh = &layout.mesh;
        let nb = self.group.pairings.len();
        if nb == 0 {
            return Ok(());
        }
        let mut pairing_hp: Vec<Option<u32>> = vec![None; mesh.n_halfedges()];
        let mut hp_maps: Vec<HpMatrix> = Vec::with_capacity(2 * nb);
        let mut pairing: Vec<Option<Mobius>> = vec![None; mesh.n_halfedges()];
        let mut maps_hp = Vec::with_capacity(nb);
        // the face frames of the pairings' faces share the placement tree's upper paths
        let mut memo = std::collections::HashMap::new();
        for b in 0..nb {
            let p = &self.group.pairings[b];
            let h = *p.path.first().ok_or_else(|| PantsError::Unsupported(format!("side pairing {b}: empty cut path")))?;
            let bad = |d: &str| PantsError::Unsupported(format!("side pairing {b}: {d}"));
            let f = mesh.face(h).ok_or_else(|| bad("cut half-edge without a face"))?.idx();
            let t = mesh.twin(h);
            let g = mesh.face(t).ok_or_else(|| bad("cut half-edge without a twin face"))?.idx();
            let m = self.transition_local(f, h.idx() - 3 * f, g, t.idx() - 3 * g).ok_or_else(|| bad("degenerate transition"))?;
            let (pf, pg) = (self.face_frame_hp_memo(f, &mut memo).ok_or_else(|| bad("no face frame"))?, self.face_frame_hp_memo(g, &mut memo).ok_or_else(|| bad("no face frame"))?);
            let map_hp = hp_mul(&hp_mul(&pg, &hp_from(&m.inverse())), &crate::ricci::fuchsian::hp_inverse(&pf));
            // diagnostics: the old pairing felt at face f, the layout coordinates of f and g
            {
                let old = match self.group.pairings_hp.get(b) {
                    Some(x) if self.group.pairings_hp.len() == nb => x.clone(),
                    _ => hp_from(&p.map),
                };
                let d = hp_mul(&hp_mul(&crate::ricci::fuchsian::hp_inverse(&pf), &hp_mul(&crate::ricci::fuchsian::hp_inverse(&map_hp), &old)), &pf);
                self.diagnostics.pairing_shift = self.diagnostics.pairing_shift.max(crate::ricci::fuchsian::hp_distance_to_identity(&d));
                for (face, frame) in [(f, &pf), (g, &pg)] {
                    for k in 0..3 {
                        let e = crate::ricci::fuchsian::hp_disk_mismatch(frame, self.local[face][k], self.poincare(face, k));
                        self.diagnostics.coordinate_error = self.diagnostics.coordinate_error.max(e);
                    }
                }
            }
            // the deck group's own high-precision pairings (fitted to the two farthest copies
            // along the branch) when it has them: they agree with the face-frame ones to the
            // measured `pairing_shift` (1e-12 on face.off with 4 slits) and keep the cycle
            // relations along the whole branch better (eight.off: pants relation 7.4e-11
            // against 4.6e-10 with the face-frame pairings, which are exact at one edge only)
            let map_hp = if self.group.pairings_hp.len() == nb { self.group.pairings_hp[b].clone() } else { map_hp };
            let map = hp_round(&map_hp).and_then(|x| crate::ricci::fuchsian::su11_projection(&x)).ok_or_else(|| bad("singular"))?;
            let mi = crate::ricci::fuchsian::hp_inverse(&map_hp);
            let inv = map.inverse();
            for &x in &p.path {
                pairing[x.idx()] = Some(inv);
                pairing[mesh.twin(x).idx()] = Some(map);
                pairing_hp[x.idx()] = Some(hp_maps.len() as u32);
                pairing_hp[mesh.twin(x).idx()] = Some(hp_maps.len() as u32 + 1);
            }
            hp_maps.push(mi);
            hp_maps.push(map_hp.clone());
            self.group.pairings[b].map = map;
            maps_hp.push(map_hp);
        }
        self.group.pairings_hp = maps_hp;
        self.diagnostics.min_circle_gap = self.coords.iter().map(|z| 1.0 - z.abs()).fold(1.0, f64::min);
        self.pairing = pairing;
        self.pairing_hp = pairing_hp;
        self.hp_maps = hp_maps;
        // closed surfaces keep f64 deck charts for the segment charts and the pants lifts
        // (eight.off: pants relation 7.4e-11 with them, 2.7e-10 with the high-precision ones;
        // not understood); the walks are in face frames either way
        self.hp_deck = !self.group.boundary_generators.is_empty();
        let base = mesh.vertex_halfedge(layout.generators.root);
        let loops: Vec<&Vec<HalfedgeId>> = layout.generators.genus_loops.iter().chain(&self.group.boundary_lassos).collect();
        let mut gens_hp = Vec::with_capacity(loops.len());
        let mut gens = Vec::with_capacity(loops.len());
        for (k, lp) in loops.iter().enumerate() {
            let bad = || PantsError::Unsupported(format!("generator loop {k} is not closed at the root"));
            let d = crate::ricci::fuchsian::loop_deck_transformation_hp(layout, &self.group, base, lp).ok_or_else(bad)?;
            gens.push(hp_round(&d).and_then(|x| crate::ricci::fuchsian::su11_projection(&x)).ok_or_else(bad)?);
            gens_hp.push(d);
        }
        for (k, m) in gens.iter().enumerate() {
            if k < self.group.generators.len() {
                self.group.generators[k].map = *m;
            } else if let Some(x) = self.group.boundary_generators.get_mut(k - self.group.generators.len()) {
                x.map = *m;
            }
        }
        self.generators = gens;
        self.generators_hp = gens_hp;
        Ok(())
    }

    /// The corners of face `f` in its own frame (from its three edge lengths alone): corner
    /// 0 at the origin, corner 1 on the positive real axis, corner 2 above it.
    pub fn local_corners(&self, f: usize) -> [C64; 3] {
        self.local[f]
    }

    /// [`Charts::side_point`] in the own frame of `face(h)` ([`Charts::local_corners`]).
    pub fn local_side_point(&self, h: HalfedgeId, s: f64) -> C64 {
        let (f, k) = (h.idx() / 3, h.idx() % 3);
        point_at(self.local[f][k], self.local[f][(k + 1) % 3], s)
    }

    /// The isometry from the own frame of face `g` to that of its neighbour `f`, where side
    /// `j` of `g` (corner `j → j+1`) is glued to side `k` of `f` (reversed): exact to `ε`,
    /// both frames being near the origin.
    fn transition_local(&self, f: usize, k: usize, g: usize, j: usize) -> Option<Mobius> {
        let (lf, lg) = (&self.local[f], &self.local[g]);
        crate::ricci::fuchsian::disk_two_point(lg[j], lg[(j + 1) % 3], lf[(k + 1) % 3], lf[k])
    }

    /// The isometry from the own frame of face `f` to its domain copy (root frame,
    /// [`Layout::coords`]) in high precision: the product of the local transitions along the
    /// layout's placement tree ([`Layout::entered_by`]) from the tree's first face, whose
    /// frame is fitted to its (accurate, central) placement coordinates.
    pub fn face_frame_hp(&self, f: usize) -> Option<HpMatrix> {
        self.face_frame_hp_memo(f, &mut std::collections::HashMap::new())
    }

    /// [`Charts::face_frame_hp`] remembering the frame of every face on the way in `memo` (the
    /// placement tree's paths share their upper parts; a face's frame is the same product
    /// whichever request computes it, so the bits are those of the unshared walk).
    fn face_frame_hp_memo(&self, f: usize, memo: &mut std::collections::HashMap<usize, HpMatrix>) -> Option<HpMatrix> {
        let layout = self.layout;
        let sm = &layout.sliced.mesh;
        // (face, local transition entering it), from f up to a remembered face or the root
        let mut chain: Vec<(usize, Mobius)> = Vec::new();
        let mut g = f;
        let mut m = loop {
            if let Some(m) = memo.get(&g) {
                break m.clone();
            }
            match *layout.entered_by.get(g)? {
                Some(t) => {
                    let s = sm.twin(t);
                    let p = sm.face(s)?.idx();
                    chain.push((g, self.transition_local(p, s.idx() - 3 * p, g, t.idx() - 3 * g)?));
                    g = p;
                    if chain.len() > layout.entered_by.len() {
                        return None;
                    }
                }
                None => {
                    let m = self.tree_root_frame_hp(g)?;
                    memo.insert(g, m.clone());
                    break m;
                }
            }
        };
        for (h, t) in chain.iter().rev() {
            m = hp_mul(&m, &hp_from(t));
            memo.insert(*h, m.clone());
        }
        Some(m)
    }

    /// The frame of the placement tree's first face `g`, fitted to its placement coordinates.
    fn tree_root_frame_hp(&self, g: usize) -> Option<HpMatrix> {
        let layout = self.layout;
        let tri = layout.sliced.triangles.get(g)?;
        let lc = self.local[g];
        let placed = layout.placed_frame.filter(|_| layout.placed_coords.len() == layout.coords.len());
        match placed {
            Some((p, rot)) => {
                let q = |k: usize| C64::new(layout.placed_coords[tri[k] as usize][0], layout.placed_coords[tri[k] as usize][1]);
                let fit = crate::ricci::fuchsian::disk_two_point_hp(lc[0], lc[1], q(0), q(1))?;
                if self.frame != Mobius::IDENTITY {
                    // charts in the placement frame: its coordinates are the chart frame
                    Some(fit)
                } else {
                    let (t, _) = crate::ricci::fuchsian::hp_frame(C64::new(p[0], p[1]), C64::new(rot[0], rot[1]))?;
                    Some(hp_mul(&t, &fit))
                }
            }
            None => {
                let q = |k: usize| C64::new(layout.coords[tri[k] as usize][0], layout.coords[tri[k] as usize][1]);
                crate::ricci::fuchsian::disk_two_point_hp(lc[0], lc[1], q(0), q(1))
            }
        }
    }

    /// The holonomy of `word` in high precision (product of [`Charts::generators`]' high
    /// precision forms); `None` without them (placement frame).
    pub fn word_holonomy_hp(&self, word: &[i32]) -> Option<Result<HpMatrix, PantsError>> {
        if self.generators_hp.is_empty() {
            return None;
        }
        let mut m = crate::ricci::fuchsian::hp_identity();
        for &l in word {
            let k = l.unsigned_abs() as usize;
            if l == 0 || k > self.generators_hp.len() {
                return Some(Err(PantsError::BadWord { word: word.to_vec(), letter: l, generators: self.generators_hp.len() }));
            }
            let g = &self.generators_hp[k - 1];
            m = hp_mul(&m, &if l > 0 { g.clone() } else { crate::ricci::fuchsian::hp_inverse(g) });
        }
        Some(Ok(m))
    }

    /// A root-frame map in the chart frame: `F⁻¹ A F` (rounding: prefer holonomies computed
    /// in the chart frame, [`Charts::generators`], [`Charts::loop_holonomy`]).
    pub fn from_root(&self, a: &Mobius) -> Mobius {
        let m = self.frame.inverse().compose(a).compose(&self.frame);
        crate::ricci::fuchsian::su11_projection(&m).unwrap_or(m)
    }

    /// The deck transformation (chart frame) of a closed edge loop based at the generators'
    /// root, as the product of the chart-frame pairings it crosses.
    pub fn loop_holonomy(&self, lp: &[HalfedgeId]) -> Option<Mobius> {
        crate::ricci::fuchsian::loop_deck_transformation(self.layout, &self.group, lp)
    }

    /// A chart-frame point in the root frame ([`Layout::coords`]).
    pub fn to_root(&self, z: C64) -> C64 {
        self.frame.apply_c64(z)
    }

    /// The face the walks start from (the central face of the placement, else the first face).
    pub fn start_face(&self) -> usize {
        if self.frame == Mobius::IDENTITY {
            self.layout.first_face.idx()
        } else {
            self.layout.face_order.first().map(|f| f.idx()).unwrap_or(self.layout.first_face.idx())
        }
    }

    /// The original mesh.
    pub fn mesh(&self) -> &HalfEdgeMesh {
        &self.layout.mesh
    }

    /// The side pairing crossed from `face(h)` to `face(twin h)` (`None` off the cut graph).
    pub fn pairing(&self, h: HalfedgeId) -> Option<Mobius> {
        self.pairing.get(h.idx()).copied().flatten()
    }

    /// Whether the deck charts (segment charts, pants lifts) are multiplied in high precision
    /// (root frame, surfaces with boundary; closed surfaces keep f64 deck charts, see
    /// `frame_pairings`).
    pub fn has_hp(&self) -> bool {
        !self.pairing_hp.is_empty() && self.hp_deck
    }

    /// High-precision chart after crossing `h` from chart `t` (the f64 pairing lifted when
    /// there is no high-precision one).
    pub fn cross_hp(&self, t: &HpMatrix, h: HalfedgeId) -> HpMatrix {
        match self.pairing_hp.get(h.idx()).copied().flatten().and_then(|i| self.hp_maps.get(i as usize)) {
            Some(p) => hp_mul(t, p),
            None => match self.pairing(h) {
                Some(p) => hp_mul(t, &hp_from(&p)),
                None => t.clone(),
            },
        }
    }

    /// Chart after crossing `h` from chart `t`.
    pub fn cross(&self, t: &Mobius, h: HalfedgeId) -> Mobius {
        match self.pairing(h) {
            Some(p) => t.compose(&p),
            None => *t,
        }
    }

    /// Poincaré coordinates (domain copy) of corner `k` of face `f`.
    pub fn poincare(&self, f: usize, k: usize) -> C64 {
        self.coords[self.layout.sliced.triangles[f][k] as usize]
    }

    /// Klein coordinates (domain copy) of corner `k` of face `f`.
    pub fn klein(&self, f: usize, k: usize) -> [f64; 2] {
        self.klein[self.layout.sliced.triangles[f][k] as usize]
    }

    /// Face `f` moved near the origin by the disk automorphism `z ↦ (z − c)/(1 − c̄ z)`, `c`
    /// its corner 0 (domain copy): the walks decide exits and crossing fractions there
    /// (surfaces with boundary, [`Charts::has_hp`]; closed surfaces keep the domain
    /// coordinates, the identity map here). Far
    /// from the root the domain points lie within `δ = 1 − |z|` of the circle, where the
    /// Klein model (`1 − |k| ≈ δ²/2`) resolves only `ε/δ²`, but the recentred corners keep
    /// the `ε/δ` of the Poincaré coordinates (on face.off with 4 slits, turning angles of
    /// 1e-4 rad on a curve 12.7 long came from the domain Klein coordinates).
    pub fn recentred(&self, f: usize) -> Recentred {
        let z = [self.poincare(f, 0), self.poincare(f, 1), self.poincare(f, 2)];
        if !self.has_hp() {
            // closed surfaces: the domain coordinates as they are (the f64 walk of before)
            return Recentred { map: Mobius::IDENTITY, poincare: z, klein: [self.klein(f, 0), self.klein(f, 1), self.klein(f, 2)] };
        }
        let c = z[0];
        let map = Mobius::new(C64::ONE, -c, -c.conj(), C64::ONE).unwrap_or(Mobius::IDENTITY);
        let p = z.map(|w| if map == Mobius::IDENTITY { w } else { (w - c) / (C64::ONE - c.conj() * w) });
        Recentred { map, poincare: p, klein: p.map(klein_of) }
    }

    /// The point at hyperbolic fraction `s` from the tail of interior half-edge `h` to its
    /// head, in the domain coordinates of `face(h)`.
    pub fn side_point(&self, h: HalfedgeId, s: f64) -> C64 {
        let (f, k) = (h.idx() / 3, h.idx() % 3);
        point_at(self.poincare(f, k), self.poincare(f, (k + 1) % 3), s)
    }
}

/// The point at hyperbolic fraction `s` of the geodesic segment from `z` to `w` (Poincaré).
pub fn point_at(z: C64, w: C64, s: f64) -> C64 {
    let u = (w - z) / (C64::ONE - z.conj() * w);
    let r = u.abs();
    if r == 0.0 || !(r < 1.0) {
        return z;
    }
    let d = 2.0 * r.atanh();
    let v = u.scale((0.5 * s * d).tanh() / r);
    (v + z) / (C64::ONE + z.conj() * v)
}

/// Face `f`'s corners in its own frame (see [`Charts::local_corners`]).
fn local_corners(layout: &Layout, f: usize) -> Result<[C64; 3], PantsError> {
    let mesh = &layout.mesh;
    let len = |k: usize| layout.lengths[mesh.edge(HalfedgeId::from_idx(3 * f + k)).idx()];
    let (l01, l12, l20) = (len(0), len(1), len(2));
    let t = crate::hyperbolic::cosine_law::angles_from_lengths(Geometry::Hyperbolic, [l12, l20, l01])
        .map_err(|e| PantsError::Unsupported(format!("face {f}: {e}")))?;
    let c2 = C64::new(t[0].cos(), t[0].sin()).scale((0.5 * l20).tanh());
    Ok([C64::ZERO, C64::new((0.5 * l01).tanh(), 0.0), c2])
}

fn sign_left(s: Sign) -> bool {
    s != Sign::Negative
}

pub(crate) fn klein_of(z: C64) -> [f64; 2] {
    let k = to_klein(z);
    [k.re, k.im]
}

pub(crate) fn kpoint_to_poincare(k: [f64; 2]) -> C64 {
    let n = (k[0] * k[0] + k[1] * k[1]).min(1.0);
    C64::new(k[0], k[1]).scale(1.0 / (1.0 + (1.0 - n).sqrt()))
}

pub(crate) fn orient_value(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// One piece of a traced geodesic: the straight (hyperbolic) segment inside one face.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TracedSegment {
    /// The face.
    pub face: FaceId,
    /// Half-edge of `face` through which the geodesic enters.
    pub entry: HalfedgeId,
    /// Hyperbolic fraction of the entry point from `tail(entry)`.
    pub entry_s: f64,
    /// Half-edge of `face` through which it leaves.
    pub exit: HalfedgeId,
    /// Hyperbolic fraction of the exit point from `tail(exit)`.
    pub exit_s: f64,
    /// Chart of this lift of the face (see the module doc).
    pub chart: Mobius,
    /// Hyperbolic length of the segment (in the face's domain coordinates).
    pub length: f64,
}

/// A closed geodesic traced across the faces of the mesh.
#[derive(Debug, Clone)]
pub struct TracedGeodesic {
    /// The word in the deck generators (letters `±(k+1)`) whose holonomy it is.
    pub word: Vec<i32>,
    /// The holonomy (in the chart frame of [`Charts`], det 1).
    pub holonomy: Mobius,
    /// Translation length `2·acosh(|tr|/2)` of the holonomy: the length of the geodesic.
    pub length: f64,
    /// Sum of the segment lengths.
    pub traced_length: f64,
    /// The segments in order (segment `i` enters where segment `i − 1` leaves, cyclically).
    pub segments: Vec<TracedSegment>,
    /// `|s_end − s_start|` of the closing crossing (fraction units).
    pub fraction_closure: f64,
    /// `‖T_end − A·T_start‖` (± sign) of the charts at the closing crossing.
    pub chart_closure: f64,
    /// The holonomy in high precision (the one traced; [`TracedGeodesic::holonomy`] is its
    /// rounding).
    pub holonomy_hp: HpMatrix,
    /// The distinct deck charts of the segments in high precision, in order.
    pub deck_hp: Vec<HpMatrix>,
    /// Per segment: its deck chart's index into [`TracedGeodesic::deck_hp`].
    pub segment_deck: Vec<u32>,
    /// The deck chart of the start face (before the first segment).
    pub chart_closure_start: Mobius,
}

impl TracedGeodesic {
    /// The crossings as (edge, hyperbolic fraction from `edge_vertices(edge)[0]`), in order.
    pub fn edge_crossings(&self, mesh: &HalfEdgeMesh) -> Vec<(EdgeId, f64)> {
        self.segments
            .iter()
            .map(|s| {
                let e = mesh.edge(s.exit);
                let t = if mesh.tail(s.exit) == mesh.edge_vertices(e)[0] { s.exit_s } else { 1.0 - s.exit_s };
                (e, t)
            })
            .collect()
    }

    /// The holonomy conjugated into the domain coordinates of segment `i`'s face: its axis is
    /// the line through that segment.
    pub fn local_holonomy(&self, i: usize) -> Mobius {
        let t = self.segments[i].chart;
        t.inverse().compose(&self.holonomy).compose(&t)
    }

    /// [`TracedGeodesic::local_holonomy`] in high precision, not rounded: `T⁻¹ A T` with the
    /// segment's deck chart `T` and the holonomy `A` both unrounded (a lift far from the root
    /// has entries `~e^d`; rounding them first would cost `ε·e^{2d}`).
    pub fn local_holonomy_hp(&self, i: usize) -> HpMatrix {
        match self.segment_deck.get(i).and_then(|&j| self.deck_hp.get(j as usize)) {
            Some(t) => hp_mul(&hp_mul(&crate::ricci::fuchsian::hp_inverse(t), &self.holonomy_hp), t),
            None => hp_from(&self.local_holonomy(i)),
        }
    }

    /// 3D polyline of the crossing points (linear interpolation of the side end points by the
    /// hyperbolic fraction), closed (first point repeated).
    pub fn polyline_3d(&self, mesh: &HalfEdgeMesh, positions: &[[f64; 3]]) -> Vec<[f64; 3]> {
        let mut out: Vec<[f64; 3]> = self
            .segments
            .iter()
            .map(|s| {
                let (a, b) = (positions[mesh.tail(s.exit).idx()], positions[mesh.head(s.exit).idx()]);
                [0, 1, 2].map(|k| a[k] + s.exit_s * (b[k] - a[k]))
            })
            .collect();
        if let Some(&p) = out.first() {
            out.push(p);
        }
        out
    }
}

/// Frobenius distance of `m` to `±n`.
pub fn matrix_distance(m: &Mobius, n: &Mobius) -> f64 {
    let (a, b) = (m.entries(), n.entries());
    let plus: f64 = (0..4).map(|i| (a[i] - b[i]).norm_sqr()).sum::<f64>().sqrt();
    let minus: f64 = (0..4).map(|i| (a[i] + b[i]).norm_sqr()).sum::<f64>().sqrt();
    plus.min(minus)
}

/// The holonomy of a word (letters `±(k+1)`): `D_{w_1} D_{w_2} ⋯` (the map `γ ↦ D_γ` is a
/// homomorphism, see [`crate::ricci::fuchsian`]).
pub fn word_holonomy(group: &DeckGroup, word: &[i32]) -> Result<Mobius, PantsError> {
    let gens: Vec<Mobius> = group.generators.iter().map(|g| g.map).collect();
    word_holonomy_of(&gens, word)
}

/// [`word_holonomy`] over given generator maps.
pub fn word_holonomy_of(gens: &[Mobius], word: &[i32]) -> Result<Mobius, PantsError> {
    let mut m = Mobius::IDENTITY;
    for &l in word {
        let k = l.unsigned_abs() as usize;
        if l == 0 || k > gens.len() {
            return Err(PantsError::BadWord { word: word.to_vec(), letter: l, generators: gens.len() });
        }
        let g = gens[k - 1];
        m = m.compose(&if l > 0 { g } else { g.inverse() });
    }
    Ok(m)
}

/// State of a walk along a fixed line of the cover.
///
/// The walk works in each face's **own frame** ([`Charts::local_corners`], near the origin):
/// `cover` maps the current face's own frame onto its lift in the cover (root frame), the
/// product in high precision of the start face's frame ([`Charts::face_frame_hp`]) and the
/// local transitions crossed; the line's ideal end points (root frame, high precision) are
/// pulled back by it once per face. Exits, crossing fractions and lengths are decided there,
/// where f64 resolves the face to `ε` wherever its domain copy lies (the domain coordinates
/// of a face at distance `r` from the root resolve only `ε·e^r`).
struct LineWalk<'c, 'a> {
    charts: &'c Charts<'a>,
    /// Ideal end points (cover frame, high precision), walking from `u` to `v`.
    u: rug::Complex,
    v: rug::Complex,
    face: usize,
    /// The deck chart of the current lift (see the module doc), f64 and high precision.
    chart: Mobius,
    chart_hp: HpMatrix,
    /// Own frame of `face` → its lift in the cover.
    cover: HpMatrix,
    /// Side of the chord (left = true) of the three corners of `face`.
    left: [bool; 3],
    /// The line's ideal end points in the own frame of `face`.
    ends: ([f64; 2], [f64; 2]),
    /// Corners of `face` in its own frame: Poincaré, Klein.
    loc: [C64; 3],
    kl: [[f64; 2]; 3],
}

/// A face moved near the origin: `map` (domain → recentred), its corners there in the
/// Poincaré disk and the Klein model.
#[derive(Debug, Clone, Copy)]
pub struct Recentred {
    /// Domain coordinates → recentred coordinates.
    pub map: Mobius,
    /// Corners, Poincaré.
    pub poincare: [C64; 3],
    /// Corners, Klein.
    pub klein: [[f64; 2]; 3],
}


impl<'c, 'a> LineWalk<'c, 'a> {
    /// The line's ideal end points in the current face's own frame.
    fn local_ends(&self) -> ([f64; 2], [f64; 2]) {
        let ci = crate::ricci::fuchsian::hp_inverse(&self.cover);
        let a = crate::ricci::fuchsian::hp_to_c64(&crate::ricci::fuchsian::hp_apply(&ci, &self.u)).unit();
        let b = crate::ricci::fuchsian::hp_to_c64(&crate::ricci::fuchsian::hp_apply(&ci, &self.v)).unit();
        ([a.re, a.im], [b.re, b.im])
    }

    fn set_face(&mut self, face: usize) {
        self.face = face;
        self.loc = self.charts.local[face];
        self.kl = self.loc.map(klein_of);
        self.ends = self.local_ends();
    }

    /// Start in `face` from an unrounded deck chart and its cover chart (a deck element
    /// far from the root has entries `~e^d`: rounding it would move the line by `ε·e^{2d}`
    /// in the face's own frame, and make the lifts built from it leave the group).
    fn start_hp(charts: &'c Charts<'a>, u: rug::Complex, v: rug::Complex, face: usize, chart_hp: HpMatrix, cover: HpMatrix) -> LineWalk<'c, 'a> {
        let chart = hp_round(&chart_hp).and_then(|m| crate::ricci::fuchsian::su11_projection(&m)).unwrap_or(Mobius::IDENTITY);
        let z = [C64::ZERO; 3];
        let mut w = LineWalk { charts, u, v, face, chart, chart_hp, cover, left: [true; 3], ends: ([0.0; 2], [0.0; 2]), loc: z, kl: [[0.0; 2]; 3] };
        w.set_face(face);
        let (a, b) = w.ends;
        for k in 0..3 {
            w.left[k] = sign_left(orient2d(a, b, w.kl[k]));
        }
        w
    }

    /// Smallest Klein distance of a corner of the current face to the chord, relative to the
    /// face's size: how far the face is from a degenerate (through-a-vertex) crossing.
    fn conditioning(&self) -> f64 {
        let (a, b) = self.ends;
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let k = &self.kl;
        let size = (0..3).map(|i| ((k[i][0] - k[(i + 1) % 3][0]).powi(2) + (k[i][1] - k[(i + 1) % 3][1]).powi(2)).sqrt()).fold(0.0, f64::max);
        if !(len > 0.0 && size > 0.0) {
            return 0.0;
        }
        (0..3).map(|i| orient_value(a, b, k[i]).abs() / len).fold(f64::INFINITY, f64::min) / size
    }

    /// The corner `k` whose side `k → k+1` the line leaves through (right → left corner).
    fn exit_corner(&self) -> Option<usize> {
        (0..3).find(|&k| !self.left[k] && self.left[(k + 1) % 3])
    }

    /// Hyperbolic fraction (from the tail) where the line crosses side `k` of the face.
    fn crossing_fraction(&self, k: usize) -> f64 {
        let (a, b) = self.ends;
        let (ka, kb) = (self.kl[k], self.kl[(k + 1) % 3]);
        let (oa, ob) = (orient_value(a, b, ka), orient_value(a, b, kb));
        let t = if oa != ob { (oa / (oa - ob)).clamp(0.0, 1.0) } else { 0.5 };
        let x = [ka[0] + t * (kb[0] - ka[0]), ka[1] + t * (kb[1] - ka[1])];
        let z = kpoint_to_poincare(x);
        let (pa, pb) = (self.loc[k], self.loc[(k + 1) % 3]);
        let d = distance(pa, pb);
        if !(d > 0.0) {
            return t;
        }
        (distance(pa, z) / d).clamp(0.0, 1.0)
    }

    /// The point at fraction `s` of side `k` of the current face, in its own frame.
    fn side_point(&self, k: usize, s: f64) -> C64 {
        point_at(self.loc[k], self.loc[(k + 1) % 3], s)
    }

    /// Cross the side `k` of the current face into the neighbour; returns the half-edge of
    /// the new face entered through, or `None` at a mesh boundary.
    fn cross(&mut self, k: usize) -> Option<HalfedgeId> {
        let mesh = self.charts.mesh();
        let h = HalfedgeId::from_idx(3 * self.face + k);
        let t = mesh.twin(h);
        let g = mesh.face(t)?.idx();
        let kt = t.idx() - 3 * g;
        let m = self.charts.transition_local(self.face, k, g, kt)?;
        self.cover = hp_mul(&self.cover, &hp_from(&m));
        if !self.charts.has_hp() {
            self.chart = self.charts.cross(&self.chart, h);
            self.chart_hp = hp_from(&self.chart);
        } else if self.charts.pairing(h).is_some() {
            self.chart_hp = self.charts.cross_hp(&self.chart_hp, h);
            self.chart = hp_round(&self.chart_hp).and_then(|m| crate::ricci::fuchsian::su11_projection(&m)).unwrap_or_else(|| self.charts.cross(&self.chart, h));
        }
        self.set_face(g);
        // tail(t) = head(h) was left, head(t) = tail(h) right
        self.left[kt] = true;
        self.left[(kt + 1) % 3] = false;
        let (a, b) = self.ends;
        self.left[(kt + 2) % 3] = sign_left(orient2d(a, b, self.kl[(kt + 2) % 3]));
        Some(t)
    }
}

/// Klein-model ideal end points of the chord through interior points `p → q`.
pub(crate) fn chord_ends(p: [f64; 2], q: [f64; 2]) -> Option<(C64, C64)> {
    let d = [q[0] - p[0], q[1] - p[1]];
    let dd = d[0] * d[0] + d[1] * d[1];
    if !(dd > 0.0) {
        return None;
    }
    let pd = p[0] * d[0] + p[1] * d[1];
    let pp = p[0] * p[0] + p[1] * p[1];
    let disc = pd * pd - dd * (pp - 1.0);
    if !(disc > 0.0) {
        return None;
    }
    let (t0, t1) = ((-pd - disc.sqrt()) / dd, (-pd + disc.sqrt()) / dd);
    let e = |t: f64| C64::new(p[0] + t * d[0], p[1] + t * d[1]).unit();
    Some((e(t0), e(t1)))
}

/// Locate the cover point `p` (root frame, Poincaré): a face and a chart with
/// `p ∈ chart(D_face)`, by walking the straight Klein chord from the first face's centroid.
fn hp_c(z: C64) -> rug::Complex {
    rug::Complex::with_val(crate::ricci::fuchsian::HP_BITS, (z.re, z.im))
}

/// Locate the cover point `p` (root frame, Poincaré): a face and a chart with
/// `p ∈ chart(D_face)`, by walking the straight Klein chord from the first face's centroid.
pub fn locate(charts: &Charts, p: C64, max_steps: usize) -> Result<(usize, Mobius), String> {
    locate_hp(charts, p, max_steps).map(|(f, t, _, _)| (f, t))
}

/// [`locate`] with the deck chart also unrounded and the face's cover chart (its own frame
/// → the cover).
fn locate_hp(charts: &Charts, p: C64, max_steps: usize) -> Result<(usize, Mobius, HpMatrix, HpMatrix), String> {
    let f0 = charts.start_face();
    let c = {
        let k: Vec<[f64; 2]> = (0..3).map(|k| charts.klein(f0, k)).collect();
        [(k[0][0] + k[1][0] + k[2][0]) / 3.0, (k[0][1] + k[1][1] + k[2][1]) / 3.0]
    };
    let kp = klein_of(p);
    let inside = |face: usize, chart: &Mobius| -> bool {
        let r = charts.recentred(face);
        let q = klein_of(r.map.apply_c64(chart.inverse().apply_c64(p)));
        (0..3).all(|k| sign_left(orient2d(r.klein[k], r.klein[(k + 1) % 3], q)))
    };
    let frame0 = charts.face_frame_hp(f0).ok_or_else(|| format!("no frame for face {f0}"))?;
    if inside(f0, &Mobius::IDENTITY) {
        return Ok((f0, Mobius::IDENTITY, crate::ricci::fuchsian::hp_identity(), frame0));
    }
    let (u, v) = chord_ends(c, kp).ok_or_else(|| format!("degenerate chord from face {f0} to the point {p}"))?;
    let mut w = LineWalk::start_hp(charts, hp_c(u), hp_c(v), f0, crate::ricci::fuchsian::hp_identity(), frame0);
    for _ in 0..max_steps {
        let k = w.exit_corner().ok_or_else(|| format!("the chord to {p} misses face {}", w.face))?;
        w.cross(k).ok_or_else(|| format!("the chord to {p} reached the mesh boundary at face {}", w.face))?;
        if inside(w.face, &w.chart) {
            return Ok((w.face, w.chart, w.chart_hp, w.cover));
        }
    }
    Err(format!("point {p} not reached in {max_steps} face steps"))
}

/// Trace the closed geodesic of the word `word` (holonomy [`word_holonomy`]) across the mesh
/// (see the module doc). Errors name the face where the walk broke.
pub fn trace(charts: &Charts, word: &[i32]) -> Result<TracedGeodesic, PantsError> {
    if let Some(h) = charts.word_holonomy_hp(word) {
        return trace_holonomy_hp(charts, &h?, word);
    }
    let holonomy = word_holonomy_of(&charts.generators, word)?;
    trace_holonomy(charts, holonomy, word)
}

/// [`trace`] for a given hyperbolic holonomy (in the chart frame, e.g. a word in
/// [`Charts::generators`]).
pub fn trace_holonomy(charts: &Charts, holonomy: Mobius, word: &[i32]) -> Result<TracedGeodesic, PantsError> {
    trace_holonomy_hp(charts, &hp_from(&holonomy), word)
}

/// [`trace_holonomy`] for a holonomy given in high precision (e.g.
/// [`Charts::word_holonomy_hp`]): its axis is computed and pulled back into each face's own
/// frame in high precision (see [`LineWalk`]); after one period the walk is repeated along
/// the axis of `C_start Λ C_start⁻¹`, `Λ` the product of the local transitions of the loop of
/// faces just walked (the metric's holonomy of that loop), and the repeat is kept when it
/// closes at least as well. [`TracedGeodesic::holonomy`] and `length` stay the word's.
pub fn trace_holonomy_hp(charts: &Charts, holonomy_hp: &HpMatrix, word: &[i32]) -> Result<TracedGeodesic, PantsError> {
    let err = |detail: String| PantsError::Trace { word: word.to_vec(), detail };
    let holonomy = hp_round(holonomy_hp)
        .and_then(|m| crate::ricci::fuchsian::su11_projection(&m))
        .ok_or_else(|| err("the holonomy is singular".into()))?;
    if holonomy.classify().kind != MobiusKind::Hyperbolic {
        return Err(PantsError::NotHyperbolic { word: word.to_vec(), trace: holonomy.trace().re });
    }
    let (uh, vh) = crate::ricci::fuchsian::hp_axis(holonomy_hp).ok_or_else(|| err("the holonomy has no axis".into()))?;
    let length = {
        let tr = crate::ricci::fuchsian::hp_to_c64(&rug::Complex::with_val(crate::ricci::fuchsian::HP_BITS, &holonomy_hp[0] + &holonomy_hp[3]));
        let x = 0.5 * tr.abs();
        if x > 1.0 {
            2.0 * x.acosh()
        } else {
            holonomy.translation_length().unwrap_or(0.0)
        }
    };
    let (u, v) = (crate::ricci::fuchsian::hp_to_c64(&uh).unit(), crate::ricci::fuchsian::hp_to_c64(&vh).unit());
    // the axis point closest to the origin: Klein midpoint of the chord
    let mid = [(u.re + v.re) / 2.0, (u.im + v.im) / 2.0];
    let p = kpoint_to_poincare(mid);
    let mesh = charts.mesh();
    let max_steps = 4 * mesh.n_faces() + 1000;
    let (f, _, t_hp, cover) = locate_hp(charts, p, max_steps).map_err(err)?;
    // pre-walk one period and restart from the best-conditioned face on it (corners farthest
    // from the chord), so that the closing crossing repeats the decisions of the start even
    // when the geodesic passes very close to a vertex elsewhere (symmetric meshes)
    let (f, t_hp, cover) = {
        let mut w = LineWalk::start_hp(charts, uh.clone(), vh.clone(), f, t_hp, cover);
        let mut best = (w.conditioning(), w.face, w.chart_hp.clone(), w.cover.clone());
        let mut k = w.exit_corner().ok_or_else(|| err(format!("the axis misses its start face {f}")))?;
        let mut cum = 0.0;
        let mut prev_s = w.crossing_fraction(k);
        for _ in 0..max_steps {
            let entry = w.cross(k).ok_or_else(|| err(format!("reached the mesh boundary at face {}", w.face)))?;
            let kx = w.exit_corner().ok_or_else(|| err(format!("no exit side in face {}", w.face)))?;
            let s = w.crossing_fraction(kx);
            cum += distance(w.side_point(entry.idx() - 3 * w.face, 1.0 - prev_s), w.side_point(kx, s));
            let c = w.conditioning();
            if c > best.0 {
                best = (c, w.face, w.chart_hp.clone(), w.cover.clone());
            }
            prev_s = s;
            k = kx;
            if cum > length {
                break;
            }
        }
        (best.1, best.2, best.3)
    };
    // one period along the word's axis; then once more along the axis of the holonomy of the
    // loop of faces just walked, read from the local transitions (`Λ = C_start⁻¹ C_end`,
    // the start face's own frame): the word's holonomy is a product of side pairings, each
    // exact to ε at the faces it was built from but felt at the walk (up to ~10 away in the
    // cover) amplified by e^d, while `Λ` is the metric's own holonomy of that loop, its
    // errors (ε per face step) located along the walk itself. The face sequences agree unless
    // the line moved across a vertex; the first walk is kept if the second fails.
    let first = walk_period(charts, uh, vh, f, t_hp.clone(), cover.clone(), length, max_steps, word)?;
    let mut out = first.0;
    let lambda = hp_mul(&crate::ricci::fuchsian::hp_inverse(&cover), &first.1);
    let refined = hp_mul(&hp_mul(&cover, &lambda), &crate::ricci::fuchsian::hp_inverse(&cover));
    if let Some((ur, vr)) = crate::ricci::fuchsian::hp_axis(&refined) {
        if let Ok((second, _)) = walk_period(charts, ur, vr, f, t_hp, cover, length, max_steps, word) {
            if second.fraction_closure <= out.fraction_closure {
                out = second;
            }
        }
    }
    out.holonomy = holonomy;
    out.holonomy_hp = holonomy_hp.clone();
    out.chart_closure = matrix_distance(&out.segments.last().map(|s| s.chart).unwrap_or(Mobius::IDENTITY), &holonomy.compose(&out.chart_closure_start));
    Ok(out)
}

/// One period of the walk along the line `u → v` from face `f` (deck chart `t_hp`, cover
/// chart `cover`): the traced geodesic (holonomy fields left for the caller) and the cover
/// chart of the start face's lift reached at the end.
#[allow(clippy::too_many_arguments)]
fn walk_period(
    charts: &Charts,
    uh: rug::Complex,
    vh: rug::Complex,
    f: usize,
    t_hp: HpMatrix,
    cover: HpMatrix,
    length: f64,
    max_steps: usize,
    word: &[i32],
) -> Result<(TracedGeodesic, HpMatrix), PantsError> {
    let err = |detail: String| PantsError::Trace { word: word.to_vec(), detail };
    let mut w = LineWalk::start_hp(charts, uh, vh, f, t_hp, cover);
    let k0 = w.exit_corner().ok_or_else(|| err(format!("the axis misses its start face {f}")))?;
    let h0 = HalfedgeId::from_idx(3 * f + k0);
    let s0 = w.crossing_fraction(k0);
    let chart0 = w.chart;
    let mut prev_s = s0;
    let mut segments: Vec<TracedSegment> = Vec::new();
    let mut deck_hp: Vec<HpMatrix> = Vec::new();
    let mut segment_deck: Vec<u32> = Vec::new();
    let mut cum = 0.0;
    // closing decision only (not a check): the curve checks measure the traced length
    let tol = 1e-4 * length + 1e-12;
    let mut k = k0;
    // max crossings: generous bound from the length and the shortest side
    let cap = max_steps.max(64);
    for _ in 0..cap {
        let before = w.chart;
        let entry = w.cross(k).ok_or_else(|| err(format!("reached the mesh boundary at face {}", w.face)))?;
        let entry_s = 1.0 - prev_s;
        let kx = w.exit_corner().ok_or_else(|| err(format!("no exit side in face {}", w.face)))?;
        let s = w.crossing_fraction(kx);
        let exit = HalfedgeId::from_idx(3 * w.face + kx);
        let len = distance(w.side_point(entry.idx() - 3 * w.face, entry_s), w.side_point(kx, s));
        cum += len;
        if deck_hp.is_empty() || w.chart != before {
            deck_hp.push(w.chart_hp.clone());
        }
        segment_deck.push((deck_hp.len() - 1) as u32);
        segments.push(TracedSegment { face: FaceId::from_idx(w.face), entry, entry_s, exit, exit_s: s, chart: w.chart, length: len });
        prev_s = s;
        k = kx;
        if exit == h0 && cum > length - tol {
            if cum > length + tol {
                return Err(err(format!("the walk passed its start side after {cum} > translation length {length}")));
            }
            let fraction_closure = (s - s0).abs();
            return Ok((
                TracedGeodesic {
                    word: word.to_vec(),
                    holonomy: Mobius::IDENTITY,
                    length,
                    traced_length: cum,
                    segments,
                    fraction_closure,
                    chart_closure: 0.0,
                    holonomy_hp: crate::ricci::fuchsian::hp_identity(),
                    deck_hp,
                    segment_deck,
                    chart_closure_start: chart0,
                },
                w.cover,
            ));
        }
        if cum > length + tol {
            return Err(err(format!("did not close: traced {cum} > translation length {length} without returning to the start side")));
        }
    }
    Err(err(format!("did not close within {cap} face crossings")))
}
