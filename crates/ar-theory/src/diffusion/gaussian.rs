//! Pure Gaussian walkers with Poisson reservoirs: a Poisson point process whose intensity
//! solves the stationary integral equation
//!
//! `rho(x) = int_0^L K(x - y) rho(y) dy + rho_L int_{-w}^0 K(x - y) dy + rho_R int_L^{L+w} K(x - y) dy`,
//!
//! `K` the Gaussian of variance `sigma^2 = 2 D dt`, `w = nb dx` the reservoir band
//! (docs/algorithms.md). The profile is linear in the interior but has an `O(sigma)` boundary
//! layer at the reservoirs, so the cell means are not the finite-difference profile. The
//! cell counts are independent Poisson: `C = diag(mean / dx)`.
//!
//! Numerics: Nyström with piecewise-linear (hat) product integration on a fine grid of
//! spacing `h` (cell edges on the grid), the kernel integrals exact through `erf`; a banded
//! LU of `I - W`; cell averages of the piecewise-linear solution; Richardson extrapolation
//! between `h` and `h/2` (the solution is smooth on `[0, L]`, so the error is `O(h^2)` and the
//! extrapolated one `O(h^4)`). The reported residual is the estimated discretisation error
//! `max |A_h - A_{h/2}| / 3 / max |mean|` of the unextrapolated finer answer.

use ar_core::normal::erf;
use std::f64::consts::PI;

/// Standard normal distribution function `Phi(t) = (1 + erf(t / sqrt 2)) / 2`.
fn cdf(t: f64) -> f64 {
    0.5 * (1.0 + erf(t / std::f64::consts::SQRT_2))
}

/// Standard normal density.
fn pdf(t: f64) -> f64 {
    (-0.5 * t * t).exp() / (2.0 * PI).sqrt()
}

/// `(int_{u0}^{u1} K(x-y) dy, int_{u0}^{u1} K(x-y)(y-x) dy)`.
fn moments(x: f64, u0: f64, u1: f64, sigma: f64) -> (f64, f64) {
    let (t0, t1) = ((u0 - x) / sigma, (u1 - x) / sigma);
    (cdf(t1) - cdf(t0), sigma * (pdf(t0) - pdf(t1)))
}

/// Cell means of the stationary intensity with `p` fine intervals per cell.
fn cell_means(
    cells: usize,
    dx: f64,
    sigma: f64,
    band: f64,
    rho_l: f64,
    rho_r: f64,
    p: usize,
) -> Vec<f64> {
    let h = dx / p as f64;
    let nn = cells * p + 1; // nodes 0..=cells*p
    let len = cells as f64 * dx;
    let w = ((8.5 * sigma / h).ceil() as usize + 1).min(nn - 1);
    // Kernel weights of the two half hats, by offset k = i - j in -w..=w (translation
    // invariant on the uniform grid): rising piece [y_j - h, y_j], falling piece [y_j, y_j + h].
    let rising: Vec<f64> = (0..=2 * w)
        .map(|k| {
            let x = (k as f64 - w as f64) * h; // x_i - y_j
            let (i0, i1) = moments(x, -h, 0.0, sigma);
            // int K (y - (y_j - h))/h = (I1 + (x - u0) I0)/h with u0 = -h
            (i1 + (x + h) * i0) / h
        })
        .collect();
    let falling: Vec<f64> = (0..=2 * w)
        .map(|k| {
            let x = (k as f64 - w as f64) * h;
            let (i0, i1) = moments(x, 0.0, h, sigma);
            // int K (u1 - y)/h = ((u1 - x) I0 - I1)/h with u1 = h
            ((h - x) * i0 - i1) / h
        })
        .collect();
    // Banded matrix I - W, rows i, columns i-w..=i+w, stored row-major (2w+1 per row).
    let bw = 2 * w + 1;
    let mut band_m = vec![0.0; nn * bw];
    let mut f = vec![0.0; nn];
    for i in 0..nn {
        let x = i as f64 * h;
        for j in i.saturating_sub(w)..(i + w + 1).min(nn) {
            let k = i + w - j; // index of offset i - j
            let mut wij = 0.0;
            if j > 0 {
                wij += rising[k];
            }
            if j + 1 < nn {
                wij += falling[k];
            }
            band_m[i * bw + (j + w - i)] = f64::from(u8::from(i == j)) - wij;
        }
        f[i] =
            rho_l * moments(x, -band, 0.0, sigma).0 + rho_r * moments(x, len, len + band, sigma).0;
    }
    // Banded LU without pivoting (I - W is diagonally dominant: the row sums of W are < 1).
    for c in 0..nn {
        let piv = band_m[c * bw + w];
        for r in c + 1..(c + w + 1).min(nn) {
            let lr = band_m[r * bw + (c + w - r)] / piv;
            if lr == 0.0 {
                continue;
            }
            for j in c..(c + w + 1).min(nn) {
                band_m[r * bw + (j + w - r)] -= lr * band_m[c * bw + (j + w - c)];
            }
            f[r] -= lr * f[c];
        }
    }
    let mut rho = vec![0.0; nn];
    for r in (0..nn).rev() {
        let mut s = f[r];
        for j in r + 1..(r + w + 1).min(nn) {
            s -= band_m[r * bw + (j + w - r)] * rho[j];
        }
        rho[r] = s / band_m[r * bw + w];
    }
    (0..cells)
        .map(|c| {
            let nodes = &rho[c * p..=(c + 1) * p];
            let inner: f64 = nodes[1..p].iter().sum();
            (0.5 * (nodes[0] + nodes[p]) + inner) / p as f64
        })
        .collect()
}

