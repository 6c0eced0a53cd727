//! Sizes checked before anything is allocated: an upper estimate of the memory a run (or a
//! theory) needs, held against the memory the machine has, and bounds on the counts the
//! particle methods store in integers. Each refusal is one line naming the key that drives
//! the estimate.
//!
//! The estimate of a run is `replicas x (statistics + state) + theory`: the driver keeps
//! every replica's statistics and final state until it merges them, and the theory is
//! solved while they are held. The statistics are [`ar_driver::Plan::statistics_bytes`]; the
//! state is a few vectors per cell plus, for Gaussian walkers, a position per expected
//! walker (twice, for the step's scratch); the theory is [`ar_theory::theory_cost`]: the
//! dense `n x n` matrices its solver path holds at once (9 for the symmetric path, 13 for
//! the general one), or the answer's `4 M^2` doubles and `3 M^2` per lag if more.
//!
//! The memory available is `MemAvailable` of `/proc/meminfo`, or the bytes in the
//! environment variable `ARSIM_MEMORY_LIMIT` when set (a batch job's allocation, or a test).

use crate::config::{ConfigError, System};
use ar_core::system::ParticleKind;
use ar_driver::Plan;

/// The largest walkers per cell or passengers per train: counts are `u64` and the
/// binomial and Poisson draws are exact in `f64` up to `2^53`; `1e15` leaves a margin.
pub const MAX_COUNT: f64 = 1e15;

/// Bytes per double.
const F64: f64 = 8.0;

/// The memory estimate of a run, in bytes, by part.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Statistics of one replica.
    pub statistics: f64,
    /// Simulation state of one replica.
    pub state: f64,
    /// The exact theory computed with the results.
    pub theory: f64,
    /// Replicas.
    pub replicas: f64,
}

impl Estimate {
    /// Everything at once.
    pub fn total(&self) -> f64 {
        self.replicas * (self.statistics + self.state) + self.theory
    }
}

/// The estimate for running `plan` on `sys` (theory included).
pub fn estimate(sys: &System, plan: &Plan) -> Estimate {
    let m = sys.cells();
    let observables = if plan.velocities { 2 * m } else { m };
    Estimate {
        statistics: plan.statistics_bytes(observables),
        state: state_bytes(sys),
        theory: theory_bytes(sys, plan.lags.len()),
        replicas: plan.replica_count() as f64,
    }
}

/// One replica's state: ten vectors per cell (densities, scratch, factors, histograms),
/// and for Gaussian walkers two positions per expected walker.
fn state_bytes(sys: &System) -> f64 {
    let m = sys.cells() as f64;
    let base = 10.0 * F64 * m;
    match sys {
        System::Diffusion(d) if d.layout.particle == ParticleKind::GaussianWalkers => {
            let cells = d.layout.particle_cells.len() as f64;
            base + 2.0 * F64 * max_density(d) * d.grid.dx() * cells * 1.2
        }
        // A byte per site and a few per-site event tables.
        System::Exclusion(e) => base + 4.0 * F64 * (e.cells * e.sites_per_cell) as f64,
        _ => base,
    }
}

fn max_density(d: &ar_core::system::DiffusionSystem) -> f64 {
    d.left_density
        .max(d.right_density)
        .max(d.initial_density.unwrap_or(0.0))
}

/// The theory's peak bytes with `lags` lags ([`ar_theory::theory_cost`]).
pub fn theory_bytes(sys: &System, lags: usize) -> f64 {
    ar_theory::theory_cost(sys, lags).bytes
}

