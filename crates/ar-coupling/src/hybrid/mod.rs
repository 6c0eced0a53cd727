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

mod builder;
mod couplings;

pub use builder::HybridBuilder;

use crate::{Books, FluxRegister, MassBalance, Simulation, Streams};
use ar_core::system::Coupling;
use ar_core::{Conserved, ContinuumMethod, Edge, ParticleMethod};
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

impl<P: ParticleMethod, C: ContinuumMethod<Q = P::Q>> Hybrid<P, C> {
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
