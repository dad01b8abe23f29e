//! LQR synthesis from a spec: Bryson-scaled output and input weights → Q, R, N → Riccati → gains.
//!
//! With weighted outputs y = C x + Du u and weights Q_y = diag(w_i/max_i²), R_u = diag(w_j/max_j²),
//! the cost ∫ yᵀQ_y y + uᵀR_u u dt is the standard LQR cost with
//! Q = Cᵀ Q_y C, N = Cᵀ Q_y Du, R = R_u + Duᵀ Q_y Du (the cross term N appears whenever a weighted
//! output has feedthrough from the input, e.g. accelerations of the hydraulic model).
#![allow(non_snake_case)]
use crate::linear::{assemble, AssemblyOptions, PneumaticInputs, StateSpace};
use crate::model::spec::Spec;
use crate::model::{load_vehicle, ModelError, Vehicle};
use faer::Mat;

/// Everything of a synthesis problem before the Riccati solve.
#[derive(Debug, Clone)]
pub struct Problem {
    /// The vehicle.
    pub vehicle: Vehicle,
    /// The spec.
    pub spec: Spec,
    /// The linear model at the spec's speed.
    pub ss: StateSpace,
    /// State weight Q = Cᵀ Q_y C.
    pub q: Mat<f64>,
    /// Input weight R = R_u + Duᵀ Q_y Du.
    pub r: Mat<f64>,
    /// Cross weight N = Cᵀ Q_y Du.
    pub n: Mat<f64>,
}

/// Failure to set up a synthesis problem.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    /// Bad model or spec file.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The model cannot be assembled.
    #[error(transparent)]
    Assembly(#[from] crate::linear::AssemblyError),
}

fn invalid(spec: &Spec, path: String, message: String) -> ModelError {
    ModelError::Invalid {
        file: spec.file.clone(),
        path,
        message,
    }
}

/// Assembly options a spec asks for (speed, pneumatic input layout).
pub fn assembly_options(spec: &Spec) -> AssemblyOptions {
    AssemblyOptions {
        speed: spec.desc.speed.as_ref().map(|s| s.value),
        pneumatic_inputs: if spec.desc.pneumatic_inputs == Some(6) {
            PneumaticInputs::PerChamber
        } else {
            PneumaticInputs::Combined
        },
        creep: true,
    }
}

/// Load the spec's vehicle, assemble it at the spec's speed and build the weights.
pub fn prepare(spec: &Spec) -> Result<Problem, SynthError> {
    let vehicle = load_vehicle(&spec.model_file).map_err(|e| match e {
        ModelError::Io { source, .. } => invalid(spec, "model".into(), format!("cannot read vehicle file {}: {source}", spec.model_file.display())),
        other => other,
    })?;
    let ss = assemble(&vehicle, &assembly_options(spec))?;
    let (q, r, n) = weights(&ss, spec)?;
    Ok(Problem { vehicle, spec: spec.clone(), ss, q, r, n })
}

/// Q, R, N of the spec's weights on the model `ss` (signal names and units checked).
pub fn weights(ss: &StateSpace, spec: &Spec) -> Result<(Mat<f64>, Mat<f64>, Mat<f64>), ModelError> {
    let (nx, nu) = (ss.a.nrows(), ss.b.ncols());
    let mut q = Mat::<f64>::zeros(nx, nx);
    let mut r = Mat::<f64>::zeros(nu, nu);
    let mut n = Mat::<f64>::zeros(nx, nu);
    for (i, w) in spec.desc.outputs.iter().enumerate() {
        let Some(o) = ss.output(&w.signal) else {
            let known: Vec<_> = ss.outputs.iter().map(|s| s.name.as_str()).collect();
            return Err(invalid(spec, format!("outputs[{i}].signal"), format!("unknown output \"{}\"; the model has: {}", w.signal, known.join(", "))));
        };
        if w.max.unit != ss.outputs[o].unit {
            return Err(invalid(spec, format!("outputs[{i}].max.unit"), format!("unit \"{}\" found, \"{}\" expected for {}", w.max.unit, ss.outputs[o].unit, w.signal)));
        }
        let qy = w.weight / (w.max.value * w.max.value);
        for a in 0..nx {
            for b in 0..nx {
                q[(a, b)] += qy * ss.c[(o, a)] * ss.c[(o, b)];
            }
            for b in 0..nu {
                n[(a, b)] += qy * ss.c[(o, a)] * ss.du[(o, b)];
            }
        }
        for a in 0..nu {
            for b in 0..nu {
                r[(a, b)] += qy * ss.du[(o, a)] * ss.du[(o, b)];
            }
        }
    }
    let mut covered = vec![false; nu];
    for (i, w) in spec.desc.inputs.iter().enumerate() {
        let Some(u) = ss.input(&w.signal) else {
            let known: Vec<_> = ss.inputs.iter().map(|s| s.name.as_str()).collect();
            return Err(invalid(spec, format!("inputs[{i}].signal"), format!("unknown input \"{}\"; the model has: {}", w.signal, known.join(", "))));
        };
        if w.max.unit != ss.inputs[u].unit {
            return Err(invalid(spec, format!("inputs[{i}].max.unit"), format!("unit \"{}\" found, \"{}\" expected for {}", w.max.unit, ss.inputs[u].unit, w.signal)));
        }
        r[(u, u)] += w.weight / (w.max.value * w.max.value);
        covered[u] = true;
    }
    if let Some(j) = covered.iter().position(|c| !c) {
        return Err(invalid(spec, "inputs".into(), format!("input \"{}\" has no weight: every input needs one (R must be positive definite)", ss.inputs[j].name)));
    }
    Ok((q, r, n))
}
