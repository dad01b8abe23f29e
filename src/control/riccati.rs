//! Continuous and discrete algebraic Riccati equations (see the [module docs](super) for the
//! equations, method, references and FAQ).
#![allow(non_snake_case)]

use super::error::{all_finite, check_finite, check_shape, ControlError};
use super::householder::SumOfSquares;
use super::lyapunov::{LyapunovOperator, RealSchur};
use super::product::{matmul, mm};
use super::{gauss_jordan, sign_pass, symmetric_inverse};
use faer::linalg::solvers::{DenseSolveCore, Solve};
use faer::{c64, Mat, MatRef, Side};

/// Knobs of the Riccati solvers. Every field has a documented default.
#[derive(Clone, Debug)]
pub struct RiccatiSettings {
    /// Maximum Newton iterations of the matrix sign function. Default 100 (with determinant
    /// scaling it typically needs 8–20).
    pub max_sign_iterations: usize,
    /// Maximum Newton(–Kleinman / Hewer) refinement steps. Default 10. Refinement stops earlier when
    /// the relative residual is ≤ `refinement_target_factor`·n·ε or stops decreasing. With at
    /// least 8 allowed and Q̃ ⪰ 0 verified, a refinement still improving at its last step
    /// (linear convergence: a critical problem) is refused as [`ControlError::NotDichotomic`].
    pub max_refinement_steps: usize,
    /// Refinement goal as a multiple c of n·ε (dimensionless). Default 1.
    pub refinement_target_factor: f64,
    /// Reject the solution when its relative residual is above this bound (dimensionless).
    /// Default 1e-8 (about √ε).
    pub max_relative_residual: f64,
    /// Check that Q − N R⁻¹ Nᵀ ⪰ 0 (default true). Some published benchmarks (CAREX 11, DAREX 4
    /// without its cross term) have indefinite Q yet a stabilising solution; they turn this off.
    pub require_psd_q: bool,
    /// Estimate the condition number and forward error (default true). They take the
    /// closed loop's real Schur form and two triangular Lyapunov/Stein solves in its basis
    /// (P = −Ω⁻¹(I) and the Newton correction), which the separation test takes either way
    /// below order 100 (with a third, the Gramian's, where its bound from P is above 1e-3):
    /// the setting saves time only from order 100, where without it the Schur form, the
    /// solves and the separation test are skipped.
    pub estimate_condition: bool,
    /// Solve in the balanced state x̃ = T⁻¹x (default true; T diagonal, powers of two, from the
    /// Hamiltonian: `balance::hamiltonian_scaling`). X and K are returned in the
    /// caller's coordinates (exactly mapped); the certificate is that of the balanced problem
    /// and names T ([`Certificate::state_scaling`]).
    pub balance: bool,
}

impl Default for RiccatiSettings {
    fn default() -> Self {
        Self {
            max_sign_iterations: 100,
            max_refinement_steps: 10,
            refinement_target_factor: 1.0,
            max_relative_residual: 1e-8,
            require_psd_q: true,
            estimate_condition: true,
            balance: true,
        }
    }
}

/// What the solver can vouch for about its answer.
#[derive(Clone, Debug, PartialEq)]
pub struct Certificate {
    /// Relative residual (definition in the [module docs](super)).
    pub relative_residual: f64,
    /// ‖Res(X)‖_F, absolute.
    pub residual_norm: f64,
    /// Relative condition number of X: for the CARE an upper bound of Byers'; for the DARE
    /// not a bound of SB02RD's (see module docs; NaN when not estimated).
    pub condition_estimate: f64,
    /// Estimated relative forward error ‖X − X_true‖_F/‖X‖_F (NaN when not estimated).
    pub forward_error_estimate: f64,
    /// CARE: min |Re λ| over the closed-loop (= stable Hamiltonian) eigenvalues. DARE: min (1 − |λ|)
    /// over the closed-loop eigenvalues (distance of the pencil's stable eigenvalues from the unit
    /// circle).
    pub imaginary_axis_distance: f64,
    /// Threshold below which `imaginary_axis_distance` would have been rejected.
    pub dichotomy_threshold: f64,
    /// Bound of ‖Ω⁻¹‖ (1/sep), the closed-loop Lyapunov/Stein operator's inverse:
    /// ‖Ω⁻¹(I)‖_F, at least its Frobenius-induced norm and at most √n times that norm on
    /// symmetric matrices (see module docs).
    pub inverse_sep_estimate: f64,
    /// ρ(Z·E): the Newton correction E at X against the gap Z⁻¹ = X₊ − X₋ between the stabilising
    /// and the anti-stabilising solution (dimensionless, invariant under a change of state
    /// coordinates; [`SEPARATION_LIMIT`] is the largest accepted). Small when X is resolved
    /// (≤ 1.3e-4 on every solved CAREX case); below 1e-3 a cheaper upper bound may be reported
    /// instead: tr G·tr P·‖E‖_F (P = −Ω⁻¹(I), no Gramian solved), or ‖Z‖_F‖E‖_F. NaN when not
    /// computed (orders ≥ 100 without the condition estimate).
    pub separation: f64,
    /// Newton refinement steps accepted.
    pub refinement_steps: usize,
    /// Matrix sign function iterations.
    pub sign_iterations: usize,
    /// Scaling factor s (X = s·X̂; the scaled problem has ‖sG‖_F = ‖Q̃/s‖_F).
    pub scaling: f64,
    /// The state scaling T = diag(t) of a balanced solve ([`RiccatiSettings::balance`]), or
    /// `None` (T = I). With T, every other field refers to the balanced problem in x̃ = T⁻¹x
    /// (Ã = T⁻¹AT, B̃ = T⁻¹B, Q̃ = TQT, Ñ = TN, X̃ = TXT): the relative residual is that of X̃,
    /// and the forward-error estimate bounds ‖T(X − X₊)T‖_F/‖TXT‖_F. The eigenvalues, the
    /// boundary distance and the separation ratio do not depend on the coordinates.
    pub state_scaling: Option<Vec<f64>>,
    /// Method description.
    pub method: String,
}

/// A stabilising Riccati solution with its gain and certificate.
#[derive(Clone, Debug)]
pub struct RiccatiSolution {
    /// The stabilising solution X (symmetric).
    pub x: Mat<f64>,
    /// The gain K for u = −K x.
    pub k: Mat<f64>,
    /// Eigenvalues of A − BK as (re, im), sorted by (re, im) ascending.
    pub closed_loop_eigenvalues: Vec<(f64, f64)>,
    /// Accuracy certificate.
    pub certificate: Certificate,
}

const SIGN_FAILED: &str = "the matrix sign iteration did not converge";
const NEAR_BOUNDARY: &str = "a closed-loop eigenvalue lies within the threshold";
const SINGULAR_CLOSED_LOOP: &str = "the closed loop's Lyapunov (Stein) operator is singular to \
     working precision (eigenvalues with λᵢ + λⱼ ≈ 0, resp. λᵢλⱼ ≈ 1)";
const LINEAR_REFINEMENT: &str = "the Newton refinement was still converging after its last \
     allowed step, i.e. only linearly — the signature of closed-loop eigenvalues on the \
     stability boundary (Guo & Lancaster 1998); the computed distance is that of the closed loop \
     of the unconverged X";

/// Whether the Newton refinement ran out of steps while still lowering the residual above its
/// target. Where the stabilising solution exists (closed loop strictly stable) Newton's method
/// converges quadratically, and from the sign function's X the refinement needs at most two
/// steps on every CAREX/DAREX case and seeded random problem up to n = 60 (measured); where the
/// closed loop has eigenvalues on the boundary its Fréchet derivative is singular and it
/// converges only linearly, the error halving per step (Guo & Lancaster 1998, "Analysis and
/// modification of Newton's method for algebraic Riccati equations", Math. Comp. 67; Guo 1998,
/// SIAM J. Matrix Anal. Appl. 20, for the DARE). Judged only when at least
/// [`MIN_STEPS_FOR_RATE`] steps were allowed, and only when Q̃ ⪰ 0 was verified
/// (`require_psd_q`): the quadratic, monotone convergence is Kleinman's theorem for Q̃ ⪰ 0
/// (Kleinman 1968; Hewer 1971 for the DARE). With an indefinite Q̃ an independent review found
/// solvable nearly-critical problems (Hamiltonian eigenvalues 1e-7 … 1e-4 from the axis) whose
/// refinement ran linearly for 12–16 steps before turning quadratic; with Q̃ ⪰ 0, about 1 300
/// nearly-critical problems (Q = εI or εCᵀC, ε = 1e-16 … 1e-6, n ≤ 20) needed at most 6.
fn refinement_exhausted(steps: usize, s: &RiccatiSettings, rel: f64, target: f64) -> bool {
    s.require_psd_q
        && s.max_refinement_steps >= MIN_STEPS_FOR_RATE
        && steps == s.max_refinement_steps
        && rel > target
}

/// Fewest allowed refinement steps from which running out of them counts as linear convergence:
/// from the sign function's X the refinement needed at most two steps on the benchmark sets and
/// at most six on the review's nearly-critical problems with Q̃ ⪰ 0.
const MIN_STEPS_FOR_RATE: usize = 8;

