//! The simulator against the exact frequency-domain answer for the linear cases (passive and
//! ideal active, no bump-stop contact): steady-state rms² = Σ |H(jωᵢ)|² Aᵢ²/2.
//!
//! Tolerance, derived from the run (not tuned): over a window of length L the mean of y² differs
//! from Σ cᵢ²/2 (cᵢ = |H(jωᵢ)| Aᵢ) by at most
//!   Σᵢ cᵢ²/2 · 1/(ωᵢ L) + Σᵢ<ⱼ cᵢ cⱼ [2/((ωⱼ−ωᵢ) L) + 2/((ωᵢ+ωⱼ) L)]
//! (|mean of cos(ωt+φ)| ≤ 2/(ωL)); the sampled mean adds ≤ 2 (Σcᵢ)² Δt/L; the start-up transient
//! adds at most its peak at the window start, bounded by the homogeneous solution from the
//! steady-state initial mismatch decaying as e^(−σ t₀). That bound is rigorous but loose (≈ 15-25 %
//! for 20 s: the sines are only a factor 2^(3/8) apart), so a second, tight comparison is made
//! against the steady-state response y_ss(t) = Σ Im(H(jωᵢ) Aᵢ e^{j(ωᵢt+φᵢ)}) sampled at the same
//! window instants — the same prediction with the leakage computed exactly — where only the
//! transient and the RK4 error (O((ωh)⁴) ≈ 4e-7 at 1 ms with ω = 25 rad/s, times a small constant; allowed 1e-6) remain.
// index loops over the nine sines read as the formulas in the module documentation
#![allow(clippy::needless_range_loop)]
use skyhook::metrics;
use skyhook::sim::linear::{ideal_active_response, norm2};
use skyhook::sim::{load_case, simulate, Case, Controller};

struct Check {
    sim: f64,
    expected: f64,
    tol: f64,
    steady: f64,
    leak_tol: f64,
}

fn bound(case: &Case, k1: f64, k2: f64, accel: bool) -> Check {
    let b = case.plant.body;
    let d = &case.plant.disturbance;
    let s = &case.settings;
    let l = s.duration - s.transient;
    let mut c = [0.0; 9];
    for i in 0..9 {
        let (ha, hs) = ideal_active_response(b.mass, b.stiffness, b.damping, k1, k2, d.omega[i]);
        c[i] = if accel { norm2(ha) } else { norm2(hs) }.sqrt() * d.amplitude[i];
    }
    let ms: f64 = c.iter().map(|x| x * x / 2.0).sum();
    let mut leak = 0.0;
    for i in 0..9 {
        leak += c[i] * c[i] / 2.0 / (d.omega[i] * l);
        for j in i + 1..9 {
            let (wi, wj) = (d.omega[i], d.omega[j]);
            leak += c[i] * c[j] * (2.0 / ((wj - wi) * l) + 2.0 / ((wi + wj) * l));
        }
    }
    let csum: f64 = c.iter().sum();
    leak += 2.0 * csum * csum * s.record_interval / l;
    // transient: the homogeneous solution of (M+K1)s² + (C+K2)s + K from the exact initial
    // mismatch e(0) = x(0) − x_ss(0) = −(Y_c,ss(0), Ẏ_c,ss(0)), bounded at the window start
    let (mut y0, mut v0) = (0.0, 0.0);
    for i in 0..9 {
        let (ha, _) = ideal_active_response(b.mass, b.stiffness, b.damping, k1, k2, d.omega[i]);
        // Y_c/Y_t = Ha/(jω)² = −Ha/ω²
        let h = (-ha.0 / d.omega[i].powi(2), -ha.1 / d.omega[i].powi(2));
        let (sn, cs) = d.phase[i].sin_cos();
        y0 -= d.amplitude[i] * (h.0 * sn + h.1 * cs);
        v0 -= d.amplitude[i] * d.omega[i] * (h.0 * cs - h.1 * sn);
    }
    let m = b.mass + k1;
    let sig2 = (b.damping + k2) / m; // 2σ
    let wn2 = b.stiffness / m;
    let disc = sig2 * sig2 / 4.0 - wn2;
    let t0 = s.transient;
    let (ymax, vmax) = if disc < 0.0 {
        let sigma = sig2 / 2.0;
        let wd = (-disc).sqrt();
        let e = (-sigma * t0).exp();
        (
            e * (y0 * y0 + ((v0 + sigma * y0) / wd).powi(2)).sqrt(),
            e * (v0 * v0 + ((sigma * v0 + wn2 * y0) / wd).powi(2)).sqrt(),
        )
    } else {
        let l1 = -sig2 / 2.0 + disc.sqrt();
        let l2 = -sig2 / 2.0 - disc.sqrt();
        let c1 = (v0 - l2 * y0) / (l1 - l2);
        let c2 = (l1 * y0 - v0) / (l1 - l2);
        let e = (l1 * t0).exp();
        (
            e * (c1.abs() + c2.abs()),
            e * (c1.abs() * l1.abs() + c2.abs() * l2.abs()),
        )
    };
    // the transient only decays inside the window, so its rms there is at most its start value
    let tr = if accel {
        wn2 * ymax + sig2 * vmax
    } else {
        ymax
    };
    let r = simulate(&case.plant, &case.settings).unwrap();
    // the steady-state response itself, sampled at the simulator's window instants
    let w = metrics::window_range(&r);
    let yss: Vec<f64> = r.trace.t[w]
        .iter()
        .map(|&t| {
            (0..9)
                .map(|i| {
                    let (ha, hs) =
                        ideal_active_response(b.mass, b.stiffness, b.damping, k1, k2, d.omega[i]);
                    let h = if accel { ha } else { hs };
                    let (sn, cs) = (d.omega[i] * t + d.phase[i]).sin_cos();
                    // Im(H · A e^{j(ωt+φ)})
                    d.amplitude[i] * (h.0 * sn + h.1 * cs)
                })
                .sum()
        })
        .collect();
    let window_expected = metrics::rms(&yss);
    let sum = metrics::summarize(&r, None);
    let sim = if accel {
        sum.rms_accel_g * skyhook::physics::gas::G0
    } else {
        sum.rms_stroke_in * skyhook::physics::gas::units::IN
    };
    let steady = ms.sqrt();
    let leak_tol = ((ms + leak).sqrt() - steady).max(steady - (ms - leak).max(0.0).sqrt()) + tr;
    // RK4 at h: local error O((ω_max h)^5); 1e-6 of the value covers it by orders of magnitude
    let tol = tr + 1e-6 * window_expected;
    Check {
        sim,
        expected: window_expected,
        tol,
        steady,
        leak_tol,
    }
}

