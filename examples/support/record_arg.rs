//! `--record PATH`, shared by the examples that record on request
//! (each includes this file with `#[path = "support/record_arg.rs"]`).

use anyhow::{Context, Result};
use eyeinhand::record::Recorder;

/// The recorder of `--record PATH`, taken out of `args`; `None` without
/// the flag.
pub fn recorder(args: &mut Vec<String>) -> Result<Option<Recorder>> {
    let Some(i) = args.iter().position(|a| a == "--record") else {
        return Ok(None);
    };
    let path = args.get(i + 1).context("--record needs a PATH")?.clone();
    args.drain(i..i + 2);
    Ok(Some(Recorder::create(path)?))
}

/// Finishes the recording, if there is one, and says what it holds.
pub fn finish(recorder: Option<Recorder>) -> Result<()> {
    if let Some(r) = recorder {
        let summary = r.finish()?;
        println!(
            "recorded {} cycles, {} messages: open the file in Foxglove",
            summary.cycles, summary.messages
        );
    }
    Ok(())
}
