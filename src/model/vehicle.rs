//! Vehicle description: rigid bodies, prescribed-motion inputs, force elements, wheel–rail creep,
//! actuators and measurement points. The format of `models/<vehicle>.json`.
//!
//! Coordinates: x forward (running direction), y to the left, z up, origin on the rail plane at
//! the truck centre. Rotations roll, pitch, yaw about x, y, z (right-handed). Every position is
//! given in these global coordinates; a body's attachment offsets are computed from its centre of
//! gravity. All values in SI, each with its `unit` and `source` (see [`Quantity`]).
use super::error::{parse_json, read, Check, ModelError};
use super::quantity::{Quantity, Scalar, Vector3};
use serde::Deserialize;
use std::collections::HashSet;
use std::path::{Path, PathBuf};

/// A degree of freedom of a rigid body (small displacement or small angle).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Dof {
    /// Longitudinal displacement, m.
    X,
    /// Lateral displacement, m.
    Y,
    /// Vertical displacement, m.
    Z,
    /// Rotation about x, rad.
    Roll,
    /// Rotation about y, rad.
    Pitch,
    /// Rotation about z, rad.
    Yaw,
}

impl Dof {
    /// Index 0–5 in (x, y, z, roll, pitch, yaw).
    pub fn index(self) -> usize {
        self as usize
    }
    /// Lower-case name as in files and signal names.
    pub fn name(self) -> &'static str {
        ["x", "y", "z", "roll", "pitch", "yaw"][self as usize]
    }
    /// True for rotations.
    pub fn is_rotation(self) -> bool {
        self.index() >= 3
    }
    /// SI unit of the coordinate.
    pub fn unit(self) -> &'static str {
        if self.is_rotation() {
            "rad"
        } else {
            "m"
        }
    }
    /// SI unit of the coordinate's rate.
    pub fn rate_unit(self) -> &'static str {
        if self.is_rotation() {
            "rad/s"
        } else {
            "m/s"
        }
    }
    /// SI unit of the coordinate's acceleration.
    pub fn acc_unit(self) -> &'static str {
        if self.is_rotation() {
            "rad/s^2"
        } else {
            "m/s^2"
        }
    }
    /// SI unit of the inertia belonging to the coordinate.
    pub fn inertia_unit(self) -> &'static str {
        if self.is_rotation() {
            "kg*m^2"
        } else {
            "kg"
        }
    }
}

/// The whole vehicle file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleFile {
    /// Short name (used for `out/<name>/`).
    pub name: String,
    /// One-paragraph description.
    pub description: String,
    /// Free-form notes: assumptions and derivations.
    #[serde(default)]
    pub notes: Vec<String>,
    /// Design speed and running-speed range (needed when the model has creep).
    #[serde(default)]
    pub speed: Option<SpeedRange>,
    /// Rigid bodies with their active degrees of freedom.
    pub bodies: Vec<BodyFile>,
    /// Bodies whose motion is prescribed (track, or the truck of the 1-DOF model).
    #[serde(default)]
    pub prescribed: Vec<PrescribedFile>,
    /// Passive force elements.
    #[serde(default)]
    pub elements: Vec<ElementFile>,
    /// Wheel–rail creep of rigid trucks.
    #[serde(default)]
    pub creep: Vec<CreepFile>,
    /// Actuators between two bodies.
    #[serde(default)]
    pub actuators: Vec<ActuatorFile>,
    /// Named measurement points (e.g. a passenger seat off the centre line).
    #[serde(default)]
    pub points: Vec<PointFile>,
}

/// Design speed and the running-speed range over which the vehicle must be stable.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeedRange {
    /// Design running speed, m/s.
    pub design: Scalar,
    /// Lowest running speed of the range, m/s.
    pub min: Scalar,
    /// Highest running speed of the range, m/s.
    pub max: Scalar,
}

/// A rigid body.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyFile {
    /// Unique name (signals are `<body>.<dof>`).
    pub name: String,
    /// What it is.
    #[serde(default)]
    pub description: String,
    /// Centre of gravity, m, global coordinates.
    pub cog: Vector3,
    /// Active degrees of freedom, each with its own inertia (a rigid truck's lateral mass includes
    /// its wheelsets, its vertical mass does not).
    pub dofs: Vec<DofFile>,
}

