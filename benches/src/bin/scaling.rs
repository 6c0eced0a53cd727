//! Cost curves as systems grow; writes CSV to standard output (docs/performance.md,
//! "Scaling"; `scripts/scaling.sh` runs every sweep and draws `docs/scaling.svg`).
//!
//!     cargo run --release -p ar-benches --bin scaling -- cells    [M ...]
//!     cargo run --release -p ar-benches --bin scaling -- walkers  [N ...]
//!     cargo run --release -p ar-benches --bin scaling -- lyapunov [n ...]
//!     cargo run --release -p ar-benches --bin scaling -- estimate [M ...]
//!
//! `cells`: the hybrids of [`ar_benches::scaling_hybrid`] (lattice walkers at 50 per cell
//! in the left half, Gaussian walkers at 14 per cell in the left 22 %) on `M` cells: the
//! time of one step, and of one sample of the default observer of `arsim run` (observe the
//! `M` densities, push them into the `M x M` covariance statistic). `walkers`: the same at
//! `M = 100` with `N` walkers per cell. Both are timed in bursts of about 2 ms (shorter
//! than a scheduler slice on a shared machine; the samples in whole blocks of
//! `ar_core::stats::BLOCK`, so that every burst holds its share of the block products);
//! the fastest burst estimates an unloaded core, the median what a run sees at the load of
//! the moment. One thread.
//!
//! `lyapunov`: one discrete Lyapunov solve of size `n` on 1 and 2 threads
//! (`ar_theory::lyapunov::*_with`): the symmetric path on the explicit diffusion map
//! `A = I + lambda Lap` (tridiagonal, spectral radius `1 - O(lambda / n^2)`) and the
//! general path on the refluxing lattice / stochastic explicit hybrid (`substeps = 2`),
//! the cases of `benches/benches/theory.rs`; wall and CPU time of the process, and (general
//! path, one thread) the CPU time of faer's real eigendecomposition of the same `A` alone
//! (`Mat::eigen`: eigenvalues and right eigenvectors, as the solver asks).
//!
//! `estimate`: `ar_theory::theory_cost` (bytes, multiply-adds) of the system of
//! `configs/perf/theory-m2000.toml` at `M` cells (lattice walkers in the left half,
//! `rho = 1000`), to set beside the measured peak of `arsim theory`.

use ar_benches::{explicit_map, refluxing_hybrid_step, scaling_hybrid, ScalingKind};
use ar_core::stats::CovarianceStats;
use ar_coupling::{diffusion::DiffusionRun, Simulation, Streams};
use std::time::{Duration, Instant};

/// Bursts of about `BURST` each, for at most `BUDGET` or `MAX_BURSTS` bursts.
const BURST: Duration = Duration::from_millis(2);
const BUDGET: Duration = Duration::from_millis(1500);
const MAX_BURSTS: usize = 400;

/// The fastest and the median burst, in ns per call of `f`; a burst is a multiple of
/// `multiple` calls (the covariance statistic folds samples in blocks of
/// `ar_core::stats::BLOCK`: a burst must hold whole blocks).
fn bursts(multiple: usize, mut f: impl FnMut()) -> (f64, f64) {
    // Calls per burst: double until one burst lasts BURST (at least `multiple` calls).
    let mut calls = multiple;
    loop {
        let t = Instant::now();
        for _ in 0..calls {
            f();
        }
        if t.elapsed() >= BURST || calls >= 1 << 20 {
            break;
        }
        calls *= 2;
    }
    let start = Instant::now();
    let mut per = Vec::new();
    while per.len() < 5 || (start.elapsed() < BUDGET && per.len() < MAX_BURSTS) {
        let t = Instant::now();
        for _ in 0..calls {
            f();
        }
        per.push(t.elapsed().as_nanos() as f64 / calls as f64);
    }
    per.sort_by(f64::total_cmp);
    (per[0], per[per.len() / 2])
}

/// One CSV row of the hybrid sweeps.
fn hybrid_row(kind: ScalingKind, m: usize, per_cell: f64) {
    let sys = scaling_hybrid(m, kind, per_cell);
    let mut run = DiffusionRun::new(&sys, 1, 0).expect("a valid hybrid");
    let mut rngs = Streams::new(1, 0);
    // Past the start-up transient (about 0.2 s of stepping, at least 200 steps).
    let t = Instant::now();
    let mut n = 0;
    while n < 200 || (t.elapsed() < Duration::from_millis(200) && n < 20_000) {
        run.step(&mut rngs);
        n += 1;
    }
    let (step_min, step_med) = bursts(1, || run.step(&mut rngs));
    let obs_n = run.observables();
    let mut obs = vec![0.0; obs_n];
    // One open batch, as in a long run (a batch closes every `samples / 32` samples).
    let mut stats = CovarianceStats::new(obs_n, u64::MAX / 2);
    let (sample_min, sample_med) = bursts(ar_core::stats::BLOCK, || {
        run.observe(&mut obs);
        stats.push(&obs);
    });
    let walkers: f64 = obs.iter().take(sys.layout.particle_cells.end).sum::<f64>() * sys.grid.dx();
    println!(
        "{},{m},{per_cell},{},{},{step_min:.1},{step_med:.1},{sample_min:.1},{sample_med:.1}",
        kind.name(),
        sys.layout.particle_cells.end,
        walkers.round()
    );
}

