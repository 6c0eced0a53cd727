//! The closed forms of docs/models.md: closed systems conditional on their total, reactions
//! keeping lattice walkers product-Poisson, Crank–Nicolson with reactions Poisson, and the
//! structure of ring hybrids.

use super::*;
use ar_core::system::{ContinuumKind, Coupling, Layout, Scheme};
use ar_core::{Boundary, Grid, Reactions};
use faer::linalg::solvers::DenseSolveCore;
use std::ops::Range;

const WALLS: [Boundary; 2] = [Boundary::Wall, Boundary::Wall];
const RING: [Boundary; 2] = [Boundary::Periodic, Boundary::Periodic];

fn system(
    m: usize,
    lambda: f64,
    particle: ParticleKind,
    continuum: ContinuumKind,
    scheme: Scheme,
    cells: Range<usize>,
) -> DiffusionSystem {
    let grid = Grid::new(m, 1.0).unwrap();
    let dx = grid.dx();
    DiffusionSystem {
        grid,
        diffusion: 1.0,
        left_density: 800.0,
        right_density: 300.0,
        dt: lambda * dx * dx,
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
        boundaries: Default::default(),
        initial_density: None,
        reactions: Default::default(),
    }
}

fn closed(mut s: DiffusionSystem, ends: [Boundary; 2], rho: f64) -> DiffusionSystem {
    s.boundaries = ends;
    s.initial_density = Some(rho);
    s
}

fn lattice(m: usize, lambda: f64) -> DiffusionSystem {
    system(
        m,
        lambda,
        ParticleKind::LatticeWalkers,
        ContinuumKind::None,
        Scheme::Explicit,
        0..m,
    )
}

fn pde(m: usize, lambda: f64, scheme: Scheme) -> DiffusionSystem {
    system(
        m,
        lambda,
        ParticleKind::None,
        ContinuumKind::Stochastic,
        scheme,
        0..0,
    )
}

/// `L`: the periodic or Neumann (wall) second difference on `m` cells.
fn laplacian(m: usize, ring: bool) -> Mat<f64> {
    let mut l = Mat::<f64>::zeros(m, m);
    let faces = if ring { m } else { m - 1 };
    for f in 0..faces {
        let (p, q) = (f, (f + 1) % m);
        l[(p, p)] -= 1.0;
        l[(q, q)] -= 1.0;
        l[(p, q)] += 1.0;
        l[(q, p)] += 1.0;
    }
    l
}

fn max_abs(a: &[f64], f: impl Fn(usize, usize) -> f64) -> f64 {
    let m = (a.len() as f64).sqrt() as usize;
    (0..m * m).fold(0.0, |w, k| w.max((a[k] - f(k / m, k % m)).abs()))
}

/// Lattice walkers with walls or on a ring: multinomial, `C = (rho/dx)(I - 1 1^T / M)`.
#[test]
fn closed_lattice_walkers_are_multinomial() {
    for ends in [WALLS, RING] {
        for lambda in [0.025, 0.3] {
            let sys = closed(lattice(12, lambda), ends, 1200.0);
            let th = diffusion(&sys).unwrap();
            let rdx = 1200.0 / sys.grid.dx();
            let d = max_abs(&th.cov, |i, j| {
                rdx * (f64::from(u8::from(i == j)) - 1.0 / 12.0)
            });
            assert!(d < 1e-10 * rdx, "{ends:?} lambda {lambda}: {d}");
            assert!(th.mean.iter().all(|x| (x - 1200.0).abs() < 1e-9));
            assert!(th.residual < 1e-12, "{}", th.residual);
            assert!(th.solver.name().ends_with("conserving"), "{}", th.solver);
        }
    }
}

/// The explicit PDE closed: `(rho/dx)[(I + lambda/2 L)^{-1} - 1 1^T / M]`, periodic or
/// Neumann `L`; Crank–Nicolson closed: `(rho/dx)(I - 1 1^T / M)`.
#[test]
fn closed_pde_has_the_closed_forms() {
    let m = 10;
    for (ends, ring) in [(WALLS, false), (RING, true)] {
        for lambda in [0.025, 0.4] {
            let sys = closed(pde(m, lambda, Scheme::Explicit), ends, 500.0);
            let th = diffusion(&sys).unwrap();
            let rdx = 500.0 / sys.grid.dx();
            let l = laplacian(m, ring);
            let t = Mat::from_fn(m, m, |i, j| {
                f64::from(u8::from(i == j)) + 0.5 * lambda * l[(i, j)]
            });
            let inv = t.partial_piv_lu().inverse();
            let d = max_abs(&th.cov, |i, j| rdx * (inv[(i, j)] - 1.0 / m as f64));
            assert!(d < 1e-9 * rdx, "explicit {ends:?} {lambda}: {d}");
            let sys = closed(pde(m, lambda * 10.0, Scheme::CrankNicolson), ends, 500.0);
            let th = diffusion(&sys).unwrap();
            let d = max_abs(&th.cov, |i, j| {
                rdx * (f64::from(u8::from(i == j)) - 1.0 / m as f64)
            });
            assert!(d < 1e-9 * rdx, "CN {ends:?} {lambda}: {d}");
        }
    }
}

