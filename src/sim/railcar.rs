//! Nonlinear 7-DOF railcar plant: the vehicle file's bodies, elements and creep (small-angle
//! kinematics, the same Jacobians as the linear view), bump stops on the element strokes, and the
//! actuators' nonlinear physics from [`crate::physics`] — pneumatic chambers (orifice flow,
//! polytropic air, saturation of the valve duties) and hydraulic lines (Boyle accumulators,
//! laminar chokes, flow-valve lag and limit).
//!
//! State: x = [q, q̇, actuator states] with two chamber pressures (Pa) per pneumatic actuator and
//! (V, Q_valve) per hydraulic actuator. The controller acts on the linear model's state
//! ([`RailcarPlant::linear_state`]: the interleaved q, q̇ and the actuator force or volume),
//! exactly or as reconstructed from sensors ([`super::sensors`]).
//!
//! The pneumatic valve sets are either modelled by their mean flow over a PWM period (duty ×
//! full-open flow, [`crate::physics::pneumatic`]) or driven valve by valve ([`ValveBank`],
//! [`run_pwm`]: Sasaki's PWM sets with their delays, integrated event-exactly).
//!
//! Creep is Kalker's linear law (the linear model's K, C and disturbance terms) by default; with
//! [`RailcarPlant::with_adhesion_limit`] each contact's force is saturated at μN
//! ([`crate::physics::creep::saturation_factor`], Shen–Hedrick–Elkins). The normal load N is the
//! static wheel load from the model's masses (module docs of that method).
use crate::linear::{PneumaticInputs, StateSpace};
use crate::model::vehicle::ActuatorKind;
use crate::model::Vehicle;
use crate::physics::hydraulic::HydraulicActuator;
use crate::physics::pneumatic::PneumaticActuator;
use faer::Mat;

/// One actuator's hardware.
#[derive(Debug, Clone)]
enum Hardware {
    Force,
    Pneumatic(PneumaticActuator),
    Hydraulic {
        phys: HydraulicActuator,
        omega_b: f64,
        q_max: f64,
        /// Supply pressure, Pa (abs).
        p_supply: f64,
    },
}

/// One rigid truck's wheel–rail contact, for the saturating creep option.
#[derive(Debug, Clone)]
struct CreepContact {
    file: crate::model::vehicle::CreepFile,
    /// Coordinates of the truck's lateral displacement and yaw, disturbance index of y0.
    iy: usize,
    ipsi: usize,
    iy0: usize,
}

#[derive(Debug, Clone)]
struct Act {
    jq: Vec<f64>,
    jp: Vec<f64>,
    hw: Hardware,
    /// Index of its first state in x.
    state: usize,
    /// Index of its first input in u (linear-model input order).
    input: usize,
}

/// The nonlinear plant.
#[derive(Debug, Clone)]
pub struct RailcarPlant {
    nq: usize,
    nw: usize,
    minv: Vec<f64>,
    k: Mat<f64>,
    c: Mat<f64>,
    fw: Mat<f64>,
    bumps: Vec<(Vec<f64>, Vec<f64>, f64, f64)>,
    acts: Vec<Act>,
    prescribed: Vec<(usize, Option<usize>)>,
    combined: bool,
    n: usize,
    ideal_valves: bool,
    speed: f64,
    creep: Vec<CreepContact>,
    /// Static normal load per wheel, N.
    wheel_load: f64,
    /// Adhesion coefficient μ when the creep forces saturate (None: linear Kalker).
    adhesion: Option<f64>,
}

