//! The coarse map: overview-image position → tool motion from the survey
//! pose, learned from the arm's own motions.

use super::PickError;
use crate::persist::{self, Persist, PersistError};
use nalgebra::{DMatrix, Point2, Vector2};
use serde::{Deserialize, Serialize};

/// Largest overview pixel coordinate a [`CoarseMap`] takes, either sign:
/// 10⁶ pixels, beyond any camera's image.
pub const MAX_COARSE_PIXEL: f64 = 1e6;

/// Largest tool translation of a [`CoarseSample`], metres, either sign:
/// 10 m, beyond any arm's reach.
pub const MAX_COARSE_MOTION: f64 = 10.0;

/// Most samples a [`CoarseMap`] is fitted to: 10,000 (its fit is a
/// singular value decomposition of a samples × 3 matrix).
pub const MAX_COARSE_SAMPLES: usize = 10_000;

/// One observation: a part seen at `pixel` in the overview image, and the
/// tool translation (x, y in the survey pose's tool frame, metres) that
/// brought the tool above it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CoarseSample {
    /// Where the overview image saw the part, pixels.
    pub pixel: Point2<f64>,
    /// The translation from the survey pose to above the part, metres.
    pub motion: Vector2<f64>,
}

/// The affine map pixel → tool translation, fitted by least squares to
/// [`CoarseSample`]s (a camera looking down on a flat table maps the table
/// plane to the image by a near-affine transform; no camera model is
/// used, only these pairs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "MapData", into = "MapData")]
pub struct CoarseMap {
    samples: Vec<CoarseSample>,
    /// Rows: x and y; columns: u, v, 1.
    affine: [[f64; 3]; 2],
    /// Root-mean-square residual of the fit, metres.
    residual: f64,
}

#[derive(Serialize, Deserialize)]
struct MapData {
    samples: Vec<CoarseSample>,
}

impl From<CoarseMap> for MapData {
    fn from(m: CoarseMap) -> Self {
        MapData { samples: m.samples }
    }
}

impl TryFrom<MapData> for CoarseMap {
    type Error = PickError;
    fn try_from(d: MapData) -> Result<Self, PickError> {
        CoarseMap::fit(&d.samples)
    }
}

impl CoarseMap {
    /// Fits the map to `samples`: at least three, not all on one line,
    /// pixels within ±[`MAX_COARSE_PIXEL`] and motions within
    /// ±[`MAX_COARSE_MOTION`]. Errors: [`PickError::CoarseMap`] otherwise.
    pub fn fit(samples: &[CoarseSample]) -> Result<Self, PickError> {
        let bad = |why: &str| Err(PickError::CoarseMap(why.to_owned()));
        if samples.len() < 3 {
            return bad("at least three samples are needed");
        }
        if samples.len() > MAX_COARSE_SAMPLES {
            return bad("more than MAX_COARSE_SAMPLES samples");
        }
        let bounded = samples.iter().all(|s| {
            s.pixel.iter().all(|v| v.abs() <= MAX_COARSE_PIXEL)
                && s.motion.iter().all(|v| v.abs() <= MAX_COARSE_MOTION)
        });
        if !bounded {
            return bad("a sample is not finite or beyond MAX_COARSE_PIXEL or MAX_COARSE_MOTION");
        }
        let n = samples.len();
        let a = DMatrix::from_fn(n, 3, |r, c| match c {
            0 => samples[r].pixel.x,
            1 => samples[r].pixel.y,
            _ => 1.0,
        });
        let b = DMatrix::from_fn(n, 2, |r, c| samples[r].motion[c]);
        let svd = a.clone().svd(true, true);
        let sv = &svd.singular_values;
        let (hi, lo) = (sv.max(), sv.min());
        if lo.is_nan() || lo <= 1e-9 * hi {
            return bad("the samples lie on one line");
        }
        let x = match svd.solve(&b, 1e-12) {
            Ok(x) => x,
            Err(e) => return bad(e),
        };
        let affine = [
            [x[(0, 0)], x[(1, 0)], x[(2, 0)]],
            [x[(0, 1)], x[(1, 1)], x[(2, 1)]],
        ];
        let fitted = &a * &x;
        let residual = ((&fitted - &b).norm_squared() / n as f64).sqrt();
        if !affine.iter().flatten().all(|v| v.is_finite()) {
            return bad("the fit is not finite");
        }
        Ok(Self {
            samples: samples.to_vec(),
            affine,
            residual,
        })
    }

    /// The tool translation (survey tool frame, metres) above the part
    /// seen at `pixel`; `None` for a pixel beyond ±[`MAX_COARSE_PIXEL`]
    /// (or not finite) and where the translation would not be finite.
    pub fn motion(&self, pixel: Point2<f64>) -> Option<Vector2<f64>> {
        if !pixel.iter().all(|v| v.abs() <= MAX_COARSE_PIXEL) {
            return None;
        }
        let r = |k: usize| {
            self.affine[k][0] * pixel.x + self.affine[k][1] * pixel.y + self.affine[k][2]
        };
        Some(Vector2::new(r(0), r(1))).filter(|m| m.iter().all(|v| v.is_finite()))
    }

    /// The samples it was fitted to.
    pub fn samples(&self) -> &[CoarseSample] {
        &self.samples
    }

    /// Root-mean-square residual of the fit, metres.
    pub fn residual(&self) -> f64 {
        self.residual
    }

    /// The map refitted with one more sample (for example a pick that
    /// fine-positioned: its pixel and the arm's whole motion there).
    pub fn with_sample(&self, sample: CoarseSample) -> Result<Self, PickError> {
        let mut all = self.samples.clone();
        all.push(sample);
        Self::fit(&all)
    }
}

/// Saved as its samples and refitted on load: samples [`CoarseMap::fit`]
/// refuses are [`PersistError::Invalid`]. Version 0 is the bare payload
/// written before the envelope.
impl Persist for CoarseMap {
    const KIND: &'static str = "coarse-map";
    const VERSION: u32 = 1;

    fn migrate(version: u64, payload: &str) -> Result<Self, PersistError> {
        persist::bare_before_envelope(version, payload)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_affine_map_is_recovered_saved_and_degenerate_samples_refused() {
        let truth = |p: Point2<f64>| Vector2::new(0.001 * p.y - 0.2, -0.0012 * p.x + 0.3);
        let samples: Vec<CoarseSample> =
            [(10.0, 20.0), (300.0, 40.0), (150.0, 400.0), (500.0, 300.0)]
                .iter()
                .map(|&(u, v)| {
                    let pixel = Point2::new(u, v);
                    CoarseSample {
                        pixel,
                        motion: truth(pixel),
                    }
                })
                .collect();
        let map = CoarseMap::fit(&samples).unwrap();
        let p = Point2::new(222.0, 111.0);
        assert!((map.motion(p).unwrap() - truth(p)).norm() < 1e-9);
        assert!(map.residual() < 1e-9);
        let mut json = Vec::new();
        map.save(&mut json).unwrap();
        assert_eq!(CoarseMap::load(json.as_slice()).unwrap(), map);
        let line: Vec<CoarseSample> = (0..4)
            .map(|i| CoarseSample {
                pixel: Point2::new(f64::from(i), f64::from(i)),
                motion: Vector2::zeros(),
            })
            .collect();
        assert!(CoarseMap::fit(&line).is_err());
        assert!(CoarseMap::fit(&samples[..2]).is_err());
        assert!(map.motion(Point2::new(f64::NAN, 0.0)).is_none());
    }
}
