//! PWM solenoid valve set of Sasaki, Kamoshita & Enomoto (IEEE 1994), Figs 2 and 4: N on/off
//! solenoid valves in parallel on a common header, each pulse-width modulated with period
//! T_pwm (Sasaki: "toggled ON and OFF in about 50 ms"), driven "in cyclic sequence" so that the
//! controller can update the set every control period T_c = T_pwm / N ("about 17 ms" for N = 3).
//!
//! ## Interpretation of Sasaki's Fig 4 rule (documented choice)
//!
//! Sasaki: "When flow rate is larger than 1/3 of full rate, the valve driven in next turn is
//! opened in one control period." The paper gives no more detail; this module implements the
//! following sequence, which reduces to a staggered PWM of duty w on every valve when the
//! command is constant, and is exact per control period when it is not.
//!
//! Control instants t_k (one call of [`PwmValveSet::command`] each, nominally T_c apart). The
//! valve *in turn* in period k is j_k = k mod N (k counts the calls from 0). A commanded duty
//! w_k ∈ [0, 1] of the whole set is split as w_k N = m + r, m = ⌊w_k N⌋, r ∈ [0, 1). Valve v has
//! *age* a = (k − v) mod N (0 = in turn, 1 = the one that was in turn one period ago, …). Its
//! electrical command over [t_k, t_k + T_c) is
//!
//! ```text
//!   age a < m            : ON for the whole control period
//!   age a = m (if m < N) : ON on [t_k, t_k + r T_c), then OFF        (the fractional valve)
//!   otherwise            : OFF
//! ```
//!
//! So ⌊wN⌋ valves are open for the whole period and one more for the fraction r — open area
//! w·N·a_v on average over every control period when the delays are zero (property (a)). For
//! w < 1/N (m = 0) the valve in turn alone is pulsed, for w T_pwm, at the start of its slot; for
//! w ≥ 1/N the valve in turn stays open the whole control period (Sasaki's rule). Under a
//! constant w each valve sees, from its turn on, m full periods and then the fraction r: one
//! pulse of width (m + r) T_c = w T_pwm every T_pwm, the N valves offset by T_c — Sasaki's
//! cyclic PWM. The command is a zero-order hold over the control period (property (b)). The
//! rule makes no reference to earlier periods, so the very first period already looks like the
//! steady pattern: the fractional valve (age m) opens at t_0 as if finishing a previous pulse.
//!
//! ## Delays (documented semantics)
//!
//! Each valve is a pure, edge-dependent transport delay: an electrical ON edge at t opens the
//! valve at t + t_on; an OFF edge at t closes it at t + t_off. When a later edge would take
//! effect no later than a pending earlier one (a pulse shorter than t_on − t_off, or a gap
//! shorter than t_off − t_on), the later edge wins: the pending transition is cancelled and the
//! valve never makes that excursion (a solenoid released before its armature has moved does not
//! open; one re-energised before it has dropped does not close). Consequently the physical
//! state is piecewise constant with switching instants at {t_k, t_k + r_k T_c} + {t_on, t_off}.
//!
//! ## Mean area under a constant command (closed form, derived)
//!
//! Each valve's electrical pulse of width w T_pwm becomes a physical pulse of width
//! w T_pwm + t_off − t_on; it vanishes when that is ≤ 0 and the gap vanishes when
//! (1 − w) T_pwm ≤ t_off − t_on. Hence, with δ = (t_off − t_on)/T_pwm and A_full = N a_v,
//!
//! ```text
//!   mean_area(w) = 0                              for w ≤ 0
//!                = A_full · clamp(w + δ, 0, 1)    for 0 < w < 1
//!                = A_full                          for w ≥ 1
//! ```
//!
//! With the Sasaki-model values (t_on 20 ms, t_off 12 ms, T_pwm 50 ms: δ = −0.16) duties below
//! 0.16 pass no air at all — a dead zone the linear model does not have.
use crate::model::vehicle::PneumaticFile;

/// Invalid parameters or commands of a [`PwmValveSet`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PwmError {
    /// A parameter is out of range.
    #[error("PWM valve set: {field} = {value} is invalid ({expected})")]
    Parameter {
        /// Field name.
        field: &'static str,
        /// Value found.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// A command time or duty is NaN or infinite.
    #[error("PWM valve set: command at t = {t} with duty {w} is not finite")]
    NonFinite {
        /// Time of the command, s.
        t: f64,
        /// Duty of the command.
        w: f64,
    },
    /// A command came before the end of the previous control period.
    #[error(
        "PWM valve set: command at t = {t} s is earlier than the next control instant {earliest} s"
    )]
    TooEarly {
        /// Time of the command, s.
        t: f64,
        /// Earliest allowed time, s.
        earliest: f64,
    },
}

