//! What both walker methods share: their parameters and the cached samplers of the hot
//! loops.

mod btrs;
mod params;
mod sampler;

pub use params::WalkerParams;
pub(crate) use sampler::{heads, BinomialTable, FillSampler};

#[cfg(test)]
mod chi2;
#[cfg(test)]
mod gaussian_tests;
#[cfg(test)]
mod lattice_tests;
#[cfg(test)]
mod props;
