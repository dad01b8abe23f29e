//! Real Schur form M = U T Uᵀ of a small dense matrix: Householder reduction to Hessenberg
//! form, then the implicit double-shift (Francis) QR iteration with the Schur vectors
//! accumulated, as LAPACK's DGEHD2/DORGHR and DLAHQR (Golub & Van Loan, *Matrix Computations*,
//! 4th ed., Algorithms 7.4.2 and 7.5.2; deflation criterion of Ahues & Tisseur, LAPACK Working
//! Note 122, as in DLAHQR; exceptional shifts after 10 and 20 iterations without deflation).
//! Converged 2×2 blocks are put in standard form by the rotation of DLANV2 (equal diagonal
//! entries and off-diagonal entries of opposite signs for a complex pair; a real pair is split
//! into two 1×1 blocks).
//!
//! Why not only nalgebra's (the fallback, [`super::lyapunov::RealSchur`]): this version is a
//! little faster at a vehicle model's order (measured at n = 17 on a random matrix: 25 µs
//! against nalgebra's 27 µs), it scales tiny and huge matrices first as LAPACK's DGEES does,
//! and it returns `None` when the iteration does not converge, so the caller can fall back. It
//! works on two column-major buffers.
//!
//! The bulge reflectors' updates of contiguous columns (the rows of H and of Z) are explicit
//! AVX2 vectors under pulp's dispatch ([`Rows`]): LLVM had left those loops scalar. Each
//! operation is rounded as written (no fused multiply–adds), so the vector and the portable
//! kernels give the same bits (a test), and these the same as before (measured at n = 17 on
//! the closed loop of the random CARE benchmark: 24.4 → 20.5 µs).
#![allow(clippy::needless_range_loop)]

use super::householder::{pythag, reflector, reflector_short};

/// `(U, T)` column-major n×n with M = U T Uᵀ, T upper quasi-triangular (entries below the
/// subdiagonal exactly zero, a nonzero subdiagonal entry only inside a standardised 2×2
/// block of a complex pair); `None` when the QR iteration has not converged within
/// 30·max(10, n) iterations per eigenvalue block (DLAHQR's limit) or an entry is not finite.
pub(crate) fn real_schur(m: &[f64], n: usize) -> Option<(Vec<f64>, Vec<f64>)> {
    assert_eq!(m.len(), n * n, "real_schur: m is not n×n");
    #[cfg(target_arch = "x86_64")]
    if let Some(simd) = pulp::x86::V3::try_new() {
        return simd.vectorize(Dispatched { simd, m, n });
    }
    real_schur_generic(Scalar, m, n)
}

/// [`real_schur`] under pulp's AVX2 dispatch (a named call forced inline, see
/// `symmetric_inverse`).
#[cfg(target_arch = "x86_64")]
struct Dispatched<'a> {
    simd: pulp::x86::V3,
    m: &'a [f64],
    n: usize,
}

#[cfg(target_arch = "x86_64")]
impl pulp::NullaryFnOnce for Dispatched<'_> {
    type Output = Option<(Vec<f64>, Vec<f64>)>;
    #[inline(always)]
    fn call(self) -> Self::Output {
        real_schur_generic(Avx2(self.simd), self.m, self.n)
    }
}

#[inline(always)]
fn real_schur_generic<R: Rows>(ops: R, m: &[f64], n: usize) -> Option<(Vec<f64>, Vec<f64>)> {
    // as LAPACK's DGEES: a matrix whose largest entry lies outside [√safmin/ε, ε/√safmin] is
    // scaled into that range first (by a power of two, exactly), since the deflation test
    // treats subdiagonal entries below safmin·n/ε as zero (review: at 1e-300 the form was
    // silently wrong, ‖M − UTUᵀ‖/‖M‖ ≈ 0.7)
    let anrm = m.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let small = (f64::MIN_POSITIVE).sqrt() / f64::EPSILON;
    let scale = if anrm > 0.0 && anrm.is_finite() && (anrm < small || anrm > 1.0 / small) {
        // (the exponent capped so that the factor itself is finite: 1e-310 needs only 2¹⁰⁰⁰)
        2f64.powi((-(anrm.log2().round() as i32)).clamp(-1000, 1000))
    } else {
        1.0
    };
    let mut h: Vec<f64> = m.iter().map(|v| v * scale).collect();
    let mut z = vec![0.0; n * n];
    for i in 0..n {
        z[i + i * n] = 1.0;
    }
    hessenberg(&mut h, &mut z, n);
    francis(ops, &mut h, &mut z, n)?;
    if scale != 1.0 {
        for v in h.iter_mut() {
            *v /= scale;
        }
    }
    if h.iter().chain(z.iter()).all(|v| v.is_finite()) {
        Some((z, h))
    } else {
        None
    }
}

