//! The look, checked against closed forms: the granular texture against its
//! CPU reference, Lambert's cosine law, the light's colour, Blinn–Phong
//! highlights, shadows, and the CPU effects.

use eyeinhand::image::RgbImage;
use eyeinhand::nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use eyeinhand::sim::render::{
    Defocus, GranularTexture, Intrinsics, RenderConfig, Renderer, SensorNoise, Shadows,
    apply_defocus, apply_noise, overview_camera, project,
};
use eyeinhand::sim::{
    Instance, Lighting, Material, MeshId, PinholeCamera, SceneSnapshot, Surface, TriMesh,
};
use std::sync::Arc;

fn srgb8(linear: f64) -> u8 {
    let l = linear.clamp(0.0, 1.0);
    let c = if l <= 0.003_130_8 {
        12.92 * l
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    };
    (c * 255.0).round() as u8
}

fn matte(colour: [f32; 3]) -> Material {
    Material {
        colour,
        specular: 0.0,
        shininess: 1.0,
        surface: Surface::Smooth,
        soiled: false,
    }
}

const SLAB: MeshId = MeshId(0);
const BLOCK: MeshId = MeshId(1);

/// A 10 cm block whose top face is the plane z = 0.02.
fn block_scene(material: Material, lighting: Lighting, camera: PinholeCamera) -> SceneSnapshot {
    SceneSnapshot {
        meshes: [(BLOCK, Arc::new(TriMesh::cuboid([0.05, 0.05, 0.01])))]
            .into_iter()
            .collect(),
        instances: vec![Instance {
            mesh: BLOCK,
            pose: Isometry3::translation(0.0, 0.0, 0.01),
            material,
        }],
        camera,
        textures: Default::default(),
        lighting,
    }
}

fn top_camera() -> PinholeCamera {
    overview_camera(&Point3::origin(), 0.3, &Intrinsics::default())
}

/// The pixel at which a world point appears.
fn pixel_at(image: &RgbImage, camera: &PinholeCamera, p: Point3<f64>) -> [u8; 3] {
    let uv = project(camera, &p).unwrap();
    image.get_pixel(uv.x.round() as u32, uv.y.round() as u32).0
}

#[test]
fn granular_table_matches_its_cpu_reference() {
    let texture = GranularTexture {
        seed: 99,
        grain: 0.003,
        contrast: 0.4,
    };
    let albedo = 0.5f32;
    let table_pose = Isometry3::from_parts(
        Translation3::new(0.0, 0.0, -0.01),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.2),
    );
    let camera = overview_camera(&Point3::new(0.01, 0.02, 0.0), 0.3, &Intrinsics::default());
    let scene = SceneSnapshot {
        meshes: [(SLAB, Arc::new(TriMesh::cuboid([0.4, 0.4, 0.01])))]
            .into_iter()
            .collect(),
        instances: vec![Instance {
            mesh: SLAB,
            pose: table_pose,
            material: Material {
                colour: [albedo; 3],
                specular: 0.0,
                shininess: 1.0,
                surface: Surface::Granular {
                    seed: texture.seed,
                    grain: texture.grain,
                    contrast: texture.contrast,
                },
                soiled: false,
            },
        }],
        camera,
        textures: Default::default(),
        lighting: Lighting {
            intensity: 0.0,
            ambient: 1.0,
            ..Lighting::default()
        },
    };
    let config = RenderConfig::builder().samples(1).build().unwrap();
    let image = Renderer::new(config).unwrap().render(&scene).unwrap();
    let (mut worst, mut total) = (0u8, 0u64);
    for (i, j, px) in image.enumerate_pixels() {
        // The ray through the pixel centre, met with the table top z = 0.
        let dir = camera.pose.rotation
            * Vector3::new(
                (f64::from(i) - camera.cx) / camera.fx,
                (f64::from(j) - camera.cy) / camera.fy,
                1.0,
            );
        let eye = camera.pose.translation.vector;
        let world = Point3::from(eye + dir * (-eye.z / dir.z));
        let body = table_pose.inverse_transform_point(&world).cast::<f32>();
        let expected = srgb8(f64::from(
            albedo * texture.modulation([body.x, body.y, body.z]),
        ));
        let d = px[0].abs_diff(expected);
        worst = worst.max(d);
        total += u64::from(d);
    }
    let mean = total as f64 / f64::from(image.width() * image.height());
    println!("granular texture: worst {worst} levels, mean {mean:.3}");
    assert!(worst <= 3 && mean < 0.25, "worst {worst}, mean {mean}");
}

