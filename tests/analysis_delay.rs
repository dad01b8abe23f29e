//! Delays: Padé accuracy against e^{−jωτ}, continuous and sampled-data delay margins, and the
//! exact ZOH model with a fractional input delay against its closed form.
use faer::linalg::solvers::Solve;
use faer::{c64, Mat};
use skyhook::analysis::{
    discrete_frequency_response, discrete_loop_at_a_time_margins, frequency_response,
    loop_at_a_time_margins, pade, sampled_loop, with_input_delay_pade, MarginSettings,
};

fn factorial(n: usize) -> f64 {
    (1..=n).map(|k| k as f64).product()
}

/// Leading term of the [N/N] Padé error for e^{−x}: (N!)² / ((2N)! (2N+1)!) x^{2N+1}.
fn pade_error_bound(order: usize, x: f64) -> f64 {
    factorial(order).powi(2) / (factorial(2 * order) * factorial(2 * order + 1))
        * x.powi(2 * order as i32 + 1)
}

/// Rounding bound for one evaluation of C (sI − A)⁻¹ B + D by a backward-stable solve:
/// 16·n·ε·κ₂(sI − A)·(‖C‖_F ‖X‖_F + |D|).
fn rounding_bound(a: &Mat<f64>, b: &Mat<f64>, c: &Mat<f64>, d: f64, s: c64) -> f64 {
    let n = a.nrows();
    let m = Mat::<c64>::from_fn(n, n, |i, j| {
        c64::new(-a[(i, j)], 0.0) + if i == j { s } else { c64::new(0.0, 0.0) }
    });
    let bc = Mat::<c64>::from_fn(n, 1, |i, _| c64::new(b[(i, 0)], 0.0));
    let x = m.partial_piv_lu().solve(&bc);
    let sv = m.singular_values().unwrap();
    let xn = (0..n).map(|i| x[(i, 0)].norm_sqr()).sum::<f64>().sqrt();
    16.0 * n as f64 * f64::EPSILON * sv[0] / sv[n - 1] * (c.norm_l2() * xn + d.abs())
}

#[test]
fn pade_matches_exponential_at_low_frequency_and_is_all_pass() {
    let tau = 0.045; // a pneumatic valve-like transport delay
    for order in 1..=6 {
        let p = pade(tau, order).unwrap();
        assert_eq!(p.nstates(), order);
        let omegas: Vec<f64> = (1..=20).map(|k| k as f64 * 0.5 / tau / 20.0).collect(); // ωτ ≤ 0.5
        let fr = frequency_response(&p.a, &p.b, &p.c, &p.d, &omegas).unwrap();
        for (k, &w) in omegas.iter().enumerate() {
            let exact = c64::new((w * tau).cos(), -(w * tau).sin());
            let err = (fr.value(k, 0, 0) - exact).norm();
            // Leading term, 10 % slack for the next term (relative size ≤ x/(2N+2) ≤ 1/8 here),
            // plus rounding of the evaluation (the companion form's condition grows with N).
            let round = rounding_bound(&p.a, &p.b, &p.c, p.d[(0, 0)], c64::new(0.0, w));
            let tol = 1.1 * pade_error_bound(order, w * tau) + round;
            assert!(
                err <= tol,
                "order {order}, ωτ={}: |P − e^(−jωτ)| = {err:e}, tol {tol:e}",
                w * tau
            );
            let mag = fr.value(k, 0, 0).norm();
            assert!(
                (mag - 1.0).abs() <= round,
                "order {order}: |P(jω)| = {mag}, expected 1, tol {round:e}"
            );
        }
    }
    let id = pade(0.0, 3).unwrap();
    assert_eq!(id.nstates(), 0);
    assert!(id.d[(0, 0)] == 1.0);
    assert!(pade(-1.0, 3).is_err() && pade(0.1, 11).is_err());
}

fn allmargin_abk() -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let a = Mat::from_fn(3, 3, |i, j| match (i, j) {
        (0, 1) | (1, 2) => 1.0,
        (2, _) => -10.0,
        _ => 0.0,
    });
    let b = Mat::from_fn(3, 1, |i, _| f64::from(i == 2));
    let k = Mat::from_fn(1, 3, |_, j| if j == 0 { 25.0 } else { 0.0 });
    (a, b, k)
}

