//! Simulation case files (`models/cases/*.json`) and the fitted disturbance file.
//!
//! A case names the vehicle file and the disturbance file (paths relative to the case file), the
//! run settings, optional overrides of the passive suspension, the controller and, for the on-off
//! controller, the pneumatic hardware. Every number is a `Quantity` in SI with its source.
use super::disturbance::NineSineFamily;
use super::engine::{Body, Controller, OnOffParams, Plant, SimSettings};
use crate::model::error::{parse_json, read, Check, ModelError};
use crate::model::Scalar;
use crate::physics::cylinder::CylinderPair;
use crate::physics::gas::Gas;
use crate::physics::valve::ValveTiming;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Run settings as written in a case file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunFile {
    /// Simulated time, s.
    pub duration: Scalar,
    /// Unmeasured transient at the start, s.
    pub transient: Scalar,
    /// Largest RK4 step, s.
    pub step: Scalar,
    /// Trace record interval, s.
    pub record_interval: Scalar,
}

/// Overrides of the vehicle's passive secondary suspension.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuspensionFile {
    /// Lateral stiffness, N/m.
    #[serde(default)]
    pub stiffness: Option<Scalar>,
    /// Lateral damping, N*s/m.
    #[serde(default)]
    pub damping: Option<Scalar>,
}

/// A controller as written in a case file.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ControllerFile {
    /// No actuator.
    Passive,
    /// Ideal actuator, F_a = −K1 Ÿc − K2 Ẏc.
    IdealActive {
        /// K1, kg.
        k1: Scalar,
        /// K2, N*s/m.
        k2: Scalar,
    },
    /// The thesis's on-off controller.
    OnOff {
        /// K1, kg.
        k1: Scalar,
        /// K2, N*s/m.
        k2: Scalar,
        /// Lead time T, s.
        lead: Scalar,
        /// Dead zone F_r, N.
        dead_zone: Scalar,
        /// Sampling period, s.
        period: Scalar,
    },
    /// Ideal semi-active skyhook damper.
    SemiActive {
        /// K1, N*s/m.
        k1: Scalar,
        /// Model the lock-up of eq 5.2.3.
        lock_up: bool,
    },
}

/// Pneumatic hardware as written in a case file (absolute pressures).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HardwareFile {
    /// Cylinder bore, m.
    pub bore: Scalar,
    /// Chamber length at zero stroke (V_o = area × length), m.
    pub nominal_height: Scalar,
    /// Effective orifice area of each valve, m^2.
    pub orifice_area: Scalar,
    /// Valve opening delay, s.
    pub open_delay: Scalar,
    /// Valve closing delay, s.
    pub close_delay: Scalar,
    /// Supply pressure, Pa (absolute).
    pub supply_pressure: Scalar,
    /// Exhaust pressure, Pa (absolute).
    pub exhaust_pressure: Scalar,
    /// Supply temperature, K.
    pub supply_temperature: Scalar,
    /// Polytropic exponent of the chamber air, 1.
    pub polytropic_exponent: Scalar,
}

/// A case file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseFile {
    /// Case name (output directory `out/<name>/`).
    pub name: String,
    /// What the case reproduces.
    #[serde(default)]
    pub description: String,
    /// Vehicle file, relative to the case file.
    pub vehicle: String,
    /// Disturbance file, relative to the case file.
    pub disturbance: String,
    /// Run settings.
    pub run: RunFile,
    /// Passive suspension overrides.
    #[serde(default)]
    pub suspension: Option<SuspensionFile>,
    /// Controller.
    pub controller: ControllerFile,
    /// Pneumatic hardware (required by `on_off`).
    #[serde(default)]
    pub hardware: Option<HardwareFile>,
}

/// The record of the disturbance fit, stored beside its result (thesis units).
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FitRecord {
    /// How the fit was made.
    pub method: String,
    /// Table 4.1 passive rms acceleration, g (target).
    pub target_rms_accel_g: f64,
    /// Table 4.1 passive rms stroke, in (target).
    pub target_rms_stroke_in: f64,
    /// Sec 4.2 passive peak acceleration, g (secondary target).
    pub target_peak_accel_g: f64,
    /// Sec 4.2 passive peak stroke, in (secondary target).
    pub target_peak_stroke_in: f64,
    /// Steady-state rms acceleration of the fitted family (frequency domain), g.
    pub steady_rms_accel_g: f64,
    /// Steady-state rms stroke of the fitted family (frequency domain), in.
    pub steady_rms_stroke_in: f64,
    /// Simulated passive rms acceleration over the case window, g.
    pub simulated_rms_accel_g: f64,
    /// Simulated passive rms stroke, in.
    pub simulated_rms_stroke_in: f64,
    /// Simulated passive peak acceleration, g.
    pub simulated_peak_accel_g: f64,
    /// Simulated passive peak stroke, in.
    pub simulated_peak_stroke_in: f64,
    /// Seeds tried for the peak match (0..seeds_tried).
    pub seeds_tried: u64,
}

