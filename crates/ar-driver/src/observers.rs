//! Observers of the exclusion model's transport: the current through a face and the
//! position of a shock. Both are plain [`Observer`]s, so a library user attaches them to
//! [`Driver::run_observed`](crate::Driver::run_observed) as the CLI does.

use crate::observer::{Observation, Observer, Setup};
use serde::{Deserialize, Serialize};

/// A value and its standard error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// The estimate.
    pub mean: f64,
    /// Its standard error.
    pub err: f64,
}

/// The net number of particles through global face `face` (between cells `face - 1` and
/// `face`) per unit time, with a batch-means error.
///
/// The cumulative transfer is read from the books: `J(t) = (net inflow through the left
/// outer boundary) - (mass left of the face) + const`, so it needs a left reservoir (not a
/// ring). Each replica's samples are cut into batches of `batch_len` sample intervals; a
/// batch's current is its transfer over its time, and the batches of all replicas (in
/// replica order) give the mean and its error `sd / sqrt(batches)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MiddleCurrent {
    face: usize,
    dx: f64,
    dt: f64,
    batch_len: u64,
    /// The last sample's `(step, J)`.
    last: Option<(u64, f64)>,
    /// The open batch: transfer, time, intervals.
    open: (f64, f64, u64),
    /// Currents of the finished batches, replicas in order.
    batches: Vec<f64>,
}

impl MiddleCurrent {
    /// The observer of face `face`, cells of width `dx` holding densities, `dt` the time
    /// per measured step, batches of `setup.batch_len` samples (at least 1).
    pub fn new(setup: &Setup, face: usize, dx: f64, dt: f64) -> Self {
        Self {
            face,
            dx,
            dt,
            batch_len: setup.batch_len.max(1),
            last: None,
            open: (0.0, 0.0, 0),
            batches: Vec::new(),
        }
    }

    /// The currents of the finished batches.
    pub fn batches(&self) -> &[f64] {
        &self.batches
    }

    /// The mean current and its batch-means error (`NaN` error with fewer than two batches;
    /// `None` without a batch).
    pub fn estimate(&self) -> Option<Estimate> {
        let n = self.batches.len();
        if n == 0 {
            return None;
        }
        let mean = self.batches.iter().sum::<f64>() / n as f64;
        let err = if n < 2 {
            f64::NAN
        } else {
            let v = self.batches.iter().map(|c| (c - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
            (v / n as f64).sqrt()
        };
        Some(Estimate { mean, err })
    }
}

impl Observer for MiddleCurrent {
    fn wants_books(&self) -> bool {
        true
    }

    fn record(&mut self, obs: &Observation<'_>) {
        let Some(books) = obs.books else { return };
        let left: f64 = obs.values[..self.face].iter().sum::<f64>() * self.dx;
        let j = books.left_in - books.left_out - left;
        if let Some((step, j0)) = self.last {
            let o = &mut self.open;
            o.0 += j - j0;
            o.1 += (obs.step - step) as f64 * self.dt;
            o.2 += 1;
            if o.2 == self.batch_len {
                self.batches.push(o.0 / o.1);
                *o = (0.0, 0.0, 0);
            }
        }
        self.last = Some((obs.step, j));
    }

    fn merge(&mut self, later: &Self) {
        self.batches.extend_from_slice(&later.batches);
    }
}

/// The position of a shock, `X(t) - X(0) = (mass(0) - mass(t)) / (r_R - r_L)` over the
/// whole domain, at every sample, and its moments over the replicas.
///
/// Per sample index it accumulates the power sums of the displacement over replicas (in
/// replica order); [`ShockTracker::rows`] gives time, mean, variance and the variance's
/// standard error `sqrt((m4 - s^4) / R)` (`m4` the central fourth moment). The shock
/// diffusion estimate is `Var X(T) / T` at the last sample, with that error over `T`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShockTracker {
    dx: f64,
    dt: f64,
    jump: f64,
    /// Steps of the samples (the same in every replica).
    steps: Vec<u64>,
    /// Power sums `[n, sum d, sum d^2, sum d^3, sum d^4]` per sample.
    sums: Vec<[f64; 5]>,
    /// The sample index of the next record (per replica).
    #[serde(default)]
    next: usize,
}

/// One row of `shock.csv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShockRow {
    /// Time since the start.
    pub time: f64,
    /// Mean displacement.
    pub mean: f64,
    /// Its variance over the replicas.
    pub var: f64,
    /// The variance's standard error.
    pub var_err: f64,
}

