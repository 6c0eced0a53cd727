//! What a theory will cost before it runs: the memory and the floating-point work of
//! [`crate::moments`] for a system, from its size and the solver path it will take.
//!
//! The theory of a diffusion system on `M` cells solves a Lyapunov equation on `n = M`
//! states (trains: `n = 2 M + 4`; exclusion: `n = M + 6`) with dense `n x n` matrices. The
//! estimate counts the matrices alive at once at the peak of each path, read off the code
//! (the step map `A` and the noise `Sigma` are held throughout):
//!
//! | path | alive at the peak | matrices | work (multiply-adds) |
//! |---|---|---:|---:|
//! | symmetric, tridiagonal `A` (explicit maps, particles first) | `A`, `Sigma`, `Q`, `C`, the residual `R`, the refined `C` and the three products of its residual (`B C`, `C B^T`, `B C B^T`); 7 when no refinement is needed | 9 | `(4/3) n^3` (divide and conquer, at most) `+ 3 x 4 n^3` (a solve and two refinements, four products of `n^3` each) |
//! | symmetric, dense `A` (Crank–Nicolson) | the above and the dense residual's `B = I - A` and transpose | 11 | `+ (4/3 + 2) n^3` (Householder reduction and back-transform) |
//! | general (real eigen route: refluxing, substeps, trains, anything else) | `A`, `Sigma`, `V`, its LU factors, `C`, `R`, and in a refinement `V^{-1} R`, its transpose, `Y`, `V Y`, the result and the sum; 12 measured | 13 | `25 n^3` (Hessenberg reduction, Schur form, eigenvectors) `+ 3 x 8 n^3` (three applications: two solves with `n` right-hand sides and two products) |
//! | pure Gaussian walkers (integral equation) | the covariance, a quadrature band | 2 | `O(M^2)` |
//!
//! A closed system adds the complement basis and the transformed `A` and `Sigma` (3). The
//! answer (the covariance as a row-major vector, beside `A`, `Sigma` and the solution:
//! 4 `M x M`) is formed after the solve's workspace is freed, and each lag of the request
//! adds `A^k C`, its next product and the row-major copy of the answer (3 `M x M`) to it:
//! the peak is the larger of the solve's and `4 + 3 lags`, plus a fixed [`BASE`] for the
//! program. The building of `A` and `Sigma` (the step recorded twice, the stationary mean
//! by LU) holds at most 6. It is an upper estimate: a symmetric system with a layout not in
//! the table is priced as general, and refinements are assumed.
//!
//! Checked against the peak resident memory of `arsim theory` (docs/performance.md,
//! "Scaling").

use ar_core::system::{ContinuumKind, Coupling, ParticleKind, Scheme, System};

/// Bytes of the program itself that any theory holds (code, tables, the config, output
/// buffers): the peak resident memory of `arsim theory` on a 20-cell system is 7.8 MB; 10 MB
/// also covers the freed blocks below 32 MB that the allocator keeps (docs/performance.md).
pub const BASE: f64 = 1.0e7;

/// The path a theory is priced by (see the module page).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CostPath {
    /// Symmetric eigendecomposition of a tridiagonal `A`.
    SymmetricTridiagonal,
    /// Symmetric eigendecomposition of a dense `A`.
    SymmetricDense,
    /// The real eigen route for any stable `A`.
    General,
    /// No Lyapunov solve (pure Gaussian walkers: the integral equation).
    IntegralEquation,
}

/// The estimated cost of a theory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TheoryCost {
    /// States `n` of the Lyapunov equation.
    pub states: usize,
    /// The path priced.
    pub path: CostPath,
    /// Dense `n x n` matrices held at once at the peak of the solve.
    pub matrices: f64,
    /// Peak bytes: the larger of the solve's matrices and the answer's with its lags, and
    /// [`BASE`].
    pub bytes: f64,
    /// Floating-point multiply-adds of the solve and the lags (order of magnitude: the
    /// constants of the module page).
    pub flops: f64,
}

