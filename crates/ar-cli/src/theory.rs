//! The exact theory of a config, in the shape the output files need.

use crate::config::System;

/// One lag of the two-time theory: `(k, densities, velocities)`, matrices row-major `M x M`.
pub type Lag = (usize, Vec<f64>, Option<Vec<f64>>);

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
    pub lags: Vec<Lag>,
    /// Static structure factor of the densities on the Dirichlet sine modes,
    /// `S(k) = phi_k^T C phi_k`, `k = 1..=M` (index `k - 1`), see [`ar_theory::sine_mode`].
    pub structure_factor: Vec<f64>,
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
            let note = if s.solver == "multinomial" {
                "exact: multinomial, conditional on the conserved total"
            } else if s.solver == "product-poisson" {
                "product-Poisson, uniform"
            } else if d.layout.particle == ar_core::system::ParticleKind::GaussianWalkers {
                "product-Poisson with the Gaussian-walker boundary layer (integral equation)"
            } else if d.is_closed() {
                "exact, conditional on the conserved total"
            } else if d.layout.handshake == ar_core::Fill::Rounded && d.layout.is_hybrid() {
                "exact apart from the rounded handshake's variance, taken at E[f(1-f)] = 1/6"
            } else {
                "exact"
            };
            Ok(Theory {
                lags,
                structure_factor: s.structure_factor(),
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
            let density_cov = flat(&th.cov_n);
            let m = th.mean_n.len();
            // Two-time theory needs a step map. The hybrids' theory is one; for pure particle
            // trains (continuous-time theory) and pure continua the discrete-time theory of
            // the driver's own step covers the layout too, and agrees with the static theory
            // (to 1e-9 for particles, exactly for continua).
            let lags = if lags.is_empty() {
                Vec::new()
            } else if let Some(step) = &th.step {
                train_lags(&th, step, lags)?
            } else {
                let d = ar_theory::train::discrete_hybrid(t).map_err(|e| e.to_string())?;
                match &d.step {
                    Some(step) => train_lags(&d, step, lags)?,
                    None => Vec::new(),
                }
            };
            Ok(Theory {
                structure_factor: structure_factor(m, &density_cov),
                density_mean: th.mean_n.clone(),
                density_cov,
                velocity_mean: Some(th.mean_v.clone()),
                velocity_cov: Some(flat(&th.cov_v)),
                lags,
                residual: th.residual,
                solver: format!("{:?}", th.kind),
                note: "linear-noise approximation (O(1/nbar) corrections dropped)".into(),
            })
        }
    }
}

/// `S(k) = phi_k^T C phi_k`, `k = 1..=m`, of a row-major `m x m` covariance.
pub fn structure_factor(m: usize, cov: &[f64]) -> Vec<f64> {
    structure_factor_with(m, |i, j| cov[i * m + j])
}

/// [`structure_factor`] of a covariance given entrywise.
pub fn structure_factor_with(m: usize, cov: impl Fn(usize, usize) -> f64) -> Vec<f64> {
    (1..=m)
        .map(|k| {
            let phi = ar_theory::sine_mode(m, k);
            (0..m)
                .map(|i| phi[i] * (0..m).map(|j| cov(i, j) * phi[j]).sum::<f64>())
                .sum()
        })
        .collect()
}

/// Two-time correlations of a train hybrid from its step map: the state `X = (n, p)` (the
/// first `2M` slots of `A`) obeys `<dX(t + k) dX(t)^T> = A^k C` with `C` the state
/// covariance; the passenger block is the density correlation, and the velocities follow by
/// the delta method, `dv_i = (dp_i - vbar_i dn_i) / nbar_i`, as `J A^k C J^T`.
fn train_lags(
    th: &ar_theory::train::TrainMoments,
    step: &ar_theory::LinearStep,
    lags: &[usize],
) -> Result<Vec<Lag>, String> {
    let m = th.mean_n.len();
    let n = 2 * m;
    let c = &th.cov_state;
    if step.a.nrows() < n || step.a.ncols() < n || c.nrows() != n || c.ncols() != n {
        return Err(format!(
            "train step map {}x{} or state covariance {}x{} does not match 2M = {n}",
            step.a.nrows(),
            step.a.ncols(),
            c.nrows(),
            c.ncols()
        ));
    }
    let a = faer::Mat::from_fn(n, n, |i, j| step.a[(i, j)]);
    // J (M x 2M): dv_i/dn_i = -vbar_i/nbar_i, dv_i/dp_i = 1/nbar_i.
    let jac = faer::Mat::from_fn(m, n, |i, j| {
        let (nb, vb) = (th.mean_n[i], th.mean_v[i]);
        if j == i {
            -vb / nb
        } else if j == m + i {
            1.0 / nb
        } else {
            0.0
        }
    });
    let mut order: Vec<usize> = (0..lags.len()).collect();
    order.sort_by_key(|&q| lags[q]);
    let mut out = vec![(0, Vec::new(), None); lags.len()];
    let mut x = c.clone();
    let mut done = 0;
    for q in order {
        let k = lags[q];
        for _ in done..k {
            x = &a * &x;
        }
        done = k;
        let density = (0..m * m).map(|r| x[(r / m, r % m)]).collect();
        let v = &jac * &x * jac.transpose();
        let velocity = (0..m * m).map(|r| v[(r / m, r % m)]).collect();
        out[q] = (k, density, Some(velocity));
    }
    Ok(out)
}
