//! The Zenoh side of tidebench: the only crate that names Zenoh.
//!
//! The node binaries are here (`src/bin`): `tidebench-plant` (the plant emulator process),
//! `tidebench-controller` (a controller process) and `tidebench-flood` (a hostile peer for the
//! robustness tests); so is the runner the `tidebench` CLI calls for `--transport zenoh`
//! ([`runner`], [`tune_link`], their options in [`args`]). The bench-rig library stays
//! transport- and wall-clock-free. This crate gives:
//!
//! - [`config`]: the one default configuration (loopback only: multicast scouting and gossip
//!   off, explicit `tcp/127.0.0.1` endpoints) and loading a user's Zenoh json5 file;
//! - [`auth`]: the sender identity every control-path frame carries and the filter that admits
//!   only the configured controller's commands;
//! - [`Keys`]: every key expression under one prefix;
//! - [`open`], liveliness helpers ([`wait_for_token`]);
//! - [`FrameIn`]: decoding wire frames from samples with counted, logged drops;
//! - [`MonoClock`]: the monotonic nanosecond clock both sides stamp frames with;
//! - [`ChildGuard`]: a child process that is killed and reaped on drop (no orphans);
//! - [`latency`]: HdrHistogram summaries and interval logs;
//! - [`watchdog`]: the plant's command watchdog and safe state (a state machine counted in
//!   control periods, no clock).
//!
//! Zenoh allocates internally when it sends and receives (each `put` builds a `ZBytes`, each
//! received sample is a fresh buffer): the callers preallocate their own frame buffers, but the
//! bytes Zenoh moves are not allocation-free. Typed errors ([`HilError`]); no panics on input.

pub mod args;
pub mod auth;
pub mod config;
pub mod latency;
pub mod runner;
pub mod tune_link;
pub mod watchdog;

use std::process::Child;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};
use wire::DecodeError;
use zenoh::sample::{Sample, SampleKind};
use zenoh::{Session, Wait};

/// What can go wrong at the Zenoh boundary.
#[derive(Debug, thiserror::Error)]
pub enum HilError {
    /// A Zenoh configuration that does not load or parse (the user's json5 file, or a built
    /// one); the payload is Zenoh's message, with the file.
    #[error("zenoh config: {0}")]
    Config(String),
    /// Zenoh itself failed: opening the session, declaring a publisher, subscriber or token.
    #[error("zenoh: {0}")]
    Zenoh(String),
    /// A peer's liveliness token did not appear in time.
    #[error("{what}: not seen within {timeout_s} s (liveliness token `{key}`)")]
    PeerMissing {
        /// The peer waited for, in words (e.g. `plant emulator`, `controller (external)`).
        what: String,
        /// Its liveliness key expression.
        key: String,
        /// How long it was waited for \[s\].
        timeout_s: f64,
    },
    /// A local I/O error (e.g. no free loopback port could be bound).
    #[error("{0}")]
    Io(#[from] std::io::Error),
}

impl HilError {
    /// A [`HilError::Zenoh`] from any Zenoh error (its display text).
    pub fn zenoh(e: impl std::fmt::Display) -> HilError {
        HilError::Zenoh(e.to_string())
    }
}

/// Every key expression of one rig, under `prefix` (default [`wire::DEFAULT_PREFIX`]).
#[derive(Clone, Debug)]
pub struct Keys {
    /// The prefix, without a trailing `/`.
    pub prefix: String,
    /// `<prefix>/sample`: SensorSample, plant -> controller.
    pub sample: String,
    /// `<prefix>/command`: Command, controller -> plant.
    pub command: String,
    /// `<prefix>/status`: Status, any side.
    pub status: String,
    /// `<prefix>/record`: the emulator's per-period record for the bench (not board format).
    pub record: String,
    /// `<prefix>/alive/plant`, `.../controller`, `.../bench`: liveliness tokens.
    pub alive_plant: String,
    /// `<prefix>/alive/controller`: the controller process's token (the plant's watchdog
    /// trips when it goes).
    pub alive_controller: String,
    /// `<prefix>/alive/bench`: the bench's token.
    pub alive_bench: String,
    /// `<prefix>/latency/ping`, `.../pong`: the bare ping-pong of `tidebench latency`.
    pub ping: String,
    /// `<prefix>/latency/pong`: the answers of the ping-pong.
    pub pong: String,
}

impl Keys {
    /// The keys under `prefix` (a trailing `/` is ignored).
    pub fn new(prefix: &str) -> Keys {
        let p = prefix.trim_end_matches('/');
        let k = |c: &str| format!("{p}/{c}");
        Keys {
            prefix: p.to_string(),
            sample: k(wire::CHANNEL_SAMPLE),
            command: k(wire::CHANNEL_COMMAND),
            status: k(wire::CHANNEL_STATUS),
            record: k("record"),
            alive_plant: k("alive/plant"),
            alive_controller: k("alive/controller"),
            alive_bench: k("alive/bench"),
            ping: k("latency/ping"),
            pong: k("latency/pong"),
        }
    }
}

/// Opens a session (synchronously).
pub fn open(cfg: zenoh::Config) -> Result<Session, HilError> {
    zenoh::open(cfg).wait().map_err(HilError::zenoh)
}

/// A publisher for the control path (samples, commands, ping-pong): express (no batching),
/// real-time priority, blocking congestion control (never silently dropped). One place, so every
/// side of the loop publishes the same way.
pub fn control_publisher(
    session: &Session,
    key: impl Into<String>,
) -> Result<zenoh::pubsub::Publisher<'static>, HilError> {
    session
        .declare_publisher(key.into())
        .express(true)
        .priority(zenoh::qos::Priority::RealTime)
        .congestion_control(zenoh::qos::CongestionControl::Block)
        .wait()
        .map_err(HilError::zenoh)
}