/// One degree of freedom of a body.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DofFile {
    /// Which coordinate.
    pub dof: Dof,
    /// Mass (kg) or moment of inertia about the axis through the centre of gravity (kg*m^2).
    pub inertia: Scalar,
}

/// A body whose motion is an input (a disturbance).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrescribedFile {
    /// Unique name (shares the namespace of bodies).
    pub name: String,
    /// What it is.
    #[serde(default)]
    pub description: String,
    /// Reference point about which its rotations are taken, m.
    pub origin: Vector3,
    /// Its prescribed coordinates, each bound to named disturbance signals.
    pub coordinates: Vec<PrescribedCoordinate>,
}

/// One prescribed coordinate and the disturbance signals that carry it.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrescribedCoordinate {
    /// Which coordinate.
    pub dof: Dof,
    /// Disturbance carrying the displacement (unit m or rad).
    pub displacement: SignalDecl,
    /// Disturbance carrying its rate (m/s or rad/s); required when a damper acts on it.
    #[serde(default)]
    pub rate: Option<SignalDecl>,
}

/// A named signal declared in a file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SignalDecl {
    /// Unique signal name.
    pub name: String,
    /// What it is.
    #[serde(default)]
    pub description: String,
}

/// Kind of a passive element.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ElementKind {
    /// Spring and damper in parallel acting along `direction` at `point`.
    Translational,
    /// Torsional spring and damper acting about the axis `direction`.
    Rotational,
}

/// A passive spring–damper between two bodies (either may be prescribed).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ElementFile {
    /// Unique name (its stroke is the output `stroke.<name>`).
    pub name: String,
    /// Translational or rotational.
    pub kind: ElementKind,
    /// First body (the element's force on it is +f·n).
    pub body_a: String,
    /// Second body (force −f·n); the deflection is nᵀ(u_b − u_a).
    pub body_b: String,
    /// Attachment point, m (both bodies attach at the same point when undeformed).
    pub point: Vector3,
    /// Unit direction of action (translational) or rotation axis (rotational); normalised.
    pub direction: [f64; 3],
    /// Stiffness, N/m or N*m/rad.
    #[serde(default)]
    pub stiffness: Option<Scalar>,
    /// Viscous damping, N*s/m or N*m*s/rad.
    #[serde(default)]
    pub damping: Option<Scalar>,
    /// Bump stop on the deflection (nonlinear simulation only; ignored by the linear model).
    #[serde(default)]
    pub bump_stop: Option<BumpStopFile>,
}

/// A stop that engages when |deflection| exceeds the clearance.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BumpStopFile {
    /// Free travel either side, m.
    pub clearance: Scalar,
    /// Stiffness once engaged, N/m.
    pub stiffness: Scalar,
}

/// Kalker's simplified linear creep of a rigid truck (two wheelsets fixed in the frame).
///
/// The four contacts sit at (±l, ±d0) from the truck centre on the rail plane.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CreepFile {
    /// Unique name.
    pub name: String,
    /// The truck body (needs lateral `y` and `yaw` DOFs).
    pub body: String,
    /// The prescribed track body whose `y` coordinate is the alignment y0.
    pub track: String,
    /// Half wheelbase l, m.
    pub half_wheelbase: Scalar,
    /// Half distance between the contact points d0, m.
    pub half_contact_distance: Scalar,
    /// Nominal rolling radius r0, m.
    pub rolling_radius: Scalar,
    /// Effective conicity λ (γ0 in Sasaki), 1.
    pub conicity: Scalar,
    /// Shear modulus G of wheel and rail steel, Pa.
    pub shear_modulus: Scalar,
    /// Contact-ellipse semi-axis a (longitudinal), m.
    pub semi_axis_a: Scalar,
    /// Contact-ellipse semi-axis b (lateral), m.
    pub semi_axis_b: Scalar,
    /// Kalker's longitudinal coefficient C11, 1.
    pub c11: Scalar,
    /// Kalker's lateral coefficient C22, 1.
    pub c22: Scalar,
}

impl CreepFile {
    /// Longitudinal creep coefficient of one wheel, f11 = G·a·b·C11 (N).
    pub fn f11(&self) -> f64 {
        self.shear_modulus.value * self.semi_axis_a.value * self.semi_axis_b.value * self.c11.value
    }
    /// Lateral creep coefficient of one wheel, f22 = G·a·b·C22 (N).
    pub fn f22(&self) -> f64 {
        self.shear_modulus.value * self.semi_axis_a.value * self.semi_axis_b.value * self.c22.value
    }
}

