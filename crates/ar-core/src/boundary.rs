//! Outer boundaries of a diffusion domain and the linear reaction network.
//!
//! - [`Boundary`]: what lies beyond one end of the domain: a reservoir (the Dirichlet
//!   data of docs/models.md), a wall (no flux) or the other end (periodic).
//! - [`Reactions`]: `0 -> A` at rate `k1` per unit length and `A -> 0` at rate `k2` per
//!   particle, with the per-step probabilities and means the methods draw from.

use serde::{Deserialize, Serialize};

/// What lies beyond one end of the domain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Boundary {
    /// A reservoir cell of fixed density one `dx` outside the end (the default).
    #[default]
    Reservoir,
    /// No flux through the end face: walkers are reflected, the PDE has neither a Fick
    /// flux nor noise on that face.
    Wall,
    /// The end face joins the other end: cell `M - 1`'s right neighbour is cell `0`.
    /// Both ends or neither.
    Periodic,
}

impl Boundary {
    /// The config name (`"reservoir"`, `"wall"`, `"periodic"`).
    pub fn name(&self) -> &'static str {
        match self {
            Boundary::Reservoir => "reservoir",
            Boundary::Wall => "wall",
            Boundary::Periodic => "periodic",
        }
    }
}

/// The linear reactions `0 -> A` (rate `creation = k1` per unit length per unit time) and
/// `A -> 0` (rate `degradation = k2` per particle). The default is no reactions.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Reactions {
    /// `k1`: particles created per unit length per unit time.
    pub creation: f64,
    /// `k2`: the death rate of each particle.
    pub degradation: f64,
}

impl Reactions {
    /// No reactions.
    pub const NONE: Reactions = Reactions {
        creation: 0.0,
        degradation: 0.0,
    };

    /// Whether either rate is non-zero.
    pub fn is_active(&self) -> bool {
        self.creation != 0.0 || self.degradation != 0.0
    }

    /// The probability that a particle dies during a step of `dt`: `1 - exp(-k2 dt)`
    /// (computed as `-expm1(-k2 dt)`, exact for small rates).
    pub fn death_probability(&self, dt: f64) -> f64 {
        -(-self.degradation * dt).exp_m1()
    }

    /// The mean number of particles created in a cell of width `dx` during `dt`:
    /// `k1 dx dt`.
    pub fn births(&self, dx: f64, dt: f64) -> f64 {
        self.creation * dx * dt
    }

    /// The stationary uniform density `k1 / k2` of a domain without reservoirs (`None`
    /// without degradation).
    pub fn equilibrium_density(&self) -> Option<f64> {
        (self.degradation > 0.0).then(|| self.creation / self.degradation)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn per_step_probabilities() {
        let r = Reactions {
            creation: 2.0,
            degradation: 0.5,
        };
        assert!(r.is_active());
        assert!(!Reactions::NONE.is_active());
        assert!((r.death_probability(0.1) - (1.0 - (-0.05f64).exp())).abs() < 1e-16);
        assert_eq!(Reactions::NONE.death_probability(1.0), 0.0);
        assert!((r.births(0.05, 0.1) - 0.01).abs() < 1e-16);
        assert_eq!(r.equilibrium_density(), Some(4.0));
        assert_eq!(Reactions::NONE.equilibrium_density(), None);
    }
}
