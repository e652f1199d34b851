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

/// A Zenoh session connected to the plant emulator the bench started on `port` (it listens
/// once spawned: retried for 20 s, then the test fails naming the port).
pub fn connect_to_plant(port: u16) -> zenoh::Session {
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(20);
    loop {
        match hil::open(hil::config::loopback(hil::config::Role::Connect, port).unwrap()) {
            Ok(s) => return s,
            Err(_) if std::time::Instant::now() < deadline => {
                std::thread::sleep(std::time::Duration::from_millis(200))
            }
            Err(e) => panic!("no plant emulator on port {port}: {e}"),
        }
    }
}
