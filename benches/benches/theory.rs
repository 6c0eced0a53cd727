//! Discrete Lyapunov solves `C = A C A^T + S` at n = 100, 400, 1000 (single thread):
//! the symmetric path on the explicit diffusion map `A = I + lambda Lap` (spectral radius
//! `1 - O(lambda / n^2)`, the hardest realistic case), and the general path on the
//! non-symmetric one-step map of a lattice-walker / stochastic-PDE hybrid with refluxing
//! (`substeps = 2`, continuum `lambda = 0.025`).
//!
//! The post-processing of a theory, on the equilibrium hybrid of `arsim theory` (lattice
//! walkers in the left half, stochastic explicit continuum, `rho = 1000`, `lambda = 0.025`):
//! the structure factor of one covariance by `StructureFactor` (and, at n = 400, by the
//! direct double sum per mode it replaced); a run's measured structure factor with its
//! batch-means error over 32 batch covariances; lags `A^k C` at k = 1, 10, 100, 1000;
//! expected periodograms (3 modes x 12 frequencies, L = 4096); and the whole
//! `ar_theory::moments` at n = 1000.

use ar_benches::{explicit_map, refluxing_hybrid_step};
use ar_core::stats::CovarianceStats;
use ar_core::system::{
    ContinuumKind, Coupling, DiffusionSystem, Layout, ParticleKind, Scheme, System,
};
use ar_core::{Fill, Grid};
use ar_theory::{lyapunov, StructureFactor};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use faer::Mat;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("discrete_lyapunov");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    for n in [100usize, 400, 1000] {
        let lam = 0.025;
        let a = Mat::from_fn(n, n, |i, j| match i.abs_diff(j) {
            0 => 1.0 - 2.0 * lam,
            1 => lam,
            _ => 0.0,
        });
        let s = Mat::from_fn(n, n, |i, j| if i == j { 1.0 } else { 0.0 });
        g.bench_with_input(BenchmarkId::new("symmetric", n), &n, |b, _| {
            b.iter(|| lyapunov::discrete_symmetric(a.as_ref(), s.as_ref()).unwrap())
        });
        let step = refluxing_hybrid_step(n);
        g.bench_with_input(BenchmarkId::new("general", n), &n, |b, _| {
            b.iter(|| lyapunov::discrete_general(step.a.as_ref(), step.sigma.as_ref()).unwrap())
        });
    }
    g.finish();
}

/// The equilibrium hybrid of `arsim theory` at `n` cells.
fn equilibrium(n: usize) -> DiffusionSystem {
    let grid = Grid::new(n, 1.0).unwrap();
    let dx = grid.dx();
    DiffusionSystem {
        grid,
        diffusion: 1.0,
        left_density: 1000.0,
        right_density: 1000.0,
        dt: 0.025 * dx * dx,
        layout: Layout {
            particle: ParticleKind::LatticeWalkers,
            continuum: ContinuumKind::Stochastic,
            scheme: Scheme::Explicit,
            particle_cells: 0..n / 2,
            noisy_faces: None,
            handshake: Fill::Poisson,
            reservoir: Fill::Poisson,
            coupling: Coupling::ParticlesFirst,
            substeps: 1,
        },
        boundaries: Default::default(),
        initial_density: None,
        reactions: Default::default(),
    }
}

/// `sum_k phi_k^T C phi_k` mode by mode, as the structure factor was computed before the
/// transform (`2 M^3` flops).
fn direct_structure_factor(m: usize, cov: &[f64]) -> Vec<f64> {
    (1..=m)
        .map(|k| {
            let phi = ar_core::sine_mode(m, k);
            (0..m)
                .map(|i| phi[i] * (0..m).map(|j| cov[i * m + j] * phi[j]).sum::<f64>())
                .sum()
        })
        .collect()
}

