//! Every default a configuration's rustdoc states is the value its
//! `Default` gives.
//!
//! The test reads each field's `///` lines from the source file that
//! declares it and checks the value they state after "Default" against the
//! `Default` implementation: the doc states a default once, and this keeps
//! it true. Every field of a listed struct whose doc states a default must
//! be checked here (a new field without a row fails the test).
//!
//! Numbers are read in the doc's units: "mm" is 10⁻³ m, "°" is converted to
//! radians; "10,000" is ten thousand.

use eyeinhand::learn::{QTableConfig, RewardShaping, TemperatureSchedule, Turns};
use eyeinhand::servo::{
    CascadeConfig, CascadeLimits, EncoderConfig, EnvelopeConfig, GoalTolerance, IbvsConfig,
    MountCheckConfig, Outline, ParallaxConfig, ReinforceCascadeConfig, ReinforceConfig,
    ServoLimits, SupervisedConfig, TrustConfig, WarmStartConfig,
};
use eyeinhand::vision::{Background, PreprocessorConfig, Target, Threshold};
use std::collections::{BTreeMap, BTreeSet};

/// The `///` lines of every field of `pub struct name` in `file` (relative
/// to the crate root), each field's joined into one line.
fn field_docs(file: &str, name: &str) -> BTreeMap<String, String> {
    let path = format!("{}/{file}", env!("CARGO_MANIFEST_DIR"));
    let source = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let head = format!("pub struct {name} {{");
    let start = source
        .find(&head)
        .unwrap_or_else(|| panic!("{file} declares no `{head}`"));
    let mut docs = BTreeMap::new();
    let mut doc = Vec::new();
    for line in source[start + head.len()..].lines() {
        let line = line.trim();
        if line == "}" {
            break;
        }
        if let Some(text) = line.strip_prefix("///") {
            doc.push(text.trim().to_owned());
        } else if let Some(field) = line.strip_prefix("pub ") {
            let field = field.split(':').next().unwrap_or_default().to_owned();
            docs.insert(field, doc.join(" "));
            doc.clear();
        } else if !line.starts_with("#[") {
            doc.clear();
        }
    }
    assert!(!docs.is_empty(), "{file}: `{name}` has no public fields");
    docs
}

/// One documented struct: its fields' docs and which of them were checked.
struct Documented {
    name: &'static str,
    docs: BTreeMap<String, String>,
    checked: BTreeSet<String>,
}

impl Documented {
    fn new(file: &str, name: &'static str) -> Self {
        Self {
            name,
            docs: field_docs(file, name),
            checked: BTreeSet::new(),
        }
    }

    /// The doc of `field` from its first "Default" on.
    fn stated(&mut self, field: &str) -> &str {
        let doc = self
            .docs
            .get(field)
            .unwrap_or_else(|| panic!("{}::{field} is not a documented field", self.name));
        let at = doc
            .find("Default")
            .unwrap_or_else(|| panic!("{}::{field} states no default: {doc}", self.name));
        self.checked.insert(field.to_owned());
        &doc[at..]
    }

    /// Checks that the number the doc of `field` states after the markers
    /// `after` (found one after the other from its "Default") is `actual`.
    fn number(&mut self, field: &str, after: &[&str], actual: f64) -> &mut Self {
        let name = self.name;
        let mut rest = self.stated(field);
        for marker in after {
            let at = rest.find(marker).unwrap_or_else(|| {
                panic!("{name}::{field}: no `{marker}` in its stated default `{rest}`")
            });
            rest = &rest[at + marker.len()..];
        }
        let stated = parse_number(rest)
            .unwrap_or_else(|| panic!("{name}::{field}: no number after {after:?} in `{rest}`"));
        // Relative 10⁻⁶: the f32 fields' defaults widened to f64.
        let close = (stated - actual).abs() <= 1e-6 * stated.abs().max(actual.abs());
        assert!(
            close,
            "{name}::{field}: the doc states {stated} ({after:?} in `{rest}`), Default gives {actual}"
        );
        self
    }

    /// Checks that the doc of `field` states its default as `text` and that
    /// the default `holds` (the caller's comparison with the real value).
    fn text(&mut self, field: &str, text: &str, holds: bool) -> &mut Self {
        let name = self.name;
        let stated = self.stated(field);
        assert!(
            stated.starts_with(text),
            "{name}::{field}: the doc states `{stated}`, expected `{text}`"
        );
        assert!(holds, "{name}::{field}: Default is not `{text}`");
        self
    }

