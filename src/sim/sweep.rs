//! Parametric studies of the pneumatic hardware (thesis Sec 4.3, Figs 4.3.1–4.3.4) with the
//! controller's tuning optimised at every point.
//!
//! At each value of a "fixed parameter" (actuator bore, valve orifice area, opening delay, closing
//! delay) the "tuning parameters" (K₁, K₂, T, F_r) are chosen, as in the thesis, for the best rms
//! carbody acceleration; we add the Sec 4.2 design constraint rms stroke ≤ 0.5 in as a penalty.
//! The optimiser is Nelder–Mead on the logarithms of the four parameters (all positive, spanning
//! decades), started from the thesis's trial-and-error tuning, with a fixed budget of evaluations
//! so that the run time is known in advance. It is deterministic (no random numbers: the initial
//! simplex is the start point and ±35 % steps along each log-axis).
//!
//! To keep the four studies within a minute on two cores, the optimiser scores each candidate on
//! a shorter run than the cases (settings in [`SweepSettings`]); the optimum is then re-simulated
//! with the case's own settings, and those figures are the ones reported.
use super::engine::{simulate, Controller, OnOffParams, Plant, SimError, SimSettings};
use crate::metrics::{self, Summary};
use crate::physics::cylinder::CylinderPair;
use crate::physics::gas::units;

/// Which hardware parameter a study varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Study {
    /// Cylinder bore (Fig 4.3.1), in.
    Diameter,
    /// Valve effective orifice area (Fig 4.3.2), in².
    OrificeArea,
    /// Valve opening delay (Fig 4.3.3), ms.
    OpenDelay,
    /// Valve closing delay (Fig 4.3.4), ms.
    CloseDelay,
}

impl Study {
    /// All four, in figure order.
    pub const ALL: [Study; 4] = [
        Study::Diameter,
        Study::OrificeArea,
        Study::OpenDelay,
        Study::CloseDelay,
    ];
    /// File-name stem.
    pub fn name(self) -> &'static str {
        match self {
            Study::Diameter => "diameter",
            Study::OrificeArea => "orifice-area",
            Study::OpenDelay => "open-delay",
            Study::CloseDelay => "close-delay",
        }
    }
    /// Axis label (thesis units).
    pub fn label(self) -> &'static str {
        match self {
            Study::Diameter => "actuator bore, in",
            Study::OrificeArea => "valve effective orifice area, in²",
            Study::OpenDelay => "valve opening delay, ms",
            Study::CloseDelay => "valve closing delay, ms",
        }
    }
    /// The values studied, in the axis unit. The thesis does not print its abscissae; these
    /// bracket the values its text discusses (bore optimum near 5.5 in, area 0.04–0.06 in²,
    /// opening delay 22–150 ms, closing delay ≤ 25–60 ms).
    pub fn values(self) -> Vec<f64> {
        match self {
            Study::Diameter => vec![2.5, 3.0, 4.0, 5.0, 5.5, 6.5],
            Study::OrificeArea => vec![0.02, 0.04, 0.06, 0.08, 0.10],
            Study::OpenDelay => vec![10.0, 22.0, 50.0, 100.0, 150.0],
            Study::CloseDelay => vec![12.0, 25.0, 40.0, 60.0, 90.0],
        }
    }
    /// Apply a value (axis unit) to the hardware.
    pub fn apply(self, hw: &CylinderPair, value: f64) -> CylinderPair {
        let mut h = *hw;
        match self {
            Study::Diameter => {
                let height = hw.v0 / hw.area;
                let d = value * units::IN;
                h.area = std::f64::consts::PI * d * d / 4.0;
                h.v0 = h.area * height;
            }
            Study::OrificeArea => h.orifice_area = value * units::IN * units::IN,
            Study::OpenDelay => h.timing.open_delay = value * 1e-3,
            Study::CloseDelay => h.timing.close_delay = value * 1e-3,
        }
        h
    }
}

/// Settings of the optimiser.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweepSettings {
    /// Run used to score candidates (shorter than the cases').
    pub scoring: SimSettings,
    /// Evaluations per point (Nelder–Mead budget).
    pub evaluations: usize,
    /// Constraint: rms stroke limit, m (Sec 4.2: 0.5 in).
    pub stroke_limit: f64,
}

impl Default for SweepSettings {
    /// 2 s transient + 10 s window at 1 ms steps, 60 evaluations, 0.5 in.
    fn default() -> Self {
        SweepSettings {
            scoring: SimSettings {
                step: 1e-3,
                duration: 12.0,
                transient: 2.0,
                record_interval: 1e-3,
            },
            evaluations: 60,
            stroke_limit: 0.5 * units::IN,
        }
    }
}

/// One optimised point of a study.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SweepPoint {
    /// Parameter value (axis unit).
    pub value: f64,
    /// Optimised K₁, lbf·s²/in.
    pub k1_lbf_s2_in: f64,
    /// Optimised K₂, lbf·s/in.
    pub k2_lbf_s_in: f64,
    /// Optimised lead time, s.
    pub lead_s: f64,
    /// Optimised dead zone, lbf.
    pub dead_zone_lbf: f64,
    /// Figures of the optimum re-simulated with the case settings.
    pub summary: Summary,
    /// Objective evaluations used.
    pub evaluations: usize,
}

