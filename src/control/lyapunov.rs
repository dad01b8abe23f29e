//! Lyapunov, Stein and Sylvester equations by the Bartels–Stewart method.
//!
//! | equation | function |
//! |---|---|
//! | $A X + X A^\top + Q = 0$ | [`lyap`] |
//! | $A^\top X + X A + Q = 0$ | [`lyap_t`] |
//! | $A X A^\top - X + Q = 0$ | [`dlyap`] |
//! | $A^\top X A - X + Q = 0$ | [`dlyap_t`] |
//! | $A X + X B = C$ | [`sylvester`] |
//!
//! Method: reduce the coefficient matrices to real Schur form $A = U T U^\top$ (T upper
//! quasi-triangular, 1×1 and 2×2 diagonal blocks), solve the transformed equation block by block
//! (Bartels & Stewart 1972, "Solution of the matrix equation AX + XB = C", CACM 15(9); the
//! discrete case as in Barraud 1977), each block a Kronecker system of order ≤ 4 solved by Gaussian
//! elimination with complete pivoting, then transform back. Cost O(n³).
//!
//! The real Schur form comes from an own Householder–Francis QR (`super::schur`, LAPACK's
//! DLAHQR algorithm), with `nalgebra`'s as the fallback where it does not converge (faer 0.24
//! keeps its real Schur routine crate-private).
//!
//! For a symmetric right-hand side (every use in the Riccati solvers) the continuous equation
//! is solved for the blocks on and below the diagonal only, each mirrored (SLICOT SB03MY's
//! problem; [`LyapunovOperator::solve_symmetric`]), half the work.
//!
//! A Kronecker block whose pivot falls below `ε·max|entries|` means the equation is (numerically)
//! singular — eigenvalues with λᵢ + μⱼ ≈ 0 (continuous) or λᵢ μⱼ ≈ 1 (discrete) — and is reported as
//! [`ControlError::SingularEquation`] instead of being perturbed silently.
#![allow(non_snake_case)]
// Index loops mirror the block formulas (Bartels–Stewart); iterator rewrites obscure them.
#![allow(clippy::needless_range_loop)]

use super::error::{check_finite, check_shape, ControlError};
use super::householder::dot;
use super::product::mm;
use faer::{Mat, MatRef};

/// A real Schur decomposition `M = U T Uᵀ` with its diagonal block structure.
#[derive(Clone, Debug)]
pub struct RealSchur {
    /// Orthogonal factor U (n×n).
    pub u: Mat<f64>,
    /// Upper quasi-triangular factor T (n×n); entries below the block diagonal are exactly zero.
    pub t: Mat<f64>,
    /// Diagonal blocks as (start, size) with size 1 or 2, in order.
    pub blocks: Vec<(usize, usize)>,
}

impl RealSchur {
    /// Compute the real Schur form of a square matrix.
    pub fn new(m: MatRef<'_, f64>) -> Result<Self, ControlError> {
        let n = m.nrows();
        if n != m.ncols() {
            return Err(ControlError::DimensionMismatch {
                matrix: "Schur input",
                expected: (n, n),
                found: (m.nrows(), m.ncols()),
            });
        }
        // (review: an inf entry went through nalgebra's fallback into T and NaN eigenvalues)
        check_finite("Schur input", m)?;
        if n == 0 {
            return Ok(Self {
                u: Mat::zeros(0, 0),
                t: Mat::zeros(0, 0),
                blocks: vec![],
            });
        }
        // the own Francis QR first ([`super::schur`]); nalgebra's when it does not converge
        let mut flat = Vec::with_capacity(n * n);
        for j in 0..n {
            match m.col(j).try_as_col_major() {
                Some(c) => flat.extend_from_slice(c.as_slice()),
                None => flat.extend((0..n).map(|i| m[(i, j)])),
            }
        }
        if let Some((u, t)) = super::schur::real_schur(&flat, n) {
            let u = MatRef::from_column_major_slice(&u, n, n).to_owned();
            let t = MatRef::from_column_major_slice(&t, n, n).to_owned();
            return Self::from_factors(u, t);
        }
        let nm = nalgebra::DMatrix::from_fn(n, n, |i, j| m[(i, j)]);
        // nalgebra deflates when |h₍ₖ₊₁,ₖ₎| ≤ tol·(|hₖₖ| + |h₍ₖ₊₁,ₖ₊₁₎|) or ≤ tol² (absolute). At
        // tol = ε the QR sweeps can stall on matrices whose entries span many orders of magnitude
        // (measured: the closed loop of CAREX 6, the J-100 jet engine, never deflates at ε but
        // does at 4ε). Deflating at 4ε or 16ε perturbs the matrix by that multiple of ε relative
        // to its neighbouring diagonal (the absolute floor grows 16× or 256× from ε² ≈ 5e-32),
        // still rounding level, so those are tried before giving up; a failure costs up to
        // three times the sweeps.
        let schur = [1.0, 4.0, 16.0]
            .iter()
            .find_map(|&c| {
                nalgebra::linalg::Schur::try_new(nm.clone(), c * f64::EPSILON, 100 * n.max(10))
            })
            .ok_or(ControlError::NoConvergence {
                stage: "real Schur form",
            })?;
        let (q, tt) = schur.unpack();
        let u = Mat::from_fn(n, n, |i, j| q[(i, j)]);
        let t = Mat::from_fn(n, n, |i, j| tt[(i, j)]);
        Self::from_factors(u, t)
    }

    /// The block structure of a computed quasi-triangular `t` (see [`Self::new`]).
    fn from_factors(u: Mat<f64>, mut t: Mat<f64>) -> Result<Self, ControlError> {
        let n = t.nrows();
        let scale = t.norm_max().max(f64::MIN_POSITIVE);
        let mut blocks = Vec::new();
        let mut i = 0;
        while i < n {
            let two = i + 1 < n && t[(i + 1, i)] != 0.0;
            let size = if two { 2 } else { 1 };
            // a subdiagonal entry directly after a 2×2 block would be an unconverged 3×3 block
            if i + size < n && size == 2 && t[(i + 2, i + 1)].abs() > 1e3 * f64::EPSILON * scale {
                return Err(ControlError::NoConvergence {
                    stage: "real Schur form (block structure)",
                });
            }
            blocks.push((i, size));
            i += size;
        }
        // zero everything strictly below the block diagonal
        let mut k = 0;
        for &(s, sz) in &blocks {
            for j in s..s + sz {
                for r in (s + sz)..n {
                    t[(r, j)] = 0.0;
                }
            }
            k += sz;
        }
        debug_assert_eq!(k, n);
        Ok(Self { u, t, blocks })
    }

