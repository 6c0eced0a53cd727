use crate::crank_nicolson::CrankNicolson;
use crate::noise::{face_noise, AllFaces, FaceMask, MaskKind, NoFaces, SomeFaces};
use crate::params::Coeffs;
use crate::{explicit, DiffusionParams, SpdeError};
use ar_core::normal::fill_standard_normal;
use ar_core::system::Scheme;
use ar_core::{ContinuumMethod, Edge, Side};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// A finite-volume diffusion block, deterministic or fluctuating, explicit or
/// Crank–Nicolson (docs/algorithms.md; the exact step is docs/algorithms.md "Continuum diffusion").
///
/// Built once by [`Diffusion::new`], which validates everything; a
/// [`step`](ContinuumMethod::step) never fails and never allocates.
///
/// Serializes its parameters, densities and negative-event count; restoring validates them
/// as [`Diffusion::new`] does and rebuilds the coefficients and the Crank–Nicolson factors,
/// which are deterministic functions of the parameters (the same bits), so a restored block
/// steps exactly as the original.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(try_from = "DiffusionState")]
pub struct Diffusion {
    params: DiffusionParams,
    coeffs: Coeffs,
    mask: MaskKind,
    rho: Vec<f64>,
    /// `Some` for the Crank–Nicolson scheme.
    cn: Option<CrankNicolson>,
    negative: u64,
    /// Scratch of the reaction term, one value per cell (empty without reactions).
    react: Vec<f64>,
    /// `(created, destroyed)` of the last step.
    reacted: (f64, f64),
}

/// The serialized form of [`Diffusion`]: what the step reads that is not rebuilt.
#[derive(Serialize)]
struct DiffusionView<'a> {
    params: &'a DiffusionParams,
    rho: &'a [f64],
    negative: u64,
}

/// What a [`Diffusion`] is restored from (see [`DiffusionView`]).
#[derive(Deserialize)]
struct DiffusionState {
    params: DiffusionParams,
    rho: Vec<f64>,
    negative: u64,
}

impl Serialize for Diffusion {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        DiffusionView {
            params: &self.params,
            rho: &self.rho,
            negative: self.negative,
        }
        .serialize(s)
    }
}

impl TryFrom<DiffusionState> for Diffusion {
    type Error = SpdeError;

    fn try_from(s: DiffusionState) -> Result<Self, SpdeError> {
        let mut d = Diffusion::new(s.params, &s.rho)?;
        d.negative = s.negative;
        Ok(d)
    }
}

impl Diffusion {
    /// A block with parameters `params` and initial densities `initial` (one per cell).
    ///
    /// # Errors
    /// Whatever [`DiffusionParams::validate`] rejects; [`SpdeError::InitialLength`] unless
    /// `initial.len() == params.cells`; [`SpdeError::NonFiniteInitial`] for a density that is
    /// not finite. Negative initial densities are allowed.
    pub fn new(params: DiffusionParams, initial: &[f64]) -> Result<Self, SpdeError> {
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
        let coeffs = Coeffs::new(&params);
        let cn = match params.scheme {
            Scheme::Explicit => None,
            Scheme::CrankNicolson => Some(CrankNicolson::new(
                params.cells,
                params.lambda(),
                coeffs.half_k2_dt,
                params.periodic,
            )),
        };
        Ok(Self {
            mask: MaskKind::of(&params.noisy),
            rho: initial.to_vec(),
            cn,
            negative: 0,
            react: if coeffs.react {
                vec![0.0; params.cells]
            } else {
                Vec::new()
            },
            reacted: (0.0, 0.0),
            coeffs,
            params,
        })
    }

    /// The parameters the block was built with.
    pub fn params(&self) -> &DiffusionParams {
        &self.params
    }

    /// `lambda = D dt / dx^2` of the continuum step.
    pub fn lambda(&self) -> f64 {
        self.params.lambda()
    }
}

impl Diffusion {
    /// Cell densities (number per unit length).
    pub fn densities(&self) -> &[f64] {
        &self.rho
    }

    /// Add `mass` particles to cell `i`: `rho_i += mass / dx`.
    ///
    /// # Panics
    /// If `i >= cells`.
    #[track_caller]
    pub fn add_mass(&mut self, i: usize, mass: f64) {
        assert!(
            i < self.rho.len(),
            "add_mass: cell {i} outside the block of {} cells",
            self.rho.len()
        );
        self.rho[i] += mass / self.params.dx;
    }

    /// Total mass `sum rho_i dx`.
    pub fn mass(&self) -> f64 {
        self.rho.iter().sum::<f64>() * self.params.dx
    }
}

