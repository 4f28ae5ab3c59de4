//! The renderer's appearance options on the simulated cell: soiling
//! (stains on the parts, dust on the table; `RenderConfig::soiling`) and
//! tables of any appearance (`Scenario::table`: a colour, or an image
//! tiled with a scale and a turn). Seeded determinism, what each changes
//! and what it must not, and the refusals of bad values.

use eyeinhand::image::RgbImage;
use eyeinhand::nalgebra::Isometry3;
use eyeinhand::sim::parts::catalogue;
use eyeinhand::sim::render::{
    Intrinsics, MAX_TEXTURE_SIDE, RenderConfig, RenderError, Renderer, Soiling,
};
use eyeinhand::sim::{
    DEFAULT_APPROACH, Lighting, Scenario, SceneSnapshot, SimError, Surface, TableLook,
    TableTexture, Testbed, TextureId, printed_texture, wood_texture, woven_texture,
};
use eyeinhand::vision::{Moments, Preprocessor};
use std::sync::Arc;

/// A red cube seen from the approach pose at 320 × 240, on `table`.
fn view(table: TableLook) -> SceneSnapshot {
    let scenario = Scenario {
        parts: vec![catalogue()[0].clone()],
        placements: vec![eyeinhand::sim::Placement::Random],
        camera: Intrinsics::from_fov(320, 240, 70f64.to_radians()),
        start: Isometry3::translation(0.0, 0.0, -DEFAULT_APPROACH),
        table,
        seed: 3,
        ..Scenario::default()
    };
    Testbed::new(scenario).unwrap().hand_snapshot()
}

fn render(config: RenderConfig, scene: &SceneSnapshot) -> RgbImage {
    Renderer::new(config).unwrap().render(scene).unwrap()
}

/// The default look without shadows, which would darken the table under
/// the arm and the part.
fn unshadowed() -> RenderConfig {
    RenderConfig::builder().shadows(None).build().unwrap()
}

fn soiled(soiling: Soiling) -> RenderConfig {
    RenderConfig::builder()
        .soiling(Some(soiling))
        .build()
        .unwrap()
}

