//! The narrow interfaces through which a coupler drives one method over one block of cells.
//!
//! A block is a contiguous run of cells `0..cells` (local numbering) with a face at each
//! end. The coupler tells a method, for each step, what lies beyond each end ([`Edge`] for a
//! continuum block, a reservoir density for a particle block) and reads back what crossed
//! those end faces. Neither the particle crate nor the continuum crate knows the other.

use rand::Rng;

/// What lies beyond one end face of a continuum block during one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Edge {
    /// A reservoir or ghost cell of this density (number per unit length), one `dx` away:
    /// the face flux is Fick's law across the face (plus noise on a noisy face).
    Density(f64),
    /// The net number of particles that crossed the end face *into* the block during the
    /// step, prescribed by the coupler (the particle transfer of flux coupling, SPEC §4).
    Transfer(f64),
}

/// Particles that crossed a particle block's two end faces during one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Crossings {
    /// Walkers that entered through the left end face (from the left reservoir/handshake).
    pub left_in: u64,
    /// Walkers that left through the left end face.
    pub left_out: u64,
    /// Walkers that entered through the right end face.
    pub right_in: u64,
    /// Walkers that left through the right end face.
    pub right_out: u64,
}

impl Crossings {
    /// Net number that entered through the left face.
    pub fn left_net_in(&self) -> i64 {
        self.left_in as i64 - self.left_out as i64
    }
    /// Net number that entered through the right face.
    pub fn right_net_in(&self) -> i64 {
        self.right_in as i64 - self.right_out as i64
    }
    /// Component-wise sum (accumulating over substeps).
    pub fn add(&mut self, other: &Crossings) {
        self.left_in += other.left_in;
        self.left_out += other.left_out;
        self.right_in += other.right_in;
        self.right_out += other.right_out;
    }
}

/// A particle method for diffusion over a block of `cells()` cells of width `dx()`.
///
/// Each end of the block has a reservoir cell (an outer Dirichlet reservoir or a handshake
/// cell of the continuum) that the method refills every step, by the fill rule it was built
/// with, from the density the coupler passes in. Particles that leave the block are
/// removed; reservoir particles that end inside join it.
pub trait ParticleMethod {
    /// Number of cells in the block.
    fn cells(&self) -> usize;
    /// Cell width.
    fn dx(&self) -> f64;
    /// Particles per cell, current after the last step.
    fn counts(&self) -> &[u64];
    /// Total number of particles in the block.
    fn total(&self) -> u64 {
        self.counts().iter().sum()
    }
    /// Advance one step with reservoir densities `left` and `right` beyond the end faces.
    fn step<R: Rng + ?Sized>(&mut self, left: f64, right: f64, rng: &mut R) -> Crossings;
}

/// A continuum method for diffusion over a block of `cells()` cells.
pub trait ContinuumMethod {
    /// Number of cells in the block.
    fn cells(&self) -> usize;
    /// Cell width.
    fn dx(&self) -> f64;
    /// The method's time step.
    fn dt(&self) -> f64;
    /// Cell densities (number per unit length).
    fn densities(&self) -> &[f64];
    /// Add `mass` particles to cell `i` (its density changes by `mass / dx`): the reflux
    /// correction of a flux register.
    fn add_mass(&mut self, i: usize, mass: f64);
    /// Advance one step. Returns the mass (number of particles) that entered the block
    /// through its left and right end faces during the step (negative: left it).
    fn step<R: Rng + ?Sized>(&mut self, left: Edge, right: Edge, rng: &mut R) -> (f64, f64);
    /// How many times a cell density was found negative after a step (SPEC §3).
    fn negative_events(&self) -> u64;
    /// Total mass `sum rho_i dx`.
    fn mass(&self) -> f64 {
        self.densities().iter().sum::<f64>() * self.dx()
    }
}