    /// Checks that every field whose doc states a default was checked.
    fn all_checked(&self) {
        for (field, doc) in &self.docs {
            if doc.contains("Default") {
                assert!(
                    self.checked.contains(field),
                    "{}::{field} states a default that this test does not check: {doc}",
                    self.name
                );
            }
        }
    }
}

/// The number at the start of `text` (after spaces), in SI units: a
/// following " mm" multiplies by 10⁻³, a following "°" converts to radians.
fn parse_number(text: &str) -> Option<f64> {
    let text = text.trim_start();
    let bytes = text.as_bytes();
    let mut end = 0;
    while end < bytes.len() {
        let c = bytes[end];
        let next_is_digit = bytes.get(end + 1).is_some_and(u8::is_ascii_digit);
        let part = c.is_ascii_digit()
            || c == b'.' && next_is_digit
            || c == b',' && next_is_digit && bytes.get(end + 2).is_some_and(u8::is_ascii_digit)
            || c == b'e' && end > 0 && (next_is_digit || bytes.get(end + 1) == Some(&b'-'))
            || c == b'-' && (end == 0 || bytes[end - 1] == b'e');
        if !part {
            break;
        }
        end += 1;
    }
    let value: f64 = text[..end].replace(',', "").parse().ok()?;
    let unit = &text[end..];
    Some(if unit.starts_with(" mm") {
        value * 1e-3
    } else if unit.starts_with('°') {
        value.to_radians()
    } else {
        value
    })
}

#[test]
fn numbers_are_read_in_the_docs_units() {
    assert_eq!(parse_number(" 0.5 (an axis ratio"), Some(0.5));
    assert_eq!(parse_number("6 mm."), Some(0.006));
    assert_eq!(parse_number("15°."), Some(15f64.to_radians()));
    assert_eq!(parse_number("10,000."), Some(10_000.0));
    assert_eq!(parse_number("0.3, 1, 2.5"), Some(0.3));
    assert_eq!(parse_number("1e-6."), Some(1e-6));
    assert_eq!(parse_number("2: with"), Some(2.0));
    assert_eq!(parse_number("`true`"), None);
    assert_eq!(parse_number(""), None);
}

#[test]
fn supervised_defaults_are_the_documented_ones() {
    let file = "src/servo/supervised/config.rs";
    let t = GoalTolerance::default();
    let mut d = Documented::new(file, "GoalTolerance");
    d.number("translation", &["Default"], t.translation)
        .number("height", &["Default"], t.height)
        .number("rotation", &["Default"], t.rotation)
        .all_checked();

    let l = ServoLimits::default();
    let c = SupervisedConfig::default();
    let mut d = Documented::new(file, "ServoLimits");
    d.text(
        "tolerance",
        "Default [`GoalTolerance::default`]",
        l.tolerance == t,
    )
    .number("max_step", &["("], l.max_step.translation)
    .number("max_step", &["(", ","], l.max_step.height)
    .number("max_step", &["(", ",", ","], l.max_step.rotation)
    .text(
        "max_step",
        "Default: the taught ranges of [`SupervisedConfig`]",
        l.max_step.translation == c.teach_translation
            && l.max_step.height == c.teach_height
            && l.max_step.rotation == c.teach_rotation,
    )
    .number("range_margin", &["Default"], l.range_margin)
    .number("max_images", &["Default"], l.max_images as f64)
    .number("gain", &["Default"], l.gain)
    .all_checked();

    let mut d = Documented::new(file, "SupervisedConfig");
    d.text(
        "encoder",
        "Default [`EncoderConfig::default`]",
        c.encoder == EncoderConfig::default(),
    )
    .number("teach_translation", &["Default"], c.teach_translation)
    .number("teach_height", &["Default"], c.teach_height)
    .number("teach_rotation", &["Default"], c.teach_rotation)
    .number("teach_samples", &["Default"], c.teach_samples as f64)
    .number("seed", &["Default"], c.seed as f64)
    .number("terms", &["Default"], c.terms as f64)
    .number("order", &["Default"], c.order as f64)
    .text(
        "fit",
        "Default `Fit::LeastSquares { ridge: 1e-6 }`",
        format!("{:?}", c.fit) == "LeastSquares { ridge: 1e-6 }",
    )
    .text(
        "limits",
        "Default [`ServoLimits::default`]",
        c.limits == ServoLimits::default(),
    )
    .text(
        "parallax",
        "Default `Some(ParallaxConfig::default())`",
        c.parallax == Some(ParallaxConfig::default()),
    )
    .all_checked();

    let p = ParallaxConfig::default();
    let mut d = Documented::new("src/servo/parallax/mod.rs", "ParallaxConfig");
    d.number("probe", &["Default"], p.probe)
        .number("max_height_error", &["Default"], p.max_height_error)
        .number("max_yaw_error", &["Default"], p.max_yaw_error)
        .all_checked();
}

