//! The one coupler (docs/algorithms.md; the step is written out in `docs/algorithms.md`).
//!
//! [`Hybrid`] is generic over any [`ParticleMethod`] and [`ContinuumMethod`] that carry the
//! same [`Conserved`] quantity: a particle block (possibly absent) and up to two continuum
//! blocks, one on each side. Pure particle and pure continuum runs are its special cases.
//! Diffusion (walkers + diffusion PDE, mass) and the train model (trains + the train
//! continuum, mass and momentum) are two instances of it.
//!
//! Outer ends are reservoirs (the states given to [`Hybrid::builder`]) or walls
//! ([`HybridBuilder::walls`]: the continuum block there steps against [`Edge::wall`], a
//! particle block there was built with a wall end). On a ring ([`HybridBuilder::ring`])
//! the continuum cells on both sides of the particle block are *one* block that wraps
//! around: it is given as the right block, its local cell 0 is the cell after the
//! particle block and its last cell the one before it, with ordinary faces (flux and
//! noise) across the seam; both of its ends are interfaces, so the hybrid has no outer
//! books. A pure particle or pure continuum ring is a method built as a ring; the hybrid
//! then passes ends that such a method does not read.

use crate::{Books, CouplingError, FluxRegister, MassBalance, Simulation, Streams};
use ar_core::system::Coupling;
use ar_core::{Conserved, ContinuumMethod, Edge, ParticleMethod, Side};
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// The state of a cell of the quantity `P` carries.
type State<P> = <<P as ParticleMethod>::Q as Conserved>::State;
/// The quantity itself.
type Quantity<P> = <P as ParticleMethod>::Q;

/// A particle block and the continuum blocks beside it, stepped in the order of the chosen
/// coupling. Build one with [`Hybrid::builder`].
///
/// Serializes every block and the books (a checkpoint; pair it with the run's
/// [`Streams`]).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(bound(
    serialize = "P: Serialize, C: Serialize",
    deserialize = "P: Deserialize<'de>, C: Deserialize<'de>"
))]
pub struct Hybrid<P: ParticleMethod, C: ContinuumMethod<Q = P::Q>> {
    particles: Option<P>,
    /// Global cells of the particle block (empty without particles).
    block: Range<usize>,
    /// Continuum blocks left and right of the particle block.
    left: Option<C>,
    right: Option<C>,
    /// The outer reservoirs (platforms), left and right.
    boundary: [State<P>; 2],
    /// Which outer ends are walls (left, right).
    #[serde(default)]
    walls: [bool; 2],
    /// A ring: the right block wraps around to the particle block's left end.
    #[serde(default)]
    ring: bool,
    coupling: Coupling,
    substeps: usize,
    books: Books<Quantity<P>>,
    registers: [FluxRegister<Quantity<P>>; 2],
}

/// The pieces of a [`Hybrid`], checked once by [`HybridBuilder::build`].
#[derive(Debug, Clone)]
pub struct HybridBuilder<P: ParticleMethod, C: ContinuumMethod<Q = P::Q>> {
    particles: Option<(Range<usize>, P)>,
    left: Option<C>,
    right: Option<C>,
    boundary: [State<P>; 2],
    walls: [bool; 2],
    ring: bool,
    substeps: Option<(Coupling, usize)>,
}

impl<P: ParticleMethod, C: ContinuumMethod<Q = P::Q>> HybridBuilder<P, C> {
    /// The particle method on the global cells `cells`.
    pub fn particles(mut self, cells: Range<usize>, method: P) -> Self {
        self.particles = Some((cells, method));
        self
    }

    /// The continuum block left of the particle block (cells `0..start`), or the whole
    /// grid of a pure continuum.
    pub fn continuum_left(mut self, method: C) -> Self {
        self.left = Some(method);
        self
    }

    /// The continuum block right of the particle block (cells `end..M`).
    pub fn continuum_right(mut self, method: C) -> Self {
        self.right = Some(method);
        self
    }

    /// Walls at the outer ends marked `true` (left, right): a continuum block there steps
    /// against [`Edge::wall`]; a particle block there must have been built with a wall end
    /// (the reservoir state passed to it is not read).
    pub fn walls(mut self, walls: [bool; 2]) -> Self {
        self.walls = walls;
        self
    }

