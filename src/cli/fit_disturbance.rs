//! `skyhook fit-disturbance` — fit the 9-sine truck input to the passive row of Table 4.1
//! (rms 0.070 g, 0.64 in; seed for the peaks 0.170 g, 1.430 in) and write the disturbance file.
use crate::model::Scalar;
use crate::report::atomic::write_atomic_str;
use crate::sim::case::{body_from_vehicle, DisturbanceFile, FitRecord};
use crate::sim::fit::*;
use crate::sim::SimSettings;
use anyhow::Context;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `skyhook fit-disturbance`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Vehicle file.
    #[arg(long, default_value = "models/amcoach-lateral.json")]
    pub vehicle: PathBuf,
    /// Lowest frequency f0 of the nine sines, Hz.
    #[arg(long, default_value_t = 0.5)]
    pub f0: f64,
    /// Seeds tried for the peak match (0..N).
    #[arg(long, default_value_t = 64)]
    pub seeds: u64,
    /// Simulated time of the passive runs, s (as the cases).
    #[arg(long, default_value_t = 25.0)]
    pub duration: f64,
    /// Unmeasured transient, s.
    #[arg(long, default_value_t = 5.0)]
    pub transient: f64,
    /// Output file.
    #[arg(long, default_value = "models/cases/thesis-disturbance.json")]
    pub out: PathBuf,
}

/// Run `skyhook fit-disturbance`.
pub fn run(a: Args) -> anyhow::Result<ExitCode> {
    if !(a.f0.is_finite() && a.f0 > 0.0) {
        anyhow::bail!("--f0 {} must be a positive frequency in Hz", a.f0);
    }
    if !(a.duration.is_finite() && a.transient >= 0.0 && a.transient < a.duration) {
        anyhow::bail!(
            "need 0 <= --transient ({}) < --duration ({})",
            a.transient,
            a.duration
        );
    }
    let vehicle = crate::model::load_vehicle(&a.vehicle)?;
    let body = body_from_vehicle(&vehicle)?;
    let settings = SimSettings {
        step: 5e-4,
        duration: a.duration,
        transient: a.transient,
        record_interval: 1e-3,
    };
    let fit = fit_disturbance(&body, a.f0, a.seeds, &settings)?;
    let f = fit.family;
    let sq = |value: f64, unit: &str, source: &str| Scalar {
        value,
        unit: unit.into(),
        source: source.into(),
    };
    let file = DisturbanceFile {
        name: "thesis-disturbance".into(),
        description: format!(
            "Cho's 9-sine truck lateral displacement (thesis Sec 2.4.1) in the family f_i = f0*2^(3i/8), A_i = a0*(f_i/f0)^(-p), phases ChaCha8(seed) uniform on [0, 2pi); written by `skyhook fit-disturbance --f0 {} --seeds {} --duration {} --transient {}`",
            a.f0, a.seeds, a.duration, a.transient
        ),
        f0: sq(f.f0, "Hz", "CHOICE: three octaves 0.5-4 Hz cover the 0.5-2 Hz band of measured Amcoach lateral accelerations (thesis Sec 1.3, Hedrick et al.) and the 1 Hz secondary mode"),
        a0: sq(f.a0, "m", "FIT: passive rms stroke 0.64 in (Table 4.1), exact steady-state rms of the linear passive model"),
        p: sq(f.p, "1", "FIT: passive rms acceleration 0.070 g (Table 4.1), with a0 refitted for each p"),
        seed: f.seed,
        fit: FitRecord {
            method: "a0 and p: bisection on the frequency-domain rms (sum |H|^2 A^2/2, phase-free); seed: the one of 0..seeds_tried whose simulated passive run (the cases' 5 s transient and 25 s duration, RK4 0.5 ms) best matches the Sec 4.2 peaks (least squares of relative errors)".into(),
            target_rms_accel_g: TARGET_RMS_ACCEL_G,
            target_rms_stroke_in: TARGET_RMS_STROKE_IN,
            target_peak_accel_g: TARGET_PEAK_ACCEL_G,
            target_peak_stroke_in: TARGET_PEAK_STROKE_IN,
            steady_rms_accel_g: fit.steady.0,
            steady_rms_stroke_in: fit.steady.1,
            simulated_rms_accel_g: fit.simulated.rms_accel_g,
            simulated_rms_stroke_in: fit.simulated.rms_stroke_in,
            simulated_peak_accel_g: fit.simulated.peak_accel_g,
            simulated_peak_stroke_in: fit.simulated.peak_stroke_in,
            seeds_tried: fit.seeds,
        },
    };
    write_atomic_str(&a.out, &file.to_json())
        .with_context(|| format!("writing {}", a.out.display()))?;
    println!(
        "f0 {} Hz, a0 {:.4} in, p {:.4}, seed {}: steady rms {:.4} g / {:.4} in; simulated rms {:.4} g / {:.4} in, peaks {:.4} g / {:.4} in -> {}",
        f.f0,
        f.a0 / 0.0254,
        f.p,
        f.seed,
        fit.steady.0,
        fit.steady.1,
        fit.simulated.rms_accel_g,
        fit.simulated.rms_stroke_in,
        fit.simulated.peak_accel_g,
        fit.simulated.peak_stroke_in,
        a.out.display()
    );
    Ok(ExitCode::SUCCESS)
}
