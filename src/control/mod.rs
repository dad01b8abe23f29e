//! # control — Riccati, Lyapunov and Sylvester equations (knows nothing of trains)
//!
//! ## Equations
//!
//! **CARE** (continuous time), stabilising solution X = Xᵀ ⪰ 0 of
//!
//! $$A^\top X + X A - (X B + N) R^{-1} (B^\top X + N^\top) + Q = 0,\qquad K = R^{-1}(B^\top X + N^\top),$$
//!
//! so that A − BK is Hurwitz (u = −Kx minimises ∫ xᵀQx + 2xᵀNu + uᵀRu dt).
//!
//! **DARE** (discrete time), stabilising solution of
//!
//! $$A^\top X A - X - (A^\top X B + N)(R + B^\top X B)^{-1}(B^\top X A + N^\top) + Q = 0,\qquad
//! K = (R + B^\top X B)^{-1}(B^\top X A + N^\top),$$
//!
//! so that all eigenvalues of A − BK lie inside the unit circle.
//!
//! The cross term is removed by the usual reduction Ã = A − BR⁻¹Nᵀ, Q̃ = Q − NR⁻¹Nᵀ,
//! G = BR⁻¹Bᵀ, giving ÃᵀX + XÃ − XGX + Q̃ = 0 (CARE) and X = ÃᵀX(I + GX)⁻¹Ã + Q̃ (DARE).
//!
//! ## Relative residual (used everywhere: certificate, tests, CLI)
//!
//! CARE: ‖Res‖_F / (‖Q̃‖_F + 2‖Ã‖_F‖X‖_F + ‖G‖_F‖X‖_F²), Res = ÃᵀX + XÃ − XGX + Q̃.
//!
//! DARE (the analogous form: the sum of the norms of the terms, on the caller's data so that it
//! also applies to singular R): ‖Res‖_F / (‖Q‖_F + ‖X‖_F + ‖AᵀXA‖_F + ‖F‖_F) with
//! F = (AᵀXB + N)(R + BᵀXB)⁻¹(BᵀXA + Nᵀ) and Res = AᵀXA − X − F + Q.
//!
//! ## Method
//!
//! 1. **Validation**: shapes, finiteness, symmetry of Q and R (‖M − Mᵀ‖_F ≤ 100·n·ε·‖M‖_F), R ≻ 0
//!    (Cholesky), Q̃ ⪰ 0 with λ_min(Q̃) ≥ −n·ε·max(‖Q‖_F, ‖NR⁻¹Nᵀ‖_F).
//! 2. **Balancing and scaling**: the state is balanced, x = T x̃ with T diagonal (powers of two),
//!    by the structure-preserving similarity diag(T, T⁻¹) of the Hamiltonian (as SciPy's
//!    solvers, after Benner's symplectic balancing; `balance::hamiltonian_scaling`), when it at
//!    least halves ‖H‖_F (`RiccatiSettings::balance`, default on). X and K are returned in the
//!    caller's coordinates, mapped exactly; the certificate is that of the balanced problem and
//!    names T (`Certificate::state_scaling`). In graded coordinates the closed loop's Schur form
//!    has a backward error ε·‖A − BK‖ that swamps its eigenvalues: without the balancing such
//!    problems were refused as singular (review: 8 of 180 graded DAREs, which SciPy solves), and
//!    CAREX 20 as not dichotomic. Then X = s·X̂ with s = √(‖Q̃‖_F/‖G‖_F), so the scaled
//!    Hamiltonian has ‖sG‖_F = ‖Q̃/s‖_F (Petkov, Christov & Konstantinov 1991; SLICOT SB02MD's
//!    scaling option).
//! 3. **Stable invariant subspace without eigenvalue reordering**: the matrix sign function
//!    (Roberts 1971; Denman & Beavers 1976) by Newton's iteration with determinant scaling
//!    (Byers 1987; Kenney & Laub 1995, "The matrix sign function", IEEE TAC 40(8)), carried out on
//!    the symmetric matrix W = J·H so that the Hamiltonian structure is preserved (Byers 1987).
//!    For J·H of order ≤ 64 the last steps, once the relative change is below 10⁻² and
//!    ‖I − S²‖_F ≤ 1/4 is verified, are inverse-free Newton–Schulz steps S ← S(3I − S²)/2
//!    (Kenney & Laub 1991; Higham, *Functions of Matrices*, 2008, §5.3): two products instead of
//!    an inversion. The iteration stops after an unscaled step whose predicted relative error,
//!    c·‖ΔW‖_F² from its quadratic convergence (c = ½ Newton, 3/2 Newton–Schulz), is below ε/2.
//!    For the DARE, the symplectic pencil (L, M) = ([Ã 0; −Q̃ I], [I G; 0 Ãᵀ]) is mapped by the
//!    Cayley transform H_c = (L + M)⁻¹(L − M), which sends the unit disc to the left half plane
//!    (Gardiner & Laub 1986, "A generalization of the matrix-sign-function solution for algebraic
//!    Riccati equations", IJC 44). λ = −1 lies on the unit circle, so L + M is nonsingular whenever
//!    the problem has a dichotomy. X solves [S₁₂; S₂₂ + I]X = −[S₁₁ + I; S₂₁] (least squares, QR).
//!    The sign-function route replaces the Schur method with reordering (Laub 1979, "A Schur
//!    method for solving algebraic Riccati equations", IEEE TAC 24; Arnold & Laub 1984,
//!    "Generalized eigenproblem algorithms and software for algebraic Riccati equations",
//!    Proc. IEEE 72; reordering by Bai & Demmel 1993) because faer 0.24 exposes no reordering; it
//!    is backward stable in practice when followed by Newton refinement (Benner 1997).
//! 4. **Refinement**: Newton–Kleinman (Kleinman 1968) in correction form, AcᵀΔ + ΔAc = −Res(X),
//!    X ← X + Δ (DARE: Hewer 1971, AcᵀΔAc − Δ = −Res(X)), each step accepted only if it lowers
//!    the relative residual; stops at `refinement_target_factor`·n·ε or on stagnation. The
//!    Lyapunov/Stein equations are solved by Bartels–Stewart ([`lyapunov`]). Where a
//!    stabilising solution exists Newton converges quadratically (at most two steps from the
//!    sign function's X on every CAREX/DAREX case and random problem measured); in the critical
//!    case — closed-loop eigenvalues on the boundary — only linearly, the error halving per step
//!    (Guo & Lancaster 1998, Math. Comp. 67; Guo 1998, SIAM J. Matrix Anal. Appl. 20). So, when
//!    Q̃ ⪰ 0 was verified (the premise of Kleinman's quadratic convergence), a refinement still
//!    lowering the residual above its target at its last allowed step (of ≥ 8) is refused as
//!    `NotDichotomic`.
//! 5. **Checks**: A − BK stable; the distance of its eigenvalues (= the stable eigenvalues of the
//!    Hamiltonian/pencil) from the stability boundary above 2·n·ε·‖H‖_F (scaled H; DARE: of the
//!    pencil [L, M]); the refinement's rate test of step 4; relative residual ≤
//!    `max_relative_residual`; and the **separation test**, which needs no Q̃ ⪰ 0: the
//!    anti-stabilising solution is X₋ = X₊ − Z⁻¹ with the gain Gramian Z of
//!    A_cl Z + Z A_clᵀ + G = 0 (DARE: A_cl Z A_clᵀ − Z + B(R + BᵀXB)⁻¹Bᵀ = 0), and the solution is
//!    refused as `NotSeparated` when the Newton correction E = Ω⁻¹(Res) is not small against
//!    that gap, ρ(Z·E) > 1/5. On the scalar CARE ρ = t(t + 1)/(2t + 1)² with t the error over
//!    the gap, so ρ ≈ t in Newton's quadratic regime and ρ → 1/4 on a critical problem (Δ = 0),
//!    where the computed X's own gap closes with its error; 1/5 is t ≈ 0.62 (`riccati`,
//!    `SEPARATION_LIMIT`). It is computed on the closed loop's Schur form (the triangular
//!    solves of the correction and of P = −Ω⁻¹(I), and the Gramian's where the bound below is
//!    not small), whenever that form is (always below order 100, and with the estimate); the
//!    Gramian's solve is skipped where ‖Z‖_F‖E‖_F ≤ tr G·tr P·‖E‖_F ≤ 1e-3 (P = −Ω⁻¹(I), the
//!    certificate's bound of 1/sep; `riccati`, `separation_bound`), and that bound is reported.
//!    `tests/control_critical.rs` checks critical problems (undamped modes unobservable through
//!    Q, CARE and DARE, in oblique bases; CAREX 11 in 3 200 rotated and rescaled bases; critical
//!    DAREs with indefinite Q) and solvable neighbours. Before the separation test CAREX 11 was
//!    accepted in 23 of 200 rotated bases and 134 of 3 000 rescaled ones, the critical DAREs in
//!    58 of 300; now in 1 of 3 200 and 1 of 300. A closed loop whose Lyapunov operator is
//!    singular to working precision is refused as `NotDichotomic`.
//!    **Limit (known gap):** a critical problem whose refinement reaches the rounding floor is
//!    the stabilising solution of a problem within rounding of it, with the closed loop about
//!    √ε (relative) from the boundary, and ρ(Z·E) is then rounding noise, anywhere below 1/4:
//!    such solutions can be accepted (those two above; with an independent review's generators,
//!    after the factored residual below: 4 of 2 200 exactly critical integer problems with
//!    indefinite Q, 29 of 2 000 with Q ⪰ 0 and unobservable boundary modes, closed loops
//!    1e-8 … 2e-6 from the boundary), each with a forward-error estimate that holds (no case
//!    understated its error by more than 10×). The other way round, nearly critical problems
//!    whose true closed loop moves by 3–50 % under a 4-ulp change of the data are refused as
//!    `NotSeparated` (54 of 300 in the review's stiff, near-critical family with Q ≻ 0 and
//!    κ(T) ≤ 1e3; 15 of 720 with an unweighted lightly damped mode; 77 of 6 820 exact 3×3
//!    problems, nearly all within an ulp of critical): they cannot be told from critical ones
//!    in double precision. Its family with Q = εI or εCᵀC (ε = 1e-16 … 1e-4, n ≤ 20) is solved
//!    in 600 of 600, largest ρ 6.8e-4. The CARE residual forms its quadratic term as (XF)(XF)ᵀ, G = FFᵀ: from
//!    the explicit G its rounding noise alone refused well-posed problems (review: CAREX 17 in
//!    bases with κ(T) = 100, 8 of 10; now 0 of 10, and 1 of 10 at κ(T) = 1e3).
//! 6. **Certificate** in the sense of SLICOT SB02RD (Byers 1985; Kenney & Hewer 1990; Ghavimi &
//!    Laub 1995): with Ω(Z) = AcᵀZ + ZAc (DARE: AcᵀZAc − Z) on the closed loop Ac = A − BK and
//!    its real Schur form Ac = U T Uᵀ (computed once per solve), `sep⁻¹` = ‖Ω⁻¹‖, the norm
//!    induced by the Frobenius norm, is bounded by ‖P‖_F for P = −Ω⁻¹(I): σ_sym ≤ ‖Ω⁻¹‖ ≤
//!    ‖P‖_F ≤ √n·σ_sym, σ_sym the norm on symmetric matrices, because −Ω⁻¹ is a positive map on
//!    a stable closed loop (derivation at `inverse_norm_bound` in `riccati.rs`; the
//!    spectral-norm form is Hewer & Kenney 1988's). P costs one triangular Bartels–Stewart
//!    solve in the Schur basis, where UᵀIU = I. (SB02RD estimates the 1-norm by Hager's method,
//!    4–8 such solves, for a lower bound of ‖Ω̃⁻¹‖₁, itself within a factor n of ‖Ω⁻¹‖ either
//!    way, and nothing bounds how far below ‖Ω̃⁻¹‖₁ the estimate may fall; this crate did so
//!    until the eleventh session.) Then
//!    - `condition_estimate` κ = ‖P‖_F·(‖Q̃‖_F + 2‖Ã‖_F‖X‖_F + ‖G‖_F‖X‖_F²)/‖X‖_F, for the CARE
//!      an upper bound of Byers' condition number (his Θ and Π terms are at most 2‖X‖₂‖Ω⁻¹‖ and
//!      ‖X‖₂²‖Ω⁻¹‖). DARE: ‖P‖_F times the residual denominator over ‖X‖_F, **not** a bound of
//!      SB02RD's DARE condition number, whose term in G = BR⁻¹Bᵀ can be far larger (a review's
//!      n = 4 example: 3.1e4 against 2.7e8, while X's measured sensitivity to B was 0.4 per
//!      unit relative change);
//!    - `forward_error_estimate` = (‖Ω⁻¹(Res)‖_F + ‖P‖_F·γ)/‖X‖_F with γ = (n + 4)·ε·denominator
//!      the rounding error of the computed residual (‖Ω⁻¹(Res)‖_F = ‖Ω̃⁻¹(UᵀRes U)‖_F exactly,
//!      and ‖Ω⁻¹(E)‖_F ≤ ‖E‖₂‖P‖_F for the residual's error E): the first-order error
//!      ΔX ≈ −Ω⁻¹(Res) (one more Newton step) plus what rounding hides.
//!
//! 7. **DARE with singular R ⪰ 0** (e.g. DAREX 3, R = 0): with X = X₀ + Y, X₀ = αI, the DARE for
//!    X is exactly the DARE for Y with R' = R + BᵀX₀B, N' = N + AᵀX₀B, Q' = Q + AᵀX₀A − X₀; R' ≻ 0
//!    when B has full rank on ker R. The precondition checked is then [[Q, N], [Nᵀ, R]] ⪰ 0.
//!
//! ## Preconditions
//!
//! (A, B) stabilisable, (Q̃, A) detectable (no unobservable mode on the stability boundary), R ≻ 0
//! (DARE: R ⪰ 0 with R + BᵀXB ≻ 0).
//!
//! ## Accuracy on the benchmark collections
//!
//! A second, independent method checks the first in the tests: the extended Hamiltonian
//! pencil by complex QZ with reordering (`pencil.rs`, Van Dooren 1981, SciPy's route; test-only,
//! and why it is not a fallback is said there). Its unrefined X agrees with the sign route's
//! within 2.2·n·ε·κ (κ the condition estimate) on 64 seeded random problems, n = 1 … 30, and
//! within 100·n·ε·κ + 10·ferr on 17 of the 18 CAREX cases the sign route solves (CAREX 20,
//! n = 421, κ ≈ 8e13: 2.3e-6; measured 2026-12-14); on CAREX 12 the two differ by 4.3e-4, the QZ route's own error
//! (SciPy's solver, the same method: 6.3e-4; ours ≥ 6 digits), and CAREX 17 (κ ≈ 1e19) has no
//! X by QZ. For the DARE the extended symplectic pencil, Cayley-transformed so that the
//! infinite eigenvalues of a singular A become finite: within 2.1·n·ε·κ on 48 seeded random
//! problems, each with and without a cross term, and within 100·n·ε·κ + 10·ferr on all 15 DAREX
//! cases (DAREX 14, κ ≈ 5e7: 4.5e-10; DAREX 15, n = 100: 8.4e-13).
//!
//! See `src/control/BENCHMARKS.md` (CAREX/DAREX table against SciPy's required digits, and the
//! solve times); the table is produced by `cargo test --release --test control_benchmarks --
//! --nocapture`.
//!
//! ## Performance notes
//!
//! The sign iteration costs about 8 inversions of the 2n×2n matrix J·H (up to order 64 an own
//! Gauss–Jordan inverse, `gauss_jordan.rs`, its steps in pairs, AVX2 through pulp's runtime
//! dispatch, twice the speed of the LDLᵀ one at order 34; below order 512 an own Bunch–Kaufman LDLᵀ
//! inverse, `symmetric_inverse.rs`; parallel LU above; at order ≤ 64 the last steps are
//! Newton–Schulz products); its update and
//! convergence measure are one pass over a contiguous buffer. One real Schur form of A − BK
//! (an own Householder–Francis QR, `schur.rs`, with nalgebra's as the fallback: faer 0.24 keeps
//! its own private) gives the closed-loop eigenvalues and, for the condition estimate, the
//! operator of 5–9 triangular Lyapunov solves in the Schur basis — symmetric ones, half the
//! blocks, with the 2×2 blocks' Kronecker systems factored once per operator; from n = 100
//! the correction solve runs beside the estimator on two threads (deterministic: the results
//! do not depend on the thread), and without the estimate the eigenvalues come from faer's
//! faster multishift QR. Below order 128 the least-squares extraction of X is an unblocked
//! Householder QR (`householder.rs`). Set `estimate_condition: false` when only X and K are
//! needed.
//!
//! Small faer `Mat`s have a padded column stride whose extra rows are not initialised, and
//! faer's product kernels read along them: stale subnormal garbage there made an n = 17 solve
//! a third slower, depending on what the heap held before (found by flushing subnormals one
//! section at a time). The Newton–Schulz products therefore run on plain buffers.
//!
//! faer's products (the gemm crate's AVX-512 micro-kernels) return with the vector registers'
//! upper halves dirty, and on AMD's Zen 4 every SSE-encoded instruction after them waited on
//! those halves until the next AVX function returned: a plain loop ran 3.7× slower. Every
//! product of this module goes through `product.rs`, which resets the state (an n = 17 CARE
//! 122 → 114 µs). Loops that LLVM compiles for two SSE lanes or leaves scalar (the Schur form's
//! bulge updates, the least squares' reflectors) are explicit AVX2 vectors, rounded as written,
//! so the portable and vector kernels give the same bits.
//!
//! An n = 17 CARE solve makes about 70 allocations of 1–10 KB. glibc serves them from its large
//! bins and consolidates its fast bins on each: 4 µs of a 122 µs solve on a Zen 3 EPYC. The
//! `skyhook` binary and the benchmarks therefore allocate with mimalloc; the library sets no
//! allocator, so a program that links it chooses its own.
//!
//! faer's high-level calls (`Mat::qr`, `&a * &b`, `eigenvalues`, …) take the global parallelism
//! setting. `Mat::qr` then handed work to the thread pool even at order 34 (its blocked
//! Householder update); the least-squares extraction of X therefore calls faer's low-level QR
//! with explicit parallelism — measured 560 → 340 µs per n = 17 CARE, most of the difference
//! being worker threads spinning on the second core. On the rest of an n = 17 solve's path perf
//! shows no thread hand-off.
//!
//! Tried and not kept: a Gauss–Jordan inversion on plain arrays (a third fewer instructions than
//! faer's LBLᵀ at order 34, but it lost up to 4.5 of CAREX 13's residual digits), and again
//! vectorised (runtime-dispatched AVX2 + FMA, 9 µs against faer's 15 µs at order 34: a CARE
//! 256 → 247 µs), where CAREX 13 lost 4.7 digits (14.8 → 10.1; partial pivoting does not keep
//! the symmetric J·H's scaling as LBLᵀ's symmetric pivoting does). That second try also showed
//! that CAREX 11's refusal had depended on rounding: with the other inverse the sign iteration
//! stagnated after 91 iterations instead of failing, and the refined X (closed-loop
//! Re λ = −2.6e-12) passed the rounding threshold 2n·ε·‖H‖. Two checks against that were tried
//! and removed: a robust-stability certificate 2‖P‖·‖G‖‖ΔX‖ < 1 (AclᵀP + PAcl = −I) refused
//! five legitimate CAREX cases (6, 8, 13, 14, 17), the normwise bound being far too
//! pessimistic; and a margin κ_H(λ)·2n·ε·‖H‖_F capped at √ε·‖H‖_F (κ_H the eigenvalue's
//! condition number in H, from the block triangularisation by [I 0; X I]) refused, in an
//! independent review, a clearly dichotomic stiff problem (a defective stable pair at −0.01
//! beside −1e6: κ_H is infinite for a defective eigenvalue and the cap is set by the fast
//! mode), now a test in `tests/control_critical.rs`.
//! Stopping the sign iteration one step early on quadratic convergence (one inversion less, but
//! CAREX 17 lost 1.2 digits) — a rule on the relative change; the rule now used predicts the
//! error from ‖ΔW‖_F and stops only below ε/2 (CAREX 17: −1.6 → −1.8 digits without the
//! balancing, −1.6 with it; a known failure, κ ≈ 1e19).
//! Also tried in the seventh session and not kept (each measured by interleaved runs, no
//! gain beyond ±1 %): the LDLᵀ inverse's substitutions four columns of L at a time (slower:
//! 10.8 → 12.5 µs per inverse at order 34), compiling it for AVX-512, the whole crate for
//! x86-64-v3 (−3.5 %, not worth a non-portable binary), one logarithm per determinant instead
//! of one per pivot, the symmetric Lyapunov solve in axpy form, and Newton–Schulz from a
//! relative change of 10⁻¹.
//!
//! ## FAQ — which modelling mistake each error usually means
//!
//! | error | likely cause |
//! |---|---|
//! | `NonFinite` | a parameter missing in the model (NaN from 0/0), or a unit slip overflowing. |
//! | `DimensionMismatch`, `Empty` | B built for a different state order; R sized by a different actuator count. |
//! | `NotSymmetric` | Q or R typed by hand with a transposed entry. |
//! | `NotPositiveDefinite` (R) | an actuator with zero or negative control weight. |
//! | `NotPositiveSemidefinite` | a cross weight N too large for R (Q − NR⁻¹Nᵀ indefinite), or a sign slip in Q. |
//! | `NotStabilisable` | an unstable or marginal mode no actuator reaches (e.g. a rigid-body drift with no force on it); the eigenvalue is named. |
//! | `NotDichotomic` | an undamped mode invisible to the cost (Q gives it no weight) or unreachable by the inputs: give it weight, damping or an actuator. The reason says what showed it: the sign iteration failed, a closed-loop eigenvalue within the rounding threshold of the boundary, or a refinement converging only linearly. |
//! | `NotSeparated` | the same causes, hidden by rounding: the computed closed loop sits a little off the boundary, but the solution cannot be told from the anti-stabilising one (ρ(Z·E) > 1/5). Give the mode weight or damping; if it is meant to be lightly damped, weight it more so that the gap to the anti-stabilising solution opens. |
//! | `NotStabilising` | usually one of the two above at a milder level; check (A, B) and (Q, A). |
//! | `ResidualTooLarge` | extremely ill-conditioned data (weights spanning many decades): rescale units. |
//! | `SingularEquation` | Lyapunov/Sylvester with eigenvalues λᵢ + μⱼ = 0 (e.g. an unstable A given to `lyap`). |
//!
//! ## Other tools
//!
//! [`lyapunov`] (continuous/discrete Lyapunov, Sylvester), [`covariance`] (H2 / rms),
//! [`kalman`] (filter gain by the dual CARE), [`discretize`] (ZOH and sampled-LQR weights),
//! [`benchmarks`] (CAREX/DAREX generators and seeded random systems).

