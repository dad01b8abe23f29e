//! The nonlinear plant, its controllers and the event-aligned fixed-step RK4 integrator.
//!
//! ## Plant (thesis eqs 2.2.1, 2.2.5; SYS listing)
//!
//! M Ÿ_c = K s + C ṡ + F_bump(s) + F_a, with stroke s = Y_t − Y_c and F_bump = K_b (s ∓ c_b) beyond
//! the clearance ±c_b (the listing's per-step section; its derivative section prints the offset
//! with the opposite sign, which would make the stop pull the body through — an OCR or listing
//! slip, not followed).
//!
//! ## Integrator
//!
//! Classical RK4 with a maximum step h. The discrete events — controller samples (every period
//! T_c), record instants (every `record_interval`) and valve transitions (command time + delay,
//! [`Valve::next_event`]) — are stepped to exactly: each interval between consecutive events is
//! split into ⌈Δ/h⌉ equal steps. The valve areas are constant inside every interval, so RK4 never
//! straddles a discontinuity of the pneumatic right-hand side and the switching instants do not
//! depend on h. The semi-active law switches on the state itself (Ẏ_c(Ẏ_c − Ẏ_t) changes sign);
//! those switches fall inside steps, which limits that case to first order in h near a switch.
use super::disturbance::{DisturbanceCursor, NineSine, TruckMotion};
use crate::physics::cylinder::{valves, CylinderPair};
use crate::physics::valve::Valve;

/// The 1-DOF carbody on its passive secondary suspension.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Body {
    /// Half-carbody mass M, kg.
    pub mass: f64,
    /// Secondary lateral stiffness K, N/m.
    pub stiffness: f64,
    /// Secondary lateral damping C, N·s/m.
    pub damping: f64,
    /// Bump-stop clearance, m.
    pub bump_clearance: f64,
    /// Bump-stop stiffness, N/m.
    pub bump_stiffness: f64,
}

impl Body {
    /// Bump-stop force on the carbody, N, at stroke `s`.
    #[inline]
    pub fn bump_force(&self, s: f64) -> f64 {
        if s > self.bump_clearance {
            self.bump_stiffness * (s - self.bump_clearance)
        } else if s < -self.bump_clearance {
            self.bump_stiffness * (s + self.bump_clearance)
        } else {
            0.0
        }
    }
    /// Passive force on the carbody, N (spring, damper, bump stop).
    #[inline]
    pub fn passive_force(&self, s: f64, s_dot: f64) -> f64 {
        self.stiffness * s + self.damping * s_dot + self.bump_force(s)
    }
}

/// Parameters of the thesis's on-off controller (Fig 2.3.1, SYS listing).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OnOffParams {
    /// Acceleration gain K₁, kg (N per m/s²).
    pub k1: f64,
    /// Velocity gain K₂, N·s/m.
    pub k2: f64,
    /// Lead time T, s.
    pub lead: f64,
    /// Dead-zone half-width F_r, N.
    pub dead_zone: f64,
    /// Sampling period T_c, s.
    pub period: f64,
}

/// A controller of the actuator force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Controller {
    /// No actuator.
    Passive,
    /// F_a = F_d = −K₁ Ÿ_c − K₂ Ẏ_c exactly (eq 2.2.4), the algebraic loop solved as eq 2.2.6.
    IdealActive {
        /// Acceleration gain K₁, kg.
        k1: f64,
        /// Velocity gain K₂, N·s/m.
        k2: f64,
    },
    /// The thesis's lead-compensated bang-bang law with dead zone driving the cylinder pair.
    OnOff(OnOffParams),
    /// Ideal semi-active skyhook damper (Ch. 5, SEMI listing): F_d = −K₁ Ẏ_c when it dissipates.
    SemiActive {
        /// Velocity gain K₁, N·s/m.
        k1: f64,
        /// Whether to model the lock-up of eq 5.2.3 at zero relative velocity (the SEMI listing
        /// does not; see [`simulate`]).
        lock_up: bool,
    },
}

/// Integration and recording settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimSettings {
    /// Largest RK4 step, s.
    pub step: f64,
    /// Simulated time, s.
    pub duration: f64,
    /// Start of the measurement window, s (the transient before it is not measured).
    pub transient: f64,
    /// Interval of the recorded trace, s.
    pub record_interval: f64,
}

