//! The tables of issue 43, shared by the examples that run on them
//! (`catalogue --tables`, `pick --table NAME`; each includes this file with
//! `#[path = "support/table_looks.rs"]`): three colours and three
//! procedural textures, three photographed ones (`assets/textures/`, CC0,
//! tinted to a surface's colour), and one of a catalogue part's own green,
//! on which that part cannot be told from the table.

use anyhow::Result;
use eyeinhand::image::{Rgb, RgbImage};
use eyeinhand::sim::parts::PartColour;
use eyeinhand::sim::{TableLook, TableTexture, printed_texture, wood_texture, woven_texture};

/// The tables: a short name and the look (colours are linear albedos).
pub fn tables() -> Result<Vec<(&'static str, TableLook)>> {
    Ok(vec![
        ("beige", TableLook::Colour([0.55, 0.40, 0.22])),
        ("dark-green", TableLook::Colour([0.03, 0.15, 0.06])),
        ("white", TableLook::Colour([0.85, 0.85, 0.82])),
        (
            "wood",
            TableLook::Texture(TableTexture::new(wood_texture(1), 0.05, 0.3)?),
        ),
        (
            "woven",
            TableLook::Texture(TableTexture::new(woven_texture(), 0.04, 0.2)?),
        ),
        (
            "printed",
            TableLook::Texture(TableTexture::new(printed_texture(2), 0.1, 0.0)?),
        ),
        ("part-green", TableLook::Colour(PartColour::Green.rgb())),
        ("brick", photo("brick", [1.0, 0.55, 0.42], 0.12, 0.0)?),
        ("grass", photo("grass", [0.55, 0.85, 0.4], 0.08, 0.4)?),
        ("gravel", photo("gravel", [0.95, 0.88, 0.75], 0.1, 0.2)?),
    ])
}

/// The greyscale photograph `assets/textures/NAME.png` tinted by `tint`
/// (each channel scaled), tiled every `tile` metres turned `rotation`.
fn photo(name: &str, tint: [f32; 3], tile: f32, rotation: f32) -> Result<TableLook> {
    let path = format!("{}/assets/textures/{name}.png", env!("CARGO_MANIFEST_DIR"));
    let grey = eyeinhand::image::open(&path)?.to_luma8();
    let tinted = RgbImage::from_fn(grey.width(), grey.height(), |x, y| {
        let v = f32::from(grey.get_pixel(x, y)[0]);
        Rgb(tint.map(|t| (v * t).round().clamp(0.0, 255.0) as u8))
    });
    Ok(TableLook::Texture(TableTexture::new(
        tinted, tile, rotation,
    )?))
}
