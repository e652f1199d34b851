//! "Nodes die with the bench": a `tidebench run --transport zenoh --mode realtime` that is
//! killed (SIGKILL, SIGTERM, SIGINT) leaves no `tidebench-plant` or `tidebench-controller`
//! running, and the plant reports its safe state on the way out (docs/hostile-input.md,
//! docs/watchdog.md).
//!
//! The instrument: the bench's children are found in /proc by their parent pid and binary
//! name, and must be running (and the plant's loop live on its status channel) before the
//! kill; a process counts as gone when /proc has no entry for it or it is a zombie (exited,
//! not yet reaped by whoever adopted it). The nodes inherit the bench's stderr pipe, so their
//! messages are read here even after the bench is dead.

use crate::common::{exe, repo, tmp};
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};
use wire::{Source, Status};
use zenoh::handlers::FifoChannel;
use zenoh::Wait;

/// A child process of `parent` running the binary `name` (by its argv\[0\] file name).
fn child_of(parent: u32, name: &str) -> Option<u32> {
    for e in std::fs::read_dir("/proc").ok()?.flatten() {
        let Some(pid) = e.file_name().to_str().and_then(|s| s.parse::<u32>().ok()) else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
            continue;
        };
        // pid (comm) state ppid ...: comm may hold spaces, so split after the last ')'.
        let ppid = stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().nth(1))
            .and_then(|p| p.parse::<u32>().ok());
        if ppid != Some(parent) {
            continue;
        }
        let cmdline = std::fs::read(format!("/proc/{pid}/cmdline")).unwrap_or_default();
        let argv0 = cmdline.split(|b| *b == 0).next().unwrap_or_default();
        if Path::new(std::str::from_utf8(argv0).unwrap_or_default())
            .file_name()
            .is_some_and(|f| f == name)
        {
            return Some(pid);
        }
    }
    None
}

/// Whether `pid` is a running (not exited) process.
fn running(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => !matches!(
            stat.rsplit_once(')')
                .and_then(|(_, rest)| rest.split_whitespace().next()),
            Some("Z") | Some("X") | None
        ),
        Err(_) => false,
    }
}

