//! Fit of the 9-sine family ([`NineSineFamily`]) to the passive row of Table 4.1.
//!
//! Primary targets (thesis Table 4.1 and Sec 4.2, passive case): rms carbody acceleration
//! 0.070 g and rms stroke 0.64 in. Both are steady-state properties of a linear system driven by a
//! sum of sines, rms² = Σ |H(jωᵢ)|² Aᵢ²/2, independent of the phases; with f₀ fixed, the stroke
//! target fixes A₀ for each p and the acceleration target then fixes p (solved by bisection).
//! Secondary targets: the peaks 0.170 g and 1.430 in (Sec 4.2) depend on the phases; the seed is
//! chosen among `0..seeds` to minimise the sum of squared relative peak errors of a simulated
//! passive run with the case's own settings. Nothing else is fitted: every other row of Tables 4.1
//! and 5.1 is a prediction.
use super::disturbance::NineSineFamily;
use super::engine::{simulate, Body, Controller, Plant, SimError, SimSettings};
use super::linear::{ideal_active_response, norm2};
use crate::metrics;
use crate::physics::gas::{units, G0};

/// Table 4.1 passive rms acceleration, g.
pub const TARGET_RMS_ACCEL_G: f64 = 0.070;
/// Table 4.1 passive rms stroke, in.
pub const TARGET_RMS_STROKE_IN: f64 = 0.64;
/// Sec 4.2 passive peak acceleration, g.
pub const TARGET_PEAK_ACCEL_G: f64 = 0.170;
/// Sec 4.2 passive peak stroke, in.
pub const TARGET_PEAK_STROKE_IN: f64 = 1.430;

/// Steady-state rms (acceleration m/s², stroke m) of the ideal-active/passive linear model under
/// a family's sines.
pub fn steady_rms(body: &Body, k1: f64, k2: f64, fam: &NineSineFamily) -> (f64, f64) {
    let d = fam.build();
    let (mut a2, mut s2) = (0.0, 0.0);
    for i in 0..9 {
        let (ha, hs) =
            ideal_active_response(body.mass, body.stiffness, body.damping, k1, k2, d.omega[i]);
        let amp2 = d.amplitude[i] * d.amplitude[i] / 2.0;
        a2 += norm2(ha) * amp2;
        s2 += norm2(hs) * amp2;
    }
    (a2.sqrt(), s2.sqrt())
}

/// Result of the fit.
#[derive(Clone, Debug, PartialEq)]
pub struct FitOutcome {
    /// The fitted family.
    pub family: NineSineFamily,
    /// Its steady-state rms (acceleration g, stroke in).
    pub steady: (f64, f64),
    /// The chosen seed's simulated passive summary.
    pub simulated: metrics::Summary,
    /// Seeds tried.
    pub seeds: u64,
}

