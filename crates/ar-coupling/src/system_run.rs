//! A run of any system: the type a driver checkpoints and the CLI and Python build.

use crate::diffusion::DiffusionRun;
use crate::exclusion::ExclusionRun;
use crate::train::TrainRun;
use crate::{CouplingError, MassBalance, Simulation, Streams};
use ar_core::system::System;
use serde::{Deserialize, Serialize};

/// A run of either model, serializable for checkpoints.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum SystemRun {
    /// Diffusion.
    Diffusion(Box<DiffusionRun>),
    /// Train model.
    Train(Box<TrainRun>),
    /// Exclusion process.
    Exclusion(Box<ExclusionRun>),
}

impl SystemRun {
    /// Build replica `replica` of master seed `seed` of `sys`.
    ///
    /// # Errors
    /// The coupler's construction error.
    pub fn new(sys: &System, seed: u64, replica: u64) -> Result<Self, CouplingError> {
        Ok(match sys {
            System::Diffusion(s) => {
                SystemRun::Diffusion(Box::new(DiffusionRun::new(s, seed, replica)?))
            }
            System::Train(s) => SystemRun::Train(Box::new(TrainRun::new(s, seed, replica)?)),
            System::Exclusion(s) => {
                SystemRun::Exclusion(Box::new(ExclusionRun::new(s, seed, replica)?))
            }
        })
    }

    fn sim(&self) -> &dyn Simulation {
        match self {
            SystemRun::Diffusion(s) => s.as_ref(),
            SystemRun::Train(s) => s.as_ref(),
            SystemRun::Exclusion(s) => s.as_ref(),
        }
    }
}

impl Simulation for SystemRun {
    fn observables(&self) -> usize {
        self.sim().observables()
    }
    fn step(&mut self, rngs: &mut Streams) {
        match self {
            SystemRun::Diffusion(s) => s.step(rngs),
            SystemRun::Train(s) => s.step(rngs),
            SystemRun::Exclusion(s) => s.step(rngs),
        }
    }
    fn observe(&self, out: &mut [f64]) -> bool {
        self.sim().observe(out)
    }
    fn balance(&self) -> MassBalance {
        self.sim().balance()
    }
    fn negative_events(&self) -> u64 {
        self.sim().negative_events()
    }
}
