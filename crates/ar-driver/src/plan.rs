//! What to run: seed, replicas, threads, steps, sampling and the built-in statistics.

use crate::DriverError;
pub use ar_core::SpectrumLayout;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// Batches per replica for batch-means errors, unless the plan says otherwise.
pub const BATCHES: u64 = 32;

/// A run plan: public fields with [`Default`], or the `with_*` builder methods. It is
/// checked once, by [`validate`](Plan::validate) (which [`Driver::new`](crate::Driver::new)
/// calls); the loop itself never fails.
///
/// A replica takes `burn_in + steps` steps. Measured step `s` (`1..=steps`, counted after
/// the burn-in) is a sample when `s % sample_every == 0`, so each replica has
/// `steps / sample_every` samples, cut into batches of `samples / batches` for batch-means
/// errors.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Plan {
    /// Master seed: replica `r` is built and stepped with streams of `(seed, r)`.
    pub seed: u64,
    /// Replica indices to run (half-open, non-empty).
    pub replicas: Range<u64>,
    /// Worker threads (0: rayon's default, one per core). Results do not depend on it.
    pub threads: usize,
    /// Measured steps per replica (after `burn_in`).
    pub steps: u64,
    /// Discarded steps at the start of each replica.
    pub burn_in: u64,
    /// Sample every this many measured steps (at least 1).
    pub sample_every: u64,
    /// Batches per replica for batch-means errors (at least 1; default [`BATCHES`]).
    pub batches: u64,
    /// Lags (in steps, each at least 1) of the two-time correlations; empty for none.
    pub lags: Vec<usize>,
    /// The dynamic structure factor to measure, if any.
    pub spectrum: Option<SpectrumLayout>,
    /// The simulation has `2 M` observables: `M` cell values, then `M` velocities (the
    /// train model), and the velocities get statistics of their own. Otherwise all
    /// observables are cell values.
    pub velocities: bool,
}

impl Default for Plan {
    /// Seed 0, replica 0 only, all cores, 100 000 steps, no burn-in, every step sampled,
    /// [`BATCHES`] batches, no lags, no spectrum, no velocities.
    fn default() -> Self {
        Self {
            seed: 0,
            replicas: 0..1,
            threads: 0,
            steps: 100_000,
            burn_in: 0,
            sample_every: 1,
            batches: BATCHES,
            lags: Vec::new(),
            spectrum: None,
            velocities: false,
        }
    }
}

impl Plan {
    /// Set the master seed.
    pub fn with_seed(self, seed: u64) -> Self {
        Self { seed, ..self }
    }
    /// Set the replica range.
    pub fn with_replicas(self, replicas: Range<u64>) -> Self {
        Self { replicas, ..self }
    }
    /// Set the worker threads (0: all cores).
    pub fn with_threads(self, threads: usize) -> Self {
        Self { threads, ..self }
    }
    /// Set the measured steps per replica.
    pub fn with_steps(self, steps: u64) -> Self {
        Self { steps, ..self }
    }
    /// Set the discarded steps.
    pub fn with_burn_in(self, burn_in: u64) -> Self {
        Self { burn_in, ..self }
    }
    /// Set the sampling interval.
    pub fn with_sample_every(self, sample_every: u64) -> Self {
        Self {
            sample_every,
            ..self
        }
    }
    /// Set the batches per replica.
    pub fn with_batches(self, batches: u64) -> Self {
        Self { batches, ..self }
    }
    /// Set the lags of the two-time correlations.
    pub fn with_lags(self, lags: Vec<usize>) -> Self {
        Self { lags, ..self }
    }
    /// Measure a dynamic structure factor.
    pub fn with_spectrum(self, spectrum: Option<SpectrumLayout>) -> Self {
        Self { spectrum, ..self }
    }
    /// Declare the second half of the observables velocities.
    pub fn with_velocities(self, velocities: bool) -> Self {
        Self { velocities, ..self }
    }

    /// Number of replicas.
    pub fn replica_count(&self) -> u64 {
        self.replicas.end.saturating_sub(self.replicas.start)
    }

    /// Samples per replica: `steps / sample_every`.
    pub fn samples(&self) -> u64 {
        self.steps / self.sample_every.max(1)
    }

    /// The batch length of every replica's statistics.
    pub fn batch_len(&self) -> u64 {
        ar_core::stats::CovarianceStats::batch_len_for(self.samples(), self.batches)
    }

    /// An upper estimate of the bytes the built-in statistics of one replica hold for a
    /// simulation with `observables` values per step: each covariance statistic keeps a mean
    /// and an `n x n` second moment per batch plus the open one, and a sample block; each lag
    /// keeps one on the stacked `2 d` vector and a ring of `max lag + 1` observations; the
    /// spectrum one accumulator per (mode, frequency) plus the segment's twiddles. Computed
    /// in `f64` so that absurd sizes do not overflow.
    pub fn statistics_bytes(&self, observables: usize) -> f64 {
        let f = 8.0;
        let batches = self.batches.min(self.samples().max(1)) as f64 + 1.0;
        let cov = |n: f64| f * (batches * (n + n * n) + ar_core::stats::BLOCK as f64 * n);
        let d = if self.velocities {
            observables as f64 / 2.0
        } else {
            observables as f64
        };
        let groups = if self.velocities { 2.0 } else { 1.0 };
        let depth = self
            .lags
            .iter()
            .copied()
            .max()
            .map_or(0.0, |k| k as f64 + 1.0);
        let lags = self.lags.len() as f64 * groups * cov(2.0 * d) + f * depth * observables as f64;
        let spectrum = self.spectrum.as_ref().map_or(0.0, |s| {
            16.0 * (s.modes.len() * s.frequencies.len()) as f64 * (1.0 + s.segment as f64)
        });
        groups * cov(d) + lags + spectrum
    }

