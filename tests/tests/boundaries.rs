//! Walls, periodic domains and linear reactions against the exact theory
//! (release mode): each method alone with walls and on a ring (closed: the law conditional
//! on the total), every hybrid kind with a particle block in the middle of a ring, lattice
//! walkers with reactions (product-Poisson), the explicit and Crank–Nicolson chemical
//! Langevin continuum, and hybrids with a source reservoir, a wall and degradation.
//!
//! Thresholds: family-wise false-positive rate `ALPHA = 1e-3` per case, Bonferroni over the
//! means, variances and nearest-neighbour covariances of all cells, Student-t with 31
//! degrees of freedom (32 batches), batch-means errors. Every batch spans at least a few
//! hundred relaxation times of the slowest mode of its case.

use ar_core::system::{
    ContinuumKind as C, Coupling, DiffusionSystem, Layout, ParticleKind as P, Scheme,
};
use ar_core::{Boundary, Fill, Grid, Reactions};
use ar_validation::*;
use std::ops::Range;

const BATCHES: u64 = 32;
const WALLS: [Boundary; 2] = [Boundary::Wall, Boundary::Wall];
const RING: [Boundary; 2] = [Boundary::Periodic, Boundary::Periodic];

/// `m` cells on `[0, 1]`, `D = 1`, step `lambda dx^2`; no reservoir density unless set.
fn system(
    m: usize,
    lambda: f64,
    (particle, continuum, scheme): (P, C, Scheme),
    cells: Range<usize>,
    ends: [Boundary; 2],
) -> DiffusionSystem {
    let grid = Grid::new(m, 1.0).expect("grid");
    DiffusionSystem {
        grid,
        diffusion: 1.0,
        left_density: 0.0,
        right_density: 0.0,
        dt: lambda * grid.dx() * grid.dx(),
        layout: Layout {
            particle,
            continuum,
            scheme,
            particle_cells: cells,
            noisy_faces: None,
            handshake: Fill::Poisson,
            reservoir: Fill::Poisson,
            coupling: Coupling::ParticlesFirst,
            substeps: 1,
        },
        boundaries: ends,
        initial_density: None,
        reactions: Reactions::NONE,
    }
}

/// Run `sys` and compare every mean, variance and nearest-neighbour covariance with the
/// exact theory. Returns the statistics and the theory for further checks.
fn check(
    name: &str,
    sys: &DiffusionSystem,
    seed: u64,
    steps: u64,
    every: u64,
) -> (ar_core::stats::CovarianceStats, ar_theory::Stationary) {
    let th = ar_theory::diffusion::diffusion(sys).expect("exact theory");
    let stats = measure(
        sys,
        ar_validation::seed(seed),
        20_000,
        steps,
        every,
        BATCHES,
    );
    let checks = moment_checks(&stats, &th.mean, &th.cov, true);
    assert_agrees(name, &checks, stats.batches().len());
    (stats, th)
}

/// The same statistics against a wrong reference must fail (the test can fail).
fn must_fail(name: &str, stats: &ar_core::stats::CovarianceStats, mean: &[f64], cov: &[f64]) {
    let checks = moment_checks(stats, mean, cov, true);
    let (worst, thr) = report(name, &checks, stats.batches().len());
    assert!(
        worst > thr,
        "{name}: the wrong reference was not rejected ({worst} <= {thr})"
    );
}

/// `rho/dx` on the diagonal: the unconditional product-Poisson law.
fn product_poisson(mean: &[f64], dx: f64) -> Vec<f64> {
    let m = mean.len();
    (0..m * m)
        .map(|k| {
            if k / m == k % m {
                mean[k / m] / dx
            } else {
                0.0
            }
        })
        .collect()
}

// ---- each method alone, closed: walls and rings ---------------------------------------

fn closed(kind: (P, C, Scheme), ends: [Boundary; 2], lambda: f64, seed: u64, steps: u64) {
    let m = 12;
    let cells = if kind.0 == P::None { 0..0 } else { 0..m };
    let mut sys = system(m, lambda, kind, cells, ends);
    // 100 walkers per cell.
    sys.initial_density = Some(1200.0);
    let name = format!(
        "closed {:?}/{:?}/{:?}, {:?}",
        kind.0, kind.1, kind.2, ends[0]
    );
    let (stats, th) = check(&name, &sys, seed, steps, 2);
    // The conditional law differs from the unconditional one by -rho/(dx M) everywhere.
    must_fail(
        &format!("  {name} against product-Poisson (must fail)"),
        &stats,
        &th.mean,
        &product_poisson(&th.mean, sys.grid.dx()),
    );
}

