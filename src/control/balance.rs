//! Diagonal balancing of a square matrix (Osborne 1960; Parlett & Reinsch 1969, "Balancing a
//! matrix for calculation of eigenvalues and eigenvectors", Numer. Math. 13), the scaling step of
//! LAPACK's xGEBAL: powers of two only, so T⁻¹AT is computed exactly.
use super::householder::SumOfSquares;
use faer::{Mat, MatRef};

/// Diagonal balancing of A by Osborne's iteration with powers of two (the scaling of LAPACK's
/// xGEBAL, Parlett & Reinsch 1969): returns t with T = diag(t) such that T⁻¹AT has rows and columns
/// of comparable norm. The vehicle models mix metres, radians, newtons and cubic metres, so their
/// raw A spans ten orders of magnitude; the Riccati solvers see the balanced problem (`synth`),
/// and the PBH diagnosis of a failed solve runs on the balanced pair (`riccati`).
pub fn balance(a: &Mat<f64>) -> Vec<f64> {
    let n = a.nrows();
    let mut h: Vec<f64> = (0..n)
        .flat_map(|j| (0..n).map(move |i| (i, j)))
        .map(|(i, j)| a[(i, j)].abs())
        .collect();
    osborne(&mut h, n)
}

/// Osborne's iteration with powers of two on |M| (column-major n×n in `h`, scaled in place to
/// D⁻¹|M|D; returns d, D = diag(d)): for each i in turn, the off-diagonal sums c of column i and
/// r of row i, recomputed from the scaled matrix at each step as xGEBAL does, are brought within
/// a factor 2 of each other by f = 2^k when that lowers c + r below 0.95 of its value (row i
/// over f, column i times f: exact). Updating the sums by differences instead lost whole terms to
/// rounding once f passed 2^53, and a sum that cancelled to a negative value never left the
/// loops (an independent review: hangs on problems graded by 1e±12); the factors stay within
/// 2^±FACTOR_EXP, so nothing overflows. The rows are summed as the columns of a transposed copy
/// kept in step, both on four partial sums ([`sum_except`]: the row sums' strided loads and the
/// sums' latency chains made the balancing test 4 µs of an n = 17 CARE).
pub(crate) fn osborne(h: &mut [f64], n: usize) -> Vec<f64> {
    const FACTOR_EXP: i32 = 400;
    let (lo, hi) = (2f64.powi(-FACTOR_EXP), 2f64.powi(FACTOR_EXP));
    let mut d = vec![1.0f64; n];
    let mut ht = vec![0.0f64; n * n];
    for j in 0..n {
        for i in 0..n {
            ht[j + i * n] = h[i + j * n];
        }
    }
    for _sweep in 0..100 {
        let mut done = true;
        for i in 0..n {
            let c = sum_except(&h[i * n..(i + 1) * n], i);
            let r = sum_except(&ht[i * n..(i + 1) * n], i);
            if !(c > 0.0 && r > 0.0 && c.is_finite() && r.is_finite()) {
                continue;
            }
            let mut f = 1.0;
            let (mut cc, mut rr) = (c, r);
            while cc < rr / 2.0 && d[i] * f < hi {
                cc *= 2.0;
                rr /= 2.0;
                f *= 2.0;
            }
            while cc >= rr * 2.0 && d[i] * f > lo {
                cc /= 2.0;
                rr *= 2.0;
                f /= 2.0;
            }
            if (cc + rr) < 0.95 * (c + r) {
                d[i] *= f;
                // column i of h times f, row i over f, and the transposed copy alike; f is a
                // power of two within 2^±FACTOR_EXP, so 1/f is exact and x·(1/f) is x/f to the
                // bit (the divisions were most of the balancing test's time, measured)
                let f_inv = 1.0 / f;
                for j in 0..n {
                    if j != i {
                        h[j + i * n] *= f;
                        h[i + j * n] *= f_inv;
                        ht[i + j * n] *= f;
                        ht[j + i * n] *= f_inv;
                    }
                }
                done = false;
            }
        }
        if done {
            break;
        }
    }
    d
}

