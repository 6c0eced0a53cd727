//! Validated descriptions of a whole system: what the CLI reads from a config, what the
//! coupler builds a simulation from, and what `ar-theory` builds the exact moments from.
//!
//! Keeping one description in the shared crate lets the simulators and the theory agree on
//! every parameter without depending on each other. [`DiffusionSystem::validate`] and
//! [`TrainSystem::validate`] check everything once; errors name the [`Param`] and the
//! limit, and a front end maps the parameter to the key its user wrote.

use crate::{Boundary, Fill, Grid, Reactions};
use serde::{Deserialize, Serialize};
use std::ops::Range;
use thiserror::Error;

mod conflict;
mod diffusion;
mod errors;
mod exclusion;
mod train;
pub use conflict::Conflict;
pub use diffusion::DiffusionSystem;
use errors::{non_negative, positive};
pub use errors::{unstable_text, Bound, Param, SystemError};
pub use exclusion::{ExclusionStart, ExclusionSystem};
pub use train::{Platform, TrainSystem};

/// The particle method of a system.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ParticleKind {
    /// No particles (a pure continuum, or the half-stochastic stand-in).
    None,
    /// Independent walkers at real positions with Gaussian steps.
    GaussianWalkers,
    /// Walkers hopping between cells, one multinomial draw per cell.
    LatticeWalkers,
    /// The event-driven train model.
    Trains,
    /// The exclusion process on sites (`physics.model = "exclusion"`).
    Exclusion,
}

/// The continuum method of a system.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ContinuumKind {
    /// No continuum (a pure particle run).
    None,
    /// Fick's law only.
    Deterministic,
    /// Fick's law plus the white face noise of variance `2 D rho`.
    Stochastic,
}

/// Time discretisation of the continuum's diffusive part.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scheme {
    /// Forward Euler: stable for `lambda <= 1/2`.
    #[default]
    Explicit,
    /// Trapezoidal (`theta = 1/2`): unconditionally stable, one tridiagonal solve a step.
    CrankNicolson,
}

/// How the particle and continuum regions are advanced in time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Coupling {
    /// Equal steps; particles move first and their crossings are the interface flux.
    #[default]
    ParticlesFirst,
    /// The continuum takes one step of `substeps * dt`, the particles `substeps` steps of
    /// `dt`, and a flux register corrects the continuum cells next to the interface.
    Reflux,
    /// Unequal steps whose particle transfer enters the continuum's implicit solve: the
    /// continuum steps `substeps * dt` with the interface closed, the particles take
    /// `substeps` steps against a handshake that follows that step in time and the transfer
    /// so far, and the summed transfer is then given to the continuum exactly as if it had
    /// been the closed face's prescribed transfer (`docs/refluxing.md`).
    ImplicitReflux,
}

impl Coupling {
    /// The config name (`"particles-first"`, `"reflux"`, `"implicit-reflux"`).
    pub fn name(&self) -> &'static str {
        match self {
            Coupling::ParticlesFirst => "particles-first",
            Coupling::Reflux => "reflux",
            Coupling::ImplicitReflux => "implicit-reflux",
        }
    }

    /// Does the continuum take `substeps` particle steps at once?
    pub fn unequal_steps(&self) -> bool {
        !matches!(self, Coupling::ParticlesFirst)
    }
}

/// Which model a layout belongs to (what its particle method may be).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Model {
    Diffusion,
    Train,
    Exclusion,
}

/// The method layout shared by the diffusion, train and exclusion systems.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Layout {
    /// Particle method.
    pub particle: ParticleKind,
    /// Continuum method.
    pub continuum: ContinuumKind,
    /// Continuum time scheme.
    pub scheme: Scheme,
    /// The particle cells, 0-based half-open (`interface = I` is `0..I`; the config's
    /// `particle_cells = [a, b]`, 1-based inclusive, is `a-1..b`). With no continuum it is
    /// the whole grid; with no particles it is empty.
    pub particle_cells: Range<usize>,
    /// Half-stochastic systems: only global faces `0..noisy_faces` carry noise. `None`: every
    /// face of a stochastic continuum is noisy.
    pub noisy_faces: Option<usize>,
    /// Fill rule of handshake cells.
    pub handshake: Fill,
    /// Fill rule of the two outer reservoirs.
    pub reservoir: Fill,
    /// Time coupling.
    pub coupling: Coupling,
    /// Particle steps per continuum step (`K >= 1`; `1` unless `coupling` is `reflux` or
    /// `implicit-reflux`).
    pub substeps: usize,
}

