//! Pneumatic actuator of the Sasaki paper (eqs 10–19): a double-acting cylinder whose head and
//! rod chambers are each charged from the supply or exhausted through a set of PWM solenoid
//! valves; the nonlinear equations and their linearisation live together here.
//!
//! ## Nonlinear model (mean flow over a PWM period)
//!
//! Chamber i (1 = head, area s1; 2 = rod, area s2) has volume V1 = V01 + s1 x, V2 = V02 − s2 x,
//! with x the actuator extension (stroke) from mid-stroke. A valve set of N valves of effective
//! area a_v, run at duty ratio w ∈ [0, 1] of its PWM period, passes on average w times the flow of
//! the fully open set (Sasaki: "mean flow rate of this set is controlled with duty ratio").
//! Charging flows from the supply P_s, discharging to the exhaust P_e, each through the orifice law
//! of [`crate::physics::gas`] (choked and unchoked; Sasaki eq 10 is the choked branch). The
//! chamber pressure obeys [`Gas::chamber_pressure_rate`] (Sasaki eq 11 for n = 1):
//! Ṗ_i = n/V_i (R T_i ṁ_i − P_i V̇_i).
//!
//! ## The equivalent duty (Sasaki's U, eq 13)
//!
//! Sasaki combines the charge law (flow ∝ w·P_s) and the discharge law (flow ∝ w·P_1) into one
//! input U1 = w·P_s (w ≥ 0) or w·P_1 (w < 0), eq 13, so that the pressure rate is linear in U.
//! Here the same idea is made exact for the general orifice law: the input is the *equivalent
//! duty* ν, defined so that the chamber inflow is ṁ_i = ν_i · ṁ_c,i(P_i), where ṁ_c,i is the
//! full-open charging flow at the present chamber pressure. ν ≥ 0 is a charge duty; ν < 0 is
//! realised by the discharge valves at duty w_d = −ν ṁ_c/ṁ_d ≤ 1, where ṁ_d is the full-open
//! exhaust flow. The inflow is then exactly linear in ν, and ν's range is
//! [−ṁ_d(P)/ṁ_c(P), 1] ([`PneumaticActuator::equivalent_duty_range`]).
//!
//! ## Linearisation (Sasaki eqs 15–19)
//!
//! The force is f = (P1 − P_e) s1 − (P2 − P_e) s2 (atmosphere on the rod cross-section). At
//! mid-stroke with the balancing pressures (P10 − P_e) s1 = (P20 − P_e) s2 (f = 0, Sasaki's
//! "balancing pressure" that cancels the 7th and 8th terms of eq 15), ν = 0 and ẋ = 0:
//!
//! ```text
//!   ḟ = b1 ν1 − b2 ν2 − k_p ẋ
//!   b1 = n R T1 ṁ_c,1(P10) s1 / V01,   b2 = n R T2 ṁ_c,2(P20) s2 / V02,
//!   k_p = n (P10 s1² / V01 + P20 s2² / V02)
//! ```
//!
//! and ∂ḟ/∂x = ∂ḟ/∂P_i = 0 there, so one force state per actuator is exact to first order (the
//! paper's 17-state model). The combined input of the 3-input model drives the head with ν and the
//! rod with −ν (charge one side while discharging the other): ḟ = (b1 + b2) ν − k_p ẋ.
use super::gas::Gas;
use crate::model::vehicle::PneumaticFile;

/// A pneumatic actuator's parameters in SI (see [`PneumaticFile`] for each field's meaning).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PneumaticActuator {
    /// Head area s1, m².
    pub s1: f64,
    /// Rod area s2, m².
    pub s2: f64,
    /// Head volume at mid-stroke, m³.
    pub v01: f64,
    /// Rod volume at mid-stroke, m³.
    pub v02: f64,
    /// Supply pressure, Pa (abs).
    pub ps: f64,
    /// Exhaust pressure, Pa (abs).
    pub pe: f64,
    /// Head pressure at mid-stroke, Pa (abs).
    pub p10: f64,
    /// Supply temperature, K.
    pub t0: f64,
    /// Polytropic exponent of the chambers.
    pub n: f64,
    /// Effective area of the fully open valve set (all valves), m².
    pub set_area: f64,
    /// Gas law.
    pub gas: Gas,
}

/// Linearised actuator: ḟ = b_head ν1 − b_rod ν2 − k_p ẋ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PneumaticLinear {
    /// ∂ḟ/∂ν1, N/s per unit equivalent duty.
    pub b_head: f64,
    /// −∂ḟ/∂ν2, N/s per unit equivalent duty.
    pub b_rod: f64,
    /// −∂ḟ/∂ẋ, the pneumatic spring rate, N/m.
    pub k_p: f64,
}

