//! The stored disturbance file is what `fit-disturbance` produces, and it meets its targets.
use skyhook::sim::case::load_disturbance;
use skyhook::sim::fit::*;
use skyhook::sim::load_case;

#[test]
fn stored_disturbance_is_reproduced_by_the_fit() {
    let (fam, file) =
        load_disturbance(std::path::Path::new("models/cases/thesis-disturbance.json")).unwrap();
    let passive = load_case("models/cases/passive.json").unwrap();
    let mut settings = passive.settings;
    settings.step = 5e-4; // the fit's own step
    let fit =
        fit_disturbance(&passive.plant.body, fam.f0, file.fit.seeds_tried, &settings).unwrap();
    assert_eq!(fit.family.seed, fam.seed);
    // the JSON stores 17 significant digits; the fit is deterministic
    assert!(
        (fit.family.a0 - fam.a0).abs() <= 1e-12 * fam.a0,
        "a0 {} vs {}",
        fit.family.a0,
        fam.a0
    );
    assert!(
        (fit.family.p - fam.p).abs() <= 1e-12 * fam.p.abs().max(1.0),
        "p {} vs {}",
        fit.family.p,
        fam.p
    );
    // targets (Table 4.1 passive row): secant iterations stop at 1e-7 g
    assert!((fit.simulated.rms_accel_g - TARGET_RMS_ACCEL_G).abs() < 1e-6);
    assert!((fit.simulated.rms_stroke_in - TARGET_RMS_STROKE_IN).abs() < 1e-9);
    assert!((file.fit.simulated_peak_stroke_in - fit.simulated.peak_stroke_in).abs() < 1e-9);
}
