//! The assembled state-space model and its JSON export.
use faer::Mat;
use serde::Serialize;

/// A named signal with its SI unit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Signal {
    /// Stable name (`carbody.z`, `act.left.force`, …).
    pub name: String,
    /// SI unit.
    pub unit: String,
    /// What it is.
    pub description: String,
}

impl Signal {
    /// A signal.
    pub fn new(name: &str, unit: &str, description: &str) -> Self {
        Signal {
            name: name.into(),
            unit: unit.into(),
            description: description.into(),
        }
    }
}

/// Second-order mechanical matrices behind the state space: M q̈ + (C + C_creep) q̇ +
/// (K + K_creep) q = …; K and C are the passive elements' Σ k JᵀJ and Σ c JᵀJ (symmetric),
/// the creep parts the wheel–rail terms (non-symmetric, speed-dependent).
#[derive(Debug, Clone)]
pub struct SecondOrder {
    /// Mass matrix (diagonal: coordinates at the centres of gravity).
    pub m: Mat<f64>,
    /// Stiffness of the passive elements (and the hydraulic actuators' gas springs).
    pub k: Mat<f64>,
    /// Damping of the passive elements (and the hydraulic chokes).
    pub c: Mat<f64>,
    /// Creep stiffness terms.
    pub k_creep: Mat<f64>,
    /// Creep damping terms (∝ 1/V).
    pub c_creep: Mat<f64>,
    /// The generalised coordinates.
    pub coords: Vec<Signal>,
    /// Stiffness of the passive elements alone (no actuator), N/m-like.
    pub k_elements: Mat<f64>,
    /// Damping of the passive elements alone.
    pub c_elements: Mat<f64>,
    /// Generalised force per unit disturbance of the passive elements and creep (nq × nw).
    pub fw_elements: Mat<f64>,
    /// Each passive element's Jacobian (for strokes and bump stops in the nonlinear simulator).
    pub elements: Vec<ElementJacobian>,
    /// Each actuator's Jacobian (force Jᵀf on the bodies; extension J q + J_p q_p).
    pub actuators: Vec<ElementJacobian>,
    /// For each prescribed coordinate (in J_p's order): the disturbance index of its
    /// displacement and, if declared, of its rate.
    pub prescribed: Vec<(usize, Option<usize>)>,
}

/// The Jacobian of an element or actuator: deflection = jq·q + jp·q_p.
#[derive(Debug, Clone)]
pub struct ElementJacobian {
    /// Element or actuator name.
    pub name: String,
    /// Part on the generalised coordinates.
    pub jq: Vec<f64>,
    /// Part on the prescribed coordinates.
    pub jp: Vec<f64>,
    /// Bump stop (clearance m, stiffness N/m), if any.
    pub bump_stop: Option<(f64, f64)>,
}

/// ẋ = A x + B u + D w; y = C x + Du u + Dw w.
#[derive(Debug, Clone)]
pub struct StateSpace {
    /// State matrix.
    pub a: Mat<f64>,
    /// Control input matrix.
    pub b: Mat<f64>,
    /// Disturbance input matrix.
    pub d: Mat<f64>,
    /// Output matrix.
    pub c: Mat<f64>,
    /// Output feedthrough from the control inputs.
    pub du: Mat<f64>,
    /// Output feedthrough from the disturbances.
    pub dw: Mat<f64>,
    /// States, in order.
    pub states: Vec<Signal>,
    /// Control inputs, in order.
    pub inputs: Vec<Signal>,
    /// Disturbances, in order.
    pub disturbances: Vec<Signal>,
    /// Outputs, in order.
    pub outputs: Vec<Signal>,
    /// Running speed the model was assembled at, m/s.
    pub speed: Option<f64>,
    /// Name of the vehicle model.
    pub model: String,
    /// The mechanical second-order matrices.
    pub second_order: SecondOrder,
}

fn rows(m: &Mat<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

/// The export format (`skyhook model --export`).
#[derive(Serialize)]
struct Export<'a> {
    schema: &'static str,
    model: &'a str,
    speed: Option<f64>,
    equations: &'static str,
    #[serde(rename = "A")]
    a: Vec<Vec<f64>>,
    #[serde(rename = "B")]
    b: Vec<Vec<f64>>,
    #[serde(rename = "D")]
    d: Vec<Vec<f64>>,
    #[serde(rename = "C")]
    c: Vec<Vec<f64>>,
    #[serde(rename = "Du")]
    du: Vec<Vec<f64>>,
    #[serde(rename = "Dw")]
    dw: Vec<Vec<f64>>,
    states: &'a [Signal],
    inputs: &'a [Signal],
    disturbances: &'a [Signal],
    outputs: &'a [Signal],
}

impl StateSpace {
    /// Index of a state by name.
    pub fn state(&self, name: &str) -> Option<usize> {
        self.states.iter().position(|s| s.name == name)
    }
    /// Index of an input by name.
    pub fn input(&self, name: &str) -> Option<usize> {
        self.inputs.iter().position(|s| s.name == name)
    }
    /// Index of a disturbance by name.
    pub fn disturbance(&self, name: &str) -> Option<usize> {
        self.disturbances.iter().position(|s| s.name == name)
    }
    /// Index of an output by name.
    pub fn output(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|s| s.name == name)
    }

    /// The state-space JSON: `A`, `B`, `D` (and `C`, `Du`, `Dw`) as lists of rows, with names
    /// and units. Deterministic: the same model gives the same bytes.
    pub fn to_json(&self) -> String {
        let e = Export {
            schema: "skyhook.statespace/1",
            model: &self.model,
            speed: self.speed,
            equations:
                "xdot = A x + B u + D w; y = C x + Du u + Dw w (D: disturbance input matrix)",
            a: rows(&self.a),
            b: rows(&self.b),
            d: rows(&self.d),
            c: rows(&self.c),
            du: rows(&self.du),
            dw: rows(&self.dw),
            states: &self.states,
            inputs: &self.inputs,
            disturbances: &self.disturbances,
            outputs: &self.outputs,
        };
        let mut s = serde_json::to_string_pretty(&e).unwrap_or_default();
        s.push('\n');
        s
    }
}
