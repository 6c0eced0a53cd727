//! Deterministic invariants of the diffusion hybrid: exact mass books for random grids,
//! interface positions, fills, schemes, couplings (all three), substeps, seeds, outer ends
//! (reservoir, wall, periodic) and reaction rates; counts never negative (they are unsigned,
//! so the check is that no step underflows or panics).

use ar_core::system::{ContinuumKind, Coupling, DiffusionSystem, Layout, ParticleKind, Scheme};
use ar_core::{Boundary, Fill, Grid, Reactions};
use ar_coupling::{diffusion::DiffusionRun, Simulation, Streams};
use proptest::prelude::*;

#[allow(clippy::too_many_arguments)]
fn system(
    cells: usize,
    a: usize,
    b: usize,
    particle: ParticleKind,
    continuum: ContinuumKind,
    scheme: Scheme,
    coupling: Coupling,
    k: usize,
    fills: (bool, bool),
    lambda: f64,
) -> DiffusionSystem {
    let grid = Grid::new(cells, 1.0).unwrap();
    let dx = grid.dx();
    let particle_cells = match (particle, continuum) {
        (ParticleKind::None, _) => 0..0,
        (_, ContinuumKind::None) => 0..cells,
        _ => a..b,
    };
    let fill = |r: bool| if r { Fill::Rounded } else { Fill::Poisson };
    DiffusionSystem {
        grid,
        diffusion: 1.0,
        left_density: 400.0,
        right_density: 900.0,
        dt: lambda * dx * dx,
        layout: Layout {
            particle,
            continuum,
            scheme,
            particle_cells,
            noisy_faces: None,
            handshake: fill(fills.0),
            reservoir: fill(fills.1),
            coupling,
            substeps: if coupling.unequal_steps() { k } else { 1 },
        },
        boundaries: Default::default(),
        initial_density: None,
        reactions: Default::default(),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]
    #[test]
    fn mass_books_balance_exactly(
        cells in 3usize..16,
        cut in (0.0f64..1.0, 0.0f64..1.0),
        kind in 0usize..3,
        cont in 0usize..3,
        cn in any::<bool>(),
        coupling in 0usize..3,
        k in 1usize..5,
        fills in (any::<bool>(), any::<bool>()),
        seed in any::<u64>(),
        ends in (0usize..3, 0usize..3),
        rates in (0usize..3, 0usize..3),
    ) {
        let particle = [ParticleKind::LatticeWalkers, ParticleKind::GaussianWalkers, ParticleKind::None][kind];
        let continuum = [ContinuumKind::Stochastic, ContinuumKind::Deterministic, ContinuumKind::None][cont];
        prop_assume!(!(particle == ParticleKind::None && continuum == ContinuumKind::None));
        // A particle block [a, b) strictly inside or touching one side, leaving continuum cells.
        let mut a = (cut.0 * (cells - 1) as f64) as usize;
        let mut b = a + 1 + (cut.1 * (cells - a - 1) as f64) as usize;
        if a == 0 && b == cells { b -= 1; }
        if b <= a { a = 0; b = 1; }
        let scheme = if cn { Scheme::CrankNicolson } else { Scheme::Explicit };
        let degradation = [0.0, 2.0, 40.0][rates.1];
        // The explicit continuum needs 4 lambda_c + k2 dt_c <= 2 (lambda_c = K lambda,
        // dt_c = K lambda dx^2): lambda_c (4 + k2 dx^2) = 1.8 leaves a margin.
        let dx = 1.0 / cells as f64;
        let lambda = if cn { 0.2 } else { 1.8 / (k as f64 * (4.0 + degradation * dx * dx)) };
        let coupling = [Coupling::ParticlesFirst, Coupling::Reflux, Coupling::ImplicitReflux][coupling];
        let mut sys = system(cells, a, b, particle, continuum, scheme, coupling, k, fills, lambda);
        // Outer ends: periodic takes both (chosen when either draw is 2).
        let end = |e: usize| [Boundary::Reservoir, Boundary::Wall, Boundary::Reservoir][e];
        sys.boundaries = if ends.0 == 2 || ends.1 == 2 {
            [Boundary::Periodic; 2]
        } else {
            [end(ends.0), end(ends.1)]
        };
        sys.reactions = Reactions {
            creation: [0.0, 3000.0, 400.0][rates.0],
            degradation,
        };
        // implicit-reflux is not offered on rings, nor with Crank-Nicolson and decay.
        if coupling == Coupling::ImplicitReflux && sys.layout.is_hybrid() {
            if sys.is_periodic() {
                sys.boundaries = [Boundary::Wall, Boundary::Reservoir];
            }
            if cn {
                sys.reactions.degradation = 0.0;
            }
        }
        // A whole number of walkers per cell, as a closed system needs.
        sys.initial_density = Some(30.0 / sys.grid.dx());
        prop_assert!(sys.validate().is_ok(), "{:?}", sys.validate());
        let mut run = DiffusionRun::new(&sys, seed, 0).unwrap();
        let mut rngs = Streams::new(seed, 0);
        let mut obs = vec![0.0; cells];
        for _ in 0..60 {
            run.step(&mut rngs);
            run.observe(&mut obs);
            prop_assert!(obs.iter().all(|x| x.is_finite()));
        }
        let bal = run.balance();
        let scale = bal.initial.abs() + bal.left_in + bal.left_out + bal.right_in + bal.right_out
            + bal.created + bal.destroyed;
        if sys.is_closed() {
            prop_assert!(bal.left_in + bal.left_out + bal.right_in + bal.right_out == 0.0);
            prop_assert!(bal.created + bal.destroyed == 0.0);
        }
        // Deaths happened where they are all but certain: about 30 walkers per particle cell
        // die with probability p per step, so no death has probability exp(-expected).
        let steps = 60.0 * sys.layout.substeps as f64;
        let expected = sys.layout.particle_cells.len() as f64
            * 30.0
            * sys.reactions.death_probability(sys.dt)
            * steps;
        if particle != ParticleKind::None && expected > 30.0 {
            prop_assert!(bal.destroyed > 0.0, "{bal:?}");
        }
        prop_assert!(bal.discrepancy().abs() <= 1e-9 * scale, "{bal:?} discrepancy {}", bal.discrepancy());
    }
}
