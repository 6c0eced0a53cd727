//! The reservoir injection of lattice walkers has the mean `lambda g dx` for both fill rules
//! (rounded fills are mean-exact): checked over many steps of an empty block at a stated
//! false-positive rate (5 sigma of the exact standard deviation, two sided: 5.7e-7 per check).

use ar_core::seed::{stream, Component};
use ar_core::{Fill, ParticleMethod};
use ar_particles::{LatticeWalkers, WalkerParams};

fn injection_mean(fill: Fill, g_dx: f64, lambda: f64, draws: u64) -> (f64, f64) {
    let dx = 0.05;
    let p = WalkerParams {
        cells: 1,
        dx,
        diffusion: 1.0,
        dt: lambda * dx * dx,
        left_fill: fill,
        right_fill: fill,
        ..WalkerParams::default()
    };
    let mut rng = stream(9, 0, Component::Other(1));
    let mut sum = 0.0;
    // Injections do not depend on the block's content: one block serves every draw.
    let mut w = LatticeWalkers::from_counts(p, vec![0]).unwrap();
    for _ in 0..draws {
        let c = w.step(g_dx / dx, g_dx / dx, &mut rng);
        sum += (c.left_in + c.right_in) as f64;
    }
    (sum / (2 * draws) as f64, lambda * g_dx)
}

#[test]
fn injections_are_mean_exact() {
    let draws = 400_000;
    for fill in [Fill::Poisson, Fill::Rounded] {
        for g_dx in [0.3, 12.7, 50.0, 50.4, 333.3] {
            let lambda = 0.025;
            let (m, expect) = injection_mean(fill, g_dx, lambda, draws);
            // Variance of one injection: lambda^2 f(1-f) + lambda(1-lambda) g dx (rounded)
            // or lambda g dx (Poisson).
            let f = g_dx - g_dx.floor();
            let var = match fill {
                Fill::Poisson => lambda * g_dx,
                Fill::Rounded => lambda * lambda * f * (1.0 - f) + lambda * (1.0 - lambda) * g_dx,
            };
            let sd = (var / (2 * draws) as f64).sqrt();
            assert!(
                (m - expect).abs() < 5.0 * sd,
                "{fill:?} g dx = {g_dx}: mean {m} vs {expect} (sd {sd})"
            );
        }
    }
}
