//! Issue 2: the linear models assembled from the vehicle files — dimensions, structure, physics.
use faer::Mat;
use skyhook::linear::{assemble, passive_modes, AssemblyOptions, PneumaticInputs};
use skyhook::model::{load_vehicle, Dof, Vehicle};

fn opts(inputs: PneumaticInputs, creep: bool) -> AssemblyOptions {
    AssemblyOptions {
        speed: None,
        pneumatic_inputs: inputs,
        creep,
    }
}

fn dims(m: &Mat<f64>) -> (usize, usize) {
    (m.nrows(), m.ncols())
}

#[test]
fn sasaki_dimensions_match_the_paper() {
    // Sasaki eq 27: A 17x17, B 17x3 or 17x6, D 17x5; eq 35 (hydraulic): B 17x3.
    let pn = load_vehicle("models/sasaki-pneumatic.json").unwrap();
    let ss6 = assemble(&pn, &opts(PneumaticInputs::PerChamber, true)).unwrap();
    assert_eq!(
        (dims(&ss6.a), dims(&ss6.b), dims(&ss6.d)),
        ((17, 17), (17, 6), (17, 5))
    );
    let ss3 = assemble(&pn, &opts(PneumaticInputs::Combined, true)).unwrap();
    assert_eq!(
        (dims(&ss3.a), dims(&ss3.b), dims(&ss3.d)),
        ((17, 17), (17, 3), (17, 5))
    );
    let hy = load_vehicle("models/sasaki-hydraulic.json").unwrap();
    let ssh = assemble(&hy, &opts(PneumaticInputs::PerChamber, true)).unwrap();
    assert_eq!(
        (dims(&ssh.a), dims(&ssh.b), dims(&ssh.d)),
        ((17, 17), (17, 3), (17, 5))
    );
    // The disturbance vector is Sasaki's E = [z0, ż0, y0, φ0, φ̇0].
    let w: Vec<_> = ssh.disturbances.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        w,
        [
            "track.z0",
            "track.z0.rate",
            "track.y0",
            "track.phi0",
            "track.phi0.rate"
        ]
    );
    // The state order is Sasaki's x1..x14 (z2, ż2, y2, ẏ2, φ2, φ̇2, z1, ż1, y1, ẏ1, φ1, φ̇1, ψ1, ψ̇1).
    let x: Vec<_> = ss6
        .states
        .iter()
        .take(14)
        .map(|s| s.name.as_str())
        .collect();
    assert_eq!(
        x,
        [
            "carbody.z",
            "carbody.z.vel",
            "carbody.y",
            "carbody.y.vel",
            "carbody.roll",
            "carbody.roll.vel",
            "truck.z",
            "truck.z.vel",
            "truck.y",
            "truck.y.vel",
            "truck.roll",
            "truck.roll.vel",
            "truck.yaw",
            "truck.yaw.vel"
        ]
    );
}

fn max_abs(m: &Mat<f64>) -> f64 {
    let mut s = 0.0f64;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            s = s.max(m[(i, j)].abs());
        }
    }
    s
}

/// M symmetric positive definite; K and C symmetric with creep off. The matrices are sums of
/// k·JᵀJ computed in floating point, so symmetry holds to a few ulps of the largest entry.
#[test]
fn mass_stiffness_damping_structure() {
    for file in [
        "models/sasaki-pneumatic.json",
        "models/sasaki-hydraulic.json",
        "models/amcoach-lateral.json",
    ] {
        let v = load_vehicle(file).unwrap();
        let ss = assemble(&v, &opts(PneumaticInputs::PerChamber, false)).unwrap();
        let so = &ss.second_order;
        let n = so.m.nrows();
        for (name, m) in [("M", &so.m), ("K", &so.k), ("C", &so.c)] {
            let tol = 8.0 * f64::EPSILON * max_abs(m);
            for i in 0..n {
                for j in 0..n {
                    assert!(
                        (m[(i, j)] - m[(j, i)]).abs() <= tol,
                        "{file}: {name}[{i},{j}] not symmetric"
                    );
                }
            }
        }
        let eig = so.m.self_adjoint_eigenvalues(faer::Side::Lower).unwrap();
        assert!(
            eig.iter().all(|&l| l > 0.0),
            "{file}: M not positive definite: {eig:?}"
        );
        // K and C of passive elements are positive semidefinite (sums of k JᵀJ with k ≥ 0).
        for (name, m) in [("K", &so.k), ("C", &so.c)] {
            let e = m.self_adjoint_eigenvalues(faer::Side::Lower).unwrap();
            let tol = 64.0 * f64::EPSILON * max_abs(m) * n as f64;
            assert!(
                e.iter().all(|&l| l >= -tol),
                "{file}: {name} not PSD: {e:?}"
            );
        }
    }
}