/// The final acceptance of a CARE or DARE solution: closed-loop eigenvalues farther than the
/// dichotomy threshold from the stability boundary, a refinement that did not converge only
/// linearly (`exhausted`, [`refinement_exhausted`]), and a relative residual within the bound.
#[allow(clippy::too_many_arguments)]
fn accept(
    dist: f64,
    threshold: f64,
    discrete: bool,
    exhausted: bool,
    rel: f64,
    bound: f64,
    steps: usize,
) -> Result<(), ControlError> {
    if dist <= threshold {
        return Err(ControlError::NotDichotomic {
            reason: NEAR_BOUNDARY,
            distance: dist,
            threshold,
            discrete,
        });
    }
    // a refinement that converged only linearly ([`refinement_exhausted`])
    if exhausted {
        return Err(ControlError::NotDichotomic {
            reason: LINEAR_REFINEMENT,
            distance: dist,
            threshold,
            discrete,
        });
    }
    if rel.is_nan() || rel > bound {
        return Err(ControlError::ResidualTooLarge {
            relative_residual: rel,
            bound,
            steps,
        });
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// small helpers

/// Frobenius norm: the plain sum of squares when it stays clear of overflow and underflow (then its
/// relative error is at most (mn + 1)·ε, Higham, *Accuracy and Stability*, §3.1), else faer's
/// scaled, overflow-safe norm (which took 7 % of an n = 17 CARE solve's wall time).
fn fro(m: MatRef<'_, f64>) -> f64 {
    // (the solve takes a dozen such norms: on partial sums, not one latency chain)
    let mut acc = SumOfSquares::default();
    for j in 0..m.ncols() {
        let col = m.col(j);
        acc.add(m.nrows(), |i| col[i]);
    }
    let s = acc.total();
    // below MIN_POSITIVE/ε the squares of small entries may have underflowed
    if s.is_finite() && s >= f64::MIN_POSITIVE / f64::EPSILON {
        s.sqrt()
    } else {
        m.norm_l2()
    }
}

fn sym(m: MatRef<'_, f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| 0.5 * (m[(i, j)] + m[(j, i)]))
}

fn scaled(m: MatRef<'_, f64>, s: f64) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| s * m[(i, j)])
}

/// Symmetric part of `m` after checking ‖M − Mᵀ‖_F ≤ 100·n·ε·‖M‖_F.
fn checked_symmetric(name: &'static str, m: MatRef<'_, f64>) -> Result<Mat<f64>, ControlError> {
    let n = m.nrows();
    // ‖M − Mᵀ‖_F² = 2·Σ_{i>j} (mᵢⱼ − mⱼᵢ)², without forming M − Mᵀ; by `fro` when the sum
    // may have lost small squares to underflow
    let (mut asym2, mut any) = (0.0, false);
    for j in 0..n {
        for i in j + 1..n {
            let d = m[(i, j)] - m[(j, i)];
            any |= d != 0.0;
            asym2 += 2.0 * (d * d);
        }
    }
    let asym = if !any {
        0.0
    } else if asym2.is_finite() && asym2 >= f64::MIN_POSITIVE / f64::EPSILON {
        asym2.sqrt()
    } else {
        fro((m - m.transpose()).as_ref())
    };
    let tol = 100.0 * n as f64 * f64::EPSILON * fro(m);
    if asym > tol {
        return Err(ControlError::NotSymmetric {
            matrix: name,
            asymmetry: asym,
            tolerance: tol,
        });
    }
    Ok(sym(m))
}

fn min_sym_eigenvalue(m: MatRef<'_, f64>) -> f64 {
    match m.self_adjoint_eigenvalues(Side::Lower) {
        Ok(v) => v.first().copied().unwrap_or(f64::NAN),
        Err(_) => f64::NAN,
    }
}

/// Sorted eigenvalues of a real square matrix as (re, im).
pub(crate) fn sorted_eigenvalues(m: MatRef<'_, f64>) -> Result<Vec<(f64, f64)>, ControlError> {
    let ev = m.eigenvalues().map_err(|_| ControlError::NoConvergence {
        stage: "eigenvalues",
    })?;
    let mut v: Vec<(f64, f64)> = ev.iter().map(|z| (z.re, z.im)).collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    Ok(v)
}

// ---------------------------------------------------------------------------------------------
// validated, reduced problem

/// Validated problem data (Q, R symmetrised).
struct Data {
    a: Mat<f64>,
    b: Mat<f64>,
    q: Mat<f64>,
    r: Mat<f64>,
    nt: Option<Mat<f64>>, // Nᵀ (m×n)
}

/// The validated problem after the cross-term reduction Ã = A − B R⁻¹ Nᵀ, Q̃ = Q − N R⁻¹ Nᵀ,
/// G = B R⁻¹ Bᵀ.
struct Reduced {
    n: usize,
    d: Data,
    at: Mat<f64>,
    qt: Mat<f64>,
    g: Mat<f64>,
    /// The gain factor F = BL⁻ᵀ (R = LLᵀ), G = FFᵀ: the CARE residual's quadratic term is formed
    /// as (XF)(XF)ᵀ.
    f: Mat<f64>,
    /// ‖Q̃‖_F, ‖Ã‖_F and ‖G‖_F, taken once (the scaling factor and every CARE residual use them)
    norms: [f64; 3],
    /// N R⁻¹ Nᵀ with a cross term (its norm scales the PSD test's tolerance; [`balanced`]
    /// repeats the test in the balanced coordinates)
    nrn: Option<Mat<f64>>,
}

fn validate(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    nmat: Option<MatRef<'_, f64>>,
    s: &RiccatiSettings,
) -> Result<Reduced, ControlError> {
    let n = a.nrows();
    if n == 0 || a.ncols() == 0 {
        return Err(ControlError::Empty {
            matrix: "A",
            rows: a.nrows(),
            cols: a.ncols(),
        });
    }
    check_shape("A", a, n, n)?;
    if b.nrows() != n {
        return Err(ControlError::DimensionMismatch {
            matrix: "B",
            expected: (n, b.ncols()),
            found: (b.nrows(), b.ncols()),
        });
    }
    let m = b.ncols();
    if m == 0 {
        return Err(ControlError::Empty {
            matrix: "B",
            rows: b.nrows(),
            cols: 0,
        });
    }
    check_shape("Q", q, n, n)?;
    check_shape("R", r, m, m)?;
    if let Some(nm) = nmat {
        check_shape("N", nm, n, m)?;
    }
    check_finite("A", a)?;
    check_finite("B", b)?;
    check_finite("Q", q)?;
    check_finite("R", r)?;
    if let Some(nm) = nmat {
        check_finite("N", nm)?;
    }
    let q = checked_symmetric("Q", q)?;
    let r = checked_symmetric("R", r)?;
    let llt = r
        .llt(Side::Lower)
        .map_err(|_| ControlError::NotPositiveDefinite {
            matrix: "R",
            min_eigenvalue: min_sym_eigenvalue(r.as_ref()),
        })?;
    let f = lower_factor_solve(&llt, b);
    let g = gram(f.as_ref());
    let (at, qt, nt, nrn) = match nmat {
        None => (a.to_owned(), q.clone(), None, None),
        Some(nm) => {
            let rinv_nt = llt.solve(nm.transpose());
            let nrn = sym(mm(nm, rinv_nt.as_ref()).as_ref());
            let at = a - mm(b, rinv_nt.as_ref());
            let qt = &q - &nrn;
            if s.require_psd_q {
                check_psd(qt.as_ref(), fro(q.as_ref()).max(fro(nrn.as_ref())))?;
            }
            (at, qt, Some(nm.transpose().to_owned()), Some(nrn))
        }
    };
    // (without N, Q̃ is Q)
    let nq = fro(qt.as_ref());
    if nmat.is_none() && s.require_psd_q {
        check_psd(qt.as_ref(), nq)?;
    }
    if !all_finite(g.as_ref()) || !all_finite(at.as_ref()) || !all_finite(qt.as_ref()) {
        return Err(ControlError::Singular { matrix: "R" });
    }
    Ok(Reduced {
        n,
        d: Data {
            a: a.to_owned(),
            b: b.to_owned(),
            q,
            r,
            nt,
        },
        norms: [nq, fro(at.as_ref()), fro(g.as_ref())],
        at,
        qt,
        g,
        f,
        nrn,
    })
}

/// λ_min(Q̃) ≥ −n·ε·scale, scale = max(‖Q‖_F, ‖N R⁻¹ Nᵀ‖_F).
///
/// A Cholesky factorisation of Q̃ + tol·I decides first: it exists exactly when λ_min(Q̃) > −tol,
/// up to the factorisation's own backward error (Higham, *Accuracy and Stability*, Thm 10.7), the
/// same rounding level as the eigenvalue test. Only when it fails is λ_min computed, to decide
/// and to report it (validation of an n = 17 CARE: 0.20 M → 0.08 M instructions).
fn check_psd(qt: MatRef<'_, f64>, scale: f64) -> Result<(), ControlError> {
    let n = qt.nrows();
    let tol = n as f64 * f64::EPSILON * scale;
    if tol > 0.0 && cholesky_exists(qt, tol) {
        return Ok(());
    }
    let lmin = min_sym_eigenvalue(qt);
    if lmin.is_nan() || lmin < -tol {
        return Err(ControlError::NotPositiveSemidefinite {
            min_eigenvalue: lmin,
            tolerance: tol,
        });
    }
    Ok(())
}

/// Whether the Cholesky factorisation of M + shift·I (lower triangle of M read) runs to the end
/// with positive pivots: the test of [`check_psd`] (right-looking, columns contiguous; faer's
/// `llt` of the shifted copy took most of an n = 17 validation's PSD check, 1.6 µs).
fn cholesky_exists(m: MatRef<'_, f64>, shift: f64) -> bool {
    let n = m.nrows();
    let mut l = vec![0.0; n * n];
    for j in 0..n {
        for i in j..n {
            l[i + j * n] = m[(i, j)];
        }
        l[j + j * n] += shift;
    }
    for j in 0..n {
        let d = l[j + j * n];
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let ljj = d.sqrt();
        let (done, rest) = l.split_at_mut((j + 1) * n);
        let col = &mut done[j * n + j..];
        col[0] = ljj;
        for v in col[1..].iter_mut() {
            *v /= ljj;
        }
        for (q, later) in rest.chunks_exact_mut(n).enumerate() {
            let k = j + 1 + q;
            let lkj = col[k - j];
            for (x, &y) in later[k..].iter_mut().zip(&col[k - j..]) {
                *x -= lkj * y;
            }
        }
    }
    true
}

/// F Fᵀ, exactly symmetric (the lower triangle by columns of F, mirrored): G = B R⁻¹ Bᵀ from
/// its factor F = B L⁻ᵀ.
fn gram(f: MatRef<'_, f64>) -> Mat<f64> {
    let n = f.nrows();
    let mut g = Mat::<f64>::zeros(n, n);
    for k in 0..f.ncols() {
        let fk = f.col(k);
        for j in 0..n {
            let fjk = fk[j];
            if fjk == 0.0 {
                continue;
            }
            for i in j..n {
                g[(i, j)] += fk[i] * fjk;
            }
        }
    }
    for j in 0..n {
        for i in j + 1..n {
            g[(j, i)] = g[(i, j)];
        }
    }
    g
}

/// Parallelism for dense kernels of order `n`: below 512 rayon's fork/join overhead outweighs the
/// gain on a small shared machine (measured: 2-core box, n = 17 solve 1.3 ms → 0.4 ms with Seq).
pub(crate) fn par_for(n: usize) -> faer::Par {
    if n < 512 {
        faer::Par::Seq
    } else {
        faer::get_global_parallelism()
    }
}

/// Inverse by LU with partial pivoting and log|det|, with explicit parallelism. `None` when a
/// pivot is zero or the result is not finite.
fn lu_inverse_logdet(w: MatRef<'_, f64>, par: faer::Par) -> Option<(Mat<f64>, f64)> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::lu::partial_pivoting::{factor, inverse};
    let n = w.nrows();
    let mut lu = w.to_owned();
    let mut perm = vec![0usize; n];
    let mut perm_inv = vec![0usize; n];
    let req = factor::lu_in_place_scratch::<usize, f64>(n, n, par, Default::default())
        .or(inverse::inverse_scratch::<usize, f64>(n, par));
    let mut buf = MemBuffer::new(req);
    let stack = MemStack::new(&mut buf);
    let (_, p) = factor::lu_in_place(
        lu.as_mut(),
        &mut perm,
        &mut perm_inv,
        par,
        stack,
        Default::default(),
    );
    let mut logdet = 0.0;
    for i in 0..n {
        let d = lu[(i, i)].abs();
        if d == 0.0 || !d.is_finite() {
            return None;
        }
        logdet += d.ln();
    }
    let mut out = Mat::<f64>::zeros(n, n);
    inverse::inverse(out.as_mut(), lu.as_ref(), lu.as_ref(), p, par, stack);
    if !all_finite(out.as_ref()) {
        return None;
    }
    Some((out, logdet))
}

// ---------------------------------------------------------------------------------------------
// matrix sign function on W = J·H (symmetric for Hamiltonian H)

/// Newton iteration for sign(H) carried out on W = J H (Byers 1987): W ← (W/c + c·J W⁻¹ J)/2,
/// c = |det W|^{1/2n} (determinant scaling, Byers 1987; Kenney & Laub 1991) until the relative
/// change is small; at order ≤ [`SCHULZ_MAX_ORDER`] the last steps are guarded Newton–Schulz
/// steps ([`newton_schulz_step`]). Returns the converged W = J·sign(H) (column-major, order
/// 2n; sign(H) = −J W) and the number of iterations (both kinds).
///
/// The iterate lives in one contiguous column-major buffer, updated, symmetrised and measured in
/// one pass per iteration.
fn sign_of_hamiltonian(
    mut w: Vec<f64>,
    nn: usize,
    max_iter: usize,
) -> Result<(Vec<f64>, usize), ControlError> {
    assert_eq!(w.len(), nn * nn, "sign_of_hamiltonian: W is not nn×nn");
    let mut v = vec![0.0; nn * nn];
    // W⁻¹ and the inverse's work space, reused across the iterations
    let mut vinv = vec![0.0; nn * nn];
    let mut inv_ws = symmetric_inverse::Workspace::default();
    let mut gj_ws = gauss_jordan::Workspace::default();
    let mut scaling = true;
    let mut schulz = false;
    // the products cost 4N³ flops against about N³ for a symmetric inversion: worth it only
    // where the inversion's overhead, not its flops, dominates (order of J·H up to 64)
    let mut schulz_allowed = nn <= SCHULZ_MAX_ORDER;
    // work space of the Newton–Schulz products, only where they may be taken
    let ws = if schulz_allowed { nn } else { 0 };
    // (plain buffers with column stride nn: a faer `Mat`'s padded column stride left
    // uninitialised rows that the product kernels read along, and stale subnormal garbage
    // there slowed a whole n = 17 solve by a third, measured)
    let (mut pj, mut m1) = (vec![0.0; ws * ws], vec![0.0; ws * ws]);
    let mut prev_rel = f64::INFINITY;
    let tol = 10.0 * nn as f64 * f64::EPSILON;
    let mut converged = false;
    let mut iters = 0;
    let par = par_for(nn);
    let singular = || ControlError::Singular {
        matrix: "J·H in the sign iteration (eigenvalue at or near 0)",
    };
    for k in 0..max_iter {
        iters = k + 1;
        // Newton–Schulz step S ← S(3I − S²)/2 on W = J·S: W ← (3W − (WJ)(WJ)W)/2, two products
        // instead of an inversion, taken only when (WJ)² = J⁻¹S²J shows ‖I − S²‖_F ≤ 1/4 (then
        // it converges, quadratically); otherwise the Newton step, and no more tries
        if schulz && !newton_schulz_step(&w, &mut v, &mut pj, &mut m1, nn, par) {
            schulz = false;
            schulz_allowed = false;
        }
        // the entrywise 1-norms of W_new and of W_new − W, and the squared Frobenius norm of
        // W_new − W
        let mut norms = sign_pass::ChangeNorms::default();
        if !schulz {
            // V = W⁻¹ and log|det W|: Gauss–Jordan up to order 64 ([`gauss_jordan`], the
            // fastest there), W being symmetric Bunch–Kaufman LDLᵀ below order 512
            // ([`symmetric_inverse`]), LU (parallel) above; the first two give V exactly
            // symmetric, the LU's is symmetrised below
            let logdet = if nn <= gauss_jordan::MAX_ORDER {
                gauss_jordan::inverse_logdet(&w, nn, &mut gj_ws, &mut vinv)
            } else if nn < 512 {
                symmetric_inverse::inverse_logdet(&w, nn, &mut inv_ws, &mut vinv)
            } else {
                let wm = MatRef::from_column_major_slice(&w, nn, nn);
                lu_inverse_logdet(wm, par).map(|(vm, logdet)| {
                    for j in 0..nn {
                        vinv[j * nn..(j + 1) * nn].copy_from_slice(vm.col_as_slice(j));
                    }
                    logdet
                })
            }
            .ok_or_else(singular)?;
            let c = if scaling {
                (logdet / nn as f64).exp()
            } else {
                1.0
            };
            // W_new = (W/c + c·J V J)/2 into V's buffer, with its norms ([`sign_pass`])
            norms = sign_pass::newton_update(&w, &vinv, &mut v, nn, c);
        }
        // symmetrise (only where W_new may not be exactly symmetric: after a Newton–Schulz
        // step or the LU inverse; the other two inverses are exactly symmetric, and then so is
        // (W/c + c·JVJ)/2 entry by entry, since (JVJ)ᵢⱼ = −a(i)a(j)·V[σ(i), σ(j)])
        if schulz || nn >= 512 {
            for j in 0..nn {
                for i in j + 1..nn {
                    let (lo, up) = (i + j * nn, j + i * nn);
                    let s = 0.5 * (v[lo] + v[up]);
                    v[lo] = s;
                    v[up] = s;
                }
            }
            norms = sign_pass::change_norms(&v, &w);
        }
        let sign_pass::ChangeNorms {
            norm,
            diff,
            diff_f2,
        } = norms;
        std::mem::swap(&mut w, &mut v);
        let rel = diff / norm.max(f64::MIN_POSITIVE);
        if !rel.is_finite() {
            return Err(ControlError::NoConvergence {
                stage: "matrix sign function",
            });
        }
        // the step just taken was unscaled: its new iterate's error is predicted from the
        // change ([`QUADRATIC_STOP`])
        let unscaled = schulz || !scaling;
        let order_two = if schulz { 1.5 } else { 0.5 };
        if unscaled && 2.0 * order_two * diff_f2 <= QUADRATIC_STOP {
            converged = true;
            break;
        }
        if rel < 1e-2 {
            scaling = false;
        }
        if rel < SCHULZ_SWITCH && schulz_allowed {
            schulz = true;
        }
        if rel <= tol || (rel < 1e-9 && rel > 0.5 * prev_rel) {
            converged = true;
            break;
        }
        prev_rel = rel;
    }
    if !converged && prev_rel > 1e-6 {
        return Err(ControlError::NoConvergence {
            stage: "matrix sign function",
        });
    }
    Ok((w, iters))
}

/// Stopping rule of the sign iteration from its quadratic convergence: stop after an unscaled
/// step whose predicted relative error is below ε/2. With S_k = S + E (E commutes with S = sign H,
/// as every iterate is a rational function of H in exact arithmetic): Newton gives
/// S_{k+1} − S = ½S_k⁻¹E², Newton–Schulz S_{k+1} − S = −(3SE² + E³)/2 (Higham, *Functions of
/// Matrices*, §5.3 and eq. 5.44 for the Newton test), so ‖S_{k+1} − S‖_F ≤ c·‖S‖₂·‖E‖_F²
/// to first order, c = ½ (with ‖S_k⁻¹‖₂ ≈ ‖S‖₂) or 3/2. ‖S‖₂ ≤ ‖S_{k+1}‖_F to first order,
/// and ‖E‖_F ≈ d = ‖S_{k+1} − S_k‖_F = ‖W_{k+1} − W_k‖_F (J is orthogonal): the relative error
/// of S_{k+1} is at most about c·d². The rule 2·c·d² ≤ ε leaves a factor 2 for the
/// higher-order terms. It saves the last step of the old rule (a change at rounding level,
/// which only confirmed convergence): at n = 17 the random benchmark stops after a
/// Newton–Schulz step with d = 5.4e-9, a predicted error of 4e-17 (its next change, measured:
/// 4e-15 absolute, at rounding level).
const QUADRATIC_STOP: f64 = f64::EPSILON;

/// Relative change of the sign iteration below which Newton–Schulz steps are tried (the
/// threshold at which determinant scaling stops). Both iterations converge quadratically to the
/// same limit; Newton–Schulz converges when ‖I − S²‖ < 1 (Kenney & Laub 1991; Higham,
/// *Functions of Matrices*, §5.3). A small relative change alone does not show that: CAREX 20's
/// Newton iterate changed by 7e-4 per step while Newton–Schulz diverged from it. So each step
/// checks ‖(WJ)² − I‖_F ≤ 1/4 first, and one failed check returns to Newton for good.
const SCHULZ_SWITCH: f64 = 1e-2;

/// Largest order of J·H for Newton–Schulz steps (see the sign iteration).
const SCHULZ_MAX_ORDER: usize = 64;

/// One Newton–Schulz step on W = J·S (see the sign iteration): V = (3W − (WJ)(WJ)W)/2, with
/// (WJ) = [−W₁₂ W₁₁; −W₂₂ W₂₁] by columns (J = [0 I; −I 0]). Returns false, leaving V
/// unspecified, when ‖(WJ)² − I‖_F > 1/4 (the step might not converge).
fn newton_schulz_step(
    w: &[f64],
    v: &mut [f64],
    pj: &mut [f64],
    m1: &mut [f64],
    nn: usize,
    par: faer::Par,
) -> bool {
    let h = nn / 2;
    let wm = MatRef::from_column_major_slice(w, nn, nn);
    for j in 0..nn {
        let (src, sign) = if j < h { (j + h, -1.0) } else { (j - h, 1.0) };
        for (p, &x) in pj[j * nn..(j + 1) * nn]
            .iter_mut()
            .zip(&w[src * nn..(src + 1) * nn])
        {
            *p = sign * x;
        }
    }
    let pj = MatRef::from_column_major_slice(pj, nn, nn);
    matmul(
        faer::MatMut::from_column_major_slice_mut(m1, nn, nn),
        pj,
        pj,
        1.0,
        par,
    );
    // ‖(WJ)² − I‖_F², four interleaved partial sums (a latency-bound reduction otherwise)
    let mut d4 = [0.0f64; 4];
    for j in 0..nn {
        let c = &m1[j * nn..(j + 1) * nn];
        let split = nn & !3;
        for (i0, x) in c[..split].chunks_exact(4).enumerate() {
            for q in 0..4 {
                let d = x[q] - if 4 * i0 + q == j { 1.0 } else { 0.0 };
                d4[q] += d * d;
            }
        }
        for (i, &x) in c.iter().enumerate().skip(split) {
            let d = x - if i == j { 1.0 } else { 0.0 };
            d4[i % 4] += d * d;
        }
    }
    let dist = (d4[0] + d4[2]) + (d4[1] + d4[3]);
    // (a NaN distance fails this test too)
    if dist.is_nan() || dist.sqrt() > 0.25 {
        return false;
    }
    matmul(
        faer::MatMut::from_column_major_slice_mut(v, nn, nn),
        MatRef::from_column_major_slice(m1, nn, nn),
        wm,
        -0.5,
        par,
    );
    for (o, &x) in v.iter_mut().zip(w) {
        *o += 1.5 * x;
    }
    true
}

/// Largest order of the stacked sign matrix (2n) for the unblocked least-squares solve in
/// [`x_from_sign`]; faer's blocked QR above it.
const SMALL_QR_ORDER: usize = 128;

/// Solve [S12; S22 + I] X = −[S11 + I; S21] in the least-squares sense (the stable invariant
/// subspace of H is ker(sign(H) + I) = range [I; X]), for S = sign(H) = −J W given the
/// column-major W of order 2n: column j of S is [−W[n.., j]; W[..n, j]].
fn x_from_sign(w: &[f64], nn: usize) -> Mat<f64> {
    let h = nn / 2;
    // column j of S into `out` (length nn)
    let s_col = |j: usize, out: &mut [f64]| {
        let c = &w[j * nn..(j + 1) * nn];
        for (o, &x) in out[..h].iter_mut().zip(&c[h..]) {
            *o = -x;
        }
        out[h..].copy_from_slice(&c[..h]);
    };
    // A = [S12; S22 + I], B = −[S11 + I; S21]
    let mut af = vec![0.0; nn * h];
    let mut bf = vec![0.0; nn * h];
    for j in 0..h {
        s_col(j + h, &mut af[j * nn..(j + 1) * nn]);
        af[j * nn + h + j] += 1.0;
        let bc = &mut bf[j * nn..(j + 1) * nn];
        s_col(j, bc);
        for b in bc.iter_mut() {
            *b = -*b;
        }
        bc[j] -= 1.0;
    }
    if nn <= SMALL_QR_ORDER {
        // unblocked Householder QR on plain buffers: at order 34 faer's blocked QR spent 21 µs
        // (a tenth of the solve) on its set-up, not on the 60 k flops
        super::householder::least_squares(&mut af, nn, h, &mut bf, h);
        return sym(MatRef::from_column_major_slice(&bf, nn, h).subrows(0, h));
    }
    let mcoef = MatRef::from_column_major_slice(&af, nn, h).to_owned();
    let mut rhs = MatRef::from_column_major_slice(&bf, nn, h).to_owned();
    // faer's low-level QR with explicit parallelism: `Mat::qr` takes the global setting
    // (threads), and at order 34 the thread hand-off cost more than the whole rest of the solve
    // (measured at n = 17: 560 µs per CARE with it, 340 µs without; most of the difference was
    // worker threads spinning on the second core)
    use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
    use faer::linalg::qr::no_pivoting::{factor, solve};
    let par = par_for(nn);
    let mut qr = mcoef;
    let bs = factor::recommended_block_size::<f64>(nn, h);
    let mut coeff = Mat::<f64>::zeros(bs, h);
    let req = StackReq::any_of(&[
        factor::qr_in_place_scratch::<f64>(nn, h, bs, par, Default::default()),
        solve::solve_lstsq_in_place_scratch::<f64>(nn, h, bs, h, par),
    ]);
    let mut buf = MemBuffer::new(req);
    let stack = MemStack::new(&mut buf);
    factor::qr_in_place(qr.as_mut(), coeff.as_mut(), par, stack, Default::default());
    solve::solve_lstsq_in_place(
        qr.as_ref(),
        coeff.as_ref(),
        qr.as_ref(),
        rhs.as_mut(),
        par,
        stack,
    );
    sym(rhs.as_ref().subrows(0, h))
}

// ---------------------------------------------------------------------------------------------
// residuals

struct CareResidual {
    res: Mat<f64>,
    rel: f64,
    denom: f64,
    /// ‖Res‖_F and ‖X‖_F
    res_norm: f64,
    xnorm: f64,
}

fn care_residual(p: &Reduced, x: MatRef<'_, f64>) -> CareResidual {
    // X symmetric: ÃᵀX = (XÃ)ᵀ; XGX = (XF)(XF)ᵀ with G = FFᵀ. Formed from the explicit G as
    // (XG)X, its rounding error grew with ‖X‖‖G‖‖X‖ instead of ‖XF‖², and where X and G are
    // large in different directions that noise alone, through the separation test's Newton
    // correction, refused well-posed problems (review: CAREX 17 in bases with κ(T) = 100,
    // ρ(Z·E) = 0.2 … 2.8 from the noise, 1e-5 with the factored form)
    let xa = mm(x, p.at.as_ref());
    let xf = mm(x, p.f.as_ref());
    let xgx = mm(xf.as_ref(), xf.transpose());
    // sym((XÃ)ᵀ + XÃ − XGX + Q̃) in one pass: M = ((XÃ)ᵀ + XÃ − XGX) + Q̃ entry by entry, then
    // (M + Mᵀ)/2, the same operations as the matrix expression (its temporaries cost about
    // 1 µs of an n = 17 solve, measured)
    let n = x.nrows();
    let m = |i: usize, j: usize| ((xa[(j, i)] + xa[(i, j)]) - xgx[(i, j)]) + p.qt[(i, j)];
    let res = Mat::from_fn(n, n, |i, j| 0.5 * (m(i, j) + m(j, i)));
    let xn = fro(x);
    let [nq, na, ng] = p.norms;
    let denom = nq + 2.0 * na * xn + ng * xn * xn;
    let res_norm = fro(res.as_ref());
    let rel = res_norm / denom.max(f64::MIN_POSITIVE);
    CareResidual {
        res,
        rel,
        denom,
        res_norm,
        xnorm: xn,
    }
}

struct DareResidual {
    res: Mat<f64>,
    rel: f64,
    denom: f64,
    /// closed loop A − BK
    acl: Mat<f64>,
    /// gain K = (R + BᵀXB)⁻¹(BᵀXA + Nᵀ)
    k: Mat<f64>,
    /// F̂ = BL̂⁻ᵀ with R + BᵀXB = L̂L̂ᵀ: Ĝ = B(R + BᵀXB)⁻¹Bᵀ = F̂F̂ᵀ, for the gap Gramian
    gf: Mat<f64>,
}

fn dare_residual(d: &Data, x: MatRef<'_, f64>) -> Result<DareResidual, ControlError> {
    let xb = mm(x, d.b.as_ref());
    let xa = mm(x, d.a.as_ref());
    let rbxb = sym((&d.r + mm(d.b.transpose(), xb.as_ref())).as_ref());
    let llt = rbxb
        .llt(Side::Lower)
        .map_err(|_| ControlError::NotPositiveDefinite {
            matrix: "R + BᵀXB",
            min_eigenvalue: min_sym_eigenvalue(rbxb.as_ref()),
        })?;
    let mut bxa_n = mm(d.b.transpose(), xa.as_ref()); // BᵀXA + Nᵀ
    if let Some(nt) = &d.nt {
        bxa_n += nt;
    }
    let k = llt.solve(&bxa_n);
    let atxa = mm(d.a.transpose(), xa.as_ref());
    let f = sym(mm(bxa_n.transpose(), k.as_ref()).as_ref());
    let res = sym((&atxa - x - &f + &d.q).as_ref());
    let denom = fro(d.q.as_ref()) + fro(x) + fro(atxa.as_ref()) + fro(f.as_ref());
    let rel = fro(res.as_ref()) / denom.max(f64::MIN_POSITIVE);
    let acl = &d.a - mm(d.b.as_ref(), k.as_ref());
    let gf = lower_factor_solve(&llt, d.b.as_ref());
    Ok(DareResidual {
        res,
        rel,
        denom,
        acl,
        k,
        gf,
    })
}

// ---------------------------------------------------------------------------------------------
// diagnosis

/// PBH rank test: for every eigenvalue λ of A not clearly inside the stability region,
/// σ_min([A − λI, B]) ≤ √ε·‖[A, B]‖_F means λ is uncontrollable. A and B are those of the
/// balanced pair (D⁻¹AD, D⁻¹B), D from Osborne's balancing of [A B; 0 0] (as SLICOT's TB01ID
/// balances a system matrix), so that the norm-based margins and threshold below do not depend
/// on the scaling of the states.
///
/// "Clearly inside" allows for the accuracy of the computed λ: to first order a backward error
/// E moves a simple eigenvalue by at most κ(λ)·‖E‖₂, κ(λ) = ‖x‖‖y‖/|yᴴx| with x, y its right and
/// left eigenvectors (Golub & Van Loan, *Matrix Computations*, 4th ed., §7.2.2), and the
/// eigenvalue routine's backward error is a small multiple of n·ε·‖A‖. So the margin of each
/// mode is 2n·ε·‖A‖_F·κ(λ) (discrete: with max(‖A‖_F, 1)), capped at √ε·max(‖A‖_F, 1), the
/// accuracy of a defective eigenvalue of a 2×2 Jordan block. (One margin √ε·‖A‖_F for all
/// modes examined — and, through a large ‖[A, B]‖, flagged — clearly stable modes of CAREX 20,
/// ‖A‖_F ≈ 6e11; the rounding level 2n·ε·‖A‖_F alone missed ill-conditioned uncontrollable
/// modes on the axis, κ ≈ 1e4, which compute at Re λ ≈ −1e-9.)
fn pbh_diagnose(a: MatRef<'_, f64>, b: MatRef<'_, f64>, discrete: bool) -> Option<ControlError> {
    let n = a.nrows();
    let m = b.ncols();
    // on the balanced pair (D⁻¹AD, D⁻¹B), D = diag(t) from Osborne's balancing in powers of two
    // (exact; the modes, their controllability and the closed loop are unchanged): the margins
    // and the rank threshold below are norm-based, and in badly scaled state coordinates ‖A‖_F
    // and ‖[A, B]‖_F are dominated by a few huge entries — measured: an undamped mode, reachable
    // but unobservable through Q, reported as "uncontrollable" once the states were scaled by
    // 1e3 (σ_min 1.2e-6 against a threshold of 1.8e-5); balanced, it is not (tests/
    // control_critical.rs, scalings 1e3 … 1e5)
    // (balancing the pair as SLICOT's TB01ID does the system matrix: the rows of [A B] and the
    // columns of A, here through the square matrix [A B; 0 0], whose zero rows leave the
    // scaling of B's columns at 1)
    let t = super::balance::balance(&super::balance::system_matrix(a, b));
    let ab = Mat::from_fn(n, n, |i, j| a[(i, j)] * t[j] / t[i]);
    let bb = Mat::from_fn(n, m, |i, j| b[(i, j)] / t[i]);
    let (a, b) = (ab.as_ref(), bb.as_ref());
    let evd = a.eigen().ok()?;
    let (u, ev) = (evd.U(), evd.S());
    // rows of U⁻¹ are the left eigenvectors with yᵢᴴxᵢ = 1, so κᵢ = ‖U[:, i]‖·‖U⁻¹[i, :]‖
    let uinv = u.full_piv_lu().inverse();
    let na = fro(a);
    let nab = (na * na + fro(b).powi(2)).sqrt();
    let scale = if discrete { na.max(1.0) } else { na };
    let cap = f64::EPSILON.sqrt() * na.max(1.0);
    let threshold = f64::EPSILON.sqrt() * nab.max(f64::MIN_POSITIVE);
    // the modes not clearly stable, with their margins
    let candidates: Vec<(c64, f64)> = (0..n)
        .filter_map(|i| {
            let z = ev[i];
            let kappa = u.col(i).norm_l2() * uinv.row(i).norm_l2();
            let margin = if kappa.is_finite() {
                (2.0 * n as f64 * f64::EPSILON * scale * kappa.max(1.0)).min(cap)
            } else {
                cap
            };
            let unstable = if discrete {
                (z.re * z.re + z.im * z.im).sqrt() >= 1.0 - margin
            } else {
                z.re >= -margin
            };
            unstable.then_some((z, margin))
        })
        .collect();
    // σ_min([A − λI, B]) per candidate: one complex SVD each, independent, so on all threads
    // when there are several (CAREX 20: hundreds of 421×632 SVDs); the worst is then chosen in
    // candidate order, so the result does not depend on the threads
    let sigma = |&(z, _): &(c64, f64)| -> Option<f64> {
        let mut mm = Mat::<c64>::zeros(n, n + m);
        for r in 0..n {
            for c in 0..n {
                mm[(r, c)] = c64::new(a[(r, c)], 0.0);
            }
            mm[(r, r)] -= c64::new(z.re, z.im);
            for c in 0..m {
                mm[(r, n + c)] = c64::new(b[(r, c)], 0.0);
            }
        }
        let sv = mm.singular_values().ok()?;
        Some(sv.last().copied().unwrap_or(0.0))
    };
    let sigmas: Vec<Option<f64>> = if candidates.len() > 1 && n >= 32 {
        use rayon::prelude::*;
        candidates.par_iter().map(sigma).collect()
    } else {
        candidates.iter().map(sigma).collect()
    };
    let mut worst: Option<(f64, f64, f64, f64)> = None;
    for (&(z, margin), smin) in candidates.iter().zip(sigmas) {
        let Some(smin) = smin else { continue };
        if smin <= threshold && worst.is_none_or(|w| smin < w.2) {
            worst = Some((z.re, z.im, smin, margin));
        }
    }
    worst.map(
        |(re, im, sigma_min, margin)| ControlError::NotStabilisable {
            re,
            im,
            sign: if im < 0.0 { "−" } else { "+" },
            im_abs: im.abs(),
            sigma_min,
            threshold,
            margin,
            discrete,
        },
    )
}

/// Distance of the eigenvalues of `h` from the imaginary axis (continuous) or the unit circle.
fn boundary_distance(h: MatRef<'_, f64>, discrete: bool) -> f64 {
    match h.eigenvalues() {
        Ok(ev) => ev
            .iter()
            .map(|z| {
                if discrete {
                    ((z.re * z.re + z.im * z.im).sqrt() - 1.0).abs()
                } else {
                    z.re.abs()
                }
            })
            .fold(f64::INFINITY, f64::min),
        Err(_) => f64::NAN,
    }
}

// ---------------------------------------------------------------------------------------------
// the norm of Ω⁻¹, bounded from one solve (positivity of Ω⁻¹)

/// The Newton correction Ω̃⁻¹(UᵀRes U) in the closed loop's Schur basis (its Frobenius norm is
/// that of Ω⁻¹(Res); [`separation_ratio`]).
fn correction(op: &LyapunovOperator, res: MatRef<'_, f64>) -> Result<Mat<f64>, ControlError> {
    let n = res.nrows();
    let res_t = op.to_schur_basis(res)?;
    let corr = op.solve_symmetric_in_schur_basis_buf(&lower(&res_t, 1.0), false)?;
    Ok(MatRef::from_column_major_slice(&corr, n, n).to_owned())
}

/// The gap Gramian Z̃ of T Z̃ + Z̃ Tᵀ + UᵀGU = 0 (DARE: T Z̃ Tᵀ − Z̃ + UᵀĜU = 0) in the closed
/// loop's Schur basis ([`separation_ratio`]); `gf` is the factor F of G = FFᵀ, so UᵀGU =
/// (UᵀF)(UᵀF)ᵀ costs 2n²m flops instead of 4n³.
fn gramian(op: &LyapunovOperator, gf: MatRef<'_, f64>) -> Result<Mat<f64>, ControlError> {
    let n = gf.nrows();
    let uf = mm(op.schur().u.transpose(), gf);
    let g_t = mm(uf.as_ref(), uf.transpose());
    let z = op.solve_symmetric_in_schur_basis_buf(&lower(&g_t, -1.0), true)?;
    Ok(MatRef::from_column_major_slice(&z, n, n).to_owned())
}

/// The lower triangle of `m` times `s`, mirrored, on a plain buffer (as the symmetric solves
/// read it; the matrix interface's conversions cost more than the arithmetic at n = 17; by
/// columns: an index split q → (q mod n, q / n) per entry cost about 1.5 µs at n = 17).
fn lower(m: &Mat<f64>, s: f64) -> Vec<f64> {
    let n = m.nrows();
    let mut v = vec![0.0; n * n];
    for j in 0..n {
        for (i, &x) in m.col(j).iter().enumerate().skip(j) {
            v[i + j * n] = s * x;
            v[j + i * n] = s * x;
        }
    }
    v
}

/// Order from which the independent parts of the certificate (the correction's solve and the
/// norm bound's; the Gramian's, where needed, runs after them) run on two threads (below it
/// the fork/join overhead is comparable with the work: measured at n = 17, the pool's
/// hand-off alone cost about 100 µs), and from which the closed-loop eigenvalues without the
/// estimate come from faer's eigenvalue routine ([`closed_loop`]).
const PARALLEL_ORDER: usize = 100;

/// ‖P‖_F and tr P for P = −Ω⁻¹(I) (computed on the closed loop's Schur basis, Ω̃(Y) = TᵀY + YT,
/// DARE TᵀYT − Y, where UᵀIU = I: one symmetric Bartels–Stewart solve with no transformation,
/// and Ω̃⁻¹(I) = Uᵀ Ω⁻¹(I) U has the same norm and trace). ‖P‖_F is the bound of ‖Ω⁻¹‖ on
/// symmetric matrices used by the certificate:
///
///   ‖Ω⁻¹(C)‖_F ≤ ‖C‖₂·‖P‖_F ≤ ‖C‖_F·‖P‖_F   for every symmetric C,
///
/// with equality in the first at C = I, so that ‖P‖_F/√n ≤ σ_sym ≤ ‖P‖_F for σ_sym, the norm
/// of Ω⁻¹ on symmetric matrices induced by the Frobenius norm. ‖P‖_F also bounds the norm on
/// all matrices (1/sep of Byers' condition number): for a skew-symmetric K the same argument
/// on the Hermitian iK gives ‖Ω⁻¹(K)‖_F ≤ ‖K‖₂‖P‖_F ≤ ‖K‖_F‖P‖_F/√2, and Ω⁻¹ maps the
/// (Frobenius-orthogonal) symmetric and skew parts of a matrix to symmetric and skew ones
/// (independent review, eleventh session).
///
/// Derivation. The closed loop is stable, so Ω⁻¹(C) = −∫₀^∞ e^{Acᵀt} C e^{Act} dt (DARE:
/// −Σₖ (Acᵀ)ᵏ C Acᵏ), and −Ω⁻¹ is a positive map: C ⪰ 0 ⇒ −Ω⁻¹(C) ⪰ 0. From
/// −‖C‖₂I ⪯ C ⪯ ‖C‖₂I follows −‖C‖₂P ⪯ −Ω⁻¹(C) ⪯ ‖C‖₂P (hence ‖Ω⁻¹(C)‖₂ ≤ ‖C‖₂‖P‖₂, the
/// spectral-norm form, Hewer & Kenney 1988). And −B ⪯ M ⪯ B implies ‖M‖_F ≤ ‖B‖_F: with
/// X = (B + M)/2 ⪰ 0 and Y = (B − M)/2 ⪰ 0, ‖B‖_F² − ‖M‖_F² = 4·tr(XY) ≥ 0.
///
/// This replaced Hager's 1-norm estimator (Hager 1984; LAPACK's DLACN2, as SLICOT's SB03QY
/// runs it for SB02RD). Its estimate is a lower bound of ‖Ω̃⁻¹‖₁, which may lie a factor n
/// above or below σ_sym, with no bound on how far below ‖Ω̃⁻¹‖₁ it may fall; it took four to
/// eight solves. This bound takes one solve, is
/// never below the norm it bounds, and is at most √n above it. Measured on the CAREX/DAREX
/// collection and the random n = 17 benchmark, Hager's estimate was 0.26–6.6 times ‖P‖₂.
fn inverse_norm_bound(op: &LyapunovOperator, n: usize) -> Result<(f64, f64), ControlError> {
    // (the solve gives Ω⁻¹(I) = −P)
    let p = op.solve_symmetric_in_schur_basis_buf(&identity(n), false)?;
    Ok((
        fro(MatRef::from_column_major_slice(&p, n, n)),
        -trace(&p, n),
    ))
}

/// The n×n identity on a plain column-major buffer (the right-hand side of P's solves).
fn identity(n: usize) -> Vec<f64> {
    let mut id = vec![0.0; n * n];
    for i in 0..n {
        id[i + i * n] = 1.0;
    }
    id
}

/// The trace of the n×n column-major `m`.
fn trace(m: &[f64], n: usize) -> f64 {
    (0..n).map(|i| m[i + i * n]).sum()
}

/// Closed-loop eigenvalues, read off the real Schur form of A − BK, and the Lyapunov
/// (`discrete`: Stein) operator on that Schur form, computed once for the whole certificate
/// (the condition estimate and the separation test); `None` for the operator when no Schur form
/// was computed (see below).
///
/// One Schur form serves both (it used to be faer's eigenvalue routine for the eigenvalues and
/// nalgebra's Schur form for the operator: two Hessenberg-QR runs). Both algorithms are
/// backward stable, so the eigenvalues agree with any other backward-stable routine's to
/// κ(λ)·O(nε‖A − BK‖) (κ(λ) the eigenvalue's condition number); `tests/control_riccati.rs`
/// checks that bound against faer's eigenvalues. Without the estimate, from order
/// [`PARALLEL_ORDER`] on, faer's eigenvalue routine is used instead (multishift QR with
/// aggressive early deflation: at n = 400 it saves a third of the solve that the Schur vectors
/// would cost); below that order the eigenvalues are the same numbers with or without the
/// estimate.
type ClosedLoop = (Vec<(f64, f64)>, Option<LyapunovOperator>);

fn closed_loop(
    acl: MatRef<'_, f64>,
    estimate: bool,
    discrete: bool,
) -> Result<ClosedLoop, ControlError> {
    if !estimate && acl.nrows() >= PARALLEL_ORDER {
        return Ok((sorted_eigenvalues(acl)?, None));
    }
    let schur = RealSchur::new(acl)?;
    let mut ev = schur.eigenvalues();
    ev.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    Ok((ev, Some(LyapunovOperator::from_schur(schur, discrete))))
}

// ---------------------------------------------------------------------------------------------
// CARE

/// Solve the continuous-time algebraic Riccati equation
/// AᵀX + XA − (XB + N) R⁻¹ (BᵀX + Nᵀ) + Q = 0 for its stabilising solution; the gain is
/// K = R⁻¹(BᵀX + Nᵀ) (u = −Kx).
///
/// Preconditions: (A, B) stabilisable, R ≻ 0, Q − NR⁻¹Nᵀ ⪰ 0, no uncontrollable or undetectable
/// mode on the imaginary axis. Errors are described in [`ControlError`].
pub fn solve_care(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    n: Option<MatRef<'_, f64>>,
    s: &RiccatiSettings,
) -> Result<RiccatiSolution, ControlError> {
    let p = validate(a, b, q, r, n, s)?;
    match balanced(&p, s) {
        None => care_core(&p, s),
        Some((pb, t)) => care_core(&pb, s).map(|sol| unbalance(sol, t)),
    }
    .map_err(|e| diagnose(&p, e, false))
}

/// The problem in the balanced state x̃ = T⁻¹x ([`super::balance::hamiltonian_scaling`]):
/// T⁻¹AT, T⁻¹B, TQT, R, TN; `None` when T = I, balancing is off, or a scaled entry is not
/// finite. T holds powers of two, so the scaled data, and the solution mapped back
/// ([`unbalance`]), are exact. Without it a graded problem's closed loop had a Schur form whose
/// backward error ε·‖T‖ swamped its eigenvalues, and the solve was refused as singular (an
/// independent review: 8 of 180 graded DAREs, which SciPy solves; SciPy balances by default).
///
/// The reduced data are the validated problem's, scaled the same way (T⁻¹ÃT, TQ̃T, T⁻¹GT⁻¹,
/// T⁻¹F, T·NR⁻¹Nᵀ·T), rather than validated again from the scaled input: every entry of the
/// reduction is formed by the same operations on operands scaled by powers of two, so the two
/// are the same numbers (outside the subnormal range, where a scaling may round). Of the
/// validation's tests only one is not invariant under the scaling: Q̃ ⪰ 0 up to the tolerance
/// n·ε·max(‖Q‖_F, ‖NR⁻¹Nᵀ‖_F), whose norms change with T. It is repeated on the balanced data,
/// and when it fails there the problem is solved as given, as before (an independent review
/// found 91 of 2 991 graded problems with a cross term whose Q̃, −4e-4 relative to its norm in
/// the balanced coordinates, passed only in the caller's, swamped by ‖Q‖ ≈ 1e18). (Validating
/// again cost an n = 17 solve 2 µs more, measured; the repeated test costs nothing measurable.)
fn balanced(p: &Reduced, s: &RiccatiSettings) -> Option<(Reduced, Vec<f64>)> {
    if !s.balance {
        return None;
    }
    let t = super::balance::hamiltonian_scaling(p.at.as_ref(), p.g.as_ref(), p.qt.as_ref())?;
    use super::balance::{congruent, left, right_scale, similar};
    let d = &p.d;
    let tinv: Vec<f64> = t.iter().map(|&x| 1.0 / x).collect();
    let data = Data {
        a: similar(d.a.as_ref(), &t),
        b: left(d.b.as_ref(), &t),
        q: congruent(d.q.as_ref(), &t),
        r: d.r.clone(),
        // Nᵀ T
        nt: d
            .nt
            .as_ref()
            .map(|nt| right_scale(nt.transpose(), &t).transpose().to_owned()),
    };
    let (at, qt, g, f) = (
        similar(p.at.as_ref(), &t),
        congruent(p.qt.as_ref(), &t),
        congruent(p.g.as_ref(), &tinv),
        left(p.f.as_ref(), &t),
    );
    let nrn = p.nrn.as_ref().map(|m| congruent(m.as_ref(), &t));
    let finite = [&data.a, &data.b, &data.q, &at, &qt, &g, &f]
        .iter()
        .all(|m| all_finite(m.as_ref()))
        && data.nt.as_ref().is_none_or(|m| all_finite(m.as_ref()))
        && nrn.as_ref().is_none_or(|m| all_finite(m.as_ref()));
    if !finite {
        return None;
    }
    let nq = fro(qt.as_ref());
    if s.require_psd_q {
        // the validation's test, with its scale, in the balanced coordinates
        let scale = match &nrn {
            Some(nrn) => fro(data.q.as_ref()).max(fro(nrn.as_ref())),
            None => nq,
        };
        check_psd(qt.as_ref(), scale).ok()?;
    }
    let pb = Reduced {
        n: p.n,
        norms: [nq, fro(at.as_ref()), fro(g.as_ref())],
        d: data,
        at,
        qt,
        g,
        f,
        nrn,
    };
    Some((pb, t))
}

/// A balanced solution in the caller's coordinates: X = T⁻¹X̃T⁻¹, K = K̃T⁻¹ (exact: T holds
/// powers of two; the closed loop T(Ã − B̃K̃)T⁻¹ has the same eigenvalues); the certificate
/// stays that of the balanced problem and records T.
fn unbalance(mut sol: RiccatiSolution, t: Vec<f64>) -> RiccatiSolution {
    (sol.x, sol.k) = super::balance::unscale_solution(sol.x.as_ref(), sol.k.as_ref(), &t);
    sol.certificate.state_scaling = Some(t);
    sol
}

/// On failure, prefer a PBH diagnosis (a modelling cause) over a numerical symptom.
fn diagnose(p: &Reduced, e: ControlError, discrete: bool) -> ControlError {
    match e {
        ControlError::NotDichotomic { .. }
        | ControlError::NotSeparated { .. }
        | ControlError::NotStabilising { .. }
        | ControlError::ResidualTooLarge { .. }
        | ControlError::Singular { .. }
        | ControlError::SingularEquation { .. }
        | ControlError::NoConvergence { .. }
        | ControlError::NotPositiveDefinite { .. } => {
            pbh_diagnose(p.at.as_ref(), p.d.b.as_ref(), discrete).unwrap_or(e)
        }
        other => other,
    }
}

fn scaling_factor(p: &Reduced) -> f64 {
    let [nq, _, ng] = p.norms;
    if nq > 0.0 && ng > 0.0 && (nq / ng).is_finite() {
        (nq / ng).sqrt()
    } else {
        1.0
    }
}

fn care_core(p: &Reduced, s: &RiccatiSettings) -> Result<RiccatiSolution, ControlError> {
    let n = p.n;
    let sc = scaling_factor(p);
    // W = J H = [−Q −Aᵀ; −A G] for H = [A −G; −Q −Aᵀ], column-major, with Q/c and c·G
    // (the scaled Q and G of `scaled`, the same roundings); by columns (an entry-wise closure
    // with a branch per entry cost 2.2 µs at n = 17)
    let nn = 2 * n;
    let mut w0 = vec![0.0; nn * nn];
    let rsc = 1.0 / sc;
    for j in 0..n {
        let (left, right) = w0.split_at_mut((n + j) * nn);
        let (top, bottom) = left[j * nn..(j + 1) * nn].split_at_mut(n);
        for ((t, b), (&q, &a)) in top
            .iter_mut()
            .zip(bottom.iter_mut())
            .zip(p.qt.col(j).iter().zip(p.at.col(j).iter()))
        {
            *t = -(rsc * q);
            *b = -a;
        }
        let (top, bottom) = right[..nn].split_at_mut(n);
        for (i, t) in top.iter_mut().enumerate() {
            *t = -p.at[(j, i)];
        }
        for (b, &g) in bottom.iter_mut().zip(p.g.col(j).iter()) {
            *b = sc * g;
        }
    }
    let hnorm = fro(MatRef::from_column_major_slice(&w0, nn, nn));
    let threshold = 2.0 * n as f64 * f64::EPSILON * hnorm;
    let hmat = || {
        let gs = scaled(p.g.as_ref(), sc);
        let qs = scaled(p.qt.as_ref(), 1.0 / sc);
        Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
            (true, true) => p.at[(i, j)],
            (true, false) => -gs[(i, j - n)],
            (false, true) => -qs[(i - n, j)],
            (false, false) => -p.at[(j - n, i - n)],
        })
    };
    let (sgn, iters) = match sign_of_hamiltonian(w0, nn, s.max_sign_iterations) {
        Ok(v) => v,
        Err(_) => {
            return Err(ControlError::NotDichotomic {
                reason: SIGN_FAILED,
                distance: boundary_distance(hmat().as_ref(), false),
                threshold,
                discrete: false,
            })
        }
    };
    let mut x = scaled(x_from_sign(&sgn, 2 * n).as_ref(), sc);
    if !all_finite(x.as_ref()) {
        return Err(ControlError::NotDichotomic {
            reason: SIGN_FAILED,
            distance: boundary_distance(hmat().as_ref(), false),
            threshold,
            discrete: false,
        });
    }
    // Newton–Kleinman refinement in correction form: Acᵀ Δ + Δ Ac = −Res(X)
    let target = s.refinement_target_factor * n as f64 * f64::EPSILON;
    let mut cur = care_residual(p, x.as_ref());
    let mut steps = 0;
    while steps < s.max_refinement_steps && cur.rel > target {
        let ac = &p.at - mm(p.g.as_ref(), x.as_ref());
        let op = match LyapunovOperator::new(ac.as_ref(), false) {
            Ok(op) => op,
            Err(_) => break,
        };
        let delta = match op.solve_symmetric((-&cur.res).as_ref(), false) {
            Ok(d) => d,
            Err(_) => break,
        };
        let xn = sym((&x + &delta).as_ref());
        if !all_finite(xn.as_ref()) {
            break;
        }
        let nr = care_residual(p, xn.as_ref());
        if nr.rel.is_nan() || nr.rel >= cur.rel {
            break;
        }
        x = xn;
        cur = nr;
        steps += 1;
    }
    let exhausted = refinement_exhausted(steps, s, cur.rel, target);
    // gain and closed loop
    let mut bt_x = mm(p.d.b.transpose(), x.as_ref());
    if let Some(nt) = &p.d.nt {
        bt_x += nt;
    }
    let llt =
        p.d.r
            .llt(Side::Lower)
            .map_err(|_| ControlError::NotPositiveDefinite {
                matrix: "R",
                min_eigenvalue: min_sym_eigenvalue(p.d.r.as_ref()),
            })?;
    let k = llt.solve(&bt_x);
    let acl = &p.d.a - mm(p.d.b.as_ref(), k.as_ref());
    let (ev, op) = closed_loop(acl.as_ref(), s.estimate_condition, false)?;
    let max_re = ev.iter().map(|z| z.0).fold(f64::NEG_INFINITY, f64::max);
    let dist = ev.iter().map(|z| z.0.abs()).fold(f64::INFINITY, f64::min);
    if max_re >= 0.0 {
        let worst =
            ev.iter().copied().fold(
                (f64::NEG_INFINITY, 0.0),
                |w, z| {
                    if z.0 > w.0 {
                        z
                    } else {
                        w
                    }
                },
            );
        if worst.0.abs() <= threshold {
            return Err(ControlError::NotDichotomic {
                reason: NEAR_BOUNDARY,
                distance: dist,
                threshold,
                discrete: false,
            });
        }
        return Err(ControlError::NotStabilising {
            re: worst.0,
            im: worst.1,
        });
    }
    accept(
        dist,
        threshold,
        false,
        exhausted,
        cur.rel,
        s.max_relative_residual,
        steps,
    )?;
    // A − BK = Ã − GX: the operator of the refinement
    let est = certify(
        op.as_ref(),
        s.estimate_condition,
        &cur.res,
        cur.denom,
        cur.xnorm,
        p.f.as_ref(),
        Boundary {
            distance: dist,
            threshold,
            discrete: false,
        },
    )?;
    Ok(RiccatiSolution {
        x,
        k,
        closed_loop_eigenvalues: ev,
        certificate: Certificate {
            relative_residual: cur.rel,
            residual_norm: cur.res_norm,
            condition_estimate: est.cond,
            forward_error_estimate: est.ferr,
            imaginary_axis_distance: dist,
            dichotomy_threshold: threshold,
            inverse_sep_estimate: est.isep,
            separation: est.separation,
            refinement_steps: steps,
            sign_iterations: iters,
            scaling: sc,
            state_scaling: None,
            method: "CARE: Hamiltonian matrix sign function (Newton on J·H, determinant scaling; \
                     Byers 1987, Kenney & Laub 1995; final Newton–Schulz steps at small order) + \
                     Newton–Kleinman refinement (Kleinman 1968), Bartels–Stewart Lyapunov solves"
                .to_string(),
        },
    })
}

