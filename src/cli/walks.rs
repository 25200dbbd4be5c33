//! `conformal walks experiment DOMAIN [--model tm|udg] [--nodes N] [--messages M...]
//! [--sources S] [--k K] [--seed X] [--out DIR] [--lenient]`: source-localization
//! experiments of dissertation §5.5 on the built-in domains (`disk`, `irregular`, `holes`,
//! `terrain`, in the 2×2 box).
//!
//! For each message count `M` and each of `S` sources (seeded uniform draws of interior
//! nodes; `K` sources at a time with `--k`, pooled messages), `M` walks are simulated and the
//! source is located by ALG2 (MLE) and, on planar domains with one source, ALG1. Errors are
//! Euclidean distances in the box unit. Writes into `DIR`:
//! * `summary.json`: domain, model, node / boundary counts, `area`, `perimeter`, seed,
//!   `walks_per_source`, and per message count `results[i] = {messages, mle: {error_ave,
//!   error_max, rms, crb_rms}, integrate: {...} | null}` (`crb_rms` = the root mean square over
//!   sources of the Cramér–Rao bound at each source, one-source family; `crb_median` its
//!   median — on a UDG a few sources have a nearly singular Fisher information and dominate
//!   the mean); top-level `mle` and
//!   `integrate` repeat the entry of the first `M`; `report` with the checks (every source's
//!   exit distribution is a probability vector); `all_checks_passed`, `lenient`;
//! * `errors.csv` (`messages,method,error_ave,error_max,rms,crb_rms`), `per_source.csv`;
//! * `error_vs_messages.png` (log–log: MLE Error_ave blue, MLE Error_max red, ALG1 Error_ave
//!   green, CRB black), `error_vs_distance.png` (first `M`: MLE error blue and CRB black against
//!   the source's distance from the centre), `exit_distribution.png` (the exact exit
//!   distribution of the first source on the domain, xy projection: boundary nodes coloured by
//!   ω, source ringed in black; the picture on the conformal disk is not drawn).
//!
//! Exit status: 0; 1 bad input; 2 bad command line; 3 a failed check (outputs still written).
use clap::{Args, Subcommand, ValueEnum};
use conformal::render::plot::{line_plot, Series};
use conformal::report::{CheckPolicy, Report};
use conformal::walks::localize::{crb_rms, distance, fisher, integrate, mle, ColumnCache};
use conformal::walks::random_walk::simulate_mixture;
use conformal::walks::{Domain, HarmonicMeasure, Network, WeightKind};
use rand::{Rng, SeedableRng};
use std::io::Write;
use std::path::PathBuf;

/// Network model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Model {
    /// Triangle mesh, uniform transitions.
    Tm,
    /// Unit disk graph (mean degree 10).
    Udg,
}

/// Arguments of `conformal walks`.
#[derive(Args, Debug)]
pub struct WalksArgs {
    #[command(subcommand)]
    pub command: WalksCommand,
}

/// Subcommands of `conformal walks`.
#[derive(Subcommand, Debug)]
pub enum WalksCommand {
    /// Run a localization experiment and write summary.json, CSV and PNG plots.
    Experiment(ExperimentArgs),
}

/// Arguments of `conformal walks experiment`.
#[derive(Args, Debug)]
pub struct ExperimentArgs {
    /// disk | irregular | holes | terrain
    pub domain: String,
    /// Network model.
    #[arg(long, value_enum, default_value = "tm")]
    pub model: Model,
    /// Node count N_domain.
    #[arg(long, default_value_t = 1000)]
    pub nodes: usize,
    /// Message counts N_msg (one or more).
    #[arg(long, num_args = 1.., default_values_t = vec![100usize])]
    pub messages: Vec<usize>,
    /// Number of random sources (experiments) per message count.
    #[arg(long, default_value_t = 100)]
    pub sources: usize,
    /// Indistinguishable sources per experiment.
    #[arg(long, default_value_t = 1)]
    pub k: usize,
    /// Seed of the network (UDG), the source draws and the walks.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output folder.
    #[arg(long, default_value = "walks_out")]
    pub out: PathBuf,
    /// Exit 0 even when a check fails.
    #[arg(long)]
    pub lenient: bool,
}

#[derive(serde::Serialize, Clone, Copy)]
struct Stats {
    error_ave: f64,
    error_max: f64,
    rms: f64,
    crb_rms: f64,
    crb_median: f64,
}

fn stats(errs: &[f64], crb2: &[f64]) -> Stats {
    let n = errs.len().max(1) as f64;
    Stats {
        error_ave: errs.iter().sum::<f64>() / n,
        error_max: errs.iter().cloned().fold(0.0, f64::max),
        rms: (errs.iter().map(|e| e * e).sum::<f64>() / n).sqrt(),
        crb_rms: (crb2.iter().sum::<f64>() / crb2.len().max(1) as f64).sqrt(),
        crb_median: {
            let mut c: Vec<f64> = crb2.iter().map(|x| x.sqrt()).collect();
            c.sort_by(|a, b| a.total_cmp(b));
            if c.is_empty() { f64::NAN } else { c[c.len() / 2] }
        },
    }
}

