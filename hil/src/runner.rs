//! The `tidebench` CLI's Zenoh side (the CLI calls it for `--transport zenoh`): running one
//! controller of a scenario over Zenoh with the node binaries `tidebench-plant` and
//! `tidebench-controller`, and `tidebench latency`.
//!
//! The nodes die with the bench. Each node runs in its own process group (a terminal's Ctrl-C
//! reaches only the bench, not the nodes behind its back) and is started with
//! `--exit-with-bench`: it watches the bench's liveliness token `<prefix>/alive/bench` and ends
//! by itself when the token goes, the plant in its safe state ([`crate::BenchWatch`], within
//! [`crate::BENCH_LOSS_BOUND`]). So every way the bench can end leaves no node behind: a normal
//! end, an error or a panic (the [`ChildGuard`]s kill and reap them), and SIGKILL, SIGTERM or
//! SIGINT of the bench (its process ends, its Zenoh session closes, its token goes; the bench
//! installs no signal handler, the nodes' watch is what ends them).

use crate::args::{FidelityArg, HilArgs, LatencyArgs, ModeArg, Side};
use crate::auth::{Identity, Role, RunNonce, PLANT_NAME};
use crate::latency::{write_interval_log, LatencyHist};
use crate::record_gate::{RecordFrame, RecordGate};
use crate::{ChildGuard, Keys, MonoClock};
use anyhow::{bail, Context, Result};
use bench_rig::run::{ControllerRun, Outcome, Row, RowSink, RunError, Scoring};
use bench_rig::scenario::{ControllerSpec, Scenario};
use bench_rig::transport::record;
use plant_emulator::Plant;
use std::path::{Path, PathBuf};
use std::process::{Command as Proc, Stdio};
use std::time::{Duration, Instant};
use zenoh::handlers::FifoChannel;
use zenoh::Wait;

/// A node binary next to the running `tidebench` (cargo puts every binary of a workspace in
/// one target folder, `cargo install` in one bin folder).
pub(crate) fn sibling(name: &str) -> Result<PathBuf> {
    let me = std::env::current_exe().context("locating tidebench")?;
    let p = me.with_file_name(name);
    if !p.is_file() {
        bail!(
            "{} not found next to {} (build the node binaries: cargo build --release -p hil --bins)",
            name,
            me.display()
        );
    }
    Ok(p)
}

/// The command that starts node binary `name` for the bench: found next to `tidebench`, stdin
/// closed, in a process group of its own (`process_group(0)`: signals for the bench's group,
/// such as a terminal's Ctrl-C, do not reach it; the bench ends it, or it ends itself when the
/// bench's liveliness goes).
pub(crate) fn node_command(name: &str) -> Result<Proc> {
    use std::os::unix::process::CommandExt;
    let mut c = Proc::new(sibling(name)?);
    c.stdin(Stdio::null()).process_group(0);
    Ok(c)
}

fn spawn(name: &str, args: &[String]) -> Result<ChildGuard> {
    let child = node_command(name)?
        .args(args)
        .spawn()
        .with_context(|| format!("starting {name}"))?;
    tracing::info!(node = name, pid = child.id(), args = ?args, "node started");
    Ok(ChildGuard::new(name, child))
}

fn setup(e: impl std::fmt::Display) -> RunError {
    RunError::Setup(e.to_string())
}

/// Runs one controller of `sc` over Zenoh and scores it exactly as the in-process run does.
/// `progress(done, total)` is called every 10 periods.
pub fn run_one(
    a: &HilArgs,
    fidelity: Option<FidelityArg>,
    sc: &Scenario,
    plant: &Plant,
    spec: &ControllerSpec,
    out_dir: &Path,
    progress: &dyn Fn(usize, usize),
) -> Result<ControllerRun, RunError> {
    run_one_inner(a, fidelity, sc, plant, spec, out_dir, progress)
        .map_err(|e| setup(format!("{e:#}")))
}

