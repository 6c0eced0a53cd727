//! `arsim advise CONFIG [--vary KEY=LIST ...] [--tolerance X] [--out DIR]`: for every
//! candidate design (the config with the `--vary` keys set to each combination of their
//! values) the exact theory's largest relative error of the mean and of the variance
//! against the pure-particle law, and a cost per unit of simulated time from a cost model
//! calibrated on the benches; writes `advice.csv` and prints the cheapest design within
//! the tolerance.
//!
//! - **Keys**: any config key, `section.key`; values are TOML scalars (`8`, `0.05`,
//!   `"reflux"` or just `reflux`). Setting `time.dt_fraction` drops `time.dt` and the other
//!   way round; setting `method.interface` drops `method.particle_cells`. Without `--vary`
//!   the candidates are `method.coupling = reflux, implicit-reflux` times
//!   `method.substeps = 1, 2, 4, 8, 16`.
//! - **Errors and cost**: [`ar_theory::advice`] (the exact theory against the
//!   pure-particle law, and the cost model calibrated on the benches).

use crate::config::{self, Config, ConfigError};
use crate::output::Files;
use ar_theory::advice::{assess, Assessment};
use std::path::{Path, PathBuf};

/// A `--vary KEY=LIST` option: the key and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Vary {
    /// `section.key`.
    pub key: String,
    /// The values, in order.
    pub values: Vec<toml::Value>,
}

/// Parse `KEY=V1,V2,...`.
///
/// # Errors
/// [`ConfigError`] naming the option if it has no `=`, no `section.key` or no value.
pub fn parse_vary(s: &str) -> Result<Vary, ConfigError> {
    let (key, list) = s
        .split_once('=')
        .ok_or_else(|| ConfigError(format!("--vary {s}: expected KEY=V1,V2,...")))?;
    let key = key.trim();
    if key.split('.').count() != 2 || key.split('.').any(str::is_empty) {
        return Err(ConfigError(format!(
            "--vary {s}: the key must be section.key, e.g. method.substeps"
        )));
    }
    let values: Vec<toml::Value> = split_top_level(list)
        .into_iter()
        .map(str::trim)
        .filter(|v| !v.is_empty())
        .map(scalar)
        .collect();
    if values.is_empty() {
        return Err(ConfigError(format!("--vary {s}: no values")));
    }
    Ok(Vary {
        key: key.to_string(),
        values,
    })
}