impl RailcarPlant {
    /// Build the plant of `vehicle` from its linear model `ss` (assembled at the running speed
    /// and with the input layout the controller uses).
    pub fn new(vehicle: &Vehicle, ss: &StateSpace, inputs: PneumaticInputs) -> RailcarPlant {
        let so = &ss.second_order;
        let nq = so.coords.len();
        let k = &so.k_elements + &so.k_creep;
        let c = &so.c_elements + &so.c_creep;
        let mut acts = Vec::new();
        let mut state = 2 * nq;
        let mut input = 0;
        for (a, j) in vehicle.desc.actuators.iter().zip(&so.actuators) {
            let (hw, ns, ni) = match a.kind {
                ActuatorKind::Force => (Hardware::Force, 0, 1),
                ActuatorKind::Pneumatic => {
                    let p = PneumaticActuator::from_file(a.pneumatic.as_ref().expect("validated"));
                    (
                        Hardware::Pneumatic(p),
                        2,
                        if inputs == PneumaticInputs::Combined {
                            1
                        } else {
                            2
                        },
                    )
                }
                ActuatorKind::Hydraulic => {
                    let h = a.hydraulic.as_ref().expect("validated");
                    (
                        Hardware::Hydraulic {
                            phys: HydraulicActuator::from_file(h),
                            omega_b: 2.0 * std::f64::consts::PI * h.valve_bandwidth.value,
                            q_max: h.flow_limit.value,
                            p_supply: h.supply_pressure.value,
                        },
                        2,
                        1,
                    )
                }
            };
            acts.push(Act {
                jq: j.jq.clone(),
                jp: j.jp.clone(),
                hw,
                state,
                input,
            });
            state += ns;
            input += ni;
        }
        let coord = |name: String| so.coords.iter().position(|c| c.name == name);
        let creep = vehicle
            .desc
            .creep
            .iter()
            .filter_map(|cr| {
                let y0 = vehicle
                    .desc
                    .prescribed
                    .iter()
                    .find(|p| p.name == cr.track)?
                    .coordinates
                    .iter()
                    .find(|c| c.dof == crate::model::vehicle::Dof::Y)?;
                Some(CreepContact {
                    file: cr.clone(),
                    iy: coord(format!("{}.y", cr.body))?,
                    ipsi: coord(format!("{}.yaw", cr.body))?,
                    iy0: ss
                        .disturbances
                        .iter()
                        .position(|d| d.name == y0.displacement.name)?,
                })
            })
            .collect::<Vec<_>>();
        // static wheel load: every body's largest translational inertia (the truck's lateral
        // mass includes its wheelsets) carried by the four wheels of each rigid truck
        let mass: f64 = vehicle
            .desc
            .bodies
            .iter()
            .map(|b| {
                b.dofs
                    .iter()
                    .filter(|d| {
                        use crate::model::vehicle::Dof;
                        matches!(d.dof, Dof::X | Dof::Y | Dof::Z)
                    })
                    .map(|d| d.inertia.value)
                    .fold(0.0, f64::max)
            })
            .sum();
        let wheel_load = crate::physics::gas::G0 * mass / (4.0 * creep.len().max(1) as f64);
        RailcarPlant {
            nq,
            nw: ss.disturbances.len(),
            minv: (0..nq).map(|i| 1.0 / so.m[(i, i)]).collect(),
            k,
            c,
            fw: so.fw_elements.clone(),
            bumps: so
                .elements
                .iter()
                .filter_map(|e| {
                    e.bump_stop
                        .map(|(cl, kb)| (e.jq.clone(), e.jp.clone(), cl, kb))
                })
                .collect(),
            acts,
            prescribed: so.prescribed.clone(),
            combined: inputs == PneumaticInputs::Combined,
            n: state,
            ideal_valves: false,
            speed: ss.speed.unwrap_or(1.0),
            creep,
            wheel_load,
            adhesion: None,
        }
    }

    /// Saturate each wheel–rail contact's creep force at the adhesion limit μN (Shen–Hedrick–Elkins
    /// cubic on the resultant of Kalker's linear forces, [`crate::physics::creep::saturation_factor`]).
    ///
    /// Assumptions (documented): N is the *static* wheel load, g × (the sum over the bodies of
    /// each body's largest translational inertia, so the rigid truck's lateral mass counts its
    /// wheelsets) / (4 wheels per creep truck) — 54.5 kN for the Sasaki models, the Manchester
    /// benchmark's wheel load (railway.md §1.4); the dynamic load transfer of the vertical and roll
    /// motion is neglected; spin creep is neglected as in the linear law. Without saturation (the
    /// default) the plant is exactly the linear Kalker model. Errors: μ not finite and > 0.
    pub fn with_adhesion_limit(mut self, mu: f64) -> Result<Self, String> {
        if !(mu.is_finite() && mu > 0.0) {
            return Err(format!(
                "adhesion coefficient {mu} is invalid (must be finite and > 0)"
            ));
        }
        self.adhesion = Some(mu);
        Ok(self)
    }

    /// Static normal load per wheel used by the adhesion limit, N.
    pub fn wheel_load(&self) -> f64 {
        self.wheel_load
    }

    /// Per creep truck, the four contacts' creep forces (F_x, F_y) in N as the plant applies them
    /// (saturated when the adhesion limit is on).
    pub fn creep_forces(&self, x: &[f64], w: &[f64]) -> Vec<[(f64, f64); 4]> {
        self.creep
            .iter()
            .map(|c| {
                let nq = self.nq;
                let s = [x[c.iy], x[c.ipsi], x[nq + c.iy], x[nq + c.ipsi], w[c.iy0]];
                let f = crate::physics::creep::contact_forces(&c.file, self.speed, s);
                match self.adhesion {
                    None => f,
                    Some(mu) => f.map(|(fx, fy)| {
                        let e = crate::physics::creep::saturation_factor(
                            fx.hypot(fy),
                            mu * self.wheel_load,
                        );
                        (e * fx, e * fy)
                    }),
                }
            })
            .collect()
    }

    /// Generalised-force correction of the saturated creep over the linear one (added to the
    /// linear K, C and disturbance terms, which hold the unsaturated law).
    fn creep_saturation(&self, x: &[f64], w: &[f64], f: &mut [f64]) {
        let Some(mu) = self.adhesion else { return };
        let nq = self.nq;
        for c in &self.creep {
            let s = [x[c.iy], x[c.ipsi], x[nq + c.iy], x[nq + c.ipsi], w[c.iy0]];
            let forces = crate::physics::creep::contact_forces(&c.file, self.speed, s);
            let pts = crate::physics::creep::contact_points(&c.file);
            for (&(fx, fy), &(xj, yj)) in forces.iter().zip(&pts) {
                let e =
                    crate::physics::creep::saturation_factor(fx.hypot(fy), mu * self.wheel_load);
                let (dx, dy) = ((e - 1.0) * fx, (e - 1.0) * fy);
                f[c.iy] += dy;
                f[c.ipsi] += xj * dy - yj * dx;
            }
        }
    }

    /// Idealise the hydraulic flow valves (delivered flow = command, no lag, no limit): the
    /// hardware the linear model describes, for checking the linearisation itself.
    pub fn with_ideal_valves(mut self) -> Self {
        self.ideal_valves = true;
        self
    }