/// What the closed loop's Schur form certifies: condition and forward-error estimates (NaN
/// without the estimate) and the separation ratio (NaN without the Schur form).
struct Estimates {
    cond: f64,
    ferr: f64,
    isep: f64,
    separation: f64,
}

/// The certificate's estimates on the closed loop's operator `op` (None: nothing computed):
/// with `estimate`, κ = ‖P‖_F·denom/‖X‖_F and ferr = (‖Ω⁻¹(Res)‖_F + ‖P‖_F·γ)/‖X‖_F for the bound
/// ‖P‖_F ≥ ‖Ω⁻¹‖ ([`inverse_norm_bound`]) and the
/// rounding bound γ = (n + 4)·ε·denom on the computed residual; always, the separation ratio
/// ([`separation_ratio`]) of the Newton correction Ω⁻¹(Res) against the gain Gramian's inverse,
/// or an upper bound of it below 1e-3 ([`separation_bound`], from P: measured at n = 17, the
/// Gramian's solve saved 119.7 → 115.2 µs with the estimate).
/// `gf` is the factor F of G = FFᵀ = BR⁻¹Bᵀ (CARE) or Ĝ = B(R + BᵀXB)⁻¹Bᵀ (DARE).
///
/// Refuses the solution when the separation ratio exceeds [`SEPARATION_LIMIT`]
/// (`NotSeparated`) or the closed loop's Lyapunov (Stein) operator is singular to working
/// precision — eigenvalues with λᵢ + λⱼ ≈ 0 (λᵢλⱼ ≈ 1), a closed loop that cannot be told from
/// one on the boundary (`NotDichotomic`); `boundary` is what those errors report.
#[allow(clippy::too_many_arguments)]
fn certify(
    op: Option<&LyapunovOperator>,
    estimate: bool,
    res: &Mat<f64>,
    denom: f64,
    xnorm: f64,
    gf: MatRef<'_, f64>,
    boundary: Boundary,
) -> Result<Estimates, ControlError> {
    let Boundary {
        distance,
        threshold,
        discrete,
    } = boundary;
    let est = estimates(op, estimate, res, denom, xnorm, gf).map_err(|e| match e {
        ControlError::SingularEquation { .. } => ControlError::NotDichotomic {
            reason: SINGULAR_CLOSED_LOOP,
            distance,
            threshold,
            discrete,
        },
        e => e,
    })?;
    if est.separation > SEPARATION_LIMIT {
        return Err(ControlError::NotSeparated {
            ratio: est.separation,
            limit: SEPARATION_LIMIT,
            distance,
            discrete,
        });
    }
    Ok(est)
}

