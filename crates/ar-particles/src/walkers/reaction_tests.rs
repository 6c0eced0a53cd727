//! Walls, rings and reactions of both walker methods: exact bookkeeping, the mirrored and
//! wrapped positions of scripted steps, and the draws a wall or ring saves.

use crate::{GaussianWalkers, LatticeWalkers, ParticleError, WalkerParams};
use ar_core::{seed, Boundary, ParticleMethod, Reactions};
use rand::RngCore;

fn params(cells: usize, ends: [Boundary; 2], reactions: Reactions) -> WalkerParams {
    let dx = 0.1;
    WalkerParams {
        cells,
        dx,
        diffusion: 1.0,
        dt: 0.2 * dx * dx,
        left_boundary: ends[0],
        right_boundary: ends[1],
        reactions,
        ..WalkerParams::default()
    }
}

const WALLS: [Boundary; 2] = [Boundary::Wall, Boundary::Wall];
const RING: [Boundary; 2] = [Boundary::Periodic, Boundary::Periodic];

#[test]
fn periodic_needs_both_ends() {
    let p = params(4, [Boundary::Periodic, Boundary::Wall], Reactions::NONE);
    assert_eq!(
        LatticeWalkers::from_counts(p, vec![1; 4]).unwrap_err(),
        ParticleError::Periodic
    );
    let p = params(
        4,
        WALLS,
        Reactions {
            creation: -1.0,
            degradation: 0.0,
        },
    );
    assert!(matches!(
        LatticeWalkers::from_counts(p, vec![1; 4]),
        Err(ParticleError::OutOfRange {
            key: "creation_rate",
            ..
        })
    ));
}

/// Closed lattice blocks keep every walker, report no crossings, and draw nothing for
/// the ends: a wall or ring block draws exactly the hops of a reservoir block whose
/// reservoirs are empty.
#[test]
fn lattice_walls_and_rings_conserve_walkers() {
    for ends in [WALLS, RING] {
        for cells in [1, 2, 7] {
            let mut w = LatticeWalkers::uniform(params(cells, ends, Reactions::NONE), 40).unwrap();
            let mut rng = seed::stream(3, 0, seed::Component::Particles);
            for _ in 0..200 {
                let c = w.step_counts(5e3, 5e3, &mut rng);
                assert_eq!(
                    (c.left_in, c.left_out, c.right_in, c.right_out),
                    (0, 0, 0, 0)
                );
                assert_eq!(w.total(), 40 * cells as u64, "{ends:?} {cells}");
            }
        }
    }
    // Same draws as an open block with empty reservoirs (those inject nothing, no draw).
    let mut a = seed::stream(4, 0, seed::Component::Particles);
    let mut b = a.clone();
    let mut wall = LatticeWalkers::uniform(params(5, WALLS, Reactions::NONE), 30).unwrap();
    let open = params(5, [Boundary::Reservoir; 2], Reactions::NONE);
    let mut res = LatticeWalkers::from_counts(open, vec![30; 5]).unwrap();
    wall.step_counts(7e3, 7e3, &mut a);
    res.step_counts(0.0, 0.0, &mut b);
    assert_eq!(a.next_u64(), b.next_u64());
}

/// With every walker hopping (`lambda = 1/2`), the left hops of cell 0 stay at a wall and
/// arrive in the last cell on a ring.
#[test]
fn lattice_end_cells_reflect_or_wrap() {
    let mut p = params(3, WALLS, Reactions::NONE);
    p.dt = 0.5 * p.dx * p.dx;
    let mut rng = seed::stream(5, 0, seed::Component::Particles);
    for _ in 0..50 {
        let mut w = LatticeWalkers::from_counts(p, vec![64, 0, 0]).unwrap();
        w.step_counts(0.0, 0.0, &mut rng);
        let c = w.counts();
        assert_eq!(c[2], 0);
        assert_eq!(c[0] + c[1], 64);
        let mut q = params(3, RING, Reactions::NONE);
        q.dt = p.dt;
        let mut r = LatticeWalkers::from_counts(q, vec![64, 0, 0]).unwrap();
        r.step_counts(0.0, 0.0, &mut rng);
        let c = r.counts();
        assert_eq!(c[0], 0, "every walker hopped");
        assert_eq!(c[1] + c[2], 64);
    }
}

