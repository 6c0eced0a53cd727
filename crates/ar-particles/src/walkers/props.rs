//! Deterministic invariants of both walker methods over random blocks, densities, fills,
//! step sizes and seeds: exact conservation, counts consistent with the state.

use crate::{GaussianWalkers, LatticeWalkers, WalkerParams};
use ar_core::{seed, Crossings, Fill, ParticleMethod};
use proptest::prelude::*;

fn fill() -> impl Strategy<Value = Fill> {
    prop_oneof![Just(Fill::Poisson), Just(Fill::Rounded)]
}

/// Mean walkers per cell: often exactly zero, otherwise up to 100.
fn mean_count() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), 0.0..100.0f64]
}

#[derive(Debug, Clone)]
struct Case {
    params: WalkerParams,
    initial: Vec<f64>,
    initial_fill: Fill,
    reservoirs: Vec<(f64, f64)>,
    seed: u64,
}

/// `lambda_max`: 1/2 for lattice walkers; Gaussian walkers take larger steps too.
fn case(lambda_max: f64) -> impl Strategy<Value = Case> {
    (
        1usize..10,
        0.05..2.0f64,
        0.001..=lambda_max,
        fill(),
        fill(),
        fill(),
        any::<u64>(),
    )
        .prop_flat_map(|(cells, dx, lambda, lf, rf, init, seed)| {
            let params = WalkerParams {
                cells,
                dx,
                diffusion: 1.0,
                dt: lambda * dx * dx,
                left_fill: lf,
                right_fill: rf,
                ..WalkerParams::default()
            };
            (
                Just(params),
                prop::collection::vec(mean_count(), cells),
                Just(init),
                prop::collection::vec((mean_count(), mean_count()), 1..6),
                Just(seed),
            )
        })
        .prop_map(|(params, means, initial_fill, res, seed)| {
            let dx = params.dx;
            Case {
                params,
                initial: means.iter().map(|m| m / dx).collect(),
                initial_fill,
                reservoirs: res.iter().map(|(a, b)| (a / dx, b / dx)).collect(),
                seed,
            }
        })
}

/// One step, checked; returns the counts before it and the crossings.
fn check_step<M: ParticleMethod<Q = f64>>(
    w: &mut M,
    left: f64,
    right: f64,
    rng: &mut seed::SimRng,
) -> Result<(Vec<u64>, Crossings<u64>), TestCaseError> {
    let before = w.counts().to_vec();
    let total = w.total();
    let f = w.step(left, right, rng);
    // Counts travel as exact f64 amounts through the trait.
    let c = Crossings::<u64> {
        left_in: f.left_in as u64,
        left_out: f.left_out as u64,
        right_in: f.right_in as u64,
        right_out: f.right_out as u64,
    };
    prop_assert_eq!(c.as_f64(), f);
    prop_assert_eq!(w.counts().len(), before.len());
    prop_assert_eq!(w.counts().iter().sum::<u64>(), w.total());
    prop_assert_eq!(
        w.total() + c.left_out + c.right_out,
        total + c.left_in + c.right_in
    );
    if left == 0.0 {
        prop_assert_eq!(c.left_in, 0);
    }
    if right == 0.0 {
        prop_assert_eq!(c.right_in, 0);
    }
    prop_assert!(c.left_out + c.right_out <= total);
    Ok((before, c))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn lattice_conserves_walkers_exactly(case in case(0.5)) {
        let mut rng = seed::stream(case.seed, 0, seed::Component::Particles);
        let mut w = LatticeWalkers::new(case.params, &case.initial, case.initial_fill, &mut rng).unwrap();
        for &(l, r) in &case.reservoirs {
            let (before, c) = check_step(&mut w, l, r, &mut rng)?;
            // Hops reach only the next cell: what leaves a face came from the cell beside it.
            prop_assert!(c.left_out <= before[0] && c.right_out <= before[before.len() - 1]);
        }
    }

    #[test]
    fn gaussian_conserves_walkers_and_bins_positions(case in case(2.0)) {
        let mut rng = seed::stream(case.seed, 0, seed::Component::Particles);
        let mut w = GaussianWalkers::new(case.params, &case.initial, case.initial_fill, &mut rng).unwrap();
        for &(l, r) in &case.reservoirs {
            check_step(&mut w, l, r, &mut rng)?;
            let length = case.params.length();
            let mut binned = vec![0u64; w.cells()];
            for &x in w.positions() {
                prop_assert!((0.0..length).contains(&x), "position {} outside [0, {})", x, length);
                let i = w.cell_of(x);
                // The binning is floor(x / dx) up to the rounding of one product.
                prop_assert!((x / case.params.dx - i as f64) > -1e-9 && (x / case.params.dx - i as f64) < 1.0 + 1e-9);
                binned[i] += 1;
            }
            prop_assert_eq!(w.counts(), &binned[..]);
        }
    }
}
