//! Combinations of settings that have no meaning, one variant each, so a front end can
//! match on what conflicts; the messages name the config keys involved.

use crate::Boundary;
use thiserror::Error;

/// A combination of settings that has no meaning ([`super::SystemError::Inconsistent`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum Conflict {
    /// Trains outside the train model.
    #[error("method.particle = \"trains\" needs physics.model = \"train\"")]
    TrainsNeedTrainModel,
    /// Exclusion particles outside the exclusion model.
    #[error("method.particle = \"exclusion\" needs physics.model = \"exclusion\"")]
    ExclusionParticlesNeedExclusionModel,
    /// Walkers in the train model.
    #[error("physics.model = \"train\" takes method.particle = \"trains\" or \"none\"")]
    TrainModelTakesTrains,
    /// Walkers in the exclusion model.
    #[error("physics.model = \"exclusion\" takes method.particle = \"exclusion\" or \"none\"")]
    ExclusionModelTakesExclusion,
    /// Neither method.
    #[error("method.particle and method.continuum are both \"none\": nothing to run")]
    NothingToRun,
    /// The particle region leaves the grid (`start` 1-based, `end` inclusive).
    #[error("method.particle_cells = [{start}, {end}] must lie within cells 1..{cells}")]
    ParticleCellsOutside {
        /// First cell, 1-based.
        start: usize,
        /// Last cell, 1-based.
        end: usize,
        /// Cells of the grid.
        cells: usize,
    },
    /// A particle method with no cells.
    #[error("method.interface / particle_cells: the particle region is empty")]
    EmptyParticleRegion,
    /// No continuum, but the particles do not cover the grid.
    #[error("method.continuum = \"none\" needs the particle region to cover the whole grid")]
    PureParticlesNeedWholeGrid,
    /// No particle method, but a particle region.
    #[error("method.particle = \"none\" takes no interface or particle_cells")]
    NoParticlesTakeNoRegion,
    /// A hybrid whose particle region covers every cell.
    #[error(
        "method.interface / particle_cells covers all {cells} cells: no continuum region is left"
    )]
    NoContinuumLeft {
        /// Cells of the grid.
        cells: usize,
    },
    /// More noisy faces than the grid has.
    #[error("method.noisy_faces = {faces} exceeds the {max} faces of the grid")]
    NoisyFacesExceed {
        /// Asked for.
        faces: usize,
        /// Faces of the grid.
        max: usize,
    },
    /// Noisy faces of a deterministic continuum.
    #[error("method.noisy_faces needs method.continuum = \"stochastic\"")]
    NoisyFacesNeedStochastic,
    /// Zero particle steps per continuum step.
    #[error("method.substeps = 0 must be at least 1")]
    ZeroSubsteps,
    /// Unequal steps without refluxing.
    #[error(
        "method.substeps = {substeps} needs method.coupling = \"reflux\" or \"implicit-reflux\""
    )]
    SubstepsNeedReflux {
        /// Asked for.
        substeps: usize,
    },
    /// Crank–Nicolson for the train continuum.
    #[error("method.scheme = \"crank-nicolson\" is not offered for the train model (its continuum is the article's explicit eq. 2)")]
    TrainCrankNicolson,
    /// Periodic at one end only.
    #[error("physics.left_boundary = \"{}\" and physics.right_boundary = \"{}\": periodic is both ends or neither", .left.name(), .right.name())]
    PeriodicOneEnd {
        /// The left end.
        left: Boundary,
        /// The right end.
        right: Boundary,
    },
    /// Implicit refluxing on a ring.
    #[error(
        "method.coupling = \"implicit-reflux\" is not offered on a periodic domain; use \"reflux\""
    )]
    RingImplicitReflux,
    /// Implicit refluxing of Crank–Nicolson with decay.
    #[error("method.coupling = \"implicit-reflux\" with scheme = \"crank-nicolson\" is not offered with degradation_rate > 0; use the explicit scheme or \"reflux\"")]
    ImplicitRefluxCrankNicolsonDecay,
    /// Noisy faces on a ring.
    #[error("method.noisy_faces is not offered on a periodic domain")]
    RingNoisyFaces,
    /// Crank–Nicolson for the exclusion PDE.
    #[error("method.scheme = \"crank-nicolson\" is not offered for physics.model = \"exclusion\" (its continuum is the explicit exclusion PDE)")]
    ExclusionCrankNicolson,
    /// A coupling other than particles-first for exclusion.
    #[error("method.coupling: physics.model = \"exclusion\" takes \"particles-first\" only")]
    ExclusionCoupling,
    /// Noisy faces for exclusion.
    #[error("method.noisy_faces is not offered for physics.model = \"exclusion\"")]
    ExclusionNoisyFaces,
    /// Fill rules for exclusion (its fills are Bernoulli).
    #[error("method.handshake / method.reservoir: physics.model = \"exclusion\" fills handshake sites and reservoirs by Bernoulli draws; leave both unset")]
    ExclusionFills,
    /// A shock on a ring.
    #[error("measure.shock needs two reservoirs, not a periodic domain")]
    RingShock,
    /// A shock start with an initial density.
    #[error("measure.shock starts from the reservoirs' Bernoulli step; physics.initial_density does not apply")]
    ShockWithInitialDensity,
}