    /// Eigenvalues of T as (re, im), in block order.
    pub fn eigenvalues(&self) -> Vec<(f64, f64)> {
        let mut out = Vec::with_capacity(self.t.nrows());
        for &(s, sz) in &self.blocks {
            if sz == 1 {
                out.push((self.t[(s, s)], 0.0));
            } else {
                let (a, b, c, d) = (
                    self.t[(s, s)],
                    self.t[(s, s + 1)],
                    self.t[(s + 1, s)],
                    self.t[(s + 1, s + 1)],
                );
                let tr = 0.5 * (a + d);
                let p = 0.5 * (a - d);
                let disc = p * p + b * c;
                if disc >= 0.0 {
                    // real pair: the larger in magnitude without cancellation, the other from
                    // the determinant (λ₁λ₂ = ad − bc)
                    let r = disc.sqrt();
                    let l1 = tr + r.copysign(tr);
                    let l2 = if l1 != 0.0 { (a * d - b * c) / l1 } else { 0.0 };
                    out.push((l1.max(l2), 0.0));
                    out.push((l1.min(l2), 0.0));
                } else {
                    let r = (-disc).sqrt();
                    out.push((tr, r));
                    out.push((tr, -r));
                }
            }
        }
        out
    }
}

/// Column-major dense scratch matrix used by the block solvers.
struct Dense {
    n: usize,
    m: usize,
    v: Vec<f64>,
}

impl Dense {
    fn from_mat(a: MatRef<'_, f64>) -> Self {
        let (n, m) = (a.nrows(), a.ncols());
        let mut v = Vec::with_capacity(n * m);
        for j in 0..m {
            match a.col(j).try_as_col_major() {
                Some(c) => v.extend_from_slice(c.as_slice()),
                None => v.extend((0..n).map(|i| a[(i, j)])),
            }
        }
        Self { n, m, v }
    }
    fn transposed(a: MatRef<'_, f64>) -> Self {
        Self::from_mat(a.transpose())
    }
    #[inline(always)]
    fn at(&self, i: usize, j: usize) -> f64 {
        self.v[i + j * self.n]
    }
    #[inline(always)]
    fn set(&mut self, i: usize, j: usize, x: f64) {
        self.v[i + j * self.n] = x;
    }
    fn to_mat(&self) -> Mat<f64> {
        Mat::from_fn(self.n, self.m, |i, j| self.at(i, j))
    }
}

/// Solve a small dense system `M y = r` (order ≤ 4) by complete pivoting. Returns false when a
/// pivot is below `smin`.
fn small_solve(p: usize, m: &mut [[f64; 4]; 4], r: &mut [f64; 4], smin: f64) -> bool {
    match SmallLu::factor(p, m, smin) {
        Some(lu) => {
            lu.solve(r);
            true
        }
        None => false,
    }
}

/// Gaussian elimination with complete pivoting of a system of order p ≤ 4 (the Kronecker
/// systems of 2×2 Schur blocks, as LAPACK's DLASY2), kept for reuse: the row interchanges, the
/// multipliers (below the diagonal), U (above it, with its reciprocal diagonal), and the column
/// permutation.
#[derive(Clone, Copy, Debug)]
struct SmallLu {
    p: u8,
    /// U's diagonal is held as its pivots themselves (`divide`) because a reciprocal would
    /// overflow (|pivot| < 1/f64::MAX, which the pivot test admits for ‖T‖ below about 1e-292)
    divide: bool,
    /// the multipliers below the diagonal, U above it, and 1/U[k][k] on it unless `divide` (the
    /// back substitution multiplies: its divisions formed one dependency chain through every
    /// block solve, measured 3.4 → 3.0 µs per symmetric solve at n = 17)
    m: [[f64; 4]; 4],
    row_swap: [usize; 4],
    perm_col: [usize; 4],
}

impl SmallLu {
    /// `None` when a pivot is below `smin` (or not finite).
    fn factor(p: usize, m: &[[f64; 4]; 4], smin: f64) -> Option<Self> {
        // the order as a constant, so that the loops below unroll (the same arithmetic in the
        // same order for every order); the callers form 1×2, 2×1 and 2×2 block systems
        debug_assert!((2..=4).contains(&p), "small_solve: order {p}");
        match p {
            2 => Self::factor_n::<2>(m, smin),
            3 => Self::factor_n::<3>(m, smin),
            _ => Self::factor_n::<4>(m, smin),
        }
    }

    #[inline(always)]
    fn factor_n<const P: usize>(m0: &[[f64; 4]; 4], smin: f64) -> Option<Self> {
        let mut m = *m0;
        let mut perm_col = [0usize, 1, 2, 3];
        let mut row_swap = [0usize, 1, 2, 3];
        for k in 0..P {
            // complete pivot (selects instead of branches: the comparisons' outcomes are
            // unpredictable)
            let (mut bi, mut bj, mut bv) = (k, k, -1.0);
            for i in k..P {
                for j in k..P {
                    let v = m[i][j].abs();
                    let better = v > bv;
                    bv = if better { v } else { bv };
                    bi = if better { i } else { bi };
                    bj = if better { j } else { bj };
                }
            }
            if bv <= smin || !bv.is_finite() {
                return None;
            }
            // the rows' active parts only: the multipliers stay where they were computed, so
            // that `solve` can replay the interchanges and eliminations step by step
            for j in k..P {
                let t = m[k][j];
                m[k][j] = m[bi][j];
                m[bi][j] = t;
            }
            row_swap[k] = bi;
            if bj != k {
                for row in m.iter_mut() {
                    row.swap(k, bj);
                }
                perm_col.swap(k, bj);
            }
            for i in k + 1..P {
                let f = m[i][k] / m[k][k];
                m[i][k] = f;
                if f != 0.0 {
                    for j in k + 1..P {
                        m[i][j] -= f * m[k][j];
                    }
                }
            }
        }
        let divide = !(0..P).all(|k| (1.0 / m[k][k]).is_finite());
        if !divide {
            for k in 0..P {
                m[k][k] = 1.0 / m[k][k];
            }
        }
        Some(Self {
            p: P as u8,
            divide,
            m,
            row_swap,
            perm_col,
        })
    }

    /// Overwrite `r` (the first p entries) with the solution of the transposed system Mᵀx = r,
    /// from the same factors. With the elimination E = L₍p−1₎⁻¹P₍p−1₎⋯L₀⁻¹P₀ (Pₖ the k-th row
    /// interchange, Lₖ⁻¹ = I − lₖeₖᵀ its multipliers) and the column permutation Q, EMQ = U, so
    /// Mᵀ = Q Uᵀ E⁻ᵀ: w solves Uᵀw = Qᵀr, then x = Eᵀw = P₀L₀⁻ᵀ⋯P₍p−1₎L₍p−1₎⁻ᵀw, the rightmost
    /// first, with Lₖ⁻ᵀ = I − eₖlₖᵀ. The backward error is that of the factorisation, as for
    /// [`Self::solve`].
    #[inline(always)]
    fn solve_transposed(&self, r: &mut [f64; 4]) {
        // the order as a constant, as in `factor`: the loops unroll, the arithmetic is the same
        match self.p {
            2 => self.solve_transposed_n::<2>(r),
            3 => self.solve_transposed_n::<3>(r),
            _ => self.solve_transposed_n::<4>(r),
        }
    }

