//! Issue 6, "No data lost": the recorder flushes at a bounded interval, a SIGKILLed run leaves a
//! recording that reads back to its last flush and says it was truncated, a full disk stops the
//! run cleanly keeping what was written, an unwritable output folder is an error before the run.
//! Run with `cargo test --release -p bench-rig --test no_data_lost`.

use crate::common::{pi_scenario, repo, tidebench, tmp};
use bench_rig::recording::readback::{self, Ending};
use bench_rig::recording::{Recorder, RecorderOptions};
use controller::{ControlOutput, RefSample};
use plant_emulator::Health;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use wire::{Seconds, Steps};

fn model() -> plant_emulator::Plant {
    plant_emulator::load_model(&repo().join("models/padova-flume.toml")).unwrap()
}

/// Rows of a recording (the end marker excluded), checking each complete row parses.
fn data_rows(text: &str) -> Vec<Vec<f64>> {
    let mut lines = text.lines();
    let width = lines.next().unwrap().split(',').count();
    lines
        .filter(|l| !l.starts_with('#'))
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            assert_eq!(c.len(), width, "{l}");
            // Every column but the text column `health` is a number.
            c[..width - 1]
                .iter()
                .map(|v| v.parse::<f64>().unwrap_or_else(|_| panic!("`{v}` in {l}")))
                .collect()
        })
        .collect()
}

