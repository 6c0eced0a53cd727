//! Minimum-of-bursts timings of the small hybrid (`configs/perf/small-hybrid.toml`), for a
//! shared machine: each kernel runs in many short bursts (about a millisecond each, shorter
//! than a scheduler time slice) and the fastest burst is reported, per step or per sample,
//! which estimates the cost on an idle core. Prints one line per kernel; run with
//! `cargo bench -p ar-benches --bench small_min`. The mean-based criterion benches of the
//! same kernels are in `small.rs`.

use ar_benches::small_hybrid as system;
use ar_core::stats::CovarianceStats;
use ar_core::ParticleMethod;
use ar_coupling::{diffusion::DiffusionRun, Simulation, Streams};
use std::hint::black_box;
use std::time::Instant;

const BURSTS: usize = 3000;
const BURST: usize = 400;

/// The fastest of `BURSTS` bursts of `BURST` calls of `f`, in ns per call, and the median.
fn min_of_bursts(mut f: impl FnMut()) -> (f64, f64) {
    let mut t = Vec::with_capacity(BURSTS);
    for _ in 0..BURSTS {
        let s = Instant::now();
        for _ in 0..BURST {
            f();
        }
        t.push(s.elapsed().as_nanos() as f64 / BURST as f64);
    }
    t.sort_by(f64::total_cmp);
    (t[0], t[BURSTS / 2])
}

fn report(name: &str, (min, median): (f64, f64)) {
    println!("{name:<48} min {min:8.1} ns   median {median:8.1} ns");
}

fn main() {
    let sys = system();
    let mut run = DiffusionRun::new(&sys, 1, 0).unwrap();
    let mut rngs = Streams::new(1, 0);
    for _ in 0..20_000 {
        run.step(&mut rngs);
    }
    report(
        "hybrid step (no sample)",
        min_of_bursts(|| run.step(&mut rngs)),
    );

    // The default observer of `arsim run`: the density covariance, every step a sample.
    let m = run.observables();
    let mut obs = vec![0.0; m];
    let mut stats = CovarianceStats::new(m, 62_500);
    report(
        "observe + covariance push, M = 100 (per sample)",
        min_of_bursts(|| {
            run.observe(&mut obs);
            stats.push(&obs);
        }),
    );
    report(
        "hybrid step + observe + push (one sample a step)",
        min_of_bursts(|| {
            run.step(&mut rngs);
            run.observe(&mut obs);
            stats.push(&obs);
        }),
    );

    let (mut w, rho, mut rng) = ar_benches::small_walkers();
    let n = w.total();
    let (min, med) = min_of_bursts(|| {
        black_box(w.step(rho, rho, &mut rng));
    });
    report(&format!("walker step, {n} walkers (per step)"), (min, med));
    report(
        &format!("walker step, {n} walkers (per walker)"),
        (min / n as f64, med / n as f64),
    );
}