/// Reduce `h` to upper Hessenberg form by Householder reflections, accumulated into `z` (Q):
/// H ← QᵀHQ, Z ← ZQ.
#[inline(always)]
fn hessenberg(h: &mut [f64], z: &mut [f64], n: usize) {
    let mut v = vec![0.0; n];
    let mut s = vec![0.0; n];
    for k in 0..n.saturating_sub(2) {
        // x = H[k+1.., k]
        let len = n - k - 1;
        let col = &mut h[k * n + k + 1..(k + 1) * n];
        let alpha = col[0];
        let (beta, tau) = reflector(alpha, &mut col[1..]);
        if tau == 0.0 {
            continue;
        }
        v[0] = 1.0;
        v[1..len].copy_from_slice(&col[1..]);
        col[0] = beta;
        col[1..].fill(0.0);
        let v = &v[..len];
        // left: H[k+1.., j] −= τ (vᵀH[k+1.., j]) v, columns k+1..n
        for j in k + 1..n {
            let c = &mut h[j * n + k + 1..(j + 1) * n];
            let d: f64 = c.iter().zip(v).map(|(a, b)| a * b).sum();
            let t = tau * d;
            for (a, &b) in c.iter_mut().zip(v) {
                *a -= t * b;
            }
        }
        // right, on H (all rows) and on Z: s = M[:, k+1..] v, M[:, k+1+l] −= τ v_l s
        for mat in [&mut *h, &mut *z] {
            s.fill(0.0);
            for (l, &vl) in v.iter().enumerate() {
                let c = &mat[(k + 1 + l) * n..(k + 2 + l) * n];
                for (a, &b) in s.iter_mut().zip(c) {
                    *a += vl * b;
                }
            }
            for (l, &vl) in v.iter().enumerate() {
                let t = tau * vl;
                let c = &mut mat[(k + 1 + l) * n..(k + 2 + l) * n];
                for (a, &b) in c.iter_mut().zip(s.iter()) {
                    *a -= t * b;
                }
            }
        }
    }
}

/// Apply the rotation [c s; −s c] to the pairs (x[i], y[i]): x ← c·x + s·y, y ← c·y − s·x
/// (LAPACK's DROT).
#[inline(always)]
fn rot(x: f64, y: f64, c: f64, s: f64) -> (f64, f64) {
    (c * x + s * y, c * y - s * x)
}