/// The disturbance file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceFile {
    /// Name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Lowest frequency f0, Hz.
    pub f0: Scalar,
    /// Amplitude of the lowest sine, m.
    pub a0: Scalar,
    /// Spectral exponent p, 1.
    pub p: Scalar,
    /// Phase seed (ChaCha8).
    pub seed: u64,
    /// The fit that produced these values.
    pub fit: FitRecord,
}

impl DisturbanceFile {
    /// The file's JSON text (pretty, stable field order).
    pub fn to_json(&self) -> String {
        let qv =
            |x: &Scalar| serde_json::json!({"value": x.value, "unit": x.unit, "source": x.source});
        let v = serde_json::json!({
            "name": self.name,
            "description": self.description,
            "f0": qv(&self.f0),
            "a0": qv(&self.a0),
            "p": qv(&self.p),
            "seed": self.seed,
            "fit": self.fit,
        });
        let mut s = serde_json::to_string_pretty(&v).unwrap_or_default();
        s.push('\n');
        s
    }
}

/// A loaded, validated case.
#[derive(Debug, Clone)]
pub struct Case {
    /// Case name.
    pub name: String,
    /// Description.
    pub description: String,
    /// The case file.
    pub file: PathBuf,
    /// The plant.
    pub plant: Plant,
    /// Run settings.
    pub settings: SimSettings,
    /// The disturbance family.
    pub family: NineSineFamily,
    /// The vehicle's own passive body, before the case's suspension overrides (the passive
    /// reference of the thesis's comparisons).
    pub vehicle_body: Body,
}

fn q(ck: &mut Check, path: &str, x: &Scalar, unit: &str, min_exclusive: f64) -> f64 {
    if x.unit != unit {
        ck.fail(
            format!("{path}.unit"),
            format!("unit `{}` found, `{unit}` expected (SI)", x.unit),
        );
    }
    if !x.value.is_finite() || x.value <= min_exclusive {
        ck.fail(
            format!("{path}.value"),
            format!("value {} must be finite and > {min_exclusive}", x.value),
        );
    }
    x.value
}

/// The 1-DOF body of a vehicle file: `bodies[0].dofs[0]` (mass), `elements[0]` (stiffness,
/// damping, bump stop).
pub fn body_from_vehicle(vehicle: &crate::model::Vehicle) -> Result<Body, ModelError> {
    let v = &vehicle.desc;
    let invalid = |path: &str, msg: &str| ModelError::Invalid {
        file: vehicle.file.clone(),
        path: path.into(),
        message: msg.into(),
    };
    let mass = v
        .bodies
        .first()
        .and_then(|b| b.dofs.first())
        .map(|d| d.inertia.value)
        .ok_or_else(|| {
            invalid(
                "bodies[0].dofs[0]",
                "the thesis model needs the carbody lateral DOF",
            )
        })?;
    let el = v.elements.first().ok_or_else(|| {
        invalid(
            "elements[0]",
            "the thesis model needs the secondary lateral element",
        )
    })?;
    let (bump_clearance, bump_stiffness) = el
        .bump_stop
        .as_ref()
        .map(|b| (b.clearance.value, b.stiffness.value))
        .unwrap_or((f64::INFINITY, 0.0));
    Ok(Body {
        mass,
        stiffness: el.stiffness.as_ref().map(|s| s.value).unwrap_or(0.0),
        damping: el.damping.as_ref().map(|s| s.value).unwrap_or(0.0),
        bump_clearance,
        bump_stiffness,
    })
}

/// Read and validate a disturbance file.
pub fn load_disturbance(path: &Path) -> Result<(NineSineFamily, DisturbanceFile), ModelError> {
    let text = read(path)?;
    let f: DisturbanceFile = parse_json(path, &text)?;
    let mut ck = Check::default();
    let f0 = q(&mut ck, "f0", &f.f0, "Hz", 0.0);
    let a0 = q(&mut ck, "a0", &f.a0, "m", 0.0);
    let p = q(&mut ck, "p", &f.p, "1", f64::NEG_INFINITY);
    ck.finish(path)?;
    Ok((
        NineSineFamily {
            f0,
            a0,
            p,
            seed: f.seed,
        },
        f,
    ))
}

