//! Plots of run folders and the shipped figure configs.

use ar_cli::commands::{dispatch, Cli};
use ar_cli::figure;
use ar_cli::plot::plot_run;
use clap::Parser;
use std::path::Path;

const TINY_DIFFUSION: &str = r#"
[grid]
cells = 8
length = 1.0
[physics]
model = "diffusion"
diffusion = 1.0
left_density = 400.0
right_density = 200.0
[method]
particle = "lattice-walkers"
continuum = "stochastic"
interface = 4
[time]
dt_fraction = 0.1
steps = 4000
burn_in = 200
sample_every = 2
[run]
seed = 3
replicas = 2
"#;

const TINY_TRAIN: &str = r#"
[grid]
cells = 6
[physics]
model = "train"
tau = 1.0
left_passengers = 40.0
right_passengers = 60.0
left_velocity = -1.0
right_velocity = 1.0
[method]
particle = "trains"
continuum = "stochastic"
interface = 3
[time]
dt_fraction = 0.1
steps = 4000
burn_in = 200
sample_every = 2
"#;

fn arsim(args: &[&str]) {
    let cli = Cli::try_parse_from(std::iter::once("arsim").chain(args.iter().copied()))
        .expect("arguments");
    dispatch(cli).expect("command runs");
}

fn assert_picture(dir: &Path, stem: &str) {
    let png = std::fs::read(dir.join(format!("{stem}.png"))).expect("png written");
    assert!(png.len() > 1000, "{stem}.png is {} bytes", png.len());
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{stem}.png is a PNG");
    let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).expect("svg written");
    assert!(
        svg.len() > 1000 && svg.contains("<svg") && svg.trim_end().ends_with("</svg>"),
        "{stem}.svg"
    );
}

fn no_temporaries(dir: &Path) {
    for e in std::fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        assert!(!name.contains(".tmp-"), "temporary file left: {name}");
    }
}

#[test]
fn plot_run_draws_a_diffusion_run() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("tiny.toml");
    std::fs::write(&cfg, TINY_DIFFUSION).unwrap();
    let out = tmp.path().join("run");
    arsim(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    plot_run(&out).expect("plots");
    assert_picture(&out, "density");
    assert!(!out.join("velocity.png").exists());
    no_temporaries(&out);
}

#[test]
fn plot_run_draws_a_train_run_and_a_theory_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("tiny-train.toml");
    std::fs::write(&cfg, TINY_TRAIN).unwrap();
    let out = tmp.path().join("run");
    arsim(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    plot_run(&out).expect("plots");
    assert_picture(&out, "density");
    assert_picture(&out, "velocity");
    no_temporaries(&out);

    // `arsim theory` folders have no error columns: still drawn.
    let dcfg = tmp.path().join("tiny.toml");
    std::fs::write(&dcfg, TINY_DIFFUSION).unwrap();
    let th = tmp.path().join("theory");
    arsim(&[
        "theory",
        dcfg.to_str().unwrap(),
        "--out",
        th.to_str().unwrap(),
    ]);
    plot_run(&th).expect("plots");
    assert_picture(&th, "density");
}

#[test]
fn plot_run_refuses_a_folder_without_density_csv() {
    let tmp = tempfile::tempdir().unwrap();
    let e = plot_run(tmp.path()).unwrap_err();
    assert!(format!("{e:#}").contains("density.csv"), "{e:#}");
}

#[test]
fn shipped_figure_configs_match_the_files_and_resolve() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/figures");
    let shipped = figure::shipped_configs();
    assert!(shipped.len() >= 9);
    for s in &shipped {
        let on_disk = std::fs::read_to_string(root.join(s.file)).expect("shipped file exists");
        assert_eq!(on_disk, s.text, "{} differs from the embedded copy", s.file);
        let (cfg, _) = s.load().expect("resolves");
        assert!(
            s.quick_steps < cfg.time.steps,
            "{}: quick must be shorter",
            s.file
        );
        assert!(
            s.quick_steps / cfg.time.sample_every >= 1000,
            "{}: quick too short for 32 batches",
            s.file
        );
    }
}

#[test]
fn unknown_figure_is_refused_before_anything_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("figs");
    let e = figure::figure("fig4", &out, true).unwrap_err();
    assert!(format!("{e}").contains("fig3, fig6, fig7"), "{e}");
    assert!(!out.exists());
}

/// The quick figures end to end (about a minute each in release):
/// `cargo test --release -p ar-cli --test figures -- --ignored`.
#[test]
#[ignore]
fn quick_figures() {
    let out = std::env::var_os("ARSIM_FIGURE_OUT").map(std::path::PathBuf::from);
    let tmp = tempfile::tempdir().unwrap();
    let out = out.unwrap_or_else(|| tmp.path().to_path_buf());
    let which = std::env::var("ARSIM_FIGURES").unwrap_or_else(|_| "fig3,fig6,fig7".into());
    let full = std::env::var_os("ARSIM_FIGURE_FULL").is_some();
    for name in which.split(',') {
        figure::figure(name, &out, !full).expect("figure");
        match name {
            "fig3" => {
                assert_picture(&out, "fig3_lattice");
                assert_picture(&out, "fig3_gaussian");
            }
            other => assert_picture(&out, other),
        }
    }
    no_temporaries(&out);
}
