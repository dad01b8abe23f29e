//! Frequency responses `G(jω)` (continuous) and `G(e^{jωh})` (sampled) by Laub's Hessenberg method.
use super::hess::{HessSystem, LANES};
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
    structure: Arc<Structure>,
}

impl FrequencyResponse {
    /// `G_out,inp` at grid point `k`.
    ///
    /// # Panics
    /// If `k`, `out` or `inp` is out of range (a caller bug; the same holds for every
    /// per-channel accessor below).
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
    /// Continuous phase in degrees, anchored in the pole/zero structure (argument principle).
    ///
    /// With the poles λ of `A` and the transmission zeros z of channel (out, inp) (finite
    /// generalised eigenvalues of the pencil `[[A, b], [c, d]] − s·diag(I, 0)`), the structural
    /// phase `Σ arg(s − z) − Σ arg(s − λ)` is summed with each factor on its continuous branch
    /// along the imaginary axis (or the unit circle), so every grid point is computed on its own
    /// and the result cannot depend on how coarse the grid is. The computed response then corrects
    /// it pointwise by the principal difference, which is ≈ 0 (it absorbs rounding in the zeros).
    /// The constant offset is the sign of the gain: 0° or −180° (a negative gain reads −180°).
    /// Where the response is exactly zero the structural value is used. If an eigenvalue
    /// computation fails, the phase falls back to continuity tracking from the first grid point
    /// by adaptive geometric bisection.
    pub fn phase_deg_unwrapped(&self, out: usize, inp: usize) -> Vec<f64> {
        let n = self.omega.len();
        let g = self.channel(out, inp);
        let ok = |v: &c64| v.is_finite() && v.norm() > 0.0;
        let Some(k0) = g.iter().position(ok) else {
            return vec![0.0; n];
        };
        if let Some(sp) = self
            .structure
            .phase(out, inp, self.eval.domain, &self.omega)
        {
            let mut c = wrap_pi(g[k0].arg() - sp[k0]);
            if c > std::f64::consts::FRAC_PI_2 {
                c -= std::f64::consts::TAU;
            }
            return (0..n)
                .map(|k| {
                    let base = sp[k] + c;
                    let corr = if ok(&g[k]) {
                        wrap_pi(g[k].arg() - base)
                    } else {
                        0.0
                    };
                    (base + corr).to_degrees()
                })
                .collect();
        }
        let mut ph = Vec::with_capacity(n);
        let mut acc = if ok(&g[0]) { g[0].arg() } else { 0.0 };
        ph.push(acc.to_degrees());
        for k in 1..n {
            let f = |w: f64| self.eval.entry(w, out, inp);
            acc += track(&f, self.omega[k - 1], g[k - 1], self.omega[k], g[k], 0);
            ph.push(acc.to_degrees());
        }
        ph
    }
}

/// Reduce an angle to [−π, π].
fn wrap_pi(x: f64) -> f64 {
    x - std::f64::consts::TAU * (x / std::f64::consts::TAU).round()
}

/// The original matrices, kept for the pole/zero phase anchoring.
#[derive(Debug, Clone)]
pub(crate) struct Structure {
    a: Mat<f64>,
    b: Mat<f64>,
    c: Mat<f64>,
    d: Mat<f64>,
}

/// Phase of `(s − r)` on a continuous branch along the evaluation path.
///
/// Branch convention for factors outside the stability region (Re r > 0, or |r| > 1): a zero
/// factor carries −180° and a pole factor +180° at its base point, so that each such factor
/// contributes a −180° "sign" to G, as a negative gain does (e.g. 1/(s − 1) runs from −180° to
/// −90°, (s − 2) from −180° to −270°).
fn factor_phase(domain: Domain, r: c64, omega: f64, zero: bool) -> f64 {
    let pi = if zero {
        -std::f64::consts::PI
    } else {
        std::f64::consts::PI
    };
    match domain {
        Domain::Continuous => {
            let s = c64::new(0.0, omega);
            if r.re > 0.0 {
                // jω − r has negative real part: arg = ±π + Arg(r − jω), Arg in (−π/2, π/2).
                pi + (r - s).arg()
            } else {
                (s - r).arg()
            }
        }
        Domain::Discrete { h } => {
            let th = omega * h;
            let z = c64::new(th.cos(), th.sin());
            let rn = r.norm();
            if rn < 1.0 {
                // z − r = z (1 − r z̄), Re(1 − r z̄) > 0.
                th + (c64::new(1.0, 0.0) - r * z.conj()).arg()
            } else if rn > 1.0 {
                // z − r = −r (1 − z/r), Re(1 − z/r) > 0.
                // arg(−r) on the branch (−2π, 0] for zeros, [0, 2π) for poles.
                let mut base = (-r).arg();
                if zero && base > 0.0 {
                    base -= std::f64::consts::TAU;
                } else if !zero && base < 0.0 {
                    base += std::f64::consts::TAU;
                }
                base + (c64::new(1.0, 0.0) - z / r).arg()
            } else {
                (z - r).arg()
            }
        }
    }
}

