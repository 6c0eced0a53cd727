//! Diffusion paths held against exact theory nowhere else (release mode): the rounded
//! handshake and the rounded reservoir, the half-stochastic PDE (`noisy_faces`), and the
//! two-time correlations of Crank–Nicolson, reflux and implicit-reflux hybrids.
//!
//! Equal-time cases compare the 20 cell means and every entry of the covariance's upper
//! triangle (230 comparisons, 32 batches); the lagged cases compare every entry of
//! `<d rho(t + k) d rho(t)^T>` at lags 1, 10 and 100 continuum steps (1200 comparisons, 64
//! batches) against `A^k C` from `ar_theory::moments` with `Request { lags }`. Thresholds:
//! family-wise false-positive rate `ALPHA = 1e-3` per case, Bonferroni over its
//! comparisons, Student-t with `batches - 1` degrees of freedom, batch-means errors.
//!
//! The rounded fill `N = floor(m + U)` has variance `f (1 - f)`, `f = frac(m)`. At a
//! reservoir `m = rho dx` is fixed, so the theory is exact. At a handshake `m` is the
//! fluctuating continuum count; the theory takes `E[f (1 - f)] = 1/6` (a uniform `f`), an
//! approximation, but one that cannot decide a comparison: the covariance is affine in the
//! value taken for `E[f (1 - f)]`, and each rounded case computes the sensitivity of every
//! compared entry from the two theories (`1/6` and `f (1 - f)` at the mean count) and
//! requires that *any* value in `[0, 1/4]` move every entry by less than 0.05 of its
//! batch-means error (measured: 2.7e-3 and 8.3e-3), and that the Gaussian-smoothing
//! bound on `|E[f (1 - f)] - 1/6|` for the theory's handshake count variance (24 and 52
//! particles^2) be negligible (below 1e-200).
//!
//! Rounded reservoirs are run at `lambda = 0.25`, where their injections are ~`lambda`
//! below Poisson and the end cells' variances 9 % below `mean/dx`: the same run is also
//! held against the product-Poisson law of Poisson reservoirs, which must fail.

use ar_core::system::{ContinuumKind as C, Coupling, DiffusionSystem, ParticleKind as P, Scheme};
use ar_core::Fill;
use ar_theory::diffusion::{diffusion, diffusion_with, Options, RoundedHandshake};
use ar_validation::*;

const BATCHES: u64 = 32;

/// Means and every covariance entry of `sys` against its exact theory.
fn equal_time(name: &str, sys: &DiffusionSystem, seed: u64, steps: u64) -> Vec<Check> {
    let th = diffusion(sys).expect("exact theory");
    assert!(th.residual < 1e-10, "{name}: residual {}", th.residual);
    let every = (4 / sys.layout.substeps as u64).max(1);
    let stats = measure(
        sys,
        ar_validation::seed(seed),
        20_000,
        steps,
        every,
        BATCHES,
    );
    let checks = covariance_checks(&stats, &th.mean, &th.cov);
    assert_agrees(name, &checks, stats.batches().len());
    checks
}

/// How far the rounded handshakes' `E[f (1 - f)] = 1/6` can move the compared entries, in
/// units of their errors. The covariance is affine in the value `q` taken for
/// `E[f (1 - f)]` (it enters the injection noise only), so the sensitivity per entry is
/// `S = (C(q_mean) - C(1/6)) / (q_mean - 1/6)`, `q_mean = f (1 - f)` at the mean count
/// (both theories). The true `E[f (1 - f)]` of a count with a smooth density of standard
/// deviation `s` differs from `1/6` by at most `sum_k exp(-2 pi^2 k^2 s^2) / (pi^2 k^2)`
/// (the Fourier series of `f (1 - f)`, Gaussian smoothing); `s` is the handshake count's
/// standard deviation from the theory. Returns `(worst case, smoothed)`: the largest
/// `|S_ij| / err_ij` times `1/6` (any `q` in `[0, 1/4]`) and times that smoothed bound.
fn rounded_bound(sys: &DiffusionSystem, checks: &[Check], handshakes: &[usize]) -> (f64, f64) {
    let uni = diffusion(sys).unwrap();
    let at = diffusion_with(
        sys,
        &Options {
            rounded_handshake: RoundedHandshake::AtMean,
            ..Options::default()
        },
    )
    .unwrap();
    let m = sys.grid.cells;
    let dx = sys.grid.dx();
    let q: Vec<f64> = handshakes
        .iter()
        .map(|&h| Fill::Rounded.variance(uni.mean[h] * dx))
        .collect();
    assert!(
        q.iter().all(|&x| (x - q[0]).abs() < 1e-6) && (q[0] - 1.0 / 6.0).abs() > 0.02,
        "one f(1-f) at the mean for all handshakes, away from 1/6: {q:?}"
    );
    let s2 = handshakes
        .iter()
        .map(|&h| uni.cov_at(h, h) * dx * dx)
        .fold(f64::INFINITY, f64::min);
    let pi2 = std::f64::consts::PI.powi(2);
    let smooth: f64 = (1..50)
        .map(|k| (-2.0 * pi2 * (k * k) as f64 * s2).exp() / (pi2 * (k * k) as f64))
        .sum();
    let mut worst: f64 = 0.0;
    for c in checks {
        if let Some(ij) = c.label.strip_prefix("cov[") {
            let (i, j) = ij.trim_end_matches(']').split_once(',').unwrap();
            let (i, j): (usize, usize) = (i.parse().unwrap(), j.parse().unwrap());
            let k = (i - 1) * m + j - 1;
            let sens = (at.cov[k] - uni.cov[k]) / (q[0] - 1.0 / 6.0);
            worst = worst.max(sens.abs() / c.err);
        }
    }
    eprintln!(
        "  handshake count variance {s2:.2}: |E[f(1-f)] - 1/6| <= {smooth:.2e}; shift / err \
         <= {:.2e} for any E[f(1-f)] in [0, 1/4], {:.2e} smoothed",
        worst / 6.0,
        worst * smooth
    );
    (worst / 6.0, worst * smooth)
}

