//! Diffusion systems built from a [`DiffusionSystem`]: walkers and the diffusion PDE in the
//! generic [`Hybrid`], one instance per particle method.

use crate::{CouplingError, Hybrid, MassBalance, Simulation, Streams};
use ar_core::seed::{stream, Component};
use ar_core::system::{ContinuumKind, DiffusionSystem, ParticleKind};
use ar_core::{Boundary, Fill, ParticleMethod};
use ar_particles::{GaussianWalkers, LatticeWalkers, WalkerParams};
use ar_spde::{Diffusion, DiffusionParams};
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// A diffusion system of any layout.
///
/// Serializes its whole state: serialize it with the run's [`Streams`] mid-way, restore
/// both, and the continued run is bit-identical to one never interrupted.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum DiffusionRun {
    /// Lattice walkers (or no particles) with continuum blocks.
    Lattice(Hybrid<LatticeWalkers, Diffusion>),
    /// Gaussian walkers with continuum blocks.
    Gaussian(Hybrid<GaussianWalkers, Diffusion>),
}

impl DiffusionRun {
    /// Build replica `replica` of master seed `seed`. Particles start from
    /// [`DiffusionSystem::initial_profile`] with Poisson counts (the equilibrium law of
    /// ideal walkers), drawn from the replica's [`Component::Initial`] stream; in a closed
    /// system (no reservoir, no reactions) every particle cell holds exactly
    /// `initial_density dx` walkers instead, the same in every replica.
    /// Continuum cells start at the profile. On a ring the continuum cells on both sides of
    /// the particle block are one block that wraps around (see [`Hybrid`]).
    ///
    /// # Errors
    /// The system's validation error, or a method's own.
    pub fn new(sys: &DiffusionSystem, seed: u64, replica: u64) -> Result<Self, CouplingError> {
        sys.validate()?;
        let l = &sys.layout;
        let m = sys.grid.cells;
        let dx = sys.grid.dx();
        let profile = sys.initial_profile();
        let ring = sys.is_periodic();
        let block = l.particle_cells.clone();
        let hybrid_ring = ring && l.is_hybrid();
        let mut rng = stream(seed, replica, Component::Initial);
        // A continuum block over global cells `cells` (consecutive modulo M).
        let make_c = |cells: Vec<usize>| -> Result<Option<Diffusion>, CouplingError> {
            if cells.is_empty() || l.continuum == ContinuumKind::None {
                return Ok(None);
            }
            let n = cells.len();
            // Local face f lies left of local cell f; the last one right of the last cell.
            let noisy = (0..=n)
                .map(|f| l.face_is_noisy(if f < n { cells[f] } else { cells[n - 1] + 1 }))
                .collect();
            let params = DiffusionParams {
                cells: n,
                dx,
                diffusion: sys.diffusion,
                dt: sys.continuum_dt(),
                scheme: l.scheme,
                noisy,
                periodic: ring && !hybrid_ring,
                reactions: sys.reactions,
                reaction_noise: l.continuum == ContinuumKind::Stochastic,
            };
            let init: Vec<f64> = cells.iter().map(|&i| profile[i]).collect();
            Ok(Some(Diffusion::new(params, &init)?))
        };
        let (left, right) = if hybrid_ring {
            (
                None,
                make_c((block.end..m).chain(0..block.start).collect())?,
            )
        } else {
            let [lb, rb] = l.continuum_blocks(m);
            (make_c(lb.collect())?, make_c(rb.collect())?)
        };
        // What the particle block sees beyond each end: the outer boundary where it
        // touches one (not on a hybrid ring, whose ends are both interfaces).
        let outer = |touches: bool| touches && !hybrid_ring;
        let end_of = |touches: bool, side: usize| {
            if outer(touches) {
                sys.boundaries[side]
            } else {
                Boundary::Reservoir
            }
        };
        let fill_for = |touches: bool| {
            if outer(touches) {
                l.reservoir
            } else {
                l.handshake
            }
        };
        let (at_l, at_r) = (block.start == 0, block.end == m);
        let wp = WalkerParams {
            cells: block.len(),
            dx,
            diffusion: sys.diffusion,
            dt: sys.dt,
            left_fill: fill_for(at_l),
            right_fill: fill_for(at_r),
            left_boundary: end_of(at_l, 0),
            right_boundary: end_of(at_r, 1),
            reactions: sys.reactions,
        };
        let init = &profile[block.clone()];
        let exact = if sys.is_closed() {
            sys.initial_walkers()
        } else {
            None
        };
        Ok(match l.particle {
            ParticleKind::GaussianWalkers => {
                let p = match exact {
                    Some(n) => GaussianWalkers::uniform(wp, n, &mut rng)?,
                    None => GaussianWalkers::new(wp, init, Fill::Poisson, &mut rng)?,
                };
                DiffusionRun::Gaussian(compose(Some(p), block, left, right, sys)?)
            }
            ParticleKind::LatticeWalkers => {
                let p = match exact {
                    Some(n) => LatticeWalkers::uniform(wp, n)?,
                    None => LatticeWalkers::new(wp, init, Fill::Poisson, &mut rng)?,
                };
                DiffusionRun::Lattice(compose(Some(p), block, left, right, sys)?)
            }
            ParticleKind::None => DiffusionRun::Lattice(compose(None, block, left, right, sys)?),
            ParticleKind::Trains | ParticleKind::Exclusion => {
                return Err(CouplingError::WrongModel {
                    particle: l.particle,
                    model: "diffusion",
                })
            }
        })
    }
}

/// The hybrid of the blocks with the system's reservoirs, walls, ring and coupling.
fn compose<P: ParticleMethod<Q = f64>>(
    particles: Option<P>,
    block: Range<usize>,
    left: Option<Diffusion>,
    right: Option<Diffusion>,
    sys: &DiffusionSystem,
) -> Result<Hybrid<P, Diffusion>, CouplingError> {
    let mut b = Hybrid::builder(sys.left_density, sys.right_density)
        .walls(sys.boundaries.map(|e| e == Boundary::Wall));
    if sys.is_periodic() {
        b = b.ring();
    }
    if let Some(p) = particles {
        b = b.particles(block, p);
    }
    if let Some(c) = left {
        b = b.continuum_left(c);
    }
    if let Some(c) = right {
        b = b.continuum_right(c);
    }
    b.coupling(sys.layout.coupling, sys.layout.substeps)?
        .build()
}

macro_rules! each {
    ($s:expr, $h:ident => $e:expr) => {
        match $s {
            DiffusionRun::Lattice($h) => $e,
            DiffusionRun::Gaussian($h) => $e,
        }
    };
}

impl Simulation for DiffusionRun {
    fn observables(&self) -> usize {
        each!(self, h => h.observables())
    }
    fn step(&mut self, rngs: &mut Streams) {
        each!(self, h => Simulation::step(h, rngs))
    }
    fn observe(&self, out: &mut [f64]) -> bool {
        each!(self, h => h.observe(out))
    }
    fn balance(&self) -> MassBalance {
        each!(self, h => h.balance())
    }
    fn negative_events(&self) -> u64 {
        each!(self, h => Simulation::negative_events(h))
    }
}