    /// A ring: with particles, the one continuum block (passed with
    /// [`HybridBuilder::continuum_right`]) runs from the cell after the particle block
    /// around to the cell before it; without particles, or without continuum, the method
    /// itself is a ring.
    pub fn ring(mut self) -> Self {
        self.ring = true;
        self
    }

    /// Unequal steps with refluxing: the continuum steps `substeps` particle steps at once
    /// (docs/algorithms.md). Without this call the coupling is `particles-first` with equal steps.
    pub fn reflux(mut self, substeps: usize) -> Self {
        self.substeps = Some((Coupling::Reflux, substeps));
        self
    }

    /// Unequal steps whose particle transfer enters the continuum's implicit solve (the
    /// `implicit-reflux` coupling, `docs/refluxing.md`): the continuum steps `substeps`
    /// particle steps at once with the interface closed, the handshake follows that step and
    /// the transfer so far, and the transfer is given to the continuum by
    /// [`ContinuumMethod::amend_transfer`].
    pub fn implicit_reflux(mut self, substeps: usize) -> Self {
        self.substeps = Some((Coupling::ImplicitReflux, substeps));
        self
    }

    /// The coupling `coupling` with `substeps` particle steps per continuum step
    /// (`particles-first` takes `substeps = 1` only).
    ///
    /// # Errors
    /// [`CouplingError::SubstepsNeedUnequalSteps`] for `particles-first` with
    /// `substeps != 1`.
    pub fn coupling(self, coupling: Coupling, substeps: usize) -> Result<Self, CouplingError> {
        Ok(match coupling {
            Coupling::ParticlesFirst if substeps == 1 => self,
            Coupling::ParticlesFirst => {
                return Err(CouplingError::SubstepsNeedUnequalSteps { substeps })
            }
            Coupling::Reflux => self.reflux(substeps),
            Coupling::ImplicitReflux => self.implicit_reflux(substeps),
        })
    }

    /// Check the pieces and compose them.
    ///
    /// # Errors
    /// [`CouplingError`] if the blocks do not tile the grid as stated (on a ring with
    /// particles: a left block given), the methods differ in cell width, the continuum
    /// step is not `substeps` particle steps, or there is nothing to step.
    pub fn build(self) -> Result<Hybrid<P, C>, CouplingError> {
        let (coupling, substeps) = match self.substeps {
            None => (Coupling::ParticlesFirst, 1),
            Some((_, 0)) => return Err(CouplingError::NoSubsteps),
            Some(ck) => ck,
        };
        let (block, particles) = match self.particles {
            Some((b, p)) => (b, Some(p)),
            None => (0..0, None),
        };
        let blocks = [self.left.as_ref(), self.right.as_ref()];
        if let Some(p) = &particles {
            if p.cells() != block.len() || block.is_empty() {
                return Err(CouplingError::BlockSize {
                    method: p.cells(),
                    block: block.len(),
                });
            }
            let left = blocks[0].map_or(0, |c| c.cells());
            if self.ring && self.left.is_some() {
                return Err(CouplingError::RingLeftBlock);
            }
            if self.ring && coupling == Coupling::ImplicitReflux && self.right.is_some() {
                return Err(CouplingError::RingImplicitReflux);
            }
            if !self.ring && left != block.start {
                return Err(CouplingError::Tiling {
                    left,
                    start: block.start,
                });
            }
            for c in blocks.into_iter().flatten() {
                if !close(c.dx(), p.dx()) {
                    return Err(CouplingError::CellWidth {
                        particles: p.dx(),
                        continuum: c.dx(),
                    });
                }
                if !close(c.dt(), p.dt() * substeps as f64) {
                    return Err(CouplingError::TimeStep {
                        particles: p.dt(),
                        continuum: c.dt(),
                        substeps,
                    });
                }
            }
        } else {
            if self.left.is_none() {
                return Err(CouplingError::NothingToStep);
            }
            if self.right.is_some() {
                return Err(CouplingError::PureContinuumRight);
            }
        }
        let mut h = Hybrid {
            particles,
            block,
            left: self.left,
            right: self.right,
            boundary: self.boundary,
            walls: self.walls,
            ring: self.ring,
            coupling,
            substeps,
            books: Books::default(),
            registers: Default::default(),
        };
        h.books = Books::new(h.content());
        Ok(h)
    }
}