/// User + system CPU seconds of this process so far.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the command name: utime and stime are the 14th and 15th of the line.
    let rest = stat.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| {
        f.get(i)
            .and_then(|s| s.parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    (ticks(11) + ticks(12)) / 100.0
}

/// CPU seconds of faer's real eigendecomposition with right eigenvectors alone (one thread,
/// as in the general path).
fn eigen_cpu(a: faer::MatRef<'_, f64>) -> f64 {
    let c = cpu_seconds();
    let _ = std::hint::black_box(a.eigen().expect("eigendecomposition"));
    cpu_seconds() - c
}

fn lyapunov_row(n: usize) {
    let (a, s) = explicit_map(n);
    let step = refluxing_hybrid_step(n);
    for threads in [1, 2] {
        for (path, a, s) in [
            ("symmetric", a.as_ref(), s.as_ref()),
            ("general", step.a.as_ref(), step.sigma.as_ref()),
        ] {
            // The general path beyond n = 2000 costs minutes (eigendecomposition ~25 n^3).
            if path == "general" && n > 2000 {
                continue;
            }
            let (t, c) = (Instant::now(), cpu_seconds());
            let sol = if path == "symmetric" {
                ar_theory::lyapunov::discrete_symmetric_with(a, s, threads)
            } else {
                ar_theory::lyapunov::discrete_general_with(a, s, threads)
            }
            .expect("a stable map");
            let (wall, cpu) = (t.elapsed().as_secs_f64(), cpu_seconds() - c);
            let eig = if threads == 1 && path == "general" {
                format!("{:.2}", eigen_cpu(a))
            } else {
                String::new()
            };
            println!(
                "{path},{n},{threads},{wall:.3},{cpu:.2},{},{:.2e},{eig}",
                sol.solver, sol.residual
            );
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (mode, sizes) = args
        .split_first()
        .map_or(("", &[][..]), |(m, s)| (m.as_str(), s));
    let sizes: Vec<usize> = sizes
        .iter()
        .map(|s| s.parse::<f64>().expect("a number") as usize)
        .collect();
    let pick = |default: &[usize]| {
        if sizes.is_empty() {
            default.to_vec()
        } else {
            sizes.clone()
        }
    };
    match mode {
        "cells" => {
            println!("kind,cells,per_cell,particle_cells,walkers,step_min_ns,step_median_ns,sample_min_ns,sample_median_ns");
            for m in pick(&[20, 50, 100, 200, 500, 1000, 2000, 5000, 10_000]) {
                hybrid_row(ScalingKind::Lattice, m, 50.0);
                hybrid_row(ScalingKind::Gaussian, m, 14.0);
            }
        }
        "walkers" => {
            println!("kind,cells,per_cell,particle_cells,walkers,step_min_ns,step_median_ns,sample_min_ns,sample_median_ns");
            for n in pick(&[1, 10, 100, 1000, 10_000]) {
                hybrid_row(ScalingKind::Lattice, 100, n as f64);
                hybrid_row(ScalingKind::Gaussian, 100, n as f64);
            }
        }
        "lyapunov" => {
            println!("path,n,threads,wall_s,cpu_s,solver,residual,eigen_cpu_s");
            for n in pick(&[500, 1000, 2000, 4000]) {
                lyapunov_row(n);
            }
        }
        "estimate" => {
            // The theory-m2000 system at M cells: bytes and multiply-adds of ar_theory::cost.
            for m in pick(&[2000]) {
                let sys = ar_core::system::System::Diffusion(scaling_hybrid(
                    m,
                    ScalingKind::Lattice,
                    1000.0 / m as f64,
                ));
                let c = ar_theory::theory_cost(&sys, 0);
                println!("{:.0},{:.3e}", c.bytes, c.flops);
            }
        }
        _ => {
            eprintln!("usage: scaling cells|walkers|lyapunov|estimate [SIZE ...]");
            std::process::exit(2);
        }
    }
}
