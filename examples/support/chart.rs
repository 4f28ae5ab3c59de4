//! A chart drawn by plotters into memory and written as a PNG by the
//! crate's own `image` (re-exported as `eyeinhand::image`). Plotters' file
//! encoder would bring a second, older `image` and `png` into the build,
//! about 30 s of a fresh machine's compile. Shared by the examples that
//! draw charts (each includes this file with `#[path =
//! "support/chart.rs"]`).

use anyhow::{Context, Result};
use eyeinhand::image::RgbImage;
use plotters::coord::Shift;
use plotters::prelude::{BitMapBackend, DrawingArea, IntoDrawingArea};
use std::path::Path;

/// Draws a chart of `size` (width, height) pixels with `draw`, which also
/// fills the background, and writes it to `path` as PNG.
pub fn save_chart(
    path: impl AsRef<Path>,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<()>,
) -> Result<()> {
    let mut pixels = vec![0u8; 3 * size.0 as usize * size.1 as usize];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, size).into_drawing_area();
        draw(&root)?;
        root.present()?;
    }
    let path = path.as_ref();
    RgbImage::from_raw(size.0, size.1, pixels)
        .context("a chart's pixels")?
        .save(path)
        .with_context(|| format!("writing {}", path.display()))
}