/// The implicit double-shift QR iteration on the Hessenberg `h`, accumulating into `z`
/// (DLAHQR with WANTT and WANTZ, ILO = 1, IHI = N).
#[inline(always)]
fn francis<R: Rows>(ops: R, h: &mut [f64], z: &mut [f64], n: usize) -> Option<()> {
    if n == 0 {
        return Some(());
    }
    let ix = |i: usize, j: usize| i + j * n;
    let ulp = f64::EPSILON;
    let safmin = f64::MIN_POSITIVE;
    let smlnum = safmin * (n as f64 / ulp);
    let itmax = 30 * n.max(10);
    // clear below the subdiagonal (rounding from the reduction)
    for j in 0..n {
        for i in j + 2..n {
            h[ix(i, j)] = 0.0;
        }
    }
    let mut i = n - 1; // last row of the active block (signed loop via `loop`)
    loop {
        let mut l = 0;
        let mut converged = false;
        for its in 0..=itmax {
            // a single small subdiagonal entry (Ahues & Tisseur's criterion)
            let mut k = i;
            while k > l {
                let hkk1 = h[ix(k, k - 1)].abs();
                if hkk1 <= smlnum {
                    break;
                }
                let mut tst = h[ix(k - 1, k - 1)].abs() + h[ix(k, k)].abs();
                if tst == 0.0 {
                    if k >= l + 2 {
                        tst += h[ix(k - 1, k - 2)].abs();
                    }
                    if k < i {
                        tst += h[ix(k + 1, k)].abs();
                    }
                }
                if hkk1 <= ulp * tst {
                    let ab = hkk1.max(h[ix(k - 1, k)].abs());
                    let ba = hkk1.min(h[ix(k - 1, k)].abs());
                    let dd = (h[ix(k - 1, k - 1)] - h[ix(k, k)]).abs();
                    let aa = h[ix(k, k)].abs().max(dd);
                    let bb = h[ix(k, k)].abs().min(dd);
                    let s = aa + ab;
                    if ba * (ab / s) <= smlnum.max(ulp * (bb * (aa / s))) {
                        break;
                    }
                }
                k -= 1;
            }
            l = k;
            if l > 0 {
                h[ix(l, l - 1)] = 0.0;
            }
            if l + 1 >= i {
                converged = true;
                break;
            }
            if its == itmax {
                break;
            }
            // shifts: the eigenvalues of the trailing 2×2 (exceptional ones after 10 and 20
            // iterations without deflation)
            let (h11, h12, h21, h22) = if its == 10 {
                let s = h[ix(l + 1, l)].abs() + h[ix(l + 2, l + 1)].abs();
                let h11 = 0.75 * s + h[ix(l, l)];
                (h11, -0.4375 * s, s, h11)
            } else if its == 20 {
                let s = h[ix(i, i - 1)].abs() + h[ix(i - 1, i - 2)].abs();
                let h11 = 0.75 * s + h[ix(i, i)];
                (h11, -0.4375 * s, s, h11)
            } else {
                (
                    h[ix(i - 1, i - 1)],
                    h[ix(i - 1, i)],
                    h[ix(i, i - 1)],
                    h[ix(i, i)],
                )
            };
            let s = h11.abs() + h12.abs() + h21.abs() + h22.abs();
            let (rt1r, rt1i, rt2r, rt2i) = if s == 0.0 {
                (0.0, 0.0, 0.0, 0.0)
            } else {
                let (h11, h12, h21, h22) = (h11 / s, h12 / s, h21 / s, h22 / s);
                let tr = (h11 + h22) / 2.0;
                let det = (h11 - tr) * (h22 - tr) - h12 * h21;
                let rtdisc = det.abs().sqrt();
                if det >= 0.0 {
                    (tr * s, rtdisc * s, tr * s, -rtdisc * s)
                } else {
                    // real shifts: both equal to the one closer to h22
                    let (a, b) = (tr + rtdisc, tr - rtdisc);
                    let r = if (a - h22).abs() <= (b - h22).abs() {
                        a
                    } else {
                        b
                    };
                    (r * s, 0.0, r * s, 0.0)
                }
            };
            // two consecutive small subdiagonal entries: the start m of the bulge
            let mut m = i - 2;
            let mut v = [0.0f64; 3];
            loop {
                let h21s = h[ix(m + 1, m)];
                let s = (h[ix(m, m)] - rt2r).abs() + rt2i.abs() + h21s.abs();
                let h21s = h21s / s;
                v[0] = h21s * h[ix(m, m + 1)] + (h[ix(m, m)] - rt1r) * ((h[ix(m, m)] - rt2r) / s)
                    - rt1i * (rt2i / s);
                v[1] = h21s * (h[ix(m, m)] + h[ix(m + 1, m + 1)] - rt1r - rt2r);
                v[2] = h21s * h[ix(m + 2, m + 1)];
                let s = v[0].abs() + v[1].abs() + v[2].abs();
                v[0] /= s;
                v[1] /= s;
                v[2] /= s;
                if m == l {
                    break;
                }
                let h00 = h[ix(m, m - 1)].abs() * (v[1].abs() + v[2].abs());
                let h11 = v[0].abs()
                    * (h[ix(m - 1, m - 1)].abs() + h[ix(m, m)].abs() + h[ix(m + 1, m + 1)].abs());
                if h00 <= ulp * h11 {
                    break;
                }
                m -= 1;
            }
            // the double-shift QR sweep: chase the bulge from m to i
            for k in m..i {
                let nr = 3.min(i - k + 1);
                if k > m {
                    for q in 0..nr {
                        v[q] = h[ix(k + q, k - 1)];
                    }
                }
                let (beta, t1) = reflector_short(v[0], &mut v[1..nr]);
                if k > m {
                    h[ix(k, k - 1)] = beta;
                    h[ix(k + 1, k - 1)] = 0.0;
                    if k + 2 < i + 1 {
                        h[ix(k + 2, k - 1)] = 0.0;
                    }
                } else if m > l {
                    // DLAHQR: H(K, K−1)·(1 − T1) instead of −H(K, K−1), for underflowing v
                    h[ix(k, k - 1)] *= 1.0 - t1;
                }
                let v2 = v[1];
                let t2 = t1 * v2;
                if nr == 3 {
                    let v3 = v[2];
                    let t3 = t1 * v3;
                    for col in h[k * n..].chunks_exact_mut(n) {
                        let r = &mut col[k..k + 3];
                        let sum = r[0] + v2 * r[1] + v3 * r[2];
                        r[0] -= sum * t1;
                        r[1] -= sum * t2;
                        r[2] -= sum * t3;
                    }
                    let rows = (k + 4).min(i + 1);
                    for mat_is_z in [false, true] {
                        let (mat, rows) = if mat_is_z {
                            (&mut *z, n)
                        } else {
                            (&mut *h, rows)
                        };
                        let (c0, rest) = mat[k * n..(k + 3) * n].split_at_mut(n);
                        let (c1, c2) = rest.split_at_mut(n);
                        ops.three(
                            &mut c0[..rows],
                            &mut c1[..rows],
                            &mut c2[..rows],
                            [v2, v3, t1, t2, t3],
                        );
                    }
                } else if nr == 2 {
                    for col in h[k * n..].chunks_exact_mut(n) {
                        let r = &mut col[k..k + 2];
                        let sum = r[0] + v2 * r[1];
                        r[0] -= sum * t1;
                        r[1] -= sum * t2;
                    }
                    for mat_is_z in [false, true] {
                        let (mat, rows) = if mat_is_z {
                            (&mut *z, n)
                        } else {
                            (&mut *h, i + 1)
                        };
                        let (c0, c1) = mat[k * n..(k + 2) * n].split_at_mut(n);
                        ops.two(&mut c0[..rows], &mut c1[..rows], [v2, t1, t2]);
                    }
                }
            }
        }
        if !converged {
            return None;
        }
        if l + 1 == i {
            // a 2×2 block at rows i−1, i: standardise it and rotate the rest of H and Z
            let (a, b, c, d, cs, sn) = standardise(
                h[ix(i - 1, i - 1)],
                h[ix(i - 1, i)],
                h[ix(i, i - 1)],
                h[ix(i, i)],
            );
            h[ix(i - 1, i - 1)] = a;
            h[ix(i - 1, i)] = b;
            h[ix(i, i - 1)] = c;
            h[ix(i, i)] = d;
            for j in i + 1..n {
                let (x, y) = rot(h[ix(i - 1, j)], h[ix(i, j)], cs, sn);
                h[ix(i - 1, j)] = x;
                h[ix(i, j)] = y;
            }
            for mat_is_z in [false, true] {
                let (mat, rows) = if mat_is_z {
                    (&mut *z, n)
                } else {
                    (&mut *h, i - 1)
                };
                let (c0, c1) = mat[(i - 1) * n..(i + 1) * n].split_at_mut(n);
                for (x, y) in c0[..rows].iter_mut().zip(c1[..rows].iter_mut()) {
                    let (p, q) = rot(*x, *y, cs, sn);
                    *x = p;
                    *y = q;
                }
            }
        }
        // the block l..=i has converged; go on above it
        if l < 1 {
            break;
        }
        i = l - 1;
        if i == 0 {
            break;
        }
    }
    Some(())
}

