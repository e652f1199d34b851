//! `tidebench tune --transport zenoh` (the CLI calls [`tune()`] with its [`TuneLinkArgs`]): the
//! step tests of `tidebench tune` run through the HIL link, on a plant that is reached over
//! Zenoh and cannot be teleported to its equilibrium.
//!
//! The bench plays the controller of docs/hil.md's protocol: it subscribes to
//! `<prefix>/sample`, answers every new sample on `<prefix>/command` with the controller's
//! identity (crate::auth), and declares `<prefix>/alive/controller` and `<prefix>/alive/bench`.
//! By default it spawns the `tidebench-plant` binary as the stand-in for the real plant, exactly
//! as `tidebench run --transport zenoh` does (`--plant external`: it connects to one already
//! running). The experiment itself is the library's one driver,
//! `bench_rig::identify::run_step_test`, over the `ZenohRig` below: the scenario's first PI
//! brings the level to the operating level until it settles (`--settle-*`), u0 is the settled
//! command, then hold, step and record, repeated `--repeats` times one after the other on the
//! same plant. Pacing is the plant's: in lockstep (the default) the emulator waits for each
//! command, so the 5 x ~1000 s of experiment take seconds; `--mode realtime` runs them on the
//! wall clock, as a real flume would.
//!
//! Only the board wire format is used (SensorSample, Command): not the emulator-only record
//! frame, so the same command works on a real rig.

use crate::args::{FidelityArg, ModeArg, Side, TransportArg};
use crate::{ChildGuard, FrameIn, Keys, MonoClock};
use bench_rig::identify::{run_step_test, Approach, RigSample, Settle, StepError, StepRig};
use bench_rig::identify::{Identification, StepTest};
use bench_rig::laws::build_controller;
use bench_rig::run::{limits_for, RunError};
use bench_rig::scenario::{LawKind, Scenario};
use bench_rig::summary::{plant_for, BenchError};
use bench_rig::tune::{self, Tuning};
use std::path::PathBuf;
use std::time::{Duration, Instant};
use wire::{Command, Seconds, SensorSample, SeqClass, SeqTracker, Steps};
use zenoh::handlers::{FifoChannel, FifoChannelHandler};
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::sample::{Sample, SampleKind};
use zenoh::Wait;

/// The link options of `tidebench tune`, named as `tidebench run`'s HIL options.
#[derive(clap::Args, Clone)]
pub struct TuneLinkArgs {
    /// `zenoh`: run the step tests through the HIL link (docs/tuning.md) instead of in process.
    #[arg(long, value_enum, default_value = "in-process")]
    pub transport: TransportArg,
    /// Zenoh only: the spawned plant emulator's pacing (lockstep: as fast as the commands come).
    #[arg(long, value_enum, default_value = "lockstep")]
    pub mode: ModeArg,
    /// Zenoh only: `external` starts no plant emulator and connects to the plant already there.
    #[arg(long, value_enum, default_value = "spawned")]
    pub plant: Side,
    /// Zenoh only: a Zenoh json5 configuration file (used as given, also by the spawned plant).
    #[arg(long)]
    pub zenoh_config: Option<PathBuf>,
    /// Zenoh only: the plant listens on tcp/127.0.0.1:PORT (default: a free port for a spawned
    /// plant; 7447 for an external one).
    #[arg(long)]
    pub port: Option<u16>,
    /// Zenoh only: the key prefix of the rig (`<prefix>/sample`, `<prefix>/command`, ...).
    #[arg(long, default_value = wire::DEFAULT_PREFIX)]
    pub prefix: String,
    /// Zenoh only: how long to wait for the plant to appear and send its first sample.
    #[arg(long, default_value_t = 10.0)]
    pub startup_timeout_s: f64,
    /// Zenoh only: the longest wait for the next sample once the experiment runs; a plant
    /// silent for longer is an error naming its key.
    #[arg(long, default_value_t = 5.0)]
    pub sample_timeout_s: f64,
    /// Zenoh only: hold before the step, s (default 60, as in process).
    #[arg(long)]
    pub hold_s: Option<f64>,
    /// Zenoh only: record after the step, s (default 900, as in process).
    #[arg(long)]
    pub record_s: Option<f64>,
    /// Zenoh only, settle criterion: the window it looks at, s.
    #[arg(long, default_value_t = 240.0)]
    pub settle_window_s: f64,
    /// Zenoh only, settle criterion: largest |mean level of each third of the window -
    /// operating level|, cm.
    #[arg(long, default_value_t = 0.005)]
    pub settle_band_cm: f64,
    /// Zenoh only, settle criterion: largest spread (max - min) of the mean commands of the
    /// window's three thirds, steps (default: 0.25 % of the step).
    #[arg(long)]
    pub settle_drift_steps: Option<f64>,
    /// Zenoh only, settle criterion: give up after this much closed loop, s.
    #[arg(long, default_value_t = 3600.0)]
    pub settle_max_s: f64,
    /// Zenoh only: the scenario's controller that brings the level to the operating level
    /// before each step test (default: its first PI).
    #[arg(long)]
    pub approach: Option<String>,
    /// Zenoh only: the spawned plant emulator's stepper fidelity (default: the scenario's).
    #[arg(long, value_enum)]
    pub fidelity: Option<FidelityArg>,
}

