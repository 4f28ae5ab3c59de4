//! Bad input is a typed error, never a panic, and leaves the renderer
//! usable.

use eyeinhand::nalgebra::{Isometry3, Point3, Vector3};
use eyeinhand::sim::render::{Intrinsics, RenderConfig, RenderError, Renderer, overview_camera};
use eyeinhand::sim::{Instance, Lighting, Material, MeshId, SceneSnapshot, Surface, TriMesh};
use std::sync::Arc;

fn scene() -> SceneSnapshot {
    let id = MeshId(5);
    SceneSnapshot {
        meshes: [(id, Arc::new(TriMesh::cuboid([0.01; 3])))]
            .into_iter()
            .collect(),
        instances: vec![Instance {
            mesh: id,
            pose: Isometry3::translation(0.0, 0.0, 0.01),
            material: Material {
                colour: [0.8, 0.1, 0.1],
                specular: 0.3,
                shininess: 20.0,
                surface: Surface::Smooth,
                soiled: false,
            },
        }],
        camera: overview_camera(&Point3::origin(), 0.2, &Intrinsics::default()),
        textures: Default::default(),
        lighting: Lighting::default(),
    }
}

#[test]
fn an_unknown_adapter_name_is_no_adapter_with_a_remedy() {
    let config = RenderConfig::builder()
        .adapter_name("no-such-adapter-anywhere")
        .build()
        .unwrap();
    match Renderer::new(config) {
        Err(RenderError::NoAdapter { remedy }) => {
            assert!(remedy.contains("no-such-adapter-anywhere"), "{remedy}")
        }
        other => panic!("expected NoAdapter, got {other:?}"),
    }
}

#[test]
fn an_invalid_config_is_rejected_before_opening_a_device() {
    let config = RenderConfig {
        samples: 2,
        ..RenderConfig::default()
    };
    assert!(matches!(
        Renderer::new(config),
        Err(RenderError::InvalidConfig { .. })
    ));
}

#[test]
fn bad_scenes_are_typed_errors_and_the_renderer_recovers() {
    let mut renderer = Renderer::new(RenderConfig::default()).unwrap();
    let good = scene();

    let mut s = good.clone();
    s.camera.fx = f64::NAN;
    assert!(matches!(
        renderer.render(&s),
        Err(RenderError::InvalidCamera { .. })
    ));
    s = good.clone();
    s.camera.width = 100_000;
    assert!(matches!(
        renderer.render(&s),
        Err(RenderError::InvalidCamera { .. })
    ));

    s = good.clone();
    s.lighting.direction = Vector3::zeros();
    assert!(matches!(
        renderer.render(&s),
        Err(RenderError::InvalidLighting { .. })
    ));
    s = good.clone();
    s.lighting.intensity = f32::NAN;
    assert!(matches!(
        renderer.render(&s),
        Err(RenderError::InvalidLighting { .. })
    ));

    s = good.clone();
    s.instances[0].mesh = MeshId(77);
    assert_eq!(
        renderer.render(&s),
        Err(RenderError::MissingMesh {
            instance: 0,
            id: 77
        })
    );

    s = good.clone();
    s.instances[0].pose.translation.vector.y = f64::NAN;
    assert!(matches!(
        renderer.render(&s),
        Err(RenderError::InvalidInstance { instance: 0, .. })
    ));
    s = good.clone();
    s.instances[0].material.colour[1] = 1.5;
    assert!(matches!(
        renderer.render(&s),
        Err(RenderError::InvalidInstance { .. })
    ));
    s = good.clone();
    s.instances[0].material.surface = Surface::Granular {
        seed: 1,
        grain: 0.0,
        contrast: 0.2,
    };
    assert!(matches!(
        renderer.render(&s),
        Err(RenderError::InvalidInstance { .. })
    ));

    for (id, broken) in [
        (
            10,
            TriMesh {
                indices: vec![0, 1, 99],
                ..TriMesh::cuboid([0.01; 3])
            },
        ),
        (
            11,
            TriMesh {
                normals: vec![],
                ..TriMesh::cuboid([0.01; 3])
            },
        ),
        (12, {
            let mut m = TriMesh::cuboid([0.01; 3]);
            m.positions[3][0] = f32::INFINITY;
            m
        }),
        (13, TriMesh::default()),
    ] {
        s = good.clone();
        s.meshes.insert(MeshId(id), Arc::new(broken));
        s.instances[0].mesh = MeshId(id);
        match renderer.render(&s) {
            Err(RenderError::InvalidMesh { id: got, .. }) => assert_eq!(got, id),
            other => panic!("mesh {id}: expected InvalidMesh, got {other:?}"),
        }
    }
    assert_eq!(renderer.uploaded_meshes(), 0);

    let image = renderer.render(&good).unwrap();
    assert_eq!(image.dimensions(), (320, 240));
    assert_eq!(renderer.frames_drawn(), 1);
}

#[test]
fn an_empty_scene_is_the_background() {
    let config = RenderConfig::builder()
        .background([0.5, 0.0, 1.0])
        .build()
        .unwrap();
    let mut renderer = Renderer::new(config).unwrap();
    let mut s = scene();
    s.instances.clear();
    let image = renderer.render(&s).unwrap();
    // Linear 0.5 is sRGB code 188.
    assert!(
        image.pixels().all(|p| p.0 == [188, 0, 255]),
        "{:?}",
        image.get_pixel(0, 0)
    );
}