fn run_one_inner(
    a: &HilArgs,
    fidelity: Option<FidelityArg>,
    sc: &Scenario,
    plant: &Plant,
    spec: &ControllerSpec,
    out_dir: &Path,
    progress: &dyn Fn(usize, usize),
) -> Result<ControllerRun> {
    let keys = Keys::new(&a.prefix);
    let port = match a.port {
        Some(p) => p,
        None => crate::free_loopback_port()?,
    };
    let timeout = Duration::from_secs_f64(a.startup_timeout_s);
    let scenario = sc.path.display().to_string();
    let mut common = vec![
        "--prefix".to_string(),
        a.prefix.clone(),
        "--port".into(),
        port.to_string(),
    ];
    if let Some(c) = &a.zenoh_config {
        common.extend(["--zenoh-config".into(), c.display().to_string()]);
    }
    let external_controller = a.controller == Side::External;
    let label = if external_controller {
        "external".to_string()
    } else {
        spec.name.clone()
    };
    let plant_id = Identity::new(Role::Plant, PLANT_NAME)?;
    let mut plant_child = None;
    // This run's nonce: only records carrying it are the run's (crate::record_gate).
    let gate = match (a.run_nonce, a.plant) {
        (Some(run), _) => RecordGate::for_run(&keys.record, plant_id, run),
        (None, Side::Spawned) => RecordGate::for_run(&keys.record, plant_id, RunNonce::random()),
        (None, Side::External) => RecordGate::pin_first(&keys.record, plant_id),
    };
    if a.plant == Side::Spawned {
        let mut args = vec![
            scenario.clone(),
            "--controller".into(),
            label.clone(),
            "--mode".into(),
            match a.mode {
                ModeArg::Lockstep => "lockstep".into(),
                ModeArg::Realtime => "realtime".into(),
            },
            "--startup-timeout-s".into(),
            a.startup_timeout_s.to_string(),
            "--exit-with-bench".into(),
        ];
        if let Some(run) = gate.run() {
            args.extend(["--run-nonce".into(), run.to_string()]);
        }
        if let Some(f) = fidelity {
            args.extend([
                "--fidelity".into(),
                match f {
                    FidelityArg::Reduced => "reduced".into(),
                    FidelityArg::Full => "full".into(),
                },
            ]);
        }
        if let Some(d) = a.duration_s {
            args.extend(["--duration-s".into(), d.to_string()]);
        }
        args.extend(common.iter().cloned());
        plant_child = Some(spawn("tidebench-plant", &args)?);
        if a.zenoh_config.is_none() && !crate::wait_for_port(port, timeout) {
            bail!(
                "the plant emulator did not listen on tcp/127.0.0.1:{port} within {} s",
                timeout.as_secs_f64()
            );
        }
    }
    let cfg = crate::config::choose(
        a.zenoh_config.as_deref(),
        crate::config::Role::Connect,
        port,
    )?;
    let session = crate::open(cfg)?;
    let records = session
        .declare_subscriber(keys.record.clone())
        .with(FifoChannel::new(1 << 16))
        .wait()
        .map_err(crate::HilError::zenoh)?;
    let token = session
        .liveliness()
        .declare_token(keys.alive_bench.clone())
        .wait()
        .map_err(crate::HilError::zenoh)?;
    let mut controller_child = None;
    if !external_controller {
        let mut args = vec![
            scenario.clone(),
            "--controller".into(),
            spec.name.clone(),
            "--exit-with-bench".into(),
        ];
        args.extend(common.iter().cloned());
        controller_child = Some(spawn("tidebench-controller", &args)?);
    } else {
        eprintln!(
            "waiting {} s for an external controller on {} (tcp/127.0.0.1:{port}; it must declare the liveliness token {})",
            timeout.as_secs_f64(),
            keys.prefix,
            keys.alive_controller
        );
    }
    let what_plant = if a.plant == Side::External {
        "plant (external)"
    } else {
        "plant emulator"
    };
    crate::wait_for_token(&session, &keys.alive_plant, what_plant, timeout)?;
    let what_ctrl = if external_controller {
        "controller (external)"
    } else {
        "controller"
    };
    crate::wait_for_token(&session, &keys.alive_controller, what_ctrl, timeout)?;

    let realtime = matches!(a.mode, ModeArg::Realtime);
    let mut scoring = Scoring::create(sc, plant, &label, out_dir, realtime)?;
    let mut rin = RecordIn::new(plant, gate);
    let started = Instant::now();
    // Records stop when the plant stops; allow for the slowest command wait and a real-time run.
    let idle = Duration::from_secs_f64(a.startup_timeout_s.max(5.0) + 10.0);
    let h_s = *sc.file.scenario.control_period_s.get_ref();
    let total_periods = (a
        .duration_s
        .unwrap_or(*sc.file.scenario.duration_s.get_ref())
        / h_s)
        .round() as u64;
    // Only the run's own rows push the deadline on: foreign frames cannot keep a run alive.
    let mut deadline = Instant::now() + idle;
    let (outcome, link) = loop {
        match records.recv_deadline(deadline) {
            Ok(Some(s)) => match rin.take(&s, &mut scoring)? {
                Took::Nothing => {}
                Took::Row(k) => {
                    deadline = Instant::now() + idle;
                    if k % 10 == 0 || k + 1 == total_periods {
                        progress(k as usize + 1, total_periods as usize);
                    }
                }
                Took::End(outcome, link) => {
                    tracing::info!(?outcome, "the plant's end record");
                    break (outcome, Some(link));
                }
            },
            _ => {
                let taken = rin.gate.next_k();
                break (
                    Outcome::LinkFailed {
                        t_s: taken as f64 * h_s,
                        detail: format!(
                            "no record from the plant for {} s after period {taken}",
                            idle.as_secs_f64()
                        ),
                    },
                    None,
                );
            }
        }
    };
    let bench_wall = started.elapsed().as_secs_f64();
    drop(token);
    let mut link = link.unwrap_or(serde_json::json!({"transport": "zenoh"}));
    link["bench_wall_time_s"] = bench_wall.into();
    link["bad_records"] = rin.bad_records.into();
    let foreign = rin.gate.counts();
    link["foreign_records"] = foreign.total().into();
    link["foreign_record_reasons"] = serde_json::to_value(foreign)?;
    if foreign.total() > 0 {
        // One write (the nodes share this stderr): the line stays whole.
        let line = format!(
            "tidebench: refused {} foreign frame(s) on {} ({} end record(s); no identity {}, not the plant {}, another run {}, out of sequence {}): none was recorded, scored or ended the run",
            foreign.total(),
            keys.record,
            foreign.end_records,
            foreign.unidentified,
            foreign.not_the_plant,
            foreign.other_run,
            foreign.out_of_sequence
        );
        eprintln!("{line}");
    }
    // The plant's own loop time is the run's wall time (the bench drains records alongside).
    let wall = link["loop_wall_time_s"].as_f64().unwrap_or(bench_wall);
    if let Some(c) = controller_child {
        link["controller_exit"] = format!("{:?}", c.finish(Duration::from_secs(5))).into();
    }
    if let Some(p) = plant_child {
        link["plant_exit"] = format!("{:?}", p.finish(Duration::from_secs(5))).into();
    }
    let _ = session.close().wait();
    let mut run = scoring.finish(spec, outcome, wall)?;
    if external_controller {
        run.name = label;
        run.kind = "external".into();
    }
    run.link = Some(link);
    Ok(run)
}

