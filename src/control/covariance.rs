//! Steady-state covariance, output rms and H2 norm of ẋ = A x + B_w w driven by white noise of
//! intensity W: P solves A P + P Aᵀ + B_w W B_wᵀ = 0 (A Hurwitz), the output y = C x has
//! covariance C P Cᵀ, and ‖G‖₂² = trace(C P Cᵀ) for W = I.
#![allow(non_snake_case)]

use super::error::ControlError;
use super::lyapunov::lyap;
use super::product::mm;
use super::riccati::sorted_eigenvalues;
use faer::{Mat, MatRef};

/// Steady-state state covariance P of ẋ = A x + B_w w, E[w(t)w(s)ᵀ] = W δ(t − s).
/// Errors with `NotStabilising` (naming the eigenvalue) when A is not Hurwitz.
pub fn covariance(
    a: MatRef<'_, f64>,
    b_w: MatRef<'_, f64>,
    w_intensity: MatRef<'_, f64>,
) -> Result<Mat<f64>, ControlError> {
    let n = a.nrows();
    if a.ncols() != n {
        return Err(ControlError::DimensionMismatch {
            matrix: "A",
            expected: (n, n),
            found: (a.nrows(), a.ncols()),
        });
    }
    if b_w.nrows() != n {
        return Err(ControlError::DimensionMismatch {
            matrix: "B_w",
            expected: (n, b_w.ncols()),
            found: (b_w.nrows(), b_w.ncols()),
        });
    }
    let k = b_w.ncols();
    if w_intensity.nrows() != k || w_intensity.ncols() != k {
        return Err(ControlError::DimensionMismatch {
            matrix: "W",
            expected: (k, k),
            found: (w_intensity.nrows(), w_intensity.ncols()),
        });
    }
    let q = mm(mm(b_w, w_intensity).as_ref(), b_w.transpose());
    let q = Mat::from_fn(n, n, |i, j| 0.5 * (q[(i, j)] + q[(j, i)]));
    let p = lyap(a, q.as_ref())?;
    let ev = sorted_eigenvalues(a)?;
    if let Some(z) = ev.iter().find(|z| z.0 >= 0.0) {
        return Err(ControlError::NotStabilising { re: z.0, im: z.1 });
    }
    Ok(Mat::from_fn(n, n, |i, j| 0.5 * (p[(i, j)] + p[(j, i)])))
}

/// Rms of each output y = C x given the state covariance P: √diag(C P Cᵀ).
pub fn output_rms(c: MatRef<'_, f64>, p: MatRef<'_, f64>) -> Result<Vec<f64>, ControlError> {
    if c.ncols() != p.nrows() || p.nrows() != p.ncols() {
        return Err(ControlError::DimensionMismatch {
            matrix: "C",
            expected: (c.nrows(), p.nrows()),
            found: (c.nrows(), c.ncols()),
        });
    }
    let y = mm(mm(c, p).as_ref(), c.transpose());
    Ok((0..y.nrows()).map(|i| y[(i, i)].max(0.0).sqrt()).collect())
}

/// H2 norm of (A, B, C): √trace(C P Cᵀ) with A P + P Aᵀ + B Bᵀ = 0.
pub fn h2_norm(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
) -> Result<f64, ControlError> {
    let w = Mat::<f64>::identity(b.ncols(), b.ncols());
    let p = covariance(a, b, w.as_ref())?;
    Ok(output_rms(c, p.as_ref())?
        .iter()
        .map(|x| x * x)
        .sum::<f64>()
        .sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_order_filter_variance() {
        // ẋ = −a x + w, intensity σ²: P = σ²/(2a)
        let (a, s2) = (3.0, 2.0);
        let one = |v: f64| Mat::from_fn(1, 1, move |_, _| v);
        let p = covariance(one(-a).as_ref(), one(1.0).as_ref(), one(s2).as_ref()).unwrap();
        assert!((p[(0, 0)] - s2 / (2.0 * a)).abs() <= 10.0 * f64::EPSILON);
        let h2 = h2_norm(one(-a).as_ref(), one(1.0).as_ref(), one(1.0).as_ref()).unwrap();
        assert!((h2 - (1.0 / (2.0 * a)).sqrt()).abs() <= 10.0 * f64::EPSILON);
    }

    #[test]
    fn unstable_a_is_rejected() {
        let one = |v: f64| Mat::from_fn(1, 1, move |_, _| v);
        let r = covariance(one(1.0).as_ref(), one(1.0).as_ref(), one(1.0).as_ref());
        assert!(matches!(r, Err(ControlError::NotStabilising { .. })));
    }
}
