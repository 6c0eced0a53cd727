//! Drawing an [`XyPanel`]: axes, reference lines, series with error bars, and the legend
//! strip under the plotting area.

use super::font::FONT;
use super::panel::{axis_tick, Series, Style, XyPanel, C_REFERENCE};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

const LEGEND_ROW_H: u32 = 22;
/// Left edge of the legend entries (under the plotting area, past the y labels).
const LEGEND_X: i32 = 90;

/// A tick value that is zero up to round-off of the axis range (plotters' key points can be
/// `2.2e-16` for 0) is shown as 0.
fn snap(v: f64, lo: f64, hi: f64) -> f64 {
    if v.abs() < 1e-9 * lo.abs().max(hi.abs()) {
        0.0
    } else {
        v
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
        if used + w > width.saturating_sub(10) {
            rows.push(vec![]);
            used = LEGEND_X as u32;
        }
        used += w;
        rows.last_mut().expect("a row").push(e);
    }
    rows
}

pub(crate) fn draw_xy<DB: DrawingBackend>(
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
        .x_label_formatter(&|v| axis_tick(snap(*v, x0, x1), x0, x1))
        .y_label_formatter(&|v| axis_tick(snap(*v, y0, y1), y0, y1))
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
        let mut x = LEGEND_X;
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
