//! Stationary moments and what follows from them: two-time correlations and structure
//! factors.

use crate::affine::LinearStep;
use crate::TheoryError;
use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef};

/// Stationary first and second moments of a system's cell densities.
#[derive(Debug, Clone)]
pub struct Stationary {
    /// Mean `Xbar_i` of each cell density.
    pub mean: Vec<f64>,
    /// Covariance `C_ij = <dX_i dX_j>`, row-major `M x M`.
    pub cov: Vec<f64>,
    /// Relative residual of the Lyapunov solve (Gaussian walkers: the estimated relative
    /// discretisation error of the integral equation).
    pub residual: f64,
    /// Which solver produced `cov`.
    pub solver: &'static str,
    /// The one-step map `X' = A X + b + eta` (absent for Gaussian walkers).
    pub step: Option<LinearStep>,
}

impl Stationary {
    pub(crate) fn new(
        mean: Vec<f64>,
        c: &Mat<f64>,
        residual: f64,
        solver: &'static str,
        step: Option<LinearStep>,
    ) -> Self {
        let m = c.nrows();
        let cov = (0..m * m).map(|k| c[(k / m, k % m)]).collect();
        Self {
            mean,
            cov,
            residual,
            solver,
            step,
        }
    }

    /// Number of cells `M`.
    pub fn cells(&self) -> usize {
        self.mean.len()
    }

    /// `C_ij`.
    ///
    /// # Panics
    /// If `i` or `j` is out of range.
    #[track_caller]
    pub fn cov_at(&self, i: usize, j: usize) -> f64 {
        let m = self.cells();
        assert!(i < m && j < m, "cell ({i}, {j}) outside 0..{m}");
        self.cov[i * m + j]
    }

    /// The variances `C_ii`.
    pub fn variance(&self) -> Vec<f64> {
        (0..self.cells()).map(|i| self.cov_at(i, i)).collect()
    }

    /// `C` as a faer matrix.
    pub fn cov_mat(&self) -> Mat<f64> {
        let m = self.cells();
        Mat::from_fn(m, m, |i, j| self.cov[i * m + j])
    }

    /// Two-time correlation `<dX(t + k) dX(t)^T> = A^k C` (`k` continuum steps), row-major.
    ///
    /// # Errors
    /// [`TheoryError::NoTheory`] when there is no step map (Gaussian walkers).
    pub fn lag(&self, k: usize) -> Result<Vec<f64>, TheoryError> {
        let step = self.step_map()?;
        let m = self.cells();
        let mut x = self.cov_mat();
        for _ in 0..k {
            x = &step.a * &x;
        }
        Ok((0..m * m).map(|q| x[(q / m, q % m)]).collect())
    }

    /// Static structure factor on the Dirichlet sine modes,
    /// `S(k) = phi_k^T C phi_k`, `k = 1..=M` (index `k - 1`), see [`sine_mode`].
    pub fn structure_factor(&self) -> Vec<f64> {
        let m = self.cells();
        let c = self.cov_mat();
        (1..=m)
            .map(|k| quad(c.as_ref(), &sine_mode(m, k)))
            .collect()
    }

