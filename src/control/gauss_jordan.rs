//! Inverse of a small dense matrix by Gauss–Jordan elimination with partial pivoting, for the
//! matrix sign iteration of the Riccati solvers at the orders 2n of vehicle models (n ≤ 32).
//!
//! Method: the exchange (sweep) form of Gauss–Jordan elimination (Higham, *Accuracy and
//! Stability of Numerical Algorithms*, 2nd ed., §14.4). The table T starts as W, so that y = W x. Step k exchanges the
//! input x_k with the output y_p of the pivot row p, the largest |T[i, k]| among the rows not yet
//! exchanged (partial pivoting; the first such row on ties). Solving row p for x_k gives, with
//! π = T[p, k],
//!
//!   T[p, k] ← 1/π,   T[p, j] ← −T[p, j]/π,   T[i, k] ← T[i, k]/π,
//!   T[i, j] ← T[i, j] + T[i, k]·(−T[p, j]/π)      (i ≠ p, j ≠ k).
//!
//! After n steps row p_k of T expresses x_k in the outputs: x_k = Σ_j T[p_k, j]·y_{p_j}, so
//! W⁻¹[k, p_j] = T[p_k, j], and |det W| = Π |π_k|. No rows are moved: the permutation is only
//! a relabelling at the end. The result is symmetrised, (X + Xᵀ)/2, because W is.
//!
//! Cost 2n³ flops, twice an LDLᵀ inverse's, but every step is a rank-1 update of the whole
//! table, column by column, one fused multiply–add per entry: at order 34 it runs at about
//! twice the speed of the Bunch–Kaufman inverse (`symmetric_inverse.rs`, whose pivoting and
//! triangular solves are bound by overhead, not flops), measured 9.5 → 5.3 µs. The steps are
//! taken in pairs, each column loaded and stored once for both with the same operations in the
//! same order ([`sweep2`]: the same bits; the table's loads and stores halved, measured 5.9 →
//! 5.2 µs at order 34 on an AMD EPYC with AVX2), and the columns four at a time, so that the
//! two pivot columns' vectors, which do not fit the registers beside a column at order 34, are
//! loaded once per four columns (measured on a Zen 3 EPYC: 6.7 → 6.3 µs; the same bits). It
//! loses above order about 80, where the table
//! leaves the level-1 cache (measured: order 96, 151 µs against 128 µs).
//!
//! Accuracy: Gauss–Jordan elimination with partial pivoting is forward stable but not backward
//! stable in general (Higham, §14.4), so the tests below measure both residuals, ‖WX − I‖ and
//! ‖XW − I‖, against the normwise bound of a stable inverse and against faer's LBLᵀ inverse,
//! on indefinite matrices up to 10⁸ badly scaled.
//!
//! The table's columns are padded to a multiple of the vector width and the table starts on a
//! 64-byte boundary (with the allocator's 16-byte alignment, vector loads and stores split
//! across cache lines: measured 8.2 → 6.3 µs). Kernels: AVX2 (four lanes) through pulp's
//! runtime dispatch, or plain arrays (an AVX-512 kernel on eight lanes, kept until the twelfth
//! session, was the slower one on this machine's AMD EPYC, which runs 512-bit operations as two
//! halves: 6.6 against 5.9 µs single-stepped, 5.5 against 5.2 µs paired); each entry receives
//! the same correctly rounded operations in the same order in both (fused multiply–adds,
//! `f64::mul_add` in the portable build), so both give the same bits, and those of the single
//! steps above (tests).
#![allow(clippy::needless_range_loop)]

/// Largest order for which the sign iteration inverts by Gauss–Jordan (see the module docs;
/// the crossover measured between orders 80 and 96, and this order's table, 32 KiB, fits the
/// level-1 cache of any current x86-64 core).
pub(crate) const MAX_ORDER: usize = 64;

#[derive(Clone, Debug, Default)]
pub(crate) struct Workspace {
    /// the table, padded, with room to start it on a 64-byte boundary
    t: Vec<f64>,
    /// the pivot column with its pivot entry zeroed, then the mask of rows not yet exchanged
    c: Vec<f64>,
    /// the pivot rows p_k, then their inverse permutation
    rows: Vec<usize>,
}