/// An all-pass delay leaves |L| (hence ω_c) unchanged and lowers the phase margin by ω_c τ; with
/// the Padé block the shortfall is the Padé phase error at ω_c τ.
#[test]
fn pade_delay_lowers_phase_margin_by_omega_c_tau() {
    let (a, b, k) = allmargin_abk();
    let s = MarginSettings::default();
    let base = &loop_at_a_time_margins(&a, &b, &k, &s).unwrap()[0].margins;
    let (tau, order) = (0.1, 5);
    let pl = with_input_delay_pade(&a, &b, &k, tau, order).unwrap();
    assert_eq!(pl.a.nrows(), 3 + order);
    assert_eq!(pl.delay_states, order);
    let del = &loop_at_a_time_margins(&pl.a, &pl.b, &pl.k, &s).unwrap()[0].margins;
    let (p0, p1) = (base.phase.unwrap(), del.phase.unwrap());
    let tol_w = 1e-9 * p0.omega;
    assert!(
        (p1.omega - p0.omega).abs() <= tol_w,
        "ω_c {} vs {} (tol {tol_w:e})",
        p1.omega,
        p0.omega
    );
    let want = p0.value - (p0.omega * tau).to_degrees();
    let tol = pade_error_bound(order, p0.omega * tau).to_degrees() * 1.1 + 1e-9;
    assert!(
        (p1.value - want).abs() <= tol,
        "PM with delay {}°, expected {want}°, tol {tol:e}",
        p1.value
    );
    // The delay margin shrinks by τ.
    let dm = del.delay.unwrap().value;
    let want_dm = base.delay.unwrap().value - tau;
    assert!(
        (dm - want_dm).abs() <= tol.to_radians() / p0.omega + 1e-12,
        "DM {dm}, expected {want_dm}"
    );
}

/// Scalar plant ẋ = a x + b u(t − τ), τ = d h + τ': Φ = e^{ah}, Γ₀ = b (e^{a(h−τ')} − 1)/a,
/// Γ₁ = b e^{a(h−τ')} (e^{aτ'} − 1)/a (Åström & Wittenmark §2.3).
#[test]
fn sampled_model_with_fractional_delay_matches_closed_form() {
    let (a, b, h) = (-0.7f64, 1.3f64, 0.1f64);
    let am = Mat::from_fn(1, 1, |_, _| a);
    let bm = Mat::from_fn(1, 1, |_, _| b);
    let km = Mat::from_fn(1, 1, |_, _| 0.4);
    let tol = 16.0 * f64::EPSILON;
    for (tau, d_want, frac_want) in [
        (0.0, 0, 0.0),
        (0.03, 0, 0.03),
        (0.2, 2, 0.0),
        (0.23, 2, 0.03),
    ] {
        let sl = sampled_loop(&am, &bm, &km, h, tau).unwrap();
        assert_eq!(sl.delay_steps, d_want, "τ={tau}");
        assert!(
            (sl.delay_fraction - frac_want).abs() <= 1e-15,
            "τ={tau}: τ' = {}",
            sl.delay_fraction
        );
        let q = d_want + usize::from(frac_want > 0.0);
        assert_eq!(sl.phi.nrows(), 1 + q);
        let f = frac_want;
        let g0 = b * ((a * (h - f)).exp() - 1.0) / a;
        let g1 = b * (a * (h - f)).exp() * ((a * f).exp() - 1.0) / a;
        let mut phi = Mat::<f64>::zeros(1 + q, 1 + q);
        let mut gam = Mat::<f64>::zeros(1 + q, 1);
        phi[(0, 0)] = (a * h).exp();
        if d_want == 0 {
            gam[(0, 0)] = g0;
        } else {
            phi[(0, 1 + q - d_want)] = g0;
        }
        if f > 0.0 {
            phi[(0, 1)] += g1;
        }
        for j in 1..=q {
            if j < q {
                phi[(j, j + 1)] = 1.0;
            } else {
                gam[(j, 0)] = 1.0;
            }
        }
        for i in 0..=q {
            for j in 0..=q {
                let e = (sl.phi[(i, j)] - phi[(i, j)]).abs();
                assert!(
                    e <= tol,
                    "τ={tau}: Φ[{i},{j}] = {}, expected {}, tol {tol:e}",
                    sl.phi[(i, j)],
                    phi[(i, j)]
                );
            }
            let e = (sl.gamma[(i, 0)] - gam[(i, 0)]).abs();
            assert!(
                e <= tol,
                "τ={tau}: Γ[{i}] = {}, expected {}, tol {tol:e}",
                sl.gamma[(i, 0)],
                gam[(i, 0)]
            );
        }
        assert!(sl.k[(0, 0)] == 0.4 && (1..=q).all(|j| sl.k[(0, j)] == 0.0));
    }
}

