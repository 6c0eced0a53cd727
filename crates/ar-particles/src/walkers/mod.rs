//! What both walker methods share: their parameters and the cached samplers of the hot
//! loops.

mod btrs;
mod params;
mod reactions;
mod sampler;

pub use params::WalkerParams;
pub(crate) use reactions::ReactionSamplers;
pub(crate) use sampler::{heads, BinomialTable, FillSampler};

#[cfg(test)]
pub(crate) mod chi2;
#[cfg(test)]
mod gaussian_tests;
#[cfg(test)]
mod lattice_tests;
#[cfg(test)]
mod props;
#[cfg(test)]
mod reaction_tests;

/// Density `N / dx` of the end cell on `side`, computed as `N * (1/dx)` like
/// [`write_densities`] (the coupler's ghost cell must see the very value it observes).
pub(crate) fn end_density(counts: &[u64], dx: f64, side: ar_core::Side) -> f64 {
    let n = match side {
        ar_core::Side::Left => counts[0],
        ar_core::Side::Right => counts[counts.len() - 1],
    };
    n as f64 * (1.0 / dx)
}

/// Cell densities `N_i * (1/dx)` into `out[..counts.len()]`.
pub(crate) fn write_densities(counts: &[u64], dx: f64, out: &mut [f64]) {
    let inv = 1.0 / dx;
    for (o, &n) in out[..counts.len()].iter_mut().zip(counts) {
        *o = n as f64 * inv;
    }
}
