//! One test per error variant of the Riccati solvers (library level).
#![allow(non_snake_case)]
mod control_common;
use control_common::*;
use faer::Mat;
use skyhook::control::{solve_care, solve_dare, ControlError, RiccatiSettings};

fn d() -> RiccatiSettings {
    RiccatiSettings::default()
}

fn di() -> (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>) {
    (
        mat(&[&[0.0, 1.0], &[0.0, 0.0]]),
        mat(&[&[0.0], &[1.0]]),
        mat(&[&[1.0, 0.0], &[0.0, 2.0]]),
        s(1.0),
    )
}

#[test]
fn non_finite_entry_is_named() {
    let (a, b, mut q, r) = di();
    q[(1, 0)] = f64::NAN;
    let e = solve_care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &d()).unwrap_err();
    assert!(
        matches!(
            e,
            ControlError::NonFinite {
                matrix: "Q",
                row: 1,
                col: 0,
                ..
            }
        ),
        "{e}"
    );
    let (mut a, b, q, r) = di();
    a[(0, 1)] = f64::INFINITY;
    let e = solve_dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &d()).unwrap_err();
    assert!(
        matches!(
            e,
            ControlError::NonFinite {
                matrix: "A",
                row: 0,
                col: 1,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn dimension_mismatch_names_matrix_and_shapes() {
    let (a, _, q, r) = di();
    let b = mat(&[&[0.0], &[1.0], &[2.0]]);
    let e = solve_care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &d()).unwrap_err();
    assert_eq!(
        e,
        ControlError::DimensionMismatch {
            matrix: "B",
            expected: (2, 1),
            found: (3, 1)
        }
    );
    let (a, b, q, _) = di();
    let r = Mat::<f64>::identity(2, 2);
    let e = solve_care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &d()).unwrap_err();
    assert_eq!(
        e,
        ControlError::DimensionMismatch {
            matrix: "R",
            expected: (1, 1),
            found: (2, 2)
        }
    );
    let a = Mat::<f64>::zeros(2, 3);
    let e = solve_care(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        s(1.0).as_ref(),
        None,
        &d(),
    )
    .unwrap_err();
    assert!(
        matches!(e, ControlError::DimensionMismatch { matrix: "A", .. }),
        "{e}"
    );
    let (a, b, q, r) = di();
    let n = Mat::<f64>::zeros(1, 2);
    let e = solve_care(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        Some(n.as_ref()),
        &d(),
    )
    .unwrap_err();
    assert!(
        matches!(e, ControlError::DimensionMismatch { matrix: "N", .. }),
        "{e}"
    );
}

#[test]
fn empty_problem_is_rejected() {
    let z = Mat::<f64>::zeros(0, 0);
    let e = solve_care(z.as_ref(), z.as_ref(), z.as_ref(), z.as_ref(), None, &d()).unwrap_err();
    assert!(matches!(e, ControlError::Empty { matrix: "A", .. }), "{e}");
}

#[test]
fn asymmetric_q_is_rejected() {
    let (a, b, mut q, r) = di();
    q[(0, 1)] = 0.5;
    let e = solve_care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &d()).unwrap_err();
    assert!(
        matches!(e, ControlError::NotSymmetric { matrix: "Q", .. }),
        "{e}"
    );
}

#[test]
fn indefinite_r_reports_smallest_eigenvalue() {
    let (a, b, q, _) = di();
    let e = solve_care(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        s(-2.0).as_ref(),
        None,
        &d(),
    )
    .unwrap_err();
    match e {
        ControlError::NotPositiveDefinite {
            matrix: "R",
            min_eigenvalue,
        } => {
            assert!((min_eigenvalue + 2.0).abs() <= 4.0 * f64::EPSILON)
        }
        e => panic!("{e}"),
    }
    // DARE accepts a singular PSD R (shift), but not an indefinite one
    let e = solve_dare(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        s(-2.0).as_ref(),
        None,
        &d(),
    )
    .unwrap_err();
    assert!(
        matches!(e, ControlError::NotPositiveDefinite { matrix: "R", .. }),
        "{e}"
    );
}

