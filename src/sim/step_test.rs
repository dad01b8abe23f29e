//! The open-loop step tests of thesis Sec 3.4 (Figs 3.4.1–3.4.4): a blocked 4-inch cylinder at
//! 4 in nominal height is filled from atmosphere through its supply valve, or exhausted from the
//! supply pressure through its exhaust valve; the valve is commanded at t = 0 and opens after its
//! pure delay. The thesis matched its measurements with an effective orifice area of 0.06 in² and
//! an isothermal chamber (n = 1); those are the defaults here.
use crate::physics::cylinder::{valves, CylinderPair};
use crate::physics::gas::{units, Gas, P_ATM};
use crate::physics::valve::{Valve, ValveTiming};

/// Settings of one step test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepTest {
    /// Supply pressure, psig.
    pub supply_psig: f64,
    /// Filling (true) or exhausting.
    pub filling: bool,
    /// Cylinder bore, m (4 in).
    pub bore: f64,
    /// Nominal height, m (4 in).
    pub height: f64,
    /// Effective orifice area, m² (0.06 in²).
    pub orifice_area: f64,
    /// Valve delays (22 ms / 60 ms measured).
    pub timing: ValveTiming,
    /// Polytropic exponent (1: isothermal, as the thesis's match).
    pub n: f64,
    /// Supply temperature, K.
    pub t_supply: f64,
    /// Simulated time, s.
    pub duration: f64,
    /// RK4 step and record interval, s.
    pub step: f64,
}

impl StepTest {
    /// The thesis's test at `supply_psig`.
    pub fn thesis(supply_psig: f64, filling: bool) -> StepTest {
        StepTest {
            supply_psig,
            filling,
            bore: 4.0 * units::IN,
            height: 4.0 * units::IN,
            orifice_area: 0.06 * units::IN * units::IN,
            timing: ValveTiming::default(),
            n: 1.0,
            t_supply: 530.0 * units::RANKINE,
            duration: 0.5,
            step: 1e-4,
        }
    }
}

/// Gauge pressure trace of a step test: (t s, psig) at every step.
pub fn step_response(s: &StepTest) -> Vec<(f64, f64)> {
    let area = std::f64::consts::PI * s.bore * s.bore / 4.0;
    let cyl = CylinderPair {
        area,
        v0: area * s.height,
        n: s.n,
        p_supply: units::psig(s.supply_psig),
        p_exhaust: P_ATM,
        t_supply: s.t_supply,
        orifice_area: s.orifice_area,
        timing: s.timing,
        gas: Gas::default(),
    };
    let which = if s.filling {
        valves::SUPPLY_A
    } else {
        valves::A_EXHAUST
    };
    let mut valve = Valve::new(s.timing);
    valve.command(0.0, true);
    let mut p = if s.filling { P_ATM } else { cyl.p_supply };
    let pb = cyl.p_supply; // chamber B unused
    let n = (s.duration / s.step).ceil().max(1.0) as usize;
    let h = s.duration / n as f64;
    let mut out = Vec::with_capacity(n + 1);
    let rate = |p: f64, open: bool| {
        let mut o = [false; 4];
        o[which] = open;
        cyl.rates(p, pb, 0.0, 0.0, o).0[0]
    };
    let t_open = valve.next_event().unwrap_or(0.0);
    for i in 0..=n {
        let t = i as f64 * h;
        out.push((t, units::to_psig(p)));
        if i == n {
            break;
        }
        // step to the opening instant exactly, then on
        let t1 = t + h;
        let mut tt = t;
        let mut pieces = vec![];
        if t < t_open && t_open < t1 {
            pieces.push(t_open);
        }
        pieces.push(t1);
        for &te in &pieces {
            valve.update(tt, 1e-12);
            let open = valve.is_open();
            let dt = te - tt;
            let k1 = rate(p, open);
            let k2 = rate(p + 0.5 * dt * k1, open);
            let k3 = rate(p + 0.5 * dt * k2, open);
            let k4 = rate(p + dt * k3, open);
            p += dt / 6.0 * (k1 + 2.0 * (k2 + k3) + k4);
            tt = te;
        }
        valve.update(t1, 1e-12);
    }
    out
}
