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
        ModelError::Io { source, .. } => invalid(
            spec,
            "model".into(),
            format!(
                "cannot read vehicle file {}: {source}",
                spec.model_file.display()
            ),
        ),
        other => other,
    })?;
    let ss = assemble(&vehicle, &assembly_options(spec))?;
    let (q, r, n) = weights(&ss, spec)?;
    Ok(Problem {
        vehicle,
        spec: spec.clone(),
        ss,
        q,
        r,
        n,
    })
}

/// (Q, R, N).
pub type Weights = (Mat<f64>, Mat<f64>, Mat<f64>);

/// Q, R, N of the spec's weights on the model `ss` (signal names and units checked).
pub fn weights(ss: &StateSpace, spec: &Spec) -> Result<Weights, ModelError> {
    let (nx, nu) = (ss.a.nrows(), ss.b.ncols());
    let mut q = Mat::<f64>::zeros(nx, nx);
    let mut r = Mat::<f64>::zeros(nu, nu);
    let mut n = Mat::<f64>::zeros(nx, nu);
    for (i, w) in spec.desc.outputs.iter().enumerate() {
        let Some(o) = ss.output(&w.signal) else {
            let known: Vec<_> = ss.outputs.iter().map(|s| s.name.as_str()).collect();
            return Err(invalid(
                spec,
                format!("outputs[{i}].signal"),
                format!(
                    "unknown output \"{}\"; the model has: {}",
                    w.signal,
                    known.join(", ")
                ),
            ));
        };
        if w.max.unit != ss.outputs[o].unit {
            return Err(invalid(
                spec,
                format!("outputs[{i}].max.unit"),
                format!(
                    "unit \"{}\" found, \"{}\" expected for {}",
                    w.max.unit, ss.outputs[o].unit, w.signal
                ),
            ));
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
            return Err(invalid(
                spec,
                format!("inputs[{i}].signal"),
                format!(
                    "unknown input \"{}\"; the model has: {}",
                    w.signal,
                    known.join(", ")
                ),
            ));
        };
        if w.max.unit != ss.inputs[u].unit {
            return Err(invalid(
                spec,
                format!("inputs[{i}].max.unit"),
                format!(
                    "unit \"{}\" found, \"{}\" expected for {}",
                    w.max.unit, ss.inputs[u].unit, w.signal
                ),
            ));
        }
        r[(u, u)] += w.weight / (w.max.value * w.max.value);
        covered[u] = true;
    }
    if let Some(j) = covered.iter().position(|c| !c) {
        return Err(invalid(
            spec,
            "inputs".into(),
            format!(
                "input \"{}\" has no weight: every input needs one (R must be positive definite)",
                ss.inputs[j].name
            ),
        ));
    }
    Ok((q, r, n))
}

/// Sampled-data design: the ZOH model and its DARE solution for the spec's control period.
#[derive(Debug, Clone)]
pub struct Sampled {
    /// Control period h, s.
    pub period: f64,
    /// Φ = e^{Ah}.
    pub phi: Mat<f64>,
    /// Γ = ∫₀ʰ e^{As} ds B.
    pub gamma: Mat<f64>,
    /// The DARE solution (gain Kd, poles in the z-plane, certificate).
    pub solution: crate::control::RiccatiSolution,
}

/// A finished LQR design.
#[derive(Debug, Clone)]
pub struct Synthesis {
    /// The problem it solved.
    pub problem: Problem,
    /// The CARE solution (gain K, closed-loop poles, certificate).
    pub care: crate::control::RiccatiSolution,
    /// The sampled-data gain, when the spec gives a control period.
    pub sampled: Option<Sampled>,
}

