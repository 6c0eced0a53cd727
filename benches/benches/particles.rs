//! Hot kernels of `ar-particles`: one Gaussian-walker step per walker, one lattice-walker
//! step per cell; and the same with walls and reactions.

use ar_core::{seed, Boundary, Fill, ParticleMethod, Reactions};
use ar_particles::{GaussianWalkers, LatticeWalkers, WalkerParams};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::hint::black_box;

/// `cells` cells on `[0, 1]`, `D = 1`, `lambda = 0.025` (the article's step).
fn params(cells: usize) -> WalkerParams {
    let dx = 1.0 / cells as f64;
    WalkerParams {
        cells,
        dx,
        diffusion: 1.0,
        dt: 0.025 * dx * dx,
        left_fill: Fill::Poisson,
        right_fill: Fill::Poisson,
        ..WalkerParams::default()
    }
}

fn gaussian(c: &mut Criterion) {
    let mut group = c.benchmark_group("gaussian_walkers_step");
    // ~2e5 walkers at equilibrium: 100 cells of 2000 walkers, reservoirs at the same density.
    let p = params(100);
    let rho = 2000.0 / p.dx;
    let mut rng = seed::stream(1, 0, seed::Component::Particles);
    let mut w = GaussianWalkers::new(p, &vec![rho; p.cells], Fill::Poisson, &mut rng).unwrap();
    group.throughput(Throughput::Elements(w.total()));
    group.bench_function(BenchmarkId::from_parameter(w.total()), |b| {
        b.iter(|| black_box(w.step(rho, rho, &mut rng)))
    });
    group.finish();
}

fn lattice(c: &mut Criterion) {
    let mut group = c.benchmark_group("lattice_walkers_cell_step");
    let p = params(100);
    for per_cell in [10.0, 1000.0, 100_000.0] {
        let rho = per_cell / p.dx;
        let mut rng = seed::stream(2, 0, seed::Component::Particles);
        let mut w = LatticeWalkers::new(p, &vec![rho; p.cells], Fill::Poisson, &mut rng).unwrap();
        group.throughput(Throughput::Elements(p.cells as u64));
        group.bench_function(BenchmarkId::new("walkers_per_cell", per_cell), |b| {
            b.iter(|| black_box(w.step(rho, rho, &mut rng)))
        });
    }
    group.finish();
}

/// Walls at both ends and reactions at equilibrium: `k1 / k2` walkers per unit length, so
/// the counts stay at `per_cell`; `k2 dt = 1e-3` (a death every thousand steps per walker).
fn walled_reacting(mut p: WalkerParams, per_cell: f64) -> WalkerParams {
    p.left_boundary = Boundary::Wall;
    p.right_boundary = Boundary::Wall;
    let k2 = 1e-3 / p.dt;
    p.reactions = Reactions {
        creation: k2 * per_cell / p.dx,
        degradation: k2,
    };
    p
}

fn gaussian_bounds(c: &mut Criterion) {
    let mut group = c.benchmark_group("gaussian_walkers_step_walls");
    let base = params(100);
    for (name, p) in [
        (
            "walls",
            WalkerParams {
                left_boundary: Boundary::Wall,
                right_boundary: Boundary::Wall,
                ..base
            },
        ),
        ("walls_reactions", walled_reacting(base, 2000.0)),
    ] {
        let rho = 2000.0 / p.dx;
        let mut rng = seed::stream(1, 0, seed::Component::Particles);
        let mut w = GaussianWalkers::new(p, &vec![rho; p.cells], Fill::Poisson, &mut rng).unwrap();
        group.throughput(Throughput::Elements(w.total()));
        group.bench_function(BenchmarkId::new(name, w.total()), |b| {
            b.iter(|| black_box(w.step(rho, rho, &mut rng)))
        });
    }
    group.finish();
}

fn lattice_bounds(c: &mut Criterion) {
    let mut group = c.benchmark_group("lattice_walkers_cell_step_reactions");
    for per_cell in [10.0, 1000.0, 100_000.0] {
        let p = walled_reacting(params(100), per_cell);
        let rho = per_cell / p.dx;
        let mut rng = seed::stream(2, 0, seed::Component::Particles);
        let mut w = LatticeWalkers::new(p, &vec![rho; p.cells], Fill::Poisson, &mut rng).unwrap();
        group.throughput(Throughput::Elements(p.cells as u64));
        group.bench_function(BenchmarkId::new("walkers_per_cell", per_cell), |b| {
            b.iter(|| black_box(w.step(rho, rho, &mut rng)))
        });
    }
    group.finish();
}

criterion_group!(benches, gaussian, lattice, gaussian_bounds, lattice_bounds);
criterion_main!(benches);
