//! Deck transformations (genus 1) and Fuchsian groups (genus ≥ 2) of an isometric layout
//! of the fundamental domain (dissertation §3.1 "Fuchs Group Generators", §4.3.3).
//!
//! Input: a [`Layout`] of the surface cut open along its tree–cotree cut graph. Every cut
//! edge has two embedded copies on the boundary of the domain; the orientation-preserving
//! isometry of the model plane mapping one copy onto the other is a *side pairing*.
//! Consecutive cut edges through a vertex of cut-degree 2 share their side pairing, so the
//! pairings are computed per *branch* of the cut graph (a maximal path between cut-graph
//! vertices of degree ≠ 2; the two boundary segments of the domain it produces are paired by
//! one map).
//!
//! The deck transformation of a closed edge loop `γ` based at the tree root is the product of
//! the pairings crossed by `γ` pushed off to its left: walking the faces to the left of `γ`
//! (starting and ending at a fixed base face at the root), every crossing of a cut edge from
//! side A to side B multiplies the running map on the right by `M⁻¹`, from B to A by `M`
//! (see [`loop_deck_transformation`]). The map `γ ↦ D_γ` is a homomorphism
//! `π₁(S, root) → Isom⁺` (`D_{γδ} = D_γ D_δ`) and `D_γ` maps the start lift of the base face
//! onto its end lift. The `2g` generators are the transformations of the `2g` tree–cotree loops
//! ([`crate::topology::tree_cotree::Generators::genus_loops`]).
//!
//! **Relation.** Walking the boundary of the domain counter-clockwise from a copy of the root
//! traverses every generator edge `e_k` twice (once each way); recording `+(k+1)` when `e_k`
//! is traversed along its loop's direction and `−(k+1)` otherwise gives the boundary word
//! `w`. As a closed walk in the cut graph it is the product `Π γ_{w_i}` of the loops, and it
//! bounds the domain, so it is the defining relator of `π₁(S)` for this cut (for a cut with
//! one vertex of degree 4g it is the classical `a₁ b₁ a₁⁻¹ b₁⁻¹ ⋯` up to relabelling). The
//! group check is `‖Π_i D_{w_i} ∓ I‖_F` over the generators normalised to `det = 1`
//! (reported as `relation_residual`, the product evaluated in 256-bit, and recomputed in f64
//! by `verify::fuchsian::word_residual`), with its first-order sensitivity
//! `relation_condition` (see [`DeckGroup::relation_condition`]). The word is cyclic: every
//! rotation is a relator (its conjugate by the deck transformation of a corner, i.e. the
//! relation read from another copy of the root), and the residual is checked at the rotation
//! and frame with the smallest condition (the condition grows like `e^{2R}`, `R` the distance
//! from the frame origin to the corners).
//!
//! **Precision (H²).** The pairings of sides far from the root have entries up to
//! `~1/(1 − |z|)` (10⁶ for a genus-3 domain) while the generators, their products, are
//! small: pairings are built ([`disk_two_point_hp`]) and multiplied in [`HP_BITS`]-bit
//! arithmetic, from the layout's placement-frame coordinates when it has them
//! ([`Layout::placed_coords`], moved into the root frame by `placed_frame`), and only the
//! generators are rounded to f64. Boundary classes (surfaces with boundary) are normalised to
//! SU(1,1) and classified in 256-bit ([`hp_su11`]) and their length check is gated on their
//! double-double rounding: a long boundary's class has entries ≥ cosh(L/2), whose f64
//! rounding moves the determinant by ε·E².
//!
//! Maps are [`crate::hyperbolic::Mobius`] (PSL(2, C), det 1): disk automorphisms for H²
//! (curvature −1, Poincaré disk), stored exactly in SU(1,1) form `[[α, β], [β̄, ᾱ]]`
//! ([`su11_projection`]) so that the certified classification [`Mobius::classify`] decides
//! `|tr| > 2` exactly; rigid motions `z ↦ e^{iφ}z + t` (`c = 0`) for E².
// Negated comparisons (`!(x > 0.0)`) are deliberate: they also reject NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
use super::layout::Layout;
use crate::hyperbolic::cosine_law::Geometry;
pub use crate::hyperbolic::{Mobius, MobiusKind, C64};
use crate::hyperbolic::FixedPoints;
use crate::report::Report;
use crate::{EdgeId, HalfedgeId, VertexId};
use thiserror::Error;

mod hp;
mod walks;
pub use hp::*;
pub use walks::{loop_deck_transformation, loop_deck_transformation_from, loop_deck_transformation_from_hp, loop_deck_transformation_hp};
use walks::{branches, loop_crossings, loop_transformation};

/// `[re, im]` to a complex number.
pub fn to_c(p: [f64; 2]) -> C64 {
    C64::new(p[0], p[1])
}

/// A complex number to `[re, im]`.
pub fn from_c(z: C64) -> [f64; 2] {
    [z.re, z.im]
}

/// Apply `m` to `[re, im]`.
pub fn apply2(m: &Mobius, z: [f64; 2]) -> [f64; 2] {
    from_c(m.apply_c64(to_c(z)))
}

/// The entries `a, b, c, d` as `[[re, im]; 4]` (the format of `verify::fuchsian::Mobius`).
pub fn to_pairs(m: &Mobius) -> [[f64; 2]; 4] {
    let e = m.entries();
    [from_c(e[0]), from_c(e[1]), from_c(e[2]), from_c(e[3])]
}

/// `min(‖M − I‖_F, ‖M + I‖_F)` of the stored (det ≈ 1) matrix.
pub fn distance_to_identity(m: &Mobius) -> f64 {
    let [a, b, c, d] = m.entries();
    let fro = |s: f64| {
        ((a - C64::real(s)).norm_sqr() + b.norm_sqr() + c.norm_sqr() + (d - C64::real(s)).norm_sqr()).sqrt()
    };
    fro(1.0).min(fro(-1.0))
}

/// A matrix `[[α, β], [β̄, ᾱ]]/√(|α|² − |β|²)` stored exactly in SU(1,1) form (the
/// certified classification of [`Mobius::classify`] then takes its exact disk-automorphism
/// path), with `α = (a + d̄)/2`, `β = (b + c̄)/2` from an approximate disk automorphism
/// (`d ≈ ±ā`, `c ≈ ±b̄`; the sign is fixed first). `None` unless `|α| > |β|`.
pub fn su11_projection(m: &Mobius) -> Option<Mobius> {
    let [mut a, mut b, mut c, mut d] = m.entries();
    if (d + a.conj()).abs() < (d - a.conj()).abs() {
        // stored as −[[α, β], [β̄, ᾱ]] with the roles of the signs swapped: use −M
        a = -a;
        b = -b;
        c = -c;
        d = -d;
    }
    let al = (a + d.conj()).scale(0.5);
    let be = (b + c.conj()).scale(0.5);
    let q = al.norm_sqr() - be.norm_sqr();
    if !(q > 0.0 && q.is_finite()) {
        return None;
    }
    let k = 1.0 / q.sqrt();
    let (al, be) = (al.scale(k), be.scale(k));
    Some(Mobius::from_normalized_unchecked(al, be, be.conj(), al.conj()))
}