/// W⁻¹ of the n×n matrix `w` (column-major; symmetric: the result is symmetrised) into `out`
/// (exactly symmetric), and log|det W|. `None` when a pivot is zero (W singular to working
/// precision) or an entry of the result is not finite.
pub(crate) fn inverse_logdet(
    w: &[f64],
    n: usize,
    ws: &mut Workspace,
    out: &mut [f64],
) -> Option<f64> {
    assert_eq!(w.len(), n * n, "gauss_jordan: w is not n×n");
    assert_eq!(out.len(), n * n, "gauss_jordan: out is not n×n");
    #[cfg(target_arch = "x86_64")]
    {
        if let Some(simd) = pulp::x86::V3::try_new() {
            return simd.vectorize(Dispatched {
                lanes: Avx2(simd),
                w,
                n,
                ws,
                out,
            });
        }
    }
    kernel(Portable, w, n, ws, out)
}

/// The kernel under pulp's dispatch: a named call forced inline (a closure is inlined into the
/// target-feature function only while the optimiser finds it small; see `symmetric_inverse`).
#[cfg(target_arch = "x86_64")]
struct Dispatched<'a, K> {
    lanes: K,
    w: &'a [f64],
    n: usize,
    ws: &'a mut Workspace,
    out: &'a mut [f64],
}

#[cfg(target_arch = "x86_64")]
impl<K: Lanes> pulp::NullaryFnOnce for Dispatched<'_, K> {
    type Output = Option<f64>;
    #[inline(always)]
    fn call(self) -> Option<f64> {
        kernel(self.lanes, self.w, self.n, self.ws, self.out)
    }
}

#[inline(always)]
fn kernel<K: Lanes>(
    lanes: K,
    w: &[f64],
    n: usize,
    ws: &mut Workspace,
    out: &mut [f64],
) -> Option<f64> {
    let np = n.div_ceil(K::W) * K::W;
    ws.t.clear();
    ws.t.resize(np * n + 8, 0.0);
    let off = ws.t.as_ptr().align_offset(64).min(8);
    let t = &mut ws.t[off..off + np * n];
    for j in 0..n {
        t[j * np..j * np + n].copy_from_slice(&w[j * n..(j + 1) * n]);
    }
    ws.c.clear();
    ws.c.resize(3 * np, 0.0);
    let (c1, rest) = ws.c.split_at_mut(np);
    let (c2, avail) = rest.split_at_mut(np);
    avail[..n].fill(1.0);
    ws.rows.clear();
    ws.rows.resize(2 * n, 0);
    let (piv_row, inv_row) = ws.rows.split_at_mut(n);
    let mut det = LogDet::default();
    // the steps in pairs (k, k + 1): column k + 1 takes step k, gives the second pivot, and
    // then every other column takes both steps while loaded once (see `sweep2`)
    let mut k = 0;
    while k < n {
        let p = pivot(lanes, &t[k * np..(k + 1) * np], avail, n, c1)?;
        let pv = t[p + k * np];
        avail[p] = 0.0;
        piv_row[k] = p;
        inv_row[p] = k;
        det.push(pv);
        let r1 = 1.0 / pv;
        c1[p] = 0.0;
        if k + 1 == n {
            // a last single step: T[·, j] += g·c with g = −T[p, j]/π, then T[p, j] = g
            for (j, cj) in t.chunks_exact_mut(np).enumerate() {
                if j != k {
                    axpy_step(lanes, cj, p, r1, lanes.cast(c1));
                }
            }
            finish_column(lanes, &mut t[k * np..(k + 1) * np], p, r1, c1);
            break;
        }
        // step k on column k + 1 alone, then its pivot
        axpy_step(
            lanes,
            &mut t[(k + 1) * np..(k + 2) * np],
            p,
            r1,
            lanes.cast(c1),
        );
        let q = pivot(lanes, &t[(k + 1) * np..(k + 2) * np], avail, n, c2)?;
        let qv = t[q + (k + 1) * np];
        avail[q] = 0.0;
        piv_row[k + 1] = q;
        inv_row[q] = k + 1;
        det.push(qv);
        let r2 = 1.0 / qv;
        c2[q] = 0.0;
        // column k: step k's result c₁/π₁ (T[p, k] = 1/π₁), then step k + 1 on it
        let ck = &mut t[k * np..(k + 1) * np];
        finish_column(lanes, ck, p, r1, c1);
        axpy_step(lanes, ck, q, r2, lanes.cast(c2));
        let pair = Pair {
            k,
            p,
            q,
            r1,
            r2,
            c1q: c1[q],
            c2p: c2[p],
        };
        let (v1, v2) = (lanes.cast(c1), lanes.cast(c2));
        match v1.len() {
            1 => sweep2::<K, 1>(lanes, t, np, &pair, v1, v2),
            2 => sweep2::<K, 2>(lanes, t, np, &pair, v1, v2),
            3 => sweep2::<K, 3>(lanes, t, np, &pair, v1, v2),
            4 => sweep2::<K, 4>(lanes, t, np, &pair, v1, v2),
            5 => sweep2::<K, 5>(lanes, t, np, &pair, v1, v2),
            6 => sweep2::<K, 6>(lanes, t, np, &pair, v1, v2),
            7 => sweep2::<K, 7>(lanes, t, np, &pair, v1, v2),
            8 => sweep2::<K, 8>(lanes, t, np, &pair, v1, v2),
            9 => sweep2::<K, 9>(lanes, t, np, &pair, v1, v2),
            10 => sweep2::<K, 10>(lanes, t, np, &pair, v1, v2),
            11 => sweep2::<K, 11>(lanes, t, np, &pair, v1, v2),
            12 => sweep2::<K, 12>(lanes, t, np, &pair, v1, v2),
            13 => sweep2::<K, 13>(lanes, t, np, &pair, v1, v2),
            14 => sweep2::<K, 14>(lanes, t, np, &pair, v1, v2),
            15 => sweep2::<K, 15>(lanes, t, np, &pair, v1, v2),
            16 => sweep2::<K, 16>(lanes, t, np, &pair, v1, v2),
            _ => sweep2_any(lanes, t, np, &pair, v1, v2),
        }
        finish_column(lanes, &mut t[(k + 1) * np..(k + 2) * np], q, r2, c2);
        k += 2;
    }
    // W⁻¹[r, s] = T[p(r), q(s)] with q = p⁻¹: column s gathered from column q(s) of T, then
    // symmetrised, (X + Xᵀ)/2 (the diagonal too, as (x + x)/2)
    for (s, o) in out.chunks_exact_mut(n).enumerate() {
        let ts = &t[inv_row[s] * np..(inv_row[s] + 1) * np];
        for (o, &pr) in o.iter_mut().zip(piv_row.iter()) {
            *o = ts[pr];
        }
    }
    symmetrise(lanes, out, n);
    // (vectorised: `all` with its exit branch per entry cost 0.4 µs at order 34)
    if super::error::all_finite_slice(out) {
        Some(det.value())
    } else {
        None
    }
}

