//! User observers: anything that watches the measured steps of a replica, is saved with it
//! in checkpoints, and merges with the observers of later replicas.

use serde::de::DeserializeOwned;
use serde::Serialize;

/// One measured step as an observer sees it.
#[derive(Debug, Clone, Copy)]
pub struct Observation<'a> {
    /// Measured step, `1..=steps`, counted after the burn-in.
    pub step: u64,
    /// The simulation's observables after the step ([`Simulation::observe`]).
    ///
    /// [`Simulation::observe`]: ar_coupling::Simulation::observe
    pub values: &'a [f64],
    /// `false` when the simulation reported the observation invalid (an empty train has no
    /// velocity); the built-in velocity statistics skip such samples.
    pub valid: bool,
    /// Whether this step is a sample (`step % sample_every == 0`).
    pub sample: bool,
    /// The simulation's mass books after the step, when the observer asked for them
    /// ([`Observer::wants_books`]).
    pub books: Option<ar_coupling::MassBalance>,
}

/// What an observer is built with, once per replica (a resumed replica brings its saved
/// observer instead).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Setup {
    /// The replica.
    pub replica: u64,
    /// [`Simulation::observables`](ar_coupling::Simulation::observables) of its simulation.
    pub observables: usize,
    /// Cells `M`: all observables, or half of them when the plan has velocities.
    pub cells: usize,
    /// Samples the replica will take.
    pub samples: u64,
    /// The batch length the built-in statistics use (`samples / batches`).
    pub batch_len: u64,
}

/// An observer of a replica's measured steps.
///
/// Life cycle, per replica: built by the run's factory from a [`Setup`] (or restored from
/// the replica's checkpoint), [`record`](Observer::record) for each measured step in order,
/// [`finish`](Observer::finish) once after the last step. The driver then merges the
/// finished observers in replica order, `first.merge(&second)`, `first.merge(&third)`, ...,
/// so a merge that appends (like [`CovarianceStats::merge`]) gives the same bits for any
/// thread count. The observer is serialized with its replica at every checkpoint, so its
/// whole state must be in its serialized fields: a resumed run then gives exactly the bits
/// of an uninterrupted one.
///
/// The unit type `()` observes nothing; a pair `(A, B)` runs both.
///
/// [`CovarianceStats::merge`]: ar_core::stats::CovarianceStats::merge
pub trait Observer: Serialize + DeserializeOwned + Send {
    /// Whether [`record`](Observer::record) sees every measured step (`true`) or only the
    /// samples (`false`, the default). Asked once per replica. Observing every step costs
    /// one `Simulation::observe` per step where the built-in statistics would not need it.
    fn every_step(&self) -> bool {
        false
    }

    /// Whether [`Observation::books`] should carry the mass books (`false`, the default:
    /// reading them costs one pass over the cells per record).
    fn wants_books(&self) -> bool {
        false
    }

    /// Record one measured step (only samples unless [`every_step`](Observer::every_step)).
    fn record(&mut self, obs: &Observation<'_>);

    /// Called once after the replica's last step, before any merge.
    fn finish(&mut self) {}

    /// Append the observer of a later replica.
    fn merge(&mut self, later: &Self);
}

impl Observer for () {
    fn record(&mut self, _: &Observation<'_>) {}
    fn merge(&mut self, _: &Self) {}
}

/// `None` observes nothing (and serializes as `()` does, so a checkpoint of a run without
/// an observer restores as `None`).
impl<O: Observer> Observer for Option<O> {
    fn every_step(&self) -> bool {
        self.as_ref().is_some_and(|o| o.every_step())
    }

    fn wants_books(&self) -> bool {
        self.as_ref().is_some_and(|o| o.wants_books())
    }

    fn record(&mut self, obs: &Observation<'_>) {
        if let Some(o) = self {
            o.record(obs);
        }
    }

    fn finish(&mut self) {
        if let Some(o) = self {
            o.finish();
        }
    }

    fn merge(&mut self, later: &Self) {
        // One factory builds every replica's observer: both are `Some` or both `None`.
        if let (Some(a), Some(b)) = (self.as_mut(), later) {
            a.merge(b);
        }
    }
}

impl<A: Observer, B: Observer> Observer for (A, B) {
    fn every_step(&self) -> bool {
        self.0.every_step() || self.1.every_step()
    }

    fn wants_books(&self) -> bool {
        self.0.wants_books() || self.1.wants_books()
    }

    fn record(&mut self, obs: &Observation<'_>) {
        // Each side sees what it asked for.
        if obs.sample || self.0.every_step() {
            self.0.record(obs);
        }
        if obs.sample || self.1.every_step() {
            self.1.record(obs);
        }
    }

    fn finish(&mut self) {
        self.0.finish();
        self.1.finish();
    }

    fn merge(&mut self, later: &Self) {
        self.0.merge(&later.0);
        self.1.merge(&later.1);
    }
}