/// What one sample on the record key did.
enum Took {
    /// Nothing the run takes: a foreign frame (counted by the gate) or a bad record.
    Nothing,
    /// Row `k` was recorded and scored.
    Row(u64),
    /// The run's end record: its outcome and the plant's link statistics.
    End(Outcome, serde_json::Value),
}

/// Health quantity names met so far, as the `&'static str` a [`Row`] wants: a handful in any
/// run, and bounded ([`Names::MAX`]; later ones read as `unknown`), so frames cannot grow it.
#[derive(Default)]
struct Names(std::cell::RefCell<Vec<&'static str>>);

impl Names {
    const MAX: usize = 32;

    fn intern(&self, s: &str) -> &'static str {
        let mut names = self.0.borrow_mut();
        if let Some(n) = names.iter().copied().find(|n| *n == s) {
            return n;
        }
        if names.len() >= Names::MAX {
            return "unknown";
        }
        let n: &'static str = Box::leak(s.to_string().into_boxed_str());
        names.push(n);
        n
    }
}

/// The bench's side of the record key: the gate, the row buffers, the bad-record count.
struct RecordIn {
    gate: RecordGate,
    sensors: Vec<f64>,
    truth: Vec<f64>,
    names: Names,
    /// Frames from the run's sender that did not decode.
    bad_records: u64,
}

