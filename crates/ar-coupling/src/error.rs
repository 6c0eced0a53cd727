use ar_core::system::SystemError;
use thiserror::Error;

/// Errors building a hybrid.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CouplingError {
    /// The system description is invalid.
    #[error(transparent)]
    System(#[from] SystemError),
    /// A combination this crate does not build.
    #[error("{0}")]
    Unsupported(String),
}