    /// Dynamic structure factor of mode `k`,
    /// `S(k, omega) = sum_{t in Z} phi_k^T <dX(t) dX(0)^T> phi_k e^{-i omega t}`
    /// `= 2 Re[phi^T (I - z A)^{-1} C phi] - phi^T C phi`, `z = e^{-i omega}` (`omega` per
    /// continuum step, in `[-pi, pi]`), using `<dX(-t) dX(0)^T> = C (A^T)^t`.
    ///
    /// # Errors
    /// [`TheoryError::NoTheory`] without a step map; [`TheoryError::Singular`] if
    /// `I - z A` is singular.
    ///
    /// # Panics
    /// If `k` is not in `1..=M`.
    #[track_caller]
    pub fn dynamic_structure_factor(
        &self,
        k: usize,
        omegas: &[f64],
    ) -> Result<Vec<f64>, TheoryError> {
        let step = self.step_map()?;
        let m = self.cells();
        let phi = sine_mode(m, k);
        let c = self.cov_mat();
        let cphi: Vec<f64> = (0..m)
            .map(|i| (0..m).map(|j| c[(i, j)] * phi[j]).sum())
            .collect();
        let s0 = quad(c.as_ref(), &phi);
        omegas
            .iter()
            .map(|&w| {
                // (I - z A) y = C phi, z = cos w - i sin w; y = u + i v:
                // [[I - cA, sA], [-sA, I - cA]] [u; v] = [C phi; 0].
                let (cw, sw) = (w.cos(), w.sin());
                let big = Mat::from_fn(2 * m, 2 * m, |r, q| {
                    let (i, j) = (r % m, q % m);
                    let id = f64::from(u8::from(i == j));
                    let a = step.a[(i, j)];
                    match (r < m, q < m) {
                        (true, true) | (false, false) => id - cw * a,
                        (true, false) => sw * a,
                        (false, true) => -sw * a,
                    }
                });
                let rhs = Mat::from_fn(2 * m, 1, |r, _| if r < m { cphi[r] } else { 0.0 });
                let y = big.partial_piv_lu().solve(&rhs);
                let re: f64 = (0..m).map(|i| phi[i] * y[(i, 0)]).sum();
                if re.is_finite() {
                    Ok(2.0 * re - s0)
                } else {
                    Err(TheoryError::Singular { what: "I - z A" })
                }
            })
            .collect()
    }

    fn step_map(&self) -> Result<&LinearStep, TheoryError> {
        self.step.as_ref().ok_or_else(|| TheoryError::NoTheory {
            reason: "this system's theory has no cell-level step map (Gaussian walkers)".into(),
        })
    }
}

/// The Dirichlet sine mode `phi_k(i) = sqrt(2/(M+1)) sin(pi k (i+1)/(M+1))`, `i = 0..M`
/// (orthonormal for `k = 1..=M`).
pub fn sine_mode(m: usize, k: usize) -> Vec<f64> {
    let f = (2.0 / (m as f64 + 1.0)).sqrt();
    (0..m)
        .map(|i| f * (std::f64::consts::PI * k as f64 * (i + 1) as f64 / (m as f64 + 1.0)).sin())
        .collect()
}

fn quad(c: MatRef<'_, f64>, phi: &[f64]) -> f64 {
    let m = phi.len();
    (0..m)
        .map(|i| phi[i] * (0..m).map(|j| c[(i, j)] * phi[j]).sum::<f64>())
        .sum()
}

impl Stationary {
    /// Expected periodogram of sine mode `k` (1-based) over segments of `seg_len` steps at
    /// the Fourier frequency `omega_m = 2 pi m / seg_len`: the Fejér-smoothed spectrum
    /// `E I = sum_{|s| < L} (1 - |s|/L) gamma(s) cos(omega_m s)` with
    /// `gamma(s) = phi_k^T A^s C phi_k` — exactly what `ar_core::ModeSpectrum` estimates.
    ///
    /// # Errors
    /// [`TheoryError::NoTheory`] without a one-step map (Gaussian walkers).
    pub fn expected_periodogram(
        &self,
        k: usize,
        m: usize,
        seg_len: usize,
    ) -> Result<f64, TheoryError> {
        let step = self.step.as_ref().ok_or_else(|| TheoryError::NoTheory {
            reason: "no one-step map, so no two-time correlations".into(),
        })?;
        let n = self.cells();
        let phi = sine_mode(n, k);
        // w_s = A^s C phi, gamma(s) = phi . w_s
        let mut w: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| self.cov[i * n + j] * phi[j]).sum())
            .collect();
        let mut next = vec![0.0; n];
        let omega = std::f64::consts::TAU * m as f64 / seg_len as f64;
        let l = seg_len as f64;
        let mut total = 0.0;
        for s in 0..seg_len {
            let gamma: f64 = phi.iter().zip(&w).map(|(p, x)| p * x).sum();
            let weight = if s == 0 {
                1.0
            } else {
                2.0 * (1.0 - s as f64 / l)
            };
            total += weight * gamma * (omega * s as f64).cos();
            for (i, o) in next.iter_mut().enumerate() {
                *o = (0..n).map(|j| step.a[(i, j)] * w[j]).sum();
            }
            std::mem::swap(&mut w, &mut next);
        }
        Ok(total)
    }
}
