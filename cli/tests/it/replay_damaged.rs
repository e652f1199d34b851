//! Issue 13 item 7, damaged recordings under `tidebench replay`: a non-numeric cell, a
//! ragged row, a misplaced end marker are refused with exit 2 naming file, line (and column);
//! a recording cut short is "truncated" (exit 1), never "reproduced"; a killed run's
//! recording, which has no summary.json beside it, replays from `--scenario` or from its MCAP.
//! Every test first replays the undamaged recording (exit 0, "reproduced"), the instrument.

use crate::common::{pi_scenario, tidebench, tmp};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const REC: &str = "recording-pi-table-3.csv";

/// A finished 300 s run of the PI alone in `dir/out`; returns (scenario, recording).
fn finished_run(dir: &Path) -> (PathBuf, PathBuf) {
    let sc = pi_scenario(dir, 300.0);
    let out = dir.join("out");
    let (code, _, err) = tidebench(&["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(matches!(code, 0 | 1), "{err}");
    (sc, out.join(REC))
}

fn replay(args: &[&str]) -> (i32, String, String) {
    tidebench(&[&["replay"], args].concat())
}

/// The recording's text with `f` applied to its data line `line` (1-based, header = 1).
fn edit_line(rec: &Path, line: usize, f: impl Fn(&str) -> String) -> String {
    let text = std::fs::read_to_string(rec).unwrap();
    text.split_inclusive('\n')
        .enumerate()
        .map(|(i, l)| if i + 1 == line { f(l) } else { l.to_string() })
        .collect()
}

/// `l` with its cell `col` (0-based) replaced by `v`.
fn cell(l: &str, col: usize, v: &str) -> String {
    let mut c: Vec<&str> = l.trim_end().split(',').collect();
    c[col] = v;
    format!("{}\n", c.join(","))
}

#[test]
fn a_non_numeric_cell_a_ragged_row_or_a_misplaced_end_marker_is_refused_with_exit_2_naming_file_line_and_column(
) {
    let dir = tmp("replay-damaged");
    let (_, rec) = finished_run(&dir);
    let good = std::fs::read_to_string(&rec).unwrap();
    let (code, stdout, err) = replay(&[rec.to_str().unwrap()]);
    assert_eq!(code, 0, "{stdout}{err}");
    assert!(
        stdout.contains("3000 commands of `PI (Table 3)` reproduced"),
        "{stdout}"
    );
    // header: t_s,seq,yr_cm,dyr_cm_per_s,y_cm,e_cm,u_steps,...
    let header: Vec<&str> = good.lines().next().unwrap().split(',').collect();
    let y = header.iter().position(|h| *h == "y_cm").unwrap();
    let u = header.iter().position(|h| *h == "u_steps").unwrap();
    let lines: Vec<&str> = good.split_inclusive('\n').collect();
    // The end record is in the sidecar; a recording made before the sidecar ended with this
    // marker line, which is still read back.
    let end = bench_rig::recording::end::read(&rec).unwrap().unwrap();
    assert_eq!(end.rows, 3000);
    assert!(
        !good.contains("# end"),
        "the CSV holds header and rows only"
    );
    let marker = format!("# end rows=3000 last_t_s=300 digest={}\n", end.digest);
    let shown = rec.display().to_string();
    let cases: Vec<(&str, String, String)> = vec![
        (
            "y_cm abc",
            edit_line(&rec, 1001, |l| cell(l, y, "abc")),
            format!("{shown}:1001: column `y_cm`: `abc` is not a number"),
        ),
        (
            "u_steps 12.5",
            edit_line(&rec, 1500, |l| cell(l, u, "12.5")),
            format!("{shown}:1500: column `u_steps`: `12.5` is not a whole number of steps"),
        ),
        (
            "ragged",
            edit_line(&rec, 2000, |l| format!("{}\n", &l[..l.find(",ok").unwrap_or(20)])),
            format!(
                "{shown}:2000: {} cells, the header has {}",
                header.len() - 1,
                header.len()
            ),
        ),
        (
            "end marker in the middle",
            [&lines[..1001].concat(), marker.as_str(), &lines[1001..3001].concat()].concat(),
            format!("{shown}:1002: damaged recording: an end marker in the middle: 2000 lines follow it"),
        ),
        (
            "rows removed under the sidecar",
            lines[..1001].concat(),
            format!("{shown}:1002: damaged recording: the end record says 3000 rows with digest"),
        ),
    ];
    for (what, text, expected) in cases {
        std::fs::write(&rec, text).unwrap();
        let (code, stdout, err) = replay(&[rec.to_str().unwrap()]);
        assert_eq!(code, 2, "{what}: {stdout}{err}");
        assert!(
            err.contains(&expected),
            "{what}: expected `{expected}` in: {err}"
        );
        assert!(!stdout.contains("reproduced"), "{what}: {stdout}");
    }
    // A UTF-8 byte-order mark before the header is not a column name.
    std::fs::write(&rec, format!("\u{feff}{good}")).unwrap();
    let (code, stdout, err) = replay(&[rec.to_str().unwrap()]);
    assert_eq!(code, 0, "BOM: {stdout}{err}");
    assert!(
        stdout.contains("3000 commands of `PI (Table 3)` reproduced"),
        "{stdout}"
    );
}

#[test]
fn a_recording_cut_short_is_truncated_with_exit_1_not_reproduced_and_replays_from_its_mcap_without_a_summary(
) {
    let dir = tmp("replay-cut");
    let (_, rec) = finished_run(&dir);
    let good = std::fs::read(&rec).unwrap();
    let summary = rec.with_file_name("summary.json");
    // Cut in the middle of row 1235 (line 1236): 1234 complete rows, a partial one, and no
    // end record (a run killed there writes no sidecar).
    let sidecar = bench_rig::recording::end::end_path(&rec);
    let end = std::fs::read(&sidecar).unwrap();
    std::fs::remove_file(&sidecar).unwrap();
    let text = String::from_utf8(good.clone()).unwrap();
    let at: usize = text
        .split_inclusive('\n')
        .take(1235)
        .map(str::len)
        .sum::<usize>()
        + 17;
    std::fs::write(&rec, &good[..at]).unwrap();
    let (code, stdout, err) = replay(&[rec.to_str().unwrap()]);
    assert_eq!(code, 1, "{stdout}{err}");
    assert!(stdout.contains("\"outcome\": \"truncated\""), "{stdout}");
    assert!(!stdout.contains("reproduced"), "{stdout}");
    assert!(
        err.contains("the 1234 recorded commands match (max difference 0 steps), but the recording is truncated after row 1234"),
        "{err}"
    );
    // Cut at a row boundary (1234 complete rows, nothing partial): truncated as well.
    std::fs::write(&rec, &good[..at - 17]).unwrap();
    let (code, stdout, err) = replay(&[rec.to_str().unwrap()]);
    assert_eq!(code, 1, "{stdout}{err}");
    assert!(
        err.contains("the 1234 recorded commands match") && err.contains("(no end record)"),
        "{err}"
    );
    // Without the summary, the MCAP beside the recording (the scenario and model attached to
    // it) is the source: the complete recording reproduces, the cut one is truncated.
    std::fs::remove_file(&summary).unwrap();
    std::fs::write(&rec, &good).unwrap();
    std::fs::write(&sidecar, &end).unwrap();
    let (code, stdout, err) = replay(&[rec.to_str().unwrap()]);
    assert_eq!(code, 0, "{stdout}{err}");
    assert!(
        stdout.contains("\"source\": \"") && stdout.contains(".mcap\""),
        "{stdout}"
    );
    assert!(
        err.contains("the scenario and model are the ones attached to"),
        "{err}"
    );
    std::fs::write(&rec, &good[..at]).unwrap();
    std::fs::remove_file(&sidecar).unwrap();
    let (code, stdout, err) = replay(&[rec.to_str().unwrap()]);
    assert_eq!(code, 1, "{stdout}{err}");
    assert!(stdout.contains("\"outcome\": \"truncated\""), "{stdout}");
    // Without summary and MCAP: refused, naming both and --scenario.
    std::fs::remove_file(rec.with_extension("mcap")).unwrap();
    let (code, _, err) = replay(&[rec.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("summary.json: not found") && err.contains("--scenario FILE"),
        "{err}"
    );
}

/// Starts `tidebench run` of a 10^6 s scenario into `dir/out` and SIGKILLs it once its
/// recording holds more than `bytes`; returns the scenario and the recording.
fn killed_run(dir: &Path, bytes: u64) -> (PathBuf, PathBuf) {
    let sc = pi_scenario(dir, 1.0e6);
    let out = dir.join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_tidebench"))
        .arg("run")
        .arg(&sc)
        .args(["--out", out.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let rec = out.join(REC);
    let deadline = Instant::now() + Duration::from_secs(60);
    while std::fs::metadata(&rec).map(|m| m.len()).unwrap_or(0) <= bytes {
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("no {bytes} bytes reached {} within 60 s", rec.display());
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL on unix
    assert!(!child.wait().unwrap().success());
    (sc, rec)
}

#[test]
fn a_sigkilled_runs_recording_replays_from_its_scenario_as_truncated_with_exit_1() {
    let dir = tmp("replay-killed");
    let (sc, rec) = killed_run(&dir, 200_000);
    assert!(!rec.with_file_name("summary.json").exists());
    assert!(
        !rec.with_extension("mcap").exists(),
        "a killed run writes no MCAP"
    );
    let rows = match bench_rig::recording::readback::check(&rec).unwrap() {
        bench_rig::recording::readback::Ending::Truncated { rows, .. } => rows,
        e => panic!("a killed run's recording is truncated: {e}"),
    };
    let (r, s) = (rec.to_str().unwrap(), sc.to_str().unwrap());
    // Without a summary, an MCAP or --scenario: refused, and the message says what to give.
    let (code, _, err) = replay(&[r]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("a run that was killed leaves only its recording"),
        "{err}"
    );
    // The instrument: the replay compares, so a changed gain diverges on the killed recording.
    let (code, _, err) = replay(&[r, "--scenario", s, "--set", "kp_steps_per_cm=36000"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("`PI (Table 3)` diverges at t = "), "{err}");
    let (code, stdout, err) = replay(&[r, "--scenario", s]);
    assert_eq!(code, 1, "{stdout}{err}");
    assert!(stdout.contains("\"outcome\": \"truncated\""), "{stdout}");
    assert!(stdout.contains(&format!("\"rows\": {rows},")), "{stdout}");
    assert!(
        err.contains(&format!(
            "the {rows} recorded commands match (max difference 0 steps), but the recording is truncated after row {rows}"
        )),
        "{err}"
    );
    assert!(err.contains("the run's model digest is unknown"), "{err}");
}
