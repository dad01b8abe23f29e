//! Track irregularity: published PSDs, seeded sum-of-cosines synthesis, and shaping filters.
//!
//! Ω is the spatial angular frequency (wavenumber) in rad/m, ω = VΩ the temporal one in rad/s.
//! All PSDs are **one-sided** (variance = ∫₀^∞ S dΩ), as in the reference notes
//! (`../shared/reference/railway.md` §3), and returned in SI: m²/(rad/m) for the vertical
//! profile and the alignment, rad²/(rad/m) for the cross-level angle.
//!
//! ## FRA classes 1–6 (Hamid & Yang 1981; Garg & Dukkipati 1984; railway.md §3)
//!
//! ```text
//!   S_v  = k A_v Ω_c² / (Ω² (Ω² + Ω_c²)),   S_a = k A_a Ω_c² / (Ω² (Ω² + Ω_c²))
//!   S_Δz = 4 k A_v Ω_c² / ((Ω² + Ω_c²)(Ω² + Ω_s²)),   k = 0.25
//! ```
//!
//! published in cm²/(rad/m) with A in cm²·rad/m; multiplied here by 1e-4 for m²/(rad/m). The
//! FRA cross-level is a rail height difference Δz = z_L − z_R (length); the angle used by the
//! vehicle model is φ0 = Δz/(2 d0) (railway.md §3: φ0 = (z_L − z_R)/(2 d0)), so
//! S_φ = S_Δz/(2 d0)² with d0 the half contact distance ([`TrackSpectrum::d0`], default 0.75 m,
//! railway.md §1.1). Published validity ≈ 1.5–300 m wavelength.
//!
//! ## ERRI B176 low / high irregularity (railway.md §3)
//!
//! ```text
//!   S_v = A_v Ω_c² / ((Ω² + Ω_r²)(Ω² + Ω_c²)),   S_a = A_a Ω_c² / ((Ω² + Ω_r²)(Ω² + Ω_c²))
//!   S_φ = (A_v/b²) Ω_c² Ω² / ((Ω² + Ω_r²)(Ω² + Ω_c²)(Ω² + Ω_s²))   [rad²/(rad/m)]
//!   Ω_c = 0.8246, Ω_r = 0.0206, Ω_s = 0.4380 rad/m, b = 0.75 m
//!   low: A_v 4.032e-7, A_a 2.119e-7;   high: A_v 1.080e-6, A_a 6.125e-7   [m²·rad/m]
//! ```
//!
//! ## Synthesis (Shinozuka & Jan, J. Sound Vib. 25:111–128, 1972; railway.md §3)
//!
//! ```text
//!   y(x) = Σ_{k=1..N} a_k cos(Ω_k x + φ_k),   a_k = √(2 S(Ω_k) ΔΩ),
//!   Ω_k = Ω_min + (k − ½) ΔΩ,   ΔΩ = (Ω_max − Ω_min)/N,   φ_k ~ U[0, 2π)
//! ```
//!
//! with Ω_min = 2π/λ_max, Ω_max = 2π/λ_min (default 1–120 m, N = 2000). Every realisation has
//! mean square Σ a_k²/2 = Σ S(Ω_k) ΔΩ (the midpoint rule for ∫S over the band) in the limit of a
//! long record. The slope dy/dx = −Σ a_k Ω_k sin(Ω_k x + φ_k) is analytic, so at x = V t the
//! rates are ż0 = V dz0/dx and φ̇0 = V dφ0/dx. The three channels use independent ChaCha8
//! streams of one seed (stream 1 vertical, 2 alignment, 3 cross-level).
//!
//! ## Temporal PSD and shaping filter
//!
//! At speed V, S_t(ω) = S(ω/V)/V (variance preserved: S_t dω = S dΩ). The ERRI form factorises
//! (railway.md §3) as S_t(ω) = |H(jω)|²/c with
//!
//! ```text
//!   H(s) = ω_c √(c A V) / ((s + ω_r)(s + ω_c)),   ω_r = VΩ_r, ω_c = VΩ_c
//! ```
//!
//! and for the ERRI cross-level H(s) = (ω_c √(c A_v V)/b) s / ((s + ω_r)(s + ω_c)(s + ω_s)).
//! Here c = π: for unit-intensity white noise (E[w(t)w(t+τ)] = δ(τ), two-sided PSD 1/(2π) per
//! rad/s, one-sided 1/π) the output's one-sided PSD is |H|²/π, which is S_t. The FRA forms are
//! the same with ω_r → 0; a small Ω_r (parameter) keeps the filter stable.
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// Invalid track parameters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrackError {
    /// FRA class outside 1–6.
    #[error("FRA track class {0} does not exist (1-6)")]
    FraClass(u8),
    /// A parameter is out of range.
    #[error("track: {field} = {value} is invalid ({expected})")]
    Parameter {
        /// Field name.
        field: &'static str,
        /// Value found.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
}

