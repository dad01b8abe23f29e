//! Validation of a gain on the nonlinear 7-DOF plant: the virtual rolling-stock test plant (a sweep
//! of sine excitations, each run to steady state, amplitude ratios beside the linear curves of
//! Sasaki's Figs 9–13) and the control cut-off experiment of Fig 7.
use super::railcar::{
    amplitude_at, run_sine, run_sine_pwm, run_with_disturbance, Channel, Controller, RailcarPlant,
    RailcarTrace,
};
use super::sensors::{Measurement, MeasurementKind, SensorNoise};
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
    /// Drive pneumatic actuators through their PWM valve sets with delays (true, the hardware
    /// as built) or by the mean-flow model (false).
    pub pwm: bool,
    /// How the sampled controller obtains its state ([`super::sensors`]).
    pub measurement: MeasurementKind,
    /// Simulated sensor noise as a multiple of [`SensorNoise::NOMINAL`] (0: off).
    pub sensor_noise: f64,
    /// Seed of the sensor noise.
    pub noise_seed: u64,
    /// Corner of the paper's leaky double integrator, Hz.
    pub corner_hz: f64,
}

impl Default for ValidationSettings {
    fn default() -> Self {
        ValidationSettings {
            vertical: 5e-3,
            lateral: 5e-3,
            rolling: 5e-3 / 0.75,
            dt_fraction: 4,
            settle: 12.0,
            pwm: true,
            measurement: MeasurementKind::default(),
            sensor_noise: 1.0,
            noise_seed: 0,
            corner_hz: super::sensors::DEFAULT_CORNER_HZ,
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

/// The sampled controller of a synthesis on the exact state (or the continuous one when no
/// period is set).
pub fn controller_of(s: &Synthesis) -> Controller {
    match &s.sampled {
        Some(d) => Controller::Sampled {
            kd: d.solution.k.clone(),
            period: d.period,
            measurement: Measurement::Exact,
        },
        None => Controller::Continuous(s.care.k.clone()),
    }
}

/// The sampled controller of a synthesis with the measurement the settings ask for (the
/// continuous controller, on the exact state, when no period is set).
pub fn controller_for(s: &Synthesis, st: &ValidationSettings) -> Result<Controller, String> {
    match &s.sampled {
        Some(d) => Ok(Controller::Sampled {
            kd: d.solution.k.clone(),
            period: d.period,
            measurement: Measurement::new(
                st.measurement,
                &s.problem.vehicle,
                &s.problem.ss,
                d.period,
                SensorNoise::scaled(st.sensor_noise).map_err(|e| e.to_string())?,
                st.noise_seed,
                st.corner_hz,
            )
            .map_err(|e| e.to_string())?,
        }),
        None => Ok(Controller::Continuous(s.care.k.clone())),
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
pub fn test_plant_sweep(
    s: &Synthesis,
    omegas: &[f64],
    st: &ValidationSettings,
) -> Result<Vec<SweepPoint>, String> {
    let ss = &s.problem.ss;
    let inputs = crate::synth::assembly_options(&s.problem.spec).pneumatic_inputs;
    let plant = RailcarPlant::new(&s.problem.vehicle, ss, inputs);
    let ctl = controller_for(s, st)?;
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
    // progress on stderr (drawn only when stderr is a terminal)
    let bar = indicatif::ProgressBar::new(jobs.len() as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "virtual test plant {bar:30} {pos}/{len} runs, {eta} left",
    ) {
        bar.set_style(style);
    }
    if !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let amps: Vec<[f64; 3]> = jobs
        .par_iter()
        .map(|&(c, k, on)| {
            let (ch, a) = chans[c];
            let w = omegas[k];
            let period = 2.0 * std::f64::consts::PI / w;
            let t_end = st.settle + 5.0 * period;
            let ctl_used = if on { ctl.clone() } else { Controller::Passive };
            let tr = sine_run(s, &plant, &ctl_used, ch, a, w, t_end, None, st);
            [
                amplitude_at(&tr.t, &tr.z, w, st.settle) / a,
                amplitude_at(&tr.t, &tr.y, w, st.settle) / a,
                amplitude_at(&tr.t, &tr.roll, w, st.settle) / a,
            ]
        })
        .inspect(|_| bar.inc(1))
        .collect();
    bar.finish_and_clear();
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
    Ok(out)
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
) -> Result<(super::railcar::RailcarTrace, f64, f64), String> {
    let ss = &s.problem.ss;
    let inputs = crate::synth::assembly_options(&s.problem.spec).pneumatic_inputs;
    let plant = RailcarPlant::new(&s.problem.vehicle, ss, inputs);
    let w = 2.0 * std::f64::consts::PI * freq_hz;
    let tr = sine_run(
        s,
        &plant,
        &controller_for(s, st)?,
        Channel::Vertical,
        amplitude,
        w,
        t_end,
        Some(t_cut),
        st,
    );
    // before the cut: the last whole periods before t_cut, after the first 10 s
    let n_cut = tr.t.iter().position(|&t| t >= t_cut).unwrap_or(tr.t.len());
    let before = amplitude_at(&tr.t[..n_cut], &tr.z[..n_cut], w, (t_cut - 5.0).max(0.0));
    let after = amplitude_at(&tr.t, &tr.z, w, t_end - 5.0);
    Ok((tr, before, after))
}

/// Ride figures of one random-track run.
#[derive(Debug, Clone, Serialize)]
pub struct RideFigures {
    /// rms carbody vertical, lateral acceleration (m/s²) and roll acceleration (rad/s²).
    pub rms_acc: [f64; 3],
    /// Sperling Wz, vertical and lateral.
    pub sperling: [f64; 2],
    /// EN 12299 weighted rms: Wb vertical, Wd lateral, m/s².
    pub weighted_rms: [f64; 2],
    /// rms and peak actuator strokes (largest over the actuators), m.
    pub stroke_rms_peak: [f64; 2],
}

/// Passive against controlled on random track, nonlinear against the linear prediction.
#[derive(Debug, Clone, Serialize)]
pub struct RandomTrack {
    /// Running speed, m/s.
    pub speed: f64,
    /// Record length analysed, s (after a settling time).
    pub duration: f64,
    /// Spectrum and seed.
    pub track: String,
    /// Nonlinear plant, valves closed.
    pub nonlinear_passive: RideFigures,
    /// Nonlinear plant, sampled LQR on the measurement of the settings.
    pub nonlinear_controlled: RideFigures,
    /// Linear model, valves closed.
    pub linear_passive: RideFigures,
    /// Linear model, sampled LQR (same ZOH controller) on the exact state.
    pub linear_controlled: RideFigures,
}

fn figures(acc: &[Vec<f64>; 3], strokes: &[Vec<f64>], fs: f64) -> RideFigures {
    use crate::metrics::ride::{
        sperling, weighted_rms, Direction, Weighting, WeightingKind, WelchParams,
    };
    let rms = |x: &[f64]| (x.iter().map(|v| v * v).sum::<f64>() / x.len().max(1) as f64).sqrt();
    let welch = WelchParams::default();
    let sz = sperling(&acc[0], fs, Direction::Vertical, &welch).unwrap_or(f64::NAN);
    let sy = sperling(&acc[1], fs, Direction::Lateral, &welch).unwrap_or(f64::NAN);
    let wb = Weighting::new(WeightingKind::Wb, fs)
        .ok()
        .and_then(|w| weighted_rms(&acc[0], &w, 0.0).ok())
        .unwrap_or(f64::NAN);
    let wd = Weighting::new(WeightingKind::Wd, fs)
        .ok()
        .and_then(|w| weighted_rms(&acc[1], &w, 0.0).ok())
        .unwrap_or(f64::NAN);
    let srms = strokes.iter().map(|s| rms(s)).fold(0.0, f64::max);
    let speak = strokes
        .iter()
        .flat_map(|s| s.iter().map(|v| v.abs()))
        .fold(0.0, f64::max);
    RideFigures {
        rms_acc: [rms(&acc[0]), rms(&acc[1]), rms(&acc[2])],
        sperling: [sz, sy],
        weighted_rms: [wb, wd],
        stroke_rms_peak: [srms, speak],
    }
}

/// A `duration`-second random-track run (ERRI B176 low irregularity, seeded) at the spec's speed,
/// after `settle` s, passive and controlled, on the nonlinear plant and on the linear model.
pub fn random_track(
    s: &Synthesis,
    seed: u64,
    settle: f64,
    duration: f64,
    st: &ValidationSettings,
) -> Result<RandomTrack, String> {
    use super::track::{SynthesisParams, TrackIrregularity, TrackSpectrum};
    let ss = &s.problem.ss;
    let speed = ss.speed.unwrap_or(1.0);
    let spectrum = TrackSpectrum::erri_low();
    let params = SynthesisParams {
        components: 600,
        seed,
        ..Default::default()
    };
    let track = TrackIrregularity::new(&spectrum, &params).map_err(|e| e.to_string())?;
    let dt = step(s, st);
    let t_end = settle + duration;
    let n_grid = 2 * (t_end / dt).round() as usize + 1;
    let w_grid: Vec<[f64; 5]> = (0..n_grid)
        .into_par_iter()
        .map(|k| track.disturbance(k as f64 * dt / 2.0, speed))
        .collect();
    let inputs = crate::synth::assembly_options(&s.problem.spec).pneumatic_inputs;
    let plant = RailcarPlant::new(&s.problem.vehicle, ss, inputs);
    let nu = ss.b.ncols();
    let c = coords(s);
    let so = &ss.second_order;
    let nq = so.coords.len();
    let fs = 1.0 / dt;
    let nonlinear = |ctl: &Controller| {
        let mut acc: [Vec<f64>; 3] = Default::default();
        let mut strokes: Vec<Vec<f64>> = vec![Vec::new(); so.actuators.len()];
        run_with_disturbance(&plant, ctl, nu, &w_grid, t_end, dt, |t, x, dx| {
            if t <= settle {
                return;
            }
            for (k, ci) in c.iter().enumerate() {
                acc[k].push(ci.map_or(0.0, |i| dx[nq + i]));
            }
            for (a, sv) in so.actuators.iter().zip(strokes.iter_mut()) {
                sv.push((0..nq).map(|i| a.jq[i] * x[i]).sum());
            }
        });
        figures(&acc, &strokes, fs)
    };
    let linear = |kd: Option<&faer::Mat<f64>>| {
        // x' = A x + B u + D w, u held over the control period
        let n = ss.a.nrows();
        let period = s.sampled.as_ref().map_or(dt, |d| d.period);
        let every = ((period / dt).round() as usize).max(1);
        let mut x = vec![0.0; n];
        let mut u = vec![0.0; nu];
        let f = |x: &[f64], u: &[f64], w: &[f64; 5], dx: &mut Vec<f64>| {
            for (i, di) in dx.iter_mut().enumerate() {
                let mut v = 0.0;
                for (j, xj) in x.iter().enumerate() {
                    v += ss.a[(i, j)] * xj;
                }
                for (j, uj) in u.iter().enumerate() {
                    v += ss.b[(i, j)] * uj;
                }
                for (j, wj) in w.iter().enumerate() {
                    v += ss.d[(i, j)] * wj;
                }
                *di = v;
            }
        };
        let (mut k1, mut k2, mut k3, mut k4, mut xs) = (
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
        );
        let mut acc: [Vec<f64>; 3] = Default::default();
        let mut strokes: Vec<Vec<f64>> = vec![Vec::new(); so.actuators.len()];
        let steps = (t_end / dt).round() as usize;
        let accrow: Vec<Option<usize>> = ["carbody.z.acc", "carbody.y.acc", "carbody.roll.acc"]
            .iter()
            .map(|n| ss.output(n))
            .collect();
        for step in 0..steps {
            if let Some(kd) = kd {
                if step % every == 0 {
                    for i in 0..nu {
                        u[i] = -(0..n).map(|j| kd[(i, j)] * x[j]).sum::<f64>();
                    }
                }
            }
            let (w0, w1, w2) = (
                &w_grid[2 * step],
                &w_grid[2 * step + 1],
                &w_grid[2 * step + 2],
            );
            f(&x, &u, w0, &mut k1);
            for i in 0..n {
                xs[i] = x[i] + 0.5 * dt * k1[i];
            }
            f(&xs, &u, w1, &mut k2);
            for i in 0..n {
                xs[i] = x[i] + 0.5 * dt * k2[i];
            }
            f(&xs, &u, w1, &mut k3);
            for i in 0..n {
                xs[i] = x[i] + dt * k3[i];
            }
            f(&xs, &u, w2, &mut k4);
            for i in 0..n {
                x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            if (step + 1) as f64 * dt <= settle {
                continue;
            }
            for (k, r) in accrow.iter().enumerate() {
                acc[k].push(r.map_or(0.0, |o| {
                    (0..n).map(|j| ss.c[(o, j)] * x[j]).sum::<f64>()
                        + (0..nu).map(|j| ss.du[(o, j)] * u[j]).sum::<f64>()
                        + (0..5).map(|j| ss.dw[(o, j)] * w2[j]).sum::<f64>()
                }));
            }
            for (a, sv) in so.actuators.iter().zip(strokes.iter_mut()) {
                sv.push((0..nq).map(|i| a.jq[i] * x[2 * i]).sum());
            }
        }
        figures(&acc, &strokes, fs)
    };
    let ctl = controller_for(s, st)?;
    let kd = match &ctl {
        Controller::Sampled { kd, .. } => kd.clone(),
        Controller::Continuous(k) => k.clone(),
        Controller::Passive => s.care.k.clone(),
    };
    let runs: Vec<RideFigures> = (0..4usize)
        .into_par_iter()
        .map(|i| match i {
            0 => nonlinear(&Controller::Passive),
            1 => nonlinear(&ctl),
            2 => linear(None),
            _ => linear(Some(&kd)),
        })
        .collect();
    Ok(RandomTrack {
        speed,
        duration,
        track: format!(
            "ERRI B176 low irregularity, wavelengths 1-120 m, 600 cosines per channel, seed {seed}"
        ),
        nonlinear_passive: runs[0].clone(),
        nonlinear_controlled: runs[1].clone(),
        linear_passive: runs[2].clone(),
        linear_controlled: runs[3].clone(),
    })
}

/// One sine run with the hardware the settings ask for: PWM valve sets for a pneumatic vehicle
/// with a sampled gain (falling back to the mean-flow model otherwise).
#[allow(clippy::too_many_arguments)]
fn sine_run(
    s: &Synthesis,
    plant: &RailcarPlant,
    ctl: &Controller,
    ch: Channel,
    a: f64,
    w: f64,
    t_end: f64,
    cut: Option<f64>,
    st: &ValidationSettings,
) -> RailcarTrace {
    let ss = &s.problem.ss;
    let pneumatic = s
        .problem
        .vehicle
        .desc
        .actuators
        .iter()
        .any(|x| x.pneumatic.is_some());
    if let (
        true,
        true,
        Controller::Sampled {
            kd,
            period,
            measurement,
        },
    ) = (st.pwm, pneumatic, ctl)
    {
        match run_sine_pwm(
            plant,
            &s.problem.vehicle,
            kd,
            *period,
            measurement,
            ss.b.ncols(),
            ch,
            a,
            w,
            t_end,
            st.dt_fraction,
            cut,
            coords(s),
        ) {
            Ok(tr) => return tr,
            Err(e) => {
                eprintln!("warning: PWM valve run failed ({e}); using the mean-flow valve model")
            }
        }
    }
    run_sine(
        plant,
        ctl,
        ss.b.ncols(),
        ch,
        a,
        w,
        t_end,
        step(s, st),
        cut,
        coords(s),
    )
}
