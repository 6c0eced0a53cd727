//! Shared helpers of the train-model validation tests (`train_*.rs`, each `mod common;`;
//! a folder module, so not a test target of its own): build a system, run it through the
//! run driver, and compare the statistics with a theory entry by entry.
//!
//! Thresholds: every comparison is `|measured - theory| <= Z * err` with `err` the
//! batch-means standard error (`BATCHES` batches, so `err` carries a t-distribution with
//! `BATCHES - 1` degrees of freedom). `Z = 5` with 50 batches gives `P(|t_49| > 5) ~ 8e-6`
//! per entry; a test compares at most ~250 entries, so a Bonferroni bound on its false
//! positive rate is ~2e-3.
#![allow(dead_code)]

use ar_core::stats::CovarianceStats;
use ar_core::system::{
    ContinuumKind, Coupling, Layout, ParticleKind, Platform, Scheme, TrainSystem,
};
use ar_core::Fill;
use ar_coupling::train::TrainRun;
use ar_coupling::Simulation;
use ar_driver::{Driver, Observation, Observer, Plan};
use ar_theory::train::TrainMoments;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// Standard errors allowed per entry.
pub const Z: f64 = 5.0;
/// Batches for batch-means errors.
pub const BATCHES: u64 = 50;

/// A train system with `m` trains, `tau = 1`, platform `(N, v)` on each side.
pub fn system(m: usize, left: (f64, f64), right: (f64, f64), dt: f64) -> TrainSystem {
    TrainSystem {
        trains: m,
        tau: 1.0,
        left: Platform {
            passengers: left.0,
            velocity: left.1,
        },
        right: Platform {
            passengers: right.0,
            velocity: right.1,
        },
        dt,
        layout: Layout {
            particle: ParticleKind::Trains,
            continuum: ContinuumKind::None,
            scheme: Scheme::Explicit,
            particle_cells: 0..m,
            noisy_faces: None,
            handshake: Fill::Poisson,
            reservoir: Fill::Poisson,
            coupling: Coupling::ParticlesFirst,
            substeps: 1,
        },
    }
}

/// Turn `sys` into a hybrid with particle trains `cells` and continuum `kind`.
pub fn hybrid(mut sys: TrainSystem, cells: Range<usize>, kind: ContinuumKind) -> TrainSystem {
    sys.layout.particle_cells = cells;
    sys.layout.continuum = kind;
    sys
}

/// Turn `sys` into a pure continuum of `kind` (noise on faces `0..noisy` if given).
pub fn continuum(mut sys: TrainSystem, kind: ContinuumKind, noisy: Option<usize>) -> TrainSystem {
    sys.layout.particle = ParticleKind::None;
    sys.layout.particle_cells = 0..0;
    sys.layout.continuum = kind;
    sys.layout.noisy_faces = noisy;
    sys
}

/// What a run measured.
pub struct Measured {
    /// Samples of `(n, v)`.
    pub stats: CovarianceStats,
    /// Trains.
    pub m: usize,
    /// Refused samples (an empty train).
    pub empty: u64,
    /// Continuum negative-passenger events.
    pub negative: u64,
    /// The finished run.
    pub run: TrainRun,
}

impl Measured {
    /// `<n_i>` (`i < m`) or `<v_{i-m}>`.
    pub fn mean(&self, k: usize) -> (f64, f64) {
        let e = self.stats.mean(k);
        (e.value, e.err)
    }
    /// Covariance of observables `k`, `l`.
    pub fn cov(&self, k: usize, l: usize) -> (f64, f64) {
        let e = self.stats.cov(k, l);
        (e.value, e.err)
    }
}

/// The joint statistics of all `2 M` observables `(n, v)` over the valid samples (a
/// sample with an empty train is left out whole).
#[derive(Serialize, Deserialize)]
struct Joint(CovarianceStats);

impl Observer for Joint {
    fn record(&mut self, o: &Observation<'_>) {
        if o.valid {
            self.0.push(o.values);
        }
    }
    fn finish(&mut self) {
        self.0.finish();
    }
    fn merge(&mut self, later: &Self) {
        self.0.merge(&later.0);
    }
}

