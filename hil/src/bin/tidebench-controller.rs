//! `tidebench-controller`: one control law of a scenario behind Zenoh. It subscribes to
//! SensorSamples on `<prefix>/sample`, drops (counting and logging) every frame that fails to
//! decode or is a duplicate, stale or reordered sample, answers each new one with a Command on
//! `<prefix>/command` (express, real-time priority, blocking congestion control, echoing
//! `sent_ns`), publishes its Status on `<prefix>/status` every second and when it stops, and
//! declares the liveliness token `<prefix>/alive/controller`. It stops after answering the final
//! sample. It connects to `tcp/127.0.0.1:<port>` unless a Zenoh config file says otherwise
//! (docs/hil.md).
//!
//! Peer loss: when the plant's token `<prefix>/alive/plant` disappears, or no sample has come for
//! `--watchdog-periods` control periods, the Status says `peer_missing` (published at once); the
//! law keeps its state and its last valid output (it answers nothing without samples, and an
//! invalid sample is answered with the held output, flagged `holding`). It waits up to
//! `--plant-lost-timeout-s` for a plant to return: a restarted plant begins with a reset sample,
//! which restarts the sequence bookkeeping and the law bumplessly. A controller that joins a
//! stream mid-run (it was restarted itself) starts its law from the sample's `applied_steps`.
//!
//! `--exit-with-bench` (the bench passes it to the controller it spawns): the controller
//! watches the bench's liveliness token `<prefix>/alive/bench` ([`hil::BenchWatch`], every
//! 20 ms). When it goes (the bench was killed, or ended), the controller stops commanding at
//! once (the sample callback answers nothing more: the plant's watchdog holds or goes to its
//! safe state), says so on stderr, publishes a last Status and exits 4. With the flag, a bench
//! not seen within `--startup-timeout-s` is an error too (exit 4). Without it (a controller
//! started by hand) nothing depends on a bench.
//!
//! `--pong` (hidden) turns it into the bare echo of `tidebench latency`: every payload on
//! `<prefix>/latency/ping` is published back on `<prefix>/latency/pong`, nothing else.

use anyhow::{Context, Result};
use bench_rig::laws::build_controller;
use bench_rig::run::limits_for;
use bench_rig::scenario;
use bench_rig::summary::plant_for;
use clap::Parser;
use controller::{Controller, RefSample};
use hil::{FrameIn, Keys, MonoClock};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use wire::{Command, Seconds, SensorSample, SeqClass, SeqTracker, Source, Status, Steps};
use zenoh::sample::SampleKind;
use zenoh::Wait;

#[derive(Parser)]
#[command(
    name = "tidebench-controller",
    about = "A scenario's control law behind Zenoh (see docs/hil.md)"
)]
struct Args {
    /// Scenario file (for the controller's parameters and the drive's limits).
    scenario: Option<PathBuf>,
    /// Name of the scenario's controller to run.
    #[arg(long)]
    controller: Option<String>,
    #[arg(long, default_value = wire::DEFAULT_PREFIX)]
    prefix: String,
    /// Connect to tcp/127.0.0.1:PORT (ignored with --zenoh-config).
    #[arg(long, default_value_t = 7447)]
    port: u16,
    #[arg(long)]
    zenoh_config: Option<PathBuf>,
    /// Give up when no plant has appeared after this long.
    #[arg(long, default_value_t = 30.0)]
    startup_timeout_s: f64,
    /// Control periods without a sample before the plant counts as missing (status only).
    #[arg(long, default_value_t = 10)]
    watchdog_periods: u32,
    /// How long to wait for a lost plant to come back before stopping.
    #[arg(long, default_value_t = 10.0)]
    plant_lost_timeout_s: f64,
    /// This controller's identity, attached to every command (hil::auth); the plant admits
    /// only commands from the identity it was configured with (its `--controller-id`).
    #[arg(long, default_value = hil::auth::DEFAULT_NAME)]
    id: String,
    /// The plant identity whose samples are answered (hil::auth); samples without it are
    /// counted as refused and dropped.
    #[arg(long, default_value = "plant")]
    plant_id: String,
    /// Started by a bench: stop commanding and exit 4 when the bench's liveliness token goes
    /// (the bench passes it; docs/hil.md).
    #[arg(long)]
    exit_with_bench: bool,
    /// Bare echo for `tidebench latency`.
    #[arg(long, hide = true)]
    pong: bool,
}

static SAMPLES_IN: FrameIn = FrameIn::new("sample");

struct Counters {
    stale: AtomicU64,
    duplicates: AtomicU64,
    gaps: AtomicU64,
    last_seq: AtomicU64,
    answered: AtomicU64,
    /// Monotonic ns of the newest sample (0: none yet).
    last_sample_ns: AtomicU64,
}

