//! One versioned envelope for every saved model.
//!
//! A saved model is one JSON object,
//!
//! ```json
//! {"format": "eyeinhand", "kind": "supervised-servo", "version": 1, "model": { … }}
//! ```
//!
//! where `kind` names the type ([`Persist::KIND`]), `version` the layout
//! of `model` ([`Persist::VERSION`]), and `model` is the type's own serde
//! form, whose `Deserialize` checks what its constructor checks. [`Persist::load`]
//! reads the envelope first, so a file of another kind, of a newer
//! version than this crate reads, or not of this crate at all is refused
//! with its own [`PersistError`] before the payload is looked at; a file
//! of an older version goes through the type's [`Persist::migrate`]
//! (version 0 is a file written before the envelope: the bare payload,
//! which some kinds tagged with a `format` string of their own).
//!
//! Models nest as plain payloads (a [`crate::pick::Picker`] holds its
//! servos' payloads, not their envelopes): the envelope is the file's.
//!
//! The envelope lives here, at the crate's root, rather than in `servo`,
//! because the models of `recognise` and `pick`, which are not servos,
//! use it too, and they must not depend on each other through it.
//!
//! ```
//! use eyeinhand::persist::{Persist, PersistError};
//! use serde::{Deserialize, Serialize};
//!
//! #[derive(Debug, PartialEq, Serialize, Deserialize)]
//! struct Gain { k: f64 }
//! impl Persist for Gain {
//!     const KIND: &'static str = "gain";
//!     const VERSION: u32 = 1;
//! }
//!
//! let mut file = Vec::new();
//! Gain { k: 0.5 }.save(&mut file)?;
//! assert_eq!(Gain::load(file.as_slice())?, Gain { k: 0.5 });
//!
//! // A newer version than this code reads is refused, typed.
//! let newer = String::from_utf8(file).unwrap().replace("\"version\":1", "\"version\":9");
//! assert!(matches!(
//!     Gain::load(newer.as_bytes()),
//!     Err(PersistError::FutureVersion { found: 9, supported: 1, .. })
//! ));
//! # Ok::<(), PersistError>(())
//! ```

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::value::RawValue;
use std::io::{Read, Write};
use thiserror::Error;

/// The `format` every envelope carries.
pub const FORMAT: &str = "eyeinhand";

/// The largest file [`Persist::load`] reads, bytes (256 MiB): a longer one is
/// refused before it is parsed.
pub const MAX_FILE_BYTES: u64 = 1 << 28;

/// Why a saved model could not be read or written.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum PersistError {
    /// Reading or writing the file failed.
    #[error("i/o: {0}")]
    Io(#[from] std::io::Error),
    /// The file is longer than [`MAX_FILE_BYTES`].
    #[error("file longer than {limit} bytes")]
    TooLarge {
        /// The limit.
        limit: u64,
    },
    /// The file is not JSON, or ends early.
    #[error("not a saved model: {0}")]
    Malformed(String),
    /// The file is JSON but not a model of this crate (no envelope, or
    /// another `format`).
    #[error("not an eyeinhand model (format {found:?})")]
    Foreign {
        /// The `format` found, if any.
        found: Option<String>,
    },
    /// A model of another kind.
    #[error("a saved {found:?}, expected a {expected:?}")]
    WrongKind {
        /// The kind asked for.
        expected: &'static str,
        /// The kind the file holds.
        found: String,
    },
    /// A version newer than this crate reads: written by a later release.
    #[error("{kind} version {found} is newer than this crate reads (up to {supported})")]
    FutureVersion {
        /// The kind.
        kind: &'static str,
        /// The version the file holds.
        found: u64,
        /// The newest version this crate reads.
        supported: u32,
    },
    /// An older version that this crate no longer reads.
    #[error("{kind} version {found} cannot be migrated")]
    OldVersion {
        /// The kind.
        kind: &'static str,
        /// The version the file holds.
        found: u64,
    },
    /// The payload is malformed or fails the model's checks.
    #[error("invalid saved {kind}: {reason}")]
    Invalid {
        /// The kind.
        kind: &'static str,
        /// What was wrong.
        reason: String,
    },
}

/// A model that saves in the envelope (see the [module docs](self)).
pub trait Persist: Serialize + DeserializeOwned {
    /// The envelope's `kind`: the type's name, lower case, in hyphens.
    const KIND: &'static str;
    /// The payload layout this crate writes and reads, from 1.
    const VERSION: u32;

    /// Writes the model in its envelope, as JSON.
    fn save(&self, writer: impl Write) -> Result<(), PersistError> {
        write_envelope(self, writer)
    }

    /// Reads a model written by [`save`](Self::save), or by an earlier
    /// version of it through [`migrate`](Self::migrate); every failure is
    /// typed ([`PersistError`]). Reads at most [`MAX_FILE_BYTES`].
    fn load(reader: impl Read) -> Result<Self, PersistError> {
        read_envelope(reader, MAX_FILE_BYTES)
    }