/// Failure of a synthesis.
#[derive(Debug, thiserror::Error)]
pub enum SolveError {
    /// Setting up the problem failed.
    #[error(transparent)]
    Setup(#[from] SynthError),
    /// The Riccati solve failed (with its diagnosis).
    #[error("{model}: LQR synthesis failed: {source}")]
    Riccati {
        /// Model name.
        model: String,
        /// The solver's error.
        source: crate::control::ControlError,
    },
}

/// LQR gains for a spec: the CARE and, with a sample period, the DARE of the ZOH model with the
/// continuous cost sampled over one period (Van Loan 1978), so that both gains minimise the
/// same cost.
pub fn synthesize(spec: &Spec) -> Result<Synthesis, SolveError> {
    let problem = prepare(spec)?;
    let s = crate::control::RiccatiSettings::default();
    let p = &problem;
    let model = p.vehicle.desc.name.clone();
    let err = |source| SolveError::Riccati {
        model: model.clone(),
        source,
    };
    // Solve in balanced coordinates x = T x̃ (T diagonal, powers of two: exact), then map back.
    let t = balance(&p.ss.a);
    let (a, b, q, n) = (
        similar(p.ss.a.as_ref(), &t),
        left(p.ss.b.as_ref(), &t),
        congruent(p.q.as_ref(), &t),
        right_scale(p.n.as_ref(), &t),
    );
    let mut care = crate::control::solve_care(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        p.r.as_ref(),
        Some(n.as_ref()),
        &s,
    )
    .map_err(err)?;
    unscale(&mut care, &t);
    let sampled = match &spec.desc.sample_period {
        None => None,
        Some(h) => {
            let h = h.value;
            let (phi, gamma) =
                crate::control::discretize::c2d_zoh(a.as_ref(), b.as_ref(), h).map_err(err)?;
            let (qd, rd, nd) = crate::control::discretize::sampled_lqr_weights(
                a.as_ref(),
                b.as_ref(),
                q.as_ref(),
                p.r.as_ref(),
                Some(n.as_ref()),
                h,
            )
            .map_err(err)?;
            let qd = symmetrise(&qd);
            let rd = symmetrise(&rd);
            let mut solution = crate::control::solve_dare(
                phi.as_ref(),
                gamma.as_ref(),
                qd.as_ref(),
                rd.as_ref(),
                Some(nd.as_ref()),
                &s,
            )
            .map_err(err)?;
            unscale(&mut solution, &t);
            // Φ and Γ in the model's own (unscaled) coordinates
            let tinv: Vec<f64> = t.iter().map(|v| 1.0 / v).collect();
            let phi = similar(phi.as_ref(), &tinv);
            let gamma = left(gamma.as_ref(), &tinv);
            Some(Sampled {
                period: h,
                phi,
                gamma,
                solution,
            })
        }
    };
    Ok(Synthesis {
        problem,
        care,
        sampled,
    })
}

/// Diagonal balancing (moved to [`crate::control::balance`], which the PBH diagnosis also uses).
pub use crate::control::balance::balance;
use crate::control::balance::{congruent, left, right_scale, similar};

/// Map a solution of the balanced problem back: X = T⁻¹X̃T⁻¹, K = K̃T⁻¹ (eigenvalues unchanged).
/// The certificate refers to the coordinates the solver certified: this balancing's x = T x̂
/// composed with the solver's own x̂ = T′x̃ (`Certificate::state_scaling`), so the gain file
/// records x = (T T′) x̃ against the model's states.
fn unscale(s: &mut crate::control::RiccatiSolution, t: &[f64]) {
    (s.x, s.k) = crate::control::balance::unscale_solution(s.x.as_ref(), s.k.as_ref(), t);
    let total = match &s.certificate.state_scaling {
        Some(inner) => t.iter().zip(inner).map(|(a, b)| a * b).collect(),
        None => t.to_vec(),
    };
    s.certificate.state_scaling = Some(total);
}

fn symmetrise(m: &Mat<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| 0.5 * (m[(i, j)] + m[(j, i)]))
}

/// The certificate as JSON (every field, named as in [`crate::control::Certificate`]).
pub fn certificate_json(c: &crate::control::Certificate) -> serde_json::Value {
    let num = |v: f64| {
        if v.is_finite() {
            serde_json::json!(v)
        } else {
            serde_json::Value::Null
        }
    };
    serde_json::json!({
        "relative_residual": num(c.relative_residual),
        "residual_norm": num(c.residual_norm),
        "condition_estimate": num(c.condition_estimate),
        "forward_error_estimate": num(c.forward_error_estimate),
        "imaginary_axis_distance": num(c.imaginary_axis_distance),
        "dichotomy_threshold": num(c.dichotomy_threshold),
        "inverse_sep_estimate": num(c.inverse_sep_estimate),
        "separation": num(c.separation),
        "refinement_steps": c.refinement_steps,
        "sign_iterations": c.sign_iterations,
        "scaling": num(c.scaling),
        "state_scaling": c.state_scaling,
        "method": c.method,
    })
}

fn rows(m: &Mat<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

/// The gain file of a synthesis (hashes of the model and spec files as they are on disk).
pub fn gain_file(s: &Synthesis) -> std::io::Result<crate::report::gains::GainFile> {
    use crate::report::gains::{DiscreteGains, FileRef, GainFile, SignalRef, SCHEMA};
    let p = &s.problem;
    let poles = |v: &[(f64, f64)]| v.iter().map(|&(re, im)| [re, im]).collect::<Vec<_>>();
    Ok(GainFile {
        schema: SCHEMA.into(),
        model: FileRef::of(&p.vehicle.desc.name, &p.spec.model_file)?,
        spec: FileRef::of(&p.spec.desc.name, &p.spec.file)?,
        speed: p.ss.speed,
        law: "u = -K x (continuous); u[k] = -Kd x[k] held for one period (discrete)".into(),
        states: p.ss.states.iter().map(SignalRef::from).collect(),
        inputs: p.ss.inputs.iter().map(SignalRef::from).collect(),
        k: rows(&s.care.k),
        closed_loop_poles: poles(&s.care.closed_loop_eigenvalues),
        certificate: certificate_json(&s.care.certificate),
        discrete: s.sampled.as_ref().map(|d| DiscreteGains {
            period: d.period,
            kd: rows(&d.solution.k),
            closed_loop_poles: poles(&d.solution.closed_loop_eigenvalues),
            certificate: certificate_json(&d.solution.certificate),
        }),
    })
}