    #[inline(always)]
    fn solve_transposed_n<const P: usize>(&self, r: &mut [f64; 4]) {
        let (p, m) = (P, &self.m);
        let mut w = [0.0; 4];
        for k in 0..p {
            let mut s = r[self.perm_col[k]];
            for j in 0..k {
                s -= m[j][k] * w[j];
            }
            w[k] = if self.divide {
                s / m[k][k]
            } else {
                s * m[k][k]
            };
        }
        for k in (0..p).rev() {
            let mut s = w[k];
            for i in k + 1..p {
                s -= m[i][k] * w[i];
            }
            w[k] = s;
            w.swap(k, self.row_swap[k]);
        }
        r[..p].copy_from_slice(&w[..p]);
    }

    /// Overwrite `r` (the first p entries) with the solution.
    #[inline(always)]
    fn solve(&self, r: &mut [f64; 4]) {
        match self.p {
            2 => self.solve_n::<2>(r),
            3 => self.solve_n::<3>(r),
            _ => self.solve_n::<4>(r),
        }
    }

    #[inline(always)]
    fn solve_n<const P: usize>(&self, r: &mut [f64; 4]) {
        let (p, m) = (P, &self.m);
        for k in 0..p {
            r.swap(k, self.row_swap[k]);
            for i in k + 1..p {
                let f = m[i][k];
                if f != 0.0 {
                    r[i] -= f * r[k];
                }
            }
        }
        let mut y = [0.0; 4];
        for k in (0..p).rev() {
            let mut s = r[k];
            for j in k + 1..p {
                s -= m[k][j] * y[j];
            }
            y[k] = if self.divide {
                s / m[k][k]
            } else {
                s * m[k][k]
            };
        }
        for k in 0..p {
            r[self.perm_col[k]] = y[k];
        }
    }
}

/// Which equation the block solver handles.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// L Y + Y R = C
    Sylvester,
    /// L Y R − Y = C
    Stein,
}

/// Solve `L Y + Y R = C` (Sylvester) or `L Y R − Y = C` (Stein) where L is quasi-triangular with
/// block structure `lb` (upper if `l_upper`, else lower = transpose of an upper one with the same
/// blocks) and likewise R.
#[allow(clippy::too_many_arguments)]
fn block_solve(
    kind: Kind,
    l: &Dense,
    lb: &[(usize, usize)],
    l_upper: bool,
    r: &Dense,
    rb: &[(usize, usize)],
    r_upper: bool,
    c: &Dense,
) -> Result<Dense, ControlError> {
    let n = l.n;
    let m = r.n;
    let mut y = Dense {
        n,
        m,
        v: vec![0.0; n * m],
    };
    let lmax = l.v.iter().fold(0.0f64, |a, &x| a.max(x.abs()));
    let rmax = r.v.iter().fold(0.0f64, |a, &x| a.max(x.abs()));
    let smin = match kind {
        Kind::Sylvester => f64::EPSILON * (lmax + rmax).max(f64::MIN_POSITIVE),
        Kind::Stein => f64::EPSILON * (lmax * rmax).max(1.0),
    };
    // column-block order of R and row-block order of L
    let col_order: Vec<(usize, usize)> = if r_upper {
        rb.to_vec()
    } else {
        rb.iter().rev().copied().collect()
    };
    let row_order: Vec<(usize, usize)> = if l_upper {
        lb.iter().rev().copied().collect()
    } else {
        lb.to_vec()
    };
    // G = Y·R_jj for finished blocks of the current column (Stein only)
    let mut g = Dense {
        n,
        m: 2,
        v: vec![0.0; n * 2],
    };
    // L in row-major order: the row sums below then read contiguous memory
    let lr: Vec<f64> = (0..n)
        .flat_map(|i| (0..n).map(move |k| l.at(i, k)))
        .collect();
    let mut rhs = vec![0.0; n * 2];
    let mut f = vec![0.0; n * 2];
    for &(j0, bj) in &col_order {
        // F = Σ_{l prior to j} Y_l R_lj, over columns already solved
        let prior_cols = if r_upper { 0..j0 } else { j0 + bj..m };
        f.iter_mut().for_each(|x| *x = 0.0);
        for lcol in prior_cols {
            for jj in 0..bj {
                let rv = r.at(lcol, j0 + jj);
                if rv != 0.0 {
                    let ycol = &y.v[lcol * n..(lcol + 1) * n];
                    let fcol = &mut f[jj * n..(jj + 1) * n];
                    for (fi, yi) in fcol.iter_mut().zip(ycol) {
                        *fi += rv * yi;
                    }
                }
            }
        }
        // rhs = C_j − F (Sylvester) or C_j − L F (Stein)
        for jj in 0..bj {
            for i in 0..n {
                rhs[jj * n + i] = c.at(i, j0 + jj);
            }
            match kind {
                Kind::Sylvester => {
                    for i in 0..n {
                        rhs[jj * n + i] -= f[jj * n + i];
                    }
                }
                Kind::Stein => {
                    let fcol = &f[jj * n..(jj + 1) * n];
                    for i in 0..n {
                        let row = &lr[i * n..(i + 1) * n];
                        let dot: f64 = row.iter().zip(fcol).map(|(a, b)| a * b).sum();
                        rhs[jj * n + i] -= dot;
                    }
                }
            }
        }
        // row blocks (each block shape its own instance, so that the small loops unroll)
        for &(i0, bi) in &row_order {
            let cx = BlockCtx {
                kind,
                l,
                r,
                lr: &lr,
                rhs: &rhs,
                n,
                smin,
                prior_rows: if l_upper { i0 + bi..n } else { 0..i0 },
                i0,
                j0,
            };
            match (bi, bj) {
                (1, 1) => block_step::<1, 1>(&cx, &mut y, &mut g)?,
                (1, 2) => block_step::<1, 2>(&cx, &mut y, &mut g)?,
                (2, 1) => block_step::<2, 1>(&cx, &mut y, &mut g)?,
                _ => block_step::<2, 2>(&cx, &mut y, &mut g)?,
            }
        }
    }
    Ok(y)
}

/// The diagonal block (size 1 or 2) of a matrix read through `at`.
#[inline(always)]
fn block2(at: impl Fn(usize, usize) -> f64, size: usize) -> [[f64; 2]; 2] {
    let mut b = [[0.0; 2]; 2];
    for (i, row) in b.iter_mut().enumerate().take(size) {
        for (j, v) in row.iter_mut().enumerate().take(size) {
            *v = at(i, j);
        }
    }
    b
}

