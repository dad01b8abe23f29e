//! Gain, phase, delay and disk margins; return difference. Definitions in the module docs of
//! [`crate::analysis`].
use super::freqresp::{Domain, Evaluator};
use super::hess::HessSystem;
use super::roots::{brent_zero, golden_max};
use super::{check_abk, AnalysisError, StateSpace};
use faer::{c64, Mat};
use rayon::prelude::*;

/// A margin value together with the frequency (rad/s) where it occurs.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Crossing {
    /// The margin (unit documented on the field that holds it).
    pub value: f64,
    /// Frequency in rad/s.
    pub omega: f64,
}

/// Knobs of the crossing search.
#[derive(Debug, Clone, PartialEq)]
pub struct MarginSettings {
    /// Density of the logarithmic search grid, points per decade. Default 200.
    pub points_per_decade: usize,
    /// Lower end of the band in rad/s. Default `None`: 10⁻³ × the smallest nonzero open- or
    /// closed-loop pole magnitude.
    pub omega_min: Option<f64>,
    /// Upper end of the band in rad/s. Default `None`: 10³ × the largest open- or closed-loop
    /// pole magnitude (for sampled loops always the Nyquist frequency π/h).
    pub omega_max: Option<f64>,
}

impl Default for MarginSettings {
    fn default() -> Self {
        Self {
            points_per_decade: 200,
            omega_min: None,
            omega_max: None,
        }
    }
}

/// Classical margins of a scalar loop `L` under negative feedback.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Margins {
    /// Smallest upward gain factor (> 1, ratio) at a −180° crossing; `None` when there is none.
    pub gain_up: Option<Crossing>,
    /// Largest downward gain factor (< 1, ratio) at a −180° crossing; `None` when there is none.
    pub gain_down: Option<Crossing>,
    /// Worst (smallest) phase margin in degrees, in (−180°, 180°], over all unit-gain crossings.
    pub phase: Option<Crossing>,
    /// Delay margin in seconds (smallest over the gain crossings, see module docs).
    pub delay: Option<Crossing>,
    /// Every −180° crossing: value = gain factor 1/|L| (ratio).
    pub gain_crossings: Vec<Crossing>,
    /// Every unit-gain crossing: value = phase margin in degrees.
    pub phase_crossings: Vec<Crossing>,
    /// Sample time (s) for a sampled-data loop, `None` for continuous time.
    pub sample_time: Option<f64>,
    /// Whether the nominal closed loop is stable; `None` when unknown (closure input).
    pub closed_loop_stable: Option<bool>,
}

impl Margins {
    /// Delay margin in sample periods (sampled-data loops only).
    pub fn delay_samples(&self) -> Option<f64> {
        Some(self.delay?.value / self.sample_time?)
    }
}

/// Disk margin (balanced, skew σ = 0).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DiskMargin {
    /// Disk size α = 1/peak; `None` when the peak is zero (unbounded margin). Zero when the
    /// nominal closed loop is unstable.
    pub alpha: Option<f64>,
    /// The peak of μ(S − I/2) (or of its upper bound, see `exact`) over frequency.
    pub peak: f64,
    /// Frequency of the peak, rad/s.
    pub omega: f64,
    /// Lower end of the tolerated gain range, (1 − α/2)/(1 + α/2), clipped at 0 (ratio).
    pub gain_low: f64,
    /// Upper end of the tolerated gain range, (1 + α/2)/(1 − α/2); `None` (unbounded) for α ≥ 2.
    pub gain_high: Option<f64>,
    /// Tolerated phase variation ±2·atan(α/2), degrees.
    pub phase_deg: f64,
    /// `true` when the peak is the exact μ (one channel); `false` when it is an upper bound on μ,
    /// so that `alpha` is a guaranteed lower bound on the true multi-loop disk margin.
    pub exact: bool,
    /// Whether the nominal closed loop is stable.
    pub closed_loop_stable: bool,
}

