//! The one error type of the crate.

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
        /// Name of the solver that got closest.
        solver: &'static str,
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
    /// The system is valid but has no exact second-moment theory here.
    #[error("no exact theory: {reason}")]
    NoTheory {
        /// What is missing, and the stand-in to use instead.
        reason: String,
    },
    /// The system description itself is invalid.
    #[error(transparent)]
    System(#[from] SystemError),
}
