//! The fluctuating exclusion PDE (stochastic Burgers with exclusion mobility) for cell
//! occupations `u_i = n_i / S` (docs/algorithms.md, "Exclusion PDE").
//!
//! Cells of `S` sites of spacing `a = 1`, so `dx = S` and the density `n / dx` *is* the
//! occupation `u`; `D = (p + q) / 2`, `v = p - q`. Across face `f` between occupations `a`
//! (left) and `b` (right) of the *old* state, one step of `dt` moves
//!
//! ```text
//! F_f = dt [ v m_f + D (a - b) / dx ] + sqrt(2 D dt / dx * sigma_f) xi_f,   xi_f ~ N(0, 1),
//! sigma_f = [ c_a (1 - c_b) + c_b (1 - c_a) ] / 2,                          (noise mobility)
//! m_f     = (c_a + c_b) / 2 - (c_a^2 + c_a c_b + c_b^2) / 3 + w_f sigma_f,      (drift)
//! c = clamp(u, 0, 1),
//! ```
//!
//! particles left to right (the noise only on noisy faces), and `n_i` changes by
//! `F_i - F_{i+1}`: mass is conserved exactly (to round-off).
//!
//! **The noise mobility** `sigma_f` is the mean of the two cross products, the cell-level copy
//! of the lattice current's jump rate `p t_a (1 - t_b) + q t_b (1 - t_a)`, whose mean is
//! `2 D [t_a (1 - t_b) + t_b (1 - t_a)] / 2` for Bernoulli sites. Its mean is
//! `(ubar_a + ubar_b)/2 - ubar_a ubar_b - Cov(u_a, u_b)`: unbiased for uncorrelated
//! neighbours, which gives the symmetric scheme the particles' equilibrium variance
//! `S u (1 - u)` per cell up to the explicit step's own `O(lambda)` factor (the face average
//! `u_f (1 - u_f)` would lose a further `Var(u_f)`, a factor `1 - 1/(2S)`).
//!
//! with `w_f = 2/(3S)` on a noisy interior face, `1/(3S)` on a noisy face next to a
//! reservoir cell, `0` on a face without noise.
//!
//! **The drift's face value** `m_f` is central (no numerical diffusion) and, before the
//! `w_f` term, the energy-conserving (skew-symmetric) discretisation of `u (1 - u)`: the
//! drift then conserves `sum_i u_i^2` and phase-space volume on a ring, so it leaves the
//! Gaussian law of the equilibrium fluctuations invariant. The product form
//! `v sigma_f = v [m_f - w_f sigma_f + (b - a)^2 / 3]` does not: its extra
//! `(b - a)^2 / 3` pumps energy into the grid scale, and at the cell Péclet numbers of a
//! coarse cell (`Pe = |v| S / D`, 56 for `p = 1`, `q = 1/16`, `S = 32`) the noise drives it
//! unstable (measured: at `u = 1/2` the cell variance grew to 700 times `S u (1 - u)`). The
//! energy-conserving value has the mean `ubar (1 - ubar) - (Var(u_a) + Var(u_b) + Cov)/3`,
//! low by about `(2/3) u (1 - u) / S` at local equilibrium (`Var(u) = u (1 - u)/S`; half that
//! next to a reservoir cell, which does not fluctuate); the `w_f sigma_f` term restores the
//! mean current `v ubar (1 - ubar)` to `O(dt / S)` (a 2 % correction at `S = 32`), so that
//! the continuum carries the particles' current; a face without noise has no fluctuations to
//! correct for. An upwind face value
//! would instead add a numerical diffusion `|v (1 - 2u)| dx / 2` (up to `S/2 = 16` against
//! `D = 1/2` for TASEP with `S = 32`) and damp the current fluctuations that move a shock
//! ([`DriftFlux::Godunov`], offered for deterministic continua). The mobility is clamped
//! (inside `sigma_f` and `m_f` only); the state is not: a cell found with `u < 0` or `u > 1`
//! after a step counts one negative or overfull event.
//!
//! **The time scheme.** Forward Euler (Euler–Maruyama), everything from the old state. With
//! `lambda = D dt / dx^2` and the linearised speed `c = v (1 + 2/(3S)) (1 - 2u) dt / dx`, the
//! central scheme is von Neumann stable iff `lambda <= 1/2` and `c^2 <= 2 lambda`, i.e.
//! `dt <= dx^2 / (2D)` and `dt <= 2D / (v (1 + 2/(3S)))^2` (taking `|1 - 2u| <= 1`);
//! [`ExclusionPde::new`] checks both. Forward Euler's own error on the drift is an
//! anti-diffusion `c^2 dx^2 / (2 dt)`, which the second bound keeps below `D`; at a tenth of the
//! bound the effective diffusion is within 10 % of `D`, and the equilibrium variance of an
//! asymmetric block is high by `1/(1 - v^2 (1 - 2u)^2 dt / (2D))` at long wavelengths
//! (measured: 1.03 at `u = 0.2`, `p = 1`, `q = 1/16`, `S = 32`, `dt = 0.1`). For `p = q` the
//! drift vanishes, the scheme is linear in the mean and its noise covariance is affine in the
//! second moments, so its stationary covariance is exactly computable
//! (`ar_theory::exclusion::symmetric_pde`).
//!
//! **Ends.** [`Edge::Density(r)`](ar_core::Edge::Density) is a reservoir cell of occupation
//! `r` one `dx` away: the end face is computed like an interior face with `r` on the far side
//! (noise included if the face is noisy). [`Edge::Transfer(m)`](ar_core::Edge::Transfer)
//! prescribes the mass `m` that enters through that face (no drift, no Fick flux, no noise).
//! A periodic block (a ring) ignores its edges: face `cells` is face `0`, between the last and
//! the first cell, with the noise flag `noisy[0]`.
//!
//! **Steep fronts.** For `Pe > 2` a central scheme renders a front steeper than a cell with
//! over- and undershoots (which the events count), the price of adding no numerical
//! diffusion: a deterministic central block next to a reservoir whose occupation differs from
//! the bulk it borders (a TASEP boundary layer, a few sites wide) oscillates from cell to
//! cell, and a shock inside a continuum block is not resolved (docs/algorithms.md gives the
//! measured shock diffusion of both drifts). [`DriftFlux::Godunov`] replaces the drift's face
//! value by Godunov's flux, monotone and resolving such a layer in a cell or two, with the
//! numerical diffusion above; the noise keeps `sigma_f` either way, and for `p = q` the two
//! are the same scheme.

