//! The CLI as a user meets it: `run` on the embedded default, `check` passing and failing.

use crate::common::{repo, tmp};
use std::process::Command;

#[test]
fn run_without_arguments_uses_the_embedded_paper_sinusoid_and_writes_summary_and_recordings() {
    let out = tmp("embedded");
    let o = Command::new(env!("CARGO_BIN_EXE_tidebench"))
        .current_dir(std::env::temp_dir())
        .args(["run", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        stdout.contains("paper-sinusoid")
            && stdout.contains("run length 1440 s")
            && stdout.contains("h = 0.1 s"),
        "{stdout}"
    );
    for col in [
        "ITSE",
        "ISE",
        "IAE",
        "ITAE",
        "RMS e",
        "max|e|",
        "TV(u)",
        "reversals",
        "paper ITSE",
    ] {
        assert!(stdout.contains(col), "no {col} column: {stdout}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["run_length_s"], 1440.0);
    for c in summary["controllers"].as_array().unwrap() {
        let rec = out.join(c["recording"].as_str().unwrap());
        let lines = std::fs::read_to_string(&rec).unwrap().lines().count();
        // Header and one row per period (the end record is in the sidecar).
        assert_eq!(lines, 1 + 14_400, "{}", rec.display());
        assert!(c["real_time_factor"].as_f64().unwrap() > 1.0);
    }
    // the run times itself: end to end beside its loops (summary.json's wall_time_s), as a ratio
    let line = stdout
        .lines()
        .find(|l| l.contains("s end to end, "))
        .unwrap_or_else(|| panic!("no end-to-end line: {stdout}"));
    let nums: Vec<f64> = line
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .filter_map(|w| w.parse().ok())
        .collect();
    let [total_s, ratio, loops_s] = nums[..] else {
        panic!("{line}")
    };
    let summed: f64 = summary["controllers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["wall_time_s"].as_f64().unwrap())
        .sum();
    assert!((loops_s - summed).abs() <= 0.0005, "{line} vs {summed}");
    assert!(
        (ratio - total_s / loops_s).abs() <= 0.01 + 0.0005 * ratio,
        "{line}"
    );
    assert!(total_s > loops_s, "the whole includes its loops: {line}");
}

#[test]
fn check_exits_1_and_names_the_broken_threshold_and_by_how_much() {
    let dir = tmp("check");
    let text = std::fs::read_to_string(repo().join("scenarios/paper-sinusoid.toml"))
        .unwrap()
        .replace(
            "../models/padova-flume.toml",
            repo().join("models/padova-flume.toml").to_str().unwrap(),
        )
        .replace("duration_s = 1440.0", "duration_s = 120.0")
        .replace("transient_s = 240.0", "transient_s = 60.0")
        .replace("itse_max_cm2_s2 = 200.0", "itse_max_cm2_s2 = 0.001");
    let path = dir.join("tight.toml");
    std::fs::write(&path, text).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_tidebench"))
        .args([
            "check",
            path.to_str().unwrap(),
            "--out",
            dir.join("out").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("fail: paper-sinusoid / i-PI (rule): itse_cm2_s2 ="),
        "{err}"
    );
    assert!(err.contains("exceeds the limit 0.001 by"), "{err}");
}

#[test]
fn check_exits_0_when_every_threshold_holds() {
    let dir = tmp("pass");
    let o = Command::new(env!("CARGO_BIN_EXE_tidebench"))
        .args([
            "check",
            repo().join("scenarios/paper-flood.toml").to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("every threshold set holds"), "{stdout}");
    // The suite's index page and JUnit XML, a testcase per controller and comparison.
    let junit = std::fs::read_to_string(dir.join("junit.xml")).unwrap();
    let doc = roxmltree::Document::parse(&junit).unwrap();
    let suite = doc
        .descendants()
        .find(|n| n.has_tag_name("testsuite"))
        .unwrap();
    assert_eq!(suite.attribute("name"), Some("paper-flood"), "{junit}");
    assert_eq!(suite.attribute("tests"), Some("3"), "{junit}");
    assert_eq!(suite.attribute("failures"), Some("0"), "{junit}");
    let index = std::fs::read_to_string(dir.join("index.html")).unwrap();
    assert!(index.contains("paper-flood/report.html"), "{index}");
    assert!(dir.join("paper-flood/report.html").is_file());
}

#[test]
fn zenoh_only_flags_without_transport_zenoh_are_refused_by_name_before_anything_runs() {
    let out = tmp("zenoh-only-in-process").join("out");
    let (code, _, stderr) = crate::common::tidebench(&[
        "run",
        "--mode",
        "realtime",
        "--duration-s",
        "10",
        "--controller",
        "external",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{stderr}");
    for said in ["--mode", "--controller", "--transport zenoh"] {
        assert!(stderr.contains(said), "no `{said}` in: {stderr}");
    }
    // `--duration-s` applies in process too: it is not among the refused
    assert!(!stderr.contains("--duration-s"), "{stderr}");
    assert!(!out.exists(), "a refused run left {}", out.display());
}

#[test]
fn duration_s_shortens_an_in_process_run_and_the_summary_says_so() {
    let out = tmp("in-process-30s");
    let (code, stdout, stderr) = crate::common::tidebench_outside(&[
        "run",
        "--duration-s",
        "30",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    assert!(stdout.contains("run length 30 s"), "{stdout}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["run_length_s"], 30.0);
    let controllers = summary["controllers"].as_array().unwrap();
    assert!(!controllers.is_empty());
    for c in controllers {
        let rec = out.join(c["recording"].as_str().unwrap());
        let lines = std::fs::read_to_string(&rec).unwrap().lines().count();
        // header and 300 periods of 0.1 s (the end record is in the sidecar)
        assert_eq!(lines, 1 + 300, "{}", rec.display());
    }
}

#[test]
fn completions_give_each_shell_a_script_that_knows_every_subcommand() {
    for shell in ["bash", "zsh", "fish"] {
        let (code, stdout, stderr) = crate::common::tidebench(&["completions", shell]);
        assert_eq!(code, 0, "{shell}: {stderr}");
        for sub in [
            "run",
            "check",
            "diagnose",
            "replay",
            "sweep-merge",
            "completions",
        ] {
            assert!(stdout.contains(sub), "{shell}: no `{sub}` in the script");
        }
        // fish names a long option `-l transport`, the others `--transport`
        assert!(
            stdout.contains("transport"),
            "{shell}: no run option in the script"
        );
    }
    let (code, _, stderr) = crate::common::tidebench(&["completions", "no-such-shell"]);
    assert_eq!(code, 2, "{stderr}");
}

#[test]
fn check_of_two_files_with_one_scenario_name_keeps_both_folders_and_both_suites() {
    let dir = tmp("check-twins");
    std::fs::create_dir_all(&dir).unwrap();
    let a = crate::common::pi_variant(
        &dir,
        "a.toml",
        &[("duration_s = 1440.0", "duration_s = 300.0")],
    );
    let b = crate::common::pi_variant(
        &dir,
        "b.toml",
        &[("duration_s = 1440.0", "duration_s = 360.0")],
    );
    let out = dir.join("out");
    let (code, stdout, stderr) = crate::common::tidebench(&[
        "check",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(code == 0 || code == 1, "{stdout}{stderr}");
    let sum = |f: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(out.join(f).join("summary.json")).unwrap())
            .unwrap()
    };
    // each file's run in its own folder: the second did not replace the first
    assert_eq!(sum("paper-sinusoid")["run_length_s"], 300.0);
    assert_eq!(sum("paper-sinusoid-2")["run_length_s"], 360.0);
    let junit = std::fs::read_to_string(out.join("junit.xml")).unwrap();
    let doc = roxmltree::Document::parse(&junit).unwrap();
    let suites = doc.descendants().filter(|n| n.has_tag_name("testsuite"));
    assert_eq!(suites.count(), 2, "{junit}");
    assert!(
        junit.contains("b.toml"),
        "the second suite names its file: {junit}"
    );
}

/// Runs `tidebench run paper-flood --transport zenoh` for 10 s with `RUST_LOG` as given (None:
/// unset); returns (exit code, stderr).
fn zenoh_run_logged(tag: &str, rust_log: Option<&str>) -> (i32, String) {
    let out = tmp(tag);
    let mut c = Command::new(env!("CARGO_BIN_EXE_tidebench"));
    c.args([
        "run",
        "paper-flood",
        "--transport",
        "zenoh",
        "--only",
        "PI (Table 3)",
        "--duration-s=10",
        "--out",
        out.to_str().unwrap(),
    ])
    .env_remove("RUST_LOG");
    if let Some(l) = rust_log {
        c.env("RUST_LOG", l);
    }
    let o = c.output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into(),
    )
}

#[test]
fn rust_log_shows_the_nodes_started_and_zenohs_own_logs_on_stderr() {
    let (code, quiet) = zenoh_run_logged("log-quiet", None);
    assert_eq!(code, 0, "{quiet}");
    assert!(
        !quiet.contains(" INFO "),
        "without RUST_LOG, warnings only: {quiet}"
    );
    let (code, loud) = zenoh_run_logged("log-info", Some("info"));
    assert_eq!(code, 0, "{loud}");
    assert!(
        loud.contains("node started") && loud.contains("tidebench-plant"),
        "{loud}"
    );
    assert!(loud.contains("the plant's end record"), "{loud}");
    assert!(
        loud.lines()
            .any(|l| l.contains(" INFO ") && l.contains(" zenoh")),
        "Zenoh's own logs come through: {loud}"
    );
}
