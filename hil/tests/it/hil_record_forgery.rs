//! Issue 13, "who may write the record" (docs/hostile-input.md): a stranger on loopback puts
//! frames on `<prefix>/record` while a run goes, with real processes (`tidebench run
//! --transport zenoh` and its nodes) and a real Zenoh session connected to the plant's router.
//!
//! - forged end records (no identity, the plant's identity without the run's nonce or with
//!   another one, the controller's, and the run's own attachment copied from a real row with a
//!   row count that does not close the run) do not end a real-time run: it runs its full
//!   length and counts each one;
//! - 200 forged rows (the same senders, plus the run's own attachment on replays of old rows and
//!   on rows far ahead) are neither recorded nor scored: the lockstep recording is byte-identical
//!   to the same run without them.

use crate::common::{command_bytes, connect_to_plant, repo};
use bench_rig::transport::record;
use hil::auth::{record_attachment, Identity, Role, RunNonce, PLANT_NAME};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use wire::SensorSample;
use zenoh::handlers::FifoChannel;
use zenoh::Wait;

fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tidebench-forgery-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A running bench: killed and reaped if the test fails first; its stderr read alongside.
struct Bench {
    guard: hil::ChildGuard,
    stderr: std::thread::JoinHandle<String>,
}

impl Bench {
    fn start(out: &Path, port: u16, extra: &[&str]) -> Bench {
        let mut child = Command::new(testkit::bin("tidebench"))
            .arg("run")
            .arg(repo().join("scenarios/paper-sinusoid.toml"))
            .args(["--transport", "zenoh", "--only", "PI (Table 3)"])
            .args(["--port", &port.to_string(), "--out", out.to_str().unwrap()])
            .args(extra)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut pipe = child.stderr.take().unwrap();
        let stderr = std::thread::spawn(move || {
            let mut s = String::new();
            let _ = std::io::Read::read_to_string(&mut pipe, &mut s);
            s
        });
        Bench {
            guard: hil::ChildGuard::new("tidebench", child),
            stderr,
        }
    }

    /// Waits for the bench (at most 60 s, then it is killed): its exit code and stderr.
    fn finish(self) -> (Option<i32>, String) {
        let st = self.guard.finish(Duration::from_secs(60));
        (st.and_then(|s| s.code()), self.stderr.join().unwrap())
    }
}

fn summary(out: &Path) -> serde_json::Value {
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    s["controllers"][0].clone()
}

/// The recording's data rows (not the header, not the `#` lines) and whether it has its end.
fn recording(out: &Path, c: &serde_json::Value) -> (Vec<u8>, usize, bool) {
    let bytes = std::fs::read(out.join(c["recording"].as_str().unwrap())).unwrap();
    let text = String::from_utf8_lossy(&bytes);
    let rows = text.lines().skip(1).filter(|l| !l.starts_with('#')).count();
    let end = bench_rig::recording::readback::check(&out.join(c["recording"].as_str().unwrap()))
        .is_ok_and(|e| matches!(e, bench_rig::recording::readback::Ending::Complete { .. }));
    (bytes, rows, end)
}

fn k_of(row: &[u8]) -> u64 {
    u64::from_le_bytes(row[4..12].try_into().unwrap())
}

/// A forged end record: the run "completed", after `rows` rows (None: the field left out).
fn forged_end(rows: Option<u64>) -> Vec<u8> {
    let mut v = serde_json::json!({
        "outcome": {"status": "completed"},
        "link": {"transport": "zenoh", "forged": true},
    });
    if let Some(r) = rows {
        v["rows"] = r.into();
    }
    record::encode_end(&v.to_string())
}

fn plant() -> Identity {
    Identity::new(Role::Plant, PLANT_NAME).unwrap()
}

type Records =
    zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>;

/// A stranger's session on the run's router, subscribed to the record key.
fn listen_to_records(port: u16) -> (hil::Keys, zenoh::Session, Records) {
    let keys = hil::Keys::new(wire::DEFAULT_PREFIX);
    let session = connect_to_plant(port);
    let records = session
        .declare_subscriber(keys.record.clone())
        .with(FifoChannel::new(4096))
        .wait()
        .unwrap();
    (keys, session, records)
}

