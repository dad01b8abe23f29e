//! Kalman filter gain by the dual CARE.
//!
//! For ẋ = A x + B u + G w, y = C x + v, E(wwᵀ) = Qn, E(vvᵀ) = Rn, E(wvᵀ) = Nn, the steady-state
//! error covariance P solves
//! A P + P Aᵀ − (P Cᵀ + G Nn) Rn⁻¹ (C P + Nnᵀ Gᵀ) + G Qn Gᵀ = 0, i.e. the CARE of
//! (Aᵀ, Cᵀ, G Qn Gᵀ, Rn, G Nn), and the estimator gain is L = (P Cᵀ + G Nn) Rn⁻¹, with the
//! estimator x̂' = A x̂ + B u + L (y − C x̂) and A − L C stable.
#![allow(non_snake_case)]

use super::error::ControlError;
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
    let q = g * qn * g.transpose();
    let cross = nn.map(|nn| g * nn);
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
