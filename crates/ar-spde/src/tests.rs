//! Tests of the whole step through the public API: hand-computed steps, mass conservation
//! (proptest), steady profiles, random-draw bookkeeping, value stability and a cheap
//! statistical sanity check. Full statistical validation against the exact theory lives in
//! the workspace's validation crate.

use crate::{Diffusion, DiffusionParams, SpdeError};
use ar_core::seed::{stream, Component, SimRng};
use ar_core::system::Scheme;
use ar_core::{ContinuumMethod, Edge};
use proptest::prelude::*;
use rand::{Rng, RngCore};
use rand_distr::StandardNormal;

fn rng(seed: u64) -> SimRng {
    stream(seed, 0, Component::Continuum)
}

fn block(params: DiffusionParams, initial: &[f64]) -> Diffusion {
    Diffusion::new(params, initial).expect("valid block")
}

#[test]
fn constructor_checks_the_initial_state() {
    let p = DiffusionParams::stochastic(3, 0.1, 1.0, 0.001, Scheme::Explicit);
    assert_eq!(
        Diffusion::new(p.clone(), &[1.0; 2]).unwrap_err(),
        SpdeError::InitialLength { cells: 3, got: 2 }
    );
    let err = Diffusion::new(p.clone(), &[1.0, f64::NAN, 1.0]).unwrap_err();
    assert!(matches!(err, SpdeError::NonFiniteInitial { cell: 1, .. }));
    let bad = DiffusionParams { dt: 0.1, ..p };
    assert!(matches!(
        Diffusion::new(bad, &[1.0; 3]),
        Err(SpdeError::ExplicitUnstable { .. })
    ));
}

#[test]
fn explicit_step_by_hand() {
    let (dx, lambda) = (0.5, 0.2);
    let p = DiffusionParams::deterministic(2, dx, 1.0, lambda * dx * dx, Scheme::Explicit);
    let mut b = block(p, &[1.0, 3.0]);
    let (l, r) = b.step(Edge::Density(2.0), Edge::Transfer(0.5), &mut rng(0));
    let rho = b.densities();
    assert!((rho[0] - (1.0 + lambda * (1.0 + 2.0))).abs() < 1e-14);
    assert!((rho[1] - (3.0 - 2.0 * lambda + 0.5 / dx)).abs() < 1e-14);
    assert!((l - lambda * dx).abs() < 1e-15);
    assert_eq!(r, 0.5);
}

#[test]
fn crank_nicolson_step_by_hand() {
    // One cell between two ghosts: (1 + lambda) rho' = (1 - lambda) rho + lambda (gL + gR).
    let (dx, lambda) = (0.25, 3.0);
    let p =
        DiffusionParams::deterministic(1, dx, 2.0, lambda * dx * dx / 2.0, Scheme::CrankNicolson);
    let mut b = block(p, &[10.0]);
    let (gl, gr) = (4.0, 1.0);
    let (l, r) = b.step(Edge::Density(gl), Edge::Density(gr), &mut rng(0));
    let new = ((1.0 - lambda) * 10.0 + lambda * (gl + gr)) / (1.0 + lambda);
    assert!((b.densities()[0] - new).abs() < 1e-13);
    let avg = 0.5 * (10.0 + new);
    assert!((l - lambda * dx * (gl - avg)).abs() < 1e-13);
    assert!((r - lambda * dx * (gr - avg)).abs() < 1e-13);
}

#[test]
fn add_mass_changes_density_by_mass_over_dx() {
    let p = DiffusionParams::deterministic(3, 0.5, 1.0, 0.01, Scheme::Explicit);
    let mut b = block(p, &[1.0; 3]);
    b.add_mass(2, 1.5);
    assert_eq!(b.densities(), &[1.0, 1.0, 4.0]);
    assert_eq!(b.mass(), 0.5 * 6.0);
}

#[test]
#[should_panic(expected = "outside the block")]
fn add_mass_outside_the_block_panics() {
    let p = DiffusionParams::deterministic(3, 0.5, 1.0, 0.01, Scheme::Explicit);
    block(p, &[1.0; 3]).add_mass(3, 1.0);
}