impl Layout {
    /// The continuum blocks: the cells left and right of the particle block (each may be
    /// empty).
    pub fn continuum_blocks(&self, cells: usize) -> [Range<usize>; 2] {
        if self.particle_cells.is_empty() {
            return [0..cells, cells..cells];
        }
        [0..self.particle_cells.start, self.particle_cells.end..cells]
    }

    /// Whether global face `f` carries continuum noise (for a stochastic continuum).
    pub fn face_is_noisy(&self, f: usize) -> bool {
        self.continuum == ContinuumKind::Stochastic && self.noisy_faces.is_none_or(|n| f < n)
    }

    /// Is this a hybrid (particles and continuum both present)?
    pub fn is_hybrid(&self) -> bool {
        self.particle != ParticleKind::None && self.continuum != ContinuumKind::None
    }

    fn validate(&self, cells: usize, model: Model) -> Result<(), SystemError> {
        use Conflict as C;
        let train = model == Model::Train;
        match (self.particle, model) {
            (ParticleKind::Trains, Model::Diffusion | Model::Exclusion) => {
                return Err(C::TrainsNeedTrainModel.into())
            }
            (ParticleKind::Exclusion, Model::Diffusion | Model::Train) => {
                return Err(C::ExclusionParticlesNeedExclusionModel.into())
            }
            (ParticleKind::GaussianWalkers | ParticleKind::LatticeWalkers, Model::Train) => {
                return Err(C::TrainModelTakesTrains.into())
            }
            (ParticleKind::GaussianWalkers | ParticleKind::LatticeWalkers, Model::Exclusion) => {
                return Err(C::ExclusionModelTakesExclusion.into())
            }
            _ => {}
        }
        if self.particle == ParticleKind::None && self.continuum == ContinuumKind::None {
            return Err(C::NothingToRun.into());
        }
        let r = &self.particle_cells;
        if r.end > cells || r.start > r.end {
            return Err(C::ParticleCellsOutside {
                start: r.start + 1,
                end: r.end,
                cells,
            }
            .into());
        }
        if self.particle != ParticleKind::None && r.is_empty() {
            return Err(C::EmptyParticleRegion.into());
        }
        if self.continuum == ContinuumKind::None && r.len() != cells {
            return Err(C::PureParticlesNeedWholeGrid.into());
        }
        if self.particle == ParticleKind::None && !r.is_empty() {
            return Err(C::NoParticlesTakeNoRegion.into());
        }
        if self.is_hybrid() && r.len() == cells {
            return Err(C::NoContinuumLeft { cells }.into());
        }
        if let Some(n) = self.noisy_faces {
            if n > cells + 1 {
                return Err(C::NoisyFacesExceed {
                    faces: n,
                    max: cells + 1,
                }
                .into());
            }
            if self.continuum != ContinuumKind::Stochastic {
                return Err(C::NoisyFacesNeedStochastic.into());
            }
        }
        if self.substeps == 0 {
            return Err(C::ZeroSubsteps.into());
        }
        if self.substeps > 1 && !self.coupling.unequal_steps() {
            return Err(C::SubstepsNeedReflux {
                substeps: self.substeps,
            }
            .into());
        }
        if train && self.scheme != Scheme::Explicit {
            return Err(C::TrainCrankNicolson.into());
        }
        Ok(())
    }
}

/// A resolved, validated system.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "kebab-case")]
pub enum System {
    /// Linear diffusion.
    Diffusion(DiffusionSystem),
    /// The train model.
    Train(TrainSystem),
    /// The exclusion process and its fluctuating PDE.
    Exclusion(ExclusionSystem),
}

impl System {
    /// Cells (trains) of the grid.
    pub fn cells(&self) -> usize {
        match self {
            System::Diffusion(s) => s.grid.cells,
            System::Train(s) => s.trains,
            System::Exclusion(s) => s.cells,
        }
    }
    /// The layout.
    pub fn layout(&self) -> &Layout {
        match self {
            System::Diffusion(s) => &s.layout,
            System::Train(s) => &s.layout,
            System::Exclusion(s) => &s.layout,
        }
    }
    /// Cell width (1 for trains).
    pub fn dx(&self) -> f64 {
        match self {
            System::Diffusion(s) => s.grid.dx(),
            System::Train(_) => 1.0,
            System::Exclusion(s) => s.dx(),
        }
    }

    /// The time one step of a run advances: the continuum step (`substeps` particle
    /// steps); lags and spectrum frequencies are counted in these steps.
    pub fn step_time(&self) -> f64 {
        match self {
            System::Diffusion(s) => s.continuum_dt(),
            System::Train(s) => s.continuum_dt(),
            System::Exclusion(s) => s.dt,
        }
    }
}
