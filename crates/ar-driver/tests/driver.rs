//! The driver's contract: the same bits for any thread count; an interrupted and resumed
//! run (built-in statistics and a user observer alike) equal to an uninterrupted one; a
//! stop before the next step; checkpoints of another plan refused; observables that do not
//! fit the plan refused; a progress count that rises to the total.

use ar_core::system::{
    ContinuumKind, Coupling, DiffusionSystem, Layout, ParticleKind, Platform, Scheme, TrainSystem,
};
use ar_core::{Fill, Grid};
use ar_coupling::diffusion::DiffusionRun;
use ar_coupling::train::TrainRun;
use ar_coupling::{MassBalance, Simulation, Streams};
use ar_driver::{
    Checkpoints, Driver, DriverError, Finished, Observation, Observer, Outcome, Plan, Setup,
    SpectrumLayout,
};
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

fn layout(particle: ParticleKind, cells: std::ops::Range<usize>) -> Layout {
    Layout {
        particle,
        continuum: ContinuumKind::Stochastic,
        scheme: Scheme::Explicit,
        particle_cells: cells,
        noisy_faces: None,
        handshake: Fill::Poisson,
        reservoir: Fill::Poisson,
        coupling: Coupling::ParticlesFirst,
        substeps: 1,
    }
}

/// 8 cells, lattice walkers in 0..4, a fluctuating explicit PDE in 4..8, a gradient.
fn diffusion() -> DiffusionSystem {
    let grid = Grid::new(8, 1.0).unwrap();
    DiffusionSystem {
        grid,
        diffusion: 1.0,
        left_density: 400.0,
        right_density: 800.0,
        dt: 0.05 * grid.dx() * grid.dx(),
        layout: layout(ParticleKind::LatticeWalkers, 0..4),
        boundaries: Default::default(),
        initial_density: None,
        reactions: Default::default(),
    }
}

/// 6 trains, particle trains 0..3.
fn trains() -> TrainSystem {
    let platform = |passengers, velocity| Platform {
        passengers,
        velocity,
    };
    TrainSystem {
        trains: 6,
        tau: 1.0,
        left: platform(50.0, -1.0),
        right: platform(80.0, 1.0),
        dt: 0.05,
        layout: layout(ParticleKind::Trains, 0..3),
    }
}

/// A simulation that raises an interrupt flag after its `at`-th step (a stand-in for a
/// signal arriving mid-run, at a step the test chooses).
#[derive(Debug, Serialize, Deserialize)]
struct Raising<S> {
    inner: S,
    steps: u64,
    #[serde(skip)]
    raise: Option<(u64, Arc<AtomicBool>)>,
}

impl<S: Simulation> Simulation for Raising<S> {
    fn observables(&self) -> usize {
        self.inner.observables()
    }
    fn step(&mut self, rngs: &mut Streams) {
        self.inner.step(rngs);
        self.steps += 1;
        if let Some((at, flag)) = &self.raise {
            if self.steps == *at {
                flag.store(true, Ordering::Relaxed);
            }
        }
    }
    fn observe(&self, out: &mut [f64]) -> bool {
        self.inner.observe(out)
    }
    fn balance(&self) -> MassBalance {
        self.inner.balance()
    }
    fn negative_events(&self) -> u64 {
        self.inner.negative_events()
    }
}

/// A user observer: the sum of every measured step's first observable, the samples seen
/// and the replicas merged, in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Trace {
    replicas: Vec<u64>,
    sum: f64,
    steps: u64,
    samples: u64,
    last_step: u64,
}

impl Trace {
    fn new(s: &Setup) -> Self {
        Self {
            replicas: vec![s.replica],
            sum: 0.0,
            steps: 0,
            samples: 0,
            last_step: 0,
        }
    }
}

impl Observer for Trace {
    fn every_step(&self) -> bool {
        true
    }
    fn record(&mut self, o: &Observation<'_>) {
        assert_eq!(o.step, self.last_step + 1, "every measured step, in order");
        self.last_step = o.step;
        self.sum += o.values[0];
        self.steps += 1;
        self.samples += u64::from(o.sample);
    }
    fn merge(&mut self, later: &Self) {
        self.replicas.extend(&later.replicas);
        self.sum += later.sum;
        self.steps += later.steps;
        self.samples += later.samples;
    }
}

