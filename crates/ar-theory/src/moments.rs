//! The one entry point: [`moments`] of any [`System`] for a [`Request`].

use crate::affine::LinearStep;
use crate::diffusion::RoundedHandshake;
use crate::lyapunov::Path;
use crate::train::{TrainMoments, TrainTheoryKind};
use crate::TheoryError;
use ar_core::system::{ContinuumKind, ParticleKind, System};
use ar_core::Fill;
use faer::Mat;
use std::fmt;

/// What [`moments`] computes besides the static moments (which it always computes).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Request {
    /// Lags `k` (continuum steps) of the two-time correlations `A^k C`, any order, repeats
    /// and `0` allowed; answered in this order in [`Moments::lags`].
    pub lags: Vec<usize>,
    /// Expected periodograms of a spectrum layout (diffusion systems with a one-step map).
    pub spectrum: Option<SpectrumLayout>,
}

pub use ar_core::SpectrumLayout;

/// One lag of the two-time theory, matrices row-major `M x M`.
#[derive(Debug, Clone, PartialEq)]
pub struct Lag {
    /// The lag `k` in continuum steps.
    pub k: usize,
    /// `<d rho(t + k) d rho(t)^T>` (passengers per train for the train model).
    pub density: Vec<f64>,
    /// `<dv(t + k) dv(t)^T>` (train model), `J A^k C J^T` by the delta method.
    pub velocity: Option<Vec<f64>>,
}

/// Stationary velocity moments of the train model (delta method, `v = p / n`).
#[derive(Debug, Clone, PartialEq)]
pub struct Velocities {
    /// `<v_i> = pbar_i / nbar_i`.
    pub mean: Vec<f64>,
    /// `<dv_i dv_j>`, row-major `M x M`.
    pub cov: Vec<f64>,
}

/// What a theory is. Its [`Display`](fmt::Display) is the note written to `summary.json`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TheoryKind {
    /// Exact (lattice walkers with Poisson handshakes, every continuum).
    Exact,
    /// Exact apart from the rounded handshake's `f (1 - f)`, taken as given.
    RoundedHandshake(RoundedHandshake),
    /// Pure Gaussian walkers: product-Poisson with the boundary-layer means of the
    /// integral equation (no cell-level step map).
    GaussianBoundaryLayer,
    /// The train model's linear-noise approximation (`O(1/nbar)` corrections dropped).
    LinearNoise,
    /// Exact for a closed system (no reservoir, no reactions): the law conditional on the
    /// conserved total, `C 1 = 0`.
    Conditional,
    /// Closed Gaussian walkers: the multinomial law given the total.
    Multinomial,
    /// Gaussian walkers without a boundary layer (no reservoir, or one reservoir and one
    /// wall): a uniform product-Poisson law.
    ProductPoisson,
    /// Exact mean and current only (open TASEP by the matrix product): the covariance
    /// entries are `NaN`.
    MeanOnly,
    /// Exact while the continuum occupations stay in `[0, 1]` (the mobility's clamp is
    /// not modelled): the symmetric exclusion continuum and hybrid.
    ExactUnclamped,
}

impl fmt::Display for TheoryKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            TheoryKind::Exact => "exact",
            TheoryKind::RoundedHandshake(RoundedHandshake::Uniform) => {
                "exact apart from the rounded handshake's variance, taken at E[f(1-f)] = 1/6"
            }
            TheoryKind::RoundedHandshake(RoundedHandshake::AtMean) => {
                "exact apart from the rounded handshake's variance, taken at f(1-f) of the mean handshake density"
            }
            TheoryKind::GaussianBoundaryLayer => {
                "product-Poisson with the Gaussian-walker boundary layer (integral equation)"
            }
            TheoryKind::LinearNoise => "linear-noise approximation (O(1/nbar) corrections dropped)",
            TheoryKind::Conditional => "exact, conditional on the conserved total",
            TheoryKind::Multinomial => "exact: multinomial, conditional on the conserved total",
            TheoryKind::ProductPoisson => "product-Poisson, uniform",
            TheoryKind::MeanOnly => {
                "exact mean and current (DEHP matrix product); no exact covariance (NaN)"
            }
            TheoryKind::ExactUnclamped => {
                "exact while continuum occupations stay in [0, 1] (the mobility clamp is not modelled)"
            }
        })
    }
}