/// X ← (X + Xᵀ)/2 for the n×n column-major `x`, entry by entry 0.5·(X[r, s] + X[s, r]) (the
/// diagonal as 0.5·(x + x)): 4×4 blocks against their transposes in vector registers, the
/// last n mod 4 rows and columns entry by entry (the same operations in both; the same bits
/// as the entry-wise pass, NaN payloads aside, which the caller discards). It replaced one
/// entry-wise pass over the triangle that read the table through both permutations, with
/// two scattered stores per pair: order-34 inverse 6.05 → 5.93 µs on a Zen 3 EPYC.
#[inline(always)]
fn symmetrise<K: Lanes>(lanes: K, x: &mut [f64], n: usize) {
    let nb = n / 4;
    let load = |x: &[f64], i: usize, j: usize| -> [K::V; 4] {
        std::array::from_fn(|c| lanes.cast(&x[i + (j + c) * n..i + (j + c) * n + 4])[0])
    };
    let store = |x: &mut [f64], i: usize, j: usize, v: [K::V; 4]| {
        for (c, v) in v.into_iter().enumerate() {
            lanes.cast_mut(&mut x[i + (j + c) * n..i + (j + c) * n + 4])[0] = v;
        }
    };
    for jb in 0..nb {
        for ib in jb..nb {
            let (i, j) = (4 * ib, 4 * jb);
            let a = load(x, i, j);
            let bt = lanes.transpose4(load(x, j, i));
            let l: [K::V; 4] = std::array::from_fn(|c| lanes.half_sum(a[c], bt[c]));
            store(x, i, j, l);
            if ib != jb {
                store(x, j, i, lanes.transpose4(l));
            }
        }
    }
    for s in 0..n {
        for r in (4 * nb).max(s)..n {
            let (lo, up) = (r + s * n, s + r * n);
            let v = 0.5 * (x[lo] + x[up]);
            x[lo] = v;
            x[up] = v;
        }
    }
}

