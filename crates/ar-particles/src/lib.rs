//! Particle methods for diffusion (docs/algorithms.md), in `trains` for the train model, and in
//! [`exclusion`] the exclusion process on sites ([`Exclusion`]).
//!
//! Both diffusion methods run over one *block* of cells (local numbering `0..cells`) with a
//! reservoir, or a handshake cell of the continuum, beyond each end face, and implement
//! [`ar_core::ParticleMethod`]:
//!
//! - [`GaussianWalkers`]: the article's method; walkers at real positions move by
//!   `sqrt(2 D dt) N(0, 1)` per step; the reservoirs are bands of `max(1, ceil(6 sigma/dx))`
//!   cells refilled every step.
//! - [`LatticeWalkers`]: walkers hop to a neighbouring cell with probability
//!   `lambda = D dt / dx^2` each way; a step is one multinomial draw per cell (two
//!   binomials), so its cost does not grow with the number of walkers, and its mean is
//!   exactly the explicit finite-difference scheme.
//!
//! Both are built from a [`WalkerParams`], validate it once ([`ParticleError`] names the
//! parameter and the limit), and never fail while stepping. The exact step of each method
//! is written in `docs/algorithms.md`; every step conserves walkers exactly:
//! `total' = total + left_in + right_in - left_out - right_out`.
//!
//! # Example
//!
//! ```
//! use ar_core::{seed, Fill, ParticleMethod};
//! use ar_particles::{LatticeWalkers, WalkerParams};
//!
//! // 20 cells on [0, 1], D = 1, lambda = 0.025, Poisson reservoirs.
//! let params = WalkerParams::default();
//! assert!((params.lambda() - 0.025).abs() < 1e-12);
//! let mut rng = seed::stream(1, 0, seed::Component::Particles);
//! let mut walkers = LatticeWalkers::new(params, &[1000.0; 20], Fill::Poisson, &mut rng).unwrap();
//! let before = walkers.total();
//! let c = walkers.step_counts(1000.0, 1000.0, &mut rng);
//! // Walkers are conserved exactly.
//! assert_eq!(walkers.total() + c.left_out + c.right_out, before + c.left_in + c.right_in);
//!
//! // Too large a step for hop probabilities: the error names the parameter and the limit.
//! let bad = WalkerParams { dt: 0.01, ..params };
//! let err = LatticeWalkers::new(bad, &[0.0; 20], Fill::Poisson, &mut rng).unwrap_err();
//! assert!(err.to_string().starts_with("dt = 0.01 exceeds the lattice-walker limit"));
//! ```
#![deny(missing_docs)]

mod error;
pub mod exclusion;
mod gaussian;
mod lattice;
pub mod trains;
mod walkers;

pub use error::ParticleError;
pub use exclusion::{Exclusion, ExclusionBoundary, ExclusionParams, SiteEnd};
pub use gaussian::GaussianWalkers;
pub use lattice::LatticeWalkers;
pub use walkers::WalkerParams;
