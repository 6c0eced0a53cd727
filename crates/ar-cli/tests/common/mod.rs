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

/// `arsim ARGS` is refused with exit code 2 and one line containing `needle`, never a
/// panic.
pub fn refused_args(args: &[&str], needle: &str) {
    let o = arsim(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "arsim {args:?}: {err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert!(err.contains(needle), "{needle:?} in {err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// `arsim run` and `arsim check` of the config `text` are refused with exit code 2 and one
/// line naming `key`, never a panic, and write no output.
pub fn refused(text: &str, key: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write_config(tmp.path(), "bad.toml", text);
    let out = tmp.path().join("out");
    refused_args(
        &["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()],
        key,
    );
    assert!(!out.exists(), "no output written for {key}");
    let c = arsim(&["check", cfg.to_str().unwrap()]);
    assert_eq!(c.status.code(), Some(2), "check also refuses {key}");
}

/// The result files that must agree bit for bit between two runs of one config.
pub const RESULT_FILES: [&str; 3] = ["density.csv", "density_cov.csv", "density_cov.npy"];

/// The result files of the run folders `a` and `b` are identical.
pub fn same_results(a: &Path, b: &Path) {
    for f in RESULT_FILES {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f} differs"
        );
    }
}
