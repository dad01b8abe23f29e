//! Ride indices: Sperling's Wz, the EN 12299 / ISO 2631 frequency weightings Wb and Wd, weighted
//! rms, and the EN 12299 mean comfort N_MV. Accelerations are in m/s², frequencies in Hz.
//!
//! ## Sperling Wz (railway.md §4)
//!
//! ```text
//!   B_z(f) = 0.588 √((1.911 f² + (0.25 f²)²) / ((1 − 0.2777 f²)² + (1.563 f − 0.0368 f³)²))
//!   B_y(f) = 1.25 B_z(f)
//!   Wz = 4.42 (∫_{0.5}^{30} B²(f) G_a(f) df)^{0.15}
//! ```
//!
//! G_a is the one-sided PSD of the acceleration in (m/s²)²/Hz, estimated here by Welch's method
//! ([`welch_psd`]: Hann window, 50 % overlap, segments of a power-of-two length, density
//! scaling), and the integral is the sum of the bins whose centre lies in [0.5, 30] Hz times the
//! bin width. (`tobias-bettinger/comfpy` writes the same constant as (2·∫(100B)²P)^{0.15};
//! (2·10⁴)^{0.15} = 4.417.) For a pure sine of amplitude a at f: Wz = 4.42 (B(f)² a²/2)^{0.15}
//! ([`sperling_sine`]).
//!
//! The classic form (Sperling 1941, as quoted in Garg & Dukkipati, *Dynamics of Railway Vehicle
//! Systems*, 1984 \[lit — check the original before relying on a digit\]) is
//! Wz = 0.896 (a³ F(f)/f)^{1/10} with a the peak acceleration in cm/s² and the correction factor
//! F(f) = 0.325 f² (0.5–5.9 Hz), 400/f² (5.9–20 Hz), 1 (> 20 Hz) vertically and 0.8 f²
//! (0.5–5.4 Hz), 650/f² (5.4–26 Hz), 1 (> 26 Hz) laterally ([`sperling_classic`]). B_z is a
//! rational fit to that form, not the same function: for a sine the two agree to within a
//! few per cent (the ratio is 1.1166 (B/(F/f)^{1/3})^{0.3} for the vertical direction).
//!
//! ## EN 12299 / ISO 2631-1 weightings (railway.md §4)
//!
//! ```text
//!   H_h = s²/(s² + ω1 s/Q1 + ω1²),  H_l = ω2²/(s² + ω2 s/Q1 + ω2²),  Q1 = 1/√2
//!   H_t = (1 + s/ω3)/(1 + s/(Q4 ω4) + s²/ω4²)
//!   H_s = K (1 + s/(Q5 ω5) + s²/ω5²)/(1 + s/(Q6 ω6) + s²/ω6²)
//!   Wb: f1 0.4, f2 100, f3 = f4 16 Hz, Q4 0.63, f5 2.5, Q5 0.8, f6 4 Hz, Q6 0.8, K 0.4
//!   Wd: f1 0.4, f2 100, f3 = f4 2 Hz, Q4 0.63, no step section (K 1)
//! ```
//!
//! Q-values: the EN 12299 set as coded in comfpy (0.63 / 0.8 / 0.8), chosen over the BS 6841
//! set (0.55 / 0.9 / 0.95) because N_MV is an EN 12299 index. Wb's step section tends to
//! K (ω6/ω5)² = 1.024 at high frequency.
//!
//! Each second-order section is discretised by the bilinear transform with pre-warping at its
//! own frequency (H_h at f1, H_l at f2, H_t at f4, H_s at √(f5 f6)), each pre-warp frequency
//! clamped to fs/4 so it stays below Nyquist: the digital section's response at ω equals the
//! analog one at c tan(ωT/2), c = ω_p / tan(ω_p T/2) ([`Weighting::digital_response`]).
//!
//! ## EN 12299 mean comfort (railway.md §4)
//!
//! N_MV = 6 √((a_XP95^Wd)² + (a_YP95^Wd)² + (a_ZP95^Wb)²): the 95th percentiles of the weighted
//! rms over consecutive 5-s windows, over a record of at least 5 min (60 windows). Percentile
//! by linear interpolation between order statistics (p (n − 1) position, "type 7").
use std::f64::consts::PI;