#[test]
fn cascade_defaults_are_the_documented_ones() {
    let file = "src/servo/cascade/config.rs";
    let l = CascadeLimits::default();
    let mut d = Documented::new(file, "CascadeLimits");
    d.number("tilt_tolerance", &["Default"], l.tilt_tolerance)
        .number(
            "coarse_tilt_tolerance",
            &["Default"],
            l.coarse_tilt_tolerance,
        )
        .number("max_tilt_step", &["Default"], l.max_tilt_step)
        .number("range_margin", &["Default"], l.range_margin)
        .number("max_images", &["Default"], l.max_images as f64)
        .all_checked();

    let c = CascadeConfig::default();
    let planar = SupervisedConfig::default();
    let tolerance = c.planar.limits.tolerance;
    let mut d = Documented::new(file, "CascadeConfig");
    d.number("planar", &["widened to"], tolerance.translation)
        .number("planar", &["widened to", ","], tolerance.height)
        .number("planar", &["in height and"], tolerance.rotation)
        .number(
            "planar",
            &["planar default of"],
            planar.limits.tolerance.translation,
        )
        .text(
            "planar",
            "Default [`SupervisedConfig::default`] with the goal tolerance widened",
            SupervisedConfig {
                limits: ServoLimits {
                    tolerance: planar.limits.tolerance,
                    ..c.planar.limits
                },
                ..c.planar.clone()
            } == planar,
        )
        .number("teach_tilt", &["Default"], c.teach_tilt)
        .number("teach_samples", &["Default"], c.teach_samples as f64)
        .number("fine_samples", &["Default"], c.fine_samples as f64)
        .number("fine_scale", &["Default"], c.fine_scale)
        .number("fine_scale", &["±"], c.fine_scale * c.teach_tilt)
        .number(
            "fine_scale",
            &["tilt, ±"],
            c.fine_scale * c.planar.teach_translation,
        )
        .number(
            "fine_scale",
            &["tilt, ±", "±"],
            c.fine_scale * c.planar.teach_height,
        )
        .number(
            "fine_scale",
            &["in height, ±"],
            c.fine_scale * c.planar.teach_rotation,
        )
        .number("seed", &["Default"], c.seed as f64)
        .number("ridge", &["Default"], c.ridge)
        .number("terms", &["Default"], c.terms as f64)
        .number("order", &["Default"], c.order as f64)
        .text(
            "limits",
            "Default [`CascadeLimits::default`]",
            c.limits == l,
        )
        .all_checked();
}

