//! Shared plotting helpers: the embedded font, line/point panels with error bars, heat maps
//! with a colour bar, and one [`Figure`] type that renders the same drawing to PNG and SVG.
//!
//! A figure is plain data (panels of series), drawn by one backend-generic routine, so the
//! PNG and the SVG of a figure always show the same thing. Legends are drawn in a strip
//! under each panel rather than inside it, so they never hide data.

use crate::output::write_atomic;
use anyhow::{anyhow, bail, Context};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The font family every figure uses: DejaVu Sans Mono, embedded in the binary (no system
/// font libraries are needed).
pub const FONT: &str = "DejaVu Sans Mono";

static FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSansMono.ttf");

/// Register the embedded font with plotters (once per process; later calls are free).
///
/// # Errors
/// If the embedded font cannot be parsed (it always can: this is a build-time asset).
pub fn setup_font() -> anyhow::Result<()> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        bail!("the embedded font {FONT} could not be parsed")
    }
}

/// Measured points (blue).
pub const C_MEASURED: RGBColor = RGBColor(31, 89, 166);
/// The main theory line (red).
pub const C_THEORY: RGBColor = RGBColor(200, 40, 30);
/// A second, comparison theory line (green).
pub const C_THEORY2: RGBColor = RGBColor(30, 140, 60);
/// A second measured series (orange).
pub const C_MEASURED2: RGBColor = RGBColor(230, 120, 20);
/// Reference lines (grey).
pub const C_REFERENCE: RGBColor = RGBColor(90, 90, 90);

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// A solid line through the points.
    Line,
    /// A dashed line through the points.
    Dashed,
    /// Filled circles, with error bars when the series has errors.
    Points,
    /// Filled circles joined by a thin line, with error bars when present.
    PointsLine,
}

/// One series of an x-y panel.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text (`None`: not in the legend).
    pub label: Option<String>,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates (non-finite values are skipped).
    pub y: Vec<f64>,
    /// Standard errors of `y` (drawn as +-1 error bars; non-finite entries are skipped).
    pub err: Option<Vec<f64>>,
    /// How to draw it.
    pub style: Style,
    /// Its colour.
    pub color: RGBColor,
}

impl Series {
    /// A series without errors.
    pub fn new(
        label: impl Into<String>,
        x: Vec<f64>,
        y: Vec<f64>,
        style: Style,
        color: RGBColor,
    ) -> Self {
        Self {
            label: Some(label.into()),
            x,
            y,
            err: None,
            style,
            color,
        }
    }

    /// The same series with error bars.
    pub fn with_err(mut self, err: Vec<f64>) -> Self {
        self.err = Some(err);
        self
    }

    fn points(&self) -> Vec<(f64, f64)> {
        self.x
            .iter()
            .zip(&self.y)
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .map(|(x, y)| (*x, *y))
            .collect()
    }

    /// The y extent including error bars.
    fn extent(&self) -> Option<(f64, f64)> {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for (i, y) in self.y.iter().enumerate() {
            if !y.is_finite() {
                continue;
            }
            let e = self
                .err
                .as_ref()
                .map(|e| e[i])
                .filter(|e| e.is_finite())
                .unwrap_or(0.0);
            lo = lo.min(y - e);
            hi = hi.max(y + e);
        }
        (lo <= hi).then_some((lo, hi))
    }
}

/// An x-y panel: series, reference lines, axis labels.
#[derive(Debug, Clone, Default)]
pub struct XyPanel {
    /// Title above the panel.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// The series, drawn in order (later ones on top).
    pub series: Vec<Series>,
    /// Dashed vertical lines at these x (interfaces).
    pub vlines: Vec<f64>,
    /// Solid grey horizontal lines at these y (reference values).
    pub hlines: Vec<(f64, Option<String>)>,
    /// Fixed x range (default: the data, padded).
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range (default: the data and reference lines, padded).
    pub y_range: Option<(f64, f64)>,
}

/// A heat map of a square matrix, row 1 at the top, with a colour bar. The colour scale is
/// diverging (blue, white, red) and symmetric about zero.
#[derive(Debug, Clone)]
pub struct HeatPanel {
    /// Title above the panel.
    pub title: String,
    /// Matrix size.
    pub n: usize,
    /// Row-major `n x n` values.
    pub data: Vec<f64>,
    /// Axis label (for example `cell`).
    pub axis: String,
}

