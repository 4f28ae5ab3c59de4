//! The [`StateEncoder`]: hand-camera images to [`State`]s, taught once
//! at the goal.

use super::*;
use crate::checked_serde::{CheckedLoad, checked_serde};
use crate::vision::background::with_neutral;

/// The sampling grid of the crop at the goal: side and spacing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct CropGrid {
    size: u32,
    /// Pixels between samples at the goal's area.
    spacing: f64,
}

impl CropGrid {
    /// The crop of `silhouette` centred on `centre`, bilinear, its spacing
    /// scaled by `scale`.
    fn sample(&self, silhouette: &Read<'_>, centre: Point2<f64>, scale: f64) -> Vec<f64> {
        let n = self.size as usize;
        let half = (n as f64 - 1.0) / 2.0;
        let step = self.spacing * scale;
        let mut out = Vec::with_capacity(n * n);
        for v in 0..n {
            let y = centre.y + (v as f64 - half) * step;
            let (y0, fy) = (floor(y), y - floor(y));
            for u in 0..n {
                let x = centre.x + (u as f64 - half) * step;
                let (x0, fx) = (floor(x), x - floor(x));
                let [a, b, c, d] = silhouette.taps(x0 as i64, y0 as i64);
                let top = a * (1.0 - fx) + b * fx;
                let bottom = c * (1.0 - fx) + d * fx;
                out.push(top * (1.0 - fy) + bottom * fy);
            }
        }
        out
    }
}

/// `v.floor()` without the call into the maths library that the baseline
/// target makes of it (it has no rounding instruction): the crop takes two
/// a sample. For |v| < 2⁵² the truncation is exact; a −0 comes back as +0,
/// which weights the crop's bilinear taps alike.
#[inline(always)]
fn floor(v: f64) -> f64 {
    if v.abs() < 4_503_599_627_370_496.0 {
        let t = v as i64 as f64;
        if t > v { t - 1.0 } else { t }
    } else {
        v.floor()
    }
}

/// The eigenspace coding of a taught part.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct EigenModel {
    space: Eigenspace,
    coding: OrientationCoding,
    grid: CropGrid,
    /// The decoded angle of the goal view.
    goal_angle: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
enum OrientationModel {
    Axis { goal_axis: f64 },
    Eigen(Box<EigenModel>),
    Uncoded,
}

checked_serde! {
    /// Turns hand-camera images into [`State`]s; taught once at the goal.
    #[derive(Debug, Clone, PartialEq)]
    pub struct StateEncoder saved EncoderData {
        /// Saved as its configuration.
        #[serde(serialize_with = "save_front_end", deserialize_with = "load_front_end")]
        front_end: Preprocessor,
        balance: Option<WhiteBalance>,
        fill_holes: bool,
        #[serde(default = "Outline::saved_before_the_choice")]
        outline: Outline,
        model: OrientationModel,
        goal: State,
        teaching_images: usize,
        /// Width and height of the images taught from.
        image_size: (u32, u32),
    }
}

fn save_front_end<S: serde::Serializer>(p: &Preprocessor, s: S) -> Result<S::Ok, S::Error> {
    p.config().serialize(s)
}

/// The front end of a saved configuration, refused (as a [`ServoError`]) as
/// [`Preprocessor::new`] refuses it.
fn load_front_end<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Preprocessor, D::Error> {
    Preprocessor::new(PreprocessorConfig::deserialize(d)?)
        .map_err(|e| serde::de::Error::custom(ServoError::from(e)))
}

impl CheckedLoad for StateEncoder {
    type Extra = ();
    type Error = ServoError;

