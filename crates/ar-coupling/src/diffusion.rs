//! The linear-diffusion hybrid (SPEC §4; the step is written out in `docs/algorithms.md`).
//!
//! [`Hybrid`] is generic over any [`ParticleMethod`] and [`ContinuumMethod`]: a particle block
//! (possibly absent) and up to two continuum blocks, one on each side. Pure particle and pure
//! continuum runs are its special cases. [`DiffusionRun`] builds the right one from a
//! [`DiffusionSystem`] and implements [`Simulation`].

use crate::{CouplingError, FluxRegister, MassBalance, Simulation, Streams};
use ar_core::seed::{stream, Component};
use ar_core::system::{ContinuumKind, Coupling, DiffusionSystem, ParticleKind};
use ar_core::{ContinuumMethod, Crossings, Edge, Fill, ParticleMethod};
use ar_particles::{GaussianWalkers, LatticeWalkers, WalkerParams};
use ar_spde::{Diffusion, DiffusionParams};
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// A particle block and the continuum blocks beside it, stepped in the order of the chosen
/// coupling.
///
/// Serializes every block and the books (a checkpoint; pair it with the run's
/// [`Streams`]).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Hybrid<P, C> {
    particles: Option<P>,
    /// Global cells of the particle block (empty without particles).
    block: Range<usize>,
    /// Continuum blocks left and right of the particle block.
    left: Option<C>,
    right: Option<C>,
    left_density: f64,
    right_density: f64,
    coupling: Coupling,
    substeps: usize,
    balance: MassBalance,
    registers: [FluxRegister; 2],
}

