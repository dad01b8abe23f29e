//! Frequency responses `G(jω)` (continuous) and `G(e^{jωh})` (sampled) by Laub's Hessenberg method.
use super::hess::HessSystem;
use super::{check_abcd, AnalysisError};
use faer::{c64, Mat};
use rayon::prelude::*;
use std::sync::Arc;

/// Grids at least this long are evaluated in parallel (rayon), in chunks of [`CHUNK`].
const PAR_THRESHOLD: usize = 128;
const CHUNK: usize = 64;

/// Where the transfer function is evaluated: `s = jω` or `z = e^{jωh}`.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Domain {
    Continuous,
    Discrete { h: f64 },
}

impl Domain {
    pub(crate) fn point(self, omega: f64) -> c64 {
        match self {
            Domain::Continuous => c64::new(0.0, omega),
            Domain::Discrete { h } => c64::new((omega * h).cos(), (omega * h).sin()),
        }
    }
}

/// An evaluator shared by the sweep, the phase tracking and the margin search.
#[derive(Debug, Clone)]
pub(crate) struct Evaluator {
    pub sys: HessSystem,
    pub domain: Domain,
}

impl Evaluator {
    pub(crate) fn entry(&self, omega: f64, out: usize, inp: usize) -> Option<c64> {
        self.sys.eval_entry(self.domain.point(omega), out, inp)
    }
}

/// Sampled frequency response of a `p × m` system on a grid of frequencies (rad/s).
#[derive(Debug, Clone)]
pub struct FrequencyResponse {
    /// Frequencies in rad/s, as given.
    pub omega: Vec<f64>,
    /// Number of outputs.
    pub outputs: usize,
    /// Number of inputs.
    pub inputs: usize,
    /// Sample time in s for a discrete-time response, `None` for continuous time.
    pub sample_time: Option<f64>,
    /// Values, row-major per frequency: `values[k·p·m + i·m + j] = G_ij(jω_k)`.
    values: Vec<c64>,
    eval: Arc<Evaluator>,
}

impl FrequencyResponse {
    /// `G_out,inp` at grid point `k`.
    pub fn value(&self, k: usize, out: usize, inp: usize) -> c64 {
        self.values[(k * self.outputs + out) * self.inputs + inp]
    }
    /// The full matrix at grid point `k`.
    pub fn matrix(&self, k: usize) -> Mat<c64> {
        Mat::from_fn(self.outputs, self.inputs, |i, j| self.value(k, i, j))
    }
    /// Complex values of one channel along the grid.
    pub fn channel(&self, out: usize, inp: usize) -> Vec<c64> {
        (0..self.omega.len())
            .map(|k| self.value(k, out, inp))
            .collect()
    }
    /// |G_out,inp| (ratio) along the grid.
    pub fn magnitude(&self, out: usize, inp: usize) -> Vec<f64> {
        (0..self.omega.len())
            .map(|k| self.value(k, out, inp).norm())
            .collect()
    }
    /// 20·log10 |G_out,inp| along the grid (−∞ dB is returned as `f64::NEG_INFINITY` only for an
    /// exact zero of the response).
    pub fn magnitude_db(&self, out: usize, inp: usize) -> Vec<f64> {
        self.magnitude(out, inp)
            .into_iter()
            .map(|x| 20.0 * x.log10())
            .collect()
    }
    /// Continuous phase in degrees, tracked from the first grid frequency (whose value is the
    /// principal argument in (−180°, 180°]). Between grid points the phase is followed by
    /// adaptive geometric bisection (extra evaluations of the exact response) until each sub-step
    /// is below 30° and consistent, so a coarse grid yields the same values as a fine one. Where
    /// the response is exactly zero the phase is held.
    pub fn phase_deg_unwrapped(&self, out: usize, inp: usize) -> Vec<f64> {
        let n = self.omega.len();
        let mut ph = Vec::with_capacity(n);
        if n == 0 {
            return ph;
        }
        let g0 = self.value(0, out, inp);
        let mut acc = if g0.norm() > 0.0 { g0.arg() } else { 0.0 };
        ph.push(acc.to_degrees());
        for k in 1..n {
            let (ga, gb) = (self.value(k - 1, out, inp), self.value(k, out, inp));
            let f = |w: f64| self.eval.entry(w, out, inp);
            acc += track(&f, self.omega[k - 1], ga, self.omega[k], gb, 0);
            ph.push(acc.to_degrees());
        }
        ph
    }
}

fn wrapped_step(ga: c64, gb: c64) -> Option<f64> {
    if ga.norm() > 0.0 && gb.norm() > 0.0 && ga.is_finite() && gb.is_finite() {
        Some((gb / ga).arg())
    } else {
        None
    }
}

