//! Metrics of a simulated trace: rms and peak, Welch power spectral density, air consumption
//! (scfm) and compressor power (thesis eqs 2.4.12–2.4.14); ride indices in [`ride`] (Sperling,
//! EN 12299 / ISO 2631 weightings).
pub mod ride;

use crate::physics::cylinder::CylinderPair;
use crate::physics::gas::{units, Gas, G0, P_ATM};
use crate::sim::SimResult;

/// Root mean square (about zero) of a sample; 0 for an empty slice.
///
/// The SYS listing prints the standard deviation (mean removed); for a sum of sines over many
/// periods the mean is negligible and the two agree to well below the quoted digits.
pub fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// Largest absolute value.
pub fn peak(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

pub use ride::Psd;

/// Welch's averaged periodogram for the thesis simulator's spectra: segments of `segment` samples
/// (rounded down to a power of two, at least 8), Hann window, 50 % overlap, each segment's mean
/// removed, one-sided density scaled so that Σ density·Δf equals the mean square of the
/// (mean-removed) signal. `fs` is the sampling rate, Hz. Returns `None` if the signal is shorter
/// than one segment or `fs` is not positive. One estimator with [`ride::welch_psd`] (which keeps
/// the mean).
pub fn welch_psd(x: &[f64], fs: f64, segment: usize) -> Option<Psd> {
    let mut n = 8usize;
    while n * 2 <= segment {
        n *= 2;
    }
    ride::welch_psd_mean_removed(x, fs, &ride::WelchParams { segment: n }).ok()
}

/// Standard conditions of the scfm figures: 101.325 kPa and 20 °C (68 °F), dry air, density
/// P/(R T) = 1.204 kg/m³. (The thesis converts weight flow with a standard density `Ro` read from
/// its unprinted data file; 14.7 psia and 68–70 °F is the usual US practice.)
pub const STANDARD_TEMPERATURE: f64 = 293.15;

/// Density of air at the standard conditions, kg/m³.
pub fn standard_density() -> f64 {
    P_ATM / (Gas::default().r * STANDARD_TEMPERATURE)
}

/// Volume flow in standard cubic feet per minute of a mass flow `m_dot`, kg/s.
pub fn scfm(m_dot: f64) -> f64 {
    m_dot / standard_density() / units::FT3 * 60.0
}

/// Normal conditions of the normal-litre figures: DIN 1343, 0 °C and 101.325 kPa, dry air.
pub const NORMAL_TEMPERATURE: f64 = 273.15;

/// Volume flow in normal litres per minute (DIN 1343: 0 °C, 101.325 kPa) of a mass flow
/// `m_dot`, kg/s.
pub fn normal_litres_per_minute(m_dot: f64) -> f64 {
    let rho = P_ATM / (Gas::default().r * NORMAL_TEMPERATURE);
    m_dot / rho * 1e3 * 60.0
}

/// Compressor power bounds, W, to deliver `m_dot` (kg/s) from inlet `p_in`, `t_in` to `p_out`:
/// (isothermal eq 2.4.13, isentropic eq 2.4.14). Specific work times mass flow.
pub fn compressor_power(gas: &Gas, m_dot: f64, p_in: f64, t_in: f64, p_out: f64) -> (f64, f64) {
    let ratio = p_out / p_in;
    let iso = gas.r * t_in * ratio.ln();
    let k = gas.k;
    let isen = k / (k - 1.0) * gas.r * t_in * (ratio.powf((k - 1.0) / k) - 1.0);
    (m_dot * iso, m_dot * isen)
}

/// The figures of one run in the thesis's units (Tables 4.1, 5.1).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Summary {
    /// rms carbody lateral acceleration, g.
    pub rms_accel_g: f64,
    /// Peak carbody lateral acceleration, g.
    pub peak_accel_g: f64,
    /// rms stroke, in.
    pub rms_stroke_in: f64,
    /// Peak stroke, in.
    pub peak_stroke_in: f64,
    /// Average air drawn from the supply per truck (one half-carbody model), scfm.
    pub air_flow_scfm: Option<f64>,
    /// Compressor power per truck (isothermal, isentropic), hp.
    pub power_hp_per_truck: Option<(f64, f64)>,
    /// Compressor power per car (two trucks), hp.
    pub power_hp_per_car: Option<(f64, f64)>,
    /// Samples in the measurement window.
    pub samples: usize,
}

/// Index range of the trace inside the measurement window.
pub fn window_range(result: &SimResult) -> std::ops::Range<usize> {
    let t = &result.trace.t;
    let tol = 1e-9;
    let a = t.partition_point(|&v| v < result.window.0 - tol);
    a..t.len()
}

/// Summarise a run. With `hardware`, the compressor takes air in at the exhaust (ambient)
/// pressure and the supply temperature and delivers it at the supply pressure.
pub fn summarize(result: &SimResult, hardware: Option<&CylinderPair>) -> Summary {
    let r = window_range(result);
    let tr = &result.trace;
    let acc = &tr.accel[r.clone()];
    let st = &tr.stroke[r.clone()];
    let span = result.window.1 - result.window.0;
    let (flow, hp_t) = match hardware {
        Some(h) => {
            let m_dot = result.supply_mass / span;
            let (a, b) = compressor_power(&h.gas, m_dot, h.p_exhaust, h.t_supply, h.p_supply);
            (Some(scfm(m_dot)), Some((a / units::HP, b / units::HP)))
        }
        None => (None, None),
    };
    Summary {
        rms_accel_g: rms(acc) / G0,
        peak_accel_g: peak(acc) / G0,
        rms_stroke_in: rms(st) / units::IN,
        peak_stroke_in: peak(st) / units::IN,
        air_flow_scfm: flow,
        power_hp_per_truck: hp_t,
        power_hp_per_car: hp_t.map(|(a, b)| (2.0 * a, 2.0 * b)),
        samples: acc.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn psd_integrates_to_mean_square() {
        // A sine at a bin centre: Σ PSD Δf equals its mean square A²/2 (Parseval with the
        // Hann window's power normalisation), to rounding.
        let fs = 100.0;
        let n = 4096;
        let x: Vec<f64> = (0..n)
            .map(|i| 2.0 * (std::f64::consts::TAU * 3.125 * i as f64 / fs).sin())
            .collect();
        let p = welch_psd(&x, fs, 1024).unwrap();
        let df = p.freq[1];
        let total: f64 = p.density.iter().sum::<f64>() * df;
        assert!((total - 2.0).abs() < 1e-3, "{total}");
        assert_eq!(p.segments, 7);
    }

    #[test]
    fn thesis_power_per_scfm_is_per_car() {
        // 32.85 scfm/truck (Sec 4.2) → our bounds for one truck, doubled for the car, against
        // the thesis's 9.5–13.3 hp/car; standard conditions differ (unprinted Ro), so 5 %.
        let gas = Gas::default();
        let m_dot = 32.85 * units::FT3 / 60.0 * standard_density();
        let (a, b) = compressor_power(
            &gas,
            m_dot,
            P_ATM,
            530.0 * units::RANKINE,
            units::psig(130.0),
        );
        let (a, b) = (2.0 * a / units::HP, 2.0 * b / units::HP);
        assert!((a - 9.5).abs() / 9.5 < 0.05, "isothermal {a} hp/car");
        assert!((b - 13.3).abs() / 13.3 < 0.05, "isentropic {b} hp/car");
    }
}
