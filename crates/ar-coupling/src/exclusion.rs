//! Exclusion systems built from an [`ExclusionSystem`] (ASEP on sites and the fluctuating
//! exclusion PDE) in the generic [`Hybrid`], mass the conserved quantity:
//!
//! - **Particles** ([`Exclusion`]): the block's outer ends are Bernoulli reservoirs of the
//!   system's occupations; an end at an interface is a [`SiteEnd::Ghost`]: a ghost cell of
//!   `S` sites filled at the start of every step with independent Bernoulli draws of the
//!   neighbouring continuum cell's occupation `n / S` (clamped into `[0, 1]`), with a
//!   reservoir of that occupation beyond it. What crosses the face between ghost and block
//!   is the interface transfer.
//! - **Continuum** ([`ExclusionPde`]): every face noisy for `continuum = "stochastic"`,
//!   none for `"deterministic"`; the face next to the particle block is a prescribed
//!   transfer (the particles' crossings).
//! - **Rings**: a pure particle ring is a ring of `M S` sites, a pure continuum ring a
//!   periodic PDE block; a hybrid ring has ghosts at both ends of the particle block and one
//!   continuum block that wraps around (see [`Hybrid`]).
//!
//! Every site starts as an independent Bernoulli draw of its cell's
//! [`ExclusionSystem::initial_profile`] (from the replica's [`Component::Initial`]
//! stream); continuum cells start at the profile, except from a Bernoulli step
//! ([`ExclusionStart::Step`], the shock measurement) with a stochastic continuum, whose
//! cells start at `n / S` with `n ~ Binomial(S, u)` (the cell law of the Bernoulli sites,
//! drawn after the particle sites): a continuum started at the mean would need its
//! cell-scale relaxation time `S^2 / (2D)` to build the fluctuations that move the shock.

use crate::{CouplingError, Hybrid};
use ar_core::seed::{stream, Component};
use ar_core::system::{ContinuumKind, ExclusionStart, ExclusionSystem, ParticleKind};
use ar_particles::{Exclusion, ExclusionBoundary, ExclusionParams, SiteEnd};
use ar_spde::{ExclusionPde, ExclusionPdeParams};
use rand::Rng;

/// An exclusion run of any layout.
///
/// Serializes its whole state: serialize it with the run's [`Streams`](crate::Streams)
/// mid-way, restore both, and the continued run is bit-identical to one never interrupted.
pub type ExclusionRun = Hybrid<Exclusion, ExclusionPde>;

impl Hybrid<Exclusion, ExclusionPde> {
    /// Build replica `replica` of master seed `seed` (module page).
    ///
    /// # Errors
    /// The system's validation error, or a method's own.
    pub fn new(
        sys: &ExclusionSystem,
        seed: u64,
        replica: u64,
    ) -> Result<ExclusionRun, CouplingError> {
        sys.validate()?;
        let l = &sys.layout;
        let m = sys.cells;
        if !matches!(l.particle, ParticleKind::Exclusion | ParticleKind::None) {
            return Err(CouplingError::WrongModel {
                particle: l.particle,
                model: "exclusion",
            });
        }
        let profile = sys.initial_profile();
        let block = l.particle_cells.clone();
        let ring = sys.periodic;
        let hybrid_ring = ring && l.is_hybrid();
        let mut rng = stream(seed, replica, Component::Initial);
        let binomial =
            sys.start == ExclusionStart::Step && l.continuum == ContinuumKind::Stochastic;
        let make_c = |cells: Vec<usize>,
                      rng: &mut ar_core::seed::SimRng|
         -> Result<Option<ExclusionPde>, CouplingError> {
            if cells.is_empty() || l.continuum == ContinuumKind::None {
                return Ok(None);
            }
            let n = cells.len();
            let params = ExclusionPdeParams {
                noisy: vec![l.continuum == ContinuumKind::Stochastic; n + 1],
                periodic: ring && !hybrid_ring,
                ..ExclusionPdeParams::stochastic(
                    n,
                    sys.sites_per_cell,
                    sys.right_rate,
                    sys.left_rate,
                    sys.dt,
                )
            };
            let s = sys.sites_per_cell;
            let init: Vec<f64> = cells
                .iter()
                .map(|&i| {
                    if binomial {
                        let n = (0..s).filter(|_| rng.random::<f64>() < profile[i]).count();
                        n as f64 / s as f64
                    } else {
                        profile[i]
                    }
                })
                .collect();
            Ok(Some(ExclusionPde::new(params, &init)?))
        };
        let mut b = Hybrid::builder(sys.left_density, sys.right_density);
        if ring {
            b = b.ring();
        }
        if l.particle == ParticleKind::Exclusion {
            let end = |outer: bool| {
                if outer && !hybrid_ring {
                    SiteEnd::Reservoir
                } else {
                    SiteEnd::Ghost
                }
            };
            let boundary = if ring && !l.is_hybrid() {
                ExclusionBoundary::Periodic
            } else {
                ExclusionBoundary::Open {
                    left: end(block.start == 0),
                    right: end(block.end == m),
                }
            };
            let params = ExclusionParams {
                cells: block.len(),
                sites_per_cell: sys.sites_per_cell,
                right_rate: sys.right_rate,
                left_rate: sys.left_rate,
                dt: sys.dt,
                boundary,
            };
            let p = Exclusion::new(params, &profile[block.clone()], &mut rng)?;
            b = b.particles(block.clone(), p);
        }
        let (left, right) = if hybrid_ring {
            (
                None,
                make_c((block.end..m).chain(0..block.start).collect(), &mut rng)?,
            )
        } else {
            let [lb, rb] = l.continuum_blocks(m);
            let left = make_c(lb.collect(), &mut rng)?;
            (left, make_c(rb.collect(), &mut rng)?)
        };
        if let Some(c) = left {
            b = b.continuum_left(c);
        }
        if let Some(c) = right {
            b = b.continuum_right(c);
        }
        b.build()
    }
}
