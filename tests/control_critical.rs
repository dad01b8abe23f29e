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
use control_common::lcg;
use faer::linalg::solvers::DenseSolveCore;
use faer::Mat;
use skyhook::control::lyapunov::{dlyap, lyap};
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
        Err(ControlError::NotDichotomic { .. })
            | Err(ControlError::NotStabilising { .. })
            | Err(ControlError::NotSeparated { .. })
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
/// Not all are solved: measured 60, 54 and 40 of 60 at δ = 1e-4, 1e-5, 1e-6 (60, 51 and 35
/// before the solvers balanced the Hamiltonian); the others are
/// refused because the sign iteration stagnates above its acceptance level (the sign function's
/// condition grows like 1/δ²), 1 at 1e-6 as not stabilising, and 4 at 1e-6 by the separation
/// test (ρ(Z·E) > 1/5: the refinement stopped in its linear phase; in the same family from
/// another seed such solutions put the closed loop 3.6–67× farther from the axis than δ) — a
/// known limit, listed in `src/control/BENCHMARKS.md`.
#[test]
fn nearly_critical_problems_with_indefinite_q_are_solved() {
    let mut seed = 2024u64;
    let mut rnd = || lcg(&mut seed);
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

/// CAREX 11 (BB01AD 2.5 with SciPy's ε = 0) has no stabilising solution: its unique symmetric
/// solution X = [2 1; 1 1] leaves A − BK with eigenvalues ±i. In the standard basis the sign
/// iteration fails; in other bases, A′ = T⁻¹AT, B′ = T⁻¹B, Q′ = TᵀQT, it sometimes converges
/// and the refinement, running linearly, stops with the closed loop 1e-13 … 1e-4 inside the
/// axis. Q is indefinite, so the rate test does not apply. Before the separation test (this
/// generator): 23 of 200 rotated and 134 of 3000 rescaled bases accepted, all with
/// ρ(Z·E) = 0.2500 — the critical value of the scalar analysis. With the separation test 1 was
/// (at most 3 allowed): its refinement had reached the rounding floor (relative residual
/// 2.1e-16) with the closed loop 7.5e-8 from the axis and ρ = 0.198, the stabilising solution of
/// a problem within rounding of this one (error 6.5e-8 against the exact X, estimate 8.8e-7).
/// Since the solvers balance the Hamiltonian, which undoes the rescalings, none is; accepted
/// solutions must sit at that floor with a certificate that holds.
#[test]
fn carex11_in_rotated_and_rescaled_bases_is_refused() {
    let a0 = m2([[3.0, 1.0], [4.0, 2.0]]);
    let b0 = Mat::<f64>::from_fn(2, 1, |_, _| 1.0);
    let q0 = m2([[-11.0, -5.0], [-5.0, -2.0]]);
    let r = Mat::<f64>::identity(1, 1);
    let x0 = m2([[2.0, 1.0], [1.0, 1.0]]);
    let s = RiccatiSettings {
        require_psd_q: false,
        ..Default::default()
    };
    let mut accepted = 0;
    let mut seed = 7u64;
    let mut bases: Vec<Mat<f64>> = (0..200).map(|k| rot(k as f64 * 0.0314)).collect();
    for _ in 0..3000 {
        let th = 3.2 * (lcg(&mut seed) + 1.0);
        let (e1, e2) = (3.0 * lcg(&mut seed), 3.0 * lcg(&mut seed));
        let d = m2([[10f64.powf(e1), 0.0], [0.0, 10f64.powf(e2)]]);
        bases.push(d * rot(th));
    }
    for (k, t) in bases.iter().enumerate() {
        let ti = t.partial_piv_lu().inverse();
        let a = &ti * &a0 * t;
        let b = &ti * &b0;
        let q = t.transpose() * &q0 * t;
        let q = (&q + q.transpose()) * 0.5;
        let res = solve_care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &s);
        if let Ok(sol) = &res {
            // accepted only where the refinement reached the rounding floor (an X that solves a
            // problem within rounding of this one), and with a certificate that holds
            accepted += 1;
            let x = t.transpose() * &x0 * t;
            let err = (&sol.x - &x).norm_l2() / x.norm_l2();
            let c = &sol.certificate;
            assert!(
                c.relative_residual <= control_common::res_bound(2)
                    && err <= 10.0 * c.forward_error_estimate,
                "basis {k}: error {err:e}, {:?}",
                (&sol.closed_loop_eigenvalues, c)
            );
        }
        // otherwise refused: as critical, for the residual a linear refinement left, or (badly
        // scaled bases) by the PBH diagnosis of a mode that is nearly uncontrollable there
    }
    assert!(
        accepted <= 3,
        "{accepted} of {} bases accepted",
        bases.len()
    );
}

