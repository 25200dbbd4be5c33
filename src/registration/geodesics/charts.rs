//! The charts of a laid-out hyperbolic surface ([`Charts`]): per half-edge the side pairing
//! it crosses, per domain vertex its Poincaré and Klein coordinates, in the layout's placement
//! frame where it has one, with the deck generators conjugated into that frame; what the
//! geodesic tracing ([`super::trace`]) and the registration's target atlas walk through.
use super::{klein_of, local_corners, point_at, PantsError, Recentred};
use crate::hyperbolic::cosine_law::Geometry;
use crate::hyperbolic::poincare::distance;
use crate::hyperbolic::{Mobius, C64};
use crate::ricci::fuchsian::{hp_from, hp_mul, hp_round, DeckGroup, HpMatrix};
use crate::ricci::layout::Layout;
use crate::{HalfEdgeMesh, HalfedgeId};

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
    pub(super) local: Vec<[C64; 3]>,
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
    pub(super) fn transition_local(&self, f: usize, k: usize, g: usize, j: usize) -> Option<Mobius> {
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
