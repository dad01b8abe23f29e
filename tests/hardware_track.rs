//! Tests of the track-irregularity spectra, sum-of-cosines synthesis and shaping filters.
use skyhook::sim::track::{
    Channel, SynthesisParams, TrackIrregularity, TrackSpectrum, ERRI_OMEGA_C, ERRI_OMEGA_R,
};
use std::f64::consts::PI;

const CHANNELS: [Channel; 3] = [Channel::Vertical, Channel::Alignment, Channel::CrossLevel];

fn all_spectra() -> Vec<TrackSpectrum> {
    let mut v = vec![TrackSpectrum::erri_low(), TrackSpectrum::erri_high()];
    v.extend((1..=6).map(|c| TrackSpectrum::fra(c).unwrap()));
    v
}

/// Composite Simpson in u = ln Ω over [a, b] with n (even) intervals.
fn log_simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let (ua, ub) = (a.ln(), b.ln());
    let h = (ub - ua) / n as f64;
    let g = |u: f64| {
        let x = u.exp();
        f(x) * x
    };
    let mut s = g(ua) + g(ub);
    for i in 1..n {
        s += g(ua + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

/// Rigorous bound of the composite midpoint rule's error, (ΔΩ²/8)·∫|S''| dΩ (Peano kernel of
/// one cell: |K| ≤ h²/8), with ∫|S''| taken as the total variation of S' on a fine grid.
fn midpoint_bound(f: impl Fn(f64) -> f64, a: f64, b: f64, d_omega: f64) -> f64 {
    let m = 200_000;
    let h = (b - a) / m as f64;
    let fd = |x: f64| (f(x + 1e-3 * h) - f(x - 1e-3 * h)) / (2e-3 * h);
    let mut tv = 0.0;
    let mut prev = fd(a + 1e-3 * h);
    for i in 1..=m {
        let x = (a + i as f64 * h).min(b - 1e-3 * h);
        let d = fd(x);
        tv += (d - prev).abs();
        prev = d;
    }
    d_omega * d_omega / 8.0 * tv
}

#[test]
fn sum_of_cosines_variance_equals_the_band_integral() {
    let p = SynthesisParams::default();
    let (lo, hi) = p.band();
    for sp in all_spectra() {
        let irr = TrackIrregularity::new(&sp, &p).unwrap();
        for ch in CHANNELS {
            let cs = irr.channel(ch);
            let exact = log_simpson(|o| sp.psd(ch, o), lo, hi, 40_000);
            let tol = midpoint_bound(|o| sp.psd(ch, o), lo, hi, cs.d_omega) + 1e-12 * exact;
            let got = cs.mean_square();
            assert!(
                (got - exact).abs() <= tol,
                "{:?} {ch:?}: Σa²/2 {got:e} vs ∫S {exact:e} (tol {tol:e})",
                sp.kind
            );
            assert!(tol < 0.01 * exact, "{:?} {ch:?}: bound too loose", sp.kind);
        }
    }
    // ERRI vertical has a closed-form band integral: partial fractions
    // S = A Ω_c²/(Ω_c² − Ω_r²) [1/(Ω²+Ω_r²) − 1/(Ω²+Ω_c²)].
    let sp = TrackSpectrum::erri_low();
    let (av, _) = sp.erri_constants().unwrap();
    let (oc, or) = (ERRI_OMEGA_C, ERRI_OMEGA_R);
    let prim =
        |o: f64| av * oc * oc / (oc * oc - or * or) * ((o / or).atan() / or - (o / oc).atan() / oc);
    let closed = prim(hi) - prim(lo);
    let num = log_simpson(|o| sp.psd(Channel::Vertical, o), lo, hi, 40_000);
    assert!(
        (num - closed).abs() < 1e-10 * closed,
        "{num:e} vs {closed:e}"
    );
}

#[test]
fn erri_low_vertical_rms_all_wavelengths_is_5_5_mm() {
    let sp = TrackSpectrum::erri_low();
    let (av, _) = sp.erri_constants().unwrap();
    let (oc, or) = (ERRI_OMEGA_C, ERRI_OMEGA_R);
    let closed = PI * av * oc / (2.0 * or * (or + oc));
    // Tails outside [1e-12, 1e6]: ≤ S(0)·1e-12 + AΩ_c²/(3·1e18) ≈ 1e-15 + 1e-25 (m²), i.e.
    // < 1e-10 of the total.
    let num = log_simpson(|o| sp.psd(Channel::Vertical, o), 1e-12, 1e6, 200_000);
    assert!(
        (num - closed).abs() < 1e-8 * closed,
        "{num:e} vs {closed:e}"
    );
    let sigma_mm = num.sqrt() * 1e3;
    // railway.md §3 publishes 5.5 mm (two digits): ±0.05 mm.
    assert!((sigma_mm - 5.5).abs() <= 0.05, "σ_v = {sigma_mm} mm");
    let p = SynthesisParams::default();
    let (lo, hi) = p.band();
    let band = log_simpson(|o| sp.psd(Channel::Vertical, o), lo, hi, 40_000).sqrt() * 1e3;
    eprintln!("ERRI low σ_v: all wavelengths {sigma_mm:.3} mm, 1-120 m {band:.3} mm");
    assert!(band < sigma_mm);
}

/// |D(Δ)| of the discrete record average (1/M) Σ_n e^{iΔ n dx}.
fn dirichlet(delta: f64, m: usize, dx: f64) -> f64 {
    let s = (0.5 * delta * dx).sin();
    if s.abs() < 1e-300 {
        return 1.0;
    }
    ((0.5 * m as f64 * delta * dx).sin() / (m as f64 * s)).abs()
}

#[test]
fn long_record_sample_variance_is_within_its_statistical_spread() {
    let sp = TrackSpectrum::erri_high();
    let p = SynthesisParams {
        components: 300,
        seed: 11,
        ..SynthesisParams::default()
    };
    let irr = TrackIrregularity::new(&sp, &p).unwrap();
    let cs = &irr.vertical;
    let (m, dx) = (40_000usize, 0.25);
    let ms = (0..m)
        .map(|i| cs.value_and_slope(i as f64 * dx).0.powi(2))
        .sum::<f64>()
        / m as f64;
    // Over random phases E[ms] = Σa²/2: y² = Σ a_k²/2 (1 + cos 2θ_k) + Σ_{j<k} a_j a_k
    // [cos(θ_j − θ_k) + cos(θ_j + θ_k)]; each record-averaged cosine has mean 0, variance
    // |D|²/2 and they are uncorrelated (distinct phase combinations), so
    // Var = Σ_k (a_k²/2)²|D(2Ω_k)|²/2 + Σ_{j<k} (a_j a_k)²(|D(Ω_j−Ω_k)|² + |D(Ω_j+Ω_k)|²)/2.
    let (a, om) = (&cs.amplitude, &cs.wavenumber);
    let n = a.len();
    let mut var = 0.0;
    for k in 0..n {
        var += (0.5 * a[k] * a[k]).powi(2) * dirichlet(2.0 * om[k], m, dx).powi(2) / 2.0;
        for j in 0..k {
            let dm = dirichlet(om[j] - om[k], m, dx).powi(2);
            let dp = dirichlet(om[j] + om[k], m, dx).powi(2);
            var += (a[j] * a[k]).powi(2) * (dm + dp) / 2.0;
        }
    }
    let expected = cs.mean_square();
    let tol = 5.0 * var.sqrt();
    eprintln!(
        "sample ms {ms:e}, expected {expected:e}, 5σ {tol:e} ({:.2} %)",
        100.0 * tol / expected
    );
    assert!((ms - expected).abs() <= tol);
    assert!(tol < 0.1 * expected, "test has no power: 5σ = {tol:e}");
    // And against the spectrum itself: ∫S over the band, adding the midpoint-rule bound.
    let (lo, hi) = p.band();
    let band = log_simpson(|o| sp.psd(Channel::Vertical, o), lo, hi, 40_000);
    let tol_band = tol + midpoint_bound(|o| sp.psd(Channel::Vertical, o), lo, hi, cs.d_omega);
    assert!(
        (ms - band).abs() <= tol_band,
        "sample ms {ms:e} vs ∫S {band:e} (tol {tol_band:e})"
    );
}

#[test]
fn temporal_psd_is_spatial_psd_over_speed_at_v_omega() {
    let sp = TrackSpectrum::erri_low();
    let p = SynthesisParams {
        components: 200,
        seed: 5,
        ..SynthesisParams::default()
    };
    let irr = TrackIrregularity::new(&sp, &p).unwrap();
    let v = 30.0;
    let (dt, m) = (0.004, 100_000usize);
    let z: Vec<f64> = (0..m)
        .map(|i| irr.disturbance(i as f64 * dt, v)[0])
        .collect();
    let cs = &irr.vertical;
    let d_om_t = v * cs.d_omega;
    for k in [5usize, 20, 60, 120, 190] {
        let wk = v * cs.wavenumber[k];
        let (mut re, mut im) = (0.0, 0.0);
        for (i, zi) in z.iter().enumerate() {
            let (s, c) = (wk * i as f64 * dt).sin_cos();
            re += zi * c;
            im -= zi * s;
        }
        let amp = 2.0 * (re * re + im * im).sqrt() / m as f64;
        // Leakage bound: |X_k − a_k e^{iφ_k}| ≤ Σ_{j≠k} a_j|D(ω_j−ω_k)| + Σ_j a_j|D(ω_j+ω_k)|.
        let mut eps = 0.0;
        for (j, (&aj, &oj)) in cs.amplitude.iter().zip(&cs.wavenumber).enumerate() {
            if j != k {
                eps += aj * dirichlet(v * oj - wk, m, dt);
            }
            eps += aj * dirichlet(v * oj + wk, m, dt);
        }
        let est = 0.5 * amp * amp / d_om_t;
        let want = sp.temporal_psd(Channel::Vertical, wk, v);
        let ak = cs.amplitude[k];
        let tol = ((ak + eps).powi(2) - ak * ak) / (2.0 * d_om_t) + 1e-9 * want;
        assert!(
            (est - want).abs() <= tol,
            "line {k} at ω {wk:.3} rad/s: estimate {est:e} vs S(ω/V)/V {want:e} (tol {tol:e})"
        );
        // Power: a wrong ω ↔ Ω mapping (estimate ≈ 0) or a √2 amplitude error (×2) must fail.
        assert!(
            tol < 0.5 * want,
            "line {k}: bound too loose ({tol:e} vs {want:e})"
        );
    }
    // Variance is preserved by the change of variable: ∫S_t dω = ∫S dΩ over the band.
    let (lo, hi) = p.band();
    let s_sp = log_simpson(|o| sp.psd(Channel::Vertical, o), lo, hi, 20_000);
    let s_t = log_simpson(
        |w| sp.temporal_psd(Channel::Vertical, w, v),
        v * lo,
        v * hi,
        20_000,
    );
    assert!((s_sp - s_t).abs() < 1e-12 * s_sp);
}

#[test]
fn rates_are_the_analytic_derivatives_of_the_profiles() {
    let irr =
        TrackIrregularity::new(&TrackSpectrum::erri_high(), &SynthesisParams::default()).unwrap();
    let v = 40.0;
    let h = 1e-5;
    // Central difference error ≤ h²/6 · V³ Σ a_k Ω_k³, rounding ≤ 2ε Σ a_k / h.
    for (ch, idx, rate) in [(Channel::Vertical, 0, 1), (Channel::CrossLevel, 3, 4)] {
        let cs = irr.channel(ch);
        let third: f64 = cs
            .amplitude
            .iter()
            .zip(&cs.wavenumber)
            .map(|(a, o)| a * (v * o).powi(3))
            .sum();
        let sum_a: f64 = cs.amplitude.iter().sum();
        let tol = h * h / 6.0 * third + 2.0 * f64::EPSILON * sum_a / h * 10.0;
        for &t in &[0.0, 0.37, 12.5, 101.3] {
            let fd = (irr.disturbance(t + h, v)[idx] - irr.disturbance(t - h, v)[idx]) / (2.0 * h);
            let an = irr.disturbance(t, v)[rate];
            assert!(
                (fd - an).abs() <= tol,
                "{ch:?} t {t}: fd {fd:e} vs {an:e} (tol {tol:e})"
            );
        }
    }
}

#[test]
fn synthesis_is_deterministic_by_seed_and_channels_are_independent() {
    let sp = TrackSpectrum::fra(4).unwrap();
    let p = SynthesisParams {
        seed: 99,
        ..SynthesisParams::default()
    };
    let a = TrackIrregularity::new(&sp, &p).unwrap();
    let b = TrackIrregularity::new(&sp, &p).unwrap();
    let bits = |t: &TrackIrregularity| {
        (0..50)
            .flat_map(|i| t.disturbance(i as f64 * 0.1, 30.0))
            .map(f64::to_bits)
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&a), bits(&b));
    let c = TrackIrregularity::new(&sp, &SynthesisParams { seed: 100, ..p }).unwrap();
    assert_ne!(bits(&a), bits(&c));
    // Different streams: the phase sequences of the three channels differ.
    assert_ne!(a.vertical.phase, a.alignment.phase);
    assert_ne!(a.vertical.phase, a.cross_level.phase);
    assert_ne!(a.alignment.phase, a.cross_level.phase);
    // Phases are uniform on [0, 2π): mean π ± 5·(2π/√12)/√N.
    for cs in [&a.vertical, &a.alignment, &a.cross_level] {
        let n = cs.phase.len() as f64;
        let mean = cs.phase.iter().sum::<f64>() / n;
        assert!(cs.phase.iter().all(|&f| (0.0..2.0 * PI).contains(&f)));
        assert!((mean - PI).abs() < 5.0 * 2.0 * PI / 12f64.sqrt() / n.sqrt());
    }
}

#[test]
fn erri_shaping_filter_reproduces_the_temporal_psd() {
    for sp in [TrackSpectrum::erri_low(), TrackSpectrum::erri_high()] {
        for v in [10.0, 33.33] {
            for ch in CHANNELS {
                let f = sp.shaping_filter(ch, v, 0.0).unwrap();
                for i in 0..60 {
                    let w = 1e-3 * 10f64.powf(i as f64 / 10.0);
                    let (a, b) = (f.output_psd(w), sp.temporal_psd(ch, w, v));
                    assert!(
                        (a - b).abs() <= 1e-12 * b,
                        "{ch:?} V {v} ω {w}: {a:e} vs {b:e}"
                    );
                }
            }
            // Variance of unit-white-noise-driven K/((s+a)(s+b)): K²/(2ab(a+b)) — the c = π
            // convention gives the spectrum's closed-form σ² (railway.md §3).
            let f = sp.shaping_filter(Channel::Vertical, v, 0.0).unwrap();
            let (a, b) = (f.poles[0], f.poles[1]);
            let var_filter = f.gain * f.gain / (2.0 * a * b * (a + b));
            let (av, _) = sp.erri_constants().unwrap();
            let (oc, or) = (ERRI_OMEGA_C, ERRI_OMEGA_R);
            let var_track = PI * av * oc / (2.0 * or * (or + oc));
            assert!((var_filter - var_track).abs() < 1e-12 * var_track);
            // Cross-level: K² s/((s+a)(s+b)(s+c)) has variance K²/(2(a+b)(b+c)(c+a)).
            let f = sp.shaping_filter(Channel::CrossLevel, v, 0.0).unwrap();
            let (a, b, c) = (f.poles[0], f.poles[1], f.poles[2]);
            let var_f = f.gain * f.gain / (2.0 * (a + b) * (b + c) * (c + a));
            let var_num = log_simpson(
                |w| sp.temporal_psd(Channel::CrossLevel, w, v),
                1e-6,
                1e6,
                200_000,
            );
            assert!(
                (var_f - var_num).abs() < 1e-7 * var_f,
                "{var_f:e} vs {var_num:e}"
            );
        }
    }
    // FRA: cross-level exact; vertical within (Ω_r/Ω)² of the regularised pole.
    let sp = TrackSpectrum::fra(5).unwrap();
    let (v, or) = (30.0, 1e-3);
    let fx = sp.shaping_filter(Channel::CrossLevel, v, or).unwrap();
    let fz = sp.shaping_filter(Channel::Vertical, v, or).unwrap();
    for i in 0..30 {
        let w = v * 0.05 * 10f64.powf(i as f64 / 10.0);
        let b = sp.temporal_psd(Channel::CrossLevel, w, v);
        assert!((fx.output_psd(w) - b).abs() <= 1e-12 * b);
        let b = sp.temporal_psd(Channel::Vertical, w, v);
        let rel = (v * or / w).powi(2);
        assert!((fz.output_psd(w) - b).abs() <= (rel + 1e-12) * b);
    }
}

#[test]
fn fra_classes_order_and_bad_input() {
    let p = SynthesisParams::default();
    let (lo, hi) = p.band();
    let var = |c| {
        let sp = TrackSpectrum::fra(c).unwrap();
        log_simpson(|o| sp.psd(Channel::Vertical, o), lo, hi, 4000)
    };
    for c in 1..6 {
        assert!(
            var(c) > var(c + 1),
            "class {c} should be rougher than {}",
            c + 1
        );
    }
    assert!(TrackSpectrum::fra(0).is_err() && TrackSpectrum::fra(7).is_err());
    let sp = TrackSpectrum::erri_low();
    assert!(sp.psd(Channel::Vertical, f64::NAN) == 0.0);
    assert!(sp.psd(Channel::Vertical, -1.0) == 0.0);
    assert!(sp.temporal_psd(Channel::Vertical, 1.0, 0.0) == 0.0);
    assert!(sp.shaping_filter(Channel::Vertical, -1.0, 0.0).is_err());
    let bad = SynthesisParams {
        wavelength_max: 0.5,
        ..p
    };
    assert!(TrackIrregularity::new(&sp, &bad).is_err());
    let bad = SynthesisParams { components: 0, ..p };
    assert!(TrackIrregularity::new(&sp, &bad).is_err());
    // FRA cross-level in rad: S_φ = S_Δz/(2 d0)²: halving d0 quadruples it.
    let mut a = TrackSpectrum::fra(3).unwrap();
    let s1 = a.psd(Channel::CrossLevel, 0.5);
    a.d0 = 0.375;
    assert!((a.psd(Channel::CrossLevel, 0.5) - 4.0 * s1).abs() < 1e-15 * s1);
}

#[test]
fn fra_spectra_are_converted_from_cm_to_si() {
    // railway.md §3 restated in its own units (cm²/(rad/m), A in cm²·rad/m, k = 0.25), then
    // 1 cm² = 1e-4 m²; the cross-level Δz spectrum becomes an angle by φ0 = Δz/(2 d0).
    let (av, aa, os) = (0.5376, 0.3027, 1.1312); // class 4
    let (k, oc) = (0.25, 0.8245);
    let sp = TrackSpectrum::fra(4).unwrap();
    for o in [0.05, 0.2, 0.8245, 2.0, 5.0] {
        let o2 = o * o;
        let v_cm = k * av * oc * oc / (o2 * (o2 + oc * oc));
        let a_cm = k * aa * oc * oc / (o2 * (o2 + oc * oc));
        let x_cm = 4.0 * k * av * oc * oc / ((o2 + oc * oc) * (o2 + os * os));
        let pairs = [
            (sp.psd(Channel::Vertical, o), v_cm * 1e-4),
            (sp.psd(Channel::Alignment, o), a_cm * 1e-4),
            (
                sp.psd(Channel::CrossLevel, o),
                x_cm * 1e-4 / (2.0f64 * 0.75).powi(2),
            ),
        ];
        for (got, want) in pairs {
            assert!(
                (got - want).abs() <= 1e-13 * want,
                "Ω {o}: {got:e} vs {want:e}"
            );
        }
    }
}

#[test]
fn shaping_filter_state_space_realises_h_and_the_track_variance() {
    use nalgebra::{DMatrix, DVector};
    let sp = TrackSpectrum::erri_high();
    let v = 25.0;
    for ch in CHANNELS {
        let f = sp.shaping_filter(ch, v, 0.0).unwrap();
        let (a, b, c) = f.state_space();
        let n = a.len();
        let am = DMatrix::from_fn(n, n, |i, j| a[i][j]);
        let bm = DVector::from_vec(b.clone());
        let cm = DVector::from_vec(c.clone());
        // |C (jωI − A)⁻¹ B|² = |H(jω)|²: solve the real 2n system for (x_re, x_im).
        for w in [0.05, 0.5, 2.0, 10.0, 60.0] {
            let mut m = DMatrix::zeros(2 * n, 2 * n);
            for i in 0..n {
                for j in 0..n {
                    m[(i, j)] = -am[(i, j)];
                    m[(n + i, n + j)] = -am[(i, j)];
                }
                m[(i, n + i)] = -w;
                m[(n + i, i)] = w;
            }
            let mut rhs = DVector::zeros(2 * n);
            for i in 0..n {
                rhs[i] = bm[i];
            }
            let x = m.lu().solve(&rhs).unwrap();
            let (re, im) = (
                (0..n).map(|i| cm[i] * x[i]).sum::<f64>(),
                (0..n).map(|i| cm[i] * x[n + i]).sum::<f64>(),
            );
            let want = f.magnitude_squared(w);
            let got = re * re + im * im;
            assert!(
                (got - want).abs() <= 1e-10 * want,
                "{ch:?} ω {w}: {got:e} vs {want:e}"
            );
        }
        // Stationary covariance: A P + P Aᵀ + B Bᵀ = 0 (Kronecker form); y variance = CᵀPC
        // must equal the spectrum's variance ∫S_t dω (unit-intensity white noise, c = π).
        let id = DMatrix::<f64>::identity(n, n);
        let k = id.kronecker(&am) + am.kronecker(&id);
        let q = &bm * bm.transpose();
        let qv = DVector::from_iterator(n * n, q.iter().map(|v| -v));
        let pv = k.lu().solve(&qv).unwrap();
        let pm = DMatrix::from_column_slice(n, n, pv.as_slice());
        let var_ss = (cm.transpose() * &pm * &cm)[(0, 0)];
        let var_psd = log_simpson(|w| sp.temporal_psd(ch, w, v), 1e-7, 1e7, 200_000);
        assert!(
            (var_ss - var_psd).abs() <= 1e-6 * var_psd,
            "{ch:?}: Lyapunov variance {var_ss:e} vs ∫S_t {var_psd:e}"
        );
    }
}

/// The wheelbase filter: the filtered irregularity is the mean of the two axles' inputs
/// (x ± a) in every channel, rates included, and it has zeros at λ = 4a/(2k+1). Tolerance: the
/// two sides are the same cosine sums regrouped, so they agree to rounding, ~1e-15 relative to
/// Σ|a_k| (1e-12 allowed).
#[test]
fn wheelbase_filter_is_the_mean_of_the_two_axles_and_has_its_zeros() {
    let spec = TrackSpectrum::erri_low();
    let params = SynthesisParams {
        components: 300,
        seed: 7,
        ..Default::default()
    };
    let tr = TrackIrregularity::new(&spec, &params).unwrap();
    let a = 1.28;
    let v = 33.33;
    let f = tr.wheelbase_filtered(a).unwrap();
    let scale: f64 = tr.vertical.amplitude.iter().map(|x| x.abs()).sum::<f64>() * 10.0 * v;
    for i in 0..200 {
        let t = 0.037 * i as f64;
        let (lead, trail) = (tr.disturbance(t + a / v, v), tr.disturbance(t - a / v, v));
        let got = f.disturbance(t, v);
        for c in 0..5 {
            let want = 0.5 * (lead[c] + trail[c]);
            assert!(
                (got[c] - want).abs() < 1e-12 * scale,
                "t {t} channel {c}: {} vs {want}",
                got[c]
            );
        }
    }
    // zeros: a single cosine at λ = 4a/(2k+1) vanishes after the filter
    for k in 0..3 {
        let lambda = 4.0 * a / (2 * k + 1) as f64;
        let om = 2.0 * std::f64::consts::PI / lambda;
        let one = skyhook::sim::track::CosineSum {
            amplitude: vec![1e-3],
            wavenumber: vec![om],
            phase: vec![0.3],
            d_omega: 0.01,
        };
        let t1 = TrackIrregularity {
            vertical: one.clone(),
            alignment: one.clone(),
            cross_level: one,
        };
        let g = t1.wheelbase_filtered(a).unwrap();
        for i in 0..20 {
            let w = g.disturbance(0.01 * i as f64, v);
            assert!(w.iter().all(|x| x.abs() < 1e-15), "λ = {lambda}: {w:?}");
        }
    }
    assert!(tr.wheelbase_filtered(f64::NAN).is_err());
    assert!(tr.wheelbase_filtered(-1.0).is_err());
}
