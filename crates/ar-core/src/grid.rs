//! The 1-D finite-volume grid and the two numbers every diffusion method derives from it,
//! `lambda = D dt / dx^2` and `dt_max = dx^2 / (2 D)`.

use crate::CoreError;
use serde::{Deserialize, Serialize};

/// A uniform 1-D finite-volume grid on `[0, L]` (docs/models.md).
///
/// Cells are numbered `0..cells` in code (the article's `1..M`); cell `i` has centre
/// `(i + 1/2) dx`. Face `f = 0..=cells` lies at `x = f dx`; face `f` separates cells `f-1`
/// and `f`, and faces `0` and `cells` are the domain boundaries next to the reservoirs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    /// Number of cells `M`.
    pub cells: usize,
    /// Domain length `L`.
    pub length: f64,
}

impl Grid {
    /// A grid of `cells` cells over `[0, length]`.
    ///
    /// # Errors
    /// [`CoreError::NoCells`] for `cells == 0`, [`CoreError::BadLength`] for a length that is
    /// not positive and finite.
    pub fn new(cells: usize, length: f64) -> Result<Self, CoreError> {
        if cells == 0 {
            return Err(CoreError::NoCells(cells));
        }
        if !(length.is_finite() && length > 0.0) {
            return Err(CoreError::BadLength(length));
        }
        Ok(Self { cells, length })
    }

    /// Cell width `dx = L / M`.
    pub fn dx(&self) -> f64 {
        self.length / self.cells as f64
    }

    /// Centre of cell `i` (0-based): `(i + 1/2) dx`.
    pub fn centre(&self, i: usize) -> f64 {
        (i as f64 + 0.5) * self.dx()
    }

    /// The explicit scheme's stability bound `dt_max = dx^2 / (2 D)`.
    pub fn dt_max(&self, diffusion: f64) -> f64 {
        dt_max(diffusion, self.dx())
    }

    /// `lambda = D dt / dx^2`.
    pub fn lambda(&self, diffusion: f64, dt: f64) -> f64 {
        lambda(diffusion, dt, self.dx())
    }
}

/// `lambda = D dt / dx^2`, the one place it is computed (walkers, PDE blocks and grids
/// all call it, so every bound is checked against the same number).
pub fn lambda(diffusion: f64, dt: f64, dx: f64) -> f64 {
    diffusion * dt / (dx * dx)
}

/// The explicit scheme's stability bound `dt_max = dx^2 / (2 D)` (`lambda = 1/2`).
pub fn dt_max(diffusion: f64, dx: f64) -> f64 {
    dx * dx / (2.0 * diffusion)
}

/// Whether the explicit scheme with linear decay at rate `degradation` (`-k2 rho` taken at
/// the old level) is stable at step `dt`: its most negative eigenvalue is
/// `1 - 4 lambda - k2 dt`, which must not pass `-1`, so `4 lambda + k2 dt <= 2`.
/// Without decay this is `lambda <= 1/2`, the bound of [`dt_max`].
pub fn explicit_stable(diffusion: f64, dx: f64, degradation: f64, dt: f64) -> bool {
    4.0 * lambda(diffusion, dt, dx) + degradation * dt <= 2.0
}

/// The largest step [`explicit_stable`] allows: `2 / (4 D / dx^2 + k2)`.
pub fn dt_max_decay(diffusion: f64, dx: f64, degradation: f64) -> f64 {
    2.0 / (4.0 * diffusion / (dx * dx) + degradation)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_grids() {
        assert_eq!(Grid::new(0, 1.0), Err(CoreError::NoCells(0)));
        assert!(Grid::new(3, f64::NAN).is_err());
        assert!(Grid::new(3, -1.0).is_err());
    }

    #[test]
    fn geometry() {
        let g = Grid::new(20, 1.0).unwrap();
        assert!((g.centre(0) - 0.025).abs() < 1e-15);
        assert!((g.dt_max(1.0) - 0.00125).abs() < 1e-15);
        assert!((g.lambda(1.0, 0.00125 / 20.0) - 0.025).abs() < 1e-12);
    }
}
