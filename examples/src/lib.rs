//! Programs in `examples/` build hybrids from the crates directly, with no CLI, and run them
//! with the run driver `ar_driver`. Run them with
//! `cargo run --release -p ar-examples --example diffusion_hybrid` (or `train_hybrid`, or
//! `driver_resume`: a custom observer, checkpoints and a resumed run);
//! `tests/run_examples.rs` runs all three on short settings so they never rot, and checks
//! that the resumed run equals an uninterrupted one bit for bit.
#![deny(missing_docs)]

/// Number of steps an example runs: `default`, or the value of `AR_EXAMPLE_STEPS`.
pub fn steps(default: u64) -> u64 {
    std::env::var("AR_EXAMPLE_STEPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}
