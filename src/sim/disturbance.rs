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

/// Evaluates a [`NineSine`] along an integration by rotating its phasors instead of calling
/// `sin_cos` at every stage: exact `sin_cos` at a resynchronisation, then rotations by the cached
/// half-step angle. Resynchronised whenever the step starts at another time than the cursor's or
/// the half step changes, and every [`DisturbanceCursor::RESYNC`] steps, so rounding cannot
/// accumulate (each rotation adds ~1e-16 relative).
#[derive(Clone, Debug)]
pub struct DisturbanceCursor<'a> {
    d: &'a NineSine,
    t: f64,
    s: [f64; 9],
    c: [f64; 9],
    half: f64,
    rs: [f64; 9],
    rc: [f64; 9],
    aw: [f64; 9],
    aw2: [f64; 9],
    count: u32,
}

impl<'a> DisturbanceCursor<'a> {
    /// Steps between exact resynchronisations.
    pub const RESYNC: u32 = 256;

    /// A cursor at time `t`.
    pub fn new(d: &'a NineSine, t: f64) -> Self {
        let mut c = DisturbanceCursor {
            d,
            t,
            s: [0.0; 9],
            c: [0.0; 9],
            half: f64::NAN,
            rs: [0.0; 9],
            rc: [0.0; 9],
            aw: std::array::from_fn(|i| d.amplitude[i] * d.omega[i]),
            aw2: std::array::from_fn(|i| d.amplitude[i] * d.omega[i] * d.omega[i]),
            count: 0,
        };
        c.sync(t);
        c
    }

    fn sync(&mut self, t: f64) {
        for i in 0..9 {
            let (s, c) = (self.d.omega[i] * t + self.d.phase[i]).sin_cos();
            self.s[i] = s;
            self.c[i] = c;
        }
        self.t = t;
        self.count = 0;
    }

    fn motion(&self, s: &[f64; 9], c: &[f64; 9]) -> TruckMotion {
        let mut m = TruckMotion::default();
        for i in 0..9 {
            m.y += self.d.amplitude[i] * s[i];
            m.v += self.aw[i] * c[i];
            m.a -= self.aw2[i] * s[i];
        }
        m
    }

    /// Motion at `t0 + h/2` and at `t1` (= t0 + h), for an RK4 step from `t0`; the cursor moves to
    /// `t1`.
    #[inline]
    pub fn step(&mut self, t0: f64, t1: f64) -> (TruckMotion, TruckMotion) {
        let half = 0.5 * (t1 - t0);
        // within 1e-13 s (phase error ≤ ω·1e-13 ≈ 3e-12 rad) the cursor's own time is kept: step
        // ends computed as t0 + h and as the next event time differ by rounding only
        if (t0 - self.t).abs() > 1e-13 || self.count >= Self::RESYNC {
            self.sync(t0);
        }
        if (half - self.half).abs() > 1e-12 * half.abs() || self.half.is_nan() {
            for i in 0..9 {
                let (s, c) = (self.d.omega[i] * half).sin_cos();
                self.rs[i] = s;
                self.rc[i] = c;
            }
            self.half = half;
        }
        let rot = |s: &[f64; 9], c: &[f64; 9], rs: &[f64; 9], rc: &[f64; 9]| {
            let mut so = [0.0; 9];
            let mut co = [0.0; 9];
            for i in 0..9 {
                so[i] = s[i] * rc[i] + c[i] * rs[i];
                co[i] = c[i] * rc[i] - s[i] * rs[i];
            }
            (so, co)
        };
        let (sm, cm) = rot(&self.s, &self.c, &self.rs, &self.rc);
        let (se, ce) = rot(&sm, &cm, &self.rs, &self.rc);
        let mid = self.motion(&sm, &cm);
        self.s = se;
        self.c = ce;
        self.t = t1;
        self.count += 1;
        (mid, self.motion(&se, &ce))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cursor_matches_direct_evaluation() {
        let d = NineSineFamily {
            f0: 0.5,
            a0: 0.01,
            p: 1.2,
            seed: 3,
        }
        .build();
        let mut cur = DisturbanceCursor::new(&d, 0.0);
        let mut t = 0.0;
        for k in 0..5000 {
            let h = if k % 7 == 0 { 3e-4 } else { 5e-4 };
            let (m, e) = cur.step(t, t + h);
            let (dm, de) = (d.at(t + 0.5 * h), d.at(t + h));
            // rotations round at ~1e-16 per step, resynchronised every 256 steps; the kept time
            // may differ from t by 1e-13 s (≤ 1e-11 relative after ω² scaling)
            for (x, y) in [(m.y, dm.y), (m.a, dm.a), (e.v, de.v), (e.a, de.a)] {
                assert!((x - y).abs() < 1e-10 * (1.0 + y.abs()), "{x} vs {y}");
            }
            t += h;
        }
    }
}
