use thiserror::Error;

/// Errors of the shared vocabulary: invalid grids and statistics requests.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CoreError {
    /// A grid needs at least one cell.
    #[error("grid.cells = {0} must be at least 1")]
    NoCells(usize),
    /// The domain length must be a positive finite number.
    #[error("grid.length = {0} must be positive and finite")]
    BadLength(f64),
    /// Bytes that are not a `.npy` array this workspace reads ([`crate::npy`]).
    #[error("not a .npy array of little-endian f64 or u64 in C order: {reason}")]
    Npy {
        /// What is wrong.
        reason: String,
    },
    /// An array file that does not match how its document lists it ([`crate::npy::ArrayFile`]).
    #[error("{reason}")]
    ArrayFile {
        /// What does not match.
        reason: String,
    },
}
