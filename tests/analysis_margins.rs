//! Margins against published values (MATLAB allmargin documentation example), closed forms
//! (second-order loop, disk margin of the second-order loop) and the LQR guarantees on systems
//! whose LQR gain has a closed form.
use faer::{c64, Mat};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use skyhook::analysis::{
    closed_loop_poles, loop_at_a_time_margins, multiloop_disk_margin, return_difference,
    siso_margins, siso_margins_fn, AnalysisError, MarginSettings, StateSpace,
};

/// L(s) = g / (s³ + 10 s² + 10 s + 10) in controllable canonical form.
fn allmargin_loop(g: f64) -> StateSpace {
    let a = Mat::from_fn(3, 3, |i, j| match (i, j) {
        (0, 1) | (1, 2) => 1.0,
        (2, _) => -10.0,
        _ => 0.0,
    });
    let b = Mat::from_fn(3, 1, |i, _| f64::from(i == 2));
    let c = Mat::from_fn(1, 3, |_, j| if j == 0 { g } else { 0.0 });
    StateSpace::new(a, b, c, Mat::zeros(1, 1)).unwrap()
}

/// |published − actual| ≤ half a unit in the last published decimal.
fn assert_published(name: &str, actual: f64, published: f64, decimals: i32) {
    let tol = 0.5 * 10f64.powi(-decimals);
    assert!(
        (actual - published).abs() <= tol,
        "{name}: computed {actual}, published {published}, tol {tol:e}"
    );
}

fn assert_close(name: &str, actual: f64, expected: f64, tol: f64) {
    assert!(
        (actual - expected).abs() <= tol,
        "{name}: computed {actual}, expected {expected}, tol {tol:e}"
    );
}

/// MATLAB Control System Toolbox documentation, `allmargin`, first example:
/// L = tf(25,[1 10 10 10]) → GainMargin 3.6000 at 3.1623 rad/s, PhaseMargin 29.1104° at
/// 1.7844 rad/s, DelayMargin 0.2847 s at 1.7844 rad/s, Stable 1.
/// (https://mathworks.com/help/control/ref/dynamicsystem.allmargin.html)
#[test]
fn matlab_allmargin_example_matches_published_digits() {
    let m = siso_margins(&allmargin_loop(25.0), &MarginSettings::default()).unwrap();
    let gm = m.gain_up.expect("an upward gain margin");
    assert_published("gain margin", gm.value, 3.6000, 4);
    assert_published("GM frequency", gm.omega, 3.1623, 4);
    assert!(
        m.gain_down.is_none(),
        "no downward margin expected, got {:?}",
        m.gain_down
    );
    let pm = m.phase.expect("a phase margin");
    assert_published("phase margin", pm.value, 29.1104, 4);
    assert_published("PM frequency", pm.omega, 1.7844, 4);
    let dm = m.delay.expect("a delay margin");
    assert_published("delay margin", dm.value, 0.2847, 4);
    assert_published("DM frequency", dm.omega, 1.7844, 4);
    assert_eq!(m.closed_loop_stable, Some(true));
    assert_eq!(
        m.gain_crossings.len(),
        1,
        "crossings {:?}",
        m.gain_crossings
    );
    assert_eq!(
        m.phase_crossings.len(),
        1,
        "crossings {:?}",
        m.phase_crossings
    );
}

