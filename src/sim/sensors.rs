//! The digital controller's measurements: the sensor set Sasaki et al. (1994) built — three
//! carbody accelerometers and four carbody–truck stroke sensors — sampled at the control period,
//! and the two ways of turning the samples into the 17-state vector x̂ the gain acts on
//! (`u[k] = −Kd x̂[k]`).
//!
//! ## Sensors (Sasaki, "Scheme of active suspension", Fig 1)
//!
//! "Three acceleration sensors and four stroke sensors are installed. The acceleration sensors are
//! on the carbody, and the stroke sensors measure the space between carbody and truck." The paper
//! gives no positions (its Fig 1 labels acc4, acc6,7). [`SensorLayout::default_for`] places them
//! from the vehicle file (documented choice):
//!
//! - one accelerometer per actuator, on the carbody at the actuator's attachment point and along
//!   its line of action: for the Sasaki vehicles two vertical ones at y = ±1.0 m (left/right:
//!   bounce and roll) and one lateral one at the centre (sway; it also sees roll through its
//!   height 0.97 m below the carbody centre of gravity);
//! - a stroke sensor collocated with each vertical actuator (truck bounce and roll relative to the
//!   carbody) and, for each lateral actuator, a pair of lateral stroke sensors at its height,
//!   [`LATERAL_STROKE_OFFSET`] = 1.0 m fore and aft of it (truck sway and yaw: the carbody has no
//!   yaw coordinate in the half-car model, so the difference of the pair is the truck's yaw).
//!
//! Each sensor k is a Jacobian row on the generalised coordinates q, from the same
//! [`crate::physics::kinematics::point_jacobian`] the assembly uses: an accelerometer at point p
//! of the carbody along n reads a_k = J_a,k q̈, a stroke sensor s_k = nᵀ(u_carbody − u_truck) =
//! J_s,k q. The plant's right-hand side at the sample instant gives q̈ (with the input held over
//! the period that ends there: the sample is taken just before the new output). Samples may carry
//! seeded white noise ([`SensorNoise`]; nominal levels, each an assumption: accelerometer
//! 2e-3 m/s² rms, stroke 0.05 mm rms, actuator force 25 N rms); quantisation is not modelled.
//!
//! The states the paper does not say how it measured — the 17th-order controller also needs the
//! three actuator states — are taken from pressure transducers (ASSUMPTION): the pneumatic force
//! p₁A₁ − p₂A₂ from two chamber pressures (noise as above), the hydraulic volume V = ∫Q dt
//! exactly (the controller integrates the valve's spool feedback).
//!
//! ## The paper's reconstruction ([`MeasurementKind::Paper`])
//!
//! "The measured accelerations of carbody are integrated by a digital integrator. Then the
//! controller calculates velocities and displacements of mass-center of carbody and truck using
//! these results and relative displacement signals between truck and carbody."
//!
//! 1. Carbody accelerations at the centre of gravity: q̈_c = J_a,c⁻¹ a (J_a,c square: three
//!    accelerometers for the three carbody coordinates).
//! 2. Drift-free double integration (the band-pass-before-integration argument of the MIT thesis,
//!    Cho §2.2–2.3: the high pass removes d.c. accelerations from curving and tilt and is needed
//!    "to obtain good estimates of the velocity in the integration process"): per coordinate the
//!    leaky double integrator
//!
//!    ```text
//!    x̂'' + 2ζω_c x̂' + ω_c² x̂ = q̈_c,   v̂ = x̂'   ⇔   X̂ = H(s) X,  V̂ = H(s) V,
//!    H(s) = s² / (s² + 2ζω_c s + ω_c²)  (second-order Butterworth high pass, ζ = 1/√2)
//!    ```
//!
//!    so a constant acceleration offset a₀ leaves v̂ unbiased and x̂ offset by a₀/ω_c² (bounded),
//!    where a pure double integrator would drift as a₀t²/2. It is discretised by the trapezoidal
//!    rule (Tustin) at the control period h: exact for the piecewise-linear interpolation of the
//!    samples, with the frequency warping ω' = (2/h) tan(ωh/2). The discrete responses are exactly
//!    ([`Integrator::ratios`])
//!
//!    ```text
//!    X̂/X = −ω² / (ω_c² − ω'² + j 2ζω_c ω'),   V̂/V = −ω ω' / (ω_c² − ω'² + j 2ζω_c ω').
//!    ```
//!
//!    Corner [`DEFAULT_CORNER_HZ`] = 0.1 Hz, below the 0.56–1.12 Hz carbody modes of the Sasaki
//!    vehicles: the phase lead of X̂ is atan(√2 r / (1 − r²)) with r = f_c/f, i.e. 14.7° at the
//!    0.56 Hz sway mode, 9.2° at 0.89 Hz (roll), 7.2° at 1.12 Hz (bounce); the gain error
//!    1 − 1/√(1 + r⁴) is below 0.1 % at all three, plus the Tustin warping, ≈ (ωh)²/6 = 0.2 % at
//!    1.12 Hz (pneumatic, h = 16.7 ms). A constant accelerometer bias a₀ leaves x̂ offset by
//!    a₀/ω_c² (1 mg: 25 mm; the simulated sensors have none). Measured closed-loop cost: README
//!    "Measurements". Noise: white accelerometer noise of rms σ per sample (two-sided density
//!    σ²h) gives x̂ an rms σ√(h/(4ζω_c³)) and v̂ σ√(h/(4ζω_c)) — at the nominal 2e-3 m/s², 0.1 Hz
//!    and h = 16.7 ms: 0.31 mm and 0.19 mm/s, the price of the low corner.
//! 3. Truck from the strokes: s = J_s,c q_c + J_s,t q_t with J_s,t square (four strokes for the four
//!    truck coordinates), so q̂_t = J_s,t⁻¹(s − J_s,c q̂_c) and q̂̇_t = J_s,t⁻¹(ṡ − J_s,c q̂̇_c), the
//!    stroke rate ṡ by the backward difference `(s[k] − s[k−1])/h`: a half-period delay (phase lag
//!    ωh/2 = 3.6° at 1.2 Hz, 22° at the 7.5 Hz truck bounce, h = 16.7 ms) and gain
//!    sin(ωh/2)/(ωh/2).
//! 4. Actuator states from the pressure transducers (above). The 17-vector is assembled in the
//!    linear model's order.
//!
//! ## Kalman estimator ([`MeasurementKind::Kalman`])
//!
//! A steady-state discrete Kalman filter on the ZOH model of the linear plant, using the same
//! measurements y = [a; s; f] = C x + Du u (the accelerometers' rows are J_a applied to the
//! acceleration rows of A and B; the carbody is not connected to the track, so there is no direct
//! track term — checked, an error otherwise). The track input is modelled by the published
//! spectrum the validation drives: the ERRI B176 low shaping filters at the running speed
//! ([`crate::sim::track::ShapingFilter`], unit-intensity white noise: vertical and alignment
//! ω_c√(πAV)/((s + ω_r)(s + ω_c)), cross-level with the extra zero and pole), augmented to the
//! plant: ξ' = A_ξ ξ + B_ξ η, w = C_w ξ (rates from C_w A_ξ; no direct noise term), and
//!
//! ```text
//! [x; ξ]' = [[A, D C_w], [0, A_ξ]] [x; ξ] + [B; 0] u + G η,   E[η ηᵀ] = diag(I₃, q_f) δ(τ)
//! ```
//!
//! with q_f white noise on each actuator state standing for the actuator's model error (the
//! linear force rate b·u against the PWM valves and orifice flow): per control period an rms of
//! 16 % of the full-duty force change |b|·h — the fraction of full flow the PWM sets' delay
//! difference swallows (README) — (hydraulic: 16 % of the flow limit). Discretised exactly:
//! (Φ, Γ) by [`crate::control::discretize::c2d_zoh`], Q_d = ∫₀ʰ e^{As} G Q_c Gᵀ e^{Aᵀs} ds by Van
//! Loan's block exponential. Measurement noise R = diag(σ²) of the nominal [`SensorNoise`] (used
//! for the design even when the simulated noise is switched off: R must be positive definite; the
//! hydraulic volume, read exactly, enters with a design floor of 1e-8 m³).
//! The prediction covariance P solves the dual DARE (Φᵀ, Cᵀ, Q_d, R)
//! ([`crate::control::kalman::dkalman`]),
//! and at each control instant
//!
//! ```text
//! x̂[k|k] = x̂[k|k−1] + M (y[k] − Du u[k−1] − C x̂[k|k−1]),   M = P Cᵀ (C P Cᵀ + R)⁻¹,
//! u[k] = −Kd x̂[k|k],   x̂[k+1|k] = Φ x̂[k|k] + Γ u[k].
//! ```
//!
//! The design is solved in coordinates scaled by the approximate error standard deviations (√P_ii
//! after 400 steps of the covariance recursion) with the readings scaled to unit noise.
use crate::control::kalman::{dkalman, DiscreteKalman};
use crate::linear::StateSpace;
use crate::model::vehicle::ActuatorKind;
use crate::model::Vehicle;
use crate::physics::kinematics::{point_jacobian, unit};
use crate::sim::railcar::RailcarPlant;
use crate::sim::track::{Channel as TrackChannel, TrackSpectrum};
use faer::Mat;
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