#[test]
fn reinforce_defaults_are_the_documented_ones() {
    let c = ReinforceConfig::default();
    let table = |distance_gain| QTableConfig {
        shaping: RewardShaping {
            distance_gain,
            ..RewardShaping::default()
        },
        replays_per_step: 4,
        initial_q: 0.0,
        ..QTableConfig::default()
    };
    let mut d = Documented::new("src/servo/rl/reinforce/config.rs", "ReinforceConfig");
    d.number("tolerance_px", &["Default"], c.tolerance_px)
        .number("tolerance_angle", &["Default"], c.tolerance_angle)
        .number("translation_range", &["Default"], c.translation_range)
        .number("translation_bins", &["Default"], c.translation_bins as f64)
        .number("translation_scale", &["Default"], c.translation_scale)
        .number("rotation_range", &["Default"], c.rotation_range)
        .number("rotation_bins", &["Default"], c.rotation_bins as f64)
        .number("rotation_scale", &["Default"], c.rotation_scale)
        .number("translation_step", &["gain"], c.translation_step.gain)
        .number("translation_step", &["min"], c.translation_step.min)
        .number("translation_step", &["max"], c.translation_step.max)
        .number("rotation_step", &["gain"], c.rotation_step.gain)
        .number("rotation_step", &["min"], c.rotation_step.min)
        .number("rotation_step", &["max"], c.rotation_step.max)
        .number("translation_table", &["distance gain of"], 0.1)
        .number("translation_table", &["Q of"], 0.0)
        .number("translation_table", &["Q of", "and"], 4.0)
        .text(
            "translation_table",
            "Default [`QTableConfig::default`] with",
            c.translation_table == table(0.1),
        )
        .number("rotation_table", &["distance gain of"], 5.0)
        .number("rotation_table", &["Q of"], 0.0)
        .number("rotation_table", &["Q of", "and"], 4.0)
        .text(
            "rotation_table",
            "Default [`QTableConfig::default`] with",
            c.rotation_table == table(5.0),
        )
        .number("schedule", &["initial"], c.schedule.initial)
        .number("schedule", &["decay"], c.schedule.decay)
        .number("schedule", &["minimum"], c.schedule.minimum)
        .number("max_rounds", &["Default"], c.max_rounds as f64)
        .number("max_steps", &["Default"], c.max_steps as f64)
        .number("max_images", &["Default"], c.max_images as f64)
        .number("lost_penalty", &["Default"], c.lost_penalty)
        .number("out_of_range", &["Default"], c.out_of_range)
        .number("seed", &["Default"], c.seed as f64)
        .all_checked();

    let w = WarmStartConfig::default();
    let mut d = Documented::new("src/servo/rl/reinforce/warm_start.rs", "WarmStartConfig");
    // "0.3, 1, 2.5, 5.5 mm": the unit follows the last offset only.
    let mut at: Vec<&str> = vec!["Default"];
    for (k, &offset) in w.translations.iter().enumerate() {
        let last = k + 1 == w.translations.len();
        d.number(
            "translations",
            &at,
            if last { offset } else { offset * 1e3 },
        );
        at.push(",");
    }
    let mut at: Vec<&str> = vec!["Default"];
    for &offset in &w.rotations {
        d.number("rotations", &at, offset);
        at.push(",");
    }
    d.number("sweeps", &["Default"], w.sweeps as f64)
        .all_checked();
}

#[test]
fn reinforce_cascade_defaults_are_the_documented_ones() {
    let c = ReinforceCascadeConfig::default();
    let base = ReinforceConfig::default();
    let p = c.planar;
    let mut d = Documented::new(
        "src/servo/rl/reinforce_cascade/config.rs",
        "ReinforceCascadeConfig",
    );
    let both = |t: QTableConfig| QTableConfig {
        shaping: RewardShaping {
            distance_discount: Some(1.0),
            ..t.shaping
        },
        discount: 0.5,
        ..t
    };
    let rotation_with = |distance_gain| QTableConfig {
        shaping: RewardShaping {
            distance_gain,
            ..p.rotation_table.shaping
        },
        ..p.rotation_table
    };
    d.number("planar", &["`tolerance_px`"], p.tolerance_px)
        .number("planar", &["`tolerance_angle`"], p.tolerance_angle)
        .number("planar", &["`max_images`"], p.max_images as f64)
        .number("planar", &["`max_steps`"], p.max_steps as f64)
        .number("planar", &["`max_rounds`"], p.max_rounds as f64)
        .number("planar", &["`rotation_step.min`"], p.rotation_step.min)
        .number(
            "planar",
            &["`distance_discount` `Some("],
            p.translation_table
                .shaping
                .distance_discount
                .unwrap_or(f64::NAN),
        )
        .number("planar", &["discount `γ` of"], p.translation_table.discount)
        .text(
            "planar",
            "Default [`ReinforceConfig::default`] with",
            p.translation_table == both(base.translation_table)
                && p.rotation_table == both(base.rotation_table)
                && ReinforceConfig {
                    tolerance_px: base.tolerance_px,
                    tolerance_angle: base.tolerance_angle,
                    max_images: base.max_images,
                    max_steps: base.max_steps,
                    max_rounds: base.max_rounds,
                    rotation_step: base.rotation_step,
                    translation_table: base.translation_table,
                    rotation_table: base.rotation_table,
                    ..p
                } == base,
        )
        .number("tilt_tolerance", &["Default"], c.tilt_tolerance)
        .number(
            "coarse_tilt_tolerance",
            &["Default"],
            c.coarse_tilt_tolerance,
        )
        .number("tilt_range", &["Default"], c.tilt_range)
        .number("tilt_bins", &["Default"], c.tilt_bins as f64)
        .number("tilt_scale", &["Default"], c.tilt_scale)
        .number("tilt_step", &["gain"], c.tilt_step.gain)
        .number("tilt_step", &["min"], c.tilt_step.min)
        .number("tilt_step", &["max"], c.tilt_step.max)
        .number(
            "tilt_table",
            &["distance gain of"],
            c.tilt_table.shaping.distance_gain,
        )
        .text(
            "tilt_table",
            "Default: the rotation table of `planar` with a distance gain",
            c.tilt_table == rotation_with(c.tilt_table.shaping.distance_gain),
        )
        .number("height_tolerance", &["Default"], c.height_tolerance)
        .number("height_range", &["Default"], c.height_range)
        .number("height_bins", &["Default"], c.height_bins as f64)
        .number("height_scale", &["Default"], c.height_scale)
        .number("height_step", &["gain"], c.height_step.gain)
        .number("height_step", &["min"], c.height_step.min)
        .number("height_step", &["max"], c.height_step.max)
        .number(
            "height_table",
            &["distance gain of"],
            c.height_table.shaping.distance_gain,
        )
        .text(
            "height_table",
            "Default: the rotation table of `planar` with a distance gain",
            c.height_table == rotation_with(c.height_table.shaping.distance_gain),
        )
        .number("max_passes", &["Default"], c.max_passes as f64)
        .number("planning_sweeps", &["Default"], c.planning_sweeps as f64)
        .text(
            "turns",
            "Default [`Turns::Together`]",
            c.turns == Turns::Together,
        )
        .all_checked();
}

