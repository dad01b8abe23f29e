//! The control layer's error type. Every variant carries the data needed to understand it; the
//! FAQ in the [module docs](super) maps each to a likely modelling cause.
use thiserror::Error;

/// Errors of the control layer (Riccati, Lyapunov, Sylvester, discretisation).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ControlError {
    /// A matrix has a NaN or infinite entry.
    #[error("matrix {matrix} has a non-finite entry {value} at row {row}, column {col} (0-based)")]
    NonFinite {
        /// Which matrix.
        matrix: &'static str,
        /// Row (0-based).
        row: usize,
        /// Column (0-based).
        col: usize,
        /// The offending value.
        value: f64,
    },
    /// A matrix has the wrong shape.
    #[error("matrix {matrix} should be {}×{} but is {}×{}", expected.0, expected.1, found.0, found.1)]
    DimensionMismatch {
        /// Which matrix.
        matrix: &'static str,
        /// Expected (rows, columns).
        expected: (usize, usize),
        /// Found (rows, columns).
        found: (usize, usize),
    },
    /// A problem with no states or no inputs.
    #[error(
        "matrix {matrix} is empty ({rows}×{cols}); the problem needs n ≥ 1 states and m ≥ 1 inputs"
    )]
    Empty {
        /// Which matrix.
        matrix: &'static str,
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
    /// A matrix that must be symmetric is not (beyond rounding).
    #[error(
        "matrix {matrix} is not symmetric: ‖M − Mᵀ‖_F = {asymmetry:e} > tolerance {tolerance:e}"
    )]
    NotSymmetric {
        /// Which matrix.
        matrix: &'static str,
        /// ‖M − Mᵀ‖_F.
        asymmetry: f64,
        /// The tolerance 100·n·ε·‖M‖_F.
        tolerance: f64,
    },
    /// R (or R + BᵀXB) is not positive definite.
    #[error("{matrix} is not positive definite: smallest eigenvalue {min_eigenvalue:e}")]
    NotPositiveDefinite {
        /// Which matrix ("R", or "R + BᵀXB").
        matrix: &'static str,
        /// Its smallest eigenvalue.
        min_eigenvalue: f64,
    },
    /// Q − N R⁻¹ Nᵀ is not positive semidefinite.
    #[error("Q − N R⁻¹ Nᵀ is not positive semidefinite: smallest eigenvalue {min_eigenvalue:e} < −{tolerance:e}")]
    NotPositiveSemidefinite {
        /// Smallest eigenvalue of Q − N R⁻¹ Nᵀ.
        min_eigenvalue: f64,
        /// Accepted rounding tolerance n·ε·max(‖Q‖_F, ‖N R⁻¹ Nᵀ‖_F).
        tolerance: f64,
    },
    /// (A, B) has an uncontrollable mode that is not stable.
    #[error("(A, B) is not stabilisable: mode λ = {re} {sign} {im_abs}i is uncontrollable (PBH rank test: σ_min([A − λI, B]) = {sigma_min:e} ≤ {threshold:e}){}", if *.discrete { format!(" and is not stable to the accuracy of its computed value (|λ| ≥ 1 − {:e})", .margin) } else { format!(" and is not stable to the accuracy of its computed value (Re λ ≥ −{:e})", .margin) })]
    NotStabilisable {
        /// Real part of the mode.
        re: f64,
        /// Imaginary part of the mode.
        im: f64,
        /// "+" or "−" (for the message).
        sign: &'static str,
        /// |Im λ| (for the message).
        im_abs: f64,
        /// Smallest singular value of [A − λI, B] (A, B of the balanced pair D⁻¹AD, D⁻¹B, see
        /// `riccati`'s PBH diagnosis).
        sigma_min: f64,
        /// Rank threshold √ε·‖[A, B]‖_F (balanced pair).
        threshold: f64,
        /// Accuracy of the computed λ, 2n·ε·‖A‖_F·κ(λ) capped at √ε·max(‖A‖_F, 1) (discrete
        /// with max(‖A‖_F, 1); balanced pair): a mode closer than this to the boundary counts as
        /// not stable.
        margin: f64,
        /// Discrete-time problem (stability region is the unit disc).
        discrete: bool,
    },
    /// The Hamiltonian (CARE) or symplectic pencil (DARE) has eigenvalues on or too near the
    /// imaginary axis (unit circle): no stabilising solution can be certified.
    #[error("{} has eigenvalues on or too near the {}: {reason}; computed distance {distance:e}, threshold {threshold:e} (an undetectable or uncontrollable mode on the stability boundary?)", if *.discrete { "the symplectic pencil" } else { "the Hamiltonian" }, if *.discrete { "unit circle" } else { "imaginary axis" })]
    NotDichotomic {
        /// What showed it: the sign iteration failed, or a closed-loop eigenvalue lies within the
        /// threshold of the boundary.
        reason: &'static str,
        /// Distance found (min |Re λ|, or min | |λ| − 1 |).
        distance: f64,
        /// Threshold below which the dichotomy is not trusted.
        threshold: f64,
        /// Discrete-time problem.
        discrete: bool,
    },
    /// The computed X is not resolved from the anti-stabilising solution: the Newton correction
    /// at X is not small against the gap between the two (see `control::riccati`, separation
    /// test). The signature of closed-loop eigenvalues on the stability boundary that the
    /// computed closed loop hides at a small distance, or of an X too inaccurate to certify.
    #[error("the stabilising solution is not resolved from the anti-stabilising one: the Newton correction E at the computed X is ρ(Z·E) = {ratio:e} of their gap Z⁻¹ = X₊ − X₋ (quadratic convergence needs ≤ {limit}); the computed closed loop lies {distance:e} from the {} — a problem with closed-loop eigenvalues on the boundary or one that cannot be told from such at working precision (an undamped mode that the cost does not weight, or a Q with too little weight on it?), or a computed X too inaccurate to be certified as the stabilising solution (badly scaled coordinates?)", if *.discrete { "unit circle" } else { "imaginary axis" })]
    NotSeparated {
        /// ρ(Z·E): spectral radius of the Gramian Z = (X₊ − X₋)⁻¹ times the Newton correction E.
        ratio: f64,
        /// The largest accepted ratio.
        limit: f64,
        /// Distance of the computed closed-loop eigenvalues from the boundary.
        distance: f64,
        /// Discrete-time problem.
        discrete: bool,
    },
    /// The computed solution does not stabilise the closed loop.
    #[error("the computed X does not stabilise A − BK: closed-loop eigenvalue {re} + {im}i")]
    NotStabilising {
        /// Real part of the offending closed-loop eigenvalue.
        re: f64,
        /// Imaginary part.
        im: f64,
    },
    /// The residual is still too large after refinement.
    #[error("relative residual {relative_residual:e} after {steps} refinement steps exceeds the bound {bound:e}")]
    ResidualTooLarge {
        /// Relative residual reached.
        relative_residual: f64,
        /// The bound (RiccatiSettings::max_relative_residual).
        bound: f64,
        /// Refinement steps taken.
        steps: usize,
    },
    /// A Lyapunov/Sylvester/Stein equation is singular (eigenvalues λᵢ + μⱼ ≈ 0, or λᵢμⱼ ≈ 1).
    #[error("the {equation} equation is singular at diagonal block ({}, {}): the coefficient matrices have eigenvalues λ, μ with λ + μ ≈ 0 (continuous) or λμ ≈ 1 (discrete)", block.0, block.1)]
    SingularEquation {
        /// Which equation.
        equation: &'static str,
        /// Block position (row, column) in the Schur basis.
        block: (usize, usize),
    },
    /// An iterative kernel did not converge.
    #[error("{stage} did not converge")]
    NoConvergence {
        /// Which stage.
        stage: &'static str,
    },
    /// A linear system is singular.
    #[error("matrix {matrix} is singular to working precision")]
    Singular {
        /// Which matrix.
        matrix: &'static str,
    },
    /// A parameter is out of range.
    #[error("parameter {name} = {value} is out of range: {reason}")]
    BadParameter {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What is allowed.
        reason: &'static str,
    },
}

