//! Diffusion systems built from a [`DiffusionSystem`]: walkers and the diffusion PDE in the
//! generic [`Hybrid`], one instance per particle method.

use crate::{CouplingError, Hybrid, MassBalance, Simulation, Streams};
use ar_core::seed::{stream, Component};
use ar_core::system::{ContinuumKind, DiffusionSystem, ParticleKind};
use ar_core::{Fill, ParticleMethod};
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
    /// Build replica `replica` of master seed `seed`: particles start from the linear
    /// profile with Poisson counts (the equilibrium law of ideal walkers), drawn from the
    /// replica's [`Component::Initial`] stream; continuum cells start at the linear profile.
    ///
    /// # Errors
    /// The system's validation error, or a method's own.
    pub fn new(sys: &DiffusionSystem, seed: u64, replica: u64) -> Result<Self, CouplingError> {
        sys.validate()?;
        let l = &sys.layout;
        let m = sys.grid.cells;
        let dx = sys.grid.dx();
        let profile = sys.linear_profile();
        let [lb, rb] = l.continuum_blocks(m);
        let block = l.particle_cells.clone();
        let mut rng = stream(seed, replica, Component::Initial);
        let make_c = |r: &Range<usize>| -> Result<Option<Diffusion>, CouplingError> {
            if r.is_empty() || l.continuum == ContinuumKind::None {
                return Ok(None);
            }
            let noisy = (r.start..=r.end).map(|f| l.face_is_noisy(f)).collect();
            let params = DiffusionParams {
                cells: r.len(),
                dx,
                diffusion: sys.diffusion,
                dt: sys.continuum_dt(),
                scheme: l.scheme,
                noisy,
            };
            Ok(Some(Diffusion::new(params, &profile[r.clone()])?))
        };
        let (left, right) = (make_c(&lb)?, make_c(&rb)?);
        let fill_for = |touches_boundary: bool| {
            if touches_boundary {
                l.reservoir
            } else {
                l.handshake
            }
        };
        let wp = WalkerParams {
            cells: block.len(),
            dx,
            diffusion: sys.diffusion,
            dt: sys.dt,
            left_fill: fill_for(block.start == 0),
            right_fill: fill_for(block.end == m),
        };
        let init = &profile[block.clone()];
        Ok(match l.particle {
            ParticleKind::GaussianWalkers => {
                let p = GaussianWalkers::new(wp, init, Fill::Poisson, &mut rng)?;
                DiffusionRun::Gaussian(compose(Some(p), block, left, right, sys)?)
            }
            ParticleKind::LatticeWalkers => {
                let p = LatticeWalkers::new(wp, init, Fill::Poisson, &mut rng)?;
                DiffusionRun::Lattice(compose(Some(p), block, left, right, sys)?)
            }
            ParticleKind::None => DiffusionRun::Lattice(compose(None, block, left, right, sys)?),
            ParticleKind::Trains => {
                return Err(CouplingError::WrongModel {
                    particle: l.particle,
                    model: "diffusion",
                })
            }
        })
    }
}

/// The hybrid of the blocks with the system's reservoirs and coupling.
fn compose<P: ParticleMethod<Q = f64>>(
    particles: Option<P>,
    block: Range<usize>,
    left: Option<Diffusion>,
    right: Option<Diffusion>,
    sys: &DiffusionSystem,
) -> Result<Hybrid<P, Diffusion>, CouplingError> {
    let mut b = Hybrid::builder(sys.left_density, sys.right_density);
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
