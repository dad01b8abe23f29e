//! Householder reflections, a dot product and a sum of squares for the small dense kernels (the Schur form, the
//! Lyapunov block solves, the least-squares extraction of the Riccati solution from the matrix
//! sign), and the small-order least-squares solve by Householder QR (LAPACK's DGEQR2, DORM2R and DTRTRS; Golub & Van Loan, *Matrix
//! Computations*, 4th ed., §5.2 and §5.3.3).
#![allow(clippy::needless_range_loop)]

/// Householder vector of x = (alpha, x[1..]) as LAPACK's DLARFG: (I − τvvᵀ)x = βe₁ with v₀ = 1;
/// v[1..] overwrites x[1..]; returns (β, τ) (τ = 0 when x[1..] = 0: no reflection). As DLARFG,
/// when |β| < safmin/ε the vector is scaled up (by 1/(safmin/ε), at most 20 times) before the
/// reflector is formed, so 1/(α − β) cannot overflow (review: subdiagonal entries of a
/// skew-symmetric matrix, shrinking 33 decades per Francis sweep, reached the subnormal range
/// and turned the iteration's entries into NaN).
#[inline(always)]
pub(crate) fn reflector(alpha: f64, x: &mut [f64]) -> (f64, f64) {
    let xnorm = norm2(x);
    if xnorm == 0.0 {
        return (alpha, 0.0);
    }
    let mut alpha = alpha;
    let mut beta = -pythag(alpha, xnorm).copysign(alpha);
    // LAPACK's DLAMCH('S')/DLAMCH('E'), with DLAMCH's ε = 2⁻⁵³
    let safmin = f64::MIN_POSITIVE / (0.5 * f64::EPSILON);
    let mut knt = 0;
    if beta.abs() < safmin {
        let rsafmn = 1.0 / safmin;
        loop {
            knt += 1;
            for v in x.iter_mut() {
                *v *= rsafmn;
            }
            beta *= rsafmn;
            alpha *= rsafmn;
            if beta.abs() >= safmin || knt >= 20 {
                break;
            }
        }
        beta = -pythag(alpha, norm2(x)).copysign(alpha);
    }
    let tau = (beta - alpha) / beta;
    let s = 1.0 / (alpha - beta);
    for v in x.iter_mut() {
        *v *= s;
    }
    for _ in 0..knt {
        beta *= safmin;
    }
    (beta, tau)
}

/// [`reflector`] for a short x[1..] (the Francis sweep's bulges: one or two entries) with one
/// square root: β = −sign(α)·√(α² + ‖x‖²) where that sum can neither overflow nor lose
/// accuracy to underflow (the two-step √(α² + (√‖x‖²)²) of DLARFG's DLAPY2 otherwise: the
/// bulge chase is one chain of dependent reflectors, and its square roots and divisions were
/// most of its latency; measured at n = 17: Schur form 27.0 → 25.1 µs); the same reflector up
/// to rounding.
#[inline(always)]
pub(crate) fn reflector_short(alpha: f64, x: &mut [f64]) -> (f64, f64) {
    let ss: f64 = x.iter().map(|v| v * v).sum();
    let t = alpha * alpha + ss;
    if ss == 0.0 || !(t.is_finite() && t >= f64::MIN_POSITIVE / f64::EPSILON) {
        return reflector(alpha, x);
    }
    let beta = -t.sqrt().copysign(alpha);
    let tau = (beta - alpha) / beta;
    let s = 1.0 / (alpha - beta);
    for v in x.iter_mut() {
        *v *= s;
    }
    (beta, tau)
}

/// √(x² + y²) without the cost of libm's `hypot` (a sixth of the whole Schur form's time at
/// n = 17, measured) where neither square can overflow or underflow: then the plain formula's
/// error is below 2 ulp; elsewhere `hypot`.
#[inline(always)]
pub(crate) fn pythag(x: f64, y: f64) -> f64 {
    const LO: f64 = 1e-150;
    const HI: f64 = 1e150;
    let (ax, ay) = (x.abs(), y.abs());
    let (big, small) = (ax.max(ay), ax.min(ay));
    if big < HI && (small > LO || small == 0.0) && (big > LO || big == 0.0) {
        (x * x + y * y).sqrt()
    } else {
        x.hypot(y)
    }
}

/// Euclidean norm: the plain sum of squares where it can neither overflow nor lose accuracy
/// to underflow, else scaled by the largest entry (as DNRM2 guards against both).
#[inline(always)]
pub(crate) fn norm2(x: &[f64]) -> f64 {
    let ss: f64 = x.iter().map(|v| v * v).sum();
    if ss.is_finite() && ss >= f64::MIN_POSITIVE / f64::EPSILON {
        return ss.sqrt();
    }
    let scale = x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if scale == 0.0 || !scale.is_finite() {
        return scale;
    }
    let ss: f64 = x.iter().map(|v| (v / scale) * (v / scale)).sum();
    scale * ss.sqrt()
}

