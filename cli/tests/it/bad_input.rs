//! A malformed scenario or model is rejected with a message naming file, line, field and what
//! was expected, and exit code 2; nothing panics. One test per class of error.

use std::path::PathBuf;
use std::process::Command;
use testkit::repo;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tidebench-bad-input-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes `text` as a scenario (with the nominal model beside it) and runs `tidebench run` on it.
fn run_scenario_text(name: &str, text: &str) -> (i32, String) {
    let dir = scratch(name);
    std::fs::copy(
        repo().join("models/padova-flume.toml"),
        dir.join("padova-flume.toml"),
    )
    .unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(&path, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_tidebench"))
        .args([
            "run",
            path.to_str().unwrap(),
            "--out",
            dir.join("out").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    (out.status.code().unwrap_or(-1), stderr)
}

fn good() -> String {
    std::fs::read_to_string(repo().join("scenarios/paper-sinusoid.toml"))
        .unwrap()
        .replace("../models/padova-flume.toml", "padova-flume.toml")
}

fn assert_names(stderr: &str, line: usize, needles: &[&str]) {
    assert!(
        stderr.contains(&format!("bad.toml:{line}:")),
        "no file:line {line} in: {stderr}"
    );
    for n in needles {
        assert!(stderr.contains(n), "`{n}` missing in: {stderr}");
    }
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

#[test]
fn wrong_type_is_rejected_with_line_and_field() {
    let t = good().replace("duration_s = 1440.0", "duration_s = \"long\"");
    let (code, err) = run_scenario_text("type", &t);
    assert_eq!(code, 2, "{err}");
    assert_names(
        &err,
        line_of(&t, "duration_s = \"long\""),
        &["duration_s", "expected f64", "long"],
    );
}

#[test]
fn unknown_field_is_rejected_with_the_expected_fields() {
    let t = good().replace("seed = 2019", "seed = 2019\ncolour = \"blue\"");
    let (code, err) = run_scenario_text("unknown", &t);
    assert_eq!(code, 2, "{err}");
    assert_names(&err, line_of(&t, "colour"), &["colour", "expected one of"]);
}

#[test]
fn missing_unit_suffix_is_rejected_naming_the_unit_bearing_field() {
    let t = good().replace("duration_s = 1440.0", "duration = 1440.0");
    let (code, err) = run_scenario_text("unit", &t);
    assert_eq!(code, 2, "{err}");
    assert_names(
        &err,
        line_of(&t, "duration = 1440.0"),
        &["duration", "duration_s"],
    );
}

#[test]
fn negative_period_is_rejected_with_what_was_expected() {
    let t = good().replace("control_period_s = 0.1", "control_period_s = -0.1");
    let (code, err) = run_scenario_text("negative", &t);
    assert_eq!(code, 2, "{err}");
    assert_names(
        &err,
        line_of(&t, "control_period_s = -0.1"),
        &["control_period_s", "positive", "-0.1"],
    );
}

#[test]
fn unknown_controller_kind_is_rejected() {
    let t = good().replace("kind = \"pi\"", "kind = \"pid9000\"");
    let (code, err) = run_scenario_text("kind", &t);
    assert_eq!(code, 2, "{err}");
    assert_names(&err, line_of(&t, "pid9000"), &["kind", "ipi"]);
}

#[test]
fn unknown_sensor_connection_is_rejected_naming_the_sensors_there_are() {
    let t = good().replace(
        "controlled_sensor = \"probe_inlet\"",
        "controlled_sensor = \"nowhere\"",
    );
    let (code, err) = run_scenario_text("sensor", &t);
    assert_eq!(code, 2, "{err}");
    assert_names(
        &err,
        line_of(&t, "nowhere"),
        &["controlled_sensor", "nowhere", "probe_inlet"],
    );
}

#[test]
fn missing_model_file_is_rejected() {
    let t = good().replace("padova-flume.toml", "no-such-model.toml");
    let (code, err) = run_scenario_text("model", &t);
    assert_eq!(code, 2, "{err}");
    assert_names(
        &err,
        line_of(&t, "no-such-model"),
        &["model", "no-such-model.toml"],
    );
}

#[test]
fn malformed_model_file_is_rejected_with_its_own_file_and_line() {
    let dir = scratch("badmodel");
    let model = std::fs::read_to_string(repo().join("models/padova-flume.toml")).unwrap();
    let bad = model.replacen("area_m2 = 2.0", "area_m2 = -2.0", 1);
    assert_ne!(
        bad, model,
        "the nominal model has no `area_m2 = 2.0` to break"
    );
    std::fs::write(dir.join("padova-flume.toml"), &bad).unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(&path, good()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_tidebench"))
        .args([
            "run",
            path.to_str().unwrap(),
            "--out",
            dir.join("out").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    let line = bad
        .lines()
        .position(|l| l.contains("area_m2 = -2.0"))
        .unwrap()
        + 1;
    assert!(err.contains(&format!("padova-flume.toml:{line}:")), "{err}");
    assert!(err.contains("area_m2") && err.contains("-2"), "{err}");
}

#[test]
fn a_model_free_law_without_its_differentiator_is_rejected() {
    let t = good().replacen(
        "derivative = { kind = \"levant\", l_cm_per_s2 = 2.09e-3, discretisation = \"implicit\" }\n",
        "",
        1,
    );
    let (code, err) = run_scenario_text("deriv", &t);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("derivative"), "{err}");
}

#[test]
fn not_toml_at_all_is_rejected_not_panicked_on() {
    let (code, err) = run_scenario_text("garbage", "\u{0}\u{1}[[[ this is = not toml");
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("bad.toml:1:"), "{err}");
}

/// A controller named on the command line (`controller --controller`, `tune --approach`) that
/// the scenario lacks is an error naming the file and the controllers it has.
#[test]
fn an_unknown_controller_name_lists_the_ones_the_scenario_has() {
    let path = repo().join("scenarios/paper-sinusoid.toml");
    let sc = bench_rig::scenario::load(&path).unwrap();
    assert_eq!(
        sc.controller_named("i-PI (rule)").unwrap().name,
        "i-PI (rule)"
    );
    let e = sc.controller_named("i-PID").unwrap_err();
    assert!(
        e.contains("paper-sinusoid.toml") && e.contains("`i-PID`"),
        "{e}"
    );
    assert!(
        e.contains("PI (Table 3), i-PI (rule), i-PI (Table 3, literal)"),
        "{e}"
    );
    let out = Command::new(testkit::bin("tidebench-controller"))
        .arg(&path)
        .args(["--controller", "i-PID"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("PI (Table 3)"),
        "{err}"
    );
}
