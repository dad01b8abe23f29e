//! Hydraulic actuator of the Sasaki paper (eqs 20–26): a double-acting cylinder fed by a
//! flow-rate control valve, each line compliant through an accumulator behind a laminar choke.
//!
//! ## Derivation (the OCR of eqs 20–24 is partly garbled; this is the model they describe)
//!
//! The valve delivers flow Q into the head line and draws Q from the rod line; V = ∫Q dt is the
//! actuator's state (Sasaki: "defining V = ∫Q dt"). Oil is incompressible; each line's compliance
//! is its accumulator's gas, connected to the chamber through a choke of laminar resistance C.
//! With x the extension from mid-stroke, the head chamber takes s_a ẋ, so the head accumulator
//! receives q_a = Q − s_a ẋ through its choke and holds V − s_a x more oil than at mid-stroke; the
//! rod line receives q_b = −Q + s_b ẋ and holds −V + s_b x:
//!
//! ```text
//!   P_a = P_acc,a + C_a q_a,     P_acc,a = P0a V0a / (V0a − (V − s_a x))      (eqs 20–21, Boyle)
//!   P_b = P_acc,b + C_b q_b,     P_acc,b = P0b V0b / (V0b − (−V + s_b x))     (eq 24)
//!   f   = P_a s_a − P_b s_b                                                    (eq 25)
//! ```
//!
//! with the rod accumulator's precharge chosen to balance at mid-stroke, P0b s_b = P0a s_a (f = 0).
//! Linearising Boyle's law, P_acc ≈ P0 (1 + ΔV/V0) (eq 22), gives the force as an algebraic
//! function of the state V, the stroke, its rate and the input (eq 26):
//!
//! ```text
//!   f = k_V V − k_h x − c_h ẋ + d_Q Q
//!   k_V = s_a P0a/V0a + s_b P0b/V0b,   k_h = s_a² P0a/V0a + s_b² P0b/V0b,
//!   c_h = s_a² C_a + s_b² C_b,         d_Q = s_a C_a + s_b C_b
//! ```
//!
//! So the passive (valve-closed) actuator is a gas spring k_h in parallel with a choke damper c_h —
//! the "compliance" Sasaki added to isolate high frequencies — and the valve flow acts through
//! both the integrated volume and, directly, through the chokes.
use crate::model::vehicle::HydraulicFile;

/// A hydraulic actuator's parameters in SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HydraulicActuator {
    /// Head area s_a, m².
    pub sa: f64,
    /// Rod area s_b, m².
    pub sb: f64,
    /// Head accumulator gas pressure at mid-stroke, Pa.
    pub p0a: f64,
    /// Head accumulator gas volume at mid-stroke, m³.
    pub v0a: f64,
    /// Rod accumulator gas volume at mid-stroke, m³.
    pub v0b: f64,
    /// Head choke resistance, Pa·s/m³.
    pub ca: f64,
    /// Rod choke resistance, Pa·s/m³.
    pub cb: f64,
}

/// Linearised actuator force f = k_V V − k_h x − c_h ẋ + d_Q Q.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HydraulicLinear {
    /// ∂f/∂V, N/m³.
    pub k_v: f64,
    /// −∂f/∂x, N/m.
    pub k_h: f64,
    /// −∂f/∂ẋ, N·s/m.
    pub c_h: f64,
    /// ∂f/∂Q, N·s/m³.
    pub d_q: f64,
}

impl HydraulicActuator {
    /// From the file's parameters.
    pub fn from_file(h: &HydraulicFile) -> Self {
        HydraulicActuator {
            sa: h.head_area.value,
            sb: h.rod_area.value,
            p0a: h.head_accumulator_pressure.value,
            v0a: h.head_accumulator_volume.value,
            v0b: h.rod_accumulator_volume.value,
            ca: h.head_choke_resistance.value,
            cb: h.rod_choke_resistance.value,
        }
    }

    /// Rod accumulator pressure at mid-stroke from the balance P0b s_b = P0a s_a.
    pub fn p0b(&self) -> f64 {
        self.p0a * self.sa / self.sb
    }