/// Invalid input to a ride index.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RideError {
    /// A parameter is out of range.
    #[error("ride index: {field} = {value} is invalid ({expected})")]
    Parameter {
        /// Field name.
        field: &'static str,
        /// Value found.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// The record is too short.
    #[error("ride index: record of {found} samples, at least {needed} needed ({what})")]
    TooShort {
        /// Samples found.
        found: usize,
        /// Samples needed.
        needed: usize,
        /// For what.
        what: &'static str,
    },
    /// The signal has a NaN or infinite sample.
    #[error("ride index: sample {index} is not finite")]
    NonFinite {
        /// Index of the first bad sample.
        index: usize,
    },
}

fn check_fs(fs: f64) -> Result<(), RideError> {
    if fs.is_finite() && fs > 0.0 {
        Ok(())
    } else {
        Err(RideError::Parameter {
            field: "fs",
            value: fs,
            expected: "finite and > 0 Hz",
        })
    }
}

fn check_finite(x: &[f64]) -> Result<(), RideError> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(RideError::NonFinite { index }),
        None => Ok(()),
    }
}

// ------------------------------------------------------------------ FFT and Welch

/// In-place iterative radix-2 FFT (forward, e^{−j2πkn/N}) of (re, im); the length must be a
/// power of two (checked by the caller).
fn fft(re: &mut [f64], im: &mut [f64]) {
    let n = re.len();
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= n {
        let ang = -2.0 * PI / len as f64;
        for start in (0..n).step_by(len) {
            for k in 0..len / 2 {
                let (s, c) = (ang * k as f64).sin_cos();
                let (a, b) = (start + k, start + k + len / 2);
                let tr = re[b] * c - im[b] * s;
                let ti = re[b] * s + im[b] * c;
                re[b] = re[a] - tr;
                im[b] = im[a] - ti;
                re[a] += tr;
                im[a] += ti;
            }
        }
        len <<= 1;
    }
}

/// A one-sided PSD estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Psd {
    /// Bin frequencies k·df, Hz, k = 0 … L/2.
    pub freq: Vec<f64>,
    /// One-sided density, unit²/Hz.
    pub density: Vec<f64>,
    /// Bin width df = fs/L, Hz.
    pub df: f64,
    /// Number of averaged segments.
    pub segments: usize,
}

/// Welch settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WelchParams {
    /// Segment length L in samples, a power of two (default 4096).
    pub segment: usize,
}

impl Default for WelchParams {
    fn default() -> Self {
        WelchParams { segment: 4096 }
    }
}

/// Welch PSD: periodic Hann window w_n = sin²(πn/L), 50 % overlap (hop L/2), no detrending (the
/// signal is used as is), one-sided density
/// P_k = c_k |X_k|² / (fs Σ w²) averaged over segments, c_k = 2 except c = 1 at DC and Nyquist,
/// so that Σ_k P_k df equals the mean square of the windowed signal / mean(w²).
pub fn welch_psd(x: &[f64], fs: f64, params: &WelchParams) -> Result<Psd, RideError> {
    welch(x, fs, params, false)
}

/// [`welch_psd`] with each segment's mean removed before windowing (the thesis simulator's
/// spectra, [`super::welch_psd`]).
pub(crate) fn welch_psd_mean_removed(
    x: &[f64],
    fs: f64,
    params: &WelchParams,
) -> Result<Psd, RideError> {
    welch(x, fs, params, true)
}

