//! Honesty under bias: whether a converged height reading can be trusted,
//! from a second reading of the same silhouette.
//!
//! A biased height reading is invisible in the state: a defocused camera
//! or a changed light moves the thresholded outline outwards by a fraction
//! of a pixel, the area reads larger, and the servo settles, converged by
//! its own judgement, 1–2 mm too high above the part (the paper's height
//! cue, §4.2, is the area M₀₀). What can see the bias is a second reading
//! of the same silhouette that the change does not move: the area inside
//! the outline placed at each edge's half contrast in linear light
//! ([`crate::vision::subpixel_area()`]), blind to defocus and to the
//! light's intensity. At teaching both areas are read from every taught
//! view; their log ratio
//!
//! &nbsp;&nbsp;a = ln(A<sub>thresholded</sub> / A<sub>sub-pixel</sub>)
//!
//! is fitted as a line in the state's scale change s = √(A / A<sub>goal</sub>) − 1
//! (the thresholded outline's rim is a larger share of a smaller
//! silhouette), with the spread σ of its residuals, and the views' height
//! offsets as a line in s (metres per unit of scale, the slope k). When
//! the servo judges a view converged, [`OutlineAgreement`] reads a again:
//! a residual r about the line says the thresholded area reads
//! e<sup>r</sup> too large, so the height is off by about k·r/2. Where r
//! lies beyond [`TrustConfig::spread`] times σ (so it is no taught noise)
//! and implies more than [`TrustConfig::height_bias`], the convergence is
//! refused as [`Outcome::Untrusted`].
//!
//! The check is for a state whose area is the thresholded one
//! ([`Outline::Thresholded`]), and a servo holds it only then: with
//! [`Outline::Subpixel`] the state's area *is* its reference. (A second
//! cue, the silhouette's length against √area, was tried for that case and
//! dropped: its taught spread was about 0.6 mm of height on the simulated
//! slat, it caught none of the false successes of
//! `docs/results/honesty.md`, and on the 160 × 120 planar cell it refused
//! half of the slat's good runs.)
//!
//! # Example
//!
//! Taught on the simulator-free planar cell from 12 views around the
//! goal; at the goal, a sharp image is trusted and a defocused one, whose
//! thresholded outline has grown, is not.
//!
//! ```
//! use eyeinhand::image::imageops;
//! use eyeinhand::planar_cell::{PlanarCell, PlanarCellConfig, ToolPose};
//! use eyeinhand::servo::{
//!     AgreementTeacher, EncoderConfig, HandCamera, Outcome, Outline, StateEncoder, TrustConfig,
//! };
//! use eyeinhand::vision::Preprocessor;
//!
//! let mut cell = PlanarCell::new(PlanarCellConfig::default())?;
//! let goal = cell.goal_pose();
//! // The guard checks an encoder of the thresholded outline (the default,
//! // sub-pixel one is its own reference).
//! let config = EncoderConfig { outline: Outline::Thresholded, ..EncoderConfig::default() };
//! let encoder = StateEncoder::teach(&mut cell, Preprocessor::default(), &config)?;
//! let mut teacher = AgreementTeacher::new(&encoder);
//! // Views around the goal, as a servo's teaching sweep visits them.
//! for k in 0..12 {
//!     let t = f64::from(k);
//!     let dz = 0.015 * (t * 0.77).sin();
//!     cell.place_tool(ToolPose {
//!         x: goal.x + 0.004 * (t * 1.3).cos(),
//!         y: goal.y + 0.004 * (t * 2.1).sin(),
//!         height: goal.height + dz,
//!         angle: 0.2 * (t * 0.5).sin(),
//!     })?;
//!     teacher.add(&cell.grab()?, dz)?;
//! }
//! let guard = teacher.finish(TrustConfig::default())?;
//!
//! cell.place_tool(goal)?;
//! let sharp = cell.grab()?;
//! let (silhouette, state) = encoder.observe(&sharp)?;
//! assert_eq!(guard.check(&sharp, &silhouette, state.as_ref()), None);
//! let blurred = imageops::blur(&sharp, 2.0);
//! let (silhouette, state) = encoder.observe(&blurred)?;
//! assert_eq!(guard.check(&blurred, &silhouette, state.as_ref()), Some(Outcome::Untrusted));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use super::engine::{Guard, GuardInput};
use super::{Outcome, Outline, ServoError, State, StateEncoder};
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