impl<P: ParticleMethod, C: ContinuumMethod> Hybrid<P, C> {
    /// Compose the blocks. `block` is the particle block's global cell range; `left` and
    /// `right` are the continuum blocks that cover the cells before and after it.
    ///
    /// # Errors
    /// [`CouplingError::Unsupported`] if the pieces do not tile the grid as stated, or if
    /// there is nothing to step.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        particles: Option<P>,
        block: Range<usize>,
        left: Option<C>,
        right: Option<C>,
        left_density: f64,
        right_density: f64,
        coupling: Coupling,
        substeps: usize,
    ) -> Result<Self, CouplingError> {
        let bad = |s: &str| Err(CouplingError::Unsupported(s.to_string()));
        if let Some(p) = &particles {
            if p.cells() != block.len() {
                return bad("the particle method's cell count differs from its block");
            }
        } else if !block.is_empty() {
            return bad("a particle block without a particle method");
        }
        if particles.is_some() && left.as_ref().map_or(0, |c| c.cells()) != block.start {
            return bad("the left continuum block must cover the cells before the particle block");
        }
        if particles.is_none() && right.is_some() {
            return bad("a pure continuum is one block: pass it as `left`");
        }
        if particles.is_none() && left.is_none() {
            return bad("nothing to step");
        }
        if substeps == 0 || (substeps > 1 && coupling != Coupling::Reflux) {
            return bad("substeps > 1 needs the reflux coupling");
        }
        let mut h = Self {
            particles,
            block,
            left,
            right,
            left_density,
            right_density,
            coupling,
            substeps,
            balance: MassBalance::default(),
            registers: [FluxRegister::default(); 2],
        };
        h.balance.initial = h.total_mass();
        h.balance.current = h.balance.initial;
        Ok(h)
    }

    /// Total mass: particles plus continuum mass.
    pub fn total_mass(&self) -> f64 {
        self.particles.as_ref().map_or(0.0, |p| p.total() as f64)
            + self.left.as_ref().map_or(0.0, |c| c.mass())
            + self.right.as_ref().map_or(0.0, |c| c.mass())
    }

    /// The particle method, if any.
    pub fn particles(&self) -> Option<&P> {
        self.particles.as_ref()
    }

    /// The continuum blocks (left, right).
    pub fn continuum(&self) -> (Option<&C>, Option<&C>) {
        (self.left.as_ref(), self.right.as_ref())
    }

    /// Cell densities of the whole grid.
    pub fn densities(&self, out: &mut [f64]) {
        let mut k = 0;
        if let Some(c) = &self.left {
            let d = c.densities();
            out[..d.len()].copy_from_slice(d);
            k = d.len();
        }
        if let Some(p) = &self.particles {
            let inv = 1.0 / p.dx();
            for (o, &n) in out[k..k + p.cells()].iter_mut().zip(p.counts()) {
                *o = n as f64 * inv;
            }
            k += p.cells();
        }
        if let Some(c) = &self.right {
            out[k..k + c.cells()].copy_from_slice(c.densities());
        }
    }

    /// Mass books since construction.
    pub fn balance(&self) -> MassBalance {
        MassBalance {
            current: self.total_mass(),
            ..self.balance
        }
    }

    /// Negative-density events in the continuum blocks.
    pub fn negative_events(&self) -> u64 {
        self.left.as_ref().map_or(0, |c| c.negative_events())
            + self.right.as_ref().map_or(0, |c| c.negative_events())
    }

    /// One continuum step (`substeps` particle steps).
    pub fn step<R: Rng + ?Sized>(&mut self, rng_particles: &mut R, rng_continuum: &mut R) {
        if self.particles.is_none() {
            let c = self.left.as_mut().expect("checked in new");
            let (jl, jr) = c.step(
                Edge::Density(self.left_density),
                Edge::Density(self.right_density),
                rng_continuum,
            );
            self.balance.add_left(jl);
            self.balance.add_right(jr);
        } else {
            match self.coupling {
                Coupling::ParticlesFirst => self.step_particles_first(rng_particles, rng_continuum),
                Coupling::Reflux => self.step_reflux(rng_particles, rng_continuum),
            }
        }
        // `balance.current` is summed when read (`balance`), not every step.
    }

    /// Handshake (or reservoir) densities beyond the particle block's two ends.
    fn edge_densities(&self) -> (f64, f64) {
        let l = self.left.as_ref().map_or(self.left_density, |c| {
            *c.densities().last().expect("non-empty block")
        });
        let r = self
            .right
            .as_ref()
            .map_or(self.right_density, |c| c.densities()[0]);
        (l, r)
    }

    /// Move the particles once and book what crossed the outer faces; returns the net
    /// transfers into the left and right continuum blocks (zero where there is none).
    fn particle_step<R: Rng + ?Sized>(&mut self, gl: f64, gr: f64, rng: &mut R) -> (f64, f64) {
        let p = self.particles.as_mut().expect("hybrid has particles");
        let c: Crossings = p.step(gl, gr, rng);
        let to_left = if self.left.is_some() {
            self.balance.interface_to_continuum += c.left_out as f64;
            self.balance.interface_to_particles += c.left_in as f64;
            c.left_out as f64 - c.left_in as f64
        } else {
            self.balance.left_in += c.left_in as f64;
            self.balance.left_out += c.left_out as f64;
            0.0
        };
        let to_right = if self.right.is_some() {
            self.balance.interface_to_continuum += c.right_out as f64;
            self.balance.interface_to_particles += c.right_in as f64;
            c.right_out as f64 - c.right_in as f64
        } else {
            self.balance.right_in += c.right_in as f64;
            self.balance.right_out += c.right_out as f64;
            0.0
        };
        (to_left, to_right)
    }

    fn step_particles_first<R: Rng + ?Sized>(&mut self, rp: &mut R, rc: &mut R) {
        let (gl, gr) = self.edge_densities();
        let (to_left, to_right) = self.particle_step(gl, gr, rp);
        if let Some(c) = self.left.as_mut() {
            let (jl, _) = c.step(
                Edge::Density(self.left_density),
                Edge::Transfer(to_left),
                rc,
            );
            self.balance.add_left(jl);
        }
        if let Some(c) = self.right.as_mut() {
            let (_, jr) = c.step(
                Edge::Transfer(to_right),
                Edge::Density(self.right_density),
                rc,
            );
            self.balance.add_right(jr);
        }
    }

    fn step_reflux<R: Rng + ?Sized>(&mut self, rp: &mut R, rc: &mut R) {
        let p = self.particles.as_ref().expect("hybrid has particles");
        let inv = 1.0 / p.dx();
        let counts = p.counts();
        let ghost_l = counts[0] as f64 * inv;
        let ghost_r = *counts.last().expect("non-empty block") as f64 * inv;
        let (old_l, old_r) = self.edge_densities();
        // 1. Provisional continuum steps, the particle cells next to the interfaces as ghosts.
        if let Some(c) = self.left.as_mut() {
            let (jl, jr) = c.step(Edge::Density(self.left_density), Edge::Density(ghost_l), rc);
            self.balance.add_left(jl);
            self.registers[0].reset();
            // The continuum's transfer *into the particle side* is -jr; the register counts
            // transfers into the continuum block.
            self.registers[0].add_continuum(jr);
        }
        if let Some(c) = self.right.as_mut() {
            let (jl, jr) = c.step(
                Edge::Density(ghost_r),
                Edge::Density(self.right_density),
                rc,
            );
            self.balance.add_right(jr);
            self.registers[1].reset();
            self.registers[1].add_continuum(jl);
        }
        let (prov_l, prov_r) = self.edge_densities();
        // 2. Particle substeps, handshakes interpolated in time.
        let k = self.substeps as f64;
        for s in 0..self.substeps {
            let t = s as f64 / k;
            let gl = old_l + t * (prov_l - old_l);
            let gr = old_r + t * (prov_r - old_r);
            let (to_left, to_right) = self.particle_step(gl, gr, rp);
            self.registers[0].add_particles(to_left);
            self.registers[1].add_particles(to_right);
        }
        // 3. Reflux: replace the continuum's interface transfer by the particles'.
        if let Some(c) = self.left.as_mut() {
            let i = c.cells() - 1;
            c.add_mass(i, self.registers[0].correction());
        }
        if let Some(c) = self.right.as_mut() {
            c.add_mass(0, self.registers[1].correction());
        }
    }
}

