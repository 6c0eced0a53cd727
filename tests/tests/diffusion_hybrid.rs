//! Lattice-walker hybrids against their exact theory (release mode): deterministic and
//! stochastic continuum, equilibrium and a density gradient, both couplings, `K = 1` and
//! `K = 4` with a Crank–Nicolson continuum, a particle block in the middle; and the
//! Gaussian-walker hybrid against its half-stochastic stand-in.
//!
//! Every exact case compares the 20 cell means and *every* entry of the equal-time
//! covariance (the 210 entries of its upper triangle, diagonal included: the pairs across
//! an interface, across the particle block and between the two continuum pieces among
//! them), each with its own batch-means error: 230 comparisons. Thresholds: family-wise
//! false-positive rate `ALPHA = 1e-3` per case, Bonferroni over the 230 comparisons,
//! Student-t with 31 degrees of freedom (32 batches): |z| <= 5.56.

use ar_core::system::{ContinuumKind as C, Coupling, DiffusionSystem, ParticleKind as P, Scheme};
use ar_validation::*;

// 32 batches, each at least ~25 relaxation times of the slowest mode (1/(4 lambda
// sin^2(pi/(2(M+1)))) ~ 1800 steps here): shorter batches underestimate the error of the
// means by a few per cent (the batch-means bias ~ tau/b), which a seed sweep showed as
// too many |z| near the threshold. Student-t with 31 degrees of freedom covers the
// remaining uncertainty of the error estimate.
const BATCHES: u64 = 32;

struct Case {
    name: &'static str,
    continuum: C,
    scheme: Scheme,
    gradient: bool,
    coupling: Coupling,
    /// Particle steps per continuum step (`1` for particles-first).
    k: usize,
    block: std::ops::Range<usize>,
}

fn system(c: &Case) -> DiffusionSystem {
    let mut s = diffusion_system(P::LatticeWalkers, c.continuum, c.scheme, c.block.clone());
    if c.gradient {
        s.left_density = 500.0;
        s.right_density = 1500.0;
    }
    s.layout.coupling = c.coupling;
    s.layout.substeps = c.k;
    s
}

fn check(c: Case, seed: u64, steps: u64) {
    let sys = system(&c);
    let th = ar_theory::diffusion::diffusion(&sys).expect("exact theory for lattice hybrids");
    let seed = ar_validation::seed(seed);
    let every = (4 / sys.layout.substeps as u64).max(1);
    let stats = measure(&sys, seed, 20_000, steps, every, BATCHES);
    let checks = covariance_checks(&stats, &th.mean, &th.cov);
    assert_eq!(checks.len(), 230);
    assert_agrees(c.name, &checks, stats.batches().len());
}

#[test]
fn stochastic_hybrid_equilibrium_explicit() {
    check(
        Case {
            name: "stochastic hybrid, equilibrium",
            continuum: C::Stochastic,
            scheme: Scheme::Explicit,
            gradient: false,
            coupling: Coupling::ParticlesFirst,
            k: 1,
            block: 0..10,
        },
        101,
        3_000_000,
    );
}

#[test]
fn deterministic_hybrid_equilibrium_explicit() {
    let c = Case {
        name: "deterministic hybrid, equilibrium",
        continuum: C::Deterministic,
        scheme: Scheme::Explicit,
        gradient: false,
        coupling: Coupling::ParticlesFirst,
        k: 1,
        block: 0..10,
    };
    // The theory shows the deficit on both sides of the interface.
    let th = ar_theory::diffusion::diffusion(&system(&c)).unwrap();
    let rdx = 1000.0 / 0.05;
    assert!(
        th.cov[9 * 20 + 9] < 0.9 * rdx,
        "particle cell next to the interface keeps less than 90 %"
    );
    assert!(
        th.cov[19 * 20 + 19] < 0.05 * rdx,
        "deep in the deterministic region the variance is nearly gone"
    );
    assert!(
        th.cov[0] > 0.9 * rdx,
        "far from the interface the particles are nearly Poisson"
    );
    check(c, 102, 3_000_000);
}

#[test]
fn stochastic_hybrid_gradient_explicit() {
    check(
        Case {
            name: "stochastic hybrid, gradient",
            continuum: C::Stochastic,
            scheme: Scheme::Explicit,
            gradient: true,
            coupling: Coupling::ParticlesFirst,
            k: 1,
            block: 0..10,
        },
        103,
        3_000_000,
    );
}

#[test]
fn deterministic_hybrid_gradient_explicit() {
    check(
        Case {
            name: "deterministic hybrid, gradient",
            continuum: C::Deterministic,
            scheme: Scheme::Explicit,
            gradient: true,
            coupling: Coupling::ParticlesFirst,
            k: 1,
            block: 0..10,
        },
        104,
        3_000_000,
    );
}

#[test]
fn reflux_k1_crank_nicolson_stochastic() {
    check(
        Case {
            name: "reflux K = 1, CN stochastic, gradient",
            continuum: C::Stochastic,
            scheme: Scheme::CrankNicolson,
            gradient: true,
            coupling: Coupling::Reflux,
            k: 1,
            block: 0..10,
        },
        105,
        3_000_000,
    );
}

#[test]
fn reflux_k4_crank_nicolson_stochastic() {
    check(
        Case {
            name: "reflux K = 4, CN stochastic, equilibrium",
            continuum: C::Stochastic,
            scheme: Scheme::CrankNicolson,
            gradient: false,
            coupling: Coupling::Reflux,
            k: 4,
            block: 0..10,
        },
        106,
        800_000,
    );
}