/// Integrator corner frequency, Hz (module docs).
pub const DEFAULT_CORNER_HZ: f64 = 0.1;
/// Butterworth damping of the leaky double integrator.
pub const INTEGRATOR_ZETA: f64 = std::f64::consts::FRAC_1_SQRT_2;
/// Longitudinal offset of the lateral stroke-sensor pair from the lateral actuator, m
/// (ASSUMPTION: 1 m fore and aft, on the carbody underframe).
pub const LATERAL_STROKE_OFFSET: f64 = 1.0;
/// Fraction of full flow standing for the actuator model error in the Kalman design (module docs).
pub const ACTUATOR_MODEL_ERROR: f64 = 0.16;

/// Why a measurement set cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SensorError {
    /// The sensor layout does not determine the state.
    #[error("sensor layout: {0}")]
    Layout(String),
    /// A setting is out of range.
    #[error("measurement setting {name} = {value}: {why}")]
    Setting {
        /// Setting.
        name: &'static str,
        /// Value found.
        value: f64,
        /// What is expected.
        why: &'static str,
    },
    /// The Kalman design failed.
    #[error("Kalman estimator: {0}")]
    Kalman(String),
}

/// How the sampled controller obtains its state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MeasurementKind {
    /// The exact linear-model state of the plant (no sensors): the idealised controller.
    Exact,
    /// Sasaki's sensors: accelerometers integrated digitally with drift removal, strokes,
    /// actuator pressure transducers.
    #[default]
    Paper,
    /// The same sensors into a steady-state discrete Kalman filter.
    Kalman,
}

impl MeasurementKind {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            MeasurementKind::Exact => "exact",
            MeasurementKind::Paper => "paper",
            MeasurementKind::Kalman => "kalman",
        }
    }
}

