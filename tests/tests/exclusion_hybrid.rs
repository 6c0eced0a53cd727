//! The symmetric exclusion hybrid (ASEP sites coupled particles-first to the fluctuating
//! exclusion PDE through Bernoulli ghost cells, `ar_coupling::exclusion`) against its exact
//! stationary moments (`ar_theory::exclusion::symmetric_hybrid`, the closed raw-moment
//! equation of one hybrid step), run through the driver as the CLI runs it.
//!
//! Two layouts of 6 cells of `S = 16` sites, `p = q = 1/2`, reservoirs `0.4 | 0.6`,
//! `dt = 8` (`lambda = 1/64`): the particle block in the middle (cells 3..4, two
//! interfaces) and at the left end (cells 1..2, one interface). Every mean, variance and
//! nearest-neighbour covariance of the cell occupations (17 comparisons per layout) is
//! held to the theory at family-wise false-positive rate `ALPHA = 1e-3` per layout,
//! Bonferroni over the comparisons, Student-t with 49 degrees of freedom, batch-means errors
//! over 50 batches of 4000 steps (32000 time units, about 17 relaxation times
//! `L^2 / (pi^2 D)` of the 96 sites).
//!
//! Run once over seeds (`AR_VALIDATION_SEED_OFFSET = 0..5`), worst |z| per seed against the
//! threshold 4.40: middle block 2.06, 2.86, 1.52, 2.06, 3.72; left block 2.64, 2.52, 2.35,
//! 1.74, 1.51. The deterministic hybrid's theory was rejected at max |z| 51 to 68.
//!
//! The must-fail check holds the middle run against the exact theory of the same hybrid
//! with a *deterministic* continuum, whose continuum cells fluctuate only by what the
//! particles send: it must be rejected.

use ar_core::system::{
    ContinuumKind, Coupling, ExclusionSystem, Layout, ParticleKind, Scheme, System,
};
use ar_core::Fill;
use ar_validation::*;

const BATCHES: u64 = 50;

fn system(block: std::ops::Range<usize>, continuum: ContinuumKind) -> ExclusionSystem {
    ExclusionSystem {
        cells: 6,
        sites_per_cell: 16,
        right_rate: 0.5,
        left_rate: 0.5,
        left_density: 0.4,
        right_density: 0.6,
        dt: 8.0,
        layout: Layout {
            particle: ParticleKind::Exclusion,
            continuum,
            scheme: Scheme::Explicit,
            particle_cells: block,
            noisy_faces: None,
            handshake: Fill::Poisson,
            reservoir: Fill::Poisson,
            coupling: Coupling::ParticlesFirst,
            substeps: 1,
        },
        periodic: false,
        initial_density: None,
        start: Default::default(),
    }
}

fn measure(sys: &ExclusionSystem, seed: u64) -> ar_core::stats::CovarianceStats {
    let sys = System::Exclusion(sys.clone());
    let plan = plan(seed)
        .with_burn_in(2000)
        .with_steps(BATCHES * 4000)
        .with_batches(BATCHES);
    ar_driver::Driver::new(plan)
        .expect("valid plan")
        .run(|seed, replica| ar_coupling::SystemRun::new(&sys, seed, replica))
        .and_then(|o| o.into_finished())
        .expect("valid system")
        .result
        .density
}

fn theory(sys: &ExclusionSystem) -> (Vec<f64>, Vec<f64>) {
    let th = ar_theory::exclusion::symmetric_hybrid(sys).expect("theory");
    assert!(th.residual < 1e-10, "residual {}", th.residual);
    (th.mean, th.cov.expect("a covariance"))
}

#[test]
fn middle_block_agrees_with_exact_theory_and_rejects_the_deterministic_one() {
    let sys = system(2..4, ContinuumKind::Stochastic);
    let stats = measure(&sys, seed(811));
    let (mean, cov) = theory(&sys);
    let checks = moment_checks(&stats, &mean, &cov, true);
    assert_eq!(checks.len(), 17);
    assert_agrees(
        "exclusion hybrid, particle cells 3..4",
        &checks,
        BATCHES as usize,
    );
    // Must fail: the deterministic hybrid's exact moments.
    let (wm, wc) = theory(&system(2..4, ContinuumKind::Deterministic));
    let wrong = moment_checks(&stats, &wm, &wc, true);
    let (worst, thr) = report("against the deterministic hybrid", &wrong, BATCHES as usize);
    assert!(
        worst > 2.0 * thr,
        "the deterministic hybrid's theory was not rejected: max |z| = {worst:.2} vs {thr:.2}"
    );
}

#[test]
fn left_block_agrees_with_exact_theory() {
    let sys = system(0..2, ContinuumKind::Stochastic);
    let stats = measure(&sys, seed(812));
    let (mean, cov) = theory(&sys);
    let checks = moment_checks(&stats, &mean, &cov, true);
    assert_agrees(
        "exclusion hybrid, particle cells 1..2",
        &checks,
        BATCHES as usize,
    );
}
