//! The fuzz harness of `tests/algorithms/fuzz_public_api.rs`, for the simulated cell:
//! scenarios, part specs, cameras, lighting, render configurations, tool
//! motions and snapshots with extreme and non-finite values are typed
//! errors or work — never a panic, a hang, a non-finite joint or an
//! allocation beyond the renderer's own size limit. Case counts scale with
//! `EYEINHAND_FUZZ_SCALE`, and the cases are drawn from the seed
//! `EYEINHAND_FUZZ_SEED` (default 0), as in the core harness.

use crate::fuzz_cases::cases;
use eyeinhand::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use eyeinhand::prelude::*;
use eyeinhand::sim::parts::{Geometry, PartSpec, Shape, catalogue};
use eyeinhand::sim::render::{Defocus, Intrinsics, SensorNoise, Soiling};
use eyeinhand::sim::{Lighting, TableRegion};
use proptest::prelude::*;

/// Extreme and ordinary values alike.
fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
        Just(-0.0),
        Just(1e300),
        Just(-1e300),
        Just(f64::MIN_POSITIVE),
        -1.0..1.0,
        -0.05..0.05,
        any::<f64>(),
    ]
}

/// `nominal` nine times in ten, so that cases with one bad field among
/// good ones reach the testbed and the renderer.
fn or(nominal: f64) -> impl Strategy<Value = f64> {
    prop_oneof![9 => Just(nominal), 1 => value()]
}

fn size() -> impl Strategy<Value = u32> {
    prop_oneof![
        Just(0u32),
        Just(1),
        Just(u32::MAX),
        Just(1 << 16),
        1u32..1024
    ]
}

