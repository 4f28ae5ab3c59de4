//! Moments and geometric features of a silhouette (paper §4.2, eq. 2–10).
//!
//! The moments of order p + q of a binary image b are (eq. 2)
//!
//! ```text
//! M_pq = ∬ b(x, y) xᵖ yᑫ dx dy
//! ```
//!
//! Here b is taken literally as an area function: each foreground pixel is a
//! unit square, the centre of pixel column i is x = i and of row j is y = j
//! (the renderer's convention), and the integral over each square is exact.
//! So M₀₀ is the pixel count, M₁₀ = Σ x, and a square adds 1/12 to the
//! second moments along each axis (∫ x² over [i − ½, i + ½] = i² + 1/12).
//! With that, rasterised rectangles have their analytic moments exactly,
//! and a one-pixel-wide line still has a finite elongation.
//!
//! - **Height** (area): M₀₀, the paper's height cue.
//! - **Planar position**: the centre of gravity x̄ = M₁₀/M₀₀, ȳ = M₀₁/M₀₀
//!   (eq. 3), in pixels, sub-pixel accurate.
//! - **Orientation**: with the central moments a = M'₂₀, b = 2M'₁₁,
//!   c = M'₀₂ (eq. 4, 6–8), θ = ½·atan2(b, a − c) (eq. 5, 10), computed with
//!   `atan2` so that it is defined for a = c. θ is the angle of the long
//!   axis from the +x axis towards +y (clockwise on screen, since image y
//!   points down), in (−π/2, π/2].
//! - **"Too round"**: the paper drops θ when b ≃ 0 and a ≃ c. The
//!   scale-free measure of that is the anisotropy
//!   `ρ = √((a − c)² + b²) / (a + c)` ∈ [0, 1): it is 0 for a disc or a
//!   square, does not change when the silhouette is scaled or rotated, and
//!   equals (λ₁ − λ₂)/(λ₁ + λ₂) for the principal second moments λ₁ ≥ λ₂.
//!   θ is `None` when ρ is below a tolerance, [`DEFAULT_ROUND_TOLERANCE`]
//!   = 0.1 unless configured, i.e. for an elongation below about 1.1. That
//!   default is above the ρ that pixelation alone gives a rotated square of
//!   side 16 px or more (≤ 0.094) or a disc of radius 8 px or more
//!   (≤ 0.045), so those come out round at any angle.
//! - **Elongation**: √(λ₁/λ₂) = √((1 + ρ)/(1 − ρ)), the ratio of the axes of
//!   the ellipse with the same second moments; a w × h rectangle has
//!   elongation w/h.
//!
//! **Accuracy on rasterised shapes.** The moments are exact for the pixels
//! given; what limits the angle is the rasterisation itself (pixel-centre
//! sampling of a long straight edge adds or drops a whole row of pixels at
//! once). For elongation ≥ 2 the axis comes within 0.5° of the true one for
//! bars ≥ 100 px long and ≥ 6 px wide and for ellipses ≥ 60 px long, at any
//! angle (`tests/algorithms/vision_moments.rs`); a 640×480 hand-camera part is larger.
//!
//! Raw sums up to order two are kept as exact integers, and the central
//! moments are formed from them exactly (M₀₀·M₂₀ − M₁₀² in integer
//! arithmetic) before the one division, so an object far from the origin
//! loses no precision. Third-order moments are accumulated in `f64`.
//!
//! ```
//! use eyeinhand::vision::{Mask, Moments};
//!
//! // A 20×5 bar whose pixels span columns 10..30 and rows 4..9.
//! let mask = Mask::from_fn(40, 12, |x, y| (10..30).contains(&x) && (4..9).contains(&y))?;
//! let moments = Moments::of(&mask);
//! let f = moments.features().expect("not empty");
//! assert_eq!(f.area, 100.0);
//! assert_eq!((f.centroid.x, f.centroid.y), (19.5, 6.0));
//! assert_eq!(f.orientation, Some(0.0));
//! assert!((f.elongation - 4.0).abs() < 1e-12);
//!
//! // A square is "too round" for an orientation.
//! let square = Mask::from_fn(9, 9, |x, y| x > 1 && y > 1 && x < 7 && y < 7)?;
//! assert_eq!(Moments::of(&square).features().unwrap().orientation, None);
//! # Ok::<(), eyeinhand::vision::VisionError>(())
//! ```

use super::runs::runs;
use super::{Mask, VisionError};
use nalgebra::Point2;
use serde::{Deserialize, Serialize};
use std::ops::{Add, Div, Mul, Sub};

/// The default anisotropy below which a silhouette is "too round" for an
/// orientation (see the [module docs](self)).
pub const DEFAULT_ROUND_TOLERANCE: f64 = 0.1;