/// One sensor: a point on the carbody and a measuring direction.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SensorSpec {
    /// Name.
    pub name: String,
    /// Point, m (vehicle coordinates).
    pub point: [f64; 3],
    /// Measuring direction (unit vector).
    pub direction: [f64; 3],
}

/// Where the sensors are (module docs).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SensorLayout {
    /// Body carrying the accelerometers.
    pub carbody: String,
    /// Body the strokes are measured against.
    pub truck: String,
    /// Accelerometers on the carbody.
    pub accelerometers: Vec<SensorSpec>,
    /// Stroke sensors: carbody point minus truck point along the direction.
    pub strokes: Vec<SensorSpec>,
}

impl SensorLayout {
    /// The default layout from the vehicle's actuators (module docs): an accelerometer at each
    /// actuator's point along its direction; a stroke sensor at each vertical actuator and a
    /// fore-and-aft pair at each lateral one.
    pub fn default_for(vehicle: &Vehicle) -> Result<SensorLayout, SensorError> {
        let acts = &vehicle.desc.actuators;
        let Some(first) = acts.first() else {
            return Err(SensorError::Layout(
                "the vehicle has no actuators to place the sensors by".into(),
            ));
        };
        let (truck, carbody) = (first.body_a.clone(), first.body_b.clone());
        let mut layout = SensorLayout {
            carbody,
            truck,
            accelerometers: Vec::new(),
            strokes: Vec::new(),
        };
        for a in acts {
            let n = unit(a.direction);
            let dir = [n.x, n.y, n.z];
            let p = a.point.value;
            layout.accelerometers.push(SensorSpec {
                name: format!("acc.{}", a.name),
                point: p,
                direction: dir,
            });
            if n.z.abs() >= n.y.abs() {
                layout.strokes.push(SensorSpec {
                    name: format!("stroke.{}", a.name),
                    point: p,
                    direction: dir,
                });
            } else {
                for (tag, dx) in [
                    ("front", LATERAL_STROKE_OFFSET),
                    ("rear", -LATERAL_STROKE_OFFSET),
                ] {
                    layout.strokes.push(SensorSpec {
                        name: format!("stroke.{}.{tag}", a.name),
                        point: [p[0] + dx, p[1], p[2]],
                        direction: dir,
                    });
                }
            }
        }
        Ok(layout)
    }
}

/// White measurement noise, rms per sample (module docs).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SensorNoise {
    /// Accelerometers, m/s².
    pub acc: f64,
    /// Stroke sensors, m.
    pub stroke: f64,
    /// Actuator force from the pressure transducers, N.
    pub force: f64,
}

impl SensorNoise {
    /// Nominal levels (ASSUMPTIONS, module docs).
    pub const NOMINAL: SensorNoise = SensorNoise {
        acc: 2e-3,
        stroke: 5e-5,
        force: 25.0,
    };

    /// The nominal levels times `scale` (0: noise off).
    pub fn scaled(scale: f64) -> Result<SensorNoise, SensorError> {
        if !(scale.is_finite() && scale >= 0.0) {
            return Err(SensorError::Setting {
                name: "sensor noise scale",
                value: scale,
                why: "must be finite and >= 0",
            });
        }
        let n = SensorNoise::NOMINAL;
        Ok(SensorNoise {
            acc: n.acc * scale,
            stroke: n.stroke * scale,
            force: n.force * scale,
        })
    }

    fn is_zero(&self) -> bool {
        self.acc == 0.0 && self.stroke == 0.0 && self.force == 0.0
    }
}

fn invert(m: &[Vec<f64>], what: &str) -> Result<Vec<Vec<f64>>, SensorError> {
    let n = m.len();
    if m.iter().any(|r| r.len() != n) || n == 0 {
        return Err(SensorError::Layout(format!(
            "{what}: {} sensors for {} coordinates (need as many as coordinates)",
            n,
            m.first().map_or(0, |r| r.len())
        )));
    }
    let a = Mat::<f64>::from_fn(n, n, |i, j| m[i][j]);
    // smallest singular value against the norm: a rank test with the usual n·ε·σ_max threshold
    let sv = a
        .singular_values()
        .map_err(|_| SensorError::Layout(format!("{what}: SVD failed")))?;
    let (smax, smin) = (
        sv.iter().cloned().fold(0.0, f64::max),
        sv.iter().cloned().fold(f64::INFINITY, f64::min),
    );
    if smin <= 1e3 * n as f64 * f64::EPSILON * smax {
        return Err(SensorError::Layout(format!(
            "{what}: the sensors do not determine the coordinates (singular geometry)"
        )));
    }
    use faer::linalg::solvers::Solve;
    let inv = a.partial_piv_lu().solve(Mat::<f64>::identity(n, n));
    Ok((0..n)
        .map(|i| (0..n).map(|j| inv[(i, j)]).collect())
        .collect())
}

/// The sensor set of a vehicle: Jacobian rows and the reconstruction matrices.
#[derive(Debug, Clone)]
pub struct Sensors {
    /// Layout.
    pub layout: SensorLayout,
    /// Noise used in the simulation.
    pub noise: SensorNoise,
    /// Seed of the noise.
    pub seed: u64,
    nq: usize,
    /// J_a (na × nq).
    ja: Vec<Vec<f64>>,
    /// J_s (ns × nq).
    js: Vec<Vec<f64>>,
    /// Carbody and truck coordinate indices.
    cb: Vec<usize>,
    tr: Vec<usize>,
    /// J_a,c⁻¹ (nc × na), J_s,t⁻¹ (nt × ns).
    ja_inv: Vec<Vec<f64>>,
    jt_inv: Vec<Vec<f64>>,
    /// Actuator-state entries that are forces (noise applies).
    act_is_force: Vec<bool>,
}