/// Irregularity channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// Vertical profile z0, m.
    Vertical,
    /// Lateral alignment y0, m.
    Alignment,
    /// Cross-level angle φ0, rad.
    CrossLevel,
}

/// Which published spectrum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpectrumKind {
    /// FRA class 1–6.
    Fra(u8),
    /// ERRI B176 low irregularity.
    ErriLow,
    /// ERRI B176 high irregularity.
    ErriHigh,
}

/// A track spectrum: the kind plus the half contact distance for the FRA cross-level angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackSpectrum {
    /// Spectrum.
    pub kind: SpectrumKind,
    /// Half contact distance d0, m (default 0.75 m); used only by the FRA cross-level.
    pub d0: f64,
}

/// FRA constants per class 1–6 (railway.md §3): A_v, A_a [cm²·rad/m], Ω_s [rad/m].
const FRA_AV: [f64; 6] = [1.2107, 1.0181, 0.6816, 0.5376, 0.2095, 0.0339];
const FRA_AA: [f64; 6] = [3.3634, 1.2107, 0.4128, 0.3027, 0.0762, 0.0339];
const FRA_OMS: [f64; 6] = [0.6046, 0.9308, 0.8520, 1.1312, 0.8209, 0.4380];
/// FRA Ω_c, rad/m (all classes).
pub const FRA_OMEGA_C: f64 = 0.8245;
/// FRA k.
pub const FRA_K: f64 = 0.25;
/// ERRI Ω_c, rad/m.
pub const ERRI_OMEGA_C: f64 = 0.8246;
/// ERRI Ω_r, rad/m.
pub const ERRI_OMEGA_R: f64 = 0.0206;
/// ERRI Ω_s, rad/m.
pub const ERRI_OMEGA_S: f64 = 0.4380;
/// ERRI b (half distance used in the cross-level spectrum), m.
pub const ERRI_B: f64 = 0.75;
/// cm² → m².
const CM2: f64 = 1e-4;

impl TrackSpectrum {
    /// FRA class 1–6, d0 = 0.75 m.
    pub fn fra(class: u8) -> Result<Self, TrackError> {
        if !(1..=6).contains(&class) {
            return Err(TrackError::FraClass(class));
        }
        Ok(TrackSpectrum {
            kind: SpectrumKind::Fra(class),
            d0: 0.75,
        })
    }

    /// ERRI B176 low irregularity.
    pub fn erri_low() -> Self {
        TrackSpectrum {
            kind: SpectrumKind::ErriLow,
            d0: 0.75,
        }
    }

    /// ERRI B176 high irregularity.
    pub fn erri_high() -> Self {
        TrackSpectrum {
            kind: SpectrumKind::ErriHigh,
            d0: 0.75,
        }
    }

    /// The ERRI roughness constants (A_v, A_a) in m²·rad/m, or None for FRA.
    pub fn erri_constants(&self) -> Option<(f64, f64)> {
        match self.kind {
            SpectrumKind::ErriLow => Some((4.032e-7, 2.119e-7)),
            SpectrumKind::ErriHigh => Some((1.080e-6, 6.125e-7)),
            SpectrumKind::Fra(_) => None,
        }
    }

