//! `skyhook model FILE` — assemble a vehicle's linear model; print its signals and passive modes.
use crate::linear::{assemble, passive_modes, AssemblyOptions, PneumaticInputs, StateSpace};
use crate::model::load_vehicle;
use anyhow::Context;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `skyhook model`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Examples:\n  skyhook model models/sasaki-pneumatic.json\n  skyhook model models/sasaki-pneumatic.json --speed 20 --actuators 3 --export out/ss.json\n\nThe export holds A, B, D (xdot = A x + B u + D w; D is the disturbance matrix) and C, Du, Dw\n(y = C x + Du u + Dw w) as lists of rows, with the names and SI units of every signal."
)]
pub struct Args {
    /// Vehicle model file (JSON, SI units; see models/README.md).
    pub file: PathBuf,
    /// Running speed in m/s (default: the file's design speed). Creep scales with 1/V.
    #[arg(long, allow_negative_numbers = true)]
    pub speed: Option<f64>,
    /// Pneumatic inputs: 6 = one equivalent duty per chamber (B 17×6), 3 = one combined duty per
    /// actuator (B 17×3). Ignored for other actuator kinds.
    #[arg(long, default_value_t = 6, value_parser = clap::value_parser!(u8).range(3..=6))]
    pub actuators: u8,
    /// Write the state-space model as JSON to this path.
    #[arg(long)]
    pub export: Option<PathBuf>,
    /// Print the summary as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Build the assembly options from the arguments.
pub fn options(speed: Option<f64>, actuators: u8) -> AssemblyOptions {
    AssemblyOptions {
        speed,
        pneumatic_inputs: if actuators == 3 {
            PneumaticInputs::Combined
        } else {
            PneumaticInputs::PerChamber
        },
        creep: true,
    }
}

/// Run `skyhook model`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let vehicle = load_vehicle(&args.file)?;
    let ss = assemble(&vehicle, &options(args.speed, args.actuators))
        .with_context(|| format!("{}: cannot assemble the linear model", args.file.display()))?;
    let modes = passive_modes(&ss)?;
    // Critical speed (creep models): searched up to 4x the top of the running range.
    let critical = match vehicle.speed_range() {
        Some((lo, hi)) if !vehicle.desc.creep.is_empty() => {
            let o = options(None, args.actuators);
            crate::linear::stability::critical_speed(&vehicle, &o, 0.25 * lo, 4.0 * hi)?
                .map(|v| (v, 4.0 * hi))
                .map(Some)
                .unwrap_or(Some((f64::NAN, 4.0 * hi)))
        }
        _ => None,
    };
    if let Some(path) = &args.export {
        crate::report::atomic::write_atomic_str(path, &ss.to_json())
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if args.json {
        let v = serde_json::json!({
            "model": ss.model,
            "speed": ss.speed,
            "dimensions": {"A": [ss.a.nrows(), ss.a.ncols()], "B": [ss.b.nrows(), ss.b.ncols()], "D": [ss.d.nrows(), ss.d.ncols()], "C": [ss.c.nrows(), ss.c.ncols()]},
            "states": ss.states, "inputs": ss.inputs, "disturbances": ss.disturbances, "outputs": ss.outputs,
            "modes": modes,
            "speed_range": vehicle.speed_range(),
            "critical_speed": critical.and_then(|(v, _)| v.is_finite().then_some(v)),
            "critical_speed_searched_up_to": critical.map(|(_, hi)| hi),
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        print!("{}", summary(&ss, &modes));
        if let Some((v, hi)) = critical {
            let (lo, top) = vehicle.speed_range().unwrap_or((0.0, 0.0));
            if v.is_finite() {
                println!("critical speed (passive): {v:.2} m/s ({:.0} km/h); running range {lo}-{top} m/s", v * 3.6);
            } else {
                println!("critical speed (passive): above {hi:.0} m/s (searched); running range {lo}-{top} m/s");
            }
        }
        if let Some(path) = &args.export {
            println!("state-space model written to {}", path.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn signals(title: &str, s: &[crate::linear::Signal]) -> String {
    let mut out = format!("{title} ({}):\n", s.len());
    for (i, sig) in s.iter().enumerate() {
        out += &format!(
            "  {:>3}  {:<28} {:<8} {}\n",
            i + 1,
            sig.name,
            sig.unit,
            sig.description
        );
    }
    out
}

/// Human-readable summary: dimensions, signals, passive modes.
pub fn summary(ss: &StateSpace, modes: &[crate::linear::Mode]) -> String {
    let mut out = format!(
        "model {}  speed {}\nA {}x{}  B {}x{}  D {}x{}  C {}x{}\n\n",
        ss.model,
        ss.speed
            .map(|v| format!("{v:.2} m/s ({:.0} km/h)", v * 3.6))
            .unwrap_or("-".into()),
        ss.a.nrows(),
        ss.a.ncols(),
        ss.b.nrows(),
        ss.b.ncols(),
        ss.d.nrows(),
        ss.d.ncols(),
        ss.c.nrows(),
        ss.c.ncols()
    );
    out += &signals("states", &ss.states);
    out += &signals("inputs", &ss.inputs);
    out += &signals("disturbances", &ss.disturbances);
    out += &format!("outputs ({}): ", ss.outputs.len());
    out += &ss
        .outputs
        .iter()
        .map(|o| o.name.as_str())
        .collect::<Vec<_>>()
        .join(", ");
    out += "\n\npassive modes (valves closed):\n   freq [Hz]   damping   eigenvalue                 dominant (share)\n";
    for m in modes {
        let kind = if m.integrator {
            "  (integrator: trapped air/oil)"
        } else {
            ""
        };
        out += &format!(
            "  {:>9.3}  {:>8.3}   {:>10.4} {:+10.4}i   {} ({:.0}%){kind}\n",
            m.frequency_hz,
            m.damping_ratio,
            m.re,
            m.im,
            m.dominant,
            100.0 * m.share
        );
    }
    let unstable: Vec<_> = modes
        .iter()
        .filter(|m| m.re > 0.0 && !m.integrator)
        .collect();
    out += &if unstable.is_empty() {
        "all passive modes stable\n".to_string()
    } else {
        format!("UNSTABLE passive modes: {}\n", unstable.len())
    };
    out
}