impl Sensors {
    /// The sensors of `layout` on the vehicle whose linear model is `ss`.
    pub fn new(
        vehicle: &Vehicle,
        ss: &StateSpace,
        layout: SensorLayout,
        noise: SensorNoise,
        seed: u64,
    ) -> Result<Sensors, SensorError> {
        let d = &vehicle.desc;
        // coordinates in assembly order: bodies in file order, dofs in body order
        let mut coords = Vec::new();
        for (bi, b) in d.bodies.iter().enumerate() {
            for dof in &b.dofs {
                coords.push((bi, dof.dof));
            }
        }
        let nq = ss.second_order.coords.len();
        if coords.len() != nq {
            return Err(SensorError::Layout(
                "vehicle and linear model disagree on the coordinates".into(),
            ));
        }
        let body = |name: &str| {
            d.bodies.iter().position(|b| b.name == name).ok_or_else(|| {
                SensorError::Layout(format!("no free body named \"{name}\" for the sensors"))
            })
        };
        let (ic, it) = (body(&layout.carbody)?, body(&layout.truck)?);
        if let Some(&(b, _)) = coords.iter().find(|(b, _)| *b != ic && *b != it) {
            return Err(SensorError::Layout(format!(
                "body \"{}\" is neither the carbody nor the truck: the sensor set cannot observe it",
                d.bodies[b].name
            )));
        }
        let cog = |b: usize| {
            let g = d.bodies[b].cog.value;
            Vector3::new(g[0], g[1], g[2])
        };
        let row = |b: usize, s: &SensorSpec, sign: f64, out: &mut Vec<f64>| {
            let j = point_jacobian(cog(b), Vector3::from(s.point), unit(s.direction));
            for (i, &(cb, dof)) in coords.iter().enumerate() {
                if cb == b {
                    out[i] += sign * j[dof.index()];
                }
            }
        };
        let ja: Vec<Vec<f64>> = layout
            .accelerometers
            .iter()
            .map(|s| {
                let mut r = vec![0.0; nq];
                row(ic, s, 1.0, &mut r);
                r
            })
            .collect();
        let js: Vec<Vec<f64>> = layout
            .strokes
            .iter()
            .map(|s| {
                let mut r = vec![0.0; nq];
                row(ic, s, 1.0, &mut r);
                row(it, s, -1.0, &mut r);
                r
            })
            .collect();
        let cb: Vec<usize> = (0..nq).filter(|&i| coords[i].0 == ic).collect();
        let tr: Vec<usize> = (0..nq).filter(|&i| coords[i].0 == it).collect();
        let sub = |m: &[Vec<f64>], cols: &[usize]| -> Vec<Vec<f64>> {
            m.iter()
                .map(|r| cols.iter().map(|&c| r[c]).collect())
                .collect()
        };
        let ja_inv = invert(&sub(&ja, &cb), "accelerometers on the carbody coordinates")?;
        let jt_inv = invert(&sub(&js, &tr), "stroke sensors on the truck coordinates")?;
        let act_is_force = ss.states[2 * nq..].iter().map(|s| s.unit == "N").collect();
        Ok(Sensors {
            layout,
            noise,
            seed,
            nq,
            ja,
            js,
            cb,
            tr,
            ja_inv,
            jt_inv,
            act_is_force,
        })
    }

    /// Number of accelerometers, stroke sensors and actuator-state transducers.
    pub fn counts(&self) -> (usize, usize, usize) {
        (self.ja.len(), self.js.len(), self.act_is_force.len())
    }

    /// Noise-free readings [accelerations; strokes; actuator states] from the generalised
    /// accelerations `qdd`, coordinates `q` and the linear state's actuator entries.
    pub fn ideal_reading(&self, qdd: &[f64], q: &[f64], act: &[f64]) -> Vec<f64> {
        let dot = |r: &[f64], v: &[f64]| r.iter().zip(v).map(|(a, b)| a * b).sum::<f64>();
        let mut y: Vec<f64> = self.ja.iter().map(|r| dot(r, qdd)).collect();
        y.extend(self.js.iter().map(|r| dot(r, q)));
        y.extend_from_slice(act);
        y
    }

    /// Noise rms of each reading.
    pub fn noise_levels(&self, n: &SensorNoise) -> Vec<f64> {
        let mut s = vec![n.acc; self.ja.len()];
        s.extend(std::iter::repeat_n(n.stroke, self.js.len()));
        s.extend(
            self.act_is_force
                .iter()
                .map(|&f| if f { n.force } else { 0.0 }),
        );
        s
    }

    /// Rows (C, Du, Dw) of the readings on the linear model `ss`.
    pub fn output_matrices(&self, ss: &StateSpace) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
        let (na, ns, nact) = self.counts();
        let p = na + ns + nact;
        let (nx, nu, nw) = (ss.a.nrows(), ss.b.ncols(), ss.d.ncols());
        let nq = self.nq;
        let mut c = Mat::<f64>::zeros(p, nx);
        let mut du = Mat::<f64>::zeros(p, nu);
        let mut dw = Mat::<f64>::zeros(p, nw);
        for (k, r) in self.ja.iter().enumerate() {
            for (i, &f) in r.iter().enumerate() {
                if f == 0.0 {
                    continue;
                }
                for j in 0..nx {
                    c[(k, j)] += f * ss.a[(2 * i + 1, j)];
                }
                for j in 0..nu {
                    du[(k, j)] += f * ss.b[(2 * i + 1, j)];
                }
                for j in 0..nw {
                    dw[(k, j)] += f * ss.d[(2 * i + 1, j)];
                }
            }
        }
        for (k, r) in self.js.iter().enumerate() {
            for (i, &f) in r.iter().enumerate() {
                c[(na + k, 2 * i)] = f;
            }
        }
        for j in 0..nact {
            c[(na + ns + j, 2 * nq + j)] = 1.0;
        }
        (c, du, dw)
    }
}

