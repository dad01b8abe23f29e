//! Compressible air: orifice mass flow and chamber pressure dynamics.
//!
//! The single home of the gas equations used by both pneumatic actuator models (the Sasaki
//! PWM-valve actuator, `physics::pneumatic`, and the thesis's on-off valve cylinders, `sim`).
//!
//! ## Orifice flow (thesis eqs 2.4.1–2.4.2; Sasaki eq 10)
//!
//! Isentropic flow of an ideal gas through an orifice of effective area `A_e` (the discharge
//! coefficient folded in), upstream stagnation state `(P_u, T_u)`, downstream pressure `P_d`,
//! pressure ratio `r = P_d/P_u`:
//!
//! ```text
//!   ṁ = A_e P_u / sqrt(R T_u) · Ψ(r)
//!   Ψ(r) = sqrt( 2k/(k−1) · (r^(2/k) − r^((k+1)/k)) )           r ≥ r*   (unchoked)
//!   Ψ(r) = sqrt(k) · (2/(k+1))^((k+1)/(2(k−1)))                  r < r*   (choked)
//!   r* = (2/(k+1))^(k/(k−1)) = 0.5283 for k = 1.4
//! ```
//!
//! The thesis writes the same law in weight flow, ẇ = C₁ A_e (P_u/√T_u) r^(1/k) √(1 − r^((k−1)/k)),
//! with C₁ = 2.06 °R^½/s and, choked, ẇ = C₂ A_e P_u/√T_u with C₂ = 0.532 (its FLOW listing; the
//! text prints 0.535). Since r^(1/k)·√(1 − r^((k−1)/k)) = √(r^(2/k) − r^((k+1)/k)), the two agree
//! with C₁ = g·√(2k/((k−1) g R)) and C₂ = g·√(k/(g R))·(2/(k+1))^((k+1)/(2(k−1))); a test checks
//! that the SI form reproduces the thesis's constants. Sasaki's eq 10 ("if p_s/p_d > 1.89, Q = w k
//! s₀ p_s") is the choked branch (1/0.5283 = 1.893) scaled by the valve's duty ratio w.
//!
//! ## Chamber (thesis eq 2.4.8; Sasaki eqs 11–14)
//!
//! A chamber of volume V holding air at pressure P, with net inflow ṁ of air at supply temperature
//! and a polytropic law P ρ^(−n) = const relating its temperature to its pressure,
//! T = T_s (P/P_s)^((n−1)/n):
//!
//! ```text
//!   Ṗ = n/V · ( R T ṁ − P V̇ )
//! ```
//!
//! n = 1 is isothermal (Sasaki's "constant temperature" and the thesis's step-test fit), n = k
//! adiabatic (the thesis's SYS listing). The OCR of eq 2.4.8 prints the temperature ratio as
//! (P_s/P)^((n−1)/n); the listing's `Ta = (Pa/Ps)**(1-1/k)*Ts` is the physically right form and is
//! the one used here.

/// Specific gas constant of dry air, J/(kg·K) (ISO 2533 value 287.05).
pub const R_AIR: f64 = 287.05;
/// Ratio of specific heats of air.
pub const K_AIR: f64 = 1.4;
/// Standard atmosphere, Pa.
pub const P_ATM: f64 = 101_325.0;
/// Standard gravity, m/s².
pub const G0: f64 = 9.806_65;

/// Gas properties used by the flow and chamber laws.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gas {
    /// Specific gas constant, J/(kg·K).
    pub r: f64,
    /// Ratio of specific heats (isentropic exponent of the orifice flow).
    pub k: f64,
}

impl Default for Gas {
    fn default() -> Self {
        Gas { r: R_AIR, k: K_AIR }
    }
}

impl Gas {
    /// Critical pressure ratio r* = (2/(k+1))^(k/(k−1)); below it the orifice is choked.
    pub fn critical_ratio(&self) -> f64 {
        (2.0 / (self.k + 1.0)).powf(self.k / (self.k - 1.0))
    }

    /// Flow function Ψ(r) for a downstream/upstream pressure ratio 0 ≤ r ≤ 1 (clamped).
    pub fn flow_function(&self, r: f64) -> f64 {
        self.flow_constants().flow_function(r)
    }

    /// The constants of the flow law for this gas, computed once (for inner loops).
    pub fn flow_constants(&self) -> FlowConstants {
        let k = self.k;
        FlowConstants {
            critical_ratio: self.critical_ratio(),
            choked: k.sqrt() * (2.0 / (k + 1.0)).powf((k + 1.0) / (2.0 * (k - 1.0))),
            inv_k: 1.0 / k,
            c: 2.0 * k / (k - 1.0),
            r: self.r,
        }
    }