/// Stationary cell means of pure Gaussian walkers with Poisson reservoirs, and the
/// estimated relative discretisation error (module page). `points_per_sigma` sets the
/// coarser grid, `h <= sigma / points_per_sigma`.
pub(crate) fn gaussian_means(
    cells: usize,
    dx: f64,
    sigma: f64,
    rho_l: f64,
    rho_r: f64,
    points_per_sigma: f64,
) -> (Vec<f64>, f64) {
    let nb = ((6.0 * sigma / dx).ceil() as usize).max(1);
    let band = nb as f64 * dx;
    let p = ((dx * points_per_sigma / sigma).ceil() as usize).max(2);
    let coarse = cell_means(cells, dx, sigma, band, rho_l, rho_r, p);
    let fine = cell_means(cells, dx, sigma, band, rho_l, rho_r, 2 * p);
    let scale = fine
        .iter()
        .fold(0.0f64, |a, &b| a.max(b.abs()))
        .max(f64::MIN_POSITIVE);
    let err = coarse
        .iter()
        .zip(&fine)
        .fold(0.0f64, |a, (c, f)| a.max((f - c).abs()))
        / 3.0
        / scale;
    let mean = coarse
        .iter()
        .zip(&fine)
        .map(|(c, f)| (4.0 * f - c) / 3.0)
        .collect();
    (mean, err)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_reservoirs_give_a_flat_profile() {
        // With rho_L = rho_R = rho the uniform intensity solves the equation exactly.
        let (m, err) = gaussian_means(10, 0.1, 0.02, 500.0, 500.0, 8.0);
        for v in &m {
            assert!((v - 500.0).abs() < 1e-8 * 500.0, "{v}");
        }
        assert!(err < 1e-10);
    }

    #[test]
    fn unequal_reservoirs_have_a_boundary_layer_and_converge() {
        let (dx, sigma) = (0.05, 0.05 * (0.05f64).sqrt());
        let (m8, e8) = gaussian_means(20, dx, sigma, 1000.0, 0.0, 8.0);
        let (m16, _) = gaussian_means(20, dx, sigma, 1000.0, 0.0, 16.0);
        let diff = m8
            .iter()
            .zip(&m16)
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()))
            / 1000.0;
        assert!(diff < 1e-6, "extrapolated answers differ by {diff}");
        assert!(e8 < 1e-3, "{e8}");
        // Monotone decreasing, antisymmetric about the middle (rho_L + rho_R = 1000).
        for i in 0..20 {
            assert!((m8[i] + m8[19 - i] - 1000.0).abs() < 1e-6 * 1000.0);
            if i > 0 {
                assert!(m8[i] < m8[i - 1]);
            }
        }
        // Not the finite-difference line: the boundary layer moves the first cell.
        let linear0 = 1000.0 * (1.0 - 1.0 / 21.0);
        assert!(
            (m8[0] - linear0).abs() > 1e-3 * 1000.0,
            "{} vs {linear0}",
            m8[0]
        );
    }
}