fn linear(c: u8) -> f64 {
    let c = f64::from(c) / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// The pixels of the table: outside the part's silhouette grown by 12 px,
/// and right of the fingers at the image's left edge.
fn table_pixels(image: &RgbImage, clean: &RgbImage) -> Vec<[u8; 3]> {
    let mask = Preprocessor::default().silhouette(clean).unwrap();
    let near_part = |x: u32, y: u32| {
        let (x0, y0) = (x.saturating_sub(12), y.saturating_sub(12));
        (x0..(x + 13).min(mask.width()))
            .any(|i| (y0..(y + 13).min(mask.height())).any(|j| mask.get(i, j)))
    };
    (0..image.height())
        .flat_map(|y| (image.width() * 3 / 8..image.width()).map(move |x| (x, y)))
        .filter(|&(x, y)| !near_part(x, y))
        .map(|(x, y)| image.get_pixel(x, y).0)
        .collect()
}

fn mean_linear(pixels: &[[u8; 3]]) -> [f64; 3] {
    let n = pixels.len() as f64;
    std::array::from_fn(|c| pixels.iter().map(|p| linear(p[c])).sum::<f64>() / n)
}

fn luma_variance(pixels: &[[u8; 3]]) -> f64 {
    let luma: Vec<f64> = pixels
        .iter()
        .map(|p| 0.3 * f64::from(p[0]) + 0.59 * f64::from(p[1]) + 0.11 * f64::from(p[2]))
        .collect();
    let n = luma.len() as f64;
    let mean = luma.iter().sum::<f64>() / n;
    luma.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / n
}

#[test]
fn soiling_is_seeded() {
    let scene = view(TableLook::Grey);
    let at = |seed| {
        render(
            soiled(Soiling {
                seed,
                ..Soiling::default()
            }),
            &scene,
        )
    };
    let a = at(1);
    assert_eq!(a, at(1));
    let other = at(2);
    let differ = a
        .pixels()
        .zip(other.pixels())
        .filter(|(p, q)| p != q)
        .count();
    assert!(differ > 500, "{differ} pixels differ between seeds");
    assert_ne!(a, render(RenderConfig::default(), &scene));
}

#[test]
fn soiling_stains_the_part_without_moving_its_silhouette() {
    let scene = view(TableLook::Grey);
    let clean = render(RenderConfig::default(), &scene);
    let dirty = render(soiled(Soiling::default()), &scene);
    let front = Preprocessor::default();
    let (m0, m1) = (
        front.silhouette(&clean).unwrap(),
        front.silhouette(&dirty).unwrap(),
    );
    let part = m0.as_slice().iter().filter(|&&v| v != 0).count();
    assert!(part > 1000, "the cube covers {part} pixels");
    // A good share of the part's pixels changed by more than a few levels.
    let stained = (0..clean.height())
        .flat_map(|y| (0..clean.width()).map(move |x| (x, y)))
        .filter(|&(x, y)| m0.get(x, y))
        .filter(|&(x, y)| {
            let (p, q) = (clean.get_pixel(x, y).0, dirty.get_pixel(x, y).0);
            (0..3).any(|c| p[c].abs_diff(q[c]) > 8)
        })
        .count();
    let share = stained as f64 / part as f64;
    assert!((0.1..0.7).contains(&share), "{share} of the part stained");
    let (c0, c1) = (
        Moments::of(&m0).centroid().unwrap(),
        Moments::of(&m1).centroid().unwrap(),
    );
    assert!((c0 - c1).norm() < 1.0, "centroid {c0} -> {c1}");
    let (a0, a1) = (Moments::of(&m0).area(), Moments::of(&m1).area());
    assert!((a1 - a0).abs() / a0 < 0.05, "area {a0} -> {a1}");
}

#[test]
fn soiling_dusts_the_table_and_spares_it_when_off() {
    let scene = view(TableLook::Grey);
    let clean = render(RenderConfig::default(), &scene);
    let changed = |soiling: Soiling| {
        let dirty = render(soiled(soiling), &scene);
        let (p, q) = (table_pixels(&clean, &clean), table_pixels(&dirty, &clean));
        p.iter()
            .zip(&q)
            .filter(|(a, b)| (0..3).any(|c| a[c].abs_diff(b[c]) > 8))
            .count() as f64
            / p.len() as f64
    };
    let dusty = changed(Soiling::default());
    // π/16 of the cells' area at the core, a little more at the soft rims.
    let core = 0.2 * std::f64::consts::PI / 16.0;
    assert!(
        dusty > 0.5 * core && dusty < 3.0 * core,
        "{dusty} of the table"
    );
    let spared = changed(Soiling {
        dust: 0.0,
        ..Soiling::default()
    });
    assert_eq!(spared, 0.0);
}

#[test]
fn a_table_colour_of_the_default_grey_draws_todays_table() {
    let grey = render(RenderConfig::default(), &view(TableLook::Grey));
    let coloured = render(RenderConfig::default(), &view(TableLook::Colour([0.45; 3])));
    assert!(grey == coloured, "the grey table changed");
}

#[test]
fn a_coloured_table_shows_its_albedo_under_the_light() {
    let clean = render(unshadowed(), &view(TableLook::Grey));
    let light = Lighting::default();
    let up = -light.direction.normalize();
    // Ambient plus the directional light's diffuse term on the flat top;
    // the table's white highlight (its specular strength, 0.05, at most)
    // comes on top of every channel.
    let gain = f64::from(light.ambient) + f64::from(light.intensity) * up.z;
    let highlight = 0.05;
    for albedo in [[0.55, 0.38, 0.2], [0.05, 0.25, 0.08], [0.7, 0.7, 0.68]] {
        let image = render(unshadowed(), &view(TableLook::Colour(albedo)));
        let mean = mean_linear(&table_pixels(&image, &clean));
        for c in 0..3 {
            let expected = (f64::from(albedo[c]) * gain).min(1.0);
            let slack = 0.1 * expected + 0.01;
            assert!(
                mean[c] > expected - slack && mean[c] < expected + highlight + slack,
                "{albedo:?}: channel {c} {:.3} against {expected:.3}",
                mean[c]
            );
        }
    }
}

#[test]
fn a_textured_table_shows_its_pattern() {
    let clean = render(unshadowed(), &view(TableLook::Grey));
    let grain = luma_variance(&table_pixels(&clean, &clean));
    let texture = |image: RgbImage, rotation| {
        TableLook::Texture(TableTexture::new(image, 0.05, rotation).unwrap())
    };
    for image in [wood_texture(2), woven_texture(), printed_texture(2)] {
        let texels = f64::from(image.width() * image.height());
        let mean = image.pixels().map(|p| linear(p[1])).sum::<f64>() / texels;
        let drawn = render(unshadowed(), &view(texture(image.clone(), 0.0)));
        let pixels = table_pixels(&drawn, &clean);
        let variance = luma_variance(&pixels);
        assert!(
            variance > 3.0 * grain,
            "variance {variance} against the grain's {grain}"
        );
        // Its mean green is the image's, lit as the coloured table is.
        let green = mean_linear(&pixels)[1];
        let up = -Lighting::default().direction.normalize();
        let expected = mean * (0.3 + up.z);
        assert!(
            (green - expected).abs() < 0.25 * expected + 0.01,
            "green {green:.3} against {expected:.3}"
        );
        let turned = render(unshadowed(), &view(texture(image.clone(), 0.7)));
        assert_ne!(drawn, turned);
        assert_eq!(drawn, render(unshadowed(), &view(texture(image, 0.0))));
    }
}

#[test]
fn soiling_dusts_a_textured_table_too() {
    let scene = view(TableLook::Texture(
        TableTexture::new(woven_texture(), 0.04, 0.2).unwrap(),
    ));
    let clean = render(RenderConfig::default(), &scene);
    let dirty = render(soiled(Soiling::default()), &scene);
    assert_ne!(clean, dirty);
}

#[test]
fn bad_appearance_values_are_refused() {
    let build = |table: TableLook, grey: f32| {
        Scenario {
            table,
            table_grey: grey,
            ..Scenario::default()
        }
        .validate()
    };
    for (table, grey) in [
        (TableLook::Colour([1.5, 0.2, 0.2]), 0.45),
        (TableLook::Colour([f32::NAN, 0.2, 0.2]), 0.45),
        (TableLook::Grey, 1.2),
        (TableLook::Grey, -0.1),
    ] {
        let result = build(table, grey);
        assert!(
            matches!(result, Err(SimError::InvalidInput { .. })),
            "{result:?}"
        );
    }
    assert!(build(TableLook::Colour([1.0, 0.0, 0.5]), 0.45).is_ok());
    for (w, tile, rotation) in [
        (MAX_TEXTURE_SIDE + 1, 0.05, 0.0),
        (4, -0.05, 0.0),
        (4, f32::INFINITY, 0.0),
        (4, 0.05, f32::NAN),
    ] {
        let t = TableTexture::new(RgbImage::new(w, 2), tile, rotation);
        assert!(matches!(t, Err(SimError::InvalidInput { .. })), "{t:?}");
    }
    // The renderer checks a snapshot built by hand as the testbed's
    // constructors do.
    let scene = view(TableLook::Texture(
        TableTexture::new(woven_texture(), 0.05, 0.0).unwrap(),
    ));
    let with = |f: &dyn Fn(&mut SceneSnapshot)| {
        let mut s = scene.clone();
        f(&mut s);
        Renderer::new(RenderConfig::default()).unwrap().render(&s)
    };
    fn table(s: &mut SceneSnapshot) -> &mut Surface {
        &mut s.instances[0].material.surface
    }
    let tile = |value: f32| {
        move |s: &mut SceneSnapshot| {
            if let Surface::Image { tile, .. } = table(s) {
                *tile = value;
            }
        }
    };
    for value in [0.0, f32::NAN, 11.0] {
        let result = with(&tile(value));
        assert!(
            matches!(result, Err(RenderError::InvalidInstance { .. })),
            "{result:?}"
        );
    }
    let result = with(&|s| s.textures.clear());
    assert!(
        matches!(result, Err(RenderError::MissingTexture { .. })),
        "{result:?}"
    );
    let result = with(&|s| {
        s.textures.insert(
            TextureId(1),
            Arc::new(RgbImage::new(MAX_TEXTURE_SIDE + 1, 1)),
        );
    });
    assert!(
        matches!(result, Err(RenderError::InvalidTexture { .. })),
        "{result:?}"
    );
    let config = RenderConfig {
        soiling: Some(Soiling {
            contrast: 2.0,
            ..Soiling::default()
        }),
        ..RenderConfig::default()
    };
    assert!(matches!(
        Renderer::new(config),
        Err(RenderError::InvalidConfig { .. })
    ));
}