fn hybrid(continuum: C, scheme: Scheme, gradient: bool) -> DiffusionSystem {
    let mut s = diffusion_system(P::LatticeWalkers, continuum, scheme, 0..10);
    if gradient {
        s.left_density = 500.0;
        s.right_density = 1500.0;
    }
    s
}

#[test]
fn rounded_handshake_stochastic_explicit_gradient() {
    let mut sys = hybrid(C::Stochastic, Scheme::Explicit, true);
    // Mean handshake count 51.0 (f = 0 at the mean, the far end from E[f(1-f)] = 1/6).
    sys.left_density = 600.0;
    sys.right_density = 1400.0;
    sys.layout.handshake = Fill::Rounded;
    let name = "rounded handshake, explicit stochastic hybrid, gradient";
    let checks = equal_time(name, &sys, 401, 3_000_000);
    let (worst, smooth) = rounded_bound(&sys, &checks, &[10]);
    assert!(
        worst < 0.05 && smooth < 1e-3,
        "the 1/6 approximation is not below the errors: {worst}, {smooth}"
    );
}

#[test]
fn rounded_handshake_deterministic_crank_nicolson_middle_block() {
    // Two rounded handshakes, each fed by a deterministic continuum whose first cell still
    // fluctuates by ~5 particles (0.5 rho/dx): f is close to uniform.
    let mut sys = diffusion_system(
        P::LatticeWalkers,
        C::Deterministic,
        Scheme::CrankNicolson,
        6..14,
    );
    sys.layout.handshake = Fill::Rounded;
    let name = "rounded handshakes, CN deterministic, particles in cells 7..14";
    let checks = equal_time(name, &sys, 402, 3_000_000);
    let (worst, smooth) = rounded_bound(&sys, &checks, &[5, 14]);
    assert!(
        worst < 0.05 && smooth < 1e-3,
        "the 1/6 approximation is not below the errors: {worst}, {smooth}"
    );
}

#[test]
fn rounded_reservoirs_lattice_walkers() {
    // rho dx = 50.15 and 75.35: f = 0.15 and 0.35, the rounded reservoir is sub-Poisson
    // and the walkers next to it are too (exact theory: f(1-f) of a fixed mean).
    let mut sys = diffusion_system(P::LatticeWalkers, C::None, Scheme::Explicit, 0..20);
    sys.left_density = 1003.0;
    sys.right_density = 1507.0;
    sys.layout.reservoir = Fill::Rounded;
    // lambda = 0.25: the reservoir's injections Bin(floor(m + U), lambda) have variance
    // lambda (1 - lambda) m + lambda^2 f (1 - f), a fraction ~lambda below Poisson.
    sys.dt = 0.25 * sys.grid.dx().powi(2);
    let th = diffusion(&sys).unwrap();
    let dx = sys.grid.dx();
    // The theory sees the sub-Poisson reservoir: the end cells' variance is below mean/dx.
    eprintln!(
        "rounded reservoirs: theory var/(mean/dx) of cells 1 and 20: {:.4} {:.4}",
        th.cov[0] / (th.mean[0] / dx),
        th.cov[399] / (th.mean[19] / dx)
    );
    assert!(
        th.cov[0] < th.mean[0] / dx,
        "rounded reservoir not sub-Poisson"
    );
    let checks = equal_time(
        "rounded reservoirs, lattice walkers 1003 .. 1507",
        &sys,
        403,
        400_000,
    );
    // Power: the product-Poisson law the Poisson reservoir would give is rejected.
    let m = sys.grid.cells;
    let poisson: Vec<f64> = (0..m * m)
        .map(|k| {
            if k / m == k % m {
                th.mean[k / m] / dx
            } else {
                0.0
            }
        })
        .collect();
    let naive: Vec<Check> = checks
        .iter()
        .map(|c| {
            let mut c = c.clone();
            if let Some(ij) = c.label.strip_prefix("cov[") {
                let (i, j) = ij.trim_end_matches(']').split_once(',').unwrap();
                let (i, j): (usize, usize) = (i.parse().unwrap(), j.parse().unwrap());
                c.theory = poisson[(i - 1) * m + j - 1];
            }
            c
        })
        .collect();
    let (worst, thr) = report(
        "  same run against product-Poisson (must fail)",
        &naive,
        BATCHES as usize,
    );
    assert!(
        worst > thr,
        "product-Poisson not rejected: {worst} <= {thr}"
    );
}

