//! The built-in statistics of a replica and the merged result of a run.

use crate::{DriverError, Plan};
use ar_core::stats::CovarianceStats;
use ar_core::{LagCorrelations, ModeSpectrum};
use ar_coupling::{MassBalance, Simulation};
use serde::{Deserialize, Serialize};

/// Merged statistics of all replicas.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunResult {
    /// Equal-time statistics of the first `M` observables: cell densities (passengers per
    /// train for the train model).
    pub density: CovarianceStats,
    /// Equal-time statistics of the velocities, observables `M..2M` (plans with velocities
    /// only); invalid samples are left out.
    pub velocity: Option<CovarianceStats>,
    /// Two-time correlations at the plan's lags: densities, and velocities when the plan
    /// has them.
    pub lagged: Option<(LagCorrelations, Option<LagCorrelations>)>,
    /// Mass books of each replica, in replica order.
    pub balances: Vec<MassBalance>,
    /// Negative-density events, summed.
    pub negative_events: u64,
    /// Samples left out of the velocity statistics because the observation was invalid.
    pub invalid_samples: u64,
    /// Averaged periodograms of the density sine modes, if the plan asks for them.
    pub spectrum: Option<ModeSpectrum>,
    /// Wall time in seconds.
    pub wall_seconds: f64,
}

impl RunResult {
    /// Append the statistics of later replicas (merging in replica order keeps the result
    /// bit-identical to one run over the whole range).
    pub fn absorb(&mut self, r: RunResult) {
        self.density.merge(&r.density);
        if let (Some(a), Some(b)) = (self.velocity.as_mut(), r.velocity.as_ref()) {
            a.merge(b);
        }
        if let (Some(a), Some(b)) = (self.lagged.as_mut(), r.lagged.as_ref()) {
            a.0.merge(&b.0);
            if let (Some(x), Some(y)) = (a.1.as_mut(), b.1.as_ref()) {
                x.merge(y);
            }
        }
        self.balances.extend(r.balances);
        self.negative_events += r.negative_events;
        self.invalid_samples += r.invalid_samples;
        if let (Some(a), Some(b)) = (self.spectrum.as_mut(), r.spectrum.as_ref()) {
            a.merge(b);
        }
        self.wall_seconds += r.wall_seconds;
    }
}

/// The built-in accumulators of one replica.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct Builtin {
    /// `M`.
    cells: usize,
    density: CovarianceStats,
    velocity: Option<CovarianceStats>,
    lagged: Option<(LagCorrelations, Option<LagCorrelations>)>,
    invalid: u64,
    spectrum: Option<ModeSpectrum>,
}

impl Builtin {
    /// Empty accumulators for `cells` cells.
    ///
    /// # Errors
    /// A spectrum mode outside `1..=cells`.
    pub(crate) fn new(plan: &Plan, cells: usize) -> Result<Self, DriverError> {
        let batch = plan.batch_len();
        let v = plan.velocities;
        if let Some(sp) = &plan.spectrum {
            if let Some(&mode) = sp.modes.iter().find(|&&k| k == 0 || k > cells) {
                return Err(DriverError::SpectrumMode { mode, cells });
            }
        }
        Ok(Self {
            cells,
            density: CovarianceStats::new(cells, batch),
            velocity: v.then(|| CovarianceStats::new(cells, batch)),
            lagged: (!plan.lags.is_empty()).then(|| {
                (
                    LagCorrelations::new(cells, &plan.lags, batch),
                    v.then(|| LagCorrelations::new(cells, &plan.lags, batch)),
                )
            }),
            invalid: 0,
            spectrum: plan
                .spectrum
                .as_ref()
                .map(|sp| ModeSpectrum::new(cells, &sp.modes, &sp.frequencies, sp.segment)),
        })
    }

    /// Whether the accumulators need the observables of steps that are not samples.
    pub(crate) fn every_step(&self) -> bool {
        self.lagged.is_some() || self.spectrum.is_some()
    }

    /// Record the observation of one measured step (a no-op for a step that is not a
    /// sample unless [`every_step`](Self::every_step)).
    pub(crate) fn record(&mut self, obs: &[f64], valid: bool, sample: bool) {
        let m = self.cells;
        if let Some(sp) = self.spectrum.as_mut() {
            // Every measured step: the periodogram needs the whole time series.
            sp.push(&obs[..m]);
        }
        if let Some((ld, lv)) = self.lagged.as_mut() {
            // Lags pair observations of the measured part only; the velocity pairs skip
            // steps whose observation is invalid.
            ld.push(Some(&obs[..m]), sample);
            if let Some(lv) = lv.as_mut() {
                lv.push(valid.then_some(&obs[m..2 * m]), sample);
            }
        }
        if !sample {
            return;
        }
        self.density.push(&obs[..m]);
        if let Some(v) = self.velocity.as_mut() {
            if valid {
                v.push(&obs[m..2 * m]);
            } else {
                self.invalid += 1;
            }
        }
    }

    /// Fold in buffered samples and add the simulation's books.
    pub(crate) fn into_result<S: Simulation>(mut self, sim: &S) -> RunResult {
        self.density.finish();
        if let Some(v) = self.velocity.as_mut() {
            v.finish();
        }
        if let Some((ld, lv)) = self.lagged.as_mut() {
            ld.finish();
            if let Some(lv) = lv.as_mut() {
                lv.finish();
            }
        }
        if let Some(sp) = self.spectrum.as_mut() {
            sp.finish();
        }
        RunResult {
            density: self.density,
            velocity: self.velocity,
            lagged: self.lagged,
            balances: vec![sim.balance()],
            negative_events: sim.negative_events(),
            invalid_samples: self.invalid,
            spectrum: self.spectrum,
            wall_seconds: 0.0,
        }
    }
}
