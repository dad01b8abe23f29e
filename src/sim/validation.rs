//! Validation of a gain on the nonlinear 7-DOF plant: the virtual rolling-stock test plant (a sweep
//! of sine excitations, each run to steady state, amplitude ratios beside the linear curves of
//! Sasaki's Figs 9–13) and the control cut-off experiment of Fig 7.
use super::railcar::{amplitude_at, run_sine, Channel, Controller, RailcarPlant};
use crate::analysis::vehicle::{test_plant_responses, FIGURES};
use crate::synth::Synthesis;
use rayon::prelude::*;
use serde::Serialize;

/// Settings of the validation runs.
#[derive(Debug, Clone, Copy)]
pub struct ValidationSettings {
    /// Vertical excitation amplitude, m (Sasaki Fig 7: 5 mm).
    pub vertical: f64,
    /// Lateral excitation amplitude, m.
    pub lateral: f64,
    /// Rolling excitation amplitude, rad (5 mm of rail over the half contact distance 0.75 m).
    pub rolling: f64,
    /// Integrator step, s (an integer fraction of the control period).
    pub dt_fraction: usize,
    /// Settling time before the measurement, s (several slowest closed-loop time constants).
    pub settle: f64,
}

impl Default for ValidationSettings {
    fn default() -> Self {
        ValidationSettings {
            vertical: 5e-3,
            lateral: 5e-3,
            rolling: 5e-3 / 0.75,
            dt_fraction: 4,
            settle: 12.0,
        }
    }
}

/// One frequency of the virtual test plant, for one figure.
#[derive(Debug, Clone, Serialize)]
pub struct SweepPoint {
    /// Sasaki figure.
    pub figure: u32,
    /// Frequency, rad/s.
    pub omega: f64,
    /// Linear model, valves closed.
    pub linear_passive: f64,
    /// Linear model, continuous LQR (ideal actuator, no delay).
    pub linear_controlled: f64,
    /// Nonlinear plant, valves closed.
    pub nonlinear_passive: f64,
    /// Nonlinear plant with the sampled gain Kd (ZOH) and the hardware's nonlinear physics.
    pub nonlinear_controlled: f64,
}

/// The sampled controller of a synthesis (or the continuous one when no period is set).
pub fn controller_of(s: &Synthesis) -> Controller {
    match &s.sampled {
        Some(d) => Controller::Sampled {
            kd: d.solution.k.clone(),
            period: d.period,
        },
        None => Controller::Continuous(s.care.k.clone()),
    }
}

fn coords(s: &Synthesis) -> [Option<usize>; 3] {
    let c = &s.problem.ss.second_order.coords;
    let f = |n: &str| c.iter().position(|x| x.name == n);
    [f("carbody.z"), f("carbody.y"), f("carbody.roll")]
}

fn step(s: &Synthesis, st: &ValidationSettings) -> f64 {
    s.sampled.as_ref().map_or(1e-3, |d| d.period) / st.dt_fraction as f64
}

/// The virtual test-plant sweep over `omegas` (rad/s), in parallel.
pub fn test_plant_sweep(s: &Synthesis, omegas: &[f64], st: &ValidationSettings) -> Vec<SweepPoint> {
    let ss = &s.problem.ss;
    let inputs = crate::synth::assembly_options(&s.problem.spec).pneumatic_inputs;
    let plant = RailcarPlant::new(&s.problem.vehicle, ss, inputs);
    let ctl = controller_of(s);
    let nu = ss.b.ncols();
    let cs = coords(s);
    let dt = step(s, st);
    let lin = test_plant_responses(ss, &s.care.k, omegas).ok();
    let chans = [
        (Channel::Vertical, st.vertical),
        (Channel::Lateral, st.lateral),
        (Channel::Rolling, st.rolling),
    ];
    // one run per (channel, ω, controller) gives all three displacements
    let jobs: Vec<(usize, usize, bool)> = (0..3)
        .flat_map(|c| (0..omegas.len()).flat_map(move |k| [(c, k, false), (c, k, true)]))
        .collect();
    let amps: Vec<[f64; 3]> = jobs
        .par_iter()
        .map(|&(c, k, on)| {
            let (ch, a) = chans[c];
            let w = omegas[k];
            let period = 2.0 * std::f64::consts::PI / w;
            let t_end = st.settle + 5.0 * period;
            let ctl_used = if on { ctl.clone() } else { Controller::Passive };
            let tr = run_sine(&plant, &ctl_used, nu, ch, a, w, t_end, dt, None, cs);
            [
                amplitude_at(&tr.t, &tr.z, w, st.settle) / a,
                amplitude_at(&tr.t, &tr.y, w, st.settle) / a,
                amplitude_at(&tr.t, &tr.roll, w, st.settle) / a,
            ]
        })
        .collect();
    let mut out = Vec::new();
    for &(fig, o, i, _) in FIGURES.iter() {
        for (k, &w) in omegas.iter().enumerate() {
            let idx = |on: bool| jobs.iter().position(|&j| j == (i, k, on)).unwrap_or(0);
            let (lp, lc) = match &lin {
                Some((p, c)) => (p.value(k, o, i).norm(), c.value(k, o, i).norm()),
                None => (f64::NAN, f64::NAN),
            };
            out.push(SweepPoint {
                figure: fig,
                omega: w,
                linear_passive: lp,
                linear_controlled: lc,
                nonlinear_passive: amps[idx(false)][o],
                nonlinear_controlled: amps[idx(true)][o],
            });
        }
    }
    out
}

/// Sasaki Fig 7: vertical excitation with the control on, cut off at `t_cut`; returns the trace
/// and the steady amplitudes of the carbody's vertical displacement before and after the cut.
pub fn cut_off_experiment(
    s: &Synthesis,
    freq_hz: f64,
    amplitude: f64,
    t_cut: f64,
    t_end: f64,
    st: &ValidationSettings,
) -> (super::railcar::RailcarTrace, f64, f64) {
    let ss = &s.problem.ss;
    let inputs = crate::synth::assembly_options(&s.problem.spec).pneumatic_inputs;
    let plant = RailcarPlant::new(&s.problem.vehicle, ss, inputs);
    let w = 2.0 * std::f64::consts::PI * freq_hz;
    let tr = run_sine(
        &plant,
        &controller_of(s),
        ss.b.ncols(),
        Channel::Vertical,
        amplitude,
        w,
        t_end,
        step(s, st),
        Some(t_cut),
        coords(s),
    );
    // before the cut: the last whole periods before t_cut, after the first 10 s
    let n_cut = tr.t.iter().position(|&t| t >= t_cut).unwrap_or(tr.t.len());
    let before = amplitude_at(&tr.t[..n_cut], &tr.z[..n_cut], w, (t_cut - 5.0).max(0.0));
    let after = amplitude_at(&tr.t, &tr.z, w, t_end - 5.0);
    (tr, before, after)
}
