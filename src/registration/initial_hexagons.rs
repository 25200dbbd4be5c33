//! The initial map of Alg. 6 for a closed pair (dissertation §4.4.4, issue 12 Deliver 1 + 2):
//! corresponding pants decompositions of source and target, per pair of corresponding
//! hexagons the map of [`super::hexagon_map`] with mean-value weights, glued into a map source → target that
//! starts the Newton diffusion ([`super::register::Initial::Hexagons`]).
//!
//! # Construction ([`hexagon_start`])
//! 1. **Corresponding decompositions.** The source is decomposed by the default rule
//!    ([`decompose`]). Its cutting classes are words in the source's deck generators; the
//!    target is decomposed along the **same words in `ρ` of the generators** (`ρ(a_k)` = the
//!    product of the transferred edge holonomies `K_vw` along the source's generator loop `k`,
//!    [`super::harmonic`]; `PantsParams::words` + `generators`). Pants `p` of the source
//!    corresponds to the target pants with the same boundary set `{(curve, side)}`, boundary to
//!    boundary; every curve's gluing `(pants, boundary)` on both sides must then agree (the same
//!    gluing graph). A target that does not decompose along the transferred classes, or
//!    decompositions that do not match, is [`RegisterError::Correspondence`].
//! 2. **Hexagon pairs.** The corner labels of a hexagon mesh name a seam foot by the pants
//!    boundary it lies on and the boundary at the other end of its seam; source labels are
//!    carried to target labels through the boundary correspondence. Of the target pants' two
//!    hexagon meshes, the one whose corners, read in the source mesh's counter-clockwise corner
//!    order ([`corner_cycle`]), form a strictly convex counter-clockwise Klein polygon (exact
//!    orientation) is the partner (none: [`RegisterError::Correspondence`]). The source mesh goes
//!    onto it by [`hexagon_map`] (hyperbolic arc length on each side; inside, Floater's
//!    mean-value weights of the source hexagon's own Klein layout, positive so the piece is an
//!    embedding, with linear precision so that an isometric pair starts at the isometry, where
//!    uniform Tutte weights start one Newton sweep further away on eight.off): a seam
//!    shared by the two hexagon meshes of a pants has the same vertices and lengths in both and
//!    gets the same parameterisation on both sides.
//! 3. **Into the target's cover.** Every target hexagon mesh is laid out isometrically in its
//!    hexagon frame; the isometry `M` to the target's cover (root frame of
//!    [`super::geodesics::Charts`]) is fixed by one of its faces that is an unsplit target face
//!    (corners found by their exact 3D positions), from two corners, and the third corner's
//!    residual is measured (`hexagon_frame_residual`). An image point `y` (Klein, hexagon frame)
//!    becomes `M(y)` in the cover, located in the target's faces (`locate_image`: the face and
//!    its chart).
//! 4. **Glued map.** Each original source vertex is found in the hexagon meshes by its exact 3D
//!    position (split-face vertices are not source vertices); its image is the located point,
//!    `φ(v)` the first corner `u` of the image's face and the start `f0(v) = D_s⁻¹(z)` in the
//!    gauge where `u` sits at its representative copy (`z` the point in the face's chart, `s`
//!    the face's copy of `u`): the closed pipeline's transfer (`K_vw` along shortest target
//!    paths `φ(v) → φ(w)`) and its per-face class check then apply unchanged.
//!
//! # Checks (gating, with the caller's policy)
//! * `hexagon_pieces_flips`: image triangles of all pieces not strictly counter-clockwise
//!   (exact orientation in the target hexagon's Klein model; 0).
//! * `hexagon_seam_gluing`: every vertex shared by the two hexagon meshes of one pants (a seam
//!   vertex) has the same image from both pieces (hyperbolic distance of the two located
//!   images, compared in the gauge of a common corner of their faces; ≤ 1e-8).
//! * `hexagon_start_flips`: source faces whose image (the lifts `f0(v)`, `K_vw f0(w)`) is not
//!   strictly counter-clockwise in the target cover (exact orientation in the Klein model; 0):
//!   with the pieces' embeddings this is the glued map's homeomorphism certificate.
//!
//! # Limits
//! The two sides of a **cutting curve** belong to two pants whose seam feet sit at different
//! places on it (the twist): each pants parameterises the curve by arc length between its own
//! feet, so the two pieces agree on the curve only up to the difference of the twist fractions
//! of source and target. That gap is measured (`hexagon_curve_gluing_gap`, over the curve
//! vertices both pants share) and not corrected; a source face straddling a curve can then
//! flip, which `hexagon_start_flips` counts.
use super::correspondence::{TargetCover, TransferredEdges};
use super::harmonic::{checked_transfer, locate_image};
use super::hexagon_map::{corner_cycle, hexagon_map, vertex_sides, HexagonMapParams, HexagonWeights};
use super::pants::{decompose, PantsDecomposition, PantsParams, Side};
use super::register::RegisterError;
use super::seams::HexagonMesh;
use super::PantsError;
use crate::exact::{orient2d, Sign};
use crate::hyperbolic::poincare::{distance, from_klein};
use crate::hyperbolic::{Mobius, C64};
use crate::report::{Check, CheckPolicy, Report};
use crate::ricci::uniformize::Uniformization;
use crate::{FaceId, HalfEdgeMesh};
use std::collections::HashMap;
use std::time::Instant;