/// The first row attaining the largest |T[i, k]|·avail[i] of the column `col` (avail = 1 for
/// the rows not yet exchanged, 0 for the others and the padding), with `col` copied to `copy`
/// on the way (a separate copy was a `memcpy` call per step); `None` when that is zero or not
/// finite.
#[inline(always)]
fn pivot<K: Lanes>(
    lanes: K,
    col: &[f64],
    avail: &[f64],
    n: usize,
    copy: &mut [f64],
) -> Option<usize> {
    let mut mx = lanes.splat(0.0);
    for ((&v, &a), d) in lanes
        .cast(col)
        .iter()
        .zip(lanes.cast(avail))
        .zip(lanes.cast_mut(copy))
    {
        mx = lanes.max(mx, lanes.abs_mul(v, a));
        *d = v;
    }
    let best = lanes.reduce_max(mx);
    if !(best > 0.0 && best.is_finite()) {
        return None;
    }
    (0..n).find(|&i| col[i].abs() * avail[i] == best)
}

/// log|det W| = Σ log|π_k|, kept as m·2^e with m in [1, 2) (exact: the pivots' significands
/// multiplied, rounded once per step) and one logarithm at the end (34 `ln` calls were 5 % of
/// the inverse); subnormal pivots apart.
struct LogDet {
    m: f64,
    e: i64,
    subnormal: f64,
}

impl Default for LogDet {
    fn default() -> Self {
        Self {
            m: 1.0,
            e: 0,
            subnormal: 0.0,
        }
    }
}

impl LogDet {
    #[inline(always)]
    fn push(&mut self, pv: f64) {
        let bits = pv.abs().to_bits();
        let biased = (bits >> 52) as i64;
        if biased == 0 {
            self.subnormal += pv.abs().ln();
        } else {
            self.m *= f64::from_bits((bits & ((1u64 << 52) - 1)) | (1023u64 << 52));
            self.e += biased - 1023;
            if self.m >= 2.0 {
                self.m *= 0.5;
                self.e += 1;
            }
        }
    }

    fn value(&self) -> f64 {
        self.m.ln() + self.e as f64 * std::f64::consts::LN_2 + self.subnormal
    }
}

/// One step on one column `cj` ≠ k: cj += g·c with g = −cj[p]/π (`rinv` = 1/π; c[p] = 0), then
/// cj[p] = g.
#[inline(always)]
fn axpy_step<K: Lanes>(lanes: K, cj: &mut [f64], p: usize, rinv: f64, cv: &[K::V]) {
    let g = -cj[p] * rinv;
    let gv = lanes.splat(g);
    for (v, &c) in lanes.cast_mut(cj).iter_mut().zip(cv) {
        *v = lanes.mul_add(gv, c, *v);
    }
    cj[p] = g;
}

/// The pivot column's own result: T[·, k] = c/π, T[p, k] = 1/π.
#[inline(always)]
fn finish_column<K: Lanes>(lanes: K, ck: &mut [f64], p: usize, rinv: f64, c: &[f64]) {
    let rv = lanes.splat(rinv);
    for (v, &cc) in lanes.cast_mut(ck).iter_mut().zip(lanes.cast(c)) {
        *v = lanes.mul(cc, rv);
    }
    ck[p] = rinv;
}

/// Steps k and k + 1: pivot rows p and q, reciprocal pivots r1 and r2, and the entries
/// c₁[q] and c₂[p] of their columns (c₁ = T[·, k] before step k, c₂ = T[·, k + 1] after it,
/// each with its pivot entry zeroed).
struct Pair {
    k: usize,
    p: usize,
    q: usize,
    r1: f64,
    r2: f64,
    c1q: f64,
    c2p: f64,
}

