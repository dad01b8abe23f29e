//! `skyhook sweep CASE` — the parametric studies of thesis Sec 4.3 (Figs 4.3.1–4.3.4): for each
//! hardware value the controller tuning is optimised (see `sim::sweep`), the points in parallel.
use crate::report::atomic::write_atomic_str;
use crate::report::sim_plots::{write_chart, Chart, Series};
use crate::sim::sweep::{run_point, Study, SweepPoint, SweepSettings};
use anyhow::Context;
use rayon::prelude::*;
use std::path::PathBuf;
use std::process::ExitCode;

/// Which studies to run.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum StudyArg {
    /// All four.
    All,
    /// Actuator bore (Fig 4.3.1).
    Diameter,
    /// Orifice area (Fig 4.3.2).
    OrificeArea,
    /// Opening delay (Fig 4.3.3).
    OpenDelay,
    /// Closing delay (Fig 4.3.4).
    CloseDelay,
}

/// Arguments of `skyhook sweep`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Base case (an on_off case, e.g. models/cases/active-baseline.json).
    pub case: PathBuf,
    /// Which study.
    #[arg(long, value_enum, default_value_t = StudyArg::All)]
    pub study: StudyArg,
    /// Optimiser evaluations per point.
    #[arg(long, default_value_t = 60)]
    pub evaluations: usize,
    /// Output directory (default out/sweep-CASE/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the results as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Run `skyhook sweep`.
pub fn run(a: Args) -> anyhow::Result<ExitCode> {
    let case = crate::sim::load_case(&a.case)?;
    if !matches!(case.plant.controller, crate::sim::Controller::OnOff(_)) {
        anyhow::bail!("{}: sweep needs an on_off case", a.case.display());
    }
    let studies: Vec<Study> = match a.study {
        StudyArg::All => Study::ALL.to_vec(),
        StudyArg::Diameter => vec![Study::Diameter],
        StudyArg::OrificeArea => vec![Study::OrificeArea],
        StudyArg::OpenDelay => vec![Study::OpenDelay],
        StudyArg::CloseDelay => vec![Study::CloseDelay],
    };
    let settings = SweepSettings {
        evaluations: a.evaluations,
        ..SweepSettings::default()
    };
    let jobs: Vec<(Study, f64)> = studies
        .iter()
        .flat_map(|s| s.values().into_iter().map(move |v| (*s, v)))
        .collect();
    let bar = indicatif::ProgressBar::new(jobs.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} points {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let results: Vec<Result<(Study, SweepPoint), crate::sim::SimError>> = jobs
        .par_iter()
        .map(|&(s, v)| {
            let r = run_point(&case.plant, s, v, &settings, &case.settings).map(|p| (s, p));
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();
    let mut by_study: Vec<(Study, Vec<SweepPoint>)> =
        studies.iter().map(|s| (*s, vec![])).collect();
    for r in results {
        let (s, p) = r.context("sweep point")?;
        if let Some(e) = by_study.iter_mut().find(|e| e.0 == s) {
            e.1.push(p);
        }
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(format!("sweep-{}", case.name)));
    let json = serde_json::json!({
        "case": case.name,
        "stroke_limit_in": settings.stroke_limit / crate::physics::gas::units::IN,
        "evaluations_per_point": settings.evaluations,
        "scoring_run_s": settings.scoring.duration,
        "scoring_transient_s": settings.scoring.transient,
        "studies": by_study.iter().map(|(s, p)| serde_json::json!({"study": s, "axis": s.label(), "points": p})).collect::<Vec<_>>(),
    });
    write_atomic_str(&out.join("sweep.json"), &format!("{:#}\n", json))?;
    for (s, pts) in &by_study {
        let mut csv = String::from("value,rms_accel_g,rms_stroke_in,air_flow_scfm,k1_lbf_s2_in,k2_lbf_s_in,lead_s,dead_zone_lbf\n");
        for p in pts {
            csv.push_str(&format!(
                "{},{:.5},{:.5},{:.3},{:.4},{:.2},{:.5},{:.2}\n",
                p.value,
                p.summary.rms_accel_g,
                p.summary.rms_stroke_in,
                p.summary.air_flow_scfm.unwrap_or(f64::NAN),
                p.k1_lbf_s2_in,
                p.k2_lbf_s_in,
                p.lead_s,
                p.dead_zone_lbf
            ));
        }
        write_atomic_str(&out.join(format!("{}.csv", s.name())), &csv)?;
        let curve = |f: &dyn Fn(&SweepPoint) -> f64| Series {
            label: s.name().into(),
            points: pts.iter().map(|p| (p.value, f(p))).collect(),
        };
        for (stem, ylabel, ser) in [
            (
                "accel",
                "rms acceleration, g",
                curve(&|p| p.summary.rms_accel_g),
            ),
            (
                "stroke",
                "rms stroke, in",
                curve(&|p| p.summary.rms_stroke_in),
            ),
            (
                "flow",
                "average air flow, scfm/truck",
                curve(&|p| p.summary.air_flow_scfm.unwrap_or(f64::NAN)),
            ),
        ] {
            write_chart(
                &out.join(format!("{}-{}", s.name(), stem)),
                &Chart {
                    title: format!("{} vs {}", ylabel, s.label()),
                    x_label: s.label().into(),
                    y_label: ylabel.into(),
                    series: vec![ser],
                },
            )?;
        }
    }
    if a.json {
        println!("{:#}", json);
    } else {
        for (s, pts) in &by_study {
            println!("{} ({})", s.name(), s.label());
            println!(
                "  {:>8} {:>9} {:>9} {:>8} {:>7} {:>7} {:>7} {:>7}",
                "value", "rms g", "rms in", "scfm", "K1", "K2", "T s", "Fr lbf"
            );
            for p in pts {
                println!(
                    "  {:>8} {:>9.4} {:>9.4} {:>8.2} {:>7.2} {:>7.0} {:>7.4} {:>7.0}",
                    p.value,
                    p.summary.rms_accel_g,
                    p.summary.rms_stroke_in,
                    p.summary.air_flow_scfm.unwrap_or(f64::NAN),
                    p.k1_lbf_s2_in,
                    p.k2_lbf_s_in,
                    p.lead_s,
                    p.dead_zone_lbf
                );
            }
        }
        println!("output {}", out.display());
    }
    Ok(ExitCode::SUCCESS)
}
