//! Hot kernels of the train model: events of the event-driven particle trains (the
//! throughput counts expected events per step, `N_Sigma dt / tau`, so criterion reports
//! time per event), and one step of the stochastic train continuum per train.

use ar_core::seed;
use ar_particles::trains::{EndReservoir, Trains};
use ar_spde::train::{TrainContinuum, TrainEdge};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::hint::black_box;

const PER_TRAIN: u64 = 100;

fn events(c: &mut Criterion) {
    let mut group = c.benchmark_group("train_events");
    for trains in [10usize, 100, 1000] {
        let v: Vec<f64> = (0..trains)
            .map(|i| -1.0 + 2.0 * (i + 1) as f64 / (trains + 1) as f64)
            .collect();
        let mut t = Trains::new(vec![PER_TRAIN; trains], v, 1.0).unwrap();
        let mut rng = seed::stream(1, 0, seed::Component::Particles);
        let (l, r) = (
            EndReservoir {
                passengers: PER_TRAIN,
                velocity: -1.0,
            },
            EndReservoir {
                passengers: PER_TRAIN,
                velocity: 1.0,
            },
        );
        let dt = 0.025;
        let n_sigma = (trains as u64 + 2) * PER_TRAIN;
        group.throughput(Throughput::Elements((n_sigma as f64 * dt) as u64));
        group.bench_function(BenchmarkId::new("trains", trains), |b| {
            b.iter(|| black_box(t.step(l, r, dt, &mut rng)))
        });
    }
    group.finish();
}

fn continuum(c: &mut Criterion) {
    let mut group = c.benchmark_group("train_continuum_step");
    for trains in [20usize, 1000] {
        let n = vec![PER_TRAIN as f64; trains];
        let p = vec![0.0; trains];
        let mut block = TrainContinuum::new(n, p, 1.0, 0.025, vec![true; trains + 1]).unwrap();
        let mut rng = seed::stream(2, 0, seed::Component::Continuum);
        let l = TrainEdge::Platform {
            passengers: PER_TRAIN as f64,
            velocity: -1.0,
        };
        let r = TrainEdge::Platform {
            passengers: PER_TRAIN as f64,
            velocity: 1.0,
        };
        group.throughput(Throughput::Elements(trains as u64));
        group.bench_function(BenchmarkId::new("stochastic", trains), |b| {
            b.iter(|| black_box(block.step(l, r, &mut rng)))
        });
    }
    group.finish();
}

criterion_group!(benches, events, continuum);
criterion_main!(benches);
