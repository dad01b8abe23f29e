//! Householder reduction to upper Hessenberg form and the O(n²) shifted Hessenberg solve
//! (Laub 1981). Private: the public entry points are in `freqresp` and `margins`.
use faer::{c64, Mat};

/// Reduce `a` (n × n, row-major copy returned) to upper Hessenberg form `H = Uᵀ A U` by
/// Householder reflections applied from both sides. Returns `(H, U)` as row-major vectors.
pub(crate) fn hessenberg(a: &Mat<f64>) -> (Vec<f64>, Vec<f64>) {
    let n = a.nrows();
    let mut h: Vec<f64> = (0..n * n).map(|k| a[(k / n, k % n)]).collect();
    let mut u = vec![0.0; n * n];
    for i in 0..n {
        u[i * n + i] = 1.0;
    }
    let mut v = vec![0.0; n];
    for k in 0..n.saturating_sub(2) {
        // x = H[k+1.., k]; reflector P = I - beta v vᵀ with P x = -sign(x0)‖x‖ e1.
        let norm = (k + 1..n).map(|i| h[i * n + k].powi(2)).sum::<f64>().sqrt();
        if norm == 0.0 {
            continue;
        }
        let x0 = h[(k + 1) * n + k];
        let alpha = if x0 >= 0.0 { -norm } else { norm };
        for i in k + 1..n {
            v[i] = h[i * n + k];
        }
        v[k + 1] -= alpha;
        let vnorm2: f64 = (k + 1..n).map(|i| v[i] * v[i]).sum();
        if vnorm2 == 0.0 {
            continue;
        }
        let beta = 2.0 / vnorm2;
        // Left: H[k+1.., j] -= beta v (vᵀ H[k+1.., j]) for j >= k.
        for j in k..n {
            let s: f64 = (k + 1..n).map(|i| v[i] * h[i * n + j]).sum::<f64>() * beta;
            for i in k + 1..n {
                h[i * n + j] -= s * v[i];
            }
        }
        // Right: H[i, k+1..] -= beta (H[i, k+1..] v) vᵀ for all rows; same on U.
        for mat in [&mut h, &mut u] {
            for i in 0..n {
                let row = &mut mat[i * n..(i + 1) * n];
                let s: f64 = (k + 1..n).map(|j| row[j] * v[j]).sum::<f64>() * beta;
                for j in k + 1..n {
                    row[j] -= s * v[j];
                }
            }
        }
        // Exact zeros below the subdiagonal.
        h[(k + 1) * n + k] = alpha;
        for i in k + 2..n {
            h[i * n + k] = 0.0;
        }
    }
    (h, u)
}

/// A system in Hessenberg coordinates, ready for repeated evaluation of `C (sI - A)⁻¹ B + D`.
#[derive(Debug, Clone)]
pub(crate) struct HessSystem {
    pub n: usize,
    pub m: usize,
    pub p: usize,
    /// Upper Hessenberg H, row-major n × n.
    h: Vec<f64>,
    /// Uᵀ B, row-major n × m.
    bt: Vec<f64>,
    /// C U, row-major p × n.
    ct: Vec<f64>,
    /// D, row-major p × m.
    d: Vec<f64>,
}

/// Scratch space for one evaluation (reused along a frequency sweep).
pub(crate) struct Scratch {
    m: Vec<c64>,
    x: Vec<c64>,
}

impl HessSystem {
    /// Reduce once (dimensions must already be checked).
    pub fn new(a: &Mat<f64>, b: &Mat<f64>, c: &Mat<f64>, d: &Mat<f64>) -> Self {
        let n = a.nrows();
        let m = b.ncols();
        let p = c.nrows();
        let (h, u) = hessenberg(a);
        let mut bt = vec![0.0; n * m];
        for i in 0..n {
            for j in 0..m {
                bt[i * m + j] = (0..n).map(|k| u[k * n + i] * b[(k, j)]).sum();
            }
        }
        let mut ct = vec![0.0; p * n];
        for i in 0..p {
            for j in 0..n {
                ct[i * n + j] = (0..n).map(|k| c[(i, k)] * u[k * n + j]).sum();
            }
        }
        let dd = (0..p * m).map(|k| d[(k / m, k % m)]).collect();
        Self {
            n,
            m,
            p,
            h,
            bt,
            ct,
            d: dd,
        }
    }

