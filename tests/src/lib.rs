//! Shared helpers for the statistical validation tests (run them with `--release`).
//!
//! Every comparison with theory uses the batch-means standard error of the measured
//! statistic and a threshold derived from a stated family-wise false-positive rate:
//! Bonferroni over the comparisons of one test, and Student's t with `batches - 1` degrees
//! of freedom because the error itself is estimated from the batches.
#![deny(missing_docs)]

use ar_core::stats::CovarianceStats;

/// Standard normal quantile (Acklam's rational approximation, relative error < 1.2e-9).
pub fn normal_quantile(p: f64) -> f64 {
    assert!(p > 0.0 && p < 1.0, "probability {p}");
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    let plow = 0.02425;
    if p < plow {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - plow {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -normal_quantile(1.0 - p)
    }
}

/// Student-t quantile by the Cornish–Fisher expansion in `1/dof` (accurate to a few 1e-3
/// for `dof >= 20` in the tails used here).
pub fn t_quantile(p: f64, dof: f64) -> f64 {
    let z = normal_quantile(p);
    let (z3, z5, z7) = (z.powi(3), z.powi(5), z.powi(7));
    z + (z3 + z) / (4.0 * dof)
        + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * dof * dof)
        + (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / (384.0 * dof.powi(3))
}

/// Two-sided threshold on `|measured - theory| / err` for `comparisons` tests at family-wise
/// false-positive rate `alpha` with errors from `batches` batches.
pub fn threshold(alpha: f64, comparisons: usize, batches: usize) -> f64 {
    t_quantile(
        1.0 - alpha / (2.0 * comparisons as f64),
        (batches - 1) as f64,
    )
}

/// The family-wise false-positive rate used by every validation test.
pub const ALPHA: f64 = 1e-3;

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
