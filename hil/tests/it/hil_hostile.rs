//! Issue 6, hostile input over Zenoh and who may talk to the bench (docs/hostile-input.md):
//!
//! - a flood of malformed, unidentified, duplicated and replayed frames on the command and
//!   sample keys, from another local process (`tidebench-flood`), leaves a lockstep run's recording,
//!   digest and metrics unchanged; the drops are counted and reported;
//! - the plant refuses a command whose sender is not the configured controller (no identity,
//!   another controller's name, the plant's role), counts it, and never applies it.

use crate::common::{command_bytes, exe, repo};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use wire::SensorSample;
use zenoh::Wait;

fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tidebench-hostile-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn bench_cmd(out: &Path, port: u16) -> Command {
    let mut c = Command::new(testkit::bin("tidebench"));
    c.arg("run")
        .arg(repo().join("scenarios/paper-sinusoid.toml"))
        .args(["--transport", "zenoh", "--only", "PI (Table 3)"])
        .args(["--port", &port.to_string(), "--out", out.to_str().unwrap()]);
    c
}

fn summary(out: &Path) -> serde_json::Value {
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    s["controllers"][0].clone()
}

/// The `dropped N refused, M malformed, ...` numbers of the controller's last line.
fn controller_drops(stderr: &str) -> (u64, u64) {
    let line = stderr
        .lines()
        .rev()
        .find(|l| l.starts_with("tidebench-controller: answered"))
        .unwrap_or_else(|| panic!("no controller summary line in:\n{stderr}"));
    let num = |word: &str| -> u64 {
        let before = &line[..line.find(word).unwrap()];
        before
            .trim_end()
            .rsplit(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    (num(" refused"), num(" malformed"))
}

#[test]
fn a_flood_of_hostile_frames_leaves_the_lockstep_result_unchanged() {
    // The run without a flood.
    let calm = out_dir("calm");
    let o = bench_cmd(&calm, hil::free_loopback_port().unwrap())
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let a = summary(&calm);

    // The same run while tidebench-flood hammers the keys.
    let port = hil::free_loopback_port().unwrap();
    let flooded = out_dir("flooded");
    let bench = bench_cmd(&flooded, port)
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let flood = Command::new(exe("tidebench-flood"))
        .args(["--port", &port.to_string(), "--rate-hz", "20000"])
        .args(["--duration-s", "120", "--seed", "7"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let flood = hil::ChildGuard::new("tidebench-flood", flood);
    let o = bench.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(0), "{err}");
    // The flood stops when the plant's token goes (bounded: it is killed after 20 s).
    let exit = flood.finish(Duration::from_secs(20));
    let b = summary(&flooded);

    assert_eq!(b["outcome"]["status"], "completed", "{b}");
    let file = a["recording"].as_str().unwrap();
    let ra = std::fs::read(calm.join(file)).unwrap();
    let rb = std::fs::read(flooded.join(file)).unwrap();
    assert!(ra == rb, "the flooded run's recording differs");
    assert_eq!(a["digest"], b["digest"]);
    assert_eq!(a["metrics"], b["metrics"]);

    let link = &b["link"];
    let plant_refused = link["refused_commands"].as_u64().unwrap();
    let plant_malformed = link["malformed_commands"].as_u64().unwrap();
    let (ctrl_refused, ctrl_malformed) = controller_drops(&err);
    eprintln!(
        "flood: plant refused {plant_refused} and dropped {plant_malformed} malformed commands; \
         controller refused {ctrl_refused} and dropped {ctrl_malformed} malformed samples; \
         late commands {}, duplicates {}; flood exit {exit:?}",
        link["late_commands"], link["command_seq"]["duplicates"]
    );
    eprintln!(
        "flood: round trip p50/p99 calm {}/{} us, flooded {}/{} us",
        a["link"]["round_trip"]["p50_us"],
        a["link"]["round_trip"]["p99_us"],
        link["round_trip"]["p50_us"],
        link["round_trip"]["p99_us"]
    );
    assert!(plant_refused > 0, "{link}");
    // The flood's forged controller Status frames: refused, never taken for the controller's.
    assert!(link["refused_statuses"].as_u64().unwrap() > 0, "{link}");
    assert_ne!(
        link["controller_status"]["gaps"].as_u64(),
        Some(0xF10D_F10D), // the flood's FORGED_STATUS_GAPS
        "the plant believed a forged Status: {link}"
    );
    assert!(plant_malformed > 0, "{link}");
    assert!(ctrl_refused > 0, "{err}");
    assert!(ctrl_malformed > 0, "{err}");
}

#[test]
fn commands_from_anyone_but_the_configured_controller_are_refused_and_never_applied() {
    use hil::auth::{Identity, Role};
    let port = hil::free_loopback_port().unwrap();
    let out = out_dir("senders");
    let bench = bench_cmd(&out, port)
        .args(["--controller", "external", "--duration-s", "3"])
        .spawn()
        .unwrap();
    let guard = hil::ChildGuard::new("tidebench", bench);
    let keys = hil::Keys::new(wire::DEFAULT_PREFIX);
    let session = crate::common::connect_to_plant(port);
    let c = crate::common::play_controller(&session, &keys);
    let (samples, publisher, me) = (&c.samples, &c.commands, &c.me);
    let strangers = [
        None,
        Some(
            Identity::new(Role::Controller, "rig7")
                .unwrap()
                .attachment(),
        ),
        Some(
            Identity::new(Role::Plant, hil::auth::DEFAULT_NAME)
                .unwrap()
                .attachment(),
        ),
        Some(b"tidebench-id/1 controller".to_vec()),
    ];
    let mut refused_sent = 0u64;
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
        // Well-formed commands for the very sample the plant waits on, each from a stranger,
        // each sent before the controller's own: applying any would show in the recording.
        for (i, who) in strangers.iter().enumerate() {
            let b = command_bytes(sample.seq, target + 1 + i as i64);
            let put = publisher.put(b);
            match who {
                Some(a) => put.attachment(&a[..]).wait().unwrap(),
                None => put.wait().unwrap(),
            }
            refused_sent += 1;
        }
        publisher
            .put(command_bytes(sample.seq, target))
            .attachment(&me[..])
            .wait()
            .unwrap();
        if sample.final_sample {
            break;
        }
    }
    let exit = guard.finish(Duration::from_secs(20));
    assert!(exit.is_some_and(|e| e.success()), "{exit:?}");
    let c = summary(&out);
    assert_eq!(c["outcome"]["status"], "completed", "{c}");
    assert_eq!(
        c["link"]["refused_commands"].as_u64(),
        Some(refused_sent),
        "{}",
        c["link"]
    );
    assert_eq!(c["link"]["malformed_commands"].as_u64(), Some(0));
    let rec = std::fs::read_to_string(out.join(c["recording"].as_str().unwrap())).unwrap();
    let mut lines = rec.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let iu = header.iter().position(|h| *h == "u_steps").unwrap();
    let target = held.unwrap();
    let mut rows = 0;
    for l in lines.filter(|l| !l.starts_with('#')) {
        let u: i64 = l.split(',').nth(iu).unwrap().parse().unwrap();
        assert_eq!(u, target, "a stranger's command was applied: {l}");
        rows += 1;
    }
    assert_eq!(rows, 30);
}
