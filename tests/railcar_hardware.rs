//! Issue 6 hardware items on the nonlinear 7-DOF plant: the PWM valve sets on random track and
//! their air consumption (a mass balance), and the creep saturation at the adhesion limit.
use skyhook::sim::railcar::{run_pwm, Controller, RailcarPlant};
use skyhook::sim::track::{SynthesisParams, TrackIrregularity, TrackSpectrum};
use skyhook::sim::validation::{random_track, ValidationSettings};

fn synth(m: &str) -> skyhook::synth::Synthesis {
    let spec = skyhook::model::spec::load_spec(format!("models/{m}.spec.json")).unwrap();
    skyhook::synth::synthesize(&spec).unwrap()
}

fn plant(s: &skyhook::synth::Synthesis) -> RailcarPlant {
    let inputs = skyhook::synth::assembly_options(&s.problem.spec).pneumatic_inputs;
    RailcarPlant::new(&s.problem.vehicle, &s.problem.ss, inputs)
}

/// Air consumption: with isothermal chambers (the model's n = 1) d(PV)/dt = R T ṁ exactly, so
/// the air held in the chambers changes by ∫ supply − ∫ exhaust. The integrals are RK4
/// quadratures carried along the event-exact steps, so the balance closes to the integrator's
/// error: between switching instants everything is smooth, and RK4 at 4 ms on the chamber
/// time constants (≥ 50 ms) errs by ~(h/τ)⁵ ≈ 1e-5 of the flow per step at worst; 1e-4 of the
/// supplied mass is allowed.
#[test]
fn pwm_random_track_air_mass_balance_closes() {
    let s = synth("sasaki-pneumatic");
    let p = plant(&s);
    let Some(Controller::Sampled {
        kd,
        period,
        measurement,
    }) = Some(skyhook::sim::validation::controller_of(&s))
    else {
        panic!("the pneumatic spec has a control period");
    };
    let track = TrackIrregularity::new(
        &TrackSpectrum::erri_low(),
        &SynthesisParams {
            components: 200,
            seed: 3,
            ..Default::default()
        },
    )
    .unwrap();
    let v = s.problem.ss.speed.unwrap();
    let w0 = track.disturbance(0.0, v);
    let m0 = p.air_mass(&p.initial_state(), &w0);
    let mut last = (0.0, Vec::new());
    let total = run_pwm(
        &p,
        &s.problem.vehicle,
        &kd,
        period,
        &measurement,
        s.problem.ss.b.ncols(),
        4.0,
        4,
        None,
        |t, w| w.copy_from_slice(&track.disturbance(t, v)),
        false,
        0.0,
        |smp| last = (smp.t, smp.x.to_vec()),
    )
    .unwrap();
    let m1 = p.air_mass(&last.1, &track.disturbance(last.0, v));
    let net = total.supply_mass - total.exhaust_mass;
    eprintln!(
        "air: supplied {:.4e} kg, exhausted {:.4e} kg, held {:.6e} → {:.6e} kg",
        total.supply_mass, total.exhaust_mass, m0, m1
    );
    assert!(total.supply_mass > 0.0 && total.exhaust_mass > 0.0);
    assert!(
        ((m1 - m0) - net).abs() < 1e-4 * total.supply_mass,
        "Δm {} vs ∫in − ∫out {}",
        m1 - m0,
        net
    );
}

/// The random-track run with the PWM valve sets (the default) reports both hardware variants and
/// their air consumption, and the same seed gives bit-identical figures. A short record keeps the
/// test fast; the figures of the 60 s run are in the README.
#[test]
fn random_track_pwm_is_deterministic_and_reports_consumption() {
    let s = synth("sasaki-pneumatic");
    let st = ValidationSettings::default();
    let a = random_track(&s, 5, 1.0, 4.0, &st).unwrap();
    let b = random_track(&s, 5, 1.0, 4.0, &st).unwrap();
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
    assert_eq!(a.hardware, "PWM valve sets");
    assert!(a.nonlinear_controlled_mean_flow.is_some());
    assert_eq!(a.consumption.len(), 2);
    for c in &a.consumption {
        eprintln!("{c:?}");
        assert!(c.air_mass_flow_kg_s > 0.0 && c.air_mass_flow_kg_s.is_finite());
        // isothermal is the lower, isentropic the upper bound of the compressor work
        assert!(c.compressor_power_w[0] < c.compressor_power_w[1]);
        assert_eq!(c.hydraulic_supply_power_w, 0.0);
    }
    // the controlled run reduces the vertical rms acceleration with either valve model
    let p = a.nonlinear_passive.rms_acc[0];
    assert!(a.nonlinear_controlled.rms_acc[0] < p);
    assert!(a.nonlinear_controlled_mean_flow.as_ref().unwrap().rms_acc[0] < p);
}

/// The hydraulic vehicle: no air, a positive supply power from the flow valves.
#[test]
fn random_track_hydraulic_reports_supply_power() {
    let s = synth("sasaki-hydraulic");
    let r = random_track(&s, 0, 1.0, 4.0, &ValidationSettings::default()).unwrap();
    assert_eq!(r.hardware, "flow valves");
    assert!(r.nonlinear_controlled_mean_flow.is_none());
    let c = &r.consumption[0];
    eprintln!("{c:?}");
    assert_eq!(c.air_mass_flow_kg_s, 0.0);
    assert!(c.hydraulic_supply_power_w > 0.0 && c.hydraulic_supply_power_w.is_finite());
}

