//! Closed-loop poles, spectral abscissa, damping ratios and natural frequencies.
use super::{check_abk, check_shape, AnalysisError};
use faer::{c64, Mat};

/// Summary of the eigenvalues of a (closed-loop) state matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct PoleSummary {
    /// Eigenvalues, sorted by real part, then imaginary part (rad/s).
    pub poles: Vec<c64>,
    /// max Re λ (rad/s); `None` for an empty system.
    pub spectral_abscissa: Option<f64>,
    /// Smallest damping ratio ζ = −Re λ/|λ| over all nonzero poles (real stable poles count as
    /// ζ = 1, real unstable ones as ζ = −1), with the pole where it occurs; `None` when every
    /// pole is zero.
    pub min_damping: Option<(f64, c64)>,
    /// Natural frequency |λ| of each pole, in the order of `poles` (rad/s).
    pub natural_frequencies: Vec<f64>,
}

impl PoleSummary {
    /// Summarise the eigenvalues of a square matrix.
    pub fn of_matrix(a: &Mat<f64>) -> Result<Self, AnalysisError> {
        check_shape("A", a, a.nrows(), a.nrows())?;
        let mut poles = if a.nrows() == 0 {
            Vec::new()
        } else {
            a.eigenvalues()
                .map_err(|_| AnalysisError::EigenNoConvergence)?
        };
        poles.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
        let spectral_abscissa = poles.iter().map(|p| p.re).reduce(f64::max);
        let min_damping = poles
            .iter()
            .filter(|p| p.norm() > 0.0)
            .map(|p| (-p.re / p.norm(), *p))
            .min_by(|x, y| x.0.total_cmp(&y.0));
        let natural_frequencies = poles.iter().map(|p| p.norm()).collect();
        Ok(Self {
            poles,
            spectral_abscissa,
            min_damping,
            natural_frequencies,
        })
    }

    /// Whether every pole lies strictly in the open left half plane.
    pub fn is_stable(&self) -> bool {
        self.poles.iter().all(|p| p.re < 0.0)
    }
}

/// Poles of the state-feedback loop `ẋ = (A − B K) x`.
pub fn closed_loop_poles(
    a: &Mat<f64>,
    b: &Mat<f64>,
    k: &Mat<f64>,
) -> Result<PoleSummary, AnalysisError> {
    check_abk(a, b, k)?;
    let n = a.nrows();
    let m = b.ncols();
    let acl = Mat::from_fn(n, n, |i, j| {
        a[(i, j)] - (0..m).map(|c| b[(i, c)] * k[(c, j)]).sum::<f64>()
    });
    PoleSummary::of_matrix(&acl)
}