/// How far a view's two outlines disagree about the taught line
/// ([`OutlineAgreement::disagreement`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disagreement {
    /// The log area ratio's residual about the taught line, in taught
    /// spreads σ.
    pub spreads: f64,
    /// The height bias, metres, the residual implies for a height read
    /// from the thresholded area, in the sign of the taught height offsets
    /// (where the reading would leave the tool).
    pub height_bias: f64,
}

/// One cue's taught line in the scale change and its spread.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct Cue {
    /// Intercept and slope.
    line: [f64; 2],
    /// The RMS residual of the taught views about the line.
    sigma: f64,
}

impl Cue {
    fn fit(scales: &[f64], values: &[f64]) -> Option<Self> {
        let line = fit_line(scales, values)?;
        let n = scales.len() as f64;
        let sigma = (scales
            .iter()
            .zip(values)
            .map(|(s, v)| (v - line[0] - line[1] * s).powi(2))
            .sum::<f64>()
            / (n - 2.0).max(1.0))
        .sqrt();
        Some(Self { line, sigma })
    }

    fn residual(&self, scale: f64, value: f64) -> f64 {
        value - (self.line[0] + self.line[1] * scale)
    }

    fn valid(&self) -> bool {
        self.line.iter().all(|v| v.is_finite()) && self.sigma.is_finite() && self.sigma >= 0.0
    }
}

/// The guard of the module docs: the agreement of a converged view's
/// height reading with the same silhouette's other readings, as taught.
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
    /// ln(thresholded / sub-pixel area) in the scale change.
    outlines: Cue,
    /// Metres of height per unit of scale change.
    height_per_scale: f64,
    config: TrustConfig,
}

impl TryFrom<AgreementData> for OutlineAgreement {
    type Error = ServoError;
    fn try_from(data: AgreementData) -> Result<Self, ServoError> {
        data.config.validate()?;
        let finite = data.outlines.valid()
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

/// One view's scale change and log area ratio; `None` when an area is
/// empty.
fn cues(
    image: &RgbImage,
    silhouette: &Mask,
    state: &State,
    radius: u32,
    balance: Option<&WhiteBalance>,
    goal_area: f64,
) -> Result<Option<[f64; 2]>, ServoError> {
    let balanced = balance.and_then(|b| b.apply(image));
    let image = balanced.as_ref().unwrap_or(image);
    let thresholded = silhouette.count() as f64;
    let subpixel = subpixel_area(image, silhouette, radius)?;
    let read = [thresholded, subpixel, state.area];
    if !read.iter().all(|v| v.is_finite() && *v >= 1.0) {
        return Ok(None);
    }
    Ok(Some([
        (state.area / goal_area).sqrt() - 1.0,
        (thresholded / subpixel).ln(),
    ]))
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

    /// The taught spread σ of the log area ratio about its line.
    pub fn spread(&self) -> f64 {
        self.data.outlines.sigma
    }

    /// How far the readings of `silhouette` in `image`, coded as `state`,
    /// disagree about the taught lines; `None` without a part.
    pub fn disagreement(
        &self,
        image: &RgbImage,
        silhouette: &Mask,
        state: &State,
    ) -> Result<Option<Disagreement>, ServoError> {
        let d = &self.data;
        let Some([scale, ratio]) = cues(
            image,
            silhouette,
            state,
            d.radius,
            d.balance.as_ref(),
            d.goal_area,
        )?
        else {
            return Ok(None);
        };
        let r = d.outlines.residual(scale, ratio);
        // The scale the thresholded area reads too large by is r/2.
        Ok(Some(Disagreement {
            spreads: r / d.outlines.sigma.max(f64::MIN_POSITIVE),
            height_bias: -d.height_per_scale * r / 2.0,
        }))
    }

    /// The guard's verdict on a view the servo judged converged:
    /// [`Outcome::Untrusted`] where the state's area is the thresholded
    /// one and the outlines disagree by more than [`TrustConfig::spread`]
    /// taught spreads and by more height bias than
    /// [`TrustConfig::height_bias`], or where the view cannot be read
    /// again; `None` (trusted) otherwise.
    pub fn check(
        &self,
        image: &RgbImage,
        silhouette: &Mask,
        state: Option<&State>,
    ) -> Option<Outcome> {
        if self.data.outline != Outline::Thresholded {
            return None;
        }
        let c = &self.data.config;
        let Some(state) = state else {
            return Some(Outcome::Untrusted);
        };
        let Ok(Some(d)) = self.disagreement(image, silhouette, state) else {
            return Some(Outcome::Untrusted);
        };
        (d.spreads.abs() > c.spread && d.height_bias.abs() > c.height_bias)
            .then_some(Outcome::Untrusted)
    }
}

/// The run loop's honesty check: [`OutlineAgreement::check`] on the
/// converged view.
impl Guard for OutlineAgreement {
    fn confirm(&mut self, input: &GuardInput<'_>) -> Option<Outcome> {
        self.check(input.image, input.silhouette, input.state)
    }
}

/// Learns an [`OutlineAgreement`] from the taught views of a servo's
/// teaching sweep: each view's image, silhouette and state and its height
/// offset from the goal.
#[derive(Debug, Clone)]
pub struct AgreementTeacher<'e> {
    encoder: &'e StateEncoder,
    /// Per view: scale change, log area ratio, height offset.
    views: Vec<[f64; 3]>,
}

impl<'e> AgreementTeacher<'e> {
    /// A teacher for states of `encoder` (its outline, front end, white
    /// balance and goal view).
    pub fn new(encoder: &'e StateEncoder) -> Self {
        Self {
            encoder,
            views: Vec::new(),
        }
    }