#[test]
fn reflux_k4_crank_nicolson_deterministic_gradient() {
    check(
        Case {
            name: "reflux K = 4, CN deterministic, gradient",
            continuum: C::Deterministic,
            scheme: Scheme::CrankNicolson,
            gradient: true,
            coupling: Coupling::Reflux,
            k: 4,
            block: 0..10,
        },
        107,
        800_000,
    );
}

#[test]
fn stochastic_hybrid_equilibrium_crank_nicolson() {
    check(
        Case {
            name: "stochastic hybrid, CN, equilibrium",
            continuum: C::Stochastic,
            scheme: Scheme::CrankNicolson,
            gradient: false,
            coupling: Coupling::ParticlesFirst,
            k: 1,
            block: 0..10,
        },
        110,
        3_000_000,
    );
}

#[test]
fn reflux_k2_explicit_stochastic_gradient() {
    // lambda_c = 2 * 0.025 = 0.05: the explicit continuum is stable.
    check(
        Case {
            name: "reflux K = 2, explicit stochastic, gradient",
            continuum: C::Stochastic,
            scheme: Scheme::Explicit,
            gradient: true,
            coupling: Coupling::Reflux,
            k: 2,
            block: 0..10,
        },
        111,
        1_500_000,
    );
}

#[test]
fn implicit_reflux_k4_crank_nicolson_stochastic_gradient() {
    check(
        Case {
            name: "implicit-reflux K = 4, CN stochastic, gradient",
            continuum: C::Stochastic,
            scheme: Scheme::CrankNicolson,
            gradient: true,
            coupling: Coupling::ImplicitReflux,
            k: 4,
            block: 0..10,
        },
        112,
        800_000,
    );
}

#[test]
fn implicit_reflux_k4_explicit_deterministic_middle_block() {
    check(
        Case {
            name: "implicit-reflux K = 4, explicit deterministic, particles in cells 7..14",
            continuum: C::Deterministic,
            scheme: Scheme::Explicit,
            gradient: false,
            coupling: Coupling::ImplicitReflux,
            k: 4,
            block: 6..14,
        },
        113,
        800_000,
    );
}

#[test]
fn particle_block_in_the_middle() {
    check(
        Case {
            name: "particles in cells 7..14, stochastic CN, gradient",
            continuum: C::Stochastic,
            scheme: Scheme::CrankNicolson,
            gradient: true,
            coupling: Coupling::ParticlesFirst,
            k: 1,
            block: 6..14,
        },
        108,
        3_000_000,
    );
    check(
        Case {
            name: "particles in cells 7..14, deterministic explicit",
            continuum: C::Deterministic,
            scheme: Scheme::Explicit,
            gradient: false,
            coupling: Coupling::ParticlesFirst,
            k: 1,
            block: 6..14,
        },
        109,
        3_000_000,
    );
}

/// Gaussian walkers have no exact hybrid theory. The article's linear stand-in for the
/// particle/deterministic hybrid is the half-stochastic PDE (noise on faces 0..=I). They
/// differ by design — the walkers' region is Poisson (the stand-in's explicit PDE carries
/// its 2.6 % excess there) and the handshake cell is fed by real walkers — so this test
/// prints the per-cell ratio and checks the *shape* of the deficit: the two profiles are
/// strongly correlated across the grid (Pearson r > 0.99), deep in the deterministic region
/// both keep less than a quarter of `rho/dx`, and the particle region stays within 10 %.
#[test]
fn gaussian_deterministic_hybrid_follows_the_half_stochastic_stand_in() {
    let sys = diffusion_system(
        P::GaussianWalkers,
        C::Deterministic,
        Scheme::Explicit,
        0..10,
    );
    assert!(
        ar_theory::diffusion::diffusion(&sys).is_err(),
        "Gaussian hybrids have no exact theory"
    );
    let mut stand_in = diffusion_system(P::None, C::Stochastic, Scheme::Explicit, 0..0);
    stand_in.layout.noisy_faces = Some(11);
    let th = ar_theory::diffusion::diffusion(&stand_in).unwrap();
    let seed = ar_validation::seed(201);
    let stats = measure(&sys, seed, 20_000, 1_200_000, 4, BATCHES);
    let t = stats.total();
    let m = 20;
    let rdx = 1000.0 / 0.05;
    eprintln!("cell  measured var/(rho/dx)  stand-in  ratio  z");
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for i in 0..m {
        let v = t.cov(i, i) / rdx;
        let e = stats.batch_error(|b| b.cov(i, i)) / rdx;
        let s = th.cov[i * m + i] / rdx;
        eprintln!(
            "{:4}  {:.4} +- {:.4}  {:.4}  {:.3}  {:+.1}",
            i + 1,
            v,
            e,
            s,
            v / s,
            (v - s) / e
        );
        xs.push(v);
        ys.push(s);
        if i < 10 {
            assert!(
                (v / s - 1.0).abs() < 0.10,
                "particle cell {}: ratio {}",
                i + 1,
                v / s
            );
        }
        if i >= 15 {
            assert!(
                v < 0.25 && s < 0.25,
                "cell {}: deficit deep in the deterministic region",
                i + 1
            );
        }
    }
    let mean = |a: &[f64]| a.iter().sum::<f64>() / a.len() as f64;
    let (mx, my) = (mean(&xs), mean(&ys));
    let cov: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let vx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    let vy: f64 = ys.iter().map(|y| (y - my).powi(2)).sum();
    let r = cov / (vx * vy).sqrt();
    eprintln!("Pearson r between measured and stand-in variance profiles: {r:.4}");
    assert!(r > 0.99, "shape of the deficit differs: r = {r}");
}