/// Overwrite the first n rows of `b` (m×k, column-major) with the least-squares solution X of
/// min ‖A X − B‖_F for the m×n `a` (column-major, m ≥ n; overwritten by its QR factors):
/// Householder QR A = QR, then R X = (QᵀB)[..n]. A zero pivot of R gives non-finite entries,
/// which the caller tests for.
pub(crate) fn least_squares(a: &mut [f64], m: usize, n: usize, b: &mut [f64], k: usize) {
    #[cfg(target_arch = "x86_64")]
    if let Some(simd) = pulp::x86::V3::try_new() {
        return simd.vectorize(Dispatched {
            simd,
            a,
            m,
            n,
            b,
            k,
        });
    }
    least_squares_with(Plain, a, m, n, b, k)
}

/// [`least_squares`] under pulp's AVX2 dispatch (a named call forced inline, see
/// `symmetric_inverse`).
#[cfg(target_arch = "x86_64")]
struct Dispatched<'a> {
    simd: pulp::x86::V3,
    a: &'a mut [f64],
    m: usize,
    n: usize,
    b: &'a mut [f64],
    k: usize,
}

#[cfg(target_arch = "x86_64")]
impl pulp::NullaryFnOnce for Dispatched<'_> {
    type Output = ();
    #[inline(always)]
    fn call(self) {
        least_squares_with(Avx2(self.simd), self.a, self.m, self.n, self.b, self.k)
    }
}

#[inline(always)]
fn least_squares_with<R: Reflect>(
    ops: R,
    a: &mut [f64],
    m: usize,
    n: usize,
    b: &mut [f64],
    k: usize,
) {
    assert!(
        m >= n && a.len() == m * n && b.len() == m * k,
        "least_squares: shapes"
    );
    let mut taus = vec![0.0; n];
    for j in 0..n {
        let col = &mut a[j * m + j..(j + 1) * m];
        let (beta, tau) = reflector(col[0], &mut col[1..]);
        col[0] = 1.0;
        taus[j] = tau;
        if tau != 0.0 {
            // v = a[j.., j] (v₀ = 1); columns j+1.. of A, then every column of B
            let (head, tail) = a.split_at_mut((j + 1) * m);
            let v = &head[j * m + j..];
            // four columns at a time (their dot products' chains side by side)
            super::in_fours(
                tail.chunks_exact_mut(m)
                    .chain(b.chunks_exact_mut(m))
                    .map(|c| &mut c[j..]),
                |c4| ops.apply4(v, tau, c4),
                |c| ops.apply(v, tau, c),
            );
        }
        a[j * m + j] = beta;
    }
    // back substitution R X = (QᵀB)[..n], row by row from the bottom over every column of X:
    // each entry receives the same operations in the same order as column by column, and the
    // columns' divisions, independent, overlap (column by column, each division waited for
    // the update before it: the hottest instruction of the extraction of X, measured)
    for i in (0..n).rev() {
        let d = a[i * m + i];
        let rc = &a[i * m..i * m + i];
        for c in b.chunks_exact_mut(m) {
            let xi = c[i] / d;
            c[i] = xi;
            if xi != 0.0 {
                for (y, &r) in c[..i].iter_mut().zip(rc) {
                    *y -= r * xi;
                }
            }
        }
    }
}

/// c ← (I − τvvᵀ)c with the dot product of [`dot`], each operation rounded as written (no
/// fused multiply–adds): the AVX2 kernel, its four partial sums in one vector, gives the
/// portable kernel's bits (a test). LLVM had compiled the portable loops for two lanes; on four
/// the whole n = 17 CARE solve went 102.4 → 100.3 µs (minimum of 8 alternating runs). Four
/// columns at a time ([`Reflect::apply4`]), the four dot products' chains side by side and v
/// loaded once for them: the same bits, 120.4 → 119.5 µs (Zen 3 EPYC, minimum of 6).
trait Reflect: Copy {
    fn apply(self, v: &[f64], tau: f64, c: &mut [f64]);
    /// [`Self::apply`] to four columns, each with the same operations as alone
    #[inline(always)]
    fn apply4(self, v: &[f64], tau: f64, c: [&mut [f64]; 4]) {
        for c in c {
            self.apply(v, tau, c);
        }
    }
}

#[derive(Clone, Copy)]
struct Plain;

