//! The CLI as a user meets it: bad input is refused with one line and exit code 2 and no
//! output; runs write the files of docs/user-guide.md; results do not depend on the thread count.

mod common;
use common::{arsim, run_ok, write_config, BASE};

use std::path::Path;
use std::process::Command;

fn refused(text: &str, key: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write_config(tmp.path(), "bad.toml", text);
    let out = tmp.path().join("out");
    let o = arsim(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "exit code for {key}: {err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert!(err.contains(key), "message names {key}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.exists(), "no output written for {key}");
    let c = arsim(&["check", cfg.to_str().unwrap()]);
    assert_eq!(c.status.code(), Some(2), "check also refuses {key}");
}

#[test]
fn bad_configs_are_refused_with_one_line() {
    refused(&BASE.replace("cells = 8", "cells = 8\ncels = 2"), "cels");
    refused(&BASE.replace("[run]", "[runn]"), "runn");
    refused(&BASE.replace("diffusion = 1.0\n", ""), "physics.diffusion");
    refused(&BASE.replace("steps = 4000\n", ""), "steps");
    refused(&BASE.replace("cells = 8", "cells = 0"), "grid.cells");
    refused(
        &BASE.replace("diffusion = 1.0", "diffusion = -2.0"),
        "physics.diffusion",
    );
    refused(
        &BASE.replace("left_density = 400.0", "left_density = -1.0"),
        "physics.left_density",
    );
    refused(
        &BASE.replace("right_density = 800.0", "right_density = inf"),
        "physics.right_density",
    );
    refused(
        &BASE.replace("dt_fraction = 0.05", "dt_fraction = 1.2"),
        "time.dt",
    );
    refused(&BASE.replace("steps = 4000", "steps = 0"), "time.steps");
    refused(
        &BASE.replace("lattice-walkers", "lattice-walker"),
        "lattice-walker",
    );
    refused(
        &BASE.replace("\"stochastic\"", "\"stochastik\""),
        "stochastik",
    );
    refused(
        &BASE.replace("interface = 4", "interface = 9"),
        "method.interface",
    );
    // Lattice walkers need 2 lambda <= 1 even with a Crank-Nicolson continuum.
    refused(
        &BASE
            .replace("dt_fraction = 0.05", "dt_fraction = 1.5")
            .replace(
                "interface = 4",
                "interface = 4\nscheme = \"crank-nicolson\"",
            ),
        "time.dt",
    );
    // Keys named for every kind of parse failure: wrong type, missing key, unknown variant.
    refused(&BASE.replace("cells = 8", "cells = 8.0"), "grid.cells");
    refused(&BASE.replace("steps = 4000\n", ""), "time.steps");
    refused(
        &BASE.replace("\"stochastic\"", "\"stochastik\""),
        "method.continuum",
    );
    refused(
        &BASE.replace("interface = 4", "particle_cells = [3, 5, 7, 9]"),
        "method.particle_cells",
    );
    // Sizes checked before allocation: memory estimates name the key that drives them.
    refused(
        &BASE.replace("cells = 8", "cells = 1000000000"),
        "grid.cells",
    );
    refused(
        &BASE.replace("replicas = 3", "replicas = 1000000000000"),
        "run.replicas",
    );
    refused(
        &BASE.replace("left_density = 400.0", "left_density = 1e300"),
        "physics.left_density",
    );
    // A lag beyond half the run leaves (almost) no pairs.
    refused(
        &BASE.replace("[run]", "[measure]\nlags = [3000]\n[run]"),
        "measure.lags",
    );
    // The explicit continuum with decay needs 4 lambda + degradation_rate dt <= 2
    // (lambda = 0.025 here leaves degradation_rate dt <= 1.9, degradation_rate <= 4864).
    refused(
        &BASE.replace(
            "right_density = 800.0",
            "right_density = 800.0\ndegradation_rate = 6000.0",
        ),
        "degradation_rate",
    );
}