fn check(file: &str) {
    let case = load_case(file).unwrap();
    let (k1, k2) = match case.plant.controller {
        Controller::Passive => (0.0, 0.0),
        Controller::IdealActive { k1, k2 } => (k1, k2),
        _ => panic!("linear case expected"),
    };
    for accel in [true, false] {
        let c = bound(&case, k1, k2, accel);
        let what = if accel {
            "rms accel m/s²"
        } else {
            "rms stroke m"
        };
        assert!(
            (c.sim - c.expected).abs() <= c.tol,
            "{file} {what}: simulated {} vs frequency-domain {} (tolerance {}, {:.2} %)",
            c.sim,
            c.expected,
            c.tol,
            100.0 * c.tol / c.expected
        );
        assert!(
            (c.sim - c.steady).abs() <= c.leak_tol,
            "{file} {what}: simulated {} vs steady-state Σ|H|²A²/2 → {} (leakage bound {})",
            c.sim,
            c.steady,
            c.leak_tol
        );
        eprintln!(
            "{file} {what}: sim {:.6e}, window-exact {:.6e} (tol {:.1e}), steady {:.6e} (leakage bound {:.1} %)",
            c.sim,
            c.expected,
            c.tol,
            c.steady,
            100.0 * c.leak_tol / c.steady
        );
    }
}

#[test]
fn passive_matches_frequency_domain() {
    check("models/cases/passive.json");
}

#[test]
fn ideal_active_matches_frequency_domain() {
    check("models/cases/ideal-active.json");
}

#[test]
fn passive_stays_inside_the_bump_stops() {
    // the comparison above is only exact without bump contact (Sec 4.2: passive peak 1.430 in)
    let case = load_case("models/cases/passive.json").unwrap();
    let r = simulate(&case.plant, &case.settings).unwrap();
    let peak = metrics::peak(&r.trace.stroke);
    assert!(
        peak < case.plant.body.bump_clearance,
        "peak stroke {peak} m reaches the stop"
    );
}