/// The bench, real time, 10 minutes of PI (Table 3), on `port`; its stderr lines go to the
/// returned channel (from the bench and from the nodes, which inherit the pipe).
fn bench(out: &Path, port: u16) -> (Child, mpsc::Receiver<String>) {
    let mut child = Command::new(exe("tidebench"))
        .arg("run")
        .arg(repo().join("scenarios/paper-sinusoid.toml"))
        .args(["--transport", "zenoh", "--mode", "realtime"])
        .args(["--duration-s", "600", "--only", "PI (Table 3)"])
        .args(["--port", &port.to_string()])
        .arg("--out")
        .arg(out)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting tidebench");
    let err = child.stderr.take().expect("piped stderr");
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(err).lines() {
            let Ok(line) = line else { break };
            eprintln!("  | {line}");
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    (child, rx)
}

/// Kills the bench with `signal` once its run is live, and checks that both nodes end within
/// `hil::BENCH_LOSS_BOUND` and that the plant said it went to its safe state.
fn the_nodes_die_with_the_bench(tag: &str, signal: &str) {
    let out = tmp(&format!("orphans-{tag}"));
    let port = hil::free_loopback_port().unwrap();
    let (mut bench, lines) = bench(&out, port);
    let ppid = bench.id();
    let t = Duration::from_secs(60);

    // The instrument: both nodes are found and running, and the plant's loop is live.
    let deadline = Instant::now() + t;
    let (plant, ctrl) = loop {
        if let (Some(p), Some(c)) = (
            child_of(ppid, "tidebench-plant"),
            child_of(ppid, "tidebench-controller"),
        ) {
            break (p, c);
        }
        assert!(Instant::now() < deadline, "the bench's nodes did not start");
        assert!(
            matches!(bench.try_wait(), Ok(None)),
            "the bench ended early"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    let session =
        hil::open(hil::config::loopback(hil::config::Role::Connect, port).unwrap()).unwrap();
    let keys = hil::Keys::new(wire::DEFAULT_PREFIX);
    let status = session
        .declare_subscriber(keys.status.clone())
        .with(FifoChannel::new(4096))
        .wait()
        .unwrap();
    let live_deadline = Instant::now() + t;
    loop {
        let s = status
            .recv_deadline(live_deadline)
            .ok()
            .flatten()
            .expect("no live plant status within 60 s");
        if let Ok(st) = Status::decode(&s.payload().to_bytes()) {
            if st.source == Source::Plant && st.seq >= 2 && !st.watchdog_tripped {
                break;
            }
        }
    }
    assert!(running(plant), "the plant runs before the kill");
    assert!(running(ctrl), "the controller runs before the kill");
    assert!(matches!(bench.try_wait(), Ok(None)), "the bench runs");
    let before: Vec<String> = lines.try_iter().collect();
    assert!(
        !before
            .iter()
            .any(|l| l.contains("bench's liveliness token")),
        "no node speaks of a lost bench before the kill: {before:?}"
    );

    if signal == "KILL" {
        bench.kill().unwrap();
    } else {
        let st = Command::new("kill")
            .args([&format!("-{signal}"), &ppid.to_string()])
            .status()
            .expect("running kill");
        assert!(st.success(), "kill -{signal}");
    }
    let killed = Instant::now();
    let exit = bench.wait().unwrap();
    assert!(!exit.success(), "the bench was killed: {exit:?}");

    // Both nodes end within the stated bound.
    let bound = hil::BENCH_LOSS_BOUND;
    while (running(plant) || running(ctrl)) && killed.elapsed() < bound {
        std::thread::sleep(Duration::from_millis(10));
    }
    let took = killed.elapsed();
    let (p, c) = (running(plant), running(ctrl));
    if p || c {
        // Do not leave them behind for the next test.
        for pid in [plant, ctrl] {
            let _ = Command::new("kill")
                .args(["-KILL", &pid.to_string()])
                .status();
        }
    }
    assert!(
        !p && !c,
        "after SIG{signal} of the bench, {:?} {bound:?} later: plant running {p}, controller running {c}",
        took
    );
    eprintln!("SIG{signal}: both nodes gone {took:?} after the kill");

    // The plant said so on its status channel and on stderr (the pipe closes when the last
    // node holding it is gone).
    let mut tripped = false;
    while let Ok(Some(s)) = status.try_recv() {
        if let Ok(st) = Status::decode(&s.payload().to_bytes()) {
            tripped |= st.source == Source::Plant && st.watchdog_tripped && st.safe_state;
        }
    }
    let _ = session.close().wait();
    let after: Vec<String> = lines.iter().collect();
    assert!(
        after.iter().any(
            |l| l.starts_with("tidebench-plant: the bench's liveliness token")
                && l.contains("is gone: safe state (hold at")
        ),
        "the plant's safe-state line: {after:?}"
    );
    assert!(
        after.iter().any(
            |l| l.starts_with("tidebench-controller: the bench's liveliness token")
                && l.contains("no further commands")
        ),
        "the controller's stop line: {after:?}"
    );
    assert!(
        tripped,
        "a plant Status with watchdog_tripped and safe_state"
    );
}

#[test]
fn a_sigkilled_bench_leaves_no_node_running_and_the_plant_reports_its_safe_state() {
    the_nodes_die_with_the_bench("kill", "KILL");
}

#[test]
fn a_sigtermed_bench_leaves_no_node_running_and_the_plant_reports_its_safe_state() {
    the_nodes_die_with_the_bench("term", "TERM");
}

#[test]
fn a_sigint_to_the_bench_leaves_no_node_running_and_the_plant_reports_its_safe_state() {
    the_nodes_die_with_the_bench("int", "INT");
}

#[test]
fn nodes_started_with_exit_with_bench_still_end_a_normal_run_with_exit_0() {
    let out = tmp("orphans-normal");
    let (code, _, err) = crate::common::tidebench(&[
        "run",
        repo()
            .join("scenarios/paper-sinusoid.toml")
            .to_str()
            .unwrap(),
        "--transport",
        "zenoh",
        "--only",
        "PI (Table 3)",
        "--duration-s",
        "60",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(code == 0 || code == 1, "exit {code}: {err}");
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let link = &s["controllers"][0]["link"];
    for side in ["plant_exit", "controller_exit"] {
        let e = link[side].as_str().unwrap_or_default();
        assert!(e.contains("unix_wait_status(0)"), "{side}: {e}; {err}");
    }
    assert!(
        !err.contains("bench's liveliness token"),
        "no node thought the bench lost: {err}"
    );
}
