//! Flow-rate control valve of Sasaki's hydraulic actuator (Sasaki, Kamoshita & Enomoto, IEEE
//! 1994, Fig 3: "an electrical controlled flow rate valve"). The paper gives no valve dynamics;
//! the model here is the usual servo-valve abstraction, with the bandwidth and flow limit of the
//! model file (`HydraulicFile::valve_bandwidth`, `HydraulicFile::flow_limit`):
//!
//! ```text
//!   q̇ = sat_ṙ( ω_b · (sat_Q(q_cmd) − q) ),   ω_b = 2π f_b
//!   sat_Q(u) = clamp(u, −Q_max, Q_max),      sat_ṙ(v) = clamp(v, −Ṙ_max, Ṙ_max) (optional)
//! ```
//!
//! q is the delivered volume flow (m³/s), q_cmd the commanded flow. The commanded flow is
//! saturated before the lag, so a delivered flow that starts inside ±Q_max stays inside it. The
//! small-signal transfer function (inside both limits) is Q(s)/Q_cmd(s) = 1/(1 + s/ω_b), the
//! linear view's row q̇ = −ω_b q + ω_b q_cmd ([`FlowValve::linear`]).
use crate::model::vehicle::HydraulicFile;

/// Invalid parameters of a [`FlowValve`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FlowValveError {
    /// A parameter is out of range.
    #[error("flow valve: {field} = {value} is invalid (must be finite and > 0)")]
    Parameter {
        /// Field name.
        field: &'static str,
        /// Value found.
        value: f64,
    },
}

/// A first-order flow-rate control valve with flow saturation and an optional rate limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlowValve {
    /// Corner frequency ω_b = 2π f_b, rad/s.
    omega_b: f64,
    /// Flow limit Q_max, m³/s.
    flow_limit: f64,
    /// Rate limit Ṙ_max, m³/s², if any.
    rate_limit: Option<f64>,
}

/// The linear row q̇ = a q + b q_cmd of the valve (a = −ω_b, b = ω_b), 1/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlowValveLinear {
    /// ∂q̇/∂q, 1/s.
    pub a: f64,
    /// ∂q̇/∂q_cmd, 1/s.
    pub b: f64,
}

impl FlowValve {
    /// Bandwidth f_b in Hz, flow limit in m³/s, optional rate limit in m³/s².
    pub fn new(
        bandwidth_hz: f64,
        flow_limit: f64,
        rate_limit: Option<f64>,
    ) -> Result<Self, FlowValveError> {
        let check = |field, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(FlowValveError::Parameter { field, value })
            }
        };
        check("valve_bandwidth", bandwidth_hz)?;
        check("flow_limit", flow_limit)?;
        if let Some(r) = rate_limit {
            check("rate_limit", r)?;
        }
        Ok(FlowValve {
            omega_b: 2.0 * std::f64::consts::PI * bandwidth_hz,
            flow_limit,
            rate_limit,
        })
    }

    /// From a model file's hydraulic parameters (no rate limit: the file has none).
    pub fn from_file(h: &HydraulicFile) -> Result<Self, FlowValveError> {
        Self::new(h.valve_bandwidth.value, h.flow_limit.value, None)
    }

    /// Corner frequency ω_b, rad/s.
    pub fn omega_b(&self) -> f64 {
        self.omega_b
    }

    /// Time constant τ = 1/ω_b, s.
    pub fn time_constant(&self) -> f64 {
        1.0 / self.omega_b
    }

    /// Flow limit Q_max, m³/s.
    pub fn flow_limit(&self) -> f64 {
        self.flow_limit
    }

    /// Rate limit, m³/s², if any.
    pub fn rate_limit(&self) -> Option<f64> {
        self.rate_limit
    }

    /// The commanded flow after saturation, m³/s (NaN maps to 0).
    pub fn saturate(&self, q_cmd: f64) -> f64 {
        if q_cmd.is_nan() {
            0.0
        } else {
            q_cmd.clamp(-self.flow_limit, self.flow_limit)
        }
    }

    /// Right-hand side q̇(q, q_cmd), m³/s² (module docs).
    pub fn rhs(&self, q_actual: f64, q_cmd: f64) -> f64 {
        let v = self.omega_b * (self.saturate(q_cmd) - q_actual);
        match self.rate_limit {
            Some(r) => v.clamp(-r, r),
            None => v,
        }
    }

    /// Exact solution after dt under a constant command (ramp at the rate limit while it is
    /// active, then the exponential approach), m³/s. dt ≤ 0 or NaN returns q.
    pub fn advance(&self, q: f64, q_cmd: f64, dt: f64) -> f64 {
        if dt.is_nan() || dt <= 0.0 {
            return q;
        }
        let target = self.saturate(q_cmd);
        let mut e = target - q;
        let mut t = dt;
        if let Some(r) = self.rate_limit {
            // The rate limit is active while ω_b |e| > r; the ramp lasts until |e| = r/ω_b.
            let e_lin = r / self.omega_b;
            if e.abs() > e_lin {
                let t_ramp = (e.abs() - e_lin) / r;
                if t <= t_ramp {
                    return q + r * t * e.signum();
                }
                e = e_lin * e.signum();
                t -= t_ramp;
            }
        }
        target - e * (-self.omega_b * t).exp()
    }

    /// Small-signal frequency response 1/(1 + jω/ω_b) as (re, im), ω in rad/s.
    pub fn frequency_response(&self, omega: f64) -> (f64, f64) {
        let x = omega / self.omega_b;
        let d = 1.0 + x * x;
        (1.0 / d, -x / d)
    }

    /// The linear row (inside the limits).
    pub fn linear(&self) -> FlowValveLinear {
        FlowValveLinear {
            a: -self.omega_b,
            b: self.omega_b,
        }
    }
}
