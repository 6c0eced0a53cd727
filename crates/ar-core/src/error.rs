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
}
