//! Exact stationary moments of every diffusion method (docs/models.md), built from an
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
//! | pure Gaussian walkers, closed (walls or ring, no reactions) | exact: multinomial, `C = (rho/dx)(I - 1 1^T/M)` |
//! | pure Gaussian walkers, no reservoir, reactions | exact: product-Poisson at `k1 dt / (1 - exp(-k2 dt))` per unit length |
//! | pure Gaussian walkers, one reservoir and one wall, no reactions | product-Poisson at the reservoir density (up to the band's `6 sigma` truncation) |
//! | Gaussian walkers in a hybrid, with rounded reservoirs, or with reservoirs and reactions | [`TheoryError::GaussianHybrid`], [`TheoryError::GaussianRoundedReservoirs`], [`TheoryError::GaussianReservoirReactions`] |
//!
//! Walls, rings and reactions enter the step maps as the simulators apply them:
//! a wall keeps the walkers that would hop out and is a no-flux, noise-free face for the
//! continuum; a ring joins the end cells (a hybrid's continuum cells on both sides of the
//! particle block are one block across the seam); deaths `Bin(N, 1 - exp(-k2 dt))` then
//! births `Poisson(k1 dx dt)` after the hops (noise variance `p (1 - p) N + k1 dx dt`, affine
//! in the state), and the continuum's chemical Langevin term (explicit: old state;
//! Crank–Nicolson: `-k2 rho` at `theta = 1/2`, half in the matrix). A *closed* system (no
//! reservoir, no reactions) conserves `sum_i rho_i` exactly: its mean is the fixed point with
//! the initial total and its covariance the law conditional on the total
//! ([`crate::lyapunov::discrete_conserving`], `C 1 = 0`). Without reservoirs and without
//! degradation but with creation there is no stationary state ([`TheoryError::UnboundedGrowth`]).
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

pub use ar_core::normal::erf;
pub use steps::RoundedHandshake;

use crate::affine::LinearStep;
use crate::{Solver, Stationary, TheoryError};
use ar_core::system::{DiffusionSystem, ParticleKind};
use ar_core::{Boundary, Fill};
use faer::Mat;

/// Choices the theory has to make where the model is not exactly linear.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// `f (1 - f)` of a rounded handshake fill (default: `1/6`).
    pub rounded_handshake: RoundedHandshake,
    /// Gaussian walkers: fine-grid points per `sigma` of the coarser of the two Richardson
    /// grids (default 8).
    pub points_per_sigma: f64,
    /// Threads for the dense products and solves of the Lyapunov solve (default 1; `0` is
    /// also one): the result is bit-identical for any value
    /// ([`crate::lyapunov::threads`]).
    pub threads: usize,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            rounded_handshake: RoundedHandshake::Uniform,
            points_per_sigma: 8.0,
            threads: 1,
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
        ParticleKind::Trains | ParticleKind::Exclusion => {
            return Err(TheoryError::TrainsInDiffusion)
        }
        ParticleKind::GaussianWalkers if l.is_hybrid() => {
            return Err(TheoryError::GaussianHybrid {
                noisy_faces: l.particle_cells.end + 1,
            })
        }
        _ => {}
    }
    let reservoirs = sys.has_reservoir(0) || sys.has_reservoir(1);
    if !reservoirs && sys.reactions.degradation == 0.0 && sys.reactions.creation > 0.0 {
        return Err(TheoryError::UnboundedGrowth);
    }
    if l.particle == ParticleKind::GaussianWalkers {
        return gaussian_walkers(sys, opts);
    }
    let rounded = opts.rounded_handshake;
    let record = |b: &mut crate::StepBuilder| {
        build::record(sys, rounded, b);
        Ok(())
    };
    let step = if sys.is_closed() {
        let rho = sys.initial_density.unwrap_or(0.0);
        LinearStep::build_conserving(m, build::AUX, vec![1.0; m], m as f64 * rho, record)?
    } else {
        LinearStep::build(m, build::AUX, record)?
    };
    let sol = step.covariance_with(opts.threads)?;
    Ok(Stationary::new(
        step.mean.clone(),
        &sol.c,
        sol.residual,
        Solver::Lyapunov(sol.solver),
        Some(step),
    ))
}

fn gaussian_walkers(sys: &DiffusionSystem, opts: &Options) -> Result<Stationary, TheoryError> {
    let m = sys.grid.cells;
    let dx = sys.grid.dx();
    let reservoirs = [sys.has_reservoir(0), sys.has_reservoir(1)];
    let product = |rho: f64| {
        let c = Mat::from_fn(m, m, |i, j| if i == j { rho / dx } else { 0.0 });
        Ok(Stationary::new(
            vec![rho; m],
            &c,
            0.0,
            Solver::ProductPoisson,
            None,
        ))
    };
    if sys.is_closed() {
        // Uniform positions given the total: multinomial cell counts.
        let rho = sys.initial_density.unwrap_or(0.0);
        let c = Mat::from_fn(m, m, |i, j| {
            rho / dx * (f64::from(u8::from(i == j)) - 1.0 / m as f64)
        });
        return Ok(Stationary::new(
            vec![rho; m],
            &c,
            0.0,
            Solver::Multinomial,
            None,
        ));
    }
    if reservoirs == [false, false] {
        // Walls or a ring with reactions: a uniform Poisson process is invariant under the
        // moves, the thinning and the uniform births; its density solves
        // rho = (1 - p) rho + k1 dt.
        let r = sys.reactions;
        return product(r.creation * sys.dt / r.death_probability(sys.dt));
    }
    if sys.reactions.is_active() {
        return Err(TheoryError::GaussianReservoirReactions);
    }
    if sys.layout.reservoir != Fill::Poisson {
        return Err(TheoryError::GaussianRoundedReservoirs);
    }
    if reservoirs != [true, true] {
        // One reservoir and one wall: the uniform Poisson process at the reservoir density
        // is invariant (mirrored moves preserve it).
        let g = if reservoirs[0] {
            sys.left_density
        } else {
            sys.right_density
        };
        debug_assert!(sys.boundaries.contains(&Boundary::Wall));
        return product(g);
    }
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
#[cfg(test)]
mod tests_bounds;