/// The orientation-preserving isometry of the Poincaré disk mapping `p ↦ p2` and the
/// geodesic direction towards `q` onto the direction towards `q2` (exactly `q ↦ q2` when
/// `d(p, q) = d(p2, q2)`): `T_{p2}⁻¹ ∘ R_φ ∘ T_p` with `T_p(z) = (z − p)/(1 − p̄ z)`, in
/// exact SU(1,1) form. `None` when a point is not inside the disk or `q = p`.
pub fn disk_two_point(p: C64, q: C64, p2: C64, q2: C64) -> Option<Mobius> {
    let t1 = Mobius::disk_automorphism(0.0, p).ok()?;
    let t2 = Mobius::disk_automorphism(0.0, p2).ok()?;
    let u1 = t1.apply_c64(q);
    let u2 = t2.apply_c64(q2);
    if u1.is_zero() || u2.is_zero() || !u1.is_finite() || !u2.is_finite() {
        return None;
    }
    let r = Mobius::disk_automorphism(u2.arg() - u1.arg(), C64::ZERO).ok()?;
    su11_projection(&t2.inverse().compose(&r).compose(&t1))
}

/// A hyperbolic deck generator from its normalised 256-bit SU(1,1) matrix `h` (see
/// [`hp_su11`]): the trace `2 Re α` and the translation length `2 acosh(|tr|/2)` from the
/// 256-bit entries, the certified type and the axis of the f64 rounding `map`.
fn analyse_hp(k: usize, h: &HpMatrix, map: Mobius) -> DeckGenerator {
    let tr = rug::Float::with_val(HP_BITS, h[0].real() * 2u32);
    let t = tr.to_f64();
    let half = rug::Float::with_val(HP_BITS, tr.abs_ref()) / 2u32;
    let len = if half > 1 { rug::Float::with_val(HP_BITS, half.acosh_ref()).to_f64() * 2.0 } else { 0.0 };
    let kind = map.classify().kind;
    DeckGenerator {
        loop_index: k,
        map,
        trace: t,
        trace_imag: 0.0,
        kind,
        translation_length: if kind == MobiusKind::Hyperbolic { len } else { 0.0 },
        translation: [0.0, 0.0],
        rotation: 0.0,
        axis: axis(&map),
    }
}

/// The rigid motion of the plane mapping `p ↦ p2` and the direction of `q − p` onto that of
/// `q2 − p2` (`z ↦ p2 + e^{iφ}(z − p)`). `None` when `q = p`.
pub fn plane_two_point(p: C64, q: C64, p2: C64, q2: C64) -> Option<Mobius> {
    let r = (q2 - p2) / (q - p);
    if !r.is_finite() || r.is_zero() {
        return None;
    }
    let rot = r.unit();
    rigid(rot, p2 - rot * p)
}

/// The rigid motion `z ↦ rot·z + t` (normalised to det 1).
pub fn rigid(rot: C64, t: C64) -> Option<Mobius> {
    Mobius::new(rot, t, C64::ZERO, C64::ONE).ok()
}

/// `(rotation e^{iφ}, translation t)` of a plane map `z ↦ (az + b)/d` (`c ≈ 0`).
pub fn rigid_parts(m: &Mobius) -> (C64, C64) {
    (m.a() / m.d(), m.b() / m.d())
}

/// The axis of a hyperbolic map: the hyperbolic line from the repelling to the attracting
/// fixed point (both on the unit circle for a disk automorphism).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Axis {
    /// `lim M⁻ⁿ(z)`.
    pub repelling: [f64; 2],
    /// `lim Mⁿ(z)`.
    pub attracting: [f64; 2],
}

/// The axis of `m` (see [`Axis`]); `None` unless `m` is (certified) hyperbolic with two finite
/// fixed points.
pub fn axis(m: &Mobius) -> Option<Axis> {
    if m.classify().kind != MobiusKind::Hyperbolic {
        return None;
    }
    match m.fixed_points() {
        FixedPoints::Two(crate::hyperbolic::Point::Finite(a), crate::hyperbolic::Point::Finite(r)) => {
            Some(Axis { repelling: from_c(r), attracting: from_c(a) })
        }
        _ => None,
    }
}

/// Translation length `2·acosh(|tr|/2)` (curvature −1) of a certified hyperbolic map, 0
/// otherwise.
pub fn translation_length(m: &Mobius) -> f64 {
    m.translation_length().unwrap_or(0.0)
}

/// Errors of [`deck_group`].
#[derive(Debug, Error, Clone, PartialEq)]
pub enum FuchsianError {
    /// A check of the result failed: the full report and the result (see
    /// [`crate::report`] for the policy; `CheckPolicy::Lenient` returns `Ok` instead).
    #[error(transparent)]
    CheckFailed(Box<crate::report::CheckFailure>),
    /// The layout geometry has no deck group of this kind.
    #[error("{0}")]
    Unsupported(String),
    /// The layout is inconsistent with its own data (a bug or a hand-edited layout).
    #[error("layout is inconsistent: {0}")]
    Inconsistent(String),
    /// Two copies of a cut-graph vertex coincide, so a side pairing is undetermined.
    #[error("branch {branch} of the cut graph: {detail}; its side pairing is undetermined")]
    DegeneratePairing {
        /// The branch.
        branch: usize,
        /// Which step failed (coincident copies, the two-point map, its rounding to f64).
        detail: String,
    },
}

/// Parameters of [`deck_group`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FuchsianParams {
    /// Tolerance of the layout-consistency check (largest distance between a cut-vertex copy
    /// mapped by its side pairing and its twin copy; hyperbolic distance in H², Euclidean in
    /// E², where it is multiplied by the layout's bounding-box diagonal when that exceeds 1,
    /// a flat metric having no intrinsic scale). Default 1e-9.
    pub consistency_tolerance: f64,
    /// Tolerance of the relation residual `‖Π D_{w_i} ∓ I‖_F` (dimensionless); the check uses
    /// `max(relation_tolerance, relation_condition · 1e-14 · √V)` (see
    /// [`RELATION_BACKWARD_PER_SQRT_VERTEX`]: the metric itself is flat only to the rounding
    /// of each vertex's angle sum).
    pub relation_tolerance: f64,
    /// E² only: tolerance on the rotation angle (radians) of the deck transformations, which
    /// must be translations for a flat torus.
    pub rotation_tolerance: f64,
    /// What a failed check does (see [`crate::report`]).
    pub policy: crate::report::CheckPolicy,
}

impl Default for FuchsianParams {
    fn default() -> Self {
        FuchsianParams {
            consistency_tolerance: 1e-9,
            relation_tolerance: 1e-9,
            rotation_tolerance: 1e-8,
            policy: crate::report::CheckPolicy::Gate,
        }
    }
}