/// The Kronecker matrix of the block equation L Z + Z R = S (Sylvester) or L Z R − Z = S
/// (Stein) for the bi×bj block Z, vec index ii + jj·bi, from the diagonal blocks L (bi×bi) and
/// R (bj×bj).
#[inline(always)]
fn kronecker(
    kind: Kind,
    lb: &[[f64; 2]; 2],
    rb: &[[f64; 2]; 2],
    bi: usize,
    bj: usize,
) -> [[f64; 4]; 4] {
    let mut mm = [[0.0f64; 4]; 4];
    for jj in 0..bj {
        for ii in 0..bi {
            let row = ii + jj * bi;
            for qj in 0..bj {
                for qi in 0..bi {
                    let col = qi + qj * bi;
                    let (lv, rv) = (lb[ii][qi], rb[qj][jj]);
                    mm[row][col] = match kind {
                        Kind::Sylvester => {
                            (if qj == jj { lv } else { 0.0 }) + (if qi == ii { rv } else { 0.0 })
                        }
                        Kind::Stein => lv * rv - if row == col { 1.0 } else { 0.0 },
                    };
                }
            }
        }
    }
    mm
}

/// What one block step of [`block_solve`] reads.
struct BlockCtx<'a> {
    kind: Kind,
    l: &'a Dense,
    r: &'a Dense,
    lr: &'a [f64],
    rhs: &'a [f64],
    n: usize,
    smin: f64,
    prior_rows: std::ops::Range<usize>,
    i0: usize,
    j0: usize,
}

/// Solve for the BI×BJ block of Y at (i0, j0) (see [`block_solve`]).
#[inline(always)]
fn block_step<const BI: usize, const BJ: usize>(
    cx: &BlockCtx<'_>,
    y: &mut Dense,
    g: &mut Dense,
) -> Result<(), ControlError> {
    let BlockCtx {
        kind,
        l,
        r,
        lr,
        rhs,
        n,
        smin,
        ref prior_rows,
        i0,
        j0,
    } = *cx;
    let (bi, bj) = (BI, BJ);
    // s = rhs_i − Σ_{k prior} L_ik (Y_kj  or  G_kj)
    let mut s = [[0.0f64; 2]; 2];
    for ii in 0..bi {
        for jj in 0..bj {
            let row = &lr[(i0 + ii) * n..(i0 + ii + 1) * n];
            let src = match kind {
                Kind::Sylvester => &y.v[(j0 + jj) * n..(j0 + jj + 1) * n],
                Kind::Stein => &g.v[jj * n..(jj + 1) * n],
            };
            let pr = prior_rows.clone();
            let dot: f64 = row[pr.clone()]
                .iter()
                .zip(&src[pr])
                .map(|(a, b)| a * b)
                .sum();
            s[ii][jj] = rhs[jj * n + i0 + ii] - dot;
        }
    }
    if bi == 1 && bj == 1 {
        // 1×1 block: the Kronecker system is the scalar (l + r)·z = s (Sylvester) or
        // (l·r − 1)·z = s (Stein), with the same pivot test as `small_solve`
        let (lv, rv) = (l.at(i0, i0), r.at(j0, j0));
        let den = match kind {
            Kind::Sylvester => lv + rv,
            Kind::Stein => lv * rv - 1.0,
        };
        if den.abs() <= smin || !den.is_finite() {
            return Err(ControlError::SingularEquation {
                equation: match kind {
                    Kind::Sylvester => "Sylvester/Lyapunov",
                    Kind::Stein => "Stein (discrete Lyapunov)",
                },
                block: (i0, j0),
            });
        }
        let z = s[0][0] / den;
        y.set(i0, j0, z);
        if kind == Kind::Stein {
            g.set(i0, 0, z * rv);
        }
        return Ok(());
    }
    // Kronecker system for the bi×bj block Z: vec index p = ii + jj*bi
    let p = bi * bj;
    let lb = block2(|a, b| l.at(i0 + a, i0 + b), bi);
    let rb = block2(|a, b| r.at(j0 + a, j0 + b), bj);
    let mut mm = kronecker(kind, &lb, &rb, bi, bj);
    let mut rr = [0.0f64; 4];
    for jj in 0..bj {
        for ii in 0..bi {
            rr[ii + jj * bi] = s[ii][jj];
        }
    }
    if !small_solve(p, &mut mm, &mut rr, smin) {
        return Err(ControlError::SingularEquation {
            equation: match kind {
                Kind::Sylvester => "Sylvester/Lyapunov",
                Kind::Stein => "Stein (discrete Lyapunov)",
            },
            block: (i0, j0),
        });
    }
    for jj in 0..bj {
        for ii in 0..bi {
            y.set(i0 + ii, j0 + jj, rr[ii + jj * bi]);
        }
    }
    if kind == Kind::Stein {
        for ii in 0..bi {
            for jj in 0..bj {
                let mut acc = 0.0;
                for q in 0..bj {
                    acc += y.at(i0 + ii, j0 + q) * r.at(j0 + q, j0 + jj);
                }
                g.set(i0 + ii, jj, acc);
            }
        }
    }
    Ok(())
}

/// Solve `Tᵀ Y + Y T = C` for symmetric C and Y, T upper quasi-triangular with blocks `tb`
/// (SLICOT SB03MY's problem): only the blocks on and below the diagonal are solved, each
/// mirrored at once, so the cost is half that of the general [`block_solve`]. With T's blocks
/// I, J, block (I, J), I ≥ J, satisfies
///
///   T(I,I)ᵀ Y(I,J) + Y(I,J) T(J,J) = C(I,J) − Σ_{K<I} T(K,I)ᵀ Y(K,J) − Σ_{L<J} Y(L,I)ᵀ T(L,J),
///
/// where every Y on the right is known when the columns are taken in order and the rows of a
/// column downwards (Y(L,I) = Y(I,L)ᵀ, solved in the earlier column L); entry by entry both sums
/// are dot products of contiguous columns of T and Y. A symmetric 2×2 diagonal block is
/// solved as the general 4×4 Kronecker system and its two off-diagonal values averaged.
fn symmetric_sylvester_solve(
    t: &Dense,
    tb: &[(usize, usize)],
    factors: &[BlockFactor],
    c: MatRef<'_, f64>,
) -> Result<Dense, ControlError> {
    let n = t.n;
    let mut y = Dense {
        n,
        m: n,
        v: vec![0.0; n * n],
    };
    let mut next = factors.iter();
    for (jb, &(j0, bj)) in tb.iter().enumerate() {
        for &(i0, bi) in &tb[jb..] {
            let mut s = [[0.0f64; 2]; 2];
            for ii in 0..bi {
                let i = i0 + ii;
                for jj in 0..bj {
                    let j = j0 + jj;
                    let t1 = dot(&t.v[i * n..i * n + i0], &y.v[j * n..j * n + i0]);
                    let t2 = dot(&y.v[i * n..i * n + j0], &t.v[j * n..j * n + j0]);
                    s[ii][jj] = c[(i, j)] - t1 - t2;
                }
            }
            store_block(&mut y, next.next(), s, (i0, bi), (j0, bj), false)?;
        }
    }
    Ok(y)
}

