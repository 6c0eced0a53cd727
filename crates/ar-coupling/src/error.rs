use ar_core::system::{ParticleKind, SystemError};
use ar_particles::ParticleError;
use ar_spde::SpdeError;
use thiserror::Error;

/// Errors building a hybrid.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CouplingError {
    /// The system description is invalid.
    #[error(transparent)]
    System(#[from] SystemError),
    /// The particle method refused its parameters.
    #[error(transparent)]
    Particles(#[from] ParticleError),
    /// The continuum method refused its parameters.
    #[error(transparent)]
    Continuum(#[from] SpdeError),
    /// A particle method of another model.
    #[error("method.particle = {particle:?} is not a method of physics.model = \"{model}\"")]
    WrongModel {
        /// The particle method asked for.
        particle: ParticleKind,
        /// The model it was asked for.
        model: &'static str,
    },
    /// The particle method's cell count differs from its block (or the block is empty).
    #[error("the particle method has {method} cells but its block {block}")]
    BlockSize {
        /// Cells of the particle method.
        method: usize,
        /// Cells of the block it was given.
        block: usize,
    },
    /// The left continuum block does not end where the particle block starts.
    #[error(
        "the left continuum block has {left} cells but the particle block starts at cell {start}"
    )]
    Tiling {
        /// Cells of the left continuum block.
        left: usize,
        /// First (0-based) cell of the particle block.
        start: usize,
    },
    /// On a ring the continuum is one block, passed as the right block.
    #[error("on a ring the continuum is one block from the particle block's right end around to its left end: pass it as the right block")]
    RingLeftBlock,
    /// `implicit-reflux` on a ring (one continuum block with interfaces at both ends).
    #[error(
        "method.coupling = \"implicit-reflux\" is not offered on a periodic domain; use \"reflux\""
    )]
    RingImplicitReflux,
    /// The two methods differ in cell width.
    #[error(
        "the particle method's dx = {particles} differs from the continuum's dx = {continuum}"
    )]
    CellWidth {
        /// `dx` of the particle method.
        particles: f64,
        /// `dx` of the continuum method.
        continuum: f64,
    },
    /// The continuum step is not `substeps` particle steps.
    #[error("the continuum step {continuum} is not {substeps} particle steps of {particles}")]
    TimeStep {
        /// Particle step.
        particles: f64,
        /// Continuum step.
        continuum: f64,
        /// Particle steps per continuum step.
        substeps: usize,
    },
    /// `particles-first` asked for with more than one substep.
    #[error(
        "method.substeps = {substeps} needs method.coupling = \"reflux\" or \"implicit-reflux\""
    )]
    SubstepsNeedUnequalSteps {
        /// The substeps asked for.
        substeps: usize,
    },
    /// Refluxing with zero substeps.
    #[error("method.substeps = 0 must be at least 1")]
    NoSubsteps,
    /// Neither particles nor continuum.
    #[error("nothing to step: no particle method and no continuum block")]
    NothingToStep,
    /// A pure continuum given as two blocks.
    #[error("a pure continuum is one block: pass it as the left block")]
    PureContinuumRight,
}