/// `total' = total + in - out + created - destroyed`, every step, for both methods, with
/// reservoirs, walls and rings; deaths alone empty the block, births alone fill it.
#[test]
fn reaction_books_close_exactly() {
    let rates = Reactions {
        creation: 300.0,
        degradation: 40.0,
    };
    for ends in [
        [Boundary::Reservoir; 2],
        WALLS,
        RING,
        [Boundary::Reservoir, Boundary::Wall],
    ] {
        let p = params(6, ends, rates);
        let mut rng = seed::stream(6, 0, seed::Component::Particles);
        let mut lw = LatticeWalkers::uniform(p, 20).unwrap();
        let mut gw = GaussianWalkers::uniform(p, 20, &mut rng).unwrap();
        let (mut born, mut died) = (0.0, 0.0);
        for _ in 0..300 {
            for w in [&mut lw as &mut dyn Stepper, &mut gw] {
                let before = w.total_walkers() as f64;
                let c = w.step_once(200.0, 100.0, &mut rng);
                let (b, d) = w.books();
                assert_eq!(
                    w.total_walkers() as f64,
                    before + c.left_in + c.right_in - c.left_out - c.right_out + b - d,
                    "{ends:?}"
                );
                born += b;
                died += d;
            }
        }
        assert!(born > 0.0 && died > 0.0);
        // Gaussian counts stay the binning of the positions.
        let mut bins = [0u64; 6];
        for &x in gw.positions() {
            bins[gw.cell_of(x)] += 1;
        }
        assert_eq!(gw.counts(), bins);
        assert!(gw.positions().iter().all(|x| (0.0..0.6).contains(x)));
    }
}

/// The pieces of both methods the books test uses, as one object-safe trait.
trait Stepper {
    fn total_walkers(&self) -> u64;
    fn step_once(&mut self, l: f64, r: f64, rng: &mut ar_core::seed::SimRng) -> ar_core::Crossings;
    fn books(&self) -> (f64, f64);
}

impl<T: ParticleMethod<Q = f64>> Stepper for T {
    fn total_walkers(&self) -> u64 {
        self.total()
    }
    fn step_once(&mut self, l: f64, r: f64, rng: &mut ar_core::seed::SimRng) -> ar_core::Crossings {
        self.step(l, r, rng)
    }
    fn books(&self) -> (f64, f64) {
        self.reacted()
    }
}

/// A walker scripted to step across an end is mirrored at a wall and wrapped on a ring;
/// with reservoirs it leaves.
#[test]
fn gaussian_positions_mirror_at_walls_and_wrap_on_rings() {
    let cases = [
        // (ends, start, step, expected position or None for "left")
        (WALLS, 0.01, -0.03, Some(0.02)),
        (WALLS, 0.58, 0.05, Some(0.57)),
        (RING, 0.01, -0.03, Some(0.58)),
        (RING, 0.58, 0.05, Some(0.03)),
        ([Boundary::Reservoir, Boundary::Wall], 0.01, -0.03, None),
        (WALLS, 0.3, 1.25, Some(0.35)),
    ];
    for (ends, x0, dz, want) in cases {
        let p = params(6, ends, Reactions::NONE);
        let mut w = GaussianWalkers::from_positions(p, vec![x0]).unwrap();
        let sigma = w.sigma();
        let mut rng = seed::stream(7, 0, seed::Component::Particles);
        let c = w.step_with(0.0, 0.0, &mut rng, |_| dz / sigma);
        match want {
            Some(x) => {
                assert_eq!(w.positions().len(), 1, "{ends:?}");
                assert!(
                    (w.positions()[0] - x).abs() < 1e-12,
                    "{ends:?}: {:?}",
                    w.positions()
                );
                assert_eq!(c.left_out + c.right_out, 0);
            }
            None => {
                assert!(w.positions().is_empty());
                assert_eq!(c.left_out, 1);
            }
        }
    }
}

/// The deaths of a cell have the `Bin(n, p)` law on both of their paths: the table (small
/// `n`), geometric gaps (`n p < 10` beyond the table) and BTRS (`n p >= 10`); chi-square
/// against the exact pmf at a false-positive rate of 1e-6 per case.
#[test]
fn deaths_are_binomial_on_every_path() {
    use super::chi2::assert_fits;
    use super::ReactionSamplers;
    let dt = 1.0;
    for (n, k2) in [(200u64, 0.01), (3000, 0.001), (2000, 0.02)] {
        let r = Reactions {
            creation: 0.0,
            degradation: k2,
        };
        let p = r.death_probability(dt);
        let mut s = ReactionSamplers::new(r, 1.0, dt).unwrap();
        let mut rng = seed::stream(12, 0, seed::Component::Other(3));
        let draws = 100_000usize;
        let mut hist = vec![0.0f64; n as usize + 1];
        for _ in 0..draws {
            hist[s.deaths(n, &mut rng) as usize] += 1.0;
        }
        // ln pmf by ratios from k = 0.
        let mut lp = n as f64 * (1.0 - p).ln();
        let expected: Vec<f64> = (0..=n)
            .map(|k| {
                if k > 0 {
                    lp += ((n - k + 1) as f64 / k as f64 * p / (1.0 - p)).ln();
                }
                lp.exp() * draws as f64
            })
            .collect();
        assert_fits(&hist, &expected, &format!("n = {n}, p = {p}"));
    }
}