    /// One-sided spatial PSD at Ω (rad/m), SI (module docs). Ω ≤ 0 or NaN gives 0 (the FRA
    /// forms diverge as Ω → 0; they are only meaningful inside a wavelength band).
    pub fn psd(&self, channel: Channel, omega: f64) -> f64 {
        if omega.is_nan() || omega <= 0.0 {
            return 0.0;
        }
        let o2 = omega * omega;
        match self.kind {
            SpectrumKind::Fra(class) => {
                let i = (class.clamp(1, 6) - 1) as usize;
                let oc2 = FRA_OMEGA_C * FRA_OMEGA_C;
                match channel {
                    Channel::Vertical => CM2 * FRA_K * FRA_AV[i] * oc2 / (o2 * (o2 + oc2)),
                    Channel::Alignment => CM2 * FRA_K * FRA_AA[i] * oc2 / (o2 * (o2 + oc2)),
                    Channel::CrossLevel => {
                        let os2 = FRA_OMS[i] * FRA_OMS[i];
                        let s_dz = CM2 * 4.0 * FRA_K * FRA_AV[i] * oc2 / ((o2 + oc2) * (o2 + os2));
                        s_dz / (4.0 * self.d0 * self.d0)
                    }
                }
            }
            SpectrumKind::ErriLow | SpectrumKind::ErriHigh => {
                let (av, aa) = self.erri_constants().unwrap_or((0.0, 0.0));
                let oc2 = ERRI_OMEGA_C * ERRI_OMEGA_C;
                let or2 = ERRI_OMEGA_R * ERRI_OMEGA_R;
                let base = oc2 / ((o2 + or2) * (o2 + oc2));
                match channel {
                    Channel::Vertical => av * base,
                    Channel::Alignment => aa * base,
                    Channel::CrossLevel => {
                        let os2 = ERRI_OMEGA_S * ERRI_OMEGA_S;
                        av / (ERRI_B * ERRI_B) * base * o2 / (o2 + os2)
                    }
                }
            }
        }
    }

    /// One-sided temporal PSD S(ω/V)/V at ω (rad/s) and speed V (m/s); 0 for V ≤ 0.
    pub fn temporal_psd(&self, channel: Channel, omega: f64, speed: f64) -> f64 {
        if !(speed.is_finite() && speed > 0.0) {
            return 0.0;
        }
        self.psd(channel, omega / speed) / speed
    }

    /// Shaping filter of the channel at speed V (module docs). For FRA spectra `omega_r` (rad/m)
    /// replaces the missing low-frequency pole of the vertical and alignment forms (so
    /// |H|²/π = S_t only for ω ≫ VΩ_r); the FRA cross-level needs none (poles ω_c, ω_s, exact).
    /// For ERRI `omega_r` is ignored.
    pub fn shaping_filter(
        &self,
        channel: Channel,
        speed: f64,
        omega_r: f64,
    ) -> Result<ShapingFilter, TrackError> {
        if !(speed.is_finite() && speed > 0.0) {
            return Err(TrackError::Parameter {
                field: "speed",
                value: speed,
                expected: "finite and > 0 m/s",
            });
        }
        let c = PI;
        let v = speed;
        match self.kind {
            SpectrumKind::ErriLow | SpectrumKind::ErriHigh => {
                let (av, aa) = self.erri_constants().unwrap_or((0.0, 0.0));
                let (wr, wc, ws) = (v * ERRI_OMEGA_R, v * ERRI_OMEGA_C, v * ERRI_OMEGA_S);
                Ok(match channel {
                    Channel::Vertical | Channel::Alignment => {
                        let a = if channel == Channel::Vertical { av } else { aa };
                        ShapingFilter {
                            gain: wc * (c * a * v).sqrt(),
                            derivative: false,
                            poles: vec![wr, wc],
                        }
                    }
                    Channel::CrossLevel => ShapingFilter {
                        gain: wc * (c * av * v).sqrt() / ERRI_B,
                        derivative: true,
                        poles: vec![wr, wc, ws],
                    },
                })
            }
            SpectrumKind::Fra(class) => {
                if channel != Channel::CrossLevel && !(omega_r.is_finite() && omega_r > 0.0) {
                    return Err(TrackError::Parameter {
                        field: "omega_r",
                        value: omega_r,
                        expected: "finite and > 0 rad/m for an FRA shaping filter",
                    });
                }
                let i = (class.clamp(1, 6) - 1) as usize;
                let wc = v * FRA_OMEGA_C;
                Ok(match channel {
                    Channel::Vertical | Channel::Alignment => {
                        let a = CM2
                            * FRA_K
                            * if channel == Channel::Vertical {
                                FRA_AV[i]
                            } else {
                                FRA_AA[i]
                            };
                        ShapingFilter {
                            gain: wc * (c * a * v).sqrt(),
                            derivative: false,
                            poles: vec![v * omega_r, wc],
                        }
                    }
                    Channel::CrossLevel => {
                        // S_t = 4 k A_v ω_c² V/((ω²+ω_c²)(ω²+ω_s²)) / (2 d0)²
                        let a = CM2 * 4.0 * FRA_K * FRA_AV[i];
                        ShapingFilter {
                            gain: wc * (c * a * v).sqrt() / (2.0 * self.d0),
                            derivative: false,
                            poles: vec![wc, v * FRA_OMS[i]],
                        }
                    }
                })
            }
        }
    }
}

