//! Covariance accumulation and whole hybrid steps.

use ar_core::stats::{CovarianceStats, Moments};
use ar_core::system::{ContinuumKind, Coupling, DiffusionSystem, Layout, ParticleKind, Scheme};
use ar_core::{Fill, Grid};
use ar_coupling::{diffusion::DiffusionRun, Simulation, Streams};
use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use rand::Rng;

fn covariance(c: &mut Criterion) {
    let m = 100;
    let mut rng = ar_core::seed::stream(1, 0, ar_core::seed::Component::Other(0));
    let samples: Vec<Vec<f64>> = (0..1024)
        .map(|_| (0..m).map(|_| rng.random::<f64>()).collect())
        .collect();
    let mut g = c.benchmark_group("covariance_m100");
    g.throughput(Throughput::Elements(samples.len() as u64));
    g.bench_function("blocked_push", |b| {
        b.iter_batched_ref(
            || CovarianceStats::new(m, 1 << 30),
            |s| {
                for x in &samples {
                    s.push(x);
                }
                s.finish();
            },
            BatchSize::LargeInput,
        )
    });
    g.bench_function("rank1_welford", |b| {
        b.iter_batched_ref(
            || Moments::new(m),
            |s| {
                for x in &samples {
                    s.push(x);
                }
            },
            BatchSize::LargeInput,
        )
    });
    g.finish();
}

/// The blocked push at sizes where the block no longer fits in L2 (two 64-sample blocks a
/// call): the column panels of the kernel.
fn covariance_large(c: &mut Criterion) {
    let mut g = c.benchmark_group("covariance_large");
    g.sample_size(10);
    for m in [2000usize, 5000] {
        let mut rng = ar_core::seed::stream(1, 0, ar_core::seed::Component::Other(0));
        let samples: Vec<Vec<f64>> = (0..128)
            .map(|_| (0..m).map(|_| rng.random::<f64>()).collect())
            .collect();
        let mut stats = CovarianceStats::new(m, 1 << 30);
        g.throughput(Throughput::Elements(samples.len() as u64));
        g.bench_function(format!("blocked_push/{m}"), |b| {
            b.iter(|| {
                for x in &samples {
                    stats.push(x);
                }
            })
        });
    }
    g.finish();
}

fn system(
    particle: ParticleKind,
    continuum: ContinuumKind,
    scheme: Scheme,
    coupling: Coupling,
    k: usize,
) -> DiffusionSystem {
    let grid = Grid::new(20, 1.0).unwrap();
    DiffusionSystem {
        grid,
        diffusion: 1.0,
        left_density: 1000.0,
        right_density: 1000.0,
        dt: 0.025 * grid.dx() * grid.dx(),
        layout: Layout {
            particle,
            continuum,
            scheme,
            particle_cells: 0..10,
            noisy_faces: None,
            handshake: Fill::Poisson,
            reservoir: Fill::Poisson,
            coupling,
            substeps: k,
        },
        boundaries: Default::default(),
        initial_density: None,
        reactions: Default::default(),
    }
}

fn hybrid_steps(c: &mut Criterion) {
    let mut g = c.benchmark_group("hybrid_step_m20");
    g.throughput(Throughput::Elements(20));
    let cases = [
        (
            "lattice_stochastic_explicit",
            system(
                ParticleKind::LatticeWalkers,
                ContinuumKind::Stochastic,
                Scheme::Explicit,
                Coupling::ParticlesFirst,
                1,
            ),
        ),
        (
            "lattice_deterministic_explicit",
            system(
                ParticleKind::LatticeWalkers,
                ContinuumKind::Deterministic,
                Scheme::Explicit,
                Coupling::ParticlesFirst,
                1,
            ),
        ),
        (
            "lattice_stochastic_cn_reflux_k4",
            system(
                ParticleKind::LatticeWalkers,
                ContinuumKind::Stochastic,
                Scheme::CrankNicolson,
                Coupling::Reflux,
                4,
            ),
        ),
        (
            "gaussian_stochastic_explicit",
            system(
                ParticleKind::GaussianWalkers,
                ContinuumKind::Stochastic,
                Scheme::Explicit,
                Coupling::ParticlesFirst,
                1,
            ),
        ),
    ];
    // Half-stochastic (Figure 3b's stand-in): noise only on the faces next to the particles.
    let mut half = system(
        ParticleKind::LatticeWalkers,
        ContinuumKind::Stochastic,
        Scheme::Explicit,
        Coupling::ParticlesFirst,
        1,
    );
    half.layout.noisy_faces = Some(11);
    let cases = cases
        .into_iter()
        .chain([("lattice_half_stochastic_explicit", half)]);
    for (name, sys) in cases {
        let mut run = DiffusionRun::new(&sys, 1, 0).unwrap();
        let mut rngs = Streams::new(1, 0);
        g.bench_function(name, |b| b.iter(|| run.step(&mut rngs)));
    }
    g.finish();
}

criterion_group!(benches, covariance, covariance_large, hybrid_steps);
criterion_main!(benches);
