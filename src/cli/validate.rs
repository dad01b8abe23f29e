//! `skyhook validate MODEL [--spec SPEC] [--out DIR] [--points N] [--mean-flow] [--adhesion MU]
//! [--no-wheelbase-filter] [--json]` — the gains on the nonlinear 7-DOF plant: a virtual
//! rolling-stock test plant (Sasaki Figs 9–13), the control cut-off experiment (Fig 7) and a
//! random-track run with ride indices, air consumption and power.
use crate::report::plot::{Figure, Panel, Series, XScale, YScale};
use crate::sim::validation::{
    cut_off_experiment, test_plant_sweep, SweepPoint, ValidationSettings,
};
use anyhow::Context;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `skyhook validate`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example:\n  skyhook validate models/sasaki-pneumatic.json\n\nEach excitation frequency is run to steady state on the nonlinear plant (PWM valve sets with\ndelays, or their mean flow with --mean-flow, or flow valves with lag and limit; orifice flow,\nchamber air or Boyle accumulators, bump stops) under the sampled gain Kd with zero-order hold;\nthe measured amplitude ratios are plotted over the linear passive and controlled curves. The\ncut-off run switches the controller off mid-run. The 60 s random-track run (ERRI B176 low,\nwheelbase-filtered) compares passive and controlled, PWM and mean flow, nonlinear and linear,\nand reports the air consumption (scfm, NL/min, compressor power) or the hydraulic power."
)]
pub struct Args {
    /// Vehicle model file.
    pub model: PathBuf,
    /// Controller spec (default: NAME.spec.json beside the model).
    #[arg(long)]
    pub spec: Option<PathBuf>,
    /// Output folder (default: out/MODEL/validate).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Number of excitation frequencies (log-spaced, 1–30 rad/s).
    #[arg(long, default_value_t = 30)]
    pub points: usize,
    /// Drive the pneumatic actuators by the mean-flow valve model instead of the PWM valve sets
    /// with their delays (to see what the PWM hardware changes).
    #[arg(long)]
    pub mean_flow: bool,
    /// How the digital controller obtains its state: `exact` (the plant's state, no sensors),
    /// `paper` (Sasaki's three accelerometers integrated digitally with a 0.1 Hz drift-removing
    /// high pass, four stroke sensors, actuator pressure transducers) or `kalman` (the same
    /// sensors into a steady-state Kalman filter). See README "Measurements".
    #[arg(long, value_enum, default_value_t = crate::sim::sensors::MeasurementKind::default())]
    pub measurement: crate::sim::sensors::MeasurementKind,
    /// Simulated sensor noise as a multiple of the nominal levels (accelerometer 2e-3 m/s²,
    /// stroke 0.05 mm, force 25 N rms per sample); 0 switches it off.
    #[arg(long, default_value_t = 1.0)]
    pub sensor_noise: f64,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 0)]
    pub noise_seed: u64,
    /// Corner of the paper's drift-removing double integrator, Hz.
    #[arg(long, default_value_t = crate::sim::sensors::DEFAULT_CORNER_HZ)]
    pub integrator_corner: f64,
    /// Saturate each wheel-rail contact's creep force at MU times its static normal load
    /// (Shen-Hedrick-Elkins cubic); default: linear Kalker creep.
    #[arg(long, value_name = "MU")]
    pub adhesion: Option<f64>,
    /// Random track: feed the truck the irregularity under its centre instead of the mean of
    /// its two wheelsets' inputs (the wheelbase filter).
    #[arg(long)]
    pub no_wheelbase_filter: bool,
    /// JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Result of a validation run.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Validation {
    /// How the sampled controller obtained its state.
    pub measurement: crate::sim::sensors::MeasurementKind,
    /// Simulated sensor noise, multiple of the nominal levels.
    pub sensor_noise: f64,
    /// Test-plant sweep.
    pub sweep: Vec<SweepPoint>,
    /// Per figure: (figure, linear peak ratio, nonlinear peak ratio) controlled/passive.
    pub reductions: Vec<(u32, f64, f64)>,
    /// Fig 7: carbody vertical amplitude before and after the cut-off, and their ratio.
    pub cut_off: (f64, f64, f64),
    /// 60 s of random track (ERRI B176 low) at the design speed: passive against controlled,
    /// nonlinear against the linear prediction.
    pub random_track: crate::sim::validation::RandomTrack,
}