    /// Reads a payload of an older `version` (`0`: a whole file written
    /// before the envelope). The default reads none.
    fn migrate(version: u64, payload: &str) -> Result<Self, PersistError> {
        let _ = payload;
        Err(PersistError::OldVersion {
            kind: Self::KIND,
            found: version,
        })
    }

    /// The payload's `Deserialize`, its failures [`PersistError::Invalid`];
    /// for [`migrate`](Self::migrate)s whose old payload reads as the new.
    fn from_payload(payload: &str) -> Result<Self, PersistError> {
        serde_json::from_str(payload).map_err(|e| invalid::<Self>(e.to_string()))
    }
}

/// [`PersistError::Invalid`] of `T`.
pub fn invalid<T: Persist>(reason: impl Into<String>) -> PersistError {
    PersistError::Invalid {
        kind: T::KIND,
        reason: reason.into(),
    }
}

/// The [`Persist::migrate`] of a kind whose payload is unchanged since
/// before the envelope: version 0, the bare payload, reads as the current
/// one; there is no other older version.
pub fn bare_before_envelope<T: Persist>(version: u64, payload: &str) -> Result<T, PersistError> {
    match version {
        0 => T::from_payload(payload),
        found => Err(PersistError::OldVersion {
            kind: T::KIND,
            found,
        }),
    }
}

/// [`bare_before_envelope`] of a kind that tagged its payload with
/// `"format": tag` before the envelope: the tag checked and dropped, the
/// rest read as the payload.
pub fn tagged_before_envelope<T: Persist>(
    version: u64,
    document: &str,
    tag: &str,
) -> Result<T, PersistError> {
    if version != 0 {
        return bare_before_envelope(version, document);
    }
    let mut value: serde_json::Value =
        serde_json::from_str(document).map_err(|e| invalid::<T>(e.to_string()))?;
    match value.as_object_mut().and_then(|o| o.remove("format")) {
        Some(serde_json::Value::String(found)) if found == tag => {}
        found => {
            return Err(PersistError::Foreign {
                found: found.and_then(|f| f.as_str().map(str::to_owned)),
            });
        }
    }
    serde_json::from_value(value).map_err(|e| invalid::<T>(e.to_string()))
}

#[derive(Serialize)]
struct Envelope<'a, T> {
    format: &'static str,
    kind: &'static str,
    version: u32,
    model: &'a T,
}

/// What [`load`] looks at before the payload.
#[derive(Deserialize)]
struct Probe<'a> {
    #[serde(default)]
    format: Option<String>,
    #[serde(default)]
    kind: Option<String>,
    #[serde(default)]
    version: Option<u64>,
    #[serde(default, borrow)]
    model: Option<&'a RawValue>,
}

/// [`Persist::save`].
fn write_envelope<T: Persist>(model: &T, writer: impl Write) -> Result<(), PersistError> {
    let envelope = Envelope {
        format: FORMAT,
        kind: T::KIND,
        version: T::VERSION,
        model,
    };
    serde_json::to_writer(writer, &envelope).map_err(|e| match e.classify() {
        serde_json::error::Category::Io => PersistError::Io(e.into()),
        _ => invalid::<T>(e.to_string()),
    })
}

