//! `tidebench-plant`: the emulated flume behind Zenoh. It runs the same loop as the in-process
//! bench (`bench_rig::run::run_loop`) with a Zenoh controller link and a record sink: each
//! period it publishes a SensorSample on `<prefix>/sample`, waits for the Command that answers
//! it on `<prefix>/command`, applies it, and publishes the period's record on `<prefix>/record`
//! for the bench. It listens (as a Zenoh router) on `tcp/127.0.0.1:<port>` unless a Zenoh config
//! file says otherwise. See docs/hil.md.
//!
//! Modes: `lockstep` waits for each command (bounded by `--command-timeout-s`, the run then ends
//! as `link_failed`); `realtime` paces periods on the wall clock, applies whichever valid command
//! answered the period's sample by its deadline (`--deadline-fraction` of h after the period
//! starts) and otherwise holds the last one, counting deadline misses, late commands and tick
//! jitter. Exit codes: 0 run ended (any outcome, reported to the bench), 2 bad input, 4 a peer is
//! missing at start-up.
//!
//! Watchdog (real time): after `--watchdog-periods` periods in a row without a valid command, or
//! at once when the controller's liveliness token `<prefix>/alive/controller` goes, the drive
//! enters its safe state (`--safe-state hold` keeps the last command, `--safe-state move` drives
//! the crest to `--safe-travel-mm`), says so on `<prefix>/status` (Status, source plant:
//! `watchdog_tripped`, `safe_state`, `peer_missing`; on every change and once a second), and
//! stays there until a valid command answers a sample again, from the same controller or a
//! restarted one (its token back, the command-sequence bookkeeping starts afresh). The state
//! machine is documented in `hil::watchdog`. `--recording FILE` writes the plant's own recording
//! with a `watchdog` column (`live`, `held`, `tripped`) per period, flushed once a second of run
//! time and closed with the end marker (bench_rig::recording).
//!
//! `--exit-with-bench` (the bench passes it to the plant it spawns): the plant watches the
//! bench's liveliness token `<prefix>/alive/bench` ([`hil::BenchWatch`]), every period in real
//! time and at least every 100 ms while it waits for a command in lockstep. When the token goes
//! (the bench was killed, or ended without the plant), the plant applies its safe state for one
//! last period (the watchdog's `--safe-state`: `hold` keeps the last command, `move` commands
//! `--safe-travel-mm`; cause `BenchLost`, which no command ends), says so on stderr
//! (`tidebench-plant: the bench's liveliness token ... is gone: safe state ...`) and on
//! `<prefix>/status` (`watchdog_tripped`, `safe_state`), ends the run as `link_failed`, closes its
//! recording and exits 4. Without the flag (a plant started by hand) nothing depends on the
//! bench after start-up.

use anyhow::{Context, Result};
use bench_rig::recording::{FlagColumn, Recorder, RecorderOptions};
use bench_rig::run::{prepare, run_loop, Lockstep, Pacer, Row, RowSink};
use bench_rig::scenario::{self, FidelitySpec};
use bench_rig::summary::plant_for;
use bench_rig::transport::{
    record, CommandFrame, ControllerLink, InProcessPlant, LinkError, SensorFrame,
};
use clap::{Parser, ValueEnum};
use controller::ControlOutput;
use hil::latency::{DeadlineStats, LatencyHist};
use hil::watchdog::{SafeAction, Watchdog, WatchdogConfig, WATCHDOG_LABELS};
use hil::{FrameIn, Keys, MonoClock};
use std::cell::Cell;
use std::path::PathBuf;
use std::process::ExitCode;
use std::rc::Rc;
use std::time::{Duration, Instant};
use wire::{Command, Seconds, SensorSample, SeqTracker, Source, Status, Steps};
use zenoh::handlers::FifoChannel;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::{CongestionControl, Priority};
use zenoh::sample::Sample;
use zenoh::Wait;

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum, Debug)]
enum Mode {
    Lockstep,
    Realtime,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum, Debug)]
enum SafeStateArg {
    /// Keep the last applied command.
    Hold,
    /// Drive the crest to `--safe-travel-mm`.
    Move,
}

#[derive(Clone, Copy, ValueEnum)]
enum FidelityArg {
    Reduced,
    Full,
}

