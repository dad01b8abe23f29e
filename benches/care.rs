//! CARE solve time on seeded random stabilisable systems (`control::benchmarks::random_care`),
//! n = 17, 50, 100, 200, 400 with m ≈ n/6. Short profile: 10 samples.
// the binary's allocator (see Cargo.toml), so that the times are those of the command line
#[cfg(feature = "mimalloc")]
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use skyhook::control::benchmarks::random_care;
use skyhook::control::{solve_care, RiccatiSettings};
use std::hint::black_box;
use std::time::Duration;

fn bench_care(c: &mut Criterion) {
    let mut g = c.benchmark_group("care");
    g.sample_size(10);
    g.warm_up_time(Duration::from_millis(500));
    for &n in &[17usize, 50, 100, 200, 400] {
        let m = (n / 6).max(1);
        let p = random_care(n, m, 2024);
        g.measurement_time(Duration::from_secs(if n >= 200 { 3 } else { 2 }));
        for (label, est) in [("with_condition", true), ("no_condition", false)] {
            let s = RiccatiSettings {
                estimate_condition: est,
                ..Default::default()
            };
            g.bench_with_input(BenchmarkId::new(label, n), &p, |bch, p| {
                bch.iter(|| {
                    solve_care(
                        black_box(p.a.as_ref()),
                        p.b.as_ref(),
                        p.q.as_ref(),
                        p.r.as_ref(),
                        None,
                        &s,
                    )
                    .expect("random stabilisable system")
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench_care);
criterion_main!(benches);