/// Everything a run needs.
#[derive(Clone, Debug, PartialEq)]
pub struct Plant {
    /// Carbody and passive suspension.
    pub body: Body,
    /// Truck displacement.
    pub disturbance: NineSine,
    /// Controller.
    pub controller: Controller,
    /// Pneumatic hardware (used by [`Controller::OnOff`]).
    pub hardware: Option<CylinderPair>,
}

/// Recorded signals at the record instants (SI).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// Time, s.
    pub t: Vec<f64>,
    /// Truck displacement Y_t, m.
    pub yt: Vec<f64>,
    /// Carbody displacement Y_c, m.
    pub yc: Vec<f64>,
    /// Carbody absolute acceleration Ÿ_c, m/s².
    pub accel: Vec<f64>,
    /// Stroke Y_t − Y_c, m.
    pub stroke: Vec<f64>,
    /// Actuator force F_a, N.
    pub force: Vec<f64>,
    /// Desired force F_d, N.
    pub desired: Vec<f64>,
    /// Chamber pressures, Pa absolute.
    pub pa: Vec<f64>,
    /// Chamber B pressure, Pa absolute.
    pub pb: Vec<f64>,
}

/// Outcome of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct SimResult {
    /// The recorded trace (whole run, transient included).
    pub trace: Trace,
    /// Air drawn from the supply inside the measurement window, kg.
    pub supply_mass: f64,
    /// Measurement window (start, end), s.
    pub window: (f64, f64),
    /// RK4 steps taken.
    pub steps: u64,
    /// Valve transitions (opening or closing) that took effect.
    pub valve_transitions: u64,
    /// Every valve transition: (time s, valve index, opened), in time order.
    pub valve_log: Vec<(f64, usize, bool)>,
    /// Smallest and largest chamber pressure seen at any step end, Pa (NaN if no chambers).
    pub pressure_range: (f64, f64),
}

/// Numerical failure of a run.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SimError {
    /// The state became non-finite.
    #[error("state became non-finite at t = {time} s (step too large for the chambers?)")]
    NonFinite {
        /// Time, s.
        time: f64,
    },
    /// Settings not usable.
    #[error("invalid settings: {0}")]
    Settings(String),
}

const NX: usize = 5; // yc, vc, pa, pb, supply mass
type State = [f64; NX];

#[derive(Clone, Copy)]
enum Mode {
    Plain,
    Valves([bool; 4]),
    Locked,
}

struct Model<'a> {
    body: Body,
    controller: Controller,
    hw: Option<&'a CylinderPair>,
    cc: Option<crate::physics::cylinder::CylinderConstants>,
}

impl Model<'_> {
    /// Acceleration and actuator force (and desired force where defined) at a state.
    #[inline]
    fn accel_force(&self, x: &State, d: &TruckMotion, mode: Mode) -> (f64, f64) {
        let b = &self.body;
        let s = d.y - x[0];
        let sd = d.v - x[1];
        let fp = b.passive_force(s, sd);
        match (self.controller, mode) {
            (_, Mode::Locked) => {
                let fa = b.mass * d.a - fp;
                (d.a, fa)
            }
            (Controller::Passive, _) => (fp / b.mass, 0.0),
            (Controller::IdealActive { k1, k2 }, _) => {
                let a = (fp - k2 * x[1]) / (b.mass + k1);
                (a, -k1 * a - k2 * x[1])
            }
            (Controller::SemiActive { k1, .. }, _) => {
                let vc = x[1];
                // SEMI listing: F = −K1·Vc, set to zero when it would add energy.
                let vr = vc - d.v;
                let fa = if vc * vr < 0.0 { 0.0 } else { -k1 * vc };
                ((fp + fa) / b.mass, fa)
            }
            (Controller::OnOff(_), _) => {
                let fa = match self.hw {
                    Some(h) => h.force(x[2], x[3]),
                    None => 0.0,
                };
                ((fp + fa) / b.mass, fa)
            }
        }
    }

    #[inline]
    fn deriv(&self, x: &State, d: &TruckMotion, mode: Mode) -> State {
        let (a, _) = self.accel_force(x, d, mode);
        let mut dx = [x[1], a, 0.0, 0.0, 0.0];
        if let (Mode::Valves(open), Some(h), Some(cc)) = (mode, self.hw, self.cc.as_ref()) {
            let s = d.y - x[0];
            let sd = d.v - x[1];
            let (dp, fl) = h.rates_with(cc, x[2], x[3], s, sd, open);
            dx[2] = dp[0];
            dx[3] = dp[1];
            dx[4] = fl.supply();
        }
        dx
    }
}