/// Waits until a liveliness token on `key` is alive, at most `timeout`.
pub fn wait_for_token(
    session: &Session,
    key: &str,
    what: &str,
    timeout: Duration,
) -> Result<(), HilError> {
    let sub = session
        .liveliness()
        .declare_subscriber(key)
        .history(true)
        .wait()
        .map_err(HilError::zenoh)?;
    let deadline = Instant::now() + timeout;
    loop {
        match sub.recv_deadline(deadline) {
            Ok(Some(s)) if s.kind() == SampleKind::Put => return Ok(()),
            Ok(Some(_)) => continue,
            _ => {
                return Err(HilError::PeerMissing {
                    what: what.to_string(),
                    key: key.to_string(),
                    timeout_s: timeout.as_secs_f64(),
                })
            }
        }
    }
}

/// A monotonic nanosecond clock with a chosen epoch (the process start, usually). Both sides
/// stamp their frames with their own `MonoClock`; round trips use `echo_sent_ns` and never
/// compare two processes' clocks.
#[derive(Clone, Copy, Debug)]
pub struct MonoClock {
    epoch: Instant,
}

impl Default for MonoClock {
    fn default() -> Self {
        MonoClock::new()
    }
}

impl MonoClock {
    /// A clock whose epoch is now.
    pub fn new() -> MonoClock {
        MonoClock {
            epoch: Instant::now(),
        }
    }

    /// Nanoseconds since the epoch; never 0 (0 means "unknown" on the wire).
    #[inline]
    pub fn now_ns(&self) -> u64 {
        (self.epoch.elapsed().as_nanos() as u64).max(1)
    }

    /// The instant `ns` after the epoch.
    #[inline]
    pub fn instant_at(&self, ns: u64) -> Instant {
        self.epoch + Duration::from_nanos(ns)
    }
}

/// Counts and logs frames that fail to decode. The first `log_first` drops are logged in full,
/// then one line per 1000 (so a flood of bad frames cannot flood the log).
#[derive(Debug)]
pub struct FrameIn {
    /// The channel's name in log lines (e.g. `command`).
    pub channel: &'static str,
    /// Frames dropped so far: failed decodes and [`FrameIn::drop_frame`] calls.
    pub malformed: AtomicU64,
    log_first: u64,
}