#[test]
fn ibvs_encoder_and_guard_defaults_are_the_documented_ones() {
    let c = IbvsConfig::default();
    let mut d = Documented::new("src/servo/ibvs/config.rs", "IbvsConfig");
    d.number("gain", &["Default"], c.gain)
        .number("max_translation", &["Default"], c.max_translation)
        .number("max_rotation", &["Default"], c.max_rotation)
        .number("position_tolerance", &["Default"], c.position_tolerance)
        .number("depth_tolerance", &["Default"], c.depth_tolerance)
        .number("angle_tolerance", &["Default"], c.angle_tolerance)
        .number("max_images", &["Default"], c.max_images as f64)
        .number("min_area_ratio", &["Default"], c.min_area_ratio)
        .number("border_margin", &["Default"], f64::from(c.border_margin))
        .text(
            "interaction",
            "Default [`InteractionModel::Current`]",
            format!("{:?}", c.interaction) == "Current",
        )
        .all_checked();

    let c = EncoderConfig::default();
    let mut d = Documented::new("src/servo/state/config.rs", "EncoderConfig");
    d.number("axis_anisotropy", &["Default"], c.axis_anisotropy)
        .number("rotation_views", &["Default"], c.rotation_views as f64)
        .number(
            "rotation_views",
            &["("],
            (360.0 / c.rotation_views as f64).to_radians(),
        )
        .number("crop_size", &["Default"], f64::from(c.crop_size))
        .number("components", &["Default"], c.components as f64)
        .number(
            "coding",
            &["symmetry tolerance of"],
            c.coding.symmetry_tolerance,
        )
        .text(
            "coding",
            "Default [`CodingConfig::default`] with",
            eyeinhand::eigen::CodingConfig {
                symmetry_tolerance: c.coding.symmetry_tolerance,
                ..Default::default()
            } == c.coding,
        )
        .text("fill_holes", "Default `true`", c.fill_holes)
        .text("white_balance", "Default `true`", c.white_balance)
        .text(
            "outline",
            "Default [`Outline::Subpixel`]",
            c.outline == Outline::Subpixel,
        )
        .all_checked();

    let c = MountCheckConfig::default();
    let mut d = Documented::new("src/servo/mount/mod.rs", "MountCheckConfig");
    d.number("strip", &["Default"], c.strip)
        .number("max_shift", &["Default"], c.max_shift)
        .number("max_turn", &["Default"], c.max_turn)
        .number("min_score", &["Default"], c.min_score)
        .number("search", &["Default"], f64::from(c.search))
        .all_checked();

    let c = EnvelopeConfig::default();
    let mut d = Documented::new("src/servo/envelope.rs", "EnvelopeConfig");
    d.number("margin", &["Default"], c.margin)
        .number("margin", &["("], c.margin)
        .number("tilt_margin", &["Default"], c.tilt_margin)
        .all_checked();

    let c = TrustConfig::default();
    let mut d = Documented::new("src/servo/trust.rs", "TrustConfig");
    d.number("spread", &["Default"], c.spread)
        .number("height_bias", &["Default"], c.height_bias)
        .all_checked();
}

