//! Helpers shared by the control tests.
#![allow(dead_code, non_snake_case)]
use faer::linalg::solvers::DenseSolveCore;
use faer::Mat;

/// The residual constant c in "relative residual ≤ c·n·ε". Justification: even the exact solution
/// has a computed residual of up to about (n + 4)·ε times the residual's denominator (each entry is
/// an n-term inner product, Higham, ASNA 2nd ed., §3.5), and the refinement stops at n·ε or on
/// stagnation; c = 10 is that level with a factor-of-ten margin.
pub const C_RES: f64 = 10.0;

/// The seeded generator of the control tests: a 64-bit LCG (Knuth's MMIX constants), uniform
/// in [−1, 1).
pub fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

/// The residual bound c·n·ε.
pub fn res_bound(n: usize) -> f64 {
    C_RES * n as f64 * f64::EPSILON
}

/// Sorted eigenvalues of a real matrix.
pub fn eig_sorted(m: &Mat<f64>) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = m
        .eigenvalues()
        .unwrap()
        .iter()
        .map(|z| (z.re, z.im))
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    v
}

/// Eigenvalues (faer) with their condition numbers κᵢ = ‖xᵢ‖‖yᵢ‖/|yᵢᴴxᵢ| (right eigenvectors
/// xᵢ = columns of V, left eigenvectors yᵢᴴ = rows of V⁻¹, so yᵢᴴxᵢ = 1).
pub fn eig_with_condition(m: &Mat<f64>) -> Vec<((f64, f64), f64)> {
    let evd = m.eigen().unwrap();
    let (v, s) = (evd.U(), evd.S());
    let vinv = v.full_piv_lu().inverse();
    (0..m.nrows())
        .map(|i| {
            let z = s[i];
            ((z.re, z.im), v.col(i).norm_l2() * vinv.row(i).norm_l2())
        })
        .collect()
}

/// Smallest eigenvalue of a symmetric matrix.
pub fn min_eig(m: &Mat<f64>) -> f64 {
    m.self_adjoint_eigenvalues(faer::Side::Lower).unwrap()[0]
}

/// Max |entry|.
pub fn max_abs(m: &Mat<f64>) -> f64 {
    m.norm_max()
}

/// 1×1 matrix.
pub fn s(v: f64) -> Mat<f64> {
    Mat::from_fn(1, 1, |_, _| v)
}

/// Matrix from rows.
pub fn mat(rows: &[&[f64]]) -> Mat<f64> {
    Mat::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}
