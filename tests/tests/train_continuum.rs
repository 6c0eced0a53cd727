//! The explicit train continuum against its exact discrete-time theory (docs/models.md):
//! stochastic (every face noisy), half-stochastic (`noisy_faces`), deterministic.
//! `M = 10`, `tau = 1`, `dt = 0.25` (`lambda = dt/(2 tau) = 0.125`, large enough that the
//! discrete-time covariance differs visibly from the continuous-time one), platforms
//! `(1000, -1)` and `(3000, +1)`: both gradients.
//!
//! The passenger statistics of the discrete theory are exact (the mass noise is affine in
//! the state); velocity statistics are linearised at the mean (momentum noise `vbar` times
//! the mass noise, delta method for `v = p/n`), with `O(1/nbar)` corrections: at
//! `nbar = 200` the second-order delta-method excess of `<dv^2>` (~`3/nbar`, ~1 %) was
//! resolved at 5 sigma with 10^6 samples, so `nbar >= 1000` here (~0.2 %, below the ~0.3 %
//! errors of 5e5 samples). The cross block `<dn_i dv_j>` is compared too (all `M^2`
//! entries, delta method on the theory's `(n, p)` covariance). Thresholds: 5 sigma with batch-means errors, Bonferroni over the entries
//! (see `common/mod.rs`). Seed from `TRAIN_SEED` (default 1).

mod common;

use ar_core::system::ContinuumKind;
use ar_theory::train::{discrete_continuum, layout_faces, linear_noise};
use common::*;

fn seed() -> u64 {
    std::env::var("TRAIN_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1)
}

const M: usize = 10;
const DT: f64 = 0.25;
const EVERY: u64 = 4;
const BURN: u64 = 2000;

fn base() -> ar_core::system::TrainSystem {
    system(M, (1000.0, -1.0), (3000.0, 1.0), DT)
}

#[test]
fn stochastic_continuum_matches_its_discrete_theory() {
    let sys = continuum(base(), ContinuumKind::Stochastic, None);
    let t = discrete_continuum(&sys, &layout_faces(&sys)).unwrap();
    assert!(t.residual < 1e-12);
    let m = measure(&sys, seed(), BURN, 500_000, EVERY);
    assert_eq!((m.empty, m.negative), (0, 0));
    print_row(&m, &t, 5, "stochastic continuum");
    check_means(&m, &t, "stochastic continuum");
    check_cov(&m, &t, false, "stochastic continuum");
    check_cov(&m, &t, true, "stochastic continuum");
    check_cross(&m, &t, "stochastic continuum");
    // The discrete-time effect is resolved: the continuous-time theory is off by many sigma
    // on the passenger variances (explicit Euler's `(I + lambda/2 Lap)^{-1}` excess).
    let c = linear_noise(&sys).unwrap();
    let worst = (0..M)
        .map(|i| {
            let (v, e) = m.cov(i, i);
            (v - c.cov_n[(i, i)]).abs() / e
        })
        .fold(0.0, f64::max);
    println!(
        "continuous-time theory vs the explicit continuum: worst {worst:.1} sigma on <dn_i^2>"
    );
    assert!(
        worst > 2.0 * Z,
        "the discrete-time effect should be resolved"
    );
}

#[test]
fn half_stochastic_continuum_matches_its_discrete_theory() {
    let sys = continuum(base(), ContinuumKind::Stochastic, Some(6)); // faces 0..=5 noisy
    let faces = layout_faces(&sys);
    assert_eq!(faces.iter().filter(|&&f| f).count(), 6);
    let t = discrete_continuum(&sys, &faces).unwrap();
    let m = measure(&sys, seed(), BURN, 500_000, EVERY);
    assert_eq!((m.empty, m.negative), (0, 0));
    print_row(&m, &t, 7, "half-stochastic continuum");
    check_means(&m, &t, "half-stochastic continuum");
    check_cov(&m, &t, false, "half-stochastic continuum");
    check_cov(&m, &t, true, "half-stochastic continuum");
    check_cross(&m, &t, "half-stochastic continuum");
}

#[test]
fn deterministic_continuum_is_quiet_and_on_the_lines() {
    let sys = continuum(base(), ContinuumKind::Deterministic, None);
    let t = discrete_continuum(&sys, &layout_faces(&sys)).unwrap();
    let m = measure(&sys, seed(), 0, 1000, EVERY);
    // It starts on the stationary lines and stays there to round-off.
    for i in 0..M {
        assert!((m.mean(i).0 - t.mean_n[i]).abs() < 1e-9 * t.mean_n[i]);
        assert!((m.mean(M + i).0 - t.mean_v[i]).abs() < 1e-9);
        assert!(m.cov(i, i).0.abs() < 1e-12 && m.cov(M + i, M + i).0.abs() < 1e-12);
        assert_eq!(t.cov_n[(i, i)], 0.0);
    }
}
