//! What a figure shows, as plain data: the colours, how a series is drawn, the x-y and
//! heat-map panels, and the number format of the tick labels. No drawing happens here: the
//! panels are drawn by `xy` and `heat`, and composed into PNG and SVG files by `draw`.

use plotters::style::RGBColor;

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

/// A tick label: plain decimals for moderate numbers, scientific otherwise.
pub fn tick(v: f64) -> String {
    tick_with(v, 0)
}

/// The label of a tick on an axis from `lo` to `hi`: [`tick`], with at least the decimals
/// that a tenth of the range needs, so that neighbouring ticks never read alike (1001.5
/// and 1002 on an axis from 997.5 to 1002.5, not 1002 twice).
pub fn axis_tick(v: f64, lo: f64, hi: f64) -> String {
    let step = (hi - lo).abs() / 10.0;
    let need = if step > 0.0 && step.is_finite() {
        (-step.log10().floor()).clamp(0.0, 6.0) as usize
    } else {
        0
    };
    tick_with(v, need)
}

fn tick_with(v: f64, min_decimals: usize) -> String {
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
    let decimals = ((3 - a.log10().floor() as i32).clamp(0, 6) as usize).max(min_decimals);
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
        assert_eq!(tick(1001.5), "1002");
        assert_eq!(axis_tick(1001.5, 997.5, 1002.5), "1001.5");
        assert_eq!(axis_tick(1002.0, 997.5, 1002.5), "1002");
        assert_eq!(axis_tick(0.30000000000000004, 0.0, 1.0), "0.3");
        assert_eq!(axis_tick(20632.4573, 0.0, 40000.0), "20632");
        assert_eq!(axis_tick(1.025, 0.99, 1.03), "1.025");
    }

    #[test]
    fn diverging_ends_and_middle() {
        assert_eq!(diverging(0.0), RGBColor(255, 255, 255));
        assert_eq!(diverging(1.0), RGBColor(180, 20, 40));
        assert_eq!(diverging(-2.0), RGBColor(49, 84, 170));
        assert_eq!(diverging(f64::NAN), RGBColor(255, 255, 255));
    }
}