/// Deterministic pseudo-random states around rest (no rand dependency needed: a fixed LCG).
fn states(p: &RailcarPlant, n: usize, scale: f64) -> Vec<Vec<f64>> {
    let mut seed = 12345u64;
    let mut r = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    (0..n)
        .map(|_| {
            let mut x = p.initial_state();
            for (i, xi) in x.iter_mut().enumerate().take(14) {
                // displacements ~ scale (m, rad), rates ~ scale·10 /s
                *xi += r() * scale * if i >= 7 { 10.0 } else { 1.0 };
            }
            x
        })
        .collect()
}

/// Creep saturation off is the linear plant (the same right-hand side bit for bit); on, with the
/// contact forces far below μN, it deviates from the linear creep by at most β/3 of each
/// contact's force (the Shen–Hedrick–Elkins cubic's bound), and the truck's lateral force and
/// yaw moment change by no more than the sum of those per-contact bounds.
#[test]
fn creep_saturation_is_linear_far_below_the_adhesion_limit() {
    let s = synth("sasaki-pneumatic");
    let lin = plant(&s);
    let off = plant(&s);
    let on = plant(&s).with_adhesion_limit(100.0).unwrap();
    let coords = &s.problem.ss.second_order.coords;
    let ix = |n: &str| coords.iter().position(|c| c.name == n).unwrap();
    let (iy, ipsi) = (ix("truck.y"), ix("truck.yaw"));
    let m = &s.problem.ss.second_order.m;
    let nq = coords.len();
    let n = lin.len();
    let u = vec![0.0; s.problem.ss.b.ncols()];
    let w = [1e-3, 2e-3, 1.5e-3, 1e-3, 1e-3];
    let limit = 100.0 * on.wheel_load();
    let creep = s.problem.vehicle.desc.creep[0].clone();
    let pts = skyhook::physics::creep::contact_points(&creep);
    for x in states(&lin, 50, 2e-3) {
        let (mut a, mut b, mut c) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        lin.rhs(&x, &u, &w, &mut a);
        off.rhs(&x, &u, &w, &mut b);
        on.rhs(&x, &u, &w, &mut c);
        assert_eq!(a, b, "saturation off must be the linear plant");
        let f_lin = lin.creep_forces(&x, &w);
        let (mut bound_y, mut bound_m) = (0.0, 0.0);
        for (&(fx, fy), &(xj, yj)) in f_lin[0].iter().zip(&pts) {
            let f = fx.hypot(fy);
            let d = f * (f / limit) / 3.0;
            bound_y += d;
            bound_m += d * (xj.abs() + yj.abs());
        }
        let dy = (c[nq + iy] - a[nq + iy]).abs() * m[(iy, iy)];
        let dm = (c[nq + ipsi] - a[nq + ipsi]).abs() * m[(ipsi, ipsi)];
        let rounding = 1e-9 * f_lin[0].iter().map(|f| f.0.hypot(f.1)).sum::<f64>();
        assert!(dy <= bound_y + rounding, "ΔF_y {dy} > {bound_y}");
        assert!(dm <= bound_m + rounding, "ΔM_z {dm} > {bound_m}");
        // nothing else changes
        for i in 0..n {
            if i != nq + iy && i != nq + ipsi {
                assert_eq!(a[i], c[i], "state {i}");
            }
        }
    }
}

/// With saturation on, no contact's creep force exceeds μN however large the creepage, and the
/// wheel load is the Manchester benchmark's 54.5 kN (railway.md §1.4: W = 54.5 kN/wheel) from
/// the model's masses.
#[test]
fn saturated_creep_forces_are_bounded_by_mu_n() {
    let s = synth("sasaki-pneumatic");
    let mu = 0.3;
    let p = plant(&s).with_adhesion_limit(mu).unwrap();
    let n_wheel = p.wheel_load();
    assert!((n_wheel - 54.5e3).abs() < 0.05e3, "wheel load {n_wheel} N");
    let lin = plant(&s);
    let w = [0.0, 0.0, 5e-3, 0.0, 0.0];
    let mut saturated = 0;
    for x in states(&p, 200, 3e-2) {
        for (fs, fl) in p.creep_forces(&x, &w)[0]
            .iter()
            .zip(&lin.creep_forces(&x, &w)[0])
        {
            let f = fs.0.hypot(fs.1);
            assert!(f <= mu * n_wheel * (1.0 + 1e-12), "|F| {f} > μN");
            if fl.0.hypot(fl.1) > 3.0 * mu * n_wheel {
                saturated += 1;
                assert!((f - mu * n_wheel).abs() < 1e-9 * f, "fully saturated at μN");
            }
        }
    }
    assert!(saturated > 0, "the test states reach full saturation");
    assert!(plant(&s).with_adhesion_limit(0.0).is_err());
    assert!(plant(&s).with_adhesion_limit(f64::NAN).is_err());
}

/// Bad input to `skyhook validate --adhesion` is a clear error with exit 2, before any run.
#[test]
fn validate_rejects_a_bad_adhesion_coefficient() {
    for mu in ["-0.3", "0", "NaN"] {
        let dir = tempfile::tempdir().unwrap();
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_skyhook"))
            .args(["validate", "models/sasaki-pneumatic.json"])
            .arg(format!("--adhesion={mu}"))
            .arg("--out")
            .arg(dir.path())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{mu}: {err}");
        assert!(
            err.contains("--adhesion") && err.contains("finite and > 0"),
            "{err}"
        );
        assert!(
            std::fs::read_dir(dir.path()).unwrap().next().is_none(),
            "no output written"
        );
    }
}
