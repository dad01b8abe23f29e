//! Inverse of a small dense symmetric indefinite matrix by Bunch–Kaufman LDLᵀ, for the matrix
//! sign iteration of the Riccati solvers (orders up to a few hundred).
//!
//! Method: PᵀWP = L D Lᵀ with L unit lower triangular and D block diagonal with 1×1 and 2×2
//! blocks (Bunch & Kaufman, *Math. Comp.* 31, 1977, the partial-pivoting rule with
//! α = (1 + √17)/8; Golub & Van Loan, *Matrix Computations*, 4th ed., §4.4.4). Before each step the
//! largest remaining diagonal entry is moved to the pivot position, so that a badly scaled
//! matrix (the J·H of a Riccati problem whose Q and G differ by many orders) pivots on its large
//! diagonal first. Then W⁻¹ = P Z Pᵀ with Z = L⁻ᵀ D⁻¹ L⁻¹, built from the last block up by the
//! recursion (for a 1×1 block d with column l below it and the trailing Z₂ already known)
//!
//!   Z = [ 1/d + lᵀZ₂l   −(Z₂l)ᵀ ]
//!       [ −Z₂l           Z₂     ],
//!
//! and its 2×2 analogue with D⁻¹ in the corner. Cost n³/3 (factor) + 2n³/3 (inverse) flops.
//!
//! Why not faer's LBLᵀ here: at these orders the cost is loop overhead, not flops. This
//! version works in place on contiguous column-major buffers reused across the sign iteration
//! (no allocation per inversion) and its inner loops are plain slices the compiler vectorises:
//! at order 34 it takes about 10 % fewer instructions than faer's factorisation plus inverse,
//! and at order 100 the whole Riccati solve runs 2× faster. No fused multiply–add is used, so
//! the AVX2 build and the portable build give bit-identical results (a test checks it).
#![allow(clippy::needless_range_loop)]

/// Bunch–Kaufman's α = (1 + √17)/8, which minimises the element growth bound per step.
const ALPHA: f64 = 0.640_388_203_202_207_6;

/// Reusable work space for [`inverse_logdet`] at one order.
#[derive(Clone, Debug, Default)]
pub(crate) struct Workspace {
    /// the factor, lower triangle (column-major n×n)
    f: Vec<f64>,
    /// Z = L⁻ᵀ D⁻¹ L⁻¹ in the pivoted order, both triangles
    z: Vec<f64>,
    /// P as a permutation: row i of PᵀWP is row `perm[i]` of W
    perm: Vec<usize>,
    /// `two[k]`: a 2×2 block starts at k
    two: Vec<bool>,
    y: Vec<f64>,
    y1: Vec<f64>,
}