impl PneumaticActuator {
    /// From the file's parameters.
    pub fn from_file(p: &PneumaticFile) -> Self {
        PneumaticActuator {
            s1: p.head_area.value,
            s2: p.rod_area.value,
            v01: p.head_volume.value,
            v02: p.rod_volume.value,
            ps: p.supply_pressure.value,
            pe: p.exhaust_pressure.value,
            p10: p.head_pressure.value,
            t0: p.temperature.value,
            n: p.polytropic_exponent.value,
            set_area: p.valves_per_set as f64 * p.valve_area.value,
            gas: Gas::default(),
        }
    }

    /// Rod pressure at mid-stroke from the force balance (P20 − Pe) s2 = (P10 − Pe) s1.
    pub fn p20(&self) -> f64 {
        self.pe + (self.p10 - self.pe) * self.s1 / self.s2
    }

    /// Chamber air temperature at pressure p (polytropic law referred to the supply).
    pub fn temperature(&self, p: f64) -> f64 {
        self.gas.polytropic_temperature(p, self.ps, self.t0, self.n)
    }

    /// Full-open charging mass flow into a chamber at pressure p, kg/s (≥ 0).
    pub fn charge_flow(&self, p: f64) -> f64 {
        self.gas
            .orifice_mass_flow(self.set_area, self.ps, p, self.t0)
            .max(0.0)
    }

    /// Full-open exhaust mass flow out of a chamber at pressure p, kg/s (≥ 0).
    pub fn discharge_flow(&self, p: f64) -> f64 {
        self.gas
            .orifice_mass_flow(self.set_area, p, self.pe, self.temperature(p))
            .max(0.0)
    }

    /// The range [ν_min, 1] of the equivalent duty at chamber pressure p.
    pub fn equivalent_duty_range(&self, p: f64) -> (f64, f64) {
        let c = self.charge_flow(p);
        if c <= 0.0 {
            return (-f64::INFINITY, 0.0);
        }
        (-self.discharge_flow(p) / c, 1.0)
    }

    /// Valve duties (charge, discharge), each in [0, 1], that realise equivalent duty ν at p
    /// (clipped to what the valves can do).
    pub fn valve_duties(&self, nu: f64, p: f64) -> (f64, f64) {
        if nu >= 0.0 {
            (nu.min(1.0), 0.0)
        } else {
            let d = self.discharge_flow(p);
            if d <= 0.0 {
                return (0.0, 0.0);
            }
            (0.0, (-nu * self.charge_flow(p) / d).min(1.0))
        }
    }

    /// Net mass inflow of a chamber at pressure p for valve duties (charge w_c, discharge w_d).
    pub fn chamber_inflow(&self, p: f64, w_charge: f64, w_discharge: f64) -> f64 {
        w_charge * self.charge_flow(p) - w_discharge * self.discharge_flow(p)
    }

    /// Nonlinear right-hand side: pressure rates (Ṗ1, Ṗ2) for pressures (p1, p2), extension x,
    /// extension rate ẋ and equivalent duties (ν1, ν2) — exactly linear in ν (see module docs).
    pub fn pressure_rates(
        &self,
        p1: f64,
        p2: f64,
        x: f64,
        xdot: f64,
        nu1: f64,
        nu2: f64,
    ) -> (f64, f64) {
        let v1 = self.v01 + self.s1 * x;
        let v2 = self.v02 - self.s2 * x;
        let m1 = nu1 * self.charge_flow(p1);
        let m2 = nu2 * self.charge_flow(p2);
        let d1 = self.gas.chamber_pressure_rate(
            self.n,
            p1,
            v1,
            self.s1 * xdot,
            m1,
            self.temperature(p1),
        );
        let d2 = self.gas.chamber_pressure_rate(
            self.n,
            p2,
            v2,
            -self.s2 * xdot,
            m2,
            self.temperature(p2),
        );
        (d1, d2)
    }

    /// Actuator force f = (P1 − Pe) s1 − (P2 − Pe) s2, N (pushing the extension).
    pub fn force(&self, p1: f64, p2: f64) -> f64 {
        (p1 - self.pe) * self.s1 - (p2 - self.pe) * self.s2
    }

    /// Force rate of the nonlinear model, ḟ = s1 Ṗ1 − s2 Ṗ2.
    pub fn force_rate(&self, p1: f64, p2: f64, x: f64, xdot: f64, nu1: f64, nu2: f64) -> f64 {
        let (d1, d2) = self.pressure_rates(p1, p2, x, xdot, nu1, nu2);
        self.s1 * d1 - self.s2 * d2
    }

