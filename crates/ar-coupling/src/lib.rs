//! Algorithm-refinement hybrids: a particle method in one block of cells, a continuum
//! method in the rest, coupled through handshake cells and flux coupling.
//!
//! This crate composes `ar-particles` and `ar-spde`, which never see each other. There is
//! one coupler, [`Hybrid`], generic over the methods and the conserved quantity they carry
//! (mass for diffusion, mass and momentum for trains): it owns the step order, the
//! handshake, the flux register and the books. It implements [`Simulation`], so the driver
//! runs every system — pure or hybrid, diffusion or train — the same way.
//!
//! - [`Hybrid`] and [`HybridBuilder`]: compose methods by hand.
//! - [`diffusion::DiffusionRun`]: the diffusion systems of a `DiffusionSystem`.
//! - [`train::TrainRun`]: the train-model systems of a `TrainSystem`.
//! - [`exclusion::ExclusionRun`]: the exclusion systems of an `ExclusionSystem`.
//! - [`SystemRun`]: either, from an `ar_core::system::System`.
//!
//! # Example
//!
//! The article's stochastic hybrid (lattice walkers in cells 1..10, a fluctuating explicit
//! PDE in 11..20), run for a while; mass is conserved exactly.
//!
//! ```
//! use ar_core::system::{ContinuumKind, Coupling, DiffusionSystem, Layout, ParticleKind, Scheme};
//! use ar_core::{Fill, Grid};
//! use ar_coupling::{diffusion::DiffusionRun, Simulation, Streams};
//!
//! let grid = Grid::new(20, 1.0).unwrap();
//! let sys = DiffusionSystem {
//!     grid,
//!     diffusion: 1.0,
//!     left_density: 1000.0,
//!     right_density: 1000.0,
//!     dt: 0.025 * grid.dx() * grid.dx(),
//!     layout: Layout {
//!         particle: ParticleKind::LatticeWalkers,
//!         continuum: ContinuumKind::Stochastic,
//!         scheme: Scheme::Explicit,
//!         particle_cells: 0..10,
//!         noisy_faces: None,
//!         handshake: Fill::Poisson,
//!         reservoir: Fill::Poisson,
//!         coupling: Coupling::ParticlesFirst,
//!         substeps: 1,
//!     },
//!     boundaries: Default::default(),
//!     initial_density: None,
//!     reactions: Default::default(),
//! };
//! let mut run = DiffusionRun::new(&sys, 1, 0).unwrap();
//! let mut rngs = Streams::new(1, 0);
//! for _ in 0..1000 {
//!     run.step(&mut rngs);
//! }
//! let mut rho = vec![0.0; 20];
//! run.observe(&mut rho);
//! assert!(rho.iter().all(|r| *r > 500.0 && *r < 1500.0));
//! let books = run.balance();
//! assert!(books.discrepancy().abs() < 1e-9 * (books.left_in + books.right_in));
//! ```
#![deny(missing_docs)]

mod books;
pub mod diffusion;
mod error;
pub mod exclusion;
mod hybrid;
mod system_run;
pub mod train;

pub use books::{Books, FluxRegister, MassBalance, MomentumBalance};
pub use error::CouplingError;
pub use hybrid::{Hybrid, HybridBuilder};
pub use system_run::SystemRun;

use ar_core::seed::{stream, Component, SimRng};
use serde::{Deserialize, Serialize};

/// The random streams of one replica: one per component, so that drawing more numbers in
/// one part never shifts another part.
///
/// Serializes the generators' states exactly: a run checkpointed together with its streams
/// resumes with the same bits.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Streams {
    /// Particle moves, reservoir and handshake fills.
    pub particles: SimRng,
    /// Continuum noise.
    pub continuum: SimRng,
}

impl Streams {
    /// The streams of replica `replica` of master seed `seed` (the initial state has its
    /// own stream, [`Component::Initial`], used once by the constructors).
    pub fn new(seed: u64, replica: u64) -> Self {
        Self {
            particles: stream(seed, replica, Component::Particles),
            continuum: stream(seed, replica, Component::Continuum),
        }
    }
}

/// A system that the driver steps and samples.
pub trait Simulation {
    /// Number of values [`observe`](Simulation::observe) writes: `M` cell densities for
    /// diffusion; `2 M` for trains (passengers per train, then velocities).
    fn observables(&self) -> usize;
    /// Advance one (continuum) step: `substeps` particle steps.
    fn step(&mut self, rngs: &mut Streams);
    /// Write the current observables into `out`. Returns `false` when the sample is not
    /// valid (a train is empty and has no velocity): the caller skips it and counts it.
    fn observe(&self, out: &mut [f64]) -> bool;
    /// The mass books since construction.
    fn balance(&self) -> MassBalance;
    /// Negative-density events of the continuum so far.
    fn negative_events(&self) -> u64;
}
