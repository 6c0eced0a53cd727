//! What the CLI tests share: the base config, running the binary, writing a config.
#![allow(dead_code)] // each test binary uses part of it

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A small valid config: 8 cells, lattice walkers in 1..4, a stochastic continuum beyond,
/// 3 replicas of 4000 steps.
pub const BASE: &str = r#"
[grid]
cells = 8
length = 1.0
[physics]
model = "diffusion"
diffusion = 1.0
left_density = 400.0
right_density = 800.0
[method]
particle = "lattice-walkers"
continuum = "stochastic"
interface = 4
[time]
dt_fraction = 0.05
steps = 4000
burn_in = 100
sample_every = 2
[run]
seed = 5
replicas = 3
"#;

/// Run the `arsim` binary with `args`.
pub fn arsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_arsim"))
        .args(args)
        .output()
        .expect("run arsim")
}

/// `arsim args`, which must succeed; its output.
pub fn run_ok(args: &[&str]) -> Output {
    let o = arsim(args);
    assert!(
        o.status.success(),
        "arsim {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// Write `text` to `dir/name`.
pub fn write_config(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}
