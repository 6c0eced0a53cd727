//! [`HybridBuilder`]: the pieces of a [`Hybrid`] and their checks.

use super::{Hybrid, State};
use crate::{Books, CouplingError};
use ar_core::system::Coupling;
use ar_core::{ContinuumMethod, ParticleMethod};
use std::ops::Range;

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
    /// against [`Edge::wall`](ar_core::Edge::wall); a particle block there must have been built with a wall end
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
}