/// Steps k and k + 1 on every column j ∉ {k, k + 1}, each column loaded and stored once, four
/// columns at a time against each pair of the pivot columns' vectors (NB of each = padded
/// order / lanes, at most 16: order 64 on four lanes; a last group of fewer columns one by
/// one). Every entry receives the single steps' operations in their order, so the
/// bits are those of two single steps: step k gives g₁ = −T[p, j]/π₁, T[q, j] ← T[q, j] +
/// g₁·c₁[q] (the scalar `y`, one fused multiply–add as in the vector lane) and T[p, j] ← g₁;
/// step k + 1 gives g₂ = −y/π₂, T[p, j] ← g₁ + g₂·c₂[p] and T[q, j] ← g₂. The vector lanes
/// p and q receive other values and are overwritten with these two (halving the table's loads
/// and stores per step: measured at order 34 on AVX2, 5.9 → 5.2 µs).
#[inline(always)]
fn sweep2<K: Lanes, const NB: usize>(
    lanes: K,
    t: &mut [f64],
    np: usize,
    s: &Pair,
    c1: &[K::V],
    c2: &[K::V],
) {
    let c1: &[K::V; NB] = c1.try_into().expect("NB vectors");
    let c2: &[K::V; NB] = c2.try_into().expect("NB vectors");
    let cols = t
        .chunks_exact_mut(np)
        .enumerate()
        .filter(|(j, _)| *j != s.k && *j != s.k + 1)
        .map(|(_, c)| c);
    // four columns at a time: the pivot columns' vectors are loaded once per four columns
    // (NB = 9 at order 34: the 2·NB of them do not fit the 16 vector registers beside a
    // column, and were reloaded from the stack for every column)
    super::in_fours(
        cols,
        |cj| {
            let g: [(f64, f64, f64); 4] = std::array::from_fn(|q| pair_scalars(s, cj[q]));
            let g1v: [K::V; 4] = std::array::from_fn(|q| lanes.splat(g[q].0));
            let g2v: [K::V; 4] = std::array::from_fn(|q| lanes.splat(g[q].1));
            for b in 0..NB {
                let (u1, u2) = (c1[b], c2[b]);
                for q in 0..4 {
                    let v = &mut lanes.cast_mut(cj[q])[b];
                    *v = lanes.mul_add(g2v[q], u2, lanes.mul_add(g1v[q], u1, *v));
                }
            }
            for q in 0..4 {
                cj[q][s.p] = g[q].2;
                cj[q][s.q] = g[q].1;
            }
        },
        |cj| {
            let (g1, g2, tp) = pair_scalars(s, cj);
            let (g1v, g2v) = (lanes.splat(g1), lanes.splat(g2));
            let vs = lanes.cast_mut(cj);
            for b in 0..NB {
                vs[b] = lanes.mul_add(g2v, c2[b], lanes.mul_add(g1v, c1[b], vs[b]));
            }
            cj[s.p] = tp;
            cj[s.q] = g2;
        },
    );
}

/// The scalars of steps k and k + 1 on one column (see [`sweep2`]): g₁, g₂ and the new T[p, j].
#[inline(always)]
fn pair_scalars(s: &Pair, cj: &[f64]) -> (f64, f64, f64) {
    let g1 = -cj[s.p] * s.r1;
    let g2 = -g1.mul_add(s.c1q, cj[s.q]) * s.r2;
    (g1, g2, g2.mul_add(s.c2p, g1))
}

/// [`sweep2`] for any number of vectors per column (orders above 64 on four lanes; the sign
/// iteration uses the inverse only up to [`MAX_ORDER`], but the kernel is correct at any
/// order, and the same operations give the same bits).
#[inline(always)]
fn sweep2_any<K: Lanes>(lanes: K, t: &mut [f64], np: usize, s: &Pair, c1: &[K::V], c2: &[K::V]) {
    for (j, cj) in t.chunks_exact_mut(np).enumerate() {
        if j == s.k || j == s.k + 1 {
            continue;
        }
        let g1 = -cj[s.p] * s.r1;
        let g2 = -g1.mul_add(s.c1q, cj[s.q]) * s.r2;
        let tp = g2.mul_add(s.c2p, g1);
        let (g1v, g2v) = (lanes.splat(g1), lanes.splat(g2));
        for ((v, &a), &b) in lanes.cast_mut(cj).iter_mut().zip(c1).zip(c2) {
            *v = lanes.mul_add(g2v, b, lanes.mul_add(g1v, a, *v));
        }
        cj[s.p] = tp;
        cj[s.q] = g2;
    }
}

/// The vector operations of the kernel, on `W` lanes.
trait Lanes: Copy {
    type V: Copy;
    const W: usize;
    fn splat(self, x: f64) -> Self::V;
    fn mul(self, a: Self::V, b: Self::V) -> Self::V;
    /// a·b + c with one rounding
    fn mul_add(self, a: Self::V, b: Self::V, c: Self::V) -> Self::V;
    /// lane-wise maximum (of non-negative, non-NaN operands here)
    fn max(self, a: Self::V, b: Self::V) -> Self::V;
    /// |a|·b
    fn abs_mul(self, a: Self::V, b: Self::V) -> Self::V;
    fn reduce_max(self, a: Self::V) -> f64;
    /// 0.5·(a + b)
    fn half_sum(self, a: Self::V, b: Self::V) -> Self::V;
    /// the transpose of the 4×4 block whose columns are `m` (four lanes only)
    fn transpose4(self, m: [Self::V; 4]) -> [Self::V; 4];
    /// a slice whose length is a multiple of `W` as vectors
    fn cast(self, s: &[f64]) -> &[Self::V];
    fn cast_mut(self, s: &mut [f64]) -> &mut [Self::V];
}

#[derive(Clone, Copy)]
struct Portable;

