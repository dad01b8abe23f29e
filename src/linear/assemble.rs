//! Assembly of ẋ = A x + B u + D w and y = C x + Du u + Dw w from a vehicle description.
//!
//! Generalised coordinates q are the active DOFs of the free bodies, in file order; the state is
//! interleaved per coordinate, x = [q1, q̇1, q2, q̇2, …], then one state per actuator (Sasaki's
//! ordering: x1 = z2, x2 = ż2, …, x15–x17 the actuator states). Prescribed bodies contribute the
//! disturbance vector w (displacements and, where declared, their rates).
//!
//! Every element contributes through its Jacobian J (see [`crate::physics::kinematics`]): a
//! spring k adds −k Jᵀ(J q + J_p q_p) to the generalised force, a damper c the same with rates; an
//! actuator of force f adds Jᵀ f. Creep adds the non-symmetric, speed-dependent terms of
//! [`crate::physics::creep`]. The equations of motion M q̈ = F(q, q̇, w, f) are then put in
//! first-order form.
use super::statespace::{ElementJacobian, SecondOrder, Signal, StateSpace};
use crate::model::vehicle::{ActuatorKind, Dof, ElementKind, Vehicle};
use crate::physics::creep;
use crate::physics::hydraulic::HydraulicActuator;
use crate::physics::kinematics::{point_jacobian, rotation_jacobian, unit};
use crate::physics::pneumatic::PneumaticActuator;
use faer::Mat;
use nalgebra::Vector3;

/// How the pneumatic actuators' valve sets appear as inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PneumaticInputs {
    /// One equivalent duty per chamber (head, rod): two inputs per actuator (Sasaki's B 17×6).
    #[default]
    PerChamber,
    /// One combined duty per actuator (head +ν, rod −ν): Sasaki's B 17×3.
    Combined,
}

/// Options of [`assemble`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AssemblyOptions {
    /// Running speed, m/s; `None` uses the file's design speed.
    pub speed: Option<f64>,
    /// Pneumatic input layout.
    pub pneumatic_inputs: PneumaticInputs,
    /// Include wheel–rail creep (switch off to check the symmetry of K and C).
    pub creep: bool,
}

impl Default for AssemblyOptions {
    fn default() -> Self {
        AssemblyOptions {
            speed: None,
            pneumatic_inputs: PneumaticInputs::PerChamber,
            creep: true,
        }
    }
}

/// Why a model cannot be assembled.
#[derive(Debug, thiserror::Error)]
pub enum AssemblyError {
    /// Speed missing or not positive.
    #[error("running speed {speed:?} m/s: {why}")]
    Speed {
        /// The speed asked for.
        speed: Option<f64>,
        /// Why it cannot be used.
        why: String,
    },
    /// A damper or actuator acts on a prescribed coordinate whose rate is not declared.
    #[error("{element} acts on the prescribed coordinate {body}.{dof} through a rate, but no `rate` signal is declared for it")]
    MissingRate {
        /// Element or actuator name.
        element: String,
        /// Prescribed body.
        body: String,
        /// Coordinate.
        dof: String,
    },
}

struct Coord {
    body: usize,
    dof: Dof,
    inertia: f64,
}

struct Presc {
    body: usize,
    dof: Dof,
    disp: usize,
    rate: Option<usize>,
}

/// A resolved element Jacobian: free part (length nq) and prescribed part (length np).
struct Jac {
    q: Vec<f64>,
    p: Vec<f64>,
}

struct Geometry<'a> {
    v: &'a Vehicle,
    coords: Vec<Coord>,
    presc: Vec<Presc>,
    n_body: usize,
}

