//! The thesis's actuator: two equal pneumatic cylinders acting in opposite directions, each
//! chamber filled from the supply and vented to exhaust through its own on-off valve (thesis
//! Sec 2.3, Sec 2.4 eqs 2.4.8–2.4.11, SYS listing, Appendix 2).
//!
//! Sign conventions follow the SYS listing. The stroke is s = Y_t − Y_c (truck minus carbody);
//! chamber A's volume is V_a = V_o − A_p s and chamber B's V_b = V_o + A_p s; the net actuator
//! force on the carbody, positive in +Y_c, is F_a = A_p (P_a − P_b) (eq 2.4.11, twice).
//!
//! Each chamber obeys the polytropic chamber law of [`crate::physics::gas`] (eq 2.4.8):
//! Ṗ = n/V (R T ṁ − P V̇) with the chamber temperature T = T_s (P/P_s)^((n−1)/n); air entering from
//! the supply is at T_s, air leaving is at the chamber temperature (the listing's `Ta`, `Tb`).
//! The orifice flows are eqs 2.4.1–2.4.2 ([`Gas::orifice_mass_flow`]).
use super::gas::Gas;
use super::valve::ValveTiming;

/// Index of each valve in `[supply→A, A→exhaust, supply→B, B→exhaust]`.
pub mod valves {
    /// Supply to chamber A.
    pub const SUPPLY_A: usize = 0;
    /// Chamber A to exhaust.
    pub const A_EXHAUST: usize = 1;
    /// Supply to chamber B.
    pub const SUPPLY_B: usize = 2;
    /// Chamber B to exhaust.
    pub const B_EXHAUST: usize = 3;
}

/// Parameters of the cylinder pair and its valves (SI, absolute pressures).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CylinderPair {
    /// Piston area of each cylinder, m² (4-in bore: 12.57 in², Sec 4.2).
    pub area: f64,
    /// Chamber volume at zero stroke, m³ (V_o of eq 2.4.9).
    pub v0: f64,
    /// Polytropic exponent n of the chamber air (1 isothermal, 1.4 adiabatic).
    pub n: f64,
    /// Supply pressure, Pa absolute.
    pub p_supply: f64,
    /// Exhaust pressure, Pa absolute.
    pub p_exhaust: f64,
    /// Supply stagnation temperature, K.
    pub t_supply: f64,
    /// Effective orifice area of each open valve, m².
    pub orifice_area: f64,
    /// Valve delays.
    pub timing: ValveTiming,
    /// Gas properties.
    pub gas: Gas,
}

/// Mass flows through the four valves, kg/s, positive in the valve's nominal direction.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Flows {
    /// `[supply→A, A→exhaust, supply→B, B→exhaust]`.
    pub w: [f64; 4],
}

impl Flows {
    /// Mass flow drawn from the supply, kg/s (the air the compressor must deliver; reverse flow
    /// into the supply is not credited).
    pub fn supply(&self) -> f64 {
        self.w[valves::SUPPLY_A].max(0.0) + self.w[valves::SUPPLY_B].max(0.0)
    }
}

impl CylinderPair {
    /// Smallest chamber volume used, as a fraction of V_o: the chambers cannot reach zero volume
    /// within the bump-stop travel, but a guard keeps the equations finite on any input.
    pub const MIN_VOLUME_FRACTION: f64 = 0.02;

    /// Chamber volumes (V_a, V_b), m³, at stroke `s` (eq 2.4.9).
    pub fn volumes(&self, s: f64) -> (f64, f64) {
        let vmin = Self::MIN_VOLUME_FRACTION * self.v0;
        (
            (self.v0 - self.area * s).max(vmin),
            (self.v0 + self.area * s).max(vmin),
        )
    }

    /// Net force on the carbody, N (eq 2.4.11 for each cylinder).
    pub fn force(&self, pa: f64, pb: f64) -> f64 {
        self.area * (pa - pb)
    }

    /// Largest force magnitude, N: one chamber at supply, the other at exhaust.
    pub fn max_force(&self) -> f64 {
        self.area * (self.p_supply - self.p_exhaust)
    }

    /// Chamber temperature, K, under the polytropic law.
    pub fn temperature(&self, p: f64) -> f64 {
        self.gas
            .polytropic_temperature(p, self.p_supply, self.t_supply, self.n)
    }

    /// Pressure rates (Ṗ_a, Ṗ_b), Pa/s, and the valve flows, at chamber pressures `pa`, `pb`,
    /// stroke `s` and stroke rate `s_dot`, with the valves open as in `open`.
    pub fn rates(
        &self,
        pa: f64,
        pb: f64,
        s: f64,
        s_dot: f64,
        open: [bool; 4],
    ) -> ([f64; 2], Flows) {
        use valves::*;
        let g = &self.gas;
        let (va, vb) = self.volumes(s);
        let ta = self.temperature(pa);
        let tb = self.temperature(pb);
        let ts = self.t_supply;
        let ae = self.orifice_area;
        let flow = |is_open: bool, p_from: f64, t_from: f64, p_to: f64, t_to: f64| -> f64 {
            if !is_open {
                0.0
            } else if p_from >= p_to {
                g.orifice_mass_flow(ae, p_from, p_to, t_from)
            } else {
                g.orifice_mass_flow(ae, p_from, p_to, t_to)
            }
        };
        let mut w = [0.0; 4];
        w[SUPPLY_A] = flow(open[SUPPLY_A], self.p_supply, ts, pa, ta);
        w[A_EXHAUST] = flow(open[A_EXHAUST], pa, ta, self.p_exhaust, ts);
        w[SUPPLY_B] = flow(open[SUPPLY_B], self.p_supply, ts, pb, tb);
        w[B_EXHAUST] = flow(open[B_EXHAUST], pb, tb, self.p_exhaust, ts);
        // Energy carried in: air entering at its upstream temperature; the polytropic law
        // (eq 2.4.8) books every flow at the chamber temperature, as the listing does.
        let ma = w[SUPPLY_A] - w[A_EXHAUST];
        let mb = w[SUPPLY_B] - w[B_EXHAUST];
        // V̇_a = −A ṡ, V̇_b = +A ṡ
        let dpa = g.chamber_pressure_rate(self.n, pa, va, -self.area * s_dot, ma, ta);
        let dpb = g.chamber_pressure_rate(self.n, pb, vb, self.area * s_dot, mb, tb);
        ([dpa, dpb], Flows { w })
    }
}

#[cfg(test)]
mod tests {
    use super::super::gas::units::*;
    use super::*;

    fn pair() -> CylinderPair {
        let area = std::f64::consts::PI * (2.0 * IN).powi(2);
        CylinderPair {
            area,
            v0: area * 4.0 * IN,
            n: 1.4,
            p_supply: psig(130.0),
            p_exhaust: crate::physics::gas::P_ATM,
            t_supply: 530.0 * RANKINE,
            orifice_area: 0.06 * IN * IN,
            timing: ValveTiming::default(),
            gas: Gas::default(),
        }
    }

    #[test]
    fn closed_valves_and_no_motion_hold_pressure() {
        let c = pair();
        let (d, f) = c.rates(3e5, 5e5, 0.01, 0.0, [false; 4]);
        assert_eq!(d, [0.0, 0.0]);
        assert_eq!(f.supply(), 0.0);
    }

    #[test]
    fn max_force_is_the_thesis_figure() {
        // Sec 4.2: 12.56 in² at 130 psig gives 1634 lbf; three digits quoted.
        let c = pair();
        let f = c.max_force() / LBF;
        assert!((f - 1634.0).abs() / 1634.0 < 2e-3, "{f} lbf");
    }
}