/// Creep makes K and C non-symmetric: the creep stiffness couples y and ψ one way only
/// (F_y = 4 f22 ψ, but no lateral-displacement term in F_y).
#[test]
fn creep_is_non_symmetric_and_speed_dependent() {
    let v = load_vehicle("models/sasaki-pneumatic.json").unwrap();
    let at = |speed: f64| {
        assemble(
            &v,
            &AssemblyOptions {
                speed: Some(speed),
                ..Default::default()
            },
        )
        .unwrap()
    };
    let (s1, s2) = (at(20.0), at(40.0));
    let so = &s1.second_order;
    let iy = so.coords.iter().position(|c| c.name == "truck.y").unwrap();
    let ipsi = so
        .coords
        .iter()
        .position(|c| c.name == "truck.yaw")
        .unwrap();
    assert!((so.k_creep[(iy, ipsi)] - so.k_creep[(ipsi, iy)]).abs() > 1e5);
    // creep damping ∝ 1/V: doubling the speed halves it (exactly, up to rounding)
    let r = s2.second_order.c_creep[(iy, iy)] / so.c_creep[(iy, iy)];
    assert!((r - 0.5).abs() < 1e-12, "ratio {r}");
}

/// In the passive model the vertical subsystem is decoupled from lateral, roll and yaw: the
/// mechanical matrices have no vertical–other entries, and after replacing the left/right
/// actuator states by their sum and difference, A has no coupling between {carbody.z, truck.z,
/// sum of vertical forces} and the rest; the vertical disturbances z0, ż0 excite only that block.
#[test]
fn vertical_is_decoupled_from_lateral_roll_yaw() {
    for file in [
        "models/sasaki-pneumatic.json",
        "models/sasaki-hydraulic.json",
    ] {
        let v = load_vehicle(file).unwrap();
        let ss = assemble(&v, &Default::default()).unwrap();
        let so = &ss.second_order;
        let vert: Vec<bool> = so.coords.iter().map(|c| c.name.ends_with(".z")).collect();
        for m in [&so.k, &so.c, &so.k_creep, &so.c_creep] {
            for i in 0..vert.len() {
                for j in 0..vert.len() {
                    if vert[i] != vert[j] {
                        assert_eq!(m[(i, j)], 0.0, "{file}: coupling {i},{j}");
                    }
                }
            }
        }
        // state transform: f_l, f_r → s = (f_l + f_r)/2, d = (f_l − f_r)/2
        let n = ss.a.nrows();
        let il = ss
            .states
            .iter()
            .position(|s| s.name.starts_with("act.left."))
            .unwrap();
        let ir = ss
            .states
            .iter()
            .position(|s| s.name.starts_with("act.right."))
            .unwrap();
        let mut t = Mat::<f64>::identity(n, n);
        t[(il, il)] = 0.5;
        t[(il, ir)] = 0.5;
        t[(ir, il)] = 0.5;
        t[(ir, ir)] = -0.5;
        let tinv = {
            use faer::linalg::solvers::DenseSolveCore;
            t.partial_piv_lu().inverse()
        };
        let a2 = &t * &ss.a * &tinv;
        let d2 = &t * &ss.d;
        let is_vert = |k: usize| {
            ss.states[k].name.starts_with("carbody.z")
                || ss.states[k].name.starts_with("truck.z")
                || k == il
        };
        let tol = 1e-12 * max_abs(&ss.a);
        for i in 0..n {
            for j in 0..n {
                if is_vert(i) != is_vert(j) {
                    assert!(
                        a2[(i, j)].abs() <= tol,
                        "{file}: A'[{},{}] = {}",
                        ss.states[i].name,
                        ss.states[j].name,
                        a2[(i, j)]
                    );
                }
            }
            for w in 0..ss.disturbances.len() {
                let vertical_w = ss.disturbances[w].name.starts_with("track.z0");
                if !is_vert(i) && vertical_w {
                    assert!(
                        d2[(i, w)].abs() <= tol * 1e3,
                        "{file}: z0 excites {}",
                        ss.states[i].name
                    );
                }
                if is_vert(i) && !vertical_w {
                    assert!(
                        d2[(i, w)].abs() <= tol * 1e3,
                        "{file}: {} excites {}",
                        ss.disturbances[w].name,
                        ss.states[i].name
                    );
                }
            }
        }
    }
}

/// Thesis Ch. 2: the 1-DOF secondary lateral mode is "about 1 Hz". From Table 2.1,
/// ωn = sqrt(K/M) = sqrt(700 507 / 17 549) rad/s = 1.0056 Hz, ζ = C/(2 sqrt(KM)) = 0.158.
#[test]
fn amcoach_natural_frequency_is_about_one_hertz() {
    let v = load_vehicle("models/amcoach-lateral.json").unwrap();
    let ss = assemble(&v, &Default::default()).unwrap();
    let modes = passive_modes(&ss).unwrap();
    assert_eq!(modes.len(), 1);
    let (k, m, c): (f64, f64, f64) = (700_507.3, 17_549.17, 35_025.37);
    let wn: f64 = (k / m).sqrt() / (2.0 * std::f64::consts::PI);
    let zeta = c / (2.0 * (k * m).sqrt());
    // |λ| = ωn for an underdamped pair; file values are rounded to 0.1 N/m, 1 g: 1e-6 relative
    assert!(
        (modes[0].frequency_hz - wn).abs() < 1e-6 * wn,
        "{} vs {wn}",
        modes[0].frequency_hz
    );
    assert!(
        (modes[0].damping_ratio - zeta).abs() < 1e-6,
        "{} vs {zeta}",
        modes[0].damping_ratio
    );
    assert!(
        (modes[0].frequency_hz - 1.0).abs() < 0.05,
        "thesis: about 1 Hz"
    );
}

