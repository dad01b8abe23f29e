//! Analysis of linear time-invariant loops: poles, frequency responses and stability margins.
//!
//! This layer knows nothing of trains: it takes matrices (`faer::Mat<f64>`) and returns data.
//! Drawing lives in [`crate::report::plot`] and [`crate::report::bode`].
//!
//! # Frequency response
//!
//! $G(j\omega) = C (j\omega I - A)^{-1} B + D$ is evaluated by Laub's method (A. J. Laub,
//! "Efficient multivariable frequency response computations", IEEE TAC 26(2), 1981): $A$ is
//! reduced once to upper Hessenberg form $A = U H U^\top$ by Householder reflections, then for
//! every frequency the Hessenberg system $(j\omega I - H) X = U^\top B$ is solved by an
//! $O(n^2)$ LU factorisation with partial pivoting, and $G = (C U) X + D$. Sampled-data loops use
//! the same solver with $z = e^{j\omega h}$ in place of $j\omega$.
//!
//! The unwrapped phase ([`FrequencyResponse::phase_deg_unwrapped`]) is tracked by continuity from
//! the first (lowest) grid frequency: each grid interval is bisected (geometrically) until every
//! sub-step changes the phase by less than 30° and two levels of subdivision agree, so the
//! result does not depend on how coarse the grid is.
//!
//! # Margins (definitions)
//!
//! For a scalar loop $L(j\omega)$ under negative feedback ($u = -L\,e$), see [`Margins`]:
//!
//! * **Phase crossover** $\omega_{pc}$: $\operatorname{Im} L(j\omega_{pc}) = 0$ and
//!   $\operatorname{Re} L(j\omega_{pc}) < 0$ (the phase is an odd multiple of −180°). The gain
//!   margin there is the factor $g = 1/|L(j\omega_{pc})|$. Factors $g > 1$ are *upward* margins
//!   (the loop gain may be multiplied by up to $g$); factors $g < 1$ are *downward* margins. The
//!   smallest upward and the largest downward factor are reported; `None` when no such crossing.
//! * **Gain crossover** $\omega_{gc}$: $|L(j\omega_{gc})| = 1$. The phase margin is
//!   $\mathrm{PM} = 180° + \angle L(j\omega_{gc})$ reduced to $(-180°, 180°]$ — exact modulo
//!   360°, no unwrapping involved, so a negative margin stays negative. The worst (smallest) one
//!   is reported.
//! * **Delay margin**: the smallest extra loop delay $\tau \ge 0$ that puts a closed-loop pole on
//!   the imaginary axis at some gain crossover: $\tau = \min_{gc} \mathrm{PM}_{2\pi}/\omega_{gc}$,
//!   where $\mathrm{PM}_{2\pi} \in [0, 2\pi)$ is the phase margin in radians reduced modulo
//!   $2\pi$ (a negative PM therefore gives $(\mathrm{PM}+2\pi)/\omega_{gc}$). The margin is only
//!   meaningful when the nominal closed loop is stable; [`Margins::closed_loop_stable`] says so.
//! * **Disk margin** (balanced, skew σ = 0; Seiler, Packard & Gahinet, "An introduction to disk
//!   margins", IEEE Control Systems Magazine 40(5), 2020): with $S = (I + L)^{-1}$,
//!   $\alpha_{\max} = 1 / \sup_\omega \mu_\Delta\big(S(j\omega) - \tfrac12 I\big)$ over diagonal
//!   complex $\Delta$. The loop tolerates simultaneous gain factors in
//!   $\big[\tfrac{1-\alpha/2}{1+\alpha/2}, \tfrac{1+\alpha/2}{1-\alpha/2}\big]$ and phase
//!   changes within $\pm 2\arctan(\alpha/2)$ in every channel. For one channel $\mu = |\cdot|$
//!   and the margin is exact; for several channels we compute an **upper bound on μ**
//!   ($\min(\bar\sigma(M), \bar\sigma(D M D^{-1}))$ with Osborne's diagonal scaling $D$), so
//!   the reported $\alpha$ is a guaranteed, possibly conservative, **lower bound** on the true
//!   multi-loop disk margin. See [`DiskMargin`].
//! * **Return difference**: $\min_\omega \underline\sigma(I + L(j\omega))$ and its frequency.
//! * **Loop at a time** (state feedback $u = -Kx$ on $\dot x = Ax + Bu$): channel $i$ is broken at
//!   the plant input with all other loops closed, $L_i(s) = K_i (sI - A + B_{\bar i} K_{\bar i})^{-1}
//!   b_i$ where $\bar i$ are the other channels; see [`loop_at_a_time_margins`].
//!
//! Crossings are located on a logarithmic grid (default 200 points per decade, see
//! [`MarginSettings`]) and refined by Brent's root finder on $\ln\omega$ to a relative frequency
//! tolerance of $4\varepsilon$; peaks and troughs are refined by golden-section search. A crossing
//! that touches the threshold without crossing it between two grid points can be missed; the
//! grid density is a setting.
//!
//! # Poles
//!
//! [`PoleSummary`]: eigenvalues, spectral abscissa $\max \operatorname{Re}\lambda$, natural
//! frequencies $|\lambda|$ and the smallest damping ratio $\zeta = -\operatorname{Re}\lambda /
//! |\lambda|$ over **all nonzero** poles (a stable real pole has ζ = 1, an unstable one ζ = −1).
//!
//! # Delays
//!
//! [`pade`] builds the $[N/N]$ Padé approximant of $e^{-s\tau}$ as a state-space block;
//! [`with_input_delay_pade`] inserts one per input channel. [`sampled_loop`] builds the exact
//! zero-order-hold model with an input delay $\tau = d h + \tau'$ (Åström & Wittenmark,
//! *Computer-Controlled Systems*, 3rd ed., §2.3) by state augmentation.
#![allow(non_snake_case)]

