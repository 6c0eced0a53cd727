//! Exclusion runs of every layout: mass conserved to round-off, and a checkpoint mid-run
//! (the run and its streams serialized) resumes bit-identically.

use ar_core::system::{
    ContinuumKind, Coupling, ExclusionStart, ExclusionSystem, Layout, ParticleKind, Scheme,
};
use ar_core::Fill;
use ar_coupling::exclusion::ExclusionRun;
use ar_coupling::{Simulation, Streams};

fn system(
    particle: ParticleKind,
    continuum: ContinuumKind,
    block: std::ops::Range<usize>,
) -> ExclusionSystem {
    ExclusionSystem {
        cells: 8,
        sites_per_cell: 8,
        right_rate: 1.0,
        left_rate: 0.25,
        left_density: 0.3,
        right_density: 0.7,
        dt: 0.2,
        layout: Layout {
            particle,
            continuum,
            scheme: Scheme::Explicit,
            particle_cells: block,
            noisy_faces: None,
            handshake: Fill::Poisson,
            reservoir: Fill::Poisson,
            coupling: Coupling::ParticlesFirst,
            substeps: 1,
        },
        periodic: false,
        initial_density: None,
        start: ExclusionStart::Profile,
    }
}

fn layouts() -> Vec<ExclusionSystem> {
    use ContinuumKind::*;
    use ParticleKind::Exclusion as P;
    let mut v = vec![
        system(P, None, 0..8),
        system(ParticleKind::None, Stochastic, 0..0),
        system(P, Stochastic, 3..5),
        system(P, Deterministic, 0..3),
        system(P, Stochastic, 5..8),
    ];
    let mut ring = system(P, Stochastic, 2..5);
    ring.periodic = true;
    ring.initial_density = Some(0.4);
    v.push(ring);
    let mut shock = system(P, Stochastic, 2..6);
    shock.start = ExclusionStart::Step;
    v.push(shock);
    v
}

#[test]
fn mass_is_conserved_in_every_layout() {
    for sys in layouts() {
        let mut run = ExclusionRun::new(&sys, 3, 1).unwrap();
        let mut rngs = Streams::new(3, 1);
        for _ in 0..2000 {
            run.step(&mut rngs);
        }
        let b = run.balance();
        let scale = b.initial + b.left_in + b.right_in + 1.0;
        assert!(
            b.discrepancy().abs() < 1e-9 * scale,
            "{:?}: {b:?}",
            sys.layout
        );
        let mut u = vec![0.0; 8];
        run.observe(&mut u);
        assert!(u.iter().all(|x| x.is_finite()));
    }
}

#[test]
fn a_checkpoint_resumes_bit_identically() {
    for sys in layouts() {
        let mut a = ExclusionRun::new(&sys, 9, 0).unwrap();
        let mut ra = Streams::new(9, 0);
        for _ in 0..500 {
            a.step(&mut ra);
        }
        let saved = serde_json::to_string(&(&a, &ra)).unwrap();
        let (mut b, mut rb): (ExclusionRun, Streams) = serde_json::from_str(&saved).unwrap();
        for _ in 0..500 {
            a.step(&mut ra);
            b.step(&mut rb);
        }
        let (mut ua, mut ub) = (vec![0.0; 8], vec![0.0; 8]);
        a.observe(&mut ua);
        b.observe(&mut ub);
        assert_eq!(ua, ub, "{:?}", sys.layout);
        assert_eq!(a.balance(), b.balance());
    }
}
