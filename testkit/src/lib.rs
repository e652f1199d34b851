//! What the workspace's tests share, so that no test crate defines it again:
//! - [`repo`]: the repository root;
//! - [`alloc`]: a counting global allocator (per thread, so tests running side by side in one
//!   binary do not count each other's allocations);
//! - [`require`]: a skip for a missing tool or privilege that fails instead under
//!   `TIDEBENCH_REQUIRE=1` (CI sets it), so a skip cannot hide in CI;
//! - [`modgraph`]: the module graph of a crate's sources, for the import-circle check.

pub mod alloc;
pub mod modgraph;

use std::path::{Path, PathBuf};

/// The repository root (the folder holding the workspace's Cargo.toml).
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("testkit lives one folder below the repository root")
        .to_path_buf()
}

/// A fresh scratch folder `<tmp>/tidebench-it-<pid>-<tag>`, made empty.
pub fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tidebench-it-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("the temp folder is writable");
    d
}

/// Whether CI demands that nothing be skipped (`TIDEBENCH_REQUIRE=1`).
pub fn required() -> bool {
    std::env::var("TIDEBENCH_REQUIRE").as_deref() == Ok("1")
}

/// A test that cannot run here (`what` is missing: a tool, a privilege, a package) returns
/// after this: it prints `NOT RUN: <what>: <why>` and returns, or panics under
/// `TIDEBENCH_REQUIRE=1`, so CI, which provides everything, fails instead of skipping.
pub fn require(what: &str, why: &str) {
    if required() {
        panic!("{what} is required (TIDEBENCH_REQUIRE=1) but {why}");
    }
    eprintln!("NOT RUN: {what}: {why}");
}
