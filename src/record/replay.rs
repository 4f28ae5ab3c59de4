//! A recording played back as the robot: [`Replay`], so that a servo is
//! fitted offline from a teaching sweep that [`Recorded`](super::Recorded)
//! wrote, giving the model that teaching online gave.

use super::{HAND_IMAGE, MOTION};
use crate::servo::{Arm, HandCamera, ToolMotion};
use image::RgbImage;
use nalgebra::Vector3;
use serde::Deserialize;
use std::collections::VecDeque;
use thiserror::Error;

/// Why a recording cannot be played back, or where a run left it.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ReplayError {
    /// The bytes are not an MCAP file (or one cut short).
    #[error("reading the recording: {0}")]
    Mcap(#[from] mcap::McapError),
    /// A message on `topic` does not decode as the recorder writes it.
    #[error("decoding a message on {topic}: {reason}")]
    Decode {
        /// The channel's topic.
        topic: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The run asked for what the recording does not hold next (an image
    /// where a motion was recorded, another motion, or anything after the
    /// end): it is not the run that was recorded, e.g. taught with another
    /// configuration or seed.
    #[error("the run left the recording at its event {event}: {reason}")]
    Diverged {
        /// How many images and motions had been played before.
        event: usize,
        /// What was asked and what was recorded.
        reason: String,
    },
}

/// One recorded grab or motion.
#[derive(Debug, Clone, PartialEq)]
enum Event {
    Image(RgbImage),
    Motion(ToolMotion),
}

/// The hand-camera images (`/hand_camera/image`) and commanded motions
/// (`/servo/motion`) of a recording, in the order they were written,
/// served as an [`Arm`] and [`HandCamera`]: each [`grab`](HandCamera::grab)
/// returns the next recorded image, each
/// [`move_tool`](Arm::move_tool) must ask for exactly the next recorded
/// motion. A teaching sweep recorded through
/// [`Recorded`](super::Recorded) and taught again from its `Replay` with
/// the same configuration makes the same grabs and motions, so it fits
/// the same model, bit for bit, without the arm; anything else is
/// [`ReplayError::Diverged`].
///
/// ```
/// use eyeinhand::record::{RecordConfig, Recorded, Recorder, Replay};
/// use eyeinhand::servo::{Arm, Dof, HandCamera, ToolMotion};
/// use eyeinhand::vision::Preprocessor;
/// use std::io::Cursor;
///
/// struct Still;
/// impl Arm for Still {
///     type Error = std::convert::Infallible;
///     fn move_tool(&mut self, _: &ToolMotion) -> Result<(), Self::Error> { Ok(()) }
/// }
/// impl HandCamera for Still {
///     type Error = std::convert::Infallible;
///     fn grab(&mut self) -> Result<eyeinhand::image::RgbImage, Self::Error> {
///         Ok(eyeinhand::image::RgbImage::from_fn(40, 30, |x, _| {
///             eyeinhand::image::Rgb([(x * 6) as u8, 90, 90])
///         }))
///     }
/// }
///
/// let mut recorder = Recorder::new(Cursor::new(Vec::new()), RecordConfig::default())?;
/// let mut robot = Still;
/// let mut recorded = Recorded::new(&mut robot, &mut recorder, Preprocessor::default());
/// let image = recorded.grab()?;
/// recorded.move_tool(&Dof::Tx.motion(1e-3))?;
/// drop(recorded);
/// let (_, file) = recorder.finish_into()?;
///
/// let mut replay = Replay::from_bytes(file.get_ref())?;
/// assert_eq!(replay.grab()?, image);
/// assert!(replay.move_tool(&Dof::Ty.motion(1e-3)).is_err());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct Replay {
    events: VecDeque<Event>,
    played: usize,
}

impl Replay {
    /// The images and motions of the MCAP file `bytes` (as the
    /// [`Recorder`](super::Recorder) writes it; other channels are
    /// passed over).
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, ReplayError> {
        let mut events = VecDeque::new();
        for message in mcap::MessageStream::new(bytes)? {
            let message = message?;
            match message.channel.topic.as_str() {
                HAND_IMAGE => events.push_back(Event::Image(raw_image(&message.data)?)),
                MOTION => events.push_back(Event::Motion(motion(&message.data)?)),
                _ => {}
            }
        }
        Ok(Self { events, played: 0 })
    }

    /// How many images and motions are left to play.
    pub fn remaining(&self) -> usize {
        self.events.len()
    }

    /// The next event, or [`ReplayError::Diverged`] past the end.
    fn take_next(&mut self, asked: &str) -> Result<Event, ReplayError> {
        let event = self
            .events
            .pop_front()
            .ok_or_else(|| ReplayError::Diverged {
                event: self.played,
                reason: format!("{asked} after the end"),
            })?;
        self.played += 1;
        Ok(event)
    }

    fn diverged(&self, reason: String) -> ReplayError {
        ReplayError::Diverged {
            event: self.played - 1,
            reason,
        }
    }
}

impl HandCamera for Replay {
    type Error = ReplayError;

    fn grab(&mut self) -> Result<RgbImage, ReplayError> {
        match self.take_next("an image")? {
            Event::Image(image) => Ok(image),
            Event::Motion(m) => Err(self.diverged(format!(
                "an image asked where the motion {m:?} was recorded"
            ))),
        }
    }
}

impl Arm for Replay {
    type Error = ReplayError;

    fn move_tool(&mut self, motion: &ToolMotion) -> Result<(), ReplayError> {
        match self.take_next("a motion")? {
            Event::Motion(m) if m == *motion => Ok(()),
            Event::Motion(m) => Err(self.diverged(format!(
                "the motion {motion:?} asked where {m:?} was recorded"
            ))),
            Event::Image(_) => Err(self.diverged(format!(
                "the motion {motion:?} asked where an image was recorded"
            ))),
        }
    }
}

#[derive(Deserialize)]
struct Xyz {
    x: f64,
    y: f64,
    z: f64,
}

#[derive(Deserialize)]
struct MotionMsg {
    translation: Xyz,
    rotation: Xyz,
}

/// A `/servo/motion` message (JSON; serde's floats read back bit for bit
/// what it wrote).
fn motion(data: &[u8]) -> Result<ToolMotion, ReplayError> {
    let m: MotionMsg = serde_json::from_slice(data).map_err(|e| ReplayError::Decode {
        topic: MOTION,
        reason: e.to_string(),
    })?;
    let v = |p: Xyz| Vector3::new(p.x, p.y, p.z);
    Ok(ToolMotion {
        translation: v(m.translation),
        rotation: v(m.rotation),
    })
}

/// A protobuf field's value, as far as `foxglove.RawImage` needs it.
enum Value<'a> {
    Varint,
    Fixed(u64),
    Bytes(&'a [u8]),
}

/// The fields of the protobuf message `b`, in order.
fn fields(mut b: &[u8]) -> Result<Vec<(u64, Value<'_>)>, String> {
    fn varint(b: &mut &[u8]) -> Result<u64, String> {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let (&byte, rest) = b.split_first().ok_or("a varint cut short")?;
            *b = rest;
            v |= u64::from(byte & 0x7f) << shift;
            if byte & 0x80 == 0 {
                return Ok(v);
            }
        }
        Err("a varint over 10 bytes".into())
    }
    fn take<'a>(b: &mut &'a [u8], n: u64) -> Result<&'a [u8], String> {
        let n = usize::try_from(n)
            .ok()
            .filter(|&n| n <= b.len())
            .ok_or("a field longer than its message")?;
        let (head, rest) = b.split_at(n);
        *b = rest;
        Ok(head)
    }
    let mut out = Vec::new();
    while !b.is_empty() {
        let key = varint(&mut b)?;
        let value = match key & 7 {
            0 => varint(&mut b).map(|_| Value::Varint)?,
            1 => Value::Fixed(u64::from_le_bytes(
                take(&mut b, 8)?
                    .try_into()
                    .map_err(|_| "a fixed64 cut short")?,
            )),
            2 => {
                let n = varint(&mut b)?;
                Value::Bytes(take(&mut b, n)?)
            }
            5 => Value::Fixed(u64::from(u32::from_le_bytes(
                take(&mut b, 4)?
                    .try_into()
                    .map_err(|_| "a fixed32 cut short")?,
            ))),
            w => return Err(format!("wire type {w}")),
        };
        out.push((key >> 3, value));
    }
    Ok(out)
}

