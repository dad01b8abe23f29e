//! Validation of a gain on the nonlinear 7-DOF plant: the virtual rolling-stock test plant (a sweep
//! of sine excitations, each run to steady state, amplitude ratios beside the linear curves of
//! Sasaki's Figs 9–13) and the control cut-off experiment of Fig 7.
use super::railcar::{
    amplitude_at, run_pwm, run_sine, run_sine_pwm, run_with_disturbance, Channel, Controller,
    Flows, RailcarPlant, RailcarTrace,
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
    /// Saturate the creep forces at μN with this adhesion coefficient μ (None: linear Kalker
    /// creep, the default). Must be finite and > 0 (the CLI checks; an invalid value is ignored
    /// with a warning).
    pub adhesion: Option<f64>,
    /// Random track: feed the rigid truck the mean of its two wheelsets' inputs (the wheelbase
    /// filter, [`super::track::TrackIrregularity::wheelbase_filtered`], half wheelbase from the
    /// creep file; default true) instead of the irregularity under the truck centre.
    pub wheelbase_filter: bool,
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
            adhesion: None,
            wheelbase_filter: true,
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

/// The nonlinear plant of a synthesis with the settings' creep option.
fn plant_of(s: &Synthesis, st: &ValidationSettings) -> RailcarPlant {
    let inputs = crate::synth::assembly_options(&s.problem.spec).pneumatic_inputs;
    let plant = RailcarPlant::new(&s.problem.vehicle, &s.problem.ss, inputs);
    match st.adhesion {
        None => plant,
        Some(mu) => match plant.clone().with_adhesion_limit(mu) {
            Ok(p) => p,
            Err(e) => {
                eprintln!("warning: {e}; using linear creep");
                plant
            }
        },
    }
}

/// A progress bar on stderr, hidden when stderr is not a terminal.
fn progress_bar(len: u64, template: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len);
    if let Ok(style) = indicatif::ProgressStyle::with_template(template) {
        bar.set_style(style);
    }
    if !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    bar
}

