//! Static structure factor on the Dirichlet sine modes, `S(k) = phi_k^T C phi_k`, for all
//! `k = 1..=M` at once in `O(M^2)`.
//!
//! With `phi_k(i) = sqrt(2/(M+1)) sin(pi k (i+1)/(M+1))` ([`ar_core::sine_mode`]) and
//! `theta = pi k/(M+1)`, the product of two sines is a difference of cosines,
//! `2 sin(theta (i+1)) sin(theta (j+1)) = cos(theta (i-j)) - cos(theta (i+j+2))`, so
//!
//! ```text
//! S(k) = 1/(M+1) [ sum_s d_s cos(theta s) - sum_t a_t cos(theta (t+2)) ]
//!      = 1/(M+1) sum_{u=0}^{M+1} g_u cos(pi k u/(M+1)),
//! ```
//!
//! with the diagonal sums `d_s = sum_{i-j=s} C_ij` and the anti-diagonal sums
//! `a_t = sum_{i+j=t} C_ij`, folded by `cos(theta u) = cos(theta (-u)) =
//! cos(theta (2M+2-u))` into `g_u` (`g_0 = d_0`, `g_u = d_u + d_{-u} - a_{u-2} -
//! a_{2M-u}` with terms outside the matrix left out). One pass over `C` forms `g`
//! (`2 M^2` additions); the cosine sums are a DCT-I of length `M + 2` evaluated directly
//! with a table of `cos(pi q/(M+1))` at `q = k u mod 2(M+1)` (exact argument reduction),
//! `M (M+2)` multiply-adds. The direct `sum_k phi_k^T C phi_k` costs `2 M^3` flops (16
//! Gflop at `M = 2000`).

/// The structure-factor transform of one grid size (its cosine table), reusable for many
/// covariances (a run's total and batch covariances).
#[derive(Debug, Clone)]
pub struct StructureFactor {
    m: usize,
    /// `cos(pi q / (M+1))`, `q = 0..2(M+1)`.
    table: Vec<f64>,
}

impl StructureFactor {
    /// The transform for `m` cells.
    pub fn new(m: usize) -> Self {
        let n = 2 * (m + 1);
        let table = (0..n)
            .map(|q| (std::f64::consts::PI * q as f64 / (m + 1) as f64).cos())
            .collect();
        Self { m, table }
    }

    /// Cells `M`.
    pub fn cells(&self) -> usize {
        self.m
    }

    /// `S(k) = phi_k^T C phi_k`, `k = 1..=M` (index `k - 1`), of an `M x M` covariance
    /// given entrywise, `cov(i, j) = C_ij`, read once row by row.
    pub fn of_fn(&self, cov: impl Fn(usize, usize) -> f64) -> Vec<f64> {
        let m = self.m;
        if m == 0 {
            return Vec::new();
        }
        // diag[s + M - 1] = d_s, s = i - j in -(M-1)..=M-1; anti[t] = a_t, t = i + j.
        let mut diag = vec![0.0; 2 * m - 1];
        let mut anti = vec![0.0; 2 * m - 1];
        for i in 0..m {
            for j in 0..m {
                let c = cov(i, j);
                diag[i + m - 1 - j] += c;
                anti[i + j] += c;
            }
        }
        self.cosine_sums(&diag, &anti)
    }

    /// `S(k)` of a row-major `M x M` covariance.
    ///
    /// # Panics
    /// If `cov.len() != M * M`.
    #[track_caller]
    pub fn of(&self, cov: &[f64]) -> Vec<f64> {
        let m = self.m;
        assert_eq!(cov.len(), m * m, "covariance of {m} cells is {m} x {m}");
        if m == 0 {
            return Vec::new();
        }
        let mut diag = vec![0.0; 2 * m - 1];
        let mut anti = vec![0.0; 2 * m - 1];
        for (i, row) in cov.chunks_exact(m).enumerate() {
            // Row i adds C_ij to d_{i-j} (diag[i + M - 1 - j], descending in j) and to
            // a_{i+j} (ascending): two contiguous slices.
            let d = &mut diag[i..i + m];
            for (x, c) in d.iter_mut().rev().zip(row) {
                *x += c;
            }
            for (x, c) in anti[i..i + m].iter_mut().zip(row) {
                *x += c;
            }
        }
        self.cosine_sums(&diag, &anti)
    }