/// Σ s[j] over j ≠ skip, on four interleaved partial sums.
fn sum_except(s: &[f64], skip: usize) -> f64 {
    let mut acc = [0.0f64; 4];
    for part in [&s[..skip], &s[skip + 1..]] {
        let (body, tail) = part.split_at(part.len() & !3);
        for x in body.chunks_exact(4) {
            for q in 0..4 {
                acc[q] += x[q];
            }
        }
        for (q, &x) in tail.iter().enumerate() {
            acc[q] += x;
        }
    }
    (acc[0] + acc[2]) + (acc[1] + acc[3])
}

/// The state scaling T = diag(t) (powers of two) that balances the Hamiltonian of a Riccati
/// equation, H = [Ã −G; −Q̃ −Ãᵀ], by a similarity that keeps its structure: D = diag(T, T⁻¹)
/// gives D⁻¹HD = [T⁻¹ÃT −T⁻¹GT⁻¹; −TQ̃T −(T⁻¹ÃT)ᵀ], the Hamiltonian of the problem in the state
/// x̃ = T⁻¹x. As SciPy's `solve_continuous_are` (after Benner's symplectic balancing): balance
/// |H| without the structure ([`osborne`]) to diag(d₁, d₂), then take tᵢ = 2^round((log₂ d₁ᵢ − log₂ d₂ᵢ)/2)
/// (halves to even, as NumPy's `round`).
/// `None` when T = I or when T does not at least halve ‖H‖_F: the balancing is for the
/// backward-error level ε‖H‖ of the sign iteration and of the closed loop's Schur form, and a
/// smaller gain is below one bit of it. (The test itself costs an n = 17 solve about 4 µs; where
/// a lower bound that no diagonal scaling can beat already decides it, see below, Osborne's
/// iteration is skipped: the random n = 17 benchmark's solve 115.8 → 111.8 µs.) The same
/// scaling serves the DARE (its pencil has the blocks Ã, G, Q̃ with the same structure).
pub(crate) fn hamiltonian_scaling(
    at: MatRef<'_, f64>,
    g: MatRef<'_, f64>,
    qt: MatRef<'_, f64>,
) -> Option<Vec<f64>> {
    hamiltonian_scaling_with(at, g, qt, true)
}

/// [`hamiltonian_scaling`], with or without its shortcut (`invariant_bound`; the tests compare
/// the two).
fn hamiltonian_scaling_with(
    at: MatRef<'_, f64>,
    g: MatRef<'_, f64>,
    qt: MatRef<'_, f64>,
    invariant_bound: bool,
) -> Option<Vec<f64>> {
    let n = at.nrows();
    let nn = 2 * n;
    let mut h = abs_hamiltonian(at, g, qt);
    // (both norms on partial sums, `SumOfSquares`: each was a chain of 4n² dependent additions)
    let mut s0 = SumOfSquares::default();
    s0.add(h.len(), |i| h[i]);
    let norm0 = s0.total().sqrt();
    // No diagonal D can bring ‖D⁻¹HD‖_F below √L, L = Σᵢ hᵢᵢ² + 2Σ_{i<j} |hᵢⱼhⱼᵢ|: the diagonal
    // is invariant, and each pair's (|hᵢⱼ|dⱼ/dᵢ)² + (|hⱼᵢ|dᵢ/dⱼ)² ≥ 2|hᵢⱼhⱼᵢ|, a product that D
    // does not change. Where √L is above half of ‖H‖_F ([`no_scaling_halves`]), the test at
    // the end cannot pass whatever Osborne's iteration finds, and it is not run
    if invariant_bound && no_scaling_halves(&h, nn, norm0) {
        return None;
    }
    let d = osborne(&mut h, nn);
    let t: Vec<f64> = (0..n)
        .map(|i| {
            let e = ((d[i].log2() - d[n + i].log2()) / 2.0).round_ties_even();
            // (the balancing's factors are powers of two well inside the exponent range)
            2f64.powi(e as i32)
        })
        .collect();
    if t.iter().all(|&v| v == 1.0) {
        return None;
    }
    // ‖D⁻¹HD‖_F with D = diag(t, 1/t): entry (i, j) of |H| times s(j)/s(i); h holds |H| times
    // d(j)/d(i), so entry (i, j) of h times w(i)·w(j)⁻¹ with w = d/s (powers of two: exact)
    let w: Vec<f64> = (0..nn)
        .map(|i| d[i] * if i < n { 1.0 / t[i] } else { t[i - n] })
        .collect();
    let mut s2 = SumOfSquares::default();
    for j in 0..nn {
        let wj = 1.0 / w[j];
        let col = &h[j * nn..(j + 1) * nn];
        s2.add(nn, |i| col[i] * w[i] * wj);
    }
    let norm2 = s2.total();
    if norm2.sqrt() <= 0.5 * norm0 {
        Some(t)
    } else {
        None
    }
}

