//! Checkpoint and resume: a run serialized mid-way with its streams (JSON), restored and
//! continued, is bit-identical to the run that was never interrupted — every observable,
//! every mass-balance number (which holds the crossing counts) and the whole state, for
//! every method and coupling. The statistics accumulators resume bit-identically from the
//! middle of a block.

use ar_core::seed::{stream, Component};
use ar_core::stats::CovarianceStats;
use ar_core::system::{
    ContinuumKind, Coupling, DiffusionSystem, Layout, ParticleKind, Platform, Scheme, TrainSystem,
};
use ar_core::{Fill, Grid, LagCorrelations};
use ar_coupling::diffusion::DiffusionRun;
use ar_coupling::train::TrainRun;
use ar_coupling::{MassBalance, Simulation, Streams};
use rand::Rng;
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::ops::Range;

fn bits(xs: &[f64]) -> Vec<u64> {
    xs.iter().map(|x| x.to_bits()).collect()
}

fn balance_bits(b: &MassBalance) -> [u64; 8] {
    [
        b.initial,
        b.current,
        b.left_in,
        b.left_out,
        b.right_in,
        b.right_out,
        b.interface_to_continuum,
        b.interface_to_particles,
    ]
    .map(f64::to_bits)
}

/// Run `n1` steps, checkpoint run and streams to JSON, restore, and step the original and
/// the restored run `n2` more steps side by side, comparing every step bit for bit. Returns
/// both runs for method-specific checks.
fn resume_is_bit_identical<S>(mut run: S, seed: u64, n1: usize, n2: usize) -> (S, S)
where
    S: Simulation + Serialize + DeserializeOwned,
{
    let mut rngs = Streams::new(seed, 0);
    let mut obs = vec![0.0; run.observables()];
    for _ in 0..n1 {
        run.step(&mut rngs);
        run.observe(&mut obs);
    }
    let json = serde_json::to_string(&(&run, &rngs)).unwrap();
    // A NaN or infinity written as `null` would fail here (see `json_refuses_null_floats`).
    let (mut back, mut back_rngs): (S, Streams) = serde_json::from_str(&json).unwrap();
    assert_eq!(back_rngs, rngs);
    // The restored state serializes to the same checkpoint.
    assert_eq!(serde_json::to_string(&(&back, &back_rngs)).unwrap(), json);
    assert_eq!(back.observables(), run.observables());
    let mut obs_back = vec![0.0; back.observables()];
    for step in 0..n2 {
        run.step(&mut rngs);
        back.step(&mut back_rngs);
        let ok = run.observe(&mut obs);
        assert_eq!(back.observe(&mut obs_back), ok, "step {step}");
        assert_eq!(bits(&obs_back), bits(&obs), "observables, step {step}");
        assert_eq!(
            balance_bits(&back.balance()),
            balance_bits(&run.balance()),
            "balance, step {step}"
        );
        assert_eq!(back.negative_events(), run.negative_events(), "step {step}");
    }
    assert_eq!(back_rngs, rngs, "the streams drew the same numbers");
    // The whole state (walker order, train slots, clock remainder, caches' keys) agrees.
    assert_eq!(
        serde_json::to_string(&back).unwrap(),
        serde_json::to_string(&run).unwrap()
    );
    (run, back)
}

#[allow(clippy::too_many_arguments)]
fn diffusion(
    cells: usize,
    particle: ParticleKind,
    continuum: ContinuumKind,
    particle_cells: Range<usize>,
    scheme: Scheme,
    coupling: Coupling,
    substeps: usize,
    handshake: Fill,
    lambda: f64,
    densities: (f64, f64),
) -> DiffusionSystem {
    let grid = Grid::new(cells, 1.0).unwrap();
    let dx = grid.dx();
    let sys = DiffusionSystem {
        grid,
        diffusion: 1.0,
        left_density: densities.0,
        right_density: densities.1,
        dt: lambda * dx * dx,
        layout: Layout {
            particle,
            continuum,
            scheme,
            particle_cells,
            noisy_faces: None,
            handshake,
            reservoir: Fill::Poisson,
            coupling,
            substeps,
        },
        boundaries: Default::default(),
        initial_density: None,
        reactions: Default::default(),
    };
    sys.validate().unwrap();
    sys
}

fn check_diffusion(sys: &DiffusionSystem, seed: u64) {
    let run = DiffusionRun::new(sys, seed, 0).unwrap();
    resume_is_bit_identical(run, seed, 37, 53);
}

#[test]
fn lattice_hybrid_stochastic_explicit_particles_first() {
    // Thousands of walkers per cell: the hops go through BTRS, the reservoirs through
    // cached Poisson samplers whose mean repeats across the checkpoint.
    let sys = diffusion(
        20,
        ParticleKind::LatticeWalkers,
        ContinuumKind::Stochastic,
        6..14,
        Scheme::Explicit,
        Coupling::ParticlesFirst,
        1,
        Fill::Poisson,
        0.2,
        (20_000.0, 50_000.0),
    );
    check_diffusion(&sys, 11);
}