#[test]
fn rounded_reservoir_stochastic_hybrid_crank_nicolson() {
    let mut sys = hybrid(C::Stochastic, Scheme::CrankNicolson, false);
    sys.left_density = 1007.0; // rho dx = 50.35
    sys.layout.reservoir = Fill::Rounded;
    sys.dt = 0.25 * sys.grid.dx().powi(2);
    let th = diffusion(&sys).unwrap();
    let dx = sys.grid.dx();
    eprintln!(
        "rounded reservoir hybrid: theory var/(mean/dx) of cell 1: {:.4}",
        th.cov[0] / (th.mean[0] / dx)
    );
    equal_time(
        "rounded reservoir, CN stochastic hybrid, lambda 0.25",
        &sys,
        404,
        400_000,
    );
}

#[test]
fn half_stochastic_pde_explicit_and_crank_nicolson() {
    for (scheme, seed) in [(Scheme::Explicit, 405), (Scheme::CrankNicolson, 406)] {
        let mut sys = diffusion_system(P::None, C::Stochastic, scheme, 0..0);
        sys.layout.noisy_faces = Some(11); // faces 0..=10 noisy, 11..=20 quiet
        sys.left_density = 500.0;
        sys.right_density = 1500.0;
        let th = diffusion(&sys).unwrap();
        // The quiet half keeps far less than the Poisson variance.
        assert!(th.cov_at(18, 18) < 0.3 * th.mean[18] / sys.grid.dx());
        equal_time(
            &format!("half-stochastic PDE (noisy_faces = 11), {scheme:?}, gradient"),
            &sys,
            seed,
            4_000_000,
        );
    }
}

const LAGS: [usize; 3] = [1, 10, 100];

/// Every entry of the lagged correlations at [`LAGS`] against `A^k C`.
fn lagged(name: &str, sys: &DiffusionSystem, seed: u64, steps: u64) {
    let th = ar_theory::moments(
        &ar_core::system::System::Diffusion(sys.clone()),
        &ar_theory::Request {
            lags: LAGS.to_vec(),
            spectrum: None,
        },
    )
    .expect("exact theory");
    let every = (4 / sys.layout.substeps as u64).max(1);
    let p = plan(ar_validation::seed(seed))
        .with_burn_in(20_000)
        .with_steps(steps)
        .with_sample_every(every)
        .with_batches(64)
        .with_lags(LAGS.to_vec());
    let l = run(sys, p).lagged.expect("lags asked for").0;
    let m = sys.grid.cells;
    let mut checks = Vec::new();
    for (li, lag) in th.lags.iter().enumerate() {
        assert_eq!(lag.k, LAGS[li]);
        for i in 0..m {
            for j in 0..m {
                let e = l.entry(li, i, j);
                checks.push(Check {
                    label: format!("lag {} [{},{}]", lag.k, i + 1, j + 1),
                    value: e.value,
                    err: e.err,
                    theory: lag.density[i * m + j],
                });
            }
        }
    }
    assert_agrees(name, &checks, l.stats(0).batches().len());
}

#[test]
fn crank_nicolson_hybrid_two_time() {
    let sys = hybrid(C::Stochastic, Scheme::CrankNicolson, true);
    lagged(
        "CN stochastic hybrid, gradient, lags 1/10/100",
        &sys,
        407,
        1_000_000,
    );
}

#[test]
fn reflux_hybrid_two_time() {
    let mut sys = hybrid(C::Stochastic, Scheme::CrankNicolson, false);
    sys.layout.coupling = Coupling::Reflux;
    sys.layout.substeps = 4;
    lagged(
        "reflux K = 4, CN stochastic hybrid, lags 1/10/100",
        &sys,
        408,
        300_000,
    );
}

#[test]
fn implicit_reflux_hybrid_two_time() {
    let mut sys = hybrid(C::Deterministic, Scheme::CrankNicolson, true);
    sys.layout.coupling = Coupling::ImplicitReflux;
    sys.layout.substeps = 4;
    lagged(
        "implicit-reflux K = 4, CN deterministic hybrid, gradient, lags 1/10/100",
        &sys,
        409,
        300_000,
    );
}
