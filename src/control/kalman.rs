//! Kalman filter gain by the dual CARE.
//!
//! For ẋ = A x + B u + G w, y = C x + v, E(wwᵀ) = Qn, E(vvᵀ) = Rn, E(wvᵀ) = Nn, the steady-state
//! error covariance P solves
//! A P + P Aᵀ − (P Cᵀ + G Nn) Rn⁻¹ (C P + Nnᵀ Gᵀ) + G Qn Gᵀ = 0, i.e. the CARE of
//! (Aᵀ, Cᵀ, G Qn Gᵀ, Rn, G Nn), and the estimator gain is L = (P Cᵀ + G Nn) Rn⁻¹, with the
//! estimator x̂' = A x̂ + B u + L (y − C x̂) and A − L C stable.
#![allow(non_snake_case)]

use super::error::ControlError;
use super::product::mm;
use super::riccati::{solve_care, Certificate, RiccatiSettings};
use faer::{Mat, MatRef};

/// A steady-state Kalman filter.
#[derive(Clone, Debug)]
pub struct KalmanGain {
    /// Estimator gain L (n×p).
    pub l: Mat<f64>,
    /// Steady-state error covariance P (n×n).
    pub p: Mat<f64>,
    /// Eigenvalues of A − L C, sorted.
    pub estimator_eigenvalues: Vec<(f64, f64)>,
    /// Certificate of the dual CARE.
    pub certificate: Certificate,
}

/// Kalman gain for (A, C, G, Qn, Rn, Nn); see the module docs. Preconditions: (A, C) detectable,
/// Rn ≻ 0, G Qn Gᵀ − G Nn Rn⁻¹ Nnᵀ Gᵀ ⪰ 0.
pub fn kalman(
    a: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
    g: MatRef<'_, f64>,
    qn: MatRef<'_, f64>,
    rn: MatRef<'_, f64>,
    nn: Option<MatRef<'_, f64>>,
    s: &RiccatiSettings,
) -> Result<KalmanGain, ControlError> {
    if g.nrows() != a.nrows() {
        return Err(ControlError::DimensionMismatch {
            matrix: "G",
            expected: (a.nrows(), g.ncols()),
            found: (g.nrows(), g.ncols()),
        });
    }
    if qn.nrows() != g.ncols() || qn.ncols() != g.ncols() {
        return Err(ControlError::DimensionMismatch {
            matrix: "Qn",
            expected: (g.ncols(), g.ncols()),
            found: (qn.nrows(), qn.ncols()),
        });
    }
    if let Some(nn) = nn {
        if nn.nrows() != g.ncols() || nn.ncols() != c.nrows() {
            return Err(ControlError::DimensionMismatch {
                matrix: "Nn",
                expected: (g.ncols(), c.nrows()),
                found: (nn.nrows(), nn.ncols()),
            });
        }
    }
    let q = mm(mm(g, qn).as_ref(), g.transpose());
    let cross = nn.map(|nn| mm(g, nn));
    let sol = solve_care(
        a.transpose(),
        c.transpose(),
        q.as_ref(),
        rn,
        cross.as_ref().map(|m| m.as_ref()),
        s,
    )?;
    // dual closed loop Aᵀ − Cᵀ K has the eigenvalues of A − Kᵀ C = A − L C
    Ok(KalmanGain {
        l: sol.k.transpose().to_owned(),
        p: sol.x,
        estimator_eigenvalues: sol.closed_loop_eigenvalues,
        certificate: sol.certificate,
    })
}

/// A steady-state discrete Kalman filter (current-estimate form).
#[derive(Clone, Debug)]
pub struct DiscreteKalman {
    /// Measurement-update gain M = P Cᵀ (C P Cᵀ + R)⁻¹ (n×p): x̂[k|k] = x̂[k|k−1] + M (y − C x̂).
    pub m: Mat<f64>,
    /// Predictor gain L = Φ M.
    pub l: Mat<f64>,
    /// A-priori (prediction) error covariance P, the DARE solution.
    pub p: Mat<f64>,
    /// A-posteriori error covariance P − M C P.
    pub p_filtered: Mat<f64>,
    /// Eigenvalues of Φ − L C (inside the unit circle), sorted.
    pub estimator_eigenvalues: Vec<(f64, f64)>,
    /// Certificate of the dual DARE.
    pub certificate: Certificate,
}