/// Whole-period delays multiply L(z) by z^{−d}: |L| is unchanged, the phase margin drops by
/// ω_c d h exactly and the delay margin by d h.
#[test]
fn sampled_loop_whole_period_delay_shifts_margins_exactly() {
    let (a, b, k) = allmargin_abk();
    let h = 0.02;
    let s = MarginSettings::default();
    let l0 = sampled_loop(&a, &b, &k, h, 0.0).unwrap();
    let l2 = sampled_loop(&a, &b, &k, h, 2.0 * h).unwrap();
    let m0 = &discrete_loop_at_a_time_margins(&l0.phi, &l0.gamma, &l0.k, h, &s).unwrap()[0].margins;
    let m2 = &discrete_loop_at_a_time_margins(&l2.phi, &l2.gamma, &l2.k, h, &s).unwrap()[0].margins;
    let (p0, p2) = (m0.phase.unwrap(), m2.phase.unwrap());
    let tw = 1e-9 * p0.omega;
    assert!(
        (p0.omega - p2.omega).abs() <= tw,
        "ω_c {} vs {}, tol {tw:e}",
        p0.omega,
        p2.omega
    );
    let want = p0.value - (p0.omega * 2.0 * h).to_degrees();
    assert!(
        (p2.value - want).abs() <= 1e-8,
        "PM {}°, expected {want}°",
        p2.value
    );
    let (d0, d2) = (m0.delay.unwrap().value, m2.delay.unwrap().value);
    assert!(
        (d0 - d2 - 2.0 * h).abs() <= 1e-10,
        "DM {d0} − {d2} ≠ 2h = {}",
        2.0 * h
    );
    assert!((m0.delay_samples().unwrap() - d0 / h).abs() <= 1e-12);
    // Sampling at 50 Hz costs about half a period of phase at ω_c versus the continuous loop.
    let mc = &loop_at_a_time_margins(&a, &b, &k, &s).unwrap()[0].margins;
    let lag = mc.phase.unwrap().value - p0.value;
    let half = (mc.phase.unwrap().omega * h / 2.0).to_degrees();
    assert!(
        (lag - half).abs() <= 0.2 * half,
        "ZOH lag {lag}°, expected ≈ ωh/2 = {half}°"
    );
    assert_eq!(m0.closed_loop_stable, Some(true));
}

#[test]
fn discrete_response_of_pure_delay_is_exact() {
    // Φ = 0 shift register of length 3: G(z) = z^{−3}, |G| = 1, phase −3ωh.
    let h = 0.01;
    let a = Mat::<f64>::zeros(1, 1);
    let b = Mat::<f64>::zeros(1, 1);
    let k = Mat::from_fn(1, 1, |_, _| 0.0);
    let sl = sampled_loop(&a, &b, &k, h, 3.0 * h).unwrap();
    // Output the oldest stored input u[k−3].
    let c = Mat::from_fn(1, 4, |_, j| f64::from(j == 1));
    let omegas: Vec<f64> = (1..50)
        .map(|i| i as f64 * std::f64::consts::PI / h / 50.0)
        .collect();
    let fr =
        discrete_frequency_response(&sl.phi, &sl.gamma, &c, &Mat::zeros(1, 1), h, &omegas).unwrap();
    let ph = fr.phase_deg_unwrapped(0, 0);
    for (i, &w) in omegas.iter().enumerate() {
        let want = -(3.0 * w * h).to_degrees();
        assert!(
            (ph[i] - want).abs() <= 1e-9,
            "ω={w}: phase {}°, expected {want}°",
            ph[i]
        );
        assert!((fr.magnitude(0, 0)[i] - 1.0).abs() <= 1e-14);
    }
}

/// L(z) = k/(z − 0.5): at the Nyquist frequency z = −1, L = −k/1.5 is real and negative, so the
/// upward gain margin is 1.5/k at ω = π/h (the closed-loop pole 0.5 − g·k leaves the unit circle
/// at z = −1 exactly when g = 1.5/k). Unit gain where cos θ = 1.25 − k², θ = ωh.
#[test]
fn discrete_margins_include_the_nyquist_crossing() {
    use skyhook::analysis::{discrete_siso_margins, StateSpace};
    let (h, k) = (0.01, 1.0);
    let ss = StateSpace::new(
        Mat::from_fn(1, 1, |_, _| 0.5),
        Mat::from_fn(1, 1, |_, _| 1.0),
        Mat::from_fn(1, 1, |_, _| k),
        Mat::zeros(1, 1),
    )
    .unwrap();
    let m = discrete_siso_margins(&ss, h, &MarginSettings::default()).unwrap();
    let gm = m.gain_up.unwrap();
    let wn = std::f64::consts::PI / h;
    assert!(
        (gm.value - 1.5 / k).abs() <= 1e-14,
        "GM {}, expected {}",
        gm.value,
        1.5 / k
    );
    assert!(
        (gm.omega - wn).abs() <= 1e-12 * wn,
        "GM frequency {}, expected π/h = {wn}",
        gm.omega
    );
    let th = (1.25 - k * k).acos();
    let pm = m.phase.unwrap();
    let want = 180.0 - c64::new(th.cos() - 0.5, th.sin()).arg().to_degrees();
    assert!(
        (pm.omega - th / h).abs() <= 1e-12 * th / h,
        "ω_c {}, expected {}",
        pm.omega,
        th / h
    );
    assert!(
        (pm.value - want).abs() <= 1e-10,
        "PM {}°, expected {want}°",
        pm.value
    );
    assert_eq!(m.closed_loop_stable, Some(true));
    assert!((m.delay_samples().unwrap() - want.to_radians() / th).abs() <= 1e-10);
}
