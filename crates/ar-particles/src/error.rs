use thiserror::Error;

/// Why a particle method could not be built. Every message names the parameter and the
/// limit; the system description (`ar_core::system`) checks a config before any method is
/// built, so these reach a user only through the library.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParticleError {
    /// A parameter out of its range.
    #[error("{key} = {value} {limit}")]
    OutOfRange {
        /// Parameter name, e.g. `dt`.
        key: &'static str,
        /// The offending value.
        value: f64,
        /// What it must satisfy, e.g. `must be positive and finite`.
        limit: String,
    },
    /// An initial cell density that is negative or not finite.
    #[error("initial density of cell {cell} = {value} must be non-negative and finite")]
    InitialDensity {
        /// 0-based cell of the block.
        cell: usize,
        /// The offending density.
        value: f64,
    },
    /// An initial cell occupation (exclusion) outside `[0, 1]` or not finite.
    #[error("initial occupation of cell {cell} = {value} must lie in [0, 1]")]
    InitialOccupation {
        /// 0-based cell of the block.
        cell: usize,
        /// The offending occupation.
        value: f64,
    },
    /// One end periodic and the other not.
    #[error("left_boundary and right_boundary: periodic is both ends or neither")]
    Periodic,
    /// An initial walker position outside the block `[0, cells dx)`.
    #[error("walker position {value} lies outside the block [0, {length})")]
    Position {
        /// The offending position.
        value: f64,
        /// The block length `cells dx`.
        length: f64,
    },
}
