//! The driver: replicas on a thread pool, merged in replica order.

use crate::observer::{Observer, Setup};
use crate::replica::{ReplicaState, Shared};
use crate::{Checkpoints, DriverError, Plan, RunResult};
use ar_coupling::Simulation;
use rayon::prelude::*;
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// A finished run: the merged statistics, the merged user observer and every replica's
/// final simulation, in replica order.
#[derive(Debug, Clone)]
pub struct Finished<S, O> {
    /// Built-in statistics of all replicas, merged in replica order.
    pub result: RunResult,
    /// The user observers of all replicas, merged in replica order.
    pub observer: O,
    /// The simulations after their last step (replica `plan.replicas.start + i` at `i`).
    pub sims: Vec<S>,
    /// The steps (burn-in included) each replica had done when this run loaded it from its
    /// checkpoint; 0 for a replica built afresh.
    pub resumed_from: Vec<u64>,
}

/// What [`Driver::run`] ends with.
#[derive(Debug, Clone)]
pub enum Outcome<S, O> {
    /// Every replica finished.
    Done(Box<Finished<S, O>>),
    /// The interrupt flag was raised first: with checkpoints, every replica that moved
    /// since its last save saved its state, and running the same plan on the same folder
    /// continues where they stopped.
    Interrupted,
}

impl<S, O> Outcome<S, O> {
    /// The finished run.
    ///
    /// # Errors
    /// [`DriverError::Interrupted`] for an interrupted one.
    pub fn into_finished(self) -> Result<Finished<S, O>, DriverError> {
        match self {
            Outcome::Done(f) => Ok(*f),
            Outcome::Interrupted => Err(DriverError::Interrupted),
        }
    }
}

/// Runs the replicas of a [`Plan`]: each is built by a closure from `(seed, replica)`,
/// stepped `burn_in + steps` times with its own [`Streams`](ar_coupling::Streams), observed
/// by the built-in statistics and an optional user [`Observer`], checkpointed if asked, and
/// merged with the others in replica order, so that the result has the same bits for any
/// thread count and whether or not the run was interrupted and resumed.
pub struct Driver<'a> {
    plan: Plan,
    checkpoints: Option<Checkpoints>,
    interrupt: Option<Arc<AtomicBool>>,
    progress: Option<Box<dyn Fn(u64, u64) + Sync + 'a>>,
}

impl std::fmt::Debug for Driver<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Driver")
            .field("plan", &self.plan)
            .field("checkpoints", &self.checkpoints)
            .field("interrupt", &self.interrupt)
            .field("progress", &self.progress.is_some())
            .finish()
    }
}

impl<'a> Driver<'a> {
    /// A driver for `plan`, without checkpoints, interrupt flag or progress callback.
    ///
    /// # Errors
    /// The plan's [`validate`](Plan::validate) error.
    pub fn new(plan: Plan) -> Result<Self, DriverError> {
        plan.validate()?;
        Ok(Self {
            plan,
            checkpoints: None,
            interrupt: None,
            progress: None,
        })
    }

    /// The plan.
    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    /// Save and resume replica states in a folder.
    pub fn with_checkpoints(self, checkpoints: Checkpoints) -> Self {
        Self {
            checkpoints: Some(checkpoints),
            ..self
        }
    }

    /// Stop when `flag` becomes `true` (a signal handler sets it, say). Every replica looks
    /// at it before every step, so a stop takes one step plus a save.
    pub fn with_interrupt(self, flag: Arc<AtomicBool>) -> Self {
        Self {
            interrupt: Some(flag),
            ..self
        }
    }

    /// Call `f(done_steps, total_steps)` as the run goes (from the worker threads, one call
    /// at a time, with `done_steps` rising; every 10 to 100 ms per replica, at most every
    /// 4096 steps). `total_steps` is `replicas * (burn_in + steps)`; resumed steps count as
    /// done.
    pub fn with_progress(self, f: impl Fn(u64, u64) + Sync + 'a) -> Self {
        Self {
            progress: Some(Box::new(f)),
            ..self
        }
    }

