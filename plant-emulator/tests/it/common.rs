//! What the plant's integration tests share: the shipped model files' text, the nominal plant,
//! and proptest's settings.

use plant_emulator::{parse_model, Plant};
use proptest::test_runner::{Config, FileFailurePersistence};

/// models/padova-flume.toml: the nominal model (two-volume sea basin), with provenance.
pub const NOMINAL: &str = include_str!("../../../models/padova-flume.toml");

/// models/padova-flume-sv.toml: the nominal model with `[sea] model = "saint-venant"`.
pub const SV: &str = include_str!("../../../models/padova-flume-sv.toml");

/// The nominal plant, built from [`NOMINAL`] (errors name it `padova-flume.toml`).
pub fn nominal() -> Plant {
    parse_model(NOMINAL, "padova-flume.toml").expect("nominal model")
}

/// proptest's settings with `cases` cases, failures saved beside the test's source file as
/// `<file>.proptest-regressions` (and read back from there first), where they were before the
/// tests became modules of one binary. proptest's default would put them in
/// `tests/proptest-regressions/<file>.txt`, because `tests/it/` holds the binary's `main.rs`.
pub fn proptest_config(cases: u32) -> Config {
    Config {
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource(
            "proptest-regressions",
        ))),
        ..Config::with_cases(cases)
    }
}