impl RecordIn {
    fn new(plant: &Plant, gate: RecordGate) -> RecordIn {
        RecordIn {
            gate,
            sensors: vec![0.0; plant.sensors().len()],
            truth: vec![0.0; plant.truth_channels().len()],
            names: Names::default(),
            bad_records: 0,
        }
    }

    /// Checks `s` against the run (sender first, before its payload is read; then its place in
    /// the sequence) and, if it is the run's next frame, records and scores it or ends the run.
    fn take(&mut self, s: &zenoh::sample::Sample, scoring: &mut Scoring) -> Result<Took> {
        let b = s.payload().to_bytes();
        let attachment = s.attachment().map(|a| a.to_bytes());
        let is_end = b.first() == Some(&record::END) && b.len() >= 2;
        let Ok(run) = self.gate.sender(attachment.as_deref(), is_end) else {
            return Ok(Took::Nothing);
        };
        if is_end {
            return Ok(self.end(run, &b[2..]));
        }
        let RecordIn {
            gate,
            sensors,
            truth,
            names,
            bad_records,
        } = self;
        let r = match record::decode_row(&b, sensors, truth, |n| names.intern(n)) {
            Ok(r) => r,
            Err(e) => {
                *bad_records += 1;
                eprintln!("drop: record dropped: {e}");
                return Ok(Took::Nothing);
            }
        };
        if gate.sequence(run, RecordFrame::Row { k: r.k }).is_err() {
            return Ok(Took::Nothing);
        }
        scoring.row(&Row {
            k: r.k,
            t: r.t,
            reference: r.reference,
            y_cm: r.y_cm,
            out: r.out,
            sensors,
            truth,
            health: r.health,
            at_end_stop: r.at_end_stop,
            fault_active: r.fault_active,
            fault_effect: r.fault_effect,
        })?;
        Ok(Took::Row(r.k))
    }

    /// An end record's JSON from the run's sender: the end of the run if it closes the rows
    /// taken (its `rows`), otherwise refused.
    fn end(&mut self, run: RunNonce, json: &[u8]) -> Took {
        let v: serde_json::Value = serde_json::from_slice(json)
            .unwrap_or_else(|e| serde_json::json!({"error": e.to_string()}));
        let rows = v["rows"].as_u64();
        if self.gate.sequence(run, RecordFrame::End { rows }).is_err() {
            return Took::Nothing;
        }
        let outcome: Outcome =
            serde_json::from_value(v["outcome"].clone()).unwrap_or(Outcome::LinkFailed {
                t_s: 0.0,
                detail: "unreadable end record".into(),
            });
        Took::End(outcome, v["link"].clone())
    }
}

