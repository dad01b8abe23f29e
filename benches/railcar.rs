//! Criterion: the 7-DOF pneumatic closed loop on the nonlinear plant, in simulated seconds per
//! wall second (one core): 10 s of the Fig 7 test-plant run (vertical 1 Hz, 5 mm) with the
//! sampled LQR, RK4 at a quarter of the 16.7 ms control period.
// the binary's allocator (see Cargo.toml), so that the times are those of the command line
#[cfg(feature = "mimalloc")]
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use criterion::{criterion_group, criterion_main, Criterion};
use skyhook::sim::railcar::{run_sine, Channel, RailcarPlant};

fn bench(c: &mut Criterion) {
    let spec = skyhook::model::spec::load_spec("models/sasaki-pneumatic.spec.json").unwrap();
    let s = skyhook::synth::synthesize(&spec).unwrap();
    let ss = &s.problem.ss;
    let plant = RailcarPlant::new(
        &s.problem.vehicle,
        ss,
        skyhook::synth::assembly_options(&spec).pneumatic_inputs,
    );
    let ctl = skyhook::sim::validation::controller_of(&s);
    let dt = s.sampled.as_ref().unwrap().period / 4.0;
    let mut g = c.benchmark_group("railcar");
    g.sample_size(10);
    g.bench_function("pneumatic closed loop, 10 simulated s", |b| {
        b.iter(|| {
            run_sine(
                &plant,
                &ctl,
                ss.b.ncols(),
                Channel::Vertical,
                5e-3,
                2.0 * std::f64::consts::PI,
                10.0,
                dt,
                None,
                [Some(0), Some(1), Some(2)],
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