#[test]
fn a_forged_end_frame_does_not_end_the_run() {
    let port = hil::free_loopback_port().unwrap();
    let out = out_dir("end");
    let duration_s = 4.0;
    let bench = Bench::start(
        &out,
        port,
        &[
            "--mode",
            "realtime",
            "--duration-s",
            &duration_s.to_string(),
        ],
    );
    let started = Instant::now();
    let (keys, session, records) = listen_to_records(port);
    // The instrument: this session sees the run's rows, and learns their attachment.
    let (seen_k, theirs) = loop {
        let s = records
            .recv_timeout(Duration::from_secs(30))
            .unwrap()
            .expect("no record from the run within 30 s");
        let b = s.payload().to_bytes();
        if b.first() == Some(&record::ROW) && k_of(&b) >= 5 {
            break (k_of(&b), s.attachment().unwrap().to_bytes().to_vec());
        }
    };
    let controller = Identity::new(Role::Controller, hil::auth::DEFAULT_NAME).unwrap();
    let forgeries: Vec<(Option<Vec<u8>>, Vec<u8>)> = vec![
        (None, forged_end(Some(seen_k + 1))),
        (Some(plant().attachment()), forged_end(Some(seen_k + 1))),
        (
            Some(record_attachment(&plant(), RunNonce(0x0bad_f00d))),
            forged_end(Some(seen_k + 1)),
        ),
        (Some(controller.attachment()), forged_end(Some(seen_k + 1))),
        // The run's own attachment, copied: an end that does not close the rows taken.
        (Some(theirs.clone()), forged_end(Some(1))),
        (Some(theirs), forged_end(None)),
    ];
    for (a, b) in &forgeries {
        let put = session.put(keys.record.clone(), b.clone());
        match a {
            Some(a) => put.attachment(&a[..]).wait().unwrap(),
            None => put.wait().unwrap(),
        }
    }
    // The run was still going after the forgeries: rows keep coming.
    let mut after = 0;
    let deadline = Instant::now() + Duration::from_secs(10);
    while after < 3 && Instant::now() < deadline {
        if let Ok(Some(s)) = records.recv_timeout(Duration::from_secs(1)) {
            let b = s.payload().to_bytes();
            if b.first() == Some(&record::ROW) && k_of(&b) > seen_k {
                after += 1;
            }
        }
    }
    assert_eq!(after, 3, "the run's rows stopped after the forgeries");
    let (code, err) = bench.finish();
    let wall = started.elapsed();
    assert_eq!(code, Some(0), "{err}");
    let c = summary(&out);
    let (_, rows, end) = recording(&out, &c);
    let periods = (duration_s / 0.1) as usize;
    assert_eq!(
        rows, periods,
        "the recording was cut: {rows} of {periods} rows"
    );
    assert!(end, "the recording has no end record");
    assert_eq!(c["outcome"]["status"], "completed", "{c}");
    assert!(
        c["link"]["forged"].is_null(),
        "the forged link block was taken: {c}"
    );
    assert!(wall.as_secs_f64() >= duration_s, "the run took {wall:?}");
    let link = &c["link"];
    let reasons = &link["foreign_record_reasons"];
    eprintln!(
        "forged end records: {} sent after row {seen_k}, {} refused ({reasons}); {rows} rows recorded in {wall:?}",
        forgeries.len(),
        link["foreign_records"]
    );
    assert_eq!(link["foreign_records"], forgeries.len() as u64, "{link}");
    assert_eq!(reasons["end_records"], forgeries.len() as u64, "{reasons}");
    assert_eq!(reasons["unidentified"], 1, "{reasons}");
    assert_eq!(reasons["not_the_plant"], 1, "{reasons}");
    assert_eq!(reasons["other_run"], 2, "{reasons}");
    assert_eq!(reasons["out_of_sequence"], 2, "{reasons}");
    assert_eq!(link["bad_records"], 0, "{link}");
    assert!(
        err.contains("tidebench: refused 6 foreign frame(s)"),
        "{err}"
    );
    let report = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(
        report.contains("refused 6 foreign frame(s)"),
        "no note in report.html"
    );
}

/// What one lockstep run with this test as its controller left behind.
struct Run {
    out: PathBuf,
    code: Option<i32>,
    stderr: String,
    forged: Vec<Vec<u8>>,
}

/// A 3 s lockstep run (30 periods) of the paper sinusoid with this test as the external
/// controller ([`answer_samples`]). With `forge`, before it answers sample 10 it puts 200
/// forged rows on the record key (40 from each kind of stranger), each a valid row of the model
/// with a level of 1000 cm, and waits 300 ms for them to arrive.
fn lockstep_run(tag: &str, forge: bool) -> Run {
    let port = hil::free_loopback_port().unwrap();
    let out = out_dir(tag);
    let bench = Bench::start(
        &out,
        port,
        &["--controller", "external", "--duration-s", "3"],
    );
    let (keys, session, records) = listen_to_records(port);
    let mut forged = Vec::new();
    answer_samples(&session, &keys, |seq| {
        if forge && seq == 10 && forged.is_empty() {
            forged = forge_rows(&session, &keys, &records);
            std::thread::sleep(Duration::from_millis(300));
        }
    });
    let (code, stderr) = bench.finish();
    Run {
        out,
        code,
        stderr,
        forged,
    }
}

