//! Shared helpers for the statistical validation tests (run them with `--release`).
//!
//! Every comparison with theory uses the batch-means standard error of the measured
//! statistic and a threshold derived from a stated family-wise false-positive rate:
//! Bonferroni over the comparisons of one test, and Student's t with `batches - 1` degrees
//! of freedom because the error itself is estimated from the batches.
#![deny(missing_docs)]

use ar_core::stats::CovarianceStats;

pub use ar_core::significance::{normal_quantile, t_quantile, threshold, ALPHA};

/// One comparison of a measured statistic with theory.
#[derive(Debug, Clone)]
pub struct Check {
    /// What is compared, e.g. `var[3]`.
    pub label: String,
    /// Measured value.
    pub value: f64,
    /// Batch-means error.
    pub err: f64,
    /// Theory.
    pub theory: f64,
}

impl Check {
    /// `(value - theory) / err`.
    pub fn z(&self) -> f64 {
        (self.value - self.theory) / self.err
    }
}

/// Checks of every mean and variance of `stats` against `mean` and the diagonal of `cov`
/// (row-major), plus the nearest-neighbour covariances when `neighbours` is set.
pub fn moment_checks(
    stats: &CovarianceStats,
    mean: &[f64],
    cov: &[f64],
    neighbours: bool,
) -> Vec<Check> {
    let m = stats.dim();
    let t = stats.total();
    let mut out = Vec::new();
    for i in 0..m {
        out.push(Check {
            label: format!("mean[{}]", i + 1),
            value: t.mean()[i],
            err: stats.batch_error(|b| b.mean()[i]),
            theory: mean[i],
        });
        out.push(Check {
            label: format!("var[{}]", i + 1),
            value: t.cov(i, i),
            err: stats.batch_error(|b| b.cov(i, i)),
            theory: cov[i * m + i],
        });
        if neighbours && i + 1 < m {
            out.push(Check {
                label: format!("cov[{},{}]", i + 1, i + 2),
                value: t.cov(i, i + 1),
                err: stats.batch_error(|b| b.cov(i, i + 1)),
                theory: cov[i * m + i + 1],
            });
        }
    }
    out
}

/// Checks of every mean of `stats` against `mean` and of every entry of the upper triangle
/// of the equal-time covariance (diagonal included: `M (M + 1) / 2` entries, the pairs
/// across an interface among them) against `cov` (row-major), each with its own
/// batch-means error: `M + M (M + 1) / 2` comparisons.
pub fn covariance_checks(stats: &CovarianceStats, mean: &[f64], cov: &[f64]) -> Vec<Check> {
    let m = stats.dim();
    assert_eq!(mean.len(), m, "one mean per cell");
    assert_eq!(cov.len(), m * m, "an M x M covariance");
    let t = stats.total();
    let mut out = Vec::with_capacity(m + m * (m + 1) / 2);
    for (i, &theory) in mean.iter().enumerate() {
        out.push(Check {
            label: format!("mean[{}]", i + 1),
            value: t.mean()[i],
            err: stats.batch_error(|b| b.mean()[i]),
            theory,
        });
    }
    for i in 0..m {
        for j in i..m {
            out.push(Check {
                label: format!("cov[{},{}]", i + 1, j + 1),
                value: t.cov(i, j),
                err: stats.batch_error(|b| b.cov(i, j)),
                theory: cov[i * m + j],
            });
        }
    }
    out
}

/// Print every check and return the largest |z| together with the threshold for them.
pub fn report(name: &str, checks: &[Check], batches: usize) -> (f64, f64) {
    let thr = threshold(ALPHA, checks.len(), batches);
    let mut worst: f64 = 0.0;
    for c in checks {
        worst = worst.max(c.z().abs());
    }
    eprintln!("{name}: {} comparisons, {batches} batches, max |z| = {worst:.2}, threshold {thr:.2} (family-wise alpha {ALPHA})", checks.len());
    for c in checks.iter().filter(|c| c.z().abs() > 0.75 * thr) {
        eprintln!(
            "  {}: {:.6} +- {:.6} vs theory {:.6} (z = {:.2})",
            c.label,
            c.value,
            c.err,
            c.theory,
            c.z()
        );
    }
    (worst, thr)
}

