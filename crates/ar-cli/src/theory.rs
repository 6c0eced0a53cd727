//! The exact theory of a config: [`ar_theory::moments`] asked for the config's lags and
//! spectrum layout, and the structure factors of measured covariances by the same
//! transform.

use crate::config::System;
use ar_core::stats::CovarianceStats;
pub use ar_theory::{Lag, Moments, TheoryError};

/// The theory of `sys` at `lags`, with the expected periodograms of `spectrum` where the
/// system has a one-step map.
///
/// # Errors
/// As [`ar_theory::moments`]: the system has no exact theory, or a solve failed.
pub fn exact_with(
    sys: &System,
    lags: &[usize],
    spectrum: Option<&ar_driver::Spectrum>,
) -> Result<Moments, TheoryError> {
    let request = ar_theory::Request {
        lags: lags.to_vec(),
        spectrum: spectrum.map(|s| ar_theory::SpectrumLayout {
            modes: s.modes.clone(),
            frequencies: s.frequencies.clone(),
            segment: s.segment,
        }),
    };
    ar_theory::moments(sys, &request)
}

/// [`exact_with`] without a spectrum.
///
/// # Errors
/// As [`exact_with`].
pub fn exact(sys: &System, lags: &[usize]) -> Result<Moments, TheoryError> {
    exact_with(sys, lags, None)
}

/// The measured structure factor `S(k) = phi_k^T C phi_k`, `k = 1..=M`, of all samples and
/// its batch-means error over the batch covariances, every covariance by one
/// [`ar_theory::StructureFactor`] transform.
pub fn measured_structure_factor(stats: &CovarianceStats) -> (Vec<f64>, Vec<f64>) {
    let m = stats.dim();
    let sf = ar_theory::StructureFactor::new(m);
    let total = stats.total();
    let value = sf.of_fn(|i, j| total.cov(i, j));
    let err = stats.batch_errors(m, |b| sf.of_fn(|i, j| b.cov(i, j)));
    (value, err)
}
