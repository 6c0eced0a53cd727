//! The small hybrid of `configs/perf/small-hybrid.toml` (100 cells, Gaussian walkers in
//! cells 1..22 at 14 per cell, about 310 walkers, stochastic explicit continuum beyond,
//! `lambda = 0.025`): one hybrid step, the walker step alone at that size, and the driver
//! with every step sampled against almost none (the difference is the per-sample cost of
//! the default observers at `M = 100`).

use ar_benches::small_hybrid as system;
use ar_core::ParticleMethod;
use ar_coupling::{diffusion::DiffusionRun, Simulation, Streams};
use ar_driver::{Driver, Plan};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;

fn hybrid_step(c: &mut Criterion) {
    let sys = system();
    let mut g = c.benchmark_group("small_hybrid_step_m100");
    g.throughput(Throughput::Elements(1));
    let mut run = DiffusionRun::new(&sys, 1, 0).unwrap();
    let mut rngs = Streams::new(1, 0);
    // Past the start-up transient (storage order no longer sorted by position).
    for _ in 0..20_000 {
        run.step(&mut rngs);
    }
    g.bench_function("gaussian_stochastic_explicit", |b| {
        b.iter(|| run.step(&mut rngs))
    });
    g.finish();
}

fn walker_step(c: &mut Criterion) {
    let (mut w, rho, mut rng) = ar_benches::small_walkers();
    let mut g = c.benchmark_group("gaussian_walkers_step_small");
    g.throughput(Throughput::Elements(w.total()));
    g.bench_function(format!("{}", w.total()), |b| {
        b.iter(|| black_box(w.step(rho, rho, &mut rng)))
    });
    g.finish();
}

fn driver(c: &mut Criterion) {
    let sys = system();
    let steps = 1 << 15;
    let mut g = c.benchmark_group("small_hybrid_driver_m100");
    g.throughput(Throughput::Elements(steps));
    g.sample_size(20);
    for (name, every) in [("sample_every_step", 1), ("sample_every_4096", 4096)] {
        let plan = Plan::default()
            .with_threads(1)
            .with_steps(steps)
            .with_sample_every(every);
        g.bench_function(name, |b| {
            b.iter(|| {
                let d = Driver::new(plan.clone()).unwrap();
                let f = d.run(|seed, r| DiffusionRun::new(&sys, seed, r)).unwrap();
                f.into_finished().unwrap().result.balances[0].current
            })
        });
    }
    g.finish();
}

criterion_group!(benches, hybrid_step, walker_step, driver);
criterion_main!(benches);