/// Why the fit failed.
#[derive(Debug, thiserror::Error)]
pub enum FitError {
    /// No p in the search range meets the acceleration target.
    #[error("no spectral exponent p in [{lo}, {hi}] gives {target} g rms with f0 = {f0} Hz")]
    NoSolution {
        /// Lower end of the search.
        lo: f64,
        /// Upper end.
        hi: f64,
        /// Target, g.
        target: f64,
        /// f0, Hz.
        f0: f64,
    },
    /// A simulation failed.
    #[error(transparent)]
    Sim(#[from] SimError),
}

/// Fit (A₀, p) at fixed `f0` (Hz), then the seed among `0..seeds` with passive runs of `settings`.
pub fn fit_disturbance(
    body: &Body,
    f0: f64,
    seeds: u64,
    settings: &SimSettings,
) -> Result<FitOutcome, FitError> {
    let s_target = TARGET_RMS_STROKE_IN * units::IN;
    let a_target = TARGET_RMS_ACCEL_G * G0;
    let scaled = |p: f64| {
        let unit = NineSineFamily {
            f0,
            a0: 1.0,
            p,
            seed: 0,
        };
        let (a, s) = steady_rms(body, 0.0, 0.0, &unit);
        let a0 = s_target / s;
        (a0, a * a0 - a_target)
    };
    let (lo0, hi0) = (-3.0, 8.0);
    // scan for a sign change, then bisect
    let n = 110;
    let mut bracket = None;
    let mut prev = (lo0, scaled(lo0).1);
    for i in 1..=n {
        let p = lo0 + (hi0 - lo0) * i as f64 / n as f64;
        let g = scaled(p).1;
        if prev.1 * g <= 0.0 {
            bracket = Some((prev.0, p));
            break;
        }
        prev = (p, g);
    }
    let (mut lo, mut hi) = bracket.ok_or(FitError::NoSolution {
        lo: lo0,
        hi: hi0,
        target: TARGET_RMS_ACCEL_G,
        f0,
    })?;
    let glo = scaled(lo).1;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (scaled(mid).1 * glo) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-13 {
            break;
        }
    }
    let p = 0.5 * (lo + hi);
    let a0 = scaled(p).0;
    let mut best: Option<(f64, u64, metrics::Summary)> = None;
    for seed in 0..seeds.max(1) {
        let fam = NineSineFamily { f0, a0, p, seed };
        let plant = Plant {
            body: *body,
            disturbance: fam.build(),
            controller: Controller::Passive,
            hardware: None,
        };
        let r = simulate(&plant, settings)?;
        let s = metrics::summarize(&r, None);
        // peaks after rescaling A₀ to the window's rms stroke (the passive run is linear while the
        // stroke stays inside the bump stops, so every signal scales with A₀)
        let scale = TARGET_RMS_STROKE_IN / s.rms_stroke_in;
        let score = (scale * s.peak_accel_g / TARGET_PEAK_ACCEL_G - 1.0).powi(2)
            + (scale * s.peak_stroke_in / TARGET_PEAK_STROKE_IN - 1.0).powi(2);
        if best.as_ref().is_none_or(|b| score < b.0) {
            best = Some((score, seed, s));
        }
    }
    let (_, seed, _) = best.expect("at least one seed");
    // Refine (A₀, p) so that the simulated window itself meets the rms targets: the finite
    // window's leakage moves the rms by ~1-2 % from the steady-state value. Stroke is linear in
    // A₀ (zero initial state, linear passive run without bump contact), so A₀ is rescaled each
    // time; p by secant iterations on the acceleration.
    let run = |p: f64, a0: f64| -> Result<metrics::Summary, SimError> {
        let plant = Plant {
            body: *body,
            disturbance: NineSineFamily { f0, a0, p, seed }.build(),
            controller: Controller::Passive,
            hardware: None,
        };
        Ok(metrics::summarize(&simulate(&plant, settings)?, None))
    };
    let eval = |p: f64, a0: f64| -> Result<(f64, f64, metrics::Summary), SimError> {
        let s = run(p, a0)?;
        let a0n = a0 * TARGET_RMS_STROKE_IN / s.rms_stroke_in;
        let s = run(p, a0n)?;
        Ok((a0n, s.rms_accel_g - TARGET_RMS_ACCEL_G, s))
    };
    let (mut pa, mut pb) = (p, p + 0.05);
    let (mut a0a, mut ga, mut sa) = eval(pa, a0)?;
    let (mut a0b, mut gb, mut sb) = eval(pb, a0)?;
    for _ in 0..8 {
        if gb.abs() < 1e-7 || (gb - ga).abs() < 1e-15 {
            break;
        }
        let pn = pb - gb * (pb - pa) / (gb - ga);
        let (a0n, gn, sn) = eval(pn, a0b)?;
        (pa, a0a, ga, sa) = (pb, a0b, gb, sb);
        (pb, a0b, gb, sb) = (pn, a0n, gn, sn);
    }
    let _ = (a0a, sa);
    let (p, a0, simulated) = (pb, a0b, sb);
    let family = NineSineFamily { f0, a0, p, seed };
    let (a, s) = steady_rms(body, 0.0, 0.0, &family);
    Ok(FitOutcome {
        family,
        steady: (a / G0, s / units::IN),
        simulated,
        seeds: seeds.max(1),
    })
}
