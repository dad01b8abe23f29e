//! Simulator speed on the thesis cases, in simulated seconds per wall second (criterion's
//! "elements/s" with one element per simulated second). Short CI profile: 10 samples, 3 s.
// the binary's allocator (see Cargo.toml), so that the times are those of the command line
#[cfg(feature = "mimalloc")]
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use skyhook::sim::{load_case, simulate};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("sim_thesis");
    g.sample_size(10)
        .measurement_time(std::time::Duration::from_secs(3));
    for (name, file, step) in [
        (
            "active-baseline RK4 0.5 ms",
            "models/cases/active-baseline.json",
            5e-4,
        ),
        (
            "active-baseline RK4 1 ms",
            "models/cases/active-baseline.json",
            1e-3,
        ),
        ("passive RK4 0.5 ms", "models/cases/passive.json", 5e-4),
        (
            "semi-active-1000 RK4 0.5 ms",
            "models/cases/semi-active-1000.json",
            5e-4,
        ),
    ] {
        let mut case = load_case(file).expect("case file");
        case.settings.step = step;
        g.throughput(Throughput::Elements(case.settings.duration as u64));
        g.bench_function(name, |b| {
            b.iter(|| simulate(black_box(&case.plant), black_box(&case.settings)).expect("run"))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