/// Kind of actuator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActuatorKind {
    /// Ideal force generator: the input is the force (N).
    Force,
    /// Pneumatic cylinder fed by PWM solenoid valve sets (Sasaki eqs 10–19).
    Pneumatic,
    /// Hydraulic cylinder fed by a flow-rate control valve through accumulators and chokes
    /// (Sasaki eqs 20–26).
    Hydraulic,
}

/// An actuator between two bodies, acting along `direction` at `point`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorFile {
    /// Unique name (signals `act.<name>.*`).
    pub name: String,
    /// Which physics.
    pub kind: ActuatorKind,
    /// First body (reaction −f·n... see [`ElementFile::body_a`]: force +f·n on b, −f·n on a).
    pub body_a: String,
    /// Second body: the actuator pushes it along +direction with force f.
    pub body_b: String,
    /// Attachment point, m.
    pub point: Vector3,
    /// Unit direction; the stroke (extension) is nᵀ(u_b − u_a).
    pub direction: [f64; 3],
    /// Parameters of a pneumatic actuator (required when `kind` is `pneumatic`).
    #[serde(default)]
    pub pneumatic: Option<PneumaticFile>,
    /// Parameters of a hydraulic actuator (required when `kind` is `hydraulic`).
    #[serde(default)]
    pub hydraulic: Option<HydraulicFile>,
    /// Largest force the actuator can give, N (saturation in the simulator; Bryson scale).
    #[serde(default)]
    pub force_limit: Option<Scalar>,
    /// Stroke limit either side of mid-stroke, m.
    #[serde(default)]
    pub stroke_limit: Option<Scalar>,
}

/// Pneumatic actuator: head and rod chambers, each charged from the supply or exhausted through a
/// set of solenoid valves run in PWM (Sasaki Figs 2 and 4).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PneumaticFile {
    /// Head-side pressed area s1, m^2.
    pub head_area: Scalar,
    /// Rod-side pressed area s2, m^2.
    pub rod_area: Scalar,
    /// Head-chamber volume at mid-stroke V01 (including dead and surge volume), m^3.
    pub head_volume: Scalar,
    /// Rod-chamber volume at mid-stroke V02, m^3.
    pub rod_volume: Scalar,
    /// Supply (main reservoir) pressure, absolute, Pa.
    pub supply_pressure: Scalar,
    /// Exhaust pressure, absolute, Pa.
    pub exhaust_pressure: Scalar,
    /// Head-chamber pressure at mid-stroke P10, absolute, Pa (the rod pressure follows from the
    /// force balance — Sasaki's "balancing pressure").
    pub head_pressure: Scalar,
    /// Supply air temperature T0, K.
    pub temperature: Scalar,
    /// Polytropic exponent n of the chambers (1 = isothermal, Sasaki's assumption), 1.
    pub polytropic_exponent: Scalar,
    /// Number of solenoid valves in parallel in each set (Sasaki: 3).
    pub valves_per_set: usize,
    /// Effective orifice area of one valve, m^2.
    pub valve_area: Scalar,
    /// PWM period of each valve, s (Sasaki: 50 ms).
    pub pwm_period: Scalar,
    /// Pure opening delay of a valve, s.
    pub opening_delay: Scalar,
    /// Pure closing delay of a valve, s.
    pub closing_delay: Scalar,
}

/// Hydraulic actuator: flow-rate control valve, accumulators and laminar chokes (Sasaki Fig 3).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HydraulicFile {
    /// Head-side pressed area sa, m^2.
    pub head_area: Scalar,
    /// Rod-side pressed area sb, m^2.
    pub rod_area: Scalar,
    /// Head-line accumulator: gas pressure at mid-stroke P0a, absolute, Pa.
    pub head_accumulator_pressure: Scalar,
    /// Head-line accumulator: gas volume at mid-stroke V0a, m^3.
    pub head_accumulator_volume: Scalar,
    /// Rod-line accumulator gas volume at mid-stroke V0b, m^3 (its pressure balances the head's).
    pub rod_accumulator_volume: Scalar,
    /// Laminar resistance of the head-line choke Ca, Pa*s/m^3.
    pub head_choke_resistance: Scalar,
    /// Laminar resistance of the rod-line choke Cb, Pa*s/m^3.
    pub rod_choke_resistance: Scalar,
    /// Supply pressure of the pump/valve, absolute, Pa.
    pub supply_pressure: Scalar,
    /// Largest valve flow, m^3/s.
    pub flow_limit: Scalar,
    /// Valve bandwidth (first-order corner), Hz.
    pub valve_bandwidth: Scalar,
}

