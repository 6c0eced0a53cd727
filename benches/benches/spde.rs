//! Hot kernels of `ar-spde`: one continuum diffusion step, reported per cell
//! (`Throughput::Elements(cells)`), at M = 100 and 1000 cells.

use ar_core::system::Scheme;
use ar_core::{seed, ContinuumMethod, Edge};
use ar_spde::{Diffusion, DiffusionParams};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::hint::black_box;

/// Density at the reservoirs and in the initial state: 1000 particles per cell.
const PER_CELL: f64 = 1000.0;

/// `cells` cells on `[0, 1]`, `D = 1`, `dt = lambda dx^2`.
fn block(cells: usize, lambda: f64, scheme: Scheme, stochastic: bool) -> (Diffusion, f64) {
    let dx = 1.0 / cells as f64;
    let dt = lambda * dx * dx;
    let p = if stochastic {
        DiffusionParams::stochastic(cells, dx, 1.0, dt, scheme)
    } else {
        DiffusionParams::deterministic(cells, dx, 1.0, dt, scheme)
    };
    let rho = PER_CELL / dx;
    (
        Diffusion::new(p, &vec![rho; cells]).expect("valid block"),
        rho,
    )
}

fn bench(c: &mut Criterion, name: &str, lambda: f64, scheme: Scheme, stochastic: bool) {
    let mut group = c.benchmark_group(name);
    for cells in [100, 1000] {
        let (mut d, rho) = block(cells, lambda, scheme, stochastic);
        let mut rng = seed::stream(1, 0, seed::Component::Continuum);
        let edge = Edge::Density(rho);
        group.throughput(Throughput::Elements(cells as u64));
        group.bench_function(BenchmarkId::from_parameter(cells), |b| {
            b.iter(|| black_box(d.step(edge, edge, &mut rng)))
        });
    }
    group.finish();
}

fn explicit_stochastic(c: &mut Criterion) {
    // The article's step, lambda = 0.025.
    bench(
        c,
        "spde_explicit_stochastic_step",
        0.025,
        Scheme::Explicit,
        true,
    );
}

fn crank_nicolson_deterministic(c: &mut Criterion) {
    bench(
        c,
        "spde_crank_nicolson_deterministic_step",
        0.5,
        Scheme::CrankNicolson,
        false,
    );
}

fn crank_nicolson_stochastic(c: &mut Criterion) {
    bench(
        c,
        "spde_crank_nicolson_stochastic_step",
        0.5,
        Scheme::CrankNicolson,
        true,
    );
}

criterion_group!(
    benches,
    explicit_stochastic,
    crank_nicolson_deterministic,
    crank_nicolson_stochastic
);
criterion_main!(benches);