/// A panel of a figure.
#[derive(Debug, Clone)]
pub enum Panel {
    /// Lines and points.
    Xy(XyPanel),
    /// A matrix.
    Heat(HeatPanel),
}

/// A grid of panels with an optional overall title, rendered to PNG and SVG.
#[derive(Debug, Clone)]
pub struct Figure {
    /// Title over the whole figure.
    pub title: Option<String>,
    /// Panels, filled row by row.
    pub panels: Vec<Panel>,
    /// Panels per row.
    pub cols: usize,
    /// Size of one panel in pixels (width, height), legend strip included.
    pub panel_size: (u32, u32),
}

const TITLE_H: u32 = 40;
const LEGEND_ROW_H: u32 = 22;

impl Figure {
    /// A figure of `panels`, `cols` per row, 640 x 480 pixels each.
    pub fn new(title: Option<String>, cols: usize, panels: Vec<Panel>) -> Self {
        Self {
            title,
            panels,
            cols: cols.max(1),
            panel_size: (640, 480),
        }
    }

    /// Total size in pixels.
    pub fn size(&self) -> (u32, u32) {
        let rows = self.panels.len().div_ceil(self.cols) as u32;
        let (w, h) = self.panel_size;
        let title = if self.title.is_some() { TITLE_H } else { 0 };
        (w * self.cols as u32, h * rows + title)
    }

    /// The figure as an SVG document.
    ///
    /// # Errors
    /// A drawing failure.
    pub fn svg(&self) -> anyhow::Result<String> {
        setup_font()?;
        let mut s = String::new();
        {
            let root = SVGBackend::with_string(&mut s, self.size()).into_drawing_area();
            self.draw_on(&root)?;
            root.present().map_err(|e| anyhow!("svg: {e}"))?;
        }
        Ok(s)
    }

    /// Write `STEM.png` and `STEM.svg` into `dir` (each through a temporary name and a
    /// rename, so no truncated file is ever left) and return their paths.
    ///
    /// # Errors
    /// A drawing or file-system failure.
    pub fn save(&self, dir: &Path, stem: &str) -> anyhow::Result<[PathBuf; 2]> {
        setup_font()?;
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let svg_path = dir.join(format!("{stem}.svg"));
        write_atomic(&svg_path, self.svg()?.as_bytes())?;
        let png_path = dir.join(format!("{stem}.png"));
        // The bitmap encoder picks the format from the extension: keep `.png` last.
        let tmp = dir.join(format!(".{stem}.tmp-{}.png", std::process::id()));
        {
            let root = BitMapBackend::new(&tmp, self.size()).into_drawing_area();
            self.draw_on(&root)?;
            root.present()
                .map_err(|e| anyhow!("png {}: {e}", tmp.display()))?;
        }
        std::fs::rename(&tmp, &png_path)
            .with_context(|| format!("renaming into {}", png_path.display()))?;
        Ok([png_path, svg_path])
    }

    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> anyhow::Result<()> {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing: {e}");
        root.fill(&WHITE).map_err(err)?;
        let body = match &self.title {
            Some(t) => root.titled(t, (FONT, 22)).map_err(err)?,
            None => root.clone(),
        };
        let rows = self.panels.len().div_ceil(self.cols);
        let areas = body.split_evenly((rows, self.cols));
        for (p, a) in self.panels.iter().zip(&areas) {
            match p {
                Panel::Xy(x) => draw_xy(x, a).map_err(err)?,
                Panel::Heat(h) => draw_heat(h, a).map_err(err)?,
            }
        }
        Ok(())
    }
}

/// A tick label: plain decimals for moderate numbers, scientific otherwise.
pub fn tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" {
            "0".into()
        } else {
            s.to_string()
        }
    }
}

fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span <= 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
        let d = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
        return (lo - d, hi + d);
    }
    (lo - frac * span, hi + frac * span)
}

fn xy_ranges(p: &XyPanel) -> ((f64, f64), (f64, f64)) {
    let x = p.x_range.unwrap_or_else(|| {
        let xs = p
            .series
            .iter()
            .flat_map(|s| s.x.iter().copied())
            .filter(|v| v.is_finite());
        let (lo, hi) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        padded(lo, hi, 0.04)
    });
    let y = p.y_range.unwrap_or_else(|| {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (a, b) in p.series.iter().filter_map(Series::extent) {
            lo = lo.min(a);
            hi = hi.max(b);
        }
        for (h, _) in &p.hlines {
            lo = lo.min(*h);
            hi = hi.max(*h);
        }
        padded(lo, hi, 0.08)
    });
    (x, y)
}

