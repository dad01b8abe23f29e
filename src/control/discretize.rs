//! Zero-order-hold discretisation and sampled-data LQR weights.
//!
//! * [`expm`]: matrix exponential by scaling and squaring with the degree-13 Padé approximant
//!   (Higham 2005, "The scaling and squaring method for the matrix exponential revisited", SIAM
//!   J. Matrix Anal. Appl. 26(4), Algorithm 2.3 with m = 13 only: the lower degrees are a
//!   cost optimisation, not an accuracy one).
//! * [`c2d_zoh`]: Φ = e^{Ah}, Γ = ∫₀ʰ e^{As} ds B, from the block exponential of [[A, B], [0, 0]]·h.
//! * [`sampled_lqr_weights`]: the discrete weights of a continuous cost ∫ xᵀQx + 2xᵀNu + uᵀRu dt
//!   under a zero-order hold (Van Loan 1978, "Computing integrals involving the matrix
//!   exponential", IEEE TAC 23(3)): with F = [[A, B], [0, 0]] and W = [[Q, N], [Nᵀ, R]],
//!   exp([[−Fᵀ, W], [0, F]]·h) = [[·, E₁₂], [0, E₂₂]] and ∫₀ʰ e^{Fᵀs} W e^{Fs} ds = E₂₂ᵀE₁₂.
#![allow(non_snake_case)]

use super::error::{check_finite, check_shape, ControlError};
use super::product::mm;
use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef};

const PADE13: [f64; 14] = [
    64764752532480000.0,
    32382376266240000.0,
    7771770303897600.0,
    1187353796428800.0,
    129060195264000.0,
    10559470521600.0,
    670442572800.0,
    33522128640.0,
    1323241920.0,
    40840800.0,
    960960.0,
    16380.0,
    182.0,
    1.0,
];
const THETA13: f64 = 5.371920351148152;

fn check(
    name: &'static str,
    a: MatRef<'_, f64>,
    rows: usize,
    cols: usize,
) -> Result<(), ControlError> {
    check_shape(name, a, rows, cols)?;
    check_finite(name, a)
}

fn lin(terms: &[(f64, MatRef<'_, f64>)], n: usize, id: f64) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| {
        let mut s = if i == j { id } else { 0.0 };
        for (c, m) in terms {
            s += c * m[(i, j)];
        }
        s
    })
}

/// Matrix exponential e^A (scaling and squaring, Padé 13).
pub fn expm(a: MatRef<'_, f64>) -> Result<Mat<f64>, ControlError> {
    let n = a.nrows();
    check("A", a, n, n)?;
    if n == 0 {
        return Ok(Mat::zeros(0, 0));
    }
    let norm1 = a.norm_l1_induced();
    let s = if norm1 > THETA13 {
        (norm1 / THETA13).log2().ceil().max(0.0) as i32
    } else {
        0
    };
    let f = 0.5f64.powi(s);
    let a = Mat::from_fn(n, n, |i, j| f * a[(i, j)]);
    let b = &PADE13;
    let a2 = mm(a.as_ref(), a.as_ref());
    let a4 = mm(a2.as_ref(), a2.as_ref());
    let a6 = mm(a4.as_ref(), a2.as_ref());
    let u_in = lin(
        &[
            (b[13], a6.as_ref()),
            (b[11], a4.as_ref()),
            (b[9], a2.as_ref()),
        ],
        n,
        0.0,
    );
    let u_tail = lin(
        &[
            (b[7], a6.as_ref()),
            (b[5], a4.as_ref()),
            (b[3], a2.as_ref()),
        ],
        n,
        b[1],
    );
    let u = mm(
        a.as_ref(),
        (mm(a6.as_ref(), u_in.as_ref()) + &u_tail).as_ref(),
    );
    let v_in = lin(
        &[
            (b[12], a6.as_ref()),
            (b[10], a4.as_ref()),
            (b[8], a2.as_ref()),
        ],
        n,
        0.0,
    );
    let v_tail = lin(
        &[
            (b[6], a6.as_ref()),
            (b[4], a4.as_ref()),
            (b[2], a2.as_ref()),
        ],
        n,
        b[0],
    );
    let v = mm(a6.as_ref(), v_in.as_ref()) + &v_tail;
    let p = &v + &u;
    let q = &v - &u;
    let mut r = q.partial_piv_lu().solve(&p);
    for _ in 0..s {
        r = mm(r.as_ref(), r.as_ref());
    }
    for j in 0..n {
        for i in 0..n {
            if !r[(i, j)].is_finite() {
                return Err(ControlError::Singular {
                    matrix: "Padé denominator in expm (‖A‖ too large?)",
                });
            }
        }
    }
    Ok(r)
}

trait Induced {
    fn norm_l1_induced(&self) -> f64;
}
impl Induced for MatRef<'_, f64> {
    fn norm_l1_induced(&self) -> f64 {
        (0..self.ncols())
            .map(|j| (0..self.nrows()).map(|i| self[(i, j)].abs()).sum::<f64>())
            .fold(0.0, f64::max)
    }
}

/// Zero-order-hold discretisation x(k+1) = Φ x(k) + Γ u(k) with sample time `h` (s).
pub fn c2d_zoh(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    h: f64,
) -> Result<(Mat<f64>, Mat<f64>), ControlError> {
    let n = a.nrows();
    check("A", a, n, n)?;
    let m = b.ncols();
    check("B", b, n, m)?;
    if !(h > 0.0 && h.is_finite()) {
        return Err(ControlError::BadParameter {
            name: "h",
            value: h,
            reason: "sample time must be positive and finite",
        });
    }
    let sys = super::balance::system_matrix(a, b);
    let big = Mat::from_fn(n + m, n + m, |i, j| h * sys[(i, j)]);
    let e = expm(big.as_ref())?;
    let phi = e.as_ref().submatrix(0, 0, n, n).to_owned();
    let gam = e.as_ref().submatrix(0, n, n, m).to_owned();
    Ok((phi, gam))
}