/// Steady-state Kalman filter of `x[k+1] = Φ x[k] + Γ u[k] + w[k]`, `y[k] = C x[k] + v[k]` with
/// E(w wᵀ) = Qd, E(v vᵀ) = Rd (uncorrelated): the prediction covariance P is the stabilising
/// solution of the dual DARE (Φᵀ, Cᵀ, Qd, Rd),
/// P = Φ P Φᵀ − Φ P Cᵀ (C P Cᵀ + Rd)⁻¹ C P Φᵀ + Qd (Anderson & Moore, Optimal Filtering, 1979,
/// §4.4), with the measurement-update gain M = P Cᵀ (C P Cᵀ + Rd)⁻¹. `scaling` t (optional,
/// positive) solves in the coordinates x = diag(t) x̃ with the measurements scaled to unit noise
/// (y = diag(√Rd_ii) ỹ), which leaves P and M unchanged in exact arithmetic but evens out
/// mixed units. Preconditions: (Φ, C) detectable, Rd ≻ 0, Qd ⪰ 0 with no unexcited mode on the
/// unit circle.
pub fn dkalman(
    phi: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
    qd: MatRef<'_, f64>,
    rd: MatRef<'_, f64>,
    scaling: Option<&[f64]>,
) -> Result<DiscreteKalman, ControlError> {
    let n = phi.nrows();
    let p = c.nrows();
    super::error::check_shape("Phi", phi, n, n)?;
    super::error::check_shape("C", c, p, n)?;
    super::error::check_shape("Qd", qd, n, n)?;
    super::error::check_shape("Rd", rd, p, p)?;
    let t: Vec<f64> = match scaling {
        Some(t) if t.len() == n && t.iter().all(|v| v.is_finite() && *v > 0.0) => t.to_vec(),
        Some(t) => {
            return Err(ControlError::DimensionMismatch {
                matrix: "scaling",
                expected: (n, 1),
                found: (t.len(), 1),
            })
        }
        None => vec![1.0; n],
    };
    let sv: Vec<f64> = (0..p)
        .map(|i| {
            let r = rd[(i, i)];
            if r > 0.0 && r.is_finite() {
                r.sqrt()
            } else {
                1.0
            }
        })
        .collect();
    let at = Mat::from_fn(n, n, |i, j| phi[(j, i)] * t[i] / t[j]);
    let ct = Mat::from_fn(n, p, |i, j| c[(j, i)] * t[i] / sv[j]);
    let qs = Mat::from_fn(n, n, |i, j| qd[(i, j)] / (t[i] * t[j]));
    let rs = Mat::from_fn(p, p, |i, j| rd[(i, j)] / (sv[i] * sv[j]));
    let sol = super::riccati::solve_dare(
        at.as_ref(),
        ct.as_ref(),
        qs.as_ref(),
        rs.as_ref(),
        None,
        &RiccatiSettings::default(),
    )?;
    let ps = &sol.x;
    // M̃ = P̃ C̃ᵀ (C̃ P̃ C̃ᵀ + R̃)⁻¹ with C̃ = ctᵀ
    let cp = mm(ct.transpose(), ps.as_ref());
    let s = mm(cp.as_ref(), ct.as_ref()) + &rs;
    use faer::linalg::solvers::Solve;
    let mt_t = s.partial_piv_lu().solve(&cp); // (p×n) = M̃ᵀ
    let m = Mat::from_fn(n, p, |i, j| mt_t[(j, i)] * t[i] / sv[j]);
    let pm = Mat::from_fn(n, n, |i, j| ps[(i, j)] * t[i] * t[j]);
    let mcp = mm(mm(m.as_ref(), c).as_ref(), pm.as_ref());
    let p_filtered = Mat::from_fn(n, n, |i, j| pm[(i, j)] - 0.5 * (mcp[(i, j)] + mcp[(j, i)]));
    let l = mm(phi, m.as_ref());
    Ok(DiscreteKalman {
        m,
        l,
        p: pm,
        p_filtered,
        estimator_eigenvalues: sol.closed_loop_eigenvalues,
        certificate: sol.certificate,
    })
}