/// The plan of most tests: 3 replicas, lags, a spectrum.
fn plan() -> Plan {
    Plan::default()
        .with_seed(5)
        .with_replicas(0..3)
        .with_steps(3000)
        .with_burn_in(100)
        .with_sample_every(2)
        .with_lags(vec![1, 7])
        .with_spectrum(Some(SpectrumLayout {
            modes: vec![1, 3],
            frequencies: vec![1, 4],
            segment: 256,
        }))
}

/// Everything of a result except the wall time, as JSON (floats exactly).
fn bits<S, O: Serialize>(f: &Finished<S, O>) -> String {
    let mut r = f.result.clone();
    r.wall_seconds = 0.0;
    serde_json::to_string(&(r, &f.observer)).unwrap()
}

type Sim = Raising<DiffusionRun>;

fn build(raise: Option<(u64, Arc<AtomicBool>)>) -> impl Fn(u64, u64) -> Result<Sim, String> + Sync {
    let sys = diffusion();
    move |seed, replica| {
        Ok(Raising {
            inner: DiffusionRun::new(&sys, seed, replica).map_err(|e| e.to_string())?,
            steps: 0,
            // Replica 1 raises the flag; the others stop where they happen to be.
            raise: raise.clone().filter(|_| replica == 1),
        })
    }
}

fn finished(d: &Driver<'_>) -> Finished<Sim, Trace> {
    d.run_observed(build(None), Trace::new)
        .unwrap()
        .into_finished()
        .unwrap()
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let one = finished(&Driver::new(plan().with_threads(1)).unwrap());
    let two = finished(&Driver::new(plan().with_threads(2)).unwrap());
    assert_eq!(bits(&one), bits(&two));
    assert_eq!(
        one.observer.replicas,
        vec![0, 1, 2],
        "merged in replica order"
    );
    assert_eq!(one.observer.steps, 3 * 3000);
    assert_eq!(one.observer.samples, 3 * 1500);
    assert_eq!(one.result.density.count(), 3 * 1500);
    assert_eq!(one.result.balances.len(), 3);
    assert!(one.result.spectrum.is_some() && one.result.lagged.is_some());
    assert!(one.result.velocity.is_none());
    assert_eq!(one.sims.len(), 3);
    assert_eq!(one.sims[2].steps, 3100);
}

#[test]
fn an_interrupted_run_resumes_to_the_same_bits() {
    let whole = finished(&Driver::new(plan().with_threads(2)).unwrap());
    let tmp = tempfile::tempdir().unwrap();
    let flag = Arc::new(AtomicBool::new(false));
    // Replica 1 raises the flag after step 1234; it stops before step 1235.
    let d = Driver::new(plan().with_threads(2))
        .unwrap()
        .with_checkpoints(Checkpoints::new(tmp.path()))
        .with_interrupt(flag.clone());
    let out = d
        .run_observed(build(Some((1234, flag.clone()))), Trace::new)
        .unwrap();
    assert!(matches!(out, Outcome::Interrupted));
    let saved: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("replica-1.json")).unwrap())
            .unwrap();
    assert_eq!(saved["state"]["step"], 1234, "checked before every step");
    // Resume with the flag down: bit for bit the uninterrupted run.
    flag.store(false, Ordering::Relaxed);
    let resumed = d
        .run_observed(build(None), Trace::new)
        .unwrap()
        .into_finished()
        .unwrap();
    assert_eq!(bits(&resumed), bits(&whole));
    assert_eq!(resumed.resumed_from[1], 1234);
    assert_eq!(whole.resumed_from, [0, 0, 0]);
    // Finished replicas were kept: a third run reads them and steps nothing.
    let again = d.run_observed(build(None), Trace::new).unwrap();
    let again = again.into_finished().unwrap();
    assert_eq!(bits(&again), bits(&whole));
    assert_eq!(again.resumed_from, [3100, 3100, 3100]);
}

#[test]
fn a_periodic_save_is_not_repeated_and_resumes_to_the_same_bits() {
    let whole = finished(&Driver::new(plan().with_threads(1)).unwrap());
    let tmp = tempfile::tempdir().unwrap();
    let flag = Arc::new(AtomicBool::new(false));
    let ck = Checkpoints::new(tmp.path()).every_steps(500);
    let d = Driver::new(plan().with_threads(1))
        .unwrap()
        .with_checkpoints(ck.clone())
        .with_interrupt(flag.clone());
    // The flag goes up in step 1000, which also saves: the stop finds nothing new to save,
    // so the file is the periodic save (what a killed run would leave).
    let out = d
        .run_observed(build(Some((1000, flag.clone()))), Trace::new)
        .unwrap();
    assert!(matches!(out, Outcome::Interrupted));
    let saved: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(ck.path(1)).unwrap()).unwrap();
    assert_eq!(saved["state"]["step"], 1000);
    flag.store(false, Ordering::Relaxed);
    let resumed = d
        .run_observed(build(None), Trace::new)
        .unwrap()
        .into_finished()
        .unwrap();
    assert_eq!(bits(&resumed), bits(&whole));
}

