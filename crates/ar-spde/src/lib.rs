//! Continuum methods of the algorithm-refinement workspace: finite-volume diffusion,
//! deterministic or fluctuating, with an explicit or a Crank–Nicolson step (docs/algorithms.md); in
//! [`train`] the train model's continuum, and in [`exclusion`] the fluctuating exclusion PDE
//! ([`ExclusionPde`]).
//!
//! The one type is [`Diffusion`], built from [`DiffusionParams`] and driven through the
//! [`ContinuumMethod`](ar_core::ContinuumMethod) trait of `ar-core`; the coupler tells it what
//! lies beyond each end face with an [`Edge`](ar_core::Edge) every step. The step is exactly
//! the one docs/algorithms.md ("Continuum diffusion") defines:
//!
//! - densities `rho_i` (number per length) on cells `0..n`, face `f` between cells `f - 1`
//!   and `f`, `lambda = D dt / dx^2`;
//! - an [`Edge::Density(g)`](ar_core::Edge::Density) is a ghost cell of density `g` one `dx`
//!   away: Fick's law across the end face, plus noise if the face is noisy;
//!   an [`Edge::Transfer(T)`](ar_core::Edge::Transfer) prescribes the mass `T` that enters
//!   through the end face (no Fick flux, no noise);
//! - the noise on face `f` between `a` and `b` is `sqrt(2 D dt / dx * max(0, (a + b)/2)) xi_f`
//!   particles, `xi_f ~ N(0, 1)`, from the *old* state;
//! - **explicit**: `rho_i += (J_i - J_{i+1}) / dx`, `J_f = lambda dx (rho_a - rho_b) + noise`,
//!   stable for `lambda <= 1/2` (checked by [`Diffusion::new`]);
//! - **Crank–Nicolson**: `(I - lambda/2 Lap) rho' = (I + lambda/2 Lap) rho + boundary + noise`,
//!   the ghost value at both time levels, a Neumann row at a Transfer edge, the noise added as
//!   the divergence of the face noise; one tridiagonal (Thomas) solve per step with factors
//!   cached per edge-kind combination.
//!
//! - **walls and rings**: a wall is [`Edge::wall()`](ar_core::Edge::wall), the
//!   prescribed transfer `0` (no Fick flux, no noise); a ring
//!   ([`DiffusionParams::ring`]) joins the last cell to the first through an ordinary seam
//!   face (explicit: one more face; Crank–Nicolson: the cyclic matrix by Sherman–Morrison);
//! - **reactions** ([`DiffusionParams::with_reactions`]): the chemical Langevin
//!   term `dt (k1 - k2 rho_i) + sqrt(dt (k1 + k2 max(0, rho_i)) / dx) xi_i`, from the
//!   start-of-step density in the same update (explicit); Crank–Nicolson takes `-k2 rho` at
//!   `theta = 1/2`, half of it in the implicit matrix (see the `crank_nicolson` module);
//!   a deterministic block (`reaction_noise = false`) has the mean rate alone.
//!
//! [`step`](ar_core::ContinuumMethod::step) returns the masses that entered through the left
//! and right end faces, so that `mass' - mass = left + right` to round-off (the returned
//! Crank–Nicolson transfer at a Density edge is the average of the old and new Fick transfers
//! plus the noise). A cell found negative after a step counts one negative-density event.
//!
//! # Example
//!
//! A deterministic Crank–Nicolson block between two reservoirs relaxes to the linear profile
//! `rho_i = g_L + (i + 1)/(n + 1) (g_R - g_L)` (the ghosts are one `dx` outside), and the
//! steady transfer through it is Fick's `D dt (g_L - g_R) / ((n + 1) dx)` per step; a
//! stochastic block conserves mass to round-off through every fluctuating step.
//!
//! ```
//! use ar_core::seed::{stream, Component};
//! use ar_core::system::Scheme;
//! use ar_core::{ContinuumMethod, Edge};
//! use ar_spde::{Diffusion, DiffusionParams};
//!
//! let (n, dx, d) = (9, 0.1, 1.0);
//! let dt = 0.02; // lambda = 2: beyond the explicit limit, fine for Crank-Nicolson
//! let params = DiffusionParams::deterministic(n, dx, d, dt, Scheme::CrankNicolson);
//! let mut block = Diffusion::new(params, &vec![0.0; n]).unwrap();
//! let (gl, gr) = (1000.0, 2000.0);
//! let mut through = (0.0, 0.0);
//! let mut rng = stream(1, 0, Component::Continuum); // not drawn from: deterministic
//! for _ in 0..400 {
//!     through = block.step(Edge::Density(gl), Edge::Density(gr), &mut rng);
//! }
//! for (i, rho) in block.densities().iter().enumerate() {
//!     let exact = gl + (i + 1) as f64 / (n + 1) as f64 * (gr - gl);
//!     assert!((rho - exact).abs() < 1e-9 * exact);
//! }
//! let fick = d * dt * (gl - gr) / ((n + 1) as f64 * dx);
//! assert!((through.0 - fick).abs() < 1e-9 && (through.1 + fick).abs() < 1e-9);
//!
//! // The fluctuating explicit block of the article (lambda = 0.025), every face noisy.
//! let params = DiffusionParams::stochastic(n, dx, d, 0.025 * dx * dx / d, Scheme::Explicit);
//! let mut block = Diffusion::new(params, &vec![1000.0; n]).unwrap();
//! for _ in 0..100 {
//!     let before = block.mass();
//!     let (left, right) = block.step(Edge::Density(gl), Edge::Transfer(3.0), &mut rng);
//!     assert_eq!(right, 3.0);
//!     assert!((block.mass() - before - left - right).abs() < 1e-10 * before);
//! }
//! assert_eq!(block.negative_events(), 0);
//! ```
#![deny(missing_docs)]

mod crank_nicolson;
mod diffusion;
mod error;
pub mod exclusion;
mod explicit;
mod noise;
mod params;
pub mod train;
mod tridiagonal;

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_bounds;

pub use diffusion::Diffusion;
pub use error::SpdeError;
pub use exclusion::{ExclusionPde, ExclusionPdeParams};
pub use params::DiffusionParams;
