//! Train-model hybrids (docs/models.md; the article's figures 6 and 7 at a smaller size):
//! particle trains `0..5`, continuum trains `5..10`, `tau = 1`, platforms `(1000, -1)` and
//! `(3000, +1)` (both gradients), Poisson handshakes, the article's step
//! `dt = dt_max / 20 = 0.05 tau` (`lambda = r dt = 0.025`), sampled once per `tau`.
//!
//! Every hybrid is held against its own exact discrete-time theory
//! ([`ar_theory::train::discrete_hybrid`], what [`ar_theory::train::theory`] returns for a
//! hybrid): the driver's step as an affine map with noise (Poisson handshake fills, the
//! particle step as a linear jump process over `dt`, the explicit continuum with its
//! `(1 + lambda)`-type excess, the measured crossings, the reflux register), then
//! `C = A C A^T + Sigma`. The continuous-time particle theory (a) is printed alongside for
//! the stochastic hybrid: at this `dt` the continuum side's passenger variances sit ~2.6 %
//! above it (the defect the exact theory removes).
//!
//! - stochastic hybrid, particles-first, `dt = 0.05`;
//! - stochastic hybrid, reflux `K = 2`, particle step `0.025`, continuum step `0.05`;
//! - the same with `implicit-reflux`;
//! - deterministic hybrid, particles-first, `dt = 0.05`; the ratio of its velocity-correlation
//!   amplitude `sum_ij <dv_i dv_j>` to the full (pure-particle) theory's is printed (the
//!   article: roughly one half), and its distance from the half-noise stand-in.
//!
//! Mean velocities are compared with the second-order delta method
//! `<v> = pbar/nbar - <dn dp>/nbar^2 + pbar <dn^2>/nbar^3` (`mean_v2`; the leading order
//! `pbar/nbar` is off by up to ~3 sigma at the train next to a platform, and printed).
//! The theories linearise the momentum noise and `v = p/n` at the mean: `O(1/nbar)`
//! corrections of the velocity statistics (the second-order delta method alone gives
//! `<dv^2>` an excess ~`3/nbar`). With platforms `(200, 600)` that was 1.3 % at train 0,
//! resolved at ~3 sigma with 3-4e5 samples (seeds 1-5); with `nbar` 1182 to 2818 here it is
//! at most 0.25 %, ~0.4 of the ~0.65 % batch-means errors of 1.2e5 samples. The passenger
//! statistics are exact, and the discrete-time excess over (a) (~2.7 % on the continuum
//! side) is resolved at ~6 sigma.
//!
//! Thresholds: every entry (means of `n` and `v`, upper triangles of `<dn dn>` and
//! `<dv dv>`, and the whole cross block `<dn_i dv_j>` from the theory's `(n, p)` covariance
//! by the delta method: 230 entries) is `(measured - theory) / err`, `err` a batch-means error from 50
//! batches (a Student t with 49 degrees of freedom); the threshold is the Bonferroni bound
//! for a family-wise false-positive rate of `ALPHA = 1e-3` per test. Seed from
//! `TRAIN_SEED` (default 1).

mod common;

use ar_core::system::{ContinuumKind, Coupling, TrainSystem};
use ar_coupling::Simulation;
use ar_theory::train::{half_noise, linear_noise, theory, TrainMoments, TrainTheoryKind};
use common::*;