/// Run `sys` (seed, replica 0) through the driver: `burn_in` steps, then `samples` samples
/// every `sample_every` steps.
pub fn measure(
    sys: &TrainSystem,
    seed: u64,
    burn_in: u64,
    samples: u64,
    sample_every: u64,
) -> Measured {
    let plan = Plan::default()
        .with_seed(seed)
        .with_threads(1)
        .with_burn_in(burn_in)
        .with_steps(samples * sample_every)
        .with_sample_every(sample_every)
        .with_batches(BATCHES)
        .with_velocities(true);
    let done = Driver::new(plan)
        .expect("valid plan")
        .run_observed(
            |seed, replica| TrainRun::new(sys, seed, replica),
            |s| Joint(CovarianceStats::new(s.observables, s.batch_len)),
        )
        .and_then(|o| o.into_finished())
        .expect("valid system");
    let run = done.sims.into_iter().next().expect("one replica");
    let stats = done.observer.0;
    let b = run.balance();
    assert!(
        b.discrepancy().abs() <= 1e-9 * (1.0 + b.current),
        "mass books: {b:?}"
    );
    let q = run.momentum_balance();
    assert!(
        q.discrepancy().abs() <= 1e-8 * (1.0 + q.boundary_in + q.boundary_out),
        "momentum books: {q:?}"
    );
    Measured {
        m: stats.dim() / 2,
        stats,
        empty: done.result.invalid_samples,
        negative: run.negative_events(),
        run,
    }
}

/// `ln Gamma(x)`, `x > 0` (Lanczos, g = 7, 9 terms; relative error ~1e-15).
fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + 7.5;
    for (k, &c) in C.iter().enumerate().skip(1) {
        a += c / (x + k as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Regularised incomplete beta `I_x(a, b)` (continued fraction, modified Lentz).
fn incomplete_beta(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    if x > (a + 1.0) / (a + b + 2.0) {
        return 1.0 - incomplete_beta(1.0 - x, b, a);
    }
    let front =
        (ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln()).exp() / a;
    let tiny = 1e-300;
    let (mut c, mut d) = (1.0, 1.0 - (a + b) * x / (a + 1.0));
    if d.abs() < tiny {
        d = tiny;
    }
    d = 1.0 / d;
    let mut f = d;
    for m in 1..500 {
        let m = m as f64;
        for num in [
            m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m)),
            -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0)),
        ] {
            d = 1.0 + num * d;
            if d.abs() < tiny {
                d = tiny;
            }
            c = 1.0 + num / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            f *= c * d;
        }
        if (c * d - 1.0).abs() < 1e-15 {
            break;
        }
    }
    front * f
}

/// Two-sided Student-t tail `P(|T_nu| > t) = I_{nu/(nu + t^2)}(nu/2, 1/2)`.
pub fn student_t_tail(t: f64, nu: f64) -> f64 {
    incomplete_beta(nu / (nu + t * t), 0.5 * nu, 0.5)
}

