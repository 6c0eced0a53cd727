//! Validated descriptions of a whole system: what the CLI reads from a config, what the
//! coupler builds a simulation from, and what `ar-theory` builds the exact moments from.
//!
//! Keeping one description in the shared crate lets the simulators and the theory agree on
//! every parameter without depending on each other. [`DiffusionSystem::validate`] and
//! [`TrainSystem::validate`] check everything once; errors name the [`Param`] and the
//! limit, and a front end maps the parameter to the key its user wrote.

use crate::{Boundary, Fill, Grid, Reactions};
use serde::{Deserialize, Serialize};
use std::ops::Range;
use thiserror::Error;

mod conflict;
mod exclusion;
pub use conflict::Conflict;
pub use exclusion::{ExclusionStart, ExclusionSystem};

/// The particle method of a system.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ParticleKind {
    /// No particles (a pure continuum, or the half-stochastic stand-in).
    None,
    /// Independent walkers at real positions with Gaussian steps.
    GaussianWalkers,
    /// Walkers hopping between cells, one multinomial draw per cell.
    LatticeWalkers,
    /// The event-driven train model.
    Trains,
    /// The exclusion process on sites (`physics.model = "exclusion"`).
    Exclusion,
}

/// The continuum method of a system.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ContinuumKind {
    /// No continuum (a pure particle run).
    None,
    /// Fick's law only.
    Deterministic,
    /// Fick's law plus the white face noise of variance `2 D rho`.
    Stochastic,
}

/// Time discretisation of the continuum's diffusive part.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scheme {
    /// Forward Euler: stable for `lambda <= 1/2`.
    #[default]
    Explicit,
    /// Trapezoidal (`theta = 1/2`): unconditionally stable, one tridiagonal solve a step.
    CrankNicolson,
}

/// How the particle and continuum regions are advanced in time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Coupling {
    /// Equal steps; particles move first and their crossings are the interface flux.
    #[default]
    ParticlesFirst,
    /// The continuum takes one step of `substeps * dt`, the particles `substeps` steps of
    /// `dt`, and a flux register corrects the continuum cells next to the interface.
    Reflux,
    /// Unequal steps whose particle transfer enters the continuum's implicit solve: the
    /// continuum steps `substeps * dt` with the interface closed, the particles take
    /// `substeps` steps against a handshake that follows that step in time and the transfer
    /// so far, and the summed transfer is then given to the continuum exactly as if it had
    /// been the closed face's prescribed transfer (`docs/refluxing.md`).
    ImplicitReflux,
}

impl Coupling {
    /// The config name (`"particles-first"`, `"reflux"`, `"implicit-reflux"`).
    pub fn name(&self) -> &'static str {
        match self {
            Coupling::ParticlesFirst => "particles-first",
            Coupling::Reflux => "reflux",
            Coupling::ImplicitReflux => "implicit-reflux",
        }
    }

    /// Does the continuum take `substeps` particle steps at once?
    pub fn unequal_steps(&self) -> bool {
        !matches!(self, Coupling::ParticlesFirst)
    }
}

/// A parameter of a system description, by what it is. Its [`Param::key`] is the config
/// key that sets it by default; a front end that offers other ways to set one (the CLI's
/// `time.dt_fraction`) maps it back to what its user wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Param {
    /// Number of cells (trains).
    Cells,
    /// Diffusion coefficient `D`.
    Diffusion,
    /// Left reservoir density.
    LeftDensity,
    /// Right reservoir density.
    RightDensity,
    /// The particle time step `dt`.
    Dt,
    /// Mean time between a passenger's jumps.
    Tau,
    /// Passengers on the left platform.
    LeftPassengers,
    /// Passengers on the right platform.
    RightPassengers,
    /// Velocity of the left platform.
    LeftVelocity,
    /// Velocity of the right platform.
    RightVelocity,
    /// What lies beyond the left end (reservoir, wall, periodic).
    LeftBoundary,
    /// What lies beyond the right end.
    RightBoundary,
    /// The uniform initial density of a domain whose mass no reservoir fixes.
    InitialDensity,
    /// The creation rate `k1` of `0 -> A`.
    CreationRate,
    /// The degradation rate `k2` of `A -> 0`.
    DegradationRate,
    /// The exclusion process's right hop rate `p`.
    RightRate,
    /// The exclusion process's left hop rate `q`.
    LeftRate,
    /// Lattice sites per cell `S` of the exclusion process.
    SitesPerCell,
}