impl Geometry<'_> {
    /// Index of body by name: free bodies 0..n_body, prescribed after.
    fn body(&self, name: &str) -> usize {
        let d = &self.v.desc;
        if let Some(i) = d.bodies.iter().position(|b| b.name == name) {
            return i;
        }
        // validated: it is a prescribed body
        self.n_body
            + d.prescribed
                .iter()
                .position(|b| b.name == name)
                .unwrap_or(0)
    }

    fn reference(&self, body: usize) -> Vector3<f64> {
        let d = &self.v.desc;
        let p = if body < self.n_body {
            d.bodies[body].cog.value
        } else {
            d.prescribed[body - self.n_body].origin.value
        };
        Vector3::new(p[0], p[1], p[2])
    }

    fn jac(&self, body_a: &str, body_b: &str, row_of: impl Fn(Vector3<f64>) -> [f64; 6]) -> Jac {
        let mut j = Jac {
            q: vec![0.0; self.coords.len()],
            p: vec![0.0; self.presc.len()],
        };
        for (name, sign) in [(body_a, -1.0), (body_b, 1.0)] {
            let b = self.body(name);
            let row = row_of(self.reference(b));
            for (i, c) in self.coords.iter().enumerate() {
                if c.body == b {
                    j.q[i] += sign * row[c.dof.index()];
                }
            }
            for (i, c) in self.presc.iter().enumerate() {
                if c.body == b {
                    j.p[i] += sign * row[c.dof.index()];
                }
            }
        }
        j
    }
}

fn dof_prefix(v: &Vehicle, c: &Coord) -> String {
    format!("{}.{}", v.desc.bodies[c.body].name, c.dof.name())
}