    pub fn scratch(&self) -> Scratch {
        Scratch {
            m: vec![c64::new(0.0, 0.0); self.n * self.n],
            x: vec![c64::new(0.0, 0.0); self.n * self.m],
        }
    }

    /// Evaluate `G(s)` into `out` (row-major p × m). Returns `Err(pivot)` when `sI - H` is
    /// exactly singular (s is an eigenvalue to working precision of the elimination).
    pub fn eval_into(&self, s: c64, sc: &mut Scratch, out: &mut [c64]) -> Result<(), usize> {
        let (n, m, p) = (self.n, self.m, self.p);
        if m == 0 || p == 0 {
            return Ok(());
        }
        if n == 0 {
            // A static gain: G = D.
            for (o, &dv) in out.iter_mut().zip(&self.d) {
                *o = c64::new(dv, 0.0);
            }
            return Ok(());
        }
        let mm = &mut sc.m;
        let x = &mut sc.x;
        // M = sI - H (upper Hessenberg part only is ever read).
        for i in 0..n {
            let lo = i.saturating_sub(1);
            for j in lo..n {
                mm[i * n + j] = c64::new(-self.h[i * n + j], 0.0);
            }
            mm[i * n + i] += s;
        }
        for (xi, bi) in x.iter_mut().zip(&self.bt) {
            *xi = c64::new(*bi, 0.0);
        }
        // Elimination with partial pivoting between rows k and k+1.
        for k in 0..n.saturating_sub(1) {
            let piv = mm[k * n + k];
            let sub = mm[(k + 1) * n + k];
            if sub.norm_sqr() > piv.norm_sqr() {
                for j in k..n {
                    mm.swap(k * n + j, (k + 1) * n + j);
                }
                for j in 0..m {
                    x.swap(k * m + j, (k + 1) * m + j);
                }
            }
            let piv = mm[k * n + k];
            if piv.norm_sqr() == 0.0 {
                return Err(k);
            }
            let l = mm[(k + 1) * n + k] / piv;
            if l.norm_sqr() != 0.0 {
                let (top, bot) = mm.split_at_mut((k + 1) * n);
                let rk = &top[k * n..k * n + n];
                let rk1 = &mut bot[..n];
                for (y, &v) in rk1[k + 1..].iter_mut().zip(&rk[k + 1..]) {
                    *y -= l * v;
                }
                let (xt, xb) = x.split_at_mut((k + 1) * m);
                for (y, &v) in xb[..m].iter_mut().zip(&xt[k * m..]) {
                    *y -= l * v;
                }
            }
        }
        // Back substitution with the upper triangle.
        for i in (0..n).rev() {
            let piv = mm[i * n + i];
            if piv.norm_sqr() == 0.0 {
                return Err(i);
            }
            let inv = piv.inv();
            let (xt, xb) = x.split_at_mut((i + 1) * m);
            let xi = &mut xt[i * m..];
            for (&hij, xr) in mm[i * n + i + 1..(i + 1) * n]
                .iter()
                .zip(xb.chunks_exact(m))
            {
                for (y, &v) in xi.iter_mut().zip(xr) {
                    *y -= hij * v;
                }
            }
            for v in xi.iter_mut().take(m) {
                *v *= inv;
            }
        }
        // G = Ct X + D.
        for ((orow, drow), crow) in out
            .chunks_exact_mut(m)
            .zip(self.d.chunks_exact(m))
            .zip(self.ct.chunks_exact(n))
            .take(p)
        {
            for (o, &dv) in orow.iter_mut().zip(drow) {
                *o = c64::new(dv, 0.0);
            }
            for (&cik, xr) in crow.iter().zip(x.chunks_exact(m)) {
                if cik != 0.0 {
                    for (o, &v) in orow.iter_mut().zip(xr) {
                        *o += v * cik;
                    }
                }
            }
        }
        Ok(())
    }

    /// Convenience: evaluate one entry (allocates scratch).
    pub fn eval_entry(&self, s: c64, out: usize, inp: usize) -> Option<c64> {
        let mut sc = self.scratch();
        let mut g = vec![c64::new(0.0, 0.0); self.p * self.m];
        self.eval_into(s, &mut sc, &mut g).ok()?;
        Some(g[out * self.m + inp])
    }