/// Schur factorisation of a real 2×2 matrix in standard form (LAPACK's DLANV2):
/// [a b; c d] = [cs −sn; sn cs]·[aa bb; cc dd]·[cs sn; −sn cs] with either cc = 0 (real
/// eigenvalues aa, dd) or aa = dd and bb·cc < 0 (a complex pair). Returns (aa, bb, cc, dd, cs, sn).
fn standardise(a: f64, b: f64, c: f64, d: f64) -> (f64, f64, f64, f64, f64, f64) {
    let eps = f64::EPSILON;
    let (mut a, mut b, mut c, mut d) = (a, b, c, d);
    let (mut cs, mut sn);
    if c == 0.0 {
        cs = 1.0;
        sn = 0.0;
    } else if b == 0.0 {
        // swap rows and columns
        cs = 0.0;
        sn = 1.0;
        std::mem::swap(&mut a, &mut d);
        b = -c;
        c = 0.0;
    } else if a - d == 0.0 && b.signum() != c.signum() {
        cs = 1.0;
        sn = 0.0;
    } else {
        let temp = a - d;
        let p = 0.5 * temp;
        let bcmax = b.abs().max(c.abs());
        let bcmis = b.abs().min(c.abs()) * b.signum() * c.signum();
        let scale = p.abs().max(bcmax);
        let zz = (p / scale) * p + (bcmax / scale) * bcmis;
        if zz >= 4.0 * eps {
            // real eigenvalues
            let zz = p + (scale.sqrt() * zz.sqrt()).copysign(p);
            a = d + zz;
            d -= (bcmax / zz) * bcmis;
            let tau = pythag(c, zz);
            cs = zz / tau;
            sn = c / tau;
            b -= c;
            c = 0.0;
        } else {
            // complex or nearly equal real eigenvalues: make the diagonal equal
            let sigma = b + c;
            let tau = pythag(sigma, temp);
            cs = (0.5 * (1.0 + sigma.abs() / tau)).sqrt();
            sn = -(p / (tau * cs)) * if sigma >= 0.0 { 1.0 } else { -1.0 };
            let aa = a * cs + b * sn;
            let bb = -a * sn + b * cs;
            let cc = c * cs + d * sn;
            let dd = -c * sn + d * cs;
            a = aa * cs + cc * sn;
            b = bb * cs + dd * sn;
            c = -aa * sn + cc * cs;
            d = -bb * sn + dd * cs;
            let temp = 0.5 * (a + d);
            a = temp;
            d = temp;
            if c != 0.0 {
                if b != 0.0 {
                    if b.signum() == c.signum() {
                        // real eigenvalues after all: reduce to upper triangular
                        let sab = b.abs().sqrt();
                        let sac = c.abs().sqrt();
                        let p = (sab * sac).copysign(c);
                        let tau = 1.0 / (b + c).abs().sqrt();
                        a = temp + p;
                        d = temp - p;
                        b -= c;
                        c = 0.0;
                        let cs1 = sab * tau;
                        let sn1 = sac * tau;
                        let t = cs * cs1 - sn * sn1;
                        sn = cs * sn1 + sn * cs1;
                        cs = t;
                    }
                } else {
                    b = -c;
                    c = 0.0;
                    let t = cs;
                    cs = -sn;
                    sn = t;
                }
            }
        }
    }
    (a, b, c, d, cs, sn)
}

