//! The exclusion process and its fluctuating PDE against exact theory (release mode).
//!
//! - the particle block (`ar_particles::exclusion`): TASEP current and profile against the
//!   matrix-product solution at four phase points; the open symmetric chain's cell
//!   covariance against its closed second-moment equation (Spohn's long-range
//!   correlations); the ring against the canonical (hypergeometric) law; ghost ends against
//!   the Bernoulli product they must keep; a short ASEP chain against its `2^L`-state
//!   generator; the shock's diffusion against Ferrari–Fontes' `D_s`;
//! - the symmetric stochastic exclusion PDE against its exact stationary covariance.
//!
//! Every threshold: family-wise false-positive rate `ALPHA = 1e-3` per test, Bonferroni
//! over its comparisons, Student-t with `batches - 1` degrees of freedom, batch-means
//! errors with batches of many relaxation times (stated per test). Seeds from
//! `ar_validation::seed` (`AR_VALIDATION_SEED_OFFSET` shifts them for a sweep).

use ar_core::seed::{stream, Component};
use ar_core::stats::CovarianceStats;
use ar_core::Edge;
use ar_particles::exclusion::{Exclusion, ExclusionBoundary, ExclusionParams, SiteEnd};
use ar_spde::exclusion::{ExclusionPde, ExclusionPdeParams};
use ar_theory::exclusion::*;
use ar_validation::*;

const BATCHES: u64 = 50;

fn open(cells: usize, s: usize, p: f64, q: f64, dt: f64) -> ExclusionParams {
    ExclusionParams {
        cells,
        sites_per_cell: s,
        right_rate: p,
        left_rate: q,
        dt,
        boundary: ExclusionBoundary::default(),
    }
}

/// Run a block between reservoirs `rl`, `rr`: `burn` steps, then `samples` steps, each
/// followed by one sample of `[cell occupations, chosen sites, current per bond]`.
fn sample_block(
    e: &mut Exclusion,
    rl: f64,
    rr: f64,
    seed: u64,
    burn: u64,
    samples: u64,
    sites: &[usize],
) -> CovarianceStats {
    let mut rng = stream(seed, 0, Component::Particles);
    for _ in 0..burn {
        e.step_counts(rl, rr, &mut rng);
    }
    let m = e.cells();
    let bonds = match e.params().boundary {
        ExclusionBoundary::Periodic => e.params().sites(),
        ExclusionBoundary::Open { .. } => e.params().sites() + 1,
    } as f64;
    let per = 1.0 / (bonds * e.dt());
    let dim = m + sites.len() + 1;
    let mut stats = CovarianceStats::new(dim, CovarianceStats::batch_len_for(samples, BATCHES));
    let mut x = vec![0.0; dim];
    let mut hops = e.net_hops();
    for _ in 0..samples {
        e.step_counts(rl, rr, &mut rng);
        for (i, xi) in x[..m].iter_mut().enumerate() {
            *xi = e.occupation(i);
        }
        for (k, &s) in sites.iter().enumerate() {
            x[m + k] = f64::from(e.sites()[s]);
        }
        let now = e.net_hops();
        x[dim - 1] = (now - hops) as f64 * per;
        hops = now;
        stats.push(&x);
    }
    stats.finish();
    stats
}

fn mean_check(stats: &CovarianceStats, i: usize, label: String, theory: f64) -> Check {
    let e = stats.mean(i);
    Check {
        label,
        value: e.value,
        err: e.err,
        theory,
    }
}

fn cov_check(stats: &CovarianceStats, i: usize, j: usize, theory: f64) -> Check {
    let e = stats.cov(i, j);
    Check {
        label: format!("cov[{i},{j}]"),
        value: e.value,
        err: e.err,
        theory,
    }
}