impl ShockTracker {
    /// A tracker of a step from `r_L` to `r_R` (`jump = r_R - r_L`, non-zero), cells of width
    /// `dx` holding densities, `dt` per measured step.
    pub fn new(dx: f64, dt: f64, jump: f64) -> Self {
        Self {
            dx,
            dt,
            jump,
            steps: Vec::new(),
            sums: Vec::new(),
            next: 0,
        }
    }

    /// Time, mean, variance and its error at every sample.
    pub fn rows(&self) -> Vec<ShockRow> {
        self.steps
            .iter()
            .zip(&self.sums)
            .map(|(&step, s)| {
                let n = s[0];
                let mean = s[1] / n;
                let m2 = s[2] / n - mean * mean;
                let m4 = s[4] / n - 4.0 * mean * s[3] / n + 6.0 * mean * mean * s[2] / n
                    - 3.0 * mean.powi(4);
                let var = m2 * n / (n - 1.0);
                let var_err = ((m4 - m2 * m2).max(0.0) / n).sqrt();
                ShockRow {
                    time: step as f64 * self.dt,
                    mean,
                    var,
                    var_err,
                }
            })
            .collect()
    }

    /// `Var X(T) / T` at the last sample and its error.
    pub fn diffusion(&self) -> Option<Estimate> {
        let r = *self.rows().last()?;
        Some(Estimate {
            mean: r.var / r.time,
            err: r.var_err / r.time,
        })
    }
}

impl Observer for ShockTracker {
    fn wants_books(&self) -> bool {
        true
    }

    fn record(&mut self, obs: &Observation<'_>) {
        let Some(books) = obs.books else { return };
        let mass: f64 = obs.values.iter().sum::<f64>() * self.dx;
        let d = (books.initial - mass) / self.jump;
        let k = self.next;
        if k == self.sums.len() {
            self.sums.push([0.0; 5]);
            self.steps.push(obs.step);
        }
        let s = &mut self.sums[k];
        s[0] += 1.0;
        s[1] += d;
        s[2] += d * d;
        s[3] += d * d * d;
        s[4] += d * d * d * d;
        self.next += 1;
    }

    fn finish(&mut self) {
        self.next = 0;
    }

    fn merge(&mut self, later: &Self) {
        for (k, s) in later.sums.iter().enumerate() {
            if k == self.sums.len() {
                self.sums.push([0.0; 5]);
                self.steps.push(later.steps[k]);
            }
            for (a, b) in self.sums[k].iter_mut().zip(s) {
                *a += b;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ar_coupling::MassBalance;

    fn setup(batch_len: u64) -> Setup {
        Setup {
            replica: 0,
            observables: 2,
            cells: 2,
            samples: 100,
            batch_len,
        }
    }

    /// A made-up flow: 3 particles per step enter on the left and pass the middle face,
    /// so the mass left of it stays put and the current is 3 / dt.
    #[test]
    fn the_current_is_the_inflow_less_what_stays_left() {
        let mut c = MiddleCurrent::new(&setup(4), 1, 2.0, 0.5);
        for step in 1..=41u64 {
            let books = MassBalance {
                left_in: 3.0 * step as f64,
                ..Default::default()
            };
            c.record(&Observation {
                step,
                values: &[0.25, 0.5],
                valid: true,
                sample: true,
                books: Some(books),
            });
        }
        assert_eq!(c.batches().len(), 10);
        let e = c.estimate().unwrap();
        assert!((e.mean - 6.0).abs() < 1e-12 && e.err.abs() < 1e-12, "{e:?}");
    }

    /// Two replicas with displacements `+d` and `-d` at every sample: mean 0, variance
    /// `2 d^2` (unbiased over two), and `Var X(T) / T` from the last sample.
    #[test]
    fn the_shock_moments_are_over_the_replicas() {
        let run = |sign: f64| {
            let mut t = ShockTracker::new(1.0, 0.1, 0.5);
            for step in 1..=10u64 {
                // mass(t) = initial - 0.5 d  gives the displacement d.
                let d = sign * step as f64;
                let books = MassBalance {
                    initial: 100.0,
                    ..Default::default()
                };
                t.record(&Observation {
                    step,
                    values: &[100.0 - 0.5 * d],
                    valid: true,
                    sample: true,
                    books: Some(books),
                });
            }
            t.finish();
            t
        };
        let mut a = run(1.0);
        a.merge(&run(-1.0));
        let rows = a.rows();
        assert_eq!(rows.len(), 10);
        let last = rows[9];
        assert!((last.time - 1.0).abs() < 1e-12);
        assert!(last.mean.abs() < 1e-12);
        assert!((last.var - 200.0).abs() < 1e-9, "{last:?}");
        let d = a.diffusion().unwrap();
        assert!((d.mean - 200.0).abs() < 1e-9);
    }
}