/// Assemble the linear model of `vehicle`.
pub fn assemble(vehicle: &Vehicle, opts: &AssemblyOptions) -> Result<StateSpace, AssemblyError> {
    let d = &vehicle.desc;
    let has_creep = opts.creep && !d.creep.is_empty();
    let speed = opts.speed.or(vehicle.design_speed());
    if let Some(s) = speed {
        if !(s.is_finite() && s > 0.0) {
            return Err(AssemblyError::Speed {
                speed,
                why: "must be a positive finite number".into(),
            });
        }
    } else if has_creep {
        return Err(AssemblyError::Speed {
            speed,
            why: "creep needs a running speed".into(),
        });
    }

    // Coordinates and prescribed inputs.
    let mut coords = Vec::new();
    for (bi, b) in d.bodies.iter().enumerate() {
        for dof in &b.dofs {
            coords.push(Coord {
                body: bi,
                dof: dof.dof,
                inertia: dof.inertia.value,
            });
        }
    }
    let n_body = d.bodies.len();
    let mut disturbances = Vec::new();
    let mut presc = Vec::new();
    for (pi, pb) in d.prescribed.iter().enumerate() {
        for c in &pb.coordinates {
            let disp = disturbances.len();
            disturbances.push(Signal::new(
                &c.displacement.name,
                c.dof.unit(),
                &c.displacement.description,
            ));
            let rate = c.rate.as_ref().map(|r| {
                disturbances.push(Signal::new(&r.name, c.dof.rate_unit(), &r.description));
                disturbances.len() - 1
            });
            presc.push(Presc {
                body: n_body + pi,
                dof: c.dof,
                disp,
                rate,
            });
        }
    }
    let g = Geometry {
        v: vehicle,
        coords,
        presc,
        n_body,
    };
    let nq = g.coords.len();
    let nw = disturbances.len();

    // Generalised force F = Fq q + Fv q̇ + Fw w + Σ Jᵀ f.
    let mut k = Mat::<f64>::zeros(nq, nq);
    let mut c = Mat::<f64>::zeros(nq, nq);
    let mut fw = Mat::<f64>::zeros(nq, nw);
    let mut k_creep = Mat::<f64>::zeros(nq, nq);
    let mut c_creep = Mat::<f64>::zeros(nq, nq);

    let add_spring = |mat: &mut Mat<f64>,
                      fw: &mut Mat<f64>,
                      j: &Jac,
                      kk: f64,
                      rate: bool,
                      name: &str|
     -> Result<(), AssemblyError> {
        for r in 0..nq {
            if j.q[r] == 0.0 {
                continue;
            }
            for s in 0..nq {
                mat[(r, s)] += kk * j.q[r] * j.q[s];
            }
            for (pi, p) in g.presc.iter().enumerate() {
                if j.p[pi] == 0.0 {
                    continue;
                }
                let col = if rate {
                    p.rate.ok_or_else(|| AssemblyError::MissingRate {
                        element: name.to_string(),
                        body: d.prescribed[p.body - n_body].name.clone(),
                        dof: p.dof.name().into(),
                    })?
                } else {
                    p.disp
                };
                fw[(r, col)] -= kk * j.q[r] * j.p[pi];
            }
        }
        Ok(())
    };

    let mut element_jacs = Vec::new();
    for e in &d.elements {
        let n = unit(e.direction);
        let p = Vector3::from(e.point.value);
        let j = match e.kind {
            ElementKind::Translational => g.jac(&e.body_a, &e.body_b, |r| point_jacobian(r, p, n)),
            ElementKind::Rotational => g.jac(&e.body_a, &e.body_b, |_| rotation_jacobian(n)),
        };
        if let Some(kk) = &e.stiffness {
            add_spring(&mut k, &mut fw, &j, kk.value, false, &e.name)?;
        }
        if let Some(cc) = &e.damping {
            add_spring(&mut c, &mut fw, &j, cc.value, true, &e.name)?;
        }
        element_jacs.push(j);
    }

    // Creep (rigid truck): forces on the truck's y and yaw coordinates.
    if has_creep {
        let v = speed.unwrap_or(1.0);
        for cr in &d.creep {
            let coef = creep::rigid_truck(cr, v);
            let tb = g.body(&cr.body);
            let iy = g
                .coords
                .iter()
                .position(|c| c.body == tb && c.dof == Dof::Y);
            let ipsi = g
                .coords
                .iter()
                .position(|c| c.body == tb && c.dof == Dof::Yaw);
            let tr = g.body(&cr.track);
            let iy0 = g
                .presc
                .iter()
                .find(|p| p.body == tr && p.dof == Dof::Y)
                .map(|p| p.disp);
            if let (Some(iy), Some(ipsi), Some(iy0)) = (iy, ipsi, iy0) {
                for (row, f) in [(iy, coef.fy), (ipsi, coef.mz)] {
                    // K and C carry −(force coefficient): M q̈ + C q̇ + K q = …
                    k_creep[(row, iy)] -= f[0];
                    k_creep[(row, ipsi)] -= f[1];
                    c_creep[(row, iy)] -= f[2];
                    c_creep[(row, ipsi)] -= f[3];
                    fw[(row, iy0)] += f[4];
                }
            }
        }
    }

    // Actuators.
    struct Act {
        j: Jac,
        kind: ActuatorKind,
        pn: Option<PneumaticActuator>,
        hy: Option<HydraulicActuator>,
    }
    // Passive elements and creep only (the nonlinear simulator adds the actuators itself).
    let (k_elements, c_elements, fw_elements) = (k.clone(), c.clone(), fw.clone());
    let mut acts = Vec::new();
    for a in &d.actuators {
        let n = unit(a.direction);
        let p = Vector3::from(a.point.value);
        let j = g.jac(&a.body_a, &a.body_b, |r| point_jacobian(r, p, n));
        let pn = a.pneumatic.as_ref().map(PneumaticActuator::from_file);
        let hy = a.hydraulic.as_ref().map(HydraulicActuator::from_file);
        if let Some(h) = &hy {
            let lin = h.linearise();
            add_spring(&mut k, &mut fw, &j, lin.k_h, false, &a.name)?;
            add_spring(&mut c, &mut fw, &j, lin.c_h, true, &a.name)?;
        }
        acts.push(Act {
            j,
            kind: a.kind,
            pn,
            hy,
        });
    }

    // Inputs and actuator states.
    let mut inputs = Vec::new();
    let mut states = Vec::new();
    for (i, cd) in g.coords.iter().enumerate() {
        let pre = dof_prefix(vehicle, cd);
        let _ = i;
        states.push(Signal::new(&pre, cd.dof.unit(), "displacement"));
        states.push(Signal::new(
            &format!("{pre}.vel"),
            cd.dof.rate_unit(),
            "rate",
        ));
    }
    let mut act_state = Vec::new();
    let mut act_inputs: Vec<Vec<usize>> = Vec::new();
    for (a, af) in acts.iter().zip(&d.actuators) {
        let nm = &af.name;
        let mut ins = Vec::new();
        match a.kind {
            ActuatorKind::Force => {
                act_state.push(None);
                ins.push(inputs.len());
                inputs.push(Signal::new(
                    &format!("act.{nm}.force_cmd"),
                    "N",
                    "commanded force of an ideal actuator",
                ));
            }
            ActuatorKind::Pneumatic => {
                act_state.push(Some(states.len()));
                states.push(Signal::new(
                    &format!("act.{nm}.force"),
                    "N",
                    "pneumatic actuator force",
                ));
                match opts.pneumatic_inputs {
                    PneumaticInputs::PerChamber => {
                        ins.push(inputs.len());
                        inputs.push(Signal::new(
                            &format!("act.{nm}.head.duty"),
                            "1",
                            "head-chamber equivalent duty ν (+ charge, − discharge)",
                        ));
                        ins.push(inputs.len());
                        inputs.push(Signal::new(
                            &format!("act.{nm}.rod.duty"),
                            "1",
                            "rod-chamber equivalent duty ν (+ charge, − discharge)",
                        ));
                    }
                    PneumaticInputs::Combined => {
                        ins.push(inputs.len());
                        inputs.push(Signal::new(
                            &format!("act.{nm}.duty"),
                            "1",
                            "combined equivalent duty: head +ν, rod −ν",
                        ));
                    }
                }
            }
            ActuatorKind::Hydraulic => {
                act_state.push(Some(states.len()));
                states.push(Signal::new(
                    &format!("act.{nm}.volume"),
                    "m^3",
                    "integrated valve flow V = ∫Q dt",
                ));
                ins.push(inputs.len());
                inputs.push(Signal::new(
                    &format!("act.{nm}.flow"),
                    "m^3/s",
                    "flow-rate control valve flow Q",
                ));
            }
        }
        act_inputs.push(ins);
    }

    let nx = states.len();
    let nu = inputs.len();
    let mut am = Mat::<f64>::zeros(nx, nx);
    let mut bm = Mat::<f64>::zeros(nx, nu);
    let mut dm = Mat::<f64>::zeros(nx, nw);
    let minv: Vec<f64> = g.coords.iter().map(|c| 1.0 / c.inertia).collect();
    for i in 0..nq {
        am[(2 * i, 2 * i + 1)] = 1.0;
        for j in 0..nq {
            am[(2 * i + 1, 2 * j)] = -(k[(i, j)] + k_creep[(i, j)]) * minv[i];
            am[(2 * i + 1, 2 * j + 1)] = -(c[(i, j)] + c_creep[(i, j)]) * minv[i];
        }
        for w in 0..nw {
            dm[(2 * i + 1, w)] = fw[(i, w)] * minv[i];
        }
    }
    // Actuator forces on the bodies and actuator state equations.
    let rate_col = |a: &Jac, pi: usize, name: &str| -> Result<usize, AssemblyError> {
        let p = &g.presc[pi];
        let _ = a;
        p.rate.ok_or_else(|| AssemblyError::MissingRate {
            element: name.to_string(),
            body: d.prescribed[p.body - n_body].name.clone(),
            dof: p.dof.name().into(),
        })
    };
    for (ai, (a, af)) in acts.iter().zip(&d.actuators).enumerate() {
        let ins = &act_inputs[ai];
        match a.kind {
            ActuatorKind::Force => {
                for i in 0..nq {
                    bm[(2 * i + 1, ins[0])] += a.j.q[i] * minv[i];
                }
            }
            ActuatorKind::Pneumatic => {
                let s = act_state[ai].unwrap_or(0);
                let pn = a.pn.as_ref().map(|p| p.linearise());
                let lin = pn.unwrap_or(crate::physics::pneumatic::PneumaticLinear {
                    b_head: 0.0,
                    b_rod: 0.0,
                    k_p: 0.0,
                });
                for i in 0..nq {
                    am[(2 * i + 1, s)] += a.j.q[i] * minv[i];
                    am[(s, 2 * i + 1)] -= lin.k_p * a.j.q[i];
                }
                for pi in 0..g.presc.len() {
                    if a.j.p[pi] != 0.0 {
                        dm[(s, rate_col(&a.j, pi, &af.name)?)] -= lin.k_p * a.j.p[pi];
                    }
                }
                match opts.pneumatic_inputs {
                    PneumaticInputs::PerChamber => {
                        bm[(s, ins[0])] = lin.b_head;
                        bm[(s, ins[1])] = -lin.b_rod;
                    }
                    PneumaticInputs::Combined => bm[(s, ins[0])] = lin.b_head + lin.b_rod,
                }
            }
            ActuatorKind::Hydraulic => {
                let s = act_state[ai].unwrap_or(0);
                let lin = a.hy.as_ref().map(|h| h.linearise());
                let (kv, dq) = lin.map(|l| (l.k_v, l.d_q)).unwrap_or((0.0, 0.0));
                bm[(s, ins[0])] = 1.0;
                for i in 0..nq {
                    am[(2 * i + 1, s)] += a.j.q[i] * kv * minv[i];
                    bm[(2 * i + 1, ins[0])] += a.j.q[i] * dq * minv[i];
                }
            }
        }
    }

    // Outputs.
    let mut outputs = Vec::new();
    let mut crows: Vec<Vec<f64>> = Vec::new();
    let mut durows: Vec<Vec<f64>> = Vec::new();
    let mut dwrows: Vec<Vec<f64>> = Vec::new();
    let zero_u = vec![0.0; nu];
    let zero_w = vec![0.0; nw];
    let mut push = |sig: Signal, c: Vec<f64>, du: Vec<f64>, dw: Vec<f64>| {
        outputs.push(sig);
        crows.push(c);
        durows.push(du);
        dwrows.push(dw);
    };
    let row_of =
        |m: &Mat<f64>, r: usize| -> Vec<f64> { (0..m.ncols()).map(|j| m[(r, j)]).collect() };
    for (i, cd) in g.coords.iter().enumerate() {
        let pre = dof_prefix(vehicle, cd);
        let mut e = vec![0.0; nx];
        e[2 * i] = 1.0;
        push(
            Signal::new(&pre, cd.dof.unit(), "displacement"),
            e,
            zero_u.clone(),
            zero_w.clone(),
        );
        let mut e = vec![0.0; nx];
        e[2 * i + 1] = 1.0;
        push(
            Signal::new(&format!("{pre}.vel"), cd.dof.rate_unit(), "rate"),
            e,
            zero_u.clone(),
            zero_w.clone(),
        );
        push(
            Signal::new(&format!("{pre}.acc"), cd.dof.acc_unit(), "acceleration"),
            row_of(&am, 2 * i + 1),
            row_of(&bm, 2 * i + 1),
            row_of(&dm, 2 * i + 1),
        );
    }
    for pt in &d.points {
        let b = g.body(&pt.body);
        let p = Vector3::from(pt.point.value);
        for (dir, nm) in [(Vector3::y(), "y"), (Vector3::z(), "z")] {
            let row = point_jacobian(g.reference(b), p, dir);
            let (mut cr, mut du, mut dw) = (vec![0.0; nx], vec![0.0; nu], vec![0.0; nw]);
            for (i, cd) in g.coords.iter().enumerate() {
                if cd.body == b && row[cd.dof.index()] != 0.0 {
                    let f = row[cd.dof.index()];
                    for (j, v) in cr.iter_mut().enumerate() {
                        *v += f * am[(2 * i + 1, j)];
                    }
                    for (j, v) in du.iter_mut().enumerate() {
                        *v += f * bm[(2 * i + 1, j)];
                    }
                    for (j, v) in dw.iter_mut().enumerate() {
                        *v += f * dm[(2 * i + 1, j)];
                    }
                }
            }
            push(
                Signal::new(
                    &format!("point.{}.{nm}.acc", pt.name),
                    "m/s^2",
                    &format!("acceleration at {} ({})", pt.name, pt.description),
                ),
                cr,
                du,
                dw,
            );
        }
    }
    let stroke_row = |j: &Jac| -> (Vec<f64>, Vec<f64>) {
        let mut cr = vec![0.0; nx];
        for i in 0..nq {
            cr[2 * i] = j.q[i];
        }
        let mut dw = vec![0.0; nw];
        for (pi, p) in g.presc.iter().enumerate() {
            dw[p.disp] += j.p[pi];
        }
        (cr, dw)
    };
    for (e, j) in d.elements.iter().zip(&element_jacs) {
        let (cr, dw) = stroke_row(j);
        let unit = if e.kind == ElementKind::Rotational {
            "rad"
        } else {
            "m"
        };
        push(
            Signal::new(
                &format!("stroke.{}", e.name),
                unit,
                "element deflection nᵀ(u_b − u_a)",
            ),
            cr,
            zero_u.clone(),
            dw,
        );
    }
    for (ai, (a, af)) in acts.iter().zip(&d.actuators).enumerate() {
        let (cr, dw) = stroke_row(&a.j);
        push(
            Signal::new(
                &format!("act.{}.stroke", af.name),
                "m",
                "actuator extension",
            ),
            cr.clone(),
            zero_u.clone(),
            dw.clone(),
        );
        let name = format!("act.{}.force", af.name);
        match a.kind {
            ActuatorKind::Force => {
                let mut du = vec![0.0; nu];
                du[act_inputs[ai][0]] = 1.0;
                push(
                    Signal::new(&name, "N", "actuator force"),
                    vec![0.0; nx],
                    du,
                    zero_w.clone(),
                );
            }
            ActuatorKind::Pneumatic => {
                let mut e = vec![0.0; nx];
                e[act_state[ai].unwrap_or(0)] = 1.0;
                push(
                    Signal::new(&name, "N", "actuator force"),
                    e,
                    zero_u.clone(),
                    zero_w.clone(),
                );
            }
            ActuatorKind::Hydraulic => {
                let lin = a.hy.as_ref().map(|h| h.linearise());
                let (kv, kh, ch, dq) = lin
                    .map(|l| (l.k_v, l.k_h, l.c_h, l.d_q))
                    .unwrap_or_default();
                let mut cr2: Vec<f64> = cr.iter().map(|v| -kh * v).collect();
                for i in 0..nq {
                    cr2[2 * i + 1] = -ch * a.j.q[i];
                }
                cr2[act_state[ai].unwrap_or(0)] = kv;
                let mut dw2: Vec<f64> = dw.iter().map(|v| -kh * v).collect();
                for (pi, p) in g.presc.iter().enumerate() {
                    if a.j.p[pi] != 0.0 {
                        dw2[rate_col(&a.j, pi, &af.name)?] -= ch * a.j.p[pi];
                    }
                    let _ = p;
                }
                let mut du = vec![0.0; nu];
                du[act_inputs[ai][0]] = dq;
                push(Signal::new(&name, "N", "actuator force"), cr2, du, dw2);
            }
        }
    }
    let ny = outputs.len();
    let to_mat =
        |rows: &[Vec<f64>], ncols: usize| Mat::<f64>::from_fn(ny, ncols, |i, j| rows[i][j]);
    let mass = Mat::<f64>::from_fn(
        nq,
        nq,
        |i, j| if i == j { g.coords[i].inertia } else { 0.0 },
    );
    let coord_sigs = g
        .coords
        .iter()
        .map(|cd| {
            Signal::new(
                &dof_prefix(vehicle, cd),
                cd.dof.unit(),
                "generalised coordinate",
            )
        })
        .collect();
    Ok(StateSpace {
        c: to_mat(&crows, nx),
        du: to_mat(&durows, nu),
        dw: to_mat(&dwrows, nw),
        a: am,
        b: bm,
        d: dm,
        states,
        inputs,
        disturbances,
        outputs,
        speed,
        model: vehicle.desc.name.clone(),
        second_order: SecondOrder {
            m: mass,
            k,
            c,
            k_creep,
            c_creep,
            coords: coord_sigs,
            k_elements,
            c_elements,
            fw_elements,
            elements: d
                .elements
                .iter()
                .zip(&element_jacs)
                .map(|(e, j)| ElementJacobian {
                    name: e.name.clone(),
                    jq: j.q.clone(),
                    jp: j.p.clone(),
                    bump_stop: e
                        .bump_stop
                        .as_ref()
                        .map(|b| (b.clearance.value, b.stiffness.value)),
                })
                .collect(),
            actuators: d
                .actuators
                .iter()
                .zip(&acts)
                .map(|(a, x)| ElementJacobian {
                    name: a.name.clone(),
                    jq: x.j.q.clone(),
                    jp: x.j.p.clone(),
                    bump_stop: None,
                })
                .collect(),
            prescribed: g.presc.iter().map(|p| (p.disp, p.rate)).collect(),
        },
    })
}