/// Run the validation and write its files.
pub fn run_validate(
    model: &std::path::Path,
    spec: Option<&std::path::Path>,
    out: &std::path::Path,
    points: usize,
    st: &ValidationSettings,
) -> anyhow::Result<Validation> {
    if let Some(mu) = st.adhesion {
        if !(mu.is_finite() && mu > 0.0) {
            anyhow::bail!("--adhesion {mu}: the adhesion coefficient must be finite and > 0");
        }
    }
    let (s, _) = super::synth::synthesize_to(model, spec)?;
    if !crate::analysis::vehicle::has_track_inputs(&s.problem.ss) {
        anyhow::bail!("{}: the model has no track inputs (track.z0, track.z0.rate, track.y0, track.phi0, track.phi0.rate): validate drives the rolling-stock test plant; for the thesis's 1-DOF model use `skyhook simulate`", model.display());
    }
    if points < 2 {
        anyhow::bail!("--points {points}: need at least 2 frequencies");
    }
    let st = *st;
    // bad measurement settings fail here, before the long runs
    crate::sim::validation::controller_for(&s, &st).map_err(|e| anyhow::anyhow!("{e}"))?;
    let omegas: Vec<f64> = (0..points)
        .map(|i| 30f64.powf(i as f64 / (points - 1) as f64))
        .collect();
    let sweep = test_plant_sweep(&s, &omegas, &st).map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut reductions = Vec::new();
    let mut csv = String::from("figure,omega_rad_s,linear_passive,linear_controlled,nonlinear_passive,nonlinear_controlled\n");
    for p in &sweep {
        csv += &format!(
            "{},{},{},{},{},{}\n",
            p.figure,
            p.omega,
            p.linear_passive,
            p.linear_controlled,
            p.nonlinear_passive,
            p.nonlinear_controlled
        );
    }
    crate::report::atomic::write_atomic_str(&out.join("test-plant.csv"), &csv)?;
    for &(fig, _, _, title) in crate::analysis::vehicle::FIGURES.iter() {
        let pts: Vec<&SweepPoint> = sweep.iter().filter(|p| p.figure == fig).collect();
        let col = |f: &dyn Fn(&SweepPoint) -> f64| pts.iter().map(|p| f(p)).collect::<Vec<_>>();
        let x = col(&|p| p.omega);
        let max = |v: &[f64]| v.iter().cloned().fold(0.0, f64::max);
        let (lp, lc, np, nc) = (
            col(&|p| p.linear_passive),
            col(&|p| p.linear_controlled),
            col(&|p| p.nonlinear_passive),
            col(&|p| p.nonlinear_controlled),
        );
        reductions.push((fig, max(&lc) / max(&lp), max(&nc) / max(&np)));
        let series = vec![
            Series {
                name: "linear, passive".into(),
                x: x.clone(),
                y: lp,
                markers: false,
            },
            Series {
                name: "linear, LQR (ideal actuator)".into(),
                x: x.clone(),
                y: lc,
                markers: false,
            },
            Series {
                name: "nonlinear plant, passive".into(),
                x: x.clone(),
                y: np,
                markers: true,
            },
            Series {
                name: "nonlinear plant, sampled LQR + hardware".into(),
                x,
                y: nc,
                markers: true,
            },
        ];
        let panel = Panel {
            title: format!(
                "{} — Sasaki Fig {fig}: {title} (virtual test plant)",
                s.problem.vehicle.desc.name
            ),
            x_label: "frequency ω (rad/s)".into(),
            y_label: "displacement / excitation amplitude (ratio)".into(),
            x_scale: XScale::Log,
            y_scale: YScale::Log,
            series,
        };
        Figure::new(vec![panel])
            .write(&out.join(format!("fig{fig:02}-test-plant")))
            .map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    // Fig 7: control cut off mid-run (vertical, 1.0 Hz, 5 mm)
    let (tr, before, after) =
        cut_off_experiment(&s, 1.0, 5e-3, 30.0, 60.0, &st).map_err(|e| anyhow::anyhow!("{e}"))?;
    let stride = (tr.t.len() / 4000).max(1);
    let pick = |v: &[f64]| {
        v.iter()
            .step_by(stride)
            .map(|z| z * 1e3)
            .collect::<Vec<_>>()
    };
    let panel = Panel {
        title: format!(
            "{} — Sasaki Fig 7: control cut off at 30 s (vertical excitation 1.0 Hz, 5 mm)",
            s.problem.vehicle.desc.name
        ),
        x_label: "time (s)".into(),
        y_label: "carbody vertical displacement (mm)".into(),
        x_scale: XScale::Linear,
        y_scale: YScale::Linear,
        series: vec![Series {
            name: "carbody.z".into(),
            x: tr.t.iter().step_by(stride).copied().collect(),
            y: pick(&tr.z),
            markers: false,
        }],
    };
    Figure::new(vec![panel])
        .write(&out.join("fig07-cut-off"))
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let random_track = crate::sim::validation::random_track(&s, 0, 10.0, 60.0, &st)
        .map_err(|e| anyhow::anyhow!("random track: {e}"))?;
    let v = Validation {
        measurement: st.measurement,
        sensor_noise: st.sensor_noise,
        sweep,
        reductions,
        cut_off: (before, after, after / before),
        random_track,
    };
    crate::report::atomic::write_atomic_str(
        &out.join("validation.json"),
        &(serde_json::to_string_pretty(&v)? + "\n"),
    )
    .context("cannot write validation.json")?;
    Ok(v)
}

/// Text summary.
pub fn summary(v: &Validation) -> String {
    let mut o = format!("virtual test plant (nonlinear plant, sampled LQR with ZOH, measurement: {}, sensor noise {}x nominal) — peak reductions controlled/passive:\n", v.measurement.name(), v.sensor_noise);
    for (fig, l, n) in &v.reductions {
        o += &format!("  Fig {fig:>2}: linear (ideal loop) {l:.3}, nonlinear hardware {n:.3}\n");
    }
    o += &format!(
        "Fig 7 cut-off: carbody vertical amplitude {:.3} mm with control, {:.3} mm after the cut: {:.2}x (paper: about 3x)\n",
        v.cut_off.0 * 1e3,
        v.cut_off.1 * 1e3,
        v.cut_off.2
    );
    let r = &v.random_track;
    o += &format!(
        "random track ({}) at {:.1} m/s, {:.0} s; nonlinear LQR runs on the {} measurement, the linear prediction on the exact state:\n",
        r.track,
        r.speed,
        r.duration,
        v.measurement.name()
    );
    if let Some(mu) = r.adhesion {
        o += &format!("  creep saturated at the adhesion limit, mu = {mu}\n");
    }
    o += "                                 rms acc z   rms acc y  rms roll acc  Sperling z  Sperling y  Wb rms    Wd rms    stroke rms  stroke peak\n";
    let main = format!("nonlinear LQR, {}", r.hardware);
    let mut rows = vec![
        ("nonlinear passive".to_string(), &r.nonlinear_passive),
        (main, &r.nonlinear_controlled),
    ];
    if let Some(m) = &r.nonlinear_controlled_mean_flow {
        rows.push(("nonlinear LQR, mean flow".into(), m));
    }
    rows.push(("linear passive".into(), &r.linear_passive));
    rows.push(("linear LQR".into(), &r.linear_controlled));
    for (name, f) in rows {
        o += &format!(
            "  {name:<30} {:>9.4}   {:>9.4}   {:>9.4}    {:>8.3}    {:>8.3}   {:>7.4}   {:>7.4}   {:>8.2} mm  {:>7.2} mm\n",
            f.rms_acc[0], f.rms_acc[1], f.rms_acc[2], f.sperling[0], f.sperling[1], f.weighted_rms[0], f.weighted_rms[1], f.stroke_rms_peak[0] * 1e3, f.stroke_rms_peak[1] * 1e3
        );
    }
    o += "  (accelerations in m/s^2 and rad/s^2; Sperling Wz and EN 12299 weightings from metrics::ride)\n";
    for c in &r.consumption {
        if c.air_mass_flow_kg_s > 0.0 {
            o += &format!(
                "  air, {}: {:.2} g/s = {:.1} scfm (101.325 kPa, 20 C) = {:.0} NL/min (0 C) per truck; compressor {:.2} kW isothermal .. {:.2} kW isentropic per truck = {:.1} .. {:.1} hp/car\n",
                c.hardware,
                c.air_mass_flow_kg_s * 1e3,
                c.free_air_scfm,
                c.free_air_normal_l_min,
                c.compressor_power_w[0] * 1e-3,
                c.compressor_power_w[1] * 1e-3,
                c.compressor_power_hp_per_car[0],
                c.compressor_power_hp_per_car[1]
            );
        }
        if c.hydraulic_supply_power_w > 0.0 {
            o += &format!(
                "  hydraulic, {}: supply power (p_s - p_atm)|Q| {:.2} kW per truck\n",
                c.hardware,
                c.hydraulic_supply_power_w * 1e-3
            );
        }
        o += &format!(
            "  actuators, {}: mechanical power {:.3} kW net, {:.3} kW |f v| per truck\n",
            c.hardware,
            c.actuator_power_w[0] * 1e-3,
            c.actuator_power_w[1] * 1e-3
        );
    }
    o
}

/// Run `skyhook validate`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let vehicle = crate::model::load_vehicle(&args.model)?;
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("out")
            .join(&vehicle.desc.name)
            .join("validate")
    });
    let v = run_validate(
        &args.model,
        args.spec.as_deref(),
        &out,
        args.points,
        &ValidationSettings {
            pwm: !args.mean_flow,
            measurement: args.measurement,
            sensor_noise: args.sensor_noise,
            noise_seed: args.noise_seed,
            corner_hz: args.integrator_corner,
            adhesion: args.adhesion,
            wheelbase_filter: !args.no_wheelbase_filter,
            ..Default::default()
        },
    )?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        print!("{}", summary(&v));
        println!("plots and data written to {}", out.display());
    }
    Ok(ExitCode::SUCCESS)
}