    fn check_loaded(&mut self, (): ()) -> Result<(), ServoError> {
        let d = &*self;
        let corrupt = |why: &str| Err(ServoError::Corrupt(why.to_owned()));
        let g = &d.goal;
        let finite_goal =
            g.centroid.x.is_finite() && g.centroid.y.is_finite() && g.area.is_finite();
        if !finite_goal || g.area < 1.0 || g.orientation != 0.0 || g.touches_border {
            return corrupt("goal state invalid");
        }
        let (w, h) = d.image_size;
        let model_ok = match &d.model {
            OrientationModel::Axis { goal_axis } => goal_axis.is_finite(),
            OrientationModel::Eigen(m) => {
                // Teaching spaces the samples 2.5 part radii over the crop,
                // well under a pixel per sample of the image's side; a
                // spacing beyond the side samples nothing but overflows
                // the sample coordinates.
                m.space.components() >= m.coding.components()
                    && m.space.dim() == (m.grid.size as usize).pow(2)
                    && (8..=256).contains(&m.grid.size)
                    && m.grid.spacing > 0.0
                    && m.grid.spacing <= f64::from(w.max(h))
                    && m.goal_angle.is_finite()
            }
            OrientationModel::Uncoded => true,
        };
        if !model_ok {
            return corrupt("orientation model inconsistent");
        }
        let inside = g.centroid.x < f64::from(w) && g.centroid.y < f64::from(h);
        let pixels = u64::from(w) * u64::from(h);
        if pixels == 0 || pixels > MAX_MASK_PIXELS || !inside || g.area > pixels as f64 {
            return corrupt("image size inconsistent with the goal state");
        }
        Ok(())
    }
}

/// Axis angle difference reduced to [−π/2, π/2): a moment axis has no
/// direction.
pub(crate) fn axis_difference(a: f64) -> f64 {
    wrap(a, PI)
}

/// The moment axis ½·atan2(b, a − c), defined for every silhouette that is
/// not exactly round (the round tolerance is for reporting, not coding).
fn raw_axis(moments: &Moments) -> Option<f64> {
    let (a, b, c) = moments.central_second()?;
    Some(0.5 * b.atan2(a - c))
}

/// One silhouette read as the encoder codes it.
struct Read<'m> {
    mask: Cow<'m, Mask>,
    moments: Moments,
    /// The planar position: the silhouette's centre of gravity.
    centroid: Point2<f64>,
    /// The height cue's area.
    area: f64,
    /// What the eigenspace crop reads, for the sub-pixel outline; the
    /// thresholded silhouette otherwise.
    coverage: Option<Coverage>,
    /// Where the eigenspace crop is centred: the centre of what it reads.
    crop_centre: Point2<f64>,
    /// Whether the part is cut by the image border ([`State::touches_border`]).
    at_border: bool,
}

/// `mask` (as coded: holes filled where the encoder fills them) of `image`
/// read with `outline`, with the coverage for an eigenspace crop where
/// `crop` asks for one; [`ServoError::ImageNeeded`] when it needs the
/// image and there is none, [`ServoError::OutOfView`] for an empty
/// silhouette.
fn read_view<'m>(
    outline: Outline,
    front_end: &PreprocessorConfig,
    image: Option<&RgbImage>,
    mask: Cow<'m, Mask>,
    crop: bool,
) -> Result<Read<'m>, ServoError> {
    let moments = Moments::of(&mask);
    let centroid = moments.centroid().ok_or(ServoError::OutOfView)?;
    // The outline is read where the front end drew it: on a learned table
    // a colourful table would otherwise join the part (`vision::background`).
    let read = |image: Option<&RgbImage>| match (outline, image) {
        (Outline::Thresholded, _) => Ok((None, moments.area(), centroid, false)),
        (Outline::Subpixel, Some(image)) if !crop => {
            let (area, cut) = subpixel_outline(image, &mask, front_end.radius)?;
            Ok((None, area, centroid, cut))
        }
        (Outline::Subpixel, Some(image)) => {
            let (area, cut, coverage) = subpixel_outline_and_coverage(
                image,
                &mask,
                front_end.radius,
                &front_end.threshold,
            )?;
            let centre = coverage.centroid().ok_or(ServoError::OutOfView)?;
            Ok((Some(coverage), area, centre, cut))
        }
        (Outline::Subpixel, None) => Err(ServoError::ImageNeeded),
    };
    let (coverage, area, crop_centre, outline_cut) = match image {
        Some(image) if outline == Outline::Subpixel => {
            with_neutral(&front_end.background, image, |neutral| read(Some(neutral)))?
        }
        _ => read(None)?,
    };
    let at_border = outline_cut || mask.touches_border(front_end.border_margin());
    // An outline with less than one pixel inside it is no part.
    if !(area >= 1.0 && area.is_finite()) {
        return Err(ServoError::OutOfView);
    }
    Ok(Read {
        mask,
        moments,
        centroid,
        area,
        coverage,
        crop_centre,
        at_border,
    })
}

