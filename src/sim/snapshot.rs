//! What the renderer draws: a self-contained description of the scene at one
//! instant, produced by the testbed and consumed by [`super::render`].

use super::mesh::TriMesh;
use image::RgbImage;
use nalgebra::{Isometry3, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;

/// Stable identity of a mesh across snapshots: a renderer uploads the mesh of
/// an id once and reuses it for every later frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct MeshId(pub u64);

/// Stable identity of a texture image across snapshots: a renderer uploads
/// the image of an id once and reuses it while the snapshot's image of that
/// id stays the same.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct TextureId(pub u64);

/// How a surface looks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Diffuse colour, linear RGB in [0, 1].
    #[serde(alias = "color")]
    pub colour: [f32; 3],
    /// Strength of the specular highlight in [0, 1]; 0 is matte.
    pub specular: f32,
    /// Blinn–Phong exponent of the highlight; larger is sharper.
    pub shininess: f32,
    /// Surface texture.
    pub surface: Surface,
    /// Whether the renderer's soiling
    /// ([`RenderConfig::soiling`](super::render::RenderConfig::soiling))
    /// dirties it: a [`Surface::Smooth`] surface with stains, a textured
    /// one with dust. The testbed soils the parts and the table, not the
    /// arm. Absent from a saved material: `false`.
    #[serde(default)]
    pub soiled: bool,
}

/// A procedural surface texture.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Surface {
    /// Uniform colour.
    Smooth,
    /// The granular grey of the paper's table: value noise of the given grain
    /// size, modulating the colour by ± `contrast`, fixed by `seed`.
    Granular {
        /// Seed of the noise.
        seed: u64,
        /// Grain size, metres.
        grain: f32,
        /// Relative brightness variation in [0, 1].
        contrast: f32,
    },
    /// An image of [`SceneSnapshot::textures`] tiled over the surface's
    /// body-frame x–y plane, multiplying [`Material::colour`], with the
    /// granular noise of [`Surface::Granular`] on top. Texel (0, 0)'s
    /// corner is at the body origin; the image's rows (its column index
    /// growing) run along the body x axis turned by `rotation` about z, its
    /// columns along the turned y axis; one tile spans `tile` metres along
    /// both. The image is
    /// filtered trilinearly from its mipmaps, so a far view shows its
    /// average colour, not aliasing.
    Image {
        /// Which image of [`SceneSnapshot::textures`].
        texture: TextureId,
        /// Side of one tile, metres, in
        /// [`MIN_TILE`](super::render::MIN_TILE)`..=`[`MAX_TILE`](super::render::MAX_TILE).
        tile: f32,
        /// Turn of the tiling about the body z axis, radians, finite.
        rotation: f32,
        /// Seed of the granular noise.
        seed: u64,
        /// Grain size of the noise, metres, positive.
        grain: f32,
        /// Relative brightness variation of the noise in [0, 1]; 0 for none.
        contrast: f32,
    },
}

/// One mesh placed in the world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Instance {
    /// Which mesh of [`SceneSnapshot::meshes`].
    pub mesh: MeshId,
    /// Body-to-world pose.
    pub pose: Isometry3<f64>,
    /// Its look.
    pub material: Material,
}

/// An ideal pinhole camera.
///
/// The camera frame has x to the right of the image, y down and z along the
/// optical axis (out of the lens). A point (X, Y, Z) in that frame lands at
/// image coordinates `u = fx·X/Z + cx`, `v = fy·Y/Z + cy`, in pixels, where
/// the centre of pixel column i is u = i and of row j is v = j — the same
/// coordinates in which [`crate::vision`] reports centroids.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PinholeCamera {
    /// Camera-to-world pose.
    pub pose: Isometry3<f64>,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Focal length along u, pixels.
    pub fx: f64,
    /// Focal length along v, pixels.
    pub fy: f64,
    /// Principal point, u, pixels.
    pub cx: f64,
    /// Principal point, v, pixels.
    pub cy: f64,
    /// Near clipping distance, metres.
    pub near: f64,
    /// Far clipping distance, metres.
    pub far: f64,
}

/// One directional light and the ambient term.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Lighting {
    /// Direction the light travels, world frame (need not be unit length).
    pub direction: Vector3<f64>,
    /// Colour of the light, linear RGB in [0, 1].
    #[serde(alias = "color")]
    pub colour: [f32; 3],
    /// Intensity multiplier of the directional light.
    pub intensity: f32,
    /// Ambient intensity, a fraction of the diffuse colour lit from everywhere.
    pub ambient: f32,
}

impl Default for Lighting {
    /// Light from above and a little to the side, white, intensity 1,
    /// ambient 0.3.
    fn default() -> Self {
        Self {
            direction: Vector3::new(0.3, 0.2, -1.0),
            colour: [1.0, 1.0, 1.0],
            intensity: 1.0,
            ambient: 0.3,
        }
    }
}

/// Everything needed to draw one frame.
///
/// Meshes are shared (`Arc`) so that a snapshot per frame costs no copies.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneSnapshot {
    /// The meshes the instances use, by id.
    pub meshes: BTreeMap<MeshId, Arc<TriMesh>>,
    /// The images of the instances' [`Surface::Image`] surfaces, by id,
    /// each at most [`MAX_TEXTURE_SIDE`](super::render::MAX_TEXTURE_SIDE)
    /// pixels on a side; empty where no surface has one.
    pub textures: BTreeMap<TextureId, Arc<RgbImage>>,
    /// What is where.
    pub instances: Vec<Instance>,
    /// The camera to draw from.
    pub camera: PinholeCamera,
    /// The light.
    pub lighting: Lighting,
}
