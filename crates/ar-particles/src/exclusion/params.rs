//! The parameters of an exclusion block ([`ExclusionParams`]), its ends and boundary, and
//! their validation.

use crate::ParticleError;
use serde::{Deserialize, Serialize};

/// What lies beyond one end of an open exclusion block.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SiteEnd {
    /// A memoryless Bernoulli reservoir site of the occupation passed for that end (an
    /// outer reservoir, or the handshake at its thinnest).
    #[default]
    Reservoir,
    /// A ghost cell of `S` sites filled with Bernoulli draws of the occupation passed for
    /// that end at the start of every step, simulated with the block, discarded at its end;
    /// beyond it a reservoir of the same occupation (the handshake of a hybrid).
    Ghost,
}

/// The boundary of an exclusion block.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ExclusionBoundary {
    /// An open chain with the given ends.
    Open {
        /// Beyond the first site.
        left: SiteEnd,
        /// Beyond the last site.
        right: SiteEnd,
    },
    /// A ring.
    Periodic,
}

impl Default for ExclusionBoundary {
    /// Open, reservoirs at both ends.
    fn default() -> Self {
        ExclusionBoundary::Open {
            left: SiteEnd::Reservoir,
            right: SiteEnd::Reservoir,
        }
    }
}

/// Parameters of an exclusion block: `cells` cells of `sites_per_cell` sites, hop rates `p`
/// (right) and `q` (left), step `dt`, boundary.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ExclusionParams {
    /// Number of cells.
    pub cells: usize,
    /// Sites per cell `S` (the cell width `dx = S` in site units).
    pub sites_per_cell: usize,
    /// Right hop rate `p`.
    pub right_rate: f64,
    /// Left hop rate `q`.
    pub left_rate: f64,
    /// Step `dt`.
    pub dt: f64,
    /// Ends or ring.
    pub boundary: ExclusionBoundary,
}

impl Default for ExclusionParams {
    /// 64 cells of 32 sites, TASEP (`p = 1`, `q = 0`), `dt = 1`, reservoirs at both ends.
    fn default() -> Self {
        Self {
            cells: 64,
            sites_per_cell: 32,
            right_rate: 1.0,
            left_rate: 0.0,
            dt: 1.0,
            boundary: ExclusionBoundary::default(),
        }
    }
}

/// Largest expected number of attempts per step (`(p + q) n dt`): far beyond any run, and
/// within the Poisson sampler's range.
const MAX_ATTEMPTS_PER_STEP: f64 = 1e15;

impl ExclusionParams {
    /// Sites of the block, `cells S`.
    pub fn sites(&self) -> usize {
        self.cells * self.sites_per_cell
    }

    /// `D = (p + q) / 2`, the diffusion coefficient of the symmetric part.
    pub fn diffusion(&self) -> f64 {
        0.5 * (self.right_rate + self.left_rate)
    }

    /// Sites that an attempt can pick: the block, ghosts and reservoir sites (open), or the
    /// ring.
    pub fn choosable_sites(&self) -> usize {
        match self.boundary {
            ExclusionBoundary::Periodic => self.sites(),
            ExclusionBoundary::Open { left, right } => {
                let ghost = |e| usize::from(e == SiteEnd::Ghost) * self.sites_per_cell;
                self.sites() + 2 + ghost(left) + ghost(right)
            }
        }
    }

    /// Check every parameter once.
    ///
    /// # Errors
    /// [`ParticleError::OutOfRange`] naming the parameter: no cells or no sites per cell, a rate
    /// that is negative or not finite, both rates zero, a `dt` that is not positive and
    /// finite, or more than `1e15` expected attempts per step.
    pub fn validate(&self) -> Result<(), ParticleError> {
        let out = |key: &'static str, value: f64, limit: &str| {
            Err(ParticleError::OutOfRange {
                key,
                value,
                limit: limit.into(),
            })
        };
        if self.cells == 0 {
            return out("cells", 0.0, "must be at least 1");
        }
        if self.sites_per_cell == 0 {
            return out("sites_per_cell", 0.0, "must be at least 1");
        }
        for (key, v) in [
            ("right_rate", self.right_rate),
            ("left_rate", self.left_rate),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return out(key, v, "must be non-negative and finite");
            }
        }
        if self.right_rate + self.left_rate <= 0.0 {
            return out(
                "right_rate",
                self.right_rate,
                "and left_rate are both zero: no particle could move",
            );
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return out("dt", self.dt, "must be positive and finite");
        }
        let n = self.choosable_sites() as f64;
        let mean = (self.right_rate + self.left_rate) * n * self.dt;
        if mean.is_nan() || mean > MAX_ATTEMPTS_PER_STEP {
            return out(
                "dt",
                self.dt,
                &format!("gives (p + q) sites dt = {mean:e} attempts per step, more than 1e15"),
            );
        }
        Ok(())
    }
}