/// Critical DAREs with indefinite Q: X symmetric (indefinite), closed loop A_cl = S⁻¹·ρR(θ)·S
/// with ρ = 1 − δ, A = A_cl + BR⁻¹BᵀX·A_cl (then K = R⁻¹BᵀX·A_cl and A − BK = A_cl) and Q from
/// the equation, so X solves the DARE with its closed loop at |λ| = 1 − δ. δ = 0: critical, no
/// stabilising solution; before the separation test 58 of 300 were accepted (in another seed's
/// stream, with ρ(Z·E) up to 2e11). With the separation test 1 was (at most 3 allowed): its
/// refinement had reached the rounding floor (relative residual 7.0e-16) with the closed loop
/// 9.7e-9 ≈ √ε from the circle and ρ = 0.171 — the stabilising solution of a problem within
/// rounding of the critical one, which no test on the computed X can tell apart (error 4.9e-7,
/// estimate 2.3e-6); since the solvers balance the Hamiltonian, none is. For every δ, each
/// solution returned is as accurate as its certificate claims (forward error within 10× the
/// estimate), and at δ = 1e-4 most are solved (measured 253 of 300, 252 before the balancing;
/// the rest refused by the sign iteration or because R + BᵀXB is not definite).
#[test]
fn critical_dares_with_indefinite_q_are_refused_and_their_neighbours_certified() {
    let s = RiccatiSettings {
        require_psd_q: false,
        ..Default::default()
    };
    let mut seed = 99u64;
    for delta in [0.0, 1e-8, 1e-6, 1e-4] {
        let mut solved = 0;
        for case in 0..300 {
            let c = m2([
                [lcg(&mut seed), lcg(&mut seed)],
                [lcg(&mut seed), lcg(&mut seed)],
            ]);
            let x = &c + c.transpose();
            let b = Mat::<f64>::from_fn(2, 1, |_, _| lcg(&mut seed));
            let r = Mat::<f64>::from_fn(1, 1, |_, _| 10f64.powf(lcg(&mut seed)));
            let th = 0.3 + 1.2 * (lcg(&mut seed) + 1.0);
            let sm = m2([
                [1.0 + 0.5 * lcg(&mut seed), 0.5 * lcg(&mut seed)],
                [0.5 * lcg(&mut seed), 1.0 + 0.5 * lcg(&mut seed)],
            ]);
            let rhat = &r + b.transpose() * &x * &b;
            if rhat[(0, 0)] <= 0.0 {
                continue;
            }
            let acl = sm.partial_piv_lu().inverse() * (rot(th) * (1.0 - delta)) * &sm;
            let a = &acl + &b * (b.transpose() * &x * &acl * (1.0 / r[(0, 0)]));
            let q = &x - a.transpose() * &x * &a
                + a.transpose() * &x * &b * (b.transpose() * &x * &a * (1.0 / rhat[(0, 0)]));
            let q = (&q + q.transpose()) * 0.5;
            let res = solve_dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &s);
            let Ok(sol) = res else { continue };
            solved += 1;
            let err = (&sol.x - &x).norm_l2() / x.norm_l2();
            let est = sol.certificate.forward_error_estimate;
            assert!(
                err <= 10.0 * est,
                "δ = {delta:e}, case {case}: error {err:e}, estimate {est:e}"
            );
        }
        if delta == 0.0 {
            assert!(
                solved <= 3,
                "δ = 0: {solved} of 300 critical problems accepted"
            );
        }
        if delta == 1e-4 {
            assert!(solved >= 200, "δ = 1e-4: only {solved} of 300 solved");
        }
    }
}