/// Lattice walkers with reactions stay product-Poisson (variance = mean, no covariance) at
/// any `dt`, with reservoirs, walls, a ring or a mix.
#[test]
fn lattice_walkers_with_reactions_are_product_poisson() {
    let rates = Reactions {
        creation: 4000.0,
        degradation: 6.0,
    };
    for ends in [
        [Boundary::Reservoir; 2],
        WALLS,
        RING,
        [Boundary::Reservoir, Boundary::Wall],
    ] {
        for lambda in [0.025, 0.45] {
            let mut sys = lattice(10, lambda);
            sys.boundaries = ends;
            sys.reactions = rates;
            let th = diffusion(&sys).unwrap();
            let dx = sys.grid.dx();
            let d = max_abs(&th.cov, |i, j| if i == j { th.mean[i] / dx } else { 0.0 });
            let scale = th.mean.iter().fold(0.0f64, |a, b| a.max(*b)) / dx;
            assert!(d < 1e-9 * scale, "{ends:?} lambda {lambda}: {d}");
            if !sys.has_reservoir(0) && !sys.has_reservoir(1) {
                // Uniform at k1 dt / (1 - exp(-k2 dt)) per unit length.
                let want = rates.creation * sys.dt / rates.death_probability(sys.dt);
                assert!(th.mean.iter().all(|x| (x - want).abs() < 1e-9 * want));
            }
        }
    }
}

/// Crank–Nicolson with reactions on a closed domain: mean `k1/k2` and `C = (rho/dx) I`
/// exactly at any `dt` (the reason for taking `-k2 rho` at `theta = 1/2`); explicit: mean
/// `k1/k2`, variance above it.
#[test]
fn crank_nicolson_reactions_are_poisson() {
    let rates = Reactions {
        creation: 3000.0,
        degradation: 5.0,
    };
    for ends in [WALLS, RING] {
        let mut sys = pde(8, 3.0, Scheme::CrankNicolson);
        sys.boundaries = ends;
        sys.reactions = rates;
        let th = diffusion(&sys).unwrap();
        let rho = 600.0;
        let rdx = rho / sys.grid.dx();
        assert!(th.mean.iter().all(|x| (x - rho).abs() < 1e-9 * rho));
        let d = max_abs(&th.cov, |i, j| if i == j { rdx } else { 0.0 });
        assert!(d < 1e-9 * rdx, "{ends:?}: {d}");
        let mut sys = pde(8, 0.2, Scheme::Explicit);
        sys.boundaries = ends;
        sys.reactions = rates;
        let th = diffusion(&sys).unwrap();
        assert!(th.mean.iter().all(|x| (x - rho).abs() < 1e-9 * rho));
        assert!(th.cov_at(3, 3) > rdx);
    }
}

/// Ring hybrids: closed, conditional on the total (`C 1 = 0`), uniform mean, symmetric
/// about the particle block's centre, for every kind and coupling; lattice walkers with a
/// stochastic Crank–Nicolson continuum stay multinomial in the far continuum only
/// approximately, so only the structure is asserted.
#[test]
fn ring_hybrids_condition_on_the_total() {
    for continuum in [ContinuumKind::Stochastic, ContinuumKind::Deterministic] {
        for scheme in [Scheme::Explicit, Scheme::CrankNicolson] {
            for reflux in [0, 2] {
                for cells in [3..7, 0..4, 8..12] {
                    let mut sys = closed(
                        system(
                            12,
                            0.1,
                            ParticleKind::LatticeWalkers,
                            continuum,
                            scheme,
                            cells.clone(),
                        ),
                        RING,
                        1200.0,
                    );
                    if reflux > 0 {
                        sys.layout.coupling = Coupling::Reflux;
                        sys.layout.substeps = reflux;
                    }
                    let th = diffusion(&sys).unwrap();
                    let m = 12;
                    let rdx = 1200.0 / sys.grid.dx();
                    for i in 0..m {
                        let row: f64 = (0..m).map(|j| th.cov_at(i, j)).sum();
                        assert!(
                            row.abs() < 1e-8 * rdx,
                            "{continuum:?} {scheme:?} {cells:?}: {row}"
                        );
                        assert!((th.mean[i] - 1200.0).abs() < 1e-8 * 1200.0);
                    }
                    // The particle cells keep about the Poisson variance.
                    let mid = (cells.start + cells.end) / 2;
                    assert!(th.cov_at(mid, mid) > 0.5 * rdx);
                    // A rotation of the ring moves the theory with it.
                    let mut rot = sys.clone();
                    rot.layout.particle_cells =
                        (cells.start + 2) % m..(cells.start + 2) % m + cells.len();
                    if rot.layout.particle_cells.end <= m {
                        let tr = diffusion(&rot).unwrap();
                        for i in 0..m {
                            let j = (i + 2) % m;
                            assert!((tr.cov_at(j, j) - th.cov_at(i, i)).abs() < 1e-8 * rdx);
                        }
                    }
                }
            }
        }
    }
}

/// Walls in a hybrid: a morphogen-like gradient (reservoir left, wall right, degradation)
/// with lattice walkers right of a continuum block: the theory exists, the mean decays
/// away from the source and the wall keeps the last cell's slope flat.
#[test]
fn walled_hybrids_with_reactions() {
    let mut sys = system(
        16,
        0.1,
        ParticleKind::LatticeWalkers,
        ContinuumKind::Stochastic,
        Scheme::Explicit,
        8..16,
    );
    sys.boundaries = [Boundary::Reservoir, Boundary::Wall];
    sys.reactions = Reactions {
        creation: 0.0,
        degradation: 20.0,
    };
    let th = diffusion(&sys).unwrap();
    assert!(th.mean.windows(2).all(|w| w[1] < w[0]), "{:?}", th.mean);
    // With no flux through the wall the last difference is the smallest.
    let d: Vec<f64> = th.mean.windows(2).map(|w| w[0] - w[1]).collect();
    assert!(d[14] < d[8]);
    assert!(th.residual < 1e-10);
}