#[test]
fn a_checkpoint_of_another_plan_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let flag = Arc::new(AtomicBool::new(false));
    let d = Driver::new(plan().with_threads(1))
        .unwrap()
        .with_checkpoints(Checkpoints::new(tmp.path()))
        .with_interrupt(flag.clone());
    let _ = d
        .run_observed(build(Some((50, flag.clone()))), Trace::new)
        .unwrap();
    flag.store(false, Ordering::Relaxed);
    let other = Driver::new(plan().with_threads(1).with_sample_every(3))
        .unwrap()
        .with_checkpoints(Checkpoints::new(tmp.path()));
    let e = other.run_observed(build(None), Trace::new).unwrap_err();
    assert!(matches!(e, DriverError::PlanMismatch { .. }), "{e}");
    assert!(e.to_string().contains("replica-"), "{e}");
    // The same plan under another run identifier (another config) is refused too.
    let relabelled = Driver::new(plan().with_threads(1))
        .unwrap()
        .with_checkpoints(Checkpoints::new(tmp.path()).with_run("other"));
    let e = relabelled
        .run_observed(build(None), Trace::new)
        .unwrap_err();
    assert!(matches!(e, DriverError::RunMismatch { .. }), "{e}");
    assert!(e.to_string().contains("\"other\""), "{e}");
    // A damaged file is named as such.
    std::fs::write(tmp.path().join("replica-0.json"), "{").unwrap();
    let e = d.run_observed(build(None), Trace::new).unwrap_err();
    assert!(e.to_string().contains("is damaged"), "{e}");
}

#[test]
fn velocities_get_statistics_of_their_own() {
    let sys = trains();
    let p = Plan::default()
        .with_seed(3)
        .with_replicas(0..2)
        .with_steps(2000)
        .with_sample_every(5)
        .with_lags(vec![2]);
    let build = |seed, r| TrainRun::new(&sys, seed, r);
    let f = Driver::new(p.clone().with_velocities(true))
        .unwrap()
        .run(build)
        .unwrap()
        .into_finished()
        .unwrap();
    let v = f.result.velocity.as_ref().unwrap();
    assert_eq!(f.result.density.dim(), 6);
    assert_eq!(v.dim(), 6);
    assert_eq!(v.count() + f.result.invalid_samples, 2 * 400);
    let (ld, lv) = f.result.lagged.as_ref().unwrap();
    assert_eq!(ld.lags(), &[2]);
    assert!(lv.is_some());
    // Without velocities, all 12 observables are cell values.
    let all = Driver::new(p).unwrap().run(build).unwrap();
    let all = all.into_finished().unwrap();
    assert_eq!(all.result.density.dim(), 12);
}

#[test]
fn observables_that_do_not_fit_the_plan_are_refused() {
    let sys = diffusion();
    let odd = Grid::new(7, 1.0).unwrap();
    let sys7 = DiffusionSystem {
        grid: odd,
        dt: 0.05 * odd.dx() * odd.dx(),
        layout: layout(ParticleKind::LatticeWalkers, 0..3),
        ..sys.clone()
    };
    let p = Plan::default().with_steps(100).with_velocities(true);
    let e = Driver::new(p)
        .unwrap()
        .run(|seed, r| DiffusionRun::new(&sys7, seed, r))
        .unwrap_err();
    assert!(e.to_string().contains("7 observables"), "{e}");
    let p = Plan::default()
        .with_steps(100)
        .with_spectrum(Some(SpectrumLayout {
            modes: vec![9],
            frequencies: vec![1],
            segment: 8,
        }));
    let e = Driver::new(p)
        .unwrap()
        .run(|seed, r| DiffusionRun::new(&sys, seed, r))
        .unwrap_err();
    assert!(e.to_string().contains("mode 9 must be within 1..=8"), "{e}");
    // A builder's error names the replica.
    let p = Plan::default().with_steps(100).with_replicas(4..6);
    let e = Driver::new(p)
        .unwrap()
        .run(|_, r| -> Result<DiffusionRun, String> { Err(format!("no replica {r}")) })
        .unwrap_err();
    assert_eq!(e.to_string(), "building replica 4: no replica 4");
}

