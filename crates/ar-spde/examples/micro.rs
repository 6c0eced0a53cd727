use ar_core::seed::{stream, Component};
use ar_core::system::Scheme;
use ar_core::{ContinuumMethod, Edge};
use ar_spde::{Diffusion, DiffusionParams};
use rand::Rng;
use rand_distr::StandardNormal;
use std::hint::black_box;
use std::time::Instant;

fn main() {
    let mut r = stream(1, 0, Component::Other(0));
    for _ in 0..3 {
        let t = Instant::now();
        let mut s = 0.0;
        for _ in 0..50_000_000 { let x: f64 = r.sample(StandardNormal); s += x; }
        black_box(s);
        println!("normal: {:.3} ns", t.elapsed().as_nanos() as f64 / 5e7);
        for (name, scheme, st, lambda) in [("explicit sto", Scheme::Explicit, true, 0.025), ("explicit det", Scheme::Explicit, false, 0.025), ("cn det", Scheme::CrankNicolson, false, 0.5), ("cn sto", Scheme::CrankNicolson, true, 0.5)] {
            let cells = 1000;
            let dx = 1.0 / cells as f64;
            let p = if st { DiffusionParams::stochastic(cells, dx, 1.0, lambda*dx*dx, scheme) } else { DiffusionParams::deterministic(cells, dx, 1.0, lambda*dx*dx, scheme) };
            let rho = 1000.0 / dx;
            let mut d = Diffusion::new(p, &vec![rho; cells]).unwrap();
            let steps = 50_000;
            let t = Instant::now();
            for _ in 0..steps { black_box(d.step(Edge::Density(rho), Edge::Density(rho), &mut r)); }
            println!("{name}: {:.3} ns/cell", t.elapsed().as_nanos() as f64 / (steps * cells) as f64);
        }
    }
}
