//! Episodes to MCAP files that Foxglove (and Rerun) open as they are
//! (feature `record`).
//!
//! A [`Recorder`] is a [`servo::Observer`](crate::servo::Observer): hand it
//! to any servo's `run_observed` and it writes what each control cycle saw
//! and did, without changing what the run does. Around a run, the caller
//! adds what the servo cannot see: the transform tree and the truth of the
//! simulated cell ([`Recorder::testbed`], feature `sim`), the overview
//! image, the URDF.
//!
//! [`Replay`] plays a recorded teaching sweep back as the robot, so that
//! a servo is fitted offline from the file.
//!
//! # Channels
//!
//! | topic | schema (encoding) | what |
//! |---|---|---|
//! | `/hand_camera/image` | `foxglove.RawImage` (protobuf), `rgb8` | the grabbed image, once per cycle |
//! | `/hand_camera/silhouette` | `foxglove.RawImage` (protobuf), `mono8` 0/255 | the front end's mask, once per cycle |
//! | `/servo/state` | `eyeinhand.State` (JSON) | the hybrid state, once per cycle (`seen: false` when no part) |
//! | `/servo/motion` | `eyeinhand.ToolMotion` (JSON) | the commanded tool-frame motion, per cycle that commanded one |
//! | `/learner/event` | `eyeinhand.LearnerEvent` (JSON) | episode, mode, action, step, temperature |
//! | `/servo/stage` | `eyeinhand.StageReport` (JSON) | a stage's name and [`ServoReport`] |
//! | `/tf` | `foxglove.FrameTransforms` (protobuf) | world → arm links → flange → tool, fingers, hand camera (sim) |
//! | `/truth/parts` | `foxglove.FrameTransforms` (protobuf) | world → `truth/part_<i>`: the simulator's truth, never seen by a controller (sim) |
//! | `/overview/image` | `foxglove.CompressedImage` (protobuf), PNG | the overview camera (sim) |
//! | `/robot_description` | `std_msgs/String` (JSON) | the testbed's URDF with its actual camera mount (sim); also an attachment `robot.urdf` |
//!
//! Foxglove's schemas are its own protobuf descriptors (vendored from the
//! Foxglove SDK, see `assets/foxglove/README.md`); the crate's own messages
//! are JSON with a JSON Schema, which Foxglove's plot and raw-message panels
//! read. The file is chunked and LZ4-compressed.
//!
//! # Time
//!
//! Log times come from the cycle count, never from the wall clock:
//! cycle n of the recording is stamped n × [`RecordConfig::cycle_period`]
//! (cycles of later runs continue the count), and everything else recorded
//! is stamped with the time of the latest cycle. The same seed gives the
//! same file, byte for byte.
//!
//! # Errors
//!
//! The [`Observer`] methods cannot return errors: a recorder keeps the
//! first error it meets, stops writing, and returns it from
//! [`Recorder::finish`].
//!
//! # Example
//!
//! ```
//! use eyeinhand::record::{RecordConfig, Recorder};
//! use eyeinhand::servo::{Cycle, Observer, State, ToolMotion};
//! use eyeinhand::vision::Mask;
//! use eyeinhand::nalgebra::Point2;
//!
//! let path = std::env::temp_dir().join("eyeinhand-doc-record.mcap");
//! let mut recorder = Recorder::create(&path)?;
//! let image = eyeinhand::image::RgbImage::new(32, 24);
//! let silhouette = Mask::new(32, 24)?;
//! let state = State {
//!     centroid: Point2::new(16.0, 12.0),
//!     area: 40.0,
//!     orientation: 0.0,
//!     touches_border: false,
//! };
//! let motion = ToolMotion::default();
//! for index in 0..3 {
//!     recorder.cycle(&Cycle {
//!         index,
//!         image: &image,
//!         silhouette: &silhouette,
//!         state: Some(&state),
//!         motion: Some(&motion),
//!     });
//! }
//! let summary = recorder.finish()?;
//! assert_eq!(summary.cycles, 3);
//! assert_eq!(summary.messages, 12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod error;
mod grasp;
mod proto;
mod recorded;
mod replay;
#[cfg(feature = "sim")]
mod sim;
#[cfg(feature = "sim")]
pub use sim::{OVERVIEW_FRAME, truth_part_frame};

