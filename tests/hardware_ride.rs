//! Tests of the ride indices: Welch PSD, Sperling Wz (spectral vs classic), EN 12299 weightings,
//! weighted rms and N_MV.
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use skyhook::metrics::ride::{
    comfort_nmv, percentile, sperling, sperling_classic, sperling_sine, sperling_weight,
    weighted_rms, welch_psd, Direction, RideError, Weighting, WeightingKind, WelchParams,
};
use std::f64::consts::PI;

fn sine(a: f64, f: f64, fs: f64, n: usize, phase: f64) -> Vec<f64> {
    (0..n)
        .map(|i| a * (2.0 * PI * f * i as f64 / fs + phase).sin())
        .collect()
}

#[test]
fn welch_single_segment_equals_a_direct_hann_dft() {
    let l = 256;
    let fs = 100.0;
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let x: Vec<f64> = (0..l).map(|_| rng.random::<f64>() - 0.5).collect();
    let p = welch_psd(&x, fs, &WelchParams { segment: l }).unwrap();
    assert_eq!(p.segments, 1);
    let w: Vec<f64> = (0..l)
        .map(|n| (PI * n as f64 / l as f64).sin().powi(2))
        .collect();
    let sw2: f64 = w.iter().map(|v| v * v).sum();
    for k in 0..=l / 2 {
        let (mut re, mut im) = (0.0, 0.0);
        for n in 0..l {
            let ang = -2.0 * PI * (k * n) as f64 / l as f64;
            re += x[n] * w[n] * ang.cos();
            im += x[n] * w[n] * ang.sin();
        }
        let c = if k == 0 || k == l / 2 { 1.0 } else { 2.0 };
        let want = c * (re * re + im * im) / (fs * sw2);
        // FFT vs direct sum: rounding ~ ε·L·log L relative to the segment energy.
        let tol = 1e-12 * x.iter().map(|v| v * v).sum::<f64>() / (fs * sw2) * l as f64;
        assert!(
            (p.density[k] - want).abs() <= tol,
            "bin {k}: {} vs {want}",
            p.density[k]
        );
    }
}

#[test]
fn welch_recovers_the_power_of_an_on_bin_sine() {
    // Σ P df = Σ x²w²/Σ w², = A²/2 exactly for whole cycles per segment (cos 2ωn·w² sums to 0).
    let (fs, l) = (256.0, 4096);
    let a = 0.7;
    let df = fs / l as f64;
    for k0 in [16usize, 100, 777] {
        let x = sine(a, k0 as f64 * df, fs, 16 * l, 0.3);
        let p = welch_psd(&x, fs, &WelchParams { segment: l }).unwrap();
        let total: f64 = p.density.iter().sum::<f64>() * p.df;
        assert!(
            (total - a * a / 2.0).abs() < 1e-12,
            "k0 {k0}: {total} vs {}",
            a * a / 2.0
        );
        // The Hann main lobe holds 4/6 of it in the centre bin and 1/6 in each neighbour.
        let c = p.density[k0] * p.df / (a * a / 2.0);
        assert!((c - 4.0 / 6.0).abs() < 1e-12, "centre share {c}");
    }
}

