//! Foxglove's well-known protobuf messages, encoded by hand.
//!
//! The schemas are Foxglove's own: the serialized `FileDescriptorSet`s of
//! `foxglove.RawImage`, `foxglove.CompressedImage` and
//! `foxglove.FrameTransforms`, copied unchanged from the `foxglove` crate
//! 0.30.3 (see `assets/foxglove/README.md`). Only the wire encoding of the
//! few messages the recorder writes lives here: a few dozen lines instead
//! of the SDK's prost tree. Field numbers follow the `.proto` files:
//!
//! | message | fields |
//! |---|---|
//! | `google.protobuf.Timestamp` | 1 seconds (int64), 2 nanos (int32) |
//! | `foxglove.RawImage` | 1 timestamp, 7 frame_id, 2 width (fixed32), 3 height (fixed32), 4 encoding, 5 step (fixed32), 6 data |
//! | `foxglove.CompressedImage` | 1 timestamp, 4 frame_id, 2 data, 3 format |
//! | `foxglove.FrameTransform` | 1 timestamp, 2 parent_frame_id, 3 child_frame_id, 4 translation (Vector3), 5 rotation (Quaternion) |
//! | `foxglove.FrameTransforms` | 1 transforms (repeated FrameTransform) |
//! | `foxglove.Vector3` | 1 x, 2 y, 3 z (double) |
//! | `foxglove.Quaternion` | 1 x, 2 y, 3 z, 4 w (double) |

use nalgebra::Isometry3;

/// Descriptor set of `foxglove.RawImage`.
pub(crate) const RAW_IMAGE: &[u8] = include_bytes!("../../assets/foxglove/RawImage.bin");
/// Descriptor set of `foxglove.CompressedImage`.
pub(crate) const COMPRESSED_IMAGE: &[u8] =
    include_bytes!("../../assets/foxglove/CompressedImage.bin");
/// Descriptor set of `foxglove.FrameTransforms`.
pub(crate) const FRAME_TRANSFORMS: &[u8] =
    include_bytes!("../../assets/foxglove/FrameTransforms.bin");

const VARINT: u32 = 0;
const FIXED64: u32 = 1;
const LEN: u32 = 2;
const FIXED32: u32 = 5;

fn varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

fn key(out: &mut Vec<u8>, field: u32, wire: u32) {
    varint(out, u64::from(field << 3 | wire));
}

fn fixed32(out: &mut Vec<u8>, field: u32, v: u32) {
    key(out, field, FIXED32);
    out.extend_from_slice(&v.to_le_bytes());
}

fn double(out: &mut Vec<u8>, field: u32, v: f64) {
    key(out, field, FIXED64);
    out.extend_from_slice(&v.to_le_bytes());
}

fn bytes(out: &mut Vec<u8>, field: u32, v: &[u8]) {
    key(out, field, LEN);
    varint(out, v.len() as u64);
    out.extend_from_slice(v);
}

/// A nested message: written into `out` after a length prefix. The length
/// is not known before, so the body goes to a scratch buffer first (the
/// nested messages here are small).
fn nested(out: &mut Vec<u8>, field: u32, body: impl FnOnce(&mut Vec<u8>)) {
    let mut inner = Vec::with_capacity(64);
    body(&mut inner);
    bytes(out, field, &inner);
}

fn timestamp(out: &mut Vec<u8>, field: u32, nanos: u64) {
    nested(out, field, |m| {
        let (s, n) = (nanos / 1_000_000_000, nanos % 1_000_000_000);
        if s != 0 {
            key(m, 1, VARINT);
            varint(m, s);
        }
        if n != 0 {
            key(m, 2, VARINT);
            varint(m, n);
        }
    });
}

/// Appends a `foxglove.RawImage` to `out`.
pub(crate) fn raw_image(
    out: &mut Vec<u8>,
    nanos: u64,
    frame_id: &str,
    width: u32,
    height: u32,
    encoding: &str,
    data: &[u8],
) {
    let channels = if encoding == "mono8" { 1 } else { 3 };
    out.reserve(data.len() + 64 + frame_id.len());
    timestamp(out, 1, nanos);
    fixed32(out, 2, width);
    fixed32(out, 3, height);
    bytes(out, 4, encoding.as_bytes());
    fixed32(out, 5, width * channels);
    bytes(out, 6, data);
    bytes(out, 7, frame_id.as_bytes());
}

/// Appends a `foxglove.CompressedImage` to `out`.
pub(crate) fn compressed_image(
    out: &mut Vec<u8>,
    nanos: u64,
    frame_id: &str,
    format: &str,
    data: &[u8],
) {
    timestamp(out, 1, nanos);
    bytes(out, 2, data);
    bytes(out, 3, format.as_bytes());
    bytes(out, 4, frame_id.as_bytes());
}

/// One transform of a `foxglove.FrameTransforms`: the pose of `child` in
/// `parent`.
pub(crate) struct Transform<'a> {
    pub parent: &'a str,
    pub child: &'a str,
    pub pose: Isometry3<f64>,
}

/// Appends a `foxglove.FrameTransforms` to `out`.
pub(crate) fn frame_transforms(out: &mut Vec<u8>, nanos: u64, transforms: &[Transform<'_>]) {
    for t in transforms {
        nested(out, 1, |m| {
            timestamp(m, 1, nanos);
            bytes(m, 2, t.parent.as_bytes());
            bytes(m, 3, t.child.as_bytes());
            let v = t.pose.translation.vector;
            nested(m, 4, |m| {
                double(m, 1, v.x);
                double(m, 2, v.y);
                double(m, 3, v.z);
            });
            let q = t.pose.rotation.quaternion().coords;
            nested(m, 5, |m| {
                double(m, 1, q.x);
                double(m, 2, q.y);
                double(m, 3, q.z);
                double(m, 4, q.w);
            });
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn varints_encode_as_protobuf_does() {
        let enc = |v| {
            let mut o = Vec::new();
            varint(&mut o, v);
            o
        };
        assert_eq!(enc(0), [0]);
        assert_eq!(enc(1), [1]);
        assert_eq!(enc(300), [0xac, 0x02]);
        assert_eq!(enc(u64::MAX).len(), 10);
    }

    #[test]
    fn a_timestamp_splits_seconds_and_nanos() {
        let mut o = Vec::new();
        timestamp(&mut o, 1, 1_500_000_000);
        // field 1 LEN, 2 + 5 bytes: (1 VARINT 1) (2 VARINT 500000000)
        assert_eq!(o[0], 0x0a);
        assert_eq!(o[2..4], [0x08, 0x01]);
        assert_eq!(o[4], 0x10);
    }

    #[test]
    fn the_descriptors_name_their_messages() {
        let has = |set: &[u8], s: &str| set.windows(s.len()).any(|w| w == s.as_bytes());
        assert!(has(RAW_IMAGE, "RawImage"));
        assert!(has(COMPRESSED_IMAGE, "CompressedImage"));
        assert!(has(FRAME_TRANSFORMS, "FrameTransforms"));
        assert!(has(RAW_IMAGE, "google/protobuf/timestamp.proto"));
    }
}
