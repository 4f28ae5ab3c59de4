//! Honesty under bias: whether a converged reading of the height can be
//! trusted, from a second reading of the same outline.
//!
//! A biased height reading is invisible in the state: a defocused camera
//! or a changed light moves the thresholded outline outwards by a pixel,
//! the area reads larger, and the servo settles, converged by its own
//! judgement, 1–2 mm too high above the part (the paper's height cue,
//! §4.2, is the area M₀₀). What can see the bias is a second reading of
//! the same silhouette that the change does not move: the area inside the
//! outline placed at each edge's half contrast in linear light
//! ([`crate::vision::subpixel_area()`]), blind to defocus and to the light's
//! intensity and angle. At teaching both areas are read from every taught
//! view; their log ratio
//!
//! &nbsp;&nbsp;a = ln(A<sub>thresholded</sub> / A<sub>sub-pixel</sub>)
//!
//! is fitted as a line in the state's scale change s = √(A / A<sub>goal</sub>) − 1
//! (the thresholded outline's rim is a larger share of a smaller
//! silhouette), with the spread σ of its residuals, and the height offset
//! of each view as a line in s (metres per unit of scale, the slope k).
//! When the servo judges a view converged, [`OutlineAgreement`] reads a
//! again: a residual r beyond the taught line means the thresholded area
//! is off by the factor e<sup>r</sup>, so a height read from it is off by
//! about k·r/2. Where that exceeds [`TrustConfig::height_bias`] and r lies
//! beyond [`TrustConfig::spread`] times σ, the convergence is refused as
//! [`Outcome::Untrusted`].
//!
//! The check is for a state whose area is the thresholded one
//! ([`Outline::Thresholded`]): with [`Outline::Subpixel`] the state's area
//! *is* the reference the check measures against, and a disagreement then
//! says that the other reading moved, so it confirms every convergence.
//!
//! # Example
//!
//! Taught on the simulator-free planar cell from a few views around the
//! goal; at the goal, a sharp image is trusted and a defocused one, whose
//! thresholded outline has grown, is not.
//!
//! ```
//! use eyeinhand::image::imageops;
//! use eyeinhand::planar_cell::{PlanarCell, PlanarCellConfig, ToolPose};
//! use eyeinhand::servo::{
//!     AgreementTeacher, EncoderConfig, HandCamera, Outcome, StateEncoder, TrustConfig,
//! };
//! use eyeinhand::vision::Preprocessor;
//!
//! let mut cell = PlanarCell::new(PlanarCellConfig::default())?;
//! let goal = cell.goal_pose();
//! let encoder = StateEncoder::teach(&mut cell, Preprocessor::default(), &EncoderConfig::default())?;
//! let mut teacher = AgreementTeacher::new(&encoder);
//! for dz in [-0.012, -0.006, 0.0, 0.006, 0.012] {
//!     cell.place_tool(ToolPose { height: goal.height + dz, ..goal })?;
//!     teacher.add(&cell.grab()?, dz)?;
//! }
//! let guard = teacher.finish(TrustConfig::default())?;
//!
//! cell.place_tool(goal)?;
//! let sharp = cell.grab()?;
//! assert_eq!(guard.check(&sharp, &encoder.front_end().silhouette(&sharp)?), None);
//! let blurred = imageops::blur(&sharp, 2.0);
//! let silhouette = encoder.front_end().silhouette(&blurred)?;
//! assert_eq!(guard.check(&blurred, &silhouette), Some(Outcome::Untrusted));
//! # Ok::<(), eyeinhand::Error>(())
//! ```

use super::{Outcome, Outline, ServoError, StateEncoder};
use crate::vision::{Mask, WhiteBalance, subpixel_area};
use image::RgbImage;
use serde::{Deserialize, Serialize};

/// Taught views an [`OutlineAgreement`] needs at least: three, for a line
/// and a spread.
pub const MIN_TRUST_VIEWS: usize = 3;

/// How strict an [`OutlineAgreement`] is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrustConfig {
    /// How many taught spreads σ the outlines' disagreement must lie
    /// beyond the taught line before it counts as a bias, not as noise.
    /// Default 4.
    pub spread: f64,
    /// The height bias, metres, that the disagreement must imply before a
    /// convergence is refused. Default 0.25 mm, half the 0.5 mm a grasp
    /// allows.
    pub height_bias: f64,
}

impl Default for TrustConfig {
    fn default() -> Self {
        Self {
            spread: 4.0,
            height_bias: 0.25e-3,
        }
    }
}

impl TrustConfig {
    fn validate(&self) -> Result<(), ServoError> {
        for (name, value) in [("spread", self.spread), ("height_bias", self.height_bias)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ServoError::InvalidConfig {
                    name,
                    value,
                    expected: "finite and > 0",
                });
            }
        }
        Ok(())
    }
}

