//! `ar_theory::moments_with` gives the same bits for any thread count: the dense products
//! and solves of the Lyapunov paths are split by output columns (lyapunov::threads), which
//! faer computes entry by entry in the same order whatever part it is given.

use ar_core::system::{
    ContinuumKind, Coupling, DiffusionSystem, Layout, ParticleKind, Scheme, System,
};
use ar_core::{Fill, Grid};
use ar_theory::{moments_with, Request};

fn system(m: usize, particle: ParticleKind, scheme: Scheme, coupling: Coupling) -> System {
    let grid = Grid::new(m, 1.0).unwrap();
    let dx = grid.dx();
    let substeps = if coupling == Coupling::Reflux { 2 } else { 1 };
    System::Diffusion(DiffusionSystem {
        grid,
        diffusion: 1.0,
        left_density: 1000.0,
        right_density: 500.0,
        dt: if scheme == Scheme::CrankNicolson {
            0.5 * dx * dx
        } else {
            0.0125 * dx * dx
        },
        layout: Layout {
            particle,
            continuum: ContinuumKind::Stochastic,
            scheme,
            particle_cells: if particle == ParticleKind::None {
                0..0
            } else {
                0..m / 2
            },
            noisy_faces: None,
            handshake: Fill::Poisson,
            reservoir: Fill::Poisson,
            coupling,
            substeps,
        },
        boundaries: Default::default(),
        initial_density: None,
        reactions: Default::default(),
    })
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Sizes above the split threshold (`m^3 >= 2^24`): the tridiagonal symmetric path (explicit
/// hybrid), the dense symmetric one (Crank–Nicolson: `A` is full) and the real eigen route
/// (refluxing hybrid, `A` not symmetric).
#[test]
fn moments_is_bit_identical_for_any_thread_count() {
    let cases = [
        (
            "explicit hybrid",
            system(
                300,
                ParticleKind::LatticeWalkers,
                Scheme::Explicit,
                Coupling::ParticlesFirst,
            ),
            "symmetric-eigen",
        ),
        (
            "crank-nicolson",
            system(
                280,
                ParticleKind::None,
                Scheme::CrankNicolson,
                Coupling::ParticlesFirst,
            ),
            "symmetric-eigen",
        ),
        (
            "refluxing hybrid",
            system(
                300,
                ParticleKind::LatticeWalkers,
                Scheme::Explicit,
                Coupling::Reflux,
            ),
            "real-eigen",
        ),
    ];
    let request = Request {
        lags: vec![3],
        ..Default::default()
    };
    for (name, sys, solver) in &cases {
        let one = moments_with(sys, &request, 1).unwrap();
        assert_eq!(one.solver.name(), *solver, "{name}");
        assert!(one.residual < 1e-10, "{name}: {}", one.residual);
        let plain = ar_theory::moments(sys, &request).unwrap();
        assert_eq!(
            bits(&plain.cov),
            bits(&one.cov),
            "{name}: moments vs moments_with(1)"
        );
        for threads in [0, 2, 3, 4] {
            let t = moments_with(sys, &request, threads).unwrap();
            assert_eq!(
                bits(&t.mean),
                bits(&one.mean),
                "{name}: mean, {threads} threads"
            );
            assert_eq!(
                bits(&t.cov),
                bits(&one.cov),
                "{name}: cov, {threads} threads"
            );
            assert_eq!(
                bits(&t.lags[0].density),
                bits(&one.lags[0].density),
                "{name}: lag, {threads} threads"
            );
            assert_eq!(
                t.residual.to_bits(),
                one.residual.to_bits(),
                "{name}: residual"
            );
        }
    }
}
