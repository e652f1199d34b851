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
//!   only the configured controller's commands, and the run nonce record frames carry;
//! - [`record_gate`]: the bench's check of every frame on the record key (the run's sender,
//!   its nonce, the row sequence) before anything is recorded, scored or ends the run;
//! - [`Keys`]: every key expression under one prefix;
//! - [`open`], liveliness helpers ([`wait_for_token`]);
//! - [`FrameIn`]: decoding wire frames from samples with counted, logged drops;
//! - [`MonoClock`]: the monotonic nanosecond clock both sides stamp frames with;
//! - [`ChildGuard`]: a child process that is killed and reaped on drop (no orphans);
//! - [`BenchWatch`]: a node's watch on the bench that started it (`--exit-with-bench`: the
//!   node ends when the bench's liveliness token goes, so a killed bench leaves no orphan);
//! - [`latency`]: HdrHistogram summaries and interval logs;
//! - [`latency_plot`]: the percentile plot of `tidebench latency` (PNG and SVG);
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
pub mod latency_plot;
pub mod logging;
pub mod record_gate;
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

/// How soon a node started with `--exit-with-bench` notices that its bench is gone, on
/// loopback: the bench's process ends, the kernel closes its TCP session, the router (the
/// plant emulator) drops the bench's liveliness token at once and tells every subscriber; the
/// nodes poll their [`BenchWatch`] at least every 100 ms (the controller every 20 ms, the plant
/// every period in real time and every 100 ms while it waits for a command). The stated bound
/// from the bench's death to both node processes gone, safe state included, is this (measured
/// on loopback: well under half a second; `hil_orphans::` in hil's tests checks it).
/// A bench that hangs without dying (SIGSTOP) keeps its session until Zenoh's lease expires
/// (10 s by default), so it is noticed only then.
pub const BENCH_LOSS_BOUND: Duration = Duration::from_secs(2);

/// What a node knows of its bench's liveliness token `<prefix>/alive/bench`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BenchState {
    /// Not seen yet (the node is starting, or the bench is not there).
    NotSeen,
    /// Seen and still there.
    Alive,
    /// Seen, then gone (a Delete sample: the bench ended, was killed, or its session broke).
    /// Final: a token that comes back later is another bench's, not this node's.
    Gone,
}

/// A node's watch on the bench that started it: a liveliness subscriber (with history, so a
/// token declared before the node subscribed is seen) on [`Keys::alive_bench`]. Non-blocking:
/// [`BenchWatch::poll`] drains what arrived. Nodes started by hand (a lab, a Python or board
/// controller) do not declare one and do not depend on any bench.
pub struct BenchWatch {
    sub: zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<Sample>>,
    key: String,
    state: BenchState,
}

impl std::fmt::Debug for BenchWatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BenchWatch")
            .field("key", &self.key)
            .field("state", &self.state)
            .finish()
    }
}

impl BenchWatch {
    /// Subscribes to the liveliness of `keys.alive_bench` on `session`.
    pub fn declare(session: &Session, keys: &Keys) -> Result<BenchWatch, HilError> {
        let sub = session
            .liveliness()
            .declare_subscriber(keys.alive_bench.clone())
            .history(true)
            .with(zenoh::handlers::FifoChannel::new(64))
            .wait()
            .map_err(HilError::zenoh)?;
        Ok(BenchWatch {
            sub,
            key: keys.alive_bench.clone(),
            state: BenchState::NotSeen,
        })
    }

    /// The bench's token key, for messages.
    pub fn key(&self) -> &str {
        &self.key
    }

    /// Takes what arrived since the last call (never blocks) and returns the state. A Delete
    /// before any Put is ignored (it is not this node's bench); [`BenchState::Gone`] is final.
    pub fn poll(&mut self) -> BenchState {
        while self.state != BenchState::Gone {
            match self.sub.try_recv() {
                Ok(Some(s)) => self.state = next_bench_state(self.state, s.kind()),
                _ => break,
            }
        }
        self.state
    }

    /// [`BenchWatch::poll`] == [`BenchState::Gone`].
    pub fn gone(&mut self) -> bool {
        self.poll() == BenchState::Gone
    }
}

/// The watch's state machine: a Put makes a not-yet-seen or alive bench alive, a Delete ends an
/// alive one; a Delete before any Put and anything after the end change nothing.
fn next_bench_state(state: BenchState, kind: SampleKind) -> BenchState {
    match (state, kind) {
        (BenchState::Gone, _) => BenchState::Gone,
        (_, SampleKind::Put) => BenchState::Alive,
        (BenchState::Alive, SampleKind::Delete) => BenchState::Gone,
        (BenchState::NotSeen, SampleKind::Delete) => BenchState::NotSeen,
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
    fn the_bench_is_gone_only_after_it_was_seen_and_for_good() {
        use BenchState::*;
        use SampleKind::{Delete, Put};
        assert_eq!(next_bench_state(NotSeen, Delete), NotSeen);
        assert_eq!(next_bench_state(NotSeen, Put), Alive);
        assert_eq!(next_bench_state(Alive, Put), Alive);
        assert_eq!(next_bench_state(Alive, Delete), Gone);
        assert_eq!(next_bench_state(Gone, Put), Gone);
        assert_eq!(next_bench_state(Gone, Delete), Gone);
    }

    #[test]
    fn mono_clock_never_says_unknown() {
        let c = MonoClock::new();
        assert!(c.now_ns() >= 1);
    }
}