impl DiskMargin {
    fn from_peak(peak: f64, omega: f64, exact: bool, stable: bool) -> Self {
        let alpha = if !stable {
            Some(0.0)
        } else if peak > 0.0 {
            Some(1.0 / peak)
        } else {
            None
        };
        let (gain_low, gain_high, phase_deg) = match alpha {
            Some(a) => (
                ((1.0 - a / 2.0) / (1.0 + a / 2.0)).max(0.0),
                if a < 2.0 {
                    Some((1.0 + a / 2.0) / (1.0 - a / 2.0))
                } else {
                    None
                },
                (2.0 * (a / 2.0).atan()).to_degrees(),
            ),
            None => (0.0, None, 180.0),
        };
        Self {
            alpha,
            peak,
            omega,
            gain_low,
            gain_high,
            phase_deg,
            exact,
            closed_loop_stable: stable,
        }
    }
}

/// Margins of one channel of a state-feedback loop, broken at the plant input with all other
/// loops closed.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ChannelMargins {
    /// Input channel index.
    pub channel: usize,
    /// Classical margins of L_i.
    pub margins: Margins,
    /// Single-loop disk margin of L_i (exact).
    pub disk: DiskMargin,
}

/// Minimum return difference min_ω σ_min(I + L(jω)).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ReturnDifference {
    /// The minimum singular value (ratio).
    pub value: f64,
    /// Where it occurs, rad/s.
    pub omega: f64,
}

// ---------------------------------------------------------------------------------------------
// Core search.

type LoopFn<'a> = dyn Fn(f64) -> Option<c64> + Sync + 'a;

fn log_grid(lo: f64, hi: f64, ppd: usize) -> Vec<f64> {
    let decades = (hi / lo).log10().max(0.0);
    let n = ((decades * ppd.max(2) as f64).ceil() as usize).max(2) + 1;
    let (tl, th) = (lo.ln(), hi.ln());
    (0..n)
        .map(|k| (tl + (th - tl) * k as f64 / (n - 1) as f64).exp())
        .collect()
}

/// Relative residual below which a refined point is accepted as a genuine crossing (and not a
/// sign change through a pole on the imaginary axis, where the residual is O(|L|)). A genuine
/// root refined to 4ε in ln ω has residual ≈ |dL/d ln ω|·4ε, many orders below this.
const ACCEPT: f64 = 1e-6;

fn wrap_pm(arg_deg: f64) -> f64 {
    let pm = 180.0 + arg_deg;
    if pm > 180.0 {
        pm - 360.0
    } else {
        pm
    }
}