/// Parameters of a valve set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PwmValveParams {
    /// Number of valves N in parallel (Sasaki: 3).
    pub valves: usize,
    /// Effective orifice area of one valve a_v, m².
    pub valve_area: f64,
    /// PWM period T_pwm of each valve, s (Sasaki: 50 ms).
    pub pwm_period: f64,
    /// Pure opening delay t_on, s (≥ 0).
    pub opening_delay: f64,
    /// Pure closing delay t_off, s (≥ 0).
    pub closing_delay: f64,
}

impl PwmValveParams {
    /// From a model file's pneumatic parameters.
    pub fn from_file(p: &PneumaticFile) -> Self {
        PwmValveParams {
            valves: p.valves_per_set,
            valve_area: p.valve_area.value,
            pwm_period: p.pwm_period.value,
            opening_delay: p.opening_delay.value,
            closing_delay: p.closing_delay.value,
        }
    }

    /// Control period T_c = T_pwm / N, s.
    pub fn control_period(&self) -> f64 {
        self.pwm_period / self.valves as f64
    }

    /// Area of the fully open set N a_v, m².
    pub fn full_area(&self) -> f64 {
        self.valves as f64 * self.valve_area
    }

    /// Closed-form mean open area under a constant duty w in steady state (module docs), m².
    /// w is clamped to [0, 1]; NaN gives 0.
    pub fn mean_area(&self, w: f64) -> f64 {
        if w.is_nan() || w <= 0.0 {
            return 0.0;
        }
        if w >= 1.0 {
            return self.full_area();
        }
        let delta = (self.closing_delay - self.opening_delay) / self.pwm_period;
        self.full_area() * (w + delta).clamp(0.0, 1.0)
    }

    fn validate(&self) -> Result<(), PwmError> {
        let bad = |field, value, expected| {
            Err(PwmError::Parameter {
                field,
                value,
                expected,
            })
        };
        if self.valves == 0 {
            return bad("valves", 0.0, "at least one valve");
        }
        if !(self.valve_area.is_finite() && self.valve_area > 0.0) {
            return bad("valve_area", self.valve_area, "finite and > 0 m^2");
        }
        if !(self.pwm_period.is_finite() && self.pwm_period > 0.0) {
            return bad("pwm_period", self.pwm_period, "finite and > 0 s");
        }
        if !(self.opening_delay.is_finite() && self.opening_delay >= 0.0) {
            return bad("opening_delay", self.opening_delay, "finite and >= 0 s");
        }
        if !(self.closing_delay.is_finite() && self.closing_delay >= 0.0) {
            return bad("closing_delay", self.closing_delay, "finite and >= 0 s");
        }
        Ok(())
    }
}

/// One valve: its physical state as of the last command and its pending transitions
/// (effective time, new state), sorted by time and alternating in state.
#[derive(Debug, Clone, PartialEq)]
struct Valve {
    open: bool,
    pending: Vec<(f64, bool)>,
}

impl Valve {
    fn state_at(&self, t: f64) -> bool {
        let mut s = self.open;
        for &(te, ns) in &self.pending {
            if te <= t {
                s = ns;
            } else {
                break;
            }
        }
        s
    }

    /// Issue an electrical edge to state `on` at time t (delays applied; later edge wins).
    fn edge(&mut self, t: f64, on: bool, p: &PwmValveParams) {
        let te = t + if on { p.opening_delay } else { p.closing_delay };
        self.pending.retain(|&(tp, _)| tp < te);
        let last = self.pending.last().map_or(self.open, |&(_, s)| s);
        if last != on {
            self.pending.push((te, on));
        }
    }

    /// Apply every transition that has taken effect by time t.
    fn settle(&mut self, t: f64) {
        let n = self.pending.iter().take_while(|&&(te, _)| te <= t).count();
        if n > 0 {
            self.open = self.pending[n - 1].1;
            self.pending.drain(..n);
        }
    }
}

