//! Measured dynamic structure factor (averaged periodograms of the density sine modes)
//! against the exact expectation `sum_{|s|<L} (1 - |s|/L) phi^T A^s C phi cos(omega s)`
//! (release mode): the stochastic and deterministic lattice-walker hybrids.
//!
//! Threshold: family-wise false-positive rate `ALPHA = 1e-3`, Bonferroni over modes x
//! frequencies, errors from the spread over segments (hundreds, so Student-t is taken with
//! segments - 1 degrees of freedom). Segments are 8192 steps, over four relaxation times of
//! the slowest mode, so neighbouring segments are nearly independent.

use ar_core::system::{ContinuumKind as C, ParticleKind as P, Scheme};
use ar_driver::SpectrumLayout;
use ar_validation::*;

const MODES: [usize; 3] = [1, 3, 10];
const FREQS: [usize; 6] = [1, 4, 16, 64, 512, 4096];
const SEG: usize = 8192;

fn check(name: &str, continuum: C, seed: u64, steps: u64) {
    let sys = diffusion_system(P::LatticeWalkers, continuum, Scheme::Explicit, 0..10);
    let th = ar_theory::diffusion::diffusion(&sys).unwrap();
    // Every measured step enters the periodograms; the equal-time samples are not used.
    let p = plan(ar_validation::seed(seed))
        .with_burn_in(20_000)
        .with_steps(steps)
        .with_sample_every(1000)
        .with_spectrum(Some(SpectrumLayout {
            modes: MODES.to_vec(),
            frequencies: FREQS.to_vec(),
            segment: SEG,
        }));
    let sp = run(&sys, p).spectrum.expect("spectrum asked for");
    let mut checks = Vec::new();
    for (km, &k) in MODES.iter().enumerate() {
        for (fm, &m) in FREQS.iter().enumerate() {
            let e = sp.value(km, fm);
            let t = th.expected_periodogram(k, m, SEG).unwrap();
            checks.push(Check {
                label: format!("S(k={k}, m={m})"),
                value: e.value,
                err: e.err,
                theory: t,
            });
        }
    }
    assert_agrees(name, &checks, sp.segments() as usize);
}

#[test]
fn stochastic_hybrid_spectrum() {
    check(
        "S(k, omega), stochastic lattice hybrid",
        C::Stochastic,
        401,
        4_000_000,
    );
}

#[test]
fn deterministic_hybrid_spectrum() {
    check(
        "S(k, omega), deterministic lattice hybrid",
        C::Deterministic,
        402,
        4_000_000,
    );
}