/// Phase increment from (wa, ga) to (wb, gb), by recursive bisection.
fn track(f: &dyn Fn(f64) -> Option<c64>, wa: f64, ga: c64, wb: f64, gb: c64, depth: u32) -> f64 {
    const MAX_DEPTH: u32 = 40;
    const STEP: f64 = std::f64::consts::PI / 6.0; // 30°
    let Some(direct) = wrapped_step(ga, gb) else {
        return 0.0;
    };
    if depth >= MAX_DEPTH || wa == wb {
        return direct;
    }
    let wm = if wa > 0.0 && wb > 0.0 {
        (wa * wb).sqrt()
    } else {
        0.5 * (wa + wb)
    };
    let Some(gm) = f(wm) else {
        return direct;
    };
    match (wrapped_step(ga, gm), wrapped_step(gm, gb)) {
        (Some(d1), Some(d2))
            if d1.abs() < STEP && d2.abs() < STEP && (d1 + d2 - direct).abs() < 1e-9 =>
        {
            d1 + d2
        }
        _ => track(f, wa, ga, wm, gm, depth + 1) + track(f, wm, gm, wb, gb, depth + 1),
    }
}

fn check_omegas(omegas: &[f64]) -> Result<(), AnalysisError> {
    for &w in omegas {
        if !w.is_finite() || w < 0.0 {
            return Err(AnalysisError::InvalidParameter {
                field: "omegas",
                value: w,
                reason: "frequencies must be finite and non-negative (rad/s)",
            });
        }
    }
    Ok(())
}

pub(crate) fn sweep(
    ev: Arc<Evaluator>,
    omegas: &[f64],
) -> Result<FrequencyResponse, AnalysisError> {
    let (p, m) = (ev.sys.p, ev.sys.m);
    let pm = p * m;
    let mut values = vec![c64::new(0.0, 0.0); omegas.len() * pm];
    let run = |ws: &[f64], vals: &mut [c64]| -> Result<(), AnalysisError> {
        let mut sc = ev.sys.scratch();
        for (k, &w) in ws.iter().enumerate() {
            ev.sys
                .eval_into(ev.domain.point(w), &mut sc, &mut vals[k * pm..(k + 1) * pm])
                .map_err(|pivot| AnalysisError::SingularAt { omega: w, pivot })?;
        }
        Ok(())
    };
    if pm > 0 {
        if omegas.len() >= PAR_THRESHOLD {
            omegas
                .par_chunks(CHUNK)
                .zip(values.par_chunks_mut(CHUNK * pm))
                .try_for_each(|(ws, vs)| run(ws, vs))?;
        } else {
            run(omegas, &mut values)?;
        }
    }
    let sample_time = match ev.domain {
        Domain::Continuous => None,
        Domain::Discrete { h } => Some(h),
    };
    Ok(FrequencyResponse {
        omega: omegas.to_vec(),
        outputs: p,
        inputs: m,
        sample_time,
        values,
        eval: ev,
    })
}

/// `G(jω) = C (jωI − A)⁻¹ B + D` at each frequency of `omegas` (rad/s, finite, ≥ 0).
///
/// `A` is reduced once to Hessenberg form; each frequency costs one O(n²) Hessenberg LU with
/// partial pivoting plus the triangular solves for the `m` right-hand sides (Laub 1981). Grids of
/// 128 points or more are split over the rayon pool.
///
/// Errors: dimension or finiteness problems of the inputs; [`AnalysisError::SingularAt`] when a
/// frequency hits a pole exactly.
pub fn frequency_response(
    a: &Mat<f64>,
    b: &Mat<f64>,
    c: &Mat<f64>,
    d: &Mat<f64>,
    omegas: &[f64],
) -> Result<FrequencyResponse, AnalysisError> {
    check_abcd(a, b, c, d)?;
    check_omegas(omegas)?;
    let ev = Arc::new(Evaluator {
        sys: HessSystem::new(a, b, c, d),
        domain: Domain::Continuous,
    });
    sweep(ev, omegas)
}

/// Discrete-time response `G(z) = C (zI − Φ)⁻¹ Γ + D` on the unit circle, `z = e^{jωh}`, for a
/// sample time `h` (s, > 0) and frequencies `omegas` in rad/s (normally within (0, π/h]).
pub fn discrete_frequency_response(
    phi: &Mat<f64>,
    gamma: &Mat<f64>,
    c: &Mat<f64>,
    d: &Mat<f64>,
    h: f64,
    omegas: &[f64],
) -> Result<FrequencyResponse, AnalysisError> {
    check_abcd(phi, gamma, c, d)?;
    check_omegas(omegas)?;
    if !(h.is_finite() && h > 0.0) {
        return Err(AnalysisError::InvalidParameter {
            field: "h",
            value: h,
            reason: "sample time must be finite and positive (s)",
        });
    }
    let ev = Arc::new(Evaluator {
        sys: HessSystem::new(phi, gamma, c, d),
        domain: Domain::Discrete { h },
    });
    sweep(ev, omegas)
}