/// One branch of the cut graph and the isometry pairing its two boundary segments.
#[derive(Debug, Clone, PartialEq)]
pub struct SidePairing {
    /// Original interior half-edges along the branch, head to tail. Side A of the branch is
    /// the side of their faces (on their left), side B the side of their twins.
    pub path: Vec<HalfedgeId>,
    /// Sliced-mesh vertex copies on side A of the path's `path.len() + 1` vertices.
    pub side_a: Vec<VertexId>,
    /// Sliced-mesh vertex copies on side B of the same vertices.
    pub side_b: Vec<VertexId>,
    /// The isometry mapping every side-A copy onto its side-B copy (det 1 in H²; `c = 0`,
    /// `d = 1` in E²).
    pub map: Mobius,
}

/// A deck transformation / Fuchsian generator: the transformation of one tree–cotree loop.
#[derive(Debug, Clone, PartialEq)]
pub struct DeckGenerator {
    /// Index of the loop in `layout.generators.genus_loops`.
    pub loop_index: usize,
    /// The transformation (H²: normalised to `det = 1`; E²: `z ↦ e^{iφ}z + t`, `d = 1`).
    pub map: Mobius,
    /// Real part of the trace of the map normalised to `det = 1` (H²: `±2cosh(L/2)`).
    pub trace: f64,
    /// Imaginary part of that trace (0 up to rounding for a disk automorphism).
    pub trace_imag: f64,
    /// H²: certified type ([`Mobius::classify`] of the exact SU(1,1) representative; must be
    /// [`MobiusKind::Hyperbolic`]).
    /// E²: [`MobiusKind::Parabolic`] (a translation) when `|rotation|` is within
    /// [`FuchsianParams::rotation_tolerance`], [`MobiusKind::Elliptic`] otherwise (a
    /// tolerance decision: rounding leaves the rotation of a flat torus at ~1e-16).
    pub kind: MobiusKind,
    /// H²: the translation length `2·acosh(|tr|/2)` (length of the closed geodesic in the
    /// free homotopy class of the loop). E²: `|t|`.
    pub translation_length: f64,
    /// E²: the translation vector `t`; H²: `[0, 0]`.
    pub translation: [f64; 2],
    /// E²: the rotation angle φ (0 up to rounding on a flat torus); H²: 0.
    pub rotation: f64,
    /// H²: the axis (a lift of the closed geodesic); E²: `None`.
    pub axis: Option<Axis>,
}

/// The deck group of a layout: side pairings, the `2g` generators, the relation and (genus 1)
/// the conformal modulus.
#[derive(Debug, Clone, PartialEq)]
pub struct DeckGroup {
    /// The background geometry.
    pub geometry: Geometry,
    /// Genus of the surface.
    pub genus: usize,
    /// One side pairing per branch of the cut graph.
    pub pairings: Vec<SidePairing>,
    /// One generator per tree–cotree loop (`2g` of them).
    pub generators: Vec<DeckGenerator>,
    /// The boundary word of the domain (letters `±(k+1)` for generator `k`; empty unless
    /// the surface is closed with genus ≥ 1), cyclically rotated to start at the corner (root
    /// copy) where the relation is best conditioned (see [`DeckGroup::relation_residual`]).
    pub relation_word: Vec<i32>,
    /// `‖Π D_{w_i} ∓ I‖_F` over the relation word (0 for genus 0), the product of the f64
    /// generator matrices evaluated in [`HP_BITS`]-bit arithmetic, in the frame (root frame, or
    /// for an H² layout placed from a central face the placement frame) where the product has
    /// the smaller [`DeckGroup::relation_condition`]. An absolute measure: it
    /// does not account for the sensitivity of the product (see
    /// [`DeckGroup::relation_condition`]).
    pub relation_residual: f64,
    /// First-order sensitivity of the relation product to relative perturbations of the
    /// generators: `Σ_i ‖D_{w_1}⋯D_{w_{i−1}}‖_F ‖D_{w_i}‖_F ‖D_{w_{i+1}}⋯D_{w_n}‖_F` (0 for
    /// genus 0). `relation_residual / relation_condition` is the relative backward error of
    /// the generators. The prefix products are the deck transformations of the domain's
    /// corners, so this grows like `e^{diam}` of the fundamental domain (≈ 10⁵ for the
    /// built-in genus-3 surface, ≈ 10² for eight.off).
    pub relation_condition: f64,
    /// Largest mismatch of a cut-vertex copy under its side pairing (see
    /// [`FuchsianParams::consistency_tolerance`]).
    pub layout_consistency: f64,
    /// Genus 1 (E²): `τ = ω₂/ω₁` of the lattice of deck translations, reduced to the modular
    /// fundamental domain `|Re τ| ≤ ½`, `|τ| ≥ 1`, `Im τ > 0`, as `[re, im]`.
    pub tau: Option<[f64; 2]>,
    /// Genus 1: the unreduced ratio `t₂/t₁` of the two generators' translations (`t₁/t₂`
    /// when that one has positive imaginary part).
    pub tau_unreduced: Option<[f64; 2]>,
    /// H² with boundary: one generator per boundary loop of the surface
    /// (`loop_index` into `layout.generators.boundary_loops`), the transformation of the
    /// based loop [`DeckGroup::boundary_lassos`]`[j]`. With the `2g` genus generators they
    /// generate the deck group, a free group of rank `2g + b − 1` (one relation among the
    /// `2g + b` loops: the boundary of the fundamental domain). The boundary is a geodesic, so
    /// each is hyperbolic with translation length = the boundary's length (checked:
    /// `boundary_holonomy_length`). Empty for closed surfaces and for E²/S².
    pub boundary_generators: Vec<DeckGenerator>,
    /// The based boundary loops: the tree path from the root to the boundary vertex nearest
    /// to it, the boundary loop (surface on its left) from there, and the path back.
    pub boundary_lassos: Vec<Vec<HalfedgeId>>,
    /// Length of each boundary loop in the layout's metric (sum of its edge lengths).
    pub boundary_lengths: Vec<f64>,
    /// H²: the side pairings (same order as `pairings`, root frame) in [`HP_BITS`]-bit
    /// precision, det 1, before rounding: products along long walks (charts of traced
    /// geodesics) cancel their large entries without the rounding of the f64 `map`s
    /// (a chart closure of 2.7e-4 on face.off with 4 slits from f64 pairings). Empty for E²/S².
    pub pairings_hp: Vec<HpMatrix>,
}

impl DeckGroup {
    /// The genus generators followed by the boundary generators (the letters `±(k+1)` of the
    /// words of [`crate::registration`] index this list).
    pub fn all_generators(&self) -> Vec<Mobius> {
        self.generators.iter().chain(&self.boundary_generators).map(|g| g.map).collect()
    }
}

/// Reduce `τ` (Im τ > 0) to the modular fundamental domain by `τ ↦ τ + n` and `τ ↦ −1/τ`
/// (at most 200 steps). Boundary representatives: `Re τ ∈ [−½, ½)`, and `Re τ ≤ 0` on
/// `|τ| = 1`.
fn reduce_modular(mut t: C64) -> C64 {
    for _ in 0..200 {
        let n = (t.re + 0.5).floor();
        t.re -= n;
        if t.norm_sqr() < 1.0 {
            t = -t.inv();
        } else {
            break;
        }
    }
    if t.norm_sqr() == 1.0 && t.re > 0.0 {
        t = -t.conj();
    }
    t
}