/// Where the closed loop lies against the stability boundary, for the errors of [`certify`].
struct Boundary {
    distance: f64,
    threshold: f64,
    discrete: bool,
}

/// The computations of [`certify`].
fn estimates(
    op: Option<&LyapunovOperator>,
    estimate: bool,
    res: &Mat<f64>,
    denom: f64,
    xnorm: f64,
    gf: MatRef<'_, f64>,
) -> Result<Estimates, ControlError> {
    let Some(op) = op else {
        return Ok(Estimates {
            cond: f64::NAN,
            ferr: f64::NAN,
            isep: f64::NAN,
            separation: f64::NAN,
        });
    };
    let n = res.nrows();
    // the correction's solve and the bound's are independent: on two threads when the order
    // makes a thread worth it (the results do not depend on the thread used). P is computed
    // with or without the estimate: the separation test's bound takes it instead of the
    // Gramian's solve ([`separation_bound`])
    let (corr, bound) = if n >= PARALLEL_ORDER {
        rayon::join(
            || correction(op, res.as_ref()),
            || inverse_norm_bound(op, n),
        )
    } else {
        (correction(op, res.as_ref()), inverse_norm_bound(op, n))
    };
    let (isep, trace_p) = bound?;
    let corr = corr?;
    let corr_norm = fro(corr.as_ref());
    // with P, a bound of ρ(Z·E) without the Gramian's solve ([`separation_bound`]); the
    // Gramian only where that bound is not small
    let bound = separation_bound(trace_p, gf, corr_norm);
    // (a computed tr P ≤ 0, rounding on an operator that is singular to working precision,
    // fails the test: then ρ itself)
    let separation = if trace_p > 0.0 && bound <= EXACT_SEPARATION_FROM {
        bound
    } else {
        let z = gramian(op, gf)?;
        separation_ratio(z.as_ref(), corr.as_ref(), corr_norm)?
    };
    let (cond, ferr, isep) = if estimate {
        let xn = xnorm.max(f64::MIN_POSITIVE);
        let gamma = (n as f64 + 4.0) * f64::EPSILON * denom;
        (isep * denom / xn, (corr_norm + isep * gamma) / xn, isep)
    } else {
        (f64::NAN, f64::NAN, f64::NAN)
    };
    Ok(Estimates {
        cond,
        ferr,
        isep,
        separation,
    })
}