    /// Number of states of the nonlinear plant.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True when the plant has no state (never for a valid vehicle).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Rest state: mid-stroke, balancing pressures, empty valve flows.
    pub fn initial_state(&self) -> Vec<f64> {
        let mut x = vec![0.0; self.n];
        for a in &self.acts {
            if let Hardware::Pneumatic(p) = &a.hw {
                x[a.state] = p.p10;
                x[a.state + 1] = p.p20();
            }
        }
        x
    }

    fn stroke(&self, jq: &[f64], jp: &[f64], x: &[f64], w: &[f64]) -> (f64, f64) {
        let nq = self.nq;
        let mut s = 0.0;
        let mut v = 0.0;
        for i in 0..nq {
            s += jq[i] * x[i];
            v += jq[i] * x[nq + i];
        }
        for (pi, &(d, r)) in self.prescribed.iter().enumerate() {
            if jp[pi] != 0.0 {
                s += jp[pi] * w[d];
                if let Some(r) = r {
                    v += jp[pi] * w[r];
                }
            }
        }
        (s, v)
    }

    /// Actuator forces (N) at state x.
    pub fn actuator_forces(&self, x: &[f64], u: &[f64], w: &[f64]) -> Vec<f64> {
        self.acts
            .iter()
            .map(|a| match &a.hw {
                Hardware::Force => u[a.input],
                Hardware::Pneumatic(p) => p.force(x[a.state], x[a.state + 1]),
                Hardware::Hydraulic { phys, .. } => {
                    let (s, v) = self.stroke(&a.jq, &a.jp, x, w);
                    let q = if self.ideal_valves {
                        u[a.input]
                    } else {
                        x[a.state + 1]
                    };
                    phys.force(x[a.state], s, v, q).unwrap_or(0.0)
                }
            })
            .collect()
    }

    /// Right-hand side ẋ = f(x, u, w) with u in the linear model's input units.
    pub fn rhs(&self, x: &[f64], u: &[f64], w: &[f64], dx: &mut [f64]) {
        self.rhs_with_valves(x, u, None, w, dx)
    }

    /// Right-hand side with the pneumatic valve sets' instantaneous open-area fractions given per
    /// pneumatic actuator as [head charge, head exhaust, rod charge, rod exhaust] (each 0–1 of the
    /// fully open set) instead of the mean-flow duties derived from u.
    pub fn rhs_with_valves(
        &self,
        x: &[f64],
        u: &[f64],
        areas: Option<&[[f64; 4]]>,
        w: &[f64],
        dx: &mut [f64],
    ) {
        let nq = self.nq;
        let mut f = vec![0.0; nq];
        for (i, fi) in f.iter_mut().enumerate() {
            let mut s = 0.0;
            for j in 0..nq {
                s -= self.k[(i, j)] * x[j] + self.c[(i, j)] * x[nq + j];
            }
            for (j, wj) in w.iter().enumerate().take(self.nw) {
                s += self.fw[(i, j)] * wj;
            }
            *fi = s;
        }
        for (jq, jp, cl, kb) in &self.bumps {
            let (s, _) = self.stroke(jq, jp, x, w);
            let over = if s > *cl {
                s - cl
            } else if s < -cl {
                s + cl
            } else {
                0.0
            };
            if over != 0.0 {
                for (fi, ji) in f.iter_mut().zip(jq) {
                    *fi -= kb * over * ji;
                }
            }
        }
        self.creep_saturation(x, w, &mut f);
        let forces = self.actuator_forces(x, u, w);
        let mut pn_index = 0;
        for (a, fa) in self.acts.iter().zip(&forces) {
            for (fi, ji) in f.iter_mut().zip(&a.jq) {
                *fi += ji * fa;
            }
            match &a.hw {
                Hardware::Force => {}
                Hardware::Pneumatic(p) => {
                    let (s, v) = self.stroke(&a.jq, &a.jp, x, w);
                    if let Some(ar) = areas {
                        let (p1, p2) = (x[a.state], x[a.state + 1]);
                        let f = ar.get(pn_index).copied().unwrap_or([0.0; 4]);
                        pn_index += 1;
                        // the mean-flow law with the instantaneous open areas: ν = ṁ/ṁ_charge
                        let nu = |pr: f64, wc: f64, wd: f64| {
                            let c = p.charge_flow(pr);
                            if c > 0.0 {
                                p.chamber_inflow(pr, wc, wd) / c
                            } else {
                                0.0
                            }
                        };
                        let (d1, d2) =
                            p.pressure_rates(p1, p2, s, v, nu(p1, f[0], f[1]), nu(p2, f[2], f[3]));
                        dx[a.state] = d1;
                        dx[a.state + 1] = d2;
                        continue;
                    }
                    let (n1, n2) = if self.combined {
                        (u[a.input], -u[a.input])
                    } else {
                        (u[a.input], u[a.input + 1])
                    };
                    let (p1, p2) = (x[a.state], x[a.state + 1]);
                    // saturation: the valves realise ν only inside [−ṁ_d/ṁ_c, 1]
                    let clip = |nu: f64, pr: f64| {
                        let (lo, hi) = p.equivalent_duty_range(pr);
                        nu.clamp(lo, hi)
                    };
                    let (d1, d2) = p.pressure_rates(p1, p2, s, v, clip(n1, p1), clip(n2, p2));
                    dx[a.state] = d1;
                    dx[a.state + 1] = d2;
                }
                Hardware::Hydraulic { omega_b, q_max, .. } => {
                    if self.ideal_valves {
                        dx[a.state] = u[a.input];
                        dx[a.state + 1] = 0.0;
                    } else {
                        let qcmd = u[a.input].clamp(-q_max, *q_max);
                        dx[a.state] = x[a.state + 1];
                        dx[a.state + 1] = omega_b * (qcmd - x[a.state + 1]);
                    }
                }
            }
        }
        for i in 0..nq {
            dx[i] = x[nq + i];
            dx[nq + i] = f[i] * self.minv[i];
        }
    }

