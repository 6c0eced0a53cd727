//! The parameters of an exclusion-PDE block ([`ExclusionPdeParams`]), the drift's face
//! value ([`DriftFlux`]), the stability bounds and the validation.

use crate::SpdeError;
use serde::{Deserialize, Serialize};

/// The face value of the drift `v u (1 - u)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DriftFlux {
    /// The central energy-conserving face value with its `1/S` mean correction,
    /// [`drift_mobility`](super::drift_mobility) (the default): no numerical diffusion. Stable for
    /// `dt <= min(dx^2 / (2D), 2D / ((p - q)(1 + 2/(3S)))^2)`.
    #[default]
    Central,
    /// Godunov's flux of `v u (1 - u)` (clamped `u`): the exact Riemann flux between the
    /// two cells, monotone, with numerical diffusion of order `|v (1 - 2u)| dx / 2`. Stable
    /// for `dt <= dx^2 / (2D + |p - q| dx)`. The noise still uses the central mobility.
    Godunov,
}

/// Parameters of an exclusion-PDE block.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExclusionPdeParams {
    /// Number of cells.
    pub cells: usize,
    /// Sites per cell `S` (`dx = S`).
    pub sites_per_cell: usize,
    /// Right hop rate `p`.
    pub right_rate: f64,
    /// Left hop rate `q`.
    pub left_rate: f64,
    /// The continuum step `dt`.
    pub dt: f64,
    /// Noise flag of every local face `0..=cells` (length `cells + 1`). An end face whose
    /// edge is a Transfer never carries noise; on a ring face `cells` is face `0`.
    pub noisy: Vec<bool>,
    /// A ring instead of an open block.
    pub periodic: bool,
    /// The face value of the drift.
    #[serde(default)]
    pub drift: DriftFlux,
}

impl ExclusionPdeParams {
    /// An open block, every face noisy.
    pub fn stochastic(cells: usize, sites_per_cell: usize, p: f64, q: f64, dt: f64) -> Self {
        Self {
            cells,
            sites_per_cell,
            right_rate: p,
            left_rate: q,
            dt,
            noisy: vec![true; cells + 1],
            periodic: false,
            drift: DriftFlux::Central,
        }
    }

    /// An open block without noise.
    pub fn deterministic(cells: usize, sites_per_cell: usize, p: f64, q: f64, dt: f64) -> Self {
        Self {
            noisy: vec![false; cells + 1],
            ..Self::stochastic(cells, sites_per_cell, p, q, dt)
        }
    }

    /// `D = (p + q) / 2`.
    pub fn diffusion(&self) -> f64 {
        0.5 * (self.right_rate + self.left_rate)
    }

    /// `dx = S`.
    pub fn dx(&self) -> f64 {
        self.sites_per_cell as f64
    }

    /// `lambda = D dt / dx^2`.
    pub fn lambda(&self) -> f64 {
        self.diffusion() * self.dt / (self.dx() * self.dx())
    }

    /// The two stability bounds `(dx^2 / (2D), advective)`: central drift
    /// `2D / ((p - q)(1 + 2/(3S)))^2`, Godunov drift `dx^2 / (2D + |p - q| dx)`; infinite
    /// for `p = q`.
    pub fn dt_bounds(&self) -> (f64, f64) {
        let d = self.diffusion();
        let v = (self.right_rate - self.left_rate).abs();
        let dx = self.dx();
        let advective = if v == 0.0 {
            f64::INFINITY
        } else {
            match self.drift {
                DriftFlux::Central => {
                    let w = v * (1.0 + 2.0 / (3.0 * dx));
                    2.0 * d / (w * w)
                }
                DriftFlux::Godunov => dx * dx / (2.0 * d + v * dx),
            }
        };
        (dx * dx / (2.0 * d), advective)
    }

    /// The largest stable step, the smaller of [`Self::dt_bounds`].
    pub fn dt_max(&self) -> f64 {
        let (a, b) = self.dt_bounds();
        a.min(b)
    }

    /// Check every parameter once.
    ///
    /// # Errors
    /// [`SpdeError::NoCells`]; [`SpdeError::NotPositive`] for no sites per cell, both rates
    /// zero, or a `dt` that is not positive and finite; [`SpdeError::NegativeRate`];
    /// [`SpdeError::ExclusionUnstable`] above [`Self::dt_max`];
    /// [`SpdeError::NoiseMaskLength`] unless `noisy.len() == cells + 1`.
    pub fn validate(&self) -> Result<(), SpdeError> {
        if self.cells == 0 {
            return Err(SpdeError::NoCells);
        }
        if self.sites_per_cell == 0 {
            return Err(SpdeError::NotPositive {
                key: "sites_per_cell",
                value: 0.0,
            });
        }
        for (key, value) in [
            ("right_rate", self.right_rate),
            ("left_rate", self.left_rate),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(SpdeError::NegativeRate { key, value });
            }
        }
        if self.right_rate + self.left_rate <= 0.0 {
            return Err(SpdeError::NotPositive {
                key: "right_rate + left_rate",
                value: 0.0,
            });
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(SpdeError::NotPositive {
                key: "dt",
                value: self.dt,
            });
        }
        let (diffusive, advective) = self.dt_bounds();
        let dt_max = diffusive.min(advective);
        if self.dt > dt_max {
            return Err(SpdeError::ExclusionUnstable {
                dt: self.dt,
                dt_max,
                diffusive,
                advective,
            });
        }
        if self.noisy.len() != self.cells + 1 {
            return Err(SpdeError::NoiseMaskLength {
                cells: self.cells,
                got: self.noisy.len(),
            });
        }
        Ok(())
    }
}
