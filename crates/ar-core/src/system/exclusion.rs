//! The exclusion-process system (`physics.model = "exclusion"`): cells of `S` lattice sites
//! of spacing `a = 1` (so `dx = S`), ASEP hop rates `p` (right) and `q` (left), Bernoulli
//! reservoirs of occupations `r_L`, `r_R` or a ring.

use super::{
    positive, Bound, Conflict, ContinuumKind, Coupling, Layout, Model, Param, Scheme, SystemError,
};
use crate::Fill;
use serde::{Deserialize, Serialize};

/// The initial state of an exclusion run: every site an independent Bernoulli draw of its
/// cell's occupation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ExclusionStart {
    /// The occupation linear between the reservoirs (cell `i` at `(i + 1) / (M + 1)` of the
    /// way), or `initial_density` everywhere when that is given (a ring needs it).
    #[default]
    Profile,
    /// A Bernoulli step (the shock measurement): `left_density` in the cells left of the
    /// domain centre, `right_density` in the others.
    Step,
}

/// An exclusion system (ASEP on sites and its fluctuating PDE).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExclusionSystem {
    /// Number of cells `M`.
    pub cells: usize,
    /// Sites per cell `S` (`dx = S`).
    pub sites_per_cell: usize,
    /// Right hop rate `p`.
    pub right_rate: f64,
    /// Left hop rate `q`.
    pub left_rate: f64,
    /// Occupation `r_L` of the left reservoir (in `[0, 1]`; not read on a ring).
    pub left_density: f64,
    /// Occupation `r_R` of the right reservoir.
    pub right_density: f64,
    /// The step `dt` (particles and continuum alike).
    pub dt: f64,
    /// Methods (`scheme` explicit, `coupling` particles-first, no `noisy_faces`).
    pub layout: Layout,
    /// A ring instead of two reservoirs.
    #[serde(default)]
    pub periodic: bool,
    /// Uniform initial occupation (required on a ring; optional otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_density: Option<f64>,
    /// The initial profile.
    #[serde(default)]
    pub start: ExclusionStart,
}

fn occupation(param: Param, value: f64) -> Result<(), SystemError> {
    if value.is_finite() && (0.0..=1.0).contains(&value) {
        Ok(())
    } else {
        Err(SystemError::OutOfRange {
            param,
            value,
            limit: "must lie in [0, 1] (an occupation fraction)",
        })
    }
}

impl ExclusionSystem {
    /// `D = (p + q) / 2`.
    pub fn diffusion(&self) -> f64 {
        0.5 * (self.right_rate + self.left_rate)
    }

    /// `dx = S` (site spacing 1).
    pub fn dx(&self) -> f64 {
        self.sites_per_cell as f64
    }

    /// `lambda = D dt / dx^2`.
    pub fn lambda(&self) -> f64 {
        self.diffusion() * self.dt / (self.dx() * self.dx())
    }

    /// Is the process symmetric (`p = q`)?
    pub fn is_symmetric(&self) -> bool {
        self.right_rate == self.left_rate
    }

    /// The explicit exclusion PDE's stability bounds `(dx^2 / (2D), 2D / ((p - q)(1 + 2/(3S)))^2)`
    /// (the second infinite for `p = q`).
    pub fn dt_bounds(&self) -> (f64, f64) {
        let d = self.diffusion();
        let v = (self.right_rate - self.left_rate).abs();
        let dx = self.dx();
        let advective = if v == 0.0 {
            f64::INFINITY
        } else {
            let w = v * (1.0 + 2.0 / (3.0 * dx));
            2.0 * d / (w * w)
        };
        (dx * dx / (2.0 * d), advective)
    }

    /// The largest stable continuum step, the smaller of [`Self::dt_bounds`].
    pub fn dt_max(&self) -> f64 {
        let (a, b) = self.dt_bounds();
        a.min(b)
    }

    /// The initial occupation of every cell ([`ExclusionStart`]).
    pub fn initial_profile(&self) -> Vec<f64> {
        let m = self.cells;
        match (self.start, self.initial_density) {
            (ExclusionStart::Step, _) => (0..m)
                .map(|i| {
                    if 2 * i < m {
                        self.left_density
                    } else {
                        self.right_density
                    }
                })
                .collect(),
            (ExclusionStart::Profile, Some(u)) => vec![u; m],
            (ExclusionStart::Profile, None) => (0..m)
                .map(|i| {
                    let t = (i + 1) as f64 / (m + 1) as f64;
                    self.left_density + t * (self.right_density - self.left_density)
                })
                .collect(),
        }
    }

    /// Check every parameter once.
    ///
    /// # Errors
    /// A [`SystemError`] naming the config key and the limit.
    pub fn validate(&self) -> Result<(), SystemError> {
        if self.cells == 0 {
            return Err(SystemError::OutOfRange {
                param: Param::Cells,
                value: 0.0,
                limit: "must be at least 1",
            });
        }
        if self.sites_per_cell == 0 {
            return Err(SystemError::OutOfRange {
                param: Param::SitesPerCell,
                value: 0.0,
                limit: "must be at least 1",
            });
        }
        for (param, v) in [
            (Param::RightRate, self.right_rate),
            (Param::LeftRate, self.left_rate),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SystemError::OutOfRange {
                    param,
                    value: v,
                    limit: "must be non-negative and finite",
                });
            }
        }
        if self.right_rate + self.left_rate <= 0.0 {
            return Err(SystemError::OutOfRange {
                param: Param::RightRate,
                value: self.right_rate,
                limit: "and physics.left_rate are both zero: no particle could move",
            });
        }
        occupation(Param::LeftDensity, self.left_density)?;
        occupation(Param::RightDensity, self.right_density)?;
        if let Some(u) = self.initial_density {
            occupation(Param::InitialDensity, u)?;
        }
        positive(Param::Dt, self.dt)?;
        let l = &self.layout;
        l.validate(self.cells, Model::Exclusion)?;
        let bad = |c: Conflict| Err(SystemError::Inconsistent(c));
        if l.scheme != Scheme::Explicit {
            return bad(Conflict::ExclusionCrankNicolson);
        }
        if l.coupling != Coupling::ParticlesFirst {
            return bad(Conflict::ExclusionCoupling);
        }
        if l.noisy_faces.is_some() {
            return bad(Conflict::ExclusionNoisyFaces);
        }
        if l.handshake != Fill::Poisson || l.reservoir != Fill::Poisson {
            return bad(Conflict::ExclusionFills);
        }
        if self.periodic {
            if self.initial_density.is_none() {
                return Err(SystemError::Missing {
                    param: Param::InitialDensity,
                    reason: "a periodic exclusion domain has no reservoir to fix its occupation",
                });
            }
            if self.start == ExclusionStart::Step {
                return bad(Conflict::RingShock);
            }
        }
        if self.start == ExclusionStart::Step && self.initial_density.is_some() {
            return bad(Conflict::ShockWithInitialDensity);
        }
        if l.continuum != ContinuumKind::None && self.dt > self.dt_max() {
            return Err(SystemError::Unstable {
                bound: Bound::ExplicitExclusion,
                dt: self.dt,
                step: self.dt,
                step_max: self.dt_max(),
                lambda: self.lambda(),
            });
        }
        Ok(())
    }
}