/// Reference by an independent route: |den(jω)|² = g² is the cubic x³ + 80x² − 100x + 100 − g² = 0
/// in x = ω²; solved by bisection to the last bit.
fn gain_crossover_reference(g: f64) -> f64 {
    let f = |x: f64| ((x + 80.0) * x - 100.0) * x + 100.0 - g * g;
    let (mut lo, mut hi) = (0.0, 100.0);
    assert!(f(lo) < 0.0 && f(hi) > 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (0.5 * (lo + hi)).sqrt()
}

fn pm_reference(w: f64) -> f64 {
    // PM = 180° + arg L = 180° − arg den(jω) for a positive gain, reduced to (−180°, 180°].
    let den = c64::new(10.0 - 10.0 * w * w, 10.0 * w - w * w * w);
    let mut pm = 180.0 - den.arg().to_degrees();
    if pm > 180.0 {
        pm -= 360.0;
    }
    pm
}

#[test]
fn allmargin_example_to_near_machine_precision() {
    let m = siso_margins(&allmargin_loop(25.0), &MarginSettings::default()).unwrap();
    // Phase crossover: Im den(jω) = 0 ⇒ ω = √10, den = −90 ⇒ GM = 90/25 = 3.6 exactly.
    // The root is refined to 4ε in ln ω; GM and ω carry a few ulps each.
    let tol = 64.0 * f64::EPSILON;
    assert_close("GM", m.gain_up.unwrap().value, 3.6, tol * 3.6);
    assert_close(
        "ω_pc",
        m.gain_up.unwrap().omega,
        10f64.sqrt(),
        tol * 10f64.sqrt(),
    );
    let wc = gain_crossover_reference(25.0);
    let pm = m.phase.unwrap();
    assert_close("ω_gc", pm.omega, wc, tol * wc);
    // dPM/dω ≈ −60°/(rad/s) here, so a 64ε relative error in ω moves PM by ~1e-12°.
    assert_close("PM", pm.value, pm_reference(wc), 1e-10);
    assert_close(
        "DM",
        m.delay.unwrap().value,
        pm_reference(wc).to_radians() / wc,
        1e-11,
    );
}

/// Gain 100 > 90: the closed loop is unstable, the only −180° crossing is a downward factor 0.9
/// and the phase margin is negative; the delay margin uses PM + 360°.
#[test]
fn unstable_high_gain_loop_keeps_negative_phase_margin() {
    let m = siso_margins(&allmargin_loop(100.0), &MarginSettings::default()).unwrap();
    assert_eq!(m.closed_loop_stable, Some(false));
    assert!(
        m.gain_up.is_none(),
        "unexpected upward margin {:?}",
        m.gain_up
    );
    assert_close(
        "GM down",
        m.gain_down.unwrap().value,
        0.9,
        64.0 * f64::EPSILON,
    );
    let wc = gain_crossover_reference(100.0);
    let pm = m.phase.unwrap();
    let want = pm_reference(wc);
    assert!(
        want < 0.0 && pm.value < 0.0,
        "phase margin {} must stay negative (reference {want})",
        pm.value
    );
    assert_close("PM", pm.value, want, 1e-10);
    assert_close(
        "DM",
        m.delay.unwrap().value,
        (want + 360.0).to_radians() / wc,
        1e-10,
    );
}

/// L(s) = ωn² / (s (s + 2ζωn)): ω_c = ωn √(√(1 + 4ζ⁴) − 2ζ²), PM = atan(2ζωn/ω_c), no phase
/// crossover (phase stays above −180°), delay margin PM/ω_c.
#[test]
fn second_order_loop_matches_closed_form() {
    for (zeta, wn) in [(0.1, 1.0), (0.3, 2.5), (0.7, 10.0), (1.5, 0.4)] {
        let a = Mat::from_fn(2, 2, |i, j| match (i, j) {
            (0, 1) => 1.0,
            (1, 1) => -2.0 * zeta * wn,
            _ => 0.0,
        });
        let b = Mat::from_fn(2, 1, |i, _| f64::from(i == 1));
        let c = Mat::from_fn(1, 2, |_, j| if j == 0 { wn * wn } else { 0.0 });
        let ss = StateSpace::new(a, b, c, Mat::zeros(1, 1)).unwrap();
        let m = siso_margins(&ss, &MarginSettings::default()).unwrap();
        let wc = wn * ((1.0 + 4.0 * zeta.powi(4)).sqrt() - 2.0 * zeta * zeta).sqrt();
        let pm = (2.0 * zeta * wn / wc).atan().to_degrees();
        let p = m.phase.unwrap();
        assert_close(
            &format!("ω_c (ζ={zeta})"),
            p.omega,
            wc,
            64.0 * f64::EPSILON * wc,
        );
        assert_close(&format!("PM (ζ={zeta})"), p.value, pm, 1e-11 * pm);
        assert_close(
            &format!("DM (ζ={zeta})"),
            m.delay.unwrap().value,
            pm.to_radians() / wc,
            1e-11,
        );
        assert!(
            m.gain_up.is_none() && m.gain_down.is_none(),
            "no gain margin expected: {m:?}"
        );
        assert_eq!(m.closed_loop_stable, Some(true));
    }
}

#[test]
fn closure_interface_agrees_with_state_space() {
    let l = |w: f64| {
        let s = c64::new(0.0, w);
        c64::new(25.0, 0.0) / (s * s * s + s * s * 10.0 + s * 10.0 + 10.0)
    };
    let settings = MarginSettings {
        omega_min: Some(1e-2),
        omega_max: Some(1e3),
        ..Default::default()
    };
    let m = siso_margins_fn(&l, &settings).unwrap();
    assert_close("GM", m.gain_up.unwrap().value, 3.6, 1e-13);
    let wc = gain_crossover_reference(25.0);
    assert_close("PM", m.phase.unwrap().value, pm_reference(wc), 1e-10);
    assert!(m.closed_loop_stable.is_none());
    assert!(matches!(
        siso_margins_fn(&l, &MarginSettings::default()),
        Err(AnalysisError::InvalidParameter {
            field: "omega_min",
            ..
        })
    ));
}

/// Second-order loop: S − ½ = (s² + 2ζωn s − ωn²) / (2 (s² + 2ζωn s + ωn²)), whose modulus peaks
/// at ω = ωn with value √(1 + ζ²)/(2ζ): α = 2ζ/√(1 + ζ²).
#[test]
fn single_loop_disk_margin_matches_closed_form() {
    for (zeta, wn) in [(0.2, 1.0), (0.5, 3.0), (0.9, 0.5)] {
        // As a state-feedback loop: ẋ = [[0,1],[0,−2ζωn]] x + [0;1] u, K = [ωn², 0].
        let a = Mat::from_fn(2, 2, |i, j| {
            if (i, j) == (0, 1) {
                1.0
            } else if (i, j) == (1, 1) {
                -2.0 * zeta * wn
            } else {
                0.0
            }
        });
        let b = Mat::from_fn(2, 1, |i, _| f64::from(i == 1));
        let k = Mat::from_fn(1, 2, |_, j| if j == 0 { wn * wn } else { 0.0 });
        let ch = &loop_at_a_time_margins(&a, &b, &k, &MarginSettings::default()).unwrap()[0];
        let alpha = 2.0 * zeta / (1.0 + zeta * zeta).sqrt();
        // A smooth maximum is located to ~√ε in ω but its value to ~ε.
        assert_close("α", ch.disk.alpha.unwrap(), alpha, 1e-12);
        assert_close("ω of peak", ch.disk.omega, wn, 1e-6 * wn);
        assert_close(
            "phase",
            ch.disk.phase_deg,
            (2.0 * (alpha / 2.0).atan()).to_degrees(),
            1e-10,
        );
        assert_close(
            "gain low",
            ch.disk.gain_low,
            (1.0 - alpha / 2.0) / (1.0 + alpha / 2.0),
            1e-12,
        );
        assert_close(
            "gain high",
            ch.disk.gain_high.unwrap(),
            (1.0 + alpha / 2.0) / (1.0 - alpha / 2.0),
            1e-11,
        );
        assert!(ch.disk.exact && ch.disk.closed_loop_stable);
        let md = multiloop_disk_margin(&a, &b, &k, &MarginSettings::default()).unwrap();
        assert_close(
            "multi-loop α (one channel)",
            md.alpha.unwrap(),
            alpha,
            1e-12,
        );
    }
}

/// Symmetric square root (or inverse root) through the eigendecomposition.
fn sym_fn(m: &Mat<f64>, f: impl Fn(f64) -> f64) -> Mat<f64> {
    let e = m.self_adjoint_eigen(faer::Side::Lower).unwrap();
    let (u, s) = (e.U(), e.S().column_vector());
    let n = m.nrows();
    Mat::from_fn(n, n, |i, j| {
        (0..n).map(|k| u[(i, k)] * f(s[k]) * u[(j, k)]).sum()
    })
}

/// Closed-form LQR for A = a·I, B invertible: with W = B R⁻¹ Bᵀ the CARE
/// 2aX − X W X + Q = 0 gives Y = W^½ X W^½ = aI + (a²I + W^½ Q W^½)^½. Returns (K, residual, ‖X‖).
fn lqr_scaled_identity(a: f64, b: &Mat<f64>, q: &Mat<f64>, r: &[f64]) -> (Mat<f64>, f64, f64) {
    let n = b.nrows();
    let rinv = Mat::from_fn(n, n, |i, j| if i == j { 1.0 / r[i] } else { 0.0 });
    let w = b * &rinv * b.transpose();
    let wh = sym_fn(&w, f64::sqrt);
    let whi = sym_fn(&w, |x| 1.0 / x.sqrt());
    let inner = &wh * q * &wh + Mat::from_fn(n, n, |i, j| if i == j { a * a } else { 0.0 });
    let y = sym_fn(&inner, f64::sqrt) + Mat::from_fn(n, n, |i, j| if i == j { a } else { 0.0 });
    let x = &whi * &y * &whi;
    let res = Mat::from_fn(n, n, |i, j| 2.0 * a * x[(i, j)]) - &x * &w * &x + q;
    let k = &rinv * b.transpose() * &x;
    (k, res.norm_l2(), x.norm_l2())
}

/// The LQR guarantee (Safonov & Athans 1977): with state feedback, diagonal R and no delay, each
/// loop-at-a-time channel has PM ≥ 60°, no upward gain limit and a downward factor ≤ 1/2.
#[test]
fn lqr_loop_at_a_time_guarantee_on_coupled_mimo_closed_form() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut checked = 0;
    for (trial, a) in [0.5, -0.3, 2.0].into_iter().enumerate() {
        let n = 3;
        let b = Mat::from_fn(n, n, |i, j| {
            f64::from(i == j) * 2.0 + rng.random_range(-0.8..0.8)
        });
        let g = Mat::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
        let q = &g * g.transpose() + Mat::from_fn(n, n, |i, j| 0.1 * f64::from(i == j));
        let r = [0.5, 2.0, 7.0];
        let (k, res, xn) = lqr_scaled_identity(a, &b, &q, &r);
        let amat = Mat::from_fn(n, n, |i, j| a * f64::from(i == j));
        let wn = (&b * b.transpose()).norm_l2() / 0.5;
        let rel = res / (q.norm_l2() + 2.0 * a.abs() * xn + wn * xn * xn);
        assert!(
            rel <= 64.0 * n as f64 * f64::EPSILON,
            "trial {trial}: CARE relative residual {rel:e}"
        );
        let poles = closed_loop_poles(&amat, &b, &k).unwrap();
        assert!(
            poles.is_stable(),
            "trial {trial}: A − BK not Hurwitz: {:?}",
            poles.poles
        );
        let chans = loop_at_a_time_margins(&amat, &b, &k, &MarginSettings::default()).unwrap();
        for ch in &chans {
            let m = &ch.margins;
            // No gain crossover means |L_i| < 1 throughout: an unbounded phase margin.
            for pc in &m.phase_crossings {
                // The guarantee is an inequality; allow only rounding (1e-9°) below 60°.
                assert!(
                    pc.value >= 60.0 - 1e-9,
                    "trial {trial} channel {}: PM {}° < 60°",
                    ch.channel,
                    pc.value
                );
                checked += 1;
            }
            assert!(
                m.gain_up.is_none(),
                "trial {trial} channel {}: upward GM {:?}",
                ch.channel,
                m.gain_up
            );
            if let Some(gd) = m.gain_down {
                assert!(
                    gd.value <= 0.5 + 1e-12,
                    "trial {trial} channel {}: downward GM {} > 1/2",
                    ch.channel,
                    gd.value
                );
            }
            assert!(ch.disk.alpha.unwrap() > 0.0 && ch.disk.closed_loop_stable);
        }
        // A simultaneous perturbation of all channels contains each single-channel one, so the
        // (lower-bound) multi-loop disk margin can never exceed any loop-at-a-time disk margin.
        let md = multiloop_disk_margin(&amat, &b, &k, &MarginSettings::default()).unwrap();
        let min_single = chans
            .iter()
            .map(|c| c.disk.alpha.unwrap())
            .fold(f64::INFINITY, f64::min);
        assert!(!md.exact);
        assert!(
            md.alpha.unwrap() <= min_single * (1.0 + 1e-9),
            "trial {trial}: multi-loop α {} > single-loop min {min_single}",
            md.alpha.unwrap()
        );
        // Kalman's inequality (I + L)* R (I + L) ⪰ R ⇒ σ_min(I + L) ≥ √(r_min / r_max).
        let rd = return_difference(&amat, &b, &k, &MarginSettings::default())
            .unwrap()
            .unwrap();
        let bound = (0.5f64 / 7.0).sqrt();
        assert!(
            rd.value >= bound * (1.0 - 1e-9),
            "trial {trial}: σ_min(I+L) = {} < {bound}",
            rd.value
        );
    }
    assert!(
        checked >= 3,
        "only {checked} gain crossovers checked: the test would be vacuous"
    );
}

