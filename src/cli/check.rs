//! `skyhook check MODEL [--spec SPEC] [--gains FILE] [--json]` — stability, margins and robustness
//! over the spec's speed grid against its thresholds. Exit 0: all hold; 1: a check failed; 2: bad input.
use crate::analysis::robustness::{check, CheckReport};
use anyhow::Context;
use faer::Mat;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `skyhook check`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example:\n  skyhook check models/sasaki-pneumatic.json\n\nThe gain (from --gains, or synthesised from the spec) is held fixed while the model is\nre-assembled at every speed of the spec's grid (check.speed_factors x design speed). At each\nspeed: closed-loop spectral abscissa and smallest damping ratio; loop-at-a-time gain (up and\ndown), phase and delay margins at the plant input with the other loops closed; the multi-loop\ndisk margin; min sigma(I + L); and, with a control period, the sampled loop with the hardware\ndelay. Exit 0 when every threshold holds, 1 when any fails (named with channel and speed)."
)]
pub struct Args {
    /// Vehicle model file.
    pub model: PathBuf,
    /// Controller spec with the thresholds (default: NAME.spec.json beside the model).
    #[arg(long)]
    pub spec: Option<PathBuf>,
    /// Gain file to check (default: synthesise from the spec). Its SHA-256 of the model and spec
    /// must match the files given.
    #[arg(long)]
    pub gains: Option<PathBuf>,
    /// JSON on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// The gains to check: from a gain file (hashes verified) or a fresh synthesis.
pub fn gains_for(
    model: &Path,
    spec_path: &Path,
    gains: Option<&Path>,
) -> anyhow::Result<(Mat<f64>, Option<Mat<f64>>)> {
    match gains {
        None => {
            let (s, _) = super::synth::synthesize_to(model, Some(spec_path))?;
            Ok((
                s.care.k.clone(),
                s.sampled.as_ref().map(|d| d.solution.k.clone()),
            ))
        }
        Some(g) => {
            let gf = crate::report::gains::GainFile::load(g)?;
            let mh = crate::report::gains::sha256_hex(
                &std::fs::read(model)
                    .with_context(|| format!("cannot read {}", model.display()))?,
            );
            if gf.model.sha256 != mh {
                anyhow::bail!("{}: at `model.sha256`: the gain file was computed from a different {} (hash {} vs {}); re-run `skyhook synth`", g.display(), gf.model.file, gf.model.sha256, mh);
            }
            let to = |k: &Vec<Vec<f64>>| {
                Mat::<f64>::from_fn(k.len(), k.first().map_or(0, Vec::len), |i, j| k[i][j])
            };
            Ok((to(&gf.k), gf.discrete.as_ref().map(|d| to(&d.kd))))
        }
    }
}

/// Run the check of a model/spec (used by `check` and `design`).
pub fn run_check(
    model: &Path,
    spec_path: &Path,
    gains: Option<&Path>,
) -> anyhow::Result<CheckReport> {
    let vehicle = crate::model::load_vehicle(model)?;
    let spec = crate::model::spec::load_spec(spec_path)?;
    let (k, kd) = gains_for(model, spec_path, gains)?;
    let opts = crate::synth::assembly_options(&spec);
    if k.ncols() != crate::linear::assemble(&vehicle, &opts)?.a.nrows() {
        anyhow::bail!(
            "gain has {} columns but the model has other states; check the --actuators layout",
            k.ncols()
        );
    }
    Ok(check(&vehicle, &spec, &opts, &k, kd.as_ref())?)
}

/// Run `skyhook check`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let spec_path = args
        .spec
        .clone()
        .unwrap_or_else(|| crate::model::spec::default_spec_path(&args.model));
    let rep = run_check(&args.model, &spec_path, args.gains.as_deref())?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(
                &serde_json::json!({"passed": rep.passed(), "report": rep})
            )?
        );
    } else {
        print!("{}", table(&rep));
    }
    Ok(if rep.passed() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn opt(v: Option<f64>, p: usize) -> String {
    v.map(|x| format!("{x:.p$}")).unwrap_or("inf".into())
}

/// The human-readable check report.
pub fn table(rep: &CheckReport) -> String {
    let mut o = format!("check of {} over {} speeds\n", rep.model, rep.speeds.len());
    o += "  speed[m/s]  max Re λ   ζ_min   GM↓min[dB]  PMmin[deg]  DMmin[s]  disk GM[dB]  σmin(I+L)  sampled |z|max\n";
    for s in &rep.speeds {
        let pm = s
            .channel_summary
            .iter()
            .filter_map(|c| c.phase_deg)
            .reduce(f64::min);
        let gd = s
            .channel_summary
            .iter()
            .filter_map(|c| c.gain_down_db)
            .reduce(f64::min);
        let dm = s
            .channel_summary
            .iter()
            .filter_map(|c| c.delay_s)
            .reduce(f64::min);
        let speed = if s.speed.is_finite() {
            format!("{:.2}", s.speed)
        } else {
            "-".into()
        };
        o += &format!(
            "  {:>9}  {:>8.3}  {:>6.3}  {:>10}  {:>10}  {:>8}  {:>11}  {:>9}  {:>8}\n",
            speed,
            s.spectral_abscissa,
            s.min_damping,
            opt(gd, 2),
            opt(pm, 1),
            opt(dm, 4),
            opt(s.disk_margin_db, 2),
            opt(s.min_return_difference, 3),
            s.sampled_max_abs_z
                .map(|z| format!("{z:.4}"))
                .unwrap_or("-".into())
        );
    }
    o += "worst over the grid:\n";
    for (n, v, u, sp) in &rep.worst {
        o += &format!("  {n:<38} {v:>10.4} {u:<4} at {sp:.2} m/s\n");
    }
    if let Some(d) = rep.delay_requirement {
        o += &format!("delay-margin requirement: {d:.4} s (hardware delay + one control period)\n");
    }
    if rep.passed() {
        o += "PASS: every threshold holds\n";
    } else {
        o += &format!("FAIL: {} threshold(s) not met:\n", rep.failures.len());
        for f in &rep.failures {
            o += &format!(
                "  {} {}at {:.2} m/s: {:.4} {} (threshold {:.4} {})\n",
                f.margin,
                f.channel
                    .as_ref()
                    .map(|c| format!("in channel {c} "))
                    .unwrap_or_default(),
                f.speed,
                f.value,
                f.unit,
                f.threshold,
                f.unit
            );
        }
    }
    o
}