    /// Evaluate the full matrix (allocates).
    pub fn eval(&self, s: c64) -> Option<Vec<c64>> {
        let mut sc = self.scratch();
        let mut g = vec![c64::new(0.0, 0.0); self.p * self.m];
        self.eval_into(s, &mut sc, &mut g).ok()?;
        Some(g)
    }
}

/// Frequencies evaluated together by [`HessSystem::eval_lanes_into`]: the real Hessenberg matrix
/// is shared and only the shift differs, so four solves run side by side in SIMD lanes.
pub(crate) const LANES: usize = 4;

type Lane = [f64; LANES];
// The lane code indexes several arrays by one lane index `l` (`for l in 0..LANES`): that is the
// form the vectoriser recognises and the clearest statement of "the same operation in each lane".

/// LANES complex numbers, real and imaginary parts apart (structure of arrays).
#[derive(Clone, Copy)]
struct CLane {
    re: Lane,
    im: Lane,
}

const CZERO: CLane = CLane {
    re: [0.0; LANES],
    im: [0.0; LANES],
};

#[allow(clippy::needless_range_loop)]
impl CLane {
    /// self −= a·b (num-complex's product formula, no fused multiply–add).
    #[inline(always)]
    fn sub_mul(&mut self, a: &CLane, b: &CLane) {
        for l in 0..LANES {
            self.re[l] -= a.re[l] * b.re[l] - a.im[l] * b.im[l];
            self.im[l] -= a.re[l] * b.im[l] + a.im[l] * b.re[l];
        }
    }

    #[inline(always)]
    fn norm_sqr(&self) -> Lane {
        std::array::from_fn(|l| self.re[l] * self.re[l] + self.im[l] * self.im[l])
    }
}

/// Scratch space for [`HessSystem::eval_lanes_into`].
pub(crate) struct LaneScratch {
    m: Vec<CLane>,
    x: Vec<CLane>,
}

#[allow(clippy::needless_range_loop)]
impl HessSystem {
    pub fn lane_scratch(&self) -> LaneScratch {
        LaneScratch {
            m: vec![CZERO; self.n * self.n],
            x: vec![CZERO; self.n * self.m],
        }
    }

