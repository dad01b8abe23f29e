//! Frequency responses: Laub's Hessenberg method against a direct dense solve, a closed-form
//! transmissibility, and phase continuity on coarse grids.
use faer::linalg::solvers::Solve;
use faer::{c64, Mat};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use skyhook::analysis::{discrete_frequency_response, frequency_response, AnalysisError};

const EPS: f64 = f64::EPSILON;

fn random_mat(r: &mut ChaCha8Rng, n: usize, m: usize, scale: f64) -> Mat<f64> {
    Mat::from_fn(n, m, |_, _| scale * r.random_range(-1.0..1.0))
}

fn fro(m: &Mat<c64>) -> f64 {
    let mut s = 0.0;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            s += m[(i, j)].norm_sqr();
        }
    }
    s.sqrt()
}

/// Direct reference: G = C (sI − A)⁻¹ B + D by a dense complex LU; also returns κ₂(sI − A),
/// ‖C‖_F ‖X‖_F and ‖D‖_F for the tolerance.
fn direct(a: &Mat<f64>, b: &Mat<f64>, c: &Mat<f64>, d: &Mat<f64>, s: c64) -> (Mat<c64>, f64, f64) {
    let n = a.nrows();
    let m = Mat::<c64>::from_fn(n, n, |i, j| {
        let v = c64::new(-a[(i, j)], 0.0);
        if i == j {
            v + s
        } else {
            v
        }
    });
    let bc = Mat::<c64>::from_fn(n, b.ncols(), |i, j| c64::new(b[(i, j)], 0.0));
    let x = m.partial_piv_lu().solve(&bc);
    let cc = Mat::<c64>::from_fn(c.nrows(), n, |i, j| c64::new(c[(i, j)], 0.0));
    let dc = Mat::<c64>::from_fn(d.nrows(), d.ncols(), |i, j| c64::new(d[(i, j)], 0.0));
    let g = &cc * &x + &dc;
    let sv = m.singular_values().unwrap();
    let kappa = sv[0] / sv[n - 1];
    let scale = fro(&cc) * fro(&x) + fro(&dc);
    (g, kappa, scale)
}

#[test]
fn hessenberg_method_matches_direct_dense_solve_on_random_systems() {
    let mut r = ChaCha8Rng::seed_from_u64(0);
    for trial in 0..20 {
        let n = 3 + trial % 14;
        let (m, p) = (1 + trial % 4, 1 + trial % 5);
        // Scaled like a vehicle: entries up to ~ (2π·15 Hz)² in A.
        let a = random_mat(&mut r, n, n, 50.0 * (1 + trial % 3) as f64);
        let b = random_mat(&mut r, n, m, 1.0);
        let c = random_mat(&mut r, p, n, 1.0);
        let d = random_mat(&mut r, p, m, 0.1);
        let omegas: Vec<f64> = (0..10)
            .map(|_| 10f64.powf(r.random_range(-2.0..3.0)))
            .collect();
        let fr = frequency_response(&a, &b, &c, &d, &omegas).unwrap();
        for (k, &w) in omegas.iter().enumerate() {
            let (g, kappa, scale) = direct(&a, &b, &c, &d, c64::new(0.0, w));
            // Both solves are backward stable: each forward error ≤ c·n·ε·κ·‖C‖‖X‖ (+ ε‖D‖).
            let tol = 16.0 * n as f64 * EPS * kappa * scale;
            for i in 0..p {
                for j in 0..m {
                    let err = (fr.value(k, i, j) - g[(i, j)]).norm();
                    assert!(
                        err <= tol,
                        "trial {trial} n={n} ω={w}: G[{i},{j}] = {}, direct {}, |diff| {err:e} > tol {tol:e}",
                        fr.value(k, i, j),
                        g[(i, j)]
                    );
                }
            }
        }
    }
}