/// TASEP, `L = 200` sites (20 cells of 10), `p = 1`, `dt = 10`, one sample per step:
/// every cell's mean occupation, the first and last five sites, and the current per bond,
/// against the exact finite-`L` solution.
fn tasep_phase(alpha: f64, beta: f64, seed: u64, burn: u64, samples: u64) {
    let (cells, s) = (20, 10);
    let l = cells * s;
    let (rl, rr) = (alpha, 1.0 - beta);
    let th = tasep(l, alpha, beta).expect("theory");
    let mut rng = stream(ar_validation::seed(seed), 0, Component::Initial);
    let mut e = Exclusion::new(open(cells, s, 1.0, 0.0, 10.0), &[0.5; 20], &mut rng).unwrap();
    let sites: Vec<usize> = (0..5).chain(l - 5..l).collect();
    let stats = sample_block(
        &mut e,
        rl,
        rr,
        ar_validation::seed(seed),
        burn,
        samples,
        &sites,
    );
    let mut checks = Vec::new();
    for i in 0..cells {
        let want = th.profile[i * s..(i + 1) * s].iter().sum::<f64>() / s as f64;
        checks.push(mean_check(&stats, i, format!("cell {i}"), want));
    }
    for (k, &site) in sites.iter().enumerate() {
        checks.push(mean_check(
            &stats,
            cells + k,
            format!("site {site}"),
            th.profile[site],
        ));
    }
    let jc = mean_check(&stats, cells + sites.len(), "current".into(), th.current);
    eprintln!(
        "TASEP ({alpha}, {beta}), {:?}: J = {:.6} +- {:.6}, exact {:.6} (L = infinity: {})",
        TasepPhase::of(alpha, beta),
        jc.value,
        jc.err,
        th.current,
        TasepPhase::current(alpha, beta)
    );
    checks.push(jc);
    assert_agrees(
        &format!("TASEP alpha = {alpha}, beta = {beta}"),
        &checks,
        stats.batches().len(),
    );
}

// Relaxation times for L = 200: low/high density ~ L / (1 - 2 rho) ~ 330, maximal current
// ~ L^{3/2} ~ 2800, coexistence (the domain wall diffusing over the chain,
// D = 1.05) ~ L^2 / (pi^2 D) ~ 4000 time units. Batches: at least 25 of them.

#[test]
fn tasep_low_density() {
    tasep_phase(0.2, 0.6, 101, 1000, 100_000);
}

#[test]
fn tasep_high_density() {
    tasep_phase(0.6, 0.2, 102, 1000, 100_000);
}

#[test]
fn tasep_maximal_current() {
    tasep_phase(0.75, 0.75, 103, 3000, 400_000);
}

#[test]
fn tasep_coexistence_line() {
    tasep_phase(0.3, 0.3, 104, 5000, 600_000);
}

/// The open symmetric chain, 8 cells of 8 sites, `p = q = 1`, reservoirs 0.9 | 0.1: cell
/// means and every cell covariance against the closed second-moment equation (lumped),
/// which holds Spohn's long-range correlations. Slowest relaxation
/// `(L + 1)^2 / (pi^2 p) ~ 430` time units; 2e5 samples 20 apart: batches of ~190
/// relaxation times.
#[test]
fn ssep_open_chain_cell_covariance() {
    let (cells, s, rl, rr) = (8, 8, 0.9, 0.1);
    let m = ssep_moments(cells * s, 1.0, rl, rr).expect("theory");
    assert!(m.residual < 1e-10);
    let mean = lump_mean(&m.mean, s);
    let cov = lump_covariance(m.cov.as_ref(), s);
    let seed = ar_validation::seed(201);
    let mut rng = stream(seed, 0, Component::Initial);
    let mut e = Exclusion::new(open(cells, s, 1.0, 1.0, 20.0), &[0.5; 8], &mut rng).unwrap();
    let stats = sample_block(&mut e, rl, rr, seed, 500, 200_000, &[]);
    let mut checks = Vec::new();
    for i in 0..cells {
        // The occupation is n_i / S.
        checks.push(mean_check(
            &stats,
            i,
            format!("cell {i}"),
            mean[i] / s as f64,
        ));
        for j in i..cells {
            checks.push(cov_check(&stats, i, j, cov[(i, j)] / (s * s) as f64));
        }
    }
    // The current: Fick's p (r_L - r_R) / (L + 1) per bond.
    let j = (rl - rr) / (cells * s + 1) as f64;
    checks.push(mean_check(&stats, cells, "current".into(), j));
    assert_agrees("SSEP open chain", &checks, stats.batches().len());
    // The correlations are resolved: the neighbouring cells in the middle are negatively
    // correlated by far more than the error (a Bernoulli product would fail).
    let c = stats.cov(3, 4);
    let want = cov[(3, 4)] / (s * s) as f64;
    eprintln!(
        "cov(cell 3, cell 4) = {:.3e} +- {:.1e}, exact {want:.3e}",
        c.value, c.err
    );
    assert!(want < -5.0 * c.err);
}