/// Planted defects of the tests (a check must fail on each).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlantedDefect {
    /// Source pants 0, hexagon mesh 0: the arc from corner 1 (seam 0, shared with mesh 1)
    /// parameterised by `t²` instead of arc length.
    SeamReparameterised,
    /// Source pants 0, hexagon mesh 0: the target polygon in reversed (clockwise) order.
    ReversedPiece,
}

/// What [`hexagon_start`] needs from the closed pipeline.
pub struct HexagonStartInput<'r, 'c, 'a> {
    /// Source connectivity.
    pub source: &'r HalfEdgeMesh,
    /// Source 3D positions.
    pub source_positions: &'r [[f64; 3]],
    /// Source uniformization (layout and deck group).
    pub source_uni: &'r Uniformization,
    /// Target 3D positions.
    pub target_positions: &'r [[f64; 3]],
    /// Target uniformization (layout and deck group).
    pub target_uni: &'r Uniformization,
    /// The target's cover (charts, deck elements of the vertex copies).
    pub cover: &'r TargetCover<'c, 'a>,
    /// `ρ` of the source's deck generators (target root frame).
    pub rho: &'r [Mobius],
    /// Gate or lenient.
    pub policy: CheckPolicy,
    /// Planted defect (tests only).
    pub defect: Option<PlantedDefect>,
}

/// The glued initial map.
#[derive(Clone, Debug)]
pub struct HexagonStart {
    /// Per source vertex the target vertex whose representative copy fixes its gauge.
    pub phi: Vec<u32>,
    /// Per source vertex its image in the target cover, in the gauge of `phi`.
    pub f0: Vec<C64>,
    /// The transferred edge classes of `phi` (checked per face).
    pub transfer: TransferredEdges,
    /// Flipped source faces of the glued map (exact).
    pub flipped_faces: usize,
    /// Checks, measurements, timings; the two decompositions' and the pieces' reports as
    /// stages.
    pub report: Report,
}

fn key(p: [f64; 3]) -> [u64; 3] {
    p.map(f64::to_bits)
}

/// The isometry of the disk sending `p0 → q0` and the direction of `p1` to that of `q1`.
fn isometry(p0: C64, p1: C64, q0: C64, q1: C64) -> Option<Mobius> {
    let a = Mobius::disk_automorphism(0.0, p0).ok()?;
    let b = Mobius::disk_automorphism(0.0, q0).ok()?;
    let (x, y) = (a.apply_c64(p1), b.apply_c64(q1));
    let r = Mobius::disk_automorphism(y.arg() - x.arg(), C64::new(0.0, 0.0)).ok()?;
    Some(b.inverse().compose(&r).compose(&a))
}

/// Corner label `i` of a hexagon mesh as (boundary it lies on, boundary at the other end of
/// its seam), `b` = `H₁.boundary` (seam `j`: corners `2j+1` on `b[j]`, `2j+2` on `b[j+1]`).
fn corner_key(b: [usize; 3], i: usize) -> (usize, usize) {
    if i % 2 == 1 {
        let j = (i - 1) / 2;
        (b[j], b[(j + 1) % 3])
    } else {
        let j = (i / 2 + 2) % 3;
        (b[(j + 1) % 3], b[j])
    }
}

