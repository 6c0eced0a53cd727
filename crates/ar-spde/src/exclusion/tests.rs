use super::*;
use ar_core::normal::standard_normal;
use ar_core::seed::{stream, Component, SimRng};
use proptest::prelude::*;
use rand::RngCore;

fn rng(seed: u64) -> SimRng {
    stream(seed, 0, Component::Continuum)
}

#[test]
fn stability_bound_names_time_dt_and_both_limits() {
    // S = 4, p = 1, q = 0: D = 1/2, dx^2/(2D) = 16, 2D/(v (1 + 2/(3S)))^2 = (6/7)^2.
    let p = ExclusionPdeParams::stochastic(3, 4, 1.0, 0.0, 0.7);
    let (diffusive, adv) = p.dt_bounds();
    assert_eq!(diffusive, 16.0);
    assert!((adv - 36.0 / 49.0).abs() < 1e-15);
    assert!(p.validate().is_ok());
    let err = ExclusionPde::new(
        ExclusionPdeParams {
            dt: 0.74,
            ..p.clone()
        },
        &[0.5; 3],
    )
    .unwrap_err();
    let msg = err.to_string();
    assert!(msg.starts_with("dt: the continuum step 0.74"), "{msg}");
    assert!(msg.contains(&format!("dt_max = {adv} ")), "{msg}");
    assert!(msg.contains("dx^2/(2D) = 16"), "{msg}");
    // Godunov's bound, dx^2 / (2D + |v| dx) = 16 / 5.
    let g = ExclusionPdeParams {
        drift: DriftFlux::Godunov,
        ..p.clone()
    };
    assert_eq!(g.dt_bounds().1, 16.0 / 5.0);
    // The symmetric case has only the diffusive bound.
    let s = ExclusionPdeParams::stochastic(3, 4, 1.0, 1.0, 8.0);
    assert_eq!(s.dt_bounds().1, f64::INFINITY);
    assert!(s.validate().is_ok());
    assert!(matches!(
        ExclusionPdeParams { dt: 8.5, ..s }.validate(),
        Err(SpdeError::ExclusionUnstable { .. })
    ));
}

#[test]
fn rejects_bad_parameters() {
    let good = ExclusionPdeParams::stochastic(3, 4, 1.0, 0.5, 0.1);
    let cases: [(ExclusionPdeParams, &str); 4] = [
        (
            ExclusionPdeParams {
                sites_per_cell: 0,
                ..good.clone()
            },
            "sites_per_cell",
        ),
        (
            ExclusionPdeParams {
                left_rate: -0.1,
                ..good.clone()
            },
            "left_rate",
        ),
        (
            ExclusionPdeParams {
                right_rate: 0.0,
                left_rate: 0.0,
                ..good.clone()
            },
            "right_rate + left_rate",
        ),
        (
            ExclusionPdeParams {
                dt: f64::NAN,
                ..good.clone()
            },
            "dt",
        ),
    ];
    for (bad, key) in cases {
        let msg = bad.validate().unwrap_err().to_string();
        assert!(msg.starts_with(key), "{msg}");
    }
    assert_eq!(
        ExclusionPdeParams {
            noisy: vec![true; 3],
            ..good.clone()
        }
        .validate(),
        Err(SpdeError::NoiseMaskLength { cells: 3, got: 3 })
    );
    assert!(matches!(
        ExclusionPde::new(good, &[0.5, f64::INFINITY, 0.5]),
        Err(SpdeError::NonFiniteInitial { cell: 1, .. })
    ));
}

#[test]
fn deterministic_step_by_hand() {
    // Two cells of S = 2, p = 1, q = 0.5 (D = 0.75, v = 0.5), dt = 0.2; no noise, so the
    // drift's face value has no 1/S term.
    let (s, p, q, dt) = (2usize, 1.0, 0.5, 0.2);
    let par = ExclusionPdeParams::deterministic(2, s, p, q, dt);
    let mut b = ExclusionPde::new(par, &[0.25, 1.2]).unwrap();
    let (d, v, dx) = (0.75, 0.5, 2.0);
    let m = |a: f64, b: f64| {
        let (a, b) = (a.clamp(0.0, 1.0), b.clamp(0.0, 1.0));
        (a + b) / 2.0 - (a * a + a * b + b * b) / 3.0
    };
    let f0 = dt * (v * m(0.9, 0.25) + d * (0.9 - 0.25) / dx);
    let f1 = dt * (v * m(0.25, 1.2) + d * (0.25 - 1.2) / dx);
    let (l, r) = b.step(Edge::Density(0.9), Edge::Transfer(-0.05), &mut rng(0));
    assert!((l - f0).abs() < 1e-15);
    assert_eq!(r, -0.05);
    let u = b.densities();
    assert!((u[0] - (0.25 + (f0 - f1) / 2.0)).abs() < 1e-15);
    assert!((u[1] - (1.2 + (f1 - 0.05) / 2.0)).abs() < 1e-15);
    // The overfull cell stays overfull and is counted; the clamped mobility of a face next
    // to it is that of a full cell.
    assert_eq!(b.overfull_events(), u64::from(u[1] > 1.0));
    assert_eq!(face_mobility(0.25, 1.2), face_mobility(0.25, 1.0));
    assert_eq!(face_mobility(-0.1, 0.0), 0.0);
    // Uniform occupations: the noisy drift value is u (1 - u) (1 + 2/(3S)), the noiseless one
    // u (1 - u); the product mobility is u (1 - u) either way.
    let u0 = 0.3;
    assert!((drift_mobility(u0, u0, 0.0) - u0 * (1.0 - u0)).abs() < 1e-15);
    let corr = drift_mobility(u0, u0, 2.0 / 96.0) / (u0 * (1.0 - u0));
    assert!((corr - (1.0 + 2.0 / 96.0)).abs() < 1e-14);
    // The drift differs from the product form by a third of the squared jump.
    let (a, c) = (0.2, 0.7);
    let jump = (c - a) * (c - a) / 3.0;
    assert!((face_mobility(a, c) - drift_mobility(a, c, 0.0) - jump).abs() < 1e-15);
}