impl TuneLinkArgs {
    /// The flags that changed the experiment, for the tuned file's header.
    pub fn command_flags(&self) -> String {
        let mut s = String::new();
        if self.transport == TransportArg::InProcess {
            return s;
        }
        s.push_str(" --transport zenoh");
        if self.plant == Side::External {
            s.push_str(" --plant external");
        }
        if self.mode == ModeArg::Realtime {
            s.push_str(" --mode realtime");
        }
        if let Some(n) = &self.approach {
            s.push_str(&format!(" --approach '{n}'"));
        }
        for (flag, v) in [("--hold-s", self.hold_s), ("--record-s", self.record_s)] {
            if let Some(v) = v {
                s.push_str(&format!(" {flag} {v}"));
            }
        }
        s
    }
}

fn setup(e: impl std::fmt::Display) -> BenchError {
    BenchError::Run(RunError::Setup(e.to_string()))
}

fn bad(e: impl std::fmt::Display) -> BenchError {
    BenchError::Model(e.to_string())
}

/// The plant at the far end of Zenoh, seen as a [`StepRig`].
struct ZenohRig {
    keys: Keys,
    samples: Subscriber<FifoChannelHandler<Sample>>,
    commands: Publisher<'static>,
    plant_alive: Subscriber<FifoChannelHandler<Sample>>,
    /// Last liveliness state of the plant's token seen (None: never seen).
    plant_token: Option<bool>,
    identity: Vec<u8>,
    plants: crate::auth::SenderFilter,
    tracker: SeqTracker,
    clock: MonoClock,
    pending: Option<SensorSample>,
    cmd_seq: u64,
    buf: [u8; Command::LEN],
    first_timeout: Duration,
    timeout: Duration,
    started: bool,
    /// Samples skipped by gaps, and the gaps.
    lost: u64,
    gaps: u64,
}

static SAMPLES_IN: FrameIn = FrameIn::new("sample");

impl ZenohRig {
    fn poll_token(&mut self) {
        while let Ok(Some(s)) = self.plant_alive.try_recv() {
            self.plant_token = Some(s.kind() == SampleKind::Put);
        }
    }

    fn silent(&mut self, waited: Duration) -> StepError {
        self.poll_token();
        let token = match self.plant_token {
            None => "was never seen",
            Some(true) => "is still there: the plant is alive but sends nothing",
            Some(false) => "is gone",
        };
        let after = match self.tracker.newest() {
            Some(n) => format!("after sample {n}"),
            None => "(none at all)".into(),
        };
        StepError::Rig(format!(
            "no sample from the plant on `{}` within {} s {after}; its liveliness token `{}` {token}",
            self.keys.sample,
            waited.as_secs_f64(),
            self.keys.alive_plant
        ))
    }

    fn publish(&mut self, c: &Command) -> Result<(), StepError> {
        c.encode(&mut self.buf);
        self.commands
            .put(&self.buf[..])
            .attachment(&self.identity[..])
            .wait()
            .map_err(|e| StepError::Rig(format!("command publish on `{}`: {e}", self.keys.command)))
    }
}