#[test]
fn lattice_hybrid_deterministic_crank_nicolson_reflux_rounded() {
    // Tens of walkers per cell: the hops go through the tabulated binomials, the rounded
    // handshake through the thinning binomial.
    let sys = diffusion(
        20,
        ParticleKind::LatticeWalkers,
        ContinuumKind::Deterministic,
        5..12,
        Scheme::CrankNicolson,
        Coupling::Reflux,
        3,
        Fill::Rounded,
        0.1,
        (400.0, 900.0),
    );
    check_diffusion(&sys, 12);
}

#[test]
fn lattice_hybrid_stochastic_crank_nicolson_implicit_reflux() {
    // Two interfaces: both blocks amended through their implicit operators every step.
    let sys = diffusion(
        20,
        ParticleKind::LatticeWalkers,
        ContinuumKind::Stochastic,
        5..12,
        Scheme::CrankNicolson,
        Coupling::ImplicitReflux,
        4,
        Fill::Poisson,
        0.1,
        (400.0, 900.0),
    );
    check_diffusion(&sys, 14);
}

#[test]
fn gaussian_walker_hybrid() {
    let sys = diffusion(
        20,
        ParticleKind::GaussianWalkers,
        ContinuumKind::Stochastic,
        4..13,
        Scheme::Explicit,
        Coupling::Reflux,
        2,
        Fill::Poisson,
        0.1,
        (400.0, 900.0),
    );
    let run = DiffusionRun::new(&sys, 13, 0).unwrap();
    let (run, back) = resume_is_bit_identical(run, 13, 37, 53);
    let positions = |r: &DiffusionRun| match r {
        DiffusionRun::Gaussian(h) => bits(h.particles().unwrap().positions()),
        DiffusionRun::Lattice(_) => panic!("built Gaussian walkers"),
    };
    assert_eq!(
        positions(&back),
        positions(&run),
        "walkers in storage order"
    );
}

#[test]
fn pure_stochastic_pde() {
    let sys = diffusion(
        20,
        ParticleKind::None,
        ContinuumKind::Stochastic,
        0..0,
        Scheme::Explicit,
        Coupling::ParticlesFirst,
        1,
        Fill::Poisson,
        0.4,
        (400.0, 900.0),
    );
    check_diffusion(&sys, 14);
}

#[test]
fn pure_half_stochastic_crank_nicolson() {
    // The cached factors are rebuilt on restore; the noise mask is mixed.
    let mut sys = diffusion(
        20,
        ParticleKind::None,
        ContinuumKind::Stochastic,
        0..0,
        Scheme::CrankNicolson,
        Coupling::ParticlesFirst,
        1,
        Fill::Poisson,
        1.5,
        (400.0, 900.0),
    );
    sys.layout.noisy_faces = Some(9);
    sys.validate().unwrap();
    check_diffusion(&sys, 15);
}

#[test]
fn pure_lattice_walkers() {
    // lambda = 1/2: every non-right hop goes left (probability 1, ln(q/(1-q)) = -inf in the
    // cached table, which is rebuilt rather than serialized).
    let sys = diffusion(
        20,
        ParticleKind::LatticeWalkers,
        ContinuumKind::None,
        0..20,
        Scheme::Explicit,
        Coupling::ParticlesFirst,
        1,
        Fill::Poisson,
        0.5,
        (400.0, 900.0),
    );
    check_diffusion(&sys, 16);
}

fn train(
    continuum: ContinuumKind,
    particle: ParticleKind,
    particle_cells: Range<usize>,
    coupling: Coupling,
    substeps: usize,
) -> TrainSystem {
    let sys = TrainSystem {
        trains: 10,
        tau: 1.0,
        left: Platform {
            passengers: 100.0,
            velocity: -1.0,
        },
        right: Platform {
            passengers: 300.0,
            velocity: 1.0,
        },
        dt: 0.05,
        layout: Layout {
            particle,
            continuum,
            scheme: Scheme::Explicit,
            particle_cells,
            noisy_faces: None,
            handshake: Fill::Poisson,
            reservoir: Fill::Poisson,
            coupling,
            substeps,
        },
    };
    sys.validate().unwrap();
    sys
}

fn check_train(sys: &TrainSystem, seed: u64, n1: usize) {
    let run = TrainRun::new(sys, seed, 0).unwrap();
    let (run, back) = resume_is_bit_identical(run, seed, n1, 61);
    assert_eq!(back.events(), run.events());
    assert_eq!(back.empty_source_events(), run.empty_source_events());
    let (q, qb) = (run.momentum_balance(), back.momentum_balance());
    assert_eq!(
        [qb.initial, qb.current, qb.boundary_in, qb.boundary_out].map(f64::to_bits),
        [q.initial, q.current, q.boundary_in, q.boundary_out].map(f64::to_bits)
    );
    if let (Some(p), Some(pb)) = (run.particles(), back.particles()) {
        assert_eq!(pb.counts(), p.counts());
        assert_eq!(bits(pb.velocities()), bits(p.velocities()));
    }
}