/// The paper's leaky double integrator, Tustin-discretised (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Integrator {
    /// Corner ω_c, rad/s.
    pub omega_c: f64,
    /// Damping ζ.
    pub zeta: f64,
    /// Sample period h, s.
    pub h: f64,
    ad: [[f64; 2]; 2],
    bd: [f64; 2],
}

impl Integrator {
    /// Corner `corner_hz` (Hz), damping ζ = 1/√2, period `h` (s).
    pub fn new(corner_hz: f64, h: f64) -> Result<Integrator, SensorError> {
        if !(corner_hz.is_finite() && corner_hz > 0.0) {
            return Err(SensorError::Setting {
                name: "integrator corner (Hz)",
                value: corner_hz,
                why: "must be finite and > 0",
            });
        }
        if !(h.is_finite() && h > 0.0 && corner_hz * h < 0.5) {
            return Err(SensorError::Setting {
                name: "control period (s)",
                value: h,
                why: "must be finite, > 0 and sample the integrator corner (f_c h < 1/2)",
            });
        }
        let wc = 2.0 * std::f64::consts::PI * corner_hz;
        let zeta = INTEGRATOR_ZETA;
        // A = [[0, 1], [−ω², −2ζω]], B = [0, 1]; Tustin: (I − Ah/2)⁻¹ (I + Ah/2), (I − Ah/2)⁻¹ B h/2
        let hh = 0.5 * h;
        let m = [[1.0, -hh], [wc * wc * hh, 1.0 + 2.0 * zeta * wc * hh]];
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        let mi = [
            [m[1][1] / det, -m[0][1] / det],
            [-m[1][0] / det, m[0][0] / det],
        ];
        let p = [[1.0, hh], [-wc * wc * hh, 1.0 - 2.0 * zeta * wc * hh]];
        let mut ad = [[0.0; 2]; 2];
        for i in 0..2 {
            for j in 0..2 {
                ad[i][j] = mi[i][0] * p[0][j] + mi[i][1] * p[1][j];
            }
        }
        let bd = [mi[0][1] * hh, mi[1][1] * hh];
        Ok(Integrator {
            omega_c: wc,
            zeta,
            h,
            ad,
            bd,
        })
    }

    /// One step: state (x̂, v̂) from the previous and the present acceleration samples.
    pub fn step(&self, s: &mut [f64; 2], a_prev: f64, a: f64) {
        let f = a_prev + a;
        let (x, v) = (s[0], s[1]);
        s[0] = self.ad[0][0] * x + self.ad[0][1] * v + self.bd[0] * f;
        s[1] = self.ad[1][0] * x + self.ad[1][1] * v + self.bd[1] * f;
    }

    /// Exact steady-state responses of the discrete integrator to a sampled sine of ω (rad/s):
    /// (X̂/X, V̂/V) as complex numbers (re, im) (module docs).
    pub fn ratios(&self, omega: f64) -> ((f64, f64), (f64, f64)) {
        let wp = 2.0 / self.h * (0.5 * omega * self.h).tan();
        let (dr, di) = (
            self.omega_c * self.omega_c - wp * wp,
            2.0 * self.zeta * self.omega_c * wp,
        );
        let d2 = dr * dr + di * di;
        // n / (dr + j di) = n (dr − j di) / d2
        let div = |n: f64| (n * dr / d2, -n * di / d2);
        (div(-omega * omega), div(-omega * wp))
    }
}

/// A Kalman design on the augmented ZOH model (module docs).
#[derive(Debug, Clone)]
pub struct KalmanDesign {
    /// Φ of the augmented model (plant + track shaping filters).
    pub phi: Mat<f64>,
    /// Γ of the augmented model.
    pub gamma: Mat<f64>,
    /// Measurement matrix on the augmented state.
    pub c: Mat<f64>,
    /// Input feedthrough of the measurements.
    pub du: Mat<f64>,
    /// Process noise covariance per period.
    pub qd: Mat<f64>,
    /// Measurement noise covariance.
    pub rd: Mat<f64>,
    /// The filter (gain M, covariances).
    pub filter: DiscreteKalman,
    /// Plant states (the first n of the augmented state).
    pub n_plant: usize,
}

