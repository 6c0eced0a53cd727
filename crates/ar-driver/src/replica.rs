//! One replica between two steps: its state, its loop, its checkpoint file.

use crate::checkpoint::{read_state_arrays, Checkpoints, SaveEvery};
use crate::observer::{Observation, Observer, Setup};
use crate::plan::PlanKey;
use crate::stats::{Builtin, RunResult};
use crate::{DriverError, Plan};
use ar_core::file::write_atomic;
use ar_core::npy::{self, ArrayFile};
use ar_coupling::{Simulation, Streams};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// What a replica's loop shares with the others.
pub(crate) struct Shared<'a> {
    pub(crate) plan: &'a Plan,
    pub(crate) checkpoints: Option<&'a Checkpoints>,
    pub(crate) interrupt: Option<&'a AtomicBool>,
    pub(crate) progress: Option<&'a (dyn Fn(u64, u64) + Sync)>,
    /// Steps done over all replicas (a lock, so the callback sees a rising count).
    pub(crate) done: Mutex<u64>,
    /// Steps of the whole run.
    pub(crate) total: u64,
}

impl Shared<'_> {
    /// Whether a stop was asked for (a relaxed load: a few tenths of a nanosecond).
    #[inline]
    pub(crate) fn interrupted(&self) -> bool {
        self.interrupt.is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// Add `steps` done and tell the callback.
    pub(crate) fn report(&self, steps: u64) {
        let Some(f) = self.progress else { return };
        let mut done = self.done.lock().unwrap_or_else(|e| e.into_inner());
        *done += steps;
        f(*done, self.total);
    }
}

/// Decides when to look at the clock: after 1 step at first, then doubling the stride while
/// checks come less than 10 ms apart (up to 4096 steps) and halving it when they come more
/// than 100 ms apart, so that the clock costs nothing on fast steps and progress and
/// wall-time saves stay timely on slow ones.
struct Ticker {
    stride: u64,
    countdown: u64,
    last: Instant,
}

impl Ticker {
    const MAX: u64 = 4096;

    fn new() -> Self {
        Self {
            stride: 1,
            countdown: 1,
            last: Instant::now(),
        }
    }

    #[inline]
    fn tick(&mut self) -> bool {
        self.countdown -= 1;
        if self.countdown > 0 {
            return false;
        }
        let now = Instant::now();
        let dt = now - self.last;
        self.last = now;
        if dt < Duration::from_millis(10) && self.stride < Self::MAX {
            self.stride *= 2;
        } else if dt > Duration::from_millis(100) && self.stride > 1 {
            self.stride /= 2;
        }
        self.countdown = self.stride;
        true
    }
}

/// A replica's state file `replica-R.json`: whose it is, the array files beside it, and
/// the state with its large arrays replaced by their names ([`npy::split`]).
#[derive(Serialize, Deserialize)]
struct Saved {
    replica: u64,
    run: String,
    arrays: Vec<ArrayFile>,
    state: serde_json::Value,
}

/// Everything one replica is, between two steps.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(bound(
    serialize = "S: Serialize, O: Serialize",
    deserialize = "S: DeserializeOwned, O: DeserializeOwned"
))]
pub(crate) struct ReplicaState<S, O> {
    replica: u64,
    /// Steps done, burn-in included.
    step: u64,
    plan: PlanKey,
    /// The run identifier of the checkpoints it was saved in (empty without one).
    #[serde(default)]
    run: String,
    sim: S,
    rngs: Streams,
    stats: Builtin,
    observer: O,
}

