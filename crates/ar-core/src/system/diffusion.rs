//! The linear-diffusion system and its checks.

use super::*;

/// A linear-diffusion system: reservoirs of fixed density, walls or a ring at the ends, and
/// linear reactions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiffusionSystem {
    /// The grid.
    pub grid: Grid,
    /// Diffusion coefficient `D`.
    pub diffusion: f64,
    /// Left reservoir density `rho_L`.
    pub left_density: f64,
    /// Right reservoir density `rho_R`.
    pub right_density: f64,
    /// Particle time step (the continuum steps `substeps * dt`).
    pub dt: f64,
    /// Methods and coupling.
    pub layout: Layout,
    /// What lies beyond the left and right ends (default two reservoirs). The
    /// density of a non-reservoir end is not read.
    #[serde(default, skip_serializing_if = "two_reservoirs")]
    pub boundaries: [Boundary; 2],
    /// Uniform initial density: required where no reservoir and no degradation fix the
    /// mass; otherwise optional (the start is then the linear profile between two
    /// reservoirs, see [`DiffusionSystem::initial_profile`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_density: Option<f64>,
    /// The linear reactions `0 -> A`, `A -> 0` (default none).
    #[serde(default, skip_serializing_if = "no_reactions")]
    pub reactions: Reactions,
}

fn two_reservoirs(b: &[Boundary; 2]) -> bool {
    *b == [Boundary::Reservoir; 2]
}

fn no_reactions(r: &Reactions) -> bool {
    !r.is_active()
}

impl DiffusionSystem {
    /// Whether the domain is a ring (both ends periodic).
    pub fn is_periodic(&self) -> bool {
        self.boundaries == [Boundary::Periodic; 2]
    }

    /// Whether end `side` (0 left, 1 right) is a reservoir.
    pub fn has_reservoir(&self, side: usize) -> bool {
        self.boundaries[side] == Boundary::Reservoir
    }

    /// A closed system: no reservoir and no reactions, so the total mass is conserved
    /// exactly and the stationary law is conditional on it.
    pub fn is_closed(&self) -> bool {
        !self.has_reservoir(0) && !self.has_reservoir(1) && !self.reactions.is_active()
    }

    /// The density profile a run starts from: `initial_density` everywhere when given;
    /// else the linear profile between two reservoirs ([`DiffusionSystem::linear_profile`]);
    /// else the density of the one reservoir; else the reactions' `k1 / k2`.
    pub fn initial_profile(&self) -> Vec<f64> {
        let m = self.grid.cells;
        if let Some(rho) = self.initial_density {
            return vec![rho; m];
        }
        match (self.has_reservoir(0), self.has_reservoir(1)) {
            (true, true) => self.linear_profile(),
            (true, false) => vec![self.left_density; m],
            (false, true) => vec![self.right_density; m],
            (false, false) => vec![self.reactions.equilibrium_density().unwrap_or(0.0); m],
        }
    }

    /// The walkers per cell of a closed system's exact uniform start, `initial_density dx`
    /// rounded (validation checks that it is whole to `1e-9`).
    pub fn initial_walkers(&self) -> Option<u64> {
        let rho = self.initial_density?;
        Some((rho * self.grid.dx()).round() as u64)
    }

    /// `lambda = D dt / dx^2` of the particle step.
    pub fn lambda(&self) -> f64 {
        self.grid.lambda(self.diffusion, self.dt)
    }

    /// The continuum step `substeps * dt`.
    pub fn continuum_dt(&self) -> f64 {
        self.dt * self.layout.substeps as f64
    }

    /// The linear steady profile `rho(x_i)` between the reservoirs (reservoir cells one
    /// `dx` outside the first and last cells, docs/models.md).
    pub fn linear_profile(&self) -> Vec<f64> {
        let m = self.grid.cells;
        (0..m)
            .map(|i| {
                let t = (i + 1) as f64 / (m + 1) as f64;
                self.left_density + t * (self.right_density - self.left_density)
            })
            .collect()
    }

