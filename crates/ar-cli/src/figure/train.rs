//! Figures 6 and 7 of the article: equal-time velocity correlations `<dv_i dv_j>` of the
//! train-model hybrids, rows `j = 6` and `j = 15` (1-based), as functions of the train `i`.
//!
//! Both figures use 20 trains, `tau = 1`, particle trains 1..10, the interface between
//! trains 10 and 11, the explicit continuum on 11..20 and `dt = dt_max/20 = 0.05 tau`, in
//! two cases (platforms chosen so the long-range correlations stand out):
//!
//! - **velocity gradient only**: 100 passengers on both platforms, velocities -1 and +1;
//! - **density and velocity gradients**: 50 and 150 passengers, velocities -1 and +1.
//!
//! - **Figure 6** (`fig6.{png,svg}`): the stochastic hybrid, (a, b) velocity gradient,
//!   (c, d) density and velocity gradients (the article's figure 6 is the latter case);
//!   solid: the exact discrete-time theory of this hybrid ([`ar_theory::train::theory`]);
//!   dashed: the linear-noise theory of the all-particle system
//!   ([`ar_theory::train::linear_noise`]), which a correct stochastic hybrid reproduces.
//! - **Figure 7** (`fig7.{png,svg}`): the deterministic hybrid, same panels as the article;
//!   solid: its own exact theory; dashed: the all-particle theory of figure 6, for
//!   comparison (the deterministic continuum roughly halves the amplitude).
//!
//! Each figure also writes one CSV per case (`fig6_velocity_gradient.csv`, ...:
//! `train,region,cov_j6,cov_j6_err,theory_j6[,compare_j6],cov_j15,...`) and
//! `figN_summary.json` (per panel: largest |z| against theory, the fitted amplitude ratio
//! measured/theory and, for figure 7, theory/full theory).

use super::{shipped, Ran, Shipped};
use crate::config::System;
use crate::output::write_atomic;
use anyhow::{anyhow, Context};
use ar_plot::draw::{Figure, Panel, Series, Style, XyPanel, C_MEASURED, C_THEORY, C_THEORY2};
use ar_theory::train::{linear_noise, theory as exact_theory, TrainMoments};
use serde_json::json;
use std::fmt::Write as _;
use std::path::Path;

const QUICK: u64 = 3_000_000;
const FIG6_V: Shipped = shipped!("fig6-velocity-gradient.toml", QUICK);
const FIG6_DV: Shipped = shipped!("fig6-density-velocity-gradient.toml", QUICK);
const FIG7_V: Shipped = shipped!("fig7-velocity-gradient.toml", QUICK);
const FIG7_DV: Shipped = shipped!("fig7-density-velocity-gradient.toml", QUICK);

/// The rows of the article's figures (1-based).
pub const ROWS: [usize; 2] = [6, 15];

/// The shipped configs of Figures 6 and 7.
pub fn configs() -> [Shipped; 4] {
    [FIG6_V, FIG6_DV, FIG7_V, FIG7_DV]
}

/// Row `j` (1-based) of a theory's velocity covariance.
fn row(t: &TrainMoments, j: usize) -> Vec<f64> {
    (0..t.cov_v.nrows()).map(|i| t.cov_v[(i, j - 1)]).collect()
}

/// Least-squares amplitude `a` of `measured ~ a * theory`.
fn amplitude(measured: &[f64], theory: &[f64]) -> f64 {
    let num: f64 = measured.iter().zip(theory).map(|(m, t)| m * t).sum();
    let den: f64 = theory.iter().map(|t| t * t).sum();
    num / den
}

struct Case {
    key: &'static str,
    label: &'static str,
    ran: Ran,
    theory: TrainMoments,
    theory_label: &'static str,
    compare: Option<(TrainMoments, &'static str)>,
}

impl Case {
    fn measured(&self, j: usize) -> anyhow::Result<(Vec<f64>, Vec<f64>)> {
        let v = self
            .ran
            .res
            .velocity
            .as_ref()
            .ok_or_else(|| anyhow!("{}: no velocity statistics", self.key))?;
        let m = self.ran.sys.cells();
        let total = v.total();
        let val = (0..m).map(|i| total.cov(i, j - 1)).collect();
        let err = (0..m).map(|i| v.batch_error(|b| b.cov(i, j - 1))).collect();
        Ok((val, err))
    }

