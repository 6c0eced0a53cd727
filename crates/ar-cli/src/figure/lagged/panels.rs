//! The panels of a lag figure, group by group ([`Panels`]), lettered on from `(a)`.

use super::system::{Point, Sys};
use super::{LagFigure, Panels};
use ar_plot::draw::{Panel, Series, Style, XyPanel, C_MEASURED, C_REFERENCE, C_THEORY};
use plotters::style::RGBColor;

/// The measured points of one system in one panel (the rows of `STEM.csv`).
pub(super) struct Plotted {
    /// Index into [`LagFigure::configs`].
    pub system: usize,
    /// The `panel` column.
    pub panel: String,
    pub points: Vec<Point>,
}

fn line(label: Option<&str>, (x, y): (Vec<f64>, Vec<f64>), style: Style, c: RGBColor) -> Series {
    let mut s = Series::new("", x, y, style, c);
    s.label = label.map(String::from);
    s
}

/// Measured points with error bars.
fn measured(label: impl Into<String>, x: Vec<f64>, pts: &[Point], c: RGBColor) -> Series {
    let y = pts.iter().map(|p| p.value).collect();
    Series::new(label.into(), x, y, Style::Points, c).with_err(pts.iter().map(|p| p.err).collect())
}

/// A panel with a zero line and an automatic y range.
fn panel(title: String, x_label: &str, y_label: String, series: Vec<Series>) -> XyPanel {
    XyPanel {
        title,
        x_label: x_label.into(),
        y_label,
        series,
        vlines: vec![],
        hlines: vec![(0.0, None)],
        x_range: None,
        y_range: None,
    }
}

/// The panels of `fig` over its `systems` (in the order of [`LagFigure::configs`]) and every
/// plotted measured point.
///
/// # Errors
/// A plotted lag that a system did not measure.
pub(super) fn draw(fig: &LagFigure, systems: &[Sys]) -> anyhow::Result<(Vec<Panel>, Vec<Plotted>)> {
    let q = fig.quantity.names();
    let (sym, norm, unit) = (q.symbol, q.norm, q.unit);
    let hybrid = &systems[1].ran.sys.layout().particle_cells;
    let sys0 = &systems[0].ran.sys;
    let m = sys0.cells();
    let run_lags = &systems[0].ran.opt.lags;
    let xlags: Vec<f64> = run_lags.iter().map(|&k| (k as f64).log10()).collect();
    let xr = Some((-0.1, xlags.last().copied().unwrap_or(3.0) + 0.1));
    let mut letters = ('a'..='z').map(|c| c.to_string());
    let mut letter = move || letters.next().expect("at most 26 panels");
    let (mut panels, mut all) = (vec![], vec![]);
    let mut plot = |system: usize, panel: String, points: Vec<Point>| {
        all.push(Plotted {
            system,
            panel,
            points,
        });
    };
    for group in fig.panels {
        match *group {
            Panels::Profile {
                lags,
                column,
                theory,
            } => {
                let (x_label, xs, range, interface) = fig.quantity.axis(m, sys0.dx(), hybrid.end);
                let (title, key, sub) = column.names();
                for &k in lags {
                    let mut series = vec![];
                    for (si, s) in systems.iter().enumerate() {
                        let pts = s.points((1..=m).map(|i| (k, i, column.j(i))))?;
                        let th = pts.iter().map(|p| p.theory).collect();
                        let label = (si == 0).then_some(theory);
                        series.push(line(label, (xs.clone(), th), Style::Line, s.color));
                        series.push(measured(s.label, xs.clone(), &pts, s.color));
                        plot(si, format!("{key}_k{k}"), pts);
                    }
                    let title = format!("({}) {title}, lag k = {k}", letter());
                    let y_label = format!("⟨δ{sym}ᵢ(t+k) δ{sym}{sub}(t)⟩{norm}");
                    let mut p = panel(title, x_label, y_label, series);
                    p.vlines = vec![interface];
                    p.x_range = Some(range);
                    panels.push(Panel::Xy(p));
                }
            }
            Panels::Auto { cells, theory } => {
                for &c in cells {
                    let mut series = vec![];
                    for (si, s) in systems.iter().enumerate() {
                        let pts = s.points(run_lags.iter().map(|&k| (k, c, c)))?;
                        let label = (si == 0).then_some(theory);
                        series.push(line(label, s.dense_line(c, c), Style::Line, s.color));
                        series.push(measured(s.label, xlags.clone(), &pts, s.color));
                        plot(si, format!("autocorrelation_{unit}{c}"), pts);
                    }
                    let region = if hybrid.contains(&(c - 1)) {
                        "particle region"
                    } else {
                        "continuum"
                    };
                    let title = format!("({}) {unit} {c} ({region}) vs lag", letter());
                    let y_label = format!("⟨δ{sym}_{c}(t+k) δ{sym}_{c}(t)⟩{norm}");
                    let mut p = panel(title, "log₁₀ k", y_label, series);
                    p.x_range = xr;
                    panels.push(Panel::Xy(p));
                }
            }
            Panels::Pair {
                pair: (pi, pj),
                systems: which,
            } => {
                for &si in which {
                    let s = &systems[si];
                    let reference = systems[0].dense_line(pi, pj);
                    let label = Some("particles theory (symmetric)");
                    let mut series = vec![line(label, reference, Style::Dashed, C_REFERENCE)];
                    for (n, (i, j), color) in [(0, (pi, pj), C_MEASURED), (1, (pj, pi), C_THEORY)] {
                        let pts = s.points(run_lags.iter().map(|&k| (k, i, j)))?;
                        let label = (n == 0).then_some("lines: exact theory");
                        series.push(line(label, s.dense_line(i, j), Style::Line, color));
                        let name = format!("({i}, {j}) measured");
                        series.push(measured(name, xlags.clone(), &pts, color));
                        plot(si, format!("interface_{i}_{j}"), pts);
                    }
                    let (letter, label) = (letter(), s.label);
                    let title =
                        format!("({letter}) {label}: (i, j) = ({pi}, {pj}) vs ({pj}, {pi})");
                    let y_label = format!("⟨δ{sym}ᵢ(t+k) δ{sym}ⱼ(t)⟩{norm}");
                    let mut p = panel(title, "log₁₀ k", y_label, series);
                    p.x_range = xr;
                    panels.push(Panel::Xy(p));
                }
            }
        }
    }
    Ok((panels, all))
}