/// Solve block (I, J) of a symmetric solve from its right-hand side `s` with its factor (the
/// Kronecker system's transpose when `transposed`: the adjoint), and store it and its mirror in
/// `y`; a symmetric 2×2 diagonal block's two off-diagonal values are averaged.
#[inline(always)]
fn store_block(
    y: &mut Dense,
    factor: Option<&BlockFactor>,
    s: [[f64; 2]; 2],
    (i0, bi): (usize, usize),
    (j0, bj): (usize, usize),
    transposed: bool,
) -> Result<(), ControlError> {
    match factor {
        Some(&BlockFactor::Scalar(inv_den)) => {
            let z = s[0][0] * inv_den;
            y.set(i0, j0, z);
            y.set(j0, i0, z);
        }
        Some(&BlockFactor::ScalarDivide(den)) => {
            let z = s[0][0] / den;
            y.set(i0, j0, z);
            y.set(j0, i0, z);
        }
        Some(BlockFactor::Lu(lu)) => {
            // vec index ii + jj·bi, as in `symmetric_factors`
            let mut rr = [0.0f64; 4];
            for jj in 0..bj {
                for ii in 0..bi {
                    rr[ii + jj * bi] = s[ii][jj];
                }
            }
            if transposed {
                lu.solve_transposed(&mut rr);
            } else {
                lu.solve(&mut rr);
            }
            if i0 == j0 {
                let off = 0.5 * (rr[1] + rr[2]);
                rr[1] = off;
                rr[2] = off;
            }
            for jj in 0..bj {
                for ii in 0..bi {
                    let z = rr[ii + jj * bi];
                    y.set(i0 + ii, j0 + jj, z);
                    y.set(j0 + jj, i0 + ii, z);
                }
            }
        }
        Some(BlockFactor::Singular) | None => {
            return Err(ControlError::SingularEquation {
                equation: "Sylvester/Lyapunov",
                block: (i0, j0),
            })
        }
    }
    Ok(())
}

/// Solve the adjoint `T Y + Y Tᵀ = C` for symmetric C and Y (`tt` = Tᵀ) with the factors of
/// [`symmetric_factors`] for the forward equation: block (I, J), I ≥ J, satisfies
///
///   T(I,I) Y(I,J) + Y(I,J) T(J,J)ᵀ = C(I,J) − Σ_{K>I} T(I,K) Y(K,J) − Σ_{L>J} Y(I,L) T(J,L)ᵀ,
///
/// whose Kronecker matrix (vec index ii + jj·bi) is the transpose of the forward equation's
/// for the same pair: it is solved by the transposed solve of the same factors
/// ([`SmallLu::solve_transposed`]). The blocks are taken from the last column backwards and
/// each column from the bottom up, so every Y on the right is known (Y(I,L) = Y(L,I)ᵀ); the
/// sums are dot products of contiguous columns of Tᵀ and Y. (This replaced the forward solve
/// of the order-reversed problem P Tᵀ P, whose own block factorisations cost an n = 17
/// certificate about 5 µs.)
fn symmetric_sylvester_solve_adjoint(
    tt: &Dense,
    tb: &[(usize, usize)],
    factors: &[BlockFactor],
    c: MatRef<'_, f64>,
) -> Result<Dense, ControlError> {
    let n = tt.n;
    let nb = tb.len();
    let mut y = Dense {
        n,
        m: n,
        v: vec![0.0; n * n],
    };
    // index of pair (J, J) in the forward order (J ascending, then I from J)
    let mut offsets = Vec::with_capacity(nb);
    let mut acc = 0usize;
    for jb in 0..nb {
        offsets.push(acc);
        acc += nb - jb;
    }
    for jb in (0..nb).rev() {
        let (j0, bj) = tb[jb];
        let jend = j0 + bj;
        for ib in (jb..nb).rev() {
            let (i0, bi) = tb[ib];
            let iend = i0 + bi;
            let mut s = [[0.0f64; 2]; 2];
            for ii in 0..bi {
                let i = i0 + ii;
                for jj in 0..bj {
                    let j = j0 + jj;
                    let t1 = dot(
                        &tt.v[i * n + iend..(i + 1) * n],
                        &y.v[j * n + iend..(j + 1) * n],
                    );
                    let t2 = dot(
                        &y.v[i * n + jend..(i + 1) * n],
                        &tt.v[j * n + jend..(j + 1) * n],
                    );
                    s[ii][jj] = c[(i, j)] - t1 - t2;
                }
            }
            let factor = factors.get(offsets[jb] + ib - jb);
            store_block(&mut y, factor, s, (i0, bi), (j0, bj), true)?;
        }
    }
    Ok(y)
}

/// The diagonal systems of [`symmetric_sylvester_solve`], one per block pair (I, J), I ≥ J,
/// in its order: T(I,I)ᵀ Z + Z T(J,J) = S as a scalar or a Kronecker system (vec index
/// ii + jj·bi) factored by complete pivoting, with the singularity test of [`block_solve`].
/// They depend on T alone, so an operator factors them once for all its symmetric solves.
#[derive(Clone, Copy, Debug)]
enum BlockFactor {
    /// the reciprocal of the scalar equation's coefficient (a multiplication in the solve)
    Scalar(f64),
    /// the coefficient itself, where its reciprocal would overflow (a division in the solve)
    ScalarDivide(f64),
    Lu(SmallLu),
    Singular,
}

fn symmetric_factors(t: &Dense, tb: &[(usize, usize)]) -> Vec<BlockFactor> {
    let tmax = t.v.iter().fold(0.0f64, |a, &x| a.max(x.abs()));
    let smin = f64::EPSILON * (2.0 * tmax).max(f64::MIN_POSITIVE);
    let mut out = Vec::with_capacity(tb.len() * (tb.len() + 1) / 2);
    for (jb, &(j0, bj)) in tb.iter().enumerate() {
        for &(i0, bi) in &tb[jb..] {
            if bi == 1 && bj == 1 {
                let den = t.at(i0, i0) + t.at(j0, j0);
                out.push(if den.abs() <= smin || !den.is_finite() {
                    BlockFactor::Singular
                } else {
                    if (1.0 / den).is_finite() {
                        BlockFactor::Scalar(1.0 / den)
                    } else {
                        BlockFactor::ScalarDivide(den)
                    }
                });
                continue;
            }
            // L = T(I,I)ᵀ, R = T(J,J)
            let lb = block2(|a, b| t.at(i0 + b, i0 + a), bi);
            let rb = block2(|a, b| t.at(j0 + a, j0 + b), bj);
            let mm = kronecker(Kind::Sylvester, &lb, &rb, bi, bj);
            out.push(match SmallLu::factor(bi * bj, &mm, smin) {
                Some(lu) => BlockFactor::Lu(lu),
                None => BlockFactor::Singular,
            });
        }
    }
    out
}

