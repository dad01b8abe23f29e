//! Tests of the PWM solenoid valve set (Sasaki Fig 4) and the hydraulic flow-rate valve.
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use skyhook::model::load_vehicle;
use skyhook::physics::flow_valve::FlowValve;
use skyhook::physics::pwm_valve::{PwmError, PwmValveParams, PwmValveSet};

fn params(t_on: f64, t_off: f64) -> PwmValveParams {
    PwmValveParams {
        valves: 3,
        valve_area: 3.87e-5,
        pwm_period: 0.05,
        opening_delay: t_on,
        closing_delay: t_off,
    }
}

fn sasaki_params() -> PwmValveParams {
    let v = load_vehicle("models/sasaki-pneumatic.json").unwrap();
    let pn = v
        .desc
        .actuators
        .iter()
        .find_map(|a| a.pneumatic.as_ref())
        .expect("pneumatic actuator in models/sasaki-pneumatic.json");
    PwmValveParams::from_file(pn)
}

/// Exact integral of the (piecewise-constant) open area over [a, b], stepping event to event.
fn area_integral(set: &PwmValveSet, a: f64, b: f64) -> f64 {
    let mut t = a;
    let mut sum = 0.0;
    while t < b {
        let e = set.next_event_after(t).map_or(b, |e| e.min(b));
        sum += set.open_area(t) * (e - t);
        t = e;
    }
    sum
}

/// Run a command sequence, one command per control period; returns per-period area integrals.
fn run(set: &mut PwmValveSet, w: &[f64]) -> Vec<f64> {
    let tc = set.params().control_period();
    let mut out = Vec::with_capacity(w.len());
    for (k, &wk) in w.iter().enumerate() {
        let t = k as f64 * tc;
        set.command(t, wk).unwrap();
        out.push(area_integral(set, t, (k + 1) as f64 * tc));
    }
    out
}

// Rounding of a handful of products and sums of O(T_c) times: a few ε relative; 1e-12 is
// ~4500 ε, generous yet 10 orders below any modelling error.
const ROUND: f64 = 1e-12;

#[test]
fn zero_delay_mean_area_equals_duty_every_control_period() {
    let p = params(0.0, 0.0);
    let mut set = PwmValveSet::new(p).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut w: Vec<f64> = (0..300).map(|_| rng.random::<f64>()).collect();
    // Exact boundaries of the quantisation.
    w.extend([
        0.0,
        1.0,
        1.0 / 3.0,
        2.0 / 3.0,
        0.5,
        0.999_999,
        1e-6,
        1.0,
        0.0,
    ]);
    let tc = p.control_period();
    let ints = run(&mut set, &w);
    for (k, (&wk, &int)) in w.iter().zip(&ints).enumerate() {
        let mean = int / tc;
        let expected = wk * p.full_area();
        assert!(
            (mean - expected).abs() <= ROUND * p.full_area(),
            "period {k}: w {wk}: mean area {mean:e} vs {expected:e}"
        );
    }
}

#[test]
fn constant_command_mean_area_matches_closed_form_with_delays() {
    // Sasaki model file (t_on 20 ms > t_off 12 ms: δ = −0.16) and the reverse case.
    let sasaki = sasaki_params();
    assert!((sasaki.opening_delay - 0.020).abs() < 1e-15);
    for p in [sasaki, params(0.005, 0.015), params(0.0, 0.0)] {
        let n_periods = 40; // PWM periods
        let per = p.valves; // control periods per PWM period
        let ws = [
            0.05,
            0.1,
            0.15,
            0.16,
            0.2,
            0.3,
            1.0 / 3.0,
            0.5,
            0.7,
            0.8,
            0.85,
            0.95,
            0.99,
        ];
        for &w in &ws {
            let mut set = PwmValveSet::new(p).unwrap();
            let ints = run(&mut set, &vec![w; n_periods * per]);
            // Steady state: skip 10 PWM periods (> any delay), average over 30 whole periods.
            let skip = 10 * per;
            let mean = ints[skip..].iter().sum::<f64>()
                / ((ints.len() - skip) as f64 * p.control_period());
            let expected = p.mean_area(w);
            assert!(
                (mean - expected).abs() <= 1e-9 * p.full_area(),
                "t_on {} t_off {} w {w}: mean {mean:e} vs closed form {expected:e}",
                p.opening_delay,
                p.closing_delay
            );
        }
    }
    // The shift itself, spelled out for the Sasaki file: δ = (12 − 20)/50 = −0.16.
    let full = sasaki.full_area();
    assert!((sasaki.mean_area(0.5) / full - 0.34).abs() < 1e-12);
    assert!(sasaki.mean_area(0.15) == 0.0);
    let rev = params(0.005, 0.015);
    assert!((rev.mean_area(0.5) / rev.full_area() - 0.7).abs() < 1e-12);
    assert!((rev.mean_area(0.85) / rev.full_area() - 1.0).abs() < 1e-12);
}

