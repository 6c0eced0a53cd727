//! The exact stationary moments of an [`ExclusionSystem`], what [`crate::moments`] answers
//! for `System::Exclusion`. Occupations `u = n / S` throughout (the densities `n / dx` of
//! `density.csv`, since the site spacing is 1 and `dx = S`).
//!
//! | system | theory | [`Solver`] |
//! |---|---|---|
//! | particles, open, `p = q` | Spohn's closed form on the `M S` sites, lumped into cells | [`ExclusionSolver::SpohnClosedForm`] |
//! | particles, open, `q = 0` | DEHP matrix product: mean and current, no covariance | [`ExclusionSolver::MatrixProduct`] |
//! | particles, ring | the Bernoulli product measure of the start (invariant for any `p`, `q`) | [`ExclusionSolver::ProductBernoulli`] |
//! | stochastic continuum, open, `p = q` | [`super::symmetric_pde`] | a Lyapunov path |
//! | deterministic continuum, open, `p = q` | the linear profile, no fluctuations | [`ExclusionSolver::Deterministic`] |
//! | hybrid, open, `p = q` | the closed raw-moment equation of one hybrid step, module `hybrid` | [`ExclusionSolver::HybridMoments`] |
//!
//! Anything else is a [`TheoryError::NoExclusionTheory`] naming the [`ExclusionCase`].

use super::hybrid;
use crate::{Solver, TheoryError};
use ar_core::system::{ContinuumKind, ExclusionSystem, ParticleKind};
use faer::Mat;

/// Which closed-form or numerical path gave an exclusion theory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExclusionSolver {
    /// Spohn's closed-form profile and covariance of the open symmetric chain.
    SpohnClosedForm,
    /// The DEHP matrix product of the open TASEP (mean and current only).
    MatrixProduct,
    /// The Bernoulli product measure of a ring.
    ProductBernoulli,
    /// A deterministic symmetric continuum: the linear profile, zero covariance.
    Deterministic,
    /// The symmetric hybrid's closed raw-moment equation, solved exactly.
    HybridMoments,
}

impl ExclusionSolver {
    /// The name written to `summary.json`.
    pub fn name(self) -> &'static str {
        match self {
            ExclusionSolver::SpohnClosedForm => "spohn-closed-form",
            ExclusionSolver::MatrixProduct => "dehp-matrix-product",
            ExclusionSolver::ProductBernoulli => "product-bernoulli",
            ExclusionSolver::Deterministic => "deterministic-linear-profile",
            ExclusionSolver::HybridMoments => "exclusion-hybrid-moments",
        }
    }
}

/// Why an exclusion system has no exact theory here.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExclusionCase {
    /// Open particles with `p != q` and `q > 0` (the ASEP's matrix product is not built).
    OpenAsep,
    /// A continuum or a hybrid with `p != q`: the drift `(p - q) u (1 - u)` is nonlinear, so
    /// the moments do not close.
    Asymmetric,
    /// A periodic continuum or hybrid: the conserved total makes the stationary law
    /// depend on the start.
    Ring,
    /// Open TASEP with an empty left reservoir or a full right one (`alpha` or `beta` zero):
    /// the chain empties or fills.
    Absorbing,
}

impl std::fmt::Display for ExclusionCase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ExclusionCase::OpenAsep => {
                "open ASEP particles with 0 < left_rate != right_rate (only the symmetric chain and TASEP, left_rate = 0, are built)"
            }
            ExclusionCase::Asymmetric => {
                "a continuum or hybrid with right_rate != left_rate: the drift (p - q) u (1 - u) is nonlinear and the moments do not close"
            }
            ExclusionCase::Ring => {
                "a periodic continuum or hybrid: the conserved total makes the stationary law depend on the start"
            }
            ExclusionCase::Absorbing => {
                "TASEP with left_density = 0 or right_density = 1: the chain empties or fills"
            }
        })
    }
}

/// The stationary moments of the cell occupations of an exclusion system.
#[derive(Debug, Clone)]
pub struct ExclusionMoments {
    /// Mean occupations `<u_i>`.
    pub mean: Vec<f64>,
    /// Their covariance, row-major `M x M`; `None` where only the mean is known (TASEP).
    pub cov: Option<Vec<f64>>,
    /// The stationary current through the middle face, particles per unit time.
    pub current: f64,
    /// Relative residual of the solve (0 for closed forms).
    pub residual: f64,
    /// Which path ran.
    pub solver: Solver,
}