/// A named measurement point on a body.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointFile {
    /// Unique name (outputs `point.<name>.<dof>.acc`).
    pub name: String,
    /// Body it is fixed to.
    pub body: String,
    /// Position, m.
    pub point: Vector3,
    /// What it is.
    #[serde(default)]
    pub description: String,
}

/// A validated vehicle: the parsed file plus where it came from.
///
/// Build it with [`Vehicle::new`] (API) or [`load_vehicle`] (file): both go through the same
/// validation.
#[derive(Debug, Clone)]
pub struct Vehicle {
    /// The description.
    pub desc: VehicleFile,
    /// File it was read from (for messages), or `<api>`.
    pub file: PathBuf,
}

/// Read and validate a vehicle file.
pub fn load_vehicle(path: impl AsRef<Path>) -> Result<Vehicle, ModelError> {
    let path = path.as_ref();
    let text = read(path)?;
    let desc: VehicleFile = parse_json(path, &text)?;
    Vehicle::new(desc, path)
}

fn unit_ok(q_unit: &str, expected: &str) -> bool {
    q_unit == expected
}

fn check_scalar(ck: &mut Check, path: &str, q: &Scalar, unit: &str, positive: bool, nonneg: bool) {
    if !q.value.is_finite() {
        ck.fail(path, format!("value {} is not a finite number", q.value));
    } else if positive && q.value <= 0.0 {
        ck.fail(path, format!("value {} must be positive ({unit})", q.value));
    } else if nonneg && q.value < 0.0 {
        ck.fail(
            path,
            format!("value {} must not be negative ({unit})", q.value),
        );
    }
    if !unit_ok(&q.unit, unit) {
        ck.fail(
            format!("{path}.unit"),
            format!("unit \"{}\" found, \"{unit}\" (SI) expected", q.unit),
        );
    }
    if q.source.trim().is_empty() {
        ck.fail(format!("{path}.source"), "every value needs a source note");
    }
}

fn check_vec3(ck: &mut Check, path: &str, q: &Vector3) {
    if q.value.iter().any(|v| !v.is_finite()) {
        ck.fail(path, format!("value {:?} has a non-finite entry", q.value));
    }
    if !unit_ok(&q.unit, "m") {
        ck.fail(
            format!("{path}.unit"),
            format!("unit \"{}\" found, \"m\" expected", q.unit),
        );
    }
    if q.source.trim().is_empty() {
        ck.fail(format!("{path}.source"), "every value needs a source note");
    }
}

fn check_direction(ck: &mut Check, path: &str, d: &[f64; 3]) {
    let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    if !n.is_finite() || n < 1e-12 {
        ck.fail(
            path,
            format!("direction {d:?} must be a finite non-zero vector"),
        );
    }
}

