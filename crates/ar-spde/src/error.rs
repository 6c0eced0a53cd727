use thiserror::Error;

/// An invalid continuum block; the message names the parameter and the limit it breaks.
///
/// [`Diffusion::new`](crate::Diffusion::new) checks everything once, so that
/// [`step`](ar_core::ContinuumMethod::step) never fails.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SpdeError {
    /// A block needs at least one cell.
    #[error("a continuum block needs at least one cell (cells = 0)")]
    NoCells,
    /// A parameter that must be a positive finite number is not.
    #[error("{key} = {value} must be positive and finite")]
    NotPositive {
        /// The parameter by name (`diffusion`, `dt`, `dx`, `tau`).
        key: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The explicit scheme's step breaks its stability bound `lambda <= 1/2` (diffusion:
    /// `lambda = D dt / dx^2`, `dt_max = dx^2 / (2 D)`).
    #[error("dt: the continuum step {dt} exceeds the explicit stability limit dt_max = {dt_max} (lambda = {lambda} > 1/2)")]
    ExplicitUnstable {
        /// The continuum step.
        dt: f64,
        /// The largest stable step `dx^2 / (2 D)`.
        dt_max: f64,
        /// `D dt / dx^2`.
        lambda: f64,
    },
    /// The explicit scheme with decay breaks `4 lambda + k2 dt <= 2` (the old-level `-k2 rho`
    /// term and the diffusion together; `ar_core::grid::explicit_stable`).
    #[error("dt: the continuum step {dt} exceeds the explicit stability limit with degradation_rate = {degradation}: dt_max = {dt_max} (4 lambda + degradation_rate dt must not exceed 2)")]
    ExplicitDecayUnstable {
        /// The continuum step.
        dt: f64,
        /// The largest stable step `2 / (4 D / dx^2 + k2)`.
        dt_max: f64,
        /// `k2`.
        degradation: f64,
    },
    /// A rate that must be non-negative and finite is not (`right_rate`, `left_rate`,
    /// `creation_rate`, `degradation_rate`).
    #[error("{key} = {value} must be non-negative and finite")]
    NegativeRate {
        /// The parameter.
        key: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The exclusion PDE's forward Euler step breaks its stability bound: `D dt / dx^2 <= 1/2`
    /// and the drift's bound (`ar_spde::exclusion::ExclusionPdeParams::dt_bounds`).
    #[error("dt: the continuum step {dt} exceeds the exclusion PDE's stability limit dt_max = {dt_max} (forward Euler needs dt <= dx^2/(2D) = {diffusive} and, for the drift, dt <= {advective})")]
    ExclusionUnstable {
        /// The continuum step.
        dt: f64,
        /// The largest stable step, the smaller of the two bounds.
        dt_max: f64,
        /// `dx^2 / (2 D)`.
        diffusive: f64,
        /// The drift's bound (infinite for `p = q`).
        advective: f64,
    },
    /// The noise mask must hold one flag per local face (`cells + 1`).
    #[error("noisy has {got} face flags; a block of {cells} cells has {} faces", cells + 1)]
    NoiseMaskLength {
        /// Cells of the block.
        cells: usize,
        /// Length of the mask given.
        got: usize,
    },
    /// The initial state must hold one density per cell.
    #[error("the initial state has {got} densities for a block of {cells} cells")]
    InitialLength {
        /// Cells of the block.
        cells: usize,
        /// Length of the initial state given.
        got: usize,
    },
    /// Initial densities must be finite.
    #[error("initial density of cell {cell} is {value}: it must be finite")]
    NonFiniteInitial {
        /// The (local, 0-based) cell.
        cell: usize,
        /// Its value.
        value: f64,
    },
}