/// [`Persist::load`] of a file of at most `limit` bytes.
fn read_envelope<T: Persist>(reader: impl Read, limit: u64) -> Result<T, PersistError> {
    let mut text = String::new();
    reader
        .take(limit + 1)
        .read_to_string(&mut text)
        .map_err(|e| match e.kind() {
            std::io::ErrorKind::InvalidData => PersistError::Malformed("not UTF-8".into()),
            _ => PersistError::Io(e),
        })?;
    if text.len() as u64 > limit {
        return Err(PersistError::TooLarge { limit });
    }
    let probe: Probe = serde_json::from_str(&text).map_err(|e| {
        if e.is_syntax() || e.is_eof() {
            PersistError::Malformed(e.to_string())
        } else {
            PersistError::Foreign { found: None }
        }
    })?;
    if probe.kind.is_none() && probe.version.is_none() && probe.model.is_none() {
        return T::migrate(0, &text).map_err(|e| match e {
            PersistError::OldVersion { .. } => PersistError::Foreign {
                found: probe.format,
            },
            e => e,
        });
    }
    if probe.format.as_deref() != Some(FORMAT) {
        return Err(PersistError::Foreign {
            found: probe.format,
        });
    }
    let kind = probe.kind.unwrap_or_default();
    if kind != T::KIND {
        return Err(PersistError::WrongKind {
            expected: T::KIND,
            found: kind,
        });
    }
    let (Some(version), Some(model)) = (probe.version, probe.model) else {
        return Err(invalid::<T>("the envelope lacks its version or model"));
    };
    match version {
        v if v > u64::from(T::VERSION) => Err(PersistError::FutureVersion {
            kind: T::KIND,
            found: v,
            supported: T::VERSION,
        }),
        v if v == u64::from(T::VERSION) => T::from_payload(model.get()),
        0 => Err(PersistError::OldVersion {
            kind: T::KIND,
            found: 0,
        }),
        v => T::migrate(v, model.get()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    #[serde(try_from = "f64", into = "f64")]
    struct Positive(f64);
    impl TryFrom<f64> for Positive {
        type Error = String;
        fn try_from(v: f64) -> Result<Self, String> {
            (v > 0.0)
                .then_some(Self(v))
                .ok_or(format!("{v} not positive"))
        }
    }
    impl From<Positive> for f64 {
        fn from(p: Positive) -> f64 {
            p.0
        }
    }
    impl Persist for Positive {
        const KIND: &'static str = "positive";
        const VERSION: u32 = 2;
        fn migrate(version: u64, payload: &str) -> Result<Self, PersistError> {
            match version {
                // Version 1 stored the value doubled; 0 as {"twice": v}.
                1 => Self::from_payload(payload).map(|p| Positive(p.0 / 2.0)),
                0 => {
                    #[derive(Deserialize)]
                    struct Old {
                        twice: f64,
                    }
                    let old: Old = serde_json::from_str(payload)
                        .map_err(|e| invalid::<Self>(e.to_string()))?;
                    Positive::try_from(old.twice / 2.0).map_err(invalid::<Self>)
                }
                found => Err(PersistError::OldVersion {
                    kind: Self::KIND,
                    found,
                }),
            }
        }
    }

    fn load_str(s: &str) -> Result<Positive, PersistError> {
        Positive::load(s.as_bytes())
    }

    #[test]
    fn a_saved_model_loads_back_bit_for_bit() {
        for v in [0.1, 1.0 / 3.0, f64::MIN_POSITIVE, 1e300] {
            let mut file = Vec::new();
            Positive(v).save(&mut file).unwrap();
            assert_eq!(Positive::load(file.as_slice()).unwrap(), Positive(v));
        }
    }

    #[test]
    fn older_versions_migrate_and_others_are_typed() {
        let at = |v: &str, m: &str| {
            format!(r#"{{"format":"eyeinhand","kind":"positive","version":{v},"model":{m}}}"#)
        };
        assert_eq!(load_str(&at("1", "3.0")).unwrap(), Positive(1.5));
        assert_eq!(load_str(r#"{"twice":4.0}"#).unwrap(), Positive(2.0));
        assert!(matches!(
            load_str(&at("3", "3.0")),
            Err(PersistError::FutureVersion {
                found: 3,
                supported: 2,
                ..
            })
        ));
        assert!(matches!(
            load_str(&at("0", "3.0")),
            Err(PersistError::OldVersion { found: 0, .. })
        ));
        assert!(matches!(
            load_str(&at("2", "-1.0")),
            Err(PersistError::Invalid { .. })
        ));
        let other = at("2", "1.0").replace("positive", "negative");
        assert!(matches!(
            load_str(&other),
            Err(PersistError::WrongKind { .. })
        ));
        let foreign = at("2", "1.0").replace("\"eyeinhand\"", "\"other\"");
        assert!(matches!(
            load_str(&foreign),
            Err(PersistError::Foreign { found: Some(_) })
        ));
        assert!(matches!(
            load_str("[1, 2]"),
            Err(PersistError::Foreign { .. })
        ));
        assert!(matches!(
            load_str(r#"{"twice":"#),
            Err(PersistError::Malformed(_))
        ));
        assert!(matches!(
            Positive::load(&[0xff, 0xfe][..]),
            Err(PersistError::Malformed(_))
        ));
        let lacking = r#"{"format":"eyeinhand","kind":"positive","model":1.0}"#;
        assert!(matches!(
            load_str(lacking),
            Err(PersistError::Invalid { .. })
        ));
    }

    #[test]
    fn a_tagged_file_of_before_the_envelope_reads_by_its_tag() {
        let old = r#"{"format":"positive.v0","twice":1.0}"#;
        #[derive(Debug, PartialEq, Serialize, Deserialize)]
        struct Twice {
            twice: f64,
        }
        impl Persist for Twice {
            const KIND: &'static str = "twice";
            const VERSION: u32 = 1;
        }
        assert_eq!(
            tagged_before_envelope::<Twice>(0, old, "positive.v0").unwrap(),
            Twice { twice: 1.0 }
        );
        assert!(matches!(
            tagged_before_envelope::<Twice>(0, old, "positive.v1"),
            Err(PersistError::Foreign { found: Some(f) }) if f == "positive.v0"
        ));
        assert!(matches!(
            tagged_before_envelope::<Twice>(0, r#"{"twice":1.0}"#, "positive.v0"),
            Err(PersistError::Foreign { found: None })
        ));
    }

    #[test]
    fn a_file_over_the_limit_is_refused_unparsed() {
        // An endless stream ends at the limit; one that fits is read.
        assert!(matches!(
            read_envelope::<Positive>(std::io::repeat(b' '), 1000),
            Err(PersistError::TooLarge { limit: 1000 })
        ));
        let file = r#"{"twice":2.0}"#;
        assert_eq!(
            read_envelope::<Positive>(file.as_bytes(), 13).unwrap(),
            Positive(1.0)
        );
        assert!(read_envelope::<Positive>(file.as_bytes(), 12).is_err());
    }
}