impl Vehicle {
    /// Validate a description. `file` names the source in messages.
    pub fn new(desc: VehicleFile, file: impl AsRef<Path>) -> Result<Vehicle, ModelError> {
        let file = file.as_ref().to_path_buf();
        let mut ck = Check::default();
        let mut names: HashSet<String> = HashSet::new();
        let mut dup = |ck: &mut Check, path: String, kind: &str, name: &str| {
            if name.trim().is_empty() {
                ck.fail(path.clone(), format!("{kind} name must not be empty"));
            }
            if !names.insert(format!("{kind}:{name}")) {
                ck.fail(path, format!("duplicate {kind} name \"{name}\""));
            }
        };
        if let Some(s) = &desc.speed {
            for (f, q) in [("design", &s.design), ("min", &s.min), ("max", &s.max)] {
                check_scalar(&mut ck, &format!("speed.{f}"), q, "m/s", true, false);
            }
            if s.min.value > s.design.value || s.design.value > s.max.value {
                ck.fail(
                    "speed",
                    format!(
                        "need min ≤ design ≤ max, found {} ≤ {} ≤ {} m/s",
                        s.min.value, s.design.value, s.max.value
                    ),
                );
            }
        }
        if desc.bodies.is_empty() {
            ck.fail("bodies", "a vehicle needs at least one body");
        }
        for (i, b) in desc.bodies.iter().enumerate() {
            let p = format!("bodies[{i}]");
            dup(&mut ck, format!("{p}.name"), "body", &b.name);
            check_vec3(&mut ck, &format!("{p}.cog"), &b.cog);
            if b.dofs.is_empty() {
                ck.fail(
                    format!("{p}.dofs"),
                    format!("body \"{}\" has no degree of freedom", b.name),
                );
            }
            let mut seen = HashSet::new();
            for (j, d) in b.dofs.iter().enumerate() {
                let pj = format!("{p}.dofs[{j}]");
                if !seen.insert(d.dof) {
                    ck.fail(
                        format!("{pj}.dof"),
                        format!("duplicate dof \"{}\"", d.dof.name()),
                    );
                }
                check_scalar(
                    &mut ck,
                    &format!("{pj}.inertia"),
                    &d.inertia,
                    d.dof.inertia_unit(),
                    true,
                    false,
                );
            }
        }
        let mut signals: HashSet<String> = HashSet::new();
        for (i, pb) in desc.prescribed.iter().enumerate() {
            let p = format!("prescribed[{i}]");
            dup(&mut ck, format!("{p}.name"), "body", &pb.name);
            check_vec3(&mut ck, &format!("{p}.origin"), &pb.origin);
            let mut seen = HashSet::new();
            for (j, c) in pb.coordinates.iter().enumerate() {
                let pj = format!("{p}.coordinates[{j}]");
                if !seen.insert(c.dof) {
                    ck.fail(
                        format!("{pj}.dof"),
                        format!("duplicate dof \"{}\"", c.dof.name()),
                    );
                }
                for (f, s) in [
                    ("displacement", Some(&c.displacement)),
                    ("rate", c.rate.as_ref()),
                ] {
                    if let Some(s) = s {
                        if s.name.trim().is_empty() || !signals.insert(s.name.clone()) {
                            ck.fail(
                                format!("{pj}.{f}.name"),
                                format!("duplicate or empty signal name \"{}\"", s.name),
                            );
                        }
                    }
                }
            }
        }
        let body_dofs = |name: &str| -> Option<Vec<Dof>> {
            desc.bodies
                .iter()
                .find(|b| b.name == name)
                .map(|b| b.dofs.iter().map(|d| d.dof).collect())
                .or_else(|| {
                    desc.prescribed
                        .iter()
                        .find(|b| b.name == name)
                        .map(|b| b.coordinates.iter().map(|c| c.dof).collect())
                })
        };
        let known = |ck: &mut Check, path: String, name: &str| {
            if body_dofs(name).is_none() {
                ck.fail(
                    path,
                    format!("unknown body \"{name}\" (not in `bodies` or `prescribed`)"),
                );
            }
        };
        for (i, e) in desc.elements.iter().enumerate() {
            let p = format!("elements[{i}]");
            dup(&mut ck, format!("{p}.name"), "element", &e.name);
            known(&mut ck, format!("{p}.body_a"), &e.body_a);
            known(&mut ck, format!("{p}.body_b"), &e.body_b);
            if e.body_a == e.body_b {
                ck.fail(
                    format!("{p}.body_b"),
                    format!("element connects body \"{}\" to itself", e.body_a),
                );
            }
            check_vec3(&mut ck, &format!("{p}.point"), &e.point);
            check_direction(&mut ck, &format!("{p}.direction"), &e.direction);
            let (ku, cu) = match e.kind {
                ElementKind::Translational => ("N/m", "N*s/m"),
                ElementKind::Rotational => ("N*m/rad", "N*m*s/rad"),
            };
            if e.stiffness.is_none() && e.damping.is_none() {
                ck.fail(
                    p.clone(),
                    format!("element \"{}\" has neither stiffness nor damping", e.name),
                );
            }
            if let Some(k) = &e.stiffness {
                check_scalar(&mut ck, &format!("{p}.stiffness"), k, ku, false, true);
            }
            if let Some(c) = &e.damping {
                check_scalar(&mut ck, &format!("{p}.damping"), c, cu, false, true);
            }
            if let Some(bs) = &e.bump_stop {
                check_scalar(
                    &mut ck,
                    &format!("{p}.bump_stop.clearance"),
                    &bs.clearance,
                    "m",
                    true,
                    false,
                );
                check_scalar(
                    &mut ck,
                    &format!("{p}.bump_stop.stiffness"),
                    &bs.stiffness,
                    "N/m",
                    true,
                    false,
                );
            }
        }
        for (i, c) in desc.creep.iter().enumerate() {
            let p = format!("creep[{i}]");
            dup(&mut ck, format!("{p}.name"), "creep", &c.name);
            match desc.bodies.iter().find(|b| b.name == c.body) {
                None => ck.fail(format!("{p}.body"), format!("unknown body \"{}\"", c.body)),
                Some(b) => {
                    for need in [Dof::Y, Dof::Yaw] {
                        if !b.dofs.iter().any(|d| d.dof == need) {
                            ck.fail(
                                format!("{p}.body"),
                                format!(
                                    "creep needs body \"{}\" to have dof \"{}\"",
                                    c.body,
                                    need.name()
                                ),
                            );
                        }
                    }
                }
            }
            match desc.prescribed.iter().find(|b| b.name == c.track) {
                None => ck.fail(
                    format!("{p}.track"),
                    format!("unknown prescribed body \"{}\"", c.track),
                ),
                Some(t) => {
                    if !t.coordinates.iter().any(|k| k.dof == Dof::Y) {
                        ck.fail(
                            format!("{p}.track"),
                            format!("track \"{}\" has no prescribed `y` (alignment)", c.track),
                        );
                    }
                }
            }
            for (f, q, u) in [
                ("half_wheelbase", &c.half_wheelbase, "m"),
                ("half_contact_distance", &c.half_contact_distance, "m"),
                ("rolling_radius", &c.rolling_radius, "m"),
                ("conicity", &c.conicity, "1"),
                ("shear_modulus", &c.shear_modulus, "Pa"),
                ("semi_axis_a", &c.semi_axis_a, "m"),
                ("semi_axis_b", &c.semi_axis_b, "m"),
                ("c11", &c.c11, "1"),
                ("c22", &c.c22, "1"),
            ] {
                check_scalar(&mut ck, &format!("{p}.{f}"), q, u, true, false);
            }
            if desc.speed.is_none() {
                ck.fail(
                    "speed",
                    "a model with creep needs a `speed` range (creep scales with 1/V)",
                );
            }
        }
        for (i, a) in desc.actuators.iter().enumerate() {
            let p = format!("actuators[{i}]");
            dup(&mut ck, format!("{p}.name"), "actuator", &a.name);
            known(&mut ck, format!("{p}.body_a"), &a.body_a);
            known(&mut ck, format!("{p}.body_b"), &a.body_b);
            check_vec3(&mut ck, &format!("{p}.point"), &a.point);
            check_direction(&mut ck, &format!("{p}.direction"), &a.direction);
            if let Some(f) = &a.force_limit {
                check_scalar(&mut ck, &format!("{p}.force_limit"), f, "N", true, false);
            }
            if let Some(s) = &a.stroke_limit {
                check_scalar(&mut ck, &format!("{p}.stroke_limit"), s, "m", true, false);
            }
            match a.kind {
                ActuatorKind::Force => {}
                ActuatorKind::Pneumatic => match &a.pneumatic {
                    None => ck.fail(
                        format!("{p}.pneumatic"),
                        "a pneumatic actuator needs its `pneumatic` parameters",
                    ),
                    Some(pn) => check_pneumatic(&mut ck, &format!("{p}.pneumatic"), pn),
                },
                ActuatorKind::Hydraulic => match &a.hydraulic {
                    None => ck.fail(
                        format!("{p}.hydraulic"),
                        "a hydraulic actuator needs its `hydraulic` parameters",
                    ),
                    Some(h) => check_hydraulic(&mut ck, &format!("{p}.hydraulic"), h),
                },
            }
            if a.kind != ActuatorKind::Pneumatic && a.pneumatic.is_some() {
                ck.fail(
                    format!("{p}.pneumatic"),
                    format!("`pneumatic` parameters on a {:?} actuator", a.kind),
                );
            }
            if a.kind != ActuatorKind::Hydraulic && a.hydraulic.is_some() {
                ck.fail(
                    format!("{p}.hydraulic"),
                    format!("`hydraulic` parameters on a {:?} actuator", a.kind),
                );
            }
        }
        for (i, pt) in desc.points.iter().enumerate() {
            let p = format!("points[{i}]");
            dup(&mut ck, format!("{p}.name"), "point", &pt.name);
            if !desc.bodies.iter().any(|b| b.name == pt.body) {
                ck.fail(format!("{p}.body"), format!("unknown body \"{}\"", pt.body));
            }
            check_vec3(&mut ck, &format!("{p}.point"), &pt.point);
        }
        ck.finish(&file)?;
        Ok(Vehicle { desc, file })
    }