/// Alg. 6 for a closed pair: corresponding decompositions, the hexagon pieces, the glued map
/// as a Newton start (see the module doc). Errors: decompositions that do not correspond
/// ([`RegisterError::Correspondence`]), a failed stage, a failed check
/// ([`RegisterError::CheckFailed`] unless lenient).
pub fn hexagon_start(input: &HexagonStartInput) -> Result<HexagonStart, RegisterError> {
    let t_all = Instant::now();
    let mut report = Report::new("hexagon_start");
    report.lenient = input.policy == CheckPolicy::Lenient;
    let corr = RegisterError::Correspondence;
    // 1. corresponding decompositions
    let t0 = Instant::now();
    let ds = decompose(input.source_uni, Some(input.source_positions), &PantsParams { policy: input.policy, ..PantsParams::default() })
        .map_err(|e| RegisterError::stage("source pants decomposition", e))?;
    report.time("source_decomposition", t0.elapsed().as_secs_f64());
    let words: Vec<Vec<i32>> = ds.curves.iter().map(|c| c.word.clone()).collect();
    let t0 = Instant::now();
    let tp = PantsParams { words: words.clone(), generators: Some(input.rho.to_vec()), policy: input.policy, ..PantsParams::default() };
    let dt = match decompose(input.target_uni, Some(input.target_positions), &tp) {
        Ok(d) => d,
        Err(PantsError::CheckFailed(f)) => return Err(RegisterError::stage("target pants decomposition", PantsError::CheckFailed(f))),
        Err(e) => {
            return Err(corr(format!(
                "the target does not decompose along the source's cutting classes {:?} carried over by ρ: {e}",
                words.iter().map(|w| super::pants::word_text(w)).collect::<Vec<_>>()
            )))
        }
    };
    report.time("target_decomposition", t0.elapsed().as_secs_f64());
    let (pmap, bmap) = match_decompositions(&ds, &dt).map_err(corr)?;
    report.measure("pants", ds.pants.len() as f64, format!("corresponding pants (target pants per source pants: {pmap:?})"));
    // 2. hexagon pieces
    let t0 = Instant::now();
    let tcharts = input.cover.charts;
    let tl = tcharts.layout;
    let tmesh = &tl.mesh;
    let tvert: HashMap<[u64; 3], u32> = input.target_positions.iter().enumerate().map(|(i, &p)| (key(p), i as u32)).collect();
    let mut tface: HashMap<[u32; 3], (usize, usize)> = HashMap::new();
    for f in 0..tmesh.n_faces() {
        let vs = tmesh.face_vertices(FaceId(f as u32)).map(|v| v.0);
        for r in 0..3 {
            tface.insert([vs[r], vs[(r + 1) % 3], vs[(r + 2) % 3]], (f, r));
        }
    }
    struct Piece<'m> {
        pants: usize,
        mesh: &'m HexagonMesh,
        image: Vec<[f64; 2]>,
        frame: Mobius,
        sides: Vec<Option<usize>>,
    }
    let mut pieces: Vec<Piece> = Vec::new();
    let (mut piece_flips, mut piece_faces, mut frame_residual, mut mv) = (0usize, 0usize, 0.0f64, 0.0f64);
    for (p, pa) in ds.pants.iter().enumerate() {
        let q = pmap[p];
        let sa = pa.hexagons.seams.as_ref().map_err(|e| RegisterError::Unsupported { method: "hyperbolic", detail: format!("source pants {p}: no hexagon meshes ({e})") })?;
        let sb = dt.pants[q].hexagons.seams.as_ref().map_err(|e| RegisterError::Unsupported { method: "hyperbolic", detail: format!("target pants {q}: no hexagon meshes ({e})") })?;
        let bs = pa.hexagons.hexagons[0].boundary;
        let bt = dt.pants[q].hexagons.hexagons[0].boundary;
        // source label i -> target label with the same (boundary, other boundary)
        let mut sigma = [0usize; 6];
        for (i, s) in sigma.iter_mut().enumerate() {
            let (a, b) = corner_key(bs, i);
            let want = (bmap[p][a], bmap[p][b]);
            *s = (0..6).find(|&j| corner_key(bt, j) == want).ok_or_else(|| corr(format!("source pants {p} corner {i}: no target corner between boundaries {want:?} of target pants {q}")))?;
        }
        for (h, src) in sa.meshes.iter().enumerate() {
            let cyc = corner_cycle(src).map_err(|e| RegisterError::Unsupported { method: "hyperbolic", detail: format!("hexagon map of source pants {p} hexagon {h}: {e}") })?;
            let convex_ccw = |poly: &[[f64; 2]; 6]| (0..6).all(|k| orient2d(poly[cyc[k]], poly[cyc[(k + 1) % 6]], poly[cyc[(k + 2) % 6]]) == Sign::Positive);
            let mut partner = None;
            for (h2, tgt) in sb.meshes.iter().enumerate() {
                let poly: [[f64; 2]; 6] = std::array::from_fn(|i| tgt.klein[tgt.corners[sigma[i]] as usize]);
                if convex_ccw(&poly) {
                    partner = Some((h2, tgt, poly));
                    break;
                }
            }
            let (h2, tgt, mut poly) = partner.ok_or_else(|| corr(format!("source pants {p} hexagon {h}: neither hexagon of target pants {q} is a convex counter-clockwise polygon in its corner order")))?;
            let planted = p == 0 && h == 0;
            if planted && input.defect == Some(PlantedDefect::ReversedPiece) {
                poly.reverse();
            }
            let warp = (planted && input.defect == Some(PlantedDefect::SeamReparameterised)).then_some(1);
            let m = hexagon_map(src, &poly, &HexagonMapParams { policy: CheckPolicy::Lenient, weights: HexagonWeights::MeanValue, warp_arc: warp })
                .map_err(|e| RegisterError::Unsupported { method: "hyperbolic", detail: format!("hexagon map of source pants {p} hexagon {h}: {e}") })?;
            piece_flips += m.report.checks.iter().filter(|c| c.name == "hexagon_map_flips").map(|c| c.value as usize).sum::<usize>();
            piece_faces += src.triangles.len();
            mv = mv.max(m.report.measurements.iter().find(|x| x.name == "mean_value_residual").map(|x| x.value).unwrap_or(0.0));
            // the target mesh's frame: one of its faces that is an unsplit target face
            let mut frame = None;
            for t in &tgt.triangles {
                let vs = t.map(|v| tgt.positions.get(v as usize).and_then(|&x| tvert.get(&key(x)).copied()));
                let [Some(a), Some(b), Some(c)] = vs else { continue };
                let Some(&(f, r)) = tface.get(&[a, b, c]) else { continue };
                let pz = t.map(|v| C64::new(tgt.poincare[v as usize][0], tgt.poincare[v as usize][1]));
                let qz = [0, 1, 2].map(|k| tcharts.poincare(f, (r + k) % 3));
                if let Some(mm) = isometry(pz[0], pz[1], qz[0], qz[1]) {
                    frame_residual = frame_residual.max(distance(mm.apply_c64(pz[2]), qz[2]));
                    frame = Some(mm);
                    break;
                }
            }
            let frame = frame.ok_or_else(|| RegisterError::Unsupported { method: "hyperbolic", detail: format!("target pants {q} hexagon {h2}: no unsplit target face to place its frame") })?;
            let mut r = m.report.clone();
            r.algorithm = format!("hexagon_map (source pants {p} hexagon {h} -> target pants {q} hexagon {h2})");
            report.push_stage(r);
            let sides = vertex_sides(src).map_err(|e| RegisterError::Unsupported { method: "hyperbolic", detail: format!("source pants {p} hexagon {h}: {e}") })?;
            pieces.push(Piece { pants: p, mesh: src, image: m.image, frame, sides });
        }
    }
    report.time("pieces", t0.elapsed().as_secs_f64());
    report.measure("hexagon_frame_residual", frame_residual, "max hyperbolic distance of the third corner of each target hexagon mesh's reference face from its target chart position after the two-corner isometry (layout consistency)");
    report.measure("hexagon_mean_value_residual", mv, "max over the pieces of the weighted mean-value residual of the piece maps (Klein units)");
    report.push_check(
        Check::at_most("hexagon_pieces_flips", piece_flips as f64, 0.0, format!("{piece_flips} of {piece_faces} piece image triangles not strictly counter-clockwise (exact orientation, target Klein hexagons)"))
            .because("positive (mean-value) weights onto a convex polygon embed each hexagon mesh (Tutte; Floater 2003): no flip, a count"),
    );
    // 3. locate every piece vertex that matters: original source vertices and shared ones
    let t0 = Instant::now();
    let svert: HashMap<[u64; 3], u32> = input.source_positions.iter().enumerate().map(|(i, &p)| (key(p), i as u32)).collect();
    let mut shared: HashMap<[u64; 3], Vec<(usize, u32)>> = HashMap::new();
    for (k, pc) in pieces.iter().enumerate() {
        for (x, &pos) in pc.mesh.positions.iter().enumerate() {
            shared.entry(key(pos)).or_default().push((k, x as u32));
        }
    }
    let max_steps = 4 * tmesh.n_faces() + 100;
    let sl = &tl.sliced;
    // located image of piece vertex (k, x): per corner of its face (target vertex, point in
    // the gauge of that vertex's representative copy)
    let place = |k: usize, x: u32| -> Result<[(u32, C64); 3], RegisterError> {
        let pc = &pieces[k];
        let y = pc.image[x as usize];
        let z = from_klein(C64::new(y[0], y[1])).map_err(|e| RegisterError::Unsupported { method: "hyperbolic", detail: format!("piece image outside the disk: {e}") })?;
        let pnt = pc.frame.apply_c64(z);
        let ((face, chart), _) = locate_image(tcharts, None, pnt, max_steps)
            .map_err(|e| RegisterError::Unsupported { method: "hyperbolic", detail: format!("locating a hexagon image: {e}") })?;
        let zl = chart.inverse().apply_c64(pnt);
        Ok([0, 1, 2].map(|c| {
            let s = sl.triangles[face][c];
            (sl.to_original[s as usize].0, input.cover.copy_deck[s as usize].inverse().apply_c64(zl))
        }))
    };
    // distance of two located images modulo the deck group: in the gauge of a common corner
    // of their faces, else across one side pairing (points near the domain's cut)
    let moves: Vec<Mobius> = std::iter::once(Mobius::IDENTITY).chain(tcharts.group.pairings.iter().flat_map(|sp| [sp.map, sp.map.inverse()])).collect();
    let gap = |a: &[(u32, C64); 3], b: &[(u32, C64); 3]| -> f64 {
        let mut g = f64::INFINITY;
        for x in a {
            for y in b {
                if x.0 == y.0 {
                    g = g.min(distance(x.1, y.1));
                }
            }
        }
        if g.is_finite() {
            return g;
        }
        for x in a {
            for y in b {
                for m in &moves {
                    g = g.min(distance(x.1, m.apply_c64(y.1)));
                }
            }
        }
        g
    };
    let n = input.source.n_vertices();
    let mut image: Vec<Option<(u32, C64)>> = vec![None; n];
    let (mut seam_gap, mut curve_gap, mut seam_n, mut curve_n) = (0.0f64, 0.0f64, 0usize, 0usize);
    let mut keys: Vec<&[u64; 3]> = shared.keys().collect();
    keys.sort();
    for kk in keys {
        let list = &shared[kk];
        let orig = svert.get(kk).copied();
        if list.len() < 2 && orig.is_none() {
            continue;
        }
        let first = place(list[0].0, list[0].1)?;
        if let Some(v) = orig {
            image[v as usize] = Some(first[0]);
        }
        for &(k, x) in &list[1..] {
            let other = place(k, x)?;
            let g = gap(&first, &other);
            let on_seam = |(k, x): (usize, u32)| pieces[k].sides[x as usize].is_some_and(|s| s % 2 == 1);
            if pieces[k].pants == pieces[list[0].0].pants && on_seam((k, x)) && on_seam(list[0]) {
                seam_gap = seam_gap.max(g);
                seam_n += 1;
            } else {
                curve_gap = curve_gap.max(g);
                curve_n += 1;
            }
        }
    }
    report.push_check(
        Check::at_most("hexagon_seam_gluing", seam_gap, 1e-8, format!("max hyperbolic distance between the two pieces' images of a seam vertex, over {seam_n} shared vertices"))
            .because("both hexagon meshes of a pants carry a seam with the same vertices and lengths and map it by arc length between the same target corners: equal up to the rounding of the solves and of the location"),
    );
    report.measure(
        "hexagon_curve_gluing_gap",
        curve_gap,
        format!("max hyperbolic distance between the two pants' images of a cutting-curve vertex, over {curve_n} shared vertices (the twist is not matched: module doc)"),
    );
    // the pieces are the glued map's premise: a failed piece or seam check stops here (the
    // transfer of a folded map would fail on its classes first and hide the reason)
    if !report.all_passed() && input.policy == CheckPolicy::Gate {
        return Err(RegisterError::CheckFailed(Box::new(crate::report::CheckFailure::new(report.clone(), ()))));
    }
    // source vertices in no piece (merged away by a tiny-edge collapse): a neighbour's image
    let unplaced = image.iter().filter(|x| x.is_none()).count();
    for _ in 0..n {
        let missing: Vec<usize> = (0..n).filter(|&v| image[v].is_none()).collect();
        if missing.is_empty() {
            break;
        }
        for v in missing {
            let nb = input.source.outgoing(crate::VertexId(v as u32)).find_map(|h| image[input.source.head(h).idx()]);
            image[v] = nb;
        }
    }
    report.measure("hexagon_unplaced_vertices", unplaced as f64, "source vertices found in no hexagon mesh (merged by a tiny-edge collapse), given a neighbour's image");
    let mut phi = Vec::with_capacity(n);
    let mut f0 = Vec::with_capacity(n);
    for (v, im) in image.iter().enumerate() {
        let (u, z) = im.ok_or_else(|| RegisterError::Unsupported { method: "hyperbolic", detail: format!("source vertex {v} has no hexagon image") })?;
        phi.push(u);
        f0.push(z);
    }
    report.time("glue", t0.elapsed().as_secs_f64());
    // 4. the classes of the glued map, and its flips
    let t0 = Instant::now();
    let transfer = checked_transfer(input.source, &phi, input.cover, &mut report)?;
    let flips = super::newton::count_flips(input.source, &transfer, &f0);
    report.push_check(
        Check::at_most("hexagon_start_flips", flips as f64, 0.0, format!("{flips} of {} source faces with a not strictly counter-clockwise image in the target cover (exact orientation)", input.source.n_faces()))
            .because("embedded pieces glued continuously give a homeomorphism: no flipped face, a count"),
    );
    report.time("transfer", t0.elapsed().as_secs_f64());
    report.time("total", t_all.elapsed().as_secs_f64());
    let mut rs = ds.report.clone();
    rs.algorithm = format!("{} (source)", rs.algorithm);
    report.push_stage(rs);
    let mut rt = dt.report.clone();
    rt.algorithm = format!("{} (target)", rt.algorithm);
    report.push_stage(rt);
    let out = HexagonStart { phi, f0, transfer, flipped_faces: flips, report: report.clone() };
    report.gate(out, input.policy).map_err(RegisterError::CheckFailed)
}

