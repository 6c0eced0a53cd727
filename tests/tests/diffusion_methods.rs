//! Single methods against exact theory (release mode): the fluctuating PDE with both
//! schemes, lattice and Gaussian walkers, the deterministic PDE.
//!
//! Every threshold: family-wise false-positive rate `ALPHA = 1e-3` per test, Bonferroni over
//! its comparisons, Student-t with the batch count's degrees of freedom, batch-means errors.

use ar_core::system::{ContinuumKind as C, ParticleKind as P, Scheme};
use ar_validation::*;

// 32 batches, each at least ~25 relaxation times of the slowest mode (1/(4 lambda
// sin^2(pi/(2(M+1)))) ~ 1800 steps here): shorter batches underestimate the error of the
// means by a few per cent (the batch-means bias ~ tau/b), which a seed sweep showed as
// too many |z| near the threshold. Student-t with 31 degrees of freedom covers the
// remaining uncertainty of the error estimate.
const BATCHES: u64 = 32;

fn run(
    sys: &ar_core::system::DiffusionSystem,
    seed: u64,
    steps: u64,
    every: u64,
) -> ar_core::stats::CovarianceStats {
    let seed = ar_validation::seed(seed);
    measure(sys, seed, 20_000, steps, every, BATCHES)
}

/// Pooled variance ratio `mean_i var_i / (rho/dx)` over cells, with its batch error.
fn pooled_ratio(stats: &ar_core::stats::CovarianceStats, reference: f64) -> Check {
    let m = stats.dim();
    let f = |b: &ar_core::stats::Moments| {
        (0..m).map(|i| b.cov(i, i)).sum::<f64>() / m as f64 / reference
    };
    Check {
        label: "pooled var / (rho/dx)".into(),
        value: f(&stats.total()),
        err: stats.batch_error(f),
        theory: 1.0,
    }
}

fn explicit_equilibrium(lambda: f64, seed: u64, steps: u64) {
    let mut sys = diffusion_system(P::None, C::Stochastic, Scheme::Explicit, 0..0);
    sys.dt = lambda * sys.grid.dx().powi(2);
    let th = ar_theory::diffusion::diffusion(&sys).expect("theory");
    let stats = run(&sys, seed, steps, 2);
    let checks = moment_checks(&stats, &th.mean, &th.cov, true);
    assert_agrees(
        &format!("explicit stochastic PDE, lambda = {lambda}"),
        &checks,
        stats.batches().len(),
    );
    // The excess over rho/dx is resolved: the pooled ratio differs from 1 by far more than
    // its error, and matches the theory's pooled ratio.
    let rdx = 1000.0 / sys.grid.dx();
    let mut pooled = pooled_ratio(&stats, rdx);
    let m = stats.dim();
    pooled.theory = (0..m).map(|i| th.cov[i * m + i]).sum::<f64>() / m as f64 / rdx;
    eprintln!(
        "  pooled ratio {:.5} +- {:.5}, theory {:.5}",
        pooled.value, pooled.err, pooled.theory
    );
    let thr = threshold(ALPHA, 1, stats.batches().len());
    assert!(
        pooled.z().abs() < thr,
        "pooled ratio disagrees with theory: z = {}",
        pooled.z()
    );
    let naive = (pooled.value - 1.0) / pooled.err;
    assert!(
        naive > thr,
        "the excess over rho/dx is not resolved: z = {naive}"
    );
    // Cell by cell, the naive reference rho/dx would fail the same test.
    let naive_cov: Vec<f64> = (0..m * m)
        .map(|k| if k / m == k % m { rdx } else { 0.0 })
        .collect();
    let naive_checks = moment_checks(&stats, &th.mean, &naive_cov, true);
    let (worst, thr) = report(
        "  same run against rho/dx (must fail)",
        &naive_checks,
        stats.batches().len(),
    );
    assert!(
        worst > thr,
        "rho/dx was not rejected: max |z| {worst} <= {thr}"
    );
}

#[test]
fn explicit_pde_equilibrium_excess_at_lambda_0_025() {
    explicit_equilibrium(0.025, 11, 12_000_000);
}

#[test]
fn explicit_pde_equilibrium_excess_at_lambda_0_1() {
    explicit_equilibrium(0.1, 12, 4_000_000);
}