#[test]
fn a_sigkilled_run_reads_back_to_its_last_flush_and_says_truncated() {
    let dir = tmp("sigkill-run");
    // 10^6 s at h = 0.1 s: far longer than this test waits.
    let sc = pi_scenario(&dir, 1.0e6);
    let out = dir.join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_tidebench"))
        .arg("run")
        .arg(&sc)
        .args(["--out", out.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let rec = out.join("recording-pi-table-3.csv");
    // Wait (bounded) until a few flushes have reached the file, then SIGKILL.
    let deadline = Instant::now() + Duration::from_secs(60);
    let flushed = loop {
        let n = std::fs::metadata(&rec).map(|m| m.len()).unwrap_or(0);
        if n > 100_000 {
            break true;
        }
        if Instant::now() > deadline {
            break false;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    child.kill().unwrap(); // SIGKILL on unix
    let status = child.wait().unwrap();
    assert!(flushed, "no flush reached {} within 60 s", rec.display());
    assert!(!status.success(), "the run was killed: {status:?}");

    let ending = readback::check(&rec).unwrap();
    let Ending::Truncated { rows, last_t_s, .. } = ending.clone() else {
        panic!("a killed run must read as truncated: {ending}");
    };
    assert!(rows > 100, "{ending}");
    assert!(
        ending
            .to_string()
            .starts_with(&format!("truncated after row {rows} at t=")),
        "{ending}"
    );
    // Every complete row parses and the rows are the periods 0, 1, ... without a hole.
    let text = std::fs::read_to_string(&rec).unwrap();
    let complete = &text[..text.rfind('\n').unwrap() + 1];
    assert!(
        !bench_rig::recording::end::end_path(&rec).exists(),
        "no end record after a kill"
    );
    let r = data_rows(complete);
    assert_eq!(r.len() as u64, rows);
    for (i, row) in r.iter().enumerate() {
        assert_eq!(row[1], i as f64, "seq of row {i}");
    }
    assert_eq!(last_t_s, Some(r.last().unwrap()[0]));
    // The summary was never written: the run did not finish.
    assert!(!out.join("summary.json").exists());
}

#[test]
fn a_finished_run_has_its_end_record_and_its_digest_matches_the_summary() {
    let dir = tmp("complete-run");
    let sc = pi_scenario(&dir, 300.0);
    let out = dir.join("out");
    let (code, _, err) = tidebench(&["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(matches!(code, 0 | 1), "{err}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let c = &s["controllers"][0];
    let ending = readback::check(&out.join(c["recording"].as_str().unwrap())).unwrap();
    assert_eq!(
        ending,
        Ending::Complete {
            rows: 3000,
            last_t_s: Some(2999.0 * 0.1), // t = k h, as the loop computes it
            digest: c["digest"].as_str().unwrap().to_string()
        }
    );
}

/// A writer that fails with "No space left on device" once `limit` bytes have been written;
/// what it accepted is kept in `kept`.
struct FullDisk {
    kept: Arc<Mutex<Vec<u8>>>,
    limit: usize,
}

impl Write for FullDisk {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let mut k = self.kept.lock().unwrap();
        let room = self.limit.saturating_sub(k.len());
        if room == 0 {
            return Err(std::io::Error::from_raw_os_error(28)); // ENOSPC
        }
        let n = room.min(buf.len());
        k.extend_from_slice(&buf[..n]);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

fn push_rows(rec: &mut Recorder, plant: &plant_emulator::Plant, n: u64) -> std::io::Result<u64> {
    let sensors = vec![1.25; plant.sensors().len()];
    let truth = vec![2.5; plant.truth_channels().len()];
    let out = ControlOutput {
        u: Steps(1000),
        u_unlimited: 1000.0,
        saturated: false,
        sample_valid: true,
        f_hat_cm_per_s: 0.0,
        dy_hat_cm_per_s: 0.0,
    };
    let r = RefSample {
        y_cm: 33.5,
        dy_cm_per_s: 0.0,
    };
    for k in 0..n {
        rec.row(
            Seconds(k as f64 * 0.1),
            k,
            &r,
            33.0,
            &out,
            &sensors,
            &truth,
            &Health::Ok,
        )?;
    }
    Ok(n)
}

#[test]
fn a_write_error_stops_the_recording_cleanly_with_the_error_and_keeps_what_was_written() {
    let plant = model();
    let kept = Arc::new(Mutex::new(Vec::new()));
    let disk = FullDisk {
        kept: kept.clone(),
        limit: 20_000,
    };
    let opts = RecorderOptions {
        flush_every_rows: 10,
        flag_column: None,
        fault_columns: false,
    };
    let mut rec = Recorder::with_writer(Box::new(disk), &plant, opts).unwrap();
    let err = push_rows(&mut rec, &plant, 100_000).unwrap_err();
    let msg = err.to_string();
    assert_eq!(err.kind(), std::io::ErrorKind::StorageFull, "{msg}");
    assert!(msg.contains("No space left on device"), "{msg}");
    drop(rec); // no panic, no hang
    let bytes = kept.lock().unwrap().clone();
    assert_eq!(bytes.len(), 20_000);
    let ending = readback::check_bytes(&bytes, "full-disk", None).unwrap();
    let Ending::Truncated { rows, .. } = ending else {
        panic!("{ending}");
    };
    assert!(rows > 10, "{ending}");
    // The error says how many rows are surely in the file (those up to the last flush; a
    // flush cut short by the full disk may have added some).
    let said: u64 = msg
        .split("(the first ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no row count in: {msg}"));
    assert!(
        said > 0 && said <= rows && rows - said < 10,
        "{msg} / {ending}"
    );
}

#[test]
fn flushes_come_at_the_configured_row_interval() {
    // Every `flush_every_rows` rows the writer sees the block (here a shared buffer that only
    // counts what reached it): after 25 rows with a flush every 10, 20 rows are out.
    let plant = model();
    let kept = Arc::new(Mutex::new(Vec::new()));
    let disk = FullDisk {
        kept: kept.clone(),
        limit: usize::MAX,
    };
    let opts = RecorderOptions {
        flush_every_rows: 10,
        flag_column: None,
        fault_columns: false,
    };
    let mut rec = Recorder::with_writer(Box::new(disk), &plant, opts).unwrap();
    push_rows(&mut rec, &plant, 25).unwrap();
    // The writer thread works on its own time: wait (bounded) for the second flush.
    let deadline = Instant::now() + Duration::from_secs(10);
    let mut seen = 0;
    while Instant::now() < deadline {
        seen = kept.lock().unwrap().iter().filter(|&&b| b == b'\n').count();
        if seen >= 21 {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    assert_eq!(seen, 1 + 20, "header and two flushed blocks");
    std::thread::sleep(Duration::from_millis(100));
    assert_eq!(
        kept.lock().unwrap().iter().filter(|&&b| b == b'\n').count(),
        21,
        "the last 5 rows wait for the next flush"
    );
    let end = rec.finish().unwrap();
    let ending = readback::check_bytes(&kept.lock().unwrap(), "x", Some(&end)).unwrap();
    assert!(
        matches!(ending, Ending::Complete { rows: 25, .. }),
        "{ending}"
    );
    assert_eq!(
        RecorderOptions::for_period(Seconds(0.1)).flush_every_rows,
        10,
        "one second of run time"
    );
}

#[test]
fn an_output_folder_under_a_regular_file_is_an_error_before_the_run() {
    let dir = tmp("unwritable");
    let sc = pi_scenario(&dir, 300.0);
    let file = dir.join("file.txt");
    std::fs::write(&file, "not a folder").unwrap();
    let out = file.join("out");
    let (code, stdout, err) =
        tidebench(&["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(code, 3, "{stdout}{err}");
    assert!(
        err.contains(out.to_str().unwrap()),
        "names the folder: {err}"
    );
    assert!(err.contains("cannot create the output folder"), "{err}");
    assert!(stdout.is_empty(), "nothing ran: {stdout}");
}

#[test]
fn an_existing_folder_that_refuses_files_is_an_error_before_the_run() {
    // /proc/1 exists and is a folder, but not even root can create a file in it.
    let out = Path::new("/proc/1");
    if !out.is_dir() {
        testkit::require("a /proc/1 folder", "/proc/1 is not a folder here");
        return;
    }
    let dir = tmp("proc");
    let sc = pi_scenario(&dir, 300.0);
    let (code, stdout, err) = tidebench(&["run", sc.to_str().unwrap(), "--out", "/proc/1"]);
    assert_eq!(code, 3, "{stdout}{err}");
    assert!(
        err.contains("cannot write a file in the output folder"),
        "{err}"
    );
    assert!(stdout.is_empty(), "nothing ran: {stdout}");
}

#[test]
fn the_plant_emulator_refuses_an_unwritable_recording_before_it_connects() {
    let dir = tmp("plant-rec");
    let file = dir.join("file.txt");
    std::fs::write(&file, "x").unwrap();
    let o = Command::new(testkit::bin("tidebench-plant"))
        .arg(repo().join("scenarios/paper-sinusoid.toml"))
        .args(["--mode", "realtime", "--no-bench", "--port", "1"])
        .arg("--recording")
        .arg(file.join("rec.csv"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("recording") && err.contains("rec.csv"),
        "{err}"
    );
}

#[test]
fn a_full_disk_stops_the_run_cleanly_and_keeps_what_was_written() {
    // A real full disk: a 64 KiB tmpfs (needs root and mount; CI runs as root).
    let dir = tmp("tmpfs");
    let mnt = dir.join("small");
    std::fs::create_dir_all(&mnt).unwrap();
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=64k", "tmpfs"])
        .arg(&mnt)
        .stderr(Stdio::piped())
        .output();
    match mounted {
        Ok(o) if o.status.success() => {}
        Ok(o) => {
            // the write-error path is also covered, without a mount, by
            // a_write_error_stops_the_recording_cleanly_with_the_error_and_keeps_what_was_written
            testkit::require(
                "mounting a small tmpfs (root and mount)",
                &format!(
                    "mount failed: {}",
                    String::from_utf8_lossy(&o.stderr).trim()
                ),
            );
            return;
        }
        Err(e) => {
            testkit::require("a mount command", &e.to_string());
            return;
        }
    }
    struct Unmount(PathBuf);
    impl Drop for Unmount {
        fn drop(&mut self) {
            let _ = Command::new("umount").arg(&self.0).status();
        }
    }
    let _unmount = Unmount(mnt.clone());
    let sc = pi_scenario(&dir, 1440.0);
    let out = mnt.join("out");
    let (code, stdout, err) =
        tidebench(&["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(code, 3, "{stdout}{err}");
    assert!(err.contains("No space left on device"), "{err}");
    assert!(err.contains("rows are in the file"), "{err}");
    let rec = out.join("recording-pi-table-3.csv");
    let ending = readback::check(&rec).unwrap();
    let Ending::Truncated { rows, .. } = ending else {
        panic!("{ending}");
    };
    assert!(rows > 10, "{ending}");
    let text = std::fs::read_to_string(&rec).unwrap();
    let r = data_rows(&text[..text.rfind('\n').unwrap() + 1]);
    assert_eq!(r.len() as u64, rows);
}