    /// Chamber pressures (P_a, P_b) for state V, extension x, its rate ẋ and valve flow Q.
    /// Returns None when an accumulator's gas volume would vanish (oil volume beyond its gas).
    pub fn pressures(&self, v: f64, x: f64, xdot: f64, q: f64) -> Option<(f64, f64)> {
        let gas_a = self.v0a - (v - self.sa * x);
        let gas_b = self.v0b - (-v + self.sb * x);
        if gas_a <= 0.0 || gas_b <= 0.0 {
            return None;
        }
        let pa = self.p0a * self.v0a / gas_a + self.ca * (q - self.sa * xdot);
        let pb = self.p0b() * self.v0b / gas_b + self.cb * (-q + self.sb * xdot);
        Some((pa, pb))
    }

    /// Nonlinear actuator force f = P_a s_a − P_b s_b, N (None if an accumulator bottoms out).
    pub fn force(&self, v: f64, x: f64, xdot: f64, q: f64) -> Option<f64> {
        self.pressures(v, x, xdot, q)
            .map(|(pa, pb)| pa * self.sa - pb * self.sb)
    }

    /// Analytic linearisation about mid-stroke, V = 0, Q = 0.
    pub fn linearise(&self) -> HydraulicLinear {
        let p0b = self.p0b();
        HydraulicLinear {
            k_v: self.sa * self.p0a / self.v0a + self.sb * p0b / self.v0b,
            k_h: self.sa * self.sa * self.p0a / self.v0a + self.sb * self.sb * p0b / self.v0b,
            c_h: self.sa * self.sa * self.ca + self.sb * self.sb * self.cb,
            d_q: self.sa * self.ca + self.sb * self.cb,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn act() -> HydraulicActuator {
        HydraulicActuator {
            sa: 3.117e-3,
            sb: 2.099e-3,
            p0a: 7.0e6,
            v0a: 1.0e-3,
            v0b: 1.0e-3,
            ca: 1.0e9,
            cb: 1.0e9,
        }
    }

    /// Analytic linearisation = central finite-difference Jacobian of the nonlinear force.
    ///
    /// f is affine in ẋ and Q (exact differences); in V and x it is a Boyle hyperbola whose third
    /// derivative relative to the first is ~6/V0² (in volume), so with h = 1e-6·V0 the central
    /// difference's relative truncation error is ~h²/V0² = 1e-12, and rounding adds
    /// ε·|f|/(h·|f'|) ≈ ε·P0 s/(h P0 s/V0) = ε/1e-6 ≈ 2e-10. 1e-8 relative covers both.
    #[test]
    fn linearisation_matches_finite_difference() {
        let a = act();
        let lin = a.linearise();
        let f = |v: f64, x: f64, xd: f64, q: f64| a.force(v, x, xd, q).unwrap();
        let cd = |g: &dyn Fn(f64) -> f64, h: f64| (g(h) - g(-h)) / (2.0 * h);
        let rel = |x: f64, y: f64| (x - y).abs() / y.abs();
        let hv = 1e-6 * a.v0a;
        assert!(rel(cd(&|h| f(h, 0.0, 0.0, 0.0), hv), lin.k_v) < 1e-8);
        assert!(rel(cd(&|h| f(0.0, h, 0.0, 0.0), hv / a.sa), -lin.k_h) < 1e-8);
        assert!(rel(cd(&|h| f(0.0, 0.0, h, 0.0), 1e-3), -lin.c_h) < 1e-8);
        assert!(rel(cd(&|h| f(0.0, 0.0, 0.0, h), 1e-6), lin.d_q) < 1e-8);
        assert!(
            f(0.0, 0.0, 0.0, 0.0).abs() < 1e-9 * a.p0a * a.sa,
            "balanced at mid-stroke"
        );
    }

    /// An accumulator that would be emptied of gas is reported, not computed.
    #[test]
    fn bottomed_accumulator_is_none() {
        let a = act();
        assert!(a.force(2.0 * a.v0a, 0.0, 0.0, 0.0).is_none());
    }
}
