//! The off-screen wgpu renderer of the hand camera (and of an overview
//! camera above the table).
//!
//! It produces what the "self-viewing" eye-in-hand camera of the paper's
//! cell sees (§2, Fig. 2 and Fig. 3): a grey table with a granular texture
//! — the background disturbance the silhouette extraction of §4.1 must
//! reject — and colourful plastic parts with diffuse and specular shading,
//! whose highlights are a real disturbance for the MaxDiff colourfulness of
//! eq. (1). One directional light with adjustable direction, intensity and
//! colour, an ambient term, and optional soft shadows (a shadow map with
//! percentage-closer filtering) complete the look. A surface may instead
//! carry an image tiled over it ([`Surface::Image`](crate::sim::Surface::Image)),
//! for tables that are not grey. Defocus blur, sensor noise and soiling
//! ([`Defocus`], [`SensorNoise`], [`Soiling`]) serve the robustness claims
//! of §9.
//!
//! The renderer is headless: wgpu 30, no window or surface. It picks a real
//! GPU where there is one, else the CPU fallback (Mesa llvmpipe through
//! wgpu's GL backend, or lavapipe through Vulkan where `mesa-vulkan-drivers`
//! is installed), honours `WGPU_BACKEND`, `WGPU_ADAPTER_NAME` and
//! `WGPU_POWER_PREF`, and says which adapter it uses
//! ([`Renderer::adapter`]). Geometry follows the ideal pinhole model of
//! [`PinholeCamera`](crate::sim::PinholeCamera) exactly (see [`project`]). Each pixel
//! integrates the light over its area, as a sensor's does, by multisampling
//! ([`RenderConfig::samples`]), so that an edge crossing it gives a level
//! between the two sides; defocus and the sub-pixel outline of
//! [`crate::servo::Outline::Subpixel`] then see the edges a camera sees.
//!
//! # Speed on a CPU
//!
//! On a machine without a GPU every fragment is shaded in software, so the
//! renderer spends lookups only where they show: the shadow map is fitted
//! each frame to what the camera sees (see the `shadow` module), the shadow
//! lookups are compiled out of the pipeline when shadows are off (a
//! software rasteriser runs both sides of a branch, so a uniform flag would
//! not save them), the soft shadow's four bilinear taps are taken as the
//! nine texels they fall on (each lookup is a gather on a CPU, the frame's
//! dearest instruction), and bodies are drawn near to far so that the
//! table is not shaded under the parts. `cargo bench --bench render` measures frames
//! per second with readback.
//!
//! Choices where the paper is silent: shading is Blinn–Phong in linear
//! light written to an sRGB image; shininess below 1 is treated as 1; the
//! shadow penumbra is set in metres, so that shadows look alike from every
//! camera height while the fitted map's texels change; defocus is a
//! Gaussian point-spread function (not a pillbox) and noise is additive
//! Gaussian on the 8-bit values, both applied on the CPU so that they are
//! identical on every adapter.
//!
//! # Tutorial
//!
//! A yellow cube on the granular table, seen by the overview camera from
//! 40 cm above; the cube's centre lands where the pinhole model says:
//!
//! ```
//! use eyeinhand::nalgebra::{Isometry3, Point3, Vector3};
//! use eyeinhand::sim::render::{overview_camera, project, Intrinsics, RenderConfig, Renderer};
//! use eyeinhand::sim::{Instance, Lighting, Material, MeshId, SceneSnapshot, Surface, TriMesh};
//! use std::sync::Arc;
//!
//! let table = MeshId(0);
//! let cube = MeshId(1);
//! let meshes = [
//!     (table, Arc::new(TriMesh::cuboid([0.3, 0.2, 0.01]))),
//!     (cube, Arc::new(TriMesh::cuboid([0.0125; 3]))),
//! ]
//! .into_iter()
//! .collect();
//! let grey = Material {
//!     colour: [0.35, 0.35, 0.35],
//!     specular: 0.05,
//!     shininess: 8.0,
//!     surface: Surface::Granular { seed: 7, grain: 0.002, contrast: 0.25 },
//!     soiled: false,
//! };
//! let yellow = Material {
//!     colour: [0.9, 0.7, 0.05],
//!     specular: 0.5,
//!     shininess: 40.0,
//!     surface: Surface::Smooth,
//!     soiled: false,
//! };
//! let camera = overview_camera(&Point3::new(0.0, 0.0, 0.0), 0.4, &Intrinsics::default());
//! let scene = SceneSnapshot {
//!     meshes,
//!     textures: Default::default(),
//!     instances: vec![
//!         Instance { mesh: table, pose: Isometry3::translation(0.0, 0.0, -0.01), material: grey },
//!         Instance { mesh: cube, pose: Isometry3::translation(0.05, 0.02, 0.0125), material: yellow },
//!     ],
//!     camera,
//!     lighting: Lighting::default(),
//! };
//!
//! let mut renderer = Renderer::new(RenderConfig::default())?;
//! println!("drawing with {}", renderer.adapter());
//! let image = renderer.render(&scene)?;
//! assert_eq!(image.dimensions(), (320, 240));
//!
//! // The top face's centre is yellow: red and green high, blue well below
//! // them (the specular highlight of the light from above whitens it a bit).
//! let top = project(&camera, &Point3::new(0.05, 0.02, 0.025)).unwrap();
//! let [r, g, b] = image.get_pixel(top.x.round() as u32, top.y.round() as u32).0;
//! assert!(r > 150 && g > 110 && b + 60 < g, "{r} {g} {b}");
//! // Meshes are uploaded once and reused.
//! renderer.render(&scene)?;
//! assert_eq!(renderer.uploaded_meshes(), 2);
//! # Ok::<(), eyeinhand::sim::render::RenderError>(())
//! ```

mod adapter;
mod camera;
mod config;
mod effects;
mod error;
mod granular;
mod renderer;
mod shadow;
mod soiling;
mod texture;

pub use adapter::{AdapterPreference, AdapterSummary};
pub use camera::{Intrinsics, hand_camera, look_at, look_at_pose, overview_camera, project};
pub use config::{Defocus, RenderConfig, RenderConfigBuilder, SensorNoise, Shadows, Soiling};
pub use effects::{apply_defocus, apply_noise};
pub use error::RenderError;
pub use granular::GranularTexture;
pub use renderer::Renderer;
pub use soiling::SOIL_LIGHT;
pub use texture::{MAX_TEXTURE_SIDE, MAX_TILE, MIN_TILE};