/// A diffusion system of any layout, built from a [`DiffusionSystem`].
///
/// Serializes its whole state: serialize it with the run's [`Streams`] mid-way, restore
/// both, and the continued run is bit-identical to one never interrupted.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum DiffusionRun {
    /// Lattice walkers (or no particles) with continuum blocks.
    Lattice(Hybrid<LatticeWalkers, Diffusion>),
    /// Gaussian walkers with continuum blocks.
    Gaussian(Hybrid<GaussianWalkers, Diffusion>),
}

impl DiffusionRun {
    /// Build replica `replica` of master seed `seed`: particles start from the linear
    /// profile with Poisson counts (the equilibrium law of ideal walkers), drawn from the
    /// replica's [`Component::Initial`] stream; continuum cells start at the linear profile.
    ///
    /// # Errors
    /// The system's validation error, or a method's own.
    pub fn new(sys: &DiffusionSystem, seed: u64, replica: u64) -> Result<Self, CouplingError> {
        sys.validate()?;
        let l = &sys.layout;
        let m = sys.grid.cells;
        let dx = sys.grid.dx();
        let profile = sys.linear_profile();
        let [lb, rb] = l.continuum_blocks(m);
        let block = l.particle_cells.clone();
        let mut rng = stream(seed, replica, Component::Initial);
        let unsupported = |e: String| CouplingError::Unsupported(e);
        let make_c = |r: &Range<usize>| -> Result<Option<Diffusion>, CouplingError> {
            if r.is_empty() || l.continuum == ContinuumKind::None {
                return Ok(None);
            }
            let noisy = (r.start..=r.end).map(|f| l.face_is_noisy(f)).collect();
            let params = DiffusionParams {
                cells: r.len(),
                dx,
                diffusion: sys.diffusion,
                dt: sys.continuum_dt(),
                scheme: l.scheme,
                noisy,
            };
            Diffusion::new(params, &profile[r.clone()])
                .map(Some)
                .map_err(|e| unsupported(e.to_string()))
        };
        let left = make_c(&lb)?;
        let right = make_c(&rb)?;
        let fill_for = |touches_boundary: bool| {
            if touches_boundary {
                l.reservoir
            } else {
                l.handshake
            }
        };
        let wp = WalkerParams {
            cells: block.len(),
            dx,
            diffusion: sys.diffusion,
            dt: sys.dt,
            left_fill: fill_for(block.start == 0),
            right_fill: fill_for(block.end == m),
        };
        let init = &profile[block.clone()];
        let (ld, rd) = (sys.left_density, sys.right_density);
        let (c, k) = (l.coupling, l.substeps);
        Ok(match l.particle {
            ParticleKind::GaussianWalkers => {
                let p = GaussianWalkers::new(wp, init, Fill::Poisson, &mut rng)
                    .map_err(|e| unsupported(e.to_string()))?;
                DiffusionRun::Gaussian(Hybrid::new(Some(p), block, left, right, ld, rd, c, k)?)
            }
            ParticleKind::LatticeWalkers => {
                let p = LatticeWalkers::new(wp, init, Fill::Poisson, &mut rng)
                    .map_err(|e| unsupported(e.to_string()))?;
                DiffusionRun::Lattice(Hybrid::new(Some(p), block, left, right, ld, rd, c, k)?)
            }
            ParticleKind::None => {
                DiffusionRun::Lattice(Hybrid::new(None, 0..0, left, None, ld, rd, c, k)?)
            }
            ParticleKind::Trains => {
                return Err(unsupported(
                    "method.particle = \"trains\" is a train-model method".into(),
                ))
            }
        })
    }
}

macro_rules! each {
    ($s:expr, $h:ident => $e:expr) => {
        match $s {
            DiffusionRun::Lattice($h) => $e,
            DiffusionRun::Gaussian($h) => $e,
        }
    };
}

impl Simulation for DiffusionRun {
    fn observables(&self) -> usize {
        each!(self, h => h.block.len() + h.left.as_ref().map_or(0, |c| c.cells()) + h.right.as_ref().map_or(0, |c| c.cells()))
    }
    fn step(&mut self, rngs: &mut Streams) {
        each!(self, h => h.step(&mut rngs.particles, &mut rngs.continuum))
    }
    fn observe(&self, out: &mut [f64]) -> bool {
        each!(self, h => h.densities(out));
        true
    }
    fn balance(&self) -> MassBalance {
        each!(self, h => h.balance())
    }
    fn negative_events(&self) -> u64 {
        each!(self, h => h.negative_events())
    }
}
