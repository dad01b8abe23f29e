//! Physical limits of the pneumatic model.
use skyhook::metrics::peak;
use skyhook::physics::valve::ValveTiming;
use skyhook::sim::step_test::{step_response, StepTest};
use skyhook::sim::{load_case, simulate};

/// Chamber pressures stay between what a closed chamber reaches by piston motion alone from the
/// exhaust and supply pressures: P_e (V_o/(V_o + A s_max))^n ≤ P ≤ P_s (V_o/(V_o − A s_max))^n.
/// (Flow alone never drives a chamber outside [P_e, P_s]; motion compresses or expands it.)
#[test]
fn chamber_pressure_within_supply_and_exhaust_bounds() {
    for file in [
        "models/cases/active-baseline.json",
        "models/cases/active-modified.json",
    ] {
        let case = load_case(file).unwrap();
        let hw = case.plant.hardware.unwrap();
        let r = simulate(&case.plant, &case.settings).unwrap();
        let smax = peak(&r.trace.stroke);
        let lo = hw.p_exhaust * (hw.v0 / (hw.v0 + hw.area * smax)).powf(hw.n);
        let hi = hw.p_supply * (hw.v0 / (hw.v0 - hw.area * smax)).powf(hw.n);
        let (pmin, pmax) = r.pressure_range;
        // RK4 overshoot allowance: 1e-6 of the supply pressure
        let eps = 1e-6 * hw.p_supply;
        assert!(pmin >= lo - eps, "{file}: {pmin} Pa below {lo}");
        assert!(pmax <= hi + eps, "{file}: {pmax} Pa above {hi}");
        eprintln!(
            "{file}: pressure {pmin:.0}-{pmax:.0} Pa, bounds {lo:.0}-{hi:.0}, supply {:.0}",
            hw.p_supply
        );
    }
}

#[test]
fn closed_valves_and_no_motion_hold_pressure() {
    // a step test whose valve never opens (delay beyond the run)
    let mut st = StepTest::thesis(120.0, false);
    st.timing = ValveTiming {
        open_delay: 10.0,
        close_delay: 10.0,
    };
    let tr = step_response(&st);
    for (t, p) in &tr {
        assert!((p - 120.0).abs() < 1e-9, "pressure {p} psig at {t} s");
    }
}

#[test]
fn step_tests_reach_supply_and_exhaust() {
    for psig in [80.0, 100.0, 120.0] {
        let fill = step_response(&StepTest::thesis(psig, true));
        let exh = step_response(&StepTest::thesis(psig, false));
        // nothing before the 22 ms opening delay (Fig 3.4.1)
        for (t, p) in fill.iter().chain(exh.iter()).filter(|x| x.0 < 0.022 - 1e-9) {
            assert!(
                p.abs() < 1e-9 || (p - psig).abs() < 1e-9,
                "moved at {t}: {p}"
            );
        }
        let pf = fill.last().unwrap().1;
        let pe = exh.last().unwrap().1;
        // monotone approach, within 1 % of the end pressure after 0.5 s (90 % is reached in
        // ~0.11-0.2 s, the time scale of Figs 3.4.3-3.4.4)
        assert!(fill.windows(2).all(|w| w[1].1 >= w[0].1 - 1e-9));
        assert!(exh.windows(2).all(|w| w[1].1 <= w[0].1 + 1e-9));
        assert!((pf - psig).abs() < 0.01 * psig, "filling to {pf} of {psig}");
        assert!(pe.abs() < 0.01 * psig, "exhausting to {pe}");
        assert!(pf <= psig + 1e-9 && pe >= -1e-9);
    }
}