#[derive(Parser)]
#[command(
    name = "tidebench-plant",
    about = "The emulated flume behind Zenoh (see docs/hil.md)"
)]
struct Args {
    /// Scenario file (plant, initial state, reference, run length).
    scenario: PathBuf,
    /// Controller name: only labels the run.
    #[arg(long, default_value = "external")]
    controller: String,
    #[arg(long, default_value = wire::DEFAULT_PREFIX)]
    prefix: String,
    #[arg(long, value_enum, default_value = "lockstep")]
    mode: Mode,
    /// Listen on tcp/127.0.0.1:PORT (ignored with --zenoh-config).
    #[arg(long, default_value_t = 7447)]
    port: u16,
    /// A Zenoh json5 configuration file, used as given.
    #[arg(long)]
    zenoh_config: Option<PathBuf>,
    #[arg(long, value_enum)]
    fidelity: Option<FidelityArg>,
    /// Overrides the scenario's run length.
    #[arg(long)]
    duration_s: Option<f64>,
    /// How long to wait for the controller (and the bench) to appear.
    #[arg(long, default_value_t = 10.0)]
    startup_timeout_s: f64,
    /// The controller identity whose commands are admitted (hil::auth); commands without it
    /// are counted as refused and dropped.
    #[arg(long, default_value = hil::auth::DEFAULT_NAME)]
    controller_id: String,
    /// Lockstep: how long to wait for one command before the run fails.
    #[arg(long, default_value_t = 5.0)]
    command_timeout_s: f64,
    /// Real time: a command is due this fraction of h after its period starts.
    #[arg(long, default_value_t = 0.5)]
    deadline_fraction: f64,
    /// Do not wait for a bench (run standalone; records go nowhere).
    #[arg(long)]
    no_bench: bool,
    /// Started by a bench: when the bench's liveliness token goes, apply the safe state, say so,
    /// and exit 4 (the bench passes it; docs/watchdog.md).
    #[arg(long, conflicts_with = "no_bench")]
    exit_with_bench: bool,
    /// Real time: control periods in a row without a valid command before the safe state.
    #[arg(long, default_value_t = 10)]
    watchdog_periods: u32,
    /// Real time: what the drive does when the watchdog trips.
    #[arg(long, value_enum, default_value = "hold")]
    safe_state: SafeStateArg,
    /// With `--safe-state move`: the crest travel to move to, mm above the screw's lower end.
    #[arg(long)]
    safe_travel_mm: Option<f64>,
    /// Also write the plant's own recording (with a `watchdog` column) to this file.
    #[arg(long)]
    recording: Option<PathBuf>,
    /// The run's nonce, 16 hex digits, carried in every record frame's attachment (the bench
    /// that spawns the plant passes it and takes only records with it; hil::record_gate).
    /// Default: a random one.
    #[arg(long)]
    run_nonce: Option<String>,
}

/// The real-time pacer: period k is due at `t0 + k h`; it sleeps until then and notes when the
/// period really started (the jitter) for the link's deadline.
struct WallPacer {
    clock: MonoClock,
    t0_ns: u64,
    h_ns: u64,
    /// (due_ns, started_ns) of the current period, shared with the link.
    tick: Rc<Cell<(u64, u64)>>,
}

impl Pacer for WallPacer {
    fn tick(&mut self, k: u64) {
        let due = self.t0_ns + k * self.h_ns;
        loop {
            let now = self.clock.now_ns();
            if now >= due {
                self.tick.set((due, now));
                return;
            }
            let left = due - now;
            if left > 1_500_000 {
                std::thread::sleep(Duration::from_nanos(left - 1_000_000));
            } else if left > 100_000 {
                std::thread::sleep(Duration::from_micros(50));
            } else {
                std::hint::spin_loop();
            }
        }
    }
}

/// Lockstep or real-time pacing for one run.
enum AnyPacer {
    Lockstep(Lockstep),
    Wall(WallPacer),
}

impl Pacer for AnyPacer {
    fn tick(&mut self, k: u64) {
        match self {
            AnyPacer::Lockstep(p) => p.tick(k),
            AnyPacer::Wall(p) => p.tick(k),
        }
    }
}