/// The raw moments of a silhouette up to order three (see the
/// [module docs](self) for the pixel model).
///
/// Deserialisation accepts only sums that a silhouette can have: all zero,
/// or a positive area whose second central moments form a positive definite
/// matrix, so that the features of a loaded value are finite.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(try_from = "MomentsData")]
pub struct Moments {
    /// Exact sums Σ xᵖ yᑫ over pixel centres, order ≤ 2:
    /// [s00, s10, s01, s20, s11, s02].
    exact: [u128; 6],
    /// Sums over pixel centres of order 3: [s30, s21, s12, s03].
    third: [f64; 4],
}

/// The serialised form, validated into [`Moments`] on load.
#[derive(Deserialize)]
struct MomentsData {
    exact: [u128; 6],
    third: [f64; 4],
}

impl TryFrom<MomentsData> for Moments {
    type Error = VisionError;

    fn try_from(d: MomentsData) -> Result<Self, VisionError> {
        let m = Moments {
            exact: d.exact,
            third: d.third,
        };
        let empty = m.exact == [0; 6] && m.third == [0.0; 4];
        // Every pixel square adds 1/12 to both central second moments, so a
        // real silhouette's (a, b, c) is positive definite.
        let sound = m.third.iter().all(|v| v.is_finite())
            && m.central_second()
                .is_some_and(|(a, b, c)| a > 0.0 && c > 0.0 && a * c - 0.25 * b * b > 0.0)
            && m.elongation().is_some_and(f64::is_finite);
        if empty || sound {
            Ok(m)
        } else {
            Err(VisionError::Inconsistent { what: "moments" })
        }
    }
}

/// Area, centre of gravity, orientation and elongation of a silhouette
/// (paper §4.2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GeometricFeatures {
    /// M₀₀: the number of foreground pixels (the height cue).
    pub area: f64,
    /// The centre of gravity (eq. 3), in pixels; the centre of pixel column
    /// i is x = i.
    pub centroid: Point2<f64>,
    /// The long axis' angle θ (eq. 10), radians in (−π/2, π/2] from +x
    /// towards +y; `None` when the silhouette is too round.
    pub orientation: Option<f64>,
    /// √(λ₁/λ₂) ≥ 1, the axis ratio of the equivalent ellipse.
    pub elongation: f64,
}

impl Moments {
    /// The moments of the foreground of `mask`.
    pub fn of(mask: &Mask) -> Moments {
        // A row's sums are at most Σ_{x<w} x³ = (w(w − 1)/2)², which fits
        // u64 for w ≤ 2¹⁶: then each power sum is one multiply, not u128's
        // three, and each conversion to f64 one instruction, not a call.
        if mask.width() <= 1 << 16 {
            Self::of_rows::<u64>(mask)
        } else {
            Self::of_rows::<u128>(mask)
        }
    }

    /// [`of`](Self::of) with each row's sums in `S`, wide enough for them.
    fn of_rows<S: RowSum>(mask: &Mask) -> Moments {
        let w = mask.width() as usize;
        let mut m = Moments::default();
        for (y, row) in mask.as_slice().chunks_exact(w).enumerate() {
            // Per-row sums Σ1, Σx, Σx², Σx³ from the runs' closed forms.
            let mut sums = [S::ZERO; 4];
            for (start, end) in runs(row) {
                let (a, b) = (power_sums(S::of(start)), power_sums(S::of(end)));
                for ((s, b), a) in sums.iter_mut().zip(b).zip(a) {
                    *s = *s + (b - a);
                }
            }
            if sums[0] == S::ZERO {
                continue;
            }
            let [n, sx, sxx, _] = sums.map(Into::<u128>::into);
            let yy = y as u128;
            m.exact[0] += n;
            m.exact[1] += sx;
            m.exact[2] += n * yy;
            m.exact[3] += sxx;
            m.exact[4] += sx * yy;
            m.exact[5] += n * yy * yy;
            let [n, sx, sxx, sxxx] = sums.map(S::to_f64);
            let yf = y as f64;
            m.third[0] += sxxx;
            m.third[1] += sxx * yf;
            m.third[2] += sx * yf * yf;
            m.third[3] += n * yf * yf * yf;
        }
        m
    }

    /// M₀₀, the area in pixels.
    pub fn area(&self) -> f64 {
        self.exact[0] as f64
    }

    /// The raw moment M_pq of eq. 2 for p + q ≤ 3, integrated over the
    /// pixel squares; `None` for a higher order.
    pub fn raw(&self, p: u32, q: u32) -> Option<f64> {
        let [s00, s10, s01, s20, s11, s02] = self.exact.map(|v| v as f64);
        let [s30, s21, s12, s03] = self.third;
        let twelfth = 1.0 / 12.0;
        Some(match (p, q) {
            (0, 0) => s00,
            (1, 0) => s10,
            (0, 1) => s01,
            (2, 0) => s20 + s00 * twelfth,
            (1, 1) => s11,
            (0, 2) => s02 + s00 * twelfth,
            (3, 0) => s30 + s10 * 0.25,
            (2, 1) => s21 + s01 * twelfth,
            (1, 2) => s12 + s10 * twelfth,
            (0, 3) => s03 + s01 * 0.25,
            _ => return None,
        })
    }

