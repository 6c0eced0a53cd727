//! The health of a finished run: per-cell means and variances with their batch-means errors
//! against theory, the largest |z|, a threshold at a stated false-positive rate and a
//! verdict, and the warnings that make the statistics less than they seem.

use crate::RunResult;
use ar_core::stats::CovarianceStats;

/// One cell of a profile: mean and variance with their batch-means errors (`NaN` with fewer
/// than two batches), and the theory's mean and variance where there is one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Mean and its error.
    pub mean: (f64, f64),
    /// Variance and its error.
    pub var: (f64, f64),
    /// Theory mean and variance.
    pub theory: Option<(f64, f64)>,
}

/// The rows of `stats`, with the theory's mean and row-major covariance where given.
pub fn rows(stats: &CovarianceStats, theory: Option<(&[f64], &[f64])>) -> Vec<Row> {
    let m = stats.dim();
    let total = stats.total();
    (0..m)
        .map(|i| Row {
            mean: (total.mean()[i], stats.batch_error(|b| b.mean()[i])),
            var: (total.cov(i, i), stats.batch_error(|b| b.cov(i, i))),
            theory: theory.map(|(mu, c)| (mu[i], c[i * m + i])),
        })
        .collect()
}

/// Largest |z| of a profile's means and of its variances against theory (0 without
/// theory or errors).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MaxZ {
    /// Over the means.
    pub mean: f64,
    /// Over the variances.
    pub var: f64,
}

impl MaxZ {
    /// Of `rows`.
    pub fn of(rows: &[Row]) -> Self {
        let mut z = MaxZ::default();
        for r in rows {
            if let Some((m, v)) = r.theory {
                if r.mean.1 > 0.0 {
                    z.mean = z.mean.max(((r.mean.0 - m) / r.mean.1).abs());
                }
                if r.var.1 > 0.0 {
                    z.var = z.var.max(((r.var.0 - v) / r.var.1).abs());
                }
            }
        }
        z
    }

    fn worst(self) -> f64 {
        self.mean.max(self.var)
    }
}

/// The threshold the largest |z| is held to, and the verdict.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verdict {
    /// Two-sided Student-t quantile with `batches - 1` degrees of freedom at the
    /// family-wise rate `false_positive_rate` over `comparisons` tests.
    pub threshold: f64,
    /// [`ar_core::significance::ALPHA`].
    pub false_positive_rate: f64,
    /// Means and variances compared.
    pub comparisons: usize,
    /// Whether every |z| is within the threshold.
    pub agrees: bool,
}

/// A run's agreement with theory: the largest |z| of the density rows (and velocity rows),
/// and with at least two batches a [`Verdict`] (a correct method disagrees once in
/// `1 / false_positive_rate` runs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Agreement {
    /// Of the density rows.
    pub density: MaxZ,
    /// Of the velocity rows (train model).
    pub velocity: Option<MaxZ>,
    /// The threshold and verdict (none with fewer than 2 batches or nothing compared).
    pub verdict: Option<Verdict>,
}

/// The [`Agreement`] of the density rows and (train model) velocity rows of a run with
/// `batches` batches.
pub fn agreement(density: &[Row], velocity: Option<&[Row]>, batches: usize) -> Agreement {
    let compared = |rows: &[Row]| 2 * rows.iter().filter(|r| r.theory.is_some()).count();
    let n = compared(density) + velocity.map_or(0, compared);
    let d = MaxZ::of(density);
    let v = velocity.map(MaxZ::of);
    let worst = d.worst().max(v.map_or(0.0, MaxZ::worst));
    let verdict = (batches >= 2 && n > 0).then(|| {
        let alpha = ar_core::significance::ALPHA;
        let threshold = ar_core::significance::threshold(alpha, n, batches);
        Verdict {
            threshold,
            false_positive_rate: alpha,
            comparisons: n,
            agrees: worst <= threshold,
        }
    });
    Agreement {
        density: d,
        velocity: v,
        verdict,
    }
}

/// Batches shorter than this many slowest relaxation times draw a warning: the samples of
/// neighbouring batches are then correlated enough to bias the batch-means errors low.
pub const RELAXATIONS_PER_BATCH: f64 = 10.0;

/// The warnings of a run: negative-density events, skipped velocity samples, fewer than 8
/// batches, and batches shorter than [`RELAXATIONS_PER_BATCH`] times `relaxation_steps`
/// (the system's slowest relaxation time in particle steps, where known); `steps` are the
/// measured steps of each replica.
pub fn warnings(res: &RunResult, steps: u64, relaxation_steps: Option<f64>) -> Vec<String> {
    let mut w = Vec::new();
    if res.negative_events > 0 {
        w.push(format!(
            "{} negative-density events: the continuum's face noise was clamped, the theory's linearity does not hold there",
            res.negative_events
        ));
    }
    if res.invalid_samples > 0 {
        w.push(format!(
            "{} velocity samples skipped (an empty train)",
            res.invalid_samples
        ));
    }
    let batches = res.density.batches().len();
    if batches < 8 {
        w.push(format!(
            "only {batches} batches: the batch-means errors are rough; run more steps"
        ));
    }
    if let Some(tau) = relaxation_steps.filter(|t| t.is_finite() && *t > 0.0) {
        // Batches are taken within each replica: `batches / replicas` of them per replica.
        let per_replica = (batches / res.balances.len().max(1)).max(1) as f64;
        let batch = steps as f64 / per_replica;
        if batch < RELAXATIONS_PER_BATCH * tau {
            w.push(format!(
                "batches of {batch:.0} steps are shorter than {RELAXATIONS_PER_BATCH} slowest relaxation times ({tau:.0} steps each): the errors may be underestimated; run at least {:.0} steps",
                RELAXATIONS_PER_BATCH * tau * per_replica
            ));
        }
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(mean: f64, err: f64, theory: f64) -> Row {
        Row {
            mean: (mean, err),
            var: (1.0, 0.1),
            theory: Some((theory, 1.0)),
        }
    }

    #[test]
    fn the_verdict_follows_the_largest_z() {
        let ok = [row(1.0, 0.5, 0.0), row(0.0, 1.0, 0.0)];
        let a = agreement(&ok, None, 32);
        assert_eq!(a.density.mean, 2.0);
        let v = a.verdict.unwrap();
        assert_eq!(v.comparisons, 4);
        assert!(v.threshold > 2.0 && v.threshold < 6.0, "{v:?}");
        assert!(v.agrees);
        let bad = [row(10.0, 1.0, 0.0)];
        assert!(!agreement(&bad, None, 32).verdict.unwrap().agrees);
        assert!(agreement(&bad, None, 1).verdict.is_none());
        let none = [Row {
            theory: None,
            ..row(10.0, 1.0, 0.0)
        }];
        assert!(agreement(&none, None, 32).verdict.is_none());
    }
}
