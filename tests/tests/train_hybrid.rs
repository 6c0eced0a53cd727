//! Train-model hybrids (SPEC §5; the article's figures 6 and 7 at a smaller size):
//! particle trains `0..5`, continuum trains `5..10`, `tau = 1`, platforms `(200, -1)` and
//! `(600, +1)` (both gradients), Poisson handshakes, sampled once per `tau`.
//!
//! - The stochastic hybrid (particles-first, and reflux with `K = 2`) is held against the
//!   linear-noise theory of the particle system. Its explicit continuum differs from
//!   continuous time by `O(lambda)`, `lambda = dt_c/(2 tau)` (passenger variances
//!   `~(1 + lambda)`): the continuum step `dt_c = 0.0125` keeps that at 0.6 %, under the
//!   ~1.2 % batch-means errors here (with `dt_c = 0.025` the 1.25 % excess was resolved at
//!   ~5 sigma near the platform: the reflux run uses particle steps of `dt_c / 2`).
//! - The deterministic hybrid is held against its linear stand-in: the half-stochastic
//!   explicit continuum with noise on faces `0..=5` (the particle block's faces), in
//!   discrete time. The ratio of its velocity-correlation amplitude `sum_ij <dv_i dv_j>`
//!   to the full theory's is printed (the article: roughly one half).
//!
//! Linear-noise and linearised-noise theories carry `O(1/nbar)` corrections (`nbar` 236 to
//! 564 here): ~1 %, at or below one standard error. Thresholds: 5 sigma with batch-means
//! errors, Bonferroni over the entries (see `train_support.rs`). Seed from `TRAIN_SEED`.

#[path = "train_support.rs"]
mod support;

use ar_core::system::{ContinuumKind, Coupling};
use ar_coupling::Simulation;
use ar_theory::train::{
    discrete_continuum, half_noise_faces, linear_noise, theory, TrainTheoryKind,
};
use support::*;

fn seed() -> u64 {
    std::env::var("TRAIN_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1)
}

const M: usize = 10;
const I: usize = 5;
const DT: f64 = 0.0125;
const EVERY: u64 = 80; // one sample per tau
const BURN: u64 = 16_000; // 200 tau

fn base() -> ar_core::system::TrainSystem {
    system(M, (200.0, -1.0), (600.0, 1.0), DT)
}

fn check_all(
    sys: &ar_core::system::TrainSystem,
    t: &ar_theory::train::TrainMoments,
    samples: u64,
    every: u64,
    what: &str,
) -> Measured {
    // Burn-in of 200 tau whatever the continuum step.
    let m = measure(sys, seed(), BURN * every / EVERY, samples, every);
    assert_eq!(
        (m.empty, m.negative),
        (0, 0),
        "{what}: empty samples / negative events"
    );
    print_row(&m, t, 2, what);
    check_means(&m, t, what);
    check_cov(&m, t, false, what);
    check_cov(&m, t, true, what);
    m
}

#[test]
fn stochastic_hybrid_matches_the_particle_theory() {
    let sys = hybrid(base(), 0..I, ContinuumKind::Stochastic);
    let t = theory(&sys).unwrap();
    assert_eq!(t.kind, TrainTheoryKind::LinearNoise);
    let m = check_all(&sys, &t, 200_000, EVERY, "stochastic hybrid");
    let b = m.run.balance();
    assert!(b.interface_to_continuum > 0.0 && b.interface_to_particles > 0.0);
}

#[test]
fn stochastic_hybrid_with_reflux_matches_the_particle_theory() {
    let mut sys = hybrid(base(), 0..I, ContinuumKind::Stochastic);
    sys.layout.coupling = Coupling::Reflux;
    sys.layout.substeps = 2;
    // Particle step dt/2, so that the continuum step 2 (dt/2) keeps lambda_c = 0.00625.
    sys.dt = DT / 2.0;
    let t = linear_noise(&sys).unwrap();
    // Steps count continuum steps of dt: 80 per tau.
    check_all(&sys, &t, 120_000, EVERY, "stochastic reflux hybrid (K = 2)");
}

#[test]
fn deterministic_hybrid_matches_its_half_noise_stand_in() {
    let sys = hybrid(base(), 0..I, ContinuumKind::Deterministic);
    let faces = half_noise_faces(&sys);
    assert_eq!(faces.iter().filter(|&&f| f).count(), I + 1);
    let t = theory(&sys).unwrap();
    assert_eq!(t.kind, TrainTheoryKind::DiscreteContinuum);
    let same = discrete_continuum(&sys, &faces).unwrap();
    assert!(
        (theory_amplitude(&t) - theory_amplitude(&same)).abs() < 1e-12 * theory_amplitude(&t).abs()
    );
    let m = check_all(&sys, &t, 200_000, EVERY, "deterministic hybrid");
    let full = linear_noise(&sys).unwrap();
    let (a_m, a_half, a_full) = (
        velocity_amplitude(&m),
        theory_amplitude(&t),
        theory_amplitude(&full),
    );
    println!(
        "velocity-correlation amplitude sum_ij <dv_i dv_j>: deterministic hybrid {a_m:.4e}, \
         half-noise theory {a_half:.4e}, full theory {a_full:.4e}; ratio hybrid/full = {:.3}, \
         half-noise/full = {:.3}",
        a_m / a_full,
        a_half / a_full
    );
    // The reduction is real and resolved: the deterministic hybrid is well below the full
    // theory on the continuum side's variances.
    let mut below = 0;
    for i in I..M {
        let (v, e) = m.cov(M + i, M + i);
        if full.cov_v[(i, i)] - v > Z * e {
            below += 1;
        }
    }
    assert_eq!(
        below,
        M - I,
        "every continuum-side velocity variance is below the full theory"
    );
}