    /// Derivative dΨ/dr (zero on the choked branch; infinite slope at r = 1 is returned as the
    /// finite one-sided limit of the formula, which diverges — callers linearise away from r = 1).
    pub fn flow_function_slope(&self, r: f64) -> f64 {
        let k = self.k;
        if r < self.critical_ratio() || r >= 1.0 {
            return 0.0;
        }
        let s = r.powf(2.0 / k) - r.powf((k + 1.0) / k);
        let ds = (2.0 / k) * r.powf(2.0 / k - 1.0) - ((k + 1.0) / k) * r.powf(1.0 / k);
        let c = 2.0 * k / (k - 1.0);
        0.5 * c * ds / (c * s).sqrt()
    }

    /// Mass flow (kg/s) through an orifice of effective area `area` (m²) from the side at `p1` to
    /// the side at `p2` (Pa); the upstream side is whichever pressure is higher, with stagnation
    /// temperature `t_up` (K) of that side. Positive when air flows from 1 to 2.
    pub fn orifice_mass_flow(&self, area: f64, p1: f64, p2: f64, t_up: f64) -> f64 {
        self.flow_constants().orifice_mass_flow(area, p1, p2, t_up)
    }

    /// Temperature of chamber air under the polytropic law T = T_s (P/P_s)^((n−1)/n).
    pub fn polytropic_temperature(&self, p: f64, p_s: f64, t_s: f64, n: f64) -> f64 {
        if n == 1.0 {
            t_s
        } else {
            t_s * (p / p_s).powf((n - 1.0) / n)
        }
    }

    /// Chamber pressure rate Ṗ = n/V (R T ṁ − P V̇) (Pa/s), with ṁ the net inflow (kg/s), V the
    /// volume (m³), V̇ its rate (m³/s) and T the temperature (K) of the air entering.
    pub fn chamber_pressure_rate(
        &self,
        n: f64,
        p: f64,
        v: f64,
        v_dot: f64,
        m_dot: f64,
        t: f64,
    ) -> f64 {
        n / v * (self.r * t * m_dot - p * v_dot)
    }
}

/// The orifice-flow law with its constants precomputed (the same equations as
/// [`Gas::flow_function`] and [`Gas::orifice_mass_flow`], which delegate here).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlowConstants {
    /// r* = (2/(k+1))^(k/(k−1)).
    pub critical_ratio: f64,
    /// Ψ on the choked branch, √k (2/(k+1))^((k+1)/(2(k−1))).
    pub choked: f64,
    /// 1/k.
    pub inv_k: f64,
    /// 2k/(k−1).
    pub c: f64,
    /// Gas constant R, J/(kg·K).
    pub r: f64,
}

impl FlowConstants {
    /// Flow function Ψ(r), r clamped to [0, 1].
    #[inline]
    pub fn flow_function(&self, r: f64) -> f64 {
        let r = r.clamp(0.0, 1.0);
        if r < self.critical_ratio {
            self.choked
        } else {
            // r^(2/k) − r^((k+1)/k) = q² − r·q with q = r^(1/k): one power instead of two
            let q = r.powf(self.inv_k);
            let s = q * q - r * q;
            (self.c * s.max(0.0)).sqrt()
        }
    }

    /// Ψ(r) for 0 ≤ r ≤ 1 when the caller already has q = r^(1/k) (a chamber model can share one
    /// power between its temperature and its two valves' flows).
    #[inline]
    pub fn flow_function_q(&self, r: f64, q: f64) -> f64 {
        if r < self.critical_ratio {
            self.choked
        } else {
            let s = q * q - r * q;
            (self.c * s.max(0.0)).sqrt()
        }
    }

    /// Mass flow, kg/s, as [`Gas::orifice_mass_flow`].
    #[inline]
    pub fn orifice_mass_flow(&self, area: f64, p1: f64, p2: f64, t_up: f64) -> f64 {
        if area <= 0.0 || p1 == p2 {
            return 0.0;
        }
        let (pu, pd, sign) = if p1 > p2 {
            (p1, p2, 1.0)
        } else {
            (p2, p1, -1.0)
        };
        sign * area * pu / (self.r * t_up).sqrt() * self.flow_function(pd / pu)
    }
}