    /// Air held in the pneumatic chambers at state x, Σ P V/(R T(P)), kg (0 without pneumatic
    /// actuators). With isothermal chambers (n = 1) its rate is exactly the net inflow, so it
    /// checks the flow integrals of a run (mass balance).
    pub fn air_mass(&self, x: &[f64], w: &[f64]) -> f64 {
        self.acts
            .iter()
            .map(|a| match &a.hw {
                Hardware::Pneumatic(p) => {
                    let (s, _) = self.stroke(&a.jq, &a.jp, x, w);
                    let (p1, p2) = (x[a.state], x[a.state + 1]);
                    let (v1, v2) = (p.v01 + p.s1 * s, p.v02 - p.s2 * s);
                    p1 * v1 / (p.gas.r * p.temperature(p1))
                        + p2 * v2 / (p.gas.r * p.temperature(p2))
                }
                _ => 0.0,
            })
            .sum()
    }

    /// Instantaneous flow and power figures of the actuators at (x, u, w), summed over the
    /// actuators, with the pneumatic valve sets' open-area fractions `areas` (as in
    /// [`RailcarPlant::rhs_with_valves`]) or, without them, the mean-flow valve model.
    pub fn flows(&self, x: &[f64], u: &[f64], areas: Option<&[[f64; 4]]>, w: &[f64]) -> Flows {
        let forces = self.actuator_forces(x, u, w);
        let mut fl = Flows::default();
        let mut pn_index = 0;
        for (a, fa) in self.acts.iter().zip(&forces) {
            let (_, v) = self.stroke(&a.jq, &a.jp, x, w);
            fl.mechanical += fa * v;
            fl.mechanical_abs += (fa * v).abs();
            match &a.hw {
                Hardware::Force => {}
                Hardware::Pneumatic(p) => {
                    let (p1, p2) = (x[a.state], x[a.state + 1]);
                    // (charge, exhaust) duties of the head and rod sets
                    let [c1, d1, c2, d2] = match areas {
                        Some(ar) => {
                            let f = ar.get(pn_index).copied().unwrap_or([0.0; 4]);
                            pn_index += 1;
                            f
                        }
                        None => {
                            let (n1, n2) = if self.combined {
                                (u[a.input], -u[a.input])
                            } else {
                                (u[a.input], u[a.input + 1])
                            };
                            let duties = |nu: f64, pr: f64| {
                                let (lo, hi) = p.equivalent_duty_range(pr);
                                p.valve_duties(nu.clamp(lo, hi), pr)
                            };
                            let ((c1, d1), (c2, d2)) = (duties(n1, p1), duties(n2, p2));
                            [c1, d1, c2, d2]
                        }
                    };
                    fl.supply_mass += c1 * p.charge_flow(p1) + c2 * p.charge_flow(p2);
                    fl.exhaust_mass += d1 * p.discharge_flow(p1) + d2 * p.discharge_flow(p2);
                }
                Hardware::Hydraulic {
                    q_max, p_supply, ..
                } => {
                    let q = if self.ideal_valves {
                        u[a.input]
                    } else {
                        x[a.state + 1].clamp(-q_max, *q_max)
                    };
                    fl.hydraulic_supply += (p_supply - crate::physics::gas::P_ATM) * q.abs();
                }
            }
        }
        fl
    }

    /// The linear model's state (interleaved q, q̇, then each actuator's force or volume).
    pub fn linear_state(&self, x: &[f64], w: &[f64]) -> Vec<f64> {
        let nq = self.nq;
        let mut z = Vec::with_capacity(2 * nq + self.acts.len());
        for i in 0..nq {
            z.push(x[i]);
            z.push(x[nq + i]);
        }
        let _ = w;
        for a in &self.acts {
            match &a.hw {
                Hardware::Force => {}
                Hardware::Pneumatic(p) => z.push(p.force(x[a.state], x[a.state + 1])),
                Hardware::Hydraulic { .. } => z.push(x[a.state]),
            }
        }
        z
    }

    /// Generalised displacement q_i of the state x.
    pub fn coordinate(&self, x: &[f64], i: usize) -> f64 {
        x[i]
    }
}

/// Sinusoidal excitation of the rolling-stock test plant (Sasaki Fig 6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// Vertical: z0 = A sin ωt, ż0 = Aω cos ωt.
    Vertical,
    /// Lateral alignment: y0 = A sin ωt.
    Lateral,
    /// Rolling (cross-level): φ0 = A sin ωt, φ̇0 = Aω cos ωt.
    Rolling,
}