fn to_params(x: &[f64; 4], period: f64) -> OnOffParams {
    OnOffParams {
        k1: x[0].exp(),
        k2: x[1].exp(),
        lead: x[2].exp(),
        dead_zone: x[3].exp(),
        period,
    }
}

/// Objective: rms acceleration (g), times (1 + 20·excess) when the rms stroke exceeds the limit
/// by the relative amount `excess`.
fn objective(s: &Summary, limit_in: f64) -> f64 {
    let excess = (s.rms_stroke_in / limit_in - 1.0).max(0.0);
    s.rms_accel_g * (1.0 + 20.0 * excess)
}

/// Optimise the tuning of `plant` (whose controller must be on-off) with `hw`, then re-simulate
/// the optimum with `report` settings.
pub fn optimise(
    plant: &Plant,
    hw: &CylinderPair,
    sweep: &SweepSettings,
    report: &SimSettings,
) -> Result<(OnOffParams, Summary, usize), SimError> {
    let start = match plant.controller {
        Controller::OnOff(p) => p,
        _ => return Err(SimError::Settings("sweep needs an on_off case".into())),
    };
    let period = start.period;
    let limit_in = sweep.stroke_limit / units::IN;
    let evals = std::cell::Cell::new(0usize);
    let f = |x: &[f64; 4]| -> Result<f64, SimError> {
        evals.set(evals.get() + 1);
        let mut p = plant.clone();
        p.hardware = Some(*hw);
        p.controller = Controller::OnOff(to_params(x, period));
        match simulate(&p, &sweep.scoring) {
            Ok(r) => Ok(objective(&metrics::summarize(&r, Some(hw)), limit_in)),
            Err(SimError::NonFinite { .. }) => Ok(f64::INFINITY),
            Err(e) => Err(e),
        }
    };
    let x0 = [
        start.k1.max(1e-3).ln(),
        start.k2.max(1e-3).ln(),
        start.lead.max(1e-5).ln(),
        start.dead_zone.max(1e-3).ln(),
    ];
    // Nelder–Mead (standard coefficients 1, 2, 0.5, 0.5)
    let mut simplex: Vec<([f64; 4], f64)> = Vec::with_capacity(5);
    let v0 = f(&x0)?;
    simplex.push((x0, v0));
    for i in 0..4 {
        let mut x = x0;
        x[i] += 0.35;
        let v = f(&x)?;
        simplex.push((x, v));
    }
    let budget = sweep.evaluations.max(6);
    while evals.get() < budget {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let mut c = [0.0; 4];
        for (x, _) in &simplex[..4] {
            for i in 0..4 {
                c[i] += x[i] / 4.0;
            }
        }
        let worst = simplex[4];
        let lerp = |t: f64| -> [f64; 4] { std::array::from_fn(|i| c[i] + t * (worst.0[i] - c[i])) };
        let xr = lerp(-1.0);
        let vr = f(&xr)?;
        if vr < simplex[0].1 {
            let xe = lerp(-2.0);
            let ve = f(&xe)?;
            simplex[4] = if ve < vr { (xe, ve) } else { (xr, vr) };
        } else if vr < simplex[3].1 {
            simplex[4] = (xr, vr);
        } else {
            let (xc, vc) = if vr < worst.1 {
                let x = lerp(-0.5);
                (x, f(&x)?)
            } else {
                let x = lerp(0.5);
                (x, f(&x)?)
            };
            if vc < worst.1.min(vr) {
                simplex[4] = (xc, vc);
            } else {
                let best = simplex[0].0;
                for s in simplex.iter_mut().skip(1) {
                    let x: [f64; 4] = std::array::from_fn(|i| best[i] + 0.5 * (s.0[i] - best[i]));
                    *s = (x, f(&x)?);
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    let best = to_params(&simplex[0].0, period);
    let mut p = plant.clone();
    p.hardware = Some(*hw);
    p.controller = Controller::OnOff(best);
    let s = metrics::summarize(&simulate(&p, report)?, Some(hw));
    Ok((best, s, evals.get()))
}

/// Run one point of a study.
pub fn run_point(
    plant: &Plant,
    study: Study,
    value: f64,
    sweep: &SweepSettings,
    report: &SimSettings,
) -> Result<SweepPoint, SimError> {
    let base = plant
        .hardware
        .ok_or_else(|| SimError::Settings("sweep needs hardware".into()))?;
    let hw = study.apply(&base, value);
    let (p, summary, evaluations) = optimise(plant, &hw, sweep, report)?;
    Ok(SweepPoint {
        value,
        k1_lbf_s2_in: p.k1 * units::IN / units::LBF,
        k2_lbf_s_in: p.k2 * units::IN / units::LBF,
        lead_s: p.lead,
        dead_zone_lbf: p.dead_zone / units::LBF,
        summary,
        evaluations,
    })
}
