//! Controller specification (`models/<vehicle>.spec.json`): LQR weights on named outputs and
//! inputs (Bryson scaling by each signal's largest allowed value), the design speed, an optional
//! sample period, the hardware delay, and the thresholds `skyhook check` holds the design to.
use super::error::{parse_json, read, Check, ModelError};
use super::quantity::Scalar;
use serde::Deserialize;
use std::path::{Path, PathBuf};

fn one() -> f64 {
    1.0
}

/// The spec file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecFile {
    /// Short name.
    pub name: String,
    /// What the design is for.
    pub description: String,
    /// Vehicle model file, relative to the spec file's folder.
    pub model: String,
    /// Running speed the gains are designed at, m/s (default: the model's design speed).
    #[serde(default)]
    pub speed: Option<Scalar>,
    /// Pneumatic input layout: 6 (per chamber) or 3 (combined); default 3.
    #[serde(default)]
    pub pneumatic_inputs: Option<u8>,
    /// Weighted outputs: J = ∫ Σ wᵢ (yᵢ/maxᵢ)² + Σ wⱼ (uⱼ/maxⱼ)² dt.
    pub outputs: Vec<Weight>,
    /// Weighted inputs (every input must appear: R must be positive definite).
    pub inputs: Vec<Weight>,
    /// Control period of the digital controller, s; when given, the discrete gain is computed
    /// too (DARE of the zero-order-hold model with the sampled continuous cost).
    #[serde(default)]
    pub sample_period: Option<Scalar>,
    /// Pure delay of the actuator hardware in the loop (valve delay), s.
    #[serde(default)]
    pub hardware_delay: Option<Scalar>,
    /// Thresholds for `skyhook check`.
    #[serde(default)]
    pub check: Option<Thresholds>,
}

/// One weighted signal.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Weight {
    /// Signal name in the assembled model (`carbody.y.acc`, `act.left.duty`, …).
    pub signal: String,
    /// Largest allowed value (Bryson's rule: the weight is `weight / max²`), in the signal's unit.
    pub max: Scalar,
    /// Relative weight (default 1).
    #[serde(default = "one")]
    pub weight: f64,
    /// Why this signal is weighted and this value chosen.
    pub why: String,
}

/// A delay-margin requirement: seconds, or `"hardware"` = hardware delay + one control period.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum DelayRequirement {
    /// Explicit requirement, s.
    Seconds(Scalar),
    /// The keyword `"hardware"`.
    Keyword(String),
}

/// Pass/fail thresholds of `skyhook check`, evaluated at every speed of the grid.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Thresholds {
    /// Speed grid as factors of the design speed: [lowest, highest].
    pub speed_factors: [f64; 2],
    /// Number of speeds in the grid (default 20).
    #[serde(default)]
    pub speed_points: Option<usize>,
    /// Smallest acceptable loop-at-a-time gain margin (upward and downward), dB.
    #[serde(default)]
    pub gain_margin: Option<Scalar>,
    /// Smallest acceptable loop-at-a-time phase margin, deg.
    #[serde(default)]
    pub phase_margin: Option<Scalar>,
    /// Smallest acceptable loop-at-a-time delay margin.
    #[serde(default)]
    pub delay_margin: Option<DelayRequirement>,
    /// Smallest acceptable closed-loop damping ratio, 1.
    #[serde(default)]
    pub min_damping_ratio: Option<Scalar>,
    /// Largest acceptable closed-loop spectral abscissa max Re λ, 1/s.
    #[serde(default)]
    pub max_spectral_abscissa: Option<Scalar>,
    /// Smallest acceptable multi-loop disk gain margin, dB.
    #[serde(default)]
    pub disk_margin: Option<Scalar>,
}

/// A parsed and checked spec, with the path of its vehicle model resolved.
#[derive(Debug, Clone)]
pub struct Spec {
    /// The description.
    pub desc: SpecFile,
    /// The spec file.
    pub file: PathBuf,
    /// The vehicle model file (resolved against the spec's folder).
    pub model_file: PathBuf,
}