impl Read<'_> {
    /// The values the crop's bilinear tap at (x, y)..(x + 1, y + 1) reads,
    /// row by row.
    fn taps(&self, x: i64, y: i64) -> [f64; 4] {
        if let Some(c) = &self.coverage {
            return c.taps(x, y).map(f64::from);
        }
        [
            self.at(x, y),
            self.at(x + 1, y),
            self.at(x, y + 1),
            self.at(x + 1, y + 1),
        ]
    }

    /// The thresholded silhouette at pixel (x, y): 0 outside the image.
    fn at(&self, x: i64, y: i64) -> f64 {
        let (w, h) = (i64::from(self.mask.width()), i64::from(self.mask.height()));
        if x < 0 || y < 0 || x >= w || y >= h {
            0.0
        } else {
            f64::from(self.mask.as_slice()[(y * w + x) as usize])
        }
    }
}

/// Largest distance of a foreground pixel centre from `c`.
fn radius_of(mask: &Mask, c: Point2<f64>) -> f64 {
    let w = mask.width() as usize;
    let mut r2: f64 = 0.0;
    for (i, &v) in mask.as_slice().iter().enumerate() {
        if v != 0 {
            let (x, y) = ((i % w) as f64, (i / w) as f64);
            r2 = r2.max((x - c.x).powi(2) + (y - c.y).powi(2));
        }
    }
    r2.sqrt()
}

/// A pure rotation about the tool axis.
fn turn(angle: f64) -> ToolMotion {
    ToolMotion {
        translation: Vector3::zeros(),
        rotation: Vector3::new(0.0, 0.0, angle),
    }
}

impl StateEncoder {
    /// Teaches the encoder at the current pose, which must be the goal:
    /// grabs the goal view and, for a part without a long axis, turns the
    /// tool once about its axis in [`EncoderConfig::rotation_views`] steps
    /// (ending back at the goal) to learn the eigenspace coding.
    ///
    /// Errors: [`ServoError::OutOfView`] without a part in the goal view,
    /// [`ServoError::GoalAtBorder`] when it touches the image border (in
    /// the goal view or, for the sweep, in any turned view), and the errors
    /// of the arm, the camera and the eigenspace.
    pub fn teach<R: Arm + HandCamera>(
        robot: &mut R,
        front_end: Preprocessor,
        config: &EncoderConfig,
    ) -> Result<Self, ServoError> {
        Self::teach_observed(robot, front_end, config, &mut NoObserver)
    }