impl Diffusion {
    /// The step for one noise mask: the reaction term's old-state part, the seam of a ring,
    /// then the scheme's step.
    #[inline(always)]
    fn step_masked<M: FaceMask, R: Rng + ?Sized>(
        &mut self,
        mask: &M,
        left: Edge,
        right: Edge,
        rng: &mut R,
    ) -> (f64, f64) {
        let k = self.coeffs;
        let react = k.react;
        if react {
            // Explicit: all of -k2 rho at the old level; Crank-Nicolson: half of it (the
            // other half is in the matrix).
            let death = if self.cn.is_some() {
                k.half_k2_dt
            } else {
                k.k2_dt
            };
            reaction_rhs(&self.rho, &k, death, &mut self.react, rng);
        }
        let (left, right) = if self.params.periodic {
            // The seam face between the last and the first cell, old state: the whole
            // transfer (explicit) or its old-level half (Crank-Nicolson) plus its noise,
            // prescribed at both ends.
            let n = self.rho.len();
            let (a, b) = (self.rho[n - 1], self.rho[0]);
            let fick = if self.cn.is_some() {
                k.half_lambda_dx
            } else {
                k.lambda_dx
            };
            let mut j = fick * (a - b);
            if mask.noisy(0) {
                j += face_noise(k.amp, a, b, rng);
            }
            (Edge::Transfer(j), Edge::Transfer(-j))
        } else {
            (left, right)
        };
        let rho = &mut self.rho[..];
        let (l, r, mut negative) = match (&mut self.cn, react) {
            (None, _) => explicit::step(rho, &k, mask, left, right, rng),
            (Some(cn), false) => cn.step::<M, R, false>(rho, &k, mask, left, right, &mut [], rng),
            (Some(cn), true) => {
                cn.step::<M, R, true>(rho, &k, mask, left, right, &mut self.react, rng)
            }
        };
        if react {
            if self.cn.is_none() {
                for (x, d) in rho.iter_mut().zip(&self.react) {
                    *x += d;
                }
            }
            negative = rho.iter().map(|&x| u64::from(x < 0.0)).sum();
            let (mut up, mut down) = (0.0, 0.0);
            for &d in &self.react {
                if d > 0.0 {
                    up += d;
                } else {
                    down -= d;
                }
            }
            let dx = self.params.dx;
            self.reacted = (up * dx, down * dx);
        }
        self.negative += negative;
        if self.params.periodic {
            (0.0, 0.0)
        } else {
            (l, r)
        }
    }
}

/// The reaction part of the update from the old state (chemical Langevin, Itô):
/// `out_i = k1 dt - death rho_i + sqrt(dt / dx) sqrt(k1 + k2 max(0, rho_i)) xi_i`, one
/// standard normal per cell in cell order (`death = k2 dt` explicit, `k2 dt / 2`
/// Crank–Nicolson); without reaction noise (a deterministic continuum) no draws.
fn reaction_rhs<R: Rng + ?Sized>(
    rho: &[f64],
    k: &Coeffs,
    death: f64,
    out: &mut [f64],
    rng: &mut R,
) {
    if !k.react_noise {
        for (o, &r) in out.iter_mut().zip(rho) {
            *o = k.k1_dt - death * r;
        }
        return;
    }
    fill_standard_normal(rng, out);
    for (o, &r) in out.iter_mut().zip(rho) {
        let noise = k.react_amp * (k.k1 + k.k2 * r.max(0.0)).sqrt() * *o;
        *o = k.k1_dt - death * r + noise;
    }
}

impl ContinuumMethod for Diffusion {
    type Q = f64;

    fn cells(&self) -> usize {
        self.params.cells
    }

    fn dx(&self) -> f64 {
        self.params.dx
    }

    fn dt(&self) -> f64 {
        self.params.dt
    }

    fn state(&self, i: usize) -> f64 {
        self.rho[i]
    }

    /// [`Diffusion::add_mass`].
    #[track_caller]
    fn add(&mut self, i: usize, mass: f64) {
        self.add_mass(i, mass);
    }

    fn content(&self) -> f64 {
        self.mass()
    }

    /// Explicit: `mass / dx` into the end cell. Crank–Nicolson: `A^{-1} e_end mass / dx`
    /// with the last step's matrix `A = I - (lambda/2) Lap`, written back conservatively;
    /// the returned change at the other end is its new-level Fick transfer `-(lambda/2) dx
    /// x_end` (zero at a Transfer end).
    ///
    /// # Panics
    /// Crank–Nicolson: if the last step's end face on `side` was not a Transfer edge.
    #[track_caller]
    fn amend_transfer(&mut self, side: Side, mass: f64) -> f64 {
        let dx = self.params.dx;
        match &mut self.cn {
            Some(cn) => cn.amend_transfer(&mut self.rho, side == Side::Right, mass, dx),
            None => {
                let i = match side {
                    Side::Left => 0,
                    Side::Right => self.rho.len() - 1,
                };
                self.add_mass(i, mass);
                0.0
            }
        }
    }

    /// `1/dx` (explicit) or `(A^{-1})_{end,end} / dx` of the last step's matrix
    /// (Crank–Nicolson).
    fn transfer_response(&self, side: Side) -> f64 {
        let inv_dx = 1.0 / self.params.dx;
        match &self.cn {
            Some(cn) => cn.transfer_response(side == Side::Right, inv_dx),
            None => inv_dx,
        }
    }

    fn observe(&self, out: &mut [f64], _stride: usize) -> bool {
        out[..self.rho.len()].copy_from_slice(&self.rho);
        true
    }

    /// One step of `dt` with `left` and `right` beyond the end faces (see the crate docs;
    /// a ring reads neither and returns `(0, 0)`).
    ///
    /// Draws, in this order: with noisy reactions one standard normal per cell `0..cells`; on a
    /// ring the seam face's normal if it is noisy; one standard normal per noisy face whose
    /// edge is not a Transfer, in face order `0..=cells`. A deterministic block without
    /// reactions draws nothing.
    fn step<R: Rng + ?Sized>(&mut self, left: Edge, right: Edge, rng: &mut R) -> (f64, f64) {
        match self.mask {
            MaskKind::None => self.step_masked(&NoFaces, left, right, rng),
            MaskKind::All => self.step_masked(&AllFaces, left, right, rng),
            MaskKind::Some => {
                let noisy = std::mem::take(&mut self.params.noisy);
                let out = self.step_masked(&SomeFaces(&noisy), left, right, rng);
                self.params.noisy = noisy;
                out
            }
        }
    }

    fn reacted(&self) -> (f64, f64) {
        self.reacted
    }

    fn negative_events(&self) -> u64 {
        self.negative
    }
}
