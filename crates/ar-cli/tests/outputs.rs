//! What `run` and `theory` write: the files of docs/user-guide.md, balanced mass, the same
//! results for any thread count, lag and spectrum files with physical time and errors, and
//! a batch log's progress lines and verdict.

mod common;
use common::{arsim, run_ok, write_config, BASE};

use std::process::Command;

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