/// Scalar LQR: ẋ = a x + b u, K = (a + √(a² + b² q / r)) / b. L = Kb/(s − a).
#[test]
fn scalar_lqr_margins_match_closed_form() {
    for (a, b, q, r) in [(1.0f64, 2.0f64, 3.0f64, 0.5f64), (-2.0, 0.5, 100.0, 1.0)] {
        let kb = a + (a * a + b * b * q / r).sqrt();
        let am = Mat::from_fn(1, 1, |_, _| a);
        let bm = Mat::from_fn(1, 1, |_, _| b);
        let km = Mat::from_fn(1, 1, |_, _| kb / b);
        let ch = &loop_at_a_time_margins(&am, &bm, &km, &MarginSettings::default()).unwrap()[0];
        let m = &ch.margins;
        // |Kb/(jω − a)| = 1 at ω_c = √(Kb² − a²); PM = 180° − arg(jω_c − a)... reduced.
        let wc = (kb * kb - a * a).sqrt();
        let pm = 180.0 - c64::new(-a, wc).arg().to_degrees();
        assert_close("ω_c", m.phase.unwrap().omega, wc, 64.0 * f64::EPSILON * wc);
        assert_close("PM", m.phase.unwrap().value, pm, 1e-10);
        assert!(pm >= 60.0);
        assert!(m.gain_up.is_none());
        if a > 0.0 {
            // L(0) = −Kb/a is real negative: the loop can lose gain down to a/(Kb).
            assert_close("GM down", m.gain_down.unwrap().value, a / kb, 1e-14);
            assert!(a / kb <= 0.5);
        } else {
            assert!(m.gain_down.is_none(), "{:?}", m.gain_down);
        }
    }
}

