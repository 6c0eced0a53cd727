//! The exact theory of a config: [`ar_theory::moments`] asked for the config's lags and
//! spectrum layout, and the structure factors of measured covariances by the same
//! transform.

use crate::config::System;
use ar_core::stats::CovarianceStats;
pub use ar_theory::{Lag, Moments, TheoryError};

/// The theory of `sys` at `lags`, with the expected periodograms of `spectrum` where the
/// system has a one-step map, its dense products on `threads` threads (0: one per core;
/// the bits do not depend on it, [`ar_theory::moments_with`]).
///
/// # Errors
/// As [`ar_theory::moments`]: the system has no exact theory, or a solve failed.
pub fn exact_with(
    sys: &System,
    lags: &[usize],
    spectrum: Option<&ar_driver::SpectrumLayout>,
    threads: usize,
) -> Result<Moments, TheoryError> {
    let request = ar_theory::Request {
        lags: lags.to_vec(),
        spectrum: spectrum.cloned(),
    };
    let threads = match threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    };
    ar_theory::moments_with(sys, &request, threads)
}

/// [`exact_with`] without a spectrum, on every core.
///
/// # Errors
/// As [`exact_with`].
pub fn exact(sys: &System, lags: &[usize]) -> Result<Moments, TheoryError> {
    exact_with(sys, lags, None, 0)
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

/// The slowest relaxation time of `sys` in steps of the run
/// ([`ar_theory::slowest_relaxation_time`] over [`System::step_time`]).
pub fn relaxation_steps(sys: &System) -> Option<f64> {
    ar_theory::slowest_relaxation_time(sys).map(|t| t / sys.step_time())
}

/// A theory computed on a thread of its own while the simulation runs, so that neither waits
/// for the other and an interrupt does not wait for the theory.
pub struct Pending(std::sync::mpsc::Receiver<Result<Moments, TheoryError>>);

impl Pending {
    /// Start [`exact_with`] for `sys` on `threads` threads.
    pub fn start(
        sys: &System,
        lags: &[usize],
        spectrum: Option<&ar_driver::SpectrumLayout>,
        threads: usize,
    ) -> Self {
        let (tx, rx) = std::sync::mpsc::channel();
        let (sys, lags, spectrum) = (sys.clone(), lags.to_vec(), spectrum.cloned());
        std::thread::spawn(move || {
            // The receiver is gone only when the process stops waiting (an interrupt).
            let _ = tx.send(exact_with(&sys, &lags, spectrum.as_ref(), threads));
        });
        Pending(rx)
    }

    /// The theory, or `None` as soon as `stop` is raised first (the thread is left behind;
    /// it ends with the process).
    pub fn wait(
        self,
        stop: &std::sync::atomic::AtomicBool,
    ) -> Option<Result<Moments, TheoryError>> {
        use std::sync::mpsc::RecvTimeoutError;
        loop {
            if stop.load(std::sync::atomic::Ordering::Relaxed) {
                return None;
            }
            match self.0.recv_timeout(std::time::Duration::from_millis(50)) {
                Ok(th) => return Some(th),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => {
                    panic!("the theory thread ended without a result (it panicked)")
                }
            }
        }
    }
}
