//! A theory that would not fit in memory is refused before anything is allocated: one line
//! naming `grid.cells` and the limit, exit code 2, no output folder. The limit is the
//! environment variable `ARSIM_MEMORY_LIMIT` (bytes).

use std::path::Path;
use std::process::{Command, Output};

/// The system of configs/perf/theory-m2000.toml at `m` cells (interface `m / 2`).
fn config(dir: &Path, m: usize) -> std::path::PathBuf {
    let text = format!(
        "[grid]\ncells = {m}\nlength = 1.0\n[physics]\nmodel = \"diffusion\"\ndiffusion = 1.0\nleft_density = 1000.0\nright_density = 1000.0\n[method]\nparticle = \"lattice-walkers\"\ncontinuum = \"stochastic\"\nscheme = \"explicit\"\ninterface = {}\n[time]\ndt_fraction = 0.05\nsteps = 4000\nburn_in = 100\nsample_every = 10\n[run]\nseed = 1\nreplicas = 1\n",
        m / 2
    );
    let p = dir.join(format!("m{m}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

fn arsim(limit: &str, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_arsim"))
        .env("ARSIM_MEMORY_LIMIT", limit)
        .args(args)
        .output()
        .expect("run arsim")
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("arsim-limits-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// 2000 cells: the estimate is ~300 MB (9 matrices of 32 MB); a 100 MB
/// limit refuses `arsim theory` and `arsim run`, a 2 GB one lets `arsim theory` through.
#[test]
fn a_theory_too_large_for_the_limit_is_refused_naming_the_cells() {
    let dir = tmp("refuse");
    let cfg = config(&dir, 2000);
    let cfg = cfg.to_str().unwrap();
    for cmd in ["theory", "run"] {
        let out_dir = dir.join(format!("out-{cmd}"));
        let out = arsim("1e8", &[cmd, cfg, "--out", out_dir.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{cmd}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{cmd}: one line: {err}");
        assert!(err.contains("grid.cells = 2000"), "{cmd}: {err}");
        assert!(err.contains("100.0 MB available"), "{cmd}: {err}");
        assert!(err.contains("ARSIM_MEMORY_LIMIT"), "{cmd}: {err}");
        assert!(!out_dir.exists(), "{cmd}: no output folder");
    }
    // The same system at 200 cells needs ~11 MB: it runs under the 100 MB limit.
    let small = config(&dir, 200);
    let out_dir = dir.join("out-small");
    let out = arsim(
        "1e8",
        &[
            "theory",
            small.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out_dir.join("density_cov.csv").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