impl Param {
    /// The config key that sets it (SPEC §8).
    pub fn key(&self) -> &'static str {
        match self {
            Param::Cells => "grid.cells",
            Param::Diffusion => "physics.diffusion",
            Param::LeftDensity => "physics.left_density",
            Param::RightDensity => "physics.right_density",
            Param::Dt => "time.dt",
            Param::Tau => "physics.tau",
            Param::LeftPassengers => "physics.left_passengers",
            Param::RightPassengers => "physics.right_passengers",
            Param::LeftVelocity => "physics.left_velocity",
            Param::RightVelocity => "physics.right_velocity",
            Param::LeftBoundary => "physics.left_boundary",
            Param::RightBoundary => "physics.right_boundary",
            Param::InitialDensity => "physics.initial_density",
            Param::CreationRate => "physics.creation_rate",
            Param::DegradationRate => "physics.degradation_rate",
            Param::RightRate => "physics.right_rate",
            Param::LeftRate => "physics.left_rate",
            Param::SitesPerCell => "physics.sites_per_cell",
        }
    }
}

/// Which stability bound a time step breaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bound {
    /// Lattice walkers: hop probabilities `2 lambda <= 1`.
    LatticeWalkers,
    /// The explicit diffusion scheme: `lambda <= 1/2` for the continuum step.
    ExplicitDiffusion,
    /// The explicit scheme with decay: `4 lambda + k2 dt <= 2` for the continuum step.
    ExplicitDecay,
    /// The explicit train continuum: continuum step `<= tau`.
    ExplicitTrain,
    /// The explicit exclusion PDE: `dt <= min(dx^2 / (2D), 2D / ((p - q)(1 + 2/(3S)))^2)`.
    ExplicitExclusion,
}

/// An invalid system. Parameters are named by [`Param`]; the message uses their config
/// keys.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SystemError {
    /// A number out of its range.
    #[error("{} = {value} {limit}", param.key())]
    OutOfRange {
        /// The parameter.
        param: Param,
        /// The offending value.
        value: f64,
        /// What it must satisfy, e.g. `must be positive and finite`.
        limit: &'static str,
    },
    /// The time step breaks a stability bound: `step` (the particle step, or the continuum
    /// step `substeps dt`) exceeds `step_max`.
    #[error("{} = {dt} {}", Param::Dt.key(), unstable_text(*bound, *step, *step_max, *lambda))]
    Unstable {
        /// Which bound.
        bound: Bound,
        /// The particle step.
        dt: f64,
        /// The step the bound applies to.
        step: f64,
        /// The largest stable value of that step.
        step_max: f64,
        /// `D step / dx^2` (trains: `step / (2 tau)`).
        lambda: f64,
    },
    /// A parameter that this system needs was not given.
    #[error("{} is required: {reason}", param.key())]
    Missing {
        /// The parameter.
        param: Param,
        /// Why it is needed.
        reason: &'static str,
    },
    /// A combination of settings that has no meaning (the message names the keys).
    #[error(transparent)]
    Inconsistent(#[from] Conflict),
}

