//! criterion benches live in benches/.

use ar_core::system::{ContinuumKind, Coupling, DiffusionSystem, Layout, ParticleKind, Scheme};
use ar_core::{Fill, Grid};

/// Walkers per cell at the reservoir density of [`small_hybrid`].
pub const PER_CELL: f64 = 14.0;

/// The small hybrid of `configs/perf/small-hybrid.toml`: 100 cells, Gaussian walkers in
/// cells 1..22 at [`PER_CELL`] per cell (about 310 walkers), a stochastic explicit continuum
/// beyond, `lambda = 0.025`.
pub fn small_hybrid() -> DiffusionSystem {
    let grid = Grid::new(100, 1.0).unwrap();
    let rho = PER_CELL / grid.dx();
    DiffusionSystem {
        grid,
        diffusion: 1.0,
        left_density: rho,
        right_density: rho,
        dt: 0.025 * grid.dx() * grid.dx(),
        layout: Layout {
            particle: ParticleKind::GaussianWalkers,
            continuum: ContinuumKind::Stochastic,
            scheme: Scheme::Explicit,
            particle_cells: 0..22,
            noisy_faces: None,
            handshake: Fill::Poisson,
            reservoir: Fill::Poisson,
            coupling: Coupling::ParticlesFirst,
            substeps: 1,
        },
        boundaries: Default::default(),
        initial_density: None,
        reactions: Default::default(),
    }
}

/// The particle block of [`small_hybrid`] alone (22 cells of `dx = 0.01`, both ends
/// reservoirs at the hybrid's density), relaxed for 20 000 steps: the walkers, that
/// density, and their generator.
pub fn small_walkers() -> (ar_particles::GaussianWalkers, f64, ar_core::seed::SimRng) {
    use ar_core::ParticleMethod;
    let (cells, dx) = (22, 0.01);
    let p = ar_particles::WalkerParams {
        cells,
        dx,
        diffusion: 1.0,
        dt: 0.025 * dx * dx,
        left_fill: Fill::Poisson,
        right_fill: Fill::Poisson,
        ..ar_particles::WalkerParams::default()
    };
    let rho = PER_CELL / dx;
    let mut rng = ar_core::seed::stream(1, 0, ar_core::seed::Component::Particles);
    let mut w = ar_particles::GaussianWalkers::new(p, &vec![rho; cells], Fill::Poisson, &mut rng)
        .expect("valid walkers");
    for _ in 0..20_000 {
        w.step(rho, rho, &mut rng);
    }
    (w, rho, rng)
}

/// The particle method of a [`scaling_hybrid`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScalingKind {
    /// Lattice walkers in the left half (cells `1..=M/2`), as `configs/perf/theory-m2000.toml`.
    Lattice,
    /// Gaussian walkers in the left 22 % (cells `1..=0.22 M`), as the small hybrid.
    Gaussian,
}

impl ScalingKind {
    /// `lattice` or `gaussian`.
    pub fn name(self) -> &'static str {
        match self {
            ScalingKind::Lattice => "lattice",
            ScalingKind::Gaussian => "gaussian",
        }
    }
}

/// The hybrids of the scaling tables of docs/performance.md: `m` cells on `[0, 1]`,
/// `per_cell` walkers per cell at both reservoirs (`rho = per_cell / dx`), the particle
/// block of `kind` at the left end, a stochastic explicit continuum beyond,
/// `lambda = 0.025`, particles first.
pub fn scaling_hybrid(m: usize, kind: ScalingKind, per_cell: f64) -> DiffusionSystem {
    let grid = Grid::new(m, 1.0).unwrap();
    let rho = per_cell / grid.dx();
    let (particle, cells) = match kind {
        ScalingKind::Lattice => (ParticleKind::LatticeWalkers, m / 2),
        ScalingKind::Gaussian => (ParticleKind::GaussianWalkers, (m * 22).div_ceil(100)),
    };
    DiffusionSystem {
        grid,
        diffusion: 1.0,
        left_density: rho,
        right_density: rho,
        dt: 0.025 * grid.dx() * grid.dx(),
        layout: Layout {
            particle,
            continuum: ContinuumKind::Stochastic,
            scheme: Scheme::Explicit,
            particle_cells: 0..cells,
            noisy_faces: None,
            handshake: Fill::Poisson,
            reservoir: Fill::Poisson,
            coupling: Coupling::ParticlesFirst,
            substeps: 1,
        },
        boundaries: Default::default(),
        initial_density: None,
        reactions: Default::default(),
    }
}

/// The one-step map of the explicit diffusion step at `lambda = 0.025` on `n` cells
/// (tridiagonal, symmetric) and an identity noise covariance: the symmetric Lyapunov
/// benches' input.
pub fn explicit_map(n: usize) -> (faer::Mat<f64>, faer::Mat<f64>) {
    let lam = 0.025;
    let a = faer::Mat::from_fn(n, n, |i, j| match i.abs_diff(j) {
        0 => 1.0 - 2.0 * lam,
        1 => lam,
        _ => 0.0,
    });
    (a, faer::Mat::identity(n, n))
}

/// The exact one-step map of a refluxing lattice hybrid on `n` cells (`K = 2`, walkers in
/// the left half, reservoirs at 1000 and 500, `lambda = 0.0125` per particle step): the
/// general (non-symmetric) Lyapunov benches' input.
pub fn refluxing_hybrid_step(n: usize) -> ar_theory::LinearStep {
    let grid = Grid::new(n, 1.0).unwrap();
    let dx = grid.dx();
    let sys = DiffusionSystem {
        grid,
        diffusion: 1.0,
        left_density: 1000.0,
        right_density: 500.0,
        dt: 0.0125 * dx * dx,
        layout: Layout {
            particle: ParticleKind::LatticeWalkers,
            continuum: ContinuumKind::Stochastic,
            scheme: Scheme::Explicit,
            particle_cells: 0..n / 2,
            noisy_faces: None,
            handshake: Fill::Poisson,
            reservoir: Fill::Poisson,
            coupling: Coupling::Reflux,
            substeps: 2,
        },
        boundaries: Default::default(),
        initial_density: None,
        reactions: Default::default(),
    };
    ar_theory::diffusion::diffusion(&sys).unwrap().step.unwrap()
}