/// The memory this process may use: `ARSIM_MEMORY_LIMIT` bytes if set, else
/// `MemAvailable`, else (no `/proc/meminfo`) 8 GiB.
///
/// # Errors
/// An `ARSIM_MEMORY_LIMIT` that is not a positive number of bytes.
pub fn available() -> Result<f64, ConfigError> {
    if let Ok(v) = std::env::var("ARSIM_MEMORY_LIMIT") {
        return match v.trim().parse::<f64>() {
            Ok(b) if b.is_finite() && b > 0.0 => Ok(b),
            _ => Err(ConfigError(format!(
                "ARSIM_MEMORY_LIMIT = {v} must be a positive number of bytes"
            ))),
        };
    }
    let kb = std::fs::read_to_string("/proc/meminfo").ok().and_then(|t| {
        t.lines()
            .find_map(|l| l.strip_prefix("MemAvailable:"))
            .and_then(|r| r.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
    });
    Ok(kb.map_or(8.0 * 1024.0 * 1024.0 * 1024.0, |k| k * 1024.0))
}

/// Bytes in the largest unit that keeps the number at least 1 (up to GB).
fn gb(b: f64) -> String {
    match b {
        b if b >= 1e13 => format!("{:.2e} GB", b / 1e9),
        b if b >= 1e9 => format!("{:.2} GB", b / 1e9),
        b if b >= 1e6 => format!("{:.1} MB", b / 1e6),
        b => format!("{:.1} kB", b / 1e3),
    }
}

/// Refuse counts the particle methods cannot hold exactly: walkers per cell (lattice and
/// Gaussian walkers, from the largest density), passengers per platform.
///
/// # Errors
/// One line naming the density or passenger key and [`MAX_COUNT`].
pub fn check_counts(sys: &System) -> Result<(), ConfigError> {
    match sys {
        System::Diffusion(d) if d.layout.particle != ParticleKind::None => {
            let dx = d.grid.dx();
            for (key, rho) in [
                ("physics.left_density", d.left_density),
                ("physics.right_density", d.right_density),
                ("physics.initial_density", d.initial_density.unwrap_or(0.0)),
            ] {
                if rho * dx > MAX_COUNT {
                    return Err(ConfigError(format!(
                        "{key} = {rho:e} gives {:.3e} walkers per cell, more than the {MAX_COUNT:e} a cell can count exactly",
                        rho * dx
                    )));
                }
            }
            Ok(())
        }
        System::Train(t) => {
            for (key, n) in [
                ("physics.left_passengers", t.left.passengers),
                ("physics.right_passengers", t.right.passengers),
            ] {
                if n > MAX_COUNT {
                    return Err(ConfigError(format!(
                        "{key} = {n:e} is more than the {MAX_COUNT:e} passengers a train can count exactly"
                    )));
                }
            }
            Ok(())
        }
        System::Diffusion(_) | System::Exclusion(_) => Ok(()),
    }
}

/// Refuse a run whose estimate exceeds the memory available, naming what drives it:
/// `run.replicas` if one replica fits, else the larger of the statistics (`measure.lags`
/// when the lags dominate them, else `grid.cells`) and the state (the walkers' density).
///
/// # Errors
/// One line with the estimate, the available memory and the key.
pub fn check_run(sys: &System, plan: &Plan) -> Result<(), ConfigError> {
    check_counts(sys)?;
    let e = estimate(sys, plan);
    let have = available()?;
    if e.total() <= have {
        return Ok(());
    }
    let one = e.statistics + e.state + e.theory;
    let key = if one <= have {
        format!("run.replicas = {}", e.replicas)
    } else if e.state > e.statistics && e.state > e.theory {
        "the walker density (physics.left_density, right_density, initial_density)".to_string()
    } else if !plan.lags.is_empty() && lag_share(sys, plan) > 0.5 {
        format!("measure.lags ({} lags)", plan.lags.len())
    } else {
        format!("grid.cells = {}", sys.cells())
    };
    Err(ConfigError(format!(
        "{key}: the run needs an estimated {} (per replica {} of statistics and {} of state, {} replicas, theory {}), more than the {} available (set ARSIM_MEMORY_LIMIT to change the limit)",
        gb(e.total()),
        gb(e.statistics),
        gb(e.state),
        e.replicas,
        gb(e.theory),
        gb(have)
    )))
}

/// The share of the lags in one replica's statistics.
fn lag_share(sys: &System, plan: &Plan) -> f64 {
    let m = sys.cells();
    let obs = if plan.velocities { 2 * m } else { m };
    let all = plan.statistics_bytes(obs);
    let none = Plan {
        lags: Vec::new(),
        ..plan.clone()
    }
    .statistics_bytes(obs);
    (all - none) / all
}

/// Refuse a theory (`arsim theory`, or a run's theory) whose estimate
/// ([`ar_theory::theory_cost`]) exceeds the memory available.
///
/// # Errors
/// One line naming `grid.cells` (or `measure.lags`, when the theory fits without them)
/// with the estimate, the dense matrices it holds and the limit.
pub fn check_theory(sys: &System, lags: usize) -> Result<(), ConfigError> {
    check_counts(sys)?;
    let cost = ar_theory::theory_cost(sys, lags);
    let have = available()?;
    if cost.bytes <= have {
        return Ok(());
    }
    let key = if theory_bytes(sys, 0) <= have {
        format!("measure.lags ({lags} lags)")
    } else {
        format!("grid.cells = {}", sys.cells())
    };
    Err(ConfigError(format!(
        "{key}: the theory needs an estimated {} ({} dense {n} x {n} matrices at once), more than the {} available (set ARSIM_MEMORY_LIMIT to change the limit)",
        gb(cost.bytes),
        cost.matrices,
        gb(have),
        n = cost.states,
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The theory estimate of limits is the library's, and grows as `M^2`.
    #[test]
    fn theory_estimate_is_the_library_cost() {
        let sys = |m: usize| {
            crate::config::parse(&format!(
                "[grid]\ncells = {m}\nlength = 1.0\n[physics]\nmodel = \"diffusion\"\ndiffusion = 1.0\nleft_density = 1000.0\nright_density = 1000.0\n[method]\nparticle = \"lattice-walkers\"\ncontinuum = \"stochastic\"\nscheme = \"explicit\"\ninterface = {}\n[time]\ndt_fraction = 0.05\nsteps = 1000\n",
                m / 2
            ))
            .unwrap()
            .resolve()
            .unwrap()
        };
        let (a, b) = (theory_bytes(&sys(1000), 0), theory_bytes(&sys(2000), 0));
        assert_eq!(a, ar_theory::theory_cost(&sys(1000), 0).bytes);
        let base = ar_theory::cost::BASE;
        assert!(((b - base) / (a - base) - 4.0).abs() < 1e-9, "{a} {b}");
    }

    #[test]
    fn statistics_grow_with_cells_squared_and_lags() {
        let p = Plan::default().with_steps(1000);
        let a = p.statistics_bytes(100);
        let b = p.statistics_bytes(200);
        assert!(b > 3.5 * a && b < 4.5 * a, "{a} {b}");
        let l = p.clone().with_lags(vec![1, 2]).statistics_bytes(100);
        // Each lag holds a statistic on 2d: four times the equal-time one.
        assert!(l > 8.0 * a && l < 10.0 * a, "{a} {l}");
    }
}