impl KalmanDesign {
    /// Design on the linear model `ss` at control period `h` with the sensors' nominal noise.
    pub fn new(
        vehicle: &Vehicle,
        ss: &StateSpace,
        sensors: &Sensors,
        h: f64,
    ) -> Result<KalmanDesign, SensorError> {
        let err = |e: String| SensorError::Kalman(e);
        let (c0, du, dw) = sensors.output_matrices(ss);
        let scale = (0..c0.nrows())
            .map(|i| {
                (0..c0.ncols())
                    .map(|j| c0[(i, j)].abs())
                    .fold(0.0, f64::max)
            })
            .collect::<Vec<_>>();
        for i in 0..dw.nrows() {
            for j in 0..dw.ncols() {
                if dw[(i, j)].abs() > 1e-12 * scale[i].max(1.0) {
                    return Err(err(format!(
                        "reading {i} has a direct track term ({:e} per unit of {}): not supported",
                        dw[(i, j)],
                        ss.disturbances[j].name
                    )));
                }
            }
        }
        let names = [
            "track.z0",
            "track.z0.rate",
            "track.y0",
            "track.phi0",
            "track.phi0.rate",
        ];
        let idx: Vec<usize> = names
            .iter()
            .map(|n| {
                ss.disturbance(n).ok_or_else(|| {
                    err(format!(
                        "the model has no disturbance \"{n}\" (the track model needs all of {})",
                        names.join(", ")
                    ))
                })
            })
            .collect::<Result<_, _>>()?;
        let speed = ss.speed.unwrap_or(0.0);
        let spec = TrackSpectrum::erri_low();
        // shaping filters: vertical, alignment, cross-level
        let mut blocks = Vec::new();
        for ch in [
            TrackChannel::Vertical,
            TrackChannel::Alignment,
            TrackChannel::CrossLevel,
        ] {
            let f = spec
                .shaping_filter(ch, speed, 0.0)
                .map_err(|e| err(e.to_string()))?;
            blocks.push(f.state_space());
        }
        let nx = ss.a.nrows();
        let nxi: usize = blocks.iter().map(|b| b.0.len()).sum();
        let na = nx + nxi;
        let nu = ss.b.ncols();
        let nact = nx - 2 * sensors.nq;
        let ng = 3 + nact;
        let mut a = Mat::<f64>::zeros(na, na);
        let mut b = Mat::<f64>::zeros(na, nu);
        let mut g = Mat::<f64>::zeros(na, ng);
        for i in 0..nx {
            for j in 0..nx {
                a[(i, j)] = ss.a[(i, j)];
            }
            for j in 0..nu {
                b[(i, j)] = ss.b[(i, j)];
            }
        }
        // w = C_w ξ: displacement = c·ξ, rate = c·A_ξ ξ (c·B_ξ = 0 for these cascades)
        let mut off = nx;
        let chans = [
            (idx[0], Some(idx[1])),
            (idx[2], None),
            (idx[3], Some(idx[4])),
        ];
        for (k, ((am, bm, cm), (wd, wr))) in blocks.iter().zip(chans).enumerate() {
            let m = am.len();
            let cb: f64 = cm.iter().zip(bm).map(|(x, y)| x * y).sum();
            if cb.abs() > 1e-12 * cm.iter().map(|v| v.abs()).fold(0.0, f64::max) {
                return Err(err("track shaping filter with a direct noise term".into()));
            }
            let ca: Vec<f64> = (0..m)
                .map(|j| (0..m).map(|i| cm[i] * am[i][j]).sum())
                .collect();
            for j in 0..m {
                for i in 0..m {
                    a[(off + i, off + j)] = am[i][j];
                }
                for r in 0..nx {
                    let mut v = ss.d[(r, wd)] * cm[j];
                    if let Some(wr) = wr {
                        v += ss.d[(r, wr)] * ca[j];
                    }
                    a[(r, off + j)] = v;
                }
                g[(off + j, k)] = bm[j];
            }
            off += m;
        }
        // actuator model error on the actuator states (module docs), intensity per second
        let mut qc = Mat::<f64>::zeros(ng, ng);
        for k in 0..3 {
            qc[(k, k)] = 1.0;
        }
        let hyd: Vec<Option<f64>> = vehicle
            .desc
            .actuators
            .iter()
            .filter(|x| x.kind != ActuatorKind::Force)
            .map(|x| x.hydraulic.as_ref().map(|h| h.flow_limit.value))
            .collect();
        for j in 0..nact {
            let s = 2 * sensors.nq + j;
            g[(s, 3 + j)] = 1.0;
            let bmax = (0..nu).map(|c| ss.b[(s, c)].abs()).fold(0.0, f64::max);
            let uscale = hyd.get(j).copied().flatten().unwrap_or(1.0);
            let per_period = ACTUATOR_MODEL_ERROR * bmax * uscale * h;
            qc[(3 + j, 3 + j)] = per_period * per_period / h;
        }
        let (phi, gamma) = crate::control::discretize::c2d_zoh(a.as_ref(), b.as_ref(), h)
            .map_err(|e| err(e.to_string()))?;
        let gq = &g * &qc * g.transpose();
        let (qd, _, _) = crate::control::discretize::sampled_lqr_weights(
            a.transpose(),
            Mat::<f64>::zeros(na, 1).as_ref(),
            gq.as_ref(),
            Mat::<f64>::identity(1, 1).as_ref(),
            None,
            h,
        )
        .map_err(|e| err(e.to_string()))?;
        let qd = Mat::from_fn(na, na, |i, j| 0.5 * (qd[(i, j)] + qd[(j, i)]));
        let p = c0.nrows();
        let mut c = Mat::<f64>::zeros(p, na);
        for i in 0..p {
            for j in 0..nx {
                c[(i, j)] = c0[(i, j)];
            }
        }
        let sig = sensors.noise_levels(&SensorNoise::NOMINAL);
        // hydraulic volume: read exactly; a design floor keeps R positive definite
        let floor = |i: usize| if sig[i] > 0.0 { sig[i] } else { 1e-8 };
        let rd = Mat::from_fn(p, p, |i, j| if i == j { floor(i) * floor(i) } else { 0.0 });
        // scaled coordinates x = T x̃ with t_i ≈ √P_ii: 400 steps of the covariance recursion
        // from P = Q_d (monotone towards P, which only sets the scale); the slow estimator modes
        // (ρ ≈ 0.9998 per period for the hydraulic vehicle) need this: with the balancing of A
        // alone the DARE failed for that vehicle (README)
        let t = {
            use faer::linalg::solvers::Solve;
            let mut pk = qd.clone();
            for _ in 0..400 {
                let sm = &c * &pk * c.transpose() + &rd;
                let cp = &c * &pk;
                let k = sm.partial_piv_lu().solve(&cp);
                let pf = &pk - cp.transpose() * k;
                let nx = &phi * pf * phi.transpose() + &qd;
                pk = Mat::from_fn(na, na, |i, j| 0.5 * (nx[(i, j)] + nx[(j, i)]));
            }
            let bal = crate::synth::balance(&a);
            (0..na)
                .map(|i| {
                    let v = pk[(i, i)].sqrt();
                    if v.is_finite() && v > 0.0 {
                        v
                    } else {
                        bal[i]
                    }
                })
                .collect::<Vec<f64>>()
        };
        let filter = dkalman(phi.as_ref(), c.as_ref(), qd.as_ref(), rd.as_ref(), Some(&t))
            .map_err(|e| {
                err(format!(
                    "the dual DARE (Φᵀ, Cᵀ, Q_d, R) failed: {e} (in the dual problem \"not \
                     stabilisable\" reads \"not detectable from the sensors\")"
                ))
            })?;
        Ok(KalmanDesign {
            phi,
            gamma,
            c,
            du,
            qd,
            rd,
            filter,
            n_plant: nx,
        })
    }
}

