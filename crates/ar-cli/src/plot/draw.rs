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
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

pub use super::heat::diverging;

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

    pub(crate) fn points(&self) -> Vec<(f64, f64)> {
        self.x
            .iter()
            .zip(&self.y)
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .map(|(x, y)| (*x, *y))
            .collect()
    }

    /// The y extent including error bars.
    pub(crate) fn extent(&self) -> Option<(f64, f64)> {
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
    /// Colour scale: `|value| = scale` is full colour (default: the largest `|value|`);
    /// larger values saturate.
    pub scale: Option<f64>,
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
                Panel::Xy(x) => super::xy::draw_xy(x, a).map_err(err)?,
                Panel::Heat(h) => super::heat::draw_heat(h, a).map_err(err)?,
            }
        }
        Ok(())
    }
}

/// A tick label: plain decimals for moderate numbers, scientific otherwise.
pub fn tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || !a.is_finite() {
        return if a == 0.0 { "0".into() } else { format!("{v}") };
    }
    if !(1e-3..1e6).contains(&a) {
        // Scientific, mantissa trimmed: 4e-4, 3.5e-4, 1.25e6.
        let s = format!("{v:.2e}");
        let (mant, exp) = s.split_once('e').unwrap_or((&s, "0"));
        let mant = if mant.contains('.') {
            mant.trim_end_matches('0').trim_end_matches('.')
        } else {
            mant
        };
        return format!("{mant}e{exp}");
    }
    // About four significant digits, trailing zeros dropped.
    let decimals = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        &s
    };
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_short() {
        assert_eq!(tick(0.0), "0");
        assert_eq!(tick(1.05), "1.05");
        assert_eq!(tick(-0.5), "-0.5");
        assert_eq!(tick(20632.4573), "20632");
        assert_eq!(tick(0.985), "0.985");
        assert_eq!(tick(4e-4), "4e-4");
        assert_eq!(tick(3.5e-4), "3.5e-4");
        assert_eq!(tick(1000.0), "1000");
    }

    #[test]
    fn diverging_ends_and_middle() {
        assert_eq!(diverging(0.0), RGBColor(255, 255, 255));
        assert_eq!(diverging(1.0), RGBColor(180, 20, 40));
        assert_eq!(diverging(-2.0), RGBColor(49, 84, 170));
        assert_eq!(diverging(f64::NAN), RGBColor(255, 255, 255));
    }
}
