//! Shared vocabulary of the algorithm-refinement (AR) workspace.
//!
//! Everything the particle crate (`ar-particles`), the continuum crate (`ar-spde`), the
//! coupler (`ar-coupling`) and the CLI have in common lives here, and nothing else:
//!
//! - [`Grid`]: the 1-D finite-volume grid of docs/models.md (`M` cells of width `dx = L/M`);
//! - [`Fill`]: the `poisson` / `rounded` rules that put particles into reservoir and
//!   handshake cells;
//! - [`Boundary`], [`Reactions`]: reservoir, wall or periodic ends, and the linear reactions
//!   `0 -> A`, `A -> 0`;
//! - [`ParticleMethod`], [`ContinuumMethod`], [`Edge`], [`Crossings`]: the narrow interfaces
//!   through which the coupler drives any particle or continuum method over a block of cells,
//!   generic over the [`Conserved`] quantity (`f64` mass, or [`MassMomentum`] for trains);
//! - [`stats`]: online means and full covariances, mergeable, with batch-means errors;
//! - [`npy`]: their large arrays as `.npy` files beside a JSON document, bit for bit;
//! - [`file`](mod@file): whole-file writes through a temporary file and a rename;
//! - [`seed`]: the portable generator and the per-replica, per-component streams;
//! - [`system`]: the validated description of a whole system, which the coupler builds a
//!   simulation from and the theory builds the exact moments from.
//!
//! # The layering
//!
//! ```text
//!                        ar-core   grid, fills, method traits, statistics, seeds, System
//!                   ┌───────┼──────────────┬──────────────┬───────────────┐
//!              ar-particles          ar-spde          ar-theory        ar-plot
//!           walkers, trains,    diffusion PDE,      exact moments    PNG/SVG of run
//!           exclusion           train continuum     of a System      folders, panels
//!                   └───────┬──────────┘            (no simulator:        │
//!                      ar-coupling                   the referee)         │
//!             Hybrid<P, C>: the one coupler,               │              │
//!             books, SystemRun                             │              │
//!                           │                              │              │
//!                      ar-driver      replicas, observers, │              │
//!                           │         checkpoints, health  │              │
//!                           └─────────────┬────────────────┴──────────────┘
//!                  ar-cli (arsim) and ar-python (import arsim): front ends that translate
//! ```
//!
//! The particle and continuum crates never see each other; only `ar-coupling` composes
//! them. A downstream crate picks what it needs: a new particle method implements
//! [`ParticleMethod`] and runs in [`Hybrid`](../ar_coupling/struct.Hybrid.html) beside any
//! continuum of the same [`Conserved`] quantity, under the same driver.
//!
//! # Example
//!
//! ```
//! use ar_core::{Grid, Fill, seed};
//! let grid = Grid::new(20, 1.0).unwrap();
//! assert_eq!(grid.dx(), 0.05);
//! let mut rng = seed::stream(7, 0, seed::Component::Particles);
//! let n = Fill::Rounded.sample(12.3, &mut rng);
//! assert!(n == 12 || n == 13);
//! ```
#![deny(missing_docs)]

pub mod boundary;
mod error;
pub mod exp;
pub mod file;
mod fill;
pub mod grid;
mod lagged;
mod method;
pub mod normal;
pub mod npy;
pub mod seed;
pub mod significance;
mod spectrum;
pub mod stats;
pub mod system;

pub use boundary::{Boundary, Reactions};
pub use error::CoreError;
pub use fill::Fill;
pub use grid::Grid;
pub use lagged::LagCorrelations;
pub use method::{
    Conserved, ContinuumMethod, Crossings, Edge, MassMomentum, ParticleMethod, Side, TrainState,
};
pub use spectrum::{sine_mode, ModeSpectrum, SpectrumLayout};