pub use error::RecordError;
pub use grasp::{GRASP_VERDICT, WRENCH};
pub use recorded::{AfterGrab, Recorded};
pub use replay::{Replay, ReplayError};

use crate::servo::{Cycle, LearnerEvent, Observer, ServoReport, State, ToolMotion};
use image::RgbImage;
use nalgebra::Isometry3;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

/// Topic of the hand-camera images.
pub const HAND_IMAGE: &str = "/hand_camera/image";
/// Topic of the silhouettes.
pub const SILHOUETTE: &str = "/hand_camera/silhouette";
/// Topic of the states.
pub const STATE: &str = "/servo/state";
/// Topic of the commanded motions.
pub const MOTION: &str = "/servo/motion";
/// Topic of the learner events.
pub const LEARNER: &str = "/learner/event";
/// Topic of the stage reports.
pub const STAGE: &str = "/servo/stage";
/// Topic of the arm's transform tree.
pub const TF: &str = "/tf";
/// Topic of the simulator's truth about the parts.
pub const TRUTH_PARTS: &str = "/truth/parts";
/// Topic of the overview camera.
pub const OVERVIEW_IMAGE: &str = "/overview/image";
/// Topic of the robot's URDF.
pub const ROBOT_DESCRIPTION: &str = "/robot_description";

/// Frame of the hand camera (x right, y down, z along the optical axis:
/// Foxglove's camera convention).
pub const HAND_CAMERA_FRAME: &str = "hand_camera";
/// The root frame.
pub const WORLD_FRAME: &str = "world";

/// How a [`Recorder`] writes.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordConfig {
    /// Log time between two cycles, seconds, > 0. Default 0.1.
    pub cycle_period: f64,
    /// Whether chunks are LZ4-compressed. Default true.
    pub compress: bool,
    /// Target uncompressed chunk size, bytes, ≥ 1024. Default 4 MiB.
    pub chunk_size: u64,
    /// Whether each cycle's hand-camera image is written. Default true.
    pub images: bool,
    /// Whether each cycle's silhouette is written. Default true.
    pub silhouettes: bool,
}

impl Default for RecordConfig {
    fn default() -> Self {
        Self {
            cycle_period: 0.1,
            compress: true,
            chunk_size: 4 << 20,
            images: true,
            silhouettes: true,
        }
    }
}

/// What a finished recording holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecordSummary {
    /// Cycles recorded.
    pub cycles: u64,
    /// Messages written, on all channels.
    pub messages: u64,
    /// Channels written.
    pub channels: usize,
}

/// The message encodings the recorder writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    RawImage,
    CompressedImage,
    FrameTransforms,
    Json {
        schema: &'static str,
        definition: &'static str,
    },
}

impl Kind {
    fn schema(self) -> (&'static str, &'static str, &'static [u8]) {
        match self {
            Kind::RawImage => ("foxglove.RawImage", "protobuf", proto::RAW_IMAGE),
            Kind::CompressedImage => (
                "foxglove.CompressedImage",
                "protobuf",
                proto::COMPRESSED_IMAGE,
            ),
            Kind::FrameTransforms => (
                "foxglove.FrameTransforms",
                "protobuf",
                proto::FRAME_TRANSFORMS,
            ),
            Kind::Json { schema, definition } => (schema, "jsonschema", definition.as_bytes()),
        }
    }

    fn message_encoding(self) -> &'static str {
        match self {
            Kind::Json { .. } => "json",
            _ => "protobuf",
        }
    }
}