#[test]
fn large_grids_take_the_parallel_path_with_identical_results() {
    let mut r = ChaCha8Rng::seed_from_u64(1);
    let n = 9;
    let a = random_mat(&mut r, n, n, 10.0);
    let b = random_mat(&mut r, n, 2, 1.0);
    let c = random_mat(&mut r, 3, n, 1.0);
    let d = Mat::zeros(3, 2);
    let omegas: Vec<f64> = (0..1000)
        .map(|k| 10f64.powf(-2.0 + 5.0 * k as f64 / 999.0))
        .collect();
    let big = frequency_response(&a, &b, &c, &d, &omegas).unwrap();
    for k in (0..1000).step_by(97) {
        let one = frequency_response(&a, &b, &c, &d, &omegas[k..k + 1]).unwrap();
        for i in 0..3 {
            for j in 0..2 {
                // Same arithmetic in the same order: identical bits expected on one machine.
                let (x, y) = (big.value(k, i, j), one.value(0, i, j));
                assert!(x == y, "k={k} G[{i},{j}]: parallel {x} vs serial {y}");
            }
        }
    }
}

/// 1-DOF base-excited mass–spring–damper, states [x, ẋ], input base displacement y
/// (realisation of (c s + k)/(m s² + c s + k)): |X/Y| = √((k² + (cω)²)/((k − mω²)² + (cω)²)).
#[test]
fn mass_spring_damper_transmissibility_matches_closed_form() {
    let (mass, k, c) = (32_000.0, 1.2e6, 4.0e4); // a carbody-like quarter: ~0.97 Hz, ζ ≈ 0.1
    let a = Mat::from_fn(2, 2, |i, j| match (i, j) {
        (0, 1) => 1.0,
        (1, 0) => -k / mass,
        (1, 1) => -c / mass,
        _ => 0.0,
    });
    let b = Mat::from_fn(2, 1, |i, _| if i == 1 { 1.0 } else { 0.0 });
    let cm = Mat::from_fn(1, 2, |_, j| if j == 0 { k / mass } else { c / mass });
    let d = Mat::zeros(1, 1);
    let omegas: Vec<f64> = (0..400)
        .map(|i| 10f64.powf(-1.0 + 3.0 * i as f64 / 399.0))
        .collect();
    let fr = frequency_response(&a, &b, &cm, &d, &omegas).unwrap();
    let mag = fr.magnitude(0, 0);
    for (i, &w) in omegas.iter().enumerate() {
        let want =
            ((k * k + (c * w).powi(2)) / ((k - mass * w * w).powi(2) + (c * w).powi(2))).sqrt();
        let (_, kappa, _) = direct(&a, &b, &cm, &d, c64::new(0.0, w));
        let tol = 32.0 * EPS * kappa * want.max(1.0);
        assert!(
            (mag[i] - want).abs() <= tol,
            "ω={w}: |X/Y| = {}, expected {want}, tol {tol:e}",
            mag[i]
        );
    }
}

/// Stable poles only, no zeros: the continuous phase is exactly −Σ atan2(ω − Im p, −Re p), each
/// term in (−90°, 90°) and continuous in ω.
fn analytic_phase_deg(poles: &[c64], w: f64) -> f64 {
    -poles
        .iter()
        .map(|p| (w - p.im).atan2(-p.re))
        .sum::<f64>()
        .to_degrees()
}