/// The controller at the far end of Zenoh.
struct ZenohController<'s> {
    mode: Mode,
    clock: MonoClock,
    publisher: Publisher<'s>,
    commands: Subscriber<zenoh::handlers::FifoChannelHandler<Sample>>,
    frames: &'static FrameIn,
    senders: hil::auth::SenderFilter,
    identity: Vec<u8>,
    buf: [u8; SensorSample::LEN],
    sea_index: Option<usize>,
    weir_index: Option<usize>,
    applied: i64,
    last: Option<ControlOutput>,
    command_timeout: Duration,
    startup_timeout: Duration,
    h_ns: u64,
    deadline_fraction: f64,
    tick: Rc<Cell<(u64, u64)>>,
    tracker: SeqTracker,
    rtt: LatencyHist,
    deadlines: DeadlineStats,
    unexpected: u64,
    controller_status: Option<Status>,
    status_sub: Subscriber<zenoh::handlers::FifoChannelHandler<Sample>>,
    /// Whose Status frames are believed: the controller's identity, as for commands.
    status_senders: hil::auth::SenderFilter,
    /// Real time only: the command watchdog and what it needs.
    watch: Watch<'s>,
    /// `--exit-with-bench`: the bench's liveliness.
    bench: Option<hil::BenchWatch>,
    /// The bench's token went and the safe state was applied: the run ends.
    bench_lost: bool,
}

/// While waiting for a command in lockstep, the bench's liveliness is looked at this often.
const BENCH_POLL: Duration = Duration::from_millis(100);

/// The watchdog's side of the link: the state machine, the controller's liveliness, the status
/// publisher and the flag each recorded row carries.
struct Watch<'s> {
    dog: Watchdog,
    alive: Subscriber<zenoh::handlers::FifoChannelHandler<Sample>>,
    status_pub: Publisher<'s>,
    status_seq: u64,
    /// Periods between two periodic status frames (about one second).
    status_every: u64,
    /// (code, peer present) last published.
    published: Option<(u8, bool)>,
    flag: Rc<Cell<u8>>,
}

