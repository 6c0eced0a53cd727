//! Bad input is refused with one line and exit code 2 and no output: configs (`run` and
//! `check`) and command lines; `check` prints the derived numbers and passes every shipped
//! config.

mod common;
use common::{arsim, refused, write_config, BASE};

use std::path::Path;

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