/// `tidebench latency`.
pub fn latency(a: &LatencyArgs) -> Result<()> {
    let embedded_default = PathBuf::from("embedded:scenarios/paper-sinusoid.toml");
    let scenario = a.scenario.clone().unwrap_or(embedded_default);
    let sc = bench_rig::scenario::load(&scenario).map_err(|e| anyhow::anyhow!("{e}"))?;
    let ctrl_name = match &a.controller {
        Some(n) => n.clone(),
        None => sc
            .file
            .controllers
            .first()
            .map(|c| c.name.clone())
            .context("the scenario has no controller")?,
    };
    let out = a
        .out
        .clone()
        .context("latency: no output folder (the CLI gives its default)")?;
    std::fs::create_dir_all(&out)?;
    let keys = Keys::new(&a.prefix);
    let port = match a.port {
        Some(p) => p,
        None => crate::free_loopback_port()?,
    };
    let session = crate::open(crate::config::loopback(crate::config::Role::Listen, port)?)?;
    let token = session
        .liveliness()
        .declare_token(keys.alive_bench.clone())
        .wait()
        .map_err(crate::HilError::zenoh)?;
    let common = [
        "--prefix".to_string(),
        a.prefix.clone(),
        "--port".into(),
        port.to_string(),
    ];
    let mut pong_args = vec!["--pong".to_string()];
    pong_args.extend(common.iter().cloned());
    // The pong and the controller both declare `alive/controller`: use two prefixes.
    let ctrl_keys = Keys::new(&format!("{}/ctrl", a.prefix));
    let ctrl_args = vec![
        scenario.display().to_string(),
        "--controller".into(),
        ctrl_name.clone(),
        "--prefix".into(),
        ctrl_keys.prefix.clone(),
        "--port".into(),
        port.to_string(),
    ];
    let pong = spawn("tidebench-controller", &pong_args)?;
    let ctrl = spawn("tidebench-controller", &ctrl_args)?;
    let t = Duration::from_secs(10);
    crate::wait_for_token(&session, &keys.alive_controller, "pong process", t)?;
    crate::wait_for_token(&session, &ctrl_keys.alive_controller, "controller", t)?;

    let qos = |k: &str| crate::control_publisher(&session, k.to_string());
    let ping = qos(&keys.ping)?;
    let samples = qos(&ctrl_keys.sample)?;
    // The bench plays the plant here: the controller answers only the plant's identity.
    let plant_id = crate::auth::Identity::new(crate::auth::Role::Plant, "plant")?.attachment();
    let bench_id = crate::auth::Identity::new(crate::auth::Role::Bench, crate::auth::DEFAULT_NAME)?;
    let bench_id = bench_id.attachment();
    // whom this listener trusts: pongs from the echo, commands from the controller it spawned
    let echo = crate::auth::SenderFilter::new(crate::auth::Identity::new(
        crate::auth::Role::Controller,
        crate::auth::PONG_NAME,
    )?);
    let commanders = crate::auth::SenderFilter::new(crate::auth::Identity::new(
        crate::auth::Role::Controller,
        crate::auth::DEFAULT_NAME,
    )?);
    let pongs = session
        .declare_subscriber(keys.pong.clone())
        .with(FifoChannel::new(64))
        .wait()
        .map_err(crate::HilError::zenoh)?;
    let commands = session
        .declare_subscriber(ctrl_keys.command.clone())
        .with(FifoChannel::new(64))
        .wait()
        .map_err(crate::HilError::zenoh)?;
    let clock = MonoClock::new();
    let mut payload = vec![0u8; a.payload_bytes.max(8)];
    let mut sbuf = [0u8; wire::SensorSample::LEN];
    let mut bare = LatencyHist::new();
    let mut through = LatencyHist::new();
    let (mut lost_bare, mut lost_ctrl) = (0u64, 0u64);
    let period = if a.rate_hz > 0.0 {
        Some(Duration::from_secs_f64(1.0 / a.rate_hz))
    } else {
        None
    };
    let wait = Duration::from_millis(500);
    let total = a.warmup + a.samples;
    let mut next = Instant::now();
    let started = Instant::now();
    for i in 0..total {
        let record = i >= a.warmup;
        // Alternate which goes first, so neither always follows the idle sleep.
        let order: [bool; 2] = if i % 2 == 0 {
            [true, false]
        } else {
            [false, true]
        };
        for bare_turn in order {
            if bare_turn {
                // (a) bare ping-pong
                payload[..8].copy_from_slice(&i.to_le_bytes());
                let t0 = clock.now_ns();
                ping.put(&payload[..])
                    .attachment(&bench_id[..])
                    .wait()
                    .map_err(crate::HilError::zenoh)?;
                let until = Instant::now() + wait;
                loop {
                    match pongs.recv_deadline(until) {
                        Ok(Some(s)) if !echo.admit(&s) => {}
                        Ok(Some(s)) => {
                            let b = s.payload().to_bytes();
                            if b.len() >= 8 && b[..8] == i.to_le_bytes() {
                                if record {
                                    bare.record_ns(clock.now_ns() - t0);
                                }
                                break;
                            }
                        }
                        _ => {
                            lost_bare += 1;
                            break;
                        }
                    }
                }
            } else {
                // (b) a SensorSample through the real controller
                let s = wire::SensorSample {
                    final_sample: false,
                    reset: i == 0,
                    sample_invalid: false,
                    seq: i,
                    t_s: i as f64 * 0.1,
                    sent_ns: clock.now_ns(),
                    y_cm: 33.5,
                    sea_cm: 33.5,
                    weir_mm: 0.0,
                    yr_cm: 33.5,
                    dyr_cm_per_s: 0.0,
                    dt_s: 0.1,
                    applied_steps: 0,
                };
                s.encode(&mut sbuf);
                samples
                    .put(&sbuf[..])
                    .attachment(&plant_id[..])
                    .wait()
                    .map_err(crate::HilError::zenoh)?;
                let until = Instant::now() + wait;
                loop {
                    match commands.recv_deadline(until) {
                        Ok(Some(smp)) if !commanders.admit(&smp) => {}
                        Ok(Some(smp)) => {
                            if let Ok(c) = wire::Command::decode(&smp.payload().to_bytes()) {
                                if c.answers_seq == i {
                                    if record {
                                        through.record_ns(clock.now_ns() - c.echo_sent_ns);
                                    }
                                    break;
                                }
                            }
                        }
                        _ => {
                            lost_ctrl += 1;
                            break;
                        }
                    }
                }
            }
        }
        if let Some(p) = period {
            next += p;
            let now = Instant::now();
            if next > now {
                std::thread::sleep(next - now);
            } else {
                next = now;
            }
        }
    }
    let dur = started.elapsed();
    let (b, c) = (bare.summary(), through.summary());
    let ratio = |x: f64, y: f64| if y > 0.0 { x / y } else { f64::NAN };
    let mut report = serde_json::json!({
        "machine": machine(),
        "rate_hz": a.rate_hz,
        "samples": a.samples,
        "warmup": a.warmup,
        "payload_bytes": payload.len(),
        "controller": ctrl_name,
        "bare_ping_pong": b,
        "controller_round_trip": c,
        "lost_bare": lost_bare,
        "lost_controller": lost_ctrl,
        "foreign_pongs": echo.refused(),
        "foreign_commands": commanders.refused(),
        "ratio_p50": ratio(c.p50_us, b.p50_us),
        "ratio_p99": ratio(c.p99_us, b.p99_us),
        "histograms": "latency.hlog",
        "percentile_plot": "latency-percentiles.svg",
    });
    println!(
        "{:<26} {:>9} {:>9} {:>9} {:>9} {:>9}   [us]",
        "round trip", "p50", "p90", "p99", "p99.9", "max"
    );
    for (n, p) in [("bare zenoh ping-pong", b), ("through the controller", c)] {
        println!(
            "{n:<26} {:>9.1} {:>9.1} {:>9.1} {:>9.1} {:>9.1}",
            p.p50_us, p.p90_us, p.p99_us, p.p999_us, p.max_us
        );
    }
    println!(
        "ratio controller/bare: p50 {:.2}, p99 {:.2} ({} samples each at {} Hz, lost {lost_bare}/{lost_ctrl})",
        ratio(c.p50_us, b.p50_us),
        ratio(c.p99_us, b.p99_us),
        a.samples,
        a.rate_hz
    );
    drop(token);
    pong.finish(Duration::from_secs(3));
    drop(ctrl);
    let _ = session.close().wait();
    write_interval_log(
        &out.join("latency.hlog"),
        &[
            ("bare_ping_pong", &bare, dur),
            ("controller_round_trip", &through, dur),
        ],
    )?;
    let hists = [
        ("bare ping-pong", &bare),
        ("through the controller", &through),
    ];
    let (svg, _) = crate::latency_plot::write(&out.join("latency-percentiles"), &hists)?;
    println!("  wrote {} (and .png)", svg.display());
    if let Some(ls) = &a.lockstep {
        let lock = lockstep_cost(ls, &out)?;
        report["lockstep"] = lock;
    }
    std::fs::write(
        out.join("latency.json"),
        serde_json::to_string_pretty(&report)? + "\n",
    )?;
    println!("  wrote {}", out.join("latency.json").display());
    Ok(())
}

