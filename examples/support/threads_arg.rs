//! `--threads N`, shared by the examples that spread seeded trials over
//! worker threads with `sim::run_batch` (each includes this file with
//! `#[path = "support/threads_arg.rs"]`).

use anyhow::{Context, Result};

/// The worker threads of `--threads N`, taken out of `args`; without the
/// flag, the cores.
pub fn threads(args: &mut Vec<String>) -> Result<usize> {
    let Some(i) = args.iter().position(|a| a == "--threads") else {
        return Ok(std::thread::available_parallelism().map_or(1, |n| n.get()));
    };
    let n = args
        .get(i + 1)
        .context("--threads needs a count")?
        .parse()
        .context("--threads N")?;
    args.drain(i..i + 2);
    Ok(n)
}