fn welch(x: &[f64], fs: f64, params: &WelchParams, remove_mean: bool) -> Result<Psd, RideError> {
    check_fs(fs)?;
    check_finite(x)?;
    let l = params.segment;
    if l < 4 || !l.is_power_of_two() {
        return Err(RideError::Parameter {
            field: "segment",
            value: l as f64,
            expected: "a power of two >= 4",
        });
    }
    if x.len() < l {
        return Err(RideError::TooShort {
            found: x.len(),
            needed: l,
            what: "one Welch segment",
        });
    }
    let w: Vec<f64> = (0..l)
        .map(|n| (PI * n as f64 / l as f64).sin().powi(2))
        .collect();
    let sw2: f64 = w.iter().map(|v| v * v).sum();
    let hop = l / 2;
    let segments = (x.len() - l) / hop + 1;
    let mut acc = vec![0.0; l / 2 + 1];
    let (mut re, mut im) = (vec![0.0; l], vec![0.0; l]);
    for s in 0..segments {
        let seg = &x[s * hop..s * hop + l];
        let mean = if remove_mean {
            seg.iter().sum::<f64>() / l as f64
        } else {
            0.0
        };
        for n in 0..l {
            re[n] = (seg[n] - mean) * w[n];
            im[n] = 0.0;
        }
        fft(&mut re, &mut im);
        for (k, a) in acc.iter_mut().enumerate() {
            *a += re[k] * re[k] + im[k] * im[k];
        }
    }
    let df = fs / l as f64;
    let density = acc
        .iter()
        .enumerate()
        .map(|(k, a)| {
            let c = if k == 0 || k == l / 2 { 1.0 } else { 2.0 };
            c * a / (fs * sw2 * segments as f64)
        })
        .collect();
    Ok(Psd {
        freq: (0..=l / 2).map(|k| k as f64 * df).collect(),
        density,
        df,
        segments,
    })
}

// ------------------------------------------------------------------ Sperling

/// Direction of a Sperling index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Vertical (B_z).
    Vertical,
    /// Lateral (B_y = 1.25 B_z).
    Lateral,
}

/// Sperling weighting B(f) (module docs), f in Hz; B(≤ 0) = 0.
pub fn sperling_weight(f: f64, dir: Direction) -> f64 {
    if f.is_nan() || f <= 0.0 {
        return 0.0;
    }
    let f2 = f * f;
    let num = 1.911 * f2 + (0.25 * f2).powi(2);
    let den = (1.0 - 0.2777 * f2).powi(2) + (1.563 * f - 0.0368 * f2 * f).powi(2);
    let bz = 0.588 * (num / den).sqrt();
    match dir {
        Direction::Vertical => bz,
        Direction::Lateral => 1.25 * bz,
    }
}

/// Sperling band, Hz.
pub const SPERLING_BAND: (f64, f64) = (0.5, 30.0);

/// Sperling Wz from a PSD: 4.42 (Σ_{f_k ∈ [0.5, 30]} B²(f_k) P_k df)^{0.15}.
pub fn sperling_from_psd(psd: &Psd, dir: Direction) -> f64 {
    let i: f64 = psd
        .freq
        .iter()
        .zip(&psd.density)
        .filter(|(f, _)| **f >= SPERLING_BAND.0 && **f <= SPERLING_BAND.1)
        .map(|(f, p)| sperling_weight(*f, dir).powi(2) * p * psd.df)
        .sum();
    4.42 * i.powf(0.15)
}

/// Sperling Wz of an acceleration record (m/s², sampled at fs Hz) by the Welch route.
pub fn sperling(
    acc: &[f64],
    fs: f64,
    dir: Direction,
    welch: &WelchParams,
) -> Result<f64, RideError> {
    Ok(sperling_from_psd(&welch_psd(acc, fs, welch)?, dir))
}

/// Wz of a pure sine of amplitude `a` (m/s²) at f (Hz) by the B-weighting formula:
/// 4.42 (B(f)² a²/2)^{0.15}.
pub fn sperling_sine(a: f64, f: f64, dir: Direction) -> f64 {
    4.42 * (sperling_weight(f, dir).powi(2) * a * a / 2.0).powf(0.15)
}

/// Sperling's classic correction factor F(f) (module docs) \[lit\]; 0 below 0.5 Hz.
pub fn sperling_correction(f: f64, dir: Direction) -> f64 {
    let (lo_gain, knee, hi_gain, top) = match dir {
        Direction::Vertical => (0.325, 5.9, 400.0, 20.0),
        Direction::Lateral => (0.8, 5.4, 650.0, 26.0),
    };
    if f.is_nan() || f < 0.5 {
        0.0
    } else if f < knee {
        lo_gain * f * f
    } else if f < top {
        hi_gain / (f * f)
    } else {
        1.0
    }
}

