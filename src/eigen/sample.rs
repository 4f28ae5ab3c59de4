//! What the eigenspace accepts as one training or query sample.
//!
//! A sample is an image of m pixels with its rows stacked (paper §5.2): a
//! grey crop as a `&[f64]` or `Vec<f64>`, or a binary silhouette as a
//! [`Mask`]. Masks also expose their bytes, which lets training take an
//! exact, bit-packed route to the Gram matrix (see [`Eigenspace`]).
//!
//! [`Eigenspace`]: super::Eigenspace

use crate::vision::Mask;

/// One image vector `x` of m stacked pixel values.
pub trait Sample {
    /// Number of pixels m.
    fn pixel_count(&self) -> usize;

    /// Writes the m pixel values, as f64, into `out` (of length m).
    fn write_f64(&self, out: &mut [f64]);

    /// The pixels as bytes that are each 0 or 1, where the sample is binary.
    fn binary(&self) -> Option<&[u8]> {
        None
    }

    /// Position of the first NaN or infinity, if any.
    fn first_non_finite(&self) -> Option<usize>;

    /// The m pixel values, where the sample holds them as f64: training
    /// then reads them where they lie instead of copying them. Default
    /// `None`.
    fn as_f64(&self) -> Option<&[f64]> {
        None
    }
}

impl Sample for [f64] {
    fn pixel_count(&self) -> usize {
        self.len()
    }

    fn as_f64(&self) -> Option<&[f64]> {
        Some(self)
    }

    fn write_f64(&self, out: &mut [f64]) {
        out.copy_from_slice(self);
    }

    fn first_non_finite(&self) -> Option<usize> {
        self.iter().position(|v| !v.is_finite())
    }
}

impl Sample for Vec<f64> {
    fn pixel_count(&self) -> usize {
        self.len()
    }

    fn as_f64(&self) -> Option<&[f64]> {
        Some(self)
    }

    fn write_f64(&self, out: &mut [f64]) {
        out.copy_from_slice(self);
    }

    fn first_non_finite(&self) -> Option<usize> {
        self.as_slice().first_non_finite()
    }
}

impl Sample for Mask {
    fn pixel_count(&self) -> usize {
        self.as_slice().len()
    }

    fn write_f64(&self, out: &mut [f64]) {
        for (o, &v) in out.iter_mut().zip(self.as_slice()) {
            *o = f64::from(v);
        }
    }

    fn binary(&self) -> Option<&[u8]> {
        Some(self.as_slice())
    }

    fn first_non_finite(&self) -> Option<usize> {
        None
    }
}

impl<T: Sample + ?Sized> Sample for &T {
    fn pixel_count(&self) -> usize {
        (**self).pixel_count()
    }

    fn write_f64(&self, out: &mut [f64]) {
        (**self).write_f64(out);
    }

    fn binary(&self) -> Option<&[u8]> {
        (**self).binary()
    }

    fn first_non_finite(&self) -> Option<usize> {
        (**self).first_non_finite()
    }

    fn as_f64(&self) -> Option<&[f64]> {
        (**self).as_f64()
    }
}
