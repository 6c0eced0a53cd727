//! The joiners of both band paths against their exact law: the expected landings per
//! cell and the Poisson law of their number (chi-square at a false-positive rate of 1e-6
//! each, `walkers::chi2`).

use super::{Band, LANES};
use crate::walkers::chi2::assert_fits;
use crate::walkers::FillSampler;
use ar_core::normal::{erf, standard_normal};
use ar_core::{seed, Fill};
use std::f64::consts::{PI, SQRT_2};

/// `Q(t) = P(N > t) = (1 - erf(t / sqrt 2)) / 2`, to about `1e-16` absolute.
fn upper(t: f64) -> f64 {
    0.5 * (1.0 - erf(t / SQRT_2))
}

/// `G(t) = int_t^inf Q = phi(t) - t Q(t)`.
fn tail_integral(t: f64) -> f64 {
    (-0.5 * t * t).exp() / (2.0 * PI).sqrt() - t * upper(t)
}

/// Expected joiners per step landing in each of `cells` cells from a left band of
/// `nb` cells at density `g`: `g sigma [G(a) - G(a + beta) - G(b) + G(b + beta)]` for the
/// cell `[a, b)` in units of sigma.
fn expected_landings(cells: usize, nb: usize, dx: f64, sigma: f64, g: f64) -> Vec<f64> {
    let beta = nb as f64 * dx / sigma;
    let big_g = |x: f64| tail_integral(x / sigma) - tail_integral(x / sigma + beta);
    (0..cells)
        .map(|j| g * sigma * (big_g(j as f64 * dx) - big_g((j + 1) as f64 * dx)))
        .collect()
}

/// A block of 8 cells of `dx = 0.05` (`L = 3.6 sigma`, so a few joiners cross it and are
/// discarded), a band of 14 cells at 10 walkers a cell: about 8.8 joiners a step, landing
/// in every cell.
const CELLS: usize = 8;
const DX: f64 = 0.05;
const SIGMA: f64 = 0.11;
const DENSITY: f64 = 200.0;
const BAND: usize = 14;
const SEED: u64 = 11;

/// Landings per cell and the histogram of joiner counts over `steps` steps of one band.
fn sample(right: bool, poisson_path: bool, steps: usize) -> (Vec<f64>, Vec<f64>) {
    let (cells, dx, sigma, g) = (CELLS, DX, SIGMA, DENSITY);
    let nb = (6.0 * sigma / dx).ceil() as usize;
    assert_eq!(nb, BAND);
    let mut rng = seed::stream(SEED, u64::from(right), seed::Component::Particles);
    let mut sampler = FillSampler::new(Fill::Poisson);
    let mut positions = Vec::new();
    let mut bins = vec![[0u64; LANES]; cells + 1];
    let mut counts = vec![0.0; 40];
    for _ in 0..steps {
        positions.clear();
        let mut band = Band {
            sigma,
            cells: nb,
            dx,
            length: cells as f64 * dx,
            inv_dx: 1.0 / dx,
            right,
            positions: &mut positions,
            bins: &mut bins,
        };
        let n = if poisson_path {
            band.poisson(g, &mut sampler, &mut rng)
        } else {
            band.cell_by_cell(g, &mut sampler, &mut rng, &mut standard_normal)
        };
        assert_eq!(n as usize, positions.len());
        counts[(n as usize).min(39)] += 1.0;
    }
    let mut landings: Vec<f64> = bins[..cells].iter().map(|b| b[0] as f64).collect();
    landings[cells - 1] += bins[cells][0] as f64;
    if right {
        landings.reverse();
    }
    (landings, counts)
}

fn check(right: bool, poisson_path: bool) {
    let steps = 200_000;
    let (landings, counts) = sample(right, poisson_path, steps);
    let per_step = expected_landings(CELLS, BAND, DX, SIGMA, DENSITY);
    let expected: Vec<f64> = per_step.iter().map(|e| e * steps as f64).collect();
    let what = format!("right {right}, direct {poisson_path}");
    assert_fits(&landings, &expected, &format!("{what}: landings per cell"));
    // The number of joiners is Poisson with the total mean.
    let mean: f64 = per_step.iter().sum();
    let mut p = (-mean).exp();
    let mut law = Vec::new();
    for k in 0..40 {
        law.push(p * steps as f64);
        p *= mean / (k + 1) as f64;
    }
    assert_fits(&counts, &law, &format!("{what}: joiners per step"));
}

#[test]
fn direct_joiners_have_the_exact_law() {
    check(false, true);
    check(true, true);
}

#[test]
fn cell_by_cell_joiners_have_the_exact_law() {
    check(false, false);
    check(true, false);
}
