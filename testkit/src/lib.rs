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

/// A binary of the workspace in the target folder of the running test (`<target>/<profile>/`),
/// for a test of one package that runs another package's binary (cargo builds every binary of
/// the workspace under `cargo test --workspace`; alone, build it first). Panics, naming the
/// build command, when it is not there.
pub fn bin(name: &str) -> PathBuf {
    let me = std::env::current_exe().expect("the test binary knows its path");
    // <target>/<profile>/deps/<test binary>
    let dir = me
        .parent()
        .and_then(Path::parent)
        .expect("the test binary is in <target>/<profile>/deps");
    let p = dir.join(name);
    assert!(
        p.is_file(),
        "{} is not built (cargo build --release --workspace --bins)",
        p.display()
    );
    p
}

/// Runs a binary with `args`; returns its exit code (-1 when killed), stdout and stderr.
pub fn run_bin(path: &Path, args: &[&str]) -> (i32, String, String) {
    let o = std::process::Command::new(path)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot start {}: {e}", path.display()));
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into(),
        String::from_utf8_lossy(&o.stderr).into(),
    )
}
