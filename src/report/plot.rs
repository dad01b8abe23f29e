//! A small generic line-chart layer over plotters: panels of named series with log or linear
//! frequency axes, linear/log/dB value axes, labels with units, title, legend and optional
//! markers; rendered to an SVG string and a PNG buffer first, then written atomically.
//!
//! Computing is kept apart from drawing: the caller passes plain data.
use crate::report::atomic::write_atomic;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Scale of the x axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum XScale {
    /// Linear axis.
    Linear,
    /// Base-10 logarithmic axis (non-positive x values are dropped).
    Log,
}

/// Scale of the y axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum YScale {
    /// Linear axis, values as given.
    Linear,
    /// Base-10 logarithmic axis (non-positive values are dropped).
    Log,
    /// Values converted to 20·log10(y) dB on a linear axis (non-positive values dropped).
    Decibel,
}

/// One named curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates (same length as `x`; extra values are ignored).
    pub y: Vec<f64>,
    /// Draw a small circle at every point.
    pub markers: bool,
}

/// One chart: axes, labels and series.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Caption above the panel.
    pub title: String,
    /// x-axis label, with unit (e.g. "frequency ω (rad/s)").
    pub x_label: String,
    /// y-axis label, with unit.
    pub y_label: String,
    /// x-axis scale.
    pub x_scale: XScale,
    /// y-axis scale.
    pub y_scale: YScale,
    /// The curves.
    pub series: Vec<Series>,
}

/// Panels stacked vertically in one image.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// The panels, top to bottom.
    pub panels: Vec<Panel>,
    /// Image width in pixels (default 900).
    pub width: u32,
    /// Image height in pixels (default 300 per panel).
    pub height: u32,
}

/// Plotting errors.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Nothing drawable: no panel, or a panel without any finite point on its axes.
    #[error("panel `{panel}` has no finite point to draw (check the data and the axis scales)")]
    Empty {
        /// Title of the panel.
        panel: String,
    },
    /// The drawing backend failed.
    #[error("drawing failed: {0}")]
    Draw(String),
    /// PNG encoding failed.
    #[error("PNG encoding failed: {0}")]
    Encode(String),
    /// Writing a file failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

fn draw_err<E: std::fmt::Debug>(e: E) -> PlotError {
    PlotError::Draw(format!("{e:?}"))
}

const COLORS: [RGBColor; 8] = [
    RGBColor(0, 90, 181),
    RGBColor(220, 50, 32),
    RGBColor(0, 150, 80),
    RGBColor(140, 70, 170),
    RGBColor(230, 140, 0),
    RGBColor(0, 160, 190),
    RGBColor(120, 120, 120),
    RGBColor(180, 0, 120),
];

/// A series' points after the axis transforms, finite only.
fn points(p: &Panel, s: &Series) -> Vec<(f64, f64)> {
    s.x.iter()
        .zip(&s.y)
        .filter_map(|(&x, &y)| {
            let y = match p.y_scale {
                YScale::Linear => y,
                YScale::Log => (y > 0.0).then_some(y)?,
                YScale::Decibel => (y > 0.0).then(|| 20.0 * y.log10())?,
            };
            let ok = x.is_finite() && y.is_finite() && (p.x_scale == XScale::Linear || x > 0.0);
            ok.then_some((x, y))
        })
        .collect()
}

fn padded(lo: f64, hi: f64, log: bool) -> (f64, f64) {
    if log {
        if hi <= lo {
            (lo / 2.0, hi * 2.0)
        } else {
            let f = (hi / lo).powf(0.05);
            (lo / f, hi * f)
        }
    } else if hi <= lo {
        let d = lo.abs().max(1.0) * 0.05;
        (lo - d, hi + d)
    } else {
        let d = (hi - lo) * 0.05;
        (lo - d, hi + d)
    }
}

