use super::chi2::assert_fits;
use crate::{LatticeWalkers, ParticleError, WalkerParams};
use ar_core::{seed, Crossings, Fill, ParticleMethod};

fn params(cells: usize, lambda: f64, left_fill: Fill, right_fill: Fill) -> WalkerParams {
    WalkerParams {
        cells,
        dx: 1.0,
        diffusion: 1.0,
        dt: lambda,
        left_fill,
        right_fill,
        ..WalkerParams::default()
    }
}

#[test]
fn rejects_bad_parameters_naming_the_parameter() {
    let mut rng = seed::stream(1, 0, seed::Component::Other(0));
    let p = WalkerParams::default();
    let err = LatticeWalkers::new(
        WalkerParams {
            dt: 0.6 * 0.0025,
            ..p
        },
        &[1.0; 20],
        Fill::Poisson,
        &mut rng,
    )
    .unwrap_err();
    let msg = err.to_string();
    assert!(msg.starts_with("dt = "), "{msg}");
    assert!(msg.contains("dt_max = dx^2 / (2 D) = 0.00125"), "{msg}");
    // lambda = 1/2 exactly is allowed.
    assert!(LatticeWalkers::new(
        params(3, 0.5, Fill::Poisson, Fill::Poisson),
        &[1.0; 3],
        Fill::Poisson,
        &mut rng
    )
    .is_ok());
    for (bad, key) in [
        (
            WalkerParams {
                diffusion: -1.0,
                ..p
            },
            "diffusion",
        ),
        (WalkerParams { dt: f64::NAN, ..p }, "dt"),
        (WalkerParams { dx: 0.0, ..p }, "dx"),
    ] {
        match LatticeWalkers::new(bad, &[1.0; 20], Fill::Poisson, &mut rng) {
            Err(ParticleError::OutOfRange { key: k, .. }) => assert_eq!(k, key),
            other => panic!("{key}: {other:?}"),
        }
    }
    assert!(matches!(
        LatticeWalkers::from_counts(WalkerParams { cells: 0, ..p }, vec![]),
        Err(ParticleError::OutOfRange { key: "cells", .. })
    ));
    let mut rho = [1.0; 20];
    rho[7] = -0.5;
    assert_eq!(
        LatticeWalkers::new(p, &rho, Fill::Poisson, &mut rng).unwrap_err(),
        ParticleError::InitialDensity {
            cell: 7,
            value: -0.5
        }
    );
    rho[7] = f64::INFINITY;
    assert!(LatticeWalkers::new(p, &rho, Fill::Rounded, &mut rng).is_err());
}

#[test]
#[should_panic(expected = "initial density has 3 entries for 20 cells")]
fn wrong_density_length_panics() {
    let mut rng = seed::stream(1, 0, seed::Component::Other(0));
    let _ = LatticeWalkers::new(WalkerParams::default(), &[1.0; 3], Fill::Poisson, &mut rng);
}

#[test]
fn initial_fill_follows_the_rule() {
    let mut rng = seed::stream(2, 0, seed::Component::Initial);
    let p = params(4, 0.1, Fill::Poisson, Fill::Poisson);
    // Rounded with whole mean counts is exact; zero density gives no walkers.
    let w = LatticeWalkers::new(p, &[0.0, 3.0, 17.0, 0.0], Fill::Rounded, &mut rng).unwrap();
    assert_eq!(w.counts(), &[0, 3, 17, 0]);
    let w = LatticeWalkers::new(
        WalkerParams { dx: 0.5, ..p },
        &[2.3, 0.0, 9.0, 1.0],
        Fill::Rounded,
        &mut rng,
    )
    .unwrap();
    assert!(w.counts()[0] <= 2 && w.counts()[1] == 0 && w.counts()[2] == 4 && w.counts()[3] <= 1);
}

#[test]
fn empty_block_with_empty_reservoirs_stays_empty() {
    let mut rng = seed::stream(3, 0, seed::Component::Particles);
    let mut w =
        LatticeWalkers::from_counts(params(5, 0.2, Fill::Poisson, Fill::Rounded), vec![0; 5])
            .unwrap();
    for _ in 0..10 {
        assert_eq!(w.step_counts(0.0, -3.0, &mut rng), Crossings::default());
    }
    assert_eq!(w.total(), 0);
}

