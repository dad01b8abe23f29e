//! Issue 4: the test-plant responses to a static track offset. Physics that must hold: the passive
//! vehicle follows a static offset (ratio 1 on the direct Figs 9–11), and the controlled static
//! response equals the passive one exactly when the gain does not see the static shift (K v = 0),
//! which the shipped full-state designs do not satisfy (they push against the offset).
use faer::linalg::solvers::Solve;
use faer::Mat;
use skyhook::analysis::frequency_response;
use skyhook::analysis::vehicle::{excitation_model, static_ratios, FIGURES, PASSIVE_STATIC_OMEGA};

fn design(m: &str) -> (skyhook::linear::StateSpace, Mat<f64>) {
    let spec = skyhook::model::spec::load_spec(format!("models/{m}.spec.json")).unwrap();
    let s = skyhook::synth::synthesize(&spec).unwrap();
    (s.problem.ss.clone(), s.care.k.clone())
}

/// The static shifts v_j: the passive state response to a unit static offset of each test-plant
/// channel (vertical, lateral, rolling), n × 3, at PASSIVE_STATIC_OMEGA.
fn static_shifts(ss: &skyhook::linear::StateSpace) -> Mat<f64> {
    let n = ss.a.nrows();
    let eye = Mat::<f64>::identity(n, n);
    let (be, c, d) = excitation_model(ss, &ss.a, &eye);
    let g = frequency_response(&ss.a, &be, &c, &d, &[PASSIVE_STATIC_OMEGA]).unwrap();
    Mat::from_fn(n, 3, |i, j| g.value(0, i, j).re)
}

#[test]
fn passive_vehicle_follows_a_static_offset() {
    for m in ["sasaki-pneumatic", "sasaki-hydraulic"] {
        let (ss, k) = design(m);
        let r = static_ratios(&ss, &k).unwrap();
        // Figs 9-11 are the direct responses; the limit is 1 to O((ω/ω₁)²) ≈ 1e-8.
        for (&(fig, o, i, _), &(p, _)) in FIGURES.iter().zip(&r) {
            if o == i {
                assert!((p - 1.0).abs() < 1e-6, "{m} Fig {fig}: passive static {p}");
            }
        }
    }
}

#[test]
fn controlled_static_response_is_passive_iff_gain_ignores_the_shift() {
    for m in ["sasaki-pneumatic", "sasaki-hydraulic"] {
        let (ss, k) = design(m);
        let v = static_shifts(&ss);
        // The shipped full-state gain sees the shift: its static vertical ratio is not 1. The
        // bound 0.1 is far above the solve's error (≤ 1e-6, below) and far below the measured
        // departures (1.14 pneumatic, 0.90 hydraulic): it tells "sees the shift" from rounding.
        let r = static_ratios(&ss, &k).unwrap();
        assert!((r[0].1 - 1.0).abs() > 0.1, "{m}: Fig 9 static {}", r[0].1);
        // Project the shift out of the gain: K' = K (I − V (VᵀV)⁻¹ Vᵀ), so K' v = 0. Then the
        // static state is x = v exactly (A v + B_e(0) = 0 and K' v = 0), whatever K' does to
        // stability, and every figure's static ratio equals the passive one.
        let vtv = v.transpose() * &v;
        let n = ss.a.nrows();
        let vt_solved = vtv.partial_piv_lu().solve(v.transpose().to_owned());
        let proj = Mat::<f64>::identity(n, n) - &v * vt_solved;
        let kp = &k * &proj;
        let rp = static_ratios(&ss, &kp).unwrap();
        for (&(fig, _, _, _), &(p, c)) in FIGURES.iter().zip(&rp) {
            // Both are O(1) static ratios of a well-conditioned solve; the passive one carries
            // the O((ω/ω₁)²) ≈ 1e-8 offset of its evaluation frequency.
            assert!(
                (p - c).abs() < 1e-6,
                "{m} Fig {fig}: passive {p} vs projected {c}"
            );
        }
    }
}