/// Classic Wz = 0.896 (a³ F(f)/f)^{1/10} of a sine of peak acceleration `a` in m/s² (converted
/// to cm/s² inside) at f Hz.
pub fn sperling_classic(a: f64, f: f64, dir: Direction) -> f64 {
    if f.is_nan() || f <= 0.0 {
        return 0.0;
    }
    let a_cm = 100.0 * a.abs();
    0.896 * (a_cm.powi(3) * sperling_correction(f, dir) / f).powf(0.1)
}

// ------------------------------------------------------------------ EN 12299 weightings

/// Analog second-order section (b2 s² + b1 s + b0)/(a2 s² + a1 s + a0) with its pre-warp
/// frequency, rad/s.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Section {
    b: [f64; 3],
    a: [f64; 3],
    warp: f64,
}

impl Section {
    fn response(&self, w: f64) -> (f64, f64) {
        // num/den at s = jw
        let (nr, ni) = (self.b[0] - self.b[2] * w * w, self.b[1] * w);
        let (dr, di) = (self.a[0] - self.a[2] * w * w, self.a[1] * w);
        let d = dr * dr + di * di;
        ((nr * dr + ni * di) / d, (ni * dr - nr * di) / d)
    }
}

/// Which EN 12299 weighting.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WeightingKind {
    /// Wb, vertical (railway).
    Wb,
    /// Wd, horizontal.
    Wd,
}

/// A digital EN 12299 weighting filter for a sampling rate (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Weighting {
    sections: Vec<Section>,
    /// Digital biquads (b0, b1, b2, a1, a2) with a0 = 1.
    biquads: Vec<[f64; 5]>,
    fs: f64,
}

fn quad(c2: f64, c1: f64, c0: f64) -> [f64; 3] {
    [c0, c1, c2]
}

impl Weighting {
    /// The weighting at sampling rate fs (Hz); fs must exceed 1.6 Hz (f1 = 0.4 Hz below fs/4).
    /// Frequency warping grows with f/fs: the tests bound it below 5 % up to 31.5 Hz at
    /// fs = 500 Hz (about 15 % at 100 Hz).
    pub fn new(kind: WeightingKind, fs: f64) -> Result<Self, RideError> {
        check_fs(fs)?;
        if fs <= 4.0 * 0.4 {
            return Err(RideError::Parameter {
                field: "fs",
                value: fs,
                expected: "> 1.6 Hz (the 0.4 Hz band limit must lie below fs/4)",
            });
        }
        let tw = 2.0 * PI;
        let q1 = std::f64::consts::FRAC_1_SQRT_2;
        let (w1, w2) = (tw * 0.4, tw * 100.0);
        let mut sections = vec![
            Section {
                b: quad(1.0, 0.0, 0.0),
                a: quad(1.0, w1 / q1, w1 * w1),
                warp: w1,
            },
            Section {
                b: quad(0.0, 0.0, w2 * w2),
                a: quad(1.0, w2 / q1, w2 * w2),
                warp: w2,
            },
        ];
        let (f34, q4) = match kind {
            WeightingKind::Wb => (16.0, 0.63),
            WeightingKind::Wd => (2.0, 0.63),
        };
        let (w3, w4) = (tw * f34, tw * f34);
        sections.push(Section {
            b: quad(0.0, 1.0 / w3, 1.0),
            a: quad(1.0 / (w4 * w4), 1.0 / (q4 * w4), 1.0),
            warp: w4,
        });
        if kind == WeightingKind::Wb {
            let (w5, q5, w6, q6, k) = (tw * 2.5, 0.8, tw * 4.0, 0.8, 0.4);
            sections.push(Section {
                b: quad(k / (w5 * w5), k / (q5 * w5), k),
                a: quad(1.0 / (w6 * w6), 1.0 / (q6 * w6), 1.0),
                warp: (w5 * w6).sqrt(),
            });
        }
        let t = 1.0 / fs;
        let wmax = 2.0 * PI * fs / 4.0;
        for s in sections.iter_mut() {
            s.warp = s.warp.min(wmax);
        }
        let biquads = sections
            .iter()
            .map(|s| {
                let c = s.warp / (s.warp * t / 2.0).tan();
                let c2 = c * c;
                // s = c (1 − z⁻¹)/(1 + z⁻¹): multiply through by (1 + z⁻¹)².
                let n0 = s.b[2] * c2 + s.b[1] * c + s.b[0];
                let n1 = 2.0 * (s.b[0] - s.b[2] * c2);
                let n2 = s.b[2] * c2 - s.b[1] * c + s.b[0];
                let d0 = s.a[2] * c2 + s.a[1] * c + s.a[0];
                let d1 = 2.0 * (s.a[0] - s.a[2] * c2);
                let d2 = s.a[2] * c2 - s.a[1] * c + s.a[0];
                [n0 / d0, n1 / d0, n2 / d0, d1 / d0, d2 / d0]
            })
            .collect();
        Ok(Weighting {
            sections,
            biquads,
            fs,
        })
    }

