//! Hyperbolic pants decomposition of a closed surface of genus g ≥ 2, or of a surface with
//! geodesic boundary (χ < 0), (dissertation §4.4.3, Alg. 4), with geodesic cutting curves.
//!
//! **Rule for the cutting curves.** Candidates are the cyclically reduced words in the deck
//! generators `a_k` ([`crate::ricci::fuchsian::DeckGroup::generators`], letters `±(k+1)`) up
//! to [`PantsParams::max_word_length`] letters (default 4, which contains the generators,
//! the products `a_i a_j^{±1}` and the commutators `[a_i, a_j]` that give separating curves),
//! one per free homotopy class of unoriented curves (rotations and inversion identified,
//! proper powers dropped), sorted by the length of their geodesic (the translation length of
//! the holonomy). Going through them shortest first, a candidate is traced on the mesh
//! ([`super::geodesics::trace`]) and kept when its geodesic is **simple** (no two of its
//! segments cross inside a face) and **disjoint** from those kept (no segment crosses one of
//! theirs) and **distinct** from them (not the same geodesic again), until `3g − 3` are kept:
//! disjoint, pairwise distinct, essential simple closed geodesics are a maximal system exactly
//! when there are `3g − 3` of them, and the surface cut along them falls into `2g − 2`
//! pants. Two chords of a triangle cross iff their end points interleave along its boundary
//! (a comparison of side positions, [`chord_relation`]); end points within 1e-9 (fraction
//! units) of each other are "touching" and count as a conflict.
//!
//! **Cutting.** Every face crossed by cutting geodesics is split along its chords (straight in
//! the face's Klein chart) into convex pieces, each triangulated from its centroid; crossing
//! points are shared by the two faces of their side (one vertex per crossing, with its
//! hyperbolic fraction), so the split is consistent on both sides. The refined mesh is sliced
//! along the chord edges ([`crate::topology::cut::slice`]); its components are the pants, each
//! a mesh with three geodesic boundaries. Its metric: sub-sides of original sides get the
//! fraction of the side length, chords and centroid spokes the hyperbolic distance in the
//! face's chart.
//!
//! **Checks** (all gating, `verify::pants`): every pants is a connected genus-0 surface with 3
//! boundaries; the number of pants and curves; each traced geodesic closes, its polyline
//! (re-laid out face by face in `verify`) has turning angle ≈ 0 at every crossing and length
//! = translation length; the three lifted boundaries of each pants satisfy `A B C = ±I`; the
//! hexagon checks of [`super::hexagons`]; the area of every pants is 2π and the total −2πχ.
//!
//! **Surfaces with boundary** (genus g, b boundary loops, χ < 0, e.g. cut along landmarks):
//! the boundary loops are geodesics of the metric and pants boundaries themselves
//! ([`PantsBoundary::surface_boundary`]); the words run over the `2g` genus generators and the
//! `b` boundary classes ([`crate::ricci::fuchsian::DeckGroup::boundary_generators`], letters
//! `2g + 1 … 2g + b`); a candidate class of a boundary's length (within
//! [`PERIPHERAL_TOLERANCE`]) is peripheral and dropped, a walk that reaches the surface boundary
//! or does not close is passed over (noted); `3g − 3 + b` curves, `2g − 2 + b` pants.
//!
//! **Precision.** The curves are traced, and the refined mesh's chords and spokes measured,
//! in each face's own frame ([`super::geodesics`]), so long curves on domains that reach close
//! to the unit circle (face.off with 4 slits, `genus_surface(3, 16)`) pass every check; the
//! report measures what the old inputs were off by (`charts_layout_coordinate_error`,
//! `charts_pairing_shift`, `charts_min_circle_gap`).
//!
//! **Limits.** The seams are not traced on the mesh (the hexagons come from the lifted
//! boundary axes, [`super::hexagons`]).
use super::geodesics::{hp_translation_length, matrix_distance, trace_holonomy, trace_holonomy_hp, word_holonomy_of, Charts, TracedGeodesic};
use super::hexagons::{pants_hexagons, PantsHexagons};
use super::PantsError;
use crate::hyperbolic::cosine_law::{triangle_area, Geometry};
use crate::hyperbolic::Mobius;
use crate::report::{Check, CheckPolicy, Report};
use crate::ricci::uniformize::Uniformization;
use crate::{FaceId, HalfEdgeMesh, HalfedgeId};
use std::collections::{HashMap, VecDeque};
use std::f64::consts::PI;

mod cut;
pub(crate) use cut::Cut;
use cut::refine_and_cut;

