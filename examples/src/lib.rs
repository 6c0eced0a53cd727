//! Programs in `examples/` build hybrids from the crates directly, with no CLI. Run them with
//! `cargo run --release -p ar-examples --example diffusion_hybrid` (or `train_hybrid`);
//! `tests/run_examples.rs` runs both on short settings so they never rot.
#![deny(missing_docs)]

/// Number of steps an example runs: `default`, or the value of `AR_EXAMPLE_STEPS`.
pub fn steps(default: u64) -> u64 {
    std::env::var("AR_EXAMPLE_STEPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}
