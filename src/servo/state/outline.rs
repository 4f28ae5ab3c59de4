//! Where the silhouette's outline is taken to lie ([`Outline`]).

use super::*;

/// Where a [`StateEncoder`] takes the silhouette's outline to lie, for the
/// area that codes height and the crop that the eigenspace codes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Outline {
    /// At the thresholded silhouette's pixels: the area is their count and
    /// the crop reads them. What an encoder taught from silhouettes alone
    /// ([`StateEncoder::from_goal_views`]) uses, and what encoders saved
    /// before the choice existed load with. Defocus and a changed light
    /// move this outline by a pixel, which reads as a millimetre or two of
    /// height.
    Thresholded,
    /// Placed to a fraction of a pixel, so that focus and light do not move
    /// it: the default. The area is measured with the outline at each
    /// edge's half contrast in linear light ([`crate::vision::subpixel_area()`]):
    /// blind to defocus and to the light's intensity and angle. The
    /// eigenspace crop reads the silhouette's coverage, the threshold's
    /// crossing anti-aliased ([`crate::vision::subpixel_coverage`]), so
    /// the orientation code moves continuously with the part rather than
    /// in jumps as edges cross pixel centres. It reads the image, so states
    /// come from [`StateEncoder::encode`], [`StateEncoder::observe`] or
    /// [`StateEncoder::encode_view`].
    #[default]
    Subpixel,
}

impl Outline {
    /// What an encoder saved before the choice existed was taught with.
    pub(super) fn saved_before_the_choice() -> Self {
        Outline::Thresholded
    }
}