/// Parameters of [`decompose`].
#[derive(Debug, Clone, PartialEq)]
pub struct PantsParams {
    /// Longest candidate word (letters) for the cutting curves (default 4).
    pub max_word_length: usize,
    /// Most candidates traced before giving up (default 2000).
    pub max_traced: usize,
    /// Given cutting curves (words); when non-empty they replace the rule (e.g. to decompose
    /// two surfaces, or one surface and its refinement, along the same classes). They must
    /// still be simple, disjoint and `3g − 3` (checked).
    pub words: Vec<Vec<i32>>,
    /// Generator maps the words refer to (in the frame of [`Charts`], as
    /// [`vertex_loop_holonomies`] returns them); `None`: the deck group's generators. Use [`vertex_loop_holonomies`] to carry the generators of
    /// another mesh of the same surface (e.g. before a subdivision) over.
    pub generators: Option<Vec<Mobius>>,
    /// Tolerance (radians) of the hexagon angle check (default 1e-8).
    pub angle_tolerance: f64,
    /// Tolerance (length units) of the hexagon side checks (half lengths, congruence; default
    /// 1e-6: the lifted axes come from products of side pairings along walks of hundreds of
    /// faces, and the feet of perpendiculars amplify their rounding — congruence 1.0e-7
    /// measured on the 6k-face subdivision of eight.off, 1e-10 on eight.off).
    pub length_tolerance: f64,
    /// Tolerance (relative) of the right-angled hexagon law (default 1e-8).
    pub law_tolerance: f64,
    /// Work in the layout's placement frame instead of the root frame (see
    /// [`Charts::with_frame`]; default `false`).
    pub placement_frame: bool,
    /// Trace the three seams of every pants on the mesh and cut it into its two hexagon meshes
    /// ([`super::seams`], default `true`; their checks gate). `false` keeps the hexagons
    /// computed from the lifted axes only (and their checks).
    pub hexagon_meshes: bool,
    /// A mesh vertex within this (relative to its face's size) of a seam's chord counts as ON
    /// the seam, which then crosses at the vertex (default
    /// [`super::seams::SEAM_SNAP_TOLERANCE`] = 1e-8; a vertex exactly on the chord always
    /// does). 0 snaps only exact ones.
    pub seam_snap_tolerance: f64,
    /// Re-solve each seam crossing in the own chart of the face of its shorter adjacent seam
    /// segment (default `true`; see [`super::seams::SeamOptions`]): the two crossings of a
    /// short segment then lie on one line in one frame, and the angles of the pieces it cuts
    /// are those of that line. `false` keeps the walk's fractions (decided in the developed
    /// hexagon frame), whose rounding turns a 4.5e-9 segment by 1e-5 rad on
    /// `genus_surface(2, 40)`.
    pub seam_local_crossings: bool,
    /// Flip the side opposite the ≈π corner of each flat hexagon-mesh face (altitude below
    /// [`super::seams::FLAT_FACE`] = 1e-8 of the mean face size), intrinsically (default
    /// `true`): such faces (a seam crossing within ~1e-9 of a cutting-curve needle's corner on
    /// `genus_surface(2, 70)`) are laid out clockwise by rounding. `false` leaves them.
    pub seam_flip_flat: bool,
    /// What a failed check does.
    pub policy: CheckPolicy,
}

impl Default for PantsParams {
    fn default() -> Self {
        PantsParams {
            max_word_length: 4,
            max_traced: 2000,
            words: Vec::new(),
            generators: None,
            angle_tolerance: 1e-8,
            length_tolerance: 1e-6,
            law_tolerance: 1e-8,
            placement_frame: false,
            hexagon_meshes: true,
            seam_snap_tolerance: super::seams::SEAM_SNAP_TOLERANCE,
            seam_local_crossings: true,
            seam_flip_flat: true,
            policy: CheckPolicy::Gate,
        }
    }
}

/// Which side of a cutting curve (relative to its direction of travel).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Side {
    /// To the left of the traced direction.
    Left,
    /// To the right.
    Right,
}

/// A cutting curve: a simple closed geodesic.
#[derive(Debug, Clone)]
pub struct CuttingCurve {
    /// Its class as a word in the generators (letters `±(k+1)`).
    pub word: Vec<i32>,
    /// Hyperbolic length (translation length of the holonomy).
    pub length: f64,
    /// The geodesic traced on the mesh.
    pub geodesic: TracedGeodesic,
    /// `(pants, boundary index)` on its left and on its right: the gluing graph.
    pub glued: [(usize, usize); 2],
}

/// One boundary of a pants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PantsBoundary {
    /// The cutting curve (index into [`PantsDecomposition::curves`]), or when
    /// `surface_boundary` the boundary loop of the surface (index into
    /// [`PantsDecomposition::boundary_lengths`], the order of `HalfEdgeMesh::boundary_loops`).
    pub curve: usize,
    /// Which side of it the pants lies on (a surface boundary: `Left`, the boundary loop runs
    /// with the surface on its left).
    pub side: Side,
    /// Its length.
    pub length: f64,
    /// A boundary loop of the surface (a geodesic of its metric), not a cutting curve.
    pub surface_boundary: bool,
}

/// One pair of pants.
#[derive(Debug, Clone)]
pub struct Pants {
    /// The three boundaries, each oriented with the pants on its left.
    pub boundaries: Vec<PantsBoundary>,
    /// Faces of the refined mesh ([`PantsDecomposition::refined`]) in this pants.
    pub faces: Vec<usize>,
    /// Hyperbolic area (sum of its refined faces).
    pub area: f64,
    /// Its own mesh: triangles over compact vertex ids, 3D positions, per-face lengths.
    pub triangles: Vec<[u32; 3]>,
    /// 3D positions of its vertices (empty when no positions were given).
    pub positions: Vec<[f64; 3]>,
    /// Per-face hyperbolic side lengths (opposite corner k).
    pub face_lengths: Vec<[f64; 3]>,
    /// The two right-angled hexagons.
    pub hexagons: PantsHexagons,
}