    /// [`Self::eval_into`] at [`LANES`] points at once; `out` holds the LANES row-major p × m
    /// results one after another. The arithmetic is the scalar path's operation for operation
    /// (same pivot choices, the same complex product, quotient and inverse formulas, no fused
    /// multiply–add), so the results are bit-identical to it; only the data layout differs
    /// (structure of arrays, which the compiler turns into vector instructions). Returns `Err(())`
    /// when any lane meets an exactly zero pivot; the caller then re-evaluates the lanes one by
    /// one to name the frequency.
    pub fn eval_lanes_into(
        &self,
        s: [c64; LANES],
        sc: &mut LaneScratch,
        out: &mut [c64],
    ) -> Result<(), ()> {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU supports AVX2 (checked just above); the function has no other
                // precondition.
                return unsafe { self.eval_lanes_avx2(s, sc, out) };
            }
        }
        self.eval_lanes_generic(s, sc, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn eval_lanes_avx2(
        &self,
        s: [c64; LANES],
        sc: &mut LaneScratch,
        out: &mut [c64],
    ) -> Result<(), ()> {
        self.eval_lanes_generic(s, sc, out)
    }

    #[inline(always)]
    fn eval_lanes_generic(
        &self,
        s: [c64; LANES],
        sc: &mut LaneScratch,
        out: &mut [c64],
    ) -> Result<(), ()> {
        let (n, m, p) = (self.n, self.m, self.p);
        let pm = p * m;
        if m == 0 || p == 0 {
            return Ok(());
        }
        if n == 0 {
            for blk in out.chunks_exact_mut(pm).take(LANES) {
                for (o, &dv) in blk.iter_mut().zip(&self.d) {
                    *o = c64::new(dv, 0.0);
                }
            }
            return Ok(());
        }
        let mm = &mut sc.m[..n * n];
        let x = &mut sc.x[..n * m];
        // M = sI − H on the Hessenberg pattern.
        for (i, (mrow, hrow)) in mm
            .chunks_exact_mut(n)
            .zip(self.h.chunks_exact(n))
            .enumerate()
        {
            let lo = i.saturating_sub(1);
            for (mv, &h) in mrow[lo..].iter_mut().zip(&hrow[lo..]) {
                *mv = CLane {
                    re: [-h; LANES],
                    im: [0.0; LANES],
                };
            }
            let dg = &mut mrow[i];
            for l in 0..LANES {
                dg.re[l] += s[l].re;
                dg.im[l] += s[l].im;
            }
        }
        for (xv, &b) in x.iter_mut().zip(&self.bt) {
            *xv = CLane {
                re: [b; LANES],
                im: [0.0; LANES],
            };
        }
        for k in 0..n - 1 {
            let (top, bot) = mm.split_at_mut((k + 1) * n);
            let rk = &mut top[k * n + k..];
            let rk1 = &mut bot[k..n];
            let (xt, xb) = x.split_at_mut((k + 1) * m);
            let xk = &mut xt[k * m..];
            let xk1 = &mut xb[..m];
            let (pn, sn) = (rk[0].norm_sqr(), rk1[0].norm_sqr());
            let swap: [bool; LANES] = std::array::from_fn(|l| sn[l] > pn[l]);
            if swap.iter().any(|&w| w) {
                for (a, b) in rk.iter_mut().zip(rk1.iter_mut()) {
                    lane_swap(a, b, &swap);
                }
                for (a, b) in xk.iter_mut().zip(xk1.iter_mut()) {
                    lane_swap(a, b, &swap);
                }
            }
            // l = M[k+1][k] / M[k][k]  (num-complex's quotient formula).
            let (pv, av) = (rk[0], rk1[0]);
            let d = pv.norm_sqr();
            if d.contains(&0.0) {
                return Err(());
            }
            let lf = CLane {
                re: std::array::from_fn(|l| (av.re[l] * pv.re[l] + av.im[l] * pv.im[l]) / d[l]),
                im: std::array::from_fn(|l| (av.im[l] * pv.re[l] - av.re[l] * pv.im[l]) / d[l]),
            };
            if lf.re.iter().chain(&lf.im).all(|&v| v == 0.0) {
                continue;
            }
            for (y, v) in rk1[1..].iter_mut().zip(&rk[1..]) {
                y.sub_mul(&lf, v);
            }
            for (y, v) in xk1.iter_mut().zip(xk.iter()) {
                y.sub_mul(&lf, v);
            }
        }
        for i in (0..n).rev() {
            let row = &mm[i * n..(i + 1) * n];
            let (xt, xb) = x.split_at_mut((i + 1) * m);
            let xi = &mut xt[i * m..];
            for (hij, xr) in row[i + 1..].iter().zip(xb.chunks_exact(m)) {
                for (y, v) in xi.iter_mut().zip(xr) {
                    y.sub_mul(hij, v);
                }
            }
            let d = row[i].norm_sqr();
            if d.contains(&0.0) {
                return Err(());
            }
            let inv = CLane {
                re: std::array::from_fn(|l| row[i].re[l] / d[l]),
                im: std::array::from_fn(|l| -row[i].im[l] / d[l]),
            };
            for v in xi.iter_mut() {
                let w = *v;
                for l in 0..LANES {
                    v.re[l] = w.re[l] * inv.re[l] - w.im[l] * inv.im[l];
                    v.im[l] = w.re[l] * inv.im[l] + w.im[l] * inv.re[l];
                }
            }
        }
        // G = Ct X + D, accumulated per output row over the states, then written lane by lane.
        let mut acc = [CZERO; 16];
        for (r, (crow, drow)) in self
            .ct
            .chunks_exact(n)
            .zip(self.d.chunks_exact(m))
            .enumerate()
        {
            for c0 in (0..m).step_by(acc.len()) {
                let w = (m - c0).min(acc.len());
                for (a, &dv) in acc.iter_mut().zip(&drow[c0..c0 + w]) {
                    *a = CLane {
                        re: [dv; LANES],
                        im: [0.0; LANES],
                    };
                }
                for (&cik, xr) in crow.iter().zip(x.chunks_exact(m)) {
                    if cik != 0.0 {
                        for (a, v) in acc.iter_mut().zip(&xr[c0..c0 + w]) {
                            for l in 0..LANES {
                                a.re[l] += v.re[l] * cik;
                                a.im[l] += v.im[l] * cik;
                            }
                        }
                    }
                }
                for (c, a) in acc.iter().take(w).enumerate() {
                    for l in 0..LANES {
                        out[l * pm + r * m + c0 + c] = c64::new(a.re[l], a.im[l]);
                    }
                }
            }
        }
        Ok(())
    }
}