#[test]
fn progress_rises_to_the_total() {
    let seen = Mutex::new(Vec::new());
    let d = Driver::new(plan())
        .unwrap()
        .with_progress(|done, total| seen.lock().unwrap().push((done, total)));
    let _ = finished(&d);
    drop(d);
    let seen = seen.into_inner().unwrap();
    assert!(!seen.is_empty());
    assert!(seen.windows(2).all(|w| w[0].0 <= w[1].0), "rising");
    assert_eq!(*seen.last().unwrap(), (3 * 3100, 3 * 3100));
}

/// The array files of a replica's state, sorted.
fn array_files(dir: &std::path::Path, replica: u64) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(&format!("replica-{replica}.")) && n.ends_with(".npy"))
        .collect();
    v.sort();
    v
}

/// The array files a replica's head lists, sorted.
fn listed(dir: &std::path::Path, replica: u64) -> Vec<String> {
    let head: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join(format!("replica-{replica}.json"))).unwrap(),
    )
    .unwrap();
    let mut v: Vec<String> = head["arrays"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a["file"].as_str().unwrap().to_owned())
        .collect();
    v.sort();
    v
}

/// A state's large arrays are `.npy` files beside its head, named by the step they were
/// saved at; a save removes those of the save before, and a missing, edited or truncated
/// array is refused by name. Restored, the run resumes to the bits of an uninterrupted one.
#[test]
fn state_arrays_are_files_that_are_checked_and_replaced() {
    let whole = finished(&Driver::new(plan().with_threads(1)).unwrap());
    let tmp = tempfile::tempdir().unwrap();
    let flag = Arc::new(AtomicBool::new(false));
    let ck = Checkpoints::new(tmp.path()).every_steps(500);
    let d = Driver::new(plan().with_threads(1))
        .unwrap()
        .with_checkpoints(ck.clone())
        .with_interrupt(flag.clone());
    let out = d
        .run_observed(build(Some((1700, flag.clone()))), Trace::new)
        .unwrap();
    assert!(matches!(out, Outcome::Interrupted));
    // Replica 1 saved at 500, 1000, 1500 and at the stop: only the last arrays are left.
    let files = array_files(tmp.path(), 1);
    assert_eq!(files, listed(tmp.path(), 1));
    assert!(
        files.contains(&"replica-1.1700.stats0-m2.npy".to_string()),
        "{files:?}"
    );
    assert!(
        files.iter().all(|f| f.starts_with("replica-1.1700.")),
        "{files:?}"
    );
    // The head is small: the matrices are in the arrays.
    let head = std::fs::read(ck.path(1)).unwrap();
    let arrays: u64 = files
        .iter()
        .map(|f| std::fs::metadata(tmp.path().join(f)).unwrap().len())
        .sum();
    assert!(head.len() as u64 * 2 < arrays, "{} {arrays}", head.len());
    flag.store(false, Ordering::Relaxed);
    let m2 = tmp.path().join("replica-1.1700.stats0-m2.npy");
    let good = std::fs::read(&m2).unwrap();
    let mut flipped = good.clone();
    let n = flipped.len();
    flipped[n - 1] ^= 0x40;
    for bad in [flipped, good[..good.len() - 8].to_vec()] {
        std::fs::write(&m2, &bad).unwrap();
        let e = d.run_observed(build(None), Trace::new).unwrap_err();
        assert!(matches!(e, DriverError::StateArray { .. }), "{e}");
        let msg = e.to_string();
        assert!(msg.contains("replica-1.1700.stats0-m2.npy"), "{msg}");
        assert!(msg.contains("do not match"), "{msg}");
    }
    std::fs::remove_file(&m2).unwrap();
    let e = d.run_observed(build(None), Trace::new).unwrap_err();
    assert!(e.to_string().contains("cannot be read"), "{e}");
    std::fs::write(&m2, &good).unwrap();
    let resumed = d
        .run_observed(build(None), Trace::new)
        .unwrap()
        .into_finished()
        .unwrap();
    assert_eq!(bits(&resumed), bits(&whole));
    // The finished replicas' saves replaced the arrays of the stop.
    assert_eq!(array_files(tmp.path(), 1), listed(tmp.path(), 1));
    assert!(array_files(tmp.path(), 1)
        .iter()
        .all(|f| f.starts_with("replica-1.3100.")));
}