/// Unit conversions between the thesis's US customary units and SI (exact definitions).
pub mod units {
    /// Metres per inch.
    pub const IN: f64 = 0.0254;
    /// Metres per foot.
    pub const FT: f64 = 0.3048;
    /// Newtons per pound-force.
    pub const LBF: f64 = 4.448_221_615_260_5;
    /// Kilograms per slug (lbf·s²/ft).
    pub const SLUG: f64 = LBF / FT;
    /// Kilograms per pound-mass.
    pub const LBM: f64 = 0.453_592_37;
    /// Pascals per psi.
    pub const PSI: f64 = LBF / (IN * IN);
    /// Watts per (mechanical) horsepower, 550 ft·lbf/s.
    pub const HP: f64 = 550.0 * FT * LBF;
    /// Standard gravity in ft/s².
    pub const G_FT: f64 = super::G0 / FT;
    /// Kelvin per degree Rankine.
    pub const RANKINE: f64 = 5.0 / 9.0;
    /// Cubic metres per cubic foot.
    pub const FT3: f64 = FT * FT * FT;
    /// Absolute pressure (Pa) of a gauge reading in psig, on the standard atmosphere.
    pub fn psig(p: f64) -> f64 {
        p * PSI + super::P_ATM
    }
    /// Gauge reading (psig) of an absolute pressure (Pa).
    pub fn to_psig(p: f64) -> f64 {
        (p - super::P_ATM) / PSI
    }
}

#[cfg(test)]
mod tests {
    use super::units::*;
    use super::*;

    /// The thesis's constants C₁ = 2.06 and C₂ = 0.532 (°R^½/s, weight flow in lbf/s with area in
    /// in² and pressure in psia, FLOW listing, Appendix 2) follow from the SI law with R = 287.05.
    /// The thesis quotes three digits, so agreement to 0.5 % is what the digits support.
    #[test]
    fn reproduces_thesis_flow_constants() {
        let gas = Gas::default();
        // Weight flow per (A_e P_u / sqrt(T_u)) in thesis units, from the SI mass flow.
        let area = 1.0 * IN * IN;
        let pu = 100.0 * PSI;
        let tu = 530.0 * RANKINE;
        let per_unit = |r: f64| {
            let mdot = gas.orifice_mass_flow(area, pu, r * pu, tu); // kg/s
            let wdot = mdot / LBM; // lbf/s of weight at standard gravity
            wdot / (1.0 * 100.0 / 530f64.sqrt())
        };
        let c2 = per_unit(0.3);
        assert!((c2 - 0.532).abs() / 0.532 < 5e-3, "C2 = {c2}, thesis 0.532");
        // Unchoked: C1 r^(1/k) sqrt(1 - r^((k-1)/k)) at r = 0.8
        let r: f64 = 0.8;
        let c1 = per_unit(r) / (r.powf(1.0 / 1.4) * (1.0 - r.powf(0.4 / 1.4)).sqrt());
        assert!((c1 - 2.06).abs() / 2.06 < 5e-3, "C1 = {c1}, thesis 2.06");
    }

    #[test]
    fn flow_is_continuous_at_the_critical_ratio() {
        let gas = Gas::default();
        let rc = gas.critical_ratio();
        assert!((rc - 0.528_28).abs() < 1e-4);
        let below = gas.flow_function(rc * (1.0 - 1e-9));
        let above = gas.flow_function(rc * (1.0 + 1e-9));
        assert!((below - above).abs() < 1e-7, "{below} vs {above}");
    }

    #[test]
    fn flow_slope_matches_finite_difference() {
        let gas = Gas::default();
        for &r in &[0.6, 0.75, 0.9, 0.97] {
            let h = 1e-6;
            let fd = (gas.flow_function(r + h) - gas.flow_function(r - h)) / (2.0 * h);
            let an = gas.flow_function_slope(r);
            // central difference error ~ h² Ψ''' ; Ψ''' is O(10) away from r = 1
            assert!(
                (fd - an).abs() < 1e-6 * (1.0 + an.abs()),
                "r={r}: fd {fd} an {an}"
            );
        }
    }

    #[test]
    fn reverse_flow_is_antisymmetric() {
        let gas = Gas::default();
        let a = gas.orifice_mass_flow(1e-5, 5e5, 2e5, 293.0);
        let b = gas.orifice_mass_flow(1e-5, 2e5, 5e5, 293.0);
        assert!(a > 0.0 && (a + b).abs() < 1e-15);
    }
}