    /// Check every parameter once.
    ///
    /// # Errors
    /// A [`SystemError`] naming the config key and the limit.
    pub fn validate(&self) -> Result<(), SystemError> {
        positive(Param::Diffusion, self.diffusion)?;
        non_negative(Param::LeftDensity, self.left_density)?;
        non_negative(Param::RightDensity, self.right_density)?;
        positive(Param::Dt, self.dt)?;
        self.validate_ends()?;
        let l = &self.layout;
        l.validate(self.grid.cells, Model::Diffusion)?;
        let dt_max = self.grid.dt_max(self.diffusion);
        if l.particle == ParticleKind::LatticeWalkers && self.lambda() > 0.5 {
            return Err(SystemError::Unstable {
                bound: Bound::LatticeWalkers,
                dt: self.dt,
                step: self.dt,
                step_max: dt_max,
                lambda: self.lambda(),
            });
        }
        if l.continuum != ContinuumKind::None && l.scheme == Scheme::Explicit {
            let lc = self.grid.lambda(self.diffusion, self.continuum_dt());
            if lc > 0.5 {
                return Err(SystemError::Unstable {
                    bound: Bound::ExplicitDiffusion,
                    dt: self.dt,
                    step: self.continuum_dt(),
                    step_max: dt_max,
                    lambda: lc,
                });
            }
            let (dx, k2) = (self.grid.dx(), self.reactions.degradation);
            if !crate::grid::explicit_stable(self.diffusion, dx, k2, self.continuum_dt()) {
                return Err(SystemError::Unstable {
                    bound: Bound::ExplicitDecay,
                    dt: self.dt,
                    step: self.continuum_dt(),
                    step_max: crate::grid::dt_max_decay(self.diffusion, dx, k2),
                    lambda: lc,
                });
            }
        }
        Ok(())
    }

    /// The checks of the ends, the reaction rates and the initial density.
    fn validate_ends(&self) -> Result<(), SystemError> {
        let [bl, br] = self.boundaries;
        if (bl == Boundary::Periodic) != (br == Boundary::Periodic) {
            return Err(Conflict::PeriodicOneEnd {
                left: bl,
                right: br,
            }
            .into());
        }
        non_negative(Param::CreationRate, self.reactions.creation)?;
        non_negative(Param::DegradationRate, self.reactions.degradation)?;
        if self.layout.coupling == Coupling::ImplicitReflux && self.layout.is_hybrid() {
            if self.is_periodic() {
                return Err(Conflict::RingImplicitReflux.into());
            }
            if self.layout.scheme == Scheme::CrankNicolson && self.reactions.degradation > 0.0 {
                return Err(Conflict::ImplicitRefluxCrankNicolsonDecay.into());
            }
        }
        if self.is_periodic() && self.layout.noisy_faces.is_some() {
            return Err(Conflict::RingNoisyFaces.into());
        }
        match self.initial_density {
            Some(rho) => non_negative(Param::InitialDensity, rho)?,
            None if !self.has_reservoir(0)
                && !self.has_reservoir(1)
                && self.reactions.degradation == 0.0 =>
            {
                return Err(SystemError::Missing {
                    param: Param::InitialDensity,
                    reason: "no reservoir and no degradation fix the mass",
                })
            }
            None => {}
        }
        if self.is_closed() && self.layout.particle != ParticleKind::None {
            let rho = self.initial_density.unwrap_or(0.0);
            let n = rho * self.grid.dx();
            if (n - n.round()).abs() > 1e-9 * n.max(1.0) {
                return Err(SystemError::OutOfRange {
                    param: Param::InitialDensity,
                    value: rho,
                    limit: "must give a whole number of walkers per cell (initial_density * dx) in a closed system",
                });
            }
        }
        Ok(())
    }
}
