//! The books of a run (mass, and momentum for trains) and the flux register of refluxing.

use ar_core::{Conserved, Crossings, MassMomentum};
use serde::{Deserialize, Serialize};

/// The mass books of a run (docs/algorithms.md): total mass = particles + continuum mass.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct MassBalance {
    /// Total mass at construction.
    pub initial: f64,
    /// Total mass now (a run keeps the other books and sums this one when they are read).
    pub current: f64,
    /// Mass that entered through the left outer boundary.
    pub left_in: f64,
    /// Mass that left through the left outer boundary.
    pub left_out: f64,
    /// Mass that entered through the right outer boundary.
    pub right_in: f64,
    /// Mass that left through the right outer boundary.
    pub right_out: f64,
    /// Mass carried from the particle block into the continuum, summed over interfaces.
    pub interface_to_continuum: f64,
    /// Mass carried from the continuum into the particle block.
    pub interface_to_particles: f64,
    /// Mass the reactions created (walkers born; the positive part of the continuum's
    /// reaction term, cell by cell).
    #[serde(default)]
    pub created: f64,
    /// Mass the reactions destroyed.
    #[serde(default)]
    pub destroyed: f64,
}

impl MassBalance {
    /// `current - initial - (in - out) - (created - destroyed)`: zero to round-off when the
    /// books close.
    pub fn discrepancy(&self) -> f64 {
        self.current
            - self.initial
            - (self.left_in + self.right_in - self.left_out - self.right_out)
            - (self.created - self.destroyed)
    }

    /// Add the books of another run (replicas summed).
    pub fn add(&mut self, o: &MassBalance) {
        self.initial += o.initial;
        self.current += o.current;
        self.left_in += o.left_in;
        self.left_out += o.left_out;
        self.right_in += o.right_in;
        self.right_out += o.right_out;
        self.interface_to_continuum += o.interface_to_continuum;
        self.interface_to_particles += o.interface_to_particles;
        self.created += o.created;
        self.destroyed += o.destroyed;
    }
}

/// The momentum books of a train run: total momentum = `sum N_i v_i` of the particle trains
/// plus `sum p_i` of the continuum trains.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct MomentumBalance {
    /// Total momentum at construction.
    pub initial: f64,
    /// Total momentum now.
    pub current: f64,
    /// Momentum that entered through the two outer faces.
    pub boundary_in: f64,
    /// Momentum that left through the two outer faces.
    pub boundary_out: f64,
}

impl MomentumBalance {
    /// `current - initial - (in - out)`: zero to round-off.
    pub fn discrepancy(&self) -> f64 {
        self.current - self.initial - (self.boundary_in - self.boundary_out)
    }
}

/// The books of any conserved quantity: what crossed the outer faces and the interfaces.
/// The current content is not kept (summing it every step costs); [`Books::mass`] and
/// [`Books::momentum`] take it when the books are read.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct Books<Q: Conserved> {
    /// Content at construction.
    pub initial: Q,
    /// Entered through the left outer face.
    pub left_in: Q,
    /// Left through the left outer face.
    pub left_out: Q,
    /// Entered through the right outer face.
    pub right_in: Q,
    /// Left through the right outer face.
    pub right_out: Q,
    /// Carried from the particle block into the continuum, over all interfaces.
    pub to_continuum: Q,
    /// Carried from the continuum into the particle block.
    pub to_particles: Q,
    /// Created by reactions.
    #[serde(default)]
    pub created: Q,
    /// Destroyed by reactions.
    #[serde(default)]
    pub destroyed: Q,
}

impl<Q: Conserved> Books<Q> {
    /// Books that start from `initial`.
    pub fn new(initial: Q) -> Self {
        Self {
            initial,
            ..Self::default()
        }
    }

    /// A signed transfer `j` into the domain through the left outer face.
    pub fn add_left(&mut self, j: Q) {
        let (i, o) = j.split();
        self.left_in += i;
        self.left_out += o;
    }

