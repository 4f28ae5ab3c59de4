//! The mount check's unit tests on drawn views.

use super::*;
use image::Rgb;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A 320 × 240 view: two dark fingers (tapered boxes) at the left edge,
/// `open` pixels apart beyond the nominal, the whole image turned by
/// `turn` about its centre and shifted by `shift`, on a speckled table
/// moved by `table` pixels, lit by `gain`, with noise of `noise` levels.
fn view(
    shift: [f64; 2],
    turn: f64,
    open: f64,
    table: [i64; 2],
    gain: f64,
    noise: f64,
    seed: u64,
) -> RgbImage {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (c, s) = (turn.cos(), turn.sin());
    RgbImage::from_fn(320, 240, |x, y| {
        // Back into the untransformed view.
        let (px, py) = (
            f64::from(x) - shift[0] - 160.0,
            f64::from(y) - shift[1] - 120.0,
        );
        let (u, v) = (c * px + s * py + 160.0, -s * px + c * py + 120.0);
        let top = v < 55.0 - open / 2.0 - 0.2 * u && v > -40.0;
        let bottom = v > 185.0 + open / 2.0 + 0.2 * u && v < 280.0;
        let finger = u < 90.0 && (top || bottom);
        let (tx, ty) = (i64::from(x) + table[0], i64::from(y) + table[1]);
        // A hash, not a grating: the table's speckle has no period that
        // a moved table could repeat.
        let mut hsh = (tx.div_euclid(2) as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
            ^ (ty.div_euclid(2) as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
        hsh ^= hsh >> 29;
        hsh = hsh.wrapping_mul(0xBF58_476D_1CE4_E5B9);
        hsh ^= hsh >> 32;
        let speck = (hsh % 61) as f64;
        let base = if finger { 70.0 } else { 160.0 + speck };
        let n: f64 = rng.random_range(-noise..=noise);
        let g = (base * gain + n).clamp(0.0, 255.0) as u8;
        Rgb([g, g, g.saturating_add(4)])
    })
}

fn taught() -> MountCheck {
    let teaching: Vec<_> = (0..6)
        .map(|k| view([0.0; 2], 0.0, 0.0, [7 * k, -5 * k], 1.0, 0.0, k as u64))
        .collect();
    MountCheck::teach(
        &view([0.0; 2], 0.0, 0.0, [0, 0], 1.0, 0.0, 99),
        &teaching,
        MountCheckConfig::default(),
    )
    .unwrap()
}

#[test]
fn the_taught_mount_holds_under_light_noise_opening_and_a_moving_table() {
    let check = taught();
    for (k, (gain, noise, open)) in [
        (1.0, 0.0, 0.0),
        (0.5, 0.0, 0.0),
        (1.4, 0.0, 0.0),
        (1.0, 12.0, 0.0),
        (1.0, 0.0, 20.0),
        (1.0, 0.0, -16.0),
    ]
    .into_iter()
    .enumerate()
    {
        let r = check
            .measure(&view(
                [0.0; 2],
                0.0,
                open,
                [13 * k as i64 + 3, 11],
                gain,
                noise,
                k as u64 + 20,
            ))
            .unwrap();
        assert!(!r.changed, "gain {gain} noise {noise} open {open}: {r:?}");
    }
}

#[test]
fn a_dark_part_touching_a_fingertip_is_not_a_turn() {
    let check = taught();
    let mut image = view([0.0; 2], 0.0, 0.0, [5, 5], 1.0, 0.0, 1);
    // A dark part 6 px wide against the upper fingertip's end face (at
    // x = 90, rows up to 37), over more than half of its rows: the crest moves
    // out there, by 3 half-resolution pixels.
    for y in 18..37 {
        for x in 90..96 {
            image.put_pixel(x, y, Rgb([70, 70, 74]));
        }
    }
    let r = check.measure(&image).unwrap();
    assert!(!r.changed && r.turn.abs() < 0.2f64.to_radians(), "{r:?}");
    // The same part beside a moved mount hides nothing.
    let mut moved = view([3.0, 0.0], 0.0, 0.0, [5, 5], 1.0, 0.0, 1);
    for y in 18..37 {
        for x in 93..99 {
            moved.put_pixel(x, y, Rgb([70, 70, 74]));
        }
    }
    let r = check.measure(&moved).unwrap();
    assert!(r.changed && (r.shift[0] - 3.0).abs() < 1.0, "{r:?}");
}

#[test]
fn a_shift_and_a_turn_are_measured() {
    let check = taught();
    let r = check
        .measure(&view([3.0, -2.0], 0.0, 0.0, [5, 5], 1.0, 0.0, 1))
        .unwrap();
    assert!(r.changed, "{r:?}");
    assert!(
        (r.shift[0] - 3.0).abs() < 0.4 && (r.shift[1] + 2.0).abs() < 0.4,
        "{r:?}"
    );
    let turn = 1f64.to_radians();
    let r = check
        .measure(&view([0.0; 2], turn, 0.0, [5, 5], 1.0, 0.0, 1))
        .unwrap();
    assert!(r.changed, "{r:?}");
    // The fingers' patches turn with the image, which their shifts see
    // only in part: the turn reads within half of itself.
    assert!((r.turn - turn).abs() < 0.5 * turn, "{r:?}");
    // A large change (beyond the search) is still a change.
    let r = check
        .measure(&view([60.0, 40.0], 0.2, 0.0, [5, 5], 1.0, 0.0, 1))
        .unwrap();
    assert!(r.changed, "{r:?}");
}

#[test]
fn a_rebased_check_holds_the_new_mount() {
    let mut check = taught();
    let moved = view([3.0, -2.0], 0.0, 0.0, [5, 5], 1.0, 0.0, 1);
    // The rebase reads the change against the taught mount ...
    let r = check.rebase(&moved).unwrap();
    assert!(r.changed && (r.shift[0] - 3.0).abs() < 0.4, "{r:?}");
    // ... and from then on the moved mount is the one held.
    let r = check
        .measure(&view([3.0, -2.0], 0.0, 0.0, [-9, 4], 1.0, 0.0, 2))
        .unwrap();
    assert!(!r.changed && r.shift[0].abs() < 0.4, "{r:?}");
    let r = check
        .measure(&view([0.0; 2], 0.0, 0.0, [5, 5], 1.0, 0.0, 3))
        .unwrap();
    assert!(r.changed && (r.shift[0] + 3.0).abs() < 0.4, "{r:?}");
    // A view without the fingers leaves the reference where it was.
    let before = check.clone();
    let blank = RgbImage::from_pixel(320, 240, Rgb([128, 128, 128]));
    assert!(check.rebase(&blank).unwrap().changed);
    assert_eq!(check, before);
}

#[test]
fn bad_input_is_a_typed_error() {
    let check = taught();
    assert!(matches!(
        check.measure(&RgbImage::new(100, 100)),
        Err(ServoError::ImageSize { .. })
    ));
    assert!(matches!(
        MountCheck::teach(&RgbImage::new(320, 240), &[], MountCheckConfig::default()),
        Err(ServoError::Corrupt(_))
    ));
    let bad = MountCheckConfig {
        max_shift: f64::NAN,
        ..MountCheckConfig::default()
    };
    assert!(MountCheck::teach(&view([0.0; 2], 0.0, 0.0, [0, 0], 1.0, 0.0, 0), &[], bad).is_err());
    let json = serde_json::to_string(&check).unwrap();
    let back: MountCheck = serde_json::from_str(&json).unwrap();
    assert_eq!(back, check);
    let mut data: serde_json::Value = serde_json::from_str(&json).unwrap();
    // A file saved before the rebase had no reference: the taught mount.
    let mut older = data.clone();
    older.as_object_mut().unwrap().remove("reference");
    assert_eq!(serde_json::from_value::<MountCheck>(older).unwrap(), check);
    let mut far = data.clone();
    far["reference"]["shift"][0] = serde_json::json!(1e9);
    assert!(serde_json::from_value::<MountCheck>(far).is_err());
    data["fingers"][0]["w"] = serde_json::json!(100_000);
    assert!(serde_json::from_value::<MountCheck>(data).is_err());
}
