//! The event-driven particle trains against the linear-noise theory (docs/models.md), pure
//! particle runs (`continuum = none`), `M = 10`, `tau = 1`, sampled once per `tau`.
//!
//! The linear-noise theory neglects `O(1/nbar)` corrections of the velocity statistics
//! (the momentum noise and `v = p/n` are nonlinear). With `nbar >= 200` these are a fraction
//! of a percent of `<dv dv>`, below the ~1 % batch-means errors reached here; passenger
//! statistics are exact (independent walkers with Poisson platforms: product Poisson).
//! The cross block `<dn_i dv_j>` (all `M^2` entries, from the theory's `(n, p)` covariance
//! by the delta method) is zero in the linear-noise theory of pure particles; its
//! `O(1/nbar)` corrections (third cumulants over `nbar^2`) are not
//! resolved at `nbar >= 200`: the measured block is consistent with zero, worst 2.1–3.2
//! sigma over 100 entries for seeds 1–3.
//!
//! Thresholds: 5 sigma with batch-means errors, Bonferroni over the entries (see
//! `common/mod.rs`). Seed from `TRAIN_SEED` (default 1); seeds 1..=4 were run once
//! before fixing the thresholds.

mod common;

use ar_theory::train::{linear_noise, uniform_velocity_covariance};
use common::*;

fn seed() -> u64 {
    std::env::var("TRAIN_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1)
}

const M: usize = 10;
const DT: f64 = 0.5;
const EVERY: u64 = 2; // one sample per tau
const BURN: u64 = 400; // 200 tau, eight times the slowest relaxation time (~25 tau)

#[test]
fn velocity_gradient_gives_the_tent() {
    let sys = system(M, (200.0, -1.0), (200.0, 1.0), DT);
    let t = linear_noise(&sys).unwrap();
    // The theory equals the closed form of docs/models.md at uniform density.
    let exact = uniform_velocity_covariance(M, 200.0, 2.0 / (M + 1) as f64);
    for i in 0..M {
        for j in 0..M {
            assert!((t.cov_v[(i, j)] - exact[(i, j)]).abs() < 1e-10 * exact[(5, 5)]);
        }
    }
    let m = measure(&sys, seed(), BURN, 300_000, EVERY);
    assert_eq!(m.empty, 0);
    print_row(&m, &t, 5, "velocity gradient");
    check_means(&m, &t, "velocity gradient");
    check_cov(&m, &t, false, "velocity gradient");
    check_cov(&m, &t, true, "velocity gradient");
    check_cross(&m, &t, "velocity gradient");
    // Against the closed form directly, and the long range: the far corner is resolved.
    let mut w = Worst::default();
    for i in 0..M {
        for j in i..M {
            w.add(
                format!("closed form ({i},{j})"),
                m.cov(M + i, M + j),
                exact[(i, j)],
            );
        }
    }
    w.check("velocity gradient vs closed form");
    let (c, e) = m.cov(M, 2 * M - 1);
    assert!(
        c > 10.0 * e,
        "the end-to-end correlation {c} +- {e} is not resolved"
    );
}

#[test]
fn equal_velocities_have_no_velocity_fluctuations() {
    let (v0, nl, nr) = (0.7, 100.0, 300.0);
    let sys = system(M, (nl, v0), (nr, v0), DT);
    let t = linear_noise(&sys).unwrap();
    let m = measure(&sys, seed(), BURN, 100_000, EVERY);
    assert_eq!(m.empty, 0);
    let trains = m.run.particles().unwrap();
    for &v in trains.velocities() {
        assert!((v - v0).abs() < 1e-12, "velocity {v}");
    }
    for i in 0..M {
        let (mv, _) = m.mean(M + i);
        assert!((mv - v0).abs() < 1e-12);
        for j in 0..M {
            assert!(
                m.cov(M + i, M + j).0.abs() < 1e-20,
                "velocity covariance ({i},{j})"
            );
            assert!(t.cov_v[(i, j)].abs() < 1e-12);
        }
    }
    // Passengers: means on the line, product-Poisson covariance, as the theory says.
    let mut w = Worst::default();
    for i in 0..M {
        w.add(format!("<n_{i}>"), m.mean(i), t.mean_n[i]);
    }
    w.check("equal velocities means");
    check_cov(&m, &t, false, "equal velocities");
}

#[test]
fn both_gradients_give_asymmetric_correlations() {
    let sys = system(M, (200.0, -1.0), (600.0, 1.0), DT);
    let t = linear_noise(&sys).unwrap();
    let m = measure(&sys, seed(), BURN, 150_000, EVERY);
    assert_eq!(m.empty, 0);
    print_row(&m, &t, 2, "both gradients");
    check_means(&m, &t, "both gradients");
    check_cov(&m, &t, false, "both gradients");
    check_cov(&m, &t, true, "both gradients");
    check_cross(&m, &t, "both gradients");
    // Asymmetry: the variance near the dilute (left) end exceeds its mirror image; the
    // measured difference agrees with the theory's and is resolved.
    let (a, b) = (M + 1, 2 * M - 2);
    let (ca, ea) = m.cov(a, a);
    let (cb, eb) = m.cov(b, b);
    let (d, e) = (ca - cb, (ea * ea + eb * eb).sqrt());
    let dt = t.cov_v[(1, 1)] - t.cov_v[(M - 2, M - 2)];
    println!(
        "asymmetry <dv_1^2> - <dv_{}^2>: measured {d:.4e} +- {e:.2e}, theory {dt:.4e}",
        M - 2
    );
    assert!(dt > 10.0 * e, "the theory's asymmetry should be resolved");
    assert!((d - dt).abs() < Z * e);
}
