//! Draw `docs/scaling.svg` from the CSV files of `scripts/scaling.sh`:
//!
//!     cargo run --release -p ar-benches --bin scaling_plot -- docs/scaling docs/scaling.svg
//!
//! Four log-log panels: the hybrid's cost per step and per sample against `M`
//! (`cells.csv`), per step against walkers per cell (`walkers.csv`), the Lyapunov solves'
//! wall time against `n` on 1 and 2 threads (`lyapunov.csv`), and `arsim theory`'s peak
//! memory against `M` beside its estimate (`theory.csv`). Lines join the fastest bursts;
//! the SVG is plain text written here (no plotting library).

use std::fmt::Write;
use std::path::Path;

/// A CSV file: header names and rows of fields.
struct Table {
    head: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    fn read(path: &Path) -> Option<Table> {
        let text = std::fs::read_to_string(path).ok()?;
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let head = lines.next()?.split(',').map(str::to_string).collect();
        let rows = lines
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect();
        Some(Table { head, rows })
    }

    fn col(&self, name: &str) -> usize {
        self.head
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }

    /// `(x, y)` of the rows where column `key` equals `value`.
    fn series(&self, key: &str, value: &str, x: &str, y: &str, scale: f64) -> Vec<(f64, f64)> {
        let (k, xi, yi) = (self.col(key), self.col(x), self.col(y));
        self.rows
            .iter()
            .filter(|r| r[k] == value)
            .filter_map(|r| Some((r[xi].parse().ok()?, r[yi].parse::<f64>().ok()? * scale)))
            .collect()
    }
}

struct Line {
    label: String,
    color: &'static str,
    dashed: bool,
    points: Vec<(f64, f64)>,
}

fn line(label: &str, color: &'static str, dashed: bool, points: Vec<(f64, f64)>) -> Line {
    Line {
        label: label.to_string(),
        color,
        dashed,
        points,
    }
}

const W: f64 = 460.0;
const H: f64 = 320.0;

