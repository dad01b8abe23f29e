//! Modes of a state matrix: frequency, damping ratio and dominant coordinate.
use super::statespace::StateSpace;
use faer::Mat;
use serde::Serialize;

/// One eigenvalue (or conjugate pair, listed once with Im ≥ 0) of A.
#[derive(Debug, Clone, Serialize)]
pub struct Mode {
    /// Real part, 1/s.
    pub re: f64,
    /// Imaginary part (≥ 0), rad/s.
    pub im: f64,
    /// Natural frequency |λ|/(2π), Hz.
    pub frequency_hz: f64,
    /// Damping ratio −Re λ/|λ| (1 for a real negative eigenvalue, −1 for a real positive one).
    pub damping_ratio: f64,
    /// Coordinate or state with the largest share of the mode (mass-weighted for mechanical
    /// coordinates: the largest m_i |q_i|²; an actuator state when those dominate).
    pub dominant: String,
    /// Share (0–1) of the dominant coordinate in the mass-weighted norm.
    pub share: f64,
    /// True when the eigenvalue is zero to within 1e-8·‖A‖: an integrating
    /// actuator state (trapped air or oil) rather than a vibration mode.
    pub integrator: bool,
}

/// Eigenvalue problem failed.
#[derive(Debug, thiserror::Error)]
#[error("eigenvalue decomposition did not converge")]
pub struct EigenError;

/// Modes of `ss.a`, sorted by frequency then real part.
pub fn passive_modes(ss: &StateSpace) -> Result<Vec<Mode>, EigenError> {
    modes_of(&ss.a, ss)
}

/// Modes of an arbitrary state matrix `a` with the state layout of `ss` (e.g. a closed loop).
pub fn modes_of(a: &Mat<f64>, ss: &StateSpace) -> Result<Vec<Mode>, EigenError> {
    let evd = a.eigen().map_err(|_| EigenError)?;
    let s = evd.S();
    let u = evd.U();
    let n = a.nrows();
    let nq = ss.second_order.coords.len();
    let norm_a = a.norm_l2().max(f64::MIN_POSITIVE);
    // An eigenvalue within 1e-8·‖A‖ of zero (for the vehicles here a time constant beyond ~10³ s)
    // is the conserved air or oil of a closed actuator, not a vibration mode.
    let zero_tol = 1e-8 * norm_a;
    let mut out = Vec::new();
    for i in 0..n {
        let l = s[i];
        if l.im < 0.0 {
            continue;
        }
        // weights: m_i |λ q_i|² ~ kinetic energy for coordinates; |x_j|² scaled for others
        let mut w = Vec::with_capacity(nq + (n - 2 * nq));
        let mut names = Vec::new();
        for q in 0..nq {
            let v = u[(2 * q, i)];
            w.push(ss.second_order.m[(q, q)] * (v.re * v.re + v.im * v.im));
            names.push(ss.second_order.coords[q].name.clone());
        }
        // actuator states: compare by their share of the eigenvector after normalising each
        // state by the column's largest entry magnitude (units differ, so only dominance counts
        // when mechanical coordinates are negligible)
        let mech: f64 = w.iter().sum();
        let mut best = (0usize, -1.0f64);
        for (k, wk) in w.iter().enumerate() {
            if *wk > best.1 {
                best = (k, *wk);
            }
        }
        let mut dominant = names.get(best.0).cloned().unwrap_or_default();
        let mut share = if mech > 0.0 { best.1 / mech } else { 0.0 };
        let mech_mag: f64 = (0..2 * nq).map(|j| u[(j, i)].norm()).fold(0.0, f64::max);
        let other = (2 * nq..n)
            .map(|j| (j, u[(j, i)].norm()))
            .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        let mag = l.norm();
        if other.1 > 0.0 && (mech == 0.0 || mech_mag < 1e-6 * other.1 || mag <= zero_tol) {
            dominant = ss.states[other.0].name.clone();
            share = 1.0;
        }
        out.push(Mode {
            re: l.re,
            im: l.im,
            frequency_hz: mag / (2.0 * std::f64::consts::PI),
            damping_ratio: if mag > zero_tol { -l.re / mag } else { 0.0 },
            dominant,
            share,
            integrator: mag <= zero_tol,
        });
    }
    out.sort_by(|a, b| {
        a.frequency_hz
            .partial_cmp(&b.frequency_hz)
            .unwrap_or(std::cmp::Ordering::Equal)
            .then(a.re.partial_cmp(&b.re).unwrap_or(std::cmp::Ordering::Equal))
    });
    Ok(out)
}