pub(crate) fn scalar_margins(
    f: &LoopFn<'_>,
    lo: f64,
    hi: f64,
    ppd: usize,
    real_points: &[(f64, c64)],
) -> Margins {
    let grid = log_grid(lo, hi, ppd);
    let vals: Vec<Option<c64>> = grid
        .par_iter()
        .map(|&w| f(w).filter(|v| v.is_finite()))
        .collect();
    let mut gain_crossings: Vec<Crossing> = Vec::new();
    let mut phase_crossings: Vec<Crossing> = Vec::new();
    let im_t = |t: f64| f(t.exp()).map_or(f64::NAN, |v| v.im);
    let lm_t = |t: f64| f(t.exp()).map_or(f64::NAN, |v| v.norm().ln());
    for k in 0..grid.len() - 1 {
        let (Some(va), Some(vb)) = (vals[k], vals[k + 1]) else {
            continue;
        };
        let (ta, tb) = (grid[k].ln(), grid[k + 1].ln());
        if (va.im > 0.0) != (vb.im > 0.0) {
            if let Some(t) = brent_zero(&im_t, ta, tb, va.im, vb.im, 4.0 * f64::EPSILON) {
                let w = t.exp();
                if let Some(v) = f(w).filter(|v| v.is_finite()) {
                    if v.re < 0.0 && v.im.abs() <= ACCEPT * v.norm() {
                        gain_crossings.push(Crossing {
                            value: 1.0 / v.norm(),
                            omega: w,
                        });
                    }
                }
            }
        }
        let (la, lb) = (va.norm().ln(), vb.norm().ln());
        if la.is_finite() && lb.is_finite() && (la > 0.0) != (lb > 0.0) {
            if let Some(t) = brent_zero(&lm_t, ta, tb, la, lb, 4.0 * f64::EPSILON) {
                let w = t.exp();
                if let Some(v) = f(w).filter(|v| v.is_finite()) {
                    if v.norm().ln().abs() <= ACCEPT {
                        phase_crossings.push(Crossing {
                            value: wrap_pm(v.arg().to_degrees()),
                            omega: w,
                        });
                    }
                }
            }
        }
    }
    for &(w, v) in real_points {
        if v.is_finite() && v.re < 0.0 {
            let dup = gain_crossings
                .iter()
                .any(|c| (c.omega - w).abs() <= 1e-9 * w.max(1e-300));
            if !dup {
                gain_crossings.push(Crossing {
                    value: 1.0 / v.re.abs(),
                    omega: w,
                });
            }
        }
    }
    gain_crossings.sort_by(|a, b| a.omega.total_cmp(&b.omega));
    phase_crossings.sort_by(|a, b| a.omega.total_cmp(&b.omega));
    let gain_up = gain_crossings
        .iter()
        .filter(|c| c.value >= 1.0)
        .min_by(|a, b| a.value.total_cmp(&b.value))
        .copied();
    let gain_down = gain_crossings
        .iter()
        .filter(|c| c.value < 1.0)
        .max_by(|a, b| a.value.total_cmp(&b.value))
        .copied();
    let phase = phase_crossings
        .iter()
        .min_by(|a, b| a.value.total_cmp(&b.value))
        .copied();
    let delay = phase_crossings
        .iter()
        .filter(|c| c.omega > 0.0)
        .map(|c| {
            let pm = if c.value < 0.0 {
                c.value + 360.0
            } else {
                c.value
            };
            Crossing {
                value: pm.to_radians() / c.omega,
                omega: c.omega,
            }
        })
        .min_by(|a, b| a.value.total_cmp(&b.value));
    Margins {
        gain_up,
        gain_down,
        phase,
        delay,
        gain_crossings,
        phase_crossings,
        sample_time: None,
        closed_loop_stable: None,
    }
}

/// Supremum of `g` over the band: grid, then golden-section refinement around the five largest
/// local maxima. Extra exact points (e.g. ω = 0) are included as candidates, and so is
/// `at_infinity`, the known limit as ω → ∞ (reported at the upper band edge `hi`).
fn sup_over_band(
    g: &(dyn Fn(f64) -> Option<f64> + Sync),
    lo: f64,
    hi: f64,
    ppd: usize,
    extra: &[f64],
    at_infinity: Option<f64>,
) -> Option<(f64, f64)> {
    let grid = log_grid(lo, hi, ppd);
    let vals: Vec<f64> = grid
        .par_iter()
        .map(|&w| g(w).filter(|v| v.is_finite()).unwrap_or(f64::NAN))
        .collect();
    let mut peaks: Vec<usize> = (0..grid.len())
        .filter(|&k| {
            let v = vals[k];
            v.is_finite()
                && (k == 0 || vals[k - 1].partial_cmp(&v) != Some(std::cmp::Ordering::Greater))
                && (k + 1 == grid.len()
                    || vals[k + 1].partial_cmp(&v) != Some(std::cmp::Ordering::Greater))
        })
        .collect();
    peaks.sort_by(|&a, &b| vals[b].total_cmp(&vals[a]));
    peaks.truncate(5);
    let mut best: Option<(f64, f64)> = None;
    let mut consider = |w: f64, v: f64| {
        if v.is_finite() && best.is_none_or(|(_, bv)| v > bv) {
            best = Some((w, v));
        }
    };
    for &k in &peaks {
        consider(grid[k], vals[k]);
        let ta = grid[k.saturating_sub(1)].ln();
        let tb = grid[(k + 1).min(grid.len() - 1)].ln();
        if tb > ta {
            let h = |t: f64| {
                g(t.exp())
                    .filter(|v| v.is_finite())
                    .unwrap_or(f64::NEG_INFINITY)
            };
            let (t, v) = golden_max(&h, ta, tb);
            consider(t.exp(), v);
        }
    }
    for &w in extra {
        if let Some(v) = g(w) {
            consider(w, v);
        }
    }
    if let Some(v) = at_infinity {
        consider(hi, v);
    }
    best
}

