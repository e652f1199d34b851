//! Helpers the Zenoh tests share: the binaries (the node binaries are this package's; the
//! `tidebench` CLI is the tidebench package's, found in the same target folder) and frames.

use std::path::PathBuf;

pub use testkit::{repo, tmp};

/// Runs the `tidebench` binary; returns (exit code, stdout, stderr).
pub fn tidebench(args: &[&str]) -> (i32, String, String) {
    testkit::run_bin(&testkit::bin("tidebench"), args)
}

/// A binary of the workspace's target folder (tidebench, tidebench-plant, ...).
pub fn exe(name: &str) -> PathBuf {
    testkit::bin(name)
}

/// An encoded wire command answering sample `answers` with `target` steps.
pub fn command_bytes(answers: u64, target: i64) -> Vec<u8> {
    let c = wire::Command {
        saturated: false,
        sample_valid: true,
        holding: false,
        seq: answers,
        answers_seq: answers,
        sent_ns: 1,
        echo_sent_ns: 1,
        target_steps: target,
        u_unlimited_steps: target as f64,
        f_hat_cm_per_s: 0.0,
        dy_hat_cm_per_s: 0.0,
    };
    let mut b = [0u8; wire::Command::LEN];
    c.encode(&mut b);
    b.to_vec()
}