#[test]
fn negative_cells_are_counted_once_per_step() {
    let p = DiffusionParams::deterministic(3, 1.0, 1.0, 0.1, Scheme::Explicit);
    let mut b = block(p, &[-1.0, 5.0, -2.0]);
    b.step(Edge::Transfer(0.0), Edge::Transfer(0.0), &mut rng(0));
    // -1 + 0.1 * 6 = -0.4 and -2 + 0.1 * 7 = -1.3: two negative cells.
    assert_eq!(b.negative_events(), 2);
    b.step(Edge::Transfer(0.0), Edge::Transfer(0.0), &mut rng(0));
    let now = b.densities().iter().filter(|&&r| r < 0.0).count() as u64;
    assert!(now > 0);
    assert_eq!(b.negative_events(), 2 + now);
}

/// `k` standard normals drawn from a fresh stream, then the next raw word: what a stream
/// looks like after a step that drew `k` noise values.
fn after_draws(seed: u64, k: usize) -> u64 {
    let mut r = rng(seed);
    for _ in 0..k {
        let _: f64 = r.sample(StandardNormal);
    }
    r.next_u64()
}

#[test]
fn one_draw_per_noisy_face_and_none_at_transfer_faces() {
    for scheme in [Scheme::Explicit, Scheme::CrankNicolson] {
        // Faces 0, 2 and 4 of a 4-cell block noisy.
        let noisy = vec![true, false, true, false, true];
        let p = DiffusionParams {
            noisy,
            ..DiffusionParams::deterministic(4, 0.1, 1.0, 0.002, scheme)
        };
        let init = [100.0, 120.0, 90.0, 110.0];
        for (left, right, draws) in [
            (Edge::Density(100.0), Edge::Density(100.0), 3),
            (Edge::Transfer(1.0), Edge::Density(100.0), 2),
            (Edge::Transfer(1.0), Edge::Transfer(-1.0), 1),
        ] {
            let mut r = rng(9);
            block(p.clone(), &init).step(left, right, &mut r);
            assert_eq!(
                r.next_u64(),
                after_draws(9, draws),
                "{scheme:?} {left:?} {right:?}"
            );
        }
        // A deterministic block draws nothing.
        let mut r = rng(9);
        block(
            DiffusionParams::deterministic(4, 0.1, 1.0, 0.002, scheme),
            &init,
        )
        .step(Edge::Density(1.0), Edge::Density(2.0), &mut r);
        assert_eq!(r.next_u64(), after_draws(9, 0));
    }
}

#[test]
fn transfer_edges_return_the_prescribed_mass() {
    for scheme in [Scheme::Explicit, Scheme::CrankNicolson] {
        let mut b = block(
            DiffusionParams::stochastic(5, 0.1, 1.0, 0.002, scheme),
            &[50.0; 5],
        );
        let (l, r) = b.step(Edge::Transfer(2.5), Edge::Transfer(-1.25), &mut rng(4));
        assert_eq!((l, r), (2.5, -1.25));
    }
}

