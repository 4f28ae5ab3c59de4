//! Appearance-based orientation coding (paper §5): the general automatic
//! coding of a part's rotation that works for parts of any shape, including
//! those without a long axis that the moments of §4.2 can name.
//!
//! The pipeline, offline then online:
//! 1. [`Eigenspace::train`] — PCA of a rotation sequence of crops centred on
//!    the centroid (Fig. 9) by the snapshot method (§5.1–5.2);
//! 2. [`OrientationCoding::search`] — which atan2 pairs of principal
//!    components (eq. 11) encode the rotation uniquely, counting periods
//!    by [`period_count`] (Fig. 7) and selecting as §5.5 says;
//! 3. online, [`Eigenspace::project`] then [`OrientationCoding::encode`]
//!    give the controller input, and [`OrientationCoding::decode`] an angle.
//!
//! # Tutorial
//!
//! An asymmetric part (a bar with a notch in one end) turned in 10° steps:
//!
//! ```
//! use eyeinhand::eigen::{
//!     Coding, CodingConfig, Eigenspace, EigenspaceConfig, OrientationCoding,
//! };
//! use eyeinhand::vision::Mask;
//!
//! let view = |a: f64| {
//!     Mask::from_fn(33, 33, |x, y| {
//!         let (dx, dy) = (x as f64 - 16.0, y as f64 - 16.0);
//!         let u = a.cos() * dx + a.sin() * dy;
//!         let w = -a.sin() * dx + a.cos() * dy;
//!         let bar = u.abs() < 13.0 && w.abs() < 4.0;
//!         let notch = u > 5.0 && w > 0.0;
//!         bar && !notch
//!     })
//!     .unwrap()
//! };
//! let angles = OrientationCoding::uniform_angles(36);
//! let views: Vec<Mask> = angles.iter().map(|&a| view(a)).collect();
//! let space = Eigenspace::train(&views, &EigenspaceConfig { components: 8, ..Default::default() })?;
//! let projections: Vec<Vec<f64>> =
//!     views.iter().map(|v| space.project(v)).collect::<Result<_, _>>()?;
//! let coding = OrientationCoding::search(&projections, &angles, &CodingConfig::default())?;
//! assert_eq!(coding.symmetry(), 1);
//! assert!(!matches!(coding.coding(), Coding::FirstComponents(_)));
//! // Online: a view between the training angles.
//! let truth = 47f64.to_radians();
//! let estimate = coding.decode(&space.project(&view(truth))?)?;
//! assert!((estimate.angle - truth).abs() < 5f64.to_radians());
//! # Ok::<(), eyeinhand::eigen::EigenError>(())
//! ```

mod coding;
mod dense;
mod error;
mod gram;
mod leading;
mod pca;
mod period;
mod sample;

pub use coding::{AngleEstimate, Coding, CodingConfig, OrientationCoding, PairPeriod};
pub use error::EigenError;
pub use pca::{
    Eigenspace, EigenspaceConfig, MAX_COMPONENTS, MAX_PROJECTION_MAGNITUDE, MAX_SAMPLE_MAGNITUDE,
    MAX_TRAINING_SAMPLES,
};
pub use period::{KeyFigures, MonotonousDirection, period_count};
pub use sample::Sample;