/// The Riccati solvers' error type (the control layer's single enum).
pub type RiccatiError = ControlError;

/// `DimensionMismatch` unless `a` is `rows × cols` (shared by the solvers' input validation).
pub(crate) fn check_shape(
    name: &'static str,
    a: faer::MatRef<'_, f64>,
    rows: usize,
    cols: usize,
) -> Result<(), ControlError> {
    if a.nrows() != rows || a.ncols() != cols {
        return Err(ControlError::DimensionMismatch {
            matrix: name,
            expected: (rows, cols),
            found: (a.nrows(), a.ncols()),
        });
    }
    Ok(())
}

/// Whether every entry of `a` is finite: by columns, as a bitwise fold over contiguous ones
/// (vectorised; a scan with an exit branch per entry cost an n = 17 CARE solve's validation
/// about 1 µs over its dozen checks).
pub(crate) fn all_finite(a: faer::MatRef<'_, f64>) -> bool {
    (0..a.ncols()).all(|j| match a.col(j).try_as_col_major() {
        Some(c) => all_finite_slice(c.as_slice()),
        None => (0..a.nrows()).all(|i| a[(i, j)].is_finite()),
    })
}

/// Whether every entry of `v` is finite, as a bitwise fold without an exit branch (|x| ≤ MAX
/// is false exactly for NaN and ±∞), which LLVM vectorises.
#[inline(always)]
pub(crate) fn all_finite_slice(v: &[f64]) -> bool {
    v.iter().fold(true, |ok, &x| ok & (x.abs() <= f64::MAX))
}

/// `NonFinite` at the first NaN or infinite entry of `a` (column-major order).
pub(crate) fn check_finite(
    name: &'static str,
    a: faer::MatRef<'_, f64>,
) -> Result<(), ControlError> {
    if all_finite(a) {
        return Ok(());
    }
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            if !a[(i, j)].is_finite() {
                return Err(ControlError::NonFinite {
                    matrix: name,
                    row: i,
                    col: j,
                    value: a[(i, j)],
                });
            }
        }
    }
    Ok(())
}