#[cfg(test)]
mod tests;

mod flux;
mod params;

pub use flux::{drift_mobility, face_mobility, godunov_mobility};
pub use params::{DriftFlux, ExclusionPdeParams};

use crate::SpdeError;
use ar_core::{ContinuumMethod, Edge};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// Coefficients of the step, from validated parameters.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Coeffs {
    /// Godunov drift.
    godunov: bool,
    /// `v dt`: drift transfer per unit mobility.
    drift: f64,
    /// `D dt / dx`: Fick transfer per unit occupation difference.
    fick: f64,
    /// `sqrt(2 D dt / dx)`: noise amplitude per unit `sqrt(sigma)`.
    amp: f64,
    /// `1 / S`.
    inv_s: f64,
}

impl Coeffs {
    fn new(p: &ExclusionPdeParams) -> Self {
        let d = p.diffusion();
        let fick = d * p.dt / p.dx();
        Self {
            godunov: p.drift == DriftFlux::Godunov,
            drift: (p.right_rate - p.left_rate) * p.dt,
            fick,
            amp: (2.0 * fick).sqrt(),
            inv_s: 1.0 / p.dx(),
        }
    }
}

/// A block of the fluctuating exclusion PDE (see the module page).
///
/// Serializes its parameters, occupations and event counts; restoring validates them as
/// [`ExclusionPde::new`] does (the coefficients and the scratch are rebuilt).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "ExclusionPdeState")]
pub struct ExclusionPde {
    params: ExclusionPdeParams,
    u: Vec<f64>,
    negative: u64,
    overfull: u64,
    #[serde(skip)]
    coeffs: Coeffs,
    /// Face transfers of the current step (scratch).
    #[serde(skip)]
    flux: Vec<f64>,
}

impl PartialEq for ExclusionPde {
    /// The state: parameters, occupations and event counts (not the scratch).
    fn eq(&self, o: &Self) -> bool {
        self.params == o.params
            && self.u == o.u
            && self.negative == o.negative
            && self.overfull == o.overfull
    }
}

#[derive(Deserialize)]
struct ExclusionPdeState {
    params: ExclusionPdeParams,
    u: Vec<f64>,
    negative: u64,
    overfull: u64,
}

impl TryFrom<ExclusionPdeState> for ExclusionPde {
    type Error = SpdeError;

    fn try_from(s: ExclusionPdeState) -> Result<Self, SpdeError> {
        let mut e = ExclusionPde::new(s.params, &s.u)?;
        e.negative = s.negative;
        e.overfull = s.overfull;
        Ok(e)
    }
}