fn seed() -> u64 {
    std::env::var("TRAIN_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1)
}

/// Samples per test (one per `tau`), from `TRAIN_SAMPLES` if set.
fn samples(default: u64) -> u64 {
    std::env::var("TRAIN_SAMPLES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

const M: usize = 10;
const I: usize = 5;
/// The article's `dt = dt_max / 20`, `dt_max = tau = 1`.
const DT: f64 = 0.05;
const EVERY: u64 = 20; // one sample per tau
const BURN: u64 = 4_000; // 200 tau, eight times the slowest relaxation time (~25 tau)
/// Family-wise false-positive rate of one test.
const ALPHA: f64 = 1e-3;

fn base() -> TrainSystem {
    system(M, (1000.0, -1.0), (3000.0, 1.0), DT)
}

/// All 230 comparisons against `t` (mean velocities to second order), without asserting.
fn compare(m: &Measured, t: &TrainMoments) -> Worst {
    let mut w = Worst::default();
    w.means2(m, t);
    w.cov(m, t, false);
    w.cov(m, t, true);
    w.cross(m, t);
    w
}

/// Run `sys`, print, and hold it against `t` at the Bonferroni threshold.
fn check_all(sys: &TrainSystem, t: &TrainMoments, n: u64, what: &str) -> Measured {
    let m = measure(sys, seed(), BURN, n, EVERY);
    assert_eq!(
        (m.empty, m.negative),
        (0, 0),
        "{what}: empty samples / negative events"
    );
    print_row(&m, t, 2, what);
    print_row(&m, t, 7, what);
    println!("{what}: <dn_i^2> per train (i, measured, err, theory, z)");
    for i in 0..M {
        let (v, e) = m.cov(i, i);
        println!(
            "  {i:3} {v:12.5e} {e:10.2e} {:12.5e} {:6.2}",
            t.cov_n[(i, i)],
            (v - t.cov_n[(i, i)]) / e
        );
    }
    let mut lead = Worst::default();
    lead.means(&m, t);
    println!(
        "{what}: means with the leading-order <v> = pbar/nbar (not asserted): max |z| = {:.2} at {}",
        lead.z, lead.at
    );
    let w = compare(&m, t);
    let z = bonferroni_threshold(ALPHA, w.count, (BATCHES - 1) as f64);
    println!(
        "{what}: seed {} samples {n}: max |z| = {:.2} over {} entries (threshold {z:.2})",
        seed(),
        w.z,
        w.count
    );
    w.check_at(what, z);
    m
}

#[test]
fn bonferroni_threshold_from_student_t() {
    // Closed forms: t_1 is Cauchy, P(|T_1| > 1) = 1/2; t_2: P(|T_2| > t) = 1 - t/sqrt(2 + t^2).
    assert!((student_t_tail(1.0, 1.0) - 0.5).abs() < 1e-12);
    for t in [0.5, 2.0, 7.0] {
        let want = 1.0 - t / (2.0f64 + t * t).sqrt();
        assert!((student_t_tail(t, 2.0) - want).abs() < 1e-12 * want.max(1e-3));
    }
    // Large nu: the normal tail, P(|Z| > 1.959963985) = 0.05.
    assert!((student_t_tail(1.959_963_985, 1e7) - 0.05).abs() < 1e-6);
    let z = bonferroni_threshold(ALPHA, 130, 49.0);
    println!("Bonferroni threshold, alpha = {ALPHA}, 130 entries, t_49: {z:.3}");
    assert!((student_t_tail(z, 49.0) - ALPHA / 130.0).abs() < 1e-12);
}

#[test]
fn stochastic_hybrid_matches_its_exact_theory() {
    let sys = hybrid(base(), 0..I, ContinuumKind::Stochastic);
    let t = theory(&sys).unwrap();
    assert_eq!(t.kind, TrainTheoryKind::DiscreteHybrid);
    println!("stochastic hybrid: Lyapunov residual {:.2e}", t.residual);
    assert!(t.residual < 1e-10);
    let m = check_all(&sys, &t, samples(120_000), "stochastic hybrid");
    let b = m.run.balance();
    assert!(b.interface_to_continuum > 0.0 && b.interface_to_particles > 0.0);
    // For comparison (not asserted): the continuous-time particle theory (a).
    let a = linear_noise(&sys).unwrap();
    let w = compare(&m, &a);
    println!(
        "stochastic hybrid vs (a), for comparison: max |z| = {:.2} at {}",
        w.z, w.at
    );
}

#[test]
fn stochastic_hybrid_with_reflux_matches_its_exact_theory() {
    let mut sys = hybrid(base(), 0..I, ContinuumKind::Stochastic);
    sys.layout.coupling = Coupling::Reflux;
    sys.layout.substeps = 2;
    // Particle step dt/2: the continuum step 2 (dt/2) is the article's dt.
    sys.dt = DT / 2.0;
    let t = theory(&sys).unwrap();
    assert_eq!(t.kind, TrainTheoryKind::DiscreteHybrid);
    println!(
        "stochastic reflux hybrid: Lyapunov residual {:.2e}",
        t.residual
    );
    assert!(t.residual < 1e-10);
    // Steps count continuum steps of dt: 20 per tau.
    check_all(
        &sys,
        &t,
        samples(120_000),
        "stochastic reflux hybrid (K = 2)",
    );
}

#[test]
fn stochastic_hybrid_with_implicit_reflux_matches_its_exact_theory() {
    let mut sys = hybrid(base(), 0..I, ContinuumKind::Stochastic);
    sys.layout.coupling = Coupling::ImplicitReflux;
    sys.layout.substeps = 2;
    sys.dt = DT / 2.0;
    let t = theory(&sys).unwrap();
    assert_eq!(t.kind, TrainTheoryKind::DiscreteHybrid);
    println!(
        "stochastic implicit-reflux hybrid: Lyapunov residual {:.2e}",
        t.residual
    );
    assert!(t.residual < 1e-10);
    check_all(
        &sys,
        &t,
        samples(120_000),
        "stochastic implicit-reflux hybrid (K = 2)",
    );
}

#[test]
fn deterministic_hybrid_matches_its_exact_theory() {
    let sys = hybrid(base(), 0..I, ContinuumKind::Deterministic);
    let t = theory(&sys).unwrap();
    assert_eq!(t.kind, TrainTheoryKind::DiscreteHybrid);
    println!("deterministic hybrid: Lyapunov residual {:.2e}", t.residual);
    assert!(t.residual < 1e-10);
    let m = check_all(&sys, &t, samples(120_000), "deterministic hybrid");
    let full = linear_noise(&sys).unwrap();
    let half = half_noise(&sys).unwrap();
    let (a_m, a_t, a_half, a_full) = (
        velocity_amplitude(&m),
        theory_amplitude(&t),
        theory_amplitude(&half),
        theory_amplitude(&full),
    );
    println!(
        "velocity-correlation amplitude sum_ij <dv_i dv_j>: deterministic hybrid {a_m:.4e}, \
         its exact theory {a_t:.4e}, half-noise stand-in {a_half:.4e}, full theory {a_full:.4e}; \
         ratio hybrid/full = {:.4}, exact/full = {:.4}, half-noise/full = {:.4}",
        a_m / a_full,
        a_t / a_full,
        a_half / a_full
    );
    let w = compare(&m, &half);
    println!(
        "deterministic hybrid vs the half-noise stand-in, for comparison: max |z| = {:.2} at {}",
        w.z, w.at
    );
    // The reduction is real and resolved: every continuum-side velocity variance is well
    // below the full theory.
    let zmax = bonferroni_threshold(ALPHA, M - I, (BATCHES - 1) as f64);
    for i in I..M {
        let (v, e) = m.cov(M + i, M + i);
        assert!(
            full.cov_v[(i, i)] - v > zmax * e,
            "train {i}: <dv^2> {v} +- {e} not below the full theory {}",
            full.cov_v[(i, i)]
        );
    }
    // The measured amplitude (the article's "roughly one half") against the exact theory,
    // with its own batch-means error (the half-noise stand-in is printed; its amplitude is
    // within 0.2 % of the exact one, not resolved).
    let amp = |b: &ar_core::stats::Moments| {
        (0..M)
            .flat_map(|i| (0..M).map(move |j| (i, j)))
            .map(|(i, j)| b.cov(M + i, M + j))
            .sum::<f64>()
    };
    let err = m.stats.batch_error(amp);
    let z1 = bonferroni_threshold(ALPHA, 1, (BATCHES - 1) as f64);
    println!(
        "amplitude: measured {a_m:.4e} +- {err:.2e}, exact {a_t:.4e} (z = {:.2}), half-noise {a_half:.4e} (z = {:.2})",
        (a_m - a_t) / err,
        (a_m - a_half) / err
    );
    assert!(
        (a_m - a_t).abs() <= z1 * err,
        "amplitude {a_m} +- {err} vs exact {a_t}"
    );
}