/// Split at the commas outside brackets (`1,2` is two values, `[3, 8],[5, 9]` two arrays).
fn split_top_level(s: &str) -> Vec<&str> {
    let (mut out, mut depth, mut start) = (Vec::new(), 0i32, 0);
    for (i, ch) in s.char_indices() {
        match ch {
            '[' => depth += 1,
            ']' => depth -= 1,
            ',' if depth == 0 => {
                out.push(&s[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push(&s[start..]);
    out
}

/// A TOML value from text (`8`, `0.05`, `true`, `[3, 8]`, `"reflux"`), else the text as a
/// string (so `reflux` needs no quotes).
fn scalar(v: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("v = {v}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(v.to_string()))
}

/// Text of a scalar for the table (strings without quotes).
fn show(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The default candidates: both refluxing couplings at `K = 1, 2, 4, 8, 16`.
fn default_vary() -> Vec<Vary> {
    vec![
        parse_vary("method.coupling=reflux,implicit-reflux").expect("valid"),
        parse_vary("method.substeps=1,2,4,8,16").expect("valid"),
    ]
}

/// `cfg` with `key` set to `value` (and a key it excludes removed).
///
/// # Errors
/// [`ConfigError`] if the result is not a valid config (the message names the key).
pub fn with_key(cfg: &Config, key: &str, value: &toml::Value) -> Result<Config, ConfigError> {
    let mut doc = toml::Value::try_from(cfg)
        .map_err(|e| ConfigError(format!("internal: config to TOML: {e}")))?;
    let (section, name) = key.split_once('.').expect("checked by parse_vary");
    let table = doc
        .get_mut(section)
        .and_then(|t| t.as_table_mut())
        .ok_or_else(|| ConfigError(format!("--vary {key}: no section [{section}]")))?;
    let excluded = match name {
        "dt" => Some("dt_fraction"),
        "dt_fraction" => Some("dt"),
        "interface" => Some("particle_cells"),
        "particle_cells" => Some("interface"),
        _ => None,
    };
    if let Some(x) = excluded {
        table.remove(x);
    }
    table.insert(name.to_string(), value.clone());
    let text = toml::to_string(&doc).map_err(|e| ConfigError(format!("internal: {e}")))?;
    config::parse(&text)
}

/// One row of the advice.
#[derive(Debug, Clone)]
pub struct Candidate {
    /// The varied keys' values, in the order of the `--vary` options.
    pub settings: Vec<String>,
    /// The assessment, or why there is none.
    pub outcome: Result<Assessment, String>,
}

/// Every combination of the values of `vary` applied to `cfg`, assessed.
pub fn candidates(cfg: &Config, vary: &[Vary]) -> Vec<Candidate> {
    let mut combos: Vec<Vec<usize>> = vec![vec![]];
    for v in vary {
        combos = combos
            .into_iter()
            .flat_map(|c| {
                (0..v.values.len()).map(move |j| {
                    let mut c = c.clone();
                    c.push(j);
                    c
                })
            })
            .collect();
    }
    combos
        .into_iter()
        .map(|combo| {
            let settings = combo
                .iter()
                .zip(vary)
                .map(|(&j, v)| show(&v.values[j]))
                .collect();
            let outcome = combo
                .iter()
                .zip(vary)
                .try_fold(cfg.clone(), |c, (&j, v)| with_key(&c, &v.key, &v.values[j]))
                .and_then(|c| c.resolve())
                .map_err(|e| e.0)
                .and_then(|sys| assess(&sys).map_err(|e| e.to_string()));
            Candidate { settings, outcome }
        })
        .collect()
}

/// The cheapest candidate whose mean and variance errors are both within `tolerance`.
pub fn cheapest(cands: &[Candidate], tolerance: f64) -> Option<&Candidate> {
    cands
        .iter()
        .filter(|c| {
            c.outcome
                .as_ref()
                .is_ok_and(|a| a.mean_error <= tolerance && a.var_error <= tolerance)
        })
        .min_by(|a, b| {
            let cost = |c: &Candidate| c.outcome.as_ref().map_or(f64::INFINITY, |a| a.cost);
            cost(a).total_cmp(&cost(b))
        })
}

/// `advice.csv`: the varied keys, then the assessment (empty fields and the reason in
/// `status` where there is none).
pub fn advice_csv(vary: &[Vary], cands: &[Candidate], tolerance: f64) -> String {
    let mut s = String::new();
    for v in vary {
        s += &v.key;
        s.push(',');
    }
    s += "status,mean_error,var_error,worst_cell,cost_ns_per_time,within_tolerance\n";
    for c in cands {
        for v in &c.settings {
            s += &csv_field(v);
            s.push(',');
        }
        match &c.outcome {
            Ok(a) => {
                let ok = a.mean_error <= tolerance && a.var_error <= tolerance;
                s += &format!(
                    "ok,{:e},{:e},{},{:e},{ok}\n",
                    a.mean_error, a.var_error, a.worst_cell, a.cost
                );
            }
            Err(e) => s += &format!("{},,,,,false\n", csv_field(e)),
        }
    }
    s
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\"").replace('\n', " "))
    } else {
        s.to_string()
    }
}

/// The `advise` command.
///
/// # Errors
/// [`ConfigError`] for an invalid config, `--vary` option or tolerance; write errors.
pub fn command(
    config: &Path,
    vary: &[String],
    tolerance: f64,
    out: Option<PathBuf>,
) -> anyhow::Result<()> {
    if !(tolerance.is_finite() && tolerance > 0.0) {
        return Err(ConfigError(format!("--tolerance {tolerance} must be positive")).into());
    }
    let (cfg, _) = crate::plan::load(config)?;
    let vary = if vary.is_empty() {
        default_vary()
    } else {
        vary.iter()
            .map(|s| parse_vary(s))
            .collect::<Result<Vec<_>, _>>()?
    };
    let cands = candidates(&cfg, &vary);
    let dir = out.unwrap_or_else(|| {
        let stem = config.file_stem().and_then(|s| s.to_str()).unwrap_or("run");
        PathBuf::from("out").join(format!("{stem}-advice"))
    });
    let mut files = Files(Vec::new());
    files.text("advice.csv", advice_csv(&vary, &cands, tolerance));
    files.write(&dir)?;
    let keys: Vec<&str> = vary.iter().map(|v| v.key.as_str()).collect();
    println!(
        "{}  mean err  var err  (cell)  cost ns/time",
        keys.join("  ")
    );
    for c in &cands {
        let set = c.settings.join("  ");
        match &c.outcome {
            Ok(a) => println!(
                "{set}  {:.2e}  {:.2e}  ({})  {:.3e}",
                a.mean_error, a.var_error, a.worst_cell, a.cost
            ),
            Err(e) => println!("{set}  -- {e}"),
        }
    }
    match cheapest(&cands, tolerance) {
        Some(c) => {
            let a = c.outcome.as_ref().expect("filtered");
            let set: Vec<String> = keys
                .iter()
                .zip(&c.settings)
                .map(|(k, v)| format!("{k} = {v}"))
                .collect();
            println!(
                "cheapest within tolerance {tolerance}: {} (mean error {:.2e}, variance error {:.2e} at cell {}, {:.3e} ns per unit time)",
                set.join(", "),
                a.mean_error,
                a.var_error,
                a.worst_cell,
                a.cost
            );
        }
        None => println!("no candidate is within tolerance {tolerance}"),
    }
    println!("advice written to {}", dir.join("advice.csv").display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::System;
    use ar_theory::advice::cost;

    const BASE: &str = r#"
[grid]
cells = 20
length = 1.0
[physics]
model = "diffusion"
diffusion = 1.0
left_density = 1000.0
right_density = 1000.0
[method]
particle = "lattice-walkers"
continuum = "stochastic"
scheme = "crank-nicolson"
interface = 10
coupling = "reflux"
substeps = 1
[time]
dt_fraction = 0.1
steps = 100
"#;

    #[test]
    fn vary_options_parse_and_refuse() {
        let v = parse_vary("method.substeps=1, 2,16").unwrap();
        assert_eq!(v.key, "method.substeps");
        assert_eq!(v.values.len(), 3);
        assert_eq!(show(&v.values[2]), "16");
        let v = parse_vary("method.coupling=implicit-reflux").unwrap();
        assert_eq!(
            v.values,
            vec![toml::Value::String("implicit-reflux".into())]
        );
        assert!(parse_vary("substeps=1")
            .unwrap_err()
            .0
            .contains("section.key"));
        assert!(parse_vary("method.substeps")
            .unwrap_err()
            .0
            .contains("KEY="));
        assert!(parse_vary("method.substeps=")
            .unwrap_err()
            .0
            .contains("no values"));
    }

    #[test]
    fn with_key_replaces_the_exclusive_partner() {
        let cfg = config::parse(BASE).unwrap();
        let c = with_key(&cfg, "time.dt", &toml::Value::Float(1e-4)).unwrap();
        assert_eq!((c.time.dt, c.time.dt_fraction), (Some(1e-4), None));
        let c = with_key(&cfg, "method.particle_cells", &scalar("[3, 8]")).unwrap();
        assert_eq!(
            (c.method.interface, c.method.particle_cells),
            (None, Some(vec![3, 8]))
        );
        let v = parse_vary("method.particle_cells=[1, 8],[3, 10]").unwrap();
        assert_eq!(v.values.len(), 2);
        let e = with_key(&cfg, "method.substepz", &scalar("2")).unwrap_err();
        assert!(e.0.contains("substepz"), "{}", e.0);
    }

    /// The cost model reproduces the hybrid-step benches it was calibrated on within 15 %.
    #[test]
    fn cost_model_matches_the_benches() {
        let per_step = |text: &str| {
            let System::Diffusion(d) = config::parse(text).unwrap().resolve().unwrap() else {
                panic!()
            };
            let k = d.layout.substeps as f64;
            cost(&System::Diffusion(d.clone())) * k * d.dt
        };
        let explicit = BASE
            .replace("crank-nicolson", "explicit")
            .replace("\"reflux\"", "\"particles-first\"")
            .replace("0.1", "0.05");
        let e = per_step(&explicit);
        assert!(
            (e / 341.0 - 1.0).abs() < 0.15,
            "explicit particles-first {e} ns"
        );
        let r = per_step(
            &BASE
                .replace("substeps = 1", "substeps = 4")
                .replace("0.1", "0.05"),
        );
        assert!((r / 1500.0 - 1.0).abs() < 0.15, "CN reflux K = 4 {r} ns");
    }

    /// The design study's verdict, as advice: at lambda_p = 0.05 and 1 % tolerance, reflux
    /// qualifies only at K = 1, implicit-reflux with the rounded handshake up to K = 11,
    /// and the cheapest is implicit-reflux at the largest K that qualifies.
    #[test]
    fn advice_for_the_study_setting() {
        let cfg =
            config::parse(&BASE.replace("[method]", "[method]\nhandshake = \"rounded\"")).unwrap();
        let vary = vec![
            parse_vary("method.coupling=reflux,implicit-reflux").unwrap(),
            parse_vary("method.substeps=1,4,8,11,12,16").unwrap(),
            parse_vary("method.scheme=crank-nicolson,explicit").unwrap(),
        ];
        let cands = candidates(&cfg, &vary);
        assert_eq!(cands.len(), 24);
        let find = |c: &str, k: &str, s: &str| {
            cands
                .iter()
                .find(|x| x.settings == [c, k, s])
                .unwrap()
                .outcome
                .clone()
        };
        let r8 = find("reflux", "8", "crank-nicolson").unwrap();
        let i8 = find("implicit-reflux", "8", "crank-nicolson").unwrap();
        assert!(r8.var_error > 0.3 && i8.var_error < 0.002 && i8.mean_error < 1e-12);
        assert_eq!(r8.worst_cell, 11);
        // The explicit scheme beyond lambda_c = 1/2 is refused with its key.
        let e = find("reflux", "16", "explicit").unwrap_err();
        assert!(e.contains("time.dt") || e.contains("dt_fraction"), "{e}");
        let best = cheapest(&cands, 0.01).unwrap();
        assert_eq!(best.settings, ["implicit-reflux", "11", "crank-nicolson"]);
        let csv = advice_csv(&vary, &cands, 0.01);
        assert_eq!(csv.lines().count(), 25);
        assert!(csv.starts_with("method.coupling,method.substeps,method.scheme,status,"));
    }
}