impl FrameIn {
    /// A counter for `channel` that logs its first 20 drops in full.
    pub const fn new(channel: &'static str) -> FrameIn {
        FrameIn {
            channel,
            malformed: AtomicU64::new(0),
            log_first: 20,
        }
    }

    /// Decodes `sample`'s payload with `decode`; a failure is counted, logged and returned as
    /// `None`, never applied.
    pub fn decode<T>(
        &self,
        sample: &Sample,
        decode: impl FnOnce(&[u8]) -> Result<T, DecodeError>,
    ) -> Option<T> {
        let bytes = sample.payload().to_bytes();
        match decode(&bytes) {
            Ok(v) => Some(v),
            Err(e) => {
                self.drop_frame(&e.to_string());
                None
            }
        }
    }

    /// Counts one dropped frame with its reason.
    pub fn drop_frame(&self, why: &str) {
        let n = self.malformed.fetch_add(1, Ordering::Relaxed) + 1;
        if n <= self.log_first || n.is_multiple_of(1000) {
            eprintln!(
                "drop: {} frame #{n} dropped: {why} (counted as malformed)",
                self.channel
            );
        }
    }

    /// Frames dropped so far.
    pub fn count(&self) -> u64 {
        self.malformed.load(Ordering::Relaxed)
    }
}

/// A child process that is killed and reaped when dropped, so a failing run or a panicking test
/// leaves no orphan behind.
#[derive(Debug)]
pub struct ChildGuard {
    /// What the child is, for messages (e.g. the binary's name, `tidebench-plant`).
    pub name: String,
    child: Option<Child>,
}

impl ChildGuard {
    /// Guards `child`, named `name` in messages.
    pub fn new(name: &str, child: Child) -> ChildGuard {
        ChildGuard {
            name: name.to_string(),
            child: Some(child),
        }
    }

    /// The child's process id.
    pub fn id(&self) -> Option<u32> {
        self.child.as_ref().map(|c| c.id())
    }

    /// Waits up to `timeout` for a clean exit; kills it after that. Returns its exit status
    /// (None when it had to be killed).
    pub fn finish(mut self, timeout: Duration) -> Option<std::process::ExitStatus> {
        let mut child = self.child.take()?;
        let deadline = Instant::now() + timeout;
        loop {
            match child.try_wait() {
                Ok(Some(st)) => return Some(st),
                Ok(None) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(10))
                }
                _ => {
                    let _ = child.kill();
                    let _ = child.wait();
                    return None;
                }
            }
        }
    }

    /// True while the child runs.
    pub fn running(&mut self) -> bool {
        match self.child.as_mut() {
            Some(c) => matches!(c.try_wait(), Ok(None)),
            None => false,
        }
    }
}

impl Drop for ChildGuard {
    fn drop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// A free TCP port on 127.0.0.1 (bound and released; the window for a race is tiny).
pub fn free_loopback_port() -> Result<u16, HilError> {
    let l = std::net::TcpListener::bind("127.0.0.1:0")?;
    Ok(l.local_addr()?.port())
}

/// Waits until something accepts TCP connections on `127.0.0.1:port`, at most `timeout`.
pub fn wait_for_port(port: u16, timeout: Duration) -> bool {
    let deadline = Instant::now() + timeout;
    let addr = std::net::SocketAddr::from(([127, 0, 0, 1], port));
    while Instant::now() < deadline {
        if std::net::TcpStream::connect_timeout(&addr, Duration::from_millis(200)).is_ok() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_live_under_the_prefix() {
        let k = Keys::new("lab/rig7/");
        assert_eq!(k.sample, "lab/rig7/sample");
        assert_eq!(k.command, "lab/rig7/command");
        assert_eq!(k.status, "lab/rig7/status");
        assert_eq!(k.alive_controller, "lab/rig7/alive/controller");
        assert_eq!(
            Keys::new(wire::DEFAULT_PREFIX).record,
            "tidebench/rig0/record"
        );
    }

    #[test]
    fn mono_clock_never_says_unknown() {
        let c = MonoClock::new();
        assert!(c.now_ns() >= 1);
    }
}
