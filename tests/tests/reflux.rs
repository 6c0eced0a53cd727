//! The `implicit-reflux` coupling against its exact theory, and its variance profile
//! (release mode; docs/refluxing.md).
//!
//! Lattice walkers in cells 1..10, a stochastic continuum in 11..20 (20 cells on [0, 1],
//! `D = 1`), unless stated. Every case compares each cell's mean and every entry of the
//! equal-time covariance (upper triangle, diagonal included) with
//! `ar_theory::diffusion::diffusion`, at the family-wise false-positive rate `ALPHA = 1e-3`
//! per case: Bonferroni over the 230 comparisons, Student-t with 31 degrees of freedom (32
//! batches, each at least ~25 relaxation times of the slowest mode), batch-means errors.
//!
//! The flatness tests hold the *measured* variance of every cell to within 1 % of the
//! Poisson value `rho/dx` at `K = 8` and `K = 16` (lambda_p = 0.025, the article's step):
//! `|var - rho/dx| <= 0.01 rho/dx + t err` with `t` the family-wise threshold over the 20
//! cells (so a profile that is within 1 % fails with probability below `ALPHA`), and they
//! require `err <= 0.4 %` of `rho/dx` (measured: 0.2–0.4 %), so an excess of a few per cent
//! cannot pass. `reflux` run the same way fails by far (its first continuum cell is 17 %
//! high at `K = 8`).

use ar_core::stats::CovarianceStats;
use ar_core::system::{ContinuumKind as C, Coupling, DiffusionSystem, ParticleKind as P, Scheme};
use ar_core::Fill;
use ar_theory::Stationary;
use ar_validation::*;

const BATCHES: u64 = 32;

struct Case {
    name: &'static str,
    scheme: Scheme,
    gradient: bool,
    k: usize,
    lambda: f64,
    block: std::ops::Range<usize>,
    handshake: Fill,
    coupling: Coupling,
    /// A wall at the right end instead of the reservoir.
    right_wall: bool,
}

impl Case {
    fn new(name: &'static str, k: usize, lambda: f64) -> Self {
        Self {
            name,
            scheme: Scheme::CrankNicolson,
            gradient: false,
            k,
            lambda,
            block: 0..10,
            handshake: Fill::Poisson,
            coupling: Coupling::ImplicitReflux,
            right_wall: false,
        }
    }

    fn system(&self) -> DiffusionSystem {
        let mut s = diffusion_system(
            P::LatticeWalkers,
            C::Stochastic,
            self.scheme,
            self.block.clone(),
        );
        if self.gradient {
            s.left_density = 500.0;
            s.right_density = 1500.0;
        }
        let dx = s.grid.dx();
        s.dt = self.lambda * dx * dx;
        s.layout.coupling = self.coupling;
        s.layout.substeps = self.k;
        s.layout.handshake = self.handshake;
        if self.right_wall {
            s.boundaries[1] = ar_core::Boundary::Wall;
        }
        s
    }
}

/// What a case measured, with its theory.
struct Run {
    stats: CovarianceStats,
    theory: Stationary,
    sys: DiffusionSystem,
}

/// Run `c` for `steps` continuum steps after a burn-in of 20 relaxation times, sampling
/// every continuum step.
fn run(c: &Case, seed: u64, steps: u64) -> Run {
    let sys = c.system();
    let th = ar_theory::diffusion::diffusion(&sys).expect("exact theory");
    assert!(th.residual < 1e-10, "{}: residual {}", c.name, th.residual);
    let seed = ar_validation::seed(seed);
    // Slowest mode: 1/(4 lambda sin^2(pi/42)) ~ 45/lambda particle steps.
    let burn = (20.0 * 45.0 / c.lambda / c.k as f64) as u64;
    let res = ar_validation::run(
        &sys,
        plan(seed)
            .with_burn_in(burn)
            .with_steps(steps)
            .with_sample_every(1)
            .with_batches(BATCHES),
    );
    for b in &res.balances {
        assert!(
            b.discrepancy().abs() <= 1e-9 * (b.left_in + b.right_in + b.initial),
            "{}: mass books {b:?}",
            c.name
        );
    }
    assert_eq!(res.negative_events, 0);
    let stats = res.density;
    Run {
        stats,
        theory: th,
        sys,
    }
}