/// Which solver produced the covariance. Its [`Display`](fmt::Display) is the name written
/// to `summary.json`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Solver {
    /// A Lyapunov path of [`crate::lyapunov`] (the diffusion systems).
    Lyapunov(Path),
    /// The quadrature of the Gaussian-walker integral equation.
    GaussianIntegralEquation,
    /// Closed form: the multinomial law of uniform walkers given their total (closed
    /// Gaussian-walker systems).
    Multinomial,
    /// Closed form: a uniform product-Poisson law (Gaussian walkers without a reservoir but
    /// with reactions, or with one reservoir and one wall).
    ProductPoisson,
    /// One of the train theories (`LinearNoise`, `DiscreteContinuum`, `DiscreteHybrid`).
    Train(TrainTheoryKind),
    /// One of the exclusion paths ([`crate::exclusion::ExclusionSolver`]).
    Exclusion(crate::exclusion::ExclusionSolver),
}

impl Solver {
    /// The name: a [`Path`] name, `gaussian-integral-equation`, or the train theory's
    /// `LinearNoise`, `DiscreteContinuum`, `DiscreteHybrid`.
    pub fn name(self) -> &'static str {
        match self {
            Solver::Lyapunov(p) => p.name(),
            Solver::GaussianIntegralEquation => "gaussian-integral-equation",
            Solver::Multinomial => "multinomial",
            Solver::ProductPoisson => "product-poisson",
            Solver::Train(TrainTheoryKind::LinearNoise) => "LinearNoise",
            Solver::Train(TrainTheoryKind::DiscreteContinuum) => "DiscreteContinuum",
            Solver::Train(TrainTheoryKind::DiscreteHybrid) => "DiscreteHybrid",
            Solver::Exclusion(e) => e.name(),
        }
    }
}

