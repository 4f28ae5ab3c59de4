//! Parts on tables that are not grey (issue 43): the front end learns the
//! table at teaching and the supervised servo positions on a coloured and
//! on a textured table; a part of the table's own colour is refused at
//! teaching with a typed error; the grey table stays the paper's.

use crate::coarse_start::approach;
use eyeinhand::prelude::*;
use eyeinhand::servo::{ServoError, SupervisedConfig, SupervisedServo};
use eyeinhand::sim::parts::{PartColour, PartSpec, catalogue};
use eyeinhand::sim::{DEFAULT_APPROACH, TableLook, TableTexture, wood_texture};
use eyeinhand::vision::{Background, VisionError};
use rand::{Rng, SeedableRng};

fn cell(part: PartSpec, table: TableLook) -> Cell {
    let scenario = Scenario::builder()
        .parts(vec![part])
        .seed(100)
        .table(table)
        .build()
        .unwrap();
    let testbed = Testbed::new(scenario).unwrap();
    let mut cell = Cell::new(testbed, Renderer::new(RenderConfig::default()).unwrap());
    Truth::place_tool(cell.testbed_mut(), &approach(0.0, 0.0, 0.0, 0.0)).unwrap();
    cell
}

/// Teaches `part` on `table` and runs three seeded coarse starts: each
/// converges within 0.5 mm and 0.5° by the truth.
fn positions_on(part: PartSpec, table: TableLook) {
    let mut cell = cell(part, table);
    let servo = SupervisedServo::teach(
        &mut cell,
        Preprocessor::default(),
        &SupervisedConfig::default(),
    )
    .unwrap();
    let background = servo.encoder().front_end().config().background;
    assert!(matches!(background, Background::Table(_)), "{background:?}");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(43);
    for _ in 0..3 {
        let start = approach(
            rng.random_range(-5e-3..5e-3),
            rng.random_range(-5e-3..5e-3),
            rng.random_range(-15e-3..15e-3),
            rng.random_range(-12f64..12.0).to_radians(),
        );
        Truth::place_tool(cell.testbed_mut(), &start).unwrap();
        let report = servo.run(&mut cell).unwrap();
        let e = Truth::error(cell.testbed());
        assert!(report.converged(), "{report:?}");
        assert!(
            e.translation.xy().norm() <= 0.5e-3
                && (e.translation.z + DEFAULT_APPROACH).abs() <= 0.5e-3
                && e.yaw.abs() <= 0.5f64.to_radians(),
            "converged with error {e:?}"
        );
    }
}

#[test]
fn a_slat_is_positioned_on_a_beige_table() {
    positions_on(
        catalogue()[6].clone(),
        TableLook::Colour([0.55, 0.40, 0.22]),
    );
}

#[test]
fn a_slat_is_positioned_on_a_wood_grain() {
    positions_on(
        catalogue()[6].clone(),
        TableLook::Texture(TableTexture::new(wood_texture(1), 0.05, 0.3).unwrap()),
    );
}

#[test]
fn a_green_cube_on_its_own_green_is_refused_at_teaching_and_the_grey_table_stays_grey() {
    let cube = PartSpec::cube(PartColour::Green);
    let mut same = cell(cube.clone(), TableLook::Colour(PartColour::Green.rgb()));
    let refused = SupervisedServo::teach(
        &mut same,
        Preprocessor::default(),
        &SupervisedConfig::default(),
    );
    assert!(
        matches!(
            refused,
            Err(ServoError::Vision(VisionError::Indistinguishable { .. }))
        ),
        "{:?}",
        refused.map(|_| ())
    );
    let view = cell(cube, TableLook::Grey).grab().unwrap();
    let learned = Preprocessor::default().learn_table(&view).unwrap();
    assert_eq!(learned.config().background, Background::Grey);
    assert_eq!(
        learned.silhouette(&view).unwrap(),
        Preprocessor::default().silhouette(&view).unwrap()
    );
}

/// A red cube on the wood grain, coded by its eigenspace crop: the
/// sub-pixel outline reads the image the learned table neutralised, so the
/// grain of the cube's hue does not join its coverage (read on the raw
/// image, the crop's orientation was 180° off over the teaching views and
/// teaching refused the cube with `ServoError::Unrepeatable`).
#[test]
fn a_cube_is_positioned_on_a_wood_grain() {
    positions_on(
        catalogue()[0].clone(),
        TableLook::Texture(TableTexture::new(wood_texture(1), 0.05, 0.3).unwrap()),
    );
}