mod delay;
mod freqresp;
mod hess;
mod margins;
mod poles;
pub mod robustness;
mod roots;
pub mod vehicle;

pub use delay::{pade, sampled_loop, with_input_delay_pade, PadeLoop, SampledLoop, MAX_PADE_ORDER};
pub use freqresp::{discrete_frequency_response, frequency_response, FrequencyResponse};
pub use margins::{
    discrete_loop_at_a_time_margins, discrete_siso_margins, loop_at_a_time_margins,
    multiloop_disk_margin, return_difference, siso_margins, siso_margins_fn, ChannelMargins,
    Crossing, DiskMargin, MarginSettings, Margins, ReturnDifference,
};
pub use poles::{closed_loop_poles, PoleSummary};

use faer::Mat;

/// A continuous- or discrete-time state-space system $\dot x = A x + B u$, $y = C x + D u$.
#[derive(Debug, Clone)]
pub struct StateSpace {
    /// State matrix (n × n).
    pub a: Mat<f64>,
    /// Input matrix (n × m).
    pub b: Mat<f64>,
    /// Output matrix (p × n).
    pub c: Mat<f64>,
    /// Feedthrough (p × m).
    pub d: Mat<f64>,
}

impl StateSpace {
    /// Build a system, checking dimensions and finiteness.
    pub fn new(a: Mat<f64>, b: Mat<f64>, c: Mat<f64>, d: Mat<f64>) -> Result<Self, AnalysisError> {
        check_abcd(&a, &b, &c, &d)?;
        Ok(Self { a, b, c, d })
    }
    /// Number of states.
    pub fn nstates(&self) -> usize {
        self.a.nrows()
    }
}

/// Errors of the analysis layer.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// A matrix has the wrong shape.
    #[error("dimension mismatch in `{field}`: expected {expected}, found {found}")]
    Dimension {
        /// The offending argument.
        field: &'static str,
        /// Expected shape.
        expected: String,
        /// Actual shape.
        found: String,
    },
    /// A matrix entry is NaN or infinite.
    #[error("non-finite entry {value} in `{field}` at ({row}, {col})")]
    NonFinite {
        /// The offending argument.
        field: &'static str,
        /// Row index.
        row: usize,
        /// Column index.
        col: usize,
        /// The value found.
        value: f64,
    },
    /// A scalar parameter is out of range.
    #[error("invalid `{field}` = {value}: {reason}")]
    InvalidParameter {
        /// The offending argument.
        field: &'static str,
        /// The value found.
        value: f64,
        /// What is expected.
        reason: &'static str,
    },
    /// The evaluation point is a pole of the system (the shifted matrix is exactly singular).
    #[error("frequency {omega} rad/s is a pole of the system (singular pivot {pivot})")]
    SingularAt {
        /// Frequency in rad/s.
        omega: f64,
        /// Index of the zero pivot.
        pivot: usize,
    },
    /// An eigenvalue computation failed to converge.
    #[error("eigenvalue computation did not converge")]
    EigenNoConvergence,
    /// A singular value computation failed to converge.
    #[error("singular value computation did not converge")]
    SvdNoConvergence,
}

pub(crate) fn check_finite(field: &'static str, m: &Mat<f64>) -> Result<(), AnalysisError> {
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            let v = m[(i, j)];
            if !v.is_finite() {
                return Err(AnalysisError::NonFinite {
                    field,
                    row: i,
                    col: j,
                    value: v,
                });
            }
        }
    }
    Ok(())
}

pub(crate) fn check_shape(
    field: &'static str,
    m: &Mat<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), AnalysisError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(AnalysisError::Dimension {
            field,
            expected: format!("{rows}×{cols}"),
            found: format!("{}×{}", m.nrows(), m.ncols()),
        });
    }
    check_finite(field, m)
}

pub(crate) fn check_abcd(
    a: &Mat<f64>,
    b: &Mat<f64>,
    c: &Mat<f64>,
    d: &Mat<f64>,
) -> Result<(), AnalysisError> {
    let n = a.nrows();
    check_shape("A", a, n, n)?;
    check_shape("B", b, n, b.ncols())?;
    check_shape("C", c, c.nrows(), n)?;
    check_shape("D", d, c.nrows(), b.ncols())
}

pub(crate) fn check_abk(a: &Mat<f64>, b: &Mat<f64>, k: &Mat<f64>) -> Result<(), AnalysisError> {
    let n = a.nrows();
    check_shape("A", a, n, n)?;
    check_shape("B", b, n, b.ncols())?;
    check_shape("K", k, b.ncols(), n)
}
