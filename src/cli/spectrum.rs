//! `conformal spectrum MESH [-k 50] [--mass lumped|consistent|none] [--json] [-o EIG.tsv|EIG.npy]
//! [--report R.json] [--tol T] [--seed S] [--lenient]`: the `k` smallest Laplace–Beltrami
//! eigenpairs of MESH with its induced metric (dissertation Def. 6.2), `L φ = λ M φ`, `L` the
//! positive semi-definite cotangent Laplacian, `M` the barycentric lumped mass (default: one
//! third of the incident face areas per vertex), the consistent P1 mass, or `I` (`none`).
//!
//! * `--json`: prints the report on stdout: `eigenvalues` (ascending), `residuals` (per pair
//!   `‖Lφ − λMφ‖₂/‖φ‖₂`), `timings` (seconds: `read`, `assemble`, `factor`, `lanczos`,
//!   `inertia`, `checks`, `write`, `total`), `n_vertices`, `k`, `mass`, `iterations`
//!   (operator applications), `report` (the library report with every check),
//!   `all_checks_passed`, `lenient`.
//! * `--report R.json`: the same JSON into a file.
//! * `-o EIG.tsv`: tab-separated, `n + 1` rows of `k` columns after one `#` comment line: row 0
//!   the eigenvalues, row `1 + i` the eigenvectors' values at vertex `i` (`M`-orthonormal;
//!   `numpy.loadtxt` reads it). `-o EIG.npy`: the same `(n + 1) × k` float64 array in NumPy's
//!   `.npy` format (version 1.0, C order).
//!
//! Exit status: 0; 1 bad input; 2 bad command line; 3 a failed check (outputs still written).
use super::verdict;
use clap::{Args, ValueEnum};
use conformal::diffusion::{lbo_spectrum, MassMatrix, Spectrum, SpectrumError, SpectrumParams};
use conformal::report::CheckPolicy;
use serde_json::json;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The mass matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MassArg {
    /// Barycentric lumped mass (one third of incident face areas).
    Lumped,
    /// Consistent P1 finite-element mass.
    Consistent,
    /// No mass (M = I), the plain cotangent Laplacian.
    None,
}

/// Arguments of `conformal spectrum`.
#[derive(Args, Debug)]
pub struct SpectrumArgs {
    /// Input mesh (OBJ, OFF, PLY).
    pub input: PathBuf,
    /// Number of eigenpairs (the smallest).
    #[arg(short = 'k', long = "k", default_value_t = 50)]
    pub k: usize,
    /// Mass matrix.
    #[arg(long, value_enum, default_value = "lumped")]
    pub mass: MassArg,
    /// Print the JSON report on stdout.
    #[arg(long)]
    pub json: bool,
    /// Write eigenvalues and eigenvectors (`.tsv` or `.npy`).
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// Write the JSON report into this file.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Lanczos tolerance (relative Ritz residual).
    #[arg(long, default_value_t = 1e-10)]
    pub tol: f64,
    /// Seed of the Lanczos start vector.
    #[arg(long, default_value_t = SpectrumParams::default().seed)]
    pub seed: u64,
    /// Exit 0 even when a check fails (the report says `"lenient": true`).
    #[arg(long)]
    pub lenient: bool,
}

fn err(p: &Path, e: impl std::fmt::Display) -> String {
    format!("{}: {e}", p.display())
}

