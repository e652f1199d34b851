//! Issue 6, "Watchdogs and safe state": real processes on loopback, real time.
//!
//! - The controller is SIGKILLed mid-run: the plant emulator's watchdog reaches its safe state
//!   within the configured number of control periods and says so on its status channel; a
//!   restarted controller (a new process, its counters at 0) takes over without a plant restart,
//!   and the plant's recording shows the gap (rows flagged `held` / `tripped`).
//! - The plant is SIGKILLed mid-run: the controller holds, flags the plant missing, and answers a
//!   restarted plant without a restart of its own.
//!
//! Waits are bounded; nothing here asserts on speed. Run with
//! `cargo test --release -p bench-rig --test hil_watchdog`.

use crate::common::{exe, repo};
use bench_rig::recording::readback::{self, Ending};
use hil::ChildGuard;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use wire::{Source, Status};
use zenoh::handlers::FifoChannel;
use zenoh::Wait;

/// Control period of these runs, s.
const H_S: f64 = 0.05;
/// Watchdog timeout, control periods.
const WATCHDOG_PERIODS: u32 = 6;

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tidebench-wd-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The paper scenario with a 50 ms control period and an absolute model path.
fn scenario(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(repo().join("scenarios/paper-sinusoid.toml"))
        .unwrap()
        .replace(
            "../models/padova-flume.toml",
            repo().join("models/padova-flume.toml").to_str().unwrap(),
        )
        .replace(
            "control_period_s = 0.1",
            &format!("control_period_s = {H_S}"),
        );
    assert!(text.contains(&format!("control_period_s = {H_S}")));
    let p = dir.join("scenario.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn plant(sc: &Path, port: u16, prefix: &str, duration_s: f64, extra: &[&str]) -> ChildGuard {
    let child = Command::new(exe("tidebench-plant"))
        .arg(sc)
        .args(["--mode", "realtime", "--no-bench", "--prefix", prefix])
        .args(["--port", &port.to_string()])
        .args(["--duration-s", &duration_s.to_string()])
        .args(["--watchdog-periods", &WATCHDOG_PERIODS.to_string()])
        .args(["--startup-timeout-s", "30"])
        .args(extra)
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    assert!(
        hil::wait_for_port(port, Duration::from_secs(30)),
        "plant port"
    );
    ChildGuard::new("tidebench-plant", child)
}

fn controller(sc: &Path, port: u16, prefix: &str) -> ChildGuard {
    let child = Command::new(exe("tidebench-controller"))
        .arg(sc)
        .args(["--controller", "PI (Table 3)", "--prefix", prefix])
        .args(["--port", &port.to_string()])
        .args(["--watchdog-periods", &WATCHDOG_PERIODS.to_string()])
        .args(["--plant-lost-timeout-s", "30"])
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    ChildGuard::new("tidebench-controller", child)
}

type Statuses =
    zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>;

/// Waits (at most `timeout`) for a Status from `source` that satisfies `pred`.
fn wait_status(
    sub: &Statuses,
    source: Source,
    timeout: Duration,
    what: &str,
    pred: impl Fn(&Status) -> bool,
) -> Status {
    let deadline = Instant::now() + timeout;
    while let Ok(Some(s)) = sub.recv_deadline(deadline) {
        if let Ok(st) = Status::decode(&s.payload().to_bytes()) {
            if st.source == source && pred(&st) {
                return st;
            }
        }
    }
    panic!("no {source:?} status with {what} within {timeout:?}");
}

/// A recording's rows as (seq, u_steps, sample_valid, watchdog label, crest travel mm).
fn rows(path: &Path) -> Vec<(u64, i64, u8, String, f64)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| {
        header
            .iter()
            .position(|h| *h == n)
            .unwrap_or_else(|| panic!("no column {n} in {header:?}"))
    };
    let (iseq, iu, iv, iw, itr) = (
        col("seq"),
        col("u_steps"),
        col("sample_valid"),
        col("watchdog"),
        col("true_crest_travel_mm"),
    );
    lines
        .filter(|l| !l.starts_with('#'))
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            (
                c[iseq].parse().unwrap(),
                c[iu].parse().unwrap(),
                c[iv].parse().unwrap(),
                c[iw].to_string(),
                c[itr].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn sigkill_of_the_controller_trips_the_plant_watchdog_and_a_restarted_controller_resumes() {
    let dir = tmp("kill-controller");
    let sc = scenario(&dir);
    let port = hil::free_loopback_port().unwrap();
    let prefix = "tidebench/watchdog-kill";
    let keys = hil::Keys::new(prefix);
    // The safe position: a quarter of the crest travel (0 to 100 mm in the model).
    let loaded = bench_rig::scenario::load(&sc).unwrap();
    let model = bench_rig::summary::plant_for(&loaded, None).unwrap();
    let (lo, hi) = model.travel_limits();
    let safe_mm = (lo.0 as f64 + 0.25 * (hi.0 - lo.0) as f64) / model.steps_per_mm();
    let safe_steps = (safe_mm * model.steps_per_mm()).round() as i64;
    let rec = dir.join("plant-recording.csv");
    let plant = plant(
        &sc,
        port,
        prefix,
        12.0,
        &[
            "--safe-state",
            "move",
            "--safe-travel-mm",
            &safe_mm.to_string(),
            "--recording",
            rec.to_str().unwrap(),
        ],
    );
    let session =
        hil::open(hil::config::loopback(hil::config::Role::Connect, port).unwrap()).unwrap();
    let status = session
        .declare_subscriber(keys.status.clone())
        .with(FifoChannel::new(4096))
        .wait()
        .unwrap();

    let mut first = controller(&sc, port, prefix);
    // Running: two periodic plant statuses, live, the controller present.
    let t = Duration::from_secs(30);
    wait_status(&status, Source::Plant, t, "live, seq >= 2", |s| {
        s.seq >= 2 && !s.watchdog_tripped && !s.peer_missing
    });
    assert!(first.running());
    drop(first); // ChildGuard's drop: Child::kill, SIGKILL on unix, then reaped.
    let tripped = wait_status(&status, Source::Plant, t, "safe state", |s| {
        s.watchdog_tripped && s.safe_state
    });
    assert!(
        tripped.watchdog_tripped && tripped.safe_state,
        "{tripped:?}"
    );

    // Stay down for about 20 periods, so the drive has time to head for the safe position.
    std::thread::sleep(Duration::from_secs(1));
    first = controller(&sc, port, prefix);
    wait_status(&status, Source::Plant, t, "recovered", |s| {
        !s.watchdog_tripped && !s.peer_missing
    });
    let exit = plant.finish(Duration::from_secs(60));
    assert!(exit.is_some_and(|e| e.success()), "plant: {exit:?}");
    let exit = first.finish(Duration::from_secs(20));
    assert!(exit.is_some_and(|e| e.success()), "controller: {exit:?}");

    // The recording is complete and shows the gap.
    let ending = readback::check(&rec).unwrap();
    assert!(matches!(ending, Ending::Complete { .. }), "{ending}");
    let r = rows(&rec);
    assert_eq!(r.len() as f64, (12.0 / H_S).round(), "one row per period");
    assert!(
        r.iter().enumerate().all(|(i, x)| x.0 == i as u64),
        "seq runs without holes"
    );
    let first_tripped = r
        .iter()
        .position(|x| x.3 == "tripped")
        .expect("tripped rows");
    // The last live row before the trip, and the held rows between it and the trip.
    let last_live = r[..first_tripped]
        .iter()
        .rposition(|x| x.3 == "live")
        .expect("live rows before the kill");
    let held = first_tripped - last_live - 1;
    assert!(
        held < WATCHDOG_PERIODS as usize,
        "safe state after {held} held periods, the watchdog allows {WATCHDOG_PERIODS}"
    );
    assert!(r[last_live + 1..first_tripped]
        .iter()
        .all(|x| x.3 == "held"));
    let gap_end = first_tripped
        + r[first_tripped..]
            .iter()
            .position(|x| x.3 == "live")
            .expect("live rows after the restart");
    let gap = &r[first_tripped..gap_end];
    // In the safe state: the safe command, no valid sample answered.
    for x in gap {
        assert_eq!(x.3, "tripped");
        assert_eq!(x.1, safe_steps, "row {}: the safe command", x.0);
        assert_eq!(x.2, 0, "row {}: sample_valid", x.0);
    }
    // The crest really moves towards the safe position: a row's truth is sampled before its
    // command is applied, so compare the first tripped row with the first row after the gap.
    let (a, b) = (r[first_tripped].4, r[gap_end].4);
    assert!(
        (b - safe_mm).abs() < (a - safe_mm).abs() || (b - safe_mm).abs() < 0.01,
        "crest {a} -> {b} mm, safe {safe_mm} mm"
    );
    // After the restart the commands are applied again, to the end of the run.
    let live_after = r[gap_end..].iter().filter(|x| x.3 == "live").count();
    assert!(
        live_after * 2 > r.len() - gap_end,
        "{live_after} of {} rows live after the restart",
        r.len() - gap_end
    );
    assert_eq!(r.last().unwrap().3, "live");
}

#[test]
fn sigkill_of_the_plant_is_ridden_out_by_the_controller_and_a_restarted_plant_is_answered() {
    let dir = tmp("kill-plant");
    let sc = scenario(&dir);
    let port = hil::free_loopback_port().unwrap();
    let prefix = "tidebench/watchdog-plant";
    let keys = hil::Keys::new(prefix);
    let first = plant(&sc, port, prefix, 60.0, &[]);
    let mut ctrl = controller(&sc, port, prefix);
    {
        // Watch the controller's status through the first plant (the router).
        let session =
            hil::open(hil::config::loopback(hil::config::Role::Connect, port).unwrap()).unwrap();
        let status = session
            .declare_subscriber(keys.status.clone())
            .with(FifoChannel::new(4096))
            .wait()
            .unwrap();
        let t = Duration::from_secs(30);
        wait_status(&status, Source::Plant, t, "live, seq >= 2", |s| {
            s.seq >= 2 && !s.watchdog_tripped
        });
        let _ = session.close().wait();
    }
    drop(first); // SIGKILL
    std::thread::sleep(Duration::from_millis(500));
    assert!(
        ctrl.running(),
        "the controller keeps running without its plant"
    );

    let rec = dir.join("second-plant.csv");
    let second = plant(
        &sc,
        port,
        prefix,
        4.0,
        &["--recording", rec.to_str().unwrap()],
    );
    let exit = second.finish(Duration::from_secs(60));
    assert!(exit.is_some_and(|e| e.success()), "second plant: {exit:?}");
    // The controller answered the second plant's final sample and stopped by itself.
    let exit = ctrl.finish(Duration::from_secs(20));
    assert!(exit.is_some_and(|e| e.success()), "controller: {exit:?}");
    let r = rows(&rec);
    let live = r.iter().filter(|x| x.3 == "live").count();
    assert!(
        live * 2 > r.len(),
        "{live} of {} rows of the second plant live",
        r.len()
    );
    assert_eq!(r.last().unwrap().3, "live", "the final sample was answered");
}