/// An ASEP ring (`p = 1`, `q = 0.25`) of 8 cells of 8 sites holding 24 particles: every
/// cell's mean, variance and every covariance against the hypergeometric law of the uniform
/// measure. `dt = 10`, 2e5 samples: density fluctuations go round the ring in ~340 time
/// units.
#[test]
fn ring_is_canonical_bernoulli() {
    let (cells, s, n) = (8, 8, 24);
    let params = ExclusionParams {
        boundary: ExclusionBoundary::Periodic,
        ..open(cells, s, 1.0, 0.25, 10.0)
    };
    let sites: Vec<bool> = (0..cells * s).map(|k| k < n).collect();
    let mut e = Exclusion::from_sites(params, &sites).unwrap();
    let stats = sample_block(
        &mut e,
        0.0,
        0.0,
        ar_validation::seed(301),
        500,
        200_000,
        &[],
    );
    assert_eq!(e.total(), n as u64);
    let (mean, var, cov) = ring_cells(cells, s, n);
    let s2 = (s * s) as f64;
    let mut checks = Vec::new();
    for i in 0..cells {
        checks.push(mean_check(&stats, i, format!("cell {i}"), mean / s as f64));
        for j in i..cells {
            let want = if i == j { var } else { cov };
            checks.push(cov_check(&stats, i, j, want / s2));
        }
    }
    // The ring's current: (p - q) <tau_i (1 - tau_{i+1})> = (p - q) N (L - N) / (L (L - 1)).
    let l = (cells * s) as f64;
    let nn = n as f64;
    let j = 0.75 * nn * (l - nn) / (l * (l - 1.0));
    checks.push(mean_check(&stats, cells, "current".into(), j));
    assert_agrees("ASEP ring", &checks, stats.batches().len());
    let c = stats.cov(0, 4);
    assert!(
        cov / s2 < -5.0 * c.err,
        "the canonical anticorrelation is resolved"
    );
}

/// Ghost ends (the hybrid handshake) at both ends, filled at the occupation `u` of a
/// Bernoulli product: the block keeps that product (mean `S u`, variance `S u (1 - u)`, no
/// correlations) and carries the current `(p - q) u (1 - u)`. 8 cells of 8 sites, `p = 1`,
/// `q = 0.3`, `dt = 5`, 2e5 samples.
#[test]
fn ghost_ends_keep_the_bernoulli_product() {
    let (cells, s, u) = (8, 8, 0.35);
    let params = ExclusionParams {
        boundary: ExclusionBoundary::Open {
            left: SiteEnd::Ghost,
            right: SiteEnd::Ghost,
        },
        ..open(cells, s, 1.0, 0.3, 5.0)
    };
    let seed = ar_validation::seed(401);
    let mut rng = stream(seed, 0, Component::Initial);
    let mut e = Exclusion::new(params, &[u; 8], &mut rng).unwrap();
    let stats = sample_block(&mut e, u, u, seed, 200, 200_000, &[]);
    let mut checks = Vec::new();
    let sf = s as f64;
    for i in 0..cells {
        checks.push(mean_check(&stats, i, format!("cell {i}"), u));
        for j in i..cells {
            let want = if i == j { u * (1.0 - u) / sf } else { 0.0 };
            checks.push(cov_check(&stats, i, j, want));
        }
    }
    checks.push(mean_check(
        &stats,
        cells,
        "current".into(),
        0.7 * u * (1.0 - u),
    ));
    assert_agrees("ghost ends", &checks, stats.batches().len());
}