impl ZenohController<'_> {
    fn publish(&mut self) -> Result<(), LinkError> {
        self.publisher
            .put(&self.buf[..])
            .attachment(&self.identity[..])
            .wait()
            .map_err(|e| LinkError::Closed(e.to_string()))
    }

    /// Handles one received sample: Some(command) if it answers `seq`.
    fn take(&mut self, s: &Sample, seq: u64, sent_ns: u64) -> Option<Command> {
        if !self.senders.admit(s) {
            return None;
        }
        let c = self.frames.decode(s, Command::decode)?;
        self.tracker.observe(c.seq);
        if c.answers_seq == seq {
            if c.echo_sent_ns == sent_ns {
                self.rtt
                    .record_ns(self.clock.now_ns().saturating_sub(c.echo_sent_ns));
            }
            Some(c)
        } else if c.answers_seq < seq {
            self.deadlines.late();
            None
        } else {
            self.unexpected += 1;
            self.frames.drop_frame(&format!(
                "command answers sample {} which was never sent (newest {seq})",
                c.answers_seq
            ));
            None
        }
    }

    /// The controller's liveliness: a token gone trips the watchdog; a token back starts the
    /// command-sequence bookkeeping afresh (a restarted controller counts from 0 again).
    fn poll_peer(&mut self) {
        while let Ok(Some(s)) = self.watch.alive.try_recv() {
            match s.kind() {
                zenoh::sample::SampleKind::Delete => {
                    if self.watch.dog.peer_present() {
                        eprintln!("tidebench-plant: the controller's liveliness token is gone");
                    }
                    self.watch.dog.peer_lost();
                }
                zenoh::sample::SampleKind::Put => {
                    if !self.watch.dog.peer_present() {
                        eprintln!("tidebench-plant: a controller is back");
                        self.tracker = SeqTracker::joining();
                    }
                    self.watch.dog.peer_back();
                }
            }
        }
    }

    /// `--exit-with-bench`: None while the bench is there (or not watched). When its token has
    /// just gone: the safe command for this period (the watchdog tripped with cause
    /// `BenchLost`, said on stderr and at once on the status channel); on every later call: the
    /// error that ends the run.
    fn bench_check(&mut self, seq: u64) -> Option<Result<CommandFrame, LinkError>> {
        let key = self.bench.as_ref()?.key().to_string();
        if self.bench_lost {
            return Some(Err(LinkError::Closed(format!(
                "the bench is gone (its liveliness token `{key}`); the plant stopped in its safe state"
            ))));
        }
        if !self.bench.as_mut()?.gone() {
            return None;
        }
        self.bench_lost = true;
        self.watch.dog.bench_lost();
        self.watch.flag.set(self.watch.dog.code());
        let u = self.watch.dog.target(None, Steps(self.applied));
        self.applied = u.0;
        let what = match self.watch.dog.config().action {
            SafeAction::Hold => format!("hold at {} steps", u.0),
            SafeAction::MoveTo(s) => format!("move to {} steps", s.0),
        };
        eprintln!(
            "tidebench-plant: the bench's liveliness token `{key}` is gone: safe state ({what}) at seq {seq}, stopping"
        );
        self.publish_status(seq, true);
        Some(Ok(CommandFrame {
            seq_echo: seq,
            output: ControlOutput {
                u,
                u_unlimited: u.0 as f64,
                saturated: false,
                sample_valid: false,
                f_hat_cm_per_s: 0.0,
                dy_hat_cm_per_s: 0.0,
            },
        }))
    }

    /// Publishes the plant's Status when the watchdog state changed, every `status_every`
    /// periods, and when `force`d.
    fn publish_status(&mut self, seq: u64, force: bool) {
        let w = &mut self.watch;
        let now = (w.dog.code(), w.dog.peer_present());
        if !force && w.published == Some(now) && !seq.is_multiple_of(w.status_every) {
            return;
        }
        if w.published.is_some_and(|p| p != now) {
            eprintln!(
                "tidebench-plant: watchdog {} at seq {seq} (peer {})",
                WATCHDOG_LABELS[now.0 as usize],
                if now.1 { "present" } else { "missing" }
            );
        }
        w.published = Some(now);
        let c = self.tracker.counters();
        let sat = |v: u64| v.min(u32::MAX as u64) as u32;
        let st = Status {
            watchdog_tripped: w.dog.tripped(),
            safe_state: w.dog.tripped(),
            peer_missing: !w.dog.peer_present(),
            fault_injected: false,
            source: Source::Plant,
            seq: w.status_seq,
            sent_ns: self.clock.now_ns(),
            last_seq_seen: self.tracker.newest().unwrap_or(0),
            malformed: sat(self.frames.count()),
            stale: sat(c.stale + c.duplicates + c.reordered),
            late: sat(self.deadlines.late_commands),
            gaps: sat(c.gap_events),
        };
        w.status_seq += 1;
        let mut b = [0u8; Status::LEN];
        st.encode(&mut b);
        if let Err(e) = w.status_pub.put(&b[..]).wait() {
            eprintln!("tidebench-plant: status publish failed: {e}");
        }
    }

    fn poll_status(&mut self) {
        while let Ok(Some(s)) = self.status_sub.try_recv() {
            if !self.status_senders.admit(&s) {
                continue;
            }
            if let Ok(st) = Status::decode(&s.payload().to_bytes()) {
                if st.source == wire::Source::Controller {
                    self.controller_status = Some(st);
                }
            }
        }
    }
}

fn output_of(c: &Command) -> ControlOutput {
    ControlOutput {
        u: wire::Steps(c.target_steps),
        u_unlimited: c.u_unlimited_steps,
        saturated: c.saturated,
        sample_valid: c.sample_valid,
        f_hat_cm_per_s: c.f_hat_cm_per_s,
        dy_hat_cm_per_s: c.dy_hat_cm_per_s,
    }
}