#[test]
fn unwrapped_phase_is_grid_independent_and_continuous() {
    // 1/((s+1)² (s² + 0.1 s + 4)(s² + 0.05 s + 25)(s² + 0.02 s + 25.4)): two lightly damped
    // nearly repeated modes make the phase fall by 360° within a narrow band.
    let quad = |z: f64, w: f64| {
        [
            c64::new(-z * w, w * (1.0 - z * z).sqrt()),
            c64::new(-z * w, -w * (1.0 - z * z).sqrt()),
        ]
    };
    let mut poles = vec![c64::new(-1.0, 0.0), c64::new(-1.0, 0.0)];
    poles.extend(quad(0.025, 2.0));
    poles.extend(quad(0.005, 5.0));
    poles.extend(quad(0.002, 25.4f64.sqrt()));
    // Real realisation: block-diagonal companion blocks in series (unit gain).
    let n = poles.len();
    let mut a = Mat::<f64>::zeros(n, n);
    a[(0, 0)] = -1.0;
    a[(1, 1)] = -1.0;
    a[(1, 0)] = 1.0;
    let mut row = 2;
    while row < n {
        let p = poles[row];
        a[(row, row + 1)] = 1.0;
        a[(row + 1, row)] = -p.norm_sqr();
        a[(row + 1, row + 1)] = 2.0 * p.re;
        // Series coupling: this block is driven by the previous block's output.
        let prev_out = if row == 2 { 1 } else { row - 2 };
        a[(row + 1, prev_out)] = 1.0;
        row += 2;
    }
    let mut b = Mat::<f64>::zeros(n, 1);
    b[(0, 0)] = 1.0;
    let mut c = Mat::<f64>::zeros(1, n);
    c[(0, n - 2)] = 1.0;
    let d = Mat::zeros(1, 1);
    let fine: Vec<f64> = (0..6000)
        .map(|i| 10f64.powf(-2.0 + 4.0 * i as f64 / 5999.0))
        .collect();
    let coarse: Vec<f64> = (0..9)
        .map(|i| 10f64.powf(-2.0 + 4.0 * i as f64 / 8.0))
        .collect();
    for grid in [&fine, &coarse] {
        let fr = frequency_response(&a, &b, &c, &d, grid).unwrap();
        let ph = fr.phase_deg_unwrapped(0, 0);
        for (k, &w) in grid.iter().enumerate() {
            let want = analytic_phase_deg(&poles, w);
            // Principal-value phases agree to ~κ·ε radians; 1e-6° is far above that here.
            let tol = 1e-6;
            assert!(
                (ph[k] - want).abs() <= tol,
                "grid of {} points, ω={w}: phase {}°, expected {want}°, tol {tol}",
                grid.len(),
                ph[k]
            );
        }
    }
    let fr = frequency_response(&a, &b, &c, &d, &fine).unwrap();
    let ph = fr.phase_deg_unwrapped(0, 0);
    let jump = ph
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(0.0, f64::max);
    assert!(
        jump < 180.0,
        "largest step between consecutive fine-grid points {jump}° ≥ 180°"
    );
}

#[test]
fn discrete_response_matches_direct_solve_on_unit_circle() {
    let mut r = ChaCha8Rng::seed_from_u64(2);
    let n = 7;
    let phi = random_mat(&mut r, n, n, 0.4);
    let gamma = random_mat(&mut r, n, 2, 1.0);
    let c = random_mat(&mut r, 2, n, 1.0);
    let d = random_mat(&mut r, 2, 2, 0.1);
    let h = 0.01;
    let omegas: Vec<f64> = (1..20)
        .map(|k| k as f64 * std::f64::consts::PI / h / 19.0)
        .collect();
    let fr = discrete_frequency_response(&phi, &gamma, &c, &d, h, &omegas).unwrap();
    for (k, &w) in omegas.iter().enumerate() {
        let z = c64::new((w * h).cos(), (w * h).sin());
        let (g, kappa, scale) = direct(&phi, &gamma, &c, &d, z);
        let tol = 16.0 * n as f64 * EPS * kappa * scale;
        for i in 0..2 {
            for j in 0..2 {
                let err = (fr.value(k, i, j) - g[(i, j)]).norm();
                assert!(err <= tol, "ω={w}: G[{i},{j}] diff {err:e} > tol {tol:e}");
            }
        }
    }
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let a = Mat::<f64>::zeros(2, 2);
    let b = Mat::<f64>::zeros(2, 1);
    let c = Mat::<f64>::zeros(1, 2);
    let d = Mat::<f64>::zeros(1, 1);
    let wrong_b = Mat::<f64>::zeros(3, 1);
    assert!(matches!(
        frequency_response(&a, &wrong_b, &c, &d, &[1.0]),
        Err(AnalysisError::Dimension { field: "B", .. })
    ));
    let mut nan_a = a.clone();
    nan_a[(1, 0)] = f64::NAN;
    assert!(matches!(
        frequency_response(&nan_a, &b, &c, &d, &[1.0]),
        Err(AnalysisError::NonFinite {
            field: "A",
            row: 1,
            col: 0,
            ..
        })
    ));
    assert!(matches!(
        frequency_response(&a, &b, &c, &d, &[-1.0]),
        Err(AnalysisError::InvalidParameter {
            field: "omegas",
            ..
        })
    ));
    // A = 0 has its poles at s = 0: the solve at ω = 0 is exactly singular.
    assert!(matches!(
        frequency_response(&a, &b, &c, &d, &[0.0]),
        Err(AnalysisError::SingularAt { .. })
    ));
    // A pole hit inside a group of frequencies evaluated side by side (the sweep's SIMD lanes),
    // on a grid long enough to run in parallel: the error names that frequency.
    let mut grid: Vec<f64> = (1..=300).map(|k| k as f64 * 0.01).collect();
    grid[201] = 0.0;
    match frequency_response(&a, &b, &c, &d, &grid) {
        Err(AnalysisError::SingularAt { omega, .. }) => assert_eq!(omega, 0.0),
        other => panic!("expected SingularAt at 0 rad/s, got {other:?}"),
    }
    // Empty systems are fine.
    let e = frequency_response(
        &Mat::zeros(0, 0),
        &Mat::zeros(0, 1),
        &Mat::zeros(1, 0),
        &d,
        &[1.0],
    )
    .unwrap();
    assert!(e.value(0, 0, 0).norm() == 0.0);
}

