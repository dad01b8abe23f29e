//! CAREX / DAREX benchmark collections (Benner, Laub & Mehrmann 1995; SLICOT BB01AD/BB02AD).
//!
//! For each example:
//! * the relative residual must be ≤ c·n·ε (the helper's bound);
//! * the absolute residual in SciPy's measure (max |Res_ij| < 1.5·10^-d, the check behind
//!   `assert_array_almost_equal(decimal=d)` in scipy/linalg/tests/test_solvers.py) must meet
//!   SciPy's required digits d — or, where the analytic X is known, be no worse than 10× the
//!   residual of that analytic X rounded to f64 (then no f64 answer can do better);
//! * where an analytic solution is known, the forward error must lie within κ·c·n·ε (κ the
//!   solver's condition estimate);
//! * of SciPy's known failures, at least three must be solved to 6 digits: 6 correct digits of X
//!   (forward error ≤ 1e-6 against the analytic X) or 6 residual digits;
//! * the refusals (CAREX 11 by design; CAREX 6 and 20 as measured, explained in BENCHMARKS.md)
//!   are asserted to be exactly the recorded errors, so that a change shows up here.
//!
//! Run with `--nocapture` to print the table (copied into src/control/BENCHMARKS.md).
#![allow(non_snake_case)]
mod control_common;
use control_common::*;
use faer::linalg::solvers::Solve;
use faer::Mat;
use skyhook::control::benchmarks::{carex, darex, Problem, CAREX_COUNT, DAREX_COUNT};
use skyhook::control::{solve_care, solve_dare, ControlError, RiccatiSettings, RiccatiSolution};

/// Digits required where SciPy gives none (its known failures).
const KNOWN_FAILURE_DIGITS: u32 = 6;

fn digits(res: f64) -> f64 {
    if res == 0.0 {
        f64::INFINITY
    } else {
        -(res / 1.5).log10()
    }
}

fn abs_residual(p: &Problem, x: &Mat<f64>, discrete: bool) -> f64 {
    let (a, b, q, r) = (&p.a, &p.b, &p.q, &p.r);
    let res = if discrete {
        let xb = x * b;
        let rbxb = r + b.transpose() * &xb;
        let t = rbxb.partial_piv_lu().solve(b.transpose() * x * a);
        a.transpose() * x * a - x + q - a.transpose() * &xb * t
    } else {
        let xb = x * b;
        let t = r.partial_piv_lu().solve(xb.transpose());
        x * a + a.transpose() * x + q - &xb * t
    };
    max_abs(&res)
}

struct Row {
    id: String,
    n: usize,
    m: usize,
    digits: Option<f64>,
    rel: Option<f64>,
    scipy: Option<u32>,
    fwd: Option<(f64, f64)>,
    exact_digits: Option<f64>,
    six_digits: bool,
    verdict: String,
}

fn run_one(p: &Problem, discrete: bool) -> (Row, Result<RiccatiSolution, ControlError>) {
    let s = RiccatiSettings {
        require_psd_q: p.q_psd,
        ..Default::default()
    };
    run_with(p, discrete, &s)
}

fn run_with(
    p: &Problem,
    discrete: bool,
    s: &RiccatiSettings,
) -> (Row, Result<RiccatiSolution, ControlError>) {
    let solve = if discrete { solve_dare } else { solve_care };
    let r = solve(
        p.a.as_ref(),
        p.b.as_ref(),
        p.q.as_ref(),
        p.r.as_ref(),
        None,
        s,
    );
    let mut row = Row {
        id: p.id.clone(),
        n: p.a.nrows(),
        m: p.b.ncols(),
        digits: None,
        rel: None,
        scipy: p.scipy_digits,
        fwd: None,
        exact_digits: None,
        six_digits: false,
        verdict: String::new(),
    };
    match &r {
        Ok(sol) => {
            let res = abs_residual(p, &sol.x, discrete);
            row.digits = Some(digits(res));
            let rel = sol.certificate.relative_residual;
            row.rel = Some(rel);
            let need = p.scipy_digits.unwrap_or(KNOWN_FAILURE_DIGITS);
            let mut ok_res = res < 1.5 * 10f64.powi(-(need as i32));
            let mut ok = rel <= res_bound(row.n);
            row.six_digits = res < 1.5e-6;
            if let Some(xe) = &p.x_exact {
                let res_exact = abs_residual(p, xe, discrete);
                row.exact_digits = Some(digits(res_exact));
                ok_res |= res <= 10.0 * res_exact;
                let err = (&sol.x - xe).norm_l2() / xe.norm_l2();
                let tol = sol.certificate.condition_estimate * res_bound(row.n);
                row.fwd = Some((err, tol));
                ok &= err <= tol;
                row.six_digits |= err <= 1e-6;
            }
            ok &= ok_res || p.scipy_digits.is_none();
            row.verdict = match (ok, p.scipy_digits, row.six_digits) {
                (false, _, _) => "FAIL".into(),
                (true, Some(_), _) => "pass".into(),
                (true, None, true) => "pass (≥ 6 digits)".into(),
                (true, None, false) => "below 6 digits".into(),
            };
        }
        Err(e) => row.verdict = format!("error: {e}"),
    }
    (row, r)
}