    /// Design speed, m/s (None when the file states no speed range).
    pub fn design_speed(&self) -> Option<f64> {
        self.desc.speed.as_ref().map(|s| s.design.value)
    }

    /// Running-speed range (min, max), m/s.
    pub fn speed_range(&self) -> Option<(f64, f64)> {
        self.desc.speed.as_ref().map(|s| (s.min.value, s.max.value))
    }
}

fn check_pneumatic(ck: &mut Check, p: &str, pn: &PneumaticFile) {
    for (f, q, u) in [
        ("head_area", &pn.head_area, "m^2"),
        ("rod_area", &pn.rod_area, "m^2"),
        ("head_volume", &pn.head_volume, "m^3"),
        ("rod_volume", &pn.rod_volume, "m^3"),
        ("supply_pressure", &pn.supply_pressure, "Pa"),
        ("exhaust_pressure", &pn.exhaust_pressure, "Pa"),
        ("head_pressure", &pn.head_pressure, "Pa"),
        ("temperature", &pn.temperature, "K"),
        ("polytropic_exponent", &pn.polytropic_exponent, "1"),
        ("valve_area", &pn.valve_area, "m^2"),
        ("pwm_period", &pn.pwm_period, "s"),
    ] {
        check_scalar(ck, &format!("{p}.{f}"), q, u, true, false);
    }
    for (f, q) in [
        ("opening_delay", &pn.opening_delay),
        ("closing_delay", &pn.closing_delay),
    ] {
        check_scalar(ck, &format!("{p}.{f}"), q, "s", false, true);
    }
    if pn.valves_per_set == 0 {
        ck.fail(
            format!("{p}.valves_per_set"),
            "need at least one valve per set",
        );
    }
    let (ps, pe, p1) = (
        pn.supply_pressure.value,
        pn.exhaust_pressure.value,
        pn.head_pressure.value,
    );
    if !(pe < p1 && p1 < ps) {
        ck.fail(
            format!("{p}.head_pressure"),
            format!("need exhaust < head < supply pressure, found {pe} < {p1} < {ps} Pa"),
        );
    }
    let n = pn.polytropic_exponent.value;
    if !(1.0..=1.4).contains(&n) {
        ck.fail(
            format!("{p}.polytropic_exponent.value"),
            format!("{n} outside [1, 1.4]"),
        );
    }
    // Rod pressure from the balance (P10 − Pe)s1 = (P20 − Pe)s2 must stay inside (Pe, Ps).
    let p2 = pe + (p1 - pe) * pn.head_area.value / pn.rod_area.value;
    if pn.rod_area.value > 0.0 && p2 >= ps {
        ck.fail(
            format!("{p}.head_pressure"),
            format!("balancing rod pressure {p2:.0} Pa reaches the supply {ps:.0} Pa; lower head_pressure"),
        );
    }
}

fn check_hydraulic(ck: &mut Check, p: &str, h: &HydraulicFile) {
    for (f, q, u) in [
        ("head_area", &h.head_area, "m^2"),
        ("rod_area", &h.rod_area, "m^2"),
        (
            "head_accumulator_pressure",
            &h.head_accumulator_pressure,
            "Pa",
        ),
        ("head_accumulator_volume", &h.head_accumulator_volume, "m^3"),
        ("rod_accumulator_volume", &h.rod_accumulator_volume, "m^3"),
        (
            "head_choke_resistance",
            &h.head_choke_resistance,
            "Pa*s/m^3",
        ),
        ("rod_choke_resistance", &h.rod_choke_resistance, "Pa*s/m^3"),
        ("supply_pressure", &h.supply_pressure, "Pa"),
        ("flow_limit", &h.flow_limit, "m^3/s"),
        ("valve_bandwidth", &h.valve_bandwidth, "Hz"),
    ] {
        check_scalar(ck, &format!("{p}.{f}"), q, u, true, false);
    }
}

/// Convenience for tests and the API: a [`Quantity`] with a source.
pub fn q(value: f64, unit: &str, source: &str) -> Scalar {
    Quantity {
        value,
        unit: unit.into(),
        source: source.into(),
    }
}