/// Equal to round-off (the builders compute both sides from one grid and one `dt`).
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
}

impl<P: ParticleMethod, C: ContinuumMethod<Q = P::Q>> Hybrid<P, C> {
    /// Start a hybrid whose outer reservoirs (platforms) are in states `left` and `right`.
    pub fn builder(left: State<P>, right: State<P>) -> HybridBuilder<P, C> {
        HybridBuilder {
            particles: None,
            left: None,
            right: None,
            boundary: [left, right],
            walls: [false; 2],
            ring: false,
            substeps: None,
        }
    }

    /// Everything the system holds: particles plus continuum content.
    pub fn content(&self) -> P::Q {
        let mut q = self
            .particles
            .as_ref()
            .map_or_else(Default::default, |p| p.content());
        for c in [&self.left, &self.right].into_iter().flatten() {
            q += c.content();
        }
        q
    }

    /// The particle method, if any.
    pub fn particles(&self) -> Option<&P> {
        self.particles.as_ref()
    }

    /// The global cells of the particle block (empty without particles).
    pub fn block(&self) -> Range<usize> {
        self.block.clone()
    }

    /// The continuum blocks (left, right).
    pub fn continuum(&self) -> (Option<&C>, Option<&C>) {
        (self.left.as_ref(), self.right.as_ref())
    }

    /// Number of cells of the whole grid.
    pub fn cells(&self) -> usize {
        self.block.len()
            + [&self.left, &self.right]
                .into_iter()
                .flatten()
                .map(|c| c.cells())
                .sum::<usize>()
    }

    /// The books since construction (the current content with [`Hybrid::content`]).
    pub fn books(&self) -> &Books<P::Q> {
        &self.books
    }

    /// Negative-density events in the continuum blocks.
    pub fn negative_events(&self) -> u64 {
        [&self.left, &self.right]
            .into_iter()
            .flatten()
            .map(|c| c.negative_events())
            .sum()
    }

    /// Write every cell's observables, component `c` of global cell `i` at `out[c M + i]`.
    /// Returns `false` if a sample is not valid (an empty train).
    pub fn write(&self, out: &mut [f64]) -> bool {
        let m = self.cells();
        let mut ok = true;
        let mut k = 0;
        if let Some(c) = &self.left {
            ok &= c.observe(&mut out[k..], m);
            k += c.cells();
        }
        if let Some(p) = &self.particles {
            ok &= p.observe(&mut out[k..], m);
            k += p.cells();
        }
        if let Some(c) = &self.right {
            ok &= c.observe(&mut out[k..], m);
        }
        if self.ring && self.particles.is_some() {
            // Written from the particle block's first cell on: rotate to global order.
            for c in 0..P::Q::OBSERVABLES {
                out[c * m..(c + 1) * m].rotate_right(self.block.start);
            }
        }
        ok
    }

    /// The edge of a continuum block at outer end `side` (0 left, 1 right).
    fn outer_edge(&self, side: usize) -> Edge<P::Q> {
        if self.walls[side] || self.ring {
            Edge::wall()
        } else {
            Edge::Density(self.boundary[side])
        }
    }

    /// One continuum step (`substeps` particle steps).
    pub fn advance<R: Rng + ?Sized>(&mut self, rng_particles: &mut R, rng_continuum: &mut R) {
        if self.particles.is_none() {
            let (el, er) = (self.outer_edge(0), self.outer_edge(1));
            let c = self.left.as_mut().expect("checked when built");
            let (jl, jr) = c.step(el, er, rng_continuum);
            self.books.add_left(jl);
            self.books.add_right(jr);
            self.books.add_reacted(c.reacted());
            return;
        }
        match self.coupling {
            Coupling::ParticlesFirst => self.step_particles_first(rng_particles, rng_continuum),
            Coupling::Reflux => self.step_reflux(rng_particles, rng_continuum),
            Coupling::ImplicitReflux => self.step_implicit_reflux(rng_particles, rng_continuum),
        }
    }

    /// The handshake (or outer reservoir) states beyond the particle block's two ends.
    fn edge_states(&self) -> (State<P>, State<P>) {
        let before = if self.ring { &self.right } else { &self.left };
        let l = before
            .as_ref()
            .map_or(self.boundary[0], |c| c.state(c.cells() - 1));
        let r = self.right.as_ref().map_or(self.boundary[1], |c| c.state(0));
        (l, r)
    }