#[test]
fn diffuse_shading_follows_lamberts_cosine_law() {
    let camera = top_camera();
    let mut renderer = Renderer::new(RenderConfig::default()).unwrap();
    for degrees in [0.0f64, 30.0, 45.0, 60.0, 75.0] {
        let theta = degrees.to_radians();
        let lighting = Lighting {
            direction: Vector3::new(theta.sin(), 0.3 * theta.sin(), -theta.cos()),
            colour: [1.0; 3],
            intensity: 1.0,
            ambient: 0.0,
        };
        let cos = lighting.direction.normalize().z.abs();
        let scene = block_scene(matte([0.8, 0.5, 0.2]), lighting, camera);
        let image = renderer.render(&scene).unwrap();
        let px = pixel_at(&image, &camera, Point3::new(0.01, -0.02, 0.02));
        for (c, albedo) in [0.8, 0.5, 0.2].into_iter().enumerate() {
            let expected = srgb8(albedo * cos);
            assert!(
                px[c].abs_diff(expected) <= 1,
                "{degrees}°, channel {c}: {} vs {expected}",
                px[c]
            );
        }
    }
}

#[test]
fn the_light_colour_and_intensity_scale_the_channels() {
    let camera = top_camera();
    let lighting = Lighting {
        direction: Vector3::new(0.0, 0.0, -1.0),
        colour: [1.0, 0.6, 0.3],
        intensity: 0.8,
        ambient: 0.1,
    };
    let scene = block_scene(matte([0.5; 3]), lighting, camera);
    let image = Renderer::new(RenderConfig::default())
        .unwrap()
        .render(&scene)
        .unwrap();
    let px = pixel_at(&image, &camera, Point3::new(0.0, 0.0, 0.02));
    for (c, light) in [1.0, 0.6, 0.3].into_iter().enumerate() {
        let expected = srgb8(0.5 * 0.1 + 0.5 * 0.8 * light);
        assert!(
            px[c].abs_diff(expected) <= 1,
            "channel {c}: {} vs {expected}",
            px[c]
        );
    }
}

#[test]
fn specular_highlights_follow_blinn_phong() {
    let camera = top_camera();
    let shininess = 200.0;
    let material = Material {
        colour: [0.2; 3],
        specular: 0.5,
        shininess,
        surface: Surface::Smooth,
        soiled: false,
    };
    let lighting = Lighting {
        direction: Vector3::new(0.0, 0.0, -1.0),
        colour: [1.0; 3],
        intensity: 1.0,
        ambient: 0.0,
    };
    let image = Renderer::new(RenderConfig::default())
        .unwrap()
        .render(&block_scene(material, lighting, camera))
        .unwrap();
    let eye = Point3::from(camera.pose.translation.vector);
    for (x, y) in [
        (0.0, 0.0),
        (0.01, 0.0),
        (0.02, 0.01),
        (-0.03, 0.03),
        (0.04, -0.04),
    ] {
        // Shade where the ray through the pixel centre meets the top face.
        let uv = project(&camera, &Point3::new(x, y, 0.02)).unwrap();
        let (i, j) = (uv.x.round(), uv.y.round());
        let dir = camera.pose.rotation
            * Vector3::new(
                (i - camera.cx) / camera.fx,
                (j - camera.cy) / camera.fy,
                1.0,
            );
        let p = eye + dir * ((0.02 - eye.z) / dir.z);
        let h = (Vector3::z() + (eye - p).normalize()).normalize();
        let expected = srgb8(0.2 + 0.5 * h.z.powf(f64::from(shininess)));
        let got = image.get_pixel(i as u32, j as u32)[0];
        assert!(
            got.abs_diff(expected) <= 2,
            "({x}, {y}): {got} vs {expected}"
        );
    }
}

/// A 25 mm cube on a grey slab under a light at 45° along +x: its shadow on
/// the slab spans x ∈ [12.5, 37.5] mm, y ∈ [−12.5, 12.5] mm.
fn shadow_scene(camera: PinholeCamera) -> SceneSnapshot {
    SceneSnapshot {
        meshes: [
            (SLAB, Arc::new(TriMesh::cuboid([0.2, 0.2, 0.01]))),
            (BLOCK, Arc::new(TriMesh::cuboid([0.0125; 3]))),
        ]
        .into_iter()
        .collect(),
        instances: vec![
            Instance {
                mesh: SLAB,
                pose: Isometry3::translation(0.0, 0.0, -0.01),
                material: matte([0.5; 3]),
            },
            Instance {
                mesh: BLOCK,
                pose: Isometry3::translation(0.0, 0.0, 0.0125),
                material: matte([0.5, 0.1, 0.1]),
            },
        ],
        camera,
        textures: Default::default(),
        lighting: Lighting {
            direction: Vector3::new(1.0, 0.0, -1.0),
            colour: [1.0; 3],
            intensity: 1.0,
            ambient: 0.3,
        },
    }
}

#[test]
fn a_part_casts_a_shadow_only_with_shadows_on() {
    let camera = top_camera();
    let scene = shadow_scene(camera);
    let lit = srgb8(0.5 * (0.3 + std::f64::consts::FRAC_1_SQRT_2));
    let dark = srgb8(0.5 * 0.3);
    let shadowed = Point3::new(0.025, 0.0, 0.0);
    let sunny = Point3::new(-0.025, 0.0, 0.0);
    let with = Renderer::new(RenderConfig::default())
        .unwrap()
        .render(&scene)
        .unwrap();
    assert!(pixel_at(&with, &camera, shadowed)[0].abs_diff(dark) <= 2);
    assert!(pixel_at(&with, &camera, sunny)[0].abs_diff(lit) <= 2);
    let config = RenderConfig::builder().shadows(None).build().unwrap();
    let without = Renderer::new(config).unwrap().render(&scene).unwrap();
    assert!(pixel_at(&without, &camera, shadowed)[0].abs_diff(lit) <= 2);
}