/// Legend entries, wrapped into rows that fit `width` pixels.
fn legend_rows(p: &XyPanel, width: u32) -> Vec<Vec<(String, Option<Style>, RGBColor)>> {
    let mut entries: Vec<(String, Option<Style>, RGBColor)> = p
        .series
        .iter()
        .filter_map(|s| s.label.clone().map(|l| (l, Some(s.style), s.color)))
        .collect();
    for (_, l) in &p.hlines {
        if let Some(l) = l {
            entries.push((l.clone(), Some(Style::Line), C_REFERENCE));
        }
    }
    if !p.vlines.is_empty() {
        entries.push(("interface".into(), None, BLACK));
    }
    let mut rows: Vec<Vec<_>> = vec![];
    let mut used = width; // force a new row for the first entry
    for e in entries {
        let w = 40 + 8 * e.0.chars().count() as u32 + 18;
        if used + w > width.saturating_sub(20) {
            rows.push(vec![]);
            used = 0;
        }
        used += w;
        rows.last_mut().expect("a row").push(e);
    }
    rows
}

fn draw_xy<DB: DrawingBackend>(
    p: &XyPanel,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (w, h) = area.dim_in_pixel();
    let legend = legend_rows(p, w);
    let legend_h = legend.len() as u32 * LEGEND_ROW_H + 6;
    let (upper, lower) = area.split_vertically(h.saturating_sub(legend_h));
    let ((x0, x1), (y0, y1)) = xy_ranges(p);
    let mut chart = ChartBuilder::on(&upper)
        .caption(&p.title, (FONT, 17))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(78)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 15))
        .bold_line_style(RGBColor(225, 225, 225))
        .light_line_style(RGBColor(244, 244, 244))
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .draw()?;
    for (y, _) in &p.hlines {
        chart.draw_series(LineSeries::new(
            [(x0, *y), (x1, *y)],
            C_REFERENCE.stroke_width(2),
        ))?;
    }
    for x in &p.vlines {
        chart.draw_series(DashedLineSeries::new(
            [(*x, y0), (*x, y1)],
            8,
            6,
            BLACK.stroke_width(2),
        ))?;
    }
    for s in &p.series {
        let pts = s.points();
        match s.style {
            Style::Line => {
                chart.draw_series(LineSeries::new(pts, s.color.stroke_width(2)))?;
            }
            Style::Dashed => {
                chart.draw_series(DashedLineSeries::new(pts, 7, 5, s.color.stroke_width(2)))?;
            }
            Style::Points | Style::PointsLine => {
                if s.style == Style::PointsLine {
                    chart.draw_series(LineSeries::new(
                        pts.clone(),
                        s.color.mix(0.5).stroke_width(1),
                    ))?;
                }
                if let Some(err) = &s.err {
                    let bars = s.x.iter().zip(&s.y).zip(err).filter(|((x, y), e)| {
                        x.is_finite() && y.is_finite() && e.is_finite() && **e > 0.0
                    });
                    let style = s.color.stroke_width(1);
                    chart.draw_series(bars.flat_map(|((x, y), e)| {
                        let (lo, hi) = (y - e, y + e);
                        [
                            EmptyElement::at((*x, lo))
                                + PathElement::new(vec![(-4, 0), (4, 0)], style),
                            EmptyElement::at((*x, hi))
                                + PathElement::new(vec![(-4, 0), (4, 0)], style),
                        ]
                    }))?;
                    chart.draw_series(
                        s.x.iter()
                            .zip(&s.y)
                            .zip(err)
                            .filter(|((x, y), e)| {
                                x.is_finite() && y.is_finite() && e.is_finite() && **e > 0.0
                            })
                            .map(|((x, y), e)| {
                                PathElement::new(vec![(*x, y - e), (*x, y + e)], style)
                            }),
                    )?;
                }
                chart.draw_series(
                    pts.iter()
                        .map(|&(x, y)| Circle::new((x, y), 4, s.color.filled())),
                )?;
            }
        }
    }
    draw_legend(&lower, &legend)
}

fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    rows: &[Vec<(String, Option<Style>, RGBColor)>],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let text = TextStyle::from((FONT, 13).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    for (r, row) in rows.iter().enumerate() {
        let y = r as i32 * LEGEND_ROW_H as i32 + LEGEND_ROW_H as i32 / 2;
        let mut x = 90;
        for (label, style, color) in row {
            let c = *color;
            match style {
                Some(Style::Line) => area.draw(&PathElement::new(
                    vec![(x, y), (x + 30, y)],
                    c.stroke_width(2),
                ))?,
                Some(Style::Dashed) => {
                    area.draw(&PathElement::new(
                        vec![(x, y), (x + 11, y)],
                        c.stroke_width(2),
                    ))?;
                    area.draw(&PathElement::new(
                        vec![(x + 19, y), (x + 30, y)],
                        c.stroke_width(2),
                    ))?;
                }
                Some(Style::Points) | Some(Style::PointsLine) => {
                    area.draw(&PathElement::new(
                        vec![(x + 15, y - 7), (x + 15, y + 7)],
                        c.stroke_width(1),
                    ))?;
                    area.draw(&Circle::new((x + 15, y), 4, c.filled()))?;
                }
                None => {
                    area.draw(&PathElement::new(
                        vec![(x + 15, y - 9), (x + 15, y - 3)],
                        c.stroke_width(2),
                    ))?;
                    area.draw(&PathElement::new(
                        vec![(x + 15, y + 3), (x + 15, y + 9)],
                        c.stroke_width(2),
                    ))?;
                }
            }
            area.draw(&Text::new(label.clone(), (x + 38, y), text.clone()))?;
            x += 40 + 8 * label.chars().count() as i32 + 18;
        }
    }
    Ok(())
}

/// The diverging colour of `t` in `[-1, 1]`: blue, white, red.
pub fn diverging(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(-1.0, 1.0)
    } else {
        0.0
    };
    let (end, s) = if t < 0.0 {
        ((49.0, 84.0, 170.0), -t)
    } else {
        ((180.0, 20.0, 40.0), t)
    };
    let mix = |a: f64, b: f64| (a + (b - a) * s).round() as u8;
    RGBColor(mix(255.0, end.0), mix(255.0, end.1), mix(255.0, end.2))
}

fn draw_heat<DB: DrawingBackend>(
    p: &HeatPanel,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (w, _) = area.dim_in_pixel();
    let (main, bar) = area.split_horizontally(w.saturating_sub(120));
    let n = p.n.max(1);
    let vmax = p
        .data
        .iter()
        .filter(|v| v.is_finite())
        .fold(0.0f64, |a, v| a.max(v.abs()));
    let vmax = if vmax > 0.0 { vmax } else { 1.0 };
    let top = n as f64 + 0.5;
    // Row i (1-based) is drawn at y = -i, so row 1 is at the top and ticks read 5, 10, ...
    let mut chart = ChartBuilder::on(&main)
        .caption(&p.title, (FONT, 17))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(60)
        .build_cartesian_2d(0.5..top, -top..-0.5)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(format!("{} j", p.axis))
        .y_desc(format!("{} i", p.axis))
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 15))
        .x_label_formatter(&|v| format!("{}", v.round()))
        .y_label_formatter(&|v| format!("{}", (-v).round()))
        .draw()?;
    chart.draw_series((0..n).flat_map(|i| {
        (0..n).map(move |j| {
            let v = p.data.get(i * n + j).copied().unwrap_or(f64::NAN);
            let (x, y) = ((j + 1) as f64, -((i + 1) as f64));
            Rectangle::new(
                [(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)],
                diverging(v / vmax).filled(),
            )
        })
    }))?;
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(44)
        .margin_bottom(54)
        .margin_right(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, -vmax..vmax)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(7)
        .label_style((FONT, 12))
        .y_label_formatter(&|v| tick(*v))
        .draw()?;
    let steps = 100;
    cb.draw_series((0..steps).map(|k| {
        let a = -vmax + 2.0 * vmax * k as f64 / steps as f64;
        let b = a + 2.0 * vmax / steps as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            diverging((a + b) / 2.0 / vmax).filled(),
        )
    }))?;
    Ok(())
}