#[test]
fn sperling_spectral_route_matches_the_sine_formula_within_the_resolution() {
    let (fs, l) = (256.0, 4096);
    let df = fs / l as f64;
    let n = 64 * l;
    for dir in [Direction::Vertical, Direction::Lateral] {
        for f0 in [1.0, 2.0, 4.0, 6.0, 10.0, 16.0] {
            let a = 0.35;
            let x = sine(a, f0, fs, n, 1.1);
            let wz = sperling(&x, fs, dir, &WelchParams { segment: l }).unwrap();
            let exact = sperling_sine(a, f0, dir);
            // Spectral route = (a²/2)[4/6 B²(f0) + 1/6 B²(f0±df)]: relative error of the
            // integral ≤ (df²/6) max|(B²)''|/B²(f0) over [f0 − df, f0 + df]; Wz ∝ I^0.15.
            let b2 = |f: f64| sperling_weight(f, dir).powi(2);
            let h = df / 50.0;
            let d2max = (0..=100)
                .map(|i| {
                    let f = f0 - df + i as f64 * df / 50.0;
                    ((b2(f + h) - 2.0 * b2(f) + b2(f - h)) / (h * h)).abs()
                })
                .fold(0.0, f64::max);
            let rel_i = df * df / 6.0 * d2max / b2(f0) * 1.01 + 1e-12;
            let tol = 0.15 * rel_i * exact + 1e-12;
            assert!(
                (wz - exact).abs() <= tol,
                "{dir:?} {f0} Hz: Welch Wz {wz} vs sine formula {exact} (tol {tol:e})"
            );
            // Classic form with Sperling's F(f): the two published forms differ by the ratio
            // 1.1166 (B/(F/f)^{1/3})^{0.3}, within ±6 % over 0.5–20 Hz (both directions).
            let classic = sperling_classic(a, f0, dir);
            let ratio = wz / classic;
            eprintln!("{dir:?} {f0} Hz a {a}: Welch {wz:.5} sine {exact:.5} classic {classic:.5}");
            assert!(
                (ratio - 1.0).abs() <= 0.06,
                "{dir:?} {f0} Hz: Wz/classic {ratio}"
            );
        }
    }
    // The classic form itself: Wz ∝ a^0.3, and 0.896 (a³F/f)^0.1 at 1 Hz vertical, a = 1 m/s²
    // (100 cm/s²): 0.896 · (1e6 · 0.325)^0.1.
    let w1 = sperling_classic(1.0, 1.0, Direction::Vertical);
    assert!((w1 - 0.896 * (1e6f64 * 0.325).powf(0.1)).abs() < 1e-12);
    let w2 = sperling_classic(2.0, 1.0, Direction::Vertical);
    assert!((w2 / w1 - 2f64.powf(0.3)).abs() < 1e-12);
}

/// Max |d ln|H_i| / d ln ω| of one section between two frequencies (sampled).
fn log_slope_max(w: &Weighting, i: usize, f_a: f64, f_b: f64) -> f64 {
    let (lo, hi) = (f_a.min(f_b), f_a.max(f_b));
    (0..=40)
        .map(|j| {
            let f = lo * (hi / lo).powf(j as f64 / 40.0);
            let r = 1e-4;
            let m1 = w.section_magnitudes(f * (1.0 + r))[i].ln();
            let m0 = w.section_magnitudes(f / (1.0 + r))[i].ln();
            ((m1 - m0) / (2.0 * (1.0 + r).ln())).abs()
        })
        .fold(0.0, f64::max)
}

