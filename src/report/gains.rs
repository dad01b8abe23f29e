//! Gain files for deployment: JSON (schema `skyhook.gains/1`) and a C header with the same content.
//!
//! Deterministic: the same model, spec and solver give the same bytes (no timestamps; floats
//! printed by the shortest round-trip representation in JSON and with 17 significant digits in C).
use crate::linear::Signal;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::Path;

/// Schema identifier written into every gain file.
pub const SCHEMA: &str = "skyhook.gains/1";

/// A file the gains were computed from: its name (not its path) and the SHA-256 of its bytes.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FileRef {
    /// Name given inside the file.
    pub name: String,
    /// File name (no directories: gain files name no machine paths).
    pub file: String,
    /// SHA-256 of the file's bytes, lower-case hex.
    pub sha256: String,
}

impl FileRef {
    /// Describe a file on disk.
    pub fn of(name: &str, path: &Path) -> std::io::Result<FileRef> {
        let bytes = std::fs::read(path)?;
        Ok(FileRef {
            name: name.into(),
            file: path
                .file_name()
                .map(|s| s.to_string_lossy().to_string())
                .unwrap_or_default(),
            sha256: sha256_hex(&bytes),
        })
    }
}

/// SHA-256 of bytes as lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let d = Sha256::digest(bytes);
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// A named signal as stored in a gain file.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SignalRef {
    /// Name.
    pub name: String,
    /// SI unit.
    pub unit: String,
}

impl From<&Signal> for SignalRef {
    fn from(s: &Signal) -> Self {
        SignalRef {
            name: s.name.clone(),
            unit: s.unit.clone(),
        }
    }
}

/// The sampled-data gain: `u[k] = −Kd x[k]`, held for one period.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DiscreteGains {
    /// Control period, s.
    pub period: f64,
    /// Gain matrix (inputs × states).
    #[serde(rename = "Kd")]
    pub kd: Vec<Vec<f64>>,
    /// Closed-loop eigenvalues of Φ − Γ Kd (z-plane), [re, im].
    pub closed_loop_poles: Vec<[f64; 2]>,
    /// The DARE solve's certificate.
    pub certificate: serde_json::Value,
}

/// A gain file.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GainFile {
    /// Always [`SCHEMA`].
    pub schema: String,
    /// The vehicle model file.
    pub model: FileRef,
    /// The spec file.
    pub spec: FileRef,
    /// Running speed of the design, m/s.
    pub speed: Option<f64>,
    /// The control law.
    pub law: String,
    /// States, in the order of K's columns.
    pub states: Vec<SignalRef>,
    /// Inputs, in the order of K's rows.
    pub inputs: Vec<SignalRef>,
    /// Continuous-time gain matrix (inputs × states): u = −K x.
    #[serde(rename = "K")]
    pub k: Vec<Vec<f64>>,
    /// Closed-loop eigenvalues of A − B K, [re, im].
    pub closed_loop_poles: Vec<[f64; 2]>,
    /// The CARE solve's certificate (residual, condition, forward error, …).
    pub certificate: serde_json::Value,
    /// The sampled-data gain when the spec gives a control period.
    #[serde(default)]
    pub discrete: Option<DiscreteGains>,
}

impl GainFile {
    /// The JSON text (pretty, deterministic, trailing newline).
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).unwrap_or_default();
        s.push('\n');
        s
    }

    /// Read a gain file, naming the JSON path of any error.
    pub fn load(path: &Path) -> Result<GainFile, crate::model::ModelError> {
        let text = crate::model::error::read(path)?;
        let g: GainFile = crate::model::error::parse_json(path, &text)?;
        if g.schema != SCHEMA {
            return Err(crate::model::ModelError::Invalid {
                file: path.to_path_buf(),
                path: "schema".into(),
                message: format!("\"{}\" found, \"{SCHEMA}\" expected", g.schema),
            });
        }
        let (m, n) = (g.inputs.len(), g.states.len());
        if g.k.len() != m
            || g.k
                .iter()
                .any(|r| r.len() != n || r.iter().any(|v| !v.is_finite()))
        {
            return Err(crate::model::ModelError::Invalid {
                file: path.to_path_buf(),
                path: "K".into(),
                message: format!("must be {m}×{n} finite numbers (inputs × states)"),
            });
        }
        Ok(g)
    }

    /// The same content as a C header for an embedded controller.
    pub fn to_c_header(&self) -> String {
        let ident = |s: &str| -> String {
            s.chars()
                .map(|c| {
                    if c.is_ascii_alphanumeric() {
                        c.to_ascii_uppercase()
                    } else {
                        '_'
                    }
                })
                .collect()
        };
        let num = |v: f64| format!("{v:.16e}");
        let guard = format!("SKYHOOK_GAINS_{}_H", ident(&self.model.name));
        let mut h = String::new();
        h += &format!(
            "/* Generated by skyhook {} — do not edit. Schema {}. */\n",
            env!("CARGO_PKG_VERSION"),
            self.schema
        );
        h += &format!(
            "/* model {} ({}) sha256 {} */\n",
            self.model.name, self.model.file, self.model.sha256
        );
        h += &format!(
            "/* spec  {} ({}) sha256 {} */\n",
            self.spec.name, self.spec.file, self.spec.sha256
        );
        h += &format!(
            "/* law: {}; speed {} m/s */\n",
            self.law,
            self.speed.map(num).unwrap_or("-".into())
        );
        h += &format!("#ifndef {guard}\n#define {guard}\n\n");
        h += &format!(
            "#define SKYHOOK_MODEL_SHA256 \"{}\"\n#define SKYHOOK_SPEC_SHA256 \"{}\"\n",
            self.model.sha256, self.spec.sha256
        );
        h += &format!(
            "#define SKYHOOK_N_STATES {}\n#define SKYHOOK_N_INPUTS {}\n\n",
            self.states.len(),
            self.inputs.len()
        );
        let names = |title: &str, s: &[SignalRef]| -> String {
            let mut o = format!("static const char *const {title}[] = {{\n");
            for x in s {
                o += &format!("    \"{}\", /* {} */\n", x.name, x.unit);
            }
            o + "};\n"
        };
        h += &names("SKYHOOK_STATE_NAMES", &self.states);
        h += &names("SKYHOOK_INPUT_NAMES", &self.inputs);
        let mat = |title: &str, k: &[Vec<f64>]| -> String {
            let mut o = format!("\n/* u = -K x: rows are inputs, columns states (SI units as named above) */\nstatic const double {title}[{}][{}] = {{\n", k.len(), k.first().map_or(0, Vec::len));
            for row in k {
                o += "    {";
                o += &row.iter().map(|v| num(*v)).collect::<Vec<_>>().join(", ");
                o += "},\n";
            }
            o + "};\n"
        };
        h += &mat("SKYHOOK_K", &self.k);
        if let Some(d) = &self.discrete {
            h += &format!("\n#define SKYHOOK_PERIOD_S {}\n", num(d.period));
            h += &mat("SKYHOOK_KD", &d.kd);
        }
        h += &format!("\n#endif /* {guard} */\n");
        h
    }
}
