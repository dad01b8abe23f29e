//! Frequency sweep: 1000 frequencies of a 17-state, 5-input, 6-output model scaled like a
//! vehicle (seeded random stable system, poles between 0.5 and 15 Hz), by Laub's Hessenberg
//! method (`skyhook::analysis::frequency_response`). python-control takes about 11 ms for this
//! size (figure from the project brief, not measured here).
// the binary's allocator (see Cargo.toml), so that the times are those of the command line
#[cfg(feature = "mimalloc")]
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use criterion::{criterion_group, criterion_main, Criterion};
use faer::linalg::solvers::Solve;
use faer::Mat;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::TAU;
use std::hint::black_box;

/// A = T Λ T⁻¹ with Λ block-diagonal real modal form: 8 damped pairs and one real pole, natural
/// frequencies 0.5–15 Hz, damping 5–40 %; T = I + 0.3·random (well conditioned, dense).
fn vehicle_like(seed: u64) -> (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>) {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    let n = 17;
    let mut lam = Mat::<f64>::zeros(n, n);
    for p in 0..8 {
        let w = TAU * r.random_range(0.5..15.0);
        let z: f64 = r.random_range(0.05..0.4);
        let (re, im) = (-z * w, w * (1.0 - z * z).sqrt());
        let i = 2 * p;
        lam[(i, i)] = re;
        lam[(i + 1, i + 1)] = re;
        lam[(i, i + 1)] = im;
        lam[(i + 1, i)] = -im;
    }
    lam[(16, 16)] = -TAU * r.random_range(0.5..15.0);
    let t = Mat::from_fn(n, n, |i, j| {
        f64::from(i == j) + 0.3 * r.random_range(-1.0..1.0)
    });
    let tl = &t * &lam;
    // A = (T Λ) T⁻¹: solve Tᵀ Aᵀ = (T Λ)ᵀ.
    let at = t
        .transpose()
        .to_owned()
        .partial_piv_lu()
        .solve(tl.transpose().to_owned());
    let a = at.transpose().to_owned();
    let b = Mat::from_fn(n, 5, |_, _| r.random_range(-1.0..1.0));
    let c = Mat::from_fn(6, n, |_, _| r.random_range(-1.0..1.0));
    (a, b, c, Mat::zeros(6, 5))
}

fn bench(c: &mut Criterion) {
    let (a, b, cm, d) = vehicle_like(0);
    let omegas: Vec<f64> = (0..1000)
        .map(|k| TAU * 10f64.powf(-1.0 + 2.7 * k as f64 / 999.0))
        .collect();
    let mut g = c.benchmark_group("freqresp");
    g.bench_function("n17_m5_p6_1000pts", |bch| {
        bch.iter(|| {
            skyhook::analysis::frequency_response(black_box(&a), &b, &cm, &d, black_box(&omegas))
                .unwrap()
        })
    });
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    g.bench_function("n17_m5_p6_1000pts_1thread", |bch| {
        bch.iter(|| {
            one.install(|| {
                skyhook::analysis::frequency_response(
                    black_box(&a),
                    &b,
                    &cm,
                    &d,
                    black_box(&omegas),
                )
                .unwrap()
            })
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