/// The passive vehicle is stable over its whole running-speed range (both actuator variants):
/// every non-integrating mode has Re λ < 0 on a grid of speeds from min to max.
#[test]
fn passive_vehicle_is_stable_over_speed_range() {
    for file in [
        "models/sasaki-pneumatic.json",
        "models/sasaki-hydraulic.json",
    ] {
        let v = load_vehicle(file).unwrap();
        let (lo, hi) = v.speed_range().unwrap();
        for i in 0..=20 {
            let s = lo + (hi - lo) * i as f64 / 20.0;
            let m = skyhook::linear::stability::least_stable_mode(&v, &Default::default(), s)
                .unwrap()
                .unwrap();
            assert!(m.re < 0.0, "{file}: unstable at {s} m/s: {m:?}");
        }
        let vc = skyhook::linear::stability::critical_speed(&v, &Default::default(), lo, 4.0 * hi)
            .unwrap();
        assert!(
            vc.is_none_or(|vc| vc > hi),
            "{file}: critical speed {vc:?} inside the range"
        );
    }
}

/// A rigid truck restrained in yaw by the secondary suspension alone hunts below about 20 m/s
/// (railway.md §2): removing the yaw dampers from the model must make it unstable in the range.
#[test]
fn without_yaw_dampers_the_rigid_truck_hunts_at_low_speed() {
    let mut v = load_vehicle("models/sasaki-pneumatic.json").unwrap();
    v.desc.elements.retain(|e| !e.name.starts_with("yawdamper"));
    let v = Vehicle::new(v.desc, "test").unwrap();
    let vc =
        skyhook::linear::stability::critical_speed(&v, &Default::default(), 2.0, 200.0).unwrap();
    let vc = vc.expect("must hunt");
    assert!(
        vc < 20.0,
        "critical speed without yaw dampers {vc} m/s, expected below ~20 m/s"
    );
}

/// Klingel: as the truck's mass and inertia go to zero and the suspension no longer restrains it,
/// its kinematic oscillation has angular frequency 2πV/L_b with L_b the rigid-bogie wavelength.
/// The truck's inertia enters the kinematic eigenvalue at second order in the mass scale ε (the
/// first-order term is real: it only tilts the neutral massless pair), so the error in Im λ must
/// fall like ε²; we assert below 10·ε²·ω and a strictly shrinking error. (Measured: 1.3e-4,
/// 1.3e-6, 1.4e-8 rad/s at ε = 0.1, 0.01, 0.001 — quadratic.)
#[test]
fn kinematic_mode_tends_to_klingel_frequency() {
    let base = load_vehicle("models/sasaki-pneumatic.json").unwrap();
    let speed = 30.0;
    let lb = skyhook::physics::creep::klingel_bogie_wavelength(&base.desc.creep[0]);
    let w_klingel = 2.0 * std::f64::consts::PI * speed / lb;
    let mut errs = Vec::new();
    for eps in [1e-1, 1e-2, 1e-3] {
        let mut d = base.desc.clone();
        d.elements.retain(|e| {
            !e.name.starts_with("yawdamper")
                && !e.name.contains("lateral")
                && !e.name.contains("longitudinal")
        });
        d.actuators.retain(|a| a.name != "lateral");
        for b in d.bodies.iter_mut().filter(|b| b.name == "truck") {
            for dof in b.dofs.iter_mut() {
                if matches!(dof.dof, Dof::Y | Dof::Yaw) {
                    dof.inertia.value *= eps;
                }
            }
        }
        let v = Vehicle::new(d, "klingel").unwrap();
        let ss = assemble(
            &v,
            &AssemblyOptions {
                speed: Some(speed),
                ..Default::default()
            },
        )
        .unwrap();
        let modes = passive_modes(&ss).unwrap();
        let best = modes
            .iter()
            .filter(|m| m.im > 0.0)
            .map(|m| (m.im - w_klingel).abs())
            .fold(f64::INFINITY, f64::min);
        assert!(
            best < 10.0 * eps * eps * w_klingel,
            "eps {eps}: |Im λ − 2πV/L_b| = {best}, 2πV/L_b = {w_klingel}"
        );
        errs.push(best);
    }
    eprintln!("Klingel errors at eps = 0.1, 0.01, 0.001: {errs:?} rad/s");
    assert!(
        errs[1] < errs[0] && errs[2] < errs[1],
        "error must shrink with the mass: {errs:?}"
    );
}
