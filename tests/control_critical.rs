//! Critical problems — closed-loop eigenvalues forced onto the stability boundary, so that no
//! stabilising solution exists — must be refused whatever rounding does to the sign iteration,
//! and their solvable neighbours must not be refused by the checks meant for critical ones.
//!
//! Before the refinement's linear-convergence test (`control::riccati`), 2 of the 20 critical
//! CARE cases and 2 of the 20 critical DARE cases of the first test were accepted — one DARE
//! with its closed loop 3e-12 inside the unit circle and a forward-error estimate of 0.5. The
//! other two tests are an independent review's counterexamples to stricter checks tried on the
//! way (a κ_H(λ) accuracy margin refused the stiff problem; the rate test without Q̃ ⪰ 0 refused
//! solvable nearly-critical problems with indefinite Q).
mod control_common;
use faer::linalg::solvers::DenseSolveCore;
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

/// A stiff, clearly dichotomic problem (an independent review's counterexample): a defective
/// stable pair at −0.01 beside a mode at −1e6, Q = I. The Hamiltonian's eigenvalues are ±0.01
/// (twice) and ±1e6; a relative perturbation of 1e-15 moves the slow ones by about 2e-5, far
/// from the axis. Solved, with the closed loop at −0.01 (double) and −1e6 (SciPy agrees).
#[test]
fn stiff_defective_but_dichotomic_problem_is_solved() {
    let a = Mat::<f64>::from_fn(3, 3, |i, j| {
        [[-0.01, 1.0, 0.0], [0.0, -0.01, 0.0], [0.0, 0.0, -1e6]][i][j]
    });
    let b = Mat::<f64>::from_fn(3, 1, |i, _| if i == 2 { 1.0 } else { 0.0 });
    let q = Mat::<f64>::identity(3, 3);
    let r = Mat::<f64>::identity(1, 1);
    let sol = solve_care(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        None,
        &RiccatiSettings::default(),
    )
    .unwrap();
    let ev = &sol.closed_loop_eigenvalues;
    // The fast state is decoupled: its scalar LQR (a = −1e6, b = q = r = 1) puts it at
    // −√(a² + q); the slow pair, unreachable, stays at −0.01. The computed A − BK is exact for
    // a matrix within η = c·n·ε·‖A‖_F of it (c = 10, as in control_common's residual
    // constant): the simple fast eigenvalue (κ = 1) moves by at most η, the defective pair — a
    // Jordan block with coupling ‖N‖ = 1 — splits by at most √(η·‖N‖).
    let eta = 10.0 * 3.0 * f64::EPSILON * a.norm_l2();
    assert!((ev[0].0 + (1e12f64 + 1.0).sqrt()).abs() <= eta, "{ev:?}");
    for z in &ev[1..] {
        assert!(
            ((z.0 + 0.01).powi(2) + z.1.powi(2)).sqrt() <= eta.sqrt(),
            "{ev:?}"
        );
    }
}

/// Solvable nearly-critical problems with indefinite Q (an independent review's generator): X
/// symmetric positive definite, A = S⁻¹[−δ −θ; θ −δ]S + GX and Q = −(AᵀX + XA − XGX), so X is
/// the stabilising solution and the closed loop is similar to [−δ −θ; θ −δ]: Hamiltonian
/// eigenvalues δ from the axis. None may be refused by the refinement's rate test (with the
/// test applied to indefinite Q, 3 of the 60 at δ = 1e-6 were), and every solution returned is
/// as accurate as its certificate claims (forward error within 10× the estimate, or √ε/δ).
///
/// Not all are solved: measured 59, 53 and 32 of 60 at δ = 1e-4, 1e-5, 1e-6; the others are
/// refused because the sign iteration stagnates above its acceptance level (the sign function's
/// condition grows like 1/δ²), or (2 at 1e-6) by the residual bound — a known limit, listed in
/// `src/control/BENCHMARKS.md`.
#[test]
fn nearly_critical_problems_with_indefinite_q_are_solved() {
    let mut seed = 2024u64;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let s = RiccatiSettings {
        require_psd_q: false,
        ..Default::default()
    };
    for delta in [1e-4, 1e-5, 1e-6] {
        for _ in 0..60 {
            let c = m2([[rnd(), rnd()], [rnd(), rnd()]]);
            let x = &c * c.transpose() + Mat::<f64>::identity(2, 2) * 0.1;
            let b = Mat::<f64>::from_fn(2, 1, |_, _| rnd());
            let r = Mat::<f64>::from_fn(1, 1, |_, _| 10f64.powf(rnd()));
            let sm = m2([
                [1.0 + 0.5 * rnd(), 0.5 * rnd()],
                [0.5 * rnd(), 1.0 + 0.5 * rnd()],
            ]);
            let th = 0.2 + 1.4 * (rnd() + 1.0);
            let core = m2([[-delta, -th], [th, -delta]]);
            let g = &b * (b.transpose() * (1.0 / r[(0, 0)]));
            let sinv = sm.partial_piv_lu().inverse();
            let a = &sinv * core * &sm + &g * &x;
            let q = -(a.transpose() * &x + &x * &a - &x * &g * &x);
            let q = (&q + q.transpose()) * 0.5;
            let sol = match solve_care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &s) {
                Ok(sol) => sol,
                Err(ControlError::NotDichotomic { reason, .. })
                    if reason.contains("refinement") =>
                {
                    panic!("δ = {delta:e}: refused by the refinement's rate test")
                }
                // the sign iteration's own limit near the axis (see the doc comment)
                Err(_) => continue,
            };
            // the estimate lies within a factor n² = 4 of the first-order error (the 1-norm
            // estimator's guarantee, module docs) — 10 leaves room beyond first order; where
            // the problem is δ from critical, the first-order error of a residual at rounding
            // level is ε/δ and the refinement's linear phase leaves up to √ε/δ
            let err = (&sol.x - &x).norm_l2() / x.norm_l2();
            let est = sol.certificate.forward_error_estimate;
            assert!(
                err <= (10.0 * est).max(f64::EPSILON.sqrt() / delta),
                "δ = {delta:e}: forward error {err:e}, estimate {est:e}"
            );
        }
    }
}