/// A short ASEP chain (`L = 6` sites, one per cell, `p = 1`, `q = 0.4`, reservoirs
/// 0.7 | 0.2) against the stationary law of its 64-state generator: site means, every site
/// covariance, the current. `dt = 2`, 4e5 samples.
#[test]
fn short_asep_chain_matches_its_generator() {
    let (l, p, q, rl, rr) = (6, 1.0, 0.4, 0.7, 0.2);
    let exact = small_chain(l, ChainRates::reservoirs(p, q, rl, rr)).expect("theory");
    let seed = ar_validation::seed(501);
    let mut rng = stream(seed, 0, Component::Initial);
    let mut e = Exclusion::new(open(l, 1, p, q, 2.0), &[0.5; 6], &mut rng).unwrap();
    let stats = sample_block(&mut e, rl, rr, seed, 100, 400_000, &[]);
    let mut checks = Vec::new();
    for i in 0..l {
        checks.push(mean_check(&stats, i, format!("site {i}"), exact.profile[i]));
        for j in i..l {
            checks.push(cov_check(&stats, i, j, exact.cov[(i, j)]));
        }
    }
    checks.push(mean_check(&stats, l, "current".into(), exact.current[0]));
    assert_agrees("short ASEP chain", &checks, stats.batches().len());
}

/// The shock: `p = 1`, `q = 1/16`, Bernoulli 0.2 on the left half and 0.8 on the right half
/// of `L = 200` sites between reservoirs of the same occupations, where the shock is a
/// random walk of diffusion `D_s = 0.5` at all times (Belitsky, Schütz). Its position from the
/// mass, `X(t) = (r_R L - M(t)) / (r_R - r_L)`: since both Bernoulli variances are 0.16,
/// `Var M(t) = 0.16 L + (r_R - r_L)^2 Var X_shock(t)` exactly, so
/// `[Var M(t) - Var M(0)] / ((r_R - r_L)^2 t) = D_s`. 2e4 independent replicas to
/// `t = 800` (the shock's spread sqrt(D_s t) = 20 sites, 5 sigma from either end); the
/// error from 50 batches of 400 replicas.
#[test]
fn shock_diffuses_at_d_s() {
    let (cells, s, p, q, rl, rr) = (20, 10, 1.0, 1.0 / 16.0, 0.2, 0.8);
    let d_s = shock_diffusion(p, q, rl, rr);
    assert!((d_s - 0.5).abs() < 1e-15);
    let times = [200.0, 400.0, 800.0];
    let (replicas, batches) = (20_000u64, 50u64);
    let per_batch = replicas / batches;
    let initial: Vec<f64> = (0..cells)
        .map(|i| if i < cells / 2 { rl } else { rr })
        .collect();
    let seed = ar_validation::seed(601);
    let dr2 = (rr - rl) * (rr - rl);
    // Per batch: the D_s estimate at each time, and the increment-based one at the last.
    let mut est = vec![Vec::new(); times.len() + 1];
    for b in 0..batches {
        let mut m = vec![Vec::with_capacity(per_batch as usize); times.len() + 1];
        for k in 0..per_batch {
            let replica = b * per_batch + k;
            let mut rng = stream(seed, replica, Component::Particles);
            let mut e = Exclusion::new(open(cells, s, p, q, 200.0), &initial, &mut rng).unwrap();
            m[0].push(e.total() as f64);
            let mut t = 0.0;
            for (j, &tj) in times.iter().enumerate() {
                while t < tj {
                    e.step_counts(rl, rr, &mut rng);
                    t += e.dt();
                }
                m[j + 1].push(e.total() as f64);
            }
        }
        let var = |x: &[f64]| {
            let n = x.len() as f64;
            let mean = x.iter().sum::<f64>() / n;
            x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)
        };
        let v0 = var(&m[0]);
        for (j, &tj) in times.iter().enumerate() {
            est[j].push((var(&m[j + 1]) - v0) / (dr2 * tj));
        }
        let inc: Vec<f64> = m[times.len()]
            .iter()
            .zip(&m[0])
            .map(|(a, b)| a - b)
            .collect();
        est[times.len()].push(var(&inc) / (dr2 * times[times.len() - 1]));
    }
    let summary = |x: &[f64]| {
        let n = x.len() as f64;
        let mean = x.iter().sum::<f64>() / n;
        let sd = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        (mean, sd / n.sqrt())
    };
    let mut checks = Vec::new();
    for (j, &tj) in times.iter().enumerate() {
        let (value, err) = summary(&est[j]);
        eprintln!("D_s from Var M at t = {tj}: {value:.4} +- {err:.4} (exact {d_s})");
        checks.push(Check {
            label: format!("D_s(t = {tj})"),
            value,
            err,
            theory: d_s,
        });
    }
    let (inc, inc_err) = summary(&est[times.len()]);
    eprintln!(
        "for comparison, Var[M(t) - M(0)] / ((r_R - r_L)^2 t) at t = 800: {inc:.4} +- {inc_err:.4}"
    );
    assert_agrees("shock diffusion", &checks, batches as usize);
}

