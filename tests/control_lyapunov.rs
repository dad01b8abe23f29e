//! Lyapunov/Sylvester solvers, covariance/H2, Kalman gain and ZOH discretisation (integration level).
#![allow(non_snake_case)]
mod control_common;
use control_common::*;
use faer::Mat;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use skyhook::control::covariance::{covariance, h2_norm};
use skyhook::control::discretize::{c2d_zoh, expm, sampled_lqr_weights};
use skyhook::control::kalman::kalman;
use skyhook::control::lyapunov::{dlyap, lyap, lyap_t, sylvester};
use skyhook::control::RiccatiSettings;

fn rnd(n: usize, m: usize, rng: &mut ChaCha8Rng) -> Mat<f64> {
    Mat::from_fn(n, m, |_, _| rng.random_range(-1.0..1.0))
}

/// A stable test matrix −2I + 0.3·U/√n: ‖0.3·U/√n‖₂ ≤ 0.3·√3 < 0.6 (U uniform in [−1, 1], so its
/// spectral norm is ≤ √3·√n with high probability), hence every eigenvalue has Re λ ≤ −1.4 and
/// the Lyapunov operator's separation is ≥ 2.8.
fn stable(n: usize, rng: &mut ChaCha8Rng) -> Mat<f64> {
    let u = rnd(n, n, rng);
    Mat::from_fn(n, n, |i, j| {
        0.3 * u[(i, j)] / (n as f64).sqrt() - if i == j { 2.0 } else { 0.0 }
    })
}

#[test]
fn lyapunov_residuals_and_duality() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for &n in &[1usize, 4, 16, 60] {
        let a = stable(n, &mut rng);
        let b = rnd(n, 2, &mut rng);
        let c = rnd(3, n, &mut rng);
        let q = &b * b.transpose();
        let p = lyap(a.as_ref(), q.as_ref()).unwrap();
        let res = &a * &p + &p * a.transpose() + &q;
        let scale = 2.0 * a.norm_l2() * p.norm_l2() + q.norm_l2();
        assert!(res.norm_l2() <= res_bound(n) * scale, "n={n}");
        // H2 norm two ways: trace(C P Cᵀ) = trace(Bᵀ Wo B), Aᵀ Wo + Wo A + CᵀC = 0.
        // Both are backward stable; with sep ≥ 2.8 (see `stable`) the forward errors are at most
        // about c·n·ε·scale/sep, so the two traces agree to that level.
        let wo = lyap_t(a.as_ref(), (c.transpose() * &c).as_ref()).unwrap();
        let t1 = h2_norm(a.as_ref(), b.as_ref(), c.as_ref()).unwrap().powi(2);
        let t2 = (b.transpose() * &wo * &b)
            .diagonal()
            .column_vector()
            .iter()
            .sum::<f64>();
        let sc = (a.norm_l2() + 1.0) * (b.norm_l2() * c.norm_l2()).powi(2);
        assert!((t1 - t2).abs() <= res_bound(n) * sc, "n={n}: {t1} vs {t2}");
    }
}

#[test]
fn sylvester_and_discrete_lyapunov() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for &(n, m) in &[(3usize, 5usize), (20, 7)] {
        let a = stable(n, &mut rng);
        let b = stable(m, &mut rng);
        let c = rnd(n, m, &mut rng);
        let x = sylvester(a.as_ref(), b.as_ref(), c.as_ref()).unwrap();
        let res = &a * &x + &x * &b - &c;
        let scale = (a.norm_l2() + b.norm_l2()) * x.norm_l2() + c.norm_l2();
        assert!(res.norm_l2() <= res_bound(n.max(m)) * scale);
        // discrete: A/3 has spectral radius < 1
        let ad = Mat::from_fn(n, n, |i, j| a[(i, j)] / 3.0);
        let q = rnd(n, n, &mut rng);
        let q = &q * q.transpose();
        let p = dlyap(ad.as_ref(), q.as_ref()).unwrap();
        let res = &ad * &p * ad.transpose() - &p + &q;
        let scale = (ad.norm_l2().powi(2) + 1.0) * p.norm_l2() + q.norm_l2();
        assert!(res.norm_l2() <= res_bound(n) * scale);
    }
}

#[test]
fn covariance_of_unstable_system_is_refused() {
    let a = mat(&[&[0.5, 0.0], &[0.0, -1.0]]);
    let b = mat(&[&[1.0], &[1.0]]);
    assert!(covariance(a.as_ref(), b.as_ref(), s(1.0).as_ref()).is_err());
}

#[test]
fn scalar_kalman_closed_form() {
    // ẋ = a x + w, y = x + v: 2aP − P²/rn + qn = 0, P = rn(a + √(a² + qn/rn)), L = P/rn
    for &(a, qn, rn) in &[(1.0, 2.0, 0.5), (-3.0, 0.1, 1.0)] {
        let kf = kalman(
            s(a).as_ref(),
            s(1.0).as_ref(),
            s(1.0).as_ref(),
            s(qn).as_ref(),
            s(rn).as_ref(),
            None,
            &RiccatiSettings::default(),
        )
        .unwrap();
        let d: f64 = (a * a + qn / rn).sqrt();
        let p = if a >= 0.0 { rn * (a + d) } else { qn / (d - a) };
        let tol = kf.certificate.condition_estimate * res_bound(1);
        assert!((kf.p[(0, 0)] - p).abs() <= tol * p, "a={a}");
        assert!((kf.l[(0, 0)] - p / rn).abs() <= tol * p / rn);
        assert!(kf.estimator_eigenvalues[0].0 < 0.0);
    }
}

#[test]
fn zoh_of_double_integrator() {
    // Φ = [[1, h], [0, 1]], Γ = [h²/2, h]ᵀ exactly (nilpotent A: Padé is exact up to rounding)
    let a = mat(&[&[0.0, 1.0], &[0.0, 0.0]]);
    let b = mat(&[&[0.0], &[1.0]]);
    let h = 0.01;
    let (phi, gam) = c2d_zoh(a.as_ref(), b.as_ref(), h).unwrap();
    let tol = 10.0 * f64::EPSILON;
    assert!((phi[(0, 1)] - h).abs() <= tol && (phi[(0, 0)] - 1.0).abs() <= tol);
    assert!((gam[(0, 0)] - h * h / 2.0).abs() <= tol && (gam[(1, 0)] - h).abs() <= tol);
    // e^{A} e^{−A} = I for a random matrix: relative error ~ ε·‖A‖·cond(e^A) (Higham 2005)
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let m = rnd(6, 6, &mut rng);
    let e1 = expm(m.as_ref()).unwrap();
    let e2 = expm((-&m).as_ref()).unwrap();
    let i = &e1 * &e2;
    let kappa = e1.norm_l2() * e2.norm_l2();
    assert!(
        (&i - Mat::<f64>::identity(6, 6)).norm_l2() <= res_bound(6) * kappa * m.norm_l2().max(1.0)
    );
    // sampled weights are symmetric positive semidefinite for PSD continuous weights
    let (qd, rd, nd) = sampled_lqr_weights(
        a.as_ref(),
        b.as_ref(),
        Mat::<f64>::identity(2, 2).as_ref(),
        s(1.0).as_ref(),
        None,
        h,
    )
    .unwrap();
    let big = Mat::from_fn(3, 3, |i, j| match (i < 2, j < 2) {
        (true, true) => qd[(i, j)],
        (true, false) => nd[(i, 0)],
        (false, true) => nd[(j, 0)],
        _ => rd[(0, 0)],
    });
    assert!(min_eig(&big) >= -res_bound(3) * big.norm_l2());
}