/// Deck group of a layout (dissertation §3.1 "Fuchs Group Generators"): the side pairings
/// `α` with `α(φ(a)) = φ(a⁻¹)` for every pair of boundary segments of the fundamental domain,
/// the `2g` generators (one per tree–cotree loop, products of pairings, see the module doc),
/// the surface relation, and for genus 1 the modulus `τ`.
///
/// * E² (flat torus): pairings are rigid motions; generators must be translations
///   (rotation ≤ [`FuchsianParams::rotation_tolerance`]); `τ = t₂/t₁` reduced modulo
///   SL(2, ℤ).
/// * H² (genus ≥ 2): pairings are disk automorphisms (SU(1,1), det 1); each generator's trace,
///   certified type ([`Mobius::classify`]: must be hyperbolic, `|tr| > 2`), translation
///   length `2·acosh(|tr|/2)` and axis.
/// * S² / genus 0: the group is trivial (empty generators, residual 0).
///
/// Report checks: `layout_consistency` (every cut-vertex copy maps onto its twin, via
/// `verify::fuchsian::layout_consistency`), `fuchsian_relation_residual` (via
/// `verify::fuchsian::word_residual`; this module's 256-bit product and the condition are
/// measurements), `relation_word_balanced` (`verify::relation`, each letter once each way),
/// H² `fuchsian_generators_hyperbolic` (verify, exact; this module's own certified
/// classification is a measurement) and `fuchsian_disk_automorphism`; E² `deck_rotation`.
pub fn deck_group(layout: &Layout, params: &FuchsianParams) -> Result<(DeckGroup, Report), FuchsianError> {
    let mesh = &layout.mesh;
    let sl = &layout.sliced;
    let g = layout.geometry;
    let genus = layout.generators.genus_loops.len() / 2;
    let mut report = Report::new("deck_group");
    let ne = mesh.n_edges();
    if sl.mesh.n_faces() != mesh.n_faces() || layout.lengths.len() != ne {
        return Err(FuchsianError::Inconsistent("sliced mesh and original mesh differ in face or edge count".into()));
    }
    if g == Geometry::Spherical {
        if genus > 0 {
            return Err(FuchsianError::Unsupported(format!("a spherical metric on a genus-{genus} surface has no deck group")));
        }
        report.note("genus 0: the surface is its own universal cover, the deck group is trivial");
        return Ok((
            DeckGroup {
                geometry: g,
                genus,
                pairings: vec![],
                generators: vec![],
                relation_word: vec![],
                relation_residual: 0.0,
                relation_condition: 0.0,
                layout_consistency: 0.0,
                tau: None,
                tau_unreduced: None,
                boundary_generators: vec![],
                boundary_lassos: vec![],
                boundary_lengths: vec![],
                pairings_hp: vec![],
            },
            report,
        ));
    }
    let pos = |v: VertexId| -> Option<C64> { layout.coords.get(v.idx()).map(|&p| to_c(p)) };
    let mut opened = vec![false; ne];
    for s in &sl.cut_sides {
        let e = mesh.edge(s[0]);
        if e.idx() >= ne {
            return Err(FuchsianError::Inconsistent(format!("cut side {} is not an edge", s[0])));
        }
        opened[e.idx()] = true;
    }
    let br = branches(mesh, &opened);
    let dist = |p: C64, q: C64| -> f64 {
        match g {
            Geometry::Hyperbolic => super::layout::disk_distance(p, q),
            _ => (p - q).abs(),
        }
    };
    // side pairings
    let mut pairings = Vec::with_capacity(br.paths.len());
    // H²: the pairings in HP_BITS-bit precision (their entries reach ~1/(1 − |z|) of the
    // domain's far points; see `disk_two_point_hp`)
    let mut hp_pairings: Vec<HpMatrix> = Vec::new();
    let mut placed_worst = 0.0f64;
    // H² placed from a central face: every pairing in the placement frame (rounded to f64) and
    // the cut-vertex copies there, for verify's independent f64 consistency check
    let mut placed_maps: Vec<Option<Mobius>> = Vec::new();
    let mut placed_maps_dd: Vec<Option<[[[f64; 2]; 4]; 2]>> = Vec::new();
    let mut placed_copies: Vec<(usize, [f64; 2], [f64; 2])> = Vec::new();
    // the normalising move of an H² layout placed from a central face, `T` and `T⁻¹`
    let frame = match (g, layout.placed_frame) {
        (Geometry::Hyperbolic, Some((p, rot))) if layout.placed_coords.len() == layout.coords.len() => {
            Some(hp_frame(to_c(p), to_c(rot)).ok_or_else(|| FuchsianError::Inconsistent("bad layout frame".into()))?)
        }
        _ => None,
    };
    for (bi, path) in br.paths.iter().enumerate() {
        let mut side_a = Vec::with_capacity(path.len() + 1);
        let mut side_b = Vec::with_capacity(path.len() + 1);
        for (j, &h) in path.iter().enumerate() {
            let t = mesh.twin(h);
            if j == 0 {
                side_a.push(sl.mesh.tail(h));
                side_b.push(sl.mesh.head(t));
            }
            side_a.push(sl.mesh.head(h));
            side_b.push(sl.mesh.tail(t));
        }
        let pa: Option<Vec<C64>> = side_a.iter().map(|&v| pos(v)).collect();
        let pb: Option<Vec<C64>> = side_b.iter().map(|&v| pos(v)).collect();
        let (Some(pa), Some(pb)) = (pa, pb) else {
            return Err(FuchsianError::Inconsistent(format!("branch {bi} references a vertex without coordinates")));
        };
        // longest baseline from the first copy
        let (mut jm, mut dm) = (0usize, 0.0f64);
        for j in 1..pa.len() {
            let dj = dist(pa[0], pa[j]);
            if dj > dm {
                dm = dj;
                jm = j;
            }
        }
        if !(dm > 0.0) || dist(pb[0], pb[jm]) == 0.0 {
            return Err(FuchsianError::DegeneratePairing { branch: bi, detail: format!("coincident endpoint copies (baseline {dm:e})") });
        }
        let map = match g {
            Geometry::Hyperbolic => {
                let h = match &frame {
                    // from the accurate placed coordinates, moved into the root frame
                    Some((t, ti)) => {
                        let q = |v: VertexId| layout.placed_coords.get(v.idx()).map(|&z| to_c(z));
                        let (a0, a1, b0, b1) = (q(side_a[0]), q(side_a[jm]), q(side_b[0]), q(side_b[jm]));
                        let (Some(a0), Some(a1), Some(b0), Some(b1)) = (a0, a1, b0, b1) else {
                            return Err(FuchsianError::Inconsistent(format!("branch {bi} references a vertex without placed coordinates")));
                        };
                        disk_two_point_hp(a0, a1, b0, b1).map(|m| {
                            // consistency in the placement frame, where the layout is accurate
                            for (&va, &vb) in side_a.iter().zip(&side_b) {
                                if let (Some(za), Some(zb)) = (q(va), q(vb)) {
                                    placed_worst = placed_worst.max(hp_disk_mismatch(&m, za, zb));
                                    placed_copies.push((bi, from_c(za), from_c(zb)));
                                }
                            }
                            placed_maps.push(hp_round(&m).and_then(|m| su11_projection(&m)));
                            placed_maps_dd.push(hp_round_dd(&m));
                            hp_mul(&hp_mul(t, &m), ti)
                        })
                    }
                    None => disk_two_point_hp(pa[0], pa[jm], pb[0], pb[jm]),
                }
                .ok_or_else(|| FuchsianError::DegeneratePairing { branch: bi, detail: "the two-point map of its end copies is undetermined".into() })?;
                let m = hp_round(&h).and_then(|m| su11_projection(&m));
                if m.is_none() {
                    let big = h.iter().map(|z| z.real().to_f64().abs().max(z.imag().to_f64().abs())).fold(0.0f64, f64::max);
                    return Err(FuchsianError::DegeneratePairing {
                        branch: bi,
                        detail: format!("its {HP_BITS}-bit pairing (largest entry {big:.3e}) has no f64 SU(1,1) rounding (|a|^2 - |b|^2 = 1 cancels in f64 once the entries pass ~1e8: the pairing moves the root frame's far copies too far)"),
                    });
                }
                hp_pairings.push(h);
                m
            }
            _ => plane_two_point(pa[0], pa[jm], pb[0], pb[jm]),
        }
        .ok_or_else(|| FuchsianError::DegeneratePairing { branch: bi, detail: "the two-point map of its end copies is undetermined".into() })?;
        pairings.push(SidePairing { path: path.clone(), side_a, side_b, map });
    }
    // layout consistency (verify)
    let maps: Vec<[[f64; 2]; 4]> = pairings.iter().map(|p| to_pairs(&p.map)).collect();
    let mut copies = Vec::new();
    let mut own_worst = 0.0f64;
    for (bi, p) in pairings.iter().enumerate() {
        for (a, b) in p.side_a.iter().zip(&p.side_b) {
            let (Some(za), Some(zb)) = (pos(*a), pos(*b)) else { continue };
            own_worst = own_worst.max(dist(p.map.apply_c64(za), zb));
            copies.push(verify::fuchsian::CutCopy { source: from_c(za), image: from_c(zb), generator: bi, inverse: false });
        }
    }
    let transforms = match g {
        Geometry::Hyperbolic => verify::fuchsian::Transformations::Disk(&maps),
        _ => verify::fuchsian::Transformations::Plane(&maps),
    };
    // E² lengths have no intrinsic scale (a flat metric is defined up to scaling): there the
    // tolerance is relative to the extent of the layout (bounding-box diagonal, at least 1);
    // H² distances are absolute (curvature −1 fixes the unit)
    let consistency_tol = if g == Geometry::Euclidean {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for z in &layout.coords {
            for k in 0..2 {
                lo[k] = lo[k].min(z[k]);
                hi[k] = hi[k].max(z[k]);
            }
        }
        let diag = (hi[0] - lo[0]).hypot(hi[1] - lo[1]);
        params.consistency_tolerance * if diag.is_finite() { diag.max(1.0) } else { 1.0 }
    } else {
        params.consistency_tolerance
    };
    let root_frame_check = verify::fuchsian::layout_consistency(&copies, transforms, consistency_tol);
    // H² placed from a central face: verify checks the placement frame, where the domain is
    // centred. In the root frame (root at the origin, the far side of the domain within
    // 1 − |z| ≈ 10⁻⁵ of the circle) f64 points and f64 pairings with entries ~10³ resolve a
    // copy only to about ε·|entry|/(1 − |z|) ≈ 10⁻⁸ hyperbolic units, whatever the layout's
    // accuracy; that value is reported as a note.
    let placed_maps: Option<Vec<[[f64; 2]; 4]>> =
        placed_maps.iter().map(|m| m.as_ref().map(to_pairs)).collect::<Option<Vec<_>>>().filter(|m| m.len() == pairings.len());
    let placed_maps_dd: Option<Vec<[[[f64; 2]; 4]; 2]>> = placed_maps_dd.into_iter().collect::<Option<Vec<_>>>().filter(|m| m.len() == pairings.len());
    let consistency_check = match (&frame, &placed_maps, &placed_maps_dd) {
        (Some(_), Some(pm), Some(pdd)) => {
            let pc: Vec<verify::fuchsian::CutCopy> = placed_copies
                .iter()
                .map(|&(bi, a, b)| verify::fuchsian::CutCopy { source: a, image: b, generator: bi, inverse: false })
                .collect();
            // the gate: verify with the pairings in double-double, so it measures the layout,
            // not the f64 rounding of pairings whose entries reach ~1e6 on long domains (conte69
            // cut along 10 landmarks: 6.1e-9 with f64 pairings, 1.1e-10 in 256-bit); the f64
            // figure stays a measurement
            let c = verify::fuchsian::layout_consistency(&pc, verify::fuchsian::Transformations::DiskDd(pdd), consistency_tol);
            let c64 = verify::fuchsian::layout_consistency(&pc, verify::fuchsian::Transformations::Disk(pm), consistency_tol);
            report.measure(
                "layout_consistency_f64_pairings",
                c64.value,
                "verify's placement-frame consistency with the side pairings rounded to f64 (the gate uses them in double-double): the pairings' own rounding, ε·|entry|² near the circle",
            );
            report.note(format!(
                "layout consistency in the placement frame: double-double (verify) {:.3e}, f64 (verify) {:.3e}, 256-bit {placed_worst:.3e}; in the root frame (f64) {:.3e}",
                c.value,
                c64.value,
                root_frame_check.value.max(own_worst)
            ));
            c
        }
        _ => root_frame_check,
    };
    let layout_consistency = if frame.is_some() {
        placed_worst.max(if consistency_check.value.is_finite() { consistency_check.value } else { f64::MAX })
    } else if consistency_check.value.is_finite() {
        consistency_check.value.max(own_worst)
    } else {
        f64::MAX
    };
    report.push_check(consistency_check.because(
        "the frame layout places every copy to ~1e-12 (H², hyperbolic units) at 800k vertices (rounding \
         accumulated along the breadth-first chains); 1e-9 is the accuracy promised at any size; E²: times \
         the layout's extent (a flat metric has no intrinsic scale)",
    ));
    report.note(format!("{} cut edges in {} branches (side pairings)", sl.cut_sides.len(), pairings.len()));

    // generators: transformations of the tree-cotree loops
    let root = layout.generators.root;
    if root.idx() >= mesh.n_vertices() {
        return Err(FuchsianError::Inconsistent("generator root out of range".into()));
    }
    let base = mesh.vertex_halfedge(root);
    let pairing = |x: HalfedgeId| -> Option<Mobius> {
        let (b, p) = (*br.of_edge.get(mesh.edge(x).idx())?)?;
        let m = pairings.get(b as usize)?.map;
        Some(if x == p { m.inverse() } else { m })
    };
    let mut generators = Vec::with_capacity(2 * genus);
    let hp_pairing = |x: HalfedgeId| -> Option<HpMatrix> {
        let (b, p) = (*br.of_edge.get(mesh.edge(x).idx())?)?;
        let m = hp_pairings.get(b as usize)?;
        Some(if x == p { hp_inverse(m) } else { m.clone() })
    };
    let is_cut = |x: HalfedgeId| br.of_edge.get(mesh.edge(x).idx()).is_some_and(|o| o.is_some());
    for (k, lp) in layout.generators.genus_loops.iter().enumerate() {
        let d = if g == Geometry::Hyperbolic {
            // products of pairings in HP_BITS-bit arithmetic: the pairings are large
            // (entries ~1e6 for a genus-3 domain) while the generators are small, so an f64
            // product would cancel away most digits
            loop_crossings(mesh, base, lp, &is_cut).and_then(|xs| {
                let mut d = hp_identity();
                for x in xs {
                    d = hp_mul(&d, &hp_pairing(x)?);
                }
                hp_round(&d)
            })
        } else {
            loop_transformation(mesh, base, lp, &pairing)
        };
        let Some(d) = d else {
            return Err(FuchsianError::Inconsistent(format!("generator loop {k} is not a closed loop at the root")));
        };
        let Some(x) = analyse(k, d, g, params.rotation_tolerance) else {
            return Err(FuchsianError::Inconsistent(format!("generator {k} is not an isometry (singular or not a disk map)")));
        };
        generators.push(x);
    }
    // boundary classes (H² with boundary): the based boundary loops
    let mut boundary_generators = Vec::new();
    let mut boundary_lassos = Vec::new();
    let mut boundary_lengths = Vec::new();
    if g == Geometry::Hyperbolic && !layout.generators.boundary_loops.is_empty() {
        let tree = &layout.generators.tree;
        let mut boundary_dd: Vec<[[[f64; 2]; 4]; 2]> = Vec::new();
        for (j, bl) in layout.generators.boundary_loops.iter().enumerate() {
            if bl.is_empty() || bl.iter().any(|h| h.idx() >= mesh.n_halfedges()) {
                return Err(FuchsianError::Inconsistent(format!("boundary loop {j} is empty or out of range")));
            }
            // start at the boundary vertex nearest the root (shortest stem)
            let start = (0..bl.len())
                .min_by(|&a, &b| {
                    let da = tree.dist.get(mesh.tail(bl[a]).idx()).copied().unwrap_or(f64::INFINITY);
                    let db = tree.dist.get(mesh.tail(bl[b]).idx()).copied().unwrap_or(f64::INFINITY);
                    da.total_cmp(&db).then(a.cmp(&b))
                })
                .unwrap_or(0);
            let v = mesh.tail(bl[start]);
            let mut lp = tree.path_from_root(mesh, v);
            lp.extend(bl[start..].iter().chain(&bl[..start]).copied());
            lp.extend(tree.path_to_root(mesh, v));
            let d = loop_crossings(mesh, base, &lp, &is_cut).and_then(|xs| {
                let mut d = hp_identity();
                for x in xs {
                    d = hp_mul(&d, &hp_pairing(x)?);
                }
                Some(d)
            });
            let Some(d) = d else {
                return Err(FuchsianError::Inconsistent(format!("boundary loop {j} does not give a closed loop at the root")));
            };
            // normalised to SU(1,1) in 256-bit, then rounded once: a long boundary's class has
            // entries ≥ cosh(L/2) (and e^R more for an axis at distance R), and an f64
            // projection would cancel ε·E² of its determinant
            let Some((dh, dm)) = hp_su11(&d) else {
                return Err(FuchsianError::Inconsistent(format!("boundary generator {j} is not an isometry")));
            };
            let x = analyse_hp(j, &dh, dm);
            let Some(dd) = hp_round_dd(&dh) else {
                return Err(FuchsianError::Inconsistent(format!("boundary generator {j} is not finite")));
            };
            boundary_dd.push(dd);
            boundary_lengths.push(bl.iter().map(|&h| layout.lengths.get(mesh.edge(h).idx()).copied().unwrap_or(f64::NAN)).sum::<f64>());
            boundary_generators.push(x);
            boundary_lassos.push(lp);
        }
        let bm: Vec<[[f64; 2]; 4]> = boundary_generators.iter().map(|x| to_pairs(&x.map)).collect();
        // the gate on the double-double generators (the 256-bit products rounded twice): the
        // f64 ones are correctly rounded, but their determinant is then 1 ± ε·E², which the
        // check's normalisation would read as length; the f64 figure stays a measurement
        report.push_check(
            verify::pants::boundary_holonomy_lengths_dd(&boundary_dd, &boundary_lengths, BOUNDARY_HOLONOMY_TOLERANCE).because(BOUNDARY_HOLONOMY_REASON),
        );
        report.measure(
            "boundary_holonomy_length_f64",
            verify::pants::boundary_holonomy_lengths(&bm, &boundary_lengths, BOUNDARY_HOLONOMY_TOLERANCE).value,
            "the same check on the boundary generators rounded to f64 (the gate uses double-double): their rounding, ε·E² of the determinant",
        );
        report.measure(
            "boundary_generator_entry_max",
            bm.iter().flatten().map(|z| z[0].abs().max(z[1].abs())).fold(0.0f64, f64::max),
            "largest entry of a boundary generator in the root frame (at least cosh(L/2) for a boundary of length L)",
        );
        let mut hc = verify::fuchsian::generators_hyperbolic(&bm).because(
            "the class of a geodesic boundary loop of a hyperbolic surface is hyperbolic (exact decision, count must be 0)",
        );
        hc.name = "boundary_generators_hyperbolic".into();
        report.push_check(hc);
        report.note(format!(
            "{} boundary generators (based boundary loops); with the {} genus generators: a free group of rank {}",
            boundary_generators.len(),
            2 * genus,
            2 * genus + boundary_generators.len() - 1
        ));
    }
    // relation word from the domain boundary, starting at a root copy
    let closed = mesh.boundary_loops().is_empty();
    let mut relation_word = Vec::new();
    let mut relation_residual = 0.0;
    let mut relation_condition = 0.0;
    let mut relation_mats: Option<Vec<HpMatrix>> = None;
    if closed && genus >= 1 {
        let loops = sl.mesh.boundary_loops();
        let Some(bl) = loops.first() else {
            return Err(FuchsianError::Inconsistent("the fundamental domain has no boundary".into()));
        };
        let start = bl.iter().position(|&h| sl.to_original.get(sl.mesh.tail(h).idx()) == Some(&root)).unwrap_or(0);
        let gen_edge: Vec<EdgeId> = layout.generators.generator_edges.clone();
        for i in 0..bl.len() {
            let h = bl[(start + i) % bl.len()];
            let e = mesh.edge(h);
            if let Some(k) = gen_edge.iter().position(|&x| x == e) {
                let s = if mesh.edge_halfedge(e) == h { 1 } else { -1 };
                relation_word.push(s * (k as i32 + 1));
            }
        }
        report.push_check(verify::relation::word_balanced(&relation_word, 2 * genus));
        // the product of the (f64) generator matrices, evaluated in HP_BITS-bit arithmetic
        let mut mats: Vec<HpMatrix> = Vec::with_capacity(relation_word.len());
        for &l in &relation_word {
            let Some(gk) = generators.get((l.unsigned_abs() - 1) as usize).map(|x| x.map) else {
                return Err(FuchsianError::Inconsistent(format!("relation letter {l} names no generator")));
            };
            mats.push(hp_from(&if l > 0 { gk } else { gk.inverse() }));
        }
        // The boundary word is a cyclic relator: each cyclic rotation `w_k ⋯ w_n w_1 ⋯ w_{k−1}`
        // is the conjugate of the product by the deck transformation of corner k (the relation
        // read from another copy of the root). The residual depends on the frame (a defect δ at
        // distance ρ from the origin reads ~δ·e^ρ), so it is measured where the relation is
        // best conditioned: over every rotation, in the root frame and (H² placed from a
        // central face) the placement frame, the one with the smallest condition (chosen on
        // the condition, a property of the word and the generators, not on the residual).
        let conj: Option<Vec<HpMatrix>> = frame.as_ref().map(|(t, ti)| mats.iter().map(|m| hp_mul(&hp_mul(ti, m), t)).collect());
        let n_letters = mats.len();
        let rotate = |v: &[HpMatrix], k: usize| -> Vec<HpMatrix> { v[k..].iter().chain(v[..k].iter()).cloned().collect() };
        let (res_root, cond_root) = relation_product(&mats);
        let mut best = (res_root, cond_root, 0usize, false);
        let mut placed_unrotated = None;
        for k in 0..n_letters {
            if k > 0 {
                let (r, c) = relation_product(&rotate(&mats, k));
                if c < best.1 {
                    best = (r, c, k, false);
                }
            }
            if let Some(cm) = &conj {
                let (r, c) = relation_product(&rotate(cm, k));
                if k == 0 {
                    placed_unrotated = Some((r, c));
                }
                if c < best.1 {
                    best = (r, c, k, true);
                }
            }
        }
        let (res_best, cond_best, rot, placed) = best;
        relation_residual = res_best;
        relation_condition = cond_best;
        let frame_name = format!(
            "{}, word rotated by {rot} letters",
            if placed { "placement frame (central face at the origin)" } else { "root frame (tree root at the origin)" }
        );
        report.note(format!(
            "relation residual: root frame {res_root:.3e} (condition {cond_root:.3e}){}; checked: {frame_name}, {res_best:.3e} (condition {cond_best:.3e})",
            placed_unrotated.map(|(r, c)| format!(", placement frame {r:.3e} (condition {c:.3e})")).unwrap_or_default()
        ));
        relation_word.rotate_left(rot);
        if placed {
            relation_mats = conj;
        }
        // verify's independent f64 product, on the generators of the chosen frame
        let gm: Vec<[[f64; 2]; 4]> = match &relation_mats {
            Some(conj) => {
                let (t, ti) = frame.as_ref().ok_or_else(|| FuchsianError::Inconsistent("no frame".into()))?;
                let mut out = Vec::with_capacity(generators.len());
                for x in &generators {
                    let m = hp_round(&hp_mul(&hp_mul(ti, &hp_from(&x.map)), t))
                        .ok_or_else(|| FuchsianError::Inconsistent("a conjugated generator is singular".into()))?;
                    out.push(to_pairs(&m));
                }
                let _ = conj;
                out
            }
            None => generators.iter().map(|x| to_pairs(&x.map)).collect(),
        };
        // the relation of an f64 metric holds only up to its total discrete curvature: each
        // vertex is flat to the rounding of its angle sum (~1e-15, random), their sum grows
        // like √V, and the product amplifies it by the relation condition
        let floor = relation_condition * RELATION_BACKWARD_PER_SQRT_VERTEX * (mesh.n_vertices() as f64).sqrt();
        let relation_tol = params.relation_tolerance.max(floor);
        let vc = verify::fuchsian::word_residual(&gm, &relation_word, relation_tol);
        // this module's 256-bit product is a measurement; the check is verify's own product
        report.measure(
            "relation_residual_256bit",
            relation_residual,
            format!(
                "{frame_name}: the product of the f64 generators in 256-bit; verify's (f64): {:.3e}; condition {relation_condition:.3e}, relative backward error {:.3e}",
                vc.value,
                relation_residual / relation_condition
            ),
        );
        report.measure("relation_condition", relation_condition, "first-order sensitivity of the relation product (Frobenius)");
        report.push_check(vc.because(RELATION_REASON));
    }
    let mut tau = None;
    let mut tau_unreduced = None;
    match g {
        Geometry::Hyperbolic => {
            let gm: Vec<[[f64; 2]; 4]> = generators.iter().map(|x| to_pairs(&x.map)).collect();
            report.push_check(verify::fuchsian::generators_hyperbolic(&gm).because(
                "every non-trivial element of a closed hyperbolic surface group is hyperbolic (exact decision, count must be 0)",
            ));
            let bad = generators.iter().filter(|x| x.kind != MobiusKind::Hyperbolic).count();
            report.measure(
                "generators_not_certified_hyperbolic",
                bad as f64,
                format!("{bad} of {} generators not certified |tr| > 2 by this module's exact classification (verify checks the same)", generators.len()),
            );
            let pm: Vec<[[f64; 2]; 4]> = pairings.iter().map(|x| to_pairs(&x.map)).collect();
            let mut all = gm.clone();
            all.extend(pm);
            report.push_check(verify::fuchsian::disk_automorphism_residual(&all, 1e-9).because(
                "pairings and generators are stored in exact SU(1,1) form; 1e-9 absorbs the rounding of a normalisation",
            ));
        }
        Geometry::Euclidean => {
            let gm: Vec<[[f64; 2]; 4]> = generators.iter().map(|x| to_pairs(&x.map)).collect();
            report.push_check(verify::fuchsian::euclidean_rotation(&gm, params.rotation_tolerance).because(
                "a flat torus has translations as deck transformations; 1e-8 rad is far above the rounding of the layout (~1e-13)",
            ));
            if genus == 1 && closed && generators.len() == 2 {
                let t1 = to_c(generators[0].translation);
                let t2 = to_c(generators[1].translation);
                let mut r = t2 / t1;
                if r.im < 0.0 {
                    r = t1 / t2;
                }
                if r.im.is_finite() && r.im > 0.0 {
                    tau_unreduced = Some(from_c(r));
                    tau = Some(from_c(reduce_modular(r)));
                } else {
                    report.note("deck translations are parallel: no modulus");
                }
            }
        }
        Geometry::Spherical => {}
    }
    let group = DeckGroup {
        geometry: g,
        genus,
        pairings,
        generators,
        relation_word,
        relation_residual,
        relation_condition,
        layout_consistency,
        tau,
        tau_unreduced,
        boundary_generators,
        boundary_lassos,
        boundary_lengths,
        pairings_hp: hp_pairings.clone(),
    };
    report.lenient = params.policy == crate::report::CheckPolicy::Lenient;
    match report.gate(group, params.policy) {
        Ok(group) => Ok((group, report)),
        Err(f) => Err(FuchsianError::CheckFailed(f)),
    }
}