#[test]
fn cross_term_making_q_indefinite_is_rejected() {
    // Q − N R⁻¹ Nᵀ = diag(1, 2) − [2; 0][2, 0] = diag(−3, 2)
    let (a, b, q, r) = di();
    let n = mat(&[&[2.0], &[0.0]]);
    let e = solve_care(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        Some(n.as_ref()),
        &d(),
    )
    .unwrap_err();
    match e {
        ControlError::NotPositiveSemidefinite {
            min_eigenvalue,
            tolerance,
        } => {
            assert!((min_eigenvalue + 3.0).abs() <= 1e-12, "{min_eigenvalue}");
            assert!(tolerance < 1e-13);
        }
        e => panic!("{e}"),
    }
}

#[test]
fn rounding_level_indefiniteness_is_accepted() {
    // Q = diag(1, −1e-17): below n·ε·‖Q‖_F, accepted as rounding
    let (a, b, _, r) = di();
    let q = mat(&[&[1.0, 0.0], &[0.0, -1e-17]]);
    assert!(solve_care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &d()).is_ok());
}

#[test]
fn unstabilisable_pair_names_the_mode() {
    // x₁' = 2 x₁ has no input: λ = 2 uncontrollable and unstable
    let a = mat(&[&[2.0, 0.0], &[0.0, -1.0]]);
    let b = mat(&[&[0.0], &[1.0]]);
    let q = Mat::<f64>::identity(2, 2);
    let e = solve_care(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        s(1.0).as_ref(),
        None,
        &d(),
    )
    .unwrap_err();
    match e {
        ControlError::NotStabilisable {
            re,
            im,
            sigma_min,
            threshold,
            discrete,
            ..
        } => {
            assert!((re - 2.0).abs() < 1e-12 && im == 0.0 && sigma_min <= threshold && !discrete)
        }
        e => panic!("{e}"),
    }
    let a = mat(&[&[1.5, 0.0], &[0.0, 0.5]]);
    let e = solve_dare(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        s(1.0).as_ref(),
        None,
        &d(),
    )
    .unwrap_err();
    assert!(
        matches!(e, ControlError::NotStabilisable { discrete: true, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("1.5"), "{e}");
}

#[test]
fn undamped_unweighted_mode_is_not_dichotomic() {
    // undamped oscillator, controllable, but Q = 0: Hamiltonian eigenvalues ±i
    let a = mat(&[&[0.0, 1.0], &[-1.0, 0.0]]);
    let b = mat(&[&[0.0], &[1.0]]);
    let q = Mat::<f64>::zeros(2, 2);
    let e = solve_care(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        s(1.0).as_ref(),
        None,
        &d(),
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            ControlError::NotDichotomic {
                discrete: false,
                ..
            }
        ),
        "{e}"
    );
    // discrete: rotation on the unit circle, Q = 0
    let c = 0.6f64;
    let sn = 0.8f64;
    let a = mat(&[&[c, sn], &[-sn, c]]);
    let e = solve_dare(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        s(1.0).as_ref(),
        None,
        &d(),
    )
    .unwrap_err();
    assert!(
        matches!(e, ControlError::NotDichotomic { discrete: true, .. }),
        "{e}"
    );
}

#[test]
fn residual_bound_violation_is_reported() {
    // an unattainable bound (0) with refinement disabled exercises the final check
    let (a, b, q, r) = di();
    let st = RiccatiSettings {
        max_relative_residual: 0.0,
        max_refinement_steps: 0,
        ..d()
    };
    let e = solve_care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &st).unwrap_err();
    match e {
        ControlError::ResidualTooLarge {
            relative_residual,
            bound,
            steps,
        } => {
            assert!(relative_residual > 0.0 && bound == 0.0 && steps == 0)
        }
        // an exactly zero residual would be a legitimate outcome, but not for this problem
        e => panic!("{e}"),
    }
}
