//! `conformal info FILE [--json] [--repair [--weld] [--split-pinches] [--keep-largest]] [--strict]`.
//!
//! Reads a mesh file as it is, validates it and prints its counts, topology and problems.
//!
//! Exit status:
//! * `0`: the file was read as a mesh; its problems (if any) are listed — a defective but
//!   readable mesh is a successful `info`;
//! * `1`: the file cannot be read as a mesh (missing, unknown extension, malformed, indices out
//!   of range, ...) or has a non-finite coordinate (nothing geometric can be measured on it):
//!   one line `error: CAUSE` on stderr, nothing on stdout;
//! * `2`: bad command line;
//! * `3`: with `--strict`, the mesh (after `--repair`: the repaired mesh) has problems.
//!
//! With `--json`, stdout is exactly one JSON object: `file`, `format`, the counts and topology
//! (`vertices`, `referenced_vertices`, `faces` = triangles, `polygons`, `edges`, `components`,
//! `boundary_loops`, `euler_characteristic`, `genus` — `null` unless a connected orientable
//! manifold — `orientable`, ...), `valid`, `problem_counts` (`{kind: n}`) and `problems`, a list
//! of `{"kind": "non_manifold_edge", "element": {"edge": [3, 7]}, "detail": "..."}` where
//! `element` is `{"vertex": i}`, `{"face": i}`, `{"edge": [a, b]}` or `"mesh"`. With
//! `--repair`, also `repairs` (`[{name, count, detail}]`) and `repaired` (the same report for
//! the repaired mesh).
use std::collections::BTreeMap;
use std::path::Path;

use clap::Args;
use serde::Serialize;

use conformal::mesh::repair::{repair, RepairAction, RepairOptions};
use conformal::mesh::validate::{inspect, summarize, Problem, ProblemKind};
use conformal::mesh::{io, Mesh};
use conformal::topology::soup::{ComponentTopology, SoupTopology};