    /// Whether the particle block's left and right ends are interfaces.
    fn interfaces(&self) -> (bool, bool) {
        let r = self.right.is_some();
        (self.left.is_some() || (self.ring && r), r)
    }

    /// Move the particles once and book what crossed the outer faces; returns the net
    /// transfers into the left and right continuum blocks (zero where there is none).
    fn particle_step<R: Rng + ?Sized>(
        &mut self,
        gl: State<P>,
        gr: State<P>,
        rng: &mut R,
    ) -> (P::Q, P::Q) {
        let (il, ir) = self.interfaces();
        let p = self.particles.as_mut().expect("hybrid has particles");
        let c = p.step(gl, gr, rng);
        self.books.add_reacted(p.reacted());
        let to_left = self.books.particles_left(&c, il);
        let to_right = self.books.particles_right(&c, ir);
        (to_left, to_right)
    }

    fn step_particles_first<R: Rng + ?Sized>(&mut self, rp: &mut R, rc: &mut R) {
        let (gl, gr) = self.edge_states();
        let (to_left, to_right) = self.particle_step(gl, gr, rp);
        let (el, er) = (self.outer_edge(0), self.outer_edge(1));
        if self.ring {
            // One block from the particle block's right end around to its left end.
            if let Some(c) = self.right.as_mut() {
                c.step(Edge::Transfer(to_right), Edge::Transfer(to_left), rc);
                self.books.add_reacted(c.reacted());
            }
            return;
        }
        if let Some(c) = self.left.as_mut() {
            let (jl, _) = c.step(el, Edge::Transfer(to_left), rc);
            self.books.add_left(jl);
            self.books.add_reacted(c.reacted());
        }
        if let Some(c) = self.right.as_mut() {
            let (_, jr) = c.step(Edge::Transfer(to_right), er, rc);
            self.books.add_right(jr);
            self.books.add_reacted(c.reacted());
        }
    }

    fn step_reflux<R: Rng + ?Sized>(&mut self, rp: &mut R, rc: &mut R) {
        let p = self.particles.as_ref().expect("hybrid has particles");
        let (ghost_l, ghost_r) = (p.end_state(Side::Left), p.end_state(Side::Right));
        let (old_l, old_r) = self.edge_states();
        let [bl, br] = self.boundary;
        let (el, er) = (self.outer_edge(0), self.outer_edge(1));
        for r in &mut self.registers {
            r.reset();
        }
        // 1. Provisional continuum steps, the particle cells next to the interfaces as
        //    ghosts; the registers hold the continuum's own transfers into its blocks
        //    (register 0 at the particle block's left end, 1 at its right end).
        if self.ring {
            if let Some(c) = self.right.as_mut() {
                let (jl, jr) = c.step(Edge::Density(ghost_r), Edge::Density(ghost_l), rc);
                self.books.add_reacted(c.reacted());
                self.registers[1].add_continuum(jl);
                self.registers[0].add_continuum(jr);
            }
        } else {
            if let Some(c) = self.left.as_mut() {
                let (jl, jr) = c.step(el, Edge::Density(ghost_l), rc);
                self.books.add_left(jl);
                self.books.add_reacted(c.reacted());
                self.registers[0].add_continuum(jr);
            }
            if let Some(c) = self.right.as_mut() {
                let (jl, jr) = c.step(Edge::Density(ghost_r), er, rc);
                self.books.add_right(jr);
                self.books.add_reacted(c.reacted());
                self.registers[1].add_continuum(jl);
            }
        }
        let (prov_l, prov_r) = self.edge_states();
        // 2. Particle substeps, handshakes interpolated linearly in time (an outer
        //    reservoir is passed as it is, not through the interpolation).
        let k = self.substeps as f64;
        let (has_l, has_r) = self.interfaces();
        for s in 0..self.substeps {
            let t = s as f64 / k;
            let gl = if has_l {
                P::Q::lerp(old_l, prov_l, t)
            } else {
                bl
            };
            let gr = if has_r {
                P::Q::lerp(old_r, prov_r, t)
            } else {
                br
            };
            let (to_left, to_right) = self.particle_step(gl, gr, rp);
            self.registers[0].add_particles(to_left);
            self.registers[1].add_particles(to_right);
        }
        // 3. Reflux: replace the continuum's interface transfer by the particles'.
        let before = if self.ring {
            &mut self.right
        } else {
            &mut self.left
        };
        if let Some(c) = before.as_mut() {
            c.add(c.cells() - 1, self.registers[0].correction());
        }
        if let Some(c) = self.right.as_mut() {
            c.add(0, self.registers[1].correction());
        }
    }
}