/// The estimate for [`crate::moments`] of `sys` with `lags` lags (the largest lag is not
/// needed: lags are reached by banded products or by powering, a few `M x M` at a time).
pub fn theory_cost(sys: &System, lags: usize) -> TheoryCost {
    let (states, path, closed, cells) = match sys {
        System::Diffusion(d) => {
            let m = d.grid.cells;
            let l = &d.layout;
            let path = if l.particle == ParticleKind::GaussianWalkers {
                CostPath::IntegralEquation
            } else if l.coupling == Coupling::Reflux || l.substeps > 1 {
                CostPath::General
            } else if l.scheme == Scheme::CrankNicolson && l.continuum != ContinuumKind::None {
                CostPath::SymmetricDense
            } else if d.has_reservoir(0) && d.has_reservoir(1) && !d.reactions.is_active() {
                CostPath::SymmetricTridiagonal
            } else {
                CostPath::General
            };
            (m, path, d.is_closed(), m)
        }
        System::Train(t) => (2 * t.trains + 4, CostPath::General, false, t.trains),
        System::Exclusion(e) => (e.cells + 6, CostPath::General, false, e.cells),
    };
    let n = states as f64;
    let (mut matrices, mut flops) = match path {
        CostPath::SymmetricTridiagonal => (9.0, (4.0 / 3.0 + 12.0) * n * n * n),
        CostPath::SymmetricDense => (11.0, (4.0 / 3.0 + 2.0 + 4.0 / 3.0 + 12.0) * n * n * n),
        CostPath::General => (13.0, (25.0 + 24.0) * n * n * n),
        CostPath::IntegralEquation => (2.0, 20.0 * n * n),
    };
    if closed && path != CostPath::IntegralEquation {
        matrices += 3.0;
        flops += 4.0 * n * n * n;
    }
    let m = cells as f64;
    // A lag: A^k C by banded products (w = 1..3: ~10 M^2 per step) or powering; priced at
    // the dense recursion's budget of crate::PLAIN_BUDGET flops at most per lag.
    flops += lags as f64 * crate::PLAIN_BUDGET.min(2.0 * m * m * m);
    let answer = (4.0 + 3.0 * lags as f64) * m * m;
    let bytes = 8.0 * (matrices * n * n).max(answer) + BASE;
    TheoryCost {
        states,
        path,
        matrices,
        bytes,
        flops,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ar_core::system::{DiffusionSystem, Layout};
    use ar_core::{Fill, Grid};

    fn diffusion(m: usize, coupling: Coupling, scheme: Scheme) -> System {
        let grid = Grid::new(m, 1.0).unwrap();
        System::Diffusion(DiffusionSystem {
            grid,
            diffusion: 1.0,
            left_density: 1000.0,
            right_density: 1000.0,
            dt: 0.0125 * grid.dx() * grid.dx(),
            layout: Layout {
                particle: ParticleKind::LatticeWalkers,
                continuum: ContinuumKind::Stochastic,
                scheme,
                particle_cells: 0..m / 2,
                noisy_faces: None,
                handshake: Fill::Poisson,
                reservoir: Fill::Poisson,
                coupling,
                substeps: if coupling == Coupling::Reflux { 2 } else { 1 },
            },
            boundaries: Default::default(),
            initial_density: None,
            reactions: Default::default(),
        })
    }

    /// The priced path is the one `moments` takes, and memory grows as `n^2`, work as `n^3`.
    #[test]
    fn the_priced_path_is_the_path_taken() {
        for (coupling, scheme, path, solver) in [
            (
                Coupling::ParticlesFirst,
                Scheme::Explicit,
                CostPath::SymmetricTridiagonal,
                "symmetric-eigen",
            ),
            (
                Coupling::Reflux,
                Scheme::Explicit,
                CostPath::General,
                "real-eigen",
            ),
        ] {
            let sys = diffusion(40, coupling, scheme);
            let c = theory_cost(&sys, 0);
            assert_eq!(c.path, path);
            let th = crate::moments(&sys, &Default::default()).unwrap();
            assert_eq!(th.solver.name(), solver);
            let big = theory_cost(&diffusion(4000, coupling, scheme), 0);
            let ratio = (big.bytes - BASE) / (c.bytes - BASE);
            assert!((ratio - 1e4).abs() < 1.0, "{ratio}");
            assert!((big.flops / c.flops - 1e6).abs() < 1.0);
        }
        // Lags count once the answer and its lags outgrow the solve's 9 matrices.
        let sys = diffusion(100, Coupling::ParticlesFirst, Scheme::Explicit);
        assert_eq!(theory_cost(&sys, 1).bytes, theory_cost(&sys, 0).bytes);
        assert_eq!(theory_cost(&sys, 4).bytes - BASE, 8.0 * 16.0 * 1e4);
    }
}