#[test]
fn symmetric_deterministic_block_relaxes_to_the_linear_profile() {
    let (n, s) = (9, 8);
    let par = ExclusionPdeParams::deterministic(n, s, 1.0, 1.0, 20.0);
    let mut b = ExclusionPde::new(par, &vec![0.5; n]).unwrap();
    let (rl, rr) = (0.9, 0.1);
    let mut t = (0.0, 0.0);
    for _ in 0..4000 {
        t = b.step(Edge::Density(rl), Edge::Density(rr), &mut rng(0));
    }
    for (i, u) in b.densities().iter().enumerate() {
        let exact = rl + (i + 1) as f64 / (n + 1) as f64 * (rr - rl);
        assert!((u - exact).abs() < 1e-12, "{i}: {u} vs {exact}");
    }
    // Fick's current through (n + 1) dx with D = 1, plus the constant drift-free mobility.
    let fick = 20.0 * (rl - rr) / ((n + 1) as f64 * s as f64);
    assert!((t.0 - fick).abs() < 1e-12 && (t.1 + fick).abs() < 1e-12);
}

#[test]
fn asymmetric_steady_state_carries_one_current() {
    // Drift between reservoirs, resolved cells (S = 1: Pe = 2, central is monotone): at the
    // steady state every face carries the same transfer (the end transfers balance), and a
    // low-density reservoir gives a low-density bulk.
    let par = ExclusionPdeParams::deterministic(40, 1, 1.0, 0.0, 0.25);
    let mut b = ExclusionPde::new(par, &[0.5; 40]).unwrap();
    let mut t = (0.0, 0.0);
    for _ in 0..40_000 {
        t = b.step(Edge::Density(0.2), Edge::Density(0.6), &mut rng(0));
    }
    assert!((t.0 + t.1).abs() < 1e-12 * t.0.abs());
    let mid = b.densities()[20];
    assert!((mid - 0.2).abs() < 0.01, "{mid}");
    assert_eq!(b.negative_events() + b.overfull_events(), 0);
}

#[test]
fn godunov_drift_resolves_a_boundary_layer_in_a_cell() {
    // S = 16 (Pe = 32): the central block oscillates next to the right reservoir, the
    // Godunov block is monotone, with the low-density bulk and the exact TASEP current
    // r_L (1 - r_L) = 0.16 plus the Fick part of the gradient into the last cell.
    let run = |drift| {
        let par = ExclusionPdeParams {
            drift,
            ..ExclusionPdeParams::deterministic(12, 16, 1.0, 0.0, 0.5)
        };
        let mut b = ExclusionPde::new(par, &[0.5; 12]).unwrap();
        let mut t = (0.0, 0.0);
        for _ in 0..40_000 {
            t = b.step(Edge::Density(0.2), Edge::Density(0.6), &mut rng(0));
        }
        (b, t)
    };
    let (c, _) = run(DriftFlux::Central);
    assert!(c.negative_events() > 0, "central oscillates at Pe = 32");
    let (g, t) = run(DriftFlux::Godunov);
    assert_eq!(g.negative_events() + g.overfull_events(), 0);
    let u = g.densities();
    assert!(u.windows(2).all(|w| w[1] >= w[0] - 1e-12), "{u:?}");
    assert!((u[0] - 0.2).abs() < 1e-9, "{u:?}");
    assert!((t.0 + t.1).abs() < 1e-12);
    assert!((t.0 / 0.5 - 0.16).abs() < 1e-9, "{}", t.0 / 0.5);
    // Godunov's flux by hand: a rarefaction through the sonic point, a shock, v < 0.
    let g = |u: f64| u * (1.0 - u);
    assert_eq!(godunov_mobility(0.8, 0.2, true), 0.25);
    assert_eq!(godunov_mobility(0.2, 0.8, true), g(0.2).min(g(0.8)));
    assert_eq!(godunov_mobility(0.9, 0.7, true), g(0.7));
    assert_eq!(godunov_mobility(0.2, 0.8, false), 0.25);
    assert_eq!(godunov_mobility(0.8, 0.2, false), g(0.8).min(g(0.2)));
    assert_eq!(godunov_mobility(0.6, 0.9, false), g(0.6));
}

