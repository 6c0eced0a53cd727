//! The open symmetric exclusion process (`p = q`, reservoir occupations `r_L`, `r_R`):
//! Spohn's exact profile and covariance (J. Phys. A 16 (1983) 4275), and the closed
//! second-moment equation they solve.
//!
//! With sites `i = 1..L`, hop rate `p` each way and the reservoir rates (inject `p r_L`,
//! remove `p (1 - r_L)` at site 1, mirror-wise at site `L`), the drift is exactly linear,
//! `d<tau>/dt = A <tau> + b` with `A = p Lap_D` (Dirichlet, `tau_0 = r_L`,
//! `tau_{L+1} = r_R`), and the jump noise of bond `(i, i+1)` has mean rate
//! `p (rho_i + rho_{i+1} - 2 rho_i rho_{i+1} - 2 C_{i,i+1})`, that of the end sites
//! `p (r_L + rho_1 (1 - 2 r_L))` and `p (r_R + rho_L (1 - 2 r_R))`. So
//!
//! ```text
//! A C + C A^T + B0(rho) - sum_i 2 p C_{i,i+1} d_i d_i^T = 0,   d_i = e_i - e_{i+1},
//! ```
//!
//! closed in `C`, solved by [`ssep_moments`] (module `closed`). Its solution is Spohn's:
//!
//! ```text
//! rho_i = r_L + (r_R - r_L) i / (L + 1),
//! C_ii = rho_i (1 - rho_i),
//! C_ij = -(r_L - r_R)^2 i (L + 1 - j) / ((L + 1)^2 L),   i < j,
//! ```
//!
//! ([`ssep_covariance_closed`]): negative correlations of range `L`, of order `1/L` each.

use super::closed::{self, Term};
use crate::lyapunov;
use crate::TheoryError;
use faer::{Mat, MatRef};

/// Spohn's linear profile `rho_i = r_L + (r_R - r_L) i / (L + 1)`, sites `i = 1..=L` at
/// indices `0..L`.
pub fn ssep_profile(sites: usize, r_l: f64, r_r: f64) -> Vec<f64> {
    let l1 = (sites + 1) as f64;
    (1..=sites)
        .map(|i| r_l + (r_r - r_l) * i as f64 / l1)
        .collect()
}

/// Spohn's closed-form site covariance (see the module page).
pub fn ssep_covariance_closed(sites: usize, r_l: f64, r_r: f64) -> Mat<f64> {
    let rho = ssep_profile(sites, r_l, r_r);
    let l = sites as f64;
    let g = (r_l - r_r) * (r_l - r_r) / ((l + 1.0) * (l + 1.0) * l);
    Mat::from_fn(sites, sites, |a, b| {
        if a == b {
            rho[a] * (1.0 - rho[a])
        } else {
            let (i, j) = ((a.min(b) + 1) as f64, (a.max(b) + 1) as f64);
            -g * i * (l + 1.0 - j)
        }
    })
}

/// The stationary site moments of the open symmetric chain from its closed second-moment
/// equation.
#[derive(Debug, Clone)]
pub struct SsepMoments {
    /// `<tau_i>`.
    pub mean: Vec<f64>,
    /// `Cov(tau_i, tau_j)`.
    pub cov: Mat<f64>,
    /// The larger of the Lyapunov residual and the closure's consistency error.
    pub residual: f64,
}

/// Solve the closed second-moment equation of the open symmetric chain of `sites` sites,
/// hop rate `rate` each way, reservoirs `r_L`, `r_R` (module page).
///
/// # Errors
/// [`TheoryError::Parameter`] for fewer than two sites, a rate that is not positive and
/// finite, or an occupation outside `[0, 1]`; the Lyapunov solver's errors.
pub fn ssep_moments(
    sites: usize,
    rate: f64,
    r_l: f64,
    r_r: f64,
) -> Result<SsepMoments, TheoryError> {
    if sites < 2 {
        return Err(TheoryError::Parameter {
            name: "sites",
            value: sites as f64,
            limit: "must be at least 2",
        });
    }
    if !(rate.is_finite() && rate > 0.0) {
        return Err(TheoryError::Parameter {
            name: "rate",
            value: rate,
            limit: "must be positive and finite",
        });
    }
    for (name, r) in [("r_L", r_l), ("r_R", r_r)] {
        if !(0.0..=1.0).contains(&r) {
            return Err(TheoryError::Parameter {
                name,
                value: r,
                limit: "must lie in [0, 1]",
            });
        }
    }
    let l = sites;
    let rho = ssep_profile(l, r_l, r_r);
    let a = Mat::from_fn(l, l, |i, j| {
        if i == j {
            -2.0 * rate
        } else if i.abs_diff(j) == 1 {
            rate
        } else {
            0.0
        }
    });
    let dd = |i: usize| {
        Mat::from_fn(l, l, |r, c| {
            let s = |k: usize| {
                if k == i {
                    1.0
                } else if k == i + 1 {
                    -1.0
                } else {
                    0.0
                }
            };
            s(r) * s(c)
        })
    };
    let mut b0 = Mat::<f64>::zeros(l, l);
    for i in 0..l - 1 {
        let w = rate * (rho[i] + rho[i + 1] - 2.0 * rho[i] * rho[i + 1]);
        b0[(i, i)] += w;
        b0[(i + 1, i + 1)] += w;
        b0[(i, i + 1)] -= w;
        b0[(i + 1, i)] -= w;
    }
    b0[(0, 0)] += rate * (r_l + rho[0] * (1.0 - 2.0 * r_l));
    b0[(l - 1, l - 1)] += rate * (r_r + rho[l - 1] * (1.0 - 2.0 * r_r));
    let terms: Vec<Term> = (0..l - 1)
        .map(|i| Term {
            weight: 2.0 * rate,
            at: (i, i + 1),
            g: dd(i),
        })
        .collect();
    let lyap = |s: MatRef<'_, f64>| lyapunov::continuous(a.as_ref(), s);
    let sol = closed::solve(&lyap, &b0, &terms)?;
    Ok(SsepMoments {
        mean: rho,
        cov: sol.c,
        residual: sol.residual,
    })
}

/// Lump site moments into cells of `sites_per_cell` consecutive sites: the cell counts'
/// covariance `G C G^T`, `G` the `cells x sites` 0/1 aggregation.
///
/// # Panics
/// If `C` is not square or its size is not a multiple of `sites_per_cell`.
#[track_caller]
pub fn lump_covariance(c: MatRef<'_, f64>, sites_per_cell: usize) -> Mat<f64> {
    let n = c.nrows();
    assert!(
        c.ncols() == n && sites_per_cell > 0 && n % sites_per_cell == 0,
        "lump_covariance: {n} x {} sites in cells of {sites_per_cell}",
        c.ncols()
    );
    let m = n / sites_per_cell;
    let s = sites_per_cell;
    Mat::from_fn(m, m, |a, b| {
        let mut t = 0.0;
        for i in a * s..(a + 1) * s {
            for j in b * s..(b + 1) * s {
                t += c[(i, j)];
            }
        }
        t
    })
}

/// The cell counts' means: sums of `sites_per_cell` consecutive site means.
///
/// # Panics
/// If the length is not a multiple of `sites_per_cell`.
#[track_caller]
pub fn lump_mean(mean: &[f64], sites_per_cell: usize) -> Vec<f64> {
    assert!(
        sites_per_cell > 0 && mean.len() % sites_per_cell == 0,
        "lump_mean: {} sites in cells of {sites_per_cell}",
        mean.len()
    );
    mean.chunks_exact(sites_per_cell)
        .map(|c| c.iter().sum())
        .collect()
}
