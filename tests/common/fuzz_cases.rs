//! How many cases a fuzz harness runs and which: shared by the core
//! harness (`tests/algorithms/fuzz_public_api.rs`) and the simulated
//! cell's (`tests/sim/fuzz.rs`), each including this file with
//! `#[path = "../common/fuzz_cases.rs"]`.

use proptest::test_runner::{Config, RngSeed};

/// `n` cases, times `EYEINHAND_FUZZ_SCALE` where that is set, drawn from
/// the seed `EYEINHAND_FUZZ_SEED` (default 0), so that a run is repeatable
/// and CI draws the same cases every time; another seed explores others.
pub fn cases(n: u32) -> Config {
    let var = |name| std::env::var(name).ok();
    let scale = var("EYEINHAND_FUZZ_SCALE")
        .and_then(|s| s.parse::<u32>().ok())
        .unwrap_or(1);
    let seed = var("EYEINHAND_FUZZ_SEED").and_then(|s| s.parse().ok());
    Config {
        rng_seed: RngSeed::Fixed(seed.unwrap_or(0)),
        ..Config::with_cases(n.saturating_mul(scale.max(1)))
    }
}
