//! The run driver's own cost per step: a toy simulation whose step is one generator word,
//! run through `ar_driver` with and without an interrupt flag (the flag is read, relaxed,
//! before every step), and the article's hybrid step bare and through the driver.

use ar_core::system::{ContinuumKind, Coupling, DiffusionSystem, Layout, ParticleKind, Scheme};
use ar_core::{Fill, Grid};
use ar_coupling::{diffusion::DiffusionRun, MassBalance, Simulation, Streams};
use ar_driver::{Driver, Plan};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::sync::{atomic::AtomicBool, Arc};

/// The cheapest step there is: one word of the continuum stream.
#[derive(Serialize, Deserialize)]
struct Toy(f64);

impl Simulation for Toy {
    fn observables(&self) -> usize {
        1
    }
    fn step(&mut self, rngs: &mut Streams) {
        self.0 = 0.5 * self.0 + (rngs.continuum.random::<u64>() >> 11) as f64;
    }
    fn observe(&self, out: &mut [f64]) -> bool {
        out[0] = self.0;
        true
    }
    fn balance(&self) -> MassBalance {
        MassBalance::default()
    }
    fn negative_events(&self) -> u64 {
        0
    }
}

fn plan(steps: u64) -> Plan {
    Plan::default()
        .with_threads(1)
        .with_steps(steps)
        .with_sample_every(steps / 2)
}

fn toy(c: &mut Criterion) {
    let steps = 1 << 22;
    let mut g = c.benchmark_group("driver_toy_step");
    g.throughput(Throughput::Elements(steps));
    g.sample_size(20);
    let flag = Arc::new(AtomicBool::new(false));
    for (name, with) in [("no_interrupt_flag", false), ("interrupt_flag", true)] {
        g.bench_function(name, |b| {
            b.iter(|| {
                let d = Driver::new(plan(steps)).unwrap();
                let d = if with {
                    d.with_interrupt(flag.clone())
                } else {
                    d
                };
                let f = d.run(|_, _| Ok::<_, String>(Toy(0.0))).unwrap();
                f.into_finished().unwrap().sims[0].0
            })
        });
    }
    g.finish();
}

fn hybrid(c: &mut Criterion) {
    let grid = Grid::new(20, 1.0).unwrap();
    let sys = DiffusionSystem {
        grid,
        diffusion: 1.0,
        left_density: 1000.0,
        right_density: 1000.0,
        dt: 0.025 * grid.dx() * grid.dx(),
        layout: Layout {
            particle: ParticleKind::LatticeWalkers,
            continuum: ContinuumKind::Stochastic,
            scheme: Scheme::Explicit,
            particle_cells: 0..10,
            noisy_faces: None,
            handshake: Fill::Poisson,
            reservoir: Fill::Poisson,
            coupling: Coupling::ParticlesFirst,
            substeps: 1,
        },
        boundaries: Default::default(),
        initial_density: None,
        reactions: Default::default(),
    };
    let steps = 1 << 15;
    let mut g = c.benchmark_group("driver_hybrid_step_m20");
    g.throughput(Throughput::Elements(steps));
    g.sample_size(20);
    g.bench_function("bare_loop", |b| {
        b.iter(|| {
            let mut run = DiffusionRun::new(&sys, 1, 0).unwrap();
            let mut rngs = Streams::new(1, 0);
            for _ in 0..steps {
                run.step(&mut rngs);
            }
            run.balance().current
        })
    });
    let flag = Arc::new(AtomicBool::new(false));
    g.bench_function("driver_with_interrupt_flag", |b| {
        b.iter(|| {
            let d = Driver::new(plan(steps))
                .unwrap()
                .with_interrupt(flag.clone());
            let f = d.run(|seed, r| DiffusionRun::new(&sys, seed, r)).unwrap();
            f.into_finished().unwrap().result.balances[0].current
        })
    });
    g.finish();
}

criterion_group!(benches, toy, hybrid);
criterion_main!(benches);