impl Reflect for Plain {
    #[inline(always)]
    fn apply(self, v: &[f64], tau: f64, c: &mut [f64]) {
        let t = tau * dot(v, c);
        for (y, &x) in c.iter_mut().zip(v) {
            *y -= t * x;
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Avx2(pulp::x86::V3);

#[cfg(target_arch = "x86_64")]
impl Reflect for Avx2 {
    #[inline(always)]
    fn apply(self, v: &[f64], tau: f64, c: &mut [f64]) {
        use pulp::Simd;
        let s = self.0;
        let (vh, vt) = pulp::x86::V3::as_simd_f64s(v);
        let (ch, ct) = pulp::x86::V3::as_mut_simd_f64s(c);
        let mut acc = s.splat_f64s(0.0);
        for (x, y) in vh.iter().zip(ch.iter()) {
            acc = s.add_f64s(acc, s.mul_f64s(*x, *y));
        }
        let [s0, s1, s2, s3]: [f64; 4] = pulp::cast(acc);
        let mut d = (s0 + s2) + (s1 + s3);
        for (x, y) in vt.iter().zip(ct.iter()) {
            d += x * y;
        }
        let t = tau * d;
        let tv = s.splat_f64s(t);
        for (y, x) in ch.iter_mut().zip(vh) {
            *y = s.sub_f64s(*y, s.mul_f64s(tv, *x));
        }
        for (y, &x) in ct.iter_mut().zip(vt) {
            *y -= t * x;
        }
    }

    #[inline(always)]
    fn apply4(self, v: &[f64], tau: f64, c: [&mut [f64]; 4]) {
        use pulp::Simd;
        let s = self.0;
        let (vh, vt) = pulp::x86::V3::as_simd_f64s(v);
        let nh = vh.len();
        let [c0, c1, c2, c3] = c;
        let cs = [c0, c1, c2, c3];
        let mut acc = [s.splat_f64s(0.0); 4];
        for (b, x) in vh.iter().enumerate() {
            for q in 0..4 {
                let y = pulp::x86::V3::as_simd_f64s(&cs[q][..4 * nh]).0[b];
                acc[q] = s.add_f64s(acc[q], s.mul_f64s(*x, y));
            }
        }
        let mut t = [0.0f64; 4];
        for q in 0..4 {
            let [s0, s1, s2, s3]: [f64; 4] = pulp::cast(acc[q]);
            let mut d = (s0 + s2) + (s1 + s3);
            for (x, y) in vt.iter().zip(&cs[q][4 * nh..]) {
                d += x * y;
            }
            t[q] = tau * d;
        }
        for q in 0..4 {
            let tv = s.splat_f64s(t[q]);
            let (ch, ct) = pulp::x86::V3::as_mut_simd_f64s(&mut *cs[q]);
            for (y, x) in ch.iter_mut().zip(vh) {
                *y = s.sub_f64s(*y, s.mul_f64s(tv, *x));
            }
            for (y, &x) in ct.iter_mut().zip(vt) {
                *y -= t[q] * x;
            }
        }
    }
}

/// Σ xᵢ² on four interleaved partial sums in a fixed order (a single running sum is one chain of
/// dependent additions: 1 156 of them for J·H or |H| at n = 17, about 1.5 µs): the Riccati
/// solver's Frobenius norms and the Hamiltonian balancing test's norms.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct SumOfSquares([f64; 4]);

impl SumOfSquares {
    /// Add f(0)², …, f(len − 1)², entry i to partial sum i mod 4 (from sum 0 at every call).
    #[inline(always)]
    pub(crate) fn add(&mut self, len: usize, f: impl Fn(usize) -> f64) {
        let s = &mut self.0;
        let mut i = 0;
        while i + 4 <= len {
            for (q, acc) in s.iter_mut().enumerate() {
                let x = f(i + q);
                *acc += x * x;
            }
            i += 4;
        }
        for (q, i) in (i..len).enumerate() {
            let x = f(i);
            s[q] += x * x;
        }
    }

    pub(crate) fn total(&self) -> f64 {
        let s = &self.0;
        (s[0] + s[2]) + (s[1] + s[3])
    }
}

/// Dot product of two equal-length slices with four interleaved partial sums (a fixed order,
/// so the result is the same on every target; the compiler can keep the four sums in one
/// vector register, and the reduction is not one latency chain).
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    debug_assert_eq!(a.len(), b.len());
    let (ac, ar) = a.split_at(a.len() & !3);
    let (bc, br) = b.split_at(ac.len());
    let mut s = [0.0f64; 4];
    for (x, y) in ac.chunks_exact(4).zip(bc.chunks_exact(4)) {
        for q in 0..4 {
            s[q] += x[q] * y[q];
        }
    }
    let mut t = (s[0] + s[2]) + (s[1] + s[3]);
    for (x, y) in ar.iter().zip(br) {
        t += x * y;
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    use crate::control::test_lcg as lcg;

    /// Against the normal-equation optimality condition Aᵀ(AX − B) = 0, to the backward-error
    /// bound of Householder least squares (Higham, ASNA Thm 20.3): ‖Aᵀ(AX − B)‖_F ≤
    /// c·m·n·ε·‖A‖_F(‖A‖_F‖X‖_F + ‖B‖_F), c = 10; and the consistent case's X exactly recovered
    /// to κ(A)·that bound.
    #[test]
    fn least_squares_solutions_are_optimal() {
        let mut s = 11u64;
        for (m, n, k) in [
            (1usize, 1usize, 1usize),
            (4, 2, 2),
            (34, 17, 17),
            (40, 7, 3),
            (9, 9, 2),
        ] {
            let a = Mat::from_fn(m, n, |_, _| lcg(&mut s));
            let b = Mat::from_fn(m, k, |_, _| lcg(&mut s));
            let mut af: Vec<f64> = (0..m * n).map(|q| a[(q % m, q / m)]).collect();
            let mut bf: Vec<f64> = (0..m * k).map(|q| b[(q % m, q / m)]).collect();
            least_squares(&mut af, m, n, &mut bf, k);
            let x = Mat::from_fn(n, k, |i, j| bf[i + j * m]);
            let g = a.transpose() * (&a * &x - &b);
            let bound = 10.0
                * (m * n) as f64
                * f64::EPSILON
                * a.norm_l2()
                * (a.norm_l2() * x.norm_l2() + b.norm_l2());
            assert!(
                g.norm_l2() <= bound,
                "m={m} n={n}: {:e} > {bound:e}",
                g.norm_l2()
            );
            // consistent: B = A X₀
            let x0 = Mat::from_fn(n, k, |_, _| lcg(&mut s));
            let b0 = &a * &x0;
            let mut af: Vec<f64> = (0..m * n).map(|q| a[(q % m, q / m)]).collect();
            let mut bf: Vec<f64> = (0..m * k).map(|q| b0[(q % m, q / m)]).collect();
            least_squares(&mut af, m, n, &mut bf, k);
            let x = Mat::from_fn(n, k, |i, j| bf[i + j * m]);
            let sv = a.singular_values().unwrap();
            let kappa = sv[0] / sv[sv.len() - 1];
            let tol = kappa * 10.0 * (m * n) as f64 * f64::EPSILON * x0.norm_l2();
            assert!((&x - &x0).norm_l2() <= tol, "m={m} n={n}: consistent error");
        }
    }

    /// The AVX2 reflector gives the portable kernel's bits (columns with and without a tail
    /// after the vectors of four; column counts with and without a last group of fewer than
    /// four).
    #[test]
    fn kernels_agree_bit_for_bit() {
        let mut s = 3u64;
        for (m, n, k) in [(34usize, 17usize, 17usize), (9, 4, 3), (40, 7, 5)] {
            let a: Vec<f64> = (0..m * n).map(|_| lcg(&mut s)).collect();
            let b: Vec<f64> = (0..m * k).map(|_| lcg(&mut s)).collect();
            let (mut a0, mut b0) = (a.clone(), b.clone());
            least_squares_with(Plain, &mut a0, m, n, &mut b0, k);
            #[cfg(target_arch = "x86_64")]
            if let Some(simd) = pulp::x86::V3::try_new() {
                let (mut a1, mut b1) = (a.clone(), b.clone());
                simd.vectorize(Dispatched {
                    simd,
                    a: &mut a1,
                    m,
                    n,
                    b: &mut b1,
                    k,
                });
                let bits = crate::control::test_bits;
                assert_eq!(
                    (bits(&a1), bits(&b1)),
                    (bits(&a0), bits(&b0)),
                    "m={m} n={n}"
                );
            }
        }
    }

    #[test]
    fn a_zero_pivot_gives_non_finite_entries() {
        // the second column is zero: R₁₁ = 0 exactly
        let (m, n) = (5, 3);
        let mut s = 2u64;
        let mut a: Vec<f64> = (0..m * n)
            .map(|q| if q / m == 1 { 0.0 } else { lcg(&mut s) })
            .collect();
        let mut b = vec![1.0; m];
        least_squares(&mut a, m, n, &mut b, 1);
        assert!(b[..n].iter().any(|v| !v.is_finite()));
    }
}
