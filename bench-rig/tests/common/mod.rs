//! Helpers the CLI-level integration tests share.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// The repository root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// A fresh scratch folder for this test process.
pub fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tidebench-it-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs the `tidebench` binary; returns (exit code, stdout, stderr).
pub fn tidebench(args: &[&str]) -> (i32, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_tidebench"))
        .args(args)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into(),
        String::from_utf8_lossy(&o.stderr).into(),
    )
}

/// A sibling binary of `tidebench` in the same target folder (plant-emulator, controller, ...).
pub fn exe(name: &str) -> PathBuf {
    Path::new(env!("CARGO_BIN_EXE_tidebench")).with_file_name(name)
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
