//! The slowest relaxation time of a system's mean dynamics: how long a batch of samples
//! must be for neighbouring batches to be nearly independent.
//!
//! Every model here relaxes, in the mean, by a discrete diffusion equation with the
//! system's ends, plus a uniform decay `k2` where there are reactions. Its slowest mode
//! decays at `4 (D / dx^2) sin^2(theta / 2) + k2`, with `theta = pi / (M + 1)` between two
//! reservoirs, `pi / (2M + 1)` between a reservoir and a wall, `pi / M` between two walls
//! and `2 pi / M` on a ring; in a closed system the mass mode does not relax (it is
//! conserved, and the theory is conditional on it) unless it decays at `k2`. The
//! continuum's time stepping and the hybrid's coupling shift these rates by terms of order
//! `lambda`, well inside the factor the batch-length warning leaves.

use ar_core::system::System;
use ar_core::Boundary;

/// The slowest relaxation time, in units of the system's time, or `None` where the model
/// has no diffusive mean dynamics (the asymmetric exclusion process) or nothing relaxes.
pub fn slowest_relaxation_time(sys: &System) -> Option<f64> {
    let rate = match sys {
        System::Diffusion(d) => {
            let hop = d.diffusion / (d.grid.dx() * d.grid.dx());
            let k2 = d.reactions.degradation;
            slowest_rate(d.grid.cells, hop, d.boundaries, k2)
        }
        System::Exclusion(e) => {
            if e.left_rate != e.right_rate {
                return None;
            }
            let ends = if e.periodic {
                [Boundary::Periodic; 2]
            } else {
                [Boundary::Reservoir; 2]
            };
            slowest_rate(e.cells * e.sites_per_cell, e.right_rate, ends, 0.0)
        }
        System::Train(t) => slowest_rate(t.trains, t.rate(), [Boundary::Reservoir; 2], 0.0),
    }?;
    (rate > 0.0 && rate.is_finite()).then(|| 1.0 / rate)
}

/// The decay rate of the slowest relaxing mode of `n` sites with hopping rate `hop` to each
/// neighbour, the given ends and decay `k2`.
fn slowest_rate(n: usize, hop: f64, ends: [Boundary; 2], k2: f64) -> Option<f64> {
    use std::f64::consts::PI;
    let n = n as f64;
    let (theta, closed) = match ends {
        [Boundary::Reservoir, Boundary::Reservoir] => (PI / (n + 1.0), false),
        [Boundary::Reservoir, Boundary::Wall] | [Boundary::Wall, Boundary::Reservoir] => {
            (PI / (2.0 * n + 1.0), false)
        }
        [Boundary::Wall, Boundary::Wall] => (PI / n, true),
        [Boundary::Periodic, Boundary::Periodic] => (2.0 * PI / n, true),
        _ => return None,
    };
    let diffusive = 4.0 * hop * (theta / 2.0).sin().powi(2) + k2;
    Some(if closed && k2 > 0.0 {
        k2.min(diffusive)
    } else {
        diffusive
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rates are the smallest eigenvalues of the discrete Laplacians (reservoir ends:
    /// Dirichlet one cell out; a wall: the reflected neighbour).
    #[test]
    fn rates_are_the_smallest_laplacian_eigenvalues() {
        let n = 7;
        for ends in [
            [Boundary::Reservoir, Boundary::Reservoir],
            [Boundary::Reservoir, Boundary::Wall],
            [Boundary::Wall, Boundary::Wall],
            [Boundary::Periodic, Boundary::Periodic],
        ] {
            let mut l = faer::Mat::<f64>::zeros(n, n);
            for i in 0..n {
                for (j, end) in [
                    (i.checked_sub(1), ends[0]),
                    ((i + 1 < n).then_some(i + 1), ends[1]),
                ] {
                    match (j, end) {
                        (Some(j), _) => {
                            l[(i, j)] -= 1.0;
                            l[(i, i)] += 1.0;
                        }
                        (None, Boundary::Reservoir) => l[(i, i)] += 1.0,
                        (None, Boundary::Periodic) => {
                            let j = if i == 0 { n - 1 } else { 0 };
                            l[(i, j)] -= 1.0;
                            l[(i, i)] += 1.0;
                        }
                        (None, Boundary::Wall) => {}
                    }
                }
            }
            let ev = l.self_adjoint_eigenvalues(faer::Side::Lower).unwrap();
            let closed = ends[0] != Boundary::Reservoir && ends[1] != Boundary::Reservoir;
            let smallest = ev
                .iter()
                .copied()
                .filter(|&e| !closed || e > 1e-9)
                .fold(f64::INFINITY, f64::min);
            let rate = slowest_rate(n, 1.0, ends, 0.0).unwrap();
            assert!(
                (rate - smallest).abs() < 1e-12,
                "{ends:?}: {rate} vs {smallest}"
            );
        }
    }
}