#[test]
fn switching_instants_lie_on_the_control_grid_plus_delays() {
    let p = params(0.007, 0.003);
    let tc = p.control_period();
    let mut set = PwmValveSet::new(p).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut grid = Vec::new(); // electrical edge candidates t_k and t_k + r_k T_c
    let mut events = Vec::new();
    for k in 0..200 {
        let t = k as f64 * tc;
        let w: f64 = rng.random();
        let wn = w * 3.0;
        set.command(t, w).unwrap();
        grid.push(t);
        grid.push(t + (wn - wn.floor()) * tc);
        let mut s = t;
        while let Some(e) = set.next_event_after(s) {
            if e >= t + tc {
                break;
            }
            events.push(e);
            s = e;
        }
    }
    assert!(events.len() > 100, "only {} events", events.len());
    for &e in &events {
        let ok = grid.iter().any(|&g| {
            (e - p.opening_delay - g).abs() < 1e-12 || (e - p.closing_delay - g).abs() < 1e-12
        });
        assert!(
            ok,
            "switching instant {e} is not a grid instant plus a delay"
        );
    }
    // Piecewise constant between events: sample midpoints agree with the left end.
    let mut set2 = PwmValveSet::new(p).unwrap();
    set2.command(0.0, 0.77).unwrap();
    let mut s = 0.0;
    while let Some(e) = set2.next_event_after(s) {
        let mid = 0.5 * (s + e);
        assert!(
            set2.open_area(mid) == set2.open_area(s),
            "area not constant on [{s}, {e})"
        );
        s = e;
    }
}

#[test]
fn cyclic_sequence_below_one_third_pulses_only_the_valve_in_turn() {
    let p = params(0.0, 0.0);
    let tc = p.control_period();
    let w = 0.2; // < 1/3: m = 0, r = 0.6: valve in turn open for 0.6 T_c = w T_pwm
    let mut set = PwmValveSet::new(p).unwrap();
    for k in 0..12 {
        let t = k as f64 * tc;
        assert_eq!(set.valve_in_turn(), k % 3);
        set.command(t, w).unwrap();
        for j in 0..50 {
            let s = t + (j as f64 + 0.5) / 50.0 * tc;
            for v in 0..3 {
                let expect = v == k % 3 && s < t + w * p.pwm_period;
                assert_eq!(set.valve_open(v, s), expect, "period {k}, valve {v}, t {s}");
            }
        }
    }
}

#[test]
fn above_one_third_the_valve_in_turn_is_open_the_whole_control_period() {
    let p = params(0.0, 0.0);
    let tc = p.control_period();
    for (w, in_turn_full) in [(0.5, true), (0.34, true), (1.0 / 3.0, true), (0.33, false)] {
        let mut set = PwmValveSet::new(p).unwrap();
        for k in 0..9 {
            let t = k as f64 * tc;
            set.command(t, w).unwrap();
            let full = (0..100).all(|j| set.valve_open(k % 3, t + j as f64 / 100.0 * tc));
            assert_eq!(full, in_turn_full, "w {w}, period {k}");
        }
    }
    // Constant w: each valve is a PWM of duty w and period T_pwm, offset by T_c (staggered).
    let w = 0.5;
    let mut set = PwmValveSet::new(p).unwrap();
    let n = 30;
    let mut opens = vec![Vec::new(); 3];
    for k in 0..n {
        let t = k as f64 * tc;
        set.command(t, w).unwrap();
        for j in 0..60 {
            let s = t + (j as f64 + 0.5) / 60.0 * tc;
            for (v, o) in opens.iter_mut().enumerate() {
                o.push((s, set.valve_open(v, s)));
            }
        }
    }
    for (v, o) in opens.iter().enumerate() {
        for &(s, open) in o {
            let phase = (s - v as f64 * tc).rem_euclid(p.pwm_period);
            // From the very first period the pattern is the steady one: at t = 0 the
            // fractional valve (age m) already delivers the tail of its "previous" pulse.
            let expect = phase < w * p.pwm_period;
            assert_eq!(open, expect, "valve {v} at t {s}");
        }
    }
}