#[test]
fn lattice_walkers_closed_are_multinomial() {
    closed(
        (P::LatticeWalkers, C::None, Scheme::Explicit),
        WALLS,
        0.2,
        201,
        1_500_000,
    );
    closed(
        (P::LatticeWalkers, C::None, Scheme::Explicit),
        RING,
        0.2,
        202,
        1_500_000,
    );
}

#[test]
fn gaussian_walkers_closed_are_multinomial() {
    closed(
        (P::GaussianWalkers, C::None, Scheme::Explicit),
        WALLS,
        0.2,
        211,
        600_000,
    );
    closed(
        (P::GaussianWalkers, C::None, Scheme::Explicit),
        RING,
        0.2,
        212,
        600_000,
    );
}

#[test]
fn explicit_pde_closed() {
    closed(
        (P::None, C::Stochastic, Scheme::Explicit),
        WALLS,
        0.2,
        221,
        2_000_000,
    );
    closed(
        (P::None, C::Stochastic, Scheme::Explicit),
        RING,
        0.2,
        222,
        2_000_000,
    );
}

#[test]
fn crank_nicolson_pde_closed() {
    closed(
        (P::None, C::Stochastic, Scheme::CrankNicolson),
        WALLS,
        1.5,
        231,
        1_000_000,
    );
    closed(
        (P::None, C::Stochastic, Scheme::CrankNicolson),
        RING,
        1.5,
        232,
        1_000_000,
    );
}

/// One reservoir and one wall, no reactions: uniform product-Poisson at the reservoir
/// density, for both walker methods.
#[test]
fn walkers_between_a_reservoir_and_a_wall() {
    for (kind, seed, steps) in [
        (P::LatticeWalkers, 241, 1_500_000),
        (P::GaussianWalkers, 242, 500_000),
    ] {
        let mut sys = system(
            12,
            0.2,
            (kind, C::None, Scheme::Explicit),
            0..12,
            [Boundary::Reservoir, Boundary::Wall],
        );
        sys.left_density = 1200.0;
        check(&format!("{kind:?}, reservoir | wall"), &sys, seed, steps, 2);
    }
}

// ---- hybrids with a particle block in the middle of a ring ------------------------------

fn ring_hybrid(name: &str, continuum: C, scheme: Scheme, reflux: usize, seed: u64, steps: u64) {
    let m = 16;
    let mut sys = system(m, 0.1, (P::LatticeWalkers, continuum, scheme), 5..11, RING);
    sys.initial_density = Some(1600.0);
    if reflux > 0 {
        sys.layout.coupling = Coupling::Reflux;
        sys.layout.substeps = reflux;
    }
    let every = if reflux > 0 { 1 } else { 2 };
    check(name, &sys, seed, steps, every);
}

#[test]
fn ring_stochastic_hybrid_explicit() {
    ring_hybrid(
        "ring, stochastic hybrid, explicit",
        C::Stochastic,
        Scheme::Explicit,
        0,
        301,
        2_000_000,
    );
}

#[test]
fn ring_deterministic_hybrid_explicit() {
    ring_hybrid(
        "ring, deterministic hybrid, explicit",
        C::Deterministic,
        Scheme::Explicit,
        0,
        302,
        2_000_000,
    );
}

#[test]
fn ring_stochastic_hybrid_crank_nicolson_reflux() {
    ring_hybrid(
        "ring, stochastic hybrid, CN, reflux K = 4",
        C::Stochastic,
        Scheme::CrankNicolson,
        4,
        303,
        500_000,
    );
}

#[test]
fn ring_deterministic_hybrid_crank_nicolson_reflux() {
    ring_hybrid(
        "ring, deterministic hybrid, CN, reflux K = 2",
        C::Deterministic,
        Scheme::CrankNicolson,
        2,
        304,
        1_000_000,
    );
}

// ---- reactions ----------------------------------------------------------------------

const RATES: Reactions = Reactions {
    creation: 6000.0,
    degradation: 5.0,
};