/// How a run of the controller ended.
enum End {
    /// The final sample was answered, or the plant did not return.
    Done,
    /// `--exit-with-bench`: the bench's token went (or never came).
    BenchGone,
}

fn main() -> std::process::ExitCode {
    hil::logging::init();
    match run() {
        Ok(End::Done) => std::process::ExitCode::SUCCESS,
        Ok(End::BenchGone) => std::process::ExitCode::from(4),
        Err(e) => {
            eprintln!("tidebench-controller: error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}

fn run() -> Result<End> {
    let a = Args::parse();
    let keys = Keys::new(&a.prefix);
    let cfg = hil::config::choose(
        a.zenoh_config.as_deref(),
        hil::config::Role::Connect,
        a.port,
    )?;
    if a.pong {
        return pong(cfg, &keys).map(|()| End::Done);
    }
    let path = a.scenario.context("a scenario file is required")?;
    let sc = scenario::load(&path).map_err(|e| anyhow::anyhow!("{e}"))?;
    let spec = match &a.controller {
        Some(n) => sc.controller_named(n).map_err(|e| anyhow::anyhow!(e))?,
        None => sc.file.controllers.first().context("no controller")?,
    };
    let plant = plant_for(&sc, None).map_err(|e| anyhow::anyhow!("{e}"))?;
    let ctrl = build_controller(spec, limits_for(&sc, &plant)).map_err(|e| anyhow::anyhow!(e))?;

    let session = hil::open(cfg)?;
    let clock = MonoClock::new();
    let publisher = hil::control_publisher(&session, keys.command.clone())?;
    let identity = hil::auth::Identity::new(hil::auth::Role::Controller, &a.id)?.attachment();
    // the same identity on every status, so the plant can refuse anyone else's
    let status_identity = identity.clone();
    let status_pub = session
        .declare_publisher(keys.status.clone())
        .wait()
        .map_err(hil::HilError::zenoh)?;
    let done = Arc::new(AtomicBool::new(false));
    // Set (under the state's lock) when the bench is gone: the callback commands nothing more.
    let stopped = Arc::new(AtomicBool::new(false));
    let counters = Arc::new(Counters {
        stale: AtomicU64::new(0),
        duplicates: AtomicU64::new(0),
        gaps: AtomicU64::new(0),
        last_seq: AtomicU64::new(0),
        answered: AtomicU64::new(0),
        last_sample_ns: AtomicU64::new(0),
    });
    struct State<C> {
        ctrl: C,
        tracker: SeqTracker,
        seq: u64,
        buf: [u8; Command::LEN],
        last_reset: Option<(u64, u64)>,
    }
    let state = Arc::new(Mutex::new(State {
        ctrl,
        tracker: SeqTracker::joining(),
        seq: 0,
        buf: [0; Command::LEN],
        last_reset: None,
    }));
    let plants = Arc::new(hil::auth::SenderFilter::new(hil::auth::Identity::new(
        hil::auth::Role::Plant,
        &a.plant_id,
    )?));
    let (d2, c2, p2) = (done.clone(), counters.clone(), plants.clone());
    let (state2, stopped2) = (state.clone(), stopped.clone());
    let samples_sub = session
        .declare_subscriber(keys.sample.clone())
        .callback(move |smp| {
            if !p2.admit(&smp) {
                return;
            }
            let Some(s) = SAMPLES_IN.decode(&smp, SensorSample::decode) else {
                return;
            };
            let Ok(mut st) = state2.lock() else { return };
            if stopped2.load(Ordering::Acquire) {
                return;
            }
            let st = &mut *st;
            // A reset sample (re)starts the stream: sequence numbers begin again at it. A
            // repeat of the last reset sample (same seq and send time: a resend or a
            // duplicate) is not a restart, and the tracker then drops it as a duplicate.
            let restart = s.reset && st.last_reset != Some((s.seq, s.sent_ns));
            if restart {
                st.last_reset = Some((s.seq, s.sent_ns));
                st.tracker.reset(s.seq);
            }
            // Joining a stream mid-run (this controller was restarted): start the law from the
            // command the plant applies now, as a reset sample would.
            let joining = !s.reset && st.tracker.newest().is_none();
            match st.tracker.observe(s.seq) {
                SeqClass::InOrder => {}
                SeqClass::Gap { missing } => {
                    c2.gaps.fetch_add(1, Ordering::Relaxed);
                    eprintln!("tidebench-controller: {missing} sample(s) lost before seq {}", s.seq);
                }
                SeqClass::Duplicate => {
                    c2.duplicates.fetch_add(1, Ordering::Relaxed);
                    return;
                }
                SeqClass::Reordered | SeqClass::Stale => {
                    let n = c2.stale.fetch_add(1, Ordering::Relaxed) + 1;
                    if n <= 20 {
                        eprintln!("tidebench-controller: sample {} is too old, not answered", s.seq);
                    }
                    return;
                }
            }
            c2.last_seq.store(s.seq, Ordering::Relaxed);
            c2.last_sample_ns.store(clock.now_ns(), Ordering::Relaxed);
            if s.reset || joining {
                if joining {
                    eprintln!(
                        "tidebench-controller: joining the stream at seq {} (applied {} steps)",
                        s.seq, s.applied_steps
                    );
                }
                st.ctrl.reset(Steps(s.applied_steps), s.y_cm);
            }
            let y = if s.sample_invalid { f64::NAN } else { s.y_cm };
            let r = RefSample {
                y_cm: s.yr_cm,
                dy_cm_per_s: s.dyr_cm_per_s,
            };
            let out = st.ctrl.update(y, r, Seconds(s.dt_s));
            let cmd = Command {
                saturated: out.saturated,
                sample_valid: out.sample_valid,
                holding: !out.sample_valid,
                seq: st.seq,
                answers_seq: s.seq,
                sent_ns: clock.now_ns(),
                echo_sent_ns: s.sent_ns,
                target_steps: out.u.0,
                u_unlimited_steps: out.u_unlimited,
                f_hat_cm_per_s: out.f_hat_cm_per_s,
                dy_hat_cm_per_s: out.dy_hat_cm_per_s,
            };
            st.seq += 1;
            if cmd.validate().is_err() {
                eprintln!(
                    "tidebench-controller: command for sample {} is not valid on the wire, not sent",
                    s.seq
                );
                return;
            }
            cmd.encode(&mut st.buf);
            let put = publisher.put(&st.buf[..]).attachment(&identity[..]);
            if let Err(e) = put.wait() {
                eprintln!("tidebench-controller: publish failed: {e}");
            }
            c2.answered.fetch_add(1, Ordering::Relaxed);
            if s.final_sample {
                d2.store(true, Ordering::Release);
            }
        })
        .wait()
        .map_err(hil::HilError::zenoh)?;
    // Declared before this controller's own token: the bench's is already there (history).
    let mut bench = if a.exit_with_bench {
        Some(hil::BenchWatch::declare(&session, &keys)?)
    } else {
        None
    };
    let plant_alive = session
        .liveliness()
        .declare_subscriber(keys.alive_plant.clone())
        .history(true)
        .wait()
        .map_err(hil::HilError::zenoh)?;
    let _token = session
        .liveliness()
        .declare_token(keys.alive_controller.clone())
        .wait()
        .map_err(hil::HilError::zenoh)?;
    eprintln!(
        "tidebench-controller: `{}` on {}, waiting for samples",
        spec.name, keys.prefix
    );

    let mut status_seq = 0u64;
    let mut send_status = |peer_missing: bool| {
        let st = Status {
            watchdog_tripped: false,
            safe_state: false,
            peer_missing,
            fault_injected: false,
            source: Source::Controller,
            seq: status_seq,
            sent_ns: clock.now_ns(),
            last_seq_seen: counters.last_seq.load(Ordering::Relaxed),
            malformed: SAMPLES_IN.count().min(u32::MAX as u64) as u32,
            stale: (counters.stale.load(Ordering::Relaxed)
                + counters.duplicates.load(Ordering::Relaxed))
            .min(u32::MAX as u64) as u32,
            late: 0,
            gaps: counters.gaps.load(Ordering::Relaxed).min(u32::MAX as u64) as u32,
        };
        status_seq += 1;
        let mut b = [0u8; Status::LEN];
        st.encode(&mut b);
        let _ = status_pub
            .put(&b[..])
            .attachment(&status_identity[..])
            .wait();
    };
    let h_ns = (sc.file.scenario.control_period_s.get_ref() * 1e9) as u64;
    let sample_timeout_ns = h_ns.saturating_mul(a.watchdog_periods.max(1) as u64);
    let started = Instant::now();
    let mut plant_seen = false;
    // Since when the plant is missing (token gone), if it is.
    let mut lost_since: Option<Instant> = None;
    let mut quiet = false;
    let mut next_status = Instant::now();
    loop {
        if done.load(Ordering::Acquire) {
            eprintln!("tidebench-controller: final sample answered");
            break;
        }
        if let Some(w) = bench.as_mut() {
            let st = w.poll();
            let never = st == hil::BenchState::NotSeen
                && started.elapsed().as_secs_f64() > a.startup_timeout_s;
            if st == hil::BenchState::Gone || never {
                // Under the lock: a callback running now finishes its answer, none starts after.
                {
                    let _held = state.lock();
                    stopped.store(true, Ordering::Release);
                }
                if done.load(Ordering::Acquire) {
                    eprintln!("tidebench-controller: final sample answered");
                    break;
                }
                eprintln!(
                    "tidebench-controller: the bench's liveliness token `{}` {}: no further commands, stopping",
                    w.key(),
                    if never {
                        format!("did not appear within {} s", a.startup_timeout_s)
                    } else {
                        "is gone".to_string()
                    }
                );
                drop(samples_sub);
                send_status(true);
                let _ = session.close().wait();
                return Ok(End::BenchGone);
            }
        }
        while let Ok(Some(s)) = plant_alive.try_recv() {
            match s.kind() {
                SampleKind::Put => {
                    if lost_since.take().is_some() {
                        eprintln!("tidebench-controller: a plant is back");
                    }
                    plant_seen = true;
                }
                SampleKind::Delete => {
                    if plant_seen && lost_since.is_none() {
                        eprintln!(
                            "tidebench-controller: the plant's liveliness token is gone; holding, waiting \
                             up to {} s for it to return",
                            a.plant_lost_timeout_s
                        );
                        lost_since = Some(Instant::now());
                        send_status(true);
                    }
                }
            }
        }
        if let Some(t) = lost_since {
            if t.elapsed().as_secs_f64() > a.plant_lost_timeout_s {
                eprintln!("tidebench-controller: the plant did not return, stopping");
                send_status(true);
                return Ok(End::Done);
            }
        }
        let last = counters.last_sample_ns.load(Ordering::Relaxed);
        let silent = last != 0 && clock.now_ns().saturating_sub(last) > sample_timeout_ns;
        if silent != quiet {
            quiet = silent;
            eprintln!(
                "tidebench-controller: {}",
                if silent {
                    "no sample for the watchdog's periods: plant missing"
                } else {
                    "samples again"
                }
            );
            send_status(silent || lost_since.is_some());
        }
        if !plant_seen && started.elapsed().as_secs_f64() > a.startup_timeout_s {
            anyhow::bail!(
                "no plant appeared within {} s (liveliness token `{}`)",
                a.startup_timeout_s,
                keys.alive_plant
            );
        }
        if Instant::now() >= next_status {
            send_status(!plant_seen || lost_since.is_some() || quiet);
            next_status += Duration::from_secs(1);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    send_status(false);
    eprintln!(
        "tidebench-controller: answered {} samples; dropped {} refused, {} malformed, {} stale, {} duplicate",
        counters.answered.load(Ordering::Relaxed),
        plants.refused(),
        SAMPLES_IN.count(),
        counters.stale.load(Ordering::Relaxed),
        counters.duplicates.load(Ordering::Relaxed)
    );
    let _ = session.close().wait();
    Ok(End::Done)
}

/// The bare echo: ping payloads straight back, from the receive callback (as z_pong does).
fn pong(cfg: zenoh::Config, keys: &Keys) -> Result<()> {
    let session = hil::open(cfg)?;
    let publisher = hil::control_publisher(&session, keys.pong.clone())?;
    let me =
        hil::auth::Identity::new(hil::auth::Role::Controller, hil::auth::PONG_NAME)?.attachment();
    // only the bench's pings are echoed; anyone else's are counted and refused
    let bench_id = hil::auth::Identity::new(hil::auth::Role::Bench, hil::auth::DEFAULT_NAME)?;
    let benches = hil::auth::SenderFilter::new(bench_id);
    let _sub = session
        .declare_subscriber(keys.ping.clone())
        .callback(move |s| {
            if benches.admit(&s) {
                let _ = publisher
                    .put(s.payload().clone())
                    .attachment(&me[..])
                    .wait();
            }
        })
        .wait()
        .map_err(hil::HilError::zenoh)?;
    let _token = session
        .liveliness()
        .declare_token(keys.alive_controller.clone())
        .wait()
        .map_err(hil::HilError::zenoh)?;
    let bench = session
        .liveliness()
        .declare_subscriber(keys.alive_bench.clone())
        .history(true)
        .wait()
        .map_err(hil::HilError::zenoh)?;
    let mut seen = false;
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        match bench.recv_timeout(Duration::from_millis(100)) {
            Ok(Some(s)) if s.kind() == SampleKind::Put => seen = true,
            Ok(Some(_)) if seen => break,
            Ok(_) if !seen && Instant::now() > deadline => break,
            Err(_) => break,
            _ => {}
        }
    }
    let _ = session.close().wait();
    Ok(())
}