#[test]
fn crank_nicolson_pde_is_poisson_and_uncorrelated() {
    for (lambda, seed) in [(0.025, 21), (2.0, 22)] {
        let mut sys = diffusion_system(P::None, C::Stochastic, Scheme::CrankNicolson, 0..0);
        sys.dt = lambda * sys.grid.dx().powi(2);
        let th = ar_theory::diffusion::diffusion(&sys).expect("theory");
        let rdx = 1000.0 / sys.grid.dx();
        let m = sys.grid.cells;
        for i in 0..m {
            assert!(
                (th.cov[i * m + i] / rdx - 1.0).abs() < 1e-9,
                "theory CN variance"
            );
        }
        let stats = run(&sys, seed, 4_000_000, 2);
        let checks = moment_checks(&stats, &th.mean, &th.cov, true);
        assert_agrees(
            &format!("Crank-Nicolson stochastic PDE, lambda = {lambda}"),
            &checks,
            stats.batches().len(),
        );
    }
}

fn walkers(kind: P, left: f64, right: f64, seed: u64, steps: u64) {
    let mut sys = diffusion_system(kind, C::None, Scheme::Explicit, 0..20);
    sys.left_density = left;
    sys.right_density = right;
    let th = ar_theory::diffusion::diffusion(&sys).expect("theory");
    let stats = run(&sys, seed, steps, 4);
    let m = sys.grid.cells;
    let dx = sys.grid.dx();
    if kind == P::LatticeWalkers {
        // The Lyapunov solve of the walkers' step against the closed form: product-Poisson,
        // variance = local mean / dx. (The Gaussian walkers' theory is product-Poisson by
        // construction, so there is nothing to check on that side.)
        for i in 0..m {
            assert!((th.cov[i * m + i] - th.mean[i] / dx).abs() < 1e-6 * th.cov[i * m + i]);
        }
    }
    let name = format!("{kind:?}, rho = {left} .. {right}");
    let checks = moment_checks(&stats, &th.mean, &th.cov, true);
    assert_agrees(&name, &checks, stats.batches().len());
    // Poisson statistics measured without the theory: each cell's Fano factor
    // var_i dx / mean_i, from the same batches, is 1.
    let fano: Vec<Check> = (0..m)
        .map(|i| {
            let f = |b: &ar_core::stats::Moments| b.cov(i, i) * dx / b.mean()[i];
            Check {
                label: format!("Fano[{}]", i + 1),
                value: f(&stats.total()),
                err: stats.batch_error(f),
                theory: 1.0,
            }
        })
        .collect();
    assert_agrees(
        &format!("{name}: Fano factors"),
        &fano,
        stats.batches().len(),
    );
}

#[test]
fn lattice_walkers_equal_reservoirs() {
    walkers(P::LatticeWalkers, 1000.0, 1000.0, 31, 3_000_000);
}

#[test]
fn lattice_walkers_unequal_reservoirs() {
    walkers(P::LatticeWalkers, 500.0, 1500.0, 32, 3_000_000);
}

#[test]
fn gaussian_walkers_equal_reservoirs() {
    walkers(P::GaussianWalkers, 1000.0, 1000.0, 41, 1_200_000);
}

#[test]
fn gaussian_walkers_unequal_reservoirs() {
    walkers(P::GaussianWalkers, 500.0, 1500.0, 42, 1_200_000);
}

#[test]
fn deterministic_pde_converges_to_the_linear_profile_with_no_variance() {
    use ar_core::ContinuumMethod;
    for scheme in [Scheme::Explicit, Scheme::CrankNicolson] {
        let mut sys = diffusion_system(P::None, C::Deterministic, scheme, 0..0);
        sys.left_density = 200.0;
        sys.right_density = 1200.0;
        let th = ar_theory::diffusion::diffusion(&sys).expect("theory");
        assert!(
            th.cov.iter().all(|c| c.abs() < 1e-9),
            "deterministic theory has no covariance"
        );
        let params = ar_spde::DiffusionParams {
            cells: 20,
            dx: sys.grid.dx(),
            diffusion: 1.0,
            dt: sys.dt * 10.0,
            scheme,
            noisy: vec![false; 21],
            periodic: false,
            reactions: Default::default(),
            reaction_noise: false,
        };
        let mut d = ar_spde::Diffusion::new(params, &[0.0; 20]).expect("params");
        let mut rng = ar_core::seed::stream(1, 0, ar_core::seed::Component::Other(0));
        for _ in 0..100_000 {
            d.step(
                ar_core::Edge::Density(200.0),
                ar_core::Edge::Density(1200.0),
                &mut rng,
            );
        }
        for (x, y) in d.densities().iter().zip(sys.linear_profile()) {
            assert!((x - y).abs() < 1e-8 * y, "{scheme:?}: {x} vs {y}");
        }
        for (x, y) in th.mean.iter().zip(sys.linear_profile()) {
            assert!((x - y).abs() < 1e-8 * y);
        }
    }
}