/// The symmetric stochastic exclusion PDE (`p = q = 1`, 16 cells of `S = 32`,
/// `lambda = D dt / dx^2 = 0.1`) against its exact stationary moments: in a gradient
/// (reservoirs 0.75 | 0.25, where the PDE has long-range correlations of its own) and at
/// equilibrium (0.3 | 0.3, variance `S u (1 - u)` times the step's factor). Slowest
/// relaxation `1 / (4 lambda sin^2(pi / 34)) ~ 290` steps; 2e6 steps sampled every 2. The
/// theory is exact away from the clamp of the mobility: a cell beyond `[0, 1]` is a
/// 3.5-sigma excursion next to the 0.75 reservoir, and such events are counted (below
/// `1e-4` of the cell updates) and printed.
#[test]
fn symmetric_pde_matches_its_exact_theory() {
    let (n, s, lambda) = (16, 32, 0.1);
    let dt = lambda * (s * s) as f64;
    for (rl, rr, base) in [(0.75, 0.25, 701), (0.3, 0.3, 702)] {
        let sys = SymmetricPde {
            cells: n,
            sites_per_cell: s,
            rate: 1.0,
            dt,
            left: rl,
            right: rr,
        };
        let th = symmetric_pde(&sys).expect("theory");
        assert!(th.residual < 1e-10);
        let params = ExclusionPdeParams::stochastic(n, s, 1.0, 1.0, dt);
        let mut pde = ExclusionPde::new(params, &th.mean).unwrap();
        let mut rng = stream(ar_validation::seed(base), 0, Component::Continuum);
        let (burn, steps, every) = (5_000u64, 2_000_000u64, 2u64);
        for _ in 0..burn {
            pde.step(Edge::Density(rl), Edge::Density(rr), &mut rng);
        }
        let mut stats =
            CovarianceStats::new(n, CovarianceStats::batch_len_for(steps / every, BATCHES));
        for k in 1..=steps {
            pde.step(Edge::Density(rl), Edge::Density(rr), &mut rng);
            if k % every == 0 {
                stats.push(pde.densities());
            }
        }
        stats.finish();
        let events = pde.negative_events() + pde.overfull_events();
        let fraction = events as f64 / ((burn + steps) * n as u64) as f64;
        eprintln!("{rl} | {rr}: {events} cells outside [0, 1] ({fraction:.1e} of the updates)");
        assert!(fraction < 1e-4);
        let mut checks = Vec::new();
        for i in 0..n {
            checks.push(mean_check(&stats, i, format!("u[{i}]"), th.mean[i]));
            for j in i..n {
                checks.push(cov_check(&stats, i, j, th.cov_at(i, j)));
            }
        }
        let name = format!("symmetric PDE {rl} | {rr}");
        assert_agrees(&name, &checks, stats.batches().len());
        // The theory's variance per cell in counts, against S u (1 - u).
        let mid = n / 2;
        let u = th.mean[mid];
        eprintln!(
            "{name}: Var(n_{mid}) = {:.4} (measured {:.4} +- {:.4}), S u (1 - u) = {:.4}",
            th.cov_at(mid, mid) * (s * s) as f64,
            stats.cov(mid, mid).value * (s * s) as f64,
            stats.cov(mid, mid).err * (s * s) as f64,
            s as f64 * u * (1.0 - u)
        );
    }
}