/// Largest accepted separation ratio ρ(Z·E) ([`Certificate::separation`]). Derivation on the scalar
/// equation, a quadratic F(x) = −g(x − x₊)(x − x₋) with the stabilising root x₊: at x = x₊ + e,
/// with the gap Δ = x₊ − x₋ and t = e/Δ, the closed loop is a − gx = −g(2e + Δ)/2, so the Gramian
/// is z = 1/(2e + Δ), Newton's correction is c = e(e + Δ)/(2e + Δ) and its step leaves the error
/// e·t/(2t + 1). Hence ρ = z·c = t(t + 1)/(2t + 1)²: ≈ |t| in Newton's quadratic regime; for
/// errors away from x₋ (t > 0) it rises monotonically to its supremum 1/4 as t → ∞ — reached
/// exactly on a critical problem (Δ = 0), where the computed X's own gap closes with its error
/// and the error only halves per step (Guo & Lancaster 1998). The limit 1/5 is then t² + t = 1,
/// t = (√5 − 1)/2 ≈ 0.62: the error at most 0.62 of the gap, and the next Newton step would
/// shrink it at least 3.6-fold; for errors towards x₋ (−1/2 < t < 0) ρ is unbounded and the
/// limit is reached at |t| ≈ 0.13. On the scalar DARE ρ = t + O(t²) as well, the limit is
/// reached at |t| ≈ 0.25–0.28, and ρ → 1/4 on a critical problem (checked numerically, a = 1.3,
/// b = 0.7, r = 1, and by an independent review), while on a solvable one ρ → 1 as t → ∞.
/// Measured (ρ itself, not the bound that `Certificate::separation` may report): every solved
/// CAREX case below 1.3e-4 and DAREX case below 6.6e-5,
/// 200 seeded random CARE and DARE problems below 1e-3; solvable problems 1e-6 from critical,
/// refined to their certificate's accuracy, up to 0.12; CAREX 11 (critical) in rotated or
/// rescaled bases, whenever the sign iteration does not fail, 0.2500; nearly-critical problems
/// whose refinement stopped in its linear phase (closed loop 3.6–67× too far from the
/// boundary) 0.23–0.25.
pub const SEPARATION_LIMIT: f64 = 0.2;