impl Lanes for Portable {
    type V = [f64; 4];
    const W: usize = 4;
    #[inline(always)]
    fn splat(self, x: f64) -> [f64; 4] {
        [x; 4]
    }
    #[inline(always)]
    fn mul(self, a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
        std::array::from_fn(|q| a[q] * b[q])
    }
    #[inline(always)]
    fn mul_add(self, a: [f64; 4], b: [f64; 4], c: [f64; 4]) -> [f64; 4] {
        std::array::from_fn(|q| a[q].mul_add(b[q], c[q]))
    }
    #[inline(always)]
    fn max(self, a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
        std::array::from_fn(|q| a[q].max(b[q]))
    }
    #[inline(always)]
    fn abs_mul(self, a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
        std::array::from_fn(|q| a[q].abs() * b[q])
    }
    #[inline(always)]
    fn reduce_max(self, a: [f64; 4]) -> f64 {
        a.into_iter().fold(0.0, f64::max)
    }
    #[inline(always)]
    fn half_sum(self, a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
        std::array::from_fn(|q| 0.5 * (a[q] + b[q]))
    }
    #[inline(always)]
    fn transpose4(self, m: [[f64; 4]; 4]) -> [[f64; 4]; 4] {
        std::array::from_fn(|c| std::array::from_fn(|r| m[r][c]))
    }
    #[inline(always)]
    fn cast(self, s: &[f64]) -> &[[f64; 4]] {
        s.as_chunks::<4>().0
    }
    #[inline(always)]
    fn cast_mut(self, s: &mut [f64]) -> &mut [[f64; 4]] {
        s.as_chunks_mut::<4>().0
    }
}

/// The pulp implementation of [`Lanes`] for one instruction set (`$simd`) and vector (`$v`).
#[cfg(target_arch = "x86_64")]
macro_rules! pulp_lanes {
    ($name:ident, $simd:ty, $v:ty, $w:literal) => {
        #[derive(Clone, Copy)]
        struct $name($simd);

        impl Lanes for $name {
            type V = $v;
            const W: usize = $w;
            #[inline(always)]
            fn splat(self, x: f64) -> $v {
                pulp::Simd::splat_f64s(self.0, x)
            }
            #[inline(always)]
            fn mul(self, a: $v, b: $v) -> $v {
                pulp::Simd::mul_f64s(self.0, a, b)
            }
            #[inline(always)]
            fn mul_add(self, a: $v, b: $v, c: $v) -> $v {
                pulp::Simd::mul_add_f64s(self.0, a, b, c)
            }
            #[inline(always)]
            fn max(self, a: $v, b: $v) -> $v {
                pulp::Simd::max_f64s(self.0, a, b)
            }
            #[inline(always)]
            fn abs_mul(self, a: $v, b: $v) -> $v {
                pulp::Simd::mul_f64s(self.0, pulp::Simd::abs_f64s(self.0, a), b)
            }
            #[inline(always)]
            fn reduce_max(self, a: $v) -> f64 {
                pulp::Simd::reduce_max_f64s(self.0, a)
            }
            #[inline(always)]
            fn half_sum(self, a: $v, b: $v) -> $v {
                let s = self.0;
                pulp::Simd::mul_f64s(
                    s,
                    pulp::Simd::splat_f64s(s, 0.5),
                    pulp::Simd::add_f64s(s, a, b),
                )
            }
            #[inline(always)]
            fn transpose4(self, m: [$v; 4]) -> [$v; 4] {
                let avx = self.0.avx;
                let m: [core::arch::x86_64::__m256d; 4] = m.map(pulp::cast);
                let t0 = avx._mm256_unpacklo_pd(m[0], m[1]);
                let t1 = avx._mm256_unpackhi_pd(m[0], m[1]);
                let t2 = avx._mm256_unpacklo_pd(m[2], m[3]);
                let t3 = avx._mm256_unpackhi_pd(m[2], m[3]);
                [
                    avx._mm256_permute2f128_pd::<0x20>(t0, t2),
                    avx._mm256_permute2f128_pd::<0x20>(t1, t3),
                    avx._mm256_permute2f128_pd::<0x31>(t0, t2),
                    avx._mm256_permute2f128_pd::<0x31>(t1, t3),
                ]
                .map(pulp::cast)
            }
            #[inline(always)]
            fn cast(self, s: &[f64]) -> &[$v] {
                <$simd as pulp::Simd>::as_simd_f64s(s).0
            }
            #[inline(always)]
            fn cast_mut(self, s: &mut [f64]) -> &mut [$v] {
                <$simd as pulp::Simd>::as_mut_simd_f64s(s).0
            }
        }
    };
}

