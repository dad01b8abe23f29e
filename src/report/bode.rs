//! Bode figures and frequency-response data files from [`FrequencyResponse`] data.
//!
//! The figure has three panels on a logarithmic frequency axis (rad/s): magnitude as a ratio
//! (log axis), magnitude in dB, and the continuous phase in degrees
//! ([`FrequencyResponse::phase_deg_unwrapped`]). Several curves (e.g. passive and controlled)
//! share the panels, with a legend. The CSV and JSON writers emit the same numbers with fixed,
//! deterministic formatting.
use crate::analysis::FrequencyResponse;
use crate::report::atomic::write_atomic;
use crate::report::plot::{Figure, Panel, PlotError, Series, XScale, YScale};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One curve of a Bode figure: a named channel (output, input) of a response.
#[derive(Debug, Clone, Copy)]
pub struct BodeCurve<'a> {
    /// Legend text, e.g. "passive" or "LQR".
    pub name: &'a str,
    /// The response.
    pub response: &'a FrequencyResponse,
    /// Output index.
    pub output: usize,
    /// Input index.
    pub input: usize,
}

/// Errors of the Bode layer.
#[derive(Debug, thiserror::Error)]
pub enum BodeError {
    /// A curve names a channel the response does not have.
    #[error("curve `{name}`: channel ({output}, {input}) outside a {outputs}×{inputs} response")]
    Channel {
        /// Curve name.
        name: String,
        /// Requested output.
        output: usize,
        /// Requested input.
        input: usize,
        /// Available outputs.
        outputs: usize,
        /// Available inputs.
        inputs: usize,
    },
    /// Drawing or writing the figure failed.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// Writing a data file failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// Per-curve data: ω, |G|, dB, phase.
struct CurveData {
    name: String,
    output: usize,
    input: usize,
    omega: Vec<f64>,
    mag: Vec<f64>,
    db: Vec<f64>,
    phase: Vec<f64>,
}

fn data(curves: &[BodeCurve<'_>]) -> Result<Vec<CurveData>, BodeError> {
    curves
        .iter()
        .map(|c| {
            let r = c.response;
            if c.output >= r.outputs || c.input >= r.inputs {
                return Err(BodeError::Channel {
                    name: c.name.into(),
                    output: c.output,
                    input: c.input,
                    outputs: r.outputs,
                    inputs: r.inputs,
                });
            }
            Ok(CurveData {
                name: c.name.into(),
                output: c.output,
                input: c.input,
                omega: r.omega.clone(),
                mag: r.magnitude(c.output, c.input),
                db: r.magnitude_db(c.output, c.input),
                phase: anchored(r.phase_deg_unwrapped(c.output, c.input)),
            })
        })
        .collect()
}

/// Build the three-panel Bode figure (`title` above the magnitude panel; `quantity` names the
/// ratio, e.g. "|carbody z / track z|").
pub fn bode_figure(
    title: &str,
    quantity: &str,
    curves: &[BodeCurve<'_>],
) -> Result<Figure, BodeError> {
    let d = data(curves)?;
    let series = |f: &dyn Fn(&CurveData) -> Vec<f64>| -> Vec<Series> {
        d.iter()
            .map(|c| Series {
                name: c.name.clone(),
                x: c.omega.clone(),
                y: f(c),
                markers: false,
            })
            .collect()
    };
    let xl = "frequency ω (rad/s)".to_string();
    let panels = vec![
        Panel {
            title: title.into(),
            x_label: xl.clone(),
            y_label: format!("{quantity} (ratio)"),
            x_scale: XScale::Log,
            y_scale: YScale::Log,
            series: series(&|c| c.mag.clone()),
        },
        Panel {
            title: "magnitude in dB".into(),
            x_label: xl.clone(),
            y_label: format!("{quantity} (dB)"),
            x_scale: XScale::Log,
            y_scale: YScale::Decibel,
            series: series(&|c| c.mag.clone()),
        },
        Panel {
            title: "phase".into(),
            x_label: xl,
            y_label: "phase (deg)".into(),
            x_scale: XScale::Log,
            y_scale: YScale::Linear,
            series: series(&|c| c.phase.clone()),
        },
    ];
    Ok(Figure::new(panels))
}

/// Render the Bode figure and write `<stem>.svg` and `<stem>.png` atomically.
pub fn bode_plot(
    stem: &Path,
    title: &str,
    quantity: &str,
    curves: &[BodeCurve<'_>],
) -> Result<(PathBuf, PathBuf), BodeError> {
    Ok(bode_figure(title, quantity, curves)?.write(stem)?)
}

fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.12e}")
    } else {
        String::new()
    }
}

/// CSV in long format, one row per (curve, frequency):
/// `curve,output,input,omega_rad_s,magnitude,magnitude_db,phase_deg`; numbers as `{:.12e}`,
/// non-finite values (e.g. the dB of an exact zero) as empty fields.
pub fn bode_csv(curves: &[BodeCurve<'_>]) -> Result<String, BodeError> {
    let d = data(curves)?;
    let mut s = String::from("curve,output,input,omega_rad_s,magnitude,magnitude_db,phase_deg\n");
    for c in &d {
        let name = c.name.replace('"', "\"\"");
        for k in 0..c.omega.len() {
            let _ = writeln!(
                s,
                "\"{name}\",{},{},{},{},{},{}",
                c.output,
                c.input,
                num(c.omega[k]),
                num(c.mag[k]),
                num(c.db[k]),
                num(c.phase[k])
            );
        }
    }
    Ok(s)
}

/// JSON: `{"curves": [{"name", "output", "input", "omega_rad_s", "magnitude", "magnitude_db",
/// "phase_deg"}]}` (serde_json's shortest round-trip floats; non-finite values as `null`).
pub fn bode_json(curves: &[BodeCurve<'_>]) -> Result<String, BodeError> {
    let d = data(curves)?;
    let arr: Vec<serde_json::Value> = d
        .iter()
        .map(|c| {
            serde_json::json!({
                "name": c.name,
                "output": c.output,
                "input": c.input,
                "omega_rad_s": c.omega,
                "magnitude": c.mag,
                "magnitude_db": c.db,
                "phase_deg": c.phase,
            })
        })
        .collect();
    let v = serde_json::json!({ "curves": arr });
    Ok(serde_json::to_string_pretty(&v).unwrap_or_default() + "\n")
}

/// Write [`bode_csv`] to `path` atomically.
pub fn write_bode_csv(path: &Path, curves: &[BodeCurve<'_>]) -> Result<(), BodeError> {
    let s = bode_csv(curves)?;
    write_atomic(path, s.as_bytes()).map_err(|source| BodeError::Io {
        path: path.into(),
        source,
    })
}

/// Write [`bode_json`] to `path` atomically.
pub fn write_bode_json(path: &Path, curves: &[BodeCurve<'_>]) -> Result<(), BodeError> {
    let s = bode_json(curves)?;
    write_atomic(path, s.as_bytes()).map_err(|source| BodeError::Io {
        path: path.into(),
        source,
    })
}

/// Shift a continuous phase curve by a whole number of turns so that its first point lies in
/// (−180°, 180°]: cancelling pole–zero pairs (e.g. an actuator's trapped-air integrator that the
/// excitation does not reach) can otherwise anchor the curve several turns away.
fn anchored(mut phase: Vec<f64>) -> Vec<f64> {
    if let Some(&p0) = phase.first() {
        let turns = ((p0 - 180.0) / 360.0).ceil();
        if turns != 0.0 {
            phase.iter_mut().for_each(|p| *p -= 360.0 * turns);
        }
    }
    phase
}