    /// Run with the built-in statistics only: see [`run_observed`](Self::run_observed).
    ///
    /// # Errors
    /// As [`run_observed`](Self::run_observed).
    pub fn run<S, B, E>(&self, build: B) -> Result<Outcome<S, ()>, DriverError>
    where
        S: Simulation + Serialize + DeserializeOwned + Send,
        B: Fn(u64, u64) -> Result<S, E> + Sync,
        E: Into<Box<dyn std::error::Error + Send + Sync>>,
    {
        self.run_observed(build, |_| ())
    }

    /// Run every replica of the plan: `build(seed, replica)` makes its simulation (unless
    /// it resumes from a checkpoint), `observer(&setup)` its user observer.
    ///
    /// # Errors
    /// A build error, a simulation whose observables do not fit the plan (an odd count
    /// with velocities, fewer cells than a spectrum mode), a thread pool that cannot be
    /// made, a checkpoint interval of zero, or a checkpoint that cannot be written, read,
    /// parsed or matched to this plan.
    pub fn run_observed<S, B, E, O, F>(
        &self,
        build: B,
        observer: F,
    ) -> Result<Outcome<S, O>, DriverError>
    where
        S: Simulation + Serialize + DeserializeOwned + Send,
        B: Fn(u64, u64) -> Result<S, E> + Sync,
        E: Into<Box<dyn std::error::Error + Send + Sync>>,
        O: Observer,
        F: Fn(&Setup) -> O + Sync,
    {
        let start = Instant::now();
        let plan = &self.plan;
        if let Some(ck) = &self.checkpoints {
            ck.validate()?;
            std::fs::create_dir_all(&ck.dir).map_err(|source| DriverError::Io {
                action: "creating",
                path: ck.dir.clone(),
                source,
            })?;
        }
        let shared = Shared {
            plan,
            checkpoints: self.checkpoints.as_ref(),
            interrupt: self.interrupt.as_deref(),
            progress: self.progress.as_deref(),
            done: Mutex::new(0),
            total: plan.replica_count() * (plan.burn_in + plan.steps),
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(plan.threads)
            .build()?;
        type Part<S, O> = ((RunResult, O, S), u64);
        let reps: Vec<Result<Option<Part<S, O>>, DriverError>> = pool.install(|| {
            plan.replicas
                .clone()
                .into_par_iter()
                .map(|r| {
                    if shared.interrupted() {
                        return Ok(None);
                    }
                    let saved = match shared.checkpoints {
                        Some(ck) => ReplicaState::load(ck, plan, r)?,
                        None => None,
                    };
                    let resumed_at = saved.as_ref().map(|s| s.step());
                    let mut st = match saved {
                        Some(s) => s,
                        None => ReplicaState::new(plan, r, &build, &observer)?,
                    };
                    let done = st.advance(&shared)?;
                    if let (true, Some(ck)) = (done, shared.checkpoints) {
                        // Kept finished, so that resuming after an interrupt elsewhere
                        // does not redo it.
                        if resumed_at != Some(st.step()) {
                            st.save(ck)?;
                        }
                    }
                    Ok(done.then(|| (st.into_parts(), resumed_at.unwrap_or(0))))
                })
                .collect()
        });
        let mut parts = Vec::with_capacity(reps.len());
        for r in reps {
            match r? {
                Some(p) => parts.push(p),
                None => return Ok(Outcome::Interrupted),
            }
        }
        let mut it = parts.into_iter();
        let ((mut result, mut obs, sim), at) = it.next().expect("validated: at least one replica");
        let (mut sims, mut resumed_from) = (vec![sim], vec![at]);
        for ((r, o, s), at) in it {
            result.absorb(r);
            obs.merge(&o);
            sims.push(s);
            resumed_from.push(at);
        }
        result.wall_seconds = start.elapsed().as_secs_f64();
        Ok(Outcome::Done(Box::new(Finished {
            result,
            observer: obs,
            sims,
            resumed_from,
        })))
    }
}
