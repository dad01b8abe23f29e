//! Plots of the thesis simulations (time series, PSD, sweeps, step tests) in the style of the
//! thesis's Figs 3.4.3–3.4.4, 4.2.1–4.2.7 and 4.3.1–4.3.4: SVG and PNG, written atomically.
use crate::metrics::Psd;
use crate::physics::gas::{units, G0};
use crate::sim::SimResult;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One curve.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points (x, y).
    pub points: Vec<(f64, f64)>,
}

/// A line chart.
#[derive(Clone, Debug)]
pub struct Chart {
    /// Title.
    pub title: String,
    /// X axis label.
    pub x_label: String,
    /// Y axis label.
    pub y_label: String,
    /// Curves.
    pub series: Vec<Series>,
}

/// Plotting failure.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Drawing failed.
    #[error("drawing {file}: {message}")]
    Draw {
        /// Output file.
        file: String,
        /// Backend message.
        message: String,
    },
    /// Writing failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

const COLORS: [RGBColor; 5] = [
    RGBColor(0, 0, 0),
    RGBColor(200, 30, 30),
    RGBColor(30, 80, 200),
    RGBColor(20, 140, 60),
    RGBColor(150, 60, 170),
];

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, c: &Chart) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| format!("{e:?}"))?;
    let pts = c.series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in pts {
        if x.is_finite() && y.is_finite() {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if x0.partial_cmp(&x1) != Some(std::cmp::Ordering::Less) {
        x0 = 0.0;
        x1 = x0 + 1.0;
    }
    if y0.partial_cmp(&y1) != Some(std::cmp::Ordering::Less) {
        let m = if y0.is_finite() { y0 } else { 0.0 };
        y0 = m - 1.0;
        y1 = m + 1.0;
    }
    let pad = 0.05 * (y1 - y0);
    let mut chart = ChartBuilder::on(root)
        .caption(&c.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
        .map_err(|e| format!("{e:?}"))?;
    chart
        .configure_mesh()
        .x_desc(c.x_label.as_str())
        .y_desc(c.y_label.as_str())
        .draw()
        .map_err(|e| format!("{e:?}"))?;
    for (i, s) in c.series.iter().enumerate() {
        let col = COLORS[i % COLORS.len()];
        chart
            .draw_series(LineSeries::new(
                s.points
                    .iter()
                    .copied()
                    .filter(|p| p.0.is_finite() && p.1.is_finite()),
                col.stroke_width(1),
            ))
            .map_err(|e| format!("{e:?}"))?
            .label(s.label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], col));
    }
    if c.series.len() > 1 {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| format!("{e:?}"))?;
    }
    root.present().map_err(|e| format!("{e:?}"))?;
    Ok(())
}

/// Write `<stem>.svg` and `<stem>.png` for a chart, each atomically (the PNG is rendered into a
/// temporary file in the target directory and renamed).
pub fn write_chart(stem: &Path, c: &Chart) -> Result<(), PlotError> {
    let (w, h) = (900u32, 520u32);
    let svg_path = stem.with_extension("svg");
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        draw(&root, c).map_err(|message| PlotError::Draw {
            file: svg_path.display().to_string(),
            message,
        })?;
    }
    crate::report::atomic::write_atomic_str(&svg_path, &svg)?;
    let png_path = stem.with_extension("png");
    let dir = match png_path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir)?;
    let tmp = tempfile::Builder::new().suffix(".png").tempfile_in(&dir)?;
    {
        let root = BitMapBackend::new(tmp.path(), (w, h)).into_drawing_area();
        draw(&root, c).map_err(|message| PlotError::Draw {
            file: png_path.display().to_string(),
            message,
        })?;
    }
    tmp.persist(&png_path).map_err(|e| e.error)?;
    Ok(())
}

/// Density in dB re 1 g²/Hz.
fn db(p: f64) -> f64 {
    10.0 * p.max(1e-30).log10()
}

/// PSD series up to `fmax` Hz in dB.
pub fn psd_series(label: &str, p: &Psd, fmax: f64) -> Series {
    Series {
        label: label.into(),
        points: p
            .freq
            .iter()
            .zip(&p.density)
            .filter(|(f, _)| **f > 0.0 && **f <= fmax)
            .map(|(f, d)| (*f, db(*d)))
            .collect(),
    }
}

/// The plots of one case: acceleration, stroke and forces over the first 5 s of the window (the
/// thesis plots 5 s), and the acceleration PSD beside the `others` (the passive case, and any
/// compared cases, as in Figs 4.2.5–4.2.7 and 5.3.5).
pub fn case_plots(
    out: &Path,
    name: &str,
    r: &SimResult,
    psd: Option<&Psd>,
    others: &[(String, Psd)],
) -> Result<(), PlotError> {
    let tr = &r.trace;
    let t0 = r.window.0;
    let idx: Vec<usize> = (0..tr.t.len())
        .filter(|&i| tr.t[i] >= t0 - 1e-9 && tr.t[i] <= t0 + 5.0 + 1e-9)
        .collect();
    let ser = |label: &str, v: &[f64], scale: f64| Series {
        label: label.into(),
        points: idx.iter().map(|&i| (tr.t[i] - t0, v[i] * scale)).collect(),
    };
    write_chart(
        &out.join("acceleration"),
        &Chart {
            title: format!("{name}: carbody lateral acceleration"),
            x_label: "time, s".into(),
            y_label: "acceleration, g".into(),
            series: vec![ser("acceleration", &tr.accel, 1.0 / G0)],
        },
    )?;
    write_chart(
        &out.join("stroke"),
        &Chart {
            title: format!("{name}: secondary suspension stroke"),
            x_label: "time, s".into(),
            y_label: "stroke, in".into(),
            series: vec![ser("stroke", &tr.stroke, 1.0 / units::IN)],
        },
    )?;
    write_chart(
        &out.join("force"),
        &Chart {
            title: format!("{name}: desired and actual actuator force"),
            x_label: "time, s".into(),
            y_label: "force, lbf".into(),
            series: vec![
                ser("desired Fd", &tr.desired, 1.0 / units::LBF),
                ser("actual Fa", &tr.force, 1.0 / units::LBF),
            ],
        },
    )?;
    let mut s = Vec::new();
    if let Some(p) = psd {
        s.push(psd_series(name, p, 10.0));
    }
    for (label, p) in others {
        s.push(psd_series(label, p, 10.0));
    }
    if !s.is_empty() {
        write_chart(
            &out.join("psd"),
            &Chart {
                title: format!("{name}: acceleration PSD (Welch, Hann, 50 % overlap)"),
                x_label: "frequency, Hz".into(),
                y_label: "PSD, dB re 1 g²/Hz".into(),
                series: s,
            },
        )?;
    }
    Ok(())
}