/// Run `conformal walks ...`.
pub fn run(args: WalksArgs) -> Result<i32, String> {
    match args.command {
        WalksCommand::Experiment(a) => experiment(a),
    }
}

fn experiment(a: ExperimentArgs) -> Result<i32, String> {
    let domain = Domain::parse(&a.domain).ok_or_else(|| format!("unknown domain {:?} (disk, irregular, holes, terrain)", a.domain))?;
    if a.sources == 0 || a.k == 0 || a.messages.is_empty() || a.messages.contains(&0) {
        return Err("--sources, --k and every --messages value must be at least 1".into());
    }
    let net: Network = match a.model {
        Model::Tm => domain.tm(a.nodes, WeightKind::Uniform),
        Model::Udg => domain.udg(a.nodes, 10.0, a.seed),
    }
    .map_err(|e| e.to_string())?;
    std::fs::create_dir_all(&a.out).map_err(|e| format!("cannot create {}: {e}", a.out.display()))?;
    let hm = HarmonicMeasure::new(&net).map_err(|e| e.to_string())?;
    let mut report = Report::new("walks_experiment");
    report.time("factor", hm.factor_seconds);
    let (area, perimeter) = domain.area_perimeter();
    // sources: seeded draws of interior nodes
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(a.seed ^ 0x5eed_5eed);
    let draws: Vec<Vec<usize>> = (0..a.sources).map(|_| (0..a.k).map(|_| net.interior[rng.random_range(0..net.interior.len())]).collect()).collect();
    // Fisher information per distinct source node (rows checked on the way)
    let mut tr_inv = std::collections::BTreeMap::new();
    let mut rows = Vec::new();
    for d in &draws {
        for &v in d {
            if let std::collections::btree_map::Entry::Vacant(e) = tr_inv.entry(v) {
                // a one-ring too degenerate for a gradient gives no bound (null in the JSON)
                let tr = fisher(&hm, v).map(|f| f.1).unwrap_or(f64::INFINITY);
                e.insert(tr);
                rows.push(hm.row(v).map_err(|e| e.to_string())?);
            }
        }
    }
    report.push_check(
        verify::harmonic_measure::exit_distributions(&rows, 1e-9).because(conformal::walks::harmonic_measure::SUM_TOLERANCE_REASON),
    );
    let mut cache = ColumnCache::new();
    let mut results = Vec::new();
    let mut csv = String::from("messages,method,error_ave,error_max,rms,crb_rms\n");
    let mut per = String::from("messages,experiment,source,x,y,z,distance_from_centre,error_mle,error_alg1,crb_rms\n");
    let mut first_scatter: Option<(Vec<[f64; 2]>, Vec<[f64; 2]>)> = None;
    let t0 = std::time::Instant::now();
    for (mi, &m) in a.messages.iter().enumerate() {
        let (mut e_mle, mut e_int, mut crb2) = (Vec::new(), Vec::new(), Vec::new());
        let (mut sc_e, mut sc_c) = (Vec::new(), Vec::new());
        for (si, d) in draws.iter().enumerate() {
            let seed = a.seed.wrapping_mul(1_000_003).wrapping_add(((mi as u64) << 32) | si as u64);
            let counts = simulate_mixture(&net, d, m, seed, 100_000_000).map_err(|e| e.to_string())?;
            let fit = mle(&hm, &counts, a.k, &mut cache).map_err(|e| e.to_string())?;
            let truth: Vec<[f64; 3]> = d.iter().map(|&v| net.positions[v]).collect();
            let err = match a.k {
                1 => distance(fit.sources[0], truth[0]),
                _ => matched_error(&fit.sources, &truth),
            };
            e_mle.push(err);
            let c: f64 = d.iter().map(|v| crb_rms(tr_inv[v], m / a.k).powi(2)).sum::<f64>() / a.k as f64;
            crb2.push(c);
            let e1 = if a.k == 1 && domain.is_planar() {
                let z = integrate(&net, &counts).map_err(|e| e.to_string())?;
                let e = distance(z, truth[0]);
                e_int.push(e);
                Some(e)
            } else {
                None
            };
            let t = truth[0];
            let r = (t[0] * t[0] + t[1] * t[1]).sqrt();
            sc_e.push([r, err]);
            sc_c.push([r, c.sqrt()]);
            per.push_str(&format!(
                "{m},{si},{},{},{},{},{r},{err},{},{}\n",
                d[0],
                t[0],
                t[1],
                t[2],
                e1.map(|x| x.to_string()).unwrap_or_default(),
                c.sqrt()
            ));
        }
        if first_scatter.is_none() {
            first_scatter = Some((sc_e, sc_c));
        }
        let s_mle = stats(&e_mle, &crb2);
        let s_int = if e_int.is_empty() { None } else { Some(stats(&e_int, &crb2)) };
        csv.push_str(&format!("{m},mle,{},{},{},{}\n", s_mle.error_ave, s_mle.error_max, s_mle.rms, s_mle.crb_rms));
        if let Some(s) = s_int {
            csv.push_str(&format!("{m},integrate,{},{},{},{}\n", s.error_ave, s.error_max, s.rms, s.crb_rms));
        }
        eprintln!("[{}/{}] N_msg = {m}: MLE Error_ave {:.4}, rms {:.4}, CRB {:.4} ({:.1} s)", mi + 1, a.messages.len(), s_mle.error_ave, s_mle.rms, s_mle.crb_rms, t0.elapsed().as_secs_f64());
        results.push(serde_json::json!({ "messages": m, "mle": s_mle, "integrate": s_int }));
    }
    report.time("experiments", t0.elapsed().as_secs_f64());
    report.measure("column_solves", cache.solves as f64, "solves of L_II for boundary nodes that were hit (cached across experiments)");
    report.lenient = a.lenient;
    let _ = CheckPolicy::lenient_if(a.lenient);
    let mut summary = serde_json::json!({
        "domain": domain.name(),
        "model": match a.model { Model::Tm => "tm", Model::Udg => "udg" },
        "weights": "uniform",
        "nodes": net.n_nodes(),
        "boundary_nodes": net.boundary.len(),
        "mean_valence": net.mean_valence(),
        "area": area,
        "perimeter": perimeter,
        "seed": a.seed,
        "sources": a.sources,
        "k": a.k,
        "walks_per_source": a.messages,
        "mle": results[0]["mle"],
        "integrate": results[0]["integrate"],
        "results": results,
        "plots": {
            "error_vs_messages.png": "log-log, x = N_msg, y = error: MLE Error_ave blue, MLE Error_max red, ALG1 Error_ave green, CRB rms black",
            "error_vs_distance.png": "x = distance of the source from the centre, y = error (first N_msg): MLE blue, CRB black"
        },
        "report": report,
    });
    let code = super::verdict::finish(&mut summary, a.lenient);
    let write = |name: &str, s: &str| -> Result<(), String> {
        let p = a.out.join(name);
        std::fs::File::create(&p).and_then(|mut f| f.write_all(s.as_bytes())).map_err(|e| format!("cannot write {}: {e}", p.display()))
    };
    write("summary.json", &serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?)?;
    write("errors.csv", &csv)?;
    write("per_source.csv", &per)?;
    let col = |method: &str, key: &str| -> Vec<[f64; 2]> {
        summary["results"].as_array().map(|r| r.iter().filter_map(|e| Some([e["messages"].as_f64()?, e[method][key].as_f64()?])).collect()).unwrap_or_default()
    };
    let series = vec![
        Series { points: col("mle", "error_ave"), color: [30, 80, 220] },
        Series { points: col("mle", "error_max"), color: [220, 40, 40] },
        Series { points: col("integrate", "error_ave"), color: [30, 160, 60] },
        Series { points: col("mle", "crb_rms"), color: [0, 0, 0] },
    ];
    line_plot(&series, true, true, 640, 480, &a.out.join("error_vs_messages.png")).map_err(|e| e.to_string())?;
    if let Some((mut e, mut c)) = first_scatter {
        e.sort_by(|x, y| x[0].total_cmp(&y[0]));
        c.sort_by(|x, y| x[0].total_cmp(&y[0]));
        line_plot(&[Series { points: e, color: [30, 80, 220] }, Series { points: c, color: [0, 0, 0] }], false, false, 640, 480, &a.out.join("error_vs_distance.png")).map_err(|e| e.to_string())?;
    }
    // one exit distribution on the domain (Fig. 44), for the first source
    let v0 = draws[0][0];
    let omega = hm.row(v0).map_err(|e| e.to_string())?;
    let edges: Vec<[u32; 2]> = if net.faces.is_empty() {
        (0..net.n_nodes()).flat_map(|u| net.row(u).filter(move |&(w, _)| w > u).map(move |(w, _)| [u as u32, w as u32])).collect()
    } else {
        Vec::new()
    };
    conformal::render::plot::exit_distribution(&net.positions, &net.faces, &edges, &net.boundary, &omega, net.positions[v0], 640, &a.out.join("exit_distribution.png"))
        .map_err(|e| e.to_string())?;
    Ok(code)
}

/// Mean distance under the best assignment of estimates to true sources (k ≤ 3 exhaustive,
/// else greedy).
fn matched_error(est: &[[f64; 3]], truth: &[[f64; 3]]) -> f64 {
    let k = truth.len();
    let mut best = f64::INFINITY;
    let mut perm: Vec<usize> = (0..k).collect();
    permute(&mut perm, 0, &mut |p| {
        let e: f64 = p.iter().enumerate().map(|(i, &j)| distance(est[j], truth[i])).sum::<f64>() / k as f64;
        best = best.min(e);
    });
    best
}

fn permute(p: &mut Vec<usize>, i: usize, f: &mut dyn FnMut(&[usize])) {
    if i == p.len() {
        f(p);
        return;
    }
    for j in i..p.len() {
        p.swap(i, j);
        permute(p, i + 1, f);
        p.swap(i, j);
    }
}
