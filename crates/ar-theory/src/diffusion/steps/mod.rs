//! One lattice-walker step and one continuum step as [`StepBuilder`] recordings, exactly as
//! docs/algorithms.md defines them (0-based cells; densities `rho = N / dx` in the slots,
//! transfers in the register slots in units of mass), with walls, rings and the linear
//! reactions.

mod continuum;
mod lattice;

pub(crate) use continuum::{Block, ContinuumEdge, ContinuumStep};
pub(crate) use lattice::{lattice_step, ParticleEdge};

/// The variance used for `f (1 - f)` of a `rounded` handshake fill.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RoundedHandshake {
    /// `E[f (1 - f)] = 1/6`: `f = frac(g dx)` uniform on `[0, 1)`, right when the handshake
    /// cell's count fluctuates over many units (the default).
    #[default]
    Uniform,
    /// `f (1 - f)` at the mean handshake density (right when it barely fluctuates).
    AtMean,
}

/// The reactions of one step as the walkers and the continuum apply them: each walker dies
/// with probability `death`, each cell gains `Poisson(births)` walkers (`births = k1 dx dt`);
/// the continuum's rates `k1 dt`, `k2 dt` and whether its term carries noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct StepReactions {
    /// `1 - exp(-k2 dt_p)` of a particle step.
    pub death: f64,
    /// `k1 dx dt_p` of a particle step.
    pub births: f64,
    /// `k1 dt_c` of a continuum step.
    pub k1_dt: f64,
    /// `k2 dt_c` of a continuum step.
    pub k2_dt: f64,
    /// Whether the continuum's reaction term is noisy (a stochastic continuum).
    pub noise: bool,
}