/// Read and validate a case file (and the vehicle and disturbance files it names).
pub fn load_case(path: impl AsRef<Path>) -> Result<Case, ModelError> {
    let path = path.as_ref();
    let text = read(path)?;
    let f: CaseFile = parse_json(path, &text)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let vehicle = crate::model::load_vehicle(dir.join(&f.vehicle))?;
    let (family, _) = load_disturbance(&dir.join(&f.disturbance))?;
    let mut ck = Check::default();
    let base = body_from_vehicle(&vehicle)?;
    let Body {
        mass,
        mut stiffness,
        mut damping,
        bump_clearance,
        bump_stiffness,
    } = base;
    if let Some(s) = &f.suspension {
        if let Some(k) = &s.stiffness {
            stiffness = q(&mut ck, "suspension.stiffness", k, "N/m", 0.0);
        }
        if let Some(c) = &s.damping {
            damping = q(&mut ck, "suspension.damping", c, "N*s/m", -1e-300);
        }
    }
    let r = &f.run;
    let settings = SimSettings {
        duration: q(&mut ck, "run.duration", &r.duration, "s", 0.0),
        transient: q(&mut ck, "run.transient", &r.transient, "s", -1e-300),
        step: q(&mut ck, "run.step", &r.step, "s", 0.0),
        record_interval: q(&mut ck, "run.record_interval", &r.record_interval, "s", 0.0),
    };
    if settings.transient >= settings.duration {
        ck.fail(
            "run.transient.value",
            format!(
                "transient {} s must be shorter than the duration {} s",
                settings.transient, settings.duration
            ),
        );
    }
    if settings.duration / settings.step.max(1e-300) > 1e9 {
        ck.fail(
            "run.step.value",
            format!(
                "{} s gives more than 1e9 steps: step too small",
                settings.step
            ),
        );
    }
    if settings.duration / settings.record_interval.max(1e-300) > 1e8 {
        ck.fail(
            "run.record_interval.value",
            format!(
                "{} s gives more than 1e8 trace samples: interval too small or run too long",
                settings.record_interval
            ),
        );
    }
    let controller = match &f.controller {
        ControllerFile::Passive => Controller::Passive,
        ControllerFile::IdealActive { k1, k2 } => Controller::IdealActive {
            k1: q(&mut ck, "controller.k1", k1, "kg", -1e-300),
            k2: q(&mut ck, "controller.k2", k2, "N*s/m", -1e-300),
        },
        ControllerFile::OnOff {
            k1,
            k2,
            lead,
            dead_zone,
            period,
        } => Controller::OnOff(OnOffParams {
            k1: q(&mut ck, "controller.k1", k1, "kg", -1e-300),
            k2: q(&mut ck, "controller.k2", k2, "N*s/m", -1e-300),
            lead: q(&mut ck, "controller.lead", lead, "s", -1e-300),
            dead_zone: q(&mut ck, "controller.dead_zone", dead_zone, "N", -1e-300),
            period: q(&mut ck, "controller.period", period, "s", 0.0),
        }),
        ControllerFile::SemiActive { k1, lock_up } => Controller::SemiActive {
            k1: q(&mut ck, "controller.k1", k1, "N*s/m", -1e-300),
            lock_up: *lock_up,
        },
    };
    let hardware = f.hardware.as_ref().map(|h| {
        let bore = q(&mut ck, "hardware.bore", &h.bore, "m", 0.0);
        let area = std::f64::consts::PI * bore * bore / 4.0;
        let height = q(
            &mut ck,
            "hardware.nominal_height",
            &h.nominal_height,
            "m",
            0.0,
        );
        let p_supply = q(
            &mut ck,
            "hardware.supply_pressure",
            &h.supply_pressure,
            "Pa",
            0.0,
        );
        let p_exhaust = q(
            &mut ck,
            "hardware.exhaust_pressure",
            &h.exhaust_pressure,
            "Pa",
            0.0,
        );
        if p_exhaust >= p_supply {
            ck.fail(
                "hardware.exhaust_pressure.value",
                format!("exhaust {p_exhaust} Pa must be below supply {p_supply} Pa"),
            );
        }
        let n = q(
            &mut ck,
            "hardware.polytropic_exponent",
            &h.polytropic_exponent,
            "1",
            0.0,
        );
        if !(1.0..=1.4).contains(&n) {
            ck.fail(
                "hardware.polytropic_exponent.value",
                format!("{n} outside [1, 1.4] (isothermal to adiabatic)"),
            );
        }
        CylinderPair {
            area,
            v0: area * height,
            n,
            p_supply,
            p_exhaust,
            t_supply: q(
                &mut ck,
                "hardware.supply_temperature",
                &h.supply_temperature,
                "K",
                0.0,
            ),
            orifice_area: q(
                &mut ck,
                "hardware.orifice_area",
                &h.orifice_area,
                "m^2",
                -1e-300,
            ),
            timing: ValveTiming {
                open_delay: q(&mut ck, "hardware.open_delay", &h.open_delay, "s", -1e-300),
                close_delay: q(
                    &mut ck,
                    "hardware.close_delay",
                    &h.close_delay,
                    "s",
                    -1e-300,
                ),
            },
            gas: Gas::default(),
        }
    });
    if matches!(controller, Controller::OnOff(_)) && hardware.is_none() {
        ck.fail("hardware", "the on_off controller needs `hardware`");
    }
    ck.finish(path)?;
    Ok(Case {
        name: f.name,
        description: f.description,
        file: path.to_path_buf(),
        plant: Plant {
            body: Body {
                mass,
                stiffness,
                damping,
                bump_clearance,
                bump_stiffness,
            },
            disturbance: family.build(),
            controller,
            hardware,
        },
        settings,
        family,
        vehicle_body: base,
    })
}
