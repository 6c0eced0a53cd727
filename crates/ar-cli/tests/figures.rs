//! Plots of run folders and the shipped figure configs.

use ar_cli::cli::Cli;
use ar_cli::commands::dispatch;
use ar_cli::figure;
use ar_plot::plot_run;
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
        assert!(
            !name.starts_with(".staging-"),
            "staging folder left: {name}"
        );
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
    let e = "fig4".parse::<figure::Figure>().unwrap_err();
    assert!(format!("{e}").contains("fig3, fig6, fig7"), "{e}");
    // On the command line clap refuses it before anything runs.
    let e = Cli::try_parse_from(["arsim", "figure", "fig4"])
        .map(|_| ())
        .unwrap_err();
    assert_eq!(e.kind(), clap::error::ErrorKind::InvalidValue, "{e}");
    assert!(!out.exists());
}

/// The exclusion figures' quick variants (a few seconds): every file written.
#[test]
fn quick_exclusion_figures() {
    let tmp = tempfile::tempdir().unwrap();
    for name in ["tasep", "shock"] {
        figure::figure(name.parse().unwrap(), tmp.path(), true).expect("figure");
        assert_picture(tmp.path(), name);
        for ext in ["csv", "svg"] {
            assert!(
                tmp.path().join(format!("{name}.{ext}")).exists(),
                "{name}.{ext}"
            );
        }
        let s: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(tmp.path().join(format!("{name}_summary.json"))).unwrap(),
        )
        .unwrap();
        assert_eq!(s["figure"], name);
    }
    no_temporaries(tmp.path());
}

/// The quick figures end to end (about a minute each in release):
/// `cargo test --release -p ar-cli --test figures -- --ignored`.
#[test]
#[ignore]
fn quick_figures() {
    let out = std::env::var_os("ARSIM_FIGURE_OUT").map(std::path::PathBuf::from);
    let tmp = tempfile::tempdir().unwrap();
    let out = out.unwrap_or_else(|| tmp.path().to_path_buf());
    let which = std::env::var("ARSIM_FIGURES").unwrap_or_else(|_| "fig3,fig6,fig7,dynamics".into());
    let full = std::env::var_os("ARSIM_FIGURE_FULL").is_some();
    for name in which.split(',') {
        figure::figure(name.parse().unwrap(), &out, !full).expect("figure");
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

/// Rows of a `structure_factor.csv`: checks the header and returns the numbers.
fn structure_factor_rows(dir: &Path, header: &str, m: usize) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(dir.join("structure_factor.csv")).expect("written");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(header));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse::<f64>().expect("number"))
                .collect()
        })
        .collect();
    assert_eq!(rows.len(), m, "one row per sine mode");
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), header.split(',').count());
        assert_eq!(r[0], (k + 1) as f64);
        assert!(r.iter().all(|v| v.is_finite()), "row {k}: {r:?}");
        assert!(r[1] > 0.0, "S(k) is a variance: {r:?}");
    }
    rows
}

#[test]
fn run_and_theory_write_structure_factors() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("tiny.toml");
    std::fs::write(&cfg, TINY_DIFFUSION).unwrap();
    let out = tmp.path().join("run");
    arsim(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let measured = structure_factor_rows(&out, "k,S,S_err,theory_S", 8);
    for r in &measured {
        assert!(r[2] > 0.0, "batch-means error: {r:?}");
    }
    let th = tmp.path().join("theory");
    arsim(&[
        "theory",
        cfg.to_str().unwrap(),
        "--out",
        th.to_str().unwrap(),
    ]);
    let theory = structure_factor_rows(&th, "k,S", 8);
    for (r, t) in measured.iter().zip(&theory) {
        assert_eq!(r[3], t[1], "the run's theory column is the theory folder's");
    }
    // The trace is basis independent: sum_k S(k) = sum_i C_ii.
    let text = std::fs::read_to_string(th.join("density.csv")).unwrap();
    let table = ar_plot::data::Table::parse(&text).unwrap();
    let col = if table.has("var") {
        "var"
    } else {
        "theory_var"
    };
    let trace: f64 = table.numbers(col).expect("variance column").iter().sum();
    let total: f64 = theory.iter().map(|r| r[1]).sum();
    assert!((total - trace).abs() < 1e-9 * trace, "{total} vs {trace}");

    // Trains: the passenger structure factor.
    let tcfg = tmp.path().join("tiny-train.toml");
    std::fs::write(&tcfg, TINY_TRAIN).unwrap();
    let tout = tmp.path().join("train");
    arsim(&[
        "run",
        tcfg.to_str().unwrap(),
        "--out",
        tout.to_str().unwrap(),
    ]);
    structure_factor_rows(&tout, "k,S,S_err,theory_S", 6);
}

