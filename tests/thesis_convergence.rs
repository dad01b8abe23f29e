//! Step-size convergence: halving the RK4 step changes the rms figures by less than a stated
//! tolerance.
//!
//! - Linear cases (passive, ideal active): RK4's global error scales as h⁴; with
//!   ω_max ≈ 25 rad/s, (ω h)⁴ ≈ 4e-7 at the cases' 1 ms, and the error constant of RK4 is
//!   ~1/120, so 1e-6 relative between h and h/2 is a bound with margin.
//! - On-off pneumatic case: the switching instants are aligned to the controller samples and
//!   valve events, independent of h (tests/thesis_valve.rs), but the bang-bang decisions amplify
//!   O(h⁴) differences in the state into different switching sequences after a while (the
//!   closed loop is a relay system). The rms over the 20 s window is then a statistic of a
//!   different but equally valid trajectory; 1 % is the tolerance we state for it (the thesis
//!   quotes two to three digits).
//! - Semi-active case: the law switches on the state inside steps (first order in h near each
//!   switch, and the lock-up is detected at step ends); 1 % likewise.
use skyhook::metrics::summarize;
use skyhook::sim::{load_case, simulate};

fn figures(file: &str, step: f64) -> (f64, f64, Option<f64>) {
    let mut case = load_case(file).unwrap();
    case.settings.step = step;
    let r = simulate(&case.plant, &case.settings).unwrap();
    let s = summarize(&r, case.plant.hardware.as_ref());
    (s.rms_accel_g, s.rms_stroke_in, s.air_flow_scfm)
}

fn check(file: &str, tol: f64) {
    let h = load_case(file).unwrap().settings.step;
    let a = figures(file, h);
    let b = figures(file, h / 2.0);
    let rel = |x: f64, y: f64| (x - y).abs() / y.abs();
    eprintln!("{file}: h {a:?}, h/2 {b:?}");
    assert!(
        rel(a.0, b.0) < tol,
        "{file}: rms accel {} vs {} (tol {tol})",
        a.0,
        b.0
    );
    assert!(
        rel(a.1, b.1) < tol,
        "{file}: rms stroke {} vs {} (tol {tol})",
        a.1,
        b.1
    );
    if let (Some(x), Some(y)) = (a.2, b.2) {
        // air flow: integrated supply mass; same statistical argument, 2 % (a sum of positive
        // pulses is more sensitive to the switching sequence than the rms)
        assert!(rel(x, y) < 2.0 * tol, "{file}: air flow {x} vs {y} scfm");
    }
}

#[test]
fn passive_converges() {
    check("models/cases/passive.json", 1e-6);
}

#[test]
fn ideal_active_converges() {
    check("models/cases/ideal-active.json", 1e-6);
}

#[test]
fn pneumatic_active_converges() {
    check("models/cases/active-baseline.json", 0.01);
}

#[test]
fn semi_active_converges() {
    check("models/cases/semi-active-1000.json", 0.01);
}

#[test]
fn semi_active_lock_up_converges() {
    check("models/cases/semi-active-1000-lockup.json", 0.01);
}
