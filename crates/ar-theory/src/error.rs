//! The one error type of the crate.

use crate::lyapunov::Path;
use ar_core::system::SystemError;
use thiserror::Error;

/// Why a theory could not be computed. Shape mismatches are panics (documented on each
/// function); numerical failures and systems without an exact theory are these.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TheoryError {
    /// Discrete time: the spectral radius of `A` is not below one, so `C = A C A^T + S`
    /// has no stationary (positive semi-definite) solution.
    #[error("unstable step map: spectral radius {radius} >= 1")]
    Unstable {
        /// The spectral radius `max |l_i|` found.
        radius: f64,
    },
    /// Continuous time: some eigenvalue of `A` has a non-negative real part.
    #[error("unstable generator: spectral abscissa {abscissa} >= 0")]
    UnstableContinuous {
        /// `max Re l_i` found.
        abscissa: f64,
    },
    /// A matrix that has to be inverted is singular (to working precision).
    #[error("singular matrix: {what}")]
    Singular {
        /// Which matrix.
        what: &'static str,
    },
    /// An eigendecomposition did not converge.
    #[error("eigendecomposition of {what} did not converge")]
    NoConvergence {
        /// Which matrix.
        what: &'static str,
    },
    /// A solve finished but its relative residual is above the tolerance.
    #[error("{solver} solve: relative residual {residual:e} exceeds the tolerance {tolerance:e}")]
    Residual {
        /// The solver path that got closest.
        solver: Path,
        /// Its relative residual.
        residual: f64,
        /// The tolerance.
        tolerance: f64,
    },
    /// An input holds a NaN or an infinity.
    #[error("non-finite entry in {what}")]
    NonFinite {
        /// Which input.
        what: &'static str,
    },
    /// A parameter of a theory outside its range.
    #[error("{name} = {value} {limit}")]
    Parameter {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must satisfy.
        limit: &'static str,
    },
    /// Gaussian walkers in a hybrid: walker positions within a cell and the handshake band
    /// make the cell densities non-Markov, so there is no exact theory; the half-stochastic
    /// continuum with noise on faces `0..noisy_faces` is the stand-in.
    #[error(
        "no exact theory: Gaussian walkers in a hybrid have no exact theory (walker positions within a cell and the \
         handshake band make the cell densities non-Markov); compare with the half-stochastic stand-in \
         particle = \"none\", continuum = \"stochastic\", noisy_faces = {noisy_faces} (interface + 1)"
    )]
    GaussianHybrid {
        /// `noisy_faces` of the stand-in: the interface face plus one.
        noisy_faces: usize,
    },
    /// Gaussian walkers with rounded reservoirs: the state is not product-Poisson.
    #[error(
        "no exact theory: Gaussian walkers with rounded reservoirs: the state is not product-Poisson and is not \
         modelled; use reservoir = \"poisson\" or lattice walkers"
    )]
    GaussianRoundedReservoirs,
    /// `method.particle = "trains"` in a diffusion system.
    #[error(
        "no exact theory: method.particle = \"trains\" belongs to the train model, not a diffusion system"
    )]
    TrainsInDiffusion,
    /// Two-time quantities (lags, periodograms) were asked of a theory without a
    /// cell-level one-step map (Gaussian walkers).
    #[error("no exact theory: this system's theory has no cell-level step map (Gaussian walkers)")]
    NoStepMap,
    /// Train model: a stationary mean train is empty, so its velocity and the delta method
    /// are undefined.
    #[error("the mean passenger number of train {train} is {value}: velocities are undefined")]
    EmptyTrain {
        /// 0-based train.
        train: usize,
        /// Its mean passenger number.
        value: f64,
    },
    /// A requested sine mode is outside `1..=M`.
    #[error("sine mode {mode} is outside 1..={cells}")]
    Mode {
        /// The mode asked for.
        mode: usize,
        /// Cells `M`.
        cells: usize,
    },
    /// A requested Fourier index is outside `1..=L/2`.
    #[error("Fourier index {index} is outside 1..={max} (segment {segment})")]
    Frequency {
        /// The index asked for.
        index: usize,
        /// `L / 2`.
        max: usize,
        /// The segment length `L`.
        segment: usize,
    },
    /// A closed system's step does not conserve the total it was said to conserve.
    #[error("the step does not conserve the stated total: |w^T A - w^T| = {defect:e}, |w^T b| = {drift:e}")]
    NotConserved {
        /// Largest entry of `|w^T A - w^T|`.
        defect: f64,
        /// `|w^T b|`.
        drift: f64,
    },
    /// A conserved direction that the noise does not respect (`S w != 0`).
    #[error("the noise moves the conserved total: |S w| = {defect:e}")]
    NoiseNotConserving {
        /// `||S w||_2 / ||w||_2`.
        defect: f64,
    },
    /// Creation without degradation and without a reservoir: the mass grows without bound.
    #[error(
        "no exact theory: creation_rate > 0 with degradation_rate = 0 and no reservoir: the mass grows \
         without bound, there is no stationary state"
    )]
    UnboundedGrowth,
    /// Gaussian walkers with a reservoir and reactions.
    #[error(
        "no exact theory: Gaussian walkers with a reservoir and reactions: the boundary layer of the \
         reservoir band with reactions is not modelled; use lattice walkers"
    )]
    GaussianReservoirReactions,
    /// An exclusion system without an exact theory here.
    #[error("no exact theory: {case}")]
    NoExclusionTheory {
        /// Which case.
        case: crate::exclusion::ExclusionCase,
    },
    /// A symmetric exclusion hybrid whose raw-moment equation is too large for the dense
    /// solve (fewer particle sites or continuum cells bring it within the limit).
    #[error(
        "no exact theory computed: the exclusion hybrid's moment equation has {unknowns} unknowns, more than the dense limit {limit} (fewer particle cells or sites_per_cell)"
    )]
    ExclusionTooLarge {
        /// `(d + 1)(d + 2) / 2`, `d` the continuum cells plus the particle sites.
        unknowns: usize,
        /// [`crate::exclusion::HYBRID_MAX_UNKNOWNS`].
        limit: usize,
    },
    /// The system description itself is invalid.
    #[error(transparent)]
    System(#[from] SystemError),
}