    /// Analytic linearisation about mid-stroke, balancing pressures, ν = 0, ẋ = 0.
    pub fn linearise(&self) -> PneumaticLinear {
        let (p10, p20) = (self.p10, self.p20());
        let rt1 = self.gas.r * self.temperature(p10);
        let rt2 = self.gas.r * self.temperature(p20);
        PneumaticLinear {
            b_head: self.n * rt1 * self.charge_flow(p10) * self.s1 / self.v01,
            b_rod: self.n * rt2 * self.charge_flow(p20) * self.s2 / self.v02,
            k_p: self.n * (p10 * self.s1 * self.s1 / self.v01 + p20 * self.s2 * self.s2 / self.v02),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn act(n: f64) -> PneumaticActuator {
        PneumaticActuator {
            s1: 0.0177,
            s2: 0.0164,
            v01: 6.8e-3,
            v02: 6.6e-3,
            ps: 8.0e5,
            pe: 1.013e5,
            p10: 4.5e5,
            t0: 293.15,
            n,
            set_area: 1.2e-4,
            gas: Gas::default(),
        }
    }

    /// Analytic linearisation = central finite-difference Jacobian of the nonlinear force rate.
    ///
    /// Tolerance: the central difference's truncation error is h²/6 · |∂³ḟ| ≤ h²/6 · |∂ḟ|/s³
    /// for a variable with natural scale s (the function is smooth on that scale); with h = 1e-5·s
    /// the relative error bound is ~2e-11, and rounding adds ε·|ḟ|/h ≈ 1e-11 relative. 1e-8
    /// relative covers both with margin.
    #[test]
    fn linearisation_matches_finite_difference() {
        for n in [1.0, 1.2, 1.4] {
            let a = act(n);
            let lin = a.linearise();
            let (p10, p20) = (a.p10, a.p20());
            let f = |x: f64, xd: f64, n1: f64, n2: f64| a.force_rate(p10, p20, x, xd, n1, n2);
            let cd = |g: &dyn Fn(f64) -> f64, s: f64| {
                let h = 1e-5 * s;
                (g(h) - g(-h)) / (2.0 * h)
            };
            let d_nu1 = cd(&|h| f(0.0, 0.0, h, 0.0), 1.0);
            let d_nu2 = cd(&|h| f(0.0, 0.0, 0.0, h), 1.0);
            let d_xd = cd(&|h| f(0.0, h, 0.0, 0.0), 0.1);
            let d_x = cd(&|h| f(h, 0.0, 0.0, 0.0), 0.05);
            let d_p1 = cd(&|h| a.force_rate(p10 + h, p20, 0.0, 0.0, 0.0, 0.0), 1e5);
            let rel = |x: f64, y: f64| (x - y).abs() / y.abs().max(1e-300);
            assert!(
                rel(d_nu1, lin.b_head) < 1e-8,
                "n={n}: {d_nu1} vs {}",
                lin.b_head
            );
            assert!(
                rel(d_nu2, -lin.b_rod) < 1e-8,
                "n={n}: {d_nu2} vs {}",
                -lin.b_rod
            );
            assert!(rel(d_xd, -lin.k_p) < 1e-8, "n={n}: {d_xd} vs {}", -lin.k_p);
            assert!(
                d_x.abs() < 1e-8 * lin.k_p,
                "∂ḟ/∂x = {d_x} should vanish at ẋ = 0, ν = 0"
            );
            assert!(
                d_p1.abs() < 1e-12 * lin.b_head,
                "∂ḟ/∂P1 = {d_p1} should vanish"
            );
        }
    }

    /// At the balancing pressures the actuator gives no force.
    #[test]
    fn balancing_pressure_gives_zero_force() {
        let a = act(1.0);
        assert!(a.force(a.p10, a.p20()).abs() < 1e-9);
    }

    /// Valve duties realise the requested equivalent duty exactly inside its range.
    #[test]
    fn valve_duties_realise_equivalent_duty() {
        let a = act(1.0);
        let p = 4.0e5;
        let (lo, hi) = a.equivalent_duty_range(p);
        assert!(lo < 0.0 && hi == 1.0);
        for nu in [0.7, 0.2, -0.1, 0.5 * lo] {
            let (wc, wd) = a.valve_duties(nu, p);
            let m = a.chamber_inflow(p, wc, wd);
            assert!(
                (m - nu * a.charge_flow(p)).abs() < 1e-12 * a.charge_flow(p),
                "ν={nu}"
            );
        }
    }
}