// ---------------------------------------------------------------------------------------------
// Bands and stability from eigenvalues.

fn eigenvalues(a: &Mat<f64>) -> Result<Vec<c64>, AnalysisError> {
    if a.nrows() == 0 {
        return Ok(Vec::new());
    }
    a.eigenvalues()
        .map_err(|_| AnalysisError::EigenNoConvergence)
}

/// Continuous-time band from pole magnitudes (|λ| for continuous, |ln λ|/h for discrete).
fn band(mags: &[f64], settings: &MarginSettings, nyquist: Option<f64>) -> (f64, f64) {
    let nz: Vec<f64> = mags
        .iter()
        .copied()
        .filter(|&x| x > 0.0 && x.is_finite())
        .collect();
    let min = nz.iter().copied().fold(f64::INFINITY, f64::min);
    let max = nz.iter().copied().fold(0.0, f64::max);
    let (lo0, hi0) = if nz.is_empty() {
        (1e-3, 1e3)
    } else {
        (1e-3 * min, 1e3 * max)
    };
    let hi = settings.omega_max.or(nyquist).unwrap_or(hi0);
    let mut lo = settings.omega_min.unwrap_or(lo0);
    if settings.omega_min.is_none() && lo >= hi {
        lo = hi * 1e-4;
    }
    (lo, hi)
}

fn check_band(lo: f64, hi: f64) -> Result<(), AnalysisError> {
    if !(lo.is_finite() && lo > 0.0) {
        return Err(AnalysisError::InvalidParameter {
            field: "omega_min",
            value: lo,
            reason: "must be finite and positive (rad/s)",
        });
    }
    if !(hi.is_finite() && hi > lo) {
        return Err(AnalysisError::InvalidParameter {
            field: "omega_max",
            value: hi,
            reason: "must be finite and above omega_min (rad/s)",
        });
    }
    Ok(())
}

fn mags(eigs: &[c64], domain: Domain) -> Vec<f64> {
    match domain {
        Domain::Continuous => eigs.iter().map(|l| l.norm()).collect(),
        Domain::Discrete { h } => eigs.iter().map(|l| l.ln().norm() / h).collect(),
    }
}

fn stable(eigs: &[c64], domain: Domain) -> bool {
    match domain {
        Domain::Continuous => eigs.iter().all(|l| l.re < 0.0),
        Domain::Discrete { .. } => eigs.iter().all(|l| l.norm() < 1.0),
    }
}

fn nyquist(domain: Domain) -> Option<f64> {
    match domain {
        Domain::Continuous => None,
        Domain::Discrete { h } => Some(std::f64::consts::PI / h),
    }
}

fn real_points(ev: &Evaluator, out: usize, inp: usize, hi: f64) -> Vec<(f64, c64)> {
    let mut pts = Vec::new();
    if let Some(v) = ev.entry(0.0, out, inp) {
        pts.push((0.0, c64::new(v.re, 0.0)));
    }
    if let Domain::Discrete { h } = ev.domain {
        let wn = std::f64::consts::PI / h;
        if hi >= wn * (1.0 - 1e-12) {
            if let Some(v) = ev.sys.eval_entry(c64::new(-1.0, 0.0), out, inp) {
                pts.push((wn, c64::new(v.re, 0.0)));
            }
        }
    }
    pts
}

// ---------------------------------------------------------------------------------------------
// SISO entry points.

