//! The exact theory of a config, in the shape the output files need.

use crate::config::System;

/// Exact stationary moments of a system.
#[derive(Debug, Clone)]
pub struct Theory {
    /// Mean cell densities (passengers per train for the train model).
    pub density_mean: Vec<f64>,
    /// Their covariance, row-major `M x M`.
    pub density_cov: Vec<f64>,
    /// Mean velocities (train model).
    pub velocity_mean: Option<Vec<f64>>,
    /// Velocity covariance (train model).
    pub velocity_cov: Option<Vec<f64>>,
    /// Per lag `k`: `<d rho(t + k) d rho(t)^T>` (and velocities), row-major.
    pub lags: Vec<(usize, Vec<f64>, Option<Vec<f64>>)>,
    /// Relative residual of the Lyapunov solve.
    pub residual: f64,
    /// Which solver answered.
    pub solver: String,
    /// What the theory is (exact, linear-noise approximation, stand-in).
    pub note: String,
}

/// The exact theory of `sys`, or the plain reason why there is none.
pub fn exact(sys: &System, lags: &[usize]) -> Result<Theory, String> {
    match sys {
        System::Diffusion(d) => {
            let s = ar_theory::diffusion::diffusion(d).map_err(|e| e.to_string())?;
            let lags = lags
                .iter()
                .map(|&k| Ok((k, s.lag(k).map_err(|e| e.to_string())?, None)))
                .collect::<Result<Vec<_>, String>>()?;
            let note = if d.layout.particle == ar_core::system::ParticleKind::GaussianWalkers {
                "product-Poisson with the Gaussian-walker boundary layer (integral equation)"
            } else if d.layout.handshake == ar_core::Fill::Rounded && d.layout.is_hybrid() {
                "exact apart from the rounded handshake's variance, taken at E[f(1-f)] = 1/6"
            } else {
                "exact"
            };
            Ok(Theory {
                lags,
                density_mean: s.mean.clone(),
                density_cov: s.cov.clone(),
                velocity_mean: None,
                velocity_cov: None,
                residual: s.residual,
                solver: s.solver.to_string(),
                note: note.to_string(),
            })
        }
        System::Train(t) => {
            let th = ar_theory::train::theory(t).map_err(|e| e.to_string())?;
            let flat = |m: &faer::Mat<f64>| -> Vec<f64> {
                let n = m.nrows();
                (0..n * n).map(|k| m[(k / n, k % n)]).collect()
            };
            Ok(Theory {
                density_mean: th.mean_n.clone(),
                density_cov: flat(&th.cov_n),
                velocity_mean: Some(th.mean_v.clone()),
                velocity_cov: Some(flat(&th.cov_v)),
                // Two-time theory for the train model is not built: the lag files of a run
                // carry no theory.
                lags: Vec::new(),
                residual: th.residual,
                solver: format!("{:?}", th.kind),
                note: "linear-noise approximation (O(1/nbar) corrections dropped)".into(),
            })
        }
    }
}
