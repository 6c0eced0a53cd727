//! Run the examples on short settings: documented programs must keep compiling and running.

#[path = "../examples/diffusion_hybrid.rs"]
mod diffusion_hybrid;
#[path = "../examples/driver_resume.rs"]
mod driver_resume;
#[path = "../examples/train_hybrid.rs"]
mod train_hybrid;

/// Everything a run measured except its wall time, as JSON (floats exactly).
fn bits(f: &ar_driver::Finished<driver_resume::Sim, driver_resume::Jump>) -> String {
    let r = ar_driver::RunResult {
        wall_seconds: 0.0,
        ..f.result.clone()
    };
    let sims: Vec<String> = f
        .sims
        .iter()
        .map(|s| serde_json::to_string(s).unwrap())
        .collect();
    serde_json::to_string(&(r, &f.observer, sims)).unwrap()
}

/// One test, because the step count is an environment variable. The resume example,
/// stopped a quarter of the way and resumed, equals the uninterrupted run bit for bit: the
/// built-in statistics, the custom observer and the final simulations.
#[test]
fn examples_run() {
    std::env::set_var("AR_EXAMPLE_STEPS", "3000");
    diffusion_hybrid::main();
    train_hybrid::main();
    driver_resume::main();
    let tmp = tempfile::tempdir().unwrap();
    let whole = driver_resume::run(&tmp.path().join("whole"), false);
    let resumed = driver_resume::run(&tmp.path().join("resumed"), true);
    assert_eq!(whole.result.density.count(), 2 * 3000);
    assert_eq!(whole.resumed_from, [0, 0]);
    assert!(
        resumed.resumed_from.iter().any(|&s| s > 0 && s < 3000),
        "stopped a quarter of the way: {:?}",
        resumed.resumed_from
    );
    assert_eq!(bits(&resumed), bits(&whole));
}