#[test]
fn train_stochastic_hybrid() {
    let sys = train(
        ContinuumKind::Stochastic,
        ParticleKind::Trains,
        3..7,
        Coupling::ParticlesFirst,
        1,
    );
    check_train(&sys, 21, 37);
}

#[test]
fn train_deterministic_hybrid_reflux() {
    let sys = train(
        ContinuumKind::Deterministic,
        ParticleKind::Trains,
        3..7,
        Coupling::Reflux,
        2,
    );
    check_train(&sys, 22, 37);
}

#[test]
fn train_stochastic_hybrid_implicit_reflux() {
    let sys = train(
        ContinuumKind::Stochastic,
        ParticleKind::Trains,
        3..7,
        Coupling::ImplicitReflux,
        3,
    );
    check_train(&sys, 24, 37);
}

#[test]
fn pure_trains() {
    let sys = train(
        ContinuumKind::None,
        ParticleKind::Trains,
        0..10,
        Coupling::ParticlesFirst,
        1,
    );
    check_train(&sys, 23, 37);
    // Before the first step the clock remainder is not drawn yet (NaN): it round-trips too.
    check_train(&sys, 24, 0);
}

#[test]
fn json_refuses_null_floats() {
    // serde_json writes a non-finite f64 as `null` and refuses to read `null` back as one,
    // so a checkpoint holding NaN or infinity in a plain f64 cannot restore silently wrong.
    assert_eq!(serde_json::to_string(&f64::NAN).unwrap(), "null");
    assert!(serde_json::from_str::<f64>("null").is_err());
}

fn sample(rng: &mut impl Rng, dim: usize) -> Vec<f64> {
    (0..dim)
        .map(|i| rng.random::<f64>() * (i + 1) as f64)
        .collect()
}

fn assert_same_stats(a: &CovarianceStats, b: &CovarianceStats) {
    assert_eq!(a.count(), b.count());
    assert_eq!(a.batches().len(), b.batches().len());
    let (ta, tb) = (a.total(), b.total());
    assert_eq!(ta.count(), tb.count());
    assert_eq!(bits(ta.mean()), bits(tb.mean()));
    assert_eq!(bits(&ta.covariance()), bits(&tb.covariance()));
    for (x, y) in a.batches().iter().zip(b.batches()) {
        assert_eq!(bits(&x.covariance()), bits(&y.covariance()));
    }
    assert_eq!(
        a.batch_error(|m| m.mean()[0]).to_bits(),
        b.batch_error(|m| m.mean()[0]).to_bits()
    );
}

#[test]
fn covariance_stats_resume_mid_block() {
    let dim = 3;
    let mut rng = stream(31, 0, Component::Other(7));
    // Batches of 100: the first batch is folded as blocks of 64 + 36, then 30 samples wait
    // in the block buffer when the checkpoint is taken.
    let mut s = CovarianceStats::new(dim, 100);
    let empty: CovarianceStats = serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap();
    assert_eq!(empty, s);
    for _ in 0..130 {
        s.push(&sample(&mut rng, dim));
    }
    let json = serde_json::to_string(&s).unwrap();
    let mut back: CovarianceStats = serde_json::from_str(&json).unwrap();
    assert_eq!(back.count(), 130);
    assert_eq!(serde_json::to_string(&back).unwrap(), json);
    for _ in 0..211 {
        let x = sample(&mut rng, dim);
        s.push(&x);
        back.push(&x);
    }
    assert_same_stats(&s, &back);
    s.finish();
    back.finish();
    assert_same_stats(&s, &back);
    assert_eq!(s.batches().len(), 3);
}

#[test]
fn lag_correlations_resume_mid_block() {
    let dim = 2;
    let mut rng = stream(32, 0, Component::Other(8));
    let mut l = LagCorrelations::new(dim, &[1, 3], 40);
    let mut push = |l: &mut LagCorrelations, back: Option<&mut LagCorrelations>, t: usize| {
        let x = sample(&mut rng, dim);
        // Every seventh observation invalid, every other one sampled.
        let x = (t % 7 != 3).then_some(&x[..]);
        l.push(x, t % 2 == 0);
        if let Some(b) = back {
            b.push(x, t % 2 == 0);
        }
    };
    for t in 0..101 {
        push(&mut l, None, t);
    }
    let json = serde_json::to_string(&l).unwrap();
    let mut back: LagCorrelations = serde_json::from_str(&json).unwrap();
    for t in 101..250 {
        push(&mut l, Some(&mut back), t);
    }
    l.finish();
    back.finish();
    for k in 0..l.lags().len() {
        assert_same_stats(l.stats(k), back.stats(k));
        assert_eq!(bits(&l.matrix(k)), bits(&back.matrix(k)));
        for (i, j) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
            let (e, f) = (l.entry(k, i, j), back.entry(k, i, j));
            assert_eq!(e.value.to_bits(), f.value.to_bits());
            assert_eq!(e.err.to_bits(), f.err.to_bits());
        }
    }
}
