//! The train model's system: platforms, trains and their checks.

use super::*;

/// A platform of the train model: fixed passenger number and velocity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Platform {
    /// Passengers on the platform (an integer count for the particle method).
    pub passengers: f64,
    /// Velocity carried by passengers leaving the platform.
    pub velocity: f64,
}

/// The generalized train model (docs/models.md): `trains` unit-spaced trains between two platforms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainSystem {
    /// Number of trains `M`.
    pub trains: usize,
    /// Mean time between jumps of one passenger, `tau`.
    pub tau: f64,
    /// Left platform (cell 0).
    pub left: Platform,
    /// Right platform (cell `M + 1`).
    pub right: Platform,
    /// Particle time step (statistics are taken at step ends).
    pub dt: f64,
    /// Methods and coupling (`scheme` must be explicit).
    pub layout: Layout,
}

impl TrainSystem {
    /// Directional jump rate per passenger across one face, `r = 1/(2 tau)`.
    pub fn rate(&self) -> f64 {
        0.5 / self.tau
    }

    /// `dt_max = tau` of the explicit continuum (`D = 1/(2 tau)`, `dx = 1`).
    pub fn dt_max(&self) -> f64 {
        self.tau
    }

    /// The continuum step `substeps * dt`.
    pub fn continuum_dt(&self) -> f64 {
        self.dt * self.layout.substeps as f64
    }

    /// Check every parameter once.
    ///
    /// # Errors
    /// A [`SystemError`] naming the config key and the limit.
    pub fn validate(&self) -> Result<(), SystemError> {
        if self.trains == 0 {
            return Err(SystemError::OutOfRange {
                param: Param::Cells,
                value: 0.0,
                limit: "must be at least 1",
            });
        }
        positive(Param::Tau, self.tau)?;
        non_negative(Param::LeftPassengers, self.left.passengers)?;
        non_negative(Param::RightPassengers, self.right.passengers)?;
        for (param, v) in [
            (Param::LeftVelocity, self.left.velocity),
            (Param::RightVelocity, self.right.velocity),
        ] {
            if !v.is_finite() {
                return Err(SystemError::OutOfRange {
                    param,
                    value: v,
                    limit: "must be finite",
                });
            }
        }
        if self.layout.particle == ParticleKind::Trains {
            for (param, n) in [
                (Param::LeftPassengers, self.left.passengers),
                (Param::RightPassengers, self.right.passengers),
            ] {
                if n.fract() != 0.0 {
                    return Err(SystemError::OutOfRange {
                        param,
                        value: n,
                        limit: "must be a whole number for the particle method",
                    });
                }
            }
        }
        positive(Param::Dt, self.dt)?;
        self.layout.validate(self.trains, Model::Train)?;
        if self.layout.continuum != ContinuumKind::None && self.continuum_dt() > self.dt_max() {
            return Err(SystemError::Unstable {
                bound: Bound::ExplicitTrain,
                dt: self.dt,
                step: self.continuum_dt(),
                step_max: self.dt_max(),
                lambda: self.continuum_dt() * self.rate(),
            });
        }
        Ok(())
    }
}