#[test]
fn reversal_before_the_delay_cancels_the_transition() {
    // Pulse of w T_pwm = 5 ms against t_on − t_off = 20 ms: the valve never opens.
    let p = params(0.020, 0.0);
    let tc = p.control_period();
    let mut set = PwmValveSet::new(p).unwrap();
    set.command(0.0, 0.1).unwrap();
    assert_eq!(set.next_event_after(0.0), None);
    set.command(tc, 0.0).unwrap();
    assert!(area_integral(&set, 0.0, 3.0 * tc) == 0.0);
    // Pulse longer than t_on − t_off: opens at 20 ms, closes at 30 ms + t_off.
    let p = params(0.020, 0.004);
    let mut set = PwmValveSet::new(p).unwrap();
    set.command(0.0, 0.6).unwrap(); // 30 ms pulse on valve 0: m = 1, r = 0.8
    let e1 = set.next_event_after(0.0).unwrap();
    assert!((e1 - 0.020).abs() < 1e-15, "opening at {e1}");
    // A gap shorter than t_off − t_on keeps the valve open.
    let p = params(0.0, 0.020);
    let mut set = PwmValveSet::new(p).unwrap();
    let ints = run(&mut set, &[0.9; 30]);
    let tail: f64 = ints[6..].iter().sum::<f64>() / (24.0 * p.control_period());
    assert!((tail - p.full_area()).abs() < 1e-12 * p.full_area());
}

#[test]
fn same_commands_give_identical_switching() {
    let p = sasaki_params();
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let w: Vec<f64> = (0..500).map(|_| rng.random()).collect();
    let trace = |w: &[f64]| {
        let mut set = PwmValveSet::new(p).unwrap();
        let tc = p.control_period();
        let mut ev = Vec::new();
        for (k, &wk) in w.iter().enumerate() {
            let t = k as f64 * tc;
            set.command(t, wk).unwrap();
            let mut s = t;
            while let Some(e) = set.next_event_after(s) {
                if e >= t + tc {
                    break;
                }
                ev.push((e.to_bits(), set.open_count(e)));
                s = e;
            }
        }
        ev
    };
    let a = trace(&w);
    assert!(!a.is_empty());
    assert_eq!(a, trace(&w));
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let mut p = params(0.0, 0.0);
    p.valves = 0;
    assert!(PwmValveSet::new(p).is_err());
    let mut p = params(0.0, 0.0);
    p.pwm_period = f64::NAN;
    assert!(PwmValveSet::new(p).is_err());
    let mut p = params(0.0, 0.0);
    p.opening_delay = -1.0;
    assert!(PwmValveSet::new(p).is_err());
    let p = params(0.0, 0.0);
    let mut set = PwmValveSet::new(p).unwrap();
    assert!(matches!(
        set.command(0.0, f64::NAN),
        Err(PwmError::NonFinite { .. })
    ));
    set.command(0.0, 2.0).unwrap(); // clamped to 1
    assert!((set.open_area(0.001) - p.full_area()).abs() < 1e-18);
    assert!(matches!(
        set.command(0.5 * p.control_period(), 0.5),
        Err(PwmError::TooEarly { .. })
    ));
    set.command(p.control_period(), -3.0).unwrap(); // clamped to 0
    assert!(set.open_area(p.control_period()) == 0.0);
    assert!(!set.valve_open(99, 0.0));
    let _ = set.open_area(f64::NAN);
}

// ---------------------------------------------------------------- flow-rate valve

