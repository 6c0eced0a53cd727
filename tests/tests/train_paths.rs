//! Train-model paths held against theory nowhere else (release mode): two-time
//! correlations of passengers and velocities, a hybrid with two interfaces, and
//! bit-identical results whatever the thread count.
//!
//! - Lags: every entry of `<dn(t + k) dn(t)^T>` and `<dv(t + k) dv(t)^T>` at three lags
//!   against `ar_theory::moments` with `Request { lags }` (`A^k C` of the driver's own
//!   discrete-time step; velocities `J A^k C J^T` by the delta method): the stochastic
//!   hybrid of `train_hybrid.rs` (`dt = 0.05`, lags of 1, 5 and 20 `tau`) and pure particles
//!   (`dt = 0.5`, same lags). Platforms `(1000, -1)` and `(3000, +1)`: `nbar` 1182–2818, where
//!   the linear-noise theory's `O(1/nbar)` velocity corrections (~`3/nbar` of `<dv^2>`, at
//!   most 0.25 %) are below the ~0.6 % batch-means errors; the passenger lags are exact.
//! - Two interfaces: particle trains `3..7` of 10 between two stochastic continuum pieces,
//!   means, `<dn dn>`, `<dv dv>` and the whole `<dn dv>` block (230 entries) against the exact
//!   discrete-time hybrid theory.
//!
//! Thresholds: Bonferroni over each test's entries at family-wise false-positive rate
//! `1e-3`, Student-t with 49 degrees of freedom (50 batches), batch-means errors. Seed from
//! `TRAIN_SEED` (default 1).

mod common;

use ar_core::system::{ContinuumKind, System, TrainSystem};
use ar_coupling::train::TrainRun;
use ar_coupling::Simulation;
use ar_driver::{Driver, Plan};
use ar_theory::train::{theory, TrainTheoryKind};
use common::*;

