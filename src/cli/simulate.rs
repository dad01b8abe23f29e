//! `skyhook simulate CASE [--json] [--out DIR]` — one nonlinear run of a thesis case: metrics on
//! stdout (a table, or JSON with `--json`), trace CSV and plots under `out/<case-name>/`.
use crate::metrics;
use crate::physics::gas::{units, G0};
use crate::report::atomic::write_atomic_str;
use anyhow::Context;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `skyhook simulate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Case file (models/cases/*.json).
    pub case: PathBuf,
    /// Print the metrics as JSON.
    #[arg(long)]
    pub json: bool,
    /// Output directory (default `out/<case-name>/`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Do not write plots and trace (metrics only).
    #[arg(long)]
    pub no_plots: bool,
    /// Further cases whose acceleration PSD is drawn beside this one's (e.g. the ideal active
    /// case for Fig 4.2.7); repeatable.
    #[arg(long)]
    pub compare: Vec<PathBuf>,
}

/// Welch segment used for every PSD: 8192 samples at the 1 ms record interval (8.2 s, 0.12 Hz
/// resolution); with 50 % overlap the 20 s window holds three segments.
pub const PSD_SEGMENT: usize = 8192;

/// Run `skyhook simulate`.
pub fn run(a: Args) -> anyhow::Result<ExitCode> {
    let case = crate::sim::load_case(&a.case)?;
    let result = crate::sim::simulate(&case.plant, &case.settings)
        .with_context(|| format!("simulating {}", a.case.display()))?;
    let summary = metrics::summarize(&result, case.plant.hardware.as_ref());
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(&case.name));
    if !a.no_plots {
        let r = metrics::window_range(&result);
        let fs = 1.0 / case.settings.record_interval;
        let acc_g: Vec<f64> = result.trace.accel[r.clone()]
            .iter()
            .map(|v| v / G0)
            .collect();
        let psd = metrics::welch_psd(&acc_g, fs, PSD_SEGMENT);
        // passive reference for the PSD comparison (thesis Figs 4.2.5-4.2.7)
        // (the vehicle's own suspension: the semi-active cases' zero damper and the modified
        // spring are not the thesis's passive reference)
        let mut passive_plant = case.plant.clone();
        passive_plant.body = case.vehicle_body;
        passive_plant.controller = crate::sim::Controller::Passive;
        passive_plant.hardware = None;
        let passive = crate::sim::simulate(&passive_plant, &case.settings)?;
        let pr = metrics::window_range(&passive);
        let pacc: Vec<f64> = passive.trace.accel[pr].iter().map(|v| v / G0).collect();
        let mut others: Vec<(String, metrics::Psd)> = vec![];
        if let Some(p) = metrics::welch_psd(&pacc, fs, PSD_SEGMENT) {
            others.push(("passive".into(), p));
        }
        for file in &a.compare {
            let c = crate::sim::load_case(file)?;
            let r = crate::sim::simulate(&c.plant, &c.settings)
                .with_context(|| format!("simulating {}", file.display()))?;
            let w = metrics::window_range(&r);
            let acc: Vec<f64> = r.trace.accel[w].iter().map(|v| v / G0).collect();
            let cfs = 1.0 / c.settings.record_interval;
            if let Some(p) = metrics::welch_psd(&acc, cfs, PSD_SEGMENT) {
                others.push((c.name, p));
            }
        }
        crate::report::sim_plots::case_plots(&out, &case.name, &result, psd.as_ref(), &others)
            .with_context(|| format!("writing plots under {}", out.display()))?;
        // trace CSV
        let tr = &result.trace;
        let mut csv =
            String::from("t_s,yt_m,yc_m,accel_m_s2,stroke_m,force_n,desired_n,pa_pa,pb_pa\n");
        for i in 0..tr.t.len() {
            csv.push_str(&format!(
                "{:.4},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}\n",
                tr.t[i],
                tr.yt[i],
                tr.yc[i],
                tr.accel[i],
                tr.stroke[i],
                tr.force[i],
                tr.desired[i],
                tr.pa[i],
                tr.pb[i]
            ));
        }
        write_atomic_str(&out.join("trace.csv"), &csv)?;
    }
    let json = serde_json::json!({
        "case": case.name,
        "file": a.case.display().to_string(),
        "window_s": [result.window.0, result.window.1],
        "steps": result.steps,
        "valve_transitions": result.valve_transitions,
        "metrics": summary,
    });
    if !a.no_plots {
        write_atomic_str(&out.join("metrics.json"), &format!("{:#}\n", json))?;
    }
    if a.json {
        println!("{:#}", json);
    } else {
        println!("{} ({})", case.name, a.case.display());
        println!(
            "  window            {:.1}-{:.1} s",
            result.window.0, result.window.1
        );
        println!("  rms acceleration  {:.4} g", summary.rms_accel_g);
        println!("  peak acceleration {:.4} g", summary.peak_accel_g);
        println!(
            "  rms stroke        {:.4} in ({:.2} mm)",
            summary.rms_stroke_in,
            summary.rms_stroke_in * units::IN * 1e3
        );
        println!("  peak stroke       {:.4} in", summary.peak_stroke_in);
        if let (Some(f), Some((lo, hi))) = (summary.air_flow_scfm, summary.power_hp_per_car) {
            println!("  air flow          {:.2} scfm/truck", f);
            println!(
                "  compressor power  {:.1}-{:.1} hp/car (isothermal-isentropic; 2 trucks)",
                lo, hi
            );
            println!("  valve transitions {}", result.valve_transitions);
        }
        if !a.no_plots {
            println!("  output            {}", out.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Arguments of `skyhook step-test`.
#[derive(clap::Args, Debug)]
pub struct StepArgs {
    /// Output directory.
    #[arg(long, default_value = "out/step-test")]
    pub out: PathBuf,
    /// Polytropic exponent (the thesis matched its tests with 1, isothermal).
    #[arg(long, default_value_t = 1.0)]
    pub n: f64,
}

/// Run `skyhook step-test`: the Sec 3.4 filling and exhausting tests at 80, 100, 120 psig.
pub fn run_step_test(a: StepArgs) -> anyhow::Result<ExitCode> {
    use crate::report::sim_plots::{write_chart, Chart, Series};
    use crate::sim::step_test::{step_response, StepTest};
    if !(1.0..=1.4).contains(&a.n) {
        anyhow::bail!("--n {} outside [1, 1.4]", a.n);
    }
    let mut csv = String::from("test,supply_psig,t_s,p_psig\n");
    for filling in [true, false] {
        let name = if filling { "filling" } else { "exhausting" };
        let mut series = vec![];
        for psig in [80.0, 100.0, 120.0] {
            let mut st = StepTest::thesis(psig, filling);
            st.n = a.n;
            let tr = step_response(&st);
            for (t, p) in tr.iter().step_by(10) {
                csv.push_str(&format!("{name},{psig},{t:.4},{p:.3}\n"));
            }
            // time to 90 % of the final change
            let (p0, p1) = if filling { (0.0, psig) } else { (psig, 0.0) };
            let t90 = tr
                .iter()
                .find(|(_, p)| (p - p0).abs() >= 0.9 * (p1 - p0).abs())
                .map(|x| x.0);
            println!(
                "{name:10} {psig:5.0} psig: 90 % of the change at {}",
                t90.map(|t| format!("{:.3} s", t)).unwrap_or("> end".into())
            );
            series.push(Series {
                label: format!("{psig:.0} psig"),
                points: tr,
            });
        }
        write_chart(
            &a.out.join(name),
            &Chart {
                title: format!(
                    "Open-loop {name} step response (thesis Sec 3.4), 0.06 in², n = {}",
                    a.n
                ),
                x_label: "time, s".into(),
                y_label: "chamber pressure, psig".into(),
                series,
            },
        )?;
    }
    write_atomic_str(&a.out.join("step-test.csv"), &csv)?;
    println!("output {}", a.out.display());
    Ok(ExitCode::SUCCESS)
}