/// Double integrator, Q = diag(q1, q2), R = r: K = [√(q1/r), √(q2/r + 2√(q1/r))]. Closed-loop
/// poles are the roots of s² + k2 s + k1.
#[test]
fn double_integrator_lqr_poles_and_margins() {
    let (q1, q2, r) = (4.0f64, 1.0f64, 0.25f64);
    let k1 = (q1 / r).sqrt();
    let k2 = (q2 / r + 2.0 * k1).sqrt();
    let a = Mat::from_fn(2, 2, |i, j| f64::from((i, j) == (0, 1)));
    let b = Mat::from_fn(2, 1, |i, _| f64::from(i == 1));
    let k = Mat::from_fn(1, 2, |_, j| if j == 0 { k1 } else { k2 });
    let poles = closed_loop_poles(&a, &b, &k).unwrap();
    let disc = k2 * k2 - 4.0 * k1;
    let tol = 64.0 * f64::EPSILON * k1.max(k2);
    if disc < 0.0 {
        let want = c64::new(-k2 / 2.0, (-disc).sqrt() / 2.0);
        assert_close("Re λ", poles.poles[1].re, want.re, tol);
        assert_close("Im λ", poles.poles[1].im, want.im, tol);
        assert_close(
            "ζ",
            poles.min_damping.unwrap().0,
            k2 / (2.0 * k1.sqrt()),
            1e-14,
        );
    } else {
        let want = [(-k2 - disc.sqrt()) / 2.0, (-k2 + disc.sqrt()) / 2.0];
        for (p, w) in poles.poles.iter().zip(want) {
            assert_close("λ", p.re, w, tol);
        }
        assert_close("ζ", poles.min_damping.unwrap().0, 1.0, 1e-15);
    }
    assert_close(
        "spectral abscissa",
        poles.spectral_abscissa.unwrap(),
        poles.poles[1].re,
        0.0,
    );
    let ch = &loop_at_a_time_margins(&a, &b, &k, &MarginSettings::default()).unwrap()[0];
    assert!(ch.margins.phase.unwrap().value >= 60.0 - 1e-9);
    assert!(ch.margins.gain_up.is_none());
    let rd = return_difference(&a, &b, &k, &MarginSettings::default())
        .unwrap()
        .unwrap();
    assert!(
        rd.value >= 1.0 - 1e-12,
        "σ_min(I+L) = {} < 1 (scalar R)",
        rd.value
    );
}

