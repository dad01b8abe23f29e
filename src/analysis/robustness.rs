//! Robustness over running speed: a fixed gain evaluated on the model re-assembled at each speed
//! of the spec's grid (creep ∝ 1/V moves the plant), every margin compared with the spec's
//! thresholds. Used by `skyhook check` and `skyhook design`.
use super::vehicle::{evaluate, SpeedResult};
use super::MarginSettings;
use crate::linear::{assemble, AssemblyOptions};
use crate::model::spec::Spec;
use crate::model::Vehicle;
use faer::Mat;
use rayon::prelude::*;
use serde::Serialize;

/// One threshold not met.
#[derive(Debug, Clone, Serialize)]
pub struct Failure {
    /// Which requirement (`gain_margin`, `phase_margin`, …).
    pub margin: String,
    /// Input channel, when the margin is per channel.
    pub channel: Option<String>,
    /// Speed, m/s.
    pub speed: f64,
    /// Value found (None: the margin does not exist, e.g. no gain crossing for a delay margin
    /// requirement is never a failure and is not reported).
    pub value: f64,
    /// Threshold.
    pub threshold: f64,
    /// Unit of both.
    pub unit: String,
}

/// The check of one gain over the speed grid.
#[derive(Debug, Clone, Serialize)]
pub struct CheckReport {
    /// Model name.
    pub model: String,
    /// Results per speed.
    pub speeds: Vec<SpeedResult>,
    /// Every threshold not met (empty: the design passes).
    pub failures: Vec<Failure>,
    /// Worst values over the grid: (name, value, unit, speed).
    pub worst: Vec<(String, f64, String, f64)>,
    /// Delay requirement used, s.
    pub delay_requirement: Option<f64>,
}

impl CheckReport {
    /// True when every threshold holds.
    pub fn passed(&self) -> bool {
        self.failures.is_empty()
    }
}

/// Failure of the evaluation itself (not of a threshold).
#[derive(Debug, thiserror::Error)]
pub enum CheckError {
    /// Assembly failed at a speed.
    #[error("at {speed} m/s: {source}")]
    Assembly {
        /// Speed.
        speed: f64,
        /// Cause.
        source: crate::linear::AssemblyError,
    },
    /// Analysis failed at a speed.
    #[error("at {speed} m/s: {source}")]
    Analysis {
        /// Speed.
        speed: f64,
        /// Cause.
        source: super::AnalysisError,
    },
}

/// The speed grid of a spec: `points` speeds from `speed_factors[0]` to `[1]` × the design speed.
pub fn speed_grid(spec: &Spec, design: Option<f64>) -> Vec<Option<f64>> {
    let v0 = spec.desc.speed.as_ref().map(|s| s.value).or(design);
    match (&spec.desc.check, v0) {
        (Some(t), Some(v0)) => {
            let n = t.speed_points.unwrap_or(20);
            let [lo, hi] = t.speed_factors;
            (0..n)
                .map(|i| {
                    let f = if n == 1 {
                        lo
                    } else {
                        lo + (hi - lo) * i as f64 / (n - 1) as f64
                    };
                    Some(f * v0)
                })
                .collect()
        }
        _ => vec![v0],
    }
}