/// The guard of the module docs: the agreement of a silhouette's
/// thresholded and sub-pixel areas, as taught.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "AgreementData", into = "AgreementData")]
pub struct OutlineAgreement {
    data: AgreementData,
}

/// What an [`OutlineAgreement`] saves; checked on load as when taught.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct AgreementData {
    /// The outline the state's area is measured at.
    outline: Outline,
    /// The front end's mean-filter radius.
    radius: u32,
    /// The encoder's white balance, applied before the areas are read.
    balance: Option<WhiteBalance>,
    /// The goal view's area as the state measures it, pixels.
    goal_area: f64,
    /// The taught line of the log ratio in the scale change: intercept,
    /// slope.
    line: [f64; 2],
    /// The RMS residual of the taught log ratios about the line.
    sigma: f64,
    /// Metres of height per unit of scale change.
    height_per_scale: f64,
    config: TrustConfig,
}

impl TryFrom<AgreementData> for OutlineAgreement {
    type Error = ServoError;
    fn try_from(data: AgreementData) -> Result<Self, ServoError> {
        data.config.validate()?;
        let finite = data.line.iter().all(|v| v.is_finite())
            && data.sigma.is_finite()
            && data.sigma >= 0.0
            && data.height_per_scale.is_finite()
            && data.height_per_scale != 0.0
            && data.goal_area.is_finite()
            && data.goal_area >= 1.0;
        if !finite {
            return Err(ServoError::Corrupt(
                "outline agreement: a taught value is not finite or out of range".into(),
            ));
        }
        if data.radius > crate::vision::MAX_MEAN_RADIUS {
            return Err(ServoError::InvalidConfig {
                name: "radius",
                value: f64::from(data.radius),
                expected: "at most vision::MAX_MEAN_RADIUS",
            });
        }
        Ok(Self { data })
    }
}

impl From<OutlineAgreement> for AgreementData {
    fn from(g: OutlineAgreement) -> Self {
        g.data
    }
}

/// The log ratio of the thresholded and the sub-pixel area of
/// `silhouette` in `image` (balanced first), and the thresholded area;
/// `None` when either area is empty.
fn log_ratio(
    image: &RgbImage,
    silhouette: &Mask,
    radius: u32,
    balance: Option<&WhiteBalance>,
) -> Result<Option<(f64, f64)>, ServoError> {
    let balanced = balance.and_then(|b| b.apply(image));
    let image = balanced.as_ref().unwrap_or(image);
    let thresholded = silhouette.count() as f64;
    let subpixel = subpixel_area(image, silhouette, radius)?;
    Ok(
        (thresholded >= 1.0 && subpixel >= 1.0 && subpixel.is_finite())
            .then(|| ((thresholded / subpixel).ln(), thresholded)),
    )
}

impl OutlineAgreement {
    /// The outline the guarded state's area is measured at.
    pub fn outline(&self) -> Outline {
        self.data.outline
    }

    /// How strict it is.
    pub fn config(&self) -> &TrustConfig {
        &self.data.config
    }

    /// The taught spread σ of the outlines' log area ratio about its line.
    pub fn spread(&self) -> f64 {
        self.data.sigma
    }

    /// The height bias, metres, that the outlines' disagreement in
    /// `image` implies for a height read from the thresholded area of
    /// `silhouette`, in the sign of the taught height offsets (where the
    /// reading would end the tool); `None` without a part.
    pub fn height_bias(
        &self,
        image: &RgbImage,
        silhouette: &Mask,
    ) -> Result<Option<f64>, ServoError> {
        let d = &self.data;
        let Some((ratio, area)) = log_ratio(image, silhouette, d.radius, d.balance.as_ref())?
        else {
            return Ok(None);
        };
        let scale = (area / d.goal_area).sqrt() - 1.0;
        let residual = ratio - (d.line[0] + d.line[1] * scale);
        // Beyond the taught noise only; within it the reading is as taught.
        let excess = (residual.abs() - d.config.spread * d.sigma).max(0.0) * residual.signum();
        Ok(Some(-d.height_per_scale * excess / 2.0))
    }

    /// The guard's verdict on a view the servo judged converged:
    /// [`Outcome::Untrusted`] where the state's area is the thresholded
    /// one and the outlines' disagreement implies more height bias than
    /// [`TrustConfig::height_bias`], or where the view cannot be read
    /// again; `None` (trusted) otherwise.
    pub fn check(&self, image: &RgbImage, silhouette: &Mask) -> Option<Outcome> {
        if self.data.outline != Outline::Thresholded {
            return None;
        }
        match self.height_bias(image, silhouette) {
            Ok(Some(bias)) if bias.abs() <= self.data.config.height_bias => None,
            _ => Some(Outcome::Untrusted),
        }
    }
}

