//! A hybrid from its parts, run by `ar_driver` with a custom observer, stopped and resumed.

use ar_core::{seed::*, system::Scheme::Explicit, Fill::Poisson};
use ar_coupling::Hybrid;
use ar_driver::{Checkpoints, Driver, Finished, Observation, Observer, Outcome, Plan};
use ar_particles::{LatticeWalkers, WalkerParams};
use ar_spde::{Diffusion, DiffusionParams};
use std::sync::{atomic::AtomicBool, atomic::Ordering::Relaxed, Arc};

pub type Sim = Hybrid<LatticeWalkers, Diffusion>; // a `Simulation`: the driver runs it as it is
/// Replica `r` on 40 cells: lattice walkers on 1..20, a fluctuating explicit PDE on 21..40.
pub fn build(seed: u64, r: u64) -> Result<Sim, Box<dyn std::error::Error + Send + Sync>> {
    let (w, mut init) = (WalkerParams::default(), stream(seed, r, Component::Initial));
    let walkers = LatticeWalkers::new(w, &[1e3; 20], Poisson, &mut init)?;
    let p = DiffusionParams::stochastic(20, w.dx, 1.0, w.dt, Explicit); // lambda = 0.025
    let pde = Diffusion::new(p, &[1e3; 20])?;
    let h = Hybrid::builder(1e3, 1e3).particles(0..20, walkers);
    Ok(h.continuum_right(pde).build()?)
}

/// The density jump across the interface, `rho_21 - rho_20`, summed over the samples.
#[derive(Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Jump(pub f64);

impl Observer for Jump {
    fn record(&mut self, o: &Observation<'_>) {
        self.0 += o.values[20] - o.values[19];
    }
    fn merge(&mut self, later: &Self) {
        self.0 += later.0; // in replica order: the same bits for any thread count
    }
}

/// Two replicas saved in `dir`; with `stop`, interrupted a quarter of the way and resumed.
pub fn run(dir: &std::path::Path, stop: bool) -> Finished<Sim, Jump> {
    let plan = Plan::default().with_replicas(0..2);
    let plan = plan.with_steps(ar_examples::steps(100_000));
    let (flag, armed) = (Arc::new(AtomicBool::new(false)), AtomicBool::new(stop));
    let raise = |done: u64, total: u64| {
        flag.fetch_or(4 * done >= total && armed.swap(false, Relaxed), Relaxed);
    };
    let ck = Checkpoints::new(dir);
    let d = Driver::new(plan).expect("plan").with_checkpoints(ck);
    let d = d.with_interrupt(flag.clone()).with_progress(raise);
    let mut out = d.run_observed(build, |_| Jump::default()).expect("run");
    if let Outcome::Interrupted = out {
        flag.store(false, Relaxed); // the same driver resumes from the saved states
        out = d.run_observed(build, |_| Jump::default()).expect("resume");
    }
    out.into_finished().expect("finished")
}

pub fn main() {
    let dir = std::env::temp_dir().join(format!("ar-resume-{}", std::process::id()));
    let (f, _) = (run(&dir, true), std::fs::remove_dir_all(&dir));
    let jump = f.observer.0 / f.result.density.count() as f64;
    let var = f.result.density.cov(19, 19).value;
    println!("mean rho_21 - rho_20 = {jump:.1}; var rho_20 = {var:.0}");
}