const STATE_KIND: Kind = Kind::Json {
    schema: "eyeinhand.State",
    definition: include_str!("schemas/State.json"),
};
const MOTION_KIND: Kind = Kind::Json {
    schema: "eyeinhand.ToolMotion",
    definition: include_str!("schemas/ToolMotion.json"),
};
const LEARNER_KIND: Kind = Kind::Json {
    schema: "eyeinhand.LearnerEvent",
    definition: include_str!("schemas/LearnerEvent.json"),
};
const STAGE_KIND: Kind = Kind::Json {
    schema: "eyeinhand.StageReport",
    definition: include_str!("schemas/StageReport.json"),
};
const STRING_KIND: Kind = Kind::Json {
    schema: "std_msgs/String",
    definition: include_str!("schemas/String.json"),
};

#[derive(Serialize)]
struct Xyz {
    x: f64,
    y: f64,
    z: f64,
}

#[derive(Serialize)]
struct StateMsg {
    cycle: u64,
    seen: bool,
    centroid: Option<[f64; 2]>,
    area: Option<f64>,
    orientation: Option<f64>,
    touches_border: Option<bool>,
}

impl StateMsg {
    fn new(cycle: u64, state: Option<&State>) -> Self {
        Self {
            cycle,
            seen: state.is_some(),
            centroid: state.map(|s| [s.centroid.x, s.centroid.y]),
            area: state.map(|s| s.area),
            orientation: state.map(|s| s.orientation),
            touches_border: state.map(|s| s.touches_border),
        }
    }
}

#[derive(Serialize)]
struct MotionMsg {
    cycle: u64,
    translation: Xyz,
    rotation: Xyz,
}

#[derive(Serialize)]
struct LearnerMsg {
    episode: usize,
    mode: usize,
    action: usize,
    step: f64,
    temperature: Option<f64>,
}

#[derive(Serialize)]
struct StageMsg<'a> {
    name: &'a str,
    outcome: String,
    converged: bool,
    images: usize,
    motions: usize,
    largest_translation: f64,
    largest_rotation: f64,
    last_state: StateMsg,
}

#[derive(Serialize)]
struct StringMsg<'a> {
    data: &'a str,
}

fn xyz(v: &nalgebra::Vector3<f64>) -> Xyz {
    Xyz {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}

/// Writes one episode (or several runs) to one MCAP file.
///
/// See the [module docs](self) for the channels and the time base.
pub struct Recorder<W: Write + Seek = BufWriter<File>> {
    writer: mcap::Writer<W>,
    config: RecordConfig,
    channels: BTreeMap<String, u16>,
    sequence: u32,
    messages: u64,
    cycles: u64,
    now: u64,
    buf: Vec<u8>,
    mono: Vec<u8>,
    error: Option<RecordError>,
}

impl<W: Write + Seek> std::fmt::Debug for Recorder<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("config", &self.config)
            .field("cycles", &self.cycles)
            .field("messages", &self.messages)
            .field("channels", &self.channels.len())
            .finish_non_exhaustive()
    }
}

impl Recorder<BufWriter<File>> {
    /// Creates (or truncates) the MCAP file at `path`, with
    /// [`RecordConfig::default`].
    pub fn create(path: impl AsRef<Path>) -> Result<Self, RecordError> {
        Self::create_with(path, RecordConfig::default())
    }