/// `(‖Π M_i ∓ I‖_F, Σ_i ‖M_1⋯M_{i−1}‖_F ‖M_i‖_F ‖M_{i+1}⋯M_n‖_F)` of a relation product in
/// [`HP_BITS`]-bit arithmetic: the residual and its first-order sensitivity.
fn relation_product(mats: &[HpMatrix]) -> (f64, f64) {
    let fro = |m: &HpMatrix| -> f64 {
        let mut acc = rug::Float::with_val(HP_BITS, 0);
        for z in m {
            acc += rug::Float::with_val(HP_BITS, z.norm_ref());
        }
        acc.sqrt().to_f64()
    };
    let mut pre = vec![hp_identity()];
    for m in mats {
        let next = hp_mul(pre.last().unwrap_or(&hp_identity()), m);
        pre.push(next);
    }
    let mut suf = vec![hp_identity(); mats.len() + 1];
    for i in (0..mats.len()).rev() {
        suf[i] = hp_mul(&mats[i], &suf[i + 1]);
    }
    let residual = hp_distance_to_identity(pre.last().unwrap_or(&hp_identity()));
    let condition = (0..mats.len()).map(|i| fro(&pre[i]) * fro(&mats[i]) * fro(&suf[i + 1])).sum();
    (residual, condition)
}

