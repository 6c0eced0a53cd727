//! Shared plotting helpers: one [`Figure`] type that renders the same drawing to PNG and
//! SVG, and (re-exported here, so figure code needs one path) the panel types it draws.
//!
//! A figure is plain data (panels of series), drawn by one backend-generic routine, so the
//! PNG and the SVG of a figure always show the same thing. Legends are drawn in a strip
//! under each panel rather than inside it, so they never hide data.

use super::font::PngText;
use super::{heat, xy};
use anyhow::{anyhow, Context};
use ar_core::file::write_atomic;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

pub use super::font::{setup_font, FONT};
pub use super::panel::{
    diverging, tick, HeatPanel, Panel, Series, Style, XyPanel, C_MEASURED, C_MEASURED2,
    C_REFERENCE, C_THEORY, C_THEORY2,
};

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
    /// rename, so no truncated file is ever left) and return their paths. The PNG's text is
    /// drawn from the glyph outlines, with the SVG's size and baseline.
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
            let root = PngText(BitMapBackend::new(&tmp, self.size())).into_drawing_area();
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
                Panel::Xy(x) => xy::draw_xy(x, a).map_err(err)?,
                Panel::Heat(h) => heat::draw_heat(h, a).map_err(err)?,
            }
        }
        Ok(())
    }
}