/// Statistics of `batches` batches of 4 samples of `m` correlated cells.
fn measured(m: usize, batches: u64) -> CovarianceStats {
    let mut st = CovarianceStats::new(m, 4);
    let mut seed = 1u64;
    let mut x = vec![0.0; m];
    for _ in 0..4 * batches {
        for (i, xi) in x.iter_mut().enumerate() {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
            *xi = 0.5 * *xi + u + 1e-3 * i as f64;
        }
        st.push(&x);
    }
    st.finish();
    st
}

fn post_processing(c: &mut Criterion) {
    let mut g = c.benchmark_group("theory_post");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    for n in [400usize, 2000] {
        let th = ar_theory::diffusion::diffusion(&equilibrium(n)).unwrap();
        g.throughput(Throughput::Elements(n as u64));
        if n == 400 {
            g.bench_with_input(
                BenchmarkId::new("structure_factor_direct", n),
                &n,
                |b, _| b.iter(|| direct_structure_factor(n, &th.cov)),
            );
        }
        let sf = StructureFactor::new(n);
        g.bench_with_input(BenchmarkId::new("structure_factor", n), &n, |b, _| {
            b.iter(|| sf.of(&th.cov))
        });
        let st = measured(n, 32);
        g.bench_with_input(
            BenchmarkId::new("measured_structure_factor_32_batches", n),
            &n,
            |b, _| {
                b.iter(|| {
                    // As `arsim run` does (ar_cli::theory::measured_structure_factor).
                    let sf = StructureFactor::new(n);
                    let total = st.total();
                    let value = sf.of_fn(|i, j| total.cov(i, j));
                    let err = st.batch_errors(n, |m| sf.of_fn(|i, j| m.cov(i, j)));
                    (value, err)
                })
            },
        );
        if n == 400 {
            g.bench_with_input(BenchmarkId::new("lags_1_10_100_1000", n), &n, |b, _| {
                b.iter(|| th.lags(&[1, 10, 100, 1000]).unwrap())
            });
            let freqs: Vec<usize> = (0..12).map(|e| 1 << e).collect();
            g.bench_with_input(
                BenchmarkId::new("periodograms_3x12_l4096", n),
                &n,
                |b, _| b.iter(|| th.expected_periodograms(&[1, 2, 5], &freqs, 4096).unwrap()),
            );
        }
    }
    let n = 1000;
    let sys = System::Diffusion(equilibrium(n));
    let request = ar_theory::Request::default();
    g.throughput(Throughput::Elements(n as u64));
    g.bench_with_input(BenchmarkId::new("moments", n), &n, |b, _| {
        b.iter(|| ar_theory::moments(&sys, &request).unwrap())
    });
    g.finish();
}

/// The Lyapunov paths on 1 and 2 threads (`lyapunov::*_with`, the same bits for any thread
/// count): the dense products and the solves with `V` split by output columns; the
/// eigendecompositions stay on one thread. One solve per iteration at n = 1000 (the large
/// sizes of docs/performance.md, n = 2000 and 4000, are timed once each by the `scaling`
/// binary: `cargo run --release -p ar-benches --bin scaling -- lyapunov`).
fn lyapunov_scaling(c: &mut Criterion) {
    let mut g = c.benchmark_group("lyapunov_scaling");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(5));
    let n = 1000;
    let (a, s) = explicit_map(n);
    let step = refluxing_hybrid_step(n);
    for threads in [1usize, 2] {
        g.bench_with_input(
            BenchmarkId::new(format!("symmetric_{threads}_threads"), n),
            &n,
            |b, _| {
                b.iter(|| {
                    lyapunov::discrete_symmetric_with(a.as_ref(), s.as_ref(), threads).unwrap()
                })
            },
        );
        g.bench_with_input(
            BenchmarkId::new(format!("general_{threads}_threads"), n),
            &n,
            |b, _| {
                b.iter(|| {
                    lyapunov::discrete_general_with(step.a.as_ref(), step.sigma.as_ref(), threads)
                        .unwrap()
                })
            },
        );
    }
    g.finish();
}

criterion_group!(benches, bench, post_processing, lyapunov_scaling);
criterion_main!(benches);
