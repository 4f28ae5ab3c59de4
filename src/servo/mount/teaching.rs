//! Teaching the [mount check](super): the mean edges of the goal view
//! and the teaching sweep's images, weighted by how consistently they
//! stood still.

use super::edges::EdgeField;
use super::finger::FingerTemplate;
use super::{MAX_SIDE, MIN_SIDE, MountCheck, MountCheckConfig, MountReference};
use crate::servo::ServoError;
use image::RgbImage;

/// The consistency of an edge over the teaching images (the length of its
/// mean over its mean length) below which it is not the fingers'.
const CONSISTENT: f32 = 0.6;

/// The template magnitude of a clear edge (a strong edge has about 0.3 to
/// 0.6 after the 3 × 3 mean).
pub(super) const CLEAR_EDGE: f32 = 0.25;

/// The least share of a finger's template that must be clear edges: 0.5 %,
/// a few hundred pixels' worth of the fingers' outline in the default view;
/// a view without fingers, whose edges all moved in the sweep, has none.
const MIN_EDGE_SHARE: f64 = 0.005;

/// A [`MountCheck`] being taught: the goal view's edges and those of the
/// teaching images added so far ([`MountCheck::teaching`]).
#[derive(Debug)]
pub struct MountTeaching {
    config: MountCheckConfig,
    size: (u32, u32),
    columns: usize,
    sum: Vec<f32>,
    /// The sum of the field's magnitudes, a value a pixel.
    magnitudes: Vec<f32>,
    w: usize,
    h: usize,
    images: usize,
}

impl MountTeaching {
    /// Adds one teaching image (of the goal view's size, else
    /// [`ServoError::ImageSize`]).
    pub fn add(&mut self, image: &RgbImage) -> Result<(), ServoError> {
        if image.dimensions() != self.size {
            return Err(ServoError::ImageSize {
                expected: self.size,
                found: image.dimensions(),
            });
        }
        let f = EdgeField::of(image, self.columns);
        self.sum.iter_mut().zip(&f.v).for_each(|(s, v)| *s += v);
        self.magnitudes
            .iter_mut()
            .zip(f.magnitudes())
            .for_each(|(s, m)| *s += m);
        self.images += 1;
        Ok(())
    }

    /// The check: the mean edges of the images taught, one template for
    /// each half of the strip. Fails with [`ServoError::Corrupt`] if no
    /// edges are in either half (no fingers in view).
    pub fn finish(self) -> Result<MountCheck, ServoError> {
        let n = self.images as f32;
        // An edge that stood still in every teaching image has a mean as
        // long as its mean magnitude (consistency 1); the table's texture
        // and the parts, moving under the camera, have about 1/√n. Edges
        // below `CONSISTENT` are dropped, above it weighted up to 1.
        let mut mean: Vec<f32> = self.sum.iter().map(|s| s / n).collect();
        if self.images > 1 {
            for (i, &m) in self.magnitudes.iter().enumerate() {
                let (a, b) = (self.sum[2 * i], self.sum[2 * i + 1]);
                let c = if m > 0.0 { a.hypot(b) / m } else { 0.0 };
                let weight = ((c - CONSISTENT) / (1.0 - CONSISTENT)).clamp(0.0, 1.0);
                mean[2 * i] *= weight;
                mean[2 * i + 1] *= weight;
            }
        }
        // One finger in each half of the strip, with an even size for the
        // coarse level.
        let half = (self.h / 2) & !1;
        let w = self.w & !1;
        let finger = |y0: usize, h: usize| {
            let mut field = Vec::with_capacity(2 * w * h);
            for y in y0..y0 + h {
                field.extend_from_slice(&mean[2 * y * self.w..2 * (y * self.w + w)]);
            }
            FingerTemplate {
                x0: 0,
                y0,
                w,
                h,
                field,
            }
        };
        let fingers = [finger(0, half), finger(self.h - half, half)];
        // A finger is a set of edges that stood still: at least
        // `MIN_EDGE_SHARE` of its half of the strip must hold a clear one.
        let edges = |f: &FingerTemplate| {
            f.field
                .chunks_exact(2)
                .filter(|p| p[0].hypot(p[1]) > CLEAR_EDGE)
                .count()
        };
        if fingers
            .iter()
            .any(|f| (edges(f) as f64) < MIN_EDGE_SHARE * (f.w * f.h) as f64)
        {
            return Err(ServoError::Corrupt(
                "mount check: no edges of the fingers in the strip".into(),
            ));
        }
        Ok(MountCheck {
            config: self.config,
            size: self.size,
            fingers,
            reference: MountReference::default(),
        })
    }
}

impl MountCheck {
    /// Starts teaching the check from the goal view `goal`; the teaching
    /// sweep's images are then [added](MountTeaching::add). Without them
    /// the table and the part around the fingers stay in the template.
    pub fn teaching(
        goal: &RgbImage,
        config: MountCheckConfig,
    ) -> Result<MountTeaching, ServoError> {
        config.validate()?;
        let size = goal.dimensions();
        if !(MIN_SIDE..=MAX_SIDE).contains(&size.0) || !(MIN_SIDE..=MAX_SIDE).contains(&size.1) {
            return Err(ServoError::InvalidConfig {
                name: "mount check image side",
                value: f64::from(size.0.min(size.1)),
                expected: "32 to 8192 pixels",
            });
        }
        let columns = ((f64::from(size.0 / 2) * config.strip).ceil() as usize).max(2);
        let f = EdgeField::of(goal, columns);
        Ok(MountTeaching {
            config,
            size,
            columns,
            magnitudes: f.magnitudes().collect(),
            sum: f.v,
            w: f.w,
            h: f.h,
            images: 1,
        })
    }

    /// The check taught from the goal view `goal` and the images of the
    /// teaching sweep `teaching` ([`teaching`](Self::teaching), every
    /// image [added](MountTeaching::add), [finished](MountTeaching::finish)).
    pub fn teach(
        goal: &RgbImage,
        teaching: &[RgbImage],
        config: MountCheckConfig,
    ) -> Result<Self, ServoError> {
        let mut t = Self::teaching(goal, config)?;
        for image in teaching {
            t.add(image)?;
        }
        t.finish()
    }
}
