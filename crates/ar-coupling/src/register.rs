use serde::{Deserialize, Serialize};

/// The mass books of a run (SPEC §4): total mass = particles + continuum mass.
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
}

impl MassBalance {
    /// `current - initial - (in - out)`: zero to round-off when mass is conserved.
    pub fn discrepancy(&self) -> f64 {
        self.current
            - self.initial
            - (self.left_in + self.right_in - self.left_out - self.right_out)
    }

    /// Record a signed transfer `j` into the domain through the left outer face.
    pub fn add_left(&mut self, j: f64) {
        if j >= 0.0 {
            self.left_in += j
        } else {
            self.left_out -= j
        }
    }

    /// Record a signed transfer `j` into the domain through the right outer face.
    pub fn add_right(&mut self, j: f64) {
        if j >= 0.0 {
            self.right_in += j
        } else {
            self.right_out -= j
        }
    }
}

/// A flux register for one coupling interface (block-structured AMR, refluxing): it is
/// reset at the start of a continuum step, receives the continuum's own transfer through
/// the interface and the particles' transfers over the substeps, and yields the correction
/// `particles - continuum` to apply to the continuum cell next to the interface.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct FluxRegister {
    continuum: f64,
    particles: f64,
}

impl FluxRegister {
    /// Start a continuum step.
    pub fn reset(&mut self) {
        *self = Self::default();
    }
    /// The continuum's own transfer into its block across the interface.
    pub fn add_continuum(&mut self, j: f64) {
        self.continuum += j;
    }
    /// One substep's net particle transfer into the continuum block.
    pub fn add_particles(&mut self, j: f64) {
        self.particles += j;
    }
    /// The reflux correction: mass to add to the continuum cell next to the interface.
    pub fn correction(&self) -> f64 {
        self.particles - self.continuum
    }
    /// Particle transfer summed over the substeps.
    pub fn particle_transfer(&self) -> f64 {
        self.particles
    }
}
