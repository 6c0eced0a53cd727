//! What the exact theory and a cost model say about one design of a hybrid: the
//! adviser's two numbers, for any front end that compares designs.
//!
//! - **Errors** (diffusion): over every cell, `|mean_i / ref_i - 1|` and
//!   `|C_ii / Cref_ii - 1|` with the reference the same system run by its particle method
//!   alone on the whole grid (lattice walkers: product Poisson on the linear profile).
//!   Train model: the passenger numbers against the linear-noise theory of the pure
//!   particle system ([`crate::train::linear_noise`]). A design without an exact theory
//!   (Gaussian walkers in a hybrid) has no assessment: [`AdviceError`].
//! - **Cost** (ns of one core per unit of simulated time): one continuum step (`K`
//!   particle steps) costs `K (particle step + 75 ns) + continuum cells x c_c`, plus one
//!   tridiagonal solve (`4.44 ns` a cell) for `implicit-reflux` with Crank–Nicolson, divided
//!   by `K dt`. Particle step: lattice walkers `c_l(walkers per cell)` a cell (15.3, 44.9,
//!   56.8 ns at 10, 1000, 1e5 walkers, log-interpolated), Gaussian walkers 3.55 ns a walker
//!   (band walkers included), trains 8.2 ns an event (`N / tau` events per unit time).
//!   Continuum `c_c`: explicit stochastic 3.4 ns, Crank–Nicolson stochastic 6.61 ns and
//!   deterministic 4.44 ns, explicit deterministic 1.0 ns (not benched: the stochastic step
//!   less its normal), train continuum 9.35 ns. All from docs/performance.md; the 75 ns per
//!   particle step (handshake fill, crossings, books) makes the model match the
//!   `hybrid_step_m20` benches (341 ns explicit particles-first, 1.50 us CN reflux `K = 4`)
//!   within 15 %.

use crate::TheoryError;
use ar_core::system::{ContinuumKind, Coupling, ParticleKind, Scheme, System};

/// Why a design has no assessment.
#[derive(Debug, Clone, thiserror::Error)]
pub enum AdviceError {
    /// The design or its pure-particle reference has no exact theory.
    #[error(transparent)]
    Theory(#[from] TheoryError),
    /// A pure continuum: there is no particle method to refer to.
    #[error("no particle method: no pure-particle reference")]
    NoParticleMethod,
    /// The exclusion model's hybrids are not assessed.
    #[error(
        "the exclusion model is not assessed (no pure-particle reference theory for its hybrids)"
    )]
    Exclusion,
}

/// What the exact theory and the cost model say about one candidate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Assessment {
    /// Largest `|mean / mean_ref - 1|` over the cells.
    pub mean_error: f64,
    /// Largest `|var / var_ref - 1|` over the cells.
    pub var_error: f64,
    /// The cell (1-based) of the largest variance error.
    pub worst_cell: usize,
    /// Cost in ns of one core per unit of simulated time.
    pub cost: f64,
}

/// The candidate's errors against the pure-particle law and its cost.
///
/// # Errors
/// [`AdviceError`] if either theory does not exist.
pub fn assess(sys: &System) -> Result<Assessment, AdviceError> {
    let (mean, var, mref, vref) = match sys {
        System::Diffusion(d) => {
            let th = crate::diffusion::diffusion(d)?;
            let mut pure = d.clone();
            let m = d.grid.cells;
            if d.layout.particle == ParticleKind::None {
                return Err(AdviceError::NoParticleMethod);
            }
            pure.layout.continuum = ContinuumKind::None;
            pure.layout.particle_cells = 0..m;
            pure.layout.coupling = Coupling::ParticlesFirst;
            pure.layout.substeps = 1;
            let r = crate::diffusion::diffusion(&pure)?;
            (th.mean.clone(), th.variance(), r.mean.clone(), r.variance())
        }
        System::Train(t) => {
            if t.layout.particle == ParticleKind::None {
                return Err(AdviceError::NoParticleMethod);
            }
            let th = crate::train::theory(t)?;
            let mut pure = t.clone();
            pure.layout.continuum = ContinuumKind::None;
            pure.layout.particle_cells = 0..t.trains;
            pure.layout.coupling = Coupling::ParticlesFirst;
            pure.layout.substeps = 1;
            let r = crate::train::linear_noise(&pure)?;
            let m = t.trains;
            let diag = |c: &faer::Mat<f64>| (0..m).map(|i| c[(i, i)]).collect::<Vec<_>>();
            (
                th.mean_n.clone(),
                diag(&th.cov_n),
                r.mean_n.clone(),
                diag(&r.cov_n),
            )
        }
        System::Exclusion(_) => return Err(AdviceError::Exclusion),
    };
    let rel = |a: f64, b: f64| {
        if b != 0.0 {
            (a / b - 1.0).abs()
        } else {
            a.abs()
        }
    };
    let mean_error = mean
        .iter()
        .zip(&mref)
        .map(|(a, b)| rel(*a, *b))
        .fold(0.0, f64::max);
    let (worst_cell, var_error) = var
        .iter()
        .zip(&vref)
        .map(|(a, b)| rel(*a, *b))
        .enumerate()
        .fold((0, 0.0), |w, (i, e)| if e > w.1 { (i + 1, e) } else { w });
    Ok(Assessment {
        mean_error,
        var_error,
        worst_cell,
        cost: cost(sys),
    })
}

