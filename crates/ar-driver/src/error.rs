use std::path::PathBuf;
use thiserror::Error;

/// Errors of the driver: an invalid plan (found once, before anything runs), a replica that
/// cannot be built, a thread pool that cannot be made, and checkpoint files that cannot be
/// written, read or matched to the plan.
#[derive(Debug, Error)]
pub enum DriverError {
    /// The replica range is empty.
    #[error("replicas {start}..{end} is empty: the range must hold at least one replica")]
    NoReplicas {
        /// First replica.
        start: u64,
        /// One past the last replica.
        end: u64,
    },
    /// `sample_every` is zero.
    #[error("sample_every = 0 must be at least 1")]
    SampleEvery,
    /// Fewer than two samples per replica: no variance can be measured.
    #[error(
        "steps = {steps} with sample_every = {sample_every} gives {samples} samples per replica; at least 2 are needed"
    )]
    TooFewSamples {
        /// Measured steps.
        steps: u64,
        /// Steps between samples.
        sample_every: u64,
        /// `steps / sample_every`.
        samples: u64,
    },
    /// `batches` is zero.
    #[error("batches = 0 must be at least 1")]
    Batches,
    /// A lag of zero steps.
    #[error("lags: lag 0 must be at least 1 step")]
    ZeroLag,
    /// A spectrum without modes.
    #[error("spectrum.modes is empty: list at least one sine mode")]
    NoSpectrumModes,
    /// A spectrum segment too short or longer than the measured steps.
    #[error("spectrum.segment = {segment} must be within 2..={steps} (the measured steps)")]
    SpectrumSegment {
        /// Segment length in steps.
        segment: usize,
        /// Measured steps.
        steps: u64,
    },
    /// A Fourier index outside `1..=segment/2`.
    #[error("spectrum.frequencies: index {index} must be within 1..={max}")]
    SpectrumFrequency {
        /// The index.
        index: usize,
        /// `segment / 2`.
        max: usize,
    },
    /// A sine mode outside `1..=cells`.
    #[error("spectrum.modes: mode {mode} must be within 1..={cells}")]
    SpectrumMode {
        /// The mode.
        mode: usize,
        /// Cells of the simulation.
        cells: usize,
    },
    /// The simulation's observables do not fit the plan.
    #[error("the simulation has {observables} observables; {need}")]
    Observables {
        /// `Simulation::observables()`.
        observables: usize,
        /// What the plan needs.
        need: &'static str,
    },
    /// Checkpoints saved every zero steps or zero seconds.
    #[error("checkpoints every 0 {unit}: the interval must be positive")]
    CheckpointInterval {
        /// `steps` or `seconds`.
        unit: &'static str,
    },
    /// The replica builder failed.
    #[error("building replica {replica}: {source}")]
    Build {
        /// The replica.
        replica: u64,
        /// The builder's error.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// The worker pool could not be made.
    #[error("building the thread pool: {0}")]
    ThreadPool(#[from] rayon::ThreadPoolBuildError),
    /// A file or folder could not be written or read.
    #[error("{action} {}: {source}", path.display())]
    Io {
        /// What was done: `creating`, `writing`, `renaming into`, `reading`.
        action: &'static str,
        /// The path.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// A state could not be serialized (a NaN or infinity in a simulation state, which
    /// JSON cannot hold exactly).
    #[error("serializing the state of replica {replica}: {source}")]
    Serialize {
        /// The replica.
        replica: u64,
        /// The error.
        source: serde_json::Error,
    },
    /// A checkpoint file that does not parse.
    #[error("checkpoint {} is damaged: {source}", path.display())]
    Damaged {
        /// The file.
        path: PathBuf,
        /// The error.
        source: serde_json::Error,
    },
    /// An array file of a checkpoint that is missing or does not match the state's listing.
    #[error("checkpoint array {}: {reason}", path.display())]
    StateArray {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A checkpoint written by another plan or for another replica.
    #[error(
        "checkpoint {} was written by a different run plan (seed, steps, burn-in, sampling, batches, lags, spectrum or replica); it cannot be resumed by this one",
        path.display()
    )]
    PlanMismatch {
        /// The file.
        path: PathBuf,
    },
    /// A checkpoint saved under another run identifier ([`Checkpoints::run`](crate::Checkpoints::run)).
    #[error(
        "checkpoint {} belongs to run {found:?}, not to this run {expected:?}: refusing to resume it",
        path.display()
    )]
    RunMismatch {
        /// The file.
        path: PathBuf,
        /// The identifier in the file.
        found: String,
        /// The identifier of this run.
        expected: String,
    },
    /// The run stopped at an interrupt request before finishing.
    #[error("interrupted before the run finished")]
    Interrupted,
}

impl From<ar_core::file::FileError> for DriverError {
    fn from(e: ar_core::file::FileError) -> Self {
        DriverError::Io {
            action: e.action,
            path: e.path,
            source: e.source,
        }
    }
}
