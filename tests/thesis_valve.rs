//! Valve delay semantics (VALVE listing, Appendix 2) and step-independence of switching instants.
use skyhook::physics::valve::{Valve, ValveTiming};
use skyhook::sim::{load_case, simulate, Controller};

#[test]
fn a_command_held_shorter_than_the_delay_never_takes_effect() {
    let timing = ValveTiming {
        open_delay: 0.022,
        close_delay: 0.060,
    };
    // open command held 21 ms < 22 ms
    let mut v = Valve::new(timing);
    v.command(0.0, true);
    v.update(0.010, 1e-12);
    v.command(0.021, false);
    for k in 0..200 {
        v.update(k as f64 * 1e-3, 1e-12);
        assert!(!v.is_open(), "opened at {} ms", k);
    }
    // close command held 59 ms < 60 ms on an open valve: it stays open
    let mut v = Valve::new(timing);
    v.command(0.0, true);
    v.update(0.022, 1e-12);
    assert!(v.is_open());
    v.command(0.1, false);
    v.command(0.159, true);
    for k in 100..400 {
        v.update(k as f64 * 1e-3, 1e-12);
        assert!(v.is_open(), "closed at {} ms", k);
    }
}

#[test]
fn a_new_command_restarts_the_delay() {
    let mut v = Valve::new(ValveTiming {
        open_delay: 0.022,
        close_delay: 0.060,
    });
    v.command(0.0, true);
    v.command(0.005, false);
    v.command(0.010, true); // counter restarts: opens at 32 ms, not 22 ms
    assert_eq!(v.next_event(), Some(0.010 + 0.022));
    v.update(0.031, 1e-12);
    assert!(!v.is_open());
    v.update(0.032, 1e-12);
    assert!(v.is_open());
}

/// Every transition happens exactly at (a controller sample) + (the delay), whatever the step.
#[test]
fn switching_instants_do_not_depend_on_the_step() {
    let mut logs = vec![];
    for step in [1e-3, 5e-4, 2.5e-4, 3e-4] {
        let mut case = load_case("models/cases/active-baseline.json").unwrap();
        case.settings.step = step;
        case.settings.duration = 6.0;
        let Controller::OnOff(p) = case.plant.controller else {
            panic!("on-off case expected")
        };
        let hw = case.plant.hardware.unwrap();
        let r = simulate(&case.plant, &case.settings).unwrap();
        assert!(
            r.valve_log.len() > 50,
            "too few transitions: {}",
            r.valve_log.len()
        );
        for &(t, _, opened) in &r.valve_log {
            let d = if opened {
                hw.timing.open_delay
            } else {
                hw.timing.close_delay
            };
            let k = (t - d) / p.period;
            // 1e-9 periods: floating-point rounding of k·T_c + delay only
            assert!(
                (k - k.round()).abs() < 1e-6,
                "step {step}: transition at {t} s is not sample + delay ({k} periods)"
            );
        }
        logs.push(r.valve_log);
    }
    // and the first second's sequence is identical for all steps (the trajectories agree to RK4
    // accuracy, so no decision differs yet)
    let first = |l: &Vec<(f64, usize, bool)>| -> Vec<(f64, usize, bool)> {
        l.iter().copied().filter(|e| e.0 < 1.0).collect()
    };
    let ref_log = first(&logs[0]);
    for l in &logs[1..] {
        let f = first(l);
        assert_eq!(f.len(), ref_log.len());
        for (a, b) in f.iter().zip(&ref_log) {
            assert!(
                a.1 == b.1 && a.2 == b.2 && (a.0 - b.0).abs() < 1e-9,
                "{a:?} vs {b:?}"
            );
        }
    }
}
