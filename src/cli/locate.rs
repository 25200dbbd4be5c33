//! `conformal locate MESH --hits HITS.tsv [--method integrate|mle] [--sources k]
//! [--weights uniform|cotangent] [--json] [--lenient]`: locate the source(s) of random-walk
//! messages from their first boundary hits (dissertation §5.4).
//!
//! `HITS.tsv`: lines `vertex<TAB>count` (vertex ids in the mesh file's order, boundary
//! vertices only; `#` comments and blank lines skipped; repeated vertices summed). Output
//! (`--json`: one object on stdout): `sources` (list of `[x, y, z]`), `method`, `weights`,
//! `n_messages`, `log_likelihood` (mle, else null), `alg1` (integrate: `{"route": "planar"}`
//! when every vertex lies in one plane — decided exactly — or `{"route": "disk", "w": [u, v]}`
//! on a non-planar disk-topology surface, where ALG1 ran in the harmonic disk coordinates of
//! the walk and the estimate `w` was mapped back to the mesh; a non-planar surface with holes
//! is exit 1 naming why; else null), `crb_rms` (Cramér–Rao bound on the RMS
//! error for this many messages at the estimate's nearest interior node, one source only,
//! else null), `report` (checks: the exit distribution of that node is a probability vector),
//! `all_checks_passed`, `lenient`.
//!
//! Exit status: 0; 1 on bad input (unreadable mesh, a hits line that does not parse, names
//! an unknown or non-boundary vertex, or no message at all — the message names the line);
//! 2 bad command line; 3 a failed check (outputs still written; `--lenient`: 0).
use clap::{Args, ValueEnum};
use conformal::mesh::io;
use conformal::report::{CheckPolicy, Report};
use conformal::walks::harmonic_measure::HarmonicMeasureParams;
use conformal::walks::coords::alg1;
use conformal::walks::localize::{crb_rms, fisher, mle, ColumnCache};
use conformal::walks::{HarmonicMeasure, Network, WeightKind};
use std::path::PathBuf;

/// Localization method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Method {
    /// ALG1: boundary integration Σ z_b ω'(b).
    Integrate,
    /// ALG2: maximum likelihood over the exact discrete harmonic measure.
    Mle,
}

/// Transition weights.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Weights {
    /// Uniform over mesh neighbours (the chapter's simulations).
    Uniform,
    /// Cotangent weights (Def. 5.6–5.7; Delaunay mesh required).
    Cotangent,
}

/// Arguments of `conformal locate`.
#[derive(Args, Debug)]
pub struct LocateArgs {
    /// Mesh file (.obj, .off, .ply): the network (vertices = sensors, boundary = monitors).
    pub mesh: PathBuf,
    /// Hit counts: lines `vertex<TAB>count`.
    #[arg(long)]
    pub hits: PathBuf,
    /// Localization method.
    #[arg(long, value_enum, default_value = "mle")]
    pub method: Method,
    /// Number of indistinguishable sources (mle only).
    #[arg(long, default_value_t = 1)]
    pub sources: usize,
    /// Transition weights of the walk.
    #[arg(long, value_enum, default_value = "uniform")]
    pub weights: Weights,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Exit 0 even when a check fails.
    #[arg(long)]
    pub lenient: bool,
}

/// Parse `HITS.tsv` into per-boundary-index counts; errors name the line.
pub fn parse_hits(text: &str, net: &Network) -> Result<Vec<u64>, String> {
    let mut counts = vec![0u64; net.boundary.len()];
    let mut any = false;
    for (i, line) in text.lines().enumerate() {
        let ln = i + 1;
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let mut it = t.split('\t');
        let (Some(a), Some(b), None) = (it.next(), it.next(), it.next()) else {
            return Err(format!("hits line {ln}: expected `vertex<TAB>count`, got {t:?}"));
        };
        let v: usize = a.trim().parse().map_err(|_| format!("hits line {ln}: vertex {a:?} is not a vertex id"))?;
        let c: u64 = b.trim().parse().map_err(|_| format!("hits line {ln}: count {b:?} is not a non-negative integer"))?;
        if v >= net.n_nodes() {
            return Err(format!("hits line {ln}: unknown vertex {v} (the mesh has {} vertices)", net.n_nodes()));
        }
        if !net.is_boundary[v] {
            return Err(format!("hits line {ln}: vertex {v} is not a boundary vertex"));
        }
        counts[net.local[v]] = counts[net.local[v]].checked_add(c).ok_or_else(|| format!("hits line {ln}: count overflow"))?;
        any |= c > 0;
    }
    if !any {
        return Err("hits file has no message (empty, or every count is 0)".into());
    }
    Ok(counts)
}

fn nearest_interior(net: &Network, p: [f64; 3]) -> usize {
    let mut best = (net.interior[0], f64::INFINITY);
    for &v in &net.interior {
        let q = net.positions[v];
        let d = (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) + (q[2] - p[2]).powi(2);
        if d < best.1 {
            best = (v, d);
        }
    }
    best.0
}