/// Lattice walkers with reactions: product-Poisson (variance = mean, no covariance) for a
/// ring, walls, and a reservoir with a wall.
#[test]
fn lattice_walkers_with_reactions_are_product_poisson() {
    for (ends, seed) in [
        (RING, 401),
        (WALLS, 402),
        ([Boundary::Reservoir, Boundary::Wall], 403),
    ] {
        let mut sys = system(
            12,
            0.3,
            (P::LatticeWalkers, C::None, Scheme::Explicit),
            0..12,
            ends,
        );
        sys.reactions = RATES;
        sys.left_density = 400.0;
        let th = ar_theory::diffusion::diffusion(&sys).unwrap();
        let pp = product_poisson(&th.mean, sys.grid.dx());
        assert!(th
            .cov
            .iter()
            .zip(&pp)
            .all(|(a, b)| (a - b).abs() < 1e-8 * 1e5));
        check(
            &format!("lattice walkers with reactions, {ends:?}"),
            &sys,
            seed,
            1_500_000,
            2,
        );
    }
}

/// Gaussian walkers with reactions on a ring and with walls: product-Poisson at
/// `k1 dt / (1 - exp(-k2 dt))`.
#[test]
fn gaussian_walkers_with_reactions_are_product_poisson() {
    for (ends, seed) in [(RING, 411), (WALLS, 412)] {
        let mut sys = system(
            12,
            0.3,
            (P::GaussianWalkers, C::None, Scheme::Explicit),
            0..12,
            ends,
        );
        sys.reactions = RATES;
        check(
            &format!("Gaussian walkers with reactions, {ends:?}"),
            &sys,
            seed,
            600_000,
            2,
        );
    }
}

/// The chemical Langevin continuum, explicit and Crank–Nicolson, on a ring, with walls and
/// with a reservoir at one end.
#[test]
fn chemical_langevin_continuum() {
    let cases = [
        (Scheme::Explicit, RING, 0.2, 421),
        (
            Scheme::Explicit,
            [Boundary::Reservoir, Boundary::Wall],
            0.2,
            422,
        ),
        (Scheme::CrankNicolson, WALLS, 2.0, 423),
        (
            Scheme::CrankNicolson,
            [Boundary::Reservoir, Boundary::Wall],
            2.0,
            424,
        ),
    ];
    for (scheme, ends, lambda, seed) in cases {
        let mut sys = system(12, lambda, (P::None, C::Stochastic, scheme), 0..0, ends);
        sys.reactions = RATES;
        sys.left_density = 400.0;
        let (stats, th) = check(
            &format!("chemical Langevin {scheme:?}, {ends:?}"),
            &sys,
            seed,
            1_500_000,
            2,
        );
        if scheme == Scheme::Explicit {
            // The explicit scheme's excess over Poisson is resolved.
            must_fail(
                &format!("  explicit {ends:?} against product-Poisson (must fail)"),
                &stats,
                &th.mean,
                &product_poisson(&th.mean, sys.grid.dx()),
            );
        }
    }
}

/// A source reservoir on the left, a wall on the right, degradation everywhere, continuum
/// on the left and lattice walkers on the right (the morphogen gradient), for the
/// stochastic and deterministic hybrids, explicit and Crank–Nicolson with refluxing.
#[test]
fn hybrids_with_a_source_a_wall_and_degradation() {
    let cases = [
        (
            "stochastic, explicit",
            C::Stochastic,
            Scheme::Explicit,
            0,
            0.1,
            501,
        ),
        (
            "deterministic, explicit",
            C::Deterministic,
            Scheme::Explicit,
            0,
            0.1,
            502,
        ),
        (
            "stochastic, CN, reflux K = 2",
            C::Stochastic,
            Scheme::CrankNicolson,
            2,
            0.2,
            503,
        ),
    ];
    for (name, continuum, scheme, reflux, lambda, seed) in cases {
        let mut sys = system(
            16,
            lambda,
            (P::LatticeWalkers, continuum, scheme),
            8..16,
            [Boundary::Reservoir, Boundary::Wall],
        );
        sys.left_density = 3200.0;
        sys.reactions = Reactions {
            creation: 0.0,
            degradation: 10.0,
        };
        if reflux > 0 {
            sys.layout.coupling = Coupling::Reflux;
            sys.layout.substeps = reflux;
        }
        check(
            &format!("morphogen hybrid, {name}"),
            &sys,
            seed,
            1_500_000,
            2,
        );
    }
}

/// A ring hybrid with creation and degradation (not closed): the mean is `k1 / k2` away
/// from the particle block's time-step corrections and the theory holds.
#[test]
fn ring_hybrid_with_reactions() {
    let mut sys = system(
        16,
        0.1,
        (P::LatticeWalkers, C::Stochastic, Scheme::Explicit),
        5..11,
        RING,
    );
    sys.reactions = RATES;
    check(
        "ring, stochastic hybrid with reactions",
        &sys,
        511,
        1_500_000,
        2,
    );
}