impl StepRig for ZenohRig {
    fn sample(&mut self) -> Result<RigSample, StepError> {
        if let Some(p) = self.pending {
            return Err(StepError::Rig(format!(
                "sample {} was not answered before the next was asked for",
                p.seq
            )));
        }
        let wait = if self.started {
            self.timeout
        } else {
            self.first_timeout
        };
        let deadline = Instant::now() + wait;
        loop {
            let smp = match self.samples.recv_deadline(deadline) {
                Ok(Some(smp)) => smp,
                _ => return Err(self.silent(wait)),
            };
            if !self.plants.admit(&smp) {
                continue;
            }
            let Some(s) = SAMPLES_IN.decode(&smp, SensorSample::decode) else {
                continue;
            };
            if s.reset && self.started && self.tracker.newest() != Some(s.seq) {
                return Err(StepError::Rig(format!(
                    "the plant restarted (a reset sample, seq {}, after sample {}): the \
                     experiment cannot go on",
                    s.seq,
                    self.tracker.newest().unwrap_or(0)
                )));
            }
            if s.reset && !self.started {
                self.tracker.reset(s.seq);
            }
            // The wire's rule: only a sample newer than the newest taken is answered (the
            // plant re-sends its first sample until answered; faults may replay old ones).
            match self.tracker.observe(s.seq) {
                SeqClass::InOrder => {}
                SeqClass::Gap { missing } => {
                    if self.started {
                        self.lost += missing;
                        self.gaps += 1;
                        // The first gaps in full, then one line per 1000 (a lossy link must
                        // not flood the terminal); the total is printed at the end.
                        if self.gaps <= 10 || self.gaps.is_multiple_of(1000) {
                            eprintln!(
                                "tune: {missing} sample(s) lost before seq {} (gap #{}; the fit uses what arrived)",
                                s.seq, self.gaps
                            );
                        }
                    }
                }
                _ => continue,
            }
            if s.final_sample {
                // Answer it (the plant ends cleanly), then stop: the run ended too early.
                let c = self.command_for(&s, Steps(s.applied_steps));
                self.publish(&c)?;
                return Err(StepError::Rig(format!(
                    "the plant ended its run (final sample, seq {}) before the experiment finished",
                    s.seq
                )));
            }
            self.started = true;
            self.pending = Some(s);
            return Ok(RigSample {
                seq: s.seq,
                y_cm: if s.sample_invalid { f64::NAN } else { s.y_cm },
                applied: Steps(s.applied_steps),
            });
        }
    }

    fn apply(&mut self, target: Steps) -> Result<(), StepError> {
        let s = self
            .pending
            .take()
            .ok_or_else(|| StepError::Rig("a command with no sample to answer".into()))?;
        let c = self.command_for(&s, target);
        self.publish(&c)
    }
}

impl ZenohRig {
    fn command_for(&mut self, s: &SensorSample, target: Steps) -> Command {
        let c = Command {
            saturated: false,
            sample_valid: !s.sample_invalid,
            holding: false,
            seq: self.cmd_seq,
            answers_seq: s.seq,
            sent_ns: self.clock.now_ns(),
            echo_sent_ns: s.sent_ns,
            target_steps: target.0,
            u_unlimited_steps: target.0 as f64,
            f_hat_cm_per_s: 0.0,
            dy_hat_cm_per_s: 0.0,
        };
        self.cmd_seq += 1;
        c
    }
}

/// The experiment as the link runs it: the in-process test's step and hold/record (or the
/// flags'), the settle criterion of the flags.
fn experiment(
    sc: &Scenario,
    plant: &plant_emulator::Plant,
    a: &TuneLinkArgs,
) -> Result<(StepTest, Settle), BenchError> {
    let h = Seconds(*sc.file.scenario.control_period_s.get_ref());
    let mut test = StepTest::at(plant, sc.operating_level_cm(), sc.file.scenario.seed, h);
    if let Some(v) = a.hold_s {
        test.hold_s = v;
    }
    if let Some(v) = a.record_s {
        test.record_s = v;
    }
    for (flag, v) in [("--hold-s", test.hold_s), ("--record-s", test.record_s)] {
        if !(v.is_finite() && v >= h.s()) {
            return Err(bad(format!(
                "{flag} {v}: needs at least one control period"
            )));
        }
    }
    let mut settle = Settle::default_for(&test);
    settle.window_s = a.settle_window_s;
    settle.band_cm = a.settle_band_cm;
    settle.max_s = a.settle_max_s;
    if let Some(d) = a.settle_drift_steps {
        settle.drift_steps = d;
    }
    let ok = settle.window_s.is_finite()
        && settle.window_s >= 2.0 * h.s()
        && settle.max_s.is_finite()
        && settle.max_s >= settle.window_s
        && settle.band_cm.is_finite()
        && settle.band_cm > 0.0
        && settle.drift_steps.is_finite()
        && settle.drift_steps >= 0.0;
    if !ok {
        return Err(bad(format!(
            "settle criterion: --settle-window-s {} (>= 2 periods), --settle-max-s {} (>= the window), \
             --settle-band-cm {} (> 0), --settle-drift-steps {} (>= 0)",
            settle.window_s, settle.max_s, settle.band_cm, settle.drift_steps
        )));
    }
    for (flag, v) in [
        ("--startup-timeout-s", a.startup_timeout_s),
        ("--sample-timeout-s", a.sample_timeout_s),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(bad(format!(
                "{flag} {v}: needs a positive number of seconds"
            )));
        }
    }
    Ok((test, settle))
}