    /// [`teach`](Self::teach), telling `observer` of every image grabbed
    /// ([`Observer::teaching`]).
    pub fn teach_observed<R: Arm + HandCamera>(
        robot: &mut R,
        front_end: Preprocessor,
        config: &EncoderConfig,
        observer: &mut dyn Observer,
    ) -> Result<Self, ServoError> {
        config.validate()?;
        let goal_image = robot.grab().map_err(camera_err)?;
        // The table around the goal's part: grey stays the paper's eq. 1.
        let front_end = front_end.learn_table(&goal_image)?;
        let balance = config
            .white_balance
            .then(|| WhiteBalance::from_image(&goal_image))
            .flatten();
        let goal = front_end.silhouette(&goal_image)?;
        let axis = Self::wants_axis(&goal, config)?;
        let planned = if axis { 1 } else { 1 + config.rotation_views };
        observer.teaching(&TeachEvent { image: 1, planned });
        // The sub-pixel outline reads the images as `encode` will: balanced.
        let subpixel = config.outline == Outline::Subpixel;
        let balanced = |image: RgbImage| match balance.and_then(|b| b.apply(&image)) {
            Some(b) => b,
            None => image,
        };
        let goal_image = subpixel.then(|| balanced(goal_image));
        if axis {
            return Ok(
                Self::from_views(front_end, (&goal, goal_image.as_ref()), &[], config)?
                    .with_balance(balance),
            );
        }
        let views = config.rotation_views;
        // Angles in [−π, π), visited in increasing order.
        let angles: Vec<f64> = (0..views)
            .map(|i| -PI + TAU * i as f64 / views as f64)
            .collect();
        let mut sweep = Vec::with_capacity(views);
        let mut at = 0.0;
        for &a in &angles {
            robot.move_tool(&turn(a - at)).map_err(arm_err)?;
            at = a;
            let image = robot.grab().map_err(camera_err)?;
            let mask = front_end.silhouette(&image)?;
            sweep.push((mask, subpixel.then(|| balanced(image)), a));
            observer.teaching(&TeachEvent {
                image: 1 + sweep.len(),
                planned,
            });
        }
        robot.move_tool(&turn(-at)).map_err(arm_err)?;
        let sweep: Vec<_> = sweep
            .iter()
            .map(|(m, image, a)| ((m, image.as_ref()), *a))
            .collect();
        Ok(
            Self::from_views(front_end, (&goal, goal_image.as_ref()), &sweep, config)?
                .with_balance(balance),
        )
    }