#[test]
fn run_writes_the_contract_files_and_balances_mass() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write_config(tmp.path(), "ok.toml", BASE);
    let out = tmp.path().join("out");
    let o = arsim(&[
        "run",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "1",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("density.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "cell,x,region,mean,mean_err,var,var_err,theory_mean,theory_var"
    );
    let rows: Vec<_> = lines.collect();
    assert_eq!(rows.len(), 8);
    assert!(rows[0].starts_with("1,0.0625,particle,"));
    assert!(rows[7].starts_with("8,0.9375,continuum,"));
    assert!(!csv.contains("NaN"));
    let cov = std::fs::read_to_string(out.join("density_cov.csv")).unwrap();
    assert_eq!(cov.lines().count(), 8);
    assert!(cov.lines().all(|l| l.split(',').count() == 8));
    let npy = std::fs::read(out.join("density_cov.npy")).unwrap();
    assert_eq!(&npy[..6], b"\x93NUMPY");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let d = s["mass_balance"]["max_abs_discrepancy_per_replica"]
        .as_f64()
        .unwrap();
    assert!(d < 1e-6, "mass discrepancy {d}");
    assert_eq!(s["seed"], 5);
    assert_eq!(s["samples"], 3 * 2000);
    assert_eq!(s["theory"]["available"], true);

    // The covariance's errors: on the diagonal, the variances' errors of density.csv.
    let err = std::fs::read_to_string(out.join("density_cov_err.csv")).unwrap();
    let err: Vec<Vec<f64>> = err
        .lines()
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let profile = std::fs::read_to_string(out.join("density.csv")).unwrap();
    for (i, row) in profile.lines().skip(1).enumerate() {
        let var_err: f64 = row.split(',').nth(6).unwrap().parse().unwrap();
        assert_eq!(err[i][i].to_bits(), var_err.to_bits(), "cell {}", i + 1);
        assert!(
            err[i].iter().all(|e| e.is_finite() && *e > 0.0),
            "{:?}",
            err[i]
        );
    }

    // Same seed, two threads: identical statistics.
    let out2 = tmp.path().join("out2");
    let o = arsim(&[
        "run",
        cfg.to_str().unwrap(),
        "--out",
        out2.to_str().unwrap(),
        "--threads",
        "2",
    ]);
    assert!(o.status.success());
    for f in ["density.csv", "density_cov.csv", "density_cov.npy"] {
        assert_eq!(
            std::fs::read(out.join(f)).unwrap(),
            std::fs::read(out2.join(f)).unwrap(),
            "{f} differs between thread counts"
        );
    }

    // theory writes the same names without the error columns.
    let th = tmp.path().join("th");
    let o = arsim(&[
        "theory",
        cfg.to_str().unwrap(),
        "--out",
        th.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(th.join("density.csv")).unwrap();
    assert!(csv.starts_with("cell,x,region,mean,var\n"));
    assert!(th.join("density_cov.npy").exists() && th.join("summary.json").exists());
}

/// Lags and spectrum frequencies carry the model's time beside the step counts, and every lag
/// matrix has its errors, in `run` and in `theory`.
#[test]
fn lag_and_spectrum_files_carry_physical_time_and_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let text = BASE.replace(
        "[run]",
        "[measure]\nlags = [1, 10]\nspectrum_modes = [1]\nspectrum_segment = 64\nspectrum_frequencies = [1, 2]\n[run]",
    );
    let cfg = write_config(tmp.path(), "lags.toml", &text);
    // dx = 1/8, dt = 0.05 dx^2 / 2: one step is 1/2560 of the model's time.
    let step = 0.05 / 128.0;
    for cmd in ["run", "theory"] {
        let out = tmp.path().join(cmd);
        run_ok(&[cmd, cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        let lags = std::fs::read_to_string(out.join("lags.csv")).unwrap();
        assert_eq!(
            lags,
            format!("lag,time\n1,{}\n10,{}\n", step, 10.0 * step),
            "{cmd}"
        );
        let sp = std::fs::read_to_string(out.join("spectrum.csv")).unwrap();
        let mut rows = sp.lines();
        assert!(
            rows.next()
                .unwrap()
                .starts_with("mode,m,omega,omega_time,S"),
            "{sp}"
        );
        for r in rows {
            let f: Vec<f64> = r.split(',').map(|x| x.parse().unwrap()).collect();
            assert_eq!(f[2], std::f64::consts::TAU * f[1] / 64.0, "{r}");
            assert!((f[3] - f[2] / step).abs() <= 1e-12 * f[3], "{r}");
        }
        for k in [1, 10] {
            assert!(out.join(format!("density_lag{k}.npy")).exists());
            assert_eq!(
                out.join(format!("density_lag{k}_err.npy")).exists(),
                cmd == "run"
            );
        }
    }
}

/// Command-line mistakes (clap's usage errors) are one line naming what was wrong, exit 2;
/// help and version still print in full, exit 0.
#[test]
fn usage_errors_are_one_line() {
    for (args, names) in [
        (&["run", "--bogus"][..], "--bogus"),
        (&["figure", "fig4"][..], "fig4"),
        (&["run", "x.toml", "--steps", "ten"][..], "ten"),
        (&["frobnicate"][..], "frobnicate"),
        (&["theory"][..], "CONFIG"),
    ] {
        let o = arsim(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: one line: {err}");
        assert!(err.starts_with("arsim: error: "), "{err}");
        assert!(err.contains(names), "{args:?} names {names}: {err}");
    }
    for args in [
        &["--help"][..],
        &["--version"][..],
        &["figure", "--help"][..],
    ] {
        let o = arsim(args);
        assert_eq!(o.status.code(), Some(0), "{args:?}");
        assert!(!o.stdout.is_empty(), "{args:?}");
    }
    let help = String::from_utf8_lossy(&arsim(&["figure", "--help"]).stdout).to_string();
    assert!(
        help.contains("dynamics-train") && help.contains("shock"),
        "{help}"
    );
}

#[test]
fn check_prints_the_derived_numbers() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write_config(tmp.path(), "ok.toml", BASE);
    let o = arsim(&["check", cfg.to_str().unwrap()]);
    assert!(o.status.success());
    let s = String::from_utf8_lossy(&o.stdout);
    for k in [
        "dx         0.125",
        "dt_max     0.0078125",
        "lambda     0.025",
        "expected   50 walkers",
    ] {
        assert!(s.contains(k), "missing {k:?} in\n{s}");
    }
}

#[test]
fn every_shipped_config_passes_check() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    let mut n = 0;
    let mut stack = vec![root];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "toml") {
                let o = arsim(&["check", p.to_str().unwrap()]);
                assert!(
                    o.status.success(),
                    "{}: {}",
                    p.display(),
                    String::from_utf8_lossy(&o.stderr)
                );
                n += 1;
            }
        }
    }
    assert!(n >= 1);
}