fn print_table(rows: &[Row]) {
    println!("| example | n | m | our residual digits | SciPy's required digits | digits of exact X in f64 | our rel. residual | forward error (tol κ·c·n·ε) | result |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        println!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.id,
            r.n,
            r.m,
            r.digits.map_or("—".into(), |d| if d.is_finite() {
                format!("{d:.1}")
            } else {
                "exact (0)".into()
            }),
            r.scipy.map_or("known failure".into(), |d| d.to_string()),
            r.exact_digits.map_or("—".into(), |d| if d.is_finite() {
                format!("{d:.1}")
            } else {
                "exact (0)".into()
            }),
            r.rel.map_or("—".into(), |v| format!("{v:.1e}")),
            r.fwd
                .map_or("—".into(), |(e, t)| format!("{e:.1e} ({t:.1e})")),
            r.verdict
        );
    }
}

#[test]
fn carex_collection() {
    let mut rows = Vec::new();
    let mut failures = Vec::new();
    for k in 1..=CAREX_COUNT {
        // every case is generated; CAREX 6 and 20 from BB01AD's data files
        let p = match carex(k) {
            Ok(Some(p)) => p,
            Ok(None) => panic!("CAREX {k} not generated"),
            Err(e) => panic!("CAREX {k}: {e}"),
        };
        let (row, r) = run_one(&p, false);
        if k == 20 {
            // BB01AD 4.4 (rotating axle, n = 421, ‖A‖_F ≈ 6e11; SciPy: known failure). Solved
            // since the solvers balance the Hamiltonian (`RiccatiSettings::balance`); before,
            // in its own coordinates, the closed loop's lightly damped modes (−0.016 ± 18 081i)
            // lay within the dichotomy threshold 2n·ε·‖H‖_F ≈ 0.16 of the axis and it was
            // refused as not dichotomic. It must now be solved with a certificate that holds.
            let max_re =
                p.a.eigenvalues()
                    .expect("eigenvalues of A")
                    .iter()
                    .map(|z| z.re)
                    .fold(f64::NEG_INFINITY, f64::max);
            assert!(
                max_re < 0.0,
                "CAREX 20: A is not Hurwitz (max Re λ = {max_re})"
            );
            if row.verdict == "FAIL" || row.verdict.starts_with("error") {
                failures.push(format!("{}: {}", row.id, row.verdict));
            }
            if let Ok(sol) = &r {
                eprintln!("CAREX 20 certificate: {:?}", sol.certificate);
            }
        } else if k == 11 {
            // BB01AD 2.5 with SciPy's ε = 0: the unique symmetric solution X = [[2, 1], [1, 1]]
            // gives A − GX = [[0, −1], [1, 0]] (eigenvalues ±i): no stabilising solution exists,
            // and the Hamiltonian has a double eigenvalue pair ±i. Refusing is the right answer:
            // as not dichotomic (the sign iteration fails in the standard coordinates), or,
            // should the solver's balancing apply, because the X it gives leaves a closed-loop
            // eigenvalue on the axis to the accuracy of such an X (measured with a balancing
            // taken whenever T ≠ I, where the sign iteration converged: 1.6e-11 − 1.0i). On a
            // critical problem Newton's refinement converges only linearly and X is accurate
            // to about √ε (Guo & Lancaster 1998), so its closed loop lies within √ε·|λ| of the
            // axis
            assert!(
                matches!(r, Err(ControlError::NotDichotomic { .. }))
                    || matches!(r, Err(ControlError::NotStabilising { re, im })
                        if re.abs() <= f64::EPSILON.sqrt() * im.abs().max(1.0)),
                "CAREX 11: {:?}",
                r.err()
            );
        } else if row.verdict == "FAIL" || row.verdict.starts_with("error") {
            failures.push(format!("{}: {}", row.id, row.verdict));
        }
        rows.push(row);
    }
    print_table(&rows);
    assert!(failures.is_empty(), "{failures:#?}");
    let solved_known_failures = rows
        .iter()
        .filter(|r| r.scipy.is_none() && r.six_digits)
        .count();
    assert!(
        solved_known_failures >= 3,
        "only {solved_known_failures} of SciPy's known failures to 6 digits"
    );
}

#[test]
fn darex_collection() {
    let mut rows = Vec::new();
    let mut failures = Vec::new();
    for k in 1..=DAREX_COUNT {
        let p = darex(k).unwrap();
        let (row, _) = run_one(&p, true);
        if row.verdict == "FAIL" || row.verdict.starts_with("error") {
            failures.push(format!("{}: {}", row.id, row.verdict));
        }
        rows.push(row);
    }
    print_table(&rows);
    assert!(failures.is_empty(), "{failures:#?}");
}