impl Spec {
    /// Check a spec description (signal names are checked later, against the assembled model).
    pub fn new(desc: SpecFile, file: impl AsRef<Path>) -> Result<Spec, ModelError> {
        let file = file.as_ref().to_path_buf();
        let mut ck = Check::default();
        if let Some(s) = &desc.speed {
            positive(&mut ck, "speed", s, "m/s");
        }
        if let Some(p) = desc.pneumatic_inputs {
            if p != 3 && p != 6 {
                ck.fail("pneumatic_inputs", format!("{p} found, 3 or 6 expected"));
            }
        }
        if desc.outputs.is_empty() {
            ck.fail("outputs", "at least one weighted output is needed");
        }
        for (list, ws) in [("outputs", &desc.outputs), ("inputs", &desc.inputs)] {
            let mut seen = std::collections::HashSet::new();
            for (i, w) in ws.iter().enumerate() {
                let p = format!("{list}[{i}]");
                if !seen.insert(w.signal.clone()) {
                    ck.fail(
                        format!("{p}.signal"),
                        format!("signal \"{}\" weighted twice", w.signal),
                    );
                }
                if !w.max.value.is_finite() || w.max.value <= 0.0 {
                    ck.fail(
                        format!("{p}.max"),
                        format!("value {} must be positive", w.max.value),
                    );
                }
                if !w.weight.is_finite() || w.weight <= 0.0 {
                    ck.fail(
                        format!("{p}.weight"),
                        format!("value {} must be positive", w.weight),
                    );
                }
                if w.why.trim().is_empty() {
                    ck.fail(format!("{p}.why"), "say why this signal is weighted");
                }
            }
        }
        if let Some(s) = &desc.sample_period {
            positive(&mut ck, "sample_period", s, "s");
        }
        if let Some(s) = &desc.hardware_delay {
            if !s.value.is_finite() || s.value < 0.0 {
                ck.fail("hardware_delay", format!("value {} must be ≥ 0", s.value));
            }
            if s.unit != "s" {
                ck.fail(
                    "hardware_delay.unit",
                    format!("unit \"{}\" found, \"s\" expected", s.unit),
                );
            }
        }
        if let Some(t) = &desc.check {
            let [lo, hi] = t.speed_factors;
            if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi) {
                ck.fail(
                    "check.speed_factors",
                    format!("[{lo}, {hi}] must be positive and increasing"),
                );
            }
            if t.speed_points == Some(0) {
                ck.fail("check.speed_points", "must be at least 1");
            }
            for (f, q, u) in [
                ("gain_margin", &t.gain_margin, "dB"),
                ("phase_margin", &t.phase_margin, "deg"),
                ("min_damping_ratio", &t.min_damping_ratio, "1"),
                ("disk_margin", &t.disk_margin, "dB"),
            ] {
                if let Some(q) = q {
                    positive(&mut ck, &format!("check.{f}"), q, u);
                }
            }
            if let Some(q) = &t.max_spectral_abscissa {
                if !q.value.is_finite() || q.unit != "1/s" {
                    ck.fail(
                        "check.max_spectral_abscissa",
                        format!(
                            "finite value in \"1/s\" expected, found {} {}",
                            q.value, q.unit
                        ),
                    );
                }
            }
            match &t.delay_margin {
                Some(DelayRequirement::Seconds(q)) => {
                    positive(&mut ck, "check.delay_margin", q, "s")
                }
                Some(DelayRequirement::Keyword(k)) if k != "hardware" => ck.fail(
                    "check.delay_margin",
                    format!("\"{k}\" found, a quantity in s or \"hardware\" expected"),
                ),
                Some(DelayRequirement::Keyword(_))
                    if desc.hardware_delay.is_none() || desc.sample_period.is_none() =>
                {
                    ck.fail(
                        "check.delay_margin",
                        "\"hardware\" needs `hardware_delay` and `sample_period`",
                    )
                }
                Some(DelayRequirement::Keyword(_)) => {}
                None => {}
            }
        }
        ck.finish(&file)?;
        let dir = file.parent().map(Path::to_path_buf).unwrap_or_default();
        let model_file = dir.join(&desc.model);
        Ok(Spec {
            desc,
            file,
            model_file,
        })
    }

    /// The delay-margin requirement in seconds, if any.
    pub fn delay_requirement(&self) -> Option<f64> {
        match self.desc.check.as_ref()?.delay_margin.as_ref()? {
            DelayRequirement::Seconds(q) => Some(q.value),
            DelayRequirement::Keyword(_) => Some(
                self.desc.hardware_delay.as_ref()?.value + self.desc.sample_period.as_ref()?.value,
            ),
        }
    }
}

fn positive(ck: &mut Check, path: &str, q: &Scalar, unit: &str) {
    if !q.value.is_finite() || q.value <= 0.0 {
        ck.fail(path, format!("value {} must be positive", q.value));
    }
    if q.unit != unit {
        ck.fail(
            format!("{path}.unit"),
            format!("unit \"{}\" found, \"{unit}\" expected", q.unit),
        );
    }
}

/// Read and check a spec file.
pub fn load_spec(path: impl AsRef<Path>) -> Result<Spec, ModelError> {
    let path = path.as_ref();
    let text = read(path)?;
    let desc: SpecFile = parse_json(path, &text)?;
    Spec::new(desc, path)
}

/// The conventional spec file of a vehicle file: `models/NAME.json` → `models/NAME.spec.json`.
pub fn default_spec_path(model: &Path) -> PathBuf {
    let stem = model
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    model.with_file_name(format!("{stem}.spec.json"))
}