/// Per source pants the target pants with the same boundaries `(curve, side)`, and per source
/// boundary index the target one; `Err` says what does not match.
#[allow(clippy::type_complexity)]
fn match_decompositions(ds: &PantsDecomposition, dt: &PantsDecomposition) -> Result<(Vec<usize>, Vec<Vec<usize>>), String> {
    if ds.curves.len() != dt.curves.len() || ds.pants.len() != dt.pants.len() {
        return Err(format!("source: {} curves, {} pants; target: {} curves, {} pants", ds.curves.len(), ds.pants.len(), dt.curves.len(), dt.pants.len()));
    }
    let set = |b: &[super::pants::PantsBoundary]| -> Vec<(usize, bool, Side)> {
        let mut s: Vec<(usize, bool, Side)> = b.iter().map(|x| (x.curve, x.surface_boundary, x.side)).collect();
        s.sort_by_key(|x| (x.0, x.1, x.2 == Side::Right));
        s
    };
    let mut pmap = Vec::new();
    let mut bmap = Vec::new();
    for (p, pa) in ds.pants.iter().enumerate() {
        let want = set(&pa.boundaries);
        let q = dt.pants.iter().position(|pb| set(&pb.boundaries) == want).ok_or_else(|| format!("source pants {p} (boundaries {want:?}) has no target pants with the same boundaries"))?;
        let bm: Vec<usize> = pa
            .boundaries
            .iter()
            .map(|x| dt.pants[q].boundaries.iter().position(|y| y.curve == x.curve && y.side == x.side && y.surface_boundary == x.surface_boundary).unwrap_or(usize::MAX))
            .collect();
        pmap.push(q);
        bmap.push(bm);
    }
    let mut seen = pmap.clone();
    seen.sort();
    seen.dedup();
    if seen.len() != pmap.len() {
        return Err(format!("two source pants match one target pants ({pmap:?})"));
    }
    for (i, (cs, ct)) in ds.curves.iter().zip(&dt.curves).enumerate() {
        for k in 0..2 {
            let (p, b) = cs.glued[k];
            let (q, c) = ct.glued[k];
            if pmap.get(p) != Some(&q) || bmap.get(p).and_then(|m| m.get(b)) != Some(&c) {
                return Err(format!("curve {i}: glued to source pants {p} boundary {b}, target pants {q} boundary {c}: the gluing graphs differ"));
            }
        }
    }
    Ok((pmap, bmap))
}