/// Sasaki's PWM solenoid valve set (module docs): valve states, pending delayed transitions,
/// and the cyclic sequence counter.
#[derive(Debug, Clone, PartialEq)]
pub struct PwmValveSet {
    params: PwmValveParams,
    valves: Vec<Valve>,
    /// Electrical command of each valve as last issued.
    electrical: Vec<bool>,
    /// Number of commands so far (the valve in turn is `count mod N`).
    count: u64,
    /// Time of the last command, s.
    last_command: Option<f64>,
}

impl PwmValveSet {
    /// A closed set; the first command is period k = 0 with valve 0 in turn.
    pub fn new(params: PwmValveParams) -> Result<Self, PwmError> {
        params.validate()?;
        Ok(PwmValveSet {
            params,
            valves: vec![
                Valve {
                    open: false,
                    pending: Vec::new(),
                };
                params.valves
            ],
            electrical: vec![false; params.valves],
            count: 0,
            last_command: None,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &PwmValveParams {
        &self.params
    }

    /// The valve in turn at the next command (k mod N).
    pub fn valve_in_turn(&self) -> usize {
        (self.count % self.params.valves as u64) as usize
    }

    /// Earliest time of the next command (last command + T_c), or None before the first.
    pub fn next_control_instant(&self) -> Option<f64> {
        self.last_command.map(|t| t + self.params.control_period())
    }

    /// Command duty w of the whole set for the control period starting at t (zero-order hold
    /// until the next command). w is clamped to [0, 1]. Commands must come at least T_c apart
    /// (a relative slack of 1e-9 T_c is allowed for rounding of the caller's clock); a later
    /// command simply holds the previous period's final valve states longer.
    pub fn command(&mut self, t: f64, w: f64) -> Result<(), PwmError> {
        if !t.is_finite() || !w.is_finite() {
            return Err(PwmError::NonFinite { t, w });
        }
        let tc = self.params.control_period();
        if let Some(t_prev) = self.last_command {
            let earliest = t_prev + tc;
            if t < earliest - 1e-9 * tc {
                return Err(PwmError::TooEarly { t, earliest });
            }
        }
        let n = self.params.valves;
        let w = w.clamp(0.0, 1.0);
        let wn = w * n as f64;
        let m = (wn.floor() as usize).min(n);
        let r = if m == n { 0.0 } else { wn - m as f64 };
        let k = (self.count % n as u64) as usize;
        for v in 0..n {
            self.valves[v].settle(t);
            let age = (k + n - v) % n;
            let (start_on, off_at) = if age < m {
                (true, None)
            } else if age == m && m < n && r > 0.0 {
                (true, Some(t + r * tc))
            } else {
                (false, None)
            };
            if start_on != self.electrical[v] {
                self.valves[v].edge(t, start_on, &self.params);
                self.electrical[v] = start_on;
            }
            if let Some(t_off) = off_at {
                self.valves[v].edge(t_off, false, &self.params);
                self.electrical[v] = false;
            }
        }
        self.count += 1;
        self.last_command = Some(t);
        Ok(())
    }

    /// Whether valve i is physically open at time t (false for i ≥ N). Times before the last
    /// command are answered with the state at the last command (the past is forgotten).
    pub fn valve_open(&self, i: usize, t: f64) -> bool {
        let t = self.clamp_time(t);
        self.valves.get(i).is_some_and(|v| v.state_at(t))
    }

    /// Number of valves physically open at time t.
    pub fn open_count(&self, t: f64) -> usize {
        let t = self.clamp_time(t);
        self.valves.iter().filter(|v| v.state_at(t)).count()
    }

    /// Physically open area at time t, m² (right-continuous: a valve switching at t counts in
    /// its new state).
    pub fn open_area(&self, t: f64) -> f64 {
        self.open_count(t) as f64 * self.params.valve_area
    }

    /// Earliest physical switching instant strictly after t among the transitions already
    /// scheduled, or None. Commands not yet issued are not known: an integrator also stops at
    /// [`PwmValveSet::next_control_instant`].
    pub fn next_event_after(&self, t: f64) -> Option<f64> {
        self.valves
            .iter()
            .filter_map(|v| v.pending.iter().map(|&(te, _)| te).find(|&te| te > t))
            .min_by(f64::total_cmp)
    }

    fn clamp_time(&self, t: f64) -> f64 {
        match self.last_command {
            Some(tl) if t.is_nan() || t < tl => tl,
            _ => t,
        }
    }
}