/// The two-time theory the CLI writes for a train hybrid is `A^k C` of the exact hybrid
/// step: recomputed here by `k` plain products of the step map with the state covariance
/// (not the lag module's powering) and the dense delta method `J X J^T` (not the sparse
/// one), in the order asked, lag 0 included.
#[test]
fn train_hybrid_two_time_theory_is_a_k_c() {
    let cfg = ar_cli::config::parse(TINY_TRAIN).unwrap();
    let sys = cfg.resolve().unwrap();
    let asked = [10usize, 0, 1, 37];
    let th = ar_cli::theory::exact(&sys, &asked).expect("theory");
    let ar_core::system::System::Train(train) = &sys else {
        panic!("a train config")
    };
    let t = ar_theory::train::theory(train).unwrap();
    let step = t.step.as_ref().expect("a discrete hybrid has a step map");
    let m = sys.cells();
    let n = 2 * m;
    assert_eq!(
        th.lags.iter().map(|l| l.k).collect::<Vec<_>>(),
        asked,
        "in the order asked"
    );
    let jac = faer::Mat::from_fn(m, n, |i, j| {
        if j == i {
            -t.mean_v[i] / t.mean_n[i]
        } else if j == m + i {
            1.0 / t.mean_n[i]
        } else {
            0.0
        }
    });
    for lag in &th.lags {
        let mut x = t.cov_state.clone();
        for _ in 0..lag.k {
            x = &step.a * &x;
        }
        let v = &jac * &x * jac.transpose();
        let scale_d = (0..m).map(|i| x[(i, i)].abs()).fold(0.0, f64::max);
        let scale_v = (0..m).map(|i| v[(i, i)].abs()).fold(0.0, f64::max);
        let got_v = lag.velocity.as_ref().expect("velocities");
        for i in 0..m {
            for j in 0..m {
                let (d, w) = (lag.density[i * m + j], got_v[i * m + j]);
                assert!(
                    (d - x[(i, j)]).abs() <= 1e-10 * scale_d,
                    "lag {} density ({i},{j}): {d} vs {}",
                    lag.k,
                    x[(i, j)]
                );
                assert!(
                    (w - v[(i, j)]).abs() <= 1e-10 * scale_v,
                    "lag {} velocity ({i},{j}): {w} vs {}",
                    lag.k,
                    v[(i, j)]
                );
            }
        }
    }
    // Lag 0 is the static covariance the theory writes.
    let lag0_v = th.lags[1].velocity.as_ref().unwrap();
    let static_v = &th.velocity.as_ref().unwrap().cov;
    for (q, (&d, &c)) in th.lags[1].density.iter().zip(&th.cov).enumerate() {
        assert!((d - c).abs() <= 1e-9 * c.abs().max(1.0));
        assert!((lag0_v[q] - static_v[q]).abs() <= 1e-9 * static_v[q].abs().max(1e-12) + 1e-15);
    }
}

#[test]
fn the_dynamics_configs_measure_the_plotted_lags() {
    for s in figure::dynamics::configs() {
        let (cfg, _) = s.load().unwrap();
        for k in figure::dynamics::DIAGONAL_LAGS {
            assert!(cfg.measure.lags.contains(&k), "{}: lag {k}", s.file);
        }
    }
}

/// The `--` arguments of the README's first command (the first `cargo run` line).
fn readme_first_command(root: &Path) -> Vec<String> {
    let readme = std::fs::read_to_string(root.join("README.md")).expect("README.md");
    let line = readme
        .lines()
        .find(|l| l.starts_with("cargo run"))
        .expect("a cargo run line in the README");
    let (_, args) = line.split_once(" -- ").expect("arguments after --");
    args.split_whitespace().map(String::from).collect()
}

/// The SVG elements `<polyline ...>` of one stroke colour and width.
fn polylines(svg: &str, stroke: &str, width: u32) -> usize {
    let attrs = format!(r#"stroke="{stroke}" stroke-width="{width}""#);
    svg.split("<polyline")
        .filter(|p| p.starts_with(&format!(r#" fill="none" opacity="1" {attrs}"#)))
        .count()
}

#[test]
fn the_readme_first_command_prints_what_the_readme_says_and_draws_the_theory() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("first");
    let mut args = readme_first_command(&root);
    assert_eq!(args[0], "run", "{args:?}");
    let k = args.iter().position(|a| a == "--out").expect("--out");
    args[k + 1] = out.to_str().unwrap().into();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_arsim"))
        .args(&args)
        .current_dir(&root)
        .output()
        .expect("run arsim");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );

    // The agreement line the README quotes is the one the command prints.
    let printed = stdout
        .lines()
        .find(|l| l.starts_with("agreement with theory"))
        .expect("an agreement line");
    assert!(printed.ends_with(": agrees"), "{printed}");
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    assert!(
        readme.contains(printed),
        "README does not quote {printed:?}"
    );

    assert_picture(&out, "density");
    let svg = std::fs::read_to_string(out.join("density.svg")).unwrap();
    assert!(
        svg.contains("\ndiffusion-stochastic-hybrid.toml: seed 1, 2 replicas x "),
        "title with config, seed and steps"
    );
    // Panel (d): the rows either side of the interface and one inside the particles, the
    // theory as lines in the rows' colours (the orange row 10: two pieces either side of
    // its off-scale diagonal, no other orange line of width 2 in the figure).
    for row in ["\nj = 5 (i = j: ", "\nj = 10 (i = j: ", "\nj = 11 (i = j: "] {
        assert!(svg.contains(row), "legend {row:?}");
    }
    assert!(svg.contains("\nlines: theory\n"));
    assert_eq!(polylines(&svg, "#E67814", 2), 2);
    assert!(svg.contains("measured i &gt; j, theory i &lt; j"));

    // The theory covariance beside the measurement is the exact theory of the config.
    let th = tmp.path().join("theory");
    let cfg = root.join(&args[1]);
    arsim(&[
        "theory",
        cfg.to_str().unwrap(),
        "--out",
        th.to_str().unwrap(),
    ]);
    assert_eq!(
        std::fs::read(out.join("density_cov_theory.csv")).unwrap(),
        std::fs::read(th.join("density_cov.csv")).unwrap()
    );
}
