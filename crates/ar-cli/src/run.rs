//! Running replicas of a system: a thin use of [`ar_driver`], which owns the loop, the
//! statistics, the checkpoints and the merge in replica order. This module adds what only
//! the CLI has: the concrete systems ([`AnySim`], `ar_coupling::SystemRun`), a progress bar on a terminal, and the
//! signal handling of `arsim run` ([`Signals`]).

use crate::config::System;
use ar_coupling::{CouplingError, SystemRun};
use ar_driver::{Checkpoints, Driver, Plan};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

pub use ar_driver::{RunResult, BATCHES};

/// A run of either model, serializable for checkpoints.
pub type AnySim = SystemRun;

/// Build replica `replica` of a system.
///
/// # Errors
/// The coupler's construction error.
pub fn build(sys: &System, seed: u64, replica: u64) -> Result<AnySim, CouplingError> {
    SystemRun::new(sys, seed, replica)
}

/// Whether the system's observables end with velocities (the train model's `2 M`).
pub fn has_velocities(sys: &System) -> bool {
    matches!(sys, System::Train(_))
}

/// The observers a CLI run attaches: for exclusion runs the current through the middle
/// face and, with `measure.shock`, the shock tracker ([`crate::exclusion::observers`]);
/// `None` otherwise (which a checkpoint stores as it stores no observer).
pub type Measures = Option<(ar_driver::MiddleCurrent, Option<ar_driver::ShockTracker>)>;

/// The outcome of [`run_with`]: finished statistics, or an interrupted run whose state is
/// saved.
#[derive(Debug)]
pub enum Outcome {
    /// All replicas finished: the built-in statistics and the merged observers.
    Done(Box<RunResult>, Box<Measures>),
    /// The interrupt flag was raised: every unfinished replica saved its state in the
    /// checkpoint folder.
    Interrupted,
}

/// Progress on standard error: a bar on a terminal; otherwise (a batch job's log) one
/// line every `ARSIM_PROGRESS_SECONDS` (default 30) seconds with the steps done, the rate
/// and the time left.
enum Progress {
    Bar(ProgressBar),
    Log {
        start: std::time::Instant,
        every: f64,
        next: std::sync::Mutex<f64>,
    },
}

impl Progress {
    fn new(total: u64) -> Self {
        if std::io::stderr().is_terminal() {
            return Progress::Bar(progress_bar(total));
        }
        let every = std::env::var("ARSIM_PROGRESS_SECONDS")
            .ok()
            .and_then(|v| v.parse::<f64>().ok())
            .filter(|v| v.is_finite() && *v > 0.0)
            .unwrap_or(30.0);
        Progress::Log {
            start: std::time::Instant::now(),
            every,
            next: std::sync::Mutex::new(every),
        }
    }

    fn update(&self, done: u64, total: u64) {
        match self {
            Progress::Bar(b) => b.set_position(done),
            Progress::Log { start, every, next } => {
                let t = start.elapsed().as_secs_f64();
                let mut n = next.lock().unwrap_or_else(|e| e.into_inner());
                if t < *n {
                    return;
                }
                *n = t + every;
                let rate = done as f64 / t.max(1e-9);
                let left = total.saturating_sub(done) as f64 / rate.max(1e-9);
                eprintln!(
                    "progress: {done}/{total} steps ({:.1} %), {rate:.3e} steps/s, about {left:.0} s left",
                    100.0 * done as f64 / total.max(1) as f64
                );
            }
        }
    }

    fn finish(&self) {
        if let Progress::Bar(b) = self {
            b.finish_and_clear();
        }
    }
}

/// A bar on standard error.
fn progress_bar(total: u64) -> ProgressBar {
    let b = ProgressBar::new(total);
    b.set_style(
        ProgressStyle::with_template(
            "{bar:40} {percent:>3}% steps {human_pos}/{human_len} eta {eta}",
        )
        .expect("valid template"),
    );
    b
}

/// Run the replicas of `plan` (resuming any saved in the checkpoint folder), stopping
/// when `interrupt` is raised, with a progress bar on a terminal.
///
/// # Errors
/// The driver's: an invalid plan (the config was validated before, so this is rare), a
/// construction error, a thread pool that cannot be built, or a checkpoint that cannot be
/// written, read or matched to the plan.
pub fn run_with(
    sys: &System,
    plan: &Plan,
    ck: Option<Checkpoints>,
    interrupt: Option<Arc<AtomicBool>>,
) -> anyhow::Result<Outcome> {
    let bar = Progress::new(plan.replica_count() * (plan.burn_in + plan.steps));
    let mut driver =
        Driver::new(plan.clone())?.with_progress(|done, total| bar.update(done, total));
    if let Some(ck) = ck {
        driver = driver.with_checkpoints(ck);
    }
    if let Some(flag) = interrupt {
        driver = driver.with_interrupt(flag);
    }
    let out = driver.run_observed(
        |seed, replica| build(sys, seed, replica),
        |setup| crate::exclusion::observers(sys, setup),
    );
    bar.finish();
    Ok(match out? {
        ar_driver::Outcome::Done(f) => Outcome::Done(Box::new(f.result), Box::new(f.observer)),
        ar_driver::Outcome::Interrupted => Outcome::Interrupted,
    })
}

/// Run without checkpoints or interrupts (figures): see [`run_with`].
///
/// # Errors
/// As [`run_with`].
pub fn run(sys: &System, plan: &Plan) -> anyhow::Result<RunResult> {
    Ok(run_measured(sys, plan)?.0)
}

/// [`run`] with the merged observers.
///
/// # Errors
/// As [`run_with`].
pub fn run_measured(sys: &System, plan: &Plan) -> anyhow::Result<(RunResult, Measures)> {
    match run_with(sys, plan, None, None)? {
        Outcome::Done(r, m) => Ok((*r, *m)),
        Outcome::Interrupted => anyhow::bail!("interrupted"),
    }
}

/// SIGINT (Ctrl-C) and SIGTERM raise one interrupt flag for the driver; the run then saves
/// and exits with `128 +` the signal's number: 130 for SIGINT, 143 for SIGTERM. A second
/// signal while the replicas are saving exits at once with the same code (the states saved
/// before stay valid: every file is replaced atomically).
#[derive(Debug, Clone)]
pub struct Signals {
    /// The flag the driver watches.
    pub flag: Arc<AtomicBool>,
    /// The last signal received (0: none).
    signal: Arc<AtomicUsize>,
}

impl Signals {
    /// Install the handlers.
    ///
    /// # Errors
    /// The operating system refused a handler.
    pub fn install() -> std::io::Result<Self> {
        use signal_hook::consts::{SIGINT, SIGTERM};
        let s = Self {
            flag: Arc::new(AtomicBool::new(false)),
            signal: Arc::new(AtomicUsize::new(0)),
        };
        for sig in [SIGINT, SIGTERM] {
            // Actions run in registration order: a second signal finds the flag raised and
            // terminates; a first one records itself, then raises the flag.
            signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, s.flag.clone())?;
            signal_hook::flag::register_usize(sig, s.signal.clone(), sig as usize)?;
            signal_hook::flag::register(sig, s.flag.clone())?;
        }
        Ok(s)
    }

    /// The exit code for the signal received: 130 (SIGINT) or 143 (SIGTERM).
    pub fn exit_code(&self) -> i32 {
        match self.signal.load(Ordering::SeqCst) {
            0 => 128 + signal_hook::consts::SIGINT,
            s => 128 + s as i32,
        }
    }
}
