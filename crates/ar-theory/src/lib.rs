//! Exact second-moment theory of the algorithm-refinement methods (SPEC §6): the referee
//! every simulation is held against.
//!
//! Every method of the workspace is linear in its mean, and its noise covariance is affine
//! in the state, so one step is `X' = A X + b + eta` with `Cov(eta | X) = Sigma(X)`: the
//! stationary mean solves `(I - A) Xbar = b` and the covariance the discrete Lyapunov
//! equation `C = A C A^T + Sigma(Xbar)`.
//!
//! - [`lyapunov`]: solvers on faer for `C = A C A^T + S` and `A C + C A^T + B = 0`
//!   (symmetric fast path, general path, doubling, Kronecker oracle), each reporting its
//!   residual;
//! - [`affine`]: [`StepBuilder`], which records one step from its elementary random
//!   variables (hops, injections, face noises) and yields `A`, `b`, `Sigma` exactly, and
//!   [`LinearStep`];
//! - [`diffusion`](mod@diffusion): [`diffusion()`](diffusion::diffusion) builds the moments of
//!   any [`ar_core::system::DiffusionSystem`] per docs/algorithms.md;
//! - [`Stationary`]: mean, covariance, two-time correlations `A^k C`, structure factors.
//!
//! # Example
//!
//! Crank–Nicolson at equilibrium has `C = (rho/dx) I` at any `lambda` (SPEC §6):
//!
//! ```
//! use ar_core::system::*;
//! use ar_core::{Fill, Grid};
//! let sys = DiffusionSystem {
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
//! };
//! let th = ar_theory::diffusion::diffusion(&sys).unwrap();
//! assert!(th.residual < 1e-12);
//! for i in 0..10 {
//!     assert!((th.mean[i] - 500.0).abs() < 1e-9);
//!     for j in 0..10 {
//!         let want = if i == j { 500.0 / 0.1 } else { 0.0 };
//!         assert!((th.cov_at(i, j) - want).abs() < 1e-9 * 5000.0);
//!     }
//! }
//! ```
#![deny(missing_docs)]

pub mod affine;
pub mod diffusion;
mod error;
pub mod lyapunov;
mod stationary;
pub mod train;

pub use affine::{Lin, LinearStep, StepBuilder};
pub use error::TheoryError;
pub use stationary::{sine_mode, Stationary};