/// A rational shaping filter H(s) = gain · s^{derivative} / Π (s + p_i), real poles p_i > 0
/// (rad/s), driven by unit-intensity white noise (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct ShapingFilter {
    /// Gain (units: channel unit × rad/s^{n − derivative} / √(rad/s)).
    pub gain: f64,
    /// Whether the numerator has a zero at s = 0.
    pub derivative: bool,
    /// Poles at s = −p_i, rad/s.
    pub poles: Vec<f64>,
}

impl ShapingFilter {
    /// |H(jω)|².
    pub fn magnitude_squared(&self, omega: f64) -> f64 {
        let o2 = omega * omega;
        let num = self.gain * self.gain * if self.derivative { o2 } else { 1.0 };
        num / self.poles.iter().map(|p| o2 + p * p).product::<f64>()
    }

    /// One-sided output PSD |H(jω)|²/π for unit-intensity white noise, per rad/s.
    pub fn output_psd(&self, omega: f64) -> f64 {
        self.magnitude_squared(omega) / PI
    }

    /// A state-space realisation ẋ = A x + B w, y = C x (row-major A, n = number of poles):
    /// a cascade of first-order lags x1' = −p1 x1 + w, x_i' = −p_i x_i + x_{i−1}, with
    /// y = gain·x_n, or y = gain·ẋ_n = gain (x_{n−1} − p_n x_n) when the numerator has the
    /// zero at s = 0 (needs n ≥ 2; with n = 1 the derivative output would need a feedthrough,
    /// so C then holds gain·(−p1) and the missing direct term gain·w is dropped — not used by
    /// the spectra here, whose derivative forms have three poles).
    pub fn state_space(&self) -> (Vec<Vec<f64>>, Vec<f64>, Vec<f64>) {
        let n = self.poles.len();
        let mut a = vec![vec![0.0; n]; n];
        for (i, p) in self.poles.iter().enumerate() {
            a[i][i] = -p;
            if i > 0 {
                a[i][i - 1] = 1.0;
            }
        }
        let mut b = vec![0.0; n];
        let mut c = vec![0.0; n];
        if n > 0 {
            b[0] = 1.0;
            if self.derivative {
                c[n - 1] = -self.gain * self.poles[n - 1];
                if n >= 2 {
                    c[n - 2] = self.gain;
                }
            } else {
                c[n - 1] = self.gain;
            }
        }
        (a, b, c)
    }
}