    fn panels(&self, first: char) -> anyhow::Result<Vec<XyPanel>> {
        let m = self.ran.sys.cells();
        let x: Vec<f64> = (1..=m).map(|i| i as f64).collect();
        let interface = self.ran.sys.layout().particle_cells.end as f64 + 0.5;
        let mut out = vec![];
        for (k, &j) in ROWS.iter().enumerate() {
            let (val, err) = self.measured(j)?;
            let mut series = vec![];
            if let Some((c, label)) = &self.compare {
                series.push(Series::new(
                    *label,
                    x.clone(),
                    row(c, j),
                    Style::Dashed,
                    C_THEORY2,
                ));
            }
            series.push(Series::new(
                self.theory_label,
                x.clone(),
                row(&self.theory, j),
                Style::Line,
                C_THEORY,
            ));
            series.push(
                Series::new(
                    "measured (batch-means errors)",
                    x.clone(),
                    val,
                    Style::Points,
                    C_MEASURED,
                )
                .with_err(err),
            );
            out.push(XyPanel {
                title: format!(
                    "({}) {}, j = {j}",
                    (first as u8 + k as u8) as char,
                    self.label
                ),
                x_label: "train i".into(),
                y_label: format!("⟨δvᵢ δvⱼ⟩, j = {j}"),
                series,
                vlines: vec![interface],
                hlines: vec![(0.0, None)],
                x_range: Some((0.5, m as f64 + 0.5)),
                y_range: None,
            });
        }
        Ok(out)
    }

    fn csv(&self) -> anyhow::Result<String> {
        let m = self.ran.sys.cells();
        let part = &self.ran.sys.layout().particle_cells;
        let mut s = String::from("train,region");
        let mut cols = vec![];
        for &j in &ROWS {
            write!(s, ",cov_j{j},cov_j{j}_err,theory_j{j}").expect("write to string");
            if self.compare.is_some() {
                write!(s, ",compare_j{j}").expect("write to string");
            }
            let (v, e) = self.measured(j)?;
            cols.push((
                v,
                e,
                row(&self.theory, j),
                self.compare.as_ref().map(|(c, _)| row(c, j)),
            ));
        }
        s.push('\n');
        for i in 0..m {
            write!(
                s,
                "{},{}",
                i + 1,
                if part.contains(&i) {
                    "particle"
                } else {
                    "continuum"
                }
            )
            .expect("write to string");
            for (v, e, t, c) in &cols {
                write!(s, ",{},{},{}", v[i], e[i], t[i]).expect("write to string");
                if let Some(c) = c {
                    write!(s, ",{}", c[i]).expect("write to string");
                }
            }
            s.push('\n');
        }
        Ok(s)
    }

