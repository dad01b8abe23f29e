//! Vehicle-level analysis: the test-plant responses of Sasaki's Figs 9–13 and the robustness check
//! of a gain over the running-speed range (`skyhook bode`, `skyhook check`).
//!
//! ## Test-plant excitation as an input
//!
//! A sine of channel e enters the disturbance vector with its rate (vertical: z0 = e, ż0 = ė;
//! rolling: φ0 = e, φ̇0 = ė; lateral: y0 = e). With d0, d1 the two D columns, the substitution
//! x̃ = x − d1 e turns ẋ = A x + d0 e + d1 ė into ẋ̃ = A x̃ + (A d1 + d0) e with output
//! y = C x̃ + C d1 e — an exact state-space model from e, so one frequency-response call gives
//! Sasaki's ratio of carbody displacement to excitation amplitude.
#![allow(non_snake_case)]
use super::closed_loop_poles;
use super::AnalysisError;
use super::{frequency_response, FrequencyResponse};
use super::{
    loop_at_a_time_margins, multiloop_disk_margin, return_difference, ChannelMargins, DiskMargin,
    MarginSettings, ReturnDifference,
};
use crate::linear::StateSpace as Model;
use faer::Mat;
use serde::Serialize;

/// Excitation channels of the rolling-stock test plant (inputs of [`excitation_model`], in order).
pub const CHANNELS: [&str; 3] = ["vertical", "lateral", "rolling"];
/// Carbody displacements (outputs of [`excitation_model`], in order).
pub const OUTPUTS: [&str; 3] = ["carbody.z", "carbody.y", "carbody.roll"];

/// The five responses of Sasaki's Figs 9–13: (figure, output index, channel index, title).
pub const FIGURES: [(u32, usize, usize, &str); 5] = [
    (9, 0, 0, "vertical displacement by vertical excitation"),
    (10, 2, 2, "rolling by rolling excitation"),
    (11, 1, 1, "lateral displacement by lateral excitation"),
    (12, 1, 2, "lateral displacement by rolling excitation"),
    (13, 2, 1, "rolling by lateral excitation"),
];

/// (B_e, C_e, D_e) from the three test-plant channels to the three carbody displacements of the
/// model with state matrix `a` (passive A or closed-loop A − BK) and output rows `c`.
pub fn excitation_model(
    m: &Model,
    a: &Mat<f64>,
    c_rows: &Mat<f64>,
) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let n = a.nrows();
    let idx = |s: &str| m.disturbance(s);
    let cols = [
        (idx("track.z0"), idx("track.z0.rate")),
        (idx("track.y0"), None),
        (idx("track.phi0"), idx("track.phi0.rate")),
    ];
    let mut be = Mat::<f64>::zeros(n, 3);
    let mut de = Mat::<f64>::zeros(c_rows.nrows(), 3);
    for (j, (d0, d1)) in cols.iter().enumerate() {
        if let Some(d0) = d0 {
            for i in 0..n {
                be[(i, j)] += m.d[(i, *d0)];
            }
        }
        if let Some(d1) = d1 {
            for i in 0..n {
                for k in 0..n {
                    be[(i, j)] += a[(i, k)] * m.d[(k, *d1)];
                }
            }
            for o in 0..c_rows.nrows() {
                for k in 0..n {
                    de[(o, j)] += c_rows[(o, k)] * m.d[(k, *d1)];
                }
            }
        }
    }
    (be, c_rows.clone(), de)
}

/// Rows of C selecting the carbody displacements (zero rows for absent coordinates).
pub fn displacement_rows(m: &Model, n: usize) -> Mat<f64> {
    Mat::from_fn(3, n, |o, j| {
        if m.state(OUTPUTS[o]) == Some(j) {
            1.0
        } else {
            0.0
        }
    })
}

/// True when the model has the rolling-stock test plant's inputs (Sasaki's E vector).
pub fn has_track_inputs(m: &Model) -> bool {
    m.disturbances.len() == 5
        && [
            "track.z0",
            "track.z0.rate",
            "track.y0",
            "track.phi0",
            "track.phi0.rate",
        ]
        .iter()
        .all(|s| m.disturbance(s).is_some())
}

fn require_track_inputs(m: &Model) -> Result<(), AnalysisError> {
    if has_track_inputs(m) {
        return Ok(());
    }
    Err(AnalysisError::InvalidParameter {
        field: "model",
        value: f64::NAN,
        reason: "the model has no track inputs [track.z0, track.z0.rate, track.y0, track.phi0, track.phi0.rate] (Sasaki's E vector)",
    })
}