/// Runs a scenario in lockstep over Zenoh (one controller: the first) and reports its cost per
/// period against a back-to-back bare ping-pong measured just before, in this same invocation.
fn lockstep_cost(scenario: &Path, out: &Path) -> Result<serde_json::Value> {
    let exe = std::env::current_exe()?;
    let b2b = out.join("back-to-back");
    let st = Proc::new(&exe)
        .args(["latency", "--rate-hz", "0", "--samples", "5000", "--out"])
        .arg(&b2b)
        .stdout(Stdio::null())
        .status()?;
    anyhow::ensure!(st.success(), "back-to-back ping-pong failed");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(b2b.join("latency.json"))?)?;
    let bare_mean = v["bare_ping_pong"]["mean_us"].as_f64().unwrap_or(f64::NAN);
    let bare_p50 = v["bare_ping_pong"]["p50_us"].as_f64().unwrap_or(f64::NAN);
    let run_dir = out.join("lockstep");
    let st = Proc::new(&exe)
        .arg("run")
        .arg(scenario)
        .args(["--transport", "zenoh", "--out"])
        .arg(&run_dir)
        .stdout(Stdio::null())
        .status()?;
    anyhow::ensure!(
        st.code().is_some_and(|c| c == 0 || c == 1),
        "lockstep run failed"
    );
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(run_dir.join("summary.json"))?)?;
    let mut rows = Vec::new();
    for c in s["controllers"].as_array().into_iter().flatten() {
        let per = c["link"]["wall_time_per_period_us"]
            .as_f64()
            .unwrap_or(f64::NAN);
        println!(
            "lockstep over zenoh, {}: {per:.1} us per period = {:.2}x the bare mean round trip ({bare_mean:.1} us; p50 {bare_p50:.1} us), real-time factor {:.0}x",
            c["name"].as_str().unwrap_or("?"),
            per / bare_mean,
            c["real_time_factor"].as_f64().unwrap_or(f64::NAN)
        );
        rows.push(serde_json::json!({
            "controller": c["name"], "wall_time_per_period_us": per,
            "ratio_to_bare_mean": per / bare_mean, "ratio_to_bare_p50": per / bare_p50,
            "real_time_factor": c["real_time_factor"], "digest": c["digest"],
        }));
    }
    Ok(serde_json::json!({
        "bare_back_to_back_mean_us": bare_mean, "bare_back_to_back_p50_us": bare_p50,
        "controllers": rows,
    }))
}

fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let n = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(0);
    format!("{cpu}, {n} cores")
}
