//! Acceptance 5 of issue 3: bad frames into a running controller are counted and dropped with a
//! log line, never answered; a missing peer at start-up is a clear error after a bounded wait.

use crate::common::{command_bytes, exe, repo};
use std::process::Command;
use std::time::{Duration, Instant};
use wire::{SensorSample, Status};
use zenoh::handlers::FifoChannel;
use zenoh::Wait;

fn sample(seq: u64, reset: bool, final_sample: bool) -> SensorSample {
    SensorSample {
        final_sample,
        reset,
        sample_invalid: false,
        seq,
        t_s: seq as f64 * 0.1,
        sent_ns: 1,
        y_cm: 33.5,
        sea_cm: 33.5,
        weir_mm: 0.0,
        yr_cm: 33.5,
        dyr_cm_per_s: 0.0,
        dt_s: 0.1,
        applied_steps: 1000,
    }
}

fn bytes(s: &SensorSample) -> Vec<u8> {
    let mut b = [0u8; SensorSample::LEN];
    s.encode(&mut b);
    b.to_vec()
}

#[test]
fn malformed_samples_are_counted_and_never_answered() {
    let port = hil::free_loopback_port().unwrap();
    let keys = hil::Keys::new("tidebench/badinput");
    let session =
        hil::open(hil::config::loopback(hil::config::Role::Listen, port).unwrap()).unwrap();
    let commands = session
        .declare_subscriber(keys.command.clone())
        .with(FifoChannel::new(64))
        .wait()
        .unwrap();
    let status = session
        .declare_subscriber(keys.status.clone())
        .with(FifoChannel::new(64))
        .wait()
        .unwrap();
    let _plant = session
        .liveliness()
        .declare_token(keys.alive_plant.clone())
        .wait()
        .unwrap();
    let child = Command::new(exe("tidebench-controller"))
        .arg(repo().join("scenarios/paper-sinusoid.toml"))
        .args(["--controller", "PI (Table 3)", "--prefix", &keys.prefix])
        .args(["--port", &port.to_string()])
        .spawn()
        .unwrap();
    let guard = hil::ChildGuard::new("tidebench-controller", child);
    hil::wait_for_token(
        &session,
        &keys.alive_controller,
        "controller",
        Duration::from_secs(10),
    )
    .unwrap();
    let publisher = session
        .declare_publisher(keys.sample.clone())
        .wait()
        .unwrap();
    // This test plays the plant: its samples carry the plant's identity (hil::auth).
    let id = hil::auth::Identity::new(hil::auth::Role::Plant, "plant")
        .unwrap()
        .attachment();
    let mut bad = Vec::new();
    let mut wrong_version = bytes(&sample(0, true, false));
    wrong_version[0] = 2;
    bad.push(wrong_version);
    bad.push(bytes(&sample(0, true, false))[..80].to_vec()); // wrong length
    let mut nan = bytes(&sample(0, true, false));
    nan[28..36].copy_from_slice(&f64::NAN.to_le_bytes()); // y_cm NaN on the wire
    bad.push(nan);
    let mut far = bytes(&sample(0, true, false));
    far[52..60].copy_from_slice(&5000.0f64.to_le_bytes()); // yr_cm out of range
    bad.push(far);
    let mut cmd_kind = bytes(&sample(0, true, false));
    cmd_kind[1] = 2; // a Command's kind on the sample key
    bad.push(cmd_kind);
    for b in &bad {
        publisher.put(b.clone()).attachment(&id[..]).wait().unwrap();
    }
    let good = bytes(&sample(0, true, false));
    publisher
        .put(good.clone())
        .attachment(&id[..])
        .wait()
        .unwrap();
    publisher.put(good).attachment(&id[..]).wait().unwrap(); // duplicate: never answered twice
    publisher
        .put(bytes(&sample(1, false, true)))
        .attachment(&id[..])
        .wait()
        .unwrap();

    let mut answered = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(5);
    while answered.len() < 2 && Instant::now() < deadline {
        if let Ok(Some(s)) = commands.recv_timeout(Duration::from_millis(200)) {
            let c = wire::Command::decode(&s.payload().to_bytes()).unwrap();
            answered.push(c.answers_seq);
        }
    }
    // Nothing else arrives.
    assert!(commands
        .recv_timeout(Duration::from_millis(300))
        .unwrap()
        .is_none());
    assert_eq!(
        answered,
        vec![0, 1],
        "only the good samples are answered, once"
    );
    let mut last = None;
    let deadline = Instant::now() + Duration::from_secs(5);
    while Instant::now() < deadline {
        match status.recv_timeout(Duration::from_millis(200)) {
            Ok(Some(s)) => last = Status::decode(&s.payload().to_bytes()).ok(),
            _ if last.is_some() => break,
            _ => {}
        }
    }
    let st = last.expect("the controller publishes its Status");
    assert_eq!(st.source, wire::Source::Controller);
    assert_eq!(st.malformed, bad.len() as u32, "{st:?}");
    assert_eq!(st.stale, 1, "the duplicate: {st:?}");
    assert_eq!(st.last_seq_seen, 1);
    let exit = guard.finish(Duration::from_secs(5));
    assert!(exit.is_some_and(|e| e.success()), "{exit:?}");
}