/// The bulge reflector applied to the rows of two or three columns (a ← a − s·t1, b ← b − s·t2,
/// c ← c − s·t3 with s = a + v2·b + v3·c, each operation rounded as written: no fused
/// multiply–adds, so every kernel gives the same bits).
trait Rows: Copy {
    fn three(self, c0: &mut [f64], c1: &mut [f64], c2: &mut [f64], p: [f64; 5]);
    fn two(self, c0: &mut [f64], c1: &mut [f64], p: [f64; 3]);
}

#[derive(Clone, Copy)]
struct Scalar;

#[inline(always)]
fn three_scalar(c0: &mut [f64], c1: &mut [f64], c2: &mut [f64], [v2, v3, t1, t2, t3]: [f64; 5]) {
    for ((a, b), c) in c0.iter_mut().zip(c1.iter_mut()).zip(c2.iter_mut()) {
        let sum = *a + v2 * *b + v3 * *c;
        *a -= sum * t1;
        *b -= sum * t2;
        *c -= sum * t3;
    }
}

#[inline(always)]
fn two_scalar(c0: &mut [f64], c1: &mut [f64], [v2, t1, t2]: [f64; 3]) {
    for (a, b) in c0.iter_mut().zip(c1.iter_mut()) {
        let sum = *a + v2 * *b;
        *a -= sum * t1;
        *b -= sum * t2;
    }
}

