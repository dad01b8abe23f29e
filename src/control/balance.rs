//! Diagonal balancing of a square matrix (Osborne 1960; Parlett & Reinsch 1969, "Balancing a
//! matrix for calculation of eigenvalues and eigenvectors", Numer. Math. 13), the scaling step of
//! LAPACK's xGEBAL: powers of two only, so T⁻¹AT is computed exactly.
use faer::{Mat, MatRef};

/// Diagonal balancing of A by Osborne's iteration with powers of two (the scaling of LAPACK's
/// xGEBAL, Parlett & Reinsch 1969): returns t with T = diag(t) such that T⁻¹AT has rows and columns
/// of comparable norm. The vehicle models mix metres, radians, newtons and cubic metres, so their
/// raw A spans ten orders of magnitude; the Riccati solvers see the balanced problem (`synth`),
/// and the PBH diagnosis of a failed solve runs on the balanced pair (`riccati`).
pub fn balance(a: &Mat<f64>) -> Vec<f64> {
    let n = a.nrows();
    let mut t = vec![1.0f64; n];
    for _sweep in 0..100 {
        let mut done = true;
        for i in 0..n {
            let (mut c, mut r) = (0.0, 0.0);
            for j in 0..n {
                if j != i {
                    c += (a[(j, i)] * t[i] / t[j]).abs();
                    r += (a[(i, j)] * t[j] / t[i]).abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let mut f = 1.0;
            let (mut cc, mut rr) = (c, r);
            while cc < rr / 2.0 {
                cc *= 2.0;
                rr /= 2.0;
                f *= 2.0;
            }
            while cc >= rr * 2.0 {
                cc /= 2.0;
                rr *= 2.0;
                f /= 2.0;
            }
            if (cc + rr) < 0.95 * (c + r) {
                t[i] *= f;
                done = false;
            }
        }
        if done {
            break;
        }
    }
    t
}

/// The square system matrix [A B; 0 0] of the pair (A, B): what SLICOT's TB01ID balances (the
/// rows of [A B] and the columns of A; the zero rows leave B's column scaling at 1), and the
/// generator (times the sample period) of the zero-order-hold discretisation and of Van Loan's
/// sampled weights (`discretize`).
pub(crate) fn system_matrix(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    let n = a.nrows();
    let m = b.ncols();
    Mat::from_fn(n + m, n + m, |i, j| {
        if i < n && j < n {
            a[(i, j)]
        } else if i < n {
            b[(i, j - n)]
        } else {
            0.0
        }
    })
}