/// One step from a fixed state, many times: the sample mean of each new count and of each
/// crossing against the exact `E[N'] = A N + b` (and the exact crossing means), with the
/// exact one-step standard deviation. Threshold 5 sigma: two-sided false-positive rate
/// 5.7e-7 per statistic, < 6e-6 over the 9 statistics (Bonferroni). The sample variance of
/// the two crowded cells is held against the exact multinomial variance to 10 % (more than
/// 7 of its standard deviations, ~1.0 % at K = 20000): independent hops instead of a
/// multinomial would be 40 % off.
#[test]
fn one_step_mean_is_the_explicit_scheme() {
    let lambda = 0.3;
    let n0 = vec![0u64, 3, 50, 1000, 7];
    let (g_l, g_r) = (20.0, 4.3);
    let w0 =
        LatticeWalkers::from_counts(params(5, lambda, Fill::Poisson, Fill::Rounded), n0.clone())
            .unwrap();
    let m = n0.len();
    let nf: Vec<f64> = n0.iter().map(|&n| n as f64).collect();
    let f = g_r - f64::floor(g_r);
    let (inj_l_var, inj_r_var) = (
        lambda * g_l,
        lambda * lambda * f * (1.0 - f) + lambda * (1.0 - lambda) * g_r,
    );
    let mut mean = Vec::new();
    let mut var = Vec::new();
    for i in 0..m {
        let left = if i == 0 {
            lambda * g_l
        } else {
            lambda * nf[i - 1]
        };
        let right = if i == m - 1 {
            lambda * g_r
        } else {
            lambda * nf[i + 1]
        };
        mean.push((1.0 - 2.0 * lambda) * nf[i] + left + right);
        let vl = if i == 0 {
            inj_l_var
        } else {
            lambda * (1.0 - lambda) * nf[i - 1]
        };
        let vr = if i == m - 1 {
            inj_r_var
        } else {
            lambda * (1.0 - lambda) * nf[i + 1]
        };
        var.push(2.0 * lambda * (1.0 - 2.0 * lambda) * nf[i] + vl + vr);
    }
    // Crossings: left_in, right_in, right_out (left_out is exactly 0 since N_0 = 0).
    mean.extend([lambda * g_l, lambda * g_r, lambda * nf[m - 1]]);
    var.extend([inj_l_var, inj_r_var, lambda * (1.0 - lambda) * nf[m - 1]]);

    let k = 20_000;
    let mut rng = seed::stream(11, 0, seed::Component::Other(2));
    let mut s = vec![0.0; mean.len()];
    let mut s2 = vec![0.0; mean.len()];
    for _ in 0..k {
        let mut w = w0.clone();
        let c = w.step_counts(g_l, g_r, &mut rng);
        assert_eq!(c.left_out, 0);
        let row = w.counts().iter().map(|&n| n as f64).chain([
            c.left_in as f64,
            c.right_in as f64,
            c.right_out as f64,
        ]);
        for (j, x) in row.enumerate() {
            s[j] += x;
            s2[j] += x * x;
        }
    }
    let kf = k as f64;
    for j in 0..mean.len() {
        let got = s[j] / kf;
        let z = (got - mean[j]) / (var[j] / kf).sqrt();
        assert!(
            z.abs() < 5.0,
            "statistic {j}: mean {got} vs {} (z = {z})",
            mean[j]
        );
    }
    for j in [2, 3] {
        let sv = s2[j] / kf - (s[j] / kf).powi(2);
        assert!(
            (sv / var[j] - 1.0).abs() < 0.1,
            "cell {j}: variance {sv} vs {}",
            var[j]
        );
    }
}

/// `ln Bin(k; n, p)` for `k = 0..=n` (ratio recursion from `k = 0`).
fn ln_binomial_pmf(n: u64, p: f64) -> Vec<f64> {
    let lpq = (p / (1.0 - p)).ln();
    let mut l = vec![n as f64 * (1.0 - p).ln()];
    for k in 1..=n {
        let kf = k as f64;
        l.push(l[k as usize - 1] + ((n as f64 - kf + 1.0) / kf).ln() + lpq);
    }
    l
}