    /// A signed transfer `j` into the domain through the right outer face.
    pub fn add_right(&mut self, j: Q) {
        let (i, o) = j.split();
        self.right_in += i;
        self.right_out += o;
    }

    /// What a method's reactions created and destroyed in one step.
    pub fn add_reacted(&mut self, (created, destroyed): (Q, Q)) {
        self.created += created;
        self.destroyed += destroyed;
    }

    /// A particle step's crossings of its left end face, an interface when `interface`;
    /// returns the net amount into the continuum block there (zero at an outer face).
    pub fn particles_left(&mut self, c: &Crossings<Q>, interface: bool) -> Q {
        if interface {
            self.to_continuum += c.left_out;
            self.to_particles += c.left_in;
            c.left_out - c.left_in
        } else {
            Self::outer(&mut self.left_in, &mut self.left_out, c.left_in, c.left_out);
            Q::default()
        }
    }

    /// As [`Books::particles_left`] for the right end face.
    pub fn particles_right(&mut self, c: &Crossings<Q>, interface: bool) -> Q {
        if interface {
            self.to_continuum += c.right_out;
            self.to_particles += c.right_in;
            c.right_out - c.right_in
        } else {
            Self::outer(
                &mut self.right_in,
                &mut self.right_out,
                c.right_in,
                c.right_out,
            );
            Q::default()
        }
    }

    /// Book what particles carried in and out through an outer face, keeping both books
    /// non-negative component by component (a passenger carries negative momentum when its
    /// velocity is negative).
    fn outer(book_in: &mut Q, book_out: &mut Q, came_in: Q, went_out: Q) {
        let (a, b) = came_in.split();
        let (c, d) = went_out.split();
        *book_in += a;
        *book_out += b;
        *book_out += c;
        *book_in += d;
    }

    /// The mass books, with the current content `current`.
    pub fn mass(&self, current: Q) -> MassBalance {
        MassBalance {
            initial: self.initial.mass(),
            current: current.mass(),
            left_in: self.left_in.mass(),
            left_out: self.left_out.mass(),
            right_in: self.right_in.mass(),
            right_out: self.right_out.mass(),
            interface_to_continuum: self.to_continuum.mass(),
            interface_to_particles: self.to_particles.mass(),
            created: self.created.mass(),
            destroyed: self.destroyed.mass(),
        }
    }
}

impl Books<MassMomentum> {
    /// The momentum books, with the current content `current`.
    pub fn momentum(&self, current: MassMomentum) -> MomentumBalance {
        MomentumBalance {
            initial: self.initial.momentum,
            current: current.momentum,
            boundary_in: self.left_in.momentum + self.right_in.momentum,
            boundary_out: self.left_out.momentum + self.right_out.momentum,
        }
    }
}

/// A flux register for one coupling interface (block-structured AMR, refluxing): it is
/// reset at the start of a continuum step, receives the continuum's own transfer through
/// the interface and the particles' transfers over the substeps, and yields the correction
/// `particles - continuum` to apply to the continuum cell next to the interface.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct FluxRegister<Q: Conserved = f64> {
    continuum: Q,
    particles: Q,
}

impl<Q: Conserved> FluxRegister<Q> {
    /// Start a continuum step.
    pub fn reset(&mut self) {
        *self = Self::default();
    }
    /// The continuum's own transfer into its block across the interface.
    pub fn add_continuum(&mut self, j: Q) {
        self.continuum += j;
    }
    /// One substep's net particle transfer into the continuum block.
    pub fn add_particles(&mut self, j: Q) {
        self.particles += j;
    }
    /// The reflux correction: the amount to add to the continuum cell next to the interface.
    pub fn correction(&self) -> Q {
        self.particles - self.continuum
    }
    /// Particle transfer summed over the substeps.
    pub fn particle_transfer(&self) -> Q {
        self.particles
    }
}