    /// Adds one taught view: its image, and its height offset from the
    /// goal, metres (in one sign convention for all views; the guard's
    /// [`Disagreement::height_bias`] comes back in it). A view without a
    /// part is skipped.
    pub fn add(&mut self, image: &RgbImage, height: f64) -> Result<(), ServoError> {
        let (silhouette, state) = self.encoder.observe(image)?;
        match state {
            Some(state) => self.add_view(image, &silhouette, &state, height),
            None => Ok(()),
        }
    }

    /// [`add`](Self::add) with the silhouette and state the encoder
    /// already made of `image` ([`StateEncoder::observe`]).
    pub fn add_view(
        &mut self,
        image: &RgbImage,
        silhouette: &Mask,
        state: &State,
        height: f64,
    ) -> Result<(), ServoError> {
        if !height.is_finite() {
            return Err(ServoError::InvalidConfig {
                name: "height",
                value: height,
                expected: "finite",
            });
        }
        let e = self.encoder;
        if let Some([scale, ratio]) = cues(
            image,
            silhouette,
            state,
            e.front_end().config().radius,
            e.balance(),
            e.goal().area,
        )? {
            self.views.push([scale, ratio, height]);
        }
        Ok(())
    }

    /// Views added with a part in them.
    pub fn views(&self) -> usize {
        self.views.len()
    }

