//! Stationary moments and what follows from them: two-time correlations and structure
//! factors.

use crate::affine::LinearStep;
use crate::structure::quadratic_form;
use crate::{Solver, TheoryError};
use ar_core::sine_mode;
use faer::linalg::solvers::Solve;
use faer::Mat;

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
    pub solver: Solver,
    /// The one-step map `X' = A X + b + eta` (absent for Gaussian walkers).
    pub step: Option<LinearStep>,
}

impl Stationary {
    pub(crate) fn new(
        mean: Vec<f64>,
        c: &Mat<f64>,
        residual: f64,
        solver: Solver,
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
    /// [`TheoryError::NoStepMap`] when there is no step map (Gaussian walkers).
    pub fn lag(&self, k: usize) -> Result<Vec<f64>, TheoryError> {
        Ok(self.lags(&[k])?.pop().expect("one lag"))
    }

    /// [`lag`](Self::lag) at every `k` in `lags` (same order), reaching each lag from the
    /// one below it (module `lags`: repeated products, banded products or binary
    /// powering, whichever is cheaper).
    ///
    /// # Errors
    /// [`TheoryError::NoStepMap`] when there is no step map (Gaussian walkers).
    pub fn lags(&self, lags: &[usize]) -> Result<Vec<Vec<f64>>, TheoryError> {
        let step = self.step_map()?;
        let m = self.cells();
        let mut out = vec![Vec::new(); lags.len()];
        crate::lags::for_each_power(step.a.as_ref(), self.cov_mat(), lags, |q, x| {
            out[q] = (0..m * m).map(|r| x[(r / m, r % m)]).collect();
        });
        Ok(out)
    }

    /// Static structure factor on the Dirichlet sine modes,
    /// `S(k) = phi_k^T C phi_k`, `k = 1..=M` (index `k - 1`), by [`crate::structure_factor`].
    pub fn structure_factor(&self) -> Vec<f64> {
        crate::structure_factor(self.cells(), &self.cov)
    }

    /// Dynamic structure factor of mode `k`,
    /// `S(k, omega) = sum_{t in Z} phi_k^T <dX(t) dX(0)^T> phi_k e^{-i omega t}`
    /// `= 2 Re[phi^T (I - z A)^{-1} C phi] - phi^T C phi`, `z = e^{-i omega}` (`omega` per
    /// continuum step, in `[-pi, pi]`), using `<dX(-t) dX(0)^T> = C (A^T)^t`.
    ///
    /// # Errors
    /// [`TheoryError::NoStepMap`] without a step map; [`TheoryError::Singular`] if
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
        let cphi = self.cov_times(&phi);
        let s0 = quadratic_form(&self.cov, &phi);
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
        self.step.as_ref().ok_or(TheoryError::NoStepMap)
    }

    /// `C phi`, row by row.
    fn cov_times(&self, phi: &[f64]) -> Vec<f64> {
        let n = self.cells();
        (0..n)
            .map(|i| (0..n).map(|j| self.cov[i * n + j] * phi[j]).sum())
            .collect()
    }
}

impl Stationary {
    /// Expected periodogram of sine mode `k` (1-based) over segments of `seg_len` steps at
    /// the Fourier frequency `omega_m = 2 pi m / seg_len`: the Fejér-smoothed spectrum
    /// `E I = sum_{|s| < L} (1 - |s|/L) gamma(s) cos(omega_m s)` with
    /// `gamma(s) = phi_k^T A^s C phi_k` — exactly what `ar_core::ModeSpectrum` estimates.
    ///
    /// # Errors
    /// As [`expected_periodograms`](Self::expected_periodograms).
    pub fn expected_periodogram(
        &self,
        k: usize,
        m: usize,
        seg_len: usize,
    ) -> Result<f64, TheoryError> {
        Ok(self.expected_periodograms(&[k], &[m], seg_len)?[0])
    }

    /// [`expected_periodogram`](Self::expected_periodogram) of every mode in `modes` at
    /// every Fourier index in `freqs`, mode-major (`modes.len() * freqs.len()` values, the
    /// layout of `ar_core::ModeSpectrum`). The autocovariances `gamma_k(s)`, `s < L`, are
    /// computed once per mode by `L` products with the non-zero entries of `A`
    /// (`O(L nnz(A))`), then summed against each frequency's cosine.
    ///
    /// # Errors
    /// [`TheoryError::NoStepMap`] without a one-step map (Gaussian walkers);
    /// [`TheoryError::Mode`] for a mode outside `1..=M`; [`TheoryError::Frequency`] for an
    /// index outside `1..=L/2`.
    pub fn expected_periodograms(
        &self,
        modes: &[usize],
        freqs: &[usize],
        seg_len: usize,
    ) -> Result<Vec<f64>, TheoryError> {
        let step = self.step_map()?;
        let n = self.cells();
        if let Some(&mode) = modes.iter().find(|&&k| k == 0 || k > n) {
            return Err(TheoryError::Mode { mode, cells: n });
        }
        if let Some(&index) = freqs.iter().find(|&&f| f == 0 || 2 * f > seg_len) {
            return Err(TheoryError::Frequency {
                index,
                max: seg_len / 2,
                segment: seg_len,
            });
        }
        // The non-zero entries of A, row by row, in column order: the products below add
        // the same terms in the same order as the dense row sums (zeros add nothing).
        let rows: Vec<Vec<(usize, f64)>> = (0..n)
            .map(|i| {
                (0..n)
                    .filter_map(|j| {
                        let a = step.a[(i, j)];
                        (a != 0.0).then_some((j, a))
                    })
                    .collect()
            })
            .collect();
        let l = seg_len as f64;
        let mut out = Vec::with_capacity(modes.len() * freqs.len());
        let mut gamma = vec![0.0; seg_len];
        let mut next = vec![0.0; n];
        for &k in modes {
            let phi = sine_mode(n, k);
            // w_s = A^s C phi, gamma(s) = phi . w_s
            let mut w = self.cov_times(&phi);
            for (s, g) in gamma.iter_mut().enumerate() {
                *g = phi.iter().zip(&w).map(|(p, x)| p * x).sum();
                if s + 1 < seg_len {
                    for (o, row) in next.iter_mut().zip(&rows) {
                        *o = row.iter().map(|&(j, a)| a * w[j]).sum();
                    }
                    std::mem::swap(&mut w, &mut next);
                }
            }
            for &m in freqs {
                let omega = std::f64::consts::TAU * m as f64 / seg_len as f64;
                let mut total = 0.0;
                for (s, g) in gamma.iter().enumerate() {
                    let weight = if s == 0 {
                        1.0
                    } else {
                        2.0 * (1.0 - s as f64 / l)
                    };
                    total += weight * g * (omega * s as f64).cos();
                }
                out.push(total);
            }
        }
        Ok(out)
    }
}
