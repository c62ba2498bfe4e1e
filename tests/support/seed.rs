//! The seed of a test's random choices: `FRACSEAL_TEST_SEED` where it is set (to replay a
//! failure), a fresh one (or the test's own fixed one) otherwise. The seed is printed on
//! stderr either way (`cargo test -- --nocapture` shows it) and a failure names it
//! ([`replay`]).

use std::hash::{BuildHasher, Hasher};

/// The environment variable that sets the seed.
pub const SEED_VAR: &str = "FRACSEAL_TEST_SEED";

/// `FRACSEAL_TEST_SEED`, or a fresh seed; printed with `what` (the test or its part).
pub fn test_seed(what: &str) -> u64 {
    let seed = from_env().unwrap_or_else(fresh);
    eprintln!("{what}: {}", replay(seed));
    seed
}

/// `FRACSEAL_TEST_SEED`, or `fixed` (a test whose fixture has its own seed); printed with
/// `what`.
pub fn test_seed_or(fixed: u64, what: &str) -> u64 {
    let seed = from_env().unwrap_or(fixed);
    eprintln!("{what}: {}", replay(seed));
    seed
}

/// How a message names the seed: `seed N (FRACSEAL_TEST_SEED=N replays it)`.
pub fn replay(seed: u64) -> String {
    format!("seed {seed} ({SEED_VAR}={seed} replays it)")
}

fn from_env() -> Option<u64> {
    let v = std::env::var(SEED_VAR).ok()?;
    Some(
        v.trim()
            .parse()
            .unwrap_or_else(|_| panic!("{SEED_VAR}={v:?} is not a seed (a whole number)")),
    )
}

/// A seed from the standard library's per-process random keys.
fn fresh() -> u64 {
    std::collections::hash_map::RandomState::new()
        .build_hasher()
        .finish()
}

/// Names the seed once more where the test fails after it (a panic while this is alive), for
/// failures whose message cannot carry it (a helper's assertion).
pub struct NamedOnFailure(pub u64);

impl Drop for NamedOnFailure {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("the test failed with {}", replay(self.0));
        }
    }
}