fn seed() -> u64 {
    std::env::var("TRAIN_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1)
}

const M: usize = 10;
const ALPHA: f64 = 1e-3;

fn base(dt: f64) -> TrainSystem {
    system(M, (1000.0, -1.0), (3000.0, 1.0), dt)
}

fn lag_plan(seed: u64, burn: u64, steps: u64, every: u64, lags: &[usize]) -> Plan {
    Plan::default()
        .with_seed(seed)
        .with_replicas(0..1)
        .with_threads(1)
        .with_burn_in(burn)
        .with_steps(steps)
        .with_sample_every(every)
        .with_batches(BATCHES)
        .with_velocities(true)
        .with_lags(lags.to_vec())
}

/// Every entry of the passenger and velocity lags of `sys` against the theory.
fn lagged(what: &str, sys: &TrainSystem, steps_per_tau: u64, samples: u64) {
    let lags: Vec<usize> = [1, 5, 20]
        .iter()
        .map(|&t| (t * steps_per_tau) as usize)
        .collect();
    let th = ar_theory::moments(
        &System::Train(sys.clone()),
        &ar_theory::Request {
            lags: lags.clone(),
            spectrum: None,
        },
    )
    .expect("train theory");
    assert_eq!(th.lags.len(), lags.len());
    let plan = lag_plan(
        seed(),
        200 * steps_per_tau,
        samples * steps_per_tau,
        steps_per_tau,
        &lags,
    );
    let done = Driver::new(plan)
        .expect("valid plan")
        .run(|seed, replica| TrainRun::new(sys, seed, replica))
        .and_then(|o| o.into_finished())
        .expect("valid system");
    assert_eq!(done.result.invalid_samples, 0, "{what}: empty trains");
    let (ld, lv) = done.result.lagged.expect("lags asked for");
    let lv = lv.expect("velocity lags");
    let mut w = Worst::default();
    for (li, lag) in th.lags.iter().enumerate() {
        assert_eq!(lag.k, lags[li]);
        let tv = lag.velocity.as_ref().expect("velocity lags of the theory");
        for i in 0..M {
            for j in 0..M {
                let e = ld.entry(li, i, j);
                w.add(
                    format!("lag {} <dn_{i} dn_{j}>", lag.k),
                    (e.value, e.err),
                    lag.density[i * M + j],
                );
                let e = lv.entry(li, i, j);
                w.add(
                    format!("lag {} <dv_{i} dv_{j}>", lag.k),
                    (e.value, e.err),
                    tv[i * M + j],
                );
            }
        }
    }
    // The lags are resolved: the shortest lag's passenger correlation of a middle train is
    // many errors from zero.
    let e = ld.entry(0, 4, 4);
    assert!(
        e.value > 10.0 * e.err,
        "{what}: lag {} not resolved",
        lags[0]
    );
    let z = bonferroni_threshold(ALPHA, w.count, (BATCHES - 1) as f64);
    w.check_at(&format!("{what}: seed {}", seed()), z);
}

#[test]
fn stochastic_hybrid_two_time() {
    let sys = hybrid(base(0.05), 0..5, ContinuumKind::Stochastic);
    lagged("stochastic train hybrid, lags 1/5/20 tau", &sys, 20, 40_000);
}

#[test]
fn particle_trains_two_time() {
    let sys = base(0.5);
    lagged("particle trains, lags 1/5/20 tau", &sys, 2, 40_000);
}

#[test]
fn hybrid_with_two_interfaces_matches_its_exact_theory() {
    let sys = hybrid(base(0.05), 3..7, ContinuumKind::Stochastic);
    let t = theory(&sys).unwrap();
    assert_eq!(t.kind, TrainTheoryKind::DiscreteHybrid);
    assert!(t.residual < 1e-10, "residual {}", t.residual);
    let m = measure(&sys, seed(), 4_000, 60_000, 20);
    assert_eq!((m.empty, m.negative), (0, 0));
    let b = m.run.balance();
    assert!(b.interface_to_continuum > 0.0 && b.interface_to_particles > 0.0);
    let mut w = Worst::default();
    w.means2(&m, &t);
    w.cov(&m, &t, false);
    w.cov(&m, &t, true);
    w.cross(&m, &t);
    assert_eq!(w.count, 230);
    let z = bonferroni_threshold(ALPHA, w.count, (BATCHES - 1) as f64);
    w.check_at(&format!("train hybrid, particles 3..7, seed {}", seed()), z);
}

/// Four replicas of a stochastic hybrid with reflux and lags, on 1, 2 and 3 threads:
/// every statistic, book and final state must be the same bits.
#[test]
fn train_results_do_not_depend_on_the_thread_count() {
    let mut sys = hybrid(base(0.025), 3..7, ContinuumKind::Stochastic);
    sys.layout.coupling = ar_core::system::Coupling::Reflux;
    sys.layout.substeps = 2;
    let go = |threads: usize| {
        let plan = lag_plan(seed(), 500, 3_000, 5, &[1, 40])
            .with_replicas(0..4)
            .with_threads(threads);
        Driver::new(plan)
            .unwrap()
            .run(|seed, replica| TrainRun::new(&sys, seed, replica))
            .and_then(|o| o.into_finished())
            .unwrap()
    };
    let one = go(1);
    assert_eq!(one.sims.len(), 4);
    assert_eq!(one.result.density.count(), 4 * 600);
    for threads in [2, 3] {
        let other = go(threads);
        let (a, b) = (&one.result, &other.result);
        assert_eq!(
            a.density, b.density,
            "{threads} threads: passenger statistics"
        );
        assert_eq!(
            a.velocity, b.velocity,
            "{threads} threads: velocity statistics"
        );
        assert_eq!(a.lagged, b.lagged, "{threads} threads: lags");
        assert_eq!(a.balances, b.balances, "{threads} threads: mass books");
        assert_eq!(a.invalid_samples, b.invalid_samples);
        assert_eq!(a.negative_events, b.negative_events);
        for (x, y) in one.sims.iter().zip(&other.sims) {
            let (px, py) = (x.particles().unwrap(), y.particles().unwrap());
            assert_eq!(
                px.velocities(),
                py.velocities(),
                "{threads} threads: final state"
            );
            assert_eq!(x.momentum_balance(), y.momentum_balance());
        }
    }
    // The replicas differ from each other (each has its own streams).
    assert_ne!(
        one.sims[0].particles().unwrap().velocities(),
        one.sims[1].particles().unwrap().velocities()
    );
}