fn check(c: Case, seed: u64, steps: u64) {
    let r = run(&c, seed, steps);
    let checks = covariance_checks(&r.stats, &r.theory.mean, &r.theory.cov);
    assert_agrees(c.name, &checks, r.stats.batches().len());
}

#[test]
fn implicit_reflux_k8_crank_nicolson_equilibrium() {
    // lambda_p = 0.05 (dt = dt_max/10), lambda_c = 0.4: the setting of docs/refluxing.md.
    check(
        Case::new(
            "implicit-reflux K = 8, CN, equilibrium, lambda_p 0.05",
            8,
            0.05,
        ),
        301,
        1_000_000,
    );
}

#[test]
fn implicit_reflux_k8_crank_nicolson_wall() {
    // The continuum's far end is a wall: its response to the interface transfer solves the
    // matrix with two Neumann rows.
    let mut c = Case::new(
        "implicit-reflux K = 8, CN, right wall, lambda_p 0.05",
        8,
        0.05,
    );
    c.right_wall = true;
    check(c, 307, 600_000);
}

#[test]
fn implicit_reflux_k16_crank_nicolson_gradient() {
    let mut c = Case::new(
        "implicit-reflux K = 16, CN, gradient, lambda_p 0.05",
        16,
        0.05,
    );
    c.gradient = true;
    check(c, 302, 500_000);
}

#[test]
fn implicit_reflux_k5_particles_in_the_middle_rounded() {
    // Two interfaces, an odd K, the rounded handshake (theory with E[f(1-f)] = 1/6).
    let mut c = Case::new(
        "implicit-reflux K = 5, CN, particles in cells 7..14, gradient, rounded",
        5,
        0.05,
    );
    c.gradient = true;
    c.block = 6..14;
    c.handshake = Fill::Rounded;
    check(c, 303, 800_000);
}

#[test]
fn implicit_reflux_k4_explicit() {
    let mut c = Case::new("implicit-reflux K = 4, explicit, gradient", 4, 0.05);
    c.scheme = Scheme::Explicit;
    c.gradient = true;
    check(c, 304, 800_000);
}

/// The measured variance profile, `var_i / (rho/dx)` per cell, and whether every cell is
/// within 1 % of Poisson at the family-wise threshold.
fn flat_within_one_percent(c: &Case, seed: u64, steps: u64) -> (bool, f64) {
    let Run {
        stats,
        theory: th,
        sys,
    } = run(c, seed, steps);
    let m = sys.grid.cells;
    let rdx = 1000.0 / sys.grid.dx();
    let t = threshold(ALPHA, m, stats.batches().len());
    let total = stats.total();
    let mut flat = true;
    let mut worst: f64 = 0.0;
    eprintln!("{}: cell, var/(rho/dx) measured +- err, theory", c.name);
    for i in 0..m {
        let v = total.cov(i, i);
        let e = stats.batch_error(|b| b.cov(i, i));
        assert!(
            e <= 0.004 * rdx,
            "{}: cell {} error {:.4} too large to resolve 1 %",
            c.name,
            i + 1,
            e / rdx
        );
        eprintln!(
            "  {:2} {:.4} +- {:.4}  {:.4}",
            i + 1,
            v / rdx,
            e / rdx,
            th.cov_at(i, i) / rdx
        );
        flat &= (v - rdx).abs() <= 0.01 * rdx + t * e;
        worst = worst.max((v / rdx - 1.0).abs());
    }
    eprintln!(
        "{}: worst |var/(rho/dx) - 1| = {:.4} (threshold t = {t:.2})",
        c.name, worst
    );
    (flat, worst)
}

#[test]
fn implicit_reflux_variance_profile_is_flat_at_k8_and_k16() {
    for (k, steps, seed) in [(8usize, 1_500_000u64, 305u64), (16, 800_000, 306)] {
        let c = Case::new("implicit-reflux, CN, equilibrium, lambda_p 0.025", k, 0.025);
        let (flat, worst) = flat_within_one_percent(&c, seed, steps);
        assert!(flat, "K = {k}: not flat within 1 % (worst {worst:.4})");
    }
}

#[test]
fn reflux_variance_profile_is_not_flat_at_k8() {
    let mut c = Case::new("reflux, CN, equilibrium, lambda_p 0.025", 8, 0.025);
    c.coupling = Coupling::Reflux;
    let (flat, worst) = flat_within_one_percent(&c, 307, 1_500_000);
    assert!(!flat && worst > 0.1, "reflux K = 8: worst {worst:.4}");
}
