//! The renderer obeys the pinhole model: markers land where `project`
//! says, and a box's silhouette has its analytic area.

use eyeinhand::image::RgbImage;
use eyeinhand::nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use eyeinhand::sim::render::{
    Intrinsics, RenderConfig, Renderer, look_at, overview_camera, project,
};
use eyeinhand::sim::{Instance, Lighting, Material, MeshId, SceneSnapshot, Surface, TriMesh};
use std::sync::Arc;

fn white() -> Material {
    Material {
        colour: [1.0; 3],
        specular: 0.0,
        shininess: 1.0,
        surface: Surface::Smooth,
        soiled: false,
    }
}

/// Only ambient light, so that every visible surface is its flat colour.
fn flat_light() -> Lighting {
    Lighting {
        intensity: 0.0,
        ambient: 1.0,
        ..Lighting::default()
    }
}

fn linear(code: u8) -> f64 {
    let c = f64::from(code) / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Coverage-weighted centroid (linear light) of the red channel in a
/// window about (u, v).
fn centroid(image: &RgbImage, u: f64, v: f64, half: i64) -> (f64, f64, f64) {
    let (mut sw, mut su, mut sv) = (0.0, 0.0, 0.0);
    for j in (v.round() as i64 - half)..=(v.round() as i64 + half) {
        for i in (u.round() as i64 - half)..=(u.round() as i64 + half) {
            let w = linear(image.get_pixel(i as u32, j as u32)[0]);
            sw += w;
            su += w * i as f64;
            sv += w * j as f64;
        }
    }
    (su / sw, sv / sw, sw)
}

#[test]
fn marker_centres_land_where_the_pinhole_model_predicts() {
    let mut intrinsics = Intrinsics::from_fov(320, 240, 1.0);
    intrinsics.fy = intrinsics.fx * 1.04;
    intrinsics.cx = 151.3;
    intrinsics.cy = 127.8;
    let camera = look_at(
        &Point3::new(0.07, -0.12, 0.45),
        &Point3::new(0.01, 0.02, 0.0),
        &Vector3::z(),
        &intrinsics,
    )
    .unwrap();
    let marker = MeshId(0);
    // A square facing the camera, 8 mm wide and nearly flat, so that the
    // centre of its image is the image of its centre.
    let half = [0.004, 0.004, 1e-5];
    let depth = 0.42;
    let mut targets = Vec::new();
    for row in 0..4 {
        for col in 0..5 {
            let u = 22.0 + col as f64 * 68.7 + 0.37 * row as f64;
            let v = 20.0 + row as f64 * 66.1 + 0.23 * col as f64;
            targets.push((u, v));
        }
    }
    let instances = targets
        .iter()
        .map(|&(u, v)| {
            let p_cam = Point3::new(
                (u - camera.cx) / camera.fx * depth,
                (v - camera.cy) / camera.fy * depth,
                depth,
            );
            // The front face (−z of the marker) sits exactly at p_cam.
            let centre = camera.pose * (p_cam + Vector3::new(0.0, 0.0, half[2] as f64));
            Instance {
                mesh: marker,
                pose: Isometry3::from_parts(
                    Translation3::from(centre.coords),
                    camera.pose.rotation,
                ),
                material: white(),
            }
        })
        .collect();
    let scene = SceneSnapshot {
        meshes: [(marker, Arc::new(TriMesh::cuboid(half)))]
            .into_iter()
            .collect(),
        instances,
        camera,
        textures: Default::default(),
        lighting: flat_light(),
    };
    let mut renderer = Renderer::new(RenderConfig::default()).unwrap();
    let image = renderer.render(&scene).unwrap();
    let mut worst: f64 = 0.0;
    for (k, instance) in scene.instances.iter().enumerate() {
        let front = instance.pose * Point3::new(0.0, 0.0, -half[2] as f64);
        let predicted = project(&camera, &front).unwrap();
        assert!((predicted.x - targets[k].0).abs() < 1e-6);
        let (u, v, mass) = centroid(&image, predicted.x, predicted.y, 8);
        assert!(mass > 10.0, "marker {k} is missing");
        let error = ((u - predicted.x).powi(2) + (v - predicted.y).powi(2)).sqrt();
        worst = worst.max(error);
    }
    println!(
        "worst marker centre error: {worst:.3} px on {}",
        renderer.adapter()
    );
    assert!(worst < 0.5, "worst marker centre error {worst} px");
}

#[test]
fn box_silhouette_from_above_has_its_analytic_area() {
    let intrinsics = Intrinsics::default();
    let height = 0.3;
    let camera = overview_camera(&Point3::origin(), height, &intrinsics);
    let half = [0.03, 0.02, 0.01];
    let block = MeshId(3);
    let scene = SceneSnapshot {
        meshes: [(block, Arc::new(TriMesh::cuboid(half)))]
            .into_iter()
            .collect(),
        instances: vec![Instance {
            mesh: block,
            // Centred under the camera, so that only the top face is seen.
            pose: Isometry3::from_parts(
                Translation3::new(0.0, 0.0, half[2] as f64),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.4),
            ),
            material: white(),
        }],
        camera,
        textures: Default::default(),
        lighting: flat_light(),
    };
    let distance = height - 2.0 * half[2] as f64;
    let analytic = (camera.fx * 2.0 * half[0] as f64 / distance)
        * (camera.fy * 2.0 * half[1] as f64 / distance);
    let mut renderer = Renderer::new(RenderConfig::default()).unwrap();
    let image = renderer.render(&scene).unwrap();
    let coverage: f64 = image.pixels().map(|p| linear(p[0])).sum();
    let binary = image.pixels().filter(|p| linear(p[0]) >= 0.5).count() as f64;
    println!("analytic {analytic:.1} px², coverage {coverage:.1}, binary {binary}");
    assert!(
        (coverage - analytic).abs() / analytic < 0.01,
        "{coverage} vs {analytic}"
    );
    assert!(
        (binary - analytic).abs() / analytic < 0.01,
        "{binary} vs {analytic}"
    );
}