/// Assert that all checks pass at the family-wise rate [`ALPHA`].
///
/// # Panics
/// If any |z| exceeds the threshold.
#[track_caller]
pub fn assert_agrees(name: &str, checks: &[Check], batches: usize) {
    let (worst, thr) = report(name, checks, batches);
    assert!(
        worst <= thr,
        "{name}: max |z| = {worst:.2} exceeds {thr:.2}"
    );
}

/// Run replica 0 of `sys` with master seed `seed` through the driver: `burn_in` steps,
/// then `steps` steps sampling every `sample_every`, and return the statistics of the cell
/// densities cut into `batches` batches.
///
/// # Panics
/// If the system or the plan is invalid.
pub fn measure(
    sys: &ar_core::system::DiffusionSystem,
    seed: u64,
    burn_in: u64,
    steps: u64,
    sample_every: u64,
    batches: u64,
) -> CovarianceStats {
    run(
        sys,
        plan(seed)
            .with_burn_in(burn_in)
            .with_steps(steps)
            .with_sample_every(sample_every)
            .with_batches(batches),
    )
    .density
}

/// A one-replica, one-thread plan of master seed `seed` (set the rest with its `with_*`
/// methods).
pub fn plan(seed: u64) -> ar_driver::Plan {
    ar_driver::Plan::default()
        .with_seed(seed)
        .with_replicas(0..1)
        .with_threads(1)
}

/// Run `plan` on `sys` through the driver and return the built-in statistics.
///
/// # Panics
/// If the system or the plan is invalid.
pub fn run(sys: &ar_core::system::DiffusionSystem, plan: ar_driver::Plan) -> ar_driver::RunResult {
    ar_driver::Driver::new(plan)
        .expect("valid plan")
        .run(|seed, replica| ar_coupling::diffusion::DiffusionRun::new(sys, seed, replica))
        .and_then(|o| o.into_finished())
        .expect("valid system")
        .result
}

/// A diffusion system with the article's numbers unless changed: 20 cells on [0, 1],
/// `D = 1`, `rho_L = rho_R = 1000`, `lambda = 0.025`.
pub fn diffusion_system(
    particle: ar_core::system::ParticleKind,
    continuum: ar_core::system::ContinuumKind,
    scheme: ar_core::system::Scheme,
    particle_cells: std::ops::Range<usize>,
) -> ar_core::system::DiffusionSystem {
    use ar_core::system::*;
    let grid = ar_core::Grid::new(20, 1.0).expect("grid");
    DiffusionSystem {
        grid,
        diffusion: 1.0,
        left_density: 1000.0,
        right_density: 1000.0,
        dt: 0.025 * grid.dx() * grid.dx(),
        layout: Layout {
            particle,
            continuum,
            scheme,
            particle_cells,
            noisy_faces: None,
            handshake: ar_core::Fill::Poisson,
            reservoir: ar_core::Fill::Poisson,
            coupling: Coupling::ParticlesFirst,
            substeps: 1,
        },
        boundaries: Default::default(),
        initial_density: None,
        reactions: Default::default(),
    }
}

/// The seed a test uses: `base`, shifted by the environment variable
/// `AR_VALIDATION_SEED_OFFSET` when set, so a sweep over seeds can check that a threshold
/// does not flake (`docs/validation.md` records such sweeps).
pub fn seed(base: u64) -> u64 {
    let off = std::env::var("AR_VALIDATION_SEED_OFFSET")
        .ok()
        .and_then(|s| s.parse::<u64>().ok())
        .unwrap_or(0);
    base.wrapping_add(off.wrapping_mul(1_000_003))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles() {
        assert!((normal_quantile(0.975) - 1.959964).abs() < 1e-5);
        assert!((normal_quantile(1e-6) + 4.753424).abs() < 1e-5);
        // t_{30}, 0.9995: 3.646.
        assert!((t_quantile(0.9995, 30.0) - 3.646).abs() < 0.01);
    }
}