    /// Creates (or truncates) the MCAP file at `path`.
    pub fn create_with(path: impl AsRef<Path>, config: RecordConfig) -> Result<Self, RecordError> {
        let path = path.as_ref();
        let file = File::create(path).map_err(|source| RecordError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::new(BufWriter::with_capacity(1 << 20, file), config)
    }
}

impl<W: Write + Seek> Recorder<W> {
    /// A recorder writing to `writer` (a file, or a `Cursor<Vec<u8>>`).
    pub fn new(writer: W, config: RecordConfig) -> Result<Self, RecordError> {
        if !(config.cycle_period.is_finite() && config.cycle_period > 0.0) {
            return Err(RecordError::InvalidConfig {
                name: "cycle_period",
                value: config.cycle_period,
                expected: "finite and > 0",
            });
        }
        if config.chunk_size < 1024 {
            return Err(RecordError::InvalidConfig {
                name: "chunk_size",
                value: config.chunk_size as f64,
                expected: ">= 1024",
            });
        }
        let compression = if config.compress {
            Some(mcap::Compression::Lz4)
        } else {
            None
        };
        let writer = mcap::WriteOptions::new()
            .compression(compression)
            .chunk_size(Some(config.chunk_size))
            .profile("")
            .library(concat!("eyeinhand ", env!("CARGO_PKG_VERSION")))
            .create(writer)?;
        Ok(Self {
            writer,
            config,
            channels: BTreeMap::new(),
            sequence: 0,
            messages: 0,
            cycles: 0,
            now: 0,
            buf: Vec::new(),
            mono: Vec::new(),
            error: None,
        })
    }

    /// The log time of the latest cycle, nanoseconds from the recording's
    /// start.
    pub fn time_ns(&self) -> u64 {
        self.now
    }

    /// Cycles recorded so far.
    pub fn cycles(&self) -> u64 {
        self.cycles
    }

    /// The configuration.
    pub fn config(&self) -> &RecordConfig {
        &self.config
    }

    /// The first error met so far (it stops the recording; [`finish`]
    /// returns it).
    ///
    /// [`finish`]: Recorder::finish
    pub fn error(&self) -> Option<&RecordError> {
        self.error.as_ref()
    }

    fn channel(&mut self, topic: &str, kind: Kind) -> Result<u16, RecordError> {
        if let Some(&id) = self.channels.get(topic) {
            return Ok(id);
        }
        let (name, encoding, data) = kind.schema();
        let schema = self.writer.add_schema(name, encoding, data)?;
        let id =
            self.writer
                .add_channel(schema, topic, kind.message_encoding(), &BTreeMap::new())?;
        self.channels.insert(topic.to_owned(), id);
        Ok(id)
    }

    /// Writes `self.buf` as one message on `topic`, at the current time.
    fn emit(&mut self, topic: &str, kind: Kind) -> Result<(), RecordError> {
        let channel_id = self.channel(topic, kind)?;
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence: self.sequence,
            log_time: self.now,
            publish_time: self.now,
        };
        self.writer.write_to_known_channel(&header, &self.buf)?;
        self.sequence = self.sequence.wrapping_add(1);
        self.messages += 1;
        Ok(())
    }

    /// Runs `f` unless an error is pending; keeps the error it returns.
    fn guarded(&mut self, f: impl FnOnce(&mut Self) -> Result<(), RecordError>) {
        if self.error.is_none()
            && let Err(e) = f(self)
        {
            self.error = Some(e);
        }
    }