fn check_square(name: &'static str, a: MatRef<'_, f64>) -> Result<(), ControlError> {
    if a.nrows() != a.ncols() {
        return Err(ControlError::DimensionMismatch {
            matrix: name,
            expected: (a.nrows(), a.nrows()),
            found: (a.nrows(), a.ncols()),
        });
    }
    Ok(())
}

/// Operator `Z ↦ op(A)ᵀ Z + Z op(A)` (continuous) or `op(A)ᵀ Z op(A) − Z` (discrete) on a
/// precomputed Schur form, solvable for many right-hand sides. With `adjoint`, the adjoint operator
/// (`A Z + Z Aᵀ`, resp. `A Z Aᵀ − Z`) is solved instead.
pub struct LyapunovOperator {
    schur: RealSchur,
    t: Dense,
    tt: Dense,
    /// the diagonal block systems of the continuous symmetric solves, factored at the first
    /// solve (the adjoint solves with their transposes)
    sym_factors: std::sync::OnceLock<Vec<BlockFactor>>,
    discrete: bool,
}

impl LyapunovOperator {
    /// Prepare the operator for `A` (computes the real Schur form once).
    pub fn new(a: MatRef<'_, f64>, discrete: bool) -> Result<Self, ControlError> {
        check_square("A", a)?;
        check_finite("A", a)?;
        Ok(Self::from_schur(RealSchur::new(a)?, discrete))
    }

    /// The operator on an already computed Schur form of `A` (e.g. one also used for the
    /// eigenvalues of `A`).
    pub fn from_schur(schur: RealSchur, discrete: bool) -> Self {
        let t = Dense::from_mat(schur.t.as_ref());
        let tt = Dense::transposed(schur.t.as_ref());
        Self {
            schur,
            t,
            tt,
            sym_factors: Default::default(),
            discrete,
        }
    }

    /// The Schur form in use.
    pub fn schur(&self) -> &RealSchur {
        &self.schur
    }

    /// `Uᵀ C U`: a right-hand side in the Schur basis.
    pub fn to_schur_basis(&self, c: MatRef<'_, f64>) -> Result<Mat<f64>, ControlError> {
        let n = self.t.n;
        check_shape("C", c, n, n)?;
        let u = self.schur.u.as_ref();
        Ok(mm(mm(u.transpose(), c).as_ref(), u))
    }

    /// Solve the equation in the Schur basis, `Tᵀ Y + Y T = C̃` (continuous) or `Tᵀ Y T − Y = C̃`
    /// (discrete), with `adjoint` `T Y + Y Tᵀ = C̃` or `T Y Tᵀ − Y = C̃`; the solution of the
    /// original equation for `C = U C̃ Uᵀ` is `X = U Y Uᵀ`. The operator on the Schur basis is
    /// the original one conjugated by the orthogonal `U ⊗ U`, so it has the same 2-norm and
    /// Frobenius-norm behaviour (‖Y‖_F = ‖X‖_F).
    pub fn solve_in_schur_basis(
        &self,
        ct: MatRef<'_, f64>,
        adjoint: bool,
    ) -> Result<Mat<f64>, ControlError> {
        let n = self.t.n;
        check_shape("C", ct, n, n)?;
        let cd = Dense::from_mat(ct);
        let b = &self.schur.blocks;
        let kind = if self.discrete {
            Kind::Stein
        } else {
            Kind::Sylvester
        };
        let y = if !adjoint {
            block_solve(kind, &self.tt, b, false, &self.t, b, true, &cd)?
        } else {
            block_solve(kind, &self.t, b, true, &self.tt, b, false, &cd)?
        };
        Ok(y.to_mat())
    }

    /// [`Self::solve_in_schur_basis`] for a symmetric right-hand side (only its lower triangle
    /// is read): the solution is exactly symmetric. Continuous: half the work of the general
    /// solve (`symmetric_sylvester_solve`, and for the adjoint `T Y + Y Tᵀ = C̃`
    /// `symmetric_sylvester_solve_adjoint` with the same block factors). Discrete: the general
    /// solve, symmetrised.
    pub fn solve_symmetric_in_schur_basis(
        &self,
        ct: MatRef<'_, f64>,
        adjoint: bool,
    ) -> Result<Mat<f64>, ControlError> {
        let n = self.t.n;
        check_shape("C", ct, n, n)?;
        let low = |i: usize, j: usize| if i >= j { ct[(i, j)] } else { ct[(j, i)] };
        if self.discrete {
            let full = Mat::from_fn(n, n, low);
            let y = self.solve_in_schur_basis(full.as_ref(), adjoint)?;
            return Ok(Mat::from_fn(n, n, |i, j| 0.5 * (y[(i, j)] + y[(j, i)])));
        }
        if !adjoint {
            let (t, b) = (&self.t, &self.schur.blocks);
            let f = self.sym_factors.get_or_init(|| symmetric_factors(t, b));
            let full = Mat::from_fn(n, n, low);
            Ok(symmetric_sylvester_solve(t, b, f, full.as_ref())?.to_mat())
        } else {
            let (t, b) = (&self.t, &self.schur.blocks);
            let f = self.sym_factors.get_or_init(|| symmetric_factors(t, b));
            let full = Mat::from_fn(n, n, low);
            Ok(symmetric_sylvester_solve_adjoint(&self.tt, b, f, full.as_ref())?.to_mat())
        }
    }

    /// [`Self::solve_symmetric_in_schur_basis`] on plain column-major buffers, for a right-hand
    /// side that is exactly symmetric (both triangles are read): the condition estimator's
    /// iterates, without the conversions to and from faer matrices.
    pub(crate) fn solve_symmetric_in_schur_basis_buf(
        &self,
        ct: &[f64],
        adjoint: bool,
    ) -> Result<Vec<f64>, ControlError> {
        let n = self.t.n;
        assert_eq!(
            ct.len(),
            n * n,
            "solve_symmetric_in_schur_basis_buf: C is not n×n"
        );
        let c = MatRef::from_column_major_slice(ct, n, n);
        if self.discrete {
            let y = self.solve_symmetric_in_schur_basis(c, adjoint)?;
            return Ok((0..n * n).map(|q| y[(q % n, q / n)]).collect());
        }
        let (t, b) = (&self.t, &self.schur.blocks);
        let f = self.sym_factors.get_or_init(|| symmetric_factors(t, b));
        let y = if adjoint {
            symmetric_sylvester_solve_adjoint(&self.tt, b, f, c)?
        } else {
            symmetric_sylvester_solve(t, b, f, c)?
        };
        Ok(y.v)
    }