/// The measurement of a sampled controller: a prototype, started afresh for every run.
#[derive(Debug, Clone, Default)]
pub enum Measurement {
    /// The exact linear-model state ([`RailcarPlant::linear_state`]).
    #[default]
    Exact,
    /// Sasaki's sensors and reconstruction.
    Paper {
        /// The sensors.
        sensors: Arc<Sensors>,
        /// The digital integrator.
        integrator: Integrator,
    },
    /// The same sensors into a Kalman filter.
    Kalman {
        /// The sensors.
        sensors: Arc<Sensors>,
        /// The filter design.
        design: Arc<KalmanDesign>,
    },
}

impl Measurement {
    /// Build the measurement `kind` for the linear model `ss` of `vehicle` at control period `h`,
    /// the default sensor layout, noise `noise` (seeded) and integrator corner `corner_hz`.
    pub fn new(
        kind: MeasurementKind,
        vehicle: &Vehicle,
        ss: &StateSpace,
        h: f64,
        noise: SensorNoise,
        seed: u64,
        corner_hz: f64,
    ) -> Result<Measurement, SensorError> {
        if kind == MeasurementKind::Exact {
            return Ok(Measurement::Exact);
        }
        let layout = SensorLayout::default_for(vehicle)?;
        let sensors = Sensors::new(vehicle, ss, layout, noise, seed)?;
        Ok(match kind {
            MeasurementKind::Paper => Measurement::Paper {
                integrator: Integrator::new(corner_hz, h)?,
                sensors: Arc::new(sensors),
            },
            _ => Measurement::Kalman {
                design: Arc::new(KalmanDesign::new(vehicle, ss, &sensors, h)?),
                sensors: Arc::new(sensors),
            },
        })
    }

    /// Which kind it is.
    pub fn kind(&self) -> MeasurementKind {
        match self {
            Measurement::Exact => MeasurementKind::Exact,
            Measurement::Paper { .. } => MeasurementKind::Paper,
            Measurement::Kalman { .. } => MeasurementKind::Kalman,
        }
    }

    /// A fresh run (filters at rest, the noise stream at its seed).
    pub fn start(&self) -> MeasurementRun {
        let seed = match self {
            Measurement::Exact => 0,
            Measurement::Paper { sensors, .. } | Measurement::Kalman { sensors, .. } => {
                sensors.seed
            }
        };
        MeasurementRun {
            m: self.clone(),
            rng: ChaCha8Rng::seed_from_u64(seed),
            first: true,
            acc_prev: Vec::new(),
            filt: Vec::new(),
            stroke_prev: Vec::new(),
            xhat: Vec::new(),
            last: Vec::new(),
        }
    }
}

/// A measurement in use during one run.
#[derive(Debug, Clone)]
pub struct MeasurementRun {
    m: Measurement,
    rng: ChaCha8Rng,
    first: bool,
    acc_prev: Vec<f64>,
    filt: Vec<[f64; 2]>,
    stroke_prev: Vec<f64>,
    /// Kalman: x̂[k|k−1] (augmented).
    xhat: Vec<f64>,
    /// The last estimate handed out.
    last: Vec<f64>,
}