fn siso_impl(
    ss: &StateSpace,
    domain: Domain,
    settings: &MarginSettings,
) -> Result<Margins, AnalysisError> {
    super::check_abcd(&ss.a, &ss.b, &ss.c, &ss.d)?;
    if ss.b.ncols() != 1 || ss.c.nrows() != 1 {
        return Err(AnalysisError::Dimension {
            field: "L",
            expected: "a scalar loop (1 input, 1 output)".into(),
            found: format!("{} outputs × {} inputs", ss.c.nrows(), ss.b.ncols()),
        });
    }
    let n = ss.nstates();
    let ol = eigenvalues(&ss.a)?;
    let den = 1.0 + ss.d[(0, 0)];
    let cl = if den != 0.0 {
        let acl = Mat::from_fn(n, n, |i, j| {
            ss.a[(i, j)] - ss.b[(i, 0)] * ss.c[(0, j)] / den
        });
        Some(eigenvalues(&acl)?)
    } else {
        None
    };
    let mut all = mags(&ol, domain);
    if let Some(cl) = &cl {
        all.extend(mags(cl, domain));
    }
    let (lo, hi) = band(&all, settings, nyquist(domain));
    check_band(lo, hi)?;
    let ev = Evaluator {
        sys: HessSystem::new(&ss.a, &ss.b, &ss.c, &ss.d),
        domain,
    };
    let f = |w: f64| ev.entry(w, 0, 0);
    let mut m = scalar_margins(
        &f,
        lo,
        hi,
        settings.points_per_decade,
        &real_points(&ev, 0, 0, hi),
    );
    m.closed_loop_stable = Some(cl.is_some_and(|cl| stable(&cl, domain)));
    if let Domain::Discrete { h } = domain {
        m.sample_time = Some(h);
    }
    Ok(m)
}

/// Margins of a continuous-time scalar loop given as a state space (1 input, 1 output), under
/// negative unity feedback. The band is chosen from the open- and closed-loop poles unless set.
pub fn siso_margins(l: &StateSpace, settings: &MarginSettings) -> Result<Margins, AnalysisError> {
    siso_impl(l, Domain::Continuous, settings)
}

/// Margins of a sampled-data scalar loop `L(z) = C (zI − Φ)⁻¹ Γ + D` with sample time `h` (s),
/// searched on (0, π/h]; the crossings at ω = 0 (z = 1) and at the Nyquist frequency (z = −1),
/// where L is real, are included. The delay margin is in seconds; see
/// [`Margins::delay_samples`].
pub fn discrete_siso_margins(
    l: &StateSpace,
    h: f64,
    settings: &MarginSettings,
) -> Result<Margins, AnalysisError> {
    check_h(h)?;
    siso_impl(l, Domain::Discrete { h }, settings)
}

/// Margins of a scalar loop given as a closure ω ↦ L(jω), searched on `[omega_min, omega_max]`
/// (rad/s) from `settings` (both required here). Non-finite values are skipped.
pub fn siso_margins_fn(
    l: &(dyn Fn(f64) -> c64 + Sync),
    settings: &MarginSettings,
) -> Result<Margins, AnalysisError> {
    let lo = settings.omega_min.unwrap_or(f64::NAN);
    let hi = settings.omega_max.unwrap_or(f64::NAN);
    check_band(lo, hi)?;
    let f = |w: f64| Some(l(w));
    Ok(scalar_margins(&f, lo, hi, settings.points_per_decade, &[]))
}