impl Rows for Scalar {
    #[inline(always)]
    fn three(self, c0: &mut [f64], c1: &mut [f64], c2: &mut [f64], p: [f64; 5]) {
        three_scalar(c0, c1, c2, p)
    }
    #[inline(always)]
    fn two(self, c0: &mut [f64], c1: &mut [f64], p: [f64; 3]) {
        two_scalar(c0, c1, p)
    }
}

#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Avx2(pulp::x86::V3);

#[cfg(target_arch = "x86_64")]
impl Rows for Avx2 {
    #[inline(always)]
    fn three(self, c0: &mut [f64], c1: &mut [f64], c2: &mut [f64], p: [f64; 5]) {
        use pulp::Simd;
        let s = self.0;
        let [v2, v3, t1, t2, t3] = p.map(|x| s.splat_f64s(x));
        let (a, at) = pulp::x86::V3::as_mut_simd_f64s(c0);
        let (b, bt) = pulp::x86::V3::as_mut_simd_f64s(c1);
        let (c, ct) = pulp::x86::V3::as_mut_simd_f64s(c2);
        for ((a, b), c) in a.iter_mut().zip(b.iter_mut()).zip(c.iter_mut()) {
            let sum = s.add_f64s(s.add_f64s(*a, s.mul_f64s(v2, *b)), s.mul_f64s(v3, *c));
            *a = s.sub_f64s(*a, s.mul_f64s(sum, t1));
            *b = s.sub_f64s(*b, s.mul_f64s(sum, t2));
            *c = s.sub_f64s(*c, s.mul_f64s(sum, t3));
        }
        three_scalar(at, bt, ct, p)
    }
    #[inline(always)]
    fn two(self, c0: &mut [f64], c1: &mut [f64], p: [f64; 3]) {
        use pulp::Simd;
        let s = self.0;
        let [v2, t1, t2] = p.map(|x| s.splat_f64s(x));
        let (a, at) = pulp::x86::V3::as_mut_simd_f64s(c0);
        let (b, bt) = pulp::x86::V3::as_mut_simd_f64s(c1);
        for (a, b) in a.iter_mut().zip(b.iter_mut()) {
            let sum = s.add_f64s(*a, s.mul_f64s(v2, *b));
            *a = s.sub_f64s(*a, s.mul_f64s(sum, t1));
            *b = s.sub_f64s(*b, s.mul_f64s(sum, t2));
        }
        two_scalar(at, bt, p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    /// Uniform in [−0.5, 0.5) (the shared generator halved: the same numbers as before).
    fn lcg(seed: &mut u64) -> f64 {
        0.5 * crate::control::test_lcg(seed)
    }

    /// Backward stability (‖M − UTUᵀ‖_F and ‖UᵀU − I‖_F within c·n·ε, c = 50: Householder
    /// and Givens QR are backward stable with a small multiple of n·ε, Golub & Van Loan
    /// §7.5.6), the structure (zero below the subdiagonal, no two consecutive nonzero
    /// subdiagonal entries, every 2×2 block standardised with a complex pair), and the
    /// eigenvalues against faer's, after sorting, to the Bauer–Fike bound of the two backward
    /// errors (for diagonalisable matrices).
    fn check(m: &Mat<f64>, compare_eigenvalues: bool) {
        let n = m.nrows();
        let flat: Vec<f64> = (0..n * n).map(|k| m[(k % n, k / n)]).collect();
        let (u, t) = real_schur(&flat, n).expect("converges");
        let u = Mat::from_fn(n, n, |i, j| u[i + j * n]);
        let t = Mat::from_fn(n, n, |i, j| t[i + j * n]);
        let tol = 50.0 * (n.max(1) as f64) * f64::EPSILON;
        let r = m - &u * &t * u.transpose();
        assert!(
            r.norm_l2() <= tol * m.norm_l2().max(f64::MIN_POSITIVE),
            "n={n} residual {:e}",
            r.norm_l2() / m.norm_l2()
        );
        let o = u.transpose() * &u - Mat::<f64>::identity(n, n);
        assert!(o.norm_l2() <= tol, "n={n} orthogonality {:e}", o.norm_l2());
        for j in 0..n {
            for i in j + 2..n {
                assert_eq!(t[(i, j)], 0.0, "n={n} T[{i},{j}]");
            }
        }
        let mut ev = Vec::new();
        let mut i = 0;
        while i < n {
            if i + 1 < n && t[(i + 1, i)] != 0.0 {
                assert!(
                    i + 2 >= n || t[(i + 2, i + 1)] == 0.0,
                    "n={n} 3×3 block at {i}"
                );
                let (a, b, c, d) = (t[(i, i)], t[(i, i + 1)], t[(i + 1, i)], t[(i + 1, i + 1)]);
                assert_eq!(a, d, "n={n} block {i} not standardised");
                // (signs, not b·c: the product underflows at the tiny scales)
                assert!(
                    b != 0.0 && c != 0.0 && (b < 0.0) != (c < 0.0),
                    "n={n} block {i} has real eigenvalues"
                );
                let im = (b.abs().sqrt()) * (c.abs().sqrt());
                ev.push((a, im));
                ev.push((a, -im));
                i += 2;
            } else {
                ev.push((t[(i, i)], 0.0));
                i += 1;
            }
        }
        if compare_eigenvalues {
            let fe = m.eigenvalues().unwrap();
            let mut fe: Vec<(f64, f64)> = fe.iter().map(|z| (z.re, z.im)).collect();
            let key =
                |a: &(f64, f64), b: &(f64, f64)| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1));
            fe.sort_by(key);
            ev.sort_by(key);
            // Bauer–Fike: a backward error E moves every eigenvalue by at most κ₂(V)·‖E‖₂,
            // V the eigenvector matrix (Golub & Van Loan, Thm 7.2.2); ours and faer's are each
            // within the backward-error bound above, so they differ by at most twice that
            let sv = m.eigen().unwrap().U().singular_values().unwrap();
            let kappa = sv[0] / sv[sv.len() - 1];
            let bound = 2.0 * kappa * tol * m.norm_l2();
            for (x, y) in ev.iter().zip(&fe) {
                let d = (x.0 - y.0).hypot(x.1 - y.1);
                assert!(
                    d <= bound,
                    "n={n} eigenvalue {x:?} vs faer {y:?} (bound {bound:e})"
                );
            }
        }
    }

