//! The train-model stochastic hybrid of the article's Figure 6, driven through the library:
//! build it from a `TrainSystem`, run it with the run driver, and compare the velocity
//! correlations of row j = 6 with the theory.

use ar_core::system::{
    ContinuumKind, Coupling, Layout, ParticleKind, Platform, Scheme, TrainSystem,
};
use ar_core::Fill;
use ar_coupling::train::TrainRun;
use ar_driver::{Driver, Plan};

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
    // 20 000 steps of burn-in, then a sample every 10 steps; the second half of the
    // observables are velocities, which get statistics of their own.
    let plan = Plan::default()
        .with_seed(3)
        .with_burn_in(20_000)
        .with_steps(ar_examples::steps(400_000))
        .with_sample_every(10)
        .with_velocities(true);
    let run = Driver::new(plan)
        .expect("valid plan")
        .run(|seed, replica| TrainRun::new(&sys, seed, replica))
        .and_then(|o| o.into_finished())
        .expect("run");
    let v = run.result.velocity.as_ref().expect("velocities");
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