/// Synthesis settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SynthesisParams {
    /// Number of cosines N per channel (default 2000).
    pub components: usize,
    /// Shortest wavelength λ_min, m (default 1 m).
    pub wavelength_min: f64,
    /// Longest wavelength λ_max, m (default 120 m).
    pub wavelength_max: f64,
    /// Seed of the three channels' streams (default 0).
    pub seed: u64,
}

impl Default for SynthesisParams {
    fn default() -> Self {
        SynthesisParams {
            components: 2000,
            wavelength_min: 1.0,
            wavelength_max: 120.0,
            seed: 0,
        }
    }
}

impl SynthesisParams {
    fn validate(&self) -> Result<(), TrackError> {
        let bad = |field, value, expected| {
            Err(TrackError::Parameter {
                field,
                value,
                expected,
            })
        };
        if self.components == 0 {
            return bad("components", 0.0, "at least 1");
        }
        if !(self.wavelength_min.is_finite() && self.wavelength_min > 0.0) {
            return bad("wavelength_min", self.wavelength_min, "finite and > 0 m");
        }
        if !(self.wavelength_max.is_finite() && self.wavelength_max > self.wavelength_min) {
            return bad(
                "wavelength_max",
                self.wavelength_max,
                "finite and > wavelength_min",
            );
        }
        Ok(())
    }

    /// The band [Ω_min, Ω_max] = [2π/λ_max, 2π/λ_min], rad/m.
    pub fn band(&self) -> (f64, f64) {
        (
            2.0 * PI / self.wavelength_max,
            2.0 * PI / self.wavelength_min,
        )
    }
}

/// One synthesised channel: y(x) = Σ a_k cos(Ω_k x + φ_k).
#[derive(Debug, Clone, PartialEq)]
pub struct CosineSum {
    /// Amplitudes a_k = √(2 S(Ω_k) ΔΩ), channel unit.
    pub amplitude: Vec<f64>,
    /// Wavenumbers Ω_k, rad/m.
    pub wavenumber: Vec<f64>,
    /// Phases φ_k, rad.
    pub phase: Vec<f64>,
    /// Spacing ΔΩ, rad/m.
    pub d_omega: f64,
}

impl CosineSum {
    /// Synthesise from a one-sided PSD over the band of `params`, with phases from `rng`.
    pub fn new(psd: impl Fn(f64) -> f64, params: &SynthesisParams, rng: &mut ChaCha8Rng) -> Self {
        let (lo, hi) = params.band();
        let n = params.components.max(1);
        let d = (hi - lo) / n as f64;
        let mut amplitude = Vec::with_capacity(n);
        let mut wavenumber = Vec::with_capacity(n);
        let mut phase = Vec::with_capacity(n);
        for k in 0..n {
            let om = lo + (k as f64 + 0.5) * d;
            let s = psd(om).max(0.0);
            amplitude.push((2.0 * s * d).sqrt());
            wavenumber.push(om);
            phase.push(2.0 * PI * rng.random::<f64>());
        }
        CosineSum {
            amplitude,
            wavenumber,
            phase,
            d_omega: d,
        }
    }

    /// (y(x), dy/dx).
    pub fn value_and_slope(&self, x: f64) -> (f64, f64) {
        let mut y = 0.0;
        let mut dy = 0.0;
        for ((a, om), ph) in self.amplitude.iter().zip(&self.wavenumber).zip(&self.phase) {
            let (s, c) = (om * x + ph).sin_cos();
            y += a * c;
            dy -= a * om * s;
        }
        (y, dy)
    }

    /// Mean square of the realisation over an infinitely long record, Σ a_k²/2.
    pub fn mean_square(&self) -> f64 {
        self.amplitude.iter().map(|a| 0.5 * a * a).sum()
    }
}

/// Seeded track irregularity: three independent channels (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct TrackIrregularity {
    /// Vertical profile z0, m.
    pub vertical: CosineSum,
    /// Alignment y0, m.
    pub alignment: CosineSum,
    /// Cross-level φ0, rad.
    pub cross_level: CosineSum,
}