/// The exact stationary moments of `sys` (module page).
///
/// # Errors
/// [`TheoryError::System`] for an invalid system; [`TheoryError::NoExclusionTheory`] where
/// none is built; [`TheoryError::ExclusionTooLarge`] for a hybrid whose moment equation is
/// beyond the dense solve; the solvers' errors.
pub fn exclusion_moments(sys: &ExclusionSystem) -> Result<ExclusionMoments, TheoryError> {
    sys.validate()?;
    let l = &sys.layout;
    let (m, s) = (sys.cells, sys.sites_per_cell);
    let sf = s as f64;
    let (p, q) = (sys.right_rate, sys.left_rate);
    let (rl, rr) = (sys.left_density, sys.right_density);
    let none = |case| Err(TheoryError::NoExclusionTheory { case });
    let pure_particles = l.continuum == ContinuumKind::None;
    if sys.periodic {
        if !pure_particles {
            return none(ExclusionCase::Ring);
        }
        let u = sys.initial_density.unwrap_or(0.0);
        let cov = Mat::from_fn(m, m, |i, j| if i == j { u * (1.0 - u) / sf } else { 0.0 });
        return Ok(ExclusionMoments {
            mean: vec![u; m],
            cov: Some(flat(&cov)),
            current: (p - q) * u * (1.0 - u),
            residual: 0.0,
            solver: Solver::Exclusion(ExclusionSolver::ProductBernoulli),
        });
    }
    if pure_particles {
        let sites = m * s;
        if p == q {
            let mean = super::ssep_profile(sites, rl, rr);
            let c = super::ssep_covariance_closed(sites, rl, rr);
            let cc = super::lump_covariance(c.as_ref(), s);
            return Ok(ExclusionMoments {
                mean: super::lump_mean(&mean, s).iter().map(|n| n / sf).collect(),
                cov: Some(flat(&cc).into_iter().map(|x| x / (sf * sf)).collect()),
                current: p * (rl - rr) / (sites + 1) as f64,
                residual: 0.0,
                solver: Solver::Exclusion(ExclusionSolver::SpohnClosedForm),
            });
        }
        if q == 0.0 {
            if rl == 0.0 || rr == 1.0 {
                return none(ExclusionCase::Absorbing);
            }
            let t = super::tasep(sites, rl, 1.0 - rr)?;
            return Ok(ExclusionMoments {
                mean: super::lump_mean(&t.profile, s)
                    .iter()
                    .map(|n| n / sf)
                    .collect(),
                cov: None,
                current: p * t.current,
                residual: 0.0,
                solver: Solver::Exclusion(ExclusionSolver::MatrixProduct),
            });
        }
        return none(ExclusionCase::OpenAsep);
    }
    if p != q {
        return none(ExclusionCase::Asymmetric);
    }
    if l.particle == ParticleKind::None {
        let linear: Vec<f64> = (0..m)
            .map(|i| rl + (rr - rl) * (i + 1) as f64 / (m + 1) as f64)
            .collect();
        let current = p * (rl - rr) / (sf * (m + 1) as f64);
        if l.continuum == ContinuumKind::Deterministic {
            return Ok(ExclusionMoments {
                mean: linear,
                cov: Some(vec![0.0; m * m]),
                current,
                residual: 0.0,
                solver: Solver::Exclusion(ExclusionSolver::Deterministic),
            });
        }
        let st = super::symmetric_pde(&super::SymmetricPde {
            cells: m,
            sites_per_cell: s,
            rate: p,
            dt: sys.dt,
            left: rl,
            right: rr,
        })?;
        return Ok(ExclusionMoments {
            mean: st.mean,
            cov: Some(st.cov),
            current,
            residual: st.residual,
            solver: st.solver,
        });
    }
    hybrid::symmetric_hybrid(sys)
}

/// A square faer matrix, row-major.
pub(super) fn flat(m: &Mat<f64>) -> Vec<f64> {
    let n = m.nrows();
    (0..n * n).map(|k| m[(k / n, k % n)]).collect()
}