impl<P: ParticleMethod, C: ContinuumMethod<Q = P::Q>> Hybrid<P, C> {
    /// `implicit-reflux` (docs/refluxing.md, docs/algorithms.md): one continuum step with the
    /// interface closed (`Edge::Transfer` of nothing: no Fick flux, no noise there), `K`
    /// particle substeps whose handshake `s` is the continuum interface cell interpolated to
    /// `s/K` between its old and new states and shifted by the particle transfer so far at
    /// the continuum's own response to it, then the summed transfer given to the continuum
    /// through its implicit operator ([`ContinuumMethod::amend_transfer`]), which books any
    /// change it makes at the block's outer face.
    fn step_implicit_reflux<R: Rng + ?Sized>(&mut self, rp: &mut R, rc: &mut R) {
        let (old_l, old_r) = self.edge_states();
        let [bl, br] = self.boundary;
        let (el, er) = (self.outer_edge(0), self.outer_edge(1));
        let none = Edge::Transfer(P::Q::default());
        for r in &mut self.registers {
            r.reset();
        }
        // 1. The continuum step with the interfaces closed.
        if let Some(c) = self.left.as_mut() {
            let (jl, _) = c.step(el, none, rc);
            self.books.add_left(jl);
            self.books.add_reacted(c.reacted());
        }
        if let Some(c) = self.right.as_mut() {
            let (_, jr) = c.step(none, er, rc);
            self.books.add_right(jr);
            self.books.add_reacted(c.reacted());
        }
        let (new_l, new_r) = self.edge_states();
        let resp_l = self
            .left
            .as_ref()
            .map_or(0.0, |c| c.transfer_response(Side::Right));
        let resp_r = self
            .right
            .as_ref()
            .map_or(0.0, |c| c.transfer_response(Side::Left));
        // 2. Particle substeps against the interpolated, transfer-shifted handshakes.
        let k = self.substeps as f64;
        let (has_l, has_r) = (self.left.is_some(), self.right.is_some());
        for s in 0..self.substeps {
            let t = s as f64 / k;
            let gl = if has_l {
                let so_far = self.registers[0].particle_transfer();
                P::Q::shift(P::Q::lerp(old_l, new_l, t), so_far, resp_l)
            } else {
                bl
            };
            let gr = if has_r {
                let so_far = self.registers[1].particle_transfer();
                P::Q::shift(P::Q::lerp(old_r, new_r, t), so_far, resp_r)
            } else {
                br
            };
            let (to_left, to_right) = self.particle_step(gl, gr, rp);
            self.registers[0].add_particles(to_left);
            self.registers[1].add_particles(to_right);
        }
        // 3. The transfer through the continuum's implicit operator.
        if let Some(c) = self.left.as_mut() {
            let far = c.amend_transfer(Side::Right, self.registers[0].particle_transfer());
            self.books.add_left(far);
        }
        if let Some(c) = self.right.as_mut() {
            let far = c.amend_transfer(Side::Left, self.registers[1].particle_transfer());
            self.books.add_right(far);
        }
    }
}

impl<P, C> Simulation for Hybrid<P, C>
where
    P: ParticleMethod,
    C: ContinuumMethod<Q = P::Q>,
{
    fn observables(&self) -> usize {
        P::Q::OBSERVABLES * self.cells()
    }
    fn step(&mut self, rngs: &mut Streams) {
        self.advance(&mut rngs.particles, &mut rngs.continuum)
    }
    fn observe(&self, out: &mut [f64]) -> bool {
        self.write(out)
    }
    fn balance(&self) -> MassBalance {
        self.books.mass(self.content())
    }
    fn negative_events(&self) -> u64 {
        Hybrid::negative_events(self)
    }
}