#[test]
fn a_caster_out_of_view_still_shadows_what_is_in_view() {
    // 3 cm above the far half of the shadow: the cube is out of the image.
    let camera = overview_camera(&Point3::new(0.035, 0.0, 0.0), 0.03, &Intrinsics::default());
    let scene = shadow_scene(camera);
    assert!(project(&camera, &Point3::new(0.0125, 0.0, 0.0125)).is_none_or(|uv| uv.x < 0.0));
    let image = Renderer::new(RenderConfig::default())
        .unwrap()
        .render(&scene)
        .unwrap();
    let lit = srgb8(0.5 * (0.3 + std::f64::consts::FRAC_1_SQRT_2));
    let dark = srgb8(0.5 * 0.3);
    let shadowed = pixel_at(&image, &camera, Point3::new(0.03, 0.0, 0.0))[0];
    let sunny = pixel_at(&image, &camera, Point3::new(0.045, 0.0, 0.0))[0];
    assert!(shadowed.abs_diff(dark) <= 2, "{shadowed} vs {dark}");
    assert!(sunny.abs_diff(lit) <= 2, "{sunny} vs {lit}");
}

/// Width (metres) over which the slab goes from 10 % to 90 % lit across the
/// shadow's far edge at x = 37.5 mm, seen from `height` above it at
/// 1280 × 960, so that a pixel is at most 0.27 mm across.
fn penumbra_width(config: RenderConfig, height: f64) -> f64 {
    let intrinsics = Intrinsics::from_fov(1280, 960, 60f64.to_radians());
    let camera = overview_camera(&Point3::new(0.0375, 0.0, 0.0), height, &intrinsics);
    let image = Renderer::new(config)
        .unwrap()
        .render(&shadow_scene(camera))
        .unwrap();
    let (lit, dark) = (0.5 * (0.3 + std::f64::consts::FRAC_1_SQRT_2), 0.5 * 0.3);
    let xs: Vec<f64> = (0..=160).map(|k| 0.0295 + 1e-4 * f64::from(k)).collect();
    let fraction: Vec<f64> = xs
        .iter()
        .map(|&x| {
            let code = pixel_at(&image, &camera, Point3::new(x, 0.0, 0.0))[0];
            let l = f64::from(code) / 255.0;
            let linear = if l <= 0.04045 {
                l / 12.92
            } else {
                ((l + 0.055) / 1.055).powf(2.4)
            };
            (linear - dark) / (lit - dark)
        })
        .collect();
    let crossing = |level: f64| {
        let k = fraction.iter().position(|&f| f >= level).unwrap();
        xs[k]
    };
    crossing(0.9) - crossing(0.1)
}

#[test]
fn the_penumbra_is_set_in_metres_and_kept_from_every_height() {
    let soft = RenderConfig::default();
    let widths = [0.12, 0.2, 0.3].map(|height| penumbra_width(soft.clone(), height));
    let near = widths[0];
    let hard = penumbra_width(
        RenderConfig::builder()
            .shadows(Some(Shadows::hard()))
            .build()
            .unwrap(),
        0.12,
    );
    // The default 3 mm edge is 2.1–2.3 mm from 10 % to 90 % from 12, 20
    // and 30 cm above, on GL and Vulkan. A pixel is 0.1–0.27 mm there; at
    // 640 × 480 it would be twice that, and the width would step by whole
    // pixels with where the edge falls (2.1–2.7 mm).
    let (least, most) = widths
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, m), &w| (l.min(w), m.max(w)));
    assert!(
        (0.0015..=0.0035).contains(&least) && (0.0015..=0.0035).contains(&most),
        "{widths:?}"
    );
    assert!(most - least < 0.2 * least, "{widths:?}");
    assert!(hard < 0.5 * near, "hard {hard} vs soft {near}");
}

#[test]
fn defocus_and_noise_are_applied_after_readback() {
    let camera = top_camera();
    let scene = block_scene(matte([0.9, 0.6, 0.1]), Lighting::default(), camera);
    let sharp = Renderer::new(RenderConfig::default())
        .unwrap()
        .render(&scene)
        .unwrap();
    let defocus = Defocus { sigma: 1.5 };
    let noise = SensorNoise {
        sigma: 0.03,
        seed: 4,
    };
    let config = RenderConfig::builder()
        .defocus(Some(defocus))
        .noise(Some(noise))
        .build()
        .unwrap();
    let disturbed = Renderer::new(config).unwrap().render(&scene).unwrap();
    let mut expected = sharp.clone();
    apply_defocus(&mut expected, &defocus);
    apply_noise(&mut expected, &noise, 0);
    assert_eq!(disturbed, expected);
    assert_ne!(disturbed, sharp);
}