fn hydraulic_valve() -> FlowValve {
    let v = load_vehicle("models/sasaki-hydraulic.json").unwrap();
    let h = v
        .desc
        .actuators
        .iter()
        .find_map(|a| a.hydraulic.as_ref())
        .expect("hydraulic actuator in models/sasaki-hydraulic.json");
    FlowValve::from_file(h).unwrap()
}

fn rk4(f: impl Fn(f64, f64) -> f64, q0: f64, h: f64, n: usize) -> Vec<f64> {
    let mut q = q0;
    let mut out = vec![q];
    for i in 0..n {
        let t = i as f64 * h;
        let k1 = f(t, q);
        let k2 = f(t + 0.5 * h, q + 0.5 * h * k1);
        let k3 = f(t + 0.5 * h, q + 0.5 * h * k2);
        let k4 = f(t + h, q + h * k3);
        q += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        out.push(q);
    }
    out
}

#[test]
fn step_response_has_the_time_constant_of_the_bandwidth() {
    let v = hydraulic_valve();
    let tau = v.time_constant();
    assert!((tau - 1.0 / (2.0 * std::f64::consts::PI * 10.0)).abs() < 1e-15);
    let q_step = 0.5 * v.flow_limit();
    let h = tau / 1000.0;
    let traj = rk4(|_, q| v.rhs(q, q_step), 0.0, h, 5000);
    // RK4 global error for q̇ = −q/τ over t ≤ 5τ: n·(h/τ)⁵/120 per unit ≈ 4e-17 — rounding
    // dominates; 1e-12 relative.
    for (i, &q) in traj.iter().enumerate() {
        let exact = v.advance(0.0, q_step, i as f64 * h);
        assert!(
            (q - exact).abs() <= 1e-12 * q_step,
            "step {i}: {q} vs {exact}"
        );
    }
    // 63.2 % crossing by linear interpolation: error ≤ h (interpolation inside one step).
    let target = q_step * (1.0 - (-1.0f64).exp());
    let i = traj.iter().position(|&q| q >= target).unwrap();
    let t_cross = (i - 1) as f64 * h + h * (target - traj[i - 1]) / (traj[i] - traj[i - 1]);
    assert!(
        (t_cross - tau).abs() <= h,
        "crossing {t_cross} vs tau {tau}"
    );
}

#[test]
fn delivered_flow_saturates_at_the_flow_limit() {
    let v = hydraulic_valve();
    let qm = v.flow_limit();
    let tau = v.time_constant();
    for sign in [1.0, -1.0] {
        let traj = rk4(|_, q| v.rhs(q, sign * 5.0 * qm), 0.0, tau / 200.0, 200 * 20);
        assert!(traj.iter().all(|q| q.abs() <= qm * (1.0 + 1e-12)));
        let end = *traj.last().unwrap();
        // After 20 τ the gap to the limit is qm e^{-20} (≈ 2e-9 qm).
        assert!((end - sign * qm).abs() <= qm * 2.0 * (-20.0f64).exp());
        assert!((v.advance(0.0, sign * 5.0 * qm, 1e3) - sign * qm).abs() < 1e-15 * qm);
    }
    assert!(v.rhs(0.0, f64::NAN) == 0.0);
}

#[test]
fn rate_limit_ramps_then_lags() {
    let base = hydraulic_valve();
    let qm = base.flow_limit();
    let r = 2.0 * qm; // m³/s²: full flow in 0.5 s, far slower than the 16 ms lag
    let v = FlowValve::new(10.0, qm, Some(r)).unwrap();
    assert!((v.rhs(0.0, qm) - r).abs() < 1e-15 * r);
    assert!((v.rhs(0.0, -qm) + r).abs() < 1e-15 * r);
    // advance() against RK4 of rhs: rhs has one kink (derivative jump ω_b r in q̈); a step
    // straddling it errs by ≤ ω_b r h²/2, smooth steps by O(h⁵).
    let h = 1e-4;
    let n = 10_000;
    let traj = rk4(|_, q| v.rhs(q, qm), 0.0, h, n);
    let tol = v.omega_b() * r * h * h / 2.0 + 1e-12 * qm;
    for i in (0..=n).step_by(97) {
        let exact = v.advance(0.0, qm, i as f64 * h);
        assert!(
            (traj[i] - exact).abs() <= tol,
            "t {}: {} vs {}",
            i as f64 * h,
            traj[i],
            exact
        );
    }
    // During the ramp, q = r t exactly.
    assert!((v.advance(0.0, qm, 0.1) - 0.1 * r).abs() < 1e-15 * qm);
}