    /// The AVX2 row updates give the portable kernel's bits (orders with and without a scalar
    /// tail after the vectors of four).
    #[test]
    fn kernels_agree_bit_for_bit() {
        let mut s = 5u64;
        for n in [3usize, 4, 7, 17, 18, 33] {
            let m: Vec<f64> = (0..n * n).map(|_| lcg(&mut s)).collect();
            let want = real_schur_generic(Scalar, &m, n);
            #[cfg(target_arch = "x86_64")]
            if let Some(simd) = pulp::x86::V3::try_new() {
                let got = simd.vectorize(Dispatched { simd, m: &m, n });
                let bits = |r: &Option<(Vec<f64>, Vec<f64>)>| {
                    use crate::control::test_bits as b;
                    r.as_ref().map(|(u, t)| (b(u), b(t)))
                };
                assert_eq!(bits(&got), bits(&want), "n={n}");
            }
            assert!(want.is_some(), "n={n}");
        }
    }

    #[test]
    fn random_matrices() {
        let mut s = 17u64;
        for n in [1usize, 2, 3, 4, 5, 8, 17, 31, 50] {
            for _ in 0..20 {
                let m = Mat::from_fn(n, n, |_, _| lcg(&mut s));
                check(&m, true);
            }
        }
    }

    #[test]
    fn structured_matrices() {
        for n in [1usize, 2, 5, 12] {
            check(&Mat::<f64>::zeros(n, n), true);
            check(&Mat::<f64>::identity(n, n), true);
            // Jordan block and its transpose (a defective eigenvalue: no eigenvalue comparison)
            let j = Mat::from_fn(n, n, |i, k| f64::from(i == k) * 2.0 + f64::from(k == i + 1));
            check(&j, false);
            check(&j.transpose().to_owned(), false);
            // the cyclic shift: eigenvalues the n-th roots of unity, all of modulus 1 (standard
            // shifts stall on it; the exceptional shifts resolve it)
            let c = Mat::from_fn(n, n, |i, k| f64::from((i + 1) % n == k));
            check(&c, true);
            // graded: entries spanning 2·n decades
            let mut s = 3u64;
            let g = Mat::from_fn(n, n, |i, k| lcg(&mut s) * 10f64.powi(i as i32 - k as i32));
            check(&g, false);
        }
        // 2×2 cases of the standardisation: real pair, b = 0, already standard, c = 0
        for (a, b, c, d) in [
            (1.0, 2.0, 3.0, 4.0),
            (1.0, 0.0, 3.0, 4.0),
            (1.0, -2.0, 3.0, 1.0),
            (1.0, 2.0, 0.0, 4.0),
            (0.0, 1.0, -1.0, 0.0),
            (1.0, 1e-300, -1e-300, 1.0),
        ] {
            let m = Mat::from_fn(2, 2, |i, j| [[a, b], [c, d]][i][j]);
            check(&m, true);
        }
    }