/// Calls `four` on the items of `it` four at a time and `one` on a last group of fewer, in
/// order (the small kernels' column loops, which share each load of their common vectors
/// among four columns: `gauss_jordan`, `householder`). The closures must end up inlined
/// into the caller's vector context: a body left out of line loses it, and its intrinsics
/// become calls (measured in the fourteenth session: a Gauss–Jordan variant with one more
/// call site went 6 → 123 µs per inverse; BENCHMARKS.md).
#[inline(always)]
pub(crate) fn in_fours<T>(
    mut it: impl Iterator<Item = T>,
    mut four: impl FnMut([T; 4]),
    mut one: impl FnMut(T),
) {
    loop {
        let group: [Option<T>; 4] = std::array::from_fn(|_| it.next());
        if let [Some(a), Some(b), Some(c), Some(d)] = group {
            four([a, b, c, d]);
        } else {
            group.into_iter().flatten().for_each(&mut one);
            return;
        }
    }
}

/// The bit patterns of `v`, for the tests that require the same bits (`==` on `f64` would
/// take −0.0 for 0.0).
#[cfg(test)]
pub(crate) fn test_bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// The seeded generator of the control modules' unit tests: a 64-bit LCG (Knuth's MMIX
/// constants), uniform in [−1, 1).
#[cfg(test)]
pub(crate) fn test_lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6_364_136_223_846_793_005)
        .wrapping_add(1_442_695_040_888_963_407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

/// Test matrices of the small inverses: symmetric D S D with S uniform in [−1, 1] (zero
/// diagonal if asked) and D = 10^(spread·u).
#[cfg(test)]
pub(crate) fn test_random_sym(n: usize, seed: u64, spread: f64, zero_diag: bool) -> Vec<f64> {
    let mut s = seed;
    let d: Vec<f64> = (0..n)
        .map(|_| 10f64.powf(spread * test_lcg(&mut s)))
        .collect();
    let mut w = vec![0.0; n * n];
    for j in 0..n {
        for i in j..n {
            let v = if i == j && zero_diag {
                0.0
            } else {
                test_lcg(&mut s)
            } * d[i]
                * d[j];
            w[i + j * n] = v;
            w[j + i * n] = v;
        }
    }
    w
}

/// A column-major n×n buffer as a matrix (tests).
#[cfg(test)]
pub(crate) fn test_as_mat(v: &[f64], n: usize) -> faer::Mat<f64> {
    faer::Mat::from_fn(n, n, |i, j| v[i + j * n])
}

pub mod balance;
pub mod benchmarks;
pub mod covariance;
pub mod discretize;
pub mod error;
mod gauss_jordan;
mod householder;
pub mod kalman;
pub mod lyapunov;
#[cfg(test)]
mod pencil;
mod product;
pub mod riccati;
mod schur;
mod sign_pass;
mod symmetric_inverse;

pub use error::{ControlError, RiccatiError};
pub use riccati::{
    care_relative_residual, dare_relative_residual, solve_care, solve_dare, Certificate,
    RiccatiSettings, RiccatiSolution,
};
