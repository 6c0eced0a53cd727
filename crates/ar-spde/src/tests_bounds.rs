//! Walls, rings and the reaction term: exact mass books, the draws they take, the
//! Sherman–Morrison ring solve against a dense solve, and the reaction term by hand.

use crate::{Diffusion, DiffusionParams};
use ar_core::seed::{stream, Component, SimRng};
use ar_core::system::Scheme;
use ar_core::{ContinuumMethod, Edge, Reactions};
use rand::{Rng, RngCore};
use rand_distr::StandardNormal;

fn rng(seed: u64) -> SimRng {
    stream(seed, 0, Component::Continuum)
}

const SCHEMES: [Scheme; 2] = [Scheme::Explicit, Scheme::CrankNicolson];

/// A ring or a walled block conserves its mass to round-off through stochastic steps, with
/// and without reactions (then `mass' = mass + created - destroyed`), and a ring reports no
/// transfer.
#[test]
fn rings_and_walls_keep_the_books() {
    let rates = Reactions {
        creation: 2000.0,
        degradation: 3.0,
    };
    for scheme in SCHEMES {
        for ring in [true, false] {
            for reactions in [Reactions::NONE, rates] {
                for n in [1, 2, 9] {
                    let mut p = DiffusionParams::stochastic(n, 0.1, 1.0, 0.004, scheme)
                        .with_reactions(reactions);
                    if ring {
                        p = p.ring();
                    }
                    let init: Vec<f64> = (0..n).map(|i| 500.0 + 37.0 * i as f64).collect();
                    let mut b = Diffusion::new(p, &init).unwrap();
                    let mut r = rng(n as u64);
                    for _ in 0..200 {
                        let before = b.mass();
                        let (l, rr) = b.step(Edge::wall(), Edge::wall(), &mut r);
                        assert_eq!((l, rr), (0.0, 0.0));
                        let (up, down) = b.reacted();
                        assert!(up >= 0.0 && down >= 0.0);
                        let want = before + up - down;
                        assert!(
                            (b.mass() - want).abs() <= 1e-12 * before,
                            "{scheme:?} ring {ring} n {n}: {} vs {want}",
                            b.mass()
                        );
                    }
                }
            }
        }
    }
}

/// A deterministic ring relaxes to the uniform mean of its start; a walled block too.
#[test]
fn deterministic_rings_and_walled_blocks_relax_to_uniform() {
    for scheme in SCHEMES {
        for ring in [true, false] {
            let mut p = DiffusionParams::deterministic(8, 0.1, 1.0, 0.004, scheme);
            if ring {
                p = p.ring();
            }
            let init = [0.0, 100.0, 0.0, 0.0, 700.0, 0.0, 0.0, 0.0];
            let mut b = Diffusion::new(p, &init).unwrap();
            for _ in 0..3000 {
                b.step(Edge::wall(), Edge::wall(), &mut rng(0));
            }
            for &x in b.densities() {
                assert!((x - 100.0).abs() < 1e-9, "{scheme:?} ring {ring}: {x}");
            }
        }
    }
}

/// One Crank–Nicolson ring step equals the dense solve of
/// `(I - h L_per) x = (I + h L_per) rho` (deterministic), and the explicit ring step the
/// periodic second difference.
#[test]
fn ring_steps_equal_the_periodic_matrices() {
    let n = 5;
    let (dx, lambda) = (0.2, 1.7);
    let init = [3.0, 1.0, 4.0, 1.0, 5.0];
    let lap = |x: &[f64], i: usize| x[(i + n - 1) % n] - 2.0 * x[i] + x[(i + 1) % n];
    // Crank-Nicolson: Gauss-Seidel on the dense periodic system to round-off.
    let p =
        DiffusionParams::deterministic(n, dx, 1.0, lambda * dx * dx, Scheme::CrankNicolson).ring();
    let mut b = Diffusion::new(p, &init).unwrap();
    b.step(Edge::wall(), Edge::wall(), &mut rng(0));
    let h = 0.5 * lambda;
    let rhs: Vec<f64> = (0..n).map(|i| init[i] + h * lap(&init, i)).collect();
    let mut x = init.to_vec();
    for _ in 0..2000 {
        for i in 0..n {
            x[i] = (rhs[i] + h * (x[(i + n - 1) % n] + x[(i + 1) % n])) / (1.0 + 2.0 * h);
        }
    }
    for (a, b) in b.densities().iter().zip(&x) {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
    // Explicit.
    let lam = 0.3;
    let p = DiffusionParams::deterministic(n, dx, 1.0, lam * dx * dx, Scheme::Explicit).ring();
    let mut b = Diffusion::new(p, &init).unwrap();
    b.step(Edge::wall(), Edge::wall(), &mut rng(0));
    for (i, a) in b.densities().iter().enumerate() {
        assert!((a - (init[i] + lam * lap(&init, i))).abs() < 1e-13);
    }
}

/// The reaction term by hand: explicit `rho + dt (k1 - k2 rho) + sqrt(dt (k1 + k2 rho)/dx)
/// xi`, Crank–Nicolson `((1 - a) rho + k1 dt + noise) / (1 + a)` on one walled cell, with
/// the normal drawn before any face noise; a deterministic block draws nothing.
#[test]
fn reaction_term_by_hand() {
    let (dx, dt): (f64, f64) = (0.5, 0.01);
    let rates = Reactions {
        creation: 40.0,
        degradation: 2.0,
    };
    let rho: f64 = 30.0;
    let xi: f64 = rng(9).sample(StandardNormal);
    let noise = (dt * (40.0 + 2.0 * rho) / dx).sqrt() * xi;
    for scheme in SCHEMES {
        let p = DiffusionParams::stochastic(1, dx, 1.0, dt, scheme).with_reactions(rates);
        let mut b = Diffusion::new(p, &[rho]).unwrap();
        b.step(Edge::wall(), Edge::wall(), &mut rng(9));
        let want = match scheme {
            Scheme::Explicit => rho + dt * (40.0 - 2.0 * rho) + noise,
            Scheme::CrankNicolson => {
                let a = dt;
                ((1.0 - a) * rho + 40.0 * dt + noise) / (1.0 + a)
            }
        };
        assert!((b.densities()[0] - want).abs() < 1e-12, "{scheme:?}");
        let (up, down) = b.reacted();
        assert!(((up - down) - (want - rho) * dx).abs() < 1e-12);
        // Deterministic: the mean rate, no draw.
        let p = DiffusionParams::deterministic(1, dx, 1.0, dt, scheme).with_reactions(rates);
        let mut b = Diffusion::new(p, &[rho]).unwrap();
        let mut r = rng(3);
        b.step(Edge::wall(), Edge::wall(), &mut r);
        assert_eq!(r.next_u64(), rng(3).next_u64());
    }
}

/// A wall is no Fick flux and no noise: a stochastic block between two walls draws only
/// its interior faces.
#[test]
fn walls_draw_no_noise() {
    for scheme in SCHEMES {
        let p = DiffusionParams::stochastic(4, 0.1, 1.0, 0.001, scheme);
        let mut b = Diffusion::new(p, &[100.0; 4]).unwrap();
        let mut r = rng(4);
        b.step(Edge::wall(), Edge::wall(), &mut r);
        let mut s = rng(4);
        for _ in 0..3 {
            let _: f64 = s.sample(StandardNormal);
        }
        assert_eq!(r.next_u64(), s.next_u64(), "{scheme:?}");
    }
}