fn vector() -> impl Strategy<Value = Vector3<f64>> {
    (value(), value(), value()).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

fn shape() -> impl Strategy<Value = Shape> {
    prop_oneof![
        (value(), value(), value()).prop_map(|(a, b, c)| Shape::Cuboid {
            half_extents: [a, b, c]
        }),
        (value(), value()).prop_map(|(radius, half_height)| Shape::Cylinder {
            radius,
            half_height
        }),
        (value(), value()).prop_map(|(across_flats, half_height)| Shape::HexPrism {
            across_flats,
            half_height
        }),
        (
            proptest::collection::vec((value(), value()), 0..9),
            proptest::collection::vec(proptest::collection::vec((value(), value()), 0..5), 0..3),
            value()
        )
            .prop_map(|(outline, holes, half_height)| Shape::Extrusion {
                outline: outline.into_iter().map(|(x, y)| [x, y]).collect(),
                holes: holes
                    .into_iter()
                    .map(|h| h.into_iter().map(|(x, y)| [x, y]).collect())
                    .collect(),
                half_height,
            }),
    ]
}

#[test]
fn scenarios_with_any_camera_light_and_region_are_typed() {
    let strategy = (
        (
            prop_oneof![9 => Just(64u32), 1 => size()],
            prop_oneof![9 => Just(48u32), 1 => size()],
        ),
        (or(60.0), or(60.0), or(31.5), or(23.5)),
        prop_oneof![9 => Just(Vector3::new(0.3, 0.2, -1.0)), 1 => vector()],
        (or(1.0), or(0.3)),
        ((or(0.27), or(0.0)), (or(0.07), or(0.1))),
        prop_oneof![9 => Just(Vector3::new(0.0, 0.0, -0.03)), 1 => vector()],
        any::<u64>(),
    );
    let config = ProptestConfig {
        failure_persistence: None,
        ..cases(24)
    };
    let mut runner = proptest::test_runner::TestRunner::new(config.clone());
    let drawn = std::cell::Cell::new(0u32);
    let mut renderer = Renderer::new(RenderConfig::default()).expect("an adapter");
    let renderer = std::cell::RefCell::new(&mut renderer);
    runner
        .run(
            &strategy,
            |(
                (width, height),
                (fx, fy, cx, cy),
                direction,
                (intensity, ambient),
                (centre, half),
                start,
                seed,
            )| {
                let camera = Intrinsics {
                    width,
                    height,
                    fx,
                    fy,
                    cx,
                    cy,
                    ..Intrinsics::default()
                };
                let lighting = Lighting {
                    direction,
                    intensity: intensity as f32,
                    ambient: ambient as f32,
                    ..Lighting::default()
                };
                let built = Scenario::builder()
                    .camera(camera)
                    .lighting(lighting)
                    .region(TableRegion {
                        centre: [centre.0, centre.1],
                        half_extents: [half.0, half.1],
                    })
                    .start(Isometry3::from_parts(
                        Translation3::from(start),
                        UnitQuaternion::identity(),
                    ))
                    .seed(seed)
                    .build();
                let Ok(testbed) = built.and_then(Testbed::new) else {
                    return Ok(());
                };
                prop_assert!(testbed.joints().iter().all(|q| q.is_finite()));
                // A size beyond the adapter's limit is an error, not an
                // allocation; a drawn image has the camera's size.
                if let Ok(image) = renderer.borrow_mut().render(&testbed.hand_snapshot()) {
                    prop_assert_eq!((image.width(), image.height()), (width, height));
                    drawn.set(drawn.get() + 1);
                }
                Ok(())
            },
        )
        .unwrap();
    // The harness reaches the renderer, not only the validation.
    assert!(
        drawn.get() * 5 >= config.cases,
        "{} of {} drawn",
        drawn.get(),
        config.cases
    );
}

proptest! {
    #![proptest_config(cases(24))]

    #[test]
    fn part_specs_of_any_shape_are_typed(
        shape in shape(),
        colour in (value(), value(), value()),
        grasp in vector(),
        width in value(),
    ) {
        let geometry = Geometry::single(Isometry3::identity(), shape);
        let grasp = Isometry3::from_parts(Translation3::from(grasp), UnitQuaternion::identity());
        let spec = PartSpec::new(
            "fuzzed",
            geometry,
            [colour.0 as f32, colour.1 as f32, colour.2 as f32],
            grasp,
            width,
        );
        // An accepted part is one a cell can hold: built, it lies at a
        // finite pose with a finite grasp pose; refused, it is a typed error.
        if let Ok(scenario) = spec.and_then(|spec| Scenario::builder().parts(vec![spec]).build()) {
            let part = &scenario.parts[0];
            prop_assert!(part.grasp_width.is_finite() && part.grasp_width > 0.0);
            prop_assert!(part.colour.iter().all(|c| (0.0..=1.0).contains(c)));
            if let Ok(testbed) = Testbed::new(scenario) {
                let pose = Truth::part_pose(&testbed, 0);
                prop_assert!(pose.is_some_and(|p| p.translation.vector.iter().all(|v| v.is_finite())));
                let grasp = Truth::grasp_pose(&testbed);
                prop_assert!(grasp.translation.vector.iter().chain(grasp.rotation.coords.iter()).all(|v| v.is_finite()));
            }
        }
    }

    #[test]
    fn render_configs_with_any_values_validate_or_refuse(
        samples in prop_oneof![Just(0u32), Just(1), Just(4), Just(u32::MAX), 0u32..16],
        defocus in proptest::option::of(value()),
        noise in proptest::option::of(value()),
        background in (value(), value(), value()),
        soiling in proptest::option::of((value(), value(), value(), value(), value())),
    ) {
        let config = RenderConfig {
            samples,
            defocus: defocus.map(|s| Defocus { sigma: s as f32 }),
            noise: noise.map(|s| SensorNoise { sigma: s as f32, seed: 1 }),
            background: [background.0 as f32, background.1 as f32, background.2 as f32],
            soiling: soiling.map(|(coverage, contrast, stain_size, dust, speck_size)| Soiling {
                seed: 1,
                coverage: coverage as f32,
                contrast: contrast as f32,
                stain_size: stain_size as f32,
                dust: dust as f32,
                speck_size: speck_size as f32,
            }),
            ..RenderConfig::default()
        };
        // The documented ranges, written out as a naive reference.
        let within = |sigma: Option<f64>, top: f32| sigma.is_none_or(|s| s as f32 > 0.0 && s as f32 <= top);
        let documented = (samples == 1 || samples == 4)
            && within(defocus, 20.0)
            && within(noise, 1.0)
            && config.background.iter().all(|c| (0.0..=1.0).contains(c))
            && config.soiling.is_none_or(|s| {
                (0.0..=1.0).contains(&s.coverage)
                    && s.contrast > 0.0
                    && s.contrast <= 1.0
                    && (0.0005..=0.05).contains(&s.stain_size)
                    && (0.0..=1.0).contains(&s.dust)
                    && (0.0002..=0.01).contains(&s.speck_size)
            });
        prop_assert_eq!(config.validate().is_ok(), documented, "{:?}", config);
    }
}

proptest! {
    #![proptest_config(cases(64))]

    #[test]
    fn tool_motions_with_any_values_move_or_refuse_and_keep_the_joints_finite(
        motions in proptest::collection::vec((vector(), vector()), 1..6),
    ) {
        let scenario = Scenario::builder().parts(vec![catalogue()[6].clone()]).build().unwrap();
        let mut testbed = Testbed::new(scenario).unwrap();
        for (translation, rotation) in motions {
            let before = testbed.joints();
            let moved = testbed.move_tool(&ToolMotion { translation, rotation });
            let after = testbed.joints();
            prop_assert!(after.iter().all(|q| q.is_finite()), "{after:?}");
            if moved.is_err() && !(translation.iter().chain(rotation.iter()).all(|v| v.is_finite())) {
                // A non-finite motion is refused before anything moves.
                prop_assert_eq!(before, after);
            }
            let pose = Isometry3::from_parts(Translation3::from(translation), UnitQuaternion::identity());
            let _ = Truth::place_tool(&mut testbed, &pose);
            prop_assert!(testbed.joints().iter().all(|q| q.is_finite()));
        }
    }
}