#[test]
fn a_missing_controller_is_a_clear_error_after_a_bounded_wait() {
    let out = std::env::temp_dir().join(format!("tidebench-hil-missing-{}", std::process::id()));
    let t0 = Instant::now();
    let o = Command::new(testkit::bin("tidebench"))
        .arg("run")
        .arg(repo().join("scenarios/paper-sinusoid.toml"))
        .args(["--transport", "zenoh", "--controller", "external"])
        .args(["--startup-timeout-s", "2", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    let took = t0.elapsed();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.contains("controller (external)") && err.contains("not seen within 2 s"),
        "{err}"
    );
    assert!(took < Duration::from_secs(30), "{took:?}");
}

#[test]
fn malformed_commands_into_the_plant_are_counted_and_never_applied() {
    let port = hil::free_loopback_port().unwrap();
    let out = std::env::temp_dir().join(format!("tidebench-hil-badcmd-{}", std::process::id()));
    let bench = Command::new(testkit::bin("tidebench"))
        .arg("run")
        .arg(repo().join("scenarios/paper-sinusoid.toml"))
        .args([
            "--transport",
            "zenoh",
            "--controller",
            "external",
            "--only",
            "PI (Table 3)",
        ])
        .args([
            "--port",
            &port.to_string(),
            "--duration-s",
            "3",
            "--out",
            out.to_str().unwrap(),
        ])
        .spawn()
        .unwrap();
    let guard = hil::ChildGuard::new("tidebench", bench);
    let keys = hil::Keys::new(wire::DEFAULT_PREFIX);
    // The plant emulator listens once the bench has started it.
    let session = crate::common::connect_to_plant(port);
    let samples = session
        .declare_subscriber(keys.sample.clone())
        .with(FifoChannel::new(256))
        .wait()
        .unwrap();
    let publisher = session
        .declare_publisher(keys.command.clone())
        .wait()
        .unwrap();
    // This test plays the controller: its commands carry the controller's identity.
    let id = hil::auth::Identity::new(hil::auth::Role::Controller, hil::auth::DEFAULT_NAME)
        .unwrap()
        .attachment();
    let _token = session
        .liveliness()
        .declare_token(keys.alive_controller.clone())
        .wait()
        .unwrap();
    let mut bad_sent = 0u64;
    let mut held = None;
    let deadline = Instant::now() + Duration::from_secs(30);
    while Instant::now() < deadline {
        let Ok(Some(s)) = samples.recv_timeout(Duration::from_millis(500)) else {
            continue;
        };
        let Ok(sample) = SensorSample::decode(&s.payload().to_bytes()) else {
            continue;
        };
        let target = *held.get_or_insert(sample.applied_steps + 5000);
        let mut wrong_version = command_bytes(sample.seq, target + 1);
        wrong_version[0] = 9;
        let short = command_bytes(sample.seq, target + 2)[..60].to_vec();
        let mut nan = command_bytes(sample.seq, target + 3);
        nan[44..52].copy_from_slice(&f64::NAN.to_le_bytes()); // u_unlimited_steps
        let far = command_bytes(sample.seq, 5_000_000_000_000); // beyond +-1e12 steps
        for b in [wrong_version, short, nan, far] {
            publisher.put(b).attachment(&id[..]).wait().unwrap();
            bad_sent += 1;
        }
        publisher
            .put(command_bytes(sample.seq, target))
            .attachment(&id[..])
            .wait()
            .unwrap();
        if sample.final_sample {
            break;
        }
    }
    let exit = guard.finish(Duration::from_secs(20));
    assert!(exit.is_some_and(|e| e.success()), "{exit:?}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let c = &summary["controllers"][0];
    assert_eq!(c["outcome"]["status"], "completed", "{c}");
    assert_eq!(
        c["link"]["malformed_commands"].as_u64(),
        Some(bad_sent),
        "{}",
        c["link"]
    );
    // Only the good command was ever applied.
    let rec = std::fs::read_to_string(out.join(c["recording"].as_str().unwrap())).unwrap();
    let mut lines = rec.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let iu = header.iter().position(|h| *h == "u_steps").unwrap();
    let target = held.unwrap();
    let mut rows = 0;
    for l in lines.filter(|l| !l.starts_with('#')) {
        let u: i64 = l.split(',').nth(iu).unwrap().parse().unwrap();
        assert_eq!(
            u, target,
            "a command other than the good one was applied: {l}"
        );
        rows += 1;
    }
    assert_eq!(rows, 30);
}
