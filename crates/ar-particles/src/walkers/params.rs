use crate::ParticleError;
use ar_core::{Boundary, Fill, Reactions};
use serde::{Deserialize, Serialize};

/// Parameters of a walker block (Gaussian or lattice walkers): `cells` cells of width `dx`,
/// diffusion coefficient `D`, step `dt`, what lies beyond each end face (a reservoir or
/// handshake cell with its fill rule, a wall, or the other end of a ring), and the linear
/// reactions that act after the hops.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WalkerParams {
    /// Number of cells of the block.
    pub cells: usize,
    /// Cell width `dx`.
    pub dx: f64,
    /// Diffusion coefficient `D`.
    pub diffusion: f64,
    /// Time step `dt`.
    pub dt: f64,
    /// Fill rule of the reservoir beyond the left end face.
    pub left_fill: Fill,
    /// Fill rule of the reservoir beyond the right end face.
    pub right_fill: Fill,
    /// Beyond the left end face: a reservoir (or handshake cell, refilled every step by
    /// `left_fill`), a wall (walkers are reflected), or periodic (with `right_boundary`
    /// periodic too: the block is a ring).
    #[serde(default)]
    pub left_boundary: Boundary,
    /// Beyond the right end face.
    #[serde(default)]
    pub right_boundary: Boundary,
    /// Deaths and births after the hops.
    #[serde(default)]
    pub reactions: Reactions,
}

impl Default for WalkerParams {
    /// The article's cell: 20 cells on `[0, 1]`, `D = 1`, `dt = dt_max / 20`
    /// (`lambda = 0.025`), Poisson reservoirs.
    fn default() -> Self {
        let dx = 0.05;
        Self {
            cells: 20,
            dx,
            diffusion: 1.0,
            dt: 0.025 * dx * dx,
            left_fill: Fill::Poisson,
            right_fill: Fill::Poisson,
            left_boundary: Boundary::Reservoir,
            right_boundary: Boundary::Reservoir,
            reactions: Reactions::NONE,
        }
    }
}

fn positive(key: &'static str, value: f64) -> Result<(), ParticleError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ParticleError::OutOfRange {
            key,
            value,
            limit: "must be positive and finite".into(),
        })
    }
}

impl WalkerParams {
    /// `lambda = D dt / dx^2`, the hop probability of a lattice walker.
    pub fn lambda(&self) -> f64 {
        ar_core::grid::lambda(self.diffusion, self.dt, self.dx)
    }

    /// `sigma = sqrt(2 D dt)`, the standard deviation of one Gaussian step.
    pub fn sigma(&self) -> f64 {
        (2.0 * self.diffusion * self.dt).sqrt()
    }

    /// The block length `cells dx`.
    pub fn length(&self) -> f64 {
        self.cells as f64 * self.dx
    }

    /// Whether the block is a ring (both ends periodic).
    pub fn is_ring(&self) -> bool {
        self.left_boundary == Boundary::Periodic
    }

    /// Whether the end on the left (`0`) or right (`1`) is a reservoir refilled every step.
    pub fn is_open(&self, side: usize) -> bool {
        [self.left_boundary, self.right_boundary][side] == Boundary::Reservoir
    }

    /// Checks shared by both methods: at least one cell; `dx`, `D`, `dt` positive and
    /// finite; `lambda` finite; periodic at both ends or neither; reaction rates
    /// non-negative and finite.
    pub(crate) fn validate(&self) -> Result<(), ParticleError> {
        if self.cells == 0 {
            return Err(ParticleError::OutOfRange {
                key: "cells",
                value: 0.0,
                limit: "must be at least 1".into(),
            });
        }
        positive("dx", self.dx)?;
        positive("diffusion", self.diffusion)?;
        positive("dt", self.dt)?;
        let lambda = self.lambda();
        if !(lambda.is_finite() && self.length().is_finite()) {
            return Err(ParticleError::OutOfRange {
                key: "dt",
                value: self.dt,
                limit: format!("gives a non-finite lambda = D dt / dx^2 = {lambda}"),
            });
        }
        if (self.left_boundary == Boundary::Periodic) != (self.right_boundary == Boundary::Periodic)
        {
            return Err(ParticleError::Periodic);
        }
        for (key, value) in [
            ("creation_rate", self.reactions.creation),
            ("degradation_rate", self.reactions.degradation),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ParticleError::OutOfRange {
                    key,
                    value,
                    limit: "must be non-negative and finite".into(),
                });
            }
        }
        Ok(())
    }

    /// Validate the initial densities (one per cell, finite and `>= 0`).
    ///
    /// # Panics
    /// If `density.len() != self.cells`.
    #[track_caller]
    pub(crate) fn validate_density(&self, density: &[f64]) -> Result<(), ParticleError> {
        assert_eq!(
            density.len(),
            self.cells,
            "initial density has {} entries for {} cells",
            density.len(),
            self.cells
        );
        match density.iter().position(|&r| !(r.is_finite() && r >= 0.0)) {
            Some(cell) => Err(ParticleError::InitialDensity {
                cell,
                value: density[cell],
            }),
            None => Ok(()),
        }
    }
}
