//! Issue 13, "One writer per folder": a command writing an output folder (or file) holds an OS
//! lock on it; a second one is refused with exit 2 naming the folder and the pid, a lock held by
//! a dead process blocks nothing, and a killed run's partial recording is moved aside, not
//! overwritten, when its folder is reused.

use crate::common::{pi_scenario, pi_variant, tidebench, tmp};
use bench_rig::recording::readback::{self, Ending};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const RECORDING: &str = "recording-pi-table-3.csv";

/// `tidebench run <scenario> --out <out>`, started, its output thrown away.
fn start_run(scenario: &Path, out: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_tidebench"))
        .arg("run")
        .arg(scenario)
        .arg("--out")
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

/// Waits (at most 60 s) until `file` has more than `bytes` bytes: the run is in its loop.
fn wait_for_bytes(file: &Path, bytes: u64) -> bool {
    let deadline = Instant::now() + Duration::from_secs(60);
    while Instant::now() < deadline {
        if std::fs::metadata(file).map(|m| m.len()).unwrap_or(0) > bytes {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    false
}

#[test]
fn a_second_run_into_a_folder_in_use_is_refused_with_exit_2_and_the_first_recording_stays_whole() {
    let dir = tmp("one-writer-two-runs");
    // 60 000 periods: a few seconds, long enough for the second run to start meanwhile
    let sc = pi_scenario(&dir, 6000.0);
    let out = dir.join("out");
    let mut first = start_run(&sc, &out);
    let in_loop = wait_for_bytes(&out.join(RECORDING), 100_000);
    let (code, _, err) = tidebench(&["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let first_status = first.wait().unwrap();
    assert!(in_loop, "the first run wrote no rows within 60 s");
    assert_eq!(code, 2, "the second run must be refused: {err}");
    assert!(
        err.contains(&format!("{}: the output folder is in use", out.display()))
            && err.contains(&format!("(pid {})", first.id())),
        "{err}"
    );
    assert!(first_status.success(), "the first run: {first_status:?}");
    // The first run's recording is whole: its end record agrees with its rows and summary.
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let ending = readback::check(&out.join(RECORDING)).unwrap();
    let Ending::Complete { rows, digest, .. } = &ending else {
        panic!("the first run's recording is not complete: {ending}");
    };
    assert_eq!(*rows, 60_000);
    assert_eq!(digest, s["controllers"][0]["digest"].as_str().unwrap());
}

/// The one folder `partial-*` in `out`.
fn partial_folder(out: &Path) -> PathBuf {
    let found: Vec<PathBuf> = std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.is_dir()
                && p.file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with("partial-"))
        })
        .collect();
    assert_eq!(found.len(), 1, "{found:?}");
    found[0].clone()
}

#[test]
fn a_sigkilled_runs_folder_reused_keeps_its_partial_recording_aside_and_its_lock_blocks_nothing() {
    let dir = tmp("one-writer-sigkill");
    let long = pi_scenario(&dir, 1.0e6); // far longer than this test waits
    let out = dir.join("out");
    let mut killed = start_run(&long, &out);
    let flushed = wait_for_bytes(&out.join(RECORDING), 100_000);
    killed.kill().unwrap(); // SIGKILL
    killed.wait().unwrap();
    assert!(flushed, "no rows reached the recording within 60 s");
    // the instruments: a partial recording, and the dead run's pid still in the lock file
    let partial = std::fs::read(out.join(RECORDING)).unwrap();
    let ending = readback::check(&out.join(RECORDING)).unwrap();
    assert!(matches!(ending, Ending::Truncated { .. }), "{ending}");
    let lock = std::fs::read_to_string(out.join(".tidebench-lock")).unwrap();
    assert_eq!(lock.trim(), killed.id().to_string());

    let short = pi_variant(
        &dir,
        "short.toml",
        &[
            ("duration_s = 1440.0", "duration_s = 60.0"),
            ("transient_s = 240.0", "transient_s = 10.0"),
        ],
    );
    let (code, _, err) = tidebench(&[
        "run",
        short.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "the dead run's lock must not block: {err}");
    let aside = partial_folder(&out);
    assert!(
        err.contains(&format!(
            "{} held a run that did not finish ({RECORDING} has no end record): moved its 1 files to {}/",
            out.display(),
            aside.display()
        )),
        "{err}"
    );
    assert_eq!(
        std::fs::read(aside.join(RECORDING)).unwrap(),
        partial,
        "the partial recording is kept byte for byte"
    );
    let fresh = readback::check(&out.join(RECORDING)).unwrap();
    assert!(
        matches!(fresh, Ending::Complete { rows: 600, .. }),
        "{fresh}"
    );
    // a finished run's folder reused moves nothing
    let (code, _, err) = tidebench(&[
        "run",
        short.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("did not finish"), "{err}");
    assert_eq!(partial_folder(&out), aside);
}

/// Holds the lock a tidebench would take on `file`, as another tidebench would.
fn hold_lock(file: &Path) -> std::fs::File {
    let f = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(file)
        .unwrap();
    fs4::FileExt::try_lock(&f).unwrap();
    f
}

#[test]
fn tune_and_conceal_refuse_an_output_file_another_holds_and_leave_it_untouched() {
    let dir = tmp("one-writer-file");
    let sc = pi_scenario(&dir, 300.0);
    for (cmd, file) in [("tune", "tuned.toml"), ("conceal", "concealed.csv")] {
        let target = dir.join(file);
        std::fs::write(&target, "what another writer is writing\n").unwrap();
        let held = hold_lock(&target);
        let out = target.to_str().unwrap();
        let args: Vec<&str> = match cmd {
            "tune" => vec!["tune", sc.to_str().unwrap(), "--out", out],
            _ => vec!["conceal", "--out", out],
        };
        let (code, _, err) = tidebench(&args);
        assert_eq!(code, 2, "{cmd}: {err}");
        assert!(
            err.contains(&format!(
                "{out}: the output file is in use by another tidebench"
            )),
            "{cmd}: {err}"
        );
        assert_eq!(
            std::fs::read_to_string(&target).unwrap(),
            "what another writer is writing\n",
            "{cmd}"
        );
        drop(held);
    }
    // released, the same conceal writes its recording
    let out = dir.join("concealed.csv");
    let model = crate::common::repo().join("models/padova-flume.toml");
    let (code, _, err) = tidebench(&[
        "conceal",
        "--duration-s",
        "120",
        "--model",
        model.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(std::fs::read_to_string(&out).unwrap().starts_with("t_s,"));
}

#[test]
fn a_folder_held_by_another_writer_is_refused_by_sweep_and_diagnose_too() {
    let dir = tmp("one-writer-other-commands");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let _held = hold_lock(&out.join(".tidebench-lock"));
    let o = out.to_str().unwrap();
    let sweep = crate::common::repo().join("scenarios/robustness.toml");
    let model = crate::common::repo().join("models/padova-flume.toml");
    let recording = dir.join("r.csv");
    std::fs::write(&recording, "t_s,u_steps\n").unwrap();
    for args in [
        vec!["sweep", sweep.to_str().unwrap(), "--out", o],
        vec![
            "diagnose",
            "--model",
            model.to_str().unwrap(),
            "--recording",
            recording.to_str().unwrap(),
            "--columns",
            "t=t_s[s],u=u_steps[steps],probe_inlet=probe_inlet_cm[cm]",
            "--out",
            o,
        ],
    ] {
        let (code, _, err) = tidebench(&args);
        assert_eq!(code, 2, "{}: {err}", args[0]);
        assert!(
            err.contains(&format!(
                "{o}: the output folder is in use by another tidebench"
            )),
            "{}: {err}",
            args[0]
        );
    }
}