#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn lane_swap(a: &mut CLane, b: &mut CLane, swap: &[bool; LANES]) {
    // Branch-free per-lane select (a blend instruction), not a data-dependent branch.
    let (a0, b0) = (*a, *b);
    for l in 0..LANES {
        let w = swap[l];
        a.re[l] = if w { b0.re[l] } else { a0.re[l] };
        b.re[l] = if w { a0.re[l] } else { b0.re[l] };
        a.im[l] = if w { b0.im[l] } else { a0.im[l] };
        b.im[l] = if w { a0.im[l] } else { b0.im[l] };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn hessenberg_is_similarity_and_orthogonal() {
        let n = 7;
        let a = Mat::from_fn(n, n, |i, j| {
            ((i * 7 + j * 3) % 11) as f64 - 5.0 + (i as f64) * 0.1
        });
        let (h, u) = hessenberg(&a);
        let anorm = (0..n * n)
            .map(|k| a[(k / n, k % n)].powi(2))
            .sum::<f64>()
            .sqrt();
        let tol = 64.0 * n as f64 * f64::EPSILON * anorm;
        // U H Uᵀ = A and UᵀU = I; H zero below the subdiagonal.
        for i in 0..n {
            for j in 0..n {
                let mut s = 0.0;
                let mut o = 0.0;
                for k in 0..n {
                    for l in 0..n {
                        s += u[i * n + k] * h[k * n + l] * u[j * n + l];
                    }
                    o += u[k * n + i] * u[k * n + j];
                }
                let e = (s - a[(i, j)]).abs();
                assert!(
                    e <= tol,
                    "A reconstruction ({i},{j}): error {e:e} > tol {tol:e}"
                );
                let want = if i == j { 1.0 } else { 0.0 };
                let e2 = (o - want).abs();
                let tol2 = 64.0 * n as f64 * f64::EPSILON;
                assert!(
                    e2 <= tol2,
                    "UᵀU ({i},{j}) = {o}, expected {want}, tol {tol2:e}"
                );
                if i > j + 1 {
                    assert!(
                        h[i * n + j] == 0.0,
                        "H({i},{j}) = {} not zero",
                        h[i * n + j]
                    );
                }
            }
        }
    }

    /// The lane path must be the scalar path bit for bit (same operations in the same order), at
    /// points on the imaginary axis and on the unit circle, with and without row swaps.
    #[test]
    fn lanes_equal_scalar_bit_for_bit() {
        let n = 9;
        let a = Mat::from_fn(n, n, |i, j| {
            (((i * 13 + j * 7) % 17) as f64 - 8.0) * 0.37 + if i == j { -2.0 } else { 0.0 }
        });
        let b = Mat::from_fn(n, 3, |i, j| ((i + 2 * j) % 5) as f64 - 2.0);
        let c = Mat::from_fn(2, n, |i, j| {
            if (i + j) % 3 == 0 {
                0.0
            } else {
                1.0 + j as f64
            }
        });
        let d = Mat::from_fn(2, 3, |i, j| (i * 3 + j) as f64 * 0.1);
        let sys = HessSystem::new(&a, &b, &c, &d);
        let pm = 6;
        let mut lsc = sys.lane_scratch();
        let mut sc = sys.scratch();
        for pts in [
            [0.01, 0.7, 3.0, 40.0].map(|w| c64::new(0.0, w)),
            [0.1, 1.3, 2.9, 3.1].map(|w: f64| c64::new(w.cos(), w.sin())),
        ] {
            let mut lanes = vec![c64::new(0.0, 0.0); LANES * pm];
            sys.eval_lanes_into(pts, &mut lsc, &mut lanes).unwrap();
            // The portable path (no AVX2) computes the same bits.
            let mut portable = vec![c64::new(0.0, 0.0); LANES * pm];
            sys.eval_lanes_generic(pts, &mut lsc, &mut portable)
                .unwrap();
            assert_eq!(lanes, portable);
            let mut one = vec![c64::new(0.0, 0.0); pm];
            for (l, &s) in pts.iter().enumerate() {
                sys.eval_into(s, &mut sc, &mut one).unwrap();
                assert_eq!(&lanes[l * pm..(l + 1) * pm], &one[..], "lane {l}, s = {s}");
            }
        }
    }
}