    /// The guard, fitted: [`ServoError::Corrupt`] with fewer than
    /// [`MIN_TRUST_VIEWS`] views or views that do not vary in scale.
    pub fn finish(self, config: TrustConfig) -> Result<OutlineAgreement, ServoError> {
        config.validate()?;
        if self.views.len() < MIN_TRUST_VIEWS {
            return Err(ServoError::Corrupt(format!(
                "outline agreement: {} taught views, at least {MIN_TRUST_VIEWS} needed",
                self.views.len()
            )));
        }
        let column = |k: usize| self.views.iter().map(|v| v[k]).collect::<Vec<f64>>();
        let scales = column(0);
        let (Some(outlines), Some(height)) =
            (Cue::fit(&scales, &column(1)), fit_line(&scales, &column(2)))
        else {
            return Err(ServoError::Corrupt(
                "outline agreement: the taught views do not vary in scale".into(),
            ));
        };
        let e = self.encoder;
        OutlineAgreement::try_from(AgreementData {
            outline: e.outline(),
            radius: e.front_end().config().radius,
            balance: e.balance().copied(),
            goal_area: e.goal().area,
            outlines,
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

    /// The planar cell at its goal and an encoder taught there.
    fn cell_and_encoder(outline: Outline) -> (PlanarCell, StateEncoder) {
        let mut cell = PlanarCell::new(PlanarCellConfig::default()).unwrap();
        let config = EncoderConfig {
            outline,
            ..EncoderConfig::default()
        };
        let encoder = StateEncoder::teach(&mut cell, Preprocessor::default(), &config).unwrap();
        (cell, encoder)
    }

    /// A guard taught from 12 views around the goal (heights and offsets
    /// within the servo's taught ranges); the cell back at the goal.
    fn taught(cell: &mut PlanarCell, encoder: &StateEncoder) -> OutlineAgreement {
        let goal = cell.goal_pose();
        let mut teacher = AgreementTeacher::new(encoder);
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
        guard
    }

    fn verdict(
        guard: &OutlineAgreement,
        encoder: &StateEncoder,
        image: &RgbImage,
    ) -> Option<Outcome> {
        let (silhouette, state) = encoder.observe(image).unwrap();
        guard.check(image, &silhouette, state.as_ref())
    }

    #[test]
    fn sharp_views_near_the_goal_are_trusted() {
        for outline in [Outline::Thresholded, Outline::Subpixel] {
            let (mut cell, encoder) = cell_and_encoder(outline);
            let guard = taught(&mut cell, &encoder);
            let goal = cell.goal_pose();
            for (dx, dz) in [(0.0, 0.0), (0.0003, -0.0004), (-0.0002, 0.0003)] {
                cell.place_tool(ToolPose {
                    x: goal.x + dx,
                    height: goal.height + dz,
                    ..goal
                })
                .unwrap();
                let image = cell.grab().unwrap();
                assert_eq!(
                    verdict(&guard, &encoder, &image),
                    None,
                    "{outline:?} {dx} {dz}"
                );
            }
        }
    }

    #[test]
    fn a_defocused_thresholded_reading_is_not_trusted() {
        let (mut cell, encoder) = cell_and_encoder(Outline::Thresholded);
        let guard = taught(&mut cell, &encoder);
        let image = imageops::blur(&cell.grab().unwrap(), 2.0);
        let (silhouette, state) = encoder.observe(&image).unwrap();
        let d = guard
            .disagreement(&image, &silhouette, &state.unwrap())
            .unwrap()
            .unwrap();
        assert!(d.height_bias.abs() > guard.config().height_bias, "{d:?}");
        assert!(d.spreads.abs() > guard.config().spread, "{d:?}");
        assert_eq!(verdict(&guard, &encoder, &image), Some(Outcome::Untrusted));
    }

    #[test]
    fn a_defocused_subpixel_reading_is_trusted() {
        let (mut cell, encoder) = cell_and_encoder(Outline::Subpixel);
        let guard = taught(&mut cell, &encoder);
        let image = imageops::blur(&cell.grab().unwrap(), 2.0);
        assert_eq!(guard.outline(), Outline::Subpixel);
        assert_eq!(verdict(&guard, &encoder, &image), None);
    }

    #[test]
    fn a_view_without_a_state_is_not_trusted() {
        let (mut cell, encoder) = cell_and_encoder(Outline::Thresholded);
        let guard = taught(&mut cell, &encoder);
        let image = cell.grab().unwrap();
        let (silhouette, _) = encoder.observe(&image).unwrap();
        assert_eq!(
            guard.check(&image, &silhouette, None),
            Some(Outcome::Untrusted)
        );
    }

    #[test]
    fn too_few_or_flat_views_teach_nothing() {
        let (mut cell, encoder) = cell_and_encoder(Outline::Thresholded);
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
        let (mut cell, encoder) = cell_and_encoder(Outline::Thresholded);
        let guard = taught(&mut cell, &encoder);
        let json = serde_json::to_string(&guard).unwrap();
        let back: OutlineAgreement = serde_json::from_str(&json).unwrap();
        assert_eq!(back, guard);
        let mut data = AgreementData::from(guard.clone());
        data.outlines.sigma = f64::NAN;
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