/// The identity behind the separation test: with the stabilising X₊ and its closed loop A_cl,
/// the Gramian Z of A_cl Z + Z A_clᵀ + BR⁻¹Bᵀ = 0 (CARE) or A_cl Z A_clᵀ − Z + B(R + BᵀX₊B)⁻¹Bᵀ
/// = 0 (DARE) gives the anti-stabilising solution X₋ = X₊ − Z⁻¹: a solution whose closed loop
/// has the mirrored eigenvalues, −λ̄ (CARE) or 1/λ̄ (DARE). Checked with a cross term N.
#[test]
fn gap_gramian_gives_the_anti_stabilising_solution() {
    let mut seed = 5u64;
    let s = RiccatiSettings::default();
    for case in 0..40 {
        let n = 2 + case % 4;
        let m = 1 + case % 2;
        let a = Mat::<f64>::from_fn(n, n, |_, _| lcg(&mut seed));
        let b = Mat::<f64>::from_fn(n, m, |_, _| lcg(&mut seed));
        let c = Mat::<f64>::from_fn(n + 1, n, |_, _| lcg(&mut seed));
        let nm = Mat::<f64>::from_fn(n, m, |_, _| 0.1 * lcg(&mut seed));
        let r = Mat::<f64>::identity(m, m) * 2.0;
        // Q − N R⁻¹ Nᵀ ⪰ 0
        let q = c.transpose() * &c + &nm * nm.transpose() * 0.5;
        for disc in [false, true] {
            let ad = if disc { &a * 0.5 } else { a.clone() };
            let solve = if disc { solve_dare } else { solve_care };
            let sol = solve(
                ad.as_ref(),
                b.as_ref(),
                q.as_ref(),
                r.as_ref(),
                Some(nm.as_ref()),
                &s,
            )
            .unwrap();
            let xp = &sol.x;
            let acl = &ad - &b * &sol.k;
            let z = if disc {
                let rh = &r + b.transpose() * xp * &b;
                dlyap(
                    acl.as_ref(),
                    (&b * rh.partial_piv_lu().inverse() * b.transpose()).as_ref(),
                )
            } else {
                lyap(
                    acl.as_ref(),
                    (&b * r.partial_piv_lu().inverse() * b.transpose()).as_ref(),
                )
            }
            .unwrap();
            let zi = z.partial_piv_lu().inverse();
            let xm = xp - &zi;
            let xm = (&xm + xm.transpose()) * 0.5;
            // the residual's scale: the norms of its terms
            let (res, km, scale) = if disc {
                let rh = &r + b.transpose() * &xm * &b;
                let rhi = rh.partial_piv_lu().inverse();
                let cross = ad.transpose() * &xm * &b + &nm;
                let res = ad.transpose() * &xm * &ad - &xm - &cross * &rhi * cross.transpose() + &q;
                let scale = q.norm_l2()
                    + (ad.norm_l2().powi(2) + 1.0) * xm.norm_l2()
                    + cross.norm_l2().powi(2)
                        * rhi.norm_l2()
                        * (1.0 + rh.norm_l2() * rhi.norm_l2());
                (res, &rhi * cross.transpose(), scale)
            } else {
                let ri = r.partial_piv_lu().inverse();
                let cross = &xm * &b + &nm;
                let res = ad.transpose() * &xm + &xm * &ad - &cross * &ri * cross.transpose() + &q;
                let scale = q.norm_l2()
                    + 2.0 * ad.norm_l2() * xm.norm_l2()
                    + cross.norm_l2().powi(2) * ri.norm_l2();
                (res, &ri * cross.transpose(), scale)
            };
            // a wrong identity leaves a residual of the order of its scale; rounding leaves
            // about cond·n·ε of it (measured ≤ 1e-13 here): √ε separates the two by orders
            assert!(
                res.norm_l2() <= f64::EPSILON.sqrt() * scale,
                "disc {disc}, case {case}: residual {:e}, scale {scale:e}",
                res.norm_l2()
            );
            // mirrored closed-loop eigenvalues
            let ev_m = control_common::eig_sorted(&(&ad - &b * &km));
            for &(re, im) in &sol.closed_loop_eigenvalues {
                let (mr, mi) = if disc {
                    let d = re * re + im * im;
                    (re / d, im / d)
                } else {
                    (-re, im)
                };
                let close = ev_m.iter().any(|&(r2, i2)| {
                    ((r2 - mr).powi(2) + (i2 - mi).powi(2)).sqrt()
                        <= 1e-6 * (1.0 + mr.abs() + mi.abs())
                });
                assert!(
                    close,
                    "disc {disc}, case {case}: {re} {im}i not mirrored in {ev_m:?}"
                );
            }
        }
    }
}