fn check_h(h: f64) -> Result<(), AnalysisError> {
    if !(h.is_finite() && h > 0.0) {
        return Err(AnalysisError::InvalidParameter {
            field: "h",
            value: h,
            reason: "sample time must be finite and positive (s)",
        });
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// State feedback (MIMO) entry points.

fn a_minus_bk(a: &Mat<f64>, b: &Mat<f64>, k: &Mat<f64>) -> Mat<f64> {
    let n = a.nrows();
    let m = b.ncols();
    Mat::from_fn(n, n, |i, j| {
        a[(i, j)] - (0..m).map(|c| b[(i, c)] * k[(c, j)]).sum::<f64>()
    })
}

fn lat_impl(
    a: &Mat<f64>,
    b: &Mat<f64>,
    k: &Mat<f64>,
    domain: Domain,
    settings: &MarginSettings,
) -> Result<Vec<ChannelMargins>, AnalysisError> {
    check_abk(a, b, k)?;
    let n = a.nrows();
    let m = b.ncols();
    let acl = a_minus_bk(a, b, k);
    let ol = eigenvalues(a)?;
    let cl = eigenvalues(&acl)?;
    let is_stable = stable(&cl, domain);
    let mut out = Vec::with_capacity(m);
    for i in 0..m {
        // A_i = A − B K + b_i K_i: every loop closed except channel i.
        let ai = Mat::from_fn(n, n, |r, c| acl[(r, c)] + b[(r, i)] * k[(i, c)]);
        let bi = Mat::from_fn(n, 1, |r, _| b[(r, i)]);
        let ki = Mat::from_fn(1, n, |_, c| k[(i, c)]);
        let oli = eigenvalues(&ai)?;
        let mut all = mags(&ol, domain);
        all.extend(mags(&cl, domain));
        all.extend(mags(&oli, domain));
        let (lo, hi) = band(&all, settings, nyquist(domain));
        check_band(lo, hi)?;
        let ev = Evaluator {
            sys: HessSystem::new(&ai, &bi, &ki, &Mat::zeros(1, 1)),
            domain,
        };
        let f = |w: f64| ev.entry(w, 0, 0);
        let rp = real_points(&ev, 0, 0, hi);
        let mut margins = scalar_margins(&f, lo, hi, settings.points_per_decade, &rp);
        margins.closed_loop_stable = Some(is_stable);
        if let Domain::Discrete { h } = domain {
            margins.sample_time = Some(h);
        }
        let g = |w: f64| f(w).map(|l| (c64::new(1.0, 0.0) / (l + 1.0) - 0.5).norm());
        let extra: Vec<f64> = rp.iter().map(|p| p.0).collect();
        // Continuous loops are strictly proper: S(∞) = 1, |S − ½| → ½. On the unit circle the
        // band ends at the Nyquist frequency, which is on the grid.
        let infinity_limit = matches!(domain, Domain::Continuous).then_some(0.5);
        let (w, peak) = sup_over_band(
            &g,
            lo,
            hi,
            settings.points_per_decade,
            &extra,
            infinity_limit,
        )
        .unwrap_or((0.0, 0.0));
        let disk = DiskMargin::from_peak(peak, w, true, is_stable);
        out.push(ChannelMargins {
            channel: i,
            margins,
            disk,
        });
    }
    Ok(out)
}

/// Loop-at-a-time margins of the continuous state-feedback loop `u = −K x` on `ẋ = A x + B u`:
/// for each input channel i the loop is broken at the plant input with the other loops closed,
/// `L_i(s) = K_i (sI − A + B_ī K_ī)⁻¹ b_i`. Returns one entry per channel (classical margins
/// and exact single-loop disk margin).
pub fn loop_at_a_time_margins(
    a: &Mat<f64>,
    b: &Mat<f64>,
    k: &Mat<f64>,
    settings: &MarginSettings,
) -> Result<Vec<ChannelMargins>, AnalysisError> {
    lat_impl(a, b, k, Domain::Continuous, settings)
}

/// Loop-at-a-time margins of a sampled-data loop `u[k] = −K ξ[k]`, `ξ[k+1] = Φ ξ[k] + Γ u[k]`
/// (e.g. from [`crate::analysis::sampled_loop`]), sample time `h` in s, on (0, π/h].
pub fn discrete_loop_at_a_time_margins(
    phi: &Mat<f64>,
    gamma: &Mat<f64>,
    k: &Mat<f64>,
    h: f64,
    settings: &MarginSettings,
) -> Result<Vec<ChannelMargins>, AnalysisError> {
    check_h(h)?;
    lat_impl(phi, gamma, k, Domain::Discrete { h }, settings)
}

/// Solve (small, dense, complex) `X = M⁻¹` by Gauss–Jordan with partial pivoting; `None` when
/// singular.
fn inverse(mut a: Vec<c64>, m: usize) -> Option<Vec<c64>> {
    let mut inv: Vec<c64> = (0..m * m)
        .map(|k| c64::new(if k / m == k % m { 1.0 } else { 0.0 }, 0.0))
        .collect();
    for col in 0..m {
        let piv =
            (col..m).max_by(|&x, &y| a[x * m + col].norm().total_cmp(&a[y * m + col].norm()))?;
        if a[piv * m + col].norm() == 0.0 || !a[piv * m + col].is_finite() {
            return None;
        }
        for j in 0..m {
            a.swap(col * m + j, piv * m + j);
            inv.swap(col * m + j, piv * m + j);
        }
        let d = a[col * m + col].inv();
        for j in 0..m {
            a[col * m + j] *= d;
            inv[col * m + j] *= d;
        }
        for r in 0..m {
            if r != col {
                let f = a[r * m + col];
                if f.norm() != 0.0 {
                    for j in 0..m {
                        let (ac, ic) = (a[col * m + j], inv[col * m + j]);
                        a[r * m + j] -= f * ac;
                        inv[r * m + j] -= f * ic;
                    }
                }
            }
        }
    }
    Some(inv)
}

fn singular_values(v: &[c64], m: usize) -> Option<Vec<f64>> {
    Mat::<c64>::from_fn(m, m, |i, j| v[i * m + j])
        .singular_values()
        .ok()
}

/// Upper bound on μ over diagonal complex perturbations:
/// `min(σ̄(M), σ̄(D M D⁻¹))` with `D` from Osborne's iteration (balances off-diagonal row and
/// column norms, which minimises ‖D M D⁻¹‖_F). Any positive diagonal `D` gives a valid bound.
/// Limitation: a channel whose off-diagonal row or column is zero is left unscaled (the optimal
/// D would be unbounded there), so for (block-)triangular M the bound can stay at σ̄(M).
pub(crate) fn mu_upper_bound(mat: &[c64], m: usize) -> Option<f64> {
    let s0 = singular_values(mat, m)?.first().copied()?;
    if m == 1 {
        return Some(s0);
    }
    let mut s = mat.to_vec();
    for _ in 0..50 {
        let mut changed = false;
        for i in 0..m {
            let r: f64 = (0..m)
                .filter(|&j| j != i)
                .map(|j| s[i * m + j].norm_sqr())
                .sum::<f64>()
                .sqrt();
            let c: f64 = (0..m)
                .filter(|&j| j != i)
                .map(|j| s[j * m + i].norm_sqr())
                .sum::<f64>()
                .sqrt();
            if r > 0.0 && c > 0.0 {
                let f = (c / r).sqrt();
                if (f - 1.0).abs() > 1e-3 {
                    changed = true;
                }
                for j in 0..m {
                    s[i * m + j] *= f;
                    s[j * m + i] /= f;
                }
            }
        }
        if !changed {
            break;
        }
    }
    let s1 = singular_values(&s, m)?.first().copied()?;
    Some(s0.min(s1))
}

fn mimo_setup(
    a: &Mat<f64>,
    b: &Mat<f64>,
    k: &Mat<f64>,
    settings: &MarginSettings,
) -> Result<(Evaluator, f64, f64, bool), AnalysisError> {
    check_abk(a, b, k)?;
    let cl = eigenvalues(&a_minus_bk(a, b, k))?;
    let ol = eigenvalues(a)?;
    let mut all = mags(&ol, Domain::Continuous);
    all.extend(mags(&cl, Domain::Continuous));
    let (lo, hi) = band(&all, settings, None);
    check_band(lo, hi)?;
    let m = b.ncols();
    let ev = Evaluator {
        sys: HessSystem::new(a, b, k, &Mat::zeros(m, m)),
        domain: Domain::Continuous,
    };
    Ok((ev, lo, hi, stable(&cl, Domain::Continuous)))
}

/// Multi-loop (simultaneous, all channels) balanced disk margin of the continuous loop
/// `L(s) = K (sI − A)⁻¹ B` broken at the plant input: `α = 1 / sup_ω μ̄(S − I/2)` with μ̄ the
/// D-scaled upper bound of [`DiskMargin::exact`]'s documentation — a guaranteed lower bound on
/// the disk margin (exact for one channel). A peak approached only as ω → ∞ (S → I) is reported
/// at the upper band edge.
pub fn multiloop_disk_margin(
    a: &Mat<f64>,
    b: &Mat<f64>,
    k: &Mat<f64>,
    settings: &MarginSettings,
) -> Result<DiskMargin, AnalysisError> {
    let (ev, lo, hi, is_stable) = mimo_setup(a, b, k, settings)?;
    let m = b.ncols();
    let g = |w: f64| {
        let l = ev.sys.eval(ev.domain.point(w))?;
        let ipl: Vec<c64> = (0..m * m)
            .map(|q| l[q] + if q / m == q % m { 1.0 } else { 0.0 })
            .collect();
        let mut s = inverse(ipl, m)?;
        for i in 0..m {
            s[i * m + i] -= 0.5;
        }
        mu_upper_bound(&s, m)
    };
    // Strictly proper loop: S(∞) = I, μ(I/2) = ½ (approached as ω → ∞).
    let (w, peak) = sup_over_band(&g, lo, hi, settings.points_per_decade, &[0.0], Some(0.5))
        .unwrap_or((0.0, 0.0));
    Ok(DiskMargin::from_peak(peak, w, m == 1, is_stable))
}

/// Minimum return difference `min_ω σ_min(I + L(jω))`, `L(s) = K (sI − A)⁻¹ B`, with its
/// frequency (grid minimum refined by golden-section search). `None` only if no frequency of the
/// band could be evaluated.
pub fn return_difference(
    a: &Mat<f64>,
    b: &Mat<f64>,
    k: &Mat<f64>,
    settings: &MarginSettings,
) -> Result<Option<ReturnDifference>, AnalysisError> {
    let (ev, lo, hi, _) = mimo_setup(a, b, k, settings)?;
    let m = b.ncols();
    let g = |w: f64| {
        let mut l = ev.sys.eval(ev.domain.point(w))?;
        for i in 0..m {
            l[i * m + i] += 1.0;
        }
        singular_values(&l, m)?.last().map(|s| -s)
    };
    // Strictly proper loop: σ_min(I + L(∞)) = 1.
    Ok(
        sup_over_band(&g, lo, hi, settings.points_per_decade, &[0.0], Some(-1.0)).map(|(w, v)| {
            ReturnDifference {
                value: -v,
                omega: w,
            }
        }),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn d_scaling_recovers_mu_of_a_badly_scaled_2x2() {
        // M = [[0, 100], [0.01, 0]]: σ̄(M) = 100, but μ over diagonal Δ is ρ(M) = 1 (for 2×2
        // the D-scaled bound is exact); Osborne's scaling balances M to [[0, 1], [1, 0]].
        let z = c64::new(0.0, 0.0);
        let m = [z, c64::new(100.0, 0.0), c64::new(0.01, 0.0), z];
        let mu = mu_upper_bound(&m, 2).unwrap();
        let tol = 16.0 * f64::EPSILON;
        assert!((mu - 1.0).abs() <= tol, "μ̄ = {mu}, expected 1, tol {tol:e}");
    }

    #[test]
    fn mu_bound_lies_between_spectral_radius_and_largest_singular_value() {
        // Deterministic pseudo-random complex 4×4 matrices.
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for _ in 0..20 {
            let m: Vec<c64> = (0..16).map(|_| c64::new(rnd(), rnd())).collect();
            let mu = mu_upper_bound(&m, 4).unwrap();
            let smax = singular_values(&m, 4).unwrap()[0];
            let rho = Mat::<c64>::from_fn(4, 4, |i, j| m[i * 4 + j])
                .eigenvalues()
                .unwrap()
                .iter()
                .map(|l| l.norm())
                .fold(0.0, f64::max);
            let tol = 64.0 * f64::EPSILON * smax;
            assert!(mu <= smax + tol, "μ̄ = {mu} > σ̄ = {smax}");
            assert!(
                mu >= rho - tol,
                "μ̄ = {mu} < ρ = {rho}: not an upper bound on μ"
            );
        }
    }

    #[test]
    fn small_inverse_is_an_inverse() {
        let a = vec![
            c64::new(2.0, 1.0),
            c64::new(0.5, 0.0),
            c64::new(-1.0, 3.0),
            c64::new(0.0, -1.0),
        ];
        let inv = inverse(a.clone(), 2).unwrap();
        for i in 0..2 {
            for j in 0..2 {
                let s: c64 = (0..2).map(|k| a[i * 2 + k] * inv[k * 2 + j]).sum();
                let want = if i == j { 1.0 } else { 0.0 };
                assert!(
                    (s - want).norm() <= 16.0 * f64::EPSILON,
                    "(A A⁻¹)[{i},{j}] = {s}"
                );
            }
        }
        assert!(inverse(vec![c64::new(0.0, 0.0); 4], 2).is_none());
    }
}