    fn fail_if_pending(&mut self) -> Result<(), RecordError> {
        match self.error.take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// Writes `value` as JSON on `topic` with the JSON Schema `definition`
    /// named `schema`.
    fn json(&mut self, topic: &str, kind: Kind, value: &impl Serialize) -> Result<(), RecordError> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, value).map_err(|e| RecordError::Encode {
            topic: topic.to_owned(),
            reason: e.to_string(),
        })?;
        self.emit(topic, kind)
    }

    /// Writes an RGB image as a `foxglove.RawImage` (`rgb8`) on `topic`,
    /// in frame `frame_id`, at the current time.
    pub fn image(
        &mut self,
        topic: &str,
        frame_id: &str,
        image: &RgbImage,
    ) -> Result<(), RecordError> {
        self.fail_if_pending()?;
        self.buf.clear();
        proto::raw_image(
            &mut self.buf,
            self.now,
            frame_id,
            image.width(),
            image.height(),
            "rgb8",
            image.as_raw(),
        );
        self.emit(topic, Kind::RawImage)
    }

    /// Writes a mask as a `foxglove.RawImage` (`mono8`, 0 or 255) on
    /// `topic`, in frame `frame_id`, at the current time.
    pub fn mask(
        &mut self,
        topic: &str,
        frame_id: &str,
        mask: &crate::vision::Mask,
    ) -> Result<(), RecordError> {
        self.fail_if_pending()?;
        let mut mono = std::mem::take(&mut self.mono);
        mono.clear();
        mono.extend(
            mask.as_slice()
                .iter()
                .map(|&v| if v != 0 { 255 } else { 0 }),
        );
        self.buf.clear();
        proto::raw_image(
            &mut self.buf,
            self.now,
            frame_id,
            mask.width(),
            mask.height(),
            "mono8",
            &mono,
        );
        self.mono = mono;
        self.emit(topic, Kind::RawImage)
    }

    /// Writes an RGB image as a PNG `foxglove.CompressedImage` on `topic`,
    /// in frame `frame_id`, at the current time (smaller than a raw image,
    /// slower to write: for images recorded now and then, like the
    /// overview).
    pub fn png(
        &mut self,
        topic: &str,
        frame_id: &str,
        image: &RgbImage,
    ) -> Result<(), RecordError> {
        self.fail_if_pending()?;
        let mut png = Vec::new();
        image::DynamicImage::ImageRgb8(image.clone())
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .map_err(|e| RecordError::Encode {
                topic: topic.to_owned(),
                reason: e.to_string(),
            })?;
        self.buf.clear();
        proto::compressed_image(&mut self.buf, self.now, frame_id, "png", &png);
        self.emit(topic, Kind::CompressedImage)
    }

    /// Writes a `foxglove.FrameTransforms` on `topic` at the current time:
    /// for each `(parent, child, pose)`, the pose of frame `child` in frame
    /// `parent`.
    pub fn transforms(
        &mut self,
        topic: &str,
        transforms: &[(&str, &str, Isometry3<f64>)],
    ) -> Result<(), RecordError> {
        self.fail_if_pending()?;
        let list: Vec<proto::Transform<'_>> = transforms
            .iter()
            .map(|&(parent, child, pose)| proto::Transform {
                parent,
                child,
                pose,
            })
            .collect();
        self.buf.clear();
        proto::frame_transforms(&mut self.buf, self.now, &list);
        self.emit(topic, Kind::FrameTransforms)
    }

    /// Writes `text` as a `std_msgs/String` (JSON `{"data": text}`) on
    /// `topic` at the current time: what Foxglove's URDF layer reads from
    /// a topic.
    pub fn text(&mut self, topic: &str, text: &str) -> Result<(), RecordError> {
        self.fail_if_pending()?;
        self.json(topic, STRING_KIND, &StringMsg { data: text })
    }

    /// Attaches a file (for example the URDF) to the recording.
    pub fn attach(&mut self, name: &str, media_type: &str, data: &[u8]) -> Result<(), RecordError> {
        self.fail_if_pending()?;
        self.writer.attach(&mcap::Attachment {
            log_time: self.now,
            create_time: self.now,
            name: name.to_owned(),
            media_type: media_type.to_owned(),
            data: std::borrow::Cow::Borrowed(data),
        })?;
        Ok(())
    }

    /// Finishes the file (summary, indexes) and returns what it holds, or
    /// the first error met while recording.
    pub fn finish(self) -> Result<RecordSummary, RecordError> {
        self.finish_into().map(|(summary, _)| summary)
    }

    /// Like [`finish`](Recorder::finish), and gives back the writer (for
    /// a `Cursor<Vec<u8>>`: the file's bytes).
    pub fn finish_into(mut self) -> Result<(RecordSummary, W), RecordError> {
        self.fail_if_pending()?;
        self.writer.finish()?;
        let summary = RecordSummary {
            cycles: self.cycles,
            messages: self.messages,
            channels: self.channels.len(),
        };
        Ok((summary, self.writer.into_inner()))
    }

    fn record_cycle(&mut self, cycle: &Cycle<'_>) -> Result<(), RecordError> {
        let n = self.cycles;
        self.now = (n as f64 * self.config.cycle_period * 1e9).round() as u64;
        self.cycles += 1;
        if self.config.images {
            self.image(HAND_IMAGE, HAND_CAMERA_FRAME, cycle.image)?;
        }
        if self.config.silhouettes {
            self.mask(SILHOUETTE, HAND_CAMERA_FRAME, cycle.silhouette)?;
        }
        self.json(STATE, STATE_KIND, &StateMsg::new(n, cycle.state))?;
        if let Some(m) = cycle.motion {
            self.json(MOTION, MOTION_KIND, &motion_msg(n, m))?;
        }
        Ok(())
    }
}