impl TrackIrregularity {
    /// Synthesise the three channels of `spectrum`.
    pub fn new(spectrum: &TrackSpectrum, params: &SynthesisParams) -> Result<Self, TrackError> {
        params.validate()?;
        if !(spectrum.d0.is_finite() && spectrum.d0 > 0.0) {
            return Err(TrackError::Parameter {
                field: "d0",
                value: spectrum.d0,
                expected: "finite and > 0 m",
            });
        }
        let channel = |ch: Channel, stream: u64| {
            let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
            rng.set_stream(stream);
            CosineSum::new(|om| spectrum.psd(ch, om), params, &mut rng)
        };
        Ok(TrackIrregularity {
            vertical: channel(Channel::Vertical, 1),
            alignment: channel(Channel::Alignment, 2),
            cross_level: channel(Channel::CrossLevel, 3),
        })
    }

    /// The channel's cosine sum.
    pub fn channel(&self, ch: Channel) -> &CosineSum {
        match ch {
            Channel::Vertical => &self.vertical,
            Channel::Alignment => &self.alignment,
            Channel::CrossLevel => &self.cross_level,
        }
    }

    /// The input of a rigid truck of half wheelbase `a` whose two wheelsets run over this
    /// irregularity at x ± a: the mean of the two axles' inputs, (y(x + a) + y(x − a))/2, for
    /// every channel (the leading axle sees what the trailing one sees 2a/V later).
    ///
    /// Why the mean is exact for Sasaki's 7-DOF model: its truck has no pitch coordinate, and
    /// the track acts only through sums over the two wheelsets — the leading and trailing axle
    /// springs (and dampers) on the truck's vertical and roll coordinates, Σ_j k (z0_j − z) =
    /// 2k (z̄0 − z); the creep yaw moment −2 f11 d0 λ/r0 Σ_j (y + x_j ψ − y0_j) =
    /// −4 f11 d0 λ/r0 (y − ȳ0) (the x_j ψ terms cancel); the lateral creepage
    /// (ẏ_j − ẏ0_j)/V − (ψ − y0_j') = ẏ_j/V − ψ does not contain y0 at all (railway.md §2). So
    /// the five inputs at the truck centre are exactly the axle means. Per cosine,
    /// (cos(Ω(x + a) + φ) + cos(Ω(x − a) + φ))/2 = cos(Ωa) cos(Ωx + φ): the *wheelbase filter*
    /// H(Ω) = cos(Ωa), applied here by scaling each amplitude (no extra cost per evaluation). Its
    /// zeros are at Ωa = π/2 + kπ, wavelengths λ = 4a/(2k + 1) (twice the wheelbase 2a over an odd
    /// number: 5.12 m, 1.71 m, 1.02 m for a = 1.28 m); the wavelengths 2a/k are the zeros of the
    /// difference (pitch) filter sin(Ωa), which this model has no coordinate for.
    pub fn wheelbase_filtered(&self, a: f64) -> Result<TrackIrregularity, TrackError> {
        if !(a.is_finite() && a >= 0.0) {
            return Err(TrackError::Parameter {
                field: "half_wheelbase",
                value: a,
                expected: "finite and >= 0 m",
            });
        }
        let filt = |c: &CosineSum| CosineSum {
            amplitude: c
                .amplitude
                .iter()
                .zip(&c.wavenumber)
                .map(|(am, om)| am * (om * a).cos())
                .collect(),
            ..c.clone()
        };
        Ok(TrackIrregularity {
            vertical: filt(&self.vertical),
            alignment: filt(&self.alignment),
            cross_level: filt(&self.cross_level),
        })
    }

    /// Sasaki's disturbance vector E = [z0, ż0, y0, φ0, φ̇0] at time t for speed V (x = V t),
    /// units [m, m/s, m, rad, rad/s]; rates analytic.
    pub fn disturbance(&self, t: f64, speed: f64) -> [f64; 5] {
        let x = speed * t;
        let (z, dz) = self.vertical.value_and_slope(x);
        let (y, _) = self.alignment.value_and_slope(x);
        let (p, dp) = self.cross_level.value_and_slope(x);
        [z, speed * dz, y, p, speed * dp]
    }
}