    /// Matrices with zero diagonals whose subdiagonal entries shrink by many decades per sweep
    /// (skew-symmetric: review, 1 in 40 random ones at n = 17–33 and 4 of 200 tridiagonal ones
    /// failed before DLARFG's rescaling in the reflector): all converge, backward stable.
    #[test]
    fn skew_symmetric_matrices_converge() {
        let mut s = 5u64;
        for k in 0..200 {
            let n = 17 + k % 17;
            let g = Mat::from_fn(n, n, |_, _| lcg(&mut s));
            check(&(&g - g.transpose()), false);
        }
        for k in 0..200 {
            let n = 5 + k % 30;
            let mut m = Mat::<f64>::zeros(n, n);
            for i in 0..n - 1 {
                let v = lcg(&mut s) + 0.6;
                m[(i + 1, i)] = v;
                m[(i, i + 1)] = -v;
            }
            check(&m, false);
        }
    }

    /// Tiny and huge matrices (review: at 1e-300 and below the form was silently wrong before
    /// the DGEES-style scaling): backward stable at every scale, the 2×2 rotation block kept.
    #[test]
    fn extreme_scales_are_handled() {
        for sc in [1e-310, 1e-300, 1e-200, 1e200, 1e300] {
            // eigenvalues sc·(1 ± i) (faer's own eigenvalue routine reports a real double one
            // at 1e-310, so the comparison is with the exact values)
            let m = Mat::from_fn(2, 2, |i, j| [[1.0, 1.0], [-1.0, 1.0]][i][j] * sc);
            check(&m, false);
            let flat: Vec<f64> = (0..4).map(|q| m[(q % 2, q / 2)]).collect();
            let (_, t) = real_schur(&flat, 2).expect("converges");
            let im = t[2].abs().sqrt() * t[1].abs().sqrt();
            // (plus two subnormal spacings: at 1e-310 the result is rounded to that grid)
            let tol = 4.0 * f64::EPSILON * sc + 2.0 * f64::from_bits(1);
            assert!((t[0] - sc).abs() <= tol, "{sc:e}: {t:?}");
            assert!((im - sc).abs() <= tol, "{sc:e}: {t:?}");
            let mut s = 9u64;
            for n in [3usize, 5, 17] {
                let m = Mat::from_fn(n, n, |_, _| lcg(&mut s) * sc);
                check(&m, false);
            }
        }
    }
}
