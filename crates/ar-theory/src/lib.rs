//! Exact second-moment theory of the algorithm-refinement methods (docs/models.md): the referee
//! every simulation is held against.
//!
//! Every method of the workspace is linear in its mean, and its noise covariance is affine
//! in the state, so one step is `X' = A X + b + eta` with `Cov(eta | X) = Sigma(X)`: the
//! stationary mean solves `(I - A) Xbar = b` and the covariance the discrete Lyapunov
//! equation `C = A C A^T + Sigma(Xbar)`.
//!
//! The entry point is [`moments()`]: any [`ar_core::system::System`] and a [`Request`] (lags,
//! spectrum layout) in, one [`Moments`] out: mean, covariance, lag-`k` correlations
//! `A^k C`, the static structure factor `S(k) = phi_k^T C phi_k` on the Dirichlet sine
//! modes, expected periodograms where a one-step map exists, velocities for trains, the
//! relative residual, what the theory is ([`TheoryKind`]) and which solver ran
//! ([`Solver`]). Underneath:
//!
//! - [`lyapunov`]: solvers on faer for `C = A C A^T + S` and `A C + C A^T + B = 0`
//!   (symmetric fast path, general path, doubling, Kronecker oracle), each reporting its
//!   residual;
//! - [`affine`]: [`StepBuilder`], which records one step from its elementary random
//!   variables (hops, injections, face noises) and yields `A`, `b`, `Sigma` exactly, and
//!   [`LinearStep`];
//! - [`diffusion`](mod@diffusion): [`diffusion()`](diffusion::diffusion) builds the moments of
//!   any [`ar_core::system::DiffusionSystem`] per docs/algorithms.md;
//!   [`train`]: the train model's theories;
//! - [`Stationary`]: mean, covariance, two-time correlations `A^k C`, periodograms;
//! - [`StructureFactor`]: `S(k)` for every `k` by one pass over `C` and a cosine sum, `O(M^2)`,
//!   for theory and measured covariances alike; the modes are [`ar_core::sine_mode`];
//! - [`cost`]: [`theory_cost`], the memory and work of a theory before it runs;
//! - [`exclusion`]: the exact references of the exclusion process (TASEP by the matrix
//!   product, the symmetric chain's closed second moments and Spohn's closed form, the ring,
//!   the shock diffusion) and the exact covariance of the symmetric exclusion PDE.
//!
//! # Example
//!
//! Crank–Nicolson at equilibrium has `C = (rho/dx) I` at any `lambda`, so every
//! sine mode has `S(k) = rho/dx`:
//!
//! ```
//! use ar_core::system::*;
//! use ar_core::{Fill, Grid};
//! let sys = System::Diffusion(DiffusionSystem {
//!     grid: Grid::new(10, 1.0).unwrap(),
//!     diffusion: 1.0,
//!     left_density: 500.0,
//!     right_density: 500.0,
//!     dt: 0.01, // lambda = 1: far beyond the explicit limit
//!     layout: Layout {
//!         particle: ParticleKind::None,
//!         continuum: ContinuumKind::Stochastic,
//!         scheme: Scheme::CrankNicolson,
//!         particle_cells: 0..0,
//!         noisy_faces: None,
//!         handshake: Fill::Poisson,
//!         reservoir: Fill::Poisson,
//!         coupling: Coupling::ParticlesFirst,
//!         substeps: 1,
//!     },
//!     boundaries: Default::default(),
//!     initial_density: None,
//!     reactions: Default::default(),
//! });
//! let request = ar_theory::Request { lags: vec![0, 5], ..Default::default() };
//! let th = ar_theory::moments(&sys, &request).unwrap();
//! assert_eq!(th.kind, ar_theory::TheoryKind::Exact);
//! assert_eq!(th.kind.to_string(), "exact");
//! assert!(th.residual < 1e-12);
//! for i in 0..10 {
//!     assert!((th.mean[i] - 500.0).abs() < 1e-9);
//!     for j in 0..10 {
//!         let want = if i == j { 500.0 / 0.1 } else { 0.0 };
//!         assert!((th.cov[i * 10 + j] - want).abs() < 1e-9 * 5000.0);
//!     }
//! }
//! assert!(th.structure_factor.iter().all(|s| (s - 5000.0).abs() < 1e-9 * 5000.0));
//! assert_eq!(th.lags[0].density, th.cov); // lag 0 is C itself
//! ```
#![deny(missing_docs)]

pub mod advice;
pub mod affine;
pub mod cost;
pub mod diffusion;
mod error;
pub mod exclusion;
mod lags;
pub mod lyapunov;
mod moments;
pub mod relaxation;
mod stationary;
mod structure;
pub mod train;

pub use affine::{Lin, LinearStep, StepBuilder};
pub use cost::{theory_cost, TheoryCost};
pub use error::TheoryError;
pub use lags::PLAIN_BUDGET;
pub use moments::{
    moments, moments_with, Lag, Moments, Request, Solver, SpectrumLayout, TheoryKind, Velocities,
};
pub use relaxation::slowest_relaxation_time;
pub use stationary::Stationary;
pub use structure::{structure_factor, StructureFactor};