/// (Qd, Rd, Nd): discrete state, input and cross weights.
pub type SampledWeights = (Mat<f64>, Mat<f64>, Mat<f64>);

/// Discrete weights (Qd, Rd, Nd) of the continuous cost ∫ xᵀQx + 2xᵀNu + uᵀRu dt over one
/// zero-order-hold sample of length `h` (Van Loan 1978). `n = None` means N = 0.
pub fn sampled_lqr_weights(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    nmat: Option<MatRef<'_, f64>>,
    h: f64,
) -> Result<SampledWeights, ControlError> {
    let n = a.nrows();
    check("A", a, n, n)?;
    let m = b.ncols();
    check("B", b, n, m)?;
    check("Q", q, n, n)?;
    check("R", r, m, m)?;
    if let Some(nm) = nmat {
        check("N", nm, n, m)?;
    }
    if !(h > 0.0 && h.is_finite()) {
        return Err(ControlError::BadParameter {
            name: "h",
            value: h,
            reason: "sample time must be positive and finite",
        });
    }
    let k = n + m;
    let sys = super::balance::system_matrix(a, b);
    let f = |i: usize, j: usize| -> f64 { sys[(i, j)] };
    let w = |i: usize, j: usize| -> f64 {
        match (i < n, j < n) {
            (true, true) => q[(i, j)],
            (true, false) => nmat.map_or(0.0, |nm| nm[(i, j - n)]),
            (false, true) => nmat.map_or(0.0, |nm| nm[(j, i - n)]),
            (false, false) => r[(i - n, j - n)],
        }
    };
    let c = Mat::from_fn(2 * k, 2 * k, |i, j| {
        h * match (i < k, j < k) {
            (true, true) => -f(j, i),
            (true, false) => w(i, j - k),
            (false, true) => 0.0,
            (false, false) => f(i - k, j - k),
        }
    });
    let e = expm(c.as_ref())?;
    let e12 = e.as_ref().submatrix(0, k, k, k);
    let e22 = e.as_ref().submatrix(k, k, k, k);
    let wd = mm(e22.transpose(), e12);
    let wd = Mat::from_fn(k, k, |i, j| 0.5 * (wd[(i, j)] + wd[(j, i)]));
    let qd = wd.as_ref().submatrix(0, 0, n, n).to_owned();
    let nd = wd.as_ref().submatrix(0, n, n, m).to_owned();
    let rd = wd.as_ref().submatrix(n, n, m, m).to_owned();
    Ok((qd, rd, nd))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expm_of_rotation_generator() {
        // exp([[0, t], [−t, 0]]) = [[cos t, sin t], [−sin t, cos t]]
        for &t in &[0.1, 1.0, 10.0, 100.0] {
            let a = Mat::from_fn(2, 2, |i, j| match (i, j) {
                (0, 1) => t,
                (1, 0) => -t,
                _ => 0.0,
            });
            let e = expm(a.as_ref()).unwrap();
            // squaring amplifies rounding by about ‖A‖ (Higham 2005 §3): tol = 100·ε·max(1, t)
            let tol = 100.0 * f64::EPSILON * t.max(1.0);
            assert!((e[(0, 0)] - t.cos()).abs() <= tol, "t={t}");
            assert!((e[(0, 1)] - t.sin()).abs() <= tol, "t={t}");
            assert!((e[(1, 0)] + t.sin()).abs() <= tol, "t={t}");
        }
    }

    #[test]
    fn zoh_scalar_closed_form() {
        // ẋ = a x + b u: Φ = e^{ah}, Γ = b (e^{ah} − 1)/a
        let (a, b, h) = (-2.0, 3.0, 0.05);
        let (phi, gam) = c2d_zoh(
            Mat::from_fn(1, 1, |_, _| a).as_ref(),
            Mat::from_fn(1, 1, |_, _| b).as_ref(),
            h,
        )
        .unwrap();
        let tol = 10.0 * f64::EPSILON;
        assert!((phi[(0, 0)] - (a * h).exp()).abs() <= tol);
        assert!((gam[(0, 0)] - b * ((a * h).exp() - 1.0) / a).abs() <= tol);
    }

    #[test]
    fn sampled_weights_scalar_closed_form() {
        // a = 0, b = 1: x(s) = x0 + s u. ∫₀ʰ q (x0 + s u)² + r u² ds
        //   = q h x0² + q h² x0 u + (q h³/3 + r h) u²  → Qd = qh, Nd = qh²/2, Rd = qh³/3 + rh
        let (q, r, h) = (2.0, 0.5, 0.1);
        let one = |v: f64| Mat::from_fn(1, 1, move |_, _| v);
        let (qd, rd, nd) = sampled_lqr_weights(
            one(0.0).as_ref(),
            one(1.0).as_ref(),
            one(q).as_ref(),
            one(r).as_ref(),
            None,
            h,
        )
        .unwrap();
        let tol = 100.0 * f64::EPSILON;
        assert!((qd[(0, 0)] - q * h).abs() <= tol);
        assert!((nd[(0, 0)] - q * h * h / 2.0).abs() <= tol);
        assert!((rd[(0, 0)] - (q * h * h * h / 3.0 + r * h)).abs() <= tol);
    }
}