/// Learns an [`OutlineAgreement`] from the taught views of a servo's
/// teaching sweep: each view's image and its height offset from the goal.
#[derive(Debug, Clone)]
pub struct AgreementTeacher {
    outline: Outline,
    radius: u32,
    balance: Option<WhiteBalance>,
    goal_area: f64,
    front_end: crate::vision::Preprocessor,
    /// Per view: scale change, log ratio, height offset.
    views: Vec<[f64; 3]>,
}

impl AgreementTeacher {
    /// A teacher for states of `encoder` (its outline, front end, white
    /// balance and goal view).
    pub fn new(encoder: &StateEncoder) -> Self {
        Self {
            outline: encoder.outline(),
            radius: encoder.front_end().config().radius,
            balance: encoder.balance().copied(),
            goal_area: encoder.goal().area,
            front_end: encoder.front_end().clone(),
            views: Vec::new(),
        }
    }

    /// Adds one taught view: its image, and its height offset from the
    /// goal, metres (in one sign convention for all views; the guard's
    /// [`OutlineAgreement::height_bias`] comes back in it). A view without
    /// a part is skipped.
    pub fn add(&mut self, image: &RgbImage, height: f64) -> Result<(), ServoError> {
        let balanced = self.balance.and_then(|b| b.apply(image));
        let silhouette = self
            .front_end
            .silhouette(balanced.as_ref().unwrap_or(image))?;
        self.add_view(image, &silhouette, height)
    }

    /// [`add`](Self::add) with the silhouette the front end already made.
    pub fn add_view(
        &mut self,
        image: &RgbImage,
        silhouette: &Mask,
        height: f64,
    ) -> Result<(), ServoError> {
        if !height.is_finite() {
            return Err(ServoError::InvalidConfig {
                name: "height",
                value: height,
                expected: "finite",
            });
        }
        if let Some((ratio, area)) =
            log_ratio(image, silhouette, self.radius, self.balance.as_ref())?
        {
            self.views
                .push([(area / self.goal_area).sqrt() - 1.0, ratio, height]);
        }
        Ok(())
    }

    /// Views added with a part in them.
    pub fn views(&self) -> usize {
        self.views.len()
    }

    /// The guard, fitted: [`ServoError::Corrupt`] with fewer than
    /// [`MIN_TRUST_VIEWS`] views or views that do not vary in scale or
    /// height.
    pub fn finish(self, config: TrustConfig) -> Result<OutlineAgreement, ServoError> {
        config.validate()?;
        if self.views.len() < MIN_TRUST_VIEWS {
            return Err(ServoError::Corrupt(format!(
                "outline agreement: {} taught views, at least {MIN_TRUST_VIEWS} needed",
                self.views.len()
            )));
        }
        let scales: Vec<f64> = self.views.iter().map(|v| v[0]).collect();
        let line = fit_line(
            &scales,
            &self.views.iter().map(|v| v[1]).collect::<Vec<_>>(),
        );
        let height = fit_line(
            &scales,
            &self.views.iter().map(|v| v[2]).collect::<Vec<_>>(),
        );
        let (Some(line), Some(height)) = (line, height) else {
            return Err(ServoError::Corrupt(
                "outline agreement: the taught views do not vary in scale".into(),
            ));
        };
        let n = self.views.len() as f64;
        let sigma = (self
            .views
            .iter()
            .map(|v| (v[1] - line[0] - line[1] * v[0]).powi(2))
            .sum::<f64>()
            / (n - 2.0).max(1.0))
        .sqrt();
        OutlineAgreement::try_from(AgreementData {
            outline: self.outline,
            radius: self.radius,
            balance: self.balance,
            goal_area: self.goal_area,
            line,
            sigma,
            height_per_scale: height[1],
            config,
        })
    }
}

