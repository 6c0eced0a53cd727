//! The train and exclusion models through the CLI: bad configs refused, good ones run and
//! write their files, with theory.

mod common;
use common::{refused, run_ok, write_config, BASE};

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
