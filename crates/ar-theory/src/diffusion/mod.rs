//! Exact stationary moments of every diffusion method (SPEC §6), built from an
//! [`ar_core::system::DiffusionSystem`] exactly per docs/algorithms.md.
//!
//! The state is the `M` cell densities (particle cells as `N_i / dx`), sampled at the ends
//! of continuum steps. One continuum step is recorded with [`StepBuilder`](crate::StepBuilder) (module
//! [`crate::affine`]): multinomial hops, Poisson or rounded injections, Gaussian face noises,
//! Fick fluxes, the Crank–Nicolson solve, the handshake, the interface transfer and, for
//! `reflux`, the provisional step, the `K` interpolated substeps and the register
//! correction (for `implicit-reflux`, the closed-interface step, the `K` substeps against
//! the interpolated and transfer-shifted handshake, and the transfer through the implicit
//! operator), in the order the simulators perform them. Then `(I - A) Xbar = b` and
//! `C = A C A^T + Sigma(Xbar)`.
//!
//! | system | theory |
//! |---|---|
//! | pure continuum (deterministic, stochastic, half-stochastic; explicit, Crank–Nicolson) | exact |
//! | pure lattice walkers, poisson or rounded reservoirs | exact (rounded: its `lambda^2 f(1-f) + lambda(1-lambda) m` at the fixed reservoir) |
//! | lattice-walker hybrids, poisson handshake, `particles-first`, `reflux` or `implicit-reflux` | exact |
//! | lattice-walker hybrids, rounded handshake | `E[f(1-f)]` approximated ([`RoundedHandshake`]) |
//! | pure Gaussian walkers, poisson reservoirs | exact up to the quadrature of the integral equation (module `gaussian`); no step map |
//! | Gaussian walkers in a hybrid, or with rounded reservoirs | [`TheoryError::GaussianHybrid`], [`TheoryError::GaussianRoundedReservoirs`] |
//!
//! The refluxing designs compared in docs/refluxing.md (including two that are not shipped
//! couplings) have their builders in [`designs`].
//!
//! Exactness holds away from the negative-density clamp of the face noise (`rhobar` is taken
//! at the mean) and of the handshake fill.

mod build;
pub mod designs;
mod gaussian;
mod implicit_reflux;
mod steps;

pub use gaussian::erf;
pub use steps::RoundedHandshake;

use crate::affine::LinearStep;
use crate::{Solver, Stationary, TheoryError};
use ar_core::system::{DiffusionSystem, ParticleKind};
use ar_core::Fill;
use faer::Mat;

/// Choices the theory has to make where the model is not exactly linear.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// `f (1 - f)` of a rounded handshake fill (default: `1/6`).
    pub rounded_handshake: RoundedHandshake,
    /// Gaussian walkers: fine-grid points per `sigma` of the coarser of the two Richardson
    /// grids (default 8).
    pub points_per_sigma: f64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            rounded_handshake: RoundedHandshake::Uniform,
            points_per_sigma: 8.0,
        }
    }
}

/// The exact stationary moments of `sys` with default [`Options`]:
/// mean `(I - A) Xbar = b`, covariance `C = A C A^T + Sigma(Xbar)`.
///
/// # Errors
/// [`TheoryError::System`] for an invalid system; [`TheoryError::GaussianHybrid`] for Gaussian
/// walkers in a hybrid (the message names the half-stochastic stand-in),
/// [`TheoryError::GaussianRoundedReservoirs`], [`TheoryError::TrainsInDiffusion`]; solver
/// errors as [`crate::lyapunov::discrete`].
pub fn diffusion(sys: &DiffusionSystem) -> Result<Stationary, TheoryError> {
    diffusion_with(sys, &Options::default())
}

/// [`diffusion`] with explicit [`Options`].
///
/// # Errors
/// As [`diffusion`].
pub fn diffusion_with(sys: &DiffusionSystem, opts: &Options) -> Result<Stationary, TheoryError> {
    sys.validate()?;
    let m = sys.grid.cells;
    let l = &sys.layout;
    match l.particle {
        ParticleKind::Trains => return Err(TheoryError::TrainsInDiffusion),
        ParticleKind::GaussianWalkers if l.is_hybrid() => {
            return Err(TheoryError::GaussianHybrid {
                noisy_faces: l.particle_cells.end + 1,
            })
        }
        ParticleKind::GaussianWalkers => return gaussian_walkers(sys, opts),
        _ => {}
    }
    let rounded = opts.rounded_handshake;
    let step = LinearStep::build(m, build::AUX, |b| {
        build::record(sys, rounded, b);
        Ok(())
    })?;
    let sol = step.covariance()?;
    Ok(Stationary::new(
        step.mean.clone(),
        &sol.c,
        sol.residual,
        Solver::Lyapunov(sol.solver),
        Some(step),
    ))
}

fn gaussian_walkers(sys: &DiffusionSystem, opts: &Options) -> Result<Stationary, TheoryError> {
    if sys.layout.reservoir != Fill::Poisson {
        return Err(TheoryError::GaussianRoundedReservoirs);
    }
    let m = sys.grid.cells;
    let dx = sys.grid.dx();
    let sigma = (2.0 * sys.diffusion * sys.dt).sqrt();
    let (mean, err) = gaussian::gaussian_means(
        m,
        dx,
        sigma,
        sys.left_density,
        sys.right_density,
        opts.points_per_sigma,
    );
    let c = Mat::from_fn(
        m,
        m,
        |i, j| if i == j { mean[i].max(0.0) / dx } else { 0.0 },
    );
    Ok(Stationary::new(
        mean,
        &c,
        err,
        Solver::GaussianIntegralEquation,
        None,
    ))
}

#[cfg(test)]
mod tests;
