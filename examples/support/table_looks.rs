//! The tables of issue 43, shared by the examples that run on them
//! (`catalogue --tables`, `pick --table NAME`; each includes this file with
//! `#[path = "support/table_looks.rs"]`): three colours and three
//! textures, and one of a catalogue part's own green, on which that part
//! cannot be told from the table.

use anyhow::Result;
use eyeinhand::sim::parts::PartColor;
use eyeinhand::sim::{TableLook, TableTexture, printed_texture, wood_texture, woven_texture};

/// The tables: a short name and the look (colours are linear albedos).
pub fn tables() -> Result<Vec<(&'static str, TableLook)>> {
    Ok(vec![
        ("beige", TableLook::Color([0.55, 0.40, 0.22])),
        ("dark-green", TableLook::Color([0.03, 0.15, 0.06])),
        ("white", TableLook::Color([0.85, 0.85, 0.82])),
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
        ("part-green", TableLook::Color(PartColor::Green.rgb())),
    ])
}