    /// [`Self::solve`] for a symmetric `C` (lower triangle read), through
    /// [`Self::solve_symmetric_in_schur_basis`].
    pub fn solve_symmetric(
        &self,
        c: MatRef<'_, f64>,
        adjoint: bool,
    ) -> Result<Mat<f64>, ControlError> {
        let ct = self.to_schur_basis(c)?;
        let ym = self.solve_symmetric_in_schur_basis(ct.as_ref(), adjoint)?;
        let u = self.schur.u.as_ref();
        Ok(mm(mm(u, ym.as_ref()).as_ref(), u.transpose()))
    }

    /// Solve `Aᵀ X + X A = C` (continuous) or `Aᵀ X A − X = C` (discrete); with `adjoint`,
    /// `A X + X Aᵀ = C` or `A X Aᵀ − X = C`.
    pub fn solve(&self, c: MatRef<'_, f64>, adjoint: bool) -> Result<Mat<f64>, ControlError> {
        let ct = self.to_schur_basis(c)?;
        let ym = self.solve_in_schur_basis(ct.as_ref(), adjoint)?;
        let u = self.schur.u.as_ref();
        Ok(mm(mm(u, ym.as_ref()).as_ref(), u.transpose()))
    }
}

/// Solve the continuous Lyapunov equation `A X + X Aᵀ + Q = 0` (covariance form).
pub fn lyap(a: MatRef<'_, f64>, q: MatRef<'_, f64>) -> Result<Mat<f64>, ControlError> {
    check_shape("Q", q, a.nrows(), a.nrows())?;
    check_finite("Q", q)?;
    let op = LyapunovOperator::new(a, false)?;
    op.solve((-q.to_owned()).as_ref(), true)
}

/// Solve `Aᵀ X + X A + Q = 0` (the form met in Riccati refinement).
pub fn lyap_t(a: MatRef<'_, f64>, q: MatRef<'_, f64>) -> Result<Mat<f64>, ControlError> {
    check_shape("Q", q, a.nrows(), a.nrows())?;
    check_finite("Q", q)?;
    let op = LyapunovOperator::new(a, false)?;
    op.solve((-q.to_owned()).as_ref(), false)
}

/// Solve the discrete Lyapunov (Stein) equation `A X Aᵀ − X + Q = 0`.
pub fn dlyap(a: MatRef<'_, f64>, q: MatRef<'_, f64>) -> Result<Mat<f64>, ControlError> {
    check_shape("Q", q, a.nrows(), a.nrows())?;
    check_finite("Q", q)?;
    let op = LyapunovOperator::new(a, true)?;
    op.solve((-q.to_owned()).as_ref(), true)
}

/// Solve `Aᵀ X A − X + Q = 0`.
pub fn dlyap_t(a: MatRef<'_, f64>, q: MatRef<'_, f64>) -> Result<Mat<f64>, ControlError> {
    check_shape("Q", q, a.nrows(), a.nrows())?;
    check_finite("Q", q)?;
    let op = LyapunovOperator::new(a, true)?;
    op.solve((-q.to_owned()).as_ref(), false)
}