/// Disturbance vector of a test-plant sine for Sasaki's w = [z0, ż0, y0, φ0, φ̇0] at time t.
pub fn test_plant_sine(ch: Channel, amplitude: f64, omega: f64, t: f64, w: &mut [f64]) {
    w.iter_mut().for_each(|v| *v = 0.0);
    let (s, c) = (
        amplitude * (omega * t).sin(),
        amplitude * omega * (omega * t).cos(),
    );
    match ch {
        Channel::Vertical => {
            w[0] = s;
            w[1] = c;
        }
        Channel::Lateral => w[2] = s,
        Channel::Rolling => {
            w[3] = s;
            w[4] = c;
        }
    }
}

/// The controller driving the plant.
#[derive(Debug, Clone)]
pub enum Controller {
    /// Valves closed (u = 0).
    Passive,
    /// u = −K x_lin evaluated continuously (at every integrator stage): the loop the linear
    /// closed-loop model describes exactly.
    Continuous(Mat<f64>),
    /// `u[k] = −Kd x̂(t_k)`, held for one period (zero-order hold), as a digital controller; x̂
    /// from `measurement` ([`super::sensors`]: the exact x_lin, or the paper's sensors).
    Sampled {
        /// Gain.
        kd: Mat<f64>,
        /// Control period, s.
        period: f64,
        /// How the controller obtains its state.
        measurement: super::sensors::Measurement,
    },
}

impl Controller {
    /// A fresh run of the sampled controller's measurement (exact for the other controllers).
    fn measurement_run(&self) -> super::sensors::MeasurementRun {
        match self {
            Controller::Sampled { measurement, .. } => measurement.start(),
            _ => super::sensors::Measurement::Exact.start(),
        }
    }
}

/// Flow and power figures of the actuators (instantaneous values from [`RailcarPlant::flows`], or
/// their time integrals from a run: kg and J).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Flows {
    /// Air mass flow from the supply into the chambers through the charge valves, kg/s.
    pub supply_mass: f64,
    /// Air mass flow out of the chambers to the exhaust through the exhaust valves, kg/s.
    pub exhaust_mass: f64,
    /// Hydraulic power drawn from the constant-pressure supply by the flow valves,
    /// (p_s − p_atm)·|Q| (return line at atmospheric pressure), W.
    pub hydraulic_supply: f64,
    /// Net mechanical power of the actuators on the bodies, Σ f·ẋ (ẋ the extension rate), W.
    pub mechanical: f64,
    /// Σ |f·ẋ|, W.
    pub mechanical_abs: f64,
}

impl Flows {
    fn add_scaled(&mut self, o: &Flows, k: f64) {
        self.supply_mass += k * o.supply_mass;
        self.exhaust_mass += k * o.exhaust_mass;
        self.hydraulic_supply += k * o.hydraulic_supply;
        self.mechanical += k * o.mechanical;
        self.mechanical_abs += k * o.mechanical_abs;
    }

    /// Each figure divided by `t` (integrals over a run → means).
    pub fn per(&self, t: f64) -> Flows {
        let mut m = Flows::default();
        m.add_scaled(self, 1.0 / t);
        m
    }
}

/// RK4 weights of the four stages (for quadratures carried along a step).
const RK4_WEIGHTS: [f64; 4] = [1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0];

/// u = −K z.
pub(crate) fn gain_times(k: &Mat<f64>, z: &[f64], u: &mut [f64]) {
    for (i, ui) in u.iter_mut().enumerate() {
        let mut s = 0.0;
        for (j, zj) in z.iter().enumerate() {
            s -= k[(i, j)] * zj;
        }
        *ui = s;
    }
}

/// Classical fixed-step RK4 with its stage buffers; `f(stage, t, x, ẋ)` is called at the stages
/// 0 (t), 1 and 2 (t + h/2) and 3 (t + h), so callers can hold inputs per stage.
pub(crate) struct Rk4 {
    k: [Vec<f64>; 4],
    xs: Vec<f64>,
}