    /// The centre of gravity (eq. 3); `None` for an empty silhouette.
    pub fn centroid(&self) -> Option<Point2<f64>> {
        let [s00, s10, s01, ..] = self.exact;
        (s00 > 0).then(|| Point2::new(s10 as f64 / s00 as f64, s01 as f64 / s00 as f64))
    }

    /// The central second moments (a, b, c) of eq. 6–8: a = M'₂₀,
    /// b = 2·M'₁₁, c = M'₀₂; `None` for an empty silhouette.
    pub fn central_second(&self) -> Option<(f64, f64, f64)> {
        let [s00, s10, s01, s20, s11, s02] = self.exact;
        if s00 == 0 {
            return None;
        }
        let n = s00 as f64;
        // n·M'_pq = n·s_pq − s_p0·s_0q, exact where it fits in an i128.
        let centred = |s_pq: u128, s_p: u128, s_q: u128| -> f64 {
            let exact = (|| {
                let lhs = i128::try_from(s00.checked_mul(s_pq)?).ok()?;
                let rhs = i128::try_from(s_p.checked_mul(s_q)?).ok()?;
                Some((lhs - rhs) as f64 / n)
            })();
            exact.unwrap_or_else(|| s_pq as f64 - (s_p as f64) * (s_q as f64) / n)
        };
        let a = centred(s20, s10, s10) + n / 12.0;
        let b = 2.0 * centred(s11, s10, s01);
        let c = centred(s02, s01, s01) + n / 12.0;
        Some((a, b, c))
    }

    /// The anisotropy ρ = √((a − c)² + b²)/(a + c) ∈ [0, 1) (see the
    /// [module docs](self)); `None` for an empty silhouette.
    pub fn anisotropy(&self) -> Option<f64> {
        let (a, b, c) = self.central_second()?;
        Some(((a - c).hypot(b) / (a + c)).clamp(0.0, 1.0))
    }

    /// The orientation θ = ½·atan2(b, a − c) of eq. 10, radians in
    /// (−π/2, π/2]; `None` for an empty silhouette or one whose
    /// [anisotropy](Self::anisotropy) is below `round_tolerance`.
    pub fn orientation(&self, round_tolerance: f64) -> Option<f64> {
        let (a, b, c) = self.central_second()?;
        if self.anisotropy()? < round_tolerance {
            return None;
        }
        let theta = 0.5 * b.atan2(a - c);
        // atan2 returns −π for (−0, negative); fold it onto +π/2.
        Some(if theta <= -std::f64::consts::FRAC_PI_2 {
            -theta
        } else {
            theta
        })
    }

    /// The elongation √(λ₁/λ₂) ≥ 1; `None` for an empty silhouette.
    pub fn elongation(&self) -> Option<f64> {
        let (a, b, c) = self.central_second()?;
        let root = (a - c).hypot(b);
        let major = 0.5 * (a + c + root);
        // λ₂ from the determinant: the difference of two near-equal sums
        // would lose the digits of a thin silhouette's small axis.
        let minor = (a * c - 0.25 * b * b) / major;
        Some((major / minor).sqrt().max(1.0))
    }

    /// Area, centroid, orientation (with [`DEFAULT_ROUND_TOLERANCE`]) and
    /// elongation; `None` for an empty silhouette.
    pub fn features(&self) -> Option<GeometricFeatures> {
        self.features_with(DEFAULT_ROUND_TOLERANCE)
    }

    /// Like [`features`](Self::features) with a given "too round"
    /// tolerance.
    pub fn features_with(&self, round_tolerance: f64) -> Option<GeometricFeatures> {
        Some(GeometricFeatures {
            area: self.area(),
            centroid: self.centroid()?,
            orientation: self.orientation(round_tolerance),
            elongation: self.elongation()?,
        })
    }
}

/// Checks a "too round" tolerance: finite, in [0, 1).
pub(super) fn check_round_tolerance(tolerance: f64) -> Result<(), VisionError> {
    if !(0.0..1.0).contains(&tolerance) {
        return Err(VisionError::InvalidParameter {
            name: "round_tolerance",
            value: tolerance.to_string(),
            expected: "a number in [0, 1)",
        });
    }
    Ok(())
}