#[test]
fn small_signal_transfer_function_is_first_order() {
    let v = hydraulic_valve();
    let wb = v.omega_b();
    let amp = 0.01 * v.flow_limit();
    for ratio in [0.3, 1.0, 3.0] {
        let w = ratio * wb;
        let period = 2.0 * std::f64::consts::PI / w;
        let per_cycle = 2000;
        let h = period / per_cycle as f64;
        // Transient e^{-t/τ}: after 30 τ it is e^{-30} ≈ 1e-13 of the step.
        let settle_cycles = ((30.0 / wb) / period).ceil() as usize;
        let cycles = settle_cycles + 10;
        let traj = rk4(
            |t, q| v.rhs(q, amp * (w * t).sin()),
            0.0,
            h,
            cycles * per_cycle,
        );
        // Project the last 10 cycles on sin and cos (exact for a sinusoid sampled uniformly
        // over whole cycles).
        let (mut s, mut c) = (0.0, 0.0);
        let i0 = settle_cycles * per_cycle;
        let m = 10 * per_cycle;
        for (i, q) in traj.iter().enumerate().skip(i0).take(m) {
            let t = i as f64 * h;
            s += q * (w * t).sin();
            c += q * (w * t).cos();
        }
        let (re, im) = (2.0 * s / m as f64 / amp, 2.0 * c / m as f64 / amp);
        let (hre, him) = v.frequency_response(w);
        // q = A(Re H sin + Im H cos). RK4 local error ≤ (ωh)⁵/120 ≈ 3e-15 (ωh ≤ 3.1e-3), summed
        // over the lag's memory 1/(ω_b h) ≤ 1e3 steps: ≈ 3e-12 of A; 1e-9 leaves margin.
        let tol = 1e-9;
        assert!(
            (re - hre).abs() < tol && (im - him).abs() < tol,
            "ω/ω_b {ratio}: measured ({re}, {im}) vs 1/(1+jω/ω_b) ({hre}, {him})"
        );
    }
    // The linear row equals the Jacobian of rhs inside the limits (rhs is affine there).
    let lin = v.linear();
    let (q0, u0, d) = (1e-5, 2e-5, 1e-7);
    let a_fd = (v.rhs(q0 + d, u0) - v.rhs(q0 - d, u0)) / (2.0 * d);
    let b_fd = (v.rhs(q0, u0 + d) - v.rhs(q0, u0 - d)) / (2.0 * d);
    assert!((a_fd - lin.a).abs() < 1e-6 * wb && (b_fd - lin.b).abs() < 1e-6 * wb);
}

#[test]
fn flow_valve_rejects_bad_parameters() {
    assert!(FlowValve::new(0.0, 1.0, None).is_err());
    assert!(FlowValve::new(10.0, f64::INFINITY, None).is_err());
    assert!(FlowValve::new(10.0, 1.0, Some(-1.0)).is_err());
    let v = FlowValve::new(10.0, 1.0, None).unwrap();
    assert!(v.advance(0.3, 1.0, f64::NAN) == 0.3);
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
    /// The closed-form steady mean holds for any delays (even longer than T_pwm) and duty.
    #[test]
    fn closed_form_mean_holds_for_any_delays(
        t_on in 0.0f64..0.06, t_off in 0.0f64..0.06, w in 0.0f64..1.0
    ) {
        let p = params(t_on, t_off);
        let mut set = PwmValveSet::new(p).unwrap();
        let per = p.valves;
        let ints = run(&mut set, &vec![w; 30 * per]);
        let skip = 10 * per; // 0.5 s > any delay here
        let mean = ints[skip..].iter().sum::<f64>()
            / ((ints.len() - skip) as f64 * p.control_period());
        let expected = p.mean_area(w);
        proptest::prop_assert!(
            (mean - expected).abs() <= 1e-9 * p.full_area(),
            "t_on {} t_off {} w {}: {:e} vs {:e}", t_on, t_off, w, mean, expected
        );
    }
}