/// Plays the controller on `session` until the final sample (at most 30 s): declares its token,
/// answers every sample with the same target (the first sample's applied steps + 5000), calling
/// `before(seq)` before each answer.
fn answer_samples(session: &zenoh::Session, keys: &hil::Keys, mut before: impl FnMut(u64)) {
    let c = crate::common::play_controller(session, keys);
    let (samples, commands, me) = (&c.samples, &c.commands, &c.me);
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
        before(sample.seq);
        commands
            .put(command_bytes(sample.seq, target))
            .attachment(&me[..])
            .wait()
            .unwrap();
        if sample.final_sample {
            return;
        }
    }
    panic!("no final sample within 30 s");
}

/// Puts the 200 forged rows; returns their payloads. The template is the newest real row this
/// session has seen (rows 0 to 9 are out by the time sample 10 is).
fn forge_rows(
    session: &zenoh::Session,
    keys: &hil::Keys,
    records: &zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
) -> Vec<Vec<u8>> {
    let mut template = None;
    while let Ok(Some(s)) = records.recv_timeout(Duration::from_millis(200)) {
        let b = s.payload().to_bytes().to_vec();
        if b.first() == Some(&record::ROW) {
            template = Some((b, s.attachment().unwrap().to_bytes().to_vec()));
        }
    }
    let (row, theirs) = template.expect("no real row seen before sample 10");
    assert_eq!(k_of(&row), 9, "the newest row before sample 10 is row 9");
    let controller = Identity::new(Role::Controller, hil::auth::DEFAULT_NAME).unwrap();
    let run = hil::auth::parse_record_attachment(&theirs)
        .unwrap()
        .1
        .expect("the run's rows carry its nonce");
    type Forger = (Option<Vec<u8>>, fn(u64) -> u64);
    let senders: [Forger; 5] = [
        (None, |i| 10 + i),
        (Some(plant().attachment()), |i| 10 + i),
        (
            Some(record_attachment(&plant(), RunNonce(run.0 ^ 0xffff))),
            |i| 10 + i,
        ),
        (Some(record_attachment(&controller, run)), |i| 10 + i),
        // The run's own attachment, copied: replays of rows already taken, and rows far ahead.
        (Some(theirs), |i| if i < 20 { i % 8 } else { 1000 + i }),
    ];
    let mut sent = Vec::new();
    for (who, k) in &senders {
        for i in 0..40 {
            let mut b = row.clone();
            b[4..12].copy_from_slice(&k(i).to_le_bytes());
            // y_cm, the measured level: 1000 cm, an error the ITSE cannot miss.
            b[36..44].copy_from_slice(&1000.0f64.to_le_bytes());
            let put = session.put(keys.record.clone(), b.clone());
            match who {
                Some(a) => put.attachment(&a[..]).wait().unwrap(),
                None => put.wait().unwrap(),
            }
            sent.push(b);
        }
    }
    sent
}

#[test]
fn two_hundred_forged_rows_are_neither_recorded_nor_scored() {
    let calm = lockstep_run("calm", false);
    assert_eq!(calm.code, Some(0), "{}", calm.stderr);
    let forged = lockstep_run("forged", true);
    assert_eq!(forged.code, Some(0), "{}", forged.stderr);
    assert_eq!(forged.forged.len(), 200);
    // The instrument: each forged row is a valid row of the model, with the level forged, which
    // a bench that took it would have recorded and scored.
    let sc = bench_rig::scenario::load(&repo().join("scenarios/paper-sinusoid.toml")).unwrap();
    let plant = bench_rig::summary::plant_for(&sc, None).unwrap();
    let mut sensors = vec![0.0; plant.sensors().len()];
    let mut truth = vec![0.0; plant.truth_channels().len()];
    for b in &forged.forged {
        let r = record::decode_row(b, &mut sensors, &mut truth, |_| "x").unwrap();
        assert_eq!(r.y_cm, 1000.0);
    }

    let (a, b) = (summary(&calm.out), summary(&forged.out));
    let (ra, rows_a, end_a) = recording(&calm.out, &a);
    let (rb, rows_b, end_b) = recording(&forged.out, &b);
    assert_eq!((rows_a, end_a), (30, true));
    assert_eq!((rows_b, end_b), (30, true), "forged rows were recorded");
    assert!(
        ra == rb,
        "the forged run's recording differs from the calm one"
    );
    assert_eq!(a["digest"], b["digest"]);
    assert_eq!(a["metrics"], b["metrics"]);
    assert_eq!(b["outcome"]["status"], "completed", "{b}");
    let link = &b["link"];
    let reasons = &link["foreign_record_reasons"];
    eprintln!(
        "forged rows: 200 sent, {} refused ({reasons}); ITSE {} with them, {} without",
        link["foreign_records"], b["metrics"]["itse_cm2_s2"], a["metrics"]["itse_cm2_s2"]
    );
    assert_eq!(a["link"]["foreign_records"], 0, "{}", a["link"]);
    assert_eq!(link["foreign_records"], 200, "{link}");
    assert_eq!(reasons["unidentified"], 40, "{reasons}");
    assert_eq!(reasons["not_the_plant"], 40, "{reasons}");
    assert_eq!(reasons["other_run"], 80, "{reasons}");
    assert_eq!(reasons["out_of_sequence"], 40, "{reasons}");
    assert_eq!(reasons["end_records"], 0, "{reasons}");
    assert_eq!(link["bad_records"], 0, "{link}");
    assert!(
        forged
            .stderr
            .contains("tidebench: refused 200 foreign frame(s)"),
        "{}",
        forged.stderr
    );
}

