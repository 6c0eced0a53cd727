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
    /// A reaction rate that is negative or not finite.
    #[error("{key} = {value} must be non-negative and finite")]
    NegativeRate {
        /// `creation_rate` or `degradation_rate`.
        key: &'static str,
        /// The offending value.
        value: f64,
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