#[test]
fn weighting_magnitudes_equal_the_analytic_transfer_functions() {
    let fs = 500.0;
    for kind in [WeightingKind::Wb, WeightingKind::Wd] {
        let w = Weighting::new(kind, fs).unwrap();
        let warps = w.prewarp_frequencies();
        for f in [0.1, 0.4, 1.0, 2.0, 4.0, 8.0, 16.0, 31.5, 63.0, 100.0] {
            let d = w.digital_response(f);
            // Bilinear map: exactly the analog chain at the pre-warped frequencies.
            let warped = w.warped_analog_magnitude(f);
            assert!(
                (d - warped).abs() <= 1e-10 * warped,
                "{kind:?} {f} Hz: {d} vs {warped}"
            );
            // Against the unwarped analog |H(jω)|: section i sees ω_i = c_i tan(ωT/2), so
            // |ln|H_d| − ln|H_a|| ≤ Σ_i S_i |ln(ω_i/ω)|, S_i its max log-log slope between.
            let om = 2.0 * PI * f;
            let tol: f64 = warps
                .iter()
                .enumerate()
                .map(|(i, &wp)| {
                    let c = wp / (wp / fs / 2.0).tan();
                    let wi = c * (om / fs / 2.0).tan();
                    log_slope_max(&w, i, f, wi / (2.0 * PI)) * (wi / om).ln().abs()
                })
                .sum();
            let a = w.analog_magnitude(f);
            eprintln!("{kind:?} fs {fs} f {f}: |H_d| {d:.6} |H_a| {a:.6} log-warp bound {tol:.2e}");
            assert!(
                (d.ln() - a.ln()).abs() <= tol * 1.05 + 1e-10,
                "{kind:?} {f} Hz: digital {d} vs analog {a}, log tol {tol:e}"
            );
            if f <= 31.5 {
                assert!(tol < 0.05, "{kind:?} {f} Hz: warping bound {tol} too loose");
            }
        }
    }
    // Wb's step section tends to K (f6/f5)² = 0.4·(4/2.5)² = 1.024 (railway.md §4); its
    // deviation at f is O((f6/f)²).
    let wb = Weighting::new(WeightingKind::Wb, 500.0).unwrap();
    let f = 1e4;
    let hs = wb.section_magnitudes(f)[3];
    assert!(
        (hs - 1.024).abs() < 1.024 * 2.0 * (4.0 / f).powi(2),
        "H_s(∞) ≈ {hs}"
    );
    // And both weightings pass 1 where the band-limits and transition are flat: Wd at 1 Hz
    // (below f4 = 2 Hz) ≈ |H_h H_l H_t| evaluated independently here.
    let wd = Weighting::new(WeightingKind::Wd, 500.0).unwrap();
    let s = wd.section_magnitudes(1.0);
    assert!((s.iter().product::<f64>() - wd.analog_magnitude(1.0)).abs() < 1e-15);
}