/// Tolerance (relative) of `boundary_holonomy_length`: `|2 acosh(|tr|/2) − L| / L` for every
/// boundary generator, `L` the boundary's length.
pub const BOUNDARY_HOLONOMY_TOLERANCE: f64 = 1e-8;

const BOUNDARY_HOLONOMY_REASON: &str = "the boundary is a geodesic of the metric (geodesic curvature 0 at every boundary \
     vertex to the flow's tolerance, 1e-10 to 1e-12), so the closed geodesic in its class is the boundary itself and the \
     translation length of its holonomy is its length; the holonomy is a 256-bit product of side pairings rounded once \
     (1e-13 relative); 1e-8 leaves room for the flow's residual curvature summed along the loop";

/// Relative backward error of the relation allowed per √(vertex count): the rounding of the
/// vertices' angle sums and of the frames along the layout's chains (~1e-16 each, random
/// signs); measured 5e-17 (eight.off at 196k) to 1.1e-15 (genus 3 at 110k) per √V, and this
/// bound is ~10× the largest.
pub const RELATION_BACKWARD_PER_SQRT_VERTEX: f64 = 1e-14;

/// Why the relation residual's tolerance is what it is.
const RELATION_REASON: &str = "max(FuchsianParams::relation_tolerance = 1e-9, condition * 1e-14 * sqrt(V)): \
     the relation product of exact generators is the identity, but an f64 metric is flat only to the \
     rounding of each vertex's angle sum and of the layout's frames (~1e-16, random signs), whose total \
     grows like sqrt(V) and which the product amplifies by the relation condition; measured (uniformize, best-conditioned \
     rotation of the word, base-point search above condition 1e5): eight.off refined to 196k/786k vertices residual \
     1.4e-11/1.2e-12 (condition 1.9e3), genus_surface(3, 120) (110k V) 5.9e-10 (condition 6.9e5); the issue's 1e-9 is \
     asserted on these runs directly (tests/layout_large.rs)";