/// The limit part of an [`SystemError::Unstable`] message.
pub fn unstable_text(bound: Bound, step: f64, step_max: f64, lambda: f64) -> String {
    match bound {
        Bound::LatticeWalkers => format!(
            "exceeds the lattice-walker limit dt_max = {step_max} (lambda = {lambda} > 1/2: hop probabilities 2 lambda must not exceed 1)"
        ),
        Bound::ExplicitDiffusion => format!(
            "exceeds the explicit stability limit: continuum step {step} > dt_max = {step_max} (lambda = {lambda} > 1/2)"
        ),
        Bound::ExplicitDecay => format!(
            "exceeds the explicit stability limit with degradation_rate: continuum step {step} > dt_max = {step_max} (4 lambda + degradation_rate * step must not exceed 2; lambda = {lambda})"
        ),
        Bound::ExplicitTrain => format!(
            "exceeds the explicit stability limit: continuum step {step} > dt_max = tau = {step_max}"
        ),
        Bound::ExplicitExclusion => format!(
            "exceeds the explicit exclusion-PDE limit dt_max = {step_max} = min(dx^2/(2D), 2D/((p - q)(1 + 2/(3S)))^2) (lambda = {lambda})"
        ),
    }
}

fn positive(param: Param, value: f64) -> Result<(), SystemError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(SystemError::OutOfRange {
            param,
            value,
            limit: "must be positive and finite",
        })
    }
}

fn non_negative(param: Param, value: f64) -> Result<(), SystemError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(SystemError::OutOfRange {
            param,
            value,
            limit: "must be non-negative and finite",
        })
    }
}

/// Which model a layout belongs to (what its particle method may be).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Model {
    Diffusion,
    Train,
    Exclusion,
}

/// The method layout shared by the diffusion, train and exclusion systems.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Layout {
    /// Particle method.
    pub particle: ParticleKind,
    /// Continuum method.
    pub continuum: ContinuumKind,
    /// Continuum time scheme.
    pub scheme: Scheme,
    /// The particle cells, 0-based half-open (`interface = I` is `0..I`; the config's
    /// `particle_cells = [a, b]`, 1-based inclusive, is `a-1..b`). With no continuum it is
    /// the whole grid; with no particles it is empty.
    pub particle_cells: Range<usize>,
    /// Half-stochastic systems: only global faces `0..noisy_faces` carry noise. `None`: every
    /// face of a stochastic continuum is noisy.
    pub noisy_faces: Option<usize>,
    /// Fill rule of handshake cells.
    pub handshake: Fill,
    /// Fill rule of the two outer reservoirs.
    pub reservoir: Fill,
    /// Time coupling.
    pub coupling: Coupling,
    /// Particle steps per continuum step (`K >= 1`; `1` unless `coupling` is `reflux` or
    /// `implicit-reflux`).
    pub substeps: usize,
}

impl Layout {
    /// The continuum blocks: the cells left and right of the particle block (each may be
    /// empty).
    pub fn continuum_blocks(&self, cells: usize) -> [Range<usize>; 2] {
        if self.particle_cells.is_empty() {
            return [0..cells, cells..cells];
        }
        [0..self.particle_cells.start, self.particle_cells.end..cells]
    }

    /// Whether global face `f` carries continuum noise (for a stochastic continuum).
    pub fn face_is_noisy(&self, f: usize) -> bool {
        self.continuum == ContinuumKind::Stochastic && self.noisy_faces.is_none_or(|n| f < n)
    }

    /// Is this a hybrid (particles and continuum both present)?
    pub fn is_hybrid(&self) -> bool {
        self.particle != ParticleKind::None && self.continuum != ContinuumKind::None
    }