#[test]
fn vision_and_learning_defaults_are_the_documented_ones() {
    let c = PreprocessorConfig::default();
    let mut d = Documented::new("src/vision/mod.rs", "PreprocessorConfig");
    d.number("radius", &["Default"], f64::from(c.radius))
        .text(
            "threshold",
            "Default `Threshold::Otsu { min: 30 }`",
            c.threshold == Threshold::Otsu { min: 30 },
        )
        .text("cleanup", "Default `true`", c.cleanup)
        .text("largest_component", "Default `true`", c.largest_component)
        .text("hysteresis", "Default `false`", !c.hysteresis)
        .number("round_tolerance", &["("], c.round_tolerance)
        .text(
            "round_tolerance",
            "Default [`DEFAULT_ROUND_TOLERANCE`]",
            c.round_tolerance == eyeinhand::vision::DEFAULT_ROUND_TOLERANCE,
        )
        .text(
            "target",
            "Default [`Target::default`]",
            c.target == Target::default(),
        )
        .text(
            "background",
            "Default [`Background::Learn`]",
            c.background == Background::Learn,
        )
        .all_checked();

    let c = QTableConfig::default();
    let mut d = Documented::new("src/learn/table.rs", "QTableConfig");
    d.number("learning_rate", &["Default"], c.learning_rate)
        .number("discount", &["Default"], c.discount)
        .number("initial_q", &["Default"], c.initial_q)
        .text(
            "shaping",
            "Default [`RewardShaping::default`]",
            c.shaping == RewardShaping::default(),
        )
        .number("replay_capacity", &["Default"], c.replay_capacity as f64)
        .number("replays_per_step", &["Default"], c.replays_per_step as f64)
        .all_checked();

    let c = RewardShaping::default();
    let mut d = Documented::new("src/learn/replay.rs", "RewardShaping");
    d.number("goal_reward", &["Default"], c.goal_reward)
        .number("step_cost", &["Default"], c.step_cost)
        .number("distance_gain", &["Default"], c.distance_gain)
        .number("backstep_punishment", &["Default"], c.backstep_punishment)
        .all_checked();
    assert!(
        d.docs["distance_discount"].contains("`None` (the default)")
            && c.distance_discount.is_none()
    );

    let c = TemperatureSchedule::default();
    let mut d = Documented::new("src/learn/policy.rs", "TemperatureSchedule");
    d.number("initial", &["Default"], c.initial)
        .number("decay", &["Default"], c.decay)
        .number("minimum", &["Default"], c.minimum)
        .all_checked();
}

#[cfg(feature = "sim")]
#[test]
fn render_defaults_are_the_documented_ones() {
    use eyeinhand::sim::render::{
        AdapterPreference, Defocus, RenderConfig, SensorNoise, Shadows, Soiling,
    };
    let file = "src/sim/render/config.rs";
    let c = RenderConfig::default();
    let mut d = Documented::new(file, "RenderConfig");
    d.text(
        "adapter",
        "Default [`AdapterPreference::Auto`]",
        c.adapter == AdapterPreference::Auto,
    )
    .text("adapter_name", "Default `None`", c.adapter_name.is_none())
    .number("samples", &["Default"], f64::from(c.samples))
    .text(
        "shadows",
        "Default `Some(Shadows::default())`",
        c.shadows == Some(Shadows::default()),
    )
    .text("defocus", "Default `None`", c.defocus.is_none())
    .text("noise", "Default `None`", c.noise.is_none())
    .text("soiling", "Default `None`", c.soiling.is_none())
    .text("background", "Default black", c.background == [0.0; 3])
    .all_checked();

    let c = Shadows::default();
    let mut d = Documented::new(file, "Shadows");
    d.number("map_size", &["Default"], f64::from(c.map_size))
        .number("penumbra", &["Default"], f64::from(c.penumbra))
        .all_checked();

    let c = Defocus::default();
    let mut d = Documented::new(file, "Defocus");
    d.number("sigma", &["Default"], f64::from(c.sigma))
        .all_checked();

    let c = SensorNoise::default();
    let mut d = Documented::new(file, "SensorNoise");
    d.number("sigma", &["Default"], f64::from(c.sigma))
        .number("seed", &["Default"], c.seed as f64)
        .all_checked();

    let c = Soiling::default();
    let mut d = Documented::new(file, "Soiling");
    d.number("seed", &["Default"], c.seed as f64)
        .number("coverage", &["Default"], f64::from(c.coverage))
        .number("contrast", &["Default"], f64::from(c.contrast))
        .number("stain_size", &["Default"], f64::from(c.stain_size))
        .number("dust", &["Default"], f64::from(c.dust))
        .number("speck_size", &["Default"], f64::from(c.speck_size))
        .all_checked();
}

