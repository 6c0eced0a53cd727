//! Exact references for the exclusion process and its fluctuating PDE.
//!
//! | what | function | source |
//! |---|---|---|
//! | open TASEP, finite `L`: current `Z_{L-1}/Z_L` and profile | [`tasep`], [`TasepPhase`] for `L -> infinity` | Derrida, Evans, Hakim, Pasquier, J. Phys. A 26 (1993) 1493 |
//! | open SSEP: linear profile, long-range covariance | [`ssep_profile`], [`ssep_covariance_closed`] | Spohn, J. Phys. A 16 (1983) 4275 |
//! | open SSEP: the closed second-moment equation on sites, solved | [`ssep_moments`], [`lump_covariance`] | module `ssep` |
//! | symmetric exclusion PDE: exact stationary covariance | [`symmetric_pde`] | module `pde` |
//! | ring with `N` particles: uniform (canonical Bernoulli) law, hypergeometric cells | [`ring_cells`] | |
//! | shock diffusion | [`shock_diffusion`] | Ferrari, Fontes, Probab. Theory Relat. Fields 99 (1994) 305; Belitsky, Schütz, Electron. J. Probab. 7 (2002) 11 |
//! | an `ExclusionSystem` (what `moments` answers): particles, continuum, symmetric hybrid | [`exclusion_moments`] | module `system`; the hybrid: module `hybrid` |
//! | any short open chain, `L <= 10`: the stationary law of the `2^L`-state generator | [`small_chain`] | test oracle |
//!
//! Conventions: sites of spacing 1; a particle hops right at rate `p`, left at rate `q`,
//! into an empty site; a reservoir of occupation `r` acts on its end site as an extra site
//! that is occupied with probability `r` (left: inject `p r_L`, remove `q (1 - r_L)`;
//! right: inject `q r_R`, remove `p (1 - r_R)`). TASEP (`q = 0`) then has
//! `alpha = p r_L`, `beta = p (1 - r_R)`.

mod closed;
mod hybrid;
mod pde;
mod small;
mod ssep;
mod system;
mod tasep;
#[cfg(test)]
mod tests;

pub use hybrid::{symmetric_hybrid, HYBRID_MAX_UNKNOWNS};
pub use pde::{symmetric_pde, SymmetricPde};
pub use small::{small_chain, ChainRates, SmallChain, SMALL_CHAIN_MAX};
pub use ssep::{
    lump_covariance, lump_mean, ssep_covariance_closed, ssep_moments, ssep_profile, SsepMoments,
};
pub use system::{exclusion_moments, ExclusionCase, ExclusionMoments, ExclusionSolver};
pub use tasep::{tasep, Tasep, TasepPhase};

/// The diffusion coefficient of a shock between Bernoulli occupations `r_L < r_R` in the
/// ASEP with `p > q` (Ferrari, Fontes 1994):
///
/// ```text
/// D_s = (p - q) [r_L (1 - r_L) + r_R (1 - r_R)] / (r_R - r_L) = lim Var X(t) / t,
/// ```
///
/// the variance of the shock position *per unit time* (not per `2t`). Its velocity is
/// [`shock_velocity`]. For `q / p = r_L (1 - r_R) / (r_R (1 - r_L))` the shock is a random
/// walk with rates `q r_R / r_L` (right) and `p r_L / r_R` (left) at all times (Belitsky,
/// Schütz 2002; their difference is the velocity, their sum `D_s`), so `Var X(t) = D_s t`
/// exactly; e.g. `p = 1`, `q = 1/16`, `r = 0.2 | 0.8`:
/// `D_s = 0.5`, no drift.
///
/// ```
/// use ar_theory::exclusion::{shock_diffusion, shock_velocity};
/// assert!((shock_diffusion(1.0, 1.0 / 16.0, 0.2, 0.8) - 0.5).abs() < 1e-15);
/// assert!(shock_velocity(1.0, 1.0 / 16.0, 0.2, 0.8).abs() < 1e-15);
/// ```
pub fn shock_diffusion(p: f64, q: f64, r_l: f64, r_r: f64) -> f64 {
    (p - q) * (r_l * (1.0 - r_l) + r_r * (1.0 - r_r)) / (r_r - r_l)
}

/// The velocity of that shock, `(p - q) (1 - r_L - r_R)` (mass conservation:
/// `(j_R - j_L) / (r_R - r_L)` with `j = (p - q) r (1 - r)`).
pub fn shock_velocity(p: f64, q: f64, r_l: f64, r_r: f64) -> f64 {
    (p - q) * (1.0 - r_l - r_r)
}

/// The exact cell moments of a ring of `cells * sites_per_cell` sites holding `particles`
/// particles in its stationary law (uniform over the configurations, for any `p`, `q`):
/// each cell's count is hypergeometric. Returns `(mean, variance, covariance between two
/// different cells)`:
///
/// ```text
/// mean = S N / L,   var = S rho (1 - rho) (L - S) / (L - 1),   cov = -var / (cells - 1),
/// ```
///
/// `rho = N / L` (the covariance is `0` for a single cell).
pub fn ring_cells(cells: usize, sites_per_cell: usize, particles: usize) -> (f64, f64, f64) {
    let (s, l) = (sites_per_cell as f64, (cells * sites_per_cell) as f64);
    let rho = particles as f64 / l;
    let var = if l > 1.0 {
        s * rho * (1.0 - rho) * (l - s) / (l - 1.0)
    } else {
        0.0
    };
    let cov = if cells > 1 {
        -var / (cells - 1) as f64
    } else {
        0.0
    };
    (s * rho, var, cov)
}