#[test]
fn decoupled_loops_multiloop_disk_margin_is_the_worst_channel() {
    // Two independent second-order loops: μ of a diagonal matrix is its largest |entry|.
    let (z1, z2) = (0.3, 0.8);
    let mut a = Mat::<f64>::zeros(4, 4);
    a[(0, 1)] = 1.0;
    a[(1, 1)] = -2.0 * z1;
    a[(2, 3)] = 1.0;
    a[(3, 3)] = -2.0 * z2 * 2.0;
    let mut b = Mat::<f64>::zeros(4, 2);
    b[(1, 0)] = 1.0;
    b[(3, 1)] = 1.0;
    let mut k = Mat::<f64>::zeros(2, 4);
    k[(0, 0)] = 1.0;
    k[(1, 2)] = 4.0;
    let md = multiloop_disk_margin(&a, &b, &k, &MarginSettings::default()).unwrap();
    let want = 2.0 * z1 / (1.0 + z1 * z1).sqrt();
    assert_close("α", md.alpha.unwrap(), want, 1e-12);
}

#[test]
fn margin_inputs_are_validated() {
    let two_in = StateSpace::new(
        Mat::zeros(1, 1),
        Mat::zeros(1, 2),
        Mat::zeros(1, 1),
        Mat::zeros(1, 2),
    )
    .unwrap();
    assert!(matches!(
        siso_margins(&two_in, &MarginSettings::default()),
        Err(AnalysisError::Dimension { field: "L", .. })
    ));
    let a = Mat::<f64>::zeros(2, 2);
    let b = Mat::<f64>::zeros(2, 1);
    let k = Mat::<f64>::zeros(2, 2);
    assert!(matches!(
        loop_at_a_time_margins(&a, &b, &k, &MarginSettings::default()),
        Err(AnalysisError::Dimension { field: "K", .. })
    ));
    let mut kn = Mat::<f64>::zeros(1, 2);
    kn[(0, 1)] = f64::INFINITY;
    assert!(matches!(
        loop_at_a_time_margins(&a, &b, &kn, &MarginSettings::default()),
        Err(AnalysisError::NonFinite { field: "K", .. })
    ));
    // A zero loop has no crossings at all: every margin is None, nothing panics.
    let m =
        &loop_at_a_time_margins(&a, &b, &Mat::zeros(1, 2), &MarginSettings::default()).unwrap()[0];
    assert!(m.margins.phase.is_none() && m.margins.gain_up.is_none() && m.margins.delay.is_none());
}