impl<S, O> ReplicaState<S, O>
where
    S: Simulation + Serialize + DeserializeOwned,
    O: Observer,
{
    /// A fresh replica.
    pub(crate) fn new<B, E, F>(
        plan: &Plan,
        replica: u64,
        build: &B,
        observer: &F,
    ) -> Result<Self, DriverError>
    where
        B: Fn(u64, u64) -> Result<S, E>,
        E: Into<Box<dyn std::error::Error + Send + Sync>>,
        F: Fn(&Setup) -> O,
    {
        let sim = build(plan.seed, replica).map_err(|e| DriverError::Build {
            replica,
            source: e.into(),
        })?;
        let observables = sim.observables();
        let cells = plan.cells(observables)?;
        let setup = Setup {
            replica,
            observables,
            cells,
            samples: plan.samples(),
            batch_len: plan.batch_len(),
        };
        Ok(Self {
            replica,
            step: 0,
            plan: plan.key(),
            run: String::new(),
            stats: Builtin::new(plan, cells)?,
            observer: observer(&setup),
            sim,
            rngs: Streams::new(plan.seed, replica),
        })
    }

    /// Steps done, burn-in included.
    pub(crate) fn step(&self) -> u64 {
        self.step
    }

    /// Save into `ck`: the arrays of the state (`replica-R.STEP.NAME.npy`), then the head
    /// `replica-R.json` that lists them, then remove the arrays of earlier saves.
    pub(crate) fn save(&mut self, ck: &Checkpoints) -> Result<(), DriverError> {
        self.run.clone_from(&ck.run);
        let ser = |source| DriverError::Serialize {
            replica: self.replica,
            source,
        };
        let (state, arrays) = npy::split(|| serde_json::to_value(&*self));
        let state = state.map_err(ser)?;
        let mut listed = Vec::with_capacity(arrays.len());
        for (name, a) in arrays {
            let path = ck.array_path(self.replica, self.step, &name);
            let file = path
                .file_name()
                .and_then(|n| n.to_str())
                .expect("a file name of ASCII")
                .to_owned();
            let (f, bytes) = ArrayFile::encode(file, name, &a);
            write_atomic(&path, &bytes)?;
            listed.push(f);
        }
        let head = Saved {
            replica: self.replica,
            run: self.run.clone(),
            arrays: listed,
            state,
        };
        let text = serde_json::to_string(&head).map_err(ser)?;
        write_atomic(&ck.path(self.replica), text.as_bytes())?;
        ck.remove_stale_arrays(self.replica, &head.arrays)
    }

    /// The saved state of `replica`, if there is one.
    ///
    /// # Errors
    /// An unreadable or damaged file, a missing or edited array file, or one written by
    /// another run, plan or replica.
    pub(crate) fn load(
        ck: &Checkpoints,
        plan: &Plan,
        replica: u64,
    ) -> Result<Option<Self>, DriverError> {
        let path = ck.path(replica);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(source) => {
                return Err(DriverError::Io {
                    action: "reading",
                    path,
                    source,
                })
            }
        };
        let head: Saved = match serde_json::from_str(&text) {
            Ok(s) => s,
            Err(source) => return Err(DriverError::Damaged { path, source }),
        };
        if head.run != ck.run {
            return Err(DriverError::RunMismatch {
                path,
                found: head.run,
                expected: ck.run.clone(),
            });
        }
        let arrays = read_state_arrays(&ck.dir, &head.arrays)?;
        let s: Self = match npy::joined(arrays, || serde_json::from_value(head.state)) {
            Ok(s) => s,
            Err(source) => return Err(DriverError::Damaged { path, source }),
        };
        if s.run != ck.run {
            return Err(DriverError::RunMismatch {
                path,
                found: s.run,
                expected: ck.run.clone(),
            });
        }
        if s.replica != replica || head.replica != replica || s.plan != plan.key() {
            return Err(DriverError::PlanMismatch { path });
        }
        Ok(Some(s))
    }

    /// Advance to the end, or until an interrupt request (checked before every step);
    /// `true` when finished. A save always happens between two whole steps (after the
    /// step's observation is recorded), so a resumed replica repeats nothing and skips
    /// nothing. On an interrupt the state is saved if it moved since it was built or loaded.
    pub(crate) fn advance(&mut self, sh: &Shared<'_>) -> Result<bool, DriverError> {
        let plan = sh.plan;
        let total = plan.burn_in + plan.steps;
        let mut obs = vec![0.0; self.sim.observables()];
        let every_step = self.stats.every_step() || self.observer.every_step();
        let user_every = self.observer.every_step();
        let books = self.observer.wants_books();
        let mut saved_at = self.step;
        let mut reported = self.step;
        sh.report(self.step);
        let mut ticker = Ticker::new();
        let mut last_save = Instant::now();
        while self.step < total {
            if sh.interrupted() {
                if let Some(ck) = sh.checkpoints {
                    if self.step > saved_at {
                        self.save(ck)?;
                    }
                }
                sh.report(self.step - reported);
                return Ok(false);
            }
            self.step += 1;
            self.sim.step(&mut self.rngs);
            let step = self.step;
            if step > plan.burn_in {
                let measured = step - plan.burn_in;
                let sample = measured % plan.sample_every == 0;
                if sample || every_step {
                    let valid = self.sim.observe(&mut obs);
                    self.stats.record(&obs, valid, sample);
                    if sample || user_every {
                        self.observer.record(&Observation {
                            step: measured,
                            values: &obs,
                            valid,
                            sample,
                            books: books.then(|| self.sim.balance()),
                        });
                    }
                }
            }
            let Some(ck) = sh.checkpoints else {
                if ticker.tick() {
                    sh.report(step - reported);
                    reported = step;
                }
                continue;
            };
            let mut due = false;
            if ticker.tick() {
                sh.report(step - reported);
                reported = step;
                if let SaveEvery::WallTime(d) = ck.every {
                    due = last_save.elapsed() >= d;
                }
            }
            if let SaveEvery::Steps(n) = ck.every {
                due = step % n == 0;
            }
            if due && step < total {
                self.save(ck)?;
                saved_at = step;
                last_save = Instant::now();
            }
        }
        sh.report(self.step - reported);
        Ok(true)
    }

    /// Finish the accumulators: the replica's result, observer and final simulation.
    pub(crate) fn into_parts(mut self) -> (RunResult, O, S) {
        self.observer.finish();
        let res = self.stats.into_result(&self.sim);
        (res, self.observer, self.sim)
    }
}