/// tr G · tr P · ‖E‖_F, an upper bound of ρ(Z·E) from P = −Ω⁻¹(I) ([`inverse_norm_bound`]'s
/// `trace_p`), G = FFᵀ (`gf` = F, tr G = ‖F‖²_F) and ‖E‖_F (`corr_norm`), without the Gramian
/// Z. Derivation: Z = −Ω*⁻¹(G) for the adjoint operator Ω*(Y) =
/// A_cl Y + Y A_clᵀ (DARE: A_cl Y A_clᵀ − Y), a positive map like Ω⁻¹ (see
/// [`inverse_norm_bound`]), so 0 ⪯ G ⪯ ‖G‖₂I gives 0 ⪯ Z ⪯ ‖G‖₂P* for P* = −Ω*⁻¹(I) ⪰ 0, and
/// ‖Z‖_F ≤ ‖G‖₂‖P*‖_F ≤ tr G · tr P* (‖G‖₂ ≤ tr G and ‖P*‖_F ≤ tr P* for positive
/// semidefinite matrices). And tr P* = tr P: P* = ∫₀^∞ e^{A_cl t} e^{A_clᵀ t} dt and P =
/// ∫₀^∞ e^{A_clᵀ t} e^{A_cl t} dt both have the trace ∫₀^∞ ‖e^{A_cl t}‖²_F dt (DARE: Σₖ ‖A_clᵏ‖²_F).
/// Then ρ(Z·E) ≤ ‖Z‖_F‖E‖_F ≤ tr G · tr P · ‖E‖_F, up to the rounding of the computed
/// quantities: at n = 1, where the bound is attained, it can fall an ulp below the computed
/// ρ (an independent review: 12 of 13 975 certificates, 1.2e-16 relative; the old bound
/// ‖Z‖_F‖E‖_F did the same). It can exceed ρ by orders of magnitude (measured up to 9e8×:
/// CAREX 6 reports 7.0e-11 for ρ = 2.2e-14); below the limit that does not matter.
fn separation_bound(trace_p: f64, gf: MatRef<'_, f64>, corr_norm: f64) -> f64 {
    let f2 = fro(gf);
    f2 * f2 * trace_p * corr_norm
}

/// Bound of ρ(Z·E) above which ρ itself is computed (two symmetric eigenvalue problems of
/// order n): first [`separation_bound`] (no Gramian solve below it), then
/// ‖Z‖_F‖E‖_F; below it the bound is reported. The bounds can exceed ρ by orders of magnitude
/// (review: ‖Z‖_F‖E‖_F = 0.19 against ρ ≈ 1e-7 on a random n = 20 problem), so a reported
/// value ≥ 1e-3 is always ρ itself.
const EXACT_SEPARATION_FROM: f64 = 1e-3;