/// The mesh refined along the cutting geodesics.
#[derive(Debug, Clone)]
pub struct RefinedMesh {
    /// Triangles (counter-clockwise).
    pub triangles: Vec<[u32; 3]>,
    /// 3D positions (empty when none were given).
    pub positions: Vec<[f64; 3]>,
    /// Per-face hyperbolic side lengths (opposite corner k).
    pub face_lengths: Vec<[f64; 3]>,
    /// For each refined face, the original face it is a piece of.
    pub face_origin: Vec<FaceId>,
    /// For each refined face, its pants.
    pub face_pants: Vec<usize>,
    /// Number of vertices.
    pub n_vertices: usize,
}

/// A pants decomposition with geodesic boundaries and hexagons.
#[derive(Debug, Clone)]
pub struct PantsDecomposition {
    /// Genus.
    pub genus: usize,
    /// Lengths of the `b` boundary loops of the surface (translation lengths of their
    /// holonomies, [`crate::ricci::fuchsian::DeckGroup::boundary_generators`]); empty when closed.
    pub boundary_lengths: Vec<f64>,
    /// The `3g − 3 + b` cutting curves.
    pub curves: Vec<CuttingCurve>,
    /// The `2g − 2 + b` pants.
    pub pants: Vec<Pants>,
    /// The refined mesh (pants labels per face).
    pub refined: RefinedMesh,
    /// Checks, measurements, notes and timings.
    pub report: Report,
}

/// Relation of two chords of one face, given by their end points' positions along the face
/// boundary (`k + s` on side `k` at fraction `s`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChordRelation {
    /// No common point.
    Disjoint,
    /// They cross.
    Cross,
    /// An end point of one is (within 1e-9) an end point of the other.
    Touch,
}

/// See [`ChordRelation`].
pub fn chord_relation(p: (f64, f64), q: (f64, f64)) -> ChordRelation {
    const EPS: f64 = 1e-9;
    for a in [p.0, p.1] {
        for b in [q.0, q.1] {
            let d = (a - b).abs();
            if d < EPS || (3.0 - d) < EPS {
                return ChordRelation::Touch;
            }
        }
    }
    let (lo, hi) = (p.0.min(p.1), p.0.max(p.1));
    let inside = |x: f64| x > lo && x < hi;
    if inside(q.0) != inside(q.1) {
        ChordRelation::Cross
    } else {
        ChordRelation::Disjoint
    }
}

/// Position along the boundary of `face(h)` of the point at fraction `s` from `tail(h)`.
fn side_pos(h: HalfedgeId, s: f64) -> f64 {
    (h.idx() % 3) as f64 + s
}

/// The side `k` of a face that holds both boundary positions `a` < `b` (positions as
/// [`side_pos`]: side `k` spans `[k, k + 1]`; `b` = 0 is corner 0 reached as position 3, the
/// end of side 2), or `None` when they are not on one side.
pub(crate) fn shared_side(a: f64, b: f64) -> Option<usize> {
    let ka = a.floor() as usize;
    let b_end = if b == 0.0 { 3.0 } else { b };
    (ka < 3 && b_end <= ka as f64 + 1.0 && b_end > a).then_some(ka)
}

/// Chords of a traced geodesic per face: face → list of (entry pos, exit pos, segment).
fn chords(g: &TracedGeodesic) -> HashMap<usize, Vec<((f64, f64), usize)>> {
    let mut m: HashMap<usize, Vec<((f64, f64), usize)>> = HashMap::new();
    for (i, s) in g.segments.iter().enumerate() {
        m.entry(s.face.idx()).or_default().push(((side_pos(s.entry, s.entry_s), side_pos(s.exit, s.exit_s)), i));
    }
    m
}

/// Is the traced geodesic simple (no two segments cross or touch in a face)?
fn is_simple(c: &HashMap<usize, Vec<((f64, f64), usize)>>) -> bool {
    c.values().all(|v| {
        (0..v.len()).all(|i| (i + 1..v.len()).all(|j| chord_relation(v[i].0, v[j].0) == ChordRelation::Disjoint))
    })
}

/// Relation of two traced geodesics: `Some(true)` disjoint, `Some(false)` crossing or
/// touching, `None` the same geodesic (equal length, a common crossing point).
fn relation(
    a: &TracedGeodesic,
    ca: &HashMap<usize, Vec<((f64, f64), usize)>>,
    b: &TracedGeodesic,
    cb: &HashMap<usize, Vec<((f64, f64), usize)>>,
) -> Option<bool> {
    let mut touch = false;
    let mut cross = false;
    for (f, va) in ca {
        if let Some(vb) = cb.get(f) {
            for x in va {
                for y in vb {
                    match chord_relation(x.0, y.0) {
                        ChordRelation::Cross => cross = true,
                        ChordRelation::Touch => touch = true,
                        ChordRelation::Disjoint => {}
                    }
                }
            }
        }
    }
    let same_length = (a.length - b.length).abs() <= 1e-7 * a.length.max(b.length);
    if touch && same_length {
        return None;
    }
    Some(!(touch || cross))
}