impl MeasurementRun {
    fn gauss(&mut self) -> f64 {
        // Box–Muller on (0, 1]
        let u1 = 1.0 - self.rng.random::<f64>();
        let u2 = self.rng.random::<f64>();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    /// The readings at a control instant (noisy when the sensors' noise is on).
    fn read(
        &mut self,
        sensors: &Sensors,
        plant: &RailcarPlant,
        x: &[f64],
        u_held: &[f64],
        w: &[f64],
    ) -> Vec<f64> {
        let nq = sensors.nq;
        let mut dx = vec![0.0; x.len()];
        plant.rhs(x, u_held, w, &mut dx);
        let lin = plant.linear_state(x, w);
        let mut y = sensors.ideal_reading(&dx[nq..2 * nq], &x[..nq], &lin[2 * nq..]);
        if !sensors.noise.is_zero() {
            let s = sensors.noise_levels(&sensors.noise);
            for (yi, si) in y.iter_mut().zip(s) {
                let g = self.gauss();
                *yi += si * g;
            }
        }
        y
    }

    /// The state estimate at a control instant from the plant state `x` (which only the
    /// sensors see), the input held over the period that ends now, and the track input `w`.
    pub fn estimate(
        &mut self,
        plant: &RailcarPlant,
        x: &[f64],
        u_held: &[f64],
        w: &[f64],
    ) -> Vec<f64> {
        let m = self.m.clone();
        let z = match &m {
            Measurement::Exact => plant.linear_state(x, w),
            Measurement::Paper {
                sensors,
                integrator,
            } => {
                let y = self.read(sensors, plant, x, u_held, w);
                self.paper(sensors, integrator, &y)
            }
            Measurement::Kalman { sensors, design } => {
                let y = self.read(sensors, plant, x, u_held, w);
                self.kalman(design, &y, u_held)
            }
        };
        self.first = false;
        self.last = z.clone();
        z
    }

    /// Tell the estimator the input applied from this instant on (Kalman prediction).
    pub fn applied(&mut self, u: &[f64]) {
        if let Measurement::Kalman { design, .. } = &self.m {
            let d = design.clone();
            let n = d.phi.nrows();
            let xf = std::mem::take(&mut self.xhat);
            let mut xp = vec![0.0; n];
            for (i, v) in xp.iter_mut().enumerate() {
                let mut s = 0.0;
                for (j, xj) in xf.iter().enumerate() {
                    s += d.phi[(i, j)] * xj;
                }
                for (j, uj) in u.iter().enumerate() {
                    s += d.gamma[(i, j)] * uj;
                }
                *v = s;
            }
            self.xhat = xp;
        }
    }

    /// u = −Kd x̂ at a control instant: estimate, multiply, and tell the estimator. `u` holds the
    /// input of the period that ends now on entry and the new one on return.
    pub fn control(
        &mut self,
        plant: &RailcarPlant,
        kd: &Mat<f64>,
        x: &[f64],
        w: &[f64],
        u: &mut [f64],
    ) {
        let z = self.estimate(plant, x, u, w);
        crate::sim::railcar::gain_times(kd, &z, u);
        self.applied(u);
    }

    fn paper(&mut self, s: &Sensors, integ: &Integrator, y: &[f64]) -> Vec<f64> {
        let (na, ns, nact) = s.counts();
        let nq = s.nq;
        let acc = &y[..na];
        let strokes = &y[na..na + ns];
        // carbody accelerations at the centre of gravity
        let qdd_c: Vec<f64> = s
            .ja_inv
            .iter()
            .map(|r| r.iter().zip(acc).map(|(a, b)| a * b).sum())
            .collect();
        if self.first {
            self.acc_prev = qdd_c.clone();
            self.filt = vec![[0.0; 2]; qdd_c.len()];
            self.stroke_prev = strokes.to_vec();
        }
        for (k, st) in self.filt.iter_mut().enumerate() {
            integ.step(st, self.acc_prev[k], qdd_c[k]);
        }
        self.acc_prev = qdd_c;
        let mut q = vec![0.0; nq];
        let mut qd = vec![0.0; nq];
        for (k, &i) in s.cb.iter().enumerate() {
            q[i] = self.filt[k][0];
            qd[i] = self.filt[k][1];
        }
        // truck from the strokes
        let rate: Vec<f64> = strokes
            .iter()
            .zip(&self.stroke_prev)
            .map(|(a, b)| (a - b) / integ.h)
            .collect();
        self.stroke_prev = strokes.to_vec();
        let rel = |m: &[f64], qq: &[f64], k: usize| {
            m[k] - s.js[k]
                .iter()
                .zip(qq)
                .enumerate()
                .filter(|(i, _)| s.cb.contains(i))
                .map(|(_, (a, b))| a * b)
                .sum::<f64>()
        };
        let rs: Vec<f64> = (0..ns).map(|k| rel(strokes, &q, k)).collect();
        let rv: Vec<f64> = (0..ns).map(|k| rel(&rate, &qd, k)).collect();
        for (k, &i) in s.tr.iter().enumerate() {
            q[i] = s.jt_inv[k].iter().zip(&rs).map(|(a, b)| a * b).sum();
            qd[i] = s.jt_inv[k].iter().zip(&rv).map(|(a, b)| a * b).sum();
        }
        let mut z = Vec::with_capacity(2 * nq + nact);
        for i in 0..nq {
            z.push(q[i]);
            z.push(qd[i]);
        }
        z.extend_from_slice(&y[na + ns..]);
        z
    }

    fn kalman(&mut self, d: &KalmanDesign, y: &[f64], u_held: &[f64]) -> Vec<f64> {
        let n = d.phi.nrows();
        if self.first || self.xhat.len() != n {
            self.xhat = vec![0.0; n];
        }
        let p = y.len();
        let mut innov = vec![0.0; p];
        for (i, e) in innov.iter_mut().enumerate() {
            let mut v = y[i];
            for (j, uj) in u_held.iter().enumerate() {
                v -= d.du[(i, j)] * uj;
            }
            for (j, xj) in self.xhat.iter().enumerate() {
                v -= d.c[(i, j)] * xj;
            }
            *e = v;
        }
        let m = &d.filter.m;
        for i in 0..n {
            let mut v = 0.0;
            for (j, ej) in innov.iter().enumerate() {
                v += m[(i, j)] * ej;
            }
            self.xhat[i] += v;
        }
        self.xhat[..d.n_plant].to_vec()
    }

    /// The last estimate handed out (empty before the first control instant).
    pub fn last(&self) -> &[f64] {
        &self.last
    }
}