/// Polynomial product (coefficients highest power first).
fn polymul(p: &[f64], q: &[f64]) -> Vec<f64> {
    let mut r = vec![0.0; p.len() + q.len() - 1];
    for (i, a) in p.iter().enumerate() {
        for (j, b) in q.iter().enumerate() {
            r[i + j] += a * b;
        }
    }
    r
}

/// Controllable canonical realisation of num/den (den monic, deg num < deg den).
fn tf2ss(num: &[f64], den: &[f64]) -> (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>) {
    let n = den.len() - 1;
    let a = Mat::from_fn(n, n, |i, j| {
        if i + 1 < n {
            f64::from(j == i + 1)
        } else {
            -den[n - j]
        }
    });
    let b = Mat::from_fn(n, 1, |i, _| f64::from(i + 1 == n));
    // C holds the coefficient of s^j in column j.
    let c = Mat::from_fn(1, n, |_, j| {
        if j < num.len() {
            num[num.len() - 1 - j]
        } else {
            0.0
        }
    });
    (a, b, c, Mat::zeros(1, 1))
}

#[test]
fn unwrapped_phase_with_lightly_damped_and_rhp_zeros_is_grid_independent() {
    // (s² + 0.01 s + 9)(s − 2) / ((s + 1)(s² + 0.02 s + 9.5)(s² + 0.4 s + 16)(s + 3))
    let num = polymul(&[1.0, 0.01, 9.0], &[1.0, -2.0]);
    let den = polymul(
        &polymul(&[1.0, 1.0], &[1.0, 0.02, 9.5]),
        &polymul(&[1.0, 0.4, 16.0], &[1.0, 3.0]),
    );
    let (a, b, c, d) = tf2ss(&num, &den);
    let fine: Vec<f64> = (0..8001)
        .map(|i| 10f64.powf(-2.0 + 4.0 * i as f64 / 8000.0))
        .collect();
    let coarse: Vec<f64> = (0..9).map(|i| fine[i * 1000]).collect();
    let pf = frequency_response(&a, &b, &c, &d, &fine)
        .unwrap()
        .phase_deg_unwrapped(0, 0);
    let pc = frequency_response(&a, &b, &c, &d, &coarse)
        .unwrap()
        .phase_deg_unwrapped(0, 0);
    let jump = pf
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(0.0, f64::max);
    assert!(
        jump < 90.0,
        "fine grid: largest step {jump}°, expected < 90°"
    );
    for (i, &p) in pc.iter().enumerate() {
        let want = pf[i * 1000];
        assert!(
            (p - want).abs() <= 1e-6,
            "ω={}: coarse {p}°, fine {want}°, tol 1e-6",
            coarse[i]
        );
    }
    // G(0) = 9·(−2)/(1·9.5·16·3) < 0: a negative gain is anchored at −180°. At ω = 0.01 the
    // factors add a lag of Σ atan(0.01/a) ≈ 1.07° (a = 1, 3, 2 and the quadratics), so the
    // anchor shows as −181.07°; a 360° slip would be off by hundreds of degrees.
    let lag = [1.0f64, 3.0, 2.0]
        .iter()
        .map(|a| (0.01 / a).atan())
        .sum::<f64>()
        .to_degrees();
    let (want, tol) = (-180.0 - lag, 0.05);
    assert!(
        (pf[0] - want).abs() < tol,
        "phase at ω=0.01: {}°, expected {want}°, tol {tol}°",
        pf[0]
    );
}