macro_rules! draw_chart {
    ($area:expr, $panel:expr, $pts:expr, $xr:expr, $yr:expr) => {{
        let mut chart = ChartBuilder::on($area)
            .caption(&$panel.title, ("sans-serif", 18))
            .margin(8)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d($xr, $yr)
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .x_desc($panel.x_label.as_str())
            .y_desc($panel.y_label.as_str())
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 14))
            .x_label_formatter(&|x: &f64| fmt_tick(*x))
            .y_label_formatter(&|y: &f64| fmt_tick(*y))
            .draw()
            .map_err(draw_err)?;
        for (i, (s, pts)) in $panel.series.iter().zip($pts).enumerate() {
            let color = COLORS[i % COLORS.len()];
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(2)))
                .map_err(draw_err)?
                .label(s.name.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            if s.markers {
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
                    .map_err(draw_err)?;
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(draw_err)?;
    }};
}

/// Tick labels: short, deterministic.
fn fmt_tick(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.0e}");
        if (s.parse::<f64>().unwrap_or(f64::NAN) - v).abs() <= 1e-9 * a {
            s
        } else {
            format!("{v:.2e}")
        }
    } else {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
) -> Result<(), PlotError> {
    let pts: Vec<Vec<(f64, f64)>> = p.series.iter().map(|s| points(p, s)).collect();
    let all = || pts.iter().flatten();
    if all().next().is_none() {
        return Err(PlotError::Empty {
            panel: p.title.clone(),
        });
    }
    let (xl, xh) = all().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), q| {
        (a.min(q.0), b.max(q.0))
    });
    let (yl, yh) = all().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), q| {
        (a.min(q.1), b.max(q.1))
    });
    let xlog = p.x_scale == XScale::Log;
    let ylog = p.y_scale == YScale::Log;
    let (xl, xh) = if xh > xl {
        (xl, xh)
    } else {
        padded(xl, xh, xlog)
    };
    let (yl, yh) = padded(yl, yh, ylog);
    match (xlog, ylog) {
        (true, true) => draw_chart!(area, p, &pts, (xl..xh).log_scale(), (yl..yh).log_scale()),
        (true, false) => draw_chart!(area, p, &pts, (xl..xh).log_scale(), yl..yh),
        (false, true) => draw_chart!(area, p, &pts, xl..xh, (yl..yh).log_scale()),
        (false, false) => draw_chart!(area, p, &pts, xl..xh, yl..yh),
    }
    Ok(())
}

impl Figure {
    /// A figure of `panels` with the default size (900 × 300·panels pixels).
    pub fn new(panels: Vec<Panel>) -> Self {
        let h = 300 * panels.len().max(1) as u32;
        Self {
            panels,
            width: 900,
            height: h,
        }
    }

    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        if self.panels.is_empty() {
            return Err(PlotError::Empty {
                panel: "(figure without panels)".into(),
            });
        }
        root.fill(&WHITE).map_err(draw_err)?;
        let areas = root.split_evenly((self.panels.len(), 1));
        for (area, p) in areas.iter().zip(&self.panels) {
            draw_panel(area, p)?;
        }
        root.present().map_err(draw_err)
    }

    /// Render to an SVG document.
    pub fn render_svg(&self) -> Result<String, PlotError> {
        let mut s = String::new();
        self.draw(SVGBackend::with_string(&mut s, (self.width, self.height)).into_drawing_area())?;
        Ok(s)
    }

    /// Render to PNG bytes (8-bit RGB).
    pub fn render_png(&self) -> Result<Vec<u8>, PlotError> {
        let (w, h) = (self.width, self.height);
        let mut rgb = vec![0u8; w as usize * h as usize * 3];
        self.draw(BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area())?;
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, w, h);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut wr = enc
                .write_header()
                .map_err(|e| PlotError::Encode(e.to_string()))?;
            wr.write_image_data(&rgb)
                .map_err(|e| PlotError::Encode(e.to_string()))?;
        }
        Ok(out)
    }

    /// Render both formats, then write `<stem>.svg` and `<stem>.png` atomically. Returns the two
    /// paths. Nothing is written if rendering fails.
    pub fn write(&self, stem: &Path) -> Result<(PathBuf, PathBuf), PlotError> {
        let svg = self.render_svg()?;
        let png = self.render_png()?;
        let ps = stem.with_extension("svg");
        let pp = stem.with_extension("png");
        write_atomic(&ps, svg.as_bytes()).map_err(|source| PlotError::Io {
            path: ps.clone(),
            source,
        })?;
        write_atomic(&pp, &png).map_err(|source| PlotError::Io {
            path: pp.clone(),
            source,
        })?;
        Ok((ps, pp))
    }
}
