//! Drawing a [`HeatPanel`]: the matrix, row 1 at the top, and a diverging colour bar.

use super::font::FONT;
use super::panel::{diverging, tick, HeatPanel};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The most squares drawn along a side.
const MAX_SIDE: usize = 200;

pub(crate) fn draw_heat<DB: DrawingBackend>(
    p: &HeatPanel,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (w, _) = area.dim_in_pixel();
    let (main, bar) = area.split_horizontally(w.saturating_sub(120));
    let n = p.n.max(1);
    let largest = p
        .data
        .iter()
        .filter(|v| v.is_finite())
        .fold(0.0f64, |a, v| a.max(v.abs()));
    let vmax = p.scale.filter(|s| *s > 0.0).unwrap_or(largest);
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
    // Beyond MAX_SIDE cells a side, each drawn square is the mean of a `b x b` block of
    // entries (the picture cannot show more, and a million SVG rectangles weigh 90 MB).
    let b = n.div_ceil(MAX_SIDE);
    let blocks = n.div_ceil(b);
    let block = |bi: usize, bj: usize| {
        let (mut sum, mut count) = (0.0, 0usize);
        for i in bi * b..((bi + 1) * b).min(n) {
            for j in bj * b..((bj + 1) * b).min(n) {
                let v = p.data.get(i * n + j).copied().unwrap_or(f64::NAN);
                if v.is_finite() {
                    sum += v;
                    count += 1;
                }
            }
        }
        if count > 0 {
            sum / count as f64
        } else {
            f64::NAN
        }
    };
    chart.draw_series((0..blocks).flat_map(|bi| {
        (0..blocks).map(move |bj| {
            let v = block(bi, bj);
            let x0 = (bj * b) as f64 + 0.5;
            let x1 = (((bj + 1) * b).min(n)) as f64 + 0.5;
            let y0 = -((bi * b) as f64 + 0.5);
            let y1 = -((((bi + 1) * b).min(n)) as f64 + 0.5);
            Rectangle::new([(x0, y1), (x1, y0)], diverging(v / vmax).filled())
        })
    }))?;
    // Colour bar: the strip on the left third, its labels drawn beside it (inside the
    // chart, so they are never clipped by a label area).
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(44)
        .margin_bottom(54)
        .margin_right(4)
        .build_cartesian_2d(0.0..1.0, -vmax..vmax)?;
    let steps = 100;
    cb.draw_series((0..steps).map(|k| {
        let a = -vmax + 2.0 * vmax * k as f64 / steps as f64;
        let b = a + 2.0 * vmax / steps as f64;
        Rectangle::new(
            [(0.0, a), (0.25, b)],
            diverging((a + b) / 2.0 / vmax).filled(),
        )
    }))?;
    cb.draw_series(std::iter::once(Rectangle::new(
        [(0.0, -vmax), (0.25, vmax)],
        BLACK.stroke_width(1),
    )))?;
    let label = TextStyle::from((FONT, 12).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    cb.draw_series([-1.0, -0.5, 0.0, 0.5, 1.0].into_iter().map(|f: f64| {
        let v = f * vmax;
        EmptyElement::at((0.25, v))
            + PathElement::new(vec![(0, 0), (4, 0)], BLACK.stroke_width(1))
            + Text::new(tick(v), (7, 0), label.clone())
    }))?;
    Ok(())
}