/// Passive and controlled responses from the three channels to the three displacements.
pub fn test_plant_responses(
    m: &Model,
    k: &Mat<f64>,
    omegas: &[f64],
) -> Result<(FrequencyResponse, FrequencyResponse), AnalysisError> {
    require_track_inputs(m)?;
    let n = m.a.nrows();
    let c = displacement_rows(m, n);
    let (bp, cp, dp) = excitation_model(m, &m.a, &c);
    let passive = frequency_response(&m.a, &bp, &cp, &dp, omegas)?;
    let acl = &m.a - &m.b * k;
    let (bc, cc, dc) = excitation_model(m, &acl, &c);
    let controlled = frequency_response(&acl, &bc, &cc, &dc, omegas)?;
    Ok((passive, controlled))
}

/// Peak reduction of one figure: controlled peak / passive peak, with the passive resonance.
#[derive(Debug, Clone, Serialize)]
pub struct Reduction {
    /// Sasaki figure number.
    pub figure: u32,
    /// What it shows.
    pub title: String,
    /// Passive peak ratio and its frequency (rad/s).
    pub passive_peak: (f64, f64),
    /// Controlled peak ratio and its frequency (rad/s).
    pub controlled_peak: (f64, f64),
    /// controlled peak / passive peak.
    pub ratio: f64,
    /// |controlled| / |passive| at the passive resonance frequency (Sasaki's "reduced at each
    /// resonant frequency").
    pub at_resonance: f64,
    /// (passive, controlled) response to a static track offset, from [`static_ratios`].
    pub static_ratio: Option<(f64, f64)>,
}

/// Frequency at which the passive vehicle's static limit is evaluated, rad/s. The passive A is
/// singular (the closed chambers' conserved air masses, which the track neither drives nor sees),
/// so ω = 0 itself is not evaluable; at 10⁻⁴ rad/s the response differs from its limit by
/// O((ω/ω₁)²) ≈ 10⁻⁸ relative, ω₁ ≈ 1 rad/s being the slowest track-driven passive mode.
pub const PASSIVE_STATIC_OMEGA: f64 = 1e-4;

/// The test-plant ratios of the five figures for a static track offset: (passive, controlled)
/// carbody displacement per unit offset. Controlled: exactly at ω = 0 — A − BK is Hurwitz when
/// the design passed its checks, so G(0) = C (−(A − BK))⁻¹ B_e + D_e; an unstable or singular loop
/// is reported as [`AnalysisError::SingularAt`]. Passive: at [`PASSIVE_STATIC_OMEGA`].
///
/// With exact absolute-state feedback the controlled G(0) differs from the passive one whenever
/// K v ≠ 0 for the static shift v of the vehicle on the offset track (the passive static
/// response): the controller then holds a static force against the offset. The paper's
/// drift-removed accelerometer integration avoids this (the absolute displacements it
/// reconstructs decay at DC).
pub fn static_ratios(m: &Model, k: &Mat<f64>) -> Result<Vec<(f64, f64)>, AnalysisError> {
    require_track_inputs(m)?;
    let rows = displacement_rows(m, m.a.nrows());
    let (bp, cp, dp) = excitation_model(m, &m.a, &rows);
    let p = frequency_response(&m.a, &bp, &cp, &dp, &[PASSIVE_STATIC_OMEGA])?;
    let acl = &m.a - &m.b * k;
    let (bc, cc, dc) = excitation_model(m, &acl, &rows);
    let g0 = frequency_response(&acl, &bc, &cc, &dc, &[0.0])?;
    Ok(FIGURES
        .iter()
        .map(|&(_, o, i, _)| (p.value(0, o, i).norm(), g0.value(0, o, i).norm()))
        .collect())
}

/// Reductions at resonance for the five figures over the grid of `passive`/`controlled`.
pub fn reductions(passive: &FrequencyResponse, controlled: &FrequencyResponse) -> Vec<Reduction> {
    let peak = |r: &FrequencyResponse, o: usize, i: usize| {
        let m = r.magnitude(o, i);
        let (k, v) = m
            .iter()
            .enumerate()
            .fold((0, 0.0), |a, (k, &v)| if v > a.1 { (k, v) } else { a });
        (v, r.omega[k])
    };
    FIGURES
        .iter()
        .map(|&(fig, o, i, title)| {
            let p = peak(passive, o, i);
            let c = peak(controlled, o, i);
            let kp = passive.omega.iter().position(|&w| w == p.1).unwrap_or(0);
            let at = controlled.magnitude(o, i)[kp] / p.0;
            Reduction {
                figure: fig,
                title: title.into(),
                passive_peak: p,
                controlled_peak: c,
                ratio: if p.0 > 0.0 { c.0 / p.0 } else { f64::NAN },
                at_resonance: at,
                static_ratio: None,
            }
        })
        .collect()
}