/// A valid row 0 of the paper sinusoid's model with a measured level of 1000 cm.
fn forged_row_0() -> Vec<u8> {
    let sc = bench_rig::scenario::load(&repo().join("scenarios/paper-sinusoid.toml")).unwrap();
    let plant = bench_rig::summary::plant_for(&sc, None).unwrap();
    let sensors = vec![1000.0; plant.sensors().len()];
    let truth = vec![1000.0; plant.truth_channels().len()];
    let row = bench_rig::row::Row {
        k: 0,
        t: wire::Seconds(0.0),
        reference: controller::RefSample {
            y_cm: 0.0,
            dy_cm_per_s: 0.0,
        },
        y_cm: 1000.0,
        out: controller::ControlOutput {
            u: wire::Steps(0),
            u_unlimited: 0.0,
            saturated: false,
            sample_valid: true,
            f_hat_cm_per_s: 0.0,
            dy_hat_cm_per_s: 0.0,
        },
        sensors: &sensors,
        truth: &truth,
        health: plant_emulator::Health::Ok,
        at_end_stop: false,
        fault_active: 0,
        fault_effect: 0,
    };
    let mut b = vec![0; record::len(sensors.len(), truth.len())];
    record::encode_row(&row, &mut b);
    b
}

#[test]
fn a_plant_started_by_hand_with_the_runs_nonce_is_the_only_writer_of_the_record() {
    let port = hil::free_loopback_port().unwrap();
    let out = out_dir("external");
    let run = RunNonce::random().to_string();
    let plant_proc = Command::new(testkit::bin("tidebench-plant"))
        .arg(repo().join("scenarios/paper-sinusoid.toml"))
        .args(["--port", &port.to_string(), "--duration-s", "3"])
        .args(["--run-nonce", &run])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let plant_proc = hil::ChildGuard::new("tidebench-plant", plant_proc);
    assert!(hil::wait_for_port(port, Duration::from_secs(20)));
    let bench = Bench::start(
        &out,
        port,
        &[
            "--plant",
            "external",
            "--controller",
            "external",
            "--run-nonce",
            &run,
            "--duration-s",
            "3",
        ],
    );
    let keys = hil::Keys::new(wire::DEFAULT_PREFIX);
    let session = connect_to_plant(port);
    // The bench's token is declared after its record subscriber: once it is seen, frames put
    // on the record key reach the bench. The run starts only when this test's controller token
    // appears, so these are the first frames the bench sees: without the nonce given to it, a
    // forged row 0 would be the one it pins.
    hil::wait_for_token(
        &session,
        &keys.alive_bench,
        "bench",
        Duration::from_secs(20),
    )
    .unwrap();
    let row0 = forged_row_0();
    let another_plant = record_attachment(&plant(), RunNonce(0x0bad_f00d));
    let forgeries = [
        (another_plant.clone(), row0.clone()),
        (plant().attachment(), row0),
        (another_plant, forged_end(Some(0))),
    ];
    for (a, b) in &forgeries {
        session
            .put(keys.record.clone(), b.clone())
            .attachment(&a[..])
            .wait()
            .unwrap();
    }
    std::thread::sleep(Duration::from_millis(300));
    answer_samples(&session, &keys, |_| {});
    let (code, err) = bench.finish();
    assert_eq!(code, Some(0), "{err}");
    let exit = plant_proc.finish(Duration::from_secs(15));
    assert!(exit.is_some_and(|e| e.success()), "the plant: {exit:?}");
    let c = summary(&out);
    let (_, rows, end) = recording(&out, &c);
    assert_eq!((rows, end), (30, true), "{c}");
    assert_eq!(c["outcome"]["status"], "completed", "{c}");
    let reasons = &c["link"]["foreign_record_reasons"];
    assert_eq!(c["link"]["foreign_records"], 3, "{}", c["link"]);
    assert_eq!(reasons["other_run"], 3, "{reasons}");
    assert_eq!(reasons["end_records"], 1, "{reasons}");
}