    /// Check everything that does not depend on the simulation (the spectrum modes are
    /// checked against the cell count when the first replica is built).
    ///
    /// # Errors
    /// An empty replica range, `sample_every = 0`, fewer than 2 samples, `batches = 0`, a
    /// zero lag, a spectrum without modes, with a segment outside `2..=steps` or a Fourier
    /// index outside `1..=segment/2`.
    pub fn validate(&self) -> Result<(), DriverError> {
        if self.replicas.start >= self.replicas.end {
            return Err(DriverError::NoReplicas {
                start: self.replicas.start,
                end: self.replicas.end,
            });
        }
        if self.sample_every == 0 {
            return Err(DriverError::SampleEvery);
        }
        if self.samples() < 2 {
            return Err(DriverError::TooFewSamples {
                steps: self.steps,
                sample_every: self.sample_every,
                samples: self.samples(),
            });
        }
        if self.batches == 0 {
            return Err(DriverError::Batches);
        }
        if self.lags.contains(&0) {
            return Err(DriverError::ZeroLag);
        }
        if let Some(sp) = &self.spectrum {
            if sp.modes.is_empty() {
                return Err(DriverError::NoSpectrumModes);
            }
            if sp.segment < 2 || sp.segment as u64 > self.steps {
                return Err(DriverError::SpectrumSegment {
                    segment: sp.segment,
                    steps: self.steps,
                });
            }
            let max = sp.segment / 2;
            if let Some(&index) = sp.frequencies.iter().find(|&&m| m == 0 || m > max) {
                return Err(DriverError::SpectrumFrequency { index, max });
            }
        }
        Ok(())
    }

    /// Cells `M` of a simulation with `observables` values: all of them, or half with
    /// velocities.
    ///
    /// # Errors
    /// [`DriverError::Observables`] for no observables, or an odd count with velocities.
    pub(crate) fn cells(&self, observables: usize) -> Result<usize, DriverError> {
        let bad = |need| DriverError::Observables { observables, need };
        if observables == 0 {
            return Err(bad("at least one is needed"));
        }
        if !self.velocities {
            return Ok(observables);
        }
        if observables % 2 != 0 {
            return Err(bad(
                "with velocities the count must be even (M values, then M velocities)",
            ));
        }
        Ok(observables / 2)
    }

    /// The parts of the plan a saved replica state depends on (not the thread count, not the
    /// replica range).
    pub(crate) fn key(&self) -> PlanKey {
        PlanKey {
            seed: self.seed,
            steps: self.steps,
            burn_in: self.burn_in,
            sample_every: self.sample_every,
            batches: self.batches,
            lags: self.lags.clone(),
            spectrum: self.spectrum.clone(),
            velocities: self.velocities,
        }
    }
}

/// What a checkpoint records of its plan, to refuse resuming it under another.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub(crate) struct PlanKey {
    seed: u64,
    steps: u64,
    burn_in: u64,
    sample_every: u64,
    batches: u64,
    lags: Vec<usize>,
    spectrum: Option<SpectrumLayout>,
    velocities: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_names_the_field() {
        let ok = Plan::default().with_steps(10);
        assert!(ok.validate().is_ok());
        let msg = |p: Plan| p.validate().unwrap_err().to_string();
        assert!(msg(ok.clone().with_replicas(3..3)).contains("replicas 3..3"));
        assert!(msg(ok.clone().with_sample_every(0)).contains("sample_every = 0"));
        assert!(msg(ok.clone().with_sample_every(6)).contains("gives 1 samples"));
        assert!(msg(ok.clone().with_batches(0)).contains("batches = 0"));
        assert!(msg(ok.clone().with_lags(vec![1, 0])).contains("lag 0"));
        let sp = |modes: Vec<usize>, frequencies: Vec<usize>, segment| {
            Some(SpectrumLayout {
                modes,
                frequencies,
                segment,
            })
        };
        assert!(msg(ok.clone().with_spectrum(sp(vec![], vec![1], 4))).contains("modes"));
        assert!(msg(ok.clone().with_spectrum(sp(vec![1], vec![1], 11))).contains("2..=10"));
        assert!(msg(ok.clone().with_spectrum(sp(vec![1], vec![3], 4))).contains("1..=2"));
        assert!(ok
            .clone()
            .with_spectrum(sp(vec![1], vec![2], 4))
            .validate()
            .is_ok());
    }

    #[test]
    fn cells_split_velocities() {
        let p = Plan::default();
        assert_eq!(p.cells(20).unwrap(), 20);
        let v = p.with_velocities(true);
        assert_eq!(v.cells(20).unwrap(), 10);
        assert!(v.cells(7).unwrap_err().to_string().contains("even"));
        assert!(v.cells(0).is_err());
    }
}