const RESULT_FILES: [&str; 3] = ["density.csv", "density_cov.csv", "density_cov.npy"];

fn same_results(a: &Path, b: &Path) {
    for f in RESULT_FILES {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f} differs"
        );
    }
}

/// Run `cfg` into `out` saving every 50000 steps; SIGKILL it once replicas `0..replicas`
/// have each saved (or when it finishes first).
fn kill_after_checkpoints(cfg: &Path, out: &Path, replicas: u64) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_arsim"))
        .args(["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .args(["--checkpoint-every", "50000"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let ck = out.join("checkpoint");
    let t0 = std::time::Instant::now();
    while (0..replicas).any(|r| !ck.join(format!("replica-{r}.json")).exists()) {
        assert!(t0.elapsed().as_secs() < 60, "no checkpoint appeared");
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
}

/// Copy the files of folder `from` (one level of subfolders) into `to`.
fn copy_run(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let q = to.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_run(&p, &q);
        } else {
            std::fs::copy(&p, &q).unwrap();
        }
    }
}

/// A run killed (SIGKILL) after every replica saved resumes to the files of an
/// uninterrupted run. The test proves that a resume happened: the killed run wrote no
/// results, every replica saved, and at least one was stopped part-way (replicas that run
/// first finish and keep their final state); and a copy of the killed folder in which that
/// replica's state claims to be 1000 steps earlier than it is resumes to *different* files,
/// so `--resume` continued the saved states rather than starting again.
#[test]
fn resume_after_a_kill_gives_identical_files() {
    let tmp = tempfile::tempdir().unwrap();
    let long = BASE.replace("steps = 4000", "steps = 1500000");
    let cfg = write_config(tmp.path(), "long.toml", &long);
    let (a, b, c) = (
        tmp.path().join("a"),
        tmp.path().join("b"),
        tmp.path().join("c"),
    );
    run_ok(&["run", cfg.to_str().unwrap(), "--out", a.to_str().unwrap()]);
    kill_after_checkpoints(&cfg, &b, 3);
    let ck = b.join("checkpoint");
    assert!(
        !b.join("density.csv").exists(),
        "the run finished before the kill: nothing to resume"
    );
    assert!(ck.join("meta.json").exists());
    let total = 100 + 1_500_000u64;
    let state = |dir: &Path, r: u64| -> serde_json::Value {
        let p = dir.join("checkpoint").join(format!("replica-{r}.json"));
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    // Replicas that finished before the kill keep their final state; at least one was
    // stopped part-way.
    let steps: Vec<u64> = (0..3)
        .map(|r| {
            state(&b, r)["state"]["step"]
                .as_u64()
                .expect("a saved step")
        })
        .collect();
    assert!(
        steps.iter().all(|&s| (50_000..=total).contains(&s)),
        "saved steps {steps:?} of {total}"
    );
    let partial = (0..3)
        .find(|&r| steps[r as usize] < total)
        .unwrap_or_else(|| panic!("every replica finished before the kill: {steps:?}"));
    // The probe: the same saved state of a part-way replica, labelled 1000 steps earlier.
    copy_run(&b, &c);
    let mut st = state(&c, partial);
    st["state"]["step"] = serde_json::Value::from(steps[partial as usize] - 1000);
    std::fs::write(
        c.join("checkpoint").join(format!("replica-{partial}.json")),
        serde_json::to_string(&st).unwrap(),
    )
    .unwrap();
    run_ok(&["run", "--resume", b.to_str().unwrap(), "--threads", "1"]);
    same_results(&a, &b);
    assert!(
        !ck.exists(),
        "checkpoint folder removed after a finished run"
    );
    run_ok(&["run", "--resume", c.to_str().unwrap(), "--threads", "1"]);
    assert_ne!(
        std::fs::read(a.join("density.csv")).unwrap(),
        std::fs::read(c.join("density.csv")).unwrap(),
        "a resume that ignored the saved states would give the uninterrupted files"
    );
}

/// Run `cfg` into `out` saving every 50000 steps; once replica 0 has saved (so the handlers
/// are installed and the replicas are stepping), send it `signal` (`TERM`, `INT`) and return
/// its exit code and standard error.
fn signal_after_a_checkpoint(cfg: &Path, out: &Path, signal: &str) -> (Option<i32>, String) {
    let child = Command::new(env!("CARGO_BIN_EXE_arsim"))
        .args(["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .args(["--checkpoint-every", "50000"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let first = out.join("checkpoint").join("replica-0.json");
    let t0 = std::time::Instant::now();
    while !first.exists() {
        assert!(t0.elapsed().as_secs() < 60, "no checkpoint appeared");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let pid = child.id().to_string();
    let k = Command::new("kill")
        .args([&format!("-{signal}"), &pid])
        .status();
    assert!(k.unwrap().success(), "kill -{signal}");
    let o = child.wait_with_output().unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// A signal while the theory is computed (the replicas finished in milliseconds, the theory
/// of 1000 cells takes a second or more) stops at once with 130 and the saved replicas; the
/// resumed run writes the files of an uninterrupted one.
#[test]
fn an_interrupt_during_the_theory_stops_and_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let text = r#"
[grid]
cells = 1000
[physics]
model = "diffusion"
diffusion = 1.0
left_density = 20.0
right_density = 20.0
[method]
particle = "lattice-walkers"
continuum = "stochastic"
interface = 500
[time]
dt_fraction = 0.05
steps = 200
burn_in = 0
sample_every = 100
[run]
seed = 1
replicas = 1
"#;
    let cfg = write_config(tmp.path(), "slow-theory.toml", text);
    let b = tmp.path().join("b");
    let mut child = Command::new(env!("CARGO_BIN_EXE_arsim"))
        .args(["run", cfg.to_str().unwrap(), "--out", b.to_str().unwrap()])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The finished replica's state appears before the theory is done.
    let saved = b.join("checkpoint").join("replica-0.json");
    let t0 = std::time::Instant::now();
    while !saved.exists() {
        assert!(t0.elapsed().as_secs() < 60, "no saved replica appeared");
        assert!(child.try_wait().unwrap().is_none(), "the run ended first");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let k = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    assert!(k.unwrap().success());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(
        err.contains("interrupted while the theory was computed"),
        "{err}"
    );
    assert!(
        !b.join("summary.json").exists(),
        "no results from a stopped run"
    );
    run_ok(&["run", "--resume", b.to_str().unwrap()]);
    let a = tmp.path().join("a");
    run_ok(&["run", cfg.to_str().unwrap(), "--out", a.to_str().unwrap()]);
    for f in ["density.csv", "density_cov.npy", "summary.json"] {
        assert!(b.join(f).exists(), "{f}");
    }
    same_results(&a, &b);
}

/// SIGTERM and SIGINT both save every replica and stop, with exit codes 143 and 130 and a
/// line naming the folder to resume; the resumed runs give the files of an uninterrupted run.
#[test]
fn sigterm_and_sigint_save_and_resume_to_identical_files() {
    let tmp = tempfile::tempdir().unwrap();
    let long = BASE.replace("steps = 4000", "steps = 3000000");
    let cfg = write_config(tmp.path(), "long.toml", &long);
    let a = tmp.path().join("a");
    run_ok(&["run", cfg.to_str().unwrap(), "--out", a.to_str().unwrap()]);
    for (signal, code) in [("TERM", 143), ("INT", 130)] {
        let b = tmp.path().join(signal);
        let (got, err) = signal_after_a_checkpoint(&cfg, &b, signal);
        assert_eq!(got, Some(code), "SIG{signal}: {err}");
        assert!(
            err.contains("interrupted during the run; state saved"),
            "{err}"
        );
        assert!(
            !b.join("density.csv").exists(),
            "no results from a stopped run"
        );
        run_ok(&["run", "--resume", b.to_str().unwrap()]);
        same_results(&a, &b);
    }
}

/// A checkpoint of another state layout (here: the first release's, whose meta.json has no
/// `format`) is refused with one line naming both formats, and nothing is written.
#[test]
fn resume_refuses_a_checkpoint_of_another_format() {
    let tmp = tempfile::tempdir().unwrap();
    let long = BASE.replace("steps = 4000", "steps = 20000000");
    let cfg = write_config(tmp.path(), "long.toml", &long);
    let b = tmp.path().join("b");
    // One saved replica is enough (with 2 threads the third replica starts only later).
    kill_after_checkpoints(&cfg, &b, 1);
    let meta = b.join("checkpoint").join("meta.json");
    let text = std::fs::read_to_string(&meta).unwrap();
    let old: String = text
        .lines()
        .filter(|l| !l.trim_start().starts_with("\"format\""))
        .collect::<Vec<_>>()
        .join("\n");
    assert_ne!(old, text, "meta.json records its format");
    std::fs::write(&meta, old).unwrap();
    let o = arsim(&["run", "--resume", b.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert!(err.contains("checkpoint format 1"), "{err}");
    assert!(!b.join("density.csv").exists(), "no output written");
}

#[test]
fn merged_shards_equal_one_run_and_bad_shard_sets_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write_config(tmp.path(), "ok.toml", BASE);
    let c = cfg.to_str().unwrap();
    let d = |n: &str| tmp.path().join(n);
    run_ok(&[
        "run",
        c,
        "--out",
        d("all").to_str().unwrap(),
        "--replicas",
        "0..3",
    ]);
    run_ok(&[
        "run",
        c,
        "--out",
        d("s0").to_str().unwrap(),
        "--replicas",
        "0..1",
    ]);
    run_ok(&[
        "run",
        c,
        "--out",
        d("s1").to_str().unwrap(),
        "--replicas",
        "1..3",
    ]);
    run_ok(&[
        "merge",
        d("s1").to_str().unwrap(),
        d("s0").to_str().unwrap(),
        "--out",
        d("merged").to_str().unwrap(),
    ]);
    same_results(&d("all"), &d("merged"));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d("merged").join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(s["replicas"], serde_json::json!([0, 3]));

    let refused = |args: &[&str], needle: &str| {
        let o = arsim(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains(needle), "{needle}: {err}");
    };
    // Overlap.
    refused(
        &[
            "merge",
            d("all").to_str().unwrap(),
            d("s1").to_str().unwrap(),
            "--out",
            d("x").to_str().unwrap(),
        ],
        "overlapping",
    );
    // A gap.
    run_ok(&[
        "run",
        c,
        "--out",
        d("s3").to_str().unwrap(),
        "--replicas",
        "3..4",
    ]);
    refused(
        &[
            "merge",
            d("s0").to_str().unwrap(),
            d("s3").to_str().unwrap(),
            "--out",
            d("x").to_str().unwrap(),
        ],
        "missing",
    );
    // A different config.
    let other = write_config(
        tmp.path(),
        "other.toml",
        &BASE.replace("seed = 5", "seed = 6"),
    );
    run_ok(&[
        "run",
        other.to_str().unwrap(),
        "--out",
        d("o1").to_str().unwrap(),
        "--replicas",
        "1..3",
    ]);
    refused(
        &[
            "merge",
            d("s0").to_str().unwrap(),
            d("o1").to_str().unwrap(),
            "--out",
            d("x").to_str().unwrap(),
        ],
        "differ",
    );
    refused(
        &[
            "merge",
            d("nothing").to_str().unwrap(),
            "--out",
            d("x").to_str().unwrap(),
        ],
        "shard",
    );
    assert!(!d("x").exists(), "no output from a refused merge");
}

const TRAIN: &str = r#"
[grid]
cells = 8
[physics]
model = "train"
tau = 1.0
left_passengers = 100
right_passengers = 200
left_velocity = -1.0
right_velocity = 1.0
[method]
particle = "trains"
continuum = "stochastic"
interface = 4
[time]
dt_fraction = 0.05
steps = 4000
sample_every = 10
"#;

#[test]
fn bad_train_configs_are_refused_and_good_ones_write_velocity_files() {
    refused(
        &TRAIN.replace("left_passengers = 100", "left_passengers = -5"),
        "physics.left_passengers",
    );
    refused(
        &TRAIN.replace("right_passengers = 200", "right_passengers = 20.5"),
        "physics.right_passengers",
    );
    refused(
        &TRAIN.replace("left_velocity = -1.0", "left_velocity = nan"),
        "physics.left_velocity",
    );
    refused(&TRAIN.replace("tau = 1.0", "tau = 0.0"), "physics.tau");
    refused(
        &TRAIN.replace("dt_fraction = 0.05", "dt_fraction = 1.5"),
        "time.dt",
    );
    refused(
        &TRAIN.replace("tau = 1.0", "tau = 1.0\ndiffusion = 1.0"),
        "physics.diffusion",
    );
    refused(
        &TRAIN.replace("\"trains\"", "\"lattice-walkers\""),
        "trains",
    );
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write_config(tmp.path(), "train.toml", TRAIN);
    let out = tmp.path().join("out");
    run_ok(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let v = std::fs::read_to_string(out.join("velocity.csv")).unwrap();
    assert!(v.starts_with("cell,x,region,mean,mean_err,var,var_err,theory_mean,theory_var\n"));
    assert_eq!(v.lines().count(), 9);
    assert!(out.join("velocity_cov.npy").exists());
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["invalid_velocity_samples"], 0);
}

#[test]
fn a_batch_log_gets_progress_lines_and_the_summary_a_verdict() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write_config(tmp.path(), "ok.toml", BASE);
    let out = tmp.path().join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_arsim"))
        .args([
            "run",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--steps",
            "400000",
        ])
        .env("ARSIM_PROGRESS_SECONDS", "0.05")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Standard error is a pipe here, not a terminal: lines, not a bar.
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.lines()
            .any(|l| l.starts_with("progress: ") && l.contains("steps/s")),
        "{err}"
    );
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let s: serde_json::Value = serde_json::from_str(&text).unwrap();
    let a = &s["agreement_with_theory"];
    let t = a["threshold"].as_f64().unwrap();
    assert!(t > 3.0 && t < 6.0, "{a}");
    let worst = a["density"]["max_abs_z_mean"]
        .as_f64()
        .unwrap()
        .max(a["density"]["max_abs_z_var"].as_f64().unwrap());
    let want = if worst <= t { "agrees" } else { "disagrees" };
    assert_eq!(a["verdict"], want);
    // 400 000 steps: batches of 12 500 steps, 38 slowest relaxation times (332 steps) each.
    let relax = |s: &serde_json::Value| {
        s["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w.as_str().unwrap().contains("slowest relaxation"))
    };
    assert!(!relax(&s), "{}", s["warnings"]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("agreement with theory") && stdout.contains(want),
        "{stdout}"
    );
    // 4000 steps: batches of 125 steps, shorter than one relaxation time: warned, in the
    // summary and on the terminal.
    let short = tmp.path().join("short");
    let o = arsim(&[
        "run",
        cfg.to_str().unwrap(),
        "--out",
        short.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(short.join("summary.json")).unwrap())
            .unwrap();
    assert!(relax(&s), "{}", s["warnings"]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("warning: batches of 125 steps are shorter than 10 slowest relaxation times (332 steps each)"),
        "{stdout}"
    );
}

const EXCLUSION: &str = r#"
[grid]
cells = 6
[physics]
model = "exclusion"
right_rate = 0.5
left_rate = 0.5
left_density = 0.4
right_density = 0.6
sites_per_cell = 8
[method]
particle = "exclusion"
continuum = "stochastic"
particle_cells = [3, 4]
[time]
dt = 4.0
steps = 4000
burn_in = 200
[run]
replicas = 2
"#;

#[test]
fn bad_exclusion_configs_are_refused_and_good_ones_run_with_theory() {
    let cases = [
        (
            "left_density = 0.4",
            "left_density = 1.5",
            "physics.left_density",
        ),
        (
            "right_density = 0.6",
            "right_density = -0.1",
            "physics.right_density",
        ),
        (
            "right_rate = 0.5",
            "right_rate = -1.0",
            "physics.right_rate",
        ),
        ("left_rate = 0.5", "left_rate = nan", "physics.left_rate"),
        (
            "sites_per_cell = 8",
            "sites_per_cell = 0",
            "physics.sites_per_cell",
        ),
        ("dt = 4.0", "dt = 100.0", "time.dt"),
        (
            "right_rate = 0.5",
            "right_rate = 0.5\ndiffusion = 1.0",
            "physics.diffusion",
        ),
        (
            "particle = \"exclusion\"",
            "particle = \"lattice-walkers\"",
            "exclusion",
        ),
        (
            "right_rate = 0.5\nleft_rate = 0.5",
            "right_rate = 0.0\nleft_rate = 0.0",
            "physics.right_rate",
        ),
        ("[run]", "[measure]\nshock = true\n[run]", "time.burn_in"),
        (
            "left_density = 0.4",
            "left_density = 0.4\nleft_boundary = \"wall\"",
            "physics.left_boundary",
        ),
    ];
    for (from, to, key) in cases {
        refused(&EXCLUSION.replace(from, to), key);
    }
    // A wrong model's key.
    refused(
        &BASE.replace("diffusion = 1.0", "diffusion = 1.0\nsites_per_cell = 4"),
        "physics.sites_per_cell",
    );
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write_config(tmp.path(), "excl.toml", EXCLUSION);
    let out = tmp.path().join("out");
    run_ok(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let d = std::fs::read_to_string(out.join("density.csv")).unwrap();
    assert!(d.starts_with("cell,x,region,mean,mean_err,var,var_err,theory_mean,theory_var\n"));
    assert_eq!(d.lines().count(), 7);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["theory"]["available"], true, "{}", s["theory"]);
    assert!(s["mass_balance"]["discrepancy"].as_f64().unwrap().abs() < 1e-6);
    // The current through the middle face: measured with an error, and the exact one.
    let c = &s["current"];
    let (mean, err, exact) = (
        c["mean"].as_f64().unwrap(),
        c["err"].as_f64().unwrap(),
        c["theory"].as_f64().unwrap(),
    );
    assert!(err > 0.0 && (mean - exact).abs() < 6.0 * err, "{c}");
    // A shock run writes shock.csv and the shock diffusion.
    let shock = EXCLUSION
        .replace("left_rate = 0.5", "left_rate = 0.0625")
        .replace("right_rate = 0.5", "right_rate = 1.0")
        .replace("left_density = 0.4", "left_density = 0.2")
        .replace("right_density = 0.6", "right_density = 0.8")
        .replace("continuum = \"stochastic\"", "continuum = \"none\"")
        .replace("particle_cells = [3, 4]\n", "")
        .replace("dt = 4.0", "dt = 0.5")
        .replace("steps = 4000\nburn_in = 200", "steps = 100")
        .replace("[run]", "[measure]\nshock = true\n[run]");
    let shock_cfg = write_config(tmp.path(), "shock.toml", &shock);
    let shock_out = tmp.path().join("shock");
    run_ok(&[
        "run",
        shock_cfg.to_str().unwrap(),
        "--out",
        shock_out.to_str().unwrap(),
    ]);
    let csv = std::fs::read_to_string(shock_out.join("shock.csv")).unwrap();
    assert!(csv.starts_with("time,mean,var,var_err\n"), "{csv}");
    assert_eq!(csv.lines().count(), 101);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(shock_out.join("summary.json")).unwrap())
            .unwrap();
    assert!((s["shock_diffusion"]["exact"].as_f64().unwrap() - 0.5).abs() < 1e-12);
    assert!(s["shock_diffusion"]["mean"].as_f64().unwrap() > 0.0);
    let th = tmp.path().join("th");
    run_ok(&[
        "theory",
        cfg.to_str().unwrap(),
        "--out",
        th.to_str().unwrap(),
    ]);
    assert!(th.join("density_cov.npy").exists());
}