fn edge() -> impl Strategy<Value = Edge> {
    prop_oneof![
        (0.0..3000.0f64).prop_map(Edge::Density),
        (-40.0..40.0f64).prop_map(Edge::Transfer)
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// `mass' - mass = left + right` to round-off on every step, for both schemes, random
    /// edges of both kinds, any noise mask; Transfer edges return exactly `T`; the negative
    /// count grows by the number of negative cells.
    #[test]
    fn mass_is_conserved_to_round_off(
        cells in 1usize..40,
        crank_nicolson in any::<bool>(),
        lambda in 0.001..0.5f64,
        dx in 0.01..2.0f64,
        diffusion in 0.1..10.0f64,
        mask in (0u8..3, any::<u64>()),
        initial in proptest::collection::vec(-10.0..3000.0f64, 40),
        edges in proptest::collection::vec((edge(), edge()), 1..12),
        seed in any::<u64>(),
    ) {
        let (scheme, lambda) = if crank_nicolson { (Scheme::CrankNicolson, 20.0 * lambda) } else { (Scheme::Explicit, lambda) };
        let noisy: Vec<bool> = (0..=cells)
            .map(|f| match mask.0 { 0 => true, 1 => false, _ => (mask.1 >> (f % 64)) & 1 == 1 })
            .collect();
        let dt = lambda * dx * dx / diffusion;
        let params = DiffusionParams {
            cells,
            dx,
            diffusion,
            dt,
            scheme,
            noisy,
            ..DiffusionParams::default()
        };
        let mut b = Diffusion::new(params, &initial[..cells]).unwrap();
        let mut r = stream(seed, 0, Component::Continuum);
        for &(left, right) in &edges {
            let before = b.mass();
            let abs_before: f64 = b.densities().iter().map(|x| x.abs()).sum::<f64>() * dx;
            let events = b.negative_events();
            let (l, rr) = b.step(left, right, &mut r);
            let abs_after: f64 = b.densities().iter().map(|x| x.abs()).sum::<f64>() * dx;
            let scale = abs_before + abs_after + l.abs() + rr.abs();
            let tol = 8.0 * (cells + 4) as f64 * f64::EPSILON * scale;
            let err = b.mass() - before - l - rr;
            prop_assert!(err.abs() <= tol, "discrepancy {err:e} > {tol:e}");
            if let Edge::Transfer(t) = left { prop_assert_eq!(l, t); }
            if let Edge::Transfer(t) = right { prop_assert_eq!(rr, t); }
            let negative = b.densities().iter().filter(|&&x| x < 0.0).count() as u64;
            prop_assert_eq!(b.negative_events(), events + negative);
        }
    }
}

/// Deterministic relaxation to the linear profile between two ghosts one `dx` outside.
fn relaxes_to_linear_profile(scheme: Scheme, lambda: f64, steps: usize) {
    let (n, dx, d) = (10, 0.1, 0.5);
    let p = DiffusionParams::deterministic(n, dx, d, lambda * dx * dx / d, scheme);
    let mut b = block(p, &[500.0; 10]);
    let (gl, gr) = (1000.0, 2000.0);
    let mut through = (0.0, 0.0);
    for _ in 0..steps {
        through = b.step(Edge::Density(gl), Edge::Density(gr), &mut rng(0));
    }
    for (i, rho) in b.densities().iter().enumerate() {
        let exact = gl + (i + 1) as f64 / (n + 1) as f64 * (gr - gl);
        assert!(
            (rho - exact).abs() < 1e-10 * exact,
            "{scheme:?} cell {i}: {rho} vs {exact}"
        );
    }
    // The steady transfer is Fick's flux across the whole block, in through the right.
    let fick = lambda * dx * (gr - gl) / (n + 1) as f64;
    assert!(
        (through.0 + fick).abs() < 1e-9 * fick,
        "{scheme:?} {through:?} vs {fick}"
    );
    assert!(
        (through.1 - fick).abs() < 1e-9 * fick,
        "{scheme:?} {through:?} vs {fick}"
    );
}

#[test]
fn explicit_converges_to_the_linear_profile() {
    // Slowest mode decays by 1 - 4 lambda sin^2(pi/22) = 0.968 a step.
    relaxes_to_linear_profile(Scheme::Explicit, 0.4, 3000);
}

#[test]
fn crank_nicolson_converges_to_the_linear_profile() {
    // Slowest mode decays by 0.85 a step, the fastest by -0.59.
    relaxes_to_linear_profile(Scheme::CrankNicolson, 2.0, 400);
}

#[test]
fn crank_nicolson_with_zero_transfer_edges_conserves_mass() {
    let (n, dx) = (12, 0.2);
    let p = DiffusionParams::deterministic(n, dx, 1.0, 0.2, Scheme::CrankNicolson); // lambda = 5
    let initial: Vec<f64> = (0..n).map(|i| 100.0 + 50.0 * (i as f64).sin()).collect();
    let mut b = block(p.clone(), &initial);
    let m0 = b.mass();
    for _ in 0..1000 {
        let (l, r) = b.step(Edge::Transfer(0.0), Edge::Transfer(0.0), &mut rng(0));
        assert_eq!((l, r), (0.0, 0.0));
        assert!((b.mass() - m0).abs() <= 64.0 * f64::EPSILON * m0);
    }
    // Closed block: relaxes to the uniform mean.
    let mean = m0 / (n as f64 * dx);
    assert!(b.densities().iter().all(|r| (r - mean).abs() < 1e-9 * mean));

    // One zero-Transfer edge, one reservoir: relaxes to the reservoir density.
    let mut b = block(p, &initial);
    for _ in 0..2000 {
        b.step(Edge::Transfer(0.0), Edge::Density(300.0), &mut rng(0));
    }
    assert!(b
        .densities()
        .iter()
        .all(|r| (r - 300.0).abs() < 1e-9 * 300.0));
}

/// Value stability: a fixed seed gives these exact bits (part of the reproducibility
/// contract; a change here changes every stochastic run of the workspace).
#[test]
fn value_stability() {
    let mut got = Vec::new();
    for scheme in [Scheme::Explicit, Scheme::CrankNicolson] {
        let p = DiffusionParams::stochastic(4, 0.1, 1.0, 0.001, scheme);
        let mut b = block(p, &[100.0, 110.0, 90.0, 105.0]);
        let mut r = stream(2024, 0, Component::Continuum);
        let (l, rr) = b.step(Edge::Density(100.0), Edge::Transfer(0.5), &mut r);
        let (l2, _) = b.step(Edge::Density(100.0), Edge::Density(95.0), &mut r);
        got.extend([l.to_bits(), rr.to_bits(), l2.to_bits()]);
        got.extend(b.densities()[..2].iter().map(|x| x.to_bits()));
    }
    assert_eq!(got, PINNED);
}

const PINNED: [u64; 10] = [
    13_834_621_240_294_920_284,
    4_602_678_819_172_646_912,
    13_834_631_335_109_696_842,
    4_635_516_817_048_513_818,
    4_632_784_007_704_173_798,
    13_834_108_036_978_412_611,
    4_602_678_819_172_646_912,
    13_834_870_153_768_382_576,
    4_635_451_201_453_041_980,
    4_633_511_872_104_620_539,
];

/// Batch means of a per-step observable: `(mean, standard error, batches)`.
fn batch_means(samples: &[f64], batches: usize) -> (f64, f64) {
    let len = samples.len() / batches;
    let means: Vec<f64> = samples
        .chunks_exact(len)
        .map(|c| c.iter().sum::<f64>() / len as f64)
        .collect();
    let b = means.len() as f64;
    let mean = means.iter().sum::<f64>() / b;
    let var = means.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / (b - 1.0);
    (mean, (var / b).sqrt())
}

/// Crank–Nicolson's stationary covariance is exactly `rho/dx` with no correlations at any
/// `dt` (docs/algorithms.md; with the state-dependent amplitude this holds because the noise variance is
/// linear in the mean density and the clamp never acts at `rho dx = 100`).
///
/// Threshold: 5 batch-means standard errors with 50 batches (Student t with 49 degrees of
/// freedom: two-sided false-positive rate below 1e-5 per check, two checks). The batches are
/// 8000 steps long against a correlation time of about 3 steps, so they are independent.
#[test]
fn crank_nicolson_equilibrium_variance_is_rho_over_dx() {
    let (n, dx, d, rho0) = (4, 0.1, 1.0, 1000.0);
    let p = DiffusionParams::stochastic(n, dx, d, dx * dx / d, Scheme::CrankNicolson); // lambda = 1
    let mut b = block(p, &[rho0; 4]);
    let mut r = stream(11, 0, Component::Other(1));
    let edge = Edge::Density(rho0);
    for _ in 0..200 {
        b.step(edge, edge, &mut r);
    }
    let unit = rho0 / dx;
    let steps = 400_000;
    let (mut var, mut cov) = (Vec::with_capacity(steps), Vec::with_capacity(steps));
    for _ in 0..steps {
        b.step(edge, edge, &mut r);
        let dev: Vec<f64> = b.densities().iter().map(|x| x - rho0).collect();
        var.push(dev.iter().map(|x| x * x).sum::<f64>() / (n as f64 * unit));
        cov.push(dev[1] * dev[2] / unit);
    }
    let (v, v_err) = batch_means(&var, 50);
    let (c, c_err) = batch_means(&cov, 50);
    assert!(
        (v - 1.0).abs() < 5.0 * v_err,
        "variance / (rho/dx) = {v} +- {v_err}"
    );
    assert!(
        c.abs() < 5.0 * c_err,
        "neighbour covariance / (rho/dx) = {c} +- {c_err}"
    );
    // The estimate must be sharp enough to mean something (a 10% error would show).
    assert!(v_err < 0.01, "standard error {v_err}");
}

/// One explicit step from a uniform state with both ghosts at the same density changes a
/// single cell by `(J^noise_0 - J^noise_1)/dx`: exactly Gaussian, mean 0, variance
/// `4 D dt rho / dx^3`. Threshold: 5 standard errors of independent samples (normal tails:
/// false-positive rate 6e-7 per check).
#[test]
fn explicit_one_step_noise_has_the_fluctuating_diffusion_variance() {
    let (dx, d, dt, rho0) = (0.1, 1.0, 0.0025, 1000.0);
    let fresh = block(
        DiffusionParams::stochastic(1, dx, d, dt, Scheme::Explicit),
        &[rho0],
    );
    let mut r = stream(12, 0, Component::Other(2));
    let samples = 20_000;
    let expected = 4.0 * d * dt * rho0 / dx.powi(3);
    let (mut sum, mut sum_sq) = (0.0, 0.0);
    for _ in 0..samples {
        let mut b = fresh.clone();
        let (l, rr) = b.step(Edge::Density(rho0), Edge::Density(rho0), &mut r);
        let delta = b.densities()[0] - rho0;
        assert!((delta - (l + rr) / dx).abs() < 1e-9 * expected.sqrt());
        sum += delta;
        sum_sq += delta * delta;
    }
    let n = samples as f64;
    let mean = sum / n;
    let var = sum_sq / n; // the mean is known to be 0
    assert!(mean.abs() < 5.0 * (expected / n).sqrt(), "mean {mean}");
    let rel = var / expected - 1.0;
    assert!(
        rel.abs() < 5.0 * (2.0 / n).sqrt(),
        "variance ratio - 1 = {rel}"
    );
}

/// `amend_transfer` turns the step with `Transfer(T)` into the step with `Transfer(T + q)`
/// drawn with the same noise, for both schemes and either interface side; the mass changes
/// by `q` plus the returned change at the other (Density) end, and that end's returned
/// transfer of the re-solved step differs by exactly that amount.
#[test]
fn amend_transfer_is_the_step_with_the_amended_transfer() {
    use ar_core::Side;
    for scheme in [Scheme::Explicit, Scheme::CrankNicolson] {
        for right in [false, true] {
            for n in [1usize, 2, 7] {
                let dx = 0.1;
                let dt = if scheme == Scheme::Explicit {
                    0.004
                } else {
                    0.05
                };
                let p = DiffusionParams::stochastic(n, dx, 1.0, dt, scheme);
                let init: Vec<f64> = (0..n).map(|i| 900.0 + 37.0 * i as f64).collect();
                let (t, q, g) = (3.5, -2.25, 1100.0);
                let edges = |tr: f64| {
                    if right {
                        (Edge::Density(g), Edge::Transfer(tr))
                    } else {
                        (Edge::Transfer(tr), Edge::Density(g))
                    }
                };
                let mut a = block(p.clone(), &init);
                let (l0, r0) = edges(t);
                let (ja, ka) = a.step(l0, r0, &mut rng(9));
                let before = a.mass();
                let side = if right { Side::Right } else { Side::Left };
                let resp = a.transfer_response(side);
                let end = if right { n - 1 } else { 0 };
                let end_before = a.densities()[end];
                let far = a.amend_transfer(side, q);
                let mut b = block(p, &init);
                let (l1, r1) = edges(t + q);
                let (jb, kb) = b.step(l1, r1, &mut rng(9));
                for (x, y) in a.densities().iter().zip(b.densities()) {
                    assert!(
                        (x - y).abs() < 1e-10 * y.abs(),
                        "{scheme:?} {right} {n}: {x} vs {y}"
                    );
                }
                assert!((a.densities()[end] - end_before - resp * q).abs() < 1e-10 * 1000.0);
                let far_b = if right { jb - ja } else { kb - ka };
                assert!((far - far_b).abs() < 1e-10, "{far} vs {far_b}");
                assert!((a.mass() - before - q - far).abs() < 1e-10 * before);
                if scheme == Scheme::Explicit {
                    assert_eq!(far, 0.0);
                    assert!((resp - 1.0 / dx).abs() < 1e-12);
                } else {
                    assert!(resp > 0.0 && resp < 1.0 / dx);
                }
            }
        }
    }
}

#[test]
#[should_panic(expected = "not a Transfer edge")]
fn amend_transfer_needs_a_transfer_edge() {
    use ar_core::Side;
    let p = DiffusionParams::deterministic(3, 0.1, 1.0, 0.05, Scheme::CrankNicolson);
    let mut b = block(p, &[1.0; 3]);
    b.step(Edge::Density(1.0), Edge::Density(1.0), &mut rng(0));
    b.amend_transfer(Side::Left, 1.0);
}
