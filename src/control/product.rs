//! Dense matrix products through faer, followed by a reset of the vector unit's upper state.
//!
//! faer's products of larger than skinny shapes run the gemm crate's AVX-512 micro-kernels,
//! which return with the upper halves of the vector registers in use (no `vzeroupper`). The
//! code that follows, compiled for baseline x86-64, uses the legacy SSE encoding, and on this
//! machine's AMD EPYC every SSE instruction then waits on the dirty upper halves (a false
//! dependency that serialises otherwise independent loop iterations) until the next function
//! compiled for AVX returns. Measured: a 1 156-entry axpy loop 0.23 µs, 0.85 µs after a 17×17
//! or 34×34 faer product, 0.23 µs again after `vzeroupper`; faer's subtraction, Cholesky
//! factorisation and solve, symmetric eigenvalues and products with two columns leave no such
//! state. Over an n = 17 CARE solve the reset after each product saved 8.7 µs, 122.3 → 113.6
//! µs (minimum of 10 alternating runs; the same bits).
//!
//! Every product of the control module's solvers goes through [`mm`] or [`matmul`] (the tests
//! keep faer's operators). From order 512 faer hands a product to rayon's threads
//! ([`super::riccati::par_for`]); the reset then runs on the calling thread only, and the
//! workers' upper state stays dirty (a cost at large orders only, not measured).
use faer::{Accum, Mat, MatMut, MatRef, Par};

/// A·B into a new matrix (parallelism by [`super::riccati::par_for`]). Not inlined, nor is
/// [`matmul`]: with more call sites inlined, the n = 17 CARE went 98.2 → 100.2 µs although its
/// own path had not changed (minimum of 10 alternating runs; probably code layout, not
/// analysed further).
#[inline(never)]
pub(crate) fn mm(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    let mut c = Mat::<f64>::zeros(a.nrows(), b.ncols());
    let n = a.nrows().max(a.ncols()).max(b.ncols());
    matmul(c.as_mut(), a, b, 1.0, super::riccati::par_for(n));
    c
}

/// dst ← α·A·B.
#[inline(never)]
pub(crate) fn matmul(
    dst: MatMut<'_, f64>,
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    alpha: f64,
    par: Par,
) {
    faer::linalg::matmul::matmul(dst, Accum::Replace, a, b, alpha, par);
    clear_upper_state();
}

/// `vzeroupper` where the CPU has AVX (a no-op elsewhere): the upper halves of the vector
/// registers are zeroed, so that the SSE code that follows runs without the false dependency.
#[inline]
pub(crate) fn clear_upper_state() {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the instruction exists on CPUs with AVX (checked above). It changes only the
        // upper halves of ymm0–ymm15 (and of zmm0–zmm15), which the `clobber_abi("C")`
        // declares clobbered together with every other caller-saved register, so the
        // compiler keeps no value in them across it; it touches no memory, stack or flags.
        unsafe {
            std::arch::asm!(
                "vzeroupper",
                clobber_abi("C"),
                options(nomem, nostack, preserves_flags)
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The products are faer's (the reset changes no value).
    #[test]
    fn products_equal_faers() {
        let a = Mat::<f64>::from_fn(17, 17, |i, j| ((3 * i + 7 * j) % 11) as f64 - 5.0);
        let b = Mat::<f64>::from_fn(17, 5, |i, j| ((5 * i + j) % 7) as f64 - 3.0);
        let want = &a * &b;
        assert_eq!(mm(a.as_ref(), b.as_ref()), want);
        let mut c = Mat::<f64>::zeros(17, 5);
        matmul(c.as_mut(), a.as_ref(), b.as_ref(), -0.5, Par::Seq);
        assert_eq!(c, &want * faer::Scale(-0.5));
    }
}
