//! Critical problems: closed-loop eigenvalues forced onto the stability boundary, so that no
//! stabilising solution exists. Each must be refused — whatever rounding does to the sign
//! iteration — and their dichotomic neighbours accepted.
//!
//! Before the κ_H(λ) accuracy check and the linear-convergence test of the refinement
//! (`control::riccati`), 29 of the 200 rotations of CAREX 11 below were accepted with closed-loop
//! eigenvalues at −1e-6 … −3e-4 ± i and forward-error estimates of 1e-6 … 1e-4, and of the 20
//! critical cases of each kind in the second test 2 (CARE) and 2 (DARE) were accepted — one DARE
//! with the closed loop 3e-12 inside the unit circle and a forward-error estimate of 0.5.
mod control_common;
use faer::Mat;
use skyhook::control::{solve_care, solve_dare, ControlError, RiccatiSettings, RiccatiSolution};

fn rot(t: f64) -> Mat<f64> {
    Mat::<f64>::from_fn(2, 2, |i, j| [[t.cos(), -t.sin()], [t.sin(), t.cos()]][i][j])
}

fn m2(v: [[f64; 2]; 2]) -> Mat<f64> {
    Mat::<f64>::from_fn(2, 2, |i, j| v[i][j])
}

fn refused(r: &Result<RiccatiSolution, ControlError>) -> bool {
    matches!(
        r,
        Err(ControlError::NotDichotomic { .. }) | Err(ControlError::NotStabilising { .. })
    )
}

/// CAREX 11 (BB01AD 2.5 with ε = 0; SciPy's data): the Hamiltonian has the defective pair ±i
/// and the only symmetric solution leaves A − GX = [0 −1; 1 0]. Under orthogonal changes of
/// state coordinates (the same problem, other rounding) every solve must refuse.
#[test]
fn carex11_is_refused_in_every_basis() {
    let a = m2([[3.0, 1.0], [4.0, 2.0]]);
    let b = Mat::<f64>::from_fn(2, 1, |_, _| 1.0);
    let q = m2([[-11.0, -5.0], [-5.0, -2.0]]);
    let r = Mat::<f64>::from_fn(1, 1, |_, _| 1.0);
    let s = RiccatiSettings {
        require_psd_q: false,
        ..Default::default()
    };
    for k in 0..200 {
        let u = rot(0.0137 * k as f64);
        let (a2, b2, q2) = (
            u.transpose() * &a * &u,
            u.transpose() * &b,
            u.transpose() * &q * &u,
        );
        let res = solve_care(a2.as_ref(), b2.as_ref(), q2.as_ref(), r.as_ref(), None, &s);
        assert!(
            refused(&res),
            "rotation {k}: {:?}",
            res.map(|s| (s.closed_loop_eigenvalues, s.certificate))
        );
    }
}

/// Undamped modes made unobservable by Q = 0: a skew-symmetric A (eigenvalues ±iθ, CARE) or a
/// rotation (e^{±iθ}, DARE), in oblique coordinates T = [1 t; 0 1]. X = 0 is the only
/// positive semidefinite solution and leaves A − BK = A on the boundary: refused. With
/// Q = ε·I, ε = 1e-13 … 4e-13, the modes are observable, a stabilising solution exists
/// (closed loop about √ε away from the boundary) and is accepted.
#[test]
fn undamped_unobservable_modes_are_refused_and_their_neighbours_solved() {
    let b = Mat::<f64>::from_fn(2, 1, |i, _| [1.0, 0.3][i]);
    let r = Mat::<f64>::from_fn(1, 1, |_, _| 1.0);
    let s = RiccatiSettings::default();
    for disc in [false, true] {
        for k in 0..100 {
            let th = 0.3 + 0.01 * k as f64;
            let t = 0.1 * (k % 7) as f64;
            let a0 = if disc {
                rot(th)
            } else {
                m2([[0.0, -th], [th, 0.0]])
            };
            let a = m2([[1.0, -t], [0.0, 1.0]]) * a0 * m2([[1.0, t], [0.0, 1.0]]);
            let eps = 1e-13 * (k % 5) as f64;
            let q = Mat::<f64>::from_fn(2, 2, |i, j| if i == j { eps } else { 0.0 });
            let res = if disc {
                solve_dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &s)
            } else {
                solve_care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &s)
            };
            if eps == 0.0 {
                assert!(
                    refused(&res),
                    "disc {disc}, θ = {th}, t = {t}: {:?}",
                    res.map(|s| (s.closed_loop_eigenvalues, s.certificate))
                );
            } else {
                let sol = res.unwrap_or_else(|e| panic!("disc {disc}, θ = {th}, ε = {eps:e}: {e}"));
                // solved: stable, and as far from the boundary as √ε predicts (within 10×)
                for &(re, im) in &sol.closed_loop_eigenvalues {
                    let d = if disc {
                        1.0 - (re * re + im * im).sqrt()
                    } else {
                        -re
                    };
                    assert!(
                        d > 0.1 * eps.sqrt() && d < 10.0 * eps.sqrt(),
                        "disc {disc} k {k}: {d:e}"
                    );
                }
            }
        }
    }
}