/// Cyclically reduced words up to `max_len` letters over `n` generators, one per unoriented
/// free homotopy class (minimal under rotation and inversion), no proper powers.
pub fn candidate_words(n: usize, max_len: usize) -> Vec<Vec<i32>> {
    let letters: Vec<i32> = (1..=n as i32).flat_map(|k| [k, -k]).collect();
    let key = |l: i32| -> (i32, i32) { (l.abs(), -l.signum()) };
    let less = |a: &[i32], b: &[i32]| a.iter().map(|&l| key(l)).lt(b.iter().map(|&l| key(l)));
    let canonical = |w: &[i32]| -> Vec<i32> {
        let inv: Vec<i32> = w.iter().rev().map(|&l| -l).collect();
        let mut best = w.to_vec();
        for src in [w.to_vec(), inv] {
            for r in 0..src.len() {
                let rot: Vec<i32> = src[r..].iter().chain(src[..r].iter()).copied().collect();
                if less(&rot, &best) {
                    best = rot;
                }
            }
        }
        best
    };
    let is_power = |w: &[i32]| -> bool {
        let m = w.len();
        (1..m).any(|p| m % p == 0 && (0..m).all(|i| w[i] == w[i % p]))
    };
    let mut out = Vec::new();
    let mut frontier: Vec<Vec<i32>> = letters.iter().map(|&l| vec![l]).collect();
    for len in 1..=max_len {
        if len > 1 {
            let mut next = Vec::new();
            for w in &frontier {
                for &l in &letters {
                    if *w.last().unwrap_or(&0) != -l {
                        let mut x = w.clone();
                        x.push(l);
                        next.push(x);
                    }
                }
            }
            frontier = next;
        }
        for w in &frontier {
            if w.len() > 1 && w[0] == -w[w.len() - 1] {
                continue;
            }
            if is_power(w) || canonical(w) != *w {
                continue;
            }
            out.push(w.clone());
        }
    }
    out
}

/// Format a word as text: generator `k` is `g{k}`, its inverse `g{k}^-1`.
pub fn word_text(w: &[i32]) -> String {
    w.iter().map(|&l| if l > 0 { format!("g{}", l) } else { format!("g{}^-1", -l) }).collect::<Vec<_>>().join(" ")
}