    fn validate(&self, cells: usize, model: Model) -> Result<(), SystemError> {
        use Conflict as C;
        let train = model == Model::Train;
        match (self.particle, model) {
            (ParticleKind::Trains, Model::Diffusion | Model::Exclusion) => {
                return Err(C::TrainsNeedTrainModel.into())
            }
            (ParticleKind::Exclusion, Model::Diffusion | Model::Train) => {
                return Err(C::ExclusionParticlesNeedExclusionModel.into())
            }
            (ParticleKind::GaussianWalkers | ParticleKind::LatticeWalkers, Model::Train) => {
                return Err(C::TrainModelTakesTrains.into())
            }
            (ParticleKind::GaussianWalkers | ParticleKind::LatticeWalkers, Model::Exclusion) => {
                return Err(C::ExclusionModelTakesExclusion.into())
            }
            _ => {}
        }
        if self.particle == ParticleKind::None && self.continuum == ContinuumKind::None {
            return Err(C::NothingToRun.into());
        }
        let r = &self.particle_cells;
        if r.end > cells || r.start > r.end {
            return Err(C::ParticleCellsOutside {
                start: r.start + 1,
                end: r.end,
                cells,
            }
            .into());
        }
        if self.particle != ParticleKind::None && r.is_empty() {
            return Err(C::EmptyParticleRegion.into());
        }
        if self.continuum == ContinuumKind::None && r.len() != cells {
            return Err(C::PureParticlesNeedWholeGrid.into());
        }
        if self.particle == ParticleKind::None && !r.is_empty() {
            return Err(C::NoParticlesTakeNoRegion.into());
        }
        if self.is_hybrid() && r.len() == cells {
            return Err(C::NoContinuumLeft { cells }.into());
        }
        if let Some(n) = self.noisy_faces {
            if n > cells + 1 {
                return Err(C::NoisyFacesExceed {
                    faces: n,
                    max: cells + 1,
                }
                .into());
            }
            if self.continuum != ContinuumKind::Stochastic {
                return Err(C::NoisyFacesNeedStochastic.into());
            }
        }
        if self.substeps == 0 {
            return Err(C::ZeroSubsteps.into());
        }
        if self.substeps > 1 && !self.coupling.unequal_steps() {
            return Err(C::SubstepsNeedReflux {
                substeps: self.substeps,
            }
            .into());
        }
        if train && self.scheme != Scheme::Explicit {
            return Err(C::TrainCrankNicolson.into());
        }
        Ok(())
    }
}

/// A linear-diffusion system (SPEC §1–4).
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
    /// `dx` outside the first and last cells, SPEC §1).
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

/// A platform of the train model: fixed passenger number and velocity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Platform {
    /// Passengers on the platform (an integer count for the particle method).
    pub passengers: f64,
    /// Velocity carried by passengers leaving the platform.
    pub velocity: f64,
}

/// The generalized train model (SPEC §5): `trains` unit-spaced trains between two platforms.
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

/// A resolved, validated system.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "kebab-case")]
pub enum System {
    /// Linear diffusion.
    Diffusion(DiffusionSystem),
    /// The train model.
    Train(TrainSystem),
    /// The exclusion process and its fluctuating PDE.
    Exclusion(ExclusionSystem),
}

impl System {
    /// Cells (trains) of the grid.
    pub fn cells(&self) -> usize {
        match self {
            System::Diffusion(s) => s.grid.cells,
            System::Train(s) => s.trains,
            System::Exclusion(s) => s.cells,
        }
    }
    /// The layout.
    pub fn layout(&self) -> &Layout {
        match self {
            System::Diffusion(s) => &s.layout,
            System::Train(s) => &s.layout,
            System::Exclusion(s) => &s.layout,
        }
    }
    /// Cell width (1 for trains).
    pub fn dx(&self) -> f64 {
        match self {
            System::Diffusion(s) => s.grid.dx(),
            System::Train(_) => 1.0,
            System::Exclusion(s) => s.dx(),
        }
    }

    /// The time one step of a run advances: the continuum step (`substeps` particle
    /// steps); lags and spectrum frequencies are counted in these steps.
    pub fn step_time(&self) -> f64 {
        match self {
            System::Diffusion(s) => s.continuum_dt(),
            System::Train(s) => s.continuum_dt(),
            System::Exclusion(s) => s.dt,
        }
    }
}
