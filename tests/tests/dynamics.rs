//! Two-time correlations `<d rho_i(t + k) d rho_j(t)>` against exact theory `A^k C`
//! (release mode): pure lattice walkers, the pure fluctuating PDE, and the stochastic and
//! deterministic lattice-walker hybrids, at lags 1, 10 and 100 steps.
//!
//! Threshold: family-wise false-positive rate `ALPHA = 1e-3` per system, Bonferroni over the
//! diagonal and both nearest-neighbour entries of every lag, Student-t with the batch count's
//! degrees of freedom, batch-means errors.

use ar_core::system::{ContinuumKind as C, DiffusionSystem, ParticleKind as P, Scheme};
use ar_core::LagCorrelations;
use ar_validation::*;

const LAGS: [usize; 3] = [1, 10, 100];
const BATCHES: u64 = 64;

fn lagged(sys: &DiffusionSystem, seed: u64, steps: u64) -> LagCorrelations {
    let p = plan(ar_validation::seed(seed))
        .with_burn_in(20_000)
        .with_steps(steps)
        .with_sample_every(4)
        .with_batches(BATCHES)
        .with_lags(LAGS.to_vec());
    run(sys, p).lagged.expect("lags asked for").0
}

fn check(name: &str, sys: DiffusionSystem, seed: u64, steps: u64) {
    let th = ar_theory::diffusion::diffusion(&sys).unwrap();
    let l = lagged(&sys, seed, steps);
    let m = sys.grid.cells;
    let mut checks = Vec::new();
    for (li, &k) in LAGS.iter().enumerate() {
        let a = th.lag(k).unwrap();
        for i in 0..m {
            for j in [i.wrapping_sub(1), i, i + 1] {
                if j >= m {
                    continue;
                }
                let e = l.entry(li, i, j);
                checks.push(Check {
                    label: format!("lag {k} [{},{}]", i + 1, j + 1),
                    value: e.value,
                    err: e.err,
                    theory: a[i * m + j],
                });
            }
        }
    }
    let batches = l.stats(0).batches().len();
    assert_agrees(name, &checks, batches);
    // The measured correlations decay, resolved: the summed diagonal at lag 100 is below
    // the one at lag 1 by more than the threshold times the error of the difference (each
    // batch's difference, so the correlation of the two lags is in the error).
    let (s1, s100) = (l.stats(0), l.stats(2));
    let diag = |b: &ar_core::stats::Moments| (0..m).map(|i| b.cov(i, m + i)).sum::<f64>();
    let d = diag(&s1.total()) - diag(&s100.total());
    let per_batch: Vec<f64> = s1
        .batches()
        .iter()
        .zip(s100.batches())
        .map(|(a, b)| diag(a) - diag(b))
        .collect();
    let nb = per_batch.len() as f64;
    let mean = per_batch.iter().sum::<f64>() / nb;
    let err = (per_batch.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (nb - 1.0) / nb).sqrt();
    let thr = threshold(ALPHA, 1, batches);
    eprintln!("{name}: sum_i [C_ii(1) - C_ii(100)] = {d:.1} +- {err:.1}");
    assert!(
        d > thr * err,
        "{name}: decay from lag 1 to 100 not resolved: {d} +- {err}"
    );
}

#[test]
fn lattice_walkers_two_time() {
    let mut s = diffusion_system(P::LatticeWalkers, C::None, Scheme::Explicit, 0..20);
    s.right_density = 1500.0;
    check("lattice walkers, lags 1/10/100", s, 301, 1_000_000);
}

#[test]
fn stochastic_pde_two_time() {
    let s = diffusion_system(P::None, C::Stochastic, Scheme::Explicit, 0..0);
    check("stochastic PDE, lags 1/10/100", s, 302, 2_000_000);
}

#[test]
fn stochastic_hybrid_two_time() {
    let s = diffusion_system(P::LatticeWalkers, C::Stochastic, Scheme::Explicit, 0..10);
    check(
        "stochastic lattice hybrid, lags 1/10/100",
        s,
        303,
        1_000_000,
    );
}

#[test]
fn deterministic_hybrid_two_time() {
    let s = diffusion_system(P::LatticeWalkers, C::Deterministic, Scheme::Explicit, 0..10);
    check(
        "deterministic lattice hybrid, lags 1/10/100",
        s,
        304,
        1_000_000,
    );
}