/// `tidebench tune --transport zenoh`: identifies the plant through the link and applies the
/// tuning rules (bench_rig::tune::design) to what it found.
pub fn tune(sc: &Scenario, repeats: u32, a: &TuneLinkArgs) -> Result<Tuning, BenchError> {
    if !sc.path.is_file() {
        return Err(bad(
            "--transport zenoh needs a scenario file (the plant emulator loads it)",
        ));
    }
    let fidelity = a.fidelity.map(FidelityArg::spec);
    let plant = plant_for(sc, fidelity)?;
    let (test, settle) = experiment(sc, &plant, a)?;
    let spec = match &a.approach {
        Some(name) => sc
            .controller_named(name)
            .map_err(|e| bad(format!("--approach: {e}")))?,
        None => sc
            .file
            .controllers
            .iter()
            .find(|c| c.law_kind() == LawKind::Pi)
            .ok_or_else(|| {
                bad(format!(
                    "{}: tuning through the link needs a controller that brings the level to the \
                     operating level before each step test: the scenario has no PI (name one \
                     with --approach)",
                    sc.path.display()
                ))
            })?,
    };
    let mut pi = build_controller(spec, limits_for(sc, &plant)).map_err(bad)?;
    let repeats = repeats.max(1);
    let keys = Keys::new(&a.prefix);
    let port = match (a.port, a.plant) {
        (Some(p), _) => p,
        (None, Side::Spawned) => crate::free_loopback_port().map_err(setup)?,
        (None, Side::External) => 7447,
    };
    let startup = Duration::from_secs_f64(a.startup_timeout_s);
    let mut common = vec![
        "--prefix".to_string(),
        a.prefix.clone(),
        "--port".into(),
        port.to_string(),
    ];
    if let Some(c) = &a.zenoh_config {
        common.extend(["--zenoh-config".into(), c.display().to_string()]);
    }
    // The spawned plant runs long enough for every repeat to use its longest settle; it is
    // stopped when the experiment ends (in lockstep it would otherwise wait out its command
    // timeout for the answer that no longer comes).
    let longest = repeats as f64 * (settle.max_s + test.hold_s + test.record_s + 2.0 * test.h.s());
    let mut plant_child = None;
    if a.plant == Side::Spawned {
        let mut args = vec![
            sc.path.display().to_string(),
            "--controller".into(),
            "tune (step tests)".into(),
            "--mode".into(),
            match a.mode {
                ModeArg::Lockstep => "lockstep".into(),
                ModeArg::Realtime => "realtime".into(),
            },
            "--startup-timeout-s".into(),
            a.startup_timeout_s.to_string(),
            "--command-timeout-s".into(),
            a.sample_timeout_s.to_string(),
            "--duration-s".into(),
            (longest + 10.0).to_string(),
            "--exit-with-bench".into(),
        ];
        if let Some(f) = a.fidelity {
            args.extend([
                "--fidelity".into(),
                match f {
                    FidelityArg::Reduced => "reduced".into(),
                    FidelityArg::Full => "full".into(),
                },
            ]);
        }
        args.extend(common.iter().cloned());
        let child = crate::runner::node_command("tidebench-plant")
            .map_err(|e| setup(format!("{e:#}")))?
            .args(&args)
            .spawn()
            .map_err(|e| setup(format!("starting tidebench-plant: {e}")))?;
        plant_child = Some(ChildGuard::new("tidebench-plant", child));
        if a.zenoh_config.is_none() && !crate::wait_for_port(port, startup) {
            return Err(setup(format!(
                "the plant emulator did not listen on tcp/127.0.0.1:{port} within {} s",
                startup.as_secs_f64()
            )));
        }
    }
    let cfg = crate::config::choose(
        a.zenoh_config.as_deref(),
        crate::config::Role::Connect,
        port,
    )
    .map_err(setup)?;
    let session = crate::open(cfg).map_err(|e| {
        let at = match &a.zenoh_config {
            Some(f) => format!("through {}", f.display()),
            None => format!("on tcp/127.0.0.1:{port}"),
        };
        setup(format!(
            "cannot reach the plant {at} (nothing serves `{}`): {e}",
            keys.sample
        ))
    })?;
    let samples = session
        .declare_subscriber(keys.sample.clone())
        .with(FifoChannel::new(1024))
        .wait()
        .map_err(setup)?;
    let commands = crate::control_publisher(&session, keys.command.clone()).map_err(setup)?;
    let plant_alive = session
        .liveliness()
        .declare_subscriber(keys.alive_plant.clone())
        .history(true)
        .with(FifoChannel::new(64))
        .wait()
        .map_err(setup)?;
    // The bench is the controller here: the plant starts when it sees both tokens.
    let tokens = [&keys.alive_controller, &keys.alive_bench]
        .into_iter()
        .map(|k| session.liveliness().declare_token(k.clone()).wait())
        .collect::<Result<Vec<_>, _>>()
        .map_err(setup)?;
    let what = if a.plant == Side::External {
        "plant (external)"
    } else {
        "plant emulator"
    };
    crate::wait_for_token(&session, &keys.alive_plant, what, startup).map_err(setup)?;
    let mut rig = ZenohRig {
        keys: keys.clone(),
        samples,
        commands,
        plant_alive,
        plant_token: None,
        identity: crate::auth::Identity::new(
            crate::auth::Role::Controller,
            crate::auth::DEFAULT_NAME,
        )
        .map_err(setup)?
        .attachment(),
        plants: crate::auth::SenderFilter::new(
            crate::auth::Identity::new(crate::auth::Role::Plant, "plant").map_err(setup)?,
        ),
        tracker: SeqTracker::joining(),
        clock: MonoClock::new(),
        pending: None,
        cmd_seq: 0,
        buf: [0; Command::LEN],
        first_timeout: startup,
        timeout: Duration::from_secs_f64(a.sample_timeout_s),
        started: false,
        lost: 0,
        gaps: 0,
    };
    let started = Instant::now();
    let mut ids: Vec<Identification> = Vec::with_capacity(repeats as usize);
    let mut failure = None;
    for i in 0..repeats {
        let approach = Approach {
            controller: &mut pi,
            settle,
        };
        match run_step_test(&mut rig, &test, Some(approach)) {
            Ok(id) => {
                eprintln!(
                    "tune: step test {}/{repeats} through the link: settled in {:.1} s, u0 = {} steps, \
                     K = {:.4e} cm/step, tau = {:.2} s, theta = {:.2} s, {} sample(s) lost",
                    i + 1,
                    id.settle_s,
                    id.u0_steps,
                    id.gain_cm_per_step,
                    id.tau_s,
                    id.delay_s,
                    id.lost_samples
                );
                ids.push(id);
            }
            Err(e) => {
                failure = Some(format!(
                    "step test {}/{repeats} through the link: {e}",
                    i + 1
                ));
                break;
            }
        }
    }
    let wall = started.elapsed().as_secs_f64();
    let (gaps, lost) = (rig.gaps, rig.lost);
    drop(rig);
    drop(tokens);
    let _ = session.close().wait();
    // The stand-in plant is stopped (killed and reaped by its guard): see `longest` above.
    drop(plant_child);
    if let Some(f) = failure {
        return Err(setup(f));
    }
    eprintln!(
        "tune: {repeats} step test(s) through the link in {wall:.1} s wall; {lost} sample(s) lost in {gaps} gap(s) over the whole experiment (approach included)"
    );
    let who = match a.plant {
        Side::External => "an external plant",
        Side::Spawned => "a spawned tidebench-plant as the plant",
    };
    let mode = match a.mode {
        ModeArg::Lockstep => "lockstep",
        ModeArg::Realtime => "real time",
    };
    let experiment = format!(
        "through the HIL link (Zenoh, {who}, {mode}), the scenario's `{}` settling the level before each hold",
        spec.name
    );
    let est = tune::estimate(&ids, sc.operating_level_cm(), &experiment)?;
    if test.record_s < 3.0 * est.tau_s.mean {
        eprintln!(
            "tune: warning: the record ({} s) is shorter than 3 tau ({:.0} s): tau and K are poorly determined",
            test.record_s,
            3.0 * est.tau_s.mean
        );
    }
    tune::design(sc, &plant, est, &ids[0])
}
