//! The train-model stochastic hybrid of the article's Figure 6, driven through the library:
//! build it from a `TrainSystem`, run it, and compare the velocity correlations of row
//! j = 6 with the theory.

use ar_core::stats::CovarianceStats;
use ar_core::system::{
    ContinuumKind, Coupling, Layout, ParticleKind, Platform, Scheme, TrainSystem,
};
use ar_core::Fill;
use ar_coupling::{train::TrainRun, Simulation, Streams};

pub fn main() {
    let m = 20;
    let sys = TrainSystem {
        trains: m,
        tau: 1.0,
        left: Platform {
            passengers: 100.0,
            velocity: -1.0,
        },
        right: Platform {
            passengers: 100.0,
            velocity: 1.0,
        },
        dt: 0.05,
        layout: Layout {
            particle: ParticleKind::Trains,
            continuum: ContinuumKind::Stochastic,
            scheme: Scheme::Explicit,
            particle_cells: 0..10,
            noisy_faces: None,
            handshake: Fill::Poisson,
            reservoir: Fill::Poisson,
            coupling: Coupling::ParticlesFirst,
            substeps: 1,
        },
    };
    let mut run = TrainRun::new(&sys, 3, 0).expect("valid system");
    let mut rngs = Streams::new(3, 0);
    let steps = ar_examples::steps(400_000);
    let every = 10;
    let mut v = CovarianceStats::new(m, CovarianceStats::batch_len_for(steps / every, 32));
    let mut obs = vec![0.0; 2 * m];
    for _ in 0..20_000 {
        run.step(&mut rngs);
    }
    for s in 1..=steps {
        run.step(&mut rngs);
        if s % every == 0 && run.observe(&mut obs) {
            v.push(&obs[m..]);
        }
    }
    v.finish();
    let th = ar_theory::train::theory(&sys).expect("theory");
    let j = 5; // row j = 6, 1-based
    println!("i   <dv_i dv_6>  +- err     theory");
    for i in 0..m {
        let e = v.cov(i, j);
        println!(
            "{:2}  {:+.3e}  {:.1e}  {:+.3e}",
            i + 1,
            e.value,
            e.err,
            th.cov_v[(i, j)]
        );
    }
}