/// The Bonferroni threshold for `entries` comparisons at family-wise false-positive rate
/// `alpha`, each `(measured - theory)/err` a Student t with `nu` degrees of freedom (a
/// batch-means error from `nu + 1` batches): `t*` with `P(|T_nu| > t*) = alpha / entries`.
pub fn bonferroni_threshold(alpha: f64, entries: usize, nu: f64) -> f64 {
    let target = alpha / entries as f64;
    let (mut lo, mut hi) = (0.0, 1e3);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if student_t_tail(mid, nu) > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Worst `|measured - theory| / err` over a set of entries, with a printed table line.
#[derive(Debug, Default)]
pub struct Worst {
    /// Largest z-score.
    pub z: f64,
    /// Where.
    pub at: String,
    /// Entries compared.
    pub count: usize,
}

impl Worst {
    /// Record one comparison.
    pub fn add(&mut self, label: String, measured: (f64, f64), theory: f64) {
        let z = (measured.0 - theory).abs() / measured.1;
        assert!(
            measured.1.is_finite() && measured.1 > 0.0,
            "{label}: no error estimate"
        );
        self.count += 1;
        if z > self.z {
            self.z = z;
            self.at = format!(
                "{label}: measured {:.6e} +- {:.2e}, theory {:.6e}",
                measured.0, measured.1, theory
            );
        }
    }
    /// Assert the worst is within `Z`.
    pub fn check(&self, what: &str) {
        self.check_at(what, Z);
    }

    /// Assert the worst is within `z`.
    pub fn check_at(&self, what: &str, z: f64) {
        println!(
            "{what}: {} entries, worst {:.2} sigma (threshold {z:.2}) at {}",
            self.count, self.z, self.at
        );
        assert!(
            self.z <= z,
            "{what}: {:.2} sigma > {z:.2} at {}",
            self.z,
            self.at
        );
    }

    /// Record, without asserting, the comparisons [`check_means`] makes.
    pub fn means(&mut self, m: &Measured, t: &TrainMoments) {
        for i in 0..m.m {
            self.add(format!("<n_{i}>"), m.mean(i), t.mean_n[i]);
            self.add(format!("<v_{i}>"), m.mean(m.m + i), t.mean_v[i]);
        }
    }

    /// As [`means`](Self::means), with the second-order mean velocity `mean_v2`.
    pub fn means2(&mut self, m: &Measured, t: &TrainMoments) {
        for i in 0..m.m {
            self.add(format!("<n_{i}>"), m.mean(i), t.mean_n[i]);
            self.add(format!("<v_{i}>"), m.mean(m.m + i), t.mean_v2[i]);
        }
    }

    /// Record, without asserting, every entry of the cross block `<dn_i dv_j>` against
    /// [`cross_theory`].
    pub fn cross(&mut self, m: &Measured, t: &TrainMoments) {
        let c = cross_theory(t);
        for i in 0..m.m {
            for j in 0..m.m {
                self.add(format!("cov_nv({i},{j})"), m.cov(i, m.m + j), c[(i, j)]);
            }
        }
    }

    /// Record, without asserting, the comparisons [`check_cov`] makes.
    pub fn cov(&mut self, m: &Measured, t: &TrainMoments, velocity: bool) {
        let off = if velocity { m.m } else { 0 };
        let c = if velocity { &t.cov_v } else { &t.cov_n };
        let name = if velocity { "v" } else { "n" };
        for i in 0..m.m {
            for j in i..m.m {
                self.add(
                    format!("cov_{name}({i},{j})"),
                    m.cov(off + i, off + j),
                    c[(i, j)],
                );
            }
        }
    }
}

/// The theory's `<dn_i dv_j>` (`M x M`, row `i` passengers, column `j` velocities) from its
/// state covariance by the delta method, `dv_j = (dp_j - vbar_j dn_j) / nbar_j`:
/// `<dn_i dv_j> = (<dn_i dp_j> - vbar_j <dn_i dn_j>) / nbar_j`.
pub fn cross_theory(t: &TrainMoments) -> faer::Mat<f64> {
    let m = t.mean_n.len();
    let c = &t.cov_state;
    assert_eq!(c.nrows(), 2 * m, "state covariance of (n, p)");
    faer::Mat::from_fn(m, m, |i, j| {
        (c[(i, m + j)] - t.mean_v[j] * c[(i, j)]) / t.mean_n[j]
    })
}

/// Compare every entry of the cross block `<dn_i dv_j>` (`M^2` entries) with the theory.
pub fn check_cross(m: &Measured, t: &TrainMoments, what: &str) {
    let mut w = Worst::default();
    w.cross(m, t);
    w.check(&format!("{what} <dn dv>"));
}

/// Compare means of n and v with the theory.
pub fn check_means(m: &Measured, t: &TrainMoments, what: &str) {
    let mut w = Worst::default();
    for i in 0..m.m {
        w.add(format!("<n_{i}>"), m.mean(i), t.mean_n[i]);
        w.add(format!("<v_{i}>"), m.mean(m.m + i), t.mean_v[i]);
    }
    w.check(&format!("{what} means"));
}

/// Compare the upper triangle (diagonal included) of `<dn dn>` (`velocity = false`) or
/// `<dv dv>` with the theory.
pub fn check_cov(m: &Measured, t: &TrainMoments, velocity: bool, what: &str) {
    let mut w = Worst::default();
    let off = if velocity { m.m } else { 0 };
    let c = if velocity { &t.cov_v } else { &t.cov_n };
    for i in 0..m.m {
        for j in i..m.m {
            w.add(format!("cov({i},{j})"), m.cov(off + i, off + j), c[(i, j)]);
        }
    }
    w.check(&format!(
        "{what} {}",
        if velocity { "<dv dv>" } else { "<dn dn>" }
    ));
}

/// `sum_ij <dv_i dv_j>` measured: the correlation amplitude.
pub fn velocity_amplitude(m: &Measured) -> f64 {
    let mut s = 0.0;
    for i in 0..m.m {
        for j in 0..m.m {
            s += m.cov(m.m + i, m.m + j).0;
        }
    }
    s
}

/// `sum_ij C_ij` of a theory's velocity covariance.
pub fn theory_amplitude(t: &TrainMoments) -> f64 {
    let c = &t.cov_v;
    (0..c.nrows())
        .flat_map(|i| (0..c.ncols()).map(move |j| (i, j)))
        .map(|(i, j)| c[(i, j)])
        .sum()
}

/// Print row `j` of the measured and theoretical `<dv_i dv_j>`.
pub fn print_row(m: &Measured, t: &TrainMoments, j: usize, what: &str) {
    println!("{what}: row j = {j} of <dv_i dv_j> (i, measured, err, theory)");
    for i in 0..m.m {
        let (v, e) = m.cov(m.m + i, m.m + j);
        println!("  {i:3} {v:12.4e} {e:10.2e} {:12.4e}", t.cov_v[(i, j)]);
    }
}