#[cfg(target_arch = "x86_64")]
pulp_lanes!(Avx2, pulp::x86::V3, pulp::f64x4, 4);

#[cfg(test)]
mod tests {
    use super::*;
    use faer::linalg::solvers::DenseSolveCore;
    use faer::{Mat, Side};

    use crate::control::{test_as_mat as as_mat, test_random_sym as random_sym};

    /// ‖WX − I‖_F and ‖XW − I‖_F
    fn residuals(w: &[f64], x: &Mat<f64>, n: usize) -> (f64, f64) {
        let (w, id) = (as_mat(w, n), Mat::<f64>::identity(n, n));
        ((&w * x - &id).norm_l2(), (x * &w - &id).norm_l2())
    }

    /// Against faer's LBLᵀ inverse (an independent implementation and another pivoting), on
    /// random indefinite matrices up to 10⁸ badly scaled, with and without a zero diagonal: both
    /// residuals ‖WX − I‖_F and ‖XW − I‖_F are within the normwise bound 10·n·ε·‖W‖_F‖X‖_F of a
    /// stable inverse and within 2× faer's at the median; log|det W| agrees with faer's LU to
    /// the first-order effect of both backward errors (see `symmetric_inverse`'s test).
    #[test]
    fn inverses_are_as_accurate_as_faers() {
        let mut ws = Workspace::default();
        let mut worst_median: f64 = 0.0;
        for n in [1usize, 2, 3, 7, 34, 64, 100] {
            for spread in [0.0, 2.0, 4.0] {
                for zero_diag in [false, true] {
                    let mut ratios = Vec::new();
                    for seed in 0..40u64 {
                        let w = random_sym(n, seed + 1, spread, zero_diag && n > 1);
                        let mut out = vec![0.0; n * n];
                        let logdet = inverse_logdet(&w, n, &mut ws, &mut out).expect("regular");
                        let x = as_mat(&out, n);
                        assert_eq!((&x - x.transpose()).norm_max(), 0.0);
                        let wm = as_mat(&w, n);
                        let (r, l) = residuals(&w, &x, n);
                        let bound = 10.0 * n as f64 * f64::EPSILON * wm.norm_l2() * x.norm_l2();
                        assert!(
                            r.max(l) <= bound,
                            "n={n} spread={spread} residuals {r:e} {l:e} > {bound:e}"
                        );
                        let fi = wm.lblt(Side::Lower).inverse();
                        let fi = Mat::from_fn(n, n, |i, j| 0.5 * (fi[(i, j)] + fi[(j, i)]));
                        let (fr, fl) = residuals(&w, &fi, n);
                        ratios.push(r.max(l) / fr.max(fl).max(f64::MIN_POSITIVE));
                        let ld_tol =
                            2.0 * (n * n) as f64 * 10.0 * f64::EPSILON * wm.norm_l2() * x.norm_l2();
                        let lu = wm.partial_piv_lu();
                        let u = lu.U();
                        let ld: f64 = (0..n).map(|i| u[(i, i)].abs().ln()).sum();
                        assert!(
                            (logdet - ld).abs() <= ld_tol,
                            "n={n} log|det| {logdet} vs {ld}"
                        );
                    }
                    ratios.sort_by(f64::total_cmp);
                    let med = ratios[ratios.len() / 2];
                    worst_median = worst_median.max(med);
                    assert!(
                        med <= 2.0,
                        "n={n} spread={spread} median ratio to faer {med}"
                    );
                }
            }
        }
        eprintln!("worst median residual ratio to faer: {worst_median:.2}");
    }

    #[test]
    fn singular_and_non_finite_matrices_are_refused() {
        let mut ws = Workspace::default();
        let n = 4;
        let mut out = vec![0.0; n * n];
        assert!(inverse_logdet(&vec![0.0; n * n], n, &mut ws, &mut out).is_none());
        // rank 1: u uᵀ (the second pivot is an exact zero)
        let u = [1.0, 2.0, -1.0, 0.5];
        let w: Vec<f64> = (0..n * n).map(|k| u[k % n] * u[k / n]).collect();
        assert!(inverse_logdet(&w, n, &mut ws, &mut out).is_none());
        let mut w = random_sym(n, 3, 0.0, false);
        w[5] = f64::NAN;
        assert!(inverse_logdet(&w, n, &mut ws, &mut out).is_none());
        w[5] = f64::INFINITY;
        assert!(inverse_logdet(&w, n, &mut ws, &mut out).is_none());
    }