/// One log-log panel at `(ox, oy)`.
fn panel(svg: &mut String, ox: f64, oy: f64, title: &str, xl: &str, yl: &str, lines: &[Line]) {
    let pts = lines
        .iter()
        .flat_map(|l| l.points.iter())
        .filter(|p| p.0 > 0.0 && p.1 > 0.0);
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in pts {
        x0 = x0.min(x.log10());
        x1 = x1.max(x.log10());
        y0 = y0.min(y.log10());
        y1 = y1.max(y.log10());
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    let (x0, x1, y0, y1) = (
        x0.floor(),
        x1.ceil().max(x0.floor() + 1.0),
        y0.floor(),
        y1.ceil().max(y0.floor() + 1.0),
    );
    let (l, r, t, b) = (ox + 62.0, ox + W - 12.0, oy + 30.0, oy + H - 46.0);
    let px = |x: f64| l + (x.log10() - x0) / (x1 - x0) * (r - l);
    let py = |y: f64| b - (y.log10() - y0) / (y1 - y0) * (b - t);
    let _ = writeln!(
        svg,
        r#"<text x="{:.1}" y="{:.1}" font-size="13" font-weight="bold">{title}</text>"#,
        l,
        oy + 18.0
    );
    let _ = writeln!(
        svg,
        r#"<rect x="{l:.1}" y="{t:.1}" width="{:.1}" height="{:.1}" fill="none" stroke="black"/>"#,
        r - l,
        b - t
    );
    for d in x0 as i32..=x1 as i32 {
        let x = px(10f64.powi(d));
        let _ = writeln!(
            svg,
            r##"<line x1="{x:.1}" y1="{t:.1}" x2="{x:.1}" y2="{b:.1}" stroke="#ddd"/><text x="{x:.1}" y="{:.1}" font-size="11" text-anchor="middle">1e{d}</text>"##,
            b + 14.0
        );
    }
    for d in y0 as i32..=y1 as i32 {
        let y = py(10f64.powi(d));
        let _ = writeln!(
            svg,
            r##"<line x1="{l:.1}" y1="{y:.1}" x2="{r:.1}" y2="{y:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" font-size="11" text-anchor="end">1e{d}</text>"##,
            l - 4.0,
            y + 4.0
        );
    }
    let _ = writeln!(
        svg,
        r#"<text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle">{xl}</text>"#,
        (l + r) / 2.0,
        b + 32.0
    );
    let _ = writeln!(
        svg,
        r#"<text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle" transform="rotate(-90 {:.1} {:.1})">{yl}</text>"#,
        ox + 14.0,
        (t + b) / 2.0,
        ox + 14.0,
        (t + b) / 2.0
    );
    for (i, ln) in lines.iter().enumerate() {
        let mut p: Vec<(f64, f64)> = ln
            .points
            .iter()
            .copied()
            .filter(|p| p.0 > 0.0 && p.1 > 0.0)
            .collect();
        p.sort_by(|a, b| a.0.total_cmp(&b.0));
        if p.is_empty() {
            continue;
        }
        let path: Vec<String> = p
            .iter()
            .map(|&(x, y)| format!("{:.1},{:.1}", px(x), py(y)))
            .collect();
        let dash = if ln.dashed {
            r#" stroke-dasharray="5,3""#
        } else {
            ""
        };
        let _ = writeln!(
            svg,
            r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="1.8"{dash}/>"#,
            path.join(" "),
            ln.color
        );
        for &(x, y) in &p {
            let _ = writeln!(
                svg,
                r#"<circle cx="{:.1}" cy="{:.1}" r="2.5" fill="{}"/>"#,
                px(x),
                py(y),
                ln.color
            );
        }
        let ly = t + 14.0 + 14.0 * i as f64;
        let _ = writeln!(
            svg,
            r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{}" stroke-width="1.8"{dash}/><text x="{:.1}" y="{:.1}" font-size="11">{}</text>"#,
            l + 8.0,
            ly - 4.0,
            l + 28.0,
            ly - 4.0,
            ln.color,
            l + 32.0,
            ly,
            ln.label
        );
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let dir = Path::new(args.first().map_or("docs/scaling", String::as_str));
    let out = args.get(1).map_or("docs/scaling.svg", String::as_str);
    let mut svg = String::new();
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{}" height="{}" font-family="sans-serif">"#,
        2.0 * W,
        2.0 * H
    );
    let _ = writeln!(svg, r#"<rect width="100%" height="100%" fill="white"/>"#);
    if let Some(c) = Table::read(&dir.join("cells.csv")) {
        let us = 1e-3;
        panel(
            &mut svg,
            0.0,
            0.0,
            "Hybrid: cost against cells M (one thread)",
            "cells M",
            "microseconds",
            &[
                line(
                    "step, lattice (M/2 cells, 50/cell)",
                    "#1f77b4",
                    false,
                    c.series("kind", "lattice", "cells", "step_min_ns", us),
                ),
                line(
                    "step, Gaussian (0.22 M cells, 14/cell)",
                    "#d62728",
                    false,
                    c.series("kind", "gaussian", "cells", "step_min_ns", us),
                ),
                line(
                    "sample (covariance push), lattice",
                    "#1f77b4",
                    true,
                    c.series("kind", "lattice", "cells", "sample_min_ns", us),
                ),
                line(
                    "sample (covariance push), Gaussian",
                    "#d62728",
                    true,
                    c.series("kind", "gaussian", "cells", "sample_min_ns", us),
                ),
            ],
        );
    }
    if let Some(w) = Table::read(&dir.join("walkers.csv")) {
        let us = 1e-3;
        panel(
            &mut svg,
            W,
            0.0,
            "Hybrid at M = 100: cost against walkers per cell",
            "walkers per cell",
            "microseconds",
            &[
                line(
                    "step, lattice (50 cells)",
                    "#1f77b4",
                    false,
                    w.series("kind", "lattice", "per_cell", "step_min_ns", us),
                ),
                line(
                    "step, Gaussian (22 cells)",
                    "#d62728",
                    false,
                    w.series("kind", "gaussian", "per_cell", "step_min_ns", us),
                ),
                line(
                    "sample, lattice",
                    "#1f77b4",
                    true,
                    w.series("kind", "lattice", "per_cell", "sample_min_ns", us),
                ),
            ],
        );
    }
    if let Some(l) = Table::read(&dir.join("lyapunov.csv")) {
        let pick = |path: &str, threads: &str| -> Vec<(f64, f64)> {
            let (p, t, n, s) = (l.col("path"), l.col("threads"), l.col("n"), l.col("wall_s"));
            l.rows
                .iter()
                .filter(|r| r[p] == path && r[t] == threads)
                .filter_map(|r| Some((r[n].parse().ok()?, r[s].parse().ok()?)))
                .collect()
        };
        panel(
            &mut svg,
            0.0,
            H,
            "Discrete Lyapunov solve: wall time",
            "states n",
            "seconds",
            &[
                line(
                    "symmetric (tridiagonal A), 1 thread",
                    "#2ca02c",
                    false,
                    pick("symmetric", "1"),
                ),
                line(
                    "symmetric, 2 threads",
                    "#2ca02c",
                    true,
                    pick("symmetric", "2"),
                ),
                line(
                    "general (real eigen), 1 thread",
                    "#9467bd",
                    false,
                    pick("general", "1"),
                ),
                line("general, 2 threads", "#9467bd", true, pick("general", "2")),
            ],
        );
    }
    if let Some(t) = Table::read(&dir.join("theory.csv")) {
        let get = |col: &str, scale: f64| -> Vec<(f64, f64)> {
            let (m, c) = (t.col("cells"), t.col(col));
            t.rows
                .iter()
                .filter_map(|r| Some((r[m].parse().ok()?, r[c].parse::<f64>().ok()? * scale)))
                .collect()
        };
        panel(
            &mut svg,
            W,
            H,
            "arsim theory (theory-m2000 system at M cells)",
            "cells M",
            "MB  /  seconds",
            &[
                line(
                    "peak memory, MB (time -v)",
                    "#ff7f0e",
                    false,
                    get("peak_rss_bytes", 1e-6),
                ),
                line(
                    "estimate, MB (ar_theory::cost)",
                    "#ff7f0e",
                    true,
                    get("estimate_bytes", 1e-6),
                ),
                line("user CPU, s", "#17becf", false, get("user_s", 1.0)),
            ],
        );
    }
    let _ = writeln!(svg, "</svg>");
    std::fs::write(out, svg).unwrap_or_else(|e| panic!("writing {out}: {e}"));
    println!("{out}");
}
