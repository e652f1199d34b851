//! What the wire crate's integration tests share.

use proptest::test_runner::{Config, FileFailurePersistence};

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
