//! Helpers the CLI's integration tests share.

pub use testkit::{repo, tmp};

/// Runs the `tidebench` binary; returns (exit code, stdout, stderr).
pub fn tidebench(args: &[&str]) -> (i32, String, String) {
    testkit::run_bin(std::path::Path::new(env!("CARGO_BIN_EXE_tidebench")), args)
}
