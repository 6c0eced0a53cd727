//! What a system description can get wrong: the parameters by name, the stability bounds,
//! the errors, and the checks of single values.

use super::*;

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
    /// The config key that sets it (docs/user-guide.md).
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

pub(super) fn positive(param: Param, value: f64) -> Result<(), SystemError> {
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

pub(super) fn non_negative(param: Param, value: f64) -> Result<(), SystemError> {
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