    /// The silhouette as coded: holes filled where the encoder fills them.
    fn prepared<'m>(&self, mask: &'m Mask) -> Cow<'m, Mask> {
        if self.fill_holes {
            mask.with_holes_filled()
        } else {
            Cow::Borrowed(mask)
        }
    }

    /// Where the encoder takes the outline to lie.
    pub fn outline(&self) -> Outline {
        self.outline
    }

    /// The encoder balancing images to `balance` before the front end
    /// (`None`: images as they come); [`teach`](Self::teach) sets the goal
    /// view's when [`EncoderConfig::white_balance`] is on.
    pub fn with_balance(self, balance: Option<WhiteBalance>) -> Self {
        Self { balance, ..self }
    }

    /// The white balance applied before the front end, if any.
    pub fn balance(&self) -> Option<&WhiteBalance> {
        self.balance.as_ref()
    }

    fn wants_axis(goal: &Mask, config: &EncoderConfig) -> Result<bool, ServoError> {
        let m = Moments::of(goal);
        let anisotropy = m.anisotropy().ok_or(ServoError::OutOfView)?;
        Ok(anisotropy >= config.axis_anisotropy)
    }

    /// The encoder of a goal silhouette and, for the eigenspace coding, the
    /// silhouettes of a rotation sweep with the tool rotation of each
    /// (radians, strictly increasing, spanning less than a turn). With an
    /// empty sweep the part must be long enough for the moment axis.
    ///
    /// [`teach`](Self::teach) grabs these views on an arm; this is the same
    /// step for views obtained otherwise, with the thresholded outline
    /// whatever `config.outline` says ([`Outline::Subpixel`] reads the
    /// images, which `teach` keeps).
    pub fn from_goal_views(
        front_end: Preprocessor,
        goal_view: &Mask,
        sweep: &[(Mask, f64)],
        config: &EncoderConfig,
    ) -> Result<Self, ServoError> {
        let sweep: Vec<_> = sweep.iter().map(|(m, a)| ((m, None), *a)).collect();
        Self::from_views(
            front_end,
            (goal_view, None),
            &sweep,
            &EncoderConfig {
                outline: Outline::Thresholded,
                ..config.clone()
            },
        )
    }

    /// [`from_goal_views`](Self::from_goal_views) with each silhouette's
    /// image where `config` asks for the sub-pixel outline (then every view
    /// must come with its image).
    fn from_views<'v>(
        front_end: Preprocessor,
        goal_view: (&'v Mask, Option<&RgbImage>),
        sweep: &[((&'v Mask, Option<&RgbImage>), f64)],
        config: &EncoderConfig,
    ) -> Result<Self, ServoError> {
        config.validate()?;
        let outline = config.outline;
        let front_config = *front_end.config();
        fn prepared<'m>(mask: &'m Mask, config: &EncoderConfig) -> Cow<'m, Mask> {
            if config.fill_holes {
                mask.with_holes_filled()
            } else {
                Cow::Borrowed(mask)
            }
        }
        // Teaching reads the coverage of every view: whether the goal gets
        // an eigenspace crop is decided from this read.
        let read = |(mask, image): (&'v Mask, Option<&RgbImage>)| {
            read_view(outline, &front_config, image, prepared(mask, config), true)
        };
        let image_size = (goal_view.0.width(), goal_view.0.height());
        if let Some(((m, _), _)) = sweep
            .iter()
            .find(|((m, _), _)| (m.width(), m.height()) != image_size)
        {
            return Err(ServoError::ImageSize {
                expected: image_size,
                found: (m.width(), m.height()),
            });
        }
        let goal_read = read(goal_view)?;
        if goal_read.at_border {
            return Err(ServoError::GoalAtBorder);
        }
        let goal = State {
            centroid: goal_read.centroid,
            area: goal_read.area,
            orientation: 0.0,
            touches_border: false,
        };
        if Self::wants_axis(&goal_read.mask, config)? {
            let goal_axis = raw_axis(&goal_read.moments).ok_or(ServoError::OutOfView)?;
            return Ok(Self {
                front_end,
                balance: None,
                fill_holes: config.fill_holes,
                outline,
                model: OrientationModel::Axis { goal_axis },
                goal,
                teaching_images: 1,
                image_size,
            });
        }
        if sweep.len() < 8 {
            return Err(ServoError::InvalidConfig {
                name: "rotation sweep views",
                value: sweep.len() as f64,
                expected: ">= 8 for a part without a long axis",
            });
        }
        let grid = CropGrid {
            size: config.crop_size,
            spacing: 2.5 * radius_of(&goal_read.mask, goal.centroid).max(1.0)
                / f64::from(config.crop_size),
        };
        let mut crops = Vec::with_capacity(sweep.len());
        let mut angles = Vec::with_capacity(sweep.len());
        for (view, angle) in sweep {
            let r = read(*view)?;
            if r.at_border {
                return Err(ServoError::GoalAtBorder);
            }
            crops.push(grid.sample(&r, r.crop_centre, (r.area / goal.area).sqrt()));
            angles.push(*angle);
        }
        let space = Eigenspace::train(
            &crops,
            &EigenspaceConfig {
                components: config.components,
                allow_duplicates: true,
                ..EigenspaceConfig::default()
            },
        )?;
        let projections = crops
            .iter()
            .map(|c| space.project(c))
            .collect::<Result<Vec<_>, _>>()?;
        let coding = OrientationCoding::search(&projections, &angles, &config.coding)?;
        let goal_crop = grid.sample(&goal_read, goal_read.crop_centre, 1.0);
        let goal_angle = coding.decode(&space.project(&goal_crop)?)?.angle;
        Ok(Self {
            front_end,
            balance: None,
            fill_holes: config.fill_holes,
            outline,
            model: OrientationModel::Eigen(Box::new(EigenModel {
                space,
                coding,
                grid,
                goal_angle,
            })),
            goal,
            teaching_images: 1 + sweep.len(),
            image_size,
        })
    }

    /// The state of a hand-camera image; [`ServoError::OutOfView`] when no
    /// part is in it.
    pub fn encode(&self, image: &RgbImage) -> Result<State, ServoError> {
        let (_, state) = self.observe(image)?;
        state.ok_or(ServoError::OutOfView)
    }

    /// The silhouette of `image` and its state (`None` without a part).
    pub fn observe(&self, image: &RgbImage) -> Result<(Mask, Option<State>), ServoError> {
        let balanced = self.balance.and_then(|b| b.apply(image));
        let image = balanced.as_ref().unwrap_or(image);
        let mask = self.front_end.silhouette(image)?;
        let state = match self.encode_balanced(Some(image), &mask) {
            Ok(s) => Some(s),
            Err(ServoError::OutOfView) => None,
            Err(e) => return Err(e),
        };
        Ok((mask, state))
    }

    /// The state of a silhouette of `image` (for example one a target
    /// selection made); [`ServoError::OutOfView`] when it is empty.
    pub fn encode_view(&self, image: &RgbImage, mask: &Mask) -> Result<State, ServoError> {
        let balanced = self.balance.and_then(|b| b.apply(image));
        self.encode_balanced(Some(balanced.as_ref().unwrap_or(image)), mask)
    }

    /// The state of a silhouette alone; [`ServoError::OutOfView`] when it
    /// is empty. Only for an encoder whose height cue is the
    /// [`Outline::Thresholded`]; the sub-pixel outline reads the image
    /// ([`encode_view`](Self::encode_view)), and without it this is
    /// [`ServoError::ImageNeeded`].
    pub fn encode_mask(&self, mask: &Mask) -> Result<State, ServoError> {
        self.encode_balanced(None, mask)
    }

    fn encode_balanced(&self, image: Option<&RgbImage>, mask: &Mask) -> Result<State, ServoError> {
        let found = (mask.width(), mask.height());
        if found != self.image_size {
            return Err(ServoError::ImageSize {
                expected: self.image_size,
                found,
            });
        }
        let r = read_view(
            self.outline,
            self.front_end.config(),
            image,
            self.prepared(mask),
            matches!(self.model, OrientationModel::Eigen(_)),
        )?;
        let orientation = match &self.model {
            OrientationModel::Axis { goal_axis } => {
                axis_difference(raw_axis(&r.moments).ok_or(ServoError::OutOfView)? - goal_axis)
            }
            OrientationModel::Eigen(m) => {
                let crop = m
                    .grid
                    .sample(&r, r.crop_centre, (r.area / self.goal.area).sqrt());
                let estimate = m.coding.decode(&m.space.project(&crop)?)?;
                wrap(estimate.angle - m.goal_angle, estimate.modulo)
            }
            OrientationModel::Uncoded => 0.0,
        };
        Ok(State {
            centroid: r.centroid,
            area: r.area,
            orientation,
            touches_border: r.at_border,
        })
    }

    /// Width and height of the images the encoder was taught from; it
    /// encodes only images of this size.
    pub fn image_size(&self) -> (u32, u32) {
        self.image_size
    }

    /// The goal view's state.
    pub fn goal(&self) -> &State {
        &self.goal
    }

    /// How the orientation is coded.
    pub fn source(&self) -> OrientationSource {
        match &self.model {
            OrientationModel::Axis { .. } => OrientationSource::Axis,
            OrientationModel::Eigen(m) => OrientationSource::Eigen {
                coding: *m.coding.coding(),
                symmetry: m.coding.symmetry(),
            },
            OrientationModel::Uncoded => OrientationSource::Uncoded,
        }
    }

    /// The period of the orientation, radians: π for the moment axis,
    /// 2π/n for an n-fold symmetric part's eigenspace coding.
    pub fn orientation_period(&self) -> f64 {
        match &self.model {
            OrientationModel::Axis { .. } => PI,
            OrientationModel::Eigen(m) => m.coding.modulo(),
            OrientationModel::Uncoded => TAU,
        }
    }

    /// Images grabbed to teach it (the goal view and the sweep).
    pub fn teaching_images(&self) -> usize {
        self.teaching_images
    }

    /// The front end it codes silhouettes with.
    pub fn front_end(&self) -> &Preprocessor {
        &self.front_end
    }

    /// Selects the target silhouette by `target` from now on (§8, Fig. 16:
    /// the other parts in view clipped); typically the target's colour and
    /// the goal view's centroid as its expected place. Errors: a target
    /// the front end refuses.
    pub fn set_target(&mut self, target: Target) -> Result<(), ServoError> {
        self.front_end = self.front_end.with_target(target)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests;