impl ControllerLink for ZenohController<'_> {
    fn exchange(
        &mut self,
        frame: &SensorFrame<'_>,
        dt: Seconds,
    ) -> Result<CommandFrame, LinkError> {
        if let Some(u0) = frame.reset {
            self.applied = u0.0;
        }
        if let Some(r) = self.bench_check(frame.seq) {
            return r;
        }
        let pick = |i: Option<usize>| i.map(|i| frame.sensors[i]).unwrap_or(0.0);
        let sent_ns = self.clock.now_ns();
        let s = SensorSample {
            final_sample: frame.final_sample,
            reset: frame.reset.is_some(),
            sample_invalid: !frame.y_cm.is_finite(),
            seq: frame.seq,
            t_s: frame.t.s(),
            sent_ns,
            y_cm: frame.y_cm,
            sea_cm: pick(self.sea_index),
            weir_mm: pick(self.weir_index),
            yr_cm: frame.reference.y_cm,
            dyr_cm_per_s: frame.reference.dy_cm_per_s,
            dt_s: dt.s(),
            applied_steps: self.applied,
        };
        s.encode(&mut self.buf);
        self.publish()?;
        if frame.seq & 63 == 0 {
            self.poll_status();
        }
        let got = match self.mode {
            Mode::Lockstep => {
                // The first sample is repeated until answered (a controller may subscribe late).
                let first = frame.seq == 0;
                let limit = Instant::now()
                    + if first {
                        self.startup_timeout
                    } else {
                        self.command_timeout
                    };
                let mut resend = Instant::now() + Duration::from_millis(200);
                loop {
                    if let Some(r) = self.bench_check(frame.seq) {
                        return r;
                    }
                    let mut until = if first { resend.min(limit) } else { limit };
                    if self.bench.is_some() {
                        until = until.min(Instant::now() + BENCH_POLL);
                    }
                    match self.commands.recv_deadline(until) {
                        Ok(Some(smp)) => {
                            if let Some(c) = self.take(&smp, frame.seq, sent_ns) {
                                break c;
                            }
                        }
                        Ok(None) if Instant::now() < limit => {
                            if first && Instant::now() >= resend {
                                self.publish()?;
                                resend = Instant::now() + Duration::from_millis(200);
                            }
                        }
                        Ok(None) => {
                            return Err(LinkError::Timeout {
                                seq: frame.seq,
                                timeout_s: (if first {
                                    self.startup_timeout
                                } else {
                                    self.command_timeout
                                })
                                .as_secs_f64(),
                            })
                        }
                        Err(e) => return Err(LinkError::Closed(e.to_string())),
                    }
                }
            }
            Mode::Realtime => {
                self.poll_peer();
                let (due, started) = self.tick.get();
                let deadline_ns = due + (self.h_ns as f64 * self.deadline_fraction) as u64;
                let deadline = self.clock.instant_at(deadline_ns);
                let mut got = None;
                while let Ok(Some(smp)) = self.commands.recv_deadline(deadline) {
                    if let Some(c) = self.take(&smp, frame.seq, sent_ns) {
                        got = Some(c);
                        break;
                    }
                }
                self.deadlines
                    .period(started.saturating_sub(due), got.is_some());
                self.watch.dog.period(got.is_some());
                self.watch.flag.set(self.watch.dog.code());
                self.publish_status(frame.seq, false);
                match got {
                    Some(c) => c,
                    None => {
                        // Hold the last command (or the one applied at the start); once the
                        // watchdog has tripped, its safe action decides.
                        let held = self.last.unwrap_or(ControlOutput {
                            u: Steps(self.applied),
                            u_unlimited: self.applied as f64,
                            saturated: false,
                            sample_valid: false,
                            f_hat_cm_per_s: 0.0,
                            dy_hat_cm_per_s: 0.0,
                        });
                        let output = if self.watch.dog.tripped() {
                            let u = self.watch.dog.target(None, Steps(self.applied));
                            self.applied = u.0;
                            ControlOutput {
                                u,
                                u_unlimited: u.0 as f64,
                                saturated: false,
                                sample_valid: false,
                                f_hat_cm_per_s: 0.0,
                                dy_hat_cm_per_s: 0.0,
                            }
                        } else {
                            held
                        };
                        return Ok(CommandFrame {
                            seq_echo: frame.seq,
                            output,
                        });
                    }
                }
            }
        };
        let out = output_of(&got);
        self.applied = out.u.0;
        self.last = Some(out);
        Ok(CommandFrame {
            seq_echo: got.answers_seq,
            output: out,
        })
    }
}

/// Publishes each period's record for the bench (reliable, blocking: records are never dropped),
/// each with the plant's identity and the run's nonce attached (hil::record_gate), and counts
/// them for the end record. With `--recording`, each row also goes to the plant's own recording
/// with the watchdog flag.
struct RecordSink<'s> {
    publisher: Publisher<'s>,
    attachment: Vec<u8>,
    buf: Vec<u8>,
    rows: u64,
    recorder: Option<Recorder>,
    flag: Rc<Cell<u8>>,
}

impl RowSink for RecordSink<'_> {
    type Error = String;
    fn row(&mut self, row: &Row<'_>) -> Result<(), String> {
        if let Some(r) = self.recorder.as_mut() {
            r.record(row, self.flag.get())
                .map_err(|e| format!("plant recording: {e}"))?;
        }
        record::encode_row(row, &mut self.buf);
        self.publisher
            .put(&self.buf[..])
            .attachment(&self.attachment[..])
            .wait()
            .map_err(|e| format!("record publish: {e}"))?;
        self.rows += 1;
        Ok(())
    }
}

