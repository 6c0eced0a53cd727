use crate::{GaussianWalkers, ParticleError, WalkerParams};
use ar_core::{seed, Crossings, Fill, ParticleMethod};

fn unit(cells: usize, dt: f64, left_fill: Fill, right_fill: Fill) -> WalkerParams {
    WalkerParams {
        cells,
        dx: 1.0,
        diffusion: 1.0,
        dt,
        left_fill,
        right_fill,
        ..WalkerParams::default()
    }
}

#[test]
fn band_width_and_validation() {
    let mut rng = seed::stream(1, 0, seed::Component::Other(0));
    // lambda = 0.025: sigma/dx = sqrt(0.05) = 0.224, 6 sigma/dx = 1.34 -> 2 band cells.
    let w = GaussianWalkers::new(
        WalkerParams::default(),
        &[10.0; 20],
        Fill::Poisson,
        &mut rng,
    )
    .unwrap();
    assert_eq!(w.band_cells(), 2);
    assert!((w.sigma() - (2.0f64 * 0.025 * 0.0025).sqrt()).abs() < 1e-15);
    assert_eq!(
        GaussianWalkers::from_positions(unit(2, 1e-6, Fill::Poisson, Fill::Poisson), vec![])
            .unwrap()
            .band_cells(),
        1
    );
    // Gaussian walkers have no lambda limit: lambda = 2 gives 6 sqrt(4) = 12 band cells.
    assert_eq!(
        GaussianWalkers::from_positions(unit(2, 2.0, Fill::Poisson, Fill::Poisson), vec![])
            .unwrap()
            .band_cells(),
        12
    );
    assert_eq!(
        GaussianWalkers::from_positions(unit(2, 0.1, Fill::Poisson, Fill::Poisson), vec![0.5, 2.0])
            .unwrap_err(),
        ParticleError::Position {
            value: 2.0,
            length: 2.0
        }
    );
    assert!(GaussianWalkers::from_positions(
        unit(2, 0.1, Fill::Poisson, Fill::Poisson),
        vec![-0.0, f64::NAN]
    )
    .is_err());
    assert!(matches!(
        GaussianWalkers::new(
            unit(2, -0.1, Fill::Poisson, Fill::Poisson),
            &[1.0, 1.0],
            Fill::Poisson,
            &mut rng
        ),
        Err(ParticleError::OutOfRange { key: "dt", .. })
    ));
    assert!(matches!(
        GaussianWalkers::new(
            unit(2, 0.1, Fill::Poisson, Fill::Poisson),
            &[1.0, f64::NAN],
            Fill::Poisson,
            &mut rng
        ),
        Err(ParticleError::InitialDensity { cell: 1, .. })
    ));
}

#[test]
fn initial_walkers_are_uniform_in_their_cells() {
    let mut rng = seed::stream(5, 0, seed::Component::Initial);
    let p = WalkerParams {
        dx: 0.25,
        ..unit(4, 0.01, Fill::Poisson, Fill::Poisson)
    };
    let w = GaussianWalkers::new(p, &[0.0, 12.0, 4.0, 400.0], Fill::Rounded, &mut rng).unwrap();
    assert_eq!(w.counts(), &[0, 3, 1, 100]);
    assert_eq!(w.total(), 104);
    for &x in w.positions() {
        assert!((0.25..1.0).contains(&x), "{x}");
    }
}

/// Normal deviates scripted so that each walker moves a chosen distance `d` (z = d/sigma).
/// Three unit cells, one band cell per side (6 sigma = 0.85 < dx). Rounded fill with whole
/// means puts exactly 2 walkers in the left band cell [-1, 0) and 3 in the right [3, 4).
#[test]
fn leavers_and_joiners_in_a_scripted_step() {
    let p = unit(3, 0.01, Fill::Rounded, Fill::Rounded);
    let mut w = GaussianWalkers::from_positions(p, vec![0.3, 1.5, 2.5, 2.9]).unwrap();
    assert_eq!(w.band_cells(), 1);
    assert_eq!(w.counts(), &[1, 1, 2]);
    let sigma = w.sigma();
    let moves = [
        // block: 0.3 -> -0.2 leaves left; 1.5 -> 1.7 stays; 2.5 -> 3.1 leaves right; 2.9 -> 1.9
        -0.5, 0.2, 0.6, -1.0, //
        // left band [-1, 0): +1.0 -> [0, 1) joins cell 0; -0.5 -> discarded
        1.0, -0.5, //
        // right band [3, 4): -1.0 -> [2, 3) joins cell 2; -3.0 -> [0, 1) joins cell 0;
        // +0.1 -> discarded
        -1.0, -3.0, 0.1,
    ];
    let mut next = 0;
    let mut rng = seed::stream(9, 0, seed::Component::Particles);
    let c = w.step_with(2.0, 3.0, &mut rng, |_| {
        next += 1;
        moves[next - 1] / sigma
    });
    assert_eq!(next, moves.len(), "one normal per block and band walker");
    assert_eq!(
        c,
        Crossings {
            left_in: 1,
            left_out: 1,
            right_in: 2,
            right_out: 1
        }
    );
    assert_eq!(w.counts(), &[2, 2, 1]);
    assert_eq!(w.total(), 5);
    let mut xs = w.positions().to_vec();
    xs.sort_by(f64::total_cmp);
    assert!(xs[0] >= 0.0 && xs[1] < 1.0 && (xs[2] - 1.7).abs() < 1e-12);
    assert!((xs[3] - 1.9).abs() < 1e-12 && (2.0..3.0).contains(&xs[4]));
}

#[test]
fn empty_reservoirs_send_nothing() {
    let mut rng = seed::stream(3, 0, seed::Component::Particles);
    let mut w =
        GaussianWalkers::from_positions(unit(4, 0.05, Fill::Poisson, Fill::Rounded), vec![])
            .unwrap();
    for _ in 0..10 {
        assert_eq!(w.step_counts(0.0, f64::NAN, &mut rng), Crossings::default());
    }
    assert_eq!(w.counts(), &[0; 4]);
}

/// Value stability (see the lattice test of the same name). The pins last changed when
/// the Poisson bands began to draw their joiners directly (`gaussian/band.rs`).
#[test]
fn pinned_outputs_for_a_fixed_seed() {
    let mut rng = seed::stream(2024, 0, seed::Component::Particles);
    let p = WalkerParams {
        cells: 5,
        dx: 0.2,
        diffusion: 1.0,
        dt: 0.004,
        left_fill: Fill::Poisson,
        right_fill: Fill::Rounded,
        ..WalkerParams::default()
    };
    let mut w =
        GaussianWalkers::new(p, &[100.0, 0.0, 50.0, 200.0, 10.0], Fill::Poisson, &mut rng).unwrap();
    let mut crossings = Crossings::default();
    for _ in 0..5 {
        crossings.add(&w.step_counts(300.0, 45.0, &mut rng));
    }
    assert_eq!(w.counts(), PINNED_COUNTS);
    assert_eq!(crossings, PINNED_CROSSINGS);
    assert_eq!(w.positions()[0].to_bits(), PINNED_FIRST);
}

const PINNED_COUNTS: &[u64] = &[37, 28, 14, 19, 13];
const PINNED_CROSSINGS: Crossings<u64> = Crossings {
    left_in: 62,
    left_out: 29,
    right_in: 9,
    right_out: 5,
};
const PINNED_FIRST: u64 = 4_590_737_968_702_355_668;
