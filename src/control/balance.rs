//! Diagonal balancing of a square matrix (Osborne 1960; Parlett & Reinsch 1969, "Balancing a
//! matrix for calculation of eigenvalues and eigenvectors", Numer. Math. 13), the scaling step of
//! LAPACK's xGEBAL: powers of two only, so T⁻¹AT is computed exactly.
use faer::Mat;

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
