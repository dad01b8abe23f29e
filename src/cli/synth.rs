//! `skyhook synth MODEL --spec SPEC [--out PATH] [--format json|c]` — LQR gains into a gain file.
use crate::model::spec::{default_spec_path, load_spec};
use crate::report::atomic::write_atomic_str;
use anyhow::Context;
use std::path::PathBuf;
use std::process::ExitCode;

/// Gain-file format.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// JSON gain file (schema skyhook.gains/1).
    Json,
    /// C header with the same content, for an embedded controller.
    C,
}

/// Arguments of `skyhook synth`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example:\n  skyhook synth models/sasaki-pneumatic.json --spec models/sasaki-pneumatic.spec.json\n\nThe spec weights named outputs and inputs with Bryson scaling (weight / max^2); Q = C' Qy C,\nN = C' Qy Du, R = Ru + Du' Qy Du. With `sample_period` the discrete gain Kd of the ZOH model\n(DARE, continuous cost sampled over one period) is written too. The gain file records the\nSHA-256 of the model and spec files and the solver's certificate."
)]
pub struct Args {
    /// Vehicle model file.
    pub model: PathBuf,
    /// Controller spec (default: NAME.spec.json beside the model).
    #[arg(long)]
    pub spec: Option<PathBuf>,
    /// Output file (default: out/MODEL/gains.json, or gains.h with --format c).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Json)]
    pub format: Format,
    /// Print a JSON summary on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// Synthesise and write the gain file(s); returns the gain file.
pub fn synthesize_to(
    model: &std::path::Path,
    spec: Option<&std::path::Path>,
) -> anyhow::Result<(crate::synth::Synthesis, crate::report::gains::GainFile)> {
    let spec_path = spec
        .map(PathBuf::from)
        .unwrap_or_else(|| default_spec_path(model));
    let mut spec = load_spec(&spec_path)?;
    spec.model_file = model.to_path_buf();
    let s = crate::synth::synthesize(&spec)?;
    let g = crate::synth::gain_file(&s).context("cannot hash the model and spec files")?;
    Ok((s, g))
}

/// Run `skyhook synth`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let (s, g) = synthesize_to(&args.model, args.spec.as_deref())?;
    let name = &s.problem.vehicle.desc.name;
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("out").join(name).join(match args.format {
            Format::Json => "gains.json",
            Format::C => "gains.h",
        })
    });
    let text = match args.format {
        Format::Json => g.to_json(),
        Format::C => g.to_c_header(),
    };
    write_atomic_str(&out, &text).with_context(|| format!("cannot write {}", out.display()))?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(
                &serde_json::json!({"gain_file": out, "speed": g.speed, "closed_loop_poles": g.closed_loop_poles, "certificate": g.certificate, "discrete": g.discrete.as_ref().map(|d| serde_json::json!({"period": d.period, "certificate": d.certificate}))})
            )?
        );
    } else {
        print!("{}", summary(&s));
        println!("gain file written to {}", out.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// Human summary of a synthesis: certificate and closed-loop poles.
pub fn summary(s: &crate::synth::Synthesis) -> String {
    let c = &s.care.certificate;
    let mut o = format!(
        "LQR for {} at {} m/s: K {}x{}\n  CARE relative residual {:.2e}, condition estimate {:.2e}, forward error estimate {:.2e}, Hamiltonian eigenvalues {:.3e} from the imaginary axis\n",
        s.problem.vehicle.desc.name,
        s.problem.ss.speed.map(|v| format!("{v:.2}")).unwrap_or("-".into()),
        s.care.k.nrows(),
        s.care.k.ncols(),
        c.relative_residual,
        c.condition_estimate,
        c.forward_error_estimate,
        c.imaginary_axis_distance
    );
    // the certificate's coordinates: x = T x̃ with T = diag(2^k), k in a range
    let range = |t: &Option<Vec<f64>>| match t {
        Some(t) if !t.is_empty() => {
            let k = |v: &f64| v.log2().round() as i32;
            let lo = t.iter().map(k).min().unwrap_or(0);
            let hi = t.iter().map(k).max().unwrap_or(0);
            format!("x = T x̃, T = diag(2^k), k in {lo}…{hi}")
        }
        _ => "the model's states".to_string(),
    };
    o += &format!("  certified in {}\n", range(&c.state_scaling));
    if let Some(d) = &s.sampled {
        let c = &d.solution.certificate;
        o += &format!(
            "  DARE (h = {:.4} s) relative residual {:.2e}, condition estimate {:.2e}, max |z| {:.6}\n",
            d.period,
            c.relative_residual,
            c.condition_estimate,
            d.solution.closed_loop_eigenvalues.iter().map(|&(a, b)| (a * a + b * b).sqrt()).fold(0.0, f64::max)
        );
        o += &format!("  DARE certified in {}\n", range(&c.state_scaling));
    }
    o += "  closed-loop poles (continuous):\n";
    for &(re, im) in s.care.closed_loop_eigenvalues.iter().filter(|p| p.1 >= 0.0) {
        let w = (re * re + im * im).sqrt();
        o += &format!(
            "    {re:>11.4} {im:+11.4}i   {:>8.3} Hz  ζ {:>6.3}\n",
            w / (2.0 * std::f64::consts::PI),
            if w > 0.0 { -re / w } else { 1.0 }
        );
    }
    o
}
