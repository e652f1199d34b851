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

/// A test playing the controller: subscribed to the plant's samples, publishing commands, its
/// liveliness token declared (dropped with it), and the controller identity it attaches.
pub struct PlayedController {
    /// The plant's samples.
    pub samples:
        zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
    /// The command publisher.
    pub commands: zenoh::pubsub::Publisher<'static>,
    /// `tidebench-id/1 controller controller`, the identity the plant admits.
    pub me: Vec<u8>,
    _token: zenoh::liveliness::LivelinessToken,
}

/// Declares what a controller declares on `session` under `keys` (see [`PlayedController`]).
pub fn play_controller(session: &zenoh::Session, keys: &hil::Keys) -> PlayedController {
    use zenoh::Wait;
    let samples = session
        .declare_subscriber(keys.sample.clone())
        .with(zenoh::handlers::FifoChannel::new(256))
        .wait()
        .unwrap();
    let commands = session
        .declare_publisher(keys.command.clone())
        .wait()
        .unwrap();
    let _token = session
        .liveliness()
        .declare_token(keys.alive_controller.clone())
        .wait()
        .unwrap();
    let me = hil::auth::Identity::new(hil::auth::Role::Controller, hil::auth::DEFAULT_NAME)
        .unwrap()
        .attachment();
    PlayedController {
        samples,
        commands,
        me,
        _token,
    }
}