/// A well-posed problem must not be refused as not separated in ill-conditioned coordinates:
/// CAREX 17 (BB01AD 4.1, n = 21, closed loop 0.075 from the axis) in bases
/// T = U·diag(10^(2k/20))·V (U, V orthogonal from seeded random symmetric matrices, κ(T) = 100),
/// A′ = T⁻¹AT, B′ = T⁻¹B, Q′ = TᵀQT. With the CARE residual's quadratic term formed from the
/// explicit G as (XG)X, its rounding noise alone gave the separation test ρ(Z·E) = 0.2 … 2.8 and
/// an independent review found 8 of 10 such bases refused; formed as (XF)(XF)ᵀ, G = FFᵀ, ρ is
/// about 1e-5. Each solve must succeed with the closed loop as far from the axis as in the
/// standard basis (to 1e-3 relative: the eigenvalues are similarity invariant, and CAREX 17's
/// computed X carries a relative error up to about 1e-4 in such bases, measured by the review).
#[test]
fn carex17_in_ill_conditioned_bases_is_solved() {
    let p = skyhook::control::benchmarks::carex(17).unwrap().unwrap();
    let n = p.a.nrows();
    let s = RiccatiSettings::default();
    let d0 = solve_care(
        p.a.as_ref(),
        p.b.as_ref(),
        p.q.as_ref(),
        p.r.as_ref(),
        None,
        &s,
    )
    .unwrap()
    .certificate
    .imaginary_axis_distance;
    let mut seed = 17u64;
    let orthogonal = |seed: &mut u64| {
        let m = Mat::<f64>::from_fn(n, n, |_, _| lcg(seed));
        (&m + m.transpose())
            .self_adjoint_eigen(faer::Side::Lower)
            .unwrap()
            .U()
            .to_owned()
    };
    for k in 0..10 {
        let u = orthogonal(&mut seed);
        let v = orthogonal(&mut seed);
        let d = Mat::<f64>::from_fn(n, n, |i, j| {
            if i == j {
                10f64.powf(2.0 * i as f64 / (n - 1) as f64)
            } else {
                0.0
            }
        });
        let t = &u * d * &v;
        let ti = t.partial_piv_lu().inverse();
        let a = &ti * &p.a * &t;
        let b = &ti * &p.b;
        let q = t.transpose() * &p.q * &t;
        let q = (&q + q.transpose()) * 0.5;
        let sol = solve_care(a.as_ref(), b.as_ref(), q.as_ref(), p.r.as_ref(), None, &s)
            .unwrap_or_else(|e| panic!("basis {k}: {e}"));
        let dist = sol.certificate.imaginary_axis_distance;
        assert!(
            (dist - d0).abs() <= 1e-3 * d0,
            "basis {k}: distance {dist:e}, standard basis {d0:e}"
        );
    }
}

/// The PBH diagnosis must not depend on the scaling of the states (an independent review's
/// finding): an undamped mode (rotation, DARE; ±0.7i, CARE) that B = [1, 0.3, 1]ᵀ reaches but
/// Q = e₃e₃ᵀ does not weight, beside a stable mode, in states scaled by D = diag(s, 1, 1/s).
/// Critical, so refused; before the diagnosis ran on the balanced pair, s = 1e3 … 1e5 gave
/// `NotStabilisable` naming the undamped mode as uncontrollable (σ_min([A − λI, B]) = 1.2e-6
/// against a threshold of 1.8e-5 at s = 1e3), a false diagnosis. Now never `NotStabilisable`.
#[test]
fn pbh_diagnosis_does_not_depend_on_state_scaling() {
    let th: f64 = 0.7;
    let b0 = Mat::<f64>::from_fn(3, 1, |i, _| [1.0, 0.3, 1.0][i]);
    let q0 = Mat::<f64>::from_fn(3, 3, |i, j| if i == 2 && j == 2 { 1.0 } else { 0.0 });
    let r = Mat::<f64>::identity(1, 1);
    let s = RiccatiSettings::default();
    for disc in [false, true] {
        let a0 = if disc {
            Mat::<f64>::from_fn(3, 3, |i, j| {
                [
                    [th.cos(), -th.sin(), 0.3],
                    [th.sin(), th.cos(), 0.2],
                    [0.0, 0.0, 0.5],
                ][i][j]
            })
        } else {
            Mat::<f64>::from_fn(3, 3, |i, j| {
                [[0.0, -th, 0.3], [th, 0.0, 0.2], [0.0, 0.0, -0.5]][i][j]
            })
        };
        for sc in [1.0, 1e2, 1e3, 1e4, 1e5] {
            let dg = [sc, 1.0, 1.0 / sc];
            let a = Mat::<f64>::from_fn(3, 3, |i, j| a0[(i, j)] * dg[j] / dg[i]);
            let b = Mat::<f64>::from_fn(3, 1, |i, j| b0[(i, j)] / dg[i]);
            let q = Mat::<f64>::from_fn(3, 3, |i, j| q0[(i, j)] * dg[i] * dg[j]);
            let solve = if disc { solve_dare } else { solve_care };
            let res = solve(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &s);
            assert!(
                refused(&res),
                "disc {disc}, scale {sc:e}: {:?}",
                res.map(|s| s.certificate)
            );
        }
    }
}
