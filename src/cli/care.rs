//! `skyhook care --input PROBLEM.json [--output OUT.json]` and `skyhook dare …`: a generic
//! Riccati solve, usable with no vehicle at all.
//!
//! PROBLEM (JSON): `A`, `B`, `Q`, `R` and optional `N` (cross weight), each a list of rows.
//! OUT (JSON, on stdout without `--output`): `X`, `K`, `closed_loop_eigenvalues` (`[[re, im], …]`
//! sorted by real part, then imaginary part), `residual` (the relative residual defined in
//! [`crate::control`]) and the rest of the certificate. The file is written atomically; a failed
//! run writes nothing. Bad input is an error naming the file and the field (exit code 2).
use crate::control::{solve_care, solve_dare, RiccatiSettings, RiccatiSolution};
use anyhow::{bail, Context};
use faer::Mat;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `skyhook care` and `skyhook dare`.
#[derive(clap::Args, Debug)]
pub struct CareArgs {
    /// Problem file (JSON with fields A, B, Q, R and optional N, each a list of rows).
    #[arg(long)]
    pub input: PathBuf,
    /// Output file (JSON); printed on stdout when absent.
    #[arg(long)]
    pub output: Option<PathBuf>,
}

/// The problem file format.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct ProblemFile {
    #[serde(rename = "A")]
    a: Vec<Vec<f64>>,
    #[serde(rename = "B")]
    b: Vec<Vec<f64>>,
    #[serde(rename = "Q")]
    q: Vec<Vec<f64>>,
    #[serde(rename = "R")]
    r: Vec<Vec<f64>>,
    #[serde(rename = "N", default)]
    n: Option<Vec<Vec<f64>>>,
}

/// The output file format.
#[derive(Serialize, Debug)]
struct OutputFile {
    equation: &'static str,
    #[serde(rename = "X")]
    x: Vec<Vec<f64>>,
    #[serde(rename = "K")]
    k: Vec<Vec<f64>>,
    closed_loop_eigenvalues: Vec<[f64; 2]>,
    residual: f64,
    residual_norm: f64,
    condition_estimate: f64,
    forward_error_estimate: f64,
    imaginary_axis_distance: f64,
    dichotomy_threshold: f64,
    inverse_sep_estimate: f64,
    separation: f64,
    refinement_steps: usize,
    sign_iterations: usize,
    scaling: f64,
    /// the balanced solve's state scaling T (x̃ = T⁻¹x; the certificate refers to x̃), null
    /// when T = I
    state_scaling: Option<Vec<f64>>,
    method: String,
}

fn to_mat(path: &Path, field: &str, rows: &[Vec<f64>]) -> anyhow::Result<Mat<f64>> {
    if rows.is_empty() || rows[0].is_empty() {
        bail!("{}: field {field}: matrix is empty", path.display());
    }
    let ncols = rows[0].len();
    for (i, row) in rows.iter().enumerate() {
        if row.len() != ncols {
            bail!(
                "{}: field {field}: row {i} has {} entries but row 0 has {ncols} (ragged rows)",
                path.display(),
                row.len()
            );
        }
        for (j, v) in row.iter().enumerate() {
            if !v.is_finite() {
                bail!(
                    "{}: field {field}[{i}][{j}]: value {v} is not finite",
                    path.display()
                );
            }
        }
    }
    Ok(Mat::from_fn(rows.len(), ncols, |i, j| rows[i][j]))
}

fn from_mat(m: &Mat<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

type Matrices = (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>, Option<Mat<f64>>);

fn read_problem(path: &Path) -> anyhow::Result<Matrices> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{}: cannot read the problem file", path.display()))?;
    let de = &mut serde_json::Deserializer::from_str(&text);
    let p: ProblemFile = serde_path_to_error::deserialize(de).map_err(|e| {
        let at = e.path().to_string();
        if at == "." {
            anyhow::anyhow!("{}: {}", path.display(), e.inner())
        } else {
            anyhow::anyhow!("{}: field `{at}`: {}", path.display(), e.inner())
        }
    })?;
    Ok((
        to_mat(path, "A", &p.a)?,
        to_mat(path, "B", &p.b)?,
        to_mat(path, "Q", &p.q)?,
        to_mat(path, "R", &p.r)?,
        match &p.n {
            Some(n) => Some(to_mat(path, "N", n)?),
            None => None,
        },
    ))
}

fn run(args: CareArgs, discrete: bool) -> anyhow::Result<ExitCode> {
    let (a, b, q, r, n) = read_problem(&args.input)?;
    let s = RiccatiSettings::default();
    let solve = if discrete { solve_dare } else { solve_care };
    let sol: RiccatiSolution = solve(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        n.as_ref().map(|m| m.as_ref()),
        &s,
    )
    .map_err(|e| anyhow::anyhow!("{}: {e}", args.input.display()))?;
    let c = &sol.certificate;
    let out = OutputFile {
        equation: if discrete { "dare" } else { "care" },
        x: from_mat(&sol.x),
        k: from_mat(&sol.k),
        closed_loop_eigenvalues: sol
            .closed_loop_eigenvalues
            .iter()
            .map(|z| [z.0, z.1])
            .collect(),
        residual: c.relative_residual,
        residual_norm: c.residual_norm,
        condition_estimate: c.condition_estimate,
        forward_error_estimate: c.forward_error_estimate,
        imaginary_axis_distance: c.imaginary_axis_distance,
        dichotomy_threshold: c.dichotomy_threshold,
        inverse_sep_estimate: c.inverse_sep_estimate,
        separation: c.separation,
        refinement_steps: c.refinement_steps,
        sign_iterations: c.sign_iterations,
        scaling: c.scaling,
        state_scaling: c.state_scaling.clone(),
        method: c.method.clone(),
    };
    let mut text = serde_json::to_string_pretty(&out).context("serialising the solution")?;
    text.push('\n');
    match &args.output {
        Some(path) => crate::report::atomic::write_atomic_str(path, &text)
            .with_context(|| format!("{}: cannot write the output file", path.display()))?,
        None => print!("{text}"),
    }
    Ok(ExitCode::SUCCESS)
}

/// Run `skyhook care`.
pub fn run_care(args: CareArgs) -> anyhow::Result<ExitCode> {
    run(args, false)
}

/// Run `skyhook dare`.
pub fn run_dare(args: CareArgs) -> anyhow::Result<ExitCode> {
    run(args, true)
}
