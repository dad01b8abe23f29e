//! `skyhook bode MODEL [--spec SPEC] [--gains FILE] [--out DIR] [--json]` — the test-plant
//! responses of Sasaki's Figs 9–13, passive against controlled: CSV, JSON, SVG and PNG.
use crate::analysis::vehicle::{
    reductions, test_plant_responses, Reduction, CHANNELS, FIGURES, OUTPUTS,
};
use crate::report::bode::{bode_plot, write_bode_csv, write_bode_json, BodeCurve};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `skyhook bode`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example:\n  skyhook bode models/sasaki-pneumatic.json\n\nRatio of carbody displacement to excitation amplitude (vertical, lateral, rolling excitation of\nthe rolling-stock test plant) against frequency in rad/s, as in Sasaki's Figs 9-13; prints the\nreduction at each resonance (controlled peak / passive peak)."
)]
pub struct Args {
    /// Vehicle model file.
    pub model: PathBuf,
    /// Controller spec (default: NAME.spec.json beside the model).
    #[arg(long)]
    pub spec: Option<PathBuf>,
    /// Gain file (default: synthesise from the spec).
    #[arg(long)]
    pub gains: Option<PathBuf>,
    /// Output folder (default: out/MODEL/bode).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Lowest frequency, rad/s.
    #[arg(long, default_value_t = 1.0)]
    pub omega_min: f64,
    /// Highest frequency, rad/s.
    #[arg(long, default_value_t = 100.0)]
    pub omega_max: f64,
    /// Number of log-spaced frequencies.
    #[arg(long, default_value_t = 600)]
    pub points: usize,
    /// JSON summary on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Compute and write the five figures; returns the reductions.
pub fn run_bode(
    model: &Path,
    spec_path: &Path,
    gains: Option<&Path>,
    out: &Path,
    w: (f64, f64, usize),
) -> anyhow::Result<Vec<Reduction>> {
    let vehicle = crate::model::load_vehicle(model)?;
    let spec = crate::model::spec::load_spec(spec_path)?;
    let ss = crate::linear::assemble(&vehicle, &crate::synth::assembly_options(&spec))?;
    if !crate::analysis::vehicle::has_track_inputs(&ss) {
        anyhow::bail!("{}: the model has no track inputs (track.z0, track.z0.rate, track.y0, track.phi0, track.phi0.rate): `bode` draws Sasaki's test-plant responses", model.display());
    }
    let (k, _) = super::check::gains_for(model, spec_path, gains)?;
    let (lo, hi, n) = w;
    if !(lo > 0.0 && hi > lo && n >= 2) {
        anyhow::bail!("frequency band {lo}..{hi} rad/s with {n} points: need 0 < min < max and at least 2 points");
    }
    let omegas: Vec<f64> = (0..n)
        .map(|i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64))
        .collect();
    let (p, c) = test_plant_responses(&ss, &k, &omegas)?;
    for &(fig, o, i, title) in FIGURES.iter() {
        let curves = [
            BodeCurve {
                name: "passive (valves closed)",
                response: &p,
                output: o,
                input: i,
            },
            BodeCurve {
                name: "controlled (LQR)",
                response: &c,
                output: o,
                input: i,
            },
        ];
        let stem = out.join(format!(
            "fig{fig:02}-{}-by-{}",
            OUTPUTS[o].replace('.', "-"),
            CHANNELS[i]
        ));
        let unit = if OUTPUTS[o].ends_with("roll") && i != 2 {
            "rad/m"
        } else if i == 2 && !OUTPUTS[o].ends_with("roll") {
            "m/rad"
        } else {
            "1"
        };
        bode_plot(
            &stem,
            &format!("{} — Sasaki Fig {fig}: {title}", vehicle.desc.name),
            &format!("{} / excitation [{unit}]", OUTPUTS[o]),
            &curves,
        )?;
        write_bode_csv(&stem.with_extension("csv"), &curves)?;
        write_bode_json(&stem.with_extension("json"), &curves)?;
    }
    let mut r = reductions(&p, &c);
    let st = crate::analysis::vehicle::static_ratios(&ss, &k)?;
    for (x, s) in r.iter_mut().zip(st) {
        x.static_ratio = Some(s);
    }
    Ok(r)
}

/// Text table of the reductions beside the paper's claim.
pub fn reduction_table(r: &[Reduction]) -> String {
    let mut o = String::from("resonance reductions (controlled peak / passive peak; Sasaki: 1/2-1/3 for Figs 9-11, cross responses reduced too):\n");
    for x in r {
        o += &format!(
            "  Fig {:>2} {:<46} passive peak {:>8.4} at {:>6.2} rad/s; controlled there {:.3}x, controlled peak {:>8.4} at {:>6.2} rad/s ({:.3}x)\n",
            x.figure, x.title, x.passive_peak.0, x.passive_peak.1, x.at_resonance, x.controlled_peak.0, x.controlled_peak.1, x.ratio
        );
    }
    if r.iter().any(|x| x.static_ratio.is_some()) {
        o += "static track offset: carbody displacement per unit offset, passive (omega -> 0) / controlled (omega = 0):\n";
        for x in r {
            if let Some((p, c)) = x.static_ratio {
                o += &format!("  Fig {:>2} {:.3} / {:.3}\n", x.figure, p, c);
            }
        }
    }
    o
}

/// Run `skyhook bode`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let vehicle = crate::model::load_vehicle(&args.model)?;
    let spec_path = args
        .spec
        .clone()
        .unwrap_or_else(|| crate::model::spec::default_spec_path(&args.model));
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(&vehicle.desc.name).join("bode"));
    let r = run_bode(
        &args.model,
        &spec_path,
        args.gains.as_deref(),
        &out,
        (args.omega_min, args.omega_max, args.points),
    )?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({"out": out, "reductions": r}))?
        );
    } else {
        print!("{}", reduction_table(&r));
        println!("plots and data written to {}", out.display());
    }
    Ok(ExitCode::SUCCESS)
}
