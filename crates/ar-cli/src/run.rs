//! Running replicas of a system and accumulating their statistics.
//!
//! Each replica has its own streams derived from `(seed, replica)`, replicas run on a rayon
//! pool of the requested size, and their statistics are merged in replica order, so the
//! result is bit-identical for any thread count.

use crate::config::System;
use ar_core::stats::CovarianceStats;
use ar_core::LagCorrelations;
use ar_coupling::{
    diffusion::DiffusionRun, train::TrainRun, CouplingError, MassBalance, Simulation, Streams,
};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::ops::Range;
use std::time::Instant;

/// Batches per replica for batch-means errors.
pub const BATCHES: u64 = 32;

/// What to run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Master seed.
    pub seed: u64,
    /// Replica indices to run (half-open).
    pub replicas: Range<u64>,
    /// Worker threads (0: rayon's default).
    pub threads: usize,
    /// Measured continuum steps per replica (after `burn_in`).
    pub steps: u64,
    /// Discarded continuum steps.
    pub burn_in: u64,
    /// Sample every this many steps.
    pub sample_every: u64,
    /// Lags (in steps) of two-time correlations.
    pub lags: Vec<usize>,
    /// Show a progress bar (only drawn on a terminal).
    pub progress: bool,
}

/// Merged statistics of all replicas.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct RunResult {
    /// Cell densities (passengers per train for the train model).
    pub density: CovarianceStats,
    /// Train velocities (train model only).
    pub velocity: Option<CovarianceStats>,
    /// Two-time correlations at the configured lags: densities, and velocities for trains.
    pub lagged: Option<(LagCorrelations, Option<LagCorrelations>)>,
    /// Mass books of each replica.
    pub balances: Vec<MassBalance>,
    /// Negative-density events, summed.
    pub negative_events: u64,
    /// Samples left out of the velocity statistics because a train was empty.
    pub invalid_samples: u64,
    /// Wall time in seconds.
    pub wall_seconds: f64,
}

/// Build replica `replica` of a system.
///
/// # Errors
/// The coupler's construction error.
pub fn build(
    sys: &System,
    seed: u64,
    replica: u64,
) -> Result<Box<dyn Simulation + Send>, CouplingError> {
    Ok(match sys {
        System::Diffusion(s) => Box::new(DiffusionRun::new(s, seed, replica)?),
        System::Train(s) => Box::new(TrainRun::new(s, seed, replica)?),
    })
}

struct Replica {
    density: CovarianceStats,
    velocity: Option<CovarianceStats>,
    lagged: Option<(LagCorrelations, Option<LagCorrelations>)>,
    balance: MassBalance,
    negative: u64,
    invalid: u64,
}

fn run_replica(
    sys: &System,
    opt: &RunOptions,
    replica: u64,
    bar: &ProgressBar,
) -> Result<Replica, CouplingError> {
    let m = sys.cells();
    let train = matches!(sys, System::Train(_));
    let mut sim = build(sys, opt.seed, replica)?;
    let mut rngs = Streams::new(opt.seed, replica);
    let samples = opt.steps / opt.sample_every;
    let batch = CovarianceStats::batch_len_for(samples, BATCHES);
    let mut density = CovarianceStats::new(m, batch);
    let mut velocity = train.then(|| CovarianceStats::new(m, batch));
    let mut lagged = (!opt.lags.is_empty()).then(|| {
        (
            LagCorrelations::new(m, &opt.lags, batch),
            train.then(|| LagCorrelations::new(m, &opt.lags, batch)),
        )
    });
    let mut obs = vec![0.0; sim.observables()];
    let mut invalid = 0;
    let tick = 4096u64;
    let total = opt.burn_in + opt.steps;
    for step in 1..=total {
        sim.step(&mut rngs);
        if step % tick == 0 {
            bar.inc(tick);
        }
        if step <= opt.burn_in {
            continue;
        }
        let sample = (step - opt.burn_in) % opt.sample_every == 0;
        if lagged.is_none() && !sample {
            continue;
        }
        let valid = sim.observe(&mut obs);
        if let Some((ld, lv)) = lagged.as_mut() {
            // Lags pair observations of the measured part only; the velocity pairs skip
            // steps in which a train was empty.
            ld.push(Some(&obs[..m]), sample);
            if let Some(lv) = lv.as_mut() {
                lv.push(valid.then_some(&obs[m..2 * m]), sample);
            }
        }
        if !sample {
            continue;
        }
        density.push(&obs[..m]);
        if let Some(v) = velocity.as_mut() {
            if valid {
                v.push(&obs[m..2 * m]);
            } else {
                invalid += 1;
            }
        }
    }
    bar.inc(total % tick);
    density.finish();
    if let Some(v) = velocity.as_mut() {
        v.finish();
    }
    if let Some((ld, lv)) = lagged.as_mut() {
        ld.finish();
        if let Some(lv) = lv.as_mut() {
            lv.finish();
        }
    }
    Ok(Replica {
        density,
        velocity,
        lagged,
        balance: sim.balance(),
        negative: sim.negative_events(),
        invalid,
    })
}

/// Run the replicas and merge them in replica order.
///
/// # Errors
/// A construction error (the config was validated before, so this is rare), or a thread
/// pool that cannot be built.
pub fn run(sys: &System, opt: &RunOptions) -> Result<RunResult, anyhow::Error> {
    let start = Instant::now();
    let n = opt.replicas.end - opt.replicas.start;
    let bar = if opt.progress {
        let b = ProgressBar::new(n * (opt.burn_in + opt.steps));
        b.set_style(
            ProgressStyle::with_template(
                "{bar:40} {percent:>3}% steps {human_pos}/{human_len} eta {eta}",
            )
            .expect("valid template"),
        );
        b
    } else {
        ProgressBar::hidden()
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opt.threads)
        .build()?;
    let reps: Vec<Result<Replica, CouplingError>> = pool.install(|| {
        opt.replicas
            .clone()
            .into_par_iter()
            .map(|r| run_replica(sys, opt, r, &bar))
            .collect()
    });
    bar.finish_and_clear();
    let mut it = reps.into_iter();
    let first = it.next().expect("at least one replica")?;
    let mut out = RunResult {
        density: first.density,
        velocity: first.velocity,
        lagged: first.lagged,
        balances: vec![first.balance],
        negative_events: first.negative,
        invalid_samples: first.invalid,
        wall_seconds: 0.0,
    };
    for r in it {
        let r = r?;
        out.absorb(RunResult {
            density: r.density,
            velocity: r.velocity,
            lagged: r.lagged,
            balances: vec![r.balance],
            negative_events: r.negative,
            invalid_samples: r.invalid,
            wall_seconds: 0.0,
        });
    }
    out.wall_seconds = start.elapsed().as_secs_f64();
    Ok(out)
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
        self.wall_seconds += r.wall_seconds;
    }
}
