use thiserror::Error;

/// Why rendering failed.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum RenderError {
    /// No graphics adapter at all.
    #[error("no graphics adapter found: {remedy}")]
    NoAdapter {
        /// What to install or set.
        remedy: String,
    },
    /// The adapter refused to open a device.
    #[error("the adapter {adapter} could not open a device: {reason}")]
    Device {
        /// Name of the adapter.
        adapter: String,
        /// What wgpu reported.
        reason: String,
    },
    /// A renderer setting out of range.
    #[error("invalid render configuration: {reason}")]
    InvalidConfig {
        /// Which setting and why.
        reason: String,
    },
    /// A camera the pinhole model cannot draw from.
    #[error("invalid camera: {reason}")]
    InvalidCamera {
        /// Which parameter and why.
        reason: String,
    },
    /// A light that is not finite or has no direction.
    #[error("invalid lighting: {reason}")]
    InvalidLighting {
        /// Which parameter and why.
        reason: String,
    },
    /// A mesh that cannot be drawn (mis-sized, out-of-range index, NaN).
    #[error("invalid mesh {id}: {reason}")]
    InvalidMesh {
        /// The mesh's [`crate::sim::MeshId`] number.
        id: u64,
        /// What is wrong with it.
        reason: String,
    },
    /// An instance names a mesh that is neither in the snapshot nor uploaded.
    #[error("instance {instance} uses mesh {id}, which the snapshot does not contain")]
    MissingMesh {
        /// Index of the instance in [`crate::sim::SceneSnapshot::instances`].
        instance: usize,
        /// The missing [`crate::sim::MeshId`] number.
        id: u64,
    },
    /// An instance names a texture that is neither in the snapshot nor
    /// uploaded.
    #[error("instance {instance} uses texture {id}, which the snapshot does not contain")]
    MissingTexture {
        /// Index of the instance in [`crate::sim::SceneSnapshot::instances`].
        instance: usize,
        /// The missing [`crate::sim::TextureId`] number.
        id: u64,
    },
    /// A texture image that cannot be drawn (empty or too large).
    #[error("invalid texture {id}: {reason}")]
    InvalidTexture {
        /// The texture's [`crate::sim::TextureId`] number.
        id: u64,
        /// What is wrong with it.
        reason: String,
    },
    /// An instance with a non-finite pose or an out-of-range material.
    #[error("invalid instance {instance}: {reason}")]
    InvalidInstance {
        /// Index of the instance in [`crate::sim::SceneSnapshot::instances`].
        instance: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// The GPU reported an error while drawing or reading back.
    #[error("GPU error: {reason}")]
    Gpu {
        /// What wgpu reported.
        reason: String,
    },
}