impl ExclusionPde {
    /// A block with initial occupations `initial` (one per cell; any finite value).
    ///
    /// # Errors
    /// Whatever [`ExclusionPdeParams::validate`] rejects; [`SpdeError::InitialLength`],
    /// [`SpdeError::NonFiniteInitial`].
    pub fn new(params: ExclusionPdeParams, initial: &[f64]) -> Result<Self, SpdeError> {
        params.validate()?;
        if initial.len() != params.cells {
            return Err(SpdeError::InitialLength {
                cells: params.cells,
                got: initial.len(),
            });
        }
        if let Some((cell, &value)) = initial.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(SpdeError::NonFiniteInitial { cell, value });
        }
        Ok(Self {
            coeffs: Coeffs::new(&params),
            flux: vec![0.0; params.cells + 1],
            u: initial.to_vec(),
            negative: 0,
            overfull: 0,
            params,
        })
    }

    /// The parameters the block was built with.
    pub fn params(&self) -> &ExclusionPdeParams {
        &self.params
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.params.cells
    }

    /// `dx = S`.
    pub fn dx(&self) -> f64 {
        self.params.dx()
    }

    /// The step `dt`.
    pub fn dt(&self) -> f64 {
        self.params.dt
    }

    /// Cell occupations `u_i = n_i / S`, which are the densities `n_i / dx`.
    pub fn densities(&self) -> &[f64] {
        &self.u
    }

    /// Total mass `sum_i S u_i`.
    pub fn mass(&self) -> f64 {
        self.u.iter().sum::<f64>() * self.dx()
    }

    /// Add `mass` particles to cell `i` (`u_i += mass / S`): a reflux correction.
    ///
    /// # Panics
    /// If `i >= cells`.
    #[track_caller]
    pub fn add_mass(&mut self, i: usize, mass: f64) {
        assert!(
            i < self.u.len(),
            "add_mass: cell {i} outside the block of {} cells",
            self.u.len()
        );
        self.u[i] += mass * self.coeffs.inv_s;
    }

    /// Cells found with `u < 0` after a step, summed over steps.
    pub fn negative_events(&self) -> u64 {
        self.negative
    }

    /// Cells found with `u > 1` after a step, summed over steps.
    pub fn overfull_events(&self) -> u64 {
        self.overfull
    }
    /// One step of `dt` with `left` and `right` beyond the end faces (ignored on a ring).
    /// Returns the masses that entered through the left and right end faces (negative:
    /// left), so that `mass' - mass = left + right` to round-off (a ring returns the seam's
    /// transfer on both sides with opposite signs).
    ///
    /// Draws one standard normal per noisy face whose edge is not a Transfer, in face order
    /// (`0..=cells`; a ring `0..cells`); a deterministic block draws nothing.
    pub fn step<R: Rng + ?Sized>(&mut self, left: Edge, right: Edge, rng: &mut R) -> (f64, f64) {
        let n = self.params.cells;
        let mut flux = std::mem::take(&mut self.flux);
        let noisy = &self.params.noisy;
        if self.params.periodic {
            flux[0] = self.face(self.u[n - 1], self.u[0], 2.0, noisy[0], rng);
        } else {
            flux[0] = match left {
                Edge::Density(r) => self.face(r, self.u[0], 1.0, noisy[0], rng),
                Edge::Transfer(m) => m,
            };
        }
        for f in 1..n {
            flux[f] = self.face(self.u[f - 1], self.u[f], 2.0, noisy[f], rng);
        }
        flux[n] = if self.params.periodic {
            flux[0]
        } else {
            match right {
                Edge::Density(r) => self.face(self.u[n - 1], r, 1.0, noisy[n], rng),
                Edge::Transfer(m) => -m,
            }
        };
        let inv_s = self.coeffs.inv_s;
        let (mut negative, mut overfull) = (0u64, 0u64);
        for (u, f) in self.u.iter_mut().zip(flux.windows(2)) {
            let new = *u + (f[0] - f[1]) * inv_s;
            *u = new;
            negative += u64::from(new < 0.0);
            overfull += u64::from(new > 1.0);
        }
        self.negative += negative;
        self.overfull += overfull;
        let out = (flux[0], -flux[n]);
        self.flux = flux;
        out
    }
}

/// The exclusion PDE as a continuum method of the mass: its state is the occupation, which
/// with `a = 1` and `dx = S` is the density.
impl ContinuumMethod for ExclusionPde {
    type Q = f64;

    fn cells(&self) -> usize {
        self.params.cells
    }

    fn dx(&self) -> f64 {
        self.params.dx()
    }

    fn dt(&self) -> f64 {
        self.params.dt
    }

    fn state(&self, i: usize) -> f64 {
        self.u[i]
    }

    /// [`ExclusionPde::add_mass`].
    #[track_caller]
    fn add(&mut self, i: usize, mass: f64) {
        self.add_mass(i, mass);
    }

    fn content(&self) -> f64 {
        self.mass()
    }

    fn observe(&self, out: &mut [f64], _stride: usize) -> bool {
        out[..self.u.len()].copy_from_slice(&self.u);
        true
    }

    /// [`ExclusionPde::step`].
    fn step<R: Rng + ?Sized>(&mut self, left: Edge, right: Edge, rng: &mut R) -> (f64, f64) {
        ExclusionPde::step(self, left, right, rng)
    }

    /// Cells found with `u < 0` ([`ExclusionPde::overfull_events`] counts `u > 1`).
    fn negative_events(&self) -> u64 {
        self.negative
    }
}
