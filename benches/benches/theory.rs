//! Discrete Lyapunov solves `C = A C A^T + S` at n = 100, 400, 1000 (single thread):
//! the symmetric path on the explicit diffusion map `A = I + lambda Lap` (spectral radius
//! `1 - O(lambda / n^2)`, the hardest realistic case), and the general path on the
//! non-symmetric one-step map of a lattice-walker / stochastic-PDE hybrid with refluxing
//! (`substeps = 2`, continuum `lambda = 0.025`).

use ar_core::system::{ContinuumKind, Coupling, DiffusionSystem, Layout, ParticleKind, Scheme};
use ar_core::{Fill, Grid};
use ar_theory::lyapunov;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use faer::Mat;
use std::time::Duration;

fn hybrid(n: usize) -> ar_theory::LinearStep {
    let grid = Grid::new(n, 1.0).unwrap();
    let dx = grid.dx();
    let sys = DiffusionSystem {
        grid,
        diffusion: 1.0,
        left_density: 1000.0,
        right_density: 500.0,
        dt: 0.0125 * dx * dx,
        layout: Layout {
            particle: ParticleKind::LatticeWalkers,
            continuum: ContinuumKind::Stochastic,
            scheme: Scheme::Explicit,
            particle_cells: 0..n / 2,
            noisy_faces: None,
            handshake: Fill::Poisson,
            reservoir: Fill::Poisson,
            coupling: Coupling::Reflux,
            substeps: 2,
        },
        boundaries: Default::default(),
        initial_density: None,
        reactions: Default::default(),
    };
    ar_theory::diffusion::diffusion(&sys).unwrap().step.unwrap()
}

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
        let step = hybrid(n);
        g.bench_with_input(BenchmarkId::new("general", n), &n, |b, _| {
            b.iter(|| lyapunov::discrete_general(step.a.as_ref(), step.sigma.as_ref()).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