    /// Sampling rate, Hz.
    pub fn fs(&self) -> f64 {
        self.fs
    }

    /// Analog |H(j2πf)| of the full chain.
    pub fn analog_magnitude(&self, f: f64) -> f64 {
        let w = 2.0 * PI * f;
        self.sections
            .iter()
            .map(|s| {
                let (r, i) = s.response(w);
                r.hypot(i)
            })
            .product()
    }

    /// Analog |H_i(j2πf)| of each section, in chain order [H_h, H_l, H_t] (+ H_s for Wb).
    pub fn section_magnitudes(&self, f: f64) -> Vec<f64> {
        let w = 2.0 * PI * f;
        self.sections
            .iter()
            .map(|s| {
                let (r, i) = s.response(w);
                r.hypot(i)
            })
            .collect()
    }

    /// Pre-warp frequency of each section (after the fs/4 clamp), rad/s.
    pub fn prewarp_frequencies(&self) -> Vec<f64> {
        self.sections.iter().map(|s| s.warp).collect()
    }

    /// Analog |H| of the weighting proper (H_t·H_s, without the band-limiting H_h·H_l).
    pub fn analog_weighting_magnitude(&self, f: f64) -> f64 {
        let w = 2.0 * PI * f;
        self.sections[2..]
            .iter()
            .map(|s| {
                let (r, i) = s.response(w);
                r.hypot(i)
            })
            .product()
    }

    /// |H_d(e^{j2πf/fs})| of the digital chain, evaluated from the biquad coefficients.
    pub fn digital_response(&self, f: f64) -> f64 {
        let th = 2.0 * PI * f / self.fs;
        let (c1, s1, c2, s2) = (th.cos(), th.sin(), (2.0 * th).cos(), (2.0 * th).sin());
        self.biquads
            .iter()
            .map(|q| {
                let (nr, ni) = (q[0] + q[1] * c1 + q[2] * c2, -(q[1] * s1 + q[2] * s2));
                let (dr, di) = (1.0 + q[3] * c1 + q[4] * c2, -(q[3] * s1 + q[4] * s2));
                (nr.hypot(ni)) / (dr.hypot(di))
            })
            .product()
    }

    /// Analog |H| of the chain at the pre-warped frequencies: Π_i |H_i(j c_i tan(ωT/2))|,
    /// which the bilinear map makes equal to [`Weighting::digital_response`].
    pub fn warped_analog_magnitude(&self, f: f64) -> f64 {
        let t = 1.0 / self.fs;
        let tn = (PI * f * t).tan();
        self.sections
            .iter()
            .map(|s| {
                let c = s.warp / (s.warp * t / 2.0).tan();
                let (r, i) = s.response(c * tn);
                r.hypot(i)
            })
            .product()
    }