/// |H| of the ISO 2631-1 / EN 12299 chain written out from railway.md §4 in complex
/// arithmetic, independently of the library's coefficient layout.
fn reference_magnitude(kind: WeightingKind, f: f64) -> f64 {
    #[derive(Clone, Copy)]
    struct C(f64, f64);
    let mul = |a: C, b: C| C(a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
    let div = |a: C, b: C| {
        let d = b.0 * b.0 + b.1 * b.1;
        C((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
    };
    let s = C(0.0, 2.0 * PI * f);
    let s2 = mul(s, s);
    let w = |hz: f64| 2.0 * PI * hz;
    let q1 = 1.0 / 2f64.sqrt();
    let (w1, w2) = (w(0.4), w(100.0));
    let hh = div(s2, C(s2.0 + w1 * w1 + s.0 * w1 / q1, s2.1 + s.1 * w1 / q1));
    let hl = div(C(w2 * w2, 0.0), C(s2.0 + w2 * w2, s2.1 + s.1 * w2 / q1));
    let f34 = if kind == WeightingKind::Wb { 16.0 } else { 2.0 };
    let (w3, w4, q4) = (w(f34), w(f34), 0.63);
    let ht = div(C(1.0, s.1 / w3), C(1.0 + s2.0 / (w4 * w4), s.1 / (q4 * w4)));
    let mut h = mul(mul(hh, hl), ht);
    if kind == WeightingKind::Wb {
        let (w5, q5, w6, q6, k) = (w(2.5), 0.8, w(4.0), 0.8, 0.4);
        let hs = div(
            C(k * (1.0 + s2.0 / (w5 * w5)), k * s.1 / (q5 * w5)),
            C(1.0 + s2.0 / (w6 * w6), s.1 / (q6 * w6)),
        );
        h = mul(h, hs);
    }
    h.0.hypot(h.1)
}

#[test]
fn analog_chain_matches_the_formulas_of_railway_md() {
    for kind in [WeightingKind::Wb, WeightingKind::Wd] {
        let wt = Weighting::new(kind, 500.0).unwrap();
        for i in 0..50 {
            let f = 0.1 * 10f64.powf(i as f64 / 16.0);
            let (a, b) = (wt.analog_magnitude(f), reference_magnitude(kind, f));
            assert!((a - b).abs() <= 1e-12 * b, "{kind:?} {f} Hz: {a} vs {b}");
        }
    }
}

#[test]
fn a_sine_through_the_weighting_has_rms_h_times_a_over_root_two() {
    let fs = 500.0;
    for kind in [WeightingKind::Wb, WeightingKind::Wd] {
        let w = Weighting::new(kind, fs).unwrap();
        for f in [1.0, 4.0, 16.0] {
            // 20 s settling (slowest pole 0.4 Hz, ζ = 0.707: e^{−ζω1·20} ≈ 4e-16) plus 40 s of
            // whole cycles with f·N/fs integer and 2f/fs not: Σ sin² = N/2 exactly.
            let a = 0.8;
            let x = sine(a, f, fs, (60.0 * fs) as usize, 0.2);
            let r = weighted_rms(&x, &w, 20.0).unwrap();
            let want = w.digital_response(f) * a / 2f64.sqrt();
            assert!(
                (r - want).abs() <= 1e-9 * want,
                "{kind:?} {f} Hz: rms {r} vs {want}"
            );
        }
    }
}

#[test]
fn mean_comfort_of_steady_sines() {
    let fs = 200.0;
    let n = (300.0 * fs) as usize;
    // Whole cycles in each 5-s window: 1 Hz (5), 1.6 Hz (8), 4 Hz (20).
    let (ax, ay, az) = (
        sine(0.1, 1.0, fs, n, 0.0),
        sine(0.2, 1.6, fs, n, 0.5),
        sine(0.3, 4.0, fs, n, 1.0),
    );
    let c = comfort_nmv(&ax, &ay, &az, fs).unwrap();
    assert_eq!(c.windows, 60);
    let wd = Weighting::new(WeightingKind::Wd, fs).unwrap();
    let wb = Weighting::new(WeightingKind::Wb, fs).unwrap();
    let p = [
        wd.digital_response(1.0) * 0.1 / 2f64.sqrt(),
        wd.digital_response(1.6) * 0.2 / 2f64.sqrt(),
        wb.digital_response(4.0) * 0.3 / 2f64.sqrt(),
    ];
    // Only the first windows carry the start-up transient (e^{−1.78·10} ≈ 2e-8 by the third);
    // they sort to an end and the 95th percentile (position 56.05 of 0…59) is steady: 1e-6.
    for (i, (&got, &want)) in c.p95.iter().zip(&p).enumerate() {
        assert!(
            (got - want).abs() <= 1e-6 * want,
            "axis {i}: {got} vs {want}"
        );
    }
    let want = 6.0 * (p.iter().map(|v| v * v).sum::<f64>()).sqrt();
    assert!(
        (c.n_mv - want).abs() <= 1e-6 * want,
        "N_MV {} vs {want}",
        c.n_mv
    );
    eprintln!("N_MV of the test sines: {:.4}", c.n_mv);
    // Too short: 299 s.
    let short = &ax[..n - fs as usize];
    assert!(matches!(
        comfort_nmv(short, short, short, fs),
        Err(RideError::TooShort { .. })
    ));
}

#[test]
fn percentile_is_type_7_and_bad_input_is_an_error() {
    let v: Vec<f64> = (0..60).rev().map(|i| i as f64).collect();
    let p = percentile(&v, 95.0).unwrap();
    assert!((p - 56.05).abs() < 1e-12, "p95 {p}");
    assert!(percentile(&[], 50.0).is_none());
    assert!(percentile(&[2.0], 95.0) == Some(2.0));
    let x = vec![0.0, f64::NAN, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
    assert!(matches!(
        welch_psd(&x, 10.0, &WelchParams { segment: 4 }),
        Err(RideError::NonFinite { index: 1 })
    ));
    assert!(welch_psd(&[0.0; 8], 10.0, &WelchParams { segment: 6 }).is_err());
    assert!(welch_psd(&[0.0; 2], 10.0, &WelchParams { segment: 4 }).is_err());
    assert!(welch_psd(&[0.0; 8], -1.0, &WelchParams { segment: 4 }).is_err());
    assert!(Weighting::new(WeightingKind::Wb, 1.0).is_err());
    assert!(sperling_classic(1.0, f64::NAN, Direction::Vertical) == 0.0);
    assert!(sperling_weight(-1.0, Direction::Vertical) == 0.0);
}
