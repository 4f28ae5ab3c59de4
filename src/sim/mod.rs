//! The simulated PUMA 260 cell (feature `sim`).

mod error;
pub mod mesh;
pub mod render;
pub mod snapshot;

pub use error::SimError;
pub use mesh::TriMesh;
pub use snapshot::{Instance, Lighting, Material, MeshId, PinholeCamera, SceneSnapshot, Surface};