/// A 17-state, 5-input, 6-output stable system with modes between 0.5 and 15 Hz (as in the
/// bench): for every channel, the unwrapped phase on a 21-point grid equals the phase on a
/// 2001-point grid through the same points, and the fine grid never steps by 180° or more. The
/// step check is the independent one: each point is anchored in the pole/zero structure on its
/// own, so a missed or misplaced zero would show as a 360° slip between neighbouring fine points.
#[test]
fn mimo_vehicle_like_phase_is_grid_independent_in_every_channel() {
    use std::f64::consts::TAU;
    let mut r = ChaCha8Rng::seed_from_u64(5);
    let n = 17;
    let mut lam = Mat::<f64>::zeros(n, n);
    for p in 0..8 {
        let w = TAU * r.random_range(0.5..15.0);
        let z: f64 = r.random_range(0.02..0.4);
        let (re, im) = (-z * w, w * (1.0 - z * z).sqrt());
        lam[(2 * p, 2 * p)] = re;
        lam[(2 * p + 1, 2 * p + 1)] = re;
        lam[(2 * p, 2 * p + 1)] = im;
        lam[(2 * p + 1, 2 * p)] = -im;
    }
    lam[(16, 16)] = -TAU * 3.0;
    let t = Mat::from_fn(n, n, |i, j| {
        f64::from(i == j) + 0.3 * r.random_range(-1.0..1.0)
    });
    let tinv = t.partial_piv_lu().solve(Mat::<f64>::identity(n, n));
    let a = &t * &lam * &tinv;
    let b = random_mat(&mut r, n, 5, 1.0);
    let c = random_mat(&mut r, 6, n, 1.0);
    let d = Mat::zeros(6, 5);
    let fine: Vec<f64> = (0..2001)
        .map(|k| TAU * 10f64.powf(-1.0 + 2.7 * k as f64 / 2000.0))
        .collect();
    let coarse: Vec<f64> = (0..21).map(|k| fine[100 * k]).collect();
    let ff = frequency_response(&a, &b, &c, &d, &fine).unwrap();
    let fc = frequency_response(&a, &b, &c, &d, &coarse).unwrap();
    for i in 0..6 {
        for j in 0..5 {
            let pf = ff.phase_deg_unwrapped(i, j);
            let pc = fc.phase_deg_unwrapped(i, j);
            let jump = pf
                .windows(2)
                .map(|w| (w[1] - w[0]).abs())
                .fold(0.0, f64::max);
            assert!(
                jump < 180.0,
                "channel ({i},{j}): fine-grid step {jump}° ≥ 180°"
            );
            for (k, &p) in pc.iter().enumerate() {
                let want = pf[100 * k];
                assert!(
                    (p - want).abs() <= 1e-6,
                    "channel ({i},{j}) ω={}: coarse {p}°, fine {want}°",
                    coarse[k]
                );
            }
        }
    }
}