    /// Filter a record (zero initial state; direct form II transposed per section).
    pub fn filter(&self, x: &[f64]) -> Vec<f64> {
        let mut y = x.to_vec();
        for q in &self.biquads {
            let (mut z1, mut z2) = (0.0, 0.0);
            for v in y.iter_mut() {
                let u = *v;
                let out = q[0] * u + z1;
                z1 = q[1] * u - q[3] * out + z2;
                z2 = q[2] * u - q[4] * out;
                *v = out;
            }
        }
        y
    }
}

/// Root mean square; 0 for an empty slice.
pub fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// Weighted rms of a record: rms of the filtered signal after discarding the first `settle`
/// seconds (filter transient).
pub fn weighted_rms(x: &[f64], w: &Weighting, settle: f64) -> Result<f64, RideError> {
    check_finite(x)?;
    let skip = (settle.max(0.0) * w.fs()).round() as usize;
    if x.len() <= skip {
        return Err(RideError::TooShort {
            found: x.len(),
            needed: skip + 1,
            what: "weighted rms after the settling time",
        });
    }
    Ok(rms(&w.filter(x)[skip..]))
}

/// Percentile p ∈ [0, 100] by linear interpolation between order statistics (type 7); None for
/// an empty slice.
pub fn percentile(x: &[f64], p: f64) -> Option<f64> {
    if x.is_empty() || p.is_nan() {
        return None;
    }
    let mut v = x.to_vec();
    v.sort_by(f64::total_cmp);
    let pos = (p.clamp(0.0, 100.0) / 100.0) * (v.len() - 1) as f64;
    let i = pos.floor() as usize;
    let frac = pos - i as f64;
    Some(if i + 1 < v.len() {
        v[i] + frac * (v[i + 1] - v[i])
    } else {
        v[i]
    })
}

/// EN 12299 mean comfort and its ingredients.
#[derive(Debug, Clone, PartialEq)]
pub struct ComfortIndex {
    /// N_MV (module docs).
    pub n_mv: f64,
    /// 95th percentiles of the 5-s weighted rms (x: Wd, y: Wd, z: Wb), m/s².
    pub p95: [f64; 3],
    /// Number of 5-s windows used.
    pub windows: usize,
}

/// EN 12299 window length, s.
pub const COMFORT_WINDOW: f64 = 5.0;
/// EN 12299 minimum record length, s (5 min).
pub const COMFORT_RECORD: f64 = 300.0;

/// EN 12299 mean comfort N_MV from longitudinal, lateral and vertical carbody accelerations
/// (m/s², equal lengths, sampled at fs Hz). The filters start from rest; consecutive 5-s windows
/// (a trailing partial window is dropped); at least 60 windows (5 min) are required.
pub fn comfort_nmv(ax: &[f64], ay: &[f64], az: &[f64], fs: f64) -> Result<ComfortIndex, RideError> {
    check_fs(fs)?;
    for x in [ax, ay, az] {
        check_finite(x)?;
    }
    let n = ax.len().min(ay.len()).min(az.len());
    let win = (COMFORT_WINDOW * fs).round() as usize;
    let needed = (COMFORT_RECORD / COMFORT_WINDOW) as usize * win.max(1);
    if win == 0 || n < needed {
        return Err(RideError::TooShort {
            found: n,
            needed,
            what: "EN 12299 N_MV (5 min of 5-s windows)",
        });
    }
    let wd = Weighting::new(WeightingKind::Wd, fs)?;
    let wb = Weighting::new(WeightingKind::Wb, fs)?;
    let windows = n / win;
    let p95_of = |x: &[f64], w: &Weighting| {
        let y = w.filter(&x[..windows * win]);
        let r: Vec<f64> = y.chunks(win).map(rms).collect();
        percentile(&r, 95.0).unwrap_or(0.0)
    };
    let p95 = [p95_of(ax, &wd), p95_of(ay, &wd), p95_of(az, &wb)];
    let n_mv = 6.0 * (p95.iter().map(|v| v * v).sum::<f64>()).sqrt();
    Ok(ComfortIndex { n_mv, p95, windows })
}