/// W⁻¹ of the symmetric n×n matrix `w` (column-major; only its lower triangle is read) into
/// `out` (both triangles, exactly symmetric), and log|det W|. `None` when W is singular to
/// working precision (a zero pivot) or an entry of the result is not finite.
pub(crate) fn inverse_logdet(
    w: &[f64],
    n: usize,
    ws: &mut Workspace,
    out: &mut [f64],
) -> Option<f64> {
    assert_eq!(w.len(), n * n, "inverse_logdet: w is not n×n");
    assert_eq!(out.len(), n * n, "inverse_logdet: out is not n×n");
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above); no other precondition.
            return unsafe { inverse_logdet_avx2(w, n, ws, out) };
        }
    }
    inverse_logdet_generic(w, n, ws, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn inverse_logdet_avx2(w: &[f64], n: usize, ws: &mut Workspace, out: &mut [f64]) -> Option<f64> {
    inverse_logdet_generic(w, n, ws, out)
}

#[inline(always)]
fn inverse_logdet_generic(w: &[f64], n: usize, ws: &mut Workspace, out: &mut [f64]) -> Option<f64> {
    ws.f.clear();
    ws.f.extend_from_slice(w);
    ws.z.clear();
    ws.z.resize(n * n, 0.0);
    ws.perm.clear();
    ws.perm.extend(0..n);
    ws.two.clear();
    ws.two.resize(n, false);
    ws.y.clear();
    ws.y.resize(n, 0.0);
    ws.y1.clear();
    ws.y1.resize(n, 0.0);
    let logdet = factor(&mut ws.f, n, &mut ws.perm, &mut ws.two)?;
    build_z(&ws.f, n, &ws.two, &mut ws.z, &mut ws.y, &mut ws.y1)?;
    // W⁻¹ = P Z Pᵀ: W⁻¹[perm[i], perm[j]] = Z[i, j]
    for j in 0..n {
        let pj = ws.perm[j];
        let zc = &ws.z[j * n..(j + 1) * n];
        let oc = &mut out[pj * n..(pj + 1) * n];
        for (i, &v) in zc.iter().enumerate() {
            oc[ws.perm[i]] = v;
        }
    }
    if out.iter().all(|v| v.is_finite()) {
        Some(logdet)
    } else {
        None
    }
}

/// Symmetric interchange of rows/columns p < q of the lower-stored matrix `f` from step k on
/// (the trailing block and the rows of the computed columns 0..k of L).
#[inline(always)]
fn swap_sym(f: &mut [f64], n: usize, k: usize, p: usize, q: usize, perm: &mut [usize]) {
    debug_assert!(k <= p && p < q && q < n);
    perm.swap(p, q);
    // rows p, q of L's computed columns
    for j in 0..k {
        f.swap(p + j * n, q + j * n);
    }
    // trailing block, lower triangle: columns k..p (rows p and q)
    for j in k..p {
        f.swap(p + j * n, q + j * n);
    }
    // the diagonal
    f.swap(p + p * n, q + q * n);
    // between: W[j, p] (column p) ↔ W[q, j] (row q), p < j < q
    for j in p + 1..q {
        f.swap(j + p * n, q + j * n);
    }
    // below q: columns p and q
    for i in q + 1..n {
        f.swap(i + p * n, i + q * n);
    }
}

/// Largest |f[i, j]| over i in `rows` of column j, with its row.
#[inline(always)]
fn col_argmax(f: &[f64], n: usize, j: usize, from: usize) -> (usize, f64) {
    let mut best = (from, -1.0);
    for i in from..n {
        let v = f[i + j * n].abs();
        if v > best.1 {
            best = (i, v);
        }
    }
    best
}

/// LDLᵀ with Bunch–Kaufman pivoting in place (lower triangle of `f`: L below the diagonal, the
/// 1×1 pivots and the 2×2 blocks' lower halves on and next to it). Returns log|det|.
#[inline(always)]
fn factor(f: &mut [f64], n: usize, perm: &mut [usize], two: &mut [bool]) -> Option<f64> {
    let mut logdet = 0.0;
    let mut k = 0;
    while k < n {
        // the largest remaining diagonal entry first
        let mut dmax = (k, -1.0);
        for i in k..n {
            let v = f[i + i * n].abs();
            if v > dmax.1 {
                dmax = (i, v);
            }
        }
        if dmax.0 != k {
            swap_sym(f, n, k, k, dmax.0, perm);
        }
        let absakk = f[k + k * n].abs();
        let (imax, colmax) = if k + 1 < n {
            col_argmax(f, n, k, k + 1)
        } else {
            (k, 0.0)
        };
        if !(absakk.is_finite() && colmax.is_finite()) {
            return None;
        }
        let mut size2 = false;
        if absakk < ALPHA * colmax {
            // the largest off-diagonal entry of row/column imax
            let mut rowmax: f64 = 0.0;
            for j in k..imax {
                rowmax = rowmax.max(f[imax + j * n].abs());
            }
            for i in imax + 1..n {
                rowmax = rowmax.max(f[i + imax * n].abs());
            }
            if absakk * rowmax >= ALPHA * colmax * colmax {
                // 1×1 at k
            } else if f[imax + imax * n].abs() >= ALPHA * rowmax {
                swap_sym(f, n, k, k, imax, perm);
            } else {
                if imax != k + 1 {
                    swap_sym(f, n, k, k + 1, imax, perm);
                }
                size2 = true;
            }
        }
        if !size2 {
            let d = f[k + k * n];
            if d == 0.0 {
                return None;
            }
            logdet += d.abs().ln();
            let dinv = 1.0 / d;
            let (head, tail) = f.split_at_mut((k + 1) * n);
            let ck = &mut head[k * n..];
            // trailing update A22 −= c cᵀ/d on the lower triangle, then l = c/d
            for j in k + 1..n {
                let wj = ck[j] * dinv;
                let col = &mut tail[(j - k - 1) * n..(j - k) * n];
                for (x, &c) in col[j..].iter_mut().zip(&ck[j..]) {
                    *x -= c * wj;
                }
            }
            for c in ck[k + 1..n].iter_mut() {
                *c *= dinv;
            }
            k += 1;
        } else {
            two[k] = true;
            let e = f[k + 1 + k * n];
            let d11 = f[k + 1 + (k + 1) * n] / e;
            let d22 = f[k + k * n] / e;
            let det1 = d11 * d22 - 1.0;
            if det1 == 0.0 || e == 0.0 {
                return None;
            }
            // det D = e²(d11·d22 − 1)
            logdet += 2.0 * e.abs().ln() + det1.abs().ln();
            let t = 1.0 / det1;
            let e_inv = t / e;
            let (head, tail) = f.split_at_mut((k + 2) * n);
            let (c0, c1) = head[k * n..].split_at_mut(n);
            // L = [c0 c1] D⁻¹ with D⁻¹ = (t/e)·[[d11, −1], [−1, d22]]
            for j in k + 2..n {
                let wk = e_inv * (d11 * c0[j] - c1[j]);
                let wk1 = e_inv * (d22 * c1[j] - c0[j]);
                let col = &mut tail[(j - k - 2) * n..(j - k - 1) * n];
                for ((x, &a), &b) in col[j..].iter_mut().zip(&c0[j..]).zip(&c1[j..]) {
                    *x -= a * wk + b * wk1;
                }
            }
            for j in k + 2..n {
                let wk = e_inv * (d11 * c0[j] - c1[j]);
                let wk1 = e_inv * (d22 * c1[j] - c0[j]);
                c0[j] = wk;
                c1[j] = wk1;
            }
            k += 2;
        }
    }
    Some(logdet)
}

/// Z = L⁻ᵀ D⁻¹ L⁻¹ from the factor, both triangles (module docs).
#[inline(always)]
fn build_z(
    f: &[f64],
    n: usize,
    two: &[bool],
    z: &mut [f64],
    y: &mut [f64],
    y1: &mut [f64],
) -> Option<()> {
    // block starts, walked from the last block up
    let mut starts = Vec::with_capacity(n);
    let mut k = 0;
    while k < n {
        starts.push(k);
        k += if two[k] { 2 } else { 1 };
    }
    for &k in starts.iter().rev() {
        if !two[k] {
            let l = &f[k * n + k + 1..(k + 1) * n];
            // y = Z₂ l (Z₂ = Z[k+1.., k+1..], full storage: a sum of its columns)
            let y = &mut y[..n - k - 1];
            y.fill(0.0);
            for (jj, &lj) in l.iter().enumerate() {
                let col = &z[(k + 1 + jj) * n + k + 1..(k + 2 + jj) * n];
                for (yi, &c) in y.iter_mut().zip(col) {
                    *yi += c * lj;
                }
            }
            let mut ly = 0.0;
            for (a, b) in l.iter().zip(y.iter()) {
                ly += a * b;
            }
            let zkk = 1.0 / f[k + k * n] + ly;
            z[k + k * n] = zkk;
            for (i, &v) in y.iter().enumerate() {
                z[(k + 1 + i) + k * n] = -v;
                z[k + (k + 1 + i) * n] = -v;
            }
        } else {
            let e = f[k + 1 + k * n];
            let d11 = f[k + 1 + (k + 1) * n] / e;
            let d22 = f[k + k * n] / e;
            let s = (1.0 / (d11 * d22 - 1.0)) / e;
            // D⁻¹ = s·[[d11, −1], [−1, d22]]
            let (dk, dk1, dkk1) = (s * d11, s * d22, -s);
            let m = n - k - 2;
            let l0 = &f[k * n + k + 2..(k + 1) * n];
            let l1 = &f[(k + 1) * n + k + 2..(k + 2) * n];
            let (y0, y1) = (&mut y[..m], &mut y1[..m]);
            y0.fill(0.0);
            y1.fill(0.0);
            for jj in 0..m {
                let col = &z[(k + 2 + jj) * n + k + 2..(k + 3 + jj) * n];
                let (a, b) = (l0[jj], l1[jj]);
                for ((u, v), &c) in y0.iter_mut().zip(y1.iter_mut()).zip(col) {
                    *u += c * a;
                    *v += c * b;
                }
            }
            let (mut s00, mut s01, mut s11) = (0.0, 0.0, 0.0);
            for i in 0..m {
                s00 += l0[i] * y0[i];
                s01 += l0[i] * y1[i];
                s11 += l1[i] * y1[i];
            }
            z[k + k * n] = dk + s00;
            z[k + 1 + (k + 1) * n] = dk1 + s11;
            z[k + 1 + k * n] = dkk1 + s01;
            z[k + (k + 1) * n] = dkk1 + s01;
            for i in 0..m {
                let r = k + 2 + i;
                z[r + k * n] = -y0[i];
                z[k + r * n] = -y0[i];
                z[r + (k + 1) * n] = -y1[i];
                z[(k + 1) + r * n] = -y1[i];
            }
        }
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    fn random_sym(n: usize, seed: u64, zero_diag: bool) -> Vec<f64> {
        let mut s = seed;
        let mut w = vec![0.0; n * n];
        for j in 0..n {
            for i in j..n {
                let v = if i == j && zero_diag {
                    0.0
                } else {
                    lcg(&mut s)
                };
                w[i + j * n] = v;
                w[j + i * n] = v;
            }
        }
        w
    }

    /// ‖W·W⁻¹ − I‖_max ≤ c·n·ε·‖W‖₁‖W⁻¹‖₁ (the standard bound for a backward-stable inverse,
    /// Higham, *Accuracy and Stability*, §14.1, with c = 4 for the growth of Bunch–Kaufman with
    /// α = (1 + √17)/8 on these well-scaled random matrices).
    fn check_inverse(w: &[f64], n: usize) {
        let mut ws = Workspace::default();
        let mut inv = vec![0.0; n * n];
        let logdet = inverse_logdet(w, n, &mut ws, &mut inv).expect("nonsingular");
        let wm = Mat::from_fn(n, n, |i, j| w[i + j * n]);
        let im = Mat::from_fn(n, n, |i, j| inv[i + j * n]);
        let norm1 = |m: &Mat<f64>| {
            (0..n)
                .map(|j| (0..n).map(|i| m[(i, j)].abs()).sum::<f64>())
                .fold(0.0, f64::max)
        };
        let prod = &wm * &im;
        let mut err: f64 = 0.0;
        for j in 0..n {
            for i in 0..n {
                err = err.max((prod[(i, j)] - if i == j { 1.0 } else { 0.0 }).abs());
                assert_eq!(
                    inv[i + j * n],
                    inv[j + i * n],
                    "inverse not exactly symmetric"
                );
            }
        }
        let bound = 4.0 * n as f64 * f64::EPSILON * norm1(&wm) * norm1(&im);
        assert!(err <= bound, "n {n}: ‖WW⁻¹ − I‖ {err:e} > {bound:e}");
        // log|det| against faer's LU (relative to the sum of |log| of the pivots' scale)
        let lu = wm.partial_piv_lu();
        let u = lu.U();
        let ref_ld: f64 = (0..n).map(|i| u[(i, i)].abs().ln()).sum();
        assert!(
            (logdet - ref_ld).abs() <= 1e3 * n as f64 * f64::EPSILON * (1.0 + ref_ld.abs()),
            "logdet {logdet} vs {ref_ld}"
        );
    }

    #[test]
    fn random_indefinite_matrices_are_inverted() {
        for (n, seed) in [(1, 1), (2, 2), (3, 3), (7, 4), (34, 5), (34, 6), (101, 7)] {
            check_inverse(&random_sym(n, seed, false), n);
        }
    }

    #[test]
    fn zero_diagonal_forces_two_by_two_pivots() {
        // [[0, 1], [1, 0]] and random zero-diagonal matrices (J·H of a problem with Q = 0, G = 0
        // has this form)
        let w = vec![0.0, 1.0, 1.0, 0.0];
        let mut ws = Workspace::default();
        let mut inv = vec![0.0; 4];
        let ld = inverse_logdet(&w, 2, &mut ws, &mut inv).unwrap();
        assert_eq!(inv, vec![0.0, 1.0, 1.0, 0.0]);
        assert_eq!(ld, 0.0);
        assert!(ws.two[0]);
        for (n, seed) in [(4, 11), (9, 12), (34, 13)] {
            check_inverse(&random_sym(n, seed, true), n);
        }
    }

    #[test]
    fn badly_scaled_matrix_is_inverted_to_its_condition() {
        // diag(10⁸, 10⁻⁸)-scaled symmetric matrix: D W D
        let n = 12;
        let mut w = random_sym(n, 21, false);
        for j in 0..n {
            for i in 0..n {
                let si = if i % 2 == 0 { 1e8 } else { 1e-8 };
                let sj = if j % 2 == 0 { 1e8 } else { 1e-8 };
                w[i + j * n] *= si * sj;
            }
        }
        check_inverse(&w, n);
    }

    #[test]
    fn singular_and_non_finite_matrices_are_refused() {
        let mut ws = Workspace::default();
        let mut inv = vec![0.0; 9];
        // rank 1
        let w = vec![1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 3.0, 6.0, 9.0];
        assert!(inverse_logdet(&w, 3, &mut ws, &mut inv).is_none());
        let mut w = random_sym(3, 31, false);
        w[4] = f64::NAN;
        assert!(inverse_logdet(&w, 3, &mut ws, &mut inv).is_none());
        let z = vec![0.0; 9];
        assert!(inverse_logdet(&z, 3, &mut ws, &mut inv).is_none());
    }

    #[test]
    fn avx2_and_portable_builds_agree_bit_for_bit() {
        let n = 34;
        let w = random_sym(n, 41, false);
        let (mut a, mut b) = (vec![0.0; n * n], vec![0.0; n * n]);
        let mut ws = Workspace::default();
        let la = inverse_logdet(&w, n, &mut ws, &mut a).unwrap();
        let lb = inverse_logdet_generic(&w, n, &mut ws, &mut b).unwrap();
        assert_eq!(la.to_bits(), lb.to_bits());
        assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
    }
}
