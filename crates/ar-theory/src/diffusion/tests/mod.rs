//! The facts of docs/models.md and the structure of the step maps.

use super::*;
use ar_core::system::{ContinuumKind, Coupling, Layout, Scheme};
use ar_core::Grid;
use std::ops::Range;

mod dynamics;
mod hybrids;
mod pure;

fn system(m: usize, lambda: f64, rho: (f64, f64), layout: Layout) -> DiffusionSystem {
    let grid = Grid::new(m, 1.0).unwrap();
    let dx = grid.dx();
    DiffusionSystem {
        grid,
        diffusion: 1.0,
        left_density: rho.0,
        right_density: rho.1,
        dt: lambda * dx * dx,
        layout,
        boundaries: Default::default(),
        initial_density: None,
        reactions: Default::default(),
    }
}

fn layout(
    particle: ParticleKind,
    continuum: ContinuumKind,
    scheme: Scheme,
    cells: Range<usize>,
) -> Layout {
    Layout {
        particle,
        continuum,
        scheme,
        particle_cells: cells,
        noisy_faces: None,
        handshake: Fill::Poisson,
        reservoir: Fill::Poisson,
        coupling: Coupling::ParticlesFirst,
        substeps: 1,
    }
}

fn continuum(kind: ContinuumKind, scheme: Scheme) -> Layout {
    layout(ParticleKind::None, kind, scheme, 0..0)
}

fn hybrid(kind: ContinuumKind, scheme: Scheme, cells: Range<usize>) -> Layout {
    layout(ParticleKind::LatticeWalkers, kind, scheme, cells)
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}