/// The hops out of one cell, `(R, L)`, against the exact multinomial
/// `(lambda, lambda, 1 - 2 lambda)`: jointly for small counts (every `(R, L)` pair; the hops
/// by inversion and by BTRS, the right hops by coin bits), and by the marginals of `R` and `L` for a
/// count whose hops exceed the coin-bit limit (both binomial draws by BTRS).
#[test]
fn hops_out_of_a_cell_are_multinomial() {
    let draws = 200_000usize;
    let mut rng = seed::stream(12, 0, seed::Component::Other(2));
    // Joint: hops by inversion (n 2 lambda < 10) and by BTRS, right hops by coin bits.
    for (n, lambda) in [(20u64, 0.2), (60, 0.1)] {
        let w0 =
            LatticeWalkers::from_counts(params(1, lambda, Fill::Poisson, Fill::Poisson), vec![n])
                .unwrap();
        let side = n as usize + 1;
        let mut hist = vec![0.0; side * side];
        for _ in 0..draws {
            let mut w = w0.clone();
            let c = w.step_counts(0.0, 0.0, &mut rng);
            hist[c.right_out as usize * side + c.left_out as usize] += 1.0;
        }
        // P(R = r, L = l) = n! / (r! l! (n-r-l)!) lambda^(r+l) (1 - 2 lambda)^(n-r-l).
        let ln_fact: Vec<f64> = (0..=n)
            .scan(0.0, |acc, k| {
                if k > 0 {
                    *acc += (k as f64).ln();
                }
                Some(*acc)
            })
            .collect();
        let mut expected = vec![0.0; side * side];
        for r in 0..side {
            for l in 0..side - r {
                let stay = side - 1 - r - l;
                let lp = ln_fact[side - 1] - ln_fact[r] - ln_fact[l] - ln_fact[stay]
                    + (r + l) as f64 * lambda.ln()
                    + stay as f64 * (1.0 - 2.0 * lambda).ln();
                expected[r * side + l] = lp.exp() * draws as f64;
            }
        }
        assert_fits(&hist, &expected, &format!("joint (R, L), n = {n}"));
    }

    // Marginals, n = 4000, lambda = 0.3: about 2400 hops, beyond the coin-bit limit.
    let (n, lambda, draws) = (4000u64, 0.3, 50_000usize);
    let w0 = LatticeWalkers::from_counts(params(1, lambda, Fill::Poisson, Fill::Poisson), vec![n])
        .unwrap();
    let (mut right, mut left) = (vec![0.0; n as usize + 1], vec![0.0; n as usize + 1]);
    for _ in 0..draws {
        let mut w = w0.clone();
        let c = w.step_counts(0.0, 0.0, &mut rng);
        right[c.right_out as usize] += 1.0;
        left[c.left_out as usize] += 1.0;
    }
    let expected: Vec<f64> = ln_binomial_pmf(n, lambda)
        .iter()
        .map(|l| l.exp() * draws as f64)
        .collect();
    assert_fits(&right, &expected, "R, n = 4000");
    assert_fits(&left, &expected, "L, n = 4000");
}

/// Value stability: these numbers are part of the reproducibility contract (they change
/// only with the algorithm, its draw order, or the rand/rand_distr versions).
#[test]
fn pinned_outputs_for_a_fixed_seed() {
    let mut rng = seed::stream(2024, 0, seed::Component::Particles);
    let p = WalkerParams {
        cells: 6,
        dx: 0.1,
        diffusion: 1.0,
        dt: 0.002,
        left_fill: Fill::Poisson,
        right_fill: Fill::Rounded,
        ..WalkerParams::default()
    };
    let mut w = LatticeWalkers::new(
        p,
        &[100.0, 0.0, 50.0, 2000.0, 10.0, 5.0],
        Fill::Poisson,
        &mut rng,
    )
    .unwrap();
    let mut crossings = Crossings::default();
    for _ in 0..5 {
        crossings.add(&w.step_counts(300.0, 45.0, &mut rng));
    }
    assert_eq!(w.counts(), PINNED_COUNTS);
    assert_eq!(crossings, PINNED_CROSSINGS);
}

const PINNED_COUNTS: &[u64] = &[30, 24, 59, 61, 51, 21];
const PINNED_CROSSINGS: Crossings<u64> = Crossings {
    left_in: 28,
    left_out: 11,
    right_in: 3,
    right_out: 7,
};