impl fmt::Display for Solver {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// `solver == "symmetric-eigen"` compares the name.
impl PartialEq<&str> for Solver {
    fn eq(&self, other: &&str) -> bool {
        self.name() == *other
    }
}

/// The stationary moments of a system and what follows from them.
#[derive(Debug, Clone)]
pub struct Moments {
    /// Mean cell densities (passengers per train for the train model).
    pub mean: Vec<f64>,
    /// Their covariance `C`, row-major `M x M`.
    pub cov: Vec<f64>,
    /// The requested lags, in the order asked (empty for a train theory without a step
    /// map, which does not happen for the layouts of [`crate::train::theory`]).
    pub lags: Vec<Lag>,
    /// Static structure factor on the Dirichlet sine modes, `S(k) = phi_k^T C phi_k`,
    /// `k = 1..=M` (index `k - 1`), by [`crate::structure_factor`].
    pub structure_factor: Vec<f64>,
    /// Expected periodograms of the requested layout, mode-major
    /// ([`crate::Stationary::expected_periodograms`]); `None` when none was asked, for
    /// Gaussian walkers (no step map) and for the train model (not built).
    pub spectrum: Option<Vec<f64>>,
    /// Velocities (train model).
    pub velocity: Option<Velocities>,
    /// Relative residual of the Lyapunov solve (Gaussian walkers: the estimated relative
    /// discretisation error of the integral equation).
    pub residual: f64,
    /// What the theory is.
    pub kind: TheoryKind,
    /// Exclusion systems: the exact stationary current through the middle face, particles
    /// per unit time (`None` for the other models).
    pub current: Option<f64>,
    /// Which solver ran.
    pub solver: Solver,
}

impl Moments {
    /// Cells `M`.
    pub fn cells(&self) -> usize {
        self.mean.len()
    }
}

/// The stationary moments of `sys` and the two-time quantities of `request`:
///
/// - diffusion: [`crate::diffusion::diffusion`] (mean, `C = A C A^T + Sigma`), lags
///   `A^k C`, expected periodograms;
/// - exclusion: [`crate::exclusion::exclusion_moments`] (no two-time theory: lags and
///   spectra are left empty);
/// - trains: [`crate::train::theory`]; lags of the state `X = (n, p)` from the step map of
///   the hybrid theory or, for pure particles and pure continua, of
///   [`crate::train::discrete_hybrid`] (the driver's own step, which agrees with the static
///   theory to 1e-9 for particles and exactly for continua): the passenger block of
///   `A^k C` and the velocities `J A^k C J^T`, `dv_i = (dp_i - vbar_i dn_i) / nbar_i`.
///
/// The structure factor is one `O(M^2)` pass of [`crate::StructureFactor`] over `C`.
///
/// # Errors
/// The system's [`TheoryError::System`]; the diffusion and train theories' errors (no exact
/// theory, solver failures); [`TheoryError::NoStepMap`] for lags of Gaussian walkers;
/// [`TheoryError::Mode`] and [`TheoryError::Frequency`] for a spectrum layout outside the
/// grid or the segment.
pub fn moments(sys: &System, request: &Request) -> Result<Moments, TheoryError> {
    moments_with(sys, request, 1)
}

/// [`moments`] with the dense products and solves of a diffusion system's Lyapunov solve on
/// up to `threads` threads (`0` and `1`: one). Every result is bit-identical for any
/// `threads` ([`crate::lyapunov::threads`]); the eigendecompositions, the lags and the other
/// models run on one thread.
///
/// # Errors
/// As [`moments`].
pub fn moments_with(
    sys: &System,
    request: &Request,
    threads: usize,
) -> Result<Moments, TheoryError> {
    match sys {
        System::Diffusion(d) => {
            let opts = crate::diffusion::Options {
                threads: threads.max(1),
                ..Default::default()
            };
            let s = crate::diffusion::diffusion_with(d, &opts)?;
            let lags = if request.lags.is_empty() {
                Vec::new()
            } else {
                s.lags(&request.lags)?
                    .into_iter()
                    .zip(&request.lags)
                    .map(|(density, &k)| Lag {
                        k,
                        density,
                        velocity: None,
                    })
                    .collect()
            };
            let kind = if s.solver == Solver::Multinomial {
                TheoryKind::Multinomial
            } else if s.solver == Solver::ProductPoisson {
                TheoryKind::ProductPoisson
            } else if d.layout.particle == ParticleKind::GaussianWalkers {
                TheoryKind::GaussianBoundaryLayer
            } else if d.is_closed() {
                TheoryKind::Conditional
            } else if d.layout.handshake == Fill::Rounded && d.layout.is_hybrid() {
                TheoryKind::RoundedHandshake(crate::diffusion::Options::default().rounded_handshake)
            } else {
                TheoryKind::Exact
            };
            let spectrum = match (&request.spectrum, &s.step) {
                (Some(l), Some(_)) => {
                    Some(s.expected_periodograms(&l.modes, &l.frequencies, l.segment)?)
                }
                _ => None,
            };
            Ok(Moments {
                structure_factor: s.structure_factor(),
                lags,
                spectrum,
                velocity: None,
                residual: s.residual,
                kind,
                current: None,
                solver: s.solver,
                mean: s.mean,
                cov: s.cov,
            })
        }
        System::Train(t) => {
            let th = crate::train::theory(t)?;
            let m = th.mean_n.len();
            let lags = if request.lags.is_empty() {
                Vec::new()
            } else if let Some(step) = &th.step {
                train_lags(&th, step, &request.lags)
            } else {
                let d = crate::train::discrete_hybrid(t)?;
                match &d.step {
                    Some(step) => train_lags(&d, step, &request.lags),
                    None => Vec::new(),
                }
            };
            let cov = flat(&th.cov_n);
            Ok(Moments {
                structure_factor: crate::structure_factor(m, &cov),
                mean: th.mean_n.clone(),
                cov,
                lags,
                spectrum: None,
                velocity: Some(Velocities {
                    mean: th.mean_v.clone(),
                    cov: flat(&th.cov_v),
                }),
                residual: th.residual,
                kind: TheoryKind::LinearNoise,
                current: None,
                solver: Solver::Train(th.kind),
            })
        }
        System::Exclusion(e) => {
            let th = crate::exclusion::exclusion_moments(e)?;
            let m = th.mean.len();
            let kind = match (&th.cov, e.layout.continuum) {
                (None, _) => TheoryKind::MeanOnly,
                (Some(_), ContinuumKind::Stochastic) => TheoryKind::ExactUnclamped,
                (Some(_), _) => TheoryKind::Exact,
            };
            let cov = th.cov.unwrap_or_else(|| vec![f64::NAN; m * m]);
            Ok(Moments {
                structure_factor: crate::structure_factor(m, &cov),
                mean: th.mean,
                cov,
                lags: Vec::new(),
                spectrum: None,
                velocity: None,
                residual: th.residual,
                kind,
                current: Some(th.current),
                solver: th.solver,
            })
        }
    }
}

/// A square faer matrix, row-major.
fn flat(m: &Mat<f64>) -> Vec<f64> {
    let n = m.nrows();
    (0..n * n).map(|k| m[(k / n, k % n)]).collect()
}

/// Lags of a train theory from its step map: the state `X = (n, p)` (`2M` slots) obeys
/// `<dX(t + k) dX(t)^T> = A^k C` with `C` the state covariance; the passenger block is the
/// density correlation, and the velocities follow by the delta method as `J A^k C J^T`.
///
/// # Panics
/// If the step map or the state covariance is not `2M x 2M` (an internal invariant of the
/// train theories).
fn train_lags(th: &TrainMoments, step: &LinearStep, lags: &[usize]) -> Vec<Lag> {
    let m = th.mean_n.len();
    let n = 2 * m;
    let c = &th.cov_state;
    assert!(
        step.a.nrows() == n && step.a.ncols() == n && c.nrows() == n && c.ncols() == n,
        "train step map {}x{} or state covariance {}x{} does not match 2M = {n}",
        step.a.nrows(),
        step.a.ncols(),
        c.nrows(),
        c.ncols()
    );
    // J (M x 2M): dv_i/dn_i = -vbar_i/nbar_i, dv_i/dp_i = 1/nbar_i.
    let dn: Vec<f64> = (0..m).map(|i| -th.mean_v[i] / th.mean_n[i]).collect();
    let dp: Vec<f64> = (0..m).map(|i| 1.0 / th.mean_n[i]).collect();
    // Small systems keep the dense product `J X J^T` (and its bits); large ones use the
    // two non-zeros per row of `J`, `O(M^2)` instead of `O(M^3)`.
    let dense = 12.0 * (m as f64).powi(3) <= crate::lags::PLAIN_BUDGET;
    let jac = dense.then(|| {
        Mat::from_fn(m, n, |i, j| {
            if j == i {
                dn[i]
            } else if j == m + i {
                dp[i]
            } else {
                0.0
            }
        })
    });
    let mut out = vec![
        Lag {
            k: 0,
            density: Vec::new(),
            velocity: None,
        };
        lags.len()
    ];
    crate::lags::for_each_power(step.a.as_ref(), c.clone(), lags, |q, x| {
        out[q] = Lag {
            k: lags[q],
            density: (0..m * m).map(|r| x[(r / m, r % m)]).collect(),
            velocity: Some(delta_method(x, &dn, &dp, jac.as_ref())),
        };
    });
    out
}

/// `J X J^T`, row-major `M x M`, of a `2M x 2M` state matrix `X` with
/// `J = [diag(dn), diag(dp)]`: by the dense product when `jac` (that `J`) is given, else
/// from the two non-zeros per row, `O(M^2)`.
fn delta_method(x: &Mat<f64>, dn: &[f64], dp: &[f64], jac: Option<&Mat<f64>>) -> Vec<f64> {
    let m = dn.len();
    match jac {
        Some(jac) => {
            let v = jac * x * jac.transpose();
            (0..m * m).map(|r| v[(r / m, r % m)]).collect()
        }
        None => (0..m * m)
            .map(|r| {
                let (i, j) = (r / m, r % m);
                dn[i] * (x[(i, j)] * dn[j] + x[(i, m + j)] * dp[j])
                    + dp[i] * (x[(m + i, j)] * dn[j] + x[(m + i, m + j)] * dp[j])
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sparse_delta_method_is_the_dense_one() {
        let m = 7;
        let x = Mat::from_fn(2 * m, 2 * m, |i, j| {
            ((i * 31 + j * 17) % 13) as f64 - 6.0 + if i == j { 20.0 } else { 0.0 }
        });
        let dn: Vec<f64> = (0..m).map(|i| -0.3 + 0.1 * i as f64).collect();
        let dp: Vec<f64> = (0..m).map(|i| 1.0 / (5.0 + i as f64)).collect();
        let jac = Mat::from_fn(m, 2 * m, |i, j| {
            if j == i {
                dn[i]
            } else if j == m + i {
                dp[i]
            } else {
                0.0
            }
        });
        let dense = delta_method(&x, &dn, &dp, Some(&jac));
        let sparse = delta_method(&x, &dn, &dp, None);
        for (a, b) in dense.iter().zip(&sparse) {
            assert!((a - b).abs() <= 1e-14 * a.abs().max(1.0), "{a} vs {b}");
        }
    }

    #[test]
    fn notes_and_solver_names_are_the_summary_strings() {
        assert_eq!(TheoryKind::Exact.to_string(), "exact");
        assert_eq!(
            TheoryKind::LinearNoise.to_string(),
            "linear-noise approximation (O(1/nbar) corrections dropped)"
        );
        assert_eq!(
            TheoryKind::RoundedHandshake(RoundedHandshake::Uniform).to_string(),
            "exact apart from the rounded handshake's variance, taken at E[f(1-f)] = 1/6"
        );
        assert_eq!(
            TheoryKind::GaussianBoundaryLayer.to_string(),
            "product-Poisson with the Gaussian-walker boundary layer (integral equation)"
        );
        assert_eq!(Solver::Lyapunov(Path::RealEigen), "real-eigen");
        assert_eq!(
            Solver::GaussianIntegralEquation,
            "gaussian-integral-equation"
        );
        assert_eq!(
            Solver::Train(TrainTheoryKind::DiscreteHybrid),
            "DiscreteHybrid"
        );
    }
}