/// Decompose a hyperbolic surface (closed, or with geodesic boundary) into pants along simple
/// closed geodesics (see the module doc), from its uniformization (which must carry its layout and deck group). With
/// `positions` (the mesh's 3D positions) the refined and pants meshes get positions too.
pub fn decompose(
    u: &Uniformization,
    positions: Option<&[[f64; 3]]>,
    params: &PantsParams,
) -> Result<PantsDecomposition, PantsError> {
    let (Some(layout), Some(group)) = (&u.layout, &u.group) else {
        return Err(PantsError::NoLayout);
    };
    let nb = u.boundary_loops;
    if u.geometry != Geometry::Hyperbolic || 2 * u.genus + nb <= 2 {
        return Err(PantsError::Unsupported(format!(
            "hyperbolic surfaces (chi = 2 - 2g - b < 0) only (this one: genus {}, {} boundary loops, {:?})",
            u.genus, u.boundary_loops, u.geometry
        )));
    }
    if group.boundary_generators.len() != nb {
        return Err(PantsError::Unsupported(format!(
            "the deck group has {} boundary classes for {nb} boundary loops",
            group.boundary_generators.len()
        )));
    }
    let mesh = &layout.mesh;
    if let Some(p) = positions {
        if p.len() != mesh.n_vertices() {
            return Err(PantsError::Unsupported(format!("{} positions for {} vertices", p.len(), mesh.n_vertices())));
        }
    }
    let g = u.genus;
    let needed = 3 * g + nb - 3;
    let n_pants_expected = 2 * g + nb - 2;
    let boundary_lengths: Vec<f64> = group.boundary_generators.iter().map(|x| x.translation_length).collect();
    log::info!("pants: tracing cutting geodesics ({} vertices, {needed} curves needed)", mesh.n_vertices());
    let tc = std::time::Instant::now();
    let charts = Charts::with_frame(layout, group, params.placement_frame)?;
    let mut report = Report::new("pants");
    report.lenient = params.policy == CheckPolicy::Lenient;
    report.time("charts", tc.elapsed().as_secs_f64());
    if !params.placement_frame {
        let dg = &charts.diagnostics;
        report.measure("charts_layout_coordinate_error", dg.coordinate_error, "largest hyperbolic distance between a cut face's corner from its face frame and its f64 domain coordinates (what the walks no longer use)");
        report.measure("charts_pairing_shift", dg.pairing_shift, "largest |P_frame^-1 P_deck_group -+ I| read at the cut face: the deck group's fitted pairing against the face-frame pairing the charts use");
        report.measure("charts_min_circle_gap", dg.min_circle_gap, "smallest 1 - |z| over the domain coordinates");
    }
    let t0 = std::time::Instant::now();
    // ---- choose the curves
    let gens: Vec<Mobius> = match &params.generators {
        Some(g) => g.clone(),
        None => charts.generators.clone(),
    };
    let words: Vec<Vec<i32>> = if params.words.is_empty() {
        let mut c: Vec<(f64, Vec<i32>)> = Vec::new();
        let mut peripheral = 0usize;
        for w in candidate_words(gens.len(), params.max_word_length) {
            let m = word_holonomy_of(&gens, &w)?;
            if m.classify().kind == crate::hyperbolic::MobiusKind::Hyperbolic {
                let l = m.translation_length().unwrap_or(f64::INFINITY);
                // a class of the length of a boundary loop is (for a generic metric) that
                // boundary: peripheral, not a cutting curve. Decided on the 256-bit holonomy
                // where the charts have one: the f64 product of far deck elements loses digits
                // (face.off with 4 slits: a 4-letter peripheral word 6e-5 to 1.2e-4 off its
                // boundary's length in f64, exact in 256 bits), and a peripheral class let
                // through is then rejected or kept by whether its trace, along the boundary
                // itself, happens to touch it
                let l_peripheral = match (&params.generators, nb > 0) {
                    (None, true) => match charts.word_holonomy_hp(&w) {
                        Some(h) => hp_translation_length(&h?).unwrap_or(l),
                        None => l,
                    },
                    _ => l,
                };
                if boundary_lengths.iter().any(|&b| (l_peripheral - b).abs() <= PERIPHERAL_TOLERANCE * b) {
                    peripheral += 1;
                    continue;
                }
                c.push((l, w));
            }
        }
        if nb > 0 {
            report.measure("peripheral_candidates", peripheral as f64, format!("candidate classes of a boundary's length (within {PERIPHERAL_TOLERANCE:e} relative), dropped as peripheral"));
        }
        c.sort_by(|a, b| a.0.total_cmp(&b.0).then_with(|| a.1.cmp(&b.1)));
        report.measure("candidate_words", c.len() as f64, format!("hyperbolic classes up to {} letters", params.max_word_length));
        c.into_iter().map(|x| x.1).collect()
    } else {
        params.words.clone()
    };
    let mut kept: Vec<(TracedGeodesic, HashMap<usize, Vec<((f64, f64), usize)>>)> = Vec::new();
    let mut tried = 0;
    let (mut rejected_simple, mut rejected_cross, mut rejected_same, mut rejected_trace) = (0, 0, 0, 0);
    for w in &words {
        if kept.len() == needed || tried >= params.max_traced {
            break;
        }
        tried += 1;
        let traced = match (&params.generators, charts.word_holonomy_hp(w)) {
            (None, Some(h)) if charts.has_hp() => trace_holonomy_hp(&charts, &h?, w),
            _ => trace_holonomy(&charts, word_holonomy_of(&gens, w)?, w),
        };
        let tg = match traced {
            Ok(t) => t,
            // with boundary, a walk that reaches the surface's boundary is not a closed
            // geodesic of the interior (a peripheral class the length test let through), and a
            // long class whose walk does not close in the root-frame charts is passed over
            // (noted; the kept curves are checked)
            Err(PantsError::Trace { word, detail }) if nb > 0 && params.words.is_empty() => {
                rejected_trace += 1;
                if rejected_trace <= 3 {
                    report.note(format!("candidate {} not traced: {detail}", word_text(&word)));
                }
                continue;
            }
            Err(e) => return Err(e),
        };
        let ch = chords(&tg);
        if !is_simple(&ch) {
            rejected_simple += 1;
            if !params.words.is_empty() {
                report.note(format!("given word {} is not simple", word_text(w)));
            }
            continue;
        }
        let mut ok = true;
        for (k, kc) in &kept {
            match relation(&tg, &ch, k, kc) {
                Some(true) => {}
                Some(false) => {
                    rejected_cross += 1;
                    ok = false;
                    break;
                }
                None => {
                    rejected_same += 1;
                    ok = false;
                    break;
                }
            }
        }
        if ok {
            kept.push((tg, ch));
        }
    }
    report.time("curves", t0.elapsed().as_secs_f64());
    report.note(format!(
        "cutting curves: {tried} candidates traced shortest first; {rejected_simple} not simple, {rejected_cross} crossing a kept one, {rejected_same} repeating a kept geodesic, {rejected_trace} not traced (surface boundary reached, or no closure)"
    ));
    if kept.len() < needed {
        return Err(PantsError::NotEnoughCurves { found: kept.len(), needed, tried, max_len: params.max_word_length });
    }
    // ---- refine and cut
    log::info!("pants: cutting along {} geodesics, then the hexagons of {n_pants_expected} pants", kept.len());
    let t1 = std::time::Instant::now();
    let geos: Vec<&TracedGeodesic> = kept.iter().map(|k| &k.0).collect();
    let cut = refine_and_cut(&charts, &geos, positions)?;
    report.time("cut", t1.elapsed().as_secs_f64());
    let n_pants = cut.pants_faces.len();
    report.push_check(
        Check::at_most("pants_count", (n_pants as f64 - n_pants_expected as f64).abs(), 0.0, format!("{n_pants} pants, genus {g}, {nb} boundaries: 2g - 2 + b = {n_pants_expected}"))
            .because("a pants decomposition of a genus-g surface with b boundaries has 2g - 2 + b pants: an integer count"),
    );
    report.push_check(
        Check::at_most("curve_count", (geos.len() as f64 - needed as f64).abs(), 0.0, format!("{} curves: 3g - 3 + b = {needed}", geos.len()))
            .because("a maximal system of disjoint simple closed interior curves has 3g - 3 + b curves: an integer count"),
    );
    // ---- per curve checks
    let nv = mesh.n_vertices();
    let lengths = &layout.lengths;
    for (i, gd) in geos.iter().enumerate() {
        let segs = polyline_segments(mesh, lengths, gd);
        let pr = verify::pants::closed_polyline(&segs);
        let rel = (pr.length - gd.length).abs() / gd.length;
        report.push_check(
            Check::at_most(&format!("curve{i}_length"), verify_value(rel, &pr.problem), 1e-8, format!(
                "word {}: polyline length {:.12} (verify, {} segments) vs translation length 2 acosh(|tr|/2) = {:.12}; {}",
                word_text(&gd.word), pr.length, pr.segments, gd.length, pr.problem.clone().unwrap_or_default()
            ))
            .because("the traced polyline is the projection of the holonomy axis, so its hyperbolic length is the translation length up to the layout's edge-length rounding (1e-12 relative per face)"),
        );
        report.push_check(
            Check::at_most(&format!("curve{i}_geodesic_curvature"), verify_value(pr.max_turning_conditioned, &pr.problem), params.angle_tolerance, format!(
                "max turning angle {:.3e} rad at crossings between segments >= {:.0e} long (all crossings: max {:.3e}, total {:.3e}); faces re-laid out from their lengths by verify",
                pr.max_turning_conditioned, verify::pants::WELL_CONDITIONED_SEGMENT, pr.max_turning, pr.total_turning
            ))
            .because("each segment is straight in its face and continues the same line across the side: turning 0 up to the rounding of the face layouts (1e-12 in position, so 1e-8 in direction for segments >= 1e-4)"),
        );
        report.push_check(
            Check::at_most(&format!("curve{i}_lateral_offset"), verify_value(pr.max_offset, &pr.problem), 1e-10, format!(
                "max turning x shorter adjacent segment {:.3e} (length units) over all {} crossings",
                pr.max_offset, pr.segments
            ))
            .because("the lateral offset of a bend, resolved at every crossing including those next to a vertex the geodesic passes within 1e-9 of; positions carry ~1e-12 of layout rounding"),
        );
        report.measure(&format!("curve{i}_max_turning"), pr.max_turning, "largest turning angle over all crossings (ill-conditioned next to vertices)");
        let side_len = gd.segments.last().map(|s| lengths[mesh.edge(s.exit).idx()]).unwrap_or(0.0);
        let closure = gd.fraction_closure * side_len;
        report.push_check(
            Check::at_most(&format!("curve{i}_closure"), verify_value(closure.max(pr.max_point_mismatch * side_len), &pr.problem), 1e-8, format!(
                "closing crossing mismatch {:.3e} along its side (length units; {:.3e} in fraction units), chart closure |T_end - A T_start| {:.3e}",
                closure, gd.fraction_closure, gd.chart_closure
            ))
            .because("after one translation length the walk returns to its first crossing point; rounding of the charts (1e-12) divided by the sine of the crossing angle, which can be small"),
        );
    }
    // ---- per pants: topology, area, hexagons
    let t2 = std::time::Instant::now();
    // the pants are independent of each other: each one's mesh, checks and hexagons (with
    // their seams and hexagon meshes, most of this stage) are built in parallel, each with the
    // same bits as alone, and reported in pants order below (the first failing pants is the
    // error)
    let seam_opts = super::seams::SeamOptions { snap_tol: params.seam_snap_tolerance, local_crossings: params.seam_local_crossings, flip_flat: params.seam_flip_flat };
    let area_tol = 1e-9 + 1e-11 * nv as f64;
    struct PantsPart {
        checks: Vec<Check>,
        measures: Vec<(String, f64, String)>,
        pants: Pants,
    }
    let one_pants = |p: usize| -> Result<PantsPart, PantsError> {
        let (tris, pos, fl, _) = cut.pants_mesh(p);
        let mut checks = vec![verify::pants::pants_topology(&format!("pants{p}_topology"), &tris)];
        let area = verify::pants::total_area(&fl);
        let own: f64 = fl.iter().map(|&l| triangle_area(Geometry::Hyperbolic, l).unwrap_or(f64::NAN)).sum();
        checks.push(
            Check::at_most(&format!("pants{p}_area"), (area - 2.0 * PI).abs(), area_tol, format!("area {area:.15} (verify; library {own:.15}) vs 2 pi"))
                .because("Gauss-Bonnet: a pants with geodesic boundary has area -2 pi chi = 2 pi; tolerance 1e-9 plus 1e-11 per vertex of the flow's curvature residual"),
        );
        let boundaries: Vec<PantsBoundary> = cut.pants_boundaries[p]
            .iter()
            .map(|&(c, side)| PantsBoundary { curve: c, side, length: geos[c].length, surface_boundary: false })
            .chain(cut.pants_surface_boundaries[p].iter().map(|&j| PantsBoundary {
                curve: j,
                side: Side::Left,
                length: boundary_lengths[j],
                surface_boundary: true,
            }))
            .collect();
        let hex = pants_hexagons(&charts, geos.as_slice(), &cut, p, &boundaries, params.hexagon_meshes, seam_opts).map_err(|detail| PantsError::Hexagon { pants: p, detail })?;
        checks.extend(hex.checks(p, params));
        let mut measures = Vec::new();
        if let Ok(s) = &hex.seams {
            measures.push((format!("pants{p}_seams_snapped"), s.snapped as f64, format!("seam crossings AT a mesh vertex (within {:e} of the chord relative to the face size, or exactly on it); {} seam segments run along mesh edges; {} vertices merged by tiny-edge collapses in the hexagon meshes; {} flat faces flipped, {} on the boundary removed ({} left)", params.seam_snap_tolerance, s.edge_segments, s.collapsed_vertices, s.flipped_edges, s.flat_faces_removed, s.flat_faces_left)));
            measures.push((format!("pants{p}_seams_resolved"), s.resolved as f64, format!("seam crossings re-solved in one face layout (a run of segments shorter than 1e-3 of their faces together, in the layout of its shortest segment's face; others in that of their shorter adjacent segment); largest move {:.3e} (hyperbolic), shortest seam segment {:.3e}", s.max_resolve_shift, s.min_segment)));
            measures.push((format!("pants{p}_seams_max_snap_fraction"), s.max_snap_fraction, "largest distance to its chord of a vertex taken as ON a seam, relative to its face's Klein size".to_string()));
        }
        Ok(PantsPart { checks, measures, pants: Pants { boundaries, faces: cut.pants_faces[p].clone(), area, triangles: tris, positions: pos, face_lengths: fl, hexagons: hex } })
    };
    let parts: Vec<Result<PantsPart, PantsError>> = {
        use rayon::prelude::*;
        (0..cut.pants_faces.len()).into_par_iter().map(one_pants).collect()
    };
    let hex_secs = t2.elapsed().as_secs_f64();
    let mut pants_out: Vec<Pants> = Vec::new();
    let mut total_area = 0.0;
    for part in parts {
        let part = part?;
        for c in part.checks {
            report.push_check(c);
        }
        for (name, value, detail) in part.measures {
            report.measure(&name, value, detail);
        }
        total_area += part.pants.area;
        pants_out.push(part.pants);
    }
    // `hexagons`: the parallel part (each pants' mesh, topology and area checks, hexagons,
    // seams, hexagon meshes and their checks); `pants_checks`: the rest
    report.time("hexagons", hex_secs);
    report.time("pants_checks", t2.elapsed().as_secs_f64() - hex_secs);
    let chi = mesh.euler_characteristic() as f64;
    report.push_check(
        Check::at_most("total_area", (total_area - (-2.0 * PI * chi)).abs(), area_tol, format!("sum of pants areas {total_area:.15} vs -2 pi chi = {:.15}", -2.0 * PI * chi))
            .because("the pants tile the surface: total area -2 pi chi (Gauss-Bonnet); flow curvature residual per vertex"),
    );
    // gluing graph
    let mut curves: Vec<CuttingCurve> = geos
        .iter()
        .map(|gd| CuttingCurve { word: gd.word.clone(), length: gd.length, geodesic: (*gd).clone(), glued: [(usize::MAX, 0); 2] })
        .collect();
    for (p, pa) in pants_out.iter().enumerate() {
        for (j, b) in pa.boundaries.iter().enumerate().filter(|(_, b)| !b.surface_boundary) {
            let slot = if b.side == Side::Left { 0 } else { 1 };
            curves[b.curve].glued[slot] = (p, j);
        }
    }
    let unglued = curves.iter().filter(|c| c.glued.iter().any(|x| x.0 == usize::MAX)).count();
    report.push_check(
        Check::at_most("gluing", unglued as f64, 0.0, format!("{unglued} curves without a pants on both sides"))
            .because("every cutting curve bounds a pants on each side: an integer count"),
    );
    report.time("total", t0.elapsed().as_secs_f64());
    let refined = RefinedMesh {
        triangles: cut.refined_triangles.clone(),
        positions: cut.positions.clone(),
        face_lengths: cut.face_lengths.clone(),
        face_origin: cut.face_origin.clone(),
        face_pants: cut.face_pants.clone(),
        n_vertices: cut.n_refined_vertices,
    };
    let result = PantsDecomposition { genus: g, boundary_lengths, curves, pants: pants_out, refined, report };
    result.report.clone().gate(result, params.policy).map_err(PantsError::CheckFailed)
}