/// Arguments of `conformal info`.
#[derive(Args, Debug)]
pub struct InfoArgs {
    /// Mesh file (.obj, .off, .ply).
    pub file: std::path::PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Apply the explicit repairs and list what they changed (default set: split zero-area
    /// slivers, drop degenerate and duplicate faces, orient, drop unreferenced vertices).
    #[arg(long)]
    pub repair: bool,
    /// With the repairs, also weld vertices with exactly equal coordinates (implies --repair).
    #[arg(long)]
    pub weld: bool,
    /// With the repairs, also split pinch vertices (implies --repair).
    #[arg(long)]
    pub split_pinches: bool,
    /// With the repairs, also keep only the largest component (implies --repair).
    #[arg(long)]
    pub keep_largest: bool,
    /// Exit with status 3 when the (repaired) mesh has problems.
    #[arg(long)]
    pub strict: bool,
}

/// Counts, topology and problems of one mesh, as printed (also the Python `conformal.info`,
/// which includes this file: python/src/cli.rs).
#[derive(Serialize)]
pub struct MeshReport {
    vertices: usize,
    referenced_vertices: usize,
    unreferenced_vertices: usize,
    faces: usize,
    triangles: usize,
    polygons: usize,
    edges: usize,
    boundary_edges: usize,
    nonmanifold_edges: usize,
    nonmanifold_vertices: usize,
    misoriented_edges: usize,
    components: usize,
    boundary_loops: usize,
    boundary_components: usize,
    boundary_loops_traced: bool,
    euler_characteristic: i64,
    genus: Option<usize>,
    orientable: bool,
    oriented: bool,
    manifold: bool,
    valid: bool,
    problem_counts: BTreeMap<ProblemKind, usize>,
    problems: Vec<Problem>,
    component_list: Vec<ComponentTopology>,
}

impl MeshReport {
    /// The report of an inspected mesh.
    pub fn new(t: SoupTopology, problems: Vec<Problem>) -> MeshReport {
        MeshReport {
            vertices: t.vertices,
            referenced_vertices: t.referenced_vertices,
            unreferenced_vertices: t.unreferenced_vertices,
            faces: t.faces,
            triangles: t.faces,
            polygons: t.polygons,
            edges: t.edges,
            boundary_edges: t.boundary_edges,
            nonmanifold_edges: t.nonmanifold_edges,
            nonmanifold_vertices: t.nonmanifold_vertices,
            misoriented_edges: t.misoriented_edges,
            components: t.components,
            boundary_loops: t.boundary_loops,
            boundary_components: t.boundary_components,
            boundary_loops_traced: t.boundary_loops_traced,
            euler_characteristic: t.euler_characteristic,
            genus: t.genus,
            orientable: t.orientable,
            oriented: t.oriented,
            manifold: t.manifold,
            valid: problems.is_empty(),
            problem_counts: summarize(&problems),
            problems,
            component_list: t.component_list,
        }
    }
}

#[derive(Serialize)]
struct InfoReport {
    file: String,
    format: &'static str,
    #[serde(flatten)]
    mesh: MeshReport,
    #[serde(skip_serializing_if = "Option::is_none")]
    repairs: Option<Vec<RepairAction>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    repaired: Option<MeshReport>,
}

fn one_line(s: String) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn analyse(mesh: &Mesh) -> Result<MeshReport, String> {
    let (analysis, problems) = inspect(mesh);
    if let Some(p) = problems.iter().find(|p| p.kind == ProblemKind::NonFiniteCoordinate) {
        return Err(p.detail.clone());
    }
    Ok(MeshReport::new(analysis.topology, problems))
}

/// Run `info`; returns the exit code or a one-line error.
pub fn run(args: InfoArgs) -> Result<i32, String> {
    let path: &Path = &args.file;
    let shown = path.display().to_string();
    let format = io::Format::from_path(path).map_err(|e| one_line(format!("{shown}: {e}")))?;
    let mesh = io::read(path).map_err(|e| one_line(e.to_string()))?;
    let report = analyse(&mesh).map_err(|e| one_line(format!("{shown}: {e}")))?;
    let want_repair = args.repair || args.weld || args.split_pinches || args.keep_largest;
    let (repairs, repaired) = if want_repair {
        let opts = RepairOptions {
            merge_duplicate_vertices: args.weld,
            split_pinch_vertices: args.split_pinches,
            keep_largest_component: args.keep_largest,
            ..RepairOptions::default()
        };
        let (fixed, actions, _map) = repair(&mesh, &opts);
        let r = analyse(&fixed).map_err(|e| one_line(format!("{shown}: after repair: {e}")))?;
        (Some(actions), Some(r))
    } else {
        (None, None)
    };
    let final_valid = repaired.as_ref().map_or(report.valid, |r| r.valid);
    let info = InfoReport { file: shown, format: format.name(), mesh: report, repairs, repaired };
    if args.json {
        let s = serde_json::to_string_pretty(&info).map_err(|e| one_line(format!("cannot encode JSON: {e}")))?;
        println!("{s}");
    } else {
        print!("{}", text(&info));
    }
    Ok(if args.strict && !final_valid { 3 } else { 0 })
}

fn yes(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

/// At most this many problems of one kind are printed in text mode (JSON lists all).
const TEXT_PER_KIND: usize = 10;

fn text_mesh(m: &MeshReport, indent: &str) -> String {
    let mut s = String::new();
    let mut line = |l: String| {
        s.push_str(indent);
        s.push_str(&l);
        s.push('\n');
    };
    line(format!(
        "vertices: {} ({} referenced, {} unreferenced)",
        m.vertices, m.referenced_vertices, m.unreferenced_vertices
    ));
    line(format!("faces: {} triangles from {} polygons", m.faces, m.polygons));
    line(format!(
        "edges: {} ({} boundary, {} non-manifold)",
        m.edges, m.boundary_edges, m.nonmanifold_edges
    ));
    line(format!("components: {}", m.components));
    line(format!(
        "boundary loops: {}{}",
        m.boundary_loops,
        if m.boundary_loops_traced {
            String::new()
        } else {
            format!(" (tracing ambiguous at non-manifold edges: boundary-edge components, {})", m.boundary_components)
        }
    ));
    line(format!("euler characteristic: {}", m.euler_characteristic));
    line(match m.genus {
        Some(g) => format!("genus: {g}"),
        None => "genus: undefined (not a connected orientable manifold)".to_string(),
    });
    line(format!(
        "manifold: {}, orientable: {}, consistently oriented: {}",
        yes(m.manifold),
        yes(m.orientable),
        yes(m.oriented)
    ));
    if m.components > 1 {
        let parts: Vec<String> = m
            .component_list
            .iter()
            .take(8)
            .map(|c| {
                let g = c.genus.map_or("-".to_string(), |g| g.to_string());
                format!("F{} chi{} b{} g{}", c.faces, c.euler_characteristic, c.boundary_components, g)
            })
            .collect();
        let more = if m.components > 8 { format!(", ... ({} in all)", m.components) } else { String::new() };
        line(format!("per component (largest first): {}{more}", parts.join("; ")));
    }
    if m.problems.is_empty() {
        line("problems: none (valid)".to_string());
    } else {
        let counts: Vec<String> = m.problem_counts.iter().map(|(k, n)| format!("{} {n}", k.name())).collect();
        line(format!("problems: {} ({})", m.problems.len(), counts.join(", ")));
        for (kind, &n) in &m.problem_counts {
            for p in m.problems.iter().filter(|p| p.kind == *kind).take(TEXT_PER_KIND) {
                line(format!("  - {}", p.detail));
            }
            if n > TEXT_PER_KIND {
                line(format!("  ... and {} more {} (all are listed with --json)", n - TEXT_PER_KIND, kind.name()));
            }
        }
    }
    s
}

fn text(info: &InfoReport) -> String {
    let mut s = format!("{} ({})\n", info.file, info.format);
    s.push_str(&text_mesh(&info.mesh, ""));
    if let (Some(repairs), Some(r)) = (&info.repairs, &info.repaired) {
        s.push_str("repairs:\n");
        for a in repairs {
            s.push_str(&format!("  - {} ({}): {}\n", a.name, a.count, a.detail));
        }
        s.push_str("after repair:\n");
        s.push_str(&text_mesh(r, "  "));
    }
    s
}
