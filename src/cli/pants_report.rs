//! The JSON report of `conformal pants` (the contract fields `pants`, `cutting_curves`,
//! `hexagons`, …) from a decomposition: shared verbatim by the CLI and the Python bindings
//! (python/src/cli.rs includes this file), so the two cannot drift.
use conformal::registration::pants::{word_text, PantsDecomposition, Side};
use conformal::HalfEdgeMesh;
use serde_json::{json, Value};
use std::path::Path;

/// The report of a decomposition of the mesh read from `input` (before the verdict; the CLI
/// adds `uniformize`, `timings`).
pub fn report_json(input: &Path, he: &HalfEdgeMesh, d: &PantsDecomposition) -> Value {
    let side = |s: Side| if s == Side::Left { "left" } else { "right" };
    let pants: Vec<Value> = d
        .pants
        .iter()
        .map(|p| {
            json!({
                "boundaries": p.boundaries.iter().map(|b| json!({"curve": b.curve, "side": side(b.side), "length": b.length, "surface_boundary": b.surface_boundary})).collect::<Vec<_>>(),
                "area": p.area,
                "faces": p.faces.len(),
                "seams": match &p.hexagons.seams {
                    Ok(s) => s.seams.iter().map(|x| json!({"length": x.length, "hexagon_side": x.hexagon_side, "boundaries": x.boundaries})).collect::<Vec<_>>(),
                    Err(_) => Vec::new(),
                },
                "seam_error": p.hexagons.seams.as_ref().err(),
            })
        })
        .collect();
    let curves: Vec<Value> = d
        .curves
        .iter()
        .map(|c| {
            json!({
                "length": c.length,
                "traced_length": c.geodesic.traced_length,
                "word": word_text(&c.word),
                "letters": c.word,
                "segments": c.geodesic.segments.len(),
                "crossings": c.geodesic.edge_crossings(he).iter().map(|(e, t)| json!([e.idx(), t])).collect::<Vec<_>>(),
                "glued": [[c.glued[0].0, c.glued[0].1], [c.glued[1].0, c.glued[1].1]],
            })
        })
        .collect();
    let hexagons: Vec<Value> = d
        .pants
        .iter()
        .enumerate()
        .flat_map(|(i, p)| {
            p.hexagons.hexagons.iter().enumerate().map(move |(k, h)| {
                let mut v = json!({"pants": i, "hexagon": k, "angles": h.angles, "sides": h.sides, "boundary": h.boundary, "poincare": h.poincare, "klein": h.klein});
                if let Some(m) = p.hexagons.seams.as_ref().ok().and_then(|s| s.meshes.get(k)) {
                    v["faces"] = json!(m.triangles.len());
                    v["vertices"] = json!(m.poincare.len());
                    v["mesh"] = json!({
                        "corner_angles": m.report.corner_angles,
                        "area": m.report.area,
                        "sides": m.report.arcs,
                        "max_line_distance": m.report.max_line_distance,
                        "max_corner_distance": m.report.max_corner_distance,
                    });
                }
                v
            })
        })
        .collect();
    let seams: Vec<Value> = d
        .pants
        .iter()
        .enumerate()
        .flat_map(|(i, p)| {
            p.hexagons.seams.iter().flat_map(move |s| {
                s.seams.iter().map(move |x| {
                    json!({
                        "pants": i,
                        "boundaries": x.boundaries,
                        "length": x.length,
                        "hexagon_side": x.hexagon_side,
                        "crossings": x.crossings.iter().map(|c| json!([c.edge, c.t])).collect::<Vec<_>>(),
                    })
                })
            })
        })
        .collect();
    json!({
        "input": input.display().to_string(),
        "vertices": he.n_vertices(),
        "faces": he.n_faces(),
        "genus": d.genus,
        "surface_boundaries": d.boundary_lengths.iter().map(|l| json!({"length": l})).collect::<Vec<_>>(),
        "pants": pants,
        "cutting_curves": curves,
        "hexagons": hexagons,
        "seams": seams,
        "refined_vertices": d.refined.n_vertices,
        "refined_faces": d.refined.triangles.len(),
        "checks": d.report.checks,
        "measurements": d.report.measurements,
        "notes": d.report.notes,
    })
}