/// ρ(Z·E), or its upper bound ‖Z‖_F‖E‖_F when that is at most [`EXACT_SEPARATION_FROM`], for the
/// Newton correction E (`corr`) and the Gramian Z (`z`) of A_cl Z + Z A_clᵀ + G = 0 (CARE) or
/// A_cl Z A_clᵀ − Z + Ĝ = 0 (DARE), both in the Schur basis of the closed loop A_cl = UTUᵀ
/// ([`correction`], [`gramian`]; ρ is the same in either basis); `corr_norm` is ‖E‖_F.
///
/// Z is the inverse of the gap between the stabilising solution X₊ and the anti-stabilising
/// X₋: X₋ = X₊ − Z⁻¹. (CARE: X₊ − X₋ =: Δ solves A_clᵀΔ + ΔA_cl + ΔGΔ = 0, the difference of the
/// two equations; multiplied by Δ⁻¹ on both sides it is the Lyapunov equation of Z. DARE: the
/// difference is Δ = A_clᵀ(Δ⁻¹ − Ĝ)⁻¹A_cl by the Woodbury identity, whose inverse is the Stein
/// equation of Z. Both checked against SciPy's solvers on random problems: the residual at
/// X₊ − Z⁻¹ is at rounding level and its closed loop has the mirrored eigenvalues.) On the
/// boundary X₊ and X₋ meet and Z is unbounded; ρ(Z·E) is the correction measured against
/// the gap, invariant under a change of state coordinates (Z·E ↦ T⁻¹(Z·E)T). Its eigenvalues
/// are real: Z·E is similar to Z^{1/2}EZ^{1/2}.
fn separation_ratio(
    z: MatRef<'_, f64>,
    corr: MatRef<'_, f64>,
    corr_norm: f64,
) -> Result<f64, ControlError> {
    let bound = fro(z) * corr_norm;
    if bound.is_nan() || bound <= EXACT_SEPARATION_FROM {
        return Ok(bound);
    }
    // ρ(Z·E) = ρ(S Sᵀ E) = ρ(Sᵀ E S) with Z = S Sᵀ, S = V·diag(√λ) from Z = VΛVᵀ (Z ⪰ 0 in
    // exact arithmetic; rounding-level negative eigenvalues are dropped)
    let zs = sym(z);
    let e = sym(corr);
    let evd = zs
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| ControlError::NoConvergence {
            stage: "eigenvalues of the gap Gramian",
        })?;
    let (v, lam) = (evd.U(), evd.S());
    let sq = Mat::from_fn(zs.nrows(), zs.ncols(), |i, j| {
        v[(i, j)] * lam[j].max(0.0).sqrt()
    });
    let m = sym(mm(mm(sq.transpose(), e.as_ref()).as_ref(), sq.as_ref()).as_ref());
    let ev = m
        .self_adjoint_eigenvalues(Side::Lower)
        .map_err(|_| ControlError::NoConvergence {
            stage: "eigenvalues of the gap Gramian",
        })?;
    Ok(ev.iter().fold(0.0f64, |a, x| a.max(x.abs())))
}

/// B L⁻ᵀ for the Cholesky factorization W = LLᵀ (so that (BL⁻ᵀ)(BL⁻ᵀ)ᵀ = BW⁻¹Bᵀ).
fn lower_factor_solve(llt: &faer::linalg::solvers::Llt<f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    let mut ft = b.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(
        llt.L(),
        ft.as_mut(),
        faer::Par::Seq,
    );
    ft.transpose().to_owned()
}

// ---------------------------------------------------------------------------------------------
// DARE

/// Solve the discrete-time algebraic Riccati equation
/// AᵀXA − X − (AᵀXB + N)(R + BᵀXB)⁻¹(BᵀXA + Nᵀ) + Q = 0 for its stabilising solution; the gain is
/// K = (R + BᵀXB)⁻¹(BᵀXA + Nᵀ) (u = −Kx).
///
/// Preconditions: (A, B) stabilisable (in the discrete sense), R ≻ 0, Q − NR⁻¹Nᵀ ⪰ 0, no
/// uncontrollable or undetectable mode on the unit circle. A may be singular.
pub fn solve_dare(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    n: Option<MatRef<'_, f64>>,
    s: &RiccatiSettings,
) -> Result<RiccatiSolution, ControlError> {
    match validate(a, b, q, r, n, s) {
        Ok(p) => match balanced(&p, s) {
            None => dare_core(&p, s, None),
            Some((pb, t)) => dare_core(&pb, s, None).map(|sol| unbalance(sol, t)),
        }
        .map_err(|e| diagnose(&p, e, true)),
        Err(ControlError::NotPositiveDefinite {
            matrix: "R",
            min_eigenvalue,
        }) => dare_singular_r(a, b, q, r, n, s, min_eigenvalue),
        Err(e) => Err(e),
    }
}

/// DARE with a singular positive semidefinite R. With X = X₀ + Y, X₀ = αI, the DARE for X is the
/// DARE for Y with R' = R + BᵀX₀B, N' = N + AᵀX₀B, Q' = Q + AᵀX₀A − X₀ (an identity, term by
/// term), and R' ≻ 0 when B has full rank on ker R. α = max(1, ‖Q‖_F, ‖R‖_F)/max(‖B‖_F², tiny)
/// puts X₀ on the scale of the data. The precondition checked is [[Q, N], [Nᵀ, R]] ⪰ 0.
#[allow(clippy::too_many_arguments)]
fn dare_singular_r(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    nmat: Option<MatRef<'_, f64>>,
    s: &RiccatiSettings,
    min_eigenvalue: f64,
) -> Result<RiccatiSolution, ControlError> {
    let n = a.nrows();
    let m = b.ncols();
    let not_pd = ControlError::NotPositiveDefinite {
        matrix: "R",
        min_eigenvalue,
    };
    let rn = fro(r);
    let tol = m as f64 * f64::EPSILON * rn;
    if min_eigenvalue.is_nan() || min_eigenvalue < -tol {
        return Err(not_pd);
    }
    let qs = sym(q);
    let rs = sym(r);
    if s.require_psd_q {
        let big = Mat::from_fn(n + m, n + m, |i, j| match (i < n, j < n) {
            (true, true) => qs[(i, j)],
            (true, false) => nmat.map_or(0.0, |nm| nm[(i, j - n)]),
            (false, true) => nmat.map_or(0.0, |nm| nm[(j, i - n)]),
            (false, false) => rs[(i - n, j - n)],
        });
        check_psd(big.as_ref(), fro(big.as_ref()))?;
    }
    let alpha = 1f64.max(fro(q)).max(rn) / fro(b).powi(2).max(f64::MIN_POSITIVE);
    let btb = mm(b.transpose(), b);
    let r2 = Mat::from_fn(m, m, |i, j| rs[(i, j)] + alpha * btb[(i, j)]);
    let atb = mm(a.transpose(), b);
    let n2 = Mat::from_fn(n, m, |i, j| {
        nmat.map_or(0.0, |nm| nm[(i, j)]) + alpha * atb[(i, j)]
    });
    let ata = mm(a.transpose(), a);
    let q2 = Mat::from_fn(n, n, |i, j| {
        qs[(i, j)] + alpha * ata[(i, j)] - if i == j { alpha } else { 0.0 }
    });
    let s2 = RiccatiSettings {
        require_psd_q: false,
        ..s.clone()
    };
    let p = match validate(a, b, q2.as_ref(), r2.as_ref(), Some(n2.as_ref()), &s2) {
        Ok(p) => p,
        Err(ControlError::NotPositiveDefinite { .. }) => return Err(not_pd),
        Err(e) => return Err(e),
    };
    let orig = Data {
        a: a.to_owned(),
        b: b.to_owned(),
        q: qs,
        r: rs,
        nt: nmat.map(|nm| nm.transpose().to_owned()),
    };
    dare_core(&p, s, Some((&orig, alpha))).map_err(|e| diagnose(&p, e, true))
}

fn dare_core(
    p: &Reduced,
    s: &RiccatiSettings,
    shift: Option<(&Data, f64)>,
) -> Result<RiccatiSolution, ControlError> {
    let n = p.n;
    let sc = scaling_factor(p);
    let gs = scaled(p.g.as_ref(), sc);
    let qs = scaled(p.qt.as_ref(), 1.0 / sc);
    // symplectic pencil L − λM, L = [Ã 0; −Q I], M = [I G; 0 Ãᵀ]; Cayley: Hc = (L+M)⁻¹(L−M)
    let at = &p.at;
    let lpm = Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => at[(i, j)] + if i == j { 1.0 } else { 0.0 },
        (true, false) => gs[(i, j - n)],
        (false, true) => -qs[(i - n, j)],
        (false, false) => at[(j - n, i - n)] + if i == j { 1.0 } else { 0.0 },
    });
    let lmm = Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => at[(i, j)] - if i == j { 1.0 } else { 0.0 },
        (true, false) => -gs[(i, j - n)],
        (false, true) => -qs[(i - n, j)],
        (false, false) => -at[(j - n, i - n)] + if i == j { 1.0 } else { 0.0 },
    });
    let pnorm = (fro(lpm.as_ref()).powi(2) + fro(lmm.as_ref()).powi(2)).sqrt();
    let threshold = 2.0 * n as f64 * f64::EPSILON * pnorm;
    let lu = lpm.partial_piv_lu();
    let hc = lu.solve(&lmm);
    let not_dich = |threshold: f64| {
        // eigenvalues of the pencil: use the Cayley matrix when finite (μ → λ = (1+μ)/(1−μ))
        let distance = match hc.eigenvalues() {
            Ok(ev) => ev
                .iter()
                .map(|z| {
                    // |λ| = |1+μ|/|1−μ|
                    let num = ((1.0 + z.re).powi(2) + z.im * z.im).sqrt();
                    let den = ((1.0 - z.re).powi(2) + z.im * z.im).sqrt();
                    (num / den - 1.0).abs()
                })
                .fold(f64::INFINITY, f64::min),
            Err(_) => f64::NAN,
        };
        ControlError::NotDichotomic {
            reason: SIGN_FAILED,
            distance,
            threshold,
            discrete: true,
        }
    };
    if !all_finite(hc.as_ref()) {
        return Err(ControlError::NotDichotomic {
            reason: "L + M is singular (eigenvalue −1 of the pencil)",
            distance: 0.0,
            threshold,
            discrete: true,
        });
    }
    // W = J Hc = [H21 H22; −H11 −H12]
    let w0 = sym(Mat::from_fn(2 * n, 2 * n, |i, j| {
        if i < n {
            hc[(i + n, j)]
        } else {
            -hc[(i - n, j)]
        }
    })
    .as_ref());
    let nn = 2 * n;
    let mut w = Vec::with_capacity(nn * nn);
    for j in 0..nn {
        w.extend_from_slice(w0.col_as_slice(j));
    }
    let (sgn, iters) = match sign_of_hamiltonian(w, nn, s.max_sign_iterations) {
        Ok(v) => v,
        Err(_) => return Err(not_dich(threshold)),
    };
    let mut x = scaled(x_from_sign(&sgn, 2 * n).as_ref(), sc);
    if !all_finite(x.as_ref()) {
        return Err(not_dich(threshold));
    }
    // Hewer/Newton refinement: Acᵀ Δ Ac − Δ = −Res(X)
    let target = s.refinement_target_factor * n as f64 * f64::EPSILON;
    let mut cur = dare_residual(&p.d, x.as_ref())?;
    let mut steps = 0;
    while steps < s.max_refinement_steps && cur.rel > target {
        let op = match LyapunovOperator::new(cur.acl.as_ref(), true) {
            Ok(op) => op,
            Err(_) => break,
        };
        let delta = match op.solve_symmetric((-&cur.res).as_ref(), false) {
            Ok(d) => d,
            Err(_) => break,
        };
        let xn = sym((&x + &delta).as_ref());
        if !all_finite(xn.as_ref()) {
            break;
        }
        let nr = match dare_residual(&p.d, xn.as_ref()) {
            Ok(r) => r,
            Err(_) => break,
        };
        if nr.rel.is_nan() || nr.rel >= cur.rel {
            break;
        }
        x = xn;
        cur = nr;
        steps += 1;
    }
    let exhausted = refinement_exhausted(steps, s, cur.rel, target);
    // undo the shift of a singular R (X = X₀ + Y), then gain, closed loop and certificate on the
    // caller's data
    let (x, cur) = match shift {
        None => (x, cur),
        Some((orig, alpha)) => {
            let x = Mat::from_fn(n, n, |i, j| x[(i, j)] + if i == j { alpha } else { 0.0 });
            let cur = dare_residual(orig, x.as_ref())?;
            (x, cur)
        }
    };
    let k = cur.k.clone();
    let acl = cur.acl.clone();
    let (ev, op) = closed_loop(acl.as_ref(), s.estimate_condition, true)?;
    let modulus = |z: &(f64, f64)| (z.0 * z.0 + z.1 * z.1).sqrt();
    let max_mod = ev.iter().map(modulus).fold(0.0, f64::max);
    let dist = ev
        .iter()
        .map(|z| 1.0 - modulus(z))
        .fold(f64::INFINITY, f64::min);
    if max_mod >= 1.0 {
        let worst =
            ev.iter().copied().fold(
                (0.0, 0.0),
                |w, z| if modulus(&z) > modulus(&w) { z } else { w },
            );
        if (max_mod - 1.0).abs() <= threshold {
            return Err(ControlError::NotDichotomic {
                reason: NEAR_BOUNDARY,
                distance: (max_mod - 1.0).abs(),
                threshold,
                discrete: true,
            });
        }
        return Err(ControlError::NotStabilising {
            re: worst.0,
            im: worst.1,
        });
    }
    accept(
        dist,
        threshold,
        true,
        exhausted,
        cur.rel,
        s.max_relative_residual,
        steps,
    )?;
    // the gap Gramian's Ĝ = B(R + BᵀXB)⁻¹Bᵀ on the caller's data (`cur` is)
    let est = certify(
        op.as_ref(),
        s.estimate_condition,
        &cur.res,
        cur.denom,
        fro(x.as_ref()),
        cur.gf.as_ref(),
        Boundary {
            distance: dist,
            threshold,
            discrete: true,
        },
    )?;
    Ok(RiccatiSolution {
        x,
        k,
        closed_loop_eigenvalues: ev,
        certificate: Certificate {
            relative_residual: cur.rel,
            residual_norm: fro(cur.res.as_ref()),
            condition_estimate: est.cond,
            forward_error_estimate: est.ferr,
            imaginary_axis_distance: dist,
            dichotomy_threshold: threshold,
            inverse_sep_estimate: est.isep,
            separation: est.separation,
            refinement_steps: steps,
            sign_iterations: iters,
            scaling: sc,
            state_scaling: None,
            method: "DARE: Cayley transform of the symplectic pencil, matrix sign function \
                     (Newton on J·Hc, determinant scaling; Gardiner & Laub 1986; final \
                     Newton–Schulz steps at small order) + Newton/Hewer refinement (Hewer 1971), \
                     Bartels–Stewart Stein solves"
                .to_string(),
        },
    })
}