impl Structure {
    /// Poles and finite zeros of channel (out, inp); `None` if an eigen solve fails.
    fn poles_zeros(&self, out: usize, inp: usize) -> Option<(Vec<c64>, Vec<c64>)> {
        let n = self.a.nrows();
        if n == 0 {
            return Some((Vec::new(), Vec::new()));
        }
        let poles = self.a.eigenvalues().ok()?;
        let fro = |m: &Mat<f64>| m.norm_l2();
        let an = fro(&self.a).max(f64::MIN_POSITIVE);
        let bn = (0..n).map(|i| self.b[(i, inp)].powi(2)).sum::<f64>().sqrt();
        let cn = (0..n).map(|j| self.c[(out, j)].powi(2)).sum::<f64>().sqrt();
        // Zeros are invariant under scaling b and c; balance them against ‖A‖.
        let sb = if bn > 0.0 { an / bn } else { 1.0 };
        let sc = if cn > 0.0 { an / cn } else { 1.0 };
        let m = Mat::from_fn(n + 1, n + 1, |i, j| match (i < n, j < n) {
            (true, true) => self.a[(i, j)],
            (true, false) => self.b[(i, inp)] * sb,
            (false, true) => self.c[(out, j)] * sc,
            (false, false) => self.d[(out, inp)] * sb * sc,
        });
        let e = Mat::from_fn(n + 1, n + 1, |i, j| if i == j && i < n { 1.0 } else { 0.0 });
        let ge = m.generalized_eigen(&e).ok()?;
        let (sa, sbv) = (ge.S_a(), ge.S_b());
        let mn = fro(&m);
        // Finite iff |α/β| ≤ ‖M‖_F/√ε: infinite eigenvalues come out with |β| ~ ε‖E‖, so their
        // ratio is ~‖M‖/ε; pairs with α ≈ β ≈ 0 (a singular pencil) are dropped.
        let tiny = f64::EPSILON * mn;
        let zeros = (0..n + 1)
            .filter_map(|i| {
                let (al, be) = (sa[i], sbv[i]);
                if al.norm() <= tiny && be.norm() <= f64::EPSILON {
                    return None;
                }
                if be.norm() * mn / f64::EPSILON.sqrt() < al.norm() || be.norm() == 0.0 {
                    return None;
                }
                let z = al / be;
                z.is_finite().then_some(z)
            })
            .collect();
        Some((poles, zeros))
    }

    fn phase(&self, out: usize, inp: usize, domain: Domain, omegas: &[f64]) -> Option<Vec<f64>> {
        let (poles, zeros) = self.poles_zeros(out, inp)?;
        Some(
            omegas
                .iter()
                .map(|&w| {
                    zeros
                        .iter()
                        .map(|&z| factor_phase(domain, z, w, true))
                        .sum::<f64>()
                        - poles
                            .iter()
                            .map(|&p| factor_phase(domain, p, w, false))
                            .sum::<f64>()
                })
                .collect(),
        )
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
    structure: Arc<Structure>,
    omegas: &[f64],
) -> Result<FrequencyResponse, AnalysisError> {
    let (p, m) = (ev.sys.p, ev.sys.m);
    let pm = p * m;
    let mut values = vec![c64::new(0.0, 0.0); omegas.len() * pm];
    let run = |ws: &[f64], vals: &mut [c64]| -> Result<(), AnalysisError> {
        let mut sc = ev.sys.scratch();
        let mut one = |w: f64, v: &mut [c64]| {
            ev.sys
                .eval_into(ev.domain.point(w), &mut sc, v)
                .map_err(|pivot| AnalysisError::SingularAt { omega: w, pivot })
        };
        // Groups of LANES frequencies side by side (bit-identical to one at a time); a group that
        // meets a zero pivot, and the remainder, go one at a time.
        let mut lsc = ev.sys.lane_scratch();
        let groups = ws.len() / LANES;
        for (wg, vg) in ws
            .chunks_exact(LANES)
            .zip(vals.chunks_exact_mut(LANES * pm))
        {
            let pts = std::array::from_fn(|l| ev.domain.point(wg[l]));
            if ev.sys.eval_lanes_into(pts, &mut lsc, vg).is_err() {
                for (l, &w) in wg.iter().enumerate() {
                    one(w, &mut vg[l * pm..(l + 1) * pm])?;
                }
            }
        }
        for (k, &w) in ws.iter().enumerate().skip(groups * LANES) {
            one(w, &mut vals[k * pm..(k + 1) * pm])?;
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
        structure,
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
    let st = Arc::new(Structure {
        a: a.clone(),
        b: b.clone(),
        c: c.clone(),
        d: d.clone(),
    });
    sweep(ev, st, omegas)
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
    let st = Arc::new(Structure {
        a: phi.clone(),
        b: gamma.clone(),
        c: c.clone(),
        d: d.clone(),
    });
    sweep(ev, st, omegas)
}
