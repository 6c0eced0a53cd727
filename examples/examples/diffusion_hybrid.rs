//! Compose a hybrid by hand: lattice walkers on cells 1..10, a fluctuating Crank–Nicolson
//! PDE on 11..20, refluxing with the continuum taking 4 particle steps per step. Run it,
//! through the run driver, then hold its variance profile against the exact theory of the
//! same system.

use ar_core::seed::{stream, Component};
use ar_core::system::{ContinuumKind, Coupling, DiffusionSystem, Layout, ParticleKind, Scheme};
use ar_core::{Fill, Grid};
use ar_coupling::{CouplingError, Hybrid};
use ar_driver::{Driver, Plan};
use ar_particles::{LatticeWalkers, WalkerParams};
use ar_spde::{Diffusion, DiffusionParams};

pub fn main() {
    let (cells, interface, rho, k) = (20, 10, 1000.0, 4);
    let grid = Grid::new(cells, 1.0).expect("grid");
    let dx = grid.dx();
    let dt = 0.025 * dx * dx; // particle step: lambda = 0.025
    let build = |seed, replica| -> Result<Hybrid<LatticeWalkers, Diffusion>, CouplingError> {
        // The particle block: its right end is the handshake (Poisson fill).
        let walkers = WalkerParams {
            cells: interface,
            dx,
            diffusion: 1.0,
            dt,
            left_fill: Fill::Poisson,
            right_fill: Fill::Poisson,
            ..WalkerParams::default()
        };
        let mut init = stream(seed, replica, Component::Initial);
        let particles =
            LatticeWalkers::new(walkers, &[rho; 10], Fill::Poisson, &mut init).expect("walkers");
        // The continuum block steps K dt.
        let pde = DiffusionParams::stochastic(
            cells - interface,
            dx,
            1.0,
            k as f64 * dt,
            Scheme::CrankNicolson,
        );
        let continuum = Diffusion::new(pde, &[rho; 10]).expect("pde");
        // Reservoirs at rho on both sides; the builder checks dx and that K dt is the PDE
        // step. A `Hybrid` is a `Simulation`: the driver runs it as it is.
        Hybrid::builder(rho, rho)
            .particles(0..interface, particles)
            .continuum_right(continuum)
            .reflux(k)
            .build()
    };

    // The driver steps it (5000 steps of burn-in), samples every step, cuts 32 batches.
    let plan = Plan::default()
        .with_seed(7)
        .with_burn_in(5_000)
        .with_steps(ar_examples::steps(200_000));
    let run = Driver::new(plan)
        .expect("valid plan")
        .run(build)
        .and_then(|o| o.into_finished())
        .expect("run");
    let stats = &run.result.density;

    // The same system as a description, for the theory.
    let sys = DiffusionSystem {
        grid,
        diffusion: 1.0,
        left_density: rho,
        right_density: rho,
        dt,
        layout: Layout {
            particle: ParticleKind::LatticeWalkers,
            continuum: ContinuumKind::Stochastic,
            scheme: Scheme::CrankNicolson,
            particle_cells: 0..interface,
            noisy_faces: None,
            handshake: Fill::Poisson,
            reservoir: Fill::Poisson,
            coupling: Coupling::Reflux,
            substeps: k,
        },
        boundaries: Default::default(),
        initial_density: None,
        reactions: Default::default(),
    };
    let th = ar_theory::diffusion::diffusion(&sys).expect("exact theory");
    let rdx = rho / dx;
    println!("cell  var/(rho/dx)  +- err   theory   z");
    let mut worst: f64 = 0.0;
    for i in 0..cells {
        let v = stats.cov(i, i);
        let t = th.cov[i * cells + i];
        let z = (v.value - t) / v.err;
        worst = worst.max(z.abs());
        println!(
            "{:4}  {:.4}  {:.4}  {:.4}  {:+.2}",
            i + 1,
            v.value / rdx,
            v.err / rdx,
            t / rdx,
            z
        );
    }
    let b = run.result.balances[0];
    println!(
        "max |z| = {worst:.2}; mass discrepancy {:.2e} of {:.0} moved",
        b.discrepancy(),
        b.left_in + b.right_in
    );
}