impl Rk4 {
    pub(crate) fn new(n: usize) -> Self {
        Rk4 {
            k: [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            xs: vec![0.0; n],
        }
    }

    pub(crate) fn step(
        &mut self,
        x: &mut [f64],
        t: f64,
        h: f64,
        mut f: impl FnMut(usize, f64, &[f64], &mut [f64]),
    ) {
        let [k1, k2, k3, k4] = &mut self.k;
        let xs = &mut self.xs;
        f(0, t, x, k1);
        for i in 0..x.len() {
            xs[i] = x[i] + 0.5 * h * k1[i];
        }
        f(1, t + 0.5 * h, xs, k2);
        for i in 0..x.len() {
            xs[i] = x[i] + 0.5 * h * k2[i];
        }
        f(2, t + 0.5 * h, xs, k3);
        for i in 0..x.len() {
            xs[i] = x[i] + h * k3[i];
        }
        f(3, t + h, xs, k4);
        for i in 0..x.len() {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
}

/// Steady-state amplitude ratio of a sine excitation: the carbody coordinate `coord`'s amplitude
/// over the excitation amplitude, from a fixed-step RK4 run (step `dt`, an integer fraction of the
/// control period) of `settle` periods of the excitation followed by `measure` periods over which
/// the response's Fourier coefficient at ω is computed (exact for a periodic steady state).
#[allow(clippy::too_many_arguments)]
pub fn sine_amplitude_ratio(
    plant: &RailcarPlant,
    ctl: &Controller,
    nu: usize,
    ch: Channel,
    amplitude: f64,
    omega: f64,
    coord: usize,
    dt: f64,
    settle: usize,
    measure: usize,
) -> f64 {
    let period = 2.0 * std::f64::consts::PI / omega;
    let t_end = (settle + measure) as f64 * period;
    let mut cs = [None; 3];
    cs[0] = Some(coord);
    let tr = run_sine(plant, ctl, nu, ch, amplitude, omega, t_end, dt, None, cs);
    amplitude_at(&tr.t, &tr.z, omega, settle as f64 * period) / amplitude
}

/// A recorded run: time and the carbody displacements (z, y, roll) at every integrator step.
#[derive(Debug, Clone, Default)]
pub struct RailcarTrace {
    /// Time, s.
    pub t: Vec<f64>,
    /// Carbody vertical displacement, m.
    pub z: Vec<f64>,
    /// Carbody lateral displacement, m.
    pub y: Vec<f64>,
    /// Carbody roll, rad.
    pub roll: Vec<f64>,
}

/// Run the plant under `ctl` with test-plant excitation for `t_end` s (fixed-step RK4 `dt`, an
/// integer fraction of the control period); the controller is switched off (valves closed, u = 0)
/// from `cut_off` on, if given — Sasaki's Fig 7 experiment. `coords` are the indices of the
/// carbody z, y, roll coordinates (None if absent).
#[allow(clippy::too_many_arguments)]
pub fn run_sine(
    plant: &RailcarPlant,
    ctl: &Controller,
    nu: usize,
    ch: Channel,
    amplitude: f64,
    omega: f64,
    t_end: f64,
    dt: f64,
    cut_off: Option<f64>,
    coords: [Option<usize>; 3],
) -> RailcarTrace {
    let mut x = plant.initial_state();
    let n = x.len();
    let mut w = vec![0.0; 5];
    let mut u = vec![0.0; nu];
    let mut rk = Rk4::new(n);
    let steps = (t_end / dt).ceil() as usize;
    let h = t_end / steps as f64;
    let sample_every = match ctl {
        Controller::Sampled { period, .. } => ((period / h).round() as usize).max(1),
        _ => 1,
    };
    let mut meas = ctl.measurement_run();
    let mut tr = RailcarTrace::default();
    let rec = |tr: &mut RailcarTrace, t: f64, x: &[f64]| {
        tr.t.push(t);
        let g = |i: Option<usize>| i.map_or(0.0, |i| x[i]);
        tr.z.push(g(coords[0]));
        tr.y.push(g(coords[1]));
        tr.roll.push(g(coords[2]));
    };
    rec(&mut tr, 0.0, &x);
    for step in 0..steps {
        let t = step as f64 * h;
        let active = cut_off.is_none_or(|tc| t < tc);
        if !active {
            u.iter_mut().for_each(|v| *v = 0.0);
        } else if let Controller::Sampled { kd, .. } = ctl {
            if step % sample_every == 0 {
                test_plant_sine(ch, amplitude, omega, t, &mut w);
                meas.control(plant, kd, &x, &w, &mut u);
            }
        }
        let mut eval = |tt: f64, xv: &[f64], dxv: &mut [f64]| {
            test_plant_sine(ch, amplitude, omega, tt, &mut w);
            if active {
                if let Controller::Continuous(k) = ctl {
                    gain_times(k, &plant.linear_state(xv, &w), &mut u);
                }
            }
            plant.rhs(xv, &u, &w, dxv);
        };
        rk.step(&mut x, t, h, |_, tt, xv, dxv| eval(tt, xv, dxv));
        rec(&mut tr, t + h, &x);
    }
    tr
}

/// Amplitude of the component at ω of `x` over the samples with t ≥ t0 (an integer number of
/// periods is taken from the end, so the projection is exact for a periodic steady state).
pub fn amplitude_at(t: &[f64], x: &[f64], omega: f64, t0: f64) -> f64 {
    let period = 2.0 * std::f64::consts::PI / omega;
    let t_last = *t.last().unwrap_or(&0.0);
    let periods = ((t_last - t0) / period).floor().max(1.0);
    let start = t_last - periods * period;
    let (mut s, mut c, mut tot) = (0.0, 0.0, 0.0);
    for k in 1..t.len() {
        if t[k] > start + 1e-12 {
            let dt = t[k] - t[k - 1];
            s += x[k] * (omega * t[k]).sin() * dt;
            c += x[k] * (omega * t[k]).cos() * dt;
            tot += dt;
        }
    }
    if tot == 0.0 {
        return 0.0;
    }
    2.0 * (s * s + c * c).sqrt() / tot
}

/// Run the plant under `ctl` for `t_end` s with the disturbance vector given on the RK4 half-step
/// grid (`w_grid[k]` is w at t = k·h/2, h = `dt`); `record(t, x, ẋ)` is called after every step.
/// Returns the time integrals of the actuators' [`Flows`] over the steps from `flows_from` on
/// (RK4 quadrature along the steps; pneumatic valves by their mean flow).
#[allow(clippy::too_many_arguments)]
pub fn run_with_disturbance(
    plant: &RailcarPlant,
    ctl: &Controller,
    nu: usize,
    w_grid: &[[f64; 5]],
    t_end: f64,
    dt: f64,
    flows_from: f64,
    mut record: impl FnMut(f64, &[f64], &[f64]),
) -> Flows {
    let mut total = Flows::default();
    let mut x = plant.initial_state();
    let n = x.len();
    let mut u = vec![0.0; nu];
    let mut rk = Rk4::new(n);
    let mut dx_rec = vec![0.0; n];
    let mut meas = ctl.measurement_run();
    let steps = ((t_end / dt).round() as usize).min(w_grid.len().saturating_sub(1) / 2);
    let h = dt;
    let sample_every = match ctl {
        Controller::Sampled { period, .. } => ((period / h).round() as usize).max(1),
        _ => 1,
    };
    for step in 0..steps {
        let t = step as f64 * h;
        let w0 = &w_grid[2 * step];
        let w1 = &w_grid[2 * step + 1];
        let w2 = &w_grid[2 * step + 2];
        if let Controller::Sampled { kd, .. } = ctl {
            if step % sample_every == 0 {
                meas.control(plant, kd, &x, w0, &mut u);
            }
        }
        let eval = |xv: &[f64], w: &[f64; 5], dxv: &mut [f64], u: &mut [f64]| {
            if let Controller::Continuous(k) = ctl {
                gain_times(k, &plant.linear_state(xv, w), u);
            }
            plant.rhs(xv, u, w, dxv);
        };
        let ws = [w0, w1, w1, w2];
        let quad = t >= flows_from;
        rk.step(&mut x, t, h, |stage, _, xv, dxv| {
            eval(xv, ws[stage], dxv, &mut u);
            if quad {
                total.add_scaled(
                    &plant.flows(xv, &u, None, ws[stage]),
                    RK4_WEIGHTS[stage] * h,
                );
            }
        });
        eval(&x, w2, &mut dx_rec, &mut u);
        record(t + h, &x, &dx_rec);
    }
    total
}

/// The PWM valve sets of the plant's pneumatic actuators: per actuator, a charge and an exhaust
/// set for each chamber (Sasaki Fig 2), each run by [`crate::physics::pwm_valve::PwmValveSet`].
#[derive(Debug, Clone)]
pub struct ValveBank {
    sets: Vec<[crate::physics::pwm_valve::PwmValveSet; 4]>,
    phys: Vec<PneumaticActuator>,
    inputs: Vec<usize>,
    states: Vec<usize>,
    combined: bool,
}

impl ValveBank {
    /// The valve sets of `plant`'s pneumatic actuators, from the vehicle file.
    pub fn new(plant: &RailcarPlant, vehicle: &Vehicle) -> Result<ValveBank, String> {
        use crate::physics::pwm_valve::{PwmValveParams, PwmValveSet};
        let mut sets = Vec::new();
        let (mut phys, mut inputs, mut states) = (Vec::new(), Vec::new(), Vec::new());
        let files: Vec<_> = vehicle
            .desc
            .actuators
            .iter()
            .filter_map(|a| a.pneumatic.as_ref())
            .collect();
        for (a, f) in plant
            .acts
            .iter()
            .filter(|a| matches!(a.hw, Hardware::Pneumatic(_)))
            .zip(files)
        {
            let mk = || PwmValveSet::new(PwmValveParams::from_file(f)).map_err(|e| e.to_string());
            sets.push([mk()?, mk()?, mk()?, mk()?]);
            if let Hardware::Pneumatic(p) = &a.hw {
                phys.push(*p);
            }
            inputs.push(a.input);
            states.push(a.state);
        }
        Ok(ValveBank {
            sets,
            phys,
            inputs,
            states,
            combined: plant.combined,
        })
    }

    /// Command every set for the control period starting at t from the equivalent duties u
    /// (realised as charge/exhaust duties at the present chamber pressures).
    pub fn command(&mut self, t: f64, u: &[f64], x: &[f64]) -> Result<(), String> {
        for k in 0..self.sets.len() {
            let p = &self.phys[k];
            let (n1, n2) = if self.combined {
                (u[self.inputs[k]], -u[self.inputs[k]])
            } else {
                (u[self.inputs[k]], u[self.inputs[k] + 1])
            };
            let (c1, d1) = p.valve_duties(n1, x[self.states[k]]);
            let (c2, d2) = p.valve_duties(n2, x[self.states[k] + 1]);
            for (set, w) in self.sets[k].iter_mut().zip([c1, d1, c2, d2]) {
                set.command(t, w).map_err(|e| e.to_string())?;
            }
        }
        Ok(())
    }

    /// Open-area fractions at time t (right-continuous).
    pub fn areas(&self, t: f64) -> Vec<[f64; 4]> {
        self.sets
            .iter()
            .map(|s| {
                let mut f = [0.0; 4];
                for (fi, set) in f.iter_mut().zip(s.iter()) {
                    *fi = set.open_area(t) / set.params().full_area();
                }
                f
            })
            .collect()
    }

    /// Switching instants strictly inside (t0, t1), sorted.
    pub fn events_between(&self, t0: f64, t1: f64) -> Vec<f64> {
        let mut ev = Vec::new();
        for s in self.sets.iter().flatten() {
            let mut t = t0;
            while let Some(e) = s.next_event_after(t) {
                if e >= t1 {
                    break;
                }
                ev.push(e);
                t = e;
            }
        }
        ev.sort_by(f64::total_cmp);
        ev.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        ev
    }
}

/// One instant of a [`run_pwm`] run, passed to its observer.
#[derive(Debug, Clone, Copy)]
pub struct PwmSample<'a> {
    /// Time, s.
    pub t: f64,
    /// Plant state.
    pub x: &'a [f64],
    /// State derivative at (t, x) when the run was asked for rates.
    pub dx: Option<&'a [f64]>,
    /// True on the regular grid t = k·period/substeps (uniform samples); false at the extra
    /// stops on valve switching instants.
    pub on_grid: bool,
}

/// The plant with its pneumatic actuators driven through their PWM valve sets (valve delays,
/// the cyclic sequence and Sasaki's ≥ 1/3 rule) under the sampled gain `kd` (zero-order hold,
/// control instants k·`period`), for any disturbance `w(t, &mut w)`. The integrator (RK4) takes
/// `substeps` regular steps per control period and stops exactly at every valve switching
/// instant in between, so switching does not depend on the step size. The control is switched
/// off (valves closed) from `cut_off` on, if given. `observe` sees t = 0 and the end of every
/// step (with ẋ when `rates`); the return value is the time integral of the actuators'
/// [`Flows`] over the steps from `flows_from` on (RK4 quadrature).
#[allow(clippy::too_many_arguments)]
pub fn run_pwm(
    plant: &RailcarPlant,
    vehicle: &Vehicle,
    kd: &Mat<f64>,
    period: f64,
    measurement: &super::sensors::Measurement,
    nu: usize,
    t_end: f64,
    substeps: usize,
    cut_off: Option<f64>,
    disturbance: impl Fn(f64, &mut [f64]),
    rates: bool,
    flows_from: f64,
    mut observe: impl FnMut(PwmSample),
) -> Result<Flows, String> {
    let mut bank = ValveBank::new(plant, vehicle)?;
    let mut meas = measurement.start();
    let mut x = plant.initial_state();
    let n = x.len();
    let mut w = vec![0.0; 5];
    let mut u = vec![0.0; nu];
    let mut rk = Rk4::new(n);
    let mut dx = vec![0.0; n];
    let mut total = Flows::default();
    let periods = (t_end / period).ceil() as usize;
    let substeps = substeps.max(1);
    let h = period / substeps as f64;
    let mut sample = |t: f64, x: &[f64], areas: &[[f64; 4]], u: &[f64], on_grid: bool| {
        if rates {
            let mut ww = [0.0; 5];
            disturbance(t, &mut ww);
            plant.rhs_with_valves(x, u, Some(areas), &ww, &mut dx);
        }
        observe(PwmSample {
            t,
            x,
            dx: rates.then_some(&dx[..]),
            on_grid,
        });
    };
    sample(0.0, &x, &bank.areas(0.0), &u, true);
    for k in 0..periods {
        let t0 = k as f64 * period;
        let t1 = t0 + period;
        disturbance(t0, &mut w);
        if cut_off.is_some_and(|tc| t0 >= tc) {
            u.iter_mut().for_each(|v| *v = 0.0);
        } else {
            meas.control(plant, kd, &x, &w, &mut u);
        }
        bank.command(t0, &u, &x)?;
        let grid: Vec<f64> = (1..substeps).map(|j| t0 + j as f64 * h).collect();
        let mut cuts = grid.clone();
        cuts.extend(bank.events_between(t0, t1));
        cuts.push(t1);
        cuts.sort_by(f64::total_cmp);
        let mut ta = t0;
        for &tb in &cuts {
            let dt = tb - ta;
            if dt <= 1e-12 {
                continue;
            }
            let areas = bank.areas(0.5 * (ta + tb));
            let quad = ta >= flows_from;
            rk.step(&mut x, ta, dt, |stage, tt, xv, dxv| {
                disturbance(tt, &mut w);
                plant.rhs_with_valves(xv, &u, Some(&areas), &w, dxv);
                if quad {
                    total.add_scaled(
                        &plant.flows(xv, &u, Some(&areas), &w),
                        RK4_WEIGHTS[stage] * dt,
                    );
                }
            });
            // a stop within 1e-12 s of a grid time stands for it (the later of two such stops
            // is skipped above), so the uniform record neither loses nor doubles a sample
            let on_grid = (tb - t1).abs() <= 1e-12 || grid.iter().any(|g| (g - tb).abs() <= 1e-12);
            sample(tb, &x, &areas, &u, on_grid);
            ta = tb;
        }
    }
    Ok(total)
}

/// [`run_sine`] with the pneumatic actuators driven through their PWM valve sets ([`run_pwm`]
/// with the test-plant sine), recording every integrator stop.
#[allow(clippy::too_many_arguments)]
pub fn run_sine_pwm(
    plant: &RailcarPlant,
    vehicle: &Vehicle,
    kd: &Mat<f64>,
    period: f64,
    measurement: &super::sensors::Measurement,
    nu: usize,
    ch: Channel,
    amplitude: f64,
    omega: f64,
    t_end: f64,
    substeps: usize,
    cut_off: Option<f64>,
    coords: [Option<usize>; 3],
) -> Result<RailcarTrace, String> {
    let mut tr = RailcarTrace::default();
    run_pwm(
        plant,
        vehicle,
        kd,
        period,
        measurement,
        nu,
        t_end,
        substeps,
        cut_off,
        |t, w| test_plant_sine(ch, amplitude, omega, t, w),
        false,
        f64::INFINITY,
        |smp| {
            tr.t.push(smp.t);
            let g = |i: Option<usize>| i.map_or(0.0, |i| smp.x[i]);
            tr.z.push(g(coords[0]));
            tr.y.push(g(coords[1]));
            tr.roll.push(g(coords[2]));
        },
    )?;
    Ok(tr)
}