/// The least-squares line `y ≈ a + b·x`, as `[a, b]`; `None` where the
/// `x` do not vary.
fn fit_line(x: &[f64], y: &[f64]) -> Option<[f64; 2]> {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    (sxx > 1e-12).then(|| {
        let b = sxy / sxx;
        [my - b * mx, b]
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planar_cell::{PlanarCell, PlanarCellConfig, ToolPose};
    use crate::servo::{EncoderConfig, HandCamera};
    use crate::vision::Preprocessor;
    use image::imageops;

    /// The planar cell, an encoder taught at its goal, and a guard taught
    /// from `views` seeded heights and offsets around it.
    fn taught(outline: Outline) -> (PlanarCell, StateEncoder, OutlineAgreement) {
        let mut cell = PlanarCell::new(PlanarCellConfig::default()).unwrap();
        let config = EncoderConfig {
            outline,
            ..EncoderConfig::default()
        };
        let encoder = StateEncoder::teach(&mut cell, Preprocessor::default(), &config).unwrap();
        let goal = cell.goal_pose();
        let mut teacher = AgreementTeacher::new(&encoder);
        for k in 0..12 {
            let t = f64::from(k);
            let dz = 0.015 * (t * 0.77).sin();
            cell.place_tool(ToolPose {
                x: goal.x + 0.004 * (t * 1.3).cos(),
                y: goal.y + 0.004 * (t * 2.1).sin(),
                height: goal.height + dz,
                angle: 0.2 * (t * 0.5).sin(),
            })
            .unwrap();
            teacher.add(&cell.grab().unwrap(), dz).unwrap();
        }
        assert_eq!(teacher.views(), 12);
        let guard = teacher.finish(TrustConfig::default()).unwrap();
        cell.place_tool(goal).unwrap();
        (cell, encoder, guard)
    }

    fn verdict(
        guard: &OutlineAgreement,
        encoder: &StateEncoder,
        image: &RgbImage,
    ) -> Option<Outcome> {
        guard.check(image, &encoder.front_end().silhouette(image).unwrap())
    }

    #[test]
    fn sharp_views_near_the_goal_are_trusted() {
        let (mut cell, encoder, guard) = taught(Outline::Thresholded);
        let goal = cell.goal_pose();
        for (dx, dz) in [(0.0, 0.0), (0.0003, -0.0004), (-0.0002, 0.0003)] {
            cell.place_tool(ToolPose {
                x: goal.x + dx,
                height: goal.height + dz,
                ..goal
            })
            .unwrap();
            let image = cell.grab().unwrap();
            assert_eq!(verdict(&guard, &encoder, &image), None, "{dx} {dz}");
        }
    }

    #[test]
    fn a_defocused_thresholded_reading_is_not_trusted() {
        let (mut cell, encoder, guard) = taught(Outline::Thresholded);
        let image = imageops::blur(&cell.grab().unwrap(), 2.0);
        let silhouette = encoder.front_end().silhouette(&image).unwrap();
        let bias = guard.height_bias(&image, &silhouette).unwrap().unwrap();
        assert!(bias.abs() > guard.config().height_bias, "{bias}");
        assert_eq!(guard.check(&image, &silhouette), Some(Outcome::Untrusted));
    }

    #[test]
    fn a_subpixel_reading_is_its_own_reference() {
        let (mut cell, encoder, guard) = taught(Outline::Subpixel);
        let image = imageops::blur(&cell.grab().unwrap(), 2.0);
        assert_eq!(guard.outline(), Outline::Subpixel);
        assert_eq!(verdict(&guard, &encoder, &image), None);
    }

    #[test]
    fn too_few_or_flat_views_teach_nothing() {
        let mut cell = PlanarCell::new(PlanarCellConfig::default()).unwrap();
        let encoder = StateEncoder::teach(
            &mut cell,
            Preprocessor::default(),
            &EncoderConfig::default(),
        )
        .unwrap();
        let image = cell.grab().unwrap();
        let mut teacher = AgreementTeacher::new(&encoder);
        teacher.add(&image, 0.0).unwrap();
        assert!(matches!(
            teacher.clone().finish(TrustConfig::default()),
            Err(ServoError::Corrupt(_))
        ));
        for _ in 0..3 {
            teacher.add(&image, 0.0).unwrap();
        }
        assert!(matches!(
            teacher.clone().finish(TrustConfig::default()),
            Err(ServoError::Corrupt(_))
        ));
        assert!(matches!(
            teacher.add(&image, f64::NAN),
            Err(ServoError::InvalidConfig { name: "height", .. })
        ));
    }

    #[test]
    fn a_bad_config_or_saved_value_is_refused() {
        let (_, _, guard) = taught(Outline::Thresholded);
        let json = serde_json::to_string(&guard).unwrap();
        let back: OutlineAgreement = serde_json::from_str(&json).unwrap();
        assert_eq!(back, guard);
        let mut data = AgreementData::from(guard.clone());
        data.sigma = f64::NAN;
        assert!(OutlineAgreement::try_from(data).is_err());
        let mut data = AgreementData::from(guard);
        data.config.spread = -1.0;
        assert!(matches!(
            OutlineAgreement::try_from(data),
            Err(ServoError::InvalidConfig { name: "spread", .. })
        ));
    }

    #[test]
    fn the_line_fit_matches_a_naive_one() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let y = [1.0, 3.0, 5.0, 7.0];
        let [a, b] = fit_line(&x, &y).unwrap();
        assert!((a - 1.0).abs() < 1e-12 && (b - 2.0).abs() < 1e-12);
        assert!(fit_line(&[1.0; 4], &y).is_none());
    }
}