    fn summary(&self) -> anyhow::Result<serde_json::Value> {
        let mut rows = serde_json::Map::new();
        for &j in &ROWS {
            let (v, e) = self.measured(j)?;
            let t = row(&self.theory, j);
            let z = v
                .iter()
                .zip(&e)
                .zip(&t)
                .map(|((v, e), t)| ((v - t) / e).abs())
                .fold(0.0f64, f64::max);
            let mut r = json!({
                "max_abs_z": z,
                "amplitude_measured_over_theory": amplitude(&v, &t),
                "theory_at_j": t[j - 1],
                "measured_at_j": v[j - 1],
                "error_at_j": e[j - 1],
            });
            if let Some((c, _)) = &self.compare {
                let full = row(c, j);
                r["amplitude_measured_over_full_theory"] = json!(amplitude(&v, &full));
                r["amplitude_theory_over_full_theory"] = json!(amplitude(&t, &full));
            }
            rows.insert(format!("j{j}"), r);
        }
        Ok(json!({
            "run": self.ran.json(),
            "theory": self.theory_label,
            "theory_residual": self.theory.residual,
            "invalid_velocity_samples": self.ran.res.invalid_samples,
            "rows": rows,
        }))
    }
}

fn train_sys(ran: &Ran) -> anyhow::Result<&ar_core::system::TrainSystem> {
    match &ran.sys {
        System::Train(t) => Ok(t),
        System::Diffusion(_) | System::Exclusion(_) => {
            Err(anyhow!("{} is not a train config", ran.shipped.file))
        }
    }
}

const FULL: &str = "linear-noise theory (all particles)";
const EXACT: &str = "exact hybrid theory";

/// Run one shipped config and pair it with its exact hybrid theory (solid) and the
/// all-particle linear-noise theory (dashed) — the same pair for both figures: the
/// stochastic hybrid should sit on both, the deterministic one only on its own.
fn case(key: &'static str, label: &'static str, s: Shipped, quick: bool) -> anyhow::Result<Case> {
    let ran = s.run(quick)?;
    let t = train_sys(&ran)?;
    let theory = exact_theory(t).with_context(|| format!("theory of {}", s.file))?;
    let full = linear_noise(t).with_context(|| format!("theory of {}", s.file))?;
    Ok(Case {
        key,
        label,
        ran,
        theory,
        theory_label: EXACT,
        compare: Some((full, FULL)),
    })
}

fn write(out: &Path, name: &str, title: String, cases: &[Case], quick: bool) -> anyhow::Result<()> {
    let mut panels = vec![];
    let mut texts = vec![];
    let mut summary =
        json!({ "figure": name, "variant": if quick { "quick" } else { "full" }, "cases": {} });
    for (k, c) in cases.iter().enumerate() {
        panels.extend(
            c.panels(if k == 0 { 'a' } else { 'c' })?
                .into_iter()
                .map(Panel::Xy),
        );
        texts.push((format!("{name}_{}.csv", c.key), c.csv()?));
        summary["cases"][c.key] = c.summary()?;
    }
    let mut fig = Figure::new(Some(title), 2, panels);
    fig.panel_size = (640, 500);
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    for (file, text) in &texts {
        write_atomic(&out.join(file), text.as_bytes())?;
    }
    fig.save(out, name)?;
    write_atomic(
        &out.join(format!("{name}_summary.json")),
        (serde_json::to_string_pretty(&summary)? + "\n").as_bytes(),
    )?;
    for c in cases {
        let s = &summary["cases"][c.key]["rows"];
        for j in ROWS {
            let r = &s[format!("j{j}")];
            let full = r
                .get("amplitude_measured_over_full_theory")
                .and_then(|v| v.as_f64());
            println!(
                "  {:<26} j = {j:>2}: amplitude measured/theory {:.3}{}, max |z| {:.1}",
                c.key,
                r["amplitude_measured_over_theory"]
                    .as_f64()
                    .unwrap_or(f64::NAN),
                full.map(|f| format!(", measured/full theory {f:.3}"))
                    .unwrap_or_default(),
                r["max_abs_z"].as_f64().unwrap_or(f64::NAN),
            );
        }
    }
    Ok(())
}

/// Figure 6: the stochastic train hybrid (see the module page).
///
/// # Errors
/// A run, theory or write failure.
pub fn fig6(out: &Path, quick: bool) -> anyhow::Result<()> {
    let cases = [
        case("velocity_gradient", "velocity gradient", FIG6_V, quick)?,
        case(
            "density_velocity_gradient",
            "density + velocity gradients",
            FIG6_DV,
            quick,
        )?,
    ];
    let v = if quick { "quick" } else { "full" };
    write(
        out,
        "fig6",
        format!("Figure 6: stochastic train hybrid, velocity correlations ({v} run)"),
        &cases,
        quick,
    )
}

/// Figure 7: the deterministic train hybrid (see the module page).
///
/// # Errors
/// A run, theory or write failure.
pub fn fig7(out: &Path, quick: bool) -> anyhow::Result<()> {
    let cases = [
        case("velocity_gradient", "velocity gradient", FIG7_V, quick)?,
        case(
            "density_velocity_gradient",
            "density + velocity gradients",
            FIG7_DV,
            quick,
        )?,
    ];
    let v = if quick { "quick" } else { "full" };
    write(
        out,
        "fig7",
        format!("Figure 7: deterministic train hybrid, velocity correlations ({v} run)"),
        &cases,
        quick,
    )
}
