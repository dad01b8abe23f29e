//! Command-line interface: one file per subcommand, each a thin layer over one library call.
//!
//! Exit codes (documented in the README): 0 success and every check held; 1 the run completed but a
//! check failed; 2 bad input (file, field or value) or any other error.
use clap::{Parser, Subcommand};
use std::process::ExitCode;

pub mod bode;
pub mod care;
pub mod check;
pub mod design;
pub mod fit_disturbance;
pub mod model;
pub mod simulate;
pub mod sweep;
pub mod synth;
pub mod validate;

/// skyhook — design optimal active-suspension controllers for railway vehicles and prove them.
#[derive(Parser, Debug)]
#[command(name = "skyhook", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands, in pipeline order.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// The main job: model → synthesis → checks → gain files and plots, into out/MODEL/.
    Design(design::Args),
    /// Assemble a vehicle's linear state-space model; print its signals and passive modes.
    Model(model::Args),
    /// LQR gains for a vehicle from a spec, into a gain file (JSON or C header).
    Synth(synth::Args),
    /// Stability, margins and robustness over running speed against the spec's thresholds (exit 1 on failure).
    Check(check::Args),
    /// Frequency responses of the test plant (Sasaki Figs 9-13), passive vs controlled: CSV, JSON, SVG, PNG.
    Bode(bode::Args),
    /// Validate the gains on the nonlinear 7-DOF plant: virtual test plant (Figs 9-13), control cut-off (Fig 7), random track (ride indices, strokes, air consumption and power), with the paper's sensors by default.
    Validate(validate::Args),
    /// Solve a continuous-time algebraic Riccati equation (generic: A, B, Q, R, N from JSON).
    Care(care::CareArgs),
    /// Solve a discrete-time algebraic Riccati equation (generic: A, B, Q, R, N from JSON).
    Dare(care::CareArgs),
    /// Simulate a thesis case (models/cases/*.json): metrics on stdout, plots under out/.
    Simulate(simulate::Args),
    /// Fit the 9-sine truck input to the thesis's passive figures (Table 4.1).
    FitDisturbance(fit_disturbance::Args),
    /// Parametric studies of the pneumatic hardware with optimised tuning (thesis Sec 4.3).
    Sweep(sweep::Args),
    /// The blocked-actuator filling/exhausting step tests of thesis Sec 3.4.
    StepTest(simulate::StepArgs),
}

/// Run one parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Design(a) => design::run(a),
        Command::Model(a) => model::run(a),
        Command::Synth(a) => synth::run(a),
        Command::Check(a) => check::run(a),
        Command::Bode(a) => bode::run(a),
        Command::Validate(a) => validate::run(a),
        Command::Care(a) => care::run_care(a),
        Command::Dare(a) => care::run_dare(a),
        Command::Simulate(a) => simulate::run(a),
        Command::FitDisturbance(a) => fit_disturbance::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::StepTest(a) => simulate::run_step_test(a),
    }
}
