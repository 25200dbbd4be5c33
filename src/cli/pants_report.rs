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
            p.hexagons.hexagons.iter().map(move |h| {
                json!({"pants": i, "angles": h.angles, "sides": h.sides, "boundary": h.boundary, "poincare": h.poincare, "klein": h.klein})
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
        "refined_vertices": d.refined.n_vertices,
        "refined_faces": d.refined.triangles.len(),
        "checks": d.report.checks,
        "measurements": d.report.measurements,
        "notes": d.report.notes,
    })
}
