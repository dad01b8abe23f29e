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
        self.rates_with(&self.constants(), pa, pb, s, s_dot, open)
    }

    /// Constants of [`CylinderPair::rates_with`], computed once per run.
    pub fn constants(&self) -> CylinderConstants {
        let fc = self.gas.flow_constants();
        CylinderConstants {
            fc,
            qe: (self.p_exhaust / self.p_supply).powf(fc.inv_k),
            supply_coef: self.orifice_area * self.p_supply / (self.gas.r * self.t_supply).sqrt(),
            adiabatic: (self.n - self.gas.k).abs() < 1e-12,
        }
    }

    /// [`CylinderPair::rates`] with constants computed once by the caller. The same equations;
    /// for speed each chamber computes one power q = (P/P_s)^(1/k) and shares it between the
    /// supply-valve flow (ratio P/P_s), the exhaust-valve flow (ratio P_e/P = (P_e/P_s)/(P/P_s),
    /// so q_e/q) and, when n = k, the chamber temperature T_s (P/P_s)^((k−1)/k) = T_s (P/P_s)/q.
    /// Reverse flows (a chamber above supply or below exhaust) take the general formula.
    #[inline]
    pub fn rates_with(
        &self,
        cc: &CylinderConstants,
        pa: f64,
        pb: f64,
        s: f64,
        s_dot: f64,
        open: [bool; 4],
    ) -> ([f64; 2], Flows) {
        use valves::*;
        let g = &self.gas;
        let fc = &cc.fc;
        let (va, vb) = self.volumes(s);
        let ts = self.t_supply;
        let ae = self.orifice_area;
        let ps = self.p_supply;
        let pe = self.p_exhaust;
        // one chamber: (temperature, supply-valve flow, exhaust-valve flow)
        let chamber = |p: f64, sup: bool, exh: bool| -> (f64, f64, f64) {
            if !sup && !exh {
                return (ts, 0.0, 0.0);
            }
            let x = p / ps;
            let q = if x > 0.0 && x <= 1.0 {
                x.powf(fc.inv_k)
            } else {
                f64::NAN
            };
            let t = if self.n == 1.0 {
                ts
            } else if cc.adiabatic && q.is_finite() {
                ts * x / q
            } else {
                self.temperature(p)
            };
            let w_sup = if !sup {
                0.0
            } else if p < ps && q.is_finite() {
                cc.supply_coef * fc.flow_function_q(x, q)
            } else {
                fc.orifice_mass_flow(ae, ps, p, if ps >= p { ts } else { t })
            };
            let w_exh = if !exh {
                0.0
            } else if p > pe && q.is_finite() {
                let r = pe / p;
                ae * p / (g.r * t).sqrt() * fc.flow_function_q(r, cc.qe / q)
            } else {
                fc.orifice_mass_flow(ae, p, pe, if p >= pe { t } else { ts })
            };
            (t, w_sup, w_exh)
        };
        let (ta, wsa, wae) = chamber(pa, open[SUPPLY_A], open[A_EXHAUST]);
        let (tb, wsb, wbe) = chamber(pb, open[SUPPLY_B], open[B_EXHAUST]);
        let mut w = [0.0; 4];
        w[SUPPLY_A] = wsa;
        w[A_EXHAUST] = wae;
        w[SUPPLY_B] = wsb;
        w[B_EXHAUST] = wbe;
        // the polytropic law (eq 2.4.8) books every flow at the chamber temperature, as the
        // listing does
        let ma = w[SUPPLY_A] - w[A_EXHAUST];
        let mb = w[SUPPLY_B] - w[B_EXHAUST];
        // V̇_a = −A ṡ, V̇_b = +A ṡ
        let dpa = g.chamber_pressure_rate(self.n, pa, va, -self.area * s_dot, ma, ta);
        let dpb = g.chamber_pressure_rate(self.n, pb, vb, self.area * s_dot, mb, tb);
        ([dpa, dpb], Flows { w })
    }

    /// Reference form of [`CylinderPair::rates_with`]: every flow by the general orifice law and
    /// every temperature by its own power (used by tests to check the fast path).
    pub fn rates_reference(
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
        let ma = w[SUPPLY_A] - w[A_EXHAUST];
        let mb = w[SUPPLY_B] - w[B_EXHAUST];
        let dpa = g.chamber_pressure_rate(self.n, pa, va, -self.area * s_dot, ma, ta);
        let dpb = g.chamber_pressure_rate(self.n, pb, vb, self.area * s_dot, mb, tb);
        ([dpa, dpb], Flows { w })
    }
}

/// Per-run constants of the cylinder pair's fast right-hand side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CylinderConstants {
    /// Orifice-law constants.
    pub fc: crate::physics::gas::FlowConstants,
    /// (P_e/P_s)^(1/k).
    pub qe: f64,
    /// A_e P_s / √(R T_s), kg/s per unit Ψ of the supply valves.
    pub supply_coef: f64,
    /// n = k (the temperature shares the flow's power).
    pub adiabatic: bool,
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
    fn fast_rates_match_reference() {
        for n in [1.0, 1.2, 1.4] {
            let mut c = pair();
            c.n = n;
            let ps = c.p_supply;
            for &pa in &[0.9e5, 1.2e5, 3e5, 6e5, 9.9e5, 1.1e6] {
                for &pb in &[1.0e5, 2e5, 5e5, 9e5] {
                    for &open in &[
                        [true, false, false, true],
                        [false, true, true, false],
                        [true, true, true, true],
                    ] {
                        let (d1, f1) = c.rates(pa, pb, 0.01, 0.05, open);
                        let (d2, f2) = c.rates_reference(pa, pb, 0.01, 0.05, open);
                        for i in 0..2 {
                            // the two forms differ by rounding of equal powers: 1e-12 relative
                            assert!(
                                (d1[i] - d2[i]).abs() <= 1e-12 * (d2[i].abs() + ps),
                                "n {n} pa {pa} pb {pb}: {d1:?} vs {d2:?}"
                            );
                        }
                        for i in 0..4 {
                            assert!(
                                (f1.w[i] - f2.w[i]).abs() <= 1e-12 * (f2.w[i].abs() + 1e-6),
                                "{f1:?} vs {f2:?}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn max_force_is_the_thesis_figure() {
        // Sec 4.2: 12.56 in² at 130 psig gives 1634 lbf; three digits quoted.
        let c = pair();
        let f = c.max_force() / LBF;
        assert!((f - 1634.0).abs() / 1634.0 < 2e-3, "{f} lbf");
    }
}