static COMMANDS_IN: FrameIn = FrameIn::new("command");

fn main() -> ExitCode {
    hil::logging::init();
    match run() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("tidebench-plant: error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn run() -> Result<ExitCode> {
    let a = Args::parse();
    let sc = scenario::load(&a.scenario).map_err(|e| anyhow::anyhow!("{e}"))?;
    let fid = a.fidelity.map(|f| match f {
        FidelityArg::Reduced => FidelitySpec::Reduced,
        FidelityArg::Full => FidelitySpec::Full,
    });
    let plant = plant_for(&sc, fid).map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut p = prepare(&sc, &plant).map_err(|e| anyhow::anyhow!("{e}"))?;
    if let Some(d) = a.duration_s {
        p.spec.periods = sc
            .periods_with_duration(d)
            .map_err(|e| anyhow::anyhow!(e))?;
    }
    let run_nonce = match &a.run_nonce {
        Some(n) => hil::auth::RunNonce::parse(n).context("--run-nonce")?,
        None => hil::auth::RunNonce::random(),
    };
    anyhow::ensure!(
        a.watchdog_periods >= 1,
        "--watchdog-periods must be at least 1"
    );
    let action = match (a.safe_state, a.safe_travel_mm) {
        (SafeStateArg::Hold, None) => SafeAction::Hold,
        (SafeStateArg::Hold, Some(_)) => {
            anyhow::bail!("--safe-travel-mm goes with --safe-state move")
        }
        (SafeStateArg::Move, None) => anyhow::bail!("--safe-state move needs --safe-travel-mm"),
        (SafeStateArg::Move, Some(mm)) => {
            let (lo, hi) = plant.travel_limits();
            let steps = (mm * plant.steps_per_mm()).round();
            anyhow::ensure!(
                mm.is_finite() && steps >= lo.0 as f64 && steps <= hi.0 as f64,
                "--safe-travel-mm {mm}: outside the crest travel {:.1} to {:.1} mm",
                lo.0 as f64 / plant.steps_per_mm(),
                hi.0 as f64 / plant.steps_per_mm()
            );
            SafeAction::MoveTo(Steps(steps as i64))
        }
    };
    let flag = Rc::new(Cell::new(0u8));
    // The plant's own recording, created before anything connects: an unwritable path is an
    // error before the run.
    let recorder = match &a.recording {
        Some(path) => Some(
            Recorder::create(
                path,
                &plant,
                RecorderOptions {
                    flag_column: Some(FlagColumn {
                        name: "watchdog",
                        labels: WATCHDOG_LABELS,
                    }),
                    ..RecorderOptions::for_period(p.spec.h)
                },
            )
            .with_context(|| format!("recording {}", path.display()))?,
        ),
        None => None,
    };
    let keys = Keys::new(&a.prefix);
    let cfg = hil::config::choose(a.zenoh_config.as_deref(), hil::config::Role::Listen, a.port)?;
    let session = hil::open(cfg)?;
    let startup = Duration::from_secs_f64(a.startup_timeout_s);

    let samples = hil::control_publisher(&session, keys.sample.clone())?;
    let records = session
        .declare_publisher(keys.record.clone())
        .congestion_control(CongestionControl::Block)
        .priority(Priority::Data)
        .wait()
        .map_err(hil::HilError::zenoh)?;
    let commands = session
        .declare_subscriber(keys.command.clone())
        .with(FifoChannel::new(1024))
        .wait()
        .map_err(hil::HilError::zenoh)?;
    let status_sub = session
        .declare_subscriber(keys.status.clone())
        .with(FifoChannel::new(256))
        .wait()
        .map_err(hil::HilError::zenoh)?;
    let status_pub = session
        .declare_publisher(keys.status.clone())
        .wait()
        .map_err(hil::HilError::zenoh)?;
    // Declared before the bench is waited for: its history then has the bench's token.
    let bench = if a.exit_with_bench {
        Some(hil::BenchWatch::declare(&session, &keys)?)
    } else {
        None
    };
    // Without the flag, a bench (if waited for) is watched only for the end of the run.
    let end_watch = if !a.exit_with_bench && !a.no_bench {
        Some(hil::BenchWatch::declare(&session, &keys)?)
    } else {
        None
    };
    let controller_alive = session
        .liveliness()
        .declare_subscriber(keys.alive_controller.clone())
        .with(FifoChannel::new(64))
        .wait()
        .map_err(hil::HilError::zenoh)?;
    let _token = session
        .liveliness()
        .declare_token(keys.alive_plant.clone())
        .wait()
        .map_err(hil::HilError::zenoh)?;
    eprintln!(
        "tidebench-plant: {} on {} ({:?}), waiting for a controller{}",
        sc.file.scenario.name,
        keys.prefix,
        a.mode,
        if a.no_bench { "" } else { " and the bench" }
    );
    let peers = [
        (!a.no_bench, &keys.alive_bench, "bench"),
        (true, &keys.alive_controller, "controller"),
    ];
    for (wanted, key, what) in peers {
        if wanted {
            if let Err(e) = hil::wait_for_token(&session, key, what, startup) {
                eprintln!("tidebench-plant: error: {e}");
                return Ok(ExitCode::from(4));
            }
        }
    }

    let find = |name: &str| plant.sensors().iter().position(|c| c.name == name);
    let clock = MonoClock::new();
    let h_ns = (p.spec.h.s() * 1e9).round() as u64;
    let tick = Rc::new(Cell::new((0u64, 0u64)));
    let mut link = ZenohController {
        mode: a.mode,
        clock,
        publisher: samples,
        commands,
        frames: &COMMANDS_IN,
        senders: hil::auth::SenderFilter::new(hil::auth::Identity::new(
            hil::auth::Role::Controller,
            &a.controller_id,
        )?),
        identity: hil::auth::Identity::new(hil::auth::Role::Plant, hil::auth::PLANT_NAME)?
            .attachment(),
        buf: [0; SensorSample::LEN],
        sea_index: find("probe_sea"),
        weir_index: find("weir_pot"),
        applied: p.spec.u0.0,
        last: None,
        command_timeout: Duration::from_secs_f64(a.command_timeout_s),
        startup_timeout: startup,
        h_ns,
        deadline_fraction: a.deadline_fraction,
        tick: tick.clone(),
        tracker: SeqTracker::joining(),
        rtt: LatencyHist::new(),
        deadlines: DeadlineStats::new(),
        unexpected: 0,
        controller_status: None,
        status_sub,
        status_senders: hil::auth::SenderFilter::new(hil::auth::Identity::new(
            hil::auth::Role::Controller,
            &a.controller_id,
        )?),
        watch: Watch {
            dog: Watchdog::new(WatchdogConfig {
                timeout_periods: a.watchdog_periods,
                action,
            }),
            alive: controller_alive,
            status_pub,
            status_seq: 0,
            status_every: ((1.0 / p.spec.h.s()).round() as u64).max(1),
            published: None,
            flag: flag.clone(),
        },
        bench,
        bench_lost: false,
    };
    let (ns, nt) = (plant.sensors().len(), plant.truth_channels().len());
    let mut sink = RecordSink {
        publisher: records,
        attachment: hil::auth::record_attachment(
            &hil::auth::Identity::new(hil::auth::Role::Plant, hil::auth::PLANT_NAME)?,
            run_nonce,
        ),
        buf: vec![0; record::len(ns, nt)],
        rows: 0,
        recorder,
        flag,
    };
    let mut pacer = match a.mode {
        Mode::Lockstep => AnyPacer::Lockstep(Lockstep),
        Mode::Realtime => AnyPacer::Wall(WallPacer {
            clock,
            // Start one period from now so the first tick is paced like every other.
            t0_ns: clock.now_ns() + h_ns,
            h_ns,
            tick,
        }),
    };
    let mut plant_link = InProcessPlant {
        plant: &plant,
        state: p.state,
    };
    let mut sensors = vec![0.0; ns];
    let mut truth = vec![0.0; nt];
    let started = Instant::now();
    // The scenario's faults (if any) wrap both links exactly as in process (bench_rig::faults).
    let mut fault_counters = None;
    let end = if bench_rig::faults::enabled(&sc) {
        let (mut fp, mut fc) = bench_rig::faults::wrap(&sc, &plant, &mut plant_link, &mut link)
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        let end = run_loop(
            &p.spec,
            &p.reference,
            &mut fp,
            &mut fc,
            &mut sink,
            &mut pacer,
            &mut sensors,
            &mut truth,
        );
        fault_counters = Some(serde_json::json!({"link": fc.counters, "actuator": fp.counters}));
        end
    } else {
        run_loop(
            &p.spec,
            &p.reference,
            &mut plant_link,
            &mut link,
            &mut sink,
            &mut pacer,
            &mut sensors,
            &mut truth,
        )
    };
    let loop_wall_s = started.elapsed().as_secs_f64();
    link.poll_status();
    let (outcome, periods) = match end {
        Ok(e) => (e.outcome, e.periods_run),
        Err(e) => (
            bench_rig::run::Outcome::LinkFailed {
                t_s: 0.0,
                detail: e,
            },
            0,
        ),
    };
    let sc_counters = link.tracker.counters();
    let mut stats = serde_json::json!({
        "transport": "zenoh",
        "mode": match a.mode { Mode::Lockstep => "lockstep", Mode::Realtime => "realtime" },
        "controller_label": a.controller,
        "periods": periods,
        "loop_wall_time_s": loop_wall_s,
        "wall_time_per_period_us": if periods > 0 { loop_wall_s * 1e6 / periods as f64 } else { 0.0 },
        "round_trip": link.rtt.summary(),
        "malformed_commands": COMMANDS_IN.count(),
        "refused_commands": link.senders.refused(),
        "refused_statuses": link.status_senders.refused(),
        "unexpected_commands": link.unexpected,
        "command_seq": {
            "gaps": sc_counters.gap_events, "missing": sc_counters.missing,
            "duplicates": sc_counters.duplicates, "reordered": sc_counters.reordered,
            "stale": sc_counters.stale,
        },
        "late_commands": link.deadlines.late_commands,
    });
    if a.mode == Mode::Realtime {
        let d = &link.deadlines;
        stats["deadline_misses"] = d.deadline_misses.into();
        stats["max_consecutive_deadline_misses"] = d.max_consecutive_misses.into();
        stats["deadline_after_period_start_s"] = (p.spec.h.s() * a.deadline_fraction).into();
        stats["tick_jitter"] = serde_json::to_value(d.jitter.summary()).unwrap_or_default();
    }
    if a.mode == Mode::Realtime {
        let w = &link.watch.dog;
        stats["watchdog"] = serde_json::json!({
            "timeout_periods": w.config().timeout_periods,
            "safe_state": match w.config().action {
                SafeAction::Hold => serde_json::json!("hold"),
                SafeAction::MoveTo(s) => serde_json::json!({ "move_to_steps": s.0 }),
            },
            "trips": w.trips(),
            "recoveries": w.recoveries(),
        });
    }
    if let Some(r) = sink.recorder.take() {
        match r.finish() {
            Ok(end) => stats["plant_recording_digest"] = end.digest.into(),
            Err(e) => eprintln!("tidebench-plant: error: plant recording: {e}"),
        }
    }
    if let Some(st) = link.controller_status {
        stats["controller_status"] = serde_json::json!({
            "malformed": st.malformed, "stale": st.stale, "late": st.late, "gaps": st.gaps,
            "last_seq_seen": st.last_seq_seen,
        });
    }
    if let Some(f) = fault_counters {
        stats["fault_layer"] = f;
    }
    let end_json = serde_json::json!({ "outcome": outcome, "link": stats, "rows": sink.rows });
    sink.publisher
        .put(record::encode_end(&end_json.to_string()))
        .attachment(&sink.attachment[..])
        .wait()
        .map_err(hil::HilError::zenoh)
        .context("publishing the end record")?;
    eprintln!(
        "tidebench-plant: {} periods in {loop_wall_s:.3} s, outcome {outcome:?}",
        periods
    );
    if link.bench_lost {
        let _ = session.close().wait();
        return Ok(ExitCode::from(4));
    }
    // Stay up until the bench has taken the end record (its token goes), at most 10 s. The
    // watch was declared before the run: a bench that drops its token the moment the end
    // record arrives is not missed.
    if let Some(mut w) = link.bench.take().or(end_watch) {
        let deadline = Instant::now() + Duration::from_secs(10);
        while !w.gone() && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(10));
        }
    }
    let _ = session.close().wait();
    Ok(ExitCode::SUCCESS)
}