/// Lattice walkers: ns per cell-step at `n` walkers per cell (the benches at 10, 1000,
/// 1e5, log-interpolated and held flat beyond).
fn lattice_cell_ns(n: f64) -> f64 {
    const PTS: [(f64, f64); 3] = [(1.0, 15.3), (3.0, 44.9), (5.0, 56.8)];
    let x = n.max(1.0).log10();
    if x <= PTS[0].0 {
        return PTS[0].1;
    }
    for w in PTS.windows(2) {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        if x <= x1 {
            return y0 + (x - x0) / (x1 - x0) * (y1 - y0);
        }
    }
    PTS[2].1
}

/// Per particle step of a hybrid: handshake fill, crossings, books (calibrated, module page).
const STEP_OVERHEAD_NS: f64 = 75.0;

/// The cost model of the module page: ns of one core per unit of simulated time.
pub fn cost(sys: &System) -> f64 {
    let l = sys.layout();
    let k = l.substeps as f64;
    let block = l.particle_cells.clone();
    let continuum_cells = (sys.cells() - block.len()) as f64;
    let continuum_cells = if l.continuum == ContinuumKind::None {
        0.0
    } else {
        continuum_cells
    };
    let (particle_step, cell_ns, dt) = match sys {
        System::Diffusion(d) => {
            let dx = d.grid.dx();
            let prof = d.linear_profile();
            let walkers: f64 = block.clone().map(|i| prof[i] * dx).sum();
            let p = match l.particle {
                ParticleKind::LatticeWalkers => block
                    .clone()
                    .map(|i| lattice_cell_ns(prof[i] * dx))
                    .sum::<f64>(),
                ParticleKind::GaussianWalkers => {
                    let sigma = (2.0 * d.diffusion * d.dt).sqrt();
                    let band = (6.0 * sigma / dx).ceil().max(1.0);
                    let edge = (d.left_density + d.right_density) * dx * band;
                    3.55 * (walkers + edge)
                }
                _ => 0.0,
            };
            let c = match (l.scheme, l.continuum) {
                (_, ContinuumKind::None) => 0.0,
                (Scheme::Explicit, ContinuumKind::Stochastic) => 3.4,
                (Scheme::Explicit, ContinuumKind::Deterministic) => 1.0,
                (Scheme::CrankNicolson, ContinuumKind::Stochastic) => 6.61,
                (Scheme::CrankNicolson, ContinuumKind::Deterministic) => 4.44,
            };
            (p, c, d.dt)
        }
        System::Train(t) => {
            let m = t.trains;
            let line = |i: usize| {
                t.left.passengers
                    + (i + 1) as f64 / (m + 1) as f64 * (t.right.passengers - t.left.passengers)
            };
            let passengers: f64 = block.clone().map(line).sum();
            (8.2 * passengers * t.dt / t.tau, 9.35, t.dt)
        }
        System::Exclusion(e) => {
            // Attempts per step, about 5 ns each (benches/benches/exclusion.rs).
            let sites = (block.len() * e.sites_per_cell) as f64;
            let attempts = (e.right_rate + e.left_rate) * sites * e.dt;
            (5.0 * attempts, 5.0, e.dt)
        }
    };
    let hybrid = l.particle != ParticleKind::None && l.continuum != ContinuumKind::None;
    let overhead = if hybrid { STEP_OVERHEAD_NS } else { 0.0 };
    let mut step = k * (particle_step + overhead) + continuum_cells * cell_ns;
    if l.coupling == Coupling::ImplicitReflux && l.scheme == Scheme::CrankNicolson {
        step += continuum_cells * 4.44;
    }
    step / (k * dt)
}
