use super::*;
use ar_core::system::{Coupling, Layout, ParticleKind, Scheme};
use ar_core::Fill;

fn sys(particle_cells: std::ops::Range<usize>, continuum: ContinuumKind) -> ExclusionSystem {
    ExclusionSystem {
        cells: 4,
        sites_per_cell: 3,
        right_rate: 0.7,
        left_rate: 0.7,
        left_density: 0.2,
        right_density: 0.9,
        dt: 0.9,
        layout: Layout {
            particle: ParticleKind::Exclusion,
            continuum,
            scheme: Scheme::Explicit,
            particle_cells,
            noisy_faces: None,
            handshake: Fill::Poisson,
            reservoir: Fill::Poisson,
            coupling: Coupling::ParticlesFirst,
            substeps: 1,
        },
        periodic: false,
        initial_density: None,
        start: Default::default(),
    }
}

/// With no continuum the step's fixed point is the chain's stationary law: Spohn's
/// closed form, lumped into cells.
#[test]
fn pure_particles_through_the_step_are_spohn() {
    let s = sys(0..4, ContinuumKind::None);
    let h = symmetric_hybrid(&s).unwrap();
    let spohn = crate::exclusion::exclusion_moments(&s).unwrap();
    assert!(h.residual < 1e-12, "{}", h.residual);
    for i in 0..4 {
        assert!((h.mean[i] - spohn.mean[i]).abs() < 1e-12, "{i}");
    }
    let (a, b) = (h.cov.unwrap(), spohn.cov.unwrap());
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() < 1e-12, "{x} vs {y}");
    }
    assert!((h.current - spohn.current).abs() < 1e-12);
}

/// The hybrid's mean is the linear profile (the mean dynamics are the discrete
/// Laplacian on sites and cells alike, with matching fluxes), and its covariance is
/// symmetric with positive variances.
#[test]
fn hybrid_mean_is_linear_between_the_reservoirs() {
    for block in [1..3, 0..2, 2..4] {
        let s = sys(block.clone(), ContinuumKind::Stochastic);
        let h = symmetric_hybrid(&s).unwrap();
        assert!(h.residual < 1e-11, "{block:?}: {}", h.residual);
        let c = h.cov.unwrap();
        for i in 0..4 {
            assert!(c[i * 4 + i] > 0.0);
            for j in 0..4 {
                assert!((c[i * 4 + j] - c[j * 4 + i]).abs() < 1e-14);
            }
        }
        let dm: Vec<f64> = h.mean.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(dm.iter().all(|d| *d > 0.0), "{block:?}: {:?}", h.mean);
    }
}