/// Relative residual of a candidate CARE solution X (definition in the module docs).
pub fn care_relative_residual(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    n: Option<MatRef<'_, f64>>,
    x: MatRef<'_, f64>,
) -> Result<f64, ControlError> {
    let s = RiccatiSettings {
        require_psd_q: false,
        ..Default::default()
    };
    let p = validate(a, b, q, r, n, &s)?;
    check_shape("X", x, p.n, p.n)?;
    Ok(care_residual(&p, x).rel)
}

/// Relative residual of a candidate DARE solution X (definition in the module docs).
pub fn dare_relative_residual(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    n: Option<MatRef<'_, f64>>,
    x: MatRef<'_, f64>,
) -> Result<f64, ControlError> {
    let s = RiccatiSettings {
        require_psd_q: false,
        ..Default::default()
    };
    let p = validate(a, b, q, r, n, &s)?;
    check_shape("X", x, p.n, p.n)?;
    Ok(dare_residual(&p.d, x)?.rel)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`separation_bound`]'s two steps on the closed loops of seeded random CARE and DARE
    /// solutions (n = 1 … 20, the gain factor F scaled by 10⁻³ … 10³): ‖Z‖_F ≤ tr G · tr P for
    /// the Gramian Z of the certificate's own solve, and tr P* = tr P for the adjoint's
    /// P* = −Ω*⁻¹(I), to the rounding of two backward-stable solves: c·n·ε·κ with κ =
    /// 2‖T‖_F‖P‖_F (Ω's condition number, ‖Ω‖ ≤ 2‖T‖_F in the continuous case, (‖T‖_F² + 1) in
    /// the discrete one) and c = 100. The first fails for a bound linear in ‖F‖ (checked: tr G
    /// replaced by ‖F‖_F), the second for P's trace taken with its sign (checked).
    #[test]
    fn separation_bound_holds_on_random_closed_loops() {
        let mut worst: f64 = 0.0;
        for discrete in [false, true] {
            for (n, m, seed) in [
                (1, 1, 3),
                (2, 1, 5),
                (5, 2, 7),
                (9, 3, 11),
                (17, 2, 2024),
                (20, 4, 13),
            ] {
                let pb = if discrete {
                    super::super::benchmarks::random_dare(n, m, seed)
                } else {
                    super::super::benchmarks::random_care(n, m, seed)
                };
                let s = RiccatiSettings::default();
                let (a, b, q, r) = (pb.a.as_ref(), pb.b.as_ref(), pb.q.as_ref(), pb.r.as_ref());
                let sol = if discrete {
                    solve_dare(a, b, q, r, None, &s)
                } else {
                    solve_care(a, b, q, r, None, &s)
                }
                .expect("a random stabilisable problem is solved");
                let acl = a - b * &sol.k;
                let op = LyapunovOperator::new(acl.as_ref(), discrete).expect("Schur form");
                let (pnorm, trace_p) = inverse_norm_bound(&op, n).expect("stable closed loop");
                let pstar = op
                    .solve_symmetric_in_schur_basis_buf(&identity(n), true)
                    .expect("adjoint solve");
                let trace_star = -trace(&pstar, n);
                let tnorm = fro(op.schur().t.as_ref());
                let kappa = if discrete {
                    (tnorm * tnorm + 1.0) * pnorm
                } else {
                    2.0 * tnorm * pnorm
                };
                let tol = 100.0 * n as f64 * f64::EPSILON * kappa;
                let rel = (trace_star - trace_p).abs() / trace_p;
                assert!(
                    trace_p > 0.0 && rel <= tol,
                    "tr P* {trace_star} against tr P {trace_p}: {rel:e} > {tol:e}"
                );
                for scale in [1e-3, 1.0, 1e3] {
                    let f = Mat::from_fn(n, m, |i, j| scale * pb.b[(i, j)]);
                    let z = gramian(&op, f.as_ref()).expect("Gramian");
                    // (1 + 8ε: at n = 1 the bound is attained, and each side carries at most
                    // four roundings — f², the solve's division, ‖·‖_F's square and root — so
                    // the computed ratio lies within (1 + ε)⁸ of 1; an independent review
                    // found 1 + 2.2e-16 with another seed)
                    let ratio = fro(z.as_ref()) / separation_bound(trace_p, f.as_ref(), 1.0);
                    assert!(
                        ratio <= 1.0 + 8.0 * f64::EPSILON,
                        "‖Z‖_F above tr G·tr P by {ratio} (n = {n})"
                    );
                    worst = worst.max(ratio);
                }
            }
        }
        // (the bound is attained at n = 1, where both sides are g/(2|a|), DARE g/(1 − a²))
        assert!(worst > 0.5, "bound loose everywhere: {worst:e}");
    }

    /// The balanced problem, scaled from the validated one, is bit for bit the problem that
    /// validating the scaled input gives ([`balanced`]'s claim), and it is refused exactly
    /// when that validation fails (the PSD test's tolerance is not invariant under the
    /// scaling). Two families of graded problems (state scales 2^±20, and 2^±10 to 2^±30 with
    /// entries in quarters, the second from an independent review, which found the cases
    /// where only the balanced coordinates show Q̃'s negative eigenvalue), with and without a
    /// cross term. A mismatch in one operation of the reduction's order fails it (checked by
    /// scaling G by T instead of T⁻¹), and so does dropping the repeated PSD test (checked).
    #[test]
    fn balancing_scales_the_validated_problem_exactly() {
        use super::super::balance::{congruent, left, right_scale, similar};
        use crate::control::test_lcg as lcg;
        let s = RiccatiSettings::default();
        let (mut balanced_count, mut refused) = (0, 0);
        for seed in 0..440u64 {
            let mut st = seed + 1;
            let (n, m, a, b, q, r, nm);
            if seed < 40 {
                (n, m) = (2 + (seed as usize % 9), 1 + (seed as usize % 3));
                let grade: Vec<f64> = (0..n)
                    .map(|i| 2f64.powi((i as i32 * 40) / n as i32 - 20))
                    .collect();
                a = Mat::from_fn(n, n, |i, j| lcg(&mut st) * grade[i] / grade[j]);
                b = Mat::from_fn(n, m, |i, _| lcg(&mut st) * grade[i]);
                let c = Mat::from_fn(n, n, |_, j| lcg(&mut st) / grade[j]);
                q = mm(c.transpose(), c.as_ref());
                let l = Mat::from_fn(m, m, |i, j| {
                    if i == j {
                        1.0 + lcg(&mut st).abs()
                    } else {
                        0.1 * lcg(&mut st)
                    }
                });
                r = mm(l.as_ref(), l.transpose());
                // small enough to keep Q − N R⁻¹ Nᵀ positive semidefinite
                nm = Mat::from_fn(n, m, |i, _| 1e-3 * lcg(&mut st) / grade[i]);
            } else {
                (n, m) = (2 + (seed as usize % 2), 1);
                let span = [20.0, 40.0, 60.0][seed as usize % 3];
                let grade: Vec<f64> = (0..n)
                    .map(|i| 2f64.powi(((i as f64 / (n - 1) as f64 - 0.5) * span) as i32))
                    .collect();
                let mut quarter = || (lcg(&mut st) * 8.0).round() / 4.0;
                a = Mat::from_fn(n, n, |i, j| quarter() * grade[i] / grade[j]);
                b = Mat::from_fn(n, m, |i, _| quarter() * grade[i]);
                let c = Mat::from_fn(n, n, |_, j| quarter() / grade[j]);
                q = mm(c.transpose(), c.as_ref());
                r = Mat::<f64>::identity(m, m);
                nm = Mat::from_fn(n, m, |i, _| quarter() / 8.0 / grade[i]);
            }
            for with_n in [false, true] {
                let nref = with_n.then_some(nm.as_ref());
                let Ok(p) = validate(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), nref, &s)
                else {
                    continue;
                };
                let Some(t) = super::super::balance::hamiltonian_scaling(
                    p.at.as_ref(),
                    p.g.as_ref(),
                    p.qt.as_ref(),
                ) else {
                    continue;
                };
                let nb = nref.map(|x| right_scale(x, &t));
                let pv = validate(
                    similar(a.as_ref(), &t).as_ref(),
                    left(b.as_ref(), &t).as_ref(),
                    congruent(p.d.q.as_ref(), &t).as_ref(),
                    r.as_ref(),
                    nb.as_ref().map(|x| x.as_ref()),
                    &s,
                );
                let (pb, pv) = match (balanced(&p, &s), pv) {
                    (Some((pb, tb)), Ok(pv)) => {
                        assert_eq!(tb, t);
                        (pb, pv)
                    }
                    (None, Err(_)) => {
                        refused += 1;
                        continue;
                    }
                    (b, v) => panic!(
                        "seed {seed} N {with_n}: balanced {} but the scaled validation {}",
                        if b.is_some() { "accepted" } else { "refused" },
                        if v.is_ok() { "passes" } else { "fails" }
                    ),
                };
                balanced_count += 1;
                let same = |x: &Mat<f64>, y: &Mat<f64>, what: &str| {
                    assert_eq!(x.nrows(), y.nrows());
                    assert_eq!(x.ncols(), y.ncols());
                    for j in 0..x.ncols() {
                        for i in 0..x.nrows() {
                            assert_eq!(
                                x[(i, j)].to_bits(),
                                y[(i, j)].to_bits(),
                                "seed {seed} N {with_n}: {what}[{i}, {j}]"
                            );
                        }
                    }
                };
                same(&pb.at, &pv.at, "Ã");
                same(&pb.qt, &pv.qt, "Q̃");
                same(&pb.g, &pv.g, "G");
                same(&pb.f, &pv.f, "F");
                same(&pb.d.a, &pv.d.a, "A");
                same(&pb.d.b, &pv.d.b, "B");
                same(&pb.d.q, &pv.d.q, "Q");
                same(&pb.d.r, &pv.d.r, "R");
                match (&pb.d.nt, &pv.d.nt, &pb.nrn, &pv.nrn) {
                    (Some(x), Some(y), Some(u), Some(v)) => {
                        same(x, y, "Nᵀ");
                        same(u, v, "NR⁻¹Nᵀ");
                    }
                    (None, None, None, None) => {}
                    _ => panic!("seed {seed}: cross term lost"),
                }
                assert_eq!(pb.norms.map(f64::to_bits), pv.norms.map(f64::to_bits));
            }
        }
        assert!(
            balanced_count >= 100,
            "only {balanced_count} problems were balanced"
        );
        assert!(refused >= 1, "no problem exercised the repeated PSD test");
        eprintln!("{balanced_count} balanced, {refused} refused in the balanced coordinates");
    }

    /// W = J·S for S = [I 0; 0 −I] (a sign: S² = I): the Newton–Schulz step accepts it and
    /// returns it unchanged; for S = 2·[I 0; 0 −I] (‖I − S²‖_F = 3√(2h)) it refuses.
    #[test]
    fn newton_schulz_step_is_taken_only_near_convergence() {
        let h = 3;
        let nn = 2 * h;
        // J = [0 I; −I 0]; J·S for S = s·diag(I, −I) is [0 −sI; −sI 0]
        let w_of = |s: f64| {
            let mut w = vec![0.0; nn * nn];
            for i in 0..h {
                w[i + (i + h) * nn] = -s;
                w[(i + h) + i * nn] = -s;
            }
            w
        };
        let (mut pj, mut m1) = (vec![0.0; nn * nn], vec![0.0; nn * nn]);
        let mut v = vec![f64::NAN; nn * nn];
        let mut step = |w: &[f64], v: &mut [f64]| {
            newton_schulz_step(w, v, &mut pj, &mut m1, nn, faer::Par::Seq)
        };
        let w = w_of(1.0);
        assert!(step(&w, &mut v));
        assert_eq!(v, w, "a converged sign is a fixed point");
        assert!(!step(&w_of(2.0), &mut v));
        let mut w = w_of(1.0);
        w[0] = f64::NAN;
        assert!(!step(&w, &mut v));
    }
}