/// An unsigned integer type for the sums of one mask row.
trait RowSum:
    Copy
    + PartialEq
    + Into<u128>
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
{
    const ZERO: Self;
    /// A column index, a row length or a small constant.
    fn of(x: usize) -> Self;
    /// The nearest `f64`, as `as` rounds.
    fn to_f64(self) -> f64;
}

/// The same impl for each width, as `as` converts either.
macro_rules! row_sum {
    ($($t:ty),*) => {$(
        impl RowSum for $t {
            const ZERO: Self = 0;
            fn of(x: usize) -> Self {
                x as $t
            }
            fn to_f64(self) -> f64 {
                self as f64
            }
        }
    )*};
}

row_sum!(u64, u128);

/// [n, Σ_{x < n} x, Σ_{x < n} x², Σ_{x < n} x³ = (Σ_{x < n} x)²].
fn power_sums<S: RowSum>(n: S) -> [S; 4] {
    if n == S::ZERO {
        return [S::ZERO; 4];
    }
    let m = n - S::of(1);
    let s1 = n * m / S::of(2);
    let s2 = m * n * (S::of(2) * m + S::of(1)) / S::of(6);
    [n, s1, s2, s1 * s1]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn power_sums_match_their_loops() {
        for n in 0..200u128 {
            let loops = [
                n,
                (0..n).sum::<u128>(),
                (0..n).map(|x| x * x).sum::<u128>(),
                (0..n).map(|x| x * x * x).sum::<u128>(),
            ];
            assert_eq!(power_sums(n), loops);
            assert_eq!(power_sums(n as u64).map(u128::from), loops);
        }
        // The widest row the u64 sums are used for.
        let w = 1u64 << 16;
        assert_eq!(power_sums(w).map(u128::from), power_sums(u128::from(w)));
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig { cases: 128, failure_persistence: None, ..Default::default() })]

        /// The u64 row sums against the u128 ones, bit for bit.
        #[test]
        fn narrow_row_sums_equal_wide_ones(
            w in 1u32..400,
            h in 1u32..8,
            bits in proptest::collection::vec(proptest::prelude::any::<bool>(), 1..3200),
        ) {
            let mask = Mask::from_fn(w, h, |x, y| bits[((y * w + x) as usize) % bits.len()]).unwrap();
            proptest::prop_assert_eq!(Moments::of_rows::<u64>(&mask), Moments::of_rows::<u128>(&mask));
        }
    }

    /// A row too wide for the u64 sums takes the u128 ones, whose values a
    /// pixel loop gives.
    #[test]
    fn a_row_wider_than_u64_sums_is_exact() {
        let w = (1u32 << 16) + 5;
        let mask = Mask::from_fn(w, 2, |x, y| y == 1 && (x % 3 == 0 || x > w - 40)).unwrap();
        let m = Moments::of(&mask);
        let on = (0..u128::from(w)).filter(|&x| x % 3 == 0 || x > u128::from(w) - 40);
        let naive = on.fold([0u128; 4], |[n, s1, s2, s3], x| {
            [n + 1, s1 + x, s2 + x * x, s3 + x * x * x]
        });
        assert_eq!(
            m.exact,
            [naive[0], naive[1], naive[0], naive[2], naive[1], naive[0]]
        );
        assert_eq!(
            m.third,
            [
                naive[3] as f64,
                naive[2] as f64,
                naive[1] as f64,
                naive[0] as f64
            ]
        );
    }

    #[test]
    fn empty_mask_has_no_features_and_no_nan() {
        let m = Moments::of(&Mask::new(7, 3).unwrap());
        assert_eq!(m.area(), 0.0);
        assert_eq!(m.features(), None);
        assert_eq!(m.orientation(0.0), None);
        assert_eq!(m.raw(1, 1), Some(0.0));
    }

    #[test]
    fn single_pixel_is_round_and_finite() {
        let mask = Mask::from_fn(3, 3, |x, y| x == 1 && y == 2).unwrap();
        let f = Moments::of(&mask).features().unwrap();
        assert_eq!((f.area, f.centroid.x, f.centroid.y), (1.0, 1.0, 2.0));
        assert_eq!(f.orientation, None);
        assert_eq!(f.elongation, 1.0);
    }

    #[test]
    fn vertical_bar_is_at_plus_half_pi() {
        let mask =
            Mask::from_fn(10, 30, |x, y| (4..6).contains(&x) && (2..28).contains(&y)).unwrap();
        let theta = Moments::of(&mask).orientation(0.05).unwrap();
        assert_eq!(theta, std::f64::consts::FRAC_PI_2);
    }

    #[test]
    fn tolerance_outside_unit_interval_is_rejected() {
        assert!(check_round_tolerance(0.05).is_ok());
        for bad in [-0.1, 1.0, f64::NAN, f64::INFINITY] {
            assert!(check_round_tolerance(bad).is_err());
        }
    }
}
