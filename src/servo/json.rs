//! Saved servos are JSON; what a malformed, truncated or foreign file, or
//! one whose invariants fail on load, gives is [`ServoError::Corrupt`], with
//! i/o failures named as such.

use super::ServoError;
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::io::{Read, Write};

/// Writes `value` as JSON.
pub(crate) fn save<T: Serialize>(value: &T, writer: impl Write) -> Result<(), ServoError> {
    serde_json::to_writer(writer, value).map_err(|e| ServoError::Corrupt(e.to_string()))
}

/// Reads a value written by [`save`]; its `Deserialize` checks the
/// invariants.
pub(crate) fn load<T: DeserializeOwned>(reader: impl Read) -> Result<T, ServoError> {
    serde_json::from_reader(reader).map_err(|e| match e.classify() {
        serde_json::error::Category::Io => ServoError::Corrupt(format!("i/o: {e}")),
        _ => ServoError::Corrupt(e.to_string()),
    })
}
