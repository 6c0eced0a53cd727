//! The run folder under bad inputs and faults: stale checkpoints and files, two processes
//! in one folder, a failed write, edited checkpoints and shards. Every refusal is one line
//! with exit code 2 and writes nothing.

mod common;
use common::{refused_args as refused, run_ok, same_results, write_config, BASE};

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn spawn_long(cfg: &Path, out: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_arsim"))
        .args([
            "run",
            s(cfg),
            "--out",
            s(out),
            "--checkpoint-every",
            "50000",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

fn wait_for(p: &Path) {
    let t0 = Instant::now();
    while !p.exists() {
        assert!(
            t0.elapsed().as_secs() < 60,
            "{} did not appear",
            p.display()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// A folder holding the checkpoint of a run killed (SIGKILL) after replica 0 saved.
fn killed_run(cfg: &Path, out: &Path) {
    let mut child = spawn_long(cfg, out);
    wait_for(&out.join("checkpoint").join("replica-0.json"));
    child.kill().unwrap();
    child.wait().unwrap();
}

/// A fresh run never reads a killed run's checkpoint: it is refused, and with --force the
/// old run is removed and the results equal those of a run into an empty folder.
#[test]
fn a_fresh_run_refuses_a_stale_checkpoint_and_force_starts_afresh() {
    let tmp = tempfile::tempdir().unwrap();
    let long = write_config(
        tmp.path(),
        "long.toml",
        &BASE.replace("steps = 4000", "steps = 20000000"),
    );
    let short = write_config(
        tmp.path(),
        "short.toml",
        &BASE.replace("seed = 5", "seed = 9"),
    );
    let b = tmp.path().join("b");
    killed_run(&long, &b);
    std::fs::write(b.join("notes.txt"), "mine").unwrap();
    refused(&["run", s(&short), "--out", s(&b)], "already holds a run");
    assert!(!b.join("summary.json").exists());
    let o = run_ok(&["run", s(&short), "--out", s(&b), "--force"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--force: removed"), "{err}");
    let clean = tmp.path().join("clean");
    run_ok(&["run", s(&short), "--out", s(&clean)]);
    same_results(&clean, &b);
    assert_eq!(
        std::fs::read_to_string(b.join("notes.txt")).unwrap(),
        "mine"
    );
    let mut want = names(&clean);
    want.push("notes.txt".into());
    want.sort();
    assert_eq!(names(&b), want, "nothing of the killed run is left");
}

/// Reusing a folder: refused; --force removes every file of the old run (here the lag
/// files the new config does not write), and keeps the user's files.
#[test]
fn force_removes_the_old_runs_files_only() {
    let tmp = tempfile::tempdir().unwrap();
    let lags = write_config(
        tmp.path(),
        "lags.toml",
        &format!("{BASE}[measure]\nlags = [1, 5]\n"),
    );
    let plain = write_config(tmp.path(), "plain.toml", BASE);
    let d = tmp.path().join("d");
    run_ok(&["run", s(&lags), "--out", s(&d)]);
    assert!(d.join("density_lag5.csv").exists());
    std::fs::write(d.join("density_notes.txt"), "mine").unwrap();
    refused(&["run", s(&plain), "--out", s(&d)], "--force");
    run_ok(&["run", s(&plain), "--out", s(&d), "--force"]);
    let clean = tmp.path().join("clean");
    run_ok(&["run", s(&plain), "--out", s(&clean)]);
    let mut want = names(&clean);
    want.push("density_notes.txt".into());
    want.sort();
    assert_eq!(names(&d), want, "no file of the old run is left");
}

/// While a run owns a folder, a second run, a resume and a merge into it are refused; a
/// signal exit releases the lock, and a killed owner's lock is taken over.
#[test]
fn a_second_process_is_refused_while_the_owner_lives() {
    let tmp = tempfile::tempdir().unwrap();
    let long = write_config(
        tmp.path(),
        "long.toml",
        &BASE.replace("steps = 4000", "steps = 20000000"),
    );
    let short = write_config(tmp.path(), "short.toml", BASE);
    let shard = tmp.path().join("shard");
    run_ok(&["run", s(&short), "--out", s(&shard)]);
    let b = tmp.path().join("b");
    let child = spawn_long(&long, &b);
    wait_for(&b.join("checkpoint").join("replica-0.json"));
    let pid = child.id().to_string();
    refused(
        &["run", s(&short), "--out", s(&b)],
        "in use by arsim process",
    );
    refused(&["run", s(&short), "--out", s(&b), "--force"], &pid);
    refused(&["run", "--resume", s(&b)], "in use by arsim process");
    refused(&["merge", s(&shard), "--out", s(&b), "--force"], "in use");
    assert!(b.join("checkpoint").join("meta.json").exists());
    // SIGTERM: saves, exits 143, releases the lock.
    assert!(Command::new("kill")
        .args(["-TERM", &pid])
        .status()
        .unwrap()
        .success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(143));
    assert!(
        !b.join(".arsim.lock").exists(),
        "lock released on a signal exit"
    );
    // SIGKILL leaves the lock of a dead pid: the next run takes it over.
    let c = tmp.path().join("c");
    killed_run(&long, &c);
    assert!(c.join(".arsim.lock").exists());
    run_ok(&["run", s(&short), "--out", s(&c), "--force"]);
    assert!(!c.join(".arsim.lock").exists());
    assert!(c.join("summary.json").exists());
}

/// A write error while the results are written leaves no result file and no temporary file;
/// the finished states are kept, and a resume writes the complete set.
#[test]
fn a_failed_write_leaves_no_partial_results() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write_config(tmp.path(), "ok.toml", BASE);
    let d = tmp.path().join("d");
    let o = Command::new(env!("CARGO_BIN_EXE_arsim"))
        .args(["run", s(&cfg), "--out", s(&d)])
        .env("ARSIM_FAIL_WRITE_AFTER", "3")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("injected failure"), "{err}");
    assert_eq!(names(&d), ["checkpoint"], "only the saved states are left");
    let ck = names(&d.join("checkpoint"));
    assert!(
        ck.iter().all(|n| !n.starts_with('.')),
        "no temporary files: {ck:?}"
    );
    run_ok(&["run", "--resume", s(&d)]);
    let clean = tmp.path().join("clean");
    run_ok(&["run", s(&cfg), "--out", s(&clean)]);
    same_results(&clean, &d);
    assert_eq!(names(&d), names(&clean));
}

/// An edited `meta.json` (cells, replicas, steps, seed) is refused with one line before
/// anything runs, also when its run identifier is recomputed (the states then do not match).
#[test]
fn an_edited_checkpoint_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let long = write_config(
        tmp.path(),
        "long.toml",
        &BASE.replace("steps = 4000", "steps = 20000000"),
    );
    let b = tmp.path().join("b");
    killed_run(&long, &b);
    let meta = b.join("checkpoint").join("meta.json");
    let text = std::fs::read_to_string(&meta).unwrap();
    let orig: serde_json::Value = serde_json::from_str(&text).unwrap();
    let edit = |f: &dyn Fn(&mut serde_json::Value)| {
        let mut v = orig.clone();
        f(&mut v);
        std::fs::write(&meta, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    };
    type Edit<'a> = &'a dyn Fn(&mut serde_json::Value);
    let edits: [(&str, Edit); 5] = [
        ("cells", &|v| v["config"]["grid"]["cells"] = 9.into()),
        ("replicas", &|v| v["replicas"] = serde_json::json!([0, 2])),
        ("reversed", &|v| v["replicas"] = serde_json::json!([3, 0])),
        ("steps", &|v| v["steps"] = 10.into()),
        ("seed", &|v| v["seed"] = 6.into()),
    ];
    for (what, f) in edits {
        edit(f);
        eprintln!("edit: {what}");
        refused(&["run", "--resume", s(&b)], "meta.json was changed");
    }
    // The identifier recomputed for the edited seed: the replica states say otherwise.
    edit(&|v| {
        v["seed"] = 6.into();
        let m: ar_cli::checkpoint::Meta = serde_json::from_value(v.clone()).unwrap();
        v["run_id"] = ar_cli::checkpoint::fresh_run_id(&m.config, 6, m.replicas, m.steps).into();
    });
    refused(&["run", "--resume", s(&b)], "saved by run");
    // A replica state outside the range.
    std::fs::write(&meta, &text).unwrap();
    let r0 = b.join("checkpoint").join("replica-0.json");
    std::fs::copy(&r0, b.join("checkpoint").join("replica-7.json")).unwrap();
    refused(&["run", "--resume", s(&b)], "holds replica 0");
    assert!(!b.join("summary.json").exists(), "nothing written");
}

fn edit_shard(dir: &Path, f: impl FnOnce(&mut ar_cli::shard::Shard)) {
    let mut sh = ar_cli::shard::read_shard(dir).unwrap();
    f(&mut sh);
    for (n, b) in sh.files() {
        std::fs::write(dir.join(n), b).unwrap();
    }
}

/// The files of the shard in `dir`: `shard.json` and its arrays.
fn shard_files(dir: &Path) -> Vec<String> {
    names(dir)
        .into_iter()
        .filter(|n| n == "shard.json" || (n.starts_with("shard-") && n.ends_with(".npy")))
        .collect()
}

fn copy_shard(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for n in shard_files(from) {
        std::fs::copy(from.join(&n), to.join(&n)).unwrap();
    }
}

/// `merge` refuses an edited shard, a range that does not match its statistics, a
/// relabelled copy, another version, a shard given twice and an output that is an input.
#[test]
fn tampered_and_self_overwriting_merges_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write_config(tmp.path(), "ok.toml", BASE);
    let d = |n: &str| tmp.path().join(n);
    run_ok(&["run", s(&cfg), "--out", s(&d("s0")), "--replicas", "0..1"]);
    run_ok(&["run", s(&cfg), "--out", s(&d("s1")), "--replicas", "1..3"]);
    let (s0, s1, x) = (d("s0"), d("s1"), d("x"));
    // The output is an input (also spelled differently).
    refused(
        &["merge", s(&s0), s(&s1), "--out", s(&s1)],
        "is one of the shards",
    );
    let alias = s1.join("..").join("s1");
    refused(
        &["merge", s(&s0), s(&s1), "--out", s(&alias)],
        "is one of the shards",
    );
    refused(&["merge", s(&s0), s(&s0), "--out", s(&x)], "given twice");
    // An edited range without a new digest.
    let p = s1.join("shard.json");
    let good = std::fs::read_to_string(&p).unwrap();
    std::fs::write(
        &p,
        good.replacen("\"replicas\":[1,3]", "\"replicas\":[1,4]", 1),
    )
    .unwrap();
    refused(&["merge", s(&s0), s(&s1), "--out", s(&x)], "was edited");
    // ... and with one: the statistics hold 2 replicas.
    std::fs::write(&p, &good).unwrap();
    edit_shard(&s1, |sh| sh.replicas = [1, 2]);
    refused(
        &["merge", s(&s0), s(&s1), "--out", s(&x)],
        "hold 2 replicas",
    );
    std::fs::write(&p, &good).unwrap();
    // A relabelled copy of s0 standing in for replica 1.
    let copy = d("copy");
    copy_shard(&s0, &copy);
    edit_shard(&copy, |sh| sh.replicas = [1, 2]);
    refused(
        &["merge", s(&s0), s(&copy), "--out", s(&x)],
        "same statistics",
    );
    // Another version.
    edit_shard(&copy, |sh| {
        sh.replicas = [0, 1];
        sh.version = "0.0.0".into();
    });
    refused(&["merge", s(&copy), "--out", s(&x)], "arsim 0.0.0");
    assert!(!x.exists(), "no output from a refused merge");
    // A good merge, then one into its folder again needs --force.
    run_ok(&["merge", s(&s0), s(&s1), "--out", s(&x)]);
    refused(
        &["merge", s(&s0), s(&s1), "--out", s(&x)],
        "already holds a run",
    );
    run_ok(&["merge", s(&s0), s(&s1), "--out", s(&x), "--force"]);
    assert!(
        names(&x).iter().all(|n| !n.starts_with('.')),
        "{:?}",
        names(&x)
    );
}

/// A shard's arrays prove what they are: a missing, edited, truncated, extended or swapped
/// `.npy` file is refused with one line naming it, and so is a shard of the old format;
/// `--force` removes the array files with the rest of the run.
#[test]
fn tampered_shard_arrays_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write_config(tmp.path(), "ok.toml", BASE);
    let d = |n: &str| tmp.path().join(n);
    run_ok(&["run", s(&cfg), "--out", s(&d("s0")), "--replicas", "0..1"]);
    run_ok(&["run", s(&cfg), "--out", s(&d("s1")), "--replicas", "1..3"]);
    let (s0, s1, x) = (d("s0"), d("s1"), d("x"));
    let files = shard_files(&s1);
    assert!(
        files.contains(&"shard-stats0-m2.npy".to_string()),
        "{files:?}"
    );
    assert!(
        files.contains(&"shard-stats0-means.npy".to_string()),
        "{files:?}"
    );
    let head = std::fs::read_to_string(s1.join("shard.json")).unwrap();
    assert!(
        head.len() < 20_000,
        "shard.json holds no matrices: {} bytes",
        head.len()
    );
    let m2 = s1.join("shard-stats0-m2.npy");
    let good = std::fs::read(&m2).unwrap();
    // The whole shard reads back as numpy-compatible arrays of the right shape.
    let a: ndarray::ArrayD<f64> =
        ndarray_npy::ReadNpyExt::read_npy(std::io::Cursor::new(&good)).unwrap();
    assert_eq!(a.shape()[1..], [8, 8]);
    let merge = ["merge", s(&s0), s(&s1), "--out", s(&x)];
    let mut flipped = good.clone();
    let last = flipped.len() - 3;
    flipped[last] ^= 1;
    let mut longer = good.clone();
    longer.extend_from_slice(&[0; 8]);
    let cases: [(&str, Vec<u8>); 3] = [
        ("edited", flipped),
        ("truncated", good[..good.len() - 8].to_vec()),
        ("extended", longer),
    ];
    for (what, bytes) in cases {
        eprintln!("case: {what}");
        std::fs::write(&m2, &bytes).unwrap();
        refused(&merge, "array file shard-stats0-m2.npy");
        refused(&merge, "do not match");
    }
    // The same array of the other shard (same shape, other numbers).
    std::fs::copy(s0.join("shard-stats0-m2.npy"), &m2).unwrap();
    refused(&merge, "array file shard-stats0-m2.npy");
    std::fs::remove_file(&m2).unwrap();
    refused(&merge, "cannot read shard array");
    refused(&merge, "shard-stats0-m2.npy");
    std::fs::write(&m2, &good).unwrap();
    run_ok(&merge);
    // The merged folder holds a shard of its own, which merges again to the same files.
    let y = d("y");
    run_ok(&["merge", s(&x), "--out", s(&y)]);
    same_results(&x, &y);
    // A shard of the first format (all statistics inside shard.json).
    let p = s1.join("shard.json");
    let mut v: serde_json::Value = serde_json::from_str(&head).unwrap();
    v["format"] = 1.into();
    v.as_object_mut().unwrap().remove("arrays");
    std::fs::write(&p, v.to_string()).unwrap();
    refused(&merge, "shard format 1");
    refused(&merge, "run that shard again with this arsim");
    std::fs::write(&p, &head).unwrap();
    // --force removes the arrays with the rest of the run, and keeps other files.
    std::fs::write(s1.join("notes.txt"), "mine").unwrap();
    run_ok(&[
        "run",
        s(&cfg),
        "--out",
        s(&s1),
        "--replicas",
        "1..3",
        "--force",
    ]);
    assert!(names(&s1).contains(&"notes.txt".to_string()));
    std::fs::write(s1.join("shard-stale9-m2.npy"), "x").unwrap();
    refused(
        &["run", s(&cfg), "--out", s(&s1), "--replicas", "1..3"],
        "already holds a run",
    );
    run_ok(&[
        "run",
        s(&cfg),
        "--out",
        s(&s1),
        "--replicas",
        "1..3",
        "--force",
    ]);
    assert!(!s1.join("shard-stale9-m2.npy").exists());
}

/// A replica state's arrays are checked before anything runs: a missing, edited or
/// truncated `.npy` file (or one from another save) is refused with one line naming it.
#[test]
fn tampered_checkpoint_arrays_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let long = write_config(
        tmp.path(),
        "long.toml",
        &BASE.replace("steps = 4000", "steps = 20000000"),
    );
    let b = tmp.path().join("b");
    killed_run(&long, &b);
    let ck = b.join("checkpoint");
    let head: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(ck.join("replica-0.json")).unwrap()).unwrap();
    let listed: Vec<String> = head["arrays"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a["file"].as_str().unwrap().to_owned())
        .collect();
    let step = head["state"]["step"].as_u64().unwrap();
    let m2 = format!("replica-0.{step}.stats0-m2.npy");
    assert!(listed.contains(&m2), "{listed:?}");
    assert!(listed.iter().all(|f| ck.join(f).exists()), "{listed:?}");
    let p = ck.join(&m2);
    let good = std::fs::read(&p).unwrap();
    let mut flipped = good.clone();
    let n = flipped.len();
    flipped[n - 2] ^= 1;
    let resume = ["run", "--resume", s(&b)];
    for bad in [flipped, good[..good.len() / 2].to_vec()] {
        std::fs::write(&p, &bad).unwrap();
        refused(&resume, &m2);
        refused(&resume, "do not match");
    }
    std::fs::remove_file(&p).unwrap();
    refused(&resume, "cannot be read");
    std::fs::write(&p, &good).unwrap();
    let meta = ar_cli::checkpoint::Meta::load(&b).unwrap();
    ar_cli::checkpoint::verify_states(&meta, &b).unwrap();
    assert!(!b.join("summary.json").exists(), "nothing written");
}