/// The traced geodesic as plain data for `verify::pants::closed_polyline` (per segment: the
/// face's corner ids and hyperbolic lengths `lengths` per original edge, entry and exit
/// points as side fractions).
pub fn polyline_segments(mesh: &HalfEdgeMesh, lengths: &[f64], gd: &TracedGeodesic) -> Vec<verify::pants::PolylineSegment> {
    gd.segments
        .iter()
        .map(|s| {
            let f = s.face.idx();
            let es = mesh.face_edges(s.face);
            let corners = mesh.face_vertices(s.face).map(|v| v.0);
            let ke = s.entry.idx() - 3 * f;
            let kx = s.exit.idx() - 3 * f;
            verify::pants::PolylineSegment {
                corners,
                lengths: [lengths[es[1].idx()], lengths[es[2].idx()], lengths[es[0].idx()]],
                entry: verify::pants::SidePoint { from: ke, to: (ke + 1) % 3, s: s.entry_s },
                exit: verify::pants::SidePoint { from: kx, to: (kx + 1) % 3, s: s.exit_s },
            }
        })
        .collect()
}

/// Deck transformations (in the chart frame of [`Charts`]) of closed vertex loops of its mesh (cyclic vertex
/// sequences, consecutive vertices joined by edges), each conjugated by one shortest edge path
/// (breadth first, deterministic) from the generators' root to the loop's first vertex: loops
/// with a common first vertex keep their group relations, so words in them name the same free
/// homotopy classes as on the mesh they came from.
pub fn vertex_loop_holonomies(u: &Uniformization, loops: &[Vec<u32>]) -> Result<Vec<Mobius>, PantsError> {
    let (Some(layout), Some(group)) = (&u.layout, &u.group) else {
        return Err(PantsError::NoLayout);
    };
    let charts = Charts::new(layout, group)?;
    let mesh = &layout.mesh;
    let n = mesh.n_vertices();
    let step = |a: u32, b: u32| -> Option<HalfedgeId> {
        mesh.outgoing(crate::VertexId(a)).find(|&h| mesh.head(h).0 == b)
    };
    let root = layout.generators.root;
    let mut out = Vec::with_capacity(loops.len());
    for (i, lp) in loops.iter().enumerate() {
        let bad = |d: String| PantsError::Unsupported(format!("loop {i}: {d}"));
        let Some(&base) = lp.first() else { return Err(bad("empty".into())) };
        if lp.iter().any(|&v| v as usize >= n) {
            return Err(bad(format!("a vertex is out of range (the mesh has {n})")));
        }
        // BFS path root -> base
        let mut prev = vec![u32::MAX; n];
        prev[root.idx()] = root.0;
        let mut q = VecDeque::from([root.0]);
        while let Some(v) = q.pop_front() {
            if v == base {
                break;
            }
            for h in mesh.outgoing(crate::VertexId(v)) {
                let w = mesh.head(h).0;
                if prev[w as usize] == u32::MAX {
                    prev[w as usize] = v;
                    q.push_back(w);
                }
            }
        }
        if prev[base as usize] == u32::MAX {
            return Err(bad(format!("vertex {base} is not reachable from the root")));
        }
        let mut path = vec![base];
        while *path.last().unwrap_or(&root.0) != root.0 {
            let v = *path.last().unwrap_or(&root.0);
            path.push(prev[v as usize]);
        }
        path.reverse();
        let mut verts: Vec<u32> = path.clone();
        verts.extend(lp.iter().skip(1).copied());
        verts.push(base);
        verts.extend(path.iter().rev().skip(1).copied());
        let mut hs = Vec::with_capacity(verts.len());
        for w in verts.windows(2) {
            hs.push(step(w[0], w[1]).ok_or_else(|| bad(format!("vertices {} and {} are not joined by an edge", w[0], w[1])))?);
        }
        let m = if hs.is_empty() {
            Mobius::IDENTITY
        } else {
            charts.loop_holonomy(&hs).ok_or_else(|| bad("not a closed loop at the root".into()))?
        };
        out.push(m);
    }
    Ok(out)
}

