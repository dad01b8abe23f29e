//! Issue 6 (first part): with small excitation the nonlinear 7-DOF closed loop matches the linear
//! closed-loop frequency response — a test of the whole loop's linearisation (plant assembly,
//! creep, actuator physics and their linearisations, the gain).
use faer::{c64, Mat};
use skyhook::sim::railcar::{sine_amplitude_ratio, Channel, Controller, RailcarPlant};

/// |G(jω)| of the linear closed loop ẋ = (A − BK)x + D w from the test-plant excitation of channel
/// `ch` (unit amplitude sine, with its rate where the disturbance vector carries one) to state i.
fn linear_ratio(
    a: &Mat<f64>,
    b: &Mat<f64>,
    d: &Mat<f64>,
    k: Option<&Mat<f64>>,
    ch: Channel,
    omega: f64,
    state: usize,
) -> f64 {
    let n = a.nrows();
    let acl = match k {
        Some(k) => a - b * k,
        None => a.clone(),
    };
    let m = Mat::<c64>::from_fn(n, n, |i, j| {
        c64::new(0.0, if i == j { omega } else { 0.0 }) - c64::new(acl[(i, j)], 0.0)
    });
    let col = |j: usize| Mat::<c64>::from_fn(n, 1, |i, _| c64::new(d[(i, j)], 0.0));
    let rhs = match ch {
        Channel::Vertical => &col(0) + &col(1) * faer::Scale(c64::new(0.0, omega)),
        Channel::Lateral => col(2),
        Channel::Rolling => &col(3) + &col(4) * faer::Scale(c64::new(0.0, omega)),
    };
    use faer::linalg::solvers::Solve;
    let x = m.partial_piv_lu().solve(&rhs);
    x[(state, 0)].norm()
}

/// Tolerance: the neglected terms are second order, so the relative deviation from the linear
/// response scales as stroke/L, with L = V0/s the "air (or gas) column length" of the actuator
/// chambers and accumulators (≥ 0.3 m for both vehicles). With 0.1 mm (0.1 mrad) excitation and
/// amplitude ratios below 10 the strokes stay below 1 mm, so the deviation must be below
/// 1 mm/0.3 m ≈ 3e-3; RK4 at 0.5 ms adds below 1e-6 (|λ h| ≤ 0.15 for the fastest pole). The
/// hydraulic valves are idealised here (the linear model has no valve lag); the lag's effect is
/// the subject of the validation report, not of this test.
#[test]
fn small_excitation_matches_linear_closed_loop() {
    for (model, amp_v, amp_r) in [
        ("sasaki-pneumatic", 1e-4, 1e-4),
        ("sasaki-hydraulic", 1e-4, 1e-4),
    ] {
        let spec = skyhook::model::spec::load_spec(format!("models/{model}.spec.json")).unwrap();
        let s = skyhook::synth::synthesize(&spec).unwrap();
        let ss = &s.problem.ss;
        let inputs = skyhook::synth::assembly_options(&spec).pneumatic_inputs;
        let plant = RailcarPlant::new(&s.problem.vehicle, ss, inputs).with_ideal_valves();
        let nu = ss.b.ncols();
        let coord = |name: &str| {
            ss.second_order
                .coords
                .iter()
                .position(|c| c.name == name)
                .unwrap()
        };
        for (ch, amp, out, omega) in [
            (Channel::Vertical, amp_v, "carbody.z", 7.0),
            (Channel::Lateral, amp_v, "carbody.y", 3.5),
            (Channel::Rolling, amp_r, "carbody.roll", 5.5),
        ] {
            let ci = coord(out);
            for (ctl, k) in [
                (Controller::Passive, None),
                (Controller::Continuous(s.care.k.clone()), Some(&s.care.k)),
            ] {
                let lin = linear_ratio(&ss.a, &ss.b, &ss.d, k, ch, omega, 2 * ci);
                let period = 2.0 * std::f64::consts::PI / omega;
                let settle = (60.0 / period).ceil() as usize;
                let nl =
                    sine_amplitude_ratio(&plant, &ctl, nu, ch, amp, omega, ci, 5e-4, settle, 10);
                let rel = (nl - lin).abs() / lin;
                eprintln!("{model} {ch:?} {out} ω={omega} {}: nonlinear {nl:.6} linear {lin:.6} rel {rel:.2e}", if k.is_some() { "LQR" } else { "passive" });
                assert!(rel < 3e-3, "{model} {ch:?}: nonlinear {nl} vs linear {lin}");
            }
        }
    }
}