fn motion_msg(cycle: u64, m: &ToolMotion) -> MotionMsg {
    MotionMsg {
        cycle,
        translation: xyz(&m.translation),
        rotation: xyz(&m.rotation),
    }
}

impl<W: Write + Seek> Observer for Recorder<W> {
    /// Advances the log time by one cycle period and writes the image, the
    /// silhouette, the state and the motion (where one was commanded).
    fn cycle(&mut self, cycle: &Cycle<'_>) {
        self.guarded(|r| r.record_cycle(cycle));
    }

    fn learner(&mut self, event: &LearnerEvent) {
        let msg = LearnerMsg {
            episode: event.episode,
            mode: event.mode,
            action: event.action,
            step: event.step,
            temperature: event.temperature,
        };
        self.guarded(|r| r.json(LEARNER, LEARNER_KIND, &msg));
    }

    fn stage(&mut self, name: &str, report: &ServoReport) {
        let msg = StageMsg {
            name,
            outcome: report.outcome.to_string(),
            converged: report.converged(),
            images: report.images,
            motions: report.motions,
            largest_translation: report.largest_translation,
            largest_rotation: report.largest_rotation,
            last_state: StateMsg::new(self.cycles.saturating_sub(1), report.last_state.as_ref()),
        };
        self.guarded(|r| r.json(STAGE, STAGE_KIND, &msg));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vision::Mask;
    use std::io::Cursor;

    fn run(config: RecordConfig) -> Vec<u8> {
        let mut r = Recorder::new(Cursor::new(Vec::new()), config).unwrap();
        let image = RgbImage::from_fn(8, 6, |x, y| image::Rgb([x as u8, y as u8, 7]));
        let mask = Mask::from_fn(8, 6, |x, _| x > 3).unwrap();
        for index in 0..4 {
            r.cycle(&Cycle {
                index,
                image: &image,
                silhouette: &mask,
                state: None,
                motion: None,
            });
        }
        r.finish_into().unwrap().1.into_inner()
    }

    #[test]
    fn the_same_input_gives_the_same_bytes() {
        assert_eq!(run(RecordConfig::default()), run(RecordConfig::default()));
    }

    #[test]
    fn a_bad_config_is_refused() {
        let bad = RecordConfig {
            cycle_period: 0.0,
            ..RecordConfig::default()
        };
        assert!(matches!(
            Recorder::new(Cursor::new(Vec::new()), bad),
            Err(RecordError::InvalidConfig { .. })
        ));
    }

    #[test]
    fn the_json_schemas_parse() {
        for kind in [
            STATE_KIND,
            MOTION_KIND,
            LEARNER_KIND,
            STAGE_KIND,
            STRING_KIND,
        ] {
            let (name, _, data) = kind.schema();
            let v: serde_json::Value = serde_json::from_slice(data).unwrap();
            assert_eq!(v["type"], "object", "{name}");
        }
    }
}