fn verify_value(v: f64, problem: &Option<String>) -> f64 {
    if problem.is_some() || !v.is_finite() {
        f64::MAX
    } else {
        v
    }
}

/// Relative tolerance under which a candidate class of the length of a boundary loop is taken
/// for that boundary (peripheral) and dropped: the boundary classes' own translation lengths
/// agree with the boundary lengths to 1e-8 (`boundary_holonomy_length`), and a non-peripheral
/// class of exactly a boundary's length would need a symmetric metric.
pub const PERIPHERAL_TOLERANCE: f64 = 1e-6;

/// Residual `min ‖M ∓ I‖_F`.
pub(crate) fn identity_residual(m: &Mobius) -> f64 {
    matrix_distance(m, &Mobius::IDENTITY)
}

/// The vertices of the closed polygon `p` from index `from` to index `to` (both included),
/// going forward round the ring: one of the two pieces a chord `from → to` cuts it into
/// (shared by the face splits along cutting geodesics here and along seams in
/// [`super::seams`]).
pub(super) fn ring_arc<T: Copy>(p: &[T], from: usize, to: usize) -> Vec<T> {
    let mut out = vec![p[from]];
    let mut i = from;
    while i != to {
        i = (i + 1) % p.len();
        out.push(p[i]);
    }
    out
}