/// Any finite input returns Ok or Err — never a panic — including empty, zero, huge and
/// badly scaled systems (seeded).
#[test]
fn no_panic_on_odd_inputs() {
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let s = MarginSettings {
        points_per_decade: 20,
        ..Default::default()
    };
    for trial in 0..40 {
        let n = trial % 5;
        let m = trial % 3;
        let scale = [0.0, 1.0, 1e-150, 1e150, 1e8][trial % 5];
        let mut r = |rows: usize, cols: usize| {
            Mat::from_fn(rows, cols, |_, _| scale * rng.random_range(-1.0..1.0))
        };
        let (a, b, k) = (r(n, n), r(n, m), r(m, n));
        let _ = loop_at_a_time_margins(&a, &b, &k, &s);
        let _ = multiloop_disk_margin(&a, &b, &k, &s);
        let _ = return_difference(&a, &b, &k, &s);
        let _ = closed_loop_poles(&a, &b, &k);
        let _ = skyhook::analysis::sampled_loop(&a, &b, &k, 0.01, 0.025);
        let _ = skyhook::analysis::with_input_delay_pade(&a, &b, &k, 0.01, 3);
        if m == 1 {
            let ss = StateSpace::new(a.clone(), b.clone(), k.clone(), Mat::zeros(1, 1)).unwrap();
            let _ = siso_margins(&ss, &s);
            let _ = skyhook::analysis::discrete_siso_margins(&ss, 0.01, &s);
        }
        if let Ok(fr) =
            skyhook::analysis::frequency_response(&a, &b, &k, &Mat::zeros(m, m), &[0.1, 1.0, 10.0])
        {
            for i in 0..m {
                for j in 0..m {
                    let _ = fr.phase_deg_unwrapped(i, j);
                }
            }
        }
    }
}