    /// Fold the diagonal and anti-diagonal sums into `g_u`, `u = 0..=M+1`, and evaluate
    /// `S(k) = sum_u g_u cos(pi k u/(M+1)) / (M+1)`.
    fn cosine_sums(&self, diag: &[f64], anti: &[f64]) -> Vec<f64> {
        let m = self.m;
        let mut g = vec![0.0; m + 2];
        g[0] = diag[m - 1];
        for u in 1..m {
            g[u] = diag[m - 1 + u] + diag[m - 1 - u];
        }
        // a_t multiplies cos(theta (t + 2)); u = t + 2 in 2..=2M, and u > M + 1 folds to
        // 2M + 2 - u.
        for (t, &a) in anti.iter().enumerate() {
            let u = t + 2;
            let u = if u > m + 1 { 2 * m + 2 - u } else { u };
            g[u] -= a;
        }
        let n = self.table.len();
        let norm = 1.0 / (m + 1) as f64;
        (1..=m)
            .map(|k| {
                let mut q = 0;
                let mut s = 0.0;
                for &gu in &g {
                    s += gu * self.table[q];
                    q += k;
                    if q >= n {
                        q -= n;
                    }
                }
                norm * s
            })
            .collect()
    }
}

/// `S(k) = phi_k^T C phi_k`, `k = 1..=M` (index `k - 1`), of a row-major `M x M`
/// covariance `C` on the Dirichlet sine modes ([`ar_core::sine_mode`]), in `O(M^2)`
/// ([`StructureFactor`]; reuse one of those for many covariances).
///
/// # Panics
/// If `cov.len() != m * m`.
#[track_caller]
pub fn structure_factor(m: usize, cov: &[f64]) -> Vec<f64> {
    StructureFactor::new(m).of(cov)
}

/// `phi^T C phi` of one vector `phi` and a row-major covariance, by the direct double sum
/// `sum_i phi_i sum_j C_ij phi_j`.
///
/// # Panics
/// If `cov.len() != phi.len()^2`.
#[track_caller]
pub(crate) fn quadratic_form(cov: &[f64], phi: &[f64]) -> f64 {
    let m = phi.len();
    assert_eq!(cov.len(), m * m, "covariance of {m} cells is {m} x {m}");
    phi.iter()
        .zip(cov.chunks_exact(m.max(1)))
        .map(|(p, row)| p * row.iter().zip(phi).map(|(c, q)| c * q).sum::<f64>())
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use ar_core::sine_mode;

    fn cov(m: usize, seed: u64) -> Vec<f64> {
        // A symmetric positive matrix with structure at every scale.
        let mut s = seed;
        let mut r = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let g: Vec<f64> = (0..m * m).map(|_| r() - 0.5).collect();
        let mut c = vec![0.0; m * m];
        for i in 0..m {
            for j in 0..m {
                let dot: f64 = (0..m).map(|l| g[i * m + l] * g[j * m + l]).sum();
                c[i * m + j] = dot + if i == j { 50.0 + i as f64 } else { 0.0 };
            }
        }
        c
    }

    /// Smooth and strongly correlated: `S(k)` spans many decades.
    fn smooth(m: usize) -> Vec<f64> {
        let l = (m as f64 / 4.0).max(1.0);
        (0..m * m)
            .map(|q| {
                let (i, j) = (q / m, q % m);
                100.0 * (-(i.abs_diff(j) as f64) / l).exp() + if i == j { 1.0 } else { 0.0 }
            })
            .collect()
    }

    #[test]
    fn the_transform_is_the_direct_quadratic_form() {
        for m in [1, 2, 3, 4, 7, 20, 33, 64, 101, 400] {
            for c in [cov(m, m as u64), smooth(m)] {
                let sf = StructureFactor::new(m);
                let fast = sf.of(&c);
                assert_eq!(fast, sf.of_fn(|i, j| c[i * m + j]), "one summation order");
                let scale = fast.iter().fold(0.0f64, |a, s| a.max(s.abs()));
                for k in 1..=m {
                    let direct = quadratic_form(&c, &sine_mode(m, k));
                    let err = (fast[k - 1] - direct).abs() / scale;
                    assert!(
                        err < 1e-13,
                        "m = {m}, k = {k}: {} vs {direct} ({err:e})",
                        fast[k - 1]
                    );
                }
            }
        }
    }

    #[test]
    fn the_trace_is_basis_independent_and_white_noise_is_flat() {
        let m = 50;
        let c = cov(m, 3);
        let s = structure_factor(m, &c);
        let trace: f64 = (0..m).map(|i| c[i * m + i]).sum();
        assert!((s.iter().sum::<f64>() - trace).abs() < 1e-12 * trace);
        let white: Vec<f64> = (0..m * m)
            .map(|q| if q % (m + 1) == 0 { 2.5 } else { 0.0 })
            .collect();
        for v in structure_factor(m, &white) {
            assert!((v - 2.5).abs() < 1e-14, "{v}");
        }
        assert!(structure_factor(0, &[]).is_empty());
    }
}
