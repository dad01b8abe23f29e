//! An uncontrollable mode exactly on the imaginary axis whose eigenvalue is ill-conditioned
//! (κ ≈ 1e4) computes slightly left of the axis (Re λ ≈ −1e-11 … −1e-9); the PBH diagnosis must
//! still name it (its stability margin scales with κ(λ)). Found by an independent review.
use faer::Mat;
use skyhook::control::{solve_care, ControlError, RiccatiSettings};

#[test]
fn ill_conditioned_uncontrollable_axis_mode_is_diagnosed() {
    let m = 1e4;
    let mut missed = Vec::new();
    for k in 1..40 {
        // A = G [0 M; 0 −1] Gᵀ (eigenvalues 0 and −1, κ(0) ≈ M), rotated by θ; B orthogonal to
        // the left eigenvector (1, M)/… of λ = 0, so λ = 0 is uncontrollable
        let th = 0.037 * k as f64;
        let (c, s) = (th.cos(), th.sin());
        let g = Mat::from_fn(2, 2, |i, j| [[c, -s], [s, c]][i][j]);
        let a = &g * Mat::from_fn(2, 2, |i, j| [[0.0, m], [0.0, -1.0]][i][j]) * g.transpose();
        let b = &g * Mat::from_fn(2, 1, |i, _| [m, -1.0][i]);
        let r = solve_care(
            a.as_ref(),
            b.as_ref(),
            Mat::<f64>::identity(2, 2).as_ref(),
            Mat::from_fn(1, 1, |_, _| 1.0).as_ref(),
            None,
            &RiccatiSettings::default(),
        );
        match r {
            Err(ControlError::NotStabilisable { re, margin, .. }) => {
                assert!(
                    re.abs() <= margin,
                    "θ = {th:.3}: Re λ {re:e} outside margin {margin:e}"
                )
            }
            other => missed.push(format!("θ = {th:.3}: {:?}", other.err())),
        }
    }
    assert!(missed.is_empty(), "{}", missed.join("\n"));
}
