//! Determinism: the same case (and seed) gives bit-identical figures; another seed does not.
use skyhook::metrics::summarize;
use skyhook::sim::{load_case, simulate, NineSineFamily};

#[test]
fn same_case_same_figures() {
    for file in [
        "models/cases/active-baseline.json",
        "models/cases/semi-active-1000.json",
    ] {
        let case = load_case(file).unwrap();
        let a = simulate(&case.plant, &case.settings).unwrap();
        let b = simulate(&case.plant, &case.settings).unwrap();
        let (sa, sb) = (
            summarize(&a, case.plant.hardware.as_ref()),
            summarize(&b, case.plant.hardware.as_ref()),
        );
        // determinism within one build is bit-identity (no threads, no clocks, seeded phases)
        assert_eq!(sa.rms_accel_g.to_bits(), sb.rms_accel_g.to_bits());
        assert_eq!(sa.rms_stroke_in.to_bits(), sb.rms_stroke_in.to_bits());
        assert_eq!(a.valve_log, b.valve_log);
    }
}

#[test]
fn seed_fixes_the_phases() {
    let f = |seed| {
        NineSineFamily {
            f0: 0.5,
            a0: 0.01,
            p: 1.0,
            seed,
        }
        .build()
    };
    assert_eq!(f(7).phase, f(7).phase);
    assert_ne!(f(7).phase, f(8).phase);
    assert!(f(7)
        .phase
        .iter()
        .all(|p| (0.0..std::f64::consts::TAU).contains(p)));
}
