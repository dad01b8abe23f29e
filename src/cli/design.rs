//! `skyhook design MODEL [--spec SPEC]` — the main job: the whole pipeline into `out/<model>/`.
use crate::linear::{assemble, passive_modes};
use crate::model::load_vehicle;
use crate::report::atomic::write_atomic_str;
use anyhow::Context;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `skyhook design`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example:\n  skyhook design models/sasaki-pneumatic.json\n\nWrites into out/MODEL/: the state-space model, its passive modes, the LQR gain files\n(JSON and C header) and the check report. Exit code 0 when every check holds, 1 when a\ncheck fails, 2 on bad input."
)]
pub struct Args {
    /// Vehicle model file (default pipeline model: models/sasaki-pneumatic.json).
    #[arg(default_value = "models/sasaki-pneumatic.json")]
    pub model: PathBuf,
    /// Controller spec (default: the model's NAME.spec.json beside it).
    #[arg(long)]
    pub spec: Option<PathBuf>,
    /// Output folder (default: out/MODEL).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Run `skyhook design`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let vehicle = load_vehicle(&args.model)?;
    let spec_path = args
        .spec
        .clone()
        .unwrap_or_else(|| crate::model::spec::default_spec_path(&args.model));
    let spec = crate::model::spec::load_spec(&spec_path)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(&vehicle.desc.name));
    // 1. linear model at the spec's speed
    let opts = crate::synth::assembly_options(&spec);
    let ss = assemble(&vehicle, &opts)
        .with_context(|| format!("{}: cannot assemble", args.model.display()))?;
    let modes = passive_modes(&ss)?;
    write_atomic_str(&out.join("statespace.json"), &ss.to_json())?;
    write_atomic_str(&out.join("modes.txt"), &super::model::summary(&ss, &modes))?;
    println!(
        "{}: linear model {}x{} (B {} inputs), passive modes -> {}",
        vehicle.desc.name,
        ss.a.nrows(),
        ss.a.ncols(),
        ss.b.ncols(),
        out.join("modes.txt").display()
    );
    // 2. LQR synthesis → gain files
    let (synth, gains) = super::synth::synthesize_to(&args.model, Some(&spec_path))?;
    write_atomic_str(&out.join("gains.json"), &gains.to_json())?;
    write_atomic_str(&out.join("gains.h"), &gains.to_c_header())?;
    let summary = super::synth::summary(&synth);
    write_atomic_str(&out.join("synthesis.txt"), &summary)?;
    println!("{}", summary.lines().take(3).collect::<Vec<_>>().join("\n"));
    println!(
        "gain files -> {} and gains.h",
        out.join("gains.json").display()
    );
    // 3. frequency responses of the test plant (Figs 9-13), when the model has the track inputs
    if ss.disturbance("track.z0").is_some() {
        let r = super::bode::run_bode(
            &args.model,
            &spec_path,
            None,
            &out.join("bode"),
            (1.0, 100.0, 600),
        )?;
        let table = super::bode::reduction_table(&r);
        write_atomic_str(&out.join("bode").join("reductions.txt"), &table)?;
        print!("{table}");
    }
    // 4. checks over the speed grid
    let rep = super::check::run_check(&args.model, &spec_path, None)?;
    let table = super::check::table(&rep);
    write_atomic_str(&out.join("check.txt"), &table)?;
    write_atomic_str(
        &out.join("check.json"),
        &(serde_json::to_string_pretty(&rep)? + "\n"),
    )?;
    println!(
        "{}",
        table
            .lines()
            .filter(|l| l.starts_with("PASS") || l.starts_with("FAIL"))
            .collect::<Vec<_>>()
            .join("\n")
    );
    println!("check report -> {}", out.join("check.txt").display());
    // 5. validation on the nonlinear plant (7-DOF vehicles with track inputs)
    if ss.disturbance("track.z0").is_some() {
        let v = super::validate::run_validate(
            &args.model,
            Some(&spec_path),
            &out.join("validate"),
            30,
            &crate::sim::validation::ValidationSettings::default(),
        )?;
        let text = super::validate::summary(&v);
        write_atomic_str(&out.join("validate").join("summary.txt"), &text)?;
        print!("{text}");
    }
    Ok(if rep.passed() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