/// Run `spectrum`; returns the exit code (0, or 3 when a check failed) or a one-line error.
pub fn run(args: SpectrumArgs) -> Result<i32, String> {
    let t_total = std::time::Instant::now();
    let t = std::time::Instant::now();
    let (_, he, lengths) = super::read_mesh_metric(&args.input)?;
    let t_read = t.elapsed().as_secs_f64();
    let mass = match args.mass {
        MassArg::Lumped => MassMatrix::Lumped,
        MassArg::Consistent => MassMatrix::Consistent,
        MassArg::None => MassMatrix::None,
    };
    if args.k == 0 {
        return Err("-k must be at least 1".into());
    }
    // lenient inside: the verdict below covers every check written to the report
    let params = SpectrumParams { k: args.k, mass, tol: args.tol, seed: args.seed, policy: CheckPolicy::Lenient, ..Default::default() };
    let mut sp: Spectrum = match lbo_spectrum(&he, &lengths, &params) {
        Ok(s) => s,
        Err(SpectrumError::CheckFailed(f)) => f.result::<Spectrum>().cloned().ok_or_else(|| err(&args.input, "check failed"))?,
        Err(e) => return Err(err(&args.input, e)),
    };
    sp.report.lenient = args.lenient;
    let t = std::time::Instant::now();
    if let Some(p) = &args.output {
        write_pairs(p, &sp)?;
    }
    let t_write = t.elapsed().as_secs_f64();
    let stage = |name: &str| sp.report.timings.iter().filter(|x| x.stage == name).map(|x| x.seconds).sum::<f64>();
    let mut report = json!({
        "input": args.input.display().to_string(),
        "n_vertices": he.n_vertices(),
        "k": sp.eigenvalues.len(),
        "mass": mass,
        "eigenvalues": sp.eigenvalues,
        "residuals": sp.report.residuals,
        "iterations": sp.report.iterations,
        "timings": {
            "read": t_read,
            "assemble": stage("assemble"),
            "factor": stage("factor"),
            "lanczos": stage("lanczos"),
            "inertia": stage("inertia"),
            "checks": stage("checks"),
            "write": t_write,
            "total": t_total.elapsed().as_secs_f64(),
        },
        "report": sp.report,
    });
    let code = verdict::finish(&mut report, args.lenient);
    let text = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
    if let Some(p) = &args.report {
        std::fs::write(p, text.clone() + "\n").map_err(|e| err(p, e))?;
    }
    if args.json {
        println!("{text}");
    } else {
        let ev = &sp.eigenvalues;
        println!(
            "{}: {} eigenpairs ({:?} mass), lambda_0 = {:.6e}, lambda_{} = {:.6e}{}{}",
            args.input.display(),
            ev.len(),
            mass,
            ev.first().copied().unwrap_or(f64::NAN),
            ev.len().saturating_sub(1),
            ev.last().copied().unwrap_or(f64::NAN),
            args.output.as_ref().map(|p| format!("; wrote {}", p.display())).unwrap_or_default(),
            if code == 0 { "" } else { " (checks failed)" }
        );
    }
    Ok(code)
}

/// `(n + 1) × k` rows: eigenvalues, then per vertex the eigenvector values.
fn rows(sp: &Spectrum) -> Vec<Vec<f64>> {
    let k = sp.eigenvalues.len();
    let n = sp.eigenvectors.first().map(|v| v.len()).unwrap_or(0);
    let mut out = Vec::with_capacity(n + 1);
    out.push(sp.eigenvalues.clone());
    for i in 0..n {
        out.push((0..k).map(|j| sp.eigenvectors[j][i]).collect());
    }
    out
}

fn write_pairs(p: &Path, sp: &Spectrum) -> Result<(), String> {
    let r = rows(sp);
    let k = sp.eigenvalues.len();
    let is_npy = p.extension().and_then(|e| e.to_str()).map(|e| e.eq_ignore_ascii_case("npy")).unwrap_or(false);
    if is_npy {
        let mut header = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({}, {}), }}", r.len(), k);
        // magic (6) + version (2) + header length (2) + header + '\n', padded to 64 bytes
        let total = 10 + header.len() + 1;
        let pad = (64 - total % 64) % 64;
        header.push_str(&" ".repeat(pad));
        header.push('\n');
        let mut bytes = Vec::with_capacity(10 + header.len() + 8 * r.len() * k);
        bytes.extend_from_slice(b"\x93NUMPY\x01\x00");
        bytes.extend_from_slice(&(header.len() as u16).to_le_bytes());
        bytes.extend_from_slice(header.as_bytes());
        for row in &r {
            for v in row {
                bytes.extend_from_slice(&v.to_le_bytes());
            }
        }
        std::fs::write(p, bytes).map_err(|e| err(p, e))
    } else {
        let mut s = format!(
            "# row 0: the {k} smallest eigenvalues (ascending); row 1+i: eigenvector values at vertex i ({:?} mass, M-orthonormal)\n",
            sp.mass
        );
        for row in &r {
            let line: Vec<String> = row.iter().map(|v| format!("{v:.17e}")).collect();
            let _ = writeln!(s, "{}", line.join("\t"));
        }
        std::fs::write(p, s).map_err(|e| err(p, e))
    }
}