/// Check gain `k` (and the sampled `kd`, if any) of `spec` on `vehicle` over the speed grid.
pub fn check(
    vehicle: &Vehicle,
    spec: &Spec,
    opts: &AssemblyOptions,
    k: &Mat<f64>,
    kd: Option<&Mat<f64>>,
) -> Result<CheckReport, CheckError> {
    let grid = speed_grid(spec, vehicle.design_speed());
    let h = spec.desc.sample_period.as_ref().map(|s| s.value);
    let tau = spec
        .desc
        .hardware_delay
        .as_ref()
        .map(|s| s.value)
        .unwrap_or(0.0);
    // 100 points per decade: the least damped closed-loop mode (ζ ≈ 0.16) spans ~0.13 decade,
    // so its crossings are bracketed by ≥ 13 grid points before Brent refines them; the default
    // 200 doubles the cost for no change (checked: every margin of the three shipped designs
    // agrees to 1.3e-13 relative at both densities).
    let settings = MarginSettings {
        points_per_decade: 100,
        ..MarginSettings::default()
    };
    let speeds: Vec<SpeedResult> = grid
        .par_iter()
        .map(|&v| {
            let sp = v.unwrap_or(f64::NAN);
            let m = assemble(vehicle, &AssemblyOptions { speed: v, ..*opts })
                .map_err(|source| CheckError::Assembly { speed: sp, source })?;
            let sampled = match (kd, h) {
                (Some(kd), Some(h)) => Some((kd, h, tau)),
                _ => None,
            };
            evaluate(&m, k, sampled, &settings)
                .map_err(|source| CheckError::Analysis { speed: sp, source })
        })
        .collect::<Result<_, _>>()?;
    let mut failures = Vec::new();
    let delay_requirement = spec.delay_requirement();
    let t = spec.desc.check.as_ref();
    let get = |q: Option<&crate::model::Scalar>| q.map(|q| q.value);
    let (gm, pm, zmin, amax, disk) = match t {
        Some(t) => (
            get(t.gain_margin.as_ref()),
            get(t.phase_margin.as_ref()),
            get(t.min_damping_ratio.as_ref()),
            get(t.max_spectral_abscissa.as_ref()),
            get(t.disk_margin.as_ref()),
        ),
        None => (None, None, None, None, None),
    };
    let mut fail = |margin: &str,
                    channel: Option<&str>,
                    speed: f64,
                    value: f64,
                    threshold: f64,
                    unit: &str| {
        failures.push(Failure {
            margin: margin.into(),
            channel: channel.map(str::to_string),
            speed,
            value,
            threshold,
            unit: unit.into(),
        })
    };
    for s in &speeds {
        if s.spectral_abscissa >= 0.0 {
            fail(
                "stability (spectral abscissa)",
                None,
                s.speed,
                s.spectral_abscissa,
                0.0,
                "1/s",
            );
        }
        if let Some(a) = amax {
            if s.spectral_abscissa > a {
                fail(
                    "max_spectral_abscissa",
                    None,
                    s.speed,
                    s.spectral_abscissa,
                    a,
                    "1/s",
                );
            }
        }
        if let Some(z) = zmin {
            if s.min_damping < z {
                fail("min_damping_ratio", None, s.speed, s.min_damping, z, "1");
            }
        }
        if let Some(d) = disk {
            if let Some(v) = s.disk_margin_db {
                if v < d {
                    fail("disk_margin", None, s.speed, v, d, "dB");
                }
            }
        }
        if let Some(zm) = s.sampled_max_abs_z {
            if zm >= 1.0 {
                fail(
                    "sampled loop with hardware delay stable (max |z| < 1)",
                    None,
                    s.speed,
                    zm,
                    1.0,
                    "1",
                );
            }
        }
        for c in &s.channel_summary {
            if let Some(g) = gm {
                if let Some(up) = c.gain_up_db {
                    if up < g {
                        fail(
                            "gain_margin (upward)",
                            Some(&c.channel),
                            s.speed,
                            up,
                            g,
                            "dB",
                        );
                    }
                }
                if let Some(down) = c.gain_down_db {
                    if down < g {
                        fail(
                            "gain_margin (downward)",
                            Some(&c.channel),
                            s.speed,
                            down,
                            g,
                            "dB",
                        );
                    }
                }
            }
            if let (Some(p), Some(v)) = (pm, c.phase_deg) {
                if v < p {
                    fail("phase_margin", Some(&c.channel), s.speed, v, p, "deg");
                }
            }
            if let (Some(d), Some(v)) = (delay_requirement, c.delay_s) {
                if v < d {
                    fail("delay_margin", Some(&c.channel), s.speed, v, d, "s");
                }
            }
        }
    }
    // worst cases
    let mut worst = Vec::new();
    let wmin = |f: &dyn Fn(&SpeedResult) -> Option<f64>| -> Option<(f64, f64)> {
        speeds
            .iter()
            .filter_map(|s| f(s).map(|v| (v, s.speed)))
            .fold(None, |a: Option<(f64, f64)>, b| match a {
                Some(a) if a.0 <= b.0 => Some(a),
                _ => Some(b),
            })
    };
    type Pick = Box<dyn Fn(&SpeedResult) -> Option<f64>>;
    let mins: [(&str, &str, Pick); 6] = [
        (
            "phase margin (worst channel)",
            "deg",
            Box::new(|s| {
                s.channel_summary
                    .iter()
                    .filter_map(|c| c.phase_deg)
                    .reduce(f64::min)
            }),
        ),
        (
            "gain margin downward (worst channel)",
            "dB",
            Box::new(|s| {
                s.channel_summary
                    .iter()
                    .filter_map(|c| c.gain_down_db)
                    .reduce(f64::min)
            }),
        ),
        (
            "delay margin (worst channel)",
            "s",
            Box::new(|s| {
                s.channel_summary
                    .iter()
                    .filter_map(|c| c.delay_s)
                    .reduce(f64::min)
            }),
        ),
        ("disk gain margin", "dB", Box::new(|s| s.disk_margin_db)),
        ("min damping ratio", "1", Box::new(|s| Some(s.min_damping))),
        (
            "min return difference",
            "1",
            Box::new(|s| s.min_return_difference),
        ),
    ];
    for (name, unit, f) in mins.iter() {
        if let Some((v, sp)) = wmin(f.as_ref()) {
            worst.push((name.to_string(), v, unit.to_string(), sp));
        }
    }
    if let Some((v, sp)) = speeds.iter().map(|s| (s.spectral_abscissa, s.speed)).fold(
        None,
        |a: Option<(f64, f64)>, b| match a {
            Some(a) if a.0 >= b.0 => Some(a),
            _ => Some(b),
        },
    ) {
        worst.push(("spectral abscissa (largest)".into(), v, "1/s".into(), sp));
    }
    Ok(CheckReport {
        model: vehicle.desc.name.clone(),
        speeds,
        failures,
        worst,
        delay_requirement,
    })
}