    /// log|det| through the significand product is that of the pivots' logarithms, also when
    /// the determinant itself would overflow or underflow (entries 1e±200: det ~ 1e±6800).
    #[test]
    fn log_determinant_survives_extreme_scales() {
        let mut ws = Workspace::default();
        for scale in [1e-200, 1e200] {
            let n = 34;
            let w: Vec<f64> = random_sym(n, 11, 0.5, false)
                .iter()
                .map(|v| v * scale)
                .collect();
            let mut out = vec![0.0; n * n];
            let logdet = inverse_logdet(&w, n, &mut ws, &mut out).expect("regular");
            let unit: Vec<f64> = w.iter().map(|v| v / scale).collect();
            let l1 = inverse_logdet(&unit, n, &mut ws, &mut out).expect("regular");
            let want = l1 + n as f64 * scale.ln();
            assert!(
                (logdet - want).abs() <= 1e-12 * want.abs(),
                "{logdet} vs {want}"
            );
        }
    }

    /// The AVX2 kernel, where this machine has it, gives the portable kernel's bits (the same
    /// operations per entry, on vectors; the orders cover odd and even step counts, one and
    /// several vectors per column, and the any-width sweep above order 64).
    #[test]
    fn all_kernels_agree_bit_for_bit() {
        for (n, spread) in [
            (5usize, 0.0),
            (17, 0.0),
            (34, 3.0),
            (50, 1.0),
            (64, 2.0),
            (65, 1.0),
            (100, 1.0),
            (140, 0.5),
        ] {
            let w = random_sym(n, 5, spread, false);
            let mut ws = Workspace::default();
            let mut want = vec![0.0; n * n];
            let lw = kernel(Portable, &w, n, &mut ws, &mut want);
            let mut runs = Vec::new();
            #[cfg(target_arch = "x86_64")]
            {
                if let Some(simd) = pulp::x86::V3::try_new() {
                    let mut o = vec![0.0; n * n];
                    let l = simd.vectorize(Dispatched {
                        lanes: Avx2(simd),
                        w: &w,
                        n,
                        ws: &mut ws,
                        out: &mut o,
                    });
                    runs.push(("avx2", l, o));
                }
            }
            for (name, l, o) in runs {
                assert_eq!(l, lw, "{name} n={n}");
                assert_eq!(o, want, "{name} n={n}");
            }
        }
    }
    /// The paired steps give the bits of the single steps of the module docs, taken one at a
    /// time on an unpadded table (this reference), at every order 1–70 (odd orders end on a
    /// single step) on matrices graded by up to 10³.
    #[test]
    fn paired_steps_give_the_single_steps_bits() {
        fn reference(w: &[f64], n: usize) -> Option<Vec<f64>> {
            let mut t = w.to_vec();
            let mut avail = vec![true; n];
            let (mut piv, mut inv) = (vec![0; n], vec![0; n]);
            for k in 0..n {
                let best = (0..n)
                    .filter(|&i| avail[i])
                    .map(|i| t[i + k * n].abs())
                    .fold(0.0, f64::max);
                let p = (0..n).find(|&i| avail[i] && t[i + k * n].abs() == best)?;
                let rinv = 1.0 / t[p + k * n];
                (avail[p], piv[k], inv[p]) = (false, p, k);
                let c: Vec<f64> = (0..n)
                    .map(|i| if i == p { 0.0 } else { t[i + k * n] })
                    .collect();
                for j in (0..n).filter(|&j| j != k) {
                    let g = -t[p + j * n] * rinv;
                    for i in 0..n {
                        t[i + j * n] = g.mul_add(c[i], t[i + j * n]);
                    }
                    t[p + j * n] = g;
                }
                for i in 0..n {
                    t[i + k * n] = c[i] * rinv;
                }
                t[p + k * n] = rinv;
            }
            let mut out = vec![0.0; n * n];
            for s in 0..n {
                for r in 0..n {
                    out[r + s * n] = 0.5 * (t[piv[r] + inv[s] * n] + t[piv[s] + inv[r] * n]);
                }
            }
            Some(out)
        }
        let mut ws = Workspace::default();
        for n in 1..=70usize {
            for seed in 1..4u64 {
                let w = random_sym(n, seed, 3.0, false);
                let want = reference(&w, n).expect("regular");
                let mut out = vec![0.0; n * n];
                inverse_logdet(&w, n, &mut ws, &mut out).expect("regular");
                let bits = crate::control::test_bits;
                assert_eq!(bits(&out), bits(&want), "n={n} seed={seed}");
            }
        }
    }
}
