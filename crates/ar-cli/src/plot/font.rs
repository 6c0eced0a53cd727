//! The embedded font and how the figures' text is rasterised into PNG files.

use anyhow::bail;
use plotters::style::FontStyle;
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