/// Solve the Sylvester equation `A X + X B = C` (A n×n, B m×m, C n×m).
pub fn sylvester(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
) -> Result<Mat<f64>, ControlError> {
    check_square("A", a)?;
    check_square("B", b)?;
    check_shape("C", c, a.nrows(), b.nrows())?;
    check_finite("A", a)?;
    check_finite("B", b)?;
    check_finite("C", c)?;
    let sa = RealSchur::new(a)?;
    let sb = RealSchur::new(b)?;
    let ct = mm(mm(sa.u.transpose(), c).as_ref(), sb.u.as_ref());
    let y = block_solve(
        Kind::Sylvester,
        &Dense::from_mat(sa.t.as_ref()),
        &sa.blocks,
        true,
        &Dense::from_mat(sb.t.as_ref()),
        &sb.blocks,
        true,
        &Dense::from_mat(ct.as_ref()),
    )?;
    Ok(mm(
        mm(sa.u.as_ref(), y.to_mat().as_ref()).as_ref(),
        sb.u.transpose(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Uniform in [−0.5, 0.5) (the shared generator halved: the same numbers as before).
    fn lcg(seed: &mut u64) -> f64 {
        0.5 * crate::control::test_lcg(seed)
    }

    fn rand_mat(n: usize, m: usize, seed: &mut u64) -> Mat<f64> {
        Mat::from_fn(n, m, |_, _| lcg(seed))
    }

    /// tolerance: residual ≤ c·n·ε·(‖A‖‖X‖·2 + ‖Q‖), c = 100 (Bartels–Stewart is backward stable
    /// up to a modest factor, Higham ASNA §16.2).
    fn tol(n: usize, scale: f64) -> f64 {
        100.0 * n as f64 * f64::EPSILON * scale
    }

    #[test]
    fn continuous_residuals() {
        let mut s = 7u64;
        for &n in &[1usize, 2, 3, 7, 20] {
            let a = rand_mat(n, n, &mut s) - Mat::<f64>::identity(n, n) * (n as f64);
            let q = rand_mat(n, n, &mut s);
            let x = lyap(a.as_ref(), q.as_ref()).unwrap();
            let res = &a * &x + &x * a.transpose() + &q;
            let sc = 2.0 * a.norm_l2() * x.norm_l2() + q.norm_l2();
            assert!(res.norm_l2() <= tol(n, sc), "n={n} res={}", res.norm_l2());
            let x = lyap_t(a.as_ref(), q.as_ref()).unwrap();
            let res = a.transpose() * &x + &x * &a + &q;
            assert!(res.norm_l2() <= tol(n, sc), "n={n} res={}", res.norm_l2());
        }
    }

    #[test]
    fn discrete_residuals() {
        let mut s = 11u64;
        for &n in &[1usize, 2, 3, 8, 20] {
            let a = rand_mat(n, n, &mut s) * (1.0 / (n as f64).sqrt());
            let q = rand_mat(n, n, &mut s);
            let x = dlyap(a.as_ref(), q.as_ref()).unwrap();
            let res = &a * &x * a.transpose() - &x + &q;
            let sc = (a.norm_l2().powi(2) + 1.0) * x.norm_l2() + q.norm_l2();
            assert!(res.norm_l2() <= tol(n, sc), "n={n} res={}", res.norm_l2());
            let x = dlyap_t(a.as_ref(), q.as_ref()).unwrap();
            let res = a.transpose() * &x * &a - &x + &q;
            assert!(res.norm_l2() <= tol(n, sc), "n={n} res={}", res.norm_l2());
        }
    }

    #[test]
    fn sylvester_residuals() {
        let mut s = 3u64;
        for &(n, m) in &[(1usize, 1usize), (3, 2), (5, 7), (12, 4)] {
            let a = rand_mat(n, n, &mut s) + Mat::<f64>::identity(n, n) * 3.0;
            let b = rand_mat(m, m, &mut s) + Mat::<f64>::identity(m, m) * 3.0;
            let c = rand_mat(n, m, &mut s);
            let x = sylvester(a.as_ref(), b.as_ref(), c.as_ref()).unwrap();
            let res = &a * &x + &x * &b - &c;
            let sc = (a.norm_l2() + b.norm_l2()) * x.norm_l2() + c.norm_l2();
            assert!(res.norm_l2() <= tol(n.max(m), sc));
        }
    }

    /// The symmetric solves against the residual of the equation they solve (both directions,
    /// continuous and discrete, closed loops with complex pairs and real eigenvalues), with the
    /// general solver's backward-error tolerance (the solution is unique, so a small residual
    /// is the right answer); the result is exactly symmetric.
    #[test]
    fn symmetric_solves_have_small_residuals() {
        let mut s = 5u64;
        for &n in &[1usize, 2, 3, 6, 17, 30] {
            for discrete in [false, true] {
                let a = if discrete {
                    rand_mat(n, n, &mut s) * (1.5 / (n as f64).sqrt())
                } else {
                    rand_mat(n, n, &mut s) * 4.0 - Mat::<f64>::identity(n, n) * 0.7
                };
                let op = LyapunovOperator::new(a.as_ref(), discrete).unwrap();
                let t = op.schur().t.clone();
                let c0 = rand_mat(n, n, &mut s);
                let c = &c0 + c0.transpose();
                for adjoint in [false, true] {
                    let y = op
                        .solve_symmetric_in_schur_basis(c.as_ref(), adjoint)
                        .unwrap();
                    let tt = t.transpose().to_owned();
                    let (l, r) = if adjoint { (&t, &tt) } else { (&tt, &t) };
                    let res = if discrete {
                        l * &y * r - &y - &c
                    } else {
                        l * &y + &y * r - &c
                    };
                    let sc =
                        (t.norm_l2().powi(2) + 2.0 * t.norm_l2() + 1.0) * y.norm_l2() + c.norm_l2();
                    assert!(
                        res.norm_l2() <= tol(n, sc),
                        "n={n} discrete={discrete} adjoint={adjoint} res={:e}",
                        res.norm_l2()
                    );
                    assert!((&y - y.transpose()).norm_max() == 0.0);
                }
            }
        }
    }

    #[test]
    fn non_finite_schur_input_is_an_error() {
        let mut m = Mat::<f64>::identity(3, 3);
        m[(1, 2)] = f64::INFINITY;
        assert!(matches!(
            RealSchur::new(m.as_ref()),
            Err(ControlError::NonFinite { row: 1, col: 2, .. })
        ));
    }

    /// The transposed solve from one factorisation solves Mᵀx = b as accurately as the plain
    /// solve solves Mx = b: residual within c·p·ε·‖M‖‖x‖ (complete pivoting, backward stable),
    /// on random systems of orders 2–4, some with a tiny leading entry so that pivoting moves
    /// both rows and columns.
    #[test]
    fn transposed_small_solve_has_small_residuals() {
        let mut seed = 21u64;
        for p in 2..=4usize {
            for trial in 0..200 {
                let mut m = [[0.0f64; 4]; 4];
                for row in m.iter_mut().take(p) {
                    for v in row.iter_mut().take(p) {
                        *v = lcg(&mut seed);
                    }
                }
                if trial % 3 == 0 {
                    m[0][0] *= 1e-9;
                }
                let b: [f64; 4] = std::array::from_fn(|i| if i < p { lcg(&mut seed) } else { 0.0 });
                let lu = SmallLu::factor(p, &m, 1e-300).expect("regular");
                let (mut x, mut xt) = (b, b);
                lu.solve(&mut x);
                lu.solve_transposed(&mut xt);
                let mnorm: f64 = m.iter().flatten().map(|v| v * v).sum::<f64>().sqrt();
                for (sol, transposed) in [(x, false), (xt, true)] {
                    let xn: f64 = sol[..p].iter().map(|v| v * v).sum::<f64>().sqrt();
                    let res: f64 = (0..p)
                        .map(|i| {
                            let mx: f64 = (0..p)
                                .map(|j| if transposed { m[j][i] } else { m[i][j] } * sol[j])
                                .sum();
                            (mx - b[i]).powi(2)
                        })
                        .sum::<f64>()
                        .sqrt();
                    assert!(
                        res <= 100.0 * p as f64 * f64::EPSILON * mnorm * xn,
                        "p={p} trial={trial} transposed={transposed} residual {res:e}"
                    );
                }
            }
        }
    }

    /// At scales where a pivot's reciprocal overflows (‖A‖ ≈ 1e-310, so the pivot test admits
    /// pivots below 1/f64::MAX), the solves divide instead: finite answers, as the general
    /// solve's, with real and with complex blocks (review: the reciprocals gave NaN).
    #[test]
    fn tiny_scales_give_finite_solutions() {
        let mut s = 31u64;
        for complex in [false, true] {
            let n = 4;
            let mut a = rand_mat(n, n, &mut s) - Mat::<f64>::identity(n, n) * 3.0;
            if !complex {
                for j in 0..n {
                    for i in j + 1..n {
                        a[(i, j)] = 0.0;
                    }
                }
            } else {
                a[(1, 0)] = 2.0;
                a[(0, 1)] = -2.0;
            }
            let a = a * 1e-310;
            let c = Mat::<f64>::identity(n, n) * 1e-300;
            let op = LyapunovOperator::new(a.as_ref(), false).unwrap();
            for adjoint in [false, true] {
                let y = op.solve_symmetric(c.as_ref(), adjoint).unwrap();
                let g = op.solve(c.as_ref(), adjoint).unwrap();
                // (entry by entry: faer's norm_max passes over NaN entries)
                let finite = |m: &Mat<f64>| (0..n).all(|j| (0..n).all(|i| m[(i, j)].is_finite()));
                assert!(
                    finite(&y) && finite(&g),
                    "complex={complex} adjoint={adjoint}: {y:?} {g:?}"
                );
            }
        }
    }

    #[test]
    fn singular_lyapunov_is_an_error() {
        // eigenvalues 1 and −1 sum to zero: A X + X Aᵀ is singular
        let a = Mat::from_fn(2, 2, |i, j| if i == j { [1.0, -1.0][i] } else { 0.0 });
        let q = Mat::<f64>::identity(2, 2);
        assert!(matches!(
            lyap(a.as_ref(), q.as_ref()),
            Err(ControlError::SingularEquation { .. })
        ));
    }
}