/// The virtual test-plant sweep over `omegas` (rad/s), in parallel.
pub fn test_plant_sweep(
    s: &Synthesis,
    omegas: &[f64],
    st: &ValidationSettings,
) -> Result<Vec<SweepPoint>, String> {
    let ss = &s.problem.ss;
    let plant = plant_of(s, st);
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
    let bar = progress_bar(
        jobs.len() as u64,
        "virtual test plant {bar:30} {pos}/{len} runs, {eta} left",
    );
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
    let plant = plant_of(s, st);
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

/// Air consumption and power of one random-track run: means over the analysed record of the
/// time integrals that the integrator carries along ([`Flows`]), per truck (the half-carbody
/// model) and, for the compressor, per car of two trucks as the MIT thesis quotes it.
#[derive(Debug, Clone, Serialize)]
pub struct Consumption {
    /// Which run: "PWM valve sets", "mean-flow valves" or "flow valves".
    pub hardware: String,
    /// Mean air mass flow from the supply into the chambers (through the charge valves), kg/s.
    pub air_mass_flow_kg_s: f64,
    /// The same as free air, scfm at 101.325 kPa and 20 °C (68 °F), dry
    /// ([`crate::metrics::scfm`]).
    pub free_air_scfm: f64,
    /// The same as free air, normal L/min at 0 °C and 101.325 kPa (DIN 1343).
    pub free_air_normal_l_min: f64,
    /// Compressor power per truck to deliver that air from the atmosphere (exhaust pressure,
    /// supply temperature) to the supply pressure: [isothermal (thesis eq 2.4.13, the lower
    /// bound), isentropic (eq 2.4.14, the upper bound)], W.
    pub compressor_power_w: [f64; 2],
    /// The same per car (two trucks), hp (550 ft·lbf/s), as the thesis quotes it.
    pub compressor_power_hp_per_car: [f64; 2],
    /// Mean hydraulic power drawn from the supply by the flow valves, (p_s − p_atm)·|Q|, W.
    pub hydraulic_supply_power_w: f64,
    /// Mean mechanical power of the actuators on the bodies: [net Σ f·ẋ, Σ |f·ẋ|], W.
    pub actuator_power_w: [f64; 2],
}

fn consumption(s: &Synthesis, hardware: &str, integral: &Flows, span: f64) -> Consumption {
    use crate::physics::gas::{units, Gas};
    use crate::physics::pneumatic::PneumaticActuator;
    let m = integral.per(span);
    let pn = s
        .problem
        .vehicle
        .desc
        .actuators
        .iter()
        .find_map(|a| a.pneumatic.as_ref())
        .map(PneumaticActuator::from_file);
    let (iso, isen) = match pn {
        Some(p) => {
            crate::metrics::compressor_power(&Gas::default(), m.supply_mass, p.pe, p.t0, p.ps)
        }
        None => (0.0, 0.0),
    };
    Consumption {
        hardware: hardware.into(),
        air_mass_flow_kg_s: m.supply_mass,
        free_air_scfm: crate::metrics::scfm(m.supply_mass),
        free_air_normal_l_min: crate::metrics::normal_litres_per_minute(m.supply_mass),
        compressor_power_w: [iso, isen],
        compressor_power_hp_per_car: [2.0 * iso / units::HP, 2.0 * isen / units::HP],
        hydraulic_supply_power_w: m.hydraulic_supply,
        actuator_power_w: [m.mechanical, m.mechanical_abs],
    }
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
    /// Half wheelbase of the wheelbase filter (mean of the two axles' inputs), m, if applied.
    pub wheelbase_filter: Option<f64>,
    /// Adhesion coefficient of the saturating creep, if on (else linear Kalker creep).
    pub adhesion: Option<f64>,
    /// Hardware of the nonlinear controlled run: "PWM valve sets", "mean-flow valves" or
    /// "flow valves".
    pub hardware: String,
    /// Nonlinear plant, valves closed.
    pub nonlinear_passive: RideFigures,
    /// Nonlinear plant, sampled LQR on the measurement of the settings, with the hardware named
    /// in `hardware`.
    pub nonlinear_controlled: RideFigures,
    /// Nonlinear plant, sampled LQR, pneumatic valves by their mean flow (only when the main
    /// run uses the PWM valve sets).
    pub nonlinear_controlled_mean_flow: Option<RideFigures>,
    /// Linear model, valves closed.
    pub linear_passive: RideFigures,
    /// Linear model, sampled LQR (same ZOH controller) on the exact state.
    pub linear_controlled: RideFigures,
    /// Air consumption and power of the controlled nonlinear runs (main run first).
    pub consumption: Vec<Consumption>,
}

/// Four-point Lagrange interpolation of a disturbance grid of spacing `hs` (exact at the
/// nodes; for the track's shortest wavelength, 1 m at 33 m/s, and hs ≈ 2 ms the relative error
/// is below (3/128)(ω hs)⁴ ≈ 1e-3 at that wavelength and far smaller where the spectrum has
/// its power). Times beyond the grid use its end values.
fn grid_interp(grid: &[[f64; 5]], hs: f64, t: f64, w: &mut [f64]) {
    let n = grid.len();
    if n == 0 {
        w.iter_mut().for_each(|v| *v = 0.0);
        return;
    }
    let sx = (t / hs).max(0.0);
    let i0 = sx.floor();
    let f = sx - i0;
    let i0 = i0 as usize;
    let at = |k: isize| grid[(k.max(0) as usize).min(n - 1)];
    if f < 1e-9 || i0 + 1 >= n {
        w[..5].copy_from_slice(&at(i0 as isize));
        return;
    }
    if f > 1.0 - 1e-9 {
        w[..5].copy_from_slice(&at(i0 as isize + 1));
        return;
    }
    // nodes −1, 0, 1, 2 around i0
    let l = [
        -f * (f - 1.0) * (f - 2.0) / 6.0,
        (f + 1.0) * (f - 1.0) * (f - 2.0) / 2.0,
        -(f + 1.0) * f * (f - 2.0) / 2.0,
        (f + 1.0) * f * (f - 1.0) / 6.0,
    ];
    let i = i0 as isize;
    let g = [at(i - 1), at(i), at(i + 1), at(i + 2)];
    for c in 0..5 {
        w[c] = (0..4).map(|k| l[k] * g[k][c]).sum();
    }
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
/// after `settle` s, passive and controlled, on the nonlinear plant and on the linear model. The
/// pneumatic controlled run uses the PWM valve sets (with `st.pwm` and a sampled gain), and the
/// mean-flow valve model beside it; air consumption and power are integrated over the record.
/// With `st.wheelbase_filter` the truck's input is the mean of its two wheelsets' (half
/// wheelbase from the model's creep file). Progress (simulated seconds) is drawn on stderr
/// when it is a terminal.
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
    let mut track = TrackIrregularity::new(&spectrum, &params).map_err(|e| e.to_string())?;
    let half_wheelbase = if st.wheelbase_filter {
        s.problem
            .vehicle
            .desc
            .creep
            .first()
            .map(|c| c.half_wheelbase.value)
    } else {
        None
    };
    if let Some(a) = half_wheelbase {
        track = track.wheelbase_filtered(a).map_err(|e| e.to_string())?;
    }
    let dt = step(s, st);
    let t_end = settle + duration;
    let ctl = controller_for(s, st)?;
    let pwm = match (&ctl, st.pwm) {
        (
            Controller::Sampled {
                kd,
                period,
                measurement,
            },
            true,
        ) if s
            .problem
            .vehicle
            .desc
            .actuators
            .iter()
            .any(|x| x.pneumatic.is_some()) =>
        {
            Some((kd.clone(), *period, measurement.clone()))
        }
        _ => None,
    };
    // the grid covers the PWM run's whole control periods too
    let t_grid = pwm
        .as_ref()
        .map_or(t_end, |(_, p, _)| ((t_end / p).ceil() + 1.0) * p)
        .max(t_end);
    let n_grid = 2 * (t_grid / dt).ceil() as usize + 3;
    let w_grid: Vec<[f64; 5]> = (0..n_grid)
        .into_par_iter()
        .map(|k| track.disturbance(k as f64 * dt / 2.0, speed))
        .collect();
    let plant = plant_of(s, st);
    let nu = ss.b.ncols();
    let c = coords(s);
    let so = &ss.second_order;
    let nq = so.coords.len();
    let fs = 1.0 / dt;
    let runs_nl = 2 + usize::from(pwm.is_some());
    let bar = progress_bar(
        ((runs_nl + 2) as f64 * t_end).ceil() as u64,
        "random track {bar:30} {pos}/{len} simulated s, {eta} left",
    );
    let tick = |t: f64, last: &mut u64| {
        let now = t.floor() as u64;
        if now > *last {
            bar.inc(now - *last);
            *last = now;
        }
    };
    let nonlinear = |ctl: &Controller| {
        let mut acc: [Vec<f64>; 3] = Default::default();
        let mut strokes: Vec<Vec<f64>> = vec![Vec::new(); so.actuators.len()];
        let mut last = 0;
        let total = run_with_disturbance(
            &plant,
            ctl,
            nu,
            &w_grid,
            t_end,
            dt,
            settle,
            |t, x, dx: &[f64]| {
                tick(t, &mut last);
                if t <= settle {
                    return;
                }
                for (k, ci) in c.iter().enumerate() {
                    acc[k].push(ci.map_or(0.0, |i| dx[nq + i]));
                }
                for (a, sv) in so.actuators.iter().zip(strokes.iter_mut()) {
                    sv.push((0..nq).map(|i| a.jq[i] * x[i]).sum());
                }
            },
        );
        (figures(&acc, &strokes, fs), total)
    };
    let nonlinear_pwm = |kd: &faer::Mat<f64>, period: f64, measurement: &Measurement| {
        let mut acc: [Vec<f64>; 3] = Default::default();
        let mut strokes: Vec<Vec<f64>> = vec![Vec::new(); so.actuators.len()];
        let mut last = 0;
        let total = run_pwm(
            &plant,
            &s.problem.vehicle,
            kd,
            period,
            measurement,
            nu,
            t_end,
            st.dt_fraction,
            None,
            |t, w| grid_interp(&w_grid, dt / 2.0, t, w),
            true,
            settle,
            |smp| {
                tick(smp.t, &mut last);
                if !smp.on_grid || smp.t <= settle + 1e-9 || smp.t > t_end + 1e-9 {
                    return;
                }
                if let Some(dx) = smp.dx {
                    for (k, ci) in c.iter().enumerate() {
                        acc[k].push(ci.map_or(0.0, |i| dx[nq + i]));
                    }
                }
                for (a, sv) in so.actuators.iter().zip(strokes.iter_mut()) {
                    sv.push((0..nq).map(|i| a.jq[i] * smp.x[i]).sum());
                }
            },
        )?;
        Ok::<_, String>((figures(&acc, &strokes, fs), total))
    };
    let linear = |kd: Option<&faer::Mat<f64>>| {
        // x' = A x + B u + D w, u held over the control period
        let n = ss.a.nrows();
        let period = s.sampled.as_ref().map_or(dt, |d| d.period);
        let every = ((period / dt).round() as usize).max(1);
        let mut x = vec![0.0; n];
        let mut u = vec![0.0; nu];
        let f = |x: &[f64], u: &[f64], w: &[f64; 5], dx: &mut [f64]| {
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
        let mut rk = super::railcar::Rk4::new(n);
        let mut acc: [Vec<f64>; 3] = Default::default();
        let mut strokes: Vec<Vec<f64>> = vec![Vec::new(); so.actuators.len()];
        let steps = (t_end / dt).round() as usize;
        let accrow: Vec<Option<usize>> = ["carbody.z.acc", "carbody.y.acc", "carbody.roll.acc"]
            .iter()
            .map(|n| ss.output(n))
            .collect();
        let mut last = 0;
        for step in 0..steps {
            tick(step as f64 * dt, &mut last);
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
            let ws = [w0, w1, w1, w2];
            rk.step(&mut x, 0.0, dt, |stage, _, xv, dxv| {
                f(xv, &u, ws[stage], dxv)
            });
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
    let kd = match &ctl {
        Controller::Sampled { kd, .. } => kd.clone(),
        Controller::Continuous(k) => k.clone(),
        Controller::Passive => s.care.k.clone(),
    };
    type Run = Result<(RideFigures, Flows), String>;
    let runs: Vec<Run> = (0..4 + usize::from(pwm.is_some()))
        .into_par_iter()
        .map(|i| match i {
            0 => Ok(nonlinear(&Controller::Passive)),
            1 => Ok(nonlinear(&ctl)),
            2 => Ok((linear(None), Flows::default())),
            3 => Ok((linear(Some(&kd)), Flows::default())),
            _ => match &pwm {
                Some((kd, period, m)) => nonlinear_pwm(kd, *period, m),
                None => Err("no PWM run".into()),
            },
        })
        .collect();
    bar.finish_and_clear();
    let mut runs = runs.into_iter().collect::<Result<Vec<_>, String>>()?;
    let pwm_run = if pwm.is_some() { runs.pop() } else { None };
    let (mean_flow_fig, mean_flow_total) = runs[1].clone();
    let pneumatic = s
        .problem
        .vehicle
        .desc
        .actuators
        .iter()
        .any(|x| x.pneumatic.is_some());
    let main_name = match (&pwm_run, pneumatic) {
        (Some(_), _) => "PWM valve sets",
        (None, true) => "mean-flow valves",
        (None, false) => "flow valves",
    };
    let mut cons = Vec::new();
    let (controlled, controlled_mean_flow) = match &pwm_run {
        Some((fig, total)) => {
            cons.push(consumption(s, main_name, total, duration));
            cons.push(consumption(
                s,
                "mean-flow valves",
                &mean_flow_total,
                duration,
            ));
            (fig.clone(), Some(mean_flow_fig))
        }
        None => {
            cons.push(consumption(s, main_name, &mean_flow_total, duration));
            (mean_flow_fig, None)
        }
    };
    let filter = half_wheelbase.map_or(String::from("truck-centre input"), |a| {
        format!("wheelbase filter a = {a} m")
    });
    Ok(RandomTrack {
        speed,
        duration,
        track: format!(
            "ERRI B176 low irregularity, wavelengths 1-120 m, 600 cosines per channel, seed {seed}, {filter}"
        ),
        wheelbase_filter: half_wheelbase,
        adhesion: st.adhesion,
        hardware: main_name.into(),
        nonlinear_passive: runs[0].0.clone(),
        nonlinear_controlled: controlled,
        nonlinear_controlled_mean_flow: controlled_mean_flow,
        linear_passive: runs[2].0.clone(),
        linear_controlled: runs[3].0.clone(),
        consumption: cons,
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

#[cfg(test)]
mod tests {
    use super::grid_interp;

    /// Four-point Lagrange interpolation is exact at the nodes and for cubic polynomials.
    #[test]
    fn grid_interpolation_is_exact_for_cubics_and_at_nodes() {
        let hs = 0.002;
        let f = |t: f64| [t, t * t, t * t * t - 2.0 * t, 1.0, -3.0 * t * t * t];
        let grid: Vec<[f64; 5]> = (0..100).map(|k| f(k as f64 * hs)).collect();
        let mut w = [0.0; 5];
        for i in 0..300 {
            let t = 0.0021 + i as f64 * 6.3e-4; // inside [hs, 97 hs]
            grid_interp(&grid, hs, t, &mut w);
            for (a, b) in w.iter().zip(f(t)) {
                assert!((a - b).abs() < 1e-13, "t {t}: {a} vs {b}");
            }
        }
        for k in [0usize, 1, 50, 99] {
            grid_interp(&grid, hs, k as f64 * hs, &mut w);
            assert_eq!(w, grid[k]);
        }
        grid_interp(&grid, hs, 1.0, &mut w);
        assert_eq!(w, grid[99], "beyond the grid: its end value");
    }
}