/// T⁻¹AT for T = diag(t) (exact for powers of two).
pub(crate) fn similar(a: MatRef<'_, f64>, t: &[f64]) -> Mat<f64> {
    // one multiplication by the exact power of two t_j/t_i (the t are within 2^±400): the
    // product is exact unless it is itself subnormal or overflows (a·t_j first could overflow
    // or underflow on the way to a normal result)
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)] * (t[j] / t[i]))
}

/// T⁻¹B.
pub(crate) fn left(b: MatRef<'_, f64>, t: &[f64]) -> Mat<f64> {
    Mat::from_fn(b.nrows(), b.ncols(), |i, j| b[(i, j)] / t[i])
}

/// TQT.
pub(crate) fn congruent(q: MatRef<'_, f64>, t: &[f64]) -> Mat<f64> {
    // (one multiplication by the exact t_i·t_j, as in `similar`)
    Mat::from_fn(q.nrows(), q.ncols(), |i, j| q[(i, j)] * (t[i] * t[j]))
}

/// TN.
pub(crate) fn right_scale(n: MatRef<'_, f64>, t: &[f64]) -> Mat<f64> {
    Mat::from_fn(n.nrows(), n.ncols(), |i, j| n[(i, j)] * t[i])
}

/// A Riccati solution of the problem in x̃ = T⁻¹x back in x: X = T⁻¹X̃T⁻¹, K = K̃T⁻¹.
pub(crate) fn unscale_solution(
    x: MatRef<'_, f64>,
    k: MatRef<'_, f64>,
    t: &[f64],
) -> (Mat<f64>, Mat<f64>) {
    (
        Mat::from_fn(x.nrows(), x.ncols(), |i, j| x[(i, j)] / t[i] / t[j]),
        Mat::from_fn(k.nrows(), k.ncols(), |i, j| k[(i, j)] / t[j]),
    )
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

/// |H| = [|Ã| |G|; |Q̃| |Ã|ᵀ], column-major, of order 2n.
fn abs_hamiltonian(at: MatRef<'_, f64>, g: MatRef<'_, f64>, qt: MatRef<'_, f64>) -> Vec<f64> {
    let n = at.nrows();
    let nn = 2 * n;
    let mut h = vec![0.0f64; nn * nn];
    for j in 0..n {
        let (top, rest) = h[j * nn..].split_at_mut(n);
        for (i, x) in top.iter_mut().enumerate() {
            *x = at[(i, j)].abs();
        }
        for (i, x) in rest[..n].iter_mut().enumerate() {
            *x = qt[(i, j)].abs();
        }
        let (top, rest) = h[(j + n) * nn..].split_at_mut(n);
        for (i, x) in top.iter_mut().enumerate() {
            *x = g[(i, j)].abs();
        }
        for (i, x) in rest[..n].iter_mut().enumerate() {
            *x = at[(j, i)].abs();
        }
    }
    h
}

/// Whether L = Σᵢ hᵢᵢ² + 2Σ_{i<j} hᵢⱼhⱼᵢ of the entrywise non-negative N×N `h` (column-major)
/// exceeds ¼‖h‖²_F (`norm0` = ‖h‖_F) by more than the rounding of the computed sums, so that no
/// diagonal scaling halves ‖h‖_F. Each sum of at most N² non-negative terms, and ‖D⁻¹hD‖²_F in
/// the halving test, carries a relative rounding error below N²ε (first order), so the margin
/// is (1 + 4N²ε): L·(1 − N²ε) > ¼‖h‖²_F·(1 + N²ε)·(1 + N²ε) with room to spare. An L that
/// overflows is not trusted (false). L is summed on four partial sums.
fn no_scaling_halves(h: &[f64], n: usize, norm0: f64) -> bool {
    let mut acc = [0.0f64; 4];
    for j in 0..n {
        let d = h[j + j * n];
        acc[j % 4] += d * d;
        let col = &h[j * n..(j + 1) * n];
        for (q, i) in (j + 1..n).enumerate() {
            acc[q % 4] += 2.0 * (col[i] * h[j + i * n]);
        }
    }
    let l = (acc[0] + acc[2]) + (acc[1] + acc[3]);
    let margin = 1.0 + 4.0 * (n * n) as f64 * f64::EPSILON;
    l.is_finite() && l > 0.25 * margin * norm0 * norm0
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    /// The shortcut changes no result: on seeded random Hamiltonians with states graded by
    /// 2^±k (k = 0 … 20) and G, Q̃ of unequal scales, the scaling with and without it is the
    /// same, and both branches occur (the bound decides some problems, Osborne's iteration
    /// the others, and some of those are balanced).
    #[test]
    fn invariant_bound_changes_no_result() {
        let mut seed = 11u64;
        let (mut short, mut balanced, mut total) = (0, 0, 0);
        for n in [1usize, 2, 5, 9, 17] {
            for k in [0i32, 0, 1, 2, 6, 12, 20] {
                for (sg, sq) in [(1.0, 1.0), (1e-4, 1e4), (1e3, 1e-3)] {
                    let d: Vec<f64> = (0..n)
                        .map(|_| 2f64.powi((k as f64 * crate::control::test_lcg(&mut seed)) as i32))
                        .collect();
                    let mut r = || crate::control::test_lcg(&mut seed);
                    let a0 = Mat::from_fn(n, n, |_, _| r());
                    let f = Mat::from_fn(n, 2, |_, _| r());
                    let c = Mat::from_fn(n, n, |_, _| r());
                    // graded: Ã = D⁻¹A₀D, G = D⁻¹FFᵀD⁻¹, Q̃ = D CᵀC D
                    let at = Mat::from_fn(n, n, |i, j| a0[(i, j)] * d[j] / d[i]);
                    let g = Mat::from_fn(n, n, |i, j| {
                        sg * (0..2).map(|q| f[(i, q)] * f[(j, q)]).sum::<f64>() / (d[i] * d[j])
                    });
                    let qt = Mat::from_fn(n, n, |i, j| {
                        sq * (0..n).map(|q| c[(q, i)] * c[(q, j)]).sum::<f64>() * d[i] * d[j]
                    });
                    let (at, g, qt) = (at.as_ref(), g.as_ref(), qt.as_ref());
                    let with = hamiltonian_scaling_with(at, g, qt, true);
                    let without = hamiltonian_scaling_with(at, g, qt, false);
                    assert_eq!(with, without, "n = {n}, k = {k}, scales {sg:e} / {sq:e}");
                    total += 1;
                    if without.is_some() {
                        balanced += 1;
                    }
                    let h = abs_hamiltonian(at, g, qt);
                    let norm0 = h.iter().map(|x| x * x).sum::<f64>().sqrt();
                    if no_scaling_halves(&h, 2 * n, norm0) {
                        short += 1;
                    }
                }
            }
        }
        eprintln!("{total} problems: {short} decided by the bound, {balanced} balanced");
        assert!(
            short >= 10 && balanced >= 10 && short + balanced < total,
            "branches: {short} short, {balanced} balanced of {total}"
        );
    }
}
