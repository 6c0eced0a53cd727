//! The run driver: replicas of any [`Simulation`] stepped, observed, checkpointed and merged
//! in replica order.
//!
//! The driver owns the loop; the simulation only steps and reports its observables. It
//! never sees a concrete model: a closure builds replica `r` of master seed `seed`, and
//! every replica is stepped with its own [`Streams`](ar_coupling::Streams)`::new(seed, r)`.
//! Replicas run on a rayon pool of the requested size and are merged in replica order, so
//! the result has the same bits for any thread count.
//!
//! | type | what it is |
//! |---|---|
//! | [`Plan`] | seed, replicas, threads, steps, burn-in, sampling, batches, lags, spectrum; validated once |
//! | [`Driver`] | runs a plan, with optional [`Checkpoints`], an interrupt flag and a progress callback |
//! | [`RunResult`] | the built-in statistics: equal-time covariances of the `M` cell values (and of `M` velocities), two-time correlations at the lags, the mode spectrum, mass books |
//! | [`Observer`] | a user statistic: recorded per step, saved in checkpoints, merged in replica order |
//! | [`MiddleCurrent`], [`ShockTracker`] | observers of the exclusion model: the current through a face, a shock's position |
//! | [`Outcome`], [`Finished`] | the merged result, the merged observer and the final simulations, or an interrupted run |
//! | [`health`] | per-cell rows with errors against theory, the largest \|z\|, a threshold and verdict, warnings |
//! | [`DriverError`] | every way a run can fail, found before the first step where possible |
//!
//! The interrupt flag is an `Arc<AtomicBool>` looked at (a relaxed load) before every step,
//! so a stop takes one step and a save; progress and wall-time saves look at the clock
//! every 10 to 100 ms of stepping.
//!
//! # Example
//!
//! Two replicas of the article's stochastic hybrid (lattice walkers in cells 1..10, a
//! fluctuating explicit PDE in 11..20), 4000 steps after a burn-in of 1000, sampled every
//! other step:
//!
//! ```
//! use ar_core::system::{ContinuumKind, Coupling, DiffusionSystem, Layout, ParticleKind, Scheme};
//! use ar_core::{Fill, Grid};
//! use ar_coupling::diffusion::DiffusionRun;
//! use ar_driver::{Driver, Plan};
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
//! let plan = Plan::default()
//!     .with_seed(1)
//!     .with_replicas(0..2)
//!     .with_steps(4000)
//!     .with_burn_in(1000)
//!     .with_sample_every(2);
//! let run = Driver::new(plan)?
//!     .run(|seed, replica| DiffusionRun::new(&sys, seed, replica))?
//!     .into_finished()?;
//! let rho = &run.result.density;
//! assert_eq!(rho.count(), 2 * 2000);
//! assert!((rho.mean(14).value - 1000.0).abs() < 100.0);
//! assert_eq!(run.sims.len(), 2);
//! # Ok::<(), ar_driver::DriverError>(())
//! ```
//!
//! A user observer, checkpoints and a resumed run are shown in
//! `examples/examples/driver_resume.rs`.
#![deny(missing_docs)]

mod checkpoint;
mod driver;
mod error;
pub mod health;
mod observer;
mod observers;
mod plan;
mod replica;
mod stats;

pub use checkpoint::{read_state_arrays, Checkpoints, SaveEvery};
pub use driver::{Driver, Finished, Outcome};
pub use error::DriverError;
pub use observer::{Observation, Observer, Setup};
pub use observers::{Estimate, MiddleCurrent, ShockRow, ShockTracker};
pub use plan::{Plan, SpectrumLayout, BATCHES};
pub use stats::RunResult;

#[doc(no_inline)]
pub use ar_coupling::Simulation;