#[inline]
fn axpy(x: &State, h: f64, k: &State) -> State {
    std::array::from_fn(|i| x[i] + h * k[i])
}

/// Run the simulation.
///
/// The semi-active lock-up (eq 5.2.3), when enabled, is a stick mode: when the relative velocity
/// changes sign during a step and the force that keeps the carbody moving with the truck,
/// F_lock = M Ÿ_t − (K s + F_bump), has the sign of F_d and no larger magnitude, the carbody
/// velocity is set to the truck's and the pair moves together until |F_lock| exceeds |F_d| or
/// changes sign. Entry and exit are detected at step ends (first order in h).
pub fn simulate(plant: &Plant, settings: &SimSettings) -> Result<SimResult, SimError> {
    let SimSettings {
        step,
        duration,
        transient,
        record_interval,
    } = *settings;
    let usable = step > 0.0
        && duration > 0.0
        && record_interval > 0.0
        && (0.0..duration).contains(&transient);
    if !usable {
        return Err(SimError::Settings(format!(
            "need step, duration, record interval > 0 and 0 ≤ transient < duration (step {step}, duration {duration}, transient {transient}, record {record_interval})"
        )));
    }
    let onoff = match plant.controller {
        Controller::OnOff(p) => {
            if plant.hardware.is_none() || p.period.is_nan() || p.period <= 0.0 {
                return Err(SimError::Settings(
                    "on-off controller needs hardware and a period > 0".into(),
                ));
            }
            Some(p)
        }
        _ => None,
    };
    let hw = if onoff.is_some() {
        plant.hardware.as_ref()
    } else {
        None
    };
    let model = Model {
        body: plant.body,
        controller: plant.controller,
        hw,
        cc: hw.map(|h| h.constants()),
    };
    let lock_up = matches!(
        plant.controller,
        Controller::SemiActive { lock_up: true, .. }
    );
    let pe = hw.map(|h| h.p_exhaust).unwrap_or(0.0);
    let mut x: State = [0.0, 0.0, pe, pe, 0.0];
    let mut valves_: [Valve; 4] = [Valve::new(hw.map(|h| h.timing).unwrap_or_default()); 4];
    let dist = &plant.disturbance;
    let tol = 1e-9 * step.min(record_interval);

    // capacity hint only (capped: an API caller may ask for an enormous run)
    let n_rec = ((duration / record_interval).floor() as usize)
        .saturating_add(1)
        .min(1 << 24);
    let mut tr = Trace::default();
    for v in [
        &mut tr.t,
        &mut tr.yt,
        &mut tr.yc,
        &mut tr.accel,
        &mut tr.stroke,
        &mut tr.force,
        &mut tr.desired,
        &mut tr.pa,
        &mut tr.pb,
    ] {
        v.reserve(n_rec);
    }

    let mut t = 0.0;
    let mut k_rec: u64 = 0;
    let mut k_ctl: u64 = 0;
    let mut e_prev: Option<f64> = None;
    let mut fd_last = 0.0;
    let mut steps = 0u64;
    let mut transitions = 0u64;
    let mut log: Vec<(f64, usize, bool)> = Vec::new();
    let mut locked = false;
    let mut m_window_start: Option<f64> = None;
    let mut prange = (f64::INFINITY, f64::NEG_INFINITY);
    let mut d_now = dist.at(0.0);
    let mut cursor = DisturbanceCursor::new(dist, 0.0);

    loop {
        // 1. valve transitions due now
        for (iv, v) in valves_.iter_mut().enumerate() {
            let was = v.is_open();
            v.update(t, tol);
            if v.is_open() != was {
                transitions += 1;
                log.push((t, iv, v.is_open()));
            }
        }
        let mode_now = |valves_: &[Valve; 4], locked: bool| {
            if locked {
                Mode::Locked
            } else if hw.is_some() {
                Mode::Valves(std::array::from_fn(|i| valves_[i].is_open()))
            } else {
                Mode::Plain
            }
        };
        // 2. controller sample
        if let Some(p) = onoff {
            let t_ctl = k_ctl as f64 * p.period;
            if t >= t_ctl - tol {
                let (a, fa) = model.accel_force(&x, &d_now, mode_now(&valves_, locked));
                let fd = -p.k1 * a - p.k2 * x[1];
                fd_last = fd;
                let e = fd - fa;
                let ec = e + p.lead * (e - e_prev.unwrap_or(e)) / p.period;
                e_prev = Some(e);
                let cmd = if ec > p.dead_zone {
                    [true, false, false, true]
                } else if ec < -p.dead_zone {
                    [false, true, true, false]
                } else {
                    [false; 4]
                };
                debug_assert_eq!(valves::SUPPLY_A, 0);
                for (iv, (v, c)) in valves_.iter_mut().zip(cmd).enumerate() {
                    v.command(t, c);
                    let was = v.is_open();
                    v.update(t, tol); // a zero delay acts at once
                    if v.is_open() != was {
                        transitions += 1;
                        log.push((t, iv, v.is_open()));
                    }
                }
                k_ctl += 1;
            }
        }
        // window start bookkeeping
        if m_window_start.is_none() && t >= transient - tol {
            m_window_start = Some(x[4]);
        }
        // 3. record
        let t_rec = k_rec as f64 * record_interval;
        if t >= t_rec - tol {
            let mode = mode_now(&valves_, locked);
            let (a, fa) = model.accel_force(&x, &d_now, mode);
            let fd = match plant.controller {
                Controller::Passive => 0.0,
                Controller::IdealActive { .. } => fa,
                Controller::OnOff(_) => fd_last,
                Controller::SemiActive { k1, .. } => -k1 * x[1],
            };
            tr.t.push(t);
            tr.yt.push(d_now.y);
            tr.yc.push(x[0]);
            tr.accel.push(a);
            tr.stroke.push(d_now.y - x[0]);
            tr.force.push(fa);
            tr.desired.push(fd);
            tr.pa.push(x[2]);
            tr.pb.push(x[3]);
            k_rec += 1;
        }
        if t >= duration - tol {
            break;
        }
        // 4. next event
        let mut t_next = duration;
        t_next = t_next.min(k_rec as f64 * record_interval);
        if let Some(p) = onoff {
            t_next = t_next.min(k_ctl as f64 * p.period);
        }
        if m_window_start.is_none() {
            t_next = t_next.min(transient);
        }
        for v in &valves_ {
            if let Some(te) = v.next_event() {
                t_next = t_next.min(te);
            }
        }
        if t_next <= t {
            t_next = t + tol.max(f64::EPSILON * t.abs());
        }
        // 5. integrate [t, t_next] in equal RK4 steps
        let n = (((t_next - t) / step) - 1e-9).ceil().max(1.0) as u64;
        let h = (t_next - t) / n as f64;
        let mut t1 = t;
        for j in 0..n {
            let t0 = t1;
            t1 = if j + 1 == n { t_next } else { t0 + h };
            let hh = t1 - t0;
            let mode = mode_now(&valves_, locked);
            let (dm, d1) = cursor.step(t0, t1);
            let k1 = model.deriv(&x, &d_now, mode);
            let k2 = model.deriv(&axpy(&x, 0.5 * hh, &k1), &dm, mode);
            let k3 = model.deriv(&axpy(&x, 0.5 * hh, &k2), &dm, mode);
            let k4 = model.deriv(&axpy(&x, hh, &k3), &d1, mode);
            let vr0 = x[1] - d_now.v;
            for i in 0..NX {
                x[i] += hh / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
            }
            d_now = d1;
            steps += 1;
            if !x.iter().all(|v| v.is_finite()) {
                return Err(SimError::NonFinite { time: t1 });
            }
            if hw.is_some() {
                prange.0 = prange.0.min(x[2]).min(x[3]);
                prange.1 = prange.1.max(x[2]).max(x[3]);
            }
            if lock_up {
                if let Controller::SemiActive { k1: g, .. } = plant.controller {
                    let s = d_now.y - x[0];
                    let f_lock = plant.body.mass * d_now.a - plant.body.passive_force(s, 0.0);
                    let fd = -g * d_now.v;
                    let holds = f_lock * fd >= 0.0 && f_lock.abs() <= fd.abs();
                    if locked {
                        if !holds {
                            locked = false;
                        }
                    } else {
                        let vr1 = x[1] - d_now.v;
                        if vr0 * vr1 <= 0.0 && holds {
                            locked = true;
                            x[1] = d_now.v;
                        }
                    }
                }
            }
        }
        t = t_next;
    }
    let m0 = m_window_start.unwrap_or(0.0);
    Ok(SimResult {
        trace: tr,
        supply_mass: x[4] - m0,
        window: (transient, duration),
        steps,
        valve_transitions: transitions,
        valve_log: log,
        pressure_range: if hw.is_some() {
            prange
        } else {
            (f64::NAN, f64::NAN)
        },
    })
}