#[test]
fn eigen_fuzzy_learning_and_cell_defaults_are_the_documented_ones() {
    use eyeinhand::eigen::{CodingConfig, EigenspaceConfig};
    use eyeinhand::fuzzy::{DEFAULT_MAX_BATCH_RULES, GradientDescentConfig, LeastSquaresConfig};
    use eyeinhand::learn::{RunOptions, Selection};
    use eyeinhand::planar_cell::{CameraMount, PartPose, PlanarCellConfig, ToolPose, Workspace};
    use eyeinhand::recognise::RecogniserConfig;

    let c = RecogniserConfig::default();
    let mut d = Documented::new("src/recognise/mod.rs", "RecogniserConfig");
    d.number("min_area", &["Default"], c.min_area as f64)
        .number("accept", &["Default"], c.accept)
        .number("min_confidence", &["Default"], c.min_confidence)
        .number("extent_floor", &["Defaults"], c.extent_floor.0)
        .number("extent_floor", &["Defaults", "and"], c.extent_floor.1)
        .number("ratio_floor", &["Default"], c.ratio_floor)
        .number("join_gap", &["Default"], c.join_gap)
        .all_checked();

    let c = EigenspaceConfig::default();
    let mut d = Documented::new("src/eigen/pca.rs", "EigenspaceConfig");
    d.number("components", &["Default"], c.components as f64)
        .text("allow_duplicates", "Default `false`", !c.allow_duplicates)
        .text(
            "rank_tolerance",
            "Default `1e-10`",
            c.rank_tolerance == 1e-10,
        )
        .number(
            "iterations_per_order",
            &["Default"],
            c.iterations_per_order as f64,
        )
        .all_checked();

    let c = CodingConfig::default();
    let mut d = Documented::new("src/eigen/coding.rs", "CodingConfig");
    d.text("components", "Default `None`", c.components.is_none())
        .number("max_symmetry", &["Default"], f64::from(c.max_symmetry))
        .number("symmetry_tolerance", &["Default"], c.symmetry_tolerance)
        .all_checked();

    let c = GradientDescentConfig::default();
    let mut d = Documented::new("src/fuzzy/gradient.rs", "GradientDescentConfig");
    d.number("epochs", &["Default"], c.epochs as f64)
        .number("rate", &["Default"], c.rate)
        .number("decay", &["Default"], c.decay)
        .number("target_rms", &["Default"], c.target_rms)
        .number("seed", &["Default"], c.seed as f64)
        .all_checked();

    let c = LeastSquaresConfig::default();
    let mut d = Documented::new("src/fuzzy/least_squares.rs", "LeastSquaresConfig");
    d.number("ridge", &["Default"], c.ridge)
        .text(
            "max_rules",
            "Default [`DEFAULT_MAX_BATCH_RULES`]",
            c.max_rules == DEFAULT_MAX_BATCH_RULES,
        )
        .all_checked();

    let c = RunOptions::default();
    let mut d = Documented::new("src/learn/modes.rs", "RunOptions");
    d.text(
        "selection",
        "Default [`Selection::Greedy`]",
        c.selection == Selection::Greedy,
    )
    .text("learn", "Default `false`", !c.learn)
    .number("max_rounds", &["Default"], c.max_rounds as f64)
    .text(
        "turns",
        "Default [`Turns::Alternating`]",
        c.turns == Turns::Alternating,
    )
    .all_checked();

    let file = "src/planar_cell/config.rs";
    let w = Workspace::default();
    let mut d = Documented::new(file, "Workspace");
    d.number("reach", &["Default"], w.reach)
        .number("min_height", &["Default"], w.min_height)
        .number("max_height", &["Default"], w.max_height)
        .all_checked();

    let c = PlanarCellConfig::default();
    let mut d = Documented::new(file, "PlanarCellConfig");
    d.number("width", &["Default"], f64::from(c.width))
        .number("height", &["Default"], f64::from(c.height))
        .number("focal_length", &["Default"], c.focal_length)
        .text(
            "mount",
            "Default [`CameraMount::default`]",
            c.mount == CameraMount::default(),
        )
        .text(
            "part",
            "Default a 30 × 8 mm slat with three holes",
            eyeinhand::planar_cell::PlanarPart::slat(0.03, 0.008, 3).ok() == Some(c.part.clone()),
        )
        .text(
            "part_pose",
            "Default the table frame's origin",
            c.part_pose == PartPose::default(),
        )
        .number("goal", &["Default"], c.goal.height)
        .text(
            "goal",
            "Default 100 mm above the part frame's origin, turned 0",
            c.goal
                == ToolPose {
                    height: c.goal.height,
                    ..ToolPose::default()
                },
        )
        .number("table", &["grey"], f64::from(c.table[0]))
        .text(
            "table",
            "Default grey",
            c.table.iter().all(|&v| v == c.table[0]),
        )
        .number("noise", &["Default"], c.noise)
        .number("seed", &["Default"], c.seed as f64)
        .text(
            "workspace",
            "Default [`Workspace::default`]",
            c.workspace == w,
        )
        .number("ignored_tilt", &["Default"], c.ignored_tilt)
        .all_checked();
}