/// A `foxglove.RawImage` of encoding `rgb8` (what the recorder writes on
/// the hand camera's channel).
fn raw_image(data: &[u8]) -> Result<RgbImage, ReplayError> {
    let bad = |reason: String| ReplayError::Decode {
        topic: HAND_IMAGE,
        reason,
    };
    let f = fields(data).map_err(bad)?;
    let last = |n: u64| f.iter().rev().find(|(k, _)| *k == n).map(|(_, v)| v);
    let fixed = |n: u64| match last(n) {
        Some(Value::Fixed(v)) => u32::try_from(*v).ok(),
        _ => None,
    };
    let (Some(width), Some(height), Some(step)) = (fixed(2), fixed(3), fixed(5)) else {
        return Err(bad("width, height or step missing".into()));
    };
    let Some(Value::Bytes(b"rgb8")) = last(4) else {
        return Err(bad("an encoding other than rgb8".into()));
    };
    let Some(Value::Bytes(pixels)) = last(6) else {
        return Err(bad("no pixel data".into()));
    };
    let expected = u64::from(width) * 3;
    if u64::from(step) != expected || u64::from(step) * u64::from(height) != pixels.len() as u64 {
        return Err(bad(format!(
            "{width} x {height} pixels, step {step}, {} bytes",
            pixels.len()
        )));
    }
    RgbImage::from_raw(width, height, pixels.to_vec())
        .ok_or_else(|| bad("pixel data of the wrong size".into()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::proto;

    #[test]
    fn an_image_decodes_whole_and_every_cut_of_it_is_refused() {
        let image = RgbImage::from_fn(5, 3, |x, y| image::Rgb([x as u8, y as u8, 7]));
        let mut data = Vec::new();
        proto::raw_image(&mut data, 42, "hand_camera", 5, 3, "rgb8", image.as_raw());
        assert_eq!(raw_image(&data).unwrap(), image);
        // The frame id (key, length, "hand_camera") is written last: a cut
        // before it loses a field the image needs, a cut within it a length.
        let image_end = data.len() - 2 - "hand_camera".len();
        for n in 0..data.len() {
            match raw_image(&data[..n]) {
                Ok(decoded) => assert!(n == image_end && decoded == image, "{n} bytes"),
                Err(e) => assert!(matches!(e, ReplayError::Decode { .. }), "{n} bytes"),
            }
        }
        let mut mono = Vec::new();
        proto::raw_image(&mut mono, 42, "hand_camera", 5, 3, "mono8", &[0; 15]);
        assert!(raw_image(&mono).is_err());
        // An empty image (0 x 0) is an image; one 1 pixel wide decodes too.
        let mut empty = Vec::new();
        proto::raw_image(&mut empty, 0, "", 0, 0, "rgb8", &[]);
        assert_eq!(raw_image(&empty).unwrap().dimensions(), (0, 0));
        let mut thin = Vec::new();
        proto::raw_image(&mut thin, 0, "", 1, 2, "rgb8", &[1, 2, 3, 4, 5, 6]);
        assert_eq!(raw_image(&thin).unwrap().dimensions(), (1, 2));
    }

    #[test]
    fn bad_fields_and_motions_are_refused_typed() {
        assert!(fields(&[0x08]).is_err(), "a varint value cut short");
        assert!(fields(&[0x0b]).is_err(), "wire type 3");
        assert!(fields(&[0x80; 11]).is_err(), "a varint over 10 bytes");
        assert!(
            fields(&[0x12, 0xff, 0x01]).is_err(),
            "a length past the end"
        );
        assert!(motion(b"{\"cycle\":0}").is_err());
        let m = motion(
            br#"{"cycle":3,"translation":{"x":0.001,"y":-0.0,"z":2e-3},"rotation":{"x":0.0,"y":0.0,"z":-0.1}}"#,
        )
        .unwrap();
        assert_eq!(m.translation, Vector3::new(0.001, -0.0, 0.002));
        assert_eq!(m.rotation.z, -0.1);
        assert!(matches!(
            Replay::from_bytes(b"not an MCAP file"),
            Err(ReplayError::Mcap(_))
        ));
    }
}
