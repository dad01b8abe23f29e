//! The 9-sine pseudo-random truck displacement of Cho's model (thesis Sec 2.4.1, SYS listing).
//!
//! Y_t(t) = Σᵢ Aᵢ sin(ωᵢ t + φᵢ), i = 0..8. The thesis says only "nine sine waves ranging three
//! octaves"; its amplitudes, frequencies and phases were read from an unprinted data file. We use
//! the family
//!
//! ```text
//!   fᵢ = f₀ · 2^(3i/8)          (log-spaced, f₈ = 8 f₀: three octaves)
//!   Aᵢ = A₀ · (fᵢ/f₀)^(−p)      (a power-law displacement spectrum)
//!   φᵢ  from ChaCha8(seed), uniform on [0, 2π)
//! ```
//!
//! and fit (A₀, p) at fixed f₀ to the passive row of Table 4.1 (rms acceleration 0.070 g, rms
//! stroke 0.64 in) with the exact steady-state rms of a linear system driven by a sum of sines,
//! Σ |H(jωᵢ)|² Aᵢ²/2 (phase-independent). The seed is then chosen among a fixed range to match the
//! passive peaks (0.170 g, 1.430 in) — a secondary fit, stated as such.
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Sum of nine sines, SI (m, rad/s, rad).
#[derive(Clone, Debug, PartialEq)]
pub struct NineSine {
    /// Amplitudes, m.
    pub amplitude: [f64; 9],
    /// Angular frequencies, rad/s.
    pub omega: [f64; 9],
    /// Phases, rad.
    pub phase: [f64; 9],
}

/// Truck displacement, velocity and acceleration at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TruckMotion {
    /// Y_t, m.
    pub y: f64,
    /// Ẏ_t, m/s.
    pub v: f64,
    /// Ÿ_t, m/s².
    pub a: f64,
}

/// Parameters of the disturbance family (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NineSineFamily {
    /// Lowest frequency f₀, Hz.
    pub f0: f64,
    /// Amplitude of the lowest sine A₀, m.
    pub a0: f64,
    /// Spectral exponent p (Aᵢ ∝ fᵢ^(−p)).
    pub p: f64,
    /// Seed of the ChaCha8 phase generator.
    pub seed: u64,
}

impl NineSineFamily {
    /// Frequencies fᵢ = f₀ 2^(3i/8), Hz.
    pub fn frequencies(&self) -> [f64; 9] {
        std::array::from_fn(|i| self.f0 * 2f64.powf(3.0 * i as f64 / 8.0))
    }

    /// The disturbance.
    pub fn build(&self) -> NineSine {
        let f = self.frequencies();
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let phase: [f64; 9] = std::array::from_fn(|_| rng.random::<f64>() * std::f64::consts::TAU);
        NineSine {
            amplitude: std::array::from_fn(|i| self.a0 * (f[i] / self.f0).powf(-self.p)),
            omega: std::array::from_fn(|i| std::f64::consts::TAU * f[i]),
            phase,
        }
    }
}

impl NineSine {
    /// Displacement, velocity and acceleration at time `t`, s.
    #[inline]
    pub fn at(&self, t: f64) -> TruckMotion {
        let mut m = TruckMotion::default();
        for i in 0..9 {
            let (s, c) = (self.omega[i] * t + self.phase[i]).sin_cos();
            let a = self.amplitude[i];
            let w = self.omega[i];
            m.y += a * s;
            m.v += a * w * c;
            m.a -= a * w * w * s;
        }
        m
    }
}