#[cfg(feature = "sim")]
#[test]
fn simulator_defaults_are_the_documented_ones() {
    use eyeinhand::sim::MotionConfig;
    use eyeinhand::sim::scene::{GraspConfig, PhysicsConfig};

    let c = MotionConfig::default();
    let mut d = Documented::new("src/sim/mod.rs", "MotionConfig");
    d.number("speed", &["Default"], c.speed)
        .number("angular_speed", &["Default"], c.angular_speed)
        .number("settle_time", &["Default"], c.settle_time)
        .all_checked();

    let file = "src/sim/scene.rs";
    let c = PhysicsConfig::default();
    let mut d = Documented::new(file, "PhysicsConfig");
    d.text("dt", "Default 1/240", c.dt == 1.0 / 240.0)
        .number(
            "solver_iterations",
            &["Default"],
            c.solver_iterations as f64,
        )
        .number("table_friction", &["Default"], c.table_friction)
        .number("finger_friction", &["Default"], c.finger_friction)
        .number("settle_time", &["Default"], c.settle_time)
        .number("contact_frequency", &["Default"], c.contact_frequency)
        .all_checked();

    let c = GraspConfig::default();
    let mut d = Documented::new(file, "GraspConfig");
    d.number("clearance", &["Default"], c.clearance)
        .number("close_speed", &["Default"], c.close_speed)
        .number("squeeze", &["Default"], c.squeeze)
        .number("lift", &["Default"], c.lift)
        .number("lift_speed", &["Default"], c.lift_speed)
        .number("hold_time", &["Default"], c.hold_time)
        .number("min_rise", &["Default"], c.min_rise)
        .number("max_slip", &["Default"], c.max_slip)
        .all_checked();
}

#[cfg(feature = "record")]
#[test]
fn recording_defaults_are_the_documented_ones() {
    use eyeinhand::record::RecordConfig;

    let c = RecordConfig::default();
    let mut d = Documented::new("src/record/mod.rs", "RecordConfig");
    d.number("cycle_period", &["Default"], c.cycle_period)
        .text("compress", "Default true", c.compress)
        .number("chunk_size", &["Default"], (c.chunk_size >> 20) as f64)
        .text("chunk_size", "Default 4 MiB", c.chunk_size == 4 << 20)
        .text("images", "Default true", c.images)
        .text("silhouettes", "Default true", c.silhouettes)
        .all_checked();
}
