//! Checkpoints and resuming: a run killed, interrupted or terminated after saving resumes
//! to the files of an uninterrupted run, and a checkpoint of another format is refused.

mod common;
use common::{arsim, run_ok, same_results, write_config, BASE};

use std::path::Path;
use std::process::Command;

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