/// Everything `skyhook check` evaluates at one speed.
#[derive(Debug, Clone, Serialize)]
pub struct SpeedResult {
    /// Running speed, m/s.
    pub speed: f64,
    /// Closed-loop spectral abscissa max Re λ(A − BK), 1/s.
    pub spectral_abscissa: f64,
    /// Smallest closed-loop damping ratio over the nonzero poles.
    pub min_damping: f64,
    /// Loop-at-a-time margins at the plant input, per channel (others closed).
    #[serde(skip)]
    pub channels: Vec<ChannelMargins>,
    /// Per channel: gain margins up and down (dB), symmetric phase margin (deg), delay margin (s).
    pub channel_summary: Vec<ChannelSummary>,
    /// Multi-loop disk margin.
    #[serde(skip)]
    pub disk: DiskMargin,
    /// Multi-loop disk gain margin, dB (None: infinite).
    pub disk_margin_db: Option<f64>,
    /// Multi-loop disk phase margin, deg.
    pub disk_phase_deg: f64,
    /// Minimum return difference σ_min(I + L(jω)) and its frequency.
    #[serde(skip)]
    pub return_difference: Option<ReturnDifference>,
    /// σ_min(I + L) value.
    pub min_return_difference: Option<f64>,
    /// Sampled loop with the hardware delay: largest |z| (None when no period is given).
    pub sampled_max_abs_z: Option<f64>,
}

/// One channel's margins in engineering units.
#[derive(Debug, Clone, Serialize)]
pub struct ChannelSummary {
    /// Input name.
    pub channel: String,
    /// Upward gain margin, dB (None: infinite).
    pub gain_up_db: Option<f64>,
    /// Downward gain margin, dB (positive number; None: down to zero gain).
    pub gain_down_db: Option<f64>,
    /// Phase margin, deg: [`symmetric_phase_margin`] (None: no gain crossing).
    pub phase_deg: Option<f64>,
    /// Delay margin, s (None: no gain crossing).
    pub delay_s: Option<f64>,
}

/// Phase margin as the smallest phase change, lag or lead, that brings L(jω_c) to −1 at any unit-gain
/// crossing: 180° − |∠L(jω_c)| (∠L principal), negative when the closed loop is unstable.
///
/// [`super::Margins::phase`] is 180° + ∠L reduced to (−180°, 180°] — the lag needed — which reads
/// a phase-lead loop (∠L > 0 at crossover, e.g. the 1-DOF skyhook loop: +67°) as −113°; the lead
/// of 113° reaches −1 first. Safonov & Athans's LQR guarantee (±60°) is about this symmetric
/// margin.
pub fn symmetric_phase_margin(m: &super::Margins) -> Option<f64> {
    let pm = m
        .phase_crossings
        .iter()
        .map(|c| c.value.abs())
        .reduce(f64::min)?;
    Some(if m.closed_loop_stable == Some(false) {
        -pm
    } else {
        pm
    })
}

/// Evaluate a continuous gain K (and optionally a sampled gain Kd with period h and hardware
/// delay τ) on the model `m` (assembled at the speed of interest).
pub fn evaluate(
    m: &Model,
    k: &Mat<f64>,
    sampled: Option<(&Mat<f64>, f64, f64)>,
    settings: &MarginSettings,
) -> Result<SpeedResult, AnalysisError> {
    let poles = closed_loop_poles(&m.a, &m.b, k)?;
    let channels = loop_at_a_time_margins(&m.a, &m.b, k, settings)?;
    let disk = multiloop_disk_margin(&m.a, &m.b, k, settings)?;
    let rd = return_difference(&m.a, &m.b, k, settings)?;
    let db = |g: f64| 20.0 * g.log10();
    let channel_summary = channels
        .iter()
        .map(|c| ChannelSummary {
            channel: m
                .inputs
                .get(c.channel)
                .map(|s| s.name.clone())
                .unwrap_or_default(),
            gain_up_db: c.margins.gain_up.as_ref().map(|x| db(x.value)),
            gain_down_db: c.margins.gain_down.as_ref().map(|x| -db(x.value)),
            phase_deg: symmetric_phase_margin(&c.margins),
            delay_s: c.margins.delay.as_ref().map(|x| x.value),
        })
        .collect();
    let sampled_max_abs_z = match sampled {
        None => None,
        Some((kd, h, tau)) => {
            let l = super::sampled_loop(&m.a, &m.b, kd, h, tau)?;
            let acl = &l.phi - &l.gamma * &l.k;
            let ev = acl
                .eigenvalues()
                .map_err(|_| AnalysisError::EigenNoConvergence)?;
            Some(ev.iter().map(|z| z.norm()).fold(0.0, f64::max))
        }
    };
    Ok(SpeedResult {
        speed: m.speed.unwrap_or(f64::NAN),
        spectral_abscissa: poles.spectral_abscissa.unwrap_or(f64::NEG_INFINITY),
        min_damping: poles.min_damping.map(|d| d.0).unwrap_or(1.0),
        channels,
        channel_summary,
        disk_margin_db: disk.gain_high.map(db),
        disk_phase_deg: disk.phase_deg,
        disk,
        min_return_difference: rd.as_ref().map(|r| r.value),
        return_difference: rd,
        sampled_max_abs_z,
    })
}
