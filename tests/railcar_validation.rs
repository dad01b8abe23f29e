//! Issue 6: the paper's bench-test claims on the nonlinear 7-DOF plant with the sampled LQR
//! (Sasaki et al. 1994, Bench Test section, Figs 7–13), and determinism. The default settings:
//! PWM valve sets, the paper's sensors with the nominal (seeded) noise; the other measurement
//! options are in tests/railcar_sensors.rs.
use skyhook::sim::validation::{cut_off_experiment, test_plant_sweep, ValidationSettings};

fn synth(m: &str) -> skyhook::synth::Synthesis {
    let spec = skyhook::model::spec::load_spec(format!("models/{m}.spec.json")).unwrap();
    skyhook::synth::synthesize(&spec).unwrap()
}

/// Fig 7 (pneumatic, vertical excitation 1.0 Hz, 5 mm): "The vibration of carbody is increased
/// about 3 times after cutting off the control." Ours: 3.04× with the PWM valve sets and the paper's sensors (README). The band 2–5 reads "about
/// 3" loosely because the paper's vehicle parameters and weights are unknown; it is not tuned.
#[test]
fn pneumatic_cut_off_grows_vibration_about_threefold() {
    let s = synth("sasaki-pneumatic");
    let (_, before, after) =
        cut_off_experiment(&s, 1.0, 5e-3, 30.0, 60.0, &ValidationSettings::default()).unwrap();
    let r = after / before;
    eprintln!("pneumatic cut-off: {before:.4e} → {after:.4e} m, ratio {r:.3}");
    assert!((2.0..5.0).contains(&r), "ratio {r}");
}

/// Fig 8 (hydraulic, vertical excitation 1.2 Hz, 4 mm): "the effect of reducing about 50% of
/// carbody vibration is recognized" (with control parameters the authors could not optimise).
/// Ours is a stronger reduction (the ratio is printed; README); asserted: at least the paper's 50 %.
#[test]
fn hydraulic_reduces_vertical_vibration_at_least_by_half() {
    let s = synth("sasaki-hydraulic");
    let (_, before, after) =
        cut_off_experiment(&s, 1.2, 4e-3, 30.0, 60.0, &ValidationSettings::default()).unwrap();
    let red = 1.0 - before / after;
    eprintln!(
        "hydraulic: controlled {before:.4e} m, uncontrolled {after:.4e} m, reduction {:.1} %",
        100.0 * red
    );
    assert!(red >= 0.5, "reduction {red}");
}

/// Figs 9–13 on the virtual test plant (nonlinear plant, sampled gain, 5 mm / 6.7 mrad
/// excitation): the three target modes are reduced to about 1/2 or less at resonance and the
/// cross responses are reduced too, with the PWM valve sets and their delays and the paper's
/// sensors. The measured values are printed (README: 0.57, 0.44, 0.13, 0.23, 0.17 on validate's
/// 30-point grid; 0.57 for Fig 9 here too, close to the bound: the paper's integrator costs
/// vertical reduction, README "Measurements"). The bounds (0.6 for the target modes, 1 for the cross responses) are
/// the paper's claims read as "about 1/2 or better" and "reduced".
#[test]
fn pneumatic_test_plant_reduces_every_response() {
    let s = synth("sasaki-pneumatic");
    let omegas: Vec<f64> = (0..12).map(|i| 2.0 * 5f64.powf(i as f64 / 11.0)).collect();
    let pts = test_plant_sweep(&s, &omegas, &ValidationSettings::default()).unwrap();
    for fig in [9u32, 10, 11, 12, 13] {
        let f: Vec<_> = pts.iter().filter(|p| p.figure == fig).collect();
        let pk = |g: &dyn Fn(&&skyhook::sim::validation::SweepPoint) -> f64| {
            f.iter().map(g).fold(0.0, f64::max)
        };
        let r = pk(&|p| p.nonlinear_controlled) / pk(&|p| p.nonlinear_passive);
        eprintln!("Fig {fig}: nonlinear peak reduction {r:.3}");
        let bound = if fig <= 11 { 0.6 } else { 1.0 };
        assert!(
            r < bound,
            "Fig {fig}: controlled/passive peak {r} (bound {bound})"
        );
    }
}

#[test]
fn same_inputs_same_figures() {
    let s = synth("sasaki-pneumatic");
    let om = [3.0, 7.0];
    let a = test_plant_sweep(&s, &om, &ValidationSettings::default()).unwrap();
    let b = test_plant_sweep(&s, &om, &ValidationSettings::default()).unwrap();
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(
            x.nonlinear_controlled.to_bits(),
            y.nonlinear_controlled.to_bits()
        );
        assert_eq!(x.nonlinear_passive.to_bits(), y.nonlinear_passive.to_bits());
    }
}