#[test]
fn restores_exactly_and_draws_in_face_order() {
    let mut par = ExclusionPdeParams::stochastic(5, 8, 1.0, 0.25, 1.0);
    par.noisy[2] = false;
    let mut a = ExclusionPde::new(par, &[0.1, 0.3, 0.5, 0.7, 0.9]).unwrap();
    let mut r = rng(3);
    for _ in 0..10 {
        a.step(Edge::Density(0.2), Edge::Transfer(0.01), &mut r);
    }
    let json = serde_json::to_string(&a).unwrap();
    let mut b: ExclusionPde = serde_json::from_str(&json).unwrap();
    assert_eq!(a, b);
    let mut r2 = r.clone();
    for _ in 0..10 {
        let x = a.step(Edge::Density(0.2), Edge::Transfer(0.01), &mut r);
        let y = b.step(Edge::Density(0.2), Edge::Transfer(0.01), &mut r2);
        assert_eq!(x, y);
    }
    assert_eq!(a.densities(), b.densities());
    // Faces 0, 1, 3, 4 noisy (face 2 off, face 5 a Transfer): four normals per step.
    let mut c = rng(9);
    let mut d = rng(9);
    a.step(Edge::Density(0.2), Edge::Transfer(0.01), &mut c);
    for _ in 0..4 {
        standard_normal(&mut d);
    }
    assert_eq!(c.next_u64(), d.next_u64());
}

#[test]
fn the_continuum_method_is_the_block() {
    let par = ExclusionPdeParams::stochastic(3, 4, 1.0, 0.25, 0.5);
    let mut a = ExclusionPde::new(par, &[0.2, 0.5, 0.9]).unwrap();
    let mut b = a.clone();
    assert_eq!(ContinuumMethod::state(&a, 2), 0.9);
    assert!((ContinuumMethod::content(&a) - 6.4).abs() < 1e-15);
    ContinuumMethod::add(&mut a, 1, 2.0);
    b.add_mass(1, 2.0);
    let (mut r1, mut r2) = (rng(4), rng(4));
    let x = ContinuumMethod::step(&mut a, Edge::Density(0.3), Edge::Density(0.6), &mut r1);
    let y = b.step(Edge::Density(0.3), Edge::Density(0.6), &mut r2);
    assert_eq!(x, y);
    let mut out = [0.0; 3];
    assert!(a.observe(&mut out, 3));
    assert_eq!(&out[..], a.densities());
}

#[test]
fn value_stability() {
    let par = ExclusionPdeParams::stochastic(4, 16, 1.0, 1.0 / 16.0, 1.0);
    let mut b = ExclusionPde::new(par, &[0.2, 0.2, 0.8, 0.8]).unwrap();
    let mut r = stream(21, 0, Component::Continuum);
    for _ in 0..10 {
        b.step(Edge::Density(0.2), Edge::Density(0.8), &mut r);
    }
    let bits: Vec<u64> = b.densities().iter().map(|u| u.to_bits()).collect();
    assert_eq!(bits, PINNED);
}
const PINNED: [u64; 4] = [
    4594068879877911852,
    4597268789442223951,
    4605217239523668321,
    4605433054499309040,
];

proptest! {
    #[test]
    fn mass_is_conserved(
        init in proptest::collection::vec(-0.2f64..1.2, 1..8),
        s in 1usize..40, q in 0.0f64..1.0, seed in 0u64..1000,
        kind in 0usize..4, rl in 0.0f64..1.0, tr in -2.0f64..2.0,
    ) {
        let n = init.len();
        let mut par = ExclusionPdeParams::stochastic(n, s, 1.0, q, 1.0);
        par.dt = 0.9 * par.dt_max();
        par.periodic = kind == 3;
        let mut b = ExclusionPde::new(par, &init).unwrap();
        let mut r = rng(seed);
        for _ in 0..20 {
            let before = b.mass();
            let (left, right) = match kind {
                0 => (Edge::Density(rl), Edge::Density(1.0 - rl)),
                1 => (Edge::Transfer(tr), Edge::Density(rl)),
                _ => (Edge::Density(rl), Edge::Transfer(tr)),
            };
            let (l, rt) = b.step(left, right, &mut r);
            if kind == 3 {
                prop_assert_eq!(l, -rt);
            }
            let scale = 1.0 + before.abs() + l.abs() + rt.abs();
            prop_assert!((b.mass() - before - l - rt).abs() < 1e-12 * scale);
        }
    }
}
