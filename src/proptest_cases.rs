//! How many cases the crate's unit property tests run: their own count,
//! or `PROPTEST_CASES` where that is set, so that a longer run (the
//! project runs every property test it touches with 5000 cases before a
//! commit) needs no edit. Proptest itself reads the variable only into
//! its default configuration, which a test that names its count replaces.

use proptest::test_runner::Config;

/// `n` cases, or `PROPTEST_CASES`; no failure files.
pub(crate) fn cases(n: u32) -> Config {
    let n = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(n);
    Config {
        failure_persistence: None,
        ..Config::with_cases(n)
    }
}