fn analyse(k: usize, d: Mobius, g: Geometry, rotation_tolerance: f64) -> Option<DeckGenerator> {
    match g {
        Geometry::Euclidean => {
            let (rot, t) = rigid_parts(&d);
            let map = rigid(rot, t)?;
            let tr = map.trace();
            Some(DeckGenerator {
                loop_index: k,
                map,
                trace: tr.re,
                trace_imag: tr.im,
                kind: if rot.arg().abs() <= rotation_tolerance { MobiusKind::Parabolic } else { MobiusKind::Elliptic },
                translation_length: t.abs(),
                translation: from_c(t),
                rotation: rot.arg(),
                axis: None,
            })
        }
        _ => {
            let map = su11_projection(&d)?;
            let tr = map.trace();
            Some(DeckGenerator {
                loop_index: k,
                map,
                trace: tr.re,
                trace_imag: tr.im,
                kind: map.classify().kind,
                translation_length: translation_length(&map),
                translation: [0.0, 0.0],
                rotation: 0.0,
                axis: axis(&map),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(re: f64, im: f64) -> C64 {
        C64::new(re, im)
    }

    #[test]
    fn modular_reduction() {
        let t = reduce_modular(c(3.3, 0.2));
        assert!(t.re.abs() <= 0.5 && t.abs() >= 1.0 - 1e-15 && t.im > 0.0);
        let t = reduce_modular(c(0.0, 2.0));
        assert_eq!(t, c(0.0, 2.0));
        let t = reduce_modular(c(0.0, 0.5));
        assert!((t - c(0.0, 2.0)).abs() < 1e-15);
    }

    #[test]
    fn two_point_maps() {
        let (p, q) = (c(0.1, 0.2), c(-0.3, 0.4));
        let m = Mobius::disk_automorphism(0.7, c(0.5, -0.2)).expect("map");
        let (p2, q2) = (m.apply_c64(p), m.apply_c64(q));
        let f = disk_two_point(p, q, p2, q2).expect("pairing");
        assert!((f.apply_c64(p) - p2).abs() < 1e-14 && (f.apply_c64(q) - q2).abs() < 1e-14);
        assert!((f.det() - C64::ONE).abs() < 1e-14);
        assert_eq!(f.d(), f.a().conj());
        let f = plane_two_point(p, q, p + c(2.0, 1.0), q + c(2.0, 1.0)).expect("rigid");
        let (rot, t) = rigid_parts(&f);
        assert!((t - c(2.0, 1.0)).abs() < 1e-15 && (rot - C64::ONE).abs() < 1e-15);
        assert!(disk_two_point(p, p, p2, p2).is_none());
    }

    #[test]
    fn su11_projection_is_exact_and_close() {
        let m = Mobius::disk_automorphism(1.1, c(0.3, 0.6)).expect("map");
        let n = Mobius::disk_automorphism(-0.4, c(-0.7, 0.1)).expect("map");
        let p = m.compose(&n).compose(&m);
        let q = su11_projection(&p).expect("projection");
        assert_eq!(q.d(), q.a().conj());
        assert_eq!(q.c(), q.b().conj());
        let e = p.entries();
        let f = q.entries();
        let diff = (0..4).map(|i| (e[i] - f[i]).abs()).fold(0.0, f64::max).min((0..4).map(|i| (e[i] + f[i]).abs()).fold(0.0, f64::max));
        assert!(diff < 1e-14);
    }

    #[test]
    fn hyperbolic_translation_axis() {
        // translation along the real diameter by distance L: fixes ±1
        let l: f64 = 1.3;
        let (ch, sh) = ((l / 2.0).cosh(), (l / 2.0).sinh());
        let m = su11_projection(&Mobius::new(c(ch, 0.0), c(sh, 0.0), c(sh, 0.0), c(ch, 0.0)).expect("m")).expect("su11");
        assert_eq!(m.classify().kind, MobiusKind::Hyperbolic);
        assert!((translation_length(&m) - l).abs() < 1e-14);
        let ax = axis(&m).expect("axis");
        assert!((ax.attracting[0] - 1.0).abs() < 1e-14 && (ax.repelling[0] + 1.0).abs() < 1e-14);
    }
}