/// Why [`locate_report`] failed: bad input (a hits line, no message: the message names it) or
/// a library error (typed, for the Python bindings' exception classes).
#[derive(Debug)]
pub enum LocateError {
    /// Bad input, with the message.
    Input(String),
    /// A library error.
    Lib(Box<conformal::Error>),
}

impl std::fmt::Display for LocateError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LocateError::Input(m) => f.write_str(m),
            LocateError::Lib(e) => write!(f, "{e}"),
        }
    }
}

fn lib(e: impl Into<conformal::Error>) -> LocateError {
    LocateError::Lib(Box::new(e.into()))
}

/// The `conformal locate` computation on a mesh and the text of a hits file: the JSON object
/// of the module doc without `mesh`, before the verdict (`all_checks_passed`, `lenient` are
/// set by [`super::verdict::finish`]). Shared by the CLI and the Python bindings
/// (`conformal.locate`), so both give the same bits.
pub fn locate_report(
    mesh: &conformal::Mesh,
    hits_text: &str,
    method: Method,
    n_sources: usize,
    kind: WeightKind,
    lenient: bool,
) -> Result<serde_json::Value, LocateError> {
    if n_sources == 0 {
        return Err(LocateError::Input("--sources must be at least 1".into()));
    }
    if method == Method::Integrate && n_sources != 1 {
        return Err(LocateError::Input("--method integrate locates one source; use --method mle for --sources > 1".into()));
    }
    let net = Network::from_mesh(mesh, kind).map_err(lib)?;
    let counts = parse_hits(hits_text, &net).map_err(LocateError::Input)?;
    let n_msg: u64 = counts.iter().sum();
    let hm = HarmonicMeasure::new(&net).map_err(lib)?;
    let mut report = Report::new("locate");
    report.time("factor", hm.factor_seconds);
    let mut route = None;
    let (sources, loglik) = match method {
        Method::Integrate => {
            let a = alg1(&hm, &counts).map_err(lib)?;
            route = Some(a.route);
            (vec![a.source], None)
        }
        Method::Mle => {
            let t0 = std::time::Instant::now();
            let fit = mle(&hm, &counts, n_sources, &mut ColumnCache::new()).map_err(lib)?;
            report.time("mle", t0.elapsed().as_secs_f64());
            report.measure("column_solves", fit.solves as f64, "solves of L_II for the boundary nodes that were hit");
            (fit.sources, Some(fit.log_likelihood))
        }
    };
    let v = nearest_interior(&net, sources[0]);
    let params = HarmonicMeasureParams { policy: CheckPolicy::Lenient, ..Default::default() };
    let (_, r) = hm.source(v, &params).map_err(lib)?;
    report.push_stage(r);
    let crb = if sources.len() == 1 {
        match fisher(&hm, v) {
            Ok((_, tr)) => Some(crb_rms(tr, n_msg as usize)).filter(|c| c.is_finite()),
            Err(e) => {
                report.note(format!("no Cramér–Rao bound: {e}"));
                None
            }
        }
    } else {
        report.note("crb_rms is given for one source only");
        None
    };
    report.lenient = lenient;
    Ok(serde_json::json!({
        "method": match method { Method::Integrate => "integrate", Method::Mle => "mle" },
        "weights": match kind { WeightKind::Uniform => "uniform", WeightKind::Cotangent => "cotangent" },
        "n_messages": n_msg,
        "sources": sources,
        "log_likelihood": loglik,
        "alg1": route,
        "crb_rms": crb,
        "report": report,
    }))
}

/// Run `conformal locate`.
pub fn run(args: LocateArgs) -> Result<i32, String> {
    let mesh = io::read(&args.mesh).map_err(|e| e.to_string())?;
    let kind = match args.weights {
        Weights::Uniform => WeightKind::Uniform,
        Weights::Cotangent => WeightKind::Cotangent,
    };
    let text = std::fs::read_to_string(&args.hits).map_err(|e| format!("cannot read {}: {e}", args.hits.display()))?;
    let mut out = locate_report(&mesh, &text, args.method, args.sources, kind, args.lenient).map_err(|e| e.to_string())?;
    if let Some(o) = out.as_object_mut() {
        // `mesh` first, as before
        let mut m = serde_json::Map::new();
        m.insert("mesh".into(), serde_json::Value::String(args.mesh.display().to_string()));
        m.extend(std::mem::take(o));
        *o = m;
    }
    let sources: Vec<[f64; 3]> = serde_json::from_value(out["sources"].clone()).map_err(|e| e.to_string())?;
    let crb = out["crb_rms"].as_f64();
    let n_msg = out["n_messages"].as_u64().unwrap_or(0);
    let code = super::verdict::finish(&mut out, args.lenient);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&out).map_err(|e| e.to_string())?);
    } else {
        for s in &sources {
            println!("source {:.6} {:.6} {:.6}", s[0], s[1], s[2]);
        }
        if let Some(c) = crb {
            println!("crb_rms {c:.6} ({n_msg} messages)");
        }
    }
    Ok(code)
}
